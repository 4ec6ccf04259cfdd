//! The LQR's certificate problem: its closed loop on its own model, in the 7 regulated
//! states, as a [`CertifiableLaw`] (what `waverider verify certify --law lqr` proves).
//!
//! **Where the law is linear.** Inside the set where no input saturates, no error is
//! clipped and the angle of attack is within its limits, the law is
//! `u = u₀ − K e` and both integrators run: the closed loop is the model's smooth flow
//! `ẋ = f(x₀ + e, u₀ − K e)`, `ż = (e_h, e_V)`. Each of these conditions is a half-space
//! `a·e ≤ m` (margin `m > 0` at the trim), and the largest sublevel set `{eᵀPe ≤ c}` inside
//! it has the closed form `c = m² / (aᵀ P⁻¹ a)`; [`LqrShell::largest_level`] is the smallest
//! over the ten half-spaces, with the one that bounds it named.
//!
//! **Modal coordinates.** Along the linear loop `Ẇ = −eᵀMe`, `M = Q + KᵀRK`. With
//! `P = LLᵀ` and `L⁻¹ML⁻ᵀ = UΛUᵀ`, the coordinates `s` of `e = V s`, `V = L⁻ᵀU`, make
//! `W = |s|²` and the linear `Ẇ = −Σ λ_k s_k²` (decay rates `λ`, ascending). In the
//! regulated states themselves the ellipsoids of W are long and thin, and an interval box
//! around a point of the shell overestimates W and Ẇ by the cross terms: the bisection
//! would need of the order of `cond(P)^{7/2}` boxes. In the modal coordinates only the
//! spread of the rates and the model's nonlinearity are left to the bisection.
//!
//! **The box** is `s ∈ [−w, w]⁷` with `w = √(1.1 c₂)`: on its faces `W = |s|² ≥ 1.1 c₂`,
//! so `{W ≤ c₂}` lies inside it.
//!
//! **W and Ẇ** are evaluated by the same code on `f64` and on interval Hessians: the
//! offsets are the law's own regulated state, the saturations, clips and the conditional
//! integration go through [`piecewise`]/[`clamp_sound`] (so a box on which one switches is
//! never proven), `W = eᵀPe` and `Ẇ = 2 ėᵀ P e` with `ė` the model's flow and the
//! integrators' rates.
//!
//! The certificate is the continuous-time law's (the flight holds the command over 10 ms).

use crate::{LqrLaw, LqrWeights, NAME, N_E, STATE_NAMES};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use waverider_analysis::closed_loop::LinearisableLaw;
use waverider_analysis::verify::certify::shell::{
    certify_law_shell, recheck_law_shell, sample_law_region, CertifiableLaw, LawRegionResult,
    LawRegionSettings, LevelLimit, QuadraticLyapunov, ShellCertificate, ShellCoordinate,
    ShellSettings, ShellVerdict,
};
use waverider_analysis::AnalysisError;
use waverider_design::{DesignError, FlightLaw, LawScalar};
use waverider_interval::{clamp_sound, piecewise};
use waverider_model::{
    DesignVehicle, InputVector, ModelScaling, Plant, StateVector, VehicleParams,
};

/// The default c₂ as a fraction of [`LqrShell::level_limit`]: the gap between the shell
/// and the first saturation is what the bisection must resolve with boxes that lie either
/// outside the shell or inside the smooth region, and their number grows as the gap's
/// width to the power 6.
pub const DEFAULT_LEVEL_FRACTION: f64 = 0.5;

/// The LQR's closed loop on its own model, with the box for a shell up to `c₂`.
#[derive(Debug, Clone)]
pub struct LqrShell {
    law: LqrLaw,
    /// W = eᵀPe with its modal coordinates (`e = V s`, `W = |s|²`).
    w: QuadraticLyapunov<N_E>,
    half_width: f64,
}

