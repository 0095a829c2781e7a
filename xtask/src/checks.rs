//! Checks of the build's shape that `cargo xtask test` runs beside the test suite.

use std::process::Command;

use anyhow::{Context, Result, bail};

mod layers;

pub use layers::core_layers_point_down;

/// Crates of the core's `offline` feature (scores, MIDI files, WAV, the parallel studies)
/// that the plugin must not link (ARCHITECTURE.md, "Layers of the core"). serde is not in
/// the list: nice-plug itself uses it for the plugin's state.
pub const OFFLINE_CRATES: [&str; 4] = ["toml", "rayon", "hound", "midly"];

/// Fail if the plugin's normal (non-dev) dependency tree holds an offline crate, or builds
/// the core with its `offline` feature.
pub fn plugin_is_online_only(cargo: &std::ffi::OsStr, plugin_package: &str) -> Result<()> {
    let tree = |edges: &str, extra: &[&str]| -> Result<String> {
        let out = Command::new(cargo)
            .args([
                "tree",
                "-p",
                plugin_package,
                "-e",
                edges,
                "--prefix",
                "none",
            ])
            .args(extra)
            .output()
            .context("cannot run cargo tree")?;
        if !out.status.success() {
            bail!(
                "cargo tree failed: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        Ok(String::from_utf8_lossy(&out.stdout).into_owned())
    };
    let crates = tree("normal", &[])?;
    let linked: Vec<&str> = OFFLINE_CRATES
        .into_iter()
        .filter(|name| {
            crates
                .lines()
                .any(|line| line.split_whitespace().next() == Some(*name))
        })
        .collect();
    if !linked.is_empty() {
        bail!(
            "{plugin_package} links the offline crates {linked:?} (build the core with default-features = false)"
        );
    }
    let features = tree("features,normal", &["-i", "rosin"])?;
    if features.contains("rosin feature \"offline\"") {
        bail!("{plugin_package} builds the core with its offline feature");
    }
    println!(
        "checks: {plugin_package} links none of {OFFLINE_CRATES:?}, core built without `offline`"
    );
    Ok(())
}

/// Fail unless the workspace's documentation builds without a warning (`cargo doc
/// --workspace --no-deps` with `-D warnings`): every intra-doc link resolves, and the
/// bracketed source tags of docs/physics.md are written `` `[ENG]` `` in doc comments.
pub fn docs_are_clean(cargo: &std::ffi::OsStr) -> Result<()> {
    let status = Command::new(cargo)
        .args(["doc", "--workspace", "--no-deps"])
        .env("RUSTDOCFLAGS", "-D warnings")
        .status()
        .context("cannot run cargo doc")?;
    if !status.success() {
        bail!("cargo doc --workspace --no-deps has warnings (RUSTDOCFLAGS=-D warnings)");
    }
    println!("checks: cargo doc --workspace --no-deps is clean");
    Ok(())
}
