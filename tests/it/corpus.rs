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

use crate::cli;
use clap::CommandFactory;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The values every numeric option is tried with. −1 and 0 are meaningful for some options
/// (a seed, an offset, a lower bound): those cases are listed in [`ACCEPTED`].
const BAD_NUMBERS: [&str; 9] = [
    "-1",
    "0",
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
/// meaningful there. The command then runs its computation: exit 0, or 1 when the
/// computation's verdict is a failure (a certificate not found within the bounded budget,
/// an infeasible tuning), with its record written as for any such run.
const ACCEPTED: &[(&str, &str, &str, &str)] = &[
    (
        "verify region",
        "--box-b-hat-deg",
        "0",
        "a zero half-width pins that estimate of the integral law at zero (the paper's law, the default, has no estimates)",
    ),
    (
        "verify region",
        "--box-d-hat-mps2",
        "0",
        "a zero half-width pins that estimate of the integral law at zero (the paper's law, the default, has no estimates)",
    ),
    (
        "verify region",
        "--box-r-hat-deg-s2",
        "0",
        "a zero half-width pins that estimate of the integral law at zero (the paper's law, the default, has no estimates)",
    ),
    (
        "verify certify",
        "--box-b-hat-deg",
        "0",
        "a zero half-width pins that estimate of the integral law at zero (the paper's law, the default, has no estimates); the paper's shell is not proven within the bounded budget (2 s, 2000 boxes): exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--box-d-hat-mps2",
        "0",
        "a zero half-width pins that estimate of the integral law at zero (the paper's law, the default, has no estimates); the paper's shell is not proven within the bounded budget (2 s, 2000 boxes): exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--box-r-hat-deg-s2",
        "0",
        "a zero half-width pins that estimate of the integral law at zero (the paper's law, the default, has no estimates); the paper's shell is not proven within the bounded budget (2 s, 2000 boxes): exit 1, the attempt's certificate written",
    ),
    (
        "manifold",
        "--alpha-deg",
        "-1",
        "α₀ = −1° lies within the AoA limits and above the zero-lift angle (ᾱ₀ = 0.51° > 0): a trim AoA",
    ),
    (
        "manifold",
        "--alpha-deg",
        "0",
        "α₀ = 0° is a trim AoA (ᾱ₀ = 1.51° > 0)",
    ),
    (
        "verify flight",
        "--relative-rate",
        "0",
        "τ = 0 tests Ẇ > 0 exactly: every increase is reported",
    ),
    (
        "verify region",
        "--box-altitude-m",
        "0",
        "a zero half-width pins that coordinate: the region is the slice of the box through the centre",
    ),
    (
        "verify region",
        "--box-speed-mps",
        "0",
        "a zero half-width pins that coordinate: the region is the slice of the box through the centre",
    ),
    (
        "verify region",
        "--box-gamma-deg",
        "0",
        "a zero half-width pins that coordinate: the region is the slice of the box through the centre",
    ),
    (
        "verify region",
        "--box-theta-deg",
        "0",
        "a zero half-width pins that coordinate: the region is the slice of the box through the centre",
    ),
    (
        "verify region",
        "--box-q-deg-s",
        "0",
        "a zero half-width pins that coordinate: the region is the slice of the box through the centre",
    ),
    (
        "verify region",
        "--center-altitude-m",
        "-1",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one",
    ),
    (
        "verify region",
        "--center-altitude-m",
        "0",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one",
    ),
    (
        "verify region",
        "--center-speed-mps",
        "-1",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one",
    ),
    (
        "verify region",
        "--center-speed-mps",
        "0",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one",
    ),
    (
        "verify region",
        "--center-gamma-deg",
        "-1",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one",
    ),
    (
        "verify region",
        "--center-gamma-deg",
        "0",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one",
    ),
    (
        "verify region",
        "--center-theta-deg",
        "-1",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one",
    ),
    (
        "verify region",
        "--center-theta-deg",
        "0",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one",
    ),
    (
        "verify region",
        "--center-q-deg-s",
        "-1",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one",
    ),
    (
        "verify region",
        "--center-q-deg-s",
        "0",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one",
    ),
    (
        "verify region",
        "--seed",
        "0",
        "any seed is one (the scrambling of the Sobol sequence)",
    ),
    (
        "verify region",
        "--refine",
        "0",
        "no sample refined by local maximisation of Ẇ₂/W₂: the samples as drawn",
    ),
    (
        "montecarlo",
        "--seed",
        "0",
        "any seed is one (the campaign's draws)",
    ),
    (
        "verify certify",
        "--box-altitude-m",
        "0",
        "a zero half-width pins that coordinate: the region is the slice of the box through the centre; within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--box-speed-mps",
        "0",
        "a zero half-width pins that coordinate: the region is the slice of the box through the centre; within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--box-gamma-deg",
        "0",
        "a zero half-width pins that coordinate: the region is the slice of the box through the centre; within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--box-theta-deg",
        "0",
        "a zero half-width pins that coordinate: the region is the slice of the box through the centre; within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--box-q-deg-s",
        "0",
        "a zero half-width pins that coordinate: the region is the slice of the box through the centre; within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--center-altitude-m",
        "-1",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one; within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--center-altitude-m",
        "0",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one; within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--center-speed-mps",
        "-1",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one; within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--center-speed-mps",
        "0",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one; within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--center-gamma-deg",
        "-1",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one; within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--center-gamma-deg",
        "0",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one; within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--center-theta-deg",
        "-1",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one; within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--center-theta-deg",
        "0",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one; within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--center-q-deg-s",
        "-1",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one; within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--center-q-deg-s",
        "0",
        "the box's centre is an offset from the operating point: any finite value (0 or −1) is one; within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--c1",
        "0",
        "the shell reaches down to the reference (c1 = 0 ≤ W); within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--cross-time-s",
        "0",
        "τ = 0 is the paper's W2 (a note says that its rate vanishes on every shell); within the bounded budget (2 s, 2000 boxes) the shell is not proven: exit 1, the attempt's certificate written",
    ),
    (
        "verify certify",
        "--max-depth",
        "0",
        "no bisection: the whole box is enclosed once, not proven (exit 1)",
    ),
    (
        "verify certify",
        "--max-seconds",
        "1e308",
        "no wall-clock limit in effect: the 2000-box budget ends the run (exit 1)",
    ),
    (
        "verify certify",
        "--max-seconds",
        "18446744073709551616",
        "no wall-clock limit in effect: the 2000-box budget ends the run (exit 1)",
    ),
    (
        "tune",
        "--alpha-max-deg",
        "0",
        "a valid limit below the launch's trim AoA: the tuning reports the alpha-max constraint infeasible (exit 1, its record written)",
    ),
    (
        "tune",
        "--alpha-min-deg",
        "-1",
        "a lower AoA limit of −1°",
    ),
    (
        "tune",
        "--alpha-min-deg",
        "0",
        "a lower AoA limit of 0°",
    ),
    (
        "tune",
        "--margin-deg",
        "0",
        "no margin inside the limits",
    ),
    (
        "tune",
        "--window-s",
        "0",
        "limits enforced from t = 0: the launch's initial pitch rate makes the pitch-rate constraint infeasible (exit 1, its record written)",
    ),
];

/// Options that name a file or directory the command writes.
const OUTPUTS: [&str; 2] = ["--out", "--write"];

/// What the long commands get besides the option under test, so that a case that is
/// accepted does a bounded piece of the work (a wall-clock and box budget, one SCP
/// iteration, the quick report) rather than all of it.
fn bounded_work(command: &str) -> &'static [&'static [&'static str]] {
    match command {
        "verify certify" => &[&["--max-seconds", "2"], &["--max-boxes", "2000"]],
        "tune" => &[&["--max-iterations", "1"]],
        "report" => &[&["--quick"]],
        _ => &[],
    }
}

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
    let root = cli::Cli::command();
    let mut out = Vec::new();
    walk("", &root, &mut out);
    // The global options (`--vehicle FILE`), tried on every command: clap lists them on
    // the root only until the tree is built.
    let mut globals = Vec::new();
    walk_globals(&root, &mut globals);
    for (_, opts) in &mut out {
        for g in &globals {
            if !opts.iter().any(|o| o.long == g.long) {
                opts.push(g.clone());
            }
        }
    }
    out
}

