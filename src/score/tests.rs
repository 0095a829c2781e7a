//! Unit tests of score parsing and validation.

use super::*;

const GOOD: &str = r#"
sample_rate = 44100
duration_s = 2.0

[instrument]
strings = "cello"
body = "rigid"
friction = "friction-curve"
friction_curve = "fc-sw"
stiffness = false
finger_stopped = true

[[notes]]
start_s = 1.0
end_s = 1.5
pitch = "A3"

[[notes]]
start_s = 0.0
end_s = 1.0
pitch = 50
string = "d"

[[notes]]
start_s = 0.5
end_s = 1.0
pitch = 330.0

[controls]
bow_force_n = 0.7
bow_speed_mps = [[0.0, 0.05], [1.0, -0.2]]
beta = [
[0.0, 0.1],
[2.0, 0.2],
]
"#;

fn parse(text: &str) -> Result<Score, ScoreError> {
    parse_score(text, Path::new("test.toml"))
}

/// Parse `text`, expect an error, and check its line and key.
fn expect_err(text: &str, line: usize, key: &str) -> ScoreError {
    let e = parse(text).expect_err("score should be rejected");
    assert_eq!(e.path, Path::new("test.toml"));
    assert_eq!(e.line, Some(line), "{e}");
    assert_eq!(e.key.as_deref(), Some(key), "{e}");
    e
}

const MIN: &str = "duration_s = 1.0\n";

mod parse_score {
    use super::*;

    #[test]
    fn good_score() {
        let s = parse(GOOD).unwrap();
        assert_eq!(s.sample_rate_hz, 44_100.0);
        assert_eq!(s.duration_s, 2.0);
        assert_eq!(s.instrument.strings.name, "cello");
        assert_eq!(s.instrument.body_name, "rigid");
        assert!(s.instrument.body_modes.is_empty());
        assert_eq!(s.instrument.friction.kind, FrictionKind::Curve);
        assert_eq!(s.instrument.friction.curve, FrictionCurve::FC_SW);
        assert!(!s.instrument.stiffness);
        assert!(s.instrument.finger_stopped);
        // Sorted by start; string choice.
        let starts: Vec<f64> = s.notes.iter().map(|n| n.start_s).collect();
        assert_eq!(starts, [0.0, 0.5, 1.0]);
        let names: Vec<&str> = s
            .notes
            .iter()
            .map(|n| s.instrument.strings.strings[n.string_idx].name)
            .collect();
        assert_eq!(names, ["D", "A", "A"]);
        assert!((s.notes[0].pitch_hz - 146.832).abs() < 1e-3);
        assert_eq!(s.notes[1].pitch_hz, 330.0);
        assert!((s.notes[2].pitch_hz - 220.0).abs() < 1e-9);
        assert_eq!(s.controls.bow_force_n, Lane::constant(0.7));
        assert_eq!(s.controls.bow_speed_mps.points, [(0.0, 0.05), (1.0, -0.2)]);
        assert!((s.controls.beta.value_at(1.0) - 0.15).abs() < 1e-12);
    }

    #[test]
    fn defaults() {
        let s = parse(MIN).unwrap();
        assert_eq!(s.sample_rate_hz, DEFAULT_SAMPLE_RATE_HZ);
        assert_eq!(s.instrument.strings.name, "cello");
        assert_eq!(s.instrument.body_name, "cello");
        assert!(!s.instrument.body_modes.is_empty());
        assert_eq!(s.instrument.friction, FrictionConfig::default());
        assert!(s.instrument.stiffness);
        assert!(!s.instrument.finger_stopped);
        assert!(s.notes.is_empty());
        assert_eq!(s.controls.bow_force_n, Lane::constant(0.8));
        assert_eq!(s.controls.bow_speed_mps, Lane::constant(0.1));
        assert_eq!(s.controls.beta, Lane::constant(0.1));
    }

    #[test]
    fn string_choice_is_highest_at_or_below() {
        let note = |p: &str| format!("{MIN}[[notes]]\nstart_s = 0\nend_s = 1\npitch = {p}\n");
        let name = |p: &str| {
            let s = parse(&note(p)).unwrap();
            s.instrument.strings.strings[s.notes[0].string_idx].name
        };
        assert_eq!(name("\"C2\""), "C");
        assert_eq!(name("\"F#2\""), "C");
        assert_eq!(name("\"G2\""), "G");
        assert_eq!(name("\"D3\""), "D");
        assert_eq!(name("\"Bb3\""), "A");
        assert_eq!(name("\"A3\""), "A");
        // Open D3 is 146.8 Hz in the preset: 146.75 Hz is within 1 cent, so still D.
        assert_eq!(name("146.75"), "D");
        assert_eq!(name("146.6"), "G");
    }

