//! Robustness campaigns (`waverider montecarlo`): a scenario flown many times with random
//! model-error factors of the controller's model and perturbed initial conditions.
//!
//! **Randomness.** Run i draws from its own generator, SplitMix64 seeded with
//! `mix(seed, i)` (never one generator shared between threads): a run's draws depend only
//! on the campaign seed and its index. Runs are evaluated in parallel (rayon) and kept in
//! index order, so the results are identical whatever the number of threads, for any shard
//! and after any resume.
//!
//! **Draws.** Each factor (lift, drag, moment, thrust) is uniform on its range and scales
//! the controller's model like a model-error case; the start's altitude and Mach are offset
//! uniformly within their half-widths; a free start's γ, θ, q too (a trimmed start is
//! turned into a free start at the plant's trim when those half-widths are not zero).
//!
//! **Success.** The run completed, α stayed within the vehicle's limits after the
//! `alpha_window_s`, and the final errors of the last segment are within the tolerances.

pub mod directory;
mod request;
pub mod runs_file;
pub mod statistics;

pub use directory::{
    merge_campaigns, parse_shard, CampaignDir, CampaignMeta, CampaignResults, RunsSink,
};
pub use request::{CampaignOutcome, CampaignOutput, CampaignRequest, BAND_POINTS, TRACED_RUNS};
pub use runs_file::{write_sorted, RunsCsv, RunsSpool, SORT_BLOCK};
pub use statistics::{
    campaign_statistics, CampaignHistograms, CampaignStatistics, Histogram, RunSource,
    HISTOGRAM_BINS,
};

use crate::error::AnalysisError;
use crate::flight::{simulate, LawDesign, SimulationSettings, TrackingCriteria};
use crate::scenario::{Scenario, StartKind};
use serde::{Deserialize, Serialize};
use waverider_model::{MassStatePlant, ModelScaling, TruthVehicle, VehicleParams};

/// A uniform range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    /// Lower end.
    pub min: f64,
    /// Upper end (≥ min).
    pub max: f64,
}

/// The model-error factors of the controller's model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Factors {
    /// Lift (default 0.68 … 1.0, the paper's).
    pub lift: Range,
    /// Drag (default 0.76 … 1.24).
    pub drag: Range,
    /// Pitching moment (default 0.8 … 1.5).
    pub moment: Range,
    /// Thrust (default 0.5 … 1.5).
    pub thrust: Range,
}

/// Half-widths of the uniform offsets of the start.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialOffsets {
    /// Altitude, m (default 200).
    pub altitude_m: f64,
    /// Mach number (default 0.05).
    pub mach: f64,
    /// Flight-path angle, deg (default 0.5).
    pub gamma_deg: f64,
    /// Pitch attitude, deg (default 1).
    pub theta_deg: f64,
    /// Pitch rate, deg/s (default 1).
    pub q_deg_s: f64,
}

/// When a run succeeds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuccessCriteria {
    /// α must stay within its limits from this time on, s (default 1).
    pub alpha_window_s: f64,
    /// Largest |h − h₀| at the end, m (default 1000).
    pub altitude_tolerance_m: f64,
    /// Largest |M − M₀| at the end (default 0.05).
    pub mach_tolerance: f64,
}

/// A campaign file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Campaign {
    /// The factors.
    pub factors: Factors,
    /// The start's offsets.
    pub initial: InitialOffsets,
    /// Success.
    pub success: SuccessCriteria,
}

impl Default for Campaign {
    fn default() -> Self {
        let r = |min, max| Range { min, max };
        Campaign {
            factors: Factors {
                lift: r(0.68, 1.0),
                drag: r(0.76, 1.24),
                moment: r(0.8, 1.5),
                thrust: r(0.5, 1.5),
            },
            initial: InitialOffsets {
                altitude_m: 200.0,
                mach: 0.05,
                gamma_deg: 0.5,
                theta_deg: 1.0,
                q_deg_s: 1.0,
            },
            success: SuccessCriteria {
                alpha_window_s: 1.0,
                altitude_tolerance_m: 1000.0,
                mach_tolerance: 0.05,
            },
        }
    }
}

