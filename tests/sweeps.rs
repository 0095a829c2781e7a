//! Guettler and Schelleng studies on small grids (docs/physics.md §9.5 T-SIM-2, T-SIM-3, T-SIM-4
//! as directions of change). Grids are coarse to keep the suite short; each test states
//! what it asserts and prints its counts.

use rosin::analysis::motion::MotionClass;
use rosin::body::body_preset;
use rosin::bow::{ContactParams, FrictionConfig, FrictionCurve, FrictionKind};
use rosin::string::presets::CELLO_D3;
use rosin::study::guettler::{
    DEFAULT_DURATION_S, DEFAULT_SETTLE_PERIODS, Gesture, GuettlerConfig, GuettlerOutcome,
    GuettlerStudy,
};
use rosin::study::sweep::{DEFAULT_SAMPLE_RATE_HZ, StudyInstrument, linspace, run_cells};

/// The datum Guettler study of `[S0]` §B: D3 open, `cello` body, 0.25 s, stiffness on.
fn guettler(kind: FrictionKind, beta: f64, contact: ContactParams) -> GuettlerConfig {
    GuettlerConfig {
        instrument: StudyInstrument {
            string: CELLO_D3,
            body_modes: body_preset("cello").unwrap().modes.to_vec(),
            friction: FrictionConfig {
                kind,
                contact,
                ..FrictionConfig::default()
            },
            stiffness: true,
            finger_stopped: false,
            torsion: false,
            sample_rate_hz: DEFAULT_SAMPLE_RATE_HZ,
        },
        pitch_hz: CELLO_D3.open_freq_hz,
        beta,
        duration_s: DEFAULT_DURATION_S,
        gesture: Gesture::Guettler,
        settle_periods: DEFAULT_SETTLE_PERIODS,
    }
}

/// The successes (a, F_b) on an 8 × 8 grid, a ∈ [0.25, 3] m/s², F_b ∈ [0.2, 2.6] N.
fn successes(config: GuettlerConfig) -> Vec<(f64, f64)> {
    let xs = linspace(0.25, 3.0, 8);
    let fs = linspace(0.2, 2.6, 8);
    let cells = GuettlerStudy::grid(&xs, &fs);
    let study = GuettlerStudy::new(config).unwrap();
    let mut out: Vec<Option<GuettlerOutcome>> = vec![None; cells.len()];
    run_cells(&cells, 2, |c| study.run_cell(c), |i, r| out[i] = Some(r)).unwrap();
    for o in out.iter().flatten() {
        assert_eq!(
            o.class == MotionClass::Helmholtz,
            o.transient_periods.is_some()
        );
    }
    out.iter()
        .zip(&cells)
        .filter(|(o, _)| o.unwrap().class == MotionClass::Helmholtz)
        .map(|(_, c)| (c.x, c.force_n))
        .collect()
}

/// N_H and the force centroid F̄ of the [`successes`].
fn playable(config: GuettlerConfig) -> (usize, f64) {
    let ok = successes(config);
    let centroid = if ok.is_empty() {
        f64::NAN
    } else {
        ok.iter().map(|(_, f)| f).sum::<f64>() / ok.len() as f64
    };
    (ok.len(), centroid)
}

/// T-SIM-4: the original thermal model has a larger Guettler region than the friction
/// curve (β = 0.0899, same string and body).
#[test]
fn t_sim_4_original_thermal_beats_friction_curve() {
    let (n_curve, _) = playable(guettler(
        FrictionKind::Curve,
        0.0899,
        ContactParams::default(),
    ));
    let (n_orig, _) = playable(guettler(
        FrictionKind::ThermalOriginal,
        0.0899,
        ContactParams::default(),
    ));
    println!("N_H: friction curve {n_curve}, original thermal {n_orig} of 64");
    assert!(n_orig > n_curve, "original {n_orig} vs curve {n_curve}");
}

