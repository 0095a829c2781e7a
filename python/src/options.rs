//! Names and option dictionaries to the core's types: string sets, strings, bodies
//! (a preset name or a list of `(freq_hz, q, mass_kg)` modes) and the study instrument
//! (the options of `rosin guettler`/`rosin schelleng`, as keyword names with `_`).

use crate::errors::bad;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyDictMethods};
use rosin::body::{BODY_PRESETS, Mode, body_preset};
use rosin::bow::{ContactLaw, ContactParams, FrictionConfig, FrictionCurve, FrictionKind};
use rosin::output::{ImpulseResponse, OutputMode};
use rosin::render::PerformanceSetup;
use rosin::score::{InstrumentSpec, OutputSpec};
use rosin::string::{STRING_SETS, StringParams, StringSet, string_set};
use rosin::study::sweep::{DEFAULT_SAMPLE_RATE_HZ, StudyInstrument};
use rosin::util::shown;

/// Highest internal rate a study may ask for, Hz (as `rosin guettler --rate`).
pub const MAX_STUDY_RATE_HZ: f64 = 1_536_000.0;

fn names<'a>(it: impl Iterator<Item = &'a str>) -> String {
    it.collect::<Vec<_>>().join(", ")
}

/// The string set `name`.
pub fn set(name: &str) -> PyResult<&'static StringSet> {
    string_set(name).ok_or_else(|| {
        bad(format!(
            "strings `{}`: unknown; valid: {}",
            shown::text(name),
            names(STRING_SETS.iter().map(|s| s.name))
        ))
    })
}

/// String `name` of the set `set_name`.
pub fn string(set_name: &str, name: &str) -> PyResult<&'static StringParams> {
    let s = set(set_name)?;
    s.find(name).map(|(_, p)| p).ok_or_else(|| {
        bad(format!(
            "string `{}`: not in the {} set; valid: {}",
            shown::text(name),
            s.name,
            names(s.strings.iter().map(|s| s.name))
        ))
    })
}

/// A body: a preset name, or a sequence of `(freq_hz, q, mass_kg)` modes (empty: rigid).
pub fn body(obj: &Bound<'_, PyAny>) -> PyResult<(String, Vec<Mode>)> {
    if let Ok(name) = obj.extract::<String>() {
        let p = body_preset(&name).ok_or_else(|| {
            bad(format!(
                "body `{}`: unknown; valid: {} (or a list of (freq_hz, q, mass_kg) modes)",
                shown::text(&name),
                names(BODY_PRESETS.iter().map(|b| b.name))
            ))
        })?;
        return Ok((p.name.to_owned(), p.modes.to_vec()));
    }
    let modes: Vec<(f64, f64, f64)> = obj
        .extract()
        .map_err(|_| bad("body: a preset name or a list of (freq_hz, q, mass_kg) modes"))?;
    for (i, &(f, q, m)) in modes.iter().enumerate() {
        if !(f > 0.0 && f.is_finite() && q > 0.0 && q.is_finite() && m > 0.0 && m.is_finite()) {
            return Err(bad(format!(
                "body mode {i}: ({}, {}, {}) needs freq_hz, q and mass_kg finite and > 0",
                shown::num(f),
                shown::num(q),
                shown::num(m)
            )));
        }
    }
    Ok((
        "custom".to_owned(),
        modes
            .into_iter()
            .map(|(f, q, m)| Mode::new(f, q, m))
            .collect(),
    ))
}

/// The friction law `name` (friction-curve, thermal-original, thermal-enhanced).
pub fn friction_kind(name: &str) -> PyResult<FrictionKind> {
    rosin::score::friction_kind_by_name(name).ok_or_else(|| {
        bad(format!(
            "friction `{}`: unknown; valid: {}",
            shown::text(name),
            names(rosin::score::FRICTION_MODELS.iter().map(|f| f.0))
        ))
    })
}

/// A performed instrument as the Player and `rosin render FILE.mid` take it: `strings`,
/// `body` (a preset name or modes, the cello by default) and `friction`, parsed and checked
/// in that order; the musician defaults of the plugin for the rest.
pub struct Musician {
    set: &'static StringSet,
    body_name: String,
    modes: Vec<Mode>,
    kind: FrictionKind,
}

