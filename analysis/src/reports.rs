//! Reports built from analysis results: CSV text and (with the `plot` feature)
//! `crate::plot::Figure`s. Computing stays in the model and analysis modules; this only
//! reshapes their plain data.

#[cfg(feature = "plot")]
use crate::plot::{Figure, LineStyle, Panel, Series};
use waverider_model::ManifoldCurve;

/// The CSV header of [`manifold_csv`].
pub const MANIFOLD_CSV_HEADER: &str = "mach,speed_mps,altitude_m,delta_deg,eta,full_trim_alpha_deg,delta_feasible,eta_feasible,in_envelope,relation_residual";

/// One trim-manifold curve as CSV (header + one line per point; empty fields where the
/// full-model trim was not computed).
pub fn manifold_csv(curve: &ManifoldCurve) -> String {
    let opt = |v: Option<f64>| v.map(|x| format!("{x}")).unwrap_or_default();
    let mut s = String::from(MANIFOLD_CSV_HEADER);
    s.push('\n');
    for p in &curve.points {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{:e}\n",
            p.mach,
            p.speed_mps,
            p.altitude_m,
            opt(p.delta_deg),
            opt(p.eta),
            opt(p.full_trim_alpha_deg),
            p.delta_feasible,
            p.eta_feasible,
            p.in_envelope,
            p.relation_residual
        ));
    }
    s
}

/// File stem of a curve (`manifold_alpha_4deg`, `manifold_alpha_2.5deg`).
pub fn manifold_stem(curve: &ManifoldCurve) -> String {
    format!("manifold_alpha_{}deg", curve.alpha_deg)
}

/// The trim manifolds as one figure: altitude, elevator and throttle against Mach, one line
/// per α₀, with the throttle limit η = 1 dashed (the points above it are infeasible).
#[cfg(feature = "plot")]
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
