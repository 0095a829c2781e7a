//! `rosin render` and the studies refuse bad output paths and oversized inputs before any
//! work (exit 2, nothing written, an existing file untouched), and a render stopped by
//! SIGINT or SIGTERM, or killed outright, leaves no temporary behind (issue 14).

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod support;
use support::{ROSIN, files_in, rosin};

fn scratch(name: &str) -> PathBuf {
    support::scratch("render_outputs", name)
}

/// A research score of `duration_s` at 48 kHz, written to `dir/score.toml`.
fn score(dir: &Path, duration_s: f64) -> PathBuf {
    let path = dir.join("score.toml");
    fs::write(
        &path,
        format!(
            "duration_s = {duration_s}\n[[notes]]\nstart_s = 0.0\nend_s = {duration_s}\n\
             pitch = \"D3\"\n[controls]\nbow_force_n = 0.8\n"
        ),
    )
    .unwrap();
    path
}

fn assert_malformed(out: &Output, needle: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(needle), "{stderr}");
}

#[test]
fn the_same_file_for_two_outputs_is_refused_and_left_alone() {
    let dir = scratch("same");
    let score = score(&dir, 0.2);
    let x = dir.join("x");
    fs::write(&x, "earlier").unwrap();
    // The same file spelled two ways.
    let other = dir.join(".").join("x");
    let out = rosin(&[
        "render".as_ref(),
        score.as_os_str(),
        "-o".as_ref(),
        x.as_os_str(),
        "--probes".as_ref(),
        other.as_os_str(),
    ]);
    assert_malformed(&out, "--probes");
    assert_eq!(fs::read_to_string(&x).unwrap(), "earlier");
    assert_eq!(files_in(&dir), ["score.toml", "x"]);
}

#[test]
fn an_output_over_an_input_is_refused() {
    let dir = scratch("input");
    let score = score(&dir, 0.2);
    let text = fs::read_to_string(&score).unwrap();
    for flag in ["-o", "--probes"] {
        let wav = dir.join("out.wav");
        let mut args = vec!["render".as_ref(), score.as_os_str()];
        if flag == "-o" {
            args.extend(["-o".as_ref(), score.as_os_str()]);
        } else {
            args.extend([
                "-o".as_ref(),
                wav.as_os_str(),
                "--probes".as_ref(),
                score.as_os_str(),
            ]);
        }
        assert_malformed(&rosin(&args), "must not overwrite an input");
        assert_eq!(fs::read_to_string(&score).unwrap(), text);
        assert_eq!(files_in(&dir), ["score.toml"]);
    }
    // A study: `rosin merge` onto one of its shards.
    let shard = dir.join("shard.csv");
    fs::write(&shard, "a shard").unwrap();
    let out = rosin(&[
        "merge".as_ref(),
        shard.as_os_str(),
        "--csv".as_ref(),
        shard.as_os_str(),
    ]);
    assert_malformed(&out, "must not overwrite an input");
    assert_eq!(fs::read_to_string(&shard).unwrap(), "a shard");
    // And two study outputs in one file.
    let png = dir.join("both");
    let out = rosin(&[
        "qfactors".as_ref(),
        "--csv".as_ref(),
        png.as_os_str(),
        "--png".as_ref(),
        png.as_os_str(),
    ]);
    assert_malformed(&out, "each output needs its own file");
    assert!(!png.exists());
}

