//! The files of `rosin render`, written as the render streams out: the WAV through
//! `hound` (samples appended as they come, the header finalised at the end), the probe CSV
//! through a `BufWriter`, both at temporaries renamed into place only when everything is
//! written ([`crate::io::output`]). Memory does not grow with the duration: `--normalize`
//! scales the finished WAV in place, in bounded chunks, with the peak measured on the way.

use crate::io::output::{PendingFile, committing};
use anyhow::{Context, Result, bail};
use rosin::engine::Probe;
use rosin::render::{EndFade, PerformanceOutput, RenderOutput};
use std::fs::File;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Peak level of `--normalize`: −1 dBFS = 10^(−1/20).
pub const NORMALIZE_PEAK: f32 = 0.891_250_94;

/// The probe CSV header (one column per probe channel, after the time; docs/score-format.md
/// "Probe channels"). `string_velocity_at_bow_mps` is the string's velocity at the bow
/// point, not the bow's speed; `temperature_k` is empty when the friction law has no
/// thermal model.
pub const PROBES_HEADER: &str =
    "time_s,bridge_force_n,string_velocity_at_bow_mps,friction_force_n,stuck,temperature_k";

/// Samples scaled per read/write by the in-place normalisation.
const NORMALIZE_CHUNK: usize = 16_384;

/// A 32-bit float WAV being written.
struct WavStream {
    path: PathBuf,
    pending: PendingFile,
    wav: hound::WavWriter<BufWriter<File>>,
    /// Largest magnitude written.
    peak: f32,
}

impl WavStream {
    fn create(path: &Path, channels: u16, sample_rate: u32) -> Result<Self> {
        let (pending, writer) = PendingFile::create(path)?;
        let spec = hound::WavSpec {
            channels,
            sample_rate,
            bits_per_sample: 32,
            sample_format: hound::SampleFormat::Float,
        };
        let wav = hound::WavWriter::new(writer, spec)
            .with_context(|| format!("cannot write the WAV `{}`", path.display()))?;
        Ok(Self {
            path: path.to_path_buf(),
            pending,
            wav,
            peak: 0.0,
        })
    }

    fn write(&mut self, x: f32) -> Result<()> {
        self.peak = self.peak.max(x.abs());
        self.wav
            .write_sample(x)
            .with_context(|| format!("cannot write the WAV `{}`", self.path.display()))
    }

    /// Finalise the header and, with `normalize`, scale the samples so that the peak is
    /// [`NORMALIZE_PEAK`] (silence stays silent). Returns the file to commit and its peak.
    fn finish(self, normalize: bool) -> Result<(PendingFile, f32)> {
        let context = || format!("cannot write the WAV `{}`", self.path.display());
        self.wav.finalize().with_context(context)?;
        let mut peak = self.peak;
        if normalize && peak > 0.0 {
            let gain = NORMALIZE_PEAK / peak;
            let temp = self.pending.temp_path().expect("not yet committed");
            scale_in_place(temp, gain).with_context(context)?;
            peak *= gain;
        }
        Ok((self.pending, peak))
    }
}

/// Multiply every sample of the 32-bit float WAV at `path` by `gain`, chunk by chunk.
fn scale_in_place(path: &Path, gain: f32) -> Result<()> {
    let file = File::options().read(true).write(true).open(path)?;
    // The reader stops at the start of the samples: that is where they are scaled.
    let reader = hound::WavReader::new(std::io::BufReader::new(file))?;
    let data_bytes = u64::from(reader.len()) * 4;
    let mut buffered = reader.into_inner();
    let mut at = buffered.stream_position()?;
    let mut file = buffered.into_inner();
    let end = at + data_bytes;
    let mut buf = vec![0u8; NORMALIZE_CHUNK * 4];
    while at < end {
        let n = ((end - at) as usize).min(buf.len());
        let chunk = &mut buf[..n];
        file.seek(SeekFrom::Start(at))?;
        file.read_exact(chunk)?;
        for b in chunk.chunks_exact_mut(4) {
            let x = f32::from_le_bytes([b[0], b[1], b[2], b[3]]) * gain;
            b.copy_from_slice(&x.to_le_bytes());
        }
        file.seek(SeekFrom::Start(at))?;
        file.write_all(chunk)?;
        at += n as u64;
    }
    Ok(())
}

/// The probe CSV being written: one row per audio sample, times to the nanosecond, the
/// values in Rust's shortest round-trip form.
struct ProbeStream {
    path: PathBuf,
    pending: PendingFile,
    w: BufWriter<File>,
    sample_rate_hz: f64,
}

impl ProbeStream {
    fn create(path: &Path, sample_rate_hz: f64) -> Result<Self> {
        let (pending, mut w) = PendingFile::create(path)?;
        writeln!(w, "{PROBES_HEADER}")
            .with_context(|| format!("cannot write the probes `{}`", path.display()))?;
        Ok(Self {
            path: path.to_path_buf(),
            pending,
            w,
            sample_rate_hz,
        })
    }

