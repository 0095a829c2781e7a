//! `rosin render SCORE.toml|FILE.mid -o OUT.wav [--probes OUT.csv] [--normalize]`: render
//! offline to a 32-bit float WAV and, optionally, the probe channels as CSV. The score
//! format and the MIDI flags are in `docs/score-format.md`.
//!
//! A research score (one with `[controls]`) goes through [`rosin::render::render`] to a
//! mono WAV of the bridge force. A performed score (no `[controls]`) and a MIDI file
//! (`.mid`/`.midi`, by extension) become an event list played by the Player through
//! [`rosin::render::render_performance`] to a stereo WAV.
//!
//! A score renders for [`Score::render_duration_s`] (its `tail_s` after the last note; a
//! research score without `tail_s`: exactly `duration_s`), a MIDI file to its last event
//! plus `--tail-s`; every render ends with the [`rosin::render::END_FADE_S`] fade.
//!
//! Nothing is written unless the score is valid, and each output file appears whole or
//! not at all (see [`crate::output`]).

use crate::input::InputError;
use crate::output::PendingFile;
use anyhow::{Context, Result, bail};
use clap::Args;
use rosin::bow::FrictionConfig;
use rosin::output::{Convolver, ImpulseResponse};
use rosin::performer::Event;
use rosin::render::{PerformanceSetup, PerformanceSink, Probes, RenderedPerformance};
use rosin::score::{
    DEFAULT_TAIL_S, InstrumentSpec, MAX_DURATION_S, MAX_TAIL_S, OutputSpec, SAMPLE_RATE_RANGE_HZ,
    Score, ScoreError, ScoreKind, parse_score,
};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Peak level of `--normalize`: −1 dBFS = 10^(−1/20).
const NORMALIZE_PEAK: f32 = 0.891_250_94;

/// The probe CSV header (one column per [`Probes`] channel, after the time).
pub const PROBES_HEADER: &str =
    "time_s,bridge_force_n,bow_velocity_mps,friction_force_n,stuck,temperature_k";

/// Default `--strings` of a MIDI file.
pub const MIDI_DEFAULT_STRINGS: &str = "cello";
/// Default `--body` of a MIDI file.
pub const MIDI_DEFAULT_BODY: &str = "cello";
/// Default `--friction` of a MIDI file.
pub const MIDI_DEFAULT_FRICTION: &str = "friction-curve";
/// Default `--sample-rate` of a MIDI file, Hz.
pub const MIDI_DEFAULT_SAMPLE_RATE: u32 = 48_000;
/// Default `--tail-s` of a MIDI file: rendered past its last event, s (a performed score's
/// default `tail_s`).
pub const MIDI_DEFAULT_TAIL_S: f64 = DEFAULT_TAIL_S;

/// Arguments of `rosin render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The score (TOML; see docs/score-format.md) or a Standard MIDI File (.mid, .midi).
    #[arg(value_name = "SCORE.toml|FILE.mid")]
    pub score: PathBuf,
    /// Output WAV, 32-bit float: mono for a research score, stereo for a performed score
    /// or a MIDI file.
    #[arg(short = 'o', long = "output", value_name = "OUT.wav")]
    pub output: PathBuf,
    /// MIDI files only: the string set [default: cello].
    #[arg(long, value_name = "SET")]
    pub strings: Option<String>,
    /// MIDI files only: the body preset [default: cello].
    #[arg(long, value_name = "NAME")]
    pub body: Option<String>,
    /// MIDI files only: friction-curve, thermal-original or thermal-enhanced
    /// [default: friction-curve].
    #[arg(long, value_name = "MODEL")]
    pub friction: Option<String>,
    /// MIDI files only: radiated, body-velocity or bridge-force [default: radiated].
    #[arg(long, value_name = "MODE")]
    pub output_mode: Option<String>,
    /// MIDI files only: output sample rate, Hz [default: 48000].
    #[arg(long, value_name = "HZ")]
    pub sample_rate: Option<f64>,
    /// MIDI files only: a WAV impulse response replacing the built-in radiation response
    /// (a score gives it as `[output] impulse_response`).
    #[arg(long, value_name = "IR.wav")]
    pub impulse_response: Option<PathBuf>,
    /// MIDI files only: seconds rendered after the file's last event [default: 2].
    #[arg(long, value_name = "S")]
    pub tail_s: Option<f64>,
    /// Also write the probe channels at the audio rate as CSV.
    #[arg(long, value_name = "OUT.csv")]
    pub probes: Option<PathBuf>,
    /// Scale the audio so that its peak is at −1 dBFS (silence stays silent).
    #[arg(long)]
    pub normalize: bool,
}

