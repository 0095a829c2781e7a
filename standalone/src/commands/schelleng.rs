//! `rosin schelleng`: a Schelleng diagram (log β × log bow force at constant bow speed,
//! each cell started from primed Helmholtz motion, docs/physics.md §5.5, §6.4), optionally over
//! a list of played notes, to CSV and PNG with the Eq. 4, 5 and 11 lines; parallel,
//! resumable and shardable (see [`crate::io::study`]).

use crate::io::study::{
    AxisLabels, Column, InstrumentArgs, Record, RunArgs, Study, StudySpec, columns, key_value,
    require, usage, usage_in,
};
use anyhow::Result;
use clap::Args;
use rosin::study::schelleng::{
    DEFAULT_ANALYSE_PERIODS, DEFAULT_BOW_SPEED_MPS, DEFAULT_DISCARD_PERIODS, DEFAULT_PRIME_PERIODS,
    SchellengCell, SchellengConfig, SchellengOutcome, SchellengStudy,
};
use rosin::study::sweep::{RangeSpec, check_cells, parse_notes};

/// Arguments of `rosin schelleng`.
#[derive(Debug, Clone, Args)]
pub struct SchellengArgs {
    #[command(flatten)]
    pub instrument: InstrumentArgs,
    /// Constant bow speed, m/s.
    #[arg(long, default_value_t = DEFAULT_BOW_SPEED_MPS)]
    pub bow_speed: f64,
    /// Bow positions FROM:TO:COUNT, log-spaced.
    #[arg(long, default_value = "0.016:0.19:20")]
    pub beta: String,
    /// Bow forces FROM:TO:COUNT, N, log-spaced.
    #[arg(long, default_value = "0.05:11:30")]
    pub force: String,
    /// Played notes START_HZ:STEP:COUNT, STEP in Hz or cents (`20c`); default: the open string.
    #[arg(long)]
    pub notes: Option<String>,
    /// Periods of prescribed Helmholtz motion before friction takes over.
    #[arg(long, default_value_t = DEFAULT_PRIME_PERIODS)]
    pub prime_periods: usize,
    /// Periods discarded after priming.
    #[arg(long, default_value_t = DEFAULT_DISCARD_PERIODS)]
    pub discard_periods: usize,
    /// Periods analysed at the end (at least 10).
    #[arg(long, default_value_t = DEFAULT_ANALYSE_PERIODS)]
    pub analyse_periods: usize,
    #[command(flatten)]
    pub run: RunArgs,
}

/// Most periods of each phase of a cell (10 000 periods of C2 are 2.5 minutes of sound).
pub const MAX_PERIODS: usize = 10_000;

/// Flags (no value) among the parameter keys.
pub const FLAGS: &[&str] = &["finger-stopped", "torsion"];

/// A checked study, with the labels of the note, β and force axes.
pub struct Prepared {
    pub study: SchellengStudy,
    pub cells: Vec<SchellengCell>,
    pub spec: StudySpec,
    labels: [AxisLabels; 3],
}

