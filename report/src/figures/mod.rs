//! The figures of every command, and the one writer of figure files.
//!
//! Each submodule arranges the results of one analysis into [`waverider_plot::Figure`]s and
//! writes them with [`write_figure`]: rendered once in memory, then `<stem>.png` and
//! `<stem>.svg` each written whole through [`waverider_analysis::atomic`]. The writers return
//! the [`WrittenFigure`]s, which keep the PNG's bytes so that the report embeds exactly what
//! was written without reading it back.

pub mod campaign;
pub mod laws;
pub mod manifold;
pub mod paper;
pub mod schedule;
pub mod tune;
pub mod verify;

use crate::error::ReportError;
use std::path::{Path, PathBuf};
use waverider_plot::{render, Figure};

/// A figure written as `<stem>.png` and `<stem>.svg`, with the PNG file's bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct WrittenFigure {
    /// The PNG file.
    pub png: PathBuf,
    /// The SVG file.
    pub svg: PathBuf,
    /// The bytes written to [`WrittenFigure::png`].
    pub png_bytes: Vec<u8>,
}

impl WrittenFigure {
    /// The file stem (`fig4_altitude_vs_distance`).
    pub fn stem(&self) -> String {
        self.png
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    }

    /// The two files, PNG first.
    pub fn paths(&self) -> [&Path; 2] {
        [&self.png, &self.svg]
    }
}

/// The files of `figures`, PNG before SVG for each, in the order written.
pub fn paths(figures: &[WrittenFigure]) -> Vec<PathBuf> {
    figures
        .iter()
        .flat_map(|f| f.paths().map(Path::to_path_buf))
        .collect()
}

/// Renders `fig` to `<stem>.png` and `<stem>.svg` and returns what was written.
///
/// `stem` is a path without extension, e.g. `out/fig3_trajectory`; the extension is
/// appended, not substituted, so dots in the stem are kept. Both images are rendered before
/// anything is written; each file is then written whole
/// ([`waverider_analysis::atomic::write`]: a temporary file in the same directory persisted
/// onto its name), so an interrupted run never leaves a truncated figure or a temporary
/// file. The directory must exist.
pub fn write_figure(fig: &Figure, stem: &Path) -> Result<WrittenFigure, ReportError> {
    let png = append_ext(stem, "png")?;
    let svg = append_ext(stem, "svg")?;
    let r = render(fig)?;
    waverider_analysis::atomic::write(&png, &r.png)?;
    waverider_analysis::atomic::write(&svg, r.svg.as_bytes())?;
    Ok(WrittenFigure {
        png,
        svg,
        png_bytes: r.png,
    })
}

