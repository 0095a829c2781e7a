//! The offline score format (TOML) and its validation.
//!
//! A score is read in two passes. First serde turns the TOML into raw structs whose every
//! value is a [`toml::Spanned`], with `deny_unknown_fields` everywhere, so unknown keys and
//! wrong types are caught by the deserializer (its error carries a byte span, from which
//! the line and the dotted key are recovered). Then [`parse_score`] checks ranges, resolves
//! preset names, note names and string choices, and builds a [`Score`]; each check knows
//! its key and the value's span. Every failure is a [`ScoreError`] naming the file, the
//! 1-based line and the key. The format is documented in `docs/score-format.md`.
//!
//! ### Example
//! ```
//! use std::path::Path;
//! let score = rosin::score::parse_score(
//!     "duration_s = 1.0\n[[notes]]\nstart_s = 0.0\nend_s = 1.0\npitch = \"D3\"\n",
//!     Path::new("inline.toml"),
//! )
//! .unwrap();
//! assert_eq!(score.sample_rate_hz, 48_000.0);
//! assert_eq!(score.instrument.strings.strings[score.notes[0].string_idx].name, "D");
//! ```

use crate::body::Mode;
use crate::bow::{ContactLaw, FrictionConfig, FrictionKind};
use crate::engine::EngineConfig;
use crate::string::StringSet;
use crate::util::shown::num;
use std::fmt;
use std::path::{Path, PathBuf};
use toml::Spanned;

mod bowing;
mod instrument;
mod lanes;
mod limits;
mod locate;
mod names;
mod notes;
mod performance;
pub mod pitch;
mod pitch_tuning;
mod raw;

use lanes::parse_lane;
use locate::{Ctx, line_of, unit_suffix};
use raw::RawScore;

pub use bowing::{BowingSpec, TEMPO_RANGE_BPM};
pub use names::{midi_to_hz, note_name_to_hz, note_name_to_midi};
pub use performance::{
    ARTICULATIONS, Articulation, CC_BREATH, CC_EXPRESSION, CC_MODULATION, CC_PIZZ_SWITCH,
    CC_SUSTAIN, CC_TIMBRE, CONTROL_RATE_HZ, DEFAULT_VELOCITY, ExpressionLanes, GAIN_RANGE_DB,
    KEYSWITCH_ARCO, KEYSWITCH_PIZZ, OutputSpec, ScoreKind, performance_events,
};
pub use pitch_tuning::{PITCH_TUNINGS, PitchTuning};

/// A piecewise-linear control lane: (time s, value) points, sorted by time; constant
/// before the first and after the last point.
#[derive(Debug, Clone, PartialEq)]
pub struct Lane {
    /// Breakpoints (t_s, value), strictly increasing in t_s, at least one.
    pub points: Vec<(f64, f64)>,
}

impl Lane {
    /// A constant lane.
    pub fn constant(value: f64) -> Self {
        Self {
            points: vec![(0.0, value)],
        }
    }

    /// The lane's value at time `t_s` (linear interpolation between breakpoints).
    pub fn value_at(&self, t_s: f64) -> f64 {
        let p = &self.points;
        if t_s <= p[0].0 {
            return p[0].1;
        }
        let i = p.partition_point(|&(t, _)| t <= t_s);
        if i >= p.len() {
            return p[p.len() - 1].1;
        }
        let (t0, v0) = p[i - 1];
        let (t1, v1) = p[i];
        v0 + (v1 - v0) * (t_s - t0) / (t1 - t0)
    }
}

/// The bowing control lanes of a score.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlLanes {
    /// Normal bow force F_b, N.
    pub bow_force_n: Lane,
    /// Bow speed v_b, m/s.
    pub bow_speed_mps: Lane,
    /// Bow position β.
    pub beta: Lane,
}

