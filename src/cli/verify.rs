//! `waverider verify`: where the Lyapunov certificate holds, where it fails and why.

use super::error::FailedRun;
use super::simulate::{build_plant, load_gains, FlightOptions, ProgressReporter};
use super::table::{num, KeyValues, Table};
use super::{load_vehicle, to_json, Cli};
use anyhow::Context;
use clap::{Args, Subcommand};
use serde::Serialize;
use std::path::PathBuf;
use waverider_analysis::flight::{build_control_law, Integrator, JumpKind};
use waverider_analysis::output::write_json;
use waverider_analysis::scenario::Scenario;
use waverider_analysis::scenario::{builtin_case, BUILTIN_CASES};
use waverider_analysis::verify::certify::{
    check_certificate, BnbSettings, Certificate, CertifyOutcome, CertifyProblem, FaceCheck,
    FailedBox, DEFAULT_CROSS_TIME_S,
};
use waverider_analysis::verify::{
    verify_flight, write_lyapunov_terms_csv, write_samples_csv, AtmosphereModel,
    FlightVerification, IncreaseTolerance, RegionBox, RegionCenter, RegionFlow, RegionProblem,
    RegionResult, RegionSettings, VerifyFlightSettings,
};
use waverider_analysis::AnalysisError;
use waverider_analysis::OperatingPoint;

/// Verify the decrease of the Lyapunov functions W₀ (29), W₁ (35), W₂ (38).
#[derive(Debug, Args)]
pub struct VerifyArgs {
    #[command(subcommand)]
    pub command: VerifyCommand,
}

/// The checks.
#[derive(Debug, Subcommand)]
pub enum VerifyCommand {
    Flight(FlightArgs),
    Region(RegionArgs),
    Certify(CertifyArgs),
    CheckCertificate(CheckCertificateArgs),
}

/// Along a flight: W₀, W₁, W₂ and their rates at every control instant by dual numbers
/// (along the simulated plant, the controller's model and its feedback form), the rate of
/// each split into the terms of the proof, every interval where a W increases with its
/// cause, and the jumps at reference switches.
///
/// An instant is increasing when Ẇ > τ W (τ = --relative-rate, default 1e-3 /s). Causes:
/// eta-, alpha-, pitch-, delta-saturation, atmosphere (the indefinite term of (23)),
/// input-hold (the law's held inputs), attitude-lag (W₀), pitch-rate-lag (W₁), reduction
/// (model (11) against its feedback form (15)), model-error (plant against model), and
/// unexplained. Outcome: decreasing, explained-increases, or unexplained-increases (exit 1).
/// With --out DIR: lyapunov_terms.csv, verification.json and the figure
/// lyapunov_verification (PNG and SVG).
#[derive(Debug, Args)]
pub struct FlightArgs {
    #[command(flatten)]
    pub flight: FlightOptions,
    /// τ of the increase test Ẇ > τ W, 1/s.
    #[arg(
        long,
        default_value_t = 1e-3,
        value_name = "PER_S",
        allow_hyphen_values = true
    )]
    pub relative_rate: f64,
    /// One CSV row (and figure point) every S seconds [default: every step, or the period
    /// that keeps 20 000 rows on long flights]. The intervals always use every instant.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub sample: Option<f64>,
    /// Directory for lyapunov_terms.csv, verification.json and the figure (created if
    /// missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the result as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// Rows of the CSV kept by default at most.
const DEFAULT_MAX_ROWS: f64 = 20_000.0;
/// Points per side of the slice grids of `verify region`.
const SLICE_GRID: usize = 81;
/// Intervals listed in the table at most, the largest rises (all are in the JSON).
const TABLE_INTERVALS: usize = 20;

#[derive(Debug, Serialize)]
struct VerifyJson<'a> {
    #[serde(flatten)]
    result: &'a FlightVerification,
    files: Vec<String>,
}

pub fn run(cli: &Cli, a: &VerifyArgs) -> anyhow::Result<String> {
    match &a.command {
        VerifyCommand::Flight(f) => run_flight(cli, f),
        VerifyCommand::Region(r) => run_region(cli, r),
        VerifyCommand::Certify(c) => run_certify(cli, c),
        VerifyCommand::CheckCertificate(c) => run_check_certificate(cli, c),
    }
}

