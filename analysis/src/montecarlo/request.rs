//! A campaign as a user asks for it (`waverider montecarlo`, Python's `montecarlo`): the
//! scenario, the runs, the seed, the law, a shard, and where the runs go (nowhere, a new
//! campaign directory, or one to resume). One function flies it; the CLI and the Python
//! package only parse, report progress and render.

use super::runs_file::RunsSpool;
use super::statistics::{campaign_statistics, CampaignHistograms, HISTOGRAM_BINS};
use super::{
    fly_in_order, in_shard, Campaign, CampaignDir, CampaignMeta, CampaignProblem, CampaignSummary,
    RunsSink, Trace,
};
use crate::error::AnalysisError;
use crate::flight::{LawChoice, LawDesign};
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};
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
    /// A new campaign directory, created if missing; one that holds a campaign is refused
    /// (`Resume` continues it, `Replace` starts it anew).
    Create(&'a Path),
    /// A campaign directory started anew: a campaign it held is replaced.
    Replace(&'a Path),
    /// An existing campaign directory: the runs it lacks are flown and appended.
    Resume(&'a Path),
}

/// A campaign request, for any law ([`LawDesign`]; the built-in laws' [`LawChoice`] by
/// default).
#[derive(Debug, Clone)]
pub struct CampaignRequest<'a, L: LawDesign = LawChoice> {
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
    pub law: L,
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
    /// The traces of this invocation's runs (empty unless a directory is written and the
    /// runs are at most [`TRACED_RUNS`]).
    pub traces: Vec<Trace>,
    /// The summary over every run of this invocation and those the directory already held
    /// (`summary.runs` of them).
    pub summary: CampaignSummary,
    /// The histograms of the campaign's figures, over the same runs.
    pub histograms: CampaignHistograms,
    /// `waverider simulate` commands that replay the worst runs (with a directory).
    pub replay: Vec<String>,
    /// The files written: runs.csv, the replay scenarios, summary.json (with a directory).
    pub files: Vec<PathBuf>,
    /// The campaign directory, if any.
    pub dir: Option<PathBuf>,
}

impl<L: LawDesign> CampaignRequest<'_, L> {
    /// Flies the runs this invocation owes (all, a shard, or what a resumed directory lacks)
    /// in parallel; `progress(done, total)` is called as runs finish. Each run is appended to
    /// `runs.csv` as it is delivered (in index order; an interrupted campaign keeps them and
    /// resumes from them), or to a temporary file without a directory, and the statistics
    /// are computed from that file: the memory does not grow with the number of runs (one
    /// bit per run for a resumed directory, plus the traces of at most [`TRACED_RUNS`]).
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
        // Where the runs go: runs.csv of a directory, or a temporary file.
        let store = match self.output {
            CampaignOutput::Resume(d) => {
                Store::Dir(Box::new(CampaignDir::resume(d, meta.clone())?))
            }
            CampaignOutput::Create(d) => {
                Store::Dir(Box::new(CampaignDir::create(d, meta.clone())?))
            }
            CampaignOutput::Replace(d) => {
                Store::Dir(Box::new(CampaignDir::replace(d, meta.clone())?))
            }
            CampaignOutput::Summary => Store::Spool(RunsSpool::new()?),
        };
        let (shard, count) = self.shard.unwrap_or((1, 1));
        let owed = |i: &usize| {
            in_shard(*i, shard, count) && !matches!(&store, Store::Dir(d) if d.is_done(*i))
        };
        let total = (0..self.runs).filter(owed).count();
        // Appended line by line as runs are delivered.
        let sink = match &store {
            Store::Dir(d) => d.runs_sink()?,
            Store::Spool(s) => RunsSink::append_to(s.path())?,
        };
        let trace_points = if matches!(store, Store::Dir(_)) && total <= TRACED_RUNS {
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
        let mut traces = Vec::new();
        let mut done = 0;
        progress(0, total);
        let flown = fly_in_order(
            &problem,
            &mut (0..self.runs).filter(owed),
            self.threads,
            trace_points,
            &mut |run, trace| {
                sink.append(&run);
                if trace_points > 0 {
                    traces.push(trace);
                }
                done += 1;
                progress(done, total);
            },
        );
        // The lines of the runs that finished are kept even when others failed.
        sink.finish()?;
        flown?;
        crate::interrupt::check()?;
        let (statistics, replay, files) = match &store {
            Store::Dir(d) => {
                let written = d.write_results(&problem)?;
                (written.statistics, written.replay, written.files)
            }
            Store::Spool(s) => (
                campaign_statistics(&s.runs(), HISTOGRAM_BINS)?,
                Vec::new(),
                Vec::new(),
            ),
        };
        Ok(CampaignOutcome {
            meta,
            shard: self.shard,
            traces,
            summary: statistics.summary,
            histograms: statistics.histograms,
            replay,
            files,
            dir: match store {
                Store::Dir(d) => Some(d.path().to_path_buf()),
                Store::Spool(_) => None,
            },
        })
    }
}

/// Where a campaign's runs are appended.
enum Store {
    Dir(Box<CampaignDir>),
    Spool(RunsSpool),
}
