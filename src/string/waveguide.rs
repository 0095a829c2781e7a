//! One bowed string as a velocity-wave digital waveguide (PHYSICS.md §5.1–5.3).
//!
//! ```text
//!  finger (x = L)                 bow (x = βL)                    bridge (x = 0)
//!    |<-------- finger loop -------->|<------- bridge side -------->|
//!    −1 · loss · dispersion          |  to_bridge  (D_b1, integer)  |  junction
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

use super::allpass::{self, Allpass1};
use super::delay_line::DelayLine;
use super::design::{
    self, BridgeLoss, LoopDesign, LoopSpec, MAX_DISPERSION_SECTIONS, NUM_SHELVES, TorsionLoss,
};
use super::presets::StringParams;
use crate::bow::{ContactSolution, FrictionConfig, FrictionModel};

/// Options fixed when the string is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaveguideOptions {
    /// Bending-stiffness dispersion on (§1.3).
    pub stiffness: bool,
    /// Finger-stopped damping η_F × 3 on stopped notes (§1.4); open strings use η_F.
    pub finger_stopped: bool,
    /// No loss at all (tests).
    pub lossless: bool,
    /// Torsional waves on (§1.2, §3.1). Off by default; off gives exactly the
    /// transverse-only string. On, run at ≥ 192 kHz (§5.4; the engine does).
    pub torsion: bool,
}

impl Default for WaveguideOptions {
    fn default() -> Self {
        Self {
            stiffness: true,
            finger_stopped: false,
            lossless: false,
            torsion: false,
        }
    }
}

/// Smallest torsional round trip, samples: an integer delay ≥ 1, a Thiran section ≥ 0.5
/// and at most 0.5 of low-pass delay. The torsional bridge side limits β from below:
/// β ≥ [`MIN_TORSION_ROUND_TRIP`] c_R/(2 L f_s) (D3 open: 0.0079 at 192 kHz, 0.016 at
/// 96 kHz).
pub const MIN_TORSION_ROUND_TRIP: f64 = 2.0;

/// One torsional round-trip line (§5.1, §5.2): bow → rigid end (−1) → bow, with a Thiran
/// fractional delay and the loss H_R.
#[derive(Debug, Clone)]
struct TorsionLine {
    /// Waves leaving the bow (surface velocity r θ̇), m/s.
    line: DelayLine,
    /// The bow reads `line.read(idx)`: integer delay idx + 1.
    idx: usize,
    /// Fractional part of the round trip.
    frac: Allpass1,
    /// Loss (coefficients).
    loss: TorsionLoss,
    /// Low-pass state y₁, m/s.
    state: f64,
    /// Round trip (samples) the loss was designed for (NaN: none yet).
    design_round_trip: f64,
}

impl TorsionLine {
    /// A silent line able to hold `max_delay` samples.
    ///
    /// - Allocates: the delay line.
    fn new(max_delay: usize) -> Self {
        Self {
            line: DelayLine::new(max_delay),
            idx: 0,
            frac: Allpass1::thiran(1.0),
            loss: TorsionLoss::NONE,
            state: 0.0,
            design_round_trip: f64::NAN,
        }
    }

    /// Set the round trip to `round_trip` samples (≥ [`MIN_TORSION_ROUND_TRIP`]) for quality
    /// factor `q`; the loss is redesigned when the trip moved by more than
    /// [`BETA_REDESIGN_TOLERANCE`] (relative) since its last design. Never allocates.
    fn set_round_trip(&mut self, round_trip: f64, q: f64, lossless: bool) {
        let round_trip = round_trip.max(MIN_TORSION_ROUND_TRIP);
        if !((round_trip / self.design_round_trip - 1.0).abs() <= BETA_REDESIGN_TOLERANCE) {
            self.loss = TorsionLoss::design(round_trip, q, round_trip - 1.5, lossless);
            self.design_round_trip = round_trip;
        }
        // Delay left for integer + Thiran, with the low-pass's delay at the line's
        // fundamental taken off; ≥ 1.5 by the design's delay cap.
        let d = (round_trip - self.loss.phase_delay(self.loss.w_ref)).max(1.5);
        let int = ((d - 0.5).floor().max(1.0)) as usize;
        self.idx = (int - 1).min(self.line.max_delay());
        self.frac
            .set_coefficient(allpass::thiran_coefficient(d - int as f64));
    }

