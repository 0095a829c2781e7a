//! Guettler-diagram throughput: a reduced 4 × 4 grid, 0.1 s per cell, D3 at β = 0.0899 on
//! the `cello` body, for the friction curve and the enhanced thermal model (issue 5).

use criterion::{Criterion, criterion_group, criterion_main};
use rosin::analysis::guettler::{
    DEFAULT_SETTLE_PERIODS, Gesture, GuettlerCell, GuettlerConfig, GuettlerStudy,
};
use rosin::analysis::sweep::{DEFAULT_SAMPLE_RATE_HZ, StudyInstrument, linspace, run_cells};
use rosin::body::body_preset;
use rosin::bow::{FrictionConfig, FrictionKind};
use rosin::string::presets::CELLO_D3;
use std::hint::black_box;

fn study(kind: FrictionKind) -> GuettlerStudy {
    let config = GuettlerConfig {
        instrument: StudyInstrument {
            string: CELLO_D3,
            body_modes: body_preset("cello").unwrap().modes.to_vec(),
            friction: FrictionConfig {
                kind,
                ..FrictionConfig::default()
            },
            stiffness: true,
            finger_stopped: false,
            torsion: false,
            sample_rate_hz: DEFAULT_SAMPLE_RATE_HZ,
        },
        pitch_hz: CELLO_D3.open_freq_hz,
        beta: 0.0899,
        duration_s: 0.1,
        gesture: Gesture::Guettler,
        settle_periods: DEFAULT_SETTLE_PERIODS,
    };
    GuettlerStudy::new(config).unwrap()
}

fn bench(c: &mut Criterion) {
    let cells: Vec<GuettlerCell> =
        GuettlerStudy::grid(&linspace(0.5, 3.0, 4), &linspace(0.3, 2.5, 4));
    let mut group = c.benchmark_group("guettler");
    group.sample_size(10);
    for (name, kind) in [
        ("curve_4x4_0.1s", FrictionKind::Curve),
        ("enhanced_4x4_0.1s", FrictionKind::ThermalEnhanced),
    ] {
        let s = study(kind);
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut n = 0;
                run_cells(
                    &cells,
                    0,
                    |cell| s.run_cell(cell),
                    |_, r| {
                        black_box(r);
                        n += 1;
                    },
                )
                .unwrap();
                n
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
