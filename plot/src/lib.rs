//! # waverider-plot
//!
//! The generic figure renderer of the workbench: stacked x–y panels rendered to PNG bytes
//! and an SVG string. Nothing here knows about vehicles, flights or verification (the
//! figures of those are arranged by `waverider-report`), and nothing here writes a file:
//! [`render`] returns the bytes, and the caller writes them (the report crate through the
//! analysis crate's atomic writer).
//!
//! A [`Figure`] holds one or more [`Panel`]s stacked vertically that share
//! one x axis (e.g. altitude, Mach and η over time), or a single panel for an
//! ordinary x–y plot. [`render`] draws it into memory as a [`Rendered`] PNG and SVG.
//!
//! Non-finite points split a line into separate segments; long series are
//! decimated per pixel column (first/min/max/last) so that spikes survive.
//! Text uses the embedded DejaVu Sans font, so no system fonts are needed.
//!
//! Per panel, the y axis can be logarithmic ([`YScale::Log10`]: only positive values are
//! drawn, ticks at powers of ten), x intervals can be shaded ([`Band`]s, translucent, one
//! legend entry per label), and series can be drawn as a diverging stacked area chart
//! ([`LineStyle::StackedArea`]: positive values stacked up from 0, negative ones down).
//! Drawing order within a panel: grid, bands, stacked areas, then the other series in
//! their order, then the legend.
//!
//! ```
//! use waverider_plot::{render, Band, Figure, LineStyle, Panel, Rgb, Series, YScale};
//! let t: Vec<f64> = (0..100).map(f64::from).collect();
//! let line = |label: &str, y: Vec<f64>, style| Series { label: label.into(), x: t.clone(), y, style };
//! let fig = Figure {
//!     title: String::new(),
//!     x_label: "t [s]".into(),
//!     panels: vec![
//!         Panel {
//!             y_label: "W [-]".into(),
//!             series: vec![line("W", t.iter().map(|t| (-t / 10.0).exp()).collect(), LineStyle::Solid)],
//!             y_scale: YScale::Log10,
//!             bands: vec![Band { x_start: 20.0, x_end: 30.0, label: "W rises".into(), color: Rgb::RED }],
//!         },
//!         Panel::new("dW/dt [1/s]", vec![
//!             line("a", vec![1.0; 100], LineStyle::StackedArea),
//!             line("b", vec![-2.0; 100], LineStyle::StackedArea),
//!             line("total", vec![-1.0; 100], LineStyle::Solid),
//!         ]),
//!     ],
//!     width_px: 800,
//!     height_px: 600,
//! };
//! let r = render(&fig).unwrap();
//! assert!(r.svg.contains("W rises"));
//! ```
//!
//! The jobs live in their own files: `prepare` (checking a figure, finite segments, axis
//! ranges), `ticks` (range margins and tick labels), `decimate` (per-column min/max and
//! marker thinning), `legend` (the free corner), `render` (drawing with plotters) and
//! `font` (the embedded font). Only this file is public.
#![warn(missing_docs)]

use serde::{Deserialize, Serialize};

mod decimate;
mod font;
mod legend;
mod prepare;
mod render;
mod ticks;

/// A data point `(x, y)`.
type Pt = (f64, f64);

/// An sRGB colour, 8 bits per channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// Tableau 10 blue, [`PALETTE`]\[0\].
    pub const BLUE: Rgb = Rgb(31, 119, 180);
    /// Tableau 10 orange, [`PALETTE`]\[1\].
    pub const ORANGE: Rgb = Rgb(255, 127, 14);
    /// Tableau 10 green, [`PALETTE`]\[2\].
    pub const GREEN: Rgb = Rgb(44, 160, 44);
    /// Tableau 10 red, [`PALETTE`]\[3\].
    pub const RED: Rgb = Rgb(214, 39, 40);
    /// Tableau 10 purple, [`PALETTE`]\[4\].
    pub const PURPLE: Rgb = Rgb(148, 103, 189);
    /// Tableau 10 brown, [`PALETTE`]\[5\].
    pub const BROWN: Rgb = Rgb(140, 86, 75);
    /// Tableau 10 pink, [`PALETTE`]\[6\].
    pub const PINK: Rgb = Rgb(227, 119, 194);
    /// Tableau 10 grey, [`PALETTE`]\[7\].
    pub const GREY: Rgb = Rgb(127, 127, 127);
    /// Tableau 10 olive, [`PALETTE`]\[8\].
    pub const OLIVE: Rgb = Rgb(188, 189, 34);
    /// Tableau 10 cyan, [`PALETTE`]\[9\].
    pub const CYAN: Rgb = Rgb(23, 190, 207);
}

/// The colour cycle (Tableau 10): series `i` of a panel is drawn in `PALETTE[i % 10]`.
pub const PALETTE: [Rgb; 10] = [
    Rgb::BLUE,
    Rgb::ORANGE,
    Rgb::GREEN,
    Rgb::RED,
    Rgb::PURPLE,
    Rgb::BROWN,
    Rgb::PINK,
    Rgb::GREY,
    Rgb::OLIVE,
    Rgb::CYAN,
];

/// The colour of a [`Band`]: any [`Rgb`], e.g. a [`PALETTE`] entry or `Rgb(200, 0, 0)`.
/// Bands are drawn translucent in it.
pub type BandColor = Rgb;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LineStyle {
    /// Continuous line.
    Solid,
    /// Dashed line, e.g. for reference values or limits.
    Dashed,
    /// Small filled circles at each point, no connecting line.
    Markers,
    /// One layer of a diverging stacked area chart: at each x, the positive values of all
    /// `StackedArea` series of the panel are stacked upwards from 0 and the negative ones
    /// downwards from 0, in the panel's series order, each layer filled opaque in its
    /// series colour. All `StackedArea` series of a panel must have the same `x`; a
    /// non-finite `y` counts as 0 there, a non-finite `x` ends the area (a gap). The areas
    /// are drawn before (under) the panel's lines, so a `Solid` total line stays on top.
    /// Long series are reduced per pixel column to each layer's largest positive and most
    /// negative value, so a one-sample spike of any layer stays visible. Needs a
    /// [`YScale::Linear`] panel.
    StackedArea,
}

