//! The bow hair (docs/physics.md §3.5) and the contact-memory variant (§4.2) in the whole model,
//! and `[S1]`'s two minimum-force claims (§9.5, issue 18).
//!
//! Fast tests run in the suite. The measurement behind docs/research-cli.md's tables is
//! `cargo test --release -p rosin --test hair -- --ignored --nocapture fig7_ratio_table`.

use rosin::analysis::motion::MotionClass;
use rosin::body::body_preset;
use rosin::bow::{BowHair, FrictionConfig, FrictionCurve, FrictionKind, FrictionModel, HairRibbon};
use rosin::playability::MinForceSolver;
use rosin::string::presets::CELLO_C2;
use rosin::study::schelleng::{
    DEFAULT_ANALYSE_PERIODS, DEFAULT_DISCARD_PERIODS, DEFAULT_PRIME_PERIODS, SchellengCell,
    SchellengConfig, SchellengStudy,
};
use rosin::study::sweep::{DEFAULT_SAMPLE_RATE_HZ, StudyInstrument, logspace, run_cells};
use rosin::thermal::ContactMemory;

/// `[S1]` Fig. 7's first note, −9.65 Hz from the `wolf` mode, Hz.
const F0_LOW_HZ: f64 = 162.35;
/// `[S1]`'s +4.02 Hz note (j = 7 of the 20-cent steps), Hz.
fn f0_high_hz() -> f64 {
    F0_LOW_HZ * 2f64.powf(140.0 / 1200.0)
}

/// The `[S1]` Fig. 7 study (FC-SW, finger-stopped C2 without stiffness, `wolf` body,
/// 5 cm/s) with bow hair `hair` and torsion on or off.
fn fig7(hair: BowHair, torsion: bool) -> SchellengStudy {
    let string = CELLO_C2;
    let rate = if torsion {
        StudyInstrument::default_rate_hz(&string, true, 0.016, f0_high_hz())
    } else {
        DEFAULT_SAMPLE_RATE_HZ
    };
    SchellengStudy::new(SchellengConfig {
        instrument: StudyInstrument {
            string,
            body_modes: body_preset("wolf").unwrap().modes.to_vec(),
            friction: FrictionConfig {
                curve: FrictionCurve::FC_SW,
                hair,
                ..FrictionConfig::default()
            },
            stiffness: false,
            finger_stopped: true,
            torsion,
            sample_rate_hz: rate,
        },
        bow_speed_mps: 0.05,
        prime_periods: DEFAULT_PRIME_PERIODS,
        discard_periods: DEFAULT_DISCARD_PERIODS,
        analyse_periods: DEFAULT_ANALYSE_PERIODS,
    })
    .unwrap()
}

/// Classes of the cells at `f0` and `beta` with forces `ratios` × the limit `pick` picks.
fn classes(
    study: &SchellengStudy,
    f0: f64,
    beta: f64,
    ratios: &[f64],
    pick: fn(&rosin::study::schelleng::Limits) -> f64,
) -> Vec<MotionClass> {
    let lim = study.limits(&mut MinForceSolver::default(), f0, beta);
    let cells: Vec<SchellengCell> = ratios
        .iter()
        .map(|r| SchellengCell {
            f0_hz: f0,
            beta,
            force_n: r * pick(&lim),
        })
        .collect();
    let mut out = vec![MotionClass::Decaying; cells.len()];
    run_cells(&cells, 2, |c| study.run_cell(c).class, |i, r| out[i] = r).unwrap();
    out
}

/// Off is today's model exactly, and an infinitely stiff hair run through the hair code
/// path (Y_hair = 0) is bit-identical to it; a very stiff finite hair (R = 10⁹ kg/s) is the
/// rigid bow to 1e-6 N in every sample's friction force.
#[test]
fn stiff_hair_limit_is_the_rigid_bow() {
    let run = |hair: BowHair, kind: FrictionKind| {
        let config = FrictionConfig {
            kind,
            hair,
            ..FrictionConfig::default()
        };
        let mut m = FrictionModel::new(&config, 96_000.0);
        // A Helmholtz-like history: the string's free velocity swings against the bow.
        (0..20_000)
            .map(|n| {
                let t = n as f64 / 96_000.0;
                let dvh = 0.6 * (2.0 * std::f64::consts::PI * 147.0 * t).sin().powi(3) - 0.1;
                m.step(dvh, 0.8, 1.19).force_n
            })
            .collect::<Vec<_>>()
    };
    for kind in [
        FrictionKind::Curve,
        FrictionKind::ThermalOriginal,
        FrictionKind::ThermalEnhanced,
    ] {
        let rigid = run(BowHair::Rigid, kind);
        let inf = run(
            BowHair::Resistive {
                resistance_kg_s: f64::INFINITY,
            },
            kind,
        );
        assert!(
            rigid
                .iter()
                .zip(&inf)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "{kind:?}: Y_hair = 0 is not bit-identical"
        );
        for stiff in [
            BowHair::Resistive {
                resistance_kg_s: 1e9,
            },
            BowHair::Ribbon(HairRibbon {
                impedance_kg_s: 1e9,
                ..HairRibbon::longitudinal(1.0)
            }),
        ] {
            let s = run(stiff, kind);
            let worst = rigid
                .iter()
                .zip(&s)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(worst < 1e-6, "{kind:?} {stiff:?}: {worst} N");
        }
        // A realistic hair does change the force (the test can fail).
        let soft = run(BowHair::Ribbon(HairRibbon::longitudinal(0.25)), kind);
        let diff = rigid
            .iter()
            .zip(&soft)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(diff > 1e-3, "{kind:?}: the hair changed nothing ({diff})");
    }
}

