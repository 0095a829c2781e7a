//! Parameter sweeps: grids, shards, the study instrument and the parallel cell runner
//! (docs/physics.md §6.3, §6.4; issue 5 "Scale").
//!
//! A study is a list of cells in a fixed, deterministic order. Each cell is one simulation
//! on a fresh clone of a prototype [`Instrument`], so its result depends on its parameters
//! only: not on the thread, the order of completion or the shard. [`run_cells`] computes a
//! list of cells on a rayon pool and hands every result to a callback on the calling
//! thread as it finishes (so a caller can write rows as they come and show progress); it
//! alone needs the `offline` feature (rayon), the rest builds without it.

use crate::body::Mode;
use crate::bow::FrictionConfig;
use crate::instrument::Instrument;
use crate::string::StringParams;
use crate::string::waveguide::{FingerDamping, WaveguideOptions};
use crate::util::shown::num;
#[cfg(feature = "offline")]
use rayon::prelude::*;

/// Default internal rate without torsion, Hz (§5.4: 96 kHz covers β ≥ 0.01 for cello strings
/// and is the least the thermal models need).
pub const DEFAULT_SAMPLE_RATE_HZ: f64 = 96_000.0;

/// Errors of a study setup.
#[derive(Debug, Clone, PartialEq)]
pub enum SweepError {
    /// A range or shard string is malformed; the message says why.
    BadSpec(String),
    /// A parameter is out of range; the message names it.
    BadParameter(String),
}

impl std::fmt::Display for SweepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::BadSpec(m) | Self::BadParameter(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for SweepError {}

/// `count` values from `from` to `to` inclusive, linearly spaced (one value: `from`).
pub fn linspace(from: f64, to: f64, count: usize) -> Vec<f64> {
    match count {
        0 => Vec::new(),
        1 => vec![from],
        _ => (0..count)
            .map(|i| from + (to - from) * i as f64 / (count - 1) as f64)
            .collect(),
    }
}

/// `count` values from `from` to `to` inclusive, spaced evenly in log (both > 0).
pub fn logspace(from: f64, to: f64, count: usize) -> Vec<f64> {
    let (a, b) = (from.ln(), to.ln());
    linspace(a, b, count).into_iter().map(f64::exp).collect()
}

/// Most values one axis of a study may have (a 100 × 100 grid is a day's work on a laptop;
/// 10 000 points on one axis is far past any figure's resolution).
pub const MAX_AXIS_COUNT: usize = 10_000;

/// Most cells one study may have (all axes together): 10⁶, already weeks of CPU time for the
/// transient studies.
pub const MAX_STUDY_CELLS: usize = 1_000_000;

/// An error unless the axes of `counts` make at most [`MAX_STUDY_CELLS`] cells. `what`
/// names the axes for the message (`--accel × --force`).
pub fn check_cells(counts: &[usize], what: &str) -> Result<usize, SweepError> {
    let total = counts
        .iter()
        .try_fold(1usize, |acc, &n| acc.checked_mul(n))
        .filter(|&n| n <= MAX_STUDY_CELLS);
    total.ok_or_else(|| {
        let shown: Vec<String> = counts.iter().map(usize::to_string).collect();
        SweepError::BadParameter(format!(
            "{what}: {} cells is more than {MAX_STUDY_CELLS}; use fewer points or split the study",
            shown.join(" × ")
        ))
    })
}

/// An error unless `values` (the points of one axis, named `what`) are finite and strictly
/// increasing, so that every cell of a study is a distinct point with a distinct CSV key.
pub fn check_increasing(values: &[f64], what: &str) -> Result<(), SweepError> {
    if let Some(x) = values.iter().find(|x| !x.is_finite()) {
        return Err(SweepError::BadSpec(format!(
            "{what}: point {} is not finite",
            crate::util::shown::num(*x)
        )));
    }
    for (i, w) in values.windows(2).enumerate() {
        if w[0] >= w[1] {
            return Err(SweepError::BadSpec(format!(
                "{what}: points {i} and {} ({} and {}) are not distinct and increasing; \
                 widen the range or use fewer points",
                i + 1,
                crate::util::shown::num(w[0]),
                crate::util::shown::num(w[1])
            )));
        }
    }
    Ok(())
}

/// A `from:to:count` range: `count` ≥ 2 points from `from` to `to` (inclusive, `from < to`),
/// or one point (`x` or `x:x:1`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeSpec {
    /// First value.
    pub from: f64,
    /// Last value (inclusive).
    pub to: f64,
    /// Number of values, 1 to [`MAX_AXIS_COUNT`].
    pub count: usize,
}

