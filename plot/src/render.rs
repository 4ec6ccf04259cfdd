//! Drawing a prepared figure with plotters, onto a bitmap (encoded as PNG) or into SVG.

use std::ops::Range;

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::decimate::{column_of, decimate_markers, decimate_min_max, stack_columns};
use super::font::FONT;
use super::legend::legend_corner;
use super::prepare::{Prepared, PreparedPanel};
use super::ticks::{log_ticks, LogTicks, TickFormat};
use super::{Figure, LineStyle, Panel, PlotError, Pt, Rgb, YScale, PALETTE};

/// Backend pixel coordinate (plotters' `BackendCoord`).
type Px = (i32, i32);

/// Opacity of a band's fill (and of its legend square).
pub(super) const BAND_ALPHA: f64 = 0.25;

/// What the figure is drawn onto; decides how stacked areas are drawn: a bitmap gets one
/// exact rectangle per layer and pixel column, an SVG one polygon per layer and stretch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Target {
    Raster,
    Vector,
}

/// The plotters colour of `c`.
fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// A panel's y axis: plotters' own linear f64 axis, or on a log panel the same linear
/// mapping of log10 values with the ticks of [`log_ticks`] as its key points (labelled
/// ones as bold points, the others as light points).
struct YAxis {
    coord: RangedCoordf64,
    log: Option<LogTicks>,
}

impl Ranged for YAxis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.coord.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        match &self.log {
            None => self.coord.key_points(hint),
            Some(t) if hint.weight().allow_light_points() => t.minor.clone(),
            Some(t) => t.major.iter().map(|m| m.0).collect(),
        }
    }

    fn range(&self) -> Range<f64> {
        self.coord.range()
    }
}

impl ValueFormatter<f64> for YAxis {
    fn format(value: &f64) -> String {
        format!("{value}")
    }
}

fn render_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Render(e.to_string())
}

/// The figure as PNG bytes: drawn on an RGB bitmap, encoded with the `image` crate's PNG
/// encoder at its default settings (what plotters' own file output uses).
pub(super) fn png(fig: &Figure, prep: &Prepared) -> Result<Vec<u8>, PlotError> {
    use image::ImageEncoder as _;
    let (w, h) = (fig.width_px, fig.height_px);
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        // RGB, 3 bytes per pixel (the default pixel format).
        let backend: BitMapBackend =
            BitMapBackend::with_buffer_and_format(&mut rgb, (w, h)).map_err(render_err)?;
        let root = backend.into_drawing_area();
        draw_figure(&root, fig, prep, Target::Raster)?;
        root.present().map_err(render_err)?;
    }
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(&rgb, w, h, image::ColorType::Rgb8)
        .map_err(render_err)?;
    Ok(out)
}

/// The figure as an SVG document.
pub(super) fn svg(fig: &Figure, prep: &Prepared) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (fig.width_px, fig.height_px)).into_drawing_area();
        draw_figure(&root, fig, prep, Target::Vector)?;
        root.present().map_err(render_err)?;
    }
    Ok(svg)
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

/// Pixel sizes and fonts shared by the panels of a figure, scaled with its size.
struct Layout {
    /// Size factor: 1 for a 750 × 750 px image.
    scale: f64,
    /// Axis label font size, px.
    desc_font: i32,
    /// Tick and legend label font size, px.
    tick_font: i32,
    /// Gap above each panel, px.
    gap: i32,
    /// X axis strip of all but the bottom panel, px.
    small_axis: i32,
    /// X axis strip of the bottom panel (tick labels and the x label), px.
    big_axis: i32,
    /// Y axis strip (tick labels and the y label), px.
    y_axis: i32,
}

impl Layout {
    /// `v` px of a 750 × 750 px figure, scaled.
    fn px(&self, v: f64) -> i32 {
        (v * self.scale).round() as i32
    }
}

/// Draws the whole figure (title, panels, axes, series, legends) onto `root`.
fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    prep: &Prepared,
    target: Target,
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
    let lay = Layout {
        scale,
        desc_font,
        tick_font,
        gap: px(10.0),
        small_axis: px(6.0),
        big_axis: px(50.0),
        y_axis: px(85.0),
    };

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
    let (_, h) = area.dim_in_pixel();
    let plot_h = (h as i32 - n * lay.gap - (n - 1) * lay.small_axis - lay.big_axis) / n;
    if plot_h < 10 {
        return Err(PlotError::Render(format!(
            "figure {}x{} px is too small for {} panels",
            fig.width_px, fig.height_px, n
        )));
    }
    let breaks: Vec<i32> = (1..n)
        .map(|i| i * (lay.gap + plot_h + lay.small_axis))
        .collect();
    let areas = area.split_by_breakpoints([] as [i32; 0], &breaks);

    for (pi, ((panel, pp), sub)) in fig.panels.iter().zip(&prep.panels).zip(&areas).enumerate() {
        let bottom = pi + 1 == prep.panels.len();
        let frame = Frame {
            fig,
            lay: &lay,
            target,
            x_range: prep.x_range,
        };
        draw_panel(sub, &frame, panel, pp, bottom)?;
    }
    Ok(())
}

