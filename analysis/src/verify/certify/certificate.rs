//! The certificate file: its problem, the run that makes it, its re-check.

use super::*;
use crate::error::AnalysisError;
use crate::verify::region::{RegionProblem, RegionSettings};
use serde::{Deserialize, Serialize};
use waverider_design::Gains;
use waverider_model::{ModelScaling, VehicleParams};

/// A certificate of Lyapunov decrease (`certificate.json`): the problem, the branch and
/// bound with every leaf, and the face check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Certificate {
    /// [`CERTIFICATE_FORMAT`] when written by this build; [`CERTIFICATE_FORMAT_1`] (every
    /// leaf listed with its enclosure) is still read and re-checked.
    pub format: String,
    /// h₀, m.
    pub altitude_m: f64,
    /// Mach number.
    pub mach: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Model-error case name.
    pub case: String,
    /// Its factors.
    pub scaling: ModelScaling,
    /// The gains.
    pub gains: Gains,
    /// The box and the model settings.
    pub region: RegionSettings,
    /// τ of the certified function `W_τ = W₂ + τ C` (0: the paper's W₂), s; see
    /// [`waverider_design::ControlLaw::strict_cross_term`].
    #[serde(default)]
    pub cross_time_s: f64,
    /// The branch and bound.
    pub result: BnbResult,
    /// `{W₂ ≤ c₂}` inside the box (only checked when the box contains the reference).
    pub faces: Option<FaceCheck>,
}

/// The certificate format tag.
/// The leaves as a [`BisectionTree`] (one character per node).
pub const CERTIFICATE_FORMAT: &str = "waverider-certificate-2";

/// The first format: every leaf's box and enclosure (about 750 bytes a leaf).
pub const CERTIFICATE_FORMAT_1: &str = "waverider-certificate-1";

impl Certificate {
    /// The problem the certificate is about, as a [`RegionProblem`].
    pub fn problem(&self) -> RegionProblem {
        RegionProblem {
            altitude_m: self.altitude_m,
            mach: self.mach,
            mass_kg: self.mass_kg,
            case: self.case.clone(),
            scaling: self.scaling,
            gains: self.gains,
            region: self.region,
            integral_law: None,
        }
    }
}

/// Certifies `spec` on `params`' design model for `W₂ + τ C` (τ = `cross_time_s`, s) over
/// the shell of `bnb`: [`CertifyProblem::new`], then [`CertifyProblem::certify`].
pub fn certify(
    params: &VehicleParams,
    spec: &RegionProblem,
    cross_time_s: f64,
    bnb: &BnbSettings,
) -> Result<Certificate, AnalysisError> {
    bnb.validate()?;
    CertifyProblem::new(params, spec, cross_time_s)?.certify(bnb)
}

/// Re-checks a certificate from its problem alone: rebuilds the problem, the bisection
/// tree from the leaves, re-evaluates every leaf ([`check_leaves`]) and, where the
/// certificate claims `W > c₂` on every face, the face check ([`check_faces`], with W's own
/// enclosure first, [`CertifyProblem::enclose_face`]).
pub fn check_certificate(
    params: &VehicleParams,
    c: &Certificate,
) -> Result<LeafCheck, AnalysisError> {
    if c.format != CERTIFICATE_FORMAT && c.format != CERTIFICATE_FORMAT_1 {
        return Err(AnalysisError::invalid_text(
            "certificate format",
            c.format.as_str(),
            format!(
                "this build reads {CERTIFICATE_FORMAT} and {CERTIFICATE_FORMAT_1}; regenerate \
                 it with `waverider verify certify ... --out DIR`"
            ),
        ));
    }
    c.result.settings.validate()?;
    let p = CertifyProblem::of_certificate(params, c)?;
    let s = &c.result.settings;
    let outside = |b: &ScaledBox| p.w_outside_shell(b, s.c1, s.c2);
    let enclose = |b: &ScaledBox| p.enclose_in_shell(b, s.c1, s.c2);
    let face = |b: &ScaledBox| p.enclose_face(b, s.c1, s.c2);
    crate::parallel::on_threads(c.region.threads, || {
        let mut check = check_leaves(p.whole(), s, &c.result.leaves, &outside, &enclose);
        // The invariance of {W ≤ c₂} the certificate claims: W > c₂ on every face, shown
        // again.
        if check.problem.is_none() && c.faces.as_ref().is_some_and(|f| f.proven) {
            let again = check_faces(p.whole(), &p.problem.half, s, &face);
            if let Some((b, w)) = again.failed {
                check.problem = Some(format!(
                    "the certificate claims W > c2 on every face, but on the face box {b:?} W re-evaluates to {w:?}"
                ));
            }
        }
        check
    })
}

/// What a certification run reports (`verify certify --json` without its `files`): the
/// outcome, the certified function's τ, the shell, the branch and bound's counts, the face
/// check, the failed boxes and the time it took.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CertifySummary {
    /// Certified, not certified, or out of budget.
    pub outcome: CertifyOutcome,
    /// τ of `W₂ + τ C`, s.
    pub cross_time_s: f64,
    /// Inner level c₁.
    pub c1: f64,
    /// Outer level c₂.
    pub c2: f64,
    /// The lowest W where θ_c first switches (see [`Shell::first_switch_w`]).
    pub first_switch_w: Option<f64>,
    /// Boxes evaluated.
    pub boxes: usize,
    /// Deepest bisection.
    pub depth: usize,
    /// Leaves outside the shell.
    pub leaves_outside: usize,
    /// Leaves proven (Ẇ < 0 on all of them).
    pub leaves_proven: usize,
    /// Leaves at the depth limit, not proven.
    pub leaves_failed: usize,
    /// Leaves left when the budget ran out.
    pub leaves_open: usize,
    /// Share of the shell's volume proven.
    pub proven_volume_fraction: f64,
    /// Boxes with an undecided branch (a switch inside the box).
    pub undecided_boxes: usize,
    /// `W > c₂` on the box's faces (when the box contains the reference).
    pub faces: Option<FaceCheck>,
    /// The failed boxes, largest Ẇ at the centre first.
    pub failed: Vec<FailedBox>,
    /// Wall time, s.
    pub seconds: f64,
    /// Boxes per second.
    pub boxes_per_second: f64,
}