impl RangeSpec {
    /// Parse `from:to:count` (`from < to`, 2 ≤ count ≤ [`MAX_AXIS_COUNT`]), or a single
    /// value `x` (= `x:x:1`).
    pub fn parse(s: &str) -> Result<Self, SweepError> {
        let bad = |why: &str| {
            SweepError::BadSpec(format!(
                "range `{}`: {why} (expected FROM:TO:COUNT with FROM < TO, e.g. 0.1:3.0:50, or \
                 one value)",
                crate::util::shown::text(s)
            ))
        };
        let parts: Vec<&str> = s.split(':').collect();
        let num = |p: &str| p.trim().parse::<f64>().ok().filter(|x| x.is_finite());
        match parts.as_slice() {
            [x] => {
                let v = num(x).ok_or_else(|| bad("not a number"))?;
                Ok(Self {
                    from: v,
                    to: v,
                    count: 1,
                })
            }
            [a, b, n] => {
                let from = num(a).ok_or_else(|| bad("FROM is not a number"))?;
                let to = num(b).ok_or_else(|| bad("TO is not a number"))?;
                let count = n
                    .trim()
                    .parse::<usize>()
                    .map_err(|_| bad("COUNT is not a whole number"))?;
                if count == 0 {
                    return Err(bad("COUNT must be at least 1"));
                }
                if count > MAX_AXIS_COUNT {
                    return Err(bad(&format!(
                        "COUNT {count} is more than {MAX_AXIS_COUNT} points"
                    )));
                }
                if count == 1 && from != to {
                    return Err(bad("one point (COUNT 1) needs FROM = TO"));
                }
                if count > 1 && from >= to {
                    return Err(bad("FROM must be below TO"));
                }
                Ok(Self { from, to, count })
            }
            _ => Err(bad("wrong number of fields")),
        }
    }

    /// The values, linearly spaced; an error when they are not distinct (a range narrower
    /// than the floating-point resolution).
    pub fn linear(&self) -> Result<Vec<f64>, SweepError> {
        let v = linspace(self.from, self.to, self.count);
        check_increasing(&v, &format!("range {self}"))?;
        Ok(v)
    }

    /// The values, log-spaced (requires from, to > 0); an error when they are not distinct.
    pub fn log(&self) -> Result<Vec<f64>, SweepError> {
        if self.from > 0.0 && self.to > 0.0 {
            let v = logspace(self.from, self.to, self.count);
            check_increasing(&v, &format!("log range {self}"))?;
            Ok(v)
        } else {
            Err(SweepError::BadSpec(format!(
                "log range {self}: FROM and TO must be > 0"
            )))
        }
    }
}

impl std::fmt::Display for RangeSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use crate::util::shown::num;
        write!(f, "{}:{}:{}", num(self.from), num(self.to), self.count)
    }
}

