//! How the editor paints, and the switches the painting benchmark
//! (`plugin/benches/painting.rs`) flips to measure what each choice saves, in one run.
//!
//! What a frame costs on software OpenGL (Mesa's llvmpipe, the development machine: no
//! GPU) is measured in BENCHMARKS.md ("Editor telemetry and painting"). The choices, all
//! on by default ([`PaintFlags::ALL`]):
//!
//! - [`PaintFlags::CACHE`]: the playability map's static layers (background, grid, wedge,
//!   curves) are tessellated once into a mesh and reused until the curves, the rectangle or
//!   the pixel density change (`super::map`);
//! - [`PaintFlags::DECIMATE`]: the scope's traces have at most two points per pixel column
//!   (`super::scope::column_points`) however long the note's period;
//! - [`PaintFlags::NO_DITHER`]: egui_glow's dithering (a noise term per fragment, against
//!   banding in gradients the editor does not draw) is off: a cheaper fragment shader,
//!   which is what software rasterising pays for per pixel;
//! - [`PaintFlags::PANEL_CLEAR`]: the window is cleared to the panel's colour and the
//!   central panel paints no background of its own: one full-window fill less a frame;
//! - [`PaintFlags::NEAREST`]: the font atlas (the texture every egui shape samples: text
//!   its glyphs, everything else one white texel) is sampled at the nearest texel, not
//!   bilinearly (egui asks for linear). egui rasterises glyphs at the window's pixel
//!   density and places them on whole pixels, so the text looks the same; set by a paint
//!   callback at the start of each frame (`nearest_font_texels`);
//! - [`PaintFlags::FLAT`]: the scope, the map and the bow pad are drawn on the panel's
//!   own background, framed by a 1-px line, instead of filling their rectangles (about
//!   three quarters of the window) with a darker grey: fewer pixels to blend;
//! - [`PaintFlags::TRACE_MESH`]: the scope's traces are one mesh each, a 1.5-px band of two
//!   triangles a segment ([`trace_mesh`]), instead of egui's feathered polyline (six a
//!   segment): triangle set-up is what software rasterising pays per shape.
//!
//! Set before a window opens (dithering is chosen when its painter is made); the others
//! take effect on the next frame.

use std::sync::atomic::{AtomicU16, Ordering};

/// A set of painting choices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PaintFlags(pub u16);

impl PaintFlags {
    pub const CACHE: Self = Self(1);
    pub const DECIMATE: Self = Self(2);
    pub const NO_DITHER: Self = Self(4);
    pub const PANEL_CLEAR: Self = Self(8);
    pub const NEAREST: Self = Self(16);
    pub const FLAT: Self = Self(32);
    pub const TRACE_MESH: Self = Self(64);
    /// The benchmark's floor: the window cleared and nothing drawn (not a painting choice:
    /// what a frame costs before the editor draws anything).
    pub const BLANK: Self = Self(128);
    /// The benchmark's switch: the map without its simulated cells (`super::refine`; not
    /// a painting choice: what drawing them costs).
    pub const NO_CELLS: Self = Self(256);
    /// None of them: how the editor painted before (the benchmark's baseline).
    pub const NONE: Self = Self(0);
    /// All of them: the default.
    pub const ALL: Self = Self(127);

    /// Whether every choice of `other` is in `self`.
    pub fn has(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }
}

static FLAGS: AtomicU16 = AtomicU16::new(PaintFlags::ALL.0);

/// Paint with `flags` from now on (the benchmark's switch; the default is
/// [`PaintFlags::ALL`]).
#[doc(hidden)]
pub fn set_paint_flags(flags: PaintFlags) {
    FLAGS.store(flags.0, Ordering::Relaxed);
}

/// The choices painting follows now.
pub fn paint_flags() -> PaintFlags {
    PaintFlags(FLAGS.load(Ordering::Relaxed))
}

/// Whether the map must re-tessellate its static layers every frame.
pub(super) fn uncached() -> bool {
    !paint_flags().has(PaintFlags::CACHE)
}