    #[test]
    fn explicit_string_and_sort_stability() {
        let text = format!(
            "{MIN}[[notes]]\nstart_s = 0\nend_s = 1\npitch = \"A3\"\nstring = \"D\"\n\
             [[notes]]\nstart_s = 0\nend_s = 1\npitch = \"A3\"\n"
        );
        let s = parse(&text).unwrap();
        assert_eq!(s.notes[0].string_idx, 2);
        assert_eq!(s.notes[1].string_idx, 3);
    }

    #[test]
    fn back_to_back_notes_do_not_overlap() {
        let text = format!(
            "{MIN}[[notes]]\nstart_s = 0\nend_s = 0.5\npitch = \"D3\"\n\
             [[notes]]\nstart_s = 0.5\nend_s = 1\npitch = \"E3\"\n"
        );
        assert_eq!(parse(&text).unwrap().notes.len(), 2);
    }
}

mod errors {
    use super::*;

    #[test]
    fn display_format() {
        let e = ScoreError {
            path: "a/b.toml".into(),
            line: Some(7),
            key: Some("controls.beta".into()),
            message: "too big".into(),
        };
        assert_eq!(e.to_string(), "a/b.toml:7: key `controls.beta`: too big");
        let e = ScoreError {
            line: None,
            key: None,
            ..e
        };
        assert_eq!(e.to_string(), "a/b.toml: too big");
    }

    #[test]
    fn syntax_error() {
        let e = expect_err(
            "duration_s = 1.0\nsample_rate = 48000 48000\n",
            2,
            "sample_rate",
        );
        assert!(!e.message.is_empty());
    }

    #[test]
    fn syntax_error_keys_are_guessed_from_the_text() {
        expect_err("duration_s = 1.0\n[instrument\n", 2, "instrument");
        expect_err(
            "duration_s = 1.0\n[controls]\nbeta = [\n  [0.0, 0.1],\n  [1.0 0.2],\n]\n",
            5,
            "controls.beta",
        );
        expect_err(
            "duration_s = 1.0\n[[notes]]\npitch = 50\n[[notes]]\n# x = 1\npitch = \"D3\n",
            6,
            "notes[1].pitch",
        );
    }

    #[test]
    fn unknown_top_level_key() {
        let e = expect_err("duration_s = 1.0\ntempo = 120\n", 2, "tempo");
        assert!(e.message.contains("unknown field"), "{e}");
    }

    #[test]
    fn unknown_instrument_key() {
        expect_err(
            "duration_s = 1.0\n[instrument]\nbody = \"rigid\"\ncolour = \"red\"\n",
            4,
            "instrument.colour",
        );
    }

    #[test]
    fn unknown_note_key() {
        let text = "duration_s = 1.0\n[[notes]]\nstart_s = 0\nend_s = 1\npitch = \"D3\"\n\
                    [[notes]]\nstart_s = 0\nend_s = 1\npitch = \"A3\"\nvelocity = 3\n";
        expect_err(text, 10, "notes[1].velocity");
    }

    #[test]
    fn unknown_control_key() {
        expect_err(
            "duration_s = 1.0\n[controls]\nbow_pressure = 1\n",
            3,
            "controls.bow_pressure",
        );
    }

    #[test]
    fn wrong_type() {
        let e = expect_err("duration_s = \"long\"\n", 1, "duration_s");
        assert!(e.message.contains("expected a number"), "{e}");
        expect_err(
            "duration_s = 1.0\n[instrument]\nstiffness = \"yes\"\n",
            3,
            "instrument.stiffness",
        );
        expect_err(
            "duration_s = 1.0\n[instrument]\nbody = 3\n",
            3,
            "instrument.body",
        );
        expect_err(
            "duration_s = 1.0\n[controls]\nbeta = \"near\"\n",
            3,
            "controls.beta",
        );
        expect_err(
            "duration_s = 1.0\n[controls]\nbeta = [[0, 0.1],\n [1, \"x\"]]\n",
            4,
            "controls.beta",
        );
        expect_err(
            "duration_s = 1.0\n[[notes]]\nstart_s = 0\nend_s = 1\npitch = true\n",
            5,
            "notes[0].pitch",
        );
        expect_err("duration_s = 1.0\ninstrument = 3\n", 2, "instrument");
    }

