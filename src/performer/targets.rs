//! What the performer sends each sub-block: the sustained bowing targets of the
//! expression (controllers, dynamics, articulation, level correction), smoothed, the
//! stroke's bow force and speed, the finger's damping, and the pitch with bend, vibrato
//! and the finger correction (docs/performer.md).

use super::dynamics;
use super::harmonics;
use super::mapping::{
    breath_speed_factor, cc1_force_factor, pressure_force_factor, timbre_beta, window_force_scale,
};
use super::vibrato::VibratoSource;
use super::voice::Stroke;
use super::{ChannelMode, NUM_CHANNELS, Performer, Smoothed, finite_or};
use crate::controls::{BowControls, StringControls};

impl Performer {
    /// Bow force and speed of string `i` at `t_s` with the current smoothed expression.
    pub(super) fn bow_now(&mut self, i: usize, t_s: f64) -> (f64, f64) {
        let s = self.smoothed[i];
        let lift = self.config.lift_s;
        let (f, v) = self.voices[i].bow_at(t_s, s.force_n, s.speed_mps, lift);
        (f.min(self.config.max_force_n), v)
    }

    /// The sustained bowing targets of string `i`: the live base values × the stroke's
    /// velocity speed factor × the controllers, the speed evened by the note's level
    /// correction ([`NoteLevels`]), and the force placed in Schelleng's window of that
    /// speed and β ([`mapping::window_force_scale`]).
    pub(super) fn expression_target(&self, i: usize) -> Smoothed {
        let v = &self.voices[i];
        let ch = v
            .current()
            .map_or(0, |h| usize::from(h.channel) % NUM_CHANNELS);
        let own = &self.channels[ch];
        let zone = if self.config.channel_mode == ChannelMode::Mpe {
            &self.channels[0]
        } else {
            own
        };
        let mut pressure = own.pressure.max(v.expression.pressure);
        let mut cc1 = zone.cc1;
        // A controller driving the vibrato no longer moves the force (`vibrato`).
        match self.pitch.vibrato.source {
            VibratoSource::Parameter => {}
            VibratoSource::ModWheel => cc1 = 0.5,
            VibratoSource::Pressure => pressure = 0.0,
        }
        let timbre = v.expression.timbre.unwrap_or(own.cc74);
        let live = &self.live;
        let semitones = v.current().map_or(0.0, |h| {
            let f = self.note_hz(h.key).unwrap_or(self.strings[i].open_hz);
            12.0 * (f / self.strings[i].open_hz).log2()
        });
        // The articulation's sustained bowing (détaché: × 1).
        let art = v.articulation.sustain();
        let level = self.levels.factor(i, semitones);
        if let Some(d) = dynamics::dynamic_of(live.dynamics, cc1, zone.cc2, zone.cc11, pressure) {
            return self.dynamics_target(i, d, timbre, level, art);
        }
        let speed = finite_or(live.bow_speed_mps, 0.0).abs()
            * breath_speed_factor(zone.breath)
            * v.speed_factor
            * level
            * art.speed_factor;
        let beta = timbre_beta(
            finite_or(live.beta, 0.1) * art.beta_factor,
            timbre,
            self.config.beta_range,
        );
        let force = finite_or(live.bow_force_n, 0.0).max(0.0)
            * window_force_scale(
                &self.config.friction_curve,
                speed,
                self.strings[i].z0_kg_s,
                beta,
            )
            * cc1_force_factor(cc1)
            * pressure_force_factor(pressure)
            * art.force_factor
            * self.harmonic_force_factor(i);
        Smoothed {
            force_n: force.min(self.config.max_force_n),
            speed_mps: speed,
            beta,
        }
    }

    /// The vibrato amount (0..=1) of string `i`'s note on `channel` from the source
    /// controller ([`VibratoSource`]; MPE: CC1 from the master channel, pressure the
    /// note's own).
    pub(super) fn vibrato_amount(&self, i: usize, channel: u8) -> f64 {
        let ch = usize::from(channel) % NUM_CHANNELS;
        match self.pitch.vibrato.source {
            VibratoSource::Parameter => 1.0,
            VibratoSource::ModWheel => {
                let zone = if self.config.channel_mode == ChannelMode::Mpe {
                    0
                } else {
                    ch
                };
                self.pitch.mod_wheel[zone]
            }
            VibratoSource::Pressure => self.channels[ch]
                .pressure
                .max(self.voices[i].expression.pressure),
        }
    }

    /// The bow force factor of a harmonic on string `i` (a light bow over a touched string,
    /// [`harmonics::HARMONIC_FORCE_FACTOR`]); 1 without a touch.
    pub(super) fn harmonic_force_factor(&self, i: usize) -> f64 {
        if self.pitch.touches[i].is_some() {
            harmonics::HARMONIC_FORCE_FACTOR
        } else {
            1.0
        }
    }

    /// Pitch bend and tuning of string `i`'s note, semitones.
    fn bend_semitones(&self, i: usize) -> f64 {
        let v = &self.voices[i];
        let Some(h) = v.current() else {
            return 0.0;
        };
        let ch = usize::from(h.channel) % NUM_CHANNELS;
        let bend = match self.config.channel_mode {
            ChannelMode::Mpe if ch != 0 => {
                self.channels[ch].bend * self.config.mpe_bend_range_semitones
                    + self.channels[0].bend * self.config.bend_range_semitones
            }
            _ => self.channels[ch].bend * self.config.bend_range_semitones,
        };
        bend + v.expression.tuning_semitones
    }

