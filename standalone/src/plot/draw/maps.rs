//! The study maps drawn: Guettler maps (one or two panels and the colour bar of the
//! transient length) and Schelleng diagrams (a panel per note with the Eq. 4, 5 and 11
//! lines, and the colour bar of the sawtoothness), on any plotters backend.

use super::{FONT, Figure, err, render, rgb};
use crate::plot::sweep::{GuettlerMap, Point, SAWTOOTHNESS_RANGE, TRANSIENT_CAP_PERIODS, viridis};
use crate::plot::{Format, RGBColor as Rgb};
use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use rosin::analysis::motion::MotionClass;
use rosin::playability::MinForceSolver;
use rosin::study::schelleng::{Limits, SchellengStudy};
use rosin::study::sweep::logspace;
use std::path::Path;

/// Draw one or two Guettler maps side by side into `path` in `format`.
pub fn guettler(
    path: &Path,
    format: Format,
    left: &GuettlerMap,
    right: Option<&GuettlerMap>,
) -> Result<()> {
    let panels: Vec<&GuettlerMap> = std::iter::once(left).chain(right).collect();
    render(path, format, &Guettler(panels))
}

/// Draw the Schelleng diagrams of `points` (one panel per note) into `path` in `format`.
pub fn schelleng(
    path: &Path,
    format: Format,
    study: &SchellengStudy,
    points: &[Point],
) -> Result<()> {
    render(path, format, &Schelleng::new(study, points))
}

/// Sorted unique values and the half spacing (for cell rectangles).
fn axis(values: impl Iterator<Item = f64>) -> (Vec<f64>, f64) {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    let half = if v.len() > 1 {
        (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64 / 2.0
    } else {
        0.05
    };
    (v, half)
}

fn viridis_rgb(t: f64) -> RGBColor {
    rgb(viridis(t))
}

/// A colour bar of viridis over `lo..hi` in `area`, captioned `caption`; `(top, bottom)`
/// margins, pixels, and `ticks` labels (`None`: plotters' choice).
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (lo, hi): (f64, f64),
    caption: (&str, u32),
    (top, bottom): (u32, u32),
    ticks: Option<usize>,
) -> Result<()> {
    let mut cb = ChartBuilder::on(area)
        .margin_top(top)
        .margin_bottom(bottom)
        .margin_right(10)
        .y_label_area_size(40)
        .caption(caption.0, (FONT, caption.1))
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(err)?;
    let mut mesh = cb.configure_mesh();
    mesh.disable_mesh().disable_x_axis();
    if let Some(n) = ticks {
        mesh.y_labels(n);
    }
    mesh.label_style((FONT, caption.1 - 1))
        .draw()
        .map_err(err)?;
    let n = 100;
    cb.draw_series((0..n).map(|i| {
        let a = lo + (hi - lo) * i as f64 / n as f64;
        let b = lo + (hi - lo) * (i + 1) as f64 / n as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            viridis_rgb((i as f64 + 0.5) / n as f64).filled(),
        )
    }))
    .map_err(err)?;
    Ok(())
}

/// Guettler maps, side by side.
struct Guettler<'a>(Vec<&'a GuettlerMap>);

impl Figure for Guettler<'_> {
    fn size(&self) -> (u32, u32) {
        (560 * self.0.len() as u32 + 110, 560)
    }

    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let (maps, bar) = root.split_horizontally(self.size().0 - 110);
        let areas = maps.split_evenly((1, self.0.len()));
        for (area, map) in areas.iter().zip(&self.0) {
            guettler_panel(area, map)?;
        }
        // Colour bar: transient length 0 … 25 periods.
        colour_bar(
            &bar,
            (0.0, TRANSIENT_CAP_PERIODS),
            ("periods", 14),
            (40, 57),
            Some(6),
        )
    }
}

/// One Guettler map: a filled cell per grid point.
fn guettler_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    map: &GuettlerMap,
) -> Result<()> {
    let (xs, hx) = axis(map.cells.iter().map(|c| c.0));
    let (fs, hf) = axis(map.cells.iter().map(|c| c.1));
    if xs.is_empty() {
        return Ok(());
    }
    let mut chart = ChartBuilder::on(area)
        .caption(&map.title, (FONT, 18))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(
            (xs[0] - hx)..(xs[xs.len() - 1] + hx),
            (fs[0] - hf)..(fs[fs.len() - 1] + hf),
        )
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(map.x_label.as_str())
        .y_desc("bow force (N)")
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(err)?;
    chart
        .draw_series(map.cells.iter().map(|&(x, f, t)| {
            let colour = match t {
                Some(t) => viridis_rgb(t / TRANSIENT_CAP_PERIODS),
                None => BLACK,
            };
            Rectangle::new([(x - hx, f - hf), (x + hx, f + hf)], colour.filled())
        }))
        .map_err(err)?;
    Ok(())
}

