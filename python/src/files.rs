//! The files the workbench reads: vehicles, gains, scenarios.

use crate::errors::{guard, Failure};
use pyo3::prelude::*;
use std::path::PathBuf;
use waverider_analysis::scenario::{Scenario, EMBEDDED_SCENARIOS};
use waverider_analysis::AnalysisError;
use waverider_design::{GainsFile, LawKind, DEFAULT_GAINS_TOML};
use waverider_model::VehicleParams;

/// A vehicle: the embedded default (`Vehicle()`), a TOML file (`Vehicle.from_file`) or a
/// TOML text (`Vehicle.from_toml`), validated as `waverider vehicle FILE` validates it.
#[pyclass(module = "waverider", frozen)]
#[derive(Clone)]
pub struct Vehicle {
    pub params: VehicleParams,
}

#[pymethods]
impl Vehicle {
    /// The embedded default vehicle (`waverider vehicle --print-default`).
    #[new]
    fn new() -> Vehicle {
        Vehicle {
            params: VehicleParams::default_vehicle(),
        }
    }

    /// A vehicle file (TOML, every key of the default), validated.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Vehicle> {
        guard(|| {
            Ok(Vehicle {
                params: VehicleParams::from_file(&path)?,
            })
        })
    }

    /// A vehicle file's text, validated; `source_name` names it in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, source_name = "<string>"))]
    fn from_toml(text: &str, source_name: &str) -> PyResult<Vehicle> {
        guard(|| {
            Ok(Vehicle {
                params: VehicleParams::from_toml_str(text, source_name)?,
            })
        })
    }

    /// The embedded default vehicle file, every key documented.
    #[staticmethod]
    fn default_toml() -> String {
        VehicleParams::default_vehicle().to_toml_string()
    }

    /// The vehicle as a TOML file's text (what `from_toml` reads back).
    fn to_toml(&self) -> String {
        self.params.to_toml_string()
    }

    /// The vehicle as nested dicts (the file's tables and keys, SI units).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        guard(|| Ok(pythonize::pythonize(py, &self.params)?))
    }

    fn __repr__(&self) -> String {
        format!(
            "Vehicle(initial mass {} kg, dry mass {} kg)",
            self.params.mass.initial_kg, self.params.mass.dry_kg
        )
    }
}

/// A gains file: the law it selects (`law = "paper" | "integral"`), the paper's gains and
/// the integral law's `[integral]` table; the embedded default (`Gains()`), a TOML file or
/// a TOML text, validated as `waverider gains FILE` validates it.
#[pyclass(module = "waverider", frozen)]
#[derive(Clone)]
pub struct Gains {
    pub file: GainsFile,
    /// The LQR's weights (the file's `[lqr]` table; defaults for the keys it leaves out).
    pub lqr: waverider_lqr::LqrWeights,
    /// The file it was read from (named in a campaign's replay commands and the report).
    pub source: Option<String>,
}

#[pymethods]
impl Gains {
    /// The embedded default gains (`waverider gains --print-default`).
    #[new]
    fn new() -> Gains {
        Gains {
            file: GainsFile::default(),
            lqr: waverider_lqr::LqrWeights::default(),
            source: None,
        }
    }

    /// A gains file (TOML), validated.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Gains> {
        guard(|| {
            let (file, lqr) = waverider_lqr::LqrWeights::read_gains_file(&path)?;
            Ok(Gains {
                file,
                lqr,
                source: Some(path.display().to_string()),
            })
        })
    }

    /// A gains file's text, validated; `source_name` names it in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, source_name = "<string>"))]
    fn from_toml(text: &str, source_name: &str) -> PyResult<Gains> {
        guard(|| {
            Ok(Gains {
                file: GainsFile::from_toml_str(text, source_name)?,
                lqr: waverider_lqr::LqrWeights::from_gains_toml(text, source_name)?,
                source: None,
            })
        })
    }

    /// The embedded default gains file, every key documented.
    #[staticmethod]
    fn default_toml() -> &'static str {
        DEFAULT_GAINS_TOML
    }

    /// The law the file selects: `"paper"`, `"integral"` or `"lqr"`.
    #[getter]
    fn law(&self) -> &'static str {
        self.file.law.name()
    }

    /// The same gains with the law `law` (`"paper"`, `"integral"` or `"lqr"`).
    fn with_law(&self, law: &str) -> PyResult<Gains> {
        guard(|| {
            let mut file = self.file;
            file.law = law_kind(law)?;
            // The file no longer says which law flies: it is not named as the source.
            let source = self.source.clone().filter(|_| file.law == self.file.law);
            Ok(Gains {
                file,
                lqr: self.lqr,
                source,
            })
        })
    }

    /// The gains as a TOML file's text.
    fn to_toml(&self) -> String {
        self.file.to_toml_string()
    }

    /// As `waverider gains --json`: the paper's gains at the top level, `law` and the
    /// `integral` table beside them.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        #[derive(serde::Serialize)]
        struct View<'a> {
            law: LawKind,
            #[serde(flatten)]
            gains: &'a waverider_design::Gains,
            integral: &'a waverider_design::IntegralGains,
        }
        guard(|| {
            Ok(pythonize::pythonize(
                py,
                &View {
                    law: self.file.law,
                    gains: &self.file.gains,
                    integral: &self.file.integral,
                },
            )?)
        })
    }

    fn __repr__(&self) -> String {
        format!("Gains(law = {:?})", self.file.law.name())
    }
}

/// The law named `name`, or a `ValueError` naming the choices.
pub fn law_kind(name: &str) -> Result<LawKind, Failure> {
    let choices = LawKind::ALL.map(|k| (k.name(), k));
    choice("law", name, &choices)
}

/// The vehicle of `vehicle`, or the embedded default (parsed once per process).
pub fn params_of(vehicle: Option<&Vehicle>) -> &VehicleParams {
    static DEFAULT: std::sync::OnceLock<VehicleParams> = std::sync::OnceLock::new();
    match vehicle {
        Some(v) => &v.params,
        None => DEFAULT.get_or_init(VehicleParams::default_vehicle),
    }
}

/// The embedded scenarios: `{name: TOML text}` (`waverider scenario --print NAME`).
#[pyfunction]
pub fn embedded_scenarios() -> Vec<(&'static str, &'static str)> {
    EMBEDDED_SCENARIOS.to_vec()
}

/// A scenario (an embedded name or a TOML file), validated against the vehicle's envelope,
/// as a dict (`waverider scenario NAME --json`).
#[pyfunction]
#[pyo3(signature = (name_or_path, vehicle = None))]
pub fn scenario<'py>(
    py: Python<'py>,
    name_or_path: &str,
    vehicle: Option<&Vehicle>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let s = Scenario::load(name_or_path, params_of(vehicle))?;
        Ok(pythonize::pythonize(py, &s)?)
    })
}

/// An `AnalysisError` for a choice among names (`model`, `plant`, …).
pub fn choice<T: Copy>(name: &str, value: &str, choices: &[(&str, T)]) -> Result<T, Failure> {
    choices
        .iter()
        .find(|(n, _)| *n == value)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            Failure::from(AnalysisError::InvalidText {
                name: name.into(),
                value: value.into(),
                reason: format!(
                    "must be one of {}",
                    choices
                        .iter()
                        .map(|(n, _)| format!("{n:?}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })
        })
}
