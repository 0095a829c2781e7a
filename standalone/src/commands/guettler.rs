//! `rosin guettler`: a Guettler diagram (bow acceleration × bow force at fixed β, each cell
//! a transient from rest, docs/physics.md §5.5, §6.3) to CSV and PNG; parallel, resumable and
//! shardable (see [`crate::io::study`]).

use crate::io::study::{
    AxisLabels, Column, InstrumentArgs, Record, RunArgs, Study, StudySpec, columns, key_value,
    require, usage, usage_bail, usage_in,
};
use anyhow::Result;
use clap::Args;
use rosin::study::guettler::{
    DEFAULT_DURATION_S, DEFAULT_SETTLE_PERIODS, Gesture, GuettlerCell, GuettlerConfig,
    GuettlerOutcome, GuettlerStudy,
};
use rosin::study::sweep::{RangeSpec, check_cells};
use rosin::util::shown;
use std::path::PathBuf;

/// Arguments of `rosin guettler`.
#[derive(Debug, Clone, Args)]
pub struct GuettlerArgs {
    #[command(flatten)]
    pub instrument: InstrumentArgs,
    /// Bow position β (bridge distance / string length).
    #[arg(long, default_value_t = 0.0899)]
    pub beta: f64,
    /// Played note, Hz (default: the open string).
    #[arg(long)]
    pub pitch_hz: Option<f64>,
    /// Bow accelerations FROM:TO:COUNT, m/s² (bow speeds, m/s, for `--gesture force-onset`).
    #[arg(long, default_value = "0.1:3.0:50")]
    pub accel: String,
    /// Bow forces FROM:TO:COUNT, N.
    #[arg(long, default_value = "0.1:3.0:50")]
    pub force: String,
    /// Record length per cell, s.
    #[arg(long, default_value_t = DEFAULT_DURATION_S)]
    pub duration: f64,
    /// Gesture: guettler (v = a t), modified (v = v0 (1 − e^(−t a/v0))) or force-onset
    /// (constant v, F = F0 (1 − e^(−t/tf))).
    #[arg(long, default_value = "guettler")]
    pub gesture: String,
    /// Final bow speed v0 of `--gesture modified`, m/s.
    #[arg(long, default_value_t = 0.2)]
    pub final_speed_mps: f64,
    /// Force rise time tf of `--gesture force-onset`, s.
    #[arg(long, default_value_t = 0.02)]
    pub rise_time_s: f64,
    /// Stop a cell after this many consecutive Helmholtz periods (0: run the whole record).
    #[arg(long, default_value_t = DEFAULT_SETTLE_PERIODS)]
    pub settle_periods: usize,
    #[command(flatten)]
    pub run: RunArgs,
    /// Draw this other Guettler CSV beside the result in the plot (the seed's left/right
    /// layout).
    #[arg(long, value_name = "OTHER.csv")]
    pub compare: Option<PathBuf>,
}

/// The CSV columns after the cell's x and force.
const RESULT_COLUMNS: &str = "class,transient_periods";

/// Flags (no value) among the parameter keys.
pub const FLAGS: &[&str] = &["finger-stopped", "torsion"];

/// A checked study: the core study, its cells, the file spec and the labels of the x and
/// force axes.
pub struct Prepared {
    pub study: GuettlerStudy,
    pub cells: Vec<GuettlerCell>,
    pub spec: StudySpec,
    labels: [AxisLabels; 2],
}

impl GuettlerArgs {
    fn gesture(&self) -> Result<Gesture> {
        Ok(match self.gesture.to_ascii_lowercase().as_str() {
            "guettler" => Gesture::Guettler,
            "modified" => Gesture::ModifiedGuettler {
                final_speed_mps: self.final_speed_mps,
            },
            "force-onset" => Gesture::ForceOnset {
                rise_time_s: self.rise_time_s,
            },
            other => {
                usage_bail!(
                    "--gesture `{}`: unknown; valid: guettler, modified, force-onset",
                    shown::text(other)
                )
            }
        })
    }

    /// The `--accel` and `--force` axes, checked.
    fn axes(&self) -> Result<(Vec<f64>, Vec<f64>)> {
        let xs = RangeSpec::parse(&self.accel)
            .and_then(|r| r.linear())
            .map_err(|e| usage_in("--accel", e))?;
        let fs = RangeSpec::parse(&self.force)
            .and_then(|r| r.linear())
            .map_err(|e| usage_in("--force", e))?;
        check_cells(&[xs.len(), fs.len()], "--accel × --force").map_err(usage)?;
        require(
            xs.iter().all(|&x| x > 0.0 && x.is_finite()),
            "--accel: values must be > 0",
        )?;
        require(
            fs.iter().all(|&f| f >= 0.0 && f.is_finite()),
            "--force: values must be >= 0",
        )?;
        Ok((xs, fs))
    }

