//! The offline renderer: a [`Score`] to audio and probe channels, through the same
//! [`crate::engine::Engine::process`] the plugin calls.
//!
//! STUB: being written.

use crate::score::Score;

/// Probe channels at the audio rate (§DESIGN data flow), one entry per output sample.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Probes {
    /// Force of the strings on the bridge, N.
    pub bridge_force_n: Vec<f64>,
    /// Bow-point string velocity v of the bowed string, m/s.
    pub bow_velocity_mps: Vec<f64>,
    /// Friction force f of the bow on the bowed string, N.
    pub friction_force_n: Vec<f64>,
    /// Stick state of the bowed string.
    pub stuck: Vec<bool>,
    /// Contact temperature rise, K (0 for a friction curve).
    pub temperature_k: Vec<f64>,
}

/// A rendered score.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Rendered {
    /// Output sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Mono audio: the bridge force × [`crate::engine::OUTPUT_GAIN_PER_N`].
    pub audio: Vec<f32>,
    /// Probe channels.
    pub probes: Probes,
}

/// Render `score`.
pub fn render(score: &Score) -> Rendered {
    let n = (score.duration_s * score.sample_rate_hz).round() as usize;
    Rendered {
        sample_rate_hz: score.sample_rate_hz,
        audio: vec![0.0; n],
        probes: Probes::default(),
    }
}