    #[test]
    fn missing_keys() {
        expect_err("sample_rate = 48000\n", 1, "duration_s");
        expect_err(
            "duration_s = 1.0\n[[notes]]\nstart_s = 0\nend_s = 1\n",
            2,
            "notes[0].pitch",
        );
        expect_err(
            "duration_s = 1.0\n[[notes]]\nend_s = 1\npitch = 50\n",
            2,
            "notes[0].start_s",
        );
    }

    #[test]
    fn out_of_range_top_level() {
        expect_err("duration_s = 1.0\nsample_rate = 4000\n", 2, "sample_rate");
        expect_err("duration_s = 1.0\nsample_rate = 500000\n", 2, "sample_rate");
        expect_err(
            "duration_s = 1.0\nsample_rate = 44100.5\n",
            2,
            "sample_rate",
        );
        expect_err("duration_s = 0\n", 1, "duration_s");
        expect_err("duration_s = 601\n", 1, "duration_s");
        expect_err("duration_s = nan\n", 1, "duration_s");
        assert!(parse("duration_s = 600\nsample_rate = 8000\n").is_ok());
        assert!(parse("duration_s = 1\nsample_rate = 384000.0\n").is_ok());
    }

    #[test]
    fn thermal_torsion_and_contact() {
        let s = parse(
            "duration_s = 1.0\n[instrument]\nfriction = \"Thermal-Enhanced\"\ntorsion = true\n\
             [contact]\nlaw = \"hertz\"\narea_scale = 2.0\naspect_ratio = 9\nrosin_thickness_m = 2e-6\n",
        )
        .unwrap();
        assert_eq!(s.instrument.friction.kind, FrictionKind::ThermalEnhanced);
        assert!(s.instrument.torsion);
        let c = s.instrument.friction.contact;
        assert_eq!(c.law, ContactLaw::Hertz);
        assert_eq!(
            (c.area_scale, c.aspect_ratio, c.rosin_thickness_m),
            (2.0, 9.0, 2e-6)
        );
        let o = parse("duration_s = 1.0\n[instrument]\nfriction = \"thermal-original\"\n").unwrap();
        assert_eq!(o.instrument.friction.kind, FrictionKind::ThermalOriginal);
        assert!(!o.instrument.torsion);
        assert_eq!(o.instrument.friction.contact, ContactParams::default());
        // The renderer's engine gets the switches, and its §5.4 rate floors.
        let cfg = crate::render::engine_config(&s);
        assert!(cfg.torsion && cfg.oversampling() == 4);
        assert_eq!(crate::render::engine_config(&o).oversampling(), 2);
    }

    #[test]
    fn bad_contact() {
        let e = expect_err(
            "duration_s = 1.0\n[contact]\nlaw = \"glue\"\n",
            3,
            "contact.law",
        );
        assert!(e.message.contains("valid: coulomb, hertz"), "{}", e.message);
        expect_err(
            "duration_s = 1.0\n[contact]\narea_scale = 50\n",
            3,
            "contact.area_scale",
        );
        expect_err(
            "duration_s = 1.0\n[contact]\naspect_ratio = 0.0\n",
            3,
            "contact.aspect_ratio",
        );
        expect_err(
            "duration_s = 1.0\n\n[contact]\nrosin_thickness_m = 1.0\n",
            4,
            "contact.rosin_thickness_m",
        );
        expect_err(
            "duration_s = 1.0\n[contact]\nsize = 1.0\n",
            3,
            "contact.size",
        );
        expect_err(
            "duration_s = 1.0\n[instrument]\ntorsion = 1\n",
            3,
            "instrument.torsion",
        );
        let e = expect_err(
            "duration_s = 1.0\n[instrument]\nfriction = \"thermal\"\n",
            3,
            "instrument.friction",
        );
        assert!(
            e.message.contains("thermal-original, thermal-enhanced"),
            "{}",
            e.message
        );
    }

