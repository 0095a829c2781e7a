//! The loop design as a resumable computation (issue 14): [`LoopDesigner`] holds the
//! whole state of one design in fixed-size arrays and advances it one bounded
//! [`LoopDesigner::step`] at a time, so the engine can spread a redesign over several
//! audio blocks while the old design plays on (`Waveguide::start_redesign`), and
//! [`super::design_loop`] runs the same steps back to back. The result depends only on
//! the spec, never on how the steps were spread.
//!
//! What one step does (each a few µs in release):
//! 1. the targets at the harmonics and the guard points (§5.2, as the module doc says);
//! 2. up to four iterations (or retries with more damping) of the loss fit;
//! 3. a slice of the passivity scan, then its local refinement;
//! 4. the phase that dispersion and pure delay must supply at the harmonics;
//! 5. up to [`EVALS_PER_STEP`] fresh evaluations of the dispersion fit (or, once the
//!    scan's single-section delays are tabulated, a whole scan of one section count).
//!
//! It computes the same fits as [`super::reference`](mod@super::reference) (see the parent module doc for what
//! is cheaper): the loss by the reference's damped Gauss–Newton (same parameters, start,
//! damping schedule and 200-iteration cap), the passivity
//! scan on the same 2049-point grid (as products of |H|² ratios, refined by a golden
//! section around the largest point), and the dispersion by the reference's coarse scan
//! and golden section for M = 1, 2, … until [`DISPERSION_TARGET_CENTS`] is reached.
//! Results differ from the reference's by rounding only (amplified to a few tenths of a
//! per cent in Q by the loss fit's slow iterations; `super::tests` bounds it).

use super::{
    BridgeLoss, DISPERSION_FIT_HARMONICS, DISPERSION_TARGET_CENTS, FUNDAMENTAL_WEIGHT,
    GUARD_WEIGHT, LOSS_FIT_HARMONICS, LOSS_POINTS, LoopDesign, LoopSpec, MAX_DISPERSION_SECTIONS,
    MAX_FIT_HARMONICS, MAX_GUARD_LOSS_NEPERS, NUM_GUARD_POINTS, NUM_SHELVES, PASSIVITY_GRID, Shelf,
    num_fit_harmonics, partial_omega, partial_q, valette_loop_log_mag,
};
use crate::string::presets::StringParams;
use nalgebra::{SMatrix, SVector};
use std::f64::consts::PI;

/// Parameters of the loss fit: ln G and one depth per shelf.
const P: usize = NUM_SHELVES + 1;

/// Most Gauss–Newton iterations of the loss fit (the reference's 200).
const MAX_GN_ITERATIONS: usize = 200;
/// Most tries (damping increases) per iteration.
const MAX_TRIES: usize = 10;

/// Loss-fit iterations or retries per step.
const LOSS_WORK_PER_STEP: usize = 4;

/// Passivity grid points scanned per step.
const PASSIVITY_CHUNK: usize = 512;
/// Golden-section steps refining the largest grid point of the passivity scan.
const PASSIVITY_REFINE_STEPS: usize = 40;

/// Dispersion-fit evaluations per step (each one atan2 per judged harmonic).
pub const EVALS_PER_STEP: usize = 8;
/// Grid of the coarse scan of the coefficient (the reference's): magnitudes g = 1..47.
const SCAN_GRID: usize = 48;
/// Points of the coarse scan (both signs).
const SCAN_POINTS: usize = 2 * (SCAN_GRID - 1);
/// Golden-section steps on the bracket around the scan's best point (the reference
/// took 40).
const GOLDEN_STEPS: usize = 40;
/// Smallest and largest coefficient tried (as the reference).
const A_MIN: f64 = -0.985;
const A_MAX: f64 = 0.9;

/// 1/φ, the golden section ratio.
const GR: f64 = 0.618_033_988_749_895;

/// A golden-section minimiser driven one evaluation at a time ("ask, then tell").
#[derive(Debug, Clone, Copy)]
struct Golden {
    lo: f64,
    hi: f64,
    x1: f64,
    x2: f64,
    f1: f64,
    f2: f64,
    /// Which point is asked next: 1 (x1), 2 (x2).
    want: u8,
    /// Steps still to take after both interior points are known.
    left: usize,
    /// Both interior points evaluated once.
    primed: bool,
}

