//! What the player is doing right now, kept by the voice slot so a structural switch hands
//! it to the new voice: the held notes with their per-note expression (CLAP tuning,
//! pressure, brightness), each channel's controllers (CC1, CC2/CC11, CC74, channel
//! pressure, pitch bend) and sustain pedal (CC64), the arco/pizzicato choice (CC20 or the
//! keyswitches 24/25), the articulation (CC21 or the keyswitches 26–35) and the harmonics
//! mode (keyswitches 21–23).
//!
//! The events are kept as received, before the voice's MIDI mapping: replayed into the new
//! voice they pass its mapping (a switch that turned a controller off drops it). Fixed-size
//! arrays only; nothing here allocates. Notes already released but still ringing under the
//! pedal are not replayed (a replayed note would be bowed again): they fade with the old
//! voice.

use rosin::performer::articulation::{Articulation, CC_ARTICULATION};
use rosin::performer::{
    CC_PIZZ, CC_SUSTAIN, Event, KEYSWITCH_ARCO, KEYSWITCH_PIZZ, TimedEvent, harmonics,
};

use crate::events::CC_ALL_NOTES_OFF;

/// Notes remembered for replay into a new voice.
pub const MAX_HELD_NOTES: usize = 16;
/// MIDI channels.
const NUM_CHANNELS: usize = 16;
/// Controller events one channel replays: CC1, CC2/11, CC74, pressure, pitch bend, CC64.
const CONTROLLERS_PER_CHANNEL: usize = 6;
/// Per-note expressions a held note replays: tuning, pressure, brightness.
const EXPRESSIONS_PER_NOTE: usize = 3;
/// Most events [`Performance::replay`] writes.
pub const MAX_REPLAY: usize =
    NUM_CHANNELS * CONTROLLERS_PER_CHANNEL + 3 + MAX_HELD_NOTES * (1 + EXPRESSIONS_PER_NOTE);

/// "All sound off": clears the notes like "all notes off".
const CC_ALL_SOUND_OFF: u8 = 120;
/// "Reset all controllers" (of one channel).
const CC_RESET_CONTROLLERS: u8 = 121;

/// The last value of each controller of one channel; `None` until one arrives (the new
/// voice then keeps its default).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct ChannelControls {
    cc1: Option<f64>,
    /// CC2 or CC11, whichever came last (the performer keeps one breath value), with its
    /// number.
    breath: Option<(u8, f64)>,
    cc74: Option<f64>,
    pressure: Option<f64>,
    bend: Option<f64>,
    sustain: Option<f64>,
}

/// A held note and the latest of its per-note expressions.
#[derive(Debug, Clone, Copy, PartialEq)]
struct HeldNote {
    channel: u8,
    key: u8,
    note_id: Option<i32>,
    /// The note on as received.
    on: Event,
    tuning: Option<f64>,
    pressure: Option<f64>,
    timbre: Option<f64>,
}

impl HeldNote {
    /// As the performer matches notes: by id when both have one, else by channel and key.
    fn matches(&self, channel: u8, key: u8, note_id: Option<i32>) -> bool {
        match (self.note_id, note_id) {
            (Some(a), Some(b)) => a == b,
            _ => self.channel == channel && self.key == key,
        }
    }
}

/// The live performance state (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Performance {
    held: [Option<HeldNote>; MAX_HELD_NOTES],
    channels: [ChannelControls; NUM_CHANNELS],
    /// The last event that set arco or pizzicato (CC20, keyswitch 24, 25 or 26–35), with
    /// its place in the sequence of these events.
    pizz: Option<(u64, Event)>,
    /// The last event that set the articulation (CC21, keyswitch 24 or 26–35), likewise.
    articulation: Option<(u64, Event)>,
    /// The last harmonics keyswitch (21–23).
    harmonics: Option<Event>,
    /// Events that set the pizzicato or the articulation so far (orders the two above).
    sequence: u64,
}

impl Default for Performance {
    fn default() -> Self {
        Self {
            held: [None; MAX_HELD_NOTES],
            channels: [ChannelControls::default(); NUM_CHANNELS],
            pizz: None,
            articulation: None,
            harmonics: None,
            sequence: 0,
        }
    }
}

impl Performance {
    /// Forget the notes and controllers (the voice was reset).
    pub fn clear(&mut self) {
        *self = Self::default();
    }

