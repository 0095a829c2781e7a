//! The error of malformed input (exit 2): a bad body file, score-side file or option value,
//! displayed as `FILE:LINE: key `x`: message` or `option `--x`: message`. Its own module so
//! that the readers of each kind of input (io::input, io::bodyfile) depend on it and not on
//! each other.

use std::fmt;
use std::path::PathBuf;

/// Malformed input: a bad body file (with its line and key) or a bad option value. `main`
/// turns it into exit code 2.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// The file at fault, if the input came from a file.
    pub path: Option<PathBuf>,
    /// 1-based line in that file, when known.
    pub line: Option<usize>,
    /// The key (`modes[2].q`) or the option (`--beta`) at fault, when known.
    pub key: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl InputError {
    /// An error in the value of command-line option `option` (e.g. `--beta`).
    pub fn option(option: &str, message: impl Into<String>) -> Self {
        Self {
            path: None,
            line: None,
            key: Some(option.to_owned()),
            message: message.into(),
        }
    }

    /// An error in the file `path` as a whole (no line or key known), e.g. a score too long.
    pub fn file(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Self {
            path: Some(path.into()),
            line: None,
            key: None,
            message: message.into(),
        }
    }
}

impl fmt::Display for InputError {
    /// `FILE:LINE: key `x`: message`, or `option `--x`: message`, leaving out what is
    /// unknown.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.path {
            Some(path) => {
                write!(f, "{}", path.display())?;
                if let Some(line) = self.line {
                    write!(f, ":{line}")?;
                }
                if let Some(key) = &self.key {
                    write!(f, ": key `{key}`")?;
                }
            }
            None => {
                if let Some(key) = &self.key {
                    write!(f, "option `{key}`")?;
                }
            }
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for InputError {}

impl From<rosin::midi_file::MidiFileError> for InputError {
    /// A malformed MIDI file, displayed as `FILE: track 2, event 15 (tick 480): message`.
    fn from(e: rosin::midi_file::MidiFileError) -> Self {
        let shown = e.to_string();
        let prefix = format!("{}: ", e.path.display());
        let message = shown.strip_prefix(&prefix).unwrap_or(&shown).to_owned();
        Self::file(e.path, message)
    }
}
