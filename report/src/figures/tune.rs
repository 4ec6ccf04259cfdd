//! Figures of a tuning run: the launch and the altitude step flown with the starting and the
//! tuned gains (nominal case, truth model), the limits drawn, and the iteration history.

use super::{write_figure, WrittenFigure};
use crate::error::ReportError;
use std::path::Path;
use waverider_analysis::flight::Trajectory;
use waverider_analysis::tune::{FigureFlight, Iteration, TuneResult};
use waverider_plot::{Figure, LineStyle, Panel, Series};

fn line(label: &str, x: Vec<f64>, y: Vec<f64>, style: LineStyle) -> Series {
    Series {
        label: label.into(),
        x,
        y,
        style,
    }
}

/// `[(t, default, tuned)]` of one column over the first `t_max` seconds.
fn overlay(
    d: &Trajectory,
    t: &Trajectory,
    col: fn(&waverider_analysis::flight::Sample) -> f64,
    t_max: f64,
) -> (Vec<Series>, Vec<f64>) {
    let pick = |tr: &Trajectory| -> (Vec<f64>, Vec<f64>) {
        tr.samples
            .iter()
            .filter(|s| s.t_s <= t_max)
            .map(|s| (s.t_s, col(s)))
            .unzip()
    };
    let (xd, yd) = pick(d);
    let (xt, yt) = pick(t);
    let x = xd.clone();
    (
        vec![
            line("default gains", xd, yd, LineStyle::Solid),
            line("tuned gains", xt, yt, LineStyle::Solid),
        ],
        x,
    )
}

/// Two horizontal dashed lines at `lo` and `hi` over the range of `x`, one series (one colour).
fn limits(label: &str, x: &[f64], lo: f64, hi: f64) -> Series {
    let (a, b) = (x[0], *x.last().unwrap_or(&x[0]));
    line(
        label,
        vec![a, b, f64::NAN, a, b],
        vec![hi, hi, f64::NAN, lo, lo],
        LineStyle::Dashed,
    )
}

/// Writes `tune_launch`, `tune_altitude_step` and `tune_history` (PNG and SVG) into the
/// existing directory `dir`: the figure flights of the tuning (`flights`, the law that was
/// tuned flown on the tuning's plant) against the limits of `r`, and its iterations.
pub fn write_tune_figures(
    flights: &[FigureFlight],
    r: &TuneResult,
    dir: &Path,
) -> Result<Vec<WrittenFigure>, ReportError> {
    let s = &r.settings;
    let mut paths = Vec::new();
    for f in flights {
        // `tune_launch`, `tune_altitude_step`: the names the report and `tune --out` show.
        let stem = match f.scenario.as_str() {
            "unhealthy-launch" => "tune_launch".to_string(),
            other => format!("tune_{}", other.replace('-', "_")),
        };
        let (name, d, t, t_max) = (&f.scenario, &f.start, &f.tuned, f.shown_s);
        let (mut alpha, x) = overlay(d, t, |s| s.alpha_deg, t_max);
        alpha.push(limits("AoA limits", &x, s.alpha_min_deg, s.alpha_max_deg));
        let (mut q, _) = overlay(d, t, |s| s.q_deg_s, t_max);
        q.push(limits(
            "pitch-rate limits",
            &x,
            -s.q_max_deg_s,
            s.q_max_deg_s,
        ));
        q.push(line(
            "end of the recovery window",
            vec![s.window_s, s.window_s],
            vec![-s.q_max_deg_s * 2.5, s.q_max_deg_s * 2.5],
            LineStyle::Dashed,
        ));
        let (h, _) = overlay(d, t, |s| s.altitude_m, t_max);
        let (m, _) = overlay(d, t, |s| s.mach, t_max);
        let law = match r.law.as_str() {
            "paper" => "paper's law".to_string(),
            "integral" => "integral law".to_string(),
            other => format!("{other} law"),
        };
        let fig = Figure {
            title: format!(
                "{name}, nominal case, {law} on the tuning plant: default and tuned gains"
            ),
            x_label: "t [s]".into(),
            panels: vec![
                Panel::new("α [deg]", alpha),
                Panel::new("q [deg/s]", q),
                Panel::new("h [m]", h),
                Panel::new("Mach", m),
            ],
            width_px: 1200,
            height_px: 120 + 4 * 200,
        };
        paths.push(write_figure(&fig, &dir.join(&stem))?);
    }
    if r.history.is_empty() {
        return Ok(paths);
    }
    let it: Vec<f64> = r.history.iter().map(|h| h.iteration as f64).collect();
    let ends = vec![it[0], *it.last().expect("not empty")];
    let col = |f: fn(&Iteration) -> f64| -> Vec<f64> { r.history.iter().map(f).collect() };
    let fig = Figure {
        title: format!(
            "tuning iterations ({} flights each)",
            r.predicted.len().max(1)
        ),
        x_label: "iteration".into(),
        panels: vec![
            Panel::new(
                "merit (simulated)",
                vec![line(
                    "merit",
                    it.clone(),
                    col(|h| h.merit),
                    LineStyle::Solid,
                )],
            ),
            Panel::new(
                "worst constraint [deg, deg/s]",
                vec![
                    line(
                        "worst g (≤ 0: met)",
                        it.clone(),
                        col(|h| h.worst_violation),
                        LineStyle::Solid,
                    ),
                    line("", ends, vec![0.0, 0.0], LineStyle::Dashed),
                ],
            ),
            Panel::new(
                "trust radius (ln gain)",
                vec![line(
                    "trust radius",
                    it.clone(),
                    col(|h| h.trust_radius),
                    LineStyle::Solid,
                )],
            ),
        ],
        width_px: 1000,
        height_px: 120 + 3 * 200,
    };
    paths.push(write_figure(&fig, &dir.join("tune_history"))?);
    Ok(paths)
}
