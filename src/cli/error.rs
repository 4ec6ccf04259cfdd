//! Exit codes and one-line error messages.

use thiserror::Error;
use waverider_analysis::AnalysisError;
use waverider_model::{ManifoldError, ModelError, TrimError};
use waverider_report::ReportError;

/// A computation that ran but failed (a simulation that left the domain): what it produced
/// goes to stdout, the message to stderr, exit code 1.
#[derive(Debug, Error)]
#[error("{message}")]
pub struct FailedRun {
    /// What to print on stdout before the error.
    pub output: String,
    /// The one-line reason.
    pub message: String,
}

/// 2 for bad input, 1 for a failed computation, 130 for an interruption (SIGINT, SIGTERM),
/// decided by the first typed error in the chain.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    for cause in e.chain() {
        if let Some(AnalysisError::Interrupted) = cause.downcast_ref::<AnalysisError>() {
            return 130;
        }
        if let Some(ReportError::Analysis(AnalysisError::Interrupted)) =
            cause.downcast_ref::<ReportError>()
        {
            return 130;
        }
        if cause.is::<ModelError>() {
            return 2;
        }
        if let Some(a) = cause.downcast_ref::<AnalysisError>() {
            return if a.is_bad_input() { 2 } else { 1 };
        }
        if let Some(r) = cause.downcast_ref::<ReportError>() {
            return if r.is_bad_input() { 2 } else { 1 };
        }
        if let Some(t) = cause.downcast_ref::<TrimError>() {
            return if matches!(t, TrimError::Request(_)) {
                2
            } else {
                1
            };
        }
        if let Some(m) = cause.downcast_ref::<ManifoldError>() {
            return if matches!(m, ManifoldError::Request(_)) {
                2
            } else {
                1
            };
        }
    }
    1
}

/// The whole chain on one line (`context: cause`), without repeating transparent wrappers.
pub fn one_line(e: &anyhow::Error) -> String {
    waverider_analysis::error::one_line(e.as_ref())
}
