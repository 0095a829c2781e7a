//! Offline analysis of simulated or measured signals (§6). May allocate.

pub mod pitch;
