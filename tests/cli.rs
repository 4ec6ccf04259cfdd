//! The `waverider` binary, run as a user would: values, JSON keys, exit codes and the
//! one-line error messages on the default vehicle.

use serde_json::Value;
use std::process::{Command, Output};

fn waverider(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_waverider"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs and expects success with JSON on stdout.
fn json(args: &[&str]) -> Value {
    let o = waverider(args);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
    serde_json::from_str(&stdout(&o)).unwrap_or_else(|e| panic!("{args:?}: {e}\n{}", stdout(&o)))
}

/// Runs and expects `code`, no stdout, and one stderr line containing every `needle`.
fn fails(args: &[&str], code: i32, needles: &[&str]) {
    let o = waverider(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(code), "{args:?}: stderr {err}");
    assert!(o.stdout.is_empty(), "{args:?}: stdout {}", stdout(&o));
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {n:?} not in {err:?}");
    }
}

fn f(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("key {key} missing or not a number in {v}"))
}

const TRIM_KEYS: [&str; 10] = [
    "alpha_deg",
    "delta_deg",
    "eta",
    "theta_deg",
    "altitude_m",
    "mach",
    "speed_mps",
    "mass_kg",
    "lift_to_drag",
    "residual_norm",
];

/// (altitude m, Mach, mass kg or None) as the issue lists them.
const POINTS: [(&str, &str, Option<&str>); 4] = [
    ("20000", "4", None),
    ("24000", "5", None),
    ("26000", "6", Some("4000")),
    ("30000", "8", Some("3000")),
];

