//! Unit tests of score parsing and validation.

use super::*;
use crate::bow::{ContactParams, FrictionCurve};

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

    /// `tail_s`: 2 s by default in a performed score, none in a research score unless given;
    /// the render lasts max(duration_s, last note end) + tail_s, or exactly duration_s.
    #[test]
    fn tail_and_render_duration() {
        let note = "[[notes]]\nstart_s = 0.5\nend_s = 3.0\npitch = \"D3\"\n";
        let performed = |top: &str| parse(&format!("duration_s = 2.0\n{top}{note}")).unwrap();
        let research =
            |top: &str| parse(&format!("duration_s = 2.0\n{top}{note}[controls]\n")).unwrap();
        let s = performed("");
        assert_eq!(s.tail_s, Some(DEFAULT_TAIL_S));
        assert_eq!(s.render_duration_s(), 3.0 + DEFAULT_TAIL_S);
        assert_eq!(performed("tail_s = 0.5\n").render_duration_s(), 3.5);
        assert_eq!(performed("tail_s = 0\n").render_duration_s(), 3.0);
        // The score's end rules when it is later than the last note.
        let long = parse("duration_s = 10.0\ntail_s = 1.5\n").unwrap();
        assert_eq!(long.render_duration_s(), 11.5);
        // Research: exactly duration_s (the note past it is cut off) unless tail_s is given.
        let s = research("");
        assert_eq!((s.kind, s.tail_s), (ScoreKind::Research, None));
        assert_eq!(s.render_duration_s(), 2.0);
        assert_eq!(research("tail_s = 1.0\n").render_duration_s(), 4.0);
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

    /// Issue 14: a 309-digit number is echoed in 12 significant digits at most, a
    /// 100 000-character text or key cut to 60 characters and "…".
    #[test]
    fn huge_values_are_echoed_short() {
        let big = format!("1{}.0", "0".repeat(308));
        let long = "x".repeat(100_000);
        let note = |k: &str, v: &str| {
            let mut n = vec![
                ("start_s", "0.0".to_owned()),
                ("end_s", "0.5".to_owned()),
                ("pitch", "\"D3\"".to_owned()),
            ];
            match n.iter_mut().find(|(key, _)| *key == k) {
                Some(slot) => slot.1 = v.to_owned(),
                None => n.push((k, v.to_owned())),
            }
            let body: String = n.iter().map(|(k, v)| format!("{k} = {v}\n")).collect();
            format!("{MIN}[[notes]]\n{body}")
        };
        for (text, line, key, shown) in [
            (
                note("pitch", &big),
                5,
                "notes[0].pitch",
                "1e308 Hz is out of range",
            ),
            (
                note("end_s", &big),
                4,
                "notes[0].end_s",
                "1e308 s is out of range",
            ),
            (
                format!("duration_s = {big}\n"),
                1,
                "duration_s",
                "1e308 s is out of range",
            ),
            (
                format!("{MIN}sample_rate = {big}\n"),
                2,
                "sample_rate",
                "1e308 Hz is out of range",
            ),
            (
                note("string", &format!("\"{long}\"")),
                6,
                "notes[0].string",
                "no string `x",
            ),
            (
                note("pitch", &format!("\"{long}\"")),
                5,
                "notes[0].pitch",
                "is not a note name",
            ),
            (
                format!("{MIN}[instrument]\nbody = \"{long}\"\n"),
                3,
                "instrument.body",
                "unknown body `x",
            ),
        ] {
            let e = expect_err(&text, line, key);
            let shown_text = e.to_string();
            assert!(
                shown_text.contains(shown),
                "{}",
                &shown_text[..200.min(shown_text.len())]
            );
            assert!(shown_text.len() < 400, "{} bytes", shown_text.len());
            assert!(!shown_text.contains(&"0".repeat(13)) && !shown_text.contains(&"x".repeat(61)));
        }
        // An unknown key of 100 000 characters: the key and serde's message are cut.
        let e = parse(&format!("{MIN}{long} = 1\n")).unwrap_err();
        assert!(e.to_string().len() < 600, "{} bytes", e.to_string().len());
        assert!(e.message.contains("unknown field"), "{}", e.message);
    }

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

    /// `bow_hair` (§3.5) and `[contact] memory` (§4.2), with their defaults and errors.
    #[test]
    fn bow_hair_and_contact_memory() {
        let d = parse("duration_s = 1.0\n").unwrap();
        assert_eq!(d.instrument.friction.hair, crate::bow::BowHair::Rigid);
        assert_eq!(
            d.instrument.friction.memory,
            crate::thermal::ContactMemory::Capped
        );
        let s = parse(
            "duration_s = 1.0\n[instrument]\nbow_hair = \"resistive:15\"\n[contact]\nmemory = \"Growing\"\n",
        )
        .unwrap();
        assert_eq!(
            s.instrument.friction.hair,
            crate::bow::BowHair::Resistive {
                resistance_kg_s: 15.0
            }
        );
        assert_eq!(
            s.instrument.friction.memory,
            crate::thermal::ContactMemory::Growing
        );
        let r = parse("duration_s = 1.0\n[instrument]\nbow_hair = \"ribbon:0.5\"\n").unwrap();
        assert!(matches!(
            r.instrument.friction.hair,
            crate::bow::BowHair::Ribbon(_)
        ));
        let e = expect_err(
            "duration_s = 1.0\n[instrument]\nbow_hair = \"soft\"\n",
            3,
            "instrument.bow_hair",
        );
        assert!(e.message.contains("valid: off"), "{}", e.message);
        expect_err(
            "duration_s = 1.0\n[instrument]\nbow_hair = \"resistive:0\"\n",
            3,
            "instrument.bow_hair",
        );
        expect_err(
            "duration_s = 1.0\n[contact]\nmemory = \"forever\"\n",
            3,
            "contact.memory",
        );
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
            "duration_s = 1.0\n[instrument]\nstrings = \"banjo\"\n",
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
    fn bad_tail() {
        for v in ["-0.1", "60.5", "nan", "inf", "-inf"] {
            let e = expect_err(&format!("duration_s = 1.0\ntail_s = {v}\n"), 2, "tail_s");
            assert!(e.message.contains("out of range"), "{v}: {e}");
            assert!(e.message.contains("at most 60 s"), "{v}: {e}");
        }
        expect_err("duration_s = 1.0\ntail_s = \"long\"\n", 2, "tail_s");
        assert!(parse("duration_s = 1.0\ntail_s = 60\n").is_ok());
        // With a tail, a note ends the render, so its end is bounded like duration_s.
        let late = |top: &str, controls: &str| {
            format!(
                "duration_s = 1.0\n{top}[[notes]]\nstart_s = 0.0\nend_s = 700.0\npitch = 50\n{controls}"
            )
        };
        let e = expect_err(&late("", ""), 4, "notes[0].end_s");
        assert!(e.message.contains("600 s"), "{e}");
        expect_err(&late("tail_s = 1\n", "[controls]\n"), 5, "notes[0].end_s");
        // A research score without a tail cuts the note off: no limit.
        assert!(parse(&late("", "[controls]\n")).is_ok());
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

mod performed {
    use super::*;
    use crate::performer::Event;

    const PERFORMED: &str = r#"duration_s = 2.0
[output]
mode = "body-velocity"
gain_db = -6
[expression]
modulation = 0.5
pitch_bend = [[0.0, 0.0], [1.0, -0.5]]
[[notes]]
start_s = 0.0
end_s = 1.0
pitch = "D3"
velocity = 0.9
[[notes]]
start_s = 1.0
end_s = 1.5
pitch = "E3"
articulation = "pizz"
"#;

    #[test]
    fn fields_and_kind() {
        let s = parse(PERFORMED).unwrap();
        assert_eq!(s.kind, ScoreKind::Performed);
        assert_eq!(s.output.mode, crate::output::OutputMode::BodyVelocity);
        assert_eq!(s.output.gain_db, -6.0);
        assert_eq!(s.expression.modulation, Some(Lane::constant(0.5)));
        assert_eq!(s.expression.breath, None);
        let bend = s.expression.pitch_bend.as_ref().unwrap();
        assert_eq!(bend.points, [(0.0, 0.0), (1.0, -0.5)]);
        assert_eq!((s.notes[0].velocity, s.notes[0].key), (0.9, Some(50)));
        assert_eq!(s.notes[0].articulation, Articulation::Arco);
        assert_eq!(s.notes[1].velocity, DEFAULT_VELOCITY);
        assert_eq!(s.notes[1].articulation, Articulation::Pizz);
        assert!(!s.notes[0].string_forced);
        // [controls] makes it research; defaults elsewhere.
        assert_eq!(parse(GOOD).unwrap().kind, ScoreKind::Research);
        assert_eq!(parse(GOOD).unwrap().output, OutputSpec::default());
        assert_eq!(parse(MIN).unwrap().kind, ScoreKind::Performed);
    }

    #[test]
    fn bad_performed_values() {
        let note = |extra: &str| {
            format!(
                "duration_s = 1.0\n[[notes]]\nstart_s = 0\nend_s = 1\npitch = \"D3\"\n{extra}\n"
            )
        };
        for v in ["0", "-0.1", "1.01", "100"] {
            let e = expect_err(&note(&format!("velocity = {v}")), 6, "notes[0].velocity");
            assert!(e.message.contains("out of range"), "{e}");
        }
        expect_err(&note("velocity = \"loud\""), 6, "notes[0].velocity");
        let e = expect_err(&note("articulation = \"jete\""), 6, "notes[0].articulation");
        // (spiccato became an articulation with issue 15; jeté is not one.)
        assert!(e.message.contains("arco, pizz, detache"), "{e}");
        assert_eq!(
            parse(&note("articulation = \"Pizz\"")).unwrap().notes[0].articulation,
            Articulation::Pizz
        );
        let ex = |l: &str| format!("duration_s = 1.0\n[expression]\n{l}\n");
        expect_err(&ex("modulation = 1.2"), 3, "expression.modulation");
        expect_err(
            &ex("breath = [[0, 0.1], [1, -0.1]]"),
            3,
            "expression.breath",
        );
        expect_err(&ex("pitch_bend = -1.5"), 3, "expression.pitch_bend");
        assert!(parse(&ex("pitch_bend = -1.0")).is_ok());
        expect_err(&ex("vibrato = 0.5"), 3, "expression.vibrato");
        expect_err(
            &ex("timbre = [[0.5, 0.1], [0.2, 0.2]]"),
            3,
            "expression.timbre",
        );
        let out = |l: &str| format!("duration_s = 1.0\n[output]\n{l}\n");
        let e = expect_err(&out("mode = \"loud\""), 3, "output.mode");
        assert!(
            e.message.contains("bridge-force, body-velocity, radiated"),
            "{e}"
        );
        expect_err(&out("gain_db = 30"), 3, "output.gain_db");
        expect_err(&out("level = 1"), 3, "output.level");
        // A key outside MIDI in a performed score; fine with [controls].
        let high = "duration_s = 1.0\n[[notes]]\nstart_s = 0\nend_s = 1\npitch = 15000.0\n";
        expect_err(high, 5, "notes[0].pitch");
        assert!(parse(&format!("{high}[controls]\nbeta = 0.1\n")).is_ok());
    }

    #[test]
    fn research_scores_reject_performer_keys() {
        let research = "duration_s = 1.0\n[controls]\nbeta = 0.1\n";
        let e = expect_err(
            &format!(
                "{research}[[notes]]\nstart_s = 0\nend_s = 1\npitch = \"D3\"\nvelocity = 0.5\n"
            ),
            8,
            "notes[0].velocity",
        );
        assert!(e.message.contains("[controls] (line 2)"), "{e}");
        expect_err(
            &format!(
                "{research}[[notes]]\nstart_s = 0\nend_s = 1\npitch = \"D3\"\narticulation = \"arco\"\n"
            ),
            8,
            "notes[0].articulation",
        );
        let e = expect_err(
            &format!("{research}\n[expression]\nbreath = 0.5\n"),
            5,
            "expression",
        );
        assert!(e.message.contains("research score"), "{e}");
        // Order does not matter: [expression] before [controls].
        expect_err(
            "duration_s = 1.0\n[expression]\nbreath = 0.5\n[controls]\nbeta = 0.1\n",
            2,
            "expression",
        );
        expect_err(&format!("{research}[output]\ngain_db = 0\n"), 4, "output");
    }

    fn events(text: &str) -> Vec<(f64, Event)> {
        performance_events(&parse(text).unwrap())
    }

    fn on(key: u8, velocity: f64) -> Event {
        Event::NoteOn {
            channel: 0,
            key,
            velocity,
            note_id: None,
            string: None,
        }
    }

    fn off(key: u8) -> Event {
        Event::NoteOff {
            channel: 0,
            key,
            note_id: None,
        }
    }

    #[test]
    fn notes_legato_restrike_and_keyswitches() {
        let n = |s: f64, e: f64, p: &str, extra: &str| {
            format!("[[notes]]\nstart_s = {s}\nend_s = {e}\npitch = \"{p}\"\n{extra}\n")
        };
        let text = [
            "duration_s = 3.0\n".to_owned(),
            n(0.0, 0.5, "D3", "velocity = 0.5"),
            n(0.5, 1.0, "E3", "velocity = 1.0"), // legato from D3
            n(1.0, 1.5, "E3", ""),               // restruck E3
            n(1.5, 2.0, "G3", "articulation = \"pizz\""),
            n(2.0, 2.5, "A3", "articulation = \"pizz\""),
            n(2.5, 3.5, "D3", "string = \"D\""), // back to arco, past the end
        ]
        .concat();
        let v = |x: f64| f64::from(crate::midi_file::unit_to_7bit(x)) / 127.0;
        let d = v(DEFAULT_VELOCITY);
        let forced = Event::NoteOn {
            channel: 0,
            key: 50,
            velocity: d,
            note_id: None,
            string: Some(2),
        };
        let expected = vec![
            (0.0, on(50, v(0.5))),
            (0.5, on(52, 1.0)), // new note before the old one's off: legato
            (0.5, off(50)),
            (1.0, off(52)), // the same key again: off first, re-bowed
            (1.0, on(52, d)),
            (1.5, on(KEYSWITCH_PIZZ, 1.0)),
            (1.5, off(KEYSWITCH_PIZZ)),
            (1.5, on(55, d)),
            (1.5, off(52)),
            (2.0, on(57, d)), // still pizz: no keyswitch
            (2.0, off(55)),
            (2.5, on(KEYSWITCH_ARCO, 1.0)),
            (2.5, off(KEYSWITCH_ARCO)),
            (2.5, forced),
            (2.5, off(57)),
            (3.5, off(50)),
        ];
        assert_eq!(events(&text), expected);
        assert!((v(0.5) - 64.0 / 127.0).abs() < 1e-15);
    }

    #[test]
    fn hz_pitch_sends_its_nearest_key_and_a_tuning() {
        let ev = events("duration_s = 1.0\n[[notes]]\nstart_s = 0\nend_s = 1\npitch = 150.0\n");
        assert_eq!(
            ev[0].1,
            on(
                50,
                f64::from(crate::midi_file::unit_to_7bit(DEFAULT_VELOCITY)) / 127.0
            )
        );
        let Event::NoteTuning {
            key: 50, semitones, ..
        } = ev[1].1
        else {
            panic!("{:?}", ev[1]);
        };
        // 150 Hz is 12 log2(150 / 146.832) = 0.36951 semitones above D3.
        assert!((semitones - 0.369_51).abs() < 1e-5, "{semitones}");
    }

    #[test]
    fn lanes_are_sampled_every_5_ms_sending_changes() {
        // A ramp 0 -> 1 over 1 s: every 7-bit value once, 128 events; the constant lane
        // one event; the bend one event per distinct 14-bit value.
        let ev = events(
            "duration_s = 2.0\n[expression]\nbreath = [[0.0, 0.0], [1.0, 1.0]]\ntimbre = 0.25\n\
             pitch_bend = [[0.0, 0.0], [0.01, 0.5]]\n",
        );
        let breath: Vec<(f64, f64)> = ev
            .iter()
            .filter_map(|&(t, e)| match e {
                Event::ControlChange {
                    cc: CC_BREATH,
                    value,
                    ..
                } => Some((t, value)),
                _ => None,
            })
            .collect();
        assert_eq!(breath.len(), 128);
        assert_eq!(breath[0], (0.0, 0.0));
        assert_eq!(*breath.last().unwrap(), (1.0, 1.0));
        for w in breath.windows(2) {
            assert!(w[1].1 > w[0].1 && w[1].0 > w[0].0);
            // On the 5 ms grid.
            assert!((w[1].0 * CONTROL_RATE_HZ - (w[1].0 * CONTROL_RATE_HZ).round()).abs() < 1e-9);
        }
        let timbre: Vec<_> = ev
            .iter()
            .filter(|(_, e)| matches!(e, Event::ControlChange { cc: CC_TIMBRE, .. }))
            .collect();
        assert_eq!(
            timbre,
            [&(
                0.0,
                Event::ControlChange {
                    channel: 0,
                    cc: CC_TIMBRE,
                    value: 32.0 / 127.0
                }
            )]
        );
        let bends: Vec<(f64, f64)> = ev
            .iter()
            .filter_map(|&(t, e)| match e {
                Event::PitchBend { value, .. } => Some((t, value)),
                _ => None,
            })
            .collect();
        // Samples at 0, 5 and 10 ms: 0, 0.25 and 0.5 (at 14-bit resolution).
        assert_eq!(bends.len(), 3);
        assert_eq!(bends[0], (0.0, 0.0));
        assert!((bends[1].1 - 0.25).abs() < 1e-4 && (bends[2].1 - 0.5).abs() < 1e-4);
        assert_eq!(bends[2].0, 0.01);
        // Sorted by time overall.
        assert!(ev.windows(2).all(|w| w[0].0 <= w[1].0));
    }
}

#[test]
fn contact_ranges_name_the_first_value_out_of_range() {
    let names = ["area", "aspect", "thickness"];
    assert_eq!(check_contact_ranges(names, 1.0, 1.0, 1e-6), Ok(()));
    assert_eq!(
        check_contact_ranges(names, 1.0, 30.0, f64::NAN),
        Err("aspect 30: must be from 0.1 to 20".to_owned())
    );
    assert_eq!(
        check_contact_ranges(names, 1.0, 1.0, f64::NAN),
        Err("thickness NaN: must be from 5e-8 to 0.0001".to_owned())
    );
}
