//! Offline analysis of simulated or measured signals (§6), and the Guettler and Schelleng
//! simulation studies built on it. May allocate; never runs on the audio thread.
//!
//! - [`motion`]: slip onsets, the regime classifier, transient length, sawtoothness;
//! - [`pitch`]: DTFT pitch, harmonic amplitudes, decay Q;
//! - [`sweep`]: grids, shards, the study instrument and (with `offline`) the parallel cell
//!   runner;
//! - [`guettler`], [`schelleng`]: one cell of each study (the Schelleng cell without
//!   `offline` too: the plugin's editor refines its playability map with it on a worker
//!   thread);
//! - [`attacks`]: the instrument's attacks through the player, and [`loudness`] (BS.1770).

#[cfg(feature = "offline")]
pub mod attacks;
#[cfg(feature = "offline")]
pub mod guettler;
#[cfg(feature = "offline")]
pub mod level_residual;
pub mod loudness;
pub mod motion;
pub mod pitch;
pub mod schelleng;
pub mod sweep;
