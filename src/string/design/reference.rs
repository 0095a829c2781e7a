//! The loop design as it was before issue 14, kept as the oracle of the tests and the
//! "before" of `benches/design.rs`: damped Gauss–Newton on the normal equations for the
//! loss (200 iterations, always, since it converges slowly), and for the dispersion a
//! 94-point scan and a 40-step golden section of the all-pass coefficient for every
//! section count M = 1..24 (about 10 ms per stiff cello string at 192 kHz in release).
//! [`super::design_loop`] replaced it; `super::tests` compares the two numerically.
//! Not for use in the instrument: it is slow and only here to be compared against.

use super::{
    BridgeLoss, LoopDesign, LoopSpec, MAX_DISPERSION_SECTIONS, MAX_FIT_HARMONICS, NUM_SHELVES,
    Shelf, allpass, num_fit_harmonics, partial_omega, partial_q, valette_loop_log_mag,
};
use super::{
    DISPERSION_FIT_HARMONICS, DISPERSION_TARGET_CENTS, FUNDAMENTAL_WEIGHT, GUARD_WEIGHT,
    LOSS_FIT_HARMONICS, LOSS_POINTS, MAX_GUARD_LOSS_NEPERS, NUM_GUARD_POINTS, PASSIVITY_GRID,
};
use nalgebra::{SMatrix, SVector};
use std::f64::consts::PI;

