//! Output files: atomic writes, pretty JSON, and CSV tables as serde rows.
//!
//! Every table is written by [`write_csv`] (or, in memory, [`csv_string`]): one serde row
//! per line through [`csv::Writer`] (RFC 4180 quoting where needed), under a header given by
//! the caller, which is written even when there are no rows. Floats serialised as `f64` get
//! the `csv` crate's shortest round-trip form (`1.0`, `1e-7`); a column that keeps Rust's
//! `Display` form (`1`, `0.0000001`) wraps its values in [`Plain`], one in scientific
//! notation in [`Sci`].
//!
//! Every file is written whole through [`crate::atomic`] (a temporary file in the
//! destination directory, synced, then persisted onto its final name): an interrupted run
//! never leaves a truncated file, and a failed write removes its temporary file. Errors name
//! the final path.

use crate::error::AnalysisError;
use serde::{Serialize, Serializer};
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

/// An `f64` CSV field written as Rust's `Display` writes it: `1`, `0.5`, `0.0000001`,
/// `NaN`, `inf` (the shortest form that parses back, without exponent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plain(pub f64);

impl Serialize for Plain {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&self.0)
    }
}

/// An `f64` CSV field in Rust's `LowerExp` form: `1.5e-7`, `0e0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sci(pub f64);

impl Serialize for Sci {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&format_args!("{:e}", self.0))
    }
}

/// Streams `header` and then one CSV record per row into `w` through [`csv::Writer`].
/// A row is any serde value the `csv` crate writes as one record (a struct of scalars,
/// options, and tuples or arrays of them); its field names are not used, `header` is.
pub fn write_csv_to<W, R, I>(w: W, header: &[&str], rows: I) -> Result<(), csv::Error>
where
    W: Write,
    R: Serialize,
    I: IntoIterator<Item = R>,
{
    let mut out = csv::WriterBuilder::new().has_headers(false).from_writer(w);
    out.write_record(header)?;
    for r in rows {
        out.serialize(r)?;
    }
    out.flush()?;
    Ok(())
}

/// [`write_csv_to`] into a string.
pub fn csv_string<R, I>(header: &[&str], rows: I) -> Result<String, AnalysisError>
where
    R: Serialize,
    I: IntoIterator<Item = R>,
{
    let mut bytes = Vec::new();
    write_csv_to(&mut bytes, header, rows).map_err(|e| csv_error("memory", e))?;
    Ok(String::from_utf8(bytes).expect("CSV of UTF-8 fields is UTF-8"))
}

/// Writes `header` and `rows` to `path` as CSV ([`write_csv_to`]), atomically.
pub fn write_csv<R, I>(path: &Path, header: &[&str], rows: I) -> Result<(), AnalysisError>
where
    R: Serialize,
    I: IntoIterator<Item = R>,
{
    write_atomic_with(path, |w| {
        write_csv_to(&mut *w, header, rows).map_err(|e| match e.into_kind() {
            csv::ErrorKind::Io(io) => io,
            other => std::io::Error::other(format!("{other:?}")),
        })
    })
}

fn csv_error(path: &str, e: csv::Error) -> AnalysisError {
    AnalysisError::Io {
        path: path.to_string(),
        source: match e.into_kind() {
            csv::ErrorKind::Io(io) => io,
            other => std::io::Error::other(format!("{other:?}")),
        },
    }
}

/// The names of a serde row type's fields as the `csv` crate writes them in a header
/// (for tests that check a header constant against its row type).
pub fn csv_field_names<R: Serialize>(row: &R) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.serialize(row).expect("a row serialises into memory");
    let bytes = w.into_inner().expect("an in-memory writer flushes");
    let text = String::from_utf8(bytes).expect("field names are UTF-8");
    text.lines().next().unwrap_or_default().to_string()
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

    /// `Plain` keeps `Display`, `Sci` keeps `LowerExp`, a bare `f64` gets the csv crate's
    /// form; options are empty when absent; fields with a comma, quote or newline are
    /// quoted (RFC 4180), others not; the header is written without rows too.
    #[test]
    fn csv_rows_keep_their_number_forms_and_quote_only_where_needed() {
        #[derive(Serialize)]
        struct Row<'a> {
            plain: Plain,
            sci: Sci,
            bare: f64,
            opt: Option<Plain>,
            text: &'a str,
            flag: u8,
        }
        let rows = [
            Row {
                plain: Plain(1e-7),
                sci: Sci(1.5e-7),
                bare: 1.0,
                opt: None,
                text: "a,b",
                flag: 1,
            },
            Row {
                plain: Plain(1.0),
                sci: Sci(0.0),
                bare: 1e-7,
                opt: Some(Plain(f64::NAN)),
                text: "say \"hi\"",
                flag: 0,
            },
        ];
        let h = ["plain", "sci", "bare", "opt", "text", "flag"];
        assert_eq!(
            csv_string(&h, &rows).unwrap(),
            "plain,sci,bare,opt,text,flag\n\
             0.0000001,1.5e-7,1.0,,\"a,b\",1\n\
             1,0e0,1e-7,NaN,\"say \"\"hi\"\"\",0\n"
        );
        assert_eq!(csv_field_names(&rows[0]), h.join(","));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("empty.csv");
        write_csv(&path, &h, std::iter::empty::<Row>()).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "plain,sci,bare,opt,text,flag\n"
        );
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