    fn write(&mut self, first: usize, probes: &[Probe]) -> Result<()> {
        let dt = 1.0 / self.sample_rate_hz;
        for (i, p) in (first..).zip(probes) {
            writeln!(
                self.w,
                "{:.9},{},{},{},{},{}",
                i as f64 * dt,
                p.bridge_force_n,
                p.bow_point_velocity_mps,
                p.friction_force_n,
                if p.stuck { "1" } else { "0" },
                Blank(p.temperature_k),
            )
            .with_context(|| format!("cannot write the probes `{}`", self.path.display()))?;
        }
        Ok(())
    }
}

/// An optional value written as itself, or as an empty CSV field when `None`.
struct Blank(Option<f64>);

impl std::fmt::Display for Blank {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            Some(x) => write!(f, "{x}"),
            None => Ok(()),
        }
    }
}

/// The outputs of one render: the WAV (mono or stereo) and, if asked for, the probes.
/// Dropped unfinished (an error), it leaves nothing behind.
pub struct RenderFiles {
    wav: WavStream,
    probes: Option<ProbeStream>,
    /// The end fade, for performances (a research render comes faded).
    fade: Option<EndFade>,
    /// Faded copies of a performance block.
    scratch: [Vec<f32>; 2],
}

impl RenderFiles {
    /// Create the temporaries: `wav` with `channels` at `sample_rate`, `probes` if given.
    /// With `fade`, [`PerformanceOutput`] blocks are faded as they are written.
    pub fn create(
        wav: &Path,
        probes: Option<&Path>,
        channels: u16,
        sample_rate: u32,
        fade: Option<EndFade>,
    ) -> Result<Self> {
        Ok(Self {
            wav: WavStream::create(wav, channels, sample_rate)?,
            probes: probes
                .map(|p| ProbeStream::create(p, f64::from(sample_rate)))
                .transpose()?,
            fade,
            scratch: [Vec::new(), Vec::new()],
        })
    }

    /// Finish both files (`normalize` the WAV) and rename them into place together.
    /// Returns the WAV's peak.
    pub fn finish(self, normalize: bool) -> Result<f32> {
        let (wav, peak) = self.wav.finish(normalize)?;
        let _hold = committing();
        wav.commit_closed()?;
        if let Some(p) = self.probes {
            p.pending.commit(p.w)?;
        }
        Ok(peak)
    }
}

fn check_finite(first: usize, samples: &[f32]) -> Result<()> {
    if let Some(i) = samples.iter().position(|x| !x.is_finite()) {
        bail!(
            "the render produced a non-finite sample at index {}; nothing written",
            first + i
        );
    }
    Ok(())
}

impl RenderOutput for RenderFiles {
    type Error = anyhow::Error;

    fn wants_probes(&self) -> bool {
        self.probes.is_some()
    }

    fn write_block(&mut self, first: usize, audio: &[f32], probes: &[Probe]) -> Result<()> {
        check_finite(first, audio)?;
        for &x in audio {
            self.wav.write(x)?;
        }
        if let Some(p) = self.probes.as_mut() {
            p.write(first, probes)?;
        }
        Ok(())
    }
}

impl PerformanceOutput for RenderFiles {
    type Error = anyhow::Error;

    fn wants_probes(&self) -> bool {
        self.probes.is_some()
    }

    fn write_block(
        &mut self,
        first: usize,
        left: &[f32],
        right: &[f32],
        probes: &[Probe],
    ) -> Result<()> {
        let [l, r] = &mut self.scratch;
        for (buf, x) in [(&mut *l, left), (&mut *r, right)] {
            buf.clear();
            buf.extend_from_slice(x);
            if let Some(fade) = &self.fade {
                fade.apply(first, buf);
            }
        }
        check_finite(first, l)?;
        check_finite(first, r)?;
        for (&a, &b) in l.iter().zip(r.iter()) {
            self.wav.write(a)?;
            self.wav.write(b)?;
        }
        if let Some(p) = self.probes.as_mut() {
            p.write(first, probes)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The in-place pass scales every sample by one gain (across chunk boundaries) and
    /// leaves the header alone; a silent file stays silent.
    #[test]
    fn normalize_scales_the_finished_wav_in_place() {
        let dir = std::env::temp_dir().join(format!("rosin-stream-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("n.wav");
        let samples: Vec<f32> = (0..2 * NORMALIZE_CHUNK + 7)
            .map(|i| ((i as f32) * 0.001).sin() * 0.5)
            .collect();
        let peak = samples.iter().fold(0.0f32, |m, x| m.max(x.abs()));
        for (input, expect_peak) in [(samples.clone(), NORMALIZE_PEAK), (vec![0.0; 10], 0.0)] {
            let mut w = WavStream::create(&path, 1, 44_100).unwrap();
            for &x in &input {
                w.write(x).unwrap();
            }
            let (pending, got) = w.finish(true).unwrap();
            pending.commit_closed().unwrap();
            assert_eq!(got, expect_peak);
            let r = hound::WavReader::open(&path).unwrap();
            let out: Vec<f32> = r.into_samples::<f32>().map(Result::unwrap).collect();
            assert_eq!(out.len(), input.len());
            let gain = if expect_peak > 0.0 {
                NORMALIZE_PEAK / peak
            } else {
                1.0
            };
            for (a, b) in input.iter().zip(&out) {
                assert_eq!(a * gain, *b);
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
