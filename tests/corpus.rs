//! A corpus of bad input generated from the CLI's own definition (issue 20): clap's command
//! tree is walked, and every option of every command that takes a number gets each of
//! [`BAD_NUMBERS`], every option that takes a file each of the bad files of
//! [`bad_files`]. A case that runs past the time limit was accepted and started work: a
//! missing check. Each case must exit 2 (bad input) or 1 (I/O, failed computation) within
//! [`TIME_LIMIT`], with one `error:` line on stderr (clap's usage errors: its own block)
//! that names a number as it was typed,
//! never a panic (101) or an abort (134), and write nothing under `--out`. The cases that are
//! legitimately accepted are listed in [`ACCEPTED`] with the reason.
//!
//! The test prints the number of cases per command.

#[allow(dead_code, unused_imports)]
#[path = "../src/cli/mod.rs"]
mod cli;

use clap::CommandFactory;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The values every numeric option is tried with: none is meaningful for any option (−1
/// and 0 often are — an offset, a seed — and are covered case by case in `tests/cli.rs`).
const BAD_NUMBERS: [&str; 7] = [
    "nan",
    "inf",
    "-inf",
    "1e308",
    "18446744073709551616",
    "",
    "word",
];

/// How long one case may take.
const TIME_LIMIT: Duration = Duration::from_secs(20);

/// `(command path, option, value, why it is accepted)`: a bad-looking value that is
/// meaningful there (the command then succeeds, exit 0).
const ACCEPTED: &[(&str, &str, &str, &str)] = &[];

/// Commands left out of the default run, with the reason: some of their options accept
/// large finite values that are valid (a level set, a box budget, a number of iterations)
/// and then do the whole work, minutes each; their bounds are the next step (issue 20).
const LONG_COMMANDS: &[(&str, &str)] = &[
    (
        "verify certify",
        "--c2=1e19 and the like are valid and run the 1e6-box budget",
    ),
    ("tune", "accepted values run the SCP iterations (minutes)"),
    ("report", "accepted values build the whole report (minutes)"),
];

/// A valid value for an option a command requires (so that the case isolates the option
/// under test).
fn required_value(option: &str) -> Option<&'static str> {
    Some(match option {
        "--scenario" => "unhealthy-launch",
        "--altitude" => "24000",
        "--mach" => "5",
        "--runs" => "2",
        "--alpha-deg" => "4",
        "--out" => "OUT",
        _ => return None,
    })
}

/// One option of a command: its long name, whether it takes a number or a file.
#[derive(Debug, Clone)]
struct Opt {
    long: String,
    kind: Kind,
    required: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Number,
    File,
    Other,
}

/// Every leaf command (`verify flight`, `trim`, …) and its options that take a value.
fn leaves() -> Vec<(String, Vec<Opt>)> {
    fn walk(prefix: &str, c: &clap::Command, out: &mut Vec<(String, Vec<Opt>)>) {
        let subs: Vec<&clap::Command> = c
            .get_subcommands()
            .filter(|s| s.get_name() != "help")
            .collect();
        if subs.is_empty() {
            let opts = c
                .get_arguments()
                .filter(|a| a.get_action().takes_values())
                .filter_map(|a| {
                    // A positional argument is named by its id in angle brackets.
                    let long = match a.get_long() {
                        Some(l) => format!("--{l}"),
                        None if a.is_positional() => format!("<{}>", a.get_id()),
                        None => return None,
                    };
                    let id = a.get_value_parser().type_id();
                    use std::any::TypeId as T;
                    let kind = if [
                        T::of::<f64>(),
                        T::of::<usize>(),
                        T::of::<u64>(),
                        T::of::<i64>(),
                        T::of::<u32>(),
                    ]
                    .iter()
                    .any(|t| id == *t)
                    {
                        Kind::Number
                    } else if id == T::of::<PathBuf>() {
                        Kind::File
                    } else {
                        Kind::Other
                    };
                    Some(Opt {
                        long,
                        kind,
                        required: a.is_required_set(),
                    })
                })
                .collect();
            out.push((prefix.trim().to_string(), opts));
        }
        for s in subs {
            walk(&format!("{prefix} {}", s.get_name()), s, out);
        }
    }
    let mut out = Vec::new();
    walk("", &cli::Cli::command(), &mut out);
    out
}

/// The bad files every file option is tried with, written into `dir`: `(name, path)`.
fn bad_files(dir: &Path) -> Vec<(&'static str, String)> {
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p.display().to_string()
    };
    let vehicle = waverider_model::DEFAULT_VEHICLE_TOML;
    let random: Vec<u8> = (0..4096u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .collect();
    vec![
        ("missing", dir.join("absent.toml").display().to_string()),
        ("directory", dir.display().to_string()),
        ("empty", write("empty.toml", b"")),
        ("random bytes", write("random.bin", &random)),
        (
            "valid vehicle cut half-way",
            write("cut.toml", &vehicle.as_bytes()[..vehicle.len() / 2]),
        ),
        (
            "a wrong type",
            write(
                "wrong-type.toml",
                b"name = 3\n[mass]\ninitial_kg = \"heavy\"\n",
            ),
        ),
    ]
}

