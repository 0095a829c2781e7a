//! The thermal friction models on the real string, closed loop, through the renderer
//! (docs/physics.md §4.4, §4.5, §4.8, §5.3–5.5, §9.4 T-THERM-6, §1.2 torsion).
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

/// The score of the setup above: the raw model (`tuning = "exact-length"`), so every case
/// bows the same string length (torsion on and off, the forces and models compared) and
/// its own pitch is what is measured.
fn score(friction: &str, torsion: bool, force_n: f64, sample_rate: u32, duration_s: f64) -> String {
    format!(
        r#"
sample_rate = {sample_rate}
duration_s = {duration_s}
tuning = "exact-length"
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
    (1..stuck.len())
        .filter(|&i| stuck[i - 1] && !stuck[i])
        .collect()
}

/// Stick onsets (slipping → stuck), sample indices.
fn stick_onsets(stuck: &[bool]) -> Vec<usize> {
    (1..stuck.len())
        .filter(|&i| !stuck[i - 1] && stuck[i])
        .collect()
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
        assert!(
            (d / t1 - 1.0).abs() < 0.05,
            "{what}: slip interval {d} vs T_1 {t1:.2}"
        );
    }
    let mean = (onsets[onsets.len() - 1] - onsets[0]) as f64 / (onsets.len() - 1) as f64;
    assert!(
        (mean / t1 - 1.0).abs() < 0.01,
        "{what}: mean period {mean:.2} vs {t1:.2}"
    );
    mean
}

/// The probed temperature of a render with a thermal friction law, K (every sample has
/// one).
fn thermal_temperatures(r: &Rendered) -> Vec<f64> {
    r.probes
        .temperature_k
        .iter()
        .map(|t| t.expect("a thermal law has a temperature"))
        .collect()
}

/// During Helmholtz motion the contact heats while slipping and cools while sticking
/// (§4.1: Q_gen = |f Δv| only while sliding; conduction and absorption cool it): over
/// every slip after 0.4 s the temperature at the stick onset is above the one at the slip
/// onset, and over every stick it falls.
fn assert_heats_in_slips(r: &Rendered, what: &str) {
    let fs = r.sample_rate_hz;
    let a = (0.4 * fs) as usize;
    let stuck = &r.probes.stuck[a..];
    let t = &thermal_temperatures(r)[a..];
    let slips = slip_onsets(stuck);
    let sticks = stick_onsets(stuck);
    let mut checked = 0;
    for &s in &slips {
        // The stick that ends this slip, and the slip that ends that stick.
        let Some(&e) = sticks.iter().find(|&&e| e > s) else {
            break;
        };
        let Some(&n) = slips.iter().find(|&&n| n > e) else {
            break;
        };
        assert!(
            t[e - 1] > t[s - 1],
            "{what}: T {:.3} → {:.3} K over a slip",
            t[s - 1],
            t[e - 1]
        );
        assert!(
            t[n - 1] < t[e - 1],
            "{what}: T {:.3} → {:.3} K over a stick",
            t[e - 1],
            t[n - 1]
        );
        checked += 1;
    }
    assert!(checked >= 20, "{what}: {checked} periods checked");
    let (lo, hi) = t
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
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
            println!(
                "{what}: mean period {mean:.2} samples (T_1 {:.2})",
                string_period(96_000.0)
            );
            assert_heats_in_slips(&r, &what);
        }
    }
}

