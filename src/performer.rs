//! The performer: notes and expression to bowing (docs/performer.md;
//! docs/physics.md §5.3 "changing the note", §5.5 gestures, §7.5 attacks).
//!
//! [`Performer::handle`] takes [`Event`]s; [`Performer::controls_at`] gives the
//! [`BowControls`](crate::controls::BowControls) targets at a time (the
//! [`crate::player::Player`] asks once per sub-block of at most 32 samples, at its last
//! sample, and the engine ramps to them), and
//! [`Performer::take_plucks`] the pizzicato plucks due. Real-time safe: fixed-size arrays,
//! no allocation. Every default is listed in `docs/performer.md`.

pub mod articulation;
mod config;
pub mod dynamics;
pub mod event;
pub mod harmonics;
mod levels;
pub mod mapping;
mod notes;
pub mod scala;
mod sustain;
mod targets;
pub mod temperament;
pub mod tuning;
pub mod vibrato;
pub mod voice;

pub use config::{ChannelMode, LiveControls, PerformerConfig};
pub use event::{Event, TimedEvent};
pub use levels::{LEVEL_SEMITONES, NoteLevels};
pub use sustain::CC_SUSTAIN;

use crate::controls::{MAX_STRINGS, Pluck};
use crate::string::StringSet;
use articulation::{Articulation, CC_ARTICULATION};
use harmonics::HarmonicMode;
use mapping::window_force_scale;
use temperament::{OpenStrings, Temperament};
use tuning::FingerTuning;
use vibrato::{Vibrato, VibratoState};
use voice::{Stroke, Voice};

/// Keyswitch key selecting bowed (arco) notes: C1.
pub const KEYSWITCH_ARCO: u8 = 24;
/// Keyswitch key selecting plucked (pizzicato) notes: C#1.
pub const KEYSWITCH_PIZZ: u8 = 25;
/// Controller selecting the articulation: value ≥ 64 pizzicato, < 64 arco.
pub const CC_PIZZ: u8 = 20;
/// MIDI channels.
const NUM_CHANNELS: usize = 16;
/// A note counts as at or above a string's open pitch within this many cents (rounding of
/// scores written in Hz).
pub const OPEN_TOLERANCE_CENTS: f64 = 1.0;

/// Controller state of one MIDI channel (values 0..=1, bend −1..=1).
#[derive(Debug, Clone, Copy, PartialEq)]
struct ChannelState {
    bend: f64,
    pressure: f64,
    /// CC1, 0.5 (factor 1) until one arrives.
    cc1: f64,
    /// CC2 or CC11, whichever came last; 1 until one arrives.
    breath: f64,
    /// CC74, 0.5 until one arrives.
    cc74: f64,
    /// CC2 and CC11 on their own (dynamics mode), `None` until one arrives.
    cc2: Option<f64>,
    cc11: Option<f64>,
    /// Sustain pedal (CC64 ≥ 64) down.
    sustain: bool,
}

impl Default for ChannelState {
    fn default() -> Self {
        Self {
            bend: 0.0,
            pressure: 0.0,
            cc1: 0.5,
            breath: 1.0,
            cc74: 0.5,
            cc2: None,
            cc11: None,
            sustain: false,
        }
    }
}

/// Fixed data of one string.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct StringInfo {
    /// The open pitch as tuned ([`Temperament::open_pitches`]), Hz.
    open_hz: f64,
    z0_kg_s: f64,
    /// The nominal open pitch (equal temperament, A4 = 440), Hz.
    nominal_hz: f64,
}

/// Smoothed expression of one string.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Smoothed {
    force_n: f64,
    speed_mps: f64,
    beta: f64,
}

/// The performer.
#[derive(Debug, Clone)]
pub struct Performer {
    config: PerformerConfig,
    num_strings: usize,
    strings: [StringInfo; MAX_STRINGS],
    voices: [Voice; MAX_STRINGS],
    smoothed: [Smoothed; MAX_STRINGS],
    channels: [ChannelState; NUM_CHANNELS],
    live: LiveControls,
    pizz: bool,
    /// The bowing articulation new notes take (keyswitches 26..=34, CC21).
    articulation: Articulation,
    plucks: [Option<Pluck>; MAX_STRINGS],
    sound_off: bool,
    last_t_s: f64,
    /// The finger correction (none until [`Self::set_finger_tuning`]).
    tuning: FingerTuning,
    /// The per-note level correction (none until [`Self::set_note_levels`]).
    levels: NoteLevels,
    /// Pitch (issue 15, docs/performer.md "Vibrato", "Tuning", "Harmonics"): the
    /// musical tuning, the vibrato settings and each string's vibrato, CC1 as a mod
    /// wheel (0 until one arrives), the harmonic mode, each string's touch (fraction of
    /// its sounding length from the finger) and the notes played (the vibrato's seed).
    pitch: PitchState,
}

