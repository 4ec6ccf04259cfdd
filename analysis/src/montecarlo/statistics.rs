//! A campaign's statistics in memory that does not grow with the number of runs: the
//! success count and its Wilson interval, exact percentiles, the worst runs and the
//! histograms, computed in a few passes over the runs (a slice, or `runs.csv` read line by
//! line: [`RunSource`]).
//!
//! **Exact percentiles without sorting every value.** A percentile p of n values is the
//! "type 7" interpolation x₍ₗ₎ + (h − l)(x₍ᵤ₎ − x₍ₗ₎) between the order statistics l = ⌊h⌋
//! and u = ⌈h⌉ of h = (n − 1)p ([`super::percentile`]). Each order statistic is found by a
//! radix selection on the 64-bit key that orders doubles as [`f64::total_cmp`] does: a
//! pass counts the keys by their next 16 bits among those that share the prefix found so
//! far, which fixes 16 more bits of the wanted key; once at most [`COLLECT_AT_MOST`] values
//! share the prefix, one pass collects and sorts them. Memory: 2¹⁶ counters per distinct
//! prefix (at most 7 per quantity), or that many values; typically 2–3 passes. The result is
//! the same double as sorting all values (tested against the sort).

use super::{wilson_interval, CampaignSummary, RunResult, Spread};
use crate::error::AnalysisError;
use std::collections::BTreeMap;

/// Values that share a key prefix up to which they are collected and sorted rather than
/// counted by the next 16 bits.
pub const COLLECT_AT_MOST: usize = 1 << 14;

/// Bins of the campaign histograms (the figures of `montecarlo --out` and the report).
pub const HISTOGRAM_BINS: usize = 30;

/// The most runs shown as the worst.
const WORST: usize = 5;

/// Runs that can be read more than once, in any order (the statistics do not depend on
/// it): a slice in memory, or a `runs.csv` ([`super::RunsCsv`]).
pub trait RunSource {
    /// Calls `each` with every run, in the source's order.
    fn for_each_run(&self, each: &mut dyn FnMut(&RunResult)) -> Result<(), AnalysisError>;
}

impl RunSource for [RunResult] {
    fn for_each_run(&self, each: &mut dyn FnMut(&RunResult)) -> Result<(), AnalysisError> {
        self.iter().for_each(each);
        Ok(())
    }
}

/// `(bin centres, counts)` of a quantity in equal bins over the range of its finite values
/// (empty when it has none): bin k holds ⌊(x − lo)/w⌋ = k, the largest value in the last.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Histogram {
    /// Bin centres lo + (k + ½)w.
    pub centres: Vec<f64>,
    /// Values per bin.
    pub counts: Vec<f64>,
}

/// The histograms of a campaign's figures.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct CampaignHistograms {
    /// Each run's largest |q|, deg/s.
    pub max_abs_q_deg_s: Histogram,
    /// Each run's |final altitude error|, m.
    pub abs_final_altitude_error_m: Histogram,
}

/// A campaign's summary and the histograms of its figures.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignStatistics {
    /// Success, percentiles, the worst runs.
    pub summary: CampaignSummary,
    /// The histograms (empty with 0 bins).
    pub histograms: CampaignHistograms,
}

/// The summarised quantities of a run, in the order of [`CampaignSummary`]'s spreads.
fn quantities(r: &RunResult) -> [f64; 4] {
    [
        r.max_abs_q_deg_s,
        r.max_abs_q_after_window_deg_s,
        r.final_altitude_error_m.abs(),
        r.final_mach_error.abs(),
    ]
}

/// Quantities of [`quantities`] that have a histogram, with their slot in it.
const HISTOGRAMMED: [usize; 2] = [0, 2];

/// The key that orders doubles as `total_cmp` does, as an unsigned integer.
fn key(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | 1 << 63
    }
}

fn from_key(k: u64) -> f64 {
    f64::from_bits(if k >> 63 == 1 { k & !(1 << 63) } else { !k })
}

/// The worst-first order of [`CampaignSummary::worst`]: failures first, then by
/// |final altitude error| (largest first), then by index.
fn worst_first(a: &RunResult, b: &RunResult) -> std::cmp::Ordering {
    a.success
        .cmp(&b.success)
        .then(
            b.final_altitude_error_m
                .abs()
                .total_cmp(&a.final_altitude_error_m.abs()),
        )
        .then(a.index.cmp(&b.index))
}

/// Values of one quantity sharing the top `bits` bits `prefix` of their key.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Group {
    quantity: usize,
    bits: u32,
    prefix: u64,
}

impl Group {
    fn holds(&self, k: u64) -> bool {
        self.bits == 0 || k >> (64 - self.bits) == self.prefix
    }
    /// The next 16 bits of `k` below the prefix.
    fn digit(&self, k: u64) -> usize {
        ((k >> (48 - self.bits)) & 0xFFFF) as usize
    }
}

