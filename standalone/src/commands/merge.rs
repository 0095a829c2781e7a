//! `rosin merge SHARD.csv... --csv OUT.csv [--plot OUT.png|OUT.svg|OUT.pdf]`: join the shard CSVs
//! of one study (`guettler`, `schelleng` or `attacks`; the same metadata in their
//! `.csv.json` sidecars) into the full result in the study's cell order, so the merged
//! files equal an unsharded run byte for byte. Every row is checked first (fields,
//! classes, grid points; [`crate::io::study::Column`]): a bad one is an error naming the
//! file, line and field, and nothing is written. A CSV of an earlier rosin (its parameters
//! on its first line, no sidecar) is read too ([`legacy`]), so merging it alone converts it.

mod legacy;

use crate::io::sidecar::Metadata;
use crate::io::study::{
    Record, Rows, Study, StudySpec, params_to_args, read_csv, row_error, usage_bail, write_rows,
};
use anyhow::Result;
use clap::{Args, Parser};
use rosin::util::shown;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Arguments of `rosin merge`.
#[derive(Debug, Clone, Args)]
pub struct MergeArgs {
    /// The shard CSVs (all of one study).
    #[arg(required = true, value_name = "SHARD.csv")]
    pub shards: Vec<PathBuf>,
    /// The merged CSV.
    #[arg(long, value_name = "OUT.csv")]
    pub csv: PathBuf,
    /// Also draw the merged result: PNG, SVG or PDF by the file's extension (`--png` is the
    /// same option).
    #[arg(long, visible_alias = "png", value_name = "OUT.png|OUT.svg|OUT.pdf")]
    pub plot: Option<PathBuf>,
}

/// A study rebuilt from its metadata.
pub enum LoadedStudy {
    Guettler(crate::commands::guettler::Prepared),
    Schelleng(crate::commands::schelleng::Prepared),
    Attacks(Box<crate::commands::attacks::Prepared>),
}

impl LoadedStudy {
    /// The study's file spec.
    pub fn spec(&self) -> &StudySpec {
        match self {
            LoadedStudy::Guettler(p) => p.spec(),
            LoadedStudy::Schelleng(p) => p.spec(),
            LoadedStudy::Attacks(p) => p.spec(),
        }
    }
}

/// Parser for re-reading the metadata's parameters through the subcommands' own options.
#[derive(Debug, Parser)]
#[command(name = "rosin")]
enum Reparse {
    Guettler(crate::commands::guettler::GuettlerArgs),
    Schelleng(crate::commands::schelleng::SchellengArgs),
    Attacks(crate::commands::attacks::AttacksArgs),
}

/// The study of the metadata `meta` (of the CSV `path`), checked as its own command would.
pub fn rebuild(meta: &Metadata, path: &Path) -> Result<LoadedStudy> {
    let side = crate::io::sidecar::sidecar_path(path);
    let flags: &[&str] = match meta.kind.as_str() {
        "guettler" => crate::commands::guettler::FLAGS,
        "schelleng" => crate::commands::schelleng::FLAGS,
        "attacks" => &[],
        other => usage_bail!(
            "`{}`: unknown study kind `{}`; valid: guettler, schelleng, attacks",
            side.display(),
            shown::text(other)
        ),
    };
    let mut argv = params_to_args(&meta.kind, &meta.params, flags);
    argv.push("--csv=unused.csv".to_owned());
    let parsed = match Reparse::try_parse_from(&argv) {
        Ok(p) => p,
        Err(e) => usage_bail!(
            "`{}`: the parameters do not read back: {}",
            side.display(),
            shown::message(&e.render().to_string())
        ),
    };
    let study = match parsed {
        Reparse::Guettler(a) => LoadedStudy::Guettler(a.prepare()?),
        Reparse::Schelleng(a) => LoadedStudy::Schelleng(a.prepare()?),
        Reparse::Attacks(a) => LoadedStudy::Attacks(Box::new(a.prepare()?)),
    };
    let mut rebuilt = study.spec().metadata();
    if meta.cells == 0 {
        // The layout of an earlier rosin does not count the cells.
        rebuilt.cells = 0;
    }
    if !rebuilt.same_study(meta) {
        usage_bail!(
            "`{}`: the parameters do not round-trip; was the file edited?\n  file:    {}\n  rebuilt: {}",
            side.display(),
            shown::text(&meta.summary()),
            rebuilt.summary()
        );
    }
    Ok(study)
}

/// A study CSV read: its metadata, header and rows, and whether it is in the layout of an
/// earlier rosin (its keys then to be converted).
struct Read {
    meta: Metadata,
    header: Record,
    rows: Rows,
    legacy: bool,
}

