//! Integration tests of `rosin render`: run the built binary on good and malformed scores
//! and check the WAV, the probe CSV, the exit codes, the messages and that a failed run
//! leaves no file behind.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Output;

mod support;
use support::{files_in, rosin};

/// A fresh, empty directory for one test.
fn scratch(name: &str) -> PathBuf {
    support::scratch("render_cli", name)
}

/// `rosin render SCORE -o OUT.wav --probes OUT.csv [extra]` in `dir`.
/// The command succeeded (its stderr shown when not).
fn assert_success(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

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

/// Check the probe CSV: the header and one row per audio sample, times at 1/rate; the
/// temperature a number with a thermal friction law (`thermal`), else an empty field.
fn check_csv(path: &Path, rate: f64, len: usize, thermal: bool) {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(
            "time_s,bridge_force_n,string_velocity_at_bow_mps,friction_force_n,stuck,temperature_k"
        )
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), len);
    for (i, row) in rows.iter().enumerate().step_by(997) {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells.len(), 6, "row {i}: {row}");
        let t: f64 = cells[0].parse().unwrap();
        assert!((t - i as f64 / rate).abs() < 1e-8, "row {i}: {row}");
        assert!(matches!(cells[4], "0" | "1"), "row {i}: {row}");
        for c in [1, 2, 3] {
            assert!(
                cells[c].parse::<f64>().unwrap().is_finite(),
                "row {i}: {row}"
            );
        }
        if thermal {
            assert!(
                cells[5].parse::<f64>().unwrap().is_finite(),
                "row {i}: {row}"
            );
        } else {
            assert_eq!(cells[5], "", "row {i}: {row}");
        }
    }
}

#[test]
fn good_score_writes_wav_and_probes() {
    let dir = scratch("good");
    let score = dir.join("score.toml");
    fs::write(
        &score,
        // `[controls]` makes it a research score (mono, bridge force); without it the
        // score would be performed by the Player.
        "sample_rate = 44100\nduration_s = 0.5\n\
         [[notes]]\nstart_s = 0.0\nend_s = 0.5\npitch = \"D3\"\n\
         [controls]\nbow_force_n = 0.8\n",
    )
    .unwrap();
    let out = render(&dir, &score, &[]);
    assert_success(&out);
    let audio = check_wav(&dir.join("out.wav"), 44_100, 22_050);
    check_csv(&dir.join("out.csv"), 44_100.0, 22_050, false);
    // The bowed D3 sounds: the bridge force of Helmholtz motion at 0.8 N, 0.1 m/s, β 0.1
    // (J ≈ 1.1 N) gives a peak of order 0.25 × 0.5 N.
    let peak = audio.iter().fold(0.0f32, |m, x| m.max(x.abs()));
    assert!(peak > 0.05 && peak < 1.0, "peak {peak}");
    // Only the score and the two outputs: no temporaries left.
    assert_eq!(files_in(&dir), ["out.csv", "out.wav", "score.toml"]);
}

#[test]
fn a_thermal_law_writes_its_temperature_to_the_probes() {
    let dir = scratch("thermal-probes");
    let score = dir.join("score.toml");
    fs::write(
        &score,
        "sample_rate = 44100\nduration_s = 0.1\n\
         [instrument]\nfriction = \"thermal-enhanced\"\n\
         [[notes]]\nstart_s = 0.0\nend_s = 0.1\npitch = \"D3\"\n\
         [controls]\nbow_force_n = 0.8\n",
    )
    .unwrap();
    let out = render(&dir, &score, &[]);
    assert_success(&out);
    check_csv(&dir.join("out.csv"), 44_100.0, 4_410, true);
}

#[test]
fn wav_length_is_the_render_duration_times_rate() {
    // helmholtz_d3: a research score without `tail_s`, exactly its 1 s at 48 kHz; demo: its
    // last note ends at 4.2 s, + `tail_s = 2.0` (issue 20: a release) = 6.2 s.
    for (name, len) in [("helmholtz_d3.toml", 48_000), ("demo.toml", 297_600)] {
        let dir = scratch(&format!("len-{name}"));
        let out = render(&dir, &example(name), &[]);
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        check_wav(&dir.join("out.wav"), 48_000, len);
        check_csv(&dir.join("out.csv"), 48_000.0, len, false);
    }
}

