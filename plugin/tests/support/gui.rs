//! Helpers of `tests/editor_gui.rs`: a private Xvfb, the plugin rendering on an audio
//! thread, a test GUI context, screenshots (GetImage) and synthetic pointer events (XTEST)
//! through x11rb, the editor's layout file, CPU and memory readings.

#![allow(dead_code)]

use nice_plug::context::gui::{GuiContext, GuiContextInner};
use nice_plug::context::process::SendEventError;
use nice_plug::editor::Editor;
use nice_plug::midi::{Channel, Key, VoiceID};
use nice_plug::params::internals::ParamPtr;
use nice_plug::prelude::*;
use rosin_plugin::{Rosin, Task};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};
use x11rb::connection::Connection;
use x11rb::protocol::xproto::{ConnectionExt as _, ImageFormat, Window};
use x11rb::protocol::xtest::ConnectionExt as _;

/// An `Xvfb` the test started (it stops once this process has exited).
pub struct Xvfb {
    pub display: String,
}

/// Start `Xvfb` with `screen` (e.g. `1280x1024x24`) on the first free display from :60.
pub fn start_xvfb(screen: &str) -> Option<Xvfb> {
    start_xvfb_with(screen, "")
}

/// As [`start_xvfb`], with more server options (e.g. `-dpi 192`; Present cannot be switched off in Xvfb).
pub fn start_xvfb_with(screen: &str, options: &str) -> Option<Xvfb> {
    let found = Command::new("sh")
        .args(["-c", "command -v Xvfb"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        return None;
    }
    for number in 60..90 {
        let socket = format!("/tmp/.X11-unix/X{number}");
        if Path::new(&socket).exists() || Path::new(&format!("/tmp/.X{number}-lock")).exists() {
            continue;
        }
        let display = format!(":{number}");
        // `-noreset`: without it Xvfb resets whenever its last client disconnects (the
        // readiness probe below), and a connection made meanwhile is refused or reset.
        // Xvfb outlives the test that started it (a window's clipboard thread keeps its X
        // connection until the process ends, and Xlib exits the process when the server
        // goes first): a shell watches this process and stops Xvfb after it has exited.
        let script = format!(
            "Xvfb {display} -screen 0 {screen} -nolisten tcp -noreset {options} >/dev/null 2>&1 & x=$!; \
             trap 'kill $x' EXIT; while kill -0 {} 2>/dev/null && kill -0 $x 2>/dev/null; \
             do sleep 0.2; done",
            std::process::id()
        );
        let mut child = Command::new("sh")
            .args(["-c", &script])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("starting Xvfb");
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {
            // Ready once it accepts a connection.
            if Path::new(&socket).exists() && x11rb::connect(Some(&display)).is_ok() {
                // The shell is reaped by init once this process has exited.
                std::mem::forget(child);
                return Some(Xvfb { display });
            }
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = child.kill();
        let _ = child.wait();
    }
    panic!("no free X display number in :60..:90 for Xvfb");
}

/// The GUI tests share one process environment (DISPLAY, the layout file): one at a time.
pub static SERIAL: Mutex<()> = Mutex::new(());
/// The layout file of this process's windows.
pub static LAYOUT_FILE: OnceLock<PathBuf> = OnceLock::new();

pub fn layout_file() -> &'static Path {
    LAYOUT_FILE.get_or_init(|| {
        let path =
            std::env::temp_dir().join(format!("rosin-editor-layout-{}.txt", std::process::id()));
        // SAFETY: set once, before any window (or other thread reading the environment)
        // exists; the tests that use it are serialised by SERIAL.
        unsafe { std::env::set_var(rosin_plugin::editor::layout::LAYOUT_ENV, &path) };
        path
    })
}

pub fn set_display(display: &str) {
    // SAFETY: the GUI tests are serialised (SERIAL) and no window is open while it changes.
    unsafe { std::env::set_var("DISPLAY", display) };
}

/// A GUI context that sets parameters directly, as a host does between blocks.
pub struct TestGui;

impl GuiContextInner for TestGui {
    fn plugin_api(&self) -> PluginApi {
        PluginApi::Standalone
    }
    unsafe fn raw_begin_set_parameter(&self, _param: ParamPtr) {}
    unsafe fn raw_set_parameter_normalized(&self, param: ParamPtr, normalized: f32) {
        // SAFETY: the editor passes pointers from the plugin's own param map.
        unsafe {
            param._internal_set_normalized_value(normalized);
        }
    }
    unsafe fn raw_end_set_parameter(&self, _param: ParamPtr) {}
    fn get_state(&self) -> nice_plug::prelude::PluginState {
        panic!("the editor does not read the state")
    }
    fn set_state(&self, _state: nice_plug::prelude::PluginState) {
        panic!("the editor does not set the state")
    }
    fn request_restart(&self) {}
}

/// A process context with this block's events.
pub struct Events(Vec<NoteEvent<()>>, Transport);

impl ProcessContext<Rosin> for Events {
    fn plugin_api(&self) -> PluginApi {
        PluginApi::Clap
    }
    fn execute_background(&self, _task: Task) {}
    fn execute_gui(&self, _task: Task) {}
    fn transport(&self) -> &Transport {
        &self.1
    }
    fn next_event(&mut self) -> Option<NoteEvent<()>> {
        self.0.pop()
    }
    fn try_send_event(
        &mut self,
        event: NoteEvent<()>,
    ) -> Result<(), (NoteEvent<()>, SendEventError)> {
        Err((event, SendEventError::NoOutputBuffer))
    }
    fn set_latency_samples(&self, _samples: u32) {}
    fn request_restart(&self) {}
    fn set_current_voice_capacity(&self, _capacity: u32) {}
}

pub struct Activation;

impl ActivateContext<Rosin> for Activation {
    fn plugin_api(&self) -> PluginApi {
        PluginApi::Clap
    }
    fn execute(&self, _task: Task) {}
    fn set_latency_samples(&self, _samples: u32) {}
    fn set_current_voice_capacity(&self, _capacity: u32) {}
}

/// The plugin rendering in real time on its own thread (a D3 bowed), until stopped.
pub struct Audio {
    stop: Arc<AtomicBool>,
    /// The audio thread's CPU time so far, ns (updated every block).
    cpu_ns: Arc<std::sync::atomic::AtomicU64>,
    thread: Option<std::thread::JoinHandle<(Rosin, f64)>>,
}

pub const BLOCK: usize = 256;

impl Audio {
    /// The plugin rendering, a D3 bowed from the start.
    pub fn start(plugin: Rosin) -> Self {
        Self::start_with(plugin, true)
    }

    /// The plugin rendering, with or without the D3.
    pub fn start_with(mut plugin: Rosin, note: bool) -> Self {
        let config = BufferConfig {
            sample_rate: 48_000.0,
            min_buffer_size: None,
            max_buffer_size: BLOCK as u32,
            process_mode: ProcessMode::Realtime,
        };
        assert!(plugin.activate(&Rosin::AUDIO_IO_LAYOUTS[0], &config, &mut Activation));
        plugin.reset();
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let cpu_ns = Arc::new(std::sync::atomic::AtomicU64::new(0));
        let cpu_out = cpu_ns.clone();
        let thread = std::thread::spawn(move || {
            let mut out = [vec![0.0f32; BLOCK], vec![0.0f32; BLOCK]];
            let mut first = note;
            let block_time = Duration::from_secs_f64(BLOCK as f64 / 48_000.0);
            let cpu0 = thread_cpu_s();
            let mut next = Instant::now();
            while !flag.load(Ordering::Relaxed) {
                let events = if first {
                    vec![NoteEvent::NoteOn {
                        timing: 0,
                        voice_id: VoiceID::Wildcard,
                        channel: Channel::Number(0),
                        key: Key::Number(50),
                        velocity: 0.7,
                    }]
                } else {
                    vec![]
                };
                first = false;
                let mut context = Events(events, Transport::new(48_000.0));
                let mut buffer = Buffer::default();
                // SAFETY: the slices outlive `buffer` and are BLOCK long.
                unsafe {
                    buffer.set_slices(BLOCK, |slices| {
                        for channel in out.iter_mut() {
                            slices.push(channel);
                        }
                    });
                }
                let mut aux = AuxiliaryBuffers {
                    inputs: &mut [],
                    outputs: &mut [],
                };
                nice_assert_no_alloc::assert_no_alloc(|| {
                    plugin.process(&mut buffer, &mut aux, &mut context)
                });
                cpu_out.store(((thread_cpu_s() - cpu0) * 1e9) as u64, Ordering::Relaxed);
                next += block_time;
                if let Some(wait) = next.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                } else {
                    next = Instant::now();
                }
            }
            (plugin, thread_cpu_s() - cpu0)
        });
        Self {
            stop,
            cpu_ns,
            thread: Some(thread),
        }
    }

    /// The audio thread's CPU time so far, s.
    pub fn cpu_s(&self) -> f64 {
        self.cpu_ns.load(Ordering::Relaxed) as f64 * 1e-9
    }

    /// Stop; the plugin and the audio thread's CPU time, s.
    pub fn finish(mut self) -> (Rosin, f64) {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.take().unwrap().join().expect("audio thread")
    }
}

