//! Where a panel's legend goes: the corner its lines leave free.

use plotters::chart::SeriesLabelPosition;

use super::Pt;

/// Picks the plot corner whose legend-sized box (`frac` of the plot width
/// and height) is crossed by the fewest drawn line pieces and markers;
/// ties go to upper right, upper left, lower right, lower left in turn.
pub(super) fn legend_corner(
    drawn: &[Vec<Pt>],
    xr: (f64, f64),
    yr: (f64, f64),
    frac: (f64, f64),
) -> SeriesLabelPosition {
    let (fw, fh) = (frac.0.clamp(0.0, 1.0), frac.1.clamp(0.0, 1.0));
    let norm = |p: Pt| ((p.0 - xr.0) / (xr.1 - xr.0), (p.1 - yr.0) / (yr.1 - yr.0));
    // Boxes in normalised coordinates, y upwards.
    let corners = [
        (
            SeriesLabelPosition::UpperRight,
            (1.0 - fw, 1.0 - fh, 1.0, 1.0),
        ),
        (SeriesLabelPosition::UpperLeft, (0.0, 1.0 - fh, fw, 1.0)),
        (SeriesLabelPosition::LowerRight, (1.0 - fw, 0.0, 1.0, fh)),
        (SeriesLabelPosition::LowerLeft, (0.0, 0.0, fw, fh)),
    ];
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for (pos, b) in corners {
        let mut hits = 0usize;
        for poly in drawn {
            if poly.len() == 1 {
                let (x, y) = norm(poly[0]);
                hits += usize::from(x >= b.0 && x <= b.2 && y >= b.1 && y <= b.3);
            }
            for w in poly.windows(2) {
                hits += usize::from(segment_hits_box(norm(w[0]), norm(w[1]), b));
            }
        }
        if hits < best.0 {
            best = (hits, pos);
        }
    }
    best.1
}

/// Liang–Barsky test: does segment `p`–`q` touch box `(x0, y0, x1, y1)`?
fn segment_hits_box(p: Pt, q: Pt, b: (f64, f64, f64, f64)) -> bool {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (den, num) in [
        (-dx, p.0 - b.0),
        (dx, b.2 - p.0),
        (-dy, p.1 - b.1),
        (dy, b.3 - p.1),
    ] {
        if den == 0.0 {
            if num < 0.0 {
                return false;
            }
        } else {
            let t = num / den;
            if den < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legend_goes_to_free_corner() {
        // A line along the top edge: both upper corners are crossed, the lower right is
        // the first free corner in the tie order.
        let top = vec![vec![(0.0, 10.0), (10.0, 10.0)]];
        let pos = legend_corner(&top, (0.0, 10.0), (0.0, 10.0), (0.3, 0.2));
        assert!(matches!(pos, SeriesLabelPosition::LowerRight));
        // Rising diagonal: upper left and lower right are free; upper left comes first.
        let diag = vec![vec![(0.0, 0.0), (10.0, 10.0)]];
        let pos = legend_corner(&diag, (0.0, 10.0), (0.0, 10.0), (0.3, 0.2));
        assert!(matches!(pos, SeriesLabelPosition::UpperLeft));
        // Markers count too: one marker in each corner but the lower left.
        let dots = vec![vec![(9.5, 9.5)], vec![(0.5, 9.5)], vec![(9.5, 0.5)]];
        let pos = legend_corner(&dots, (0.0, 10.0), (0.0, 10.0), (0.3, 0.2));
        assert!(matches!(pos, SeriesLabelPosition::LowerLeft));
    }

    #[test]
    fn segment_box_intersection() {
        let b = (0.4, 0.4, 0.6, 0.6);
        // Crossing through, passing above, ending inside, vertical beside, diagonal passing
        // the upper-left corner outside (y = x + 0.4 is 0.8 at x = 0.4), diagonal entering
        // through the left edge (y = 0.55 at x = 0.4).
        assert!(segment_hits_box((0.0, 0.5), (1.0, 0.5), b));
        assert!(!segment_hits_box((0.0, 0.9), (1.0, 0.9), b));
        assert!(segment_hits_box((0.0, 0.0), (0.5, 0.5), b));
        assert!(!segment_hits_box((0.3, 0.0), (0.3, 1.0), b));
        assert!(!segment_hits_box((0.2, 0.6), (0.4, 0.8), b));
        assert!(segment_hits_box((0.3, 0.45), (0.5, 0.65), b));
    }
}
