//! `rosin admittance`: the bridge admittance of a body (docs/physics.md §2.1, `[S1]` Eq. 12) or,
//! with `--bow-point`, the admittance a bow feels on a string over that bridge, without
//! and with torsion (`[S1]` Eqs. 9, 10, 16; seed Figs. 9, 11a).
//!
//! All in e^{+iωt}, s/kg, so a passive bridge has Re Y ≥ 0 (§0.2, §7.3).

use crate::io::input::{self, BodyArgs, Grid, check_beta};
use crate::io::output::PendingFile;
use crate::plot::{self, Axis, Chart, Line, Series};
use crate::plot::{BLACK, RGBColor};
use anyhow::Result;
use clap::Args;
use nalgebra::Complex;
use rosin::body::{Mode, admittance};
use rosin::playability::BowPoint;
use std::path::PathBuf;

/// The CSV header of the bridge admittance.
pub const HEADER: &str = "freq_hz,re_y,im_y,abs_y";
/// The extra columns of `--bow-point`: Y_T (Eq. 10) and Y_T + Y_R (Eqs. 10 + 16).
pub const BOW_POINT_COLUMNS: &str = "re_yt,im_yt,abs_yt,re_ytr,im_ytr,abs_ytr";

/// Arguments of `rosin admittance`.
#[derive(Debug, Clone, Args)]
pub struct AdmittanceArgs {
    #[command(flatten)]
    pub body: BodyArgs,
    /// Lowest frequency, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    pub from: f64,
    /// Highest frequency, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 2000.0)]
    pub to: f64,
    /// Frequency step, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 0.5)]
    pub step: f64,
    /// Also the bowing-point admittance of --string at --beta, without torsion (Y_T,
    /// Eq. 10) and with it (Y_T + Y_R, Eq. 16, with the string's torsional Q_R).
    #[arg(long)]
    pub bow_point: bool,
    /// String set (with --bow-point).
    #[arg(
        long,
        value_name = "SET",
        default_value = "cello",
        requires = "bow_point"
    )]
    pub strings: String,
    /// The bowed string, by name or open note (with --bow-point).
    #[arg(long, value_name = "NAME", default_value = "D", requires = "bow_point")]
    pub string: String,
    /// Bow position β (with --bow-point).
    #[arg(long, default_value_t = 0.1, requires = "bow_point")]
    pub beta: f64,
    /// Stop the string to sound this note, Hz (with --bow-point; default: open).
    #[arg(long, value_name = "HZ", requires = "bow_point")]
    pub stop_at: Option<f64>,
    /// Output CSV: freq_hz,re_y,im_y,abs_y [+ re_yt,im_yt,abs_yt,re_ytr,im_ytr,abs_ytr].
    #[arg(long, value_name = "OUT.csv")]
    pub csv: PathBuf,
    /// Also plot |Y| on a log axis against frequency: PNG, SVG or PDF by the extension.
    #[arg(long, visible_alias = "png", value_name = "OUT.png|OUT.svg|OUT.pdf")]
    pub plot: Option<PathBuf>,
}

/// One row: the bridge admittance and, with a bow point, Y_T and Y_T + Y_R (s/kg).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// Bridge admittance Y.
    pub y: Complex<f64>,
    /// (Y_T, Y_T + Y_R) at the bow point.
    pub bow: Option<(Complex<f64>, Complex<f64>)>,
}

/// A string bowed at one point, with the Q_R of its torsional waves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bow {
    /// Geometry and impedances.
    pub point: BowPoint,
    /// Torsional Q-factor Q_R (frequency independent, §1.2).
    pub torsion_q: f64,
}

