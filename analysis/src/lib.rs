//! # waverider-analysis
//!
//! What users run on top of the model and the controller: linearisation about a trim with
//! modal analysis and transmission zeros, integrators, figures. Every result is plain
//! serialisable data (serde); printing and file formats belong to the CLI and to
//! [`figures`]/[`plot`].
//!
//! * [`vehicle`]: run-time choice of the design or truth model, operating-point requests;
//! * [`linearize`]: A, B, C, D from one dual-number evaluation, eigenvalues, modes, zeros;
//! * [`modes`]: eigenvalues, mode classification and transmission zeros (faer);
//! * [`integrate`]: RK4 and Dormand–Prince 5(4);
//! * [`plot`] and [`figures`]: PNG/SVG figures and CSV reports.
#![warn(missing_docs)]

pub mod figures;
pub mod integrate;
pub mod linearize;
pub mod modes;
pub mod plot;
pub mod vehicle;

pub use linearize::{linearize, linearize_plant, Linearization, Output, ZeroSet};
pub use modes::{Complex, LinearError, Mode, ModeKind};
pub use vehicle::{reference_altitude_m, OperatingPoint, TrimReport, Vehicle};

use thiserror::Error;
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
    Linear(#[from] LinearError),
    /// A figure that could not be written.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
}

impl AnalysisError {
    /// `true` when the error is the user's request (bad file, out of range, NaN), `false`
    /// when a computation on a valid request failed (no trim, no convergence, I/O).
    pub fn is_bad_input(&self) -> bool {
        match self {
            AnalysisError::Model(_) => true,
            AnalysisError::Trim(TrimError::Request(_)) => true,
            AnalysisError::Trim(_) => false,
            AnalysisError::Manifold(ManifoldError::Request(_)) => true,
            AnalysisError::Manifold(_) => false,
            AnalysisError::Linear(_) => false,
            AnalysisError::Plot(_) => false,
        }
    }
}
