//! `waverider montecarlo`: robustness campaigns.

use super::law::{load_law, FlownLaw, LawArg};
use super::table::{num, KeyValues, Table};
use super::{load_vehicle, to_json, Cli};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use waverider_analysis::montecarlo::{
    merge_campaigns, parse_shard, Campaign, CampaignOutcome, CampaignOutput, CampaignProblem,
    CampaignRequest,
};
use waverider_analysis::scenario::Scenario;
use waverider_analysis::AnalysisError;
use waverider_design::{LawKind, LeverMode};
use waverider_report::outputs::CampaignDocument;

/// Fly a scenario many times with random model-error factors of the controller's model
/// (lift, drag, moment, thrust; defaults spanning the paper's ranges) and perturbed initial
/// conditions, in parallel, identical for a given seed whatever the thread count.
///
/// runs.csv is appended as runs finish, so an interrupted campaign keeps every finished run;
/// --resume DIR continues it. --shard I/N runs the I-th of N disjoint slices (indices
/// i with i mod N = I − 1), and --merge DIR... merges shard outputs into the same result as
/// one run. The summary: success rate with its 95 % Wilson interval, percentiles of the peaks
/// and final errors, the worst runs with a `simulate` command line that replays each
/// exactly (replay-<index>.toml in the output directory).
#[derive(Debug, Args)]
pub struct MonteCarloArgs {
    /// Embedded scenario name or scenario file.
    #[arg(long, value_name = "NAME|FILE", required_unless_present_any = ["print_default", "merge"])]
    pub scenario: Option<String>,
    /// Number of runs of the whole campaign.
    #[arg(long, value_name = "N", allow_hyphen_values = true, required_unless_present_any = ["print_default", "merge"])]
    pub runs: Option<i64>,
    /// Campaign seed.
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub seed: u64,
    /// Worker threads [default: all cores]. The results do not depend on it.
    #[arg(long, value_name = "T")]
    pub threads: Option<usize>,
    /// Gains file (TOML; its `law` key picks the law unless --law is given).
    #[arg(long, value_name = "FILE")]
    pub gains: Option<PathBuf>,
    /// The law every run flies [default: the gains file's `law`, else paper].
    #[arg(long, value_enum)]
    pub law: Option<LawArg>,
    /// Campaign file (TOML; `--print-default` shows its format).
    #[arg(long, value_name = "FILE")]
    pub campaign: Option<PathBuf>,
    /// Directory for runs.csv, montecarlo.json, summary.json and the replay files. One that
    /// holds a campaign is refused (continue it with --resume, or replace it with --force).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Start the campaign in --out anew even where one is (its runs, summary, replay files
    /// and figures are removed).
    #[arg(long, requires = "out")]
    pub force: bool,
    /// Run only the I-th of N disjoint slices of the campaign (1 ≤ I ≤ N).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Continue the campaign in DIR (same settings), skipping the runs it has.
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    pub resume: Option<PathBuf>,
    /// Merge the outputs of shards (directories) into --out.
    #[arg(long, value_name = "DIR", num_args = 1.., conflicts_with_all = ["resume", "shard"])]
    pub merge: Vec<PathBuf>,
    /// Print the default campaign file and exit.
    #[arg(long)]
    pub print_default: bool,
    /// Print the summary as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(cli: &Cli, a: &MonteCarloArgs) -> anyhow::Result<String> {
    if a.print_default {
        return Ok(Campaign::default_toml());
    }
    let params = load_vehicle(cli)?;
    if !a.merge.is_empty() {
        return merge(&params, a);
    }
    let scenario_name = a.scenario.clone().expect("clap requires it");
    let runs = a.runs.expect("clap requires it");
    let runs = waverider_analysis::montecarlo::check_runs(runs)?;
    let scenario = Scenario::load(&scenario_name, &params)?;
    let campaign = match &a.campaign {
        Some(p) => Campaign::from_file(p)?,
        None => Campaign::default(),
    };
    let law = load_law(&a.gains, a.law.map(LawKind::from), LeverMode::Reference)?;
    let shard = a.shard.as_deref().map(parse_shard).transpose()?;
    let output = match (&a.resume, &a.out) {
        (Some(d), _) => CampaignOutput::Resume(d),
        (None, Some(d)) if a.force => CampaignOutput::Replace(d),
        (None, Some(d)) => CampaignOutput::Create(d),
        (None, None) => CampaignOutput::Summary,
    };
    let bar = (!a.json || std::io::stderr().is_terminal()).then(|| {
        let b = ProgressBar::new(0);
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} campaign [{bar:40}] {pos}/{len} runs ({eta} left)",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        b
    });
    let progress = |done: usize, total: usize| {
        if let Some(b) = &bar {
            b.set_length(total as u64);
            b.set_position(done as u64);
        }
    };
    // The request for the law chosen (one campaign loop per law, monomorphised).
    macro_rules! request {
        ($law:expr) => {
            CampaignRequest {
                params: &params,
                scenario_name,
                scenario,
                runs,
                seed: a.seed,
                campaign,
                law: $law,
                gains_source: a.gains.as_ref().map(|p| p.display().to_string()),
                law_flag: a.law.map(LawKind::from),
                shard,
                threads: a.threads,
                output,
            }
            .run(&progress)?
        };
    }
    let outcome = match law {
        FlownLaw::Paper(p) => request!(p),
        FlownLaw::Integral(i) => request!(i),
        FlownLaw::Lqr(l) => request!(l),
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    finish(&outcome, a.json)
}

