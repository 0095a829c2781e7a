//! The rosin command. STUB (being written).
fn main() {}
