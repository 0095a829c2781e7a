//! The offline renderer: a [`Score`] to audio and probe channels, through the same
//! [`Engine::process`] the plugin calls (DESIGN.md: "the offline renderer is a core
//! function so tests call exactly what the standalone calls").
//!
//! Controls are evaluated at block boundaries (blocks of at most [`RENDER_BLOCK`] samples,
//! split at every note start and end so notes are sample-accurate) and ramped linearly by
//! the engine inside each block, so piecewise-linear lanes are followed exactly at the
//! breakpoints and to within a block elsewhere. No extra smoothing is applied: the score's
//! lanes are the gesture. During a note its string is stopped where the bowed note sounds
//! its pitch ([`written_pitch`]; at the length the pitch gives with `tuning =
//! "exact-length"`) and bowed with the lanes; outside notes every bow is lifted (F_b = 0)
//! and the strings ring. The audio is the bridge force through the output stage's
//! bridge-force mode (DC blocked, [`crate::output`]); the probes keep the raw bridge force.
//!
//! Every render lasts [`Score::render_duration_s`] (a research score without `tail_s`:
//! exactly `duration_s`) and ends with a [`END_FADE_S`] raised-cosine fade
//! ([`fade_out_end`]), so no render ends in a click.
//!
//! Performed scores and MIDI files take the other path, [`render_performance`]: their
//! `(time_s, Event)` list is cut into blocks of at most [`PERFORMANCE_BLOCK`] samples and
//! played by a [`PerformanceSink`] (the `Player`: performer, engine and output stage) to
//! stereo audio.

use crate::controls::{BowControls, MAX_STRINGS};
use crate::engine::{Engine, EngineConfig, Probe};
use crate::output::{OutputConfig, OutputStage};
use crate::performer::{Event, TimedEvent};
use crate::score::{InstrumentSpec, OutputSpec, Score};

pub mod written_pitch;

/// Longest block the renderer hands the engine, samples.
pub const RENDER_BLOCK: usize = 32;

/// Length of the raised-cosine fade that ends every offline render, s [ENG]: 50 ms turns
/// the cut at the end into a smooth release (no click: the fade's spectrum falls off like
/// a 20 Hz-wide window's), short enough to leave a ringing tail's sound alone.
pub const END_FADE_S: f64 = 0.05;

/// Fade the end of `samples` out: the last [`END_FADE_S`] (all of a shorter render) are
/// multiplied by the raised cosine w_k = ½(1 + cos(π (k + 1)/N)), k = 0..N − 1, which
/// falls smoothly from 1 and makes the last sample exactly 0.
pub fn fade_out_end(samples: &mut [f32], sample_rate_hz: f64) {
    let n = ((END_FADE_S * sample_rate_hz).round() as usize).min(samples.len());
    let start = samples.len() - n;
    for (k, x) in samples[start..].iter_mut().enumerate() {
        let w = 0.5 * (1.0 + (std::f64::consts::PI * (k + 1) as f64 / n as f64).cos());
        *x = (f64::from(*x) * w) as f32;
    }
}

/// Probe channels at the audio rate, one entry per output sample.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Probes {
    /// Force of the strings on the bridge, N.
    pub bridge_force_n: Vec<f64>,
    /// Bow-point string velocity v of the bowed string, m/s.
    pub bow_velocity_mps: Vec<f64>,
    /// Friction force f of the bow on the bowed string, N.
    pub friction_force_n: Vec<f64>,
    /// Stick state of the bowed string.
    pub stuck: Vec<bool>,
    /// Contact temperature rise, K (0 for a friction curve).
    pub temperature_k: Vec<f64>,
}

/// A rendered score.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Rendered {
    /// Output sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Mono audio: the bridge force × [`crate::engine::OUTPUT_GAIN_PER_N`] through the
    /// output stage's DC blocker ([`crate::output::DC_BLOCKER_HZ`]), faded out over the
    /// last [`END_FADE_S`].
    pub audio: Vec<f32>,
    /// Probe channels (the raw bridge force, with its static part).
    pub probes: Probes,
    /// Decimation latency of the audio and bridge-force probe, samples.
    pub latency_samples: usize,
    /// Non-finite resets during the render (0 for a healthy run).
    pub reset_events: u64,
}

/// The engine configuration a score asks for.
pub fn engine_config(score: &Score) -> EngineConfig {
    let inst = &score.instrument;
    EngineConfig {
        output_rate_hz: score.sample_rate_hz,
        string_set: inst.strings,
        body_modes: inst.body_modes.clone(),
        friction: inst.friction,
        stiffness: inst.stiffness,
        finger_stopped: inst.finger_stopped,
        torsion: inst.torsion,
        smoothing_ms: 0.0,
        max_block: RENDER_BLOCK,
        ..EngineConfig::new(score.sample_rate_hz)
    }
}