    /// Check everything and build the study (no simulation yet).
    pub fn prepare(&self) -> Result<Prepared> {
        let instrument = self.instrument.instrument(self.beta, self.pitch_hz)?;
        let gesture = self.gesture()?;
        let (xs, fs) = self.axes()?;
        require(
            self.duration > 0.0 && self.duration <= 10.0,
            "--duration: must be in (0, 10] s",
        )?;
        require(
            self.final_speed_mps > 0.0 && self.final_speed_mps <= 5.0,
            "--final-speed-mps: must be in (0, 5] m/s",
        )?;
        require(
            self.rise_time_s > 0.0 && self.rise_time_s <= 10.0,
            "--rise-time-s: must be in (0, 10] s",
        )?;
        let pitch_hz = self.pitch_hz.unwrap_or(instrument.string.open_freq_hz);
        let config = GuettlerConfig {
            instrument,
            pitch_hz,
            beta: self.beta,
            duration_s: self.duration,
            gesture,
            settle_periods: self.settle_periods,
        };
        let study = GuettlerStudy::new(config).map_err(usage)?;
        let cells = GuettlerStudy::grid(&xs, &fs);
        let labels = [AxisLabels::new(&xs), AxisLabels::new(&fs)];
        let params = self.params(&study, gesture, pitch_hz);
        let spec = StudySpec::new(
            "guettler",
            params,
            &format!("{},force_n,{RESULT_COLUMNS}", gesture.x_column()),
            columns(2, &[Column::Class, Column::OptionalNumber]),
            2,
            cells.iter().map(|c| cell_key(&labels, c)).collect(),
        );
        Ok(Prepared {
            study,
            cells,
            spec,
            labels,
        })
    }

    /// The study's parameters (the metadata).
    fn params(
        &self,
        study: &GuettlerStudy,
        gesture: Gesture,
        pitch_hz: f64,
    ) -> Vec<(String, String)> {
        let mut params = self.instrument.params(&study.config().instrument);
        params.extend([
            ("beta".to_owned(), key_value(self.beta)),
            ("pitch-hz".to_owned(), key_value(pitch_hz)),
            ("accel".to_owned(), self.accel.clone()),
            ("force".to_owned(), self.force.clone()),
            ("duration".to_owned(), key_value(self.duration)),
            ("gesture".to_owned(), self.gesture.to_ascii_lowercase()),
        ]);
        match gesture {
            Gesture::ModifiedGuettler { .. } => {
                params.push(("final-speed-mps".into(), key_value(self.final_speed_mps)))
            }
            Gesture::ForceOnset { .. } => {
                params.push(("rise-time-s".into(), key_value(self.rise_time_s)))
            }
            Gesture::Guettler => {}
        }
        params.push(("settle-periods".into(), self.settle_periods.to_string()));
        params
    }
}

/// The key columns of a cell (x and force with the precision of their axes).
fn cell_key(labels: &[AxisLabels; 2], c: &GuettlerCell) -> String {
    format!("{},{}", labels[0].get(c.x), labels[1].get(c.force_n))
}

/// One CSV row: x, force, class, and the transient length (empty without Helmholtz
/// motion).
fn row(labels: &[AxisLabels; 2], c: &GuettlerCell, o: &GuettlerOutcome) -> Record {
    let t = o
        .transient_periods
        .map(|t| format!("{t:.3}"))
        .unwrap_or_default();
    vec![
        labels[0].get(c.x),
        labels[1].get(c.force_n),
        o.class.name().to_owned(),
        t,
    ]
}

/// Run `rosin guettler`.
pub fn run(args: &GuettlerArgs) -> Result<()> {
    crate::io::output::check_csv_plot(
        &[("--compare", args.compare.as_deref())],
        &args.run.csv,
        args.run.plot.as_deref(),
    )?;
    let prepared = args.prepare()?;
    if let Some(other) = &args.compare {
        require(
            other.exists(),
            format!("--compare `{}`: no such file", other.display()),
        )?;
        // Checked whole (every row) before any cell is computed.
        if let (crate::commands::merge::LoadedStudy::Guettler(_), _) =
            crate::commands::merge::load(other)?
        {
        } else {
            usage_bail!("--compare `{}`: not a Guettler study", other.display());
        }
    }
    crate::io::study::run(&prepared, &args.run)?;
    if let Some(plot) = &args.run.plot {
        let this = crate::plot::sweep::GuettlerMap::from_csv(&args.run.csv)?;
        let other = match &args.compare {
            Some(p) => Some(crate::plot::sweep::GuettlerMap::from_csv(p)?),
            None => None,
        };
        crate::plot::sweep::draw_guettler(plot, &this, other.as_ref())?;
        println!("plot in `{}`", plot.display());
    }
    Ok(())
}

