//! Design of the string loop: loss filter, dispersion all-passes and fractional delays
//! (docs/physics.md §1.3, §1.4, §5.2).
//!
//! [ENG, deviation from §5.2 noted here and in the issue]: the stiffness dispersion of the
//! whole string is lumped into the finger-side loop (§5.2 allows this for β < 0.15; here
//! always). The loss is split: the bridge side gets a high-cut shelf [`BridgeLoss`]
//! (corner [`BRIDGE_LOSS_CORNER_HZ`]) matched to β × the Valette loss at
//! [`BRIDGE_LOSS_MATCH_HZ`], and the finger loop's filter is fitted to the rest, so the
//! loop's total is exact at the design β. A lossless bridge side would be wrong: while the
//! string sticks, the bow–bridge segment is a closed cavity whose Schelleng ripples must
//! decay, or they trigger secondary slips every period. When β moves at run time only the
//! bridge shelf follows; it has almost no loss at the low modes, so their Q-factors stay
//! put, and the high partials drift by about |Δβ|/β of the bridge share until the next
//! note redesigns the loop.
//!
//! - Loss: an overall gain G ≤ 1 times K first-order high-cut shelves
//!   H_k = (1 − p_k)/(1 − q_k) · (1 − q_k z⁻¹)/(1 − p_k z⁻¹), −0.9 ≤ q_k ≤ p_k < 1, with fixed
//!   log-spaced poles and zeros fitted by damped Gauss–Newton to the per-round-trip loss
//!   −πn/Q_n at the string's harmonics (relative error). Every shelf has |H| ≤ 1, so the
//!   loop is passive at every frequency.
//! - Dispersion: a cascade of M identical first-order all-passes (Van Duyne & Smith 1994)
//!   whose coefficient and M are chosen so that the partials land on n f_0 √(1 + B n²).
//! - Delays: the loop's total phase delay at the fundamental is matched exactly, by the
//!   finger-side integer delay plus a first-order Thiran all-pass; the bridge-side round
//!   trip 2βL f_s/c is realised exactly at low frequency.
//!
//! The design uses fixed-size arrays only: it never allocates. It is computed by a
//! [`LoopDesigner`] in bounded steps of a few µs (issue 14): [`design_loop`] runs them back
//! to back (engine build, offline callers; a few ms for a stiff cello string at 192 kHz),
//! and the engine spreads a redesign over the audio blocks while the old design plays on
//! (`Waveguide::start_redesign`), so no block runs a whole design. The designer evaluates
//! the same fits as the search it replaced ([`reference`](mod@reference), kept as the tests' oracle), more
//! cheaply: the harmonics' sin w, cos w and the fixed poles' part of the loss model are
//! computed once (one logarithm per shelf and point per evaluation, none in the passivity
//! scan, one atan2 per harmonic per dispersion trial), the coarse scan's single-section
//! delays are tabulated once for all section counts, and the golden sections reuse their
//! inner point (41 evaluations instead of 80).

mod designer;
pub mod reference;

pub use designer::LoopDesigner;

use super::allpass::{self, Frequency};
use super::presets::StringParams;
use nalgebra::Complex;
use std::f64::consts::PI;

/// Number of loss shelves.
pub const NUM_SHELVES: usize = 8;
/// Most dispersion all-pass sections.
pub const MAX_DISPERSION_SECTIONS: usize = 24;
/// Most harmonics used in the fits.
pub const MAX_FIT_HARMONICS: usize = 64;
/// Guard points of the loss fit above the fitted harmonics.
const NUM_GUARD_POINTS: usize = 12;
/// Weight of a guard point (relative error).
const GUARD_WEIGHT: f64 = 0.1;
/// Largest loss asked of the filter at a guard point, nepers per round trip.
const MAX_GUARD_LOSS_NEPERS: f64 = 6.0;
/// Points of the loss fit.
const LOSS_POINTS: usize = LOSS_FIT_HARMONICS + NUM_GUARD_POINTS;
/// Harmonics the loss fit uses (the 5 % Q target is for n ≤ 10; higher ones follow).
const LOSS_FIT_HARMONICS: usize = 24;
/// Harmonics the dispersion fit is judged on (the 0.5-cent target of §5.2 is for n ≤ 20).
const DISPERSION_FIT_HARMONICS: usize = 20;
/// Stop adding dispersion sections once every partial up to n = 20 is within this, cents.
const DISPERSION_TARGET_CENTS: f64 = 0.1;

/// What the loop must do.
#[derive(Debug, Clone, Copy)]
pub struct LoopSpec<'a> {
    /// The string.
    pub params: &'a StringParams,
    /// Playing length L, m.
    pub length_m: f64,
    /// Internal sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Bending stiffness dispersion on.
    pub stiffness: bool,
    /// Finger-stopped damping (η_F × 3).
    pub finger_stopped: bool,
    /// No loss at all (energy-conservation tests).
    pub lossless: bool,
    /// Bow position β the loss is split at (the bridge side takes β of it).
    pub beta: f64,
}

