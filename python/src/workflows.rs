//! The workflows over many flights or points: the schedule, tuning, campaigns, the report.
//! Settings are the library's serde structures as dicts (`schedule_settings`,
//! `tune_settings` give the defaults to adjust).

use crate::errors::{guard, Failure};
use crate::files::{law_kind, params_of, Gains, Vehicle};
use crate::run::detached;
use crate::verify::from_py;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use waverider_analysis::flight::{LawChoice, LawDesign};
use waverider_analysis::montecarlo::{
    check_runs, parse_shard, Campaign, CampaignOutcome, CampaignOutput, CampaignRequest,
};
use waverider_analysis::schedule::{schedule as schedule_points, ScheduleSettings};
use waverider_analysis::tune::{
    Iteration, LawTuningProblem, Targets, TunableLaw, TuneSettings, TuningProblem,
    VALIDATION_SCENARIOS,
};
use waverider_analysis::AnalysisError;
use waverider_design::{LawKind, LeverMode};
use waverider_lqr::LqrDesign;
use waverider_report::outputs::{
    campaign_files, create_out_dir, schedule_files, tune_files, CampaignDocument, ScheduleDocument,
    TuneDocument,
};
use waverider_report::{build_report, ReportSettings};

/// `schedule`'s default settings for the vehicle (Mach range, points, masses, models).
#[pyfunction]
#[pyo3(signature = (vehicle = None))]
pub fn schedule_settings<'py>(
    py: Python<'py>,
    vehicle: Option<&Vehicle>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        Ok(pythonize::pythonize(
            py,
            &ScheduleSettings::for_vehicle(params_of(vehicle)),
        )?)
    })
}

/// Trim, lever, modes and zeros along the reference schedule (`waverider schedule`):
/// returns `(document, files)` with `schedule --json`'s document.
#[pyfunction]
#[pyo3(signature = (settings, out = None, vehicle = None, progress = None))]
pub fn schedule<'py>(
    py: Python<'py>,
    settings: &Bound<'py, PyAny>,
    out: Option<PathBuf>,
    vehicle: Option<&Vehicle>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyAny>, Vec<String>)> {
    let params = params_of(vehicle);
    let settings: ScheduleSettings = guard(|| {
        let s: ScheduleSettings = from_py("schedule settings", settings)?;
        s.validate(params)?;
        Ok(s)
    })?;
    let ((settings, points), files) = detached(py, progress, out.as_deref(), |report, written| {
        report(0.0, 1.0);
        let points = schedule_points(params, &settings)?;
        if let Some(dir) = &out {
            create_out_dir(dir)?;
            written.record(|paths| schedule_files(params, &settings, &points, dir, paths))?;
        }
        report(1.0, 1.0);
        Ok((settings, points))
    })?;
    let doc = ScheduleDocument {
        settings: &settings,
        points: &points,
        files: files.clone(),
        closed_loop: None,
    };
    Ok((
        pythonize::pythonize(py, &doc).map_err(Failure::from)?,
        files,
    ))
}

/// `tune`'s default settings for the vehicle (AoA and pitch-rate limits, margin, window,
/// scenarios, cases, masses, iterations).
#[pyfunction]
#[pyo3(signature = (vehicle = None))]
pub fn tune_settings<'py>(
    py: Python<'py>,
    vehicle: Option<&Vehicle>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        Ok(pythonize::pythonize(
            py,
            &TuneSettings::for_vehicle(params_of(vehicle)),
        )?)
    })
}

