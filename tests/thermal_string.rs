//! The thermal friction models on the real string, closed loop, through the renderer
//! (PHYSICS.md §4.4, §4.5, §4.8, §5.3–5.5, §9.4 T-THERM-6, §1.2 torsion).
//!
//! Setup throughout: the cello D3 string (open, 146.8 Hz, stiffness on) on the generic
//! `cello` body, β = 0.09, v_b = 0.1 m/s constant from t = 0 (a Guettler-like onset,
//! §5.5), at 96 kHz output (internal 96 kHz without torsion, 192 kHz with: the engine's
//! §5.4 rate floors), except where a test says otherwise.
//!
//! Playable forces found for this setup (one slip per period after 0.4 s, every slip
//! interval within 5 % of T_1): original model 0.7 N without torsion (0.5 and 1.0 N give
//! extra slips), 0.3–1.0 N with torsion; enhanced model 0.5–1.0 N without torsion, 0.3–1.5 N
//! with torsion. The tests use F_b = 0.7 N (Helmholtz), 0.5 N (torsion comparison) and
//! 0.5/1.0/1.5 N (first-slip jump).

use rosin::analysis::pitch::{cents, peak_frequency};
use rosin::render::{Rendered, render};
use rosin::score::parse_score;
use rosin::string::presets::CELLO_D3;
use std::path::Path;

/// The score of the setup above.
fn score(friction: &str, torsion: bool, force_n: f64, sample_rate: u32, duration_s: f64) -> String {
    format!(
        r#"
sample_rate = {sample_rate}
duration_s = {duration_s}
[instrument]
strings = "cello"
body = "cello"
friction = "{friction}"
stiffness = true
torsion = {torsion}
[[notes]]
start_s = 0.0
end_s = {duration_s}
pitch = 146.8
string = "D"
[controls]
bow_force_n = {force_n}
bow_speed_mps = 0.1
beta = 0.09
"#
    )
}

fn run(friction: &str, torsion: bool, force_n: f64, sample_rate: u32, duration_s: f64) -> Rendered {
    let text = score(friction, torsion, force_n, sample_rate, duration_s);
    let r = render(&parse_score(&text, Path::new("thermal_string.toml")).expect("valid score"));
    assert_eq!(r.reset_events, 0);
    r
}

/// Slip onsets (stuck → slipping), sample indices.
fn slip_onsets(stuck: &[bool]) -> Vec<usize> {
    (1..stuck.len()).filter(|&i| stuck[i - 1] && !stuck[i]).collect()
}

/// Stick onsets (slipping → stuck), sample indices.
fn stick_onsets(stuck: &[bool]) -> Vec<usize> {
    (1..stuck.len()).filter(|&i| !stuck[i - 1] && stuck[i]).collect()
}

/// Period T_1 of the free stiff string, samples at `fs`: 1/(f_0 √(1 + B)).
fn string_period(fs: f64) -> f64 {
    let p = CELLO_D3;
    fs / (p.open_freq_hz * (1.0 + p.inharmonicity(p.open_length_m())).sqrt())
}

/// Helmholtz check (§6.2): after 0.4 s, at least 25 slips, every interval within 5 % of
/// T_1 (one slip per period), mean period within 1 % of T_1. Returns the mean period.
fn assert_helmholtz(r: &Rendered, what: &str) -> f64 {
    let fs = r.sample_rate_hz;
    let t1 = string_period(fs);
    let onsets = slip_onsets(&r.probes.stuck[(0.4 * fs) as usize..]);
    assert!(onsets.len() >= 25, "{what}: {} slips", onsets.len());
    for w in onsets.windows(2) {
        let d = (w[1] - w[0]) as f64;
        assert!((d / t1 - 1.0).abs() < 0.05, "{what}: slip interval {d} vs T_1 {t1:.2}");
    }
    let mean = (onsets[onsets.len() - 1] - onsets[0]) as f64 / (onsets.len() - 1) as f64;
    assert!((mean / t1 - 1.0).abs() < 0.01, "{what}: mean period {mean:.2} vs {t1:.2}");
    mean
}

/// During Helmholtz motion the contact heats while slipping and cools while sticking
/// (§4.1: Q_gen = |f Δv| only while sliding; conduction and absorption cool it): over
/// every slip after 0.4 s the temperature at the stick onset is above the one at the slip
/// onset, and over every stick it falls.
fn assert_heats_in_slips(r: &Rendered, what: &str) {
    let fs = r.sample_rate_hz;
    let a = (0.4 * fs) as usize;
    let stuck = &r.probes.stuck[a..];
    let t = &r.probes.temperature_k[a..];
    let slips = slip_onsets(stuck);
    let sticks = stick_onsets(stuck);
    let mut checked = 0;
    for &s in &slips {
        // The stick that ends this slip, and the slip that ends that stick.
        let Some(&e) = sticks.iter().find(|&&e| e > s) else { break };
        let Some(&n) = slips.iter().find(|&&n| n > e) else { break };
        assert!(t[e - 1] > t[s - 1], "{what}: T {:.3} → {:.3} K over a slip", t[s - 1], t[e - 1]);
        assert!(t[n - 1] < t[e - 1], "{what}: T {:.3} → {:.3} K over a stick", t[e - 1], t[n - 1]);
        checked += 1;
    }
    assert!(checked >= 20, "{what}: {checked} periods checked");
    let (lo, hi) = t.iter().fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
    println!("{what}: temperature swings {lo:.2}..{hi:.2} K");
    assert!(hi - lo > 5.0, "{what}: swing {lo}..{hi} K");
}

/// Both thermal models reach Helmholtz motion on the D3 string at F_b = 0.7 N with the
/// right period (one slip per period, intervals within 5 % of T_1, mean within 1 %), with
/// and without torsion, and the contact heats during slips and cools during sticks.
#[test]
fn thermal_models_reach_helmholtz_motion() {
    for friction in ["thermal-original", "thermal-enhanced"] {
        for torsion in [false, true] {
            let what = format!("{friction}, torsion {torsion}, 0.7 N");
            let r = run(friction, torsion, 0.7, 96_000, 1.0);
            let mean = assert_helmholtz(&r, &what);
            println!("{what}: mean period {mean:.2} samples (T_1 {:.2})", string_period(96_000.0));
            assert_heats_in_slips(&r, &what);
        }
    }
}
