//! What the editor window shows: a top bar (the factory preset menu, the output meters,
//! the CPU readout) and two pages. **Play**: the period-triggered scope and the motion
//! lights per string ([`super::scope`]), the live playability map ([`super::map`]), the
//! bowing sliders and the bow pad with its string selector and keyboard strip
//! ([`super::pad`]). **Parameters**: every parameter in groups ([`GROUPS`]; widgets and
//! tooltips in [`super::controls`]). The window repaints at ~60 fps while something sounds
//! and at [`IDLE_FRAME`] intervals (4 fps) while nothing does; painting choices in
//! [`super::paint`].

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use nice_plug::context::gui::GuiContext;
use nice_plug::params::Params;
use nice_plug::params::internals::ParamPtr;
use nice_plug_egui::baseview::{HandlerError, WindowSize};
use nice_plug_egui::{Frame, NiceEguiApp};

use super::input::InputQueue;
use super::layout::{LAYOUT, LayoutExt};
use super::{
    CLOSE_REQUESTED, FRAMES, OPEN_HOOK, OpenWindow, UI_NS, controls, map, pad, paint, scope,
};
use crate::params::RosinParams;
use crate::presets::{self, PRESETS, ParamTarget};
use crate::telemetry::{Reader, Snapshot, Telemetry};

/// How often a standalone window looks for a close request.
const CLOSE_POLL: Duration = Duration::from_millis(100);
/// Frame interval of the live displays.
const FRAME: Duration = Duration::from_micros(16_667);
/// Frame interval while nothing sounds (no string bowed, the output silent, the meters
/// fallen): the window then only shows the CPU readout moving. egui repaints at once on
/// input (a click, a drag, the pointer moving), whatever is asked here.
pub const IDLE_FRAME: Duration = Duration::from_millis(250);
/// Below this output RMS (full scale 1: −100 dBFS) the output counts as silent.
const SILENT_RMS: f64 = 1e-5;

/// The editor's pages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Page {
    Play,
    Parameters,
}

/// The egui app of one editor window.
pub(super) struct RosinApp {
    params: Arc<RosinParams>,
    /// The host's GUI context (from `build`); the only way the editor changes parameters.
    gui: Option<GuiContext>,
    /// Index in [`PRESETS`] of the preset loaded last from this window.
    chosen: Option<usize>,
    /// Why the last preset could not be loaded.
    error: Option<String>,
    /// Counts this window as open while it is.
    open: Option<OpenWindow>,
    /// `params.param_map()` without the groups: (stable id, parameter).
    map: Vec<(String, ParamPtr)>,
    /// The Scala file fields (`.scl`, `.kbm`) and the last load's message.
    scala: (String, String, Option<String>),
    telemetry: Telemetry,
    /// Subscribed while the window is open (`build` .. `editor_closed`).
    reader: Option<Reader>,
    input: InputQueue,
    page: Page,
    meters: scope::Meters,
    playability: map::PlayabilityMap,
    pad: pad::BowPad,
    /// The string the scope and the map show, picked in the lights; `None` follows the
    /// string bowed hardest.
    shown: Option<usize>,
}

impl RosinApp {
    pub(super) fn new(params: Arc<RosinParams>, telemetry: Telemetry, input: InputQueue) -> Self {
        let map = params
            .param_map()
            .into_iter()
            .map(|(id, param, _group)| (id, param))
            .collect();
        Self {
            map,
            params,
            gui: None,
            chosen: None,
            error: None,
            open: None,
            scala: (String::new(), String::new(), None),
            telemetry,
            reader: None,
            input,
            page: Page::Play,
            meters: scope::Meters::default(),
            playability: map::PlayabilityMap::default(),
            pad: pad::BowPad::default(),
            shown: None,
        }
    }
}

/// nice-plug-egui drops the app with its window (it never calls `editor_closed`): lift
/// a bow the pad or the keyboard still holds.
impl Drop for RosinApp {
    fn drop(&mut self) {
        self.pad.release(&self.input);
    }
}

/// Sends preset values to the host as gestures (begin / set / end), as a slider does.
struct HostTarget<'a> {
    gui: &'a GuiContext,
}

impl ParamTarget for HostTarget<'_> {
    fn begin(&mut self, _id: &str, param: ParamPtr) {
        // SAFETY: `param` comes from the plugin's own `param_map` (`presets::apply`).
        unsafe { self.gui.raw_begin_set_parameter(param) };
    }

    fn set_normalized(&mut self, _id: &str, param: ParamPtr, normalized: f32) {
        // SAFETY: as in `begin`.
        unsafe { self.gui.raw_set_parameter_normalized(param, normalized) };
    }

    fn end(&mut self, _id: &str, param: ParamPtr) {
        // SAFETY: as in `begin`.
        unsafe { self.gui.raw_end_set_parameter(param) };
    }
}

