//! A small stand-in performer: performance [`Event`]s → per-string [`BowControls`] and
//! plucks (DESIGN.md "MIDI and expression"). It is replaced by `rosin::performer::Performer`
//! (inside `rosin::player::Player`) when that lands; until then it implements the README's
//! controls: note → string choice, velocity curve, legato finger moves, keyswitches 24/25
//! and CC20 for arco/pizzicato, CC1 / pressure → force, CC2/CC11 → speed, CC74 / timbre →
//! β, pitch bend and per-note tuning, MPE member channels.

use rosin::controls::{BowControls, MAX_STRINGS, Pluck};
use rosin::performer::Event;
use rosin::string::StringSet;

use crate::events::CC_ALL_NOTES_OFF;
use crate::params::VelocityCurve;
use crate::voice::LiveControls;

/// A note may be this far below a string's open pitch, in semitones, and still be played on
/// that string (at its open pitch): MIDI C2 is 65.406 Hz, the C string is tuned to 65.41 Hz.
const OPEN_PITCH_TOLERANCE_SEMITONES: f64 = 0.5;
/// Keyswitch to arco (bowed), MIDI key (C0).
pub const KEYSWITCH_ARCO: u8 = 24;
/// Keyswitch to pizzicato, MIDI key (C♯0).
pub const KEYSWITCH_PIZZ: u8 = 25;
/// CC20 ≥ 0.5 (64 of 127) plays pizzicato.
pub const CC_PIZZ: u8 = 20;
/// Pitch-bend range of MPE member channels, semitones (the MPE specification's default).
pub const MPE_MEMBER_BEND_ST: f64 = 48.0;
/// Damping of an unbowed string with sympathetic strings off, 1/s (amplitude decay rate:
/// −60 dB in 0.14 s).
pub const SYMPATHETIC_OFF_DAMPING_PER_S: f64 = 50.0;
/// Damping of a released stopped string at finger damping 1, 1/s (−60 dB in 0.17 s).
pub const MAX_FINGER_DAMPING_PER_S: f64 = 40.0;
/// Pizzicato impulse at velocity 1, N·s, and pulse duration, s.
const PIZZ_IMPULSE_NS: f64 = 2e-3;
const PIZZ_DURATION_S: f64 = 3e-3;

/// The mapping choices (the MIDI part of the plugin's parameters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mapping {
    /// Pitch-bend range of channel bends, semitones.
    pub bend_range_st: f64,
    /// MPE: member channels (2–16, i.e. 1..=15 here) bend by ±[`MPE_MEMBER_BEND_ST`].
    pub mpe: bool,
    /// Velocity → force.
    pub velocity_curve: VelocityCurve,
    /// CC1 and pressure scale the force.
    pub cc_force: bool,
    /// CC2 / CC11 scale the speed.
    pub cc_speed: bool,
    /// CC74 / note timbre move β.
    pub cc_beta: bool,
}

impl Default for Mapping {
    fn default() -> Self {
        Self {
            bend_range_st: 2.0,
            mpe: false,
            velocity_curve: VelocityCurve::Linear,
            cc_force: true,
            cc_speed: true,
            cc_beta: true,
        }
    }
}

/// Index of the string a note of `note_hz` is played on: the highest string of `set` whose
/// open pitch is at or below the note (within [`OPEN_PITCH_TOLERANCE_SEMITONES`]) and that
/// `free` allows, else the highest suitable one. `None` if the note is below the lowest.
pub fn string_for_note(
    set: &StringSet,
    note_hz: f64,
    free: impl Fn(usize) -> bool,
) -> Option<usize> {
    let tolerance = 2f64.powf(-OPEN_PITCH_TOLERANCE_SEMITONES / 12.0);
    let fits = |idx: usize| note_hz >= set.strings[idx].open_freq_hz * tolerance;
    let count = set.strings.len().min(MAX_STRINGS);
    let highest = (0..count).rev().find(|&idx| fits(idx))?;
    Some(
        (0..=highest)
            .rev()
            .find(|&idx| free(idx))
            .unwrap_or(highest),
    )
}

