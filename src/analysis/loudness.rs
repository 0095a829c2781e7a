//! Programme loudness of a signal: ITU-R BS.1770 K-weighting and the mean-square loudness
//! in LKFS (= LUFS), ungated — what the attack study reports for the sustained part of a
//! note, where gating would change nothing.
//!
//! Based on ITU-R BS.1770-4, "Algorithms to measure audio programme loudness and true-peak
//! audio level", Annex 1: the two-stage K-weighting filter (a high shelf of about +4 dB
//! above 1.5 kHz modelling the head, then a 38 Hz high-pass, the "RLB" curve) and
//! L_K = −0.691 + 10 log₁₀ Σ_c G_c ⟨y_c²⟩, with G = 1 for the left and right channels.
//! The standard gives the coefficients at 48 kHz only; they are recomputed here for any
//! rate from the analogue prototypes' parameters (centre, gain, Q), as libebur128 and
//! pyloudnorm do, which reproduces the 48 kHz table to 10⁻⁸.

use crate::util::biquad::{Biquad, BiquadCoefficients};
use std::f64::consts::PI;

/// Stage 1 of the K-weighting: the high shelf (BS.1770 "pre-filter"), at `rate_hz`.
pub fn k_shelf(rate_hz: f64) -> BiquadCoefficients {
    // The prototype's parameters, fitted to the standard's 48 kHz coefficients.
    let f0 = 1_681.974_450_955_533;
    let gain_db = 3.999_843_853_973_347;
    let q = 0.707_175_236_955_419_6;
    let k = (PI * f0 / rate_hz).tan();
    let vh = 10f64.powf(gain_db / 20.0);
    let vb = vh.powf(0.499_666_774_154_541_6);
    let a0 = 1.0 + k / q + k * k;
    BiquadCoefficients {
        b0: (vh + vb * k / q + k * k) / a0,
        b1: 2.0 * (k * k - vh) / a0,
        b2: (vh - vb * k / q + k * k) / a0,
        a1: 2.0 * (k * k - 1.0) / a0,
        a2: (1.0 - k / q + k * k) / a0,
    }
}

/// Stage 2 of the K-weighting: the RLB high-pass at 38 Hz, at `rate_hz`.
pub fn k_highpass(rate_hz: f64) -> BiquadCoefficients {
    let f0 = 38.135_470_876_024_44;
    let q = 0.500_327_037_323_877_3;
    let k = (PI * f0 / rate_hz).tan();
    let a0 = 1.0 + k / q + k * k;
    BiquadCoefficients {
        b0: 1.0,
        b1: -2.0,
        b2: 1.0,
        a1: 2.0 * (k * k - 1.0) / a0,
        a2: (1.0 - k / q + k * k) / a0,
    }
}

/// K-weighted mean square of `x` at `rate_hz`, measured over `x[skip..]` (the filters run
/// over the whole of `x`, so `skip` samples let them settle).
pub fn k_weighted_mean_square(x: &[f32], rate_hz: f64, skip: usize) -> f64 {
    let mut shelf = Biquad::new(k_shelf(rate_hz));
    let mut hp = Biquad::new(k_highpass(rate_hz));
    let mut sum = 0.0;
    for (i, &s) in x.iter().enumerate() {
        let y = hp.tick(shelf.tick(f64::from(s)));
        if i >= skip {
            sum += y * y;
        }
    }
    sum / x.len().saturating_sub(skip).max(1) as f64
}

/// Ungated loudness of a stereo (or, with `right` = `left`'s twin, mono-in-both) signal,
/// LKFS, over `[skip..]` of each channel: −0.691 + 10 log₁₀(⟨y_L²⟩ + ⟨y_R²⟩). Silence
/// gives −∞ clamped to −200.
pub fn loudness_lkfs(left: &[f32], right: &[f32], rate_hz: f64, skip: usize) -> f64 {
    let ms =
        k_weighted_mean_square(left, rate_hz, skip) + k_weighted_mean_square(right, rate_hz, skip);
    if ms > 0.0 {
        (-0.691 + 10.0 * ms.log10()).max(-200.0)
    } else {
        -200.0
    }
}

