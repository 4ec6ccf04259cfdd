//! Regression anchors: every command of `tests/golden/commands.txt` prints what the binary of
//! commit e264b8f printed (recorded before the flight-core restructuring, issue 6, whose
//! trims and flights had been checked against an independent implementation).
//!
//! Tables must match to the last printed digit. JSON and CSV are compared number by number
//! to 1e-12 relative (plus 1e-300 absolute): a reassociated floating-point sum may move the
//! last bit, nothing more. Run with `WAVERIDER_BLESS=1` to re-record after an intentional
//! change, and say in the commit why the numbers moved.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

const REL_TOL: f64 = 1e-12;

struct Case {
    name: String,
    args: Vec<String>,
    file: Option<String>,
}

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn cases() -> Vec<Case> {
    let text = std::fs::read_to_string(golden_dir().join("commands.txt")).unwrap();
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| {
            let mut parts = l.split('|').map(str::trim);
            let name = parts.next().unwrap().to_string();
            let args = parts
                .next()
                .unwrap_or_else(|| panic!("no arguments in {l:?}"))
                .split_whitespace()
                .map(String::from)
                .collect();
            let file = parts
                .next()
                .map(|f| f.strip_prefix("file=").expect("file=NAME").to_string());
            Case { name, args, file }
        })
        .collect()
}

/// Runs one case and returns what is compared: stdout, or the named output file.
fn produce(case: &Case) -> String {
    let out_dir = tempfile::tempdir().unwrap();
    let mut args = case.args.clone();
    if case.file.is_some() {
        args.push("--out".into());
        args.push(out_dir.path().display().to_string());
    }
    let o = Command::new(env!("CARGO_BIN_EXE_waverider"))
        .args(&args)
        .output()
        .expect("the binary runs");
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}: {:?} failed: {}",
        case.name,
        args,
        String::from_utf8_lossy(&o.stderr)
    );
    match &case.file {
        None => String::from_utf8(o.stdout).unwrap(),
        Some(f) => std::fs::read_to_string(out_dir.path().join(f)).unwrap(),
    }
}

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= REL_TOL * a.abs().max(b.abs()) + 1e-300 || (a.is_nan() && b.is_nan())
}

fn compare_json(path: &str, a: &Value, b: &Value, diffs: &mut Vec<String>) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if !close(x, y) {
                diffs.push(format!("{path}: {x} (now) vs {y} (recorded)"));
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                compare_json(&format!("{path}[{i}]"), u, v, diffs);
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            for (k, v) in y {
                match x.get(k) {
                    Some(u) => compare_json(&format!("{path}.{k}"), u, v, diffs),
                    None => diffs.push(format!("{path}.{k}: missing now")),
                }
            }
        }
        _ if a == b => {}
        _ => diffs.push(format!("{path}: {a} (now) vs {b} (recorded)")),
    }
}

fn compare_csv(now: &str, recorded: &str, diffs: &mut Vec<String>) {
    let (a, b): (Vec<&str>, Vec<&str>) = (now.lines().collect(), recorded.lines().collect());
    if a.len() != b.len() {
        diffs.push(format!("{} rows now, {} recorded", a.len(), b.len()));
        return;
    }
    for (row, (x, y)) in a.iter().zip(&b).enumerate() {
        for (col, (u, v)) in x.split(',').zip(y.split(',')).enumerate() {
            let same = match (u.parse::<f64>(), v.parse::<f64>()) {
                (Ok(p), Ok(q)) => close(p, q),
                _ => u == v,
            };
            if !same && diffs.len() < 20 {
                diffs.push(format!(
                    "row {row} column {col}: {u} (now) vs {v} (recorded)"
                ));
            }
        }
        if x.split(',').count() != y.split(',').count() {
            diffs.push(format!("row {row}: column count differs"));
        }
    }
}

#[test]
fn every_recorded_output_is_unchanged() {
    let bless = std::env::var_os("WAVERIDER_BLESS").is_some();
    let mut failures = Vec::new();
    for case in cases() {
        let now = produce(&case);
        let path = golden_dir().join(format!("{}.out", case.name));
        if bless {
            std::fs::write(&path, &now).unwrap();
            continue;
        }
        let recorded = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("{}: {e} (record with WAVERIDER_BLESS=1)", path.display()));
        let mut diffs = Vec::new();
        if case.file.is_some() {
            compare_csv(&now, &recorded, &mut diffs);
        } else if recorded.trim_start().starts_with('{') {
            let a: Value = serde_json::from_str(&now).unwrap();
            let b: Value = serde_json::from_str(&recorded).unwrap();
            compare_json("", &a, &b, &mut diffs);
        } else if now != recorded {
            diffs.push(format!(
                "table differs:\n--- now\n{now}\n--- recorded\n{recorded}"
            ));
        }
        if !diffs.is_empty() {
            failures.push(format!("{}: {}", case.name, diffs.join("\n  ")));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