/// One loss shelf: pole p and zero q, −0.9 ≤ q ≤ p < 1 (a cut: |H| falls monotonically
/// from 1 at DC).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Shelf {
    /// Pole p.
    pub pole: f64,
    /// Zero q.
    pub zero: f64,
}

impl Shelf {
    /// ln|H(e^{iw})| with DC gain 1.
    fn log_mag(&self, w: f64) -> f64 {
        let s2 = (w / 2.0).sin().powi(2);
        let (p, q) = (self.pole, self.zero);
        // |1 − x e^{−iw}|² = (1 − x)² + 4 x sin²(w/2), free of cancellation near w = 0.
        ((1.0 - p).ln() - (1.0 - q).ln())
            + 0.5
                * (((1.0 - q).powi(2) + 4.0 * q * s2).ln()
                    - ((1.0 - p).powi(2) + 4.0 * p * s2).ln())
    }

    /// ∂ ln|H| / ∂q.
    fn dlog_mag_dq(&self, w: f64) -> f64 {
        let s2 = (w / 2.0).sin().powi(2);
        let q = self.zero;
        let den = (1.0 - q).powi(2) + 4.0 * q * s2;
        1.0 / (1.0 - q) + (q - w.cos()) / den
    }

    /// Phase delay −arg H/w, samples.
    fn phase_delay(&self, w: f64) -> f64 {
        self.phase_delay_at(&Frequency::new(w))
    }

    /// [`Self::phase_delay`] at a [`Frequency`] whose sine and cosine are known.
    fn phase_delay_at(&self, f: &Frequency) -> f64 {
        let (re, im) = self.phase_factor(f);
        -im.atan2(re) / f.w
    }

    /// arg H(e^{iw}) as the argument of one complex number (re, im): H's numerator
    /// 1 − q e^{−iw} times the conjugate of its denominator 1 − p e^{−iw}. Both have
    /// positive real parts (|p|, |q| < 1), so the argument of the product is the
    /// difference of theirs, within (−π, π): one atan2 where there were two.
    fn phase_factor(&self, f: &Frequency) -> (f64, f64) {
        let (nr, ni) = (1.0 - self.zero * f.cos_w, self.zero * f.sin_w);
        let (dr, di) = (1.0 - self.pole * f.cos_w, self.pole * f.sin_w);
        (nr * dr + ni * di, ni * dr - nr * di)
    }

    /// Frequency response (tests).
    pub fn response(&self, w: f64) -> Complex<f64> {
        let z1 = Complex::from_polar(1.0, -w);
        let g = (1.0 - self.pole) / (1.0 - self.zero);
        (Complex::new(1.0, 0.0) - z1 * self.zero) / (Complex::new(1.0, 0.0) - z1 * self.pole) * g
    }
}

/// Frequency at which the bridge-side shelf matches its share of the Valette loss, Hz.
pub const BRIDGE_LOSS_MATCH_HZ: f64 = 6000.0;
/// Corner (pole) frequency of the bridge-side shelf, Hz. Above the match frequency the
/// shelf is in its ∝ ω² region, which rises more slowly than the Valette loss, so its share
/// of the loss stays small at the low modes (their Q hardly depends on β) while it damps
/// the bow–bridge cavity's Schelleng ripples (≈ f_0/β and up).
pub const BRIDGE_LOSS_CORNER_HZ: f64 = 8000.0;

/// Distance from a closed-form root beyond which [`bisect_increasing`] decides a step
/// by the root alone. The roots are accurate to about 1e-16 / the slope of the function
/// bisected (≥ 5e-6 for the shelves here: ≤ 2e-11), and the function's rounding decides
/// a comparison only within about as much of the root, so 1e-7 leaves a wide margin.
const ROOT_MARGIN: f64 = 1e-7;

