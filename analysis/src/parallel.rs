//! Running parallel work on a chosen number of threads.

use crate::error::AnalysisError;

/// Runs `work` on rayon's global pool (`threads = None`: all cores) or on a pool of
/// `threads` workers. Zero threads, or a pool that cannot start, is an error naming
/// `threads`. Work that collects in index order gives the same result either way.
pub fn on_threads<T: Send>(
    threads: Option<usize>,
    work: impl FnOnce() -> T + Send,
) -> Result<T, AnalysisError> {
    match threads {
        None => Ok(work()),
        Some(0) => Err(AnalysisError::InvalidInput {
            name: "threads".into(),
            value: 0.0,
            reason: "must be at least 1".into(),
        }),
        Some(k) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(k)
            .build()
            .map_err(|e| AnalysisError::InvalidInput {
                name: "threads".into(),
                value: k as f64,
                reason: format!("cannot start the thread pool: {e}"),
            })?
            .install(work)),
    }
}
