//! `waverider verify certify` and `waverider verify check-certificate`.

use crate::cli::error::FailedRun;
use crate::cli::law::{load_law, FlownLaw};
use crate::cli::table::{KeyValues, Table};
use crate::cli::{load_vehicle, to_json, Cli};
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;
use waverider_analysis::verify::certify::shell::ShellSettings;
use waverider_analysis::verify::certify::{
    parse_certificate, read_certificate_text, CertificateVerdict, CertifyProblem, CertifySummary,
    DEFAULT_CROSS_TIME_S,
};
use waverider_analysis::AnalysisError;
use waverider_lqr::certificate::{LqrCertificate, LqrCertifyProblem};

use super::*;

/// A proof over the box of `verify region`: interval branch and bound of Ẇ₂ < 0 on the
/// shell {c₁ ≤ W₂ ≤ c₂}, along the design model's full flow (11) with the inputs at the
/// law's fixed point (enclosed over each box).
///
/// The paper's Ẇ₂ is only semidefinite (zero on γ_D = 0, X = 0, θ = θ_c, q = q_c at every
/// altitude: its convergence argument is LaSalle's), so its shells around the reference
/// cannot be proven; the default certifies the strict function W₂ + τ·k_h (h − h₀) V₀ sin γ_D
/// with τ = --cross-time-s = 3 s (the default box at 24 km, Mach 5 is certified), and
/// --cross-time-s 0 asks for the paper's W₂ itself. W₂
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
/// With --law lqr the certified function is the LQR's W = e'Pe along its closed loop on its
/// model, in its modal coordinates (W = |s|²); the default c₂ is half the largest level
/// where the law is linear (the first saturation, clip or AoA limit, in closed form), and a
/// c₂ beyond that level is refused (no box across a switch is ever proven). The paper's box
/// options and --cross-time-s do not apply (docs/own-law.md).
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
    #[serde(flatten)]
    summary: &'a CertifySummary,
    files: Vec<String>,
}

pub(super) fn run_certify(cli: &Cli, a: &CertifyArgs) -> anyhow::Result<String> {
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
    if let FlownLaw::Lqr(design) = load_law(
        &pr.gains,
        pr.law.map(Into::into),
        waverider_design::LeverMode::Reference,
    )? {
        return run_certify_lqr(&params, a, design.weights);
    }
    let problem = CertifyProblem::new(
        &params,
        &pr.problem(&params, region, "verify certify")?,
        a.cross_time_s,
    )?;
    if a.cross_time_s == 0.0 && !a.json {
        eprintln!(
            "note: --cross-time-s 0 asks for the paper's W2, whose rate vanishes on a curve that \
             crosses every shell: no shell of it can be proven along the full flow, so expect the \
             box budget to run out (the default, --cross-time-s {DEFAULT_CROSS_TIME_S}, is the strict function)"
        );
    }
    // The shell: the default c₂ stays below where θ_c first switches (W jumps there).
    let (cert, summary) =
        problem.certify_shell(a.c1, a.c2, a.max_boxes as usize, a.max_depth, a.max_seconds)?;
    let mut files = Vec::new();
    if let Some(dir) = &a.out {
        waverider_report::outputs::create_out_dir(dir)?;
        let mut written = Vec::new();
        waverider_report::outputs::certificate_files(&params, &problem, &cert, dir, &mut written)?;
        files.extend(crate::cli::file_names(&written));
    }
    let j = CertifyJson {
        summary: &summary,
        files,
    };
    let text = if a.json {
        to_json(&j)?
    } else {
        render_certify(&j)
    };
    match summary.failure() {
        None => Ok(text),
        Some(message) => Err(FailedRun {
            output: text,
            message,
        }
        .into()),
    }
}