/// One curve: paired `x` and `y` samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Legend text; an empty label gives no legend entry.
    pub label: String,
    /// Abscissae; must have the same length as `y`.
    pub x: Vec<f64>,
    /// Ordinates; non-finite values split the line into segments.
    pub y: Vec<f64>,
    /// How the series is drawn.
    pub style: LineStyle,
}

/// How a panel's y axis maps values.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum YScale {
    /// Linear axis spanning the data with a 5 % margin.
    #[default]
    Linear,
    /// Base-10 logarithmic axis spanning the positive data with a 5 % margin (of the span
    /// in decades). Values that are zero, negative or not finite are not drawn and split a
    /// line as NaN does. Ticks are labelled at powers of ten (`1e-3`, `1e2`; every 2nd,
    /// 3rd, 5th, 10th … decade when there are many, the others as grid lines), with light
    /// grid lines at 2…9 × 10ⁿ where a decade is tall enough; a range shorter than two
    /// decades is labelled at 1-3, 1-2-5 or 1…9 × 10ⁿ (`2e-1`, `5e-1`), and one narrower
    /// than that with ordinary decimal ticks.
    Log10,
}

/// A shaded x interval of a panel, e.g. where a quantity increases: a translucent rectangle
/// over the panel's full height from `x_start` to `x_end`, drawn over the grid and behind
/// the series (an opaque stacked area hides it). A band narrower than one pixel column is drawn one column wide. Bands are clipped
/// to the figure's x range and do not widen it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Band {
    /// Start of the interval; finite and at most `x_end`.
    pub x_start: f64,
    /// End of the interval; finite.
    pub x_end: f64,
    /// Legend text: one legend entry (a filled square) per distinct non-empty label, and
    /// all bands with the same label are drawn in the colour of the first of them; an
    /// empty label gives no legend entry.
    pub label: String,
    /// Colour, drawn translucent.
    pub color: BandColor,
}

/// One set of axes; all panels of a figure share the x range.
///
/// Construct with [`Panel::new`] or a struct literal ending in `..Panel::default()`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Panel {
    /// Y axis label, including units (e.g. `"h [m]"`).
    pub y_label: String,
    /// Curves drawn in this panel, in their order; [`LineStyle::StackedArea`] series are
    /// drawn first.
    pub series: Vec<Series>,
    /// Linear (the default) or logarithmic y axis.
    #[serde(default)]
    pub y_scale: YScale,
    /// Shaded x intervals, drawn behind the series.
    #[serde(default)]
    pub bands: Vec<Band>,
}

impl Panel {
    /// A linear panel without bands.
    pub fn new(y_label: impl Into<String>, series: Vec<Series>) -> Self {
        Panel {
            y_label: y_label.into(),
            series,
            ..Panel::default()
        }
    }
}

/// A figure of vertically stacked panels sharing one x axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Figure {
    /// Title drawn above the top panel; empty for none.
    pub title: String,
    /// X axis label, including units, drawn under the bottom panel.
    pub x_label: String,
    /// Panels from top to bottom.
    pub panels: Vec<Panel>,
    /// Image width in pixels.
    pub width_px: u32,
    /// Image height in pixels.
    pub height_px: u32,
}

/// Errors from [`render`]: a figure that cannot be drawn.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The plotting backend failed, or the figure cannot be laid out.
    #[error("rendering failed: {0}")]
    Render(String),
    /// There is nothing finite to draw.
    #[error("no finite data to plot in {what}")]
    EmptyData {
        /// What is empty (the figure or a panel).
        what: String,
    },
    /// A [`YScale::Log10`] panel has no positive finite value to draw.
    #[error("nothing positive to draw on a log axis in {what}")]
    NoPositiveData {
        /// The panel.
        what: String,
    },
    /// Part of the figure is malformed, e.g. a band ending before it starts.
    #[error("{what}: {reason}")]
    Invalid {
        /// What is malformed (a band or a series, with its panel).
        what: String,
        /// Why.
        reason: String,
    },
    /// A series has `x` and `y` of different lengths.
    #[error("series {series}: x has {x_len} values but y has {y_len}")]
    LengthMismatch {
        /// Label (or position, if unlabelled) of the series.
        series: String,
        /// Length of `x`.
        x_len: usize,
        /// Length of `y`.
        y_len: usize,
    },
}

/// A figure rendered in memory: the bytes of its PNG file and its SVG document.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    /// The PNG file's bytes.
    pub png: Vec<u8>,
    /// The SVG document.
    pub svg: String,
}

