//! `runs.csv` streamed: read line by line ([`RunsCsv`], a [`RunSource`] for the
//! statistics), rewritten in index order in bounded memory ([`write_sorted`]), and a
//! temporary one for a campaign without a directory ([`RunsSpool`]). Nothing here holds
//! more than [`SORT_BLOCK`] runs at once, whatever the number of runs.

use super::statistics::RunSource;
use super::{runs_csv_header, runs_csv_line, RunResult};
use crate::error::AnalysisError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Runs held in memory at once while a `runs.csv` that is not in index order is rewritten
/// in order (one pass over the file per block of indices).
pub const SORT_BLOCK: usize = 1 << 15;

fn io(path: &Path, source: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> AnalysisError {
    AnalysisError::Io {
        path: path.display().to_string(),
        source: std::io::Error::other(source),
    }
}

/// A `runs.csv` (header, one run per line), read line by line. A line that does not parse
/// (a run cut off by an interruption, an edited line) is skipped; a missing file has no
/// runs.
#[derive(Debug, Clone)]
pub struct RunsCsv {
    path: PathBuf,
}

impl RunsCsv {
    /// The file at `path`.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        RunsCsv { path: path.into() }
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Calls `each(line, run)` for every line that parses, with its line number in the
    /// file (the header is line 1), stopping at the first error `each` returns. Returns the
    /// number of lines skipped.
    pub fn scan(
        &self,
        each: &mut dyn FnMut(u64, RunResult) -> Result<(), AnalysisError>,
    ) -> Result<usize, AnalysisError> {
        if !self.path.exists() {
            return Ok(0);
        }
        let mut r = csv::ReaderBuilder::new()
            .flexible(true)
            .from_path(&self.path)
            .map_err(|e| io(&self.path, e))?;
        let headers = r.byte_headers().map_err(|e| io(&self.path, e))?.clone();
        let mut record = csv::ByteRecord::new();
        let mut skipped = 0;
        while r
            .read_byte_record(&mut record)
            .map_err(|e| io(&self.path, e))?
        {
            let line = record.position().map_or(0, |p| p.line());
            match record.deserialize::<RunResult>(Some(&headers)) {
                Ok(run) => each(line, run)?,
                Err(_) => skipped += 1,
            }
        }
        Ok(skipped)
    }
}

impl RunSource for RunsCsv {
    fn for_each_run(&self, each: &mut dyn FnMut(&RunResult)) -> Result<(), AnalysisError> {
        self.scan(&mut |_, r| {
            each(&r);
            Ok(())
        })
        .map(|_| ())
    }
}

/// Writes the runs of `sources` to `dest` (whole, atomically; `dest` may be one of them)
/// in index order, each index once (the first seen), every line in the canonical form of
/// [`runs_csv_line`]. Returns the number of runs written.
///
/// Sources already in increasing index order together (a campaign flown in one go) are
/// copied in one pass; otherwise (a resumed campaign, shards) one pass per
/// [`SORT_BLOCK`] indices gathers that block in memory and writes it in order.
pub fn write_sorted(sources: &[RunsCsv], dest: &Path) -> Result<usize, AnalysisError> {
    let mut increasing = true;
    let mut last: Option<usize> = None;
    let mut largest = 0usize;
    for s in sources {
        s.scan(&mut |_, r| {
            increasing &= last.is_none_or(|l| r.index > l);
            last = Some(r.index);
            largest = largest.max(r.index);
            Ok(())
        })?;
    }
    // One pass over every source.
    let pass = |each: &mut dyn FnMut(RunResult) -> Result<(), AnalysisError>| {
        sources
            .iter()
            .try_for_each(|s| s.scan(&mut |_, r| each(r)).map(|_| ()))
    };
    write_runs_with(dest, |put| {
        if increasing {
            return pass(&mut |r| put(&r));
        }
        let mut block: Vec<Option<RunResult>> = vec![None; SORT_BLOCK];
        for b in 0..largest / SORT_BLOCK + 1 {
            let start = b * SORT_BLOCK;
            pass(&mut |r| {
                if let Some(slot) = r.index.checked_sub(start).and_then(|k| block.get_mut(k)) {
                    slot.get_or_insert(r);
                }
                Ok(())
            })?;
            for r in block.iter_mut().filter_map(Option::take) {
                put(&r)?;
            }
        }
        Ok(())
    })
}

/// Writes `dest` whole (atomically) as a `runs.csv`: the header, then the line of each run
/// that `produce` hands to `put`, in that order. The first error of `produce` or `put` is
/// returned and `dest` is left as it was. Returns the number of runs written.
pub fn write_runs_with(
    dest: &Path,
    produce: impl FnOnce(
        &mut dyn FnMut(&RunResult) -> Result<(), AnalysisError>,
    ) -> Result<(), AnalysisError>,
) -> Result<usize, AnalysisError> {
    let mut written = 0usize;
    let mut failure: Option<AnalysisError> = None;
    crate::output::write_atomic_with(dest, |w| {
        w.write_all(runs_csv_header().as_bytes())?;
        let mut put = |r: &RunResult| {
            let line = runs_csv_line(r)?;
            w.write_all(line.as_bytes()).map_err(|e| io(dest, e))?;
            written += 1;
            Ok(())
        };
        produce(&mut put).map_err(|e| std::io::Error::other(failure.insert(e).to_string()))
    })
    .map_err(|e| failure.take().unwrap_or(e))?;
    Ok(written)
}

/// A temporary `runs.csv` (removed when dropped) for a campaign without a directory: its
/// runs are summarised from it, never all held in memory.
#[derive(Debug)]
pub struct RunsSpool {
    file: tempfile::NamedTempFile,
}

impl RunsSpool {
    /// A new spool holding the header only, in the system's temporary directory.
    pub fn new() -> Result<Self, AnalysisError> {
        let dir = std::env::temp_dir();
        let mut file = tempfile::Builder::new()
            .prefix(".waverider-runs.")
            .suffix(".csv")
            .tempfile_in(&dir)
            .map_err(|e| io(&dir, e))?;
        file.write_all(runs_csv_header().as_bytes())
            .map_err(|e| io(file.path(), e))?;
        Ok(RunsSpool { file })
    }

    /// The spool's path (for appending with [`super::RunsSink`]).
    pub fn path(&self) -> &Path {
        self.file.path()
    }

    /// The spool read as a `runs.csv`.
    pub fn runs(&self) -> RunsCsv {
        RunsCsv::new(self.file.path())
    }
}
