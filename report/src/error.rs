//! The error type of the report crate.

use std::path::PathBuf;
use thiserror::Error;
use waverider_analysis::AnalysisError;
use waverider_plot::PlotError;

/// Everything that can go wrong while arranging, rendering or writing figures and reports.
#[derive(Debug, Error)]
pub enum ReportError {
    /// A computation of the analysis layer failed, or a data file could not be written.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// A figure that cannot be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A figure file that could not be written (nothing is left at `path`).
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}

impl ReportError {
    /// `true` when the error is the user's request (exit code 2; see
    /// [`AnalysisError::is_bad_input`]), `false` when a computation, a drawing or a write
    /// failed (exit code 1).
    pub fn is_bad_input(&self) -> bool {
        match self {
            ReportError::Analysis(a) => a.is_bad_input(),
            ReportError::Plot(_) | ReportError::Io { .. } => false,
        }
    }
}

impl From<waverider_analysis::atomic::WriteError> for ReportError {
    fn from(e: waverider_analysis::atomic::WriteError) -> Self {
        ReportError::Io {
            path: e.path,
            source: e.source,
        }
    }
}
