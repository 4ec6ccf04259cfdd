//! The error type of the analysis crate.

use thiserror::Error;
use waverider_design::DesignError;
use waverider_model::{ManifoldError, ModelError, TrimError};

/// Everything that can go wrong in the analysis layer, wrapping the layers below.
#[derive(Debug, Error)]
pub enum AnalysisError {
    /// Bad parameters or a request outside the envelope.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A trim that failed, or violates a limit.
    #[error(transparent)]
    Trim(#[from] TrimError),
    /// A trim manifold that could not be traced.
    #[error(transparent)]
    Manifold(#[from] ManifoldError),
    /// A linear-algebra failure (eigenvalues, zeros).
    #[error(transparent)]
    Linear(#[from] crate::modes::LinearError),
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
    /// A figure that could not be written.
    #[cfg(feature = "plot")]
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
    /// `true` when the error is the user's request (bad file, out of range, NaN, unknown
    /// name; exit code 2), `false` when a computation on a valid request failed (no trim, no
    /// convergence, I/O; exit code 1).
    pub fn is_bad_input(&self) -> bool {
        match self {
            AnalysisError::Model(_)
            | AnalysisError::Design(_)
            | AnalysisError::InvalidInput { .. }
            | AnalysisError::Input(_) => true,
            AnalysisError::Trim(t) => matches!(t, TrimError::Request(_)),
            AnalysisError::Manifold(m) => matches!(m, ManifoldError::Request(_)),
            AnalysisError::Integrate(crate::integrate::IntegrateError::InvalidSettings {
                ..
            }) => true,
            #[cfg(feature = "plot")]
            AnalysisError::Plot(_) => false,
            AnalysisError::Linear(_) | AnalysisError::Integrate(_) | AnalysisError::Io { .. } => {
                false
            }
        }
    }
}
