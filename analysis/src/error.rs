//! The error type of the analysis crate.

use thiserror::Error;
use waverider_design::DesignError;
use waverider_model::{ModelError, TrimError};

/// Errors of the analysis layer, wrapping the layers below.
#[derive(Debug, Error)]
pub enum AnalysisError {
    /// The model refused a parameter or request.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A trim failed or was refused.
    #[error(transparent)]
    Trim(#[from] TrimError),
    /// The control law refused a setting or reference.
    #[error(transparent)]
    Design(#[from] DesignError),
    /// A user-supplied value is unusable.
    #[error("{name} = {value}: {reason}")]
    InvalidInput {
        /// Name of the quantity, with its unit.
        name: String,
        /// The value given.
        value: f64,
        /// What it must satisfy.
        reason: String,
    },
    /// A user-supplied file or name is unusable (unknown scenario, parse error, …).
    #[error("{0}")]
    Input(String),
    /// The integrator failed.
    #[error(transparent)]
    Integrate(#[from] crate::integrate::IntegrateError),
    /// A figure could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// Writing an output file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

impl AnalysisError {
    /// True when the error is the user's input (exit code 2), false when a computation
    /// failed (exit code 1).
    pub fn is_bad_input(&self) -> bool {
        match self {
            AnalysisError::Model(_)
            | AnalysisError::InvalidInput { .. }
            | AnalysisError::Input(_) => true,
            AnalysisError::Trim(t) => matches!(t, TrimError::Request(_)),
            AnalysisError::Design(_) => true,
            _ => false,
        }
    }
}
