//! What painting the editor costs per frame, and so at 60 frames a second (issue 16:
//! ≤ 15 % of a core on the development machine). `cargo bench -p rosin-plugin --bench
//! painting` (skips without `Xvfb`); results in BENCHMARKS.md ("Editor telemetry and
//! painting").
//!
//! The editor opens on a private `Xvfb` (1280 × 1024 × 24, Mesa's llvmpipe: software
//! OpenGL, the only GL of the development machine). The plugin renders in real time on an
//! audio thread with a D3 bowed, and the Play page shows it live (scope, lights, map).
//! For each mode a fresh window opens, warms up for [`WARM_UP`], then for the measured
//! seconds the CPU time of the window's threads is read from
//! `/proc/self/task/*/schedstat`: the GUI thread (egui, tessellation, the glow painter and
//! Mesa's driver) and Mesa's `llvmpipe-*` rasteriser threads; the X server's CPU
//! (`/proc/PID/stat` of Xvfb, which receives each frame's image) is reported beside them.
//!
//! The frame rate is the server's, not ours: baseview draws when an X Present completion
//! arrives two MSC after the last, and Xvfb's fake clock gives ~30 of them a second on a
//! quiet machine, fewer under load. Xvfb cannot switch Present off (`-extension Present`
//! only logs "Extension "Present" can not be disabled"), so baseview's 15 ms fallback timer
//! is out of reach here. The 60 fps figure is therefore the measured CPU per frame × 60:
//! it assumes a frame costs the same at 60 fps as at ~30, which holds for the work that is
//! per frame (build, tessellate, upload, rasterise) and leaves out the idle gaps between.
//!
//! Modes (`rosin_plugin::editor::paint`): `before` paints as the editor did before the
//! painting work (no flag), `after` with every flag (the default), `-X` without flag X
//! only (what X saves), and `after, N llvmpipe threads` with `LP_NUM_THREADS=N` (Mesa
//! reads it when the window's GL screen is made). The modes are interleaved, round after
//! round, so drifts of the shared machine hit them alike; medians are printed.
//!
//! `ROSIN_PAINT_BENCH=ROUNDS[,SECONDS]` changes the rounds (default 5) and the measured
//! seconds per window (default 4); `ROSIN_PAINT_BENCH_MODE=NAME[;NAME...]` runs those modes
//! only (one: for `perf record` of a long window). `after, no simulated cells` leaves out
//! the map's simulated cells (`editor/refine.rs`): what drawing them costs. The cells'
//! worker thread (`rosin-map-cells`) is not counted: it simulates, it does not paint.

#![cfg(all(unix, not(target_os = "macos")))]

#[path = "../tests/support/gui.rs"]
#[allow(unused)]
mod gui;

use gui::*;

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use rosin_plugin::Rosin;
use rosin_plugin::editor::paint::{PaintFlags, set_paint_flags};

/// Time a window runs before it is measured (fonts, the map's first curves).
const WARM_UP: Duration = Duration::from_millis(1500);

/// One mode: name, painting flags, `LP_NUM_THREADS` (None: Mesa's default, the cores).
struct Mode {
    name: &'static str,
    flags: PaintFlags,
    threads: Option<u32>,
}

const fn without(flag: PaintFlags) -> PaintFlags {
    PaintFlags(PaintFlags::ALL.0 & !flag.0)
}

const MODES: [Mode; 13] = [
    Mode {
        name: "after, no simulated cells",
        flags: PaintFlags(PaintFlags::ALL.0 | PaintFlags::NO_CELLS.0),
        threads: None,
    },
    Mode {
        name: "-flat",
        flags: without(PaintFlags::FLAT),
        threads: None,
    },
    Mode {
        name: "-trace_mesh",
        flags: without(PaintFlags::TRACE_MESH),
        threads: None,
    },
    Mode {
        name: "blank window",
        flags: PaintFlags::BLANK,
        threads: None,
    },
    Mode {
        name: "-nearest",
        flags: without(PaintFlags::NEAREST),
        threads: None,
    },
    Mode {
        name: "before",
        flags: PaintFlags::NONE,
        threads: None,
    },
    Mode {
        name: "after",
        flags: PaintFlags::ALL,
        threads: None,
    },
    Mode {
        name: "-cache",
        flags: without(PaintFlags::CACHE),
        threads: None,
    },
    Mode {
        name: "-decimate",
        flags: without(PaintFlags::DECIMATE),
        threads: None,
    },
    Mode {
        name: "-no_dither",
        flags: without(PaintFlags::NO_DITHER),
        threads: None,
    },
    Mode {
        name: "-panel_clear",
        flags: without(PaintFlags::PANEL_CLEAR),
        threads: None,
    },
    Mode {
        name: "after, 1 llvmpipe thread",
        flags: PaintFlags::ALL,
        threads: Some(1),
    },
    Mode {
        name: "after, 0 llvmpipe threads",
        flags: PaintFlags::ALL,
        threads: Some(0),
    },
];

/// One window's measurement.
#[derive(Debug, Clone, Copy, Default)]
struct Reading {
    fps: f64,
    /// CPU of the GUI thread and of the llvmpipe threads, s per s of wall time.
    gui: f64,
    llvmpipe: f64,
    /// The X server's CPU, s per s.
    server: f64,
    /// Building the frames (`ui`), s per frame.
    ui_s_per_frame: f64,
}

