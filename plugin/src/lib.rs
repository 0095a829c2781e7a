//! Rosin as a CLAP/VST3 instrument: MIDI notes and host parameters become
//! [`BowControls`] once per sub-block, and the core [`Engine`] renders them.
//!
//! This is the minimal plugin of issue 2: four parameters (see [`params`]), note on/off,
//! mono engine output copied to every output channel. The full parameter set, expression
//! input and host tests are issue 7.
//!
//! MIDI (defaults of DESIGN.md, "MIDI and expression"):
//! - note on: the note goes to the highest string whose open pitch is at or below it; that
//!   string is stopped at the note's pitch and bowed with the current force, speed and β.
//!   Notes below the lowest open string are ignored.
//! - note off (or choke) of the note a string is playing: the bow is lifted (force 0) and
//!   the string rings on.

use std::sync::Arc;

use nice_plug::prelude::*;
use rosin::controls::{BowControls, MAX_STRINGS};
use rosin::engine::{Engine, EngineConfig};
use rosin::string::{StringSet, string_set};

pub mod params;

use params::RosinParams;

/// Largest block the engine renders at once, samples: host blocks are split at note events
/// and at this size, and rendered into a stack scratch buffer (STYLE.md, "Fast loops").
pub const MAX_BLOCK_SIZE: usize = 64;

/// A note may be this far below a string's open pitch, in semitones, and still be played on
/// that string (at its open pitch): MIDI C2 is 65.406 Hz, the C string is tuned to 65.41 Hz.
const OPEN_PITCH_TOLERANCE_SEMITONES: f64 = 0.5;

/// The plugin instance.
pub struct Rosin {
    /// Host parameters, shared with the wrapper.
    params: Arc<RosinParams>,
    /// The engine, made in `activate` (where it allocates) and `None` before.
    engine: Option<Engine>,
    /// Sample rate the engine was prepared for, Hz (0 before the first `activate`).
    engine_rate_hz: f32,
    /// Which note each string plays.
    notes: NoteState,
}

impl Default for Rosin {
    fn default() -> Self {
        Self {
            params: Arc::new(RosinParams::default()),
            engine: None,
            engine_rate_hz: 0.0,
            notes: NoteState::new(string_set("cello").expect("built-in string set")),
        }
    }
}

/// Index of the string a note of `note_hz` is played on: the highest string of `set` whose
/// open pitch is at or below the note (within [`OPEN_PITCH_TOLERANCE_SEMITONES`]). `None`
/// if the note is below the lowest string.
pub fn string_for_note(set: &StringSet, note_hz: f64) -> Option<usize> {
    let tolerance = 2f64.powf(-OPEN_PITCH_TOLERANCE_SEMITONES / 12.0);
    set.strings
        .iter()
        .take(MAX_STRINGS)
        .rposition(|s| note_hz >= s.open_freq_hz * tolerance)
}

/// Note-to-string assignment and the per-string pitch targets.
#[derive(Debug, Clone)]
struct NoteState {
    /// The instrument's strings (cello for now).
    string_set: &'static StringSet,
    /// MIDI key each string is bowing, `None` while its bow is lifted. Indexed like
    /// `string_set.strings` (lowest first).
    held_key: [Option<u8>; MAX_STRINGS],
    /// Stopped pitch of each string, Hz (`0.0` = open). Kept after note off, so the string
    /// rings on at the pitch it was playing.
    pitch_hz: [f64; MAX_STRINGS],
}

impl NoteState {
    fn new(string_set: &'static StringSet) -> Self {
        Self {
            string_set,
            held_key: [None; MAX_STRINGS],
            pitch_hz: [0.0; MAX_STRINGS],
        }
    }

    /// Lift every bow and open every string.
    fn reset(&mut self) {
        self.held_key = [None; MAX_STRINGS];
        self.pitch_hz = [0.0; MAX_STRINGS];
    }

    /// Apply one note event; other events are ignored.
    fn handle_event<S>(&mut self, event: NoteEvent<S>) {
        match event {
            NoteEvent::NoteOn { key, .. } => {
                let Some(key) = key.number() else { return };
                let note_hz = f64::from(util::f32_midi_key_to_freq(f32::from(key)));
                if let Some(string_idx) = string_for_note(self.string_set, note_hz) {
                    let open_hz = self.string_set.strings[string_idx].open_freq_hz;
                    self.held_key[string_idx] = Some(key);
                    self.pitch_hz[string_idx] = note_hz.max(open_hz);
                }
            }
            NoteEvent::NoteOff { key, .. } | NoteEvent::Choke { key, .. } => {
                for held in &mut self.held_key {
                    // A wildcard key releases every string.
                    if held.is_some() && (key.is_wildcard() || *held == key.number()) {
                        *held = None;
                    }
                }
            }
            _ => (),
        }
    }