/// What a pass does for a group.
enum Tally {
    Count(Vec<u32>),
    Collect(Vec<f64>),
}

/// An order statistic being looked for: the `rank`-th (0-based) of the values in `group`,
/// of which there are `count`.
#[derive(Debug, Clone, Copy)]
struct Wanted {
    group: Group,
    rank: u64,
    count: u64,
}

/// The statistics of `runs`, with histograms of `bins` bins (0: none).
pub fn campaign_statistics(
    runs: &(impl RunSource + ?Sized),
    bins: usize,
) -> Result<CampaignStatistics, AnalysisError> {
    // Pass 1: counts, successes, the worst runs, the histograms' ranges and the first
    // 16 bits of every key.
    let mut n = 0usize;
    let mut successes = 0usize;
    let mut worst: Vec<RunResult> = Vec::with_capacity(WORST + 1);
    let mut range = [(f64::INFINITY, f64::NEG_INFINITY); 2];
    let mut first: Vec<Vec<u32>> = vec![vec![0; 1 << 16]; 4];
    runs.for_each_run(&mut |r| {
        n += 1;
        successes += usize::from(r.success);
        // Insert after the runs that are not after it (a stable sort's order), keep 5.
        let at = worst.partition_point(|w| worst_first(w, r) != std::cmp::Ordering::Greater);
        if at < WORST {
            worst.insert(at, r.clone());
            worst.truncate(WORST);
        }
        let q = quantities(r);
        for (slot, &i) in HISTOGRAMMED.iter().enumerate() {
            if q[i].is_finite() {
                range[slot] = (range[slot].0.min(q[i]), range[slot].1.max(q[i]));
            }
        }
        for (i, x) in q.into_iter().enumerate() {
            if x.is_finite() {
                first[i][(key(x) >> 48) as usize] += 1;
            }
        }
    })?;
    // A pass that does not see the runs of the first (a file changed meanwhile).
    let changed = || AnalysisError::refused("runs", "changed while they were summarised");
    let finite: Vec<u64> = first
        .iter()
        .map(|h| h.iter().map(|&c| u64::from(c)).sum())
        .collect();
    // The order statistics each spread needs, then where they fall in the first counts.
    let ranks = |m: u64| -> Vec<u64> {
        if m == 0 {
            return Vec::new();
        }
        let mut r: Vec<u64> = [0.05, 0.5, 0.95]
            .iter()
            .flat_map(|p| {
                let h = (m - 1) as f64 * p;
                [h.floor() as u64, h.ceil() as u64]
            })
            .chain([m - 1])
            .collect();
        r.sort_unstable();
        r.dedup();
        r
    };
    let mut found: BTreeMap<(usize, u64), f64> = BTreeMap::new();
    let mut wanted: Vec<((usize, u64), Wanted)> = Vec::new();
    for (i, h) in first.iter().enumerate() {
        let root = Group {
            quantity: i,
            bits: 0,
            prefix: 0,
        };
        for rank in ranks(finite[i]) {
            let w = descend(
                Wanted {
                    group: root,
                    rank,
                    count: finite[i],
                },
                h,
            )
            .ok_or_else(changed)?;
            wanted.push(((i, rank), w));
        }
    }
    drop(first);
    let mut counts: [Vec<f64>; 2] = [vec![0.0; bins], vec![0.0; bins]];
    let width = |(lo, hi): (f64, f64)| {
        if hi > lo {
            (hi - lo) / bins as f64
        } else {
            1.0
        }
    };
    let mut histograms_due = bins > 0 && range.iter().any(|r| r.0 <= r.1);
    // Further passes until every order statistic is known.
    while !wanted.is_empty() || histograms_due {
        let mut tallies: BTreeMap<Group, Tally> = BTreeMap::new();
        wanted.retain(|&(at, w)| {
            if w.group.bits == 64 {
                found.insert(at, from_key(w.group.prefix));
                return false;
            }
            tallies.entry(w.group).or_insert_with(|| {
                if w.count as usize <= COLLECT_AT_MOST {
                    Tally::Collect(Vec::with_capacity(w.count as usize))
                } else {
                    Tally::Count(vec![0; 1 << 16])
                }
            });
            true
        });
        if tallies.is_empty() && !histograms_due {
            break;
        }
        let mut by_quantity: [Vec<(Group, &mut Tally)>; 4] = Default::default();
        for (g, t) in tallies.iter_mut() {
            by_quantity[g.quantity].push((*g, t));
        }
        let count_bins = std::mem::take(&mut histograms_due);
        runs.for_each_run(&mut |r| {
            let q = quantities(r);
            for (i, x) in q.into_iter().enumerate() {
                if !x.is_finite() {
                    continue;
                }
                let k = key(x);
                for (g, t) in by_quantity[i].iter_mut() {
                    if g.holds(k) {
                        match t {
                            Tally::Count(c) => c[g.digit(k)] += 1,
                            Tally::Collect(v) => v.push(x),
                        }
                    }
                }
            }
            if count_bins {
                for (slot, &i) in HISTOGRAMMED.iter().enumerate() {
                    let x = q[i];
                    if x.is_finite() {
                        let b = (((x - range[slot].0) / width(range[slot])) as usize).min(bins - 1);
                        counts[slot][b] += 1.0;
                    }
                }
            }
        })?;
        drop(by_quantity);
        for t in tallies.values_mut() {
            if let Tally::Collect(v) = t {
                v.sort_by(f64::total_cmp);
            }
        }
        let mut next = Vec::with_capacity(wanted.len());
        for (at, w) in wanted {
            match &tallies[&w.group] {
                Tally::Collect(v) => {
                    found.insert(at, *v.get(w.rank as usize).ok_or_else(changed)?);
                }
                Tally::Count(c) => next.push((at, descend(w, c).ok_or_else(changed)?)),
            }
        }
        wanted = next;
    }
    let spread = |i: usize| {
        let m = finite[i];
        if m == 0 {
            return Spread {
                p5: f64::NAN,
                p50: f64::NAN,
                p95: f64::NAN,
                max: f64::NAN,
            };
        }
        let at = |r: u64| found[&(i, r)];
        let p = |p: f64| {
            let h = (m - 1) as f64 * p;
            let (lo, hi) = (h.floor() as u64, h.ceil() as u64);
            at(lo) + (h - lo as f64) * (at(hi) - at(lo))
        };
        Spread {
            p5: p(0.05),
            p50: p(0.5),
            p95: p(0.95),
            max: at(m - 1),
        }
    };
    let histogram = |slot: usize| {
        let (lo, hi) = range[slot];
        if bins == 0 || lo > hi {
            return Histogram::default();
        }
        let w = width((lo, hi));
        Histogram {
            centres: (0..bins).map(|b| lo + (b as f64 + 0.5) * w).collect(),
            counts: counts[slot].clone(),
        }
    };
    Ok(CampaignStatistics {
        summary: CampaignSummary {
            runs: n,
            successes,
            success_rate: if n == 0 {
                f64::NAN
            } else {
                successes as f64 / n as f64
            },
            success_interval_95: wilson_interval(successes, n),
            max_abs_q_deg_s: spread(0),
            max_abs_q_after_window_deg_s: spread(1),
            abs_final_altitude_error_m: spread(2),
            abs_final_mach_error: spread(3),
            worst,
        },
        histograms: CampaignHistograms {
            max_abs_q_deg_s: histogram(0),
            abs_final_altitude_error_m: histogram(1),
        },
    })
}

