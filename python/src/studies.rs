//! The Guettler, Schelleng and attack studies on explicit lists of cells (the Python half
//! builds the grids in the CLI's cell order and splits them for Dask): each function checks
//! its arguments as the CLI does, runs the cells in parallel without the GIL
//! ([`crate::runner`]) and returns a dict of columns.

use crate::errors::bad;
use crate::options::{self, study_instrument};
use crate::runner::run_interruptible;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rosin::study::attacks::{AttackCase, AttackConfig, AttackStudy, Transition};
use rosin::study::guettler::{Gesture, GuettlerCell, GuettlerConfig, GuettlerStudy};
use rosin::study::schelleng::{SchellengCell, SchellengConfig, SchellengStudy};
use rosin::study::sweep::{RangeSpec, SweepError, check_cells, parse_notes};

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(range_linear, m)?)?;
    m.add_function(wrap_pyfunction!(range_log, m)?)?;
    m.add_function(wrap_pyfunction!(notes, m)?)?;
    m.add_function(wrap_pyfunction!(fmt_num, m)?)?;
    m.add_function(wrap_pyfunction!(note_to_midi, m)?)?;
    m.add(
        "DEFAULT_ATTACK_KEYS",
        rosin::study::attacks::DEFAULT_KEYS.to_vec(),
    )?;
    m.add_function(wrap_pyfunction!(resolve_instrument, m)?)?;
    m.add_function(wrap_pyfunction!(guettler_cells, m)?)?;
    m.add_function(wrap_pyfunction!(schelleng_cells, m)?)?;
    m.add_function(wrap_pyfunction!(attacks_cells, m)?)?;
    Ok(())
}

/// The points `parse` reads in `spec`, as an array (a malformed spec: `RosinError`).
fn points<'py>(
    py: Python<'py>,
    spec: &str,
    parse: impl FnOnce(&str) -> Result<Vec<f64>, SweepError>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let v = parse(spec).map_err(|e| bad(e.to_string()))?;
    Ok(PyArray1::from_vec(py, v))
}

/// The points of a `FROM:TO:COUNT` range, linearly spaced (the CLI's `--accel`, `--force`).
#[pyfunction]
fn range_linear<'py>(py: Python<'py>, spec: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
    points(py, spec, |s| RangeSpec::parse(s).and_then(|r| r.linear()))
}

/// The points of a `FROM:TO:COUNT` range, log-spaced (the CLI's Schelleng `--beta`, `--force`).
#[pyfunction]
fn range_log<'py>(py: Python<'py>, spec: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
    points(py, spec, |s| RangeSpec::parse(s).and_then(|r| r.log()))
}

/// The notes of `START:STEP:COUNT` (STEP in Hz, or cents with a `c`), as `--notes`.
#[pyfunction]
fn notes<'py>(py: Python<'py>, spec: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
    points(py, spec, parse_notes)
}

/// `x` as the CLI writes a parameter (Rust's shortest round-trip form: `96000`, `0.000001`).
#[pyfunction]
fn fmt_num(x: f64) -> String {
    format!("{x}")
}

/// The MIDI key of a note name (`C2`, `F#3`; middle C = C4 = 60) or number string.
#[pyfunction]
fn note_to_midi(name: &str) -> PyResult<u8> {
    let s = name.trim();
    let key = match s.parse::<i64>() {
        Ok(k) => Some(k),
        Err(_) => rosin::score::note_name_to_midi(s).map(i64::from),
    };
    match key {
        Some(k) if (0..=127).contains(&k) => Ok(k as u8),
        Some(_) => Err(bad(format!(
            "note `{}`: outside MIDI 0..=127",
            rosin::util::shown::text(s)
        ))),
        None => Err(bad(format!(
            "note `{}`: neither a note name (C2, F#3) nor a MIDI number",
            rosin::util::shown::text(s)
        ))),
    }
}

/// The instrument options resolved for bow positions down to `lowest_beta` and notes up to
/// `highest_pitch_hz`: the parameters of the CLI's metadata sidecar (with the internal
/// `rate`), as a list of (name, value) strings.
#[pyfunction]
#[pyo3(signature = (instrument, lowest_beta, highest_pitch_hz=None))]
fn resolve_instrument(
    instrument: &Bound<'_, PyDict>,
    lowest_beta: f64,
    highest_pitch_hz: Option<f64>,
) -> PyResult<Vec<(String, String)>> {
    Ok(study_instrument(instrument, lowest_beta, highest_pitch_hz)?.1)
}

