//! Reducing long series to what the pixels can show.
//!
//! Lines keep the first, lowest, highest and last point of each pixel column
//! ([`decimate_min_max`]), so a one-sample spike and the global extremes survive; markers
//! keep one per pixel cell ([`decimate_markers`]). A 500 000-point series becomes at most
//! four points per column. Stacked areas are reduced to one value per layer and pixel
//! column ([`stack_columns`]): the layer's largest positive and most negative value there.

use super::Pt;

/// Min/max-per-pixel-column decimation of a polyline.
///
/// Consecutive points falling into the same column of `columns` columns
/// spanning `[x_min, x_max]` are reduced to the first, minimum, maximum and
/// last of them, in their original order. Spikes and the global extremes
/// are therefore preserved, and the drawn shape is unchanged at that
/// resolution. Works for non-monotonic x too (it then reduces less).
pub(super) fn decimate_min_max(points: &[Pt], x_min: f64, x_max: f64, columns: usize) -> Vec<Pt> {
    let columns = columns.max(1);
    let span = x_max - x_min;
    if points.len() <= 4 * columns || span <= 0.0 || !span.is_finite() {
        return points.to_vec();
    }
    let col_of = |x: f64| -> i64 {
        let c = ((x - x_min) / span * columns as f64).floor();
        c.clamp(0.0, (columns - 1) as f64) as i64
    };
    let mut out = Vec::with_capacity(4 * columns + 8);
    let mut start = 0;
    while start < points.len() {
        let col = col_of(points[start].0);
        let (mut imin, mut imax) = (start, start);
        let mut end = start + 1;
        while end < points.len() && col_of(points[end].0) == col {
            if points[end].1 < points[imin].1 {
                imin = end;
            }
            if points[end].1 > points[imax].1 {
                imax = end;
            }
            end += 1;
        }
        let mut idx = [start, imin, imax, end - 1];
        idx.sort_unstable();
        let mut last = usize::MAX;
        for i in idx {
            if i != last {
                out.push(points[i]);
                last = i;
            }
        }
        start = end;
    }
    out
}

/// Keeps one marker per pixel cell of a `w`×`h` grid over the given ranges (the first
/// point to fall in each cell, in order). Up to `w` points are kept as they are.
pub(super) fn decimate_markers(
    points: &[Pt],
    xr: (f64, f64),
    yr: (f64, f64),
    w: usize,
    h: usize,
) -> Vec<Pt> {
    let (w, h) = (w.max(1), h.max(1));
    if points.len() <= w {
        return points.to_vec();
    }
    let (sx, sy) = (xr.1 - xr.0, yr.1 - yr.0);
    let mut seen = vec![false; w * h];
    let mut out = Vec::new();
    for &(x, y) in points {
        let cx = (((x - xr.0) / sx) * w as f64)
            .floor()
            .clamp(0.0, (w - 1) as f64) as usize;
        let cy = (((y - yr.0) / sy) * h as f64)
            .floor()
            .clamp(0.0, (h - 1) as f64) as usize;
        let cell = &mut seen[cy * w + cx];
        if !*cell {
            *cell = true;
            out.push((x, y));
        }
    }
    out
}

/// The pixel column of `x`, as plotters maps it onto `columns` columns spanning
/// `x_range`: column 0 at `x_range.0`, column `columns - 1` at `x_range.1`.
pub(super) fn column_of(x: f64, x_range: (f64, f64), columns: usize) -> f64 {
    (columns.max(1) - 1) as f64 * (x - x_range.0) / (x_range.1 - x_range.0)
}

/// One run of consecutive pixel columns of a stacked area chart (between non-finite `x`).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct StackRun {
    /// First pixel column of the run.
    pub(super) first: usize,
    /// Number of layers.
    pub(super) layers: usize,
    /// Per column, `layers` values each: each layer's largest positive value there (≥ 0).
    pub(super) pos: Vec<f64>,
    /// Per column, `layers` values each: each layer's most negative value there (≤ 0).
    pub(super) neg: Vec<f64>,
}

impl StackRun {
    /// Number of columns.
    pub(super) fn len(&self) -> usize {
        self.pos.len() / self.layers.max(1)
    }
}

