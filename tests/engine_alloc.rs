//! `Engine::process` with torsion and a thermal model never allocates (docs/physics.md §5.3,
//! ARCHITECTURE.md "Real-time rules"): checked under the tests' allocation checker (tests/support/no_alloc.rs).

use rosin::bow::{FrictionConfig, FrictionKind};
use rosin::controls::BowControls;
use rosin::engine::{Engine, EngineConfig, Probe};

mod support;
use support::no_alloc::assert_no_alloc;

/// The full model (4 cello strings on the cello body, torsion, stiffness, both thermal
/// models) through bowing, a note change, a β move and a lifted bow: zero allocations in
/// `process`/`process_with_probes` after `Engine::new`.
#[test]
fn engine_process_with_torsion_and_thermal_is_allocation_free() {
    for kind in [FrictionKind::ThermalOriginal, FrictionKind::ThermalEnhanced] {
        let config = EngineConfig {
            friction: FrictionConfig {
                kind,
                ..FrictionConfig::default()
            },
            torsion: true,
            max_block: 64,
            ..EngineConfig::new(48_000.0)
        };
        let mut engine = Engine::new(&config);
        assert_eq!(engine.oversampling(), 4);
        let mut out = [0.0f32; 64];
        let mut probes = [Probe::default(); 64];
        let mut c = BowControls::default();
        assert_no_alloc(|| {
            for block in 0..600 {
                let d = &mut c.strings[2];
                d.pitch_hz = if block < 300 { 146.8 } else { 164.81 };
                d.bow_force_n = if block < 500 { 0.7 } else { 0.0 };
                d.bow_speed_mps = 0.1;
                d.beta = if block < 200 { 0.09 } else { 0.095 };
                engine.process_with_probes(&c, &mut out, &mut probes);
            }
        });
        assert_eq!(engine.reset_events(), 0);
        assert!(
            probes
                .iter()
                .all(|p| p.temperature_k.is_none_or(f64::is_finite))
        );
    }
}
