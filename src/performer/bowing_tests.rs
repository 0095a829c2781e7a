//! Unit tests of the performer's dynamics mode, sustain pedal and bowing articulations
//! (issue 15 items 2, 3, 5): the controls the performer sends, sampled like the player does.

use super::articulation::{Articulation, CC_ARTICULATION};
use super::dynamics::{DynamicsMode, min_bow_force_n};
use super::mapping::max_bow_force_n;
use super::*;
use crate::bow::friction::FrictionCurve;
use crate::controls::StringControls;
use crate::string::string_set;

fn performer(set: &str, live: &LiveControls) -> Performer {
    let mut p = Performer::new(&PerformerConfig::default(), string_set(set).unwrap());
    p.set_live(live);
    p
}

fn on(key: u8, velocity: f64) -> Event {
    Event::note_on(key, velocity)
}

fn off(key: u8) -> Event {
    Event::NoteOff {
        channel: 0,
        key,
        note_id: None,
    }
}

fn cc(cc: u8, value: f64) -> Event {
    Event::ControlChange {
        channel: 0,
        cc,
        value,
    }
}

/// String `i`'s controls every 1/1500 s (32 samples at 48 kHz) from `t0_s` to `t1_s`.
fn trace(p: &mut Performer, i: usize, t0_s: f64, t1_s: f64) -> Vec<(f64, StringControls)> {
    let n = ((t1_s - t0_s) * 1500.0) as usize;
    (1..=n)
        .map(|k| {
            let t = t0_s + k as f64 / 1500.0;
            (t, p.controls_at(t).strings[i])
        })
        .collect()
}

/// The sustained controls of `key` played with `articulation` (keyswitch), 0.6 s in.
fn sustained(articulation: Articulation, key: u8) -> StringControls {
    let mut p = performer("cello", &LiveControls::default());
    p.handle(&on(articulation.keyswitch(), 1.0), 0.0);
    p.handle(&off(articulation.keyswitch()), 0.0);
    p.handle(&on(key, 0.5), 0.01);
    let i = (0..4).find(|&i| p.string_key(i) == Some(key)).unwrap();
    trace(&mut p, i, 0.0, 0.6).last().unwrap().1
}

mod dynamics {
    use super::*;

    /// Issue 15 item 6: in dynamics mode, over the controller's whole range (128 values)
    /// and for every note 0..=24 semitones above each open string of the cello and the
    /// violin, with a ±6 dB level correction, the sustained force the performer sends lies
    /// strictly inside Schelleng's F_min..F_max of the speed and β it sends; speed rises
    /// and β falls with the controller. Each source drives it; with the mode off CC11 only
    /// scales the speed (as before).
    #[test]
    fn every_note_inside_the_window() {
        let curve = FrictionCurve::FC_H;
        for set in ["cello", "violin"] {
            for (mode, cc_num) in [
                (DynamicsMode::Cc11, Some(11)),
                (DynamicsMode::Cc1, Some(1)),
                (DynamicsMode::Breath, Some(2)),
                (DynamicsMode::Pressure, None),
            ] {
                let live = LiveControls {
                    dynamics: mode,
                    bow_speed_mps: 0.15,
                    ..LiveControls::default()
                };
                let mut p = performer(set, &live);
                let mut levels = NoteLevels::NONE;
                for (i, row) in levels.db.iter_mut().enumerate() {
                    for (s, db) in row.iter_mut().enumerate() {
                        *db = 6.0 * (((i * 7 + s * 3) % 5) as f64 / 2.0 - 1.0);
                    }
                }
                p.set_note_levels(&levels);
                let opens: Vec<f64> = string_set(set)
                    .unwrap()
                    .strings
                    .iter()
                    .map(|s| s.open_freq_hz)
                    .collect();
                let mut t = 0.0;
                for (i, &open) in opens.iter().enumerate() {
                    let z0 = string_set(set).unwrap().strings[i].z0_kg_s();
                    let open_key = crate::util::key::hz_to_key(open).round() as u8;
                    for key in open_key..=open_key + 24 {
                        p.handle(
                            &Event::NoteOn {
                                channel: 0,
                                key,
                                velocity: 0.5,
                                note_id: None,
                                string: Some(i as u8),
                            },
                            t,
                        );
                        let mut last: Option<StringControls> = None;
                        for k in (0..=127).step_by(3).chain([127]) {
                            let value = f64::from(k) / 127.0;
                            let e = match cc_num {
                                Some(n) => cc(n, value),
                                None => Event::ChannelPressure { channel: 0, value },
                            };
                            p.handle(&e, t);
                            t += 1.0;
                            let c = p.controls_at(t).strings[i];
                            let (v, b, f) = (c.bow_speed_mps.abs(), c.beta, c.bow_force_n);
                            let fmin = min_bow_force_n(&curve, v, z0, b);
                            let fmax = max_bow_force_n(&curve, v, z0, b);
                            assert!(
                                f > fmin && f < fmax,
                                "{set} {mode:?} string {i} key {key} value {value}: {f} N \
                                 not in {fmin}..{fmax}"
                            );
                            if let Some(l) = last
                                && k > 0
                            {
                                assert!(v > l.bow_speed_mps.abs() && b <= l.beta, "{key} {k}");
                            }
                            last = Some(c);
                        }
                        p.handle(&off(key), t);
                        t += 1.0;
                    }
                }
            }
        }
    }

