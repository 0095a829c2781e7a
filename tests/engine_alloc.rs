//! `Engine::process` with torsion and a thermal model never allocates (PHYSICS.md §5.3,
//! STYLE.md "Realtime"): checked with a counting global allocator.

use rosin::bow::{FrictionConfig, FrictionKind};
use rosin::controls::BowControls;
use rosin::engine::{Engine, EngineConfig, Probe};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Counts every allocation and reallocation made through the global allocator.
struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The full model (4 cello strings on the cello body, torsion, stiffness, both thermal
/// models) through bowing, a note change, a β move and a lifted bow: zero allocations in
/// `process`/`process_with_probes` after `Engine::new`. (Single test in this binary, so no
/// other test thread allocates meanwhile.)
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
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        for block in 0..600 {
            let d = &mut c.strings[2];
            d.pitch_hz = if block < 300 { 146.8 } else { 164.81 };
            d.bow_force_n = if block < 500 { 0.7 } else { 0.0 };
            d.bow_speed_mps = 0.1;
            d.beta = if block < 200 { 0.09 } else { 0.095 };
            engine.process_with_probes(&c, &mut out, &mut probes);
        }
        let after = ALLOCATIONS.load(Ordering::SeqCst);
        assert_eq!(
            after,
            before,
            "{kind:?}: {} allocations in process",
            after - before
        );
        assert_eq!(engine.reset_events(), 0);
        assert!(probes.iter().all(|p| p.temperature_k.is_finite()));
    }
}
