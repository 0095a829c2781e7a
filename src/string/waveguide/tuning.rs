//! Tuning a string (docs/physics.md §5.2, §5.3): the stopped length for a pitch, glides and
//! β moves on the fractional taps, the open pitch on the pegs, and the loop redesigns —
//! whole, or in steps spread over the audio blocks (`LoopDesigner`).

use super::*;

/// Smallest torsional round trip, samples: an integer delay ≥ 1, a Thiran section ≥ 0.5
/// and at most 0.5 of low-pass delay. The torsional bridge side limits β from below:
/// β ≥ [`MIN_TORSION_ROUND_TRIP`] c_R/(2 L f_s) (D3 open: 0.0079 at 192 kHz, 0.016 at
/// 96 kHz).
/// How far an open string may be tuned below its nominal pitch, cents (its pegs): the
/// performer tunes open strings to the pitch they bow at, to the A4 reference and to pure
/// fifths (`performer::temperament`; A4 = 415 Hz is 102 cents down, the C string in pure
/// fifths 6 more, the finger correction about 10, vibrato on an open string its depth),
/// and up by as much (A4 = 466 Hz). `[ENG]` A longer (or shorter) sounding length stands in
/// for the lower (higher) tension: the impedance and the partials' stiffness then stay
/// those of the nominal tuning (a string really tuned 102 cents down has Z_0 ∝ √T 5.7 %
/// lower, 3 % at 50 cents).
pub const PEG_RANGE_CENTS: f64 = 200.0;

/// Length factor of [`PEG_RANGE_CENTS`].
pub(super) fn peg_factor() -> f64 {
    (PEG_RANGE_CENTS / 1200.0).exp2()
}

/// Relative β change beyond which [`Waveguide::refresh_design`] redesigns the whole loop.
pub const BETA_REDESIGN_TOLERANCE: f64 = 0.02;

/// Pitch distance from the design pitch beyond which [`Waveguide::refresh_design`]
/// redesigns the loop after a glide, cents. `[ENG]` At 50 cents the glide path's partials
/// n ≤ 20 are within about 1 cent of the stiff-string targets and its Q-factors within
/// 3 % (the length, and so B and the trips per second, moved 2.9 %); vibrato (±20–30
/// cents) never redesigns.
pub const GLIDE_REDESIGN_CENTS: f64 = 50.0;

/// Relative change of the bow–bridge distance βL beyond which the bridge shelf is
/// redesigned while β or the pitch glides.
pub(super) const BRIDGE_LOSS_RETUNE_TOLERANCE: f64 = 1e-3;

/// Most the bow → bridge integer delay D_b1 may drift from half the bridge-side round
/// trip before it is re-centred, samples (the split of the trip between the two
/// directions only shifts the bridge force by a fraction of a sample).
pub(super) const MAX_BRIDGE_SPLIT_DRIFT: f64 = 1.5;

/// Smallest bridge-side round trip, samples: D_b1 ≥ 1 plus a Thiran section ≥ 0.5.
pub(super) const MIN_BRIDGE_ROUND_TRIP: f64 = 2.0;

/// The phase delays [`Waveguide::retune`] needs at the fundamental w_1 that change only
/// with w_1, the design or the bridge shelf: kept between calls, so a glide of β alone
/// or a pitch glide between two bridge-shelf designs evaluates only what moved (the same
/// values as evaluating them every time, bit for bit).
#[derive(Debug, Clone, Copy)]
pub(super) struct TunedAtW1 {
    /// w_1 with its sine and cosine (w = NaN: nothing cached).
    pub(super) w1: Frequency,
    /// [`Waveguide::pure_delay_target`] at w_1, samples.
    pub(super) pure_delay: f64,
    /// The bridge shelf's phase delay at w_1, samples.
    pub(super) bridge_loss_delay: f64,
    /// The design's pure delay plus its bridge shelf's phase delay at the design's
    /// fundamental, samples (fixed for a design: set by [`Waveguide::install`]).
    pub(super) design_pure_delay: f64,
}

impl TunedAtW1 {
    /// Nothing cached.
    pub(super) const STALE: Self = Self {
        w1: Frequency {
            w: f64::NAN,
            sin_w: f64::NAN,
            cos_w: f64::NAN,
        },
        pure_delay: f64::NAN,
        bridge_loss_delay: f64::NAN,
        design_pure_delay: f64::NAN,
    };
}

