//! The performer's mapping curves: velocity → stroke, controllers → bow force, speed and
//! β, and the pizzicato pluck (DESIGN.md "MIDI and expression"; the defaults are listed
//! in `docs/performer.md`). Pure functions of plain values, so each curve is tested alone.

use crate::bow::friction::FrictionCurve;
use crate::controls::Pluck;
use crate::playability::{SlipSpeed, Torsion, effective_delta_mu, schelleng_max_force_n};
use crate::string::StringParams;

/// Characteristic impedance of the reference string the base bow force is given for: the
/// cello D3 datum string of PHYSICS.md §1.6(a), Z_0 = √(P m) = 0.5474 N·s/m.
pub const REFERENCE_Z0_NS_M: f64 = 0.547_449;

/// Frequency of equal-tempered MIDI key `key` with A4 (key 69) = 440 Hz, plus `semitones`.
pub fn key_freq_hz(key: f64) -> f64 {
    440.0 * ((key - 69.0) / 12.0).exp2()
}

/// How a string's bow force compares with the reference string's for the same playing:
/// (Z_0 / Z_ref)^{3/2}. Schelleng's window (PHYSICS.md §7.1) runs from F_min ∝ Z_0² to
/// F_max ∝ Z_0 at a given β and v_b, so its geometric centre scales as Z_0^{3/2}: the
/// heavy C string needs about 4× the force of the D string, the A string about 0.8×.
pub fn string_force_scale(params: &StringParams) -> f64 {
    (params.z0_ns_m() / REFERENCE_Z0_NS_M).powf(1.5)
}

/// Target bow force of a stroke as a multiple of the base force, from the key velocity
/// v ∈ [0, 1]: 0.4 + 1.2 v (0.4× at the softest, 1× at v = 0.5, 1.6× at v = 1).
pub fn velocity_force_factor(velocity: f64) -> f64 {
    0.4 + 1.2 * velocity.clamp(0.0, 1.0)
}

/// Target bow speed of a stroke as a multiple of the base speed, from the key velocity:
/// 0.6 + 0.8 v (0.6× .. 1.4×, 1× at v = 0.5).
pub fn velocity_speed_factor(velocity: f64) -> f64 {
    0.6 + 0.8 * velocity.clamp(0.0, 1.0)
}

/// Bow acceleration of the attack, m/s², for a target force `force_n` on a string sounding
/// `freq_hz` with impedance `z0_ns_m` at bow position `beta`: the geometric mean of
/// Guettler's two bounds for a perfect attack from rest under Coulomb friction (PHYSICS.md
/// §7.5; `mu_s`, `mu_d` the static and dynamic friction coefficients),
///
///   a_lo = β(1−β) F [3μ_s − μ_d − 2√(2μ_s² − μ_s μ_d)] / (T_1 Z_0)
///   a_hi = β(1−β) F [(3−4β)μ_s − μ_d − 2√((1−2β)(2(1−β)μ_s² − μ_s μ_d))] / ((1−2β) T_1 Z_0),
///
/// clamped to `[min_mps2, max_mps2]`. The acceleration therefore follows the force, and so
/// the key velocity (Guettler's attacks need a ∝ F at a given β). §7.5 flags the bounds as
/// orientation only; `tests/performer.rs` checks that the resulting attacks do reach
/// Helmholtz motion within a note.
pub fn guettler_acceleration_mps2(
    force_n: f64,
    freq_hz: f64,
    z0_ns_m: f64,
    beta: f64,
    mu_s: f64,
    mu_d: f64,
    (min_mps2, max_mps2): (f64, f64),
) -> f64 {
    let b = beta.clamp(0.01, 0.45);
    let t1 = 1.0 / freq_hz.max(1.0);
    let common = b * (1.0 - b) * force_n.max(0.0) / (t1 * z0_ns_m.max(1e-6));
    let lo = common * (3.0 * mu_s - mu_d - 2.0 * (2.0 * mu_s * mu_s - mu_s * mu_d).max(0.0).sqrt());
    let hi_inner = (1.0 - 2.0 * b) * (2.0 * (1.0 - b) * mu_s * mu_s - mu_s * mu_d);
    let hi =
        common * ((3.0 - 4.0 * b) * mu_s - mu_d - 2.0 * hi_inner.max(0.0).sqrt()) / (1.0 - 2.0 * b);
    let a = (lo.max(0.0) * hi.max(0.0)).sqrt();
    if a.is_finite() {
        a.clamp(min_mps2, max_mps2)
    } else {
        min_mps2
    }
}

