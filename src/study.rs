//! Simulation studies that drive the instrument or the player over a grid of cells and
//! measure the outcome with [`crate::analysis`] (§6). The top layer of the core beside
//! `render`: offline only, may allocate, never runs on the audio thread.
//!
//! - [`sweep`]: grids, shards, the study instrument and the parallel cell runner;
//! - [`guettler`], [`schelleng`]: one cell of each study;
//! - [`attacks`]: the instrument's attacks through the player, and [`level_residual`]
//!   (the note levels left after the player's level table).

pub mod attacks;
pub mod guettler;
pub mod level_residual;
pub mod schelleng;
pub mod sweep;