/// T-SIM-3: contact area ×2 lowers the force centroid of the successes (original model,
/// β = 0.0899).
#[test]
fn t_sim_3_contact_area_lowers_force_centroid() {
    let datum = ContactParams::default();
    let doubled = ContactParams {
        area_scale: 2.0,
        ..datum
    };
    let (n1, f1) = playable(guettler(FrictionKind::ThermalOriginal, 0.0899, datum));
    let (n2, f2) = playable(guettler(FrictionKind::ThermalOriginal, 0.0899, doubled));
    println!("datum: N_H {n1}, F̄ {f1:.3} N; area ×2: N_H {n2}, F̄ {f2:.3} N");
    assert!(
        n1 >= 3 && n2 >= 3,
        "too few successes to compare: {n1}, {n2}"
    );
    assert!(f2 < f1, "F̄ {f2} (×2) vs {f1} (datum)");
}

/// T-SIM-3: contact area ×½ raises the force centroid of the successes, for both thermal
/// models (β = 0.0899; measured on this grid: original 1.48 → 1.75 N, enhanced 1.27 →
/// 1.94 N).
#[test]
fn t_sim_3_half_contact_area_raises_force_centroid() {
    let datum = ContactParams::default();
    let halved = ContactParams {
        area_scale: 0.5,
        ..datum
    };
    for kind in [FrictionKind::ThermalOriginal, FrictionKind::ThermalEnhanced] {
        let (n1, f1) = playable(guettler(kind, 0.0899, datum));
        let (n2, f2) = playable(guettler(kind, 0.0899, halved));
        println!("{kind:?}: datum N_H {n1}, F̄ {f1:.3} N; area ×½: N_H {n2}, F̄ {f2:.3} N");
        assert!(
            n1 >= 3 && n2 >= 3,
            "{kind:?}: too few successes to compare: {n1}, {n2}"
        );
        assert!(f2 > f1, "{kind:?}: F̄ {f2} (×½) vs {f1} (datum)");
    }
}

/// T-SIM-3: a larger β grows the playable region, for both thermal models (β = 0.0899 →
/// 0.13; measured on this grid, without torsion: original 19 → 25, enhanced 9 → 24 of 64).
/// With torsion (the Guettler gallery, 40 × 40) the original model grows (591 → 861 of
/// 1600) but the enhanced one shrinks (655 → 528): not asserted here.
#[test]
fn t_sim_3_larger_beta_grows_playable_region() {
    let contact = ContactParams::default();
    for kind in [FrictionKind::ThermalOriginal, FrictionKind::ThermalEnhanced] {
        let (n1, _) = playable(guettler(kind, 0.0899, contact));
        let (n2, _) = playable(guettler(kind, 0.13, contact));
        println!("{kind:?}: N_H at β 0.0899 {n1}, at β 0.13 {n2} of 64");
        assert!(n2 > n1, "{kind:?}: N_H {n2} (β 0.13) vs {n1} (β 0.0899)");
    }
}

