//! Closed-loop flights: `simulate` and `verify_flight`, long calls ([`crate::run::detached`]).

use crate::errors::{guard, Failure};
use crate::files::{choice, law_kind, params_of, Gains, Vehicle};
use crate::run::detached;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use waverider_analysis::flight::{
    simulate as fly, FlightSettings, Integrator, LawChoice, LawDesign, Progress,
    SimulationSettings, StartDesign, TrackingCriteria,
};
use waverider_analysis::scenario::Scenario;
use waverider_analysis::verify::flight::{lyapunov_terms_by_column, verify_flight as verify};
use waverider_analysis::verify::flight_rate::verify_flight_rate;
use waverider_analysis::verify::{IncreaseTolerance, VerifyFlightSettings};
use waverider_analysis::{AnalysisError, BuiltinVehicle};
use waverider_design::{FlightLaw, LawKind, LeverMode};
use waverider_model::{ModelKind, TruthAeroSource, VehicleParams};
use waverider_report::outputs::{
    create_out_dir, rate_verification_files, simulation_files, verification_files,
};

/// What flies, against what, with which gains and lever: the options `simulate` and
/// `verify flight` share (the CLI's `FlightOptions`), parsed and built before the flight.
struct FlightRequest {
    scenario: Scenario,
    case: String,
    plant: BuiltinVehicle,
    law: FlownLaw,
    lever: LeverMode,
}

/// The law of a flight: a built-in law of the analysis crate, or the LQR of `waverider-lqr`
/// (the one place of the module where the laws are a closed set).
#[allow(clippy::large_enum_variant)] // one per flight request, built once: size is moot
enum FlownLaw {
    Builtin(<LawChoice as LawDesign>::Law),
    Lqr(waverider_lqr::LqrLaw),
    /// A law written in Python (`simulate(law=obj)`, [`crate::pylaw`]).
    Python(crate::pylaw::PyLaw),
}

/// The keyword options of `simulate` and `verify_flight` (the CLI's defaults): what flies,
/// against what, how it is integrated and recorded; `integrator`, `tolerance` and `record`
/// are `simulate`'s, `relative_rate_per_s` is `verify_flight`'s (the public wrappers pass
/// each only its own).
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
struct FlightChoice {
    plant: String,
    truth_aero: String,
    law: Option<String>,
    lever: String,
    dt_s: f64,
    mass_refresh_s: f64,
    sample_s: Option<f64>,
    out: Option<PathBuf>,
    integrator: String,
    tolerance: f64,
    record: bool,
    relative_rate_per_s: Option<f64>,
}

impl Default for FlightChoice {
    fn default() -> Self {
        FlightChoice {
            plant: "truth".into(),
            truth_aero: "tables".into(),
            law: None,
            lever: "reference".into(),
            dt_s: 0.01,
            mass_refresh_s: 10.0,
            sample_s: None,
            out: None,
            integrator: "rk4".into(),
            tolerance: 1e-10,
            record: true,
            relative_rate_per_s: None,
        }
    }
}

fn flight_request(
    params: &VehicleParams,
    scenario: &str,
    case: &str,
    gains: Option<&Gains>,
    c: &FlightChoice,
    object: Option<(Python<'_>, Py<PyAny>)>,
) -> Result<FlightRequest, Failure> {
    let (plant, truth_aero, law) = (c.plant.as_str(), c.truth_aero.as_str(), c.law.as_deref());
    let lever = choice(
        "lever",
        &c.lever,
        &[
            ("reference", LeverMode::Reference),
            ("speed", LeverMode::Speed),
        ],
    )?;
    let scenario = Scenario::load(scenario, params)?;
    let scaling = scenario.case(case)?;
    let kind = choice(
        "plant",
        plant,
        &[("truth", ModelKind::Truth), ("design", ModelKind::Design)],
    )?;
    let aero = choice(
        "truth_aero",
        truth_aero,
        &[
            ("tables", TruthAeroSource::Tables),
            ("formulas", TruthAeroSource::Formulas),
        ],
    )?;
    let mut plant = BuiltinVehicle::new(params, kind, scenario.start.mass_kg)?;
    if kind == ModelKind::Truth {
        plant = plant.with_truth_aero(aero);
    }
    let file = gains.map(|g| g.file).unwrap_or_default();
    let law_kind = match law {
        Some(name) => law_kind(name)?,
        None => file.law,
    };
    let law = match (object, law_kind) {
        (Some((py, object)), _) => {
            let s = StartDesign::of(params, &scenario, &scaling)?;
            FlownLaw::Python(crate::pylaw::PyLaw::new(
                py,
                object,
                s.model,
                s.altitude_m,
                s.speed_mps,
            )?)
        }
        (None, LawKind::Lqr) => FlownLaw::Lqr(
            waverider_lqr::LqrDesign {
                weights: gains.map(|g| g.lqr).unwrap_or_default(),
            }
            .build(params, &scenario, &scaling)?,
        ),
        (None, kind) => FlownLaw::Builtin(
            LawChoice::new(kind, &file, lever)?.build(params, &scenario, &scaling)?,
        ),
    };
    Ok(FlightRequest {
        scenario,
        case: case.to_string(),
        plant,
        law,
        lever,
    })
}

/// Columns as a dict of 1-D float64 arrays, in order.
fn columns_dict<'py>(
    py: Python<'py>,
    columns: Vec<(&'static str, Vec<f64>)>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, values) in columns {
        d.set_item(name, PyArray1::from_vec(py, values))?;
    }
    Ok(d)
}