    /// Dynamics mode off (the default): CC11 scales the speed alone, velocity sets it.
    #[test]
    fn off_keeps_the_separate_mappings() {
        let mut p = performer("cello", &LiveControls::default());
        p.handle(&on(50, 0.5), 0.0);
        let full = p.controls_at(1.0).strings[2];
        p.handle(&cc(11, 0.5), 1.0);
        let half = p.controls_at(2.0).strings[2];
        assert!((half.bow_speed_mps / full.bow_speed_mps - 0.5).abs() < 1e-3);
        assert_eq!(half.beta, full.beta);
        // On: CC11 at ½ is the base speed; louder is faster, heavier, nearer the bridge.
        let mut p = performer(
            "cello",
            &LiveControls {
                dynamics: DynamicsMode::Cc11,
                ..LiveControls::default()
            },
        );
        p.handle(&on(50, 0.1), 0.0);
        let mf = p.controls_at(1.0).strings[2];
        assert!(
            (mf.bow_speed_mps - 0.1).abs() < 1e-6,
            "velocity does not move it"
        );
        p.handle(&cc(11, 1.0), 1.0);
        let ff = p.controls_at(2.0).strings[2];
        assert!(ff.bow_speed_mps > 3.9 * mf.bow_speed_mps);
        assert!(ff.bow_force_n > 3.0 * mf.bow_force_n && ff.beta < 0.9 * mf.beta);
    }
}

mod sustain {
    use super::*;

    /// Pedal down: a released stopped note's bow lifts but its finger stays (no damping,
    /// the stopped pitch) until the pedal is up; then the finger damps it. Without the
    /// pedal the finger damps it at once.
    #[test]
    fn pedal_holds_the_finger() {
        let mut p = performer("cello", &LiveControls::default());
        p.handle(&cc(64, 1.0), 0.0);
        p.handle(&on(52, 0.5), 0.0); // E3 on D
        p.handle(&off(52), 0.5);
        for (t, c) in trace(&mut p, 2, 0.6, 2.0) {
            assert_eq!(c.bow_force_n, 0.0, "{t}");
            assert_eq!(c.damping_per_s, 0.0, "{t}");
            assert!(c.pitch_hz > 160.0, "finger stays {t}");
        }
        p.handle(&cc(64, 0.0), 2.0);
        let c = p.controls_at(2.05).strings[2];
        assert!((c.damping_per_s - 30.0).abs() < 1e-9 && c.pitch_hz > 160.0);
        // Once damped the finger lifts.
        assert_eq!(p.controls_at(3.0).strings[2].pitch_hz, 0.0);

        let mut q = performer("cello", &LiveControls::default());
        q.handle(&on(52, 0.5), 0.0);
        q.handle(&off(52), 0.5);
        assert!(q.controls_at(0.6).strings[2].damping_per_s > 0.0);
    }

