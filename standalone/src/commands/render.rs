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
//! The render streams to its files as it is computed ([`stream`]): memory does not grow
//! with the duration. Inputs are bounded before they are parsed ([`MAX_INPUT_BYTES`], and
//! the score's note limit). Nothing is written unless the score is valid and the outputs
//! are distinct files other than the inputs ([`crate::io::output::check_paths`]), and each
//! output file appears whole or not at all (see [`crate::io::output`]).

use crate::io::error::InputError;
use anyhow::{Context, Result};
use clap::Args;
use rosin::output::{Convolver, ImpulseResponse};
use rosin::performer::Event;
use rosin::render::{EndFade, PerformanceSetup, PerformanceSink};
use rosin::score::{
    DEFAULT_TAIL_S, InstrumentSpec, MAX_DURATION_S, MAX_TAIL_S, OutputSpec, SAMPLE_RATE_RANGE_HZ,
    Score, ScoreError, ScoreKind, parse_score,
};
use std::io::Read;
use std::path::{Path, PathBuf};
use stream::RenderFiles;

pub mod stream;

/// Largest score or MIDI file `rosin render` reads, bytes (16 MiB): far above any real
/// score, and what keeps a wrong file (`/dev/zero`, a recording) from being read whole.
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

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
    /// MIDI files only: dynamics mode, off, cc11, cc1, breath or pressure (one controller
    /// drives bow speed, force and β; a score gives it as `[bowing] dynamics`)
    /// [default: off].
    #[arg(long, value_name = "MODE")]
    pub dynamics: Option<String>,
    /// MIDI files only: spiccato strokes per second [default: four a beat of the file's
    /// starting tempo; 8 for an SMPTE file].
    #[arg(long, value_name = "HZ")]
    pub spiccato_rate_hz: Option<f64>,
    /// MIDI files only: tremolo strokes per second [default: 12].
    #[arg(long, value_name = "HZ")]
    pub tremolo_rate_hz: Option<f64>,
    /// Also write the probe channels at the audio rate as CSV.
    #[arg(long, value_name = "OUT.csv")]
    pub probes: Option<PathBuf>,
    /// Scale the audio so that its peak is at −1 dBFS (silence stays silent).
    #[arg(long)]
    pub normalize: bool,
    /// MIDI files only: vibrato and tuning (issue 15).
    #[command(flatten)]
    pub pitch: crate::io::pitch_args::PitchArgs,
}

/// Run `rosin render`. A malformed score is returned as a [`ScoreError`] inside the
/// [`anyhow::Error`], which `main` turns into exit code 2.
pub fn run(args: &RenderArgs) -> Result<()> {
    check_paths(args)?;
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
    // Research: the bridge force (DC blocked) through `render_to`, which also fades the end.
    let sample_rate = score.sample_rate_hz as u32;
    let mut files =
        RenderFiles::create(&args.output, args.probes.as_deref(), 1, sample_rate, None)?;
    rosin::render::render_to(&score, &mut files)?;
    let peak = files.finish(args.normalize)?;
    report(args, score.render_duration_s(), sample_rate, peak);
    Ok(())
}

/// The outputs are distinct files, none of them the score, the MIDI file or the impulse
/// response (exit 2 before anything is read or written).
fn check_paths(args: &RenderArgs) -> Result<(), InputError> {
    crate::io::output::check_paths(
        &[
            ("SCORE", Some(&args.score)),
            ("--impulse-response", args.impulse_response.as_deref()),
            ("--scala", args.pitch.scala.as_deref()),
            ("--kbm", args.pitch.kbm.as_deref()),
        ],
        &[
            ("-o", Some(&args.output)),
            ("--probes", args.probes.as_deref()),
        ],
    )
}

/// Print what was written.
fn report(args: &RenderArgs, duration_s: f64, sample_rate: u32, peak: f32) {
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
        (args.dynamics.is_some(), "--dynamics"),
        (args.spiccato_rate_hz.is_some(), "--spiccato-rate-hz"),
        (args.tremolo_rate_hz.is_some(), "--tremolo-rate-hz"),
    ]
    .into_iter()
    .find(|&(given, _)| given)
    .map(|(_, flag)| flag)
    .or(args.pitch.given())
}

