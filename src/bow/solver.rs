//! The exact per-sample bow–string solve with the MSW hysteresis rule (docs/physics.md §3.3).

use super::friction::FrictionCurve;

/// Root tolerance of the slip solve, m/s (§8.4).
pub const SLIP_TOLERANCE_MPS: f64 = 1e-12;
/// Iteration cap of the slip solve (§8.4).
pub const MAX_SLIP_ITERATIONS: usize = 30;

/// The result of one contact solve.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactSolution {
    /// Friction force f exerted by the bow on the string, N (positive along +v).
    pub force_n: f64,
    /// Sliding velocity Δv = v − v_b, m/s.
    pub dv_mps: f64,
    /// True when the string sticks to the bow.
    pub stuck: bool,
}

/// Solve the bow-point equation Δv = Δv_h + Y_bow f against a friction curve (§3.3):
/// [`SlipCurve::solve`] on a curve prepared for this one call. Per-sample callers keep a
/// [`SlipCurve`] instead.
#[inline]
pub fn solve_curve(
    curve: &FrictionCurve,
    dvh_mps: f64,
    normal_force_n: f64,
    y_bow: f64,
    was_stuck: bool,
) -> ContactSolution {
    SlipCurve::new(*curve).solve(dvh_mps, normal_force_n, y_bow, was_stuck)
}

/// A friction curve ready for the per-sample solve of §3.3: the curve with its static
/// value μ_s = μ(0⁺) computed once (for the power law that is a `powf` saved on every
/// slipping sample).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipCurve {
    curve: FrictionCurve,
    mu_static: f64,
}

impl SlipCurve {
    /// Prepare `curve`.
    pub fn new(curve: FrictionCurve) -> Self {
        Self {
            curve,
            mu_static: curve.mu_static(),
        }
    }

    /// The curve.
    pub fn curve(&self) -> &FrictionCurve {
        &self.curve
    }

    /// μ_s = μ(0⁺).
    #[inline]
    pub fn mu_static(&self) -> f64 {
        self.mu_static
    }

    /// Solve Δv = Δv_h + Y_bow f against the curve (§3.3).
    ///
    /// - `dvh_mps`: Δv_h = v_h − v_b, the sliding velocity the string would have with
    ///   f = 0;
    /// - `normal_force_n`: the effective normal force F_b (already scaled by any model
    ///   factor: μ_eff(u) = scale·μ(u) is the same as F_b → scale·F_b);
    /// - `y_bow`: bow-point admittance Y_bow, s/kg;
    /// - `was_stuck`: the previous state, for the hysteresis rule.
    ///
    /// Stays stuck while the stick force is within μ_s F_b; otherwise takes the largest
    /// slip root of g(u) = U − u − Y_bow F_b μ(u) (the outer, stable intersection), found by
    /// Newton iteration from u = U, which converges monotonically because g is concave and
    /// decreasing there.
    ///
    /// When g(0⁺) > 0 the concave g has exactly one root in (0, U) (g(U) < 0), so the peak
    /// speed u* of g, which only decides whether a root exists and brackets it, is not
    /// needed: the bracket is (0, U). That is almost every slipping sample of Helmholtz
    /// motion (98 % on the bowed D3), and saves the two `powf` of u* and g(u*).
    #[inline]
    pub fn solve(
        &self,
        dvh_mps: f64,
        normal_force_n: f64,
        y_bow: f64,
        was_stuck: bool,
    ) -> ContactSolution {
        let curve = &self.curve;
        if normal_force_n <= 0.0 {
            // (1) Bow lifted: no force, free.
            return ContactSolution {
                force_n: 0.0,
                dv_mps: dvh_mps,
                stuck: false,
            };
        }
        let f_stick = -dvh_mps / y_bow;
        let limit = self.mu_static * normal_force_n;
        let stick = ContactSolution {
            force_n: f_stick,
            dv_mps: 0.0,
            stuck: true,
        };
        // (2) Hysteresis: remain stuck while the stick solution exists.
        if was_stuck && f_stick.abs() <= limit {
            return stick;
        }
        // (3) Look for slip roots of g(u) = U − u − load μ(u) on (0, U).
        let big_u = dvh_mps.abs();
        let s = dvh_mps.signum();
        let load = y_bow * normal_force_n;
        let lo = if big_u - load * self.mu_static > 0.0 {
            0.0
        } else {
            let u_star = curve.peak_speed(load, big_u);
            if u_star >= big_u || big_u - u_star - load * curve.mu(u_star) < 0.0 {
                // No slip root: stick (feasible because g(0⁺) ≤ 0 ⇒ |f_stick| ≤ μ_s F_b).
                return stick;
            }
            u_star
        };
        if let FrictionCurve::Hyperbolic { mu_s, mu_d, v0_mps } = *curve {
            let u = hyperbolic_root(big_u, load, mu_s, mu_d, v0_mps).clamp(lo, big_u);
            return ContactSolution {
                force_n: -s * normal_force_n * curve.mu(u),
                dv_mps: s * u,
                stuck: false,
            };
        }
        let (u, mu_root) = largest_slip_root(curve, big_u, load, lo);
        ContactSolution {
            force_n: -s * normal_force_n * mu_root,
            dv_mps: s * u,
            stuck: false,
        }
    }
}

