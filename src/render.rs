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
//! exactly `duration_s`) and ends with a [`END_FADE_S`] raised-cosine fade ([`EndFade`]),
//! so no render ends in a click.
//!
//! Renders stream: [`render_to`] hands each finished block to a [`RenderOutput`] (and
//! [`render_performance_to`] to a [`PerformanceOutput`]) as soon as it is computed, so
//! memory does not grow with the duration (`rosin render` writes its files this way; the
//! end fade is applied in the stream, the end being known in advance). [`render`] and
//! [`render_performance`] collect the stream in memory for tests and short studies.
//!
//! Performed scores and MIDI files take the other path, [`render_performance_to`]: their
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

/// The end fade of a render of known length, applied block by block as the render streams
/// out: the last [`END_FADE_S`] (all of a shorter render) are multiplied by the raised
/// cosine w_k = ½(1 + cos(π (k + 1)/N)), k = 0..N − 1, which falls smoothly from 1 and
/// makes the last sample exactly 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EndFade {
    /// First faded sample.
    start: usize,
    /// Faded samples, N.
    len: usize,
}

impl EndFade {
    /// The fade of a render of `total_samples` at `sample_rate_hz`.
    pub fn new(total_samples: usize, sample_rate_hz: f64) -> Self {
        let len = ((END_FADE_S * sample_rate_hz).round() as usize).min(total_samples);
        Self {
            start: total_samples - len,
            len,
        }
    }

    /// Fade `block`, whose first sample is sample `first` of the render.
    pub fn apply(&self, first: usize, block: &mut [f32]) {
        let from = self.start.max(first);
        for i in from..first + block.len() {
            let k = i - self.start;
            let w = 0.5 * (1.0 + (std::f64::consts::PI * (k + 1) as f64 / self.len as f64).cos());
            let x = &mut block[i - first];
            *x = (f64::from(*x) * w) as f32;
        }
    }
}