fn render_certify(doc: &CertifyJson) -> String {
    let j = doc.summary;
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
    if let Some(f) = &j.faces {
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
    for f in &doc.files {
        out.push_str(&format!("wrote {f}\n"));
    }
    out
}

/// A regulated state of the LQR as tables show it: angles in degrees.
pub(super) fn regulated_state_shown(name: &str, value: f64) -> (String, &'static str) {
    let (v, unit) = match name {
        "h_err_m" => (value, "m"),
        "v_err_mps" => (value, "m/s"),
        "gamma_rad" | "theta_err_rad" => (value.to_degrees(), "deg"),
        "q_rad_s" => (value.to_degrees(), "deg/s"),
        "h_int_m_s" => (value, "m s"),
        "v_int_m" => (value, "m"),
        _ => (value, ""),
    };
    (format!("{v:.4}"), unit)
}

/// The LQR's certificate problem from the options `verify region` and `verify certify`
/// share (the reference, the mass, the case; the weights of the gains file).
pub(super) fn lqr_problem(
    params: &waverider_model::VehicleParams,
    pr: &RegionProblemArgs,
    weights: waverider_lqr::LqrWeights,
) -> anyhow::Result<LqrCertifyProblem> {
    let point = waverider_analysis::OperatingPoint::new(params, pr.altitude, pr.mach, pr.mass);
    point.validate(params)?;
    let scaling = waverider_analysis::scenario::builtin_case(&pr.case).ok_or_else(|| {
        AnalysisError::UnknownCase {
            name: pr.case.clone(),
            known: waverider_analysis::scenario::BUILTIN_CASES
                .iter()
                .map(|s| s.to_string())
                .collect(),
        }
    })?;
    Ok(LqrCertifyProblem {
        altitude_m: point.altitude_m,
        mach: point.mach,
        mass_kg: point.mass_kg,
        case: pr.case.clone(),
        scaling,
        weights,
    })
}

/// `verify certify --law lqr`: the LQR's shell in its modal coordinates
/// (`waverider_lqr::certificate`), by the library's certificate for any law with the
/// capability.
fn run_certify_lqr(
    params: &waverider_model::VehicleParams,
    a: &CertifyArgs,
    weights: waverider_lqr::LqrWeights,
) -> anyhow::Result<String> {
    super::region::refuse_paper_box_options(&a.problem, waverider_lqr::NAME)?;
    let refused = |option: &str, reason: &str| -> anyhow::Result<String> {
        Err(AnalysisError::Refused {
            what: format!("{option} with --law lqr"),
            reason: reason.to_string(),
        }
        .into())
    };
    if a.cross_time_s != DEFAULT_CROSS_TIME_S {
        return refused(
            "--cross-time-s",
            "the cross term is the paper's W2's; the LQR's certified function is its own e'Pe",
        );
    }
    if a.max_seconds.is_some() {
        return refused(
            "--max-seconds",
            "the law's certificate is budgeted in boxes and depth (--max-boxes, --max-depth)",
        );
    }
    let problem = lqr_problem(params, &a.problem, weights)?;
    let pr = &a.problem;
    let budget = ShellSettings {
        c1: 1.0,
        c2: 2.0,
        max_boxes: a.max_boxes as usize,
        max_depth: a.max_depth,
        threads: pr.threads,
    };
    let cert = problem.certify(params, a.c1, a.c2, budget)?;
    let mut files = Vec::new();
    if let Some(dir) = &a.out {
        waverider_report::outputs::create_out_dir(dir)?;
        let path = dir.join("certificate.json");
        waverider_analysis::output::write_json_compact(&cert, &path)?;
        files.extend(crate::cli::file_names(std::slice::from_ref(&path)));
    }
    let j = LqrCertifyJson {
        function: "W = e'Pe",
        problem: &cert.problem,
        rates_per_s: &cert.rates_per_s,
        extent: &cert.extent,
        summary: LqrSummary::of(&cert.certificate.summary),
        files,
    };
    let text = if a.json {
        to_json(&j)?
    } else {
        render_certify_lqr(&j)
    };
    match cert.certificate.summary.failure() {
        None => Ok(text),
        Some(message) => Err(FailedRun {
            output: text,
            message,
        }
        .into()),
    }
}

/// The LQR certificate's summary as `--json` shows it, with the levels and their ratio at
/// the top level beside the summary's own fields (`law` among them).
#[derive(Debug, Serialize)]
struct LqrSummary<'a> {
    c1: f64,
    c2: f64,
    level_ratio: f64,
    #[serde(flatten)]
    summary: &'a waverider_analysis::verify::certify::shell::ShellSummary,
}

impl<'a> LqrSummary<'a> {
    fn of(c: &'a waverider_analysis::verify::certify::shell::ShellSummary) -> Self {
        LqrSummary {
            c1: c.settings.c1,
            c2: c.settings.c2,
            level_ratio: c.level_ratio(),
            summary: c,
        }
    }
}

#[derive(Debug, Serialize)]
struct LqrCertifyJson<'a> {
    function: &'static str,
    problem: &'a LqrCertifyProblem,
    rates_per_s: &'a [f64],
    extent: &'a [waverider_lqr::certificate::StateExtent],
    #[serde(flatten)]
    summary: LqrSummary<'a>,
    files: Vec<String>,
}