/// Tunes the gains of the law `gains` selects (the paper's, the integral law with its own
/// gains among the free variables, or the LQR's weights) by sequential convex programming under the AoA and
/// pitch-rate limits, then validates them (`waverider tune`). Returns `(document, tuned_gains_toml,
/// files)`: `tune --json`'s document, the tuned gains file's text (`None` without gains),
/// and the files written (`write`, then tune.json and the figures under `out`).
///
/// Keyword options (`**options`): `targets` (a targets file), `write` (the tuned gains
/// file), `out` (a directory).
#[pyfunction]
#[pyo3(signature = (settings, *, gains = None, vehicle = None, progress = None, **options))]
pub fn tune<'py>(
    py: Python<'py>,
    settings: &Bound<'py, PyAny>,
    gains: Option<&Gains>,
    vehicle: Option<&Vehicle>,
    progress: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyAny>, Option<String>, Vec<String>)> {
    let params = params_of(vehicle);
    let TuneOptions {
        targets,
        write,
        out,
    } = guard(|| crate::verify::options_of("tune options", options))?;
    // The law the gains select: the paper's, the integral law with its own gains free, or
    // the LQR with its weights.
    let file = gains.map(|g| g.file).unwrap_or_default();
    let lqr = (file.law == LawKind::Lqr).then(|| LqrDesign {
        weights: gains.map(|g| g.lqr).unwrap_or_default(),
    });
    let (settings, targets): (TuneSettings, Targets) = guard(|| {
        let s: TuneSettings = from_py("tune settings", settings)?;
        s.validate()?;
        let t = match (&targets, &lqr) {
            (Some(path), _) => Targets::from_file(path)?,
            (None, Some(d)) => Targets::all_free(d),
            (None, None) => Targets::for_law(file.law),
        };
        match &lqr {
            Some(d) => t.validate_names(&d.parameter_names())?,
            None => t.validate_for(file.law)?,
        }
        Ok((s, t))
    })?;
    let out_dir = out.as_deref();
    let (outcome, files) = detached(py, progress, out_dir, |report, written| {
        if let Some(dir) = &out {
            create_out_dir(dir)?;
        }
        let plant = waverider_model::TruthVehicle::new(params, params.mass.initial_kg)?;
        let max = settings.max_iterations as f64;
        let progress = |it: &Iteration| report(it.iteration as f64, max);
        let outcome = match lqr {
            Some(design) => {
                LawTuningProblem::new(params, &plant, design, targets, settings)?
                    .tune_and_validate(&VALIDATION_SCENARIOS, progress)?
                    .0
            }
            None => {
                let law = LawChoice::new(file.law, &file, LeverMode::Reference)?;
                TuningProblem::for_law(params, &plant, &law, targets, settings)?
                    .tune_and_validate(&VALIDATION_SCENARIOS, progress)?
            }
        };
        written.record(|paths| {
            tune_files(&outcome, "waverider tune", write.as_deref(), out_dir, paths)
                .map(|_figures| ())
        })?;
        Ok(outcome)
    })?;
    let doc = TuneDocument {
        result: &outcome.result,
        validation: &outcome.validation,
        files: files.clone(),
    };
    Ok((
        pythonize::pythonize(py, &doc).map_err(Failure::from)?,
        outcome.gains_file("waverider tune (Python)"),
        files,
    ))
}

/// A robustness campaign (`waverider montecarlo`): `runs` flights of `scenario` with the
/// model-error factors and initial offsets drawn from the campaign file (default: the
/// embedded one) by `seed`. With `out` (or `resume`) a campaign directory: runs.csv is
/// appended run by run, so an interrupted campaign keeps its finished runs and resumes
/// from them; an `out` that holds a campaign is refused unless `force` (started anew).
/// Returns `(document, files)` with `montecarlo --json`'s document.
///
/// Keyword options (`**options`): `seed = 0`, `threads`, `law`, `campaign`, `out`, `resume`,
/// `shard`, `force = false`.
#[pyfunction]
#[pyo3(signature = (scenario, runs, *, gains = None, vehicle = None, progress = None, **options))]
pub fn montecarlo<'py>(
    py: Python<'py>,
    scenario: &str,
    runs: i64,
    gains: Option<&Gains>,
    vehicle: Option<&Vehicle>,
    progress: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyAny>, Vec<String>)> {
    let params = params_of(vehicle);
    let CampaignOptions {
        seed,
        threads,
        law,
        campaign,
        out,
        resume,
        shard,
        force,
    } = guard(|| crate::verify::options_of("montecarlo options", options))?;
    let (law, shard) = (law.as_deref(), shard.as_deref());
    let file = gains.map(|g| g.file).unwrap_or_default();
    let law_flag = guard(|| law.map(law_kind).transpose())?;
    // The request for the law chosen: one campaign loop per law (monomorphised).
    macro_rules! request {
        ($law:expr) => {
            guard(|| {
                let runs = check_runs(runs)?;
                let loaded = waverider_analysis::scenario::Scenario::load(scenario, params)?;
                let campaign = match &campaign {
                    Some(p) => Campaign::from_file(p)?,
                    None => Campaign::default(),
                };
                let shard = shard.map(parse_shard).transpose()?;
                if out.is_some() && resume.is_some() {
                    return Err(Failure::from(AnalysisError::refused(
                        "resume",
                        "give out (a new campaign) or resume (an existing one), not both",
                    )));
                }
                Ok(CampaignRequest {
                    params,
                    scenario_name: scenario.to_string(),
                    scenario: loaded,
                    runs,
                    seed,
                    campaign,
                    law: $law,
                    gains_source: gains.and_then(|g| g.source.clone()),
                    law_flag,
                    shard,
                    threads,
                    output: match (&resume, &out) {
                        (Some(d), _) => CampaignOutput::Resume(d),
                        (None, Some(d)) if force => CampaignOutput::Replace(d),
                        (None, Some(d)) => CampaignOutput::Create(d),
                        (None, None) => CampaignOutput::Summary,
                    },
                })
            })?
        };
    }
    let (outcome, files) = match law_flag.unwrap_or(file.law) {
        LawKind::Lqr => {
            let weights = gains.map(|g| g.lqr).unwrap_or_default();
            fly_campaign(
                py,
                progress,
                &request!(waverider_lqr::LqrDesign { weights }),
            )?
        }
        kind => {
            let law = guard(|| Ok(LawChoice::new(kind, &file, LeverMode::Reference)?))?;
            fly_campaign(py, progress, &request!(law))?
        }
    };
    let doc = CampaignDocument::of(&outcome, files.clone());
    Ok((
        pythonize::pythonize(py, &doc).map_err(Failure::from)?,
        files,
    ))
}

