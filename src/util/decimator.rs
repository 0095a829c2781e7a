//! Integer-factor decimation with a linear-phase FIR anti-alias filter (§5.4: "decimate
//! the bridge force to the audio rate with a proper anti-alias filter").
//!
//! Kaiser-windowed sinc, cut-off at the output Nyquist frequency, transition band
//! [0.43, 0.57] × f_out so that everything that folds onto the band below 0.43 f_out
//! (20.6 kHz at 48 kHz) is attenuated by at least [`STOPBAND_DB`]; content between 0.43 and
//! 0.5 f_out may alias onto itself (above hearing). The filter runs only once per output
//! sample on a doubled ring buffer (contiguous dot product).

use std::f64::consts::PI;

/// Stop-band attenuation, dB.
pub const STOPBAND_DB: f64 = 90.0;
/// Pass-band edge as a fraction of the output rate.
pub const PASSBAND_EDGE: f64 = 0.43;

/// A decimating FIR filter.
#[derive(Debug, Clone)]
pub struct Decimator {
    factor: usize,
    taps: Vec<f64>,
    /// Ring buffer written twice (at `pos` and `pos + len`), so the newest `len` samples
    /// are always contiguous.
    buf: Vec<f64>,
    pos: usize,
    phase: usize,
}

/// Zeroth-order modified Bessel function I₀ (series), for the Kaiser window.
fn bessel_i0(x: f64) -> f64 {
    let mut sum = 1.0;
    let mut term = 1.0;
    let q = x * x / 4.0;
    for k in 1..50 {
        term *= q / (k * k) as f64;
        sum += term;
        if term < 1e-17 * sum {
            break;
        }
    }
    sum
}

crate::util::simd::multiversion! {
/// Σ a_i b_i with eight partial sums: a sum in one accumulator is a chain of dependent
/// adds (83 for the ×2 filter, ~4 cycles each); eight independent ones run in parallel and
/// vectorise. Exact arithmetic is unchanged; rounding differs.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    const LANES: usize = 8;
    let mut acc = [0.0; LANES];
    let (a8, b8) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let tail: f64 = a8
        .remainder()
        .iter()
        .zip(b8.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in a8.zip(b8) {
        for k in 0..LANES {
            acc[k] += x[k] * y[k];
        }
    }
    acc.iter().sum::<f64>() + tail
}
}

impl Decimator {
    /// A decimator by `factor` (1 = pass-through).
    ///
    /// - Allocates: the taps and the buffer.
    pub fn new(factor: usize) -> Self {
        assert!(factor >= 1);
        let taps = if factor == 1 {
            vec![1.0]
        } else {
            // Kaiser design (Oppenheim & Schafer §7.6): β from the attenuation, length from
            // the transition width Δω (rad/sample at the input rate).
            let a = STOPBAND_DB;
            let beta = 0.1102 * (a - 8.7);
            let dw = 2.0 * PI * (1.0 - 2.0 * PASSBAND_EDGE) / factor as f64;
            let mut n = ((a - 8.0) / (2.285 * dw)).ceil() as usize + 1;
            n |= 1; // odd: integer group delay
            let wc = PI / factor as f64;
            let mid = (n - 1) as f64 / 2.0;
            let mut h: Vec<f64> = (0..n)
                .map(|i| {
                    let t = i as f64 - mid;
                    let sinc = if t == 0.0 {
                        wc / PI
                    } else {
                        (wc * t).sin() / (PI * t)
                    };
                    let r = t / mid;
                    sinc * bessel_i0(beta * (1.0 - r * r).max(0.0).sqrt()) / bessel_i0(beta)
                })
                .collect();
            let sum: f64 = h.iter().sum();
            h.iter_mut().for_each(|x| *x /= sum);
            h
        };
        let len = taps.len();
        Self {
            factor,
            taps,
            buf: vec![0.0; 2 * len],
            pos: 0,
            phase: 0,
        }
    }

    /// The decimation factor.
    pub fn factor(&self) -> usize {
        self.factor
    }

    /// Group delay in output samples (rounded down).
    pub fn latency_output_samples(&self) -> usize {
        (self.taps.len() - 1) / 2 / self.factor
    }

    /// Group delay in input samples.
    pub fn latency_input_samples(&self) -> usize {
        (self.taps.len() - 1) / 2
    }

    /// Push one input sample; returns an output sample every `factor` pushes.
    #[inline]
    pub fn push(&mut self, x: f64) -> Option<f64> {
        let len = self.taps.len();
        self.pos = if self.pos == 0 { len - 1 } else { self.pos - 1 };
        self.buf[self.pos] = x;
        self.buf[self.pos + len] = x;
        self.phase += 1;
        if self.phase < self.factor {
            return None;
        }
        self.phase = 0;
        Some(dot(&self.buf[self.pos..self.pos + len], &self.taps))
    }

    /// Clear the history.
    pub fn reset(&mut self) {
        self.buf.fill(0.0);
        self.pos = 0;
        self.phase = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::pitch::dtft;

    fn gain_at(factor: usize, f_norm_out: f64) -> f64 {
        // Feed a sinusoid at f_norm_out × the output rate and measure the output level.
        let mut d = Decimator::new(factor);
        let fin = f_norm_out / factor as f64;
        let mut out = Vec::new();
        for i in 0..200_000 {
            if let Some(y) = d.push((2.0 * PI * fin * i as f64).sin()) {
                out.push(y);
            }
        }
        let tail = &out[out.len() / 2..];
        let f_alias = {
            let f = f_norm_out % 1.0;
            if f > 0.5 { 1.0 - f } else { f }
        };
        2.0 * dtft(tail, 1.0, f_alias, true).norm()
    }

    #[test]
    fn passband_flat_and_aliases_rejected() {
        for factor in [2, 3, 4] {
            for f in [0.01, 0.2, 0.4] {
                let g = gain_at(factor, f);
                assert!((g - 1.0).abs() < 1e-3, "factor {factor} f {f}: {g}");
            }
            // Components that would fold below the pass-band edge.
            for f in [0.6, 0.8, 0.97, 1.3] {
                if f < factor as f64 / 2.0 {
                    let g = gain_at(factor, f);
                    assert!(
                        20.0 * g.log10() < -STOPBAND_DB + 3.0,
                        "factor {factor} f {f}: {g}"
                    );
                }
            }
        }
    }
}
