//! `Engine`: the real-time engine from Python, block by block. Controls come as arrays of
//! one value per output sample; each block of at most `block` samples takes the values at
//! its last sample as its targets (as the offline renderer does) and the engine ramps to
//! them. Output: the bridge force (N) and, optionally, the probes per sample.

use crate::errors::bad;
use crate::options;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rosin::bow::{FrictionConfig, FrictionKind};
use rosin::controls::{BowControls, MAX_STRINGS};
use rosin::engine::{EngineConfig, Probe};

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Engine>()
}

/// The engine of the plugin and the renderer (`rosin::engine::Engine`).
#[pyclass(module = "rosin._rosin")]
pub struct Engine {
    engine: rosin::engine::Engine,
    block: usize,
    strings: usize,
}

fn controls_slice(a: &PyReadonlyArray1<'_, f64>, what: &str) -> PyResult<Vec<f64>> {
    Ok(a.as_slice()
        .map_err(|_| bad(format!("{what}: a contiguous float64 array")))?
        .to_vec())
}

#[pymethods]
impl Engine {
    /// An engine: `strings` set, `body` (preset name or `(freq_hz, q, mass_kg)` modes),
    /// friction law and curve, output `sample_rate` (Hz), switches, the controls'
    /// smoothing (ms; 0 as the renderer, 5 as the plugin) and the longest block.
    #[new]
    #[pyo3(signature = (*, strings="cello", body=None, friction="friction-curve",
        friction_curve="fc-h", sample_rate=48000.0, stiffness=true, finger_stopped=false,
        torsion=false, smoothing_ms=0.0, block=32))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        strings: &str,
        body: Option<&Bound<'_, PyAny>>,
        friction: &str,
        friction_curve: &str,
        sample_rate: f64,
        stiffness: bool,
        finger_stopped: bool,
        torsion: bool,
        smoothing_ms: f64,
        block: usize,
    ) -> PyResult<Self> {
        let set = options::set(strings)?;
        let (_, modes) = match body {
            Some(b) => options::body(b)?,
            None => options::body(&pyo3::types::PyString::new(py, "rigid").into_any())?,
        };
        let kind: FrictionKind = options::friction_kind(friction)?;
        let curve = options::friction_curve(friction_curve)?;
        let (lo, hi) = rosin::score::SAMPLE_RATE_RANGE_HZ;
        if !(sample_rate >= lo && sample_rate <= hi) {
            return Err(bad(format!("sample_rate: must be within {lo}..={hi} Hz")));
        }
        if !(0.0..=1000.0).contains(&smoothing_ms) {
            return Err(bad("smoothing_ms: must be within 0..=1000"));
        }
        if !(1..=8192).contains(&block) {
            return Err(bad("block: must be 1..=8192 samples"));
        }
        let config = EngineConfig {
            string_set: set,
            body_modes: modes,
            friction: FrictionConfig {
                kind,
                curve,
                ..FrictionConfig::default()
            },
            stiffness,
            finger_stopped,
            torsion,
            smoothing_ms,
            max_block: block,
            ..EngineConfig::new(sample_rate)
        };
        let engine = py.detach(|| rosin::engine::Engine::new(&config));
        Ok(Self {
            engine,
            block,
            strings: set.strings.len(),
        })
    }

    /// Output sample rate, Hz.
    #[getter]
    fn sample_rate_hz(&self) -> f64 {
        self.engine.config().output_rate_hz
    }

    /// Internal (simulation) rate, Hz.
    #[getter]
    fn internal_rate_hz(&self) -> f64 {
        self.engine.internal_rate_hz()
    }

    /// Decimation latency of the output, samples.
    #[getter]
    fn latency_samples(&self) -> usize {
        self.engine.latency_samples()
    }

    /// Non-finite resets so far (0 for a healthy run).
    #[getter]
    fn reset_events(&self) -> u64 {
        self.engine.reset_events()
    }

    /// Strings at rest, bow lifted.
    fn reset(&mut self) {
        self.engine.reset();
    }

    /// Process `len(bow_force_n)` output samples with string `string` bowed by the given
    /// per-sample controls (equal lengths; `pitch_hz` 0 = open) and every other string
    /// lifted. Returns a dict: `bridge_force_n` and, with `probes`, the probe columns.
    #[pyo3(signature = (bow_force_n, bow_speed_mps, beta, pitch_hz, *, string=0, probes=true))]
    #[allow(clippy::too_many_arguments)]
    fn process<'py>(
        &mut self,
        py: Python<'py>,
        bow_force_n: PyReadonlyArray1<'py, f64>,
        bow_speed_mps: PyReadonlyArray1<'py, f64>,
        beta: PyReadonlyArray1<'py, f64>,
        pitch_hz: PyReadonlyArray1<'py, f64>,
        string: usize,
        probes: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let force = controls_slice(&bow_force_n, "bow_force_n")?;
        let speed = controls_slice(&bow_speed_mps, "bow_speed_mps")?;
        let beta = controls_slice(&beta, "beta")?;
        let pitch = controls_slice(&pitch_hz, "pitch_hz")?;
        let n = force.len();
        if speed.len() != n || beta.len() != n || pitch.len() != n {
            return Err(bad("the controls must have one value per sample each"));
        }
        if string >= self.strings.min(MAX_STRINGS) {
            return Err(bad(format!(
                "string {string}: this set has strings 0..{}",
                self.strings
            )));
        }
        check_controls(&force, &speed, &beta, &pitch)?;
        let block = self.block;
        let engine = &mut self.engine;
        let (out, probe_rows) = py.detach(|| {
            let mut out = vec![0.0f64; n];
            let mut rows = vec![Probe::default(); if probes { n } else { 0 }];
            let mut pos = 0;
            while pos < n {
                let end = (pos + block).min(n);
                let last = end - 1;
                let mut c = BowControls::default();
                for s in c.strings.iter_mut() {
                    s.beta = beta[last];
                }
                let s = &mut c.strings[string];
                s.bow_force_n = force[last];
                s.bow_speed_mps = speed[last];
                s.pitch_hz = pitch[last];
                if probes {
                    engine.process_force_with_probes(&c, &mut out[pos..end], &mut rows[pos..end]);
                } else {
                    engine.process_force(&c, &mut out[pos..end]);
                }
                pos = end;
            }
            (out, rows)
        });
        let d = PyDict::new(py);
        d.set_item("bridge_force_n", PyArray1::from_vec(py, out))?;
        if probes {
            set_probe_columns(py, &d, &probe_rows)?;
        }
        Ok(d)
    }
}

