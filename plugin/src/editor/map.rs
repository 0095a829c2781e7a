//! The live playability map (issue 16): the Schelleng plane, log β × log bow force, for
//! the note the bowed string plays now, at its bow speed, on the chosen body, with the
//! analytic limits of docs/physics.md §7 from `rosin::playability`:
//!
//! - F_max, Schelleng's Eq. 4 (above it the string cannot release: raucous);
//! - F_min, Woodhouse's Eq. 5 from the body's admittance (dashed), and Mansour's revision
//!   Eq. 11 with ζ (solid; below it, multiple slip); the playable wedge between Eq. 11
//!   and Eq. 4 is shaded. With the rigid body both minima are zero and not drawn.
//!
//! Δμ is that of the engine's friction curve at the Helmholtz slip speed v_b/β (§7.4);
//! for the thermal models it is the same curve's value, a guide only. The curves are
//! recomputed on the GUI thread when the note, speed, string or body change (at most
//! every [`RECOMPUTE_S`]; about a millisecond: one Eq. 5 brace and [`NUM_BETAS`] Eq. 11
//! braces), never on the audio thread. The operating point (effective β, force) moves
//! live; its trail is coloured by the measured motion class ([`super::scope`]).
//!
//! Under the curves, a coarse grid of cells simulated by the Schelleng study on the
//! window's worker thread ([`super::refine`]), each in its motion class's colour, fills in
//! as the cells finish; redone when the note, speed or instrument change.

use std::collections::VecDeque;
use std::sync::Arc;
use std::time::{Duration, Instant};

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2, pos2};
use rosin::body::{Mode, admittance};
use rosin::bow::FrictionConfig;
use rosin::playability::{Bowing, DeltaMu, MinForceSolver, SlipSpeed, Torsion};
use rosin::string::StringParams;

use super::refine::{self, Refiner};
use super::scope::motion_colour;
use crate::params::Structure;
use crate::telemetry::{Motion, Snapshot};

/// β range of the plane (the bow-position parameter's range).
pub const BETA_RANGE: (f64, f64) = (0.02, 0.3);
/// Force range of the plane, N.
pub const FORCE_RANGE_N: (f64, f64) = (0.01, 20.0);
/// β points of the curves (log-spaced).
pub const NUM_BETAS: usize = 40;
/// Shortest time between two recomputations of the curves.
pub const RECOMPUTE_S: f64 = 0.1;
/// Trail points kept (one per frame while the bow is on: ~2 s at 60 fps).
pub const TRAIL_POINTS: usize = 120;

/// Recomputations of the curves in this process, and their time, ns (the GUI benchmark).
pub static RECOMPUTES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
pub static RECOMPUTE_NS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// What the curves were computed for.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Key {
    string: usize,
    pitch_hz: f64,
    speed_mps: f64,
    structure_body: crate::params::BodyChoice,
    string_set: crate::params::StringSetChoice,
}

impl Key {
    /// Close enough to `other` to keep its curves (3 cents, 3 % speed).
    fn close(&self, other: &Key) -> bool {
        self.string == other.string
            && self.structure_body == other.structure_body
            && self.string_set == other.string_set
            && (self.pitch_hz / other.pitch_hz).ln().abs() < 3.0 / 1200.0 * std::f64::consts::LN_2
            && (self.speed_mps / other.speed_mps).ln().abs() < 0.03
    }
}

/// The limits of one note: per β of [`Curves::betas`], F_max (Eq. 4), F_min (Eq. 5, 11), N.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Curves {
    pub betas: Vec<f64>,
    pub max_force_n: Vec<f64>,
    pub min_force_eq5_n: Vec<f64>,
    pub min_force_eq11_n: Vec<f64>,
}

/// The limits for string `z0_kg_s` sounding `pitch_hz`, bowed at `speed_mps`, on `modes`.
pub fn curves(
    solver: &mut MinForceSolver,
    z0_kg_s: f64,
    pitch_hz: f64,
    speed_mps: f64,
    modes: &[Mode],
) -> Curves {
    let curve = FrictionConfig::default().curve;
    let (lo, hi) = BETA_RANGE;
    let betas: Vec<f64> = (0..NUM_BETAS)
        .map(|k| lo * (hi / lo).powf(k as f64 / (NUM_BETAS - 1) as f64))
        .collect();
    let y = |f: f64| admittance(modes, f);
    // Eq. 5's brace does not depend on β: once per note.
    let brace5 = solver.brace_eq5(pitch_hz, y);
    let mut out = Curves {
        betas: betas.clone(),
        ..Curves::default()
    };
    for &beta in &betas {
        let bowing = Bowing {
            bow_speed_mps: speed_mps.abs(),
            beta,
            z0_kg_s,
            delta_mu: DeltaMu::Curve {
                curve,
                slip: SlipSpeed::Relative,
            },
            torsion: Torsion::Ignored,
        };
        out.max_force_n.push(bowing.max_force_n());
        if modes.is_empty() {
            // Rigid bridge: Y = 0, no minimum (and ζ is 0/0 where sin nπβ = 0).
            out.min_force_eq5_n.push(0.0);
            out.min_force_eq11_n.push(0.0);
            continue;
        }
        out.min_force_eq5_n.push(bowing.prefactor() * brace5);
        out.min_force_eq11_n
            .push(bowing.prefactor() * solver.brace_eq11(z0_kg_s, pitch_hz, beta, y));
    }
    out
}