fn run_flight(cli: &Cli, a: &FlightArgs) -> anyhow::Result<String> {
    let params = load_vehicle(cli)?;
    let scenario = Scenario::load(&a.flight.scenario, &params)?;
    let case = scenario.case(&a.flight.case)?;
    let gains = load_gains(&a.flight.gains)?;
    let flight = a.flight.settings(Integrator::Rk4);
    flight.validate(scenario.duration_s)?;
    let tolerance = IncreaseTolerance {
        relative_rate_per_s: a.relative_rate,
        ..IncreaseTolerance::default()
    };
    tolerance.validate()?;
    let n_steps = (scenario.duration_s / a.flight.dt).round().max(1.0);
    let record_every = match a.sample {
        Some(s) => {
            if !(s.is_finite() && s >= a.flight.dt) {
                return Err(AnalysisError::InvalidInput {
                    name: "sample period (--sample), s".into(),
                    value: s,
                    reason: format!(
                        "must be finite and at least the step --dt = {} s",
                        a.flight.dt
                    ),
                }
                .into());
            }
            (s / a.flight.dt).round() as usize
        }
        None => (n_steps / DEFAULT_MAX_ROWS).ceil().max(1.0) as usize,
    };
    let settings = VerifyFlightSettings {
        flight,
        tolerance,
        record_every,
    };
    let law = build_control_law(&params, &scenario, &case, gains, flight.lever_mode)?;
    let plant = build_plant(
        &params,
        a.flight.plant,
        a.flight.truth_aero,
        scenario.start.mass_kg,
    )?;
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the output directory {}", dir.display()))?;
    }
    let mut progress = ProgressReporter::new(a.json, "verifying");
    let (result, samples) =
        verify_flight(&plant, law, &scenario, &a.flight.case, &settings, |p| {
            progress.update(p)
        })?;
    progress.finish();

    let mut files = Vec::new();
    if let Some(dir) = &a.out {
        let csv = dir.join("lyapunov_terms.csv");
        write_lyapunov_terms_csv(&samples, &csv)?;
        files.push(csv.display().to_string());
        let json = dir.join("verification.json");
        write_json(&result, &json)?;
        files.push(json.display().to_string());
        let fig =
            waverider_report::figures::verify::write_verification_figure(&result, &samples, dir)?;
        files.extend(fig.paths().map(|p| p.display().to_string()));
    }
    let text = if a.json {
        to_json(&VerifyJson {
            result: &result,
            files,
        })?
    } else {
        render(&result, &files)
    };
    if let Some(i) = result.first_unexplained() {
        let s = &i.at_peak;
        return Err(FailedRun {
            output: text,
            message: format!(
                "{} increases without a cause from {:.2} s to {:.2} s (rise {:.3e}): the decomposition does not account for the dual-number rate there — a bug in the decomposition or a term it does not know; at t = {:.2} s h = {:.1} m, V = {:.2} m/s, gamma = {:.3} deg, theta = {:.3} deg, q = {:.3} deg/s",
                i.function.name(), i.start_s, i.end_s, i.rise, s.t_s, s.altitude_m, s.speed_mps, s.gamma_deg, s.theta_deg, s.q_deg_s
            ),
        }
        .into());
    }
    if !result.completed {
        let why = result
            .events
            .last()
            .map(|e| format!("at t = {:.2} s: {}", e.t_s, e.message))
            .unwrap_or_else(|| "early".into());
        return Err(FailedRun {
            output: text,
            message: format!("the flight of {} stopped {why}", result.scenario),
        }
        .into());
    }
    Ok(text)
}