/// The enhanced model holds the contact temperature exactly at its crossing temperature
/// T_0 (≈ 26.2 K) until the first slip (§4.5, §5.5), then starts the heat balance; the
/// original model starts at ambient (T = 0) and heats from the first slip. Per internal
/// sample (192 kHz output, so the probes see every internal sample, with and without
/// torsion).
#[test]
fn enhanced_model_holds_t0_until_first_slip() {
    use rosin::bow::{FrictionConfig, FrictionKind, FrictionModel};
    let enhanced = FrictionConfig {
        kind: FrictionKind::ThermalEnhanced,
        ..FrictionConfig::default()
    };
    let t0 = FrictionModel::new(&enhanced, 192_000.0).temperature_k();
    assert!((t0 - 26.2).abs() < 0.01, "T_0 = {t0}");
    for torsion in [false, true] {
        let r = run("thermal-enhanced", torsion, 0.7, 192_000, 0.05);
        let stuck = &r.probes.stuck;
        let t = &thermal_temperatures(&r);
        assert!(stuck[0], "the string starts stuck to the bow");
        let first_slip = stuck.iter().position(|s| !s).expect("a slip");
        assert!(first_slip > 100, "first slip at sample {first_slip}");
        assert!(
            t[..first_slip].iter().all(|&x| x == t0),
            "torsion {torsion}: T left T_0 before the first slip"
        );
        assert!(
            t[first_slip] != t0,
            "torsion {torsion}: the heat balance starts at the first slip"
        );
        let o = run("thermal-original", torsion, 0.7, 192_000, 0.05);
        let first = o.probes.stuck.iter().position(|s| !s).unwrap();
        let t = thermal_temperatures(&o);
        assert!(t[..first].iter().all(|&x| x == 0.0));
        assert!(t[first + 20] > 0.0);
    }
}

/// Size of the first-slip jump: the largest one-sample change of the friction force in
/// the first 50 samples of the first slip, N (192 kHz, one probe per internal sample).
fn first_slip_jump(r: &Rendered) -> f64 {
    let stuck = &r.probes.stuck;
    let f = &r.probes.friction_force_n;
    let s = stuck.iter().position(|s| !s).expect("a slip");
    (s..s + 50)
        .map(|i| (f[i] - f[i - 1]).abs())
        .fold(0.0, f64::max)
}

/// T-THERM-6 as a direction of change (§4.5 derived prediction, §9.4): in the enhanced
/// model the first slip turns into an abrupt jump above F_b ≈ 0.83 N (with torsion) or
/// 1.08 N (without), so the jump grows strongly from F_b = 0.5 N to 1.5 N — by more than 5×
/// here — both with and without torsion. The original model has no abrupt first slip
/// (§4.8): its jump at 1.5 N stays far below the enhanced model's.
#[test]
fn t_therm_6_first_slip_jump_grows_with_force() {
    for torsion in [false, true] {
        let jumps: Vec<f64> = [0.5, 1.0, 1.5]
            .iter()
            .map(|&f| first_slip_jump(&run("thermal-enhanced", torsion, f, 192_000, 0.05)))
            .collect();
        let original = first_slip_jump(&run("thermal-original", torsion, 1.5, 192_000, 0.05));
        println!(
            "torsion {torsion}: enhanced first-slip jumps at 0.5/1.0/1.5 N = {jumps:.4?} N; original at 1.5 N {original:.4} N"
        );
        assert!(
            jumps[0] < jumps[1] && jumps[1] < jumps[2],
            "torsion {torsion}: {jumps:?}"
        );
        assert!(jumps[2] > 5.0 * jumps[0], "torsion {torsion}: {jumps:?}");
        assert!(
            original < 0.2 * jumps[2],
            "torsion {torsion}: original {original} vs {jumps:?}"
        );
    }
}

/// Ripple amplitude of the friction force while sticking, N: in each stick interval
/// after 0.4 s (its central 80 %), the RMS about a least-squares quadratic (which takes
/// the slow, smooth part of the stick force out and leaves the Schelleng ripples, about
/// 1/β ≈ 11 per period), averaged over the intervals.
fn stick_ripple_n(r: &Rendered) -> f64 {
    ripple_during_sticks(r, &r.probes.friction_force_n, 0)
}

/// As [`stick_ripple_n`] for the bridge force, with the stick intervals moved by the
/// bow → bridge travel time βL/c = β T_1/2 and the decimation latency.
fn bridge_ripple_n(r: &Rendered) -> f64 {
    let shift = r.latency_samples + (0.09 * string_period(r.sample_rate_hz) / 2.0).round() as usize;
    ripple_during_sticks(r, &r.probes.bridge_force_n, shift)
}

