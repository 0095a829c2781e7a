//! The built-in body radiation response (docs/physics.md §2.5, which leaves the filter open;
//! everything here is `[ENG]`).
//!
//! The radiated pressure is proportional to the time derivative of the body's volume
//! velocity. Each body mode k (§2.1, §2.3) moves with the velocity ẋ_k its bridge force
//! gives, and radiates its acceleration s·ẋ_k with a weight w_{c,k} per output channel c
//! (a microphone position). With every weight 1 the sum is the bridge acceleration s·v_br:
//!
//!   P_c(s) = N_c · T(s) · Σ_k w_{c,k} · s² / (M_k (s² + (ω_k/Q_k) s + ω_k²))
//!
//! - Each term has a double zero at s = 0 (kept exactly by the bilinear transform,
//!   (1 − z⁻¹)²), so the response at DC is zero: a constant bridge force radiates nothing.
//! - Above its resonance each term tends to w_{c,k}/M_k; T(s) shapes that smooth
//!   high-frequency part: a peaking "bridge hill" at [`BRIDGE_HILL_HZ`]
//!   (+[`BRIDGE_HILL_GAIN_DB`] dB, Q [`BRIDGE_HILL_Q`]) and a gentle second-order roll-off
//!   at [`ROLLOFF_HZ`] (Q [`ROLLOFF_Q`]: −12 dB/octave well above it).
//! - Stereo: modes below [`MONOPOLE_BELOW_HZ`] (the air modes) radiate as monopoles, with
//!   weight 1 in both channels. Above, each mode gets a per-channel weight magnitude in
//!   [`WEIGHT_RANGE`] from a fixed hash of (mode index, channel), and above
//!   [`SAME_SIGN_BELOW_HZ`] also a per-channel sign — the lobes of a higher plate mode
//!   reach two microphones with different strength and polarity, while the strong low
//!   wood modes never reach them in opposite phase (no mono cancellation). So the channels
//!   agree in the bass and decorrelate in the mid and high range.
//! - N_c normalises each channel to the same loudness as the bridge force itself (a
//!   sawtooth-weighted average over the cello's range, [`sawtooth_loudness`]), so both
//!   channels are equally loud and the radiated mode has the bridge-force mode's level.
//! - A rigid body (no modes) falls back to T(s) times a second-order high-pass at
//!   [`RIGID_HIGHPASS_HZ`] (still zero at DC), the same in both channels.

use crate::body::Mode;
use crate::util::biquad::{Biquad, BiquadCoefficients};
use crate::util::rng;
use nalgebra::Complex;
use std::f64::consts::PI;

/// Centre of the bridge hill, Hz [ENG: violin-family bridge hills lie at 2–3 kHz].
pub const BRIDGE_HILL_HZ: f64 = 2500.0;
/// Gain of the bridge hill, dB `[ENG]`.
pub const BRIDGE_HILL_GAIN_DB: f64 = 6.0;
/// Quality of the bridge hill [ENG: about 1.5 kHz wide].
pub const BRIDGE_HILL_Q: f64 = 1.5;
/// Corner of the high-frequency roll-off, Hz `[ENG]`.
pub const ROLLOFF_HZ: f64 = 6000.0;
/// Quality of the roll-off low-pass [ENG: 0.6, no peak, gentle knee].
pub const ROLLOFF_Q: f64 = 0.6;
/// Modes below this radiate in phase to both channels (monopole region), Hz `[ENG]`.
pub const MONOPOLE_BELOW_HZ: f64 = 150.0;
/// Modes below this reach both channels with the same sign (but different magnitudes);
/// above, the sign is per channel too, Hz `[ENG]`.
pub const SAME_SIGN_BELOW_HZ: f64 = 500.0;
/// Range of the per-channel weight magnitudes `[ENG]`.
pub const WEIGHT_RANGE: (f64, f64) = (0.7, 1.0);
/// High-pass corner of the rigid-body fallback, Hz `[ENG]`.
pub const RIGID_HIGHPASS_HZ: f64 = 80.0;
/// Lowest and highest fundamental of the loudness average, Hz (C2 to F5).
pub const LOUDNESS_F0_RANGE_HZ: (f64, f64) = (65.4, 700.0);
/// Highest harmonic frequency in the loudness average, Hz.
pub const LOUDNESS_MAX_HZ: f64 = 16_000.0;