fn render(r: &FlightVerification, files: &[String]) -> String {
    let mut kv = KeyValues::default();
    kv.row("scenario", &r.scenario, "")
        .row("case", &r.case, "")
        .row("plant", &r.plant, "")
        .row("duration", num(r.duration_s), "s")
        .row("instants checked", r.instants, "")
        .row("outcome", serde_plain(&r.outcome), "")
        .row(
            "AD rate vs change of W (max rel.)",
            format!("{:.2e}", r.max_ad_fd_rel_error),
            &format!("over {} hold intervals", r.ad_fd_intervals_checked),
        )
        .row(
            "decomposition residual (max rel.)",
            format!("{:.2e}", r.max_decomposition_residual),
            "",
        )
        .row(
            "increase test",
            format!("dW/dt > {:e} W", r.tolerance.relative_rate_per_s),
            "1/s",
        )
        .row("reference-switch jumps", r.jumps.len(), "")
        .row(
            "fuel-gauge refreshes",
            r.mass_refresh_jumps,
            &format!(
                "largest W2 jump {:.2e} of W2",
                r.largest_mass_refresh_jump_w2
            ),
        );
    let mut out = kv.render("Lyapunov decrease along the flight");
    out.push('\n');
    let mut t = Table::new(&[
        "function",
        "increasing",
        "intervals",
        "largest_rise",
        "AD_vs_FD",
    ]);
    for f in &r.functions {
        t.push(vec![
            f.function.name().into(),
            format!("{:.1} %", 100.0 * f.fraction_of_time_increasing),
            f.intervals.to_string(),
            format!("{:.3e}", f.largest_rise),
            format!("{:.2e}", f.max_ad_fd_rel_error),
        ]);
    }
    out.push_str(&t.render());
    if !r.increase_intervals.is_empty() {
        // Per function and cause: how many intervals, their total rise and duration.
        let mut by_cause: std::collections::BTreeMap<(usize, String), (usize, f64, f64)> =
            std::collections::BTreeMap::new();
        for i in &r.increase_intervals {
            let e = by_cause
                .entry((i.function.index(), i.cause.name().to_string()))
                .or_default();
            e.0 += 1;
            e.1 += i.rise;
            e.2 += i.duration_s;
        }
        out.push_str("\nincrease intervals by cause (cause = largest positive term of dW/dt over the interval)\n");
        let mut t = Table::new(&["function", "cause", "intervals", "total_rise", "total_s"]);
        for ((f, cause), (n, rise, dur)) in &by_cause {
            t.push(vec![
                format!("w{f}"),
                cause.clone(),
                n.to_string(),
                format!("{rise:.3e}"),
                format!("{dur:.2}"),
            ]);
        }
        out.push_str(&t.render());
        let mut largest: Vec<&_> = r.increase_intervals.iter().collect();
        largest.sort_by(|a, b| b.rise.total_cmp(&a.rise));
        largest.truncate(TABLE_INTERVALS);
        largest.sort_by(|a, b| {
            (a.function.index(), a.start_s)
                .partial_cmp(&(b.function.index(), b.start_s))
                .expect("finite")
        });
        out.push_str(&format!(
            "\nthe {} largest increase intervals (rise = integral of dW/dt; all {} in --json)\n",
            largest.len(),
            r.increase_intervals.len()
        ));
        let mut t = Table::new(&[
            "function", "start_s", "end_s", "rise", "W_start", "cause", "share",
        ]);
        for i in largest {
            let positive: f64 = i.contributions.values().filter(|v| **v > 0.0).sum();
            let best = i.contributions.get(i.cause.name()).copied().unwrap_or(0.0);
            t.push(vec![
                i.function.name().into(),
                format!("{:.2}", i.start_s),
                format!("{:.2}", i.end_s),
                format!("{:.3e}", i.rise),
                format!("{:.3e}", i.w_start),
                i.cause.name().into(),
                format!("{:.0} %", 100.0 * best / positive.max(f64::MIN_POSITIVE)),
            ]);
        }
        out.push_str(&t.render());
    }
    let switches: Vec<_> = r
        .jumps
        .iter()
        .filter(|j| j.kind == JumpKind::ReferenceSwitch)
        .collect();
    if !switches.is_empty() {
        out.push_str("\njumps at reference switches (new law minus old law at the same state)\n");
        let mut t = Table::new(&["t_s", "jump_w0", "jump_w1", "jump_w2", "w2_after"]);
        for j in switches {
            t.push(vec![
                format!("{:.2}", j.t_s),
                format!("{:.3e}", j.jump[0]),
                format!("{:.3e}", j.jump[1]),
                format!("{:.3e}", j.jump[2]),
                format!("{:.3e}", j.after[2]),
            ]);
        }
        out.push_str(&t.render());
    }
    for f in files {
        out.push_str(&format!("wrote {f}\n"));
    }
    out
}

