//! Notes on and off: keyswitches, the string a note is given (and its harmonic), legato
//! finger moves, plucks and new strokes with their attack (docs/performer.md; §5.3
//! "changing the note", §7.5 attacks).

use super::articulation::{self, Articulation, StrokeShape, col_legno_strike};
use super::dynamics::DynamicsMode;
use super::harmonics::{self, HarmonicMode};
use super::mapping::{max_bow_force_n, pizz_pluck, plan_attack, velocity_speed_factor};
use super::voice::{HeldKey, NoteExpression, Stroke, Voice};
use super::{
    ChannelMode, KEYSWITCH_ARCO, KEYSWITCH_PIZZ, OPEN_TOLERANCE_CENTS, Performer, finite_or,
    reaches_open,
};
use crate::controls::MAX_STRINGS;

impl Performer {
    /// The voice sounding the note addressed by id or (channel, key) as its newest key.
    pub(super) fn voice_of(
        &mut self,
        channel: u8,
        key: u8,
        note_id: Option<i32>,
    ) -> Option<&mut Voice> {
        self.voices[..self.num_strings].iter_mut().find(|v| {
            v.current()
                .is_some_and(|h| h.matches(channel, key, note_id))
        })
    }

    /// Whether `freq_hz` is at or above the open pitch of string `i`.
    fn reaches(&self, i: usize, freq_hz: f64) -> bool {
        reaches_open(self.strings[i].open_hz, freq_hz)
    }

    /// Choose the string for a note: `(string, legato)`, or `None` (not playable).
    ///
    /// Forced (score string, or channel 1–4 in [`ChannelMode::StringPerChannel`]): that
    /// string, legato if it holds a note. Otherwise the highest string whose open pitch is
    /// at or below the note; if it holds a note that started less than the chord window
    /// ago (a chord), the next lower free string that reaches the note; if it holds an
    /// older note, legato on it (also the fallback when no lower string is free).
    fn choose_string(
        &self,
        freq_hz: f64,
        channel: u8,
        forced: Option<u8>,
        t_s: f64,
    ) -> Option<(usize, bool)> {
        let n = self.num_strings;
        let forced = forced
            .map(usize::from)
            .or((self.config.channel_mode == ChannelMode::StringPerChannel
                && usize::from(channel) < n)
                .then_some(usize::from(channel)));
        if let Some(i) = forced {
            return (i < n && self.reaches(i, freq_hz)).then(|| (i, self.voices[i].is_held()));
        }
        let natural = (0..n).rev().find(|&i| self.reaches(i, freq_hz))?;
        let v = &self.voices[natural];
        let Some(held) = v.current() else {
            return Some((natural, false));
        };
        if t_s - held.start_s >= self.config.chord_window_s {
            return Some((natural, true));
        }
        let reach = self.config.max_reach_semitones / 12.0;
        (0..natural)
            .rev()
            .find(|&i| {
                !self.voices[i].is_held() && freq_hz <= self.strings[i].open_hz * reach.exp2()
            })
            .map(|i| (i, false))
            .or(Some((natural, true)))
    }

    /// A note on: a keyswitch changes the playing mode; any other key takes the string the
    /// note is given, with a legato finger move, a pluck or a new stroke.
    pub(super) fn note_on(
        &mut self,
        channel: u8,
        key: u8,
        velocity: f64,
        note_id: Option<i32>,
        forced: Option<u8>,
        t_s: f64,
    ) {
        if self.keyswitch(key) {
            return;
        }
        let velocity = finite_or(velocity, 0.5).clamp(0.0, 1.0);
        let Some(freq) = self.note_hz(key) else {
            return; // unmapped by the Scala mapping
        };
        // A harmonic: the string, the stopped pitch and the touch (`harmonics`).
        let (choice, touch) = self.harmonic_choice(freq, channel, forced, t_s);
        let Some((i, legato, freq)) = choice else {
            return;
        };
        self.pitch.touches[i] = touch;
        let finger_hz = stopped_finger_hz(freq, self.strings[i].open_hz);
        self.pitch.notes += 1;
        if !(legato && !self.pizz && matches!(self.voices[i].stroke, Stroke::Bowing { .. })) {
            let amount = self.vibrato_amount(i, channel);
            self.pitch.vibratos[i].start(t_s, self.pitch.notes, amount);
        }
        let held = HeldKey {
            channel,
            key,
            note_id,
            start_s: t_s,
        };
        let strike = self.pizz || self.articulation == Articulation::ColLegno;
        if self.take_voice(i, held, legato, finger_hz, t_s) {
            return;
        }
        if strike {
            self.strike(i, velocity);
        } else {
            self.start_stroke(i, velocity, finger_hz, t_s);
        }
    }

