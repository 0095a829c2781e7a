//! A minimal CLAP host on `clack-host` for the plugin's host tests: loads the bundled
//! `Rosin.clap`, reads the params and state extensions through their raw `clap-sys`
//! vtables (clack's typed extension wrappers live in `clack-extensions`, which is not a
//! dependency), and renders blocks of events.
//!
//! Everything runs on the test's thread: it is the "main thread" nice-plug records at
//! instantiation (the host offers no thread-check extension) and the audio thread.

#![allow(dead_code)]

use std::ffi::{CStr, CString, c_char};
use std::path::{Path, PathBuf};

use clack_host::events::event_types::{MidiEvent, NoteOffEvent, NoteOnEvent, ParamValueEvent};
use clack_host::events::event_types::{TransportEvent, TransportFlags};
use clack_host::prelude::*;
use clack_host::stream::{InputStream, OutputStream};
use clap_sys::ext::gui::{CLAP_EXT_GUI, CLAP_WINDOW_API_X11, clap_plugin_gui};
use clap_sys::ext::params::{CLAP_EXT_PARAMS, clap_param_info, clap_plugin_params};
use clap_sys::ext::state::{CLAP_EXT_STATE, clap_plugin_state};

/// The plugin's CLAP id (`ClapPlugin::CLAP_ID`).
pub const PLUGIN_ID: &CStr = c"org.rosin.rosin";

/// The command that makes the bundles these tests load.
pub const BUNDLE_COMMAND: &str = "cargo xtask bundle rosin-plugin";

pub struct Shared;

impl SharedHandler<'_> for Shared {
    fn request_restart(&self) {}
    fn request_process(&self) {}
    fn request_callback(&self) {}
}

pub struct Host;

impl HostHandlers for Host {
    type Shared<'a> = Shared;
    type MainThread<'a> = ();
    type AudioProcessor<'a> = ();
}

/// The workspace's `target/bundled/` (or `$CARGO_TARGET_DIR/bundled`).
pub fn bundled_dir() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) => root.join(dir).join("bundled"),
        None => root.join("target").join("bundled"),
    }
}

