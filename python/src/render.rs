//! `render_score` and `render_midi`: the offline renderer (`rosin render`) into numpy
//! arrays, the same audio the CLI writes to its WAV, sample for sample.

use crate::errors::{bad, from_score, score_error};
use crate::options;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use rosin::output::{Convolver, ImpulseResponse, OutputMode};
use rosin::performer::Event;
use rosin::render::{PerformanceSetup, Probes, RenderedPerformance};
use rosin::score::{Score, ScoreKind, parse_score};
use std::path::{Path, PathBuf};

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(render_score, m)?)?;
    m.add_function(wrap_pyfunction!(render_midi, m)?)?;
    m.add_function(wrap_pyfunction!(dict_to_toml, m)?)?;
    Ok(())
}

/// The largest score or MIDI file read, bytes (as `rosin render`).
const MAX_INPUT_BYTES: u64 = 16 << 20;

/// A Python value as TOML (dicts, lists, str, int, float, bool).
fn to_toml(v: &Bound<'_, PyAny>, at: &str) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| bad(format!("score dict{at}: keys must be strings")))?;
            let here = format!("{at}.{k}");
            t.insert(k, to_toml(&x, &here)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.try_iter()?.collect::<PyResult<_>>()?;
        let arr = items
            .iter()
            .enumerate()
            .map(|(i, x)| to_toml(x, &format!("{at}[{i}]")))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(arr));
    }
    // numpy scalars and the like: as float if they convert.
    if let Ok(x) = v.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    Err(bad(format!(
        "score dict{at}: {} cannot be written as TOML",
        v.get_type().name()?
    )))
}

/// A score given as a dict, as TOML text (what `render` parses; errors name its lines).
#[pyfunction]
fn dict_to_toml(score: &Bound<'_, PyDict>) -> PyResult<String> {
    let toml::Value::Table(t) = to_toml(score.as_any(), "")? else {
        unreachable!("a dict is a table")
    };
    toml::to_string(&t).map_err(|e| bad(format!("score dict: {e}")))
}

/// Read a file of at most [`MAX_INPUT_BYTES`], as the CLI (an over-long file is a
/// `ScoreError` naming it).
fn read_bounded(py: Python<'_>, path: &Path, what: &str) -> PyResult<Vec<u8>> {
    let meta = std::fs::metadata(path).map_err(|e| {
        pyo3::exceptions::PyFileNotFoundError::new_err(format!(
            "cannot read the {what} `{}`: {e}",
            path.display()
        ))
    })?;
    if meta.len() > MAX_INPUT_BYTES {
        return Err(score_error(
            py,
            format!(
                "{}: the {what} is larger than {} MiB: not a {what} rosin can render",
                path.display(),
                MAX_INPUT_BYTES >> 20
            ),
            Some(path.display().to_string()),
            None,
            None,
        ));
    }
    std::fs::read(path).map_err(|e| {
        pyo3::exceptions::PyOSError::new_err(format!(
            "cannot read the {what} `{}`: {e}",
            path.display()
        ))
    })
}

/// Parse score text shown as `path` in messages, as `rosin render` does.
fn parse(py: Python<'_>, text: &[u8], path: &Path) -> PyResult<Score> {
    let text = std::str::from_utf8(text).map_err(|e| {
        let line = text[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1;
        let err = rosin::score::ScoreError {
            path: path.to_path_buf(),
            line: Some(line),
            key: None,
            message: "the score is not valid UTF-8 text".into(),
        };
        from_score(py, &err)
    })?;
    parse_score(text, path).map_err(|e| from_score(py, &e))
}

pub fn probes_dict<'py>(py: Python<'py>, p: Probes, rate: f64) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = p.bridge_force_n.len();
    d.set_item(
        "time_s",
        PyArray1::from_vec(py, (0..n).map(|i| i as f64 / rate).collect()),
    )?;
    d.set_item("bridge_force_n", PyArray1::from_vec(py, p.bridge_force_n))?;
    d.set_item(
        "string_velocity_at_bow_mps",
        PyArray1::from_vec(py, p.bow_point_velocity_mps),
    )?;
    d.set_item(
        "friction_force_n",
        PyArray1::from_vec(py, p.friction_force_n),
    )?;
    d.set_item("stuck", PyArray1::from_vec(py, p.stuck))?;
    // NaN where no thermal model runs: what pandas reads from the CLI's empty field.
    let temperature_k = p
        .temperature_k
        .iter()
        .map(|t| t.unwrap_or(f64::NAN))
        .collect();
    d.set_item("temperature_k", PyArray1::from_vec(py, temperature_k))?;
    Ok(d)
}

