//! `rosin render` streams: its peak memory does not grow with the duration. The binary
//! itself renders a 2 s and a 20 s research score with probes and `--normalize` (the
//! second pass over the WAV), and the peak resident set of each child, read with `wait4`
//! (it counts every thread and every allocation of the process), is compared. Held in
//! memory as before issue 14, the 20 s render's audio and probes alone took about 40 MB.

#![cfg(target_os = "linux")]

use std::fs;
use std::path::Path;
use std::process::Command;

mod support;

/// Peak RSS of `rosin render SCORE -o out.wav --probes out.csv --normalize`, bytes.
fn peak_rss(dir: &Path, duration_s: f64) -> u64 {
    let score = dir.join(format!("s{duration_s}.toml"));
    fs::write(
        &score,
        format!(
            "sample_rate = 44100\nduration_s = {duration_s}\n\
             [instrument]\nfriction = \"friction-curve\"\n\
             [[notes]]\nstart_s = 0.0\nend_s = {duration_s}\npitch = \"D3\"\n\
             [controls]\nbow_force_n = 0.8\n"
        ),
    )
    .unwrap();
    #[expect(clippy::zombie_processes, reason = "reaped by wait4 below")]
    let child = Command::new(support::ROSIN)
        .arg("render")
        .arg(&score)
        .arg("-o")
        .arg(dir.join("out.wav"))
        .arg("--probes")
        .arg(dir.join("out.csv"))
        .arg("--normalize")
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("run rosin");
    let mut status = 0;
    // SAFETY: `rusage` is plain data, zero is a valid value; `wait4` fills it for our child.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: waits for the child just spawned (not reaped elsewhere: `child` is dropped
    // without `wait`), with valid pointers to `status` and `usage`.
    let pid = unsafe { libc::wait4(child.id() as libc::pid_t, &mut status, 0, &mut usage) };
    assert_eq!(pid, child.id() as libc::pid_t, "wait4");
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "rosin render {duration_s} s failed: status {status}"
    );
    let len = hound::WavReader::open(dir.join("out.wav")).unwrap().len();
    assert_eq!(len as f64, (duration_s * 44_100.0).round());
    usage.ru_maxrss as u64 * 1024 // kB on Linux
}

/// Ten times the duration: the same peak within 512 kB (about 30 ms of audio and probes
/// held in memory).
#[test]
fn peak_memory_does_not_grow_with_the_duration() {
    let dir = support::scratch("render_memory", "peak");
    let short = peak_rss(&dir, 2.0);
    let long = peak_rss(&dir, 20.0);
    assert!(
        long < short + (512 << 10),
        "peak RSS: 2 s {} kB, 20 s {} kB",
        short >> 10,
        long >> 10
    );
}
