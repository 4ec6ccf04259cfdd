//! Long calls: on a worker thread with the GIL released, progress to a Python callback,
//! Ctrl-C within a fraction of a second.
//!
//! The calling thread waits for the worker in slices of [`POLL`] with the GIL released;
//! between slices it takes the GIL, hands the latest progress to the callback and runs the
//! interpreter's signal handlers (`PyErr_CheckSignals`). A `KeyboardInterrupt` there (or an
//! exception raised by the callback) asks the library to stop
//! ([`waverider_analysis::interrupt`]): every flight checks the request at each control
//! instant, so the worker returns `Interrupted` within a control period, having written
//! nothing; the exception is then raised in Python.

use crate::errors::{panic_message, Failure, WaveriderError};
use pyo3::prelude::*;
use std::path::Path;
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use waverider_analysis::interrupt;

/// How long the caller waits with the GIL released before it looks at signals again.
const POLL: Duration = Duration::from_millis(50);

/// Least time between two progress reports handed to Python.
const REPORT_EVERY: Duration = Duration::from_millis(100);

/// What a long call reports: `(done, total)` in the call's own unit (simulated seconds,
/// runs, iterations). `Sync`: the library may report from its worker threads.
pub type Report<'a> = &'a (dyn Fn(f64, f64) + Sync);

/// Runs `work` on a worker thread with the GIL released (see the module documentation);
/// `progress`, if given, is called as `progress(done, total)` at most every 0.1 s and once
/// at the end. `work` records every file it writes (under `out`) in its [`Written`]: when
/// the call is interrupted after some were written, they are removed again (and `out` too
/// if this call created it and it is left empty), so that an interrupted call writes
/// nothing. Returns the result and the files written.
pub fn detached<T: Send>(
    py: Python<'_>,
    progress: Option<&Bound<'_, PyAny>>,
    out: Option<&Path>,
    work: impl FnOnce(Report<'_>, &Written) -> Result<T, Failure> + Send,
) -> PyResult<(T, Vec<String>)> {
    let before = out.map(Tree::of);
    let written = Written::default();
    let written_ref = &written;
    let (tx, rx) = channel::<(f64, f64)>();
    std::thread::scope(|scope| {
        let worker = scope.spawn(move || {
            let last: Mutex<Option<Instant>> = Mutex::new(None);
            let report = move |done: f64, total: f64| {
                let mut last = last.lock().unwrap_or_else(|e| e.into_inner());
                let due = last.is_none_or(|t| t.elapsed() >= REPORT_EVERY) || done >= total;
                if due {
                    *last = Some(Instant::now());
                    let _ = tx.send((done, total));
                }
            };
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(&report, written_ref)))
        });
        let mut rx = rx;
        let mut stop: Option<PyErr> = None;
        loop {
            let (message, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
            rx = back;
            match message {
                Ok((done, total)) => {
                    if let (None, Some(callback)) = (&stop, progress) {
                        if let Err(e) = callback.call1((done, total)) {
                            interrupt::request();
                            stop = Some(e);
                        }
                    }
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            if stop.is_none() {
                if let Err(e) = py.check_signals() {
                    interrupt::request();
                    stop = Some(e);
                }
            }
        }
        // The worker dropped its sender: it has returned (or unwound).
        let outcome = py.detach(move || worker.join());
        let files = written.take();
        if let Some(e) = stop {
            interrupt::clear();
            for f in &files {
                let _ = std::fs::remove_file(f);
            }
            // Whatever else the call created under `out` (the report writes many files).
            if let (Some(dir), Some(before)) = (out, &before) {
                before.remove_what_is_new(dir);
            }
            return Err(e);
        }
        match outcome {
            Ok(Ok(result)) => result.map(|r| (r, files)).map_err(PyErr::from),
            Ok(Err(payload)) | Err(payload) => {
                Err(WaveriderError::new_err(panic_message(payload.as_ref())))
            }
        }
    })
}

/// The files a long call has written, in order.
#[derive(Default)]
pub struct Written(Mutex<Vec<String>>);

impl Written {
    /// Records a file just written.
    pub fn push(&self, path: &Path) {
        self.0
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(path.display().to_string());
    }

    /// Runs a writer of several files (`waverider_report::outputs`), recording every file
    /// it wrote, also when it stops half-way.
    pub fn record(
        &self,
        write: impl FnOnce(&mut Vec<std::path::PathBuf>) -> Result<(), waverider_report::ReportError>,
    ) -> Result<(), Failure> {
        let mut paths = Vec::new();
        let result = write(&mut paths);
        for p in &paths {
            self.push(p);
        }
        result.map_err(Failure::from)
    }

    fn take(&self) -> Vec<String> {
        std::mem::take(&mut *self.0.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

/// The files and directories under a directory (all of them, recursively): what a call
/// found there before it started.
struct Tree {
    paths: std::collections::HashSet<std::path::PathBuf>,
}

impl Tree {
    fn of(dir: &Path) -> Tree {
        let mut paths = std::collections::HashSet::new();
        walk(dir, &mut |p| {
            paths.insert(p.to_path_buf());
        });
        Tree { paths }
    }

    /// Removes the files under `dir` that were not there before, then the directories
    /// (deepest first) that were not there before and are now empty, `dir` included.
    fn remove_what_is_new(&self, dir: &Path) {
        let mut dirs = Vec::new();
        walk(dir, &mut |p| {
            if self.paths.contains(p) {
                return;
            }
            if p.is_dir() {
                dirs.push(p.to_path_buf());
            } else {
                let _ = std::fs::remove_file(p);
            }
        });
        dirs.sort_by_key(|d| std::cmp::Reverse(d.components().count()));
        for d in dirs {
            let _ = std::fs::remove_dir(d);
        }
    }
}

/// Calls `f` on `dir` (if it exists) and on everything under it; symbolic links are not
/// followed.
fn walk(dir: &Path, f: &mut dyn FnMut(&Path)) {
    if !dir.is_dir() {
        return;
    }
    f(dir);
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        match e.file_type() {
            Ok(t) if t.is_dir() => walk(&p, f),
            Ok(_) => f(&p),
            Err(_) => {}
        }
    }
}
