//! `waverider report`: the whole design in one run — the trim and linearisation along the
//! schedule, the trim manifold, the three scenarios under the three model-error cases with
//! the paper's figures, the Lyapunov verification (along every flight and over a region at
//! every schedule point), the tuned gains against the given ones, and a robustness
//! campaign — written as one self-contained `report.html`, a `report.md`, and the CSV/JSON
//! data behind every table and figure.
//!
//! Everything is computed by the same functions as the individual commands (`schedule`,
//! `manifold`, `simulate`, `verify flight`, `verify region`, `tune`, `montecarlo`); the
//! report only chooses their settings ([`ReportSettings`]) and lays out their results.
//!
//! Layout of the output directory:
//!
//! ```text
//! report.html  report.md  report.json        the page, its Markdown twin, the index
//! tables/*.csv                               every table of the page, full precision
//! schedule/    schedule.csv schedule.json    + figures
//! manifold/    manifold_alpha_<α₀>deg.csv    + manifolds.png/svg
//! flights/<scenario>/<case>/                 trajectory.csv summary.json lyapunov_terms.csv
//!                                            verification.json + the paper's figures
//! regions/     regions.json                  + samples.csv and slices at one point
//! tune/        tune.json gains-tuned.toml    + figures
//! campaign/    runs.csv summary.json         + figures
//! ```

pub mod base64;
pub mod document;

use crate::error::AnalysisError;
use crate::flight::{
    build_control_law, simulate, FlightSettings, SimulationSettings, Summary, TrackingCriteria,
};
use crate::montecarlo::{
    run_campaign, summarise, write_runs_csv, Campaign, CampaignProblem, CampaignSummary,
};
use crate::output::{write_atomic, write_json};
use crate::scenario::{builtin_case, Scenario, BUILTIN_CASES};
use crate::schedule::{schedule, write_schedule_csv, SchedulePoint, ScheduleSettings};
use crate::tune::{
    region_comparison, tune, validate_gains, Targets, TuneResult, TuneSettings, TuneStatus,
    Validation, ValidationRow, VALIDATION_CASES,
};
use crate::verify::{
    verify_flight, verify_region, write_lyapunov_terms_csv, write_samples_csv, FlightVerification,
    IncreaseTolerance, RegionResult, RegionSettings, VerifyFlightSettings,
};
use crate::{BuiltinVehicle, ModeKind};
use document::{Cell, DataTable, Document};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;
use waverider_design::{Gains, LeverMode, LyapunovFunction};
use waverider_model::{trim_manifold, DesignVehicle, ModelKind, TruthAeroSource, VehicleParams};

/// The embedded scenarios, in the report's order.
pub const REPORT_SCENARIOS: [&str; 3] = ["paper-cruise", "altitude-step", "unhealthy-launch"];

/// What the report computes. [`ReportSettings::full`] is the default report,
/// [`ReportSettings::quick`] the reduced one (`--quick`): the same sections on a coarser
/// schedule, fewer samples, runs and tuning iterations.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReportSettings {
    /// `true` for the reduced report.
    pub quick: bool,
    /// Mach points of the schedule (and of the trim manifold).
    pub schedule_points: usize,
    /// Masses of the schedule and of the region checks, kg.
    pub masses_kg: Vec<f64>,
    /// Trim AoAs α₀ of the manifold curves, deg.
    pub manifold_alpha_deg: Vec<f64>,
    /// Samples of each region check.
    pub region_samples: usize,
    /// Largest number of tuning iterations.
    pub tune_iterations: usize,
    /// Scenarios of the default-versus-tuned table.
    pub validation_scenarios: Vec<String>,
    /// Runs of the campaign (of the unhealthy launch).
    pub campaign_runs: usize,
    /// Seed of the campaign.
    pub campaign_seed: u64,
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
}

impl ReportSettings {
    /// The full report for `params`: the schedule's default grid (every quarter Mach from 4
    /// to 8, both masses), 16 384 samples per region, up to 12 tuning iterations, 1000
    /// launches.
    pub fn full(params: &VehicleParams) -> ReportSettings {
        let s = ScheduleSettings::for_vehicle(params);
        ReportSettings {
            quick: false,
            schedule_points: s.points,
            masses_kg: s.masses_kg,
            manifold_alpha_deg: vec![2.0, 4.0, 6.0],
            region_samples: 16_384,
            tune_iterations: TuneSettings::for_vehicle(params).max_iterations,
            validation_scenarios: crate::tune::VALIDATION_SCENARIOS
                .iter()
                .map(|s| s.to_string())
                .collect(),
            campaign_runs: 1000,
            campaign_seed: 1,
            threads: None,
        }
    }

    /// The reduced report: every Mach from 4 to 8, the initial mass only, 2048 samples per
    /// region, 2 tuning iterations validated on the launch and the step, 200 launches.
    pub fn quick(params: &VehicleParams) -> ReportSettings {
        let full = ReportSettings::full(params);
        ReportSettings {
            quick: true,
            schedule_points: 5,
            masses_kg: full.masses_kg[..1].to_vec(),
            region_samples: 2048,
            tune_iterations: 2,
            validation_scenarios: vec!["unhealthy-launch".into(), "altitude-step".into()],
            campaign_runs: 200,
            ..full
        }
    }

