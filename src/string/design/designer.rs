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

mod dispersion;
mod loss;

use dispersion::{SCAN_POINTS, Search};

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

/// Dispersion-fit evaluations per step (each one atan2 per judged harmonic).
pub const EVALS_PER_STEP: usize = 8;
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
        let m = self.set_loss_points(&spec, &w, &target, n, &bridge_loss);
        self.n = n;
        self.w = w;
        self.total = total;
        self.bridge_loss = bridge_loss;
        self.loss_points = m;
        self.set_loss_basis(w[0], m);
        self.start_loss_fit(w[0], bridge_loss);
    }

    /// The loss points and their targets (log magnitude per round trip, Np, after the
    /// bridge side's share) from the fitted harmonics at `w` (rad/sample) with `target`,
    /// and guard points above them; returns their number.
    fn set_loss_points(
        &mut self,
        spec: &LoopSpec<'_>,
        w: &[f64; MAX_FIT_HARMONICS],
        target: &[f64; MAX_FIT_HARMONICS],
        n: usize,
        bridge_loss: &BridgeLoss,
    ) -> usize {
        let fs = self.sample_rate_hz;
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
            self.loss_target[m] = valette_loop_log_mag(spec, wg * fs).max(-MAX_GUARD_LOSS_NEPERS)
                - bridge_loss.log_mag(wg);
            self.loss_scale[m] = GUARD_WEIGHT;
            m += 1;
        }
        m
    }

    /// The shelves' corner poles from `w1` (rad/sample) and what each of the `m` loss
    /// points needs of them, computed once per design.
    fn set_loss_basis(&mut self, w1: f64, m: usize) {
        // Corner frequencies log-spaced from w_1/2 to near Nyquist (the guard points reach
        // it), as the reference.
        let (lo, hi) = (0.5 * w1, 2.5);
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
    }

    /// The design's start: lossless at once, or the loss fit from no loss shaping.
    fn start_loss_fit(&mut self, w1: f64, bridge_loss: BridgeLoss) {
        self.design = LoopDesign {
            w1,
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
}
