//! The committed level residual (`rosin::player::level_table`, issue 20 item 4): where it
//! applies, what it holds, and that players take it. Whether it still evens the levels is
//! `tests/attacks.rs`'s chromatic test.
//!
//! `ROSIN_WRITE_LEVEL_TABLE=1` (what `cargo xtask level-table` sets) measures the residual
//! afresh (`rosin::study::level_residual`, a minute or two in release) and writes
//! `src/player/level_table_data.rs` instead.

use rosin::output::OutputMode;
use rosin::player::level_table::{data_source, measured_for, residual_db};
use rosin::player::{Player, PlayerConfig};
use rosin::study::level_residual::{MAX_RESIDUAL_DB, measure_residual};

/// Measurement rounds of `cargo xtask level-table`.
const ROUNDS: usize = 6;

#[test]
fn the_residual_applies_to_the_default_instrument_only() {
    if std::env::var_os("ROSIN_WRITE_LEVEL_TABLE").is_some() {
        let residual = measure_residual(48_000.0, ROUNDS, 0, |round, worst| {
            eprintln!("round {round}: worst deviation from the trend {worst:.2} dB")
        })
        .unwrap();
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/src/player/level_table_data.rs"
        );
        let tmp = format!("{path}.tmp-{}", std::process::id());
        std::fs::write(&tmp, data_source(&residual)).unwrap();
        std::fs::rename(&tmp, path).unwrap();
        eprintln!("wrote {path}");
        return;
    }
    for rate in [44_100.0, 48_000.0, 96_000.0] {
        assert!(measured_for(&PlayerConfig::new(rate)), "{rate} Hz");
    }
    let mut violin = PlayerConfig::new(48_000.0);
    violin.engine.string_set = rosin::string::string_set("violin").unwrap();
    assert!(residual_db(&violin).is_none());
    let mut bridge = PlayerConfig::new(48_000.0);
    bridge.output.mode = OutputMode::BridgeForce;
    assert!(residual_db(&bridge).is_none());
    let mut rigid = PlayerConfig::new(48_000.0);
    rigid.engine.torsion = false;
    assert!(residual_db(&rigid).is_none());

    let residual = residual_db(&PlayerConfig::new(48_000.0)).unwrap();
    let nonzero = residual.iter().flatten().filter(|d| **d != 0.0).count();
    assert!(
        nonzero >= 30,
        "the residual holds {nonzero} measured notes (regenerate: cargo xtask level-table)"
    );
    assert!(
        residual
            .iter()
            .flatten()
            .all(|d| d.is_finite() && d.abs() <= MAX_RESIDUAL_DB)
    );
}

/// A player of the default instrument plays with prediction + residual; one of another
/// output mode with the prediction alone.
#[test]
fn players_take_the_residual() {
    let config = PlayerConfig::new(48_000.0);
    let with = *Player::new(&config).note_levels();
    let mut bridge = config.clone();
    bridge.output.mode = OutputMode::BridgeForce;
    let residual = residual_db(&config).unwrap();
    let predicted = |config: &PlayerConfig| {
        let output =
            rosin::output::OutputStage::new(&config.output, 48_000.0, rosin::player::SUB_BLOCK);
        rosin::player::even_note_levels(&output, config.engine.string_set, config_beta())
    };
    let cells = |levels: &rosin::performer::NoteLevels| {
        levels.db.iter().flatten().copied().collect::<Vec<_>>()
    };
    let want: Vec<f64> = cells(&predicted(&config))
        .iter()
        .zip(residual.iter().flatten())
        .map(|(p, r)| p + r)
        .collect();
    for (k, (got, want)) in cells(&with).iter().zip(&want).enumerate() {
        assert!((got - want).abs() < 1e-12, "cell {k}: {got} != {want}");
    }
    assert!(residual_db(&bridge).is_none());
    let bridge_levels = *Player::new(&bridge).note_levels();
    assert_eq!(cells(&bridge_levels), cells(&predicted(&bridge)));
}

fn config_beta() -> f64 {
    rosin::player::LiveControls::default().beta
}