/// Design the loss filter (see the module doc).
fn design_loss(
    spec: &LoopSpec,
    w: &[f64],
    target: &[f64],
    wt: &[f64],
) -> (f64, [Shelf; NUM_SHELVES]) {
    let n = w.len();
    // Corner frequencies log-spaced from w_1/2 to near Nyquist (the guard points reach it).
    let (lo, hi) = (0.5 * w[0], 2.5);
    let mut shelves = [Shelf::default(); NUM_SHELVES];
    for (k, s) in shelves.iter_mut().enumerate() {
        let wc = lo * (hi / lo).powf((k as f64 + 0.5) / NUM_SHELVES as f64);
        s.pole = (-wc).exp();
        s.zero = s.pole;
    }
    let _ = spec;
    // Parameters θ = (g, u_1..u_K): ln G = −e^g ≤ 0 and q_k = p_k − u_k(1 − p_k). A
    // positive u_k is a cut, a negative one a boost: a linear loss ∝ ω is a positive
    // combination of shelves only if corners extend far above the band, so inside the
    // band the fit needs both signs. Passivity is a property of the product, enforced
    // after the fit (see below). Residuals are relative: r_n = wt_n (model − target)/
    // |target|, with n > 10 weighted 0.15 (the 5 % target is for n ≤ 10).
    const P: usize = NUM_SHELVES + 1;
    let poles: [f64; NUM_SHELVES] = core::array::from_fn(|k| shelves[k].pole);
    let build = |theta: &SVector<f64, P>| -> (f64, [Shelf; NUM_SHELVES]) {
        let mut sh = [Shelf::default(); NUM_SHELVES];
        for k in 0..NUM_SHELVES {
            let p = poles[k];
            let u = theta[k + 1].clamp(-0.95, (p + 0.999) / (1.0 - p));
            sh[k] = Shelf {
                pole: p,
                zero: p - u * (1.0 - p),
            };
        }
        (-theta[0].exp(), sh)
    };
    let weight = |i: usize| wt[i];
    let cost = |theta: &SVector<f64, P>| -> f64 {
        let (lg, sh) = build(theta);
        (0..n)
            .map(|i| {
                let m = lg + sh.iter().map(|s| s.log_mag(w[i])).sum::<f64>();
                (weight(i) * (m - target[i]) / target[i].abs()).powi(2)
            })
            .sum()
    };
    let mut theta = SVector::<f64, P>::from_element(0.0);
    theta[0] = (-target[0]).max(1e-12).ln() - 1.0;
    let mut c = cost(&theta);
    let mut lambda = 1e-3;
    for _ in 0..200 {
        let (lg, sh) = build(&theta);
        let mut jtj = SMatrix::<f64, P, P>::zeros();
        let mut jtr = SVector::<f64, P>::zeros();
        for i in 0..n {
            let scale = weight(i) / target[i].abs();
            let m = lg + sh.iter().map(|s| s.log_mag(w[i])).sum::<f64>();
            let r = scale * (m - target[i]);
            let mut jrow = SVector::<f64, P>::zeros();
            jrow[0] = scale * lg; // d(−e^g)/dg = −e^g = ln G
            for k in 0..NUM_SHELVES {
                // dq/du = −(1 − p).
                jrow[k + 1] = -scale * sh[k].dlog_mag_dq(w[i]) * (1.0 - sh[k].pole);
            }
            jtj += jrow * jrow.transpose();
            jtr += jrow * r;
        }
        let mut improved = false;
        for _ in 0..10 {
            let mut a = jtj;
            for d in 0..P {
                a[(d, d)] = a[(d, d)] * (1.0 + lambda) + 1e-15;
            }
            let Some(step) = a.lu().solve(&jtr) else {
                break;
            };
            let trial = theta - step;
            let c_new = cost(&trial);
            if c_new < c {
                let done = (c - c_new) < 1e-12 * c.max(1e-30);
                theta = trial;
                c = c_new;
                lambda = (lambda * 0.3).max(1e-12);
                improved = !done;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    let (mut log_gain, shelves) = build(&theta);
    // Passivity of the product: |H| ≤ 1 at every frequency. Boost sections can lift the
    // response between or above the fitted harmonics; lower the gain by any excess.
    let mut excess = f64::NEG_INFINITY;
    for j in 0..=PASSIVITY_GRID {
        let wj = (j as f64 + 0.5) / (PASSIVITY_GRID as f64 + 1.0) * PI;
        let m = log_gain + shelves.iter().map(|s| s.log_mag(wj)).sum::<f64>();
        excess = excess.max(m);
    }
    if excess > 0.0 {
        log_gain -= excess;
    }
    (log_gain.exp(), shelves)
}

/// Cents error of partial `i` for dispersion (M, a): given the required phase delays
/// `need[i]` of (dispersion + pure delay) and the loop targets `total[i]`, with the pure
/// delay (returned) chosen to balance the errors.
fn dispersion_errors(
    m: usize,
    a: f64,
    w: &[f64],
    need: &[f64],
    total: &[f64],
    out: &mut [f64],
) -> f64 {
    let tau = |x: f64| m as f64 * allpass::phase_delay(a, x);
    // Relative residuals, then the pure delay (offset) that balances the largest errors
    // (minimax): a phase-delay error δ moves partial n by −δ/D_n, i.e. 1200/ln 2 · δ/D_n
    // cents.
    // The offset is a delay in samples (the loop lengths D_n differ by a per cent at
    // most, so balancing the sample errors balances the cents errors).
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..w.len() {
        let r = need[i] - tau(w[i]);
        out[i] = r;
        lo = lo.min(r);
        hi = hi.max(r);
    }
    // Weighted minimax: the fundamental's error counts FUNDAMENTAL_WEIGHT times, so a
    // string whose dispersion cannot be fitted exactly keeps its pitch and spreads the
    // error over the upper partials. g(o) = max(c|r_1 − o|, max_{i>1}|r_i − o|) is convex
    // and piecewise linear: its minimum is at one of the breakpoints tried below.
    let _ = (lo, hi);
    let c = FUNDAMENTAL_WEIGHT;
    let r1 = out[0];
    let (mut m, mut mx) = (r1, r1);
    for &r in &out[1..w.len()] {
        m = m.min(r);
        mx = mx.max(r);
    }
    let g = |o: f64| {
        let mut v = c * (r1 - o).abs();
        v = v.max(o - m).max(mx - o);
        v
    };
    let mut best = (r1, g(r1));
    for o in [
        0.5 * (m + mx),
        (c * r1 + m) / (c + 1.0),
        (c * r1 + mx) / (c + 1.0),
    ] {
        let v = g(o);
        if v < best.1 {
            best = (o, v);
        }
    }
    let mid = best.0;
    for i in 0..w.len() {
        out[i] = 1731.234 * (out[i] - mid) / total[i];
    }
    mid
}

fn max_abs(x: &[f64], upto: usize) -> f64 {
    x.iter().take(upto).fold(0.0f64, |m, v| m.max(v.abs()))
}

/// The old design of the loop for `spec`. Never allocates.
pub fn design_loop(spec: &LoopSpec) -> LoopDesign {
    let n = num_fit_harmonics(spec);
    let fs = spec.sample_rate_hz;
    let mut w = [0.0; MAX_FIT_HARMONICS];
    let mut target = [0.0; MAX_FIT_HARMONICS];
    let mut total = [0.0; MAX_FIT_HARMONICS];
    for i in 0..n {
        let h = i + 1;
        w[i] = partial_omega(spec, h) / fs;
        // Per-round-trip log magnitude −πn/Q_n (§5.2: exp(−ω τ/(2Q)) with ω τ = 2πn).
        target[i] = -PI * h as f64 / partial_q(spec, h);
        // Loop phase delay 2πn/w_n, samples.
        total[i] = 2.0 * PI * h as f64 / w[i];
    }
    // The bridge side takes its share first; the finger loop is fitted to the rest.
    let bridge_loss = BridgeLoss::design_by_bisection(spec);
    for i in 0..n {
        target[i] -= bridge_loss.log_mag(w[i]);
    }
    let (gain, shelves) = if spec.lossless {
        (
            1.0,
            [Shelf {
                pole: 0.0,
                zero: 0.0,
            }; NUM_SHELVES],
        )
    } else {
        fit_loss(spec, n, &w, &target, &bridge_loss)
    };
    let mut design = LoopDesign {
        gain,
        shelves,
        dispersion_coefficient: 0.0,
        num_dispersion: 0,
        pure_delay_samples: 0.0,
        filter_delay_fundamental: 0.0,
        w1: w[0],
        bridge_loss,
        max_partial_error_cents: 0.0,
    };
    // What dispersion + pure delay must supply: the loop target less the loss phase.
    let nd = n.min(DISPERSION_FIT_HARMONICS);
    let mut need = [0.0; MAX_FIT_HARMONICS];
    for i in 0..nd {
        need[i] = total[i] - design.loss_phase_delay(w[i]) - bridge_loss.phase_delay(w[i]);
    }
    let mut err = [0.0; MAX_FIT_HARMONICS];
    let judge = nd.min(20);
    dispersion_errors(0, 0.0, &w[..nd], &need[..nd], &total[..nd], &mut err[..nd]);
    let mut best = (max_abs(&err, judge), 0usize, 0.0f64);
    // Also without stiffness: the loss filter's phase is frequency dependent, and an
    // uncorrected loop would detune the upper partials (and so the bowed pitch). Negative
    // a bends the delay down with frequency (stiffness), positive a up (compensating a
    // low-pass's falling phase delay).
    if best.0 > DISPERSION_TARGET_CENTS && nd > 1 {
        for m in 1..=MAX_DISPERSION_SECTIONS {
            let (worst, a) = fit_dispersion_sections(m, &w[..nd], &need[..nd], &total[..nd], judge);
            if worst < best.0 {
                best = (worst, m, a);
            }
            if best.0 < DISPERSION_TARGET_CENTS {
                break;
            }
        }
    }
    design.max_partial_error_cents = best.0;
    design.num_dispersion = best.1;
    design.dispersion_coefficient = best.2;
    design.pure_delay_samples = dispersion_errors(
        best.1,
        best.2,
        &w[..nd],
        &need[..nd],
        &total[..nd],
        &mut err[..nd],
    );
    design.filter_delay_fundamental =
        design.loss_phase_delay(w[0]) + design.dispersion_phase_delay(w[0]);
    let _ = design.filter_delay_fundamental; // NOTE: the bridge filter's delay is counted in set_beta
    design
}

/// The loss filter's gain and shelves fitted to the `n` harmonics at `w` (rad/sample)
/// with their `target` log magnitudes (after the bridge side's share `bridge_loss`), and
/// guard points above them.
fn fit_loss(
    spec: &LoopSpec,
    n: usize,
    w: &[f64; MAX_FIT_HARMONICS],
    target: &[f64; MAX_FIT_HARMONICS],
    bridge_loss: &BridgeLoss,
) -> (f64, [Shelf; NUM_SHELVES]) {
    let fs = spec.sample_rate_hz;
    // Harmonics (n ≤ 10 weighted 1, the 5 % target; then 0.15), then guard points from
    // above the last fitted harmonic to near Nyquist, where the Valette loss (its
    // bending term) must keep corners rounded: an undamped top octave makes the bowed
    // string slip several times per period.
    let nl = n.min(LOSS_FIT_HARMONICS);
    let mut lw = [0.0; LOSS_POINTS];
    let mut lt = [0.0; LOSS_POINTS];
    let mut lwt = [0.0; LOSS_POINTS];
    for i in 0..nl {
        lw[i] = w[i];
        lt[i] = target[i];
        lwt[i] = if i < 10 { 1.0 } else { 0.15 };
    }
    let (g_lo, g_hi) = (1.3 * w[nl - 1], 0.9 * PI);
    let mut m = nl;
    for g in 0..NUM_GUARD_POINTS {
        let wg = g_lo * (g_hi / g_lo).powf(g as f64 / (NUM_GUARD_POINTS - 1) as f64);
        if wg <= w[nl - 1] {
            continue;
        }
        lw[m] = wg;
        lt[m] = valette_loop_log_mag(spec, wg * fs).max(-MAX_GUARD_LOSS_NEPERS)
            - bridge_loss.log_mag(wg);
        lwt[m] = GUARD_WEIGHT;
        m += 1;
    }
    design_loss(spec, &lw[..m], &lt[..m], &lwt[..m])
}

/// The best coefficient a of `m` dispersion sections for the harmonics at `w` with the
/// delays `need` and loop totals `total`, and its worst error over the first `judge`
/// harmonics, cents: a coarse scan of a (denser near 0), then golden-section refinement.
fn fit_dispersion_sections(
    m: usize,
    w: &[f64],
    need: &[f64],
    total: &[f64],
    judge: usize,
) -> (f64, f64) {
    let nd = w.len();
    let mut err = [0.0; MAX_FIT_HARMONICS];
    // Coarse scan of a (denser near 0), then golden-section refinement.
    let eval = |a: f64, err: &mut [f64]| {
        dispersion_errors(m, a, &w[..nd], &need[..nd], &total[..nd], &mut err[..nd]);
        max_abs(err, judge)
    };
    const GRID: usize = 48;
    let mag = |g: usize| (g as f64 / GRID as f64).powf(0.7) * 0.98;
    let (mut g_best, mut sign_best, mut c_best) = (1usize, -1.0, f64::INFINITY);
    for g in 1..GRID {
        for sign in [-1.0, 1.0] {
            let a = sign * mag(g) * if sign > 0.0 { 0.9 } else { 1.0 };
            let c = eval(a, &mut err);
            if c < c_best {
                (g_best, sign_best, c_best) = (g, sign, c);
            }
        }
    }
    let scale = if sign_best > 0.0 { 0.9 } else { 1.0 };
    let lo_m = mag(g_best - 1) * scale;
    let hi_m = mag((g_best + 1).min(GRID)) * scale;
    let (mut lo, mut hi) = if sign_best < 0.0 {
        (-hi_m, -lo_m)
    } else {
        (lo_m, hi_m)
    };
    lo = lo.max(-0.985);
    hi = hi.min(0.9);
    let gr = 0.618_033_988_749_895;
    for _ in 0..40 {
        let x1 = hi - gr * (hi - lo);
        let x2 = lo + gr * (hi - lo);
        if eval(x1, &mut err) < eval(x2, &mut err) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    let a = 0.5 * (lo + hi);
    eval(a, &mut err);
    (max_abs(&err, judge), a)
}
