//! Reading an input file with a bound on its size, checked before it is read: a file the
//! workbench reads whole (a vehicle, gains, scenario, campaign or targets file, a
//! certificate) that is larger than any such file can be is refused with its size and the
//! limit, rather than read into memory.

use std::io::Read;
use std::path::Path;

/// The largest configuration file read (vehicle, gains, scenario, campaign, tuning
/// targets), bytes: the embedded vehicle file, tables included, is about 10 KB.
pub const MAX_CONFIG_BYTES: u64 = 8 << 20;

/// The largest certificate read, bytes: a format-2 certificate of the default problem is
/// about 0.4 MB, a format-1 one (every leaf's box written out) 135 MB.
pub const MAX_CERTIFICATE_BYTES: u64 = 256 << 20;

/// The text of `path`, refused (`InvalidData`, naming the size and the limit) when the file
/// is larger than `max_bytes`, or grows past it while it is read.
pub fn read_text(path: &Path, max_bytes: u64) -> std::io::Result<String> {
    let file = std::fs::File::open(path)?;
    let too_large = |len: u64| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "the file is {len} bytes, more than the {max_bytes} bytes such a file may have"
            ),
        )
    };
    let len = file.metadata()?.len();
    if len > max_bytes {
        return Err(too_large(len));
    }
    let mut text = String::with_capacity(len as usize);
    file.take(max_bytes + 1).read_to_string(&mut text)?;
    if text.len() as u64 > max_bytes {
        return Err(too_large(text.len() as u64));
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_over_the_bound_is_refused_by_its_size_and_one_within_is_read() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f.toml");
        std::fs::write(&p, "x = 1\n").unwrap();
        assert_eq!(read_text(&p, 6).unwrap(), "x = 1\n");
        let e = read_text(&p, 5).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        assert!(
            e.to_string().contains("6 bytes, more than the 5 bytes"),
            "{e}"
        );
    }
}