impl Campaign {
    /// The default campaign as a commented TOML file.
    pub fn default_toml() -> String {
        let body = toml::to_string(&Campaign::default()).expect("serialisable");
        format!(
            "# waverider montecarlo campaign: uniform model-error factors of the controller's model,\n\
             # uniform offsets of the start (half-widths), and the success criteria.\n{body}"
        )
    }

    /// Parses a campaign file (unknown keys refused).
    pub fn from_toml_str(text: &str, source: &str) -> Result<Campaign, AnalysisError> {
        let c: Campaign = toml::from_str(text)
            .map_err(|e| AnalysisError::refused(format!("campaign file {source}"), e.message()))?;
        c.validate()?;
        Ok(c)
    }

    /// Reads and parses a campaign file (`--campaign FILE`).
    pub fn from_file(path: &std::path::Path) -> Result<Campaign, AnalysisError> {
        let text = crate::read_config(path)?;
        Campaign::from_toml_str(&text, &path.display().to_string())
    }

    /// Finite ranges in order with positive factors, non-negative half-widths and
    /// tolerances.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        let f = &self.factors;
        for (name, r) in [
            ("lift", f.lift),
            ("drag", f.drag),
            ("moment", f.moment),
            ("thrust", f.thrust),
        ] {
            if !(r.min.is_finite() && r.max.is_finite() && r.min > 0.0 && r.max >= r.min) {
                return Err(AnalysisError::InvalidInput {
                    name: format!("campaign factors.{name}.min"),
                    value: r.min,
                    reason: format!("need 0 < min ≤ max (max = {})", r.max),
                });
            }
        }
        let i = &self.initial;
        let s = &self.success;
        for (name, v) in [
            ("initial.altitude_m", i.altitude_m),
            ("initial.mach", i.mach),
            ("initial.gamma_deg", i.gamma_deg),
            ("initial.theta_deg", i.theta_deg),
            ("initial.q_deg_s", i.q_deg_s),
            ("success.alpha_window_s", s.alpha_window_s),
            ("success.altitude_tolerance_m", s.altitude_tolerance_m),
            ("success.mach_tolerance", s.mach_tolerance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(AnalysisError::InvalidInput {
                    name: format!("campaign {name}"),
                    value: v,
                    reason: "must be finite and ≥ 0".into(),
                });
            }
        }
        Ok(())
    }
}

