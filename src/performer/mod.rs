//! The performer: notes and expression to bowing (DESIGN.md "MIDI and expression").

pub mod event;

pub use event::{Event, TimedEvent};
