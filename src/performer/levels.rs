//! The per-note level correction the player computes and the performer applies to the
//! sustained bow speed.

use super::finite_or;
use crate::controls::MAX_STRINGS;

/// Semitones above each open string the level correction covers (held beyond).
pub const LEVEL_SEMITONES: usize = 37;

/// A per-note level correction `[ENG]`: the sustained bow speed of a note on string `i`,
/// `s` semitones above its open pitch, is multiplied by 10^{db\[i\]\[s\]/20} (interpolated
/// linearly in s), and its force follows through Schelleng's window. The Helmholtz bridge
/// force is proportional to the bow speed (§6.1), so this evens out the loudness the body's
/// resonances and the strings' impedances would otherwise make jump from note to note; the
/// player computes it from its output stage's response ([`crate::player`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoteLevels {
    /// Correction, dB, indexed `[string_idx][semitone]`.
    pub db: [[f64; LEVEL_SEMITONES]; MAX_STRINGS],
}

impl NoteLevels {
    /// No correction.
    pub const NONE: Self = Self {
        db: [[0.0; LEVEL_SEMITONES]; MAX_STRINGS],
    };

    /// Add `db` to the correction, cell by cell (a measured residual on a prediction).
    pub fn add_db(&mut self, db: &[[f64; LEVEL_SEMITONES]; MAX_STRINGS]) {
        for (row, add) in self.db.iter_mut().zip(db) {
            for (x, a) in row.iter_mut().zip(add) {
                *x += a;
            }
        }
    }

    /// The speed factor of a note `semitones` above the open string `string`.
    pub fn factor(&self, string: usize, semitones: f64) -> f64 {
        let Some(row) = self.db.get(string) else {
            return 1.0;
        };
        let x = finite_or(semitones, 0.0).clamp(0.0, (LEVEL_SEMITONES - 1) as f64);
        let k = (x.floor() as usize).min(LEVEL_SEMITONES - 2);
        let f = x - k as f64;
        let db = row[k] + (row[k + 1] - row[k]) * f;
        10f64.powf(db / 20.0)
    }
}