impl Waveguide {
    /// Stop the string to sound `pitch_hz` (clamped at or above the open pitch): L =
    /// c/(2f), loop filters redesigned (§5.3 "changing the note"). The bow keeps its
    /// distance from the bridge, so β = x_b/L changes. Never allocates; costs a whole
    /// loop design at once (a few hundred µs to a few ms for a stiff string; a redesign in
    /// progress is dropped). For continuous finger moves use [`Self::glide`], which the
    /// engine follows with [`Self::start_redesign`].
    pub fn set_pitch(&mut self, pitch_hz: f64) {
        let pitch = self.clamp_pitch(pitch_hz);
        if pitch == self.pitch_hz {
            return;
        }
        let x_b = self.beta * self.length_m;
        self.set_length(pitch);
        self.beta = self.clamp_beta(x_b / self.length_m);
        self.redesign();
        self.retune(true);
    }

    /// Move the finger to sound `pitch_hz` (clamped at or above the open pitch) and the
    /// bow to β = `beta`, without redesigning the loop: the cheap path for vibrato,
    /// portamento and legato finger moves, meant to be called once per output sample.
    ///
    /// `[ENG]` The loss and dispersion filters keep the design made at
    /// [`Self::design_pitch_hz`]; the delays are retuned so that the loop's total phase
    /// delay at the new fundamental ω_1 (stiff partial 1 at the new length) is 2π/ω_1,
    /// using the design filters' phase delays at ω_1, so the pitch stays right (to the
    /// design's own accuracy) at any distance from the design pitch. The upper partials
    /// drift slowly with that distance (the dispersion and the loss are those of the
    /// design length: about 1 cent at n = 20 and 3 % in Q at 50 cents), which is why
    /// [`Self::design_is_stale`] asks for a redesign beyond [`GLIDE_REDESIGN_CENTS`].
    /// Integer-delay changes are click-free (hysteresis and an output-continuous
    /// all-pass hand-over, `waveguide/tap.rs`). Never allocates.
    pub fn glide(&mut self, pitch_hz: f64, beta: f64) {
        let pitch = self.clamp_pitch(pitch_hz);
        let moved = pitch != self.pitch_hz;
        if moved {
            self.set_length(pitch);
            self.w1 = self.current_w1();
        }
        let beta = if beta.is_finite() {
            self.clamp_beta(beta)
        } else {
            self.beta
        };
        if !moved && beta == self.beta {
            return;
        }
        self.beta = beta;
        self.retune(false);
    }

    /// β clamped to [min β, 0.499]; a string stopped so short that even β = 0.499 is below
    /// the minimum gets 0.499 (never a panic).
    pub(super) fn clamp_beta(&self, beta: f64) -> f64 {
        beta.max(self.min_beta()).min(0.499)
    }

    pub(super) fn clamp_pitch(&self, pitch_hz: f64) -> f64 {
        if pitch_hz.is_finite() {
            pitch_hz.max(self.lowest_pitch_hz())
        } else {
            self.params.open_freq_hz
        }
    }

    /// The lowest pitch the string sounds: the open pitch tuned down by
    /// [`PEG_RANGE_CENTS`], Hz.
    pub fn lowest_pitch_hz(&self) -> f64 {
        self.params.open_freq_hz / peg_factor()
    }

    /// Tune the open string by its pegs to `pitch_hz` (within [`PEG_RANGE_CENTS`] of the
    /// nominal open pitch; not finite: the nominal one): what an open string (pitch 0 in
    /// the engine's controls) sounds, and what "stopped" is measured from (the
    /// finger-stopped damping, [`FingerDamping`]). Takes effect at the next pitch change
    /// or redesign. Never allocates.
    pub fn set_open_pitch(&mut self, pitch_hz: f64) {
        let nominal = self.params.open_freq_hz;
        self.open_pitch_hz = if pitch_hz.is_finite() {
            pitch_hz.clamp(nominal / peg_factor(), nominal * peg_factor())
        } else {
            nominal
        };
    }

    /// The tuned open pitch, Hz ([`Self::set_open_pitch`]).
    pub fn open_pitch_hz(&self) -> f64 {
        self.open_pitch_hz
    }

    /// Set the pitch and the length that sounds it (no retuning).
    pub(super) fn set_length(&mut self, pitch: f64) {
        self.pitch_hz = pitch;
        self.length_m = self.params.stopped_length_m(pitch);
    }

    /// Fundamental partial at the current length (stiff when stiffness is on), rad/sample.
    pub(super) fn current_w1(&self) -> f64 {
        let spec = self.spec(self.design_stopped);
        design::partial_omega(&spec, 1) / self.sample_rate_hz
    }

