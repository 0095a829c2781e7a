//! STUB: playability (being written).
