//! The `waverider` binary as a user runs it: plumbing only, as the README documents it —
//! arguments reach the computation (echoed in the JSON), JSON keys, files written, exit codes
//! (0 success, 2 bad input, 1 a failed computation) and one-line error messages naming the
//! quantity, its value and the limit.
//!
//! Each command has a table of cases: arguments → exit code, what stdout holds (JSON paths
//! with the value expected there, needles of a table, or an exact text), needles of stderr,
//! and the files written. The physics behind the numbers is tested in the crates
//! (`model/tests`, `design/tests`, `analysis/tests`); `tests/it/golden.rs` pins every printed
//! number. Values expected here are arguments and defaults echoed back (the README: default
//! mass is the initial mass, the lever's default altitude follows the reference schedule
//! h = 20000 + 2500 (M − 4) m clamped to [20 km, 30 km], dt = 0.01 s, …) or the numbers of
//! `docs/model.md` §10 and `docs/control-law.md` §9 that a file echoes.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// What must be found at a JSON path (`a.b.0.c`: keys and array indices).
#[derive(Debug, Clone, Copy)]
enum V {
    /// Present and not null.
    Any,
    /// A number, any value.
    Number,
    /// Exactly this number (an argument or a documented default echoed back).
    Num(f64),
    /// Exactly this string.
    Str(&'static str),
    /// Exactly this boolean.
    Bool(bool),
    /// An array of this length.
    Len(usize),
    /// An array of exactly these strings.
    Strs(&'static [&'static str]),
}
use V::*;

/// What stdout must hold.
#[derive(Debug, Clone, Copy)]
enum Out {
    /// Nothing (a refusal).
    Nothing,
    /// A JSON document with these paths.
    Json(&'static [(&'static str, V)]),
    /// A table (not JSON) containing every needle.
    Text(&'static [&'static str]),
    /// Exactly this text.
    Exact(&'static str),
}

/// What stderr must hold.
#[derive(Debug, Clone, Copy)]
enum Err {
    /// No error line (a progress bar, if any, is allowed).
    Quiet,
    /// One line starting with `error:` and containing every needle.
    Line(&'static [&'static str]),
    /// clap's own usage error (several lines) containing every needle.
    Clap(&'static [&'static str]),
}

/// A file the command must have written (`{dir}` is the fixture directory).
#[derive(Debug, Clone, Copy)]
enum F {
    /// A CSV with a header starting with this and this many data rows.
    Csv(&'static str, usize),
    /// A CSV with a header starting with this and at least one data row.
    CsvHeader(&'static str),
    /// A CSV whose first data row has these values in these named columns.
    CsvFirstRow(&'static [(&'static str, f64)]),
    /// A figure: a non-trivial file.
    Figure,
    /// A JSON file with these paths.
    Json(&'static [(&'static str, V)]),
    /// Nothing at this path (a refused request writes nothing, not even its directory).
    Absent,
}

#[derive(Debug, Clone, Copy)]
struct Case {
    /// Arguments, split on whitespace; `{dir}` is replaced by the fixture directory.
    args: &'static str,
    code: i32,
    out: Out,
    err: Err,
    files: &'static [(&'static str, F)],
}

const fn ok(args: &'static str, out: Out) -> Case {
    Case {
        args,
        code: 0,
        out,
        err: Err::Quiet,
        files: &[],
    }
}

