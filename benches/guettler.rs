//! Guettler-diagram throughput: a reduced 4 × 4 grid, 0.1 s per cell, D3 at β = 0.0899 on
//! the `cello` body, for the friction curve and the enhanced thermal model (issue 5).

use criterion::{Criterion, criterion_group, criterion_main};
use rosin::bow::FrictionKind;
use rosin::study::guettler::{GuettlerCell, GuettlerConfig, GuettlerStudy};
use rosin::study::sweep::{linspace, run_cells};
use std::hint::black_box;

/// The datum study (`GuettlerConfig::datum`) with 0.1 s cells.
fn study(kind: FrictionKind) -> GuettlerStudy {
    let config = GuettlerConfig {
        duration_s: 0.1,
        ..GuettlerConfig::datum(kind)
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
