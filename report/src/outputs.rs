//! The files of one command's `--out DIR` (data and figures), written the same way for the
//! CLI and the Python package. Each file is written whole ([`waverider_analysis::atomic`]);
//! every path is pushed onto `written` as soon as it exists, so that a caller that is
//! interrupted between two files knows which ones to keep or remove. A stop asked for
//! ([`waverider_analysis::interrupt`]) is honoured between files.

use crate::error::ReportError;
use crate::figures;
use std::path::{Path, PathBuf};
use waverider_analysis::flight::{LyapunovSample, SimulationResult};
use waverider_analysis::interrupt;
use waverider_analysis::output::{write_json, write_json_compact};
use waverider_analysis::scenario::Scenario;
use waverider_analysis::verify::certify::{Certificate, CertifyProblem};
use waverider_analysis::verify::flight::write_lyapunov_terms_csv;
use waverider_analysis::verify::FlightVerification;
use waverider_analysis::verify::{write_samples_csv, RegionPoint, RegionProblem, RegionResult};
use waverider_analysis::AnalysisError;
use waverider_model::VehicleParams;

/// Grid of the region and certificate slice figures (points per axis).
pub const SLICE_GRID: usize = 81;

/// Creates `dir` (and its parents) for a command's files.
pub fn create_out_dir(dir: &Path) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|e| {
        ReportError::from(AnalysisError::Io {
            path: format!("the output directory {}", dir.display()),
            source: e,
        })
    })
}

fn push_figures(written: &mut Vec<PathBuf>, figs: &[crate::WrittenFigure]) {
    written.extend(figures::paths(figs));
}

/// `simulate --out`: trajectory.csv, summary.json and the paper's figures.
pub fn simulation_files(
    result: &SimulationResult,
    scenario: &Scenario,
    params: &VehicleParams,
    dir: &Path,
    written: &mut Vec<PathBuf>,
) -> Result<(), ReportError> {
    interrupt::check()?;
    let csv = dir.join("trajectory.csv");
    result.trajectory.write_csv(&csv)?;
    written.push(csv);
    interrupt::check()?;
    let json = dir.join("summary.json");
    write_json(&result.summary, &json)?;
    written.push(json);
    interrupt::check()?;
    let figs = figures::paper::write_paper_figures(result, scenario, params, dir)?;
    push_figures(written, &figs);
    Ok(())
}

/// `verify flight --out`: lyapunov_terms.csv, verification.json and the figure.
pub fn verification_files(
    result: &FlightVerification,
    samples: &[LyapunovSample],
    dir: &Path,
    written: &mut Vec<PathBuf>,
) -> Result<(), ReportError> {
    interrupt::check()?;
    let csv = dir.join("lyapunov_terms.csv");
    write_lyapunov_terms_csv(samples, &csv)?;
    written.push(csv);
    interrupt::check()?;
    let json = dir.join("verification.json");
    write_json(result, &json)?;
    written.push(json);
    interrupt::check()?;
    let fig = figures::verify::write_verification_figure(result, samples, dir)?;
    written.extend(fig.paths().map(Path::to_path_buf));
    Ok(())
}

