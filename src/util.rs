//! Small utilities: DSP helpers and the shortened echo of user input in messages.

pub mod biquad;
pub mod decimator;
pub mod key;
pub mod rng;
pub mod shown;
pub(crate) mod simd;
pub mod text;

/// Magnitude below which a filter or delay state is set to exactly zero, so a decaying
/// recursion never reaches subnormal numbers (which cost up to a hundred times a normal
/// multiply on x86): 10⁻³⁰ is 570 dB below a 1 m/s or 1 N signal, far below any audible or
/// measurable level and far above the f64 subnormal range (below 2.2 × 10⁻³⁰⁸).
pub const DENORMAL_FLOOR: f64 = 1e-30;
