//! `rosin minforce`: minimum and maximum bow force against the played note (seed `[S1]`
//! Figs. 5 and 10b; docs/physics.md §7.1–7.3).
//!
//! The chosen string is stopped to sound each f_0 of the sweep (Z_0 kept, L = c/(2 f_0)),
//! so its own tuning is ignored. F_min comes from Woodhouse's Eq. 5 and Mansour's Eq. 11
//! ([`MinForceSolver`]), F_max from Schelleng's Eq. 4. `--sympathetic` puts open strings of
//! the set on the same bridge (Eq. 17), which changes the admittance both formulas see.

use crate::io::input::{self, BodyArgs, Grid, InputError, check_beta, ensure_option};
use crate::io::output::PendingFile;
use crate::plot::{self, Axis, Chart, LegendAt, Line, Series};
use crate::plot::{BLACK, RGBColor};
use anyhow::Result;
use clap::Args;
use rosin::body::Mode;
use rosin::playability::{
    Bowing, DeltaMu, MinForcePoint, MinForceSolver, SympatheticString, Torsion,
    admittance_with_sympathetic,
};
use rosin::util::shown;
use std::path::PathBuf;

/// The CSV header of `rosin minforce`.
pub const HEADER: &str = "f0_hz,fmin_eq5_n,fmin_eq11_n,fmax_n";

/// Arguments of `rosin minforce`.
#[derive(Debug, Clone, Args)]
pub struct MinforceArgs {
    /// String set: cello or violin.
    #[arg(long, value_name = "SET", default_value = "cello")]
    pub strings: String,
    /// The bowed string, by name (C) or open note (C2); it is stopped to sound each f0.
    #[arg(long, value_name = "NAME", default_value = "C")]
    pub string: String,
    #[command(flatten)]
    pub body: BodyArgs,
    /// Bow position β = distance from the bridge / playing length, in (0, 0.5).
    #[arg(long, default_value_t = 1.0 / 9.21)]
    pub beta: f64,
    /// Bow speed v_b, m/s.
    #[arg(long, value_name = "M/S", default_value_t = 0.05)]
    pub bow_speed: f64,
    /// Δμ = μ_s − μ_d.
    #[arg(long, default_value_t = 0.5)]
    pub dmu: f64,
    /// Lowest played note, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 60.0)]
    pub from: f64,
    /// Highest played note, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 200.0)]
    pub to: f64,
    /// Step of the sweep, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 0.01)]
    pub step: f64,
    /// Open strings of the set ringing on the same bridge (names or notes, e.g. G2,D3).
    #[arg(long, value_name = "STRING", value_delimiter = ',')]
    pub sympathetic: Vec<String>,
    /// Output CSV: f0_hz,fmin_eq5_n,fmin_eq11_n,fmax_n.
    #[arg(long, value_name = "OUT.csv")]
    pub csv: PathBuf,
    /// Also plot it (log force axis, as seed Fig. 5; Fig. 10b with --sympathetic): PNG,
    /// SVG or PDF by the extension.
    #[arg(long, visible_alias = "png", value_name = "OUT.png|OUT.svg|OUT.pdf")]
    pub plot: Option<PathBuf>,
}

/// A checked minimum-force sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// Body modes.
    pub modes: Vec<Mode>,
    /// Body name for the title.
    pub body_name: String,
    /// The bowed string's name and Z_0.
    pub string_name: &'static str,
    /// The bowing.
    pub bowing: Bowing,
    /// Open strings on the bridge.
    pub sympathetic: Vec<SympatheticString>,
    /// Their names, for the legend.
    pub sympathetic_names: Vec<String>,
    /// The played notes.
    pub grid: Grid,
}