/// Flies the scenario in closed loop (`waverider simulate`). Returns `(summary, trajectory,
/// files)`: the library's `Summary` as a dict, the recorded trajectory as `{column: array}`
/// with `trajectory.csv`'s columns (empty when `record` is false), and the files written
/// under `out` (trajectory.csv, summary.json, the figures). A run that stops early is
/// returned, not raised: `summary["completed"]` is false and the events say why.
/// Keyword options (`**options`, the CLI's defaults): `plant = "truth"`, `truth_aero =
/// "tables"`, `law` (the gains' law), `dt_s = 0.01`, `lever = "reference"`,
/// `mass_refresh_s = 10.0`, `sample_s`, `integrator = "rk4"`, `tolerance = 1e-10`,
/// `record = true`, `out`. `law_object`: a law written in Python ([`crate::pylaw`]) instead
/// of a built-in one.
#[pyfunction]
#[pyo3(signature = (
    scenario, case = "nominal", *, gains = None, vehicle = None, progress = None,
    law_object = None, **options
))]
#[allow(clippy::too_many_arguments)] // the Python signature: keywords, not a struct
pub fn simulate<'py>(
    py: Python<'py>,
    scenario: &str,
    case: &str,
    gains: Option<&Gains>,
    vehicle: Option<&Vehicle>,
    progress: Option<&Bound<'py, PyAny>>,
    law_object: Option<Py<PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>, Vec<String>)> {
    let params = params_of(vehicle);
    let choice: FlightChoice = guard(|| crate::verify::options_of("simulate options", options))?;
    let FlightChoice {
        dt_s,
        mass_refresh_s,
        sample_s,
        ref out,
        ref integrator,
        tolerance,
        record,
        ..
    } = choice;
    let choice = &choice;
    let object = law_object.map(|o| (py, o));
    let (request, settings) = guard(|| {
        let request = flight_request(params, scenario, case, gains, choice, object)?;
        let settings = SimulationSettings {
            flight: FlightSettings {
                dt_s,
                integrator: Integrator::named(integrator, tolerance)?,
                mass_refresh_s,
                lever_mode: request.lever,
            },
            sample_s,
            record: record || out.is_some(),
            criteria: TrackingCriteria::default(),
        };
        settings.validate(request.scenario.duration_s)?;
        Ok((request, settings))
    })?;
    let flown = detached(py, progress, out.as_deref(), |report, written| {
        let FlightRequest {
            scenario,
            case,
            plant,
            law,
            ..
        } = &request;
        if let Some(dir) = &out {
            create_out_dir(dir)?;
        }
        let progress = |p: Progress| report(p.t_s, p.duration_s);
        let result = match law {
            FlownLaw::Builtin(l) => fly(plant, l.clone(), scenario, case, &settings, progress),
            FlownLaw::Lqr(l) => fly(plant, l.clone(), scenario, case, &settings, progress),
            FlownLaw::Python(l) => fly(plant, l.clone(), scenario, case, &settings, progress),
        }?;
        if let Some(dir) = &out {
            written.record(|paths| simulation_files(&result, scenario, params, dir, paths))?;
        }
        Ok(result)
    });
    raised_by_the_law(&request.law)?;
    let (result, files) = flown?;
    let summary = pythonize::pythonize(py, &result.summary).map_err(Failure::from)?;
    let trajectory = if record {
        result.trajectory.columns()
    } else {
        Vec::new()
    };
    Ok((summary, columns_dict(py, trajectory)?, files))
}