/// Every per-sample control in range (finite; force ≥ 0, |speed| ≤ 10 m/s, 0 < β < ½,
/// 0 ≤ pitch ≤ 20 kHz), or the error naming the first sample that is not.
fn check_controls(force: &[f64], speed: &[f64], beta: &[f64], pitch: &[f64]) -> PyResult<()> {
    for (name, v, ok) in [
        ("bow_force_n", force, (|x: f64| x >= 0.0) as fn(f64) -> bool),
        ("bow_speed_mps", speed, |x: f64| x.abs() <= 10.0),
        ("beta", beta, |x: f64| x > 0.0 && x < 0.5),
        ("pitch_hz", pitch, |x: f64| (0.0..=20_000.0).contains(&x)),
    ] {
        if let Some(i) = v.iter().position(|&x| !(x.is_finite() && ok(x))) {
            return Err(bad(format!("{name}[{i}] = {}: out of range", v[i])));
        }
    }
    Ok(())
}

/// The probe columns of `rows` into `d` (the temperature NaN where no thermal model runs).
fn set_probe_columns(py: Python<'_>, d: &Bound<'_, PyDict>, rows: &[Probe]) -> PyResult<()> {
    let col = |f: fn(&Probe) -> f64| PyArray1::from_vec(py, rows.iter().map(f).collect());
    d.set_item(
        "string_velocity_at_bow_mps",
        col(|p| p.bow_point_velocity_mps),
    )?;
    d.set_item("friction_force_n", col(|p| p.friction_force_n))?;
    d.set_item(
        "stuck",
        PyArray1::from_vec(py, rows.iter().map(|p| p.stuck).collect()),
    )?;
    d.set_item(
        "temperature_k",
        col(|p| p.temperature_k.unwrap_or(f64::NAN)),
    )?;
    Ok(())
}
