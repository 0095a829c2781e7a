//! `cargo xtask`: Rosin's set-up, bundling, demo, test and install tasks.
//!
//! Run from anywhere in the workspace (the alias in `.cargo/config.toml` builds this crate
//! in release mode and runs it):
//!
//! ```text
//! cargo xtask setup                          install missing Debian/Ubuntu build packages
//! cargo xtask bundle rosin-plugin --release  build target/bundled/Rosin.{clap,vst3}
//! cargo xtask demo                           setup, build, bundle, render examples/demo.toml
//!                                            (and the phrase, once the Player is in)
//! cargo xtask phrase-midi                    regenerate examples/phrase.mid from phrase.toml
//! cargo xtask finger-table                   recalibrate src/player/finger_table_data.rs
//! cargo xtask level-table                    remeasure src/player/level_table_data.rs
//! cargo xtask test [ARGS]                    setup, bundle, cargo test --workspace [ARGS],
//!                                            then the Python package's tests (pytest)
//! cargo xtask install [--clap-dir D] [--vst3-dir D]
//!                                            bundle and copy into the user's plugin folders
//! ```
//!
//! `bundle` (and nice-plug's `bundle-universal`, `known-packages`) pass straight through to
//! `nice_plug_xtask`; the bundle names come from `bundler.toml`.

mod checks;
mod install;
mod python;
mod setup;

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use anyhow::{Context, Result, bail};

/// The plugin package, as `cargo xtask bundle` takes it.
const PLUGIN_PACKAGE: &str = "rosin-plugin";
/// The package of the `rosin` binary.
const STANDALONE_PACKAGE: &str = "rosin-standalone";
/// The standalone's binary name.
const STANDALONE_BINARY: &str = "rosin";
/// Bundle file stem, set for `rosin-plugin` in `bundler.toml`.
const BUNDLE_NAME: &str = "Rosin";
/// The score `cargo xtask demo` renders, relative to the workspace root.
const DEMO_SCORE: &str = "examples/demo.toml";
/// The WAV `cargo xtask demo` writes, relative to the workspace root.
const DEMO_WAV: &str = "demo.wav";
/// The demo's Guettler diagram, relative to the workspace root.
const DEMO_GUETTLER_PNG: &str = "demo-guettler.png";
/// Its cells.
const DEMO_GUETTLER_CSV: &str = "demo-guettler.csv";
/// The example phrase (a performed score and its MIDI form) and the WAVs `demo` renders
/// them to, relative to the workspace root.
const PHRASE_RENDERS: [(&str, &str); 2] = [
    ("examples/phrase.toml", "phrase.wav"),
    ("examples/phrase.mid", "phrase-mid.wav"),
];

const USAGE: &str = "\
Usage: cargo xtask <command>

Commands:
  setup                          install missing Debian/Ubuntu build packages (apt-get when
                                 root, otherwise print the sudo command and fail)
  bundle <package> [--release]   build and bundle a plugin (nice-plug-xtask); for Rosin:
                                 cargo xtask bundle rosin-plugin --release
  demo                           setup, release build, bundle CLAP + VST3 into target/bundled/,
                                 render examples/demo.toml to demo.wav
  figures                        regenerate examples/figures/ (PNG + CSV of the seed figures)
  phrase-midi                    regenerate examples/phrase.mid from examples/phrase.toml
  finger-table                   recalibrate the committed finger-correction table
  level-table                    remeasure the committed per-note level residual
  test [ARGS]                    setup, checks, bundle (debug), then cargo test --workspace
                                 [ARGS] (e.g. cargo xtask test -- --nocapture), then the
                                 Python package: venv in target/python-venv, maturin, pytest
                                 (skipped with a message when python3 is missing)
  checks                         the build's shape: the core's layers point one way, the
                                 plugin links no offline crate, and cargo doc --workspace
                                 --no-deps has no warning
  install [--clap-dir DIR] [--vst3-dir DIR]
                                 bundle (release) and copy Rosin.clap and Rosin.vst3 into the
                                 user's CLAP and VST3 folders (~/.clap and ~/.vst3 on Linux)
  help                           this text

