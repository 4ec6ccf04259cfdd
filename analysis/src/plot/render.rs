//! Drawing a prepared figure with plotters, onto a bitmap (encoded as PNG) or into SVG.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::decimate::{decimate_markers, decimate_min_max};
use super::font::FONT;
use super::legend::legend_corner;
use super::prepare::Prepared;
use super::ticks::TickFormat;
use super::{Figure, LineStyle, PlotError, Pt};

/// Backend pixel coordinate (plotters' `BackendCoord`).
type Px = (i32, i32);

/// Colour cycle (Tableau 10), distinct per series within a panel.
pub(super) const PALETTE: [RGBColor; 10] = [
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
        draw_figure(&root, fig, prep)?;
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
        draw_figure(&root, fig, prep)?;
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

/// Draws the whole figure (title, panels, axes, series, legends) onto `root`.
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
}
