//! The real-time engine: `new` (prepare) once, then `process` per block.
//!
//! STUB: the API below is fixed; the body is being written.

use crate::body::Mode;
use crate::bow::FrictionConfig;
use crate::controls::BowControls;
use crate::string::{StringSet, string_set};

/// Gain from bridge force (N) to the audio sample value: full scale at 4 N.
pub const OUTPUT_GAIN_PER_N: f32 = 0.25;

/// Everything fixed at prepare time.
#[derive(Debug, Clone, PartialEq)]
pub struct EngineConfig {
    /// Output (host) sample rate, Hz.
    pub output_rate_hz: f64,
    /// The instrument's strings.
    pub string_set: &'static StringSet,
    /// Bridge admittance modes (empty = rigid).
    pub body_modes: Vec<Mode>,
    /// Friction law of every bowed string.
    pub friction: FrictionConfig,
    /// Bending stiffness (dispersion) on.
    pub stiffness: bool,
    /// Finger-stopped damping (η_F × 3) on stopped notes.
    pub finger_stopped: bool,
    /// Control smoothing time constant, ms (0 = only per-block linear ramps).
    pub smoothing_ms: f64,
    /// Largest block `process` is called with.
    pub max_block: usize,
}

impl EngineConfig {
    /// The default instrument (cello strings, generic cello body, FC-H, stiffness on) at
    /// `output_rate_hz`.
    pub fn new(output_rate_hz: f64) -> Self {
        Self {
            output_rate_hz,
            string_set: string_set("cello").expect("built-in set"),
            body_modes: crate::body::body_preset("cello").expect("built-in body").modes.to_vec(),
            friction: FrictionConfig::default(),
            stiffness: true,
            finger_stopped: false,
            smoothing_ms: 5.0,
            max_block: 4096,
        }
    }
}

/// The engine.
#[derive(Debug)]
pub struct Engine {
    config: EngineConfig,
}

impl Engine {
    /// Prepare an engine. Allocates everything `process` needs.
    pub fn new(config: &EngineConfig) -> Self {
        Self { config: config.clone() }
    }

    /// Render `out.len()` mono samples (bridge force × [`OUTPUT_GAIN_PER_N`]), with the
    /// controls ramped from the previous block's targets to `controls`. Never allocates.
    pub fn process(&mut self, controls: &BowControls, out: &mut [f32]) {
        let _ = (controls, &self.config);
        out.fill(0.0);
    }

    /// Return to silence (strings at rest, bow lifted).
    pub fn reset(&mut self) {}

    /// Output latency of the decimation filter, in output samples.
    pub fn latency_samples(&self) -> usize {
        0
    }
}
