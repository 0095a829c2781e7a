//! The editor window on a virtual X display (issue 16), in process: the test starts its
//! own `Xvfb` (skips with a message without it), runs the plugin's `process` on an audio
//! thread under `assert_no_alloc` with a bowed note held, opens the editor as a
//! stand-alone window (`Editor::spawn` with no parent, what `rosin play` does) and reads
//! the window back with X11 `GetImage` (x11rb); clicks are synthesised with XTEST. The
//! controls are found through the layout file the editor writes when
//! `ROSIN_EDITOR_LAYOUT` is set (`plugin/src/editor/layout.rs`).
//!
//! - the window is painted over its whole area, at 24-bit and at 16-bit depth;
//! - the scope and the playability map draw (their traces' colours, counted);
//! - a synthetic click on the Stiffness toggle (Parameters page) changes the parameter;
//! - a drag across the bow pad bows the pad's string; before it, with nothing sounding,
//!   the window repaints at its idle rate;
//! - with `Xft.dpi` 72 and 192 the size reported to a host is the window's, painted whole;
//! - 50 open/close cycles with audio running: no crash, every window, telemetry reader and
//!   map refinement worker thread gone, resident memory bounded, no allocation on the
//!   audio thread;
//! - the GUI thread's CPU per frame (printed; BENCHMARKS.md).
//!
//! The helpers (Xvfb, screenshots, pointer events, readings) are in `support/gui.rs`.

#![cfg(all(unix, not(target_os = "macos")))]

mod support;
use support::gui;

use gui::*;

use std::sync::Arc;
use std::time::{Duration, Instant};

use nice_plug::editor::Editor;
use rosin_plugin::Rosin;
use rosin_plugin::params::RosinParams;
use x11rb::connection::Connection;
use x11rb::wrapper::ConnectionExt as _;

/// The window at `screen` depth: painted whole, the scope and the map draw, a click on
/// Stiffness changes it.
fn paint_and_click(screen: &str) {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some(xvfb) = start_xvfb(screen) else {
        eprintln!("SKIPPED: Xvfb is not installed (Debian package `xvfb`)");
        return;
    };
    let _ = std::fs::remove_file(layout_file());
    set_display(&xvfb.display);
    let plugin = Rosin::default();
    let params: Arc<RosinParams> = plugin.shared_params();
    let editor = plugin.make_editor();
    let audio = Audio::start(plugin);
    let window = open(&editor);
    let (conn, screen_num) = x11rb::connect(Some(&xvfb.display)).expect("X connection");
    let root = conn.setup().roots[screen_num].root;
    let (win, width, height) = editor_window(&conn, root);
    let (rects, ppp) = layout_with("map", Duration::from_secs(15));
    let (w, h) = rosin_plugin::editor::DEFAULT_SIZE;
    assert_eq!(
        (u32::from(width), u32::from(height)),
        ((w as f32 * ppp) as u32, (h as f32 * ppp) as u32),
        "window size = logical size × scale"
    );
    // Let the note settle into Helmholtz motion and the displays follow it.
    std::thread::sleep(Duration::from_millis(1500));
    let shot = screenshot(&conn, win, width, height);
    if let Some(path) = std::env::var_os("ROSIN_TEST_SHOT") {
        // A raw RGB dump (width, height, then the pixels) for looking at the window
        // (ROSIN_TEST_SHOT_PARAMS: the Parameters page after the click).
        let mut bytes = format!("{} {}\n", shot.width, shot.height).into_bytes();
        bytes.extend(shot.rgb.iter().flatten());
        std::fs::write(path, bytes).expect("writing the screenshot");
    }
    let black = shot.black_tiles(16);
    assert!(
        black.is_empty(),
        "{screen}: {} of 256 tiles unpainted, e.g. {:?}",
        black.len(),
        &black[..black.len().min(8)]
    );
    // The scope's traces: orange bridge force, cyan bow-point velocity.
    let scope = scaled(rects["scope"], ppp);
    let near = |a: [u8; 3], b: [u8; 3]| a.iter().zip(b).all(|(x, y)| x.abs_diff(y) <= 40);
    let orange = shot.count(scope, |p| near(p, [240, 150, 60]));
    let cyan = shot.count(scope, |p| near(p, [80, 200, 230]));
    assert!(
        orange > 200 && cyan > 200,
        "scope: orange {orange}, cyan {cyan}"
    );
    // The map's lines: red Eq. 4, yellow Eq. 11, and the white ring of the operating point.
    let map = scaled(rects["map"], ppp);
    let red = shot.count(map, |p| near(p, [230, 80, 70]));
    let yellow = shot.count(map, |p| near(p, [230, 190, 40]));
    let white = shot.count(map, |p| p.iter().all(|&c| c > 235));
    assert!(
        red > 150 && yellow > 150 && white > 10,
        "map: red {red}, yellow {yellow}, white {white}"
    );
    // A synthetic click: the Parameters tab, then the Stiffness toggle.
    let tab = scaled(rects["tab-Parameters"], ppp);
    click(
        &conn,
        win,
        root,
        (tab[0] + tab[2]) / 2.0,
        (tab[1] + tab[3]) / 2.0,
    );
    layout_with("stiffness", Duration::from_secs(10));
    // Later than egui's double-click interval (0.3 s): a double click resets to the
    // default; and the rectangles of a later frame (a grid's first frame is a sizing pass).
    std::thread::sleep(Duration::from_millis(600));
    let (rects, ppp) = layout_with("stiffness", Duration::from_secs(10));
    let before = params.stiffness.value();
    let toggle = scaled(rects["stiffness"], ppp);
    click(
        &conn,
        win,
        root,
        (toggle[0] + toggle[2]) / 2.0,
        (toggle[1] + toggle[3]) / 2.0,
    );
    let start = Instant::now();
    while params.stiffness.value() == before && start.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_ne!(
        params.stiffness.value(),
        before,
        "the click switched Stiffness"
    );
    if let Some(path) = std::env::var_os("ROSIN_TEST_SHOT_PARAMS") {
        std::thread::sleep(Duration::from_millis(300));
        let shot = screenshot(&conn, win, width, height);
        let mut bytes = format!("{} {}\n", shot.width, shot.height).into_bytes();
        bytes.extend(shot.rgb.iter().flatten());
        std::fs::write(path, bytes).expect("writing the screenshot");
    }
    drop(window);
    let (plugin, _) = audio.finish();
    assert_eq!(plugin.telemetry().readers(), 0);
}