/// The bowed string never gets energy out of the hair: the work the string does on the
/// hair, Σ (−f) v_hair Δt, stays ≥ 0 over a bowed run (§3.5 passivity), with the hair's
/// velocity what [`FrictionModel::hair_velocity_mps`] reports.
#[test]
fn bowed_hair_only_absorbs_energy() {
    for hair in [
        BowHair::Ribbon(HairRibbon::longitudinal(1.0)),
        BowHair::Ribbon(HairRibbon::longitudinal(0.25)),
        BowHair::Resistive {
            resistance_kg_s: 12.0,
        },
    ] {
        let config = FrictionConfig {
            curve: FrictionCurve::FC_SW,
            hair,
            ..FrictionConfig::default()
        };
        let mut m = FrictionModel::new(&config, 96_000.0);
        let mut work = 0.0;
        let mut min_work: f64 = 0.0;
        for n in 0..40_000 {
            let t = n as f64 / 96_000.0;
            let dvh = 0.5 * (2.0 * std::f64::consts::PI * 162.0 * t).sin() - 0.05;
            let sol = m.step(dvh, 0.5, 0.36);
            work += -sol.force_n * m.hair_velocity_mps() / 96_000.0;
            min_work = min_work.min(work);
        }
        assert!(min_work >= -1e-12, "{hair:?}: {min_work}");
        assert!(work > 0.0, "{hair:?}: no energy went into the hair");
    }
}

/// §4.2 variant limits: slipping, the growing window is the transit time (the model equals
/// the capped one while it slides); a short stick keeps τ near t_tr at recapture; a long
/// stick reaches τ_max (capped, ∞ reported) and then behaves as the capped model does.
#[test]
fn growing_contact_memory_limits() {
    use rosin::bow::ContactParams;
    use rosin::thermal::{ThermalContact, ThermalLaw, ThermalParams};
    let fs = 192_000.0;
    let params = ThermalParams::default();
    let make = |memory| {
        let mut c =
            ThermalContact::new(ThermalLaw::Original, &ContactParams::default(), &params, fs);
        c.set_memory(memory);
        c
    };
    let (mut capped, mut growing) = (make(ContactMemory::Capped), make(ContactMemory::Growing));
    // Before any slip: capped.
    assert!(growing.window_s().is_infinite());
    // Steady sliding at 0.3 m/s: identical temperatures; window = t_tr = 8a/(3πu).
    let mut u_steady = 0.0;
    for _ in 0..2000 {
        let a = capped.step(-3.0, 1.0, 1.0);
        let b = growing.step(-3.0, 1.0, 1.0);
        assert_eq!(a, b);
        u_steady = b.dv_mps.abs();
        assert_eq!(capped.temperature_k(), growing.temperature_k());
    }
    let t_tr = growing.window_s();
    assert!(t_tr > 1e-5 && t_tr < 1e-3, "t_tr {t_tr}");
    // A stick: τ = t_tr + kΔt exactly, then capped at τ_max.
    let mut k = 0;
    let mut diverged = false;
    while growing.window_s().is_finite() {
        let a = capped.step(0.0, 1.0, 1.0);
        let b = growing.step(0.0, 1.0, 1.0);
        assert!(a.stuck && b.stuck);
        k += 1;
        if growing.window_s().is_finite() {
            let expect = t_tr + k as f64 / fs;
            assert!((growing.window_s() - expect).abs() < 1e-12, "k {k}");
        }
        diverged |= capped.temperature_k() != growing.temperature_k();
        assert!(k < 10_000);
    }
    // A short stick differs from today's (the window is the point); the long one ends at
    // τ_max: k Δt ≈ τ_max − t_tr.
    assert!(diverged);
    let tau_max = params.tau_max_s;
    assert!(
        ((k as f64 / fs) - (tau_max - t_tr)).abs() < 2.0 / fs,
        "k {k}"
    );
    // The short windows conduct more: the growing patch has cooled further (measured 3.7
    // against 15.5 K after the 20 ms stick).
    let (t_a, t_b) = (capped.temperature_k(), growing.temperature_k());
    assert!(
        t_b < 0.5 * t_a,
        "after τ_max: capped {t_a} K, growing {t_b} K"
    );
    // A new slip restarts from the transit time t_tr = (8a/3π)/u at its own speed.
    let u = growing.step(-3.0, 1.0, 1.0).dv_mps.abs();
    let length = t_tr * u_steady;
    assert!((growing.window_s() * u - length).abs() < 1e-12 * length.max(1e-300) + 1e-18);
}

