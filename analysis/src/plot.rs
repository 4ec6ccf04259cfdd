//! Figure rendering: stacked x–y panels written as PNG and SVG.
//!
//! A [`Figure`] holds one or more [`Panel`]s stacked vertically that share
//! one x axis (e.g. altitude, Mach and η over time), or a single panel for an
//! ordinary x–y plot. [`write_figure`] renders it to `<stem>.png` and
//! `<stem>.svg`, each written whole through a temporary file and a rename.
//!
//! Non-finite points split a line into separate segments; long series are
//! decimated per pixel column (first/min/max/last) so that spikes survive.
//! Text uses the embedded DejaVu Sans font (licence in
//! `assets/DejaVuSans-LICENSE.txt`), so no system fonts are needed.

use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::register_font;
use serde::{Deserialize, Serialize};

/// The font embedded into the binary and registered as `"sans-serif"`.
static FONT_BYTES: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/DejaVuSans.ttf"
));

/// Font family name used for every text element.
const FONT: &str = "sans-serif";

/// Colour cycle (Tableau 10), distinct per series within a panel.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Largest accepted image side, to keep the bitmap allocation sane.
const MAX_SIDE_PX: u32 = 16_384;

/// Relative margin added on each side of the data range.
const RANGE_MARGIN: f64 = 0.05;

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

/// Renders `fig` to `<stem>.png` and `<stem>.svg` and returns both paths
/// (PNG first).
///
/// `stem` is a path without extension, e.g. `out/fig3_trajectory`; the
/// extension is appended, not substituted, so dots in the stem are kept.
/// Each file is first written to a hidden temporary file in the same
/// directory and then renamed onto its final name, so an interrupted run
/// never leaves a truncated figure. The directory must exist.
pub fn write_figure(fig: &Figure, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let prepared = prepare(fig)?;
    ensure_font()?;

    let png_path = append_ext(stem, "png")?;
    let svg_path = append_ext(stem, "svg")?;
    let png_tmp = temp_path(&png_path, "png");
    let svg_tmp = temp_path(&svg_path, "svg");
    let mut guard = TempGuard(vec![png_tmp.clone(), svg_tmp.clone()]);
    let size = (fig.width_px, fig.height_px);

    // PNG: the bitmap backend picks its encoder from the extension, hence
    // the `.png` temporary name. Creating the file first turns a missing or
    // unwritable directory into a clean I/O error.
    File::create(&png_tmp).map_err(io_err(&png_tmp))?;
    {
        let root = BitMapBackend::new(&png_tmp, size).into_drawing_area();
        draw_figure(&root, fig, &prepared)?;
        root.present().map_err(render_err)?;
    }
    File::open(&png_tmp)
        .and_then(|f| f.sync_all())
        .map_err(io_err(&png_tmp))?;

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw_figure(&root, fig, &prepared)?;
        root.present().map_err(render_err)?;
    }
    File::create(&svg_tmp)
        .and_then(|mut f| {
            f.write_all(svg.as_bytes())?;
            f.sync_all()
        })
        .map_err(io_err(&svg_tmp))?;

    std::fs::rename(&png_tmp, &png_path).map_err(io_err(&png_path))?;
    std::fs::rename(&svg_tmp, &svg_path).map_err(io_err(&svg_path))?;
    guard.0.clear();
    Ok(vec![png_path, svg_path])
}

// ---------------------------------------------------------------------------
// Files

/// Removes the listed temporary files when dropped (on any error path).
struct TempGuard(Vec<PathBuf>);

impl Drop for TempGuard {
    fn drop(&mut self) {
        for p in &self.0 {
            let _ = std::fs::remove_file(p);
        }
    }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> PlotError + '_ {
    move |source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn render_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Render(e.to_string())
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

/// Hidden temporary name next to `final_path`, unique per process and call,
/// ending in `.ext`.
fn temp_path(final_path: &Path, ext: &str) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = final_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = format!(".{name}.tmp-{}-{n}.{ext}", std::process::id());
    match final_path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(tmp),
        _ => PathBuf::from(tmp),
    }
}

fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok());
    if ok {
        Ok(())
    } else {
        Err(PlotError::Render(
            "embedded font could not be loaded".into(),
        ))
    }
}

// ---------------------------------------------------------------------------
// Data preparation

/// A data point `(x, y)`.
type Pt = (f64, f64);
/// Backend pixel coordinate (plotters' `BackendCoord`).
type Px = (i32, i32);

