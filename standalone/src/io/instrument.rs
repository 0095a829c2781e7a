//! The instrument options every simulation study takes (`rosin guettler`, `schelleng`;
//! the score's `[instrument]` and `[contact]` keys): parsed, checked (a usage error naming
//! the option) and written back as the study's parameters.

use crate::io::study::{MAX_STUDY_RATE_HZ, check_pitch, usage_bail};
use anyhow::Result;
use clap::Args;
use rosin::body::{BODY_PRESETS, body_preset};
use rosin::bow::{ContactLaw, ContactParams, FrictionConfig, FrictionCurve, FrictionKind};
use rosin::string::{STRING_SETS, StringParams, string_set};
use rosin::study::sweep::{DEFAULT_SAMPLE_RATE_HZ, StudyInstrument};
use rosin::util::shown;

/// The friction models by command-line name (the score's `friction-curve` and the thermal
/// names of [`FrictionKind::by_name`]).
pub const FRICTION_NAMES: &[(&str, FrictionKind)] = &[
    ("friction-curve", FrictionKind::Curve),
    ("thermal-original", FrictionKind::ThermalOriginal),
    ("thermal-enhanced", FrictionKind::ThermalEnhanced),
];

/// The instrument options every study takes (the score's `[instrument]` and `[contact]`
/// keys).
#[derive(Debug, Clone, Args)]
pub struct InstrumentArgs {
    /// String set: cello or violin.
    #[arg(long, default_value = "cello")]
    pub strings: String,
    /// The bowed string of the set (C, G, D, A / G, D, A, E).
    #[arg(long, default_value = "D")]
    pub string: String,
    /// Body preset: rigid, wolf, wolf-mild or cello.
    #[arg(long, default_value = "cello")]
    pub body: String,
    /// Friction model: friction-curve, thermal-original or thermal-enhanced.
    #[arg(long, default_value = "friction-curve")]
    pub friction: String,
    /// Friction curve for `friction-curve`: fc-h, fc-sw or fc-wg.
    #[arg(long, default_value = "fc-h")]
    pub friction_curve: String,
    /// Contact footprint law of the thermal models: coulomb or hertz.
    #[arg(long, default_value = "coulomb")]
    pub contact_law: String,
    /// Footprint area multiplier (1 = the 0.26 mm datum circle at 1 N).
    #[arg(long, default_value_t = 1.0)]
    pub contact_area_scale: f64,
    /// Footprint aspect ratio b/a at constant area (1 = circle).
    #[arg(long, default_value_t = 1.0)]
    pub aspect_ratio: f64,
    /// Rosin layer thickness δ, m.
    #[arg(long, default_value_t = 1e-6)]
    pub rosin_thickness_m: f64,
    /// The string finger-stopped (η_F × 3) at every note, the open pitch included.
    #[arg(long)]
    pub finger_stopped: bool,
    /// Bending stiffness (dispersion): true or false.
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub stiffness: bool,
    /// Torsional waves (§1.2).
    #[arg(long)]
    pub torsion: bool,
    /// Bow hair in the bowing direction (docs/physics.md §3.5): off, ribbon, ribbon:F (a
    /// fraction F of the hairs engaged), ribbon:F:X (contact at X from the frog) or
    /// resistive:R (a dashpot of R kg/s).
    #[arg(long, default_value = "off")]
    pub bow_hair: String,
    /// The thermal models' conduction window while sticking (§4.2): capped or growing.
    #[arg(long, default_value = "capped")]
    pub contact_memory: String,
    /// Internal sample rate, Hz (default 96000; with torsion what the torsional lines need
    /// at the study's lowest beta and highest pitch, docs/physics.md §5.4, in steps of 48 kHz).
    #[arg(long)]
    pub rate: Option<f64>,
}

/// The options resolved by name (before the numeric checks).
struct Named {
    string: &'static StringParams,
    body_modes: Vec<rosin::body::Mode>,
    kind: FrictionKind,
    curve: FrictionCurve,
    hair: rosin::bow::BowHair,
    memory: rosin::thermal::ContactMemory,
    law: ContactLaw,
}