/// Flies a campaign request off the GIL, its files written (no cleanup directory: an
/// interrupted campaign keeps its finished runs, resumable).
fn fly_campaign<L: LawDesign>(
    py: Python<'_>,
    progress: Option<&Bound<'_, PyAny>>,
    request: &CampaignRequest<'_, L>,
) -> PyResult<(CampaignOutcome, Vec<String>)> {
    detached(py, progress, None, |report, written| {
        let outcome = request.run(&|done, total| report(done as f64, total as f64))?;
        written.record(|paths| campaign_files(&outcome, paths))?;
        Ok(outcome)
    })
}

/// The design report (`waverider report`): every section on the embedded default or
/// `vehicle`, written under `out` (report.html, report.md, report.json, the data and the
/// figures). Returns the report's index (`report.json`) as a dict.
///
/// Keyword options (`**options`): `quick = false`, `runs`, `threads`.
#[pyfunction]
#[pyo3(signature = (out, *, gains = None, vehicle = None, progress = None, **options))]
pub fn report<'py>(
    py: Python<'py>,
    out: PathBuf,
    gains: Option<&Gains>,
    vehicle: Option<&Vehicle>,
    progress: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let params = params_of(vehicle);
    let ReportOptions {
        quick,
        runs,
        threads,
    } = guard(|| crate::verify::options_of("report options", options))?;
    let settings = guard(|| {
        let mut settings = if quick {
            ReportSettings::quick(params)
        } else {
            ReportSettings::full(params)
        };
        if let Some(n) = runs {
            if n <= 0 {
                return Err(
                    AnalysisError::invalid_input("runs", n as f64, "must be at least 1").into(),
                );
            }
            settings.campaign_runs = n as usize;
        }
        if let Some(t) = threads {
            if t <= 0 {
                return Err(AnalysisError::invalid_input(
                    "threads",
                    t as f64,
                    "must be at least 1",
                )
                .into());
            }
            settings.threads = Some(t as usize);
        }
        Ok(settings)
    })?;
    let start = gains.map(|g| g.file.gains).unwrap_or_default();
    let source = gains
        .and_then(|g| g.source.clone())
        .unwrap_or_else(|| "default".into());
    let (index, _) = detached(py, progress, Some(&out), |report, _| {
        Ok(build_report(
            params,
            &start,
            &source,
            &settings,
            &out,
            &|p| report(p.done as f64, p.total as f64),
        )?)
    })?;
    Ok(pythonize::pythonize(py, &index).map_err(Failure::from)?)
}

/// `tune`'s keyword options.
#[derive(Debug, Clone, Default, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
struct TuneOptions {
    targets: Option<PathBuf>,
    write: Option<PathBuf>,
    out: Option<PathBuf>,
}

/// `montecarlo`'s keyword options (the CLI's defaults).
#[derive(Debug, Clone, Default, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
struct CampaignOptions {
    seed: u64,
    threads: Option<usize>,
    law: Option<String>,
    campaign: Option<PathBuf>,
    out: Option<PathBuf>,
    resume: Option<PathBuf>,
    shard: Option<String>,
    force: bool,
}

/// `report`'s keyword options.
#[derive(Debug, Clone, Default, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
struct ReportOptions {
    quick: bool,
    runs: Option<i64>,
    threads: Option<i64>,
}
