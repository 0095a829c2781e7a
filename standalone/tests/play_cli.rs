//! `rosin play` on nice-plug's dummy backend (no audio hardware): it starts, keeps running
//! for a few seconds, and exits cleanly (status 0) on SIGINT, as Ctrl-C does live.

mod support;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
#[cfg(unix)]
fn play_on_the_dummy_backend_runs_and_stops_cleanly_on_sigint() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rosin"))
        .args([
            "play",
            "--backend",
            "dummy",
            "--sample-rate",
            "48000",
            "--period-size",
            "256",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting rosin play");
    std::thread::sleep(Duration::from_secs(3));
    assert!(
        child.try_wait().unwrap().is_none(),
        "rosin play exited early: {:?}",
        child.wait_with_output().unwrap()
    );
    assert!(
        support::signal(&child, "-INT")
            .expect("running kill")
            .success()
    );
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(10) {
            child.kill().unwrap();
            panic!("rosin play did not stop within 10 s of SIGINT");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "exit {:?}\n{stderr}",
        output.status
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn play_help_lists_the_backend_flags() {
    let output = Command::new(env!("CARGO_BIN_EXE_rosin"))
        .args(["play", "--help"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&output.stdout);
    for flag in [
        "--no-gui",
        "--backend",
        "--sample-rate",
        "--period-size",
        "--midi-input",
        "--output-device",
    ] {
        assert!(
            text.contains(flag),
            "{flag} missing from `rosin play --help`:\n{text}"
        );
    }
}