/// Played notes `START:STEP:COUNT`, STEP in Hz or in cents with a `c` suffix (the `[S1]`
/// Fig. 7 protocol is `162.35:20c:24`, §6.4): rising (STEP > 0) when COUNT ≥ 2, at most
/// [`MAX_AXIS_COUNT`] notes, every one a finite frequency > 0.
pub fn parse_notes(s: &str) -> Result<Vec<f64>, SweepError> {
    let bad = |why: &str| {
        SweepError::BadSpec(format!(
            "notes `{}`: {why} (expected START_HZ:STEP:COUNT, STEP > 0 in Hz or e.g. 20c for cents)",
            crate::util::shown::text(s)
        ))
    };
    let parts: Vec<&str> = s.split(':').map(str::trim).collect();
    let [a, step, n] = parts.as_slice() else {
        return Err(bad("wrong number of fields"));
    };
    let start: f64 = a
        .parse()
        .ok()
        .filter(|x: &f64| x.is_finite() && *x > 0.0)
        .ok_or_else(|| bad("START must be a frequency > 0"))?;
    let count: usize = n
        .parse()
        .ok()
        .filter(|&c| c >= 1)
        .ok_or_else(|| bad("COUNT must be a whole number ≥ 1"))?;
    if count > MAX_AXIS_COUNT {
        return Err(bad(&format!(
            "COUNT {count} is more than {MAX_AXIS_COUNT} notes"
        )));
    }
    let (cents, step_value) = match step.strip_suffix('c') {
        Some(c) => (true, c.parse::<f64>().ok()),
        None => (false, step.parse::<f64>().ok()),
    };
    let step_value = step_value.filter(|x| x.is_finite()).ok_or_else(|| {
        bad(if cents {
            "bad cents step"
        } else {
            "bad Hz step"
        })
    })?;
    if count > 1 && step_value <= 0.0 {
        return Err(bad("STEP must be above 0 (notes rise, each once)"));
    }
    let notes: Vec<f64> = (0..count)
        .map(|j| {
            if cents {
                start * 2f64.powf(step_value * j as f64 / 1200.0)
            } else {
                start + step_value * j as f64
            }
        })
        .collect();
    check_increasing(&notes, &format!("notes `{}`", crate::util::shown::text(s)))?;
    Ok(notes)
}

/// One slice of a study: cells `index`, `index + count`, `index + 2·count`, … (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K, 0 ≤ K < N.
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

impl Shard {
    /// The whole study.
    pub const ALL: Self = Self { index: 0, count: 1 };

    /// Parse `K/N` with 0 ≤ K < N.
    pub fn parse(s: &str) -> Result<Self, SweepError> {
        let bad = |why: &str| {
            SweepError::BadSpec(format!(
                "shard `{s}`: {why} (expected K/N with 0 <= K < N, e.g. 0/4)"
            ))
        };
        let (k, n) = s.split_once('/').ok_or_else(|| bad("missing `/`"))?;
        let index: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number"))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number"))?;
        if count == 0 || index >= count {
            return Err(bad("need 0 <= K < N"));
        }
        Ok(Self { index, count })
    }

    /// True when cell number `cell_idx` belongs to this shard.
    pub fn contains(&self, cell_idx: usize) -> bool {
        cell_idx % self.count == self.index
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The instrument a study bows: one string on a body (no sympathetic strings), run directly
/// at the internal rate.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyInstrument {
    /// The bowed string.
    pub string: StringParams,
    /// Bridge admittance modes (empty = rigid).
    pub body_modes: Vec<Mode>,
    /// Friction law and contact.
    pub friction: FrictionConfig,
    /// Bending stiffness on (§1.3).
    pub stiffness: bool,
    /// The string finger-stopped (η_F × 3, §1.4) at every pitch of the study, the open
    /// pitch included (`[S0]` §B: [`FingerDamping::Always`]); else η_F.
    pub finger_stopped: bool,
    /// Torsional waves (§1.2); the internal rate must give the torsional bridge-side round
    /// trip [`crate::engine::TORSION_ROUND_TRIP_SAMPLES`] samples at every cell's β and
    /// pitch (§5.4; [`Self::default_rate_hz`] picks one).
    pub torsion: bool,
    /// Internal sample rate, Hz.
    pub sample_rate_hz: f64,
}

impl StudyInstrument {
    /// The internal rate a study of `string` needs (§5.4): [`DEFAULT_SAMPLE_RATE_HZ`], or
    /// with torsion what the torsional bridge-side line needs at the study's lowest β and
    /// highest pitch ([`crate::engine::torsion_rate_floor_hz`]) rounded up to a multiple
    /// of 48 kHz, if that is more. Hz.
    pub fn default_rate_hz(
        string: &StringParams,
        torsion: bool,
        lowest_beta: f64,
        highest_pitch_hz: f64,
    ) -> f64 {
        if !torsion {
            return DEFAULT_SAMPLE_RATE_HZ;
        }
        let floor = crate::engine::torsion_rate_floor_hz(string, lowest_beta, highest_pitch_hz);
        let step = 48_000.0;
        DEFAULT_SAMPLE_RATE_HZ.max((floor / step).ceil() * step)
    }

