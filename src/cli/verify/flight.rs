//! `waverider verify flight`.

use crate::cli::error::FailedRun;
use crate::cli::law::load_law;
use crate::cli::simulate::{build_plant, FlightOptions, ProgressReporter};
use crate::cli::table::{num, KeyValues, Table};
use crate::cli::{load_vehicle, to_json, Cli};
use anyhow::Context;
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;
use waverider_analysis::flight::{Integrator, JumpKind, LawDesign};
use waverider_analysis::scenario::Scenario;
use waverider_analysis::verify::{
    verify_flight, FlightVerification, IncreaseTolerance, VerifyFlightSettings,
};
use waverider_analysis::AnalysisError;
use waverider_design::FlightLaw;

use super::*;

/// Along a flight: W₀, W₁, W₂ and their rates at every control instant by dual numbers
/// (along the simulated plant, the controller's model and its feedback form), the rate of
/// each split into the terms of the proof, every interval where a W increases with its
/// cause, and the jumps at reference switches.
///
/// An instant is increasing when Ẇ > τ W (τ = --relative-rate, default 1e-3 /s). Causes:
/// eta-, alpha-, pitch-, delta-saturation, atmosphere (the indefinite term of (23)),
/// input-hold (the law's held inputs), attitude-lag (W₀), pitch-rate-lag (W₁), reduction
/// (model (11) against its feedback form (15)), model-error (plant against model), and
/// unexplained. Outcome: decreasing, explained-increases, or unexplained-increases (exit 1).
/// With --out DIR: lyapunov_terms.csv, verification.json and the figure
/// lyapunov_verification (PNG and SVG).
///
/// With --law lqr (a law without the paper's structure, with its own rate): the law's own
/// W = e'Pe and its exact rate Ẇ (one dual evaluation along the plant's vector field, the
/// integrators at their rate) at every instant, checked against W's change between instants
/// (the trapezoid with the held inputs' rate at the interval's end; first order in --dt), and
/// the intervals where W increases (no decomposition into causes). With --out DIR:
/// lyapunov_rate.csv, verification.json and the figure lyapunov_verification.
#[derive(Debug, Args)]
pub struct FlightArgs {
    #[command(flatten)]
    pub flight: FlightOptions,
    /// τ of the increase test Ẇ > τ W, 1/s.
    #[arg(
        long,
        default_value_t = 1e-3,
        value_name = "PER_S",
        allow_hyphen_values = true
    )]
    pub relative_rate: f64,
    /// One CSV row (and figure point) every S seconds [default: every step, or the period
    /// that keeps 20 000 rows on long flights]. The intervals always use every instant.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub sample: Option<f64>,
    /// Directory for lyapunov_terms.csv, verification.json and the figure (created if
    /// missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the result as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// A verification (the paper's decomposition, or a law's own rate) and the files written.
#[derive(Debug, Serialize)]
struct VerifyJson<'a, R> {
    #[serde(flatten)]
    result: &'a R,
    files: Vec<String>,
}

/// The flight's plant, and `--out`'s directory made: what both verifications need before
/// they fly.
fn plant_and_out_dir(
    params: &waverider_model::VehicleParams,
    a: &FlightArgs,
    scenario: &Scenario,
) -> anyhow::Result<waverider_analysis::BuiltinVehicle> {
    let plant = build_plant(
        params,
        a.flight.plant,
        a.flight.truth_aero,
        scenario.start.mass_kg,
    )?;
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the output directory {}", dir.display()))?;
    }
    Ok(plant)
}

