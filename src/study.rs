//! Simulation studies that drive the instrument or the player over a grid of cells and
//! measure the outcome with [`crate::analysis`] (§6). The top layer of the core beside
//! `render`: may allocate, never runs on the audio thread. Offline (feature `offline`)
//! except one Schelleng cell ([`schelleng`], with [`sweep`]'s study instrument): the
//! plugin's editor simulates coarse cells of its playability map on a worker thread.
//!
//! - [`sweep`]: grids, shards, the study instrument and (with `offline`) the parallel cell
//!   runner;
//! - [`guettler`], [`schelleng`]: one cell of each study;
//! - [`attacks`]: the instrument's attacks through the player, and [`level_residual`]
//!   (the note levels left after the player's level table).

#[cfg(feature = "offline")]
pub mod attacks;
#[cfg(feature = "offline")]
pub mod guettler;
#[cfg(feature = "offline")]
pub mod level_residual;
pub mod schelleng;
pub mod sweep;