const fn json(args: &'static str, paths: &'static [(&'static str, V)]) -> Case {
    ok(args, Out::Json(paths))
}

const fn text(args: &'static str, needles: &'static [&'static str]) -> Case {
    ok(args, Out::Text(needles))
}

/// Refused by the program itself: nothing on stdout, one error line.
const fn refused(args: &'static str, code: i32, needles: &'static [&'static str]) -> Case {
    Case {
        args,
        code,
        out: Out::Nothing,
        err: Err::Line(needles),
        files: &[],
    }
}

/// Refused by clap (unparseable value, missing or unknown flag): exit 2.
const fn clap(args: &'static str, needles: &'static [&'static str]) -> Case {
    Case {
        args,
        code: 2,
        out: Out::Nothing,
        err: Err::Clap(needles),
        files: &[],
    }
}

// ---------------------------------------------------------------------------------------------
// Fixtures

/// A vehicle file with another dry mass, so that a 2000 kg trim becomes a valid request.
fn light_vehicle() -> String {
    waverider_model::DEFAULT_VEHICLE_TOML.replacen("dry_kg = 2500.0", "dry_kg = 2000.0", 1)
}

const SHORT_SCENARIO: &str = r#"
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
"#;

/// Launched at 39.5 km climbing at 10°: leaves the 40 km envelope within seconds.
const ESCAPE_SCENARIO: &str = r#"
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
"#;

/// 30 kg of propellant above the 2500 kg dry mass: gone well within 120 s.
const DRY_SCENARIO: &str = r#"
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
"#;

/// Writes the fixture files into a fresh directory.
fn fixtures() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let vehicle = waverider_model::DEFAULT_VEHICLE_TOML;
    let gains = waverider_design::DEFAULT_GAINS_TOML;
    let files: [(&str, String); 19] = [
        // The LQR's file: its weights only (the paper's gains, unused, default).
        (
            "gains-lqr.toml",
            "law = \"lqr\"\n[lqr]\naltitude_m = 5.0\n".into(),
        ),
        (
            "gains-lqr-unknown.toml",
            "law = \"lqr\"\n[lqr]\nspeed = 1.0\n".into(),
        ),
        ("light.toml", light_vehicle()),
        (
            "warp.toml",
            vehicle.replacen("[mass]", "[warp]\nx = 1\n\n[mass]", 1),
        ),
        (
            "negative-dry.toml",
            vehicle.replacen("dry_kg = 2500.0", "dry_kg = -1.0", 1),
        ),
        (
            "gains-negative.toml",
            gains.replace("k_q_per_s = 5.0", "k_q_per_s = -5.0"),
        ),
        ("gains-partial.toml", "k_h = 1\n".into()),
        (
            "gains-integral.toml",
            gains.replace("law = \"paper\"", "law = \"integral\""),
        ),
        (
            "gains-integral-negative.toml",
            gains
                .replace("law = \"paper\"", "law = \"integral\"")
                .replace("c_specific_force_s = 50.0", "c_specific_force_s = -1"),
        ),
        (
            "gains-integral-no-bound.toml",
            gains.replace("attitude_bound_deg = 6.0", "attitude_bound_deg = 0"),
        ),
        (
            "gains-law-unknown.toml",
            gains.replace("law = \"paper\"", "law = \"pid\""),
        ),
        (
            "scenario-wind.toml",
            "name = \"x\"\nduration_s = 10.0\nwind = 1\n".into(),
        ),
        ("short.toml", SHORT_SCENARIO.into()),
        ("escape.toml", ESCAPE_SCENARIO.into()),
        ("dry.toml", DRY_SCENARIO.into()),
        (
            "campaign-unknown.toml",
            waverider_analysis::montecarlo::Campaign::default_toml() + "\n[wind]\nspeed = 3.0\n",
        ),
        (
            "campaign-inverted.toml",
            waverider_analysis::montecarlo::Campaign::default_toml().replacen(
                "[factors.drag]\nmin = 0.76",
                "[factors.drag]\nmin = 2.0",
                1,
            ),
        ),
        (
            "targets-unknown.toml",
            "[free.k_zeta]\nmin = 1.0\nmax = 2.0\n".into(),
        ),
        (
            "targets-inverted.toml",
            "[free.k_q_per_s]\nmin = 2.0\nmax = 1.0\n".into(),
        ),
    ];
    for (name, content) in files {
        std::fs::write(dir.path().join(name), content).unwrap();
    }
    dir
}

// ---------------------------------------------------------------------------------------------
// The tables (one case per line; `rustfmt::skip` keeps them so)

#[rustfmt::skip]
const TRIM_KEYS: &[(&str, V)] = &[
    ("model", Str("design")), ("altitude_m", Num(20_000.0)), ("mach", Num(4.0)),
    ("speed_mps", Num(1200.0)), ("mass_kg", Num(5000.0)), ("alpha_deg", Number),
    ("theta_deg", Number), ("gamma_deg", Num(0.0)), ("delta_deg", Number), ("eta", Number),
    ("lift_to_drag", Number), ("lift_n", Number), ("drag_n", Number), ("thrust_n", Number),
    ("dynamic_pressure_pa", Number), ("residual_norm", Number), ("iterations", Number),
];

#[rustfmt::skip]
const TRIM: &[Case] = &[
    json("trim --altitude 20000 --mach 4 --json", TRIM_KEYS),
    json("trim --altitude 26000 --mach 6 --mass 4000 --model truth --json", &[
        ("model", Str("truth")), ("altitude_m", Num(26_000.0)), ("mach", Num(6.0)),
        ("speed_mps", Num(1800.0)), ("mass_kg", Num(4000.0)), ("residual_norm", Number)]),
    text("trim --altitude 20000 --mach 4", &["trim (design model, level flight)", "elevator delta", "deg"]),
    text("trim --altitude 24000 --mach 5 --model truth", &["trim (truth model, level flight)"]),
    // One ulp above Mach 4 is an ordinary request.
    json("trim --altitude 20000 --mach 4.000000000000001 --json", &[("mach", Num(4.000000000000001))]),
    // docs/model.md §10.1: at 30 km, Mach 8, 5000 kg the drag needs η ≈ 1.66 > 1.
    refused("trim --altitude 30000 --mach 8 --mass 5000", 1, &["eta = 1.6", "exceeds its maximum 1"]),
    refused("trim --altitude 20000 --mach -1", 2, &["mach = -1", "[3, 9]"]),
    refused("trim --altitude 20000 --mach 0", 2, &["mach = 0", "[3, 9]"]),
    refused("trim --altitude 1e308 --mach 1e308", 2, &["mach = 1e308", "[3, 9]"]),
    refused("trim --altitude nan --mach 4", 2, &["altitude_m = NaN", "[10000, 40000]"]),
    refused("trim --altitude inf --mach 4", 2, &["altitude_m = inf", "[10000, 40000]"]),
    refused("trim --altitude 20000 --mach 4 --mass 0", 2, &["mass_kg = 0", "[2500, 5000]"]),
    refused("trim --altitude 20000 --mach 4 --mass -inf", 2, &["mass_kg = -inf", "[2500, 5000]"]),
    refused("trim --altitude 20000 --mach 4 --model truth --mass 6000", 2, &["mass_kg = 6000", "[2500, 5000]"]),
    clap("trim --altitude abc --mach 4", &["--altitude", "abc"]),
    clap("trim --mach 4", &["--altitude"]),
    clap("trim --altitude 2e4 --mach 4 --bogus", &["--bogus"]),
    clap("trim --altitude 2e4 --mach 4 --model other", &["other", "design", "truth"]),
];

#[rustfmt::skip]
const LINEARIZE: &[Case] = &[
    json("linearize --altitude 20000 --mach 4 --json", &[
        ("model", Str("design")), ("altitude_m", Num(20_000.0)), ("mach", Num(4.0)),
        ("speed_mps", Num(1200.0)), ("mass_kg", Num(5000.0)), ("trim.alpha_rad", Number),
        ("state_names", Strs(&["h", "V", "gamma", "theta", "q"])),
        ("input_names", Strs(&["eta", "delta"])),
        ("output_names", Strs(&["h", "h_D", "V", "gamma", "gamma_D", "alpha", "theta", "q"])),
        ("a", Len(5)), ("a.0", Len(5)), ("a.4", Len(5)), ("b", Len(5)), ("b.0", Len(2)),
        ("c", Len(8)), ("c.0", Len(5)), ("d", Len(8)), ("d.0", Len(2)),
        ("eigenvalues", Len(5)), ("eigenvalues.0.re", Number), ("eigenvalues.0.im", Number),
        ("modes.0.name", Any), ("modes.0.natural_frequency_rad_s", Number),
        ("modes.0.damping_ratio", Number), ("lever_m", Number),
        ("zeros", Len(2)), ("zeros.0.channel", Str("delta -> h")),
        ("zeros.1.channel", Str("delta -> h_D")), ("zeros.0.zeros", Any),
        ("zeros.0.right_half_plane", Any), ("zeros.0.minimum_phase", Any),
        ("zeros.1.lever_m", Number)]),
    json("linearize --altitude 26000 --mach 6 --mass 4000 --model truth --json", &[
        ("model", Str("truth")), ("altitude_m", Num(26_000.0)), ("mach", Num(6.0)),
        ("mass_kg", Num(4000.0)), ("a", Len(5))]),
    text("linearize --altitude 20000 --mach 4", &[
        "A = df/dx", "B = df/du", "short period", "phugoid", "delta -> h:", "delta -> h_D"]),
    refused("linearize --altitude 30000 --mach 8 --mass 5000 --json", 1, &["eta = 1.6", "exceeds its maximum 1"]),
    refused("linearize --altitude 20000 --mach -1", 2, &["mach = -1", "[3, 9]"]),
    refused("linearize --altitude nan --mach 4", 2, &["altitude_m = NaN"]),
    refused("linearize --altitude -inf --mach nan", 2, &["mach = NaN"]),
    refused("linearize --altitude 20000 --mach 4 --mass 0", 2, &["mass_kg = 0"]),
];

#[rustfmt::skip]
const LEVER_KEYS: &[(&str, V)] = &[
    ("model", Str("design")), ("altitude_m", Num(20_000.0)),
    ("altitude_source", Str("reference schedule")), ("mach", Num(4.0)),
    ("speed_mps", Num(1200.0)), ("mass_kg", Num(5000.0)), ("alpha_deg", Number),
    ("delta_deg", Number), ("eta", Number), ("trim_feasible", Bool(true)),
    ("violations", Len(0)), ("lever_m", Number), ("dlift_ddelta_n_per_rad", Number),
    ("dmoment_ddelta_nm_per_rad", Number), ("cl_delta_per_rad", Number),
    ("cm_delta_per_rad", Number), ("dgamma_dot_ddelta", Number), ("dgamma_d_dot_ddelta", Number),
];

#[rustfmt::skip]
const LEVER: &[Case] = &[
    json("lever --mach 4 --json", LEVER_KEYS),
    // The reference schedule h = 20000 + 2500 (M − 4) m, clamped to [20 km, 30 km].
    json("lever --mach 6 --json", &[("altitude_m", Num(25_000.0))]),
    json("lever --mach 3 --json", &[("altitude_m", Num(20_000.0))]),
    json("lever --mach 9 --json", &[("altitude_m", Num(30_000.0))]),
    // An infeasible equilibrium still has a lever; the violation is reported.
    json("lever --mach 8 --json", &[
        ("altitude_m", Num(30_000.0)), ("trim_feasible", Bool(false)), ("violations", Len(1)),
        ("violations.0.name", Str("eta")), ("violations.0.value", Number),
        ("violations.0.min", Num(0.0)), ("violations.0.max", Num(1.0)), ("lever_m", Number)]),
    json("lever --mach 8 --mass 3000 --json", &[("mass_kg", Num(3000.0)), ("trim_feasible", Bool(true))]),
    json("lever --mach 5 --altitude 24000 --model truth --json", &[
        ("model", Str("truth")), ("altitude_m", Num(24_000.0)),
        ("altitude_source", Str("given")), ("lever_m", Number)]),
    text("lever --mach 4", &["lever of the reduction point D", "reference schedule"]),
    refused("lever --mach -1", 2, &["mach = -1", "[3, 9]"]),
    refused("lever --mach nan", 2, &["mach = NaN"]),
    refused("lever --mach inf --altitude nan", 2, &["mach = inf"]),
    refused("lever --mach 4 --mass 0", 2, &["mass_kg = 0"]),
    refused("lever --mach 4 --altitude 5000", 2, &["altitude_m = 5000", "[10000, 40000]"]),
];

const MANIFOLD_CSV: &str = "mach,speed_mps,altitude_m,delta_deg,eta";

#[rustfmt::skip]
const MANIFOLD: &[Case] = &[
    Case {
        files: &[
            ("{dir}/m/manifold_alpha_2deg.csv", F::Csv(MANIFOLD_CSV, 9)),
            ("{dir}/m/manifold_alpha_4deg.csv", F::Csv(MANIFOLD_CSV, 9)),
            ("{dir}/m/manifold_alpha_6deg.csv", F::Csv(MANIFOLD_CSV, 9)),
            ("{dir}/m/manifold_alpha_4deg.csv", F::CsvFirstRow(&[("mach", 4.0), ("speed_mps", 1200.0)])),
            ("{dir}/m/manifolds.png", F::Figure),
            ("{dir}/m/manifolds.svg", F::Figure),
        ],
        ..json("manifold --alpha-deg 2,4,6 --mach-min 4 --mach-max 8 --points 9 --out {dir}/m --json", &[
            ("curves", Len(3)), ("curves.0.alpha_deg", Num(2.0)), ("curves.1.alpha_deg", Num(4.0)),
            ("curves.2.alpha_deg", Num(6.0)), ("curves.0.alpha_bar_deg", Number),
            ("curves.0.mass_kg", Num(5000.0)), ("curves.0.points", Len(9)),
            ("curves.0.points.0.mach", Num(4.0)), ("curves.0.points.0.speed_mps", Num(1200.0)),
            ("curves.0.points.8.mach", Num(8.0)), ("curves.0.points.0.altitude_m", Number),
            ("curves.0.points.0.relation_residual", Number), ("curves.0.points.0.delta_deg", Number),
            ("curves.0.points.0.eta", Number), ("curves.0.points.0.full_trim_alpha_deg", Number),
            ("curves.0.points.0.delta_feasible", Any), ("curves.0.points.0.eta_feasible", Any),
            ("curves.0.points.0.in_envelope", Any), ("files", Len(5))])
    },
    json("manifold --alpha-deg 3 --points 4 --mass 4000 --json", &[
        ("mass_kg", Num(4000.0)), ("curves", Len(1)), ("curves.0.alpha_deg", Num(3.0)),
        ("curves.0.points", Len(4)), ("files", Len(0))]),
    text("manifold --alpha-deg 4 --points 3", &["trim manifold alpha0 = 4 deg", "altitude_m", "feasible"]),
    refused("manifold --alpha-deg nan", 2, &["alpha_deg = NaN"]),
    refused("manifold --alpha-deg 20", 2, &["alpha_deg = 20", "8]"]),
    refused("manifold --alpha-deg 4 --mass 0", 2, &["mass_kg = 0"]),
    refused("manifold --alpha-deg 4 --mach-min -1", 2, &["mach_min = -1", "[3, 9]"]),
    refused("manifold --alpha-deg 4 --mach-max 2", 2, &["mach_max = 2"]),
    refused("manifold --alpha-deg 4 --points 1", 2, &["points = 1"]),
];

#[rustfmt::skip]
const VEHICLE: &[Case] = &[
    ok("vehicle --print-default", Out::Exact(waverider_model::DEFAULT_VEHICLE_TOML)),
    // The file echoed: every section, and the masses of docs/model.md §10.2.
    json("vehicle --json", &[
        ("name", Any), ("mass.initial_kg", Num(5000.0)), ("mass.dry_kg", Num(2500.0)),
        ("geometry", Any), ("environment", Any), ("aero", Any), ("propulsion", Any),
        ("limits", Any), ("envelope", Any), ("truth", Any)]),
    // --vehicle is global: accepted after the subcommand too.
    json("vehicle --json --vehicle {dir}/light.toml", &[("mass.dry_kg", Num(2000.0))]),
    text("vehicle", &["vehicle file: valid", "embedded default"]),
    text("--vehicle {dir}/light.toml vehicle", &["vehicle file: valid", "light.toml"]),
    // The file is used: 2000 kg is below the default dry mass but not below this one's.
    json("--vehicle {dir}/light.toml trim --altitude 30000 --mach 8 --mass 2000 --json", &[("mass_kg", Num(2000.0))]),
    refused("trim --altitude 30000 --mach 8 --mass 2000", 2, &["mass_kg = 2000", "[2500, 5000]"]),
    refused("--vehicle {dir}/missing.toml trim --altitude 20000 --mach 4", 2, &["missing.toml", "cannot read"]),
    refused("--vehicle {dir}/warp.toml trim --altitude 20000 --mach 4", 2, &["warp.toml", "warp"]),
    refused("--vehicle {dir}/warp.toml vehicle", 2, &["warp"]),
    refused("--vehicle {dir}/negative-dry.toml lever --mach 5", 2, &["mass.dry_kg = -1"]),
];

#[rustfmt::skip]
const GAINS_AND_SCENARIOS: &[Case] = &[
    ok("gains --print-default", Out::Exact(waverider_design::DEFAULT_GAINS_TOML)),
    // docs/control-law.md §9, the gains table.
    json("gains --json", &[
        ("k_h", Num(8e-5)), ("h_bar", Num(0.04)), ("k_gamma", Num(2.0)), ("k_eta", Num(1.0)),
        ("k_e", Num(2e-8)), ("e_bar", Num(2e-3)), ("k_theta_per_s", Num(1.0)),
        ("q_bar_deg_s", Num(5.0)), ("c_theta", Num(1e4)), ("c_q", Num(1e4)),
        ("k_q_per_s", Num(5.0)), ("law", Str("paper")),
        // docs/integral-law.md, §7.
        ("integral.t_integral_s", Num(30.0)), ("integral.c_attitude", Num(1e5)),
        ("integral.c_specific_force_s", Num(50.0)), ("integral.c_pitch_s2", Num(1000.0)),
        ("integral.attitude_bound_deg", Num(6.0)), ("integral.specific_force_bound_mps2", Num(5.0)),
        ("integral.pitch_acceleration_bound_deg_s2", Num(300.0))]),
    text("gains", &["gains (valid)", "k_h", "law = \"paper\"", "[integral]"]),
    json("gains {dir}/gains-integral.toml --json", &[("law", Str("integral"))]),
    refused("gains {dir}/gains-integral-negative.toml", 2, &["integral.c_specific_force_s = -1"]),
    refused("gains {dir}/gains-negative.toml", 2, &["k_q_per_s = -5"]),
    refused("gains {dir}/gains-partial.toml", 2, &["h_bar"]),
    refused("gains /nonexistent/g.toml", 2, &["/nonexistent/g.toml", "cannot read"]),
    text("scenario", &["scenarios (valid)", "paper-cruise", "altitude-step", "unhealthy-launch"]),
    // docs/model.md §11, the scenarios.
    json("scenario --json", &[
        ("", Len(3)), ("0.name", Str("paper-cruise")), ("0.duration_s", Num(5000.0)),
        ("0.references", Len(5)), ("1.name", Str("altitude-step")), ("1.duration_s", Num(400.0)),
        ("2.name", Str("unhealthy-launch")), ("2.duration_s", Num(60.0)),
        ("2.start.kind", Str("free")), ("2.start.theta_deg", Num(-10.0)),
        ("2.start.q_deg_s", Num(-10.0))]),
    json("scenario {dir}/short.toml --json", &[("", Len(1)), ("0.name", Str("short-hold")), ("0.duration_s", Num(20.0))]),
    text("scenario --print unhealthy-launch", &["name = \"unhealthy-launch\"", "[start]", "[[references]]"]),
    refused("scenario --print nope", 2, &["nope", "paper-cruise"]),
    refused("scenario {dir}/scenario-wind.toml", 2, &["wind"]),
];

#[rustfmt::skip]
const SUMMARY_KEYS: &[(&str, V)] = &[
    ("scenario", Str("unhealthy-launch")), ("case", Str("nominal")), ("plant", Str("truth")),
    ("integrator.kind", Str("rk4")), ("dt_s", Num(0.01)),
    // 60 s in 0.01 s steps.
    ("steps", Num(6000.0)), ("duration_s", Num(60.0)), ("completed", Bool(true)),
    ("final.t_s", Num(60.0)), ("final.altitude_m", Number), ("final.mach", Number),
    ("final.gamma_deg", Number), ("final.alpha_deg", Number), ("final.q_deg_s", Number),
    ("final.mass_kg", Number), ("final.distance_km", Number),
    ("max_alpha_deg", Number), ("min_alpha_deg", Number), ("max_alpha_deg_after_1s", Number),
    ("min_alpha_deg_after_1s", Number), ("max_abs_q_deg_s", Number),
    ("max_abs_q_deg_s_after_1s", Number), ("fuel_used_kg", Number),
    ("saturation_fractions.eta", Number), ("saturation_fractions.alpha", Number),
    ("saturation_fractions.pitch", Number), ("saturation_fractions.delta", Number),
    // One reference: hold 22 km, Mach 4.
    ("segments", Len(1)), ("segments.0.start_s", Num(0.0)), ("segments.0.end_s", Num(60.0)),
    ("segments.0.reference_altitude_m", Num(22_000.0)), ("segments.0.reference_mach", Num(4.0)),
    ("segments.0.final_altitude_error_m", Number), ("segments.0.final_mach_error", Number),
    ("segments.0.mean_abs_altitude_error_last_tenth_m", Number),
    ("segments.0.mean_abs_mach_error_last_tenth", Number),
    ("segments.0.full_throttle_fraction", Number), ("segments.0.converged", Any),
    ("events", Len(0)), ("files", Len(0)),
];

/// The trajectory columns of docs/commands.md.
const TRAJECTORY_HEADER: &str = "t_s,altitude_m,speed_mps,mach,gamma_deg,theta_deg,alpha_deg,\
    q_deg_s,eta,delta_deg,mass_kg,w0,w1,w2,distance_km,reference_altitude_m,reference_mach,\
    theta_c_deg,saturation_bits";

#[rustfmt::skip]
const SIMULATE: &[Case] = &[
    json("simulate --scenario unhealthy-launch --json", SUMMARY_KEYS),
    json("simulate --scenario unhealthy-launch --case paper-low-torque --json", &[("case", Str("paper-low-torque")), ("completed", Bool(true))]),
    json("simulate --scenario unhealthy-launch --case paper-high-torque --json", &[("case", Str("paper-high-torque")), ("completed", Bool(true))]),
    json("simulate --scenario {dir}/short.toml --case heavy-drag --plant design --json", &[
        ("scenario", Str("short-hold")), ("case", Str("heavy-drag")), ("plant", Str("design")),
        ("steps", Num(2000.0))]),
    json("simulate --scenario {dir}/short.toml --dt 0.02 --json", &[("dt_s", Num(0.02)), ("steps", Num(1000.0))]),
    json("simulate --scenario {dir}/short.toml --integrator dopri5 --tolerance 1e-8 --json", &[
        ("integrator.kind", Str("dopri5")), ("integrator.rtol", Num(1e-8)),
        ("integrator.atol", Num(1e-8)), ("steps", Num(2000.0))]),
    json("simulate --scenario {dir}/short.toml --lever speed --mass-refresh 1 --truth-aero formulas --json", &[
        ("completed", Bool(true)), ("steps", Num(2000.0))]),
    text("simulate --scenario {dir}/short.toml", &["closed-loop simulation", "short-hold", "tracking per reference", "alt_err_m"]),
    // The trajectory sampled every 0.1 s over 60 s (601 rows, the first the scenario's free
    // start), the summary and the figures; nothing half-written left behind.
    Case {
        files: &[
            ("{dir}/launch/trajectory.csv", F::Csv(TRAJECTORY_HEADER, 601)),
            ("{dir}/launch/trajectory.csv", F::CsvFirstRow(&[
                ("t_s", 0.0), ("altitude_m", 22_000.0), ("mach", 4.0), ("gamma_deg", 0.0),
                ("theta_deg", -10.0), ("q_deg_s", -10.0), ("mass_kg", 5000.0)])),
            ("{dir}/launch/summary.json", F::Json(&[("steps", Num(6000.0)), ("scenario", Str("unhealthy-launch"))])),
            ("{dir}/launch/fig5_altitude_mach_throttle.png", F::Figure),
            ("{dir}/launch/fig5_altitude_mach_throttle.svg", F::Figure),
            ("{dir}/launch/fig7_launch.png", F::Figure),
            ("{dir}/launch/fig7_launch.svg", F::Figure),
            ("{dir}/launch/lyapunov.png", F::Figure),
            ("{dir}/launch/lyapunov.svg", F::Figure),
        ],
        ..json("simulate --scenario unhealthy-launch --sample 0.1 --out {dir}/launch --json", &[("steps", Num(6000.0)), ("files", Any)])
    },
    // A flight that leaves the domain: exit 1 with the quantity and the limit on stderr, its
    // summary still on stdout and its files written.
    Case {
        code: 1,
        err: Err::Line(&["altitude_m", "40000"]),
        files: &[
            ("{dir}/escape/trajectory.csv", F::CsvHeader(TRAJECTORY_HEADER)),
            ("{dir}/escape/summary.json", F::Json(&[("completed", Bool(false))])),
        ],
        ..json("simulate --scenario {dir}/escape.toml --out {dir}/escape --json", &[
            ("scenario", Str("escape")), ("completed", Bool(false)),
            ("events.0.kind", Str("domain_exit")), ("events.0.t_s", Number), ("events.0.message", Any)])
    },
    // Running out of propellant is an event, not a failure.
    json("simulate --scenario {dir}/dry.toml --json", &[
        ("completed", Bool(true)), ("events.0.kind", Str("propellant_exhausted")),
        ("events.0.t_s", Number), ("events.0.message", Any)]),
    refused("simulate --scenario no-such-flight", 2, &["no-such-flight", "paper-cruise"]),
    refused("simulate --scenario /nonexistent/s.toml", 2, &["/nonexistent/s.toml"]),
    refused("simulate --scenario {dir}/scenario-wind.toml", 2, &["wind"]),
    refused("simulate --scenario altitude-step --case windy", 2, &["windy", "nominal"]),
    refused("simulate --scenario altitude-step --dt 0", 2, &["dt_s = 0"]),
    refused("simulate --scenario altitude-step --dt nan", 2, &["dt_s = NaN"]),
    refused("simulate --scenario altitude-step --dt 100", 2, &["dt_s = 100"]),
    refused("simulate --scenario altitude-step --sample 0.001", 2, &["sample_s = 0.001"]),
    refused("simulate --scenario altitude-step --mass-refresh 0", 2, &["mass_refresh_s = 0"]),
    refused("simulate --scenario altitude-step --integrator dopri5 --tolerance 0", 2, &["tolerance (rtol) = 0"]),
    refused("simulate --scenario altitude-step --gains {dir}/gains-negative.toml", 2, &["k_q_per_s = -5"]),
    clap("simulate --scenario altitude-step --integrator euler", &["euler", "rk4", "dopri5"]),
    // The integral law (docs/integral-law.md), by flag or by the gains file's `law` key: the
    // summary names it and carries its final estimates; the trajectory gets their columns
    // and the estimates figure.
    json("simulate --scenario {dir}/short.toml --law integral --json", &[
        ("law", Str("integral")), ("completed", Bool(true)), ("final_law_states", Len(3)),
        ("final_law_states.0.0", Str("b_hat_rad")), ("final_law_states.1.0", Str("d_hat_mps2")),
        ("final_law_states.2.0", Str("r_hat_rad_s2")), ("final_law_states.2.1", Number)]),
    json("simulate --scenario {dir}/short.toml --gains {dir}/gains-integral.toml --json", &[
        ("law", Str("integral")), ("final_law_states", Len(3))]),
    Case {
        files: &[
            ("{dir}/integral/trajectory.csv", F::CsvHeader(TRAJECTORY_HEADER)),
            ("{dir}/integral/estimates.png", F::Figure),
            ("{dir}/integral/estimates.svg", F::Figure),
        ],
        ..json("simulate --scenario {dir}/short.toml --law integral --sample 1 --out {dir}/integral --json", &[("law", Str("integral"))])
    },
    refused("simulate --scenario altitude-step --gains {dir}/gains-integral-negative.toml", 2, &["integral.c_specific_force_s = -1"]),
    refused("simulate --scenario altitude-step --gains {dir}/gains-integral-no-bound.toml", 2, &["integral.attitude_bound_deg = 0", "excludes the nominal model"]),
    refused("simulate --scenario altitude-step --gains {dir}/gains-law-unknown.toml", 2, &["law = \"pid\"", "\"integral\"", "\"lqr\""]),
    // The LQR (waverider-lqr): its flight, its weights from a file, its states reported;
    // a mistyped weight refused by name.
    json("simulate --scenario unhealthy-launch --law lqr --json", &[
        ("law", Str("lqr")), ("completed", Bool(true)), ("final_law_states", Len(2)),
        ("lyapunov_labels", Strs(&["", "", "W = eᵀPe [s]"]))]),
    json("simulate --scenario {dir}/short.toml --gains {dir}/gains-lqr.toml --json", &[("law", Str("lqr")), ("steps", Num(2000.0))]),
    refused("simulate --scenario {dir}/short.toml --gains {dir}/gains-lqr-unknown.toml", 2, &["[lqr]", "speed", "gains-lqr-unknown.toml"]),
    clap("simulate --scenario altitude-step --law pid", &["pid", "paper", "integral"]),
    clap("simulate --scenario altitude-step --plant wind-tunnel", &["wind-tunnel", "truth", "design"]),
    clap("simulate --scenario altitude-step --lever nose", &["nose", "reference", "speed"]),
    clap("simulate --case nominal", &["--scenario"]),
];

/// The columns of `lyapunov_terms.csv` (docs/commands.md).
const LYAPUNOV_TERMS_HEADER: &str = "t_s,segment,w0,w1,w2,w0_dot_plant,w1_dot_plant,w2_dot_plant,\
    w0_dot_model,w1_dot_model,w2_dot_model,w0_dot_feedback_form,w1_dot_feedback_form,\
    w2_dot_feedback_form,phugoid,flight_path_damping,atmosphere,alpha_saturation,attitude_lag,\
    throttle,eta_saturation,throttle_hold,attitude,pitch_saturation,pitch_rate_lag,pitch_rate,\
    delta_saturation,pitch_rate_hold,reduction_w0,reduction_w1,reduction_w2,model_error_w0,\
    model_error_w1,model_error_w2,residual_w0,residual_w1,residual_w2,sat_eta,sat_alpha,\
    sat_pitch,sat_delta";

/// The columns of `lyapunov_terms.csv` for a law with estimates (docs/commands.md).
const LYAPUNOV_TERMS_INTEGRAL_HEADER: &str =
    "t_s,segment,w0,w1,w2,w0_dot_plant,w1_dot_plant,w2_dot_plant,\
    w0_dot_model,w1_dot_model,w2_dot_model,w0_dot_feedback_form,w1_dot_feedback_form,\
    w2_dot_feedback_form,phugoid,flight_path_damping,atmosphere,alpha_saturation,attitude_lag,\
    throttle,eta_saturation,throttle_hold,attitude,pitch_saturation,pitch_rate_lag,pitch_rate,\
    delta_saturation,pitch_rate_hold,reduction_w0,reduction_w1,reduction_w2,model_error_w0,\
    model_error_w1,model_error_w2,residual_w0,residual_w1,residual_w2,w_i,w_i_dot,b_hat_deg,\
    d_hat_mps2,r_hat_deg_s2,b_eq_deg,d_eq_mps2,r_eq_deg_s2,along_directions_w2,\
    estimate_hold,altitude_integral,anti_windup,projection,estimate_step,error_drift,\
    outside_directions,sat_eta,sat_alpha,sat_pitch,sat_delta";

/// The columns of `samples.csv` (docs/commands.md).
const SAMPLES_HEADER: &str = "index,d_altitude_m,d_speed_mps,gamma_d_deg,d_theta_deg,d_q_deg_s,\
    altitude_m,speed_mps,gamma_deg,theta_deg,q_deg_s,w2,w2_dot,relative_rate_per_s,violation,\
    cause,sat_eta,sat_alpha,sat_pitch,sat_delta,inputs_converged";

#[rustfmt::skip]
const VERIFY: &[Case] = &[
    // The integral law: its functions on the corrected model, the estimates' moves counted.
    // The extended function W_I is a fourth function, with its checks in `extended` and
    // its columns in lyapunov_terms.csv (before the saturation flags).
    Case {
        files: &[
            ("{dir}/vi/lyapunov_terms.csv", F::CsvHeader(LYAPUNOV_TERMS_INTEGRAL_HEADER)),
            ("{dir}/vi/lyapunov_verification.png", F::Figure),
        ],
        ..json("verify flight --scenario unhealthy-launch --plant design --law integral --out {dir}/vi --json", &[
            ("law", Str("integral")), ("completed", Bool(true)), ("estimate_jumps.count", Number),
            ("estimate_jumps.total", Len(3)), ("max_ad_fd_rel_error", Number),
            ("functions", Len(4)), ("functions.3.function", Str("w_i")),
            ("extended.check.max_outside_rel", Number), ("extended.check.max_rel_error", Number),
            ("extended.model_error_w2", Number), ("extended.along_directions", Number),
            ("extended.parts.error-drift", Number), ("extended.equivalent_error_range", Len(3))])
    },
    json("verify flight --scenario unhealthy-launch --plant design --json", &[
        ("scenario", Str("unhealthy-launch")), ("case", Str("nominal")), ("plant", Str("design")),
        ("dt_s", Num(0.01)), ("instants", Num(6001.0)), ("duration_s", Num(60.0)),
        ("completed", Bool(true)), ("outcome", Str("explained-increases")),
        ("max_ad_fd_rel_error", Number), ("ad_fd_intervals_checked", Number),
        ("max_decomposition_residual", Number), ("tolerance.relative_rate_per_s", Num(1e-3)),
        ("functions", Len(3)), ("functions.2.function", Str("w2")),
        ("fraction_of_time_increasing.w0", Number), ("fraction_of_time_increasing.w1", Number),
        ("fraction_of_time_increasing.w2", Num(0.0)),
        ("increase_intervals.0.function", Str("w0")), ("increase_intervals.0.start_s", Number),
        ("increase_intervals.0.end_s", Number), ("increase_intervals.0.duration_s", Number),
        ("increase_intervals.0.rise", Number), ("increase_intervals.0.cause", Str("attitude-lag")),
        ("increase_intervals.0.contributions", Any), ("increase_intervals.0.at_peak.altitude_m", Number),
        ("jumps", Len(0)), ("mass_refresh_jumps", Num(6.0)), ("files", Len(0))]),
    // The altitude step: one reference switch, listed as a jump, not an increase.
    json("verify flight --scenario altitude-step --relative-rate 0.01 --json", &[
        ("jumps", Len(1)), ("jumps.0.t_s", Num(10.0)), ("jumps.0.kind", Str("reference-switch")),
        ("jumps.0.jump", Len(3)), ("tolerance.relative_rate_per_s", Num(0.01))]),
    text("verify flight --scenario unhealthy-launch", &["Lyapunov decrease along the flight", "outcome", "increase intervals", "model-error"]),
    Case {
        files: &[
            // 60 s every 0.1 s: 601 rows.
            ("{dir}/v/lyapunov_terms.csv", F::Csv(LYAPUNOV_TERMS_HEADER, 601)),
            ("{dir}/v/verification.json", F::Json(&[("outcome", Str("explained-increases"))])),
            ("{dir}/v/lyapunov_verification.png", F::Figure),
            ("{dir}/v/lyapunov_verification.svg", F::Figure),
        ],
        ..json("verify flight --scenario unhealthy-launch --sample 0.1 --out {dir}/v --json", &[("files", Len(4))])
    },
    refused("verify flight --scenario unhealthy-launch --dt 0", 2, &["dt_s = 0"]),
    refused("verify flight --scenario unhealthy-launch --sample 0.001", 2, &["--sample", "0.001"]),
    refused("verify flight --scenario unhealthy-launch --relative-rate -1", 2, &["relative_rate_per_s = -1"]),
    refused("verify flight --scenario altitude-step --case windy", 2, &["windy"]),
    // A law without the capability a workflow needs is refused by name, before any file.
    // The LQR's closed loop beside both laws' (one dual-number evaluation of its generic
    // closed loop; its Jacobian equals A_e - B_e K of the design, the lqr crate's test).
    json("schedule --closed-loop --law lqr --model design --masses 5000 --json", &[
        ("closed_loop", Len(12)), ("closed_loop_lqr", Len(12)), ("closed_loop_lqr.0.lqr.law", Str("lqr")),
        ("closed_loop_lqr.0.lqr.states", Len(7)), ("closed_loop_lqr.0.lqr.stable", Bool(true)),
        ("closed_loop_lqr.11.lqr.stable", Bool(true)), ("closed_loop_lqr.0.mach", Num(4.0))]),
    text("schedule --closed-loop --law lqr --model design --masses 5000", &["the LQR's closed loop at its rest point", "lqr_abscissa"]),
    clap("schedule --law lqr", &["--closed-loop"]),
    // The LQR along a flight: its own W = e'Pe with its exact rate (no paper structure).
    json("verify flight --scenario altitude-step --law lqr --json", &[
        ("law", Str("lqr")), ("function", Str("W = eᵀPe [s]")), ("plant", Str("truth")),
        ("instants", Num(40001.0)), ("completed", Bool(true)), ("outcome", Str("increases")),
        ("increase_intervals", Len(1)), ("increase_intervals.0.start_s", Num(0.0)),
        ("max_ad_fd_rel_error", Number), ("redefinitions", Number), ("files", Len(0))]),
    Case {
        files: &[
            // 400 s every 0.1 s: 4001 rows.
            ("{dir}/vr/lyapunov_rate.csv", F::Csv("t_s,segment,w,w_dot,altitude_m,mach,saturated", 4001)),
            ("{dir}/vr/verification.json", F::Json(&[("law", Str("lqr"))])),
            ("{dir}/vr/lyapunov_verification.png", F::Figure),
            ("{dir}/vr/lyapunov_verification.svg", F::Figure),
        ],
        ..json("verify flight --scenario altitude-step --law lqr --sample 0.1 --out {dir}/vr --json", &[("files", Len(4))])
    },
    // The LQR's region: W = e'Pe sampled over the box of {W <= 4 x its largest linear level}.
    Case {
        files: &[("{dir}/lqr-region/region.json", F::Json(&[("law", Str("lqr")), ("result.violations", Number)]))],
        ..json("verify region --altitude 24000 --mach 5 --law lqr --samples 1024 --out {dir}/lqr-region --json", &[
            ("law", Str("lqr")), ("evidence", Str("sampling")), ("result.settings.samples", Num(1024.0)),
            ("result.level_set_c", Number), ("result.level_limit.limited_by", Str("the upper AoA limit")),
            ("level_set_extent", Len(7)), ("problem.mach", Num(5.0)), ("files", Len(1))])
    },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("verify region --altitude 24000 --mach 5 --law lqr --samples 0 --out {dir}/bad", 2, &["samples = 0"]) },
    // The LQR's certificate: a shell beyond where the law is linear, or a bad level, is
    // refused with the limit named, before anything is written.
    Case { files: &[("{dir}/never-cert", F::Absent)], ..refused("verify certify --altitude 24000 --mach 5 --law lqr --c2 100 --out {dir}/never-cert", 2, &["c2 = 100", "largest level", "AoA limit"]) },
    Case { files: &[("{dir}/never-cert", F::Absent)], ..refused("verify certify --altitude 24000 --mach 5 --law lqr --c2 -1 --out {dir}/never-cert", 2, &["c2 = -1", "positive"]) },
    // The paper's box options are refused with the LQR, never silently ignored.
    Case { files: &[("{dir}/never-cert", F::Absent)], ..refused("verify certify --altitude 24000 --mach 5 --law lqr --box-altitude-m 500 --out {dir}/never-cert", 2, &["--box-altitude-m", "with --law lqr", "its own box"]) },
    refused("verify certify --altitude 24000 --mach 5 --law lqr --cross-time-s 1", 2, &["--cross-time-s with --law lqr"]),
    refused("verify certify --altitude 24000 --mach 5 --law lqr --max-seconds 10", 2, &["--max-seconds with --law lqr"]),
    refused("verify region --altitude 24000 --mach 5 --law lqr --flow feedback-form", 2, &["--flow with --law lqr"]),
    json("verify region --altitude 24000 --mach 5 --box-theta-deg 0 --box-q-deg-s 0 --json", &[
        ("reference.altitude_m", Num(24000.0)), ("reference.mach", Num(5.0)),
        ("reference.mass_kg", Num(5000.0)), ("case", Str("nominal")), ("flow", Str("full")),
        ("atmosphere", Str("exponential")), ("half_widths.altitude_m", Num(2000.0)),
        ("half_widths.speed_mps", Num(150.0)), ("half_widths.gamma_deg", Num(2.0)),
        ("half_widths.theta_deg", Num(0.0)), ("seed", Num(0.0)), ("samples", Num(4096.0)),
        ("violations", Number), ("violation_fraction", Number), ("worst.altitude_m", Number),
        ("worst.speed_mps", Number), ("worst.gamma_deg", Number), ("worst.theta_deg", Number),
        ("worst.q_deg_s", Number), ("worst.w2", Number), ("worst.w2_dot", Number),
        ("worst.cause", Str("alpha-saturation")), ("level_set_c", Number),
        ("outcome", Str("violated")), ("evidence", Str("sampling")), ("files", Len(0))]),
    json("verify region --altitude 24000 --mach 5 --mass 4500 --flow feedback-form --atmosphere homogeneous --box-altitude-m 100 --box-speed-mps 10 --box-gamma-deg 0.1 --box-theta-deg 0.1 --box-q-deg-s 0.2 --samples 512 --seed 7 --json", &[
        ("reference.mass_kg", Num(4500.0)), ("flow", Str("feedback-form")),
        ("atmosphere", Str("homogeneous")), ("samples", Num(512.0)), ("seed", Num(7.0)),
        ("violations", Num(0.0)), ("outcome", Str("no-violation-found"))]),
    text("verify region --altitude 24000 --mach 5 --samples 256", &["sampling evidence, not a proof", "worst state", "level set c"]),
    Case {
        files: &[
            ("{dir}/r/samples.csv", F::Csv(SAMPLES_HEADER, 300)),
            ("{dir}/r/region.json", F::Json(&[("samples", Num(300.0))])),
            ("{dir}/r/region_slices_altitude_speed.png", F::Figure),
            ("{dir}/r/region_slices_altitude_speed.svg", F::Figure),
            ("{dir}/r/region_slices_altitude_gamma.png", F::Figure),
            ("{dir}/r/region_slices_altitude_gamma.svg", F::Figure),
        ],
        ..json("verify region --altitude 24000 --mach 5 --samples 300 --out {dir}/r --json", &[("files", Len(6))])
    },
    // Bad input: exit 2 naming the quantity, and nothing written.
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("verify region --altitude 24000 --mach 5 --samples 0 --out {dir}/bad", 2, &["samples = 0"]) },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("verify region --altitude 24000 --mach 5 --samples -3 --out {dir}/bad", 2, &["samples = -3"]) },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("verify region --altitude 24000 --mach 5 --box-speed-mps -1 --out {dir}/bad", 2, &["speed_mps = -1"]) },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("verify region --altitude 50000 --mach 5 --out {dir}/bad", 2, &["altitude_m = 50000", "40000"]) },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("verify region --altitude 39000 --mach 5 --out {dir}/bad", 2, &["box altitude_m = 41000"]) },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("verify region --altitude 24000 --mach 5 --case windy --out {dir}/bad", 2, &["windy", "paper-low-torque"]) },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("verify region --altitude 24000 --mach 5 --mass 9000 --out {dir}/bad", 2, &["mass_kg = 9000"]) },
    refused("verify region --altitude 24000 --mach 5 --threads 0", 2, &["threads = 0"]),
    clap("verify region --altitude 24000 --mach 5 --flow sideways", &["sideways", "full", "feedback-form"]),
    clap("verify region --mach 5", &["--altitude"]),
    text("verify --help", &["Usage: waverider verify", "flight", "region", "certify", "check-certificate"]),
    // The certificate: a small box where Ẇ₂ is well negative is proven.
    json(CERTIFY_SMALL_BOX, &[
        ("outcome", Str("certified")), ("c1", Num(0.0)), ("c2", Num(1e9)), ("leaves_proven", Number),
        ("leaves_failed", Num(0.0)), ("leaves_open", Num(0.0)), ("proven_volume_fraction", Num(1.0)),
        ("undecided_boxes", Num(0.0)), ("boxes_per_second", Number), ("failed", Len(0))]),
    // The default box: c₂ from the region check, c₁ = c₂/10; nowhere near provable in 50 boxes.
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("verify certify --altitude 24000 --mach 5 --c2 -1 --out {dir}/bad", 2, &["c2 = -1", "positive"]) },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("verify certify --altitude 24000 --mach 5 --c1 5 --c2 1 --out {dir}/bad", 2, &["c2 = 1", "must be below c2 = 1"]) },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("verify certify --altitude 24000 --mach 5 --c2 nan --out {dir}/bad", 2, &["c2 = NaN"]) },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("verify certify --altitude 24000 --mach 5 --max-boxes 0 --out {dir}/bad", 2, &["max-boxes = 0"]) },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("verify certify --altitude 24000 --mach 5 --flow feedback-form --c2 1 --out {dir}/bad", 2, &["flow", "full flow (11) only"]) },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("verify certify --altitude 24000 --mach 5 --center-altitude-m 5000 --out {dir}/bad", 2, &["c2", "give c2"]) },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("verify certify --altitude 24000 --mach 5 --max-seconds -1 --out {dir}/bad", 2, &["max seconds = -1"]) },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("verify certify --altitude 24000 --mach 5 --c2 1 --cross-time-s -1 --out {dir}/bad", 2, &["cross time (s) = -1", "at least 0"]) },
    refused("verify check-certificate {dir}/missing.json", 2, &["missing.json"]),
    refused("verify check-certificate {dir}/light.toml", 2, &["certificate = \"", "light.toml\": is not a certificate"]),
];