/// Schelleng's maximum bow force for Helmholtz motion, N (PHYSICS.md §7.1 Eq. 4,
/// F_max = 2 v_b Z_0/(β Δμ_eff), torsion ignored as [S1] §4.1 recommends), with the
/// velocity-dependent Δμ_eff = μ_s − μ(v_b/β) of `curve` at the Helmholtz sliding speed
/// (§7.4). For FC-H this is (2Z_0/Δμ)(v_b + βv_0)/β, finite as v_b → 0.
pub fn max_bow_force_n(curve: &FrictionCurve, bow_speed_mps: f64, z0_ns_m: f64, beta: f64) -> f64 {
    let b = beta.clamp(0.01, 0.45);
    let v = bow_speed_mps.abs();
    let dmu = effective_delta_mu(curve, v, b, SlipSpeed::Relative);
    if dmu > 0.0 {
        schelleng_max_force_n(v, z0_ns_m, b, dmu, Torsion::Ignored)
    } else {
        0.0
    }
}

/// Bow force of a stroke's attack, N: `fraction` × `max_force_n` (Schelleng's F_max of the
/// stroke's bowing, [`max_bow_force_n`]), never below the sustained force `sustain_n`.
///
/// [ENG], measured (`tests/performer.rs`, the scale test's doc): from rest, the transient
/// to Helmholtz motion is shortest with the force well up in the window: over 18 attacks
/// (open C3 on G, open D3, open A3; 6 forces in +0…12.5 %) the median time to Helmholtz
/// was 238, 185, 154, 120 and 143 ms at 0.3, 0.45, 0.6, 0.75 and 0.9 F_max (Eq. 4 of
/// §7.1); steady Helmholtz motion, once there, holds down to about 2× Eq. 11's F_min.
/// So the performer starts the note at 0.65 F_max, in the 0.6–0.75 plateau with a margin
/// below the upper edge, and relaxes to the expression's force.
pub fn attack_force_n(sustain_n: f64, max_force_n: f64, fraction: f64) -> f64 {
    sustain_n.max(fraction.max(0.0) * max_force_n)
}

/// The attack part of a stroke's force at `t_s` into it, 0..=1: 1 until `hold_s`, then a
/// raised cosine to 0 over `relax_s` (0 after). The force is
/// F_sustain × (1 + (k − 1) × envelope) for an attack of k × F_sustain.
pub fn attack_envelope(t_s: f64, hold_s: f64, relax_s: f64) -> f64 {
    if t_s <= hold_s {
        1.0
    } else if relax_s <= 0.0 || t_s >= hold_s + relax_s {
        0.0
    } else {
        0.5 * (1.0 + (std::f64::consts::PI * (t_s - hold_s) / relax_s).cos())
    }
}

/// Bow-force factor of CC1 (modulation wheel), value v ∈ [0, 1]: 4^{v − 1/2} (0.5× at the
/// bottom, 1× in the middle, 2× at the top). Before any CC1 arrives the factor is 1.
pub fn cc1_force_factor(value: f64) -> f64 {
    4f64.powf(value.clamp(0.0, 1.0) - 0.5)
}