/// Renders `fig` as PNG and SVG in memory, checking it first (equal `x`/`y` lengths,
/// something finite in every panel and something positive in every log panel, bands with
/// finite ends in order, stacked series sharing one `x` on a linear axis, a size of 1 to
/// 16 384 px per side).
pub fn render(fig: &Figure) -> Result<Rendered, PlotError> {
    let prepared = prepare::prepare(fig)?;
    font::ensure_font()?;
    Ok(Rendered {
        png: render::png(fig, &prepared)?,
        svg: render::svg(fig, &prepared)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png_size(bytes: &[u8]) -> (u32, u32) {
        assert!(bytes.len() > 24);
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG magic");
        assert_eq!(&bytes[12..16], b"IHDR");
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        (w, h)
    }

    fn series(label: &str, x: Vec<f64>, y: Vec<f64>, style: LineStyle) -> Series {
        Series {
            label: label.into(),
            x,
            y,
            style,
        }
    }

    fn three_panel() -> Figure {
        let t: Vec<f64> = (0..=600).map(|i| f64::from(i) * 0.5).collect();
        let h: Vec<f64> = t
            .iter()
            .map(|t| 25_000.0 + 3_000.0 * (t / 40.0).sin())
            .collect();
        let mach: Vec<f64> = t
            .iter()
            .map(|t| {
                if (140.0..150.0).contains(t) {
                    f64::NAN
                } else {
                    6.0 - t / 200.0
                }
            })
            .collect();
        let eta: Vec<f64> = t.iter().map(|t| 0.3 + 0.2 * (t / 15.0).cos()).collect();
        Figure {
            title: "Trajectory".into(),
            x_label: "t [s]".into(),
            panels: vec![
                Panel {
                    y_label: "h [m]".into(),
                    series: vec![
                        series("h", t.clone(), h, LineStyle::Solid),
                        series(
                            "h_ref",
                            vec![0.0, 300.0],
                            vec![25_000.0; 2],
                            LineStyle::Dashed,
                        ),
                    ],
                    ..Panel::default()
                },
                Panel {
                    y_label: "Mach [-]".into(),
                    series: vec![series("", t.clone(), mach, LineStyle::Solid)],
                    ..Panel::default()
                },
                Panel {
                    y_label: "η [-]".into(),
                    series: vec![
                        series("η", t.clone(), eta, LineStyle::Solid),
                        series("η_max", vec![0.0, 300.0], vec![0.45; 2], LineStyle::Dashed),
                        series("", vec![50.0, 100.0], vec![0.2, 0.25], LineStyle::Markers),
                    ],
                    ..Panel::default()
                },
            ],
            width_px: 900,
            height_px: 800,
        }
    }

    #[test]
    fn renders_three_panel_png_and_svg() {
        let fig = three_panel();
        let r = render(&fig).unwrap();
        assert_eq!(png_size(&r.png), (900, 800));
        assert!(r.svg.contains("<svg"));
        for label in ["t [s]", "h [m]", "Mach [-]", "η [-]", "Trajectory", "h_ref"] {
            assert!(r.svg.contains(label), "SVG lacks {label:?}");
        }
        // Rendering is deterministic: the same figure gives the same bytes.
        assert_eq!(render(&fig).unwrap(), r);
    }

    #[test]
    fn single_panel_with_markers_and_constant_data() {
        let fig = Figure {
            title: String::new(),
            x_label: "Mach [-]".into(),
            panels: vec![Panel {
                y_label: "h [km]".into(),
                series: vec![
                    series("flat", vec![5.0, 5.0], vec![20.0, 20.0], LineStyle::Solid),
                    series("infeasible", vec![5.0], vec![20.0], LineStyle::Markers),
                ],
                ..Panel::default()
            }],
            width_px: 400,
            height_px: 300,
        };
        assert_eq!(png_size(&render(&fig).unwrap().png), (400, 300));
        let mut tiny = fig.clone();
        tiny.width_px = 0;
        assert!(matches!(render(&tiny), Err(PlotError::Render(_))));
    }

    #[test]
    fn length_mismatch_is_reported() {
        let mut fig = three_panel();
        fig.panels[1].series[0].y.pop();
        fig.panels[1].series[0].label = "Mach".into();
        match render(&fig) {
            Err(PlotError::LengthMismatch {
                series,
                x_len,
                y_len,
            }) => {
                assert!(series.contains("Mach"), "{series}");
                assert_eq!((x_len, y_len), (601, 600));
            }
            other => panic!("expected LengthMismatch, got {other:?}"),
        }
    }

    #[test]
    fn empty_data_is_an_error() {
        let mut fig = three_panel();
        fig.panels.clear();
        assert!(matches!(render(&fig), Err(PlotError::EmptyData { .. })));

        let mut fig = three_panel();
        fig.panels[1].series[0].y.fill(f64::NAN);
        match render(&fig) {
            Err(PlotError::EmptyData { what }) => assert!(what.contains("Mach"), "{what}"),
            other => panic!("expected EmptyData, got {other:?}"),
        }

        let mut fig = three_panel();
        fig.panels[2].series.clear();
        assert!(matches!(render(&fig), Err(PlotError::EmptyData { .. })));
    }

    /// y = sin(0.7 t) over t = 0 … 499.999 s every 1 ms (500 000 samples, a 5000 s flight
    /// at 0.01 s), with a single-sample spike of 5 at t = 250 s; also in `benches/plot.rs`.
    fn large_figure() -> Figure {
        let n = 500_000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let mut y: Vec<f64> = t.iter().map(|t| (t * 0.7).sin()).collect();
        y[250_000] = 5.0;
        Figure {
            title: "500k points".into(),
            x_label: "t [s]".into(),
            panels: vec![Panel {
                y_label: "y [-]".into(),
                series: vec![series("y", t, y, LineStyle::Solid)],
                ..Panel::default()
            }],
            width_px: 1200,
            height_px: 500,
        }
    }

    /// Pixels of exactly `rgb`, per image column: (column, topmost row, bottommost row).
    fn columns_of_colour(png: &[u8], rgb: [u8; 3]) -> Vec<(u32, u32, u32)> {
        let img = image::load_from_memory_with_format(png, image::ImageFormat::Png)
            .unwrap()
            .to_rgb8();
        let (w, h) = img.dimensions();
        (0..w)
            .filter_map(|x| {
                let mut rows = (0..h).filter(|&y| img.get_pixel(x, y).0 == rgb);
                let top = rows.next()?;
                Some((x, top, rows.next_back().unwrap_or(top)))
            })
            .collect()
    }

    /// `<polyline …>` elements of the SVG stroked in `rgb`.
    fn polylines_of_colour(svg: &str, rgb: RgbHex) -> usize {
        svg.split("<polyline")
            .skip(1)
            .filter(|e| {
                e.split('>')
                    .next()
                    .unwrap()
                    .contains(&format!("stroke=\"#{}\"", rgb.0))
            })
            .count()
    }

    /// An SVG colour as plotters writes it (upper-case hex).
    struct RgbHex(&'static str);

    /// PALETTE[0..4] in the SVG's notation (Tableau 10: blue, orange, green, red).
    const BLUE: RgbHex = RgbHex("1F77B4");
    const ORANGE: RgbHex = RgbHex("FF7F0E");
    const GREEN: RgbHex = RgbHex("2CA02C");
    const RED: RgbHex = RgbHex("D62728");

    #[test]
    fn large_series_keeps_its_spike_and_a_small_svg() {
        // Timing is measured by the criterion benchmark `benches/plot.rs`, not asserted here.
        let r = render(&large_figure()).unwrap();
        assert_eq!(png_size(&r.png), (1200, 500));

        // The line's pixels (PALETTE[0], the only series and no legend for one label).
        let cols = columns_of_colour(&r.png, [31, 119, 180]);
        let (x_first, x_last) = (cols[0].0, cols.last().unwrap().0);
        let spike_top = cols.iter().map(|c| c.1).min().unwrap();
        let spike: Vec<_> = cols.iter().filter(|c| c.1 == spike_top).collect();
        // Elsewhere the line is the sine band, y in [-1, 1].
        let band_top = cols
            .iter()
            .map(|c| c.1)
            .filter(|&r| r > spike_top + 20)
            .min()
            .unwrap();
        let band_bottom = cols.iter().map(|c| c.2).max().unwrap();
        // Height of the spike above the band's bottom over the band's height: the axis is
        // linear, so (5 − (−1)) / (1 − (−1)) = 3 for the line's centre; the 3 px stroke adds
        // ≈ 3 px to both on a ≈ 125 px band, hence the tolerance 0.1.
        let ratio = f64::from(band_bottom - spike_top) / f64::from(band_bottom - band_top);
        assert!((ratio - 3.0).abs() < 0.1, "spike/band height ratio {ratio}");
        // The spike is one sample wide: at most the stroke width (3 px) plus one column.
        assert!(spike.len() <= 4, "spike is {} columns wide", spike.len());
        // …at t = 250 s of the drawn 0 … 499.999 s, within 2 px of the 985 px line.
        let at = f64::from(spike[0].0 - x_first) / f64::from(x_last - x_first);
        assert!(
            (at - 250.0 / 499.999).abs() < 2.0 / f64::from(x_last - x_first),
            "{at}"
        );

        // Decimation keeps at most 4 points per pixel column, ≈ 4 × 1100 points of ≈ 9
        // bytes each (≈ 40 kB); all 500 000 points would take more than 4 MB.
        assert!(r.svg.len() < 100_000, "svg is {} bytes", r.svg.len());
    }

    #[test]
    fn non_finite_samples_split_a_line_and_are_not_drawn() {
        // A straight rising line (no hairpin, so one polyline per finite run).
        let x: Vec<f64> = (0..=100).map(f64::from).collect();
        let mut fig = Figure {
            title: String::new(),
            x_label: "x".into(),
            panels: vec![Panel {
                y_label: "y".into(),
                series: vec![series("y", x.clone(), x.clone(), LineStyle::Solid)],
                ..Panel::default()
            }],
            width_px: 400,
            height_px: 300,
        };
        let whole = render(&fig).unwrap();
        assert_eq!(polylines_of_colour(&whole.svg, BLUE), 1);
        // Two gaps (a NaN run and an infinite x) give three runs.
        fig.panels[0].series[0].y[30..35].fill(f64::NAN);
        fig.panels[0].series[0].x[70] = f64::INFINITY;
        let split = render(&fig).unwrap();
        assert_eq!(polylines_of_colour(&split.svg, BLUE), 3);
        // The axis range is still that of the finite data, [0, 100] ± 5 %: the ticks are
        // the same as without the gaps.
        assert_eq!(svg_texts(&split.svg), svg_texts(&whole.svg));
        assert!(
            svg_texts(&split.svg).contains(&"100".to_string()),
            "{:?}",
            svg_texts(&split.svg)
        );
        assert!(!split.svg.to_lowercase().contains("nan"));
        assert!(!split.svg.contains("inf"));
    }

    #[test]
    fn envelope_draws_every_series_and_a_legend_in_the_free_corner() {
        // Three rising lines and three markers: the upper-left corner is free, the upper
        // right (first in the tie order) is crossed.
        let mach: Vec<f64> = (0..40).map(|i| 2.0 + f64::from(i) * 0.1).collect();
        let mut panel = Panel {
            y_label: "h [km]".into(),
            series: Vec::new(),
            ..Panel::default()
        };
        for (k, q) in [20e3, 50e3, 100e3].iter().enumerate() {
            let h: Vec<f64> = mach
                .iter()
                .map(|m| 10.0 + 5.0 * (k as f64 + 1.0) + 2.0 * m + q / 1e4)
                .collect();
            panel.series.push(series(
                &format!("q = {} kPa", q / 1e3),
                mach.clone(),
                h,
                LineStyle::Solid,
            ));
        }
        panel.series.push(series(
            "infeasible",
            vec![2.5, 3.0, 4.5],
            vec![30.0, 35.0, 42.0],
            LineStyle::Markers,
        ));
        let fig = Figure {
            title: "Envelope".into(),
            x_label: "Mach [-]".into(),
            panels: vec![panel],
            width_px: 800,
            height_px: 600,
        };
        let svg = render(&fig).unwrap().svg;
        for label in [
            "Envelope",
            "Mach [-]",
            "h [km]",
            "q = 20 kPa",
            "q = 50 kPa",
            "q = 100 kPa",
            "infeasible",
        ] {
            assert!(svg.contains(label), "SVG lacks {label:?}");
        }
        // Each line is one polyline, plus its legend sample.
        for c in [BLUE, ORANGE, GREEN] {
            assert_eq!(polylines_of_colour(&svg, c), 2);
        }
        // Three markers plus the legend's marker, in the fourth colour.
        let red_circles = svg
            .split("<circle")
            .skip(1)
            .filter(|e| e.contains(&format!("fill=\"#{}\"", RED.0)))
            .count();
        assert_eq!(red_circles, 4);
        // The legend box (semi-transparent white rectangle) is in the upper-left quarter.
        let legend = svg
            .split("<rect")
            .skip(1)
            .find(|e| e.contains("opacity=\"0.85\""))
            .expect("legend box");
        let attr = |name: &str| -> f64 {
            let v = legend.split(&format!(" {name}=\"")).nth(1).unwrap();
            v[..v.find('"').unwrap()].parse().unwrap()
        };
        assert!(
            attr("x") < 400.0 && attr("y") < 300.0,
            "legend at {}, {}",
            attr("x"),
            attr("y")
        );
    }

    /// The PNG as an RGB image.
    fn rgb_image(png: &[u8]) -> image::RgbImage {
        image::load_from_memory_with_format(png, image::ImageFormat::Png)
            .unwrap()
            .to_rgb8()
    }

    /// Rows of column `x` whose pixel is exactly `rgb`.
    fn rows_of(img: &image::RgbImage, x: u32, rgb: Rgb) -> Vec<u32> {
        (0..img.height())
            .filter(|&y| img.get_pixel(x, y).0 == [rgb.0, rgb.1, rgb.2])
            .collect()
    }

    /// Middle row of the (horizontal) stroke of colour `rgb` in column `x`.
    fn stroke_row(img: &image::RgbImage, x: u32, rgb: Rgb) -> f64 {
        let rows = rows_of(img, x, rgb);
        assert!(!rows.is_empty(), "no {rgb:?} in column {x}");
        f64::from(rows[0] + rows[rows.len() - 1]) / 2.0
    }

    /// `c` at the bands' opacity over the grey `bg`, as the bitmap blends it:
    /// (bg × (256 − a) + c × a) / 256 per channel with a = ⌊256 × 0.25⌋ = 64
    /// (`plotters-bitmap`'s `blend_rect_fast`).
    fn band_over(c: Rgb, bg: u8) -> [u8; 3] {
        let a = (256.0 * render::BAND_ALPHA).floor() as u32;
        let mix = |v: u8| ((u32::from(bg) * (256 - a) + u32::from(v) * a) / 256) as u8;
        [mix(c.0), mix(c.1), mix(c.2)]
    }

    /// Columns holding a pixel of band colour `c`: `c` blended over white or over one of the
    /// grid greys (242 light, 215 bold), within 1 per channel (the blender's wide and narrow
    /// paths round differently).
    fn shaded_columns(img: &image::RgbImage, c: Rgb) -> Vec<u32> {
        let targets = [band_over(c, 255), band_over(c, 242), band_over(c, 215)];
        let near = |p: [u8; 3]| {
            targets
                .iter()
                .any(|t| (0..3).all(|i| p[i].abs_diff(t[i]) <= 1))
        };
        (0..img.width())
            .filter(|&x| (0..img.height()).any(|y| near(img.get_pixel(x, y).0)))
            .collect()
    }

    /// Columns of the bold x grid lines (grey 215), read on the middle image row.
    fn bold_columns(img: &image::RgbImage) -> Vec<u32> {
        let y = img.height() / 2;
        (0..img.width())
            .filter(|&x| img.get_pixel(x, y).0 == [215, 215, 215])
            .collect()
    }

    /// The texts of the SVG's `<text>` elements (titles, labels, tick labels).
    fn svg_texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .map(|e| {
                e.split('>')
                    .nth(1)
                    .unwrap()
                    .split('<')
                    .next()
                    .unwrap()
                    .trim()
                    .to_string()
            })
            .collect()
    }

    #[test]
    fn log_axis_puts_ten_halfway_between_one_and_one_hundred() {
        // Horizontal lines at y = 1, 10 and 100 (PALETTE 0, 1, 2; unlabelled, so no legend
        // covers them). On a log10 axis log10(10) = 1 is the midpoint of log10(1) = 0 and
        // log10(100) = 2, so the middle line's row is the mean of the other two, to ±1 px
        // (rows are whole pixels and each stroke's middle is a half-pixel at worst).
        let x = vec![0.0, 10.0];
        let fig = Figure {
            title: String::new(),
            x_label: "t [s]".into(),
            panels: vec![Panel {
                y_label: "W [-]".into(),
                series: [1.0, 10.0, 100.0]
                    .iter()
                    .map(|&v| series("", x.clone(), vec![v; 2], LineStyle::Solid))
                    .collect(),
                y_scale: YScale::Log10,
                ..Panel::default()
            }],
            width_px: 600,
            height_px: 400,
        };
        let r = render(&fig).unwrap();
        let img = rgb_image(&r.png);
        let col = img.width() / 2;
        let (r1, r10, r100) = (
            stroke_row(&img, col, Rgb::BLUE),
            stroke_row(&img, col, Rgb::ORANGE),
            stroke_row(&img, col, Rgb::GREEN),
        );
        assert!(r1 - r100 > 100.0, "lines at rows {r1}, {r10}, {r100}");
        assert!(
            (r10 - (r1 + r100) / 2.0).abs() <= 1.0,
            "10 at row {r10}, 1 at {r1}, 100 at {r100}"
        );
        // The range 1…100 padded by 5 % of its 2 decades holds the powers 1, 10 and 100,
        // labelled as such; a decimal label such as "50" does not appear.
        let texts = svg_texts(&r.svg);
        for label in ["1e0", "1e1", "1e2"] {
            assert!(texts.iter().any(|t| t == label), "{label} not in {texts:?}");
        }
        assert!(!texts.iter().any(|t| t == "50"), "{texts:?}");
        // Light grid lines at 2…9 × 10ⁿ: the decades are ≈ 150 px tall. Between the 1 and
        // 10 lines, eight of them (2, 3, …, 9), in light grey 242.
        let light = (r10 as u32 + 2..r1 as u32 - 1)
            .filter(|&y| img.get_pixel(col, y).0 == [242, 242, 242])
            .count();
        assert_eq!(light, 8);
    }

    #[test]
    fn log_axis_skips_non_positive_values() {
        // y = 2^x for x = 0 … 10: a rising line, one polyline. A zero at x = 3 and a negative
        // value at x = 7 cannot be drawn on a log axis and split it like a NaN: three runs
        // (x = 0…2, 4…6, 8…10), three polylines.
        let x: Vec<f64> = (0..=10).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|v| v.exp2()).collect();
        let mut fig = Figure {
            title: String::new(),
            x_label: "x".into(),
            panels: vec![Panel {
                y_label: "W [-]".into(),
                series: vec![series("W", x, y, LineStyle::Solid)],
                y_scale: YScale::Log10,
                ..Panel::default()
            }],
            width_px: 500,
            height_px: 300,
        };
        let whole = render(&fig).unwrap();
        assert_eq!(polylines_of_colour(&whole.svg, BLUE), 1);
        fig.panels[0].series[0].y[3] = 0.0;
        fig.panels[0].series[0].y[7] = -5.0;
        let split = render(&fig).unwrap();
        assert_eq!(polylines_of_colour(&split.svg, BLUE), 3);
        // The axes still span the positive data (x = 0…10, y = 1…1024): same tick labels.
        assert_eq!(svg_texts(&split.svg), svg_texts(&whole.svg));
        assert!(svg_texts(&split.svg).contains(&"1e3".to_string()));

        // Nothing positive at all: an error naming the panel.
        fig.panels[0].series[0].y = vec![
            0.0,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            0.0,
            -2.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ];
        match render(&fig) {
            Err(e @ PlotError::NoPositiveData { .. }) => {
                let msg = e.to_string();
                assert!(
                    msg.contains("nothing positive to draw on a log axis"),
                    "{msg}"
                );
                assert!(msg.contains("W [-]"), "{msg}");
            }
            other => panic!("expected NoPositiveData, got {other:?}"),
        }
    }

    /// Markers at (0, 0) and (10, 1), corner to corner (away from the middle rows), and
    /// `bands`; unlabelled markers, 600 × 300 px. The x axis spans 0…10 ± 5 %.
    fn banded(bands: Vec<Band>) -> Figure {
        Figure {
            title: String::new(),
            x_label: "t [s]".into(),
            panels: vec![Panel {
                y_label: "W [-]".into(),
                series: vec![series(
                    "",
                    vec![0.0, 10.0],
                    vec![0.0, 1.0],
                    LineStyle::Markers,
                )],
                bands,
                ..Panel::default()
            }],
            width_px: 600,
            height_px: 300,
        }
    }

    /// plotters' own column of x (0…10), from the bold grid lines of the ticks: the first
    /// at x = 0 and the last at x = 10 (the axis spans −0.5…10.5; its ticks are 0 and 10
    /// and equally spaced ones between, checked against the SVG's tick labels).
    fn column_of_x(img: &image::RgbImage, svg: &str) -> impl Fn(f64) -> f64 {
        let texts = svg_texts(svg);
        assert!(
            texts.contains(&"0".into()) && texts.contains(&"10".into()),
            "{texts:?}"
        );
        let bold = bold_columns(img);
        assert!(bold.len() >= 2, "{bold:?}");
        let (c0, c10) = (f64::from(bold[0]), f64::from(*bold.last().unwrap()));
        move |x| c0 + (c10 - c0) * x / 10.0
    }

    #[test]
    fn band_shades_its_columns_and_no_others() {
        let band = |a, b| Band {
            x_start: a,
            x_end: b,
            label: String::new(),
            color: Rgb::RED,
        };
        let fig = banded(vec![band(2.0, 4.0)]);
        let r = render(&fig).unwrap();
        let img = rgb_image(&r.png);
        let col = column_of_x(&img, &r.svg);
        let (c2, c4) = (col(2.0), col(4.0));
        // The shaded columns run from x = 2 to x = 4, ±1 px for the rounding to whole columns;
        // every column between is shaded (over white or under a grid line).
        let shaded = shaded_columns(&img, Rgb::RED);
        let (first, last) = (f64::from(shaded[0]), f64::from(*shaded.last().unwrap()));
        assert!(
            (first - c2).abs() <= 1.0,
            "band starts at {first}, x = 2 at {c2}"
        );
        assert!(
            (last - c4).abs() <= 1.0,
            "band ends at {last}, x = 4 at {c4}"
        );
        assert_eq!(shaded.len() as u32, shaded.last().unwrap() - shaded[0] + 1);
        // Over the full height of the plot: in a shaded column, the band colour over white
        // runs from the top of the plot to its bottom, i.e. as tall as the y axis line
        // (the black column left of the plot), less the grid rows.
        let mid = shaded[shaded.len() / 2];
        let tinted: Vec<u32> = (0..img.height())
            .filter(|&y| img.get_pixel(mid, y).0 != [255, 255, 255])
            .collect();
        let axis_col = (0..img.width())
            .max_by_key(|&x| {
                (0..img.height())
                    .filter(|&y| img.get_pixel(x, y).0 == [0, 0, 0])
                    .count()
            })
            .unwrap();
        let axis: Vec<u32> = (0..img.height())
            .filter(|&y| img.get_pixel(axis_col, y).0 == [0, 0, 0])
            .collect();
        assert!(
            tinted[0].abs_diff(axis[0]) <= 1,
            "{} vs {}",
            tinted[0],
            axis[0]
        );
        assert!(
            tinted.last().unwrap().abs_diff(*axis.last().unwrap()) <= 1,
            "{} vs {}",
            tinted.last().unwrap(),
            axis.last().unwrap()
        );

        // Translucent: the grid shows through it. The SVG rectangle has opacity 0.25.
        assert!(r
            .svg
            .contains(&format!("opacity=\"0.25\" fill=\"#{}\"", RED.0)));

        // Bad bands are refused with an error naming them.
        let mut bad = banded(vec![band(4.0, 2.0)]);
        bad.panels[0].bands[0].label = "W₂ rises".into();
        match render(&bad) {
            Err(PlotError::Invalid { what, reason }) => {
                assert!(what.contains("W₂ rises"), "{what}");
                assert!(reason.contains("after"), "{reason}");
            }
            other => panic!("expected Invalid, got {other:?}"),
        }
        for (a, b) in [(f64::NAN, 1.0), (1.0, f64::INFINITY)] {
            assert!(matches!(
                render(&banded(vec![band(a, b)])),
                Err(PlotError::Invalid { what, .. }) if what.contains("band #1")
            ));
        }
    }

    #[test]
    fn narrow_bands_are_at_least_one_pixel_wide() {
        // A band of zero width at x = 5 (on the bold grid line of the tick 5) and one of
        // 1e-9 at x = 7: each covers one column, at plotters' column of its x ±1 px.
        let band = |x: f64, w: f64, color| Band {
            x_start: x,
            x_end: x + w,
            label: String::new(),
            color,
        };
        let fig = banded(vec![
            band(5.0, 0.0, Rgb::GREEN),
            band(7.0, 1e-9, Rgb::PURPLE),
        ]);
        let r = render(&fig).unwrap();
        let img = rgb_image(&r.png);
        let col = column_of_x(&img, &r.svg);
        for (x, c) in [(5.0, Rgb::GREEN), (7.0, Rgb::PURPLE)] {
            let shaded = shaded_columns(&img, c);
            assert_eq!(shaded.len(), 1, "{c:?}: {shaded:?}");
            assert!(
                (f64::from(shaded[0]) - col(x)).abs() <= 1.0,
                "{shaded:?} vs {}",
                col(x)
            );
        }
        assert_eq!(r.svg.matches("width=\"1\" height=").count(), 2);
    }

    #[test]
    fn bands_of_one_label_share_a_colour_and_a_legend_entry() {
        // Three bands: two labelled "saturation" (red, then blue: the first's colour wins),
        // one "reference step" (purple). Legend: the two labels once each (and the marker
        // series has no label): two entries, so a legend is drawn.
        let band = |a, b, label: &str, color| Band {
            x_start: a,
            x_end: b,
            label: label.into(),
            color,
        };
        let fig = banded(vec![
            band(1.0, 2.0, "saturation", Rgb::RED),
            band(6.0, 6.5, "saturation", Rgb::BLUE),
            band(8.0, 9.0, "reference step", Rgb::PURPLE),
        ]);
        let r = render(&fig).unwrap();
        let texts = svg_texts(&r.svg);
        assert_eq!(texts.iter().filter(|t| *t == "saturation").count(), 1);
        assert_eq!(texts.iter().filter(|t| *t == "reference step").count(), 1);
        // Red: the two bands and the legend square; blue: nothing translucent.
        let translucent = |c: &RgbHex| {
            r.svg
                .matches(&format!("opacity=\"0.25\" fill=\"#{}\"", c.0))
                .count()
        };
        assert_eq!(translucent(&RED), 3);
        assert_eq!(translucent(&BLUE), 0);
        assert_eq!(translucent(&RgbHex("9467BD")), 2);
        // In the bitmap, the second band is red too, at x = 6…6.5.
        let img = rgb_image(&r.png);
        let col = column_of_x(&img, &r.svg);
        let red = shaded_columns(&img, Rgb::RED);
        assert!(red.iter().any(|&c| (f64::from(c) - col(6.25)).abs() < 1.0));
        assert!(shaded_columns(&img, Rgb::BLUE).is_empty());
    }

    /// Four stacked layers over x = 0…10 (11 samples), constant: +1 (blue), +2 (orange),
    /// −1 (green), +0.5 (red), and two reference lines (purple, brown) at y = 0 and
    /// y = 3.5 over x = 0…0.3 only. Unlabelled, no legend.
    fn stacked_figure() -> Figure {
        let x: Vec<f64> = (0..=10).map(f64::from).collect();
        let layer = |v: f64| series("", x.clone(), vec![v; x.len()], LineStyle::StackedArea);
        Figure {
            title: String::new(),
            x_label: "t [s]".into(),
            panels: vec![Panel::new(
                "dW₂/dt terms",
                vec![
                    layer(1.0),
                    layer(2.0),
                    layer(-1.0),
                    layer(0.5),
                    series("", vec![0.0, 0.3], vec![0.0; 2], LineStyle::Solid),
                    series("", vec![0.0, 0.3], vec![3.5; 2], LineStyle::Solid),
                ],
            )],
            width_px: 600,
            height_px: 400,
        }
    }

    #[test]
    fn stacked_areas_fill_from_zero_to_the_sums() {
        let fig = stacked_figure();
        let r = render(&fig).unwrap();
        let img = rgb_image(&r.png);
        // Rows of the values, from the reference lines at y = 0 and y = 3.5 (lines and areas
        // share plotters' y mapping), linear in between: row(v) = row0 + (row3.5 − row0) v/3.5.
        let ref_col = (0..img.width())
            .find(|&x| !rows_of(&img, x, Rgb::BROWN).is_empty())
            .unwrap()
            + 2;
        let (row0, row35) = (
            stroke_row(&img, ref_col, Rgb::PURPLE),
            stroke_row(&img, ref_col, Rgb::BROWN),
        );
        let row = |v: f64| row0 + (row35 - row0) * v / 3.5;
        // The column at x = 5 (middle of the plot), bottom to top: green −1…0, blue 0…1,
        // orange 1…3 (1 + 2), red 3…3.5 (the sum of the positive values 1 + 2 + 0.5), each
        // within 1.5 px (whole rows, and a layer's top row is its upper value's row).
        let col = img.width() / 2 + 20;
        for (c, lo, hi) in [
            (Rgb::GREEN, -1.0, 0.0),
            (Rgb::BLUE, 0.0, 1.0),
            (Rgb::ORANGE, 1.0, 3.0),
            (Rgb::RED, 3.0, 3.5),
        ] {
            let rows = rows_of(&img, col, c);
            assert!(!rows.is_empty(), "{c:?} missing");
            let (top, bottom) = (f64::from(rows[0]), f64::from(*rows.last().unwrap()));
            // Contiguous: an opaque fill.
            assert_eq!(
                rows.len() as u32,
                rows.last().unwrap() - rows[0] + 1,
                "{c:?}"
            );
            assert!(
                (top - row(hi)).abs() <= 1.5,
                "{c:?} top {top}, {hi} at {}",
                row(hi)
            );
            assert!(
                (bottom - row(lo)).abs() <= 1.5,
                "{c:?} bottom {bottom}, {lo} at {}",
                row(lo)
            );
        }
        // Nothing stacked above 3.5 or below −1 in that column.
        let layers = [Rgb::GREEN, Rgb::BLUE, Rgb::ORANGE, Rgb::RED];
        let coloured: Vec<u32> = (0..img.height())
            .filter(|&y| {
                let p = img.get_pixel(col, y).0;
                layers.iter().any(|c| p == [c.0, c.1, c.2])
            })
            .collect();
        assert_eq!(
            coloured.len() as u32,
            coloured.last().unwrap() - coloured[0] + 1,
            "the layers tile the column without gaps"
        );
        // The SVG draws each layer as one polygon.
        assert_eq!(r.svg.matches("<polygon").count(), 4);

        // Stacked layers need one shared x, equal lengths and a linear axis.
        let mut bad = stacked_figure();
        bad.panels[0].series[1].x[4] = 4.5;
        assert!(
            matches!(render(&bad), Err(PlotError::Invalid { what, .. }) if what.contains("#2"))
        );
        let mut bad = stacked_figure();
        bad.panels[0].series[2].y.pop();
        assert!(matches!(
            render(&bad),
            Err(PlotError::LengthMismatch {
                x_len: 11,
                y_len: 10,
                ..
            })
        ));
        let mut bad = stacked_figure();
        bad.panels[0].y_scale = YScale::Log10;
        match render(&bad) {
            Err(PlotError::Invalid { reason, .. }) => {
                assert!(reason.contains("linear"), "{reason}")
            }
            other => panic!("expected Invalid, got {other:?}"),
        }
    }

    #[test]
    fn long_stacked_series_keep_a_one_sample_spike() {
        // 10⁶ samples over 0…1000 s; unlabelled layers (no legend) 1 + 0.5 sin t (blue)
        // and 1 (orange), whose orange layer jumps to 6 at the single sample t = 600 s. Reduced per pixel column,
        // the spike's column still stacks orange up to ≈ 1.5 + 6 = 7.5: at least 4× as tall
        // as the orange layer elsewhere (1 of a ≈ 2.5 stack).
        let n = 1_000_000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let a: Vec<f64> = t.iter().map(|t| 1.0 + 0.5 * t.sin()).collect();
        let mut b = vec![1.0; n];
        b[600_000] = 6.0;
        let fig = Figure {
            title: String::new(),
            x_label: "t [s]".into(),
            panels: vec![Panel::new(
                "terms",
                vec![
                    series("", t.clone(), a, LineStyle::StackedArea),
                    series("", t, b, LineStyle::StackedArea),
                ],
            )],
            width_px: 1200,
            height_px: 500,
        };
        let r = render(&fig).unwrap();
        let img = rgb_image(&r.png);
        let heights: Vec<(u32, usize)> = (0..img.width())
            .map(|x| (x, rows_of(&img, x, Rgb::ORANGE).len()))
            .filter(|c| c.1 > 0)
            .collect();
        let (spike_col, spike) = *heights.iter().max_by_key(|c| c.1).unwrap();
        let mut usual: Vec<usize> = heights.iter().map(|c| c.1).collect();
        usual.sort_unstable();
        let median = usual[usual.len() / 2];
        assert!(spike >= 4 * median, "spike {spike} px, usual {median} px");
        // One column wide.
        assert_eq!(heights.iter().filter(|c| c.1 > 2 * median).count(), 1);
        // At t = 600 s of the drawn 0…999.999 s, within 2 px.
        let (first, last) = (heights[0].0, heights.last().unwrap().0);
        let at = f64::from(spike_col - first) / f64::from(last - first);
        assert!(
            (at - 600.0 / 999.999).abs() < 2.0 / f64::from(last - first),
            "{at}"
        );
        // Per column and layer at most one staircase step: a small SVG (≈ 8 bytes per
        // vertex, ≤ 4 vertices per column and layer).
        assert!(r.svg.len() < 120_000, "svg is {} bytes", r.svg.len());
    }

    #[test]
    fn log_panel_with_bands_over_a_stacked_panel() {
        // The `verify flight` layout: W₀, W₁ on a log axis with bands where W₁ rises (two
        // causes), over the terms of a rate as stacked areas with their total on top.
        let t: Vec<f64> = (0..=2000).map(|i| f64::from(i) * 0.5).collect();
        let w0: Vec<f64> = t.iter().map(|t| 1e3 * (-t / 100.0).exp()).collect();
        let w1: Vec<f64> = t.iter().map(|t| 1e-2 * (1.5 + (t / 40.0).sin())).collect();
        let a: Vec<f64> = t.iter().map(|t| -1.0 - 0.5 * (t / 30.0).sin()).collect();
        let b: Vec<f64> = t.iter().map(|t| 0.8 + 0.3 * (t / 20.0).cos()).collect();
        let total: Vec<f64> = a.iter().zip(&b).map(|(a, b)| a + b).collect();
        let band = |x_start, x_end, label: &str, color| Band {
            x_start,
            x_end,
            label: label.into(),
            color,
        };
        let fig = Figure {
            title: "verify flight".into(),
            x_label: "t [s]".into(),
            panels: vec![
                Panel {
                    y_label: "W [m²/s³]".into(),
                    series: vec![
                        series("W₀", t.clone(), w0, LineStyle::Solid),
                        series("W₁", t.clone(), w1, LineStyle::Solid),
                    ],
                    y_scale: YScale::Log10,
                    bands: vec![
                        band(100.0, 160.0, "W₁ ↑: saturation", Rgb::RED),
                        band(350.0, 410.0, "W₁ ↑: reference step", Rgb::PURPLE),
                        band(600.0, 660.0, "W₁ ↑: saturation", Rgb::RED),
                    ],
                },
                Panel::new(
                    "dW₁/dt [m²/s⁴]",
                    vec![
                        series("damping", t.clone(), a, LineStyle::StackedArea),
                        series("tracking", t.clone(), b, LineStyle::StackedArea),
                        series("dW₁/dt", t, total, LineStyle::Solid),
                    ],
                ),
            ],
            width_px: 1000,
            height_px: 700,
        };
        let r = render(&fig).unwrap();
        assert_eq!(png_size(&r.png), (1000, 700));
        let texts = svg_texts(&r.svg);
        // W₀ spans 1e3 … 2e-6 (9 decades), W₁ 5e-3 … 2.5e-2: decade labels only.
        assert!(texts.contains(&"1e0".to_string()), "{texts:?}");
        // One legend entry per series and per band label.
        for label in [
            "W₀",
            "W₁",
            "W₁ ↑: saturation",
            "W₁ ↑: reference step",
            "damping",
            "tracking",
            "dW₁/dt",
        ] {
            assert_eq!(texts.iter().filter(|t| *t == label).count(), 1, "{label}");
        }
    }
}