fn ripple_during_sticks(r: &Rendered, signal: &[f64], shift: usize) -> f64 {
    let fs = r.sample_rate_hz;
    let a0 = (0.4 * fs) as usize;
    let stuck = &r.probes.stuck[a0..signal.len() - shift];
    let f = &signal[a0 + shift..];
    let sticks = stick_onsets(stuck);
    let slips = slip_onsets(stuck);
    let (mut sum, mut n) = (0.0, 0);
    for &s in &sticks {
        let Some(&e) = slips.iter().find(|&&e| e > s) else {
            break;
        };
        let len = e - s;
        let (a, b) = (s + len / 10, e - len / 10);
        let y = &f[a..b];
        let m = y.len();
        // Quadratic least squares in x ∈ [−1, 1] (normal equations, 3×3).
        let x: Vec<f64> = (0..m)
            .map(|i| 2.0 * i as f64 / (m - 1) as f64 - 1.0)
            .collect();
        let mut ata = nalgebra::Matrix3::<f64>::zeros();
        let mut aty = nalgebra::Vector3::<f64>::zeros();
        for (xi, yi) in x.iter().zip(y) {
            let row = nalgebra::Vector3::new(1.0, *xi, xi * xi);
            ata += row * row.transpose();
            aty += row * *yi;
        }
        let c = ata.lu().solve(&aty).expect("well posed");
        let rms = (x
            .iter()
            .zip(y)
            .map(|(xi, yi)| (yi - c[0] - c[1] * xi - c[2] * xi * xi).powi(2))
            .sum::<f64>()
            / m as f64)
            .sqrt();
        sum += rms;
        n += 1;
    }
    assert!(n >= 20, "{n} stick intervals");
    sum / n as f64
}

/// Torsion on vs off (§1.2; the seed paper's Fig. 6b observation), enhanced model at
/// F_b = 0.5 N, where both are Helmholtz: torsion leaves the pitch within 2 cents of the
/// transverse-only string (measured −1.5 cents) and makes the Schelleng ripples weaker,
/// both in the friction force while sticking (measured 0.088 → 0.066 N) and in the bridge
/// force over the same intervals (0.090 → 0.073 N): the torsional motion under the bow
/// absorbs part of the ripple the bow–bridge cavity sends back, and the torsional lines
/// are lossy (Q_R = 30).
///
/// NOTE: not every case shows this. Measured at higher force, torsion flattens the
/// Helmholtz pitch more (it raises Y_bow, so the same F_b acts as a larger normalised
/// force): enhanced 0.7 N −4.3 cents; original model 0.7 N (the only force where it is
/// Helmholtz without torsion here) −4.0 cents, and there its ripples are not weaker
/// (friction 0.099 → 0.102 N, bridge 0.066 → 0.079 N). Hence the single asserted case.
#[test]
fn torsion_keeps_pitch_and_weakens_schelleng_ripples() {
    let (friction, force) = ("thermal-enhanced", 0.5);
    let off = run(friction, false, force, 96_000, 1.0);
    let on = run(friction, true, force, 96_000, 1.0);
    let what = format!("{friction} {force} N");
    assert_helmholtz(&off, &what);
    assert_helmholtz(&on, &what);
    let fs = off.sample_rate_hz;
    let a = (0.4 * fs) as usize;
    let p_off = peak_frequency(&off.probes.bridge_force_n[a..], fs, 140.0, 153.0);
    let p_on = peak_frequency(&on.probes.bridge_force_n[a..], fs, 140.0, 153.0);
    let c = cents(p_on, p_off);
    let (r_off, r_on) = (stick_ripple_n(&off), stick_ripple_n(&on));
    let (b_off, b_on) = (bridge_ripple_n(&off), bridge_ripple_n(&on));
    println!(
        "{what}: pitch {p_off:.3} Hz off, {p_on:.3} Hz on ({c:+.2} cents); stick ripple {r_off:.5} N off, {r_on:.5} N on; bridge ripple {b_off:.5} N off, {b_on:.5} N on"
    );
    assert!(c.abs() < 2.0, "{what}: {c:+.2} cents");
    assert!(
        r_on < 0.9 * r_off,
        "{what}: stick ripple {r_on} with torsion vs {r_off} without"
    );
    assert!(
        b_on < 0.9 * b_off,
        "{what}: bridge ripple {b_on} with torsion vs {b_off} without"
    );
}

