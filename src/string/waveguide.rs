//! One bowed string as a velocity-wave digital waveguide (docs/physics.md §5.1–5.3).
//!
//! ```text
//!  finger (x = L)                 bow (x = βL)                    bridge (x = 0)
//!    |<-------- finger loop -------->|<------- bridge side -------->|
//!    −1 · loss · dispersion (on      |  to_bridge  (D_b1, integer)  |  junction
//!    leaving the bow), then the line |                              |
//!    (round trip, fractional)        |  from_bridge (D_b2, + Thiran)|  (body, §2.4)
//! ```
//!
//! The bridge junction is outside the string (several strings share one bridge): per
//! sample the instrument reads [`Waveguide::bridge_incident`] from every string, solves the
//! bridge, and hands each string its reflected wave in [`Waveguide::tick`].
//!
//! All dispersion and most of the loss sit in the finger loop ([`super::design`]); every
//! fractional delay is a lossless first-order Thiran all-pass ([`super::allpass`]), so a
//! lossless configuration conserves energy to rounding error.
//!
//! **Torsion** ([`WaveguideOptions::torsion`], §1.2, §3.1, §5.1–5.3): two torsional
//! round-trip lines of surface velocity r θ̇, bow → bridge → bow (2βL/c_R) and
//! bow → finger → bow (2(1−β)L/c_R), each with a rigid (−1) far end, an integer delay, a
//! Thiran section and the frequency-independent-Q loss [`TorsionLoss`]. The bow sees
//! Y_bow = 1/(2Z_0) + 1/(2Z_R), the history velocity includes both torsional incoming
//! waves and the bow launches f/(2Z_R) into both torsional lines. The torsional bridge-side
//! line is the shortest line of the string: [`Waveguide::min_beta`] keeps it at
//! [`MIN_TORSION_ROUND_TRIP`] samples or more, which is why the engine runs torsion at
//! 192 kHz or faster (§5.4). With torsion off none of this code runs, and the string is
//! bit-identical to the transverse-only model.

mod excitation;
mod lanes;
mod loss;
mod pluck;
mod tap;
#[cfg(test)]
mod tests;
mod torsion;
mod touch;
mod tuning;

pub(crate) use lanes::filter_finger_blocks;

pub use pluck::PluckPulse;
pub use tap::{FRAC_MAX, FRAC_MIN};
pub use torsion::{MIN_TORSION_ROUND_TRIP, TORSION_IDLE_MPS};
pub use touch::TOUCH_RESISTANCE_Z0;
pub use tuning::{BETA_REDESIGN_TOLERANCE, GLIDE_REDESIGN_CENTS, PEG_RANGE_CENTS};

use excitation::PluckPoint;
use loss::{FINGER_BLOCK, LossFilter};
use torsion::TorsionLine;
use tuning::{MIN_BRIDGE_ROUND_TRIP, TunedAtW1, peg_factor};

use super::allpass::{self, Allpass1, Frequency};
use super::delay_line::DelayLine;
use super::design::{
    self, BridgeLoss, LoopDesign, LoopDesigner, LoopSpec, MAX_DISPERSION_SECTIONS, NUM_SHELVES,
    TorsionLoss,
};
use super::presets::StringParams;
use crate::bow::{ContactSolution, FrictionConfig, FrictionModel};
use crate::controls::Pluck;
use tap::FracTap;
use touch::Touch;

/// Options fixed when the string is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaveguideOptions {
    /// Bending-stiffness dispersion on (§1.3).
    pub stiffness: bool,
    /// Where the finger-stopped damping η_F × 3 applies (§1.4).
    pub finger_damping: FingerDamping,
    /// No loss at all (tests).
    pub lossless: bool,
    /// Torsional waves on (§1.2, §3.1). Off by default; off gives exactly the
    /// transverse-only string. On, run at ≥ 192 kHz (§5.4; the engine does).
    pub torsion: bool,
}

/// Where the string's internal friction is the finger-stopped η_F × 3 (§1.4, Saw as used
/// in `[S0]`) instead of the open string's η_F.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FingerDamping {
    /// Never: η_F at every pitch.
    #[default]
    Open,
    /// On stopped notes (more than a cent above the open pitch); the open string keeps η_F.
    /// What a player's string does.
    StoppedNotes,
    /// At every pitch, the open pitch included: the string is taken as stopped by a finger
    /// at whatever length sounds the note (`[S0]` §B's "finger-stopped" variation of a study
    /// run at the open string's pitch).
    Always,
}