impl Golden {
    fn new(lo: f64, hi: f64, steps: usize) -> Self {
        Self {
            lo,
            hi,
            x1: hi - GR * (hi - lo),
            x2: lo + GR * (hi - lo),
            f1: f64::NAN,
            f2: f64::NAN,
            want: 1,
            left: steps,
            primed: false,
        }
    }

    fn done(&self) -> bool {
        self.primed && self.left == 0
    }

    fn ask(&self) -> f64 {
        if self.want == 1 { self.x1 } else { self.x2 }
    }

    fn tell(&mut self, f: f64) {
        if self.want == 1 {
            self.f1 = f;
        } else {
            self.f2 = f;
        }
        if !self.primed {
            if self.want == 1 {
                self.want = 2;
                return;
            }
            self.primed = true;
        } else {
            self.left -= 1;
        }
        if self.left == 0 {
            return;
        }
        // The reference's rule: keep the side of the smaller value (ties go right).
        if self.f1 < self.f2 {
            self.hi = self.x2;
            self.x2 = self.x1;
            self.f2 = self.f1;
            self.x1 = self.hi - GR * (self.hi - self.lo);
            self.want = 1;
        } else {
            self.lo = self.x1;
            self.x1 = self.x2;
            self.f1 = self.f2;
            self.x2 = self.lo + GR * (self.hi - self.lo);
            self.want = 2;
        }
    }

    /// The midpoint of the final bracket.
    fn best(&self) -> f64 {
        0.5 * (self.lo + self.hi)
    }
}

/// Where a design is.
#[derive(Debug, Clone, Copy)]
enum Stage {
    Targets,
    LossFit { iteration: usize },
    LossStep { iteration: usize, tries: usize },
    Passivity { next: usize },
    PassivityRefine,
    Need,
    Dispersion,
    Done,
}

/// Where the dispersion search is.
#[derive(Debug, Clone, Copy)]
enum Search {
    /// Fit M sections: the coarse scan of a (the reference's grid) from scan point `j`,
    /// with the best (cents, point) so far.
    Scan {
        m: usize,
        j: usize,
        best: (f64, usize),
    },
    /// Fit M sections: golden section on the bracket around the scan's best point.
    Golden { m: usize, g: Golden },
}

/// The state of one loop design (see the module doc). Fixed size, never allocates.
#[derive(Debug, Clone)]
pub struct LoopDesigner {
    params: StringParams,
    length_m: f64,
    sample_rate_hz: f64,
    stiffness: bool,
    finger_stopped: bool,
    lossless: bool,
    beta: f64,
    stage: Stage,
    /// Harmonics used in the fits.
    n: usize,
    /// Digital frequencies of the harmonics, rad/sample.
    w: [f64; MAX_FIT_HARMONICS],
    /// Loop phase delay 2πn/w_n of each harmonic, samples.
    total: [f64; MAX_FIT_HARMONICS],
    bridge_loss: BridgeLoss,
    // Loss fit: points, their weights and precomputed terms.
    loss_points: usize,
    loss_w: [f64; LOSS_POINTS],
    loss_target: [f64; LOSS_POINTS],
    /// Weight / |target| of each point.
    loss_scale: [f64; LOSS_POINTS],
    /// sin²(w/2) of each point.
    loss_s2: [f64; LOSS_POINTS],
    /// cos w of each point.
    loss_cos: [f64; LOSS_POINTS],
    /// The fixed poles' part of the model, Σ_k ln(1 − p_k) − ½ ln((1 − p_k)² + 4 p_k s²).
    loss_pole_part: [f64; LOSS_POINTS],
    poles: [f64; NUM_SHELVES],
    /// Fit parameters (ln G, u_1..u_K) and their cost.
    x: [f64; P],
    cost: f64,
    /// JᵀJ and Jᵀr at `x` (J the Jacobian of the weighted residuals).
    jtj: SMatrix<f64, P, P>,
    jtr: SVector<f64, P>,
    /// Levenberg–Marquardt damping λ (relative, on the diagonal).
    lambda: f64,
    /// Largest passivity-grid value of ln|H| so far and where (grid index).
    excess: (f64, usize),
    design: LoopDesign,
    // Dispersion fit.
    nd: usize,
    need: [f64; DISPERSION_FIT_HARMONICS],
    sin_w: [f64; DISPERSION_FIT_HARMONICS],
    cos_w: [f64; DISPERSION_FIT_HARMONICS],
    err: [f64; DISPERSION_FIT_HARMONICS],
    search: Search,
    /// Best (worst cents, M, a) so far.
    best: (f64, usize, f64),
    /// Single-section phase delays of the scan points at the judged harmonics, and how
    /// many are computed.
    scan_delays: [[f64; DISPERSION_FIT_HARMONICS]; SCAN_POINTS],
    scan_ready: usize,
    /// Evaluations of the dispersion fit so far (diagnostics).
    evaluations: usize,
}