pub(super) fn run_flight(cli: &Cli, a: &FlightArgs) -> anyhow::Result<String> {
    let params = load_vehicle(cli)?;
    let scenario = Scenario::load(&a.flight.scenario, &params)?;
    let case = scenario.case(&a.flight.case)?;
    let flight = a.flight.settings(Integrator::Rk4);
    flight.validate(scenario.duration_s)?;
    let tolerance = IncreaseTolerance {
        relative_rate_per_s: a.relative_rate,
        ..IncreaseTolerance::default()
    };
    tolerance.validate()?;
    let record_every =
        VerifyFlightSettings::record_every_for(a.sample, a.flight.dt, scenario.duration_s)?;
    let settings = VerifyFlightSettings {
        flight,
        tolerance,
        record_every,
    };
    let flown = load_law(
        &a.flight.gains,
        a.flight.law.map(Into::into),
        flight.lever_mode,
    )?;
    if let crate::cli::law::FlownLaw::Lqr(design) = &flown {
        let law = design.build(&params, &scenario, &case)?;
        return run_flight_rate(&params, a, &scenario, law, &settings);
    }
    let law = flown
        .builtin(
            "verify flight",
            "the paper's structure (decomposition of dW2/dt)",
        )?
        .build(&params, &scenario, &case)?;
    // Refused before anything is written (the decomposition is the paper's).
    law.require_paper_structure("verify flight")
        .map_err(AnalysisError::from)?;
    let plant = plant_and_out_dir(&params, a, &scenario)?;
    let mut progress = ProgressReporter::new(a.json, "verifying");
    let (result, samples) =
        verify_flight(&plant, law, &scenario, &a.flight.case, &settings, |p| {
            progress.update(p)
        })?;
    progress.finish();

    let mut files = Vec::new();
    if let Some(dir) = &a.out {
        let mut written = Vec::new();
        waverider_report::outputs::verification_files(&result, &samples, dir, &mut written)?;
        files.extend(crate::cli::file_names(&written));
    }
    let text = if a.json {
        to_json(&VerifyJson {
            result: &result,
            files,
        })?
    } else {
        render(&result, &files)
    };
    if let Some(i) = result.first_unexplained() {
        let s = &i.at_peak;
        return Err(FailedRun {
            output: text,
            message: format!(
                "{} increases without a cause from {:.2} s to {:.2} s (rise {:.3e}): the decomposition does not account for the dual-number rate there — a bug in the decomposition or a term it does not know; at t = {:.2} s h = {:.1} m, V = {:.2} m/s, gamma = {:.3} deg, theta = {:.3} deg, q = {:.3} deg/s",
                i.function.name(), i.start_s, i.end_s, i.rise, s.t_s, s.altitude_m, s.speed_mps, s.gamma_deg, s.theta_deg, s.q_deg_s
            ),
        }
        .into());
    }
    if !result.completed {
        let why = result
            .events
            .last()
            .map(|e| format!("at t = {:.2} s: {}", e.t_s, e.message))
            .unwrap_or_else(|| "early".into());
        return Err(FailedRun {
            output: text,
            message: format!("the flight of {} stopped {why}", result.scenario),
        }
        .into());
    }
    Ok(text)
}

