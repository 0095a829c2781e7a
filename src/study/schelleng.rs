//! Schelleng diagrams: steady bowing over log β × log bow force from primed Helmholtz
//! motion, optionally over a list of played notes (docs/physics.md §5.5, §6.4, §6.5; `[S1]` §3.2
//! Fig. 7), and the Eq. 4, 5 and 11 lines drawn over them (§7).
//!
//! A cell stops its string to f_0, bows it at β, then (§5.5):
//! 1. primes: the string is put into ideal Helmholtz motion (travelling waves set directly,
//!    [`crate::string::waveguide::Waveguide::set_helmholtz_state`]; driving it from rest
//!    leaves the slowly decaying free modes of the two segments in it), then for
//!    [`SchellengConfig::prime_periods`] periods the bow-point velocity is prescribed as the
//!    ideal Helmholtz rectangle (v_b for (1−β)T_1, then −v_b(1−β)/β for βT_1), which lets
//!    the body settle;
//! 2. gives the string the static deflection of the friction force it will carry
//!    ([`DEFLECT_PERIODS`], [`static_deflection_m`]): the prescribed motion leaves the mean
//!    bow force at whatever the ideal rectangle needs, not at the F_b μ(v_b/β) of slipping
//!    (`[ENG]` step added to the §5.5 priming, which does not say what mean force the string
//!    should carry at the switch);
//! 3. switches to the friction law and discards [`SchellengConfig::discard_periods`];
//! 4. classifies the last [`SchellengConfig::analyse_periods`] periods (§6.2) and measures
//!    the sawtoothness of the bridge force there (§6.5).

use super::sweep::{StudyInstrument, SweepError, set_note};
use crate::analysis::motion::{
    MotionClass, classify_window, helmholtz_jump_n, is_force_decayed, mean_period_samples,
    reversing_slip_onsets, sawtoothness,
};
use crate::analysis::pitch::cents;
use crate::body::{Mode, admittance};
use crate::bow::{ContactSolution, FrictionCurve, FrictionKind};
use crate::controls::MAX_STRINGS;
use crate::instrument::{BowState, Instrument};
use crate::playability::{Bowing, DeltaMu, MinForceSolver, SlipSpeed, Torsion};

/// Default bow speed of the `[S1]` protocol, m/s (§6.4).
pub const DEFAULT_BOW_SPEED_MPS: f64 = 0.05;
/// Periods of prescribed Helmholtz motion (§5.5).
pub const DEFAULT_PRIME_PERIODS: usize = 10;
/// Periods discarded after switching to friction (§5.5).
pub const DEFAULT_DISCARD_PERIODS: usize = 20;
/// Periods analysed at the end (§6.5).
pub const DEFAULT_ANALYSE_PERIODS: usize = 10;

/// Periods over which the static deflection is added after priming (step 2 of the module
/// doc) `[ENG]`: a raised-cosine velocity pulse this long is smooth on the time scale of the
/// body modes (5 periods of a 162 Hz note are 31 ms, the `wolf` mode's period 5.8 ms).
pub const DEFLECT_PERIODS: usize = 5;

/// Samples between housekeeping calls (denormal flush and finiteness check).
const HOUSEKEEPING_INTERVAL: usize = 64;

/// Everything fixed for a Schelleng study.
#[derive(Debug, Clone, PartialEq)]
pub struct SchellengConfig {
    /// The bowed instrument.
    pub instrument: StudyInstrument,
    /// Constant bow speed v_b, m/s.
    pub bow_speed_mps: f64,
    /// Priming periods.
    pub prime_periods: usize,
    /// Discarded periods after priming.
    pub discard_periods: usize,
    /// Analysed periods (≥ 10 for the sawtoothness).
    pub analyse_periods: usize,
}

/// One cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SchellengCell {
    /// Played note f_0, Hz.
    pub f0_hz: f64,
    /// Bow position β.
    pub beta: f64,
    /// Bow force F_b, N.
    pub force_n: f64,
}

/// The result of one steady run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SchellengOutcome {
    /// Class of the analysed window (§6.2).
    pub class: MotionClass,
    /// Sawtoothness of the bridge force over the analysed window (§6.5), at the measured
    /// pitch for Helmholtz motion, else at f_0; `None` for decaying motion.
    pub sawtoothness: Option<f64>,
    /// Measured pitch relative to f_0, cents (§6.6), from the onsets in the window.
    pub pitch_cents: Option<f64>,
}