/// SplitMix64 (Steele, Lea, Flood 2014): a small, well-mixed 64-bit generator.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform on [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The seed of run `index` of a campaign seeded with `seed`.
pub fn run_seed(seed: u64, index: usize) -> u64 {
    let mut g = SplitMix64::new(seed ^ (index as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
    g.next_u64()
}

/// One run: its draws and what it did (a row of `runs.csv`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// Run index in the campaign.
    pub index: usize,
    /// The run's own seed (from the campaign seed and the index).
    pub seed: u64,
    /// Lift factor of the controller's model.
    pub lift: f64,
    /// Drag factor.
    pub drag: f64,
    /// Moment factor.
    pub moment: f64,
    /// Thrust factor.
    pub thrust: f64,
    /// Start altitude offset, m.
    pub d_altitude_m: f64,
    /// Start Mach offset.
    pub d_mach: f64,
    /// Start γ offset, deg.
    pub d_gamma_deg: f64,
    /// Start θ offset, deg.
    pub d_theta_deg: f64,
    /// Start q offset, deg/s.
    pub d_q_deg_s: f64,
    /// The run reached the scenario's end.
    pub completed: bool,
    /// The success criteria hold.
    pub success: bool,
    /// Largest |q| over the run, deg/s.
    pub max_abs_q_deg_s: f64,
    /// Largest |q| after the AoA window, deg/s.
    pub max_abs_q_after_window_deg_s: f64,
    /// Smallest α after the window, deg.
    pub min_alpha_after_window_deg: f64,
    /// Largest α after the window, deg.
    pub max_alpha_after_window_deg: f64,
    /// h − h₀ at the end of the last segment, m.
    pub final_altitude_error_m: f64,
    /// M − M₀ at the end of the last segment.
    pub final_mach_error: f64,
    /// Fuel used, kg.
    pub fuel_kg: f64,
}

/// The header line of `runs.csv` (the field names of [`RunResult`], newline-terminated).
pub fn runs_csv_header() -> String {
    "index,seed,lift,drag,moment,thrust,d_altitude_m,d_mach,d_gamma_deg,d_theta_deg,d_q_deg_s,\
completed,success,max_abs_q_deg_s,max_abs_q_after_window_deg_s,min_alpha_after_window_deg,\
max_alpha_after_window_deg,final_altitude_error_m,final_mach_error,fuel_kg\n"
        .to_string()
}

/// One run as a newline-terminated line of `runs.csv` (serde's field order, full
/// precision: a line read back with [`read_runs_csv`] is the same run).
pub fn runs_csv_line(r: &RunResult) -> Result<String, AnalysisError> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    let bad = |e: String| AnalysisError::InvalidInput {
        name: format!("run {} as CSV", r.index),
        value: r.index as f64,
        reason: e,
    };
    w.serialize(r).map_err(|e| bad(e.to_string()))?;
    let bytes = w.into_inner().map_err(|e| bad(e.to_string()))?;
    String::from_utf8(bytes).map_err(|e| bad(e.to_string()))
}

/// The runs of a `runs.csv`; a line that does not parse (a run cut off by an interruption)
/// is dropped, so that the run is flown again on resume. A missing file has no runs.
pub fn read_runs_csv(path: &std::path::Path) -> Result<Vec<RunResult>, AnalysisError> {
    let mut runs = Vec::new();
    RunsCsv::new(path).scan(&mut |_, r| {
        runs.push(r);
        Ok(())
    })?;
    Ok(runs)
}

/// Writes the runs as `runs.csv`, whole (atomically).
pub fn write_runs_csv(runs: &[RunResult], path: &std::path::Path) -> Result<(), AnalysisError> {
    runs_file::write_runs_with(path, |put| runs.iter().try_for_each(put)).map(|_| ())
}

/// A campaign: the truth plant, the law, the nominal scenario and what to draw, with the
/// seed. Built once, then flown run by run ([`CampaignProblem::run_one`]) or all at once
/// ([`run_campaign`]); deterministic whatever the thread count (run i draws from
/// [`run_seed`]`(seed, i)` alone).
///
/// The plant is any [`MassStatePlant`] (evaluated at each run's start mass with
/// [`MassStatePlant::at_mass`]); the law any [`LawDesign`] (the paper's, [`PaperLaw`]), built
/// per run on `params`' design model scaled by the run's drawn error factors.
pub struct CampaignProblem<'a, P: MassStatePlant, L: LawDesign> {
    /// The vehicle file: the controller's design model, the AoA limits of success, the
    /// speed of sound of the scenario's Mach numbers.
    pub params: &'a VehicleParams,
    /// The simulated ("truth") plant.
    pub plant: &'a P,
    /// The law.
    pub law: &'a L,
    /// The nominal scenario every run perturbs.
    pub scenario: &'a Scenario,
    /// What is drawn, and what counts as a success.
    pub campaign: &'a Campaign,
    /// The campaign seed.
    pub seed: u64,
}

