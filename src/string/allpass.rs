//! Lossless first-order all-pass sections in normalised-lattice form, used for the
//! fractional delays (first-order Thiran) and the stiffness dispersion cascade (§5.2).
//!
//! The section H(z) = (a + z⁻¹)/(1 + a z⁻¹) is realised as
//!   s' = −a s + √(1−a²) x,   y = √(1−a²) s + a x,
//! whose state-space matrix is orthogonal, so s'² + y² = s² + x² exactly: the section
//! stores energy but never creates or destroys it, even while `a` changes from sample to
//! sample (a modulated delay cannot blow up). This is what lets a lossless string conserve
//! energy to rounding error.

use nalgebra::Complex;

/// One normalised-lattice first-order all-pass section.
#[derive(Debug, Clone, Copy, Default)]
pub struct Allpass1 {
    /// Coefficient a, |a| < 1.
    a: f64,
    /// √(1 − a²).
    c: f64,
    /// State s (same units as the signal).
    s: f64,
}

impl Allpass1 {
    /// A section with coefficient `a` (|a| < 1).
    pub fn new(a: f64) -> Self {
        let mut ap = Self::default();
        ap.set_coefficient(a);
        ap
    }

    /// A first-order Thiran fractional delay of `delay` samples (best in [0.5, 1.5]):
    /// a = (1 − D)/(1 + D).
    pub fn thiran(delay: f64) -> Self {
        Self::new(thiran_coefficient(delay))
    }

    /// Change the coefficient, keeping the state.
    #[inline]
    pub fn set_coefficient(&mut self, a: f64) {
        debug_assert!(a.abs() < 1.0);
        self.a = a;
        self.c = (1.0 - a * a).max(0.0).sqrt();
    }

    /// Coefficient a.
    pub fn coefficient(&self) -> f64 {
        self.a
    }

    /// Process one sample.
    #[inline]
    pub fn tick(&mut self, x: f64) -> f64 {
        let y = self.c * self.s + self.a * x;
        self.s = -self.a * self.s + self.c * x;
        y
    }

    /// Hand the section over to a new input stream without a jump in its output: the
    /// state is set so that this sample's output from `x_new` (with the current
    /// coefficient) equals what the section would have output from `x_old` with
    /// coefficient `a_old`. Used when a fractional delay's integer part changes (the
    /// input is read one or more samples further along the line). Not energy-preserving.
    #[inline]
    pub fn hand_over(&mut self, x_old: f64, a_old: f64, x_new: f64) {
        let c_old = (1.0 - a_old * a_old).max(0.0).sqrt();
        let y_old = c_old * self.s + a_old * x_old;
        if self.c > 1e-6 {
            self.s = (y_old - self.a * x_new) / self.c;
        }
    }

    /// State energy s² (for energy bookkeeping).
    pub fn energy(&self) -> f64 {
        self.s * self.s
    }

    /// Zero the state.
    pub fn reset(&mut self) {
        self.s = 0.0;
    }

    /// Flush a denormal-range state.
    #[inline]
    pub fn flush_denormals(&mut self) {
        if self.s.abs() < crate::util::DENORMAL_FLOOR {
            self.s = 0.0;
        }
    }

    /// True when the state is finite.
    pub fn is_finite(&self) -> bool {
        self.s.is_finite()
    }
}

crate::util::simd::multiversion! {
/// Run every sample of `buf` (oldest first) through the cascade `sections`, in place: the
/// same filter as ticking each section in turn (all sections share one coefficient),
/// evaluated section-major, `PASS` sections per pass over the block. The recursions of
/// those sections are independent chains within a pass, so the processor overlaps them
/// instead of waiting on one long sample-by-sample chain (the finger loop filters a block
/// of waves that the bow reads only a round trip later, §5.2). Exact arithmetic is
/// unchanged; rounding differs.
pub fn process_block(sections: &mut [Allpass1], buf: &mut [f64]) {
    let Some(first) = sections.first() else {
        return;
    };
    let (a, c) = (first.a, first.c);
    debug_assert!(sections.iter().all(|s| s.a == a));
    let mut octets = sections.chunks_exact_mut(PASS);
    for group in &mut octets {
        let mut s: [f64; PASS] = std::array::from_fn(|k| group[k].s);
        for x in buf.iter_mut() {
            let mut y = *x;
            for sk in s.iter_mut() {
                let out = c * *sk + a * y;
                *sk = c * y - a * *sk;
                y = out;
            }
            *x = y;
        }
        for (sec, s) in group.iter_mut().zip(s) {
            sec.s = s;
        }
    }
    for sec in octets.into_remainder() {
        for x in buf.iter_mut() {
            *x = sec.tick(*x);
        }
    }
}
}

