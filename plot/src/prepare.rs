//! Checking a figure and turning its series into finite segments and axis ranges.
//!
//! In a [`YScale::Log10`] panel everything downstream (segments, the y range, decimation,
//! the legend's corner) works in log10 units: the segments hold `(x, log10 y)`.

use super::ticks::Extent;
use super::{Band, Figure, LineStyle, Panel, PlotError, Pt, Series, YScale};

/// Largest accepted image side, to keep the bitmap allocation sane.
pub(super) const MAX_SIDE_PX: u32 = 16_384;

/// One panel ready to draw.
pub(super) struct PreparedPanel {
    /// Per series: its finite segments, `(x, log10 y)` on a log axis (none for a
    /// [`LineStyle::StackedArea`] series).
    pub(super) segments: Vec<Vec<Vec<Pt>>>,
    /// The y range, padded (in log10 units on a log axis).
    pub(super) y_range: (f64, f64),
    /// Indices of the panel's [`LineStyle::StackedArea`] series, in stacking order.
    pub(super) stacked: Vec<usize>,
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

/// Human-readable name of band `index` of panel `panel` (both 0-based, shown 1-based).
fn band_name(panel: usize, index: usize, b: &Band) -> String {
    if b.label.is_empty() {
        format!("band #{} (unlabelled) of panel {}", index + 1, panel + 1)
    } else {
        format!("band #{} '{}' (panel {})", index + 1, b.label, panel + 1)
    }
}

/// Checks a panel's bands (finite, ordered ends) and stacked series (a linear axis, one
/// shared `x`).
fn check_bands_and_stack(pi: usize, p: &Panel) -> Result<(), PlotError> {
    for (bi, b) in p.bands.iter().enumerate() {
        let reason = if !b.x_start.is_finite() || !b.x_end.is_finite() {
            Some(format!(
                "x_start {} and x_end {} must both be finite",
                b.x_start, b.x_end
            ))
        } else if b.x_start > b.x_end {
            Some(format!("x_start {} is after x_end {}", b.x_start, b.x_end))
        } else {
            None
        };
        if let Some(reason) = reason {
            return Err(PlotError::Invalid {
                what: band_name(pi, bi, b),
                reason,
            });
        }
    }
    let mut first: Option<&Series> = None;
    for (si, s) in p.series.iter().enumerate() {
        if s.style != LineStyle::StackedArea {
            continue;
        }
        if p.y_scale != YScale::Linear {
            return Err(PlotError::Invalid {
                what: series_name(pi, si, s),
                reason: "stacked areas need a linear y axis (YScale::Linear)".into(),
            });
        }
        match first {
            None => first = Some(s),
            Some(f) => {
                let same = f.x.len() == s.x.len()
                    && f.x
                        .iter()
                        .zip(&s.x)
                        .all(|(a, b)| a == b || (a.is_nan() && b.is_nan()));
                if !same {
                    return Err(PlotError::Invalid {
                        what: series_name(pi, si, s),
                        reason: format!(
                            "a stacked series must have the same x as the panel's first \
                             stacked series '{}'",
                            f.label
                        ),
                    });
                }
            }
        }
    }
    Ok(())
}

/// Validates the figure and computes segments and axis ranges.
///
/// The checks, in order: equal `x`/`y` lengths, at least one panel, the image size, then
/// per panel its bands and stacked series ([`check_bands_and_stack`]) and something to draw
/// (finite, and positive on a log axis).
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

    for (pi, p) in fig.panels.iter().enumerate() {
        check_bands_and_stack(pi, p)?;
    }