fn render_certify_lqr(doc: &LqrCertifyJson) -> String {
    let (levels, j) = (&doc.summary, doc.summary.summary);
    let mut kv = KeyValues::default();
    kv.row("outcome", serde_plain(&j.outcome), "")
        .row("law", &j.law, "")
        .row("function W", "e'Pe (the Riccati solution, s)", "")
        .row(
            "shell",
            format!(
                "{:.5} <= W <= {:.5} (c2/c1 = {:.1})",
                levels.c1, levels.c2, levels.level_ratio
            ),
            "",
        );
    if let Some(l) = &j.level_limit {
        kv.row(
            "largest level where the law is linear",
            format!("W = {:.5}, bounded by {}", l.level, l.limited_by),
            "",
        );
    }
    for e in doc.extent {
        let (value, unit) = regulated_state_shown(&e.name, e.largest_offset);
        kv.row(&format!("largest {} in W <= c2", e.name), value, unit);
    }
    kv.row(
        "decay rates of the modal coordinates",
        doc.rates_per_s
            .iter()
            .map(|r| format!("{r:.3}"))
            .collect::<Vec<_>>()
            .join(", "),
        "1/s",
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
    .row("boxes with an undecided branch", j.undecided_boxes, "")
    .row(
        "W > c2 on every face",
        if j.faces_proven {
            "proven"
        } else {
            "not proven"
        },
        "",
    )
    .row("time", format!("{:.2} s", j.seconds), "");
    let mut out = kv.render("interval certificate of Lyapunov decrease (LQR)");
    if !j.failed.is_empty() {
        out.push_str("\nfailed boxes (largest Wdot at the centre first)\n");
        let mut t = Table::new(&["W_centre", "Wdot_centre", "reading", "Wdot_hi"]);
        for f in j.failed.iter().take(TABLE_INTERVALS) {
            t.push(vec![
                format!("{:.4e}", f.center_w),
                format!("{:.4e}", f.center_w_dot),
                f.obstruction.reading().to_string(),
                format!("{:.3e}", f.w_dot_hi),
            ]);
        }
        out.push_str(&t.render());
    }
    for f in &doc.files {
        out.push_str(&format!("wrote {f}\n"));
    }
    out
}

pub(super) fn run_check_certificate(cli: &Cli, a: &CheckCertificateArgs) -> anyhow::Result<String> {
    let params = load_vehicle(cli)?;
    // The file is read once; its format says whose certificate it is.
    let text = read_certificate_text(&a.file)?;
    let shown = a.file.display().to_string();
    #[derive(serde::Deserialize)]
    struct Format {
        format: Option<String>,
    }
    let format = serde_json::from_str::<Format>(&text)
        .ok()
        .and_then(|f| f.format);
    if format.as_deref() == Some(waverider_lqr::certificate::LQR_CERTIFICATE_FORMAT) {
        let cert: LqrCertificate = serde_json::from_str(&text).map_err(|e| {
            AnalysisError::invalid_text(
                "certificate",
                &shown,
                format!("is not an LQR certificate: {e}"),
            )
        })?;
        let verdict = cert.check(&params)?;
        let json = a.json.then(|| to_json(&verdict)).transpose()?;
        return verdict_output(
            a,
            "leaves of the LQR certificate",
            (verdict.leaves, verdict.valid, &verdict.problem),
            json,
            verdict.failure(),
        );
    }
    let cert = parse_certificate(&text, &shown)?;
    let verdict = CertificateVerdict::of(&params, &cert)?;
    let json = a.json.then(|| to_json(&verdict)).transpose()?;
    verdict_output(
        a,
        "leaves",
        (verdict.leaves, verdict.valid, &verdict.problem),
        json,
        verdict.failure(),
    )
}

/// `check-certificate`'s output for a verdict `(leaves, valid, problem)` of either law's
/// certificate: the JSON when asked for, else one line; a failed run when `failure` says so.
fn verdict_output(
    a: &CheckCertificateArgs,
    leaves_named: &str,
    (leaves, valid, problem): (usize, bool, &Option<String>),
    json: Option<String>,
    failure: Option<String>,
) -> anyhow::Result<String> {
    let out = match json {
        Some(j) => j,
        None => format!(
            "{}: {leaves} {leaves_named} re-checked; {}\n",
            a.file.display(),
            match problem {
                Some(p) => format!("INVALID: {p}"),
                None if valid => "valid certificate".to_string(),
                None => "the leaves hold, but the run certified nothing".to_string(),
            }
        ),
    };
    match failure {
        None => Ok(out),
        Some(message) => Err(FailedRun {
            output: out,
            message,
        }
        .into()),
    }
}
