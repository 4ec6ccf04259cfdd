//! The schedule section: trim, lever, modes and zeros along the reference schedule, with
//! `schedule/schedule.csv`, `schedule.json` and the schedule figures.

use super::subdir;
use crate::document::{Cell, DataTable, Document};
use crate::error::ReportError;
use crate::figures::paths;
use crate::figures::schedule::write_schedule_figures;
use std::path::{Path, PathBuf};
use waverider_analysis::output::write_json;
use waverider_analysis::schedule::{schedule, write_schedule_csv, SchedulePoint, ScheduleSettings};
use waverider_analysis::ModeKind;
use waverider_model::VehicleParams;

/// Computes the schedule, writes its data and figures and adds the section to `doc`.
pub(crate) fn section(
    doc: &mut Document,
    params: &VehicleParams,
    s: &ScheduleSettings,
    gains: &waverider_design::Gains,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<Vec<SchedulePoint>, ReportError> {
    let points = schedule(params, s)?;
    let dir = subdir(out, "schedule")?;
    let csv = dir.join("schedule.csv");
    write_schedule_csv(&points, &csv)?;
    let json = dir.join("schedule.json");
    write_json(&points, &json)?;
    files.extend([csv.clone(), json]);
    doc.heading(2, "schedule", "Trim and linearisation along the schedule");
    doc.paragraph(format!(
        "The equilibrium, the lever l_e of point D, the modes and the right-half-plane zeros at {} Mach numbers from {} to {} on the reference schedule h(M), for the design and the truth model at {} kg. An equilibrium outside a limit is still solved and the limit it needs is named.",
        s.points,
        s.mach_min,
        s.mach_max,
        s.masses_kg.iter().map(|m| format!("{m}")).collect::<Vec<_>>().join(" and ")
    ));
    let mut t = DataTable::new(
        "Trim, lever, modes and zeros along the schedule (SP short period, ph phugoid; rhp: largest right-half-plane zero)",
        &[
            "model", "mass (kg)", "Mach", "h (m)", "α (deg)", "δ (deg)", "η", "L/D", "l_e (m)",
            "SP ω_n (rad/s)", "SP ζ", "ph period (s)", "ph ζ", "height τ (s)", "rhp δ→h (1/s)",
            "rhp δ→h_D (1/s)", "trim",
        ],
    );
    for p in &points {
        let sp = p.mode(ModeKind::ShortPeriod);
        let ph = p.mode(ModeKind::Phugoid);
        let hm = p.mode(ModeKind::Height);
        t.push(vec![
            Cell::text(p.model.to_string()),
            Cell::num(p.mass_kg, 0),
            Cell::num(p.mach, 2),
            Cell::num(p.altitude_m, 0),
            Cell::num(p.alpha_deg, 3),
            Cell::num(p.delta_deg, 3),
            Cell::num(p.eta, 4),
            Cell::num(p.lift_to_drag, 2),
            Cell::num(p.lever_m, 3),
            Cell::opt(sp.map(|m| m.natural_frequency_rad_s), 3),
            Cell::opt(sp.map(|m| m.damping_ratio), 3),
            Cell::opt(ph.and_then(|m| m.period_s), 1),
            Cell::opt(ph.map(|m| m.damping_ratio), 4),
            Cell::opt(hm.and_then(|m| m.time_constant_s), 0),
            Cell::opt(p.rhp_zero_h(), 3),
            Cell::opt(p.rhp_zero_h_d(), 3),
            Cell::text(if p.feasible {
                "ok".to_string()
            } else {
                p.violations.join("; ")
            }),
        ]);
    }
    t.csv = Some(PathBuf::from("schedule/schedule.csv"));
    doc.table(t);
    closed_loop_table(doc, params, &points, gains, &dir, files)?;
    let written = write_schedule_figures(&points, params, &dir)?;
    let captions = [
        ("schedule_trim", "Trim α, δ and η against Mach per model and mass, with the limits dashed; infeasible points marked."),
        ("schedule_eigenvalues", "Eigenvalues of the linearisation along the schedule in the complex plane."),
        ("schedule_zeros", "Right-half-plane zeros of δ → h at the centre of mass and of δ → h_D at point D against Mach: the reduction point moves the zero far out."),
    ];
    for w in &written {
        let stem = w.stem();
        let caption = captions
            .iter()
            .find(|(s, _)| *s == stem)
            .map_or(stem.as_str(), |(_, c)| c);
        doc.figure(out, w, caption);
    }
    files.extend(paths(&written));
    doc.files(out, &[csv]);
    Ok(points)
}

/// Both laws' closed loops at their rest points along the design-model schedule
/// (`schedule --closed-loop`), as a table and `schedule/closed_loop.json`.
fn closed_loop_table(
    doc: &mut Document,
    params: &VehicleParams,
    points: &[SchedulePoint],
    gains: &waverider_design::Gains,
    dir: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<(), ReportError> {
    let file = waverider_design::GainsFile {
        gains: *gains,
        ..waverider_design::GainsFile::default()
    };
    let rows = waverider_analysis::closed_loop::closed_loop_along(params, points, &file)?;
    let json = dir.join("closed_loop.json");
    write_json(&rows, &json)?;
    files.push(json);
    doc.paragraph(
        "The closed loop of each law linearised at its rest point (the design model's trim of the reference; for the integral law with default [integral] gains its estimates b̂, d̂, r̂ are states of the loop), in continuous time with the inputs at the law's fixed point: ż = J z with J = F_z + F_u (I − c_u)⁻¹ c_z from one dual-number evaluation of the same generic law and plant (analysis::closed_loop). The spectral abscissa is the largest real part of J's eigenvalues; the time constant is that of the slowest mode. The integral law's extra poles are the price of removing the asymptotic error; its attitude loop is the cubic of docs/integral-law.md §7.",
    );
    let mut t = DataTable::new(
        "Closed loop at the rest point along the schedule (design model): both laws",
        &[
            "mass (kg)",
            "Mach",
            "h (m)",
            "paper: abscissa (1/s)",
            "paper: slowest τ (s)",
            "integral: abscissa (1/s)",
            "integral: slowest τ (s)",
            "stable",
        ],
    );
    for r in &rows {
        t.push(vec![
            Cell::num(r.mass_kg, 0),
            Cell::num(r.mach, 2),
            Cell::num(r.altitude_m, 0),
            Cell::sci(r.paper.spectral_abscissa_per_s, 3),
            Cell::num(r.paper.slowest_time_constant_s(), 1),
            Cell::sci(r.integral.spectral_abscissa_per_s, 3),
            Cell::num(r.integral.slowest_time_constant_s(), 1),
            Cell::text(match (r.paper.stable, r.integral.stable) {
                (true, true) => "both",
                (true, false) => "paper only",
                (false, true) => "integral only",
                (false, false) => "neither",
            }),
        ]);
    }
    doc.table(t);
    Ok(())
}