impl Musician {
    pub fn parse(
        py: Python<'_>,
        strings: &str,
        body: Option<&Bound<'_, PyAny>>,
        friction: &str,
    ) -> PyResult<Self> {
        let set = set(strings)?;
        let (body_name, modes) = match body {
            Some(b) => self::body(b)?,
            None => self::body(&pyo3::types::PyString::new(py, "cello").into_any())?,
        };
        Ok(Self {
            set,
            body_name,
            modes,
            kind: friction_kind(friction)?,
        })
    }

    /// The performance setup at `sample_rate_hz` with output `mode` (gain 0 dB) and an
    /// optional impulse response; the score's defaults of pitch and bowing.
    pub fn setup(
        self,
        sample_rate_hz: f64,
        mode: OutputMode,
        impulse_response: Option<ImpulseResponse>,
    ) -> PerformanceSetup {
        PerformanceSetup {
            sample_rate_hz,
            instrument: InstrumentSpec::musician(
                self.set,
                self.body_name,
                self.modes,
                self.kind,
                sample_rate_hz,
            ),
            output: OutputSpec {
                mode,
                gain_db: 0.0,
                impulse_response,
            },
            pitch: Default::default(),
            bowing: Default::default(),
        }
    }
}

/// The friction curve `name` (fc-h, fc-sw, fc-wg).
pub fn friction_curve(name: &str) -> PyResult<FrictionCurve> {
    FrictionCurve::by_name(name).ok_or_else(|| {
        bad(format!(
            "friction_curve `{}`: unknown; valid: fc-h, fc-sw, fc-wg",
            shown::text(name)
        ))
    })
}

/// Reads keys out of an option dictionary, with defaults, and rejects leftovers.
pub struct Opts<'py> {
    dict: Bound<'py, PyDict>,
    what: &'static str,
}

impl<'py> Opts<'py> {
    /// A copy of `dict` (the caller's is left alone).
    pub fn new(dict: &Bound<'py, PyDict>, what: &'static str) -> PyResult<Self> {
        Ok(Self {
            dict: dict.copy()?,
            what,
        })
    }

    /// The value under `key` (None or missing: `None`), removed from the dict.
    fn take(&self, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        match self.dict.get_item(key)? {
            None => Ok(None),
            Some(v) => {
                self.dict.del_item(key)?;
                Ok((!v.is_none()).then_some(v))
            }
        }
    }

    fn wrong(&self, key: &str, want: &str) -> PyErr {
        bad(format!("{} option `{key}`: must be {want}", self.what))
    }

    pub fn str(&self, key: &str, default: &str) -> PyResult<String> {
        match self.take(key)? {
            None => Ok(default.to_owned()),
            Some(v) => v
                .extract::<String>()
                .map_err(|_| self.wrong(key, "a string")),
        }
    }

    pub fn f64(&self, key: &str, default: f64) -> PyResult<f64> {
        Ok(self.opt_f64(key)?.unwrap_or(default))
    }

    pub fn opt_f64(&self, key: &str) -> PyResult<Option<f64>> {
        match self.take(key)? {
            None => Ok(None),
            Some(v) => v
                .extract::<f64>()
                .map(Some)
                .map_err(|_| self.wrong(key, "a number")),
        }
    }

    pub fn bool(&self, key: &str, default: bool) -> PyResult<bool> {
        match self.take(key)? {
            None => Ok(default),
            Some(v) => v
                .extract::<bool>()
                .map_err(|_| self.wrong(key, "True or False")),
        }
    }

    /// An error naming every key not read.
    pub fn finish(self) -> PyResult<()> {
        let left: Vec<String> = self
            .dict
            .keys()
            .iter()
            .map(|k| k.str().map(|s| s.to_string()).unwrap_or_default())
            .collect();
        if left.is_empty() {
            Ok(())
        } else {
            Err(bad(format!(
                "unknown {} option(s): {}",
                self.what,
                left.join(", ")
            )))
        }
    }
}

/// The instrument options of a study as given (defaults filled in).
struct Raw {
    strings: String,
    string_name: String,
    body: Option<(String, Vec<Mode>)>,
    friction: String,
    curve_name: String,
    law_name: String,
    area: f64,
    aspect: f64,
    thickness: f64,
    finger_stopped: bool,
    stiffness: bool,
    torsion: bool,
    bow_hair: String,
    contact_memory: String,
    rate: Option<f64>,
}