/// What one string is doing.
#[derive(Debug, Clone, Copy, Default)]
struct StringNote {
    /// Channel, key and host note id of the note it bows; `None` = bow lifted.
    held: Option<(u8, u8, Option<i32>)>,
    /// Key it is (or was last) stopped at, for tuning and bend; `None` = open.
    key: Option<u8>,
    /// Channel of the last note.
    channel: u8,
    /// Velocity force scale of the current note.
    velocity_scale: f64,
    /// Per-note tuning, semitones; per-note pressure and timbre, 0..1.
    tuning_st: f64,
    pressure: f64,
    timbre: Option<f64>,
}

/// Per-channel controller state.
#[derive(Debug, Clone, Copy)]
struct ChannelState {
    bend: f64,
    force_scale: f64,
    speed_scale: f64,
    timbre: Option<f64>,
    pressure: f64,
}

impl Default for ChannelState {
    fn default() -> Self {
        Self {
            bend: 0.0,
            force_scale: 1.0,
            speed_scale: 1.0,
            timbre: None,
            pressure: 0.0,
        }
    }
}

/// The stand-in performer.
#[derive(Debug, Clone)]
pub struct NotePerformer {
    string_set: &'static StringSet,
    mapping: Mapping,
    strings: [StringNote; MAX_STRINGS],
    channels: [ChannelState; 16],
    pizzicato_keyswitch: bool,
    pizzicato_cc: bool,
}

/// A pluck the voice must deliver now.
pub type PluckRequest = (usize, Pluck);

impl NotePerformer {
    pub fn new(string_set: &'static StringSet, mapping: Mapping) -> Self {
        Self {
            string_set,
            mapping,
            strings: [StringNote::default(); MAX_STRINGS],
            channels: [ChannelState::default(); 16],
            pizzicato_keyswitch: false,
            pizzicato_cc: false,
        }
    }

    /// All notes off, controllers to their defaults, arco.
    pub fn reset(&mut self) {
        *self = Self::new(self.string_set, self.mapping);
    }

    fn pizzicato(&self) -> bool {
        self.pizzicato_keyswitch || self.pizzicato_cc
    }

    fn matches(held: (u8, u8, Option<i32>), channel: u8, key: u8, note_id: Option<i32>) -> bool {
        match (held.2, note_id) {
            (Some(a), Some(b)) => a == b,
            _ => held.0 == channel && held.1 == key,
        }
    }

    /// Apply one event; returns a pluck to deliver at the event's time, if any.
    pub fn handle(&mut self, event: &Event) -> Option<PluckRequest> {
        match *event {
            Event::NoteOn {
                channel,
                key,
                velocity,
                note_id,
                string,
            } => {
                if key == KEYSWITCH_ARCO || key == KEYSWITCH_PIZZ {
                    self.pizzicato_keyswitch = key == KEYSWITCH_PIZZ;
                    return None;
                }
                let note_hz = key_hz(key);
                let idx = match string {
                    Some(s) if usize::from(s) < self.string_set.strings.len().min(MAX_STRINGS) => {
                        usize::from(s)
                    }
                    _ => string_for_note(self.string_set, note_hz, |idx| {
                        self.strings[idx].held.is_none()
                    })?,
                };
                let open_key_hz = self.string_set.strings[idx].open_freq_hz;
                let pizzicato = self.pizzicato();
                let s = &mut self.strings[idx];
                s.key = (note_hz > open_key_hz * 1.0001).then_some(key);
                s.channel = channel;
                s.tuning_st = 0.0;
                s.pressure = 0.0;
                s.timbre = None;
                s.velocity_scale = self.mapping.velocity_curve.scale(velocity);
                if pizzicato {
                    s.held = None;
                    let pluck = Pluck {
                        position_beta: 0.2,
                        impulse_ns: PIZZ_IMPULSE_NS * velocity.clamp(0.0, 1.0),
                        duration_s: PIZZ_DURATION_S,
                    };
                    return Some((idx, pluck));
                }
                // Legato (the string was bowing): the finger moves, the bow stays on.
                s.held = Some((channel, key, note_id));
            }
            Event::NoteOff {
                channel,
                key,
                note_id,
            } => {
                for s in &mut self.strings {
                    if s.held
                        .is_some_and(|h| Self::matches(h, channel, key, note_id))
                    {
                        s.held = None;
                    }
                }
            }
            Event::ControlChange { channel, cc, value } => {
                let ch = &mut self.channels[usize::from(channel.min(15))];
                match cc {
                    1 => ch.force_scale = 2.0 * value,
                    2 | 11 => ch.speed_scale = 2.0 * value,
                    74 => ch.timbre = Some(value),
                    CC_PIZZ => self.pizzicato_cc = value >= 0.5,
                    CC_ALL_NOTES_OFF | 120 => {
                        for s in &mut self.strings {
                            s.held = None;
                        }
                    }
                    _ => (),
                }
            }
            Event::PitchBend { channel, value } => {
                self.channels[usize::from(channel.min(15))].bend = value.clamp(-1.0, 1.0);
            }
            Event::ChannelPressure { channel, value } => {
                self.channels[usize::from(channel.min(15))].pressure = value;
            }
            Event::NoteTuning {
                channel,
                key,
                note_id,
                semitones,
            } => self.per_note(channel, key, note_id, |s| s.tuning_st = semitones),
            Event::NotePressure {
                channel,
                key,
                note_id,
                value,
            } => self.per_note(channel, key, note_id, |s| s.pressure = value),
            Event::NoteTimbre {
                channel,
                key,
                note_id,
                value,
            } => self.per_note(channel, key, note_id, |s| s.timbre = Some(value)),
        }
        None
    }

