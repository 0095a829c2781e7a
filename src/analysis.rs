//! Analysis of simulated or measured signals (§6): pitch, slip onsets, motion classes,
//! loudness. Pure functions of a signal over `util`; the layers above (the performer's
//! pitch maths, the player's calibration, the output's level filters, the studies) use
//! them. May allocate; never runs on the audio thread.
//!
//! - [`motion`]: slip onsets, the regime classifier, transient length, sawtoothness;
//! - [`pitch`]: DTFT pitch, harmonic amplitudes, decay Q;
//! - [`loudness`]: the K-weighting filters and integrated loudness (BS.1770).

pub mod loudness;
pub mod motion;
pub mod pitch;