impl Sweep {
    /// Check the arguments (before anything is written).
    pub fn from_args(args: &MinforceArgs) -> Result<Self> {
        let set = input::resolve_set(&args.strings)?;
        let string = input::resolve_string(set, &args.string, "--string")?;
        let body = args.body.resolve()?;
        check_beta(args.beta, "--beta")?;
        ensure_option(
            args.bow_speed.is_finite() && args.bow_speed > 0.0,
            "--bow-speed",
            || {
                format!(
                    "must be a positive speed in m/s, got {}",
                    shown::num(args.bow_speed)
                )
            },
        )?;
        ensure_option(args.dmu.is_finite() && args.dmu > 0.0, "--dmu", || {
            format!("Δμ must be positive, got {}", shown::num(args.dmu))
        })?;
        let grid = Grid::new(args.from, args.to, args.step)?;
        let mut sympathetic = Vec::new();
        let mut sympathetic_names = Vec::new();
        for name in &args.sympathetic {
            let s = input::resolve_string(set, name, "--sympathetic")?;
            if std::ptr::eq(s, string) {
                return Err(InputError::option(
                    "--sympathetic",
                    format!(
                        "`{}` is the bowed string; it cannot also ring open",
                        shown::text(name)
                    ),
                )
                .into());
            }
            sympathetic.push(SympatheticString::open(s));
            sympathetic_names.push(format!("{} ({:.2} Hz)", s.name, s.open_freq_hz));
        }
        Ok(Self {
            modes: body.modes,
            body_name: body.name,
            string_name: string.name,
            bowing: Bowing {
                bow_speed_mps: args.bow_speed,
                beta: args.beta,
                z0_kg_s: string.z0_kg_s(),
                delta_mu: DeltaMu::Constant(args.dmu),
                torsion: Torsion::Ignored,
            },
            sympathetic,
            sympathetic_names,
            grid,
        })
    }

    /// Evaluate every note; `with_sympathetic = false` ignores the open strings.
    pub fn run(&self, with_sympathetic: bool) -> Vec<MinForcePoint> {
        let mut solver = MinForceSolver::default();
        let strings: &[SympatheticString] = if with_sympathetic {
            &self.sympathetic
        } else {
            &[]
        };
        let y = |f: f64| admittance_with_sympathetic(&self.modes, strings, f);
        self.grid
            .iter()
            .map(|f0| solver.point(&self.bowing, f0, y))
            .collect()
    }
}

