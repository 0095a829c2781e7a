//! The one friction-model interface behind which every bow–string law sits (§3, §4).
//!
//! The engine holds a [`FrictionModel`] per string and calls [`FrictionModel::step`] once
//! per internal sample with the history sliding velocity and the bow force; the model
//! returns the friction force and the new sliding velocity and keeps its own state
//! (stick/slip flag, and for the thermal models the contact temperature).

use super::friction::FrictionCurve;
use super::solver::{ContactSolution, solve_curve};

/// Which friction law a string is bowed with.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum FrictionKind {
    /// A friction curve μ(u) (§3.2) with the MSW hysteresis rule (§3.3).
    #[default]
    Curve,
}

/// Contact-footprint scaling law (§3.4), used by the thermal models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ContactLaw {
    /// a, b ∝ F_b^{1/2} (friction ∝ F_b).
    #[default]
    Coulomb,
    /// a, b ∝ F_b^{1/3} (friction ∝ F_b^{2/3}).
    Hertz,
}

/// Contact-geometry parameters of the thermal models (§3.4, §8.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactParams {
    /// Footprint scaling law.
    pub law: ContactLaw,
    /// Multiplier on the footprint area at 1 N (1 = the 0.26 mm datum circle).
    pub area_scale: f64,
    /// Aspect ratio q = b/a at constant area (1 = circle; [S0] tried 3 and 9).
    pub aspect_ratio: f64,
    /// Rosin layer thickness δ, m.
    pub rosin_thickness_m: f64,
}

impl Default for ContactParams {
    fn default() -> Self {
        Self {
            law: ContactLaw::Coulomb,
            area_scale: 1.0,
            aspect_ratio: 1.0,
            rosin_thickness_m: 1e-6,
        }
    }
}

/// Everything needed to build a friction model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionConfig {
    /// The law.
    pub kind: FrictionKind,
    /// The curve used by [`FrictionKind::Curve`].
    pub curve: FrictionCurve,
    /// Contact geometry for the thermal models.
    pub contact: ContactParams,
}

impl Default for FrictionConfig {
    fn default() -> Self {
        Self {
            kind: FrictionKind::Curve,
            curve: FrictionCurve::FC_H,
            contact: ContactParams::default(),
        }
    }
}

/// A friction-curve contact: the curve and the stick/slip state.
#[derive(Debug, Clone)]
pub struct CurveContact {
    curve: FrictionCurve,
    stuck: bool,
}

/// A bow–string contact running one friction law. Real-time safe: [`Self::step`] never
/// allocates.
#[derive(Debug, Clone)]
pub enum FrictionModel {
    /// Friction curve with the MSW hysteresis rule.
    Curve(CurveContact),
}

impl FrictionModel {
    /// Build the model for `config` at the internal sample rate `sample_rate_hz`.
    ///
    /// - Allocates: thermal models build their tables here.
    pub fn new(config: &FrictionConfig, sample_rate_hz: f64) -> Self {
        let _ = sample_rate_hz;
        match config.kind {
            FrictionKind::Curve => Self::Curve(CurveContact {
                curve: config.curve,
                stuck: false,
            }),
        }
    }

    /// One internal sample: solve for the friction force given the history sliding velocity
    /// `dvh_mps` (Δv_h = v_h − v_b), the bow force `force_n` ≥ 0 and the bow-point
    /// admittance `y_bow`, then advance the model's state.
    #[inline]
    pub fn step(&mut self, dvh_mps: f64, force_n: f64, y_bow: f64) -> ContactSolution {
        match self {
            Self::Curve(c) => {
                let sol = solve_curve(&c.curve, dvh_mps, force_n, y_bow, c.stuck);
                c.stuck = sol.stuck;
                sol
            }
        }
    }

    /// Prescribe the contact instead of solving it (priming from Helmholtz motion, §5.5):
    /// the state follows the given solution.
    #[inline]
    pub fn prescribe(&mut self, sol: &ContactSolution) {
        match self {
            Self::Curve(c) => c.stuck = sol.stuck,
        }
    }

    /// Contact temperature rise above ambient, K (0 for a friction curve).
    #[inline]
    pub fn temperature_k(&self) -> f64 {
        match self {
            Self::Curve(_) => 0.0,
        }
    }

    /// True while the string sticks to the bow.
    #[inline]
    pub fn is_stuck(&self) -> bool {
        match self {
            Self::Curve(c) => c.stuck,
        }
    }

    /// Return to the initial state (slipping/free, ambient temperature).
    pub fn reset(&mut self) {
        match self {
            Self::Curve(c) => c.stuck = false,
        }
    }
}
