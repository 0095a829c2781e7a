//! A light finger touch on the string (harmonics): a resistive point contact on the finger
//! side of the bow, realised as a scattering junction inside the finger loop `[ENG]`.
//!
//! The finger touching the string at x_t is a dashpot: it pushes back with F = −R v on the
//! string's velocity v there. A point load on a string of impedance Z_0 is a junction like
//! the bridge's (docs/physics.md §2.4, with the body's admittance replaced by 1/R and no
//! history): with the two waves arriving at the point, a (toward the finger) and b (back
//! toward the bow),
//!
//!   v = (a + b) 2Z_0/(2Z_0 + R),  a' = v − b,  b' = v − a,
//!
//! so both waves lose δ = r (a + b), r = R/(2Z_0 + R) ∈ [0, 1): passive for any R ≥ 0
//! (R = 0: no touch; R → ∞: a rigid stop). A mode with a node at x_t (a + b = 0 there)
//! is untouched; every other mode is damped. Touched at L/n from the nut (or from the
//! stopping finger), the modes that survive are the multiples of n: the harmonic sounds.
//!
//! **In the finger loop.** The loop is one delay line whose samples older than the newest
//! [`FINGER_BLOCK`] are stored as they will return to the bow (after the loop's −1, loss
//! and dispersion, [`Waveguide::filter_finger_block`]). A wave a toward the finger is
//! stored there as −a, a wave b coming back as b. Between two indices of the line no
//! filter acts, so the junction reads the line at j_out (standing for a) and at
//! j_ret = j_out + span (for b), span = 2ℓ f_s/c the round trip touch → finger → touch
//! (ℓ = L/n), and adds δ = r (y_ret − y_out) at j_out and −δ at j_ret, each sample once
//! as the line moves past. Only the round trips matter to the standing waves — touch →
//! finger → touch (span) and bow → touch → bow (the rest of the loop) — not where j_out
//! sits, so j_out is the first index always filtered, [`FINGER_BLOCK`]. The loop must
//! hold the span after it ([`Waveguide::touch_active`] is false when it does not: a touch
//! nearer the bow than about a third of the filters' delay). Integer span `[ENG]`: the node
//! is placed to half a sample of the round trip (≈ 0.5 mm at 192 kHz on the D string).

use super::{FINGER_BLOCK, Waveguide};

/// Resistance of a light touch, multiples of the string's Z_0 `[ENG]`. A dashpot of R
/// absorbs 4 Z_0 R/(2 Z_0 + R)² of a wave crossing it, most (half) at R = 2 Z_0; a
/// lighter touch lets the fundamental through, a heavier one stops the string (the
/// touch point becomes a node of every mode: a stopped note a fourth or a fifth away).
/// 2 Z_0 makes the harmonic speak from the first strokes in the tests
/// (`tests/harmonics.rs`).
pub const TOUCH_RESISTANCE_Z0: f64 = 2.0;

/// A touch in place.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Touch {
    /// Distance from the far end (nut or stopping finger) as a fraction of the sounding
    /// length, 0 < x < 1.
    pub(super) from_finger: f64,
    /// r = R/(2Z_0 + R).
    pub(super) r: f64,
    /// Round trip touch → finger → touch, samples (0 while the loop cannot hold it).
    pub(super) span: usize,
}

impl Waveguide {
    /// Touch the string lightly at `from_finger` × the sounding length from its far end
    /// (the nut, or the finger stopping it): 1/2, 1/3, 1/4 for the natural harmonics of
    /// the open string, 1/4 of a stopped length for an artificial harmonic (the touch a
    /// fourth above the stopping finger). `None`, or a fraction outside (0, 1), lifts the
    /// touch. The touch follows the sounding length as the finger moves (vibrato on an
    /// artificial harmonic moves the whole hand). Never allocates; without a touch the
    /// string runs bit-identically to before, at the cost of one never-taken branch per
    /// sample (and housekeeping checks the whole finger loop only while touched).
    pub fn set_touch(&mut self, from_finger: Option<f64>) {
        let touch = from_finger
            .filter(|x| x.is_finite() && *x > 0.0 && *x < 1.0)
            .map(|x| Touch {
                from_finger: x,
                r: TOUCH_RESISTANCE_Z0 / (2.0 + TOUCH_RESISTANCE_Z0),
                span: 0,
            });
        if touch.map(|t| t.from_finger) == self.touch.map(|t| t.from_finger) {
            return;
        }
        self.touch = touch;
        self.unchecked = usize::MAX / 2;
        self.place_touch();
    }