impl Raw {
    /// Read every key of `dict` (an error for a key of the wrong type or an unknown one).
    fn read(dict: &Bound<'_, PyDict>) -> PyResult<Self> {
        let o = Opts::new(dict, "instrument")?;
        let raw = Self {
            strings: o.str("strings", "cello")?,
            string_name: o.str("string", "D")?,
            body: o.take("body")?.map(|b| body(&b)).transpose()?,
            friction: o.str("friction", "friction-curve")?,
            curve_name: o.str("friction_curve", "fc-h")?,
            law_name: o.str("contact_law", "coulomb")?,
            area: o.f64("contact_area_scale", 1.0)?,
            aspect: o.f64("aspect_ratio", 1.0)?,
            thickness: o.f64("rosin_thickness_m", 1e-6)?,
            finger_stopped: o.bool("finger_stopped", false)?,
            stiffness: o.bool("stiffness", true)?,
            torsion: o.bool("torsion", false)?,
            bow_hair: o.str("bow_hair", "off")?,
            contact_memory: o.str("contact_memory", "capped")?,
            rate: o.opt_f64("rate")?,
        };
        o.finish()?;
        Ok(raw)
    }

    /// The `[contact]` ranges of the score (docs/score-format.md).
    fn check_contact(&self) -> PyResult<()> {
        rosin::score::check_contact_ranges(
            ["contact_area_scale", "aspect_ratio", "rosin_thickness_m"],
            self.area,
            self.aspect,
            self.thickness,
        )
        .map_err(bad)
    }

    /// The friction configuration: law, curve, contact, bow hair and contact memory, with
    /// the CLI's parsing and messages (`bow_hair` for `--bow-hair`).
    fn friction(&self) -> PyResult<FrictionConfig> {
        let kind = friction_kind(&self.friction)?;
        let curve = friction_curve(&self.curve_name)?;
        let law = ContactLaw::by_name(&self.law_name).ok_or_else(|| {
            bad(format!(
                "contact_law `{}`: unknown; valid: coulomb, hertz",
                shown::text(&self.law_name)
            ))
        })?;
        let (hair, memory) = bow_options(&self.bow_hair, &self.contact_memory)?;
        Ok(FrictionConfig {
            kind,
            curve,
            contact: ContactParams {
                law,
                area_scale: self.area,
                aspect_ratio: self.aspect,
                rosin_thickness_m: self.thickness,
            },
            hair,
            memory,
        })
    }

    /// The CLI's parameter pairs (the study metadata), in its order; the bow hair and the
    /// contact memory only when not the default, as the CLI.
    fn params(&self, body_name: &str, rate_hz: f64) -> Vec<(String, String)> {
        let mut params = vec![
            ("strings".into(), self.strings.to_ascii_lowercase()),
            ("string".into(), self.string_name.to_ascii_uppercase()),
            ("body".into(), body_name.to_ascii_lowercase()),
            ("friction".into(), self.friction.to_ascii_lowercase()),
            (
                "friction-curve".into(),
                self.curve_name.to_ascii_lowercase(),
            ),
            ("contact-law".into(), self.law_name.to_ascii_lowercase()),
            ("contact-area-scale".into(), self.area.to_string()),
            ("aspect-ratio".into(), self.aspect.to_string()),
            ("rosin-thickness-m".into(), self.thickness.to_string()),
            ("finger-stopped".into(), self.finger_stopped.to_string()),
            ("stiffness".into(), self.stiffness.to_string()),
            ("rate".into(), rate_hz.to_string()),
        ];
        if self.torsion {
            params.push(("torsion".into(), "true".into()));
        }
        if !self.bow_hair.eq_ignore_ascii_case("off") {
            params.push(("bow-hair".into(), self.bow_hair.to_ascii_lowercase()));
        }
        if !self.contact_memory.eq_ignore_ascii_case("capped") {
            params.push((
                "contact-memory".into(),
                self.contact_memory.to_ascii_lowercase(),
            ));
        }
        params
    }
}

