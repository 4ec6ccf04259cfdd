//! The certificate's problem: the law, the model, the box and the certified function, with
//! the default shell.

use super::*;
use crate::error::AnalysisError;
use crate::verify::region::{build_problem, Problem, RegionFlow, RegionProblem};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use waverider_interval::Interval;
use waverider_model::{StateVector, VehicleParams};

/// The law, the model, the box and the function of a certificate, for enclosures of single
/// boxes.
pub struct CertifyProblem {
    pub(super) problem: Problem,
    /// The problem as requested (operating point, case, gains, box).
    spec: RegionProblem,
    /// The vehicle file (for the region check behind the default shell).
    params: VehicleParams,
    /// τ of the function `W_τ = W₂ + τ C` that is certified (0: the paper's W₂), s.
    cross_time_s: f64,
    /// Whether boxes whose first-order forms leave Ẇ's sign open get the second-order form
    /// (on by default; off only to measure what it adds).
    second_order: bool,
}

impl CertifyProblem {
    /// The certificate's problem for `spec` (operating point, case, gains and `verify
    /// region`'s box and model settings) on `params`' design model, for the function
    /// `W₂ + τ C` with τ = `cross_time_s` (s; 0 is the paper's W₂, see
    /// [`DEFAULT_CROSS_TIME_S`]).
    pub fn new(
        params: &VehicleParams,
        spec: &RegionProblem,
        cross_time_s: f64,
    ) -> Result<CertifyProblem, AnalysisError> {
        if spec.region.flow != RegionFlow::Full {
            return Err(AnalysisError::invalid_text(
                "flow",
                spec.region.flow.name(),
                "the certificate is along the full flow (11) only",
            ));
        }
        if spec.integral_law.is_some() {
            // The attempt: W_I's rate sampled in the box shrunk about the rest point.
            let obstruction = super::integral_law_obstruction(params, spec)?;
            return Err(AnalysisError::NotCertifiable {
                law: "integral".into(),
                reason: if obstruction.blocks_every_shell() {
                    format!(
                        "dW_I/dt is indefinite to second order at the rest point, so every shell around it holds increases ({}); the integral law converges by LaSalle's invariance principle, not by a strict Lyapunov certificate (docs/integral-law.md §10b)",
                        obstruction.describe()
                    )
                } else {
                    format!(
                        "the certificate's interval enclosures are of the paper's W2 only, and no increase of W_I was sampled near the rest point ({})",
                        obstruction.describe()
                    )
                },
            });
        }
        check_cross_time(cross_time_s)?;
        Ok(CertifyProblem {
            problem: build_problem(params, spec)?,
            spec: spec.clone(),
            params: params.clone(),
            cross_time_s,
            second_order: true,
        })
    }

    /// The same problem with the first-order forms alone (no second-order form): for
    /// measuring what the second-order form adds; certificates are computed with it.
    pub fn first_order_only(self) -> CertifyProblem {
        CertifyProblem {
            second_order: false,
            ..self
        }
    }

    /// The problem a certificate was computed on, rebuilt from the file's fields alone.
    pub fn of_certificate(
        params: &VehicleParams,
        c: &Certificate,
    ) -> Result<CertifyProblem, AnalysisError> {
        CertifyProblem::new(params, &c.problem(), c.cross_time_s)
    }

    /// The problem as requested.
    pub fn spec(&self) -> &RegionProblem {
        &self.spec
    }