impl LqrShell {
    /// The problem for `law` at its current reference, with the box of a shell up to level
    /// `c2` (`None`: [`DEFAULT_LEVEL_FRACTION`] × [`LqrShell::level_limit`]). Refused, naming the limit, when the
    /// trim itself is at or beyond a limit (no set where the law is linear), or `c2` is not
    /// a positive number.
    pub fn new(law: LqrLaw, c2: Option<f64>) -> Result<(LqrShell, f64), DesignError> {
        let law_error = |message: String| DesignError::Law { law: NAME, message };
        let w = QuadraticLyapunov::new(&law.design_point().p, &state_cost_rate(&law))
            .map_err(|e| law_error(format!("no certificate: {e}")))?;
        let mut shell = LqrShell {
            law,
            w,
            half_width: 1.0,
        };
        let limit = shell.level_limit();
        if limit.level.is_nan() || limit.level <= 0.0 {
            return Err(law_error(format!(
                "the trim is at or beyond {}: no set around it where the law is linear",
                limit.limited_by
            )));
        }
        let c2 = c2.unwrap_or(DEFAULT_LEVEL_FRACTION * limit.level);
        if !(c2.is_finite() && c2 > 0.0) {
            return Err(DesignError::InvalidSetting {
                name: "c2".into(),
                value: c2,
                reason: "must be finite and positive".into(),
            });
        }
        // W = |s|²: on the faces of [−w, w]⁷ W ≥ w² = 1.1 c₂.
        shell.half_width = (1.1 * c2).sqrt();
        Ok((shell, c2))
    }

    /// The regulated state `e = V s` at modal coordinates `s`.
    pub fn regulated_state(&self, s: &SVector<f64, N_E>) -> SVector<f64, N_E> {
        self.w.v() * s
    }

    /// The decay rates `λ` of the linear loop along the modal coordinates, ascending, 1/s:
    /// `Ẇ = −Σ λ_k s_k²` along the linearisation.
    pub fn rates(&self) -> [f64; N_E] {
        self.w.rates()
    }

    /// The largest offset of each regulated state within `{W ≤ c}`: `√(c (P⁻¹)_ii)`.
    pub fn extent(&self, c: f64) -> [f64; N_E] {
        self.w.extent(c)
    }

    /// The law.
    pub fn law(&self) -> &LqrLaw {
        &self.law
    }

    /// The ten half-spaces `a·e ≤ m` where the law is linear (module docs), named.
    fn half_spaces(&self) -> [(SVector<f64, N_E>, f64, &'static str); 10] {
        let point = self.law.design_point();
        let t = &point.trim;
        let limits = FlightLaw::limits(&self.law);
        let w = self.law.weights();
        let unit = |i: usize| {
            let mut a = SVector::<f64, N_E>::zeros();
            a[i] = 1.0;
            a
        };
        let k_row = |r: usize| SVector::<f64, N_E>::from_fn(|j, _| point.k[(r, j)]);
        // α − α₀ = (θ − α₀) − γ
        let aoa = unit(3) - unit(2);
        // u = u₀ − K e
        [
            (
                -k_row(0),
                limits.eta.1 - t.eta,
                "the throttle's upper limit",
            ),
            (k_row(0), t.eta - limits.eta.0, "the throttle's lower limit"),
            (
                -k_row(1),
                limits.delta_rad.1 - t.delta_rad,
                "the elevator's upper limit",
            ),
            (
                k_row(1),
                t.delta_rad - limits.delta_rad.0,
                "the elevator's lower limit",
            ),
            (unit(0), w.altitude_clip_m, "the altitude-error clip"),
            (-unit(0), w.altitude_clip_m, "the altitude-error clip"),
            (unit(1), w.speed_clip_mps, "the speed-error clip"),
            (-unit(1), w.speed_clip_mps, "the speed-error clip"),
            (aoa, limits.alpha_rad.1 - t.alpha_rad, "the upper AoA limit"),
            (
                -aoa,
                t.alpha_rad - limits.alpha_rad.0,
                "the lower AoA limit",
            ),
        ]
    }

    /// The largest level of W whose sublevel set lies where the law is linear (module
    /// docs), and the half-space that bounds it.
    pub fn level_limit(&self) -> LevelLimit {
        self.w
            .level_limit(self.half_spaces())
            .expect("ten half-spaces")
    }
}

/// The LQR's closed loop on its own model in its regulated state (`schedule --closed-loop
/// --law lqr`, and the certificate's flow): `ẋ = f(x₀ + e, sat(u₀ − K ê))`, `ż = (e_h, e_V)`
/// while nothing saturates, clips or leaves the AoA limits (the flight's `control` and
/// `advance`, on any scalar).
impl LinearisableLaw<N_E> for LqrLaw {
    fn law_name(&self) -> &'static str {
        NAME
    }

