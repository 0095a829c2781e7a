//! The one friction-model interface behind which every bow–string law sits (§3, §4).
//!
//! The engine holds a [`FrictionModel`] per string and calls [`FrictionModel::step`] once
//! per internal sample with the history sliding velocity and the bow force; the model
//! returns the friction force and the new sliding velocity and keeps its own state
//! (stick/slip flag, and for the thermal models the contact temperature).

use super::friction::FrictionCurve;
use super::hair::{BowHair, HairState};
use super::solver::{ContactSolution, SlipCurve};
use crate::thermal::{ContactMemory, ThermalContact, ThermalLaw, ThermalParams, TierB};

/// Which friction law a string is bowed with.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum FrictionKind {
    /// A friction curve μ(u) (§3.2) with the MSW hysteresis rule (§3.3).
    #[default]
    Curve,
    /// The original thermal model (§4.4): friction limit κ F_b μ_orig(T), T from the heat
    /// balance (Tier B, §4.7); contact from [`FrictionConfig::contact`].
    ThermalOriginal,
    /// The enhanced thermal model (§4.5): μ = κ h(u) φ(T), held at T_0 until the first slip.
    ThermalEnhanced,
}

impl FrictionKind {
    /// Look a law up by its score name (issue 3): `curve`, `thermal-original` or
    /// `thermal-enhanced` (case-insensitive).
    pub fn by_name(name: &str) -> Option<Self> {
        match name.to_ascii_lowercase().as_str() {
            "curve" => Some(Self::Curve),
            "thermal-original" => Some(Self::ThermalOriginal),
            "thermal-enhanced" => Some(Self::ThermalEnhanced),
            _ => None,
        }
    }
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
    /// Aspect ratio q = b/a at constant area (1 = circle; `[S0]` tried 3 and 9).
    pub aspect_ratio: f64,
    /// Rosin layer thickness δ, m.
    pub rosin_thickness_m: f64,
}

impl ContactLaw {
    /// Look a law up by its score name: `coulomb` or `hertz` (case-insensitive).
    pub fn by_name(name: &str) -> Option<Self> {
        match name.to_ascii_lowercase().as_str() {
            "coulomb" => Some(Self::Coulomb),
            "hertz" => Some(Self::Hertz),
            _ => None,
        }
    }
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
    /// The curve used by [`FrictionKind::Curve`]. The thermal kinds ignore it: their
    /// steady-sliding data μ_ss and h(u) come from [`ThermalParams`] (§4.3, §4.5).
    pub curve: FrictionCurve,
    /// Contact geometry for the thermal models (all four fields are used: `law`,
    /// `area_scale`, `aspect_ratio`, `rosin_thickness_m`).
    pub contact: ContactParams,
    /// The bow's compliance in the bowing direction (§3.5); rigid by default.
    pub hair: BowHair,
    /// The thermal models' conduction window while sticking (§4.2); ignored by
    /// [`FrictionKind::Curve`].
    pub memory: ContactMemory,
}

impl Default for FrictionConfig {
    fn default() -> Self {
        Self {
            kind: FrictionKind::Curve,
            curve: FrictionCurve::FC_H,
            contact: ContactParams::default(),
            hair: BowHair::Rigid,
            memory: ContactMemory::Capped,
        }
    }
}

/// A friction-curve contact: the curve and the stick/slip state.
#[derive(Debug, Clone)]
pub struct CurveContact {
    curve: SlipCurve,
    stuck: bool,
}

/// A bow–string contact running one friction law, through the bow hair's admittance when
/// [`FrictionConfig::hair`] is not rigid (§3.5). Real-time safe: [`Self::step`] never
/// allocates.
///
/// ### Example
///
/// ```
/// use rosin::bow::{FrictionConfig, FrictionKind, FrictionModel};
///
/// let config = FrictionConfig {
///     kind: FrictionKind::ThermalEnhanced,
///     ..FrictionConfig::default()
/// };
/// let mut model = FrictionModel::new(&config, 192_000.0);
/// // Held at the crossing temperature T_0 ≈ 26.2 K until the first slip (§4.5).
/// assert!((model.temperature_k() - 26.2).abs() < 1e-3);
/// // A large history sliding velocity makes the string slip and heats the contact.
/// let sol = model.step(-1.5, 1.0, 1.19);
/// assert!(!sol.stuck && model.temperature_k() != 26.2);
/// ```
#[derive(Debug, Clone)]
pub struct FrictionModel {
    law: LawModel,
    /// The bow hair (§3.5); `None` for a rigid bow.
    hair: Option<HairState>,
}

/// The friction law of a [`FrictionModel`].
#[derive(Debug, Clone)]
enum LawModel {
    /// Friction curve with the MSW hysteresis rule.
    Curve(CurveContact),
    /// Original thermal model (§4.4), Tier B heat balance.
    ThermalOriginal(Box<ThermalContact<TierB>>),
    /// Enhanced thermal model (§4.5), Tier B heat balance.
    ThermalEnhanced(Box<ThermalContact<TierB>>),
}

impl LawModel {
    #[inline]
    fn step(&mut self, dvh_mps: f64, force_n: f64, y_bow: f64) -> ContactSolution {
        match self {
            Self::Curve(c) => {
                let sol = c.curve.solve(dvh_mps, force_n, y_bow, c.stuck);
                c.stuck = sol.stuck;
                sol
            }
            Self::ThermalOriginal(c) | Self::ThermalEnhanced(c) => c.step(dvh_mps, force_n, y_bow),
        }
    }
}