/// One note: the chosen string is stopped at `pitch_hz` and bowed from `start_s` to `end_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct Note {
    /// Start, s.
    pub start_s: f64,
    /// End (bow lifts), s.
    pub end_s: f64,
    /// Sounding pitch, Hz.
    pub pitch_hz: f64,
    /// Index of the string in the instrument's set.
    pub string_idx: usize,
    /// The score named the string (`string = "D"`); otherwise it is the automatic choice.
    pub string_forced: bool,
    /// The MIDI key nearest the pitch (`None` outside 0..=127, which only a research score
    /// allows).
    pub key: Option<u8>,
    /// Pitch minus the key, semitones (non-zero only for a pitch given in Hz; a performed
    /// score sends it as a NoteTuning).
    pub tuning_semitones: f64,
    /// Strike velocity, (0, 1] ([`DEFAULT_VELOCITY`] unless given; performed scores).
    pub velocity: f64,
    /// Bowed or plucked (performed scores).
    pub articulation: Articulation,
    /// Played as a natural or artificial harmonic (performed scores; `harmonic`).
    pub harmonic: crate::performer::harmonics::HarmonicMode,
}

/// The instrument of a score, resolved from preset names.
#[derive(Debug, Clone, PartialEq)]
pub struct InstrumentSpec {
    /// The string set.
    pub strings: &'static StringSet,
    /// Name of the body (preset name or file).
    pub body_name: String,
    /// The body's modes.
    pub body_modes: Vec<Mode>,
    /// Friction law and contact.
    pub friction: FrictionConfig,
    /// Bending stiffness on.
    pub stiffness: bool,
    /// Finger-stopped damping (η_F × 3) on stopped notes.
    pub finger_stopped: bool,
    /// Torsional waves on (§1.2, §3.1; the engine then runs at ≥ 192 kHz, §5.4).
    pub torsion: bool,
}

impl InstrumentSpec {
    /// `strings` on a body with friction law `kind` (its default curve, contact, hair and
    /// memory) and the Player's musician defaults for the rest (stiffness, finger-stopped
    /// damping, torsion of [`crate::player::PlayerConfig::new`]): the instrument a MIDI
    /// file is played with (`rosin render FILE.mid`, the Python `render_midi` and
    /// `Player`).
    pub fn musician(
        strings: &'static StringSet,
        body_name: String,
        body_modes: Vec<Mode>,
        kind: FrictionKind,
        sample_rate_hz: f64,
    ) -> Self {
        let musician = crate::player::PlayerConfig::new(sample_rate_hz).engine;
        Self {
            strings,
            body_name,
            body_modes,
            friction: FrictionConfig {
                kind,
                ..FrictionConfig::default()
            },
            stiffness: musician.stiffness,
            finger_stopped: musician.finger_stopped,
            torsion: musician.torsion,
        }
    }
}

impl InstrumentSpec {
    /// The engine configuration of this instrument at `sample_rate_hz`, on the engine's
    /// defaults for the rest ([`EngineConfig::new`]: smoothing, block size).
    pub fn engine_config(&self, sample_rate_hz: f64) -> EngineConfig {
        EngineConfig {
            string_set: self.strings,
            body_modes: self.body_modes.clone(),
            friction: self.friction,
            stiffness: self.stiffness,
            finger_stopped: self.finger_stopped,
            torsion: self.torsion,
            ..EngineConfig::new(sample_rate_hz)
        }
    }
}

/// A validated score.
#[derive(Debug, Clone, PartialEq)]
pub struct Score {
    /// Output sample rate, Hz.
    pub sample_rate_hz: f64,
    /// The score's length, s: the end of its lanes; the render lasts
    /// [`Self::render_duration_s`].
    pub duration_s: f64,
    /// Release rendered after the score's end, s (`tail_s`; [`DEFAULT_TAIL_S`] in a
    /// performed score). `None` only in a research score without the key: its render is
    /// then exactly `duration_s` long.
    pub tail_s: Option<f64>,
    /// The instrument.
    pub instrument: InstrumentSpec,
    /// The notes, sorted by start time.
    pub notes: Vec<Note>,
    /// Research (with `[controls]`) or performed.
    pub kind: ScoreKind,
    /// The bowing lanes of a research score (the defaults, constant, for a performed one).
    pub controls: ControlLanes,
    /// The expression lanes of a performed score (all `None` for a research one).
    pub expression: ExpressionLanes,
    /// The `[output]` table of a performed score (defaults for a research one).
    pub output: OutputSpec,
    /// How a research score's notes are stopped: sounding their pitch (the default) or at
    /// the free string's length for it (`tuning = "exact-length"`).
    pub tuning: PitchTuning,
    /// A performed score's `[vibrato]` and `[temperament]` (defaults when absent).
    pub pitch: pitch::ScorePitch,
    /// The `[bowing]` table of a performed score (defaults otherwise).
    pub bowing: BowingSpec,
}