/// Run `rosin render`. A malformed score is returned as a [`ScoreError`] inside the
/// [`anyhow::Error`], which `main` turns into exit code 2.
pub fn run(args: &RenderArgs) -> Result<()> {
    if is_midi(&args.score) {
        return run_midi(args);
    }
    if let Some(flag) = midi_only_flag(args) {
        return Err(InputError::option(
            flag,
            "applies to MIDI files only; a score names its instrument in [instrument] and \
             its output in [output]",
        )
        .into());
    }
    let score = read_score(&args.score)?;
    if score.kind == ScoreKind::Performed {
        let events = rosin::score::performance_events(&score);
        let setup = PerformanceSetup::from_score(&score);
        return run_performance(args, &setup, &events, score.render_duration_s());
    }
    // Research: the bridge force (DC blocked) through `render`, which also fades the end.
    let rendered = rosin::render::render(&score);

    let mut audio = rendered.audio.clone();
    if let Some(i) = audio.iter().position(|x| !x.is_finite()) {
        bail!("the render produced a non-finite sample at index {i}; nothing written");
    }
    if args.normalize {
        normalize(&mut audio);
    }
    let sample_rate = score.sample_rate_hz as u32;

    // Write everything to temporaries first, then rename: either all outputs appear or none.
    let wav = write_wav(&args.output, &audio, sample_rate)?;
    let csv = match &args.probes {
        Some(path) => Some(write_probes(
            path,
            &rendered.probes,
            audio.len(),
            score.sample_rate_hz,
        )?),
        None => None,
    };
    let (pending, writer) = wav;
    pending.commit(writer)?;
    if let Some((pending, writer)) = csv {
        pending.commit(writer)?;
    }

    report(args, score.render_duration_s(), sample_rate, &audio);
    Ok(())
}

/// Print what was written.
fn report(args: &RenderArgs, duration_s: f64, sample_rate: u32, audio: &[f32]) {
    let peak = audio.iter().fold(0.0_f32, |m, x| m.max(x.abs()));
    let level = if peak > 0.0 {
        format!("peak {:.1} dBFS", 20.0 * peak.log10())
    } else {
        "silent".to_owned()
    };
    println!(
        "rendered {duration_s} s at {sample_rate} Hz to {} ({level}){}",
        args.output.display(),
        args.probes
            .as_ref()
            .map(|p| format!(", probes to {}", p.display()))
            .unwrap_or_default()
    );
}

/// A `.mid` / `.midi` file (case-insensitive extension).
fn is_midi(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("mid") || e.eq_ignore_ascii_case("midi"))
}

/// The first MIDI-only flag given, if any.
fn midi_only_flag(args: &RenderArgs) -> Option<&'static str> {
    [
        (args.strings.is_some(), "--strings"),
        (args.body.is_some(), "--body"),
        (args.friction.is_some(), "--friction"),
        (args.output_mode.is_some(), "--output-mode"),
        (args.sample_rate.is_some(), "--sample-rate"),
        (args.tail_s.is_some(), "--tail-s"),
        (args.impulse_response.is_some(), "--impulse-response"),
    ]
    .into_iter()
    .find(|&(given, _)| given)
    .map(|(_, flag)| flag)
}