/// What every panel of a figure shares: the figure, the layout, the target and the x range.
#[derive(Clone, Copy)]
struct Frame<'a> {
    fig: &'a Figure,
    lay: &'a Layout,
    target: Target,
    x_range: (f64, f64),
}

/// Draws one panel into `sub`: grid and axes, bands, stacked areas, lines and markers, and
/// the legend (when the panel has more than one labelled entry), in that order.
fn draw_panel<DB: DrawingBackend>(
    sub: &DrawingArea<DB, Shift>,
    frame: &Frame<'_>,
    panel: &Panel,
    pp: &PreparedPanel,
    bottom: bool,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let Frame {
        fig,
        lay,
        target,
        x_range,
    } = *frame;
    let px = |v: f64| lay.px(v);
    let (x0, x1) = x_range;
    let (y0, y1) = pp.y_range;
    let blank = |_: &f64| String::new();
    let build = |log: Option<LogTicks>| {
        ChartBuilder::on(sub)
            .margin_top(lay.gap)
            .margin_left(px(8.0))
            .margin_right(px(20.0))
            .x_label_area_size(if bottom { lay.big_axis } else { lay.small_axis })
            .y_label_area_size(lay.y_axis)
            .build_cartesian_2d(
                x0..x1,
                YAxis {
                    coord: (y0..y1).into(),
                    log,
                },
            )
            .map_err(render_err)
    };
    let mut chart = build(None)?;

    let (w_px, h_px) = chart.plotting_area().dim_in_pixel();
    let n_x = (w_px / px(90.0).max(1) as u32).clamp(3, 11) as usize;
    let n_y = (h_px / px(35.0).max(1) as u32).clamp(3, 11) as usize;
    // A log axis's ticks depend on the plot's height: rebuilt with them (building draws
    // nothing).
    let log = match panel.y_scale {
        YScale::Linear => None,
        YScale::Log10 => {
            let ticks = log_ticks(pp.y_range, n_y, f64::from(h_px) / (y1 - y0));
            chart = build(Some(ticks.clone()))?;
            Some(ticks)
        }
    };
    let x_fmt = TickFormat::new(x_range, n_x);
    let y_fmt = TickFormat::new(pp.y_range, n_y);
    let x_fmt = |v: &f64| x_fmt.format(*v);
    let y_fmt = |v: &f64| match &log {
        Some(t) => t.label(*v),
        None => y_fmt.format(*v),
    };
    {
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(&panel.y_label)
            .x_labels(n_x)
            .y_labels(n_y)
            .y_label_formatter(&y_fmt)
            .label_style((FONT, lay.tick_font))
            .axis_desc_style((FONT, lay.desc_font))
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
    // Bands over the grid (so that even a one-column band on a grid line shows), under
    // the series.
    let plot = chart.plotting_area().strip_coord_spec();
    let band_legend = draw_bands(&plot, panel, x_range, w_px, h_px)?;

    // What was drawn, for choosing a free corner for the legend.
    let mut drawn: Vec<Vec<Pt>> = Vec::new();
    if !pp.stacked.is_empty() {
        drawn.extend(draw_stack(&plot, panel, pp, x_range, w_px, h_px, target)?);
    }

    let (w_px, h_px) = (w_px as usize, h_px as usize);
    let stroke = px(2.0).max(1) as u32;
    let dash = (px(8.0).max(2), px(5.0).max(2));
    let marker_r = px(3.0).max(2);
    let sample = px(22.0);
    let half = px(6.0).max(3);
    // A legend square centred on the sample's place.
    let square = move |(x, y): Px| {
        [
            (x + sample / 2 - half, y - half),
            (x + sample / 2 + half, y + half),
        ]
    };
    let mut labelled = 0;
    let mut max_label_chars = 0;

    for (si, (s, segs)) in panel.series.iter().zip(&pp.segments).enumerate() {
        let color = rgb(PALETTE[si % PALETTE.len()]);
        let line = color.stroke_width(stroke);
        let fill = color.filled();
        let has_label = !s.label.is_empty();
        labelled += usize::from(has_label);
        max_label_chars = max_label_chars.max(s.label.chars().count());

        let anno = match s.style {
            LineStyle::Markers => {
                let all: Vec<Pt> = segs.iter().flatten().copied().collect();
                let pts = decimate_markers(&all, x_range, pp.y_range, w_px, h_px);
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
                            .draw_series(std::iter::once(Circle::new(pts[0], stroke.max(2), fill)))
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
            // Drawn by `draw_stack` already: only the legend anchor.
            LineStyle::StackedArea => chart
                .draw_series(LineSeries::new(Vec::<Pt>::new(), line))
                .map_err(render_err)?,
        };
        if has_label {
            anno.label(s.label.as_str());
            match s.style {
                LineStyle::Solid => {
                    anno.legend(move |(x, y)| PathElement::new([(x, y), (x + sample, y)], line));
                }
                LineStyle::Dashed => {
                    anno.legend(move |(x, y)| {
                        DashedPathElement::new([(x, y), (x + sample, y)], dash.0, dash.1, line)
                    });
                }
                LineStyle::Markers => {
                    anno.legend(move |(x, y)| Circle::new((x + sample / 2, y), marker_r, fill));
                }
                LineStyle::StackedArea => {
                    anno.legend(move |p| Rectangle::new(square(p), fill));
                }
            }
        }
    }

    // One entry per band label: a translucent square with an outline in the band's colour.
    for (label, c) in &band_legend {
        labelled += 1;
        max_label_chars = max_label_chars.max(label.chars().count());
        let color = rgb(*c);
        chart
            .draw_series(LineSeries::new(Vec::<Pt>::new(), color))
            .map_err(render_err)?
            .label(label.as_str())
            .legend(move |p| {
                EmptyElement::at(p)
                    + Rectangle::new(square((0, 0)), color.mix(BAND_ALPHA).filled())
                    + Rectangle::new(square((0, 0)), color.stroke_width(1))
            });
    }

    if labelled > 1 {
        let legend_area = px(30.0);
        let box_w =
            f64::from(legend_area + 20) + 0.62 * f64::from(lay.tick_font) * max_label_chars as f64;
        let box_h = 20.0 + 1.3 * f64::from(lay.tick_font) * labelled as f64;
        let frac = (box_w / w_px.max(1) as f64, box_h / h_px.max(1) as f64);
        let position = legend_corner(&drawn, x_range, pp.y_range, frac);
        chart
            .configure_series_labels()
            .position(position)
            .legend_area_size(legend_area)
            .label_font((FONT, lay.tick_font))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(render_err)?;
    }
    Ok(())
}

/// Pixel columns `[c0, c1)` of a band over `[x_start, x_end]` on a plot `w` columns wide
/// spanning `x_range`: the columns whose centres lie in the band, or, for a band narrower
/// than that, the one column under its middle; clipped to the plot, `None` outside it.
pub(super) fn band_columns(
    x_start: f64,
    x_end: f64,
    x_range: (f64, f64),
    w: u32,
) -> Option<(i32, i32)> {
    let (ps, pe) = (
        column_of(x_start, x_range, w as usize),
        column_of(x_end, x_range, w as usize),
    );
    // Column j holds the x that plotters maps to [j, j + 1) (its centre at j + 0.5).
    let (mut c0, mut c1) = ((ps - 0.5).ceil(), (pe - 0.5).ceil());
    if c1 <= c0 {
        c0 = ((ps + pe) / 2.0 + 1e-3).floor();
        c1 = c0 + 1.0;
    }
    let (c0, c1) = (c0.max(0.0), c1.min(f64::from(w)));
    (c1 > c0).then_some((c0 as i32, c1 as i32))
}

/// Bands drawn as one: label, colour and their pixel columns `[c0, c1)`.
type BandGroup<'a> = (&'a str, Rgb, Vec<(i32, i32)>);

/// Draws the panel's bands onto its plotting area `plot` (`w` × `h` px, pixel coordinates)
/// and returns their legend entries, (label, colour) per distinct non-empty label in order
/// of appearance.
///
/// Labelled bands are grouped by label (in the first one's colour), unlabelled ones by
/// colour; the columns of a group are merged before drawing, so overlapping bands of one
/// group are no darker than one band.
fn draw_bands<DB: DrawingBackend>(
    plot: &DrawingArea<DB, Shift>,
    panel: &Panel,
    x_range: (f64, f64),
    w: u32,
    h: u32,
) -> Result<Vec<(String, Rgb)>, PlotError>
where
    DB::ErrorType: 'static,
{
    // Per group: label, colour, pixel column intervals.
    let mut groups: Vec<BandGroup> = Vec::new();
    for b in &panel.bands {
        let i = match groups.iter().position(|g| {
            if b.label.is_empty() {
                g.0.is_empty() && g.1 == b.color
            } else {
                g.0 == b.label
            }
        }) {
            Some(i) => i,
            None => {
                groups.push((&b.label, b.color, Vec::new()));
                groups.len() - 1
            }
        };
        if let Some(cols) = band_columns(b.x_start, b.x_end, x_range, w) {
            groups[i].2.push(cols);
        }
    }
    let h = i32::try_from(h).unwrap_or(i32::MAX);
    for (_, c, cols) in &mut groups {
        cols.sort_unstable();
        let mut merged: Vec<(i32, i32)> = Vec::with_capacity(cols.len());
        for &(a, b) in cols.iter() {
            match merged.last_mut() {
                Some(m) if a <= m.1 => m.1 = m.1.max(b),
                _ => merged.push((a, b)),
            }
        }
        let style = rgb(*c).mix(BAND_ALPHA).filled();
        for (a, b) in merged {
            // Filled rectangles cover [a, b) × [0, h) on both backends.
            plot.draw(&Rectangle::new([(a, 0), (b, h)], style))
                .map_err(render_err)?;
        }
    }
    Ok(groups
        .into_iter()
        .filter(|g| !g.0.is_empty())
        .map(|g| (g.0.to_string(), g.1))
        .collect())
}

/// Draws the panel's stacked areas onto its plotting area `plot` (`w` × `h` px, pixel
/// coordinates) from the per-column values of [`stack_columns`], and returns what they
/// cover as one vertical segment per column (for the legend's corner).
///
/// A layer from `lo` to `hi` fills the rows `[row(hi), row(lo))`, `row(v)` being the row
/// plotters draws the value `v` at (clamped to the plot), so the layers of a column tile
/// it without gaps or overlaps from the negative total to the positive total.
fn draw_stack<DB: DrawingBackend>(
    plot: &DrawingArea<DB, Shift>,
    panel: &Panel,
    pp: &PreparedPanel,
    x_range: (f64, f64),
    w: u32,
    h: u32,
    target: Target,
) -> Result<Vec<Vec<Pt>>, PlotError>
where
    DB::ErrorType: 'static,
{
    let x = &panel.series[pp.stacked[0]].x;
    let ys: Vec<&[f64]> = pp.stacked.iter().map(|&i| &panel.series[i].y[..]).collect();
    let colors: Vec<RGBColor> = pp
        .stacked
        .iter()
        .map(|&i| rgb(PALETTE[i % PALETTE.len()]))
        .collect();
    let k = ys.len();
    let (y0, y1) = pp.y_range;
    let last_row = f64::from(h.saturating_sub(1));
    let row = |v: f64| -> i32 {
        let t = (v - y0) / (y1 - y0);
        (last_row - (last_row * t + 1e-3).floor()).clamp(0.0, f64::from(h)) as i32
    };
    let x_of_col = |c: usize| {
        x_range.0
            + (c as f64 + 0.5) / f64::from(w.saturating_sub(1).max(1)) * (x_range.1 - x_range.0)
    };

    let mut drawn = Vec::new();
    for run in stack_columns(x, &ys, x_range, w as usize) {
        let n = run.len();
        // Per column and layer: (top row, bottom row) of its positive and negative part.
        let mut pos_rows = vec![(0, 0); n * k];
        let mut neg_rows = vec![(0, 0); n * k];
        for j in 0..n {
            let (mut up, mut down) = (0.0, 0.0);
            for s in 0..k {
                let v = run.pos[j * k + s];
                pos_rows[j * k + s] = (row(up + v), row(up));
                up += v;
                let v = run.neg[j * k + s];
                neg_rows[j * k + s] = (row(down), row(down + v));
                down += v;
            }
            if up > 0.0 || down < 0.0 {
                let xc = x_of_col(run.first + j);
                drawn.push(vec![(xc, down), (xc, up)]);
            }
        }
        for (s, &color) in colors.iter().enumerate() {
            for rows in [&pos_rows, &neg_rows] {
                let rows_of = |j: usize| rows[j * k + s];
                match target {
                    Target::Raster => {
                        for j in 0..n {
                            let (top, bottom) = rows_of(j);
                            if top < bottom {
                                let c = (run.first + j) as i32;
                                plot.draw(&Rectangle::new(
                                    [(c, top), (c + 1, bottom)],
                                    color.filled(),
                                ))
                                .map_err(render_err)?;
                            }
                        }
                    }
                    Target::Vector => {
                        for poly in stretch_polygons(run.first, n, rows_of) {
                            plot.draw(&Polygon::new(poly, color.filled()))
                                .map_err(render_err)?;
                        }
                    }
                }
            }
        }
    }
    Ok(drawn)
}

/// Polygons, in pixel coordinates, covering the rows `[top, bottom)` of the columns
/// `first + j` (`rows(j)` = (top, bottom), `j < n`): one per stretch of consecutive columns
/// where that is not empty, its top edge left to right, then its bottom edge back, as a
/// staircase along the column edges (the region the bitmap's rectangles fill).
fn stretch_polygons(first: usize, n: usize, rows: impl Fn(usize) -> (i32, i32)) -> Vec<Vec<Px>> {
    let filled = |j: usize| {
        let (top, bottom) = rows(j);
        top < bottom
    };
    let mut out = Vec::new();
    let mut j = 0;
    while j < n {
        if !filled(j) {
            j += 1;
            continue;
        }
        let start = j;
        while j < n && filled(j) {
            j += 1;
        }
        let mut verts = Vec::with_capacity(4 * (j - start));
        for i in start..j {
            let (c, top) = ((first + i) as i32, rows(i).0);
            push_vertex(&mut verts, (c, top));
            push_vertex(&mut verts, (c + 1, top));
        }
        for i in (start..j).rev() {
            let (c, bottom) = ((first + i) as i32, rows(i).1);
            push_vertex(&mut verts, (c + 1, bottom));
            push_vertex(&mut verts, (c, bottom));
        }
        out.push(verts);
    }
    out
}

/// Appends `p` to a polygon's vertices, skipping a repeat and replacing the last vertex
/// when it is in line with its neighbours (same column or same row).
fn push_vertex(v: &mut Vec<Px>, p: Px) {
    if let [.., a, b] = v[..] {
        if b == p {
            return;
        }
        if (a.0 == b.0 && b.0 == p.0) || (a.1 == b.1 && b.1 == p.1) {
            *v.last_mut().unwrap() = p;
            return;
        }
    } else if v.last() == Some(&p) {
        return;
    }
    v.push(p);
}

#[cfg(test)]
mod tests {
    use super::*;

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
        // A right angle (dot product 0) is not a hairpin: one piece.
        let pix = [(0, 0), (1, 0), (2, 0), (2, 1), (2, 2), (2, 3)];
        assert_eq!(split_sharp_turns(&pts, &pix), vec![&pts[..]]);
    }

    #[test]
    fn band_columns_cover_the_centres_inside() {
        // 101 columns over 0 … 100: column c at x = c, its centre at c + 0.5.
        let r = (0.0, 100.0);
        // 10 … 20: centres 10.5 … 19.5, columns 10 … 19.
        assert_eq!(band_columns(10.0, 20.0, r, 101), Some((10, 20)));
        // Narrower than a column: the column under its middle.
        assert_eq!(band_columns(30.2, 30.3, r, 101), Some((30, 31)));
        assert_eq!(band_columns(40.0, 40.0, r, 101), Some((40, 41)));
        // Clipped to the plot, or nothing outside it.
        assert_eq!(band_columns(-50.0, 5.0, r, 101), Some((0, 5)));
        assert_eq!(band_columns(95.0, 1e300, r, 101), Some((95, 101)));
        assert_eq!(band_columns(200.0, 300.0, r, 101), None);
        assert_eq!(band_columns(-3.0, -3.0, r, 101), None);
    }

    #[test]
    fn stretch_polygons_trace_the_filled_columns() {
        // Columns 5 … 9: rows [2, 6), [2, 6), empty, [0, 3), [1, 3): two stretches, the
        // first a rectangle, the second a two-step staircase.
        let rows = [(2, 6), (2, 6), (4, 4), (0, 3), (1, 3)];
        let polys = stretch_polygons(5, rows.len(), |j| rows[j]);
        assert_eq!(
            polys,
            vec![
                vec![(5, 2), (7, 2), (7, 6), (5, 6)],
                vec![(8, 0), (9, 0), (9, 1), (10, 1), (10, 3), (8, 3)],
            ]
        );
    }
}