    /// The control targets at `t_s` (s, non-decreasing): the player calls this once per
    /// sub-block, for the sub-block's last sample.
    pub fn controls_at(&mut self, t_s: f64) -> BowControls {
        let dt = (t_s - self.last_t_s).max(0.0);
        self.last_t_s = self.last_t_s.max(t_s);
        let tau = self.config.smoothing_s;
        let alpha = if tau > 0.0 {
            1.0 - (-dt / tau).exp()
        } else {
            1.0
        };
        let mut c = BowControls::default();
        let finger_rate =
            self.live.finger_damping.clamp(0.0, 1.0) * self.config.max_finger_damping_per_s;
        for i in 0..self.num_strings {
            c.strings[i] = self.string_controls(i, t_s, alpha, finger_rate);
        }
        c
    }

    /// String `i`'s targets at `t_s`: the expression smoothed by `alpha` (the one-pole
    /// step of this call), the stroke's bow force and speed, the finger's damping
    /// (`finger_rate`, 1/s, after a stopped note's release) and the pitch.
    fn string_controls(
        &mut self,
        i: usize,
        t_s: f64,
        alpha: f64,
        finger_rate: f64,
    ) -> StringControls {
        let target = self.expression_target(i);
        let s = &mut self.smoothed[i];
        s.force_n += alpha * (target.force_n - s.force_n);
        s.speed_mps += alpha * (target.speed_mps - s.speed_mps);
        s.beta += alpha * (target.beta - s.beta);
        let (force, speed) = self.bow_now(i, t_s);
        let (damping, sounding) = self.damping(i, t_s, finger_rate);
        let finger = self.voices[i].finger.pitch_at(t_s, self.strings[i].open_hz);
        // A touch (harmonic) lasts while the note does.
        if !sounding {
            self.pitch.touches[i] = None;
        }
        StringControls {
            pitch_hz: self.pitch_target(i, t_s, finger, sounding, alpha),
            bow_force_n: force,
            bow_speed_mps: speed,
            beta: self.smoothed[i].beta,
            damping_per_s: damping,
        }
    }

    /// String `i`'s damping at `t_s`, 1/s, and whether its note still sounds (held,
    /// lifting or held by the pedal). A released stopped note: the finger damps it at
    /// `finger_rate`, then lifts once it is 60 dB down (the string is open again and
    /// rings sympathetically); a silent string is damped when sympathetic resonance is off.
    fn damping(&mut self, i: usize, t_s: f64, finger_rate: f64) -> (f64, bool) {
        let v = &mut self.voices[i];
        let mut damping = 0.0;
        // (Not while the sustain pedal holds it: the finger stays.)
        if let Some(released) = v.released_s
            && t_s >= released
            && v.finger.to_hz > 0.0
            && v.pedal.is_none()
        {
            if finger_rate > 0.0 && t_s - released > 1000f64.ln() / finger_rate {
                v.finger.jump_to(0.0);
                v.released_s = None;
            } else {
                damping = finger_rate;
            }
        }
        let sounding =
            v.is_held() || matches!(v.stroke, Stroke::Lifting { .. }) || v.pedal.is_some();
        if !self.live.sympathetic && !sounding {
            damping = damping.max(self.config.sympathetic_off_damping_per_s);
        }
        (damping, sounding)
    }

    /// String `i`'s pitch target at `t_s`, Hz (0: open, finger off), from the finger's
    /// pitch `finger` (0: open), the note's bend and its vibrato (smoothed by `alpha`;
    /// `sounding`: the note still sounds).
    fn pitch_target(&mut self, i: usize, t_s: f64, finger: f64, sounding: bool, alpha: f64) -> f64 {
        let open = self.strings[i].open_hz;
        let bend = self.bend_semitones(i);
        let channel = self.voices[i].current().map_or(0, |h| h.channel);
        // Vibrato: the finger rocks, the stopped length moves (`vibrato`), as long as
        // it stops the string (also while a released note is damped, so the pitch
        // never jumps back at note off); an open string only when asked, while its
        // note sounds.
        let vib = self.pitch.vibrato;
        let vib_cents = if finger > 0.0 || (sounding && vib.open_strings) {
            let amount = self.vibrato_amount(i, channel);
            self.pitch.vibratos[i].cents_at(&vib, t_s, amount, alpha)
        } else {
            0.0
        };
        // The finger (or the open string, tuned by its pegs) lowered by the bowed
        // sharpening measured at that position (`tuning`); exactly the open pitch
        // without a correction or bend.
        let base = if finger > 0.0 { finger } else { open };
        let semitones = 12.0 * (base / open).log2() + bend;
        let correction = self.tuning.offset_cents(i, semitones) / 100.0;
        let tuned_open = open != self.strings[i].nominal_hz;
        let shift = bend - correction + vib_cents / 100.0;
        if finger > 0.0 || shift != 0.0 || tuned_open {
            base * (shift / 12.0).exp2()
        } else {
            0.0 // open, finger off
        }
    }
}