/// The reference, the controller's model and the box shared by `verify region` and
/// `verify certify`.
#[derive(Debug, Args)]
pub struct RegionProblemArgs {
    /// Reference altitude h₀, m.
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub altitude: f64,
    /// Reference Mach number.
    #[arg(long, value_name = "X", allow_hyphen_values = true)]
    pub mach: f64,
    /// Mass, kg [default: the vehicle file's initial mass].
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    pub mass: Option<f64>,
    /// Model-error case of the controller's model: nominal, paper-low-torque,
    /// paper-high-torque.
    #[arg(long, default_value = "nominal")]
    pub case: String,
    /// Gains file (TOML).
    #[arg(long, value_name = "FILE")]
    pub gains: Option<PathBuf>,
    /// The flow Ẇ₂ is taken along.
    #[arg(long, value_enum, default_value_t = FlowArg::Full)]
    pub flow: FlowArg,
    /// The atmosphere of the model, the law and the flow.
    #[arg(long, value_enum, default_value_t = AtmosphereArg::Exponential)]
    pub atmosphere: AtmosphereArg,
    /// Half-width of h − h₀, m.
    #[arg(
        long,
        default_value_t = 2000.0,
        value_name = "DH",
        allow_hyphen_values = true
    )]
    pub box_altitude_m: f64,
    /// Half-width of V − V₀, m/s.
    #[arg(
        long,
        default_value_t = 150.0,
        value_name = "DV",
        allow_hyphen_values = true
    )]
    pub box_speed_mps: f64,
    /// Half-width of γ_D, deg.
    #[arg(
        long,
        default_value_t = 2.0,
        value_name = "DG",
        allow_hyphen_values = true
    )]
    pub box_gamma_deg: f64,
    /// Half-width of θ − θ_c, deg (0: θ = θ_c).
    #[arg(
        long,
        default_value_t = 2.0,
        value_name = "DT",
        allow_hyphen_values = true
    )]
    pub box_theta_deg: f64,
    /// Half-width of q − q_c, deg/s (0: q = q_c).
    #[arg(
        long,
        default_value_t = 5.0,
        value_name = "DQ",
        allow_hyphen_values = true
    )]
    pub box_q_deg_s: f64,
    /// Centre of the box: h − h₀, m.
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "M",
        allow_hyphen_values = true
    )]
    pub center_altitude_m: f64,
    /// Centre of the box: V − V₀, m/s.
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "MPS",
        allow_hyphen_values = true
    )]
    pub center_speed_mps: f64,
    /// Centre of the box: γ_D, deg.
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "DEG",
        allow_hyphen_values = true
    )]
    pub center_gamma_deg: f64,
    /// Centre of the box: θ − θ_c, deg.
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "DEG",
        allow_hyphen_values = true
    )]
    pub center_theta_deg: f64,
    /// Centre of the box: q − q_c, deg/s.
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "DEG_S",
        allow_hyphen_values = true
    )]
    pub center_q_deg_s: f64,
    /// Worker threads [default: all cores]. The result does not depend on it.
    #[arg(long, value_name = "T")]
    pub threads: Option<usize>,
}

impl RegionProblemArgs {
    /// `verify region`'s settings for this box and model (samples and refinement at their
    /// defaults).
    fn settings(&self) -> RegionSettings {
        RegionSettings {
            half_widths: RegionBox {
                altitude_m: self.box_altitude_m,
                speed_mps: self.box_speed_mps,
                gamma_deg: self.box_gamma_deg,
                theta_deg: self.box_theta_deg,
                q_deg_s: self.box_q_deg_s,
            },
            center: RegionCenter {
                altitude_m: self.center_altitude_m,
                speed_mps: self.center_speed_mps,
                gamma_deg: self.center_gamma_deg,
                theta_deg: self.center_theta_deg,
                q_deg_s: self.center_q_deg_s,
            },
            flow: match self.flow {
                FlowArg::Full => RegionFlow::Full,
                FlowArg::FeedbackForm => RegionFlow::FeedbackForm,
            },
            atmosphere: match self.atmosphere {
                AtmosphereArg::Exponential => AtmosphereModel::Exponential,
                AtmosphereArg::Homogeneous => AtmosphereModel::Homogeneous,
            },
            threads: self.threads,
            ..RegionSettings::default()
        }
    }

    /// The model-error case, or the error naming the known ones.
    /// The library's problem: operating point, case, gains and box settings.
    fn problem(
        &self,
        params: &waverider_model::VehicleParams,
        settings: RegionSettings,
    ) -> anyhow::Result<RegionProblem> {
        let point = OperatingPoint::new(params, self.altitude, self.mach, self.mass);
        Ok(RegionProblem::new(point, load_gains(&self.gains)?)
            .with_case(self.case.clone(), self.case()?)
            .with_settings(settings))
    }

    fn case(&self) -> Result<waverider_model::ModelScaling, AnalysisError> {
        builtin_case(&self.case).ok_or_else(|| AnalysisError::UnknownCase {
            name: self.case.clone(),
            known: BUILTIN_CASES.iter().map(|s| s.to_string()).collect(),
        })
    }
}

/// Over a box of states around a reference: Ẇ₂ at quasi-random samples (scrambled Sobol,
/// seeded) on the controller's design model, the worst samples refined by a local search,
/// the largest sublevel set {W₂ < c} in the box on which no increase was found.
///
/// A sample is a point of the box of offsets (h − h₀, V − V₀, γ_D, θ − θ_c, q − q_c) in the
/// proof's D coordinates; θ_c is taken at the sampled (h, V, γ_D), q_c at the resulting θ; a
/// zero half-width pins that offset. The inputs are the law's fixed point u = control(x, u).
/// The flow is the model's full dynamics (11) (--flow full) or the feedback form (15) the
/// proof assumes (--flow feedback-form). Outcome: violated (exit 0; the worst state and its
/// cause are reported) or no-violation-found — sampling evidence, not a proof. With --out
/// DIR: samples.csv, region.json and the slice figures region_slices_altitude_speed and
/// region_slices_altitude_gamma (PNG and SVG).
#[derive(Debug, Args)]
pub struct RegionArgs {
    #[command(flatten)]
    pub problem: RegionProblemArgs,
    /// Number of samples.
    #[arg(
        long,
        default_value_t = 4096,
        value_name = "N",
        allow_hyphen_values = true
    )]
    pub samples: i64,
    /// Seed of the scrambled Sobol sequence.
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub seed: u32,
    /// Samples refined by local maximisation of Ẇ₂/W₂.
    #[arg(long, default_value_t = 8, value_name = "K")]
    pub refine: usize,
    /// Directory for samples.csv, region.json and the figures (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the result as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The flow of the region check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FlowArg {
    /// The design model's full dynamics (11).
    Full,
    /// The feedback form (15) the proof assumes.
    FeedbackForm,
}