impl SchellengArgs {
    /// Check everything and build the study (no simulation yet).
    pub fn prepare(&self) -> Result<Prepared> {
        let betas = RangeSpec::parse(&self.beta)
            .and_then(|r| r.log())
            .map_err(|e| usage_in("--beta", e))?;
        let forces = RangeSpec::parse(&self.force)
            .and_then(|r| r.log())
            .map_err(|e| usage_in("--force", e))?;
        let given_notes = match &self.notes {
            Some(n) => Some(parse_notes(n).map_err(|e| usage_in("--notes", e))?),
            None => None,
        };
        check_cells(
            &[
                given_notes.as_ref().map_or(1, Vec::len),
                betas.len(),
                forces.len(),
            ],
            "--notes × --beta × --force",
        )
        .map_err(usage)?;
        let lowest_beta = betas.iter().copied().fold(f64::INFINITY, f64::min);
        let highest_pitch = given_notes
            .as_ref()
            .map(|n| n.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        let instrument = self.instrument.instrument(lowest_beta, highest_pitch)?;
        let open = instrument.string.open_freq_hz;
        let notes = given_notes.unwrap_or_else(|| vec![open]);
        require(
            self.bow_speed > 0.0 && self.bow_speed <= 5.0,
            "--bow-speed: must be in (0, 5] m/s",
        )?;
        for (name, n) in [
            ("--prime-periods", self.prime_periods),
            ("--discard-periods", self.discard_periods),
            ("--analyse-periods", self.analyse_periods),
        ] {
            require(
                n <= MAX_PERIODS,
                format!("{name}: at most {MAX_PERIODS} periods"),
            )?;
        }
        let config = SchellengConfig {
            instrument,
            bow_speed_mps: self.bow_speed,
            prime_periods: self.prime_periods,
            discard_periods: self.discard_periods,
            analyse_periods: self.analyse_periods,
        };
        let study = SchellengStudy::new(config).map_err(usage)?;
        study.check(&notes, &betas).map_err(usage)?;
        let cells = SchellengStudy::grid(&notes, &betas, &forces);
        let labels = [
            AxisLabels::new(&notes),
            AxisLabels::new(&betas),
            AxisLabels::new(&forces),
        ];
        let params = self.params(&study, open);
        let spec = StudySpec::new(
            "schelleng",
            params,
            "f0_hz,beta,force_n,class,sawtoothness",
            columns(3, &[Column::Class, Column::OptionalNumber]),
            3,
            cells.iter().map(|c| cell_key(&labels, c)).collect(),
        );
        Ok(Prepared {
            study,
            cells,
            spec,
            labels,
        })
    }

    /// The study's parameters (the metadata); `open` is the open string's pitch, Hz.
    fn params(&self, study: &SchellengStudy, open: f64) -> Vec<(String, String)> {
        let mut params = self.instrument.params(&study.config().instrument);
        params.extend([
            ("bow-speed".to_owned(), key_value(self.bow_speed)),
            ("beta".to_owned(), self.beta.clone()),
            ("force".to_owned(), self.force.clone()),
            (
                "notes".to_owned(),
                self.notes.clone().unwrap_or_else(|| format!("{open}:0:1")),
            ),
            ("prime-periods".to_owned(), self.prime_periods.to_string()),
            (
                "discard-periods".to_owned(),
                self.discard_periods.to_string(),
            ),
            (
                "analyse-periods".to_owned(),
                self.analyse_periods.to_string(),
            ),
        ]);
        params
    }
}

/// The key fields of a cell (each with the precision of its axis).
fn key_fields(labels: &[AxisLabels; 3], c: &SchellengCell) -> [String; 3] {
    [
        labels[0].get(c.f0_hz),
        labels[1].get(c.beta),
        labels[2].get(c.force_n),
    ]
}

/// The key columns of a cell.
fn cell_key(labels: &[AxisLabels; 3], c: &SchellengCell) -> String {
    key_fields(labels, c).join(",")
}

/// One CSV row: the key, the class and the sawtoothness (empty without Helmholtz motion).
fn row(labels: &[AxisLabels; 3], c: &SchellengCell, o: &SchellengOutcome) -> Record {
    let s = o
        .sawtoothness
        .map(|s| format!("{s:.4}"))
        .unwrap_or_default();
    let mut r = key_fields(labels, c).to_vec();
    r.extend([o.class.name().to_owned(), s]);
    r
}

/// Run `rosin schelleng`.
pub fn run(args: &SchellengArgs) -> Result<()> {
    crate::io::output::check_csv_plot(&[], &args.run.csv, args.run.plot.as_deref())?;
    let prepared = args.prepare()?;
    let rows = crate::io::study::run(&prepared, &args.run)?;
    if let Some(plot) = &args.run.plot {
        crate::plot::sweep::draw_schelleng(plot, &prepared.study, &rows)?;
        println!("plot in `{}`", plot.display());
    }
    Ok(())
}

impl Study for Prepared {
    type Cell = SchellengCell;
    type Outcome = SchellengOutcome;
    fn spec(&self) -> &StudySpec {
        &self.spec
    }
    fn cells(&self) -> &[SchellengCell] {
        &self.cells
    }
    fn run_cell(&self, cell: &SchellengCell) -> SchellengOutcome {
        self.study.run_cell(cell)
    }
    fn key(&self, cell: &SchellengCell) -> String {
        cell_key(&self.labels, cell)
    }
    fn row(&self, cell: &SchellengCell, outcome: &SchellengOutcome) -> Record {
        row(&self.labels, cell, outcome)
    }
}
