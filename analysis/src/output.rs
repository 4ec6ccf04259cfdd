//! Output files: atomic writes, the trajectory CSV and pretty JSON.
//!
//! Every file is written whole through [`crate::atomic`] (a temporary file in the
//! destination directory, synced, then persisted onto its final name): an interrupted run
//! never leaves a truncated file, and a failed write removes its temporary file. Errors name
//! the final path.

use crate::error::AnalysisError;
use crate::sim::Trajectory;
use serde::Serialize;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// Header of the trajectory CSV: the state and inputs, then the extra columns.
pub const TRAJECTORY_CSV_HEADER: &str = "t_s,altitude_m,speed_mps,mach,gamma_deg,theta_deg,alpha_deg,q_deg_s,eta,delta_deg,mass_kg,w0,w1,w2,distance_km,reference_altitude_m,reference_mach,theta_c_deg,saturation_bits";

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

/// Checks that every column of `traj` has as many samples as `t_s`, naming the first that
/// does not.
fn check_lengths(traj: &Trajectory) -> Result<usize, AnalysisError> {
    let n = traj.t_s.len();
    let columns: [(&str, usize); 19] = [
        ("t_s", traj.t_s.len()),
        ("altitude_m", traj.altitude_m.len()),
        ("speed_mps", traj.speed_mps.len()),
        ("mach", traj.mach.len()),
        ("gamma_deg", traj.gamma_deg.len()),
        ("theta_deg", traj.theta_deg.len()),
        ("alpha_deg", traj.alpha_deg.len()),
        ("q_deg_s", traj.q_deg_s.len()),
        ("eta", traj.eta.len()),
        ("delta_deg", traj.delta_deg.len()),
        ("mass_kg", traj.mass_kg.len()),
        ("w0", traj.w0.len()),
        ("w1", traj.w1.len()),
        ("w2", traj.w2.len()),
        ("distance_km", traj.distance_km.len()),
        ("reference_altitude_m", traj.reference_altitude_m.len()),
        ("reference_mach", traj.reference_mach.len()),
        ("theta_c_deg", traj.theta_c_deg.len()),
        ("saturation_bits", traj.saturation_bits.len()),
    ];
    for (name, len) in columns {
        if len != n {
            return Err(AnalysisError::Input(format!(
                "trajectory column {name} has {len} samples but t_s has {n}"
            )));
        }
    }
    Ok(n)
}

/// Streams the trajectory as CSV into `w`: [`TRAJECTORY_CSV_HEADER`], then one row per
/// sample.
///
/// Numbers are written as the shortest decimal that parses back to the same `f64` (the
/// `zmij` formatter, Schubfach: `20000.0`, `0.01`, `6.244040071156647e-9`); `-0.0` keeps its
/// sign and non-finite values appear as `NaN`, `inf`, `-inf`, all of which
/// `str::parse::<f64>` reads back exactly. A 500 001-row trajectory (150 MB) takes about
/// 0.4 s to format and 0.8 s to write to disk in a release build. Columns of unequal
/// length are refused, naming the column.
pub fn write_trajectory_csv_to<W: Write>(
    traj: &Trajectory,
    w: &mut W,
) -> Result<(), AnalysisError> {
    let n = check_lengths(traj)?;
    let io = |e: std::io::Error| AnalysisError::Io {
        path: "<trajectory CSV stream>".into(),
        source: e,
    };
    write_rows(traj, n, w).map_err(io)
}

fn write_rows<W: Write>(traj: &Trajectory, n: usize, w: &mut W) -> std::io::Result<()> {
    w.write_all(TRAJECTORY_CSV_HEADER.as_bytes())?;
    w.write_all(b"\n")?;
    let cols: [&[f64]; 18] = [
        &traj.t_s,
        &traj.altitude_m,
        &traj.speed_mps,
        &traj.mach,
        &traj.gamma_deg,
        &traj.theta_deg,
        &traj.alpha_deg,
        &traj.q_deg_s,
        &traj.eta,
        &traj.delta_deg,
        &traj.mass_kg,
        &traj.w0,
        &traj.w1,
        &traj.w2,
        &traj.distance_km,
        &traj.reference_altitude_m,
        &traj.reference_mach,
        &traj.theta_c_deg,
    ];
    // One row at a time into a reused buffer, then one write per row.
    let mut row: Vec<u8> = Vec::with_capacity(512);
    let mut num = zmij::Buffer::new();
    for i in 0..n {
        row.clear();
        for c in cols {
            row.extend_from_slice(num.format(c[i]).as_bytes());
            row.push(b',');
        }
        push_u8(&mut row, traj.saturation_bits[i]);
        row.push(b'\n');
        w.write_all(&row)?;
    }
    Ok(())
}

/// Appends the decimal digits of `v`.
fn push_u8(out: &mut Vec<u8>, v: u8) {
    if v >= 100 {
        out.push(b'0' + v / 100);
    }
    if v >= 10 {
        out.push(b'0' + (v / 10) % 10);
    }
    out.push(b'0' + v % 10);
}

/// Writes the trajectory to `path` as CSV (see [`write_trajectory_csv_to`]), atomically.
pub fn write_trajectory_csv(traj: &Trajectory, path: &Path) -> Result<(), AnalysisError> {
    let n = check_lengths(traj)?;
    write_atomic_with(path, |w| write_rows(traj, n, w))
}