    /// The shell `c₁ ≤ W ≤ c₂` to certify, and where θ_c first switches.
    ///
    /// The default c₂ (`c2 = None`) is `verify region`'s sampled level set of the box
    /// (`level_set_c`), capped at [`SWITCH_MARGIN`] of the lowest W found where θ_c first
    /// switches along [`SWITCH_RAYS`] rays ([`Self::first_switch_level`]): W jumps there, so
    /// no shell reaching it can be proven. The default c₁ is [`C1_FRACTION`] · c₂. A box
    /// that does not contain the reference has no level set: then c₂ must be given.
    pub fn shell(&self, c1: Option<f64>, c2: Option<f64>) -> Result<Shell, AnalysisError> {
        if let Some(c) = c2 {
            if !(c.is_finite() && c > 0.0) {
                return Err(AnalysisError::invalid_input(
                    "c2",
                    c,
                    "must be finite, positive and above c1",
                ));
            }
        }
        let first_switch_w = self.first_switch_level(SWITCH_RAYS);
        let (c2, level_set_c) = match c2 {
            Some(c) => (c, None),
            None => {
                let (r, _) = crate::verify::region::verify_region(&self.params, &self.spec)?;
                let level = r.level_set_c.ok_or_else(|| {
                    AnalysisError::refused(
                        "c2",
                        "the box does not contain the reference, so verify region gives no level set: give c2",
                    )
                })?;
                let c2 = match first_switch_w {
                    Some(w) => level.min(SWITCH_MARGIN * w),
                    None => level,
                };
                if !(c2.is_finite() && c2 > 0.0) {
                    // W₂ + τC is not positive on the box's faces: τ too large for it.
                    return Err(AnalysisError::invalid_input(
                        "cross time (s)",
                        self.cross_time_s,
                        format!(
                            "makes W = W2 + tau C non-positive on the box (its level set there is {}): take a smaller one",
                            waverider_model::error::DisplayNumber(c2)
                        ),
                    ));
                }
                (c2, Some(level))
            }
        };
        let c1 = match c1 {
            Some(c1) => {
                if !(c1.is_finite() && c1 >= 0.0) {
                    return Err(AnalysisError::invalid_input(
                        "c1",
                        c1,
                        "must be finite and at least 0",
                    ));
                }
                if c1 >= c2 {
                    return Err(AnalysisError::invalid_input(
                        "c1",
                        c1,
                        format!(
                            "must be below c2 = {} (the shell c1 <= W <= c2)",
                            waverider_model::error::DisplayNumber(c2)
                        ),
                    ));
                }
                c1
            }
            None => C1_FRACTION * c2,
        };
        Ok(Shell {
            c1,
            c2,
            level_set_c,
            first_switch_w,
        })
    }

    /// Runs the branch and bound over the shell of `bnb`, then the face check when the box
    /// contains the reference: the certificate (whatever its outcome).
    pub fn certify(&self, bnb: &BnbSettings) -> Result<Certificate, AnalysisError> {
        bnb.validate()?;
        let root = self.whole();
        let half = self.problem.half;
        let contains_reference = (0..5).all(|i| self.problem.offset[i].abs() <= half[i]);
        let enclose = |b: &ScaledBox| self.enclose_in_shell(b, bnb.c1, bnb.c2);
        let sample = |x: &[f64; 5]| self.sample(x);
        let (result, faces) = crate::parallel::on_threads(self.spec.region.threads, || {
            let result = branch_and_bound(root, &half, bnb, &enclose, &sample);
            let faces = (contains_reference && result.outcome == CertifyOutcome::Certified)
                .then(|| check_faces(root, &half, bnb, &enclose));
            (result, faces)
        })?;
        // A stop asked for cut the branch and bound short: no certificate.
        crate::interrupt::check()?;
        let [_, proven, failed, open] = result.counts;
        if proven + failed + open == 0 {
            // Every box outside the shell: a "certificate" of the empty set says nothing.
            return Err(AnalysisError::invalid_input(
                "c2",
                bnb.c2,
                format!(
                    "with c1 = {}: the shell c1 <= W <= c2 does not meet the box (every box lies outside it), so there is nothing to certify: choose levels that W takes on the box",
                    waverider_model::error::DisplayNumber(bnb.c1)
                ),
            ));
        }
        let spec = &self.spec;
        Ok(Certificate {
            format: CERTIFICATE_FORMAT.into(),
            altitude_m: spec.altitude_m,
            mach: spec.mach,
            mass_kg: spec.mass_kg,
            case: spec.case.clone(),
            scaling: spec.scaling,
            gains: spec.gains,
            region: spec.region,
            cross_time_s: self.cross_time_s,
            result,
            faces,
        })
    }

    /// The enclosure of one box, with every form that applies.
    pub fn enclose(&self, b: &ScaledBox) -> BoxEnclosure {
        enclose_box(&self.problem, self.cross_time_s, self.second_order, None, b)
    }

    /// The enclosure of one box for the shell `c₁ ≤ W ≤ c₂`: as [`Self::enclose`], except that
    /// the (costly) second-order form is skipped where the first-order forms already put W
    /// outside the shell. What the branch and bound and the re-check of a certificate use.
    pub fn enclose_in_shell(&self, b: &ScaledBox, c1: f64, c2: f64) -> BoxEnclosure {
        enclose_box(
            &self.problem,
            self.cross_time_s,
            self.second_order,
            Some((c1, c2)),
            b,
        )
    }