/// `[S1]` claim 1 (§3.3): between −9.65 and +4.02 Hz there are "many occurrences" of
/// Helmholtz motion below Eq. 5. Rosin agrees only at the low end: at β = 0.016 and
/// 0.55, 0.7, 0.85 × Eq. 5 it plays Helmholtz at −9.65 and −7.76 Hz (notes j = 0, 1), with
/// the rigid bow and with the ribbon, but not at +4.02 Hz (j = 7: raucous; also none at
/// j = 3, 5 — measured). Both halves are asserted, so the documented disagreement stays true.
#[test]
fn s1_helmholtz_below_eq5() {
    let note = |j: f64| F0_LOW_HZ * 2f64.powf(20.0 * j / 1200.0);
    let below = [0.55, 0.7, 0.85];
    let eq5 = |l: &rosin::study::schelleng::Limits| l.min_force_eq5_n;
    for hair in [
        BowHair::Rigid,
        BowHair::Ribbon(HairRibbon::longitudinal(0.25)),
    ] {
        let study = fig7(hair, false);
        for j in [0.0, 1.0] {
            let c = classes(&study, note(j), 0.016, &below, eq5);
            assert!(c.contains(&MotionClass::Helmholtz), "{hair:?} j {j}: {c:?}");
        }
    }
    let c = classes(
        &fig7(BowHair::Rigid, false),
        f0_high_hz(),
        0.016,
        &below,
        eq5,
    );
    assert!(!c.contains(&MotionClass::Helmholtz), "+4.02 Hz: {c:?}");
}

/// `[S1]` claim 2: the simulated minimum lies "slightly" above Eq. 11. Rosin does not reach
/// that: at β = 0.083, −9.65 Hz, on the grid of [`fig7_ratio_table`] (Eq. 11 × 0.3…4, 48
/// log steps), the lowest Helmholtz force is 1.85× Eq. 11 with the rigid bow and 1.66×
/// with the best-supported model (the longitudinal ribbon, all hairs, and torsion). Both
/// are asserted exactly on that grid: Helmholtz at the measured point, none one step below.
#[test]
fn s1_minimum_above_eq11_ratio() {
    let grid = logspace(0.3, 4.0, 48);
    let eq11 = |l: &rosin::study::schelleng::Limits| l.min_force_eq11_n;
    for (hair, torsion, i, ratio) in [
        (BowHair::Rigid, false, 33, 1.85),
        (
            BowHair::Ribbon(HairRibbon::longitudinal(1.0)),
            true,
            31,
            1.66,
        ),
    ] {
        assert!((grid[i] - ratio).abs() < 0.005, "grid {}", grid[i]);
        let c = classes(
            &fig7(hair, torsion),
            F0_LOW_HZ,
            0.083,
            &[grid[i - 1], grid[i]],
            eq11,
        );
        assert_ne!(c[0], MotionClass::Helmholtz, "{hair:?} {torsion}: {c:?}");
        assert_eq!(c[1], MotionClass::Helmholtz, "{hair:?} {torsion}: {c:?}");
    }
}

/// The measurement behind docs/research-cli.md: lowest Helmholtz force ÷ Eq. 11 and ÷ Eq. 5
/// at −9.65 Hz for the four β, per hair and torsion setting (forces Eq. 11 × 0.3…4, 48
/// log-spaced: steps of 5.6 %).
#[test]
#[ignore = "a study (about a minute): run with --ignored --nocapture"]
fn fig7_ratio_table() {
    let hairs: Vec<(&str, BowHair)> = [
        "off",
        "ribbon",
        "ribbon:0.5",
        "ribbon:0.25",
        "resistive:10",
        "resistive:15",
        "resistive:48",
    ]
    .iter()
    .map(|n| (*n, BowHair::parse(n).unwrap()))
    .collect();
    let betas = [0.016, 0.0365, 0.083, 0.19];
    let ratios = logspace(0.3, 4.0, 48);
    for torsion in [false, true] {
        for (name, hair) in &hairs {
            let study = fig7(*hair, torsion);
            let mut row = Vec::new();
            for &b in &betas {
                let lim = study.limits(&mut MinForceSolver::default(), F0_LOW_HZ, b);
                let c = classes(&study, F0_LOW_HZ, b, &ratios, |l| l.min_force_eq11_n);
                let lowest = c
                    .iter()
                    .position(|&k| k == MotionClass::Helmholtz)
                    .map(|i| ratios[i]);
                row.push(match lowest {
                    Some(r) => format!(
                        "{r:.2} ({:.2})",
                        r * lim.min_force_eq11_n / lim.min_force_eq5_n
                    ),
                    None => "none".to_owned(),
                });
            }
            println!("torsion {torsion} hair {name}: {}", row.join(" / "));
        }
    }
}
