//! Errors as Python exceptions: bad input → `ValueError`, a failed computation →
//! `WaveriderError` (a `RuntimeError`), an interruption → `KeyboardInterrupt`, each with the
//! CLI's one-line message.

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use waverider_analysis::error::one_line;
use waverider_analysis::AnalysisError;
use waverider_design::DesignError;
use waverider_model::{ManifoldError, ModelError, TrimError};
use waverider_report::ReportError;

pyo3::create_exception!(
    waverider,
    WaveriderError,
    PyRuntimeError,
    "A computation on a valid request failed (no trim, no convergence, a flight that left \
     the model's domain, I/O). Bad input raises ValueError instead."
);

/// Why a call did not give its result, classified as the CLI's exit codes are.
#[derive(Debug)]
pub enum Failure {
    /// The request: exit code 2 of the CLI, `ValueError`.
    BadInput(String),
    /// A computation on a valid request: exit code 1, `WaveriderError`.
    Failed(String),
    /// Asked to stop: `KeyboardInterrupt`.
    Interrupted,
}

impl From<AnalysisError> for Failure {
    fn from(e: AnalysisError) -> Failure {
        if matches!(e, AnalysisError::Interrupted) {
            Failure::Interrupted
        } else if e.is_bad_input() {
            Failure::BadInput(one_line(&e))
        } else {
            Failure::Failed(one_line(&e))
        }
    }
}

impl From<ModelError> for Failure {
    fn from(e: ModelError) -> Failure {
        Failure::BadInput(one_line(&e))
    }
}

impl From<DesignError> for Failure {
    fn from(e: DesignError) -> Failure {
        Failure::from(AnalysisError::from(e))
    }
}

impl From<TrimError> for Failure {
    fn from(e: TrimError) -> Failure {
        Failure::from(AnalysisError::from(e))
    }
}

impl From<ManifoldError> for Failure {
    fn from(e: ManifoldError) -> Failure {
        Failure::from(AnalysisError::from(e))
    }
}

impl From<ReportError> for Failure {
    fn from(e: ReportError) -> Failure {
        match e {
            ReportError::Analysis(a) => Failure::from(a),
            other if other.is_bad_input() => Failure::BadInput(one_line(&other)),
            other => Failure::Failed(one_line(&other)),
        }
    }
}

impl From<pythonize::PythonizeError> for Failure {
    fn from(e: pythonize::PythonizeError) -> Failure {
        Failure::Failed(format!("cannot convert the result to Python: {e}"))
    }
}

impl From<Failure> for PyErr {
    fn from(f: Failure) -> PyErr {
        match f {
            Failure::BadInput(m) => PyValueError::new_err(m),
            Failure::Failed(m) => WaveriderError::new_err(m),
            Failure::Interrupted => PyKeyboardInterrupt::new_err(
                "interrupted before the end: no result (what the call had created under `out` is removed; a campaign keeps its finished runs for `resume=`)",
            ),
        }
    }
}

/// Runs `f`, turning a panic into a `WaveriderError` that names it as a bug (a panic must
/// never unwind into the interpreter).
pub fn guard<T>(f: impl FnOnce() -> Result<T, Failure>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(PyErr::from),
        Err(payload) => Err(WaveriderError::new_err(panic_message(payload.as_ref()))),
    }
}

/// The message of a caught panic.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    format!("internal error (a bug of waverider, please report it): {what}")
}