impl NiceEguiApp for RosinApp {
    fn build(
        &mut self,
        _egui_ctx: egui::Context,
        gui: GuiContext,
        _frame: &mut Frame,
    ) -> Result<(), HandlerError> {
        self.gui = Some(gui);
        self.open = Some(OpenWindow::new());
        self.reader = Some(self.telemetry.reader());
        Ok(())
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut Frame) {
        let started = std::time::Instant::now();
        self.frame_ui(ui, frame);
        UI_NS.fetch_add(started.elapsed().as_nanos() as u64, Ordering::Relaxed);
    }

    fn resized(&mut self, new_size: WindowSize) {
        let size = &self.params.editor_size;
        size.set(
            new_size.logical.width.round() as u32,
            new_size.logical.height.round() as u32,
        );
        size.set_scale_factor(new_size.scale_factor);
    }

    fn editor_closed(&mut self) {
        self.reader = None;
        self.pad.release(&self.input);
        self.gui = None;
        self.open = None;
    }
}

impl RosinApp {
    /// The Scala tuning: file paths, Load / Equal buttons and the result (a malformed file
    /// shows its FILE:LINE message and the previous tuning stays; `crate::pitch`).
    fn scala_row(&mut self, ui: &mut egui::Ui) {
        let state = &self.params.scala;
        ui.horizontal(|ui| {
            ui.label("Scala .scl:");
            ui.text_edit_singleline(&mut self.scala.0);
            ui.label(".kbm:");
            ui.text_edit_singleline(&mut self.scala.1);
            if ui.button("Load").clicked() {
                let kbm = (!self.scala.1.trim().is_empty())
                    .then(|| std::path::PathBuf::from(self.scala.1.trim()));
                let scl = std::path::PathBuf::from(self.scala.0.trim());
                self.scala.2 = Some(match state.load(&scl, kbm.as_deref()) {
                    Ok(()) => format!("loaded {}", scl.display()),
                    Err(e) => format!("{e} (previous tuning kept)"),
                });
            }
            if ui.button("Equal").clicked() {
                state.clear();
                self.scala.2 = Some("equal temperament".into());
            }
        });
        let files = state.files();
        match &self.scala.2 {
            Some(m) => {
                ui.label(m);
            }
            None if !files.0.is_empty() => {
                ui.weak(format!("Scala tuning: {}", files.0));
            }
            None => {
                ui.weak("Stopped notes in equal temperament (load a Scala file to change).");
            }
        }
    }

    /// One frame.
    fn frame_ui(&mut self, ui: &mut egui::Ui, frame: &mut Frame) {
        if OPEN_HOOK.get().is_some() {
            // Standalone: close on Ctrl-C (`super::request_close`).
            if CLOSE_REQUESTED.load(Ordering::Relaxed) {
                frame.baseview_window().request_close();
            }
            ui.ctx().request_repaint_after(CLOSE_POLL);
        }
        FRAMES.fetch_add(1, Ordering::Relaxed);
        if let Some(layout) = LAYOUT.get() {
            layout.begin_frame();
        }
        let Some(gui) = self.gui.clone() else {
            return;
        };
        let snapshot = match self.reader.as_mut() {
            Some(reader) => {
                reader.poll();
                self.meters.update(reader);
                reader.snapshot()
            }
            None => Snapshot::default(),
        };
        let live = snapshot.strings.iter().any(|s| s.bowed())
            || snapshot.rms.iter().any(|&r| r > SILENT_RMS)
            || !self.meters.fallen()
            || self.pad.sounding();
        ui.ctx()
            .request_repaint_after(if live { FRAME } else { IDLE_FRAME });
        let flags = paint::paint_flags();
        if flags.has(paint::PaintFlags::NEAREST) {
            let rect = ui.max_rect();
            ui.painter().add(paint::nearest_font_texels(rect));
        }
        if flags.has(paint::PaintFlags::BLANK) {
            frame.set_clear_color(paint::clear_colour(ui.style().visuals.panel_fill));
            return;
        }
        let panel = if flags.has(paint::PaintFlags::PANEL_CLEAR) {
            // The window's clear is the panel's background (one full-window fill less).
            frame.set_clear_color(paint::clear_colour(ui.style().visuals.panel_fill));
            egui::Frame::central_panel(ui.style()).fill(egui::Color32::TRANSPARENT)
        } else {
            frame.set_clear_color(egui::Rgba::BLACK);
            egui::Frame::central_panel(ui.style())
        };
        egui::CentralPanel::default().frame(panel).show(ui, |ui| {
            self.top_bar(ui, &gui, &snapshot);
            ui.separator();
            match self.page {
                Page::Play => self.play_page(ui, &gui, &snapshot),
                Page::Parameters => {
                    egui::ScrollArea::vertical()
                        .auto_shrink([false, false])
                        .show(ui, |ui| {
                            parameter_groups(ui, &self.map, &gui);
                            ui.separator();
                            self.scala_row(ui);
                        });
                }
            }
        });
        if let Some(layout) = LAYOUT.get() {
            layout.write(ui.ctx().pixels_per_point());
        }
    }