    #[test]
    fn out_of_range_controls() {
        expect_err(
            "duration_s = 1.0\n[controls]\nbow_force_n = -0.1\n",
            3,
            "controls.bow_force_n",
        );
        expect_err(
            "duration_s = 1.0\n[controls]\nbow_force_n = 20.5\n",
            3,
            "controls.bow_force_n",
        );
        expect_err(
            "duration_s = 1.0\n[controls]\nbow_speed_mps = -6\n",
            3,
            "controls.bow_speed_mps",
        );
        expect_err(
            "duration_s = 1.0\n[controls]\nbeta = 0.5\n",
            3,
            "controls.beta",
        );
        expect_err(
            "duration_s = 1.0\n[controls]\nbeta = 0.004\n",
            3,
            "controls.beta",
        );
        let e = expect_err(
            "duration_s = 1.0\n[controls]\nbeta = [\n [0, 0.1],\n [1, 0.6],\n]\n",
            5,
            "controls.beta",
        );
        assert!(e.message.contains("out of range"), "{e}");
        let ok =
            "duration_s = 1.0\n[controls]\nbow_force_n = 20\nbow_speed_mps = -5\nbeta = 0.005\n";
        assert!(parse(ok).is_ok());
    }

    #[test]
    fn bad_lanes() {
        let e = expect_err(
            "duration_s = 1.0\n[controls]\nbeta = [\n [0, 0.1],\n [0, 0.2],\n]\n",
            5,
            "controls.beta",
        );
        assert!(e.message.contains("increase"), "{e}");
        expect_err(
            "duration_s = 1.0\n[controls]\nbeta = [[1, 0.1], [0.5, 0.2]]\n",
            3,
            "controls.beta",
        );
        expect_err(
            "duration_s = 1.0\n[controls]\nbeta = []\n",
            3,
            "controls.beta",
        );
        expect_err(
            "duration_s = 1.0\n[controls]\nbeta = [[0, 0.1, 3]]\n",
            3,
            "controls.beta",
        );
        expect_err(
            "duration_s = 1.0\n[controls]\nbeta = [[-1, 0.1]]\n",
            3,
            "controls.beta",
        );
        expect_err(
            "duration_s = 1.0\n[controls]\nbeta = [0.1, 0.2]\n",
            3,
            "controls.beta",
        );
    }

    #[test]
    fn unknown_presets() {
        let e = expect_err(
            "duration_s = 1.0\n[instrument]\nstrings = \"viola\"\n",
            3,
            "instrument.strings",
        );
        assert!(
            e.message.contains("cello") && e.message.contains("violin"),
            "{e}"
        );
        let e = expect_err(
            "duration_s = 1.0\n[instrument]\nbody = \"guitar\"\n",
            3,
            "instrument.body",
        );
        assert!(e.message.contains("wolf-mild"), "{e}");
        let e = expect_err(
            "duration_s = 1.0\n[instrument]\nfriction = \"thermal\"\n",
            3,
            "instrument.friction",
        );
        assert!(
            e.message.contains("unknown friction model") && e.message.contains("friction-curve"),
            "{e}"
        );
        let e = expect_err(
            "duration_s = 1.0\n[instrument]\nfriction_curve = \"fc-x\"\n",
            3,
            "instrument.friction_curve",
        );
        assert!(e.message.contains("fc-wg"), "{e}");
        let e = expect_err(
            "duration_s = 1.0\n[[notes]]\nstart_s = 0\nend_s = 1\npitch = \"D3\"\nstring = \"E\"\n",
            6,
            "notes[0].string",
        );
        assert!(e.message.contains("C, G, D, A"), "{e}");
    }

    #[test]
    fn pitch_below_the_string() {
        let e = expect_err(
            "duration_s = 1.0\n[[notes]]\nstart_s = 0\nend_s = 1\npitch = \"C3\"\nstring = \"D\"\n",
            5,
            "notes[0].pitch",
        );
        assert!(e.message.contains("below the open D string"), "{e}");
        let e = expect_err(
            "duration_s = 1.0\n[[notes]]\nstart_s = 0\nend_s = 1\npitch = \"B1\"\n",
            5,
            "notes[0].pitch",
        );
        assert!(e.message.contains("below the lowest string"), "{e}");
        let e = expect_err(
            "duration_s = 1.0\n[instrument]\nstrings = \"violin\"\n[[notes]]\nstart_s = 0\nend_s = 1\npitch = 40.0\n",
            7,
            "notes[0].pitch",
        );
        assert!(e.message.contains("violin"), "{e}");
    }

