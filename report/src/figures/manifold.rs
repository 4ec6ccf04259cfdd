//! The trim-manifold figure (`waverider manifold`, the report's manifold section): altitude,
//! elevator and throttle against Mach, one line per trim AoA.

use super::{write_figure, WrittenFigure};
use crate::error::ReportError;
use std::path::Path;
use waverider_model::ManifoldCurve;
use waverider_plot::{Figure, LineStyle, Panel, Series};

/// File stem of the manifold figure.
pub const MANIFOLD_STEM: &str = "manifolds";

/// The trim manifolds as one figure: altitude, elevator and throttle against Mach, one line
/// per α₀, with the throttle limit η = 1 dashed (the points above it are infeasible).
pub fn manifold_figure(curves: &[ManifoldCurve]) -> Figure {
    let mut h = Vec::new();
    let mut delta = Vec::new();
    let mut eta = Vec::new();
    for c in curves {
        let label = format!("α₀ = {}°", c.alpha_deg);
        let mach: Vec<f64> = c.points.iter().map(|p| p.mach).collect();
        h.push(Series {
            label: label.clone(),
            x: mach.clone(),
            y: c.points.iter().map(|p| p.altitude_m / 1000.0).collect(),
            style: LineStyle::Solid,
        });
        let val = |v: Option<f64>| v.unwrap_or(f64::NAN);
        delta.push(Series {
            label: label.clone(),
            x: mach.clone(),
            y: c.points.iter().map(|p| val(p.delta_deg)).collect(),
            style: LineStyle::Solid,
        });
        eta.push(Series {
            label: label.clone(),
            x: mach.clone(),
            y: c.points.iter().map(|p| val(p.eta)).collect(),
            style: LineStyle::Solid,
        });
    }
    if !curves.is_empty() {
        let (lo, hi) = curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.mach))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), m| {
                (a.min(m), b.max(m))
            });
        eta.push(Series {
            label: "η max".into(),
            x: vec![lo, hi],
            y: vec![1.0, 1.0],
            style: LineStyle::Dashed,
        });
    }
    Figure {
        title: "Trim manifolds ρ(h₀) φ(V₀) (α₀ − α_L0) = g".into(),
        x_label: "Mach".into(),
        panels: vec![
            Panel {
                y_label: "h₀ [km]".into(),
                series: h,
                ..Panel::default()
            },
            Panel {
                y_label: "δ [deg]".into(),
                series: delta,
                ..Panel::default()
            },
            Panel {
                y_label: "η".into(),
                series: eta,
                ..Panel::default()
            },
        ],
        width_px: 900,
        height_px: 900,
    }
}

/// Writes [`manifold_figure`] as `manifolds.png` and `manifolds.svg` into the existing
/// directory `dir`.
pub fn write_manifold_figure(
    curves: &[ManifoldCurve],
    dir: &Path,
) -> Result<WrittenFigure, ReportError> {
    write_figure(&manifold_figure(curves), &dir.join(MANIFOLD_STEM))
}
