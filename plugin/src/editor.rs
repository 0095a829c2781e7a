//! The plugin's editor: egui on baseview through `nice-plug-egui` (the same window in a DAW
//! and in `rosin play`): a Play page (scope, motion lights, playability map, bow pad and
//! keyboard strip, fed by [`crate::telemetry`]) and a Parameters page (every parameter in
//! groups, with tooltips), the meters, the CPU readout and the factory preset selector
//! ([`crate::presets`]); what each part draws is in `editor/view.rs`.
//!
//! Threads: the editor runs on the host's GUI (main) thread. It reads the parameters and
//! changes them only through nice-plug's `ParamSetter` (begin / set / end gestures the host
//! records); it never touches the audio thread's voice. Nothing here runs in `process`.
//!
//! nice-plug-egui's `EguiEditorState` is not a persistent field (nih-plug's `EguiState`
//! was), so the window size is kept in [`EditorSize`], a `#[persist]` field of
//! [`RosinParams`] saved with the plugin state; [`RosinEditor`] opens each window at the
//! saved size and the window writes every resize back.

use std::error::Error;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

use nice_plug::context::gui::GuiContext;
use nice_plug::editor::dpi::{LogicalSize, NativeSize, Size};
use nice_plug::editor::{Editor, HostMethods, ParentWindowHandle, ResizeHint, SpawnedEditor};
use nice_plug::params::persist::PersistentField;
use nice_plug_egui::{
    EguiEditorHandle, EguiEditorState, EguiNiceSettings, GraphicsConfig, RepaintNotifier,
    create_egui_editor,
};

use crate::params::RosinParams;
use crate::telemetry::Telemetry;
use input::InputQueue;

mod controls;
pub mod input;
pub mod layout;
mod map;
pub mod pad;
pub mod paint;
pub mod refine;
mod scope;
pub mod system_scale;
mod view;

/// Logical size of a new editor window, px.
pub const DEFAULT_SIZE: (u32, u32) = (1000, 720);
/// Smallest logical size the window can be resized to, px.
pub const MIN_SIZE: (u32, u32) = (820, 600);

/// The editor window's logical size (px), shared by the params (which save it) and the
/// open window (which updates it on every resize). Cloning shares it. Lock-free.
#[derive(Debug, Clone)]
pub struct EditorSize {
    inner: Arc<SizeCells>,
}

#[derive(Debug)]
struct SizeCells {
    width: AtomicU32,
    height: AtomicU32,
    /// The window's last scale factor, `f32` bits (not saved: it belongs to the screen);
    /// 0 until a window has reported one ([`system_scale`] is used until then).
    scale_bits: AtomicU32,
}

impl Default for EditorSize {
    fn default() -> Self {
        Self {
            inner: Arc::new(SizeCells {
                width: AtomicU32::new(DEFAULT_SIZE.0),
                height: AtomicU32::new(DEFAULT_SIZE.1),
                scale_bits: AtomicU32::new(0),
            }),
        }
    }
}

impl EditorSize {
    /// The logical size, px, at least [`MIN_SIZE`].
    pub fn get(&self) -> (u32, u32) {
        (
            self.inner.width.load(Ordering::Relaxed).max(MIN_SIZE.0),
            self.inner.height.load(Ordering::Relaxed).max(MIN_SIZE.1),
        )
    }

    /// Set the logical size, px (clamped to [`MIN_SIZE`]).
    pub fn set(&self, width: u32, height: u32) {
        self.inner
            .width
            .store(width.max(MIN_SIZE.0), Ordering::Relaxed);
        self.inner
            .height
            .store(height.max(MIN_SIZE.1), Ordering::Relaxed);
    }

    /// The scale factor of the last window, or before any, the one baseview will use.
    fn scale_factor(&self) -> f64 {
        let last = f64::from(f32::from_bits(
            self.inner.scale_bits.load(Ordering::Relaxed),
        ));
        if last > 0.0 {
            last
        } else {
            system_scale::x11_scale_factor().unwrap_or(1.0)
        }
    }

    fn set_scale_factor(&self, scale: f64) {
        if scale.is_finite() && scale > 0.0 {
            self.inner
                .scale_bits
                .store((scale as f32).to_bits(), Ordering::Relaxed);
        }
    }
}

impl<'a> PersistentField<'a, (u32, u32)> for EditorSize {
    fn set(&self, new_value: (u32, u32)) {
        EditorSize::set(self, new_value.0, new_value.1);
    }

    fn map<F, R>(&self, f: F) -> R
    where
        F: Fn(&(u32, u32)) -> R,
    {
        f(&self.get())
    }
}

/// Whether [`disable`] was called.
static DISABLED: AtomicBool = AtomicBool::new(false);
/// Set by [`request_close`]; open windows close when they see it.
static CLOSE_REQUESTED: AtomicBool = AtomicBool::new(false);
/// Editor windows open in this process.
static OPEN_WINDOWS: AtomicUsize = AtomicUsize::new(0);
/// Frames drawn by all editor windows of this process.
static FRAMES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
/// Time spent building the windows' frames (`NiceEguiApp::ui`: layout, our displays,
/// the playability map), ns; egui's tessellation and the GL drawing come after.
static UI_NS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
/// [`on_window_open`]'s hook.
static OPEN_HOOK: OnceLock<fn()> = OnceLock::new();

/// Make [`crate::Rosin`] offer no editor from now on (`rosin play --no-gui`, or no display:
/// nice-plug's standalone then runs headless until Ctrl-C). Never called in a DAW.
pub fn disable() {
    DISABLED.store(true, Ordering::Relaxed);
}

