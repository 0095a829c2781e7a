//! nice-plug's [`NoteEvent`]s (CLAP notes and note expressions, VST3 notes, MIDI) as the
//! core's performance [`Event`]s (`rosin::performer::event`), normalised the way that module
//! documents: 0-based channels, values 0..=1, pitch bend −1..=1, tuning in semitones.

use nice_plug::midi::{Channel, VoiceID};
use nice_plug::prelude::*;
use rosin::performer::Event;

/// MIDI CC "all notes off": what a wildcard note off or choke (CLAP key −1) becomes.
pub const CC_ALL_NOTES_OFF: u8 = 123;

/// The core event for `event`, or `None` for events Rosin does not use (volume, pan,
/// program change, SysEx, poly modulation, ...).
pub fn to_event<S>(event: &NoteEvent<S>) -> Option<Event> {
    let note_id = |voice_id: &VoiceID| voice_id.id();
    let channel_of = |channel: &Channel| channel.number().unwrap_or(0).min(15);
    Some(match event {
        NoteEvent::NoteOn {
            voice_id,
            channel,
            key,
            velocity,
            ..
        } => {
            let key = key.number()?;
            let velocity = f64::from(*velocity).clamp(0.0, 1.0);
            if velocity <= 0.0 {
                // A MIDI note on with velocity 0 is a note off (event.rs).
                Event::NoteOff {
                    channel: channel_of(channel),
                    key,
                    note_id: note_id(voice_id),
                }
            } else {
                Event::NoteOn {
                    channel: channel_of(channel),
                    key,
                    velocity,
                    note_id: note_id(voice_id),
                    string: None,
                }
            }
        }
        NoteEvent::NoteOff {
            voice_id,
            channel,
            key,
            ..
        }
        | NoteEvent::Choke {
            voice_id,
            channel,
            key,
            ..
        } => match key.number() {
            Some(key) => Event::NoteOff {
                channel: channel_of(channel),
                key,
                note_id: note_id(voice_id),
            },
            None => Event::ControlChange {
                channel: channel_of(channel),
                cc: CC_ALL_NOTES_OFF,
                value: 0.0,
            },
        },
        NoteEvent::PolyPressure {
            voice_id,
            channel,
            key,
            pressure,
            ..
        } => Event::NotePressure {
            channel: channel_of(channel),
            key: key.number()?,
            note_id: note_id(voice_id),
            value: f64::from(*pressure).clamp(0.0, 1.0),
        },
        NoteEvent::PolyTuning {
            voice_id,
            channel,
            key,
            tuning,
            ..
        } => Event::NoteTuning {
            channel: channel_of(channel),
            key: key.number()?,
            note_id: note_id(voice_id),
            semitones: f64::from(*tuning).clamp(-120.0, 120.0),
        },
        NoteEvent::PolyBrightness {
            voice_id,
            channel,
            key,
            brightness,
            ..
        } => Event::NoteTimbre {
            channel: channel_of(channel),
            key: key.number()?,
            note_id: note_id(voice_id),
            value: f64::from(*brightness).clamp(0.0, 1.0),
        },
        NoteEvent::MidiChannelPressure {
            channel, pressure, ..
        } => Event::ChannelPressure {
            channel: (*channel).min(15),
            value: f64::from(*pressure).clamp(0.0, 1.0),
        },
        NoteEvent::MidiPitchBend { channel, value, .. } => Event::PitchBend {
            channel: (*channel).min(15),
            // nice-plug: 0..1 with 0.5 the centre.
            value: (f64::from(*value) * 2.0 - 1.0).clamp(-1.0, 1.0),
        },
        NoteEvent::MidiCC {
            channel, cc, value, ..
        } => Event::ControlChange {
            channel: (*channel).min(15),
            cc: (*cc).min(127),
            value: f64::from(*value).clamp(0.0, 1.0),
        },
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nice_plug::midi::Key;

    #[test]
    fn notes_bends_and_ccs_are_normalised() {
        let on: NoteEvent<()> = NoteEvent::NoteOn {
            timing: 3,
            voice_id: VoiceID::ID(7),
            channel: Channel::Number(2),
            key: Key::Number(60),
            velocity: 0.5,
        };
        assert_eq!(
            to_event(&on),
            Some(Event::NoteOn {
                channel: 2,
                key: 60,
                velocity: 0.5,
                note_id: Some(7),
                string: None
            })
        );
        let bend: NoteEvent<()> = NoteEvent::MidiPitchBend {
            timing: 0,
            channel: 0,
            value: 0.75,
        };
        assert_eq!(
            to_event(&bend),
            Some(Event::PitchBend {
                channel: 0,
                value: 0.5
            })
        );
        let off_all: NoteEvent<()> = NoteEvent::NoteOff {
            timing: 0,
            voice_id: VoiceID::Wildcard,
            channel: Channel::Wildcard,
            key: Key::Wildcard,
            velocity: 0.0,
        };
        assert_eq!(
            to_event(&off_all),
            Some(Event::ControlChange {
                channel: 0,
                cc: CC_ALL_NOTES_OFF,
                value: 0.0
            })
        );
        let silent_on: NoteEvent<()> = NoteEvent::NoteOn {
            timing: 0,
            voice_id: VoiceID::Wildcard,
            channel: Channel::Number(0),
            key: Key::Number(50),
            velocity: 0.0,
        };
        assert!(matches!(
            to_event(&silent_on),
            Some(Event::NoteOff { key: 50, .. })
        ));
    }
}
