//! The rows of a finished `rosin attacks` study read back: the summary it prints and its
//! two plots (the times against the note, and the loudness).

use super::{first_slip_target_ms, steady_target_ms};
use crate::io::study::Record;
use crate::plot::{Axis, Chart, LegendAt, Line, Marker, RGBColor, Series};
use anyhow::Result;
use rosin::study::attacks::{Transition, time_stats};
use std::path::Path;

/// The rows of a finished study, parsed back (what the summary and plots read).
pub struct Results {
    rows: Vec<ResultRow>,
}

/// One parsed row.
struct ResultRow {
    transition: String,
    velocity: f64,
    freq_hz: f64,
    first_slip_ms: Option<f64>,
    steady_ms: Option<f64>,
    class: String,
    loudness_lkfs: f64,
}

impl Results {
    /// The rows of an attacks CSV (checked already: [`crate::io::study::StudySpec::check_row`]).
    pub fn from_rows(rows: &[Record]) -> Result<Self> {
        let opt = |s: &str| s.parse::<f64>().ok();
        let rows = rows
            .iter()
            .map(|f| {
                anyhow::ensure!(f.len() == 14, "malformed attacks row `{}`", f.join(","));
                Ok(ResultRow {
                    transition: f[0].to_owned(),
                    velocity: f[2].parse()?,
                    freq_hz: f[6].parse()?,
                    first_slip_ms: opt(&f[7]),
                    steady_ms: opt(&f[8]),
                    class: f[9].to_owned(),
                    loudness_lkfs: f[10].parse()?,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self { rows })
    }

    /// Draw the times to `plot` and the loudness beside it (`NAME-loudness.EXT`, the same
    /// format), and say so.
    pub fn plot(&self, plot: &Path) -> Result<()> {
        let loudness = plot.with_file_name(format!(
            "{}-loudness.{}",
            plot.file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("attacks"),
            plot.extension().and_then(|s| s.to_str()).unwrap_or("png")
        ));
        let a = crate::plot::write(plot, &self.times_chart())?;
        let b = crate::plot::write(&loudness, &self.loudness_chart())?;
        a.commit_path()?;
        b.commit_path()?;
        println!("plots in `{}` and `{}`", plot.display(), loudness.display());
        Ok(())
    }

    /// Per transition: how many cases meet each target, and the distributions.
    pub fn summary(&self) -> Vec<String> {
        let mut out = Vec::new();
        for t in Transition::ALL {
            let rows: Vec<&ResultRow> = self
                .rows
                .iter()
                .filter(|r| r.transition == t.name())
                .collect();
            if rows.is_empty() {
                continue;
            }
            let n = rows.len();
            let period = |r: &ResultRow| 1000.0 / r.freq_hz;
            let first_ok = rows
                .iter()
                .filter(|r| {
                    r.first_slip_ms
                        .is_some_and(|x| x <= first_slip_target_ms(period(r)))
                })
                .count();
            let steady_ok = rows
                .iter()
                .filter(|r| {
                    r.steady_ms
                        .is_some_and(|x| x <= steady_target_ms(period(r)))
                })
                .count();
            let within_150 = rows
                .iter()
                .filter(|r| r.steady_ms.is_some_and(|x| x <= 150.0))
                .count();
            let helmholtz = rows.iter().filter(|r| r.class == "helmholtz").count();
            let stats = |v: Vec<Option<f64>>| match time_stats(&v) {
                Some((k, med, p90, max)) => {
                    format!(
                        "median {med:.1} ms, 90th percentile {p90:.1} ms, max {max:.1} ms ({k} of {n})"
                    )
                }
                None => "none".to_owned(),
            };
            out.push(format!(
                "{}: first slip within max(15 ms, 1.5 T) {first_ok}/{n}; steady Helmholtz within \
                 max(60 ms, 4 T) {steady_ok}/{n}, within 150 ms {within_150}/{n}; ends Helmholtz \
                 {helmholtz}/{n}",
                t.name()
            ));
            out.push(format!(
                "  first slip: {}",
                stats(rows.iter().map(|r| r.first_slip_ms).collect())
            ));
            out.push(format!(
                "  steady:     {}",
                stats(rows.iter().map(|r| r.steady_ms).collect())
            ));
        }
        out
    }

    /// The velocities played, in order.
    fn velocities(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.rows.iter().map(|r| r.velocity).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    }

    /// The times against the note (log–log, with the targets).
    fn times_chart(&self) -> Chart {
        let (flo, fhi) = self.rows.iter().fold((f64::INFINITY, 0f64), |(a, b), r| {
            (a.min(r.freq_hz), b.max(r.freq_hz))
        });
        let target = |f: fn(f64) -> f64| -> Vec<(f64, f64)> {
            (0..=48)
                .map(|k| {
                    let hz = flo * (fhi / flo).powf(f64::from(k) / 48.0);
                    (hz, f(1000.0 / hz))
                })
                .collect()
        };
        let mut times = Chart::new(
            "Attacks through the player: note on to first slip and to steady Helmholtz motion",
            Axis::log("note f₀ (Hz)"),
            Axis::log("time from note on (ms)").range(1.0, 1000.0),
        );
        times.legend = LegendAt::UpperRight;
        times.subtitle = Some(
            "circles: first slip, squares: steady (5 Helmholtz periods); missing: never reached"
                .to_owned(),
        );
        for (k, &v) in self.velocities().iter().enumerate() {
            let c = COLORS[k % COLORS.len()];
            let rows: Vec<&ResultRow> = self.rows.iter().filter(|r| r.velocity == v).collect();
            let pts = |get: fn(&ResultRow) -> Option<f64>| {
                rows.iter()
                    .filter_map(|r| get(r).map(|x| (r.freq_hz, x.max(1.0))))
                    .collect::<Vec<_>>()
            };
            times.series.push(Series::markers(
                format!("velocity {v}: first slip"),
                pts(|r| r.first_slip_ms),
                c,
                Marker::Circle,
            ));
            times.series.push(Series::markers(
                format!("velocity {v}: steady"),
                pts(|r| r.steady_ms),
                c,
                Marker::Square,
            ));
        }
        let black = RGBColor(0, 0, 0);
        times.series.extend([
            Series::line("target: first slip", target(first_slip_target_ms), black)
                .pattern(Line::Dotted),
            Series::line("target: steady", target(steady_target_ms), black).pattern(Line::Dashed),
            Series::line(
                "150 ms",
                vec![(flo, 150.0), (fhi, 150.0)],
                RGBColor(120, 120, 120),
            )
            .width(1),
        ]);
        times
    }

    /// The sustained loudness of the detached notes against the note.
    fn loudness_chart(&self) -> Chart {
        let mut loud = Chart::new(
            "Sustained loudness of each note (BS.1770, K-weighted)",
            Axis::log("note f₀ (Hz)"),
            Axis::linear("loudness (LKFS)"),
        );
        for (k, &v) in self.velocities().iter().enumerate() {
            let mut l: Vec<(f64, f64)> = self
                .rows
                .iter()
                .filter(|r| r.velocity == v && r.transition == Transition::Detached.name())
                .map(|r| (r.freq_hz, r.loudness_lkfs))
                .collect();
            if !l.is_empty() {
                l.sort_by(|a, b| a.0.total_cmp(&b.0));
                loud.series.push(Series {
                    marker: Marker::Circle,
                    ..Series::line(format!("velocity {v}"), l, COLORS[k % COLORS.len()])
                });
            }
        }
        loud
    }
}

/// The colours of the velocities.
const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
];