    #[test]
    fn bad_pitch_values() {
        let n =
            |p: &str| format!("duration_s = 1.0\n[[notes]]\nstart_s = 0\nend_s = 1\npitch = {p}\n");
        expect_err(&n("\"H3\""), 5, "notes[0].pitch");
        expect_err(&n("\"D\""), 5, "notes[0].pitch");
        expect_err(&n("128"), 5, "notes[0].pitch");
        expect_err(&n("-1"), 5, "notes[0].pitch");
        expect_err(&n("-220.0"), 5, "notes[0].pitch");
        expect_err(&n("30000.0"), 5, "notes[0].pitch");
    }

    #[test]
    fn bad_note_times() {
        let n = |s: &str, e: &str| {
            format!("duration_s = 2.0\n[[notes]]\nstart_s = {s}\nend_s = {e}\npitch = 50\n")
        };
        expect_err(&n("1.0", "1.0"), 4, "notes[0].end_s");
        expect_err(&n("1.0", "0.5"), 4, "notes[0].end_s");
        expect_err(&n("-0.1", "0.5"), 3, "notes[0].start_s");
        expect_err(&n("2.0", "2.5"), 3, "notes[0].start_s");
        // A note may run past the end of the score (it is cut off).
        assert!(parse(&n("1.0", "3.0")).is_ok());
    }

    #[test]
    fn overlapping_notes_on_one_string() {
        let text = "duration_s = 2.0\n\
                    [[notes]]\nstart_s = 0.5\nend_s = 1.5\npitch = \"E3\"\n\
                    [[notes]]\nstart_s = 0.0\nend_s = 0.8\npitch = \"D3\"\n";
        let e = expect_err(text, 3, "notes[0].start_s");
        assert!(
            e.message.contains("line 7") && e.message.contains("D string"),
            "{e}"
        );
        // The same times on different strings are a double stop, which is fine.
        let ok = "duration_s = 2.0\n\
                  [[notes]]\nstart_s = 0.5\nend_s = 1.5\npitch = \"A3\"\n\
                  [[notes]]\nstart_s = 0.0\nend_s = 0.8\npitch = \"D3\"\n";
        assert!(parse(ok).is_ok());
    }

    #[test]
    fn load_score_reports_missing_file() {
        let e = load_score(Path::new("/nonexistent/rosin/score.toml")).unwrap_err();
        assert_eq!(e.line, None);
        assert!(
            e.to_string()
                .starts_with("/nonexistent/rosin/score.toml: cannot read"),
            "{e}"
        );
    }
}

mod note_name_to_midi {
    use super::*;

    #[test]
    fn naturals_sharps_flats() {
        assert_eq!(note_name_to_midi("A4"), Some(69));
        assert_eq!(note_name_to_midi("C4"), Some(60));
        assert_eq!(note_name_to_midi("C-1"), Some(0));
        assert_eq!(note_name_to_midi("G9"), Some(127));
        assert_eq!(note_name_to_midi("D3"), Some(50));
        assert_eq!(note_name_to_midi("d3"), Some(50));
        assert_eq!(note_name_to_midi("F#3"), Some(54));
        assert_eq!(note_name_to_midi("F♯3"), Some(54));
        assert_eq!(note_name_to_midi("Bb2"), Some(46));
        assert_eq!(note_name_to_midi("bb2"), Some(46));
        assert_eq!(note_name_to_midi("B♭2"), Some(46));
        assert_eq!(note_name_to_midi("Cb3"), Some(47));
        assert_eq!(note_name_to_midi("B#2"), Some(48));
        assert_eq!(note_name_to_midi("E##3"), Some(54));
        assert_eq!(note_name_to_midi(" C2 "), Some(36));
    }

    #[test]
    fn rejects_malformed() {
        for bad in [
            "", "H3", "D", "D+3", "D 3", "3D", "Dx3", "D3.5", "D123", "#3",
        ] {
            assert_eq!(note_name_to_midi(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn equal_temperament_a440() {
        assert!((note_name_to_hz("A4").unwrap() - 440.0).abs() < 1e-12);
        assert!((note_name_to_hz("A3").unwrap() - 220.0).abs() < 1e-12);
        assert!((note_name_to_hz("C2").unwrap() - 65.406_391_3).abs() < 1e-6);
        assert!((note_name_to_hz("D3").unwrap() - 146.832_383_9).abs() < 1e-6);
        assert!((midi_to_hz(60.0) - 261.625_565_3).abs() < 1e-6);
    }
}