impl Study for Prepared {
    type Cell = GuettlerCell;
    type Outcome = GuettlerOutcome;
    fn spec(&self) -> &StudySpec {
        &self.spec
    }
    fn cells(&self) -> &[GuettlerCell] {
        &self.cells
    }
    fn run_cell(&self, cell: &GuettlerCell) -> GuettlerOutcome {
        self.study.run_cell(cell)
    }
    fn key(&self, cell: &GuettlerCell) -> String {
        cell_key(&self.labels, cell)
    }
    fn row(&self, cell: &GuettlerCell, outcome: &GuettlerOutcome) -> Record {
        row(&self.labels, cell, outcome)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::study::compute;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct Cli {
        #[command(flatten)]
        args: GuettlerArgs,
    }

    fn args(extra: &[&str], csv: &std::path::Path) -> GuettlerArgs {
        let mut argv = vec![
            "rosin",
            "--friction",
            "friction-curve",
            "--accel",
            "0.5:3:4",
            "--force",
            "0.3:2.5:3",
            "--duration",
            "0.06",
        ];
        argv.extend_from_slice(extra);
        let csv = format!("--csv={}", csv.display());
        argv.push(&csv);
        Cli::try_parse_from(argv).unwrap().args
    }

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("rosin-guettler-test-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join(name);
        let _ = std::fs::remove_file(&p);
        p
    }

    /// Shards 0/3, 1/3, 2/3 merged equal the unsharded run byte for byte, and a run
    /// resumed from a truncated CSV (half a row cut off) equals it too.
    #[test]
    fn shard_merge_and_resume_are_bit_identical() {
        let full = tmp("full.csv");
        let a = args(&[], &full);
        let p = a.prepare().unwrap();
        compute(&p, rosin::study::sweep::Shard::ALL, 2, &full).unwrap();
        let reference = std::fs::read(&full).unwrap();
        assert_eq!(String::from_utf8_lossy(&reference).lines().count(), 1 + 12);
        let shards: Vec<PathBuf> = (0..3)
            .map(|k| {
                let s = tmp(&format!("s{k}.csv"));
                compute(&p, rosin::study::sweep::Shard { index: k, count: 3 }, 1, &s).unwrap();
                s
            })
            .collect();
        let merged = tmp("merged.csv");
        crate::commands::merge::run(&crate::commands::merge::MergeArgs {
            shards,
            csv: merged.clone(),
            plot: None,
        })
        .unwrap();
        assert_eq!(std::fs::read(&merged).unwrap(), reference);
        // Truncate in the middle of a row, resume.
        let side = |p: &std::path::Path| crate::io::sidecar::sidecar_path(p);
        let sidecar = std::fs::read(side(&full)).unwrap();
        assert_eq!(std::fs::read(side(&merged)).unwrap(), sidecar);
        let cut = tmp("cut.csv");
        let len = reference.len() * 2 / 3;
        std::fs::write(&cut, &reference[..len]).unwrap();
        // Without its metadata the CSV is not resumed: a usage error naming it, untouched.
        let _ = std::fs::remove_file(side(&cut));
        let err = compute(&p, rosin::study::sweep::Shard::ALL, 2, &cut).unwrap_err();
        assert!(
            err.downcast_ref::<crate::io::study::UsageError>().is_some(),
            "{err}"
        );
        assert!(err.to_string().contains("cut.csv"), "{err}");
        assert_eq!(std::fs::read(&cut).unwrap(), &reference[..len]);
        std::fs::write(side(&cut), &sidecar).unwrap();
        compute(&p, rosin::study::sweep::Shard::ALL, 2, &cut).unwrap();
        assert_eq!(std::fs::read(&cut).unwrap(), reference);
        assert_eq!(std::fs::read(side(&cut)).unwrap(), sidecar);
        // Other parameters on an existing file: a usage error, file untouched.
        let b = args(&["--beta", "0.1"], &full).prepare().unwrap();
        let err = compute(&b, rosin::study::sweep::Shard::ALL, 1, &full).unwrap_err();
        assert!(
            err.downcast_ref::<crate::io::study::UsageError>().is_some(),
            "{err}"
        );
        assert_eq!(std::fs::read(&full).unwrap(), reference);
    }

    /// Bad values are usage errors; torsion at a rate too low for its β too (§5.4).
    #[test]
    fn bad_arguments() {
        let csv = tmp("bad.csv");
        for extra in [
            &["--torsion", "--beta", "0.02", "--rate", "96000"][..],
            &["--beta", "0.7"],
            &["--gesture", "wiggle"],
            &["--contact-law", "glue"],
        ] {
            let err = args(extra, &csv).prepare().err().expect("must fail");
            assert!(
                err.downcast_ref::<crate::io::study::UsageError>().is_some(),
                "{extra:?}: {err}"
            );
        }
        assert!(args(&["--torsion"], &csv).prepare().is_ok());
        // Without --rate the rate follows β: 96 kHz at the default β, 192 kHz at 0.02.
        for (beta, rate) in [("0.0899", 96_000.0), ("0.02", 192_000.0)] {
            let p = args(&["--torsion", "--beta", beta], &csv)
                .prepare()
                .unwrap();
            assert_eq!(
                p.study.config().instrument.sample_rate_hz,
                rate,
                "beta {beta}"
            );
        }
    }
}