/// A box around (h₀ + 600 m, V₀ − 30 m/s, γ_D 0.8°, θ − θ_c 0.2°, q − q_c −0.5°/s) at
/// (24 km, Mach 5) where Ẇ₂ ≈ −6: certified.
const CERTIFY_SMALL_BOX: &str = "verify certify --altitude 24000 --mach 5 --center-altitude-m 600 --center-speed-mps -30 --center-gamma-deg 0.8 --center-theta-deg 0.2 --center-q-deg-s -0.5 --box-altitude-m 12 --box-speed-mps 0.9 --box-gamma-deg 0.012 --box-theta-deg 0.012 --box-q-deg-s 0.03 --c1 0 --c2 1e9 --json";

/// The LQR's exact rate along a flight against the change of W between instants: the gap is
/// first order in the control period (the integrators move in steps), so it is small at the
/// default period and shrinks when the period is halved (an independent check of Ẇ).
#[test]
fn the_lqr_rate_along_a_flight_converges_to_the_change_of_w() {
    let gap = |dt: &str| {
        let o = run(
            &format!("verify flight --scenario altitude-step --law lqr --dt {dt} --json")
                .split(' ')
                .map(String::from)
                .collect::<Vec<_>>(),
        );
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let j: Value = serde_json::from_slice(&o.stdout).unwrap();
        j["max_ad_fd_rel_error"].as_f64().unwrap()
    };
    let (coarse, fine) = (gap("0.01"), gap("0.005"));
    assert!(coarse < 1e-3, "{coarse}");
    assert!(fine < coarse / 1.5, "{fine} vs {coarse}");
}

