//! Integration tests of `rosin render`: run the built binary on good and malformed scores
//! and check the WAV, the probe CSV, the exit codes, the messages and that a failed run
//! leaves no file behind.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const ROSIN: &str = env!("CARGO_BIN_EXE_rosin");

/// A fresh, empty directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("render_cli-{name}"));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// The names of the files in `dir`, sorted.
fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn rosin(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(ROSIN).args(args).output().expect("run rosin")
}

/// `rosin render SCORE -o OUT.wav --probes OUT.csv [extra]` in `dir`.
fn render(dir: &Path, score: &Path, extra: &[&str]) -> Output {
    let wav = dir.join("out.wav");
    let csv = dir.join("out.csv");
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "render".as_ref(),
        score.as_os_str(),
        "-o".as_ref(),
        wav.as_os_str(),
        "--probes".as_ref(),
        csv.as_os_str(),
    ];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    rosin(&args)
}

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples")
        .join(name)
}

/// Check a WAV: mono 32-bit float at `rate`, `len` samples, all finite.
fn check_wav(path: &Path, rate: u32, len: usize) -> Vec<f32> {
    let reader = hound::WavReader::open(path).expect("a readable WAV");
    let spec = reader.spec();
    assert_eq!(spec.channels, 1);
    assert_eq!(spec.sample_rate, rate);
    assert_eq!(spec.bits_per_sample, 32);
    assert_eq!(spec.sample_format, hound::SampleFormat::Float);
    assert_eq!(reader.len() as usize, len);
    let samples: Vec<f32> = reader.into_samples::<f32>().map(|s| s.unwrap()).collect();
    assert!(samples.iter().all(|x| x.is_finite()));
    samples
}

/// Check the probe CSV: the header and one row per audio sample, times at 1/rate.
fn check_csv(path: &Path, rate: f64, len: usize) {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("time_s,bridge_force_n,bow_velocity_mps,friction_force_n,stuck,temperature_k")
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), len);
    for (i, row) in rows.iter().enumerate().step_by(997) {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells.len(), 6, "row {i}: {row}");
        let t: f64 = cells[0].parse().unwrap();
        assert!((t - i as f64 / rate).abs() < 1e-8, "row {i}: {row}");
        assert!(matches!(cells[4], "0" | "1"), "row {i}: {row}");
        for c in [1, 2, 3, 5] {
            assert!(
                cells[c].parse::<f64>().unwrap().is_finite(),
                "row {i}: {row}"
            );
        }
    }
}

