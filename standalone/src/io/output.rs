//! Output files that appear whole or not at all: written to a temporary file beside the
//! target and renamed over it on success.
//!
//! The temporary is `NAME.tmp-PID` in the target's directory (`STEM.tmp-PID.EXT` for
//! [`PendingFile::reserve`]), so the final rename stays within one file system and is
//! atomic on POSIX. A [`PendingFile`] dropped without [`PendingFile::commit`] (an error,
//! an early return) removes its temporary; so does SIGINT or SIGTERM (a thread started
//! with the first temporary removes every live one, then the process dies of the signal);
//! and creating one removes the stale temporaries of the same target left by a process
//! that no longer runs (a `kill -9`, a power cut). [`check_paths`] refuses, before any
//! work, outputs that are one file or that would overwrite an input.

use crate::io::error::InputError;
use anyhow::{Context, Result};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, OnceLock};

/// Write a plain CSV (RFC 4180 with the `csv` crate: `header`, then `rows`, each a list of
/// fields) to a new temporary beside `path`, to be committed with the returned writer: the
/// CSVs of `rosin minforce`, `admittance`, `qfactors` and `figures` (no metadata; the
/// studies' CSVs are [`crate::io::study`]'s).
pub fn plain_csv<R, F>(
    path: &Path,
    header: &str,
    rows: impl IntoIterator<Item = R>,
) -> Result<(PendingFile, BufWriter<File>)>
where
    R: IntoIterator<Item = F>,
    F: AsRef<[u8]>,
{
    let (pending, w) = PendingFile::create(path)?;
    let context = || format!("cannot write `{}`", path.display());
    let mut out = csv::Writer::from_writer(w);
    out.write_record(header.split(',')).with_context(context)?;
    for row in rows {
        out.write_record(row).with_context(context)?;
    }
    let w = out
        .into_inner()
        .map_err(|e| anyhow::anyhow!("cannot write `{}`: {}", path.display(), e.error()))?;
    Ok((pending, w))
}

/// The temporaries of this process not yet committed or removed.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Held while outputs are committed, so a signal waits until a set of renames is done.
static COMMITTING: Mutex<()> = Mutex::new(());