/// The global options of the root command that take a file.
fn walk_globals(root: &clap::Command, out: &mut Vec<Opt>) {
    for a in root.get_arguments().filter(|a| a.is_global_set()) {
        if let Some(l) = a.get_long() {
            if a.get_value_parser().type_id() == std::any::TypeId::of::<PathBuf>() {
                out.push(Opt {
                    long: format!("--{l}"),
                    kind: Kind::File,
                    required: false,
                });
            }
        }
    }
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
        (
            "a 50 MB file",
            write("large.toml", &b"# padding\n".repeat(5 << 20)),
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
    // `CORPUS_COMMANDS="tune,report"` runs those commands only.
    let only = std::env::var("CORPUS_COMMANDS").ok();
    for (command, opts) in leaves() {
        let chosen = match only.as_deref() {
            Some(o) => o.split(',').any(|c| c == command),
            None => true,
        };
        if !chosen {
            continue;
        }
        let mut base: Vec<String> = command.split(' ').map(str::to_string).collect();
        let mut skip = false;
        // The options a case needs to reach the option under test: those required, and
        // those required unless another is given (`montecarlo --scenario --runs`), each
        // with a valid value. A required positional is the option under test of its own
        // cases.
        for o in opts.iter().filter(|o| !o.long.starts_with('<')) {
            match required_value(&o.long) {
                Some(v) => base.extend([o.long.clone(), v.to_string()]),
                None if o.required => {
                    failures.push(format!(
                        "{command}: no valid value known for the required {}",
                        o.long
                    ));
                    skip = true;
                }
                None => {}
            }
        }
        if skip {
            continue;
        }
        let has_out = opts.iter().any(|o| o.long == "--out");
        let bounded = bounded_work(&command);
        for o in &opts {
            let values: Vec<(String, String)> = match o.kind {
                Kind::Number => BAD_NUMBERS
                    .iter()
                    .map(|v| (v.to_string(), v.to_string()))
                    .collect(),
                // Outputs (`--out DIR`, `tune --write FILE`) are written, not read.
                Kind::File if !OUTPUTS.contains(&o.long.as_str()) => files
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
                // The bounds of the work, except the one under test.
                for group in bounded {
                    if group[0] != o.long {
                        args.extend(group.iter().map(|a| a.to_string()));
                    }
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
                    // Accepted: the command ran; its verdict is the computation's (a
                    // certificate not found within the bounded budget exits 1).
                    Some(0 | 1) if accepted => {}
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
                        // The error is about the option under test (its name or its value),
                        // not another one the case lacks.
                        let option = o.long.trim_start_matches('-').trim_matches(['<', '>']);
                        if !named && !said.contains(option) && !said.contains(&value) {
                            failures.push(format!(
                                "{line}: neither the option nor its value is named in {:?}",
                                r.stderr
                            ));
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
