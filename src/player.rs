//! The player: performer + engine + output stage behind one call per host block
//! (DESIGN.md data flow: MIDI / expression → Performer → Controls → Instrument → Output).
//!
//! What the plugin, `rosin play` and a MIDI render call. A block is split into sub-blocks
//! of at most [`SUB_BLOCK`] samples, and at every event time, so notes start on their
//! sample; the performer's targets are evaluated at each sub-block's last sample and the
//! engine ramps to them. `process` never allocates.

use crate::controls::MAX_STRINGS;
use crate::engine::{Engine, EngineConfig, Probe};
use crate::output::{Convolver, OutputConfig, OutputStage};
use crate::performer::tuning::{CalibrationBowing, FingerTuning, calibrate};
use crate::performer::{Performer, PerformerConfig, TimedEvent};

pub use crate::performer::LiveControls;

/// Longest sub-block the player hands the engine, samples (control rate ≥ 1.4 kHz at
/// 44.1 kHz).
pub const SUB_BLOCK: usize = 32;

/// Everything fixed at prepare time.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayerConfig {
    /// The engine: strings, body, friction, torsion, rates.
    pub engine: EngineConfig,
    /// MIDI / expression mapping choices.
    pub performer: PerformerConfig,
    /// Output mode, gain, body radiation.
    pub output: OutputConfig,
}

impl PlayerConfig {
    /// Musician defaults at `output_rate_hz`: the cello strings on the generic cello body,
    /// friction curve FC-H, stiffness on, finger-stopped damping on, torsion on, default
    /// mappings and output.
    pub fn new(output_rate_hz: f64) -> Self {
        Self {
            // Torsion on: the torsional waves absorb the ringing of the bow–bridge segment
            // that otherwise breaks Helmholtz motion into multiple slips ([S0]/[S1],
            // PHYSICS.md §1.2, §3.1; measured in `tests/performer.rs`). Costs the 192 kHz
            // internal rate (§5.4).
            engine: EngineConfig {
                finger_stopped: true,
                torsion: true,
                ..EngineConfig::new(output_rate_hz)
            },
            performer: PerformerConfig::default(),
            output: OutputConfig::radiated(
                crate::body::body_preset("cello")
                    .expect("built-in body")
                    .modes,
            ),
        }
    }
}

/// The player.
#[derive(Debug)]
pub struct Player {
    performer: Performer,
    engine: Engine,
    output: OutputStage,
    live: LiveControls,
    /// The configured output gain ([`OutputConfig::gain_db`]), dB.
    base_gain_db: f64,
    /// Output samples played since `new` / `reset`.
    clock: u64,
    rate_hz: f64,
}

impl Player {
    /// Prepare a player with the default live controls. Allocates everything `process`
    /// needs, and calibrates the finger correction (`performer::tuning`) at the default
    /// bowing.
    pub fn new(config: &PlayerConfig) -> Self {
        Self::with_live(config, &LiveControls::default())
    }

    /// As [`Self::new`], starting from (and calibrating the finger correction at) `live`.
    /// [ENG] The calibration costs a few short engine runs (see `docs/performer.md`).
    /// [ENG] The calibration is 12 engine runs of 0.15 s (4 strings × open, +5, +10
    /// semitones) at the engine's internal rate: about 0.85 s on top of the engine's 0.1 s
    /// in the test profile (opt-level 3, shared 2-core machine, torsion at 192 kHz). A
    /// player rebuilt with the same strings, engine options and bowing can reuse the
    /// tuning with [`Self::with_tuning`].
    pub fn with_live(config: &PlayerConfig, live: &LiveControls) -> Self {
        Self::build(config, live, None)
    }

    /// As [`Self::with_live`] with a finger correction measured before
    /// ([`Self::finger_tuning`] of a player with the same engine configuration and
    /// bowing): no calibration runs.
    pub fn with_tuning(config: &PlayerConfig, live: &LiveControls, tuning: &FingerTuning) -> Self {
        Self::build(config, live, Some(tuning))
    }

    fn build(config: &PlayerConfig, live: &LiveControls, tuning: Option<&FingerTuning>) -> Self {
        let rate_hz = config.engine.output_rate_hz;
        let mut engine = Engine::new(&config.engine);
        // The attack force is placed in the Schelleng window of the engine's friction curve.
        let performer_config = PerformerConfig {
            friction_curve: config.engine.friction.curve,
            ..config.performer
        };
        let mut performer = Performer::new(&performer_config, config.engine.string_set);
        performer.set_live(live);
        // The player listens, as a cellist does: the finger correction at the bowing it
        // starts with (`performer::tuning`).
        let tuning = match tuning {
            Some(t) => *t,
            None => calibrate(&mut engine, &default_bowing(&performer)),
        };
        performer.set_finger_tuning(&tuning);
        let output = OutputStage::new(&config.output, rate_hz, SUB_BLOCK);
        let live = *live;
        let mut output = output;
        output.set_gain_db(config.output.gain_db + live.gain_db);
        Self {
            performer,
            engine,
            output,
            live,
            base_gain_db: config.output.gain_db,
            clock: 0,
            rate_hz,
        }
    }