/// A performed render as a result dict: stereo audio `(n, 2)`, probes, rate, latency.
fn performance_result<'py>(
    py: Python<'py>,
    r: RenderedPerformance,
) -> PyResult<Bound<'py, PyDict>> {
    let rate = r.sample_rate_hz;
    let frames: Vec<Vec<f32>> = r
        .left
        .iter()
        .zip(&r.right)
        .map(|(&l, &r)| vec![l, r])
        .collect();
    let audio = if frames.is_empty() {
        PyArray2::zeros(py, [0, 2], false)
    } else {
        PyArray2::from_vec2(py, &frames).map_err(|e| bad(e.to_string()))?
    };
    let d = PyDict::new(py);
    d.set_item("audio", audio)?;
    d.set_item("sample_rate_hz", rate)?;
    d.set_item("latency_samples", r.latency_samples)?;
    d.set_item("kind", "performed")?;
    match r.probes {
        Some(p) => d.set_item("probes", probes_dict(py, p, rate)?)?,
        None => d.set_item("probes", py.None())?,
    }
    Ok(d)
}

/// Play `events` for `duration_s` on the Player of `setup` (with its impulse response),
/// faded out at the end as `rosin render` does.
fn play(
    py: Python<'_>,
    setup: &PerformanceSetup,
    events: &[(f64, Event)],
    duration_s: f64,
    probes: bool,
) -> RenderedPerformance {
    py.detach(|| {
        let mut player = rosin::player::Player::new(&setup.player_config());
        if let Some(ir) = &setup.output.impulse_response {
            let mut ir = ir.clone();
            ir.normalize_loudness();
            let convolver = Convolver::new(&ir, rosin::render::PERFORMANCE_BLOCK);
            drop(player.set_impulse_response(Some(convolver)));
        }
        let mut r = rosin::render::render_performance(
            &mut player,
            events,
            setup.sample_rate_hz,
            duration_s,
            probes,
        );
        r.fade_out_end();
        r
    })
}

/// Render a score: `source` is TOML text shown as `path` in error messages, or, when
/// `text` is None, read from the file `path`. A research score gives mono audio (the
/// bridge force, DC blocked, as the CLI's WAV) and the probes; a performed score stereo
/// audio through the Player.
#[pyfunction]
#[pyo3(signature = (path, text=None, probes=true))]
fn render_score<'py>(
    py: Python<'py>,
    path: PathBuf,
    text: Option<String>,
    probes: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let bytes = match text {
        Some(t) => t.into_bytes(),
        None => read_bounded(py, &path, "score")?,
    };
    let score = parse(py, &bytes, &path)?;
    if score.kind == ScoreKind::Performed {
        let events = rosin::score::performance_events(&score);
        let setup = PerformanceSetup::from_score(&score);
        let r = play(py, &setup, &events, score.render_duration_s(), probes);
        return performance_result(py, r);
    }
    let r = py.detach(|| rosin::render::render(&score));
    let rate = r.sample_rate_hz;
    let d = PyDict::new(py);
    d.set_item("audio", PyArray1::from_vec(py, r.audio))?;
    d.set_item("sample_rate_hz", rate)?;
    d.set_item("latency_samples", r.latency_samples)?;
    d.set_item("reset_events", r.reset_events)?;
    d.set_item("kind", "research")?;
    if probes {
        d.set_item("probes", probes_dict(py, r.probes, rate)?)?;
    } else {
        d.set_item("probes", py.None())?;
    }
    Ok(d)
}