/// The map's state between frames.
pub struct PlayabilityMap {
    solver: MinForceSolver,
    key: Option<Key>,
    curves: Curves,
    computed: Option<Instant>,
    trail: VecDeque<(f64, f64, Motion)>,
    /// Time the last computation took (shown in the tooltip).
    compute_time: Duration,
    /// Counts the computations of the curves (keys the static layer).
    version: u64,
    /// The static layers as last tessellated.
    layer: Option<StaticLayer>,
    /// The simulated cells, on the window's worker thread.
    refiner: Refiner,
    /// When the refinement's job was last compared with the note shown.
    job_checked: Option<Instant>,
}

impl Default for PlayabilityMap {
    fn default() -> Self {
        Self {
            solver: MinForceSolver::default(),
            key: None,
            curves: Curves::default(),
            computed: None,
            trail: VecDeque::with_capacity(TRAIL_POINTS),
            compute_time: Duration::ZERO,
            version: 0,
            layer: None,
            refiner: Refiner::default(),
            job_checked: None,
        }
    }
}

impl PlayabilityMap {
    /// Follow the bowed string: recompute the curves if its note, speed or the body
    /// moved, and extend the trail.
    pub fn update(
        &mut self,
        snapshot: &Snapshot,
        structure: &Structure,
        i: usize,
        motion: Option<Motion>,
    ) {
        let Some(st) = snapshot.strings.get(i).copied() else {
            return;
        };
        let Some(set) = rosin::string::string_set(structure.string_set.set_name()) else {
            return;
        };
        let Some(string) = set.strings.get(i) else {
            return;
        };
        let pitch_hz = if st.pitch_hz > 1.0 {
            st.pitch_hz
        } else {
            string.open_freq_hz
        };
        let speed_mps = if st.speed_mps.abs() > 1e-3 {
            st.speed_mps.abs()
        } else {
            f64::from(crate::params::DEFAULT_BOW_SPEED_MPS)
        };
        let key = Key {
            string: i,
            pitch_hz,
            speed_mps,
            structure_body: structure.body,
            string_set: structure.string_set,
        };
        let due = self
            .computed
            .is_none_or(|t| t.elapsed().as_secs_f64() >= RECOMPUTE_S);
        if self.key.is_none_or(|k| !k.close(&key)) && due {
            self.recompute(key, string, structure);
        }
        let check_job = self
            .job_checked
            .is_none_or(|t| t.elapsed().as_secs_f64() >= RECOMPUTE_S);
        if check_job {
            self.job_checked = Some(Instant::now());
            self.request_cells(string, structure, pitch_hz, speed_mps);
        }
        if self.refiner.poll() {
            self.version += 1;
        }
        if st.bowed()
            && let Some(m) = motion
        {
            if self.trail.len() == TRAIL_POINTS {
                self.trail.pop_front();
            }
            self.trail.push_back((st.beta, st.force_n, m));
        }
    }

    /// The curves for `key` (the trail restarts on another string or a note more than
    /// 3 % away).
    fn recompute(&mut self, key: Key, string: &StringParams, structure: &Structure) {
        if self.key.is_some_and(|k| {
            k.string != key.string || (k.pitch_hz / key.pitch_hz).ln().abs() > 0.03
        }) {
            self.trail.clear();
        }
        let modes =
            rosin::body::body_preset(structure.body.preset_name()).map_or(&[][..], |b| b.modes);
        let t0 = Instant::now();
        self.curves = curves(
            &mut self.solver,
            string.z0_kg_s(),
            key.pitch_hz,
            key.speed_mps,
            modes,
        );
        self.compute_time = t0.elapsed();
        RECOMPUTES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        RECOMPUTE_NS.fetch_add(
            self.compute_time.as_nanos() as u64,
            std::sync::atomic::Ordering::Relaxed,
        );
        self.key = Some(key);
        self.computed = Some(Instant::now());
        self.version += 1;
    }