    /// Title, page tabs, preset menu, meters and CPU.
    fn top_bar(&mut self, ui: &mut egui::Ui, gui: &GuiContext, snapshot: &Snapshot) {
        ui.horizontal(|ui| {
            ui.heading("Rosin");
            for (page, name) in [(Page::Play, "Play"), (Page::Parameters, "Parameters")] {
                let r = ui.selectable_label(self.page == page, name);
                if r.clicked() {
                    self.page = page;
                }
                if let Some(layout) = LAYOUT.get() {
                    layout.note(&format!("tab-{name}"), r.rect);
                }
            }
            ui.separator();
            self.meters.show(ui, snapshot);
        });
        self.preset_row(ui, gui);
    }

    /// The live page.
    fn play_page(&mut self, ui: &mut egui::Ui, gui: &GuiContext, snapshot: &Snapshot) {
        let structure = self.params.structure();
        let motions = self
            .reader
            .as_ref()
            .map(|r| r.motions(snapshot))
            .unwrap_or_default();
        let shown = self
            .shown
            .filter(|&i| i < snapshot.num_strings)
            .unwrap_or(snapshot.probe_string);
        let motion = motions.get(shown).copied().flatten();
        self.playability.update(snapshot, &structure, shown, motion);
        let width = ui.available_width();
        let pad_height = 190.0;
        let top_height = (ui.available_height() - pad_height).max(200.0);
        ui.horizontal_top(|ui| {
            let left = (width * 0.5 - 8.0).max(200.0);
            ui.vertical(|ui| {
                ui.set_width(left);
                if let Some(reader) = self.reader.as_ref() {
                    let size = egui::Vec2::new(left, (top_height - 110.0).max(120.0));
                    let rect = scope::scope(ui, reader, snapshot, shown, size);
                    if let Some(layout) = LAYOUT.get() {
                        layout.note("scope", rect);
                    }
                }
                let sounding: [Option<f64>; rosin::controls::MAX_STRINGS] =
                    std::array::from_fn(|i| {
                        let bowed = snapshot.strings[i].bowed();
                        let reader = self.reader.as_ref().filter(|_| bowed)?;
                        reader.sounding_pitch_of(snapshot, i)
                    });
                if let Some(i) = scope::string_lights(ui, snapshot, &motions, &sounding, shown) {
                    // A second click on the string shown follows the hardest-bowed again.
                    self.shown = (self.shown != Some(i)).then_some(i);
                }
            });
            let size = egui::Vec2::new(ui.available_width(), top_height - 6.0);
            let rect = self.playability.show(ui, snapshot, shown, size);
            if let Some(layout) = LAYOUT.get() {
                layout.note("map", rect);
            }
        });
        ui.separator();
        let setter = gui.param_setter();
        egui::Grid::new("rosin-bowing")
            .num_columns(6)
            .spacing([8.0, 4.0])
            .show(ui, |ui| {
                for id in ["bow_force", "bow_speed", "beta"] {
                    if let Some((_, param)) = self.map.iter().find(|(i, _)| i == id) {
                        let rect = controls::param_cells(ui, id, *param, &setter);
                        if let Some(layout) = LAYOUT.get() {
                            layout.note(id, rect);
                        }
                    }
                }
                ui.end_row();
            });
        let open_keys: Vec<u8> = rosin::string::string_set(structure.string_set.set_name())
            .map(|set| {
                set.strings
                    .iter()
                    .map(|s| pad::key_of(s.open_freq_hz))
                    .collect()
            })
            .unwrap_or_default();
        let rect = ui
            .scope(|ui| pad::show(ui, &mut self.pad, &open_keys, &self.input))
            .response
            .rect;
        if let Some(layout) = LAYOUT.get() {
            layout.note("pad", rect);
        }
    }

