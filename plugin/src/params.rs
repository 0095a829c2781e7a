//! Host parameters of the plugin: ids, ranges, defaults, units and text conversion.
//!
//! The ids are stable: hosts store automation and state under them, so an id is never
//! renamed or reused. Values are plain targets; the engine smooths the bow controls
//! (DESIGN.md, "Real-time rules"), only the output gain is smoothed here.

use nice_plug::prelude::*;

/// Stable id of the bow force parameter.
pub const BOW_FORCE_ID: &str = "bow_force";
/// Stable id of the bow speed parameter.
pub const BOW_SPEED_ID: &str = "bow_speed";
/// Stable id of the bow position parameter.
pub const BETA_ID: &str = "beta";
/// Stable id of the output gain parameter.
pub const GAIN_ID: &str = "gain";

/// Default normal bow force, N.
pub const DEFAULT_BOW_FORCE_N: f32 = 0.8;
/// Default bow speed, m/s.
pub const DEFAULT_BOW_SPEED_MPS: f32 = 0.15;
/// Default bow position β = x_b/L.
pub const DEFAULT_BETA: f32 = 0.1;
/// Default output gain, dB.
pub const DEFAULT_GAIN_DB: f32 = 0.0;

/// Bow force range, N. The skew puts the geometric mean √(0.05 · 5) = 0.5 N at mid-travel,
/// so the knob is close to logarithmic: ((0.5 − 0.05)/(5 − 0.05))^f = 1/2 gives
/// f = ln 0.5 / ln 0.0909 = 0.289 = 2^−1.79.
const BOW_FORCE_RANGE: FloatRange = FloatRange::Skewed {
    min: 0.05,
    max: 5.0,
    factor: 0.289,
};

/// Bow speed range, m/s; skewed the same way (mid-travel ≈ 0.1 m/s, the geometric mean).
/// ((0.1 − 0.01)/(1 − 0.01))^f = 1/2 gives f = 0.288.
const BOW_SPEED_RANGE: FloatRange = FloatRange::Skewed {
    min: 0.01,
    max: 1.0,
    factor: 0.288,
};

/// Bow position range: β from near the bridge (sul ponticello) to well past sul tasto.
const BETA_RANGE: FloatRange = FloatRange::Linear {
    min: 0.02,
    max: 0.3,
};

/// Output gain range, dB.
const GAIN_RANGE: FloatRange = FloatRange::Linear {
    min: -40.0,
    max: 12.0,
};

/// Output gain smoothing time, ms.
const GAIN_SMOOTHING_MS: f32 = 20.0;

/// The plugin's host parameters.
#[derive(Params)]
pub struct RosinParams {
    /// Normal bow force F_b of the bowed strings, N.
    #[id = "bow_force"]
    pub bow_force_n: FloatParam,
    /// Bow speed v_b, m/s (the bow direction is not a parameter yet: always positive).
    #[id = "bow_speed"]
    pub bow_speed_mps: FloatParam,
    /// Bow position β = x_b/L, from the bridge, dimensionless.
    #[id = "beta"]
    pub beta: FloatParam,
    /// Output gain applied after the engine, dB (smoothed per sample).
    #[id = "gain"]
    pub gain_db: FloatParam,
}

impl Default for RosinParams {
    fn default() -> Self {
        Self {
            bow_force_n: FloatParam::new("Bow force", DEFAULT_BOW_FORCE_N, BOW_FORCE_RANGE)
                .with_unit(" N")
                .with_value_to_string(formatters::v2s_f32_rounded(3)),
            bow_speed_mps: FloatParam::new("Bow speed", DEFAULT_BOW_SPEED_MPS, BOW_SPEED_RANGE)
                .with_unit(" m/s")
                .with_value_to_string(formatters::v2s_f32_rounded(3)),
            beta: FloatParam::new("Bow position", DEFAULT_BETA, BETA_RANGE)
                .with_value_to_string(formatters::v2s_f32_rounded(3)),
            gain_db: FloatParam::new("Gain", DEFAULT_GAIN_DB, GAIN_RANGE)
                .with_unit(" dB")
                .with_smoother(SmoothingStyle::Linear(GAIN_SMOOTHING_MS))
                .with_value_to_string(formatters::v2s_f32_rounded(1)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ids hosts see, each with its parameter's default value.
    fn ids_and_defaults(params: &RosinParams) -> Vec<(String, f32)> {
        params
            .param_map()
            .into_iter()
            // SAFETY: the pointers point into `params`, which outlives this call.
            .map(|(id, ptr, _group)| (id, unsafe { ptr.default_plain_value() }))
            .collect()
    }

    #[test]
    fn ids_are_stable_and_defaults_match() {
        let params = RosinParams::default();
        let got = ids_and_defaults(&params);
        let want = [
            (BOW_FORCE_ID, DEFAULT_BOW_FORCE_N),
            (BOW_SPEED_ID, DEFAULT_BOW_SPEED_MPS),
            (BETA_ID, DEFAULT_BETA),
            (GAIN_ID, DEFAULT_GAIN_DB),
        ];
        assert_eq!(got.len(), want.len(), "{got:?}");
        for ((id, default), (want_id, want_default)) in got.iter().zip(want) {
            assert_eq!(id, want_id);
            assert!((default - want_default).abs() < 1e-6, "{id}: {default}");
        }
        assert_eq!(params.bow_force_n.value(), DEFAULT_BOW_FORCE_N);
        assert_eq!(params.bow_speed_mps.value(), DEFAULT_BOW_SPEED_MPS);
        assert_eq!(params.beta.value(), DEFAULT_BETA);
        assert_eq!(params.gain_db.value(), DEFAULT_GAIN_DB);
    }

    #[test]
    fn ranges_are_the_documented_ones() {
        let params = RosinParams::default();
        let check = |p: &FloatParam, min: f32, max: f32| {
            let (lo, hi) = (p.preview_plain(0.0), p.preview_plain(1.0));
            assert!(
                (lo - min).abs() < 1e-5 && (hi - max).abs() < 1e-5,
                "{}: {lo}..{hi}",
                p.name()
            );
        };
        check(&params.bow_force_n, 0.05, 5.0);
        check(&params.bow_speed_mps, 0.01, 1.0);
        check(&params.beta, 0.02, 0.3);
        check(&params.gain_db, -40.0, 12.0);
    }

    #[test]
    fn force_and_speed_knobs_are_nearly_logarithmic() {
        let params = RosinParams::default();
        let mid_force = params.bow_force_n.preview_plain(0.5);
        let mid_speed = params.bow_speed_mps.preview_plain(0.5);
        assert!((mid_force - 0.5).abs() < 0.01, "{mid_force}");
        assert!((mid_speed - 0.1).abs() < 0.002, "{mid_speed}");
    }
}