impl InstrumentArgs {
    /// The study instrument for bow positions down to `lowest_beta` and notes up to
    /// `highest_pitch_hz` (the open string when `None`), or a usage error naming the bad
    /// option.
    pub fn instrument(
        &self,
        lowest_beta: f64,
        highest_pitch_hz: Option<f64>,
    ) -> Result<StudyInstrument> {
        let named = self.named()?;
        self.check_contact()?;
        if !(lowest_beta > 0.0 && lowest_beta < 0.5) {
            usage_bail!(
                "the bow position β {} (--beta) must be in (0, 0.5)",
                shown::num(lowest_beta)
            );
        }
        if let Some(hz) = highest_pitch_hz {
            check_pitch(named.string, hz, "the played note (--pitch-hz, --notes)")?;
        }
        let pitch_hz = highest_pitch_hz.unwrap_or(named.string.open_freq_hz);
        let rate = self.rate_hz(named.string, named.kind, lowest_beta, pitch_hz)?;
        Ok(StudyInstrument {
            string: *named.string,
            body_modes: named.body_modes,
            friction: FrictionConfig {
                kind: named.kind,
                curve: named.curve,
                contact: ContactParams {
                    law: named.law,
                    area_scale: self.contact_area_scale,
                    aspect_ratio: self.aspect_ratio,
                    rosin_thickness_m: self.rosin_thickness_m,
                },
                hair: named.hair,
                memory: named.memory,
            },
            stiffness: self.stiffness,
            finger_stopped: self.finger_stopped,
            torsion: self.torsion,
            sample_rate_hz: rate,
        })
    }

    /// The string set, string, body and friction options resolved by name.
    fn named(&self) -> Result<Named> {
        let Some(set) = string_set(&self.strings) else {
            usage_bail!(
                "--strings `{}`: unknown; valid: {}",
                shown::text(&self.strings),
                names_of(STRING_SETS.iter().map(|s| s.name))
            );
        };
        let Some((_, string)) = set.find(&self.string) else {
            usage_bail!(
                "--string `{}`: not in the {} set; valid: {}",
                shown::text(&self.string),
                set.name,
                names_of(set.strings.iter().map(|s| s.name))
            );
        };
        let Some(body) = body_preset(&self.body) else {
            usage_bail!(
                "--body `{}`: unknown; valid: {}",
                shown::text(&self.body),
                names_of(BODY_PRESETS.iter().map(|b| b.name))
            );
        };
        let kind = friction_kind(&self.friction)?;
        let Some(curve) = FrictionCurve::by_name(&self.friction_curve) else {
            usage_bail!(
                "--friction-curve `{}`: unknown; valid: fc-h, fc-sw, fc-wg",
                shown::text(&self.friction_curve)
            );
        };
        let Some(law) = ContactLaw::by_name(&self.contact_law) else {
            usage_bail!(
                "--contact-law `{}`: unknown; valid: coulomb, hertz",
                shown::text(&self.contact_law)
            );
        };
        let (hair, memory) = self.bow_options()?;
        Ok(Named {
            string,
            body_modes: body.modes.to_vec(),
            kind,
            curve,
            hair,
            memory,
            law,
        })
    }

    /// `--bow-hair` and `--contact-memory`.
    fn bow_options(&self) -> Result<(rosin::bow::BowHair, rosin::thermal::ContactMemory)> {
        bow_options(&self.bow_hair, &self.contact_memory)
    }

    /// The score's `[contact]` ranges (docs/score-format.md).
    fn check_contact(&self) -> Result<()> {
        if let Err(message) = rosin::score::check_contact_ranges(
            [
                "--contact-area-scale",
                "--aspect-ratio",
                "--rosin-thickness-m",
            ],
            self.contact_area_scale,
            self.aspect_ratio,
            self.rosin_thickness_m,
        ) {
            usage_bail!("{message}");
        }
        Ok(())
    }

