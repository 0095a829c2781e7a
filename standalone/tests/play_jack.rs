//! `rosin play --backend jack` against a real JACK server: the test starts its own `jackd`
//! on the dummy driver (no audio hardware; a server name of its own, so parallel runs and
//! other JACK users do not collide), connects a JACK client of its own to Rosin's MIDI input
//! and audio outputs, plays a note and checks that sound comes out: silent before the note,
//! well above silence while it is bowed, finite throughout; then SIGINT and a clean exit.
//!
//! `jackd` comes from the Debian package `jackd2` (`cargo xtask setup` installs it). When no
//! `jackd` is installed the test says so and skips; a `jackd` that is installed but does not
//! start is a failure.

#![cfg(unix)]

mod support;

use std::fs::File;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use support::signal;

use jack::{AudioIn, Client, ClientOptions, Control, MidiOut, PortFlags, RawMidi};

const SAMPLE_RATE: u32 = 48_000;
const PERIOD: u32 = 256;
/// Our client's name on the server; Rosin connects its MIDI input to `TEST_CLIENT:midi_out`.
const TEST_CLIENT: &str = "rosin_test";
/// nice-plug names the standalone's client after the plugin, lower case.
const ROSIN_CLIENT: &str = "rosin";

/// A child process that is killed (SIGTERM, then SIGKILL) when the guard goes out of scope,
/// also when the test panics.
struct ProcessGuard {
    name: &'static str,
    child: Option<Child>,
}

impl ProcessGuard {
    fn child(&mut self) -> &mut Child {
        self.child.as_mut().expect("process already taken")
    }

    /// Hand the child over (for the final, checked shutdown); the guard no longer kills it.
    fn take(&mut self) -> Child {
        self.child.take().expect("process already taken")
    }
}

impl Drop for ProcessGuard {
    fn drop(&mut self) {
        let Some(mut child) = self.child.take() else {
            return;
        };
        if child.try_wait().ok().flatten().is_some() {
            return;
        }
        let _ = signal(&child, "-TERM");
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(3) {
            if child.try_wait().ok().flatten().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        eprintln!("{} did not stop on SIGTERM; killing it", self.name);
        let _ = child.kill();
        let _ = child.wait();
    }
}

fn have_jackd() -> bool {
    Command::new("jackd")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok()
}

fn log_path(what: &str, server: &str) -> PathBuf {
    std::env::temp_dir().join(format!("{server}-{what}.log"))
}

/// The log file at `path`, opened for appending (stdout and stderr share it).
fn log_file(path: &PathBuf) -> File {
    File::options()
        .create(true)
        .append(true)
        .open(path)
        .unwrap()
}

fn read_log(path: &PathBuf) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|err| format!("(no log at {path:?}: {err})"))
}

