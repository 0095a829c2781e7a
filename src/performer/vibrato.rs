//! Vibrato: the finger rocking on the string (docs/physics.md §5.3 "changing the note": the
//! stopped length moves, so every partial moves with it; nothing is pitch-shifted).
//!
//! The performer multiplies the finger's stopped pitch by 2^{c(t)/1200} before the engine
//! sets L = c/(2f), with c(t) = e(t) · a · D · sin 2πφ(t): D the depth in cents (the peak
//! deviation, the vibrato's extent either side of the note, so the note's mean pitch is
//! its own), a the amount from the chosen controller ([`VibratoSource`]), e(t) the onset
//! (0 for `delay_s` after the note starts, then a raised cosine to 1 over `rise_s`), and
//! φ the phase at `rate_hz`. `[ENG]` A slight irregularity, as a player's: each cycle's rate
//! and depth are drawn within ±`irregularity` of the set values by a counter-based hash of
//! (seed, note, cycle), the depth moving between cycles along a raised cosine, so a render
//! is bit-identical for the same seed and events. Every default is in docs/performer.md
//! "Vibrato".

use crate::util::rng;

/// Where the vibrato's amount comes from (× the depth parameter).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VibratoSource {
    /// The depth parameter alone (amount 1; the default).
    #[default]
    Parameter,
    /// The modulation wheel, CC1 (0 → none, 127 → the full depth; MPE: the master
    /// channel's); CC1 then no longer scales the bow force.
    ModWheel,
    /// Channel pressure, polyphonic pressure or the MPE / CLAP note's pressure, whichever
    /// is larger (0 → none, full pressure → the full depth); pressure then no longer adds
    /// bow force.
    Pressure,
}

/// Names of [`VibratoSource`] in scores, `rosin play` and the plugin.
pub const VIBRATO_SOURCE_NAMES: &[(&str, VibratoSource)] = &[
    ("parameter", VibratoSource::Parameter),
    ("cc1", VibratoSource::ModWheel),
    ("pressure", VibratoSource::Pressure),
];

/// Largest depth, cents.
pub const MAX_DEPTH_CENTS: f64 = 100.0;
/// Rate range, Hz.
pub const RATE_RANGE_HZ: (f64, f64) = (0.5, 12.0);
/// Largest irregularity.
pub const MAX_IRREGULARITY: f64 = 0.5;

/// The vibrato settings (live: the plugin automates them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vibrato {
    /// Rate, Hz (5.5: a cellist's 5–6.5 Hz).
    pub rate_hz: f64,
    /// Depth: the peak deviation either side of the note, cents (0: no vibrato, the
    /// default, so every existing render stays as it was; 15–25 is a cellist's).
    pub depth_cents: f64,
    /// From the note's start to the vibrato's onset, s.
    pub delay_s: f64,
    /// The onset's rise to the full depth, s.
    pub rise_s: f64,
    /// Each cycle's rate and depth within ± this fraction of the set values (0.1).
    pub irregularity: f64,
    /// What scales the depth.
    pub source: VibratoSource,
    /// Vibrato on open strings too (default off: a player does not vibrate an open
    /// string, which has no finger on it; natural harmonics are open strings).
    pub open_strings: bool,
    /// Seed of the irregularity.
    pub seed: u64,
}

impl Default for Vibrato {
    fn default() -> Self {
        Self {
            rate_hz: 5.5,
            depth_cents: 0.0,
            delay_s: 0.25,
            rise_s: 0.35,
            irregularity: 0.1,
            source: VibratoSource::Parameter,
            open_strings: false,
            seed: 0x5eed,
        }
    }
}

/// The vibrato of one string's note.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VibratoState {
    /// Note start, s.
    start_s: f64,
    /// Note number of the string's performance (part of the hash).
    note: u64,
    /// Phase, cycles (the integer part counts cycles since the onset).
    phase: f64,
    /// Last time advanced, s.
    last_s: f64,
    /// The amount, smoothed.
    amount: f64,
}

/// A uniform number in [−1, 1] from (seed, note, cycle, which) (SplitMix64).
fn hash_unit(seed: u64, note: u64, cycle: u64, which: u64) -> f64 {
    // The three coordinates spread by odd multipliers (SplitMix64's gamma and its two
    // mix constants), then mixed.
    let z = seed
        ^ note.wrapping_mul(rng::GOLDEN_GAMMA)
        ^ cycle.wrapping_mul(0xbf58_476d_1ce4_e5b9)
        ^ which.wrapping_mul(0x94d0_49bb_1331_11eb);
    rng::unit_of(rng::hash64(z)) * 2.0 - 1.0
}

impl VibratoState {
    /// A note starts at `t_s` (the `note`-th of the performance) with `amount`.
    pub fn start(&mut self, t_s: f64, note: u64, amount: f64) {
        *self = Self {
            start_s: t_s,
            note,
            phase: 0.0,
            last_s: t_s,
            amount,
        };
    }