impl Drop for Audio {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

pub fn thread_cpu_s() -> f64 {
    let mut ts = libc_timespec();
    // SAFETY: a valid timespec; a constant clock id.
    unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.0 as f64 + ts.1 as f64 * 1e-9
}

// The two clock calls without a libc dependency in this test crate.
#[repr(C)]
pub struct Timespec(i64, i64);
pub fn libc_timespec() -> Timespec {
    Timespec(0, 0)
}
pub const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
unsafe extern "C" {
    pub fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
}

unsafe extern "C" {
    pub fn mallopt(param: i32, value: i32) -> i32;
    pub fn malloc_trim(pad: usize) -> i32;
}

/// glibc's `M_ARENA_MAX`.
pub const M_ARENA_MAX: i32 = -8;

/// Resident memory of this process after returning glibc's free memory, bytes.
pub fn rss_bytes() -> u64 {
    // SAFETY: glibc's malloc_trim takes a size and only releases free memory.
    unsafe { malloc_trim(0) };
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    pages * 4096
}

/// CPU time of every thread of this process by name (summed), s, from
/// `/proc/self/task/*/stat` (utime + stime at 100 ticks/s).
pub fn thread_cpu_by_name() -> BTreeMap<String, f64> {
    let mut out = BTreeMap::new();
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else {
        return out;
    };
    for task in tasks.flatten() {
        let Ok(stat) = std::fs::read_to_string(task.path().join("stat")) else {
            continue;
        };
        let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else {
            continue;
        };
        let name = stat[open + 1..close].to_owned();
        let fields: Vec<&str> = stat[close + 2..].split_whitespace().collect();
        let ticks: f64 = fields.get(11..13).map_or(0.0, |f| {
            f.iter().filter_map(|v| v.parse::<f64>().ok()).sum()
        });
        *out.entry(name).or_insert(0.0) += ticks / 100.0;
    }
    out
}

/// CPU time of every thread of this process, by thread id: (name, s), from
/// `/proc/self/task/*/schedstat` (nanoseconds on the CPU) and `comm`.
pub fn task_cpu() -> BTreeMap<u32, (String, f64)> {
    let mut out = BTreeMap::new();
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else {
        return out;
    };
    for task in tasks.flatten() {
        let Some(tid) = task.file_name().to_str().and_then(|t| t.parse().ok()) else {
            continue;
        };
        let name = std::fs::read_to_string(task.path().join("comm")).unwrap_or_default();
        let ns: f64 = std::fs::read_to_string(task.path().join("schedstat"))
            .ok()
            .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()))
            .unwrap_or(0.0);
        out.insert(tid, (name.trim().to_owned(), ns * 1e-9));
    }
    out
}

