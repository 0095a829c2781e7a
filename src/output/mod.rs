//! The output stage (PHYSICS.md §2.5): from the bridge force to the stereo audio signal.
//!
//! Runs at the output rate on the engine's anti-aliased bridge force, after the physics,
//! so the output mode never changes what the string does.

use crate::engine::OUTPUT_GAIN_PER_N;

/// What the audio output is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OutputMode {
    /// The bridge force itself, × [`OUTPUT_GAIN_PER_N`] (research).
    #[default]
    BridgeForce,
}

/// Everything the output stage needs at prepare time.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputConfig {
    /// The output mode.
    pub mode: OutputMode,
    /// Output gain, dB.
    pub gain_db: f64,
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self {
            mode: OutputMode::default(),
            gain_db: 0.0,
        }
    }
}

/// The output stage.
#[derive(Debug, Clone)]
pub struct OutputStage {
    config: OutputConfig,
    gain: f64,
}

impl OutputStage {
    /// Prepare the output stage at `output_rate_hz` for blocks of at most `max_block`.
    pub fn new(config: &OutputConfig, _output_rate_hz: f64, _max_block: usize) -> Self {
        Self {
            config: config.clone(),
            gain: 10f64.powf(config.gain_db / 20.0),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &OutputConfig {
        &self.config
    }

    /// Turn the bridge force `force_n` (N, one value per output sample) into `left` and
    /// `right` (same length). Never allocates.
    pub fn process(&mut self, force_n: &[f64], left: &mut [f32], right: &mut [f32]) {
        debug_assert!(force_n.len() == left.len() && left.len() == right.len());
        match self.config.mode {
            OutputMode::BridgeForce => {
                let g = self.gain * f64::from(OUTPUT_GAIN_PER_N);
                for ((l, r), f) in left.iter_mut().zip(right.iter_mut()).zip(force_n) {
                    let y = (f * g) as f32;
                    *l = y;
                    *r = y;
                }
            }
        }
    }

    /// Clear the internal state (filters, convolution history).
    pub fn reset(&mut self) {}
}