    /// Whether `W > c₂` or `W < c₁` on all of `b`, shown by W's own enclosure (W depends on
    /// the offsets alone: no input fixed point, no Lie derivative; see `enclose_w`). A
    /// `false` says nothing: the box's whole enclosure may still show it. What the re-check
    /// of a certificate tries first on a leaf claimed outside the shell.
    pub fn w_outside_shell(&self, b: &ScaledBox, c1: f64, c2: f64) -> bool {
        let outside = |w: Interval| w.lo() > c2 || w.hi() < c1;
        enclose_w(&self.problem, self.cross_time_s, b, outside).is_some_and(|e| outside(e.w))
    }

    /// The enclosure of a face box for the re-check of the face check (`W > c₂`, which asks
    /// W only): W's own enclosure where it shows `W > c₂`, otherwise the box's whole
    /// enclosure ([`Self::enclose_in_shell`]), so that the re-check shows at least what the
    /// certification did.
    pub fn enclose_face(&self, b: &ScaledBox, c1: f64, c2: f64) -> BoxEnclosure {
        let above = |w: Interval| w.lo() > c2;
        match enclose_w(&self.problem, self.cross_time_s, b, above) {
            Some(e) if above(e.w) => e.as_box_enclosure(),
            _ => self.enclose_in_shell(b, c1, c2),
        }
    }

    /// `(W_τ, Ẇ_τ)` at scaled offsets `s` in `f64`, inputs at the fixed point: for τ = 0
    /// the `(W₂, Ẇ₂)` of `verify region`'s sample there.
    pub fn sample(&self, s: &[f64; 5]) -> (f64, f64) {
        let p = &self.problem;
        let o: [f64; 5] = std::array::from_fn(|i| p.offset[i] + s[i] * p.half[i]);
        let (_, u, _, _) = p.fixed_point(&o);
        let z: [f64; 7] = std::array::from_fn(|j| if j < 5 { s[j] } else { u[j - 5] });
        w2_and_rate(p, self.cross_time_s, &z)
    }

    /// The whole `f64` sample at scaled offsets `s` (`verify region`'s): the state, W₂, Ẇ₂,
    /// the saturations active and whether the input fixed point converged.
    pub fn point(&self, s: &[f64; 5]) -> crate::verify::RegionPoint {
        self.problem.at_scaled(s)
    }

    /// Whether θ_c is in its unsaturated range at scaled offsets `s`: the AoA command
    /// `θ_c − γ_D` of (32c) strictly inside its limits and `|k_h (h − h₀)| < h̄` in ψ'
    /// ([`waverider_design::ControlLaw::theta_c_switch_arguments`], whose switch points
    /// [`waverider_design::ControlLaw::theta_c_may_kink`] checks on a box).
    fn theta_c_smooth_at(&self, s: &[f64; 5]) -> bool {
        let p = &self.problem;
        let o: [f64; 5] = std::array::from_fn(|i| p.offset[i] + s[i] * p.half[i]);
        let x = StateVector::from([o[0] + p.center[0], o[1] + p.center[1], o[2], 0.0, 0.0]);
        p.law
            .theta_c_switch_arguments(&x)
            .iter()
            .all(|&(v, (lo, hi))| lo < v && v < hi)
    }

    /// The lowest W found where θ_c first switches (the AoA limit or ψ's altitude
    /// saturation) along `rays` rays from the reference across the box: W jumps there (see
    /// [`BoxEnclosure::w2_may_jump`]), so no shell reaching that level can be certified.
    /// Each ray is marched in 64 steps to the box's edge and the switch located by
    /// bisection; `None` if no ray meets a switch inside the box, or the box does not
    /// contain the reference. A sampled bound: the true lowest level may be lower.
    pub fn first_switch_level(&self, rays: usize) -> Option<f64> {
        let p = &self.problem;
        if (0..5).any(|i| p.offset[i].abs() > p.half[i]) {
            return None;
        }
        // The reference in scaled offsets (pinned directions stay at 0).
        let s_ref: [f64; 5] = std::array::from_fn(|i| {
            if p.half[i] > 0.0 {
                -p.offset[i] / p.half[i]
            } else {
                0.0
            }
        });
        (0..rays)
            .into_par_iter()
            .filter_map(|k| {
                let mut rng = crate::montecarlo::SplitMix64::new(0x5eed ^ k as u64);
                let d: [f64; 5] = std::array::from_fn(|i| {
                    let u = 2.0 * rng.uniform() - 1.0;
                    if p.half[i] > 0.0 {
                        u
                    } else {
                        0.0
                    }
                });
                // The largest t with s_ref + t d in [-1, 1]⁵.
                let t_max = (0..5)
                    .filter(|&i| d[i] != 0.0)
                    .map(|i| ((d[i].signum() - s_ref[i]) / d[i]).max(0.0))
                    .fold(f64::INFINITY, f64::min);
                if !t_max.is_finite() {
                    return None;
                }
                let at = |t: f64| -> [f64; 5] { std::array::from_fn(|i| s_ref[i] + t * d[i]) };
                let steps = 64;
                let mut inside = 0.0;
                for j in 1..=steps {
                    let t = t_max * j as f64 / steps as f64;
                    if self.theta_c_smooth_at(&at(t)) {
                        inside = t;
                        continue;
                    }
                    let (mut lo, mut hi) = (inside, t);
                    for _ in 0..40 {
                        let m = 0.5 * (lo + hi);
                        if self.theta_c_smooth_at(&at(m)) {
                            lo = m;
                        } else {
                            hi = m;
                        }
                    }
                    return Some(self.sample(&at(hi)).0);
                }
                None
            })
            .filter(|w| w.is_finite())
            .reduce_with(f64::min)
    }