/// The performer's pitch state (tuning, vibrato, harmonics).
#[derive(Debug, Clone, Copy)]
struct PitchState {
    temperament: Temperament,
    vibrato: Vibrato,
    vibratos: [VibratoState; MAX_STRINGS],
    mod_wheel: [f64; NUM_CHANNELS],
    harmonics: HarmonicMode,
    touches: [Option<f64>; MAX_STRINGS],
    notes: u64,
}

impl Default for PitchState {
    fn default() -> Self {
        Self {
            temperament: Temperament::default(),
            vibrato: Vibrato::default(),
            vibratos: [VibratoState::default(); MAX_STRINGS],
            mod_wheel: [0.0; NUM_CHANNELS],
            harmonics: HarmonicMode::Off,
            touches: [None; MAX_STRINGS],
            notes: 0,
        }
    }
}

impl Performer {
    /// A performer for `string_set` (at most [`MAX_STRINGS`] strings, lowest first).
    pub fn new(config: &PerformerConfig, string_set: &StringSet) -> Self {
        let num_strings = string_set.strings.len().min(MAX_STRINGS);
        let mut strings = [StringInfo::default(); MAX_STRINGS];
        for (s, p) in strings.iter_mut().zip(string_set.strings) {
            *s = StringInfo {
                open_hz: p.open_freq_hz,
                z0_kg_s: p.z0_kg_s(),
                nominal_hz: p.open_freq_hz,
            };
        }
        let mut p = Self {
            config: *config,
            num_strings,
            strings,
            voices: [Voice::default(); MAX_STRINGS],
            smoothed: [Smoothed::default(); MAX_STRINGS],
            channels: [ChannelState::default(); NUM_CHANNELS],
            live: LiveControls::default(),
            pizz: false,
            articulation: Articulation::Detache,
            plucks: [None; MAX_STRINGS],
            sound_off: false,
            last_t_s: 0.0,
            tuning: FingerTuning::none(),
            levels: NoteLevels::NONE,
            pitch: PitchState::default(),
        };
        p.reset();
        p
    }

    /// The configuration.
    pub fn config(&self) -> &PerformerConfig {
        &self.config
    }

    /// All notes off at once, controllers reset, articulation arco, clock at 0.
    pub fn reset(&mut self) {
        self.voices = [Voice::default(); MAX_STRINGS];
        self.channels = [ChannelState::default(); NUM_CHANNELS];
        self.pizz = false;
        self.articulation = Articulation::Detache;
        self.plucks = [None; MAX_STRINGS];
        self.sound_off = false;
        self.last_t_s = 0.0;
        let p = &mut self.pitch;
        (p.vibratos, p.mod_wheel, p.harmonics, p.touches, p.notes) = (
            [VibratoState::default(); MAX_STRINGS],
            [0.0; NUM_CHANNELS],
            HarmonicMode::Off,
            [None; MAX_STRINGS],
            0,
        );
        for i in 0..self.num_strings {
            self.smoothed[i] = self.expression_target(i);
        }
    }

    /// Set the musical tuning (A4, open strings, key table; docs/performer.md "Tuning"):
    /// the open strings retune at once, stopped notes from their next note. Never
    /// allocates.
    pub fn set_temperament(&mut self, temperament: &Temperament) {
        self.pitch.temperament = *temperament;
        let mut nominal = [0.0; MAX_STRINGS];
        for (n, s) in nominal.iter_mut().zip(&self.strings) {
            *n = s.nominal_hz;
        }
        let open = temperament.open_pitches(&nominal[..self.num_strings]);
        for (s, o) in self.strings[..self.num_strings].iter_mut().zip(open) {
            s.open_hz = o;
        }
    }

    /// The musical tuning in use.
    pub fn temperament(&self) -> &Temperament {
        &self.pitch.temperament
    }

    /// The tuned open pitch of string `i`, Hz (0 beyond the strings).
    pub fn open_pitch_hz(&self, i: usize) -> f64 {
        if i < self.num_strings {
            self.strings[i].open_hz
        } else {
            0.0
        }
    }