    fn loop_state_names(&self) -> [&'static str; N_E] {
        STATE_NAMES
    }

    fn closed_loop<D: LawScalar>(&self, e: &[D; N_E]) -> [D; N_E] {
        let e = *e;
        let point = self.design_point();
        let t = &point.trim;
        let limits = FlightLaw::limits(self);
        let w = self.weights();
        let x = StateVector::from([
            e[0] + t.altitude_m,
            e[1] + t.speed_mps,
            e[2],
            e[3] + t.alpha_rad,
            e[4],
        ]);
        // The clipped errors, the saturated commands (the flight's `control`).
        let mut clipped = e;
        clipped[0] = clamp_sound(&e[0], -w.altitude_clip_m, w.altitude_clip_m);
        clipped[1] = clamp_sound(&e[1], -w.speed_clip_mps, w.speed_clip_mps);
        let du = |r: usize| (0..N_E).fold(D::zero(), |acc, j| acc + clipped[j] * point.k[(r, j)]);
        let eta_command = -du(0) + t.eta;
        let delta_command = -du(1) + t.delta_rad;
        let eta = clamp_sound(&eta_command, limits.eta.0, limits.eta.1);
        let delta = clamp_sound(&delta_command, limits.delta_rad.0, limits.delta_rad.1);
        let xdot = self
            .model()
            .derivatives(&x, &InputVector::from([eta, delta]));
        // Conditional integration (the flight's `advance`): the integrators run only where
        // nothing saturates, clips or leaves the AoA limits.
        let alpha = x[3] - x[2];
        let running = inside(&eta_command, limits.eta.0, limits.eta.1)
            * inside(&delta_command, limits.delta_rad.0, limits.delta_rad.1)
            * inside(&e[0], -w.altitude_clip_m, w.altitude_clip_m)
            * inside(&e[1], -w.speed_clip_mps, w.speed_clip_mps)
            * inside(&alpha, limits.alpha_rad.0, limits.alpha_rad.1);
        [
            xdot[0],
            xdot[1],
            xdot[2],
            xdot[3],
            xdot[4],
            running * e[0],
            running * e[1],
        ]
    }
}

/// `M = Q + Kᵀ R K`: along the linear closed loop `Ẇ = −eᵀ M e` (the Riccati equation
/// rearranged: `A_clᵀ P + P A_cl = −M`).
fn state_cost_rate(law: &LqrLaw) -> SMatrix<f64, N_E, N_E> {
    let w = law.weights();
    let k = law.design_point().k;
    let r = SMatrix::<f64, 2, 2>::from_diagonal(&w.input_weight());
    SMatrix::from_diagonal(&w.state_weight()) + k.transpose() * r * k
}

/// `1` where `lo < x < hi`, `0` outside, their hull on a box across either end.
fn inside<D: LawScalar>(x: &D, lo: f64, hi: f64) -> D {
    piecewise(
        x,
        lo,
        || D::zero(),
        || piecewise(x, hi, || D::one(), || D::zero()),
    )
}

impl CertifiableLaw<N_E> for LqrShell {
    fn law_name(&self) -> &'static str {
        NAME
    }

    fn coordinates(&self) -> [ShellCoordinate; N_E] {
        std::array::from_fn(|k| ShellCoordinate {
            name: format!("s{}_sqrt_s", k + 1),
            half_width: self.half_width,
        })
    }

    fn lyapunov_and_rate<D: LawScalar>(&self, s: &[D; N_E]) -> [D; 2] {
        let e = self.w.state(s);
        let edot = self.law.closed_loop(&e);
        [self.w.value(&e), self.w.rate(&e, &edot)]
    }

    fn lyapunov<D: LawScalar>(&self, s: &[D; N_E]) -> D {
        self.w.value(&self.w.state(s))
    }

    fn largest_level(&self) -> Option<LevelLimit> {
        Some(self.level_limit())
    }
}

