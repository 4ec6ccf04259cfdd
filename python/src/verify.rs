//! Over a region of states: the sampled check (`verify region`), the interval certificate
//! (`verify certify`) and its re-check (`verify check-certificate`). The problem is the
//! library's `RegionProblem` as a dict (the `problem` of a certificate file).

use crate::errors::{guard, Failure};
use crate::files::{params_of, Gains, Vehicle};
use crate::run::detached;
use pyo3::prelude::*;
use serde::de::DeserializeOwned;
use std::path::PathBuf;
use waverider_analysis::flight::LawChoice;
use waverider_analysis::verify::certify::{read_certificate, CertificateVerdict, CertifyProblem};
use waverider_analysis::verify::RegionProblem;
use waverider_analysis::{AnalysisError, OperatingPoint};
use waverider_design::LeverMode;
use waverider_report::outputs::{certificate_files, create_out_dir, region_files};

/// A Python value as the library's `T`, the path of a bad field named
/// (`region.samples: invalid type: …`).
pub fn from_py<T: DeserializeOwned>(what: &str, value: &Bound<'_, PyAny>) -> Result<T, Failure> {
    let mut de = pythonize::Depythonizer::from_object(value);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        Failure::from(AnalysisError::refused(
            if path == "." {
                what.to_string()
            } else {
                format!("{what} {path}")
            },
            e.into_inner().to_string(),
        ))
    })
}

/// Keyword options `**options` as `T` (its defaults for the keys not given; an unknown or
/// mistyped key refused by name, `what KEY: …`).
pub fn options_of<T: DeserializeOwned + Default>(
    what: &str,
    options: Option<&Bound<'_, pyo3::types::PyDict>>,
) -> Result<T, Failure> {
    match options {
        Some(d) => from_py(what, d.as_any()),
        None => Ok(T::default()),
    }
}

/// The region problem a dict describes (the `problem` of `region_problem` or of a
/// certificate file), its box and settings checked.
fn region_problem_of(problem: &Bound<'_, PyAny>) -> Result<RegionProblem, Failure> {
    let p: RegionProblem = from_py("region problem", problem)?;
    p.region.validate()?;
    Ok(p)
}

/// The region problem at (`altitude_m`, `mach`) with `verify region`'s default box and
/// settings, the built-in model-error `case` and the gains of `gains` (default: the embedded
/// gains), for the law the gains select (`Gains.with_law`), as a dict to adjust and pass to
/// `verify_region` or `verify_certify`. For the integral law the
/// dict carries `integral_law` (its gains) and the check is of W_I over the box extended by
/// the estimates (`region.estimates`).
#[pyfunction]
#[pyo3(signature = (altitude_m, mach, mass_kg = None, case = "nominal", gains = None, vehicle = None))]
pub fn region_problem<'py>(
    py: Python<'py>,
    altitude_m: f64,
    mach: f64,
    mass_kg: Option<f64>,
    case: &str,
    gains: Option<&Gains>,
    vehicle: Option<&Vehicle>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let params = params_of(vehicle);
        let point = OperatingPoint::new(params, altitude_m, mach, mass_kg);
        let file = gains.map(|g| g.file).unwrap_or_default();
        let law = LawChoice::new(file.law, &file, LeverMode::Reference)?;
        let problem = RegionProblem::for_law(point, &law).with_builtin_case(case)?;
        Ok(pythonize::pythonize(py, &problem)?)
    })
}

/// `verify region` on `problem`: returns `(result, files)`, the library's `RegionResult`
/// as a dict and the files written under `out` (samples.csv, region.json, the slices).
#[pyfunction]
#[pyo3(signature = (problem, out = None, vehicle = None, progress = None))]
pub fn verify_region<'py>(
    py: Python<'py>,
    problem: &Bound<'py, PyAny>,
    out: Option<PathBuf>,
    vehicle: Option<&Vehicle>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyAny>, Vec<String>)> {
    let params = params_of(vehicle);
    let problem = guard(|| region_problem_of(problem))?;
    let (result, files) = detached(py, progress, out.as_deref(), |report, written| {
        report(0.0, 1.0);
        let (result, points) = problem.check(params)?;
        if let Some(dir) = &out {
            create_out_dir(dir)?;
            written.record(|paths| region_files(params, &problem, &result, &points, dir, paths))?;
        }
        report(1.0, 1.0);
        Ok(result)
    })?;
    Ok((
        pythonize::pythonize(py, &result).map_err(Failure::from)?,
        files,
    ))
}

