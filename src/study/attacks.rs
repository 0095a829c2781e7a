//! The instrument's attacks: notes played through the [`Player`] exactly as the plugin
//! plays them (performer, four strings on the body, torsion, radiated output), each
//! measured from its note on: the latency of the first slip, the time to steady Helmholtz
//! motion, the class it ends in, and its sustained loudness (`rosin attacks`).
//!
//! Three transitions are studied ([`Transition`]): a detached note on a string at rest, a
//! legato change (the finger moves a whole tone under a running stroke) and a bow change
//! (the same note re-attacked in the other direction on the ringing string).
//!
//! Measures, on the probes of the bowed string (the engine's probes follow the string
//! bowed hardest):
//! - **first slip**: the first slip onset that reverses the string against the bow (§6.1,
//!   [`SlipDetector`]) at or after the note on;
//! - **steady**: the onset that starts the first run of [`MIN_HELMHOLTZ_PERIODS`]
//!   consecutive Helmholtz intervals (±5 % of the note's period, §6.2) after the note on —
//!   "one slip per period for 5 periods", the time the note has spoken;
//! - **class**: §6.2's [`classify_window`] over the last [`ANALYSIS_PERIODS`] periods
//!   before the note off;
//! - **loudness**: BS.1770 K-weighted loudness of the audio output over the last
//!   [`AttackConfig::loudness_window_s`] of the note ([`loudness_lkfs`]).

use crate::analysis::loudness::loudness_lkfs;
use crate::analysis::motion::{
    ANALYSIS_PERIODS, MIN_HELMHOLTZ_PERIODS, MotionClass, SlipDetector, classify_window,
    is_helmholtz_interval,
};
use crate::engine::Probe;
use crate::performer::mapping::key_freq_hz;
use crate::performer::tuning::FingerTuning;
use crate::performer::{Event, NoteLevels, TimedEvent, reaches_open};
use crate::player::{LiveControls, Player, PlayerConfig};
use crate::study::sweep::{SweepError, run_cells};

/// Host block the study plays in, samples (a DAW's buffer; the player splits it further).
pub const BLOCK: usize = 256;

/// Default note length (note on to note off), s.
pub const DEFAULT_NOTE_S: f64 = 0.8;

/// Default length of the note before a legato change or a bow change, s.
pub const DEFAULT_LEAD_S: f64 = 0.6;

/// Default window of the sustained loudness, at the end of the note, s.
pub const DEFAULT_LOUDNESS_WINDOW_S: f64 = 0.4;

/// Silence before the first note on, s (the output stage and the engine settle).
pub const PRE_ROLL_S: f64 = 0.01;

/// The notes of the default study: the cello range C2–D5 on all four strings, open and
/// stopped (C: C2 D2 F2; G: G2 A2 C3; D: D3 E3 G3; A: A3 B3 D4 E4 G4 A4 C5 D5), as the
/// performer chooses the string.
pub const DEFAULT_KEYS: [u8; 17] = [
    36, 38, 41, 43, 45, 48, 50, 52, 55, 57, 59, 62, 64, 67, 69, 72, 74,
];

/// What comes before the measured note.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transition {
    /// A new stroke on a string at rest.
    Detached,
    /// The note slurred from the note a whole tone below (or above, when that is below the
    /// string) on the same string, in the same stroke: the finger moves.
    Legato,
    /// The note re-attacked in the opposite bow direction on the ringing string: note off
    /// and note on at the same sample after [`AttackConfig::lead_s`].
    BowChange,
}

impl Transition {
    /// Every transition, in CSV order.
    pub const ALL: [Self; 3] = [Self::Detached, Self::Legato, Self::BowChange];

    /// The CSV name: `detached`, `legato`, `bow-change`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Detached => "detached",
            Self::Legato => "legato",
            Self::BowChange => "bow-change",
        }
    }

    /// The transition called `name` (as [`Self::name`], case-insensitive).
    pub fn by_name(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|t| t.name().eq_ignore_ascii_case(name))
    }
}

/// One attack to play.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttackCase {
    /// MIDI key of the measured note.
    pub key: u8,
    /// Key velocity, 0..=1.
    pub velocity: f64,
    /// Base bow position β (the live control; CC74 untouched).
    pub beta: f64,
    /// What comes before it.
    pub transition: Transition,
}