    pub(super) fn spec(&self, finger_stopped: bool) -> LoopSpec<'_> {
        LoopSpec {
            params: &self.params,
            length_m: self.length_m,
            sample_rate_hz: self.sample_rate_hz,
            stiffness: self.options.stiffness,
            finger_stopped,
            lossless: self.options.lossless,
            beta: self.beta,
        }
    }

    /// Pitch the loop filters were designed for, Hz.
    pub fn design_pitch_hz(&self) -> f64 {
        self.design_pitch_hz
    }

    /// True when β has moved more than [`BETA_REDESIGN_TOLERANCE`] (relative) from the β
    /// the loop was designed for (the loss split and the pure delay depend on it), the
    /// pitch more than [`GLIDE_REDESIGN_CENTS`] from the design pitch, or the string
    /// became stopped or open (finger-stopped damping).
    pub fn design_is_stale(&self) -> bool {
        let cents = 1200.0 * (self.pitch_hz / self.design_pitch_hz).log2();
        (self.beta / self.design_beta - 1.0).abs() > BETA_REDESIGN_TOLERANCE
            || cents.abs() > GLIDE_REDESIGN_CENTS
            || self.is_stopped() != self.design_stopped
    }

    /// Redesign the loop for the current pitch and β if it is stale, all at once; returns
    /// whether it did (a redesign in progress is dropped). The redesign keeps the pitch
    /// (the glide path and the design agree on it to their accuracy, well under a cent).
    /// Costs a whole loop design: offline callers only. The engine uses
    /// [`Self::start_redesign`] and [`Self::advance_redesign`] instead.
    pub fn refresh_design(&mut self) -> bool {
        if !self.design_is_stale() {
            return false;
        }
        self.redesign();
        self.retune(false);
        true
    }

    /// Begin a redesign for the current pitch and β if the design is stale and none is in
    /// progress; returns whether one began. No design work is done here: it is spread
    /// over [`Self::advance_redesign`] calls (issue 14: a pitch or β move must not run a
    /// whole design inside one audio block), while the current design keeps playing on
    /// the glide path. Never allocates.
    pub fn start_redesign(&mut self) -> bool {
        if self.pending.is_some() || !self.design_is_stale() {
            return false;
        }
        let stopped = self.is_stopped();
        let designer = LoopDesigner::new(&self.spec(stopped));
        self.pending = Some((designer, self.pitch_hz, self.beta, stopped));
        true
    }

    /// Drop the redesign in progress, if any (the current design stays).
    pub fn cancel_redesign(&mut self) {
        self.pending = None;
    }

    /// True while a redesign begun by [`Self::start_redesign`] is in progress.
    pub fn redesign_pending(&self) -> bool {
        self.pending.is_some()
    }

    /// Do one bounded step of the redesign in progress ([`LoopDesigner::step`], a few µs);
    /// when it completes, the new design replaces the old at once, click-free as a note
    /// change's (the delays are retuned on the glide path from the design's pitch to the
    /// current one, which may have moved on meanwhile). Returns whether a step was done.
    /// The result depends only on the spec taken at the start, not on how the steps were
    /// spread. Never allocates.
    pub fn advance_redesign(&mut self) -> bool {
        let Some((designer, pitch, beta, stopped)) = &mut self.pending else {
            return false;
        };
        if !designer.step() {
            return true;
        }
        let (pitch, beta, stopped) = (*pitch, *beta, *stopped);
        let Some(design) = designer.result().copied() else {
            return true;
        };
        self.pending = None;
        self.install(design, pitch, beta, stopped);
        self.retune(false);
        true
    }

    /// True when the loop is designed with the finger-stopped η_F × 3 at the current pitch
    /// ([`FingerDamping`]; "stopped" is more than a cent above the open pitch, as tuned by
    /// [`Self::set_open_pitch`]).
    pub(super) fn is_stopped(&self) -> bool {
        match self.options.finger_damping {
            FingerDamping::Open => false,
            FingerDamping::StoppedNotes => self.pitch_hz > self.open_pitch_hz * 1.0006,
            FingerDamping::Always => true,
        }
    }

    /// Design the loop for the current length and β, all at once.
    pub(super) fn redesign(&mut self) {
        let stopped = self.is_stopped();
        self.pending = None;
        let design = design::design_loop(&self.spec(stopped));
        self.install(design, self.pitch_hz, self.beta, stopped);
    }

    /// Put `design`, made for `pitch_hz`, `beta` and `stopped`, in the loop (the caller
    /// retunes the delays). At the design pitch the fundamental is the design's own w_1;
    /// away from it (a redesign that finished after the finger moved on) the current
    /// length's, as on the glide path.
    pub(super) fn install(&mut self, design: LoopDesign, pitch_hz: f64, beta: f64, stopped: bool) {
        self.design = design;
        self.design_beta = beta;
        self.design_pitch_hz = pitch_hz;
        self.design_stopped = stopped;
        self.w1 = if pitch_hz == self.pitch_hz {
            self.design.w1
        } else {
            self.current_w1()
        };
        self.bridge_loss_x_b = f64::NAN;
        let d = &self.design;
        self.tuned = TunedAtW1 {
            design_pure_delay: d.pure_delay_samples + d.bridge_loss.phase_delay(d.w1),
            ..TunedAtW1::STALE
        };
        self.loss.set(&self.design);
        self.num_dispersion = self.design.num_dispersion;
        for ap in &mut self.dispersion[..self.num_dispersion] {
            ap.set_coefficient(self.design.dispersion_coefficient);
        }
    }

    /// Move the bow to β (clamped to [min β, 0.5)). Cheap: delays, two Thiran
    /// coefficients and the bridge loss shelf; the finger loop keeps its design until
    /// [`Self::refresh_design`]. Integer-delay changes are click-free as in
    /// [`Self::glide`].
    pub fn set_beta(&mut self, beta: f64) {
        let beta = if beta.is_finite() {
            self.clamp_beta(beta)
        } else {
            0.1
        };
        if beta == self.beta {
            return;
        }
        self.beta = beta;
        self.retune(false);
    }

    /// Set every delay, Thiran fraction, the bridge shelf and the damping gains for the
    /// current length, β and design (§5.2). `force` re-centres every integer delay (after
    /// a note change); otherwise the integer parts keep their values within the
    /// hysteresis of [`tap`] (gliding pitch or β).
    pub(super) fn retune(&mut self, force: bool) {
        let x_b = self.beta * self.length_m;
        self.retune_bridge_shelf(force, x_b);
        let samples_per_m = self.samples_per_m;
        // The bridge side's round trip, samples.
        let rb = 2.0 * x_b * samples_per_m;
        self.retune_taps(force, rb);
        let per_sample = self.retune_damping(rb);
        if self.options.torsion {
            // Torsional round trips 2βL f_s/c_R and 2(1−β)L f_s/c_R (§5.2).
            let beta = self.beta;
            let trip = 2.0 * self.length_m * self.torsion_samples_per_m;
            let (q, lossless) = (self.params.torsion_q, self.options.lossless);
            self.torsion_bridge
                .set_round_trip(beta * trip, q, lossless, per_sample);
            self.torsion_finger
                .set_round_trip((1.0 - beta) * trip, q, lossless, per_sample);
        }
        self.place_touch();
    }

    /// The bridge-side loss shelf for the bow at `x_b` = βL, m (redesigned beyond its
    /// tolerance, or with `force`), and what depends only on ω_1, the design and the shelf.
    fn retune_bridge_shelf(&mut self, force: bool, x_b: f64) {
        // The bridge side's share of the loss follows x_b = βL (its target is β × the
        // loop's loss at a fixed frequency, ∝ βL). Within 0.1 % it is kept: the shelf's
        // design costs 48 bisection steps, too much per output sample while gliding.
        let drift = (x_b / self.bridge_loss_x_b - 1.0).abs();
        let mut shelf_moved = false;
        if force || drift.is_nan() || drift > BRIDGE_LOSS_RETUNE_TOLERANCE {
            self.bridge_loss = BridgeLoss::design(&self.spec(self.design_stopped));
            self.bridge_loss_x_b = x_b;
            shelf_moved = true;
        }
        // What depends only on w_1, the design and the shelf (`TunedAtW1`).
        let w1 = self.w1;
        if self.tuned.w1.w != w1 {
            self.tuned.w1 = Frequency::new(w1);
            self.tuned.pure_delay = self.pure_delay_target(&self.tuned.w1);
            shelf_moved = true;
        }
        if shelf_moved {
            self.tuned.bridge_loss_delay = self.bridge_loss.phase_delay_at(&self.tuned.w1);
        }
    }

    /// The bridge-side split D_b1 + D_b2 of the round trip `rb` (samples) and the finger
    /// loop's tap, so the loop's phase delay at ω_1 is the target (`force`: re-centre and
    /// re-split without hysteresis).
    fn retune_taps(&mut self, force: bool, rb: f64) {
        let at_w1 = self.tuned.w1;
        // Bridge side round trip rb = 2βL f_s/c = D_b1 + D_b2, D_b2 = k + Thiran. D_b1
        // stays within MAX_BRIDGE_SPLIT_DRIFT of half the trip (re-centred beyond), k
        // within the Thiran hysteresis.
        let centred = ((rb / 2.0).floor() as usize).max(1);
        let current = self.d_b1_idx + 1;
        let d_b1 = if !force
            && (current as f64 - rb / 2.0).abs() <= MAX_BRIDGE_SPLIT_DRIFT
            && rb - current as f64 >= FRAC_MIN
        {
            current
        } else {
            centred
        };
        let d_b2 = rb - d_b1 as f64;
        let k = tap::split(d_b2, self.from_bridge_tap.idx(), 0, !force);
        self.d_b1_idx = d_b1 - 1;
        let frac_b = d_b2 - k as f64;
        self.from_bridge_tap.set(k, frac_b);
        // Finger loop: with the bridge side, the pure delay the loop needs at ω_1.
        let bridge_pd = d_b1 as f64
            + k as f64
            // The tap's delay as it holds it (clamped; the coefficient map is its own inverse).
            + allpass::thiran_phase_delay(
                allpass::thiran_coefficient(self.from_bridge_tap.allpass().coefficient()),
                &at_w1,
            )
            + self.tuned.bridge_loss_delay;
        let finger_pd = self.tuned.pure_delay - bridge_pd;
        let int = tap::split(finger_pd, self.finger_tap.idx() + 1, 1, !force);
        let mut frac = finger_pd - int as f64;
        // The Thiran phase delay at w_1 differs slightly from its DC delay: iterate.
        // Its error changes with frac only by a factor L = O(w_1²) (∂/∂d of the series'
        // w² term; L < 0.007 at w_1 ≤ 0.1), so after a step of Δ the fraction is within
        // L·Δ of the fixed point: a step below 1e-9 samples leaves it within 1e-11, and
        // the loop stops there (two steps at every fundamental of the internal rates).
        for _ in 0..4 {
            let err = allpass::thiran_phase_delay(frac, &at_w1) - frac;
            let next = (finger_pd - int as f64 - err).clamp(0.3, 1.7);
            let settled = (next - frac).abs() < 1e-9;
            frac = next;
            if settled {
                break;
            }
        }
        self.finger_tap
            .set((int - 1).min(self.finger.max_delay()), frac);
    }

    /// The damping gains per trip for the bridge side's round trip `rb` (samples); returns
    /// the damping per sample (the torsion lines take it too).
    fn retune_damping(&mut self, rb: f64) -> f64 {
        let w1 = self.w1;
        // Damping per trip: the bridge side's share rb, the finger loop the rest of the
        // round trip 2π/ω_1 (§5.2), so the product is exp(−rate T_1).
        let shelf = self.bridge_loss.shelf;
        let shelf_gain = (1.0 - shelf.pole) / (1.0 - shelf.zero);
        let per_sample = self.damping_per_s / self.sample_rate_hz;
        if per_sample > 0.0 {
            let total = 2.0 * std::f64::consts::PI / w1;
            self.bridge_shelf_gain = shelf_gain * (-per_sample * rb).exp();
            self.finger_damping_gain = (-per_sample * (total - rb).max(0.0)).exp();
            self.loss.gain = self.design.gain * self.finger_damping_gain;
        } else {
            self.bridge_shelf_gain = shelf_gain;
            self.finger_damping_gain = 1.0;
            self.loss.gain = self.design.gain;
        }
        per_sample
    }

    /// The pure delay (integers + Thiran sections, at ω_1) that bridge side and finger
    /// loop must supply together, samples, plus the design's bridge-shelf delay at its
    /// fundamental (the caller subtracts the shelf in use). At the design pitch this is
    /// the design's value; gliding, the change of the loop target 2π/ω_1 less the change
    /// of the design filters' phase delay at ω_1 (the design's deliberate offset at the
    /// fundamental, which balances the partial errors, is kept).
    /// `at` is ω_1 (the current [`Self::current_w1`]) with its sine and cosine; the
    /// design's own pure delay is [`TunedAtW1::design_pure_delay`].
    pub(super) fn pure_delay_target(&self, at: &Frequency) -> f64 {
        let d = &self.design;
        let mut pure = self.tuned.design_pure_delay;
        if at.w != d.w1 {
            let two_pi = 2.0 * std::f64::consts::PI;
            let filters = d.loss_phase_delay_at(at) + d.dispersion_phase_delay_at(at);
            pure += two_pi / at.w - two_pi / d.w1 - (filters - d.filter_delay_fundamental);
        }
        pure
    }
}