    /// With torsion, an error when the internal rate is too low for β = `beta` at
    /// `pitch_hz`: the torsional bridge-side round trip must hold
    /// [`crate::engine::TORSION_ROUND_TRIP_SAMPLES`] samples (§5.4).
    pub fn check_torsion_rate(&self, pitch_hz: f64, beta: f64) -> Result<(), SweepError> {
        if !self.torsion {
            return Ok(());
        }
        let need = crate::engine::torsion_rate_floor_hz(&self.string, beta, pitch_hz);
        if self.sample_rate_hz < need * (1.0 - 1e-9) {
            return Err(SweepError::BadParameter(format!(
                "torsion at beta {} and {} Hz needs an internal rate of at least \
                 {need:.0} Hz ({} samples in the torsional bridge-side round trip, §5.4), not \
                 {} Hz",
                num(beta),
                num(pitch_hz),
                crate::engine::TORSION_ROUND_TRIP_SAMPLES,
                num(self.sample_rate_hz)
            )));
        }
        Ok(())
    }

    /// The instrument ready to be bowed at β = `beta`, stopped to sound `pitch_hz`.
    ///
    /// - Allocates: the instrument (delay lines, body, friction tables).
    pub fn build(&self, pitch_hz: f64, beta: f64) -> Result<Instrument, SweepError> {
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz >= 8_000.0) {
            return Err(SweepError::BadParameter(format!(
                "sample rate {} Hz: need ≥ 8000 Hz",
                num(self.sample_rate_hz)
            )));
        }
        if !(beta > 0.0 && beta < 0.5) {
            return Err(SweepError::BadParameter(format!(
                "beta {}: need 0 < beta < 0.5",
                num(beta)
            )));
        }
        if !(pitch_hz.is_finite() && pitch_hz >= self.string.open_freq_hz * 0.9999) {
            return Err(SweepError::BadParameter(format!(
                "pitch {} Hz is below the open {} string ({} Hz)",
                num(pitch_hz),
                self.string.name,
                self.string.open_freq_hz
            )));
        }
        self.check_torsion_rate(pitch_hz, beta)?;
        let options = WaveguideOptions {
            stiffness: self.stiffness,
            finger_damping: if self.finger_stopped {
                FingerDamping::Always
            } else {
                FingerDamping::Open
            },
            torsion: self.torsion,
            ..WaveguideOptions::default()
        };
        let mut inst = Instrument::new(
            &[self.string],
            &self.body_modes,
            self.sample_rate_hz,
            options,
            &self.friction,
        );
        set_note(&mut inst, pitch_hz, beta)?;
        Ok(inst)
    }
}

/// Stop the (only) string of `inst` to sound `pitch_hz` and bow it at β = `beta`; errors
/// when β is below the smallest the delay lines allow.
pub fn set_note(inst: &mut Instrument, pitch_hz: f64, beta: f64) -> Result<(), SweepError> {
    let w = &mut inst.strings_mut()[0];
    w.set_pitch(pitch_hz);
    if beta < w.min_beta() {
        return Err(SweepError::BadParameter(format!(
            "beta {} is below the smallest this sample rate allows at {} Hz ({:.4})",
            num(beta),
            num(pitch_hz),
            w.min_beta()
        )));
    }
    w.set_beta(beta);
    Ok(())
}

