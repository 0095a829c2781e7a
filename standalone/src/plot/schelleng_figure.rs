//! The simulated Schelleng diagram of `rosin figures`: `[S1]` Fig. 7's protocol (docs/physics.md
//! §6.4) over the ten notes from −9.65 to +8.13 Hz about the `wolf` body mode, one
//! `rosin schelleng` run whose command the README quotes, resumed from its CSV when rerun.

use crate::commands::schelleng::SchellengArgs;
use anyhow::{Context, Result};
use clap::Parser;
use std::path::Path;

/// File stem of the figure and its CSV.
pub const STEM: &str = "fig07_schelleng";

/// The `rosin schelleng` options of the figure (`[S1]` Fig. 7: FC-SW, finger-stopped C2
/// without stiffness or torsion, `wolf` body, 5 cm/s; notes 162.35 Hz in 20-cent steps;
/// 20 β × 30 forces).
const OPTIONS: &str = "--strings cello --string C --body wolf --friction friction-curve \
     --friction-curve fc-sw --finger-stopped --stiffness false --bow-speed 0.05 \
     --notes 162.35:20c:10 --beta 0.016:0.19:20 --force 0.05:11:30";

#[derive(Debug, Parser)]
struct Cli {
    #[command(flatten)]
    args: SchellengArgs,
}

/// The full argument vector, writing `dir/STEM.csv` and `dir/STEM.png`.
fn argv(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = vec!["rosin".into()];
    v.extend(OPTIONS.split_whitespace().map(String::from));
    v.push(format!(
        "--csv={}",
        dir.join(format!("{STEM}.csv")).display()
    ));
    v.push(format!(
        "--plot={}",
        dir.join(format!("{STEM}.png")).display()
    ));
    v
}

/// Compute (or resume) the diagram into `dir` and draw it (also in each format of `also`,
/// extensions such as `"svg"`, beside the PNG); returns
/// its README section.
pub fn run(dir: &Path, also: &[&str]) -> Result<String> {
    let args = argv(dir);
    let cli = Cli::try_parse_from(&args).context("Schelleng figure")?;
    let a = &cli.args;
    let prepared = a.prepare()?;
    let started = std::time::Instant::now();
    let rows =
        crate::io::study::compute(&prepared, rosin::study::sweep::Shard::ALL, 0, &a.run.csv)?;
    let png = a.run.plot.as_deref().expect("argv sets --plot");
    crate::plot::sweep::draw_schelleng(png, &prepared.study, &rows)?;
    for ext in also {
        crate::plot::sweep::draw_schelleng(&png.with_extension(ext), &prepared.study, &rows)?;
    }
    println!(
        "{STEM}: {} cells in {:.1} s",
        rows.len(),
        started.elapsed().as_secs_f64()
    );
    Ok(format!(
        "## {STEM}\n\n![{STEM}]({STEM}.png)\n\n\
         Simulated Schelleng diagrams after [S1] Fig. 7 (docs/physics.md §6.4): the finger-stopped \
         C2 string without stiffness or torsion on the single-mode `wolf` body, FC-SW friction, \
         5 cm/s, each cell started from primed Helmholtz motion; ten notes in 20-cent steps \
         from 162.35 Hz (−9.65 Hz from the body mode) to 180.13 Hz (+8.13 Hz). Coloured points \
         are Helmholtz motion (colour = sawtoothness, §6.5), grey points other motion; lines: \
         Eq. 4 (blue), Eq. 5 (red), Eq. 11 (black). The playable range splits in β at +1.99 \
         and +4.02 Hz; Rosin's lower boundary lies 1.3–3× above Eq. 11, so at +6.07 Hz, where \
         [S1] shows the split, the low-β range is missing (docs/research-cli.md, T-SIM-2). \
         Data: [`{STEM}.csv`]({STEM}.csv).\n\n\
         ```\nrosin schelleng {OPTIONS} --csv {STEM}.csv --plot {STEM}.png\n```"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The figure's command parses and is `[S1]`'s protocol.
    #[test]
    fn command_parses() {
        let cli = Cli::try_parse_from(argv(&std::env::temp_dir())).unwrap();
        let p = cli.args.prepare().unwrap();
        assert_eq!(p.cells.len(), 10 * 20 * 30);
        let inst = &p.study.config().instrument;
        assert!(!inst.stiffness && !inst.torsion && inst.finger_stopped);
    }
}