    /// Checks every setting, naming the first bad one.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        let bad = |name: &str, value: f64, reason: &str| {
            Err(AnalysisError::invalid_input(name, value, reason))
        };
        if self.schedule_points < 2 {
            return bad(
                "schedule points",
                self.schedule_points as f64,
                "must be at least 2",
            );
        }
        if self.masses_kg.is_empty() {
            return bad("masses", 0.0, "at least one mass is needed");
        }
        if self.region_samples == 0 {
            return bad("region samples", 0.0, "must be at least 1");
        }
        if self.tune_iterations == 0 {
            return bad("tuning iterations", 0.0, "must be at least 1");
        }
        if self.campaign_runs == 0 {
            return bad("campaign runs", 0.0, "must be at least 1");
        }
        if self.threads == Some(0) {
            return bad("threads", 0.0, "must be at least 1");
        }
        Ok(())
    }
}

/// Where the report is: the stage running and how many of all its tasks are done.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReportProgress {
    /// The stage (`schedule`, `flights`, …).
    pub stage: &'static str,
    /// Tasks done.
    pub done: usize,
    /// Tasks in all.
    pub total: usize,
}

/// The index of a report (`report.json`): its settings, what each section found, how long
/// it took, and every file written.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReportIndex {
    /// The vehicle's name.
    pub vehicle: String,
    /// Where the gains came from (`default` or a file).
    pub gains: String,
    /// The settings.
    pub settings: ReportSettings,
    /// Headline results.
    pub findings: Findings,
    /// Wall time per section, s.
    pub timings_s: Vec<(String, f64)>,
    /// Every file written, relative to the report directory (report.html last).
    pub files: Vec<PathBuf>,
}

/// The headline results of a report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Findings {
    /// Schedule points (model × mass × Mach) and how many have a feasible trim.
    pub schedule_points: usize,
    /// Feasible ones.
    pub schedule_feasible: usize,
    /// Flights flown and completed.
    pub flights: usize,
    /// Completed ones.
    pub flights_completed: usize,
    /// Flights whose verification has an increase without a cause.
    pub flights_unexplained: usize,
    /// Region checks run (schedule points with a feasible trim).
    pub regions: usize,
    /// Design-model schedule points not checked (no feasible trim, or the check failed).
    pub regions_not_checked: usize,
    /// Violated ones.
    pub regions_violated: usize,
    /// Tuning status (`converged`, …).
    pub tune_status: String,
    /// Campaign success rate and its 95 % Wilson interval.
    pub campaign_success: (f64, f64, f64),
}

/// Counts tasks for the progress callback.
struct Tracker<'a> {
    done: AtomicUsize,
    total: usize,
    callback: &'a (dyn Fn(&ReportProgress) + Sync),
}

impl Tracker<'_> {
    fn tick(&self, stage: &'static str) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        (self.callback)(&ReportProgress {
            stage,
            done,
            total: self.total,
        });
    }
}

/// The directory `out/<sub>`, created.
fn subdir(out: &Path, sub: &str) -> Result<PathBuf, AnalysisError> {
    let d = out.join(sub);
    std::fs::create_dir_all(&d).map_err(|e| AnalysisError::Io {
        path: d.display().to_string(),
        source: e,
    })?;
    Ok(d)
}