/// The mean of `x` under a Hann window: the DC of a signal, with the leakage of its
/// periodic part (a window that is not a whole number of periods) suppressed.
pub fn hann_mean(x: &[f32]) -> f64 {
    let n = x.len() as f64;
    let (mut sum, mut weight) = (0.0, 0.0);
    for (i, &v) in x.iter().enumerate() {
        let w = 0.5 - 0.5 * (2.0 * PI * (i as f64 + 0.5) / n).cos();
        sum += w * f64::from(v);
        weight += w;
    }
    if weight > 0.0 { sum / weight } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The standard's 48 kHz coefficients (BS.1770-4 Tables 1 and 2).
    #[test]
    fn coefficients_at_48k_match_the_standard() {
        let s = k_shelf(48_000.0);
        let want = [
            1.535_124_859_586_97,
            -2.691_696_189_406_38,
            1.198_392_810_852_85,
            -1.690_659_293_182_41,
            0.732_480_774_215_85,
        ];
        for (got, want) in [s.b0, s.b1, s.b2, s.a1, s.a2].iter().zip(want) {
            assert!((got - want).abs() < 1e-8, "{got} vs {want}");
        }
        let h = k_highpass(48_000.0);
        let want = [1.0, -2.0, 1.0, -1.990_047_454_833_98, 0.990_072_250_366_21];
        for (got, want) in [h.b0, h.b1, h.b2, h.a1, h.a2].iter().zip(want) {
            assert!((got - want).abs() < 1e-8, "{got} vs {want}");
        }
    }

    /// BS.1770's calibration: a 997 Hz sine at 0 dBFS in one channel reads −3.01 LKFS, at
    /// 44.1, 48 and 96 kHz; 10 dB down reads 10 dB less; DC reads nothing.
    #[test]
    fn full_scale_sine_reads_minus_3_lkfs() {
        for rate in [44_100.0, 48_000.0, 96_000.0] {
            let n = rate as usize;
            let sine = |amp: f64| -> Vec<f32> {
                (0..n)
                    .map(|i| (amp * (2.0 * PI * 997.0 * i as f64 / rate).sin()) as f32)
                    .collect()
            };
            let silent = vec![0.0f32; n];
            let l = loudness_lkfs(&sine(1.0), &silent, rate, n / 4);
            assert!((l + 3.01).abs() < 0.02, "{rate} Hz: {l}");
            let quiet = loudness_lkfs(&sine(10f64.powf(-0.5)), &silent, rate, n / 4);
            assert!((quiet - l + 10.0).abs() < 0.01, "{quiet} vs {l}");
            let dc = vec![0.5f32; n];
            assert!(loudness_lkfs(&dc, &dc, rate, n / 4) < -60.0);
        }
        assert_eq!(loudness_lkfs(&[0.0; 100], &[0.0; 100], 48_000.0, 0), -200.0);
    }

    /// A sine of 10.3 periods on a DC of 0.01: the Hann mean finds the DC to 3e-4 (measured
    /// −1.9e-4), the plain mean is off by the unfinished period (+0.020).
    #[test]
    fn hann_mean_finds_dc_under_a_sine() {
        let x: Vec<f32> = (0..1000)
            .map(|i| (0.01 + (2.0 * PI * 10.3 * i as f64 / 1000.0).sin()) as f32)
            .collect();
        assert!((hann_mean(&x) - 0.01).abs() < 3e-4, "{}", hann_mean(&x));
        let plain = x.iter().map(|&v| f64::from(v)).sum::<f64>() / x.len() as f64;
        assert!((plain - 0.01).abs() > 0.01, "{plain}");
        assert_eq!(hann_mean(&[]), 0.0);
    }
}
