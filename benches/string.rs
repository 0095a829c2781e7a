//! Samples per second of output for one bowed string (issue 2 benchmark):
//! (a) friction curve, transverse only, rigid body, no stiffness;
//! (b) the same with stiffness and the `cello` body;
//! and the whole 4-string cello (one string bowed, three ringing) for reference.
//! Each iteration renders 1 s of 48 kHz output through `Engine::process` in 64-sample
//! blocks, as a host would.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rosin::body::body_preset;
use rosin::controls::BowControls;
use rosin::engine::{Engine, EngineConfig};
use rosin::string::presets::CELLO_D3;
use rosin::string::{StringSet, string_set};
use std::hint::black_box;

const RATE: f64 = 48_000.0;
const BLOCK: usize = 64;

/// The D3 string alone.
static D_ONLY: StringSet = StringSet {
    name: "d-only",
    strings: &[CELLO_D3],
};

fn engine(set: &'static StringSet, body: &str, stiffness: bool) -> (Engine, BowControls) {
    let mut config = EngineConfig::new(RATE);
    config.string_set = set;
    config.body_modes = body_preset(body).unwrap().modes.to_vec();
    config.stiffness = stiffness;
    let engine = Engine::new(&config);
    let mut controls = BowControls::default();
    let idx = set.find("D").unwrap().0;
    controls.strings[idx].pitch_hz = 146.8;
    controls.strings[idx].bow_force_n = 0.7;
    controls.strings[idx].bow_speed_mps = 0.1;
    controls.strings[idx].beta = 0.1;
    (engine, controls)
}

fn one_second(engine: &mut Engine, controls: &BowControls, out: &mut [f32; BLOCK]) {
    for _ in 0..(RATE as usize / BLOCK) {
        engine.process(controls, out);
        black_box(&out);
    }
}

/// Baseline for ratios (the machines are shared and noisy): the floor of any waveguide at
/// this rate — one 654-sample recirculating delay loop at 96 kHz with a gain, taking every
/// second sample as output. 1 s of 48 kHz output per iteration.
fn baseline(buf: &mut [f64], pos: &mut usize) -> f64 {
    let n = buf.len();
    let mut acc = 0.0;
    for i in 0..(2 * RATE as usize) {
        let j = *pos;
        let k = if j + 1 == n { 0 } else { j + 1 };
        buf[j] = -0.999 * buf[k];
        *pos = k;
        if i & 1 == 1 {
            acc += buf[j];
        }
    }
    acc
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("string");
    group.sample_size(20);
    group.throughput(Throughput::Elements(RATE as u64));
    {
        let mut buf = vec![0.0; 654];
        buf[3] = 1.0;
        let mut pos = 0;
        group.bench_function("baseline_delay_loop", |b| {
            b.iter(|| black_box(baseline(&mut buf, &mut pos)))
        });
    }
    let cases: [(&str, &'static StringSet, &str, bool); 3] = [
        ("a_curve_rigid_flexible", &D_ONLY, "rigid", false),
        ("b_curve_cello_body_stiff", &D_ONLY, "cello", true),
        (
            "cello_4_strings_stiff",
            string_set("cello").unwrap(),
            "cello",
            true,
        ),
    ];
    for (name, set, body, stiffness) in cases {
        let (mut e, controls) = engine(set, body, stiffness);
        let mut out = [0.0f32; BLOCK];
        // Settle into Helmholtz motion before timing.
        one_second(&mut e, &controls, &mut out);
        group.bench_function(name, |b| b.iter(|| one_second(&mut e, &controls, &mut out)));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
