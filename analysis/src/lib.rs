//! # waverider-analysis
//!
//! What users run on top of the model and the controller. Every result is plain
//! serialisable data (serde), and the files written here are data only (CSV and JSON);
//! printing belongs to the CLI, figures and the report to `waverider-report` (drawn by
//! `waverider-plot`).
//!
//! * [`builtin_vehicle`]: run-time choice of the design or truth model;
//! * [`operating_point`]: operating-point requests in user units, the reference schedule;
//! * [`linearize`]: A, B, C, D from one dual-number evaluation, eigenvalues, modes, zeros;
//! * [`modes`]: eigenvalues, mode classification and transmission zeros (faer);
//! * [`flight`]: the flight core (a flight as a problem, stepped, watched by observers) and
//!   `simulate`, the paper's controller against a simulated vehicle;
//! * [`schedule`]: trim, lever, modes and zeros along the reference schedule;
//! * [`montecarlo`]: robustness campaigns, deterministic whatever the thread count;
//! * [`scenario`]: scenario files (start, reference schedule, model-error cases);
//! * [`verify`]: Lyapunov decrease along flights, with the cause of every increase;
//! * [`tune`]: gain tuning by sequential convex programming (Clarabel QPs) under the AoA
//!   and pitch-rate limits, with exact sensitivities from dual-number flights;
//! * [`integrate`]: RK4 and Dormand–Prince 5(4);
//! * [`riccati`]: the continuous algebraic Riccati equation and the LQR gain;
//! * [`interrupt`]: the process-wide request to stop (Ctrl-C, SIGTERM, Python);
//! * [`manifold`]: the trim-manifold curves as CSV;
//! * [`atomic`]: the one writer of files, whole or not at all (`tempfile` + persist);
//! * [`output`]: JSON and CSV tables (serde rows through `csv::Writer`), written through
//!   [`atomic`].
#![warn(missing_docs)]

pub mod atomic;
pub mod builtin_vehicle;
pub mod closed_loop;
pub mod error;
pub mod flight;
pub mod integrate;
pub mod interrupt;
pub mod linearize;
pub mod manifold;
pub mod modes;
pub mod montecarlo;
pub mod operating_point;
pub mod output;
pub mod parallel;
pub mod riccati;
pub mod scenario;
pub mod schedule;
pub mod trim_report;
pub mod tune;
pub mod verify;

pub use builtin_vehicle::BuiltinVehicle;
pub use error::AnalysisError;
pub use linearize::{linearize, linearize_plant, Linearization, Output, ZeroSet};
pub use modes::{Complex, LinearError, Mode, ModeKind};
pub use operating_point::{reference_altitude_m, OperatingPoint};
pub use trim_report::TrimReport;

/// The text of a configuration file the analysis reads (campaign, tuning targets), bounded
/// by [`waverider_model::input::MAX_CONFIG_BYTES`]; an error names the file.
pub(crate) fn read_config(path: &std::path::Path) -> Result<String, AnalysisError> {
    waverider_model::input::read_text(path, waverider_model::input::MAX_CONFIG_BYTES).map_err(|e| {
        AnalysisError::Io {
            path: path.display().to_string(),
            source: e,
        }
    })
}
