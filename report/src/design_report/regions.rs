//! The region section: the sampled Lyapunov-decrease check over a box at every
//! design-model schedule point, with the samples and slices at the point nearest Mach 5;
//! the integral law's W_I beside the paper's W₂ at each point (`docs/integral-law.md` §9b).

use super::{subdir, Design, Tracker};
use crate::document::{Cell, DataTable, Document};
use crate::error::ReportError;
use crate::figures::paths;
use crate::figures::verify::write_region_figures;
use std::path::{Path, PathBuf};
use waverider_analysis::output::write_json;
use waverider_analysis::scenario::builtin_case;
use waverider_analysis::schedule::SchedulePoint;
use waverider_analysis::verify::{
    region_slices, verify_region, write_samples_csv, RegionOutcome, RegionPoint, RegionResult,
    RegionSettings,
};
use waverider_design::IntegralGains;
use waverider_model::ModelKind;

/// A region check at one schedule point.
pub(crate) struct RegionRow {
    mass_kg: f64,
    mach: f64,
    altitude_m: f64,
    /// The check's result, or why the point was not checked.
    pub(crate) result: Result<RegionResult, String>,
    /// The integral law's check (W_I over the box extended by the estimates) at the same
    /// point, or why it was not checked.
    pub(crate) integral: Result<RegionResult, String>,
}