impl<P: MassStatePlant, L: LawDesign> CampaignProblem<'_, P, L> {
    /// The perturbed scenario and the controller's model-error case of run `index`.
    pub fn run_setup(
        &self,
        index: usize,
    ) -> Result<(Scenario, ModelScaling, [f64; 5], u64), AnalysisError> {
        setup(
            self.params,
            self.plant,
            self.scenario,
            self.campaign,
            self.seed,
            index,
        )
    }

    /// Flies run `index`; with `trace_points` > 0 also records its [`Trace`] at that many
    /// intervals of the scenario's duration (plus the start).
    pub fn run_one(
        &self,
        index: usize,
        trace_points: usize,
    ) -> Result<(RunResult, Trace), AnalysisError> {
        fly_run(self, index, trace_points)
    }
}

/// The perturbed scenario and the controller's model-error case of run `index`, against the
/// built-in truth vehicle ([`CampaignProblem::run_setup`] for another plant).
pub fn run_setup(
    params: &VehicleParams,
    scenario: &Scenario,
    campaign: &Campaign,
    seed: u64,
    index: usize,
) -> Result<(Scenario, ModelScaling, [f64; 5], u64), AnalysisError> {
    let plant = TruthVehicle::new(params, scenario.start.mass_kg)?;
    setup(params, &plant, scenario, campaign, seed, index)
}

fn setup<P: MassStatePlant>(
    params: &VehicleParams,
    plant: &P,
    scenario: &Scenario,
    campaign: &Campaign,
    seed: u64,
    index: usize,
) -> Result<(Scenario, ModelScaling, [f64; 5], u64), AnalysisError> {
    let s = run_seed(seed, index);
    let mut g = SplitMix64::new(s);
    let mut draw = |r: Range| r.min + (r.max - r.min) * g.uniform();
    let f = &campaign.factors;
    let case = ModelScaling {
        lift: draw(f.lift),
        drag: draw(f.drag),
        moment: draw(f.moment),
        thrust: draw(f.thrust),
    };
    let i = &campaign.initial;
    let mut sym = |h: f64| h * (2.0 * g.uniform() - 1.0);
    let d = [
        sym(i.altitude_m),
        sym(i.mach),
        sym(i.gamma_deg),
        sym(i.theta_deg),
        sym(i.q_deg_s),
    ];
    let mut sc = scenario.clone();
    let st = &mut sc.start;
    let angles = i.gamma_deg > 0.0 || i.theta_deg > 0.0 || i.q_deg_s > 0.0;
    if st.kind == StartKind::Trimmed && angles {
        // The plant's trim at the (unperturbed) start, as a free start.
        let t = plant.trim_at_mass(
            st.altitude_m,
            st.mach * params.environment.speed_of_sound_mps,
            st.mass_kg,
        )?;
        st.kind = StartKind::Free;
        st.gamma_deg = Some(0.0);
        st.theta_deg = Some(t.alpha_rad.to_degrees());
        st.q_deg_s = Some(0.0);
    }
    st.altitude_m += d[0];
    st.mach += d[1];
    if st.kind == StartKind::Free {
        st.gamma_deg = Some(st.gamma_deg.unwrap_or(0.0) + d[2]);
        st.theta_deg = Some(st.theta_deg.unwrap_or(0.0) + d[3]);
        st.q_deg_s = Some(st.q_deg_s.unwrap_or(0.0) + d[4]);
    }
    sc.name = format!("{}-run-{index}", scenario.name);
    sc.validate(params)?;
    Ok((sc, case, d, s))
}

/// A run's coarse trajectory: `(t s, h m, Mach, α deg)` at evenly spaced instants.
pub type Trace = Vec<[f64; 4]>;