/// Over 16 MiB (a file, a device without a size, a MIDI file), or over 100 000 notes:
/// refused at once with exit 2, nothing written.
#[test]
fn oversized_inputs_are_refused_before_parsing() {
    let dir = scratch("big");
    let big = dir.join("big.toml");
    let file = fs::File::create(&big).unwrap();
    file.set_len((16 << 20) + 1).unwrap(); // sparse: no disk used
    drop(file);
    let zero_mid = dir.join("zero.mid");
    std::os::unix::fs::symlink("/dev/zero", &zero_mid).unwrap();
    let big_mid = dir.join("big.mid");
    fs::copy(&big, &big_mid).unwrap();
    let wav = dir.join("out.wav");
    for input in [big.as_path(), Path::new("/dev/zero"), &zero_mid, &big_mid] {
        let started = Instant::now();
        let out = rosin(&[
            "render".as_ref(),
            input.as_os_str(),
            "-o".as_ref(),
            wav.as_os_str(),
        ]);
        assert_malformed(&out, "larger than 16 MiB");
        assert!(started.elapsed() < Duration::from_secs(5), "{input:?}");
        assert!(!wav.exists());
    }
    // 100 001 notes in 3.6 MB.
    let mut text = String::from("duration_s = 600.0\n");
    for i in 0..100_001 {
        let t = i as f64 * 0.005;
        text.push_str(&format!(
            "[[notes]]\nstart_s = {t}\nend_s = {}\n",
            t + 0.004
        ));
    }
    text.push_str("[controls]\nbow_force_n = 0.8\n");
    let many = dir.join("many.toml");
    fs::write(&many, text).unwrap();
    let out = rosin(&[
        "render".as_ref(),
        many.as_os_str(),
        "-o".as_ref(),
        wav.as_os_str(),
    ]);
    assert_malformed(&out, "more than 100000 notes");
    // The line of the 100 001st `[[notes]]`: after the first line, three per note.
    assert_malformed(&out, "many.toml:300002");
    assert!(!wav.exists());
}

/// Start a 60 s render over an existing `out.wav`, wait for its temporary, send `sig`:
/// the process dies of it, the temporaries are gone, `out.wav` is as it was and no
/// probe file appears.
fn interrupted_render_leaves_nothing(name: &str, sig: &str) {
    let dir = scratch(name);
    let score = score(&dir, 60.0);
    let wav = dir.join("out.wav");
    fs::write(&wav, "earlier").unwrap();
    let mut child = Command::new(ROSIN)
        .arg("render")
        .arg(&score)
        .arg("-o")
        .arg(&wav)
        .arg("--probes")
        .arg(dir.join("out.csv"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let temp = dir.join(format!("out.wav.tmp-{}", child.id()));
    let started = Instant::now();
    while !temp.metadata().is_ok_and(|m| m.len() > 0) {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "no temporary appeared"
        );
        assert!(child.try_wait().unwrap().is_none(), "rosin ended early");
        std::thread::sleep(Duration::from_millis(10));
    }
    support::signal(&child, sig).unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "{status:?}");
    assert_eq!(files_in(&dir), ["out.wav", "score.toml"]);
    assert_eq!(fs::read_to_string(&wav).unwrap(), "earlier");
}

#[test]
fn sigterm_removes_the_temporaries() {
    interrupted_render_leaves_nothing("sigterm", "-TERM");
}

#[test]
fn sigint_removes_the_temporaries() {
    interrupted_render_leaves_nothing("sigint", "-INT");
}

/// Temporaries of `out.wav` and `out.csv` left by a dead process are removed by the next
/// render; those of a running process, of another file, or not of the exact pattern stay.
#[test]
fn stale_temporaries_of_dead_processes_are_removed() {
    let dir = scratch("stale");
    let score = score(&dir, 0.2);
    // No process has a PID above pid_max.
    let pid_max: u64 = fs::read_to_string("/proc/sys/kernel/pid_max")
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    let dead = pid_max + 1;
    let live = std::process::id();
    let stale = [format!("out.wav.tmp-{dead}"), format!("out.csv.tmp-{dead}")];
    let kept = [
        format!("out.wav.tmp-{live}"),
        format!("other.wav.tmp-{dead}"),
        format!("out.wav.tmp-{dead}x"),
        "out.wav.tmp-".to_owned(),
    ];
    for name in stale.iter().chain(&kept) {
        fs::write(dir.join(name), "left over").unwrap();
    }
    let out = rosin(&[
        "render".as_ref(),
        score.as_os_str(),
        "-o".as_ref(),
        dir.join("out.wav").as_os_str(),
        "--probes".as_ref(),
        dir.join("out.csv").as_os_str(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut expected: Vec<String> = kept.to_vec();
    expected.extend(["out.csv", "out.wav", "score.toml"].map(String::from));
    expected.sort();
    assert_eq!(files_in(&dir), expected);
}