fn slice(a: &PyReadonlyArray1<'_, f64>, what: &str) -> PyResult<Vec<f64>> {
    Ok(a.as_slice()
        .map_err(|_| bad(format!("{what}: a contiguous float64 array")))?
        .to_vec())
}

fn require(cond: bool, msg: &str) -> PyResult<()> {
    if cond { Ok(()) } else { Err(bad(msg)) }
}

fn nan_or(x: Option<f64>) -> f64 {
    x.unwrap_or(f64::NAN)
}

/// Run the Guettler cells `(x[i], force[i])`: columns `class` (list of names),
/// `transient_periods`, `first_slip_s`, `simulated_s` (NaN where none).
#[pyfunction]
#[pyo3(signature = (instrument, x, force, *, beta, pitch_hz=None, duration_s=0.25,
    gesture="guettler", final_speed_mps=0.2, rise_time_s=0.02, settle_periods=10, threads=0))]
#[allow(clippy::too_many_arguments)]
fn guettler_cells<'py>(
    py: Python<'py>,
    instrument: &Bound<'py, PyDict>,
    x: PyReadonlyArray1<'py, f64>,
    force: PyReadonlyArray1<'py, f64>,
    beta: f64,
    pitch_hz: Option<f64>,
    duration_s: f64,
    gesture: &str,
    final_speed_mps: f64,
    rise_time_s: f64,
    settle_periods: usize,
    threads: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let (inst, _) = study_instrument(instrument, beta, pitch_hz)?;
    let gesture = guettler_gesture(gesture, final_speed_mps, rise_time_s)?;
    let (xs, fs) = (slice(&x, "x")?, slice(&force, "force")?);
    check_guettler(&xs, &fs, duration_s)?;
    let pitch_hz = pitch_hz.unwrap_or(inst.string.open_freq_hz);
    let study = GuettlerStudy::new(GuettlerConfig {
        instrument: inst,
        pitch_hz,
        beta,
        duration_s,
        gesture,
        settle_periods,
    })
    .map_err(|e| bad(e.to_string()))?;
    let cells: Vec<GuettlerCell> = xs
        .iter()
        .zip(&fs)
        .map(|(&x, &force_n)| GuettlerCell { x, force_n })
        .collect();
    let out = run_interruptible(py, &cells, threads, |c| study.run_cell(c))?;
    let d = PyDict::new(py);
    d.set_item(
        "class",
        out.iter().map(|o| o.class.name()).collect::<Vec<_>>(),
    )?;
    let col = |f: &dyn Fn(&rosin::study::guettler::GuettlerOutcome) -> f64| {
        PyArray1::from_vec(py, out.iter().map(f).collect())
    };
    d.set_item("transient_periods", col(&|o| nan_or(o.transient_periods)))?;
    d.set_item("first_slip_s", col(&|o| nan_or(o.first_slip_s)))?;
    d.set_item("simulated_s", col(&|o| o.simulated_s))?;
    Ok(d)
}

/// The gesture `name` with its parameters checked, as the CLI.
fn guettler_gesture(name: &str, final_speed_mps: f64, rise_time_s: f64) -> PyResult<Gesture> {
    let gesture = match name.to_ascii_lowercase().as_str() {
        "guettler" => Gesture::Guettler,
        "modified" => Gesture::ModifiedGuettler { final_speed_mps },
        "force-onset" => Gesture::ForceOnset { rise_time_s },
        other => {
            return Err(bad(format!(
                "gesture `{}`: unknown; valid: guettler, modified, force-onset",
                rosin::util::shown::text(other)
            )));
        }
    };
    require(
        final_speed_mps > 0.0 && final_speed_mps <= 5.0,
        "final_speed_mps: must be in (0, 5] m/s",
    )?;
    require(
        rise_time_s > 0.0 && rise_time_s <= 10.0,
        "rise_time_s: must be in (0, 10] s",
    )?;
    Ok(gesture)
}

/// The cells and record length of a Guettler study, checked as the CLI.
fn check_guettler(xs: &[f64], fs: &[f64], duration_s: f64) -> PyResult<()> {
    require(xs.len() == fs.len(), "x and force: one value per cell each")?;
    check_cells(&[xs.len()], "cells").map_err(|e| bad(e.to_string()))?;
    require(
        xs.iter().all(|&x| x > 0.0 && x.is_finite()),
        "accel: values must be > 0",
    )?;
    require(
        fs.iter().all(|&f| f >= 0.0 && f.is_finite()),
        "force: values must be >= 0",
    )?;
    require(
        duration_s > 0.0 && duration_s <= 10.0,
        "duration_s: must be in (0, 10] s",
    )
}