fn fly_run<P: MassStatePlant, L: LawDesign>(
    problem: &CampaignProblem<'_, P, L>,
    index: usize,
    trace_points: usize,
) -> Result<(RunResult, Trace), AnalysisError> {
    let CampaignProblem {
        params, campaign, ..
    } = *problem;
    let (sc, case, d, s) = problem.run_setup(index)?;
    let plant = problem.plant.at_mass(sc.start.mass_kg)?;
    let law = problem.law.build(params, &sc, &case)?;
    let settings = SimulationSettings {
        record: trace_points > 0,
        sample_s: (trace_points > 0).then(|| sc.duration_s / trace_points as f64),
        criteria: TrackingCriteria {
            settling_time_s: campaign.success.alpha_window_s,
            ..TrackingCriteria::default()
        },
        ..SimulationSettings::default()
    };
    let result = simulate(&plant, law, &sc, "campaign", &settings, |_| {})?;
    let trace: Trace = result
        .trajectory
        .samples
        .iter()
        .map(|x| [x.t_s, x.altitude_m, x.mach, x.alpha_deg])
        .collect();
    let sum = result.summary;
    let last = sum.segments.last();
    let (h_err, m_err) = last.map_or((f64::NAN, f64::NAN), |l| {
        (l.final_altitude_error_m, l.final_mach_error)
    });
    let l = &params.limits;
    let ok = &campaign.success;
    let success = sum.completed
        && sum.min_alpha_deg_after_1s >= l.alpha_min_deg
        && sum.max_alpha_deg_after_1s <= l.alpha_max_deg
        && h_err.abs() <= ok.altitude_tolerance_m
        && m_err.abs() <= ok.mach_tolerance;
    Ok((
        RunResult {
            index,
            seed: s,
            lift: case.lift,
            drag: case.drag,
            moment: case.moment,
            thrust: case.thrust,
            d_altitude_m: d[0],
            d_mach: d[1],
            d_gamma_deg: d[2],
            d_theta_deg: d[3],
            d_q_deg_s: d[4],
            completed: sum.completed,
            success,
            max_abs_q_deg_s: sum.max_abs_q_deg_s,
            max_abs_q_after_window_deg_s: sum.max_abs_q_deg_s_after_1s,
            min_alpha_after_window_deg: sum.min_alpha_deg_after_1s,
            max_alpha_after_window_deg: sum.max_alpha_deg_after_1s,
            final_altitude_error_m: h_err,
            final_mach_error: m_err,
            fuel_kg: sum.fuel_used_kg,
        },
        trace,
    ))
}

/// The largest campaign accepted, checked before anything starts: a bound on what one
/// invocation may be asked to fly (the memory does not grow with the runs, the time and
/// `runs.csv`, ≈ 340 bytes a run, do). Larger studies are run as shards (`--shard I/N`) and
/// merged.
pub const MAX_RUNS: usize = 10_000_000;

/// A requested number of runs, checked: at least 1 and at most [`MAX_RUNS`].
pub fn check_runs(runs: i64) -> Result<usize, AnalysisError> {
    if runs < 1 || runs > MAX_RUNS as i64 {
        return Err(AnalysisError::invalid_input(
            "runs",
            runs as f64,
            format!("must be in [1, {MAX_RUNS}] (run larger studies as shards and merge them)"),
        ));
    }
    Ok(runs as usize)
}

/// Run `index` belongs to shard `shard` (1-based) of `count`: index mod count = shard − 1.
pub fn in_shard(index: usize, shard: usize, count: usize) -> bool {
    index % count == shard - 1
}

/// Flies the runs `indices` of `problem` in parallel (`threads` workers, or all cores),
/// calling `on_run` as each is delivered (in index order), and returns them in index
/// order, each with its [`Trace`] (empty unless `trace_points` > 0).
pub fn run_campaign<P: MassStatePlant, L: LawDesign>(
    problem: &CampaignProblem<'_, P, L>,
    indices: &[usize],
    threads: Option<usize>,
    trace_points: usize,
    on_run: &(dyn Fn(&RunResult) + Sync),
) -> Result<Vec<(RunResult, Trace)>, AnalysisError> {
    let mut flown = Vec::with_capacity(indices.len());
    fly_in_order(
        problem,
        &mut indices.iter().copied(),
        threads,
        trace_points,
        &mut |r, t| {
            on_run(&r);
            flown.push((r, t));
        },
    )?;
    Ok(flown)
}

