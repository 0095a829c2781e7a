//! Small DSP utilities.

pub mod decimator;
#[macro_use]
pub(crate) mod simd;
