//! The output stage (docs/physics.md §2.5): from the bridge force to the stereo audio signal.
//!
//! Runs at the output rate on the engine's anti-aliased bridge force, after the physics,
//! so the output mode never changes what the string does. Three modes ([`OutputMode`]):
//! - `bridge-force` (research): F_br × [`OUTPUT_GAIN_PER_N`] through the DC blocker (below),
//!   the same in both channels.
//! - `body-velocity`: the bridge velocity v_br = Y(ω)·F_br of the body's modal admittance
//!   (§2.1 Eq. 12, pre-warped bilinear modes of §2.3 at the output rate), ×
//!   [`OutputStage::velocity_gain_per_mps`] (the body's loudness normalisation, below),
//!   both channels. A rigid body (no modes) does not move; it falls back to the
//!   bridge-force signal (DC blocked too).
//! - `radiated` (musicians' default): the bridge force through the body radiation
//!   response of [`radiation`] (modal, zero at DC, bridge hill, roll-off; two decorrelated
//!   channels), or through a user impulse response ([`Convolver`], which then *replaces*
//!   the built-in response), × [`OUTPUT_GAIN_PER_N`] × [`RADIATED_TRIM`].
//!
//! # Gain structure
//! Every mode is referred to the bridge force: 1 N of sawtooth-like bridge force gives
//! about [`OUTPUT_GAIN_PER_N`] = 0.25 full scale in each mode (full scale at 4 N). The
//! radiation response and a user IR are normalised to the bridge force's loudness
//! ([`radiation::sawtooth_loudness`]; [`ImpulseResponse::normalize_loudness`]), and so is
//! the body velocity: v_br × Z_ref with Z_ref = 1/√(loudness of Y), 56.7 kg/s for the
//! generic cello. The radiated mode then has [`RADIATED_TRIM`] (−11.7 dB) of headroom for the
//! higher crest factor of resonant responses and for double stops. Then the user gain
//! ([`OutputStage::set_gain_db`], smoothed per sample over [`GAIN_SMOOTHING_MS`]).
//! The levels measured with the real engine (cello C string, `tests/output.rs`) are in
//! `docs/output.md`: a forte note (F_b = 2 N) peaks well below 0 dBFS in every mode and a
//! piano one (0.2 N) is clearly audible.
//!
//! # No DC in any mode
//! The bridge force of a bowed string has a static part: the mean friction force of the bow
//! displaces the string sideways and pulls the bridge with its share (1 − β) of it, for as
//! long as the string is bowed (a DC offset of 0.15 full scale in the example phrase at the
//! plugin's former bridge-force default). A DAW user must never receive it. Each mode
//! removes it:
//! - bridge force (and the rigid body-velocity fallback): a first-order high-pass at
//!   [`DC_BLOCKER_HZ`] ([`BiquadCoefficients::highpass_first_order`]), f64 state,
//!   flushed of denormals per block and cleared by [`OutputStage::reset`]. A step of static
//!   force decays with τ = 1/(2π · 5 Hz) ≈ 32 ms; at the lowest string (C2, 65.4 Hz) it
//!   costs 0.03 dB and 4.4° of phase.
//! - body velocity: the modes' velocity response s/(M(s² + …)) is zero at DC (a static force
//!   moves the bridge to a new rest position, at zero velocity), kept exactly by the
//!   bilinear transform's (1 − z⁻²).
//! - radiated: the radiation response has a double zero at DC ([`radiation`]); a user IR is
//!   fed through a 20 Hz high-pass ([`IR_HIGHPASS_HZ`]).
//!
//! The blocker is not applied to the two filtered modes: they need none, and a high-pass at
//! 5 Hz would shift their low modes' phase (body velocity matches Eq. 12 within 2 % at 60 Hz).
//! The probes keep the raw bridge force (the physics); only the audio is DC-free.
//!
//! # Safety of the output
//! The input force is clamped to ±[`MAX_FORCE_N`] (NaN → 0), states are flushed of
//! denormals and checked per block (a non-finite state resets the stage), and each output
//! sample is limited to ±[`MAX_OUTPUT`], so the output is finite for any input.

pub mod convolver;
pub mod impulse;
pub mod level;
pub mod radiation;
pub mod resample;

pub use convolver::Convolver;
pub use impulse::{ImpulseResponse, IrError, IrErrorKind};
pub use radiation::Radiation;