/// `bow_hair` and `contact_memory` parsed as the CLI's `--bow-hair` and
/// `--contact-memory`, with its messages (named with `_`).
pub fn bow_options(
    hair: &str,
    memory: &str,
) -> PyResult<(rosin::bow::BowHair, rosin::thermal::ContactMemory)> {
    let hair = rosin::bow::BowHair::parse(hair)
        .map_err(|e| bad(format!("bow_hair `{}`: {e}", shown::text(hair))))?;
    let memory = rosin::thermal::ContactMemory::by_name(memory).ok_or_else(|| {
        bad(format!(
            "contact_memory `{}`: unknown; valid: capped, growing",
            shown::text(memory)
        ))
    })?;
    Ok((hair, memory))
}

/// The study instrument of the options `dict` (the keys of `rosin guettler`'s instrument
/// options with `_` for `-`: strings, string, body, friction, friction_curve, contact_law,
/// contact_area_scale, aspect_ratio, rosin_thickness_m, finger_stopped, stiffness,
/// torsion, bow_hair, contact_memory, rate), for bow positions down to `lowest_beta` and
/// notes up to `highest_pitch_hz` (the open string when `None`): the same checks and
/// defaults as the CLI. Also the resolved options as (name, value) pairs, the CLI
/// metadata's.
pub fn study_instrument(
    dict: &Bound<'_, PyDict>,
    lowest_beta: f64,
    highest_pitch_hz: Option<f64>,
) -> PyResult<(StudyInstrument, Vec<(String, String)>)> {
    let raw = Raw::read(dict)?;
    let string = *string(&raw.strings, &raw.string_name)?;
    let (body_name, modes) = match &raw.body {
        Some(b) => b.clone(),
        None => body(&pyo3::types::PyString::new(dict.py(), "cello").into_any())?,
    };
    let friction = raw.friction()?;
    raw.check_contact()?;
    if !(lowest_beta > 0.0 && lowest_beta < 0.5) {
        return Err(bad(format!(
            "the bow position β {} must be in (0, 0.5)",
            shown::num(lowest_beta)
        )));
    }
    if let Some(hz) = highest_pitch_hz {
        check_pitch(&string, hz, "the played note (pitch_hz, notes)")?;
    }
    let pitch_hz = highest_pitch_hz.unwrap_or(string.open_freq_hz);
    let rate_hz = raw.rate.unwrap_or_else(|| {
        StudyInstrument::default_rate_hz(&string, raw.torsion, lowest_beta, pitch_hz)
    });
    check_rate(rate_hz, friction.kind)?;
    let params = raw.params(&body_name, rate_hz);
    let instrument = StudyInstrument {
        string,
        body_modes: modes,
        friction,
        stiffness: raw.stiffness,
        finger_stopped: raw.finger_stopped,
        torsion: raw.torsion,
        sample_rate_hz: rate_hz,
    };
    Ok((instrument, params))
}

/// The CLI's limits of the internal rate.
fn check_rate(rate_hz: f64, kind: FrictionKind) -> PyResult<()> {
    if !(rate_hz.is_finite() && (8_000.0..=MAX_STUDY_RATE_HZ).contains(&rate_hz)) {
        return Err(bad(format!(
            "rate {}: must be from 8000 to {MAX_STUDY_RATE_HZ} Hz",
            shown::num(rate_hz)
        )));
    }
    if kind != FrictionKind::Curve && rate_hz < DEFAULT_SAMPLE_RATE_HZ {
        return Err(bad(format!(
            "rate {}: the thermal models need at least 96000 Hz (docs/physics.md §5.4)",
            shown::num(rate_hz)
        )));
    }
    Ok(())
}

/// An error unless `hz` is a note `string` can be stopped to sound (one cent below the
/// open string up to the score's highest pitch, as the CLI).
pub fn check_pitch(string: &StringParams, hz: f64, what: &str) -> PyResult<()> {
    let one_cent = (1.0f64 / 1200.0).exp2();
    let (lo, hi) = (string.open_freq_hz / one_cent, rosin::score::MAX_PITCH_HZ);
    if hz >= lo && hz <= hi {
        Ok(())
    } else {
        Err(bad(format!(
            "{what} {} Hz: string {} can sound {:.2} to {} Hz",
            shown::num(hz),
            string.name,
            lo,
            shown::num(hi)
        )))
    }
}