fn point_args<'a>(cmd: &'a str, p: &(&'a str, &'a str, Option<&'a str>)) -> Vec<&'a str> {
    let mut a = vec![cmd, "--altitude", p.0, "--mach", p.1];
    if let Some(m) = p.2 {
        a.extend(["--mass", m]);
    }
    a
}

#[test]
fn trim_json_at_the_named_points() {
    for p in &POINTS {
        let mut args = point_args("trim", p);
        args.push("--json");
        let v = json(&args);
        for k in TRIM_KEYS {
            assert!(v.get(k).is_some(), "{args:?}: missing {k}");
        }
        assert_eq!(f(&v, "altitude_m"), p.0.parse::<f64>().unwrap());
        assert_eq!(f(&v, "mach"), p.1.parse::<f64>().unwrap());
        assert_eq!(f(&v, "speed_mps"), 300.0 * p.1.parse::<f64>().unwrap());
        assert_eq!(
            f(&v, "mass_kg"),
            p.2.map_or(5000.0, |m| m.parse::<f64>().unwrap())
        );
        // default-vehicle.md: trim AoA 1°–7.5°, elevator 8°–15°, throttle within [0, 1].
        let a = f(&v, "alpha_deg");
        assert!(a > 1.0 && a < 7.5, "alpha {a}");
        assert_eq!(f(&v, "theta_deg"), a, "level flight: θ = α");
        let d = f(&v, "delta_deg");
        assert!(d > 7.0 && d < 16.0, "delta {d}");
        let eta = f(&v, "eta");
        assert!(eta > 0.0 && eta <= 1.0, "eta {eta}");
        assert!(f(&v, "residual_norm") < 1e-10);
        let ld = f(&v, "lift_to_drag");
        assert!(ld > 2.0 && ld < 5.0, "L/D {ld}");
        assert_eq!(v["model"], "design");
    }
}

#[test]
fn trim_at_mach_8_and_3000_kg_has_the_documented_lift_to_drag() {
    // default-vehicle.md: lift-to-drag ratio about 3.7 at Mach 8.
    let v = json(&[
        "trim",
        "--altitude",
        "30000",
        "--mach",
        "8",
        "--mass",
        "3000",
        "--json",
    ]);
    let ld = f(&v, "lift_to_drag");
    assert!((ld - 3.7).abs() < 0.3, "L/D {ld}");
}

#[test]
fn trim_table_is_the_default() {
    let o = waverider(&["trim", "--altitude", "20000", "--mach", "4"]);
    assert_eq!(o.status.code(), Some(0));
    let s = stdout(&o);
    assert!(s.starts_with("trim (design model"), "{s}");
    assert!(s.contains("elevator delta") && s.contains("deg"), "{s}");
    assert!(serde_json::from_str::<Value>(&s).is_err());
}

#[test]
fn trim_on_the_truth_model() {
    let v = json(&[
        "trim",
        "--altitude",
        "24000",
        "--mach",
        "5",
        "--model",
        "truth",
        "--json",
    ]);
    assert_eq!(v["model"], "truth");
    assert!(f(&v, "residual_norm") < 1e-10);
}

#[test]
fn infeasible_trim_is_refused_with_exit_1_naming_eta() {
    // default-vehicle.md: at 30 km, Mach 8, 5000 kg the drag needs η ≈ 1.66 > 1.
    fails(
        &[
            "trim",
            "--altitude",
            "30000",
            "--mach",
            "8",
            "--mass",
            "5000",
        ],
        1,
        &["eta = 1.657", "maximum 1"],
    );
    fails(
        &[
            "linearize",
            "--altitude",
            "30000",
            "--mach",
            "8",
            "--mass",
            "5000",
            "--json",
        ],
        1,
        &["eta = 1.657"],
    );
}

#[test]
fn bad_requests_exit_2_naming_the_quantity_value_and_limit() {
    fails(
        &["trim", "--altitude", "20000", "--mach", "-1"],
        2,
        &["mach", "-1", "[3, 9]"],
    );
    fails(
        &["trim", "--altitude", "nan", "--mach", "4"],
        2,
        &["altitude_m", "NaN", "[10000, 40000]"],
    );
    fails(
        &["trim", "--altitude", "20000", "--mach", "4", "--mass", "0"],
        2,
        &["mass_kg", "= 0", "[2500, 5000]"],
    );
    fails(
        &[
            "trim",
            "--altitude",
            "20000",
            "--mach",
            "4",
            "--mass",
            "-inf",
        ],
        2,
        &["mass_kg", "-inf"],
    );
    fails(
        &["trim", "--altitude", "inf", "--mach", "4"],
        2,
        &["altitude_m", "inf"],
    );
    fails(
        &["linearize", "--altitude", "20000", "--mach", "-1"],
        2,
        &["mach", "-1"],
    );
    fails(
        &["linearize", "--altitude", "nan", "--mach", "4"],
        2,
        &["altitude_m", "NaN"],
    );
    fails(
        &[
            "linearize",
            "--altitude",
            "20000",
            "--mach",
            "4",
            "--mass",
            "0",
        ],
        2,
        &["mass_kg"],
    );
    fails(&["lever", "--mach", "-1"], 2, &["mach", "-1"]);
    fails(&["lever", "--mach", "nan"], 2, &["mach", "NaN"]);
    fails(
        &["lever", "--mach", "4", "--mass", "0"],
        2,
        &["mass_kg", "= 0"],
    );
    fails(
        &["manifold", "--alpha-deg", "nan"],
        2,
        &["alpha_deg", "NaN"],
    );
    fails(
        &["manifold", "--alpha-deg", "4", "--mass", "0"],
        2,
        &["mass_kg"],
    );
    fails(
        &["manifold", "--alpha-deg", "4", "--mach-min", "-1"],
        2,
        &["mach_min", "-1"],
    );
    fails(
        &["manifold", "--alpha-deg", "4", "--points", "1"],
        2,
        &["points = 1"],
    );
    // Unparseable numbers and unknown flags: clap's own errors, exit 2.
    fails(
        &["trim", "--altitude", "abc", "--mach", "4"],
        2,
        &["--altitude"],
    );
    fails(&["trim", "--mach", "4"], 2, &["--altitude"]);
    fails(
        &["trim", "--altitude", "2e4", "--mach", "4", "--bogus"],
        2,
        &["--bogus"],
    );
    fails(
        &[
            "trim",
            "--altitude",
            "2e4",
            "--mach",
            "4",
            "--model",
            "other",
        ],
        2,
        &["other"],
    );
}

#[test]
fn vehicle_file_errors_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    // A missing file.
    let missing = dir.path().join("missing.toml");
    let missing_s = missing.to_str().unwrap();
    fails(
        &[
            "--vehicle",
            missing_s,
            "trim",
            "--altitude",
            "20000",
            "--mach",
            "4",
        ],
        2,
        &["missing.toml", "cannot read"],
    );
    // An unknown section.
    let text =
        waverider_model::DEFAULT_VEHICLE_TOML.replacen("[mass]", "[warp]\nx = 1\n\n[mass]", 1);
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, text).unwrap();
    fails(
        &[
            "--vehicle",
            bad.to_str().unwrap(),
            "trim",
            "--altitude",
            "20000",
            "--mach",
            "4",
        ],
        2,
        &["warp"],
    );
    fails(
        &["--vehicle", bad.to_str().unwrap(), "vehicle"],
        2,
        &["warp"],
    );
    // An invalid value.
    let text =
        waverider_model::DEFAULT_VEHICLE_TOML.replacen("dry_kg = 2500.0", "dry_kg = -1.0", 1);
    let neg = dir.path().join("neg.toml");
    std::fs::write(&neg, text).unwrap();
    fails(
        &["--vehicle", neg.to_str().unwrap(), "lever", "--mach", "5"],
        2,
        &["mass.dry_kg = -1"],
    );
}

