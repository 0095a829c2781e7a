//! The Guettler gallery of `rosin figures` (issue 5 item 7): Guettler diagrams of the
//! three friction models at two bow positions, and the parameter variations of the
//! thermal-model study (`[S0]` §B) against its datum, drawn side by side as in the seed's
//! figures.
//!
//! Every diagram is one `rosin guettler` run (the README lists the exact command), so a
//! gallery entry can be recomputed, sharded or resumed like any study; its CSV sits
//! beside the PNG. Datum: the cello D3 string open, `cello` body, stiffness and torsion on,
//! β = 0.0899, 0.25 s per cell (docs/physics.md §5.5), on a 40 × 40 grid of bow acceleration
//! 0.1–3 m/s² × bow force 0.1–3 N.

use crate::commands::guettler::GuettlerArgs;
use crate::plot::sweep::{GuettlerMap, draw_guettler};
use anyhow::{Context, Result};
use clap::Parser;
use std::path::Path;

/// Grid of every gallery diagram (`from:to:count`).
const ACCEL: &str = "0.1:3.0:40";
const FORCE: &str = "0.1:3.0:40";

/// The datum's options (friction model, β, body and torsion come from each [`Diagram`]).
const DATUM: &[&str] = &["--strings", "cello", "--string", "D", "--duration", "0.25"];

/// One diagram: file stem, friction model, β, body, torsion and the options it adds to
/// the datum.
struct Diagram {
    stem: &'static str,
    friction: &'static str,
    beta: f64,
    body: &'static str,
    torsion: bool,
    extra: &'static [&'static str],
}

/// A gallery panel: the left and right diagrams (stems) and the caption.
struct Panel {
    stem: &'static str,
    left: &'static str,
    right: &'static str,
    caption: &'static str,
}

const fn diagram(
    stem: &'static str,
    friction: &'static str,
    beta: f64,
    extra: &'static [&'static str],
) -> Diagram {
    Diagram {
        stem,
        friction,
        beta,
        body: "cello",
        torsion: true,
        extra,
    }
}

/// Every diagram the panels use.
const DIAGRAMS: &[Diagram] = &[
    diagram("curve_b0.0899", "friction-curve", 0.0899, &[]),
    diagram("original_b0.0899", "thermal-original", 0.0899, &[]),
    diagram("enhanced_b0.0899", "thermal-enhanced", 0.0899, &[]),
    diagram("curve_b0.13", "friction-curve", 0.13, &[]),
    diagram("original_b0.13", "thermal-original", 0.13, &[]),
    diagram("enhanced_b0.13", "thermal-enhanced", 0.13, &[]),
    diagram(
        "enhanced_area2",
        "thermal-enhanced",
        0.0899,
        &["--contact-area-scale", "2"],
    ),
    diagram(
        "enhanced_area0.5",
        "thermal-enhanced",
        0.0899,
        &["--contact-area-scale", "0.5"],
    ),
    diagram(
        "enhanced_ellipse3",
        "thermal-enhanced",
        0.0899,
        &["--aspect-ratio", "3"],
    ),
    diagram(
        "enhanced_ellipse9",
        "thermal-enhanced",
        0.0899,
        &["--aspect-ratio", "9"],
    ),
    diagram(
        "enhanced_rosin2",
        "thermal-enhanced",
        0.0899,
        &["--rosin-thickness-m", "2e-6"],
    ),
    diagram(
        "enhanced_rosin0.5",
        "thermal-enhanced",
        0.0899,
        &["--rosin-thickness-m", "5e-7"],
    ),
    diagram(
        "enhanced_hertz",
        "thermal-enhanced",
        0.0899,
        &["--contact-law", "hertz"],
    ),
    Diagram {
        body: "rigid",
        ..diagram("enhanced_rigid", "thermal-enhanced", 0.0899, &[])
    },
    diagram(
        "enhanced_finger",
        "thermal-enhanced",
        0.0899,
        &["--finger-stopped"],
    ),
    Diagram {
        torsion: false,
        ..diagram("enhanced_no_torsion", "thermal-enhanced", 0.0899, &[])
    },
];