fn lock<T>(m: &'static Mutex<T>) -> MutexGuard<'static, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Hold off the signal clean-up while a set of outputs is renamed into place (all of the
/// set then appears, even if a signal arrives meanwhile).
pub fn committing() -> MutexGuard<'static, ()> {
    lock(&COMMITTING)
}

/// Start, once, the thread that removes the live temporaries on SIGINT/SIGTERM and then
/// ends the process as the signal would have.
fn watch_signals() {
    static STARTED: OnceLock<()> = OnceLock::new();
    STARTED.get_or_init(|| {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else {
            return; // NOTE: without the handler a signal still ends us; temporaries stay.
        };
        std::thread::spawn(move || {
            if let Some(signal) = signals.forever().next() {
                let _commit = committing();
                for temp in lock(&LIVE).drain(..) {
                    let _ = std::fs::remove_file(temp);
                }
                let _ = signal_hook::low_level::emulate_default_handler(signal);
                std::process::exit(128 + signal);
            }
        });
    });
}

fn register(temp: &Path) {
    watch_signals();
    lock(&LIVE).push(temp.to_path_buf());
}

fn deregister(temp: &Path) {
    lock(&LIVE).retain(|t| t != temp);
}

/// `NAME.tmp-PID` beside `target`, or with `keep_ext` `STEM.tmp-PID.EXT`.
fn temp_path(target: &Path, keep_ext: bool, pid: u32) -> Result<PathBuf> {
    let base = if keep_ext {
        target.file_stem()
    } else {
        target.file_name()
    };
    let base =
        base.with_context(|| format!("output path `{}` has no file name", target.display()))?;
    let mut name = base.to_os_string();
    name.push(format!(".tmp-{pid}"));
    if keep_ext && let Some(ext) = target.extension() {
        name.push(".");
        name.push(ext);
    }
    Ok(target.with_file_name(name))
}

/// Whether process `pid` is running (Linux: `/proc/PID`; elsewhere assumed running, so
/// nothing is removed).
fn alive(pid: u32) -> bool {
    !cfg!(target_os = "linux") || Path::new("/proc").join(pid.to_string()).exists()
}

/// Remove the temporaries of `target` (exactly its `NAME.tmp-PID` or `STEM.tmp-PID.EXT`)
/// left by processes that no longer run. Best effort: what cannot be read is left.
pub fn remove_stale_temps(target: &Path, keep_ext: bool) {
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let (Some(base), ext) = (
        if keep_ext {
            target.file_stem()
        } else {
            target.file_name()
        }
        .and_then(|b| b.to_str()),
        target
            .extension()
            .and_then(|e| e.to_str())
            .filter(|_| keep_ext),
    ) else {
        return;
    };
    let prefix = format!("{base}.tmp-");
    let suffix = ext.map(|e| format!(".{e}")).unwrap_or_default();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name
            .to_str()
            .and_then(|n| n.strip_prefix(&prefix))
            .and_then(|n| n.strip_suffix(suffix.as_str()))
            .filter(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
            .and_then(|d| d.parse::<u32>().ok())
        else {
            continue;
        };
        if pid != std::process::id() && !alive(pid) && entry.path().is_file() {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// `path` made absolute with its directory's symbolic links resolved (the file itself
/// need not exist yet); `None` if its directory does not exist.
fn resolved(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = path.canonicalize() {
        return Some(p);
    }
    let name = path.file_name()?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    Some(dir.canonicalize().ok()?.join(name))
}

/// Refuse (exit 2, nothing written) two outputs that are one file, and an output that is
/// one of the inputs, after resolving each path. `outputs` and `inputs` are
/// `(option, path)`, the option naming the flag (`-o`, `--probes`, `SCORE`); a `None`
/// path (an optional file not asked for) is skipped.
pub fn check_paths(
    inputs: &[(&str, Option<&Path>)],
    outputs: &[(&str, Option<&Path>)],
) -> Result<(), InputError> {
    let inputs: Vec<(&str, &Path)> = inputs.iter().filter_map(|&(o, p)| Some((o, p?))).collect();
    let outs: Vec<_> = outputs
        .iter()
        .filter_map(|&(o, p)| Some((o, p?, resolved(p?))))
        .collect();
    for (i, (opt, path, res)) in outs.iter().enumerate() {
        let Some(res) = res else { continue };
        if let Some((other, _, _)) = outs[..i].iter().find(|(_, _, r)| r.as_ref() == Some(res)) {
            return Err(InputError::option(
                opt,
                format!(
                    "`{}` is also the file of {other}: each output needs its own file",
                    path.display()
                ),
            ));
        }
        if let Some((input, _)) = inputs
            .iter()
            .find(|(_, p)| resolved(p).as_ref() == Some(res))
        {
            return Err(InputError::option(
                opt,
                format!(
                    "`{}` is the input {input}: an output must not overwrite an input",
                    path.display()
                ),
            ));
        }
    }
    Ok(())
}

/// [`check_paths`] for a command that writes `--csv` and maybe `--plot` from `inputs`,
/// then the plot's format ([`crate::plot::check`]): what every such command refuses
/// before any work.
pub fn check_csv_plot(
    inputs: &[(&str, Option<&Path>)],
    csv: &Path,
    plot: Option<&Path>,
) -> Result<()> {
    check_paths(inputs, &[("--csv", Some(csv)), ("--plot", plot)])?;
    crate::plot::check("--plot", plot)
}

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
        let temp = temp_path(target, false, std::process::id())?;
        remove_stale_temps(target, false);
        register(&temp);
        let pending = Self {
            target: target.to_path_buf(),
            temp: Some(temp),
        };
        let temp = pending.temp_path().expect("not yet committed");
        let file = File::create(temp).with_context(|| {
            format!(
                "cannot create the output `{}` (writing to `{}` first)",
                target.display(),
                temp.display()
            )
        })?;
        Ok((pending, BufWriter::new(file)))
    }

    /// Reserve a temporary path for `target` that keeps its extension
    /// (`NAME.tmp-PID.EXT`), for writers that open the file themselves and pick the format
    /// from the extension (the PNG encoder). Nothing is created; commit with
    /// [`Self::commit_path`].
    pub fn reserve(target: &Path) -> Result<Self> {
        let temp = temp_path(target, true, std::process::id())?;
        remove_stale_temps(target, true);
        register(&temp);
        Ok(Self {
            target: target.to_path_buf(),
            temp: Some(temp),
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
        deregister(&temp);
        self.temp = None;
        Ok(())
    }

    /// Sync the temporary (written and closed by someone else, like a finalised
    /// `hound::WavWriter`) to disk, then rename it onto the target.
    pub fn commit_closed(self) -> Result<()> {
        let temp = self.temp.clone().expect("not yet committed");
        File::open(&temp)
            .and_then(|f| f.sync_all())
            .with_context(|| format!("cannot write `{}`", temp.display()))?;
        self.commit_path()
    }

    /// Flush and close `writer`, then rename the temporary onto the target.
    pub fn commit(self, writer: BufWriter<File>) -> Result<()> {
        let temp = self.temp.clone().expect("not yet committed");
        let file = writer
            .into_inner()
            .map_err(|e| e.into_error())
            .with_context(|| format!("cannot write `{}`", temp.display()))?;
        file.sync_all()
            .with_context(|| format!("cannot write `{}`", temp.display()))?;
        drop(file);
        self.commit_path()
    }
}

impl Drop for PendingFile {
    fn drop(&mut self) {
        if let Some(temp) = self.temp.take() {
            // NOTE: best effort; the error that got us here is the one worth reporting.
            let _ = std::fs::remove_file(&temp);
            deregister(&temp);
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