/// T-SIM-2 on a reduced grid (`[S1]` Fig. 7 protocol, §6.4): finger-stopped C2, no stiffness,
/// the single-mode `wolf` body, v_b = 5 cm/s; notes −9.65, +4.02 and +6.07 Hz from the body
/// mode; 7 β values log-spaced 0.016–0.19; 24 forces log-spaced 0.05–11 N.
///
/// Asserts:
/// - no Helmholtz point lies more than 5 % below Eq. 11, and Helmholtz occurs at every note
///   (so the check is not vacuous);
/// - at +4.02 Hz the playable range is split: a β without Helmholtz motion lies between two
///   β values with it, and the gap holds a β where Eq. 11 exceeds Eq. 4 (the pattern `[S1]`
///   explains the split by).
///
/// Measured: Helmholtz per β [5, 6, 6, 5, 7, 9, 8] at −9.65 Hz, [2, 1, 0, 0, 0, 2, 2] at
/// +4.02 Hz (Eq. 11 > Eq. 4 at β = 0.055), [0, 0, 0, 0, 0, 3, 4] at +6.07 Hz; lowest
/// F/F_Eq11 1.28.
///
/// `[S1]` (and §9.5) show the split at +6.07 Hz. Rosin splits at +1.99 and +4.02 Hz (14 β × 30
/// forces: gaps at β 0.05–0.11 and 0.034–0.11) but not at +6.07 Hz, where the low-β range is
/// missing. Rosin's lower boundary sits 1.3–1.6× Eq. 11 at β < 0.03 (up to 3× at β = 0.19),
/// and at +6.07 Hz the low-β window is only 1.5–1.8× wide (Eq. 11 to Eq. 4). Inside it
/// (β ≈ 0.02, 5.3–8.2 N) the primed Helmholtz motion turns after 15–20 periods into a
/// self-sustained beat (a premature slip 0.3–0.4 T_1 after every second or third onset), at
/// 48, 96 and 192 kHz alike. An independent from-scratch waveguide of the same protocol shows
/// both (1.6–3.8× Eq. 11; the same breakdown at +6.07 Hz). docs/research-cli.md lists the
/// measurements.
///
/// Friction: FC-SW (μ_s = 1.2, §3.2), the curve `[S1]` §3.1 Fig. 6 uses ("1.2, the maximum
/// value considered for the static friction coefficient"), not the default FC-H. With FC-H
/// (Δμ 0.30–0.37 at these slip speeds, against 0.85) the low-β playable window at +6.07 Hz
/// lies at 12.2–18.7 N (Eq. 11 to Eq. 4 at β ≈ 0.02), above `[S1]`'s 11 N axis, and at
/// v_b = 5 cm/s FC-H (v_0 = 0.2 m/s) has no stick–slip jump below
/// F_b = 2 Z_0/|μ′(0)| = 1.39 N: slips are slow and long (86 samples instead of βT_1 = 49
/// on a rigid bridge at 0.3 N, β = 0.083), and on a rigid bridge Helmholtz ends at
/// β = 0.19 below 0.45 × Eq. 4.
#[test]
fn t_sim_2_schelleng_lower_boundary_and_split_range() {
    use rosin::playability::MinForceSolver;
    use rosin::string::presets::CELLO_C2;
    use rosin::study::schelleng::{
        DEFAULT_ANALYSE_PERIODS, DEFAULT_DISCARD_PERIODS, DEFAULT_PRIME_PERIODS, SchellengConfig,
        SchellengStudy,
    };
    use rosin::study::sweep::logspace;
    let config = SchellengConfig {
        instrument: StudyInstrument {
            string: CELLO_C2,
            body_modes: body_preset("wolf").unwrap().modes.to_vec(),
            friction: FrictionConfig {
                curve: FrictionCurve::FC_SW,
                ..FrictionConfig::default()
            },
            stiffness: false,
            finger_stopped: true,
            torsion: false,
            sample_rate_hz: DEFAULT_SAMPLE_RATE_HZ,
        },
        bow_speed_mps: 0.05,
        prime_periods: DEFAULT_PRIME_PERIODS,
        discard_periods: DEFAULT_DISCARD_PERIODS,
        analyse_periods: DEFAULT_ANALYSE_PERIODS,
    };
    let study = SchellengStudy::new(config).unwrap();
    // [S1]'s notes j = 0, 7 and 8: 162.35 · 2^(20 j / 1200) Hz.
    let note = |j: f64| 162.35 * 2f64.powf(20.0 * j / 1200.0);
    let notes = [note(0.0), note(7.0), note(8.0)];
    let betas = logspace(0.016, 0.19, 7);
    let forces = logspace(0.05, 11.0, 24);
    let cells = SchellengStudy::grid(&notes, &betas, &forces);
    let mut out = vec![None; cells.len()];
    run_cells(&cells, 2, |c| study.run_cell(c), |i, r| out[i] = Some(r)).unwrap();
    let mut solver = MinForceSolver::default();
    let mut worst: f64 = f64::INFINITY;
    let mut per_note = Vec::new();
    for (ni, &f0) in notes.iter().enumerate() {
        let mut per_beta = Vec::new();
        let mut crossed = Vec::new();
        for (bi, &b) in betas.iter().enumerate() {
            let lim = study.limits(&mut solver, f0, b);
            crossed.push(lim.min_force_eq11_n > lim.max_force_eq4_n);
            let mut n = 0;
            for (fi, &f) in forces.iter().enumerate() {
                let o = out[(ni * betas.len() + bi) * forces.len() + fi].unwrap();
                if o.class == MotionClass::Helmholtz {
                    n += 1;
                    worst = worst.min(f / lim.min_force_eq11_n);
                }
            }
            per_beta.push(n);
        }
        println!(
            "f0 {f0:.2} Hz ({:+.2} Hz): Helmholtz per β {per_beta:?}; Eq. 11 > Eq. 4 at {crossed:?}",
            f0 - 172.0
        );
        assert!(
            per_beta.iter().sum::<usize>() > 0,
            "no Helmholtz at {f0} Hz"
        );
        per_note.push((per_beta, crossed));
    }
    println!("lowest F/F_min(Eq. 11) among Helmholtz points: {worst:.3}");
    assert!(worst > 0.95, "a Helmholtz point at {worst:.3} × Eq. 11");
    // The split at +4.02 Hz: a gap β between two playable ones, holding an Eq. 11 > Eq. 4 β.
    let (per_beta, crossed) = &per_note[1];
    let first = per_beta.iter().position(|&n| n > 0).unwrap();
    let last = per_beta.iter().rposition(|&n| n > 0).unwrap();
    let gap = (first..=last)
        .filter(|&i| per_beta[i] == 0)
        .collect::<Vec<_>>();
    assert!(!gap.is_empty(), "no split at +4.02 Hz: {per_beta:?}");
    assert!(
        gap.iter().any(|&i| crossed[i]),
        "the gap {gap:?} at +4.02 Hz holds no β with Eq. 11 > Eq. 4 ({crossed:?})"
    );
}