/// A Schelleng study: configuration and prototype.
#[derive(Debug, Clone)]
pub struct SchellengStudy {
    config: SchellengConfig,
    prototype: Instrument,
}

impl SchellengStudy {
    /// Check the configuration and build the prototype (open string, β = 0.1).
    ///
    /// - Allocates: the instrument.
    pub fn new(config: SchellengConfig) -> Result<Self, SweepError> {
        if !(config.bow_speed_mps > 0.0 && config.bow_speed_mps.is_finite()) {
            return Err(SweepError::BadParameter(format!(
                "bow speed {} m/s: need > 0",
                crate::util::shown::num(config.bow_speed_mps)
            )));
        }
        if config.analyse_periods < crate::analysis::motion::ANALYSIS_PERIODS {
            return Err(SweepError::BadParameter(format!(
                "analyse at least {} periods (the sawtoothness window)",
                crate::analysis::motion::ANALYSIS_PERIODS
            )));
        }
        let open = config.instrument.string.open_freq_hz;
        let prototype = config.instrument.build(open, 0.1)?;
        Ok(Self { config, prototype })
    }

    /// The configuration.
    pub fn config(&self) -> &SchellengConfig {
        &self.config
    }

    /// The cells of a notes × β × force grid in their fixed order (f_0, then β, then force).
    pub fn grid(notes_hz: &[f64], betas: &[f64], forces: &[f64]) -> Vec<SchellengCell> {
        let mut cells = Vec::with_capacity(notes_hz.len() * betas.len() * forces.len());
        for &f0_hz in notes_hz {
            for &beta in betas {
                for &force_n in forces {
                    cells.push(SchellengCell {
                        f0_hz,
                        beta,
                        force_n,
                    });
                }
            }
        }
        cells
    }

    /// Check that every note and β of a grid can be played (f_0 ≥ the open string, β above
    /// the smallest the delay lines allow and, with torsion, a high enough internal rate,
    /// [`StudyInstrument::check_torsion_rate`]).
    pub fn check(&self, notes_hz: &[f64], betas: &[f64]) -> Result<(), SweepError> {
        for &f0 in notes_hz {
            for &b in betas {
                let mut inst = self.prototype.clone();
                if f0 < self.config.instrument.string.open_freq_hz * 0.9999 {
                    return Err(SweepError::BadParameter(format!(
                        "note {} Hz is below the open {} string ({} Hz)",
                        crate::util::shown::num(f0),
                        self.config.instrument.string.name,
                        self.config.instrument.string.open_freq_hz
                    )));
                }
                if !(b > 0.0 && b < 0.5) {
                    return Err(SweepError::BadParameter(format!(
                        "beta {}: need 0 < beta < 0.5",
                        crate::util::shown::num(b)
                    )));
                }
                self.config.instrument.check_torsion_rate(f0, b)?;
                set_note(&mut inst, f0, b)?;
            }
        }
        Ok(())
    }

