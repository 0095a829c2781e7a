//! Study CSV files shared by `rosin guettler`, `rosin schelleng`, `rosin attacks` and
//! `rosin merge`: the file spec, resumable writing, the check of every row read back,
//! canonical order and the progress bar. The instrument options are in
//! [`crate::io::instrument`], the metadata sidecar in [`crate::io::sidecar`], the grid
//! values' printing in [`crate::io::grid`].
//!
//! A study is two files: `OUT.csv`, plain RFC 4180 that `pandas.read_csv` and Python's
//! `csv` module read with their defaults,
//!
//! ```text
//! accel_mps2,force_n,class,transient_periods
//! 0.1,0.1,raucous,
//! 0.1,0.159,helmholtz,3.125
//! ```
//!
//! and its metadata `OUT.csv.json` (kind, every option that changes a result, columns,
//! number of cells). Empty fields are quantities that do not apply (no Helmholtz motion, no
//! transient). Rows are appended and flushed as cells finish, so an interrupted run keeps
//! what it had done; run again with the same options, it checks the metadata, drops a
//! truncated last row, checks every other row ([`Column`]: field count, classes, finite
//! numbers, the cell a point of this shard's grid, no repeats; an error names the file,
//! line and field), skips the cells already written and appends the rest. When every cell
//! of the shard is done both files are rewritten (each to a temporary, then renamed) in the
//! study's fixed cell order, so a finished run, a resumed run and merged shards are
//! byte-identical. The metadata never contains `--shard`, `--threads` or output paths:
//! shards of one study share it and `rosin merge` checks it.

pub use crate::io::grid::AxisLabels;
pub use crate::io::instrument::InstrumentArgs;
use crate::io::output::{PendingFile, committing};
pub use crate::io::rows::{Column, Record, Rows, columns, read_csv, row_error};
use crate::io::sidecar::{Metadata, sidecar_path};
use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rosin::study::sweep::SweepError;
use rosin::util::shown;
use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// A malformed command line or parameter: `main` exits with code 2.
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// A usage error from a core setup error.
pub fn usage(e: SweepError) -> anyhow::Error {
    UsageError(e.to_string()).into()
}

/// A usage error from a core setup error in the value of option `option` (`--force`).
pub fn usage_in(option: &str, e: SweepError) -> anyhow::Error {
    UsageError(format!("{option}: {e}")).into()
}

/// Bail with a usage error (exit 2).
macro_rules! usage_bail {
    ($($t:tt)*) => { return Err(anyhow::Error::new($crate::io::study::UsageError(format!($($t)*)))) };
}
pub(crate) use usage_bail;

/// Highest internal rate of a study, Hz: 32 × 48 kHz, eight times the 192 kHz the torsion
/// studies at β = 0.02 use, with delay lines of a few tens of thousands of samples.
pub const MAX_STUDY_RATE_HZ: f64 = 1_536_000.0;

/// A usage error unless `hz` (named `what`) is a note `string` can be stopped to sound:
/// [`crate::io::input::stop_range_hz`].
pub fn check_pitch(string: &rosin::string::StringParams, hz: f64, what: &str) -> Result<()> {
    let (lo, hi) = crate::io::input::stop_range_hz(string);
    if !(hz >= lo && hz <= hi) {
        usage_bail!(
            "{what} {} Hz is outside what the {} string can sound: from its open pitch {:.2} Hz \
             up to {hi} Hz",
            shown::num(hz),
            string.name,
            string.open_freq_hz
        );
    }
    Ok(())
}

/// Options of every study run: threads, shard, outputs.
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// Worker threads (default: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Compute only cells K, K+N, K+2N, … (0 <= K < N), for array jobs; join with `rosin merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Output CSV (resumed if it exists with the same parameters).
    #[arg(long, value_name = "OUT.csv")]
    pub csv: PathBuf,
    /// Also draw the result: PNG, SVG or PDF by the file's extension (`--png` is the same
    /// option).
    #[arg(long, visible_alias = "png", value_name = "OUT.png|OUT.svg|OUT.pdf")]
    pub plot: Option<PathBuf>,
}

/// A study as files see it: its kind, parameters, header and cell keys in order.
#[derive(Debug, Clone, PartialEq)]
pub struct StudySpec {
    /// `guettler`, `schelleng` or `attacks`.
    pub kind: &'static str,
    /// Every option that changes a result, in a fixed order.
    pub params: Vec<(String, String)>,
    /// The CSV header.
    pub header: Record,
    /// What each column of the header holds (the first `key_columns` are [`Column::Key`]).
    pub columns: Vec<Column>,
    /// Number of leading columns that identify a cell.
    pub key_columns: usize,
    /// Cell keys (the leading columns joined by commas), in the study's fixed order: of
    /// the whole study, or of one shard ([`compute`]).
    pub keys: Vec<String>,
    /// Number of cells of the whole study.
    pub cells: usize,
}