/// Most periods of each Schelleng phase (as the CLI).
const MAX_PERIODS: usize = 10_000;

/// Run the Schelleng cells `(f0_hz[i], beta[i], force[i])` at `rate` etc. of
/// `instrument` (resolve it over the whole grid first: [`resolve_instrument`]): columns
/// `class`, `sawtoothness`, `pitch_cents` (NaN where none).
#[pyfunction]
#[pyo3(signature = (instrument, f0_hz, beta, force, *, bow_speed_mps=0.05, prime_periods=10,
    discard_periods=20, analyse_periods=10, threads=0))]
#[allow(clippy::too_many_arguments)]
fn schelleng_cells<'py>(
    py: Python<'py>,
    instrument: &Bound<'py, PyDict>,
    f0_hz: PyReadonlyArray1<'py, f64>,
    beta: PyReadonlyArray1<'py, f64>,
    force: PyReadonlyArray1<'py, f64>,
    bow_speed_mps: f64,
    prime_periods: usize,
    discard_periods: usize,
    analyse_periods: usize,
    threads: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let (f0s, betas, forces) = (
        slice(&f0_hz, "f0_hz")?,
        slice(&beta, "beta")?,
        slice(&force, "force")?,
    );
    require(
        f0s.len() == betas.len() && betas.len() == forces.len(),
        "f0_hz, beta and force: one value per cell each",
    )?;
    check_cells(&[f0s.len()], "cells").map_err(|e| bad(e.to_string()))?;
    let lowest_beta = betas.iter().copied().fold(f64::INFINITY, f64::min);
    let highest = f0s.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let lowest_beta = if lowest_beta.is_finite() {
        lowest_beta
    } else {
        0.1
    };
    let (inst, _) = study_instrument(
        instrument,
        lowest_beta,
        highest.is_finite().then_some(highest),
    )?;
    check_schelleng_bowing(
        bow_speed_mps,
        &forces,
        [prime_periods, discard_periods, analyse_periods],
    )?;
    let study = SchellengStudy::new(SchellengConfig {
        instrument: inst,
        bow_speed_mps,
        prime_periods,
        discard_periods,
        analyse_periods,
    })
    .map_err(|e| bad(e.to_string()))?;
    study
        .check(&unique(&f0s), &unique(&betas))
        .map_err(|e| bad(e.to_string()))?;
    let cells: Vec<SchellengCell> = (0..f0s.len())
        .map(|i| SchellengCell {
            f0_hz: f0s[i],
            beta: betas[i],
            force_n: forces[i],
        })
        .collect();
    let out = run_interruptible(py, &cells, threads, |c| study.run_cell(c))?;
    let d = PyDict::new(py);
    d.set_item(
        "class",
        out.iter().map(|o| o.class.name()).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "sawtoothness",
        PyArray1::from_vec(py, out.iter().map(|o| nan_or(o.sawtoothness)).collect()),
    )?;
    d.set_item(
        "pitch_cents",
        PyArray1::from_vec(py, out.iter().map(|o| nan_or(o.pitch_cents)).collect()),
    )?;
    Ok(d)
}

/// The Schelleng study's bowing options: the bow speed in (0, 5] m/s, every force > 0, and
/// the prime, discard and analyse periods at most [`MAX_PERIODS`] each.
fn check_schelleng_bowing(bow_speed_mps: f64, forces: &[f64], periods: [usize; 3]) -> PyResult<()> {
    require(
        bow_speed_mps > 0.0 && bow_speed_mps <= 5.0,
        "bow_speed_mps: must be in (0, 5] m/s",
    )?;
    require(
        forces.iter().all(|&f| f > 0.0 && f.is_finite()),
        "force: values must be > 0",
    )?;
    for (name, n) in ["prime_periods", "discard_periods", "analyse_periods"]
        .into_iter()
        .zip(periods)
    {
        require(
            n <= MAX_PERIODS,
            &format!("{name}: at most {MAX_PERIODS} periods"),
        )?;
    }
    Ok(())
}

/// The distinct values of `v`, sorted.
fn unique(v: &[f64]) -> Vec<f64> {
    let mut u = v.to_vec();
    u.sort_by(f64::total_cmp);
    u.dedup();
    u
}

/// Play the attack cases `(transition[i], key[i], velocity[i] (1..=127), beta[i])` through
/// the player on `strings` and `body` at `rate`: columns `string` (name, empty on none), `freq_hz`,
/// `first_slip_ms`, `steady_ms` (NaN where none), `class`, `loudness_lkfs`, `peak_dbfs`.
#[pyfunction]
#[pyo3(signature = (transition, key, velocity, beta, *, rate=48000.0, strings="cello",
    body="cello", note_s=0.8, lead_s=0.6, friction="friction-curve", bow_hair="off",
    contact_memory="capped", threads=0))]