use crate::body::Mode;
use crate::body::mode_bank::ModeBank;
pub use crate::engine::OUTPUT_GAIN_PER_N;
use crate::util::biquad::{Biquad, BiquadCoefficients};

/// Corner of the DC blocker of the bridge-force signal, Hz `[ENG]`: far below the lowest
/// string (C2, 65.4 Hz; 0.03 dB and 4.4° there) and fast enough that a note's static force
/// has gone within about 0.15 s (5 τ, τ = 1/(2π f_c) ≈ 32 ms).
pub const DC_BLOCKER_HZ: f64 = 5.0;

/// Extra gain of the radiated mode over the loudness-matched response `[ENG]`: resonant
/// responses raise the crest factor, so the radiated mode keeps some headroom. 0.26
/// (−11.7 dB): the example phrase with every note at velocity 127 (fastest bow, double
/// stops, pizzicato) then peaks below −1 dBFS at the plugin's defaults
/// (`plugin/tests/phrase_level.rs`).
pub const RADIATED_TRIM: f64 = 0.26;

/// Time constant of the per-sample gain smoothing, ms.
pub const GAIN_SMOOTHING_MS: f64 = 10.0;

/// Largest bridge force the stage takes, N (a bowed string gives a few N; anything above
/// is clamped so the filters stay finite).
pub const MAX_FORCE_N: f64 = 1e4;

/// Largest output sample magnitude (+24 dBFS, a last-resort guard never reached by sane
/// levels).
pub const MAX_OUTPUT: f32 = 16.0;

/// Gain range accepted by [`OutputStage::set_gain_db`], dB; at or below the minimum the
/// output is muted.
pub const GAIN_RANGE_DB: (f64, f64) = (-120.0, 24.0);

/// Largest chunk processed in one inner pass (stack scratch), samples.
const CHUNK: usize = 64;

/// What the audio output is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OutputMode {
    /// The bridge force itself, × [`OUTPUT_GAIN_PER_N`], DC blocked (research).
    #[default]
    BridgeForce,
    /// The bridge velocity Y(ω)·F_br (§2.1 Eq. 12).
    BodyVelocity,
    /// The radiated sound: built-in radiation response or a user impulse response.
    Radiated,
}

impl OutputMode {
    /// Every mode, in UI order.
    pub const ALL: [OutputMode; 3] = [Self::BridgeForce, Self::BodyVelocity, Self::Radiated];

    /// Name for UIs and command lines: `bridge-force`, `body-velocity`, `radiated`.
    pub fn name(self) -> &'static str {
        match self {
            Self::BridgeForce => "bridge-force",
            Self::BodyVelocity => "body-velocity",
            Self::Radiated => "radiated",
        }
    }

    /// The mode called `name` (as [`Self::name`], case-insensitive).
    pub fn by_name(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(name))
    }
}

/// Everything the output stage needs at prepare time.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputConfig {
    /// The output mode.
    pub mode: OutputMode,
    /// Output gain, dB.
    pub gain_db: f64,
    /// The body modes the velocity and radiation responses are built from (the engine's
    /// `body_modes`; empty = rigid).
    pub body_modes: Vec<Mode>,
}

impl Default for OutputConfig {
    /// Bridge force, 0 dB, no body modes (the research output of `rosin::render::render`).
    fn default() -> Self {
        Self {
            mode: OutputMode::default(),
            gain_db: 0.0,
            body_modes: Vec::new(),
        }
    }
}

impl OutputConfig {
    /// The musicians' default: the radiated sound of the body `body_modes`, 0 dB.
    pub fn radiated(body_modes: &[Mode]) -> Self {
        Self {
            mode: OutputMode::Radiated,
            gain_db: 0.0,
            body_modes: body_modes.to_vec(),
        }
    }
}

/// The output stage.
#[derive(Debug, Clone)]
pub struct OutputStage {
    config: OutputConfig,
    /// Current (smoothed) linear gain.
    gain: f64,
    /// Target linear gain.
    gain_target: f64,
    /// One-pole smoothing coefficient per sample.
    gain_coeff: f64,
    /// Body velocity bank (the body's modes at the output rate).
    velocity: ModeBank,
    /// Output per m/s of bridge velocity: [`OUTPUT_GAIN_PER_N`] × Z_ref.
    velocity_gain: f64,
    /// Built-in radiation response.
    radiation: Radiation,
    /// Optional user IR (radiated mode only).
    convolver: Option<Convolver>,
    /// DC-blocking high-pass before a user IR (§ docs: 20 Hz, Butterworth).
    ir_highpass: Biquad,
    /// DC blocker of the unfiltered bridge-force signal ([`DC_BLOCKER_HZ`], first order).
    dc_blocker: Biquad,
    rate_hz: f64,
}