Set ROSIN_SKIP_SETUP=1 to skip the system package check, ROSIN_SKIP_PYTHON=1 to skip the
Python package's tests.";

fn main() -> ExitCode {
    match dispatch() {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            // `{:#}` prints the context chain on one line each, without a backtrace.
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}

/// Run the command named by the first argument.
fn dispatch() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let command = args.next();
    match command.as_deref() {
        Some("setup") => setup::run(),
        Some(cmd @ ("bundle" | "bundle-universal" | "known-packages")) => {
            let args = std::iter::once(cmd.to_owned()).chain(args);
            nice_plug_xtask::main_with_args("cargo xtask", args)
        }
        Some("demo") => demo(),
        Some("figures") => figures(),
        Some("phrase-midi") => phrase_midi(),
        Some("finger-table") => finger_table(),
        Some("level-table") => level_table(),
        Some("test") => test(args.collect()),
        Some("checks") => {
            let root = enter_workspace_root()?;
            checks::core_layers_point_down(&root.join("src"))?;
            checks::plugin_is_online_only(&cargo(), PLUGIN_PACKAGE)?;
            checks::docs_are_clean(&cargo())
        }
        Some("install") => install(args.collect()),
        Some("help" | "-h" | "--help") | None => {
            println!("{USAGE}");
            Ok(())
        }
        Some(other) => bail!("unknown command '{other}'\n\n{USAGE}"),
    }
}

/// `cargo xtask demo`: set up, build the plugin and the standalone in release mode, bundle
/// the plugin, and render the demo score with the standalone.
fn demo() -> Result<()> {
    let root = enter_workspace_root()?;
    let binary = release_build(&root)?;
    let score = root.join(DEMO_SCORE);
    if !score.is_file() {
        bail!(
            "demo: the demo score '{}' is missing (it comes with the offline renderer)",
            score.display()
        );
    }
    render_afresh(&root, &binary, DEMO_SCORE, DEMO_WAV)?;
    for (input, output) in PHRASE_RENDERS {
        render_afresh(&root, &binary, input, output)?;
    }
    // The demo string's Guettler diagram (README.md, "The two commands"): the D3 string
    // on the cello body, friction curve, a 16 × 16 grid of 0.25 s attacks.
    // A CSV left by a rosin before the metadata sidecar (no `.csv.json`) is not resumed
    // (rosin refuses it): recompute it (a few seconds).
    let demo_csv = root.join(DEMO_GUETTLER_CSV);
    let sidecar = root.join(format!("{DEMO_GUETTLER_CSV}.json"));
    if demo_csv.exists() && !sidecar.exists() {
        std::fs::remove_file(&demo_csv)
            .with_context(|| format!("removing old '{}'", demo_csv.display()))?;
    }
    run(Command::new(&binary).args([
        "guettler",
        "--strings",
        "cello",
        "--string",
        "D",
        "--body",
        "cello",
        "--friction",
        "friction-curve",
        "--beta",
        "0.1",
        "--accel",
        "0.25:4:16",
        "--force",
        "0.1:2:16",
        "--duration",
        "0.25",
        "--csv",
        DEMO_GUETTLER_CSV,
        "--plot",
        DEMO_GUETTLER_PNG,
    ]))?;
    println!("demo: wrote {DEMO_GUETTLER_PNG}");
    println!("demo: plugins in {}", bundled_dir(&root).display());
    Ok(())
}

/// Set up, build the plugin and the standalone in release mode and bundle the plugin; the
/// path of the release standalone.
fn release_build(root: &Path) -> Result<PathBuf> {
    setup::run()?;
    let release = [String::from("--release")];
    nice_plug_xtask::build(
        &[PLUGIN_PACKAGE.to_owned(), STANDALONE_PACKAGE.to_owned()],
        &release,
    )?;
    bundle_plugin(root, &release)?;
    let binary = target_dir(root).join("release").join(format!(
        "{STANDALONE_BINARY}{}",
        std::env::consts::EXE_SUFFIX
    ));
    if !binary.is_file() {
        bail!(
            "demo: the standalone binary '{}' is missing: `cargo build -p {STANDALONE_PACKAGE} \
             --release` did not produce it",
            binary.display()
        );
    }
    Ok(binary)
}