    /// The wave arriving back at the bow this sample: H_R(−read) (§5.3 step 3).
    #[inline]
    fn incoming(&mut self) -> f64 {
        let x = self.frac.tick(-self.line.read(self.idx));
        let p = self.loss.pole;
        let y = self.loss.gain * (1.0 - p) * x + p * self.state;
        self.state = y;
        y
    }

    /// Z_R-less energy Σ w² of the waves in flight and the Thiran state, m²/s².
    fn sum_squares(&self) -> f64 {
        self.line.sum_squares(self.idx + 1) + self.frac.energy()
    }

    fn reset(&mut self) {
        self.line.reset();
        self.frac.reset();
        self.state = 0.0;
    }

    /// Flush denormals; true when all state is finite.
    fn flush_denormals_and_check(&mut self) -> bool {
        let ok = self.line.flush_denormals_and_check();
        self.frac.flush_denormals();
        if self.state.abs() < 1e-30 {
            self.state = 0.0;
        }
        ok && self.frac.is_finite() && self.state.is_finite()
    }
}

/// Relative β change beyond which [`Waveguide::refresh_design`] redesigns the whole loop.
pub const BETA_REDESIGN_TOLERANCE: f64 = 0.02;

/// Smallest bridge-side round trip, samples: D_b1 ≥ 1 plus a Thiran section ≥ 0.5.
const MIN_BRIDGE_ROUND_TRIP: f64 = 2.0;

/// The loss filter: gain and shelves in direct form I (coefficients apart from state).
#[derive(Debug, Clone, Copy, Default)]
struct LossFilter {
    gain: f64,
    /// Per shelf: (g, q, p) with y = g (x − q x₁) + p y₁.
    coefficients: [(f64, f64, f64); NUM_SHELVES],
    /// Per shelf: (x₁, y₁).
    state: [(f64, f64); NUM_SHELVES],
}

impl LossFilter {
    fn set(&mut self, design: &LoopDesign) {
        self.gain = design.gain;
        for (c, s) in self.coefficients.iter_mut().zip(&design.shelves) {
            *c = ((1.0 - s.pole) / (1.0 - s.zero), s.zero, s.pole);
        }
    }

    #[inline]
    fn tick(&mut self, x: f64) -> f64 {
        let mut v = self.gain * x;
        for ((g, q, p), (x1, y1)) in self.coefficients.iter().zip(self.state.iter_mut()) {
            let y = g * (v - q * *x1) + p * *y1;
            *x1 = v;
            *y1 = y;
            v = y;
        }
        v
    }