/// CPU time of process `pid` (user + system), s, from `/proc/PID/stat`; 0 if gone.
pub fn process_cpu_s(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let Some(close) = stat.rfind(')') else {
        return 0.0;
    };
    let fields: Vec<&str> = stat[close + 2..].split_whitespace().collect();
    fields.get(11..13).map_or(0.0, |f| {
        f.iter().filter_map(|v| v.parse::<f64>().ok()).sum::<f64>() / 100.0
    })
}

/// The process id of the `Xvfb` serving `display`, from `/proc/*/cmdline`.
pub fn xvfb_pid(display: &str) -> Option<u32> {
    for entry in std::fs::read_dir("/proc").ok()?.flatten() {
        let Some(pid) = entry.file_name().to_str().and_then(|p| p.parse().ok()) else {
            continue;
        };
        let cmd = std::fs::read(entry.path().join("cmdline")).unwrap_or_default();
        let args: Vec<&[u8]> = cmd.split(|&b| b == 0).collect();
        if args.first().is_some_and(|a| a.ends_with(b"Xvfb"))
            && args.get(1).is_some_and(|a| *a == display.as_bytes())
        {
            return Some(pid);
        }
    }
    None
}

/// This thread's name as the kernel has it (15 characters at most).
pub fn thread_name() -> String {
    std::fs::read_to_string("/proc/thread-self/comm")
        .map(|s| s.trim().to_owned())
        .unwrap_or_default()
}