/// The atmosphere of the region check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AtmosphereArg {
    /// ρ(h) = exp(a − b h).
    Exponential,
    /// ρ(h) ≡ ρ(h₀), the paper's (19).
    Homogeneous,
}

#[derive(Debug, Serialize)]
struct RegionJson<'a> {
    #[serde(flatten)]
    result: &'a RegionResult,
    files: Vec<String>,
}

fn run_region(cli: &Cli, a: &RegionArgs) -> anyhow::Result<String> {
    let params = load_vehicle(cli)?;
    let pr = &a.problem;
    if a.samples <= 0 {
        return Err(AnalysisError::InvalidInput {
            name: "samples".into(),
            value: a.samples as f64,
            reason: "must be at least 1".into(),
        }
        .into());
    }
    let settings = RegionSettings {
        samples: a.samples as usize,
        seed: a.seed,
        refine: a.refine,
        ..pr.settings()
    };
    settings.validate()?;
    let problem = pr.problem(&params, settings)?;
    // Everything is checked before the output directory is made: bad input writes nothing.
    let (result, points) = problem.check(&params)?;
    let mut files = Vec::new();
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the output directory {}", dir.display()))?;
        let csv = dir.join("samples.csv");
        write_samples_csv(&points, &csv)?;
        files.push(csv.display().to_string());
        let json = dir.join("region.json");
        write_json(&result, &json)?;
        files.push(json.display().to_string());
        let slices = problem.slices(&params, SLICE_GRID)?;
        let figs = waverider_report::figures::verify::write_region_figures(&result, &slices, dir)?;
        files.extend(
            waverider_report::figures::paths(&figs)
                .iter()
                .map(|p| p.display().to_string()),
        );
    }
    Ok(if a.json {
        to_json(&RegionJson {
            result: &result,
            files,
        })?
    } else {
        render_region(&result, &files)
    })
}

fn render_region(r: &RegionResult, files: &[String]) -> String {
    let mut kv = KeyValues::default();
    let w = &r.worst;
    let reference = &r.reference;
    kv.row(
        "reference",
        format!(
            "{} m, Mach {}, {} kg (theta0 {:.3} deg)",
            num(reference.altitude_m),
            num(reference.mach),
            num(reference.mass_kg),
            reference.theta0_deg
        ),
        "",
    )
    .row("case", &r.case, "")
    .row("flow", serde_plain(&r.flow), "")
    .row("atmosphere", serde_plain(&r.atmosphere), "")
    .row(
        "box half-widths",
        format!(
            "{} m, {} m/s, {} deg, {} deg, {} deg/s",
            num(r.half_widths.altitude_m),
            num(r.half_widths.speed_mps),
            num(r.half_widths.gamma_deg),
            num(r.half_widths.theta_deg),
            num(r.half_widths.q_deg_s)
        ),
        "(h, V, gamma_D, theta - theta_c, q - q_c)",
    )
    .row("samples", r.samples, &format!("seed {}", r.seed))
    .row(
        "violations",
        format!("{} ({:.3} %)", r.violations, 100.0 * r.violation_fraction),
        "dW2/dt > 0 beyond round-off",
    )
    .row("refined", r.refined, "")
    .row(
        "outcome",
        serde_plain(&r.outcome),
        &format!("evidence: {}", r.evidence),
    )
    .row(
        "worst state",
        format!(
            "h {} m, V {} m/s, gamma_D {:.4} deg, theta {:.3} deg, q {:.3} deg/s",
            num(w.altitude_m),
            num(w.speed_mps),
            w.gamma_d_deg,
            w.theta_deg,
            w.q_deg_s
        ),
        "",
    )
    .row(
        "  W2, dW2/dt",
        format!("{:.4e}, {:.4e}", w.w2, w.w2_dot),
        &match w.cause {
            Some(c) => format!("increasing; cause: {}", c.name()),
            None => "decreasing (the weakest decrease relative to W2)".into(),
        },
    )
    .row(
        "level set c",
        match r.level_set_c {
            Some(c) => format!("{c:.4e}"),
            None => "none (the box does not contain the reference)".into(),
        },
        &format!(
            "bounded by the {}; {:.2} % of the samples inside",
            r.level_set_bound,
            100.0 * r.level_set_fraction
        ),
    )
    .row("inputs not converged", r.inputs_unconverged, "samples");
    let mut out = kv.render("Lyapunov decrease over a region (sampling evidence, not a proof)");
    for f in files {
        out.push_str(&format!("wrote {f}\n"));
    }
    out
}