    /// Notes held now.
    pub fn num_held(&self) -> usize {
        self.held.iter().flatten().count()
    }

    /// Take `event` into account (audio thread; never allocates).
    pub fn track(&mut self, event: &Event) {
        match *event {
            Event::NoteOn {
                channel,
                key,
                note_id,
                ..
            } => self.note_on(event, channel, key, note_id),
            Event::NoteOff {
                channel,
                key,
                note_id,
            } => {
                for h in &mut self.held {
                    if h.is_some_and(|n| n.matches(channel, key, note_id)) {
                        *h = None;
                    }
                }
            }
            Event::NoteTuning {
                channel,
                key,
                note_id,
                semitones,
            } => self.with_note(channel, key, note_id, |n| n.tuning = Some(semitones)),
            Event::NotePressure {
                channel,
                key,
                note_id,
                value,
            } => self.with_note(channel, key, note_id, |n| n.pressure = Some(value)),
            Event::NoteTimbre {
                channel,
                key,
                note_id,
                value,
            } => self.with_note(channel, key, note_id, |n| n.timbre = Some(value)),
            Event::ChannelPressure { channel, value } => {
                self.channel_mut(channel).pressure = Some(value);
            }
            Event::PitchBend { channel, value } => self.channel_mut(channel).bend = Some(value),
            Event::ControlChange { channel, cc, value } => {
                self.control_change(event, channel, cc, value);
            }
        }
    }

    /// A note on `event`: a keyswitch as the performer reads them (24 arco and détaché,
    /// 25 pizzicato, 26–35 an articulation (arco), 21–23 the harmonics mode), or a held
    /// note.
    fn note_on(&mut self, event: &Event, channel: u8, key: u8, note_id: Option<i32>) {
        if key == KEYSWITCH_ARCO {
            self.set_style(event, true, true);
        } else if key == KEYSWITCH_PIZZ {
            self.set_style(event, true, false);
        } else if let Some(articulation) = Articulation::from_keyswitch(key) {
            // An unassigned keyswitch of the range does nothing.
            if articulation.is_some() {
                self.set_style(event, true, true);
            }
        } else if harmonics::keyswitch(key).is_some() {
            self.harmonics = Some(*event);
        } else if let Some(slot) = self.held.iter_mut().find(|h| h.is_none()) {
            *slot = Some(HeldNote {
                channel,
                key,
                note_id,
                on: *event,
                tuning: None,
                pressure: None,
                timbre: None,
            });
        }
    }

    /// A controller `event` (CC `cc` = `value` on `channel`).
    fn control_change(&mut self, event: &Event, channel: u8, cc: u8, value: f64) {
        match cc {
            1 => self.channel_mut(channel).cc1 = Some(value),
            2 | 11 => self.channel_mut(channel).breath = Some((cc, value)),
            74 => self.channel_mut(channel).cc74 = Some(value),
            CC_SUSTAIN => self.channel_mut(channel).sustain = Some(value),
            CC_PIZZ => self.set_style(event, true, false),
            CC_ARTICULATION => self.set_style(event, false, true),
            CC_RESET_CONTROLLERS => *self.channel_mut(channel) = ChannelControls::default(),
            CC_ALL_NOTES_OFF | CC_ALL_SOUND_OFF => self.held = [None; MAX_HELD_NOTES],
            _ => (),
        }
    }

    /// `event` set the pizzicato choice and/or the articulation.
    fn set_style(&mut self, event: &Event, pizz: bool, articulation: bool) {
        self.sequence += 1;
        let entry = Some((self.sequence, *event));
        if pizz {
            self.pizz = entry;
        }
        if articulation {
            self.articulation = entry;
        }
    }

    fn channel_mut(&mut self, channel: u8) -> &mut ChannelControls {
        &mut self.channels[usize::from(channel) % NUM_CHANNELS]
    }

    fn with_note(&mut self, channel: u8, key: u8, note_id: Option<i32>, f: impl Fn(&mut HeldNote)) {
        for n in self.held.iter_mut().flatten() {
            if n.matches(channel, key, note_id) {
                f(n);
            }
        }
    }