/// Render a MIDI file through the Player, as `rosin render FILE.mid` with its flags.
#[pyfunction]
#[pyo3(signature = (path, *, strings="cello", body=None, friction="friction-curve",
    output_mode=None, sample_rate=48000.0, tail_s=2.0, impulse_response=None, probes=false))]
#[allow(clippy::too_many_arguments)]
fn render_midi<'py>(
    py: Python<'py>,
    path: PathBuf,
    strings: &str,
    body: Option<&Bound<'py, PyAny>>,
    friction: &str,
    output_mode: Option<&str>,
    sample_rate: f64,
    tail_s: f64,
    impulse_response: Option<PathBuf>,
    probes: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let musician = options::Musician::parse(py, strings, body, friction)?;
    let mode = output_mode_of(output_mode)?;
    check_rate_and_tail(sample_rate, tail_s)?;
    let impulse_response = match &impulse_response {
        Some(p) => Some(ImpulseResponse::from_wav(p, sample_rate).map_err(|e| {
            score_error(
                py,
                format!("{}: {e}", p.display()),
                Some(p.display().to_string()),
                None,
                None,
            )
        })?),
        None => None,
    };
    let (midi, duration_s) = read_midi(py, &path, tail_s)?;
    let setup = musician.setup(sample_rate, mode, impulse_response);
    let r = play(py, &setup, &midi.events, duration_s, probes);
    performance_result(py, r)
}

/// The output mode `name` (radiated by default).
fn output_mode_of(name: Option<&str>) -> PyResult<OutputMode> {
    Ok(match name {
        None => OutputMode::Radiated,
        Some(name) => OutputMode::by_name(name).ok_or_else(|| {
            let names: Vec<&str> = OutputMode::ALL.iter().map(|m| m.name()).collect();
            bad(format!(
                "output_mode `{}`: unknown; valid: {}",
                rosin::util::shown::text(name),
                names.join(", ")
            ))
        })?,
    })
}

/// The score's limits of the sample rate and the tail.
fn check_rate_and_tail(sample_rate: f64, tail_s: f64) -> PyResult<()> {
    let (lo, hi) = rosin::score::SAMPLE_RATE_RANGE_HZ;
    if !(sample_rate >= lo && sample_rate <= hi && sample_rate.fract() == 0.0) {
        return Err(bad(format!(
            "sample_rate: must be a whole number of Hz in {lo}..={hi}, got {}",
            rosin::util::shown::num(sample_rate)
        )));
    }
    let max_tail = rosin::score::MAX_TAIL_S;
    if !(tail_s.is_finite() && (0.0..=max_tail).contains(&tail_s)) {
        return Err(bad(format!("tail_s: must be 0..={max_tail} s")));
    }
    Ok(())
}

/// The MIDI file `path` read and checked, and the render's length with `tail_s`.
fn read_midi(
    py: Python<'_>,
    path: &std::path::Path,
    tail_s: f64,
) -> PyResult<(rosin::midi_file::MidiPerformance, f64)> {
    let bytes = read_bounded(py, path, "MIDI file")?;
    let midi = rosin::midi_file::read_smf(&bytes, path).map_err(|e| {
        score_error(
            py,
            e.to_string(),
            Some(path.display().to_string()),
            None,
            None,
        )
    })?;
    let duration_s = midi.end_s + tail_s;
    if !(duration_s > 0.0 && duration_s <= rosin::score::MAX_DURATION_S) {
        return Err(score_error(
            py,
            format!(
                "{}: the file lasts {:.3} s (+ {} s tail): a render must be above 0 s and at most {} s",
                path.display(),
                midi.end_s,
                rosin::util::shown::num(tail_s),
                rosin::score::MAX_DURATION_S
            ),
            Some(path.display().to_string()),
            None,
            None,
        ));
    }
    Ok((midi, duration_s))
}