struct PreparedPanel {
    /// Per series: its finite segments.
    segments: Vec<Vec<Vec<Pt>>>,
    y_range: (f64, f64),
}

struct Prepared {
    panels: Vec<PreparedPanel>,
    x_range: (f64, f64),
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
fn prepare(fig: &Figure) -> Result<Prepared, PlotError> {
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

/// Running min/max of finite values.
#[derive(Default)]
struct Extent(Option<(f64, f64)>);

impl Extent {
    fn add(&mut self, v: f64) {
        self.0 = Some(match self.0 {
            None => (v, v),
            Some((lo, hi)) => (lo.min(v), hi.max(v)),
        });
    }

    /// Range with a small margin; a degenerate range is widened.
    fn padded(&self) -> Option<(f64, f64)> {
        let (lo, hi) = self.0?;
        Some(padded_range(lo, hi))
    }
}

fn padded_range(lo: f64, hi: f64) -> (f64, f64) {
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

/// Splits paired samples into runs of points where both coordinates are
/// finite; a non-finite value in either ends the current run.
fn finite_segments(x: &[f64], y: &[f64]) -> Vec<Vec<Pt>> {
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

/// Min/max-per-pixel-column decimation of a polyline.
///
/// Consecutive points falling into the same column of `columns` columns
/// spanning `[x_min, x_max]` are reduced to the first, minimum, maximum and
/// last of them, in their original order. Spikes and the global extremes
/// are therefore preserved, and the drawn shape is unchanged at that
/// resolution. Works for non-monotonic x too (it then reduces less).
fn decimate_min_max(points: &[Pt], x_min: f64, x_max: f64, columns: usize) -> Vec<Pt> {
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

/// Splits a polyline at vertices where it turns by more than 90° in pixel
/// space (`pix[i]` is the pixel position of `pts[i]`); the pieces share the
/// vertex at each cut.
///
/// plotters joins thick (> 1 px) lines with unlimited inner miters, so a
/// hairpin turn, such as a one-sample spike, would otherwise draw a long
/// stray wedge past the vertex. Consecutive points on the same pixel are
/// treated as one, as the backend does.
fn split_sharp_turns<'p>(pts: &'p [Pt], pix: &[Px]) -> Vec<&'p [Pt]> {
    let mut pieces = Vec::new();
    let mut start = 0;
    // Indices of the last two distinct pixel positions.
    let mut prev: Option<usize> = None;
    let mut cur: Option<usize> = None;
    for i in 0..pts.len().min(pix.len()) {
        if let Some(c) = cur {
            if pix[c] == pix[i] {
                continue;
            }
            if let Some(p) = prev {
                let a = (
                    i64::from(pix[c].0 - pix[p].0),
                    i64::from(pix[c].1 - pix[p].1),
                );
                let b = (
                    i64::from(pix[i].0 - pix[c].0),
                    i64::from(pix[i].1 - pix[c].1),
                );
                if a.0 * b.0 + a.1 * b.1 < 0 {
                    pieces.push(&pts[start..=c]);
                    start = c;
                }
            }
        }
        prev = cur;
        cur = Some(i);
    }
    if start < pts.len() {
        pieces.push(&pts[start..]);
    }
    pieces
}

/// Keeps one marker per pixel cell of a `w`×`h` grid over the given ranges.
fn decimate_markers(points: &[Pt], xr: (f64, f64), yr: (f64, f64), w: usize, h: usize) -> Vec<Pt> {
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

// ---------------------------------------------------------------------------
// Drawing

/// Tick label formatting with the same number of decimals for every tick of
/// an axis (e.g. `0.10 0.15 0.20`, `22000 24000`), or scientific notation
/// for very large or very small magnitudes.
struct TickFormat {
    decimals: usize,
    scientific: bool,
}

impl TickFormat {
    /// Inspects the ticks plotters will draw for `range` with `n` labels.
    fn new(range: (f64, f64), n: usize) -> Self {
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

    fn format(&self, v: f64) -> String {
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

fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    prep: &Prepared,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let area_px = f64::from(fig.width_px) * f64::from(fig.height_px);
    let scale = (area_px.sqrt() / 750.0).clamp(0.7, 2.5);
    let px = |v: f64| (v * scale).round() as i32;
    // Even font sizes: plotters' ab_glyph text placement truncates
    // `size / 2 + glyph_top`, which shifts small glyphs such as '.' by a
    // pixel relative to digits when the size is odd.
    let font_px = |v: f64| ((v * scale / 2.0).round() as i32).max(4) * 2;
    let (title_font, desc_font, tick_font) = (font_px(22.0), font_px(16.0), font_px(13.0));

    root.fill(&WHITE).map_err(render_err)?;
    let area = if fig.title.is_empty() {
        root.clone()
    } else {
        root.titled(&fig.title, (FONT, title_font))
            .map_err(render_err)?
    };

    // Equal plot heights: each panel gets a top gap and a small x axis strip;
    // the bottom panel also gets room for tick labels and the x label.
    let n = prep.panels.len() as i32;
    let gap = px(10.0);
    let small_axis = px(6.0);
    let big_axis = px(50.0);
    let y_axis = px(85.0);
    let (_, h) = area.dim_in_pixel();
    let plot_h = (h as i32 - n * gap - (n - 1) * small_axis - big_axis) / n;
    if plot_h < 10 {
        return Err(PlotError::Render(format!(
            "figure {}x{} px is too small for {} panels",
            fig.width_px, fig.height_px, n
        )));
    }
    let breaks: Vec<i32> = (1..n).map(|i| i * (gap + plot_h + small_axis)).collect();
    let areas = area.split_by_breakpoints([] as [i32; 0], &breaks);

    let (x0, x1) = prep.x_range;
    let blank = |_: &f64| String::new();
    for (pi, ((panel, pp), sub)) in fig.panels.iter().zip(&prep.panels).zip(&areas).enumerate() {
        let bottom = pi + 1 == prep.panels.len();
        let (y0, y1) = pp.y_range;
        let mut chart = ChartBuilder::on(sub)
            .margin_top(gap)
            .margin_left(px(8.0))
            .margin_right(px(20.0))
            .x_label_area_size(if bottom { big_axis } else { small_axis })
            .y_label_area_size(y_axis)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(render_err)?;

        let (w_px, h_px) = chart.plotting_area().dim_in_pixel();
        let n_x = (w_px / px(90.0).max(1) as u32).clamp(3, 11) as usize;
        let n_y = (h_px / px(35.0).max(1) as u32).clamp(3, 11) as usize;
        let x_fmt = TickFormat::new(prep.x_range, n_x);
        let y_fmt = TickFormat::new(pp.y_range, n_y);
        let x_fmt = |v: &f64| x_fmt.format(*v);
        let y_fmt = |v: &f64| y_fmt.format(*v);
        {
            let mut mesh = chart.configure_mesh();
            mesh.y_desc(&panel.y_label)
                .x_labels(n_x)
                .y_labels(n_y)
                .y_label_formatter(&y_fmt)
                .label_style((FONT, tick_font))
                .axis_desc_style((FONT, desc_font))
                .bold_line_style(RGBColor(215, 215, 215))
                .light_line_style(RGBColor(242, 242, 242))
                .max_light_lines(4);
            if bottom {
                mesh.x_desc(&fig.x_label).x_label_formatter(&x_fmt);
            } else {
                mesh.x_label_formatter(&blank);
            }
            mesh.draw().map_err(render_err)?;
        }

        let (w_px, h_px) = (w_px as usize, h_px as usize);
        let stroke = px(2.0).max(1) as u32;
        let dash = (px(8.0).max(2), px(5.0).max(2));
        let marker_r = px(3.0).max(2);
        let mut labelled = 0;
        let mut max_label_chars = 0;
        // What was drawn, for choosing a free corner for the legend.
        let mut drawn: Vec<Vec<Pt>> = Vec::new();

        for (si, (s, segs)) in panel.series.iter().zip(&pp.segments).enumerate() {
            let color = PALETTE[si % PALETTE.len()];
            let line = color.stroke_width(stroke);
            let fill = color.filled();
            let has_label = !s.label.is_empty();
            labelled += usize::from(has_label);
            max_label_chars = max_label_chars.max(s.label.chars().count());

            let anno = match s.style {
                LineStyle::Markers => {
                    let all: Vec<Pt> = segs.iter().flatten().copied().collect();
                    let pts = decimate_markers(&all, prep.x_range, pp.y_range, w_px, h_px);
                    let anno = chart
                        .draw_series(pts.iter().map(|&p| Circle::new(p, marker_r, fill)))
                        .map_err(render_err)?;
                    drawn.extend(pts.into_iter().map(|p| vec![p]));
                    anno
                }
                LineStyle::Solid | LineStyle::Dashed => {
                    for seg in segs {
                        let pts = decimate_min_max(seg, x0, x1, w_px);
                        let pix: Vec<Px> = pts.iter().map(|p| chart.backend_coord(p)).collect();
                        if pix.iter().all(|p| *p == pix[0]) {
                            // A single point (or all on one pixel) would be
                            // invisible as a line: draw a dot instead.
                            chart
                                .draw_series(std::iter::once(Circle::new(
                                    pts[0],
                                    stroke.max(2),
                                    fill,
                                )))
                                .map_err(render_err)?;
                            drawn.push(vec![pts[0]]);
                            continue;
                        }
                        for piece in split_sharp_turns(&pts, &pix) {
                            let piece = piece.iter().copied();
                            if s.style == LineStyle::Solid {
                                chart
                                    .draw_series(LineSeries::new(piece, line))
                                    .map_err(render_err)?;
                            } else {
                                chart
                                    .draw_series(DashedLineSeries::new(piece, dash.0, dash.1, line))
                                    .map_err(render_err)?;
                            }
                        }
                        drawn.push(pts);
                    }
                    // Anchor for the legend entry (draws nothing).
                    chart
                        .draw_series(LineSeries::new(Vec::<Pt>::new(), line))
                        .map_err(render_err)?
                }
            };
            if has_label {
                let sample = px(22.0);
                anno.label(s.label.as_str());
                match s.style {
                    LineStyle::Solid => {
                        anno.legend(move |(x, y)| {
                            PathElement::new([(x, y), (x + sample, y)], line)
                        });
                    }
                    LineStyle::Dashed => {
                        anno.legend(move |(x, y)| {
                            DashedPathElement::new([(x, y), (x + sample, y)], dash.0, dash.1, line)
                        });
                    }
                    LineStyle::Markers => {
                        anno.legend(move |(x, y)| Circle::new((x + sample / 2, y), marker_r, fill));
                    }
                }
            }
        }

        if labelled > 1 {
            let legend_area = px(30.0);
            let box_w =
                f64::from(legend_area + 20) + 0.62 * f64::from(tick_font) * max_label_chars as f64;
            let box_h = 20.0 + 1.3 * f64::from(tick_font) * labelled as f64;
            let frac = (box_w / w_px.max(1) as f64, box_h / h_px.max(1) as f64);
            let position = legend_corner(&drawn, prep.x_range, pp.y_range, frac);
            chart
                .configure_series_labels()
                .position(position)
                .legend_area_size(legend_area)
                .label_font((FONT, tick_font))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .draw()
                .map_err(render_err)?;
        }
    }
    Ok(())
}

/// Picks the plot corner whose legend-sized box (`frac` of the plot width
/// and height) is crossed by the fewest drawn line pieces and markers;
/// ties go to upper right, upper left, lower right, lower left in turn.
fn legend_corner(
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

// ---------------------------------------------------------------------------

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
        if let Some(p) = std::env::var_os("PLOT_PREVIEW_DIR") {
            write_figure(&fig, &PathBuf::from(p).join("flat")).unwrap();
        }
        let mut tiny = fig.clone();
        tiny.width_px = 0;
        assert!(matches!(
            write_figure(&tiny, &dir.path().join("tiny")),
            Err(PlotError::Render(_))
        ));
    }

    #[test]
    fn padded_range_widens_degenerate() {
        let (a, b) = padded_range(3.0, 3.0);
        assert!(a < 3.0 && b > 3.0);
        let (a, b) = padded_range(0.0, 0.0);
        assert_eq!((a, b), (-1.0, 1.0));
        let (a, b) = padded_range(0.0, 10.0);
        assert!((a + 0.5).abs() < 1e-12 && (b - 10.5).abs() < 1e-12);
    }

    #[test]
    fn decimation_keeps_spike_and_extremes() {
        let n = 500_000;
        let mut pts: Vec<Pt> = (0..n)
            .map(|i| (i as f64, (i as f64 * 0.001).sin()))
            .collect();
        pts[123_457].1 = 40.0;
        pts[400_001].1 = -7.0;
        let d = decimate_min_max(&pts, 0.0, (n - 1) as f64, 800);
        assert!(d.len() <= 4 * 800, "len {}", d.len());
        let max = d.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = d.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!(max, 40.0);
        assert_eq!(min, -7.0);
        assert!(d.contains(&(123_457.0, 40.0)));
        assert_eq!(d.first(), pts.first());
        assert_eq!(d.last(), pts.last());
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0), "order kept");
        // Short series are untouched.
        assert_eq!(decimate_min_max(&pts[..100], 0.0, 99.0, 800), pts[..100]);
    }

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
        assert!(matches!(
            write_figure(&three_panel(), &stem),
            Err(PlotError::Io { .. })
        ));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn large_series_renders_quickly() {
        let n = 500_000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let mut y: Vec<f64> = t.iter().map(|t| (t * 0.7).sin()).collect();
        y[250_000] = 5.0; // single-sample spike must stay visible
        let fig = Figure {
            title: "500k points".into(),
            x_label: "t [s]".into(),
            panels: vec![Panel {
                y_label: "y [-]".into(),
                series: vec![series("y", t, y, LineStyle::Solid)],
            }],
            width_px: 1200,
            height_px: 500,
        };
        let dir = tempfile::tempdir().unwrap();
        let start = std::time::Instant::now();
        let paths = write_figure(&fig, &dir.path().join("big")).unwrap();
        let elapsed = start.elapsed();
        eprintln!("500k-point figure rendered in {elapsed:?}");
        // Unoptimised builds are much slower; only hold release builds to it.
        if !cfg!(debug_assertions) {
            assert!(elapsed.as_secs_f64() < 1.0, "took {elapsed:?}");
        }
        // SVG stays small because of decimation.
        let svg_len = std::fs::metadata(&paths[1]).unwrap().len();
        assert!(svg_len < 500_000, "svg is {svg_len} bytes");
    }

    /// Writes the test figures next to the crate for visual inspection when
    /// `PLOT_PREVIEW_DIR` is set.
    #[test]
    fn preview_if_requested() {
        let Some(dir) = std::env::var_os("PLOT_PREVIEW_DIR") else {
            return;
        };
        let dir = PathBuf::from(dir);
        write_figure(&three_panel(), &dir.join("three_panel")).unwrap();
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
        write_figure(&fig, &dir.join("envelope")).unwrap();

        let n = 500_000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let mut y: Vec<f64> = t.iter().map(|t| (t * 0.7).sin()).collect();
        y[250_000] = 3.0;
        y[300_000..300_500].fill(f64::NAN);
        let fig = Figure {
            title: "500k points".into(),
            x_label: "t [s]".into(),
            panels: vec![Panel {
                y_label: "y [-]".into(),
                series: vec![
                    series("y", t, y, LineStyle::Solid),
                    series("limit", vec![0.0, 500.0], vec![1.0, 1.0], LineStyle::Dashed),
                ],
            }],
            width_px: 1200,
            height_px: 500,
        };
        write_figure(&fig, &dir.join("big")).unwrap();
    }

    #[test]
    fn sharp_turns_split_polyline() {
        let pts: Vec<Pt> = (0..6).map(|i| (f64::from(i), 0.0)).collect();
        // Up, spike back down (hairpin at 2), on, a repeated pixel, right.
        let pix = [(0, 10), (1, 5), (2, 0), (3, 5), (3, 5), (5, 5)];
        let pieces = split_sharp_turns(&pts, &pix);
        assert_eq!(pieces, vec![&pts[0..3], &pts[2..6]]);
        // Gentle curve: one piece.
        let pix = [(0, 0), (1, 0), (2, 1), (3, 3), (4, 6), (5, 10)];
        assert_eq!(split_sharp_turns(&pts, &pix), vec![&pts[..]]);
    }

    #[test]
    fn legend_goes_to_free_corner() {
        // A line along the top edge: the legend should go to a lower corner.
        let top = vec![vec![(0.0, 10.0), (10.0, 10.0)]];
        let pos = legend_corner(&top, (0.0, 10.0), (0.0, 10.0), (0.3, 0.2));
        assert!(matches!(pos, SeriesLabelPosition::LowerRight));
        // Rising diagonal: upper left and lower right are free.
        let diag = vec![vec![(0.0, 0.0), (10.0, 10.0)]];
        let pos = legend_corner(&diag, (0.0, 10.0), (0.0, 10.0), (0.3, 0.2));
        assert!(matches!(pos, SeriesLabelPosition::UpperLeft));
        assert!(segment_hits_box(
            (0.0, 0.5),
            (1.0, 0.5),
            (0.4, 0.4, 0.6, 0.6)
        ));
        assert!(!segment_hits_box(
            (0.0, 0.9),
            (1.0, 0.9),
            (0.4, 0.4, 0.6, 0.6)
        ));
    }
}