/// The LQR's certificate at 24 km, Mach 5 (issue 30): the default shell, c₂ half the
/// largest level where the law is linear, c₁ = c₂/10, proven and re-checked from its file;
/// the file altered is refused.
#[test]
fn the_lqr_certificate_at_24km_mach5_is_proven_and_rechecked_from_its_file() {
    let dir = fixtures();
    let out = dir.path().join("lqr-cert");
    let args: Vec<String> = format!(
        "verify certify --law lqr --altitude 24000 --mach 5 --json --out {}",
        out.display()
    )
    .split(' ')
    .map(String::from)
    .collect();
    let o = run(&args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["outcome"], "certified");
    assert_eq!(j["law"], "lqr");
    assert!(j["level_ratio"].as_f64().unwrap() >= 10.0);
    assert_eq!(j["faces_proven"], true);
    assert_eq!(j["leaves_failed"], 0);
    assert_eq!(j["level_limit"]["limited_by"], "the upper AoA limit");
    // c₂ is half the largest level (the default fraction).
    let c2 = j["c2"].as_f64().unwrap();
    let level = j["level_limit"]["level"].as_f64().unwrap();
    assert!((c2 / level - 0.5).abs() < 1e-12, "{c2} {level}");
    // Two independent methods agree: the sampled region (65,536 points of the box of
    // {W <= 4 x the largest linear level}) finds no violation inside the certified shell.
    let o = run(
        &"verify region --law lqr --altitude 24000 --mach 5 --samples 65536 --json"
            .split(' ')
            .map(String::from)
            .collect::<Vec<_>>(),
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let region: Value = serde_json::from_slice(&o.stdout).unwrap();
    let sampled_c = region["result"]["level_set_c"].as_f64().unwrap();
    assert!(
        sampled_c > c2,
        "sampled safe level {sampled_c} below the certified {c2}"
    );
    assert_eq!(j["extent"].as_array().unwrap().len(), 7);
    let file = out.join("certificate.json");
    let ok = check_certificate(&file);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    assert!(String::from_utf8_lossy(&ok.stdout).contains("valid certificate"));
    let mut cert: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(cert["format"], "waverider-lqr-certificate-1");
    // A proven leaf claimed outside the shell: it is inside, so the claim fails (exit 1).
    let leaves = cert["certificate"]["leaves"].as_array().unwrap().clone();
    let k = leaves.iter().position(|l| l["kind"] == "proven").unwrap();
    let mut lie = cert.clone();
    lie["certificate"]["leaves"][k]["kind"] = "outside".into();
    let altered = dir.path().join("lqr-altered.json");
    std::fs::write(&altered, serde_json::to_string(&lie).unwrap()).unwrap();
    let o = check_certificate(&altered);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stdout).contains("does not hold again"));
    // One leaf dropped: the leaves no longer tile the box.
    cert["certificate"]["leaves"]
        .as_array_mut()
        .unwrap()
        .remove(k);
    let cut = dir.path().join("lqr-cut.json");
    std::fs::write(&cut, serde_json::to_string(&cert).unwrap()).unwrap();
    let o = check_certificate(&cut);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stdout).contains("cover"));
}