/// An open editor window; dropping it closes the window and waits (up to 10 s) until the
/// threads the window started have exited.
///
/// The window thread (it inherits the opener's name) and Mesa's `llvmpipe-*` threads end
/// a moment after the window closes, running their thread-local destructors on the way
/// out. If the process exits meanwhile — the test harness returning after the last test —
/// libEGL's exit-time destructor frees the same per-thread state a second time: a
/// "double free or corruption" abort after every test has passed (seen in about one run
/// of four). Waiting here keeps the process from exiting with a window thread alive.
pub struct OpenEditor {
    spawned: Option<
        nice_plug::editor::SpawnedEditor<<rosin_plugin::editor::RosinEditor as Editor>::Handle>,
    >,
    /// The threads alive before the window opened (by id), and the opener's name.
    before: std::collections::BTreeSet<u32>,
    name: String,
}

impl Drop for OpenEditor {
    fn drop(&mut self) {
        drop(self.spawned.take());
        let start = Instant::now();
        loop {
            let lingering = task_cpu().into_iter().any(|(tid, (name, _))| {
                !self.before.contains(&tid) && (name == self.name || name.starts_with("llvmpipe"))
            });
            if !lingering {
                return;
            }
            if start.elapsed() > Duration::from_secs(10) {
                eprintln!("a window's thread is still alive 10 s after it closed");
                return;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

pub fn open(editor: &rosin_plugin::editor::RosinEditor) -> OpenEditor {
    use nice_plug::editor::EditorHandle;
    let before = task_cpu().into_keys().collect();
    let name = thread_name();
    // A safety net: a server still starting (or resetting) refuses a connection.
    let mut tries = 0;
    let spawned = loop {
        match editor.spawn(None, false, None, GuiContext::new(Arc::new(TestGui)), None) {
            Ok(spawned) => break spawned,
            Err(err) if tries < 3 => {
                eprintln!("the editor did not open ({err}); again");
                tries += 1;
                std::thread::sleep(Duration::from_millis(300));
            }
            Err(err) => panic!("the editor does not open: {err}"),
        }
    };
    spawned.handle.show(&spawned.window).expect("shown");
    OpenEditor {
        spawned: Some(spawned),
        before,
        name,
    }
}

/// The layout file's rectangles (logical px) and pixels per point, once `name` is in it.
pub fn layout_with(name: &str, timeout: Duration) -> (BTreeMap<String, [f32; 4]>, f32) {
    let start = Instant::now();
    loop {
        let text = std::fs::read_to_string(layout_file()).unwrap_or_default();
        let mut rects = BTreeMap::new();
        let mut ppp = 0.0;
        for line in text.lines() {
            let parts: Vec<&str> = line.split_whitespace().collect();
            match parts[..] {
                ["pixels_per_point", p] => ppp = p.parse().unwrap_or(0.0),
                [n, a, b, c, d] => {
                    let v = [a, b, c, d].map(|x| x.parse::<f32>().unwrap_or(f32::NAN));
                    rects.insert(n.to_owned(), v);
                }
                _ => (),
            }
        }
        if rects.contains_key(name) && ppp > 0.0 {
            return (rects, ppp);
        }
        assert!(
            start.elapsed() < timeout,
            "no {name:?} in the editor's layout file within {timeout:?}:\n{text}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The X window the editor opened: the mapped child of the root whose size is largest.
pub fn editor_window(conn: &impl Connection, root: Window) -> (Window, u16, u16) {
    let start = Instant::now();
    loop {
        let tree = conn.query_tree(root).unwrap().reply().unwrap();
        let mut best = None;
        for w in tree.children {
            let attrs = conn.get_window_attributes(w).unwrap().reply().unwrap();
            if attrs.map_state != x11rb::protocol::xproto::MapState::VIEWABLE {
                continue;
            }
            let g = conn.get_geometry(w).unwrap().reply().unwrap();
            let area = u32::from(g.width) * u32::from(g.height);
            if best.is_none_or(|(_, a, _, _)| area > a) {
                best = Some((w, area, g.width, g.height));
            }
        }
        if let Some((w, _, width, height)) = best {
            return (w, width, height);
        }
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "no editor window"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// A screenshot of `window`: RGB per pixel, row-major.
pub struct Shot {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<[u8; 3]>,
}

pub fn screenshot(conn: &impl Connection, window: Window, width: u16, height: u16) -> Shot {
    let depth = conn.get_geometry(window).unwrap().reply().unwrap().depth;
    let image = conn
        .get_image(ImageFormat::Z_PIXMAP, window, 0, 0, width, height, !0)
        .unwrap()
        .reply()
        .expect("GetImage of the editor window");
    let (w, h) = (usize::from(width), usize::from(height));
    let data = &image.data;
    let rgb = match depth {
        24 | 32 => data
            .chunks_exact(4)
            .take(w * h)
            .map(|p| [p[2], p[1], p[0]])
            .collect(),
        16 => data
            .chunks_exact(2)
            .take(w * h)
            .map(|p| {
                let v = u16::from_le_bytes([p[0], p[1]]);
                let r = ((v >> 11) & 0x1f) as u8;
                let g = ((v >> 5) & 0x3f) as u8;
                let b = (v & 0x1f) as u8;
                [r << 3, g << 2, b << 3]
            })
            .collect(),
        d => panic!("unexpected depth {d}"),
    };
    Shot {
        width: w,
        height: h,
        rgb,
    }
}

impl Shot {
    /// Tiles (of `n` × `n`) that are entirely black (never painted).
    pub fn black_tiles(&self, n: usize) -> Vec<(usize, usize)> {
        let mut out = vec![];
        for ty in 0..n {
            for tx in 0..n {
                let (x0, x1) = (tx * self.width / n, (tx + 1) * self.width / n);
                let (y0, y1) = (ty * self.height / n, (ty + 1) * self.height / n);
                let painted =
                    (y0..y1).any(|y| (x0..x1).any(|x| self.rgb[y * self.width + x] != [0, 0, 0]));
                if !painted {
                    out.push((tx, ty));
                }
            }
        }
        out
    }

    /// Pixels in `rect` (physical px) for which `pred` holds.
    pub fn count(&self, rect: [f32; 4], pred: impl Fn([u8; 3]) -> bool) -> usize {
        let x0 = (rect[0].max(0.0) as usize).min(self.width);
        let x1 = (rect[2].max(0.0) as usize).min(self.width);
        let y0 = (rect[1].max(0.0) as usize).min(self.height);
        let y1 = (rect[3].max(0.0) as usize).min(self.height);
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| pred(self.rgb[y * self.width + x]))
            .count()
    }
}

pub fn scaled(rect: [f32; 4], ppp: f32) -> [f32; 4] {
    rect.map(|v| v * ppp)
}

/// Click (press and release the left button) at window position (x, y), physical px.
pub fn click(conn: &impl Connection, window: Window, root: Window, x: f32, y: f32) {
    let origin = conn
        .translate_coordinates(window, root, 0, 0)
        .unwrap()
        .reply()
        .unwrap();
    let (rx, ry) = (
        origin.dst_x + x.round() as i16,
        origin.dst_y + y.round() as i16,
    );
    // MotionNotify = 6, ButtonPress = 4, ButtonRelease = 5.
    conn.xtest_fake_input(6, 0, 0, root, rx, ry, 0).unwrap();
    conn.flush().unwrap();
    std::thread::sleep(Duration::from_millis(100));
    conn.xtest_fake_input(4, 1, 0, root, rx, ry, 0).unwrap();
    conn.flush().unwrap();
    std::thread::sleep(Duration::from_millis(60));
    conn.xtest_fake_input(5, 1, 0, root, rx, ry, 0).unwrap();
    conn.flush().unwrap();
    conn.get_input_focus().unwrap().reply().unwrap();
}

/// Fake pointer events at window position (x, y) (physical px): 6 motion, 4 press,
/// 5 release.
pub fn pointer(conn: &impl Connection, window: Window, root: Window, kind: u8, x: f32, y: f32) {
    let origin = conn
        .translate_coordinates(window, root, 0, 0)
        .unwrap()
        .reply()
        .unwrap();
    let (rx, ry) = (
        origin.dst_x + x.round() as i16,
        origin.dst_y + y.round() as i16,
    );
    conn.xtest_fake_input(kind, if kind == 6 { 0 } else { 1 }, 0, root, rx, ry, 0)
        .unwrap();
    conn.flush().unwrap();
}