    fn per_note(
        &mut self,
        channel: u8,
        key: u8,
        note_id: Option<i32>,
        f: impl Fn(&mut StringNote),
    ) {
        for s in &mut self.strings {
            if s.held
                .is_some_and(|h| Self::matches(h, channel, key, note_id))
            {
                f(s);
            }
        }
    }

    /// The engine's control targets for `live`.
    pub fn controls(&self, live: &LiveControls) -> BowControls {
        let mut controls = BowControls::default();
        let m = &self.mapping;
        for (idx, (c, s)) in controls.strings.iter_mut().zip(&self.strings).enumerate() {
            let Some(open) = self.string_set.strings.get(idx) else {
                break;
            };
            let ch = &self.channels[usize::from(s.channel.min(15))];
            let bend_range = if m.mpe && s.channel != 0 {
                MPE_MEMBER_BEND_ST
            } else {
                m.bend_range_st
            };
            let mut semitones = s.tuning_st + ch.bend * bend_range;
            if m.mpe && s.channel != 0 {
                semitones += self.channels[0].bend * m.bend_range_st;
            }
            let base_hz = s.key.map_or(open.open_freq_hz, key_hz);
            let pitch_hz = base_hz * 2f64.powf(semitones / 12.0);
            // Bends below the open string cannot be fingered: stay open.
            c.pitch_hz = if s.key.is_none() && semitones <= 0.0 {
                0.0
            } else {
                pitch_hz.max(open.open_freq_hz)
            };
            let pressure = s.pressure.max(ch.pressure);
            let (force_scale, pressure_scale) = if m.cc_force {
                (ch.force_scale, 1.0 + pressure)
            } else {
                (1.0, 1.0)
            };
            c.bow_force_n = if s.held.is_some() {
                live.bow_force_n * s.velocity_scale * force_scale * pressure_scale
            } else {
                0.0
            };
            c.bow_speed_mps = live.bow_speed_mps * if m.cc_speed { ch.speed_scale } else { 1.0 };
            // CC74 / timbre 0..1 moves β over ×0.5..×1.5 of the base (0.5 = no change).
            let timbre = if m.cc_beta {
                s.timbre.or(ch.timbre)
            } else {
                None
            };
            c.beta = (live.beta * (0.5 + timbre.unwrap_or(0.5))).clamp(0.02, 0.3);
            c.damping_per_s = if s.held.is_some() {
                0.0
            } else if !live.sympathetic {
                SYMPATHETIC_OFF_DAMPING_PER_S
            } else if s.key.is_some() {
                live.finger_damping.clamp(0.0, 1.0) * MAX_FINGER_DAMPING_PER_S
            } else {
                0.0
            };
        }
        controls
    }
}

