//! Factory presets as documented parameter sets (nice-plug has no preset API and CLAP's
//! preset-discovery factory is not exposed by it): each is a list of (stable param id,
//! value) that `docs/plugin.md` lists, a host can dial in, and the tests apply.
//!
//! The study presets reproduce the seed papers' datum cases (PHYSICS.md §1.1 (a), §2.2):
//! the cello D3 string at β = 0.0899 ≈ 1/11 with the enhanced thermal model [S0], and the C
//! string on the single-mode "extreme wolf" body [S1 §2]. Play the note named in the
//! description.

/// One parameter value of a preset, in plain units (enums by their stable variant id).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PresetValue {
    Float(f32),
    Int(i32),
    Bool(bool),
    Enum(&'static str),
}

/// A named parameter set; parameters not listed keep their defaults.
#[derive(Debug, Clone, Copy)]
pub struct Preset {
    pub name: &'static str,
    pub description: &'static str,
    pub values: &'static [(&'static str, PresetValue)],
}

use PresetValue::{Bool, Enum, Float};

/// The factory presets.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "Cello",
        description: "cello strings on the generic cello body, friction curve, torsion on, 0.8 N, 0.15 m/s",
        values: &[
            ("string_set", Enum("cello")),
            ("body", Enum("cello")),
            ("friction", Enum("curve")),
            ("bow_force", Float(0.8)),
            ("bow_speed", Float(0.15)),
            ("beta", Float(0.1)),
            ("stiffness", Bool(true)),
            ("torsion", Bool(true)),
        ],
    },
    Preset {
        name: "Violin",
        description: "violin strings (cello body until a violin body exists), lighter bow",
        values: &[
            ("string_set", Enum("violin")),
            ("body", Enum("cello")),
            ("friction", Enum("curve")),
            ("bow_force", Float(0.5)),
            ("bow_speed", Float(0.2)),
            ("beta", Float(0.08)),
        ],
    },
    Preset {
        name: "Study: D3 datum (enhanced thermal)",
        description: "[S0] datum: play D3 (MIDI 50, open D string), beta 0.0899, 1 N, \
                      0.1 m/s, cello body, enhanced thermal, torsion on",
        values: &[
            ("string_set", Enum("cello")),
            ("body", Enum("cello")),
            ("friction", Enum("thermal-enhanced")),
            ("contact_law", Enum("coulomb")),
            ("contact_area", Float(1.0)),
            ("aspect_ratio", Float(1.0)),
            ("rosin_thickness", Float(1.0)),
            ("bow_force", Float(1.0)),
            ("bow_speed", Float(0.1)),
            ("beta", Float(0.0899)),
            ("torsion", Bool(true)),
            ("stiffness", Bool(true)),
            ("output_mode", Enum("bridge-force")),
            ("cc_force", Bool(false)),
            ("cc_speed", Bool(false)),
            ("cc_beta", Bool(false)),
            ("velocity_curve", Enum("fixed")),
        ],
    },
    Preset {
        name: "Study: C string wolf",
        description: "[S1 §2] wolf study: play around F3-F#3 (MIDI 53-54) on the C/G strings \
                      against the single 172 Hz extreme-wolf mode, friction curve, torsion off",
        values: &[
            ("string_set", Enum("cello")),
            ("body", Enum("wolf")),
            ("friction", Enum("curve")),
            ("bow_force", Float(0.5)),
            ("bow_speed", Float(0.1)),
            ("beta", Float(0.0899)),
            ("torsion", Bool(false)),
            ("output_mode", Enum("bridge-force")),
            ("velocity_curve", Enum("fixed")),
        ],
    },
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{BodyChoice, FrictionChoice, PARAM_IDS, RosinParams};
    use nice_plug::prelude::*;

    /// Apply a preset to `params` through the parameters' own text parsing (as a host
    /// would), failing on unknown ids or values.
    fn apply(preset: &Preset, params: &RosinParams) {
        let map = params.param_map();
        for (id, value) in preset.values {
            assert!(PARAM_IDS.contains(id), "{}: unknown id {id}", preset.name);
            let (_, ptr, _) = map.iter().find(|(i, _, _)| i == id).unwrap();
            // SAFETY: `ptr` points into `params`, alive for this call.
            unsafe {
                let normalized = match value {
                    PresetValue::Float(v) => ptr.preview_normalized(*v),
                    PresetValue::Int(v) => ptr.preview_normalized(*v as f32),
                    PresetValue::Bool(v) => f32::from(u8::from(*v)),
                    PresetValue::Enum(variant) => {
                        // Enum params parse their display names; find it by the stable id.
                        let steps = ptr.step_count().unwrap();
                        (0..=steps)
                            .map(|i| i as f32 / steps as f32)
                            .find(|n| enum_id_at(id, *n) == Some(variant))
                            .unwrap_or_else(|| panic!("{}: {id} has no {variant}", preset.name))
                    }
                };
                ptr._internal_set_normalized_value(normalized);
                if let PresetValue::Float(v) = value {
                    let got = ptr.modulated_plain_value();
                    assert!(
                        (got - v).abs() <= 1e-4 * v.abs().max(1.0),
                        "{id}: {got} vs {v}"
                    );
                }
            }
        }
    }

    /// The stable variant id of enum parameter `id` at normalised value `n`.
    fn enum_id_at(id: &str, n: f32) -> Option<&'static str> {
        let ids: &[&str] = match id {
            "body" => &["rigid", "wolf", "wolf-mild", "cello"],
            "friction" => &["curve", "thermal-original", "thermal-enhanced"],
            "contact_law" => &["coulomb", "hertz"],
            "string_set" => &["cello", "violin"],
            "output_mode" => &["bridge-force", "body-velocity", "radiated"],
            "velocity_curve" => &["linear", "soft", "hard", "fixed"],
            _ => return None,
        };
        ids.get((n * (ids.len() - 1) as f32).round() as usize)
            .copied()
    }

    #[test]
    fn presets_apply_and_reach_the_engine_config() {
        for preset in PRESETS {
            let params = RosinParams::default();
            apply(preset, &params);
            let config = crate::voice_config(&params.structure(), 48_000.0);
            assert!(
                config.engine.string_set.strings.len() == 4,
                "{}",
                preset.name
            );
        }
        let params = RosinParams::default();
        apply(&PRESETS[2], &params);
        let s = params.structure();
        assert_eq!(s.friction, FrictionChoice::ThermalEnhanced);
        assert_eq!(s.body, BodyChoice::Cello);
        assert!(s.torsion);
        assert!((params.beta.value() - 0.0899).abs() < 1e-6);
        let params = RosinParams::default();
        apply(&PRESETS[3], &params);
        assert_eq!(params.structure().body, BodyChoice::Wolf);
    }
}