    /// Run one cell. Deterministic: depends on the configuration and `cell` only.
    pub fn run_cell(&self, cell: &SchellengCell) -> SchellengOutcome {
        let mut inst = self.prototype.clone();
        let decayed = SchellengOutcome {
            class: MotionClass::Decaying,
            sawtoothness: None,
            pitch_cents: None,
        };
        if set_note(&mut inst, cell.f0_hz, cell.beta).is_err() {
            return decayed;
        }
        let fs = inst.sample_rate_hz();
        let p = fs / cell.f0_hz;
        let c = &self.config;
        let vb = c.bow_speed_mps;
        let beta = inst.strings()[0].beta();
        let mut bows = [BowState::default(); MAX_STRINGS];
        bows[0] = BowState {
            speed_mps: vb,
            force_n: cell.force_n.max(0.0),
        };
        let mut contacts = [ContactSolution::default(); MAX_STRINGS];
        self.prime(&mut inst, cell, &bows, &mut contacts);
        let run = ((c.discard_periods + c.analyse_periods) as f64 * p).round() as usize;
        let Some(rec) = record(&mut inst, &bows, &mut contacts, run) else {
            return SchellengOutcome {
                class: MotionClass::Raucous,
                sawtoothness: None,
                pitch_cents: None,
            };
        };
        let onsets = reversing_slip_onsets(&rec.stuck, &rec.velocity, &vec![vb; run]);
        let start = run.saturating_sub((c.analyse_periods as f64 * p).round() as usize);
        let mut class = classify_window(&onsets, start, run, p);
        let jump = helmholtz_jump_n(inst.strings()[0].z0(), vb, beta);
        if is_force_decayed(&rec.force_br[start..], jump) {
            class = MotionClass::Decaying;
        }
        if class == MotionClass::Decaying {
            return decayed;
        }
        let inside: Vec<usize> = onsets.iter().copied().filter(|&t| t >= start).collect();
        let measured = mean_period_samples(&inside);
        let pitch_cents = measured.map(|m| cents(fs / m, cell.f0_hz));
        let f_saw = match (class, measured) {
            (MotionClass::Helmholtz, Some(m)) => fs / m,
            _ => cell.f0_hz,
        };
        SchellengOutcome {
            class,
            sawtoothness: sawtoothness(&rec.force_br, fs, f_saw),
            pitch_cents,
        }
    }

    /// Steps 1 and 2 of the module doc: ideal Helmholtz motion, the prescribed rectangle
    /// for [`SchellengConfig::prime_periods`], then the static deflection of the missing
    /// mean friction force over [`DEFLECT_PERIODS`].
    fn prime(
        &self,
        inst: &mut Instrument,
        cell: &SchellengCell,
        bows: &[BowState; MAX_STRINGS],
        contacts: &mut [ContactSolution; MAX_STRINGS],
    ) {
        let fs = inst.sample_rate_hz();
        let p = fs / cell.f0_hz;
        let c = &self.config;
        let vb = c.bow_speed_mps;
        let beta = inst.strings()[0].beta();
        let force = bows[0].force_n;
        let prime = (c.prime_periods as f64 * p).round() as usize;
        let slip_speed = -vb * (1.0 - beta) / beta;
        let rectangle = |i: usize| {
            if (i as f64 / p).fract() < 1.0 - beta {
                vb
            } else {
                slip_speed
            }
        };
        inst.strings_mut()[0].set_helmholtz_state(vb);
        // Mean bow force over the slip phases of the last primed period.
        let (mut slip_force, mut slip_samples) = (0.0, 0usize);
        let last_period = prime.saturating_sub(p.round() as usize);
        for i in 0..prime {
            let v = rectangle(i);
            inst.tick_primed(bows, 0, v, contacts);
            if i >= last_period && v < 0.0 {
                slip_force += contacts[0].force_n;
                slip_samples += 1;
            }
            if (i + 1).is_multiple_of(HOUSEKEEPING_INTERVAL) {
                inst.housekeeping();
            }
        }
        // Step 2: the bow-point displacement that adds the missing mean force, as a
        // raised-cosine velocity pulse on top of the rectangle (its integral is `dy`).
        let target = force * self.slip_curve().mu(vb / beta);
        let missing = if slip_samples > 0 {
            target - slip_force / slip_samples as f64
        } else {
            0.0
        };
        let length = inst.strings()[0].params().stopped_length_m(cell.f0_hz);
        let dy = missing
            * static_deflection_m(
                inst.strings()[0].params().tension_n,
                length,
                beta,
                &c.instrument.body_modes,
            );
        let deflect = (DEFLECT_PERIODS as f64 * p).round() as usize;
        for j in 0..deflect {
            let x = (j as f64 + 0.5) / deflect as f64;
            let pulse = dy * fs / deflect as f64 * (1.0 - (2.0 * std::f64::consts::PI * x).cos());
            inst.tick_primed(bows, 0, rectangle(prime + j) + pulse, contacts);
            if (prime + j + 1).is_multiple_of(HOUSEKEEPING_INTERVAL) {
                inst.housekeeping();
            }
        }
    }

