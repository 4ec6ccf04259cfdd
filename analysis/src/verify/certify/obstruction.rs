//! Why the integral law's W_I has no certificate: the measured obstruction.
//!
//! A certificate proves `Ẇ < 0` on a shell `{c₁ ≤ W ≤ c₂}` around the rest point. For the
//! integral law's `W_I` (`docs/integral-law.md` (I4), (I9)) no such shell exists: near the
//! rest point `Ẇ_I` is a quadratic form in the offsets and the estimates' errors, and it is
//! indefinite (the altitude integral `c_b b̂ a_h / T_I` is a product of b̂ and h − h₀, while
//! the definite terms are squares of the offsets alone). A quadratic form is homogeneous:
//! the fraction of a box around the rest point where it is positive does not change when the
//! box shrinks, so every shell, however small, holds states where W_I increases.
//!
//! [`integral_law_obstruction`] measures it with `verify region`'s sampling of Ẇ_I
//! ([`super::super::region`]) in the problem's box shrunk by 10 and by 100: the same fraction
//! of increasing samples at both scales, with Ẇ_I and W_I shrinking by the square of the
//! scale, is the indefinite quadratic form. A violation found is an exact `f64` evaluation of
//! Ẇ_I at a state: the witness that no certificate of strict decrease exists.

use crate::error::AnalysisError;
use crate::verify::region::{verify_region, RegionProblem};
use crate::verify::Cause;
use serde::{Deserialize, Serialize};
use waverider_model::VehicleParams;

/// The sampling of Ẇ_I in the box shrunk by one factor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShrunkBox {
    /// The factor the half-widths (offsets and estimates) were divided by.
    pub shrink: f64,
    /// Samples.
    pub samples: usize,
    /// Samples with Ẇ_I > 0 beyond round-off.
    pub violations: usize,
    /// `violations / samples`.
    pub violation_fraction: f64,
    /// W_I at the largest increase found.
    pub worst_w_i: f64,
    /// The largest Ẇ_I found.
    pub worst_w_i_dot: f64,
    /// Its dominant positive term.
    pub cause: Option<Cause>,
}

/// The obstruction to a certificate of W_I: the sampling at two scales.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Obstruction {
    /// The box shrunk by 10, then by 100.
    pub scales: Vec<ShrunkBox>,
}

impl Obstruction {
    /// Increases were found at every scale: no shell around the rest point is free of them.
    pub fn blocks_every_shell(&self) -> bool {
        self.scales.iter().all(|s| s.violations > 0)
    }

    /// One sentence with the figures.
    pub fn describe(&self) -> String {
        let parts: Vec<String> = self
            .scales
            .iter()
            .map(|s| {
                format!(
                    "box shrunk {}x: {} of {} samples ({:.2} %) with dW_I/dt > 0, worst {:+.3e} at W_I = {:.3e} ({})",
                    s.shrink,
                    s.violations,
                    s.samples,
                    100.0 * s.violation_fraction,
                    s.worst_w_i_dot,
                    s.worst_w_i,
                    s.cause.map_or("no increase", |c| c.name())
                )
            })
            .collect();
        parts.join("; ")
    }
}

/// Samples Ẇ_I of the integral-law problem `spec` in its box (offsets and estimates) shrunk
/// by 10 and by 100 about the rest point (the box's centre must be the reference).
pub fn integral_law_obstruction(
    params: &VehicleParams,
    spec: &RegionProblem,
) -> Result<Obstruction, AnalysisError> {
    if spec.integral_law.is_none() {
        return Err(AnalysisError::Refused {
            what: "integral-law obstruction".into(),
            reason: "the problem is about the paper's law".into(),
        });
    }
    let mut scales = Vec::new();
    for shrink in [10.0, 100.0] {
        let region = spec.region.shrunk(shrink);
        let (result, _) = verify_region(params, &spec.clone().with_settings(region))?;
        let worst = &result.worst;
        let (w_i, w_i_dot) = worst
            .extended
            .map_or((worst.w2, worst.w2_dot), |x| (x.w_i, x.w_i_dot));
        scales.push(ShrunkBox {
            shrink,
            samples: result.samples,
            violations: result.violations,
            violation_fraction: result.violation_fraction,
            worst_w_i: w_i,
            worst_w_i_dot: w_i_dot,
            cause: worst.cause,
        });
    }
    Ok(Obstruction { scales })
}
