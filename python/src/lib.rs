//! `waverider._native`: the workbench's library as a Python extension module (PyO3).
//!
//! Every function here parses its arguments, calls the same library functions as the CLI
//! (`waverider-model`, `waverider-analysis`, `waverider-report`) and hands the result back
//! as plain Python data: the library's serde structures as dicts and lists (pythonize),
//! trajectories as 1-D NumPy arrays. The typed classes users see (`Trim`, `Linearization`,
//! `Simulation`, …) are in the pure-Python package `waverider` around this module.
//!
//! * errors: bad input raises `ValueError`, a failed computation `WaveriderError` (a
//!   `RuntimeError`), with the CLI's one-line message; a Rust panic never reaches Python
//!   (it becomes a `WaveriderError` naming it as a bug);
//! * long calls ([`run::detached`]) run on a worker thread with the GIL released, report
//!   progress to an optional callback, and stop on Ctrl-C within a control period
//!   (`KeyboardInterrupt`, nothing written).

mod errors;
mod files;
mod flight;
mod point;
mod pylaw;
mod run;
mod verify;
mod workflows;

use pyo3::prelude::*;

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add(
        "WaveriderError",
        m.py().get_type::<errors::WaveriderError>(),
    )?;
    m.add_class::<files::Vehicle>()?;
    m.add_class::<files::Gains>()?;
    m.add_function(wrap_pyfunction!(files::embedded_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(files::scenario, m)?)?;
    m.add_function(wrap_pyfunction!(point::trim, m)?)?;
    m.add_function(wrap_pyfunction!(point::lever, m)?)?;
    m.add_function(wrap_pyfunction!(point::linearize, m)?)?;
    m.add_function(wrap_pyfunction!(point::lqr_design, m)?)?;
    m.add_function(wrap_pyfunction!(point::manifold, m)?)?;
    m.add_function(wrap_pyfunction!(point::reference_altitude_m, m)?)?;
    m.add_function(wrap_pyfunction!(flight::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(flight::verify_flight, m)?)?;
    m.add_function(wrap_pyfunction!(verify::region_problem, m)?)?;
    m.add_function(wrap_pyfunction!(verify::verify_region, m)?)?;
    m.add_function(wrap_pyfunction!(verify::verify_certify, m)?)?;
    m.add_function(wrap_pyfunction!(verify::check_certificate, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::schedule_settings, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::schedule, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::tune_settings, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::tune, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::montecarlo, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::report, m)?)?;
    Ok(())
}
