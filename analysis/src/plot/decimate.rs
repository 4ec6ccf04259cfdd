//! Reducing long series to what the pixels can show.
//!
//! Lines keep the first, lowest, highest and last point of each pixel column
//! ([`decimate_min_max`]), so a one-sample spike and the global extremes survive; markers
//! keep one per pixel cell ([`decimate_markers`]). A 500 000-point series becomes at most
//! four points per column.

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
}
