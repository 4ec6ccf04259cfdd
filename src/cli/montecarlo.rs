//! `waverider montecarlo`: robustness campaigns.

use super::simulate::load_gains;
use super::table::{num, KeyValues, Table};
use super::{load_vehicle, to_json, Cli};
use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use waverider_analysis::montecarlo::{
    read_runs_csv, run_campaign, run_setup, runs_csv_header, runs_csv_line, shard_indices,
    summarise, write_runs_csv, Campaign, CampaignSummary, RunResult,
};
use waverider_analysis::output::{write_atomic, write_json};
use waverider_analysis::scenario::Scenario;
use waverider_analysis::AnalysisError;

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
    /// Gains file (TOML).
    #[arg(long, value_name = "FILE")]
    pub gains: Option<PathBuf>,
    /// Campaign file (TOML; `--print-default` shows its format).
    #[arg(long, value_name = "FILE")]
    pub campaign: Option<PathBuf>,
    /// Directory for runs.csv, montecarlo.json, summary.json and the replay files.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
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

/// Runs of one invocation that keep a trajectory for the percentile bands, at most.
const TRACED_RUNS: usize = 5000;
/// Intervals of a run's trace (101 instants).
const BAND_POINTS: usize = 100;

/// What identifies a campaign (checked on resume and merge).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Meta {
    scenario: String,
    runs: usize,
    seed: u64,
    campaign: Campaign,
    gains: Option<String>,
}

#[derive(Debug, Serialize)]
struct MonteCarloJson<'a> {
    scenario: &'a str,
    runs: usize,
    seed: u64,
    shard: Option<(usize, usize)>,
    summary: &'a CampaignSummary,
    replay: Vec<String>,
    files: Vec<String>,
}

fn bad(name: &str, value: f64, reason: String) -> anyhow::Error {
    AnalysisError::InvalidInput {
        name: name.into(),
        value,
        reason,
    }
    .into()
}

fn parse_shard(s: &str) -> anyhow::Result<(usize, usize)> {
    let parts: Vec<&str> = s.split('/').collect();
    let parsed = match parts.as_slice() {
        [i, n] => i.parse::<usize>().ok().zip(n.parse::<usize>().ok()),
        _ => None,
    };
    match parsed {
        Some((i, n)) if n >= 1 && (1..=n).contains(&i) => Ok((i, n)),
        _ => Err(anyhow::anyhow!(AnalysisError::InvalidInput {
            name: format!("shard \"{s}\""),
            value: f64::NAN,
            reason: "must be I/N with 1 ≤ I ≤ N".into(),
        })),
    }
}

fn read_meta(dir: &Path) -> anyhow::Result<Meta> {
    let p = dir.join("montecarlo.json");
    let text = std::fs::read_to_string(&p).with_context(|| {
        format!(
            "{} is not a campaign directory (no montecarlo.json)",
            dir.display()
        )
    })?;
    serde_json::from_str(&text).with_context(|| format!("cannot parse {}", p.display()))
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
    if runs <= 0 {
        return Err(bad("runs", runs as f64, "must be at least 1".into()));
    }
    let runs = runs as usize;
    let scenario = Scenario::load(&scenario_name, &params)?;
    let campaign = match &a.campaign {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| AnalysisError::Io {
                path: p.display().to_string(),
                source: e,
            })?;
            Campaign::from_toml_str(&text, &p.display().to_string())?
        }
        None => Campaign::default(),
    };
    let gains = load_gains(&a.gains)?;
    let shard = a.shard.as_deref().map(parse_shard).transpose()?;
    if a.threads == Some(0) {
        return Err(bad("threads", 0.0, "must be at least 1".into()));
    }
    let meta = Meta {
        scenario: scenario_name.clone(),
        runs,
        seed: a.seed,
        campaign,
        gains: a.gains.as_ref().map(|p| p.display().to_string()),
    };
    let dir = a.resume.clone().or_else(|| a.out.clone());
    let mut done: Vec<RunResult> = Vec::new();
    if let Some(d) = &a.resume {
        let old = read_meta(d)?;
        if old != meta {
            return Err(bad(
                &format!("--resume {}", d.display()),
                f64::NAN,
                format!("the campaign there differs (it has scenario {}, {} runs, seed {}): resume with the same settings", old.scenario, old.runs, old.seed),
            ));
        }
        done = read_runs_csv(&d.join("runs.csv"))?;
    }
    if let Some(d) = &dir {
        std::fs::create_dir_all(d)
            .with_context(|| format!("cannot create the output directory {}", d.display()))?;
        write_json(&meta, &d.join("montecarlo.json"))?;
    }
    let all = match shard {
        Some((i, n)) => shard_indices(runs, i, n),
        None => (0..runs).collect(),
    };
    let have: std::collections::BTreeSet<usize> = done.iter().map(|r| r.index).collect();
    let todo: Vec<usize> = all.iter().copied().filter(|i| !have.contains(i)).collect();
    // runs.csv, appended line by line as runs finish.
    let sink: Option<Mutex<std::fs::File>> = match &dir {
        Some(d) => {
            let path = d.join("runs.csv");
            // A resumed file may end in a line cut off by the interruption: rewrite what was
            // read whole first.
            let mut text = runs_csv_header();
            for r in &done {
                text.push_str(&runs_csv_line(r)?);
            }
            write_atomic(&path, text.as_bytes())?;
            let f = std::fs::OpenOptions::new()
                .append(true)
                .open(&path)
                .with_context(|| format!("cannot append to {}", path.display()))?;
            Some(Mutex::new(f))
        }
        None => None,
    };
    let bar = (!a.json || std::io::stderr().is_terminal()).then(|| {
        let b = ProgressBar::new(todo.len() as u64);
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} campaign [{bar:40}] {pos}/{len} runs ({eta} left)",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        b
    });
    let write_error: Mutex<Option<String>> = Mutex::new(None);
    let on_run = |r: &RunResult| {
        if let Some(f) = &sink {
            let line = runs_csv_line(r).unwrap_or_default();
            let mut f = f.lock().expect("not poisoned");
            if let Err(e) = f.write_all(line.as_bytes()).and_then(|_| f.flush()) {
                *write_error.lock().expect("not poisoned") = Some(e.to_string());
            }
        }
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    // Traces for the percentile bands, for at most TRACED_RUNS runs of this invocation.
    let trace_points = if dir.is_some() && todo.len() <= TRACED_RUNS {
        BAND_POINTS
    } else {
        0
    };
    let flown = run_campaign(
        &params,
        &scenario,
        &campaign,
        &gains,
        a.seed,
        &todo,
        a.threads,
        trace_points,
        &on_run,
    )?;
    let (new, traces): (Vec<RunResult>, Vec<_>) = flown.into_iter().unzip();
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let Some(e) = write_error.lock().expect("not poisoned").take() {
        anyhow::bail!("cannot append to runs.csv: {e}");
    }
    let mut results: Vec<RunResult> = done.into_iter().chain(new).collect();
    results.sort_by_key(|r| r.index);
    finish(
        &params,
        &scenario,
        &meta,
        shard,
        &results,
        &traces,
        dir.as_deref(),
        a.json,
    )
}