/// The format tag of an LQR certificate file.
pub const LQR_CERTIFICATE_FORMAT: &str = "waverider-lqr-certificate-1";

/// Where and how to certify the LQR: the reference, the mass, the controller's model-error
/// case and the weights (what `verify certify --law lqr` is asked, and what its file
/// records so that `verify check-certificate` rebuilds the same law).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LqrCertifyProblem {
    /// h₀, m.
    pub altitude_m: f64,
    /// Mach number of the reference (V₀ = Mach × the model's speed of sound).
    pub mach: f64,
    /// The model's mass, kg.
    pub mass_kg: f64,
    /// The model-error case of the controller's model (its name).
    pub case: String,
    /// Its factors.
    pub scaling: ModelScaling,
    /// The LQR's weights.
    pub weights: LqrWeights,
}

/// The largest offset of one regulated state within the certified `{W ≤ c₂}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateExtent {
    /// The regulated state, with its unit.
    pub name: String,
    /// `√(c₂ (P⁻¹)_ii)`.
    pub largest_offset: f64,
}

/// An LQR certificate: the problem, what it means in the regulated states, and the proof.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LqrCertificate {
    /// [`LQR_CERTIFICATE_FORMAT`].
    pub format: String,
    /// The problem.
    pub problem: LqrCertifyProblem,
    /// The decay rates of the linear loop's W along the modal coordinates, 1/s.
    pub rates_per_s: [f64; N_E],
    /// The largest offset of each regulated state within `{W ≤ c₂}`.
    pub extent: Vec<StateExtent>,
    /// The branch and bound (every leaf) and its outcome.
    pub certificate: ShellCertificate,
}

impl LqrCertifyProblem {
    /// The law at the problem's reference and its certificate problem with the box for
    /// `c2` (`None`: the default fraction of the largest level).
    pub fn shell(
        &self,
        params: &VehicleParams,
        c2: Option<f64>,
    ) -> Result<(LqrShell, f64), AnalysisError> {
        let model = DesignVehicle::with_scaling(params, self.mass_kg, &self.scaling)?;
        let v0 = self.mach * params.environment.speed_of_sound_mps;
        let law = LqrLaw::new(model, self.weights, self.altitude_m, v0)?;
        Ok(LqrShell::new(law, c2)?)
    }

    /// Certifies the shell `{c₁ ≤ W ≤ c₂}` (defaults: c₂ = [`DEFAULT_LEVEL_FRACTION`] of the
    /// largest level, c₁ = c₂/10) with the budgets of `budget` (its levels are replaced).
    pub fn certify(
        &self,
        params: &VehicleParams,
        c1: Option<f64>,
        c2: Option<f64>,
        budget: ShellSettings,
    ) -> Result<LqrCertificate, AnalysisError> {
        let (shell, c2) = self.shell(params, c2)?;
        let settings = ShellSettings {
            c1: c1.unwrap_or(c2 / 10.0),
            c2,
            ..budget
        };
        let certificate = certify_law_shell::<_, N_E, 28>(&shell, &settings)?;
        Ok(LqrCertificate {
            format: LQR_CERTIFICATE_FORMAT.to_string(),
            problem: self.clone(),
            rates_per_s: shell.rates(),
            extent: shell
                .extent(c2)
                .iter()
                .zip(STATE_NAMES)
                .map(|(&largest_offset, name)| StateExtent {
                    name: name.to_string(),
                    largest_offset,
                })
                .collect(),
            certificate,
        })
    }
}

/// How far beyond the largest level where the law is linear `verify region --law lqr`
/// samples: the box of `{W ≤ REGION_LEVEL_FACTOR × level}`, so that the sampling shows
/// where the saturated loop stops decreasing W, beyond what the certificate can reach.
pub const REGION_LEVEL_FACTOR: f64 = 4.0;

