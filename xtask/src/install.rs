//! `cargo xtask install`: copy the bundles into the user's CLAP and VST3 folders.
//!
//! The per-user folders hosts scan (CLAP: `clap/entry.h` of the CLAP headers; VST3:
//! Steinberg's "Plug-in Locations"):
//!
//! | system  | CLAP                                   | VST3                                   |
//! |---------|----------------------------------------|----------------------------------------|
//! | Linux   | `~/.clap`                              | `~/.vst3`                              |
//! | macOS   | `~/Library/Audio/Plug-Ins/CLAP`        | `~/Library/Audio/Plug-Ins/VST3`        |
//! | Windows | `%LOCALAPPDATA%\Programs\Common\CLAP`  | `%LOCALAPPDATA%\Programs\Common\VST3`  |
//!
//! System-wide folders (`/usr/lib/clap`, `/usr/lib/vst3`; `/Library/Audio/Plug-Ins/...`;
//! `C:\Program Files\Common Files\CLAP` and `...\VST3`) need administrator rights and are
//! not written here; pass them with `--clap-dir`/`--vst3-dir` if you want them.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// Where the bundles go.
#[derive(Debug, Clone)]
pub struct PluginDirs {
    /// Folder receiving `<name>.clap`.
    pub clap: PathBuf,
    /// Folder receiving `<name>.vst3`.
    pub vst3: PathBuf,
}

impl PluginDirs {
    /// The current user's standard folders on this system.
    pub fn for_this_user() -> Result<Self> {
        if cfg!(target_os = "windows") {
            let local = env_dir("LOCALAPPDATA")?.join("Programs").join("Common");
            Ok(Self {
                clap: local.join("CLAP"),
                vst3: local.join("VST3"),
            })
        } else if cfg!(target_os = "macos") {
            let plug_ins = env_dir("HOME")?.join("Library/Audio/Plug-Ins");
            Ok(Self {
                clap: plug_ins.join("CLAP"),
                vst3: plug_ins.join("VST3"),
            })
        } else {
            let home = env_dir("HOME")?;
            Ok(Self {
                clap: home.join(".clap"),
                vst3: home.join(".vst3"),
            })
        }
    }
}

/// Copy `<bundled>/<name>.clap` and `<bundled>/<name>.vst3` into `dirs`, replacing any
/// previous copies. A bundle is a file (CLAP on Linux and Windows) or a folder.
pub fn copy_bundles(bundled: &Path, name: &str, dirs: &PluginDirs) -> Result<()> {
    for (extension, dest_dir) in [("clap", &dirs.clap), ("vst3", &dirs.vst3)] {
        let source = bundled.join(format!("{name}.{extension}"));
        if !source.exists() {
            bail!(
                "install: '{}' is missing; `cargo xtask bundle rosin-plugin --release` makes it",
                source.display()
            );
        }
        let dest = dest_dir.join(format!("{name}.{extension}"));
        fs::create_dir_all(dest_dir)
            .with_context(|| format!("install: cannot create '{}'", dest_dir.display()))?;
        remove_any(&dest)?;
        copy_recursive(&source, &dest)?;
        println!("install: {} -> {}", source.display(), dest.display());
    }
    Ok(())
}

/// Remove `path`, file or folder, if it exists.
fn remove_any(path: &Path) -> Result<()> {
    let Ok(meta) = fs::symlink_metadata(path) else {
        return Ok(());
    };
    let removed = if meta.is_dir() {
        fs::remove_dir_all(path)
    } else {
        fs::remove_file(path)
    };
    removed.with_context(|| format!("install: cannot remove old '{}'", path.display()))
}

/// Copy a file, or a folder with everything in it.
fn copy_recursive(source: &Path, dest: &Path) -> Result<()> {
    if source.is_dir() {
        fs::create_dir_all(dest)
            .with_context(|| format!("install: cannot create '{}'", dest.display()))?;
        let entries = fs::read_dir(source)
            .with_context(|| format!("install: cannot read '{}'", source.display()))?;
        for entry in entries {
            let entry = entry?;
            copy_recursive(&entry.path(), &dest.join(entry.file_name()))?;
        }
    } else {
        fs::copy(source, dest).with_context(|| {
            format!(
                "install: cannot copy '{}' to '{}'",
                source.display(),
                dest.display()
            )
        })?;
    }
    Ok(())
}

/// A folder from the environment variable `var`.
fn env_dir(var: &str) -> Result<PathBuf> {
    match std::env::var_os(var) {
        Some(dir) if !dir.is_empty() => Ok(PathBuf::from(dir)),
        _ => bail!("install: ${var} is not set; pass --clap-dir and --vst3-dir"),
    }
}