#[test]
fn check_certificate_accepts_a_certificate_and_rejects_it_altered() {
    let dir = fixtures();
    let out = dir.path().join("cert");
    let mut args: Vec<String> = CERTIFY_SMALL_BOX.split(' ').map(String::from).collect();
    args.extend(["--out".into(), out.display().to_string()]);
    let o = run(&args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let file = out.join("certificate.json");
    for slice in ["altitude_speed", "altitude_gamma"] {
        let png = out.join(format!("certificate_slices_{slice}.png"));
        assert!(png.is_file(), "{} missing", png.display());
    }
    let ok = check_certificate(&file);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    assert!(String::from_utf8_lossy(&ok.stdout).contains("valid certificate"));
    // The file holds the bisection tree, one character per node, not every leaf's box.
    let text = std::fs::read_to_string(&file).unwrap();
    let mut cert: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(cert["format"], "waverider-certificate-2");
    assert!(cert["result"].get("leaves").is_none());
    let nodes = cert["result"]["tree"]["nodes"]
        .as_str()
        .unwrap()
        .to_string();
    let leaves = nodes.chars().filter(|c| "opfn".contains(*c)).count();
    assert_eq!(
        leaves,
        nodes.chars().filter(|c| c.is_ascii_digit()).count() + 1
    );
    // One leaf's claim changed: proven → outside the shell (0 ≤ W₂ ≤ 1e9 here).
    let k = nodes.find('p').expect("a proven leaf");
    let mut lie = nodes.clone();
    lie.replace_range(k..k + 1, "o");
    cert["result"]["tree"]["nodes"] = serde_json::json!(lie);
    let altered = dir.path().join("altered.json");
    std::fs::write(&altered, serde_json::to_string(&cert).unwrap()).unwrap();
    // A tree cut short is not a certificate (exit 2, the place named).
    cert["result"]["tree"]["nodes"] = serde_json::json!(&nodes[..nodes.len() - 1]);
    let truncated = dir.path().join("truncated.json");
    std::fs::write(&truncated, serde_json::to_string(&cert).unwrap()).unwrap();
    let o = check_certificate(&truncated);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bisection tree: the tree ends after"), "{err}");
    // The default box: c₂ from the region check, c₁ = c₂/10; nowhere near provable in 50
    // boxes: exit 1, the table printed, the budget named.
    let o = run(&"verify certify --altitude 24000 --mach 5 --max-boxes 50"
        .split(' ')
        .map(String::from)
        .collect::<Vec<_>>());
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stdout).contains("budget-exhausted"));
    assert!(String::from_utf8_lossy(&o.stderr).contains("the box or time budget ran out"));
    let bad = check_certificate(&altered);
    assert_eq!(bad.status.code(), Some(1));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("does not hold"), "{err}");
}

