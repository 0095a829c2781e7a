//! Small DSP utilities.

pub mod decimator;
pub(crate) mod simd;
