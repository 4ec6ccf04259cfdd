//! Figure rendering: stacked x–y panels written as PNG and SVG.
//!
//! A [`Figure`] holds one or more [`Panel`]s stacked vertically that share
//! one x axis (e.g. altitude, Mach and η over time), or a single panel for an
//! ordinary x–y plot. [`render`] draws it into memory; [`write_figure`] writes it to
//! `<stem>.png` and `<stem>.svg`, each whole through [`crate::atomic`].
//!
//! Non-finite points split a line into separate segments; long series are
//! decimated per pixel column (first/min/max/last) so that spikes survive.
//! Text uses the embedded DejaVu Sans font, so no system fonts are needed.
//!
//! The jobs live in their own files: `prepare` (checking a figure, finite segments, axis
//! ranges), `ticks` (range margins and tick labels), `decimate` (per-column min/max and
//! marker thinning), `legend` (the free corner), `render` (drawing with plotters) and
//! `font` (the embedded font). Only this file is public.
//!
//! Compiled with the cargo feature `plot` (on by default).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

mod decimate;
mod font;
mod legend;
mod prepare;
mod render;
mod ticks;

/// A data point `(x, y)`.
type Pt = (f64, f64);

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LineStyle {
    /// Continuous line.
    Solid,
    /// Dashed line, e.g. for reference values or limits.
    Dashed,
    /// Small filled circles at each point, no connecting line.
    Markers,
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

/// One set of axes; all panels of a figure share the x range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Panel {
    /// Y axis label, including units (e.g. `"h [m]"`).
    pub y_label: String,
    /// Curves drawn in this panel.
    pub series: Vec<Series>,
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

/// Errors from [`write_figure`].
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Creating, writing or renaming an output file failed.
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        /// File the operation was on.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The plotting backend failed, or the figure cannot be laid out.
    #[error("rendering failed: {0}")]
    Render(String),
    /// There is nothing finite to draw.
    #[error("no finite data to plot in {what}")]
    EmptyData {
        /// What is empty (the figure or a panel).
        what: String,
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

/// A figure rendered in memory: what [`write_figure`] writes.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    /// The PNG file's bytes.
    pub png: Vec<u8>,
    /// The SVG document.
    pub svg: String,
}

/// Renders `fig` as PNG and SVG in memory, checking it first (equal `x`/`y` lengths,
/// something finite in every panel, a size of 1 to 16 384 px per side).
pub fn render(fig: &Figure) -> Result<Rendered, PlotError> {
    let prepared = prepare::prepare(fig)?;
    font::ensure_font()?;
    Ok(Rendered {
        png: render::png(fig, &prepared)?,
        svg: render::svg(fig, &prepared)?,
    })
}

/// Renders `fig` to `<stem>.png` and `<stem>.svg` and returns both paths
/// (PNG first).
///
/// `stem` is a path without extension, e.g. `out/fig3_trajectory`; the
/// extension is appended, not substituted, so dots in the stem are kept.
/// Both images are rendered before anything is written; each file is then written whole
/// ([`crate::atomic::write`]: a temporary file in the same directory persisted onto its
/// name), so an interrupted run never leaves a truncated figure or a temporary file. The
/// directory must exist.
pub fn write_figure(fig: &Figure, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let png_path = append_ext(stem, "png")?;
    let svg_path = append_ext(stem, "svg")?;
    let r = render(fig)?;
    let io = |e: crate::atomic::WriteError| PlotError::Io {
        path: e.path,
        source: e.source,
    };
    crate::atomic::write(&png_path, &r.png).map_err(io)?;
    crate::atomic::write(&svg_path, r.svg.as_bytes()).map_err(io)?;
    Ok(vec![png_path, svg_path])
}

/// `stem` + `.` + `ext`, keeping any dots already in the stem.
fn append_ext(stem: &Path, ext: &str) -> Result<PathBuf, PlotError> {
    if stem.file_name().is_none() {
        return Err(PlotError::Io {
            path: stem.to_path_buf(),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "output stem has no file name",
            ),
        });
    }
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    Ok(PathBuf::from(s))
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
                },
                Panel {
                    y_label: "Mach [-]".into(),
                    series: vec![series("", t.clone(), mach, LineStyle::Solid)],
                },
                Panel {
                    y_label: "η [-]".into(),
                    series: vec![
                        series("η", t.clone(), eta, LineStyle::Solid),
                        series("η_max", vec![0.0, 300.0], vec![0.45; 2], LineStyle::Dashed),
                        series("", vec![50.0, 100.0], vec![0.2, 0.25], LineStyle::Markers),
                    ],
                },
            ],
            width_px: 900,
            height_px: 800,
        }
    }

    #[test]
    fn renders_three_panel_png_and_svg() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("fig.traj");
        let fig = three_panel();
        let paths = write_figure(&fig, &stem).unwrap();
        assert_eq!(
            paths,
            vec![
                dir.path().join("fig.traj.png"),
                dir.path().join("fig.traj.svg")
            ]
        );
        let png = std::fs::read(&paths[0]).unwrap();
        assert_eq!(png_size(&png), (900, 800));
        let svg = std::fs::read_to_string(&paths[1]).unwrap();
        assert!(svg.contains("<svg"));
        for label in ["t [s]", "h [m]", "Mach [-]", "η [-]", "Trajectory", "h_ref"] {
            assert!(svg.contains(label), "SVG lacks {label:?}");
        }
        // Only the two final files remain: no temporaries.
        let mut names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["fig.traj.png", "fig.traj.svg"]);

        // Overwriting an existing figure works too.
        write_figure(&fig, &stem).unwrap();
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn single_panel_with_markers_and_constant_data() {
        let dir = tempfile::tempdir().unwrap();
        let fig = Figure {
            title: String::new(),
            x_label: "Mach [-]".into(),
            panels: vec![Panel {
                y_label: "h [km]".into(),
                series: vec![
                    series("flat", vec![5.0, 5.0], vec![20.0, 20.0], LineStyle::Solid),
                    series("infeasible", vec![5.0], vec![20.0], LineStyle::Markers),
                ],
            }],
            width_px: 400,
            height_px: 300,
        };
        let paths = write_figure(&fig, &dir.path().join("flat")).unwrap();
        assert_eq!(png_size(&std::fs::read(&paths[0]).unwrap()), (400, 300));
        let mut tiny = fig.clone();
        tiny.width_px = 0;
        assert!(matches!(
            write_figure(&tiny, &dir.path().join("tiny")),
            Err(PlotError::Render(_))
        ));
    }

    #[test]
    fn length_mismatch_is_reported() {
        let mut fig = three_panel();
        fig.panels[1].series[0].y.pop();
        fig.panels[1].series[0].label = "Mach".into();
        let dir = tempfile::tempdir().unwrap();
        match write_figure(&fig, &dir.path().join("bad")) {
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
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn empty_data_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let mut fig = three_panel();
        fig.panels.clear();
        assert!(matches!(
            write_figure(&fig, &dir.path().join("e")),
            Err(PlotError::EmptyData { .. })
        ));

        let mut fig = three_panel();
        fig.panels[1].series[0].y.fill(f64::NAN);
        match write_figure(&fig, &dir.path().join("e")) {
            Err(PlotError::EmptyData { what }) => assert!(what.contains("Mach"), "{what}"),
            other => panic!("expected EmptyData, got {other:?}"),
        }

        let mut fig = three_panel();
        fig.panels[2].series.clear();
        assert!(matches!(
            write_figure(&fig, &dir.path().join("e")),
            Err(PlotError::EmptyData { .. })
        ));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn missing_directory_is_io_error_and_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("nope").join("fig");
        match write_figure(&three_panel(), &stem) {
            Err(PlotError::Io { path, .. }) => assert_eq!(path, dir.path().join("nope/fig.png")),
            other => panic!("expected Io, got {other:?}"),
        }
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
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
        let ticks = |svg: &str| -> Vec<String> {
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
        };
        assert_eq!(ticks(&split.svg), ticks(&whole.svg));
        assert!(
            ticks(&split.svg).contains(&"100".to_string()),
            "{:?}",
            ticks(&split.svg)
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

    #[test]
    fn render_is_what_write_figure_writes() {
        let dir = tempfile::tempdir().unwrap();
        let fig = three_panel();
        let paths = write_figure(&fig, &dir.path().join("f")).unwrap();
        let r = render(&fig).unwrap();
        assert_eq!(std::fs::read(&paths[0]).unwrap(), r.png);
        assert_eq!(std::fs::read_to_string(&paths[1]).unwrap(), r.svg);
    }
}
