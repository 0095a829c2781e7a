//! Guettler diagrams: transients from rest over bow acceleration × bow force at fixed β
//! (docs/physics.md §5.5, §6.2, §6.3; `[S0]` §9.6.3).
//!
//! A cell is one transient from rest on a fresh clone of the study's prototype instrument,
//! run at the internal rate. Slip onsets come from the contact's stick state (§6.1), counting
//! only slips that move the string against the bow ([`SlipDetector`]). The
//! run stops early once the class is settled: [`GuettlerConfig::settle_periods`]
//! consecutive Helmholtz periods make a success, and the transient length is the time from
//! the first slip to the start of that run. A run that does not settle is judged at the end
//! of the record by the §6.2 rule (Helmholtz from some onset to the end, at least
//! [`MIN_HELMHOLTZ_PERIODS`](crate::analysis::motion::MIN_HELMHOLTZ_PERIODS) periods), and
//! a failure is classified over its last [`ANALYSIS_PERIODS`] periods.

use super::sweep::{StudyInstrument, SweepError};
use crate::analysis::motion::{
    ANALYSIS_PERIODS, HelmholtzRun, MotionClass, SlipDetector, classify_window, helmholtz_jump_n,
    is_force_decayed, transient_length_periods,
};
use crate::bow::ContactSolution;
use crate::controls::MAX_STRINGS;
use crate::instrument::{BowState, Instrument};

/// Record length of a Guettler transient, s (`[S0]`: "after 0.25 s", §5.5).
pub const DEFAULT_DURATION_S: f64 = 0.25;

/// Consecutive Helmholtz periods that settle a cell as a success (early exit). The §9.5
/// T-SIM-4 prototype used the same criterion ("success = 10 consecutive Helmholtz
/// periods"); it is stricter than the end-of-record minimum of 5
/// ([`MIN_HELMHOLTZ_PERIODS`](crate::analysis::motion::MIN_HELMHOLTZ_PERIODS)).
pub const DEFAULT_SETTLE_PERIODS: usize = 10;

/// Samples between housekeeping calls (denormal flush and finiteness check).
const HOUSEKEEPING_INTERVAL: usize = 64;

/// The bowing gesture of a transient (§5.5). The cell's `x` is the acceleration, except for
/// [`Gesture::ForceOnset`], where it is the constant bow speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gesture {
    /// Guettler: v_b = a t, constant F_b [S0, Gu02].
    Guettler,
    /// Modified Guettler [EUPH 9.9.1]: v_b = v_0(1 − e^{−t/t_v}) with t_v = v_0/a, so the
    /// initial acceleration is the cell's a; constant F_b.
    ModifiedGuettler {
        /// Final bow speed v_0, m/s.
        final_speed_mps: f64,
    },
    /// String-crossing-like onset [EUPH 9.9.1]: constant v_b (the cell's x, m/s) and
    /// F_b = F_0(1 − e^{−t/t_f}).
    ForceOnset {
        /// Force rise time t_f, s.
        rise_time_s: f64,
    },
}

impl Gesture {
    /// Bow speed and force at time `t_s` for cell value `x` and force `force_n`.
    #[inline]
    pub fn bow_at(&self, x: f64, force_n: f64, t_s: f64) -> BowState {
        match *self {
            Self::Guettler => BowState {
                speed_mps: x * t_s,
                force_n,
            },
            Self::ModifiedGuettler {
                final_speed_mps: v0,
            } => {
                let tv = v0 / x;
                BowState {
                    speed_mps: v0 * (1.0 - (-t_s / tv).exp()),
                    force_n,
                }
            }
            Self::ForceOnset { rise_time_s } => BowState {
                speed_mps: x,
                force_n: force_n * (1.0 - (-t_s / rise_time_s).exp()),
            },
        }
    }

    /// Name of the cell's `x` column: `accel_mps2`, or `bow_speed_mps` for the force onset.
    pub fn x_column(&self) -> &'static str {
        match self {
            Self::ForceOnset { .. } => "bow_speed_mps",
            _ => "accel_mps2",
        }
    }

    /// Axis label of `x` with its unit.
    pub fn x_label(&self) -> &'static str {
        match self {
            Self::ForceOnset { .. } => "bow speed (m/s)",
            _ => "bow acceleration (m/s²)",
        }
    }
}

