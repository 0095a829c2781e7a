//! Control values: the only input the wrappers give the engine (per block, as targets).

/// Most strings an instrument has.
pub const MAX_STRINGS: usize = 4;

/// What one string is doing: where it is stopped and how it is bowed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StringControls {
    /// Sounding pitch of the stopped string, Hz (the finger sets L = c/(2f)); at or above
    /// the open pitch. `0.0` means open.
    pub pitch_hz: f64,
    /// Normal bow force F_b ≥ 0, N; 0 lifts the bow.
    pub bow_force_n: f64,
    /// Bow speed v_b, m/s (signed: the sign is the bow direction).
    pub bow_speed_mps: f64,
    /// Bow position β = x_b/L, 0 < β < 1/2.
    pub beta: f64,
}

impl Default for StringControls {
    fn default() -> Self {
        Self {
            pitch_hz: 0.0,
            bow_force_n: 0.0,
            bow_speed_mps: 0.0,
            beta: 0.1,
        }
    }
}

/// Controls for every string of the instrument. `Copy`, so wrappers fill it on the stack.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BowControls {
    /// Per-string controls, indexed like the instrument's string set (lowest first).
    pub strings: [StringControls; MAX_STRINGS],
}
