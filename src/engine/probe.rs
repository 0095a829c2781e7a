//! What the engine shows outside: the probes of one output sample ([`Probe`]), the string
//! they follow, and the effective (smoothed) controls of each string for displays.

use super::Engine;
use crate::controls::{MAX_STRINGS, StringControls};

/// Probe values of one output sample (the last internal sample of its period, except the
/// bridge force, which is the decimated signal).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Probe {
    /// Force of all strings on the bridge (anti-aliased), N.
    pub bridge_force_n: f64,
    /// Bow-point velocity v of the probed string, m/s.
    pub bow_point_velocity_mps: f64,
    /// Friction force f on the probed string, N.
    pub friction_force_n: f64,
    /// Stick state of the probed string.
    pub stuck: bool,
    /// Contact temperature rise of the probed string, K; `None` when its friction law has
    /// no thermal model (a friction curve).
    pub temperature_k: Option<f64>,
    /// Bow-point velocity of every string (a double stop's other string too; 0 past the
    /// instrument's strings), m/s.
    pub string_velocity_mps: [f64; MAX_STRINGS],
    /// Stick state of every string.
    pub string_stuck: [bool; MAX_STRINGS],
}

impl Engine {
    /// The bowing string `string` plays at the end of the last block, after every mapping
    /// and the engine's smoothing: force (N), speed (m/s, signed), β and the stopped pitch
    /// (Hz) it is tuned to, with the last damping target. `None` for a string the
    /// instrument does not have. Read-only, for displays (the plugin's telemetry copies it
    /// out after each block); never allocates.
    pub fn effective_controls(&self, string: usize) -> Option<StringControls> {
        if string >= self.instrument.num_strings() {
            return None;
        }
        let s = &self.smoothed[string];
        Some(StringControls {
            pitch_hz: s.log2_pitch.exp2(),
            bow_force_n: s.force_n.max(0.0),
            bow_speed_mps: s.speed_mps,
            beta: s.beta,
            damping_per_s: s.to.damping_per_s,
        })
    }

    /// The string the probes of [`Self::process_with_probes`] follow (the one bowed hardest
    /// in the last block, or the one followed before when every bow is lifted).
    pub fn probe_string(&self) -> usize {
        self.probe_string
    }

    /// The probes of the output sample just computed, whose decimated bridge force is
    /// `bridge_force_n`: the probed string's state after its last internal sample, and
    /// every string's bow-point velocity and stick state.
    pub(super) fn probe(&self, bridge_force_n: f64) -> Probe {
        let strings = self.instrument.strings();
        let w = &strings[self.probe_string];
        let c = w.last_contact();
        let mut string_velocity_mps = [0.0; MAX_STRINGS];
        let mut string_stuck = [false; MAX_STRINGS];
        for (i, s) in strings.iter().enumerate().take(MAX_STRINGS) {
            string_velocity_mps[i] = s.bow_point_velocity_mps();
            string_stuck[i] = s.last_contact().stuck;
        }
        Probe {
            bridge_force_n,
            bow_point_velocity_mps: w.bow_point_velocity_mps(),
            friction_force_n: c.force_n,
            stuck: c.stuck,
            temperature_k: w.thermal_temperature_k(),
            string_velocity_mps,
            string_stuck,
        }
    }
}