fn render(r: &FlightVerification, files: &[String]) -> String {
    let mut kv = KeyValues::default();
    kv.row("scenario", &r.scenario, "")
        .row("case", &r.case, "")
        .row("plant", &r.plant, "");
    if r.law != "paper" {
        kv.row("law", &r.law, "");
    }
    if let Some(j) = &r.estimate_jumps {
        kv.row(
            "estimate moves (jumps of W2)",
            j.count,
            &format!("sum {:.3e}, largest {:.3e}", j.total[2], j.largest[2]),
        );
    }
    if let Some(e) = &r.extended {
        kv.row(
            "W_I: model error of dW2/dt outside (I2)",
            format!("{:.2e}", e.check.max_outside_rel),
            &format!(
                "of its largest {:.3e} (the updates cancel the rest)",
                e.check.largest_model_error_w2
            ),
        )
        .row(
            "W_I: integral of dW2/dt model error",
            format!("{:.4e}", e.model_error_w2),
            &format!("along the directions of (I2) {:.4e}", e.along_directions),
        );
    }
    kv.row("duration", num(r.duration_s), "s")
        .row("instants checked", r.instants, "")
        .row("outcome", serde_plain(&r.outcome), "")
        .row(
            "AD rate vs change of W (max rel.)",
            format!("{:.2e}", r.max_ad_fd_rel_error),
            &format!("over {} hold intervals", r.ad_fd_intervals_checked),
        )
        .row(
            "decomposition residual (max rel.)",
            format!("{:.2e}", r.max_decomposition_residual),
            "",
        )
        .row(
            "increase test",
            format!("dW/dt > {:e} W", r.tolerance.relative_rate_per_s),
            "1/s",
        )
        .row("reference-switch jumps", r.jumps.len(), "")
        .row(
            "fuel-gauge refreshes",
            r.mass_refresh_jumps,
            &format!(
                "largest W2 jump {:.2e} of W2",
                r.largest_mass_refresh_jump_w2
            ),
        );
    let mut out = kv.render("Lyapunov decrease along the flight");
    out.push('\n');
    let mut t = Table::new(&[
        "function",
        "increasing",
        "intervals",
        "largest_rise",
        "AD_vs_FD",
    ]);
    for f in &r.functions {
        t.push(vec![
            f.function.name().into(),
            format!("{:.1} %", 100.0 * f.fraction_of_time_increasing),
            f.intervals.to_string(),
            format!("{:.3e}", f.largest_rise),
            format!("{:.2e}", f.max_ad_fd_rel_error),
        ]);
    }
    out.push_str(&t.render());
    if !r.increase_intervals.is_empty() {
        // Per function and cause: how many intervals, their total rise and duration.
        let mut by_cause: std::collections::BTreeMap<(usize, &str, String), (usize, f64, f64)> =
            std::collections::BTreeMap::new();
        for i in &r.increase_intervals {
            let e = by_cause
                .entry((
                    i.function.index(),
                    i.function.name(),
                    i.cause.name().to_string(),
                ))
                .or_default();
            e.0 += 1;
            e.1 += i.rise;
            e.2 += i.duration_s;
        }
        out.push_str("\nincrease intervals by cause (cause = largest positive term of dW/dt over the interval)\n");
        let mut t = Table::new(&["function", "cause", "intervals", "total_rise", "total_s"]);
        for ((_, f, cause), (n, rise, dur)) in &by_cause {
            t.push(vec![
                f.to_string(),
                cause.clone(),
                n.to_string(),
                format!("{rise:.3e}"),
                format!("{dur:.2}"),
            ]);
        }
        out.push_str(&t.render());
        let mut largest: Vec<&_> = r.increase_intervals.iter().collect();
        largest.sort_by(|a, b| b.rise.total_cmp(&a.rise));
        largest.truncate(TABLE_INTERVALS);
        largest.sort_by(|a, b| {
            (a.function.index(), a.start_s)
                .partial_cmp(&(b.function.index(), b.start_s))
                .expect("finite")
        });
        out.push_str(&format!(
            "\nthe {} largest increase intervals (rise = integral of dW/dt; all {} in --json)\n",
            largest.len(),
            r.increase_intervals.len()
        ));
        let mut t = Table::new(&[
            "function", "start_s", "end_s", "rise", "W_start", "cause", "share",
        ]);
        for i in largest {
            let positive: f64 = i.contributions.values().filter(|v| **v > 0.0).sum();
            let best = i.contributions.get(i.cause.name()).copied().unwrap_or(0.0);
            t.push(vec![
                i.function.name().into(),
                format!("{:.2}", i.start_s),
                format!("{:.2}", i.end_s),
                format!("{:.3e}", i.rise),
                format!("{:.3e}", i.w_start),
                i.cause.name().into(),
                format!("{:.0} %", 100.0 * best / positive.max(f64::MIN_POSITIVE)),
            ]);
        }
        out.push_str(&t.render());
    }
    let switches: Vec<_> = r
        .jumps
        .iter()
        .filter(|j| j.kind == JumpKind::ReferenceSwitch)
        .collect();
    if !switches.is_empty() {
        out.push_str("\njumps at reference switches (new law minus old law at the same state)\n");
        let mut t = Table::new(&["t_s", "jump_w0", "jump_w1", "jump_w2", "w2_after"]);
        for j in switches {
            t.push(vec![
                format!("{:.2}", j.t_s),
                format!("{:.3e}", j.jump[0]),
                format!("{:.3e}", j.jump[1]),
                format!("{:.3e}", j.jump[2]),
                format!("{:.3e}", j.after[2]),
            ]);
        }
        out.push_str(&t.render());
    }
    for f in files {
        out.push_str(&format!("wrote {f}\n"));
    }
    out
}

