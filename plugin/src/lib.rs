//! Rosin plugin. STUB (being written).
