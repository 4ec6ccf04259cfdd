//! Axis ranges and tick labels.
//!
//! Each axis spans its finite data with a 5 % margin on each side ([`padded_range`]); tick
//! labels of one axis share a number of decimals ([`TickFormat`]).

use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;

/// Relative margin added on each side of the data range.
pub(super) const RANGE_MARGIN: f64 = 0.05;

/// Running min/max of finite values.
#[derive(Default)]
pub(super) struct Extent(Option<(f64, f64)>);

impl Extent {
    /// Widens the extent to include `v` (a finite value).
    pub(super) fn add(&mut self, v: f64) {
        self.0 = Some(match self.0 {
            None => (v, v),
            Some((lo, hi)) => (lo.min(v), hi.max(v)),
        });
    }

    /// Range with a small margin ([`padded_range`]); `None` when nothing was added.
    pub(super) fn padded(&self) -> Option<(f64, f64)> {
        let (lo, hi) = self.0?;
        Some(padded_range(lo, hi))
    }
}

/// `[lo, hi]` widened by [`RANGE_MARGIN`] of its span on each side. A degenerate range
/// (span below 1e-12 of the magnitude) is widened by [`RANGE_MARGIN`] of the magnitude, or
/// to `[-1, 1]` around zero; a widening that would overflow is skipped.
pub(super) fn padded_range(lo: f64, hi: f64) -> (f64, f64) {
    let span = hi - lo;
    if !span.is_finite() {
        return (lo, hi);
    }
    let scale = lo.abs().max(hi.abs());
    if span <= scale * 1e-12 || span == 0.0 {
        let half = if scale > 0.0 {
            scale * RANGE_MARGIN
        } else {
            1.0
        };
        return (lo - half, hi + half);
    }
    let m = span * RANGE_MARGIN;
    let (a, b) = (lo - m, hi + m);
    if a.is_finite() && b.is_finite() {
        (a, b)
    } else {
        (lo, hi)
    }
}

/// Tick label formatting with the same number of decimals for every tick of
/// an axis (e.g. `0.10 0.15 0.20`, `22000 24000`), or scientific notation
/// for very large or very small magnitudes.
pub(super) struct TickFormat {
    decimals: usize,
    scientific: bool,
}

impl TickFormat {
    /// Inspects the ticks plotters will draw for `range` with `n` labels.
    pub(super) fn new(range: (f64, f64), n: usize) -> Self {
        let ticks = RangedCoordf64::from(range.0..range.1).key_points(n);
        let mag = range.0.abs().max(range.1.abs());
        let scientific = mag >= 1e6 || (mag < 1e-3 && mag > 0.0);
        let tol = (range.1 - range.0).abs() * 1e-6;
        let decimals = ticks
            .iter()
            .map(|&v| {
                (0..=9)
                    .find(|&d| {
                        let p = 10f64.powi(d);
                        ((v * p).round() / p - v).abs() <= tol
                    })
                    .unwrap_or(9) as usize
            })
            .max()
            .unwrap_or(0);
        Self {
            decimals,
            scientific,
        }
    }

    /// The label of tick value `v`.
    pub(super) fn format(&self, v: f64) -> String {
        if self.scientific {
            return format!("{v:e}");
        }
        let s = format!("{v:.*}", self.decimals);
        // Avoid "-0" / "-0.00" from rounding.
        if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
            s[1..].to_string()
        } else {
            s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padded_range_adds_the_margin() {
        // Closed form: 5 % of the span on each side; 5 % of the magnitude for a point;
        // [-1, 1] around zero. Tolerance: a few ulps of the operands.
        let close = |a: (f64, f64), b: (f64, f64)| {
            (a.0 - b.0).abs() <= 1e-12 * b.0.abs().max(1.0)
                && (a.1 - b.1).abs() <= 1e-12 * b.1.abs().max(1.0)
        };
        assert!(close(padded_range(0.0, 10.0), (-0.5, 10.5)));
        assert!(close(padded_range(-3.0, -1.0), (-3.1, -0.9)));
        assert!(close(padded_range(3.0, 3.0), (2.85, 3.15)));
        assert!(close(padded_range(-2e4, -2e4), (-21_000.0, -19_000.0)));
        assert_eq!(padded_range(0.0, 0.0), (-1.0, 1.0));
        // A widening past f64::MAX is skipped rather than giving infinities.
        assert_eq!(padded_range(-f64::MAX, f64::MAX), (-f64::MAX, f64::MAX));
        let mut e = Extent::default();
        assert_eq!(e.padded(), None);
        for v in [4.0, -6.0, 2.0] {
            e.add(v);
        }
        assert!(close(e.padded().unwrap(), (-6.5, 4.5)));
    }

    #[test]
    fn tick_labels_share_their_decimals_and_read_back() {
        for (range, n) in [
            ((0.095, 0.205), 5),
            ((21_900.0, 24_100.0), 5),
            ((-1.3, 5.3), 8),
            ((3.9, 8.1), 11),
            ((0.0, 0.0125), 4),
        ] {
            let fmt = TickFormat::new(range, n);
            let ticks = RangedCoordf64::from(range.0..range.1).key_points(n);
            assert!(ticks.len() >= 2, "{range:?}");
            let labels: Vec<String> = ticks.iter().map(|&v| fmt.format(v)).collect();
            let decimals = |s: &str| s.split_once('.').map_or(0, |(_, d)| d.len());
            assert!(
                labels.iter().all(|l| decimals(l) == decimals(&labels[0])),
                "{range:?}: {labels:?}"
            );
            // Each label reads back to its tick within a millionth of the axis span.
            for (l, &v) in labels.iter().zip(&ticks) {
                let back: f64 = l.parse().unwrap();
                assert!((back - v).abs() <= 1e-6 * (range.1 - range.0), "{l} vs {v}");
            }
        }
        // Whole thousands need no decimals; 0.05 steps need two.
        let fmt = TickFormat::new((21_900.0, 24_100.0), 5);
        assert_eq!(fmt.format(22_000.0), "22000");
        let fmt = TickFormat::new((0.095, 0.205), 5);
        assert_eq!(fmt.format(0.1), "0.10");
    }

    #[test]
    fn tick_labels_switch_to_scientific_and_drop_negative_zero() {
        // Magnitudes ≥ 1e6 or < 1e-3 are written in scientific notation.
        assert_eq!(TickFormat::new((0.0, 2e6), 5).format(1.5e6), "1.5e6");
        assert_eq!(TickFormat::new((0.0, 5e-4), 5).format(2.5e-4), "2.5e-4");
        // A tick at −1e−17 (round-off of 0) is labelled "0.0", not "-0.0".
        let fmt = TickFormat::new((-1.0, 1.0), 5);
        assert_eq!(fmt.format(-1e-17), "0.0");
        assert_eq!(fmt.format(-0.5), "-0.5");
    }
}
