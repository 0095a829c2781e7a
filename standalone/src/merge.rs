//! `rosin merge SHARD.csv... --csv OUT.csv [--png OUT.png]`: join the shard CSVs of one
//! study (same parameter line) into the full result in the study's cell order, so the
//! merged file equals an unsharded run byte for byte.

use crate::sweep_io::{
    StudySpec, params_to_args, parse_params_line, read_csv, usage_bail, write_rows,
};
use anyhow::{Context, Result};
use clap::{Args, Parser};
use std::collections::HashMap;
use std::path::PathBuf;

/// Arguments of `rosin merge`.
#[derive(Debug, Clone, Args)]
pub struct MergeArgs {
    /// The shard CSVs (all of one study).
    #[arg(required = true, value_name = "SHARD.csv")]
    pub shards: Vec<PathBuf>,
    /// The merged CSV.
    #[arg(long, value_name = "OUT.csv")]
    pub csv: PathBuf,
    /// Also draw the merged result.
    #[arg(long, value_name = "OUT.png")]
    pub png: Option<PathBuf>,
}

/// A study rebuilt from its parameter line.
enum Study {
    Guettler(crate::guettler::Prepared),
    Schelleng(crate::schelleng::Prepared),
}

/// Parser for re-reading a parameter line through the subcommands' own options.
#[derive(Debug, Parser)]
#[command(name = "rosin")]
enum Reparse {
    Guettler(crate::guettler::GuettlerArgs),
    Schelleng(crate::schelleng::SchellengArgs),
}

fn rebuild(params_line: &str) -> Result<Study> {
    let Some((kind, pairs)) = parse_params_line(params_line) else {
        usage_bail!("not a rosin study CSV (first line `{params_line}`)");
    };
    let flags: &[&str] = match kind.as_str() {
        "guettler" => crate::guettler::FLAGS,
        "schelleng" => crate::schelleng::FLAGS,
        other => usage_bail!("unknown study kind `{other}`"),
    };
    let mut argv = params_to_args(&kind, &pairs, flags);
    argv.push("--csv=unused.csv".to_owned());
    let parsed = Reparse::try_parse_from(&argv)
        .with_context(|| format!("cannot re-read the parameter line `{params_line}`"))?;
    Ok(match parsed {
        Reparse::Guettler(a) => Study::Guettler(a.prepare()?),
        Reparse::Schelleng(a) => Study::Schelleng(a.prepare()?),
    })
}

/// Run `rosin merge`.
pub fn run(args: &MergeArgs) -> Result<()> {
    let shards: Vec<(&str, Option<&std::path::Path>)> = args
        .shards
        .iter()
        .map(|s| ("SHARD", Some(s.as_path())))
        .collect();
    crate::output::check_paths(
        &shards,
        &[("--csv", Some(&args.csv)), ("--png", args.png.as_deref())],
    )?;
    let mut first: Option<(String, String)> = None;
    let mut rows: Vec<String> = Vec::new();
    for path in &args.shards {
        let (params, header, r) = read_csv(path)?;
        match &first {
            None => first = Some((params, header)),
            Some((p, h)) => {
                if *p != params || *h != header {
                    usage_bail!(
                        "`{}` is from another study than `{}` (parameter lines differ)",
                        path.display(),
                        args.shards[0].display()
                    );
                }
            }
        }
        rows.extend(r);
    }
    let (params, header) = first.expect("at least one shard");
    let study = rebuild(&params)?;
    let spec: &StudySpec = match &study {
        Study::Guettler(p) => &p.spec,
        Study::Schelleng(p) => &p.spec,
    };
    if spec.params_line() != params || spec.header != header {
        usage_bail!("the parameter line does not round-trip; was the file edited?");
    }
    let mut by_key: HashMap<String, String> = HashMap::new();
    for r in rows {
        if let Some(k) = spec.row_key(&r) {
            if let Some(old) = by_key.get(&k)
                && *old != r
            {
                usage_bail!("two shards disagree on cell {k}: `{old}` vs `{r}`");
            }
            by_key.insert(k, r);
        }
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
    if let Some(png) = &args.png {
        match &study {
            Study::Guettler(_) => {
                let map = crate::sweep_plot::GuettlerMap::from_csv(&args.csv)?;
                crate::sweep_plot::draw_guettler(png, &map, None)?;
            }
            Study::Schelleng(p) => {
                let ordered: Vec<String> = spec
                    .keys
                    .iter()
                    .filter_map(|k| by_key.get(k).cloned())
                    .collect();
                crate::sweep_plot::draw_schelleng(png, &p.study, &ordered)?;
            }
        }
        println!("plot in `{}`", png.display());
    }
    Ok(())
}
