//! MIDI files and performed scores: the example phrase's TOML and MIDI forms agree, and
//! `render_performance` cuts an event list into blocks exactly as the Player expects.
//!
//! `examples/phrase.mid` is generated from `examples/phrase.toml`: run
//! `ROSIN_WRITE_PHRASE_MID=1 cargo test -p rosin --test midi phrase_mid_is_generated`
//! (what `cargo xtask phrase-midi` does) after editing the TOML.

use rosin::engine::Probe;
use rosin::midi_file::{read_smf, write_smf};
use rosin::performer::{Event, TimedEvent};
use rosin::render::{PERFORMANCE_BLOCK, PerformanceSink, event_sample, render_performance};
use rosin::score::{KEYSWITCH_ARCO, KEYSWITCH_PIZZ, Score, load_score, performance_events};
use std::path::{Path, PathBuf};

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name)
}

fn phrase() -> Score {
    load_score(&example("phrase.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// The MIDI bytes of `examples/phrase.toml`.
fn phrase_midi_bytes() -> Vec<u8> {
    let score = phrase();
    write_smf(&performance_events(&score), score.duration_s).expect("representable in MIDI")
}

#[test]
fn phrase_mid_is_generated() {
    let path = example("phrase.mid");
    let bytes = phrase_midi_bytes();
    if std::env::var_os("ROSIN_WRITE_PHRASE_MID").is_some() {
        let temp = path.with_extension("mid.tmp");
        std::fs::write(&temp, &bytes).unwrap();
        std::fs::rename(&temp, &path).unwrap();
        eprintln!("wrote {}", path.display());
    }
    let committed = std::fs::read(&path).expect("examples/phrase.mid");
    assert!(
        committed == bytes,
        "examples/phrase.mid ({} bytes) is not what examples/phrase.toml gives ({} bytes): \
         run `cargo xtask phrase-midi`",
        committed.len(),
        bytes.len()
    );
}

#[test]
fn phrase_mid_plays_the_toml_events() {
    let score = phrase();
    let expected = performance_events(&score);
    let midi = read_smf(&phrase_midi_bytes(), Path::new("phrase.mid")).unwrap();
    assert_eq!(midi.events.len(), expected.len());
    assert_eq!(midi.end_s, score.duration_s);
    for (i, ((t, e), (tm, em))) in expected.iter().zip(&midi.events).enumerate() {
        // Times on the 1 ms grid of the file, values at MIDI resolution already.
        assert!((t - tm).abs() < 1e-9, "event {i}: {t} s vs {tm} s");
        let e = match *e {
            Event::NoteOn {
                channel,
                key,
                velocity,
                note_id,
                ..
            } => Event::NoteOn {
                channel,
                key,
                velocity,
                note_id,
                string: None,
            },
            other => other,
        };
        assert_eq!(&e, em, "event {i} at {t} s");
    }
}

#[test]
fn phrase_has_the_promised_content() {
    let score = phrase();
    assert!((10.0..=15.0).contains(&score.duration_s));
    let events = performance_events(&score);
    let ons: Vec<(f64, u8)> = events
        .iter()
        .filter_map(|&(t, e)| match e {
            Event::NoteOn { key, .. } if key > KEYSWITCH_PIZZ => Some((t, key)),
            _ => None,
        })
        .collect();
    // A C-major scale C3 (48) .. C4 (60) in the first 4 s.
    let scale: Vec<u8> = ons.iter().filter(|o| o.0 < 4.0).map(|o| o.1).collect();
    assert_eq!(scale, [48, 50, 52, 53, 55, 57, 59, 60]);
    // Legato: some note-on at the instant its string's previous note ends, before its off.
    let legato = events.windows(2).any(|w| {
        matches!((w[0], w[1]), ((t0, Event::NoteOn { key: a, .. }), (t1, Event::NoteOff { key: b, .. })) if t0 == t1 && a != b && a > KEYSWITCH_PIZZ)
    });
    assert!(legato);
    // Double stops: two note-ons at one instant.
    let double_stops = ons.windows(2).filter(|w| w[0].0 == w[1].0).count();
    assert!(double_stops >= 3, "{double_stops}");
    // An open-string drone: C2 held for at least 3 s.
    let c2 = score
        .notes
        .iter()
        .find(|n| n.key == Some(36))
        .expect("a C2 drone");
    assert!(c2.end_s - c2.start_s >= 3.0);
    // Vibrato: the bend swings both ways.
    let bends: Vec<f64> = events
        .iter()
        .filter_map(|&(_, e)| match e {
            Event::PitchBend { value, .. } => Some(value),
            _ => None,
        })
        .collect();
    assert!(bends.iter().any(|&b| b > 0.04) && bends.iter().any(|&b| b < -0.04));
    // Pizzicato through the keyswitch, and back to arco.
    let switches: Vec<u8> = events
        .iter()
        .filter_map(|&(_, e)| match e {
            Event::NoteOn { key, .. } if key <= KEYSWITCH_PIZZ => Some(key),
            _ => None,
        })
        .collect();
    assert_eq!(switches, [KEYSWITCH_PIZZ, KEYSWITCH_ARCO]);
    let pizz = score
        .notes
        .iter()
        .filter(|n| n.articulation == rosin::score::Articulation::Pizz)
        .count();
    assert!(pizz >= 3, "{pizz}");
}

/// A test double of the Player: records every call and writes the absolute sample index
/// to the left channel (its negative to the right) and to the probes.
#[derive(Default)]
struct Recorder {
    pos: usize,
    /// (block start, block length, events, with probes)
    calls: Vec<(usize, usize, Vec<TimedEvent>, bool)>,
}

impl Recorder {
    fn play(&mut self, events: &[TimedEvent], left: &mut [f32], right: &mut [f32], probes: bool) {
        assert_eq!(left.len(), right.len());
        assert!(events.windows(2).all(|w| w[0].sample <= w[1].sample));
        assert!(events.iter().all(|e| e.sample < left.len()));
        for (i, (l, r)) in left.iter_mut().zip(right.iter_mut()).enumerate() {
            *l = (self.pos + i) as f32;
            *r = -*l;
        }
        self.calls
            .push((self.pos, left.len(), events.to_vec(), probes));
        self.pos += left.len();
    }
}

impl PerformanceSink for Recorder {
    fn process(&mut self, events: &[TimedEvent], left: &mut [f32], right: &mut [f32]) {
        self.play(events, left, right, false);
    }

    fn process_with_probes(
        &mut self,
        events: &[TimedEvent],
        left: &mut [f32],
        right: &mut [f32],
        probes: &mut [Probe],
    ) {
        assert_eq!(probes.len(), left.len());
        for (i, p) in probes.iter_mut().enumerate() {
            p.bridge_force_n = (self.pos + i) as f64;
        }
        self.play(events, left, right, true);
    }

    fn latency_samples(&self) -> usize {
        7
    }
}

#[test]
fn render_performance_cuts_blocks_and_places_events_exactly() {
    let off = |key| Event::NoteOff {
        channel: 0,
        key,
        note_id: None,
    };
    let rate = 44_100.0;
    // 1.0 s = 44100 samples; events at round(t × rate), one per block boundary case.
    let events = vec![
        (0.0, off(1)),
        (511.4 / rate, off(2)),     // sample 511: last of block 0
        (511.6 / rate, off(3)),     // sample 512: first of block 1
        (512.0 / rate, off(4)),     // the same sample, kept in order
        (0.5, off(5)),              // sample 22050
        (1.0 - 0.4 / rate, off(6)), // sample 44100: the end, dropped
        (2.0, off(7)),              // dropped
    ];
    let mut sink = Recorder::default();
    let r = render_performance(&mut sink, &events, rate, 1.0, false);
    assert_eq!((r.left.len(), r.right.len()), (44_100, 44_100));
    assert_eq!(r.dropped_events, 2);
    assert_eq!(r.latency_samples, 7);
    assert!(r.probes.is_none());
    // Every block at most 512 samples, contiguous, covering the render.
    assert!(
        sink.calls
            .iter()
            .all(|c| c.1 <= PERFORMANCE_BLOCK && c.1 > 0 && !c.3)
    );
    assert_eq!(sink.calls.iter().map(|c| c.1).sum::<usize>(), 44_100);
    assert!(r.left.iter().enumerate().all(|(i, &x)| x == i as f32));
    assert!(r.right.iter().enumerate().all(|(i, &x)| x == -(i as f32)));
    // Each event once, at its exact absolute sample, in order.
    let placed: Vec<(usize, Event)> = sink
        .calls
        .iter()
        .flat_map(|(start, _, evs, _)| evs.iter().map(move |e| (start + e.sample, e.event)))
        .collect();
    assert_eq!(
        placed,
        [
            (0, off(1)),
            (511, off(2)),
            (512, off(3)),
            (512, off(4)),
            (22_050, off(5))
        ]
    );
    for (t, _) in &events[..5] {
        assert!(placed.iter().any(|p| p.0 == event_sample(*t, rate)));
    }
}

#[test]
fn render_performance_with_probes_plays_the_whole_phrase() {
    let score = phrase();
    let events = performance_events(&score);
    let mut sink = Recorder::default();
    let r = render_performance(
        &mut sink,
        &events,
        score.sample_rate_hz,
        score.duration_s,
        true,
    );
    let total = (score.duration_s * score.sample_rate_hz).round() as usize;
    assert_eq!(r.left.len(), total);
    let probes = r.probes.expect("probes asked for");
    assert_eq!(probes.bridge_force_n.len(), total);
    assert!(
        probes
            .bridge_force_n
            .iter()
            .enumerate()
            .all(|(i, &x)| x == i as f64)
    );
    assert!(sink.calls.iter().all(|c| c.3));
    let delivered: usize = sink.calls.iter().map(|c| c.2.len()).sum();
    assert_eq!(delivered + r.dropped_events, events.len());
    // Notes end by 14.2 s < 15 s: nothing of the phrase is dropped.
    assert_eq!(r.dropped_events, 0);
}
