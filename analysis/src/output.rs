//! Output files: atomic writes and pretty JSON (the trajectory CSV is
//!
//! Every file is written whole through [`crate::atomic`] (a temporary file in the
//! destination directory, synced, then persisted onto its final name): an interrupted run
//! never leaves a truncated file, and a failed write removes its temporary file. Errors name
//! the final path.

use crate::error::AnalysisError;
use serde::Serialize;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

fn io_error(e: crate::atomic::WriteError) -> AnalysisError {
    AnalysisError::Io {
        path: e.path.display().to_string(),
        source: e.source,
    }
}

/// Writes `path` atomically from a closure that streams into a buffered writer.
///
/// [`crate::atomic::write_with`] with the crate's error: the closure writes into a
/// [`BufWriter`] over a temporary file in the same directory; when it succeeds the file is
/// synced and persisted onto `path`. On any error (including one returned by the closure)
/// the temporary file is removed, `path` is left as it was, and the error names `path`.
/// The directory must exist.
pub fn write_atomic_with<F>(path: &Path, write: F) -> Result<(), AnalysisError>
where
    F: FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
{
    crate::atomic::write_with(path, write).map_err(io_error)
}

/// Writes `bytes` to `path` atomically (temporary file in the same directory, then rename).
///
/// ```
/// # let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("note.txt");
/// waverider_analysis::output::write_atomic(&path, b"hello\n").unwrap();
/// assert_eq!(std::fs::read(&path).unwrap(), b"hello\n");
/// ```
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), AnalysisError> {
    crate::atomic::write(path, bytes).map_err(io_error)
}

/// Writes `value` to `path` as pretty-printed JSON with a final newline, atomically.
/// Non-finite floats become `null` (serde_json's rule).
pub fn write_json<T: Serialize + ?Sized>(value: &T, path: &Path) -> Result<(), AnalysisError> {
    write_atomic_with(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value)?;
        w.write_all(b"\n")
    })
}

/// Writes `value` to `path` as compact JSON (one line, then a newline), atomically: for
/// large machine-read files such as a certificate's leaves, where pretty printing would
/// put every number on a line of its own.
pub fn write_json_compact<T: Serialize + ?Sized>(
    value: &T,
    path: &Path,
) -> Result<(), AnalysisError> {
    write_atomic_with(path, |w| {
        serde_json::to_writer(&mut *w, value)?;
        w.write_all(b"\n")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::atomic::tests::dir_names;

    #[test]
    fn no_temporary_file_is_left_behind() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.json");
        write_json(&serde_json::json!({"x": [0.5, -0.0]}), &path).unwrap();
        // Overwrite an existing file.
        write_json(&vec![1.0, 2.0], &path).unwrap();
        write_atomic_with(&dir.path().join("t.csv"), |w| w.write_all(b"a,b\n1,2\n")).unwrap();
        write_atomic(&dir.path().join("raw.bin"), &[0, 1, 2]).unwrap();
        assert_eq!(dir_names(dir.path()), ["out.json", "raw.bin", "t.csv"]);
        let v: Vec<f64> = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(v, [1.0, 2.0]);
    }

    #[test]
    fn failing_writer_removes_its_temporary_and_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("keep.txt");
        write_atomic(&path, b"old").unwrap();
        let err = write_atomic_with(&path, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("interrupted"))
        })
        .unwrap_err();
        assert!(err.to_string().contains("keep.txt"), "{err}");
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert_eq!(dir_names(dir.path()), ["keep.txt"]);
    }

    #[test]
    fn json_is_pretty() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("v.json");
        write_json(&serde_json::json!({"a": 1, "b": [1, 2]}), &path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("\n  \"a\": 1"), "{text}");
        assert!(text.ends_with("}\n"));
    }

    #[test]
    fn missing_directory_error_names_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no-such-dir").join("traj.csv");
        for err in [
            write_json(&1.0, &path).unwrap_err(),
            write_atomic(&path, b"x").unwrap_err(),
        ] {
            assert!(matches!(err, AnalysisError::Io { .. }), "{err:?}");
            let msg = err.to_string();
            assert!(msg.contains(&path.display().to_string()), "{msg}");
        }
    }
}
