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
    /// Always `waverider-certificate-1`.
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
pub const CERTIFICATE_FORMAT: &str = "waverider-certificate-1";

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
/// tree from the leaves, and re-evaluates every leaf ([`check_leaves`]).
pub fn check_certificate(
    params: &VehicleParams,
    c: &Certificate,
) -> Result<LeafCheck, AnalysisError> {
    if c.format != CERTIFICATE_FORMAT {
        return Err(AnalysisError::invalid_text(
            "certificate format",
            c.format.as_str(),
            format!("this build reads {CERTIFICATE_FORMAT}"),
        ));
    }
    c.result.settings.validate()?;
    let p = CertifyProblem::of_certificate(params, c)?;
    let s = &c.result.settings;
    let enclose = |b: &ScaledBox| p.enclose_in_shell(b, s.c1, s.c2);
    crate::parallel::on_threads(c.region.threads, || {
        check_leaves(p.whole(), &c.result.settings, &c.result.leaves, &enclose)
    })
}
