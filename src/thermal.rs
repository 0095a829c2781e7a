//! STUB: thermal (being written).