/// The panels, in README order.
const PANELS: &[Panel] = &[
    Panel {
        stem: "models_curve_original_b0.0899",
        left: "curve_b0.0899",
        right: "original_b0.0899",
        caption: "Friction curve (left) and original thermal model (right), β = 0.0899 \
                  (T-SIM-4: the thermal model's region is larger).",
    },
    Panel {
        stem: "models_original_enhanced_b0.0899",
        left: "original_b0.0899",
        right: "enhanced_b0.0899",
        caption: "Original (left) and enhanced (right) thermal model, β = 0.0899.",
    },
    Panel {
        stem: "models_curve_original_b0.13",
        left: "curve_b0.13",
        right: "original_b0.13",
        caption: "Friction curve (left) and original thermal model (right), β = 0.13.",
    },
    Panel {
        stem: "models_original_enhanced_b0.13",
        left: "original_b0.13",
        right: "enhanced_b0.13",
        caption: "Original (left) and enhanced (right) thermal model, β = 0.13 \
                  (T-SIM-3: fewer enhanced-model successes at high force and low \
                  acceleration).",
    },
    Panel {
        stem: "variation_area2",
        left: "enhanced_b0.0899",
        right: "enhanced_area2",
        caption: "Enhanced model: datum (left), contact area ×2 (right; T-SIM-3: F̄ falls).",
    },
    Panel {
        stem: "variation_area0.5",
        left: "enhanced_b0.0899",
        right: "enhanced_area0.5",
        caption: "Enhanced model: datum (left), contact area ×½ (right; T-SIM-3: F̄ rises).",
    },
    Panel {
        stem: "variation_ellipse3",
        left: "enhanced_b0.0899",
        right: "enhanced_ellipse3",
        caption: "Enhanced model: datum (left), footprint ellipse 3:1 (right).",
    },
    Panel {
        stem: "variation_ellipse9",
        left: "enhanced_b0.0899",
        right: "enhanced_ellipse9",
        caption: "Enhanced model: datum (left), footprint ellipse 9:1 (right; T-SIM-3 \
                  expects a small fall of F̄).",
    },
    Panel {
        stem: "variation_rosin2",
        left: "enhanced_b0.0899",
        right: "enhanced_rosin2",
        caption: "Enhanced model: datum (left), rosin layer ×2 (right; T-SIM-3 expects \
                  a negligible change).",
    },
    Panel {
        stem: "variation_rosin0.5",
        left: "enhanced_b0.0899",
        right: "enhanced_rosin0.5",
        caption: "Enhanced model: datum (left), rosin layer ×½ (right; T-SIM-3 expects \
                  a negligible change).",
    },
    Panel {
        stem: "variation_hertz",
        left: "enhanced_b0.0899",
        right: "enhanced_hertz",
        caption: "Enhanced model: datum (left), Hertzian contact (right; T-SIM-3: the \
                  edges curve upward).",
    },
    Panel {
        stem: "variation_rigid",
        left: "enhanced_b0.0899",
        right: "enhanced_rigid",
        caption: "Enhanced model: datum (left), rigid body (right; T-SIM-3 expects fewer \
                  successes).",
    },
    Panel {
        stem: "variation_finger",
        left: "enhanced_b0.0899",
        right: "enhanced_finger",
        caption: "Enhanced model: datum (left), finger-stopped string (right: η_F × 3 at \
                  the datum's pitch; T-SIM-3 expects more successes).",
    },
    Panel {
        stem: "variation_no_torsion",
        left: "enhanced_b0.0899",
        right: "enhanced_no_torsion",
        caption: "Enhanced model: datum (left), torsion suppressed (right).",
    },
];