/// Equal-tempered pitch of a MIDI key, Hz (A4 = key 69 = 440 Hz).
pub fn key_hz(key: u8) -> f64 {
    440.0 * 2f64.powf((f64::from(key) - 69.0) / 12.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rosin::string::string_set;

    fn cello() -> &'static StringSet {
        string_set("cello").unwrap()
    }

    fn on(key: u8) -> Event {
        Event::NoteOn {
            channel: 0,
            key,
            velocity: 1.0,
            note_id: None,
            string: None,
        }
    }

    fn off(key: u8) -> Event {
        Event::NoteOff {
            channel: 0,
            key,
            note_id: None,
        }
    }

    fn live() -> LiveControls {
        LiveControls {
            bow_force_n: 0.8,
            bow_speed_mps: 0.15,
            beta: 0.1,
            ..LiveControls::default()
        }
    }

    #[test]
    fn notes_go_to_the_highest_string_at_or_below_them() {
        let any = |_| true;
        for (key, want) in [
            (36, 0),
            (42, 0),
            (43, 1),
            (49, 1),
            (50, 2),
            (56, 2),
            (57, 3),
            (81, 3),
        ] {
            assert_eq!(
                string_for_note(cello(), key_hz(key), any),
                Some(want),
                "key {key}"
            );
        }
        assert_eq!(string_for_note(cello(), key_hz(35), any), None);
        // A busy D string sends the F3 to the G string.
        assert_eq!(
            string_for_note(cello(), key_hz(53), |idx| idx != 2),
            Some(1)
        );
    }

    #[test]
    fn note_on_bows_one_string_at_its_pitch_and_note_off_lifts_it() {
        let mut p = NotePerformer::new(cello(), Mapping::default());
        p.handle(&on(53));
        let c = p.controls(&live());
        assert!((c.strings[2].bow_force_n - 0.8).abs() < 1e-12);
        assert!((c.strings[2].pitch_hz - key_hz(53)).abs() < 1e-9);
        assert_eq!(c.strings[0].bow_force_n, 0.0);
        p.handle(&off(53));
        let c = p.controls(&live());
        assert_eq!(c.strings[2].bow_force_n, 0.0);
        assert!(
            (c.strings[2].pitch_hz - key_hz(53)).abs() < 1e-9,
            "the finger stays"
        );
        assert!(
            c.strings[2].damping_per_s > 0.0,
            "finger damping on release"
        );
    }

    #[test]
    fn controllers_scale_force_speed_and_beta() {
        let mut p = NotePerformer::new(cello(), Mapping::default());
        p.handle(&on(50));
        let cc = |cc, value| Event::ControlChange {
            channel: 0,
            cc,
            value,
        };
        p.handle(&cc(1, 0.25));
        p.handle(&cc(11, 1.0));
        p.handle(&cc(74, 1.0));
        let c = p.controls(&live()).strings[2];
        assert!((c.bow_force_n - 0.4).abs() < 1e-12, "{}", c.bow_force_n);
        assert!((c.bow_speed_mps - 0.3).abs() < 1e-12);
        assert!((c.beta - 0.15).abs() < 1e-12);
        p.handle(&Event::PitchBend {
            channel: 0,
            value: 1.0,
        });
        let c = p.controls(&live()).strings[2];
        assert!((c.pitch_hz / key_hz(50) - 2f64.powf(2.0 / 12.0)).abs() < 1e-12);
    }

    #[test]
    fn keyswitch_25_plucks_and_24_bows_again() {
        let mut p = NotePerformer::new(cello(), Mapping::default());
        p.handle(&on(KEYSWITCH_PIZZ));
        let pluck = p.handle(&on(50));
        assert!(matches!(pluck, Some((2, _))));
        assert_eq!(p.controls(&live()).strings[2].bow_force_n, 0.0);
        p.handle(&on(KEYSWITCH_ARCO));
        assert!(p.handle(&on(50)).is_none());
        assert!(p.controls(&live()).strings[2].bow_force_n > 0.0);
    }
}