    /// The whole box.
    pub fn whole(&self) -> ScaledBox {
        ScaledBox::whole(&self.problem.half)
    }

    /// τ of the certified function `W₂ + τ C`, s.
    pub fn cross_time_s(&self) -> f64 {
        self.cross_time_s
    }

    /// `τ C` at `h − h₀` (m) and γ_D (rad): what the certified function adds to W₂.
    pub fn cross_term(&self, altitude_offset_m: f64, gamma_d_rad: f64) -> f64 {
        if self.cross_time_s == 0.0 {
            return 0.0;
        }
        let law = &self.problem.law;
        let r = law.reference();
        let x = StateVector::from([
            r.altitude_m + altitude_offset_m,
            r.speed_mps,
            gamma_d_rad,
            0.0,
            0.0,
        ]);
        self.cross_time_s * law.strict_cross_term(&x)
    }

    /// Turns `verify region`'s slices of W₂ (through this box's centre) into slices of the
    /// certified function `W₂ + τ C`, for drawing its level sets.
    pub fn certified_function_slices(&self, slices: &mut [crate::verify::RegionSlice]) {
        let gamma_center = self.problem.offset[2];
        for sl in slices.iter_mut() {
            for (i, &x) in sl.x.iter().enumerate() {
                for (j, &y) in sl.y.iter().enumerate() {
                    let add = match sl.stem.as_str() {
                        "altitude_speed" => self.cross_term(x, gamma_center),
                        "altitude_gamma" => self.cross_term(x, y.to_radians()),
                        _ => continue,
                    };
                    sl.w2[i][j] += add;
                }
            }
        }
    }
}

/// τ of `W₂ + τ C` must be finite and at least 0.
pub(super) fn check_cross_time(cross_time_s: f64) -> Result<(), AnalysisError> {
    if cross_time_s.is_finite() && cross_time_s >= 0.0 {
        Ok(())
    } else {
        Err(AnalysisError::invalid_input(
            "cross time (s)",
            cross_time_s,
            "must be finite and at least 0",
        ))
    }
}

/// τ of the certified function `W₂ + τ C` by default, s: the strict function. The paper's
/// W₂ (τ = 0) has a rate that vanishes on a curve crossing every one of its shells
/// (`γ_D = 0, X = 0, θ = θ_c, q = q_c`), so no shell of it can be proven along the full
/// flow; with τ = 3 s the default 5-D box at (24 km, Mach 5) is certified.
pub const DEFAULT_CROSS_TIME_S: f64 = 3.0;

/// The default c₁ as a fraction of c₂.
pub const C1_FRACTION: f64 = 0.1;

/// Rays along which the first switch of θ_c is searched (for the default c₂).
pub const SWITCH_RAYS: usize = 65_536;

/// The default c₂ is at most this fraction of the lowest W found at a switch of θ_c.
pub const SWITCH_MARGIN: f64 = 0.75;

/// The shell `c₁ ≤ W ≤ c₂` of a certificate ([`CertifyProblem::shell`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Shell {
    /// Inner level c₁.
    pub c1: f64,
    /// Outer level c₂.
    pub c2: f64,
    /// `verify region`'s sampled level set, when c₂ was derived from it.
    pub level_set_c: Option<f64>,
    /// The lowest W found where θ_c first switches (AoA limit or ψ's altitude saturation)
    /// along rays from the reference; `None` if no ray meets a switch inside the box.
    pub first_switch_w: Option<f64>,
}