impl StudySpec {
    /// The spec of a whole study: `header` is the comma-separated column names.
    pub fn new(
        kind: &'static str,
        params: Vec<(String, String)>,
        header: &str,
        columns: Vec<Column>,
        key_columns: usize,
        keys: Vec<String>,
    ) -> Self {
        Self {
            kind,
            params,
            header: header.split(',').map(str::to_owned).collect(),
            columns,
            key_columns,
            cells: keys.len(),
            keys,
        }
    }

    /// The metadata of the sidecar.
    pub fn metadata(&self) -> Metadata {
        Metadata {
            kind: self.kind.to_owned(),
            params: self.params.clone(),
            columns: self.header.clone(),
            cells: self.cells,
        }
    }
}

/// The parameter pairs as command-line arguments for clap (`--key value`, flags as
/// `--key` when true).
pub fn params_to_args(kind: &str, pairs: &[(String, String)], flags: &[&str]) -> Vec<String> {
    let mut args = vec!["rosin".to_owned(), kind.to_owned()];
    for (k, v) in pairs {
        if flags.contains(&k.as_str()) {
            if v == "true" {
                args.push(format!("--{k}"));
            }
        } else {
            args.push(format!("--{k}={v}"));
        }
    }
    args
}

/// Rows of a study being written: the file, and every row so far by key.
pub struct StudyWriter {
    path: PathBuf,
    out: csv::Writer<File>,
    rows: HashMap<String, Record>,
}

impl StudyWriter {
    /// Open `path` for `spec` (the cells of this shard of the study `grid`): create it, or
    /// resume it when its metadata and header match, keeping its complete rows. Errors
    /// (exit 2, the files untouched) when it has no metadata or other parameters, or holds
    /// a row that is malformed, off the grid, of another shard or a repeat (naming the
    /// line and field).
    pub fn open(path: &Path, spec: &StudySpec, grid: &StudySpec) -> Result<Self> {
        let rows = if path.exists() {
            resumed_rows(path, spec, grid)?
        } else {
            HashMap::new()
        };
        // Rewrite what is kept (this drops a truncated row), then append from there.
        write_rows(path, spec, &rows)?;
        let file = OpenOptions::new()
            .append(true)
            .open(path)
            .with_context(|| format!("cannot append to `{}`", path.display()))?;
        Ok(Self {
            path: path.to_path_buf(),
            out: csv::WriterBuilder::new()
                .has_headers(false)
                .from_writer(file),
            rows,
        })
    }

    /// True when the cell with `key` is already written.
    pub fn has(&self, key: &str) -> bool {
        self.rows.contains_key(key)
    }

    /// Append one row (flushed to the OS at once).
    pub fn push(&mut self, key: String, row: Record) -> Result<()> {
        self.out
            .write_record(&row)
            .and_then(|()| Ok(self.out.flush()?))
            .with_context(|| format!("cannot write `{}`", self.path.display()))?;
        self.rows.insert(key, row);
        Ok(())
    }

    /// Rewrite the files in the study's cell order (atomically) and return the rows in
    /// that order.
    pub fn finish(self, spec: &StudySpec) -> Result<Vec<Record>> {
        drop(self.out);
        write_rows(&self.path, spec, &self.rows)?;
        Ok(spec
            .keys
            .iter()
            .filter_map(|k| self.rows.get(k).cloned())
            .collect())
    }
}

/// The rows of an existing `path` that a run of `spec` (a shard of `grid`) resumes, all
/// checked.
fn resumed_rows(
    path: &Path,
    spec: &StudySpec,
    grid: &StudySpec,
) -> Result<HashMap<String, Record>> {
    let (meta, header, existing) = read_csv(path)?;
    if !meta.same_study(&spec.metadata()) || header != spec.header {
        usage_bail!(
            "`{}` exists with different parameters or columns; remove it (and its `.json`) or \
             choose another --csv\n  file:     {}\n  this run: {}",
            path.display(),
            shown::text(&meta.summary()),
            spec.metadata().summary()
        );
    }
    let all = grid.grid();
    let mine = spec.grid();
    let mut lines: HashMap<String, usize> = HashMap::new();
    let mut rows = HashMap::new();
    for (line, row) in existing {
        let key = spec
            .check_row(&row, &all)
            .map_err(|m| row_error(path, line, &m))?;
        if !mine.contains(key.as_str()) {
            return Err(row_error(
                path,
                line,
                &format!(
                    "the cell `{key}` belongs to another shard than this run's; give \
                     each shard its own --csv and join them with `rosin merge`"
                ),
            ));
        }
        if let Some(first) = lines.insert(key.clone(), line) {
            return Err(row_error(
                path,
                line,
                &format!("the cell `{key}` repeats line {first}"),
            ));
        }
        rows.insert(key, row);
    }
    Ok(rows)
}