    /// Set the vibrato (live; docs/performer.md "Vibrato").
    pub fn set_vibrato(&mut self, vibrato: &Vibrato) {
        self.pitch.vibrato = *vibrato;
    }

    /// The vibrato settings in use.
    pub fn vibrato(&self) -> &Vibrato {
        &self.pitch.vibrato
    }

    /// Where string `i` is touched lightly (a harmonic), as a fraction of its sounding
    /// length from the far end; the player hands it to the engine each sub-block.
    pub fn touch(&self, i: usize) -> Option<f64> {
        self.pitch.touches.get(i).copied().flatten()
    }

    /// The harmonic mode the keyswitches 21–23 chose ([`harmonics`]).
    pub fn harmonic_mode(&self) -> HarmonicMode {
        self.pitch.harmonics
    }

    /// The pitch key `key` is played at (`None`: unmapped by a Scala mapping): the key
    /// table's, except that with the open strings not equal-tempered the key of an open
    /// string is that string's tuned open pitch (it is played open).
    fn note_hz(&self, key: u8) -> Option<f64> {
        let t = &self.pitch.temperament;
        if t.open_strings != OpenStrings::Equal
            && let Some(s) = self.strings[..self.num_strings]
                .iter()
                .find(|s| Temperament::nominal_key(s.nominal_hz) == i64::from(key))
        {
            return Some(s.open_hz);
        }
        t.key_hz(key)
    }

    /// Set the live controls (targets; smoothed over [`PerformerConfig::smoothing_s`]).
    pub fn set_live(&mut self, live: &LiveControls) {
        self.live = *live;
    }

    /// Set the finger correction: stopped notes are sent lowered by
    /// [`FingerTuning::offset_cents`] at their position (the player calibrates it).
    pub fn set_finger_tuning(&mut self, tuning: &FingerTuning) {
        self.tuning = *tuning;
    }

    /// The finger correction in use.
    pub fn finger_tuning(&self) -> &FingerTuning {
        &self.tuning
    }

    /// Set the per-note level correction ([`NoteLevels`]; the player computes it from its
    /// output stage so that every note sounds about equally loud).
    pub fn set_note_levels(&mut self, levels: &NoteLevels) {
        self.levels = *levels;
    }

    /// The per-note level correction ([`Self::set_note_levels`]).
    pub fn note_levels(&self) -> &NoteLevels {
        &self.levels
    }

    /// The sustained bow force and speed of string `i` at the base speed and β, key
    /// velocity ½, no controllers and no level correction (what the finger correction is
    /// calibrated at), N and m/s.
    pub fn mezzo_bowing(&self, i: usize) -> (f64, f64) {
        if i >= self.num_strings {
            return (0.0, 0.0);
        }
        let live = &self.live;
        let speed = finite_or(live.bow_speed_mps, 0.0).abs();
        let beta =
            finite_or(live.beta, 0.1).clamp(self.config.beta_range.0, self.config.beta_range.1);
        let force = finite_or(live.bow_force_n, 0.0).max(0.0)
            * window_force_scale(
                &self.config.friction_curve,
                speed,
                self.strings[i].z0_kg_s,
                beta,
            );
        (force.min(self.config.max_force_n), speed)
    }

    /// The live controls last set.
    pub fn live(&self) -> &LiveControls {
        &self.live
    }

    /// Whether pizzicato is selected.
    pub fn is_pizz(&self) -> bool {
        self.pizz
    }

    /// The bowing articulation new notes take.
    pub fn articulation(&self) -> Articulation {
        self.articulation
    }

    /// The key string `string` sounds (its newest held key), if any.
    pub fn string_key(&self, string: usize) -> Option<u8> {
        self.voices.get(string)?.current().map(|h| h.key)
    }

    /// Direction of the current or last stroke on `string`: +1 down-bow, −1 up-bow.
    pub fn bow_direction(&self, string: usize) -> f64 {
        self.voices[string].direction
    }

    /// Whether the bow is on `string` (bowing or still lifting).
    pub fn is_bowing(&self, string: usize) -> bool {
        matches!(
            self.voices[string].stroke,
            Stroke::Bowing { .. } | Stroke::Lifting { .. }
        )
    }

    /// The plucks due since the last call (one per string at most), taken.
    pub fn take_plucks(&mut self) -> [Option<Pluck>; MAX_STRINGS] {
        std::mem::replace(&mut self.plucks, [None; MAX_STRINGS])
    }

    /// True once after an "all sound off" (CC 120): the player silences the engine.
    pub fn take_sound_off(&mut self) -> bool {
        std::mem::replace(&mut self.sound_off, false)
    }