#[test]
fn normalize_keeps_the_peak_at_or_below_minus_1_dbfs() {
    let dir = scratch("normalize");
    let out = render(&dir, &example("helmholtz_d3.toml"), &["--normalize"]);
    assert_success(&out);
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
    assert_success(&out);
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

// ---------------------------------------------------------------------------------------
// MIDI files and performed scores
// ---------------------------------------------------------------------------------------

/// A two-note format-0 MIDI file (PPQ 480, 120 bpm): D3 for 0.5 s, then A3 for 0.5 s.
fn good_midi() -> Vec<u8> {
    let mut track: Vec<u8> = vec![
        0x00, 0xFF, 0x51, 0x03, 0x07, 0xA1, 0x20, // tempo 500000 µs
        0x00, 0x90, 50, 100, // D3 on
        0x83, 0x60, 0x90, 50, 0, // 480 ticks: D3 off (velocity 0)
        0x00, 0x90, 57, 100, // A3 on
        0x83, 0x60, 0x80, 57, 64, // A3 off
    ];
    track.extend_from_slice(&[0x00, 0xFF, 0x2F, 0x00]);
    let mut bytes = b"MThd\x00\x00\x00\x06\x00\x00\x00\x01\x01\xe0MTrk".to_vec();
    bytes.extend_from_slice(&(track.len() as u32).to_be_bytes());
    bytes.extend_from_slice(&track);
    bytes
}

#[test]
fn malformed_midi_exits_2_naming_the_file_and_writes_nothing() {
    let good = good_midi();
    let cases: [(&str, Vec<u8>, &str); 3] = [
        (
            "text.mid",
            b"duration_s = 1.0\n".to_vec(),
            "text.mid: not a MIDI file",
        ),
        // Cut inside the track chunk.
        (
            "truncated.mid",
            good[..good.len() - 6].to_vec(),
            "truncated.mid: track 0",
        ),
        // An undefined status byte (0xF4) as event 2, at tick 480.
        (
            "corrupt.mid",
            {
                let mut b = good.clone();
                let at = b.len() - 4 - 5 - 4; // the A3 note on's status byte
                b[at] = 0xF4;
                b
            },
            "corrupt.mid: track 0, event 3 (tick 480)",
        ),
    ];
    for (name, bytes, expected) in cases {
        let dir = scratch(&format!("bad-midi-{name}"));
        let file = dir.join(name);
        fs::write(&file, bytes).unwrap();
        let out = render(&dir, &file, &[]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.contains(expected), "{name}: {stderr}");
        assert_eq!(
            files_in(&dir),
            [name.to_owned()],
            "{name}: output left behind"
        );
    }
}

#[test]
fn midi_flags_are_checked_and_only_for_midi_files() {
    let dir = scratch("midi-flags");
    let file = dir.join("two.mid");
    fs::write(&file, good_midi()).unwrap();
    for (flags, option) in [
        (&["--output-mode", "loud"][..], "--output-mode"),
        (&["--strings", "lute"][..], "--strings"),
        (&["--body", "guitar"][..], "--body"),
        (&["--friction", "glue"][..], "--friction"),
        (&["--sample-rate", "1000"][..], "--sample-rate"),
        (&["--tail-s=-1"][..], "--tail-s"),
        (&["--dynamics", "cc7"][..], "--dynamics"),
        (&["--spiccato-rate-hz", "0.5"][..], "--spiccato-rate-hz"),
        (&["--tremolo-rate-hz", "NaN"][..], "--tremolo-rate-hz"),
    ] {
        let out = render(&dir, &file, flags);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flags:?}: {stderr}");
        assert!(
            stderr.contains(&format!("`{option}`")),
            "{flags:?}: {stderr}"
        );
    }
    // A score names its own instrument: the MIDI flags are refused.
    let out = render(&dir, &example("demo.toml"), &["--strings", "violin"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("`--strings`") && stderr.contains("MIDI files only"),
        "{stderr}"
    );
    assert_eq!(files_in(&dir), ["two.mid"]);
}

/// Check a stereo WAV at `rate` with `len` frames; returns (left, right).
fn check_stereo_wav(path: &Path, rate: u32, len: usize) -> (Vec<f32>, Vec<f32>) {
    let reader = hound::WavReader::open(path).expect("a readable WAV");
    let spec = reader.spec();
    assert_eq!((spec.channels, spec.sample_rate), (2, rate));
    assert_eq!(spec.sample_format, hound::SampleFormat::Float);
    let samples: Vec<f32> = reader.into_samples::<f32>().map(|s| s.unwrap()).collect();
    assert_eq!(samples.len(), 2 * len);
    assert!(samples.iter().all(|x| x.is_finite()));
    let left = samples.iter().step_by(2).copied().collect();
    let right = samples.iter().skip(1).step_by(2).copied().collect();
    (left, right)
}

#[test]
fn good_midi_renders_a_stereo_wav() {
    // 1.0 s of notes + the default 2 s tail at 48 kHz = 144000 frames.
    let dir = scratch("good-midi");
    let file = dir.join("two.mid");
    fs::write(&file, good_midi()).unwrap();
    let out = render(&dir, &file, &[]);
    assert_success(&out);
    let (left, right) = check_stereo_wav(&dir.join("out.wav"), 48_000, 144_000);
    check_csv(&dir.join("out.csv"), 48_000.0, 144_000, false);
    // The notes sound, below 0 dBFS, and decay after the last note-off (1.0 s): the last
    // 0.5 s is quieter than the first second.
    let peak = |x: &[f32]| x.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    for ch in [&left, &right] {
        assert!(peak(ch) > 1e-3 && peak(ch) < 1.0, "peak {}", peak(ch));
        assert!(peak(&ch[120_000..]) < peak(&ch[..48_000]));
    }
    // --output-mode and --tail-s reach the render.
    let out = render(
        &dir,
        &file,
        &["--output-mode", "bridge-force", "--tail-s", "0.5"],
    );
    assert_success(&out);
    check_stereo_wav(&dir.join("out.wav"), 48_000, 72_000);
}

#[test]
fn the_example_phrase_renders_from_toml_and_midi() {
    // 15 s + the 2 s `tail_s` at 48 kHz from the TOML; the MIDI file ends at 15 s too, + the
    // 2 s `--tail-s`: the same 17 s.
    for (name, frames) in [("phrase.toml", 816_000), ("phrase.mid", 816_000)] {
        let dir = scratch(&format!("phrase-{name}"));
        let out = render(&dir, &example(name), &[]);
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let (left, right) = check_stereo_wav(&dir.join("out.wav"), 48_000, frames);
        // Issue 20: the render ends with the fade, not in a click.
        assert_eq!((left[frames - 1], right[frames - 1]), (0.0, 0.0), "{name}");
        // Issue 6: the radiated output (the phrase's mode) peaks below 0 dBFS, is clearly
        // audible, and has no DC: the mean is below 0.1 % of the RMS in each channel.
        for (side, x) in [("left", &left), ("right", &right)] {
            let peak = x.iter().fold(0.0f32, |m, v| m.max(v.abs()));
            let n = x.len() as f64;
            let mean = x.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
            let rms = (x.iter().map(|&v| f64::from(v).powi(2)).sum::<f64>() / n).sqrt();
            assert!(peak > 1e-2 && peak < 1.0, "{name} {side}: peak {peak}");
            assert!(
                mean.abs() < 1e-3 * rms,
                "{name} {side}: mean {mean:e}, rms {rms:e}"
            );
        }
    }
}

/// A mono WAV impulse response at `rate` Hz: a delta after `delay` samples, then a
/// decaying tail.
fn write_ir(path: &Path, rate: u32, delay: usize) {
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: rate,
        bits_per_sample: 32,
        sample_format: hound::SampleFormat::Float,
    };
    let mut w = hound::WavWriter::create(path, spec).unwrap();
    for i in 0..4_000 {
        let x = if i == delay {
            1.0
        } else if i > delay {
            0.3 * (-((i - delay) as f32) / 150.0).exp() * if i % 2 == 0 { 1.0 } else { -0.7 }
        } else {
            0.0
        };
        w.write_sample(x).unwrap();
    }
    w.finalize().unwrap();
}