/// `rosin render INPUT -o OUTPUT` with the release `binary`, the old OUTPUT removed first
/// so that a stale file cannot pass for a new one.
fn render_afresh(root: &Path, binary: &Path, input: &str, output: &str) -> Result<()> {
    let wav = root.join(output);
    if wav.exists() {
        std::fs::remove_file(&wav).with_context(|| format!("removing old '{}'", wav.display()))?;
    }
    run(Command::new(binary)
        .arg("render")
        .arg(input)
        .arg("-o")
        .arg(output))?;
    if !wav.is_file() {
        bail!(
            "demo: `{STANDALONE_BINARY} render {input} -o {output}` succeeded but wrote no '{}'",
            wav.display()
        );
    }
    println!("demo: wrote {}", wav.display());
    Ok(())
}

/// `cargo xtask figures`: regenerate `examples/figures/` (PNG + CSV of the seed papers'
/// figures) with the release standalone.
fn figures() -> Result<()> {
    let _root = enter_workspace_root()?;
    run(Command::new(env!("CARGO")).args([
        "run",
        "-p",
        STANDALONE_PACKAGE,
        "--release",
        "--",
        "figures",
        "--out",
        "examples/figures",
    ]))?;
    println!("figures: wrote examples/figures/");
    Ok(())
}

/// `cargo xtask phrase-midi`: rewrite `examples/phrase.mid` from `examples/phrase.toml`
/// (the test that checks they match writes it when `ROSIN_WRITE_PHRASE_MID` is set).
fn phrase_midi() -> Result<()> {
    let _root = enter_workspace_root()?;
    run(Command::new(cargo())
        .env("ROSIN_WRITE_PHRASE_MID", "1")
        .args([
            "test",
            "-p",
            "rosin",
            "--test",
            "midi",
            "phrase_mid_is_generated",
        ]))?;
    println!("phrase-midi: wrote examples/phrase.mid");
    Ok(())
}

/// `cargo xtask finger-table`: recalibrate the committed finger-correction table,
/// `src/player/finger_table_data.rs` (the test that checks it writes it when
/// `ROSIN_WRITE_FINGER_TABLE` is set; all 432 keys in parallel, about 4.5 minutes of
/// measuring on the 2-core machine after the build).
fn finger_table() -> Result<()> {
    let _root = enter_workspace_root()?;
    run(Command::new(cargo())
        .env("ROSIN_WRITE_FINGER_TABLE", "1")
        .args([
            "test",
            "-p",
            "rosin",
            "--test",
            "finger_table",
            "the_table_is_generated_from_the_calibration",
            "--",
            "--nocapture",
        ]))?;
    // The generated source in the repository's format (the check compares values only).
    run(Command::new("rustfmt").args(["--edition", "2024", "src/player/finger_table_data.rs"]))?;
    println!("finger-table: wrote src/player/finger_table_data.rs");
    Ok(())
}

/// `cargo xtask level-table`: remeasure the committed per-note level residual,
/// `src/player/level_table_data.rs` (the test that checks it writes it when
/// `ROSIN_WRITE_LEVEL_TABLE` is set; six rounds of 46 notes through the player, a minute
/// or two).
fn level_table() -> Result<()> {
    let _root = enter_workspace_root()?;
    run(Command::new(cargo())
        .env("ROSIN_WRITE_LEVEL_TABLE", "1")
        .args([
            "test",
            "-p",
            "rosin",
            "--test",
            "level_table",
            "the_residual_applies_to_the_default_instrument_only",
            "--",
            "--nocapture",
        ]))?;
    run(Command::new("rustfmt").args(["--edition", "2024", "src/player/level_table_data.rs"]))?;
    println!("level-table: wrote src/player/level_table_data.rs");
    Ok(())
}