/// Cascades [`process_block_lanes`] filters at once (the strings of one bridge).
pub const LANES: usize = 4;

/// Sections per pass of [`process_block_lanes`] (each a [`LANES`]-wide vector recursion;
/// four keep coefficients and states in the 16 vector registers of AVX2).
const LANE_PASS: usize = 4;

crate::util::simd::multiversion! {
/// [`process_block`] for up to [`LANES`] cascades at once: lane `l` of every `buf` sample
/// (oldest first, in place) runs through `cascades[l]`, each cascade with its own shared
/// coefficient and section count. A lane past the end of its cascade passes its samples
/// through unchanged (a section with a = 1, c = 0: y = x exactly, its state never
/// stored), as does a lane with no cascade. Every lane's arithmetic is exactly that of
/// [`process_block`] on its own (the same operations in the same order, to the bit); the
/// lanes share vector instructions, so four strings cost about what one did.
pub fn process_block_lanes(cascades: &mut [&mut [Allpass1]], buf: &mut [[f64; LANES]]) {
    debug_assert!(cascades.len() <= LANES);
    let max = cascades.iter().map(|c| c.len()).max().unwrap_or(0);
    // Where every lane has real sections: one (a, c) per lane (a cascade shares its
    // coefficient), eight sections per pass (eight independent recursions in flight).
    let common = if cascades.len() == LANES {
        cascades.iter().map(|c| c.len()).min().unwrap_or(0)
    } else {
        0
    };
    let mut a = [1.0; LANES];
    let mut c = [0.0; LANES];
    for (lane, cascade) in cascades.iter().enumerate() {
        if let Some(first) = cascade.first() {
            (a[lane], c[lane]) = (first.a, first.c);
        }
    }
    let mut k0 = 0;
    while k0 + PASS <= common {
        let mut s = [[0.0; LANES]; PASS];
        for (lane, cascade) in cascades.iter().enumerate() {
            for (k, sk) in s.iter_mut().enumerate() {
                sk[lane] = cascade[k0 + k].s;
            }
        }
        for x in buf.iter_mut() {
            let mut y = *x;
            for sk in s.iter_mut() {
                let mut out = [0.0; LANES];
                for l in 0..LANES {
                    out[l] = c[l] * sk[l] + a[l] * y[l];
                    sk[l] = c[l] * y[l] - a[l] * sk[l];
                }
                y = out;
            }
            *x = y;
        }
        for (lane, cascade) in cascades.iter_mut().enumerate() {
            for (k, sk) in s.iter().enumerate() {
                cascade[k0 + k].s = sk[lane];
            }
        }
        k0 += PASS;
    }
    // The rest, where some lanes may have ended (pass-through sections).
    while k0 < max {
        let mut a = [[1.0; LANES]; LANE_PASS];
        let mut c = [[0.0; LANES]; LANE_PASS];
        let mut s = [[0.0; LANES]; LANE_PASS];
        for (lane, cascade) in cascades.iter().enumerate() {
            for k in 0..LANE_PASS {
                if let Some(sec) = cascade.get(k0 + k) {
                    (a[k][lane], c[k][lane], s[k][lane]) = (sec.a, sec.c, sec.s);
                }
            }
        }
        for x in buf.iter_mut() {
            let mut y = *x;
            for k in 0..LANE_PASS {
                let mut out = [0.0; LANES];
                for l in 0..LANES {
                    out[l] = c[k][l] * s[k][l] + a[k][l] * y[l];
                    s[k][l] = c[k][l] * y[l] - a[k][l] * s[k][l];
                }
                y = out;
            }
            *x = y;
        }
        for (lane, cascade) in cascades.iter_mut().enumerate() {
            for (k, sk) in s.iter().enumerate() {
                if let Some(sec) = cascade.get_mut(k0 + k) {
                    sec.s = sk[lane];
                }
            }
        }
        k0 += LANE_PASS;
    }
}
}

/// Sections per pass of [`process_block`]: independent recursions the processor can
/// overlap (one shared coefficient keeps them all in registers).
const PASS: usize = 8;

/// First-order Thiran coefficient for a delay of `delay` samples.
pub fn thiran_coefficient(delay: f64) -> f64 {
    (1.0 - delay) / (1.0 + delay)
}

/// Frequency response of (a + z⁻¹)/(1 + a z⁻¹) at normalised radian frequency `w`.
pub fn response(a: f64, w: f64) -> Complex<f64> {
    let z1 = Complex::from_polar(1.0, -w);
    (z1 + a) / (z1 * a + 1.0)
}

/// A normalised radian frequency w (rad/sample) with its sine and cosine, to evaluate
/// several phase delays at one frequency without recomputing them (the results are those
/// of the per-call functions, bit for bit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frequency {
    /// w, rad/sample.
    pub w: f64,
    /// sin w.
    pub sin_w: f64,
    /// cos w.
    pub cos_w: f64,
}