    /// The touch's fraction of the sounding length from the far end, if any.
    pub fn touch(&self) -> Option<f64> {
        self.touch.map(|t| t.from_finger)
    }

    /// True when a touch is set and the finger loop can hold it (see the module docs).
    pub fn touch_active(&self) -> bool {
        self.touch.is_some_and(|t| t.span > 0)
    }

    /// Set the touch's span for the current length and delays (called by `retune`).
    pub(super) fn place_touch(&mut self) {
        let Some(t) = self.touch.as_mut() else {
            return;
        };
        let samples_per_m = self.samples_per_m;
        let span = (2.0 * t.from_finger * self.length_m * samples_per_m).round() as usize;
        // The bow reads at the tap index (and the Thiran section behind it).
        let last = self.finger_tap.idx().saturating_sub(1);
        t.span = if span >= 1 && FINGER_BLOCK + span <= last {
            span
        } else {
            0
        };
    }

    /// The junction of one sample (after this sample's push).
    #[inline(always)]
    pub(super) fn touch_tick(&mut self) {
        if let Some(t) = self.touch
            && t.span > 0
        {
            let (i, j) = (FINGER_BLOCK, FINGER_BLOCK + t.span);
            let (y_out, y_ret) = (self.finger.read(i), self.finger.read(j));
            let delta = t.r * (y_ret - y_out);
            self.finger.set(i, y_out + delta);
            self.finger.set(j, y_ret - delta);
        }
    }

    /// Finger-loop samples housekeeping must check beyond the newest ones while a touch
    /// writes older samples (0 without a touch).
    pub(super) fn touch_reach(&self) -> usize {
        self.touch.map_or(0, |t| FINGER_BLOCK + t.span + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::pitch::harmonic_amplitude;
    use crate::bow::FrictionConfig;
    use crate::string::presets::CELLO_D3;
    use crate::string::waveguide::WaveguideOptions;

    const FS: f64 = 96_000.0;

    fn string(lossless: bool) -> Waveguide {
        let options = WaveguideOptions {
            lossless,
            stiffness: false,
            ..WaveguideOptions::default()
        };
        Waveguide::new(&CELLO_D3, FS, options, &FrictionConfig::default())
    }

    /// Rigid bridge, bow off: `n` samples of the wave arriving at the bridge.
    fn ring(s: &mut Waveguide, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let a = s.bridge_incident();
                s.tick(-a, 0.0, 0.0);
                if i % 64 == 63 {
                    assert!(s.housekeeping());
                }
                a
            })
            .collect()
    }

    /// The touch is passive: a lossless plucked string keeps its energy untouched and
    /// only loses it touched; lifted, it runs as if never touched.
    #[test]
    fn passive_and_free_when_lifted() {
        let mut free = string(true);
        free.strike(1e-3);
        let mut touched = free.clone();
        touched.set_touch(Some(0.5));
        assert!(touched.touch_active());
        let e0 = free.stored_energy_j();
        ring(&mut free, 20_000);
        ring(&mut touched, 20_000);
        assert!((free.stored_energy_j() / e0 - 1.0).abs() < 1e-9);
        let e1 = touched.stored_energy_j();
        assert!(e1 < 0.9 * e0 && e1 > 0.0, "{e1} of {e0}");
        // Lifted: bit-identical to a string that never had a touch.
        let mut a = string(false);
        let mut b = string(false);
        b.set_touch(Some(0.25));
        b.set_touch(None);
        assert!(!b.touch_active() && b.touch().is_none());
        a.strike(1e-3);
        b.strike(1e-3);
        assert_eq!(ring(&mut a, 5_000), ring(&mut b, 5_000));
    }

    /// Touched at the middle, the struck open string keeps its 2nd harmonic and loses its
    /// fundamental (the node is the 2nd's, not the 1st's), against the same string
    /// untouched.
    #[test]
    fn the_node_selects_the_harmonic() {
        let f0 = CELLO_D3.open_freq_hz;
        let late = |touch: Option<f64>| {
            let mut s = string(false);
            s.strike(1e-3);
            s.set_touch(touch);
            let x = ring(&mut s, 48_000);
            let tail = x[28_800..].to_vec();
            [1.0, 2.0].map(|n| harmonic_amplitude(&tail, FS, n * f0))
        };
        let free = late(None);
        let touched = late(Some(0.5));
        assert!(
            touched[0] < 0.01 * free[0],
            "fundamental {touched:?} vs {free:?}"
        );
        assert!(
            touched[1] > 0.5 * free[1],
            "2nd harmonic {touched:?} vs {free:?}"
        );
    }
}
