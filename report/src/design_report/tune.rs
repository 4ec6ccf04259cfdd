//! The tuning section: the gains tuned by sequential convex programming, the active
//! constraints, and the given against the tuned gains on the validation flights and the
//! region check.

use super::{subdir, Design, Tracker};
use crate::document::{Cell, DataTable, Document};
use crate::error::ReportError;
use crate::outputs::tune_files;
use crate::WrittenFigure;
use std::path::{Path, PathBuf};
use waverider_analysis::flight::{IntegralLawDesign, LawChoice};
use waverider_analysis::tune::{
    Targets, TuneResult, TuneSettings, TuneStatus, TunedAndValidated, TuningProblem, Validation,
    ValidationRow,
};
use waverider_analysis::AnalysisError;
use waverider_design::{IntegralGains, LawKind, LeverMode};
use waverider_model::TruthVehicle;

/// Tunes the gains, validates them against the given ones, writes `tune/tune.json`,
/// `gains-tuned.toml` and the tuning figures, and adds the section to `doc`; returns the
/// tuning status.
pub(crate) fn section(
    doc: &mut Document,
    design: &Design<'_>,
    tune_settings: &TuneSettings,
    out: &Path,
    files: &mut Vec<PathBuf>,
    tracker: &Tracker,
) -> Result<String, ReportError> {
    let Design {
        params,
        gains,
        settings,
    } = *design;
    let plant = TruthVehicle::new(params, params.mass.initial_kg).map_err(AnalysisError::from)?;
    let problem = TuningProblem::new(
        params,
        &plant,
        *gains,
        Targets::default(),
        tune_settings.clone(),
    )?;
    let scenarios: Vec<&str> = settings
        .validation_scenarios
        .iter()
        .map(String::as_str)
        .collect();
    let outcome = problem.tune_and_validate(&scenarios, |_| {})?;
    tracker.tick("tuning");
    tracker.tick("validation");
    let TunedAndValidated {
        result, validation, ..
    } = &outcome;
    let dir = subdir(out, "tune")?;
    let status = result.status.name();
    doc.heading(2, "tuning", "Tuned gains");
    doc.paragraph(format!(
        "Sequential convex programming over the logs of the ten saturation and feedback gains: each iteration flies the tuning set (launch and altitude step × 3 cases × 2 masses, truth model) on dual-number gains, solves a Clarabel QP for the step under the AoA band [{}, {}]° and |q| ≤ {}°/s after the first {} s, and accepts it only if the simulated merit decreases. Status: {status} after {} iterations (at most {}).",
        tune_settings.alpha_min_deg,
        tune_settings.alpha_max_deg,
        tune_settings.q_max_deg_s,
        tune_settings.window_s,
        result.iterations,
        settings.tune_iterations
    ));
    let (data, figs) = write_tuning(&outcome, &dir, files)?;
    if let TuneStatus::Infeasible { family, condition } = &result.status {
        doc.paragraph(format!(
            "The {} constraint cannot be met: {condition}. No tuned gains.",
            family.name()
        ));
        return Ok(status.to_string());
    }
    variables_table(doc, result, "The tuned variables: given and tuned values");
    let mut t = DataTable::new(
        "Active constraints of the last QP (flight, time, value against its limit, multiplier)",
        &[
            "family",
            "scenario",
            "case",
            "mass (kg)",
            "t (s)",
            "value",
            "limit",
            "multiplier",
        ],
    );
    for c in &result.active_constraints {
        t.push(vec![
            Cell::text(c.family.name()),
            Cell::text(&c.scenario),
            Cell::text(&c.case),
            Cell::num(c.mass_kg, 0),
            Cell::num(c.t_s, 2),
            Cell::num(c.value, 3),
            Cell::num(c.limit, 3),
            Cell::sci(c.multiplier, 2),
        ]);
    }
    if result.active_constraints.is_empty() {
        doc.paragraph("No constraint is active at the solution of the last QP.");
    } else {
        doc.table(t);
    }
    if let Some(v) = &validation {
        validation_tables(doc, v, "");
    }
    tuning_figures(doc, out, &figs, "");
    doc.files(out, &data);
    integral_subsection(doc, design, tune_settings, &scenarios, &dir, out, files)?;
    Ok(status.to_string())
}