/// The summary, the replay files and the output of a campaign's runs.
#[allow(clippy::too_many_arguments)]
fn finish(
    params: &waverider_model::VehicleParams,
    scenario: &Scenario,
    meta: &Meta,
    shard: Option<(usize, usize)>,
    results: &[RunResult],
    traces: &[waverider_analysis::montecarlo::Trace],
    dir: Option<&Path>,
    json: bool,
) -> anyhow::Result<String> {
    let summary = summarise(results);
    let mut files = Vec::new();
    let mut replay = Vec::new();
    if let Some(d) = dir {
        let runs_csv = d.join("runs.csv");
        // The runs in index order, whole.
        write_runs_csv(results, &runs_csv)?;
        files.push(runs_csv.display().to_string());
        for r in &summary.worst {
            let (mut sc, case, _, _) =
                run_setup(params, scenario, &meta.campaign, meta.seed, r.index)?;
            let name = format!("run-{}", r.index);
            sc.cases = BTreeMap::from([(name.clone(), case)]);
            let path = d.join(format!("replay-{}.toml", r.index));
            let text = format!(
                "# Replays run {} of the campaign (seed {}) exactly:\n#   waverider simulate --scenario {} --case {name}{}\n{}",
                r.index,
                meta.seed,
                path.display(),
                meta.gains.as_ref().map_or(String::new(), |g| format!(" --gains {g}")),
                toml::to_string(&sc)?
            );
            write_atomic(&path, text.as_bytes())?;
            replay.push(format!(
                "waverider simulate --scenario {} --case {name}{}",
                path.display(),
                meta.gains
                    .as_ref()
                    .map_or(String::new(), |g| format!(" --gains {g}"))
            ));
            files.push(path.display().to_string());
        }
        let s = d.join("summary.json");
        write_json(&summary, &s)?;
        files.push(s.display().to_string());
        let figs = waverider_report::figures::campaign::write_campaign_figures(
            results,
            traces,
            &meta.scenario,
            d,
        )?;
        files.extend(
            waverider_report::figures::paths(&figs)
                .iter()
                .map(|p| p.display().to_string()),
        );
    }
    if json {
        return to_json(&MonteCarloJson {
            scenario: &meta.scenario,
            runs: results.len(),
            seed: meta.seed,
            shard,
            summary: &summary,
            replay,
            files,
        });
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
    for c in &replay {
        out.push_str(&format!("replay: {c}\n"));
    }
    for f in &files {
        out.push_str(&format!("wrote {f}\n"));
    }
    Ok(out)
}

fn merge(params: &waverider_model::VehicleParams, a: &MonteCarloArgs) -> anyhow::Result<String> {
    let Some(out) = &a.out else {
        return Err(bad(
            "--out",
            f64::NAN,
            "--merge writes the merged campaign to --out DIR".into(),
        ));
    };
    let meta = read_meta(&a.merge[0])?;
    let mut by_index: BTreeMap<usize, RunResult> = BTreeMap::new();
    for d in &a.merge {
        let m = read_meta(d)?;
        if m != meta {
            return Err(bad(
                &format!("--merge {}", d.display()),
                f64::NAN,
                format!(
                    "another campaign (scenario {}, {} runs, seed {}) than {}",
                    m.scenario,
                    m.runs,
                    m.seed,
                    a.merge[0].display()
                ),
            ));
        }
        for r in read_runs_csv(&d.join("runs.csv"))? {
            by_index.insert(r.index, r);
        }
    }
    let scenario = Scenario::load(&meta.scenario, params)?;
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create the output directory {}", out.display()))?;
    write_json(&meta, &out.join("montecarlo.json"))?;
    let results: Vec<RunResult> = by_index.into_values().collect();
    if results.len() < meta.runs {
        eprintln!(
            "note: the shards hold {} of the campaign's {} runs",
            results.len(),
            meta.runs
        );
    }
    finish(
        params,
        &scenario,
        &meta,
        None,
        &results,
        &[],
        Some(out),
        a.json,
    )
}
