//! The string: parameter sets (§1, §8.1) and the digital waveguide (§5).

pub mod allpass;
pub mod delay_line;
pub mod design;
pub mod presets;
pub mod waveguide;

pub use presets::{STRING_SETS, StringParams, StringSet, string_set};