/// The integral law tuned the same way (its four gains free beside the paper's ten, the same
/// limits, tuning set and iterations), validated on the same flights:
/// `tune/integral/tune.json`, `gains-tuned.toml`, and its tables.
fn integral_subsection(
    doc: &mut Document,
    design: &Design<'_>,
    tune_settings: &TuneSettings,
    scenarios: &[&str],
    tune_dir: &Path,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<(), ReportError> {
    let plant = TruthVehicle::new(design.params, design.params.mass.initial_kg)
        .map_err(AnalysisError::from)?;
    let law = LawChoice::Integral(IntegralLawDesign {
        gains: *design.gains,
        integral: IntegralGains::default(),
        lever_mode: LeverMode::Reference,
    });
    let problem = TuningProblem::for_law(
        design.params,
        &plant,
        &law,
        Targets::for_law(LawKind::Integral),
        tune_settings.clone(),
    )?;
    let outcome = problem.tune_and_validate(scenarios, |_| {})?;
    let TunedAndValidated {
        result, validation, ..
    } = &outcome;
    let dir = subdir(tune_dir, "integral")?;
    let (data, figs) = write_tuning(&outcome, &dir, files)?;
    doc.heading(3, "tuning-integral", "The integral law, tuned the same way");
    doc.paragraph(format!(
        "The integral law (docs/integral-law.md, default [integral] gains to start) tuned by the same SCP on the same tuning set, limits and iteration budget, its four gains t_integral_s, c_attitude, c_specific_force_s and c_pitch_s2 free beside the paper's ten (fourteen dual directions). Where the climb governor (I10) moves the governed altitude, its sensitivity to the gains is not carried (a reference value), so the linear model is weaker there; steps are accepted by simulation. Status: {} after {} iterations.",
        result.status.name(),
        result.iterations
    ));
    if let TuneStatus::Infeasible { family, condition } = &result.status {
        doc.paragraph(format!(
            "The {} constraint cannot be met: {condition}. No tuned gains.",
            family.name()
        ));
        doc.files(out, &data);
        return Ok(());
    }
    variables_table(
        doc,
        result,
        "The integral law's tuned variables: given and tuned values",
    );
    if let Some(v) = validation {
        validation_tables(doc, v, ": the integral law");
    }
    tuning_figures(doc, out, &figs, ", the integral law");
    doc.files(out, &data);
    Ok(())
}

/// The free variables of a tuning, given and tuned.
fn variables_table(doc: &mut Document, result: &TuneResult, title: &str) {
    let mut t = DataTable::new(title, &["variable", "given", "tuned", "ratio"]);
    for (name, start, tuned) in &result.variables {
        t.push(vec![
            Cell::text(name),
            Cell::sig(*start, 4),
            Cell::sig(*tuned, 4),
            Cell::num(tuned / start, 3),
        ]);
    }
    doc.table(t);
}

/// The validation flights and the region comparison of a tuning; `law` is appended to the
/// tables' titles.
fn validation_tables(doc: &mut Document, v: &Validation, law: &str) {
    let mut t = DataTable::new(
        format!("Given versus tuned gains on the validation flights (truth model){law}"),
        &[
            "scenario",
            "case",
            "gains",
            "max |q| in window (deg/s)",
            "max |q| after (deg/s)",
            "α min after (deg)",
            "α max after (deg)",
            "α recovery (s)",
            "alt err (m)",
            "Mach err",
            "fuel (kg)",
        ],
    );
    let row = |t: &mut DataTable, which: &str, r: &ValidationRow| {
        t.push(vec![
            Cell::text(&r.scenario),
            Cell::text(&r.case),
            Cell::text(which),
            Cell::num(r.max_abs_q_window_deg_s, 2),
            Cell::num(r.max_abs_q_after_deg_s, 2),
            Cell::num(r.alpha_range_after_deg.0, 2),
            Cell::num(r.alpha_range_after_deg.1, 2),
            Cell::num(r.alpha_recovery_s, 2),
            Cell::num(r.final_errors.0, 1),
            Cell::num(r.final_errors.1, 4),
            Cell::num(r.fuel_kg, 1),
        ])
    };
    for (d, tu) in v.default.iter().zip(&v.tuned) {
        row(&mut t, "given", d);
        row(&mut t, "tuned", tu);
    }
    doc.table(t);
    let mut t = DataTable::new(
        format!(
            "Region check (sampled) with the given and the tuned gains{law}{}",
            if law.is_empty() {
                ""
            } else {
                " (W_I over the box extended by the estimates)"
            }
        ),
        &[
            "h (m)",
            "Mach",
            "violations given (%)",
            "violations tuned (%)",
            "level c given",
            "level c tuned",
        ],
    );
    for r in &v.region {
        t.push(vec![
            Cell::num(r.altitude_m, 0),
            Cell::num(r.mach, 2),
            Cell::num(100.0 * r.default_violation_fraction, 2),
            Cell::num(100.0 * r.tuned_violation_fraction, 2),
            Cell::opt(r.default_level_set_c, 3),
            Cell::opt(r.tuned_level_set_c, 3),
        ]);
    }
    doc.table(t);
}

/// A tuning's files under `dir`, written as `tune --write DIR/gains-tuned.toml --out DIR`
/// writes them ([`tune_files`]): `tune.json` (the same document), the gains file and, with
/// gains, the figures. Every path goes onto `files` (data first, as the report lists them);
/// returns the data files and the figures.
fn write_tuning(
    outcome: &TunedAndValidated,
    dir: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<(Vec<PathBuf>, Vec<WrittenFigure>), ReportError> {
    let toml = dir.join("gains-tuned.toml");
    let mut written = Vec::new();
    let figs = tune_files(
        outcome,
        "waverider report",
        Some(&toml),
        Some(dir),
        &mut written,
    );
    let data: Vec<PathBuf> = [dir.join("tune.json"), toml]
        .into_iter()
        .filter(|p| written.contains(p))
        .collect();
    files.extend(data.iter().cloned());
    files.extend(written.into_iter().filter(|p| !data.contains(p)));
    Ok((data, figs?))
}

/// The tuning figures of `figs` with their captions; `law` is appended to them.
fn tuning_figures(doc: &mut Document, out: &Path, figs: &[WrittenFigure], law: &str) {
    for w in figs {
        let caption = match w.stem().as_str() {
            "tune_launch" => "The unhealthy launch with the given and the tuned gains: AoA and pitch rate with the limits",
            "tune_altitude_step" => "The altitude step with the given and the tuned gains",
            "tune_history" => "Tuning history: merit, worst constraint violation and trust radius per iteration",
            _ => "Tuning figure",
        };
        doc.figure(out, w, format!("{caption}{law}."));
    }
}
