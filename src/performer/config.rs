//! The performer's settings: the live (per-block) controls a host or score sets, how
//! channels map to notes, and the fixed configuration (docs/performer.md lists every
//! default).

use super::articulation::StrokeRates;
use super::dynamics::DynamicsMode;
use super::mapping::AttackShape;
use crate::bow::friction::FrictionCurve;

/// Host/live parameters, set once per block (targets; smoothed inside).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveControls {
    /// Base (sustained) bow force, N, for the reference bowing (the cello D3 string at
    /// 0.1 m/s, β = 0.1) at key velocity 0.5. Every other bowing gets the force at the same
    /// place in Schelleng's window ([`super::mapping::window_force_scale`]: heavier strings, faster
    /// bows and bows nearer the bridge more); velocity, CC1 and pressure scale it. A new
    /// stroke starts at its attack force ([`PerformerConfig::attack`]) and moves to it.
    pub bow_force_n: f64,
    /// Base bow speed, m/s, at key velocity 0.5; CC2/CC11 scale it.
    pub bow_speed_mps: f64,
    /// Base bow position β; CC74 / timbre move it around this.
    pub beta: f64,
    /// Unbowed strings ring (true) or are damped (false).
    pub sympathetic: bool,
    /// 0..=1: how fast a released stopped note is damped by the finger
    /// (× [`PerformerConfig::max_finger_damping_per_s`]).
    pub finger_damping: f64,
    /// Output gain, dB (applied by the player after the output stage).
    pub gain_db: f64,
    /// Dynamics mode (issue 15): one controller drives speed, force and β together
    /// ([`dynamics`](super::dynamics)); off by default (the separate CC mappings).
    pub dynamics: DynamicsMode,
    /// Spiccato and tremolo stroke rates ([`articulation`](super::articulation)), read at
    /// each note on.
    pub stroke_rates: StrokeRates,
}

impl Default for LiveControls {
    fn default() -> Self {
        Self {
            bow_force_n: 2.0,
            bow_speed_mps: 0.1,
            beta: 0.1,
            sympathetic: true,
            finger_damping: 0.3,
            gain_db: 0.0,
            dynamics: DynamicsMode::Off,
            stroke_rates: StrokeRates::default(),
        }
    }
}

/// How channels map to notes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChannelMode {
    /// Every channel is an ordinary MIDI channel: its controllers apply to its own notes.
    #[default]
    Omni,
    /// MIDI channels 1–4 (0–3) force the string (channel 1 = the lowest string); other
    /// channels choose as [`ChannelMode::Omni`].
    StringPerChannel,
    /// MPE lower zone: channel 1 (0) is the master, channels 2–16 members, one note each;
    /// member pitch bend uses [`PerformerConfig::mpe_bend_range_semitones`], master pitch
    /// bend [`PerformerConfig::bend_range_semitones`] for every note; CC1/CC2/CC11 come
    /// from the master channel, pressure and CC74 from the note's member channel.
    Mpe,
}

/// MIDI and expression mapping choices (fixed at prepare time; every default documented in
/// `docs/performer.md`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerformerConfig {
    /// Channel handling.
    pub channel_mode: ChannelMode,
    /// Notes starting within this time of a held note on the chosen string are a chord
    /// (double stop: another string); later ones are legato (finger moves), s.
    pub chord_window_s: f64,
    /// Finger glide of a legato note, s.
    pub legato_glide_s: f64,
    /// Pitch-bend range of an ordinary (or MPE master) channel, semitones.
    pub bend_range_semitones: f64,
    /// Pitch-bend range of an MPE member channel, semitones.
    pub mpe_bend_range_semitones: f64,
    /// Highest note a lower string takes over when the natural string is busy, semitones
    /// above its open pitch.
    pub max_reach_semitones: f64,
    /// How a new stroke starts ([`super::mapping::plan_attack`]): by default a light, quick start
    /// (the bow placed with 0.2 F_max, up to speed in 2–4 ms, its weight rising to the
    /// sustained force after 1.5 periods; [`AttackShape`] gives the measurements).
    pub attack: AttackShape,
    /// The friction curve the attack force is computed with (§7.4): the engine's
    /// (`Player` sets it from `EngineConfig::friction`).
    pub friction_curve: FrictionCurve,
    /// Bow lift at note off (force ramps to zero), s.
    pub lift_s: f64,
    /// Smoothing time constant of the live controls and of every expression controller, s.
    pub smoothing_s: f64,
    /// Playable β range CC74 / timbre may move β in.
    pub beta_range: (f64, f64),
    /// Largest bow force the performer asks for, N.
    pub max_force_n: f64,
    /// Finger damping at [`LiveControls::finger_damping`] = 1, 1/s.
    pub max_finger_damping_per_s: f64,
    /// Damping of strings not sounding a note with sympathetic strings off, 1/s.
    pub sympathetic_off_damping_per_s: f64,
}

impl Default for PerformerConfig {
    fn default() -> Self {
        Self {
            channel_mode: ChannelMode::Omni,
            chord_window_s: 0.03,
            legato_glide_s: 0.004,
            bend_range_semitones: 2.0,
            mpe_bend_range_semitones: 48.0,
            max_reach_semitones: 24.0,
            attack: AttackShape {
                place_s: 0.001,
                accel_s: (0.004, 0.002),
                force_fraction: (0.2, 0.2),
                hold_periods: 1.5,
                relax_s: 0.08,
            },
            friction_curve: FrictionCurve::FC_H,
            lift_s: 0.03,
            smoothing_s: 0.02,
            beta_range: (0.02, 0.3),
            max_force_n: 15.0,
            max_finger_damping_per_s: 100.0,
            sympathetic_off_damping_per_s: 40.0,
        }
    }
}