impl FingerDamping {
    /// `StoppedNotes` when `on`, else `Open` (the score's and the engine's switch).
    pub fn stopped_notes_if(on: bool) -> Self {
        if on { Self::StoppedNotes } else { Self::Open }
    }
}

impl Default for WaveguideOptions {
    fn default() -> Self {
        Self {
            stiffness: true,
            finger_damping: FingerDamping::Open,
            lossless: false,
            torsion: false,
        }
    }
}

/// One string: delay lines, loop filters, bow contact.
#[derive(Debug, Clone)]
pub struct Waveguide {
    params: StringParams,
    options: WaveguideOptions,
    sample_rate_hz: f64,
    /// Z_0, N·s/m.
    z0: f64,
    /// Bow-point admittance Y_bow = 1/(2Z_0) (+ 1/(2Z_R) with torsion), s/kg (§3.1).
    y_bow: f64,
    /// Transverse half-admittance 1/(2Z_0), s/kg: outgoing transverse waves get f/(2Z_0).
    y_transverse: f64,
    /// Torsional half-admittance 1/(2Z_R), s/kg (Z_R referred to the surface, §1.2).
    y_torsion: f64,
    /// Torsional line bow → bridge → bow (D_Rb, §5.1).
    torsion_bridge: TorsionLine,
    /// Torsional line bow → finger → bow (D_Rf, §5.1).
    torsion_finger: TorsionLine,
    /// Waves travelling bow → bridge, m/s.
    to_bridge: DelayLine,
    /// Waves travelling bridge → bow, m/s.
    from_bridge: DelayLine,
    /// Waves travelling bow → finger → bow, m/s: the newest [`Self::finger_raw`] as they
    /// left the bow, the older ones as they will return to it (after the loop's filters
    /// and the −1 at the finger, [`Self::filter_finger_block`]).
    finger: DelayLine,
    /// How many of the newest `finger` samples are still to be filtered.
    finger_raw: usize,
    /// Samples pushed since the last [`Self::housekeeping`] (usize::MAX / 2 when older
    /// samples were written too: check everything).
    unchecked: usize,
    /// Bow's read of `from_bridge` (after this sample's push, so the reflection of this
    /// sample is index 0): integer part D_b2 − frac, plus the bridge side's Thiran.
    from_bridge_tap: FracTap,
    /// Bow's read of `finger` (before this sample's push): index = integer delay − 1,
    /// plus the finger loop's Thiran.
    finger_tap: FracTap,
    /// Bridge-side loss shelf and its state (x₁, y₁).
    bridge_loss: BridgeLoss,
    bridge_loss_state: (f64, f64),
    /// Input gain of the bridge shelf: (1 − p)/(1 − q) times the extra damping of the
    /// bridge side (exactly (1 − p)/(1 − q) without damping).
    bridge_shelf_gain: f64,
    /// Bow–bridge distance x_b = βL the bridge shelf was designed for, m (NaN: none).
    bridge_loss_x_b: f64,
    /// Whether the current design is finger-stopped.
    design_stopped: bool,
    /// β the current design was made for.
    design_beta: f64,
    /// Pitch the current design was made for, Hz.
    design_pitch_hz: f64,
    /// Digital radian frequency of the fundamental partial at the current length,
    /// rad/sample (the design's `w1` until the pitch glides).
    w1: f64,
    /// What [`Self::retune`] last evaluated at `w1` (computed again only when `w1`, the
    /// design or the bridge shelf changed).
    tuned: TunedAtW1,
    /// Extra amplitude decay rate of every wave (finger or hand damping), 1/s.
    damping_per_s: f64,
    /// Extra damping gain of one finger-loop trip, exp(−rate τ_f) (1 without damping).
    finger_damping_gain: f64,
    /// A pluck in progress.
    pluck: PluckPulse,
    /// Where the pluck in progress acts.
    pluck_point: PluckPoint,
    loss: LossFilter,
    dispersion: [Allpass1; MAX_DISPERSION_SECTIONS],
    num_dispersion: usize,
    design: LoopDesign,
    /// A redesign in progress ([`Self::start_redesign`]): the design and the pitch, β and
    /// stopped state it is for. The current design plays until it is complete.
    pending: Option<(LoopDesigner, f64, f64, bool)>,
    /// Bridge read index: the bridge reads `to_bridge.read(d_b1_idx)`, D_b1 = idx + 1.
    d_b1_idx: usize,
    /// Current playing length L, m.
    length_m: f64,
    /// Current sounding pitch (flexible string), Hz.
    pitch_hz: f64,
    /// Current bow position β.
    beta: f64,
    friction: FrictionModel,
    /// Last contact solution.
    last: ContactSolution,
    /// Bow speed of the last sample, m/s.
    last_bow_speed_mps: f64,
    /// The torsional lines are at rest and skipped while the string is unbowed
    /// ([`TORSION_IDLE_MPS`]).
    torsion_idle: bool,
    /// The bow touched the string (F_b > 0) since the last [`Self::housekeeping`].
    bowed_since_housekeeping: bool,
    /// A light finger touch (harmonics, [`Self::set_touch`]).
    touch: Option<Touch>,
    /// The tuned open pitch, Hz ([`Self::set_open_pitch`]; the nominal one until set).
    open_pitch_hz: f64,
    /// Samples per metre of travel at the internal rate, f_s/c (transverse) and f_s/c_R
    /// (torsional): fixed for the string, kept so the glide path (every output sample,
    /// §5.3) needs no square root for them.
    samples_per_m: f64,
    torsion_samples_per_m: f64,
    /// Shortest bow–bridge distance the rate allows, m ([`Self::min_beta`] × L).
    min_bow_distance_m: f64,
}

