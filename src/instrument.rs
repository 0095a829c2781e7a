//! STUB: instrument (being written).
