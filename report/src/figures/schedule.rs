//! Figures of the schedule (`waverider schedule`): trim along the reference schedule, the
//! eigenvalues in the complex plane, and the right-half-plane zeros against Mach.

use super::{write_figure, WrittenFigure};
use crate::error::ReportError;
use std::path::Path;
use waverider_analysis::schedule::SchedulePoint;
use waverider_analysis::Complex;
use waverider_model::{ModelKind, VehicleParams};
use waverider_plot::{Figure, LineStyle, Panel, Series};

/// File stems of the schedule figures.
pub const SCHEDULE_STEMS: [&str; 3] = ["schedule_trim", "schedule_eigenvalues", "schedule_zeros"];

/// The schedule's figures, written into the existing directory `dir` (PNG and SVG):
/// `schedule_trim` (α, δ, η against Mach per model and mass, the limits dashed, infeasible
/// points marked), `schedule_eigenvalues` (every eigenvalue in the complex plane, per model)
/// and `schedule_zeros` (the right-half-plane zero of δ → h and of δ → h_D against Mach).
pub fn write_schedule_figures(
    points: &[SchedulePoint],
    params: &VehicleParams,
    dir: &Path,
) -> Result<Vec<WrittenFigure>, ReportError> {
    let series =
        |label: String, x: Vec<f64>, y: Vec<f64>, style: LineStyle| Series { label, x, y, style };
    let mut groups: Vec<(ModelKind, f64)> = Vec::new();
    for p in points {
        if !groups.contains(&(p.model, p.mass_kg)) {
            groups.push((p.model, p.mass_kg));
        }
    }
    let of = |g: &(ModelKind, f64)| -> Vec<&SchedulePoint> {
        points
            .iter()
            .filter(|p| (p.model, p.mass_kg) == *g)
            .collect()
    };
    let (m0, m1) = (
        points.iter().map(|p| p.mach).fold(f64::INFINITY, f64::min),
        points
            .iter()
            .map(|p| p.mach)
            .fold(f64::NEG_INFINITY, f64::max),
    );
    let l = &params.limits;
    let limits = |lo: f64, hi: f64| {
        series(
            "limits".into(),
            vec![m0, m1, f64::NAN, m0, m1],
            vec![hi, hi, f64::NAN, lo, lo],
            LineStyle::Dashed,
        )
    };
    // One solid curve of `f` against Mach per (model, mass) group.
    let per_group = |f: &dyn Fn(&SchedulePoint) -> f64| -> Vec<Series> {
        groups
            .iter()
            .map(|g| {
                let ps = of(g);
                series(
                    format!("{} {} kg", g.0, g.1),
                    ps.iter().map(|p| p.mach).collect(),
                    ps.iter().map(|p| f(p)).collect(),
                    LineStyle::Solid,
                )
            })
            .collect()
    };
    let panel = |label: &str, f: fn(&SchedulePoint) -> f64, lim: Option<(f64, f64)>| {
        let mut s = per_group(&f);
        let bad: Vec<&SchedulePoint> = points.iter().filter(|p| !p.feasible).collect();
        if !bad.is_empty() {
            s.push(series(
                "infeasible (beyond a limit)".into(),
                bad.iter().map(|p| p.mach).collect(),
                bad.iter().map(|p| f(p)).collect(),
                LineStyle::Markers,
            ));
        }
        if let Some((lo, hi)) = lim {
            s.push(limits(lo, hi));
        }
        Panel::new(label, s)
    };
    let trim = Figure {
        title: "trim along the reference schedule h(M)".into(),
        x_label: "Mach".into(),
        panels: vec![
            panel(
                "α [deg]",
                |p| p.alpha_deg,
                Some((l.alpha_min_deg, l.alpha_max_deg)),
            ),
            panel(
                "δ [deg]",
                |p| p.delta_deg,
                Some((l.delta_min_deg, l.delta_max_deg)),
            ),
            panel("η", |p| p.eta, Some((l.eta_min, l.eta_max))),
        ],
        width_px: 1100,
        height_px: 120 + 3 * 220,
    };
    let eig = Figure {
        title: "eigenvalues along the schedule".into(),
        x_label: "Re λ [1/s]".into(),
        panels: vec![Panel::new(
            "Im λ [1/s]",
            groups
                .iter()
                .map(|g| {
                    let ps = of(g);
                    let all: Vec<&Complex> = ps.iter().flat_map(|p| p.eigenvalues.iter()).collect();
                    series(
                        format!("{} {} kg", g.0, g.1),
                        all.iter().map(|c| c.re).collect(),
                        all.iter().map(|c| c.im).collect(),
                        LineStyle::Markers,
                    )
                })
                .collect(),
        )],
        width_px: 900,
        height_px: 700,
    };
    let zero = |f: fn(&SchedulePoint) -> Option<f64>| -> Vec<Series> {
        per_group(&|p| f(p).unwrap_or(f64::NAN))
    };
    // A channel with no right-half-plane zero anywhere is said so on its panel (a zero line)
    // rather than left empty.
    let or_none = |s: Vec<Series>| -> Vec<Series> {
        if s.iter().any(|x| x.y.iter().any(|v| v.is_finite())) {
            s
        } else {
            vec![series(
                "no right-half-plane zero (minimum phase)".into(),
                vec![m0, m1],
                vec![0.0, 0.0],
                LineStyle::Dashed,
            )]
        }
    };
    let zeros = Figure {
        title: "right-half-plane zeros of δ → h (centre of mass) and δ → h_D (point D)".into(),
        x_label: "Mach".into(),
        panels: vec![
            Panel::new("RHP zero of δ → h [1/s]", or_none(zero(|p| p.rhp_zero_h()))),
            Panel::new(
                "RHP zero of δ → h_D [1/s]",
                or_none(zero(|p| p.rhp_zero_h_d())),
            ),
        ],
        width_px: 1100,
        height_px: 120 + 2 * 240,
    };
    let mut paths = Vec::new();
    for (stem, fig) in SCHEDULE_STEMS.iter().zip([trim, eig, zeros]) {
        paths.push(write_figure(&fig, &dir.join(stem))?);
    }
    Ok(paths)
}