/// The instrument and output of a MIDI file, from the flags (checked, exit 2).
fn midi_setup(args: &RenderArgs) -> Result<PerformanceSetup> {
    let strings =
        crate::input::resolve_set(args.strings.as_deref().unwrap_or(MIDI_DEFAULT_STRINGS))?;
    let body = crate::input::BodyArgs {
        body: args
            .body
            .clone()
            .unwrap_or_else(|| MIDI_DEFAULT_BODY.to_owned()),
        body_file: None,
    }
    .resolve()?;
    let friction_name = args.friction.as_deref().unwrap_or(MIDI_DEFAULT_FRICTION);
    let kind = rosin::score::friction_kind_by_name(friction_name).ok_or_else(|| {
        let names: Vec<&str> = rosin::score::FRICTION_MODELS
            .iter()
            .map(|(n, _)| *n)
            .collect();
        InputError::option(
            "--friction",
            format!(
                "unknown friction model `{}`; valid: {}",
                rosin::util::shown::text(friction_name),
                names.join(", ")
            ),
        )
    })?;
    let mode = match &args.output_mode {
        None => rosin::output::OutputMode::Radiated,
        Some(name) => rosin::output::OutputMode::by_name(name).ok_or_else(|| {
            let names: Vec<&str> = rosin::output::OutputMode::ALL
                .iter()
                .map(|m| m.name())
                .collect();
            InputError::option(
                "--output-mode",
                format!(
                    "unknown output mode `{}`; valid: {}",
                    rosin::util::shown::text(name),
                    names.join(", ")
                ),
            )
        })?,
    };
    let rate = args
        .sample_rate
        .unwrap_or(f64::from(MIDI_DEFAULT_SAMPLE_RATE));
    let (lo, hi) = SAMPLE_RATE_RANGE_HZ;
    crate::input::ensure_option(
        rate >= lo && rate <= hi && rate.fract() == 0.0,
        "--sample-rate",
        || {
            format!(
                "must be a whole number of Hz in {lo}..={hi}, got {}",
                rosin::util::shown::num(rate)
            )
        },
    )?;
    let musician = rosin::player::PlayerConfig::new(rate).engine;
    let impulse_response = match &args.impulse_response {
        Some(path) => Some(
            ImpulseResponse::from_wav(path, rate).map_err(|e| InputError {
                path: Some(path.clone()),
                line: None,
                key: None,
                message: e.to_string(),
            })?,
        ),
        None => None,
    };
    Ok(PerformanceSetup {
        sample_rate_hz: rate,
        instrument: InstrumentSpec {
            strings,
            body_name: body.name,
            body_modes: body.modes,
            friction: FrictionConfig {
                kind,
                ..FrictionConfig::default()
            },
            // The Player's musician defaults.
            stiffness: musician.stiffness,
            finger_stopped: musician.finger_stopped,
            torsion: musician.torsion,
        },
        output: OutputSpec {
            mode,
            gain_db: 0.0,
            impulse_response,
        },
    })
}

/// `rosin render FILE.mid`: flags and file checked (exit 2) before anything is written.
fn run_midi(args: &RenderArgs) -> Result<()> {
    let setup = midi_setup(args)?;
    let tail_s = args.tail_s.unwrap_or(MIDI_DEFAULT_TAIL_S);
    crate::input::ensure_option(
        tail_s.is_finite() && (0.0..=MAX_TAIL_S).contains(&tail_s),
        "--tail-s",
        || {
            format!(
                "must be 0..={MAX_TAIL_S} s, got {}",
                rosin::util::shown::num(tail_s)
            )
        },
    )?;
    let bytes = std::fs::read(&args.score)
        .with_context(|| format!("cannot read the MIDI file `{}`", args.score.display()))?;
    let midi = rosin::midi_file::read_smf(&bytes, &args.score).map_err(InputError::from)?;
    let duration_s = midi.end_s + tail_s;
    if !(duration_s > 0.0 && duration_s <= MAX_DURATION_S) {
        return Err(InputError {
            path: Some(args.score.clone()),
            line: None,
            key: None,
            message: format!(
                "the file lasts {:.3} s (+ {} s tail): a render must be above 0 s and at most {MAX_DURATION_S} s",
                midi.end_s,
                rosin::util::shown::num(tail_s)
            ),
        }
        .into());
    }
    run_performance(args, &setup, &midi.events, duration_s)
}