#[test]
fn another_vehicle_file_is_used() {
    let dir = tempfile::tempdir().unwrap();
    // The default file with a lighter dry mass: a 2000 kg trim becomes possible.
    let text =
        waverider_model::DEFAULT_VEHICLE_TOML.replacen("dry_kg = 2500.0", "dry_kg = 2000.0", 1);
    let path = dir.path().join("light.toml");
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap();
    fails(
        &[
            "trim",
            "--altitude",
            "30000",
            "--mach",
            "8",
            "--mass",
            "2000",
        ],
        2,
        &["mass_kg"],
    );
    let v = json(&[
        "--vehicle",
        p,
        "trim",
        "--altitude",
        "30000",
        "--mach",
        "8",
        "--mass",
        "2000",
        "--json",
    ]);
    assert_eq!(f(&v, "mass_kg"), 2000.0);
    // --vehicle is global: accepted after the subcommand too.
    let v = json(&["vehicle", "--json", "--vehicle", p]);
    assert_eq!(v["mass"]["dry_kg"], 2000.0);
}

#[test]
fn vehicle_print_default_round_trips() {
    let o = waverider(&["vehicle", "--print-default"]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(stdout(&o), waverider_model::DEFAULT_VEHICLE_TOML);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("v.toml");
    std::fs::write(&path, o.stdout).unwrap();
    let a = json(&[
        "--vehicle",
        path.to_str().unwrap(),
        "trim",
        "--altitude",
        "20000",
        "--mach",
        "4",
        "--json",
    ]);
    let b = json(&["trim", "--altitude", "20000", "--mach", "4", "--json"]);
    assert_eq!(a, b);
}

#[test]
fn lever_json_and_documented_values() {
    // default-vehicle.md: l_e ≈ 0.7 m at Mach 4 and 0.43 m at Mach 8, independent of mass.
    let v4 = json(&["lever", "--mach", "4", "--json"]);
    for k in [
        "lever_m",
        "dlift_ddelta_n_per_rad",
        "dmoment_ddelta_nm_per_rad",
        "dgamma_dot_ddelta",
        "dgamma_d_dot_ddelta",
        "altitude_m",
        "mach",
        "mass_kg",
    ] {
        assert!(v4.get(k).is_some(), "missing {k}");
    }
    assert!((f(&v4, "lever_m") - 0.7).abs() < 0.02, "{}", v4["lever_m"]);
    // Default altitude: the reference schedule, 20 km at Mach 4, 30 km at Mach 8.
    assert_eq!(f(&v4, "altitude_m"), 20_000.0);
    assert_eq!(v4["altitude_source"], "reference schedule");
    // Before: δ moves γ̇; after: it does not (rounding).
    assert!(f(&v4, "dgamma_dot_ddelta") > 1e-4);
    assert!(
        f(&v4, "dgamma_d_dot_ddelta").abs() < 1e-12 * f(&v4, "dgamma_dot_ddelta").abs().max(1.0)
    );
    // Mach 8 at 5000 kg is not a feasible trim (η ≈ 1.66) but the lever exists.
    let v8 = json(&["lever", "--mach", "8", "--json"]);
    assert_eq!(f(&v8, "altitude_m"), 30_000.0);
    assert!((f(&v8, "lever_m") - 0.43).abs() < 0.01, "{}", v8["lever_m"]);
    assert_eq!(v8["trim_feasible"], false);
    assert_eq!(v8["violations"][0]["name"], "eta");
    let v8light = json(&["lever", "--mach", "8", "--mass", "3000", "--json"]);
    assert!((f(&v8light, "lever_m") - f(&v8, "lever_m")).abs() < 1e-12);
    assert_eq!(v8light["trim_feasible"], true);
    // Schedule midway: 25 km at Mach 6; explicit altitude and the truth model.
    assert_eq!(
        f(&json(&["lever", "--mach", "6", "--json"]), "altitude_m"),
        25_000.0
    );
    let t = json(&[
        "lever",
        "--mach",
        "5",
        "--altitude",
        "24000",
        "--model",
        "truth",
        "--json",
    ]);
    assert_eq!(t["model"], "truth");
    assert_eq!(t["altitude_source"], "given");
    assert!(f(&t, "lever_m") > 0.0);
}

#[test]
fn linearize_json_at_the_named_points() {
    for p in &POINTS {
        let mut args = point_args("linearize", p);
        args.push("--json");
        let v = json(&args);
        assert_eq!(
            v["state_names"],
            serde_json::json!(["h", "V", "gamma", "theta", "q"])
        );
        assert_eq!(v["input_names"], serde_json::json!(["eta", "delta"]));
        let a = v["a"].as_array().unwrap();
        assert_eq!(a.len(), 5);
        assert!(a.iter().all(|r| r.as_array().unwrap().len() == 5));
        let b = v["b"].as_array().unwrap();
        assert_eq!(b.len(), 5);
        assert!(b.iter().all(|r| r.as_array().unwrap().len() == 2));
        // ḣ = V sin γ: A[h][γ] = V.
        assert!((v["a"][0][2].as_f64().unwrap() - f(&v, "speed_mps")).abs() < 1e-9);
        let eig = v["eigenvalues"].as_array().unwrap();
        assert_eq!(eig.len(), 5);
        assert!(eig.iter().all(|e| e["re"].is_f64() && e["im"].is_f64()));
        let modes = v["modes"].as_array().unwrap();
        let names: Vec<&str> = modes.iter().map(|m| m["name"].as_str().unwrap()).collect();
        assert!(names.contains(&"short_period"), "{names:?}");
        assert!(names.contains(&"phugoid"), "{names:?}");
        for m in modes {
            assert!(m["natural_frequency_rad_s"].is_f64());
            assert!(m["damping_ratio"].is_f64());
            assert!(m.get("period_s").is_some() || m.get("time_constant_s").is_some());
        }
        let sp = modes.iter().find(|m| m["name"] == "short_period").unwrap();
        let wn = f(sp, "natural_frequency_rad_s");
        assert!(wn > 2.5 && wn < 4.0, "short period {wn}");
        let ph = modes.iter().find(|m| m["name"] == "phugoid").unwrap();
        let period = f(ph, "period_s");
        assert!(period > 120.0 && period < 240.0, "phugoid {period}");
        let zeros = v["zeros"].as_array().unwrap();
        assert_eq!(zeros[0]["channel"], "delta -> h");
        assert_eq!(zeros[1]["channel"], "delta -> h_D");
        assert_eq!(zeros[0]["minimum_phase"], false);
        assert!(zeros[1]["lever_m"].is_f64());
    }
}

#[test]
fn linearize_table_names_the_modes_and_zeros() {
    let o = waverider(&["linearize", "--altitude", "20000", "--mach", "4"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = stdout(&o);
    for needle in [
        "A = df/dx",
        "B = df/du",
        "short period",
        "phugoid",
        "delta -> h:",
        "delta -> h_D",
    ] {
        assert!(s.contains(needle), "{needle:?} not in\n{s}");
    }
}

#[test]
fn manifold_writes_csv_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let v = json(&[
        "manifold",
        "--alpha-deg",
        "2,4,6",
        "--mach-min",
        "4",
        "--mach-max",
        "8",
        "--points",
        "9",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let curves = v["curves"].as_array().unwrap();
    assert_eq!(curves.len(), 3);
    for (c, alpha) in curves.iter().zip(["2", "4", "6"]) {
        assert_eq!(c["points"].as_array().unwrap().len(), 9);
        let csv =
            std::fs::read_to_string(out.join(format!("manifold_alpha_{alpha}deg.csv"))).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 10);
        assert!(lines[0].starts_with("mach,speed_mps,altitude_m,delta_deg,eta"));
        // Altitude increases with Mach along a manifold (φ grows with V).
        let h: Vec<f64> = lines[1..]
            .iter()
            .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
            .collect();
        assert!(h.windows(2).all(|w| w[1] > w[0]), "{h:?}");
        // The full-model trim reproduces α₀ on the curve.
        for p in c["points"].as_array().unwrap() {
            let a = p["full_trim_alpha_deg"].as_f64().unwrap();
            assert!((a - alpha.parse::<f64>().unwrap()).abs() < 1e-9);
        }
    }
    for ext in ["png", "svg"] {
        let meta = std::fs::metadata(out.join(format!("manifolds.{ext}"))).unwrap();
        assert!(meta.len() > 1000);
    }
    assert_eq!(v["files"].as_array().unwrap().len(), 5);
}

#[test]
fn every_command_has_help() {
    for args in [
        vec!["--help"],
        vec!["trim", "--help"],
        vec!["manifold", "--help"],
        vec!["lever", "--help"],
        vec!["linearize", "--help"],
        vec!["vehicle", "--help"],
        vec!["simulate", "--help"],
        vec!["gains", "--help"],
        vec!["scenario", "--help"],
    ] {
        let o = waverider(&args);
        assert_eq!(o.status.code(), Some(0), "{args:?}");
        let s = stdout(&o);
        assert!(s.contains("Usage: waverider"), "{args:?}: {s}");
    }
    let s = stdout(&waverider(&["lever", "--help"]));
    assert!(s.contains("reference schedule"), "{s}");
}

#[test]
fn no_panic_on_hostile_numbers() {
    for args in [
        ["trim", "--altitude", "1e308", "--mach", "1e308"],
        ["trim", "--altitude", "-0", "--mach", "0"],
        ["linearize", "--altitude", "-inf", "--mach", "nan"],
        ["lever", "--mach", "inf", "--altitude", "nan"],
        ["trim", "--altitude", "20000", "--mach", "4.000000000000001"],
    ] {
        let o = waverider(&args);
        let code = o.status.code();
        assert!(matches!(code, Some(0..=2)), "{args:?}: {code:?}");
        assert!(!stderr(&o).contains("panicked"), "{args:?}: {}", stderr(&o));
    }
}

const SUMMARY_KEYS: [&str; 10] = [
    "scenario",
    "case",
    "steps",
    "duration_s",
    "final",
    "max_alpha_deg",
    "min_alpha_deg",
    "max_abs_q_deg_s",
    "fuel_used_kg",
    "events",
];

#[test]
fn simulate_prints_the_summary_for_every_scenario() {
    for scenario in ["unhealthy-launch", "altitude-step"] {
        for case in ["nominal", "paper-low-torque", "paper-high-torque"] {
            let v = json(&["simulate", "--scenario", scenario, "--case", case, "--json"]);
            for k in SUMMARY_KEYS {
                assert!(!v[k].is_null(), "{scenario}/{case}: key {k} missing in {v}");
            }
            for k in ["altitude_m", "mach", "alpha_deg", "mass_kg"] {
                assert!(v["final"][k].is_f64(), "{scenario}/{case}: final.{k}");
            }
            assert_eq!(v["scenario"], scenario);
            assert_eq!(v["case"], case);
            assert!(v["completed"].as_bool().unwrap());
            // 0.01 s steps over the scenario's duration.
            let steps = v["steps"].as_u64().unwrap() as f64;
            assert!((steps * 0.01 - f(&v, "duration_s")).abs() < 1e-6);
            assert!(f(&v, "max_alpha_deg_after_1s") <= 8.0);
            assert!(f(&v, "fuel_used_kg") > 0.0);
            assert!(!v["segments"].as_array().unwrap().is_empty());
        }
    }
    // The human table names the tracking errors per reference.
    let o = waverider(&["simulate", "--scenario", "altitude-step"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = stdout(&o);
    assert!(
        s.contains("tracking per reference") && s.contains("alt_err_m"),
        "{s}"
    );
}

#[test]
fn simulate_writes_the_trajectory_summary_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("launch");
    let v = json(&[
        "simulate",
        "--scenario",
        "unhealthy-launch",
        "--sample",
        "0.1",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with(
        "t_s,altitude_m,speed_mps,mach,gamma_deg,theta_deg,alpha_deg,q_deg_s,eta,delta_deg,mass_kg,w0,w1,w2"
    ));
    // 60 s sampled every 0.1 s: 601 rows; the first is the free start.
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 601);
    let first: Vec<f64> = rows[0].split(',').map(|x| x.parse().unwrap()).collect();
    assert_eq!(
        (first[0], first[1], first[5], first[7]),
        (0.0, 22000.0, -10.0, -10.0)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["steps"], v["steps"]);
    for stem in ["fig5_altitude_mach_throttle", "fig7_launch", "lyapunov"] {
        for ext in ["png", "svg"] {
            let p = out.join(format!("{stem}.{ext}"));
            assert!(
                p.metadata().map(|m| m.len() > 1000).unwrap_or(false),
                "{}",
                p.display()
            );
        }
    }
    // Nothing half-written is left behind.
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        assert!(!name.contains("tmp"), "{name}");
    }
}

#[test]
fn simulate_refuses_bad_input_with_exit_2() {
    fails(
        &["simulate", "--scenario", "no-such-flight"],
        2,
        &["no-such-flight", "paper-cruise"],
    );
    fails(
        &["simulate", "--scenario", "altitude-step", "--case", "windy"],
        2,
        &["windy", "nominal"],
    );
    fails(
        &["simulate", "--scenario", "altitude-step", "--dt", "0"],
        2,
        &["dt_s = 0"],
    );
    fails(
        &["simulate", "--scenario", "altitude-step", "--dt", "nan"],
        2,
        &["dt_s = NaN"],
    );
    fails(
        &[
            "simulate",
            "--scenario",
            "altitude-step",
            "--sample",
            "0.001",
        ],
        2,
        &["sample_s = 0.001"],
    );
    let dir = tempfile::tempdir().unwrap();
    let gains = dir.path().join("gains.toml");
    std::fs::write(
        &gains,
        waverider_design::DEFAULT_GAINS_TOML.replace("k_q_per_s = 5.0", "k_q_per_s = -5.0"),
    )
    .unwrap();
    fails(
        &[
            "simulate",
            "--scenario",
            "altitude-step",
            "--gains",
            gains.to_str().unwrap(),
        ],
        2,
        &["k_q_per_s = -5"],
    );
    let scenario = dir.path().join("s.toml");
    std::fs::write(&scenario, "name = \"x\"\nduration_s = 10.0\nwind = 1\n").unwrap();
    fails(
        &["simulate", "--scenario", scenario.to_str().unwrap()],
        2,
        &["wind"],
    );
    fails(
        &["simulate", "--scenario", "/nonexistent/s.toml"],
        2,
        &["/nonexistent/s.toml"],
    );
}

#[test]
fn a_scenario_file_with_its_own_case_flies() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("short.toml");
    std::fs::write(
        &scenario,
        r#"
name = "short-hold"
duration_s = 20.0
[start]
kind = "trimmed"
altitude_m = 22000.0
mach = 4.5
mass_kg = 4500.0
[[references]]
t_s = 0.0
altitude_m = 22000.0
mach = 4.5
[cases.heavy-drag]
lift = 1.0
drag = 1.3
moment = 1.0
thrust = 1.0
"#,
    )
    .unwrap();
    let v = json(&[
        "simulate",
        "--scenario",
        scenario.to_str().unwrap(),
        "--case",
        "heavy-drag",
        "--plant",
        "design",
        "--json",
    ]);
    assert_eq!(v["scenario"], "short-hold");
    assert_eq!(v["case"], "heavy-drag");
    assert_eq!(v["plant"], "design");
    assert_eq!(v["steps"], 2000);
}

#[test]
fn a_flight_leaving_the_domain_stops_with_exit_1_and_keeps_its_output() {
    // Launched at 39.5 km climbing at 10°: the altitude leaves the 40 km envelope within a
    // few seconds. The run stops with a domain-exit event naming the quantity and the limit,
    // still prints its summary and writes its files, and exits 1 (a failed computation).
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("escape.toml");
    std::fs::write(
        &scenario,
        r#"
name = "escape"
duration_s = 60.0
[start]
kind = "free"
altitude_m = 39500.0
mach = 7.0
mass_kg = 3000.0
gamma_deg = 10.0
theta_deg = 14.0
q_deg_s = 0.0
[[references]]
t_s = 0.0
altitude_m = 28000.0
mach = 7.0
"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = waverider(&[
        "simulate",
        "--scenario",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("altitude_m") && err.contains("40000"), "{err}");
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["completed"], false);
    assert_eq!(v["events"][0]["kind"], "domain_exit");
    assert!(f(&v, "duration_s") < 60.0);
    assert!(out.join("trajectory.csv").exists() && out.join("summary.json").exists());
}

#[test]
fn running_out_of_propellant_is_an_event_and_the_thrust_stops() {
    // 30 kg of propellant above the 2500 kg dry mass at Mach 4: at about 0.6 kg/s it is gone
    // in under a minute; from then on the mass stays at the dry mass.
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("dry.toml");
    std::fs::write(
        &scenario,
        r#"
name = "running-dry"
duration_s = 120.0
[start]
kind = "trimmed"
altitude_m = 20000.0
mach = 4.0
mass_kg = 2530.0
[[references]]
t_s = 0.0
altitude_m = 20000.0
mach = 4.0
"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let v = json(&[
        "simulate",
        "--scenario",
        scenario.to_str().unwrap(),
        "--sample",
        "1",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let events = v["events"].as_array().unwrap();
    let e = events
        .iter()
        .find(|e| e["kind"] == "propellant_exhausted")
        .unwrap_or_else(|| panic!("no propellant event in {events:?}"));
    let t_out = e["t_s"].as_f64().unwrap();
    assert!(t_out > 10.0 && t_out < 100.0, "{t_out}");
    assert!((f(&v["final"], "mass_kg") - 2500.0).abs() < 1e-9);
    assert!((f(&v, "fuel_used_kg") - 30.0).abs() < 1e-9);
    // Without thrust the vehicle slows down.
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let after: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0] > t_out + 1.0).collect();
    assert!(after.len() > 5);
    assert!(after.iter().all(|r| r[10] == 2500.0));
    assert!(
        after.last().unwrap()[2] < after[0][2],
        "speed should fall without thrust"
    );
}

#[test]
fn embedded_gains_and_scenarios_print_and_check() {
    let o = waverider(&["gains", "--print-default"]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(stdout(&o), waverider_design::DEFAULT_GAINS_TOML);
    let g = json(&["gains", "--json"]);
    assert_eq!(f(&g, "k_q_per_s"), 5.0);
    let o = waverider(&["scenario", "--print", "unhealthy-launch"]);
    assert_eq!(o.status.code(), Some(0));
    // The printed file is a valid scenario file: round trip through a temporary file.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("copy.toml");
    std::fs::write(&path, stdout(&o)).unwrap();
    let v = json(&["scenario", path.to_str().unwrap(), "--json"]);
    assert_eq!(v[0]["name"], "unhealthy-launch");
    assert_eq!(f(&v[0]["start"], "theta_deg"), -10.0);
    let listed = stdout(&waverider(&["scenario"]));
    for n in ["paper-cruise", "altitude-step", "unhealthy-launch"] {
        assert!(listed.contains(n), "{listed}");
    }
    fails(
        &["scenario", "--print", "nope"],
        2,
        &["nope", "paper-cruise"],
    );
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "k_h = 1\n").unwrap();
    fails(&["gains", bad.to_str().unwrap()], 2, &["h_bar"]);
}
