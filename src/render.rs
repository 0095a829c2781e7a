//! The offline renderer, split by what it renders; every path ends in the same
//! [`END_FADE_S`] raised-cosine fade ([`EndFade`]), so no render ends in a click, and
//! streams: each finished block goes to its output as soon as it is computed, so memory
//! does not grow with the duration (`rosin render` writes its files this way; the fade is
//! applied in the stream, the end being known in advance).
//!
//! - **A research score** (one with `[controls]`; `render/research.rs`): its lanes are the
//!   bowing and go straight to the same [`crate::engine::Engine::process`] the plugin
//!   calls, mono bridge force and the probes: [`render_to`] streams to a [`RenderOutput`],
//!   [`render`] collects in memory. Its notes sound their written pitch
//!   ([`written_pitch`]).
//! - **A performance** (`render/performance.rs`): a `(time_s, Event)` list played by a
//!   [`PerformanceSink`] (the `Player`: performer, engine and output stage) to stereo
//!   audio in blocks of at most [`PERFORMANCE_BLOCK`] samples: [`render_performance_to`]
//!   streams to a [`PerformanceOutput`], [`render_performance`] collects in memory.
//! - **A performed score** (no `[controls]`) is a performance: its events are
//!   [`crate::score::performance_events`], its setup [`PerformanceSetup::from_score`].
//! - **A MIDI file** is a performance too: its events are
//!   [`crate::midi_file::read_smf`]'s, its setup built from `rosin render`'s flags
//!   ([`crate::score::InstrumentSpec::musician`]).
//!
//! The renderer is a core function (ARCHITECTURE.md), so the tests call exactly what the
//! standalone calls.

use crate::engine::Probe;

mod performance;
mod research;
pub mod written_pitch;

pub use research::{
    RENDER_BLOCK, RenderInfo, RenderOutput, Rendered, engine_config, render, render_to,
};

pub use performance::{
    PERFORMANCE_BLOCK, PerformanceInfo, PerformanceOutput, PerformanceSetup, PerformanceSink,
    RenderedPerformance, event_sample, performance_samples, render_performance,
    render_performance_to,
};

/// Length of the raised-cosine fade that ends every offline render, s `[ENG]`: 50 ms turns
/// the cut at the end into a smooth release (no click: the fade's spectrum falls off like
/// a 20 Hz-wide window's), short enough to leave a ringing tail's sound alone.
pub const END_FADE_S: f64 = 0.05;

/// The end fade of a render of known length, applied block by block as the render streams
/// out: the last [`END_FADE_S`] (all of a shorter render) are multiplied by the raised
/// cosine w_k = ½(1 + cos(π (k + 1)/N)), k = 0..N − 1, which falls smoothly from 1 and
/// makes the last sample exactly 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EndFade {
    /// First faded sample.
    start: usize,
    /// Faded samples, N.
    len: usize,
}

impl EndFade {
    /// The fade of a render of `total_samples` at `sample_rate_hz`.
    pub fn new(total_samples: usize, sample_rate_hz: f64) -> Self {
        let len = ((END_FADE_S * sample_rate_hz).round() as usize).min(total_samples);
        Self {
            start: total_samples - len,
            len,
        }
    }

    /// Fade `block`, whose first sample is sample `first` of the render.
    pub fn apply(&self, first: usize, block: &mut [f32]) {
        let from = self.start.max(first);
        for i in from..first + block.len() {
            let k = i - self.start;
            let w = 0.5 * (1.0 + (std::f64::consts::PI * (k + 1) as f64 / self.len as f64).cos());
            let x = &mut block[i - first];
            *x = (f64::from(*x) * w) as f32;
        }
    }
}

/// Fade the end of a whole signal out ([`EndFade`] over all of `samples`).
pub fn fade_out_end(samples: &mut [f32], sample_rate_hz: f64) {
    EndFade::new(samples.len(), sample_rate_hz).apply(0, samples);
}

/// Probe channels at the audio rate, one entry per output sample.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Probes {
    /// Force of the strings on the bridge, N.
    pub bridge_force_n: Vec<f64>,
    /// Bow-point string velocity v of the bowed string, m/s.
    pub bow_point_velocity_mps: Vec<f64>,
    /// Friction force f of the bow on the bowed string, N.
    pub friction_force_n: Vec<f64>,
    /// Stick state of the bowed string.
    pub stuck: Vec<bool>,
    /// Contact temperature rise, K; `None` where the friction law has no thermal model (a
    /// friction curve).
    pub temperature_k: Vec<Option<f64>>,
}

impl Probes {
    /// Append one block of probes.
    pub fn extend_from(&mut self, probes: &[Probe]) {
        self.bridge_force_n
            .extend(probes.iter().map(|p| p.bridge_force_n));
        self.bow_point_velocity_mps
            .extend(probes.iter().map(|p| p.bow_point_velocity_mps));
        self.friction_force_n
            .extend(probes.iter().map(|p| p.friction_force_n));
        self.stuck.extend(probes.iter().map(|p| p.stuck));
        self.temperature_k
            .extend(probes.iter().map(|p| p.temperature_k));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fade applied block by block, in blocks of any length, is the fade of the whole.
    #[test]
    fn end_fade_in_blocks_is_the_whole_fade() {
        let rate = 8_000.0;
        let signal: Vec<f32> = (0..1_000).map(|i| (i as f32 * 0.1).sin()).collect();
        let mut whole = signal.clone();
        fade_out_end(&mut whole, rate);
        let fade = EndFade::new(signal.len(), rate);
        let mut streamed = signal.clone();
        let mut first = 0;
        for len in [7, 1, 333, 500, 159].iter().cycle() {
            let end = (first + len).min(streamed.len());
            fade.apply(first, &mut streamed[first..end]);
            first = end;
            if first == streamed.len() {
                break;
            }
        }
        assert_eq!(streamed, whole);
        assert_eq!(whole[999], 0.0);
        assert_eq!(whole[..600], signal[..600]); // 50 ms at 8 kHz: the last 400 samples
        assert_ne!(whole[600], signal[600]);
    }
}