    /// Ask the worker for the simulated cells of this note, speed and instrument
    /// (`refine`; a job it already runs is kept).
    fn request_cells(
        &mut self,
        string: &StringParams,
        structure: &Structure,
        pitch_hz: f64,
        speed_mps: f64,
    ) {
        let engine = crate::config::voice_config(structure, 48_000.0).engine;
        let job = refine::Job {
            string: *string,
            // The study stops the string's preset, which cannot sound below its open
            // pitch: an open string tuned lower (the Tuning parameters) is simulated
            // at the preset's (a few cents apart).
            pitch_hz: pitch_hz.max(string.open_freq_hz),
            speed_mps,
            body_modes: engine.body_modes,
            friction: engine.friction,
            stiffness: engine.stiffness,
            finger_stopped: engine.finger_stopped,
        };
        if self.refiner.request(job) {
            self.version += 1;
        }
    }

    /// Draw the plane in a `size` rectangle, the operating point of `snapshot`'s string
    /// `string` on it. The static layers (background, grid, the playable wedge, the three
    /// curves) are tessellated once into a mesh and reused until the curves, the
    /// rectangle or the pixel density change ([`StaticLayer`]); only the labels, the
    /// trail and the operating point are new shapes each frame.
    pub fn show(
        &mut self,
        ui: &mut egui::Ui,
        snapshot: &Snapshot,
        string: usize,
        size: Vec2,
    ) -> Rect {
        let (rect, response) = ui.allocate_exact_size(size, Sense::hover());
        let painter = ui.painter_at(rect);
        let plane = Plane::new(rect);
        let key = (
            rect,
            ui.ctx().pixels_per_point(),
            self.version,
            super::paint::paint_flags(),
        );
        let mesh = match &self.layer {
            Some(layer) if layer.key == key && cache_static_layers() => layer.mesh.clone(),
            _ => {
                let shapes = static_shapes(&plane, &self.curves, self.refiner.cells());
                let mesh = Arc::new(tessellate(ui.ctx(), shapes));
                self.layer = Some(StaticLayer {
                    key,
                    mesh: mesh.clone(),
                });
                mesh
            }
        };
        painter.add(egui::Shape::Mesh(mesh));
        axis_labels(&painter, &plane);
        self.paint_trail(&painter, &plane);
        let st = snapshot.strings.get(string);
        if let Some(st) = st.filter(|s| s.bowed()) {
            let p = plane.to_screen(st.beta, st.force_n);
            painter.circle_stroke(p, 6.0, Stroke::new(2.0, Color32::WHITE));
        }
        painter.text(
            plane.plot.left_top() + Vec2::new(4.0, 0.0),
            egui::Align2::LEFT_TOP,
            match self.key {
                Some(k) => format!(
                    "string {}, {:.1} Hz, v_b {:.3} m/s; red Eq. 4, yellow Eq. 11, dashed Eq. 5; \
                     cells {}/{}",
                    k.string + 1,
                    k.pitch_hz,
                    k.speed_mps,
                    self.refiner.done(),
                    refine::NUM_CELLS
                ),
                None => String::from("bow force (N) against β"),
            },
            egui::FontId::monospace(10.0),
            Color32::from_gray(170),
        );
        response.on_hover_text(format!(
            "Schelleng plane of the note the string shown plays (the one bowed hardest, or \
             the one picked in the lights): bow force (N, log) against bow position β \
             (log). Between the yellow line (minimum force, Mansour's Eq. 11; dashed: \
             Woodhouse's Eq. 5) and the red line (maximum force, Schelleng's Eq. 4) the \
             string can keep Helmholtz motion (shaded). The white ring is where you bow \
             now; the trail shows the measured motion (green Helmholtz, yellow multiple \
             slip, red raucous, blue decaying). The coloured cells under the lines are \
             simulated by the Schelleng study ({n}×{n} cells, each a steady bowing of this \
             note at this speed started from Helmholtz motion, in the colour of the motion \
             it settles to; no torsion), on a background thread: {done} of {all} done. \
             docs/physics.md §6.4, §7. Curves computed in {:.2} ms.",
            self.compute_time.as_secs_f64() * 1e3,
            n = refine::CELLS_PER_AXIS,
            done = self.refiner.done(),
            all = refine::NUM_CELLS,
        ));
        rect
    }