    /// Write the events that bring a fresh voice to this state into `out` (all at sample
    /// 0): controllers and pedals first, then the pizzicato choice, articulation and
    /// harmonics mode, then each held note followed by its expressions. Returns how many
    /// were written.
    pub fn replay(&self, out: &mut [TimedEvent; MAX_REPLAY]) -> usize {
        let mut count = 0;
        let mut push = |event: Event| {
            out[count] = TimedEvent { sample: 0, event };
            count += 1;
        };
        for (idx, c) in self.channels.iter().enumerate() {
            let channel = idx as u8;
            let cc = |cc, value| Event::ControlChange { channel, cc, value };
            if let Some(v) = c.cc1 {
                push(cc(1, v));
            }
            if let Some((number, v)) = c.breath {
                push(cc(number, v));
            }
            if let Some(v) = c.cc74 {
                push(cc(74, v));
            }
            if let Some(value) = c.pressure {
                push(Event::ChannelPressure { channel, value });
            }
            if let Some(value) = c.bend {
                push(Event::PitchBend { channel, value });
            }
            if let Some(v) = c.sustain {
                push(cc(CC_SUSTAIN, v));
            }
        }
        // The pizzicato choice and the articulation in the order they came: an event that
        // set both is the last of each, so replaying the earlier one first restores both.
        let mut style = [self.pizz, self.articulation];
        style.sort_by_key(|e| e.map(|(order, _)| order));
        if style[0] == style[1] {
            style[1] = None; // one event set both
        }
        for (_, event) in style.into_iter().flatten() {
            push(event);
        }
        if let Some(event) = self.harmonics {
            push(event);
        }
        for n in self.held.iter().flatten() {
            let (channel, key, note_id) = (n.channel, n.key, n.note_id);
            push(n.on);
            if let Some(semitones) = n.tuning {
                push(Event::NoteTuning {
                    channel,
                    key,
                    note_id,
                    semitones,
                });
            }
            if let Some(value) = n.pressure {
                push(Event::NotePressure {
                    channel,
                    key,
                    note_id,
                    value,
                });
            }
            if let Some(value) = n.timbre {
                push(Event::NoteTimbre {
                    channel,
                    key,
                    note_id,
                    value,
                });
            }
        }
        count
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn events(p: &Performance) -> Vec<Event> {
        let filler = TimedEvent {
            sample: 0,
            event: Event::PitchBend {
                channel: 0,
                value: 0.0,
            },
        };
        let mut out = [filler; MAX_REPLAY];
        let n = p.replay(&mut out);
        out[..n].iter().map(|e| e.event).collect()
    }

    #[test]
    fn replay_restores_controllers_articulation_and_notes_in_order() {
        let mut p = Performance::default();
        let on = Event::NoteOn {
            channel: 2,
            key: 50,
            velocity: 0.7,
            note_id: Some(9),
            string: None,
        };
        for e in [
            Event::ControlChange {
                channel: 2,
                cc: 1,
                value: 0.1,
            },
            Event::ControlChange {
                channel: 2,
                cc: 2,
                value: 0.4,
            },
            Event::ControlChange {
                channel: 2,
                cc: 11,
                value: 0.6,
            },
            Event::PitchBend {
                channel: 2,
                value: -0.25,
            },
            Event::ControlChange {
                channel: 0,
                cc: CC_PIZZ,
                value: 1.0,
            },
            on,
            Event::NotePressure {
                channel: 2,
                key: 50,
                note_id: Some(9),
                value: 0.3,
            },
        ] {
            p.track(&e);
        }
        let got = events(&p);
        assert_eq!(
            got,
            [
                Event::ControlChange {
                    channel: 2,
                    cc: 1,
                    value: 0.1
                },
                Event::ControlChange {
                    channel: 2,
                    cc: 11,
                    value: 0.6
                },
                Event::PitchBend {
                    channel: 2,
                    value: -0.25
                },
                Event::ControlChange {
                    channel: 0,
                    cc: CC_PIZZ,
                    value: 1.0
                },
                on,
                Event::NotePressure {
                    channel: 2,
                    key: 50,
                    note_id: Some(9),
                    value: 0.3
                },
            ]
        );
        // Note off (by id) and reset-all-controllers leave only the articulation.
        p.track(&Event::NoteOff {
            channel: 2,
            key: 50,
            note_id: Some(9),
        });
        p.track(&Event::ControlChange {
            channel: 2,
            cc: CC_RESET_CONTROLLERS,
            value: 0.0,
        });
        assert_eq!(events(&p).len(), 1);
        assert_eq!(p.num_held(), 0);
    }

    #[test]
    fn keyswitches_are_articulation_not_notes_and_the_replay_fits() {
        let mut p = Performance::default();
        p.track(&Event::NoteOn {
            channel: 0,
            key: KEYSWITCH_PIZZ,
            velocity: 1.0,
            note_id: None,
            string: None,
        });
        assert_eq!(p.num_held(), 0);
        assert_eq!(events(&p).len(), 1);
        // An articulation by CC and a harmonics keyswitch: neither is a note.
        p.track(&Event::ControlChange {
            channel: 0,
            cc: CC_ARTICULATION,
            value: 0.5,
        });
        p.track(&Event::NoteOn {
            channel: 0,
            key: 22,
            velocity: 1.0,
            note_id: None,
            string: None,
        });
        assert_eq!(p.num_held(), 0);
        assert_eq!(events(&p).len(), 3);
        // Everything set on every channel and every note slot full: fits MAX_REPLAY.
        for channel in 0..16u8 {
            for cc in [1u8, 11, 74, CC_SUSTAIN] {
                p.track(&Event::ControlChange {
                    channel,
                    cc,
                    value: 0.2,
                });
            }
            p.track(&Event::ChannelPressure {
                channel,
                value: 0.2,
            });
            p.track(&Event::PitchBend {
                channel,
                value: 0.2,
            });
        }
        for key in 40..40 + MAX_HELD_NOTES as u8 + 4 {
            p.track(&Event::NoteOn {
                channel: 0,
                key,
                velocity: 0.5,
                note_id: None,
                string: None,
            });
            for e in [
                Event::NoteTuning {
                    channel: 0,
                    key,
                    note_id: None,
                    semitones: 0.1,
                },
                Event::NotePressure {
                    channel: 0,
                    key,
                    note_id: None,
                    value: 0.1,
                },
                Event::NoteTimbre {
                    channel: 0,
                    key,
                    note_id: None,
                    value: 0.1,
                },
            ] {
                p.track(&e);
            }
        }
        assert_eq!(events(&p).len(), MAX_REPLAY);
    }

    /// Fed the replay, a fresh performer is in the state the events left the old one in:
    /// arco or pizzicato, the articulation, the harmonics mode and every channel's pedal,
    /// over random sequences of the events that set them.
    #[test]
    fn replay_restores_the_performers_playing_state() {
        use rosin::performer::{Performer, PerformerConfig};
        use rosin::string::string_set;
        let set = string_set("cello").unwrap();
        let fresh = || Performer::new(&PerformerConfig::default(), set);
        let mut rng = rosin::util::rng::Rng::new(7);
        for _ in 0..300 {
            let (mut old, mut p) = (fresh(), Performance::default());
            for _ in 0..rng.below(12) {
                let channel = rng.below(3) as u8;
                let event = match rng.below(6) {
                    0 => Event::ControlChange {
                        channel,
                        cc: CC_PIZZ,
                        value: rng.below(128) as f64 / 127.0,
                    },
                    1 => Event::ControlChange {
                        channel,
                        cc: CC_ARTICULATION,
                        value: rng.below(128) as f64 / 127.0,
                    },
                    2 => Event::ControlChange {
                        channel,
                        cc: CC_SUSTAIN,
                        value: rng.below(128) as f64 / 127.0,
                    },
                    _ => Event::NoteOn {
                        channel,
                        key: 21 + rng.below(15) as u8,
                        velocity: 1.0,
                        note_id: None,
                        string: None,
                    },
                };
                old.handle(&event, 0.0);
                p.track(&event);
            }
            assert_eq!(p.num_held(), 0, "keyswitches are not notes");
            let mut new = fresh();
            for e in events(&p) {
                new.handle(&e, 0.0);
            }
            assert_eq!(new.is_pizz(), old.is_pizz());
            assert_eq!(new.articulation(), old.articulation());
            assert_eq!(new.harmonic_mode(), old.harmonic_mode());
            for channel in 0..3 {
                assert_eq!(new.pedal_down(channel), old.pedal_down(channel));
            }
        }
    }
}