    /// The deviation at `t_s` (non-decreasing), cents, for the controller amount `amount`
    /// (0..=1) smoothed with factor `alpha`.
    pub fn cents_at(&mut self, v: &Vibrato, t_s: f64, amount: f64, alpha: f64) -> f64 {
        let dt = (t_s - self.last_s).max(0.0);
        self.last_s = self.last_s.max(t_s);
        self.amount += alpha * (amount.clamp(0.0, 1.0) - self.amount);
        let depth = finite(v.depth_cents).clamp(0.0, MAX_DEPTH_CENTS);
        let since_onset = t_s - self.start_s - finite(v.delay_s).max(0.0);
        if depth == 0.0 || since_onset <= 0.0 {
            return 0.0;
        }
        let irr = finite(v.irregularity).clamp(0.0, MAX_IRREGULARITY);
        let rate = finite(v.rate_hz).clamp(RATE_RANGE_HZ.0, RATE_RANGE_HZ.1);
        // Advance the phase at this cycle's rate (rate constant within a cycle).
        let mut left = dt.min(since_onset);
        while left > 0.0 {
            let cycle = self.phase.floor();
            let r = rate * (1.0 + irr * hash_unit(v.seed, self.note, cycle as u64, 0));
            let to_end = (cycle + 1.0 - self.phase) / r;
            if left < to_end {
                self.phase += left * r;
                break;
            }
            self.phase = cycle + 1.0;
            left -= to_end;
        }
        // Depth: each cycle's value at its start, a raised cosine to the next.
        let cycle = self.phase.floor();
        let frac = self.phase - cycle;
        let d0 = 1.0 + irr * hash_unit(v.seed, self.note, cycle as u64, 1);
        let d1 = 1.0 + irr * hash_unit(v.seed, self.note, cycle as u64 + 1, 1);
        let w = 0.5 - 0.5 * (std::f64::consts::PI * frac).cos();
        let depth_now = depth * (d0 + (d1 - d0) * w);
        let rise = finite(v.rise_s).max(0.0);
        let onset = if rise > 0.0 && since_onset < rise {
            0.5 - 0.5 * (std::f64::consts::PI * since_onset / rise).cos()
        } else {
            1.0
        };
        onset * self.amount * depth_now * (2.0 * std::f64::consts::PI * self.phase).sin()
    }
}

fn finite(x: f64) -> f64 {
    if x.is_finite() { x } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(v: &Vibrato, note: u64, secs: f64, step_s: f64) -> Vec<f64> {
        let mut s = VibratoState::default();
        s.start(0.0, note, 1.0);
        (0..(secs / step_s) as usize)
            .map(|k| s.cents_at(v, (k + 1) as f64 * step_s, 1.0, 1.0))
            .collect()
    }

    /// Regular: the rate and depth asked for, after the onset delay and rise.
    #[test]
    fn regular_vibrato_has_its_rate_and_depth() {
        let v = Vibrato {
            depth_cents: 20.0,
            irregularity: 0.0,
            ..Vibrato::default()
        };
        let step = 1.0 / 1378.125;
        let c = track(&v, 0, 3.0, step);
        let delay = (0.25 / step) as usize;
        assert!(c[..delay].iter().all(|&x| x == 0.0));
        let tail = &c[(1.0 / step) as usize..];
        let peak = tail.iter().fold(0.0f64, |m, &x| m.max(x.abs()));
        assert!((peak - 20.0).abs() < 0.01, "{peak}");
        // Upward zero crossings over 2 s: 11 at 5.5 Hz.
        let ups = tail
            .windows(2)
            .filter(|w| w[0] < 0.0 && w[1] >= 0.0)
            .count();
        assert!((10..=12).contains(&ups), "{ups}");
        // During the rise it is smaller.
        let rise = &c[delay..delay + (0.1 / step) as usize];
        assert!(rise.iter().all(|x| x.abs() < 10.0));
    }

    /// Irregular: bit-identical for one seed and note, different for another; within the
    /// irregularity of the set depth.
    #[test]
    fn irregularity_is_deterministic_and_bounded() {
        let v = Vibrato {
            depth_cents: 20.0,
            irregularity: 0.1,
            ..Vibrato::default()
        };
        let a = track(&v, 3, 2.0, 1e-3);
        assert_eq!(a, track(&v, 3, 2.0, 1e-3));
        assert_ne!(a, track(&v, 4, 2.0, 1e-3));
        let other = Vibrato { seed: 7, ..v };
        assert_ne!(a, track(&other, 3, 2.0, 1e-3));
        let peak = a.iter().fold(0.0f64, |m, &x| m.max(x.abs()));
        assert!(peak <= 22.0 + 1e-9 && peak > 18.0, "{peak}");
        let regular = track(
            &Vibrato {
                irregularity: 0.0,
                ..v
            },
            3,
            2.0,
            1e-3,
        );
        assert_ne!(a, regular);
    }

    #[test]
    fn no_depth_or_no_amount_is_silent() {
        let v = Vibrato::default();
        assert!(track(&v, 0, 1.0, 1e-3).iter().all(|&x| x == 0.0));
        let v = Vibrato {
            depth_cents: 20.0,
            ..Vibrato::default()
        };
        let mut s = VibratoState::default();
        s.start(0.0, 0, 0.0);
        for k in 0..1000 {
            assert_eq!(s.cents_at(&v, k as f64 * 1e-3, 0.0, 1.0), 0.0);
        }
    }
}
