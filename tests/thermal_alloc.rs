//! `FrictionModel::step` of the thermal models never allocates (PHYSICS.md §4.7, STYLE.md
//! "Realtime"): checked with a counting global allocator.

use rosin::bow::{ContactLaw, ContactParams, FrictionConfig, FrictionKind, FrictionModel};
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

/// Steps of both thermal models, both contact laws, through stick, slip, lifted bow,
/// prescribe and reset: zero allocations after construction. (Single test in this binary,
/// so no other test thread allocates meanwhile.)
#[test]
fn thermal_step_is_allocation_free() {
    let mut models = Vec::new();
    for kind in [FrictionKind::ThermalOriginal, FrictionKind::ThermalEnhanced] {
        for law in [ContactLaw::Coulomb, ContactLaw::Hertz] {
            let config = FrictionConfig {
                kind,
                contact: ContactParams {
                    law,
                    aspect_ratio: 3.0,
                    ..ContactParams::default()
                },
                ..FrictionConfig::default()
            };
            models.push(FrictionModel::new(&config, 192_000.0));
        }
    }
    let mut checksum = 0.0;
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for m in models.iter_mut() {
        for n in 0..20_000 {
            let phase = (n as f64 * 146.8 / 192_000.0).fract();
            let dvh = if phase < 0.1 { -1.6 } else { -0.1 };
            let force_n = if n % 5000 < 100 { 0.0 } else { 1.2 };
            let sol = m.step(dvh, force_n, 1.0);
            checksum += sol.force_n + m.temperature_k();
            if n % 7000 == 0 {
                m.prescribe(&sol);
            }
        }
        m.reset();
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(checksum.is_finite());
    assert_eq!(after - before, 0, "step allocated {} times", after - before);
}