/// `cargo xtask test`: set up, bundle the plugin in debug (the host tests load it from
/// `target/bundled/`; debug keeps nice-plug's `assert_process_allocs` armed inside the
/// host), then run the whole test suite with `extra_args` appended.
fn test(extra_args: Vec<String>) -> Result<()> {
    let root = enter_workspace_root()?;
    setup::run()?;
    checks::core_layers_point_down(&root.join("src"))?;
    checks::plugin_is_online_only(&cargo(), PLUGIN_PACKAGE)?;
    bundle_plugin(&root, &[])?;
    let tests = run(Command::new(cargo())
        .args(["test", "--workspace"])
        .args(&extra_args));
    // The Python package (python/, its own cargo workspace) against the CLI just built,
    // and the documentation: both run even when a Rust test failed, so one run reports
    // everything; the first failure is the result.
    let python = python::test(&root, &target_dir(&root));
    let docs = checks::docs_are_clean(&cargo());
    tests.and(python).and(docs)
}

/// `cargo xtask install`: bundle the release plugin and copy it into the plugin folders.
fn install(args: Vec<String>) -> Result<()> {
    let (mut clap_dir, mut vst3_dir) = (None, None);
    let mut args = args.into_iter();
    while let Some(arg) = args.next() {
        let slot = match arg.as_str() {
            "--clap-dir" => &mut clap_dir,
            "--vst3-dir" => &mut vst3_dir,
            _ => bail!("install: unknown argument '{arg}'\n\n{USAGE}"),
        };
        let dir = args
            .next()
            .with_context(|| format!("{arg} needs a directory"))?;
        *slot = Some(PathBuf::from(dir));
    }
    let dirs = match (clap_dir, vst3_dir) {
        (Some(clap), Some(vst3)) => install::PluginDirs { clap, vst3 },
        (clap, vst3) => {
            let user = install::PluginDirs::for_this_user()?;
            install::PluginDirs {
                clap: clap.unwrap_or(user.clap),
                vst3: vst3.unwrap_or(user.vst3),
            }
        }
    };
    let root = enter_workspace_root()?;
    bundle_plugin(&root, &[String::from("--release")])?;
    install::copy_bundles(&bundled_dir(&root), BUNDLE_NAME, &dirs)
}

/// Build and bundle the plugin with the given `cargo build` arguments. Expects the current
/// directory to be the workspace root (nice-plug-xtask reads `bundler.toml` from there).
fn bundle_plugin(root: &Path, cargo_args: &[String]) -> Result<()> {
    nice_plug_xtask::build(&[PLUGIN_PACKAGE.to_owned()], cargo_args)?;
    nice_plug_xtask::bundle(&target_dir(root), PLUGIN_PACKAGE, cargo_args, false)
}

/// The workspace root: the parent of this crate's directory.
fn workspace_root() -> PathBuf {
    // `cargo run` sets CARGO_MANIFEST_DIR at run time too; the compile-time value is the
    // fallback for running the binary by hand.
    let manifest_dir = std::env::var_os("CARGO_MANIFEST_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")));
    manifest_dir
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or(manifest_dir)
}

/// Change into the workspace root and return it.
fn enter_workspace_root() -> Result<PathBuf> {
    let root = workspace_root();
    std::env::set_current_dir(&root)
        .with_context(|| format!("cannot change into the workspace root '{}'", root.display()))?;
    Ok(root)
}

/// Cargo's target directory: `$CARGO_TARGET_DIR`, else `target/` in the workspace root.
fn target_dir(root: &Path) -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) => root.join(dir),
        None => root.join("target"),
    }
}

/// Where nice-plug-xtask writes the bundles.
fn bundled_dir(root: &Path) -> PathBuf {
    target_dir(root).join("bundled")
}

/// The cargo that runs us (`$CARGO`), else `cargo` from the `PATH`.
fn cargo() -> OsString {
    std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into())
}

/// Run `command`, failing unless it exits successfully.
fn run(command: &mut Command) -> Result<()> {
    let shown = format!("{command:?}");
    let status = command
        .status()
        .with_context(|| format!("could not start {shown}"))?;
    if !status.success() {
        bail!("{shown} failed ({status})");
    }
    Ok(())
}