/// A paint callback that makes the font atlas sample the nearest texel (egui_glow sets
/// linear filtering whenever it uploads the atlas: this runs before every frame's first
/// shape). GUI thread, inside egui_glow's painting.
pub(super) fn nearest_font_texels(rect: egui::Rect) -> egui::PaintCallback {
    egui::PaintCallback {
        rect,
        callback: std::sync::Arc::new(egui_glow::CallbackFn::new(|_info, painter| {
            use egui_glow::glow::{self, HasContext as _};
            let Some(texture) = painter.texture(egui::TextureId::default()) else {
                return;
            };
            let gl = painter.gl();
            // SAFETY: egui_glow calls back with its context current, and the texture is
            // its own live font atlas; only its sampling parameters change.
            unsafe {
                gl.bind_texture(glow::TEXTURE_2D, Some(texture));
                gl.tex_parameter_i32(
                    glow::TEXTURE_2D,
                    glow::TEXTURE_MAG_FILTER,
                    glow::NEAREST as i32,
                );
                gl.tex_parameter_i32(
                    glow::TEXTURE_2D,
                    glow::TEXTURE_MIN_FILTER,
                    glow::NEAREST as i32,
                );
            }
        })),
    }
}

/// The polyline `points` as a band `width` (points) wide in `colour`: two triangles a
/// segment, no feathering.
pub fn trace_mesh(points: &[egui::Pos2], width: f32, colour: egui::Color32) -> egui::Mesh {
    let mut mesh = egui::Mesh::default();
    mesh.reserve_vertices(4 * points.len());
    mesh.reserve_triangles(2 * points.len());
    for w in points.windows(2) {
        let d = w[1] - w[0];
        let len = d.length();
        // A zero-length or non-finite segment has no direction: skipped.
        if len.is_nan() || len <= 1e-6 {
            continue;
        }
        let n = egui::vec2(-d.y, d.x) * (0.5 * width / len);
        let base = mesh.vertices.len() as u32;
        for p in [w[0] - n, w[0] + n, w[1] - n, w[1] + n] {
            mesh.colored_vertex(p, colour);
        }
        mesh.add_triangle(base, base + 1, base + 2);
        mesh.add_triangle(base + 1, base + 3, base + 2);
    }
    mesh
}

/// The window's clear colour that shows as `colour` on screen.
///
/// egui-baseview hands its clear colour (an [`egui::Rgba`]) to `glClearColor` unconverted,
/// and the window's framebuffer holds the gamma-encoded (sRGB) values egui_glow's shader
/// writes, so the clear must be `colour`'s sRGB bytes / 255. egui's `Rgba::from(Color32)`
/// is the linear value instead, which showed the panel's grey 27 as 3 (near black; found
/// by `standalone/tests/play_editor.rs`, which reads the `rosin play` window back).
pub fn clear_colour(colour: egui::Color32) -> egui::Rgba {
    let [r, g, b, _] = colour.to_array();
    egui::Rgba::from_rgba_premultiplied(
        f32::from(r) / 255.0,
        f32::from(g) / 255.0,
        f32::from(b) / 255.0,
        1.0,
    )
}

/// The panel's colour (egui's dark theme, the editor's): what the window is cleared to and
/// the displays are drawn on; sRGB. The GUI tests look for it in screenshots.
pub fn panel_rgb() -> [u8; 3] {
    let [r, g, b, _] = egui::Visuals::dark().panel_fill.to_array();
    [r, g, b]
}

/// A display's background: filled with `fill`, or with [`PaintFlags::FLAT`] only framed.
pub(super) fn background(rect: egui::Rect, radius: f32, fill: egui::Color32) -> egui::Shape {
    if paint_flags().has(PaintFlags::FLAT) {
        egui::Shape::rect_stroke(
            rect,
            radius,
            egui::Stroke::new(1.0, egui::Color32::from_gray(60)),
            egui::StrokeKind::Inside,
        )
    } else {
        egui::Shape::rect_filled(rect, radius, fill)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The clear colour is the sRGB value over 255, not egui's linear conversion.
    #[test]
    fn clear_colour_is_gamma_encoded() {
        let c = clear_colour(egui::Color32::from_gray(27));
        assert!((c.r() - 27.0 / 255.0).abs() < 1e-6 && c.a() == 1.0, "{c:?}");
        assert!(egui::Rgba::from(egui::Color32::from_gray(27)).r() < 0.011);
    }

    /// A trace's mesh: two triangles a segment, the band `width` wide around the line.
    #[test]
    fn trace_mesh_is_a_band() {
        let pts = [
            egui::pos2(0.0, 0.0),
            egui::pos2(10.0, 0.0),
            egui::pos2(10.0, 5.0),
        ];
        let mesh = trace_mesh(&pts, 2.0, egui::Color32::RED);
        assert_eq!(mesh.indices.len(), 2 * 2 * 3);
        assert!(mesh.is_valid());
        let ys: Vec<f32> = mesh.vertices[..4].iter().map(|v| v.pos.y).collect();
        assert_eq!(ys, [-1.0, 1.0, -1.0, 1.0]);
        assert!(mesh.vertices.iter().all(|v| v.color == egui::Color32::RED));
    }
}