/// Run `rosin minforce`.
pub fn run(args: &MinforceArgs) -> Result<()> {
    crate::io::output::check_csv_plot(
        &[("--body-file", args.body.body_file.as_deref())],
        &args.csv,
        args.plot.as_deref(),
    )?;
    let sweep = Sweep::from_args(args)?;
    let points = sweep.run(true);
    for p in &points {
        input::ensure_finite(
            || format!("f0_hz = {}", p.f0_hz),
            &[
                ("fmin_eq5_n", p.min_force_eq5_n),
                ("fmin_eq11_n", p.min_force_eq11_n),
                ("fmax_n", p.max_force_n),
            ],
        )?;
    }
    let csv = write_csv(&args.csv, &points)?;
    let png = match &args.plot {
        Some(path) => {
            let chart = if sweep.sympathetic.is_empty() {
                chart_eq5_eq11(&sweep, &points)
            } else {
                chart_sympathetic(&sweep, &points, &sweep.run(false))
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
    let peak = |f: fn(&MinForcePoint) -> f64| {
        points
            .iter()
            .max_by(|a, b| f(a).total_cmp(&f(b)))
            .map(|p| (p.f0_hz, f(p)))
            .unwrap_or((f64::NAN, f64::NAN))
    };
    let (f5, v5) = peak(|p| p.min_force_eq5_n);
    let (f11, v11) = peak(|p| p.min_force_eq11_n);
    println!(
        "{} notes to {}: highest F_min (Eq. 11) {v11:.4} N at {f11} Hz, (Eq. 5) {v5:.4} N at {f5} Hz",
        points.len(),
        args.csv.display()
    );
    Ok(())
}

/// Write the CSV rows to a temporary beside `path`.
pub fn write_csv(
    path: &std::path::Path,
    points: &[MinForcePoint],
) -> Result<(PendingFile, std::io::BufWriter<std::fs::File>)> {
    crate::io::output::plain_csv(
        path,
        HEADER,
        points.iter().map(|p| {
            [
                p.f0_hz,
                p.min_force_eq5_n,
                p.min_force_eq11_n,
                p.max_force_n,
            ]
            .map(|x| x.to_string())
        }),
    )
}

/// Red of the seed's dashed curves.
pub const RED: RGBColor = RGBColor(220, 30, 30);
/// Blue of the seed's dash-dotted curves.
pub const BLUE: RGBColor = RGBColor(30, 80, 220);

fn subtitle(sweep: &Sweep) -> String {
    let b = &sweep.bowing;
    format!(
        "string {} (Z0 = {:.3} kg/s), body {}, β = {:.5}, v_b = {} m/s, Δμ = {}",
        sweep.string_name,
        b.z0_kg_s,
        sweep.body_name,
        b.beta,
        b.bow_speed_mps,
        b.dmu()
    )
}

/// Seed Fig. 5: Eq. 11 (black, solid) against Eq. 5 (red, dashed), semitone lines.
pub fn chart_eq5_eq11(sweep: &Sweep, points: &[MinForcePoint]) -> Chart {
    let (lo, hi) = (sweep.grid.at(0), sweep.grid.at(sweep.grid.num_points - 1));
    let mut chart = Chart::new(
        "Minimum bow force: Eq. 5 vs Eq. 11",
        Axis::linear("played note f0 (Hz)").range(lo, hi),
        Axis::log("bow force (N)"),
    );
    chart.subtitle = Some(subtitle(sweep));
    chart.vlines = plot::semitones_hz(lo, hi);
    chart.series.push(
        Series::line(
            "F_max, Eq. 4",
            points.iter().map(|p| (p.f0_hz, p.max_force_n)).collect(),
            BLUE,
        )
        .pattern(Line::Dotted),
    );
    chart.series.push(
        Series::line(
            "F_min, Eq. 5 (Woodhouse)",
            points
                .iter()
                .map(|p| (p.f0_hz, p.min_force_eq5_n))
                .collect(),
            RED,
        )
        .pattern(Line::Dashed),
    );
    chart.series.push(Series::line(
        "F_min, Eq. 11 (Mansour, with ζ)",
        points
            .iter()
            .map(|p| (p.f0_hz, p.min_force_eq11_n))
            .collect(),
        BLACK,
    ));
    chart.legend = LegendAt::UpperLeft;
    chart
}

/// Seed Fig. 10b: Eq. 11 with the open strings (black, solid) and without (red, dashed).
pub fn chart_sympathetic(
    sweep: &Sweep,
    with: &[MinForcePoint],
    without: &[MinForcePoint],
) -> Chart {
    let (lo, hi) = (sweep.grid.at(0), sweep.grid.at(sweep.grid.num_points - 1));
    let mut chart = Chart::new(
        format!(
            "Minimum bow force (Eq. 11) with open {}",
            sweep.sympathetic_names.join(", ")
        ),
        Axis::linear("played note f0 (Hz)").range(lo, hi),
        // The dips at the open strings' own modes go to F_min → 0; show three decades.
        Axis::log("minimum bow force (N)").range(0.01, 5.0),
    );
    chart.subtitle = Some(subtitle(sweep));
    chart.vlines = plot::semitones_hz(lo, hi);
    chart.series.push(
        Series::line(
            "without sympathetic strings",
            without
                .iter()
                .map(|p| (p.f0_hz, p.min_force_eq11_n))
                .collect(),
            RED,
        )
        .pattern(Line::Dashed),
    );
    chart.series.push(Series::line(
        format!("with open {}", sweep.sympathetic_names.join(", ")),
        with.iter().map(|p| (p.f0_hz, p.min_force_eq11_n)).collect(),
        BLACK,
    ));
    chart.legend = LegendAt::UpperLeft;
    chart
}