/// Issue 6 item 3: a user impulse response from a WAV (another rate, resampled) replaces
/// the built-in radiation response, for a performed score (`[output] impulse_response`,
/// relative to the score) and for a MIDI file (`--impulse-response`); a missing or broken
/// file is exit 2 naming the file (and the score line), with nothing written.
#[test]
fn impulse_response_from_wav() {
    let dir = scratch("ir");
    write_ir(&dir.join("near.wav"), 48_000, 100);
    write_ir(&dir.join("far.wav"), 48_000, 300);
    write_ir(&dir.join("room.wav"), 44_100, 100);
    // No tail (the 0.6 s of the score): this test is about the IR.
    let score = |ir: Option<&str>| {
        format!(
            "duration_s = 0.6\ntail_s = 0.0\n[[notes]]\nstart_s = 0.0\nend_s = 0.4\npitch = \"D3\"\nvelocity = 0.7\n[output]\nmode = \"radiated\"\n{}",
            ir.map(|f| format!("impulse_response = \"{f}\"\n"))
                .unwrap_or_default()
        )
    };
    let read = |name: &str, ir: Option<&str>| {
        let file = dir.join(name);
        fs::write(&file, score(ir)).unwrap();
        let out = render(&dir, &file, &[]);
        assert_success(&out);
        check_stereo_wav(&dir.join("out.wav"), 48_000, 28_800)
    };
    let (plain, _) = read("plain.toml", None);
    let (near, near_r) = read("near.toml", Some("near.wav"));
    let (far, _) = read("far.toml", Some("far.wav"));
    // The same IR 200 samples later gives the same output 200 samples later (the IR
    // replaces the built-in response, so the result is a plain convolution), up to the
    // end fade (the last 50 ms, 2400 samples, at the same place in both renders).
    let peak = near.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    assert!(peak > 1e-2 && peak < 1.0, "peak {peak}");
    let err = (0..near.len() - 200 - 2400)
        .map(|i| (far[i + 200] - near[i]).abs())
        .fold(0.0f32, f32::max);
    assert!(err < 1e-5 * peak, "shifted IR: error {err}, peak {peak}");
    assert!(far[..200].iter().all(|v| v.abs() < 1e-6 * peak));
    assert!(near != plain, "the IR replaced nothing");
    assert!(near_r.iter().all(|v| v.abs() < 1.0));
    // A missing IR: exit 2, the score's line and key, no output.
    let missing = dir.join("missing.toml");
    fs::write(&missing, score(Some("nowhere.wav"))).unwrap();
    let _ = fs::remove_file(dir.join("out.wav"));
    let out = render(&dir, &missing, &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("missing.toml:10:") && err.contains("output.impulse_response"),
        "{err}"
    );
    assert!(err.contains("nowhere.wav"), "{err}");
    assert!(!dir.join("out.wav").exists());
    // MIDI: --impulse-response, and a file that is not a WAV.
    let mid = dir.join("two.mid");
    fs::write(&mid, good_midi()).unwrap();
    let ir = dir.join("room.wav");
    let out = render(&dir, &mid, &["--impulse-response", ir.to_str().unwrap()]);
    assert_success(&out);
    let bad = dir.join("bad.wav");
    fs::write(&bad, b"not a wav").unwrap();
    let _ = fs::remove_file(dir.join("out.wav"));
    let out = render(&dir, &mid, &["--impulse-response", bad.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("bad.wav"), "{err}");
    assert!(!dir.join("out.wav").exists());
}

// ---------------------------------------------------------------------------------------
// Issue 20: renders end cleanly and carry no DC
// ---------------------------------------------------------------------------------------

/// The `bridge_force_n` column of a probe CSV.
fn probe_bridge_force(path: &Path) -> Vec<f64> {
    fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|row| row.split(',').nth(1).unwrap().parse().unwrap())
        .collect()
}

