//! Samples per second of output for the musician's instrument (issue 6): the `Player` at
//! its defaults (`PlayerConfig::new`: cello strings on the cello body, friction curve,
//! stiffness, finger-stopped damping, torsion at 192 kHz internal, radiated stereo
//! output) with one note bowed and three strings ringing, against the same-run baseline
//! of the engine without torsion (96 kHz, bridge force, the same note) — the ratio is the
//! cost of the musician's defaults. Each iteration renders 1 s of 48 kHz output in
//! 64-sample blocks, as a host would.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rosin::controls::BowControls;
use rosin::engine::{Engine, EngineConfig};
use rosin::performer::{Event, TimedEvent};
use rosin::player::{Player, PlayerConfig};
use std::hint::black_box;

const RATE: f64 = 48_000.0;
const BLOCK: usize = 64;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("player");
    group.throughput(Throughput::Elements(RATE as u64));
    group.sample_size(10);

    let mut player = Player::new(&PlayerConfig::new(RATE));
    let note = [TimedEvent {
        sample: 0,
        event: Event::note_on(50, 0.7),
    }];
    let (mut left, mut right) = ([0.0f32; BLOCK], [0.0f32; BLOCK]);
    player.process(&note, &mut left, &mut right);
    group.bench_function("musician defaults (torsion, radiated), 1 s", |b| {
        b.iter(|| {
            for _ in 0..(RATE as usize / BLOCK) {
                player.process(&[], &mut left, &mut right);
                black_box((&left, &right));
            }
        })
    });

    let mut engine = Engine::new(&EngineConfig::new(RATE));
    let mut controls = BowControls::default();
    controls.strings[2].pitch_hz = 146.8;
    controls.strings[2].bow_force_n = 0.8;
    controls.strings[2].bow_speed_mps = 0.1;
    controls.strings[2].beta = 0.1;
    let mut out = [0.0f32; BLOCK];
    group.bench_function("baseline: engine, no torsion, bridge force, 1 s", |b| {
        b.iter(|| {
            for _ in 0..(RATE as usize / BLOCK) {
                engine.process(&controls, &mut out);
                black_box(&out);
            }
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