#[test]
fn the_window_is_painted_whole_and_a_click_changes_a_parameter_24_bit() {
    paint_and_click("1280x1024x24");
}

/// A 16-bit visual (the depth of some virtual-display set-ups) paints whole too.
#[test]
fn the_window_is_painted_whole_at_16_bit_depth() {
    paint_and_click("1280x1024x16");
}

/// With an `Xft.dpi: 72` resource (baseview's scale factor is Xft.dpi / 96) the size the
/// editor reports to a host before any window opened is the size baseview opens the
/// window at, and the window is painted whole at 0.75 px per point (the partly painted
/// window of issue 16, docs/plugin.md).
#[test]
fn xft_dpi_scale_factor() {
    xft_dpi("72", "1280x1024x24");
}

/// HiDPI: `Xft.dpi: 192`, two physical pixels per point, on a 2560 × 1600 screen.
#[test]
fn xft_dpi_hidpi() {
    xft_dpi("192", "2560x1600x24");
}

fn xft_dpi(dpi: &str, screen: &str) {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some(xvfb) = start_xvfb(screen) else {
        eprintln!("SKIPPED: Xvfb is not installed (Debian package `xvfb`)");
        return;
    };
    let _ = std::fs::remove_file(layout_file());
    set_display(&xvfb.display);
    let (conn, screen_num) = x11rb::connect(Some(&xvfb.display)).expect("X connection");
    let root = conn.setup().roots[screen_num].root;
    let resources = format!("Xft.dpi:\t{dpi}\n");
    conn.change_property8(
        x11rb::protocol::xproto::PropMode::REPLACE,
        root,
        x11rb::protocol::xproto::AtomEnum::RESOURCE_MANAGER,
        x11rb::protocol::xproto::AtomEnum::STRING,
        resources.as_bytes(),
    )
    .unwrap();
    conn.flush().unwrap();
    let plugin = Rosin::default();
    let editor = plugin.make_editor();
    // What a host asks before it makes the frame the window goes in.
    let reported = editor.size();
    let audio = Audio::start(plugin);
    let window = open(&editor);
    let (win, width, height) = editor_window(&conn, root);
    let (rects, ppp) = layout_with("map", Duration::from_secs(15));
    let scale: f32 = dpi.parse::<f32>().unwrap() / 96.0;
    assert_eq!(ppp, scale);
    assert_eq!(
        (reported.width, reported.height),
        (u32::from(width), u32::from(height)),
        "the size reported to the host is the window's"
    );
    std::thread::sleep(Duration::from_millis(800));
    let shot = screenshot(&conn, win, width, height);
    let painted_cols = (0..shot.width)
        .filter(|&x| (0..shot.height).any(|y| shot.rgb[y * shot.width + x] != [0, 0, 0]))
        .count();
    eprintln!(
        "Xft.dpi {dpi}: window {width}x{height}, pixels_per_point {ppp}, painted columns \
         {painted_cols}, map rect {:?}, black tiles {}",
        rects["map"],
        shot.black_tiles(16).len()
    );
    assert!(shot.black_tiles(16).is_empty());
    drop(window);
    audio.finish();
}