/// The controls at time `t_s`: lanes for the strings with an active note, bows lifted
/// elsewhere; a note's string is stopped at its `finger_hz` (parallel to `score.notes`),
/// and `pitches` keeps each string's last stopped pitch.
fn controls_at(
    score: &Score,
    finger_hz: &[f64],
    t_s: f64,
    pitches: &mut [f64; MAX_STRINGS],
) -> BowControls {
    let mut c = BowControls::default();
    let lanes = &score.controls;
    for (i, s) in c.strings.iter_mut().enumerate() {
        s.beta = lanes.beta.value_at(t_s);
        s.pitch_hz = pitches[i];
    }
    for (note, &finger) in score.notes.iter().zip(finger_hz) {
        if note.start_s <= t_s && t_s < note.end_s {
            let s = &mut c.strings[note.string_idx];
            pitches[note.string_idx] = finger;
            s.pitch_hz = finger;
            s.bow_force_n = lanes.bow_force_n.value_at(t_s);
            s.bow_speed_mps = lanes.bow_speed_mps.value_at(t_s);
        }
    }
    c
}

/// Render `score` for [`Score::render_duration_s`]. Deterministic: the same score gives
/// bit-identical output. The notes sound their written pitch ([`written_pitch`]) unless
/// the score says `tuning = "exact-length"`.
pub fn render(score: &Score) -> Rendered {
    let config = engine_config(score);
    let mut engine = Engine::new(&config);
    let finger_hz = written_pitch::finger_pitches(score, &engine);
    let fs = score.sample_rate_hz;
    let total = (score.render_duration_s() * fs).round() as usize;
    // Sample indices where something starts or stops.
    let mut events: Vec<usize> = score
        .notes
        .iter()
        .flat_map(|n| {
            [
                (n.start_s * fs).round() as usize,
                (n.end_s * fs).round() as usize,
            ]
        })
        .filter(|&i| i < total)
        .collect();
    events.sort_unstable();
    events.dedup();
    let mut force_n = vec![0.0f64; total];
    let mut probes = vec![Probe::default(); total];
    let mut pitches = [0.0; MAX_STRINGS];
    let mut pos = 0;
    let mut ev = 0;
    while pos < total {
        while ev < events.len() && events[ev] <= pos {
            ev += 1;
        }
        let next_event = events.get(ev).copied().unwrap_or(total);
        let end = (pos + RENDER_BLOCK).min(next_event).min(total);
        // Targets at the block's last sample; the engine ramps to them.
        let t = (end - 1) as f64 / fs;
        let controls = controls_at(score, &finger_hz, t, &mut pitches);
        engine.process_force_with_probes(&controls, &mut force_n[pos..end], &mut probes[pos..end]);
        pos = end;
    }
    // The audio: the output stage's bridge-force mode (no DC), mono, then the end fade.
    let mut stage = OutputStage::new(&OutputConfig::default(), fs, RENDER_BLOCK);
    let mut audio = vec![0.0f32; total];
    let mut right = vec![0.0f32; total]; // the same signal: the bridge-force mode is mono
    stage.process(&force_n, &mut audio, &mut right);
    fade_out_end(&mut audio, fs);
    Rendered {
        sample_rate_hz: fs,
        audio,
        probes: Probes {
            bridge_force_n: probes.iter().map(|p| p.bridge_force_n).collect(),
            bow_velocity_mps: probes.iter().map(|p| p.bow_velocity_mps).collect(),
            friction_force_n: probes.iter().map(|p| p.friction_force_n).collect(),
            stuck: probes.iter().map(|p| p.stuck).collect(),
            temperature_k: probes.iter().map(|p| p.temperature_k).collect(),
        },
        latency_samples: engine.latency_samples(),
        reset_events: engine.reset_events(),
    }
}

// ---------------------------------------------------------------------------------------
// Performances: event lists through a PerformanceSink (the Player) to stereo audio
// ---------------------------------------------------------------------------------------

/// Longest block [`render_performance`] hands its sink, samples.
pub const PERFORMANCE_BLOCK: usize = 512;

/// What plays a performance: the `Player` (performer + engine + output stage), or a test
/// double. The contract is the Player's: `events` are sorted by `sample`, each `< left.len()`;
/// `left` and `right` have the same length; output is always finite.
pub trait PerformanceSink {
    /// Play one block.
    fn process(&mut self, events: &[TimedEvent], left: &mut [f32], right: &mut [f32]);
    /// Play one block and fill `probes` (same length as `left`).
    fn process_with_probes(
        &mut self,
        events: &[TimedEvent],
        left: &mut [f32],
        right: &mut [f32],
        probes: &mut [Probe],
    );
    /// Latency of the audio, samples.
    fn latency_samples(&self) -> usize;
}

/// What a performance is played on: what the `PlayerConfig` is built from, from a
/// performed score's tables or from `rosin render`'s flags for a MIDI file.
#[derive(Debug, Clone, PartialEq)]
pub struct PerformanceSetup {
    /// Output sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Strings, body, friction and switches.
    pub instrument: InstrumentSpec,
    /// Output mode and gain.
    pub output: OutputSpec,
}

