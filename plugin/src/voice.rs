//! The one adapter between the plugin and the core: [`Voice`] has the shape of
//! `rosin::player::Player` (`new(&config)`, `set_live`, `process(events, left, right)`,
//! `reset`, `latency_samples`), so swapping in `Player` when it lands is a change of this
//! file only: `VoiceConfig` → `PlayerConfig`, `LiveControls` → `rosin::player::LiveControls`.
//!
//! Until then it is the core [`Engine`] (bridge force), the core [`OutputStage`], a
//! per-sample smoothed output gain and the stand-in [`NotePerformer`].

use rosin::engine::{Engine, EngineConfig};
use rosin::output::{OutputConfig, OutputStage};
use rosin::performer::TimedEvent;

use crate::notes::{Mapping, NotePerformer};

/// Largest sub-block the voice renders at once, samples (the `Player` contract: events
/// split blocks, and so does this size). Stack scratch buffers have this length.
pub const MAX_SUB_BLOCK: usize = 32;

/// Output-gain smoothing time constant, s.
const GAIN_SMOOTHING_S: f64 = 0.02;

/// Everything fixed when a voice is built (the `PlayerConfig` of the agreed interface).
#[derive(Debug, Clone, PartialEq)]
pub struct VoiceConfig {
    /// Strings, body, friction, torsion, stiffness, rates.
    pub engine: EngineConfig,
    /// MIDI / expression mapping (`PerformerConfig` in the `Player`).
    pub mapping: Mapping,
    /// Output mode (gain comes from [`LiveControls`]).
    pub output: OutputConfig,
}

/// Host/live parameters, set once per block (targets; smoothed inside).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveControls {
    /// Base bow force that velocity, CC1 and pressure scale, N.
    pub bow_force_n: f64,
    /// Base bow speed that CC2/CC11 scale, m/s.
    pub bow_speed_mps: f64,
    /// Base bow position β; CC74 / timbre move around it.
    pub beta: f64,
    /// Unbowed strings ring (true) or are damped (false).
    pub sympathetic: bool,
    /// 0..1: how fast a released stopped note is damped.
    pub finger_damping: f64,
    /// Output gain, dB.
    pub gain_db: f64,
}

impl Default for LiveControls {
    fn default() -> Self {
        Self {
            bow_force_n: 0.8,
            bow_speed_mps: 0.15,
            beta: 0.1,
            sympathetic: true,
            finger_damping: 0.5,
            gain_db: 0.0,
        }
    }
}

/// The engine with its performer and output stage.
pub struct Voice {
    engine: Engine,
    output: OutputStage,
    performer: NotePerformer,
    live: LiveControls,
    /// Smoothed linear output gain and its per-sample one-pole coefficient.
    gain: f64,
    gain_coeff: f64,
}

impl Voice {
    /// Build a voice. Allocates: the engine's delay lines, filters and scratch.
    pub fn new(config: &VoiceConfig) -> Self {
        let mut engine_config = config.engine.clone();
        engine_config.max_block = engine_config.max_block.max(MAX_SUB_BLOCK);
        let rate = engine_config.output_rate_hz;
        let live = LiveControls::default();
        Self {
            engine: Engine::new(&engine_config),
            output: OutputStage::new(&config.output, rate, MAX_SUB_BLOCK),
            performer: NotePerformer::new(engine_config.string_set, config.mapping),
            gain: db_to_gain(live.gain_db),
            gain_coeff: (-1.0 / (GAIN_SMOOTHING_S * rate)).exp(),
            live,
        }
    }

    /// Set the live controls for the following `process` calls.
    pub fn set_live(&mut self, live: &LiveControls) {
        self.live = *live;
    }

    /// The live controls last set.
    pub fn live(&self) -> LiveControls {
        self.live
    }

    /// Render `left`/`right` (same length) with `events` (sorted by `sample`, each `<
    /// left.len()`), splitting at events and at [`MAX_SUB_BLOCK`]. Never allocates; the
    /// output is always finite.
    pub fn process(&mut self, events: &[TimedEvent], left: &mut [f32], right: &mut [f32]) {
        debug_assert_eq!(left.len(), right.len());
        let len = left.len().min(right.len());
        let mut event_idx = 0;
        let mut start = 0;
        while start < len {
            while let Some(e) = events.get(event_idx).filter(|e| e.sample <= start) {
                if let Some((string, pluck)) = self.performer.handle(&e.event) {
                    self.engine.pluck(string, pluck);
                }
                event_idx += 1;
            }
            let next_event = events.get(event_idx).map_or(len, |e| e.sample.min(len));
            let end = len
                .min(start + MAX_SUB_BLOCK)
                .min(next_event.max(start + 1));
            let controls = self.performer.controls(&self.live);
            let mut force_n = [0.0f64; MAX_SUB_BLOCK];
            let force_n = &mut force_n[..end - start];
            self.engine.process_force(&controls, force_n);
            let (l, r) = (&mut left[start..end], &mut right[start..end]);
            self.output.process(force_n, l, r);
            let target = db_to_gain(self.live.gain_db);
            for (l, r) in l.iter_mut().zip(r.iter_mut()) {
                self.gain = target + (self.gain - target) * self.gain_coeff;
                *l *= self.gain as f32;
                *r *= self.gain as f32;
            }
            // The engine guarantees finite output; never hand anything else on.
            if !l.iter().chain(r.iter()).all(|s| s.is_finite()) {
                l.fill(0.0);
                r.fill(0.0);
                self.engine.reset();
            }
            start = end;
        }
        // Events at or past the end (hosts should not send these) still take effect.
        for e in &events[event_idx..] {
            if let Some((string, pluck)) = self.performer.handle(&e.event) {
                self.engine.pluck(string, pluck);
            }
        }
    }

    /// All notes off, silence.
    pub fn reset(&mut self) {
        self.performer.reset();
        self.engine.reset();
        self.output.reset();
        self.gain = db_to_gain(self.live.gain_db);
    }

    /// Output latency, samples.
    pub fn latency_samples(&self) -> usize {
        self.engine.latency_samples()
    }

    /// The engine (tests, probes).
    pub fn engine(&self) -> &Engine {
        &self.engine
    }
}

fn db_to_gain(db: f64) -> f64 {
    10f64.powf(db.clamp(-120.0, 40.0) / 20.0)
}
