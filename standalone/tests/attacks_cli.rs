//! `rosin attacks` end to end: a small study through the built binary writes the CSV
//! (one row per case, the targets beside each), both PNGs and the summary; a resumed run
//! recomputes nothing; malformed options exit 2 and write nothing.

use std::fs;
use std::path::PathBuf;

mod support;
use support::{files_in, rosin};

fn scratch(name: &str) -> PathBuf {
    support::scratch("attacks_cli", name)
}

#[test]
fn a_small_study_writes_csv_plots_and_summary() {
    let dir = scratch("small");
    let csv = dir.join("a.csv");
    let png = dir.join("a.png");
    let args = [
        "attacks",
        "--notes",
        "D3,A3",
        "--velocities",
        "90",
        "--transitions",
        "detached,bow-change",
        "--note-s",
        "0.4",
        "--lead-s",
        "0.3",
        "--csv",
        csv.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
    ];
    let out = rosin(&args);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}\n{}",
        stdout,
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("detached: first slip within max(15 ms, 1.5 T)"),
        "{stdout}"
    );
    assert!(stdout.contains("bow-change:"), "{stdout}");
    let text = fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // The parameters are in the sidecar; the CSV is a header and one row per case.
    let meta = fs::read_to_string(dir.join("a.csv.json")).unwrap();
    assert!(meta.contains("\"kind\": \"attacks\""), "{meta}");
    assert!(meta.contains("\"notes\": \"50,57\""), "{meta}");
    assert!(meta.contains("\"velocities\": \"90\""), "{meta}");
    assert!(meta.contains("\"cells\": 4"), "{meta}");
    assert!(
        !meta.contains("friction"),
        "the default friction is not a parameter: {meta}"
    );
    assert_eq!(
        lines[0],
        "transition,key,velocity,beta,note,string,freq_hz,first_slip_ms,steady_ms,class,\
         loudness_lkfs,peak_dbfs,first_slip_target_ms,steady_target_ms"
    );
    assert_eq!(lines.len(), 1 + 4, "{text}");
    // The open D speaks on the D string; its first slip is a number within the note.
    let d3: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(&d3[..6], ["detached", "50", "90", "0.1", "D3", "D"]);
    let first: f64 = d3[7].parse().unwrap();
    assert!(first > 0.0 && first < 400.0, "{first}");
    assert_eq!(d3[12], "15.00");
    for p in [&png, &dir.join("a-loudness.png")] {
        let b = fs::read(p).unwrap();
        assert_eq!(
            &b[..8],
            b"\x89PNG\r\n\x1a\n",
            "{} is not a PNG",
            p.display()
        );
    }
    // Resumed: the same file, nothing recomputed (the rows are kept as they are).
    let again = rosin(&args);
    assert!(again.status.success());
    assert_eq!(fs::read_to_string(&csv).unwrap(), text);
    // The same study drawn as SVG (`--plot NAME.svg`, both figures).
    let svg = dir.join("a.svg");
    let mut svg_args = args.to_vec();
    let at = svg_args.iter().position(|a| *a == "--png").unwrap();
    svg_args[at] = "--plot";
    svg_args[at + 1] = svg.to_str().unwrap();
    let out = rosin(&svg_args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for p in [&svg, &dir.join("a-loudness.svg")] {
        let t = fs::read_to_string(p).unwrap();
        assert!(
            t.starts_with("<svg") && t.contains("<text"),
            "{}",
            p.display()
        );
    }
    // And as PDF (`--plot NAME.pdf`, both figures), nothing else left behind.
    let pdf = dir.join("a.pdf");
    svg_args[at + 1] = pdf.to_str().unwrap();
    let out = rosin(&svg_args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for p in [&pdf, &dir.join("a-loudness.pdf")] {
        support::assert_pdf(p);
    }
    // The same D3 with the thermal friction model (`--friction`, the plugin's "Friction
    // model"): its own parameters, and a different contact, so a different row.
    let thermal_csv = dir.join("thermal.csv");
    let thermal = rosin(&[
        "attacks",
        "--notes",
        "D3",
        "--velocities",
        "90",
        "--transitions",
        "detached",
        "--note-s",
        "0.4",
        "--friction",
        "thermal-enhanced",
        "--csv",
        thermal_csv.to_str().unwrap(),
    ]);
    assert!(
        thermal.status.success(),
        "{}",
        String::from_utf8_lossy(&thermal.stderr)
    );
    let meta = fs::read_to_string(dir.join("thermal.csv.json")).unwrap();
    assert!(
        meta.contains("\"friction\": \"thermal-enhanced\""),
        "{meta}"
    );
    let thermal_text = fs::read_to_string(&thermal_csv).unwrap();
    let row = thermal_text.lines().nth(1).unwrap();
    assert!(row.starts_with("detached,50,90,0.1,D3,D,"), "{row}");
    assert_ne!(row, lines[1], "the friction model changed nothing");
    for f in ["thermal.csv", "thermal.csv.json"] {
        fs::remove_file(dir.join(f)).unwrap();
    }
    let files = files_in(&dir);
    let pdfs: Vec<&String> = files.iter().filter(|f| f.ends_with(".pdf")).collect();
    assert_eq!(pdfs, ["a-loudness.pdf", "a.pdf"], "{files:?}");
    assert!(!files.iter().any(|f| f.contains(".tmp-")), "{files:?}");
}

#[test]
fn bad_options_exit_2_and_write_nothing() {
    for (what, bad) in [
        ("velocity", ["--velocities", "0"]),
        ("note", ["--notes", "H9"]),
        ("transition", ["--transitions", "spiccato"]),
        ("beta", ["--betas", "0.6"]),
        ("body", ["--body", "guitar"]),
        ("friction", ["--friction", "coulomb"]),
    ] {
        let dir = scratch(what);
        let csv = dir.join("a.csv");
        let mut args = vec!["attacks", "--csv", csv.to_str().unwrap()];
        args.extend(bad);
        let out = rosin(&args);
        assert_eq!(out.status.code(), Some(2), "{what}: {:?}", out);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(bad[0]), "{what}: {err}");
        assert!(files_in(&dir).is_empty(), "{what}: {:?}", files_in(&dir));
    }
}
