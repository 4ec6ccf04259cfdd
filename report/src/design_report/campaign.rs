//! The campaign section: a robustness campaign of the unhealthy launch, its summary, the
//! worst runs with their seeds, and the campaign figures; the same runs with the integral
//! law beside it.

use super::{subdir, ReportSettings};
use crate::document::{Cell, DataTable, Document};
use crate::error::ReportError;
use crate::figures::campaign::write_campaign_figures;
use crate::figures::paths;
use std::path::{Path, PathBuf};
use waverider_analysis::flight::{IntegralLawDesign, PaperLaw};
use waverider_analysis::montecarlo::{
    campaign_statistics, run_campaign, summarise, write_runs_csv, Campaign, CampaignProblem,
    CampaignSummary, HISTOGRAM_BINS,
};
use waverider_analysis::output::write_json;
use waverider_analysis::scenario::Scenario;
use waverider_analysis::AnalysisError;
use waverider_design::{Gains, IntegralGains, LeverMode};
use waverider_model::VehicleParams;

/// Runs the robustness campaign of the unhealthy launch, writes `campaign/runs.csv`,
/// `summary.json` and the campaign figures, and adds the section to `doc`.
pub(crate) fn section(
    doc: &mut Document,
    params: &VehicleParams,
    gains: &Gains,
    settings: &ReportSettings,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<CampaignSummary, ReportError> {
    let scenario = Scenario::load("unhealthy-launch", params)?;
    let campaign = Campaign::default();
    let indices: Vec<usize> = (0..settings.campaign_runs).collect();
    let plant = waverider_model::TruthVehicle::new(params, scenario.start.mass_kg)
        .map_err(AnalysisError::from)?;
    let problem = CampaignProblem {
        params,
        plant: &plant,
        law: &PaperLaw::new(*gains),
        scenario: &scenario,
        campaign: &campaign,
        seed: settings.campaign_seed,
    };
    let flown = run_campaign(
        &problem,
        &indices,
        settings.threads,
        CAMPAIGN_BAND_POINTS,
        &|_| {},
    )?;
    let (runs, traces): (Vec<_>, Vec<_>) = flown.into_iter().unzip();
    let statistics = campaign_statistics(runs.as_slice(), HISTOGRAM_BINS)?;
    let summary = statistics.summary.clone();
    let dir = subdir(out, "campaign")?;
    let csv = dir.join("runs.csv");
    write_runs_csv(&runs, &csv)?;
    let json = dir.join("summary.json");
    write_json(&summary, &json)?;
    files.extend([csv.clone(), json.clone()]);
    let f = &campaign.factors;
    doc.heading(2, "campaign", "Robustness campaign");
    doc.paragraph(format!(
        "{} unhealthy launches (60 s, truth model), seed {}: the controller's model scaled by uniform factors — lift {}–{}, drag {}–{}, moment {}–{}, thrust {}–{} — and the start perturbed (the default campaign of `waverider montecarlo --print-default`). A run succeeds when it completes, keeps α within its limits after the first second and ends within the tracking tolerances. `waverider montecarlo --scenario unhealthy-launch --runs {} --seed {} --out DIR` gives the same runs and writes a replay file for each of the worst.",
        settings.campaign_runs,
        settings.campaign_seed,
        f.lift.min, f.lift.max, f.drag.min, f.drag.max, f.moment.min, f.moment.max, f.thrust.min, f.thrust.max,
        settings.campaign_runs,
        settings.campaign_seed,
    ));
    let mut t = DataTable::new(
        "Campaign summary (percentiles over the runs)",
        &["quantity", "p5", "median", "p95", "max"],
    );
    doc.paragraph(format!(
        "Success: {} of {} runs = {:.1} % (95 % Wilson interval {:.1}–{:.1} %).",
        summary.successes,
        summary.runs,
        100.0 * summary.success_rate,
        100.0 * summary.success_interval_95.0,
        100.0 * summary.success_interval_95.1
    ));
    for (name, unit, s) in summary.spreads() {
        t.push(vec![
            Cell::text(quantity(name, unit)),
            Cell::num(s.p5, 3),
            Cell::num(s.p50, 3),
            Cell::num(s.p95, 3),
            Cell::num(s.max, 3),
        ]);
    }
    doc.table(t);
    let mut t = DataTable::new(
        "The worst runs (failures first, then the largest final altitude error) with their seeds",
        &[
            "run",
            "seed",
            "lift",
            "drag",
            "moment",
            "thrust",
            "success",
            "max |q| after (deg/s)",
            "α min after (deg)",
            "α max after (deg)",
            "alt err (m)",
        ],
    );
    for r in &summary.worst {
        t.push(vec![
            Cell::num(r.index as f64, 0),
            Cell::text(format!("{}", r.seed)),
            Cell::num(r.lift, 3),
            Cell::num(r.drag, 3),
            Cell::num(r.moment, 3),
            Cell::num(r.thrust, 3),
            Cell::text(if r.success { "yes" } else { "no" }),
            Cell::num(r.max_abs_q_after_window_deg_s, 2),
            Cell::num(r.min_alpha_after_window_deg, 2),
            Cell::num(r.max_alpha_after_window_deg, 2),
            Cell::num(r.final_altitude_error_m, 1),
        ]);
    }
    doc.table(t);
    let written = write_campaign_figures(
        &statistics.histograms,
        runs.len(),
        &traces,
        &scenario.name,
        &dir,
    )?;
    for w in &written {
        let caption = match w.stem().as_str() {
            "montecarlo_bands" => "Percentile bands (5–95 %, median) of altitude, Mach and AoA over time across the runs.",
            "montecarlo_histogram_q" => "Histogram of the largest pitch rate |q| of each run.",
            "montecarlo_histogram_altitude" => "Histogram of the final altitude error |h − h₀| of each run.",
            _ => "Campaign figure.",
        };
        doc.figure(out, w, caption);
    }
    files.extend(paths(&written));
    doc.files(out, &[csv, json]);

    // The same runs (same seed, same draws) with the integral law (docs/integral-law.md).
    let integral_law = IntegralLawDesign {
        gains: *gains,
        integral: IntegralGains::default(),
        lever_mode: LeverMode::Reference,
    };
    let integral_problem = CampaignProblem {
        params,
        plant: &plant,
        law: &integral_law,
        scenario: &scenario,
        campaign: &campaign,
        seed: settings.campaign_seed,
    };
    let flown = run_campaign(&integral_problem, &indices, settings.threads, 0, &|_| {})?;
    let integral_runs: Vec<_> = flown.into_iter().map(|(r, _)| r).collect();
    let integral = summarise(&integral_runs);
    let csv = dir.join("runs_integral_law.csv");
    write_runs_csv(&integral_runs, &csv)?;
    let json = dir.join("summary_integral_law.json");
    write_json(&integral, &json)?;
    files.extend([csv.clone(), json.clone()]);
    doc.paragraph(format!(
        "The same {} runs (same seed, same draws) with the integral law: {} successes = {:.1} % (95 % Wilson interval {:.1}–{:.1} %), against {:.1} % for the paper's law. `waverider montecarlo … --law integral` gives the same runs.",
        integral.runs,
        integral.successes,
        100.0 * integral.success_rate,
        100.0 * integral.success_interval_95.0,
        100.0 * integral.success_interval_95.1,
        100.0 * summary.success_rate,
    ));
    let mut t = DataTable::new(
        "The campaign under both laws (median and largest over the runs)",
        &[
            "quantity",
            "paper median",
            "paper max",
            "integral median",
            "integral max",
        ],
    );
    for ((name, unit, p), (_, _, i)) in summary.spreads().into_iter().zip(integral.spreads()) {
        t.push(vec![
            Cell::text(quantity(name, unit)),
            Cell::num(p.p50, 3),
            Cell::num(p.max, 3),
            Cell::num(i.p50, 3),
            Cell::num(i.max, 3),
        ]);
    }
    doc.table(t);
    doc.files(out, &[csv, json]);
    Ok(summary)
}

/// A summary quantity with its unit: `name (unit)`, or the name alone.
fn quantity(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} ({unit})")
    }
}

/// Points of each campaign trace (for the percentile bands).
const CAMPAIGN_BAND_POINTS: usize = 100;