/// `stem` + `.` + `ext`, keeping any dots already in the stem.
fn append_ext(stem: &Path, ext: &str) -> Result<PathBuf, ReportError> {
    if stem.file_name().is_none() {
        return Err(ReportError::Io {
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
    use waverider_plot::{LineStyle, Panel, PlotError, Rgb, Series};

    /// Two panels (colours are per panel, PALETTE\[i\] for a panel's series i): a rising
    /// line "rise" (x = y = 0…100, blue) alone in the upper panel; a falling line "fall"
    /// (blue) and a flat one "flat" (orange) in the lower panel.
    fn two_panel() -> Figure {
        let x: Vec<f64> = (0..=100).map(f64::from).collect();
        let s = |label: &str, y: Vec<f64>| Series {
            label: label.into(),
            x: x.clone(),
            y,
            style: LineStyle::Solid,
        };
        Figure {
            title: "Written".into(),
            x_label: "t [s]".into(),
            panels: vec![
                Panel::new("up [m]", vec![s("rise", x.clone())]),
                Panel::new(
                    "down [-]",
                    vec![
                        s("fall", x.iter().map(|v| 100.0 - v).collect()),
                        s("flat", vec![50.0; x.len()]),
                    ],
                ),
            ],
            width_px: 640,
            height_px: 480,
        }
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut n: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        n.sort();
        n
    }

    /// The written files, read back and decoded independently of the renderer: the PNG by
    /// `image` has the figure's size and each series' colour where the series is (the
    /// rising line in the upper half, the falling and the flat line in the lower half); the
    /// SVG has every label and one polyline per series stroked in its colour, plus one per
    /// legend sample.
    #[test]
    fn written_files_decode_to_the_figure() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("fig.two");
        let w = write_figure(&two_panel(), &stem).unwrap();
        assert_eq!(w.png, dir.path().join("fig.two.png"));
        assert_eq!(w.svg, dir.path().join("fig.two.svg"));
        assert_eq!(w.stem(), "fig.two");
        let bytes = std::fs::read(&w.png).unwrap();
        assert_eq!(bytes, w.png_bytes, "the bytes kept are the bytes written");
        let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
            .unwrap()
            .to_rgb8();
        assert_eq!(img.dimensions(), (640, 480));
        let is = |x: u32, y: u32, c: Rgb| img.get_pixel(x, y).0 == [c.0, c.1, c.2];
        let half = img.height() / 2;
        // (column, row) of every pixel of colour `c` in the rows `rows`.
        let pixels = |c: Rgb, rows: std::ops::Range<u32>| -> Vec<(u32, u32)> {
            rows.flat_map(|y| (0..img.width()).map(move |x| (x, y)))
                .filter(|&(x, y)| is(x, y, c))
                .collect()
        };
        // The upper panel: the rising line, blue, from its lower left to its upper right.
        let up = pixels(Rgb::BLUE, 0..half);
        assert!(up.len() > 50, "{} blue pixels above the middle", up.len());
        let left = up.iter().min_by_key(|p| p.0).unwrap();
        let right = up.iter().max_by_key(|p| p.0).unwrap();
        assert!(
            right.0 - left.0 > 400,
            "the line spans the plot: {left:?} … {right:?}"
        );
        assert!(left.1 > right.1 + 100, "it rises: {left:?} … {right:?}");
        assert!(pixels(Rgb::ORANGE, 0..half).is_empty(), "no orange above");
        // The lower panel: the falling line in blue (from upper left to lower right) and
        // the flat line in orange, on one row band; no third colour anywhere.
        let down = pixels(Rgb::BLUE, half..img.height());
        let left = down.iter().min_by_key(|p| p.0).unwrap();
        let right = down.iter().max_by_key(|p| p.0).unwrap();
        assert!(right.1 > left.1 + 100, "it falls: {left:?} … {right:?}");
        let flat = pixels(Rgb::ORANGE, half..img.height());
        assert!(flat.len() > 50, "{} orange pixels", flat.len());
        // The flat line fills one row across the plot (the legend's sample is short).
        let widest = (half..img.height())
            .map(|y| flat.iter().filter(|p| p.1 == y).count())
            .max()
            .unwrap();
        assert!(widest > 400, "the flat line's longest row has {widest} px");
        assert!(pixels(Rgb::GREEN, 0..img.height()).is_empty());
        let svg = std::fs::read_to_string(&w.svg).unwrap();
        // "rise", alone in its panel, gets no legend entry.
        for label in ["Written", "t [s]", "up [m]", "down [-]", "fall", "flat"] {
            assert!(svg.contains(label), "SVG lacks {label:?}");
        }
        for (hex, expected) in [("1F77B4", 3), ("FF7F0E", 2), ("2CA02C", 0)] {
            let lines = svg
                .split("<polyline")
                .skip(1)
                .filter(|e| {
                    e.split('>')
                        .next()
                        .unwrap()
                        .contains(&format!("stroke=\"#{hex}\""))
                })
                .count();
            // Blue: "rise" (alone in its panel, so no legend), "fall" and its legend
            // sample; orange: "flat" and its legend sample.
            assert_eq!(lines, expected, "polylines in #{hex}");
        }
        // Only the two final files: no temporaries; overwriting works.
        assert_eq!(names(dir.path()), ["fig.two.png", "fig.two.svg"]);
        write_figure(&two_panel(), &stem).unwrap();
        assert_eq!(names(dir.path()), ["fig.two.png", "fig.two.svg"]);
        assert_eq!(
            paths(std::slice::from_ref(&w)),
            vec![w.png.clone(), w.svg.clone()]
        );
    }

    #[test]
    fn a_figure_that_cannot_be_drawn_writes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let mut fig = two_panel();
        fig.panels[1].series[0].y.pop();
        assert!(matches!(
            write_figure(&fig, &dir.path().join("bad")),
            Err(ReportError::Plot(PlotError::LengthMismatch { .. }))
        ));
        assert!(names(dir.path()).is_empty());
    }

    #[test]
    fn missing_directory_is_io_error_and_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("nope").join("fig");
        match write_figure(&two_panel(), &stem) {
            Err(e @ ReportError::Io { .. }) => {
                let ReportError::Io { ref path, .. } = e else {
                    unreachable!()
                };
                assert_eq!(path, &dir.path().join("nope/fig.png"));
                assert!(!e.is_bad_input());
                assert!(e.to_string().contains("nope/fig.png"), "{e}");
            }
            other => panic!("expected Io, got {other:?}"),
        }
        assert!(names(dir.path()).is_empty());
    }
}
