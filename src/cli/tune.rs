//! `waverider tune`: the gains by sequential convex programming under the AoA and pitch-rate
//! limits.

use super::error::FailedRun;
use super::law::{load_law, FlownLaw, LawArg};
use super::table::{num, KeyValues, Table};
use super::{load_vehicle, to_json, Cli};
use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use waverider_analysis::tune::{
    LawTuningProblem, Targets, TunableLaw, TuneResult, TuneSettings, TuneStatus, TunedAndValidated,
    TuningProblem, Validation, ValidationRow, VALIDATION_SCENARIOS,
};
use waverider_report::outputs::TuneDocument;

/// Tune the law's saturation levels and gains by sequential convex programming: each
/// subproblem a QP solved by Clarabel, built from exact sensitivities of dual-number flights
/// (the launch and the altitude step × the model-error cases × full and near-dry mass, on
/// the truth model), with α within [α_min + margin, α_max − margin] and |q| ≤ q_max − margin
/// from the end of the recovery window on, the pitch-rate peaks inside the window penalised,
/// and every step accepted only when it improves a merit function evaluated by simulation.
///
/// With --law integral (or a gains file with law = "integral") the integral law is tuned
/// (docs/integral-law.md): its gains t_integral_s, c_attitude, c_specific_force_s and
/// c_pitch_s2 are free beside the paper's ten, on fourteen dual directions, under the same
/// limits; --write then writes a gains file that selects the integral law.
///
/// With --law lqr (or law = "lqr") the LQR's weights are tuned (docs/own-law.md): Bryson's
/// nine maxima and the altitude clip of its [lqr] table, whose gain derivatives come from
/// the Riccati equation's implicit derivative, on ten dual directions, under the same
/// limits; --write then writes a gains file that selects the LQR with its tuned [lqr].
///
/// Prints the tuned gains, the active constraints with their multipliers, the predicted and
/// simulated peaks, the iteration history and the default-against-tuned validation (three
/// scenarios × three cases). --write FILE writes a complete gains file (for simulate --gains,
/// verify --gains); --out DIR writes tune.json and the figures tune_launch,
/// tune_altitude_step, tune_history (PNG and SVG). Exit 1 when the limits cannot be met.
#[derive(Debug, Args)]
pub struct TuneArgs {
    /// Upper AoA limit, deg [default: the vehicle's].
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    pub alpha_max_deg: Option<f64>,
    /// Lower AoA limit, deg [default: the vehicle's].
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    pub alpha_min_deg: Option<f64>,
    /// Pitch-rate limit, deg/s [default: the vehicle's].
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub q_max_deg_s: Option<f64>,
    /// Margin inside each limit, deg (and deg/s).
    #[arg(
        long,
        default_value_t = 0.5,
        value_name = "M",
        allow_hyphen_values = true
    )]
    pub margin_deg: f64,
    /// Recovery window from the start of each flight, s.
    #[arg(
        long,
        default_value_t = 1.0,
        value_name = "S",
        allow_hyphen_values = true
    )]
    pub window_s: f64,
    /// Model-error cases of the tuning set, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "nominal,paper-low-torque,paper-high-torque"
    )]
    pub cases: Vec<String>,
    /// Targets file (TOML: [free.NAME] tables with min, max, preferred, weight) [default:
    /// the law's variables free on their default ranges: the paper's ten, for the integral
    /// law also t_integral_s, c_attitude, c_specific_force_s, c_pitch_s2, for the LQR its
    /// ten weights of [lqr] but speed_clip_mps, a decade either way].
    #[arg(long, value_name = "FILE")]
    pub targets: Option<PathBuf>,
    /// Starting gains file [default: the embedded gains]; its `law` key picks the law tuned
    /// unless --law is given.
    #[arg(long, value_name = "FILE")]
    pub gains: Option<PathBuf>,
    /// The law tuned: the paper's, the integral law (its gains then among the free
    /// variables) or the LQR (its weights), under the same AoA and pitch-rate limits
    /// [default: the gains file's `law`, else paper].
    #[arg(long, value_enum)]
    pub law: Option<LawArg>,
    /// Iterations at most.
    #[arg(long, default_value_t = 12, value_name = "N")]
    pub max_iterations: usize,
    /// Write the tuned gains to this file (a complete gains file).
    #[arg(long, value_name = "GAINS.toml")]
    pub write: Option<PathBuf>,
    /// Directory for tune.json and the figures (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the result as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