/// The instrument and output of a MIDI file, from the flags (checked, exit 2).
fn midi_setup(args: &RenderArgs) -> Result<PerformanceSetup> {
    let strings =
        crate::io::input::resolve_set(args.strings.as_deref().unwrap_or(MIDI_DEFAULT_STRINGS))?;
    let body = crate::io::input::BodyArgs {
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
    crate::io::input::ensure_option(
        rate >= lo && rate <= hi && rate.fract() == 0.0,
        "--sample-rate",
        || {
            format!(
                "must be a whole number of Hz in {lo}..={hi}, got {}",
                rosin::util::shown::num(rate)
            )
        },
    )?;
    let impulse_response = match &args.impulse_response {
        Some(path) => Some(
            ImpulseResponse::from_wav(path, rate)
                .map_err(|e| InputError::file(path, e.to_string()))?,
        ),
        None => None,
    };
    Ok(PerformanceSetup {
        sample_rate_hz: rate,
        instrument: InstrumentSpec::musician(strings, body.name, body.modes, kind, rate),
        output: OutputSpec {
            mode,
            gain_db: 0.0,
            impulse_response,
        },
        pitch: args.pitch.resolve()?,
        bowing: midi_bowing(args)?,
    })
}

/// The `--dynamics`, `--spiccato-rate-hz` and `--tremolo-rate-hz` of a MIDI file (checked,
/// exit 2).
fn midi_bowing(args: &RenderArgs) -> Result<rosin::score::BowingSpec> {
    use rosin::performer::articulation::{SPICCATO_RATE_RANGE_HZ, TREMOLO_RATE_RANGE_HZ};
    use rosin::performer::dynamics::DynamicsMode;
    let mut bowing = rosin::score::BowingSpec::default();
    if let Some(name) = &args.dynamics {
        bowing.dynamics = DynamicsMode::by_name(name).ok_or_else(|| {
            let names: Vec<&str> = DynamicsMode::ALL.iter().map(|m| m.name()).collect();
            InputError::option(
                "--dynamics",
                format!(
                    "unknown dynamics mode `{}`; valid: {}",
                    rosin::util::shown::text(name),
                    names.join(", ")
                ),
            )
        })?;
    }
    for (value, flag, (lo, hi), field) in [
        (
            args.spiccato_rate_hz,
            "--spiccato-rate-hz",
            SPICCATO_RATE_RANGE_HZ,
            &mut bowing.stroke_rates.spiccato_rate_hz,
        ),
        (
            args.tremolo_rate_hz,
            "--tremolo-rate-hz",
            TREMOLO_RATE_RANGE_HZ,
            &mut bowing.stroke_rates.tremolo_rate_hz,
        ),
    ] {
        if let Some(v) = value {
            crate::io::input::ensure_option(v.is_finite() && (lo..=hi).contains(&v), flag, || {
                format!(
                    "must be {lo}..={hi} strokes/s, got {}",
                    rosin::util::shown::num(v)
                )
            })?;
            *field = v;
        }
    }
    Ok(bowing)
}

/// `rosin render FILE.mid`: flags and file checked (exit 2) before anything is written.
fn run_midi(args: &RenderArgs) -> Result<()> {
    let setup = midi_setup(args)?;
    let tail_s = args.tail_s.unwrap_or(MIDI_DEFAULT_TAIL_S);
    crate::io::input::ensure_option(
        tail_s.is_finite() && (0.0..=MAX_TAIL_S).contains(&tail_s),
        "--tail-s",
        || {
            format!(
                "must be 0..={MAX_TAIL_S} s, got {}",
                rosin::util::shown::num(tail_s)
            )
        },
    )?;
    let bytes = read_bounded(&args.score, "MIDI file")?;
    let midi = rosin::midi_file::read_smf(&bytes, &args.score).map_err(InputError::from)?;
    // Spiccato on the file's tempo (four strokes a beat) unless a rate is given.
    let mut setup = setup;
    if args.spiccato_rate_hz.is_none()
        && let Some(bpm) = midi.tempo_bpm
    {
        setup.bowing.stroke_rates.spiccato_rate_hz =
            rosin::performer::articulation::spiccato_rate_from_tempo(bpm);
    }
    let notes = midi
        .events
        .iter()
        .filter(|(_, e)| matches!(e, Event::NoteOn { .. }))
        .count();
    if notes > rosin::score::MAX_NOTES {
        return Err(InputError::file(
            &args.score,
            format!(
                "{notes} notes: a render takes at most {}",
                rosin::score::MAX_NOTES
            ),
        )
        .into());
    }
    let duration_s = midi.end_s + tail_s;
    if !(duration_s > 0.0 && duration_s <= MAX_DURATION_S) {
        return Err(InputError::file(
            &args.score,
            format!(
                "the file lasts {:.3} s (+ {} s tail): a render must be above 0 s and at most {MAX_DURATION_S} s",
                midi.end_s,
                rosin::util::shown::num(tail_s)
            ),
        )
        .into());
    }
    run_performance(args, &setup, &midi.events, duration_s)
}

/// The Player for `setup`, with its impulse response handed in before anything plays (as
/// a plugin would, off the audio thread).
fn player(setup: &PerformanceSetup) -> Result<Box<dyn PerformanceSink>> {
    let mut player = setup.player();
    if let Some(ir) = &setup.output.impulse_response {
        let mut ir = ir.clone();
        ir.normalize_loudness();
        let convolver = Convolver::new(&ir, rosin::render::PERFORMANCE_BLOCK);
        drop(player.set_impulse_response(Some(convolver)));
    }
    Ok(Box::new(player))
}

/// Play `events` for `duration_s`, streaming the stereo WAV (and probes) with the end
/// fade applied on the way.
fn run_performance(
    args: &RenderArgs,
    setup: &PerformanceSetup,
    events: &[(f64, Event)],
    duration_s: f64,
) -> Result<()> {
    let mut sink = player(setup)?;
    let rate = setup.sample_rate_hz;
    let fade = EndFade::new(rosin::render::performance_samples(duration_s, rate), rate);
    let sample_rate = rate as u32;
    let mut files = RenderFiles::create(
        &args.output,
        args.probes.as_deref(),
        2,
        sample_rate,
        Some(fade),
    )?;
    rosin::render::render_performance_to(sink.as_mut(), events, rate, duration_s, &mut files)?;
    let peak = files.finish(args.normalize)?;
    report(args, duration_s, sample_rate, peak);
    Ok(())
}

/// Read `path` whole if it is at most [`MAX_INPUT_BYTES`]: its size is checked first, and
/// the read stops past the limit (a device or pipe has no size), so a wrong file is refused
/// (exit 2) without being read. An unreadable file is an I/O error (exit 1).
pub fn read_bounded(path: &Path, what: &str) -> Result<Vec<u8>> {
    let too_big = || {
        InputError::file(
            path,
            format!(
                "the {what} is larger than {} MiB: not a {what} rosin can render",
                MAX_INPUT_BYTES >> 20
            ),
        )
    };
    let file = std::fs::File::open(path)
        .with_context(|| format!("cannot read the {what} `{}`", path.display()))?;
    let meta = file
        .metadata()
        .with_context(|| format!("cannot read the {what} `{}`", path.display()))?;
    if meta.is_file() && meta.len() > MAX_INPUT_BYTES {
        return Err(too_big().into());
    }
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .with_context(|| format!("cannot read the {what} `{}`", path.display()))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(too_big().into());
    }
    Ok(bytes)
}

/// Read and parse the score: an unreadable file is an I/O error (exit 1); a file over
/// [`MAX_INPUT_BYTES`], or text that is not UTF-8 or not a valid score, is malformed
/// (exit 2).
fn read_score(path: &Path) -> Result<Score> {
    let bytes = read_bounded(path, "score")?;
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
