//! The committed finger-correction table (`rosin::player::finger_table`, issue 14): it
//! holds every key, its entries are what a calibration measures now, and players take
//! their correction from it (or from the process's cache) instead of calibrating.
//!
//! `ROSIN_WRITE_FINGER_TABLE=1` (what `cargo xtask finger-table` sets) regenerates the
//! whole table into `src/player/finger_table_data.rs` instead of checking it.

use rosin::bow::FrictionKind;
use rosin::engine::Engine;
use rosin::player::finger_table::{
    Entry, REFERENCE_RATE_HZ, Source, TableKey, data_source, finger_tuning, measure_entry,
    table_keys,
};
use rosin::player::{Player, PlayerConfig};

use rayon::prelude::*;

/// Largest difference between a committed offset and a fresh measurement, cents. The
/// calibration is deterministic; this allows only for another machine's libm.
const REGENERATION_TOLERANCE_CENTS: f64 = 0.01;

fn committed() -> &'static [Entry] {
    rosin::player::finger_table::entries()
}

#[test]
fn the_table_is_generated_from_the_calibration() {
    let keys = table_keys();
    if std::env::var_os("ROSIN_WRITE_FINGER_TABLE").is_some() {
        let entries: Vec<Entry> = keys.par_iter().map(measure_entry).collect();
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/src/player/finger_table_data.rs"
        );
        let tmp = format!("{path}.tmp-{}", std::process::id());
        std::fs::write(&tmp, data_source(&entries)).unwrap();
        std::fs::rename(&tmp, path).unwrap();
        eprintln!("wrote {} entries to {path}", entries.len());
        return;
    }
    let table = committed();
    let have: Vec<TableKey> = table.iter().map(|e| e.key).collect();
    assert_eq!(
        have, keys,
        "the table holds every key once, in order: run `cargo xtask finger-table`"
    );
    // A fresh measurement of a few entries (the defaults, a violin on a rigid bridge
    // without torsion or stiffness, the mild wolf) equals the committed one.
    let probe = |set, body, torsion, stiffness| TableKey {
        string_set: set,
        body,
        friction: FrictionKind::Curve,
        torsion,
        stiffness,
    };
    for key in [
        probe("cello", "cello", true, true),
        probe("violin", "rigid", false, false),
        probe("cello", "wolf-mild", true, false),
    ] {
        let fresh = measure_entry(&key);
        let old = table.iter().find(|e| e.key == key).unwrap();
        assert_eq!(fresh.bowing, old.bowing, "{key:?}");
        for (s, (a, b)) in fresh
            .offsets_cents
            .iter()
            .zip(&old.offsets_cents)
            .enumerate()
        {
            for k in 0..3 {
                assert!(
                    (a[k] - b[k]).abs() <= REGENERATION_TOLERANCE_CENTS,
                    "{key:?} string {s} point {k}: measured {} cents, committed {}",
                    a[k],
                    b[k]
                );
            }
        }
    }
    // The table measures something: the default cello is corrected on every string.
    let default = table
        .iter()
        .find(|e| e.key == probe("cello", "cello", true, true))
        .unwrap();
    for (s, row) in default.offsets_cents.iter().enumerate() {
        assert!(row.iter().any(|c| c.abs() > 1.0), "string {s}: {row:?}");
    }
}

/// Players at every common rate take the committed correction (no calibration runs);
/// a configuration the table does not hold is calibrated once, then cached.
#[test]
fn players_take_the_table_then_the_cache() {
    for rate in [44_100.0, REFERENCE_RATE_HZ, 96_000.0] {
        let config = PlayerConfig::new(rate);
        let player = Player::new(&config);
        let entry = committed()
            .iter()
            .find(|e| e.key.player_config(rate) == config)
            .expect("the defaults are in the table");
        for s in 0..4 {
            assert_eq!(
                player.finger_tuning().offsets_cents(s),
                entry.offsets_cents[s],
                "{rate} Hz"
            );
        }
        let mut engine = Engine::new(&config.engine);
        let bowing = entry.bowing;
        assert_eq!(
            finger_tuning(&mut engine, &bowing).1,
            Source::Table,
            "{rate} Hz"
        );
    }
    // Not in the table: open strings undamped (finger-stopped damping off).
    let mut config = PlayerConfig::new(44_100.0);
    config.engine.finger_stopped = false;
    let bowing = committed()[0].bowing;
    let mut engine = Engine::new(&config.engine);
    let (first, how) = finger_tuning(&mut engine, &bowing);
    assert_eq!(how, Source::Calibrated);
    let (again, how) = finger_tuning(&mut engine, &bowing);
    assert_eq!(how, Source::Cache);
    assert_eq!(first, again);
}