/// `verify region --law lqr`: the samples of W and Ẇ over the box, read in the regulated
/// states.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LqrRegion {
    /// The problem.
    pub problem: LqrCertifyProblem,
    /// The sampling, in the modal coordinates.
    pub result: LawRegionResult,
    /// The lowest violation's regulated state `e = V s`, in the units of [`STATE_NAMES`].
    pub lowest_violation_state: Option<Vec<StateExtent>>,
    /// The largest offset of each regulated state within `{W ≤ level_set_c}`.
    pub level_set_extent: Vec<StateExtent>,
}

impl LqrCertifyProblem {
    /// Samples W and Ẇ of the LQR's closed loop on its model over the box of
    /// `{W ≤ `[`REGION_LEVEL_FACTOR`]` × the largest linear level}`.
    pub fn sample_region(
        &self,
        params: &VehicleParams,
        settings: &LawRegionSettings,
    ) -> Result<LqrRegion, AnalysisError> {
        let (probe, _) = self.shell(params, None)?;
        let level = REGION_LEVEL_FACTOR * probe.level_limit().level;
        let (shell, _) = self.shell(params, Some(level))?;
        let result = sample_law_region::<_, N_E>(&shell, settings)?;
        let named = |values: &[f64]| -> Vec<StateExtent> {
            values
                .iter()
                .zip(STATE_NAMES)
                .map(|(&largest_offset, name)| StateExtent {
                    name: name.to_string(),
                    largest_offset,
                })
                .collect()
        };
        let lowest_violation_state = result.lowest_violation.as_ref().map(|p| {
            let e = shell.regulated_state(&SVector::from_column_slice(&p.offsets));
            named(e.as_slice())
        });
        Ok(LqrRegion {
            problem: self.clone(),
            level_set_extent: named(&shell.extent(result.level_set_c)),
            lowest_violation_state,
            result,
        })
    }
}

