//! The trim-manifold section: one curve per trim AoA, `manifold/manifold_alpha_<α₀>deg.csv`
//! and the manifold figure.

use super::{subdir, ReportSettings};
use crate::document::{Cell, DataTable, Document};
use crate::error::ReportError;
use crate::figures::manifold::write_manifold_figure;
use std::path::{Path, PathBuf};
use waverider_analysis::manifold::{manifold_stem, write_manifold_csv};
use waverider_analysis::schedule::{ScheduleSettings, MAX_SCHEDULE_POINTS};
use waverider_analysis::AnalysisError;
use waverider_model::{trim_manifold, DesignVehicle, VehicleParams};

/// Traces the manifolds, writes their data and figure and adds the section to `doc`.
pub(crate) fn section(
    doc: &mut Document,
    params: &VehicleParams,
    settings: &ReportSettings,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<(), ReportError> {
    let mass = params.mass.initial_kg;
    let vehicle = DesignVehicle::new(params, mass).map_err(AnalysisError::from)?;
    let s = ScheduleSettings::for_vehicle(params);
    let points = (4 * (settings.schedule_points - 1) + 1).min(MAX_SCHEDULE_POINTS);
    let curves = settings
        .manifold_alpha_deg
        .iter()
        .map(|&a| trim_manifold(&vehicle, a, s.mach_min, s.mach_max, points))
        .collect::<Result<Vec<_>, _>>()
        .map_err(AnalysisError::from)?;
    let dir = subdir(out, "manifold")?;
    doc.heading(2, "manifold", "Trim manifold");
    doc.paragraph(format!(
        "For each body-axis trim AoA α₀, the curve ρ(h₀) φ(V₀) ᾱ₀ = g in (Mach, altitude) of the design model at {mass} kg, with the full-model elevator and throttle at each point; beyond η = 1 the vehicle cannot hold the point."
    ));
    let mut t = DataTable::new(
        "Trim manifolds: altitude range and the feasible stretch per α₀",
        &[
            "α₀ (deg)",
            "ᾱ₀ (deg)",
            "h at M min (m)",
            "h at M max (m)",
            "feasible Mach",
            "points",
        ],
    );
    let mut csvs = Vec::new();
    for c in &curves {
        let path = dir.join(format!("{}.csv", manifold_stem(c)));
        write_manifold_csv(c, &path)?;
        csvs.push(path);
        let feasible: Vec<f64> = c
            .points
            .iter()
            .filter(|p| p.in_envelope && p.delta_feasible && p.eta_feasible)
            .map(|p| p.mach)
            .collect();
        let range = match (feasible.first(), feasible.last()) {
            (Some(a), Some(b)) => format!("{a:.2} – {b:.2}"),
            _ => "none".into(),
        };
        t.push(vec![
            Cell::num(c.alpha_deg, 1),
            Cell::num(c.alpha_bar_deg, 4),
            Cell::opt(c.points.first().map(|p| p.altitude_m), 0),
            Cell::opt(c.points.last().map(|p| p.altitude_m), 0),
            Cell::text(range),
            Cell::num(c.points.len() as f64, 0),
        ]);
    }
    doc.table(t);
    let written = write_manifold_figure(&curves, &dir)?;
    doc.figure(
        out,
        &written,
        "Trim manifolds: altitude, elevator and throttle against Mach, one line per α₀; η = 1 dashed.",
    );
    files.extend(written.paths().map(Path::to_path_buf));
    doc.files(out, &csvs);
    files.extend(csvs);
    Ok(())
}