/// The largest slip root u of g(u) = U − u − load μ(u) in [lo, U] (`big_u` = U, m/s)
/// for any curve, and μ at it: Newton from U, bracketed by [lo, U], at most
/// [`MAX_SLIP_ITERATIONS`] steps to [`SLIP_TOLERANCE_MPS`].
#[inline]
fn largest_slip_root(curve: &FrictionCurve, big_u: f64, load: f64, lo: f64) -> (f64, f64) {
    // Largest root in [lo, U]: Newton from U, bracketed by [lo, U].
    let (mut lo, mut hi) = (lo, big_u);
    let mut u = big_u;
    // The curve at the last evaluated point: (u, μ, μ′).
    let mut last = (f64::NAN, 0.0, 0.0);
    for _ in 0..MAX_SLIP_ITERATIONS {
        // g and g′ at u from one evaluation of the curve (one `powf` for a power law).
        let (mu_u, dmu_u) = curve.mu_dmu(u);
        last = (u, mu_u, dmu_u);
        let gu = big_u - u - load * mu_u;
        if gu == 0.0 {
            break;
        }
        if gu > 0.0 {
            lo = u;
        } else {
            hi = u;
        }
        let dg = -1.0 - load * dmu_u;
        let mut next = if dg < 0.0 {
            u - gu / dg
        } else {
            0.5 * (lo + hi)
        };
        if !(next >= lo && next <= hi) {
            next = 0.5 * (lo + hi);
        }
        let step = (next - u).abs();
        u = next;
        if step < SLIP_TOLERANCE_MPS {
            break;
        }
    }
    // μ(u) at the root: the last evaluation's first-order Taylor step when the final
    // Newton step was below TAYLOR_STEP_MPS (error ½|μ″|δ² < 1e-14 for the built-in
    // curves), else a fresh evaluation.
    let (u_eval, mu_eval, dmu_eval) = last;
    let mu_root = if (u - u_eval).abs() < TAYLOR_STEP_MPS {
        mu_eval + dmu_eval * (u - u_eval)
    } else {
        curve.mu(u)
    };
    (u, mu_root)
}

/// The largest root of g(u) = U − u − load μ(u) for the hyperbolic curve μ(u) = μ_d +
/// (μ_s − μ_d) v_0/(v_0 + u), in closed form: times (v_0 + u) > 0, g = 0 is the quadratic
/// (A − u)(v_0 + u) = B with A = U − load μ_d and B = load (μ_s − μ_d) v_0, whose larger
/// root is u₊ = h + √(((A + v_0)/2)² − B), h = (A − v_0)/2 (the outer, stable
/// intersection Newton's iteration from U finds; the caller has checked that it exists).
/// For h < 0 it is taken as (B − A v_0)/u₋ (the product of the roots), free of
/// cancellation. `[ENG]` Exact to rounding, where the Newton iteration stops within
/// [`SLIP_TOLERANCE_MPS`]; no iteration, one square root.
#[inline]
fn hyperbolic_root(big_u: f64, load: f64, mu_s: f64, mu_d: f64, v0_mps: f64) -> f64 {
    let a = big_u - load * mu_d;
    let b = load * (mu_s - mu_d) * v0_mps;
    let h = 0.5 * (a - v0_mps);
    let m = 0.5 * (a + v0_mps);
    let root = (m * m - b).max(0.0).sqrt();
    if h >= 0.0 {
        h + root
    } else {
        (b - a * v0_mps) / (h - root)
    }
}