/// The study's fixed settings.
#[derive(Debug, Clone)]
pub struct AttackConfig {
    /// The player (the plugin's defaults: [`PlayerConfig::new`]).
    pub player: PlayerConfig,
    /// Live controls; each case sets its β into them.
    pub live: LiveControls,
    /// Measured note length, s.
    pub note_s: f64,
    /// Length of the note before a legato change or bow change, s.
    pub lead_s: f64,
    /// Sustained-loudness window at the end of the note, s.
    pub loudness_window_s: f64,
    /// Per-note level correction to play with instead of the player's own (`None`: the
    /// player's, as the plugin plays; the level table's measurement sets candidates).
    pub note_levels: Option<NoteLevels>,
}

impl AttackConfig {
    /// The plugin's defaults at `output_rate_hz`, default note lengths.
    pub fn new(output_rate_hz: f64) -> Self {
        Self {
            player: PlayerConfig::new(output_rate_hz),
            live: LiveControls::default(),
            note_s: DEFAULT_NOTE_S,
            lead_s: DEFAULT_LEAD_S,
            loudness_window_s: DEFAULT_LOUDNESS_WINDOW_S,
            note_levels: None,
        }
    }

    /// Check the settings.
    pub fn check(&self) -> Result<(), SweepError> {
        let bad = |what: &str| Err(SweepError::BadParameter(what.to_string()));
        let rate = self.player.engine.output_rate_hz;
        if !(8_000.0..=384_000.0).contains(&rate) {
            return bad("the output rate must be within 8 000 .. 384 000 Hz");
        }
        if !(0.1..=10.0).contains(&self.note_s) {
            return bad("the note length must be within 0.1 .. 10 s");
        }
        if !(0.1..=10.0).contains(&self.lead_s) {
            return bad("the lead-in note length must be within 0.1 .. 10 s");
        }
        if !(self.loudness_window_s > 0.0 && self.loudness_window_s < self.note_s) {
            return bad("the loudness window must be positive and shorter than the note");
        }
        Ok(())
    }
}

/// What one attack did. Times are from the measured note's note on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttackOutcome {
    /// The string that played it (index, lowest first); `None`: no string reaches it.
    pub string: Option<usize>,
    /// The note's nominal pitch (equal temperament, A4 = 440 Hz), Hz.
    pub freq_hz: f64,
    /// First reversing slip, ms.
    pub first_slip_ms: Option<f64>,
    /// Start of the first run of [`MIN_HELMHOLTZ_PERIODS`] Helmholtz periods, ms.
    pub steady_ms: Option<f64>,
    /// The motion over the note's last [`ANALYSIS_PERIODS`] periods.
    pub class: MotionClass,
    /// Sustained loudness, LKFS.
    pub loudness_lkfs: f64,
    /// Peak of the audio over the whole case, dBFS.
    pub peak_dbfs: f64,
}

impl AttackOutcome {
    /// The note's period, ms.
    pub fn period_ms(&self) -> f64 {
        1000.0 / self.freq_hz
    }
}

/// The study: config, the finger correction measured once, and the cases.
#[derive(Debug, Clone)]
pub struct AttackStudy {
    config: AttackConfig,
    tuning: FingerTuning,
}

/// The events of one case ([`AttackStudy::schedule`]).
struct Schedule {
    /// (sample, event), in time order.
    events: Vec<(usize, Event)>,
    /// Note on and off samples of the measured note.
    start: usize,
    end: usize,
    /// Samples to render.
    total: usize,
}

/// What one case played ([`AttackStudy::play`]): the stereo output, the probes of every
/// sample, and the string the measured note took (`None`: not played).
struct Played {
    left: Vec<f32>,
    right: Vec<f32>,
    probes: Vec<Probe>,
    string: Option<usize>,
}

impl AttackStudy {
    /// Check `config` and build the player once (the finger correction is calibrated here,
    /// as the plugin does when it activates, and reused for every case).
    pub fn new(config: AttackConfig) -> Result<Self, SweepError> {
        config.check()?;
        let player = Player::with_live(&config.player, &config.live);
        let tuning = *player.finger_tuning();
        Ok(Self { config, tuning })
    }

    /// The settings.
    pub fn config(&self) -> &AttackConfig {
        &self.config
    }

    /// Every (key, velocity, β, transition) combination, in that nesting order.
    pub fn grid(
        keys: &[u8],
        velocities: &[f64],
        betas: &[f64],
        transitions: &[Transition],
    ) -> Vec<AttackCase> {
        let mut cases = Vec::new();
        for &transition in transitions {
            for &beta in betas {
                for &velocity in velocities {
                    for &key in keys {
                        cases.push(AttackCase {
                            key,
                            velocity,
                            beta,
                            transition,
                        });
                    }
                }
            }
        }
        cases
    }

