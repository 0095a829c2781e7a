//! `cargo xtask setup`: check for and install the system packages the build links against.
//!
//! Besides the build's libraries this covers the programs the tests start: `jackd` (the
//! JACK test of `rosin play`) and `Xvfb`, and STK for the comparison bench.
//!
//! Debian/Ubuntu only: packages are checked with `dpkg-query` and installed with
//! `apt-get install -y` when running as root; otherwise the exact `sudo apt-get install`
//! command is printed and setup fails. On other systems the list is printed as a hint and
//! setup succeeds (the build itself will say what is missing).

use std::process::{Command, Stdio};

use anyhow::{Context, Result, bail};

/// One system dependency of the build.
struct Requirement {
    /// Debian packages, any one of which satisfies the requirement; the first is installed.
    packages: &'static [&'static str],
    /// What needs it, for the messages.
    why: &'static str,
}

/// Everything the workspace and its tests need from the system besides the Rust toolchain
/// and a C linker (`cc`, which the toolchain itself needs to link this program).
///
/// NOTE: the plugin alone (nice-plug's default features: `vst3`, `editor`,
/// `tracing-subscriber`) links no system library at all: its egui editor's baseview loads
/// libX11, libX11-xcb, libxcb and libGL with `dlopen` when a window opens, so the build
/// needs no X11/GL headers. Those runtime libraries (libx11-6, libx11-xcb1, libgl1 with
/// Mesa's libglx-mesa0 and libgl1-mesa-dri) come with every desktop, and with `xvfb` below
/// for the test that opens the window. ALSA and JACK are for nice-plug's `standalone` host
/// (cpal's ALSA backend, `jack-sys`, which finds libjack with pkg-config at build time).
const REQUIREMENTS: &[Requirement] = &[
    Requirement {
        packages: &["pkg-config"],
        why: "lets the -sys crates (alsa-sys, jack-sys) find their C libraries",
    },
    Requirement {
        packages: &["libasound2-dev"],
        why: "ALSA: cpal's Linux audio backend and midir's MIDI input (the standalone)",
    },
    Requirement {
        // jack1's headers (libjack-dev) work as well and conflict with jackd2's.
        packages: &["libjack-jackd2-dev", "libjack-dev"],
        why: "JACK: jack-sys, the standalone's JACK backend",
    },
    Requirement {
        // jack1's server (jackd1) provides `jackd` as well; it goes with libjack-dev.
        packages: &["jackd2", "jackd1"],
        why: "jackd: the JACK server standalone/tests/play_jack.rs starts (`-d dummy`)",
    },
    Requirement {
        packages: &["libstk-dev"],
        why: "STK 4.6 (headers, -lstk): benches/versus_stk.rs times stk::Bowed beside Rosin \
              (only that bench; it skips STK with a message when missing)",
    },
    Requirement {
        packages: &["xvfb"],
        why: "Xvfb: the virtual X display standalone/tests/play_editor.rs opens the editor on \
              (pulls in the X11 and Mesa OpenGL libraries the window loads)",
    },
];

/// Environment variable that skips the check (for systems managed another way).
const SKIP_ENV: &str = "ROSIN_SKIP_SETUP";

/// Check the system packages and install the missing ones if we can.
pub fn run() -> Result<()> {
    if std::env::var_os(SKIP_ENV).is_some_and(|v| !v.is_empty() && v != "0") {
        println!("setup: skipped ({SKIP_ENV} is set)");
        return Ok(());
    }
    if !cfg!(target_os = "linux") {
        println!("setup: nothing to install on this system");
        return Ok(());
    }
    if !have_command("dpkg-query") {
        println!(
            "setup: not a Debian/Ubuntu system (no dpkg-query); make sure the equivalents of \
             these are installed:"
        );
        print_requirements();
        return Ok(());
    }

    let missing = missing_packages()?;
    if missing.is_empty() {
        println!("setup: all system packages present");
        return Ok(());
    }
    let list = missing.join(" ");
    if !is_root() {
        println!("setup: the build needs these system packages:");
        print_requirements();
        bail!(
            "setup: missing system packages: {list}\n\
             Install them with:\n\n    sudo apt-get install -y {list}\n\n\
             then run the command again (or set {SKIP_ENV}=1 to skip this check)."
        );
    }

    println!("setup: installing {list}");
    // A fresh machine has no package lists; a failed update (offline) may still leave
    // usable ones, so go on and let the install decide.
    if let Err(err) = apt_get(&["update"]) {
        eprintln!("setup: warning: {err:#}");
    }
    let mut install_args = vec!["install", "-y", "--no-install-recommends"];
    install_args.extend(missing.iter().copied());
    apt_get(&install_args)?;

    let still_missing = missing_packages()?;
    if !still_missing.is_empty() {
        bail!(
            "setup: apt-get finished but these are still missing: {}",
            still_missing.join(" ")
        );
    }
    println!("setup: installed {list}");
    Ok(())
}

/// For each requirement with no installed package, the package to install.
fn missing_packages() -> Result<Vec<&'static str>> {
    let mut missing = Vec::new();
    for requirement in REQUIREMENTS {
        let mut satisfied = false;
        for package in requirement.packages {
            if is_installed(package)? {
                satisfied = true;
                break;
            }
        }
        if !satisfied {
            missing.push(requirement.packages[0]);
        }
    }
    Ok(missing)
}

/// Whether the Debian package `package` is installed, from `dpkg-query`.
fn is_installed(package: &str) -> Result<bool> {
    let output = Command::new("dpkg-query")
        .args(["--show", "--showformat=${Status}", package])
        .stderr(Stdio::null())
        .output()
        .context("could not run dpkg-query")?;
    // Unknown packages make dpkg-query fail; installed ones read "install ok installed".
    Ok(output.status.success() && String::from_utf8_lossy(&output.stdout).ends_with(" installed"))
}

/// Run `apt-get` non-interactively with `args`.
fn apt_get(args: &[&str]) -> Result<()> {
    let status = Command::new("apt-get")
        .args(args)
        .env("DEBIAN_FRONTEND", "noninteractive")
        .status()
        .context("could not run apt-get")?;
    if !status.success() {
        bail!("`apt-get {}` failed ({status})", args.join(" "));
    }
    Ok(())
}

/// Whether we run as root (`id -u` prints 0).
fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|out| out.status.success() && String::from_utf8_lossy(&out.stdout).trim() == "0")
}

/// Whether `command` can be started from the `PATH`.
fn have_command(command: &str) -> bool {
    Command::new(command)
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok()
}

fn print_requirements() {
    for requirement in REQUIREMENTS {
        println!(
            "  {:<33} {}",
            requirement.packages.join(" | "),
            requirement.why
        );
    }
}
