//! cargo xtask. STUB (being written).
fn main() {}