/// Runs flown but not yet delivered at most (a run that takes long holds back those after
/// it; the workers wait rather than hold more).
pub const IN_ORDER_WINDOW: usize = 1024;

/// The shared state of [`fly_in_order`]'s workers.
struct InOrder<'s> {
    todo: &'s mut (dyn Iterator<Item = usize> + Send),
    deliver: &'s mut (dyn FnMut(RunResult, Trace) + Send),
    /// Sequence number of the next run handed out, and of the next delivered.
    handed: usize,
    delivered: usize,
    /// Finished runs waiting for those before them (`None`: failed).
    waiting: std::collections::BTreeMap<usize, Option<(RunResult, Trace)>>,
    /// The failure of the earliest run that failed, by sequence number.
    failure: Option<(usize, AnalysisError)>,
}

/// Flies the runs `todo` yields (increasing indices, drawn lazily: nothing is held per
/// run) on `threads` workers (or all cores) and hands each to `deliver` in the order of
/// `todo`, whatever order they finish in, holding at most [`IN_ORDER_WINDOW`] finished runs.
/// After a failure (or an interruption) no new run starts; the runs in flight finish and
/// every finished run is still delivered, in order, before the failure of the earliest
/// failed run is returned.
pub fn fly_in_order<P: MassStatePlant, L: LawDesign>(
    problem: &CampaignProblem<'_, P, L>,
    todo: &mut (dyn Iterator<Item = usize> + Send),
    threads: Option<usize>,
    trace_points: usize,
    deliver: &mut (dyn FnMut(RunResult, Trace) + Send),
) -> Result<(), AnalysisError> {
    problem.campaign.validate()?;
    let state = std::sync::Mutex::new(InOrder {
        todo,
        deliver,
        handed: 0,
        delivered: 0,
        waiting: std::collections::BTreeMap::new(),
        failure: None,
    });
    let turn = std::sync::Condvar::new();
    let lock = || {
        state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    };
    let worker = || loop {
        let (seq, index) = {
            let mut s = lock();
            while s.failure.is_none() && s.handed - s.delivered >= IN_ORDER_WINDOW {
                s = turn
                    .wait(s)
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
            }
            if s.failure.is_none() {
                if let Err(e) = crate::interrupt::check() {
                    s.failure = Some((s.handed, e));
                }
            }
            if s.failure.is_some() {
                break;
            }
            let Some(index) = s.todo.next() else { break };
            s.handed += 1;
            (s.handed - 1, index)
        };
        let flown = problem.run_one(index, trace_points);
        let mut s = lock();
        let entry = match flown {
            Ok(run) => Some(run),
            Err(e) => {
                if s.failure.as_ref().is_none_or(|(at, _)| seq < *at) {
                    s.failure = Some((seq, e));
                }
                None
            }
        };
        s.waiting.insert(seq, entry);
        let s = &mut *s;
        while let Some(entry) = s.waiting.remove(&s.delivered) {
            if let Some((run, trace)) = entry {
                (s.deliver)(run, trace);
            }
            s.delivered += 1;
        }
        turn.notify_all();
    };
    crate::parallel::on_threads(threads, || {
        rayon::scope(|scope| {
            for _ in 0..rayon::current_num_threads() {
                scope.spawn(|_| worker());
            }
        })
    })?;
    let s = state
        .into_inner()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    match s.failure {
        Some((_, e)) => Err(e),
        None => Ok(()),
    }
}

/// The 95 % Wilson score interval of `successes` out of `n`.
pub fn wilson_interval(successes: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054;
    let (n, p) = (n as f64, successes as f64 / n as f64);
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// Percentiles by linear interpolation between order statistics (the "type 7" rule).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * p;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// 5th, 50th and 95th percentiles and the largest value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    /// 5th percentile.
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest.
    pub max: f64,
}