impl PerformanceSetup {
    /// The setup of a (performed) score.
    pub fn from_score(score: &Score) -> Self {
        Self {
            sample_rate_hz: score.sample_rate_hz,
            instrument: score.instrument.clone(),
            output: score.output.clone(),
        }
    }

    /// The engine part of the Player's configuration: the instrument on the engine's
    /// musician defaults (its own smoothing and block size).
    pub fn engine_config(&self) -> EngineConfig {
        let inst = &self.instrument;
        EngineConfig {
            string_set: inst.strings,
            body_modes: inst.body_modes.clone(),
            friction: inst.friction,
            stiffness: inst.stiffness,
            finger_stopped: inst.finger_stopped,
            torsion: inst.torsion,
            ..EngineConfig::new(self.sample_rate_hz)
        }
    }
    /// The Player's configuration: [`Self::engine_config`], the performer's default
    /// mapping, and the output mode and gain on the instrument's body.
    pub fn player_config(&self) -> crate::player::PlayerConfig {
        crate::player::PlayerConfig {
            engine: self.engine_config(),
            performer: crate::performer::PerformerConfig::default(),
            output: crate::output::OutputConfig {
                mode: self.output.mode,
                gain_db: self.output.gain_db,
                body_modes: self.instrument.body_modes.clone(),
            },
        }
    }
}

/// A rendered performance ([`render_performance`] leaves the end as played; `rosin render`
/// fades it out with [`RenderedPerformance::fade_out_end`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RenderedPerformance {
    /// Output sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Left channel.
    pub left: Vec<f32>,
    /// Right channel.
    pub right: Vec<f32>,
    /// Probe channels, when asked for.
    pub probes: Option<Probes>,
    /// Latency of the audio, samples (the sink's).
    pub latency_samples: usize,
    /// Events at or after the end of the render, left out.
    pub dropped_events: usize,
}

impl RenderedPerformance {
    /// Fade both channels out over the last [`END_FADE_S`] ([`fade_out_end`]).
    pub fn fade_out_end(&mut self) {
        fade_out_end(&mut self.left, self.sample_rate_hz);
        fade_out_end(&mut self.right, self.sample_rate_hz);
    }
}

/// The output sample of an event at `time_s`: round(time × rate), negative times at 0.
pub fn event_sample(time_s: f64, sample_rate_hz: f64) -> usize {
    (time_s * sample_rate_hz).round().max(0.0) as usize
}

/// Play `events` (`(time_s, event)`, sorted by time) on `sink` for `duration_s` at
/// `sample_rate_hz`: blocks of at most [`PERFORMANCE_BLOCK`] samples, each event at sample
/// [`event_sample`] given to the block holding it as an offset into it. Events at or
/// after the end are left out (counted). With `with_probes` the sink's probes are kept.
pub fn render_performance<S: PerformanceSink + ?Sized>(
    sink: &mut S,
    events: &[(f64, Event)],
    sample_rate_hz: f64,
    duration_s: f64,
    with_probes: bool,
) -> RenderedPerformance {
    let total = (duration_s * sample_rate_hz).round().max(0.0) as usize;
    let mut timed: Vec<(usize, Event)> = events
        .iter()
        .map(|&(t, e)| (event_sample(t, sample_rate_hz), e))
        .collect();
    // Stable: rounding never reorders a sorted list, but an unsorted one is put right
    // without disturbing events of one sample.
    timed.sort_by_key(|&(sample, _)| sample);
    let dropped_events = timed.iter().filter(|&&(s, _)| s >= total).count();
    let mut left = vec![0.0f32; total];
    let mut right = vec![0.0f32; total];
    let mut probes = if with_probes {
        vec![Probe::default(); total]
    } else {
        Vec::new()
    };
    let mut block_events: Vec<TimedEvent> = Vec::with_capacity(timed.len().min(4096));
    let mut next = 0;
    let mut pos = 0;
    while pos < total {
        let end = (pos + PERFORMANCE_BLOCK).min(total);
        block_events.clear();
        while next < timed.len() && timed[next].0 < end {
            block_events.push(TimedEvent {
                sample: timed[next].0 - pos,
                event: timed[next].1,
            });
            next += 1;
        }
        let (l, r) = (&mut left[pos..end], &mut right[pos..end]);
        if with_probes {
            sink.process_with_probes(&block_events, l, r, &mut probes[pos..end]);
        } else {
            sink.process(&block_events, l, r);
        }
        pos = end;
    }
    RenderedPerformance {
        sample_rate_hz,
        left,
        right,
        probes: with_probes.then(|| Probes {
            bridge_force_n: probes.iter().map(|p| p.bridge_force_n).collect(),
            bow_velocity_mps: probes.iter().map(|p| p.bow_velocity_mps).collect(),
            friction_force_n: probes.iter().map(|p| p.friction_force_n).collect(),
            stuck: probes.iter().map(|p| p.stuck).collect(),
            temperature_k: probes.iter().map(|p| p.temperature_k).collect(),
        }),
        latency_samples: sink.latency_samples(),
        dropped_events,
    }
}