/// Builds the report into `out` (created if missing) and returns its index. `gains_source`
/// names where `gains` came from, for the page. Bad settings are refused before anything
/// is written.
pub fn build_report(
    params: &VehicleParams,
    gains: &Gains,
    gains_source: &str,
    settings: &ReportSettings,
    out: &Path,
    progress: &(dyn Fn(&ReportProgress) + Sync),
) -> Result<ReportIndex, AnalysisError> {
    settings.validate()?;
    let mut schedule_settings = ScheduleSettings::for_vehicle(params);
    schedule_settings.points = settings.schedule_points;
    schedule_settings.masses_kg = settings.masses_kg.clone();
    schedule_settings.validate(params)?;
    gains.validate().map_err(AnalysisError::from)?;
    let mut tune_settings = TuneSettings::for_vehicle(params);
    tune_settings.max_iterations = settings.tune_iterations;
    tune_settings.validate()?;
    std::fs::create_dir_all(out).map_err(|e| AnalysisError::Io {
        path: out.display().to_string(),
        source: e,
    })?;

    let region_points = settings.schedule_points * settings.masses_kg.len();
    let tracker = Tracker {
        done: AtomicUsize::new(0),
        // schedule, manifold, 9 flights, region points + slices, tune, validation, campaign,
        // writing.
        total: 2 + REPORT_SCENARIOS.len() * BUILTIN_CASES.len() + region_points + 1 + 2 + 1 + 1,
        callback: progress,
    };
    let mut timings = Vec::new();
    let mut files = Vec::new();
    let mut body = Document::default();
    let mut time =
        |name: &str, t0: Instant| timings.push((name.to_string(), t0.elapsed().as_secs_f64()));

    let t0 = Instant::now();
    let points = schedule_section(&mut body, params, &schedule_settings, out, &mut files)?;
    tracker.tick("schedule");
    time("schedule", t0);

    let t0 = Instant::now();
    manifold_section(&mut body, params, settings, out, &mut files)?;
    tracker.tick("manifold");
    time("manifold", t0);

    let t0 = Instant::now();
    let flights =
        crate::parallel::on_threads(settings.threads, || fly_all(params, gains, out, &tracker))??;
    let (completed, unexplained) = flights_section(&mut body, params, &flights, out, &mut files);
    time("flights and their verification", t0);

    let t0 = Instant::now();
    let regions = regions_section(
        &mut body, params, gains, settings, &points, out, &mut files, &tracker,
    )?;
    time("region checks", t0);

    let t0 = Instant::now();
    let tune_status = tune_section(
        &mut body,
        params,
        gains,
        settings,
        &tune_settings,
        out,
        &mut files,
        &tracker,
    )?;
    time("tuning and validation", t0);

    let t0 = Instant::now();
    let summary = campaign_section(&mut body, params, gains, settings, out, &mut files)?;
    tracker.tick("campaign");
    time("campaign", t0);

    let findings = Findings {
        schedule_points: points.len(),
        schedule_feasible: points.iter().filter(|p| p.feasible).count(),
        flights: flights.len(),
        flights_completed: completed,
        flights_unexplained: unexplained,
        regions: regions.iter().filter(|r| r.result.is_ok()).count(),
        regions_not_checked: regions.iter().filter(|r| r.result.is_err()).count(),
        regions_violated: regions
            .iter()
            .filter(|r| {
                r.result
                    .as_ref()
                    .is_ok_and(|r| r.outcome == crate::verify::RegionOutcome::Violated)
            })
            .count(),
        tune_status,
        campaign_success: (
            summary.success_rate,
            summary.success_interval_95.0,
            summary.success_interval_95.1,
        ),
    };

    // The page: title and findings first, then the sections.
    let mut doc = Document {
        title: format!("waverider design report — {}", params.name),
        blocks: Vec::new(),
    };
    overview(
        &mut doc,
        params,
        gains_source,
        settings,
        &findings,
        &timings,
    );
    doc.blocks.extend(body.blocks);

    // Every table as CSV.
    let tables = subdir(out, "tables")?;
    let mut n = 0;
    for b in doc.blocks.iter_mut() {
        if let document::Block::Table(t) = b {
            if t.csv.is_none() {
                n += 1;
                let name = format!("table{n:02}_{}.csv", slug(&t.caption));
                let path = tables.join(&name);
                write_atomic(&path, t.to_csv().as_bytes())?;
                t.csv = Some(PathBuf::from("tables").join(&name));
                files.push(path);
            }
        }
    }
    let md = out.join("report.md");
    write_atomic(&md, doc.to_markdown().as_bytes())?;
    files.push(md);
    let mut index = ReportIndex {
        vehicle: params.name.clone(),
        gains: gains_source.to_string(),
        settings: settings.clone(),
        findings,
        timings_s: timings,
        files: Vec::new(),
    };
    let html_path = out.join("report.html");
    let json_path = out.join("report.json");
    files.push(json_path.clone());
    files.push(html_path.clone());
    index.files = files
        .iter()
        .map(|p| p.strip_prefix(out).unwrap_or(p).to_path_buf())
        .collect();
    write_json(&index, &json_path)?;
    let html = doc.to_html(out)?;
    write_atomic(&html_path, html.as_bytes())?;
    tracker.tick("writing");
    Ok(index)
}

/// The files a figure writer returned, grouped by stem (PNG and SVG of one figure), in the
/// order written.
fn by_stem(written: &[PathBuf]) -> Vec<(String, Vec<PathBuf>)> {
    let mut out: Vec<(String, Vec<PathBuf>)> = Vec::new();
    for p in written {
        let stem = p
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        match out.iter_mut().find(|(s, _)| *s == stem) {
            Some((_, v)) => v.push(p.clone()),
            None => out.push((stem, vec![p.clone()])),
        }
    }
    out
}

/// `Title Of Thing (x)` → `title_of_thing_x`, at most 40 characters.
fn slug(text: &str) -> String {
    let mut s = String::new();
    for c in text.chars() {
        if c.is_ascii_alphanumeric() {
            s.push(c.to_ascii_lowercase());
        } else if !s.ends_with('_') && !s.is_empty() {
            s.push('_');
        }
        if s.len() >= 40 {
            break;
        }
    }
    s.trim_end_matches('_').to_string()
}

fn overview(
    doc: &mut Document,
    params: &VehicleParams,
    gains_source: &str,
    settings: &ReportSettings,
    f: &Findings,
    timings: &[(String, f64)],
) {
    doc.heading(2, "overview", "Overview");
    doc.paragraph(format!(
        "The paper's controller (Lyapunov guidance (29)–(32), backstepping (33)–(40)) on the vehicle \"{}\" with the {} gains, {} report. Every number below was computed in this run by the same functions as the individual commands; the data behind each table and figure is in the files named beside it.",
        params.name,
        gains_source,
        if settings.quick { "a reduced (--quick)" } else { "the full" }
    ));
    let mut t = DataTable::new("Findings", &["section", "result"]);
    let row = |t: &mut DataTable, a: &str, b: String| t.push(vec![Cell::text(a), Cell::text(b)]);
    row(
        &mut t,
        "trim along the schedule",
        format!(
            "{} of {} points (model × mass × Mach) trim inside every limit",
            f.schedule_feasible, f.schedule_points
        ),
    );
    row(
        &mut t,
        "flights (3 scenarios × 3 cases, truth plant)",
        format!("{} of {} completed", f.flights_completed, f.flights),
    );
    row(
        &mut t,
        "Lyapunov decrease along the flights",
        if f.flights_unexplained == 0 {
            "every increase of W₀, W₁, W₂ has a cause".to_string()
        } else {
            format!(
                "{} flights have an increase without a cause",
                f.flights_unexplained
            )
        },
    );
    row(
        &mut t,
        "Lyapunov decrease over regions (sampled, design model)",
        format!(
            "Ẇ₂ > 0 found at {} of {} schedule points checked ({} without a feasible trim not checked)",
            f.regions_violated, f.regions, f.regions_not_checked
        ),
    );
    row(&mut t, "gain tuning", f.tune_status.clone());
    let (rate, lo, hi) = f.campaign_success;
    row(
        &mut t,
        "robustness campaign (unhealthy launch)",
        format!(
            "success {:.1} % (95 % interval {:.1}–{:.1} %) of {} runs",
            100.0 * rate,
            100.0 * lo,
            100.0 * hi,
            settings.campaign_runs
        ),
    );
    doc.table(t);
    let mut t = DataTable::new("Wall time per section", &["section", "time (s)"]);
    for (name, s) in timings {
        t.push(vec![Cell::text(name), Cell::num(*s, 2)]);
    }
    doc.table(t);
}