/// `verify flight --out` for a law with its own rate (no paper structure):
/// `lyapunov_rate.csv` (t, segment, W, Ẇ, h, Mach, saturated), `verification.json` and the
/// figure `lyapunov_verification` (W on a log axis and Ẇ, the intervals of increase
/// shaded).
pub fn rate_verification_files(
    result: &waverider_analysis::verify::flight_rate::RateVerification,
    samples: &[waverider_analysis::verify::flight_rate::RateSample],
    dir: &Path,
    written: &mut Vec<PathBuf>,
) -> Result<(), ReportError> {
    use waverider_plot::{Band, Figure, LineStyle, Panel, Rgb, Series, YScale};
    interrupt::check()?;
    let csv = dir.join("lyapunov_rate.csv");
    waverider_analysis::output::write_csv(
        &csv,
        &[
            "t_s",
            "segment",
            "w",
            "w_dot",
            "altitude_m",
            "mach",
            "saturated",
        ],
        samples.iter().map(|s| {
            vec![
                s.t_s,
                s.segment as f64,
                s.w,
                s.w_dot,
                s.altitude_m,
                s.mach,
                f64::from(u8::from(s.saturated)),
            ]
        }),
    )?;
    written.push(csv);
    interrupt::check()?;
    let json = dir.join("verification.json");
    write_json(result, &json)?;
    written.push(json);
    interrupt::check()?;
    let t: Vec<f64> = samples.iter().map(|s| s.t_s).collect();
    let bands: Vec<Band> = result
        .increase_intervals
        .iter()
        .map(|i| Band {
            x_start: i.start_s,
            x_end: i.end_s.max(i.start_s + result.dt_s),
            label: "W increases".into(),
            color: Rgb::RED,
        })
        .collect();
    let fig = Figure {
        title: format!(
            "{} along {} ({} law, {} plant): {}",
            result.function,
            result.scenario,
            result.law,
            result.plant,
            match result.outcome {
                waverider_analysis::verify::flight_rate::RateOutcome::Decreasing => "decreasing",
                waverider_analysis::verify::flight_rate::RateOutcome::Increases =>
                    "increases shaded",
            }
        ),
        x_label: "t [s]".into(),
        panels: vec![
            Panel {
                y_scale: YScale::Log10,
                bands: bands.clone(),
                ..Panel::new(
                    result.function.clone(),
                    vec![Series {
                        label: "W".into(),
                        x: t.clone(),
                        y: samples.iter().map(|s| s.w).collect(),
                        style: LineStyle::Solid,
                    }],
                )
            },
            Panel {
                bands,
                ..Panel::new(
                    "dW/dt (the law's exact rate)",
                    vec![Series {
                        label: "dW/dt".into(),
                        x: t,
                        y: samples.iter().map(|s| s.w_dot).collect(),
                        style: LineStyle::Solid,
                    }],
                )
            },
        ],
        width_px: 1200,
        height_px: 800,
    };
    let fig = figures::write_figure(&fig, &dir.join("lyapunov_verification"))?;
    written.extend(fig.paths().map(Path::to_path_buf));
    Ok(())
}

/// `verify region --out`: samples.csv, region.json and the slice figures.
pub fn region_files(
    params: &VehicleParams,
    problem: &RegionProblem,
    result: &RegionResult,
    points: &[RegionPoint],
    dir: &Path,
    written: &mut Vec<PathBuf>,
) -> Result<(), ReportError> {
    interrupt::check()?;
    let csv = dir.join("samples.csv");
    write_samples_csv(points, &csv)?;
    written.push(csv);
    interrupt::check()?;
    let json = dir.join("region.json");
    write_json(result, &json)?;
    written.push(json);
    interrupt::check()?;
    let slices = problem.slices(params, SLICE_GRID)?;
    interrupt::check()?;
    let figs = figures::verify::write_region_figures(result, &slices, dir)?;
    push_figures(written, &figs);
    Ok(())
}

/// `verify certify --out`: certificate.json (compact) and the certificate figures: the
/// slices through the centre, zoomed to where the shell's leaves are, with the level sets of
/// the certified function `W₂ + τ C`.
pub fn certificate_files(
    params: &VehicleParams,
    problem: &CertifyProblem,
    cert: &Certificate,
    dir: &Path,
    written: &mut Vec<PathBuf>,
) -> Result<(), ReportError> {
    use figures::verify::{write_certificate_figures, CertificateZoom};
    interrupt::check()?;
    let path = dir.join("certificate.json");
    write_json_compact(cert, &path)?;
    written.push(path);
    interrupt::check()?;
    let zoom = CertificateZoom::of(cert);
    let mut slices = problem
        .spec()
        .clone()
        .with_settings(zoom.region(&problem.spec().region))
        .slices(params, SLICE_GRID)?;
    problem.certified_function_slices(&mut slices);
    interrupt::check()?;
    let figs = write_certificate_figures(cert, &slices, &zoom, dir)?;
    push_figures(written, &figs);
    Ok(())
}

/// The document of a tuning (`tune --json`, `tune.json`): the result flattened, the
/// validation beside it, the files written.
#[derive(Debug, serde::Serialize)]
pub struct TuneDocument<'a> {
    /// The tuning.
    #[serde(flatten)]
    pub result: &'a waverider_analysis::tune::TuneResult,
    /// The validation flights and the region comparison, when the tuning has gains.
    pub validation: &'a Option<waverider_analysis::tune::Validation>,
    /// The files written (empty inside `tune.json` itself).
    pub files: Vec<String>,
}