/// The order statistic `w` narrowed by the counts `c` of its group's next 16 bits: the
/// bucket where the cumulative count passes its rank (`None` if the counts hold fewer
/// values than the rank: the runs changed between passes).
fn descend(w: Wanted, c: &[u32]) -> Option<Wanted> {
    let mut below = 0u64;
    for (digit, &k) in c.iter().enumerate() {
        let k = u64::from(k);
        if w.rank < below + k {
            return Some(Wanted {
                group: Group {
                    quantity: w.group.quantity,
                    bits: w.group.bits + 16,
                    prefix: (w.group.prefix << 16) | digit as u64,
                },
                rank: w.rank - below,
                count: k,
            });
        }
        below += k;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::super::{percentile, summarise};
    use super::*;

    fn run(index: usize, q: f64, h: f64, success: bool) -> RunResult {
        RunResult {
            index,
            seed: index as u64,
            lift: 1.0,
            drag: 1.0,
            moment: 1.0,
            thrust: 1.0,
            d_altitude_m: 0.0,
            d_mach: 0.0,
            d_gamma_deg: 0.0,
            d_theta_deg: 0.0,
            d_q_deg_s: 0.0,
            completed: true,
            success,
            max_abs_q_deg_s: q,
            max_abs_q_after_window_deg_s: q / 3.0,
            min_alpha_after_window_deg: 0.0,
            max_alpha_after_window_deg: 1.0,
            final_altitude_error_m: h,
            final_mach_error: h * 1e-4,
            fuel_kg: 1.0,
        }
    }

    /// A slice that counts the passes over it.
    struct Counted<'a> {
        runs: &'a [RunResult],
        passes: std::cell::Cell<usize>,
    }

    impl RunSource for Counted<'_> {
        fn for_each_run(&self, each: &mut dyn FnMut(&RunResult)) -> Result<(), AnalysisError> {
            self.passes.set(self.passes.get() + 1);
            self.runs.for_each_run(each)
        }
    }

    /// The reference: every finite value sorted, the type-7 percentiles of the sorted list.
    fn sorted_spread(values: impl Iterator<Item = f64>) -> Spread {
        let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        Spread {
            p5: percentile(&v, 0.05),
            p50: percentile(&v, 0.5),
            p95: percentile(&v, 0.95),
            max: v.last().copied().unwrap_or(f64::NAN),
        }
    }

    fn same(a: Spread, b: Spread) -> bool {
        let eq = |x: f64, y: f64| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
        eq(a.p5, b.p5) && eq(a.p50, b.p50) && eq(a.p95, b.p95) && eq(a.max, b.max)
    }

    #[test]
    fn keys_order_doubles_as_total_cmp_and_invert() {
        let xs = [
            f64::NEG_INFINITY,
            -1e300,
            -1.0,
            -f64::MIN_POSITIVE,
            -0.0,
            0.0,
            5e-324,
            1.0,
            1.5,
            f64::MAX,
            f64::INFINITY,
        ];
        for w in xs.windows(2) {
            assert!(key(w[0]) < key(w[1]), "{} {}", w[0], w[1]);
        }
        for x in xs {
            assert_eq!(from_key(key(x)).to_bits(), x.to_bits());
        }
    }

    #[test]
    fn the_selection_gives_the_percentiles_of_the_sorted_values_bit_for_bit() {
        // Large enough that the first pass's buckets exceed COLLECT_AT_MOST (values packed
        // in one binade and many ties), with NaN and ±∞ left out as the sort leaves them.
        let mut g = super::super::SplitMix64::new(42);
        let mut runs = Vec::new();
        for i in 0..60_000 {
            let u = g.uniform();
            let q = match i % 7 {
                0 | 3 => 1.0 + u * 1e-9,
                1 => 3.0,
                2 => f64::NAN,
                _ => 1.0 + u,
            };
            let h = if i % 101 == 0 {
                f64::INFINITY
            } else {
                (u - 0.5) * 2000.0
            };
            runs.push(run(i, q, h, u > 0.3));
        }
        let counted = Counted {
            runs: &runs,
            passes: std::cell::Cell::new(0),
        };
        let stats = campaign_statistics(&counted, HISTOGRAM_BINS).unwrap();
        // The first pass, one that counts the next 16 bits of the crowded bucket of the
        // 5th percentile (> COLLECT_AT_MOST values near 1), one that collects.
        assert!(counted.passes.get() >= 3, "{} passes", counted.passes.get());
        let s = &stats.summary;
        let q = |f: fn(&RunResult) -> f64| sorted_spread(runs.iter().map(f));
        assert!(same(s.max_abs_q_deg_s, q(|r| r.max_abs_q_deg_s)));
        assert!(same(
            s.max_abs_q_after_window_deg_s,
            q(|r| r.max_abs_q_after_window_deg_s)
        ));
        assert!(same(
            s.abs_final_altitude_error_m,
            q(|r| r.final_altitude_error_m.abs())
        ));
        assert!(same(
            s.abs_final_mach_error,
            q(|r| r.final_mach_error.abs())
        ));
        // The worst runs: the first five of the whole list sorted worst first.
        let mut sorted = runs.clone();
        sorted.sort_by(worst_first);
        // (Compared by Debug text: a run's NaN peak is the same NaN.)
        assert_eq!(format!("{:?}", s.worst), format!("{:?}", &sorted[..5]));
        assert_eq!(s.successes, runs.iter().filter(|r| r.success).count());
        // Every finite value in exactly one bin.
        let total: f64 = stats.histograms.max_abs_q_deg_s.counts.iter().sum();
        let finite = runs
            .iter()
            .filter(|r| r.max_abs_q_deg_s.is_finite())
            .count();
        assert_eq!(total, finite as f64);
        assert_eq!(
            format!("{:?}", summarise(&runs)),
            format!("{:?}", stats.summary)
        );
    }

    #[test]
    fn small_and_empty_campaigns_summarise_as_their_sorted_values() {
        for n in [0, 1, 2, 3, 20, 21] {
            let runs: Vec<RunResult> = (0..n)
                .map(|i| run(i, (i * 7 % 5) as f64, -(i as f64), i % 2 == 0))
                .collect();
            let s = campaign_statistics(runs.as_slice(), 4).unwrap().summary;
            assert!(same(
                s.max_abs_q_deg_s,
                sorted_spread(runs.iter().map(|r| r.max_abs_q_deg_s))
            ));
            assert!(same(
                s.abs_final_altitude_error_m,
                sorted_spread(runs.iter().map(|r| r.final_altitude_error_m.abs()))
            ));
            assert_eq!(s.runs, n);
        }
    }
}