/// Sawtooth-weighted loudness of a response: the power gain `power(f)` = |H(f)|² averaged
/// over the harmonics of a sawtooth (amplitude 1/n), then over fundamentals a semitone apart
/// across [`LOUDNESS_F0_RANGE_HZ`]. Harmonics stop at [`LOUDNESS_MAX_HZ`] and 0.45 ×
/// `rate_hz`. The bridge force of Helmholtz motion is close to a sawtooth, so a response of
/// loudness 1 is, on average over the range, as loud as the bridge force itself.
pub fn sawtooth_loudness(power: impl Fn(f64) -> f64, rate_hz: f64) -> f64 {
    let f_max = LOUDNESS_MAX_HZ.min(0.45 * rate_hz);
    let (lo, hi) = LOUDNESS_F0_RANGE_HZ;
    let num_notes = (12.0 * (hi / lo).log2()).floor() as usize + 1;
    let (mut total, mut used) = (0.0, 0);
    for i in 0..num_notes {
        let f0 = lo * 2f64.powf(i as f64 / 12.0);
        let (mut num, mut den) = (0.0, 0.0);
        let mut n = 1;
        while n as f64 * f0 <= f_max {
            let w = 1.0 / (n * n) as f64;
            num += w * power(n as f64 * f0);
            den += w;
            n += 1;
        }
        // A fundamental above the band (a very low output rate) has no harmonic in it.
        if den > 0.0 {
            total += num / den;
            used += 1;
        }
    }
    // No note in the band at all (an output rate below about 150 Hz): unity.
    let l = if used > 0 { total / used as f64 } else { 1.0 };
    if l.is_finite() && l > 0.0 { l } else { 1.0 }
}

/// Radiation weight of mode `k` in channel `c` (0 left, 1 right) for a mode at `freq_hz`.
fn weight(k: usize, c: usize, freq_hz: f64) -> f64 {
    // splitmix64 of (k, c): a fixed, platform-independent pseudo-random choice.
    let z = rng::hash64((k as u64) * 2 + c as u64 + rng::GOLDEN_GAMMA);
    let u = rng::unit_of(z);
    let magnitude = WEIGHT_RANGE.0 + (WEIGHT_RANGE.1 - WEIGHT_RANGE.0) * u;
    if freq_hz < MONOPOLE_BELOW_HZ {
        1.0
    } else if freq_hz < SAME_SIGN_BELOW_HZ || z & 1 == 0 {
        magnitude
    } else {
        -magnitude
    }
}

/// The radiation filter of §2.5 `[ENG]` for one body, at one rate: a shared shaping chain
/// T, a bank of modal acceleration resonators, and two weighted sums.
#[derive(Debug, Clone)]
pub struct Radiation {
    /// T(s): bridge hill, then roll-off.
    shaping: [Biquad; 2],
    /// Rigid-body fallback high-pass (identity when there are modes).
    highpass: Biquad,
    /// Per mode: b_0 = K²/(M_k D_0) (b_1 = −2 b_0, b_2 = b_0), 1/kg.
    c: Vec<f64>,
    /// Per mode: a_1.
    a1: Vec<f64>,
    /// Per mode: a_2.
    a2: Vec<f64>,
    /// Per mode: TDF-II states.
    s1: Vec<f64>,
    s2: Vec<f64>,
    /// Per mode: channel weights × N_c, indexed `[channel_idx][mode_idx]`.
    w: [Vec<f64>; 2],
    /// Rigid fallback: N (same both channels).
    rigid_gain: f64,
    rate_hz: f64,
}

impl Radiation {
    /// Design the radiation of `modes` at `rate_hz`.
    ///
    /// - Allocates: the per-mode arrays.
    ///
    /// Modes at or above 0.45 × the rate are dropped, as in [`crate::body::mode_bank`].
    pub fn new(modes: &[Mode], rate_hz: f64) -> Self {
        let dt = 1.0 / rate_hz;
        let shaping = [
            Biquad::new(BiquadCoefficients::peaking(
                BRIDGE_HILL_HZ,
                BRIDGE_HILL_Q,
                BRIDGE_HILL_GAIN_DB,
                rate_hz,
            )),
            Biquad::new(BiquadCoefficients::lowpass(ROLLOFF_HZ, ROLLOFF_Q, rate_hz)),
        ];
        let mut r = Self {
            shaping,
            highpass: Biquad::new(BiquadCoefficients::IDENTITY),
            c: Vec::new(),
            a1: Vec::new(),
            a2: Vec::new(),
            s1: Vec::new(),
            s2: Vec::new(),
            w: [Vec::new(), Vec::new()],
            rigid_gain: 1.0,
            rate_hz,
        };
        for (k, m) in modes
            .iter()
            .enumerate()
            .filter(|(_, m)| m.freq_hz < 0.45 * rate_hz)
        {
            // The body bank's pre-warped bilinear resonator (§2.3), acceleration out.
            let b = crate::body::mode_bank::BilinearMode::design(m, dt);
            r.c.push(b.k * b.k / (m.mass_kg * b.d0));
            r.a1.push(b.a1);
            r.a2.push(b.a2);
            for c in 0..2 {
                r.w[c].push(weight(k, c, m.freq_hz));
            }
        }
        r.s1 = vec![0.0; r.c.len()];
        r.s2 = vec![0.0; r.c.len()];
        if r.c.is_empty() {
            r.highpass = Biquad::new(BiquadCoefficients::highpass(
                RIGID_HIGHPASS_HZ,
                std::f64::consts::FRAC_1_SQRT_2,
                rate_hz,
            ));
            let l = sawtooth_loudness(|f| r.response(0, f).norm_sqr(), rate_hz);
            r.rigid_gain = 1.0 / l.sqrt();
        } else {
            for c in 0..2 {
                let l = sawtooth_loudness(|f| r.response(c, f).norm_sqr(), rate_hz);
                let n = 1.0 / l.sqrt();
                r.w[c].iter_mut().for_each(|w| *w *= n);
            }
        }
        r
    }