    /// Play every case on `threads` threads (0 = all cores), calling `done(case_idx,
    /// outcome)` as each finishes.
    pub fn run<D: FnMut(usize, AttackOutcome)>(
        &self,
        cases: &[AttackCase],
        threads: usize,
        done: D,
    ) -> Result<(), SweepError> {
        for c in cases {
            if !(c.velocity > 0.0 && c.velocity <= 1.0) {
                return Err(SweepError::BadParameter(format!(
                    "velocity {} is outside (0, 1]",
                    c.velocity
                )));
            }
            if !(0.02..=0.3).contains(&c.beta) {
                return Err(SweepError::BadParameter(format!(
                    "beta {} is outside 0.02 .. 0.3",
                    c.beta
                )));
            }
        }
        run_cells(cases, threads, |c| self.run_case(c), done)
    }

    /// Play one case and measure it.
    pub fn run_case(&self, case: &AttackCase) -> AttackOutcome {
        let cfg = &self.config;
        let rate = cfg.player.engine.output_rate_hz;
        let samples = |s: f64| (s * rate).round() as usize;
        let schedule = self.schedule(case);
        let (start, end) = (schedule.start, schedule.end);
        let Played {
            left,
            right,
            probes,
            string,
        } = self.play(case, &schedule);
        // The bow's direction: the first stroke is a down-bow (+), a bow change reverses it.
        let direction_after = match case.transition {
            Transition::BowChange => -1.0,
            _ => 1.0,
        };
        let freq_hz = key_freq_hz(f64::from(case.key));
        let period = rate / freq_hz;
        let mut detector = SlipDetector::new();
        let onsets: Vec<usize> = probes[..end]
            .iter()
            .enumerate()
            .filter_map(|(i, p)| {
                let dir = if i >= start { direction_after } else { 1.0 };
                detector.push(i, p.stuck, p.bow_point_velocity_mps, dir)
            })
            .filter(|&onset| onset >= start)
            .collect();
        let steady = onsets
            .windows(MIN_HELMHOLTZ_PERIODS + 1)
            .find(|w| {
                w.windows(2)
                    .all(|d| is_helmholtz_interval(d[1] - d[0], period))
            })
            .map(|w| w[0]);
        let window = (ANALYSIS_PERIODS as f64 * period).round() as usize;
        let class = classify_window(&onsets, end.saturating_sub(window).max(start), end, period);
        let ms = |i: usize| (i - start) as f64 * 1000.0 / rate;
        let loud_from = end - samples(cfg.loudness_window_s);
        let loudness_lkfs = loudness_lkfs(&left[..end], &right[..end], rate, loud_from);
        let peak = left
            .iter()
            .chain(&right)
            .fold(0.0f32, |m, &x| m.max(x.abs()));
        AttackOutcome {
            string,
            freq_hz,
            first_slip_ms: onsets.first().copied().map(ms),
            steady_ms: steady.map(ms),
            class,
            loudness_lkfs,
            peak_dbfs: if peak > 0.0 {
                20.0 * f64::from(peak).log10()
            } else {
                -200.0
            },
        }
    }

    /// The events of `case` in time order, from a pre-roll: the measured note alone
    /// (detached), slurred from its legato neighbour, or after a stroke on the same key
    /// (bow change); with the measured note's on and off samples and the samples to render.
    fn schedule(&self, case: &AttackCase) -> Schedule {
        let cfg = &self.config;
        let rate = cfg.player.engine.output_rate_hz;
        let samples = |s: f64| (s * rate).round() as usize;
        let on = |key| Event::NoteOn {
            channel: 0,
            key,
            velocity: case.velocity,
            note_id: None,
            string: None,
        };
        let off = |key| Event::NoteOff {
            channel: 0,
            key,
            note_id: None,
        };
        let t0 = samples(PRE_ROLL_S);
        let mut events: Vec<(usize, Event)> = Vec::new();
        let start = match case.transition {
            Transition::Detached => t0,
            Transition::Legato => {
                let start = t0 + samples(cfg.lead_s);
                let from = legato_neighbour(&cfg.player, case.key);
                events.push((t0, on(from)));
                events.push((start, on(case.key)));
                // Released just after the slur, as a player slurs.
                events.push((start + samples(0.01), off(from)));
                start
            }
            Transition::BowChange => {
                let start = t0 + samples(cfg.lead_s);
                events.push((t0, on(case.key)));
                events.push((start, off(case.key)));
                start
            }
        };
        events.push((start, on(case.key)));
        let end = start + samples(cfg.note_s);
        events.push((end, off(case.key)));
        events.sort_by_key(|e| e.0);
        Schedule {
            events,
            start,
            end,
            total: end + samples(0.05),
        }
    }

