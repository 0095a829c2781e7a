//! A second-order section (transposed direct form II) and the few designs the output stage
//! needs: RBJ-cookbook peaking, low-pass and high-pass, pre-warped by the bilinear transform,
//! and a first-order high-pass (the output stage's DC blocker).
//!
//! Based on R. Bristow-Johnson, "Cookbook formulae for audio EQ biquad filter
//! coefficients" (<https://www.w3.org/TR/audio-eq-cookbook/>).

use nalgebra::Complex;
use std::f64::consts::PI;

/// Coefficients of H(z) = (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²), normalised a0 = 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BiquadCoefficients {
    pub b0: f64,
    pub b1: f64,
    pub b2: f64,
    pub a1: f64,
    pub a2: f64,
}

impl BiquadCoefficients {
    /// The identity filter H = 1.
    pub const IDENTITY: Self = Self {
        b0: 1.0,
        b1: 0.0,
        b2: 0.0,
        a1: 0.0,
        a2: 0.0,
    };

    /// Peaking equaliser at `freq_hz` with gain `gain_db` and quality `q` (cookbook "peakingEQ").
    /// A centre at or above 0.49 × the rate gives the identity.
    pub fn peaking(freq_hz: f64, q: f64, gain_db: f64, rate_hz: f64) -> Self {
        if freq_hz >= 0.49 * rate_hz {
            return Self::IDENTITY;
        }
        let a = 10f64.powf(gain_db / 40.0);
        let w0 = 2.0 * PI * freq_hz / rate_hz;
        let alpha = w0.sin() / (2.0 * q);
        let c = w0.cos();
        Self::normalise(
            [1.0 + alpha * a, -2.0 * c, 1.0 - alpha * a],
            [1.0 + alpha / a, -2.0 * c, 1.0 - alpha / a],
        )
    }

    /// Second-order low-pass at `freq_hz`, quality `q` (cookbook "LPF"); a corner at or above
    /// 0.49 × the rate gives the identity.
    pub fn lowpass(freq_hz: f64, q: f64, rate_hz: f64) -> Self {
        if freq_hz >= 0.49 * rate_hz {
            return Self::IDENTITY;
        }
        let w0 = 2.0 * PI * freq_hz / rate_hz;
        let alpha = w0.sin() / (2.0 * q);
        let c = w0.cos();
        Self::normalise(
            [(1.0 - c) / 2.0, 1.0 - c, (1.0 - c) / 2.0],
            [1.0 + alpha, -2.0 * c, 1.0 - alpha],
        )
    }

    /// Second-order high-pass at `freq_hz`, quality `q` (cookbook "HPF"): a double zero at DC.
    pub fn highpass(freq_hz: f64, q: f64, rate_hz: f64) -> Self {
        let w0 = 2.0 * PI * freq_hz.min(0.49 * rate_hz) / rate_hz;
        let alpha = w0.sin() / (2.0 * q);
        let c = w0.cos();
        Self::normalise(
            [(1.0 + c) / 2.0, -(1.0 + c), (1.0 + c) / 2.0],
            [1.0 + alpha, -2.0 * c, 1.0 - alpha],
        )
    }

    /// First-order high-pass at `freq_hz` (−3 dB there): the bilinear transform of
    /// s/(s + ω_c), pre-warped at the corner, H(z) = g (1 − z⁻¹)/(1 + a_1 z⁻¹) with
    /// K = tan(π f_c/f_s), g = 1/(1 + K), a_1 = −(1 − K)/(1 + K). A single zero at DC
    /// (a constant input decays to exactly zero, with time constant ≈ 1/(2π f_c)) and unit
    /// gain at Nyquist. Held below 0.49 × the rate.
    pub fn highpass_first_order(freq_hz: f64, rate_hz: f64) -> Self {
        let k = (PI * freq_hz.min(0.49 * rate_hz) / rate_hz).tan();
        Self::normalise([1.0, -1.0, 0.0], [1.0 + k, k - 1.0, 0.0])
    }

    fn normalise(b: [f64; 3], a: [f64; 3]) -> Self {
        Self {
            b0: b[0] / a[0],
            b1: b[1] / a[0],
            b2: b[2] / a[0],
            a1: a[1] / a[0],
            a2: a[2] / a[0],
        }
    }