/// `verify flight` of a law with its own rate (`--law lqr`): W = e'Pe and the law's exact
/// Ẇ along the flight, checked against W's change between instants; the intervals where W
/// increases.
fn run_flight_rate<L: waverider_design::FlightLaw<Gain = f64> + Clone>(
    params: &waverider_model::VehicleParams,
    a: &FlightArgs,
    scenario: &Scenario,
    law: L,
    settings: &VerifyFlightSettings,
) -> anyhow::Result<String> {
    let plant = plant_and_out_dir(params, a, scenario)?;
    let mut progress = ProgressReporter::new(a.json, "verifying");
    let (result, samples) = waverider_analysis::verify::flight_rate::verify_flight_rate(
        &plant,
        law,
        scenario,
        &a.flight.case,
        settings,
        |p| progress.update(p),
    )?;
    progress.finish();
    let mut files = Vec::new();
    if let Some(dir) = &a.out {
        let mut written = Vec::new();
        waverider_report::outputs::rate_verification_files(&result, &samples, dir, &mut written)?;
        files.extend(crate::cli::file_names(&written));
    }
    let text = if a.json {
        to_json(&VerifyJson {
            result: &result,
            files,
        })?
    } else {
        let mut kv = KeyValues::default();
        kv.row("outcome", serde_plain(&result.outcome), "")
            .row("law", &result.law, "")
            .row("function", &result.function, "")
            .row("scenario", &result.scenario, "")
            .row("plant", &result.plant, "")
            .row("instants", result.instants, "")
            .row(
                "time increasing",
                format!("{:.2} %", 100.0 * result.fraction_of_time_increasing),
                "",
            )
            .row("intervals of increase", result.increase_intervals.len(), "")
            .row("largest rise", format!("{:.4e}", result.largest_rise), "")
            .row(
                "exact rate vs change of W (largest gap / largest |Wdot|)",
                format!(
                    "{:.2e} over {} steps",
                    result.max_ad_fd_rel_error, result.ad_fd_intervals_checked
                ),
                "",
            )
            .row(
                "steps where W is redefined (reference, fuel refresh)",
                result.redefinitions,
                "",
            );
        let mut out = kv.render("Lyapunov decrease along the flight (the law's own W)");
        if !result.increase_intervals.is_empty() {
            out.push_str("\nintervals of increase (largest rise first)\n");
            let mut t = Table::new(&[
                "start_s",
                "end_s",
                "W_start",
                "rise",
                "peak_rate",
                "saturated",
            ]);
            let mut by_rise = result.increase_intervals.clone();
            by_rise.sort_by(|x, y| y.rise.total_cmp(&x.rise));
            for i in by_rise.iter().take(TABLE_INTERVALS) {
                t.push(vec![
                    format!("{:.2}", i.start_s),
                    format!("{:.2}", i.end_s),
                    format!("{:.4e}", i.w_start),
                    format!("{:.3e}", i.rise),
                    format!("{:.3e}", i.peak_rate),
                    format!("{:.0} %", 100.0 * i.saturated_fraction),
                ]);
            }
            out.push_str(&t.render());
        }
        for f in &files {
            out.push_str(&format!("wrote {f}\n"));
        }
        out
    };
    Ok(text)
}