fn mean(x: &[f32]) -> f64 {
    x.iter().map(|&v| f64::from(v)).sum::<f64>() / x.len() as f64
}

fn rms(x: &[f32]) -> f64 {
    (x.iter().map(|&v| f64::from(v).powi(2)).sum::<f64>() / x.len() as f64).sqrt()
}

/// Samples of the end fade at 48 kHz (50 ms).
const FADE_48K: usize = 2400;

/// Render `text` as `name` in `dir` (with probes); returns the WAV's frames (mono: the
/// second vector is empty).
fn render_score(dir: &Path, name: &str, text: &str, stereo: bool) -> (Vec<f32>, Vec<f32>) {
    let score = dir.join(name);
    fs::write(&score, text).unwrap();
    let out = render(dir, &score, &[]);
    assert!(
        out.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let reader = hound::WavReader::open(dir.join("out.wav")).unwrap();
    let channels = usize::from(reader.spec().channels);
    assert_eq!(channels, if stereo { 2 } else { 1 }, "{name}");
    let samples: Vec<f32> = reader.into_samples::<f32>().map(|s| s.unwrap()).collect();
    assert!(samples.iter().all(|x| x.is_finite()), "{name}");
    if stereo {
        let left = samples.iter().step_by(2).copied().collect();
        let right = samples.iter().skip(1).step_by(2).copied().collect();
        (left, right)
    } else {
        (samples, Vec::new())
    }
}

/// Check that `short` (a render with the shorter tail) is `long` (the same score with a
/// longer tail) up to its last [`FADE_48K`] samples, and there `long` × the raised cosine
/// ½(1 + cos(π (k + 1)/N)): the fade is 50 ms long, has that shape, and ends at exactly 0.
fn assert_faded_end(short: &[f32], long: &[f32], what: &str) {
    let n = short.len();
    assert!(
        long.len() > n + FADE_48K,
        "{what}: lengths {n}, {}",
        long.len()
    );
    let level = rms(&long[n - FADE_48K..n]);
    assert!(level > 1e-4, "{what}: the end is not ringing (rms {level})");
    for i in 0..n - FADE_48K {
        assert_eq!(short[i], long[i], "{what}: sample {i} before the fade");
    }
    for k in 0..FADE_48K {
        let i = n - FADE_48K + k;
        let w = 0.5 * (1.0 + (std::f64::consts::PI * (k + 1) as f64 / FADE_48K as f64).cos());
        let want = f64::from(long[i]) * w;
        assert!(
            (f64::from(short[i]) - want).abs() <= 1e-6 * level.max(f64::from(long[i].abs())),
            "{what}: fade sample {k}: {} vs {want}",
            short[i]
        );
    }
    assert_eq!(short[n - 1], 0.0, "{what}: the last sample");
}

/// A research score: its `tail_s` lengthens the render past the last note, the WAV ends
/// with the 50 ms raised-cosine fade (compared with the same score and a longer tail), and
/// the WAV has no DC (mean over the sustained half of the note, 0.5–1 s, below 10⁻³ full
/// scale; measured 6·10⁻⁵) while the probe CSV keeps the raw bridge force, whose mean ×
/// 0.25 is the large static part (> 0.02; measured 0.107). Without `tail_s` the length is
/// exactly `duration_s`.
#[test]
fn research_render_has_its_tail_a_faded_end_and_no_dc() {
    let dir = scratch("research-tail");
    let score = |tail: &str| {
        format!(
            "duration_s = 1.0\n{tail}[[notes]]\nstart_s = 0.0\nend_s = 1.0\npitch = \"D3\"\n\
             [controls]\nbow_force_n = 1.0\nbow_speed_mps = 0.15\n"
        )
    };
    let (short, _) = render_score(&dir, "short.toml", &score("tail_s = 0.3\n"), false);
    assert_eq!(short.len(), 62_400, "1 s + 0.3 s tail");
    let force = probe_bridge_force(&dir.join("out.csv"));
    assert_eq!(force.len(), short.len());
    let (long, _) = render_score(&dir, "long.toml", &score("tail_s = 0.6\n"), false);
    assert_eq!(long.len(), 76_800);
    assert_faded_end(&short, &long, "research");
    let bowed = 24_000..48_000; // 0.5..1 s: after the attack's transient
    let raw: Vec<f32> = force[bowed.clone()].iter().map(|&f| f as f32).collect();
    let raw_mean = rosin::analysis::loudness::hann_mean(&raw) * 0.25;
    let audio_mean = rosin::analysis::loudness::hann_mean(&short[bowed.clone()]);
    println!("research: raw bridge-force mean {raw_mean:+.4}, audio mean {audio_mean:+.2e}");
    assert!(raw_mean.abs() > 0.02, "raw mean {raw_mean}");
    assert!(audio_mean.abs() < 1e-3, "audio mean {audio_mean}");
    assert!(rms(&short[bowed]) > 0.01);
    let (exact, _) = render_score(&dir, "exact.toml", &score(""), false);
    assert_eq!(exact.len(), 48_000, "no tail_s: exactly duration_s");
    assert_eq!(exact[exact.len() - 1], 0.0, "cut while bowed, but faded");
}

/// A performed score renders its default 2 s `tail_s` after the last note (and a given one),
/// ends with the fade, and its radiated stereo default has no DC: |mean| below 10⁻³ of the
/// RMS in each channel, the channels different.
#[test]
fn performed_render_has_the_default_tail_a_faded_end_and_no_dc() {
    let dir = scratch("performed-tail");
    let score = |tail: &str| {
        format!(
            "duration_s = 0.3\n{tail}[[notes]]\nstart_s = 0.0\nend_s = 0.5\npitch = \"D3\"\n\
             velocity = 0.8\n"
        )
    };
    let (left, right) = render_score(&dir, "default.toml", &score(""), true);
    assert_eq!(
        left.len(),
        120_000,
        "the note's end (0.5 s) + the default 2 s tail"
    );
    let (short_l, short_r) = render_score(&dir, "short.toml", &score("tail_s = 0.25\n"), true);
    assert_eq!(short_l.len(), 36_000);
    assert_faded_end(&short_l, &left, "performed left");
    assert_faded_end(&short_r, &right, "performed right");
    for (side, x) in [("left", &left), ("right", &right)] {
        let (m, r) = (mean(x), rms(x));
        println!("performed {side}: mean {m:+.2e}, rms {r:.3e}");
        assert!(r > 1e-3 && m.abs() < 1e-3 * r, "{side}: mean {m}, rms {r}");
    }
    assert!(left != right, "radiated stereo: the channels differ");
}

/// A MIDI file: the render is its last event + `--tail-s` and ends with the fade.
#[test]
fn midi_render_ends_with_the_fade() {
    let dir = scratch("midi-fade");
    let file = dir.join("two.mid");
    fs::write(&file, good_midi()).unwrap();
    let tail = |s: &str| {
        let out = render(&dir, &file, &["--tail-s", s]);
        assert_success(&out);
        let frames = (48_000.0 * (1.0 + s.parse::<f64>().unwrap())).round() as usize;
        check_stereo_wav(&dir.join("out.wav"), 48_000, frames)
    };
    let (short_l, short_r) = tail("0.2");
    let (long_l, long_r) = tail("0.5");
    assert_faded_end(&short_l, &long_l, "midi left");
    assert_faded_end(&short_r, &long_r, "midi right");
}

/// Issue 15: a performed score's `[bowing]` reaches the player. With the expression lane
/// (CC11) at 0 the bow stops when dynamics is off (CC11 scales the speed), and plays the
/// softest dynamic with `dynamics = "cc11"`.
#[test]
fn bowing_table_reaches_the_player() {
    let dir = scratch("bowing-table");
    let note = "[[notes]]\nstart_s = 0.0\nend_s = 0.8\npitch = \"D3\"\n";
    let body = format!("duration_s = 1.0\ntail_s = 0.0\n[expression]\nexpression = 0.0\n{note}");
    let (off, _) = render_score(&dir, "off.toml", &body, true);
    let with = format!(
        "duration_s = 1.0\ntail_s = 0.0\n[bowing]\ndynamics = \"cc11\"\n[expression]\nexpression = 0.0\n{note}"
    );
    let (on, _) = render_score(&dir, "on.toml", &with, true);
    let (a, b) = (24_000, 38_400);
    eprintln!("rms off {:.2e}, on {:.2e}", rms(&off[a..b]), rms(&on[a..b]));
    assert!(
        rms(&on[a..b]) > 30.0 * rms(&off[a..b]),
        "dynamics mode reached the player"
    );
}

/// `examples/articulations.toml` (every bowing articulation, a `[bowing]` table and the
/// sustain pedal) renders: 9 s + the 2 s tail, audible, below full scale.
#[test]
fn the_example_articulations_render() {
    let dir = scratch("articulations");
    let out = render(&dir, &example("articulations.toml"), &[]);
    assert_success(&out);
    let (left, _) = check_stereo_wav(&dir.join("out.wav"), 48_000, 528_000);
    let peak = left.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    assert!(peak > 1e-3 && peak < 1.0, "peak {peak}");
    // The pedal holds the stopped pizz F#3 (released at 8.3 s): at 9.5–10 s still above a
    // tenth of its level at 8.0–8.3 s (measured 0.15×; without the pedal 0.02×).
    let (held, struck) = (rms(&left[456_000..480_000]), rms(&left[384_000..398_400]));
    assert!(held > 0.1 * struck, "{held} vs {struck}");
}
