//! Small utilities: DSP helpers and the shortened echo of user input in messages.

pub mod decimator;
pub mod shown;
pub(crate) mod simd;
