//! `waverider verify region` and the problem options it shares with `verify certify`.

use crate::cli::law::{load_law, FlownLaw, LawArg};
use crate::cli::table::{num, KeyValues};
use crate::cli::{load_vehicle, to_json, Cli};
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;
use waverider_analysis::verify::{
    AtmosphereModel, EstimateBox, RegionBox, RegionCenter, RegionFlow, RegionProblem, RegionResult,
    RegionSettings,
};
use waverider_analysis::AnalysisError;
use waverider_analysis::OperatingPoint;

use super::*;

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
    /// Gains file (TOML; its `law` key picks the law unless --law is given).
    #[arg(long, value_name = "FILE")]
    pub gains: Option<PathBuf>,
    /// The law checked: the paper's (W₂) or the integral law (W_I of docs/integral-law.md
    /// (I4) over the box extended by the estimates b̂, d̂, r̂) [default: the gains file's
    /// `law`, else paper].
    #[arg(long, value_enum)]
    pub law: Option<LawArg>,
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
    /// The integral law: half-width of the estimate b̂ (lift error as an attitude offset),
    /// deg (0 pins it at zero; below integral.attitude_bound_deg).
    #[arg(
        long,
        default_value_t = 4.0,
        value_name = "DEG",
        allow_hyphen_values = true
    )]
    pub box_b_hat_deg: f64,
    /// The integral law: half-width of the estimate d̂ (specific-force error), m/s².
    #[arg(
        long,
        default_value_t = 4.0,
        value_name = "MPS2",
        allow_hyphen_values = true
    )]
    pub box_d_hat_mps2: f64,
    /// The integral law: half-width of the estimate r̂ (pitch-acceleration error), deg/s².
    #[arg(
        long,
        default_value_t = 120.0,
        value_name = "DEG_S2",
        allow_hyphen_values = true
    )]
    pub box_r_hat_deg_s2: f64,
    /// Worker threads [default: all cores]. The result does not depend on it.
    #[arg(long, value_name = "T")]
    pub threads: Option<usize>,
}

/// Refuses the paper's box options with a law that brings its own box (`--law lqr`): the
/// first such option given away from its default is named (exit 2), so that it is never
/// silently ignored.
pub(super) fn refuse_paper_box_options(pr: &RegionProblemArgs, law: &str) -> anyhow::Result<()> {
    let given = pr.settings();
    let d = RegionSettings::default();
    let first = if given.half_widths != d.half_widths {
        Some("--box-altitude-m/--box-speed-mps/--box-gamma-deg/--box-theta-deg/--box-q-deg-s")
    } else if given.center != d.center {
        Some("--center-*")
    } else if given.flow != d.flow {
        Some("--flow")
    } else if given.atmosphere != d.atmosphere {
        Some("--atmosphere")
    } else if given.estimates != d.estimates {
        Some("--box-b-hat-deg/--box-d-hat-mps2/--box-r-hat-deg-s2")
    } else {
        None
    };
    match first {
        None => Ok(()),
        Some(option) => Err(AnalysisError::Refused {
            what: format!("{option} with --law {law}"),
            reason: format!(
                "the paper's box options do not apply: law {law:?} brings its own box, the \
                 bounding box of a level set of its own W, along its closed loop on its own \
                 model (docs/own-law.md)"
            ),
        }
        .into()),
    }
}