struct Outcome {
    code: Option<i32>,
    stderr: String,
    elapsed: Duration,
}

fn run(args: &[String]) -> Outcome {
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_waverider"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut stderr = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut stderr)
                .unwrap();
            return Outcome {
                code: status.code(),
                stderr,
                elapsed: start.elapsed(),
            };
        }
        if start.elapsed() > TIME_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            return Outcome {
                code: None,
                stderr: "timed out".into(),
                elapsed: start.elapsed(),
            };
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn every_option_refuses_bad_numbers_and_bad_files_cleanly() {
    let tmp = tempfile::tempdir().unwrap();
    let files = bad_files(tmp.path());
    let mut failures = Vec::new();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut k = 0usize;
    // `CORPUS_COMMANDS="tune,report"` runs those commands only (the long ones included).
    let only = std::env::var("CORPUS_COMMANDS").ok();
    for (command, opts) in leaves() {
        let chosen = match only.as_deref() {
            Some(o) => o.split(',').any(|c| c == command),
            None => !LONG_COMMANDS.iter().any(|(c, _)| *c == command),
        };
        if !chosen {
            continue;
        }
        let mut base: Vec<String> = command.split(' ').map(str::to_string).collect();
        let mut skip = false;
        // A required positional is the option under test of its own cases.
        for o in opts
            .iter()
            .filter(|o| o.required && !o.long.starts_with('<'))
        {
            match required_value(&o.long) {
                Some(v) => base.extend([o.long.clone(), v.to_string()]),
                None => {
                    failures.push(format!(
                        "{command}: no valid value known for the required {}",
                        o.long
                    ));
                    skip = true;
                }
            }
        }
        if skip {
            continue;
        }
        let has_out = opts.iter().any(|o| o.long == "--out");
        for o in &opts {
            let values: Vec<(String, String)> = match o.kind {
                Kind::Number => BAD_NUMBERS
                    .iter()
                    .map(|v| (v.to_string(), v.to_string()))
                    .collect(),
                Kind::File if o.long != "--out" => files
                    .iter()
                    .map(|(what, p)| (what.to_string(), p.clone()))
                    .collect(),
                _ => continue,
            };
            for (what, value) in values {
                k += 1;
                let out = tmp.path().join(format!("out-{k}"));
                let mut args: Vec<String> = Vec::new();
                let mut i = 0;
                // The base line without the option under test (and with a fresh --out).
                while i < base.len() {
                    if base[i] == o.long || base[i] == "--out" {
                        i += 2;
                        continue;
                    }
                    args.push(base[i].clone());
                    i += 1;
                }
                if has_out {
                    args.extend(["--out".into(), out.display().to_string()]);
                }
                if o.long.starts_with('<') {
                    args.push(value.clone());
                } else {
                    args.push(format!("{}={value}", o.long));
                }
                *counts.entry(command.clone()).or_default() += 1;
                let r = run(&args);
                let accepted = ACCEPTED
                    .iter()
                    .any(|(c, opt, v, _)| *c == command && *opt == o.long && *v == value);
                let line = format!(
                    "{} [{what}] → exit {:?} in {:.1?}",
                    args.join(" "),
                    r.code,
                    r.elapsed
                );
                let before = failures.len();
                match r.code {
                    Some(0) if accepted => {}
                    Some(1 | 2) if !accepted => {
                        let errors = r.stderr.lines().filter(|l| l.starts_with("error")).count();
                        let clap_error = r.stderr.contains("Usage:")
                            || r.stderr.contains("For more information");
                        if errors != 1 || (!clap_error && r.stderr.trim_end().lines().count() != 1)
                        {
                            failures.push(format!("{line}: not one error line: {:?}", r.stderr));
                        }
                        // A number is named as typed (2^64 as the f64 it parses to).
                        let said = r.stderr.to_lowercase();
                        let named = said.contains(&value.to_lowercase())
                            || (value == "18446744073709551616"
                                && said.contains("1.8446744073709552e19"));
                        if o.kind == Kind::Number && !clap_error && !named {
                            failures.push(format!("{line}: the value is not in {:?}", r.stderr));
                        }
                        if out.exists()
                            && std::fs::read_dir(&out).map_or(true, |mut d| d.next().is_some())
                        {
                            failures.push(format!("{line}: wrote under --out"));
                        }
                    }
                    _ => failures.push(format!(
                        "{line}: {:?}",
                        r.stderr.lines().last().unwrap_or("")
                    )),
                }
                for f in &failures[before..] {
                    eprintln!("FINDING {f}");
                }
            }
        }
    }
    println!("cases per command: {counts:?} ({k} in all)");
    assert!(k > 300 || only.is_some(), "the corpus is too small: {k}");
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