impl Waveguide {
    /// A string at rest, open, bowed at β = 0.1, ready to run at `sample_rate_hz`.
    ///
    /// - Allocates: the delay lines (sized for the open string) and the friction model.
    pub fn new(
        params: &StringParams,
        sample_rate_hz: f64,
        options: WaveguideOptions,
        friction: &FrictionConfig,
    ) -> Self {
        // Room for an open string tuned down by the pegs (PEG_RANGE_CENTS).
        let round_trip =
            2.0 * params.open_length_m() / params.wave_speed_mps() * sample_rate_hz * peg_factor();
        let max = round_trip.ceil() as usize + 4;
        // Torsional lines: allocated only when torsion is on (round trip 2L/c_R at most).
        let torsion_max = if options.torsion {
            (2.0 * params.open_length_m() / params.torsion_speed_mps()
                * sample_rate_hz
                * peg_factor())
            .ceil() as usize
                + 4
        } else {
            0
        };
        let samples_per_m = sample_rate_hz / params.wave_speed_mps();
        let torsion_samples_per_m = sample_rate_hz / params.torsion_speed_mps();
        // The transverse bridge side ≥ 2 samples and, with torsion, the torsional one ≥
        // MIN_TORSION_ROUND_TRIP samples (§5.4).
        let transverse = MIN_BRIDGE_ROUND_TRIP / (2.0 * samples_per_m);
        let min_bow_distance_m = if options.torsion {
            transverse.max(MIN_TORSION_ROUND_TRIP / (2.0 * torsion_samples_per_m))
        } else {
            transverse
        };
        let y_transverse = 0.5 / params.z0_kg_s();
        let y_torsion = 0.5 / params.torsion_impedance_kg_s;
        let mut s = Self {
            params: *params,
            options,
            sample_rate_hz,
            z0: params.z0_kg_s(),
            y_bow: if options.torsion {
                y_transverse + y_torsion
            } else {
                y_transverse
            },
            y_transverse,
            y_torsion,
            torsion_bridge: TorsionLine::new(torsion_max / 2 + 2),
            torsion_finger: TorsionLine::new(torsion_max),
            to_bridge: DelayLine::new(max / 2 + 2),
            from_bridge: DelayLine::new(max / 2 + 2),
            finger: DelayLine::new(max),
            finger_raw: 0,
            unchecked: usize::MAX / 2,
            from_bridge_tap: FracTap::new(),
            finger_tap: FracTap::new(),
            bridge_loss: BridgeLoss::NONE,
            bridge_loss_state: (0.0, 0.0),
            bridge_shelf_gain: 1.0,
            bridge_loss_x_b: f64::NAN,
            design_stopped: false,
            design_beta: 0.1,
            design_pitch_hz: 0.0,
            w1: 0.0,
            tuned: TunedAtW1::STALE,
            damping_per_s: 0.0,
            finger_damping_gain: 1.0,
            pluck: PluckPulse::default(),
            pluck_point: PluckPoint::Bow,
            loss: LossFilter::default(),
            dispersion: [Allpass1::new(0.0); MAX_DISPERSION_SECTIONS],
            num_dispersion: 0,
            // Designed by set_pitch below (one design per string).
            design: LoopDesign::PLACEHOLDER,
            pending: None,
            d_b1_idx: 0,
            length_m: params.open_length_m(),
            pitch_hz: 0.0,
            beta: 0.1,
            friction: FrictionModel::new(friction, sample_rate_hz),
            last: ContactSolution::default(),
            last_bow_speed_mps: 0.0,
            torsion_idle: false,
            bowed_since_housekeeping: false,
            touch: None,
            open_pitch_hz: params.open_freq_hz,
            samples_per_m,
            torsion_samples_per_m,
            min_bow_distance_m,
        };
        s.set_pitch(params.open_freq_hz);
        s
    }