/// The Player for `setup`, with its impulse response handed in before anything plays (as
/// a plugin would, off the audio thread).
fn player(setup: &PerformanceSetup) -> Result<Box<dyn PerformanceSink>> {
    let mut player = rosin::player::Player::new(&setup.player_config());
    if let Some(ir) = &setup.output.impulse_response {
        let mut ir = ir.clone();
        ir.normalize_loudness();
        let convolver = Convolver::new(&ir, rosin::render::PERFORMANCE_BLOCK);
        drop(player.set_impulse_response(Some(convolver)));
    }
    Ok(Box::new(player))
}

/// Play `events` for `duration_s`, fade the end out, and write the stereo WAV (and
/// probes).
fn run_performance(
    args: &RenderArgs,
    setup: &PerformanceSetup,
    events: &[(f64, Event)],
    duration_s: f64,
) -> Result<()> {
    let mut sink = player(setup)?;
    let mut rendered: RenderedPerformance = rosin::render::render_performance(
        sink.as_mut(),
        events,
        setup.sample_rate_hz,
        duration_s,
        args.probes.is_some(),
    );
    rendered.fade_out_end();
    let (mut left, mut right) = (rendered.left, rendered.right);
    if let Some(i) = left.iter().chain(&right).position(|x| !x.is_finite()) {
        bail!("the render produced a non-finite sample at index {i}; nothing written");
    }
    if args.normalize {
        normalize_stereo(&mut left, &mut right);
    }
    let sample_rate = setup.sample_rate_hz as u32;
    let wav = write_wav_stereo(&args.output, &left, &right, sample_rate)?;
    let csv = match (&args.probes, &rendered.probes) {
        (Some(path), Some(probes)) => Some(write_probes(
            path,
            probes,
            left.len(),
            setup.sample_rate_hz,
        )?),
        _ => None,
    };
    let (pending, writer) = wav;
    pending.commit(writer)?;
    if let Some((pending, writer)) = csv {
        pending.commit(writer)?;
    }
    let both: Vec<f32> = left.iter().chain(&right).copied().collect();
    report(args, duration_s, sample_rate, &both);
    Ok(())
}

/// Read and parse the score: an unreadable file is an I/O error (exit 1); text that is
/// not UTF-8 or not a valid score is a [`ScoreError`] (exit 2).
fn read_score(path: &Path) -> Result<Score> {
    let bytes = std::fs::read(path)
        .with_context(|| format!("cannot read the score `{}`", path.display()))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let valid = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..valid]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1;
        ScoreError {
            path: path.to_path_buf(),
            line: Some(line),
            key: None,
            message: "the score is not valid UTF-8 text".into(),
        }
    })?;
    Ok(parse_score(&text, path)?)
}

/// Scale both channels by one gain so that their joint peak is [`NORMALIZE_PEAK`].
fn normalize_stereo(left: &mut [f32], right: &mut [f32]) {
    let peak = left
        .iter()
        .chain(right.iter())
        .fold(0.0_f32, |m, x| m.max(x.abs()));
    if peak > 0.0 {
        let gain = NORMALIZE_PEAK / peak;
        left.iter_mut()
            .chain(right.iter_mut())
            .for_each(|x| *x *= gain);
    }
}

