//! SIGINT and SIGTERM during the long commands with `--out`: the command stops within a
//! second or two (exit code 130, one `error:` line), and every file left in the directory
//! is whole — it parses as what its name says (JSON, CSV, TOML, PNG, SVG, HTML, Markdown) —
//! with no temporary file beside it. A campaign keeps the runs it finished in `runs.csv`,
//! and `--resume` carries on from them.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn start(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_waverider"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the CLI starts")
}

/// Sends `signal` (`INT` or `TERM`) to `child` after `after`, waits for it at most `limit`,
/// and returns its exit code, stderr and how long it took to stop after the signal.
fn interrupt(
    mut child: Child,
    signal: &str,
    after: Duration,
    limit: Duration,
) -> (i32, String, Duration) {
    std::thread::sleep(after);
    assert!(
        child.try_wait().expect("waits").is_none(),
        "the command finished before the signal: give it more work"
    );
    let status = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success());
    let sent = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("waits") {
            let stopped = sent.elapsed();
            let mut stderr = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .expect("piped")
                .read_to_string(&mut stderr)
                .expect("reads");
            return (status.code().unwrap_or(-1), stderr, stopped);
        }
        if sent.elapsed() > limit {
            let _ = child.kill();
            panic!("the command did not stop within {limit:?} of SIG{signal}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Every file under `dir`, recursively.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(files(&p));
            } else {
                out.push(p);
            }
        }
    }
    out
}

/// Asserts that every file under `dir` is whole, and returns how many there are.
fn assert_whole(dir: &Path) -> usize {
    let all = files(dir);
    for p in &all {
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        let bytes = std::fs::read(p).unwrap();
        assert!(
            !name.starts_with(".tmp"),
            "a temporary file was left behind: {}",
            p.display()
        );
        let text = || String::from_utf8(bytes.clone()).expect("text is UTF-8");
        match p.extension().and_then(|e| e.to_str()) {
            Some("json") => {
                serde_json::from_slice::<serde_json::Value>(&bytes)
                    .unwrap_or_else(|e| panic!("{} is not whole JSON: {e}", p.display()));
            }
            Some("csv") => {
                let t = text();
                assert!(t.ends_with('\n'), "{} ends mid-line", p.display());
                let mut lines = t.lines();
                let columns = lines.next().expect("a header").split(',').count();
                for l in lines {
                    assert_eq!(l.split(',').count(), columns, "{}: {l}", p.display());
                }
            }
            Some("toml") => {
                toml::from_str::<toml::Value>(&text())
                    .unwrap_or_else(|e| panic!("{} is not whole TOML: {e}", p.display()));
            }
            Some("png") => {
                image::load_from_memory(&bytes)
                    .unwrap_or_else(|e| panic!("{} is not a whole PNG: {e}", p.display()));
            }
            Some("svg") => assert!(text().trim_end().ends_with("</svg>"), "{}", p.display()),
            Some("html") => assert!(text().trim_end().ends_with("</html>"), "{}", p.display()),
            Some("md") => assert!(!text().is_empty(), "{}", p.display()),
            _ if name == ".waverider.lock" => {
                panic!("the campaign lock was left behind: {}", p.display())
            }
            _ => panic!("unexpected file {}", p.display()),
        }
    }
    all.len()
}

fn check_stopped(code: i32, stderr: &str, stopped: Duration) {
    assert_eq!(code, 130, "exit code after the signal; stderr: {stderr}");
    let errors: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("error: "))
        .collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert!(errors[0].contains("interrupted"), "{stderr}");
    assert!(
        stopped < Duration::from_secs(3),
        "stopped {stopped:?} after the signal"
    );
}

/// Runs `args --out DIR` (DIR fresh, in a temporary directory that the returned guard
/// keeps), sends `signal` after `after_ms`, and checks that the command stopped as an
/// interruption must ([`check_stopped`]); returns the guard and DIR.
fn interrupted(args: &[&str], signal: &str, after_ms: u64) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let child = start(&[args, &["--out", out.to_str().unwrap()]].concat());
    let (code, stderr, stopped) = interrupt(
        child,
        signal,
        Duration::from_millis(after_ms),
        Duration::from_secs(10),
    );
    check_stopped(code, &stderr, stopped);
    (dir, out)
}

#[test]
fn sigint_during_a_long_simulation_leaves_nothing_but_whole_files() {
    let (_dir, out) = interrupted(
        &["simulate", "--scenario", "paper-cruise", "--dt", "0.0005"],
        "INT",
        700,
    );
    assert_eq!(
        assert_whole(&out),
        0,
        "an interrupted flight writes nothing"
    );
}

#[test]
fn sigterm_during_the_report_leaves_only_whole_files() {
    let (_dir, out) = interrupted(&["report"], "TERM", 1500);
    assert_whole(&out);
}

#[test]
fn sigint_during_a_campaign_keeps_its_finished_runs_and_resumes_from_them() {
    let args = [
        "montecarlo",
        "--scenario",
        "paper-cruise",
        "--runs",
        "12",
        "--seed",
        "3",
    ];
    let (_dir, out) = interrupted(&args, "INT", 1500);
    let o = out.to_str().unwrap();
    assert_whole(&out);
    let kept = std::fs::read_to_string(out.join("runs.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert!(
        kept < 12,
        "{kept} runs kept of 12: the campaign was not interrupted"
    );
    // A resumed campaign flies only the runs it lacks, and then holds all of them.
    let resumed = Command::new(env!("CARGO_BIN_EXE_waverider"))
        .args([&args[..], &["--resume", o, "--json"]].concat())
        .output()
        .unwrap();
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&resumed.stdout).unwrap();
    assert_eq!(doc["runs"], 12);
    assert_whole(&out);
}

#[test]
fn sigint_during_tuning_and_certification_leaves_only_whole_files() {
    for (args, signal) in [
        (vec!["tune", "--max-iterations", "50"], "INT"),
        (
            vec!["verify", "certify", "--altitude", "24000", "--mach", "5"],
            "TERM",
        ),
    ] {
        let (_dir, out) = interrupted(&args, signal, 1000);
        assert_whole(&out);
    }
}