/// Bow-force factor of channel or polyphonic pressure p ∈ [0, 1]: 1 + p (pressing harder
/// adds up to the base force again).
pub fn pressure_force_factor(pressure: f64) -> f64 {
    1.0 + pressure.clamp(0.0, 1.0)
}

/// Bow-speed factor of CC2 (breath) or CC11 (expression), v ∈ [0, 1]: v itself (no breath,
/// or expression at zero, stops the bow; full scale is the base speed). Before either
/// arrives the factor is 1 (MIDI's reset value of CC11 is 127).
pub fn breath_speed_factor(value: f64) -> f64 {
    value.clamp(0.0, 1.0)
}

/// β from CC74 or the note's timbre t ∈ [0, 1] around the base β: β_base × 2^{2t − 1}
/// (half the base at 0, the base at 0.5, double at 1), clamped to `[lo, hi]`, the string's
/// playable range. Before any CC74/timbre arrives t = 0.5.
pub fn timbre_beta(base_beta: f64, timbre: f64, (lo, hi): (f64, f64)) -> f64 {
    (base_beta * (2.0 * timbre.clamp(0.0, 1.0) - 1.0).exp2()).clamp(lo, hi)
}

/// The pluck of a pizzicato note of velocity v ∈ [0, 1] on a string of impedance
/// `z0_ns_m`: the finger pulls the string aside by d = 0.5 + 3.5 v mm (impulse
/// 2 Z_0 d, the momentum of two travelling waves of that displacement), at β_p =
/// 0.3 − 0.1 v of the sounding length (harder plucks nearer the bridge, brighter), over a
/// release of 6 − 4 v ms (harder is quicker, brighter).
pub fn pizz_pluck(velocity: f64, z0_ns_m: f64) -> Pluck {
    let v = velocity.clamp(0.0, 1.0);
    let displacement_m = (0.5 + 3.5 * v) * 1e-3;
    Pluck {
        position_beta: 0.3 - 0.1 * v,
        impulse_ns: 2.0 * z0_ns_m * displacement_m,
        duration_s: (6.0 - 4.0 * v) * 1e-3,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::string::presets::{CELLO_A3, CELLO_C2, CELLO_D3};

    #[test]
    fn equal_temperament() {
        assert!((key_freq_hz(69.0) - 440.0).abs() < 1e-12);
        assert!((key_freq_hz(60.0) - 261.625_565).abs() < 1e-5);
        assert!((key_freq_hz(48.0) - 130.812_783).abs() < 1e-5);
    }

    #[test]
    fn force_scale_follows_impedance() {
        assert!((string_force_scale(&CELLO_D3) - 1.0).abs() < 1e-4);
        let c = string_force_scale(&CELLO_C2);
        assert!((3.5..4.5).contains(&c), "C2 {c}");
        let a = string_force_scale(&CELLO_A3);
        assert!((0.6..0.95).contains(&a), "A3 {a}");
    }

    /// §7.5's example: D3, β = 0.1, μ_s = 0.8, μ_d = 0.3, F = 1 N gives 1.46 < a ≤ 2.16.
    #[test]
    fn guettler_bounds_example() {
        let a = guettler_acceleration_mps2(1.0, 146.8, 0.547449, 0.1, 0.8, 0.3, (0.0, 100.0));
        let want = (1.46f64 * 2.16).sqrt();
        assert!((a / want - 1.0).abs() < 0.02, "a = {a}, want {want}");
        // Proportional to force, clamped.
        let a2 = guettler_acceleration_mps2(2.0, 146.8, 0.547449, 0.1, 0.8, 0.3, (0.0, 100.0));
        assert!((a2 / a - 2.0).abs() < 1e-9);
        let c = guettler_acceleration_mps2(100.0, 146.8, 0.5, 0.1, 0.8, 0.3, (0.5, 10.0));
        assert_eq!(c, 10.0);
        let z = guettler_acceleration_mps2(0.0, 146.8, 0.5, 0.1, 0.8, 0.3, (0.5, 10.0));
        assert_eq!(z, 0.5);
    }

    /// F_max with FC-H is §7.4's closed form (2Z_0/Δμ)(v_b + βv_0)/β: 3.285 N for the
    /// D3 string at v_b = 0.1 m/s, β = 0.1.
    #[test]
    fn max_force_is_schelleng_eq4() {
        let z0 = CELLO_D3.z0_ns_m();
        for &(v, b) in &[(0.1, 0.1), (0.05, 0.07), (0.3, 0.2)] {
            let f = max_bow_force_n(&FrictionCurve::FC_H, v, z0, b);
            let want = 2.0 * z0 / 0.4 * (v + b * 0.2) / b;
            assert!((f / want - 1.0).abs() < 1e-12, "{f} vs {want}");
        }
        let d3 = max_bow_force_n(&FrictionCurve::FC_H, 0.1, z0, 0.1);
        assert!((d3 - 3.285).abs() < 1e-3, "{d3}");
        // Sign of the bow speed does not matter.
        assert_eq!(d3, max_bow_force_n(&FrictionCurve::FC_H, -0.1, z0, 0.1));
    }

    #[test]
    fn attack_force_and_envelope() {
        assert_eq!(attack_force_n(0.8, 3.0, 0.65), 0.65 * 3.0);
        assert_eq!(attack_force_n(2.5, 3.0, 0.65), 2.5);
        assert_eq!(attack_force_n(0.8, 3.0, 0.0), 0.8);
        assert_eq!(attack_envelope(0.05, 0.1, 0.1), 1.0);
        assert_eq!(attack_envelope(0.1, 0.1, 0.1), 1.0);
        assert!((attack_envelope(0.15, 0.1, 0.1) - 0.5).abs() < 1e-12);
        assert_eq!(attack_envelope(0.2, 0.1, 0.1), 0.0);
        assert_eq!(attack_envelope(0.5, 0.1, 0.1), 0.0);
        assert_eq!(attack_envelope(0.11, 0.1, 0.0), 0.0);
        let mut last = 1.0;
        for k in 0..=20 {
            let e = attack_envelope(0.1 + 0.005 * k as f64, 0.1, 0.1);
            assert!(e <= last && (0.0..=1.0).contains(&e));
            last = e;
        }
    }

    #[test]
    fn controller_curves() {
        assert!((cc1_force_factor(0.5) - 1.0).abs() < 1e-12);
        assert!((cc1_force_factor(0.0) - 0.5).abs() < 1e-12);
        assert!((cc1_force_factor(1.0) - 2.0).abs() < 1e-12);
        assert_eq!(pressure_force_factor(0.0), 1.0);
        assert_eq!(pressure_force_factor(1.0), 2.0);
        assert_eq!(breath_speed_factor(0.25), 0.25);
        let r = (0.02, 0.3);
        assert!((timbre_beta(0.1, 0.5, r) - 0.1).abs() < 1e-12);
        assert!((timbre_beta(0.1, 0.0, r) - 0.05).abs() < 1e-12);
        assert!((timbre_beta(0.1, 1.0, r) - 0.2).abs() < 1e-12);
        assert_eq!(timbre_beta(0.2, 1.0, r), 0.3);
        assert_eq!(velocity_force_factor(0.5), 1.0);
        assert_eq!(velocity_speed_factor(0.5), 1.0);
    }

    #[test]
    fn pluck_follows_velocity() {
        let soft = pizz_pluck(0.1, 0.55);
        let hard = pizz_pluck(1.0, 0.55);
        assert!(hard.impulse_ns > 4.0 * soft.impulse_ns);
        assert!(hard.duration_s < soft.duration_s && hard.position_beta < soft.position_beta);
        assert!(hard.position_beta > 0.0 && soft.position_beta < 0.5);
        assert!((hard.impulse_ns - 2.0 * 0.55 * 4e-3).abs() < 1e-12);
    }
}
