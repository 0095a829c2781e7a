//! What `activate()` and a structural switch cost (issue 14: `activate` ≤ 20 ms, a switch
//! heard ≤ 100 ms after the change). `cargo bench -p rosin-plugin --bench activation`.
//!
//! - `voice/<rate>`: building the voice of the default structure, what `activate` does on
//!   the main thread after a structural change (engine, performer, output stage, level
//!   table, finger correction from the committed table).
//! - `voice_thermal/<rate>`: the same with the enhanced thermal friction model.
//! - `slot/48000`: `VoiceSlot::new`, i.e. the whole of `activate` (the voice and the
//!   builder thread's start).
//!
//! A switch is heard after one build on the builder thread plus the 20 ms cross-fade
//! (`switch::CROSSFADE_S`), so its latency is `voice/<rate>` + 20 ms.

use criterion::{Criterion, criterion_group, criterion_main};
use rosin_plugin::params::{FrictionChoice, RosinParams};
use rosin_plugin::switch::{BuildRequest, VoiceSlot};
use rosin_plugin::voice::Voice;

fn build(request: &BuildRequest) -> Voice {
    Voice::new(&rosin_plugin::voice_config(
        &request.structure,
        request.rate_hz,
    ))
}

fn bench(c: &mut Criterion) {
    let default = RosinParams::default().structure();
    let thermal = rosin_plugin::params::Structure {
        friction: FrictionChoice::ThermalEnhanced,
        ..default
    };
    let mut group = c.benchmark_group("activation");
    group.sample_size(20);
    for rate in [44_100.0, 48_000.0, 96_000.0] {
        let config = rosin_plugin::voice_config(&default, rate);
        group.bench_function(format!("voice/{rate}"), |b| {
            b.iter(|| std::hint::black_box(Voice::new(&config)))
        });
        let config = rosin_plugin::voice_config(&thermal, rate);
        group.bench_function(format!("voice_thermal/{rate}"), |b| {
            b.iter(|| std::hint::black_box(Voice::new(&config)))
        });
    }
    group.bench_function("slot/48000", |b| {
        b.iter(|| {
            let request = BuildRequest {
                structure: default,
                rate_hz: 48_000.0,
            };
            std::hint::black_box(VoiceSlot::new(request, build).expect("builder thread"))
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