/// Fade the end of a whole signal out ([`EndFade`] over all of `samples`).
pub fn fade_out_end(samples: &mut [f32], sample_rate_hz: f64) {
    EndFade::new(samples.len(), sample_rate_hz).apply(0, samples);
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

impl Probes {
    /// Append one block of probes.
    pub fn extend_from(&mut self, probes: &[Probe]) {
        self.bridge_force_n
            .extend(probes.iter().map(|p| p.bridge_force_n));
        self.bow_velocity_mps
            .extend(probes.iter().map(|p| p.bow_velocity_mps));
        self.friction_force_n
            .extend(probes.iter().map(|p| p.friction_force_n));
        self.stuck.extend(probes.iter().map(|p| p.stuck));
        self.temperature_k
            .extend(probes.iter().map(|p| p.temperature_k));
    }
}

/// Where a research render streams to, block by block ([`render_to`]): a file writer
/// (`rosin render`) or memory ([`render`]).
pub trait RenderOutput {
    /// What stops the render (an I/O error).
    type Error;
    /// Whether the probe channels are wanted (if not, `probes` is empty and the engine
    /// skips them).
    fn wants_probes(&self) -> bool;
    /// Take the block starting at sample `first`: the finished audio (DC blocked, faded)
    /// and, if wanted, the probes (same length).
    fn write_block(
        &mut self,
        first: usize,
        audio: &[f32],
        probes: &[Probe],
    ) -> Result<(), Self::Error>;
}

/// What a streamed render reports at its end.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RenderInfo {
    /// Output sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Samples rendered (per channel).
    pub total_samples: usize,
    /// Decimation latency of the audio and bridge-force probe, samples.
    pub latency_samples: usize,
    /// Non-finite resets during the render (0 for a healthy run).
    pub reset_events: u64,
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

/// Render `score` for [`Score::render_duration_s`], streaming it to `out` in blocks of at
/// most [`RENDER_BLOCK`] samples as they are computed: memory does not grow with the
/// duration (the score's notes and lanes aside). Deterministic: the same score gives
/// bit-identical output. The notes sound their written pitch ([`written_pitch`]) unless
/// the score says `tuning = "exact-length"`. Stops at the first error `out` returns.
pub fn render_to<O: RenderOutput + ?Sized>(
    score: &Score,
    out: &mut O,
) -> Result<RenderInfo, O::Error> {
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
    // The audio: the output stage's bridge-force mode (DC blocked), mono, then the end fade.
    let mut stage = OutputStage::new(&OutputConfig::default(), fs, RENDER_BLOCK);
    let fade = EndFade::new(total, fs);
    let with_probes = out.wants_probes();
    let mut force_n = [0.0f64; RENDER_BLOCK];
    let mut probes = [Probe::default(); RENDER_BLOCK];
    let mut audio = [0.0f32; RENDER_BLOCK];
    let mut right = [0.0f32; RENDER_BLOCK]; // the same signal: the bridge-force mode is mono
    let mut pitches = [0.0; MAX_STRINGS];
    let mut pos = 0;
    let mut ev = 0;
    while pos < total {
        while ev < events.len() && events[ev] <= pos {
            ev += 1;
        }
        let next_event = events.get(ev).copied().unwrap_or(total);
        let end = (pos + RENDER_BLOCK).min(next_event).min(total);
        let n = end - pos;
        // Targets at the block's last sample; the engine ramps to them.
        let t = (end - 1) as f64 / fs;
        let controls = controls_at(score, &finger_hz, t, &mut pitches);
        if with_probes {
            engine.process_force_with_probes(&controls, &mut force_n[..n], &mut probes[..n]);
        } else {
            engine.process_force(&controls, &mut force_n[..n]);
        }
        stage.process(&force_n[..n], &mut audio[..n], &mut right[..n]);
        fade.apply(pos, &mut audio[..n]);
        let probes = if with_probes { &probes[..n] } else { &[] };
        out.write_block(pos, &audio[..n], probes)?;
        pos = end;
    }
    Ok(RenderInfo {
        sample_rate_hz: fs,
        total_samples: total,
        latency_samples: engine.latency_samples(),
        reset_events: engine.reset_events(),
    })
}

/// [`RenderOutput`] into memory, for [`render`].
struct Collect {
    audio: Vec<f32>,
    probes: Probes,
}

impl RenderOutput for Collect {
    type Error = std::convert::Infallible;
    fn wants_probes(&self) -> bool {
        true
    }
    fn write_block(
        &mut self,
        _first: usize,
        audio: &[f32],
        probes: &[Probe],
    ) -> Result<(), Self::Error> {
        self.audio.extend_from_slice(audio);
        self.probes.extend_from(probes);
        Ok(())
    }
}

/// [`render_to`] into memory (for tests and studies of short scores: it holds about 45
/// bytes per sample; `rosin render` streams to its files instead).
pub fn render(score: &Score) -> Rendered {
    let mut collect = Collect {
        audio: Vec::new(),
        probes: Probes::default(),
    };
    let Ok(info) = render_to(score, &mut collect);
    Rendered {
        sample_rate_hz: info.sample_rate_hz,
        audio: collect.audio,
        probes: collect.probes,
        latency_samples: info.latency_samples,
        reset_events: info.reset_events,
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

/// Samples in a performance of `duration_s` at `sample_rate_hz` (per channel).
pub fn performance_samples(duration_s: f64, sample_rate_hz: f64) -> usize {
    (duration_s * sample_rate_hz).round().max(0.0) as usize
}

/// Where a performance streams to, block by block ([`render_performance_to`]).
pub trait PerformanceOutput {
    /// What stops the render (an I/O error).
    type Error;
    /// Whether the sink's probes are wanted (if not, `probes` is empty).
    fn wants_probes(&self) -> bool;
    /// Take the block starting at sample `first`, as played (not faded), with the probes
    /// if wanted (same length).
    fn write_block(
        &mut self,
        first: usize,
        left: &[f32],
        right: &[f32],
        probes: &[Probe],
    ) -> Result<(), Self::Error>;
}

/// What a streamed performance reports at its end.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PerformanceInfo {
    /// Output sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Samples rendered per channel ([`performance_samples`]).
    pub total_samples: usize,
    /// Latency of the audio, samples (the sink's).
    pub latency_samples: usize,
    /// Events at or after the end of the render, left out.
    pub dropped_events: usize,
}

/// Play `events` (`(time_s, event)`, sorted by time) on `sink` for `duration_s` at
/// `sample_rate_hz` ([`performance_samples`]), streaming the audio to `out` as it is
/// played: blocks of at most [`PERFORMANCE_BLOCK`] samples, each event at sample
/// [`event_sample`] given to the block holding it as an offset into it. Events at or
/// after the end are left out (counted). Memory grows with the events, not the duration.
/// Stops at the first error `out` returns.
pub fn render_performance_to<S, O>(
    sink: &mut S,
    events: &[(f64, Event)],
    sample_rate_hz: f64,
    duration_s: f64,
    out: &mut O,
) -> Result<PerformanceInfo, O::Error>
where
    S: PerformanceSink + ?Sized,
    O: PerformanceOutput + ?Sized,
{
    let total = performance_samples(duration_s, sample_rate_hz);
    let mut timed: Vec<(usize, Event)> = events
        .iter()
        .map(|&(t, e)| (event_sample(t, sample_rate_hz), e))
        .collect();
    // Stable: rounding never reorders a sorted list, but an unsorted one is put right
    // without disturbing events of one sample.
    timed.sort_by_key(|&(sample, _)| sample);
    let dropped_events = timed.iter().filter(|&&(s, _)| s >= total).count();
    let with_probes = out.wants_probes();
    let mut left = vec![0.0f32; PERFORMANCE_BLOCK];
    let mut right = vec![0.0f32; PERFORMANCE_BLOCK];
    let mut probes = vec![Probe::default(); if with_probes { PERFORMANCE_BLOCK } else { 0 }];
    let mut block_events: Vec<TimedEvent> = Vec::with_capacity(timed.len().min(4096));
    let mut next = 0;
    let mut pos = 0;
    while pos < total {
        let end = (pos + PERFORMANCE_BLOCK).min(total);
        let n = end - pos;
        block_events.clear();
        while next < timed.len() && timed[next].0 < end {
            block_events.push(TimedEvent {
                sample: timed[next].0 - pos,
                event: timed[next].1,
            });
            next += 1;
        }
        let (l, r) = (&mut left[..n], &mut right[..n]);
        if with_probes {
            sink.process_with_probes(&block_events, l, r, &mut probes[..n]);
        } else {
            sink.process(&block_events, l, r);
        }
        let p = if with_probes { &probes[..n] } else { &[] };
        out.write_block(pos, &left[..n], &right[..n], p)?;
        pos = end;
    }
    Ok(PerformanceInfo {
        sample_rate_hz,
        total_samples: total,
        latency_samples: sink.latency_samples(),
        dropped_events,
    })
}

/// [`PerformanceOutput`] into memory, for [`render_performance`].
struct CollectPerformance {
    left: Vec<f32>,
    right: Vec<f32>,
    probes: Option<Probes>,
}

impl PerformanceOutput for CollectPerformance {
    type Error = std::convert::Infallible;
    fn wants_probes(&self) -> bool {
        self.probes.is_some()
    }
    fn write_block(
        &mut self,
        _first: usize,
        left: &[f32],
        right: &[f32],
        probes: &[Probe],
    ) -> Result<(), Self::Error> {
        self.left.extend_from_slice(left);
        self.right.extend_from_slice(right);
        if let Some(p) = self.probes.as_mut() {
            p.extend_from(probes);
        }
        Ok(())
    }
}

/// [`render_performance_to`] into memory (for tests; `rosin render` streams to its files).
/// With `with_probes` the sink's probes are kept.
pub fn render_performance<S: PerformanceSink + ?Sized>(
    sink: &mut S,
    events: &[(f64, Event)],
    sample_rate_hz: f64,
    duration_s: f64,
    with_probes: bool,
) -> RenderedPerformance {
    let mut collect = CollectPerformance {
        left: Vec::new(),
        right: Vec::new(),
        probes: with_probes.then(Probes::default),
    };
    let Ok(info) = render_performance_to(sink, events, sample_rate_hz, duration_s, &mut collect);
    RenderedPerformance {
        sample_rate_hz,
        left: collect.left,
        right: collect.right,
        probes: collect.probes,
        latency_samples: info.latency_samples,
        dropped_events: info.dropped_events,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::parse_score;
    use std::path::Path;

    /// The fade applied block by block, in blocks of any length, is the fade of the whole.
    #[test]
    fn end_fade_in_blocks_is_the_whole_fade() {
        let rate = 8_000.0;
        let signal: Vec<f32> = (0..1_000).map(|i| (i as f32 * 0.1).sin()).collect();
        let mut whole = signal.clone();
        fade_out_end(&mut whole, rate);
        let fade = EndFade::new(signal.len(), rate);
        let mut streamed = signal.clone();
        let mut first = 0;
        for len in [7, 1, 333, 500, 159].iter().cycle() {
            let end = (first + len).min(streamed.len());
            fade.apply(first, &mut streamed[first..end]);
            first = end;
            if first == streamed.len() {
                break;
            }
        }
        assert_eq!(streamed, whole);
        assert_eq!(whole[999], 0.0);
        assert_eq!(whole[..600], signal[..600]); // 50 ms at 8 kHz: the last 400 samples
        assert_ne!(whole[600], signal[600]);
    }

    /// Streamed without probes, the audio is the in-memory render's, block for block.
    #[test]
    fn render_to_without_probes_streams_the_same_audio() {
        struct AudioOnly(Vec<f32>, usize);
        impl RenderOutput for AudioOnly {
            type Error = ();
            fn wants_probes(&self) -> bool {
                false
            }
            fn write_block(
                &mut self,
                first: usize,
                audio: &[f32],
                probes: &[Probe],
            ) -> Result<(), ()> {
                assert!(probes.is_empty() && first == self.0.len() && audio.len() <= RENDER_BLOCK);
                self.0.extend_from_slice(audio);
                self.1 += 1;
                if self.0.len() > 2_000 {
                    Err(())
                } else {
                    Ok(())
                }
            }
        }
        let text = "sample_rate = 8000\nduration_s = 0.2\ntuning = \"exact-length\"\n\
                    [[notes]]\nstart_s = 0.0\nend_s = 0.1\npitch = \"D3\"\n\
                    [controls]\nbow_force_n = 0.8\n";
        let score = parse_score(text, Path::new("t.toml")).unwrap();
        let whole = render(&score);
        assert_eq!(whole.audio.len(), 1_600);
        let mut out = AudioOnly(Vec::new(), 0);
        let info = render_to(&score, &mut out).unwrap();
        assert_eq!((info.total_samples, info.reset_events), (1_600, 0));
        assert_eq!(out.0, whole.audio);
        assert_eq!(out.1, 50); // 800 / 32 per note segment, twice
        // An error from the output stops the render at once.
        let long = parse_score(&text.replace("0.2\n", "1.0\n"), Path::new("t.toml")).unwrap();
        let mut out = AudioOnly(Vec::new(), 0);
        assert_eq!(render_to(&long, &mut out), Err(()));
        assert_eq!(out.0.len(), 2_016);
    }
}