    /// The string's data.
    pub fn params(&self) -> &StringParams {
        &self.params
    }

    /// Characteristic impedance Z_0, N·s/m.
    #[inline]
    pub fn z0(&self) -> f64 {
        self.z0
    }

    /// Bow-point admittance Y_bow, s/kg.
    pub fn y_bow(&self) -> f64 {
        self.y_bow
    }

    /// Internal sample rate, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// Current sounding pitch, Hz.
    pub fn pitch_hz(&self) -> f64 {
        self.pitch_hz
    }

    /// Current bow position β.
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// The loop design in use.
    pub fn design(&self) -> &LoopDesign {
        &self.design
    }

    /// Extra decay of every wave on the string (a finger or hand resting on it): the
    /// amplitude of each travelling wave falls as e^(−rate·t) on top of the string's own
    /// loss, applied per trip as exp(−rate τ) on each delay loop (bridge side, finger
    /// loop, torsional lines), so every mode decays by exactly exp(−rate T_1) more per
    /// period T_1 at the fundamental. `rate_per_s` ≤ 0 or not finite is none: the string
    /// is then bit-identical to one never damped. Never allocates.
    pub fn set_damping(&mut self, rate_per_s: f64) {
        let rate = if rate_per_s.is_finite() {
            rate_per_s.max(0.0)
        } else {
            0.0
        };
        if rate == self.damping_per_s {
            return;
        }
        self.damping_per_s = rate;
        self.retune(false);
    }

    /// Extra damping rate in use, 1/s.
    pub fn damping_per_s(&self) -> f64 {
        self.damping_per_s
    }

    /// The velocity wave arriving at the bridge this sample, m/s.
    #[inline]
    pub fn bridge_incident(&self) -> f64 {
        self.to_bridge.read(self.d_b1_idx)
    }

    /// One sample at the bow, given this sample's reflected wave from the bridge
    /// `reflected`, the bow speed v_b and the bow force F_b (§5.3 steps 1–7).
    #[inline(always)]
    pub fn tick(
        &mut self,
        reflected: f64,
        bow_speed_mps: f64,
        bow_force_n: f64,
    ) -> ContactSolution {
        let (a_b, a_f) = self.incoming(reflected);
        if self.options.torsion && bow_force_n > 0.0 {
            self.torsion_idle = false;
            self.bowed_since_housekeeping = true;
        }
        if self.options.torsion && !self.torsion_idle {
            // §3.1: v_h = a_T,b + a_T,f + a_R,b + a_R,f.
            let (r_b, r_f) = (
                self.torsion_bridge.incoming(),
                self.torsion_finger.incoming(),
            );
            let dvh = a_b + a_f + r_b + r_f - bow_speed_mps;
            let sol = self.friction.step(dvh, bow_force_n, self.y_bow);
            self.outgoing_torsion(r_b, r_f, sol.force_n);
            self.outgoing(a_b, a_f, sol, bow_speed_mps);
            self.touch_tick();
            sol
        } else {
            let dvh = a_b + a_f - bow_speed_mps;
            let sol = self.friction.step(dvh, bow_force_n, self.y_bow);
            self.outgoing(a_b, a_f, sol, bow_speed_mps);
            self.touch_tick();
            sol
        }
    }