/// The columns of `schedule.csv` (docs/commands.md).
const SCHEDULE_HEADER: &str = "model,mass_kg,mach,altitude_m,alpha_deg,delta_deg,eta,lift_to_drag,\
    feasible,lever_m,short_period_omega_rad_s,short_period_zeta,phugoid_omega_rad_s,phugoid_zeta,\
    phugoid_period_s,height_time_constant_s,rhp_zero_h,rhp_zero_h_d";

#[rustfmt::skip]
const SCHEDULE: &[Case] = &[
    // Default: Mach 4 … 8 in 17 points × two masses × two models.
    json("schedule --json", &[
        ("settings.mach_min", Num(4.0)), ("settings.mach_max", Num(8.0)), ("settings.points", Num(17.0)),
        ("settings.masses_kg", Len(2)), ("settings.models", Strs(&["design", "truth"])),
        ("points", Len(68)), ("points.0.model", Str("design")), ("points.0.mass_kg", Num(5000.0)),
        ("points.0.mach", Num(4.0)), ("points.0.altitude_m", Num(20_000.0)),
        ("points.0.alpha_deg", Number), ("points.0.delta_deg", Number), ("points.0.eta", Number),
        ("points.0.lift_to_drag", Number), ("points.0.feasible", Bool(true)), ("points.0.lever_m", Number),
        ("points.0.modes", Any), ("points.0.zeros_h", Any), ("points.0.zeros_h_d", Any),
        ("files", Len(0))]),
    json("schedule --mach-min 5 --mach-max 6 --points 3 --masses 4000 --model truth --json", &[
        ("points", Len(3)), ("points.1.mach", Num(5.5)), ("points.1.model", Str("truth")),
        ("points.1.mass_kg", Num(4000.0)), ("points.1.altitude_m", Num(23_750.0))]),
    text("schedule --points 3", &["reference schedule", "SP_wn", "eta = ", "exceeds its maximum 1"]),
    Case {
        files: &[
            ("{dir}/s/schedule.csv", F::Csv(SCHEDULE_HEADER, 2 * 2 * 5)),
            ("{dir}/s/schedule.json", F::Json(&[("points", Len(20))])),
            ("{dir}/s/schedule_trim.png", F::Figure),
            ("{dir}/s/schedule_trim.svg", F::Figure),
            ("{dir}/s/schedule_eigenvalues.png", F::Figure),
            ("{dir}/s/schedule_eigenvalues.svg", F::Figure),
            ("{dir}/s/schedule_zeros.png", F::Figure),
            ("{dir}/s/schedule_zeros.svg", F::Figure),
        ],
        ..json("schedule --points 5 --out {dir}/s --json", &[("files", Len(8))])
    },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("schedule --mach-min 7 --mach-max 5 --out {dir}/bad", 2, &["mach_min = 7"]) },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("schedule --points 1 --out {dir}/bad", 2, &["points = 1"]) },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("schedule --mach-max 12 --out {dir}/bad", 2, &["mach_max = 12", "9"]) },
    Case { files: &[("{dir}/bad", F::Absent)], ..refused("schedule --masses 5000,9000 --out {dir}/bad", 2, &["mass_kg = 9000"]) },
    clap("schedule --model wind-tunnel", &["wind-tunnel", "design", "truth"]),
    text("schedule --help", &["Usage: waverider schedule", "reference schedule"]),
];

#[rustfmt::skip]
const MONTECARLO: &[Case] = &[
    json("montecarlo --scenario unhealthy-launch --runs 20 --seed 3 --json", &[
        ("scenario", Str("unhealthy-launch")), ("runs", Num(20.0)), ("seed", Num(3.0)),
        ("summary.runs", Num(20.0)), ("summary.successes", Number), ("summary.success_rate", Number),
        ("summary.success_interval_95", Len(2)), ("summary.max_abs_q_deg_s.p50", Number),
        ("summary.abs_final_altitude_error_m.p95", Number), ("summary.worst", Len(5)),
        ("summary.worst.0.index", Number), ("summary.worst.0.seed", Number), ("files", Len(0))]),
    text("montecarlo --scenario unhealthy-launch --runs 10", &["Monte Carlo campaign", "Wilson", "worst runs"]),
    json("montecarlo --scenario unhealthy-launch --runs 8 --law lqr --json", &[
        ("runs", Num(8.0)), ("summary.runs", Num(8.0)), ("summary.successes", Number)]),
    text("montecarlo --print-default", &["[factors.lift]", "min = 0.68", "[success]"]),
    Case {
        files: &[
            ("{dir}/mc/runs.csv", F::Csv("index,seed,lift,drag,moment,thrust,", 12)),
            ("{dir}/mc/montecarlo.json", F::Json(&[("runs", Num(12.0)), ("seed", Num(1.0))])),
            ("{dir}/mc/summary.json", F::Json(&[("runs", Num(12.0))])),
            ("{dir}/mc/montecarlo_bands.png", F::Figure),
            ("{dir}/mc/montecarlo_bands.svg", F::Figure),
            ("{dir}/mc/montecarlo_histogram_q.png", F::Figure),
            ("{dir}/mc/montecarlo_histogram_altitude.svg", F::Figure),
        ],
        ..json("montecarlo --scenario unhealthy-launch --runs 12 --seed 1 --out {dir}/mc --json", &[("replay", Len(5)), ("files", Len(13))])
    },
    refused("montecarlo --scenario unhealthy-launch --runs 0", 2, &["runs = 0"]),
    // Sizes are bounded before anything is allocated (the request once aborted the process
    // allocating 80 TB of run indices).
    refused("montecarlo --scenario unhealthy-launch --runs 10000000000000", 2, &["runs = 10000000000000", "[1, 10000000]"]),
    refused("montecarlo --scenario unhealthy-launch --runs=-3", 2, &["runs = -3", "[1, 10000000]"]),
    refused("montecarlo --scenario unhealthy-launch --runs 5 --shard 3/2", 2, &["shard = \"3/2\": must be I/N with 1 ≤ I ≤ N"]),
    refused("montecarlo --scenario unhealthy-launch --runs 5 --threads 0", 2, &["threads = 0"]),
    refused("montecarlo --scenario unhealthy-launch --runs 5 --campaign {dir}/campaign-unknown.toml", 2, &["wind"]),
    refused("montecarlo --scenario unhealthy-launch --runs 5 --campaign {dir}/campaign-inverted.toml", 2, &["factors.drag.min = 2"]),
    refused("montecarlo --scenario nowhere --runs 5", 2, &["nowhere"]),
    clap("montecarlo --runs 5", &["--scenario"]),
];

#[rustfmt::skip]
const TUNE: &[Case] = &[
    // α_max = 1° is below every reference's trim AoA: refused before any flight, exit 1,
    // the family and the condition named; the table still printed; no gains file written.
    Case {
        code: 1,
        out: Out::Text(&["gain tuning", "infeasible"]),
        err: Err::Line(&["alpha-max", "unhealthy-launch", "alpha ="]),
        files: &[("{dir}/never.toml", F::Absent)],
        ..refused("tune --alpha-max-deg 1 --write {dir}/never.toml", 1, &[])
    },
    refused("tune --alpha-min-deg 9", 2, &["alpha_min_deg = 9", "alpha_max_deg = 8"]),
    refused("tune --law lqr --targets {dir}/targets-unknown.toml", 2, &["k_zeta", "altitude_clip_m"]),
    refused("tune --margin-deg nan", 2, &["margin_deg = NaN"]),
    refused("tune --margin-deg 6", 2, &["margin_deg = 6"]),
    refused("tune --q-max-deg-s -1", 2, &["q_max_deg_s = -1"]),
    refused("tune --cases nominal,windy", 2, &["windy", "paper-low-torque"]),
    refused("tune --targets {dir}/targets-unknown.toml", 2, &["k_zeta"]),
    refused("tune --targets {dir}/targets-inverted.toml", 2, &["k_q_per_s.max = 1"]),
    refused("tune --max-iterations 0", 2, &["max_iterations = 0"]),
    text("tune --help", &["Usage: waverider tune", "Clarabel"]),
];

#[rustfmt::skip]
const HELP: &[Case] = &[
    text("--help", &["Usage: waverider", "Exit codes"]),
    text("trim --help", &["Usage: waverider trim"]),
    text("linearize --help", &["Usage: waverider linearize"]),
    text("lever --help", &["Usage: waverider lever", "reference schedule"]),
    text("manifold --help", &["Usage: waverider manifold"]),
    text("simulate --help", &["Usage: waverider simulate"]),
    text("vehicle --help", &["Usage: waverider vehicle"]),
    text("gains --help", &["Usage: waverider gains"]),
    text("scenario --help", &["Usage: waverider scenario"]),
    text("verify flight --help", &["Usage: waverider verify flight", "unexplained"]),
    text("verify region --help", &["Usage: waverider verify region", "not a proof"]),
];

// ---------------------------------------------------------------------------------------------
// The checker

/// The subcommands a `--help` text lists under "Commands:" (without `help`).
fn listed_subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(String::from)
        .collect()
}

/// Every command of the tree, walked from `waverider --help` through each subcommand's own
/// help: each answers `--help` with exit 0, its own usage line (`Usage: waverider <path>`),
/// and a description for every option it lists (a line of the options block that names a
/// flag and says nothing would be a flag without docs). The tree must contain every command
/// of the README's tour, so a command dropped from the CLI fails here.
#[test]
fn help_answers_for_every_command_of_the_tree() {
    let mut pending: Vec<Vec<String>> = vec![vec![]];
    let mut seen: Vec<String> = Vec::new();
    while let Some(path) = pending.pop() {
        let mut args = path.clone();
        args.push("--help".into());
        let o = run(&args);
        let name = path.join(" ");
        assert_eq!(o.status.code(), Some(0), "{name} --help");
        let help = String::from_utf8(o.stdout).unwrap();
        let usage = format!("Usage: waverider {name}").trim_end().to_string();
        assert!(help.contains(&usage), "{name}: no {usage:?} in\n{help}");
        let options: Vec<&str> = help
            .lines()
            .skip_while(|l| !l.starts_with("Options:"))
            .skip(1)
            .take_while(|l| l.is_empty() || l.starts_with(' '))
            .collect();
        assert!(
            options.iter().any(|l| l.contains("--help")),
            "{name}: no --help option"
        );
        for l in &options {
            // `  -x, --flag <V>  doc` or `      --flag <V>` followed by an indented doc line.
            // A flag line starts `-x` or `--flag`; `- value: doc` lines list possible values.
            let t = l.trim_start();
            let flag = t.starts_with("--")
                || (t.starts_with('-')
                    && t.chars().nth(1).is_some_and(|c| c.is_ascii_alphanumeric()));
            let documented = l.trim_start().contains("  ")
                || options
                    .iter()
                    .skip_while(|m| *m != l)
                    .nth(1)
                    .is_some_and(|next| {
                        !next.trim_start().starts_with('-') && !next.trim().is_empty()
                    });
            assert!(
                !flag || documented,
                "{name}: option without a description: {l:?}"
            );
        }
        for sub in listed_subcommands(&help) {
            let mut p = path.clone();
            p.push(sub);
            pending.push(p);
        }
        seen.push(name);
    }
    for want in [
        "trim",
        "manifold",
        "lever",
        "linearize",
        "vehicle",
        "simulate",
        "gains",
        "scenario",
        "verify flight",
        "verify region",
        "verify certify",
        "verify check-certificate",
        "schedule",
        "montecarlo",
        "tune",
        "report",
    ] {
        assert!(
            seen.iter().any(|s| s == want),
            "{want} missing from the command tree: {seen:?}"
        );
    }
}