impl LoopDesigner {
    /// A design of `spec`, not yet started (no work done here).
    pub fn new(spec: &LoopSpec) -> Self {
        Self {
            params: *spec.params,
            length_m: spec.length_m,
            sample_rate_hz: spec.sample_rate_hz,
            stiffness: spec.stiffness,
            finger_stopped: spec.finger_stopped,
            lossless: spec.lossless,
            beta: spec.beta,
            stage: Stage::Targets,
            n: 0,
            w: [0.0; MAX_FIT_HARMONICS],
            total: [0.0; MAX_FIT_HARMONICS],
            bridge_loss: BridgeLoss::NONE,
            loss_points: 0,
            loss_w: [0.0; LOSS_POINTS],
            loss_target: [0.0; LOSS_POINTS],
            loss_scale: [0.0; LOSS_POINTS],
            loss_s2: [0.0; LOSS_POINTS],
            loss_cos: [0.0; LOSS_POINTS],
            loss_pole_part: [0.0; LOSS_POINTS],
            poles: [0.0; NUM_SHELVES],
            x: [0.0; P],
            cost: f64::INFINITY,
            jtj: SMatrix::zeros(),
            jtr: SVector::zeros(),
            lambda: 1e-3,
            excess: (f64::NEG_INFINITY, 0),
            design: LoopDesign::PLACEHOLDER,
            nd: 0,
            need: [0.0; DISPERSION_FIT_HARMONICS],
            sin_w: [0.0; DISPERSION_FIT_HARMONICS],
            cos_w: [0.0; DISPERSION_FIT_HARMONICS],
            err: [0.0; DISPERSION_FIT_HARMONICS],
            search: Self::start_search(1),
            best: (f64::INFINITY, 0, 0.0),
            scan_delays: [[0.0; DISPERSION_FIT_HARMONICS]; SCAN_POINTS],
            scan_ready: 0,
            evaluations: 0,
        }
    }