/// Corner of the DC blocker in front of a user IR, Hz.
pub const IR_HIGHPASS_HZ: f64 = 20.0;

impl OutputStage {
    /// Prepare the output stage at `output_rate_hz` for blocks of at most `max_block`.
    ///
    /// - Allocates: the velocity and radiation banks.
    pub fn new(config: &OutputConfig, output_rate_hz: f64, max_block: usize) -> Self {
        let _ = max_block; // processing runs in fixed stack chunks; any block size works.
        let gain = db_to_gain(config.gain_db);
        Self {
            config: config.clone(),
            gain,
            gain_target: gain,
            gain_coeff: (-1.0 / (GAIN_SMOOTHING_MS * 1e-3 * output_rate_hz)).exp(),
            velocity: ModeBank::new(&config.body_modes, output_rate_hz),
            velocity_gain: velocity_gain_per_mps(&config.body_modes, output_rate_hz),
            radiation: Radiation::new(&config.body_modes, output_rate_hz),
            convolver: None,
            ir_highpass: Biquad::new(BiquadCoefficients::highpass(
                IR_HIGHPASS_HZ,
                std::f64::consts::FRAC_1_SQRT_2,
                output_rate_hz,
            )),
            dc_blocker: Biquad::new(BiquadCoefficients::highpass_first_order(
                DC_BLOCKER_HZ,
                output_rate_hz,
            )),
            rate_hz: output_rate_hz,
        }
    }

    /// The configuration (with the latest gain target of [`Self::set_gain_db`]).
    pub fn config(&self) -> &OutputConfig {
        &self.config
    }

    /// The output rate, Hz.
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// Output sample value per m/s of bridge velocity in the body-velocity mode at 0 dB:
    /// [`OUTPUT_GAIN_PER_N`] × Z_ref, Z_ref = 1/√(sawtooth loudness of Y), kg/s (0 for a
    /// rigid body, which falls back to the bridge force).
    pub fn velocity_gain_per_mps(&self) -> f64 {
        self.velocity_gain
    }

    /// The built-in radiation response (for plots and tests).
    pub fn radiation(&self) -> &Radiation {
        &self.radiation
    }

    /// Set the output gain, dB; reached smoothly (one pole, [`GAIN_SMOOTHING_MS`]). NaN is
    /// ignored; values are clamped to [`GAIN_RANGE_DB`], the minimum muting. Never
    /// allocates.
    pub fn set_gain_db(&mut self, db: f64) {
        if db.is_nan() {
            return;
        }
        let db = db.clamp(GAIN_RANGE_DB.0, GAIN_RANGE_DB.1);
        self.config.gain_db = db;
        self.gain_target = db_to_gain(db);
    }

    /// Hand in a prepared convolver (built off the audio thread with
    /// [`Convolver::new`] at this stage's rate) or `None` for the built-in response;
    /// returns the previous one, which the caller drops off the audio thread. The new one
    /// starts from silence. Never allocates or frees.
    pub fn set_impulse_response(&mut self, convolver: Option<Convolver>) -> Option<Convolver> {
        debug_assert!(
            convolver
                .as_ref()
                .is_none_or(|c| (c.sample_rate_hz() - self.rate_hz).abs() < 1e-6 * self.rate_hz),
            "impulse response rate differs from the output rate"
        );
        let mut convolver = convolver;
        if let Some(c) = convolver.as_mut() {
            c.reset();
        }
        self.ir_highpass.reset();
        std::mem::replace(&mut self.convolver, convolver)
    }

    /// True when a user impulse response is installed.
    pub fn has_impulse_response(&self) -> bool {
        self.convolver.is_some()
    }

    /// Turn the bridge force `force_n` (N, one value per output sample) into `left` and
    /// `right` (same length, any length; with unequal lengths the shortest is used). Never
    /// allocates or panics.
    pub fn process(&mut self, force_n: &[f64], left: &mut [f32], right: &mut [f32]) {
        debug_assert!(force_n.len() == left.len() && left.len() == right.len());
        let n = force_n.len().min(left.len()).min(right.len());
        let (left, right) = (&mut left[..n], &mut right[..n]);
        for ((f, l), r) in force_n[..n]
            .chunks(CHUNK)
            .zip(left.chunks_mut(CHUNK))
            .zip(right.chunks_mut(CHUNK))
        {
            self.process_chunk(f, l, r);
        }
        let ok = self.velocity.is_finite()
            && self.radiation.flush()
            && self.ir_highpass.flush()
            && self.dc_blocker.flush()
            && left.iter().chain(right.iter()).all(|s| s.is_finite());
        self.velocity.flush_denormals();
        if !ok {
            self.reset();
            left.fill(0.0);
            right.fill(0.0);
        }
    }