    /// Frequency response H(e^{iω}) at `freq_hz` for sample rate `rate_hz`.
    pub fn response(&self, freq_hz: f64, rate_hz: f64) -> Complex<f64> {
        let w = 2.0 * PI * freq_hz / rate_hz;
        let z1 = Complex::from_polar(1.0, -w);
        let z2 = z1 * z1;
        (z1 * self.b1 + z2 * self.b2 + self.b0) / (z1 * self.a1 + z2 * self.a2 + 1.0)
    }
}

/// One biquad: coefficients and TDF-II state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    pub coefficients: BiquadCoefficients,
    s1: f64,
    s2: f64,
}

impl Biquad {
    /// A biquad at rest with `coefficients`.
    pub fn new(coefficients: BiquadCoefficients) -> Self {
        Self {
            coefficients,
            s1: 0.0,
            s2: 0.0,
        }
    }

    /// One sample.
    #[inline]
    pub fn tick(&mut self, x: f64) -> f64 {
        let c = &self.coefficients;
        let y = c.b0 * x + self.s1;
        self.s1 = c.b1 * x - c.a1 * y + self.s2;
        self.s2 = c.b2 * x - c.a2 * y;
        y
    }

    /// Zero the state.
    pub fn reset(&mut self) {
        self.s1 = 0.0;
        self.s2 = 0.0;
    }

    /// Flush denormal-range state to zero; false if the state is not finite.
    pub fn flush(&mut self) -> bool {
        for s in [&mut self.s1, &mut self.s2] {
            if s.abs() < crate::util::DENORMAL_FLOOR {
                *s = 0.0;
            }
        }
        self.s1.is_finite() && self.s2.is_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The running filter's steady-state sine response equals `response`.
    #[test]
    fn tick_matches_response() {
        let fs = 48_000.0;
        for c in [
            BiquadCoefficients::peaking(2500.0, 1.0, 6.0, fs),
            BiquadCoefficients::lowpass(6000.0, 0.6, fs),
            BiquadCoefficients::highpass(80.0, std::f64::consts::FRAC_1_SQRT_2, fs),
            BiquadCoefficients::highpass_first_order(5.0, fs),
        ] {
            let f = 1234.5;
            let mut bq = Biquad::new(c);
            let w = 2.0 * PI * f / fs;
            let (mut si, mut co, mut e) = (0.0, 0.0, 0.0);
            for n in 0..20_000 {
                let y = bq.tick((w * n as f64).sin());
                if n >= 10_000 {
                    si += y * (w * n as f64).sin();
                    co += y * (w * n as f64).cos();
                    e += 0.5;
                }
            }
            let measured = Complex::new(si / e, co / e);
            let expected = c.response(f, fs);
            assert!(
                (measured - expected).norm() < 1e-3 * expected.norm(),
                "{c:?}"
            );
        }
    }

    #[test]
    fn peaking_peak_gain() {
        let c = BiquadCoefficients::peaking(2500.0, 1.0, 6.0, 48_000.0);
        let g = 20.0 * c.response(2500.0, 48_000.0).norm().log10();
        assert!((g - 6.0).abs() < 1e-9, "{g}");
        assert!((c.response(0.0, 48_000.0).norm() - 1.0).abs() < 1e-12);
    }

    /// The first-order high-pass is −3 dB at its corner, exactly zero at DC, unity at
    /// Nyquist, and a constant input decays to zero (below 10⁻⁶ after 15 time constants).
    #[test]
    fn first_order_highpass() {
        let fs = 48_000.0;
        let c = BiquadCoefficients::highpass_first_order(5.0, fs);
        assert_eq!((c.b2, c.a2), (0.0, 0.0));
        let g = 20.0 * c.response(5.0, fs).norm().log10();
        assert!((g + 10.0 * 2f64.log10()).abs() < 1e-9, "{g}");
        assert_eq!(c.response(0.0, fs).norm(), 0.0);
        assert!((c.response(fs / 2.0, fs).norm() - 1.0).abs() < 1e-12);
        let mut bq = Biquad::new(c);
        let tau = fs / (2.0 * PI * 5.0);
        let n = (15.0 * tau) as usize;
        let mut y = 0.0;
        for _ in 0..n {
            y = bq.tick(1.0);
        }
        assert!(y.abs() < 1e-6 && y > 0.0, "{y}");
    }
}
