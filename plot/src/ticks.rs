//! Axis ranges and tick labels.
//!
//! Each axis spans its finite data with a 5 % margin on each side ([`padded_range`]); tick
//! labels of one linear axis share a number of decimals ([`TickFormat`]); a log axis is
//! labelled at powers of ten ([`log_ticks`]).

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

/// Ticks of a log10 axis, at positions in log10 units.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct LogTicks {
    /// Labelled ticks (bold grid lines): position and label.
    pub(super) major: Vec<(f64, String)>,
    /// Unlabelled light grid lines.
    pub(super) minor: Vec<f64>,
}

impl LogTicks {
    /// The label of the major tick at `pos` (empty if there is none).
    pub(super) fn label(&self, pos: f64) -> String {
        self.major
            .iter()
            .find(|(p, _)| (p - pos).abs() <= 1e-9 * p.abs().max(1.0))
            .map(|(_, l)| l.clone())
            .unwrap_or_default()
    }
}

/// A decade needs this many pixels to get light grid lines at 2…9 × 10ⁿ.
const MINOR_DECADE_PX: f64 = 40.0;

/// Tolerance, in decades, for a tick on the range's ends.
const LOG_EPS: f64 = 1e-9;

/// Ticks for a log10 axis over `range` (log10 units, `range.0 < range.1`) with at most
/// `max_labels` labels where possible and `px_per_decade` pixels per decade.
///
/// - Two or more powers of ten in range: every `step`-th decade is labelled (`1e-3`, `1e2`),
///   `step` the first of 1, 2, 3, 5, 10, 20, 30, 50, … that keeps the labels within
///   `max_labels` (and at least two); the other decades are light grid lines, or with
///   `step` 1 and decades of at least [`MINOR_DECADE_PX`], the 2…9 × 10ⁿ.
/// - Fewer: the densest of the mantissa sets {1, 3}, {1, 2, 5}, {1, …, 9} that gives two to
///   `max_labels` ticks (or the first giving two), labelled `2e-1`, `5e-1`; the remaining
///   1…9 × 10ⁿ are light grid lines.
/// - Fewer than two even then (less than a factor ≈ 1.3): ordinary decimal ticks of the
///   values, labelled by [`TickFormat`] (`2.2`, or `2.2e-5` below 1 or from 10 on).
pub(super) fn log_ticks(range: (f64, f64), max_labels: usize, px_per_decade: f64) -> LogTicks {
    let (lo, hi) = range;
    let max_labels = max_labels.max(2);
    let d_lo = (lo - LOG_EPS).ceil() as i64;
    let d_hi = (hi + LOG_EPS).floor() as i64;
    let decade_label = |d: i64| format!("1e{d}");

    if d_hi - d_lo + 1 >= 2 {
        let count_for = |step: i64| (d_lo..=d_hi).filter(|d| d.rem_euclid(step) == 0).count();
        let steps = (0..4).flat_map(|e| [1, 2, 3, 5].map(|m| m * 10i64.pow(e)));
        let (mut step, mut prev) = (1, 1);
        for s in steps {
            step = s;
            let n = count_for(s);
            if n <= max_labels {
                if n < 2 {
                    step = prev;
                }
                break;
            }
            prev = s;
        }
        let major: Vec<(f64, String)> = (d_lo..=d_hi)
            .filter(|d| d.rem_euclid(step) == 0)
            .map(|d| (d as f64, decade_label(d)))
            .collect();
        let minor = if step > 1 {
            (d_lo..=d_hi)
                .filter(|d| d.rem_euclid(step) != 0)
                .map(|d| d as f64)
                .collect()
        } else if px_per_decade >= MINOR_DECADE_PX {
            mantissa_positions(lo, hi, &[2, 3, 4, 5, 6, 7, 8, 9])
                .into_iter()
                .map(|(p, _, _)| p)
                .collect()
        } else {
            Vec::new()
        };
        return LogTicks { major, minor };
    }

    const SETS: [&[u8]; 3] = [&[1, 3], &[1, 2, 5], &[1, 2, 3, 4, 5, 6, 7, 8, 9]];
    let candidates: Vec<Vec<(f64, u8, i64)>> = SETS
        .iter()
        .map(|set| mantissa_positions(lo, hi, set))
        .collect();
    let chosen = candidates
        .iter()
        .rev()
        .find(|c| c.len() >= 2 && c.len() <= max_labels)
        .or_else(|| candidates.iter().find(|c| c.len() >= 2));
    if let Some(c) = chosen {
        let major: Vec<(f64, String)> =
            c.iter().map(|&(p, m, d)| (p, format!("{m}e{d}"))).collect();
        let minor = mantissa_positions(lo, hi, SETS[2])
            .into_iter()
            .map(|(p, _, _)| p)
            .filter(|p| !major.iter().any(|(q, _)| (q - p).abs() < LOG_EPS))
            .collect();
        return LogTicks { major, minor };
    }

    // Less than a factor ≈ 1.3 (e.g. 2.1 … 2.6): decimal ticks of the values themselves,
    // found on the values scaled by 10^-d into [1, 13) (so that they work at 1e-300 too)
    // and labelled `2.2e-5` (or `2.2` for d = 0).
    let d = lo.floor();
    let values = (10f64.powf(lo - d), 10f64.powf(hi - d));
    // plotters may give a single tick at `max_labels` (3.5 on 3.16 … 3.80 at three):
    // the fewest labels from `max_labels` on that make two.
    let n = (max_labels..4 * max_labels)
        .find(|&n| RangedCoordf64::from(values.0..values.1).key_points(n).len() >= 2)
        .unwrap_or(4 * max_labels);
    let fmt = TickFormat::new(values, n);
    let major = RangedCoordf64::from(values.0..values.1)
        .key_points(n)
        .into_iter()
        .filter(|&v| v > 0.0)
        .map(|v| {
            let label = if d == 0.0 {
                fmt.format(v)
            } else {
                format!("{}e{d}", fmt.format(v))
            };
            (v.log10() + d, label)
        })
        .collect();
    LogTicks {
        major,
        minor: Vec::new(),
    }
}