    /// A new note on a string the pedal holds takes it as a new stroke (re-bowed, the
    /// other direction, the finger moved); a plucked note is held like a bowed one;
    /// CC121 lets the pedal up; in MPE the master's pedal holds member notes.
    #[test]
    fn legato_pizz_reset_and_mpe() {
        let mut p = performer("cello", &LiveControls::default());
        p.handle(&cc(64, 1.0), 0.0);
        p.handle(&on(52, 0.5), 0.0);
        let dir = p.bow_direction(2);
        p.handle(&off(52), 0.5);
        p.handle(&on(53, 0.5), 0.7); // F3, same string
        assert!(p.is_bowing(2) && p.bow_direction(2) == -dir, "a new stroke");
        let c = p.controls_at(0.8).strings[2];
        assert!((c.pitch_hz / mapping::key_freq_hz(53.0) - 1.0).abs() < 0.01);
        p.handle(&off(53), 1.0);
        // Pizz: held too.
        p.handle(&on(super::super::KEYSWITCH_PIZZ, 1.0), 1.1);
        p.handle(&on(45, 0.5), 1.2); // A2 on G
        p.handle(&off(45), 1.3);
        assert_eq!(p.controls_at(1.5).strings[1].damping_per_s, 0.0);
        p.handle(&cc(121, 0.0), 1.6);
        assert!(p.controls_at(1.7).strings[1].damping_per_s > 0.0);
        assert!(p.controls_at(1.7).strings[2].damping_per_s > 0.0);

        let config = PerformerConfig {
            channel_mode: ChannelMode::Mpe,
            ..PerformerConfig::default()
        };
        let mut m = Performer::new(&config, string_set("cello").unwrap());
        m.handle(
            &Event::ControlChange {
                channel: 0,
                cc: 64,
                value: 1.0,
            },
            0.0,
        );
        let note = |on: bool| {
            if on {
                Event::NoteOn {
                    channel: 3,
                    key: 52,
                    velocity: 0.5,
                    note_id: None,
                    string: None,
                }
            } else {
                Event::NoteOff {
                    channel: 3,
                    key: 52,
                    note_id: None,
                }
            }
        };
        m.handle(&note(true), 0.0);
        m.handle(&note(false), 0.5);
        assert_eq!(m.controls_at(0.7).strings[2].damping_per_s, 0.0);
        m.handle(
            &Event::ControlChange {
                channel: 0,
                cc: 64,
                value: 0.0,
            },
            0.8,
        );
        assert!(m.controls_at(0.9).strings[2].damping_per_s > 0.0);
    }
}

mod articulations {
    use super::*;

    /// Keyswitches 26..=34 choose the articulation (and arco), 35 is swallowed, none
    /// sound; key 24 goes back to détaché; CC21 chooses by zone.
    #[test]
    fn keyswitches_and_cc21() {
        let mut p = performer("cello", &LiveControls::default());
        p.handle(&on(25, 1.0), 0.0);
        for a in Articulation::ALL {
            p.handle(&on(a.keyswitch(), 1.0), 0.0);
            assert_eq!(p.articulation(), a);
            assert!(!p.is_pizz());
        }
        p.handle(&on(35, 1.0), 0.0);
        assert_eq!(p.articulation(), Articulation::ColLegno);
        assert!(
            (0..4).all(|i| p.string_key(i).is_none()),
            "keyswitches sound nothing"
        );
        p.handle(&on(24, 1.0), 0.0);
        assert_eq!(p.articulation(), Articulation::Detache);
        p.handle(&cc(CC_ARTICULATION, 45.0 / 127.0), 0.0);
        assert_eq!(p.articulation(), Articulation::Spiccato);
        p.handle(&cc(0, 0.0), 0.0);
        p.handle(&on(50, 0.5), 0.1);
        // A note keeps the articulation of its note on.
        p.handle(&cc(CC_ARTICULATION, 0.0), 0.2);
        let forces: Vec<f64> = trace(&mut p, 2, 0.2, 1.0)
            .iter()
            .map(|x| x.1.bow_force_n)
            .collect();
        assert!(forces.contains(&0.0), "still bouncing");
    }