impl Bow {
    /// Y_R of `[S1]` Eq. 16 (sign corrected, §7.3) with the torsional loss of §1.2, s/kg:
    /// the lossless [`rosin::playability::torsional_bow_admittance`] with k_R made
    /// complex, k_R = (ω/c_R)(1 − i/(2Q_R)) (a wave e^{i(ωt − k_R x)} that decays with x).
    /// Without the loss every torsional resonance is a pole that a frequency grid may hit
    /// exactly (at 5 f_0 for C2).
    pub fn torsional(&self, freq_hz: f64) -> Complex<f64> {
        let p = &self.point;
        let kl = 2.0 * std::f64::consts::PI * freq_hz * p.length_m / p.torsion_speed_mps;
        let kl = Complex::new(kl, -kl / (2.0 * self.torsion_q));
        let (a, b) = (kl * p.beta, kl * (1.0 - p.beta));
        Complex::new(0.0, 1.0) * a.sin() * b.sin() / ((a + b).sin() * p.torsion_impedance_kg_s)
    }

    /// (Y_T, Y_T + Y_R) at `freq_hz` over a bridge of admittance `y`, s/kg.
    pub fn admittances(&self, freq_hz: f64, y: Complex<f64>) -> (Complex<f64>, Complex<f64>) {
        let yt = self.point.transverse(freq_hz, y);
        (yt, yt + self.torsional(freq_hz))
    }
}

/// The bow point named by the arguments, with a description for the title.
fn bow_point(args: &AdmittanceArgs) -> Result<Option<(Bow, String)>> {
    if !args.bow_point {
        return Ok(None);
    }
    let set = input::resolve_set(&args.strings)?;
    let string = input::resolve_string(set, &args.string, "--string")?;
    check_beta(args.beta, "--beta")?;
    let f_play = input::check_stop_at(string, args.stop_at)?;
    let bp = Bow {
        point: BowPoint::new(string, string.stopped_length_m(f_play), args.beta),
        torsion_q: string.torsion_q,
    };
    let what = format!(
        "string {} sounding {:.2} Hz (Z0 = {:.3} kg/s), β = {:.4}",
        string.name,
        f_play,
        string.z0_kg_s(),
        args.beta
    );
    Ok(Some((bp, what)))
}

/// The rows of a sweep.
pub fn compute(modes: &[Mode], grid: &Grid, bow: Option<&Bow>) -> Vec<Row> {
    grid.iter()
        .map(|f| {
            let y = admittance(modes, f);
            Row {
                freq_hz: f,
                y,
                bow: bow.map(|b| b.admittances(f, y)),
            }
        })
        .collect()
}

/// An error (exit 2) at the first row with a non-finite value.
pub fn check_finite(rows: &[Row]) -> Result<()> {
    for r in rows {
        let mut v = vec![("re_y", r.y.re), ("im_y", r.y.im), ("abs_y", r.y.norm())];
        if let Some((yt, ytr)) = r.bow {
            v.extend([
                ("re_yt", yt.re),
                ("im_yt", yt.im),
                ("abs_yt", yt.norm()),
                ("re_ytr", ytr.re),
                ("im_ytr", ytr.im),
                ("abs_ytr", ytr.norm()),
            ]);
        }
        input::ensure_finite(|| format!("freq_hz = {}", r.freq_hz), &v)?;
    }
    Ok(())
}

/// Run `rosin admittance`.
pub fn run(args: &AdmittanceArgs) -> Result<()> {
    crate::io::output::check_csv_plot(
        &[("--body-file", args.body.body_file.as_deref())],
        &args.csv,
        args.plot.as_deref(),
    )?;
    let body = args.body.resolve()?;
    let grid = Grid::new(args.from, args.to, args.step)?;
    let bow = bow_point(args)?;
    let rows = compute(&body.modes, &grid, bow.as_ref().map(|(b, _)| b));
    check_finite(&rows)?;

    let csv = write_csv(&args.csv, &rows)?;
    let png = match &args.plot {
        Some(path) => {
            let chart = match &bow {
                None => chart_bridge(&body.name, &rows),
                Some((_, what)) => chart_bow_point(&body.name, what, &rows, 1.0, "frequency (Hz)"),
            };
            Some(plot::write(path, &chart)?)
        }
        None => None,
    };
    let (pending, writer) = csv;
    pending.commit(writer)?;
    if let Some(p) = png {
        p.commit_path()?;
    }
    let peak = rows
        .iter()
        .max_by(|a, b| a.y.norm().total_cmp(&b.y.norm()))
        .expect("at least two rows");
    println!(
        "{} frequencies to {}: largest |Y| {:.4} s/kg at {} Hz",
        rows.len(),
        args.csv.display(),
        peak.y.norm(),
        peak.freq_hz
    );
    Ok(())
}

