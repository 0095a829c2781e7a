//! Measuring the level table's residual (`rosin::player::level_table`, `cargo xtask
//! level-table`): every note of [`KEYS`] played detached through the player at the
//! defaults, its sustained loudness against the least-squares trend over the range, and a
//! per-note correction iterated on that deviation.

use crate::controls::MAX_STRINGS;
use crate::output::OutputStage;
use crate::performer::LEVEL_SEMITONES;
use crate::player::level_table::{BETA, KEYS, Residual, VELOCITY};
use crate::player::{LiveControls, SUB_BLOCK, even_note_levels};
use crate::study::attacks::{AttackConfig, AttackOutcome, AttackStudy, Transition};
use crate::study::sweep::SweepError;

/// Largest residual of one note, dB.
pub const MAX_RESIDUAL_DB: f64 = 8.0;

/// Share of a note's deviation taken out per round.
const GAIN: f64 = 0.8;

/// The deviation, dB, of each key's loudness `loudness_lkfs` (LKFS) from the least-squares
/// line over `keys`.
pub fn trend_deviation(keys: &[u8], loudness_lkfs: &[f64]) -> Vec<f64> {
    let n = keys.len() as f64;
    let xs: Vec<f64> = keys.iter().map(|&k| f64::from(k)).collect();
    let (mx, my) = (
        xs.iter().sum::<f64>() / n,
        loudness_lkfs.iter().sum::<f64>() / n,
    );
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    let slope = xs
        .iter()
        .zip(loudness_lkfs)
        .map(|(x, y)| (x - mx) * (y - my))
        .sum::<f64>()
        / sxx;
    xs.iter()
        .zip(loudness_lkfs)
        .map(|(x, y)| y - (my + slope * (x - mx)))
        .collect()
}

/// Measure the residual at `output_rate_hz` over `rounds` rounds (one play of every key
/// each) on `threads` threads, reporting each round's worst deviation to `progress`.
pub fn measure_residual(
    output_rate_hz: f64,
    rounds: usize,
    threads: usize,
    mut progress: impl FnMut(usize, f64),
) -> Result<Residual, SweepError> {
    let mut config = AttackConfig::new(output_rate_hz);
    config.live = LiveControls {
        beta: BETA,
        ..config.live
    };
    let output = OutputStage::new(&config.player.output, output_rate_hz, SUB_BLOCK);
    let predicted = even_note_levels(&output, config.player.engine.string_set, BETA);
    let keys: Vec<u8> = (KEYS.0..=KEYS.1).collect();
    let cases = AttackStudy::grid(&keys, &[VELOCITY], &[BETA], &[Transition::Detached]);
    let mut residual: Residual = [[0.0; LEVEL_SEMITONES]; MAX_STRINGS];
    // The best (|deviation|, residual) seen per key.
    let mut best: Vec<Option<(f64, f64)>> = vec![None; keys.len()];
    let mut cells: Vec<Option<(usize, usize)>> = vec![None; keys.len()];
    for round in 0..rounds.max(1) {
        let mut levels = predicted;
        levels.add_db(&residual);
        config.note_levels = Some(levels);
        let study = AttackStudy::new(config.clone())?;
        let mut out: Vec<Option<AttackOutcome>> = vec![None; cases.len()];
        study.run(&cases, threads, |i, o| out[i] = Some(o))?;
        let out: Vec<AttackOutcome> = out.into_iter().map(|o| o.expect("every case")).collect();
        let loud: Vec<f64> = out.iter().map(|o| o.loudness_lkfs).collect();
        let dev = trend_deviation(&keys, &loud);
        progress(round, dev.iter().fold(0.0, |m: f64, d| m.max(d.abs())));
        for (k, (o, d)) in out.iter().zip(&dev).enumerate() {
            let Some(cell) = cell_of(&config, o) else {
                continue;
            };
            cells[k] = Some(cell);
            let r = residual[cell.0][cell.1];
            if best[k].is_none_or(|(b, _)| d.abs() < b) {
                best[k] = Some((d.abs(), r));
            }
            residual[cell.0][cell.1] = (r - GAIN * d).clamp(-MAX_RESIDUAL_DB, MAX_RESIDUAL_DB);
        }
    }
    let mut chosen: Residual = [[0.0; LEVEL_SEMITONES]; MAX_STRINGS];
    for (cell, b) in cells.iter().zip(&best) {
        if let (Some((i, s)), Some((_, r))) = (cell, b) {
            chosen[*i][*s] = *r;
        }
    }
    Ok(chosen)
}

/// The (string, semitone) cell a note was played in.
fn cell_of(config: &AttackConfig, o: &AttackOutcome) -> Option<(usize, usize)> {
    let i = o.string?;
    let open = config.player.engine.string_set.strings.get(i)?.open_freq_hz;
    let s = (12.0 * (o.freq_hz / open).log2()).round();
    (0.0..LEVEL_SEMITONES as f64)
        .contains(&s)
        .then_some((i, s as usize))
}