    /// Martelé: the force at the start (the bite, ≥ 0.9 F_max before the bow moves) is over
    /// 1.5× the sustained force, which is lower than détaché's; the bow moves fast, then
    /// slows.
    #[test]
    fn martele_bites_then_releases() {
        let mut p = performer("cello", &LiveControls::default());
        p.handle(&on(Articulation::Martele.keyswitch(), 1.0), 0.0);
        p.handle(&on(50, 0.5), 0.0);
        let tr = trace(&mut p, 2, 0.0, 0.6);
        let peak = tr
            .iter()
            .take(45)
            .map(|x| x.1.bow_force_n)
            .fold(0.0, f64::max);
        let sustain = tr.last().unwrap().1;
        let det = sustained(Articulation::Detache, 50);
        eprintln!(
            "martelé: peak {peak:.2} N, sustained {:.2} N (détaché {:.2} N)",
            sustain.bow_force_n, det.bow_force_n
        );
        assert!(
            peak > 1.5 * sustain.bow_force_n,
            "{peak} vs {}",
            sustain.bow_force_n
        );
        assert!(sustain.bow_force_n < det.bow_force_n);
        let fast = tr
            .iter()
            .take(90)
            .map(|x| x.1.bow_speed_mps.abs())
            .fold(0.0, f64::max);
        assert!(fast > 1.5 * sustain.bow_speed_mps.abs());
        // The bow is still while the bite builds.
        assert_eq!(tr[10].1.bow_speed_mps, 0.0);
        assert!(tr[10].1.bow_force_n > sustain.bow_force_n);
    }

    /// Spiccato: the force is zero between strokes (the bow in the air), the bow lands at
    /// the rate set, the bounces of one note in one direction and the next note the other
    /// way; tremolo: the bow stays on the string and reverses at its rate (within 1 %).
    #[test]
    fn spiccato_and_tremolo_rates() {
        for (a, rate) in [(Articulation::Spiccato, 9.0), (Articulation::Tremolo, 14.0)] {
            let live = LiveControls {
                stroke_rates: articulation::StrokeRates {
                    spiccato_rate_hz: 9.0,
                    tremolo_rate_hz: 14.0,
                },
                ..LiveControls::default()
            };
            let mut p = performer("cello", &live);
            p.handle(&on(a.keyswitch(), 1.0), 0.0);
            p.handle(&on(50, 0.5), 0.0);
            let tr = trace(&mut p, 2, 0.0, 2.0);
            // Events: bow reversals (tremolo) or landings (spiccato).
            let mut events = Vec::new();
            let mut last = 0.0f64;
            for w in tr.windows(2) {
                let (t, c) = w[1];
                match a {
                    Articulation::Spiccato => {
                        if w[0].1.bow_force_n == 0.0 && c.bow_force_n > 0.0 {
                            events.push(t);
                        }
                        assert!(c.bow_speed_mps >= 0.0, "one direction");
                    }
                    _ => {
                        if c.bow_speed_mps != 0.0 {
                            if last != 0.0 && c.bow_speed_mps.signum() != last.signum() {
                                events.push(t);
                            }
                            last = c.bow_speed_mps;
                        }
                    }
                }
            }
            let measured = (events.len() - 1) as f64 / (events[events.len() - 1] - events[0]);
            assert!(
                (measured / rate - 1.0).abs() < 0.01,
                "{a:?}: {measured} strokes/s"
            );
            let off_string = tr.iter().filter(|x| x.1.bow_force_n == 0.0).count();
            match a {
                Articulation::Spiccato => {
                    assert!(off_string > tr.len() / 20, "{off_string}");
                    // In the air the bow turns: no speed between the bounces.
                    let air = tr.iter().filter(|x| x.1.bow_force_n == 0.0 && x.0 > 0.1);
                    assert!(air.clone().any(|x| x.1.bow_speed_mps.abs() < 0.01));
                    // The next note: the other bow direction.
                    p.handle(&off(50), 2.0);
                    p.handle(&on(50, 0.5), 2.1);
                    let next = trace(&mut p, 2, 2.1, 2.3);
                    assert!(next.iter().all(|x| x.1.bow_speed_mps <= 0.0));
                    assert!(next.iter().any(|x| x.1.bow_speed_mps < 0.0));
                }
                _ => assert!(off_string <= 2, "tremolo stays on the string"),
            }
        }
    }