    /// The spec this design is for.
    pub fn spec(&self) -> LoopSpec<'_> {
        LoopSpec {
            params: &self.params,
            length_m: self.length_m,
            sample_rate_hz: self.sample_rate_hz,
            stiffness: self.stiffness,
            finger_stopped: self.finger_stopped,
            lossless: self.lossless,
            beta: self.beta,
        }
    }

    /// True once the design is complete.
    pub fn is_done(&self) -> bool {
        matches!(self.stage, Stage::Done)
    }

    /// The finished design (`None` until [`Self::is_done`]).
    pub fn result(&self) -> Option<&LoopDesign> {
        self.is_done().then_some(&self.design)
    }

    /// Evaluations of the dispersion fit so far (diagnostics and tests).
    pub fn dispersion_evaluations(&self) -> usize {
        self.evaluations
    }

    /// Do one bounded piece of the design; returns [`Self::is_done`]. Never allocates.
    pub fn step(&mut self) -> bool {
        match self.stage {
            Stage::Targets => self.targets(),
            Stage::LossFit { .. } | Stage::LossStep { .. } => {
                // Up to LOSS_WORK_PER_STEP iterations or retries (each a few dozen
                // logarithms): the fit's 200 iterations are most of a design's work.
                for _ in 0..LOSS_WORK_PER_STEP {
                    match self.stage {
                        Stage::LossFit { iteration } => self.loss_iteration(iteration),
                        Stage::LossStep { iteration, tries } => self.try_step(iteration, tries),
                        _ => break,
                    }
                }
            }
            Stage::Passivity { next } => self.passivity_scan(next),
            Stage::PassivityRefine => self.passivity_refine(),
            Stage::Need => self.need(),
            Stage::Dispersion => {
                for _ in 0..EVALS_PER_STEP {
                    if self.dispersion_step() {
                        break;
                    }
                }
            }
            Stage::Done => {}
        }
        self.is_done()
    }

    /// Run to completion.
    pub fn finish(&mut self) -> &LoopDesign {
        while !self.step() {}
        &self.design
    }

    // ----------------------------------------------------------------------------------
    // 1. Targets
    // ----------------------------------------------------------------------------------

    fn targets(&mut self) {
        let params = self.params;
        let spec = LoopSpec {
            params: &params,
            ..self.spec()
        };
        let n = num_fit_harmonics(&spec);
        let fs = self.sample_rate_hz;
        let mut target = [0.0; MAX_FIT_HARMONICS];
        let mut w = [0.0; MAX_FIT_HARMONICS];
        let mut total = [0.0; MAX_FIT_HARMONICS];
        for i in 0..n {
            let h = i + 1;
            w[i] = partial_omega(&spec, h) / fs;
            // Per-round-trip log magnitude −πn/Q_n (§5.2: exp(−ω τ/(2Q)) with ω τ = 2πn).
            target[i] = -PI * h as f64 / partial_q(&spec, h);
            total[i] = 2.0 * PI * h as f64 / w[i];
        }
        // The bridge side takes its share first; the finger loop is fitted to the rest.
        let bridge_loss = BridgeLoss::design(&spec);
        for i in 0..n {
            target[i] -= bridge_loss.log_mag(w[i]);
        }
        // The loss points, as the reference: harmonics n ≤ 10 weighted 1, then 0.15, then
        // guard points from above the last fitted harmonic to near Nyquist.
        let nl = n.min(LOSS_FIT_HARMONICS);
        let mut m = 0;
        for i in 0..nl {
            self.loss_w[m] = w[i];
            self.loss_target[m] = target[i];
            self.loss_scale[m] = if i < 10 { 1.0 } else { 0.15 };
            m += 1;
        }
        let (g_lo, g_hi) = (1.3 * w[nl - 1], 0.9 * PI);
        for g in 0..NUM_GUARD_POINTS {
            let wg = g_lo * (g_hi / g_lo).powf(g as f64 / (NUM_GUARD_POINTS - 1) as f64);
            if wg <= w[nl - 1] {
                continue;
            }
            self.loss_w[m] = wg;
            self.loss_target[m] = valette_loop_log_mag(&spec, wg * fs).max(-MAX_GUARD_LOSS_NEPERS)
                - bridge_loss.log_mag(wg);
            self.loss_scale[m] = GUARD_WEIGHT;
            m += 1;
        }
        self.n = n;
        self.w = w;
        self.total = total;
        self.bridge_loss = bridge_loss;
        self.loss_points = m;
        // Corner frequencies log-spaced from w_1/2 to near Nyquist (the guard points reach
        // it), as the reference.
        let (lo, hi) = (0.5 * w[0], 2.5);
        for (k, p) in self.poles.iter_mut().enumerate() {
            let wc = lo * (hi / lo).powf((k as f64 + 0.5) / NUM_SHELVES as f64);
            *p = (-wc).exp();
        }
        for i in 0..m {
            self.loss_scale[i] /= self.loss_target[i].abs();
            let s = (self.loss_w[i] / 2.0).sin();
            self.loss_s2[i] = s * s;
            self.loss_cos[i] = self.loss_w[i].cos();
            self.loss_pole_part[i] = self
                .poles
                .iter()
                .map(|&p| (1.0 - p).ln() - 0.5 * ((1.0 - p).powi(2) + 4.0 * p * s * s).ln())
                .sum();
        }
        self.design = LoopDesign {
            w1: w[0],
            bridge_loss,
            ..LoopDesign::PLACEHOLDER
        };
        if self.lossless {
            self.design.gain = 1.0;
            self.design.shelves = [Shelf {
                pole: 0.0,
                zero: 0.0,
            }; NUM_SHELVES];
            self.stage = Stage::Need;
        } else {
            // The reference's start: no loss shaping (q = p), ln G = −|target_1|/e.
            self.x = [0.0; P];
            self.x[0] = (-self.loss_target[0]).max(1e-12).ln() - 1.0;
            self.cost = self.loss_cost(&self.x);
            self.stage = Stage::LossFit { iteration: 0 };
        }
    }

    // ----------------------------------------------------------------------------------
    // 2. Loss fit
    // ----------------------------------------------------------------------------------

    /// Zeros of the shelves for parameters `x` (the reference's: q_k = p_k − u_k (1 − p_k),
    /// u_k clamped to [−0.95, (p_k + 0.999)/(1 − p_k)]) and ln G = −e^{x_0} ≤ 0.
    fn zeros(&self, x: &[f64; P]) -> [f64; NUM_SHELVES] {
        core::array::from_fn(|k| {
            let p = self.poles[k];
            let u = x[k + 1].clamp(-0.95, (p + 0.999) / (1.0 - p));
            p - u * (1.0 - p)
        })
    }

    /// Model ln|H| at loss point `i` for log-gain `lg` and zeros `q`; with `jac`, also
    /// its derivative with respect to each u_k.
    fn loss_model(
        &self,
        i: usize,
        lg: f64,
        q: &[f64; NUM_SHELVES],
        ln_dc: &[f64; NUM_SHELVES],
        jac: Option<&mut [f64; NUM_SHELVES]>,
    ) -> f64 {
        let (s2, c) = (self.loss_s2[i], self.loss_cos[i]);
        // Σ_k ½ ln den_k as ½ ln Π_k den_k: one logarithm per point (each den_k lies in
        // [(1 − |q|)², 4], so the product of eight neither overflows nor underflows).
        let mut prod = 1.0;
        let mut dc = 0.0;
        match jac {
            None => {
                for k in 0..NUM_SHELVES {
                    let qk = q[k];
                    prod *= (1.0 - qk) * (1.0 - qk) + 4.0 * qk * s2;
                    dc += ln_dc[k];
                }
            }
            Some(d) => {
                for k in 0..NUM_SHELVES {
                    let qk = q[k];
                    let den = (1.0 - qk) * (1.0 - qk) + 4.0 * qk * s2;
                    prod *= den;
                    dc += ln_dc[k];
                    // Shelf::dlog_mag_dq, times dq/du = −(1 − p).
                    d[k] = -(1.0 / (1.0 - qk) + (qk - c) / den) * (1.0 - self.poles[k]);
                }
            }
        }
        lg + self.loss_pole_part[i] + 0.5 * prod.ln() - dc
    }

    /// The weighted sum of squared relative residuals (the reference's cost).
    fn loss_cost(&self, x: &[f64; P]) -> f64 {
        let q = self.zeros(x);
        let ln_dc = q.map(|qk| (1.0 - qk).ln());
        let lg = -x[0].exp();
        let mut c = 0.0;
        for i in 0..self.loss_points {
            let r = self.loss_scale[i]
                * (self.loss_model(i, lg, &q, &ln_dc, None) - self.loss_target[i]);
            c += r * r;
        }
        c
    }

    /// One iteration of the reference's damped Gauss–Newton (Levenberg–Marquardt): JᵀJ
    /// and Jᵀr at `x`, then the first try of the damped step.
    fn loss_iteration(&mut self, iteration: usize) {
        if iteration >= MAX_GN_ITERATIONS {
            self.stage = Stage::Passivity { next: 0 };
            return;
        }
        let q = self.zeros(&self.x);
        let ln_dc = q.map(|qk| (1.0 - qk).ln());
        let lg = -self.x[0].exp();
        let mut jtj = SMatrix::<f64, P, P>::zeros();
        let mut jtr = SVector::<f64, P>::zeros();
        let mut d1 = [0.0; NUM_SHELVES];
        for i in 0..self.loss_points {
            let sc = self.loss_scale[i];
            let m = self.loss_model(i, lg, &q, &ln_dc, Some(&mut d1));
            let r = sc * (m - self.loss_target[i]);
            let mut j = SVector::<f64, P>::zeros();
            j[0] = sc * lg; // d(−e^g)/dg = −e^g = ln G
            for k in 0..NUM_SHELVES {
                j[k + 1] = sc * d1[k];
            }
            jtj.ger(1.0, &j, &j, 1.0);
            jtr.axpy(r, &j, 1.0);
        }
        self.jtj = jtj;
        self.jtr = jtr;
        self.try_step(iteration, 0);
    }

    /// Try the step of the current damping λ, (JᵀJ (1 + λ) on the diagonal) δ = Jᵀr;
    /// accept it if the cost falls (λ × 0.3), else λ × 10 and try again (10 tries), as
    /// the reference.
    fn try_step(&mut self, iteration: usize, tries: usize) {
        let mut a = self.jtj;
        for k in 0..P {
            a[(k, k)] = a[(k, k)] * (1.0 + self.lambda) + 1e-15;
        }
        let Some(step) = a.lu().solve(&self.jtr) else {
            self.stage = Stage::Passivity { next: 0 };
            return;
        };
        let trial: [f64; P] = core::array::from_fn(|k| self.x[k] - step[k]);
        let c = self.loss_cost(&trial);
        self.stage = if c < self.cost {
            let done = (self.cost - c) < 1e-12 * self.cost.max(1e-30);
            self.x = trial;
            self.cost = c;
            self.lambda = (self.lambda * 0.3).max(1e-12);
            if done {
                Stage::Passivity { next: 0 }
            } else {
                Stage::LossFit {
                    iteration: iteration + 1,
                }
            }
        } else if tries + 1 >= MAX_TRIES {
            Stage::Passivity { next: 0 }
        } else {
            self.lambda *= 10.0;
            Stage::LossStep {
                iteration,
                tries: tries + 1,
            }
        };
    }

    // ----------------------------------------------------------------------------------
    // 3. Passivity
    // ----------------------------------------------------------------------------------

    /// |H|² of the shelves (without G and their DC normalisation) at s² = sin²(w/2).
    fn shelves_mag2(shelves: &[Shelf; NUM_SHELVES], s2: f64) -> f64 {
        let mut r = 1.0;
        for s in shelves {
            let (p, q) = (s.pole, s.zero);
            r *= ((1.0 - q) * (1.0 - q) + 4.0 * q * s2) / ((1.0 - p) * (1.0 - p) + 4.0 * p * s2);
        }
        r
    }

    fn fitted_shelves(&self) -> [Shelf; NUM_SHELVES] {
        let q = self.zeros(&self.x);
        core::array::from_fn(|k| Shelf {
            pole: self.poles[k],
            zero: q[k],
        })
    }

    /// ln|H| of the fitted shelves and gain at `w`.
    fn fitted_log_mag(&self, shelves: &[Shelf; NUM_SHELVES], dc: f64, w: f64) -> f64 {
        let s = (w / 2.0).sin();
        -self.x[0].exp() + dc + 0.5 * Self::shelves_mag2(shelves, s * s).ln()
    }

    /// Σ_k ln((1 − p_k)/(1 − q_k)): the shelves' DC normalisation.
    fn dc_part(shelves: &[Shelf; NUM_SHELVES]) -> f64 {
        shelves
            .iter()
            .map(|s| (1.0 - s.pole).ln() - (1.0 - s.zero).ln())
            .sum()
    }

    fn grid_w(j: usize) -> f64 {
        (j as f64 + 0.5) / (PASSIVITY_GRID as f64 + 1.0) * PI
    }

    fn passivity_scan(&mut self, next: usize) {
        let shelves = self.fitted_shelves();
        let end = (next + PASSIVITY_CHUNK).min(PASSIVITY_GRID + 1);
        let (mut best, mut at) = (f64::NEG_INFINITY, 0);
        for j in next..end {
            let s = (Self::grid_w(j) / 2.0).sin();
            let r = Self::shelves_mag2(&shelves, s * s);
            if r > best {
                (best, at) = (r, j);
            }
        }
        let dc = Self::dc_part(&shelves);
        let v = -self.x[0].exp() + dc + 0.5 * best.ln();
        if v > self.excess.0 {
            self.excess = (v, at);
        }
        self.stage = if end > PASSIVITY_GRID {
            Stage::PassivityRefine
        } else {
            Stage::Passivity { next: end }
        };
    }

    /// Refine the largest grid point between its neighbours and lower the gain by any
    /// excess over 0 (|H| ≤ 1 at every frequency; boost sections can lift the response
    /// between or above the fitted harmonics).
    fn passivity_refine(&mut self) {
        let shelves = self.fitted_shelves();
        let dc = Self::dc_part(&shelves);
        let at = self.excess.1;
        let lo = if at == 0 { 1e-9 } else { Self::grid_w(at - 1) };
        let hi = if at >= PASSIVITY_GRID {
            PI
        } else {
            Self::grid_w(at + 1)
        };
        let mut g = Golden::new(lo, hi, PASSIVITY_REFINE_STEPS);
        while !g.done() {
            let w = g.ask();
            g.tell(-self.fitted_log_mag(&shelves, dc, w));
        }
        let excess = self
            .excess
            .0
            .max(self.fitted_log_mag(&shelves, dc, g.best()));
        let mut log_gain = -self.x[0].exp();
        if excess > 0.0 {
            log_gain -= excess;
        }
        self.design.gain = log_gain.exp();
        self.design.shelves = shelves;
        self.stage = Stage::Need;
    }

    // ----------------------------------------------------------------------------------
    // 4. What dispersion + pure delay must supply
    // ----------------------------------------------------------------------------------

    fn need(&mut self) {
        let nd = self.n.min(DISPERSION_FIT_HARMONICS);
        for i in 0..nd {
            let w = self.w[i];
            self.need[i] =
                self.total[i] - self.design.loss_phase_delay(w) - self.bridge_loss.phase_delay(w);
            self.sin_w[i] = w.sin();
            self.cos_w[i] = w.cos();
        }
        self.nd = nd;
        let worst = self.dispersion_error(0, 0.0).0;
        self.best = (worst, 0, 0.0);
        // Also without stiffness: the loss filter's phase is frequency dependent, and an
        // uncorrected loop would detune the upper partials (and so the bowed pitch).
        self.stage = if worst > DISPERSION_TARGET_CENTS && nd > 1 {
            self.search = Self::start_search(1);
            Stage::Dispersion
        } else {
            self.finish_dispersion();
            Stage::Done
        };
    }

    // ----------------------------------------------------------------------------------
    // 5. Dispersion
    // ----------------------------------------------------------------------------------

    /// Phase delay of one section of coefficient `a` at each judged harmonic (the same
    /// arithmetic as `allpass::phase_delay`, with sin w and cos w precomputed).
    fn section_delays(&self, a: f64) -> [f64; DISPERSION_FIT_HARMONICS] {
        let mut pd = [0.0; DISPERSION_FIT_HARMONICS];
        for (i, d) in pd.iter_mut().enumerate().take(self.nd) {
            let w = self.w[i];
            let phase = -w + 2.0 * (a * self.sin_w[i]).atan2(1.0 + a * self.cos_w[i]);
            *d = -phase / w;
        }
        pd
    }

    /// Worst partial error (cents) of the fit with M sections of coefficient `a`, and the
    /// pure delay that balances the errors.
    fn dispersion_error(&mut self, m: usize, a: f64) -> (f64, f64) {
        let pd = self.section_delays(a);
        self.dispersion_error_with(m, &pd)
    }

    /// As [`Self::dispersion_error`], from the single-section delays `pd`; fills
    /// `self.err` with the cents errors (the reference's `dispersion_errors`).
    fn dispersion_error_with(
        &mut self,
        m: usize,
        pd: &[f64; DISPERSION_FIT_HARMONICS],
    ) -> (f64, f64) {
        let nd = self.nd;
        self.evaluations += 1;
        for ((e, need), d) in self.err.iter_mut().zip(&self.need).zip(pd).take(nd) {
            *e = need - m as f64 * d;
        }
        // Weighted minimax: the fundamental's error counts FUNDAMENTAL_WEIGHT times, so a
        // string whose dispersion cannot be fitted exactly keeps its pitch and spreads the
        // error over the upper partials. g(o) = max(c|r_1 − o|, max_{i>1}|r_i − o|) is
        // convex and piecewise linear: its minimum is at one of the breakpoints tried.
        let c = FUNDAMENTAL_WEIGHT;
        let r1 = self.err[0];
        let (mut lo, mut hi) = (r1, r1);
        for &r in &self.err[1..nd] {
            lo = lo.min(r);
            hi = hi.max(r);
        }
        let g = |o: f64| (c * (r1 - o).abs()).max(o - lo).max(hi - o);
        let mut best = (r1, g(r1));
        for o in [
            0.5 * (lo + hi),
            (c * r1 + lo) / (c + 1.0),
            (c * r1 + hi) / (c + 1.0),
        ] {
            let v = g(o);
            if v < best.1 {
                best = (o, v);
            }
        }
        let mid = best.0;
        let mut worst = 0.0f64;
        for i in 0..nd {
            self.err[i] = 1731.234 * (self.err[i] - mid) / self.total[i];
            worst = worst.max(self.err[i].abs());
        }
        (worst, mid)
    }

    /// Magnitude of grid point `g` of the coarse scan (denser near 0), as the reference.
    fn scan_magnitude(g: usize) -> f64 {
        (g as f64 / SCAN_GRID as f64).powf(0.7) * 0.98
    }

    /// Coefficient of scan point `j` (0..SCAN_POINTS): grid points g = 1..47, each
    /// negative then positive (positive ones scaled by 0.9), the reference's order.
    fn scan_coefficient(j: usize) -> f64 {
        let g = j / 2 + 1;
        if j % 2 == 1 {
            0.9 * Self::scan_magnitude(g)
        } else {
            -Self::scan_magnitude(g)
        }
    }

    /// One piece of the dispersion search; true when the design is done.
    fn dispersion_step(&mut self) -> bool {
        match self.search {
            Search::Scan { m, j, mut best } => {
                // The single-section delays of the scan points do not depend on M: they
                // are computed during the first scan ([`EVALS_PER_STEP`] per step) and
                // reused by the others (the whole scan in one step).
                let end = if j < self.scan_ready {
                    SCAN_POINTS
                } else {
                    (j + EVALS_PER_STEP).min(SCAN_POINTS)
                };
                for jj in j..end {
                    if jj >= self.scan_ready {
                        self.scan_delays[jj] = self.section_delays(Self::scan_coefficient(jj));
                        self.scan_ready = jj + 1;
                    }
                    let pd = self.scan_delays[jj];
                    let c = self.dispersion_error_with(m, &pd).0;
                    if c < best.0 {
                        best = (c, jj);
                    }
                }
                if end < SCAN_POINTS {
                    self.search = Search::Scan { m, j: end, best };
                    return false;
                }
                // Golden section between the best point's neighbours, as the reference.
                let (gb, pos) = (best.1 / 2 + 1, best.1 % 2 == 1);
                let scale = if pos { 0.9 } else { 1.0 };
                let lo_m = Self::scan_magnitude(gb - 1) * scale;
                let hi_m = Self::scan_magnitude((gb + 1).min(SCAN_GRID)) * scale;
                let (lo, hi) = if pos { (lo_m, hi_m) } else { (-hi_m, -lo_m) };
                self.search = Search::Golden {
                    m,
                    g: Golden::new(lo.max(A_MIN), hi.min(A_MAX), GOLDEN_STEPS),
                };
                false
            }
            Search::Golden { m, mut g } => {
                let a = g.ask();
                let f = self.dispersion_error(m, a).0;
                g.tell(f);
                if !g.done() {
                    self.search = Search::Golden { m, g };
                    return false;
                }
                let a = g.best();
                let worst = self.dispersion_error(m, a).0;
                // As the reference: keep the best M so far, stop at the first that reaches
                // the target.
                if worst < self.best.0 {
                    self.best = (worst, m, a);
                }
                if self.best.0 < DISPERSION_TARGET_CENTS || m == MAX_DISPERSION_SECTIONS {
                    self.finish_dispersion();
                    self.stage = Stage::Done;
                    return true;
                }
                self.search = Self::start_search(m + 1);
                false
            }
        }
    }

    /// Start the search for M sections.
    fn start_search(m: usize) -> Search {
        Search::Scan {
            m,
            j: 0,
            best: (f64::INFINITY, 0),
        }
    }

    fn finish_dispersion(&mut self) {
        let (worst, m, a) = self.best;
        self.design.max_partial_error_cents = worst;
        self.design.num_dispersion = m;
        self.design.dispersion_coefficient = a;
        self.design.pure_delay_samples = self.dispersion_error(m, a).1;
        self.design.filter_delay_fundamental =
            self.design.loss_phase_delay(self.w[0]) + self.design.dispersion_phase_delay(self.w[0]);
    }
}