#[allow(clippy::too_many_arguments)]
fn attacks_cells<'py>(
    py: Python<'py>,
    transition: Vec<String>,
    key: Vec<i64>,
    velocity: Vec<i64>,
    beta: Vec<f64>,
    rate: f64,
    strings: &str,
    body: &str,
    note_s: f64,
    lead_s: f64,
    friction: &str,
    bow_hair: &str,
    contact_memory: &str,
    threads: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let n = transition.len();
    require(
        key.len() == n && velocity.len() == n && beta.len() == n,
        "transition, key, velocity and beta: one value per case each",
    )?;
    require(n <= 100_000, "at most 100 000 cases")?;
    let set = options::set(strings)?;
    let preset = rosin::body::body_preset(body).ok_or_else(|| {
        bad(format!(
            "body `{}`: unknown; valid: rigid, wolf, wolf-mild, cello",
            rosin::util::shown::text(body)
        ))
    })?;
    let cases = attack_cases(&transition, &key, &velocity, &beta)?;
    let kind = options::friction_kind(friction)?;
    let (hair, memory) = options::bow_options(bow_hair, contact_memory)?;
    let mut config = AttackConfig::new(rate);
    config.player.engine.friction.kind = kind;
    config.player.engine.friction.hair = hair;
    config.player.engine.friction.memory = memory;
    config.player.engine.string_set = set;
    config.player.engine.body_modes = preset.modes.to_vec();
    config.player.output.body_modes = preset.modes.to_vec();
    config.note_s = note_s;
    config.lead_s = lead_s;
    config.loudness_window_s = config.loudness_window_s.min(0.5 * note_s);
    config.check().map_err(|e| bad(e.to_string()))?;
    let study = py
        .detach(|| AttackStudy::new(config))
        .map_err(|e| bad(e.to_string()))?;
    let out = run_interruptible(py, &cases, threads, |c| study.run_case(c))?;
    attack_columns(py, &out, set)
}

/// The attack cases `(transition[i], key[i], velocity[i] (1..=127), beta[i])`, checked
/// one by one (the arrays have one length).
fn attack_cases(
    transition: &[String],
    key: &[i64],
    velocity: &[i64],
    beta: &[f64],
) -> PyResult<Vec<AttackCase>> {
    let n = transition.len();
    let mut cases = Vec::with_capacity(n);
    for i in 0..n {
        let t = Transition::by_name(transition[i].trim()).ok_or_else(|| {
            bad(format!(
                "transition `{}` unknown; valid: detached, legato, bow-change",
                rosin::util::shown::text(&transition[i])
            ))
        })?;
        require((0..=127).contains(&key[i]), "key: MIDI keys are 0..=127")?;
        require(
            (1..=127).contains(&velocity[i]),
            "velocity: MIDI velocities are 1..=127",
        )?;
        require(
            (0.02..=0.3).contains(&beta[i]),
            "beta: must be within 0.02..=0.3",
        )?;
        cases.push(AttackCase {
            key: key[i] as u8,
            velocity: velocity[i] as f64 / 127.0,
            beta: beta[i],
            transition: t,
        });
    }
    Ok(cases)
}

/// The columns of the attack outcomes `out` on the strings of `set`.
fn attack_columns<'py>(
    py: Python<'py>,
    out: &[rosin::study::attacks::AttackOutcome],
    set: &rosin::string::StringSet,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(
        "string",
        out.iter()
            .map(|o| o.string.map(|i| set.strings[i].name).unwrap_or_default())
            .collect::<Vec<_>>(),
    )?;
    let col = |f: &dyn Fn(&rosin::study::attacks::AttackOutcome) -> f64| {
        PyArray1::from_vec(py, out.iter().map(f).collect())
    };
    d.set_item("freq_hz", col(&|o| o.freq_hz))?;
    d.set_item("first_slip_ms", col(&|o| nan_or(o.first_slip_ms)))?;
    d.set_item("steady_ms", col(&|o| nan_or(o.steady_ms)))?;
    d.set_item(
        "class",
        out.iter().map(|o| o.class.name()).collect::<Vec<_>>(),
    )?;
    d.set_item("loudness_lkfs", col(&|o| o.loudness_lkfs))?;
    d.set_item("peak_dbfs", col(&|o| o.peak_dbfs))?;
    Ok(d)
}