    /// Apply the keyswitch `key` (arco, pizzicato, a harmonic mode, an articulation);
    /// `false` if `key` is not a keyswitch.
    fn keyswitch(&mut self, key: u8) -> bool {
        match key {
            KEYSWITCH_ARCO => {
                self.pizz = false;
                self.articulation = Articulation::Detache;
                return true;
            }
            KEYSWITCH_PIZZ => {
                self.pizz = true;
                return true;
            }
            _ => {}
        }
        if let Some(mode) = harmonics::keyswitch(key) {
            self.pitch.harmonics = mode;
            return true;
        }
        if let Some(articulation) = Articulation::from_keyswitch(key) {
            if let Some(a) = articulation {
                self.pizz = false;
                self.articulation = a;
            }
            return true;
        }
        false
    }

    /// String `i`'s voice takes the key `held`, stopped at `finger_hz` (0: open). Legato
    /// (`legato` onto a bowing stroke, or a legato articulation's note while the bow still
    /// lifts): the finger glides and the stroke goes on, `true`. Otherwise the finger jumps
    /// and the bow turns for a new stroke or a strike, `false`.
    fn take_voice(
        &mut self,
        i: usize,
        held: HeldKey,
        legato: bool,
        finger_hz: f64,
        t_s: f64,
    ) -> bool {
        let open = self.strings[i].open_hz;
        let glide = self.config.legato_glide_s;
        let articulation = self.articulation;
        let strike = self.pizz || articulation == Articulation::ColLegno;
        let v = &mut self.voices[i];
        v.expression = NoteExpression::default();
        v.released_s = None;
        // A new note takes the string from a note the pedal holds (the finger moves).
        v.pedal = None;
        // Legato articulation: a note while the bow still lifts is slurred onto it.
        let slur =
            articulation == Articulation::Legato && matches!(v.stroke, Stroke::Lifting { .. });
        if !strike && ((legato && matches!(v.stroke, Stroke::Bowing { .. })) || slur) {
            // Legato: move the finger, keep the stroke (a lifting bow comes back down).
            v.push_key(held);
            v.finger.glide_to(finger_hz, t_s, glide, open);
            if slur {
                v.stroke = Stroke::resumed();
            }
            return true;
        }
        v.articulation = articulation;
        v.num_held = 0;
        v.push_key(held);
        v.finger.jump_to(finger_hz);
        v.direction = -v.direction;
        false
    }

    /// A pizzicato pluck, or col legno battuto: the stick strikes at the bowing point.
    fn strike(&mut self, i: usize, velocity: f64) {
        self.voices[i].stroke = Stroke::Pizz;
        let z0 = self.strings[i].z0_kg_s;
        self.plucks[i] = Some(if self.pizz {
            pizz_pluck(velocity, z0)
        } else {
            col_legno_strike(velocity, z0, self.expression_target(i).beta)
        });
    }

    /// A new stroke on string `i` stopped at `finger_hz` (0: open): the velocity sets its
    /// speed (in dynamics mode only its attack), and the expression starts at its target
    /// (the bow is off, no click).
    fn start_stroke(&mut self, i: usize, velocity: f64, finger_hz: f64, t_s: f64) {
        let open = self.strings[i].open_hz;
        let articulation = self.articulation;
        self.voices[i].speed_factor = match self.live.dynamics {
            DynamicsMode::Off => velocity_speed_factor(velocity),
            _ => 1.0,
        };
        let target = self.expression_target(i);
        self.smoothed[i] = target;
        let sustain_n = target.force_n;
        // The attack force: placed in the Schelleng window of this note's bowing (§7.1
        // Eq. 4 at the stroke's target speed and β).
        let max_n = max_bow_force_n(
            &self.config.friction_curve,
            target.speed_mps,
            self.strings[i].z0_kg_s,
            target.beta,
        );
        let sounding_hz = if finger_hz > 0.0 { finger_hz } else { open };
        let mut plan = plan_attack(&self.config.attack, velocity, max_n, 1.0 / sounding_hz);
        let shape = StrokeShape::for_articulation(articulation, &self.live.stroke_rates);
        articulation::shape_attack(articulation, &mut plan, max_n, sustain_n);
        let attack_n = plan.force_n.min(self.config.max_force_n);
        let attack_factor = if sustain_n > 0.0 {
            attack_n / sustain_n
        } else {
            1.0
        };
        self.voices[i].stroke = Stroke::Bowing {
            start_s: t_s,
            place_s: plan.place_s,
            accel_s: plan.accel_s,
            attack_factor,
            attack_hold_s: plan.hold_s,
            attack_relax_s: plan.relax_s,
            shape,
        };
    }