    /// The engine's control targets: held strings bowed with the given force, speed and β,
    /// the others with the bow lifted.
    fn controls(&self, bow_force_n: f64, bow_speed_mps: f64, beta: f64) -> BowControls {
        let mut controls = BowControls::default();
        for (string_idx, string) in controls.strings.iter_mut().enumerate() {
            string.pitch_hz = self.pitch_hz[string_idx];
            string.bow_force_n = if self.held_key[string_idx].is_some() {
                bow_force_n
            } else {
                0.0
            };
            string.bow_speed_mps = bow_speed_mps;
            string.beta = beta;
        }
        controls
    }
}

impl Plugin for Rosin {
    const NAME: &'static str = "Rosin";
    const VENDOR: &'static str = "The Rosin developers";
    const URL: &'static str = "";
    const EMAIL: &'static str = "";
    const VERSION: &'static str = env!("CARGO_PKG_VERSION");

    const AUDIO_IO_LAYOUTS: &'static [AudioIOLayout] = &[
        AudioIOLayout {
            main_input_channels: None,
            main_output_channels: NonZeroU32::new(2),
            ..AudioIOLayout::const_default()
        },
        AudioIOLayout {
            main_input_channels: None,
            main_output_channels: NonZeroU32::new(1),
            ..AudioIOLayout::const_default()
        },
    ];

    const MIDI_INPUT: MidiConfig = MidiConfig::Basic;

    type Editor = ();
    type SysExMessage = ();
    type BackgroundTask = ();

    fn params(&self) -> Arc<dyn Params> {
        self.params.clone()
    }

    fn activate(
        &mut self,
        _audio_io_layout: &AudioIOLayout,
        buffer_config: &BufferConfig,
        context: &mut impl ActivateContext<Self>,
    ) -> bool {
        // The host may activate several times in a row: prepare only for a new rate.
        if self.engine.is_none() || self.engine_rate_hz != buffer_config.sample_rate {
            let mut config = EngineConfig::new(f64::from(buffer_config.sample_rate));
            config.max_block = MAX_BLOCK_SIZE;
            // Allocates: every delay line, filter and scratch buffer of the engine.
            self.engine = Some(Engine::new(&config));
            self.engine_rate_hz = buffer_config.sample_rate;
        }
        if let Some(engine) = &self.engine {
            context.set_latency_samples(engine.latency_samples() as u32);
        }
        true
    }

    fn reset(&mut self) {
        self.notes.reset();
        if let Some(engine) = &mut self.engine {
            engine.reset();
        }
    }

    fn process(
        &mut self,
        buffer: &mut Buffer,
        _aux: &mut AuxiliaryBuffers,
        context: &mut impl ProcessContext<Self>,
    ) -> ProcessStatus {
        let Self {
            params,
            engine,
            notes,
            ..
        } = self;
        let Some(engine) = engine.as_mut() else {
            for channel in buffer.as_slice() {
                channel.fill(0.0);
            }
            return ProcessStatus::Normal;
        };

        let num_samples = buffer.samples();
        let mut next_event = context.next_event();
        let mut block_start = 0;
        while block_start < num_samples {
            // Events at or before the block start take effect now; the block ends at the next.
            while let Some(event) = next_event {
                if event.timing() as usize > block_start {
                    break;
                }
                notes.handle_event(event);
                next_event = context.next_event();
            }
            let next_event_at = next_event.map_or(num_samples, |e| e.timing() as usize);
            let block_end = num_samples
                .min(block_start + MAX_BLOCK_SIZE)
                .min(next_event_at.max(block_start + 1));

            let controls = notes.controls(
                f64::from(params.bow_force_n.value()),
                f64::from(params.bow_speed_mps.value()),
                f64::from(params.beta.value()),
            );
            let mut scratch = [0.0f32; MAX_BLOCK_SIZE];
            let mono = &mut scratch[..block_end - block_start];
            engine.process(&controls, mono);
            // The engine guarantees finite output; never pass anything else to the host.
            if !mono.iter().all(|s| s.is_finite()) {
                mono.fill(0.0);
                engine.reset();
            }
            for sample in mono.iter_mut() {
                *sample *= util::db_to_gain_fast(params.gain_db.smoothed.next());
            }
            for channel in buffer.as_slice().iter_mut() {
                channel[block_start..block_end].copy_from_slice(mono);
            }
            block_start = block_end;
        }
        // Events timed at or past the end of the buffer (hosts should not send these).
        while let Some(event) = next_event {
            notes.handle_event(event);
            next_event = context.next_event();
        }

        // Unbowed strings ring (and sound sympathetically) for tens of seconds.
        ProcessStatus::KeepAlive
    }
}

impl ClapPlugin for Rosin {
    const CLAP_ID: &'static str = "org.rosin.rosin";
    const CLAP_DESCRIPTION: Option<&'static str> =
        Some("A physically modelled bowed string: waveguide string, modal body, bow friction");
    const CLAP_MANUAL_URL: Option<&'static str> = None;
    const CLAP_SUPPORT_URL: Option<&'static str> = None;
    const CLAP_FEATURES: &'static [ClapFeature] = &[
        ClapFeature::Instrument,
        ClapFeature::Synthesizer,
        ClapFeature::Stereo,
        ClapFeature::Mono,
    ];
}