    /// The trail of the operating point, older points fainter.
    fn paint_trail(&self, painter: &egui::Painter, plane: &Plane) {
        for (idx, (b, f, m)) in self.trail.iter().enumerate() {
            let alpha = (40 + 200 * idx / self.trail.len().max(1)) as u8;
            let col = motion_colour(*m);
            painter.circle_filled(
                plane.to_screen(*b, *f),
                2.5,
                Color32::from_rgba_unmultiplied(col.r(), col.g(), col.b(), alpha),
            );
        }
    }
}

/// The map's static layers, tessellated: for (rectangle, pixels per point, curves'
/// version).
struct StaticLayer {
    key: (Rect, f32, u64, super::paint::PaintFlags),
    mesh: Arc<egui::Mesh>,
}

/// Whether the map reuses its tessellated static layers (always, unless the painting
/// benchmark turns it off to measure what they save).
fn cache_static_layers() -> bool {
    !super::paint::uncached()
}

/// The plane's geometry: log β across, log force up.
struct Plane {
    rect: Rect,
    plot: Rect,
}

impl Plane {
    fn new(rect: Rect) -> Self {
        Self {
            rect,
            plot: rect.shrink2(Vec2::new(30.0, 16.0)),
        }
    }

    fn to_screen(&self, beta: f64, force: f64) -> Pos2 {
        let (blo, bhi) = BETA_RANGE;
        let (flo, fhi) = FORCE_RANGE_N;
        let x = (beta / blo).ln() / (bhi / blo).ln();
        let y = (force.max(flo * 0.5) / flo).ln() / (fhi / flo).ln();
        pos2(
            self.plot.left() + self.plot.width() * x as f32,
            self.plot.bottom() - self.plot.height() * y.clamp(-0.05, 1.05) as f32,
        )
    }
}

/// Forces and β values of the grid lines.
const GRID_FORCES_N: [f64; 4] = [0.01, 0.1, 1.0, 10.0];
const GRID_BETAS: [f64; 5] = [0.02, 0.05, 0.1, 0.2, 0.3];

/// Background, the simulated cells, grid, the playable wedge between Eq. 11 and Eq. 4
/// (vertical strips) and the curves.
fn static_shapes(plane: &Plane, c: &Curves, cells: &refine::Cells) -> Vec<egui::Shape> {
    let (blo, flo) = (BETA_RANGE.0, FORCE_RANGE_N.0);
    let plot = plane.plot;
    let mut shapes = vec![super::paint::background(
        plane.rect,
        3.0,
        Color32::from_gray(18),
    )];
    let (betas, forces) = (refine::beta_edges(), refine::force_edges_n());
    let draw_cells = !super::paint::paint_flags().has(super::paint::PaintFlags::NO_CELLS);
    for (idx, cell) in cells.iter().enumerate().filter(|_| draw_cells) {
        let Some(Some(class)) = cell else {
            continue;
        };
        let (bi, fi) = (idx / refine::CELLS_PER_AXIS, idx % refine::CELLS_PER_AXIS);
        let a = plane.to_screen(betas[bi], forces[fi + 1]);
        let b = plane.to_screen(betas[bi + 1], forces[fi]);
        let col = motion_colour(Motion::Measured(*class));
        shapes.push(egui::Shape::rect_filled(
            Rect::from_two_pos(a, b).shrink(1.0),
            0.0,
            Color32::from_rgba_unmultiplied(col.r(), col.g(), col.b(), CELL_ALPHA),
        ));
    }
    let grid = Stroke::new(1.0, Color32::from_gray(40));
    for f in GRID_FORCES_N {
        let y = plane.to_screen(blo, f).y;
        shapes.push(egui::Shape::line_segment(
            [pos2(plot.left(), y), pos2(plot.right(), y)],
            grid,
        ));
    }
    for b in GRID_BETAS {
        let x = plane.to_screen(b, flo).x;
        shapes.push(egui::Shape::line_segment(
            [pos2(x, plot.top()), pos2(x, plot.bottom())],
            grid,
        ));
    }
    for k in 0..c.betas.len().saturating_sub(1) {
        let (lo_f, hi_f) = (c.min_force_eq11_n[k].max(flo * 0.5), c.max_force_n[k]);
        if hi_f > lo_f {
            let a = plane.to_screen(c.betas[k], hi_f);
            let b = plane.to_screen(c.betas[k + 1], lo_f);
            shapes.push(egui::Shape::rect_filled(
                Rect::from_two_pos(a, b),
                0.0,
                Color32::from_rgba_unmultiplied(60, 200, 90, 30),
            ));
        }
    }
    let line = |values: &[f64]| -> Vec<Pos2> {
        c.betas
            .iter()
            .zip(values)
            .filter(|(_, f)| **f > 0.0 && f.is_finite())
            .map(|(b, f)| plane.to_screen(*b, *f))
            .collect()
    };
    shapes.push(egui::Shape::line(
        line(&c.max_force_n),
        Stroke::new(2.0, MAX_COLOUR),
    ));
    shapes.push(egui::Shape::line(
        line(&c.min_force_eq11_n),
        Stroke::new(2.0, MIN_COLOUR),
    ));
    shapes.extend(egui::Shape::dashed_line(
        &line(&c.min_force_eq5_n),
        Stroke::new(1.0, MIN_COLOUR),
        6.0,
        4.0,
    ));
    shapes
}