impl RegionProblemArgs {
    /// `verify region`'s settings for this box and model (samples and refinement at their
    /// defaults).
    pub(super) fn settings(&self) -> RegionSettings {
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
            estimates: EstimateBox {
                attitude_deg: self.box_b_hat_deg,
                specific_force_mps2: self.box_d_hat_mps2,
                pitch_acceleration_deg_s2: self.box_r_hat_deg_s2,
            },
            ..RegionSettings::default()
        }
    }

    /// The library's problem: operating point, case, gains and box settings.
    pub(super) fn problem(
        &self,
        params: &waverider_model::VehicleParams,
        settings: RegionSettings,
        workflow: &'static str,
    ) -> anyhow::Result<RegionProblem> {
        let point = OperatingPoint::new(params, self.altitude, self.mach, self.mass);
        let law = load_law(
            &self.gains,
            self.law.map(Into::into),
            waverider_design::LeverMode::Reference,
        )?
        .builtin(
            workflow,
            "a control map and a Lyapunov function on the interval scalars",
        )?;
        Ok(RegionProblem::for_law(point, &law)
            .with_builtin_case(&self.case)?
            .with_settings(settings))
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
/// proof assumes (--flow feedback-form). With --law integral the box is extended by the
/// estimates b̂, d̂, r̂ (--box-b-hat-deg, --box-d-hat-mps2, --box-r-hat-deg-s2) and the function
/// checked is W_I = W₂ + Σ c_i/2 β̂_i² with its rate along the flow and the estimates' updates
/// (docs/integral-law.md §9b). With --law lqr the function is the LQR's W = e'Pe along its
/// closed loop on its model, sampled in its modal coordinates over the box of {W ≤ 4 × the
/// largest level where the law is linear} (the paper's box options do not apply; see
/// docs/own-law.md). Outcome: violated (exit 0; the worst state and its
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

pub(super) fn run_region(cli: &Cli, a: &RegionArgs) -> anyhow::Result<String> {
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
    if let FlownLaw::Lqr(design) = load_law(
        &pr.gains,
        pr.law.map(Into::into),
        waverider_design::LeverMode::Reference,
    )? {
        return run_region_lqr(&params, a, design.weights);
    }
    let problem = pr.problem(&params, settings, "verify region")?;
    // Everything is checked before the output directory is made: bad input writes nothing.
    let (result, points) = problem.check(&params)?;
    let mut files = Vec::new();
    if let Some(dir) = &a.out {
        waverider_report::outputs::create_out_dir(dir)?;
        let mut written = Vec::new();
        waverider_report::outputs::region_files(
            &params,
            &problem,
            &result,
            &points,
            dir,
            &mut written,
        )?;
        files.extend(crate::cli::file_names(&written));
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
    .row(
        "law",
        if r.law.is_empty() { "paper" } else { &r.law },
        if r.estimate_half_widths.is_some() {
            "checked: W_I = W2 + sum c_i/2 beta_hat_i^2 (docs/integral-law.md (I4))"
        } else {
            "checked: W2"
        },
    )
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
    );
    if let Some(e) = &r.estimate_half_widths {
        kv.row(
            "estimate half-widths",
            format!(
                "{} deg, {} m/s2, {} deg/s2",
                num(e.attitude_deg),
                num(e.specific_force_mps2),
                num(e.pitch_acceleration_deg_s2)
            ),
            "(b_hat, d_hat, r_hat)",
        );
    }
    let checked = if r.estimate_half_widths.is_some() {
        "dW_I/dt"
    } else {
        "dW2/dt"
    };
    kv.row("samples", r.samples, &format!("seed {}", r.seed))
        .row(
            "violations",
            format!("{} ({:.3} %)", r.violations, 100.0 * r.violation_fraction),
            &format!("{checked} > 0 beyond round-off"),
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
        );
    if let Some(e) = &w.extended {
        kv.row(
            "  estimates",
            format!(
                "b_hat {:.4} deg, d_hat {:.4} m/s2, r_hat {:.3} deg/s2",
                e.b_hat_deg, e.d_hat_mps2, e.r_hat_deg_s2
            ),
            "",
        )
        .row(
            "  W_I, dW_I/dt",
            format!("{:.4e}, {:.4e}", e.w_i, e.w_i_dot),
            "",
        );
    }
    kv.row(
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

#[derive(Debug, Serialize)]
struct LqrRegionJson<'a> {
    law: &'static str,
    function: &'static str,
    evidence: &'static str,
    outcome: &'static str,
    #[serde(flatten)]
    region: &'a waverider_lqr::certificate::LqrRegion,
    files: Vec<String>,
}

/// `verify region --law lqr`: W = e'Pe and its rate along the LQR's closed loop on its
/// model, sampled over the box of {W ≤ 4 × the largest level where the law is linear}
/// (modal coordinates, `waverider_lqr::certificate`).
fn run_region_lqr(
    params: &waverider_model::VehicleParams,
    a: &RegionArgs,
    weights: waverider_lqr::LqrWeights,
) -> anyhow::Result<String> {
    refuse_paper_box_options(&a.problem, waverider_lqr::NAME)?;
    let problem = super::certify::lqr_problem(params, &a.problem, weights)?;
    let settings = waverider_analysis::verify::certify::shell::LawRegionSettings {
        samples: a.samples as usize,
        seed: a.seed,
        threads: a.problem.threads,
    };
    let region = problem.sample_region(params, &settings)?;
    let mut doc = LqrRegionJson {
        law: waverider_lqr::NAME,
        function: "W = e'Pe",
        evidence: "sampling",
        outcome: outcome_of(&region),
        region: &region,
        files: Vec::new(),
    };
    // region.json holds the document without its own file list, as the other commands'.
    if let Some(dir) = &a.out {
        waverider_report::outputs::create_out_dir(dir)?;
        let path = dir.join("region.json");
        waverider_analysis::output::write_json(&doc, &path)?;
        doc.files = crate::cli::file_names(std::slice::from_ref(&path)).collect();
    }
    if a.json {
        return to_json(&doc);
    }
    let r = &region.result;
    let mut kv = KeyValues::default();
    kv.row("outcome", doc.outcome, "")
        .row("law", doc.law, "")
        .row("function W", "e'Pe (the Riccati solution, s)", "")
        .row("samples", r.settings.samples, "")
        .row("violations (Wdot >= 0)", r.violations, "")
        .row(
            "violation fraction",
            format!("{:.2} %", 100.0 * r.violation_fraction),
            "",
        );
    if let Some(l) = &r.level_limit {
        kv.row(
            "largest level where the law is linear",
            format!("W = {:.5}, bounded by {}", l.level, l.limited_by),
            "",
        );
    }
    kv.row(
        "level set c (no violation found below)",
        num(r.level_set_c),
        "",
    );
    if let Some(v) = &r.lowest_violation {
        kv.row(
            "lowest violation",
            format!("W = {:.5}, Wdot = {:.4e}", v.w, v.w_dot),
            "",
        );
    }
    for e in &region.level_set_extent {
        let (value, unit) = super::certify::regulated_state_shown(&e.name, e.largest_offset);
        kv.row(&format!("largest {} in W < c", e.name), value, unit);
    }
    let mut out = kv.render("region check of the LQR (sampling evidence, not a proof)");
    for f in &doc.files {
        out.push_str(&format!("wrote {f}\n"));
    }
    Ok(out)
}

fn outcome_of(region: &waverider_lqr::certificate::LqrRegion) -> &'static str {
    if region.result.violations > 0 {
        "violated"
    } else {
        "no-violation-found"
    }
}