    /// One sample with the bow-point velocity prescribed instead of solved (priming from
    /// Helmholtz motion, §5.5): f = (v − v_h)/Y_bow.
    #[inline]
    pub fn tick_prescribed(
        &mut self,
        reflected: f64,
        bow_speed_mps: f64,
        velocity_mps: f64,
    ) -> ContactSolution {
        let (a_b, a_f) = self.incoming(reflected);
        self.torsion_idle = false;
        self.bowed_since_housekeeping = true;
        let (r_b, r_f) = if self.options.torsion {
            (
                self.torsion_bridge.incoming(),
                self.torsion_finger.incoming(),
            )
        } else {
            (0.0, 0.0)
        };
        let v_h = if self.options.torsion {
            a_b + a_f + r_b + r_f
        } else {
            a_b + a_f
        };
        let f = (velocity_mps - v_h) / self.y_bow;
        let dv = velocity_mps - bow_speed_mps;
        let sol = ContactSolution {
            force_n: f,
            dv_mps: dv,
            stuck: dv.abs() < 1e-12,
        };
        self.friction.prescribe(&sol);
        if self.options.torsion {
            self.outgoing_torsion(r_b, r_f, f);
        }
        self.outgoing(a_b, a_f, sol, bow_speed_mps);
        self.touch_tick();
        sol
    }

    #[inline(always)]
    fn incoming(&mut self, reflected: f64) -> (f64, f64) {
        // Bridge-side loss shelf on the reflected wave.
        // (The shelf's input gain (1 − p)/(1 − q), times the damping, is precomputed.)
        let (p, q) = (self.bridge_loss.shelf.pole, self.bridge_loss.shelf.zero);
        let (x1, y1) = self.bridge_loss_state;
        let y = self.bridge_shelf_gain * (reflected - q * x1) + p * y1;
        self.bridge_loss_state = (reflected, y);
        self.from_bridge.push(y);
        let a_b = self.from_bridge_tap.tick(&self.from_bridge);
        // The finger loop's loss, dispersion and −1 are applied to the waves leaving the
        // bow, in blocks, before the bow reads them a round trip later.
        if self.finger_block_due() {
            self.filter_finger_block();
        }
        let a_f = self.finger_tap.tick(&self.finger);
        (a_b, a_f)
    }

    #[inline(always)]
    fn outgoing(&mut self, a_b: f64, a_f: f64, sol: ContactSolution, bow_speed_mps: f64) {
        // f/(2Z_0); bit-identical to the former f·Y_bow when torsion is off.
        let half = sol.force_n * self.y_transverse;
        let pluck_v = if self.pluck.active() {
            self.pluck.next_impulse_n_s() * self.sample_rate_hz / (2.0 * self.z0)
        } else {
            0.0
        };
        // The pluck's waves that leave the bow now (see `Self::pluck_place`).
        let (to_bridge_now, to_finger_now) = match self.pluck_point {
            PluckPoint::Bow => (pluck_v, pluck_v),
            PluckPoint::Finger { .. } => (0.0, pluck_v),
            PluckPoint::Bridge { .. } => (0.0, 0.0),
        };
        self.to_bridge.push(a_f + half + to_bridge_now);
        self.finger.push(a_b + half + to_finger_now);
        self.finger_raw += 1;
        self.unchecked += 1;
        if pluck_v != 0.0 {
            self.pluck_place(pluck_v);
        }
        self.last = sol;
        self.last_bow_speed_mps = bow_speed_mps;
    }

    /// Last contact solution.
    pub fn last_contact(&self) -> ContactSolution {
        self.last
    }

    /// String velocity at the bow point of the last sample, v = v_b + Δv (+ the bow hair's
    /// velocity, §3.5), m/s.
    pub fn bow_point_velocity_mps(&self) -> f64 {
        self.last_bow_speed_mps + self.last.dv_mps + self.friction.hair_velocity_mps()
    }