    /// True for the rigid-body fallback (no modes).
    pub fn is_rigid(&self) -> bool {
        self.c.is_empty()
    }

    /// Response of channel `channel` (0 left, 1 right) at `freq_hz`, as designed
    /// (digital transfer function, dimensionless pressure per unit bridge force).
    pub fn response(&self, channel: usize, freq_hz: f64) -> Complex<f64> {
        let fs = self.rate_hz;
        let t = self.shaping[0].coefficients.response(freq_hz, fs)
            * self.shaping[1].coefficients.response(freq_hz, fs);
        if self.is_rigid() {
            return t * self.highpass.coefficients.response(freq_hz, fs) * self.rigid_gain;
        }
        let w = 2.0 * PI * freq_hz / fs;
        let z1 = Complex::from_polar(1.0, -w);
        let z2 = z1 * z1;
        let num = (Complex::new(1.0, 0.0) - z1) * (Complex::new(1.0, 0.0) - z1);
        let sum: Complex<f64> = (0..self.c.len())
            .map(|k| {
                num * self.c[k] * self.w[channel][k] / (z1 * self.a1[k] + z2 * self.a2[k] + 1.0)
            })
            .sum();
        t * sum
    }

    /// One sample: bridge force `force_n` → (left, right), in units of N (loudness-matched
    /// to the force).
    #[inline]
    pub fn tick(&mut self, force_n: f64) -> (f64, f64) {
        let x = self.shaping[0].tick(force_n);
        let x = self.shaping[1].tick(x);
        let n = self.c.len();
        if n == 0 {
            let y = self.highpass.tick(x) * self.rigid_gain;
            return (y, y);
        }
        let (c, a1, a2) = (&self.c[..n], &self.a1[..n], &self.a2[..n]);
        let (s1, s2) = (&mut self.s1[..n], &mut self.s2[..n]);
        let (wl, wr) = (&self.w[0][..n], &self.w[1][..n]);
        let (mut l, mut r) = (0.0, 0.0);
        for k in 0..n {
            let bx = c[k] * x;
            let y = bx + s1[k];
            s1[k] = -2.0 * bx - a1[k] * y + s2[k];
            s2[k] = bx - a2[k] * y;
            l += wl[k] * y;
            r += wr[k] * y;
        }
        (l, r)
    }

    /// Zero the state.
    pub fn reset(&mut self) {
        self.shaping.iter_mut().for_each(Biquad::reset);
        self.highpass.reset();
        self.s1.fill(0.0);
        self.s2.fill(0.0);
    }

    /// Flush denormal-range state (once per block); false if any state is not finite.
    pub fn flush(&mut self) -> bool {
        // Flush every section (no short-circuit), then report.
        let mut ok = self.highpass.flush();
        for b in &mut self.shaping {
            ok &= b.flush();
        }
        for s in self.s1.iter_mut().chain(self.s2.iter_mut()) {
            if s.abs() < crate::util::DENORMAL_FLOOR {
                *s = 0.0;
            }
            ok &= s.is_finite();
        }
        ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::body_preset;

    #[test]
    fn loudness_of_unity_is_one() {
        assert!((sawtooth_loudness(|_| 1.0, 48_000.0) - 1.0).abs() < 1e-12);
    }

    /// Each channel is normalised to loudness 1; zero at DC.
    #[test]
    fn channels_normalised_and_dc_free() {
        for name in ["cello", "wolf", "rigid"] {
            let r = Radiation::new(body_preset(name).unwrap().modes, 48_000.0);
            for c in 0..2 {
                let l = sawtooth_loudness(|f| r.response(c, f).norm_sqr(), 48_000.0);
                assert!((l - 1.0).abs() < 1e-9, "{name} {c}: {l}");
                assert!(r.response(c, 0.0).norm() < 1e-12);
            }
        }
    }
}