/// Whether the plugin offers its editor ([`disable`] not called).
pub fn is_enabled() -> bool {
    !DISABLED.load(Ordering::Relaxed)
}

/// Ask every open editor window to close (within ~0.1 s) from now on.
pub fn request_close() {
    CLOSE_REQUESTED.store(true, Ordering::Relaxed);
}

/// The flag [`request_close`] sets, for a signal handler to set (one atomic store is
/// signal-safe): `rosin play` sets it on Ctrl-C, since nice-plug's standalone waits for the
/// window to close before it stops.
pub fn close_flag() -> &'static AtomicBool {
    &CLOSE_REQUESTED
}

/// Frames the editor windows of this process have drawn (the GUI benchmark counts them).
pub fn frames() -> u64 {
    FRAMES.load(Ordering::Relaxed)
}

/// Time the editor windows of this process have spent in their `ui` (building frames), s.
pub fn ui_time_s() -> f64 {
    UI_NS.load(Ordering::Relaxed) as f64 * 1e-9
}

/// The playability map's recomputations in this process and their total time, s.
pub fn map_recomputes() -> (u64, f64) {
    (
        map::RECOMPUTES.load(Ordering::Relaxed),
        map::RECOMPUTE_NS.load(Ordering::Relaxed) as f64 * 1e-9,
    )
}

/// The playability map's refinement worker threads alive now (one per open window that
/// has shown a note; each ends when its window closes).
pub fn refine_workers() -> usize {
    refine::workers()
}

/// Editor windows open now.
pub fn open_windows() -> usize {
    OPEN_WINDOWS.load(Ordering::Relaxed)
}

/// Call `hook` (on the GUI thread) each time an editor window has opened, and keep open
/// windows polling [`request_close`]. For the standalone only (it installs its Ctrl-C
/// handler there, after nice-plug's own). Only the first hook set is kept.
pub fn on_window_open(hook: fn()) {
    let _ = OPEN_HOOK.set(hook);
}

/// Counts an open window while alive.
struct OpenWindow;

impl OpenWindow {
    fn new() -> Self {
        OPEN_WINDOWS.fetch_add(1, Ordering::Relaxed);
        if let Some(hook) = OPEN_HOOK.get() {
            hook();
        }
        Self
    }
}

impl Drop for OpenWindow {
    fn drop(&mut self) {
        OPEN_WINDOWS.fetch_sub(1, Ordering::Relaxed);
    }
}

/// The plugin's [`Editor`]: makes a fresh egui editor, at the saved size, for each window.
pub struct RosinEditor {
    params: Arc<RosinParams>,
    telemetry: Telemetry,
    input: InputQueue,
}

impl RosinEditor {
    /// The editor of the plugin whose parameters are `params`, showing `telemetry` and
    /// sending the bow pad's and keyboard's events into `input`.
    pub fn new(params: Arc<RosinParams>, telemetry: Telemetry, input: InputQueue) -> Self {
        Self {
            params,
            telemetry,
            input,
        }
    }
}

impl Editor for RosinEditor {
    type Handle = EguiEditorHandle;

    fn spawn(
        &self,
        parent: Option<ParentWindowHandle>,
        wait_for_parent: bool,
        fallback_scale_factor: Option<f64>,
        gui_context: GuiContext,
        host: Option<HostMethods>,
    ) -> Result<SpawnedEditor<Self::Handle>, Box<dyn Error>> {
        let (width, height) = self.params.editor_size.get();
        let state = EguiEditorState::from_size(
            Size::Logical(LogicalSize::new(f64::from(width), f64::from(height))),
            1.0,
        );
        let graphics = GraphicsConfig {
            dithering: !paint::paint_flags().has(paint::PaintFlags::NO_DITHER),
            ..GraphicsConfig::default()
        };
        let settings = EguiNiceSettings::new()
            .with_tile("Rosin")
            .with_graphics_config(graphics)
            .with_resize_hint(
                ResizeHint::resizable()
                    .with_min_logical_size(LogicalSize::new(MIN_SIZE.0 as f32, MIN_SIZE.1 as f32)),
            );
        let app = view::RosinApp::new(
            self.params.clone(),
            self.telemetry.clone(),
            self.input.clone(),
        );
        let editor = create_egui_editor(state, RepaintNotifier::new(), settings, app)
            .ok_or("nice-plug-egui made no editor")?;
        // The egui editor's state lives on in the window and its handle.
        editor.spawn(
            parent,
            wait_for_parent,
            fallback_scale_factor,
            gui_context,
            host,
        )
    }

    fn size(&self) -> NativeSize<u32> {
        let (width, height) = self.params.editor_size.get();
        NativeSize::from_size(
            Size::Logical(LogicalSize::new(f64::from(width), f64::from(height))),
            self.params.editor_size.scale_factor(),
        )
    }

    fn resize_hint(&self) -> ResizeHint {
        ResizeHint::resizable()
            .with_min_logical_size(LogicalSize::new(MIN_SIZE.0 as f32, MIN_SIZE.1 as f32))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nice_plug::prelude::Params;

    /// The size is saved with the state and restored from it (clamped to the minimum).
    #[test]
    fn editor_size_is_persisted() {
        let params = RosinParams::default();
        assert_eq!(params.editor_size.get(), DEFAULT_SIZE);
        params.editor_size.set(900, 700);
        let saved = params.serialize_fields();
        assert_eq!(saved["editor-size"], "[900,700]");
        let restored = RosinParams::default();
        restored.deserialize_fields(&saved);
        assert_eq!(restored.editor_size.get(), (900, 700));
        restored.editor_size.set(10, 10);
        assert_eq!(restored.editor_size.get(), MIN_SIZE);
    }
}