    /// Contact temperature rise of the last sample, K.
    pub fn temperature_k(&self) -> f64 {
        self.friction.temperature_k()
    }

    /// Contact temperature rise of the last sample, K, with a thermal friction law;
    /// `None` with a friction curve.
    pub fn thermal_temperature_k(&self) -> Option<f64> {
        self.friction.thermal_temperature_k()
    }

    /// Wave energy stored in the string, J: Z_0 Δt Σ w² over every transverse wave in
    /// flight plus the all-pass states, and with torsion Z_R Δt Σ w² over the torsional
    /// ones (a travelling velocity wave w on a line of impedance Z carries power Z w²);
    /// exactly conserved when lossless, unbowed and rigid-ended.
    pub fn stored_energy_j(&self) -> f64 {
        let mut e = self.to_bridge.sum_squares(self.d_b1_idx + 1)
            + self.from_bridge.sum_squares(self.from_bridge_tap.idx())
            + self.finger.sum_squares(self.finger_tap.idx() + 1)
            + self.from_bridge_tap.allpass().energy()
            + self.finger_tap.allpass().energy();
        e += self.dispersion[..self.num_dispersion]
            .iter()
            .map(|a| a.energy())
            .sum::<f64>();
        let mut energy = self.z0 * e / self.sample_rate_hz;
        if self.options.torsion {
            let er = self.torsion_bridge.sum_squares() + self.torsion_finger.sum_squares();
            energy += self.params.torsion_impedance_kg_s * er / self.sample_rate_hz;
        }
        energy
    }

    /// Silence the string and the contact.
    pub fn reset(&mut self) {
        self.to_bridge.reset();
        self.from_bridge.reset();
        self.finger.reset();
        self.finger_raw = 0;
        self.from_bridge_tap.reset();
        self.finger_tap.reset();
        self.pluck = PluckPulse::default();
        self.bridge_loss_state = (0.0, 0.0);
        self.loss.reset();
        for ap in &mut self.dispersion {
            ap.reset();
        }
        self.torsion_bridge.reset();
        self.torsion_finger.reset();
        self.torsion_idle = false;
        self.friction.reset();
        self.last = ContactSolution::default();
    }

    /// Per-block housekeeping: flush denormals; false when any state is not finite.
    pub fn housekeeping(&mut self) -> bool {
        // One pass per buffer: flush and check together (same result as flushing, then
        // checking, in two passes), over the samples written since the last call: the
        // pushes, and on the finger loop also the block the filters rewrote in place.
        // Everything older was checked and flushed then and is not written again
        // (plucks and Helmholtz states, which write older samples, ask for a full pass).
        // The finger loop's margin covers the block its filters rewrote; one sample more
        // everywhere covers a strike's change to the newest sample.
        let recent = self.unchecked.saturating_add(1);
        let recent_finger = self
            .unchecked
            .saturating_add((FINGER_BLOCK + 1).max(self.touch_reach()));
        self.unchecked = 0;
        let mut ok = self.to_bridge.flush_denormals_and_check_recent(recent);
        ok &= self.from_bridge.flush_denormals_and_check_recent(recent);
        ok &= self.finger.flush_denormals_and_check_recent(recent_finger);
        self.from_bridge_tap.allpass_mut().flush_denormals();
        self.finger_tap.allpass_mut().flush_denormals();
        for ap in &mut self.dispersion {
            ap.flush_denormals();
        }
        if self.options.torsion && !self.torsion_idle {
            ok &= self.torsion_bridge.flush_denormals_and_check(recent);
            ok &= self.torsion_finger.flush_denormals_and_check(recent);
            // Unbowed for a whole block with the torsional waves died away: rest them.
            if ok
                && !self.bowed_since_housekeeping
                && self
                    .torsion_bridge
                    .max_abs()
                    .max(self.torsion_finger.max_abs())
                    < TORSION_IDLE_MPS
            {
                self.torsion_bridge.reset();
                self.torsion_finger.reset();
                self.torsion_idle = true;
            }
        }
        self.bowed_since_housekeeping = false;
        ok && self.from_bridge_tap.allpass().is_finite()
            && self.finger_tap.allpass().is_finite()
            && self.dispersion.iter().all(|a| a.is_finite())
    }
}