/// The summary of a campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignSummary {
    /// Runs summarised.
    pub runs: usize,
    /// Runs that succeeded.
    pub successes: usize,
    /// `successes / runs`.
    pub success_rate: f64,
    /// 95 % Wilson interval of the success rate.
    pub success_interval_95: (f64, f64),
    /// Largest |q| over each run, deg/s.
    pub max_abs_q_deg_s: Spread,
    /// Largest |q| after the window, deg/s.
    pub max_abs_q_after_window_deg_s: Spread,
    /// |final altitude error|, m.
    pub abs_final_altitude_error_m: Spread,
    /// |final Mach error|.
    pub abs_final_mach_error: Spread,
    /// The worst runs (failures first, then by |final altitude error|), at most 5.
    pub worst: Vec<RunResult>,
}

impl CampaignSummary {
    /// The percentile rows of a summary table: (quantity, unit, spread), in the order
    /// `montecarlo` and `report` print them.
    pub fn spreads(&self) -> [(&'static str, &'static str, Spread); 4] {
        [
            ("max |q|", "deg/s", self.max_abs_q_deg_s),
            (
                "max |q| after window",
                "deg/s",
                self.max_abs_q_after_window_deg_s,
            ),
            (
                "|final altitude error|",
                "m",
                self.abs_final_altitude_error_m,
            ),
            ("|final Mach error|", "", self.abs_final_mach_error),
        ]
    }
}

/// Summarises runs ([`campaign_statistics`] without histograms).
pub fn summarise(runs: &[RunResult]) -> CampaignSummary {
    campaign_statistics(runs, 0)
        .expect("a slice is read without error")
        .summary
}

