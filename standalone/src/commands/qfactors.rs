//! `rosin qfactors`: Q-factors of the first string modes with a rigid body, with the body,
//! and finger-stopped (docs/physics.md §1.4, §1.5; seed 000 Fig. 22).
//!
//! Valette's law gives the rigid-end Q; the body adds η_body,n = 2 Z_0 Re Y(nω_0)/(πn);
//! finger-stopping triples η_F (Saw). See [`rosin::playability::mode_q`].

use crate::io::input::{self, BodyArgs, ensure_option};
use crate::io::output::PendingFile;
use crate::plot::{self, Axis, Chart, LegendAt, Marker, Series};
use crate::plot::{BLACK, RGBColor};
use anyhow::Result;
use clap::Args;
use rosin::body::admittance;
use rosin::playability::{ModeQ, mode_q_table};
use std::path::PathBuf;

/// The CSV header without `--finger-stopped`.
pub const HEADER: &str = "n,freq_hz,q_rigid,q_with_body,q_body";
/// The extra columns of `--finger-stopped`.
pub const FINGER_COLUMNS: &str = "q_finger_stopped_rigid,q_finger_stopped_with_body";

/// Most modes a table may have.
pub const MAX_MODES: usize = 1000;

/// Arguments of `rosin qfactors`.
#[derive(Debug, Clone, Args)]
pub struct QfactorsArgs {
    /// String set: cello or violin.
    #[arg(long, value_name = "SET", default_value = "cello")]
    pub strings: String,
    /// The string, by name (D) or open note (D3).
    #[arg(long, value_name = "NAME", default_value = "D")]
    pub string: String,
    #[command(flatten)]
    pub body: BodyArgs,
    /// Also the finger-stopped string (η_F × 3): two more columns and the stars of Fig. 22.
    #[arg(long)]
    pub finger_stopped: bool,
    /// Stop the string to sound this note, Hz (default: open).
    #[arg(long, value_name = "HZ")]
    pub stop_at: Option<f64>,
    /// Number of modes n = 1…N.
    #[arg(long, value_name = "N", default_value_t = 15)]
    pub num_modes: usize,
    /// Output CSV: n,freq_hz,q_rigid,q_with_body,q_body [+ finger-stopped columns].
    #[arg(long, value_name = "OUT.csv")]
    pub csv: PathBuf,
    /// Also plot Q against frequency (log axes, markers, as seed 000 Fig. 22): PNG, SVG
    /// or PDF by the extension.
    #[arg(long, visible_alias = "png", value_name = "OUT.png|OUT.svg|OUT.pdf")]
    pub plot: Option<PathBuf>,
}

/// A checked table: the modes and a description for the title.
pub struct Table {
    /// One row per mode.
    pub modes: Vec<ModeQ>,
    /// What was computed, for the subtitle.
    pub what: String,
}

/// Compute the table for checked arguments.
pub fn table(args: &QfactorsArgs) -> Result<Table> {
    let set = input::resolve_set(&args.strings)?;
    let string = input::resolve_string(set, &args.string, "--string")?;
    let body = args.body.resolve()?;
    ensure_option(
        args.num_modes >= 1 && args.num_modes <= MAX_MODES,
        "--num-modes",
        || format!("must be 1 to {MAX_MODES}, got {}", args.num_modes),
    )?;
    let f_play = input::check_stop_at(string, args.stop_at)?;
    let length = string.stopped_length_m(f_play);
    let modes = mode_q_table(string, length, args.num_modes, |f| {
        admittance(&body.modes, f)
    });
    for m in &modes {
        // Q_body alone is ∞ exactly when the body takes no energy (η_body = 0, rigid).
        let q_body = if m.eta_body == 0.0 {
            0.0
        } else {
            m.q_body_only()
        };
        input::ensure_finite(
            || format!("mode n = {}", m.n),
            &[
                ("freq_hz", m.freq_hz),
                ("q_rigid", m.q_rigid),
                ("q_with_body", m.q_with_body),
                ("q_body", q_body),
                ("q_finger_stopped_rigid", m.q_finger_stopped_rigid),
                ("q_finger_stopped_with_body", m.q_finger_stopped_with_body),
            ],
        )?;
    }
    let what = format!(
        "string {} sounding {:.2} Hz (Z0 = {:.3} kg/s, L = {:.4} m), body `{}`",
        string.name,
        f_play,
        string.z0_kg_s(),
        length,
        body.name
    );
    Ok(Table { modes, what })
}