/// `waverider verify check-certificate PATH`.
fn check_certificate(path: &Path) -> Output {
    run(&[
        "verify".into(),
        "check-certificate".into(),
        path.display().to_string(),
    ])
}

fn run(args: &[String]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_waverider"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn expand(s: &str, dir: &Path) -> String {
    s.replace("{dir}", dir.to_str().unwrap())
}

/// The value at a dotted path (`""` is the document itself).
fn at<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    if path.is_empty() {
        return Some(v);
    }
    path.split('.')
        .try_fold(v, |v, key| match key.parse::<usize>() {
            Ok(i) if v.is_array() => v.get(i),
            _ => v.get(key),
        })
}

fn check_value(doc: &Value, path: &str, want: V) -> Result<(), String> {
    let got = at(doc, path).filter(|v| !v.is_null());
    let Some(got) = got else {
        return Err(format!("{path:?} missing"));
    };
    let ok = match want {
        Any => true,
        Number => got.is_number(),
        Num(x) => got.as_f64() == Some(x),
        Str(s) => got.as_str() == Some(s),
        Bool(b) => got.as_bool() == Some(b),
        Len(n) => got.as_array().map(Vec::len) == Some(n),
        Strs(names) => {
            got.as_array()
                .map(|a| a.iter().map(|x| x.as_str()).collect::<Vec<_>>())
                == Some(names.iter().map(|s| Some(*s)).collect())
        }
    };
    if ok {
        Ok(())
    } else {
        Err(format!("{path:?} = {got} but expected {want:?}"))
    }
}

fn check_json(text: &str, paths: &[(&str, V)]) -> Vec<String> {
    match serde_json::from_str::<Value>(text) {
        Err(e) => vec![format!("not JSON ({e}): {text:.200}")],
        Ok(doc) => paths
            .iter()
            .filter_map(|(p, v)| check_value(&doc, p, *v).err())
            .collect(),
    }
}

fn check_file(path: &Path, want: F) -> Vec<String> {
    let name = path.display();
    if let F::Absent = want {
        return if path.exists() {
            vec![format!("{name} exists")]
        } else {
            Vec::new()
        };
    }
    let Ok(bytes) = std::fs::read(path) else {
        return vec![format!("{name} was not written")];
    };
    let text = String::from_utf8_lossy(&bytes);
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    match want {
        F::Figure => (bytes.len() <= 1000)
            .then(|| format!("{name}: {} bytes", bytes.len()))
            .into_iter()
            .collect(),
        F::Json(paths) => check_json(&text, paths)
            .into_iter()
            .map(|e| format!("{name}: {e}"))
            .collect(),
        F::Csv(prefix, _) | F::CsvHeader(prefix) => {
            let mut e = Vec::new();
            if !text.starts_with(prefix) {
                e.push(format!(
                    "{name}: header {:?} does not start with {prefix:?}",
                    header.join(",")
                ));
            }
            let n = lines.count();
            match want {
                F::Csv(_, rows) if n != rows => {
                    e.push(format!("{name}: {n} data rows, expected {rows}"))
                }
                F::CsvHeader(_) if n == 0 => e.push(format!("{name}: no data row")),
                _ => {}
            }
            e
        }
        F::Absent => unreachable!("handled above"),
        F::CsvFirstRow(values) => {
            let row: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
            values
                .iter()
                .filter_map(|(col, x)| {
                    let Some(i) = header.iter().position(|h| h == col) else {
                        return Some(format!("{name}: no column {col}"));
                    };
                    let got = row.get(i).and_then(|s| s.parse::<f64>().ok());
                    (got != Some(*x))
                        .then(|| format!("{name}: first {col} = {got:?}, expected {x}"))
                })
                .collect()
        }
    }
}

/// Runs one case and returns what is wrong with it.
fn check(case: &Case, dir: &Path) -> Vec<String> {
    let args: Vec<String> = case
        .args
        .split_whitespace()
        .map(|a| expand(a, dir))
        .collect();
    let o = run(&args);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    let mut errors = Vec::new();
    if o.status.code() != Some(case.code) {
        errors.push(format!(
            "exit code {:?}, expected {} (stderr {stderr:?})",
            o.status.code(),
            case.code
        ));
    }
    if stderr.contains("panicked") {
        errors.push(format!("panic: {stderr}"));
    }
    match case.out {
        Out::Nothing => {
            if !stdout.is_empty() {
                errors.push(format!("stdout not empty: {stdout:.200}"));
            }
        }
        Out::Json(paths) => errors.extend(check_json(&stdout, paths)),
        Out::Text(needles) => {
            if serde_json::from_str::<Value>(&stdout).is_ok() {
                errors.push("stdout is JSON, expected a table".into());
            }
            for n in needles {
                if !stdout.contains(n) {
                    errors.push(format!("{n:?} not in stdout {stdout:.300}"));
                }
            }
        }
        Out::Exact(s) => {
            if stdout != s {
                errors.push(format!(
                    "stdout differs from the expected text: {stdout:.200}"
                ));
            }
        }
    }
    let error_lines: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error")).collect();
    match case.err {
        Err::Quiet => {
            if !error_lines.is_empty() {
                errors.push(format!("unexpected error: {stderr}"));
            }
        }
        Err::Line(needles) => {
            // README: "errors go to stderr on one line naming the quantity, its value and the
            // limit".
            if stderr.trim_end().lines().count() != 1 || error_lines.len() != 1 {
                errors.push(format!("stderr is not one error line: {stderr:?}"));
            }
            for n in needles {
                if !stderr.contains(n) {
                    errors.push(format!("{n:?} not in stderr {stderr:?}"));
                }
            }
            // A value that is not a number is quoted as given: no message says `NaN` unless
            // the user typed it.
            if stderr.contains("NaN") && !case.args.to_lowercase().contains("nan") {
                errors.push(format!(
                    "NaN in a message the user did not type it in: {stderr:?}"
                ));
            }
        }
        Err::Clap(needles) => {
            if error_lines.is_empty() {
                errors.push(format!("no error line in {stderr:?}"));
            }
            for n in needles {
                if !stderr.contains(n) {
                    errors.push(format!("{n:?} not in stderr {stderr:?}"));
                }
            }
        }
    }
    let mut dirs: Vec<PathBuf> = Vec::new();
    for (path, want) in case.files {
        let p = PathBuf::from(expand(path, dir));
        errors.extend(check_file(&p, *want));
        if let Some(parent) = p.parent() {
            if !dirs.iter().any(|d| d == parent) {
                dirs.push(parent.to_path_buf());
            }
        }
    }
    // Every file is written whole (temporary file, then rename): nothing else is left.
    for d in dirs {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') || name.contains("tmp") {
                errors.push(format!("left behind in {}: {name}", d.display()));
            }
        }
    }
    errors
}