/// `verify certify` on `problem`: the interval branch and bound of `W₂ + τ C` over the shell
/// `c1 ≤ W ≤ c2` (defaults: c₂ from the region's level set, capped below θ_c's first
/// switch; c₁ = c₂/10). Returns `(summary, files)`; an outcome other than certified is
/// returned, not raised (`summary["outcome"]`).
///
/// Keyword options (`**options`): `c1`, `c2`, `cross_time_s` (default
/// `DEFAULT_CROSS_TIME_S`), `max_boxes = 1_000_000`, `max_depth = 60`, `max_seconds`, `out`.
#[pyfunction]
#[pyo3(signature = (problem, *, vehicle = None, progress = None, **options))]
pub fn verify_certify<'py>(
    py: Python<'py>,
    problem: &Bound<'py, PyAny>,
    vehicle: Option<&Vehicle>,
    progress: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, pyo3::types::PyDict>>,
) -> PyResult<(Bound<'py, PyAny>, Vec<String>)> {
    let params = params_of(vehicle);
    let CertifyOptions {
        c1,
        c2,
        cross_time_s,
        max_boxes,
        max_depth,
        max_seconds,
        out,
    } = guard(|| options_of("verify_certify options", options))?;
    let spec: RegionProblem = guard(|| {
        let p = region_problem_of(problem)?;
        if max_boxes <= 0 {
            return Err(AnalysisError::invalid_input(
                "max-boxes",
                max_boxes as f64,
                "must be at least 1",
            )
            .into());
        }
        Ok(p)
    })?;
    let cross_time_s =
        cross_time_s.unwrap_or(waverider_analysis::verify::certify::DEFAULT_CROSS_TIME_S);
    let (summary, files) = detached(py, progress, out.as_deref(), |report, written| {
        report(0.0, 1.0);
        let problem = CertifyProblem::new(params, &spec, cross_time_s)?;
        let (cert, summary) =
            problem.certify_shell(c1, c2, max_boxes as usize, max_depth, max_seconds)?;
        if let Some(dir) = &out {
            create_out_dir(dir)?;
            written.record(|paths| certificate_files(params, &problem, &cert, dir, paths))?;
        }
        report(1.0, 1.0);
        Ok(summary)
    })?;
    Ok((
        pythonize::pythonize(py, &summary).map_err(Failure::from)?,
        files,
    ))
}

/// The keyword options of `verify_certify` (the CLI's defaults).
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
struct CertifyOptions {
    c1: Option<f64>,
    c2: Option<f64>,
    cross_time_s: Option<f64>,
    max_boxes: i64,
    max_depth: usize,
    max_seconds: Option<f64>,
    out: Option<PathBuf>,
}

impl Default for CertifyOptions {
    fn default() -> Self {
        CertifyOptions {
            c1: None,
            c2: None,
            cross_time_s: None,
            max_boxes: 1_000_000,
            max_depth: 60,
            max_seconds: None,
            out: None,
        }
    }
}

/// Re-checks a certificate file (`verify check-certificate`): every leaf rebuilt from the
/// problem and re-evaluated. Returns the verdict as a dict (`valid`, `outcome`, `leaves`,
/// `problem`).
#[pyfunction]
#[pyo3(signature = (path, vehicle = None, progress = None))]
pub fn check_certificate<'py>(
    py: Python<'py>,
    path: PathBuf,
    vehicle: Option<&Vehicle>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let params = params_of(vehicle);
    let cert = guard(|| Ok(read_certificate(&path)?))?;
    let (verdict, _) = detached(py, progress, None, |_, _| {
        Ok(CertificateVerdict::of(params, &cert)?)
    })?;
    Ok(pythonize::pythonize(py, &verdict).map_err(Failure::from)?)
}