/// Opacity of a simulated cell (under the wedge's shading and the curves).
const CELL_ALPHA: u8 = 45;

/// Eq. 4's colour (red) and Eq. 5 / 11's (yellow).
pub const MAX_COLOUR: Color32 = Color32::from_rgb(230, 80, 70);
pub const MIN_COLOUR: Color32 = Color32::from_rgb(230, 190, 40);

/// The axes' numbers.
fn axis_labels(painter: &egui::Painter, plane: &Plane) {
    let (blo, flo) = (BETA_RANGE.0, FORCE_RANGE_N.0);
    let small = egui::FontId::monospace(10.0);
    let grey = Color32::from_gray(130);
    for f in GRID_FORCES_N {
        let y = plane.to_screen(blo, f).y;
        let at = pos2(plane.rect.left() + 2.0, y);
        painter.text(
            at,
            egui::Align2::LEFT_CENTER,
            format!("{f}"),
            small.clone(),
            grey,
        );
    }
    for b in GRID_BETAS {
        let x = plane.to_screen(b, flo).x;
        let at = pos2(x, plane.rect.bottom() - 2.0);
        painter.text(
            at,
            egui::Align2::CENTER_BOTTOM,
            format!("{b}"),
            small.clone(),
            grey,
        );
    }
}

/// `shapes` tessellated into one mesh at the context's pixel density and tessellation
/// options (no text among them: the mesh uses only the font atlas's white texel).
fn tessellate(ctx: &egui::Context, shapes: Vec<egui::Shape>) -> egui::Mesh {
    let ppp = ctx.pixels_per_point();
    let options = ctx.tessellation_options(|o| *o);
    let mut tessellator = egui::epaint::Tessellator::new(ppp, options, [1, 1], vec![]);
    let mut mesh = egui::Mesh::default();
    for shape in shapes {
        tessellator.tessellate_shape(shape, &mut mesh);
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On the cello body the map's limits are the library's: Eq. 4 falls as 1/β, Eq. 11
    /// lies below Eq. 4 somewhere (a playable wedge), and the rigid body has no minimum.
    #[test]
    fn curves_are_the_playability_formulas() {
        let mut solver = MinForceSolver::default();
        let d3 = &rosin::string::string_set("cello").unwrap().strings[2];
        let modes = rosin::body::body_preset("cello").unwrap().modes;
        let c = curves(&mut solver, d3.z0_kg_s(), 146.83, 0.1, modes);
        assert_eq!(c.betas.len(), NUM_BETAS);
        assert!((c.betas[0] - BETA_RANGE.0).abs() < 1e-12);
        assert!((c.betas[NUM_BETAS - 1] - BETA_RANGE.1).abs() < 1e-12);
        for k in 1..NUM_BETAS {
            assert!(c.max_force_n[k] < c.max_force_n[k - 1]);
        }
        assert!((0..NUM_BETAS).any(|k| c.min_force_eq11_n[k] < c.max_force_n[k]));
        let bowing = Bowing {
            bow_speed_mps: 0.1,
            beta: c.betas[10],
            z0_kg_s: d3.z0_kg_s(),
            delta_mu: DeltaMu::Curve {
                curve: FrictionConfig::default().curve,
                slip: SlipSpeed::Relative,
            },
            torsion: Torsion::Ignored,
        };
        assert_eq!(c.max_force_n[10], bowing.max_force_n());
        let eq11 = solver.min_force_eq11_n(&bowing, 146.83, |f| admittance(modes, f));
        assert!((c.min_force_eq11_n[10] - eq11).abs() <= 1e-12 * eq11);
        let rigid = curves(&mut solver, d3.z0_kg_s(), 146.83, 0.1, &[]);
        assert!(
            rigid.min_force_eq11_n.iter().all(|f| *f == 0.0),
            "{:?}",
            rigid.min_force_eq11_n
        );
    }
}