    pub(super) fn note_off(&mut self, channel: u8, key: u8, note_id: Option<i32>, t_s: f64) {
        for i in 0..self.num_strings {
            let (found, newest) = self.voices[i].remove_key(channel, key, note_id);
            if !found {
                continue;
            }
            if newest {
                let open = self.strings[i].open_hz;
                let glide = self.config.legato_glide_s;
                if let Some(&back) = self.voices[i].current() {
                    // Legato back to the key still held (trill, mono legato).
                    let f = self.note_hz(back.key).unwrap_or(open);
                    let to = stopped_finger_hz(f, open);
                    self.voices[i].finger.glide_to(to, t_s, glide, open);
                } else {
                    self.release(i, t_s);
                    self.hold_if_pedal(i, channel);
                }
            }
            return;
        }
    }

    /// The string stops sounding its note: the bow lifts (the string rings).
    pub(super) fn release(&mut self, i: usize, t_s: f64) {
        let (force, speed) = self.bow_now(i, t_s);
        let v = &mut self.voices[i];
        match v.stroke {
            Stroke::Bowing { .. } => {
                v.stroke = Stroke::Lifting {
                    start_s: t_s,
                    force_n: force,
                    speed_mps: speed,
                };
                v.released_s = Some(t_s + self.config.lift_s);
            }
            Stroke::Pizz => {
                v.stroke = Stroke::Idle;
                v.released_s = Some(t_s);
            }
            Stroke::Lifting { .. } | Stroke::Idle => {}
        }
    }

    /// The string, legato flag and stopped pitch of a note of `freq_hz` in the current
    /// harmonic mode, and the touch (`harmonics`): ordinary notes as
    /// [`Self::choose_string`] gives them; a natural harmonic on the open string it is a
    /// harmonic of (falling back to an artificial one); an artificial harmonic stopped two
    /// octaves below, touched a fourth above the finger.
    fn harmonic_choice(
        &self,
        freq_hz: f64,
        channel: u8,
        forced: Option<u8>,
        t_s: f64,
    ) -> (Option<(usize, bool, f64)>, Option<f64>) {
        let ordinary = || {
            (
                self.choose_string(freq_hz, channel, forced, t_s)
                    .map(|(i, l)| (i, l, freq_hz)),
                None,
            )
        };
        let mut mode = self.pitch.harmonics;
        if mode == HarmonicMode::Natural {
            let mut open = [0.0; MAX_STRINGS];
            for (o, s) in open.iter_mut().zip(&self.strings[..self.num_strings]) {
                *o = s.open_hz;
            }
            let only = forced.map(usize::from);
            match harmonics::natural(freq_hz, &open[..self.num_strings], only) {
                Some((i, n)) => {
                    let legato = self.voices[i].is_held()
                        && t_s - self.voices[i].current().map_or(t_s, |h| h.start_s)
                            >= self.config.chord_window_s;
                    return (Some((i, legato, open[i])), Some(1.0 / f64::from(n)));
                }
                None => mode = HarmonicMode::Artificial,
            }
        }
        if mode == HarmonicMode::Artificial {
            let n = f64::from(harmonics::ARTIFICIAL_HARMONIC);
            let stopped = freq_hz / n;
            if let Some((i, legato)) = self.choose_string(stopped, channel, forced, t_s) {
                return (Some((i, legato, stopped)), Some(1.0 / n));
            }
        }
        ordinary()
    }
}

/// The finger's pitch for a note of `freq_hz` on a string open at `open_hz`: 0 (the finger
/// lifts) on the open string, within [`OPEN_TOLERANCE_CENTS`] above it.
fn stopped_finger_hz(freq_hz: f64, open_hz: f64) -> f64 {
    if freq_hz <= open_hz * (OPEN_TOLERANCE_CENTS / 1200.0).exp2() {
        0.0
    } else {
        freq_hz
    }
}
