//! Click-free, allocation-free switches of everything that needs a new [`Voice`] (body,
//! friction model, contact, string set, torsion, stiffness, output mode, MIDI mapping).
//!
//! The audio thread owns a [`VoiceSlot`]. When the host changes a structural parameter the
//! slot `try_send`s a [`BuildRequest`] (plain `Copy` data) to a worker thread over a bounded
//! crossbeam channel; the worker builds the new voice (this allocates, off the audio thread)
//! and sends the `Box<Voice>` back over a second bounded channel. The audio thread picks it
//! up with `try_recv`, replays the performance into it (the controllers, articulation, held
//! notes and their expression: [`performance`]), and cross-fades old → new over
//! [`CROSSFADE_S`] (equal power). The old voice goes back to the worker over a third channel
//! and is dropped there. Bounded channels are preallocated arrays: `try_send`/`try_recv`
//! never allocate, lock or block. The worker polls (sleeps [`WORKER_POLL`] between looks)
//! instead of blocking in `recv`, so the audio thread never has to wake a parked thread.
//!
//! While a build is in flight further changes wait; when it arrives the next block compares
//! again, so a knob swept through many values costs a few builds, not one per step.

use std::thread::JoinHandle;
use std::time::Duration;

use crossbeam_channel::{Receiver, Sender, TrySendError, bounded};
use rosin::performer::{Event, TimedEvent};

use crate::params::Structure;
use crate::voice::{LiveControls, Voice};

pub mod performance;

pub use performance::MAX_HELD_NOTES;
use performance::{MAX_REPLAY, Performance};

/// Cross-fade time between the old and the new voice, s.
pub const CROSSFADE_S: f64 = 0.02;
/// How long the worker sleeps between looks at its channels.
pub const WORKER_POLL: Duration = Duration::from_millis(2);
/// Scratch size for rendering the fading voice, samples.
const FADE_CHUNK: usize = 64;

/// What the worker builds: the structure and the output rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildRequest {
    pub structure: Structure,
    pub rate_hz: f64,
}

/// Builds the voice for a request (the plugin's `params` → config mapping).
pub type Builder = fn(&BuildRequest) -> Voice;

/// The worker thread and its channels.
struct Worker {
    requests: Sender<BuildRequest>,
    ready: Receiver<(BuildRequest, Box<Voice>)>,
    trash: Sender<Box<Voice>>,
    thread: Option<JoinHandle<()>>,
}

impl Worker {
    fn spawn(build: Builder) -> Self {
        let (requests, request_rx) = bounded::<BuildRequest>(1);
        let (ready_tx, ready) = bounded::<(BuildRequest, Box<Voice>)>(1);
        let (trash, trash_rx) = bounded::<Box<Voice>>(4);
        let thread = std::thread::Builder::new()
            .name("rosin-voice-builder".into())
            .spawn(move || {
                loop {
                    while let Ok(old) = trash_rx.try_recv() {
                        drop(old);
                    }
                    match request_rx.try_recv() {
                        Ok(request) => {
                            let voice = Box::new(build(&request));
                            if ready_tx.send((request, voice)).is_err() {
                                break;
                            }
                        }
                        Err(crossbeam_channel::TryRecvError::Disconnected) => break,
                        Err(crossbeam_channel::TryRecvError::Empty) => {
                            std::thread::sleep(WORKER_POLL)
                        }
                    }
                }
                // Drain whatever the audio side sent back last.
                while let Ok(old) = trash_rx.try_recv() {
                    drop(old);
                }
            })
            .expect("spawning the voice builder thread");
        Self {
            requests,
            ready,
            trash,
            thread: Some(thread),
        }
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        // Disconnect the request channel: the worker's next look ends its loop. A voice it
        // is sending back is received and dropped here.
        let (dead, _) = bounded(0);
        drop(std::mem::replace(&mut self.requests, dead));
        while self.ready.try_recv().is_ok() {}
        if let Some(thread) = self.thread.take() {
            // Unblock a worker waiting in `send` on a full ready channel.
            while !thread.is_finished() {
                while self.ready.try_recv().is_ok() {}
                std::thread::sleep(WORKER_POLL);
            }
            let _ = thread.join();
        }
    }
}

/// The audio thread's voice, the one fading out, and the link to the worker.
pub struct VoiceSlot {
    current: Box<Voice>,
    structure: Structure,
    rate_hz: f64,
    /// The fading-out voice and how many fade samples are done.
    fading: Option<(Box<Voice>, usize)>,
    /// An old voice the trash channel had no room for; sent on a later block.
    graveyard: Option<Box<Voice>>,
    /// A build has been requested and not yet received.
    pending: bool,
    fade_len: usize,
    /// The live performance, replayed into a new voice.
    performance: Performance,
    worker: Worker,
    /// How many switches completed (for tests and diagnostics).
    switches: u64,
}