/// A unit enum's serde name (`feedback-form`, …).
fn serde_plain<T: Serialize>(v: &T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|j| j.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// A proof over the box of `verify region`: interval branch and bound of Ẇ₂ < 0 on the
/// shell {c₁ ≤ W₂ ≤ c₂}, along the design model's full flow (11) with the inputs at the
/// law's fixed point (enclosed over each box).
///
/// The paper's Ẇ₂ is only semidefinite (zero on γ_D = 0, X = 0, θ = θ_c, q = q_c at every
/// altitude: its convergence argument is LaSalle's), so its shells around the reference
/// cannot be proven; --cross-time-s τ > 0 certifies the strict function
/// W₂ + τ·k_h (h − h₀) V₀ sin γ_D instead (a few seconds works at the default point). W₂
/// jumps where the AoA saturation (or ψ's altitude saturation) switches, because q_c carries
/// θ̇_c: boxes there are never proven, so c₂ must lie below the first AoA saturation.
///
/// Every box is evaluated in outward-rounded interval arithmetic on the same generic model
/// and law code (mean-value form with the gradient from interval dual numbers); boxes
/// entirely outside the shell are discarded, boxes with Ẇ₂ < 0 on all of them are proven,
/// the others are bisected along the direction that adds most width to the enclosure that
/// failed (W₂'s or Ẇ₂'s), in parallel, up to
/// --max-depth and --max-boxes. The inner set W₂ < c₁ is excluded because Ẇ₂ → 0 at the
/// equilibrium. Defaults: c₂ is `verify region`'s largest sampled safe level (level_set_c)
/// on the box, c₁ = c₂/10. When the shell is certified and the box contains the reference,
/// W₂ > c₂ is also proven on every face of the box, so {W₂ ≤ c₂} is invariant.
///
/// Outcome: certified (exit 0), not-certified (boxes at the depth limit failed; each listed
/// with the sign of Ẇ₂ at its centre: a true violation or overestimation; exit 1), or
/// budget-exhausted (exit 1). With --out DIR: certificate.json, every leaf with its
/// enclosure, which `waverider verify check-certificate` re-checks.
#[derive(Debug, Args)]
pub struct CertifyArgs {
    #[command(flatten)]
    pub problem: RegionProblemArgs,
    /// Inner level c₁ of the shell [default: c₂/10].
    #[arg(long, value_name = "C", allow_hyphen_values = true)]
    pub c1: Option<f64>,
    /// Outer level c₂ of the shell [default: verify region's level_set_c on the box, at most
    /// 0.75 × the lowest W found (along 65,536 rays from the reference) where θ_c switches: the
    /// AoA limit or ψ's altitude saturation, where W jumps and no shell can be proven].
    #[arg(long, value_name = "C", allow_hyphen_values = true)]
    pub c2: Option<f64>,
    /// τ of the certified function W₂ + τ·k_h (h − h₀) V₀ sin γ_D, s. The default (3 s) is
    /// the strict function; 0 asks for the paper's W₂, whose decrease is only semidefinite
    /// (zero on γ_D = 0, X = 0, θ = θ_c, q = q_c at every altitude), so that no shell of it
    /// can be proven along the full flow.
    #[arg(
        long,
        default_value_t = DEFAULT_CROSS_TIME_S,
        value_name = "S",
        allow_hyphen_values = true
    )]
    pub cross_time_s: f64,
    /// Boxes evaluated at most.
    #[arg(
        long,
        default_value_t = 1_000_000,
        value_name = "N",
        allow_hyphen_values = true
    )]
    pub max_boxes: i64,
    /// Bisections of one box at most.
    #[arg(long, default_value_t = 60, value_name = "D")]
    pub max_depth: usize,
    /// Wall time at most, s (checked between generations of boxes) [default: no limit].
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub max_seconds: Option<f64>,
    /// Directory for certificate.json (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the result (without the leaves) as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Re-checks a certificate.json independently: rebuilds the law and the box from the file,