impl Score {
    /// Length of the render, s: `duration_s` or, when the last note ends later, that end,
    /// plus [`Self::tail_s`] — max(`duration_s`, last note end) + `tail_s`, as a MIDI file
    /// renders to its last event plus `--tail-s`. A research score without `tail_s`
    /// renders exactly `duration_s` (notes running past it are cut off), as a study
    /// expects. Every render ends with a short fade ([`crate::render::END_FADE_S`]).
    pub fn render_duration_s(&self) -> f64 {
        match self.tail_s {
            None => self.duration_s,
            Some(tail_s) => {
                let last_end = self.notes.iter().map(|n| n.end_s).fold(0.0, f64::max);
                self.duration_s.max(last_end) + tail_s
            }
        }
    }
}

/// A score error, naming the file, line and key.
#[derive(Debug, Clone, PartialEq)]
pub struct ScoreError {
    /// The score file.
    pub path: PathBuf,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// The offending key (dotted path), when known.
    pub key: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ScoreError {
    /// `FILE:LINE: key `x.y`: message`, leaving out the parts that are unknown.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if let Some(key) = &self.key {
            write!(f, ": key `{key}`")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ScoreError {}

// ---------------------------------------------------------------------------------------
// Limits and defaults
// ---------------------------------------------------------------------------------------

/// Default output sample rate, Hz.
pub const DEFAULT_SAMPLE_RATE_HZ: f64 = 48_000.0;
/// Accepted output sample rates, Hz.
pub const SAMPLE_RATE_RANGE_HZ: (f64, f64) = (8_000.0, 384_000.0);
/// Longest score (`duration_s`, and the last note's end when a tail follows it), s.
pub const MAX_DURATION_S: f64 = 600.0;
/// Most notes a score may hold (refused before the TOML is parsed: see `limits.rs`).
pub const MAX_NOTES: usize = 100_000;
/// Default `tail_s` of a performed score (and of `rosin render FILE.mid --tail-s`), s.
pub const DEFAULT_TAIL_S: f64 = 2.0;
/// Longest `tail_s` (and `--tail-s`), s.
pub const MAX_TAIL_S: f64 = 60.0;
/// Default string set.
pub const DEFAULT_STRINGS: &str = "cello";
/// Default body preset.
pub const DEFAULT_BODY: &str = "cello";
/// Default friction model.
pub const DEFAULT_FRICTION: &str = "friction-curve";
/// Default friction curve.
pub const DEFAULT_FRICTION_CURVE: &str = "fc-h";
/// The friction-curve names accepted by [`crate::bow::FrictionCurve::by_name`].
pub const FRICTION_CURVE_NAMES: &[&str] = &["fc-h", "fc-sw", "fc-wg"];

/// The friction models a score can name, with the law each selects: the friction curve
/// (§3.2–3.3) and the original (§4.4) and enhanced (§4.5) thermal models.
pub const FRICTION_MODELS: &[(&str, FrictionKind)] = &[
    ("friction-curve", FrictionKind::Curve),
    ("thermal-original", FrictionKind::ThermalOriginal),
    ("thermal-enhanced", FrictionKind::ThermalEnhanced),
];

/// The contact laws a score's `[contact] law` can name (§3.4, §4.6).
pub const CONTACT_LAWS: &[(&str, ContactLaw)] = &[
    ("coulomb", ContactLaw::Coulomb),
    ("hertz", ContactLaw::Hertz),
];
/// Accepted `[contact] area_scale` (multiplier on the footprint area, inclusive). `[S0]`
/// varies it by ×2 and ×½ (§9.5 T-SIM-3); a decade either way is allowed.
pub const AREA_SCALE_RANGE: (f64, f64) = (0.1, 10.0);
/// Accepted `[contact] aspect_ratio` q = b/a (inclusive). `[S0]` uses 1, 3 and 9.
pub const ASPECT_RATIO_RANGE: (f64, f64) = (0.1, 20.0);
/// Accepted `[contact] rosin_thickness_m` δ, m (inclusive): 0.05 µm to 100 µm around the
/// 1 µm default (§8.3; `[S0]` varies it by ×2 and ×½).
pub const ROSIN_THICKNESS_RANGE_M: (f64, f64) = (5e-8, 1e-4);

/// Check the `[contact]` values a study takes against [`AREA_SCALE_RANGE`],
/// [`ASPECT_RATIO_RANGE`] and [`ROSIN_THICKNESS_RANGE_M`]: the message of the first one out
/// of its range (or not finite), "NAME V: must be from LO to HI". `names` are the caller's
/// spellings of the area scale, the aspect ratio and the rosin thickness (the CLI's
/// `--contact-area-scale`, Python's `contact_area_scale`, …).
pub fn check_contact_ranges(
    names: [&str; 3],
    area_scale: f64,
    aspect_ratio: f64,
    rosin_thickness_m: f64,
) -> Result<(), String> {
    let values = [area_scale, aspect_ratio, rosin_thickness_m];
    let ranges = [
        AREA_SCALE_RANGE,
        ASPECT_RATIO_RANGE,
        ROSIN_THICKNESS_RANGE_M,
    ];
    for ((name, v), (lo, hi)) in names.into_iter().zip(values).zip(ranges) {
        if !(v >= lo && v <= hi) {
            return Err(format!(
                "{name} {}: must be from {} to {}",
                num(v),
                num(lo),
                num(hi)
            ));
        }
    }
    Ok(())
}

/// Default bow force, N.
pub const DEFAULT_BOW_FORCE_N: f64 = 0.8;
/// Default bow speed, m/s.
pub const DEFAULT_BOW_SPEED_MPS: f64 = 0.1;
/// Default bow position β.
pub const DEFAULT_BETA: f64 = 0.1;
/// Accepted bow force, N (inclusive).
pub const BOW_FORCE_RANGE_N: (f64, f64) = (0.0, 20.0);
/// Accepted bow speed, m/s (inclusive; negative is an up-bow).
pub const BOW_SPEED_RANGE_MPS: (f64, f64) = (-5.0, 5.0);
/// Accepted β: from 0.005 inclusive up to 0.5 exclusive (the bow must not sit at or past
/// the middle of the string).
pub const BETA_RANGE: (f64, f64) = (0.005, 0.5);
/// Highest pitch a note may ask for, Hz.
pub const MAX_PITCH_HZ: f64 = 20_000.0;
/// Tolerance on "at or above the open string": 1 cent, as a frequency ratio 2^(1/1200).
const ONE_CENT: f64 = 1.000_577_789_506_554_9;

/// The friction law named `name` (case-insensitive), from [`FRICTION_MODELS`].
pub fn friction_kind_by_name(name: &str) -> Option<FrictionKind> {
    FRICTION_MODELS
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name))
        .map(|&(_, k)| k)
}