/// Path of a bundle, failing the test with the command to run if it is missing or older
/// than the plugin's or the core's sources (a stale bundle would test old code).
pub fn bundle_path(file_name: &str) -> PathBuf {
    let path = bundled_dir().join(file_name);
    let Ok(meta) = std::fs::metadata(&path) else {
        panic!(
            "'{}' is missing: run `{BUNDLE_COMMAND}` first (`cargo xtask test` does it)",
            path.display()
        );
    };
    // A VST3 bundle is a folder: its age is that of its newest file.
    let built = if meta.is_dir() {
        newest_mtime(&path).unwrap_or(std::time::UNIX_EPOCH)
    } else {
        meta.modified().unwrap()
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    for dir in [root.join("plugin/src"), root.join("src")] {
        if let Some(newer) = newest_file_after(&dir, built) {
            panic!(
                "'{}' is older than '{}': run `{BUNDLE_COMMAND}` again",
                path.display(),
                newer.display()
            );
        }
    }
    path
}

/// The newest modification time of the files under `dir`.
fn newest_mtime(dir: &Path) -> Option<std::time::SystemTime> {
    let mut newest = None;
    for entry in std::fs::read_dir(dir).ok()?.flatten() {
        let path = entry.path();
        let time = if path.is_dir() {
            newest_mtime(&path)
        } else {
            entry.metadata().ok()?.modified().ok()
        };
        newest = newest.max(time);
    }
    newest
}

/// A file under `dir` modified after `time`, if any.
fn newest_file_after(dir: &Path, time: std::time::SystemTime) -> Option<PathBuf> {
    for entry in std::fs::read_dir(dir).ok()?.flatten() {
        let path = entry.path();
        if path.is_dir() {
            if let Some(found) = newest_file_after(&path, time) {
                return Some(found);
            }
        } else if entry.metadata().ok()?.modified().ok()? > time {
            return Some(path);
        }
    }
    None
}

/// Load the CLAP entry of the bundle.
pub fn load_entry() -> PluginEntry {
    let path = bundle_path("Rosin.clap");
    // SAFETY: the bundle is our own plugin, built from this workspace.
    unsafe { PluginEntry::load(&path) }
        .unwrap_or_else(|err| panic!("cannot load '{}': {err}", path.display()))
}

/// One parameter as the host sees it.
#[derive(Debug, Clone)]
pub struct ParamInfo {
    pub id: u32,
    pub name: String,
    pub module: String,
    pub min: f64,
    pub max: f64,
    pub default: f64,
    pub flags: u32,
}

/// An instance with the raw params and state extensions.
pub struct Instance {
    pub instance: PluginInstance<Host>,
}

/// One event of a render, at an absolute sample position.
#[derive(Debug, Clone, Copy)]
pub enum Ev {
    NoteOn {
        key: u16,
        velocity: f64,
        note_id: u32,
    },
    NoteOff {
        key: u16,
        note_id: u32,
    },
    Midi([u8; 3]),
    Param {
        id: u32,
        value: f64,
    },
}

impl Instance {
    pub fn new(entry: &PluginEntry) -> Self {
        let info = HostInfo::new("rosin-host-test", "Rosin", "", "0.1").unwrap();
        let instance = PluginInstance::<Host>::new(|_| Shared, |_| (), entry, PLUGIN_ID, &info)
            .expect("instantiating Rosin");
        Self { instance }
    }

    fn raw_extension<T>(&self, id: &CStr) -> &T {
        let plugin = self.instance.raw_instance();
        let get = plugin.get_extension.expect("get_extension");
        // SAFETY: a valid plugin pointer and a NUL-terminated id; the extension lives as long
        // as the plugin.
        let ext = unsafe { get(plugin, id.as_ptr()) } as *const T;
        assert!(!ext.is_null(), "the plugin has no {id:?} extension");
        unsafe { &*ext }
    }

    fn params_ext(&self) -> &clap_plugin_params {
        self.raw_extension(CLAP_EXT_PARAMS)
    }

    /// The gui extension's answers that need no window: (embeds X11 windows, can resize,
    /// size in px). `get_size` reports the size the editor would open at.
    pub fn gui(&self) -> (bool, bool, Option<(u32, u32)>) {
        let ext: &clap_plugin_gui = self.raw_extension(CLAP_EXT_GUI);
        let plugin = self.instance.raw_instance();
        // SAFETY: a valid plugin and extension; the out-pointers are live locals.
        unsafe {
            let x11 = ext.is_api_supported.unwrap()(plugin, CLAP_WINDOW_API_X11.as_ptr(), false);
            let resizable = ext.can_resize.unwrap()(plugin);
            let (mut width, mut height) = (0u32, 0u32);
            let size =
                ext.get_size.unwrap()(plugin, &mut width, &mut height).then_some((width, height));
            (x11, resizable, size)
        }
    }

    pub fn params(&self) -> Vec<ParamInfo> {
        let ext = self.params_ext();
        let plugin = self.instance.raw_instance();
        let count = unsafe { ext.count.unwrap()(plugin) };
        (0..count)
            .map(|idx| {
                // SAFETY: all-zero is a valid clap_param_info (integers, null pointer, arrays).
                let mut info: clap_param_info = unsafe { std::mem::zeroed() };
                assert!(unsafe { ext.get_info.unwrap()(plugin, idx, &mut info) });
                ParamInfo {
                    id: info.id,
                    name: c_chars(&info.name),
                    module: c_chars(&info.module),
                    min: info.min_value,
                    max: info.max_value,
                    default: info.default_value,
                    flags: info.flags,
                }
            })
            .collect()
    }

    pub fn value(&self, id: u32) -> Option<f64> {
        let mut value = f64::NAN;
        let ok = unsafe {
            self.params_ext().get_value.unwrap()(self.instance.raw_instance(), id, &mut value)
        };
        ok.then_some(value)
    }

    pub fn value_to_text(&self, id: u32, value: f64) -> Option<String> {
        let mut text = [0 as c_char; 256];
        let ok = unsafe {
            self.params_ext().value_to_text.unwrap()(
                self.instance.raw_instance(),
                id,
                value,
                text.as_mut_ptr(),
                text.len() as u32,
            )
        };
        ok.then(|| c_chars(&text))
    }

    pub fn text_to_value(&self, id: u32, text: &str) -> Option<f64> {
        let text = CString::new(text).unwrap();
        let mut value = f64::NAN;
        let ok = unsafe {
            self.params_ext().text_to_value.unwrap()(
                self.instance.raw_instance(),
                id,
                text.as_ptr(),
                &mut value,
            )
        };
        ok.then_some(value)
    }

    pub fn save_state(&self) -> Vec<u8> {
        let ext: &clap_plugin_state = self.raw_extension(CLAP_EXT_STATE);
        let mut bytes = Vec::new();
        let mut stream = OutputStream::from_writer(&mut bytes);
        let ok = unsafe { ext.save.unwrap()(self.instance.raw_instance(), stream.as_raw_mut()) };
        assert!(ok, "state save failed");
        bytes
    }

    /// Load a state blob; `false` if the plugin rejected it.
    pub fn load_state(&self, bytes: &[u8]) -> bool {
        let ext: &clap_plugin_state = self.raw_extension(CLAP_EXT_STATE);
        let mut reader = bytes;
        let mut stream = InputStream::from_reader(&mut reader);
        unsafe { ext.load.unwrap()(self.instance.raw_instance(), stream.as_raw_mut()) }
    }

    pub fn activate(&mut self, sample_rate: f64, max_block: u32) -> Active {
        let config = PluginAudioConfiguration {
            sample_rate,
            min_frames_count: 1,
            max_frames_count: max_block,
        };
        let stopped = self.instance.activate(|_, _| (), config).expect("activate");
        Active {
            processor: stopped.start_processing().expect("start_processing"),
            max_block: max_block as usize,
            steady_time: 0,
        }
    }

    pub fn deactivate(&mut self, active: Active) {
        self.instance.deactivate(active.processor.stop_processing());
    }
}

/// An active, processing instance.
pub struct Active {
    pub processor: StartedPluginAudioProcessor<Host>,
    pub max_block: usize,
    steady_time: u64,
}

/// A playing transport at 120 BPM.
pub fn playing_transport() -> TransportEvent {
    TransportEvent {
        header: EventHeader::new_core(0, clack_host::events::EventFlags::empty()),
        flags: TransportFlags::IS_PLAYING | TransportFlags::HAS_TEMPO,
        song_pos_beats: Default::default(),
        song_pos_seconds: Default::default(),
        tempo: 120.0,
        tempo_inc: 0.0,
        loop_start_beats: Default::default(),
        loop_end_beats: Default::default(),
        loop_start_seconds: Default::default(),
        loop_end_seconds: Default::default(),
        bar_start: Default::default(),
        bar_number: 0,
        time_signature_numerator: 4,
        time_signature_denominator: 4,
    }
}

impl Active {
    /// Render `blocks` (their lengths, each ≤ `max_block`) with `events` (absolute sample,
    /// event; sorted) and return the stereo output. `transport = false` passes a null
    /// transport pointer.
    pub fn render(
        &mut self,
        blocks: &[usize],
        events: &[(usize, Ev)],
        transport: bool,
    ) -> [Vec<f32>; 2] {
        let total: usize = blocks.iter().sum();
        let mut out = [Vec::with_capacity(total), Vec::with_capacity(total)];
        let mut ports = AudioPorts::with_capacity(2, 1);
        let mut event_idx = 0;
        let mut start = 0;
        let transport_event = playing_transport();
        for &len in blocks {
            assert!(len >= 1 && len <= self.max_block);
            let mut buffer = EventBuffer::new();
            while event_idx < events.len() && events[event_idx].0 < start + len {
                let (at, ev) = events[event_idx];
                let time = at.saturating_sub(start) as u32;
                push_event(&mut buffer, time, ev);
                event_idx += 1;
            }
            let mut left = vec![f32::NAN; len];
            let mut right = vec![f32::NAN; len];
            {
                let mut outputs = ports.with_output_buffers([AudioPortBuffer {
                    latency: 0,
                    channels: AudioPortBufferType::f32_output_only(
                        [left.as_mut_slice(), right.as_mut_slice()].into_iter(),
                    ),
                }]);
                let mut output_events = EventBuffer::new();
                self.processor
                    .process(
                        &InputAudioBuffers::empty(),
                        &mut outputs,
                        &buffer.as_input(),
                        &mut output_events.as_output(),
                        Some(self.steady_time),
                        transport.then_some(&transport_event),
                    )
                    .expect("process");
            }
            self.steady_time += len as u64;
            out[0].extend_from_slice(&left);
            out[1].extend_from_slice(&right);
            start += len;
        }
        out
    }

    pub fn reset(&mut self) {
        self.processor.reset();
    }
}

fn push_event(buffer: &mut EventBuffer, time: u32, ev: Ev) {
    match ev {
        Ev::NoteOn {
            key,
            velocity,
            note_id,
        } => buffer.push(&NoteOnEvent::new(
            time,
            Pckn::new(0u16, 0u16, key, note_id),
            velocity,
        )),
        Ev::NoteOff { key, note_id } => buffer.push(&NoteOffEvent::new(
            time,
            Pckn::new(0u16, 0u16, key, note_id),
            0.0,
        )),
        Ev::Midi(data) => buffer.push(&MidiEvent::new(time, 0, data)),
        Ev::Param { id, value } => buffer.push(&ParamValueEvent::new(
            time,
            ClapId::new(id),
            Pckn::match_all(),
            value,
        )),
    }
}

/// A NUL-terminated C char array as a `String`.
fn c_chars(chars: &[c_char]) -> String {
    let bytes: Vec<u8> = chars
        .iter()
        .take_while(|&&c| c != 0)
        .map(|&c| c as u8)
        .collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

/// nice-plug's CLAP/VST3 parameter id for a string id (`wrapper::util::hash_param_id`):
/// the hosts' stored automation refers to these numbers.
pub fn clap_param_id(id: &str) -> u32 {
    let mut hash: u32 = 0;
    for byte in id.bytes() {
        hash = hash.wrapping_mul(31).wrapping_add(u32::from(byte));
    }
    hash & !(1 << 31)
}
