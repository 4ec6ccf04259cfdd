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
//! This file chooses the settings, runs the sections in order and writes the page; each
//! section of the page lives in its own file: [`overview`] (the findings and timings),
//! [`schedule`], [`manifold`], [`flights`] (flying every scenario × case and the flights
//! section), [`verification`] (Lyapunov decrease along those flights), [`regions`],
//! [`tune`] and [`campaign`].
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

pub mod campaign;
pub mod flights;
pub mod laws;
pub mod manifold;
pub mod overview;
pub mod regions;
pub mod schedule;
pub mod tune;
pub mod verification;

use crate::document::{self, Document};
use crate::error::ReportError;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;
use waverider_analysis::output::{write_atomic, write_json};
use waverider_analysis::scenario::BUILTIN_CASES;
use waverider_analysis::schedule::ScheduleSettings;
use waverider_analysis::tune::TuneSettings;
use waverider_analysis::AnalysisError;
use waverider_design::Gains;
use waverider_model::VehicleParams;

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
            validation_scenarios: waverider_analysis::tune::VALIDATION_SCENARIOS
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
    /// Points where the integral law's W_I was found increasing (of those checked for it).
    pub regions_integral_violated: usize,
    /// Tuning status (`converged`, …).
    pub tune_status: String,
    /// Campaign success rate and its 95 % Wilson interval.
    pub campaign_success: (f64, f64, f64),
}

/// Counts tasks for the progress callback.
pub(crate) struct Tracker<'a> {
    done: AtomicUsize,
    total: usize,
    callback: &'a (dyn Fn(&ReportProgress) + Sync),
}

impl Tracker<'_> {
    pub(crate) fn tick(&self, stage: &'static str) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        (self.callback)(&ReportProgress {
            stage,
            done,
            total: self.total,
        });
    }
}

/// The directory `out/<sub>`, created.
/// What the report's sections are about: the vehicle file, the gains and the settings.
#[derive(Clone, Copy)]
pub(crate) struct Design<'a> {
    pub(crate) params: &'a VehicleParams,
    pub(crate) gains: &'a Gains,
    pub(crate) settings: &'a ReportSettings,
}

pub(crate) fn subdir(out: &Path, sub: &str) -> Result<PathBuf, AnalysisError> {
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
) -> Result<ReportIndex, ReportError> {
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
        // schedule, manifold, 9 flights, the integral law, region points + slices, tune,
        // validation, campaign, writing.
        total: 2 + REPORT_SCENARIOS.len() * BUILTIN_CASES.len() + 1 + region_points + 1 + 2 + 1 + 1,
        callback: progress,
    };
    let mut timings = Vec::new();
    let mut files = Vec::new();
    let mut body = Document::default();
    let mut time =
        |name: &str, t0: Instant| timings.push((name.to_string(), t0.elapsed().as_secs_f64()));

    let t0 = Instant::now();
    let points = schedule::section(
        &mut body,
        params,
        &schedule_settings,
        gains,
        out,
        &mut files,
    )?;
    tracker.tick("schedule");
    time("schedule", t0);

    let t0 = Instant::now();
    manifold::section(&mut body, params, settings, out, &mut files)?;
    tracker.tick("manifold");
    time("manifold", t0);

    let t0 = Instant::now();
    let flights = waverider_analysis::parallel::on_threads(settings.threads, || {
        flights::fly_all(params, gains, out, &tracker)
    })??;
    flights::section(&mut body, &flights, out);
    let (completed, unexplained) = verification::section(&mut body, &flights, out, &mut files);
    time("flights and their verification", t0);

    let t0 = Instant::now();
    waverider_analysis::parallel::on_threads(settings.threads, || {
        laws::section(
            &mut body,
            params,
            gains,
            &flights,
            (waverider_lqr::NAME, &waverider_lqr::LqrDesign::default()),
            out,
            &mut files,
        )
    })??;
    tracker.tick("integral law and LQR");
    time("the integral law and the LQR beside the paper's", t0);

    let t0 = Instant::now();
    let design = Design {
        params,
        gains,
        settings,
    };
    let regions = regions::section(&mut body, &design, &points, out, &mut files, &tracker)?;
    time("region checks", t0);

    let t0 = Instant::now();
    let tune_status = tune::section(
        &mut body,
        &design,
        &tune_settings,
        out,
        &mut files,
        &tracker,
    )?;
    time("tuning and validation", t0);

    let t0 = Instant::now();
    let summary = campaign::section(&mut body, params, gains, settings, out, &mut files)?;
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
                    .is_ok_and(|r| r.outcome == waverider_analysis::verify::RegionOutcome::Violated)
            })
            .count(),
        regions_integral_violated: regions
            .iter()
            .filter(|r| {
                r.integral
                    .as_ref()
                    .is_ok_and(|r| r.outcome == waverider_analysis::verify::RegionOutcome::Violated)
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
    overview::section(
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
                write_atomic(&path, t.to_csv()?.as_bytes())?;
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
    let html = doc.to_html()?;
    write_atomic(&html_path, html.as_bytes())?;
    tracker.tick("writing");
    Ok(index)
}

/// `Title Of Thing (x)` → `title_of_thing_x`, at most 40 characters.
pub(crate) fn slug(text: &str) -> String {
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
            assert!(
                matches!(e, ReportError::Analysis(AnalysisError::InvalidInput { .. })),
                "{e}"
            );
            assert!(e.is_bad_input());
            assert!(!out.exists());
        }
    }
}