fn schedule_section(
    doc: &mut Document,
    params: &VehicleParams,
    s: &ScheduleSettings,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<Vec<SchedulePoint>, AnalysisError> {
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
    #[cfg(feature = "plot")]
    {
        let written = crate::schedule::write_schedule_figures(&points, params, &dir)?;
        let captions = [
            ("schedule_trim", "Trim α, δ and η against Mach per model and mass, with the limits dashed; infeasible points marked."),
            ("schedule_eigenvalues", "Eigenvalues of the linearisation along the schedule in the complex plane."),
            ("schedule_zeros", "Right-half-plane zeros of δ → h at the centre of mass and of δ → h_D at point D against Mach: the reduction point moves the zero far out."),
        ];
        for (stem, of) in by_stem(&written) {
            let caption = captions
                .iter()
                .find(|(s, _)| *s == stem)
                .map_or(stem.as_str(), |(_, c)| c);
            doc.figure(out, &of, caption);
        }
        files.extend(written);
    }
    doc.files(out, &[csv]);
    Ok(points)
}

fn manifold_section(
    doc: &mut Document,
    params: &VehicleParams,
    settings: &ReportSettings,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<(), AnalysisError> {
    let mass = params.mass.initial_kg;
    let vehicle = DesignVehicle::new(params, mass).map_err(AnalysisError::from)?;
    let s = ScheduleSettings::for_vehicle(params);
    let points = (4 * (settings.schedule_points - 1) + 1).min(crate::schedule::MAX_SCHEDULE_POINTS);
    let curves = settings
        .manifold_alpha_deg
        .iter()
        .map(|&a| trim_manifold(&vehicle, a, s.mach_min, s.mach_max, points))
        .collect::<Result<Vec<_>, _>>()
        .map_err(AnalysisError::from)?;
    let dir = subdir(out, "manifold")?;
    doc.heading(2, "manifold", "Trim manifold");
    doc.paragraph(format!(
        "For each body-axis trim AoA α₀, the curve ρ(h₀) φ(V₀) ᾱ₀ = g in (Mach, altitude) of the design model at {mass} kg, with the full-model elevator and throttle at each point; beyond η = 1 the vehicle cannot hold the point."
    ));
    let mut t = DataTable::new(
        "Trim manifolds: altitude range and the feasible stretch per α₀",
        &[
            "α₀ (deg)",
            "ᾱ₀ (deg)",
            "h at M min (m)",
            "h at M max (m)",
            "feasible Mach",
            "points",
        ],
    );
    let mut csvs = Vec::new();
    for c in &curves {
        let path = dir.join(format!("{}.csv", crate::reports::manifold_stem(c)));
        write_atomic(&path, crate::reports::manifold_csv(c).as_bytes())?;
        csvs.push(path);
        let feasible: Vec<f64> = c
            .points
            .iter()
            .filter(|p| p.in_envelope && p.delta_feasible && p.eta_feasible)
            .map(|p| p.mach)
            .collect();
        let range = match (feasible.first(), feasible.last()) {
            (Some(a), Some(b)) => format!("{a:.2} – {b:.2}"),
            _ => "none".into(),
        };
        t.push(vec![
            Cell::num(c.alpha_deg, 1),
            Cell::num(c.alpha_bar_deg, 4),
            Cell::opt(c.points.first().map(|p| p.altitude_m), 0),
            Cell::opt(c.points.last().map(|p| p.altitude_m), 0),
            Cell::text(range),
            Cell::num(c.points.len() as f64, 0),
        ]);
    }
    doc.table(t);
    #[cfg(feature = "plot")]
    {
        let written = crate::plot::write_figure(
            &crate::reports::manifold_figure(&curves),
            &dir.join("manifolds"),
        )
        .map_err(AnalysisError::from)?;
        doc.figure(
            out,
            &written,
            "Trim manifolds: altitude, elevator and throttle against Mach, one line per α₀; η = 1 dashed.",
        );
        files.extend(written);
    }
    doc.files(out, &csvs);
    files.extend(csvs);
    Ok(())
}

/// One flight of the report with its verification.
struct FlightOutcome {
    scenario: String,
    case: String,
    summary: Summary,
    verification: FlightVerification,
    /// Figure files (PNG and SVG), paper figures then the verification figure.
    figures: Vec<PathBuf>,
    /// Data files.
    data: Vec<PathBuf>,
}

/// Flies every scenario × case on the truth plant (tables), records it and verifies it.
fn fly_all(
    params: &VehicleParams,
    gains: &Gains,
    out: &Path,
    tracker: &Tracker,
) -> Result<Vec<FlightOutcome>, AnalysisError> {
    let jobs: Vec<(&str, &str)> = REPORT_SCENARIOS
        .iter()
        .flat_map(|s| BUILTIN_CASES.iter().map(move |c| (*s, *c)))
        .collect();
    jobs.par_iter()
        .map(|(s, c)| {
            let r = fly_one(params, gains, s, c, out);
            tracker.tick("flights");
            r
        })
        .collect()
}

/// Rows kept of a recorded trajectory (its sample period is the scenario's duration over
/// this, at least the step).
const TRAJECTORY_ROWS: f64 = 10_000.0;
/// Rows kept of the Lyapunov terms along a flight.
const LYAPUNOV_ROWS: f64 = 4_000.0;

fn fly_one(
    params: &VehicleParams,
    gains: &Gains,
    scenario_name: &str,
    case_name: &str,
    out: &Path,
) -> Result<FlightOutcome, AnalysisError> {
    let scenario = Scenario::load(scenario_name, params)?;
    let case = scenario.case(case_name)?;
    let flight = FlightSettings::default();
    let settings = SimulationSettings {
        flight,
        sample_s: Some((scenario.duration_s / TRAJECTORY_ROWS).max(flight.dt_s)),
        record: true,
        criteria: TrackingCriteria::default(),
    };
    settings.validate(scenario.duration_s)?;
    let plant = BuiltinVehicle::new(params, ModelKind::Truth, scenario.start.mass_kg)
        .map_err(AnalysisError::from)?
        .with_truth_aero(TruthAeroSource::Tables);
    let dir = subdir(out, &format!("flights/{scenario_name}/{case_name}"))?;
    let law = build_control_law(params, &scenario, &case, *gains, flight.lever_mode)?;
    let result = simulate(&plant, law, &scenario, case_name, &settings, |_| {})?;
    let mut data = vec![dir.join("trajectory.csv"), dir.join("summary.json")];
    result.trajectory.write_csv(&data[0])?;
    write_json(&result.summary, &data[1])?;
    #[allow(unused_mut)]
    let mut figures = Vec::new();
    #[cfg(feature = "plot")]
    figures.extend(crate::figures::write_paper_figures(
        &result, &scenario, params, &dir,
    )?);

    let n_steps = (scenario.duration_s / flight.dt_s).round().max(1.0);
    let vsettings = VerifyFlightSettings {
        flight,
        tolerance: IncreaseTolerance::default(),
        record_every: (n_steps / LYAPUNOV_ROWS).ceil().max(1.0) as usize,
    };
    let law = build_control_law(params, &scenario, &case, *gains, LeverMode::Reference)?;
    let (verification, samples) =
        verify_flight(&plant, law, &scenario, case_name, &vsettings, |_| {})?;
    let terms = dir.join("lyapunov_terms.csv");
    write_lyapunov_terms_csv(&samples, &terms)?;
    let vjson = dir.join("verification.json");
    write_json(&verification, &vjson)?;
    data.extend([terms, vjson]);
    #[cfg(feature = "plot")]
    figures.extend(crate::verify::figures::write_verification_figure(
        &verification,
        &samples,
        &dir,
    )?);
    Ok(FlightOutcome {
        scenario: scenario_name.into(),
        case: case_name.into(),
        summary: result.summary,
        verification,
        figures,
        data,
    })
}

/// The cause with the largest total rise of W₂ over a flight's increase intervals.
fn dominant_w2_cause(v: &FlightVerification) -> String {
    let mut by: std::collections::BTreeMap<String, f64> = Default::default();
    for i in v
        .increase_intervals
        .iter()
        .filter(|i| i.function == LyapunovFunction::W2)
    {
        *by.entry(i.cause.name().to_string()).or_default() += i.rise;
    }
    by.into_iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(c, _)| c)
        .unwrap_or_else(|| "-".into())
}

/// Caption of a figure file of a flight.
fn flight_caption(stem: &str, scenario: &str, case: &str) -> String {
    let what = match stem {
        "fig4_altitude_vs_distance" => "Fig. 4 — altitude against distance flown",
        "fig5_altitude_mach_throttle" => "Fig. 5 — altitude, Mach and throttle against time",
        "fig6_step_zoom" => "Fig. 6 — zoom on a reference step: altitude, Mach, AoA, elevator",
        "fig7_launch" => "Fig. 7 — the unhealthy launch: AoA, pitch rate, elevator, altitude",
        "lyapunov" => "W₀, W₁, W₂ along the flight (log axes)",
        "lyapunov_verification" => {
            "Lyapunov verification: W on log axes with the increase intervals coloured by cause, the terms of Ẇ₂/W₂ stacked by cause, and the net rate"
        }
        other => other,
    };
    format!("{what}; {scenario}, {case}.")
}

fn flights_section(
    doc: &mut Document,
    _params: &VehicleParams,
    flights: &[FlightOutcome],
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> (usize, usize) {
    doc.heading(
        2,
        "flights",
        "Flights: three scenarios under three model-error cases",
    );
    doc.paragraph(
        "Each scenario flown against the truth model (table-lookup aerodynamics, nonlinear inlet, thrust moment, fuel burn) with the controller's model scaled by the case: nominal, the paper's low-torque and high-torque errors. RK4 at the 0.01 s control period, lever frozen at the reference speed.",
    );
    let mut t = DataTable::new(
        "Flights: completion, tracking at the end, AoA and pitch-rate peaks, fuel",
        &[
            "scenario",
            "case",
            "completed",
            "alt err (m)",
            "Mach err",
            "α min after 1 s (deg)",
            "α max after 1 s (deg)",
            "max |q| after 1 s (deg/s)",
            "fuel (kg)",
            "η sat (%)",
            "AoA sat (%)",
        ],
    );
    for f in flights {
        let s = &f.summary;
        let last = s.segments.last();
        t.push(vec![
            Cell::text(&f.scenario),
            Cell::text(&f.case),
            Cell::text(if s.completed { "yes" } else { "no" }),
            Cell::opt(last.map(|g| g.final_altitude_error_m), 1),
            Cell::opt(last.map(|g| g.final_mach_error), 4),
            Cell::num(s.min_alpha_deg_after_1s, 2),
            Cell::num(s.max_alpha_deg_after_1s, 2),
            Cell::num(s.max_abs_q_deg_s_after_1s, 2),
            Cell::num(s.fuel_used_kg, 1),
            Cell::num(100.0 * s.saturation_fractions.eta, 1),
            Cell::num(100.0 * s.saturation_fractions.alpha, 1),
        ]);
    }
    doc.table(t);
    for scenario in REPORT_SCENARIOS {
        doc.heading(3, &format!("flights-{scenario}"), scenario.to_string());
        for f in flights.iter().filter(|f| f.scenario == scenario) {
            for (stem, of) in by_stem(&f.figures) {
                if stem != "lyapunov_verification" {
                    doc.figure(out, &of, flight_caption(&stem, &f.scenario, &f.case));
                }
            }
            doc.files(out, &f.data[..2]);
        }
    }

    doc.heading(2, "verification", "Verification of Lyapunov decrease");
    doc.paragraph(
        "Along each flight, Ẇ₀, Ẇ₁, Ẇ₂ from one dual-number evaluation are split into the 14 terms of the feedback form; an instant increases when Ẇ > 10⁻³ W /s, and each maximal increasing interval is attributed to its largest positive contribution (saturation losses, input hold, attitude or pitch-rate lag, the reduction to point D, the model error of the truth plant). 'unexplained' would be the decomposition's residual: a bug or a term it does not know.",
    );
    let mut t = DataTable::new(
        "Verification along the flights",
        &[
            "scenario",
            "case",
            "outcome",
            "W₀ increasing (% time)",
            "W₁ increasing (% time)",
            "W₂ increasing (% time)",
            "W₂ intervals",
            "W₂ main cause",
            "AD vs ΔW (rel)",
            "decomposition residual",
        ],
    );
    let mut completed = 0;
    let mut unexplained = 0;
    for f in flights {
        let v = &f.verification;
        completed += usize::from(f.summary.completed);
        unexplained += usize::from(v.first_unexplained().is_some());
        let w2_intervals = v
            .increase_intervals
            .iter()
            .filter(|i| i.function == LyapunovFunction::W2)
            .count();
        let outcome = serde_json::to_value(v.outcome)
            .ok()
            .and_then(|x| x.as_str().map(str::to_string))
            .unwrap_or_default();
        t.push(vec![
            Cell::text(&f.scenario),
            Cell::text(&f.case),
            Cell::text(outcome),
            Cell::num(100.0 * v.fraction_of_time_increasing.w0, 1),
            Cell::num(100.0 * v.fraction_of_time_increasing.w1, 1),
            Cell::num(100.0 * v.fraction_of_time_increasing.w2, 1),
            Cell::num(w2_intervals as f64, 0),
            Cell::text(dominant_w2_cause(v)),
            Cell::sci(v.max_ad_fd_rel_error, 2),
            Cell::sci(v.max_decomposition_residual, 2),
        ]);
    }
    doc.table(t);
    for f in flights {
        let of: Vec<PathBuf> = by_stem(&f.figures)
            .into_iter()
            .filter(|(s, _)| s == "lyapunov_verification")
            .flat_map(|(_, v)| v)
            .collect();
        if f.case == "nominal" || f.scenario == "unhealthy-launch" {
            doc.figure(
                out,
                &of,
                flight_caption("lyapunov_verification", &f.scenario, &f.case),
            );
        }
        files.extend(f.data.iter().cloned());
        files.extend(f.figures.iter().cloned());
    }
    (completed, unexplained)
}

/// A region check at one schedule point.
struct RegionRow {
    mass_kg: f64,
    mach: f64,
    altitude_m: f64,
    result: Result<RegionResult, String>,
}

#[allow(clippy::too_many_arguments)]
fn regions_section(
    doc: &mut Document,
    params: &VehicleParams,
    gains: &Gains,
    settings: &ReportSettings,
    points: &[SchedulePoint],
    out: &Path,
    files: &mut Vec<PathBuf>,
    tracker: &Tracker,
) -> Result<Vec<RegionRow>, AnalysisError> {
    let case = builtin_case("nominal").expect("built in");
    let rs = RegionSettings {
        samples: settings.region_samples,
        threads: settings.threads,
        ..RegionSettings::default()
    };
    rs.validate()?;
    let dir = subdir(out, "regions")?;
    let region_problem = |altitude_m: f64, mach: f64, mass_kg: f64| {
        let point = crate::OperatingPoint {
            altitude_m,
            mach,
            mass_kg,
        };
        crate::verify::RegionProblem::new(point, *gains)
            .with_case("nominal", case)
            .with_settings(rs)
    };
    let mut rows: Vec<RegionRow> = Vec::new();
    // The samples of the checked point nearest Mach 5 at the first mass are kept for the
    // samples file and the slices (the first such point on a tie).
    let mut picked: Option<(usize, RegionResult, Vec<crate::verify::RegionPoint>)> = None;
    let distance = |mach: f64| (mach - 5.0).abs();
    for p in points.iter().filter(|p| p.model == ModelKind::Design) {
        let result = if p.feasible {
            verify_region(params, &region_problem(p.altitude_m, p.mach, p.mass_kg))
                .map(|(r, samples)| {
                    let nearer = picked
                        .as_ref()
                        .is_none_or(|(i, _, _)| distance(p.mach) < distance(rows[*i].mach));
                    if p.mass_kg == settings.masses_kg[0] && nearer {
                        picked = Some((rows.len(), r.clone(), samples));
                    }
                    r
                })
                .map_err(|e| e.to_string())
        } else {
            Err(format!("no feasible trim ({})", p.violations.join("; ")))
        };
        tracker.tick("regions");
        rows.push(RegionRow {
            mass_kg: p.mass_kg,
            mach: p.mach,
            altitude_m: p.altitude_m,
            result,
        });
    }
    let results: Vec<&RegionResult> = rows.iter().filter_map(|r| r.result.as_ref().ok()).collect();
    let json = dir.join("regions.json");
    write_json(&results, &json)?;
    files.push(json.clone());

    doc.heading(
        2,
        "regions",
        "Lyapunov decrease over regions, per schedule point",
    );
    let b = rs.half_widths;
    doc.paragraph(format!(
        "At every design-model schedule point with a feasible trim: {} Owen-scrambled Sobol samples of the box h ± {} m, V ± {} m/s, γ_D ± {}°, θ − θ_c ± {}°, q − q_c ± {}°/s around the reference, the inputs at the law's fixed point, Ẇ₂ along the full flow (11) of the design model; the worst sample refined by a compass search. This is sampling evidence, not a proof. level c is the largest c such that no violation was found in {{W₂ < c}} inside the box.",
        rs.samples, b.altitude_m, b.speed_mps, b.gamma_deg, b.theta_deg, b.q_deg_s
    ));
    let mut t = DataTable::new(
        "Region checks along the schedule",
        &[
            "mass (kg)",
            "Mach",
            "h (m)",
            "outcome",
            "violations (%)",
            "worst Ẇ₂",
            "worst W₂",
            "cause of the worst",
            "level c",
            "bounded by",
        ],
    );
    for r in &rows {
        let mut cells = vec![
            Cell::num(r.mass_kg, 0),
            Cell::num(r.mach, 2),
            Cell::num(r.altitude_m, 0),
        ];
        match &r.result {
            Ok(x) => cells.extend([
                Cell::text(match x.outcome {
                    crate::verify::RegionOutcome::Violated => "violated",
                    crate::verify::RegionOutcome::NoViolationFound => "no violation found",
                }),
                Cell::num(100.0 * x.violation_fraction, 2),
                Cell::sci(x.worst.w2_dot, 3),
                Cell::sci(x.worst.w2, 3),
                Cell::text(x.worst.cause.map_or("-", |c| c.name())),
                Cell::opt(x.level_set_c, 3),
                Cell::text(&x.level_set_bound),
            ]),
            Err(e) => cells.push(Cell::text(format!("not checked: {e}"))),
        }
        t.push(cells);
    }
    doc.table(t);

    // Samples and slices at the point nearest Mach 5 at the first mass.
    if let Some((i, result, samples)) = picked {
        let r = &rows[i];
        let csv = dir.join("samples.csv");
        write_samples_csv(&samples, &csv)?;
        files.push(csv.clone());
        #[cfg(feature = "plot")]
        {
            let slices = crate::verify::region_slices(
                params,
                &region_problem(r.altitude_m, r.mach, r.mass_kg),
                SLICE_GRID,
            )?;
            let written = crate::verify::figures::write_region_figures(&result, &slices, &dir)?;
            for (stem, of) in by_stem(&written) {
                let plane = if stem.ends_with("gamma") {
                    "altitude × flight-path angle of D (V = V₀)"
                } else {
                    "altitude × speed (γ_D = 0)"
                };
                doc.figure(
                    out,
                    &of,
                    format!(
                        "Ẇ₂ on the {plane} slice of the box at Mach {:.2}, {:.0} m, {:.0} kg ({SLICE_GRID}×{SLICE_GRID} grid, θ = θ_c, q = q_c): coloured by decay class, violations red, the level set W₂ = c drawn.",
                        r.mach, r.altitude_m, r.mass_kg
                    ),
                );
            }
            files.extend(written);
        }
        #[cfg(not(feature = "plot"))]
        let _ = (result, r);
        doc.files(out, &[json, csv]);
    }
    tracker.tick("regions");
    Ok(rows)
}

/// Grid of the region slices.
#[cfg(feature = "plot")]
const SLICE_GRID: usize = 81;

#[allow(clippy::too_many_arguments)]
fn tune_section(
    doc: &mut Document,
    params: &VehicleParams,
    gains: &Gains,
    settings: &ReportSettings,
    tune_settings: &TuneSettings,
    out: &Path,
    files: &mut Vec<PathBuf>,
    tracker: &Tracker,
) -> Result<String, AnalysisError> {
    let result: TuneResult = tune(params, gains, &Targets::default(), tune_settings, |_| {})?;
    tracker.tick("tuning");
    let dir = subdir(out, "tune")?;
    let status = serde_json::to_value(&result.status)
        .ok()
        .and_then(|v| v.get("kind").and_then(|k| k.as_str().map(str::to_string)))
        .unwrap_or_default();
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
    let feasible = !matches!(
        result.status,
        TuneStatus::Infeasible { .. } | TuneStatus::QpFailed { .. }
    );
    let json = dir.join("tune.json");
    let validation = if feasible {
        let scenarios: Vec<&str> = settings
            .validation_scenarios
            .iter()
            .map(String::as_str)
            .collect();
        Some(Validation {
            default: validate_gains(
                params,
                &result.start_gains,
                &scenarios,
                &VALIDATION_CASES,
                tune_settings.window_s,
            )?,
            tuned: validate_gains(
                params,
                &result.gains,
                &scenarios,
                &VALIDATION_CASES,
                tune_settings.window_s,
            )?,
            region: region_comparison(
                params,
                &result.start_gains,
                &result.gains,
                &tune_settings.scenarios,
            )?,
        })
    } else {
        None
    };
    tracker.tick("validation");
    #[derive(Serialize)]
    struct TuneJson<'a> {
        result: &'a TuneResult,
        validation: &'a Option<Validation>,
    }
    write_json(
        &TuneJson {
            result: &result,
            validation: &validation,
        },
        &json,
    )?;
    files.push(json.clone());
    let mut data = vec![json];
    if let TuneStatus::Infeasible { family, condition } = &result.status {
        doc.paragraph(format!(
            "The {} constraint cannot be met: {condition}. No tuned gains.",
            family.name()
        ));
        return Ok(status);
    }
    if feasible {
        let toml = dir.join("gains-tuned.toml");
        write_atomic(
            &toml,
            format!(
                "# Gains tuned by `waverider report` ({} iterations, status {status}).\n{}",
                result.iterations,
                result.gains.to_toml_string()
            )
            .as_bytes(),
        )?;
        files.push(toml.clone());
        data.push(toml);
    }
    let mut t = DataTable::new(
        "The tuned variables: given and tuned values",
        &["variable", "given", "tuned", "ratio"],
    );
    for (name, start, tuned) in &result.variables {
        t.push(vec![
            Cell::text(name),
            Cell::sig(*start, 4),
            Cell::sig(*tuned, 4),
            Cell::num(tuned / start, 3),
        ]);
    }
    doc.table(t);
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
        let mut t = DataTable::new(
            "Given versus tuned gains on the validation flights (truth model)",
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
            "Region check (sampled) with the given and the tuned gains",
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
    #[cfg(feature = "plot")]
    if feasible {
        let written = crate::tune::figures::write_tune_figures(params, &result, &dir)?;
        for (stem, of) in by_stem(&written) {
            let caption = match stem.as_str() {
                "tune_launch" => "The unhealthy launch with the given and the tuned gains: AoA and pitch rate with the limits.",
                "tune_altitude_step" => "The altitude step with the given and the tuned gains.",
                "tune_history" => "Tuning history: merit, worst constraint violation and trust radius per iteration.",
                _ => "Tuning figure.",
            };
            doc.figure(out, &of, caption);
        }
        files.extend(written);
    }
    doc.files(out, &data);
    Ok(status)
}

fn campaign_section(
    doc: &mut Document,
    params: &VehicleParams,
    gains: &Gains,
    settings: &ReportSettings,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<CampaignSummary, AnalysisError> {
    let scenario = Scenario::load("unhealthy-launch", params)?;
    let campaign = Campaign::default();
    let indices: Vec<usize> = (0..settings.campaign_runs).collect();
    let plant = waverider_model::TruthVehicle::new(params, scenario.start.mass_kg)?;
    let problem = CampaignProblem {
        params,
        plant: &plant,
        law: &crate::flight::PaperLaw::new(*gains),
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
    let summary = summarise(&runs);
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
        let name = if unit.is_empty() {
            name.to_string()
        } else {
            format!("{name} ({unit})")
        };
        t.push(vec![
            Cell::text(name),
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
    #[cfg(feature = "plot")]
    {
        let written =
            crate::montecarlo::write_campaign_figures(&runs, &traces, &scenario.name, &dir)?;
        for (stem, of) in by_stem(&written) {
            let caption = match stem.as_str() {
                "montecarlo_bands" => "Percentile bands (5–95 %, median) of altitude, Mach and AoA over time across the runs.",
                "montecarlo_histogram_q" => "Histogram of the largest pitch rate |q| of each run.",
                "montecarlo_histogram_altitude" => "Histogram of the final altitude error |h − h₀| of each run.",
                _ => "Campaign figure.",
            };
            doc.figure(out, &of, caption);
        }
        files.extend(written);
    }
    #[cfg(not(feature = "plot"))]
    let _ = traces;
    doc.files(out, &[csv, json]);
    Ok(summary)
}

/// Points of each campaign trace (for the percentile bands).
const CAMPAIGN_BAND_POINTS: usize = 100;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slugs_are_file_names() {
        assert_eq!(slug("Trim, lever (SP ω_n)"), "trim_lever_sp_n");
        assert!(slug(&"x".repeat(100)).len() <= 40);
    }

    #[test]
    fn bad_settings_are_refused_before_anything_is_written() {
        let params = VehicleParams::default_vehicle();
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("never");
        for bad in [
            ReportSettings {
                campaign_runs: 0,
                ..ReportSettings::quick(&params)
            },
            ReportSettings {
                threads: Some(0),
                ..ReportSettings::quick(&params)
            },
            ReportSettings {
                schedule_points: 1,
                ..ReportSettings::quick(&params)
            },
        ] {
            let e = build_report(&params, &Gains::default(), "default", &bad, &out, &|_| {})
                .unwrap_err();
            assert!(matches!(e, AnalysisError::InvalidInput { .. }), "{e}");
            assert!(!out.exists());
        }
    }
}