    /// Play `schedule` through a player at the case's β, block by block, with probes.
    fn play(&self, case: &AttackCase, schedule: &Schedule) -> Played {
        let cfg = &self.config;
        let live = LiveControls {
            beta: case.beta,
            ..cfg.live
        };
        let mut player = Player::with_tuning(&cfg.player, &live, &self.tuning);
        if let Some(levels) = &cfg.note_levels {
            player.set_note_levels(levels);
        }
        let total = schedule.total;
        let mut played = Played {
            left: vec![0.0f32; total],
            right: vec![0.0f32; total],
            probes: vec![Probe::default(); total],
            string: None,
        };
        let mut pos = 0;
        let mut block_events = Vec::with_capacity(8);
        while pos < total {
            let stop = (pos + BLOCK).min(total);
            block_events.clear();
            block_events.extend(
                schedule
                    .events
                    .iter()
                    .filter(|(s, _)| (pos..stop).contains(s))
                    .map(|&(s, event)| TimedEvent {
                        sample: s - pos,
                        event,
                    }),
            );
            player.process_with_probes(
                &block_events,
                &mut played.left[pos..stop],
                &mut played.right[pos..stop],
                &mut played.probes[pos..stop],
            );
            if played.string.is_none() && stop > schedule.start {
                played.string = (0..crate::controls::MAX_STRINGS)
                    .find(|&i| player.performer().string_key(i) == Some(case.key));
            }
            pos = stop;
        }
        played
    }
}

/// The note a legato change comes from: a whole tone below `key`, or above when that is
/// below the string `key` is played on (the open strings).
fn legato_neighbour(config: &PlayerConfig, key: u8) -> u8 {
    let f = key_freq_hz(f64::from(key));
    let strings = config.engine.string_set.strings;
    // The performer's string: the highest the note reaches.
    let open = strings
        .iter()
        .rev()
        .map(|s| s.open_freq_hz)
        .find(|&o| reaches_open(o, f))
        .unwrap_or(f);
    let below = key.saturating_sub(2);
    if reaches_open(open, key_freq_hz(f64::from(below))) {
        below
    } else {
        key + 2
    }
}

/// Summary statistics of a set of times, ms: (count with a value, median, 90th
/// percentile, max) over the cases that have one; `None` when none has.
pub fn time_stats(times: &[Option<f64>]) -> Option<(usize, f64, f64, f64)> {
    let mut v: Vec<f64> = times.iter().flatten().copied().collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((p * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
    Some((v.len(), q(0.5), q(0.9), v[v.len() - 1]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transitions_round_trip() {
        for t in Transition::ALL {
            assert_eq!(Transition::by_name(t.name()), Some(t));
        }
        assert_eq!(
            Transition::by_name("Bow-Change"),
            Some(Transition::BowChange)
        );
        assert_eq!(Transition::by_name("spiccato"), None);
    }

    #[test]
    fn legato_neighbours_stay_on_the_string() {
        let c = PlayerConfig::new(48_000.0);
        // Open D3 (50): C3 is on the G string, so it slurs from E3.
        assert_eq!(legato_neighbour(&c, 50), 52);
        assert_eq!(legato_neighbour(&c, 52), 50);
        assert_eq!(legato_neighbour(&c, 36), 38);
        assert_eq!(legato_neighbour(&c, 74), 72);
    }

    #[test]
    fn grid_and_stats() {
        let g = AttackStudy::grid(&[36, 50], &[0.5, 1.0], &[0.1], &Transition::ALL);
        assert_eq!(g.len(), 12);
        assert_eq!(g[0].transition, Transition::Detached);
        assert_eq!((g[3].key, g[3].velocity), (50, 1.0));
        let s = time_stats(&[Some(3.0), None, Some(1.0), Some(2.0)]).unwrap();
        assert_eq!(s, (3, 2.0, 3.0, 3.0));
        assert!(time_stats(&[None]).is_none());
    }
}