/// Flies the scenario and checks the Lyapunov functions along it (`waverider verify
/// flight`). Returns `(verification, samples, files)`: the library's `FlightVerification`
/// as a dict, the recorded instants as `{column: array}` with `lyapunov_terms.csv`'s
/// columns, and the files written under `out`.
/// Keyword options as [`simulate`]'s flight options, and `relative_rate_per_s`;
/// `law_object` as [`simulate`]'s (with `lyapunov_rate`).
#[pyfunction]
#[pyo3(signature = (
    scenario, case = "nominal", *, gains = None, vehicle = None, progress = None,
    law_object = None, **options
))]
#[allow(clippy::too_many_arguments)] // the Python signature: keywords, not a struct
pub fn verify_flight<'py>(
    py: Python<'py>,
    scenario: &str,
    case: &str,
    gains: Option<&Gains>,
    vehicle: Option<&Vehicle>,
    progress: Option<&Bound<'py, PyAny>>,
    law_object: Option<Py<PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>, Vec<String>)> {
    let params = params_of(vehicle);
    let choice: FlightChoice =
        guard(|| crate::verify::options_of("verify_flight options", options))?;
    let object = law_object.map(|o| (py, o));
    let FlightChoice {
        dt_s,
        mass_refresh_s,
        sample_s,
        relative_rate_per_s,
        ref out,
        ..
    } = choice;
    let choice = &choice;
    let (request, settings) = guard(|| {
        let request = flight_request(params, scenario, case, gains, choice, object)?;
        // Refused before anything is flown or written: the paper's structure, or a law's own
        // rate of its W (the LQR's).
        if let FlownLaw::Builtin(l) = &request.law {
            l.require_paper_structure("verify flight")
                .map_err(AnalysisError::from)?;
        }
        let flight = FlightSettings {
            dt_s,
            integrator: Integrator::Rk4,
            mass_refresh_s,
            lever_mode: request.lever,
        };
        flight.validate(request.scenario.duration_s)?;
        let mut tolerance = IncreaseTolerance::default();
        if let Some(r) = relative_rate_per_s {
            tolerance.relative_rate_per_s = r;
        }
        tolerance.validate()?;
        let record_every =
            VerifyFlightSettings::record_every_for(sample_s, dt_s, request.scenario.duration_s)?;
        Ok((
            request,
            VerifyFlightSettings {
                flight,
                tolerance,
                record_every,
            },
        ))
    })?;
    let out = out.as_deref();
    let result_and_samples = detached(py, progress, out, |report, written| {
        let FlightRequest {
            scenario,
            case,
            plant,
            law,
            ..
        } = &request;
        if let Some(dir) = out {
            create_out_dir(dir)?;
        }
        match law {
            FlownLaw::Builtin(l) => {
                let (result, samples) = verify(plant, l.clone(), scenario, case, &settings, |p| {
                    report(p.t_s, p.duration_s)
                })?;
                if let Some(dir) = out {
                    written.record(|paths| verification_files(&result, &samples, dir, paths))?;
                }
                Ok(Verified::Paper(Box::new(result), samples))
            }
            FlownLaw::Lqr(l) => rate_checked(l.clone(), &request, &settings, out, report, written),
            FlownLaw::Python(l) => {
                rate_checked(l.clone(), &request, &settings, out, report, written)
            }
        }
    });
    raised_by_the_law(&request.law)?;
    let (result_and_samples, files) = result_and_samples?;
    let (verification, columns) = match result_and_samples {
        Verified::Paper(result, samples) => (
            pythonize::pythonize(py, result.as_ref()).map_err(Failure::from)?,
            lyapunov_terms_by_column(&samples),
        ),
        Verified::Rate(result, samples) => (
            pythonize::pythonize(py, result.as_ref()).map_err(Failure::from)?,
            rate_columns(&samples),
        ),
    };
    Ok((verification, columns_dict(py, columns)?, files))
}

/// What `verify_flight` verified: the paper's decomposition, or a law's own rate.
/// The exception a Python law raised during its flight, if any: raised in place of what
/// the stopped flight returned.
fn raised_by_the_law(law: &FlownLaw) -> PyResult<()> {
    match law {
        FlownLaw::Python(l) => l.take_error().map_or(Ok(()), Err),
        _ => Ok(()),
    }
}

/// `verify flight` of a law without the paper's structure: its own W with its exact rate
/// along the flight ([`verify_flight_rate`]), and the files under `out`.
fn rate_checked<L: FlightLaw<Gain = f64> + Clone>(
    law: L,
    request: &FlightRequest,
    settings: &VerifyFlightSettings,
    out: Option<&std::path::Path>,
    report: crate::run::Report<'_>,
    written: &crate::run::Written,
) -> Result<Verified, Failure> {
    let (result, samples) = verify_flight_rate(
        &request.plant,
        law,
        &request.scenario,
        &request.case,
        settings,
        |p| report(p.t_s, p.duration_s),
    )?;
    if let Some(dir) = out {
        written.record(|paths| rate_verification_files(&result, &samples, dir, paths))?;
    }
    Ok(Verified::Rate(Box::new(result), samples))
}

enum Verified {
    Paper(
        Box<waverider_analysis::verify::FlightVerification>,
        Vec<waverider_analysis::flight::LyapunovSample>,
    ),
    Rate(
        Box<waverider_analysis::verify::flight_rate::RateVerification>,
        Vec<waverider_analysis::verify::flight_rate::RateSample>,
    ),
}

/// `lyapunov_rate.csv`'s columns.
fn rate_columns(
    samples: &[waverider_analysis::verify::flight_rate::RateSample],
) -> Vec<(&'static str, Vec<f64>)> {
    let col = |f: fn(&waverider_analysis::verify::flight_rate::RateSample) -> f64| {
        samples.iter().map(f).collect::<Vec<f64>>()
    };
    vec![
        ("t_s", col(|s| s.t_s)),
        ("segment", col(|s| s.segment as f64)),
        ("w", col(|s| s.w)),
        ("w_dot", col(|s| s.w_dot)),
        ("altitude_m", col(|s| s.altitude_m)),
        ("mach", col(|s| s.mach)),
        ("saturated", col(|s| f64::from(u8::from(s.saturated)))),
    ]
}
