//! Output files that appear whole or not at all: written to a temporary file beside the
//! target and renamed over it on success.
//!
//! The temporary is `NAME.tmp-PID` in the target's directory, so the final rename stays
//! within one file system and is atomic on POSIX. A [`PendingFile`] dropped without
//! [`PendingFile::commit`] (an error, an early return) removes its temporary.

use anyhow::{Context, Result};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// A file being written at a temporary path, renamed to its target on commit.
#[derive(Debug)]
pub struct PendingFile {
    /// Where the file ends up.
    target: PathBuf,
    /// Where it is written meanwhile; `None` once committed.
    temp: Option<PathBuf>,
}

impl PendingFile {
    /// Create the temporary file for `target` and return it with a buffered writer.
    pub fn create(target: &Path) -> Result<(Self, BufWriter<File>)> {
        let file_name = target
            .file_name()
            .with_context(|| format!("output path `{}` has no file name", target.display()))?;
        let mut temp_name = file_name.to_os_string();
        temp_name.push(format!(".tmp-{}", std::process::id()));
        let temp = target.with_file_name(temp_name);
        let file = File::create(&temp).with_context(|| {
            format!(
                "cannot create the output `{}` (writing to `{}` first)",
                target.display(),
                temp.display()
            )
        })?;
        let pending = Self {
            target: target.to_path_buf(),
            temp: Some(temp),
        };
        Ok((pending, BufWriter::new(file)))
    }

    /// Reserve a temporary path for `target` that keeps its extension
    /// (`NAME.tmp-PID.EXT`), for writers that open the file themselves and pick the format
    /// from the extension (the PNG encoder). Nothing is created; commit with
    /// [`Self::commit_path`].
    pub fn reserve(target: &Path) -> Result<Self> {
        let stem = target
            .file_stem()
            .with_context(|| format!("output path `{}` has no file name", target.display()))?;
        let mut temp_name = stem.to_os_string();
        temp_name.push(format!(".tmp-{}", std::process::id()));
        if let Some(ext) = target.extension() {
            temp_name.push(".");
            temp_name.push(ext);
        }
        Ok(Self {
            target: target.to_path_buf(),
            temp: Some(target.with_file_name(temp_name)),
        })
    }

    /// The temporary path (while not committed).
    pub fn temp_path(&self) -> Option<&Path> {
        self.temp.as_deref()
    }

    /// Rename the temporary (written by someone else, see [`Self::reserve`]) onto the
    /// target.
    pub fn commit_path(mut self) -> Result<()> {
        let temp = self.temp.clone().expect("not yet committed");
        std::fs::rename(&temp, &self.target).with_context(|| {
            format!(
                "cannot move `{}` to `{}`",
                temp.display(),
                self.target.display()
            )
        })?;
        self.temp = None;
        Ok(())
    }

    /// Flush and close `writer`, then rename the temporary onto the target.
    pub fn commit(mut self, writer: BufWriter<File>) -> Result<()> {
        let temp = self.temp.clone().expect("not yet committed");
        let file = writer
            .into_inner()
            .map_err(|e| e.into_error())
            .with_context(|| format!("cannot write `{}`", temp.display()))?;
        file.sync_all()
            .with_context(|| format!("cannot write `{}`", temp.display()))?;
        drop(file);
        std::fs::rename(&temp, &self.target).with_context(|| {
            format!(
                "cannot move `{}` to `{}`",
                temp.display(),
                self.target.display()
            )
        })?;
        self.temp = None;
        Ok(())
    }
}

impl Drop for PendingFile {
    fn drop(&mut self) {
        if let Some(temp) = self.temp.take() {
            // NOTE: best effort; the error that got us here is the one worth reporting.
            let _ = std::fs::remove_file(temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn scratch_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("rosin-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn commit_renames_and_drop_removes() {
        let dir = scratch_dir("commit");
        let target = dir.join("a.txt");
        let (pending, mut w) = PendingFile::create(&target).unwrap();
        let temp = pending.temp_path().unwrap().to_path_buf();
        w.write_all(b"hello").unwrap();
        assert!(temp.exists() && !target.exists());
        pending.commit(w).unwrap();
        assert!(!temp.exists());
        assert_eq!(std::fs::read(&target).unwrap(), b"hello");

        let target = dir.join("b.txt");
        let (pending, mut w) = PendingFile::create(&target).unwrap();
        let temp = pending.temp_path().unwrap().to_path_buf();
        w.write_all(b"half").unwrap();
        drop(pending);
        assert!(!temp.exists() && !target.exists());
        std::fs::remove_dir_all(dir).unwrap();
    }
}