    /// Sul ponticello β nearer the bridge, sul tasto further; flautando lighter and faster;
    /// col legno: a short strike at the bowing point, never the bow.
    #[test]
    fn contact_point_and_col_legno() {
        let ord = sustained(Articulation::Detache, 52);
        let pont = sustained(Articulation::SulPonticello, 52);
        let tasto = sustained(Articulation::SulTasto, 52);
        let flaut = sustained(Articulation::Flautando, 52);
        for (name, c) in [
            ("ord", ord),
            ("pont", pont),
            ("tasto", tasto),
            ("flaut", flaut),
        ] {
            eprintln!(
                "{name}: {:.2} N, {:.3} m/s, β {:.3}",
                c.bow_force_n, c.bow_speed_mps, c.beta
            );
        }
        assert!(pont.beta < 0.5 * ord.beta && tasto.beta > 1.5 * ord.beta);
        assert!(flaut.bow_force_n < 0.8 * ord.bow_force_n);
        assert!(flaut.bow_speed_mps.abs() > 2.0 * ord.bow_speed_mps.abs());

        let mut p = performer("cello", &LiveControls::default());
        p.handle(&on(Articulation::ColLegno.keyswitch(), 1.0), 0.0);
        p.handle(&on(52, 0.8), 0.0);
        let strike = p.take_plucks()[2].expect("struck");
        assert!(strike.duration_s < 0.001);
        assert!((strike.position_beta - ord.beta).abs() < 1e-9);
        for (t, c) in trace(&mut p, 2, 0.0, 0.5) {
            assert_eq!((c.bow_force_n, c.bow_speed_mps), (0.0, 0.0), "{t}");
            assert!(c.pitch_hz > 160.0);
        }
    }

    /// Legato: a note 20 ms after the previous one ends (the bow still lifting) is slurred:
    /// no new stroke, the same direction, the force back to the sustained force; détaché
    /// re-bows it.
    #[test]
    fn legato_slurs_a_small_gap() {
        for (a, slurred) in [(Articulation::Legato, true), (Articulation::Detache, false)] {
            let mut p = performer("cello", &LiveControls::default());
            p.handle(&on(a.keyswitch(), 1.0), 0.0);
            p.handle(&on(50, 0.5), 0.0);
            let dir = p.bow_direction(2);
            let before = trace(&mut p, 2, 0.0, 0.5).last().unwrap().1;
            p.handle(&off(50), 0.5);
            p.handle(&on(52, 0.5), 0.52);
            assert_eq!(p.bow_direction(2) == dir, slurred, "{a:?}");
            let c = p.controls_at(0.521).strings[2];
            if slurred {
                assert!((c.bow_force_n / before.bow_force_n - 1.0).abs() < 0.05);
                assert_eq!(c.bow_speed_mps, before.bow_speed_mps);
            } else {
                assert!(c.bow_force_n < 0.5 * before.bow_force_n, "re-attacked");
            }
        }
    }
}