/// 48 bisection steps on [`lo`, `hi`] for where the increasing function behind `below`
/// (`below(x)`: f(x) < target) crosses its target, as the designs bisected before issue
/// 14; a step whose midpoint lies farther than [`ROOT_MARGIN`] from `root`, the crossing
/// in closed form, is decided by `root` without evaluating `below` (the same decision
/// there), so the result is the plain bisection's bit for bit at a fraction of its cost.
/// A `root` that is NaN decides nothing.
fn bisect_increasing(mut lo: f64, mut hi: f64, root: f64, below: impl Fn(f64) -> bool) -> f64 {
    for _ in 0..48 {
        let mid = 0.5 * (lo + hi);
        let is_below = if (mid - root).abs() > ROOT_MARGIN {
            mid < root
        } else {
            below(mid)
        };
        if is_below {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The root x = 2u/(2u + 1 + √(4u + 1)) of u x² − (2u + 1) x + u inside the unit circle,
/// i.e. the x ∈ (−1, 1) with x/(1 − x)² = u (NaN for u < −1/4 or u not finite).
fn unit_root(u: f64) -> f64 {
    2.0 * u / (2.0 * u + 1.0 + (4.0 * u + 1.0).sqrt())
}

/// The zero q of a shelf whose pole terms give `c` = ln(1 − p) − ½ ln((1 − p)² + 4p s²)
/// with ln|H(w)| = `want`, where s² = `s2` = sin²(w/2), in closed form (to rounding; NaN
/// where there is none): ln|H| = c + ½ ln(1 + 4q s²/(1 − q)²), so q/(1 − q)² =
/// (e^{2(want − c)} − 1)/(4 s²).
fn shelf_zero_estimate(c: f64, s2: f64, want: f64) -> f64 {
    unit_root(((2.0 * (want - c)).exp() - 1.0) / (4.0 * s2))
}

/// The bridge side's loss: a high-cut shelf with DC gain 1,
/// H_b = (1 − p)/(1 − q) · (1 − q z⁻¹)/(1 − p z⁻¹), q ≤ p.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BridgeLoss {
    /// The shelf (pole at [`BRIDGE_LOSS_CORNER_HZ`]).
    pub shelf: Shelf,
}

impl BridgeLoss {
    /// No loss.
    pub const NONE: Self = Self {
        shelf: Shelf {
            pole: 0.0,
            zero: 0.0,
        },
    };

    /// Match ln|H_b| to β × the Valette round-trip loss at [`BRIDGE_LOSS_MATCH_HZ`]
    /// (48 bisection steps on the zero, monotone). Cheap enough to follow β and the finger
    /// every sample (issue 14): the pole's terms are evaluated once, and the steps far from
    /// the closed-form root (`shelf_zero_estimate`) are decided by it without evaluating
    /// the shelf, so the result is [`Self::design_by_bisection`]'s bit for bit (unit test).
    pub fn design(spec: &LoopSpec) -> Self {
        let Some((pole, wh, want)) = Self::target(spec) else {
            return Self::NONE;
        };
        let s2 = (wh / 2.0).sin().powi(2);
        // Shelf::log_mag at wh with the pole's terms hoisted (the same arithmetic).
        let (ln_p, ln_pp) = (
            (1.0 - pole).ln(),
            ((1.0 - pole).powi(2) + 4.0 * pole * s2).ln(),
        );
        let log_mag = |q: f64| {
            (ln_p - (1.0 - q).ln()) + 0.5 * (((1.0 - q).powi(2) + 4.0 * q * s2).ln() - ln_pp)
        };
        let root = shelf_zero_estimate(ln_p - 0.5 * ln_pp, s2, want);
        let zero = bisect_increasing(-0.999, pole, root, |q| log_mag(q) < want);
        Self {
            shelf: Shelf { pole, zero },
        }
    }

    /// The pole, the match frequency w_h (rad/sample) and the target ln|H_b(w_h)| of the
    /// spec's bridge shelf (`None`: lossless).
    fn target(spec: &LoopSpec) -> Option<(f64, f64, f64)> {
        if spec.lossless {
            return None;
        }
        let fs = spec.sample_rate_hz;
        let wh = (2.0 * PI * BRIDGE_LOSS_MATCH_HZ / fs).min(0.8 * PI);
        let wc = (2.0 * PI * BRIDGE_LOSS_CORNER_HZ / fs).min(0.9 * PI);
        let beta = spec.beta.clamp(0.0, 0.5);
        let want = beta * valette_loop_log_mag(spec, wh * fs).max(-MAX_GUARD_LOSS_NEPERS);
        Some(((-wc).exp(), wh, want))
    }

    /// [`Self::design`] by bisection on the zero (48 steps, as before issue 14): the frozen
    /// reference design's bridge shelf (`design::reference`) and the closed form's oracle.
    pub fn design_by_bisection(spec: &LoopSpec) -> Self {
        let Some((pole, wh, want)) = Self::target(spec) else {
            return Self::NONE;
        };
        let (mut lo, mut hi) = (-0.999, pole);
        for _ in 0..48 {
            let mid = 0.5 * (lo + hi);
            if (Shelf { pole, zero: mid }).log_mag(wh) < want {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Self {
            shelf: Shelf {
                pole,
                zero: 0.5 * (lo + hi),
            },
        }
    }

    /// ln|H_b(e^{iw})|.
    pub fn log_mag(&self, w: f64) -> f64 {
        self.shelf.log_mag(w)
    }

    /// Phase delay −arg H_b/w, samples.
    pub fn phase_delay(&self, w: f64) -> f64 {
        self.shelf.phase_delay(w)
    }

    /// [`Self::phase_delay`] at a [`Frequency`] whose sine and cosine are known.
    pub fn phase_delay_at(&self, f: &Frequency) -> f64 {
        self.shelf.phase_delay_at(f)
    }
}

/// Loss of one torsional round-trip line for a frequency-independent Q_R (§1.2, §5.2):
/// an overall gain G ≤ 1 times a one-pole low-pass, H_R = G (1 − p)/(1 − p z⁻¹), 0 ≤ p < 1.
///
/// The target is the per-trip log magnitude −ω τ/(2 Q_R) of §5.2 (linear in ω). A one-pole
/// low-pass is ∝ ω² at low frequency, so it is matched at two frequencies: the line's own
/// fundamental w_a = 2π/τ (the first mode of the segment with rigid ends, rad/sample) and
/// w_b = 2 w_a (both capped below Nyquist). Between them the loss is within 6 % of the
/// target (the chord of c w² through w_a and 2 w_a); below w_a it is smaller (∝ ω²), above
/// 2 w_a larger (1.5× at 4 w_a) — the "mild low-pass" of §5.2. Q_R is only known to
/// 20–50 (§1.2), so this is well inside its uncertainty. G < 1 always (the chord of a concave curve lies below it at ω = 0), so the line is
/// passive at every frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorsionLoss {
    /// Overall gain G ≤ 1.
    pub gain: f64,
    /// Low-pass pole p ∈ [0, 1).
    pub pole: f64,
    /// Frequency w_a the delay is compensated at, rad/sample.
    pub w_ref: f64,
}

impl TorsionLoss {
    /// No loss (G = 1, p = 0).
    pub const NONE: Self = Self {
        gain: 1.0,
        pole: 0.0,
        w_ref: 0.1,
    };

    /// Design the loss of a round trip of `round_trip_samples` (τ f_s) for quality factor
    /// `q` (> 0), with the low-pass's low-frequency delay p/(1 − p) at most
    /// `max_delay_samples` (so the line keeps the samples its Thiran section needs).
    /// Lossless (or q not positive and finite) gives [`Self::NONE`]. Never allocates
    /// (48 bisection steps, most decided by the closed form `Self::pole_estimate`).
    pub fn design(round_trip_samples: f64, q: f64, max_delay_samples: f64, lossless: bool) -> Self {
        let tau = round_trip_samples.max(1.0);
        let w_a = (2.0 * PI / tau).min(0.2 * PI);
        let w_b = (2.0 * w_a).min(0.8 * PI);
        if lossless || !(q > 0.0 && q.is_finite()) {
            return Self {
                w_ref: w_a,
                ..Self::NONE
            };
        }
        let target = |w: f64| -w * tau / (2.0 * q);
        let want = target(w_a) - target(w_b);
        let m = max_delay_samples.max(0.0);
        let p_max = (m / (1.0 + m)).min(0.999);
        let diff = |p: f64| Self::lowpass_log_mag(p, w_a) - Self::lowpass_log_mag(p, w_b);
        let pole = if diff(p_max) <= want {
            p_max
        } else {
            // `diff` with sin²(w/2) hoisted (the same arithmetic), bisected as before issue
            // 14 with the steps far from the closed-form root decided by it.
            let (s_a, s_b) = ((w_a / 2.0).sin().powi(2), (w_b / 2.0).sin().powi(2));
            let lowpass =
                |p: f64, s2: f64| -0.5 * (1.0 + 4.0 * p * s2 / ((1.0 - p) * (1.0 - p))).ln();
            let root = Self::pole_estimate(s_a, s_b, want);
            bisect_increasing(0.0, p_max, root, |p| {
                lowpass(p, s_a) - lowpass(p, s_b) < want
            })
        };
        let gain = (target(w_a) - Self::lowpass_log_mag(pole, w_a))
            .min(0.0)
            .exp();
        Self {
            gain,
            pole,
            w_ref: w_a,
        }
    }

    /// The pole p whose low-pass loses `want` nepers more where sin²(w/2) = `s_b` than
    /// where it is `s_a`, in closed form (to rounding; NaN where there is none): with
    /// u = p/(1 − p)² the difference is ½ ln((1 + 4u s_b)/(1 + 4u s_a)), so
    /// u = (E − 1)/(4(s_b − E s_a)), E = e^{2 want}, and p is the root of
    /// u p² − (2u + 1) p + u inside the unit circle.
    fn pole_estimate(s_a: f64, s_b: f64, want: f64) -> f64 {
        let e = (2.0 * want).exp();
        let u = (e - 1.0) / (4.0 * (s_b - e * s_a));
        unit_root(u)
    }

    /// ln|(1 − p)/(1 − p e^{−iw})|.
    fn lowpass_log_mag(p: f64, w: f64) -> f64 {
        let s2 = (w / 2.0).sin().powi(2);
        -0.5 * (1.0 + 4.0 * p * s2 / ((1.0 - p) * (1.0 - p))).ln()
    }

    /// ln|H_R(e^{iw})|.
    pub fn log_mag(&self, w: f64) -> f64 {
        self.gain.ln() + Self::lowpass_log_mag(self.pole, w)
    }

    /// Phase delay of the low-pass at `w`, samples (p/(1 − p) as w → 0).
    pub fn phase_delay(&self, w: f64) -> f64 {
        (self.pole * w.sin()).atan2(1.0 - self.pole * w.cos()) / w
    }
}

/// The designed loop filters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopDesign {
    /// Overall loss gain G ≤ 1.
    pub gain: f64,
    /// Loss shelves (all [`NUM_SHELVES`] used; an unused shelf has q = p).
    pub shelves: [Shelf; NUM_SHELVES],
    /// Dispersion all-pass coefficient a (−1 < a < 1; negative for stiffness).
    pub dispersion_coefficient: f64,
    /// Number of dispersion sections M.
    pub num_dispersion: usize,
    /// The pure delay (integer delays plus Thiran sections, judged at the fundamental)
    /// that the bridge side and the finger loop together must supply, samples. Chosen so
    /// the partial errors for n ≤ 20 are balanced (minimax) rather than zero at n = 1.
    pub pure_delay_samples: f64,
    /// Phase delay of loss + dispersion filters at the fundamental, samples.
    pub filter_delay_fundamental: f64,
    /// Digital radian frequency of the fundamental partial, rad/sample.
    pub w1: f64,
    /// The bridge side's loss at the design β.
    pub bridge_loss: BridgeLoss,
    /// Worst partial error of the dispersion fit for n ≤ 20 (rigid ends), cents.
    pub max_partial_error_cents: f64,
}

impl LoopDesign {
    /// No filters at all (G = 1, no shelves' effect, no dispersion): what a
    /// [`LoopDesigner`] starts from, never a design to play.
    pub const PLACEHOLDER: Self = Self {
        gain: 1.0,
        shelves: [Shelf {
            pole: 0.0,
            zero: 0.0,
        }; NUM_SHELVES],
        dispersion_coefficient: 0.0,
        num_dispersion: 0,
        pure_delay_samples: 0.0,
        filter_delay_fundamental: 0.0,
        w1: 0.0,
        bridge_loss: BridgeLoss::NONE,
        max_partial_error_cents: 0.0,
    };

    /// Phase delay of the loss shelves at `w`, samples.
    pub fn loss_phase_delay(&self, w: f64) -> f64 {
        self.loss_phase_delay_at(&Frequency::new(w))
    }

    /// [`Self::loss_phase_delay`] at a [`Frequency`] whose sine and cosine are known.
    ///
    /// The shelves' phases add, so their sum is the argument of the product of their
    /// phase factors (`Shelf::phase_factor`) — one atan2 for all [`NUM_SHELVES`] (the glide path
    /// evaluates this every output sample, §5.3). The product's argument is the sum only
    /// while the sum stays within (−π, π): taken when every shelf's phase is below
    /// atan(1/4) (|im| ≤ re/4; at most 8 × 0.245 = 1.96 rad in all), as at and near the
    /// fundamental; otherwise the shelves' phases are summed one by one.
    pub fn loss_phase_delay_at(&self, f: &Frequency) -> f64 {
        let (mut re, mut im) = (1.0, 0.0);
        for s in &self.shelves {
            let (r, i) = s.phase_factor(f);
            if i.abs() > 0.25 * r {
                return self.shelves.iter().map(|s| s.phase_delay_at(f)).sum();
            }
            (re, im) = (re * r - im * i, re * i + im * r);
        }
        -im.atan2(re) / f.w
    }

    /// ln|H_loss(e^{iw})|.
    pub fn loss_log_mag(&self, w: f64) -> f64 {
        self.gain.ln() + self.shelves.iter().map(|s| s.log_mag(w)).sum::<f64>()
    }

    /// Phase delay of the dispersion cascade at `w`, samples.
    pub fn dispersion_phase_delay(&self, w: f64) -> f64 {
        self.dispersion_phase_delay_at(&Frequency::new(w))
    }

    /// [`Self::dispersion_phase_delay`] at a [`Frequency`] whose sine and cosine are known.
    pub fn dispersion_phase_delay_at(&self, f: &Frequency) -> f64 {
        self.num_dispersion as f64 * allpass::phase_delay_at(self.dispersion_coefficient, f)
    }
}

/// Radian frequency (rad/s) of partial `n` for the spec: stiff partials when stiffness is
/// on, harmonic otherwise (§1.3).
pub fn partial_omega(spec: &LoopSpec, n: usize) -> f64 {
    let f0 = spec.params.wave_speed_mps() / (2.0 * spec.length_m);
    let nf = n as f64;
    let stretch = if spec.stiffness {
        (1.0 + spec.params.inharmonicity(spec.length_m) * nf * nf).sqrt()
    } else {
        1.0
    };
    2.0 * PI * nf * f0 * stretch
}

/// Valette Q of partial `n` (§1.4) at its own frequency, with k from the dispersion
/// relation (the bending-loss term uses the string's EI whether or not dispersion is on).
pub fn partial_q(spec: &LoopSpec, n: usize) -> f64 {
    let omega = partial_omega(spec, n);
    let p = spec.params;
    let ei = p.bending_stiffness_nm2;
    let k = if spec.stiffness {
        p.wavenumber(omega, ei)
    } else {
        omega / p.wave_speed_mps()
    };
    p.valette_q_at(omega, k, ei, spec.finger_stopped)
}

/// Valette loss of one round trip at radian frequency `omega` (rad/s), as a log
/// magnitude: −ω τ/(2Q_V(ω)) with τ = 2L k/ω the loop's phase delay (§1.4, §5.2).
pub fn valette_loop_log_mag(spec: &LoopSpec, omega: f64) -> f64 {
    let p = spec.params;
    let ei = p.bending_stiffness_nm2;
    let k = if spec.stiffness {
        p.wavenumber(omega, ei)
    } else {
        omega / p.wave_speed_mps()
    };
    -spec.length_m * k / p.valette_q_at(omega, k, ei, spec.finger_stopped)
}

/// Number of harmonics used in the fits: those below min(0.45 f_s, 20 kHz), at most
/// [`MAX_FIT_HARMONICS`], at least 1.
fn num_fit_harmonics(spec: &LoopSpec) -> usize {
    let limit = (0.45 * spec.sample_rate_hz).min(20_000.0) * 2.0 * PI;
    let mut n = 1;
    while n < MAX_FIT_HARMONICS && partial_omega(spec, n + 1) < limit {
        n += 1;
    }
    n
}

/// Frequencies checked for passivity of the loss filter (2049 points, from the
/// reference).
const PASSIVITY_GRID: usize = 2048;

/// Weight of the fundamental's error in the dispersion fit (see the designer's
/// `dispersion_error`).
const FUNDAMENTAL_WEIGHT: f64 = 4.0;

/// Design the loop for `spec` (see the module doc): all the steps of a [`LoopDesigner`]
/// at once. Never allocates.
pub fn design_loop(spec: &LoopSpec) -> LoopDesign {
    *LoopDesigner::new(spec).finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::string::presets::{CELLO_C2, CELLO_D3, VIOLIN_E5};

    fn spec(p: &StringParams, fs: f64, stiffness: bool, stopped: bool) -> LoopSpec<'_> {
        LoopSpec {
            params: p,
            length_m: p.open_length_m(),
            sample_rate_hz: fs,
            stiffness,
            finger_stopped: stopped,
            lossless: false,
            beta: 0.1,
        }
    }

    /// The loss fit (bridge share + finger loop) puts −πn/Q_n within 4 % for n = 1..10
    /// (the string test allows 5 % end to end; the worst case is C2 at 96 kHz, 3.3 %), for several strings, rates and both damping variants.
    #[test]
    fn loss_fit_matches_valette() {
        let mut worst: f64 = 0.0;
        for p in [&CELLO_C2, &CELLO_D3, &VIOLIN_E5] {
            for fs in [96_000.0, 132_300.0, 192_000.0] {
                for stopped in [false, true] {
                    let mut s = spec(p, fs, true, stopped);
                    if stopped {
                        // A stopped note a major second up.
                        s.length_m /= 2f64.powf(2.0 / 12.0);
                    }
                    let d = design_loop(&s);
                    for n in 1..=10 {
                        let w = partial_omega(&s, n) / fs;
                        let want = -PI * n as f64 / partial_q(&s, n);
                        let got = d.loss_log_mag(w) + d.bridge_loss.log_mag(w);
                        worst = worst.max(((got - want) / want).abs());
                    }
                    assert!(worst < 0.04, "worst relative loss error {worst}");
                    // Passive everywhere.
                    for i in 1..1000 {
                        assert!(d.loss_log_mag(i as f64 * PI / 1000.0) <= 1e-12);
                        assert!(d.bridge_loss.log_mag(i as f64 * PI / 1000.0) <= 1e-12);
                    }
                }
            }
        }
    }

    /// The loss shelves' phase delay as one atan2 of the product of their phase factors
    /// (`LoopDesign::loss_phase_delay_at`) is the sum of the shelves' own phase delays to
    /// rounding, near the fundamental (the glide path) and over the whole band (where the
    /// product may fall back to the sum), for several strings, rates and stopped lengths.
    #[test]
    fn loss_phase_delay_product_is_the_sum() {
        let mut product_taken = 0;
        for p in [&CELLO_C2, &CELLO_D3, &VIOLIN_E5] {
            for fs in [44_100.0, 96_000.0, 192_000.0] {
                for stopped in [false, true] {
                    let mut s = spec(p, fs, true, stopped);
                    if stopped {
                        s.length_m /= 2f64.powf(7.0 / 12.0);
                    }
                    let d = design_loop(&s);
                    let near = (0..=40).map(|i| d.w1 * 2f64.powf((i as f64 - 20.0) / 40.0));
                    let band = (1..200).map(|i| i as f64 * PI / 200.0);
                    for w in near.chain(band) {
                        let f = Frequency::new(w);
                        let sum: f64 = d.shelves.iter().map(|s| s.phase_delay_at(&f)).sum();
                        let two = d.shelves.iter().map(|s| {
                            let arg = |x: f64| (x * f.sin_w).atan2(1.0 - x * f.cos_w);
                            -(arg(s.zero) - arg(s.pole)) / w
                        });
                        let got = d.loss_phase_delay_at(&f);
                        let scale = 1.0 + sum.abs();
                        assert!(
                            (got - sum).abs() < 1e-12 * scale,
                            "{} at w {w}: {got} vs {sum}",
                            p.name
                        );
                        assert!((two.sum::<f64>() - sum).abs() < 1e-12 * scale);
                        let fits = d.shelves.iter().all(|s| {
                            let (r, i) = s.phase_factor(&f);
                            i.abs() <= 0.25 * r
                        });
                        product_taken += fits as usize;
                    }
                }
            }
        }
        // The product is what the glide path takes: at least every point near the
        // fundamental (18 designs × 41 points).
        assert!(
            product_taken >= 18 * 41,
            "product taken at {product_taken} points"
        );
    }

    /// The bridge shelf of `BridgeLoss::design` (most bisection steps decided by the
    /// closed-form root) is the plain bisection's bit for bit, over strings, rates, β (to
    /// the clamp at 0.5) and stopped lengths; and the closed form alone is that root to
    /// rounding, so it does decide most steps.
    #[test]
    fn bridge_loss_is_the_bisections() {
        let mut worst: f64 = 0.0;
        for p in [&CELLO_C2, &CELLO_D3, &VIOLIN_E5] {
            for fs in [44_100.0, 96_000.0, 192_000.0, 384_000.0] {
                for stopped in [false, true] {
                    for beta in [0.0, 0.003, 0.02, 0.1, 0.25, 0.499, 0.7] {
                        for semitones in [0.0, 7.0, 24.0] {
                            let mut s = spec(p, fs, true, stopped);
                            s.length_m /= 2f64.powf(semitones / 12.0);
                            s.beta = beta;
                            let fast = BridgeLoss::design(&s);
                            assert_eq!(fast, BridgeLoss::design_by_bisection(&s), "{s:?}");
                            let (pole, wh, want) = BridgeLoss::target(&s).unwrap();
                            let s2 = (wh / 2.0).sin().powi(2);
                            let c = (1.0 - pole).ln()
                                - 0.5 * ((1.0 - pole).powi(2) + 4.0 * pole * s2).ln();
                            let root = shelf_zero_estimate(c, s2, want).clamp(-0.999, pole);
                            worst = worst.max((root - fast.shelf.zero).abs());
                        }
                    }
                }
            }
        }
        assert!(worst < 1e-12, "worst closed-form zero error {worst}");
        let mut lossless = spec(&CELLO_D3, 96_000.0, true, false);
        lossless.lossless = true;
        assert_eq!(BridgeLoss::design(&lossless), BridgeLoss::NONE);
    }

    /// The torsional pole of `TorsionLoss::design` is a plain 48-step bisection's (the
    /// search before issue 14) bit for bit, over round trips, Q_R and delay caps,
    /// including the capped case; the closed form alone is it to rounding.
    #[test]
    fn torsion_loss_is_the_bisections() {
        let mut worst: f64 = 0.0;
        for tau in [2.0, 3.7, 8.0, 20.0, 55.5, 300.0, 2000.0] {
            for q in [5.0, 20.0, 30.0, 50.0, 400.0] {
                for cap in [0.1, 0.5, tau - 1.5, 100.0] {
                    let d = TorsionLoss::design(tau, q, cap, false);
                    let w_a = (2.0 * PI / tau).min(0.2 * PI);
                    let w_b = (2.0 * w_a).min(0.8 * PI);
                    let want = (w_b - w_a) * tau / (2.0 * q);
                    let m: f64 = cap.max(0.0);
                    let p_max = (m / (1.0 + m)).min(0.999);
                    let diff = |p: f64| {
                        TorsionLoss::lowpass_log_mag(p, w_a) - TorsionLoss::lowpass_log_mag(p, w_b)
                    };
                    if diff(p_max) <= want {
                        assert_eq!(d.pole, p_max);
                        continue;
                    }
                    let (mut lo, mut hi) = (0.0, p_max);
                    for _ in 0..48 {
                        let mid = 0.5 * (lo + hi);
                        if diff(mid) < want {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    assert_eq!(d.pole, 0.5 * (lo + hi), "{tau} {q} {cap}");
                    let (s_a, s_b) = ((w_a / 2.0).sin().powi(2), (w_b / 2.0).sin().powi(2));
                    worst = worst.max((TorsionLoss::pole_estimate(s_a, s_b, want) - d.pole).abs());
                }
            }
        }
        assert!(worst < 1e-12, "worst closed-form pole error {worst}");
    }

    /// The dispersion fit is within 0.3 cent for n ≤ 20 on the cello strings (the string
    /// test allows 0.5 end to end).
    #[test]
    fn dispersion_fit() {
        for p in [&CELLO_C2, &CELLO_D3] {
            for fs in [96_000.0, 192_000.0] {
                let d = design_loop(&spec(p, fs, true, false));
                assert!(d.max_partial_error_cents < 0.3, "{} {fs}: {d:?}", p.name);
                assert!(d.num_dispersion > 0);
            }
        }
    }

    /// The torsional loss is within 7 % of −w τ/(2Q) between the line's fundamental and 2×
    /// it, passive, and lossless when asked.
    #[test]
    fn torsion_loss_matches_q() {
        for tau in [4.0, 22.6, 229.0] {
            let d = TorsionLoss::design(tau, 30.0, tau - 1.5, false);
            assert!(d.gain <= 1.0 && (0.0..1.0).contains(&d.pole));
            let w_a = (2.0 * PI / tau).min(0.2 * PI);
            for k in 0..=4 {
                let w = w_a * (1.0 + 0.25 * k as f64);
                if w > 0.8 * PI {
                    break;
                }
                let want = -w * tau / 60.0;
                let got = d.log_mag(w);
                assert!(
                    (got / want - 1.0).abs() < 0.07,
                    "tau {tau} w {w}: {got} vs {want}"
                );
            }
            for i in 0..100 {
                assert!(d.log_mag(i as f64 * PI / 100.0) <= 1e-15);
            }
        }
        assert_eq!(TorsionLoss::design(10.0, 30.0, 8.0, true).gain, 1.0);
    }

    /// Worst relative loss error for n ≤ 10 (bridge share + finger loop).
    fn q_error(s: &LoopSpec, d: &LoopDesign) -> f64 {
        (1..=10)
            .map(|n| {
                let w = partial_omega(s, n) / s.sample_rate_hz;
                let want = -PI * n as f64 / partial_q(s, n);
                let got = d.loss_log_mag(w) + d.bridge_loss.log_mag(w);
                ((got - want) / want).abs()
            })
            .fold(0.0, f64::max)
    }

    /// The design equals the reference search it replaced (`reference`, the loop design
    /// before issue 14) in accuracy: the same section count, the coefficient within
    /// 1e-3, the worst partial error within 0.02 cent and the worst Q error (n ≤ 10)
    /// within 1 % of the reference's, over the cello strings open and stopped a fifth up,
    /// at 96 and 192 kHz, with and without stiffness (both fits are the same damped
    /// Gauss–Newton and search; they differ by rounding, which the loss fit's 200 slow
    /// iterations amplify to a few tenths of a per cent). Both are passive.
    #[test]
    fn matches_reference_design() {
        use crate::string::presets::{CELLO_A3, CELLO_G2};
        let mut worst = (0.0f64, 0.0f64);
        for p in [&CELLO_C2, &CELLO_G2, &CELLO_D3, &CELLO_A3] {
            for fs in [96_000.0, 192_000.0] {
                for (stopped, semitones) in [(false, 0.0), (true, 7.0)] {
                    for stiffness in [true, false] {
                        let mut s = spec(p, fs, stiffness, stopped);
                        s.length_m /= 2f64.powf(semitones / 12.0);
                        let new = design_loop(&s);
                        let old = reference::design_loop(&s);
                        let what = format!("{} {fs} {stopped} {stiffness}", p.name);
                        assert_eq!(new.num_dispersion, old.num_dispersion, "{what}");
                        assert!(
                            (new.dispersion_coefficient - old.dispersion_coefficient).abs() < 1e-3,
                            "{what}: {new:?} vs {old:?}"
                        );
                        let dc = new.max_partial_error_cents - old.max_partial_error_cents;
                        let dq = q_error(&s, &new) - q_error(&s, &old);
                        assert!(dc < 0.02 && dq < 0.01, "{what}: {dc} cents, {dq} Q");
                        worst = (worst.0.max(dc), worst.1.max(dq));
                        for i in 1..1000 {
                            assert!(new.loss_log_mag(i as f64 * PI / 1000.0) <= 1e-12);
                        }
                    }
                }
            }
        }
        eprintln!(
            "worst excess over the reference: {:.4} cents, {:.4} in Q",
            worst.0, worst.1
        );
    }

    /// A design spread over steps is the same whatever the spread: stepping one at a time
    /// gives exactly `design_loop`'s result, and no step is a large share of the whole
    /// (the dispersion steps do at most EVALS_PER_STEP fresh evaluations, and the whole
    /// design takes hundreds of steps).
    #[test]
    fn stepped_design_is_design_loop() {
        let s = spec(&CELLO_D3, 192_000.0, true, false);
        let mut d = LoopDesigner::new(&s);
        let mut steps = 0;
        while !d.step() {
            steps += 1;
            assert!(d.result().is_none());
        }
        assert_eq!(d.result(), Some(&design_loop(&s)));
        assert!(steps > 50, "{steps} steps");
        // A finished designer stays finished.
        assert!(d.step());
    }

    #[test]
    fn shelf_formulas_match_response() {
        let s = Shelf {
            pole: 0.99,
            zero: 0.95,
        };
        for &w in &[0.001, 0.05, 0.7, 3.0] {
            let h = s.response(w);
            assert!((h.norm().ln() - s.log_mag(w)).abs() < 1e-10);
            assert!((-h.arg() / w - s.phase_delay(w)).abs() < 1e-8);
            let dq = 1e-7;
            let s2 = Shelf {
                pole: 0.99,
                zero: 0.95 + dq,
            };
            let fd = (s2.log_mag(w) - s.log_mag(w)) / dq;
            assert!((fd - s.dlog_mag_dq(w)).abs() < 1e-4 * (1.0 + fd.abs()));
        }
    }
}