/// The `rosin guettler` arguments of `d`, writing `dir/STEM.csv`.
fn argv(d: &Diagram, dir: &Path) -> Vec<String> {
    let beta = d.beta.to_string();
    let mut v: Vec<String> = vec!["rosin".into()];
    v.extend(DATUM.iter().map(|a| a.to_string()));
    if d.torsion {
        v.push("--torsion".into());
    }
    v.extend(
        [
            "--body",
            d.body,
            "--friction",
            d.friction,
            "--beta",
            &beta,
            "--accel",
            ACCEL,
            "--force",
            FORCE,
        ]
        .map(String::from),
    );
    v.extend(d.extra.iter().map(|a| a.to_string()));
    v.push(format!(
        "--csv={}",
        dir.join(format!("{}.csv", d.stem)).display()
    ));
    v
}

#[derive(Debug, Parser)]
struct Cli {
    #[command(flatten)]
    args: GuettlerArgs,
}

/// Compute every diagram (resuming CSVs already there) and draw the panels into
/// `dir` (also in each format of `also`, extensions such as `"svg"`, beside each PNG);
/// returns the README section.
pub fn run(dir: &Path, also: &[&str]) -> Result<String> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create `{}`", dir.display()))?;
    let mut readme = String::from(
        "# Guettler gallery\n\n\
         Guettler diagrams (docs/physics.md §5.5, §6.2: a transient from rest at constant bow \
         force and acceleration; colour = periods until Helmholtz motion, capped at 25; \
         black = none in 0.25 s) of the cello D3 string, open, on the `cello` body with \
         stiffness and torsion, β = 0.0899 unless stated, 40 × 40 cells. Left/right as in \
         the seed figures. Regenerated (and resumed) by `cargo xtask figures`; each \
         diagram is one `rosin guettler` run:\n\n",
    );
    for d in DIAGRAMS {
        let args = argv(d, dir);
        let cli = Cli::try_parse_from(&args).with_context(|| format!("gallery {}", d.stem))?;
        let prepared = cli.args.prepare()?;
        let started = std::time::Instant::now();
        let rows = crate::io::study::compute(
            &prepared,
            rosin::study::sweep::Shard::ALL,
            0,
            &cli.args.run.csv,
        )?;
        println!(
            "gallery {}: {} cells in {:.1} s",
            d.stem,
            rows.len(),
            started.elapsed().as_secs_f64()
        );
        readme.push_str(&format!(
            "- `{}`: `rosin guettler {}`\n",
            d.stem,
            args[1..].join(" ")
        ));
    }
    readme.push('\n');
    for p in PANELS {
        let map = |stem: &str| GuettlerMap::from_csv(&dir.join(format!("{stem}.csv")));
        let png = dir.join(format!("{}.png", p.stem));
        let (left, right) = (map(p.left)?, map(p.right)?);
        draw_guettler(&png, &left, Some(&right))?;
        for ext in also {
            draw_guettler(&png.with_extension(ext), &left, Some(&right))?;
        }
        readme.push_str(&format!(
            "## {}\n\n![{}]({}.png)\n\n{} Data: [`{}.csv`]({}.csv), [`{}.csv`]({}.csv).\n\n",
            p.stem, p.stem, p.stem, p.caption, p.left, p.left, p.right, p.right
        ));
    }
    Ok(readme)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every panel names computed diagrams, and every diagram's command parses.
    #[test]
    fn panels_and_commands_are_consistent() {
        for p in PANELS {
            for stem in [p.left, p.right] {
                assert!(
                    DIAGRAMS.iter().any(|d| d.stem == stem),
                    "{}: {stem}",
                    p.stem
                );
            }
        }
        let dir = std::env::temp_dir();
        for d in DIAGRAMS {
            let cli = Cli::try_parse_from(argv(d, &dir)).unwrap();
            let a = &cli.args;
            assert_eq!(a.beta, d.beta);
            assert_eq!(
                a.instrument.torsion,
                d.stem != "enhanced_no_torsion",
                "{}",
                d.stem
            );
            assert_eq!(a.instrument.body == "rigid", d.stem == "enhanced_rigid");
        }
    }
}
