//! Issue 20 item 4, the peak target: the example phrase (`examples/phrase.toml`, double stops
//! included) at the plugin's defaults with every note at velocity 127 should stay below
//! −1 dBFS (`cargo test -p rosin-plugin --test phrase_level -- --nocapture` prints the
//! peaks per section).
//!
//! The phrase is played by the core Player built exactly as the plugin builds its voice
//! (`rosin_plugin::voice_config` of the default parameters, their live controls; the
//! default velocity curve is linear, so the events need no mapping), in the default output
//! mode (radiated) and, for the DC figures, in bridge-force mode, whose raw probe force
//! gives the DC the audio would carry without the DC blocker.

use rosin::performer::PerformerConfig;
use rosin::player::{Player, PlayerConfig};
use rosin::render::{RenderedPerformance, render_performance};
use rosin::score::{ScoreKind, load_score, performance_events};
use rosin_plugin::params::{OutputModeChoice, RosinParams, VelocityCurve};
use rosin_plugin::voice_config;
use std::path::Path;

/// The phrase at velocity 127, played at the plugin defaults in `mode`.
fn play_phrase(mode: OutputModeChoice) -> RenderedPerformance {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/phrase.toml");
    let mut score = load_score(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(score.kind, ScoreKind::Performed);
    for note in &mut score.notes {
        note.velocity = 1.0;
    }
    let events = performance_events(&score);
    let params = RosinParams::default();
    let mut structure = params.structure();
    assert_eq!(structure.velocity_curve, VelocityCurve::Linear);
    structure.output_mode = mode;
    let rate_hz = score.sample_rate_hz;
    let voice = voice_config(&structure, rate_hz);
    let mut player = Player::new(&PlayerConfig {
        engine: voice.engine,
        performer: PerformerConfig {
            bend_range_semitones: voice.mapping.bend_range_st,
            ..PerformerConfig::default()
        },
        output: voice.output,
    });
    player.set_live(&params.live());
    let mut rendered = render_performance(
        &mut player,
        &events,
        rate_hz,
        score.render_duration_s(),
        true,
    );
    rendered.fade_out_end();
    rendered
}

fn mean(x: &[f32]) -> f64 {
    x.iter().map(|&v| f64::from(v)).sum::<f64>() / x.len() as f64
}

fn db(x: f64) -> f64 {
    20.0 * x.log10()
}

#[test]
fn the_phrase_at_velocity_127_peaks_below_minus_1_dbfs_at_the_defaults() {
    let radiated = play_phrase(OutputModeChoice::Radiated);
    let peak = |x: &[f32]| x.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    let over = |x: &[f32]| x.iter().filter(|v| v.abs() >= 1.0).count();
    let (l, r) = (&radiated.left, &radiated.right);
    let peak_db = db(f64::from(peak(l).max(peak(r))));
    let peak_idx = (0..l.len())
        .max_by(|&a, &b| {
            l[a].abs()
                .max(r[a].abs())
                .total_cmp(&l[b].abs().max(r[b].abs()))
        })
        .unwrap();
    println!(
        "radiated: {} samples, peak {peak_db:.2} dBFS at {:.3} s (L {:.2}, R {:.2}), samples \
         at or over full scale {} + {}, mean L {:+.2e} R {:+.2e}, last samples {} {}",
        l.len(),
        peak_idx as f64 / radiated.sample_rate_hz,
        db(f64::from(peak(l))),
        db(f64::from(peak(r))),
        over(l),
        over(r),
        mean(l),
        mean(r),
        l[l.len() - 1],
        r[r.len() - 1]
    );
    // The sections of the phrase (its header comment).
    for (name, from_s, to_s) in [
        ("scale", 0.0, 6.0),
        ("double stops", 6.0, 9.0),
        ("drone + melody", 9.0, 11.0),
        ("pizzicato over the drone", 11.0, 12.6),
        ("open G + D", 12.6, 15.0),
        ("release", 15.0, 17.0),
    ] {
        let range = (from_s * radiated.sample_rate_hz) as usize
            ..((to_s * radiated.sample_rate_hz) as usize).min(l.len());
        let p = peak(&l[range.clone()]).max(peak(&r[range]));
        println!(
            "  {name} ({from_s}-{to_s} s): peak {:.2} dBFS",
            db(f64::from(p))
        );
    }
    let bridge = play_phrase(OutputModeChoice::BridgeForce);
    let raw = &bridge.probes.as_ref().unwrap().bridge_force_n;
    let raw_mean = raw.iter().sum::<f64>() / raw.len() as f64 * 0.25;
    println!(
        "bridge-force: peak {:.2} dBFS, mean {:+.2e} (raw bridge force × 0.25: mean {raw_mean:+.4})",
        db(f64::from(peak(&bridge.left))),
        mean(&bridge.left)
    );
    assert!(peak_db < -1.0, "radiated peak {peak_db:.2} dBFS");
}
