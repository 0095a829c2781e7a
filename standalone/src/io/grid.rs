//! Grid values as the study CSVs print them: with the precision of the grid, so that a
//! `0.5:12:24` axis prints `0.5,1,1.5,…` and a `0.1:3.0:50` axis `0.1,0.159,0.218,…`
//! rather than the float noise of `lo + i·step` (`0.15918367346938775`), and never a
//! rounding that merges two points.
//!
//! The rule (docs/research-cli.md, "Study CSV files"): each point is printed with the
//! fewest decimals that keep it within 1/100 of the spacing to its nearest neighbour on
//! its axis (at most 17; the shortest exact form when that is shorter), so the printed
//! points are distinct, in order, and name their cell unambiguously. A one-point axis is
//! printed exactly. The exact values follow from the axis in the metadata sidecar.

use std::collections::HashMap;

/// Fraction of the spacing to the nearest neighbour a printed point may be off by.
pub const LABEL_TOLERANCE: f64 = 0.01;

/// The labels of one axis's points, by the point's bits.
#[derive(Debug, Clone, Default)]
pub struct AxisLabels(HashMap<u64, String>);

impl AxisLabels {
    /// The labels of `points` (any order; repeats share a label).
    pub fn new(points: &[f64]) -> Self {
        let mut sorted: Vec<f64> = points.iter().copied().filter(|x| x.is_finite()).collect();
        sorted.sort_by(f64::total_cmp);
        sorted.dedup();
        let mut map = HashMap::with_capacity(sorted.len());
        for (i, &x) in sorted.iter().enumerate() {
            let below = i.checked_sub(1).map(|j| x - sorted[j]);
            let above = sorted.get(i + 1).map(|&y| y - x);
            let gap = match (below, above) {
                (Some(a), Some(b)) => a.min(b),
                (Some(a), None) | (None, Some(a)) => a,
                (None, None) => 0.0,
            };
            map.insert(x.to_bits(), label(x, LABEL_TOLERANCE * gap));
        }
        Self(map)
    }

    /// The label of `x`, a point of the axis (the shortest exact form for any other value).
    pub fn get(&self, x: f64) -> String {
        self.0
            .get(&x.to_bits())
            .cloned()
            .unwrap_or_else(|| format!("{x}"))
    }
}

/// `x` with the fewest decimals within `tolerance` of it (trailing zeros trimmed), or its
/// shortest exact form when that is no longer.
pub fn label(x: f64, tolerance: f64) -> String {
    let exact = format!("{x}");
    if x == 0.0 {
        return "0".to_owned();
    }
    for decimals in 0..=17 {
        let s = format!("{x:.decimals$}");
        let close = s.parse::<f64>().is_ok_and(|y| (y - x).abs() <= tolerance);
        if close {
            let s = if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.').to_owned()
            } else {
                s
            };
            let s = if s == "-0" { "0".to_owned() } else { s };
            return if s.len() <= exact.len() { s } else { exact };
        }
    }
    exact
}

#[cfg(test)]
mod tests {
    use super::*;
    use rosin::study::sweep::RangeSpec;

    fn labels(spec: &str, log: bool) -> Vec<String> {
        let r = RangeSpec::parse(spec).unwrap();
        let pts = if log { r.log() } else { r.linear() }.unwrap();
        let l = AxisLabels::new(&pts);
        pts.iter().map(|&x| l.get(x)).collect()
    }

    /// A grid of halves prints halves; float noise is gone; no two points merge.
    #[test]
    fn labels_have_the_precision_of_the_grid() {
        let half = labels("0.5:12:24", false);
        assert_eq!(&half[..4], ["0.5", "1", "1.5", "2"]);
        assert_eq!(half.last().unwrap(), "12");
        let g = labels("0.1:3.0:50", false);
        assert_eq!(&g[..3], ["0.1", "0.159", "0.218"]);
        assert_eq!(g.last().unwrap(), "3");
        for (spec, log) in [
            ("0.1:3.0:50", false),
            ("0.1:2:4", false),
            ("0.016:0.19:20", true),
            ("0.05:11:30", true),
            ("1:1.0000001:3", false),
        ] {
            let pts = {
                let r = RangeSpec::parse(spec).unwrap();
                if log { r.log() } else { r.linear() }.unwrap()
            };
            let l = labels(spec, log);
            let parsed: Vec<f64> = l.iter().map(|s| s.parse().unwrap()).collect();
            // Distinct and in order.
            assert!(parsed.windows(2).all(|w| w[0] < w[1]), "{spec}: {l:?}");
            // Within 1/100 of the nearest spacing of the true point.
            for (i, (&x, &y)) in pts.iter().zip(&parsed).enumerate() {
                let gap = [
                    i.checked_sub(1).map(|j| x - pts[j]),
                    pts.get(i + 1).map(|z| z - x),
                ]
                .into_iter()
                .flatten()
                .fold(f64::INFINITY, f64::min);
                assert!((x - y).abs() <= 0.01 * gap, "{spec}: {x} printed {y}");
            }
            // Not the 17 digits of the float.
            assert!(l.iter().all(|s| s.len() <= 12), "{spec}: {l:?}");
        }
        // A one-point axis prints exactly.
        assert_eq!(AxisLabels::new(&[0.0899]).get(0.0899), "0.0899");
        assert_eq!(label(0.0, 1.0), "0");
        assert_eq!(label(-0.04, 0.1), "0");
    }
}
