//! `rosin render SCORE.toml -o OUT.wav [--probes OUT.csv] [--normalize]`: a score rendered
//! offline by [`rosin::render::render`] to a mono 32-bit float WAV and, optionally, the
//! probe channels as CSV. The score format is in `docs/score-format.md`.
//!
//! Nothing is written unless the score is valid, and each output file appears whole or
//! not at all (see [`crate::output`]).

use crate::output::PendingFile;
use anyhow::{Context, Result, bail};
use clap::Args;
use rosin::render::{Probes, Rendered};
use rosin::score::{Score, ScoreError, parse_score};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Peak level of `--normalize`: −1 dBFS = 10^(−1/20).
const NORMALIZE_PEAK: f32 = 0.891_250_94;

/// The probe CSV header (one column per [`Probes`] channel, after the time).
pub const PROBES_HEADER: &str =
    "time_s,bridge_force_n,bow_velocity_mps,friction_force_n,stuck,temperature_k";

/// Arguments of `rosin render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The score (TOML; see docs/score-format.md).
    #[arg(value_name = "SCORE.toml")]
    pub score: PathBuf,
    /// Output WAV: mono, 32-bit float, at the score's sample rate.
    #[arg(short = 'o', long = "output", value_name = "OUT.wav")]
    pub output: PathBuf,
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
    let score = read_score(&args.score)?;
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
        Some(path) => Some(write_probes(path, &rendered, score.sample_rate_hz)?),
        None => None,
    };
    let (pending, writer) = wav;
    pending.commit(writer)?;
    if let Some((pending, writer)) = csv {
        pending.commit(writer)?;
    }

    let peak = audio.iter().fold(0.0_f32, |m, x| m.max(x.abs()));
    let level = if peak > 0.0 {
        format!("peak {:.1} dBFS", 20.0 * peak.log10())
    } else {
        "silent".to_owned()
    };
    println!(
        "rendered {} s at {sample_rate} Hz to {} ({level}){}",
        score.duration_s,
        args.output.display(),
        args.probes
            .as_ref()
            .map(|p| format!(", probes to {}", p.display()))
            .unwrap_or_default()
    );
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
    rendered: &Rendered,
    sample_rate_hz: f64,
) -> Result<(PendingFile, std::io::BufWriter<std::fs::File>)> {
    let (pending, mut w) = PendingFile::create(path)?;
    let n = rendered.audio.len();
    let p: &Probes = &rendered.probes;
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