    /// Handle `event` at time `t_s` (s, non-decreasing across calls).
    pub fn handle(&mut self, event: &Event, t_s: f64) {
        match *event {
            Event::NoteOn {
                channel,
                key,
                velocity,
                note_id,
                string,
            } => self.note_on(channel, key, velocity, note_id, string, t_s),
            Event::NoteOff {
                channel,
                key,
                note_id,
            } => self.note_off(channel, key, note_id, t_s),
            Event::PitchBend { channel, value } => {
                self.channel_mut(channel).bend = finite_or(value, 0.0).clamp(-1.0, 1.0);
            }
            Event::NoteTuning {
                channel,
                key,
                note_id,
                semitones,
            } => {
                if let Some(v) = self.voice_of(channel, key, note_id) {
                    v.expression.tuning_semitones = finite_or(semitones, 0.0).clamp(-96.0, 96.0);
                }
            }
            Event::NotePressure {
                channel,
                key,
                note_id,
                value,
            } => {
                if let Some(v) = self.voice_of(channel, key, note_id) {
                    v.expression.pressure = finite_or(value, 0.0).clamp(0.0, 1.0);
                }
            }
            Event::NoteTimbre {
                channel,
                key,
                note_id,
                value,
            } => {
                if let Some(v) = self.voice_of(channel, key, note_id) {
                    v.expression.timbre = Some(finite_or(value, 0.5).clamp(0.0, 1.0));
                }
            }
            Event::ChannelPressure { channel, value } => {
                self.channel_mut(channel).pressure = finite_or(value, 0.0).clamp(0.0, 1.0);
            }
            Event::ControlChange { channel, cc, value } => {
                self.control_change(channel, cc, finite_or(value, 0.0).clamp(0.0, 1.0), t_s)
            }
        }
    }

    fn channel_mut(&mut self, channel: u8) -> &mut ChannelState {
        &mut self.channels[usize::from(channel) % NUM_CHANNELS]
    }

    fn control_change(&mut self, channel: u8, cc: u8, value: f64, t_s: f64) {
        match cc {
            1 => {
                self.channel_mut(channel).cc1 = value;
                self.pitch.mod_wheel[usize::from(channel) % NUM_CHANNELS] = value;
            }
            2 => {
                let c = self.channel_mut(channel);
                (c.breath, c.cc2) = (value, Some(value));
            }
            11 => {
                let c = self.channel_mut(channel);
                (c.breath, c.cc11) = (value, Some(value));
            }
            74 => self.channel_mut(channel).cc74 = value,
            CC_PIZZ => self.pizz = value >= 64.0 / 127.0 - 1e-9,
            CC_ARTICULATION => self.articulation = Articulation::from_cc(value),
            sustain::CC_SUSTAIN => self.set_pedal(channel, value >= 64.0 / 127.0 - 1e-9, t_s),
            // Reset all controllers (the pedal comes up).
            121 => {
                let c = self.channel_mut(channel);
                *c = ChannelState::default();
                self.pitch.mod_wheel[usize::from(channel) % NUM_CHANNELS] = 0.0;
                self.set_pedal(channel, false, t_s);
            }
            // All sound off: silence now.
            120 => {
                self.voices = [Voice::default(); MAX_STRINGS];
                self.plucks = [None; MAX_STRINGS];
                self.pitch.touches = [None; MAX_STRINGS];
                self.sound_off = true;
            }
            // All notes off: every note released (bows lift, strings ring), notes the
            // pedal holds included.
            123 => {
                for i in 0..self.num_strings {
                    self.voices[i].num_held = 0;
                    self.release(i, t_s);
                }
                self.end_pedal_holds(t_s);
            }
            _ => {}
        }
    }
}

/// Whether a note of `freq_hz` can be played on a string whose open pitch is `open_hz`: at
/// or above it, within [`OPEN_TOLERANCE_CENTS`] (rounding of scores written in Hz). The
/// performer gives a note the highest string it reaches.
pub fn reaches_open(open_hz: f64, freq_hz: f64) -> bool {
    freq_hz >= open_hz * (-OPEN_TOLERANCE_CENTS / 1200.0).exp2()
}

/// `x` if finite, else `default`.
fn finite_or(x: f64, default: f64) -> f64 {
    if x.is_finite() { x } else { default }
}

#[cfg(test)]
mod bowing_tests;
#[cfg(test)]
mod pitch_tests;
#[cfg(test)]
mod tests;