#[test]
fn good_score_writes_wav_and_probes() {
    let dir = scratch("good");
    let score = dir.join("score.toml");
    fs::write(
        &score,
        "sample_rate = 44100\nduration_s = 0.5\n\
         [[notes]]\nstart_s = 0.0\nend_s = 0.5\npitch = \"D3\"\n",
    )
    .unwrap();
    let out = render(&dir, &score, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let audio = check_wav(&dir.join("out.wav"), 44_100, 22_050);
    check_csv(&dir.join("out.csv"), 44_100.0, 22_050);
    // The bowed D3 sounds: the bridge force of Helmholtz motion at 0.8 N, 0.1 m/s, β 0.1
    // (J ≈ 1.1 N) gives a peak of order 0.25 × 0.5 N.
    let peak = audio.iter().fold(0.0f32, |m, x| m.max(x.abs()));
    assert!(peak > 0.05 && peak < 1.0, "peak {peak}");
    // Only the score and the two outputs: no temporaries left.
    assert_eq!(files_in(&dir), ["out.csv", "out.wav", "score.toml"]);
}

#[test]
fn wav_length_is_duration_times_rate() {
    // helmholtz_d3: 1 s at 48 kHz; demo: 4.2 s at 48 kHz.
    for (name, len) in [("helmholtz_d3.toml", 48_000), ("demo.toml", 201_600)] {
        let dir = scratch(&format!("len-{name}"));
        let out = render(&dir, &example(name), &[]);
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        check_wav(&dir.join("out.wav"), 48_000, len);
        check_csv(&dir.join("out.csv"), 48_000.0, len);
    }
}

#[test]
fn normalize_keeps_the_peak_at_or_below_minus_1_dbfs() {
    let dir = scratch("normalize");
    let out = render(&dir, &example("helmholtz_d3.toml"), &["--normalize"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let samples = check_wav(&dir.join("out.wav"), 48_000, 48_000);
    let peak = samples.iter().fold(0.0_f32, |m, x| m.max(x.abs()));
    // Silence (the renderer stub) stays silent; a real render peaks at −1 dBFS.
    assert!(
        peak == 0.0 || (20.0 * peak.log10() + 1.0).abs() < 1e-3,
        "peak {peak}"
    );
}

#[test]
fn wav_only_without_probes() {
    let dir = scratch("wav-only");
    let wav = dir.join("only.wav");
    let out = rosin(&[
        "render".as_ref(),
        example("helmholtz_d3.toml").as_os_str(),
        "-o".as_ref(),
        wav.as_os_str(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(files_in(&dir), ["only.wav"]);
}

/// One malformed-score case: the score text, the line and the key the message must name.
struct Bad {
    name: &'static str,
    text: &'static str,
    line: usize,
    key: &'static str,
}

const BAD: &[Bad] = &[
    Bad {
        name: "unknown_key",
        text: "duration_s = 1.0\n[instrument]\nbody = \"rigid\"\ncolor = \"red\"\n",
        line: 4,
        key: "instrument.color",
    },
    Bad {
        name: "wrong_type",
        text: "duration_s = 1.0\n[instrument]\nstiffness = \"yes\"\n",
        line: 3,
        key: "instrument.stiffness",
    },
    Bad {
        name: "out_of_range",
        text: "duration_s = 1.0\n[controls]\nbow_force_n = 25.0\n",
        line: 3,
        key: "controls.bow_force_n",
    },
    Bad {
        name: "unknown_preset",
        text: "duration_s = 1.0\n[instrument]\nbody = \"guitar\"\n",
        line: 3,
        key: "instrument.body",
    },
    Bad {
        name: "unknown_friction_model",
        text: "duration_s = 1.0\n[instrument]\nfriction = \"thermal-magic\"\n",
        line: 3,
        key: "instrument.friction",
    },
    Bad {
        name: "pitch_below_string",
        text: "duration_s = 1.0\n\n[[notes]]\nstart_s = 0.0\nend_s = 1.0\npitch = \"C3\"\nstring = \"D\"\n",
        line: 6,
        key: "notes[0].pitch",
    },
    Bad {
        name: "bad_lane",
        text: "duration_s = 1.0\n[controls]\nbeta = [\n  [0.0, 0.1],\n  [0.0, 0.2],\n]\n",
        line: 5,
        key: "controls.beta",
    },
    Bad {
        name: "overlapping_notes",
        text: "duration_s = 2.0\n[[notes]]\nstart_s = 0.0\nend_s = 1.0\npitch = \"D3\"\n\
               [[notes]]\nstart_s = 0.5\nend_s = 1.5\npitch = \"E3\"\n",
        line: 7,
        key: "notes[1].start_s",
    },
    Bad {
        name: "syntax_error",
        text: "duration_s = 1.0\nsample_rate = 48000 Hz\n",
        line: 2,
        key: "sample_rate",
    },
    Bad {
        name: "missing_duration",
        text: "sample_rate = 48000\n",
        line: 1,
        key: "duration_s",
    },
];

#[test]
fn malformed_scores_exit_2_with_file_line_key_and_write_nothing() {
    for bad in BAD {
        let dir = scratch(&format!("bad-{}", bad.name));
        let file_name = format!("{}.toml", bad.name);
        let score = dir.join(&file_name);
        fs::write(&score, bad.text).unwrap();
        let out = render(&dir, &score, &["--normalize"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{}: {stderr}", bad.name);
        assert!(stderr.contains(&file_name), "{}: {stderr}", bad.name);
        assert!(
            stderr.contains(&format!(":{}:", bad.line)),
            "{}: {stderr}",
            bad.name
        );
        assert!(
            stderr.contains(&format!("`{}`", bad.key)),
            "{}: {stderr}",
            bad.name
        );
        assert_eq!(
            files_in(&dir),
            [file_name],
            "{}: output left behind",
            bad.name
        );
    }
}

#[test]
fn malformed_score_keeps_an_existing_output() {
    // A failed render must not touch (truncate, replace) a previous output.
    let dir = scratch("keep-old");
    fs::write(dir.join("out.wav"), b"old").unwrap();
    let score = dir.join("bad.toml");
    fs::write(&score, "duration_s = -1\n").unwrap();
    let out = render(&dir, &score, &[]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(fs::read(dir.join("out.wav")).unwrap(), b"old");
    assert_eq!(files_in(&dir), ["bad.toml", "out.wav"]);
}

#[test]
fn non_utf8_score_is_malformed() {
    let dir = scratch("non-utf8");
    let score = dir.join("latin1.toml");
    fs::write(&score, b"duration_s = 1.0\n# caf\xe9\n").unwrap();
    let out = render(&dir, &score, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("latin1.toml:2:"), "{stderr}");
    assert_eq!(files_in(&dir), ["latin1.toml"]);
}

#[test]
fn missing_score_is_an_io_error() {
    let dir = scratch("missing");
    let out = render(&dir, &dir.join("nope.toml"), &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("nope.toml") && stderr.contains("cannot read"),
        "{stderr}"
    );
    assert!(files_in(&dir).is_empty());
}

#[test]
fn unwritable_output_is_an_io_error() {
    let dir = scratch("unwritable");
    let wav = dir.join("no-such-dir").join("out.wav");
    let out = rosin(&[
        "render".as_ref(),
        example("helmholtz_d3.toml").as_os_str(),
        "-o".as_ref(),
        wav.as_os_str(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("out.wav"), "{stderr}");
    assert!(files_in(&dir).is_empty());
}

#[test]
fn failing_probes_leave_no_wav() {
    // The WAV is only renamed into place once the CSV has been written too.
    let dir = scratch("probes-fail");
    let wav = dir.join("out.wav");
    let csv = dir.join("no-such-dir").join("out.csv");
    let out = rosin(&[
        "render".as_ref(),
        example("helmholtz_d3.toml").as_os_str(),
        "-o".as_ref(),
        wav.as_os_str(),
        "--probes".as_ref(),
        csv.as_os_str(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(files_in(&dir).is_empty(), "{:?}", files_in(&dir));
}