/// Write `left`/`right` as a stereo 32-bit float WAV to a temporary beside `path`.
fn write_wav_stereo(
    path: &Path,
    left: &[f32],
    right: &[f32],
    sample_rate: u32,
) -> Result<(PendingFile, std::io::BufWriter<std::fs::File>)> {
    let (pending, mut writer) = PendingFile::create(path)?;
    let spec = hound::WavSpec {
        channels: 2,
        sample_rate,
        bits_per_sample: 32,
        sample_format: hound::SampleFormat::Float,
    };
    let context = || format!("cannot write the WAV `{}`", path.display());
    let mut wav = hound::WavWriter::new(&mut writer, spec).with_context(context)?;
    for (&l, &r) in left.iter().zip(right) {
        wav.write_sample(l).with_context(context)?;
        wav.write_sample(r).with_context(context)?;
    }
    wav.finalize().with_context(context)?;
    Ok((pending, writer))
}

/// Scale `audio` in place so that its peak magnitude is [`NORMALIZE_PEAK`].
fn normalize(audio: &mut [f32]) {
    let peak = audio.iter().fold(0.0_f32, |m, x| m.max(x.abs()));
    if peak > 0.0 {
        let gain = NORMALIZE_PEAK / peak;
        audio.iter_mut().for_each(|x| *x *= gain);
    }
}

/// Write `audio` as a mono 32-bit float WAV to a temporary beside `path`.
fn write_wav(
    path: &Path,
    audio: &[f32],
    sample_rate: u32,
) -> Result<(PendingFile, std::io::BufWriter<std::fs::File>)> {
    let (pending, mut writer) = PendingFile::create(path)?;
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate,
        bits_per_sample: 32,
        sample_format: hound::SampleFormat::Float,
    };
    let context = || format!("cannot write the WAV `{}`", path.display());
    let mut wav = hound::WavWriter::new(&mut writer, spec).with_context(context)?;
    for &x in audio {
        wav.write_sample(x).with_context(context)?;
    }
    wav.finalize().with_context(context)?;
    Ok((pending, writer))
}

/// Write the probe CSV, one row per audio sample, to a temporary beside `path`. A probe
/// channel shorter than the audio leaves its later cells empty (with a warning). Times are
/// written to the nanosecond, the probe values in Rust's shortest round-trip form.
fn write_probes(
    path: &Path,
    p: &Probes,
    n: usize,
    sample_rate_hz: f64,
) -> Result<(PendingFile, std::io::BufWriter<std::fs::File>)> {
    let (pending, mut w) = PendingFile::create(path)?;
    let lengths = [
        p.bridge_force_n.len(),
        p.bow_velocity_mps.len(),
        p.friction_force_n.len(),
        p.stuck.len(),
        p.temperature_k.len(),
    ];
    if lengths.iter().any(|&len| len < n) {
        eprintln!(
            "warning: the renderer gave fewer probe samples than audio samples ({lengths:?} < {n}); \
             the missing cells of `{}` are left empty",
            path.display()
        );
    }
    let context = || format!("cannot write the probes `{}`", path.display());
    writeln!(w, "{PROBES_HEADER}").with_context(context)?;
    let dt = 1.0 / sample_rate_hz;
    let cell = |v: Option<&f64>| v.map(|x| x.to_string()).unwrap_or_default();
    for i in 0..n {
        let stuck = p
            .stuck
            .get(i)
            .map(|&s| if s { "1" } else { "0" })
            .unwrap_or("");
        writeln!(
            w,
            "{:.9},{},{},{},{},{}",
            i as f64 * dt,
            cell(p.bridge_force_n.get(i)),
            cell(p.bow_velocity_mps.get(i)),
            cell(p.friction_force_n.get(i)),
            stuck,
            cell(p.temperature_k.get(i)),
        )
        .with_context(context)?;
    }
    Ok((pending, w))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalize_sets_the_peak_and_keeps_silence() {
        let mut a = [0.0, -0.5, 0.25];
        normalize(&mut a);
        assert!((a[1] + NORMALIZE_PEAK).abs() < 1e-7);
        assert!((20.0 * (a[1].abs() as f64).log10() + 1.0).abs() < 1e-5);
        let mut s = [0.0_f32; 4];
        normalize(&mut s);
        assert_eq!(s, [0.0; 4]);
    }
}