/// Read a study CSV in either layout.
fn read_any(path: &Path) -> Result<Read> {
    if let Some((meta, header, rows)) = legacy::read(path)? {
        return Ok(Read {
            meta,
            header,
            rows,
            legacy: true,
        });
    }
    let (meta, header, rows) = read_csv(path)?;
    Ok(Read {
        meta,
        header,
        rows,
        legacy: false,
    })
}

/// Read a study CSV and check it whole: its metadata rebuilds a study, its header is
/// that study's, and every row is well formed and a distinct point of its grid (the error
/// names the file, line and field). Returns the study and the rows by key.
pub fn load(path: &Path) -> Result<(LoadedStudy, HashMap<String, Record>)> {
    let read = read_any(path)?;
    let study = rebuild(&read.meta, path)?;
    let spec = study.spec();
    check_header(path, spec, &read.header)?;
    let rows = if read.legacy {
        legacy::convert_keys(spec, read.rows)?
    } else {
        read.rows
    };
    let by_key = check_rows(path, spec, rows, HashMap::new())?;
    Ok((study, by_key))
}

/// Error unless `header` (of `path`) is `spec`'s.
fn check_header(path: &Path, spec: &StudySpec, header: &[String]) -> Result<()> {
    if spec.header != header {
        usage_bail!(
            "{}:1: the header `{}` is not the {} study's `{}`",
            path.display(),
            shown::text(&header.join(",")),
            spec.kind,
            spec.header.join(",")
        );
    }
    Ok(())
}

/// Check `rows` of `path` against `spec` and add them to `by_key`: an error for a malformed
/// row, a cell off the grid, or a cell given twice with different results.
fn check_rows(
    path: &Path,
    spec: &StudySpec,
    rows: Rows,
    mut by_key: HashMap<String, Record>,
) -> Result<HashMap<String, Record>> {
    let grid = spec.grid();
    for (line, r) in rows {
        let k = spec
            .check_row(&r, &grid)
            .map_err(|m| row_error(path, line, &m))?;
        if let Some(old) = by_key.get(&k)
            && *old != r
        {
            return Err(row_error(
                path,
                line,
                &format!(
                    "the cell `{k}` has another result than before: `{}` vs `{}`",
                    shown::text(&old.join(",")),
                    shown::text(&r.join(","))
                ),
            ));
        }
        by_key.insert(k, r);
    }
    Ok(by_key)
}

/// Run `rosin merge`.
pub fn run(args: &MergeArgs) -> Result<()> {
    let shards: Vec<(&str, Option<&std::path::Path>)> = args
        .shards
        .iter()
        .map(|s| ("SHARD", Some(s.as_path())))
        .collect();
    crate::io::output::check_csv_plot(&shards, &args.csv, args.plot.as_deref())?;
    let (study, mut by_key) = load(&args.shards[0])?;
    let spec = study.spec();
    for path in &args.shards[1..] {
        let read = read_any(path)?;
        let mut meta = read.meta.clone();
        if read.legacy {
            meta.cells = spec.cells;
        }
        if !meta.same_study(&spec.metadata()) || read.header != spec.header {
            usage_bail!(
                "`{}` is from another study than `{}` (their metadata differ)",
                path.display(),
                args.shards[0].display()
            );
        }
        let rows = if read.legacy {
            legacy::convert_keys(spec, read.rows)?
        } else {
            read.rows
        };
        by_key = check_rows(path, spec, rows, by_key)?;
    }
    let missing = spec
        .keys
        .iter()
        .filter(|k| !by_key.contains_key(*k))
        .count();
    write_rows(&args.csv, spec, &by_key)?;
    println!(
        "{} of {} cells in `{}`{}",
        spec.keys.len() - missing,
        spec.keys.len(),
        args.csv.display(),
        if missing > 0 {
            format!(" ({missing} missing: run the remaining shards)")
        } else {
            String::new()
        }
    );
    if let Some(plot) = &args.plot {
        let ordered: Vec<Record> = spec
            .keys
            .iter()
            .filter_map(|k| by_key.get(k).cloned())
            .collect();
        draw(&study, plot, &args.csv, &ordered)?;
    }
    Ok(())
}

/// Draw the merged study (`csv`, its rows `ordered`) to `plot`.
fn draw(study: &LoadedStudy, plot: &Path, csv: &Path, ordered: &[Record]) -> Result<()> {
    match study {
        LoadedStudy::Guettler(_) => {
            let map = crate::plot::sweep::GuettlerMap::from_csv(csv)?;
            crate::plot::sweep::draw_guettler(plot, &map, None)?;
            println!("plot in `{}`", plot.display());
        }
        LoadedStudy::Schelleng(p) => {
            crate::plot::sweep::draw_schelleng(plot, &p.study, ordered)?;
            println!("plot in `{}`", plot.display());
        }
        LoadedStudy::Attacks(_) => {
            crate::commands::attacks::Results::from_rows(ordered)?.plot(plot)?
        }
    }
    Ok(())
}