/// Largest last Newton step after which μ at the root is taken from the last evaluation
/// by a first-order Taylor step instead of a new one, m/s.
const TAYLOR_STEP_MPS: f64 = 1e-9;

#[cfg(test)]
mod tests {
    use super::*;

    /// T-FRIC-2: the 14 tabulated FC-H cases, including the hysteresis pair.
    #[test]
    fn t_fric_2_cases() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/data/msw_solver_cases_FC_H.csv"
        ))
        .unwrap();
        let y_bow = 1.191105;
        let mut count = 0;
        for line in text.lines().skip(1) {
            let v: Vec<f64> = line.split(',').map(|x| x.trim().parse().unwrap()).collect();
            let (dvh, fb, prev, f, dv, stuck) = (v[0], v[1], v[2] != 0.0, v[3], v[4], v[5] != 0.0);
            let sol = solve_curve(&FrictionCurve::FC_H, dvh, fb, y_bow, prev);
            assert_eq!(sol.stuck, stuck, "case {line}");
            assert!(
                (sol.force_n - f).abs() < 1e-6,
                "case {line}: f = {}",
                sol.force_n
            );
            assert!(
                (sol.dv_mps - dv).abs() < 1e-6,
                "case {line}: dv = {}",
                sol.dv_mps
            );
            // Load line to 1e-12 and the friction law while slipping.
            assert!((sol.dv_mps - (dvh + y_bow * sol.force_n)).abs() < 1e-12);
            if !sol.stuck && fb > 0.0 {
                let mu = FrictionCurve::FC_H.mu(sol.dv_mps.abs());
                assert!((sol.force_n.abs() - fb * mu).abs() < 1e-12);
            }
            count += 1;
        }
        assert_eq!(count, 14);
    }

    /// The closed-form hyperbolic root solves g(u) = 0 to rounding, inside (0, U], and is
    /// the outer root (g < 0 just above it), wherever a slip root exists.
    #[test]
    fn hyperbolic_root_is_the_outer_root() {
        let (mu_s, mu_d, v0) = (0.8, 0.4, 0.2);
        let c = FrictionCurve::FC_H;
        for &big_u in &[1e-6, 1e-3, 0.05, 0.3, 1.0, 3.0] {
            for &load in &[0.01, 0.3, 1.0, 2.5] {
                let g = |u: f64| big_u - u - load * c.mu(u);
                let u_star = c.peak_speed(load, big_u);
                if g(u_star.min(big_u)) < 0.0 {
                    continue; // no slip root
                }
                let u = hyperbolic_root(big_u, load, mu_s, mu_d, v0);
                assert!(u >= 0.0 && u <= big_u + 1e-15, "U {big_u} load {load}: {u}");
                assert!(
                    g(u).abs() < 1e-14 * (1.0 + big_u),
                    "U {big_u} load {load}: g {}",
                    g(u)
                );
                assert!(g(u + 1e-9 * (1.0 + big_u)) < 0.0);
            }
        }
    }

    /// Random cases on every curve satisfy the load line and the friction bounds.
    #[test]
    fn random_cases_consistent() {
        let mut rng = crate::util::rng::Rng::new(7);
        let mut rnd = || rng.unit();
        for curve in [
            FrictionCurve::FC_H,
            FrictionCurve::FC_SW,
            FrictionCurve::FC_WG,
        ] {
            for _ in 0..20_000 {
                let dvh = (rnd() - 0.5) * 4.0;
                let fb = rnd() * 3.0;
                let y = 0.5 + rnd();
                let sol = solve_curve(&curve, dvh, fb, y, rnd() < 0.5);
                assert!((sol.dv_mps - (dvh + y * sol.force_n)).abs() < 1e-11);
                assert!(sol.force_n.abs() <= curve.mu_static() * fb + 1e-12);
                if !sol.stuck && fb > 0.0 {
                    assert!(sol.dv_mps * dvh >= 0.0, "slip keeps the sign of Δv_h");
                    let mu = curve.mu(sol.dv_mps.abs());
                    assert!((sol.force_n.abs() - fb * mu).abs() < 1e-9);
                }
            }
        }
    }
}