/// Bowing with the mouse: a drag across the bow pad bows the pad's string (D, the third)
/// through the same performer MIDI drives — the telemetry sees it bowed while the button
/// is held, at the speed the drag asks for — and releasing lifts the bow.
#[test]
fn a_drag_on_the_bow_pad_bows_the_string() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some(xvfb) = start_xvfb("1280x1024x24") else {
        eprintln!("SKIPPED: Xvfb is not installed (Debian package `xvfb`)");
        return;
    };
    let _ = std::fs::remove_file(layout_file());
    set_display(&xvfb.display);
    let plugin = Rosin::default();
    let editor = plugin.make_editor();
    let telemetry = plugin.telemetry().clone();
    let audio = Audio::start_with(plugin, false);
    let window = open(&editor);
    let (conn, screen_num) = x11rb::connect(Some(&xvfb.display)).expect("X connection");
    let root = conn.setup().roots[screen_num].root;
    let (win, _, _) = editor_window(&conn, root);
    std::thread::sleep(Duration::from_millis(500));
    let (rects, ppp) = layout_with("bow-pad", Duration::from_secs(15));
    let pad = scaled(rects["bow-pad"], ppp);
    let y = (pad[1] + pad[3]) / 2.0;
    let (x0, x1) = (pad[0] + 20.0, pad[2] - 20.0);
    let reader = telemetry.reader();
    let idle = reader.snapshot();
    assert!(
        !idle.strings.iter().any(|s| s.bowed()),
        "nothing bowed before"
    );
    // Nothing sounds: the window repaints at its idle rate (4 a second), not 60. Measured
    // after the opening has settled: a new window's first ~0.8 s repaint at the frame rate
    // (egui's fade-ins and the tooltip delay of a widget under the pointer), which would
    // count ~7 frames more in 2 s.
    std::thread::sleep(Duration::from_millis(1000));
    let (frames0, t0) = (rosin_plugin::editor::frames(), Instant::now());
    std::thread::sleep(Duration::from_secs(2));
    let idle_fps = (rosin_plugin::editor::frames() - frames0) as f64 / t0.elapsed().as_secs_f64();
    eprintln!("idle editor: {idle_fps:.1} frames a second");
    assert!(
        idle_fps < 7.0,
        "an idle editor repaints at {idle_fps:.1} fps"
    );
    pointer(&conn, win, root, 6, x0, y);
    std::thread::sleep(Duration::from_millis(100));
    pointer(&conn, win, root, 4, x0, y);
    let mut bowed = false;
    let mut speed: f64 = 0.0;
    for step in 1..=40 {
        let x = x0 + (x1 - x0) * step as f32 / 40.0;
        pointer(&conn, win, root, 6, x, y);
        std::thread::sleep(Duration::from_millis(25));
        let snap = reader.snapshot();
        let d = snap.strings[2];
        bowed |= d.bowed() && snap.probe_string == 2;
        speed = speed.max(d.speed_mps.abs());
    }
    pointer(&conn, win, root, 5, x1, y);
    assert!(bowed, "the D string was bowed during the drag");
    assert!(speed > 0.01, "the drag moved the bow: {speed} m/s");
    let start = Instant::now();
    while reader.snapshot().strings[2].bowed() {
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "the bow lifts on release"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    drop(reader);
    drop(window);
    audio.finish();
}

/// Open/close cycles before the memory is measured (glibc's arenas fill).
const WARM_UP_CYCLES: usize = 20;
/// Largest resident-memory growth per cycle after the warm-up, bytes.
const MAX_GROWTH_PER_CYCLE: u64 = 2 << 20;

