//! Checking a figure and turning its series into finite segments and axis ranges.

use super::ticks::Extent;
use super::{Figure, Panel, PlotError, Pt, Series};

/// Largest accepted image side, to keep the bitmap allocation sane.
pub(super) const MAX_SIDE_PX: u32 = 16_384;

/// One panel ready to draw.
pub(super) struct PreparedPanel {
    /// Per series: its finite segments.
    pub(super) segments: Vec<Vec<Vec<Pt>>>,
    /// The y range, padded.
    pub(super) y_range: (f64, f64),
}

/// A figure ready to draw.
pub(super) struct Prepared {
    /// The panels, top to bottom.
    pub(super) panels: Vec<PreparedPanel>,
    /// The shared x range, padded.
    pub(super) x_range: (f64, f64),
}

/// Human-readable name of series `index` of panel `panel` (both 0-based,
/// shown 1-based).
fn series_name(panel: usize, index: usize, s: &Series) -> String {
    if s.label.is_empty() {
        format!("#{} (unlabelled) of panel {}", index + 1, panel + 1)
    } else {
        format!("'{}' (panel {})", s.label, panel + 1)
    }
}

/// Human-readable name of panel `index` (0-based, shown 1-based).
fn panel_name(index: usize, p: &Panel) -> String {
    if p.y_label.is_empty() {
        format!("panel {}", index + 1)
    } else {
        format!("panel {} ('{}')", index + 1, p.y_label)
    }
}

/// Validates the figure and computes segments and axis ranges.
pub(super) fn prepare(fig: &Figure) -> Result<Prepared, PlotError> {
    for (pi, p) in fig.panels.iter().enumerate() {
        for (si, s) in p.series.iter().enumerate() {
            if s.x.len() != s.y.len() {
                return Err(PlotError::LengthMismatch {
                    series: series_name(pi, si, s),
                    x_len: s.x.len(),
                    y_len: s.y.len(),
                });
            }
        }
    }
    if fig.panels.is_empty() {
        return Err(PlotError::EmptyData {
            what: format!("figure '{}' (no panels)", fig.title),
        });
    }
    if fig.width_px == 0 || fig.height_px == 0 || fig.width_px.max(fig.height_px) > MAX_SIDE_PX {
        return Err(PlotError::Render(format!(
            "figure size {}x{} px is outside 1..={MAX_SIDE_PX} px per side",
            fig.width_px, fig.height_px
        )));
    }

    let mut x_ext = Extent::default();
    let mut panels = Vec::with_capacity(fig.panels.len());
    for (pi, p) in fig.panels.iter().enumerate() {
        let mut y_ext = Extent::default();
        let mut segments = Vec::with_capacity(p.series.len());
        for s in &p.series {
            let segs = finite_segments(&s.x, &s.y);
            for &(x, y) in segs.iter().flatten() {
                x_ext.add(x);
                y_ext.add(y);
            }
            segments.push(segs);
        }
        let y_range = y_ext.padded().ok_or_else(|| PlotError::EmptyData {
            what: panel_name(pi, p),
        })?;
        panels.push(PreparedPanel { segments, y_range });
    }
    let x_range = x_ext.padded().ok_or_else(|| PlotError::EmptyData {
        what: format!("figure '{}'", fig.title),
    })?;
    Ok(Prepared { panels, x_range })
}

/// Splits paired samples into runs of points where both coordinates are
/// finite; a non-finite value in either ends the current run.
pub(super) fn finite_segments(x: &[f64], y: &[f64]) -> Vec<Vec<Pt>> {
    let mut out = Vec::new();
    let mut cur: Vec<Pt> = Vec::new();
    for (&xi, &yi) in x.iter().zip(y) {
        if xi.is_finite() && yi.is_finite() {
            cur.push((xi, yi));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_split_at_non_finite() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, f64::INFINITY, 7.0, 8.0];
        let y = [
            0.0,
            1.0,
            f64::NAN,
            3.0,
            4.0,
            5.0,
            6.0,
            7.0,
            f64::NEG_INFINITY,
        ];
        let s = finite_segments(&x, &y);
        assert_eq!(
            s,
            vec![
                vec![(0.0, 0.0), (1.0, 1.0)],
                vec![(3.0, 3.0), (4.0, 4.0), (5.0, 5.0)],
                vec![(7.0, 7.0)],
            ]
        );
        assert!(finite_segments(&[f64::NAN], &[1.0]).is_empty());
        assert!(finite_segments(&[], &[]).is_empty());
    }

    #[test]
    fn ranges_cover_the_finite_data_of_every_panel() {
        let series = |x: Vec<f64>, y: Vec<f64>| Series {
            label: String::new(),
            x,
            y,
            style: super::super::LineStyle::Solid,
        };
        let fig = Figure {
            title: String::new(),
            x_label: String::new(),
            panels: vec![
                Panel {
                    y_label: String::new(),
                    series: vec![series(vec![0.0, 5.0, 10.0], vec![1.0, f64::NAN, 3.0])],
                },
                Panel {
                    y_label: String::new(),
                    series: vec![series(vec![-10.0, f64::INFINITY], vec![100.0, 1e9])],
                },
            ],
            width_px: 100,
            height_px: 100,
        };
        let p = prepare(&fig).unwrap();
        // x over both panels: [-10, 10] (the infinite x is dropped), ±5 % of the span 20.
        assert_eq!(p.x_range, (-11.0, 11.0));
        // Panel 1: y = 1 and 3 (the NaN is dropped), ±5 % of the span 2.
        assert_eq!(p.panels[0].y_range, (0.9, 3.1));
        assert_eq!(p.panels[0].segments[0].len(), 2);
        // Panel 2: the single finite point y = 100 is widened by 5 % of its magnitude.
        assert_eq!(p.panels[1].y_range, (95.0, 105.0));
    }
}
