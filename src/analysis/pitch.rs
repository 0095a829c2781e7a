//! Pitch and harmonic amplitudes (§6.5, §6.6). STUB.