impl CertifySummary {
    /// The summary of `cert`, made on `shell` in `seconds`.
    pub fn of(cert: &Certificate, shell: &Shell, seconds: f64) -> CertifySummary {
        let r = &cert.result;
        CertifySummary {
            outcome: r.outcome,
            cross_time_s: cert.cross_time_s,
            c1: r.settings.c1,
            c2: r.settings.c2,
            first_switch_w: shell.first_switch_w,
            boxes: r.boxes,
            depth: r.depth,
            leaves_outside: r.counts[0],
            leaves_proven: r.counts[1],
            leaves_failed: r.counts[2],
            leaves_open: r.counts[3],
            proven_volume_fraction: r.proven_volume_fraction,
            undecided_boxes: r.undecided_boxes,
            faces: cert.faces.clone(),
            failed: r.failed.clone(),
            seconds,
            boxes_per_second: r.boxes as f64 / seconds.max(1e-9),
        }
    }

    /// Why nothing was certified, on one line (`None` when certified).
    pub fn failure(&self) -> Option<String> {
        let why = match self.outcome {
            CertifyOutcome::Certified => return None,
            CertifyOutcome::NotCertified => "boxes at the depth limit could not be proven",
            _ => "the box or time budget ran out",
        };
        Some(format!(
            "no certificate on c1 = {:.4} <= W2 <= c2 = {:.4}: {why} ({} boxes, {:.1} % of the shell's volume proven)",
            self.c1,
            self.c2,
            self.boxes,
            100.0 * self.proven_volume_fraction
        ))
    }
}

impl CertifyProblem {
    /// Certifies over the shell `c₁ ≤ W ≤ c₂` ([`Self::shell`] gives the levels not given)
    /// within the budget of boxes, depth and seconds: the certificate and its summary, with
    /// the wall time of the branch and bound. What `verify certify` runs.
    pub fn certify_shell(
        &self,
        c1: Option<f64>,
        c2: Option<f64>,
        max_boxes: usize,
        max_depth: usize,
        max_seconds: Option<f64>,
    ) -> Result<(Certificate, CertifySummary), AnalysisError> {
        let shell = self.shell(c1, c2)?;
        let bnb = BnbSettings {
            c1: shell.c1,
            c2: shell.c2,
            max_boxes,
            max_depth,
            max_seconds,
        };
        bnb.validate()?;
        let t0 = std::time::Instant::now();
        let cert = self.certify(&bnb)?;
        let summary = CertifySummary::of(&cert, &shell, t0.elapsed().as_secs_f64());
        Ok((cert, summary))
    }
}

/// Reads a certificate file (`certificate.json`): a file that cannot be read or is not a
/// certificate is refused, quoted as given.
pub fn read_certificate(path: &std::path::Path) -> Result<Certificate, AnalysisError> {
    parse_certificate(&read_certificate_text(path)?, &path.display().to_string())
}

/// The text of a certificate file (of any law's certificate), refused, quoted as given,
/// when it cannot be read or is larger than a certificate can be.
pub fn read_certificate_text(path: &std::path::Path) -> Result<String, AnalysisError> {
    waverider_model::input::read_text(path, waverider_model::input::MAX_CERTIFICATE_BYTES).map_err(
        |e| {
            AnalysisError::invalid_text(
                "certificate",
                path.display().to_string(),
                format!("cannot be read: {e}"),
            )
        },
    )
}

/// The paper's certificate in `text` (read from `shown`), or a refusal naming the file.
pub fn parse_certificate(text: &str, shown: &str) -> Result<Certificate, AnalysisError> {
    serde_json::from_str(text).map_err(|e| {
        AnalysisError::invalid_text("certificate", shown, format!("is not a certificate: {e}"))
    })
}

/// The verdict of a re-check (`verify check-certificate --json`): valid when every leaf
/// re-evaluates to its claim and the run certified.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CertificateVerdict {
    /// The leaves hold and the outcome is certified.
    pub valid: bool,
    /// The certificate's outcome.
    pub outcome: CertifyOutcome,
    /// Leaves re-checked.
    pub leaves: usize,
    /// The first leaf (or tiling) that does not hold.
    pub problem: Option<String>,
}

impl CertificateVerdict {
    /// Re-checks `cert` on `params` ([`check_certificate`]).
    pub fn of(params: &VehicleParams, cert: &Certificate) -> Result<Self, AnalysisError> {
        let check = check_certificate(params, cert)?;
        Ok(CertificateVerdict {
            valid: check.problem.is_none() && cert.result.outcome == CertifyOutcome::Certified,
            outcome: cert.result.outcome,
            leaves: check.leaves,
            problem: check.problem,
        })
    }

    /// Why the certificate is not valid, on one line (`None` when valid).
    pub fn failure(&self) -> Option<String> {
        match &self.problem {
            Some(p) => Some(format!("the certificate does not hold: {p}")),
            None if !self.valid => Some("the certificate's outcome is not certified".into()),
            None => None,
        }
    }
}