    /// The internal rate: `--rate`, or what torsion needs at `lowest_beta` and `pitch_hz`.
    fn rate_hz(
        &self,
        string: &StringParams,
        kind: FrictionKind,
        lowest_beta: f64,
        pitch_hz: f64,
    ) -> Result<f64> {
        let rate = self.rate.unwrap_or_else(|| {
            StudyInstrument::default_rate_hz(string, self.torsion, lowest_beta, pitch_hz)
        });
        if !(rate.is_finite() && (8_000.0..=MAX_STUDY_RATE_HZ).contains(&rate)) {
            usage_bail!(
                "--rate {}{}: must be from 8000 to {MAX_STUDY_RATE_HZ} Hz",
                shown::num(rate),
                if self.rate.is_none() {
                    " (what torsion needs at this β and note)"
                } else {
                    ""
                }
            );
        }
        if kind != FrictionKind::Curve && rate < DEFAULT_SAMPLE_RATE_HZ {
            usage_bail!(
                "--rate {}: the thermal models need at least 96000 Hz (docs/physics.md §5.4)",
                shown::num(rate)
            );
        }
        Ok(rate)
    }

    /// The options as parameter pairs of the metadata (long name, value), with the internal rate
    /// `instrument` resolved.
    pub fn params(&self, instrument: &StudyInstrument) -> Vec<(String, String)> {
        let mut p = vec![
            ("strings".into(), self.strings.to_ascii_lowercase()),
            ("string".into(), self.string.to_ascii_uppercase()),
            ("body".into(), self.body.to_ascii_lowercase()),
            ("friction".into(), self.friction.to_ascii_lowercase()),
            (
                "friction-curve".into(),
                self.friction_curve.to_ascii_lowercase(),
            ),
            ("contact-law".into(), self.contact_law.to_ascii_lowercase()),
            (
                "contact-area-scale".into(),
                self.contact_area_scale.to_string(),
            ),
            ("aspect-ratio".into(), self.aspect_ratio.to_string()),
            (
                "rosin-thickness-m".into(),
                self.rosin_thickness_m.to_string(),
            ),
            ("finger-stopped".into(), self.finger_stopped.to_string()),
            ("stiffness".into(), self.stiffness.to_string()),
            ("rate".into(), instrument.sample_rate_hz.to_string()),
        ];
        if self.torsion {
            p.push(("torsion".into(), "true".into()));
        }
        p.extend(bow_params(&self.bow_hair, &self.contact_memory));
        p
    }
}

/// `--bow-hair` `hair` and `--contact-memory` `memory` parsed, or a usage error naming the
/// option (`rosin guettler`, `schelleng`, `attacks`).
pub fn bow_options(
    hair: &str,
    memory: &str,
) -> Result<(rosin::bow::BowHair, rosin::thermal::ContactMemory)> {
    let hair = match rosin::bow::BowHair::parse(hair) {
        Ok(h) => h,
        Err(e) => usage_bail!("--bow-hair `{}`: {e}", shown::text(hair)),
    };
    let Some(memory) = rosin::thermal::ContactMemory::by_name(memory) else {
        usage_bail!(
            "--contact-memory `{}`: unknown; valid: capped, growing",
            shown::text(memory)
        );
    };
    Ok((hair, memory))
}

/// The metadata pairs of `--bow-hair` and `--contact-memory`: only those not at their
/// defaults (off, capped), so that the metadata (and the resume of CSVs) of runs without
/// them stay as they were.
pub fn bow_params(hair: &str, memory: &str) -> Vec<(String, String)> {
    let mut p = Vec::new();
    if !hair.eq_ignore_ascii_case("off") {
        p.push(("bow-hair".into(), hair.to_ascii_lowercase()));
    }
    if !memory.eq_ignore_ascii_case("capped") {
        p.push(("contact-memory".into(), memory.to_ascii_lowercase()));
    }
    p
}

/// The friction model `--friction NAME` names ([`FRICTION_NAMES`]), or a usage error
/// listing them.
pub fn friction_kind(name: &str) -> Result<FrictionKind> {
    let Some(&(_, kind)) = FRICTION_NAMES
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name))
    else {
        usage_bail!(
            "--friction `{}`: unknown; valid: {}",
            shown::text(name),
            names_of(FRICTION_NAMES.iter().map(|f| f.0))
        );
    };
    Ok(kind)
}

fn names_of<'a>(it: impl Iterator<Item = &'a str>) -> String {
    it.collect::<Vec<_>>().join(", ")
}