/// checks that its leaves are exactly the leaves of a bisection tree of the box (they tile
/// it), and re-evaluates every leaf's claim (outside the shell, or Ẇ₂ < 0). Exit 0 for a
/// valid certificate, 1 for one that does not hold (the first problem named), 2 for a file
/// that cannot be read.
#[derive(Debug, Args)]
pub struct CheckCertificateArgs {
    /// The certificate (certificate.json of `verify certify --out`).
    pub file: PathBuf,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Serialize)]
struct CertifyJson<'a> {
    outcome: CertifyOutcome,
    /// τ of the certified function W₂ + τ k_h (h − h₀) V₀ sin γ_D, s (0: W₂).
    cross_time_s: f64,
    c1: f64,
    c2: f64,
    /// The lowest W found where θ_c first switches (AoA limit or ψ's altitude saturation)
    /// along rays from the reference: W jumps there, so a certified shell lies below it.
    first_switch_w: Option<f64>,
    boxes: usize,
    depth: usize,
    leaves_outside: usize,
    leaves_proven: usize,
    leaves_failed: usize,
    leaves_open: usize,
    proven_volume_fraction: f64,
    undecided_boxes: usize,
    faces: &'a Option<FaceCheck>,
    failed: &'a [FailedBox],
    seconds: f64,
    boxes_per_second: f64,
    files: Vec<String>,
}

fn run_certify(cli: &Cli, a: &CertifyArgs) -> anyhow::Result<String> {
    let params = load_vehicle(cli)?;
    let pr = &a.problem;
    let region = pr.settings();
    region.validate()?;
    if a.max_boxes <= 0 {
        return Err(AnalysisError::InvalidInput {
            name: "max-boxes".into(),
            value: a.max_boxes as f64,
            reason: "must be at least 1".into(),
        }
        .into());
    }
    let problem = CertifyProblem::new(&params, &pr.problem(&params, region)?, a.cross_time_s)?;
    if a.cross_time_s == 0.0 && !a.json {
        eprintln!(
            "note: --cross-time-s 0 asks for the paper's W2, whose rate vanishes on a curve that \
             crosses every shell: no shell of it can be proven along the full flow, so expect the \
             box budget to run out (the default, --cross-time-s {DEFAULT_CROSS_TIME_S}, is the strict function)"
        );
    }
    // The shell: the default c₂ stays below where θ_c first switches (W jumps there).
    let shell = problem.shell(a.c1, a.c2)?;
    let bnb = BnbSettings {
        c1: shell.c1,
        c2: shell.c2,
        max_boxes: a.max_boxes as usize,
        max_depth: a.max_depth,
        max_seconds: a.max_seconds,
    };
    bnb.validate()?;
    let t0 = std::time::Instant::now();
    let cert = problem.certify(&bnb)?;
    let seconds = t0.elapsed().as_secs_f64();
    let mut files = Vec::new();
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the output directory {}", dir.display()))?;
        let path = dir.join("certificate.json");
        waverider_analysis::output::write_json_compact(&cert, &path)?;
        files.push(path.display().to_string());
        use waverider_report::figures::verify::{write_certificate_figures, CertificateZoom};
        // The slices through the centre, zoomed to where the shell's leaves are.
        let zoom = CertificateZoom::of(&cert);
        let mut slices = problem
            .spec()
            .clone()
            .with_settings(zoom.region(&region))
            .slices(&params, SLICE_GRID)?;
        // Level sets of the certified function (W₂ + τ C), not of W₂ alone.
        problem.certified_function_slices(&mut slices);
        let figs = write_certificate_figures(&cert, &slices, &zoom, dir)?;
        files.extend(
            waverider_report::figures::paths(&figs)
                .iter()
                .map(|p| p.display().to_string()),
        );
    }
    let r = &cert.result;
    let j = CertifyJson {
        outcome: r.outcome,
        cross_time_s: a.cross_time_s,
        c1: bnb.c1,
        c2: bnb.c2,
        first_switch_w: shell.first_switch_w,
        boxes: r.boxes,
        depth: r.depth,
        leaves_outside: r.counts[0],
        leaves_proven: r.counts[1],
        leaves_failed: r.counts[2],
        leaves_open: r.counts[3],
        proven_volume_fraction: r.proven_volume_fraction,
        undecided_boxes: r.undecided_boxes,
        faces: &cert.faces,
        failed: &r.failed,
        seconds,
        boxes_per_second: r.boxes as f64 / seconds.max(1e-9),
        files,
    };
    let text = if a.json {
        to_json(&j)?
    } else {
        render_certify(&j)
    };
    match r.outcome {
        CertifyOutcome::Certified => Ok(text),
        other => Err(FailedRun {
            output: text,
            message: format!(
                "no certificate on c1 = {:.4} <= W2 <= c2 = {:.4}: {} ({} boxes, {:.1} % of the shell's volume proven)",
                bnb.c1,
                bnb.c2,
                match other {
                    CertifyOutcome::NotCertified => "boxes at the depth limit could not be proven",
                    _ => "the box or time budget ran out",
                },
                r.boxes,
                100.0 * r.proven_volume_fraction
            ),
        }
        .into()),
    }
}