/// Reduces the stacked layers `ys` (one shared `x`) to pixel columns of `columns` columns
/// spanning `x_range` (as [`column_of`]).
///
/// Each sample with a finite `x` falls into the column of `x` (clamped into the plot);
/// a non-finite `y` counts as 0, a non-finite `x` ends the run. Per column and layer the
/// largest positive value and the most negative value are kept, so a one-sample spike of
/// any layer stays visible at its full height; columns that lie between two consecutive
/// samples (sparse data) get the values interpolated linearly between them at the
/// column's centre. Stacking the kept values can exceed the largest stacked sum of one
/// sample where layers peak at different samples of one column; the renderer clips to the
/// axis range. Costs one pass over the samples; the result has at most `columns`
/// columns for increasing `x`.
pub(super) fn stack_columns(
    x: &[f64],
    ys: &[&[f64]],
    x_range: (f64, f64),
    columns: usize,
) -> Vec<StackRun> {
    let k = ys.len();
    let columns = columns.max(1);
    let mut out = Vec::new();
    if k == 0 || x_range.1 <= x_range.0 || x_range.0.is_nan() || x_range.1.is_nan() {
        return out;
    }
    let mut pos = vec![0.0f64; columns * k];
    let mut neg = vec![0.0f64; columns * k];
    // Columns touched by the current run, and the previous sample (column position and
    // index) for interpolation.
    let mut span: Option<(usize, usize)> = None;
    let mut prev: Option<(f64, usize)> = None;
    let value = |s: usize, i: usize| -> f64 {
        let v = ys[s][i];
        if v.is_finite() {
            v
        } else {
            0.0
        }
    };
    let clamp_col =
        |c: f64| -> usize { (c + 1e-3).floor().clamp(0.0, (columns - 1) as f64) as usize };
    let mut flush = |span: &mut Option<(usize, usize)>, pos: &mut Vec<f64>, neg: &mut Vec<f64>| {
        if let Some((a, b)) = span.take() {
            out.push(StackRun {
                first: a,
                layers: k,
                pos: pos[a * k..(b + 1) * k].to_vec(),
                neg: neg[a * k..(b + 1) * k].to_vec(),
            });
            pos[a * k..(b + 1) * k].fill(0.0);
            neg[a * k..(b + 1) * k].fill(0.0);
        }
    };
    let n = ys.iter().map(|y| y.len()).min().unwrap_or(0).min(x.len());
    for (i, &xi) in x.iter().enumerate().take(n) {
        if !xi.is_finite() {
            flush(&mut span, &mut pos, &mut neg);
            prev = None;
            continue;
        }
        let p = column_of(xi, x_range, columns);
        let c = clamp_col(p);
        // Interpolated values for the columns strictly between the previous sample's and
        // this one's.
        if let Some((pp, pi)) = prev {
            let pc = clamp_col(pp);
            let (a, b) = (pc.min(c), pc.max(c));
            for col in a + 1..b {
                let f = ((col as f64 + 0.5 - pp) / (p - pp)).clamp(0.0, 1.0);
                for s in 0..k {
                    let v = value(s, pi) + f * (value(s, i) - value(s, pi));
                    let j = col * k + s;
                    pos[j] = pos[j].max(v.max(0.0));
                    neg[j] = neg[j].min(v.min(0.0));
                }
            }
        }
        for s in 0..k {
            let v = value(s, i);
            let j = c * k + s;
            pos[j] = pos[j].max(v.max(0.0));
            neg[j] = neg[j].min(v.min(0.0));
        }
        span = Some(match span {
            None => (c, c),
            Some((a, b)) => (a.min(c), b.max(c)),
        });
        prev = Some((p, i));
    }
    flush(&mut span, &mut pos, &mut neg);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_spike_and_extremes() {
        let n = 500_000;
        let mut pts: Vec<Pt> = (0..n)
            .map(|i| (i as f64, (i as f64 * 0.001).sin()))
            .collect();
        pts[123_457].1 = 40.0;
        pts[400_001].1 = -7.0;
        let d = decimate_min_max(&pts, 0.0, (n - 1) as f64, 800);
        // At most first, min, max, last per column.
        assert!(d.len() <= 4 * 800, "len {}", d.len());
        let max = d.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = d.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!(max, 40.0);
        assert_eq!(min, -7.0);
        assert!(d.contains(&(123_457.0, 40.0)));
        assert_eq!(d.first(), pts.first());
        assert_eq!(d.last(), pts.last());
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0), "order kept");
        // Every kept point is one of the input points.
        assert!(d.iter().all(|p| pts[p.0 as usize] == *p));
        // Each column's extremes survive: column 2 holds samples 1250..1875 (625 per column),
        // where the sine peaks inside the column, at sample 1571 (x = π/2 / 0.001).
        let col2 = &pts[1250..1875];
        let top = col2
            .iter()
            .copied()
            .fold(col2[0], |a, p| if p.1 > a.1 { p } else { a });
        assert_eq!(top.0, 1571.0);
        assert!(d.contains(&top));
        // Short series are untouched.
        assert_eq!(decimate_min_max(&pts[..100], 0.0, 99.0, 800), pts[..100]);
    }

    #[test]
    fn markers_keep_one_per_pixel_cell() {
        // 1000 markers on a 10 × 10 grid over [0, 10]²: cell (i, j) holds the points with
        // floor(x) = i, floor(y) = j. Points cycle through 25 distinct cells.
        let pts: Vec<Pt> = (0..1000)
            .map(|k| ((k % 5) as f64 + 0.5, ((k / 5) % 5) as f64 * 2.0 + 0.25))
            .collect();
        let d = decimate_markers(&pts, (0.0, 10.0), (0.0, 10.0), 10, 10);
        assert_eq!(d.len(), 25);
        // The first point of each cell is kept, in input order: the first 25 inputs.
        assert_eq!(d, pts[..25]);
        // No more points than the grid width: nothing is dropped.
        assert_eq!(
            decimate_markers(&pts[..10], (0.0, 10.0), (0.0, 10.0), 10, 10),
            pts[..10]
        );
    }

    #[test]
    fn stack_columns_keep_each_layers_extremes_per_column() {
        // 100 000 samples over x = 0 … 99 999 onto 100 columns: column c holds the samples
        // with floor(99 x / 99 999 + 1e-3) = c, ≈ 1010 each. Layer a is 1 with one sample
        // at 7 (x = 50 000, column 49) and one at −3 (x = 50 001, the same column); layer b
        // is −2 with a NaN at x = 10 (counts as 0, so column 0's most negative stays −2).
        let n = 100_000;
        let x: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let mut a = vec![1.0; n];
        a[50_000] = 7.0;
        a[50_001] = -3.0;
        let mut b = vec![-2.0; n];
        b[10] = f64::NAN;
        let runs = stack_columns(&x, &[&a, &b], (0.0, (n - 1) as f64), 100);
        assert_eq!(runs.len(), 1);
        let r = &runs[0];
        assert_eq!((r.first, r.len(), r.layers), (0, 100, 2));
        let c = column_of(50_000.0, (0.0, (n - 1) as f64), 100).floor() as usize;
        assert_eq!(c, 49);
        // Column 49: a's largest value 7 and its most negative −3; b: nothing positive, −2.
        assert_eq!((r.pos[c * 2], r.neg[c * 2]), (7.0, -3.0));
        assert_eq!((r.pos[c * 2 + 1], r.neg[c * 2 + 1]), (0.0, -2.0));
        // Elsewhere a is 1 and never negative.
        assert_eq!((r.pos[20 * 2], r.neg[20 * 2]), (1.0, 0.0));
        assert_eq!(r.neg[1], -2.0);
    }

    #[test]
    fn stack_columns_interpolate_sparse_data_and_split_at_non_finite_x() {
        // Samples at x = 0, 5, 10, 20 on 21 columns over 0 … 20 (column c at x = c), layer
        // values 0, 10, 0, 4; the sample at x = 10 has a NaN x, so the run ends at x = 5 and
        // a new one starts at x = 20 (alone). Column 2's centre is x = 2.5: 10 × 2.5/5 = 5.
        let x = [0.0, 5.0, f64::NAN, 20.0];
        let y = [0.0, 10.0, 0.0, 4.0];
        let runs = stack_columns(&x, &[&y], (0.0, 20.0), 21);
        assert_eq!(runs.len(), 2);
        assert_eq!((runs[0].first, runs[0].len()), (0, 6));
        assert!((runs[0].pos[2] - 5.0).abs() < 1e-9, "{:?}", runs[0].pos);
        assert_eq!(runs[0].pos[5], 10.0);
        assert_eq!(
            runs[1],
            StackRun {
                first: 20,
                layers: 1,
                pos: vec![4.0],
                neg: vec![0.0]
            }
        );
        // Nothing to stack.
        assert!(stack_columns(&x, &[], (0.0, 20.0), 21).is_empty());
        assert!(stack_columns(&[f64::NAN], &[&[1.0]], (0.0, 20.0), 21).is_empty());
    }
}