impl LqrCertificate {
    /// Re-checks the certificate on the law rebuilt from its problem (on `params`, which
    /// must be the vehicle it was made with): the leaves tile the box, each holds again,
    /// and so do the faces.
    pub fn check(&self, params: &VehicleParams) -> Result<ShellVerdict, AnalysisError> {
        if self.format != LQR_CERTIFICATE_FORMAT {
            return Err(AnalysisError::invalid_text(
                "certificate",
                &self.format,
                format!("is not of the format {LQR_CERTIFICATE_FORMAT:?}"),
            ));
        }
        let (shell, _) = self
            .problem
            .shell(params, Some(self.certificate.summary.settings.c2))?;
        recheck_law_shell::<_, N_E, 28>(&shell, &self.certificate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use waverider_analysis::integrate::rk4_step;
    use waverider_analysis::verify::certify::CertifyOutcome;

    fn shell_at_24km_mach5() -> (LqrShell, f64) {
        let model = DesignVehicle::new(&VehicleParams::default_vehicle(), 4_500.0).unwrap();
        let v0 = 5.0 * model.environment.speed_of_sound_mps;
        let law = LqrLaw::new(model, LqrWeights::default(), 24_000.0, v0).unwrap();
        LqrShell::new(law, None).unwrap()
    }

    #[test]
    fn w_and_its_rate_are_the_flights_and_the_rate_is_dw_dt_along_the_closed_loop() {
        let (shell, c2) = shell_at_24km_mach5();
        let hw = shell.half_width;
        let s0 =
            SVector::<f64, N_E>::from_fn(|k, _| 0.25 * hw * if k % 2 == 0 { 1.0 } else { -1.0 });
        let [w, w_dot] = shell.lyapunov_and_rate::<f64>(&s0.into());
        assert!(w > 0.0 && w < c2, "{w} {c2}");
        // W is the flight's W = eᵀPe at e = V s, and |s|² (VᵀPV = I).
        let p = shell.law.design_point().p;
        let ev = shell.regulated_state(&s0);
        assert!(((ev.transpose() * p * ev)[(0, 0)] - w).abs() <= 1e-12 * w);
        assert!((s0.norm_squared() - w).abs() <= 1e-9 * w);
        // Near the trim Ẇ is the linear loop's −Σ λ_k s_k² (the Riccati identity
        // A_clᵀP + PA_cl = −(Q + KᵀRK) in the modal coordinates).
        let tiny = s0 * 1e-4;
        let [_, w_dot_tiny] = shell.lyapunov_and_rate::<f64>(&tiny.into());
        let linear: f64 = -(0..N_E)
            .map(|k| shell.rates()[k] * tiny[k] * tiny[k])
            .sum::<f64>();
        assert!(
            (w_dot_tiny / linear - 1.0).abs() < 1e-3,
            "{w_dot_tiny} vs {linear}"
        );
        // Ẇ against the central difference of W along the closed loop, integrated by RK4
        // with the flight's own `control` (f64) and the model: an independent computation
        // of the same rate.
        let law = &shell.law;
        let t = law.design_point().trim;
        let mut flow = |_t: f64, s: &SVector<f64, N_E>| -> SVector<f64, N_E> {
            let x = state_at(&t, s);
            let mut l = law.clone();
            l.integrals = [s[5], s[6]];
            let out = l.control(&x, &InputVector::from([t.eta, t.delta_rad]));
            let xd = law
                .model()
                .derivatives(&x, &InputVector::from([out.eta, out.delta_rad]));
            SVector::from([xd[0], xd[1], xd[2], xd[3], xd[4], s[0], s[1]])
        };
        let wf = |s: &SVector<f64, N_E>| (s.transpose() * p * s)[(0, 0)];
        let mut central = |h: f64| {
            let fwd = rk4_step(&mut flow, 0.0, &ev, h);
            let back = rk4_step(&mut flow, 0.0, &ev, -h);
            (wf(&fwd) - wf(&back)) / (2.0 * h)
        };
        // Richardson's extrapolation of the central difference: O(h⁴).
        let fd = (4.0 * central(5e-4) - central(1e-3)) / 3.0;
        assert!(
            (fd - w_dot).abs() <= 1e-6 * w_dot.abs(),
            "Wdot {w_dot} vs central difference {fd}"
        );
        assert!(w_dot < 0.0);
    }

    fn state_at(t: &waverider_model::TrimPoint, s: &SVector<f64, N_E>) -> StateVector<f64> {
        StateVector::from([
            s[0] + t.altitude_m,
            s[1] + t.speed_mps,
            s[2],
            s[3] + t.alpha_rad,
            s[4],
        ])
    }

    #[test]
    fn the_closed_loop_jacobian_through_the_law_is_a_minus_bk_of_the_design() {
        // Two computations of the same matrix: one dual-number evaluation of the law's
        // generic closed loop, and A_e − B_e K from the design's Jacobians and Riccati gain;
        // their eigenvalues are the design's closed-loop eigenvalues.
        let (shell, _) = shell_at_24km_mach5();
        let law = shell.law();
        let modes = waverider_analysis::closed_loop::linearised_closed_loop(law).unwrap();
        let d = law.design_point();
        let a_cl = d.a - d.b * d.k;
        for i in 0..N_E {
            for j in 0..N_E {
                assert!(
                    (modes.jacobian[i][j] - a_cl[(i, j)]).abs() <= 1e-9 * a_cl.amax(),
                    "[{i},{j}] {} vs {}",
                    modes.jacobian[i][j],
                    a_cl[(i, j)]
                );
            }
        }
        assert!(modes.stable && modes.rest_residual < 1e-8, "{modes:?}");
        let mut a: Vec<f64> = modes.eigenvalues.iter().map(|z| z.re).collect();
        let mut b: Vec<f64> = d.closed_loop_eigenvalues.iter().map(|z| z.re).collect();
        a.sort_by(f64::total_cmp);
        b.sort_by(f64::total_cmp);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() <= 1e-7 * y.abs().max(1.0), "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn the_largest_level_is_where_the_law_first_stops_being_linear() {
        // The point of {W = c} that maximises a·e is e* = √c P⁻¹a / √(aᵀP⁻¹a), where
        // a·e* = m for the bounding half-space. Checked with the flight's own control:
        // just inside e* nothing saturates or clips and the AoA is within its limits; just
        // beyond it something does.
        let (shell, _) = shell_at_24km_mach5();
        let limit = shell.level_limit();
        assert!(limit.level > 0.0 && limit.level.is_finite(), "{limit:?}");
        let (a, m, name) = shell
            .half_spaces()
            .into_iter()
            .min_by(|x, y| {
                shell
                    .w
                    .level_within(&x.0, x.1)
                    .total_cmp(&shell.w.level_within(&y.0, y.1))
            })
            .unwrap();
        assert_eq!(name, limit.limited_by);
        let pa = shell.w.v() * shell.w.v().transpose() * a;
        let e_star = pa * (limit.level.sqrt() / a.dot(&pa).sqrt());
        let p = shell.law.design_point().p;
        assert!(
            ((e_star.transpose() * p * e_star)[(0, 0)] - limit.level).abs() <= 1e-9 * limit.level
        );
        assert!((a.dot(&e_star) - m).abs() <= 1e-9 * m.abs());
        let t = shell.law.design_point().trim;
        let linear_at = |scale: f64| {
            let e = e_star * scale;
            let mut l = shell.law.clone();
            l.integrals = [e[5], e[6]];
            let x = state_at(&t, &e);
            let out = l.control(&x, &InputVector::from([t.eta, t.delta_rad]));
            let w = l.weights();
            !out.saturations.any()
                && e[0].abs() < w.altitude_clip_m
                && e[1].abs() < w.speed_clip_mps
        };
        assert!(linear_at(0.999), "{name}");
        assert!(!linear_at(1.001), "{name}");
    }

    #[test]
    fn the_lqr_shell_at_24km_mach5_is_certified_and_rechecks() {
        // On the default vehicle's design model, nominal case, at 24 km, Mach 5, c₁ = c₂/10.
        let params = VehicleParams::default_vehicle();
        let problem = LqrCertifyProblem {
            altitude_m: 24_000.0,
            mach: 5.0,
            mass_kg: 4_500.0,
            case: "nominal".into(),
            scaling: ModelScaling::default(),
            weights: LqrWeights::default(),
        };
        let budget = ShellSettings {
            c1: 1.0,
            c2: 2.0,
            max_boxes: 2_000_000,
            max_depth: 60,
            threads: None,
        };
        // A tenth of the largest level (the default shell at this reference is the CLI's
        // test): nearly linear there, few boxes.
        let (shell, _) = problem.shell(&params, None).unwrap();
        let c2 = 0.1 * shell.level_limit().level;
        let cert = problem.certify(&params, None, Some(c2), budget).unwrap();
        let c = &cert.certificate.summary;
        assert_eq!(c.outcome, CertifyOutcome::Certified, "{:?}", c.failure());
        assert!(c.level_ratio() >= 10.0);
        assert_eq!(
            c.level_limit.as_ref().map(|l| l.limited_by.as_str()),
            Some("the elevator's upper limit")
        );
        // Beyond the largest level nothing can be proven: refused, the limit named.
        let beyond = problem.certify(
            &params,
            None,
            Some(shell.level_limit().level * 1.01),
            budget,
        );
        let text = beyond.unwrap_err().to_string();
        assert!(text.contains("c2") && text.contains("elevator"), "{text}");
        // Through the file and back, on a law rebuilt from it.
        let text = serde_json::to_string(&cert).unwrap();
        let read: LqrCertificate = serde_json::from_str(&text).unwrap();
        let verdict = read.check(&params).unwrap();
        assert!(verdict.valid, "{verdict:?}");
        // The same file on another reference does not re-check: its boxes were proven for
        // another law (the modal coordinates and the shell are the law's own).
        let mut moved = read.clone();
        moved.problem.altitude_m = 26_000.0;
        let verdict = moved.check(&params).unwrap();
        assert!(!verdict.valid, "{verdict:?}");
    }
}