    let mut x_ext = Extent::default();
    let mut panels = Vec::with_capacity(fig.panels.len());
    for (pi, p) in fig.panels.iter().enumerate() {
        let mut y_ext = Extent::default();
        let mut segments = Vec::with_capacity(p.series.len());
        let mut stacked = Vec::new();
        for (si, s) in p.series.iter().enumerate() {
            if s.style == LineStyle::StackedArea {
                stacked.push(si);
                segments.push(Vec::new());
                continue;
            }
            let segs = match p.y_scale {
                YScale::Linear => finite_segments(&s.x, &s.y),
                YScale::Log10 => log_segments(&s.x, &s.y),
            };
            for &(x, y) in segs.iter().flatten() {
                x_ext.add(x);
                y_ext.add(y);
            }
            segments.push(segs);
        }
        let layers: Vec<&[f64]> = stacked.iter().map(|&i| &p.series[i].y[..]).collect();
        if let Some(&i) = stacked.first() {
            stack_extent(&p.series[i].x, &layers, &mut x_ext, &mut y_ext);
        }
        let y_range = y_ext.padded().ok_or_else(|| match p.y_scale {
            YScale::Linear => PlotError::EmptyData {
                what: panel_name(pi, p),
            },
            YScale::Log10 => PlotError::NoPositiveData {
                what: panel_name(pi, p),
            },
        })?;
        panels.push(PreparedPanel {
            segments,
            y_range,
            stacked,
        });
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

/// Like [`finite_segments`] for a log axis: keeps the points with a finite `x` and a
/// finite positive `y`, as `(x, log10 y)`; any other point ends the current run.
pub(super) fn log_segments(x: &[f64], y: &[f64]) -> Vec<Vec<Pt>> {
    let logs: Vec<f64> = y
        .iter()
        .map(|&v| if v > 0.0 { v.log10() } else { f64::NAN })
        .collect();
    finite_segments(x, &logs)
}

/// Widens the extents to the stacked areas of `layers` over the shared `x`: at every sample
/// with a finite `x` and at least one finite layer value, 0, the sum of the positive values
/// and the sum of the negative ones (non-finite values count as 0).
fn stack_extent(x: &[f64], layers: &[&[f64]], x_ext: &mut Extent, y_ext: &mut Extent) {
    for (i, &xi) in x.iter().enumerate() {
        if !xi.is_finite() {
            continue;
        }
        let (mut pos, mut neg, mut any) = (0.0, 0.0, false);
        for l in layers {
            let v = l[i];
            if v.is_finite() {
                any = true;
                if v > 0.0 {
                    pos += v;
                } else {
                    neg += v;
                }
            }
        }
        if any && pos.is_finite() && neg.is_finite() {
            x_ext.add(xi);
            y_ext.add(pos);
            y_ext.add(neg);
        }
    }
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
                    ..Panel::default()
                },
                Panel {
                    y_label: String::new(),
                    series: vec![series(vec![-10.0, f64::INFINITY], vec![100.0, 1e9])],
                    ..Panel::default()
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

    #[test]
    fn log_and_stacked_ranges() {
        // Log panel: y = 0.01, 0, −1, 1000 keeps 0.01 and 1000, log10 −2 … 3, ±5 % of 5
        // decades: −2.25 … 3.25; its segments hold log10 y and break at 0 and −1.
        // Stacked panel: layers (1, 2) and (−1, 3) over x = (0, 1): positive sums 1 and 5,
        // negative −1 and 0, so −1 … 5 ±5 % of 6: −1.3 … 5.3.
        let s = |x: Vec<f64>, y: Vec<f64>, style| Series {
            label: String::new(),
            x,
            y,
            style,
        };
        use super::super::LineStyle::{Solid, StackedArea};
        let fig = Figure {
            title: String::new(),
            x_label: String::new(),
            panels: vec![
                Panel {
                    y_label: String::new(),
                    series: vec![s(
                        vec![0.0, 1.0, 2.0, 3.0],
                        vec![0.01, 0.0, -1.0, 1000.0],
                        Solid,
                    )],
                    y_scale: YScale::Log10,
                    ..Panel::default()
                },
                Panel::new(
                    "",
                    vec![
                        s(vec![0.0, 1.0], vec![1.0, 2.0], StackedArea),
                        s(vec![0.0, 1.0], vec![-1.0, 3.0], StackedArea),
                    ],
                ),
            ],
            width_px: 100,
            height_px: 100,
        };
        let p = prepare(&fig).unwrap();
        let close =
            |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12;
        assert!(
            close(p.panels[0].y_range, (-2.25, 3.25)),
            "{:?}",
            p.panels[0].y_range
        );
        assert_eq!(
            p.panels[0].segments[0],
            vec![vec![(0.0, -2.0)], vec![(3.0, 3.0)]]
        );
        assert!(
            close(p.panels[1].y_range, (-1.3, 5.3)),
            "{:?}",
            p.panels[1].y_range
        );
        assert_eq!(p.panels[1].stacked, vec![0, 1]);
        assert!(p.panels[1].segments.iter().all(|s| s.is_empty()));
    }
}
