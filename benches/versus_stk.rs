//! Rosin against STK's `Bowed` (issue 14 item 3), in one run: the same audio (one bowed
//! D3, 1 s of 48 kHz output in 64-sample blocks) from
//! - `stk_bowed`: STK 4.6's `stk::Bowed` (Debian `libstk-dev`), benches/stk/bowed.cpp,
//!   compiled here with `c++ -O2 … -lstk` and run as a subprocess that times its own
//!   render loop (process start-up and a 1 s warm-up not counted);
//! - `rosin_minimal`: one string, friction curve FC-H, rigid body, no stiffness, through
//!   `Engine::process` (internal rate 96 kHz);
//! - `rosin_player_defaults`: `Player` at `PlayerConfig::new(48_000.0)` (four cello
//!   strings, torsion, stiffness, finger-stopped damping, cello body, radiated stereo),
//!   one note bowed (D3, velocity 0.7) and three strings ringing with it;
//! - `rosin_player_stopped`, `rosin_player_vibrato`: the same Player bowing the stopped
//!   E3 on the D string, held still and with the performer's vibrato at 20 cents, 5.5 Hz
//!   (the finger moves every output sample).
//!
//! Every case is timed in **CPU time of the rendering thread** (`CLOCK_THREAD_CPUTIME_ID`,
//! criterion's `iter_custom`), on both sides: the 2-core development machines are shared
//! with other builds, and wall time there counts the time the thread waits for a core.
//! Without a C++ compiler or STK the `stk_bowed` case is skipped with a message (normal
//! builds never need STK: only this bench compiles the helper).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rosin::body::body_preset;
use rosin::controls::BowControls;
use rosin::engine::{Engine, EngineConfig};
use rosin::performer::vibrato::Vibrato;
use rosin::performer::{Event, TimedEvent};
use rosin::player::{Player, PlayerConfig};
use rosin::string::StringSet;
use rosin::string::presets::CELLO_D3;
use std::hint::black_box;
use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

const RATE: f64 = 48_000.0;
const BLOCK: usize = 64;

/// The D3 string alone.
static D_ONLY: StringSet = StringSet {
    name: "d-only",
    strings: &[CELLO_D3],
};

/// CPU time consumed by the calling thread so far.
fn thread_cpu_time() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

/// `iters` runs of `f` timed in thread CPU time.
fn cpu_timed(iters: u64, mut f: impl FnMut()) -> Duration {
    let start = thread_cpu_time();
    for _ in 0..iters {
        f();
    }
    thread_cpu_time() - start
}

/// Compile the STK helper; None (with the reason printed) when it cannot be built.
fn build_stk_helper() -> Option<PathBuf> {
    let src = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/stk/bowed.cpp");
    let exe = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("stk_bowed");
    let out = Command::new("c++")
        .args(["-O2", "-o"])
        .arg(&exe)
        .arg(src)
        .arg("-lstk")
        .output();
    match out {
        Ok(o) if o.status.success() => Some(exe),
        Ok(o) => {
            eprintln!(
                "versus_stk: skipping stk_bowed (is libstk-dev installed?): {}",
                String::from_utf8_lossy(&o.stderr)
            );
            None
        }
        Err(e) => {
            eprintln!("versus_stk: skipping stk_bowed (no c++ compiler: {e})");
            None
        }
    }
}

/// `seconds` s of STK Bowed audio, timed by the helper itself (its CPU time).
fn run_stk(exe: &PathBuf, seconds: u64) -> Duration {
    let out = Command::new(exe)
        .arg(seconds.to_string())
        .output()
        .expect("run stk_bowed");
    assert!(out.status.success(), "stk_bowed failed");
    let text = String::from_utf8_lossy(&out.stdout);
    let ns: u64 = text
        .split_whitespace()
        .next()
        .and_then(|s| s.parse().ok())
        .expect("stk_bowed prints its time in ns");
    Duration::from_nanos(ns)
}

fn minimal_engine() -> (Engine, BowControls) {
    let mut config = EngineConfig::new(RATE);
    config.string_set = &D_ONLY;
    config.body_modes = body_preset("rigid").unwrap().modes.to_vec();
    config.stiffness = false;
    let engine = Engine::new(&config);
    let mut controls = BowControls::default();
    controls.strings[0].pitch_hz = 146.8;
    controls.strings[0].bow_force_n = 0.7;
    controls.strings[0].bow_speed_mps = 0.1;
    controls.strings[0].beta = 0.1;
    (engine, controls)
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("versus_stk");
    group.throughput(Throughput::Elements(RATE as u64));
    group.sample_size(20);
    group.warm_up_time(Duration::from_secs(2));

    if let Some(exe) = build_stk_helper() {
        group.bench_function("stk_bowed", |b| b.iter_custom(|iters| run_stk(&exe, iters)));
    }

    let (mut engine, controls) = minimal_engine();
    let mut out = [0.0f32; BLOCK];
    let mut second = |engine: &mut Engine| {
        for _ in 0..(RATE as usize / BLOCK) {
            engine.process(&controls, &mut out);
            black_box(&out);
        }
    };
    second(&mut engine); // into Helmholtz motion before timing
    group.bench_function("rosin_minimal", |b| {
        b.iter_custom(|iters| cpu_timed(iters, || second(&mut engine)))
    });

    let mut player = Player::new(&PlayerConfig::new(RATE));
    let note = [TimedEvent {
        sample: 0,
        event: Event::note_on(50, 0.7),
    }];
    let (mut left, mut right) = ([0.0f32; BLOCK], [0.0f32; BLOCK]);
    player.process(&note, &mut left, &mut right);
    let mut second = |player: &mut Player| {
        for _ in 0..(RATE as usize / BLOCK) {
            player.process(&[], &mut left, &mut right);
            black_box((&left, &right));
        }
    };
    second(&mut player);
    group.bench_function("rosin_player_defaults", |b| {
        b.iter_custom(|iters| cpu_timed(iters, || second(&mut player)))
    });

    // A stopped note (E3 on the D string) held still, then with the performer's vibrato
    // (20 cents at 5.5 Hz): the finger moves every output sample, so the string's glide
    // retune runs every sample; the difference is the vibrato's cost.
    for (name, depth_cents) in [
        ("rosin_player_stopped", 0.0),
        ("rosin_player_vibrato", 20.0),
    ] {
        let mut player = Player::new(&PlayerConfig::new(RATE));
        player.set_vibrato(&Vibrato {
            depth_cents,
            delay_s: 0.0,
            rise_s: 0.0,
            ..Vibrato::default()
        });
        let note = [TimedEvent {
            sample: 0,
            event: Event::note_on(52, 0.7),
        }];
        player.process(&note, &mut [0.0; BLOCK], &mut [0.0; BLOCK]);
        second(&mut player);
        group.bench_function(name, |b| {
            b.iter_custom(|iters| cpu_timed(iters, || second(&mut player)))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
