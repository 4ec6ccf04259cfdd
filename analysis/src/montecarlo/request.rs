//! A campaign as a user asks for it (`waverider montecarlo`, Python's `montecarlo`): the
//! scenario, the runs, the seed, the law, a shard, and where the runs go (nowhere, a new
//! campaign directory, or one to resume). One function flies it; the CLI and the Python
//! package only parse, report progress and render.

use super::{
    run_campaign, shard_indices, summarise, Campaign, CampaignDir, CampaignMeta, CampaignProblem,
    CampaignSummary, RunResult, Trace,
};
use crate::error::AnalysisError;
use crate::flight::LawChoice;
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use waverider_design::LawKind;
use waverider_model::{TruthVehicle, VehicleParams};

/// Runs of one invocation up to which each run's trace is kept for the percentile bands.
pub const TRACED_RUNS: usize = 5000;

/// Points of each trace (and of the bands).
pub const BAND_POINTS: usize = 100;

/// Where a campaign's runs go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CampaignOutput<'a> {
    /// Nowhere: only the summary is returned.
    Summary,
    /// A campaign directory, created if missing; a campaign it held is started anew (its
    /// `runs.csv` replaced: `Resume` continues one).
    Create(&'a Path),
    /// An existing campaign directory: the runs it lacks are flown and appended.
    Resume(&'a Path),
}

/// A campaign request.
#[derive(Debug, Clone)]
pub struct CampaignRequest<'a> {
    /// The vehicle (truth plant and controller's model).
    pub params: &'a VehicleParams,
    /// The scenario as the user named it (embedded name or file), for the directory's meta.
    pub scenario_name: String,
    /// That scenario, loaded ([`Scenario::load`]).
    pub scenario: Scenario,
    /// Runs of the whole campaign ([`super::check_runs`]).
    pub runs: usize,
    /// The campaign seed.
    pub seed: u64,
    /// The draws and the success criteria.
    pub campaign: Campaign,
    /// The law that flies, with its gains.
    pub law: LawChoice,
    /// The gains file's name for the replay commands (`None`: the default gains).
    pub gains_source: Option<String>,
    /// The law as typed (`--law`), for the replay commands.
    pub law_flag: Option<LawKind>,
    /// Only shard I of N (1-based).
    pub shard: Option<(usize, usize)>,
    /// Worker threads (`None`: all cores; the results do not depend on it).
    pub threads: Option<usize>,
    /// Where the runs go.
    pub output: CampaignOutput<'a>,
}

/// A flown campaign.
#[derive(Debug, Clone)]
pub struct CampaignOutcome {
    /// What the directory records (or would).
    pub meta: CampaignMeta,
    /// The shard flown.
    pub shard: Option<(usize, usize)>,
    /// Every run of this invocation and those the directory already held, in index order.
    pub results: Vec<RunResult>,
    /// The traces of this invocation's runs (empty unless a directory is written and the
    /// runs are at most [`TRACED_RUNS`]).
    pub traces: Vec<Trace>,
    /// The summary over `results`.
    pub summary: CampaignSummary,
    /// `waverider simulate` commands that replay the worst runs (with a directory).
    pub replay: Vec<String>,
    /// The files written: runs.csv, the replay scenarios, summary.json (with a directory).
    pub files: Vec<PathBuf>,
    /// The campaign directory, if any.
    pub dir: Option<PathBuf>,
}

impl CampaignRequest<'_> {
    /// Flies the runs this invocation owes (all, a shard, or what a resumed directory lacks)
    /// in parallel; `progress(done, total)` is called from the workers as runs finish. With
    /// a directory, each run is appended to `runs.csv` as it finishes (an interrupted
    /// campaign keeps them and resumes from them), and the results are written at the end.
    pub fn run(
        &self,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<CampaignOutcome, AnalysisError> {
        let scenario = &self.scenario;
        self.campaign.validate()?;
        if self.threads == Some(0) {
            return Err(AnalysisError::invalid_input(
                "threads",
                0.0,
                "must be at least 1",
            ));
        }
        let meta = CampaignMeta {
            scenario: self.scenario_name.clone(),
            runs: self.runs,
            seed: self.seed,
            campaign: self.campaign,
            gains: self.gains_source.clone(),
            law: self.law_flag,
        };
        let mut dir = match self.output {
            CampaignOutput::Resume(d) => Some(CampaignDir::resume(d, meta.clone())?),
            CampaignOutput::Create(d) => Some(CampaignDir::create(d, meta.clone())?),
            CampaignOutput::Summary => None,
        };
        let all = match self.shard {
            Some((i, n)) => shard_indices(self.runs, i, n),
            None => (0..self.runs).collect(),
        };
        let todo: Vec<usize> = match &dir {
            Some(d) => d.todo(&all),
            None => all,
        };
        // runs.csv, appended line by line as runs finish.
        let sink = dir.as_ref().map(CampaignDir::runs_sink).transpose()?;
        let done = AtomicUsize::new(0);
        let total = todo.len();
        progress(0, total);
        let on_run = |r: &RunResult| {
            if let Some(f) = &sink {
                f.append(r);
            }
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
        };
        let trace_points = if dir.is_some() && todo.len() <= TRACED_RUNS {
            BAND_POINTS
        } else {
            0
        };
        let plant = TruthVehicle::new(self.params, scenario.start.mass_kg)?;
        let problem = CampaignProblem {
            params: self.params,
            plant: &plant,
            law: &self.law,
            scenario,
            campaign: &meta.campaign,
            seed: self.seed,
        };
        let flown = run_campaign(&problem, &todo, self.threads, trace_points, &on_run);
        // The lines of the runs that finished are kept even when others failed.
        if let Some(s) = sink {
            s.finish()?;
        }
        let (new, traces): (Vec<RunResult>, Vec<Trace>) = flown?.into_iter().unzip();
        let held = dir.as_mut().map(CampaignDir::take_done).unwrap_or_default();
        let mut results: Vec<RunResult> = held.into_iter().chain(new).collect();
        results.sort_by_key(|r| r.index);
        let (summary, replay, files) = match &dir {
            Some(d) => {
                crate::interrupt::check()?;
                let written = d.write_results(&problem, &results)?;
                (written.summary, written.replay, written.files)
            }
            None => (summarise(&results), Vec::new(), Vec::new()),
        };
        Ok(CampaignOutcome {
            meta,
            shard: self.shard,
            results,
            traces,
            summary,
            replay,
            files,
            dir: dir.map(|d| d.path().to_path_buf()),
        })
    }
}