/// Everything fixed for a Guettler study.
#[derive(Debug, Clone, PartialEq)]
pub struct GuettlerConfig {
    /// The bowed instrument.
    pub instrument: StudyInstrument,
    /// Played note f_0, Hz (the open string for the datum case). T_1 = 1/f_0.
    pub pitch_hz: f64,
    /// Bow position β.
    pub beta: f64,
    /// Record length, s.
    pub duration_s: f64,
    /// The gesture.
    pub gesture: Gesture,
    /// Early exit after this many consecutive Helmholtz periods (0: always run the whole
    /// record).
    pub settle_periods: usize,
}

/// One cell of the diagram.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuettlerCell {
    /// Bow acceleration a, m/s² (bow speed v_b, m/s, for [`Gesture::ForceOnset`]).
    pub x: f64,
    /// Bow force F_b (final value for the force onset), N.
    pub force_n: f64,
}

/// The result of one transient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuettlerOutcome {
    /// Helmholtz (a successful transient) or the class of the failure's last periods.
    pub class: MotionClass,
    /// Transient length in periods, for a success only.
    pub transient_periods: Option<f64>,
    /// Time of the first slip, s.
    pub first_slip_s: Option<f64>,
    /// Simulated time (shorter than the record after an early exit), s.
    pub simulated_s: f64,
}

/// A Guettler study: the configuration and the prototype instrument every cell clones.
///
/// Two cells of the datum study (docs/physics.md §6.3): the same bow acceleration, a bow
/// force far below Schelleng's minimum and one well inside the playable window. Every
/// cell is independent, so a study runs them in any order, on any thread or machine.
///
/// ```
/// use rosin::study::guettler::{GuettlerConfig, GuettlerStudy};
/// use rosin::analysis::motion::MotionClass;
/// use rosin::bow::FrictionKind;
///
/// let config = GuettlerConfig { duration_s: 0.1, ..GuettlerConfig::datum(FrictionKind::Curve) };
/// let study = GuettlerStudy::new(config)?;
/// let cells = GuettlerStudy::grid(&[1.0], &[0.01, 1.0]);
/// let light = study.run_cell(&cells[0]);
/// let firm = study.run_cell(&cells[1]);
/// assert_ne!(light.class, MotionClass::Helmholtz);
/// assert!(firm.first_slip_s.is_some());
/// # Ok::<(), rosin::study::sweep::SweepError>(())
/// ```
#[derive(Debug, Clone)]
pub struct GuettlerStudy {
    config: GuettlerConfig,
    prototype: Instrument,
    period_samples: f64,
    total_samples: usize,
}

