//! `Player`: the plugin's instrument (performer, engine, output stage) from Python, played
//! by events, block by block, as `rosin render` plays a MIDI file.

use crate::errors::bad;
use crate::options;
use numpy::PyArrayMethods;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use rosin::output::OutputMode;
use rosin::performer::Event;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Player>()
}

/// The Player of the plugin and of `rosin render FILE.mid`.
#[pyclass(module = "rosin._rosin")]
pub struct Player {
    player: rosin::player::Player,
    sample_rate_hz: f64,
}

/// One event tuple: `("note_on", sample, key, velocity 0..1)`, `("note_off", sample, key)`,
/// `("cc", sample, number, value 0..1)`, `("pitch_bend", sample, value -1..1)`,
/// `("pressure", sample, value 0..1)`; all on channel 0.
fn event(t: &Bound<'_, PyTuple>, samples: usize) -> PyResult<(usize, Event)> {
    let kind: String = t.get_item(0)?.extract()?;
    let sample: usize = t.get_item(1)?.extract()?;
    if sample >= samples {
        return Err(bad(format!(
            "event {t}: sample {sample} is not within this block of {samples} samples"
        )));
    }
    let num = |i: usize| -> PyResult<f64> { t.get_item(i)?.extract::<f64>() };
    let unit = |x: f64, lo: f64| {
        if x.is_finite() && (lo..=1.0).contains(&x) {
            Ok(x)
        } else {
            Err(bad(format!("event {t}: value {x} is outside {lo}..=1")))
        }
    };
    let key = |i: usize| -> PyResult<u8> {
        let k: i64 = t.get_item(i)?.extract()?;
        u8::try_from(k)
            .ok()
            .filter(|k| *k <= 127)
            .ok_or_else(|| bad(format!("event {t}: {k} is not a MIDI number 0..=127")))
    };
    let e = match kind.as_str() {
        "note_on" => Event::note_on(key(2)?, unit(num(3)?, 0.0)?),
        "note_off" => Event::NoteOff {
            channel: 0,
            key: key(2)?,
            note_id: None,
        },
        "cc" => Event::ControlChange {
            channel: 0,
            cc: key(2)?,
            value: unit(num(3)?, 0.0)?,
        },
        "pitch_bend" => Event::PitchBend {
            channel: 0,
            value: unit(num(2)?, -1.0)?,
        },
        "pressure" => Event::ChannelPressure {
            channel: 0,
            value: unit(num(2)?, 0.0)?,
        },
        other => {
            return Err(bad(format!(
                "event kind `{other}`: one of note_on, note_off, cc, pitch_bend, pressure"
            )));
        }
    };
    Ok((sample, e))
}

#[pymethods]
impl Player {
    /// A Player: `strings`, `body` (preset or modes), `friction`, output `sample_rate` (Hz)
    /// and `output_mode` (radiated, bridge-force, body-velocity), the musician defaults of
    /// the plugin for the rest (as `rosin render FILE.mid`). Building it calibrates the
    /// finger correction (about a second).
    #[new]
    #[pyo3(signature = (*, strings="cello", body=None, friction="friction-curve",
        sample_rate=48000.0, output_mode="radiated"))]
    fn new(
        py: Python<'_>,
        strings: &str,
        body: Option<&Bound<'_, PyAny>>,
        friction: &str,
        sample_rate: f64,
        output_mode: &str,
    ) -> PyResult<Self> {
        let musician = options::Musician::parse(py, strings, body, friction)?;
        let mode = OutputMode::by_name(output_mode).ok_or_else(|| {
            bad(format!(
                "output_mode `{}`: one of radiated, bridge-force, body-velocity",
                rosin::util::shown::text(output_mode)
            ))
        })?;
        let (lo, hi) = rosin::score::SAMPLE_RATE_RANGE_HZ;
        if !(sample_rate >= lo && sample_rate <= hi && sample_rate.fract() == 0.0) {
            return Err(bad(format!(
                "sample_rate: a whole number of Hz in {lo}..={hi}"
            )));
        }
        let setup = musician.setup(sample_rate, mode, None);
        let config = setup.player_config();
        let player = py.detach(|| rosin::player::Player::new(&config));
        Ok(Self {
            player,
            sample_rate_hz: sample_rate,
        })
    }

    /// Output sample rate, Hz.
    #[getter]
    fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// Play `samples` output samples with `events` (tuples, see the module; `sample` counts
    /// from the start of this call), in blocks of 512 as `rosin render` plays a MIDI file.
    /// Returns a dict: `audio` (float32, `(samples, 2)`) and, with `probes`, the probe
    /// columns of the bowed string.
    #[pyo3(signature = (samples, events=Vec::new(), *, probes=false))]
    fn process<'py>(
        &mut self,
        py: Python<'py>,
        samples: usize,
        events: Vec<Bound<'py, PyTuple>>,
        probes: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        if samples > 100_000_000 {
            return Err(bad("samples: at most 10⁸ per call"));
        }
        let rate = self.sample_rate_hz;
        let mut timed = events
            .iter()
            .map(|t| event(t, samples).map(|(s, e)| (s as f64 / rate, e)))
            .collect::<PyResult<Vec<_>>>()?;
        timed.sort_by(|a, b| a.0.total_cmp(&b.0));
        let player = &mut self.player;
        let r = py.detach(|| {
            rosin::render::render_performance(player, &timed, rate, samples as f64 / rate, probes)
        });
        let frames: Vec<[f32; 2]> = r.left.iter().zip(&r.right).map(|(&l, &r)| [l, r]).collect();
        let flat: Vec<f32> = frames.iter().flatten().copied().collect();
        let audio = numpy::PyArray1::from_vec(py, flat)
            .reshape([frames.len(), 2])
            .map_err(|e| bad(e.to_string()))?;
        let d = PyDict::new(py);
        d.set_item("audio", audio)?;
        if let Some(p) = r.probes {
            d.set_item("probes", crate::render::probes_dict(py, p, rate)?)?;
        } else {
            d.set_item("probes", py.None())?;
        }
        Ok(d)
    }
}