    /// The Δμ the overlays use (§7.4): the friction curve's Δμ at the Helmholtz slip speed
    /// v_b/β for [`FrictionKind::Curve`]; for the thermal models, which have no curve,
    /// FC-H's (their steady-sliding calibration targets the same data, §4.3).
    pub fn delta_mu(&self) -> DeltaMu {
        DeltaMu::Curve {
            curve: self.slip_curve(),
            slip: SlipSpeed::Relative,
        }
    }

    /// The friction curve of the overlays and of the primed slip force (§7.4): the study's
    /// own for [`FrictionKind::Curve`], FC-H for the thermal models.
    fn slip_curve(&self) -> FrictionCurve {
        match self.config.instrument.friction.kind {
            FrictionKind::Curve => self.config.instrument.friction.curve,
            _ => FrictionCurve::FC_H,
        }
    }

    /// The analytic limits at note `f0_hz` and position `beta` (§7): Eq. 4 (F_max), Eq. 5
    /// and Eq. 11 (F_min), torsion ignored (`[S1]` §4.1), for this study's body and bow speed.
    pub fn limits(&self, solver: &mut MinForceSolver, f0_hz: f64, beta: f64) -> Limits {
        let c = &self.config;
        let bowing = Bowing {
            bow_speed_mps: c.bow_speed_mps,
            beta,
            z0_kg_s: c.instrument.string.z0_kg_s(),
            delta_mu: self.delta_mu(),
            torsion: Torsion::Ignored,
        };
        let modes = &c.instrument.body_modes;
        let p = solver.point(&bowing, f0_hz, |f| admittance(modes, f));
        Limits {
            max_force_eq4_n: p.max_force_n,
            min_force_eq5_n: p.min_force_eq5_n,
            min_force_eq11_n: p.min_force_eq11_n,
        }
    }
}

/// What step 3 records of the bowed string, sample by sample.
struct Recording {
    /// The contact sticks.
    stuck: Vec<bool>,
    /// String velocity at the bow, m/s.
    velocity: Vec<f64>,
    /// Bridge force, N.
    force_br: Vec<f64>,
}

/// Step 3: `run` samples under the friction law (`None`: a numerical failure).
fn record(
    inst: &mut Instrument,
    bows: &[BowState; MAX_STRINGS],
    contacts: &mut [ContactSolution; MAX_STRINGS],
    run: usize,
) -> Option<Recording> {
    let vb = bows[0].speed_mps;
    let mut rec = Recording {
        stuck: Vec::with_capacity(run),
        velocity: Vec::with_capacity(run),
        force_br: Vec::with_capacity(run),
    };
    for i in 0..run {
        rec.force_br.push(inst.tick(bows, contacts));
        rec.stuck.push(contacts[0].stuck);
        rec.velocity.push(vb + contacts[0].dv_mps);
        if (i + 1).is_multiple_of(HOUSEKEEPING_INTERVAL) && !inst.housekeeping() {
            return None;
        }
    }
    Some(rec)
}

/// Bow-point displacement per newton of static bow force, m/N `[LIT]`: a string of tension
/// `tension_n` and length `length_m` with a rigid finger end, pulled aside at β; the
/// bridge side (stiffness P/(βL)) in series with the body's static compliance
/// Σ_k 1/(M_k ω_k²) (Eq. 12 at ω → 0, §2.1), in parallel with the finger side (P/((1−β)L)).
///
/// Step 2 of the Schelleng priming (module doc) uses it to give the string the static
/// deflection of the mean friction force: a bowed string in steady Helmholtz motion carries
/// the mean force F_b μ_d (§3.2) and is deflected by it, which a velocity-wave state does
/// not hold unless it is built. Without it, the friction law meets a string whose mean bow
/// force is that of the prescribed rectangle (measured: −0.11 N instead of 0.37 N on the
/// `wolf` body at 162.35 Hz, β = 0.083, F_b = 0.74 N, FC-H; −4.1 N instead of 2.1 N at
/// 178.07 Hz, β = 0.02, F_b = 6 N, FC-SW), and the first periods after the switch are a
/// bowing transient (first onset intervals 0.92 and 1.07 T_1 in the former cell; 0.998 and
/// 1.001 T_1 with the deflection).
pub fn static_deflection_m(tension_n: f64, length_m: f64, beta: f64, modes: &[Mode]) -> f64 {
    let body: f64 = modes
        .iter()
        .map(|m| 1.0 / (m.mass_kg * (2.0 * std::f64::consts::PI * m.freq_hz).powi(2)))
        .sum();
    let bridge = 1.0 / (beta * length_m / tension_n + body);
    let finger = tension_n / ((1.0 - beta) * length_m);
    1.0 / (bridge + finger)
}