/// `tune --write FILE --out DIR` (and the report's `tune/`): the tuned gains file at
/// `gains_path` (when the tuning has gains; its header names `tool`), then tune.json and,
/// with gains, the tuning figures under `dir`, which are returned for a caller that shows
/// them.
pub fn tune_files(
    outcome: &waverider_analysis::tune::TunedAndValidated,
    tool: &str,
    gains_path: Option<&Path>,
    dir: Option<&Path>,
    written: &mut Vec<PathBuf>,
) -> Result<Vec<crate::WrittenFigure>, ReportError> {
    interrupt::check()?;
    if let (Some(path), Some(text)) = (gains_path, outcome.gains_file(tool)) {
        waverider_analysis::output::write_atomic(path, text.as_bytes())?;
        written.push(path.to_path_buf());
    }
    let Some(dir) = dir else {
        return Ok(Vec::new());
    };
    interrupt::check()?;
    let json = dir.join("tune.json");
    write_json(
        &TuneDocument {
            result: &outcome.result,
            validation: &outcome.validation,
            files: Vec::new(),
        },
        &json,
    )?;
    written.push(json);
    if !outcome.result.status.has_gains() {
        return Ok(Vec::new());
    }
    interrupt::check()?;
    let figs = figures::tune::write_tune_figures(&outcome.figure_flights, &outcome.result, dir)?;
    push_figures(written, &figs);
    Ok(figs)
}

/// The document of a campaign (`montecarlo --json`): the scenario, the runs summarised, the
/// seed, the shard, the summary, the replay commands and the files written.
#[derive(Debug, serde::Serialize)]
pub struct CampaignDocument<'a> {
    /// The scenario as named.
    pub scenario: &'a str,
    /// Runs summarised.
    pub runs: usize,
    /// The campaign seed.
    pub seed: u64,
    /// The shard flown.
    pub shard: Option<(usize, usize)>,
    /// The summary.
    pub summary: &'a waverider_analysis::montecarlo::CampaignSummary,
    /// Commands that replay the worst runs.
    pub replay: &'a [String],
    /// The files written.
    pub files: Vec<String>,
}

impl<'a> CampaignDocument<'a> {
    /// The document of `outcome` with the files written (`files`).
    pub fn of(
        outcome: &'a waverider_analysis::montecarlo::CampaignOutcome,
        files: Vec<String>,
    ) -> Self {
        CampaignDocument {
            scenario: &outcome.meta.scenario,
            runs: outcome.summary.runs,
            seed: outcome.meta.seed,
            shard: outcome.shard,
            summary: &outcome.summary,
            replay: &outcome.replay,
            files,
        }
    }
}

/// A campaign directory's files: those the campaign wrote (runs.csv, the replay
/// scenarios, summary.json), then its figures (distributions, percentile bands).
pub fn campaign_files(
    outcome: &waverider_analysis::montecarlo::CampaignOutcome,
    written: &mut Vec<PathBuf>,
) -> Result<(), ReportError> {
    let Some(dir) = &outcome.dir else {
        return Ok(());
    };
    written.extend(outcome.files.iter().cloned());
    interrupt::check()?;
    let figs = figures::campaign::write_campaign_figures(
        &outcome.histograms,
        outcome.summary.runs,
        &outcome.traces,
        &outcome.meta.scenario,
        dir,
    )?;
    push_figures(written, &figs);
    Ok(())
}

/// The document of `schedule` (`--json`, `schedule.json`): the settings, the points, the
/// files written.
#[derive(Debug, serde::Serialize)]
pub struct ScheduleDocument<'a> {
    /// The settings flown.
    pub settings: &'a waverider_analysis::schedule::ScheduleSettings,
    /// Trim, lever, modes and zeros at each point.
    pub points: &'a [waverider_analysis::schedule::SchedulePoint],
    /// The files written (empty inside `schedule.json` itself).
    pub files: Vec<String>,
    /// `schedule --closed-loop`: both laws' closed loops at the design-model points.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closed_loop: Option<&'a [waverider_analysis::closed_loop::ClosedLoopPoint]>,
}

/// `schedule --out`: schedule.csv, schedule.json and the schedule figures.
pub fn schedule_files(
    params: &VehicleParams,
    settings: &waverider_analysis::schedule::ScheduleSettings,
    points: &[waverider_analysis::schedule::SchedulePoint],
    dir: &Path,
    written: &mut Vec<PathBuf>,
) -> Result<(), ReportError> {
    interrupt::check()?;
    let csv = dir.join("schedule.csv");
    waverider_analysis::schedule::write_schedule_csv(points, &csv)?;
    written.push(csv);
    interrupt::check()?;
    let json = dir.join("schedule.json");
    write_json(
        &ScheduleDocument {
            settings,
            points,
            files: Vec::new(),
            closed_loop: None,
        },
        &json,
    )?;
    written.push(json);
    interrupt::check()?;
    let figs = figures::schedule::write_schedule_figures(points, params, dir)?;
    push_figures(written, &figs);
    Ok(())
}