impl VoiceSlot {
    /// Build the first voice here (call off the audio thread) and start the worker.
    pub fn new(request: BuildRequest, build: Builder) -> Self {
        Self {
            current: Box::new(build(&request)),
            structure: request.structure,
            rate_hz: request.rate_hz,
            fading: None,
            graveyard: None,
            pending: false,
            fade_len: ((CROSSFADE_S * request.rate_hz) as usize).max(1),
            performance: Performance::default(),
            worker: Worker::spawn(build),
            switches: 0,
        }
    }

    /// The structure of the current voice.
    pub fn structure(&self) -> Structure {
        self.structure
    }

    /// The current voice.
    pub fn voice(&self) -> &Voice {
        &self.current
    }

    /// Whether a switch is being built or faded.
    pub fn is_switching(&self) -> bool {
        self.pending || self.fading.is_some()
    }

    /// Completed switches.
    pub fn switches(&self) -> u64 {
        self.switches
    }

    /// Ask for a voice of `structure` if it differs and nothing is in flight; pick up a
    /// finished one and start its cross-fade. Audio thread; never allocates or blocks.
    pub fn request(&mut self, structure: Structure) {
        if let Some(old) = self.graveyard.take() {
            self.retire(old);
        }
        if self.pending {
            if let Ok((request, mut voice)) = self.worker.ready.try_recv() {
                self.pending = false;
                if self.fading.is_none() {
                    self.structure = request.structure;
                    // Replay the performance at the start of the new voice's first block.
                    let mut replay = [TimedEvent {
                        sample: 0,
                        event: Event::ControlChange {
                            channel: 0,
                            cc: 0,
                            value: 0.0,
                        },
                    }; MAX_REPLAY];
                    let count = self.performance.replay(&mut replay);
                    voice.set_live(&self.live_of_current());
                    let (mut l, mut r) = ([0.0f32; 1], [0.0f32; 1]);
                    // One silent sample delivers the replay (the fade starts from zero).
                    voice.process(&replay[..count], &mut l, &mut r);
                    let old = std::mem::replace(&mut self.current, voice);
                    self.fading = Some((old, 0));
                    self.switches += 1;
                } else {
                    self.retire(voice);
                }
            }
        } else if structure != self.structure && self.fading.is_none() {
            let request = BuildRequest {
                structure,
                rate_hz: self.rate_hz,
            };
            match self.worker.requests.try_send(request) {
                Ok(()) => self.pending = true,
                Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => (),
            }
        }
    }

    fn live_of_current(&self) -> LiveControls {
        self.current.live()
    }

    fn retire(&mut self, old: Box<Voice>) {
        if let Err(err) = self.worker.trash.try_send(old) {
            // Full (or the worker is gone): keep it and try again next block.
            self.graveyard = Some(err.into_inner());
        }
    }

    /// Set the live controls of the current (and fading) voice.
    pub fn set_live(&mut self, live: &LiveControls) {
        self.current.set_live(live);
        if let Some((old, _)) = &mut self.fading {
            old.set_live(live);
        }
    }

    /// Render one block with `events` into `left`/`right`. Never allocates.
    pub fn process(&mut self, events: &[TimedEvent], left: &mut [f32], right: &mut [f32]) {
        for e in events {
            self.performance.track(&e.event);
        }
        self.current.process(events, left, right);
        let Some((old, done)) = &mut self.fading else {
            return;
        };
        let len = left.len();
        let mut start = 0;
        while start < len {
            let end = len.min(start + FADE_CHUNK);
            let (mut l, mut r) = ([0.0f32; FADE_CHUNK], [0.0f32; FADE_CHUNK]);
            let (l, r) = (&mut l[..end - start], &mut r[..end - start]);
            // The chunk's events, shifted to its start.
            let mut shifted = [TimedEvent {
                sample: 0,
                event: Event::ControlChange {
                    channel: 0,
                    cc: 0,
                    value: 0.0,
                },
            }; FADE_CHUNK];
            let mut count = 0;
            for e in events
                .iter()
                .filter(|e| e.sample >= start && e.sample < end)
            {
                if count < FADE_CHUNK {
                    shifted[count] = TimedEvent {
                        sample: e.sample - start,
                        event: e.event,
                    };
                    count += 1;
                }
            }
            old.process(&shifted[..count], l, r);
            for (idx, (ol, or)) in l.iter().zip(r.iter()).enumerate() {
                let t = ((*done + 1) as f64 / self.fade_len as f64).min(1.0);
                let (g_new, g_old) = (
                    (t * std::f64::consts::FRAC_PI_2).sin() as f32,
                    (t * std::f64::consts::FRAC_PI_2).cos() as f32,
                );
                let i = start + idx;
                left[i] = left[i] * g_new + ol * g_old;
                right[i] = right[i] * g_new + or * g_old;
                *done += 1;
            }
            start = end;
        }
        if *done >= self.fade_len {
            let (old, _) = self.fading.take().expect("fading");
            self.retire(old);
        }
    }

    /// All notes off, silence (the fade is cut short).
    pub fn reset(&mut self) {
        self.performance.clear();
        self.current.reset();
        if let Some((old, _)) = self.fading.take() {
            self.retire(old);
        }
    }
}