/// The analytic bow-force limits at one (f_0, β) (§7.1–7.3), N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Schelleng's F_max, Eq. 4.
    pub max_force_eq4_n: f64,
    /// Woodhouse's F_min, Eq. 5.
    pub min_force_eq5_n: f64,
    /// Mansour's revised F_min, Eq. 11.
    pub min_force_eq11_n: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::body_preset;
    use crate::bow::FrictionConfig;
    use crate::string::presets::CELLO_C2;
    use crate::study::sweep::DEFAULT_SAMPLE_RATE_HZ;

    fn config(body: &str) -> SchellengConfig {
        SchellengConfig {
            instrument: StudyInstrument {
                string: CELLO_C2,
                body_modes: body_preset(body).unwrap().modes.to_vec(),
                friction: FrictionConfig::default(),
                stiffness: false,
                finger_stopped: true,
                torsion: false,
                sample_rate_hz: DEFAULT_SAMPLE_RATE_HZ,
            },
            bow_speed_mps: 0.05,
            prime_periods: DEFAULT_PRIME_PERIODS,
            discard_periods: DEFAULT_DISCARD_PERIODS,
            analyse_periods: DEFAULT_ANALYSE_PERIODS,
        }
    }

    /// Rigid bridge, 162.35 Hz, β = 0.1, F_b = 1 N (well inside Eq. 4): the motion settles
    /// to Helmholtz with sawtoothness 1 ± 0.03 and pitch within 2 cents (§6.5: a rigid
    /// bridge sees the exact sawtooth).
    #[test]
    fn rigid_bridge_helmholtz_is_a_sawtooth() {
        let s = SchellengStudy::new(config("rigid")).unwrap();
        let o = s.run_cell(&SchellengCell {
            f0_hz: 162.35,
            beta: 0.1,
            force_n: 1.0,
        });
        assert_eq!(o.class, MotionClass::Helmholtz, "{o:?}");
        let saw = o.sawtoothness.unwrap();
        assert!((saw - 1.0).abs() < 0.03, "{saw}");
        assert!(o.pitch_cents.unwrap().abs() < 2.0, "{o:?}");
    }

    /// The static deflection per newton: β(1−β)L/P on a rigid bridge (the two sides in
    /// parallel); a very heavy body is rigid, a very compliant one leaves the finger side
    /// alone, (1−β)L/P; the `wolf` body lies in between.
    #[test]
    fn static_deflection_limits() {
        let (p, l, b) = (125.6, 0.278, 0.1);
        let rigid = static_deflection_m(p, l, b, &[]);
        assert!(
            (rigid / (b * (1.0 - b) * l / p) - 1.0).abs() < 1e-12,
            "{rigid}"
        );
        let heavy = static_deflection_m(p, l, b, &[Mode::new(172.0, 40.0, 1e9)]);
        assert!((heavy / rigid - 1.0).abs() < 1e-9, "{heavy}");
        let soft = static_deflection_m(p, l, b, &[Mode::new(172.0, 40.0, 1e-12)]);
        assert!((soft / ((1.0 - b) * l / p) - 1.0).abs() < 1e-6, "{soft}");
        let wolf = static_deflection_m(p, l, b, body_preset("wolf").unwrap().modes);
        assert!(wolf > rigid && wolf < soft, "{wolf}");
    }

    /// Cells are deterministic and bad notes are rejected.
    #[test]
    fn deterministic_and_checked() {
        let s = SchellengStudy::new(config("wolf")).unwrap();
        let c = SchellengCell {
            f0_hz: 178.07,
            beta: 0.08,
            force_n: 2.0,
        };
        assert_eq!(s.run_cell(&c), s.run_cell(&c));
        assert!(s.check(&[60.0], &[0.1]).is_err());
        assert!(s.check(&[170.0], &[0.6]).is_err());
        assert!(s.check(&[170.0], &[0.016, 0.19]).is_ok());
    }
}