// ---------------------------------------------------------------------------------------
// Parsing and validation
// ---------------------------------------------------------------------------------------

/// Read the score file at `path` and parse it with [`parse_score`]. A file that cannot be
/// read gives a [`ScoreError`] with no line or key (callers that must tell I/O failures
/// from bad scores, like `rosin render`, read the file themselves).
pub fn load_score(path: &Path) -> Result<Score, ScoreError> {
    let text = std::fs::read_to_string(path).map_err(|e| ScoreError {
        path: path.to_path_buf(),
        line: None,
        key: None,
        message: format!("cannot read the score: {e}"),
    })?;
    parse_score(&text, path)
}

/// Parse and validate score text read from `path` (used in error messages).
pub fn parse_score(text: &str, path: &Path) -> Result<Score, ScoreError> {
    let cx = Ctx { text, path };
    limits::check_note_count(&cx)?;
    let raw: RawScore = toml::from_str(text).map_err(|e| cx.toml_error(&e))?;

    let sample_rate_hz = parse_sample_rate(&cx, raw.sample_rate.as_ref())?;
    let duration_s = parse_duration(&cx, raw.duration_s.as_ref())?;

    let kind = performance::score_kind(&cx, &raw)?;
    let tail_s = match &raw.tail_s {
        Some(v) => Some(cx.number_in(v, "tail_s", (0.0, MAX_TAIL_S), false, " s")?),
        None if kind == ScoreKind::Performed => Some(DEFAULT_TAIL_S),
        None => None,
    };
    let mut instrument = instrument::parse_instrument(&cx, raw.instrument.as_ref())?;
    instrument.friction.contact = instrument::parse_contact(&cx, raw.contact.as_ref())?;
    instrument.friction.memory = instrument::parse_memory(&cx, raw.contact.as_ref())?;
    let notes = notes::parse_notes(
        &cx,
        raw.notes.as_deref().unwrap_or(&[]),
        instrument.strings,
        duration_s,
        kind,
        tail_s.is_some(),
    )?;
    let controls = lanes::parse_controls(&cx, raw.controls.as_ref().map(Spanned::get_ref))?;
    let expression = performance::parse_expression(&cx, raw.expression.as_ref())?;
    let output = performance::parse_output(&cx, raw.output.as_ref(), sample_rate_hz)?;
    let tuning = pitch_tuning::parse_tuning(&cx, raw.tuning.as_ref(), kind)?;
    let pitch = pitch::parse_pitch(&cx, raw.vibrato.as_ref(), raw.temperament.as_ref(), kind)?;
    let bowing = bowing::parse_bowing(&cx, raw.bowing.as_ref())?;

    Ok(Score {
        sample_rate_hz,
        duration_s,
        tail_s,
        instrument,
        notes,
        kind,
        controls,
        expression,
        output,
        tuning,
        pitch,
        bowing,
    })
}