impl Reading {
    fn share(&self) -> f64 {
        self.gui + self.llvmpipe
    }
    /// (GUI + llvmpipe) CPU per frame × 60.
    fn share_at_60(&self) -> f64 {
        self.share() / self.fps.max(1e-9) * 60.0
    }
}

fn measure(
    editor: &rosin_plugin::editor::RosinEditor,
    mode: &Mode,
    secs: f64,
    server: Option<u32>,
) -> Reading {
    set_paint_flags(mode.flags);
    // SAFETY: no window (and no other thread reading the environment) while it changes:
    // the audio thread never reads it.
    unsafe {
        match mode.threads {
            Some(n) => std::env::set_var("LP_NUM_THREADS", n.to_string()),
            None => std::env::remove_var("LP_NUM_THREADS"),
        }
    }
    let before: Vec<u32> = task_cpu().into_keys().collect();
    let window = open(editor);
    std::thread::sleep(WARM_UP);
    let window_threads = |all: BTreeMap<u32, (String, f64)>| -> BTreeMap<u32, (String, f64)> {
        all.into_iter()
            .filter(|(t, _)| !before.contains(t))
            .collect()
    };
    let (t0, frames0, ui0) = (
        Instant::now(),
        rosin_plugin::editor::frames(),
        rosin_plugin::editor::ui_time_s(),
    );
    let cpu0 = window_threads(task_cpu());
    let server0 = server.map_or(0.0, process_cpu_s);
    std::thread::sleep(Duration::from_secs_f64(secs));
    let cpu1 = window_threads(task_cpu());
    let server1 = server.map_or(0.0, process_cpu_s);
    let wall = t0.elapsed().as_secs_f64();
    let frames = (rosin_plugin::editor::frames() - frames0) as f64;
    let ui_s = rosin_plugin::editor::ui_time_s() - ui0;
    drop(window);
    let start = Instant::now();
    while rosin_plugin::editor::open_windows() > 0 && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(10));
    }
    let (mut gui, mut llvmpipe) = (0.0, 0.0);
    for (tid, (name, s)) in &cpu1 {
        let d = s - cpu0.get(tid).map_or(0.0, |c| c.1);
        if name.starts_with("llvmpipe") {
            llvmpipe += d;
        } else if name == "rosin-map-cells" {
            // The map's simulation worker (editor/refine.rs) is not painting: its cells
            // are done during the warm-up with the note held.
        } else {
            gui += d;
        }
    }
    Reading {
        fps: frames / wall,
        gui: gui / wall,
        llvmpipe: llvmpipe / wall,
        server: (server1 - server0) / wall,
        ui_s_per_frame: ui_s / frames.max(1.0),
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let Some(xvfb) = start_xvfb("1280x1024x24") else {
        eprintln!("SKIPPED: Xvfb is not installed (Debian package `xvfb`)");
        return;
    };
    set_display(&xvfb.display);
    let server = xvfb_pid(&xvfb.display);
    let (rounds, secs) = match std::env::var("ROSIN_PAINT_BENCH") {
        Ok(v) => {
            let mut it = v.split(',').map(|x| x.trim().parse::<f64>());
            (
                it.next().and_then(Result::ok).unwrap_or(5.0) as usize,
                it.next().and_then(Result::ok).unwrap_or(4.0),
            )
        }
        Err(_) => (5, 4.0),
    };
    let only = std::env::var("ROSIN_PAINT_BENCH_MODE").ok();
    let modes: Vec<&Mode> = MODES
        .iter()
        .filter(|m| {
            only.as_deref()
                .is_none_or(|o| o.split(';').any(|o| o == m.name))
        })
        .collect();
    let plugin = Rosin::default();
    let editor = plugin.make_editor();
    let audio = Audio::start(plugin);
    std::thread::sleep(Duration::from_millis(500));
    let mut readings: Vec<Vec<Reading>> = vec![vec![]; modes.len()];
    for round in 0..rounds {
        for k in 0..modes.len() {
            // Rotate the order each round.
            let k = (k + round) % modes.len();
            let r = measure(&editor, modes[k], secs, server);
            eprintln!(
                "round {round} {:<26} {:5.1} fps  GUI {:5.1} %  llvmpipe {:5.1} %  Xvfb {:5.1} %",
                modes[k].name,
                r.fps,
                100.0 * r.gui,
                100.0 * r.llvmpipe,
                100.0 * r.server
            );
            readings[k].push(r);
        }
    }
    audio.finish();
    println!(
        "\nmedians of {rounds} windows, {secs} s each (CPU share of a core; per frame: GUI + llvmpipe)"
    );
    println!(
        "| mode | fps | GUI thread | llvmpipe | GUI + llvmpipe | per frame | × 60 fps | building (ui) | Xvfb |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (mode, rs) in modes.iter().zip(&readings) {
        let m = |f: fn(&Reading) -> f64| median(rs.iter().map(f).collect());
        println!(
            "| {} | {:.1} | {:.1} % | {:.1} % | {:.1} % | {:.2} ms | {:.1} % | {:.2} ms | {:.1} % |",
            mode.name,
            m(|r| r.fps),
            100.0 * m(|r| r.gui),
            100.0 * m(|r| r.llvmpipe),
            100.0 * m(|r| r.share()),
            1e3 * m(|r| r.share() / r.fps.max(1e-9)),
            100.0 * m(|r| r.share_at_60()),
            1e3 * m(|r| r.ui_s_per_frame),
            100.0 * m(|r| r.server),
        );
    }
}