/// Schelleng diagrams, a panel per note.
struct Schelleng<'a> {
    study: &'a SchellengStudy,
    points: &'a [Point],
    notes: Vec<f64>,
    cols: usize,
    rows: usize,
    /// The β and force ranges of every panel.
    range: ((f64, f64), (f64, f64)),
}

/// Panel size, pixels.
const PANEL: (u32, u32) = (360, 320);

impl<'a> Schelleng<'a> {
    fn new(study: &'a SchellengStudy, points: &'a [Point]) -> Self {
        let mut notes: Vec<f64> = points.iter().map(|p| p.f0_hz).collect();
        notes.sort_by(f64::total_cmp);
        notes.dedup();
        let cols = notes.len().clamp(1, 6);
        let rows = notes.len().div_ceil(cols);
        let (bmin, bmax) = points.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
            (a.min(p.beta), b.max(p.beta))
        });
        let (fmin, fmax) = points.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
            (a.min(p.force_n), b.max(p.force_n))
        });
        Self {
            study,
            points,
            notes,
            cols,
            rows,
            range: ((bmin / 1.1, bmax * 1.1), (fmin / 1.3, fmax * 1.3)),
        }
    }
}

impl Figure for Schelleng<'_> {
    fn size(&self) -> (u32, u32) {
        (
            PANEL.0 * self.cols as u32 + 100,
            PANEL.1 * self.rows as u32 + 40,
        )
    }

    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let (top, body) = root.split_vertically(40);
        top.draw(&Text::new(
            "Helmholtz: colour = sawtoothness; grey = other motion. Lines: Eq. 4 (blue), Eq. 5 (red), Eq. 11 (black)",
            (10, 12),
            (FONT, 16),
        ))
        .map_err(err)?;
        let (grid, bar) = body.split_horizontally(self.size().0 - 100);
        let areas = grid.split_evenly((self.rows, self.cols));
        let mut solver = MinForceSolver::default();
        for (area, &f0) in areas.iter().zip(&self.notes) {
            self.panel(area, &mut solver, f0)?;
        }
        colour_bar(&bar, SAWTOOTHNESS_RANGE, ("sawtooth.", 13), (30, 40), None)
    }
}

impl Schelleng<'_> {
    /// The panel of the note `f0`: the limits' lines, then the points.
    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        solver: &mut MinForceSolver,
        f0: f64,
    ) -> Result<()> {
        let ((bmin, bmax), (fmin, fmax)) = self.range;
        let modes = &self.study.config().instrument.body_modes;
        let nearest = modes
            .iter()
            .min_by(|a, b| (a.freq_hz - f0).abs().total_cmp(&(b.freq_hz - f0).abs()));
        let caption = match nearest {
            Some(m) => format!("{f0:.2} Hz ({:+.2} Hz)", f0 - m.freq_hz),
            None => format!("{f0:.2} Hz"),
        };
        let mut chart = ChartBuilder::on(area)
            .caption(caption, (FONT, 15))
            .margin(6)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d((bmin..bmax).log_scale(), (fmin..fmax).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("β")
            .y_desc("bow force (N)")
            .label_style((FONT, 12))
            .axis_desc_style((FONT, 13))
            .x_label_formatter(&|b| format!("{b:.3}"))
            .y_label_formatter(&|f| format!("{f:.2}"))
            .draw()
            .map_err(err)?;
        let limits: Vec<(f64, Limits)> = logspace(bmin, bmax, 60)
            .iter()
            .map(|&b| (b, self.study.limits(solver, f0, b)))
            .collect();
        let clip = |f: f64| f.clamp(fmin, fmax);
        for (colour, pick) in [(BLUE, 0usize), (RED, 1), (BLACK, 2)] {
            let line = limits.iter().map(|(b, l)| {
                let v = match pick {
                    0 => l.max_force_eq4_n,
                    1 => l.min_force_eq5_n,
                    _ => l.min_force_eq11_n,
                };
                (*b, clip(v))
            });
            chart
                .draw_series(LineSeries::new(line, colour.stroke_width(2)))
                .map_err(err)?;
        }
        let mine: Vec<&Point> = self.points.iter().filter(|p| p.f0_hz == f0).collect();
        let grey = rgb(Rgb(170, 170, 170));
        chart
            .draw_series(
                mine.iter()
                    .filter(|p| p.class != MotionClass::Helmholtz)
                    .map(|p| Circle::new((p.beta, p.force_n), 2, grey.filled())),
            )
            .map_err(err)?;
        let (lo, hi) = SAWTOOTHNESS_RANGE;
        chart
            .draw_series(
                mine.iter()
                    .filter(|p| p.class == MotionClass::Helmholtz)
                    .map(|p| {
                        let t = p.sawtoothness.map(|s| (s - lo) / (hi - lo)).unwrap_or(0.5);
                        Circle::new((p.beta, p.force_n), 4, viridis_rgb(t).filled())
                    }),
            )
            .map_err(err)?;
        Ok(())
    }
}