/// T-SIM-3: the finger-stopped string (η_F × 3 at the datum's pitch, `[S0]` §B) grows the
/// playable region, for both thermal models (β = 0.0899).
#[test]
fn t_sim_3_finger_stopped_grows_playable_region() {
    let contact = ContactParams::default();
    for kind in [FrictionKind::ThermalOriginal, FrictionKind::ThermalEnhanced] {
        let datum = guettler(kind, 0.0899, contact);
        let mut stopped = datum.clone();
        stopped.instrument.finger_stopped = true;
        let (n1, _) = playable(datum);
        let (n2, _) = playable(stopped);
        println!("{kind:?}: N_H open {n1}, finger-stopped {n2} of 64");
        assert!(
            n2 > n1,
            "{kind:?}: N_H {n2} (finger-stopped) vs {n1} (open)"
        );
    }
}

/// T-SIM-3: at large β (0.13) the enhanced model has fewer successes than the original in
/// the upper left of the diagram (high force, low acceleration: F_b > 1.5 N, a < 1.5 m/s²).
/// With torsion, as in `[S0]` (without it this grid has 1 success there for either model);
/// the gallery (40 × 40) has 47 for the original model and 7 for the enhanced one.
#[test]
fn t_sim_3_enhanced_fewer_upper_left_successes_at_large_beta() {
    let upper_left = |kind| {
        let mut config = guettler(kind, 0.13, ContactParams::default());
        config.instrument.torsion = true;
        config.instrument.sample_rate_hz = 96_000.0;
        let ok = successes(config);
        ok.iter().filter(|&&(a, f)| a < 1.5 && f > 1.5).count()
    };
    let original = upper_left(FrictionKind::ThermalOriginal);
    let enhanced = upper_left(FrictionKind::ThermalEnhanced);
    println!("upper-left successes at β 0.13: original {original}, enhanced {enhanced}");
    assert!(
        enhanced < original,
        "enhanced {enhanced} vs original {original}"
    );
}