impl FrictionModel {
    /// Build the model for `config` at the internal sample rate `sample_rate_hz`.
    ///
    /// - Thermal kinds use the default [`ThermalParams`] (§8.3); see [`Self::new_thermal`].
    /// - Allocates: thermal models build their tables here.
    pub fn new(config: &FrictionConfig, sample_rate_hz: f64) -> Self {
        Self::new_thermal(config, &ThermalParams::default(), sample_rate_hz)
    }

    /// As [`Self::new`], with explicit thermal constants and laws (§10) for the thermal
    /// kinds; `params` is ignored by [`FrictionKind::Curve`].
    ///
    /// - Allocates: thermal models build their calibration tables and Tier B fit here.
    pub fn new_thermal(
        config: &FrictionConfig,
        params: &ThermalParams,
        sample_rate_hz: f64,
    ) -> Self {
        let thermal = |law| {
            let mut c = ThermalContact::new(law, &config.contact, params, sample_rate_hz);
            c.set_memory(config.memory);
            Box::new(c)
        };
        let law = match config.kind {
            FrictionKind::Curve => LawModel::Curve(CurveContact {
                curve: SlipCurve::new(config.curve),
                stuck: false,
            }),
            FrictionKind::ThermalOriginal => {
                LawModel::ThermalOriginal(thermal(ThermalLaw::Original))
            }
            FrictionKind::ThermalEnhanced => {
                LawModel::ThermalEnhanced(thermal(ThermalLaw::Enhanced))
            }
        };
        Self {
            law,
            hair: HairState::new(&config.hair, sample_rate_hz),
        }
    }

    /// One internal sample: solve for the friction force given the history sliding velocity
    /// `dvh_mps` (Δv_h = v_h − v_b), the bow force `force_n` ≥ 0 and the bow-point
    /// admittance `y_bow`, then advance the model's state.
    ///
    /// With a compliant bow (§3.5) the law sees the history Δv_h − v_hair,h and the
    /// admittance Y_bow + Y_hair, and the hair is driven by the reaction −f; the returned
    /// Δv is then the sliding velocity relative to the hair.
    #[inline]
    pub fn step(&mut self, dvh_mps: f64, force_n: f64, y_bow: f64) -> ContactSolution {
        match &mut self.hair {
            None => self.law.step(dvh_mps, force_n, y_bow),
            Some(h) => {
                let (v_hair, y_hair) = h.begin();
                let sol = self.law.step(dvh_mps - v_hair, force_n, y_bow + y_hair);
                h.finish(-sol.force_n);
                sol
            }
        }
    }

    /// The hair's velocity at the contact in the last sample (relative to the stick),
    /// m/s; 0 for a rigid bow. The string's velocity there is v_b + v_hair + Δv.
    #[inline]
    pub fn hair_velocity_mps(&self) -> f64 {
        self.hair.as_ref().map_or(0.0, HairState::velocity_mps)
    }

    /// The hair's state (§3.5), `None` for a rigid bow.
    pub fn hair(&self) -> Option<&HairState> {
        self.hair.as_ref()
    }

    /// Prescribe the contact instead of solving it (priming from Helmholtz motion, §5.5):
    /// the state follows the given solution. Thermal models also heat with its |f Δv|, on
    /// the footprint of the last bow force seen by [`Self::step`] or
    /// [`Self::set_bow_force_n`] (see [`ThermalContact::prescribe`]). The bow hair is held
    /// at rest meanwhile: priming prescribes the contact's motion, hair included (§3.5).
    #[inline]
    pub fn prescribe(&mut self, sol: &ContactSolution) {
        match &mut self.law {
            LawModel::Curve(c) => c.stuck = sol.stuck,
            LawModel::ThermalOriginal(c) | LawModel::ThermalEnhanced(c) => c.prescribe(sol),
        }
    }

    /// Tell a thermal model the bow force while the contact is prescribed (priming, §5.5);
    /// no effect on a friction curve.
    #[inline]
    pub fn set_bow_force_n(&mut self, force_n: f64) {
        match &mut self.law {
            LawModel::Curve(_) => {}
            LawModel::ThermalOriginal(c) | LawModel::ThermalEnhanced(c) => {
                c.set_bow_force_n(force_n)
            }
        }
    }

    /// Contact temperature rise above ambient, K (0 for a friction curve).
    #[inline]
    pub fn temperature_k(&self) -> f64 {
        match &self.law {
            LawModel::Curve(_) => 0.0,
            LawModel::ThermalOriginal(c) | LawModel::ThermalEnhanced(c) => c.temperature_k(),
        }
    }

    /// The contact temperature rise, K, of a thermal law; `None` for a friction curve
    /// (which has no temperature).
    #[inline]
    pub fn thermal_temperature_k(&self) -> Option<f64> {
        match &self.law {
            LawModel::Curve(_) => None,
            LawModel::ThermalOriginal(c) | LawModel::ThermalEnhanced(c) => Some(c.temperature_k()),
        }
    }

    /// True while the string sticks to the bow.
    #[inline]
    pub fn is_stuck(&self) -> bool {
        match &self.law {
            LawModel::Curve(c) => c.stuck,
            LawModel::ThermalOriginal(c) | LawModel::ThermalEnhanced(c) => c.is_stuck(),
        }
    }

    /// Return to the initial state (slipping/free; ambient temperature, or T_0 held for the
    /// enhanced model, §4.5).
    pub fn reset(&mut self) {
        match &mut self.law {
            LawModel::Curve(c) => c.stuck = false,
            LawModel::ThermalOriginal(c) | LawModel::ThermalEnhanced(c) => c.reset(),
        }
        if let Some(h) = &mut self.hair {
            h.reset();
        }
    }
}
