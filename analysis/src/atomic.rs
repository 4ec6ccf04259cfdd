//! The one way this crate writes a file: whole, or not at all.
//!
//! [`write_with`] streams into a temporary file created next to the destination
//! ([`tempfile`], so the name is unique and the file is removed when dropped), flushes and
//! syncs it, then persists it onto the destination with a rename, which replaces an
//! existing file in one step. If the writer fails or panics midway, or the directory is
//! missing, the destination is left as it was and no temporary file is left behind. A
//! process killed outright never leaves a truncated destination either, only (at worst) a
//! hidden `.<name>.<random>.tmp` next to it. Errors name the destination path.
//!
//! Everything the project writes goes through here: CSV tables and JSON
//! ([`crate::output`]), and the figures and report pages of `waverider-report`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Buffer size of the writer handed to the closure, bytes.
const BUFFER_BYTES: usize = 1 << 20;

/// A file that could not be written whole; `path` is the destination, not the temporary.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {source}", path.display())]
pub struct WriteError {
    /// The destination file.
    pub path: PathBuf,
    /// The cause.
    #[source]
    pub source: std::io::Error,
}

/// Writes `path` whole from a closure that streams into a buffered writer.
///
/// The closure writes into a [`BufWriter`] over a temporary file in `path`'s directory
/// (hidden, named `.<file name>.<random>.tmp`); when it returns `Ok` the buffer is flushed,
/// the file synced and persisted (renamed) onto `path`, replacing any file there. On any
/// error, including one returned by the closure, the temporary file is removed and `path`
/// is left as it was. The directory must exist.
///
/// ```
/// use std::io::Write;
/// # let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("note.txt");
/// waverider_analysis::atomic::write_with(&path, |w| writeln!(w, "hello")).unwrap();
/// assert_eq!(std::fs::read(&path).unwrap(), b"hello\n");
/// ```
pub fn write_with<F>(path: &Path, write: F) -> Result<(), WriteError>
where
    F: FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
{
    let err = |source: std::io::Error| WriteError {
        path: path.to_path_buf(),
        source,
    };
    let name = path.file_name().ok_or_else(|| {
        err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the path has no file name",
        ))
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut prefix = std::ffi::OsString::from(".");
    prefix.push(name);
    prefix.push(".");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    // The mode a plain `File::create` gets (0o666 less the umask), not tempfile's private
    // 0o600: the result is an output file like any other.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let tmp = builder.tempfile_in(dir).map_err(err)?;
    // The open file for the writer, and the path that deletes the file when dropped (on
    // every early return below) unless persisted.
    let (file, tmp_path) = tmp.into_parts();
    let mut w = BufWriter::with_capacity(BUFFER_BYTES, file);
    write(&mut w).map_err(err)?;
    let file = w.into_inner().map_err(|e| err(e.into_error()))?;
    file.sync_all().map_err(err)?;
    drop(file);
    tmp_path.persist(path).map_err(|e| err(e.error))?;
    Ok(())
}

/// Writes `bytes` to `path` whole (see [`write_with`]).
pub fn write(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    write_with(path, |w| w.write_all(bytes))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A written file has the permissions of a file created by `File::create` in the same
    /// place (the umask applies), not the temporary file's owner-only mode.
    #[cfg(unix)]
    #[test]
    fn written_files_get_the_mode_of_a_created_file() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let plain = dir.path().join("plain.txt");
        std::fs::File::create(&plain).unwrap();
        let written = dir.path().join("written.txt");
        write(&written, b"x").unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&written), mode(&plain));
    }

    /// The sorted file names in `dir` (shared by the output tests).
    pub(crate) fn dir_names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn missing_directory_is_an_error_naming_the_path_and_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no-such-dir").join("f.txt");
        let err = write(&path, b"x").unwrap_err();
        assert_eq!(err.path, path);
        assert_eq!(err.source.kind(), std::io::ErrorKind::NotFound);
        assert!(
            err.to_string().contains(&path.display().to_string()),
            "{err}"
        );
        assert!(dir_names(dir.path()).is_empty());
    }

    #[test]
    fn failing_writer_leaves_no_target_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("new.csv");
        // More than the buffer, so that part of it reached the temporary file on disk.
        let chunk = vec![b'a'; BUFFER_BYTES + 10];
        let err = write_with(&path, |w| {
            w.write_all(&chunk)?;
            Err(std::io::Error::other("interrupted midway"))
        })
        .unwrap_err();
        assert_eq!(err.path, path);
        assert!(err.to_string().contains("interrupted midway"), "{err}");
        assert!(!path.exists());
        assert!(
            dir_names(dir.path()).is_empty(),
            "{:?}",
            dir_names(dir.path())
        );
    }

    #[test]
    fn failing_writer_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("keep.txt");
        write(&path, b"old").unwrap();
        write_with(&path, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("interrupted"))
        })
        .unwrap_err();
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert_eq!(dir_names(dir.path()), ["keep.txt"]);
    }

    #[test]
    fn panicking_writer_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.txt");
        let r = std::panic::catch_unwind(|| {
            let _ = write_with(&path, |w| {
                w.write_all(b"partial")?;
                panic!("writer panicked");
            });
        });
        assert!(r.is_err());
        assert!(dir_names(dir.path()).is_empty());
    }

    #[test]
    fn an_existing_file_is_replaced_whole() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.txt");
        write(&path, b"a much longer first version\n").unwrap();
        write(&path, b"short\n").unwrap();
        // No tail of the longer first version survives.
        assert_eq!(std::fs::read(&path).unwrap(), b"short\n");
        assert_eq!(dir_names(dir.path()), ["f.txt"]);
    }

    #[test]
    fn a_path_without_file_name_is_refused() {
        let err = write(Path::new("/"), b"x").unwrap_err();
        assert_eq!(err.source.kind(), std::io::ErrorKind::InvalidInput);
    }
}