/// Write `spec`'s header and `rows` (in cell order) to `path` and its metadata to the
/// sidecar `path.json`, each to a temporary first; the two renames happen together (the
/// sidecar first: a CSV never stands beside another study's metadata).
pub fn write_rows(path: &Path, spec: &StudySpec, rows: &HashMap<String, Record>) -> Result<()> {
    let side_path = sidecar_path(path);
    let (side, mut side_w) = PendingFile::create(&side_path)?;
    side_w
        .write_all(spec.metadata().to_json().as_bytes())
        .with_context(|| format!("cannot write `{}`", side_path.display()))?;
    let (pending, w) = PendingFile::create(path)?;
    let mut out = csv::Writer::from_writer(w);
    let context = || format!("cannot write `{}`", path.display());
    out.write_record(&spec.header).with_context(context)?;
    for key in &spec.keys {
        if let Some(row) = rows.get(key) {
            out.write_record(row).with_context(context)?;
        }
    }
    let w = out
        .into_inner()
        .map_err(|e| anyhow!("cannot write `{}`: {}", path.display(), e.error()))?;
    let _both = committing();
    side.commit(side_w)?;
    pending.commit(w)
}

/// The shard of `--shard`, or all cells.
pub fn shard(args: &RunArgs) -> Result<rosin::study::sweep::Shard> {
    match &args.shard {
        Some(s) => rosin::study::sweep::Shard::parse(s).map_err(usage),
        None => Ok(rosin::study::sweep::Shard::ALL),
    }
}

/// A progress bar over `total` cells (hidden when stderr is not a terminal).
pub fn progress(total: usize, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{msg} [{elapsed_precise}] {wide_bar} {pos}/{len} cells, eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(what.to_owned());
    bar
}

/// Format a parameter value exactly (shortest round-trip form), so it reads back as it was.
pub fn key_value(x: f64) -> String {
    format!("{x}")
}

/// Error unless `cond`, as a usage error.
pub fn require(cond: bool, msg: impl Into<String>) -> Result<()> {
    if cond {
        Ok(())
    } else {
        bail!(UsageError(msg.into()))
    }
}

/// A study the CSV machinery runs: its file spec, its cells in the fixed order, how one
/// cell is computed and how its key and row are written. `rosin guettler`, `rosin
/// schelleng` and `rosin attacks` implement it; [`compute`] gives every study resuming,
/// sharding (`--shard K/N`, then `rosin merge`), the progress bar and the parallel run.
pub trait Study: Sync {
    /// One point of the study's grid.
    type Cell: Sync;
    /// What a cell's run measures.
    type Outcome: Send;
    /// The study as files see it (kind, parameters, header, cell keys in order).
    fn spec(&self) -> &StudySpec;
    /// The cells, in the order of [`StudySpec::keys`].
    fn cells(&self) -> &[Self::Cell];
    /// Run one cell (on a worker thread).
    fn run_cell(&self, cell: &Self::Cell) -> Self::Outcome;
    /// The cell's key columns, as in [`StudySpec::keys`].
    fn key(&self, cell: &Self::Cell) -> String;
    /// The cell's CSV row (key columns first).
    fn row(&self, cell: &Self::Cell, outcome: &Self::Outcome) -> Record;
}

/// Compute the cells of `shard` that `csv` does not have yet (resuming it), writing each row
/// as it finishes, and return the finished file's rows in the fixed cell order: the one
/// loop behind every [`Study`].
pub fn compute<S: Study>(
    study: &S,
    shard: rosin::study::sweep::Shard,
    threads: usize,
    csv: &Path,
) -> Result<Vec<Record>> {
    let (spec, cells) = (study.spec(), study.cells());
    let mut spec_mine = spec.clone();
    let mine: Vec<usize> = (0..cells.len()).filter(|&i| shard.contains(i)).collect();
    spec_mine.keys = mine.iter().map(|&i| spec.keys[i].clone()).collect();
    let mut writer = StudyWriter::open(csv, &spec_mine, spec)?;
    let todo: Vec<&S::Cell> = mine
        .iter()
        .map(|&i| &cells[i])
        .filter(|c| !writer.has(&study.key(c)))
        .collect();
    let bar = progress(todo.len(), spec.kind);
    let mut err = None;
    rosin::study::sweep::run_cells(
        &todo,
        threads,
        |c| study.run_cell(c),
        |i, o| {
            if err.is_none()
                && let Err(e) = writer.push(study.key(todo[i]), study.row(todo[i], &o))
            {
                err = Some(e);
            }
            bar.inc(1);
        },
    )
    .map_err(usage)?;
    bar.finish_and_clear();
    if let Some(e) = err {
        return Err(e);
    }
    writer.finish(&spec_mine)
}

/// Run a study's `--shard` (all cells without it) into `--csv` and say how many cells the
/// file holds: the body of `rosin guettler` and `rosin schelleng`.
pub fn run<S: Study>(study: &S, args: &RunArgs) -> Result<Vec<Record>> {
    let rows = compute(study, shard(args)?, args.threads, &args.csv)?;
    println!(
        "{} cells of {} in `{}`",
        rows.len(),
        study.cells().len(),
        args.csv.display()
    );
    Ok(rows)
}