    fn process_chunk(&mut self, force_n: &[f64], left: &mut [f32], right: &mut [f32]) {
        let n = force_n.len();
        let mut l = [0.0f64; CHUNK];
        let mut r = [0.0f64; CHUNK];
        let mut x = [0.0f64; CHUNK];
        for (x, &f) in x.iter_mut().zip(force_n) {
            *x = if f.is_nan() {
                0.0
            } else {
                f.clamp(-MAX_FORCE_N, MAX_FORCE_N)
            };
        }
        let x = &x[..n];
        let g = f64::from(OUTPUT_GAIN_PER_N);
        match self.config.mode {
            OutputMode::BridgeForce => {
                for ((l, r), &x) in l.iter_mut().zip(r.iter_mut()).zip(x) {
                    *l = self.dc_blocker.tick(x) * g;
                    *r = *l;
                }
            }
            OutputMode::BodyVelocity if self.velocity.num_modes() > 0 => {
                let gv = self.velocity_gain;
                for ((l, r), &x) in l.iter_mut().zip(r.iter_mut()).zip(x) {
                    let v = self.velocity.y0() * x + self.velocity.history_velocity();
                    self.velocity.update(x);
                    *l = v * gv;
                    *r = *l;
                }
            }
            // Rigid body: the bridge does not move; documented fallback to the force.
            OutputMode::BodyVelocity => {
                for ((l, r), &x) in l.iter_mut().zip(r.iter_mut()).zip(x) {
                    *l = self.dc_blocker.tick(x) * g;
                    *r = *l;
                }
            }
            OutputMode::Radiated => {
                let gr = g * RADIATED_TRIM;
                if let Some(conv) = self.convolver.as_mut() {
                    let mut y = [0.0f64; CHUNK];
                    for (y, &x) in y.iter_mut().zip(x) {
                        *y = self.ir_highpass.tick(x) * gr;
                    }
                    conv.process(&y[..n], &mut l[..n], &mut r[..n]);
                } else {
                    for ((l, r), &x) in l.iter_mut().zip(r.iter_mut()).zip(x) {
                        let (a, b) = self.radiation.tick(x);
                        *l = a * gr;
                        *r = b * gr;
                    }
                }
            }
        }
        for j in 0..n {
            self.gain = self.gain_target + self.gain_coeff * (self.gain - self.gain_target);
            left[j] = ((l[j] * self.gain) as f32).clamp(-MAX_OUTPUT, MAX_OUTPUT);
            right[j] = ((r[j] * self.gain) as f32).clamp(-MAX_OUTPUT, MAX_OUTPUT);
        }
    }

    /// Clear the internal state (filters, convolution history); the gain jumps to its
    /// target.
    pub fn reset(&mut self) {
        self.velocity.reset();
        self.radiation.reset();
        self.ir_highpass.reset();
        self.dc_blocker.reset();
        if let Some(c) = self.convolver.as_mut() {
            c.reset();
        }
        self.gain = self.gain_target;
    }
}

/// [`OUTPUT_GAIN_PER_N`] / √(sawtooth loudness of Y(ω), Eq. 12) of `modes`; 0 if rigid.
fn velocity_gain_per_mps(modes: &[Mode], rate_hz: f64) -> f64 {
    let modes = crate::body::representable_modes(modes, rate_hz);
    if modes.is_empty() {
        return 0.0;
    }
    let loudness =
        radiation::sawtooth_loudness(|f| crate::body::admittance(&modes, f).norm_sqr(), rate_hz);
    f64::from(OUTPUT_GAIN_PER_N) / loudness.sqrt()
}

/// dB → linear gain, with [`GAIN_RANGE_DB`]'s minimum (and below) muting.
fn db_to_gain(db: f64) -> f64 {
    if db.is_nan() || db <= GAIN_RANGE_DB.0 {
        0.0
    } else {
        10f64.powf(db.min(GAIN_RANGE_DB.1) / 20.0)
    }
}
