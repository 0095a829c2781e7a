//! The simulation studies' figures: Guettler maps in the style of `[S0]` (colour =
//! transient length capped at 25 periods, black = no Helmholtz motion) and Schelleng
//! diagrams with the Eq. 4, 5 and 11 lines (docs/physics.md §6.3, §6.4): the data read
//! back from the study CSVs here, the drawing (PNG, SVG or PDF, `plots` feature) in
//! [`crate::plot::draw::maps`].

use crate::io::study::{Record, read_csv};
use crate::plot::RGBColor;
#[cfg(feature = "plots")]
use crate::{io::output::PendingFile, plot::Format};
use anyhow::{Result, anyhow};
use rosin::analysis::motion::MotionClass;
use rosin::study::schelleng::SchellengStudy;
use std::path::Path;

/// Transient lengths at or above this many periods get the last colour (`[SEC]`, §6.3).
pub const TRANSIENT_CAP_PERIODS: f64 = 25.0;

/// Sawtoothness colour range (values outside are clipped).
pub const SAWTOOTHNESS_RANGE: (f64, f64) = (0.5, 1.5);

/// Viridis (perceptually ordered, `[SEC]` §6.3) at `t` ∈ [0, 1]: linear interpolation of 9
/// anchor colours of matplotlib's table.
pub fn viridis(t: f64) -> RGBColor {
    const V: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (V.len() - 1) as f64;
    let i = (x.floor() as usize).min(V.len() - 2);
    let f = x - i as f64;
    let lerp = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    RGBColor(
        lerp(V[i].0, V[i + 1].0),
        lerp(V[i].1, V[i + 1].1),
        lerp(V[i].2, V[i + 1].2),
    )
}

/// A Guettler CSV read back for plotting.
#[derive(Debug, Clone)]
pub struct GuettlerMap {
    /// Panel title (friction model, β, string, body and the options off the datum).
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// Cells: (x, force, transient length or None for no Helmholtz).
    pub cells: Vec<(f64, f64, Option<f64>)>,
}

impl GuettlerMap {
    /// Read a `rosin guettler` CSV.
    pub fn from_csv(path: &Path) -> Result<Self> {
        let (meta, header, rows) = read_csv(path)?;
        if meta.kind != "guettler" {
            return Err(anyhow!(
                "`{}` is a {} study, not a Guettler diagram",
                path.display(),
                meta.kind
            ));
        }
        let get = |k: &str| {
            meta.params
                .iter()
                .find(|(a, _)| a == k)
                .map(|(_, v)| v.as_str())
                .unwrap_or("?")
        };
        let mut title = format!(
            "{}, β = {}, {} {}",
            get("friction"),
            get("beta"),
            get("string"),
            get("body")
        );
        // The options that differ from the datum ([S0] §B variations).
        for (key, datum, label) in [
            ("torsion", "", "torsion"),
            ("contact-law", "coulomb", "contact"),
            ("contact-area-scale", "1", "area ×"),
            ("aspect-ratio", "1", "ellipse"),
            ("rosin-thickness-m", "0.000001", "δ (m)"),
            ("finger-stopped", "false", "finger-stopped"),
        ] {
            let v = get(key);
            if v != "?" && v != datum {
                title.push_str(&match key {
                    "torsion" | "finger-stopped" => format!(", {label}"),
                    "contact-area-scale" => format!(", {label}{v}"),
                    "aspect-ratio" => format!(", {label} {v}:1"),
                    _ => format!(", {label} {v}"),
                });
            }
        }
        let x_label = if header.first().is_some_and(|h| h == "bow_speed_mps") {
            "bow speed (m/s)"
        } else {
            "bow acceleration (m/s²)"
        };
        let mut cells = Vec::new();
        for (_, f) in rows {
            if f.len() != 4 {
                continue;
            }
            let (Ok(x), Ok(y)) = (f[0].parse::<f64>(), f[1].parse::<f64>()) else {
                continue;
            };
            let t = if f[2] == MotionClass::Helmholtz.name() {
                f[3].parse::<f64>().ok()
            } else {
                None
            };
            cells.push((x, y, t));
        }
        Ok(Self {
            title,
            x_label: x_label.to_owned(),
            cells,
        })
    }
}

/// One parsed Schelleng row.
pub(crate) struct Point {
    pub f0_hz: f64,
    pub beta: f64,
    pub force_n: f64,
    pub class: MotionClass,
    pub sawtoothness: Option<f64>,
}

pub(crate) fn parse_schelleng(rows: &[Record]) -> Vec<Point> {
    rows.iter()
        .filter_map(|f| {
            if f.len() != 5 {
                return None;
            }
            Some(Point {
                f0_hz: f[0].parse().ok()?,
                beta: f[1].parse().ok()?,
                force_n: f[2].parse().ok()?,
                class: MotionClass::by_name(&f[3])?,
                sawtoothness: f[4].parse().ok(),
            })
        })
        .collect()
}

/// Draw one or two Guettler maps side by side (the seed's left/right layout) into `path`
/// (PNG, SVG or PDF by its extension), written to a temporary beside it and renamed.
pub fn draw_guettler(path: &Path, left: &GuettlerMap, right: Option<&GuettlerMap>) -> Result<()> {
    crate::plot::check("the figure", Some(path))?;
    #[cfg(feature = "plots")]
    {
        let pending = PendingFile::reserve(path)?;
        let temp = pending.temp_path().expect("fresh");
        crate::plot::draw::maps::guettler(temp, Format::of("the figure", path)?, left, right)?;
        pending.commit_path()?;
    }
    #[cfg(not(feature = "plots"))]
    let _ = (left, right);
    Ok(())
}

/// Draw a Schelleng diagram per note (log β × log F_b) of the study's `rows` into `path`
/// (PNG, SVG or PDF by its extension; a temporary beside it, renamed): Helmholtz points coloured by sawtoothness, other classes
/// as small grey points, with Eq. 4 (blue), Eq. 5 (red) and Eq. 11 (black) from
/// [`SchellengStudy::limits`].
pub fn draw_schelleng(path: &Path, study: &SchellengStudy, rows: &[Record]) -> Result<()> {
    crate::plot::check("the figure", Some(path))?;
    let points = parse_schelleng(rows);
    if points.is_empty() {
        return Err(anyhow!("nothing to plot: no rows"));
    }
    #[cfg(feature = "plots")]
    {
        let pending = PendingFile::reserve(path)?;
        let temp = pending.temp_path().expect("fresh");
        let format = Format::of("the figure", path)?;
        crate::plot::draw::maps::schelleng(temp, format, study, &points)?;
        pending.commit_path()?;
    }
    #[cfg(not(feature = "plots"))]
    let _ = study;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), RGBColor(68, 1, 84));
        // Perceptually ordered: luminance increases monotonically.
        let lum = |c: RGBColor| 0.2126 * c.0 as f64 + 0.7152 * c.1 as f64 + 0.0722 * c.2 as f64;
        for i in 0..100 {
            assert!(lum(viridis((i + 1) as f64 / 100.0)) >= lum(viridis(i as f64 / 100.0)) - 0.5);
        }
    }
}
