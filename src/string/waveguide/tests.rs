//! Unit tests of the waveguide's run-time shortcuts.

use super::*;
use crate::string::presets::CELLO_D3;

fn torsion_string() -> Waveguide {
    let options = WaveguideOptions {
        torsion: true,
        ..WaveguideOptions::default()
    };
    Waveguide::new(&CELLO_D3, 192_000.0, options, &FrictionConfig::default())
}

/// `samples` ticks with the bridge rigid (reflected = −incident) and housekeeping every 64.
fn run(s: &mut Waveguide, samples: usize, force_n: f64) {
    for i in 0..samples {
        let r = -s.bridge_incident();
        s.tick(r, 0.1, force_n);
        if i % 64 == 63 {
            assert!(s.housekeeping());
        }
    }
}

/// Lifted, the bowed string's torsional lines die away and are rested (all zero) within a
/// second; the rested string runs exactly as one computing its torsional lines at rest;
/// the bow set down again wakes them.
#[test]
fn unbowed_torsion_rests_and_wakes() {
    let mut s = torsion_string();
    run(&mut s, 38_400, 0.7); // 0.2 s bowed
    assert!(!s.torsion_idle);
    assert!(s.torsion_bridge.max_abs() > 1e3 * TORSION_IDLE_MPS);
    let mut lifted = 0;
    while !s.torsion_idle {
        run(&mut s, 64, 0.0);
        lifted += 64;
        assert!(lifted < 192_000, "torsion still ringing after 1 s");
    }
    assert_eq!(s.torsion_bridge.max_abs(), 0.0);
    assert_eq!(s.torsion_finger.max_abs(), 0.0);
    // Skipping the rested lines changes nothing: the same string computing them.
    let mut computed = s.clone();
    computed.torsion_idle = false;
    for _ in 0..5_000 {
        let (ra, rb) = (-s.bridge_incident(), -computed.bridge_incident());
        assert_eq!(ra, rb);
        let a = s.tick(ra, 0.1, 0.0);
        let b = computed.tick(rb, 0.1, 0.0);
        assert_eq!(
            (a.force_n, a.dv_mps, a.stuck),
            (b.force_n, b.dv_mps, b.stuck)
        );
    }
    assert!(s.torsion_idle);
    s.tick(0.0, 0.1, 0.5);
    assert!(!s.torsion_idle);
    // A strike wakes them too.
    run(&mut s, 192_000, 0.0);
    assert!(s.torsion_idle);
    s.strike(1e-4);
    assert!(!s.torsion_idle);
    assert!(s.torsion_bridge.max_abs() > 0.0);
}