/// Runs every case of a table (each in its own fixture directory) and reports all failures.
fn check_table(table: &[Case]) {
    let mut failures = Vec::new();
    for case in table {
        let dir = fixtures();
        let errors = check(case, dir.path());
        if !errors.is_empty() {
            failures.push(format!(
                "waverider {}:\n    {}",
                case.args,
                errors.join("\n    ")
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        table.len(),
        failures.join("\n")
    );
}

#[test]
fn trim() {
    check_table(TRIM);
}

#[test]
fn linearize() {
    check_table(LINEARIZE);
}

#[test]
fn lever() {
    check_table(LEVER);
}

#[test]
fn manifold() {
    check_table(MANIFOLD);
}

#[test]
fn vehicle_files() {
    check_table(VEHICLE);
}

#[test]
fn gains_and_scenarios() {
    check_table(GAINS_AND_SCENARIOS);
}

#[test]
fn simulate() {
    check_table(SIMULATE);
}

#[test]
fn verify() {
    check_table(VERIFY);
}

#[test]
fn schedule() {
    check_table(SCHEDULE);
}

#[test]
fn montecarlo() {
    check_table(MONTECARLO);
}

fn json_of(args: &[&str]) -> Value {
    let o = run(&args.iter().map(|s| s.to_string()).collect::<Vec<_>>());
    assert_eq!(
        o.status.code(),
        Some(0),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn a_campaign_directory_in_use_is_refused_naming_its_holder_and_not_touched() {
    // A second run on a directory another run writes to (its lock names this test's own
    // process, which is alive) exits 1 with the holder in one error line, and leaves every
    // file as it was.
    let dir = fixtures();
    let out = dir.path().join("busy");
    let args = |flag: &str| -> Vec<String> {
        [
            "montecarlo",
            "--scenario",
            "unhealthy-launch",
            "--runs",
            "3",
            flag,
            &out.display().to_string(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let first = run(&args("--out"));
    assert_eq!(first.status.code(), Some(0));
    let lock = out.join(".waverider.lock");
    assert!(!lock.exists(), "the lock is released when the run ends");
    let snapshot = |d: &std::path::Path| -> Vec<(std::path::PathBuf, Vec<u8>)> {
        let mut v: Vec<_> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| {
                let p = e.unwrap().path();
                let bytes = std::fs::read(&p).unwrap();
                (p, bytes)
            })
            .collect();
        v.sort();
        v
    };
    let holder = format!("pid {} since 0 (unix time)\n", std::process::id());
    std::fs::write(&lock, &holder).unwrap();
    let before = snapshot(&out);
    for flag in ["--resume", "--out"] {
        let o = run(&args(flag));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{flag}: {err}");
        assert!(
            err.contains("being written by another run")
                && err.contains(&format!("pid {}", std::process::id()))
                && err.trim_end().lines().count() == 1,
            "{flag}: {err}"
        );
        assert_eq!(snapshot(&out), before, "{flag} touched the directory");
    }
    // Unlocked, the directory that holds a campaign is not started anew by --out (exit 2,
    // untouched) unless --force is given.
    std::fs::remove_file(&lock).unwrap();
    let before = snapshot(&out);
    let o = run(&args("--out"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("holds a campaign") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(snapshot(&out), before, "--out touched the campaign");
    let mut forced = args("--out");
    forced.push("--force".into());
    assert_eq!(run(&forced).status.code(), Some(0));
}

#[test]
fn campaigns_are_identical_whatever_the_threads_shards_and_resumes_and_replay_exactly() {
    // The README's promises: one seed, one result — with 1 or 2 threads, as two shards
    // merged, or interrupted (a truncated runs.csv) and resumed; and a worst run's replay
    // file flown by `simulate` gives that run's final error to the last digit.
    let dir = fixtures();
    let d = |n: &str| dir.path().join(n).display().to_string();
    let base = [
        "montecarlo",
        "--scenario",
        "unhealthy-launch",
        "--runs",
        "24",
        "--seed",
        "5",
    ];
    let with = |extra: &[&str]| -> Vec<String> {
        base.iter().chain(extra).map(|s| s.to_string()).collect()
    };
    let one = json_of(
        &with(&["--threads", "1", "--out", &d("one"), "--json"])
            .iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>(),
    );
    let two = json_of(
        &with(&["--threads", "2", "--json"])
            .iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>(),
    );
    assert_eq!(one["summary"], two["summary"]);
    for s in ["1/2", "2/2"] {
        let name = format!("shard{}", &s[..1]);
        json_of(
            &with(&["--shard", s, "--out", &d(&name), "--json"])
                .iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>(),
        );
    }
    let merged = json_of(&[
        "montecarlo",
        "--merge",
        &d("shard1"),
        &d("shard2"),
        "--out",
        &d("merged"),
        "--json",
    ]);
    assert_eq!(merged["summary"], one["summary"]);
    let runs = std::fs::read(dir.path().join("one/runs.csv")).unwrap();
    assert_eq!(
        std::fs::read(dir.path().join("merged/runs.csv")).unwrap(),
        runs
    );
    // Interrupted: shard 1's file with its last line cut, then resumed as the whole campaign.
    let path = dir.path().join("shard1/runs.csv");
    let text = std::fs::read(&path).unwrap();
    std::fs::write(&path, &text[..text.len() - 25]).unwrap();
    let resumed = json_of(
        &with(&["--resume", &d("shard1"), "--json"])
            .iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>(),
    );
    assert_eq!(resumed["summary"], one["summary"]);
    assert_eq!(std::fs::read(&path).unwrap(), runs);
    // The worst run, replayed.
    let worst = &one["summary"]["worst"][0];
    let i = worst["index"].as_u64().unwrap();
    let replay = d(&format!("one/replay-{i}.toml"));
    let sim = json_of(&[
        "simulate",
        "--scenario",
        &replay,
        "--case",
        &format!("run-{i}"),
        "--json",
    ]);
    let segs = sim["segments"].as_array().unwrap();
    assert_eq!(
        segs.last().unwrap()["final_altitude_error_m"],
        worst["final_altitude_error_m"]
    );
}

#[test]
fn tune() {
    check_table(TUNE);
}

#[test]
fn a_tuned_gains_file_round_trips_through_gains_and_flies() {
    // One iteration (the round trip, not the tuning, is what is tested here): the file
    // `tune --write` makes is accepted by `gains FILE` and by `simulate --gains`, and holds the
    // gains `tune --json` reports.
    let dir = fixtures();
    let file = dir.path().join("tuned.toml");
    let f = file.display().to_string();
    let tuned = json_of(&["tune", "--max-iterations", "1", "--write", &f, "--json"]);
    let mut back = json_of(&["gains", &f, "--json"]);
    // `gains --json` puts the law and the integral law's table beside the paper's gains.
    let keys = back.as_object_mut().unwrap();
    assert_eq!(keys.remove("law"), Some(Value::from("paper")));
    assert!(keys.remove("integral").is_some());
    assert_eq!(back, tuned["gains"]);
    json_of(&[
        "simulate",
        "--scenario",
        "unhealthy-launch",
        "--gains",
        &f,
        "--json",
    ]);
}

#[test]
fn an_lqr_tuning_moves_its_weights_and_writes_a_gains_file_that_flies_the_lqr() {
    // Three iterations of `tune --law lqr` (the worst excess is then below the 0.05° a
    // finished tuning accepts): the law tuned is the LQR (no paper gains in the result),
    // every weight but the speed clip free, the simulated merit lowered (the default LQR
    // exceeds its limits after the window by more than 1°: the altitude step's command
    // takes α to 11°), and the written file selects the LQR with the tuned weights, which
    // `simulate --gains` flies.
    let dir = fixtures();
    let file = dir.path().join("tuned-lqr.toml");
    let f = file.display().to_string();
    let tuned = json_of(&[
        "tune",
        "--law",
        "lqr",
        "--max-iterations",
        "3",
        "--write",
        &f,
        "--json",
    ]);
    assert_eq!(tuned["law"], "lqr");
    assert!(tuned.get("gains").is_none(), "{tuned}");
    let variables = tuned["variables"].as_array().unwrap();
    assert_eq!(variables.len(), 10);
    let history = tuned["history"].as_array().unwrap();
    assert!(history[1]["merit"].as_f64().unwrap() < history[0]["merit"].as_f64().unwrap());
    assert!(history[0]["worst_violation"].as_f64().unwrap() > 1.0);
    let text = std::fs::read_to_string(&file).unwrap();
    let table: toml::Table = text.parse().unwrap();
    assert_eq!(table["law"].as_str(), Some("lqr"));
    // `gains FILE --json` shows the weights it holds.
    let shown = json_of(&["gains", &f, "--json"]);
    assert_eq!(shown["law"], "lqr");
    let mut moved = 0;
    for v in variables {
        let (name, start, end) = (
            v[0].as_str().unwrap(),
            v[1].as_f64().unwrap(),
            v[2].as_f64().unwrap(),
        );
        assert_eq!(table["lqr"][name].as_float(), Some(end), "{name}");
        assert_eq!(shown["lqr"][name].as_f64(), Some(end), "{name}");
        moved += usize::from((end / start - 1.0).abs() > 1e-3);
    }
    assert!(moved >= 5, "{moved} weights moved");
    assert_eq!(table["lqr"]["speed_clip_mps"].as_float(), Some(10.0));
    let sim = json_of(&[
        "simulate",
        "--scenario",
        "altitude-step",
        "--gains",
        &f,
        "--json",
    ]);
    assert_eq!(sim["law"], "lqr", "{sim}");
}

#[test]
fn help() {
    check_table(HELP);
}

/// (command printing a file, command reading it back with `{file}`, command it must equal).
const ROUND_TRIPS: &[(&str, &str, &str)] = &[
    (
        "vehicle --print-default",
        "--vehicle {file} trim --altitude 20000 --mach 4 --json",
        "trim --altitude 20000 --mach 4 --json",
    ),
    (
        "gains --print-default",
        "gains {file} --json",
        "gains --json",
    ),
    (
        "scenario --print unhealthy-launch",
        "scenario {file} --json",
        "scenario unhealthy-launch --json",
    ),
    (
        "scenario --print paper-cruise",
        "simulate --scenario {file} --plant design --dt 1 --json",
        "simulate --scenario paper-cruise --plant design --dt 1 --json",
    ),
];

#[test]
fn printed_files_read_back_as_the_embedded_ones() {
    let mut failures = Vec::new();
    for (print, read, reference) in ROUND_TRIPS {
        let dir = fixtures();
        let file = dir.path().join("printed.toml");
        let split = |s: &str| -> Vec<String> {
            s.split_whitespace()
                .map(|a| a.replace("{file}", file.to_str().unwrap()))
                .collect()
        };
        let printed = run(&split(print));
        std::fs::write(&file, &printed.stdout).unwrap();
        let (a, b) = (run(&split(read)), run(&split(reference)));
        let parse = |o: &Output| serde_json::from_slice::<Value>(&o.stdout).ok();
        if printed.status.code() != Some(0) || parse(&a).is_none() || parse(&a) != parse(&b) {
            failures.push(format!(
                "{print} | {read}: {} vs {}",
                String::from_utf8_lossy(&a.stdout),
                String::from_utf8_lossy(&b.stdout)
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_schedule_equals_the_trim_and_linearize_commands_at_its_points() {
    // The same operating point asked of `trim` and `linearize` gives the schedule's
    // equilibrium, lever, eigenvalues and zeros (one code path; compared to 1e-12).
    let sched = json_of(&[
        "schedule",
        "--points",
        "3",
        "--masses",
        "5000,3000",
        "--json",
    ]);
    let close = |a: f64, b: f64, what: &str| {
        assert!(
            (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs())),
            "{what}: schedule {a} vs command {b}"
        );
    };
    let f = |v: &Value| v.as_f64().unwrap();
    let points = sched["points"].as_array().unwrap();
    assert_eq!(points.len(), 2 * 2 * 3, "models × masses × Mach");
    for p in points.iter().filter(|p| p["feasible"].as_bool().unwrap()) {
        let args = [
            "--altitude".to_string(),
            f(&p["altitude_m"]).to_string(),
            "--mach".into(),
            f(&p["mach"]).to_string(),
            "--mass".into(),
            f(&p["mass_kg"]).to_string(),
            "--model".into(),
            p["model"].as_str().unwrap().to_string(),
            "--json".into(),
        ];
        let with = |cmd: &str| {
            let a: Vec<&str> = std::iter::once(cmd)
                .chain(args.iter().map(String::as_str))
                .collect();
            json_of(&a)
        };
        let trim = with("trim");
        let what = format!("{} kg Mach {} {}", p["mass_kg"], p["mach"], p["model"]);
        for key in ["alpha_deg", "delta_deg", "eta", "lift_to_drag"] {
            close(f(&p[key]), f(&trim[key]), &format!("{what} {key}"));
        }
        let lin = with("linearize");
        close(
            f(&p["lever_m"]),
            f(&lin["lever_m"]),
            &format!("{what} lever"),
        );
        let pairs = |v: &Value| -> Vec<(f64, f64)> {
            v.as_array()
                .unwrap()
                .iter()
                .map(|c| (f(&c["re"]), f(&c["im"])))
                .collect()
        };
        for (key, theirs) in [
            ("eigenvalues", lin["eigenvalues"].clone()),
            ("zeros_h", lin["zeros"][0]["zeros"].clone()),
            ("zeros_h_d", lin["zeros"][1]["zeros"].clone()),
        ] {
            let (a, b) = (pairs(&p[key]), pairs(&theirs));
            assert_eq!(a.len(), b.len(), "{what} {key}");
            for (x, y) in a.iter().zip(&b) {
                close(x.0, y.0, &format!("{what} {key} re"));
                close(x.1, y.1, &format!("{what} {key} im"));
            }
        }
        assert_eq!(p["modes"], lin["modes"], "{what} modes");
    }
}

#[test]
fn a_campaign_killed_mid_way_and_resumed_equals_the_uninterrupted_one() {
    // A real interruption: the process is killed (SIGKILL) while it appends to runs.csv,
    // then `--resume` finishes the campaign; runs.csv and the summary equal those of the
    // campaign run without interruption.
    let dir = fixtures();
    let d = |n: &str| dir.path().join(n).display().to_string();
    let base = |extra: &[&str]| -> Vec<String> {
        [
            "montecarlo",
            "--scenario",
            "unhealthy-launch",
            "--runs",
            "1500",
            "--seed",
            "11",
        ]
        .iter()
        .chain(extra)
        .map(|s| s.to_string())
        .collect()
    };
    let mut child = Command::new(env!("CARGO_BIN_EXE_waverider"))
        .args(base(&["--threads", "1", "--out", &d("cut"), "--json"]))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let csv = dir.path().join("cut/runs.csv");
    let lines =
        |p: &Path| std::fs::read(p).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count());
    let start = std::time::Instant::now();
    while lines(&csv) < 40 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the campaign ended before it could be interrupted"
        );
        assert!(start.elapsed().as_secs() < 120, "no runs appended");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let at_kill = lines(&csv) - 1;
    assert!(
        at_kill < 1500,
        "killed mid-way ({at_kill} of 1500 runs were done)"
    );
    let resumed = json_of(
        &base(&["--resume", &d("cut"), "--json"])
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    let whole = json_of(
        &base(&["--out", &d("whole"), "--json"])
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert_eq!(resumed["summary"], whole["summary"]);
    assert_eq!(
        std::fs::read(&csv).unwrap(),
        std::fs::read(dir.path().join("whole/runs.csv")).unwrap()
    );
}
