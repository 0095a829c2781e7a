//! The torsional lines of a string (docs/physics.md §1.2): one damped delay line per side of
//! the bow for the rotational waves, which the bow drives through the string's radius; the
//! limit on β they set (§5.4).

use super::*;

pub const MIN_TORSION_ROUND_TRIP: f64 = 2.0;

/// One torsional round-trip line (§5.1, §5.2): bow → rigid end (−1) → bow, with a Thiran
/// fractional delay and the loss H_R.
#[derive(Debug, Clone)]
pub(super) struct TorsionLine {
    /// Waves leaving the bow (surface velocity r θ̇), m/s.
    pub(super) line: DelayLine,
    /// The bow reads `line.read(idx)`: integer delay idx + 1.
    pub(super) idx: usize,
    /// Fractional part of the round trip.
    pub(super) frac: Allpass1,
    /// Loss (coefficients).
    pub(super) loss: TorsionLoss,
    /// Low-pass state y₁, m/s.
    pub(super) state: f64,
    /// Round trip (samples) the loss was designed for (NaN: none yet).
    pub(super) design_round_trip: f64,
    /// The loss's phase delay at its reference frequency, samples (with the design).
    pub(super) loss_delay: f64,
    /// Input gain of the low-pass: G (1 − p) times the extra damping of one trip
    /// ([`Waveguide::set_damping`]).
    pub(super) input_gain: f64,
}

impl TorsionLine {
    /// A silent line able to hold `max_delay` samples.
    ///
    /// - Allocates: the delay line.
    pub(super) fn new(max_delay: usize) -> Self {
        Self {
            line: DelayLine::new(max_delay),
            idx: 0,
            frac: Allpass1::thiran(1.0),
            loss: TorsionLoss::NONE,
            state: 0.0,
            design_round_trip: f64::NAN,
            loss_delay: TorsionLoss::NONE.phase_delay(TorsionLoss::NONE.w_ref),
            input_gain: 1.0,
        }
    }

    /// Set the round trip to `round_trip` samples (≥ [`MIN_TORSION_ROUND_TRIP`]) for quality
    /// factor `q`; the loss is redesigned when the trip moved by more than
    /// [`BETA_REDESIGN_TOLERANCE`] (relative) since its last design; `damping_per_sample`
    /// is the extra amplitude decay rate ÷ f_s (0 = none). Never allocates.
    pub(super) fn set_round_trip(
        &mut self,
        round_trip: f64,
        q: f64,
        lossless: bool,
        damping_per_sample: f64,
    ) {
        let round_trip = round_trip.max(MIN_TORSION_ROUND_TRIP);
        // The first call meets design_round_trip = NaN: redesign.
        let drift = (round_trip / self.design_round_trip - 1.0).abs();
        if drift.is_nan() || drift > BETA_REDESIGN_TOLERANCE {
            self.loss = TorsionLoss::design(round_trip, q, round_trip - 1.5, lossless);
            self.design_round_trip = round_trip;
            self.loss_delay = self.loss.phase_delay(self.loss.w_ref);
        }
        // Delay left for integer + Thiran, with the low-pass's delay at the line's
        // fundamental taken off; ≥ 1.5 by the design's delay cap.
        let d = (round_trip - self.loss_delay).max(1.5);
        let int = ((d - 0.5).floor().max(1.0)) as usize;
        self.idx = (int - 1).min(self.line.max_delay());
        self.frac
            .set_coefficient(allpass::thiran_coefficient(d - int as f64));
        let damping = if damping_per_sample > 0.0 {
            (-damping_per_sample * round_trip).exp()
        } else {
            1.0
        };
        self.input_gain = self.loss.gain * (1.0 - self.loss.pole) * damping;
    }

    /// The wave arriving back at the bow this sample: H_R(−read) (§5.3 step 3).
    #[inline(always)]
    pub(super) fn incoming(&mut self) -> f64 {
        let x = self.frac.tick(-self.line.read(self.idx));
        let p = self.loss.pole;
        let y = self.input_gain * x + p * self.state;
        self.state = y;
        y
    }

    /// Largest magnitude of anything the line holds (its whole buffer, the Thiran and
    /// low-pass states), m/s.
    pub(super) fn max_abs(&self) -> f64 {
        self.line
            .max_abs()
            .max(self.frac.energy().sqrt())
            .max(self.state.abs())
    }

    /// Z_R-less energy Σ w² of the waves in flight and the Thiran state, m²/s².
    pub(super) fn sum_squares(&self) -> f64 {
        self.line.sum_squares(self.idx + 1) + self.frac.energy()
    }

    pub(super) fn reset(&mut self) {
        self.line.reset();
        self.frac.reset();
        self.state = 0.0;
    }

    /// Flush denormals; true when all state is finite (the line: its `recent` newest
    /// samples, see [`Waveguide::housekeeping`]).
    pub(super) fn flush_denormals_and_check(&mut self, recent: usize) -> bool {
        let ok = self.line.flush_denormals_and_check_recent(recent);
        self.frac.flush_denormals();
        if self.state.abs() < crate::util::DENORMAL_FLOOR {
            self.state = 0.0;
        }
        ok && self.frac.is_finite() && self.state.is_finite()
    }
}

/// Largest torsional wave (surface velocity) an unbowed string may hold for its torsional
/// lines to be set to rest and skipped, m/s: 10⁻⁶ of a 0.1 m/s bow stroke, −120 dB `[ENG]`.
/// Unbowed (F_b = 0, f = 0), the torsional lines exchange nothing with the transverse
/// waves, so they only decay; at rest they would compute zeros, which is what skipping
/// them gives until the bow is set down again ([`Waveguide::tick`]).
pub const TORSION_IDLE_MPS: f64 = 1e-7;

impl Waveguide {
    /// Smallest β this string can be bowed at here: the transverse bridge side ≥ 2
    /// samples and, with torsion, the torsional bridge side ≥ [`MIN_TORSION_ROUND_TRIP`]
    /// samples (§5.4). [`Self::set_beta`] clamps to it.
    pub fn min_beta(&self) -> f64 {
        self.min_bow_distance_m / self.length_m
    }

    /// True when torsional waves are modelled.
    pub fn torsion(&self) -> bool {
        self.options.torsion
    }

    /// Outgoing torsional waves (§3.1, §5.3 step 7): each line gets the other side's
    /// incoming wave plus f/(2Z_R).
    #[inline(always)]
    pub(super) fn outgoing_torsion(&mut self, r_b: f64, r_f: f64, force_n: f64) {
        let half = force_n * self.y_torsion;
        self.torsion_bridge.line.push(r_f + half);
        self.torsion_finger.line.push(r_b + half);
    }
}