    fn reset(&mut self) {
        self.state = [(0.0, 0.0); NUM_SHELVES];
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
    /// Waves travelling bow → finger → bow, m/s.
    finger: DelayLine,
    /// Fractional part of the bridge side.
    bridge_frac: Allpass1,
    /// Fractional part of the finger loop.
    finger_frac: Allpass1,
    /// Bridge-side loss shelf and its state (x₁, y₁).
    bridge_loss: BridgeLoss,
    bridge_loss_state: (f64, f64),
    /// Whether the current design is finger-stopped.
    design_stopped: bool,
    /// β the current design was made for.
    design_beta: f64,
    loss: LossFilter,
    dispersion: [Allpass1; MAX_DISPERSION_SECTIONS],
    num_dispersion: usize,
    design: LoopDesign,
    /// Bridge read index: the bridge reads `to_bridge.read(d_b1_idx)`, D_b1 = idx + 1.
    d_b1_idx: usize,
    /// Bow reads `from_bridge.read(d_b2_idx)` (this sample's reflection is index 0).
    d_b2_idx: usize,
    /// Bow reads `finger.read(d_f_idx)`, integer finger delay = idx + 1.
    d_f_idx: usize,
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
        let round_trip = 2.0 * params.open_length_m() / params.wave_speed_mps() * sample_rate_hz;
        let max = round_trip.ceil() as usize + 4;
        let dummy = design::design_loop(&LoopSpec {
            params,
            length_m: params.open_length_m(),
            sample_rate_hz,
            stiffness: options.stiffness,
            finger_stopped: false,
            lossless: options.lossless,
            beta: 0.1,
        });
        // Torsional lines: allocated only when torsion is on (round trip 2L/c_R at most).
        let torsion_max = if options.torsion {
            (2.0 * params.open_length_m() / params.torsion_speed_mps() * sample_rate_hz).ceil()
                as usize
                + 4
        } else {
            0
        };
        let y_transverse = 0.5 / params.z0_ns_m();
        let y_torsion = 0.5 / params.torsion_impedance_ns_m;
        let mut s = Self {
            params: *params,
            options,
            sample_rate_hz,
            z0: params.z0_ns_m(),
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
            bridge_frac: Allpass1::thiran(1.0),
            finger_frac: Allpass1::thiran(1.0),
            bridge_loss: BridgeLoss::NONE,
            bridge_loss_state: (0.0, 0.0),
            design_stopped: false,
            design_beta: 0.1,
            loss: LossFilter::default(),
            dispersion: [Allpass1::new(0.0); MAX_DISPERSION_SECTIONS],
            num_dispersion: 0,
            design: dummy,
            d_b1_idx: 0,
            d_b2_idx: 0,
            d_f_idx: 0,
            length_m: params.open_length_m(),
            pitch_hz: 0.0,
            beta: 0.1,
            friction: FrictionModel::new(friction, sample_rate_hz),
            last: ContactSolution::default(),
            last_bow_speed_mps: 0.0,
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

    /// Stop the string to sound `pitch_hz` (clamped at or above the open pitch): L =
    /// c/(2f), loop filters redesigned (§5.3 "changing the note"). The bow keeps its
    /// distance from the bridge, so β = x_b/L changes. Never allocates; costs a loop
    /// design (about a millisecond for a stiff string).
    pub fn set_pitch(&mut self, pitch_hz: f64) {
        let open = self.params.open_freq_hz;
        let pitch = if pitch_hz.is_finite() {
            pitch_hz.max(open)
        } else {
            open
        };
        if pitch == self.pitch_hz {
            return;
        }
        let x_b = self.beta * self.length_m;
        self.pitch_hz = pitch;
        self.length_m = self.params.stopped_length_m(pitch);
        self.beta = (x_b / self.length_m).clamp(self.min_beta(), 0.499);
        self.redesign();
        let beta = self.beta;
        self.beta = f64::NAN; // force the delay update
        self.set_beta(beta);
    }

    /// True when β has moved more than [`BETA_REDESIGN_TOLERANCE`] (relative) from the β
    /// the loop was designed for (the loss split and the pure delay depend on it).
    pub fn design_is_stale(&self) -> bool {
        (self.beta / self.design_beta - 1.0).abs() > BETA_REDESIGN_TOLERANCE
    }

    /// Redesign the loop for the current β if it is stale; returns whether it did. Costs a
    /// loop design (about a millisecond for a stiff string), so callers rate-limit it.
    // TODO: move the redesign off the audio thread for β automation (issue 7).
    pub fn refresh_design(&mut self) -> bool {
        if !self.design_is_stale() {
            return false;
        }
        self.redesign();
        let beta = self.beta;
        self.beta = f64::NAN;
        self.set_beta(beta);
        true
    }

    /// Design the loop for the current length and β.
    fn redesign(&mut self) {
        let open = self.params.open_freq_hz;
        // A stopped string (above the open pitch by more than a cent) is finger-damped.
        let stopped = self.options.finger_stopped && self.pitch_hz > open * 1.0006;
        self.design = design::design_loop(&LoopSpec {
            params: &self.params,
            length_m: self.length_m,
            sample_rate_hz: self.sample_rate_hz,
            stiffness: self.options.stiffness,
            finger_stopped: stopped,
            lossless: self.options.lossless,
            beta: self.beta,
        });
        self.design_beta = self.beta;
        self.design_stopped = stopped;
        self.loss.set(&self.design);
        self.num_dispersion = self.design.num_dispersion;
        for ap in &mut self.dispersion[..self.num_dispersion] {
            ap.set_coefficient(self.design.dispersion_coefficient);
        }
    }

    /// Smallest β this string can be bowed at here: the transverse bridge side ≥ 2
    /// samples and, with torsion, the torsional bridge side ≥ [`MIN_TORSION_ROUND_TRIP`]
    /// samples (§5.4). [`Self::set_beta`] clamps to it.
    pub fn min_beta(&self) -> f64 {
        let transverse = MIN_BRIDGE_ROUND_TRIP * self.params.wave_speed_mps()
            / (2.0 * self.length_m * self.sample_rate_hz);
        if self.options.torsion {
            let torsion = MIN_TORSION_ROUND_TRIP * self.params.torsion_speed_mps()
                / (2.0 * self.length_m * self.sample_rate_hz);
            transverse.max(torsion)
        } else {
            transverse
        }
    }

    /// True when torsional waves are modelled.
    pub fn torsion(&self) -> bool {
        self.options.torsion
    }

    /// Move the bow to β (clamped to [min β, 0.5)). Cheap: delays, two Thiran
    /// coefficients and the bridge loss shelf; the finger loop keeps its design until
    /// [`Self::refresh_design`]. Integer-delay changes are not cross-faded yet.
    // TODO: cross-fade when an integer delay changes (β automation, issue 7).
    pub fn set_beta(&mut self, beta: f64) {
        let beta = if beta.is_finite() {
            beta.clamp(self.min_beta(), 0.499)
        } else {
            0.1
        };
        if beta == self.beta {
            return;
        }
        self.beta = beta;
        // The bridge side's share of the loss follows β (cheap).
        self.bridge_loss = BridgeLoss::design(&LoopSpec {
            params: &self.params,
            length_m: self.length_m,
            sample_rate_hz: self.sample_rate_hz,
            stiffness: self.options.stiffness,
            finger_stopped: self.design_stopped,
            lossless: self.options.lossless,
            beta,
        });
        let samples_per_m = self.sample_rate_hz / self.params.wave_speed_mps();
        // Bridge side round trip 2βL f_s/c = D_b1 + D_b2, D_b2 = k + Thiran ∈ [0.5, 1.5).
        let rb = 2.0 * beta * self.length_m * samples_per_m;
        let d_b1 = ((rb / 2.0).floor() as usize).max(1);
        let d_b2 = rb - d_b1 as f64;
        let k = (d_b2 - 0.5).floor().max(0.0);
        self.d_b1_idx = d_b1 - 1;
        self.d_b2_idx = k as usize;
        let frac_b = d_b2 - k;
        self.bridge_frac
            .set_coefficient(allpass::thiran_coefficient(frac_b));
        // Finger loop: with the bridge side, the pure delay the design asks for.
        let w1 = self.design.w1;
        let bridge_pd = d_b1 as f64
            + k
            + allpass::phase_delay(self.bridge_frac.coefficient(), w1)
            // The design's pure delay already allows for its own bridge filter; count only
            // the change since (β moved).
            + self.bridge_loss.phase_delay(w1)
            - self.design.bridge_loss.phase_delay(w1);
        let finger_pd = self.design.pure_delay_samples - bridge_pd;
        let int = ((finger_pd - 0.5).floor().max(1.0)) as usize;
        let mut frac = finger_pd - int as f64;
        // The Thiran phase delay at w_1 differs slightly from its DC delay: iterate.
        for _ in 0..4 {
            let err = allpass::phase_delay(allpass::thiran_coefficient(frac), w1) - frac;
            frac = (finger_pd - int as f64 - err).clamp(0.3, 1.7);
        }
        self.d_f_idx = (int - 1).min(self.finger.max_delay());
        self.finger_frac
            .set_coefficient(allpass::thiran_coefficient(frac));
        if self.options.torsion {
            // Torsional round trips 2βL f_s/c_R and 2(1−β)L f_s/c_R (§5.2).
            let trip = 2.0 * self.length_m * self.sample_rate_hz / self.params.torsion_speed_mps();
            let (q, lossless) = (self.params.torsion_q, self.options.lossless);
            self.torsion_bridge.set_round_trip(beta * trip, q, lossless);
            self.torsion_finger
                .set_round_trip((1.0 - beta) * trip, q, lossless);
        }
    }

    /// The velocity wave arriving at the bridge this sample, m/s.
    #[inline]
    pub fn bridge_incident(&self) -> f64 {
        self.to_bridge.read(self.d_b1_idx)
    }

    /// One sample at the bow, given this sample's reflected wave from the bridge
    /// `reflected`, the bow speed v_b and the bow force F_b (§5.3 steps 1–7).
    #[inline]
    pub fn tick(
        &mut self,
        reflected: f64,
        bow_speed_mps: f64,
        bow_force_n: f64,
    ) -> ContactSolution {
        let (a_b, a_f) = self.incoming(reflected);
        if self.options.torsion {
            // §3.1: v_h = a_T,b + a_T,f + a_R,b + a_R,f.
            let (r_b, r_f) = (
                self.torsion_bridge.incoming(),
                self.torsion_finger.incoming(),
            );
            let dvh = a_b + a_f + r_b + r_f - bow_speed_mps;
            let sol = self.friction.step(dvh, bow_force_n, self.y_bow);
            self.outgoing_torsion(r_b, r_f, sol.force_n);
            self.outgoing(a_b, a_f, sol, bow_speed_mps);
            sol
        } else {
            let dvh = a_b + a_f - bow_speed_mps;
            let sol = self.friction.step(dvh, bow_force_n, self.y_bow);
            self.outgoing(a_b, a_f, sol, bow_speed_mps);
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
        sol
    }

    /// Add a force impulse of `impulse_ns` (N·s) at the bow point, as a pluck or strike
    /// would: launches velocity waves impulse/(2 Z_0 Δt) both ways for one sample.
    ///
    /// With torsion the impulse acts on the surface, so it also launches torsional waves
    /// impulse/(2 Z_R Δt) (§3.1).
    pub fn strike(&mut self, impulse_ns: f64) {
        let v = impulse_ns * self.sample_rate_hz / (2.0 * self.z0);
        // Add to the newest outgoing samples (they have not been read yet).
        let tb = self.to_bridge.read(0) + v;
        let tf = self.finger.read(0) + v;
        self.to_bridge.pop_replace(tb);
        self.finger.pop_replace(tf);
        if self.options.torsion {
            let r = impulse_ns * self.sample_rate_hz * self.y_torsion;
            for t in [&mut self.torsion_bridge, &mut self.torsion_finger] {
                let x = t.line.read(0) + r;
                t.line.pop_replace(x);
            }
        }
    }

    /// Put the string into ideal Helmholtz motion at bow speed `bow_speed_mps` (§1.1), the
    /// bow just captured (stuck), with the corner leaving the bow toward the finger: the
    /// starting state of a Schelleng run (§5.5). [ENG] This replaces the prescribed-velocity
    /// priming of §5.5, which drives a string from rest and leaves the slowly decaying free
    /// modes of the two segments in it.
    ///
    /// With k = v_b/(βL), the velocity field is v = kx behind the corner and −k(L − x) beyond
    /// it; as travelling waves, v⁻(x) = kx/2 and v⁺(x) = kx/2 − kL [x > βL]. Each delay-line
    /// sample is set to the wave at the position it stands for (the samples still to be read
    /// through a filter are placed by the filter's delay at the fundamental); filter and
    /// torsion states start at zero, the body at rest, so a short transient remains.
    pub fn set_helmholtz_state(&mut self, bow_speed_mps: f64) {
        self.reset();
        let l = self.length_m;
        let xb = self.beta * l;
        let k = bow_speed_mps / xb;
        let dx = self.params.wave_speed_mps() / self.sample_rate_hz;
        let v_plus = |x: f64| 0.5 * k * x - if x > xb { k * l } else { 0.0 };
        let v_minus = |x: f64| 0.5 * k * x;
        // Bow → bridge (left-going on [0, βL]): read at the bridge d_b1 − j steps from now.
        for j in 0..=self.d_b1_idx {
            let x = ((self.d_b1_idx - j) as f64 * dx).clamp(0.0, xb);
            self.to_bridge.set(j, v_minus(x));
        }
        // Bridge → bow (right-going on [0, βL]): reaches the bow after its remaining delay
        // plus the Thiran section and the bridge shelf.
        let w1 = self.design.w1;
        let tau_b = allpass::phase_delay(self.bridge_frac.coefficient(), w1)
            + self.bridge_loss.phase_delay(w1);
        for i in 0..self.d_b2_idx {
            let x = (xb - ((self.d_b2_idx - i) as f64 + tau_b) * dx).clamp(0.0, xb);
            self.from_bridge.set(i, v_plus(x));
        }
        // Finger loop (out along v⁺, back along v⁻, stored before the −1 reflection).
        let tau_f = allpass::phase_delay(self.finger_frac.coefficient(), w1)
            + self.design.filter_delay_fundamental;
        let leg = l - xb;
        for m in 0..=self.d_f_idx {
            let remaining = ((self.d_f_idx - m + 1) as f64 + tau_f) * dx;
            let s = (2.0 * leg - remaining).clamp(0.0, 2.0 * leg);
            let stored = if s < leg {
                v_plus(xb + s)
            } else {
                -v_minus(2.0 * l - xb - s)
            };
            self.finger.set(m, stored);
        }
        self.last = ContactSolution {
            force_n: 0.0,
            dv_mps: 0.0,
            stuck: true,
        };
        self.friction.prescribe(&self.last);
        self.last_bow_speed_mps = bow_speed_mps;
    }

    #[inline]
    fn incoming(&mut self, reflected: f64) -> (f64, f64) {
        // Bridge-side loss shelf on the reflected wave.
        let (p, q) = (self.bridge_loss.shelf.pole, self.bridge_loss.shelf.zero);
        let (x1, y1) = self.bridge_loss_state;
        let y = (1.0 - p) / (1.0 - q) * (reflected - q * x1) + p * y1;
        self.bridge_loss_state = (reflected, y);
        self.from_bridge.push(y);
        let a_b = self.bridge_frac.tick(self.from_bridge.read(self.d_b2_idx));
        let mut x = self.finger_frac.tick(self.finger.read(self.d_f_idx));
        x = self.loss.tick(x);
        // All sections share one coefficient: the shorter-latency cascade (§5.2).
        x = allpass::tick_cascade(&mut self.dispersion[..self.num_dispersion], x);
        (a_b, -x)
    }

    /// Outgoing torsional waves (§3.1, §5.3 step 7): each line gets the other side's
    /// incoming wave plus f/(2Z_R).
    #[inline]
    fn outgoing_torsion(&mut self, r_b: f64, r_f: f64, force_n: f64) {
        let half = force_n * self.y_torsion;
        self.torsion_bridge.line.push(r_f + half);
        self.torsion_finger.line.push(r_b + half);
    }

    #[inline]
    fn outgoing(&mut self, a_b: f64, a_f: f64, sol: ContactSolution, bow_speed_mps: f64) {
        // f/(2Z_0); bit-identical to the former f·Y_bow when torsion is off.
        let half = sol.force_n * self.y_transverse;
        self.to_bridge.push(a_f + half);
        self.finger.push(a_b + half);
        self.last = sol;
        self.last_bow_speed_mps = bow_speed_mps;
    }

    /// Last contact solution.
    pub fn last_contact(&self) -> ContactSolution {
        self.last
    }

    /// String velocity at the bow point of the last sample, v = v_b + Δv, m/s.
    pub fn bow_point_velocity_mps(&self) -> f64 {
        self.last_bow_speed_mps + self.last.dv_mps
    }

    /// Contact temperature rise of the last sample, K.
    pub fn temperature_k(&self) -> f64 {
        self.friction.temperature_k()
    }

    /// Wave energy stored in the string, J: Z_0 Δt Σ w² over every transverse wave in
    /// flight plus the all-pass states, and with torsion Z_R Δt Σ w² over the torsional
    /// ones (a travelling velocity wave w on a line of impedance Z carries power Z w²);
    /// exactly conserved when lossless, unbowed and rigid-ended.
    pub fn stored_energy_j(&self) -> f64 {
        let mut e = self.to_bridge.sum_squares(self.d_b1_idx + 1)
            + self.from_bridge.sum_squares(self.d_b2_idx)
            + self.finger.sum_squares(self.d_f_idx + 1)
            + self.bridge_frac.energy()
            + self.finger_frac.energy();
        e += self.dispersion[..self.num_dispersion]
            .iter()
            .map(|a| a.energy())
            .sum::<f64>();
        let mut energy = self.z0 * e / self.sample_rate_hz;
        if self.options.torsion {
            let er = self.torsion_bridge.sum_squares() + self.torsion_finger.sum_squares();
            energy += self.params.torsion_impedance_ns_m * er / self.sample_rate_hz;
        }
        energy
    }

    /// Silence the string and the contact.
    pub fn reset(&mut self) {
        self.to_bridge.reset();
        self.from_bridge.reset();
        self.finger.reset();
        self.bridge_frac.reset();
        self.finger_frac.reset();
        self.bridge_loss_state = (0.0, 0.0);
        self.loss.reset();
        for ap in &mut self.dispersion {
            ap.reset();
        }
        self.torsion_bridge.reset();
        self.torsion_finger.reset();
        self.friction.reset();
        self.last = ContactSolution::default();
    }

    /// Per-block housekeeping: flush denormals; false when any state is not finite.
    pub fn housekeeping(&mut self) -> bool {
        // One pass per buffer: flush and check together (same result as flushing, then
        // checking, in two passes).
        let mut ok = self.to_bridge.flush_denormals_and_check();
        ok &= self.from_bridge.flush_denormals_and_check();
        ok &= self.finger.flush_denormals_and_check();
        self.bridge_frac.flush_denormals();
        self.finger_frac.flush_denormals();
        for ap in &mut self.dispersion {
            ap.flush_denormals();
        }
        ok &= self.torsion_bridge.flush_denormals_and_check();
        ok &= self.torsion_finger.flush_denormals_and_check();
        ok && self.bridge_frac.is_finite()
            && self.finger_frac.is_finite()
            && self.dispersion.iter().all(|a| a.is_finite())
    }
}