impl GuettlerStudy {
    /// Check the configuration and build the prototype.
    ///
    /// - Allocates: the instrument (thermal tables are built once here).
    pub fn new(config: GuettlerConfig) -> Result<Self, SweepError> {
        if !(config.duration_s > 0.0 && config.duration_s.is_finite()) {
            return Err(SweepError::BadParameter(format!(
                "duration {} s: need > 0",
                crate::util::shown::num(config.duration_s)
            )));
        }
        match config.gesture {
            Gesture::ModifiedGuettler { final_speed_mps }
                if final_speed_mps.is_nan() || final_speed_mps <= 0.0 =>
            {
                return Err(SweepError::BadParameter(
                    "modified Guettler: final bow speed must be > 0".into(),
                ));
            }
            Gesture::ForceOnset { rise_time_s } if rise_time_s.is_nan() || rise_time_s <= 0.0 => {
                return Err(SweepError::BadParameter(
                    "force onset: rise time must be > 0".into(),
                ));
            }
            _ => {}
        }
        let prototype = config.instrument.build(config.pitch_hz, config.beta)?;
        let fs = prototype.sample_rate_hz();
        Ok(Self {
            period_samples: fs / config.pitch_hz,
            total_samples: (config.duration_s * fs).round() as usize,
            config,
            prototype,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &GuettlerConfig {
        &self.config
    }

    /// The cells of an `xs` × `forces` grid in their fixed order: `x` outer, force inner.
    pub fn grid(xs: &[f64], forces: &[f64]) -> Vec<GuettlerCell> {
        xs.iter()
            .flat_map(|&x| {
                forces
                    .iter()
                    .map(move |&force_n| GuettlerCell { x, force_n })
            })
            .collect()
    }

    /// Run one transient. Deterministic: depends on the configuration and `cell` only.
    pub fn run_cell(&self, cell: &GuettlerCell) -> GuettlerOutcome {
        let finite = |v: f64| if v.is_finite() { v.max(0.0) } else { 0.0 };
        let (x, force) = (finite(cell.x), finite(cell.force_n));
        let mut inst = self.prototype.clone();
        let (onsets, tail) = match self.simulate(&mut inst, x, force) {
            Transient::Ended(outcome) => return outcome,
            Transient::Ran { onsets, tail } => (onsets, tail),
        };
        let dt = 1.0 / inst.sample_rate_hz();
        let p = self.period_samples;
        let n = self.total_samples;
        let first_slip_s = onsets.first().map(|&t| t as f64 * dt);
        let simulated_s = n as f64 * dt;
        if let Some(len) = transient_length_periods(&onsets, n, p) {
            return GuettlerOutcome {
                class: MotionClass::Helmholtz,
                transient_periods: Some(len),
                first_slip_s,
                simulated_s,
            };
        }
        let start = n.saturating_sub(tail.len());
        let mut class = classify_window(&onsets, start, n, p);
        let v_end = self.config.gesture.bow_at(x, force, simulated_s).speed_mps;
        let jump = helmholtz_jump_n(inst.strings()[0].z0(), v_end, self.config.beta);
        if class == MotionClass::Helmholtz {
            // Fewer than MIN_HELMHOLTZ_PERIODS Helmholtz periods at the very end cannot
            // happen with a window of ANALYSIS_PERIODS > MIN_HELMHOLTZ_PERIODS periods (a
            // compile-time check in `motion`); guard anyway: not a success.
            class = MotionClass::Raucous;
        }
        if class != MotionClass::Decaying && jump > 0.0 && is_force_decayed(&tail, jump) {
            class = MotionClass::Decaying;
        }
        GuettlerOutcome {
            class,
            transient_periods: None,
            first_slip_s,
            simulated_s,
        }
    }

    /// Bow the gesture for the study's duration: ended early when
    /// [`GuettlerConfig::settle_periods`] Helmholtz periods in a row are reached or the
    /// string fails numerically, else the slip onsets and the bridge force of the last
    /// [`ANALYSIS_PERIODS`] periods (a ring buffer, in ring order).
    fn simulate(&self, inst: &mut Instrument, x: f64, force: f64) -> Transient {
        let dt = 1.0 / inst.sample_rate_hz();
        let p = self.period_samples;
        let n = self.total_samples;
        let gesture = self.config.gesture;
        let mut bows = [BowState::default(); MAX_STRINGS];
        let mut contacts = [ContactSolution::default(); MAX_STRINGS];
        let mut onsets = Vec::new();
        let mut run = HelmholtzRun::new(p);
        let mut slips = SlipDetector::new();
        // The bridge force of the last ANALYSIS_PERIODS periods, for the decay criterion.
        let tail_len = ((ANALYSIS_PERIODS as f64 * p).round() as usize).min(n);
        let mut tail = vec![0.0; tail_len];
        let settle = self.config.settle_periods;
        let mut i = 0;
        while i < n {
            bows[0] = gesture.bow_at(x, force, i as f64 * dt);
            let f_br = inst.tick(&bows, &mut contacts);
            if tail_len > 0 {
                tail[i % tail_len] = f_br;
            }
            let v = bows[0].speed_mps + contacts[0].dv_mps;
            if let Some(t) = slips.push(i, contacts[0].stuck, v, bows[0].speed_mps) {
                onsets.push(t);
                if run.push(t) >= settle && settle > 0 {
                    return Transient::Ended(GuettlerOutcome {
                        class: MotionClass::Helmholtz,
                        transient_periods: run.transient_periods(),
                        first_slip_s: run.first_onset().map(|t| t as f64 * dt),
                        simulated_s: (i + 1) as f64 * dt,
                    });
                }
            }
            i += 1;
            if i % HOUSEKEEPING_INTERVAL == 0 && !inst.housekeeping() {
                // A numerical failure: report it as the worst class, never as a success.
                return Transient::Ended(GuettlerOutcome {
                    class: MotionClass::Raucous,
                    transient_periods: None,
                    first_slip_s: onsets.first().map(|&t| t as f64 * dt),
                    simulated_s: i as f64 * dt,
                });
            }
        }
        Transient::Ran { onsets, tail }
    }
}

/// How [`GuettlerStudy::simulate`] ended.
enum Transient {
    /// With the cell's outcome (settled into Helmholtz motion, or failed).
    Ended(GuettlerOutcome),
    /// At the end of the duration: the slip onsets and the last periods' bridge force.
    Ran { onsets: Vec<usize>, tail: Vec<f64> },
}

impl GuettlerConfig {
    /// The datum study of `[S0]` §B: D3 open, `cello` body, β = 0.0899, 0.25 s.
    pub fn datum(kind: crate::bow::FrictionKind) -> GuettlerConfig {
        use crate::string::presets::CELLO_D3;
        GuettlerConfig {
            instrument: StudyInstrument {
                string: CELLO_D3,
                body_modes: crate::body::body_preset("cello")
                    .expect("built-in body")
                    .modes
                    .to_vec(),
                friction: crate::bow::FrictionConfig {
                    kind,
                    ..crate::bow::FrictionConfig::default()
                },
                stiffness: true,
                finger_stopped: false,
                torsion: false,
                sample_rate_hz: crate::study::sweep::DEFAULT_SAMPLE_RATE_HZ,
            },
            pitch_hz: CELLO_D3.open_freq_hz,
            beta: 0.0899,
            duration_s: DEFAULT_DURATION_S,
            gesture: Gesture::Guettler,
            settle_periods: DEFAULT_SETTLE_PERIODS,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bow::FrictionKind;

    /// A cell is deterministic: the same outcome twice, and the same through the parallel
    /// runner as sequentially.
    #[test]
    fn deterministic() {
        use crate::study::sweep::{linspace, run_cells};
        let s = GuettlerStudy::new(GuettlerConfig {
            duration_s: 0.08,
            ..GuettlerConfig::datum(FrictionKind::ThermalEnhanced)
        })
        .unwrap();
        let cells = GuettlerStudy::grid(&linspace(1.0, 3.0, 3), &linspace(0.5, 1.5, 2));
        let seq: Vec<GuettlerOutcome> = cells.iter().map(|c| s.run_cell(c)).collect();
        let mut par = vec![None; cells.len()];
        run_cells(&cells, 2, |c| s.run_cell(c), |i, r| par[i] = Some(r)).unwrap();
        for (a, b) in seq.iter().zip(&par) {
            assert_eq!(Some(*a), *b);
        }
        assert_eq!(s.run_cell(&cells[0]), seq[0]);
    }

    /// Torsion needs an internal rate that gives the torsional bridge-side round trip
    /// `TORSION_ROUND_TRIP_SAMPLES` samples at the study's β (§5.4): the datum β = 0.0899
    /// runs at 96 kHz (11 samples), β = 0.02 is rejected there (2.5 samples) and accepted
    /// at 192 kHz (5.07); `default_rate_hz` picks those rates.
    #[test]
    fn torsion_rate_follows_beta() {
        let mut c = GuettlerConfig::datum(FrictionKind::Curve);
        c.instrument.torsion = true;
        c.instrument.sample_rate_hz = 96_000.0;
        assert!(GuettlerStudy::new(c.clone()).is_ok());
        c.beta = 0.02;
        assert!(matches!(
            GuettlerStudy::new(c.clone()).unwrap_err(),
            SweepError::BadParameter(_)
        ));
        c.instrument.sample_rate_hz = 192_000.0;
        assert!(GuettlerStudy::new(c.clone()).is_ok());
        let d3 = c.instrument.string;
        let rate = |beta| StudyInstrument::default_rate_hz(&d3, true, beta, d3.open_freq_hz);
        assert_eq!(rate(0.0899), 96_000.0);
        assert_eq!(rate(0.02), 192_000.0);
        assert_eq!(
            StudyInstrument::default_rate_hz(&d3, false, 0.001, 1e3),
            96_000.0
        );
    }

    /// Gestures (§5.5): the modified Guettler starts at slope a and tends to v_0; the force
    /// onset rises to F_0 with time constant t_f.
    #[test]
    fn gestures() {
        let g = Gesture::ModifiedGuettler {
            final_speed_mps: 0.2,
        };
        let (a, dt) = (2.0, 1e-6);
        assert!((g.bow_at(a, 1.0, dt).speed_mps / dt - a).abs() < 1e-4);
        assert!((g.bow_at(a, 1.0, 10.0).speed_mps - 0.2).abs() < 1e-12);
        let f = Gesture::ForceOnset { rise_time_s: 0.01 };
        let b = f.bow_at(0.1, 2.0, 0.01);
        assert!((b.force_n - 2.0 * (1.0 - (-1.0f64).exp())).abs() < 1e-12 && b.speed_mps == 0.1);
        assert_eq!(Gesture::Guettler.bow_at(a, 1.0, 0.5).speed_mps, 1.0);
    }
}