impl Vst3Plugin for Rosin {
    /// Never change: hosts identify the plugin (and saved projects) by it.
    const VST3_CLASS_ID: [u8; 16] = *b"RosinBowedString";
    const VST3_SUBCATEGORIES: &'static [Vst3SubCategory] = &[
        Vst3SubCategory::Instrument,
        Vst3SubCategory::Synth,
        Vst3SubCategory::Stereo,
    ];
}

nice_export_clap!(Rosin);
nice_export_vst3!(Rosin);

#[cfg(test)]
mod tests {
    use super::*;

    fn cello() -> &'static StringSet {
        string_set("cello").unwrap()
    }

    fn key_hz(key: u8) -> f64 {
        f64::from(util::f32_midi_key_to_freq(f32::from(key)))
    }

    mod string_for_note {
        use super::*;

        #[test]
        fn open_strings_go_to_their_own_string() {
            // C2, G2, D3, A3.
            for (key, want) in [(36, 0), (43, 1), (50, 2), (57, 3)] {
                assert_eq!(
                    string_for_note(cello(), key_hz(key)),
                    Some(want),
                    "key {key}"
                );
            }
        }

        #[test]
        fn stopped_notes_go_to_the_highest_string_below() {
            for (key, want) in [(42, 0), (44, 1), (49, 1), (56, 2), (81, 3)] {
                assert_eq!(
                    string_for_note(cello(), key_hz(key)),
                    Some(want),
                    "key {key}"
                );
            }
        }

        #[test]
        fn notes_below_the_lowest_string_are_unplayable() {
            assert_eq!(string_for_note(cello(), key_hz(35)), None);
        }
    }

    mod note_state {
        use super::*;
        use nice_plug::midi::{Channel, Key, VoiceID};

        fn on(key: u8) -> NoteEvent<()> {
            NoteEvent::NoteOn {
                timing: 0,
                voice_id: VoiceID::Wildcard,
                channel: Channel::Number(0),
                key: Key::Number(key),
                velocity: 0.8,
            }
        }

        fn off(key: u8) -> NoteEvent<()> {
            NoteEvent::NoteOff {
                timing: 0,
                voice_id: VoiceID::Wildcard,
                channel: Channel::Number(0),
                key: Key::Number(key),
                velocity: 0.0,
            }
        }

        #[test]
        fn note_on_bows_one_string_at_the_note_pitch() {
            let mut notes = NoteState::new(cello());
            notes.handle_event(on(53)); // F3 on the D string.
            let c = notes.controls(0.8, 0.15, 0.1);
            assert_eq!(c.strings[2].bow_force_n, 0.8);
            assert_eq!(c.strings[2].bow_speed_mps, 0.15);
            assert_eq!(c.strings[2].beta, 0.1);
            assert!((c.strings[2].pitch_hz - key_hz(53)).abs() < 1e-9);
            for idx in [0, 1, 3] {
                assert_eq!(c.strings[idx].bow_force_n, 0.0);
            }
        }

        #[test]
        fn open_pitch_is_never_undershot() {
            let mut notes = NoteState::new(cello());
            notes.handle_event(on(36));
            let c = notes.controls(0.8, 0.15, 0.1);
            assert!(c.strings[0].pitch_hz >= cello().strings[0].open_freq_hz);
        }

        #[test]
        fn note_off_lifts_only_its_own_note() {
            let mut notes = NoteState::new(cello());
            notes.handle_event(on(53));
            notes.handle_event(on(55)); // G3 takes over the D string.
            notes.handle_event(off(53));
            assert_eq!(notes.controls(0.8, 0.15, 0.1).strings[2].bow_force_n, 0.8);
            notes.handle_event(off(55));
            let c = notes.controls(0.8, 0.15, 0.1);
            assert_eq!(c.strings[2].bow_force_n, 0.0);
            // The finger stays: the string rings on at the last pitch.
            assert!((c.strings[2].pitch_hz - key_hz(55)).abs() < 1e-9);
        }

        #[test]
        fn double_stops_bow_two_strings() {
            let mut notes = NoteState::new(cello());
            notes.handle_event(on(50));
            notes.handle_event(on(57));
            let c = notes.controls(1.0, 0.2, 0.12);
            assert_eq!(c.strings[2].bow_force_n, 1.0);
            assert_eq!(c.strings[3].bow_force_n, 1.0);
        }
    }

    #[test]
    fn plugin_exposes_the_params() {
        let plugin = Rosin::default();
        let ids: Vec<String> = plugin
            .params()
            .param_map()
            .into_iter()
            .map(|(id, _, _)| id)
            .collect();
        assert_eq!(ids, ["bow_force", "bow_speed", "beta", "gain"]);
    }
}