/// Per instant of the traces (those of full length only), the 5th, 50th and 95th percentile
/// of h, Mach and α: `(t, [[p5, p50, p95]; 3])`.
pub fn trace_bands(traces: &[Trace]) -> Vec<(f64, [[f64; 3]; 3])> {
    let n = traces.iter().map(|t| t.len()).max().unwrap_or(0);
    let full: Vec<&Trace> = traces.iter().filter(|t| t.len() == n).collect();
    (0..n)
        .map(|k| {
            let band = |c: usize| {
                let mut v: Vec<f64> = full
                    .iter()
                    .map(|t| t[k][c])
                    .filter(|x| x.is_finite())
                    .collect();
                v.sort_by(f64::total_cmp);
                [
                    percentile(&v, 0.05),
                    percentile(&v, 0.5),
                    percentile(&v, 0.95),
                ]
            };
            (full[0][k][0], [band(1), band(2), band(3)])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_run() -> RunResult {
        RunResult {
            index: 7,
            seed: 0xDEAD_BEEF_0123_4567,
            lift: 0.1 + 0.2,
            drag: 1.0 / 3.0,
            moment: 1.25,
            thrust: 0.5,
            d_altitude_m: -12.5,
            d_mach: 0.01,
            d_gamma_deg: 0.0,
            d_theta_deg: -0.3,
            d_q_deg_s: 1e-300,
            completed: true,
            success: false,
            max_abs_q_deg_s: 21.0,
            max_abs_q_after_window_deg_s: 9.5,
            min_alpha_after_window_deg: -1.0,
            max_alpha_after_window_deg: 7.9,
            final_altitude_error_m: f64::MIN_POSITIVE,
            final_mach_error: -0.0,
            fuel_kg: 12.0,
        }
    }

    #[test]
    fn runs_csv_round_trips_and_its_header_is_serdes() {
        let run = sample_run();
        // The header written by the csv crate from serde's field names.
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(&run).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(
            text.lines().next().unwrap().to_string() + "\n",
            runs_csv_header()
        );
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("runs.csv");
        write_runs_csv(
            &[
                run.clone(),
                RunResult {
                    index: 8,
                    ..run.clone()
                },
            ],
            &path,
        )
        .unwrap();
        let back = read_runs_csv(&path).unwrap();
        assert_eq!(back, vec![run.clone(), RunResult { index: 8, ..run }]);
    }

    #[test]
    fn the_wilson_interval_matches_its_closed_form_values() {
        // Wilson (1927), z = 1.96, the closed form evaluated independently (by hand in
        // Python): 8 of 10 → [0.4902, 0.9433]; 0 of 20 → [0, 0.1611]; 50 of 50 → [0.9287, 1].
        let (a, b) = wilson_interval(8, 10);
        assert!(
            (a - 0.4902).abs() < 1e-4 && (b - 0.9433).abs() < 1e-4,
            "{a} {b}"
        );
        let (a, b) = wilson_interval(0, 20);
        assert!(a == 0.0 && (b - 0.1611).abs() < 1e-4, "{a} {b}");
        let (a, b) = wilson_interval(50, 50);
        assert!((a - 0.9287).abs() < 1e-4 && b == 1.0, "{a} {b}");
    }

    #[test]
    fn histograms_count_every_value_once_and_bands_are_the_percentiles_per_instant() {
        // |q| = 0, 1, …, 9 in 5 bins of width 1.8: two values per bin, centres 0.9, 2.7, …
        let runs: Vec<RunResult> = (0..10)
            .map(|i| RunResult {
                index: i,
                max_abs_q_deg_s: i as f64,
                ..sample_run()
            })
            .collect();
        let h = campaign_statistics(runs.as_slice(), 5)
            .unwrap()
            .histograms
            .max_abs_q_deg_s;
        let (c, n) = (h.centres, h.counts);
        assert_eq!(n, vec![2.0; 5]);
        assert!(
            (c[0] - 0.9).abs() < 1e-12 && (c[4] - 8.1).abs() < 1e-12,
            "{c:?}"
        );
        // Three traces of two instants: h = 1, 2, 3 at both; the median is 2, the 5 % and
        // 95 % points interpolate: 1.1 and 2.9.
        let traces: Vec<Trace> = (1..=3)
            .map(|k| vec![[0.0, k as f64, 4.0, 1.0], [1.0, k as f64, 4.0, 1.0]])
            .collect();
        let b = trace_bands(&traces);
        assert_eq!(b.len(), 2);
        let [p5, p50, p95] = b[1].1[0];
        assert!((p5 - 1.1).abs() < 1e-12 && p50 == 2.0 && (p95 - 2.9).abs() < 1e-12);
    }

    #[test]
    fn percentiles_interpolate_between_order_statistics() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(percentile(&v, 0.5), 3.0);
        assert_eq!(percentile(&v, 0.25), 2.0);
        assert!((percentile(&v, 0.05) - 1.2).abs() < 1e-12);
        assert_eq!(percentile(&v, 1.0), 5.0);
    }

    #[test]
    fn splitmix_reproduces_its_reference_output_and_draws_depend_on_the_index_only() {
        // Reference: SplitMix64 seeded with 1234567 (Rosetta Code, "Pseudo-random
        // numbers/Splitmix64"): 6457827717110365317, 3203168211198807973.
        let mut g = SplitMix64::new(1_234_567);
        assert_eq!(g.next_u64(), 6_457_827_717_110_365_317);
        assert_eq!(g.next_u64(), 3_203_168_211_198_807_973);
        assert_eq!(run_seed(7, 3), run_seed(7, 3));
        assert_ne!(run_seed(7, 3), run_seed(7, 4));
        assert_ne!(run_seed(7, 3), run_seed(8, 3));
        let shards: Vec<usize> = (1..=3)
            .flat_map(|s| (0..10).filter(move |&i| in_shard(i, s, 3)))
            .collect();
        let mut all = shards.clone();
        all.sort();
        assert_eq!(all, (0..10).collect::<Vec<_>>());
    }
}
