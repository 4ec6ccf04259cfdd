//! A request to stop the running computations, shared by whoever asks (the CLI's SIGINT and
//! SIGTERM handler, the Python package on `KeyboardInterrupt`) and the loops that look at it.
//!
//! The request is process-wide: every flight checks it at each control instant, the region
//! check and the certificate's branch and bound between stages, so a computation stops
//! within one control period of the flight it is in (or one stage of the region check)
//! and returns [`AnalysisError::Interrupted`]. Nothing is written then: the files of a
//! run are written whole at its end ([`crate::atomic`]), a campaign's `runs.csv` line by
//! line (every completed line is kept, a resumed campaign carries on from it).
//!
//! ```
//! use waverider_analysis::interrupt;
//! interrupt::request();
//! assert!(interrupt::check().is_err());
//! interrupt::clear();
//! assert!(interrupt::check().is_ok());
//! ```

use crate::error::AnalysisError;
use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Asks every running computation to stop (async-signal-safe: one atomic store).
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Withdraws the request, before the next computation starts.
pub fn clear() {
    REQUESTED.store(false, Ordering::SeqCst);
}

/// Whether a stop was asked for (one relaxed atomic load: cheap enough for every step).
#[inline]
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// `Err(AnalysisError::Interrupted)` once a stop was asked for.
#[inline]
pub fn check() -> Result<(), AnalysisError> {
    if requested() {
        Err(AnalysisError::Interrupted)
    } else {
        Ok(())
    }
}