    fn preset_row(&mut self, ui: &mut egui::Ui, gui: &GuiContext) {
        ui.horizontal(|ui| {
            ui.label("Preset:");
            let shown = self
                .chosen
                .map_or("Choose a factory preset…", |i| PRESETS[i].name);
            let mut load = None;
            egui::ComboBox::from_id_salt("rosin-preset")
                .selected_text(shown)
                .width(280.0)
                .show_ui(ui, |ui| {
                    for (idx, preset) in PRESETS.iter().enumerate() {
                        let item = ui
                            .selectable_label(self.chosen == Some(idx), preset.name)
                            .on_hover_text(preset.description);
                        if item.clicked() {
                            load = Some(idx);
                        }
                    }
                });
            if let Some(idx) = load {
                let mut target = HostTarget { gui };
                match presets::apply(&PRESETS[idx], &self.params, &mut target) {
                    Ok(()) => {
                        self.chosen = Some(idx);
                        self.error = None;
                    }
                    Err(err) => self.error = Some(err.to_string()),
                }
            }
        });
        match (&self.error, self.chosen) {
            (Some(err), _) => {
                ui.colored_label(egui::Color32::LIGHT_RED, err);
            }
            (None, Some(idx)) => {
                ui.label(PRESETS[idx].description);
                ui.weak(
                    "A preset sets every parameter (the ones it does not list to their defaults).",
                );
            }
            (None, None) => {
                ui.weak("Presets set every parameter; the host records the changes.");
            }
        }
    }
}

/// The editor's parameter groups: (title, stable param ids), left column first. Every
/// parameter appears exactly once (tested).
pub(crate) const GROUPS: [&[(&str, &[&str])]; 2] = [
    &[
        ("Bowing", &["bow_force", "bow_speed", "beta"]),
        // Issue 15 (bowing): dynamics mode and the stroke rates of the articulations.
        (
            "Dynamics and strokes",
            &["dynamics", "spiccato_rate", "spiccato_sync", "tremolo_rate"],
        ),
        (
            "Instrument",
            &[
                "string_set",
                "body",
                "torsion",
                "stiffness",
                "sympathetic",
                "finger_damping",
            ],
        ),
        ("Output", &["output_mode", "gain"]),
        (
            "Vibrato",
            &[
                "vibrato_depth",
                "vibrato_rate",
                "vibrato_delay",
                "vibrato_rise",
                "vibrato_irregularity",
                "vibrato_source",
                "vibrato_open_strings",
            ],
        ),
    ],
    &[
        (
            "Bow–string contact",
            &[
                "friction",
                "contact_law",
                "contact_area",
                "aspect_ratio",
                "rosin_thickness",
                "bow_hair",
            ],
        ),
        (
            "MIDI",
            &[
                "velocity_curve",
                "bend_range",
                "mpe",
                "cc_force",
                "cc_speed",
                "cc_beta",
            ],
        ),
        ("Tuning", &["a4", "open_strings"]),
    ],
];

/// The parameter groups of [`GROUPS`] in two columns; `map` is the params' `param_map`.
fn parameter_groups(ui: &mut egui::Ui, map: &[(String, ParamPtr)], gui: &GuiContext) {
    let setter = gui.param_setter();
    ui.columns(2, |columns| {
        for (column, groups) in columns.iter_mut().zip(GROUPS) {
            for (title, ids) in groups {
                column.group(|ui| {
                    ui.set_width(ui.available_width());
                    ui.strong(*title);
                    egui::Grid::new(*title)
                        .num_columns(2)
                        .spacing([12.0, 6.0])
                        .show(ui, |ui| {
                            for id in *ids {
                                if let Some((_, param)) = map.iter().find(|(i, _)| i == id) {
                                    let rect = controls::param_cells(ui, id, *param, &setter);
                                    ui.end_row();
                                    if let Some(layout) = LAYOUT.get() {
                                        layout.note(id, rect);
                                    }
                                }
                            }
                        });
                });
            }
        }
        columns[1].weak(
            "Contact area, aspect ratio and rosin thickness act in the thermal friction models.",
        );
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::PARAM_IDS;

    #[test]
    fn every_parameter_is_in_exactly_one_group() {
        let mut shown: Vec<&str> = GROUPS
            .iter()
            .flat_map(|column| column.iter())
            .flat_map(|(_, ids)| ids.iter().copied())
            .collect();
        shown.sort_unstable();
        let mut all = PARAM_IDS.to_vec();
        all.sort_unstable();
        assert_eq!(shown, all);
    }
}
