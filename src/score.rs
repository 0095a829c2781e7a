//! The offline score format (TOML) and its validation.
//!
//! STUB: the parser is being written; the types below are the agreed interface.

use crate::body::Mode;
use crate::bow::FrictionConfig;
use crate::string::StringSet;
use std::path::{Path, PathBuf};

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
}

/// A validated score.
#[derive(Debug, Clone, PartialEq)]
pub struct Score {
    /// Output sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Length of the render, s.
    pub duration_s: f64,
    /// The instrument.
    pub instrument: InstrumentSpec,
    /// The notes, sorted by start time.
    pub notes: Vec<Note>,
    /// The control lanes.
    pub controls: ControlLanes,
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

/// Parse and validate score text read from `path` (used in error messages).
pub fn parse_score(_text: &str, path: &Path) -> Result<Score, ScoreError> {
    Err(ScoreError {
        path: path.into(),
        line: None,
        key: None,
        message: "not implemented".into(),
    })
}
