//! Trim-manifold curves (`waverider manifold`) as data files: one CSV per curve. The curves
//! are traced by [`waverider_model::trim_manifold`]; this only writes their points.

use crate::error::AnalysisError;
use crate::output::{Plain, Sci};
use serde::Serialize;
use std::path::Path;
use waverider_model::{ManifoldCurve, ManifoldPoint};

/// The CSV header of [`manifold_csv`].
pub const MANIFOLD_CSV_HEADER: &str = "mach,speed_mps,altitude_m,delta_deg,eta,full_trim_alpha_deg,delta_feasible,eta_feasible,in_envelope,relation_residual";

/// One row of a manifold CSV: the point's numbers in `Display` form, the residual in
/// scientific notation, empty fields where the full-model trim was not computed.
#[derive(Debug, Serialize)]
struct ManifoldRow {
    mach: Plain,
    speed_mps: Plain,
    altitude_m: Plain,
    delta_deg: Option<Plain>,
    eta: Option<Plain>,
    full_trim_alpha_deg: Option<Plain>,
    delta_feasible: bool,
    eta_feasible: bool,
    in_envelope: bool,
    relation_residual: Sci,
}

impl From<&ManifoldPoint> for ManifoldRow {
    fn from(p: &ManifoldPoint) -> Self {
        ManifoldRow {
            mach: Plain(p.mach),
            speed_mps: Plain(p.speed_mps),
            altitude_m: Plain(p.altitude_m),
            delta_deg: p.delta_deg.map(Plain),
            eta: p.eta.map(Plain),
            full_trim_alpha_deg: p.full_trim_alpha_deg.map(Plain),
            delta_feasible: p.delta_feasible,
            eta_feasible: p.eta_feasible,
            in_envelope: p.in_envelope,
            relation_residual: Sci(p.relation_residual),
        }
    }
}

fn header() -> Vec<&'static str> {
    MANIFOLD_CSV_HEADER.split(',').collect()
}

/// One trim-manifold curve as CSV (header + one line per point; empty fields where the
/// full-model trim was not computed).
pub fn manifold_csv(curve: &ManifoldCurve) -> Result<String, AnalysisError> {
    crate::output::csv_string(&header(), curve.points.iter().map(ManifoldRow::from))
}

/// Writes [`manifold_csv`] of `curve` to `path`, atomically.
pub fn write_manifold_csv(curve: &ManifoldCurve, path: &Path) -> Result<(), AnalysisError> {
    crate::output::write_csv(path, &header(), curve.points.iter().map(ManifoldRow::from))
}

/// File stem of a curve (`manifold_alpha_4deg`, `manifold_alpha_2.5deg`).
pub fn manifold_stem(curve: &ManifoldCurve) -> String {
    format!("manifold_alpha_{}deg", curve.alpha_deg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_is_the_row_type() {
        let p = ManifoldPoint {
            mach: 5.0,
            speed_mps: 1500.0,
            altitude_m: 25_000.0,
            delta_deg: None,
            eta: Some(0.5),
            full_trim_alpha_deg: None,
            delta_feasible: true,
            eta_feasible: true,
            in_envelope: false,
            relation_residual: 1.5e-12,
        };
        assert_eq!(
            crate::output::csv_field_names(&ManifoldRow::from(&p)),
            MANIFOLD_CSV_HEADER
        );
        let curve = ManifoldCurve {
            alpha_deg: 4.0,
            alpha_bar_deg: 5.0,
            mass_kg: 4000.0,
            points: vec![p],
        };
        assert_eq!(
            manifold_csv(&curve).unwrap(),
            format!("{MANIFOLD_CSV_HEADER}\n5,1500,25000,,0.5,,true,true,false,1.5e-12\n")
        );
    }
}