/// Run `rosin qfactors`.
pub fn run(args: &QfactorsArgs) -> Result<()> {
    crate::io::output::check_csv_plot(
        &[("--body-file", args.body.body_file.as_deref())],
        &args.csv,
        args.plot.as_deref(),
    )?;
    let t = table(args)?;
    let csv = write_csv(&args.csv, &t.modes, args.finger_stopped)?;
    let png = match &args.plot {
        Some(path) => Some(plot::write(path, &chart(&t, args.finger_stopped))?),
        None => None,
    };
    let (pending, writer) = csv;
    pending.commit(writer)?;
    if let Some(p) = png {
        p.commit_path()?;
    }
    let m1 = &t.modes[0];
    println!(
        "{} modes to {}: mode 1 at {:.2} Hz has Q {:.0} rigid, {:.0} with the body",
        t.modes.len(),
        args.csv.display(),
        m1.freq_hz,
        m1.q_rigid,
        m1.q_with_body
    );
    Ok(())
}

/// Write the CSV to a temporary beside `path`.
pub fn write_csv(
    path: &std::path::Path,
    modes: &[ModeQ],
    finger_stopped: bool,
) -> Result<(PendingFile, std::io::BufWriter<std::fs::File>)> {
    let header = if finger_stopped {
        format!("{HEADER},{FINGER_COLUMNS}")
    } else {
        HEADER.to_owned()
    };
    crate::io::output::plain_csv(
        path,
        &header,
        modes.iter().map(|m| {
            let mut f = vec![m.n.to_string()];
            f.extend([m.freq_hz, m.q_rigid, m.q_with_body, m.q_body_only()].map(|x| x.to_string()));
            if finger_stopped {
                f.extend(
                    [m.q_finger_stopped_rigid, m.q_finger_stopped_with_body].map(|x| x.to_string()),
                );
            }
            f
        }),
    )
}

/// Seed 000 Fig. 22: blue squares rigid, red squares with the body, black stars
/// finger-stopped (with the body).
pub fn chart(t: &Table, finger_stopped: bool) -> Chart {
    // Room below the points for the legend (lower left, where seed Fig. 22 has none).
    let q_min = t
        .modes
        .iter()
        .map(|m| m.q_finger_stopped_with_body.min(m.q_with_body))
        .fold(f64::INFINITY, f64::min);
    let q_max = t.modes.iter().map(|m| m.q_rigid).fold(0.0, f64::max);
    let f_min = t.modes[0].freq_hz;
    let f_max = t.modes[t.modes.len() - 1].freq_hz;
    let mut chart = Chart::new(
        "Q-factors of the string modes",
        Axis::log("mode frequency (Hz)").range(f_min / 1.25, f_max * 1.25),
        Axis::log("Q").range(q_min / 3.0, q_max * 1.5),
    );
    chart.subtitle = Some(t.what.clone());
    let pts = |f: fn(&ModeQ) -> f64| t.modes.iter().map(|m| (m.freq_hz, f(m))).collect();
    chart.series.push(Series::markers(
        "rigid body (Valette)",
        pts(|m| m.q_rigid),
        RGBColor(30, 80, 220),
        Marker::Square,
    ));
    chart.series.push(Series::markers(
        "with the body",
        pts(|m| m.q_with_body),
        RGBColor(220, 30, 30),
        Marker::Square,
    ));
    if finger_stopped {
        chart.series.push(Series::markers(
            "finger-stopped, with the body",
            pts(|m| m.q_finger_stopped_with_body),
            BLACK,
            Marker::Star,
        ));
    }
    chart.legend = LegendAt::LowerLeft;
    chart
}
