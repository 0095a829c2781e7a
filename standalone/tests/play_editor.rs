//! `rosin play` with its editor window, on a virtual X display: the test starts its own
//! `Xvfb` on a free display number and runs the real `rosin play --backend dummy` binary
//! there (the dummy backend needs no sound card, MIDI device or JACK server).
//!
//! - with the window open for 3 s, SIGINT (which closes the window) stops it, exit 0;
//! - the window (found on the display by its title, through x11rb) is painted over its
//!   whole width and height: read back with X11 `GetImage`, every cell of a 4 × 4 grid
//!   holds the panel's colour, not the root window's; then closing it as a window manager
//!   does (`WM_DELETE_WINDOW`) stops `rosin play`, exit 0.
//!
//! Without `Xvfb` (Debian package `xvfb`) the display tests say so and skip.

#![cfg(all(unix, not(target_os = "macos")))]

mod support;

use std::io::Read;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use support::signal;
use x11rb::connection::Connection;
use x11rb::protocol::xproto::{
    AtomEnum, ClientMessageEvent, ConnectionExt as _, EventMask, ImageFormat, MapState, Window,
};

/// An `Xvfb` the test started: killed when dropped, also on a panic.
struct Xvfb {
    child: Child,
    display: String,
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// One `Xvfb` start at a time in this process: two tests picking the same free number at
/// once would both see its socket appear (the loser's server exits) and share one display.
static STARTING: Mutex<()> = Mutex::new(());

/// Start `Xvfb` on the first free display from :90 on, or `None` without Xvfb.
fn start_xvfb() -> Option<Xvfb> {
    let _one_at_a_time = STARTING.lock().unwrap_or_else(|e| e.into_inner());
    let found = Command::new("sh")
        .args(["-c", "command -v Xvfb"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        return None;
    }
    for number in 90..190 {
        let socket = format!("/tmp/.X11-unix/X{number}");
        if Path::new(&socket).exists() || Path::new(&format!("/tmp/.X{number}-lock")).exists() {
            continue;
        }
        let display = format!(":{number}");
        // `-noreset`: Xvfb would otherwise reset when its last client disconnects, and a
        // connection made meanwhile is refused (as plugin/tests/support/gui.rs found).
        let mut child = Command::new("Xvfb")
            .args([
                &display,
                "-screen",
                "0",
                "1280x1024x24",
                "-nolisten",
                "tcp",
                "-noreset",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("starting Xvfb");
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {
            if Path::new(&socket).exists() {
                // Ours only if our server still runs: another process's Xvfb that took the
                // number first made the socket, and ours exits on finding its lock file.
                std::thread::sleep(Duration::from_millis(200));
                if child.try_wait().unwrap().is_none() {
                    return Some(Xvfb { child, display });
                }
                break;
            }
            if child.try_wait().unwrap().is_some() {
                break; // lost a race for this number: try the next one
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = child.kill();
        let _ = child.wait();
    }
    panic!("no free X display number in :90..:190 for Xvfb");
}

/// A child's stderr, collected as it comes by a thread.
struct Stderr {
    text: Arc<Mutex<String>>,
    reader: std::thread::JoinHandle<()>,
}

impl Stderr {
    fn collect(child: &mut Child) -> Self {
        let mut pipe = child.stderr.take().expect("stderr piped");
        let text = Arc::new(Mutex::new(String::new()));
        let reader = {
            let text = text.clone();
            std::thread::spawn(move || {
                let mut buf = [0u8; 4096];
                while let Ok(n) = pipe.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    text.lock()
                        .unwrap()
                        .push_str(&String::from_utf8_lossy(&buf[..n]));
                }
            })
        };
        Self { text, reader }
    }

    fn text(&self) -> String {
        self.text.lock().unwrap().clone()
    }

    /// Wait until the text contains `what` (panics after `timeout` or if `child` exits).
    fn wait_for(&self, child: &mut Child, what: &str, timeout: Duration) {
        let start = Instant::now();
        while !self.text().contains(what) {
            if let Some(status) = child.try_wait().unwrap() {
                panic!(
                    "rosin play exited ({status}) before {what:?}:\n{}",
                    self.text()
                );
            }
            if start.elapsed() > timeout {
                let _ = child.kill();
                panic!("no {what:?} within {timeout:?}:\n{}", self.text());
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// SIGINT `child`, wait (at most 10 s) and return the exit status and all of stderr.
    fn interrupt(self, child: &mut Child) -> (std::process::ExitStatus, String) {
        assert!(signal(child, "-INT").expect("running kill").success());
        self.finish(child)
    }

    /// Wait (at most 10 s) for `child` to exit; its exit status and all of stderr.
    fn finish(self, child: &mut Child) -> (std::process::ExitStatus, String) {
        let start = Instant::now();
        let status = loop {
            if let Some(status) = child.try_wait().unwrap() {
                break status;
            }
            if start.elapsed() > Duration::from_secs(10) {
                child.kill().unwrap();
                panic!("rosin play did not stop within 10 s:\n{}", self.text());
            }
            std::thread::sleep(Duration::from_millis(50));
        };
        self.reader.join().unwrap();
        let text = self.text.lock().unwrap().clone();
        (status, text)
    }
}

/// What nice-plug's standalone prints once it runs without a window (its Ctrl-C handler
/// is installed by then).
const HEADLESS_RUNNING: &str = "blocking indefinitely";

/// `rosin play` on the dummy backend with its editor on `display`, once the window has
/// announced itself on stderr.
fn play_with_window(display: &str) -> (Child, Stderr) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rosin"))
        .args(["play", "--backend", "dummy", "--period-size", "256"])
        .env("DISPLAY", display)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting rosin play");
    let stderr = Stderr::collect(&mut child);
    stderr.wait_for(&mut child, "editor window open", Duration::from_secs(30));
    (child, stderr)
}

#[test]
fn play_opens_the_editor_on_a_virtual_display_and_stops_on_sigint() {
    let Some(xvfb) = start_xvfb() else {
        eprintln!("SKIPPED: Xvfb is not installed (Debian package `xvfb`)");
        return;
    };
    let (mut child, stderr) = play_with_window(&xvfb.display);
    std::thread::sleep(Duration::from_secs(3));
    assert!(
        child.try_wait().unwrap().is_none(),
        "rosin play exited with the window open:\n{}",
        stderr.text()
    );
    let (status, stderr) = stderr.interrupt(&mut child);
    assert!(status.success(), "exit {status}\n{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!stderr.contains("Failed to open editor"), "{stderr}");
}

/// Without a display `rosin play` runs headless (no window, a note on stderr) and still
/// stops cleanly; `--no-gui` does the same without the note.
#[test]
fn play_without_a_display_runs_headless() {
    for (display, flag, note) in [
        (None, None, true),
        (Some(":1234"), None, true),
        (Some(":1234"), Some("--no-gui"), false),
    ] {
        let mut command = Command::new(env!("CARGO_BIN_EXE_rosin"));
        command.args(["play", "--backend", "dummy"]);
        if let Some(flag) = flag {
            command.arg(flag);
        }
        match display {
            Some(d) => command.env("DISPLAY", d),
            None => command.env_remove("DISPLAY"),
        };
        let mut child = command
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("starting rosin play");
        let stderr = Stderr::collect(&mut child);
        stderr.wait_for(&mut child, HEADLESS_RUNNING, Duration::from_secs(30));
        std::thread::sleep(Duration::from_secs(1));
        assert!(child.try_wait().unwrap().is_none(), "{display:?} {flag:?}");
        let (status, stderr) = stderr.interrupt(&mut child);
        assert!(status.success(), "{display:?} {flag:?}: {stderr}");
        assert_eq!(
            stderr.contains("running without the editor window"),
            note,
            "{display:?} {flag:?}: {stderr}"
        );
        assert!(!stderr.contains("editor window open"), "{stderr}");
    }
}

/// The title `rosin play`'s window carries (`WM_NAME`, set by the editor).
const WINDOW_TITLE: &[u8] = b"Rosin";
/// Cells of the grid the painted check divides the window into, per side.
const GRID: usize = 4;
/// Least share of a cell's pixels in the panel's colour. The displays are drawn on the
/// panel's own background (docs/plugin.md, "Painting"), so every cell of the window is
/// largely panel: measured 0.16–0.97 per cell of a 4 × 4 grid at 1000 × 720 (the least
/// where the map's shaded wedge lies).
const MIN_PANEL_SHARE: f64 = 0.1;
/// Longest wait for the window to be painted whole.
const PAINT_TIMEOUT: Duration = Duration::from_secs(20);
/// Width of the window's border strips, px: the panel's margin (8 px), so each strip is
/// panel only (measured: all of it).
const EDGE_PX: usize = 4;
/// Least share of each border strip's pixels in the panel's colour.
const MIN_EDGE_SHARE: f64 = 0.9;

/// A window read back from the X server: RGB per pixel, row-major.
struct Shot {
    width: usize,
    height: usize,
    rgb: Vec<[u8; 3]>,
}

impl Shot {
    /// The colour most pixels have.
    fn commonest(&self) -> [u8; 3] {
        let mut counts = std::collections::HashMap::new();
        for p in &self.rgb {
            *counts.entry(*p).or_insert(0usize) += 1;
        }
        counts.into_iter().max_by_key(|&(_, n)| n).unwrap().0
    }

    /// The share of the pixels of `x0..x1` × `y0..y1` that are `colour`.
    fn share(&self, [x0, x1, y0, y1]: [usize; 4], colour: [u8; 3]) -> f64 {
        let n = (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| self.rgb[y * self.width + x] == colour)
            .count();
        n as f64 / ((x1 - x0) * (y1 - y0)).max(1) as f64
    }

    /// The share of `colour` in each cell of a [`GRID`] × [`GRID`] grid, row by row.
    fn shares(&self, colour: [u8; 3]) -> Vec<f64> {
        (0..GRID * GRID)
            .map(|k| {
                let (tx, ty) = (k % GRID, k / GRID);
                let xs = (tx * self.width / GRID, (tx + 1) * self.width / GRID);
                let ys = (ty * self.height / GRID, (ty + 1) * self.height / GRID);
                self.share([xs.0, xs.1, ys.0, ys.1], colour)
            })
            .collect()
    }

    /// The share of `colour` in the left, right, top and bottom strips [`EDGE_PX`] wide.
    fn edge_shares(&self, colour: [u8; 3]) -> [f64; 4] {
        let (w, h, e) = (self.width, self.height, EDGE_PX);
        [
            [0, e, 0, h],
            [w - e, w, 0, h],
            [0, w, 0, e],
            [0, w, h - e, h],
        ]
        .map(|area| self.share(area, colour))
    }
}

/// Why the window is not painted whole, or `None`: its commonest colour must be the
/// panel's `panel` (what the window is cleared to), not the root window's `root`; every
/// cell of the grid must hold at least [`MIN_PANEL_SHARE`] of it, and each border strip
/// [`MIN_EDGE_SHARE`] (which catches an unpainted strip narrower than a cell).
fn unpainted(shot: &Shot, panel: [u8; 3], root: [u8; 3]) -> Option<String> {
    let commonest = shot.commonest();
    if commonest != panel || commonest == root {
        return Some(format!(
            "the commonest colour is {commonest:?}, not the panel's {panel:?} (root {root:?})"
        ));
    }
    let mut bad: Vec<String> = shot
        .shares(panel)
        .iter()
        .enumerate()
        .filter(|(_, s)| **s < MIN_PANEL_SHARE)
        .map(|(k, s)| format!("cell ({}, {}): {s:.2}", k % GRID, k / GRID))
        .collect();
    let cells = bad.len();
    for (name, s) in ["left", "right", "top", "bottom"]
        .iter()
        .zip(shot.edge_shares(panel))
    {
        if s < MIN_EDGE_SHARE {
            bad.push(format!("{name} edge: {s:.2}"));
        }
    }
    (!bad.is_empty()).then(|| {
        format!(
            "{cells} of {} cells below {MIN_PANEL_SHARE} of the panel's colour {panel:?}, \
             edges below {MIN_EDGE_SHARE}: {}",
            GRID * GRID,
            bad.join(", ")
        )
    })
}

/// The window titled [`WINDOW_TITLE`] among the root's mapped children (Xvfb has no
/// window manager: top-level windows are the root's children), with its size.
fn find_window(conn: &impl Connection, root: Window) -> Option<(Window, u16, u16)> {
    let tree = conn.query_tree(root).ok()?.reply().ok()?;
    tree.children.into_iter().find_map(|w| {
        let attrs = conn.get_window_attributes(w).ok()?.reply().ok()?;
        if attrs.map_state != MapState::VIEWABLE {
            return None;
        }
        let name = conn
            .get_property(false, w, AtomEnum::WM_NAME, AtomEnum::STRING, 0, 64)
            .ok()?
            .reply()
            .ok()?;
        if name.value != WINDOW_TITLE {
            return None;
        }
        let g = conn.get_geometry(w).ok()?.reply().ok()?;
        Some((w, g.width, g.height))
    })
}

/// `window`'s pixels (`x, y, width, height` of it) at 24-bit depth (Xvfb's `x24` screen:
/// 4 bytes a pixel, blue first).
fn grab(conn: &impl Connection, window: Window, area: [u16; 4]) -> Shot {
    let [x, y, width, height] = area;
    let image = conn
        .get_image(
            ImageFormat::Z_PIXMAP,
            window,
            x as i16,
            y as i16,
            width,
            height,
            !0,
        )
        .unwrap()
        .reply()
        .expect("GetImage");
    assert_eq!(image.depth, 24, "the test's Xvfb screen is 24-bit");
    let (w, h) = (usize::from(width), usize::from(height));
    let rgb = image
        .data
        .chunks_exact(4)
        .take(w * h)
        .map(|p| [p[2], p[1], p[0]])
        .collect();
    Shot {
        width: w,
        height: h,
        rgb,
    }
}

/// Close `window` as a window manager's close button does: a `WM_PROTOCOLS` client message
/// carrying `WM_DELETE_WINDOW` (ICCCM §4.2.8.1), which baseview turns into a close request.
fn close_as_a_window_manager(conn: &impl Connection, window: Window) {
    let atom = |name: &[u8]| conn.intern_atom(false, name).unwrap().reply().unwrap().atom;
    let (protocols, delete) = (atom(b"WM_PROTOCOLS"), atom(b"WM_DELETE_WINDOW"));
    let event = ClientMessageEvent::new(32, window, protocols, [delete, 0, 0, 0, 0]);
    conn.send_event(false, window, EventMask::NO_EVENT, event)
        .unwrap();
    conn.flush().unwrap();
}

#[test]
fn play_paints_its_whole_window_and_stops_when_it_is_closed() {
    let Some(xvfb) = start_xvfb() else {
        eprintln!("SKIPPED: Xvfb is not installed (Debian package `xvfb`)");
        return;
    };
    let (mut child, stderr) = play_with_window(&xvfb.display);
    let (conn, screen_num) = x11rb::connect(Some(&xvfb.display)).expect("X connection");
    let screen = &conn.setup().roots[screen_num];
    let (root, screen_w, screen_h) = (screen.root, screen.width_in_pixels, screen.height_in_pixels);
    let start = Instant::now();
    let (window, width, height) = loop {
        if let Some(found) = find_window(&conn, root) {
            break found;
        }
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "no mapped window titled {:?} on {}:\n{}",
            String::from_utf8_lossy(WINDOW_TITLE),
            xvfb.display,
            stderr.text()
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    // A plain Xvfb has no Xft.dpi resource: scale 1, the default logical size in pixels.
    let (w, h) = rosin_plugin::editor::DEFAULT_SIZE;
    assert_eq!((u32::from(width), u32::from(height)), (w, h), "window size");
    assert!(
        width < screen_w && height < screen_h,
        "the root shows beside the window"
    );
    // The pointer out of the window (Xvfb starts it at the screen's centre, over the map,
    // whose tooltip would then cover part of the window).
    let (corner_x, corner_y) = ((screen_w - 1) as i16, (screen_h - 1) as i16);
    conn.warp_pointer(x11rb::NONE, root, 0, 0, 0, 0, corner_x, corner_y)
        .unwrap();
    conn.flush().unwrap();
    // The root's own colour, in the corner of the screen the window does not cover.
    let root_colour = grab(&conn, root, [screen_w - 8, screen_h - 8, 8, 8]).commonest();
    let panel = rosin_plugin::editor::paint::panel_rgb();
    // The first frames come after the GL context and the fonts (a second or more on a
    // loaded machine): read the window back until it is painted, at most `PAINT_TIMEOUT`.
    let start = Instant::now();
    let (shot, why) = loop {
        std::thread::sleep(Duration::from_millis(250));
        let shot = grab(&conn, window, [0, 0, width, height]);
        let why = unpainted(&shot, panel, root_colour);
        if why.is_none() || start.elapsed() > PAINT_TIMEOUT {
            break (shot, why);
        }
    };
    if let Some(path) = std::env::var_os("ROSIN_TEST_SHOT") {
        // A binary PPM of the window, to look at.
        let mut bytes = format!("P6\n{} {}\n255\n", shot.width, shot.height).into_bytes();
        bytes.extend(shot.rgb.iter().flatten());
        std::fs::write(path, bytes).expect("writing the screenshot");
    }
    eprintln!(
        "rosin play window {width} x {height} after {:.1} s: commonest colour {:?}, the \
         panel's {panel:?} (root {root_colour:?}); the panel's share per cell of a {GRID} x \
         {GRID} grid {:.2?}, of the left, right, top and bottom edges {:.2?}",
        start.elapsed().as_secs_f64(),
        shot.commonest(),
        shot.shares(panel),
        shot.edge_shares(panel),
    );
    if let Some(why) = why {
        let _ = child.kill();
        panic!("the rosin play window is not painted whole: {why}");
    }
    assert!(child.try_wait().unwrap().is_none(), "{}", stderr.text());
    close_as_a_window_manager(&conn, window);
    let (status, stderr) = stderr.finish(&mut child);
    assert!(status.success(), "exit {status}\n{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// The painted check fails on a window painted over only its left 600 of 800 px (the
/// partly painted window of issue 16), and on one showing the root, and passes on a
/// whole one.
#[test]
fn the_painted_check_catches_a_partly_painted_window() {
    let (panel, root) = ([27, 27, 27], [0, 0, 0]);
    let shot = |painted_px: usize| Shot {
        width: 800,
        height: 560,
        rgb: (0..800 * 560)
            .map(|k| if k % 800 < painted_px { panel } else { root })
            .collect(),
    };
    assert_eq!(unpainted(&shot(800), panel, root), None);
    let why = unpainted(&shot(600), panel, root).expect("600 of 800 px painted: rejected");
    assert!(why.starts_with("4 of 16 cells"), "{why}");
    let why = unpainted(&shot(780), panel, root).expect("a 20-px strip unpainted");
    assert!(why.contains("right edge: 0.00"), "{why}");
    assert!(unpainted(&shot(0), panel, root).is_some());
    // The window showing the root's colour (a grey root), or cleared to the wrong colour.
    let grey = [90, 90, 90];
    let flat = |colour| Shot {
        width: 80,
        height: 80,
        rgb: vec![colour; 6400],
    };
    assert!(unpainted(&flat(grey), grey, grey).is_some());
    assert!(unpainted(&flat([3, 3, 3]), panel, root).is_some());
}