impl Frequency {
    /// `w` (rad/sample) with its sine and cosine.
    pub fn new(w: f64) -> Self {
        Self {
            w,
            sin_w: w.sin(),
            cos_w: w.cos(),
        }
    }
}

/// Phase delay −arg H(e^{iw})/w of the section, samples (continuous in `w` for w < π).
pub fn phase_delay(a: f64, w: f64) -> f64 {
    phase_delay_at(a, &Frequency::new(w))
}

/// [`phase_delay`] at a [`Frequency`] whose sine and cosine are known.
pub fn phase_delay_at(a: f64, f: &Frequency) -> f64 {
    // arg H = −w + 2 atan(a sin w/(1 + a cos w)) for the section above.
    let phase = -f.w + 2.0 * (a * f.sin_w).atan2(1.0 + a * f.cos_w);
    -phase / f.w
}

/// Highest w (rad/sample) at which [`thiran_phase_delay`] uses its series.
const THIRAN_SERIES_MAX_W: f64 = 0.1;

/// Phase delay of the first-order Thiran section for a delay of `delay` samples
/// (coefficient [`thiran_coefficient`]) at `f`, samples: [`phase_delay_at`] without its
/// atan2 where w is small. `[ENG]` At w ≤ 0.1 rad/sample (every fundamental at the
/// internal rates but the highest violin notes at 88.2 kHz) the power series in w of
/// −arg H/w, d + c₂w² + c₄w⁴ + c₆w⁶ with c₂ = d(1 − d²)/12, c₄ = c₂(2 − 3d²)/20 and c₆
/// below (derived from the section's phase, in r = (1 − d)/2), which is within 2e-10
/// samples of the exact phase delay for 0.3 ≤ d ≤ 1.7 (unit test); above it the exact
/// one. The glide path evaluates this several times per output sample (§5.3).
pub fn thiran_phase_delay(delay: f64, f: &Frequency) -> f64 {
    if f.w > THIRAN_SERIES_MAX_W {
        return phase_delay_at(thiran_coefficient(delay), f);
    }
    let d = delay;
    let w2 = f.w * f.w;
    let c2 = d * (1.0 - d * d) * (1.0 / 12.0);
    let c4 = c2 * (2.0 - 3.0 * d * d) * (1.0 / 20.0);
    let r = 0.5 * (1.0 - d);
    let c6 = r
        * (r - 1.0)
        * (2.0 * r - 1.0)
        * (1.0 + r * (-60.0 + r * (420.0 + r * (-720.0 + 360.0 * r))))
        * (1.0 / 2520.0);
    d + w2 * (c2 + w2 * (c4 + w2 * c6))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The series of `thiran_phase_delay` is the exact phase delay within 2e-10 samples
    /// wherever it is used (0.3 ≤ d ≤ 1.7, w ≤ 0.1), and above w = 0.1 it is the exact one.
    #[test]
    fn thiran_series_is_the_phase_delay() {
        let mut worst: f64 = 0.0;
        for i in 0..=140 {
            let d = 0.3 + i as f64 * 0.01;
            for j in 1..=100 {
                let f = Frequency::new(0.001 * j as f64);
                let exact = phase_delay_at(thiran_coefficient(d), &f);
                worst = worst.max((thiran_phase_delay(d, &f) - exact).abs());
            }
            let f = Frequency::new(0.2);
            assert_eq!(
                thiran_phase_delay(d, &f),
                phase_delay_at(thiran_coefficient(d), &f)
            );
        }
        assert!(worst < 2e-10, "worst {worst}");
        // The series does correct the DC delay (the w² term matters at these w).
        let f = Frequency::new(0.1);
        assert!((thiran_phase_delay(1.7, &f) - 1.7).abs() > 1e-3);
    }

    #[test]
    fn phase_delay_matches_response() {
        for &a in &[-0.9, -0.3, 0.0, 0.2, 0.33] {
            for &w in &[0.01, 0.3, 1.0, 2.5] {
                let h = response(a, w);
                assert!((h.norm() - 1.0).abs() < 1e-12);
                let pd = -h.arg() / w;
                let pd2 = phase_delay(a, w);
                // Equal modulo 2π/w.
                let k = ((pd2 - pd) * w / (2.0 * std::f64::consts::PI)).round();
                assert!((pd2 - pd - k * 2.0 * std::f64::consts::PI / w).abs() < 1e-9);
            }
        }
        assert!((phase_delay(thiran_coefficient(0.7), 1e-4) - 0.7).abs() < 1e-6);
    }

    #[test]
    fn impulse_response_matches_transfer_function() {
        let a = -0.4;
        let mut ap = Allpass1::new(a);
        let h: Vec<f64> = (0..400)
            .map(|i| ap.tick(if i == 0 { 1.0 } else { 0.0 }))
            .collect();
        for &w in &[0.1, 1.0, 2.0] {
            let y: Complex<f64> = h
                .iter()
                .enumerate()
                .map(|(i, &x)| Complex::from_polar(x, -w * i as f64))
                .sum();
            assert!((y - response(a, w)).norm() < 1e-9);
        }
    }

    /// The block cascade equals section-by-section ticking (to rounding), for every
    /// section count and block split, and keeps the state between blocks.
    #[test]
    fn block_matches_sections() {
        for n in [0usize, 1, 3, 8, 11, 24] {
            let mut a: Vec<Allpass1> = vec![Allpass1::new(-0.6); n];
            let mut b = a.clone();
            let x: Vec<f64> = (0..2000)
                .map(|i| {
                    if i < 50 {
                        ((i * 7919) % 13) as f64 - 6.0
                    } else {
                        0.0
                    }
                })
                .collect();
            let ya: Vec<f64> = x
                .iter()
                .map(|&v| a.iter_mut().fold(v, |y, sec| sec.tick(y)))
                .collect();
            let mut yb = x.clone();
            for block in yb.chunks_mut(37) {
                process_block(&mut b, block);
            }
            for (i, (p, q)) in ya.iter().zip(&yb).enumerate() {
                assert!((p - q).abs() < 1e-12, "n {n} i {i}: {p} vs {q}");
            }
        }
    }

    /// The lane cascades equal each cascade's own block filter to the bit, with different
    /// coefficients and section counts per lane (and an empty one), across blocks.
    #[test]
    fn lanes_match_single_cascades_exactly() {
        // With an empty lane (pass-through passes only), and with four cascades long
        // enough for the eight-section passes.
        let sets: [&[(f64, usize)]; 3] = [
            &[(-0.6, 24), (-0.3, 13), (0.2, 0), (-0.45, 7)],
            &[(-0.6, 24), (-0.3, 17), (0.2, 9), (-0.45, 16)],
            &[(-0.5, 11), (0.1, 3)],
        ];
        for specs in sets {
            check_lanes(specs);
        }
    }

    fn check_lanes(specs: &[(f64, usize)]) {
        let mut lanes: Vec<Vec<Allpass1>> = specs
            .iter()
            .map(|&(a, n)| vec![Allpass1::new(a); n])
            .collect();
        let mut single = lanes.clone();
        let x = |i: usize, l: usize| {
            if i < 60 {
                ((i * 7919 + 31 * l) % 13) as f64 - 6.5
            } else {
                0.0
            }
        };
        let m = specs.len();
        let mut y_single: Vec<Vec<f64>> = (0..m)
            .map(|l| (0..700).map(|i| x(i, l)).collect())
            .collect();
        for (cascade, y) in single.iter_mut().zip(&mut y_single) {
            for block in y.chunks_mut(64) {
                process_block(cascade, block);
            }
        }
        let mut y_lanes: Vec<[f64; LANES]> = (0..700)
            .map(|i| std::array::from_fn(|l| if l < m { x(i, l) } else { 0.0 }))
            .collect();
        for block in y_lanes.chunks_mut(64) {
            let mut refs: Vec<&mut [Allpass1]> =
                lanes.iter_mut().map(|c| c.as_mut_slice()).collect();
            process_block_lanes(&mut refs, block);
        }
        for l in 0..m {
            for i in 0..700 {
                assert_eq!(
                    y_lanes[i][l].to_bits(),
                    y_single[l][i].to_bits(),
                    "{specs:?} lane {l} i {i}"
                );
            }
            for (p, q) in lanes[l].iter().zip(&single[l]) {
                assert_eq!(p.s.to_bits(), q.s.to_bits());
            }
            if specs[l].1 == 0 {
                assert!((0..700).all(|i| y_lanes[i][l] == x(i, l)), "pass-through");
            }
        }
    }

    /// Lossless even with a coefficient changing every sample.
    #[test]
    fn conserves_energy_while_modulated() {
        let mut ap = Allpass1::new(0.1);
        let mut e_in = 0.0;
        let mut e_out = 0.0;
        for i in 0..10_000 {
            ap.set_coefficient(0.3 * (i as f64 * 0.01).sin());
            let x = if i < 100 {
                ((i * 7919) % 13) as f64 - 6.0
            } else {
                0.0
            };
            let y = ap.tick(x);
            e_in += x * x;
            e_out += y * y;
        }
        assert!(((e_out + ap.energy()) - e_in).abs() < 1e-10 * e_in);
    }
}