/// Compute `compute(cell)` for every cell on `threads` rayon threads (0 = rayon's default),
/// calling `done(cell_idx, result)` on the calling thread as each finishes (in completion
/// order). Returns when every cell is done.
#[cfg(feature = "offline")]
pub fn run_cells<C, R, F, D>(
    cells: &[C],
    threads: usize,
    compute: F,
    mut done: D,
) -> Result<(), SweepError>
where
    C: Sync,
    R: Send,
    F: Fn(&C) -> R + Sync,
    D: FnMut(usize, R),
{
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SweepError::BadParameter(format!("cannot start {threads} threads: {e}")))?;
    let (tx, rx) = std::sync::mpsc::channel::<(usize, R)>();
    std::thread::scope(|scope| {
        let compute = &compute;
        scope.spawn(move || {
            pool.install(|| {
                cells
                    .par_iter()
                    .enumerate()
                    .for_each_with(tx, |tx, (idx, cell)| {
                        // A closed receiver only means the caller stopped listening.
                        let _ = tx.send((idx, compute(cell)));
                    });
            });
        });
        for (idx, result) in rx {
            done(idx, result);
        }
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges() {
        let r = RangeSpec::parse("0.1:3.0:50").unwrap();
        let v = r.linear().unwrap();
        assert_eq!(v.len(), 50);
        assert_eq!(v[0], 0.1);
        assert!((v[49] - 3.0).abs() < 1e-15);
        let l = RangeSpec::parse("0.016:0.19:20").unwrap().log().unwrap();
        assert!((l[19] / 0.19 - 1.0).abs() < 1e-12 && (l[1] / l[0] - l[19] / l[18]).abs() < 1e-12);
        assert_eq!(RangeSpec::parse("2").unwrap().linear().unwrap(), vec![2.0]);
        assert_eq!(
            RangeSpec::parse("1:1:1").unwrap().linear().unwrap(),
            vec![1.0]
        );
        for bad in [
            "",
            "1:2",
            "a:2:3",
            "1:2:0",
            "1:2:x",
            "1:2:3:4", // malformed
            "2:0.5:3",
            "1:1:3",
            "1:2:1",
            "inf:2:3", // from ≥ to, one point with from ≠ to
            "0.5:2:10001",
            "0.5:2:10000000", // more than MAX_AXIS_COUNT
        ] {
            assert!(RangeSpec::parse(bad).is_err(), "{bad}");
        }
        assert!(RangeSpec::parse("0:1:3").unwrap().log().is_err());
        // FROM < TO, but the points round to the same numbers.
        let narrow = RangeSpec::parse("1:1.0000000000000002:3").unwrap();
        assert!(narrow.linear().is_err() && narrow.log().is_err());
        assert_eq!(check_cells(&[1000, 1000], "a × b"), Ok(1_000_000));
        let e = check_cells(&[1000, 1001], "--accel × --force").unwrap_err();
        assert!(e.to_string().contains("1000 × 1001 cells"), "{e}");
        assert!(check_cells(&[usize::MAX, 2], "x").is_err());
    }

    /// The `[S1]` Fig. 7 notes: 162.35 … 211.76 Hz in 24 steps of 20 cents (§6.4).
    #[test]
    fn notes() {
        let n = parse_notes("162.35:20c:24").unwrap();
        assert_eq!(n.len(), 24);
        assert!((n[23] - 211.76).abs() < 0.01, "{}", n[23]);
        assert!((n[8] - 172.0 - 6.06).abs() < 0.01, "{}", n[8]);
        assert_eq!(parse_notes("100:2:3").unwrap(), vec![100.0, 102.0, 104.0]);
        assert!(parse_notes("100:2").is_err() && parse_notes("-1:2c:3").is_err());
        // One note may have any step (the parameter line writes `F0:0:1`); more must rise.
        assert_eq!(parse_notes("146.83:0:1").unwrap(), vec![146.83]);
        for bad in [
            "100:0:3",
            "100:-2:3",
            "100:-20c:2",
            "100:0c:2",
            "100:2:10001",
        ] {
            assert!(parse_notes(bad).is_err(), "{bad}");
        }
        // Rising but not distinct in floating point.
        assert!(parse_notes("1e300:1:3").is_err());
    }

    #[test]
    fn shards() {
        let s = Shard::parse("1/3").unwrap();
        let cells: Vec<usize> = (0..10).filter(|&i| s.contains(i)).collect();
        assert_eq!(cells, vec![1, 4, 7]);
        for bad in ["3/3", "1", "a/2", "0/0", "-1/2"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        // The shards partition the cells.
        let n = 4;
        for i in 0..50 {
            let owners = (0..n)
                .filter(|&k| Shard { index: k, count: n }.contains(i))
                .count();
            assert_eq!(owners, 1);
        }
    }

    #[test]
    fn runner_visits_every_cell_once() {
        let cells: Vec<u64> = (0..100).collect();
        let mut seen = vec![0u32; 100];
        run_cells(
            &cells,
            2,
            |&c| c * c,
            |i, r| {
                assert_eq!(r, (i as u64) * (i as u64));
                seen[i] += 1;
            },
        )
        .unwrap();
        assert!(seen.iter().all(|&n| n == 1));
    }
}