/// Writes `value` to `path` as pretty-printed JSON with a final newline, atomically.
/// Non-finite floats become `null` (serde_json's rule).
pub fn write_json<T: Serialize + ?Sized>(value: &T, path: &Path) -> Result<(), AnalysisError> {
    write_atomic_with(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value)?;
        w.write_all(b"\n")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small trajectory whose values exercise the formatting: long fractions, tiny and
    /// huge magnitudes, negative zero, integers.
    fn small_trajectory() -> Trajectory {
        let n = 7;
        let f = |k: f64| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    let x = i as f64;
                    k * (x * 0.1 + 1.0 / 3.0) * 10f64.powi(i as i32 * 7 - 21)
                })
                .collect()
        };
        Trajectory {
            t_s: (0..n).map(|i| i as f64 * 0.01).collect(),
            altitude_m: f(2.0e4),
            speed_mps: f(1.2e3),
            mach: f(4.0),
            gamma_deg: vec![
                -0.0,
                0.0,
                1e-300,
                -1e300,
                f64::MIN_POSITIVE,
                f64::MAX,
                5e-324,
            ],
            theta_deg: f(-1.0),
            alpha_deg: f(std::f64::consts::PI),
            q_deg_s: f(-0.1),
            eta: f(0.7),
            delta_deg: f(1.0 / 7.0),
            mass_kg: f(5000.0),
            w0: f(1e-9),
            w1: f(1e9),
            w2: f(0.5),
            distance_km: f(1.0),
            reference_altitude_m: vec![20_000.0; n],
            reference_mach: vec![4.0; n],
            theta_c_deg: f(2.0),
            saturation_bits: vec![0, 1, 9, 10, 99, 100, 255],
        }
    }

    fn parse_csv(text: &str) -> (String, Trajectory) {
        let mut lines = text.lines();
        let header = lines.next().unwrap().to_string();
        let mut t = Trajectory::default();
        for line in lines {
            let v: Vec<&str> = line.split(',').collect();
            assert_eq!(v.len(), 19, "row {line:?}");
            let p = |i: usize| v[i].parse::<f64>().unwrap();
            t.t_s.push(p(0));
            t.altitude_m.push(p(1));
            t.speed_mps.push(p(2));
            t.mach.push(p(3));
            t.gamma_deg.push(p(4));
            t.theta_deg.push(p(5));
            t.alpha_deg.push(p(6));
            t.q_deg_s.push(p(7));
            t.eta.push(p(8));
            t.delta_deg.push(p(9));
            t.mass_kg.push(p(10));
            t.w0.push(p(11));
            t.w1.push(p(12));
            t.w2.push(p(13));
            t.distance_km.push(p(14));
            t.reference_altitude_m.push(p(15));
            t.reference_mach.push(p(16));
            t.theta_c_deg.push(p(17));
            t.saturation_bits.push(v[18].parse().unwrap());
        }
        (header, t)
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    fn dir_names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn csv_round_trips_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("traj.csv");
        let traj = small_trajectory();
        write_trajectory_csv(&traj, &path).unwrap();
        let (header, back) = parse_csv(&std::fs::read_to_string(&path).unwrap());
        assert_eq!(header, TRAJECTORY_CSV_HEADER);
        assert_eq!(back.len(), traj.len());
        // Bit-exact, so that −0 keeps its sign (PartialEq would equate it with +0).
        assert_eq!(bits(&back.gamma_deg), bits(&traj.gamma_deg));
        assert_eq!(back, traj);
    }

    #[test]
    fn csv_header_is_the_documented_one() {
        let mut buf = Vec::new();
        write_trajectory_csv_to(&Trajectory::default(), &mut buf).unwrap();
        assert_eq!(
            String::from_utf8(buf).unwrap(),
            "t_s,altitude_m,speed_mps,mach,gamma_deg,theta_deg,alpha_deg,q_deg_s,eta,delta_deg,mass_kg,w0,w1,w2,\
             distance_km,reference_altitude_m,reference_mach,theta_c_deg,saturation_bits\n"
        );
    }

    #[test]
    fn non_finite_values_round_trip() {
        let mut traj = small_trajectory();
        traj.w2[1] = f64::NAN;
        traj.w2[2] = f64::INFINITY;
        traj.w2[3] = f64::NEG_INFINITY;
        let mut buf = Vec::new();
        write_trajectory_csv_to(&traj, &mut buf).unwrap();
        let (_, back) = parse_csv(std::str::from_utf8(&buf).unwrap());
        assert!(back.w2[1].is_nan());
        assert_eq!(back.w2[2], f64::INFINITY);
        assert_eq!(back.w2[3], f64::NEG_INFINITY);
    }

    #[test]
    fn unequal_columns_are_refused_by_name() {
        let mut traj = small_trajectory();
        traj.w1.pop();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.csv");
        let err = write_trajectory_csv(&traj, &path).unwrap_err();
        assert!(err.to_string().contains("w1"), "{err}");
        assert!(!path.exists());
        assert!(dir_names(dir.path()).is_empty());
    }

    #[test]
    fn no_temporary_file_is_left_behind() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.json");
        write_json(&small_trajectory(), &path).unwrap();
        // Overwrite an existing file.
        write_json(&vec![1.0, 2.0], &path).unwrap();
        write_trajectory_csv(&small_trajectory(), &dir.path().join("t.csv")).unwrap();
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
            write_trajectory_csv(&small_trajectory(), &path).unwrap_err(),
            write_json(&1.0, &path).unwrap_err(),
            write_atomic(&path, b"x").unwrap_err(),
        ] {
            assert!(matches!(err, AnalysisError::Io { .. }), "{err:?}");
            let msg = err.to_string();
            assert!(msg.contains(&path.display().to_string()), "{msg}");
        }
    }
}