/// The positions `log10(m × 10^d)` within `[lo, hi]` (log10 units) for the mantissas `m`
/// in `set`, in increasing order, with their mantissa and exponent.
fn mantissa_positions(lo: f64, hi: f64, set: &[u8]) -> Vec<(f64, u8, i64)> {
    let mut out = Vec::new();
    for d in (lo.floor() as i64 - 1)..=(hi.ceil() as i64) {
        for &m in set {
            let p = d as f64 + f64::from(m).log10();
            if p >= lo - LOG_EPS && p <= hi + LOG_EPS {
                out.push((p, m, d));
            }
        }
    }
    out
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

    /// The labels of `t`'s major ticks, and a check that each reads back to its position:
    /// `label.parse()` = 10^position within 1e-9 relative.
    fn labels_read_back(t: &LogTicks) -> Vec<String> {
        for (p, l) in &t.major {
            let v: f64 = l.parse().unwrap_or_else(|_| panic!("label {l:?}"));
            assert!((v.log10() - p).abs() < 1e-9, "{l} at {p}");
        }
        t.major.iter().map(|m| m.1.clone()).collect()
    }

    #[test]
    fn log_ticks_at_powers_of_ten() {
        // 1 … 100 padded by 5 % of 2 decades: -0.1 … 2.1 (0.79 … 126); 150 px per decade
        // gets the 2…9 × 10ⁿ in range as light lines: 0.8, 0.9, 2 … 9, 20 … 90 (18).
        let t = log_ticks((-0.1, 2.1), 5, 150.0);
        assert_eq!(labels_read_back(&t), ["1e0", "1e1", "1e2"]);
        assert_eq!(t.minor.len(), 18);
        assert!((t.minor[0] - 0.8f64.log10()).abs() < 1e-12);
        assert_eq!(t.label(1.0), "1e1");
        assert_eq!(t.label(0.5), "");
        // Short decades (20 px): no light lines at 2…9 × 10ⁿ.
        assert!(log_ticks((-0.1, 2.1), 5, 20.0).minor.is_empty());

        // 30 decades (1e-20 … 1e10 and 5 %), at most 4 labels: every 10th decade, the other
        // 29 decades as light lines.
        let t = log_ticks((-21.5, 11.5), 4, 5.0);
        assert_eq!(labels_read_back(&t), ["1e-20", "1e-10", "1e0", "1e10"]);
        assert_eq!(t.minor.len(), 29);
        assert!(t.minor.iter().all(|p| p.fract() == 0.0));
        // 12 decades and at most 5 labels: every 3rd (the step 2 would give 6).
        let t = log_ticks((-6.2, 5.2), 5, 20.0);
        assert_eq!(labels_read_back(&t), ["1e-6", "1e-3", "1e0", "1e3"]);
    }

    #[test]
    fn log_ticks_below_two_decades_still_label_two() {
        // 0.3 … 2.5 (one power of ten in range): the 1-2-5 set, 0.5, 1, 2.
        let t = log_ticks((0.3f64.log10(), 2.5f64.log10()), 5, 200.0);
        assert_eq!(labels_read_back(&t), ["5e-1", "1e0", "2e0"]);
        // …and the other mantissas 3, 4, 6, 7, 8, 9 × 10⁻¹ as light lines.
        assert_eq!(t.minor.len(), 6);
        // With room for nine labels, 2 … 7 gets every mantissa 2, 3, …, 7.
        let t = log_ticks((2f64.log10(), 7f64.log10()), 9, 300.0);
        assert_eq!(
            labels_read_back(&t),
            ["2e0", "3e0", "4e0", "5e0", "6e0", "7e0"]
        );
        // With room for three: {1, …, 9} gives six, {1, 2, 5} two (2, 5); {1, 3} would give
        // one (3), too few.
        let t = log_ticks((2f64.log10(), 7f64.log10()), 3, 300.0);
        assert_eq!(labels_read_back(&t), ["2e0", "5e0"]);
        // 2.1 … 2.6 holds no mantissa pair at all: decimal ticks, as on a linear axis.
        let t = log_ticks((2.1f64.log10(), 2.6f64.log10()), 5, 300.0);
        let labels = labels_read_back(&t);
        assert!(labels.len() >= 2, "{labels:?}");
        assert!(labels.iter().all(|l| !l.contains('e')), "{labels:?}");
        assert!(t.minor.is_empty());
        // The same at 1e-300: 2.1e-300 … 2.6e-300, labelled `2.2e-300` etc.
        let t = log_ticks((2.1f64.log10() - 300.0, 2.6f64.log10() - 300.0), 5, 300.0);
        let labels = labels_read_back(&t);
        assert!(labels.len() >= 2, "{labels:?}");
        assert!(labels.iter().all(|l| l.ends_with("e-300")), "{labels:?}");
    }

    #[test]
    fn log_ticks_always_give_two_labels_in_range() {
        // Ranges from a hundredth of a decade to 300 decades, at 3 … 11 labels.
        for lo in [-300.0, -12.3, -1.0, -0.02, 0.0, 0.7, 5.5] {
            for span in [0.01, 0.08, 0.3, 0.9, 1.0, 1.7, 2.0, 4.4, 9.0, 30.0, 300.0] {
                for n in [3, 5, 11] {
                    let t = log_ticks((lo, lo + span), n, 1000.0 / span);
                    labels_read_back(&t);
                    assert!(t.major.len() >= 2, "{lo} + {span}, {n}: {t:?}");
                    assert!(
                        t.major
                            .iter()
                            .all(|m| m.0 >= lo - 1e-9 && m.0 <= lo + span + 1e-9),
                        "{lo} + {span}: {t:?}"
                    );
                    assert!(t.major.len() <= n.max(3) + 3, "{lo} + {span}, {n}: {t:?}");
                }
            }
        }
    }
}