/// Poll `done` every 20 ms until it holds or `timeout` passes.
fn wait_for(timeout: Duration, mut done: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    loop {
        if done() {
            return true;
        }
        if start.elapsed() > timeout {
            return false;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Name and kernel wait channel of each thread of process `pid` (Linux `/proc`), to show
/// where a hung shutdown waits.
fn thread_states(pid: u32) -> String {
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return String::from("(no /proc)");
    };
    let mut lines = Vec::new();
    for task in tasks.flatten() {
        let dir = task.path();
        let read = |file: &str| {
            std::fs::read_to_string(dir.join(file))
                .unwrap_or_default()
                .trim()
                .to_owned()
        };
        lines.push(format!("  {}: {}", read("comm"), read("wchan")));
    }
    lines.join("\n")
}

fn rms(samples: &[f32]) -> f64 {
    if samples.is_empty() {
        return 0.0;
    }
    (samples.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>() / samples.len() as f64).sqrt()
}

/// Recorded stereo audio from our two input ports.
#[derive(Default)]
struct Recording {
    left: Vec<f32>,
    right: Vec<f32>,
}

impl Recording {
    /// Everything the process callback has sent since the last call.
    fn drain(&mut self, blocks: &mpsc::Receiver<(Vec<f32>, Vec<f32>)>) {
        while let Ok((left, right)) = blocks.try_recv() {
            self.left.extend(left);
            self.right.extend(right);
        }
    }

    /// Record for `duration` (by the server's clock: sample count), discarding anything
    /// received before.
    fn record(
        blocks: &mpsc::Receiver<(Vec<f32>, Vec<f32>)>,
        duration: Duration,
        deadline: Duration,
    ) -> Recording {
        let mut recording = Recording::default();
        let wanted = (duration.as_secs_f64() * f64::from(SAMPLE_RATE)) as usize;
        let start = Instant::now();
        while recording.left.len() < wanted {
            assert!(
                start.elapsed() < deadline,
                "JACK delivered {} of {wanted} frames in {deadline:?}: the server is not \
                 running its cycles",
                recording.left.len()
            );
            match blocks.recv_timeout(Duration::from_millis(100)) {
                Ok((left, right)) => {
                    recording.left.extend(left);
                    recording.right.extend(right);
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    panic!("the test's JACK client stopped processing")
                }
            }
        }
        recording
    }

    fn all_finite(&self) -> bool {
        self.left.iter().chain(&self.right).all(|x| x.is_finite())
    }
}

#[test]
fn play_on_jack_turns_a_midi_note_into_sound_and_stops_cleanly_on_sigint() {
    if !have_jackd() {
        eprintln!(
            "SKIPPED: no `jackd` on the PATH, so there is no JACK server to play into. \
             Install the Debian package jackd2 (`cargo xtask setup` does) to run this test."
        );
        return;
    }

    // A server name of our own: parallel test runs and a user's JACK do not collide.
    let server = format!("rosin-test-{}", std::process::id());
    // SAFETY: this is the only test in this binary and no other thread reads the
    // environment while it is set; libjack reads JACK_DEFAULT_SERVER when a client opens.
    unsafe { std::env::set_var("JACK_DEFAULT_SERVER", &server) };

    // `--no-realtime` before `-d`: no RT scheduling needed (containers, CI). After `-d dummy`,
    // `-r` is the sample rate and `-p` the period. `-t 2000`: a generous client timeout, so a
    // debug build on a loaded machine is not thrown out of the graph.
    let jackd_log = log_path("jackd", &server);
    let mut jackd = ProcessGuard {
        name: "jackd",
        child: Some(
            Command::new("jackd")
                .args(["--no-realtime", "-n", &server, "-t", "2000", "-d", "dummy"])
                .args(["-r", &SAMPLE_RATE.to_string(), "-p", &PERIOD.to_string()])
                .stdin(Stdio::null())
                .stdout(log_file(&jackd_log))
                .stderr(log_file(&jackd_log).try_clone().unwrap())
                .spawn()
                .expect("starting jackd"),
        ),
    };

    // Wait until the server takes clients: open our own client (no auto-start).
    let mut client = None;
    let server_up = wait_for(Duration::from_secs(10), || {
        if let Some(status) = jackd.child().try_wait().unwrap() {
            panic!(
                "jackd exited at start-up ({status}):\n{}",
                read_log(&jackd_log)
            );
        }
        match Client::new(TEST_CLIENT, ClientOptions::NO_START_SERVER) {
            Ok((c, _status)) => {
                client = Some(c);
                true
            }
            Err(_) => false,
        }
    });
    assert!(
        server_up,
        "jackd did not accept clients within 10 s:\n{}",
        read_log(&jackd_log)
    );
    let client = client.unwrap();
    assert_eq!(client.sample_rate(), SAMPLE_RATE);
    assert_eq!(client.name(), TEST_CLIENT, "our client was renamed");

    let mut midi_out = client
        .register_port("midi_out", MidiOut::default())
        .unwrap();
    let in_1 = client.register_port("in_1", AudioIn::default()).unwrap();
    let in_2 = client.register_port("in_2", AudioIn::default()).unwrap();
    let midi_out_name = midi_out.name().unwrap();
    let in_names = [in_1.name().unwrap(), in_2.name().unwrap()];

    // The process callback: sends queued MIDI messages at the start of the next cycle and
    // hands every cycle's audio to the test thread.
    let (midi_tx, midi_rx) = mpsc::channel::<[u8; 3]>();
    let (audio_tx, audio_rx) = mpsc::channel::<(Vec<f32>, Vec<f32>)>();
    let process = jack::contrib::ClosureProcessHandler::new(move |_: &Client, ps| {
        let mut writer = midi_out.writer(ps);
        while let Ok(bytes) = midi_rx.try_recv() {
            writer
                .write(&RawMidi {
                    time: 0,
                    bytes: &bytes,
                })
                .expect("writing a MIDI event");
        }
        let block = (in_1.as_slice(ps).to_vec(), in_2.as_slice(ps).to_vec());
        if audio_tx.send(block).is_err() {
            return Control::Quit;
        }
        Control::Continue
    });
    let active = client.activate_async((), process).unwrap();

    // Rosin, told to connect its MIDI input to our MIDI output.
    let rosin_log = log_path("rosin", &server);
    let mut rosin = ProcessGuard {
        name: "rosin play",
        child: Some(
            Command::new(env!("CARGO_BIN_EXE_rosin"))
                .args(["play", "--backend", "jack"])
                .args(["--connect-jack-midi-input", &midi_out_name])
                .env("JACK_DEFAULT_SERVER", &server)
                .stdin(Stdio::null())
                .stdout(log_file(&rosin_log))
                .stderr(log_file(&rosin_log).try_clone().unwrap())
                .spawn()
                .expect("starting rosin play"),
        ),
    };

    // Rosin's client appears with two audio outputs and connects to our MIDI output.
    let jack_client = active.as_client();
    let mut outputs = Vec::new();
    let rosin_ready = wait_for(Duration::from_secs(10), || {
        if let Some(status) = rosin.child().try_wait().unwrap() {
            panic!(
                "rosin play exited at start-up ({status}):\n{}",
                read_log(&rosin_log)
            );
        }
        outputs = jack_client.ports(
            Some(&format!("^{ROSIN_CLIENT}:")),
            Some("audio"),
            PortFlags::IS_OUTPUT,
        );
        let midi_connected = jack_client
            .port_by_name(&midi_out_name)
            .is_some_and(|p| p.connected_count().unwrap_or(0) > 0);
        outputs.len() == 2 && midi_connected
    });
    assert!(
        rosin_ready,
        "within 10 s Rosin did not show two audio outputs (found {outputs:?}) and connect \
         its MIDI input to {midi_out_name}; ports on the server: {:?}\n{}",
        jack_client.ports(None, None, PortFlags::empty()),
        read_log(&rosin_log)
    );
    outputs.sort();
    let midi_in = format!("{ROSIN_CLIENT}:midi_input");
    assert!(
        jack_client
            .port_by_name(&midi_out_name)
            .unwrap()
            .is_connected_to(&midi_in)
            .unwrap(),
        "our MIDI output is connected, but not to {midi_in}"
    );
    for (output, input) in outputs.iter().zip(&in_names) {
        jack_client
            .connect_ports_by_name(output, input)
            .unwrap_or_else(|err| panic!("connecting {output} -> {input}: {err}"));
    }

    // Before any note: (near) silence.
    let mut stale = Recording::default();
    stale.drain(&audio_rx);
    let before = Recording::record(
        &audio_rx,
        Duration::from_millis(500),
        Duration::from_secs(5),
    );
    assert!(before.all_finite(), "non-finite output before the note");
    let rms_before = rms(&before.left).max(rms(&before.right));
    assert!(
        rms_before < 1e-5,
        "Rosin is not silent before any note: RMS {rms_before:e}"
    );

    // Note on: D3 (key 50), velocity 100, channel 1. Bow for 1.5 s; judge the last second
    // (after the attack).
    midi_tx.send([0x90, 50, 100]).unwrap();
    let during = Recording::record(
        &audio_rx,
        Duration::from_millis(1500),
        Duration::from_secs(10),
    );
    assert!(during.all_finite(), "non-finite output while bowing");
    let settled = (0.5 * f64::from(SAMPLE_RATE)) as usize;
    let rms_left = rms(&during.left[settled..]);
    let rms_right = rms(&during.right[settled..]);
    let peak = during
        .left
        .iter()
        .chain(&during.right)
        .fold(0.0f32, |m, x| m.max(x.abs()));
    eprintln!(
        "JACK: RMS before {rms_before:e}; bowed D3 RMS L {rms_left:.4} R {rms_right:.4}, \
         peak {peak:.4}"
    );
    for (channel, value) in [("left", rms_left), ("right", rms_right)] {
        assert!(
            value > 1e-3 && value > 100.0 * rms_before.max(1e-9),
            "the bowed note is (nearly) silent on the {channel} channel: RMS {value:e} \
             (before the note {rms_before:e})\n{}",
            read_log(&rosin_log)
        );
    }
    assert!(
        peak <= 4.0,
        "output out of bounds while bowing: peak {peak}"
    );

    // Note off, let it ring briefly, then stop Rosin the way Ctrl-C does.
    midi_tx.send([0x80, 50, 0]).unwrap();
    let after = Recording::record(
        &audio_rx,
        Duration::from_millis(300),
        Duration::from_secs(5),
    );
    assert!(after.all_finite(), "non-finite output after the note off");

    let mut child = rosin.take();
    assert!(
        signal(&child, "-INT").unwrap().success(),
        "could not send SIGINT to rosin play"
    );
    let stopped = wait_for(Duration::from_secs(10), || {
        child.try_wait().unwrap().is_some()
    });
    if !stopped {
        let threads = thread_states(child.id());
        let _ = child.kill();
        let _ = child.wait();
        panic!(
            "rosin play did not stop within 10 s of SIGINT; its threads (name: kernel wait \
             channel) were:\n{threads}\nlog:\n{}",
            read_log(&rosin_log)
        );
    }
    let status = child.wait().unwrap();
    let log = read_log(&rosin_log);
    assert!(status.success(), "rosin play exited with {status}:\n{log}");
    assert!(!log.contains("panicked"), "{log}");

    // Our client leaves before the server stops (the guard), then the logs go.
    active.deactivate().unwrap();
    drop(jackd);
    let _ = std::fs::remove_file(&jackd_log);
    let _ = std::fs::remove_file(&rosin_log);
}