    /// Set the live (host) controls; they are smoothed inside.
    pub fn set_live(&mut self, live: &LiveControls) {
        self.live = *live;
        self.performer.set_live(live);
        // The live gain adds to the configured one.
        self.output.set_gain_db(self.base_gain_db + live.gain_db);
    }

    /// Render `left.len()` samples (left and right the same length) with `events` (sorted
    /// by `sample`, each `< left.len()`; later ones are taken at the end of the block).
    /// Never allocates.
    pub fn process(&mut self, events: &[TimedEvent], left: &mut [f32], right: &mut [f32]) {
        self.process_inner(events, left, right, None);
    }

    /// As [`Self::process`], also filling `probes` (same length as `left`).
    pub fn process_with_probes(
        &mut self,
        events: &[TimedEvent],
        left: &mut [f32],
        right: &mut [f32],
        probes: &mut [Probe],
    ) {
        self.process_inner(events, left, right, Some(probes));
    }

    fn process_inner(
        &mut self,
        events: &[TimedEvent],
        left: &mut [f32],
        right: &mut [f32],
        mut probes: Option<&mut [Probe]>,
    ) {
        let n = left.len().min(right.len());
        if let Some(p) = probes.as_deref() {
            debug_assert_eq!(p.len(), n);
        }
        let mut force = [0.0f64; SUB_BLOCK];
        let mut pos = 0;
        let mut ev = 0;
        while pos < n {
            while ev < events.len() && events[ev].sample <= pos {
                let t = self.time_s(pos);
                self.performer.handle(&events[ev].event, t);
                ev += 1;
            }
            if self.performer.take_sound_off() {
                self.engine.reset();
                self.output.reset();
            }
            for (i, pluck) in self
                .performer
                .take_plucks()
                .iter()
                .enumerate()
                .take(MAX_STRINGS)
            {
                if let Some(pl) = pluck {
                    self.engine.pluck(i, *pl);
                }
            }
            let next = events.get(ev).map_or(n, |e| e.sample.min(n));
            let end = (pos + SUB_BLOCK).min(next).min(n).max(pos + 1);
            let len = end - pos;
            // Targets at the sub-block's last sample; the engine ramps to them.
            let controls = self.performer.controls_at(self.time_s(end - 1));
            match probes.as_deref_mut() {
                Some(p) => self.engine.process_force_with_probes(
                    &controls,
                    &mut force[..len],
                    &mut p[pos..end],
                ),
                None => self.engine.process_force(&controls, &mut force[..len]),
            }
            self.output
                .process(&force[..len], &mut left[pos..end], &mut right[pos..end]);
            pos = end;
        }
        // Events at or past the block's end (out of contract): taken now.
        for e in &events[ev..] {
            let t = self.time_s(n);
            self.performer.handle(&e.event, t);
        }
        self.clock += n as u64;
    }

    /// Time of block sample `idx`, s.
    fn time_s(&self, idx: usize) -> f64 {
        (self.clock + idx as u64) as f64 / self.rate_hz
    }

    /// All notes off, silence, clock back to zero.
    pub fn reset(&mut self) {
        self.performer.reset();
        self.performer.set_live(&self.live);
        self.engine.reset();
        self.output.reset();
        self.clock = 0;
    }

    /// Output latency, samples (the engine's decimation filter; the output stage adds
    /// none yet).
    pub fn latency_samples(&self) -> usize {
        self.engine.latency_samples()
    }

    /// Hand in a user impulse response (built off the audio thread with
    /// [`crate::output::Convolver::new`]; `None` returns to the built-in response); returns
    /// the previous one for the caller to drop off the audio thread. Never allocates.
    pub fn set_impulse_response(&mut self, ir: Option<Convolver>) -> Option<Convolver> {
        self.output.set_impulse_response(ir)
    }

    /// The engine.
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// The finger correction in use (measured at `new` / `with_live`).
    pub fn finger_tuning(&self) -> &FingerTuning {
        self.performer.finger_tuning()
    }

    /// The performer.
    pub fn performer(&self) -> &Performer {
        &self.performer
    }
}

/// The bowing the performer gives a note at key velocity 0.5 with no controllers.
fn default_bowing(performer: &Performer) -> CalibrationBowing {
    let live = performer.live();
    let mut force_n = [0.0; MAX_STRINGS];
    for (i, f) in force_n.iter_mut().enumerate() {
        *f = (live.bow_force_n * performer.force_scale(i)).min(performer.config().max_force_n);
    }
    CalibrationBowing {
        force_n,
        speed_mps: live.bow_speed_mps,
        beta: live.beta,
    }
}

impl crate::render::PerformanceSink for Player {
    fn process(&mut self, events: &[TimedEvent], left: &mut [f32], right: &mut [f32]) {
        Player::process(self, events, left, right);
    }

    fn process_with_probes(
        &mut self,
        events: &[TimedEvent],
        left: &mut [f32],
        right: &mut [f32],
        probes: &mut [Probe],
    ) {
        Player::process_with_probes(self, events, left, right, probes);
    }

    fn latency_samples(&self) -> usize {
        Player::latency_samples(self)
    }
}
