//! The real-time engine: `new` (prepare) once, then `process` per block.
//!
//! STUB: being written.

/// Gain from bridge force (N) to the audio sample value: full scale at 4 N.
pub const OUTPUT_GAIN_PER_N: f32 = 0.25;