/// 50 open/close cycles with audio running; then the GUI's CPU at 60 fps.
#[test]
fn open_close_fifty_times_with_audio_running() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some(xvfb) = start_xvfb("1280x1024x24") else {
        eprintln!("SKIPPED: Xvfb is not installed (Debian package `xvfb`)");
        return;
    };
    layout_file();
    set_display(&xvfb.display);
    // One malloc arena, trimmed before each reading: freed memory is reused and returned,
    // so the resident size follows what is really held (each window runs on its own
    // thread, which would otherwise get, and keep, an arena of its own).
    // SAFETY: glibc's mallopt with a documented parameter.
    unsafe { mallopt(M_ARENA_MAX, 1) };
    let plugin = Rosin::default();
    let editor = plugin.make_editor();
    let telemetry = plugin.telemetry().clone();
    let audio = Audio::start(plugin);
    let mut rss_after_warmup = 0;
    for cycle in 0..50 {
        let window = open(&editor);
        let start = Instant::now();
        while rosin_plugin::editor::open_windows() == 0 {
            assert!(start.elapsed() < Duration::from_secs(10), "cycle {cycle}");
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(60));
        assert_eq!(telemetry.readers(), 1, "cycle {cycle}");
        drop(window);
        let start = Instant::now();
        // The window's map refinement worker (docs/plugin.md) ends with it.
        while rosin_plugin::editor::open_windows() > 0
            || telemetry.readers() > 0
            || rosin_plugin::editor::refine_workers() > 0
        {
            assert!(
                start.elapsed() < Duration::from_secs(10),
                "close {cycle}: {} windows, {} readers, {} refinement workers",
                rosin_plugin::editor::open_windows(),
                telemetry.readers(),
                rosin_plugin::editor::refine_workers()
            );
            std::thread::sleep(Duration::from_millis(5));
        }
        if cycle == WARM_UP_CYCLES - 1 {
            rss_after_warmup = rss_bytes();
        }
    }
    // Every window's app (its telemetry reader, map, pad) is dropped on close: the
    // counts above return to zero each cycle. Resident memory is the coarser check: a
    // leak of one window's egui state (fonts, textures: megabytes) per cycle breaks it.
    let growth = rss_bytes().saturating_sub(rss_after_warmup);
    let cycles = 50 - WARM_UP_CYCLES;
    eprintln!("resident memory growth over the last {cycles} open/close cycles: {growth} bytes");
    assert!(
        growth < MAX_GROWTH_PER_CYCLE * cycles as u64,
        "{cycles} open/close cycles grew the resident memory by {growth} bytes"
    );
    // The GUI's cost over 5 s of an open window repainting at 60 fps with the note
    // playing: the CPU of the threads that draw (the test thread's name: the window's
    // threads inherit it; this thread sleeps) and of Mesa's llvmpipe rasteriser threads
    // (the software GPU of a virtual display), per frame drawn.
    let window = open(&editor);
    std::thread::sleep(Duration::from_secs(1));
    assert_eq!(
        rosin_plugin::editor::refine_workers(),
        1,
        "the open window refines its map on one worker thread"
    );
    let me = thread_name();
    let ui0 = rosin_plugin::editor::ui_time_s();
    let map0 = rosin_plugin::editor::map_recomputes();
    // Each window computes the map's curves when it first shows the note (docs/plugin.md
    // gives their cost).
    eprintln!(
        "playability map, over the open/close cycles: {} computations, {:.2} ms each",
        map0.0,
        1e3 * map0.1 / map0.0.max(1) as f64
    );
    let (threads0, frames0, t0) = (
        thread_cpu_by_name(),
        rosin_plugin::editor::frames(),
        Instant::now(),
    );
    let audio0 = audio.cpu_s();
    std::thread::sleep(Duration::from_secs(5));
    let wall = t0.elapsed().as_secs_f64();
    let frames = rosin_plugin::editor::frames() - frames0;
    let ui_s = rosin_plugin::editor::ui_time_s() - ui0;
    let map1 = rosin_plugin::editor::map_recomputes();
    eprintln!(
        "playability map: {} recomputations, {:.2} ms each",
        map1.0 - map0.0,
        1e3 * (map1.1 - map0.1) / (map1.0 - map0.0).max(1) as f64
    );
    let audio_cpu = audio.cpu_s() - audio0;
    let threads = thread_cpu_by_name();
    let delta = |name: &str| {
        threads.get(name).copied().unwrap_or(0.0) - threads0.get(name).copied().unwrap_or(0.0)
    };
    let gui = delta(&me);
    let llvmpipe: f64 = threads
        .keys()
        .filter(|n| n.starts_with("llvmpipe"))
        .map(|n| delta(n))
        .sum();
    drop(window);
    let start = Instant::now();
    while rosin_plugin::editor::refine_workers() > 0 {
        assert!(start.elapsed() < Duration::from_secs(10), "the worker ends");
        std::thread::sleep(Duration::from_millis(5));
    }
    audio.finish();
    let fps = frames as f64 / wall;
    eprintln!(
        "editor open {wall:.1} s: {frames} frames ({fps:.1} fps); GUI thread {:.1} % of a \
         core ({:.2} ms a frame, {:.2} ms of it building the frame); llvmpipe {:.1} %; \
         audio thread {:.1} %",
        100.0 * gui / wall,
        1e3 * gui / frames.max(1) as f64,
        1e3 * ui_s / frames.max(1) as f64,
        100.0 * llvmpipe / wall,
        100.0 * audio_cpu / wall,
    );
    // The server paces the frames (baseview draws on X Present completion, which Xvfb
    // signals at 13–30 Hz depending on the machine's load), so the CPU share is reported,
    // not asserted: a speed figure belongs in BENCHMARKS.md (per-frame numbers and what
    // 60 fps would cost), never in a timed test on a shared machine.
    assert!(fps > 4.0, "the editor repaints continuously: {fps:.1} fps");
}