pub fn run(cli: &Cli, a: &TuneArgs) -> anyhow::Result<String> {
    let params = load_vehicle(cli)?;
    let mut settings = TuneSettings::for_vehicle(&params);
    if let Some(v) = a.alpha_max_deg {
        settings.alpha_max_deg = v;
    }
    if let Some(v) = a.alpha_min_deg {
        settings.alpha_min_deg = v;
    }
    if let Some(v) = a.q_max_deg_s {
        settings.q_max_deg_s = v;
    }
    settings.margin_deg = a.margin_deg;
    settings.window_s = a.window_s;
    settings.max_iterations = a.max_iterations;
    settings.cases = a.cases.clone();
    settings.validate()?;
    let law = load_law(
        &a.gains,
        a.law.map(Into::into),
        waverider_design::LeverMode::Reference,
    )?;
    // A targets file is checked against the law's parameter names before the output
    // directory is made (bad targets write nothing); without one every parameter is free.
    let targets = a.targets.as_deref().map(Targets::from_file).transpose()?;
    match (&law, &targets) {
        (FlownLaw::Lqr(d), Some(t)) => t.validate_names(&d.parameter_names())?,
        (builtin, Some(t)) => t.validate_for(builtin.kind())?,
        (_, None) => {}
    }
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the output directory {}", dir.display()))?;
    }
    let bar = (!a.json || std::io::stderr().is_terminal()).then(|| {
        let b = ProgressBar::new(settings.max_iterations as u64);
        b.set_style(
            ProgressStyle::with_template("{spinner} tuning [{bar:30}] iteration {pos}/{len} {msg}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        b
    });
    let progress = |it: &waverider_analysis::tune::Iteration| {
        if let Some(b) = &bar {
            b.set_position(it.iteration as u64);
            b.set_message(format!(
                "merit {:.4}, worst {:+.2}, radius {:.3}",
                it.merit, it.worst_violation, it.trust_radius
            ));
        }
    };
    let plant = waverider_model::TruthVehicle::new(&params, params.mass.initial_kg)?;
    let outcome = match law {
        FlownLaw::Lqr(design) => {
            let targets = targets.unwrap_or_else(|| Targets::all_free(&design));
            LawTuningProblem::new(&params, &plant, design, targets, settings)?
                .tune_and_validate(&VALIDATION_SCENARIOS, progress)?
                .0
        }
        builtin => {
            let law = builtin.builtin("tune", "gains that lift to dual numbers")?;
            let targets = targets.unwrap_or_else(|| Targets::for_law(law.kind()));
            TuningProblem::for_law(&params, &plant, &law, targets, settings)?
                .tune_and_validate(&VALIDATION_SCENARIOS, progress)?
        }
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let TunedAndValidated {
        result, validation, ..
    } = &outcome;
    let mut written = Vec::new();
    waverider_report::outputs::tune_files(
        &outcome,
        "waverider tune",
        a.write.as_deref(),
        a.out.as_deref(),
        &mut written,
    )?;
    let files: Vec<String> = crate::cli::file_names(&written).collect();
    let text = if a.json {
        to_json(&TuneDocument {
            result,
            validation,
            files,
        })?
    } else {
        render(result, validation, &files)
    };
    match &result.status {
        TuneStatus::Infeasible { family, condition } => Err(FailedRun {
            output: text,
            message: format!(
                "the {} constraint cannot be met: {condition}",
                family.name()
            ),
        }
        .into()),
        TuneStatus::QpFailed { status } => Err(FailedRun {
            output: text,
            message: format!("Clarabel could not solve a subproblem: {status:?}"),
        }
        .into()),
        _ => Ok(text),
    }
}

fn render(r: &TuneResult, v: &Option<Validation>, files: &[String]) -> String {
    let s = &r.settings;
    let mut kv = KeyValues::default();
    kv.row("status", r.status.name(), "")
        .row("law", &r.law, "")
        .row("iterations", r.iterations, "")
        .row(
            "limits after the window",
            format!(
                "alpha in [{} + {m}, {} - {m}] deg, |q| <= {} - {m} deg/s from t = {} s",
                num(s.alpha_min_deg),
                num(s.alpha_max_deg),
                num(s.q_max_deg_s),
                num(s.window_s),
                m = num(s.margin_deg)
            ),
            "",
        )
        .row(
            "tuning set",
            format!(
                "{} x {} x {} flights",
                s.scenarios.join(", "),
                s.cases.join(", "),
                s.masses_kg
                    .iter()
                    .map(|m| num(*m))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            "scenarios x cases x masses (kg)",
        );
    if let TuneStatus::Infeasible { family, condition } = &r.status {
        kv.row("infeasible", family.name(), condition);
    }
    let mut out = kv.render("gain tuning (SCP, Clarabel QPs)");
    if !r.variables.is_empty() {
        out.push_str("\ngains (start -> tuned)\n");
        let mut t = Table::new(&["gain", "start", "tuned", "ratio"]);
        for (name, a, b) in &r.variables {
            t.push(vec![
                name.clone(),
                format!("{a:.4e}"),
                format!("{b:.4e}"),
                format!("{:.3}", b / a),
            ]);
        }
        out.push_str(&t.render());
    }
    if !r.history.is_empty() {
        out.push_str("\niterations (simulated merit and worst constraint at the start of each)\n");
        let mut t = Table::new(&[
            "it",
            "objective",
            "merit",
            "worst_g",
            "radius",
            "rows",
            "rejected",
            "step",
        ]);
        for h in &r.history {
            t.push(vec![
                h.iteration.to_string(),
                format!("{:.5}", h.objective),
                format!("{:.5}", h.merit),
                format!("{:+.3}", h.worst_violation),
                format!("{:.4}", h.trust_radius),
                h.rows.to_string(),
                h.rejected.to_string(),
                format!("{:.4}", h.step),
            ]);
        }
        out.push_str(&t.render());
    }
    if !r.active_constraints.is_empty() {
        out.push_str(
            "\nactive constraints of the last QP (multiplier: objective cost per degree)\n",
        );
        let mut t = Table::new(&[
            "family",
            "scenario",
            "case",
            "mass_kg",
            "t_s",
            "value",
            "limit",
            "multiplier",
        ]);
        for c in &r.active_constraints {
            t.push(vec![
                c.family.name().into(),
                c.scenario.clone(),
                c.case.clone(),
                num(c.mass_kg),
                format!("{:.2}", c.t_s),
                format!("{:.3}", c.value),
                format!("{:.3}", c.limit),
                format!("{:.3e}", c.multiplier),
            ]);
        }
        out.push_str(&t.render());
    }
    if let Some(v) = v {
        out.push_str("\nvalidation by simulation (truth model): default | tuned\n");
        let mut t = Table::new(&[
            "scenario",
            "case",
            "q_window",
            "q_after",
            "alpha_after",
            "recovery_s",
            "step_s",
            "final_h_err",
            "fuel_kg",
        ]);
        let pair = |a: f64, b: f64, p: usize| format!("{a:.p$} | {b:.p$}");
        for (d, n) in v.default.iter().zip(&v.tuned) {
            t.push(vec![
                d.scenario.clone(),
                d.case.clone(),
                pair(d.max_abs_q_window_deg_s, n.max_abs_q_window_deg_s, 1),
                pair(d.max_abs_q_after_deg_s, n.max_abs_q_after_deg_s, 1),
                format!(
                    "{:.1}..{:.1} | {:.1}..{:.1}",
                    d.alpha_range_after_deg.0,
                    d.alpha_range_after_deg.1,
                    n.alpha_range_after_deg.0,
                    n.alpha_range_after_deg.1
                ),
                pair(d.alpha_recovery_s, n.alpha_recovery_s, 2),
                step(d, n),
                pair(d.final_errors.0, n.final_errors.0, 0),
                pair(d.fuel_kg, n.fuel_kg, 1),
            ]);
        }
        out.push_str(&t.render());
        if !v.region.is_empty() {
            out.push_str("\nverify region at the tuning references (default box, 4096 samples): default | tuned\n");
            let mut t = Table::new(&["altitude_m", "Mach", "violation_fraction", "level_set_c"]);
            let c = |v: Option<f64>| v.map_or("none".to_string(), |c| format!("{c:.3e}"));
            for r in &v.region {
                t.push(vec![
                    num(r.altitude_m),
                    num(r.mach),
                    format!(
                        "{:.4} | {:.4}",
                        r.default_violation_fraction, r.tuned_violation_fraction
                    ),
                    format!("{} | {}", c(r.default_level_set_c), c(r.tuned_level_set_c)),
                ]);
            }
            out.push_str(&t.render());
        }
    }
    for f in files {
        out.push_str(&format!("wrote {f}\n"));
    }
    out
}

fn step(d: &ValidationRow, n: &ValidationRow) -> String {
    let f = |v: Option<f64>| match v {
        Some(x) if x.is_finite() => format!("{x:.0}"),
        Some(_) => "never".into(),
        None => "-".into(),
    };
    format!("{} | {}", f(d.step_settling_s), f(n.step_settling_s))
}