/// `sample_rate`: a whole number of Hz in [`SAMPLE_RATE_RANGE_HZ`] ([`DEFAULT_SAMPLE_RATE_HZ`]
/// when absent).
fn parse_sample_rate(cx: &Ctx<'_>, raw: Option<&Spanned<f64>>) -> Result<f64, ScoreError> {
    let Some(v) = raw else {
        return Ok(DEFAULT_SAMPLE_RATE_HZ);
    };
    let sr = cx.number_in(v, "sample_rate", SAMPLE_RATE_RANGE_HZ, false, " Hz")?;
    if sr.fract() != 0.0 {
        return Err(cx.err(
            Some(v.span()),
            "sample_rate",
            format!("{} Hz is not a whole number of Hz", num(sr)),
        ));
    }
    Ok(sr)
}

/// `duration_s` (required): above 0 and at most [`MAX_DURATION_S`].
fn parse_duration(cx: &Ctx<'_>, raw: Option<&Spanned<f64>>) -> Result<f64, ScoreError> {
    let Some(v) = raw else {
        return Err(cx.err(
            Some(0..0),
            "duration_s",
            "missing: give the length of the render in seconds",
        ));
    };
    let d = *v.get_ref();
    if !(d > 0.0 && d <= MAX_DURATION_S) {
        return Err(cx.err(
            Some(v.span()),
            "duration_s",
            format!(
                "{} s is out of range: must be above 0 s and at most {MAX_DURATION_S} s",
                num(d)
            ),
        ));
    }
    Ok(d)
}

/// "a, b, c" from a list of names.
fn list(names: impl Iterator<Item = &'static str>) -> String {
    names.collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests;