/// The figures of a campaign directory, and what to print.
fn finish(outcome: &CampaignOutcome, json: bool) -> anyhow::Result<String> {
    let mut written = Vec::new();
    waverider_report::outputs::campaign_files(outcome, &mut written)?;
    let files: Vec<String> = crate::cli::file_names(&written).collect();
    let CampaignOutcome {
        meta,
        shard,
        summary,
        replay,
        ..
    } = outcome;
    let shard = *shard;
    if json {
        return to_json(&CampaignDocument::of(outcome, files));
    }
    let mut kv = KeyValues::default();
    let (lo, hi) = summary.success_interval_95;
    kv.row("scenario", &meta.scenario, "")
        .row("runs", summary.runs, &format!("seed {}", meta.seed))
        .row(
            "success rate",
            format!(
                "{:.1} % ({} runs)",
                100.0 * summary.success_rate,
                summary.successes
            ),
            &format!(
                "95 % Wilson interval {:.1} … {:.1} %",
                100.0 * lo,
                100.0 * hi
            ),
        );
    if let Some((i, n)) = shard {
        kv.row("shard", format!("{i}/{n}"), "");
    }
    let mut out = kv.render("Monte Carlo campaign");
    let mut t = Table::new(&["quantity", "p5", "median", "p95", "max"]);
    for (name, unit, s) in summary.spreads() {
        t.push(vec![
            if unit.is_empty() {
                name.to_string()
            } else {
                format!("{name} [{unit}]")
            },
            num(s.p5),
            num(s.p50),
            num(s.p95),
            num(s.max),
        ]);
    }
    out.push_str(&t.render());
    out.push_str("\nworst runs\n");
    let mut t = Table::new(&[
        "index",
        "success",
        "final_h_err_m",
        "max_q",
        "lift",
        "drag",
        "moment",
        "thrust",
    ]);
    for r in &summary.worst {
        t.push(vec![
            r.index.to_string(),
            r.success.to_string(),
            format!("{:.1}", r.final_altitude_error_m),
            format!("{:.2}", r.max_abs_q_deg_s),
            format!("{:.3}", r.lift),
            format!("{:.3}", r.drag),
            format!("{:.3}", r.moment),
            format!("{:.3}", r.thrust),
        ]);
    }
    out.push_str(&t.render());
    for c in replay {
        out.push_str(&format!("replay: {c}\n"));
    }
    for f in &files {
        out.push_str(&format!("wrote {f}\n"));
    }
    Ok(out)
}

fn merge(params: &waverider_model::VehicleParams, a: &MonteCarloArgs) -> anyhow::Result<String> {
    let Some(out) = &a.out else {
        return Err(AnalysisError::refused(
            "--out",
            "--merge writes the merged campaign to --out DIR",
        )
        .into());
    };
    let dir = merge_campaigns(&a.merge, out, a.force)?;
    let meta = dir.meta().clone();
    let scenario = Scenario::load(&meta.scenario, params)?;
    if dir.done_count() < meta.runs {
        eprintln!(
            "note: the shards hold {} of the campaign's {} runs",
            dir.done_count(),
            meta.runs
        );
    }
    // The campaign the shards flew, for the replay files of its worst runs.
    let plant = waverider_model::TruthVehicle::new(params, scenario.start.mass_kg)?;
    let law = load_law(
        &meta.gains.as_ref().map(PathBuf::from),
        meta.law,
        LeverMode::Reference,
    )?;
    macro_rules! write_results {
        ($law:expr) => {
            dir.write_results(&CampaignProblem {
                params,
                plant: &plant,
                law: $law,
                scenario: &scenario,
                campaign: &meta.campaign,
                seed: meta.seed,
            })?
        };
    }
    let written = match &law {
        FlownLaw::Paper(p) => write_results!(p),
        FlownLaw::Integral(i) => write_results!(i),
        FlownLaw::Lqr(l) => write_results!(l),
    };
    let outcome = CampaignOutcome {
        meta: meta.clone(),
        shard: None,
        traces: Vec::new(),
        summary: written.statistics.summary,
        histograms: written.statistics.histograms,
        replay: written.replay,
        files: written.files,
        dir: Some(dir.path().to_path_buf()),
    };
    finish(&outcome, a.json)
}