fn render_certify(j: &CertifyJson) -> String {
    let mut kv = KeyValues::default();
    kv.row(
        "outcome",
        serde_json::to_value(j.outcome)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default(),
        "",
    )
    .row(
        "function W",
        if j.cross_time_s == 0.0 {
            "W2 (the paper's)".to_string()
        } else {
            format!("W2 + {} s * k_h (h - h0) V0 sin(gamma_D)", j.cross_time_s)
        },
        "",
    )
    .row("shell", format!("{:.5} <= W <= {:.5}", j.c1, j.c2), "")
    .row(
        "first switch of theta_c (sampled)",
        match j.first_switch_w {
            Some(w) => format!("W = {w:.5} (W jumps there; the shell must lie below)"),
            None => "none found in the box".to_string(),
        },
        "",
    )
    .row("boxes evaluated", j.boxes, "")
    .row("deepest bisection", j.depth, "")
    .row(
        "leaves outside / proven / failed / open",
        format!(
            "{} / {} / {} / {}",
            j.leaves_outside, j.leaves_proven, j.leaves_failed, j.leaves_open
        ),
        "",
    )
    .row(
        "proven volume fraction",
        format!("{:.2} %", 100.0 * j.proven_volume_fraction),
        "",
    )
    .row("boxes with an undecided branch", j.undecided_boxes, "")
    .row(
        "time",
        format!("{:.2} s ({:.0} boxes/s)", j.seconds, j.boxes_per_second),
        "",
    );
    if let Some(f) = j.faces {
        kv.row(
            "W > c2 on every face",
            if f.proven { "proven" } else { "not proven" },
            "",
        );
    }
    let mut out = kv.render("interval certificate of Lyapunov decrease");
    if !j.failed.is_empty() {
        out.push_str("\nfailed boxes (largest Wdot at the centre first)\n");
        let mut t = Table::new(&["W_centre", "Wdot_centre", "reading", "Wdot_hi"]);
        for f in j.failed.iter().take(TABLE_INTERVALS) {
            t.push(vec![
                format!("{:.4e}", f.center_w2),
                format!("{:.4e}", f.center_w2_dot),
                if f.center_w2_dot > 0.0 {
                    "violation".into()
                } else if f.enclosure.w2_may_jump {
                    "W2 may jump (AoA or altitude switch)".into()
                } else {
                    "overestimation".into()
                },
                format!("{:.3e}", f.enclosure.w2_dot[1]),
            ]);
        }
        out.push_str(&t.render());
    }
    for f in &j.files {
        out.push_str(&format!("wrote {f}\n"));
    }
    out
}

fn run_check_certificate(cli: &Cli, a: &CheckCertificateArgs) -> anyhow::Result<String> {
    let params = load_vehicle(cli)?;
    let text = std::fs::read_to_string(&a.file).map_err(|e| AnalysisError::InvalidInput {
        name: format!("certificate {}", a.file.display()),
        value: f64::NAN,
        reason: format!("cannot be read: {e}"),
    })?;
    let cert: Certificate =
        serde_json::from_str(&text).map_err(|e| AnalysisError::InvalidInput {
            name: format!("certificate {}", a.file.display()),
            value: f64::NAN,
            reason: format!("is not a certificate: {e}"),
        })?;
    let check = check_certificate(&params, &cert)?;
    #[derive(Serialize)]
    struct CheckJson<'a> {
        valid: bool,
        outcome: CertifyOutcome,
        leaves: usize,
        problem: &'a Option<String>,
    }
    let valid = check.problem.is_none() && cert.result.outcome == CertifyOutcome::Certified;
    let out = if a.json {
        to_json(&CheckJson {
            valid,
            outcome: cert.result.outcome,
            leaves: check.leaves,
            problem: &check.problem,
        })?
    } else {
        format!(
            "{}: {} leaves re-checked; {}\n",
            a.file.display(),
            check.leaves,
            match &check.problem {
                Some(p) => format!("INVALID: {p}"),
                None if valid => "valid certificate".to_string(),
                None => "the leaves hold, but the run certified nothing".to_string(),
            }
        )
    };
    if valid {
        Ok(out)
    } else {
        Err(FailedRun {
            output: out,
            message: match check.problem {
                Some(p) => format!("the certificate does not hold: {p}"),
                None => "the certificate's outcome is not certified".into(),
            },
        }
        .into())
    }
}
