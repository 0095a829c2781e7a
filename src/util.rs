//! Small DSP utilities.

pub mod decimator;