/// The internal rate follows the lowest β (§5.4, `EngineConfig::lowest_beta`): with torsion
/// at β = 0.09 the torsional bridge-side round trip of the D3 string holds 11 samples at
/// 96 kHz, so the engine runs there instead of 192 kHz, and the motion is the same: the
/// enhanced model at 0.7 N is Helmholtz at both rates (every slip interval within 5 % of
/// T_1 after 0.4 s), the mean periods agree within 0.05 % (0.9 cent) and the bridge-force
/// RMS over the last 0.5 s within 3 %.
#[test]
fn torsion_rate_follows_lowest_beta() {
    use rosin::bow::{FrictionConfig, FrictionKind};
    use rosin::controls::BowControls;
    use rosin::engine::{Engine, EngineConfig, Probe};
    use rosin::string::StringSet;
    static D3_ALONE: StringSet = StringSet {
        name: "d3",
        strings: &[CELLO_D3],
    };
    const FS: f64 = 48_000.0;
    let run = |lowest_beta: Option<f64>| {
        let config = EngineConfig {
            string_set: &D3_ALONE,
            friction: FrictionConfig {
                kind: FrictionKind::ThermalEnhanced,
                ..FrictionConfig::default()
            },
            torsion: true,
            lowest_beta,
            ..EngineConfig::new(FS)
        };
        let mut engine = Engine::new(&config);
        let mut c = BowControls::default();
        let s = &mut c.strings[0];
        s.pitch_hz = CELLO_D3.open_freq_hz;
        s.bow_force_n = 0.7;
        s.bow_speed_mps = 0.1;
        s.beta = 0.09;
        let n = FS as usize;
        let mut force = vec![0.0; n];
        let mut probes = vec![Probe::default(); n];
        for (f, p) in force.chunks_mut(64).zip(probes.chunks_mut(64)) {
            engine.process_force_with_probes(&c, f, p);
        }
        let stuck: Vec<bool> = probes.iter().map(|p| p.stuck).collect();
        let onsets = slip_onsets(&stuck[(0.4 * FS) as usize..]);
        let t1 = string_period(FS);
        let helmholtz = onsets.len() >= 25
            && onsets
                .windows(2)
                .all(|w| ((w[1] - w[0]) as f64 / t1 - 1.0).abs() < 0.05);
        let mean = (onsets[onsets.len() - 1] - onsets[0]) as f64 / (onsets.len() - 1) as f64;
        let tail = &force[n / 2..];
        let dc = tail.iter().sum::<f64>() / tail.len() as f64;
        let rms = (tail.iter().map(|x| (x - dc).powi(2)).sum::<f64>() / tail.len() as f64).sqrt();
        (engine.internal_rate_hz(), helmholtz, mean, rms)
    };
    let (rate_fixed, h_fixed, p_fixed, rms_fixed) = run(None);
    let (rate_beta, h_beta, p_beta, rms_beta) = run(Some(0.09));
    println!(
        "192 kHz: Helmholtz {h_fixed}, period {p_fixed:.3}, RMS {rms_fixed:.4} N; \
         {rate_beta} Hz: Helmholtz {h_beta}, period {p_beta:.3}, RMS {rms_beta:.4} N"
    );
    assert_eq!(rate_fixed, 192_000.0);
    assert_eq!(rate_beta, 96_000.0);
    assert!(h_fixed && h_beta);
    assert!(
        (p_beta / p_fixed - 1.0).abs() < 5e-4,
        "{p_beta} vs {p_fixed}"
    );
    assert!(
        (rms_beta / rms_fixed - 1.0).abs() < 0.03,
        "{rms_beta} vs {rms_fixed}"
    );
}
