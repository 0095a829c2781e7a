//! Rosin: a physically modelled bowed string.
//!
//! A digital-waveguide string (transverse waves, bending stiffness, Valette damping) on a
//! modal bridge admittance, bowed through an exact per-sample friction solve. The physics
//! follows `docs/physics.md` (cited by section, e.g. "§3.3"); this crate is the pure DSP core and
//! the offline analysis, with no plugin API, no audio I/O and no atomics.
//!
//! Entry points:
//! - [`engine::Engine`]: the real-time engine (`prepare` once, then `process` per block);
//! - [`render::render`]: a [`score::Score`] rendered offline to audio and probe channels;
//! - [`playability`]: the analytic minimum-bow-force and admittance formulas of §7;
//! - [`analysis`]: pitch, sawtoothness, slip onsets and motion classification (§6);
//! - [`study`]: the Guettler, Schelleng and attack studies built on them (feature `offline`,
//!   except one Schelleng cell and the study instrument, which the plugin's editor uses).

pub mod analysis;
pub mod body;
pub mod bow;
pub mod controls;
pub mod engine;
pub mod instrument;
#[cfg(feature = "offline")]
pub mod midi_file;
pub mod output;
pub mod performer;
pub mod playability;
pub mod player;
#[cfg(feature = "offline")]
pub mod render;
#[cfg(feature = "offline")]
pub mod score;
pub mod string;
pub mod study;
pub mod thermal;
pub mod util;