/// Runs the region check at every design-model schedule point, writes
/// `regions/regions.json` and, at the point nearest Mach 5, `samples.csv` and the slice
/// figures, and adds the section to `doc`.
pub(crate) fn section(
    doc: &mut Document,
    design: &Design<'_>,
    points: &[SchedulePoint],
    out: &Path,
    files: &mut Vec<PathBuf>,
    tracker: &Tracker,
) -> Result<Vec<RegionRow>, ReportError> {
    let Design {
        params,
        gains,
        settings,
    } = *design;
    let case = builtin_case("nominal").expect("built in");
    let rs = RegionSettings {
        samples: settings.region_samples,
        threads: settings.threads,
        ..RegionSettings::default()
    };
    rs.validate()?;
    let dir = subdir(out, "regions")?;
    let region_problem = |altitude_m: f64, mach: f64, mass_kg: f64| {
        let point = waverider_analysis::OperatingPoint {
            altitude_m,
            mach,
            mass_kg,
        };
        waverider_analysis::verify::RegionProblem::new(point, *gains)
            .with_case("nominal", case)
            .with_settings(rs)
    };
    let mut rows: Vec<RegionRow> = Vec::new();
    // The samples of the checked point nearest Mach 5 at the first mass are kept for the
    // samples file and the slices (the first such point on a tie).
    let mut picked: Option<(usize, RegionResult, Vec<RegionPoint>)> = None;
    let distance = |mach: f64| (mach - 5.0).abs();
    for p in points.iter().filter(|p| p.model == ModelKind::Design) {
        let result = if p.feasible {
            verify_region(params, &region_problem(p.altitude_m, p.mach, p.mass_kg))
                .map(|(r, samples)| {
                    let nearer = picked
                        .as_ref()
                        .is_none_or(|(i, _, _)| distance(p.mach) < distance(rows[*i].mach));
                    if p.mass_kg == settings.masses_kg[0] && nearer {
                        picked = Some((rows.len(), r.clone(), samples));
                    }
                    r
                })
                .map_err(|e| e.to_string())
        } else {
            Err(format!("no feasible trim ({})", p.violations.join("; ")))
        };
        let integral = if p.feasible {
            let problem = region_problem(p.altitude_m, p.mach, p.mass_kg)
                .with_integral_law(IntegralGains::default());
            verify_region(params, &problem)
                .map(|(r, _)| r)
                .map_err(|e| e.to_string())
        } else {
            Err("no feasible trim".into())
        };
        tracker.tick("regions");
        rows.push(RegionRow {
            mass_kg: p.mass_kg,
            mach: p.mach,
            altitude_m: p.altitude_m,
            result,
            integral,
        });
    }
    let results: Vec<&RegionResult> = rows.iter().filter_map(|r| r.result.as_ref().ok()).collect();
    let json = dir.join("regions.json");
    write_json(&results, &json)?;
    files.push(json.clone());
    let integral_results: Vec<&RegionResult> = rows
        .iter()
        .filter_map(|r| r.integral.as_ref().ok())
        .collect();
    let integral_json = dir.join("regions_integral.json");
    write_json(&integral_results, &integral_json)?;
    files.push(integral_json.clone());

    doc.heading(
        2,
        "regions",
        "Lyapunov decrease over regions, per schedule point",
    );
    let b = rs.half_widths;
    doc.paragraph(format!(
        "At every design-model schedule point with a feasible trim: {} Owen-scrambled Sobol samples of the box h ± {} m, V ± {} m/s, γ_D ± {}°, θ − θ_c ± {}°, q − q_c ± {}°/s around the reference, the inputs at the law's fixed point, Ẇ₂ along the full flow (11) of the design model; the worst sample refined by a compass search. This is sampling evidence, not a proof. level c is the largest c such that no violation was found in {{W₂ < c}} inside the box.",
        rs.samples, b.altitude_m, b.speed_mps, b.gamma_deg, b.theta_deg, b.q_deg_s
    ));
    let e = rs.estimates;
    doc.paragraph(format!(
        "Beside it, the integral law (default [integral] gains) at the same points: its extended function W_I = W₂ + Σ c_i/2 β̂_i² (I4) over the same box extended by the estimates b̂ ± {}°, d̂ ± {} m/s², r̂ ± {}°/s² (the design model is the plant, so the estimates are their own errors), Ẇ_I along the same flow with the estimates moving at their rates (I5) under the anti-windup (I7), split as (I11) (docs/integral-law.md §9b). Ẇ_I is indefinite to second order at the rest point (the altitude integral c_b b̂ a_h/T_I), so increases are expected at every scale: the integral law's convergence rests on its rest point and the invariance principle, not on a certificate.",
        e.attitude_deg, e.specific_force_mps2, e.pitch_acceleration_deg_s2
    ));
    let mut t = DataTable::new(
        "Region checks along the schedule",
        &[
            "mass (kg)",
            "Mach",
            "h (m)",
            "outcome",
            "violations (%)",
            "worst Ẇ₂",
            "worst W₂",
            "cause of the worst",
            "level c",
            "bounded by",
            "integral: violations (%)",
            "integral: worst Ẇ_I",
            "integral: cause",
            "integral: level c",
        ],
    );
    for r in &rows {
        let mut cells = vec![
            Cell::num(r.mass_kg, 0),
            Cell::num(r.mach, 2),
            Cell::num(r.altitude_m, 0),
        ];
        match &r.result {
            Ok(x) => cells.extend([
                Cell::text(match x.outcome {
                    RegionOutcome::Violated => "violated",
                    RegionOutcome::NoViolationFound => "no violation found",
                }),
                Cell::num(100.0 * x.violation_fraction, 2),
                Cell::sci(x.worst.w2_dot, 3),
                Cell::sci(x.worst.w2, 3),
                Cell::text(x.worst.cause.map_or("-", |c| c.name())),
                Cell::opt(x.level_set_c, 3),
                Cell::text(&x.level_set_bound),
            ]),
            Err(e) => cells.push(Cell::text(format!("not checked: {e}"))),
        }
        match (&r.result, &r.integral) {
            (Ok(_), Ok(x)) => cells.extend([
                Cell::num(100.0 * x.violation_fraction, 2),
                Cell::sci(x.worst.extended.map_or(f64::NAN, |e| e.w_i_dot), 3),
                Cell::text(x.worst.cause.map_or("-", |c| c.name())),
                Cell::opt(x.level_set_c, 3),
            ]),
            (Ok(_), Err(e)) => cells.push(Cell::text(format!("integral law not checked: {e}"))),
            (Err(_), _) => {}
        }
        t.push(cells);
    }
    doc.table(t);

    // Samples and slices at the point nearest Mach 5 at the first mass.
    if let Some((i, result, samples)) = picked {
        let r = &rows[i];
        let csv = dir.join("samples.csv");
        write_samples_csv(&samples, &csv)?;
        files.push(csv.clone());
        let slices = region_slices(
            params,
            &region_problem(r.altitude_m, r.mach, r.mass_kg),
            SLICE_GRID,
        )?;
        let written = write_region_figures(&result, &slices, &dir)?;
        for w in &written {
            let stem = w.stem();
            let plane = if stem.ends_with("gamma") {
                "altitude × flight-path angle of D (V = V₀)"
            } else {
                "altitude × speed (γ_D = 0)"
            };
            doc.figure(
                out,
                w,
                format!(
                    "Ẇ₂ on the {plane} slice of the box at Mach {:.2}, {:.0} m, {:.0} kg ({SLICE_GRID}×{SLICE_GRID} grid, θ = θ_c, q = q_c): coloured by decay class, violations red, the level set W₂ = c drawn.",
                    r.mach, r.altitude_m, r.mass_kg
                ),
            );
        }
        files.extend(paths(&written));
        doc.files(out, &[json, integral_json, csv]);
    }
    tracker.tick("regions");
    Ok(rows)
}

/// Grid of the region slices.
const SLICE_GRID: usize = 81;