/// Write the CSV to a temporary beside `path`.
pub fn write_csv(
    path: &std::path::Path,
    rows: &[Row],
) -> Result<(PendingFile, std::io::BufWriter<std::fs::File>)> {
    let with_bow = rows.first().is_some_and(|r| r.bow.is_some());
    let header = if with_bow {
        format!("{HEADER},{BOW_POINT_COLUMNS}")
    } else {
        HEADER.to_owned()
    };
    crate::io::output::plain_csv(
        path,
        &header,
        rows.iter().map(|r| {
            let mut f = vec![r.freq_hz, r.y.re, r.y.im, r.y.norm()];
            if let Some((yt, ytr)) = r.bow {
                f.extend([yt.re, yt.im, yt.norm(), ytr.re, ytr.im, ytr.norm()]);
            }
            f.into_iter().map(|x| x.to_string())
        }),
    )
}

/// Red of the seed's thin curves.
const RED: RGBColor = RGBColor(220, 30, 30);

/// |Y| of the bridge on a log axis (seed Fig. 3b's dashed curve).
pub fn chart_bridge(body_name: &str, rows: &[Row]) -> Chart {
    let mut chart = Chart::new(
        format!("Bridge admittance, body `{body_name}`"),
        Axis::linear("frequency (Hz)").range(rows[0].freq_hz, rows[rows.len() - 1].freq_hz),
        Axis::log("|Y| (s/kg)"),
    );
    chart.subtitle = Some("modal sum, docs/physics.md §2.1 ([S1] Eq. 12), e^{+iωt}".into());
    chart.series.push(Series::line(
        "|Y|",
        rows.iter().map(|r| (r.freq_hz, r.y.norm())).collect(),
        BLACK,
    ));
    chart.series.push(
        Series::line(
            "Re Y",
            rows.iter().map(|r| (r.freq_hz, r.y.re)).collect(),
            RED,
        )
        .pattern(Line::Dashed)
        .width(1),
    );
    chart
}

/// |Y_T| (thick black) and |Y_T + Y_R| (thin red) at the bow (seed Fig. 9), against
/// frequency divided by `x_scale_hz` (1 for Hz, f_0 for the normalised axis).
pub fn chart_bow_point(
    body_name: &str,
    what: &str,
    rows: &[Row],
    x_scale_hz: f64,
    x_label: &str,
) -> Chart {
    let x0 = rows[0].freq_hz / x_scale_hz;
    let x1 = rows[rows.len() - 1].freq_hz / x_scale_hz;
    let mut chart = Chart::new(
        "Bowing-point admittance, with and without torsion",
        Axis::linear(x_label).range(x0, x1),
        Axis::log("|Y| at the bow (s/kg)"),
    );
    chart.subtitle = Some(format!("{what}, body `{body_name}`"));
    let pick = |sel: fn(&(Complex<f64>, Complex<f64>)) -> f64| -> Vec<(f64, f64)> {
        rows.iter()
            .filter_map(|r| r.bow.as_ref().map(|b| (r.freq_hz / x_scale_hz, sel(b))))
            .collect()
    };
    chart.series.push(
        Series::line(
            "transverse only, |Y_T| (Eq. 10)",
            pick(|b| b.0.norm()),
            BLACK,
        )
        .width(4),
    );
    chart.series.push(
        Series::line(
            "with torsion, |Y_T + Y_R| (Eq. 16, Q_R)",
            pick(|b| b.1.norm()),
            RED,
        )
        .width(1),
    );
    chart
}
