//! # waverider-lqr
//!
//! A gain-scheduled linear-quadratic regulator with integral action on altitude and speed:
//! the linear baseline a nonlinear design is compared with. It is written **only through
//! the workbench's public API**, as a user's own crate would write a law: the controller's
//! model ([`DesignVehicle`]), its trim ([`trim`]), its Jacobians by dual numbers
//! ([`jacobians`]), the Riccati solver ([`solve_care`]), and the traits the workflows fly
//! a law through ([`FlightLaw`], [`LawDesign`]). Nothing here is private to the crates it
//! uses.
//!
//! ## The law
//!
//! At the reference (h₀, V₀) the controller's model is trimmed in level flight,
//! `x₀ = (h₀, V₀, 0, α₀, 0)`, `u₀ = (η₀, δ₀)`, and linearised there:
//! `ẋ ≈ A (x − x₀) + B (u − u₀)`. Two integrators are appended,
//! `ż = (h − h₀, V − V₀)`, so that the regulated state is
//!
//! ```text
//! e = (h − h₀, V − V₀, γ, θ − α₀, q, z_h, z_V)        (7 states)
//! A_e = [[A, 0], [C_I, 0]],  B_e = [B; 0],  C_I = rows h and V of the identity
//! ```
//!
//! and the gain `K = R⁻¹ B_eᵀ P` solves the Riccati equation
//! `A_eᵀ P + P A_e − P B_e R⁻¹ B_eᵀ P + Q = 0`, with the weights of Bryson's rule:
//! `Q = diag(1/e_max²)`, `R = diag(1/u_max²)` ([`LqrWeights`]). The control is
//!
//! ```text
//! u = sat(u₀ − K ê),    ê = e with h − h₀ and V − V₀ clipped to ±(h_clip, V_clip)
//! ```
//!
//! saturated to the vehicle's throttle and elevator limits. The clipping bounds what a
//! large reference step asks of the linear law (a climb at bounded error instead of a
//! command far outside the linearisation), as the paper's guidance bounds its errors.
//!
//! An equilibrium beyond the limits (a model-error case whose drag the throttle cannot
//! hold) is still designed on: the commands saturate there and the flight reports it.
//!
//! **Scheduling.** The trim, the linearisation and the gain are recomputed at every
//! reference switch and at every fuel-gauge refresh (the model's mass changes the trim);
//! the integrators restart at zero at a reference switch.
//!
//! **Anti-windup and the AoA limits.** The LQR has no attitude command to bound, so it
//! holds the AoA limits by conditional integration: the integrators stop while an input
//! is saturated, an error is clipped, or the angle of attack is outside its limits; the
//! flight reports the AoA excursions as for any law.
//!
//! **Lyapunov function.** `W = eᵀ P e` (unclipped e), the cost-to-go of the linearised loop:
//! along the linear closed loop, `Ẇ = −eᵀ (Q + Kᵀ R K) e`. With Bryson's weights (Q in
//! 1/e², R in 1/u²) the cost rate is dimensionless and W is in seconds. It fills all three
//! of the flight's Lyapunov columns (`w0`, `w1`, `w2`) and is labelled on the last: the law
//! has one function, not the paper's nested three.

#![warn(missing_docs)]

pub mod certificate;

use nalgebra::{DMatrix, SMatrix, SVector};
use serde::{Deserialize, Serialize};
use std::path::Path;
use waverider_analysis::flight::LawDesign;
use waverider_analysis::linearize::jacobians;
use waverider_analysis::riccati::{solve_care, CareSolution};
use waverider_analysis::scenario::Scenario;
use waverider_analysis::{AnalysisError, Complex};
use waverider_design::{ControlOutput, DesignError, FlightLaw, GainsFile, Reference, Saturations};
use waverider_model::{
    trim, DesignVehicle, InputLimits, InputVector, ModelScaling, Plant, StateVector, TrimError,
    TrimPoint, TrimSettings, VehicleParams,
};

/// The law's name (`--law lqr`, `law = "lqr"`).
pub const NAME: &str = "lqr";

/// Regulated states: the five of the vehicle and the two integrators.
pub const N_E: usize = 7;

/// The names of the regulated states, with units.
pub const STATE_NAMES: [&str; N_E] = [
    "h_err_m",
    "v_err_mps",
    "gamma_rad",
    "theta_err_rad",
    "q_rad_s",
    "h_int_m_s",
    "v_int_m",
];

/// The law's own states (the integrators), with units.
pub const INTEGRATOR_NAMES: [&str; 2] = ["h_int_m_s", "v_int_m"];

/// The LQR's weights by Bryson's rule — the largest deviation of each regulated state and
/// input that is acceptable, `Q = diag(1/e_max²)`, `R = diag(1/u_max²)` — and the error
/// clipping of the law (a gains file's `[lqr]` table; every key is required to be
/// positive and finite, unknown keys are refused).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LqrWeights {
    /// Altitude deviation, m.
    pub altitude_m: f64,
    /// Speed deviation, m/s.
    pub speed_mps: f64,
    /// Flight-path angle, deg.
    pub gamma_deg: f64,
    /// Attitude deviation from the trim, deg.
    pub theta_deg: f64,
    /// Pitch rate, deg/s.
    pub q_deg_s: f64,
    /// Altitude integral, m·s.
    pub altitude_integral_m_s: f64,
    /// Speed integral, m.
    pub speed_integral_m: f64,
    /// Throttle deviation (throttle is dimensionless).
    pub eta: f64,
    /// Elevator deviation, deg.
    pub delta_deg: f64,
    /// The altitude error the law acts on is clipped to ±this, m.
    pub altitude_clip_m: f64,
    /// The speed error the law acts on is clipped to ±this, m/s.
    pub speed_clip_mps: f64,
}

impl Default for LqrWeights {
    fn default() -> LqrWeights {
        LqrWeights {
            altitude_m: 10.0,
            speed_mps: 2.0,
            gamma_deg: 0.5,
            theta_deg: 2.0,
            q_deg_s: 2.0,
            altitude_integral_m_s: 100.0,
            speed_integral_m: 20.0,
            eta: 0.1,
            delta_deg: 2.0,
            altitude_clip_m: 100.0,
            speed_clip_mps: 10.0,
        }
    }
}

/// The weights' names as in the `[lqr]` table, in the order of [`LqrWeights::values`].
pub const WEIGHT_NAMES: [&str; 11] = [
    "altitude_m",
    "speed_mps",
    "gamma_deg",
    "theta_deg",
    "q_deg_s",
    "altitude_integral_m_s",
    "speed_integral_m",
    "eta",
    "delta_deg",
    "altitude_clip_m",
    "speed_clip_mps",
];

impl LqrWeights {
    /// The values in the order of [`WEIGHT_NAMES`].
    pub fn values(&self) -> [f64; 11] {
        [
            self.altitude_m,
            self.speed_mps,
            self.gamma_deg,
            self.theta_deg,
            self.q_deg_s,
            self.altitude_integral_m_s,
            self.speed_integral_m,
            self.eta,
            self.delta_deg,
            self.altitude_clip_m,
            self.speed_clip_mps,
        ]
    }

    /// Refuses a weight that is not finite and positive, by name.
    pub fn validate(&self) -> Result<(), DesignError> {
        for (name, v) in WEIGHT_NAMES.iter().zip(self.values()) {
            if !(v.is_finite() && v > 0.0) {
                return Err(DesignError::InvalidSetting {
                    name: format!("lqr.{name}"),
                    value: v,
                    reason: "must be finite and positive (the largest acceptable deviation)".into(),
                });
            }
        }
        Ok(())
    }

    /// The weights of a gains file's `[lqr]` table (`text` is the whole file; the other
    /// tables are not read here). Missing keys take their defaults; unknown keys are
    /// refused by name.
    pub fn from_gains_toml(text: &str, source_name: &str) -> Result<LqrWeights, DesignError> {
        let parse = |message: String| DesignError::Parse {
            source_name: source_name.to_string(),
            message,
        };
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| parse(e.to_string()))?;
        let weights = match table.get("lqr") {
            None => LqrWeights::default(),
            Some(v) => v
                .clone()
                .try_into::<LqrWeights>()
                .map_err(|e| parse(format!("[lqr]: {e}")))?,
        };
        weights.validate()?;
        Ok(weights)
    }

    /// A gains file read once: its [`GainsFile`] and its `[lqr]` weights (defaults when the
    /// table is absent), each validated, errors naming the file.
    pub fn read_gains_file(path: &Path) -> Result<(GainsFile, LqrWeights), DesignError> {
        let text = GainsFile::read_text(path)?;
        let source = path.display().to_string();
        Ok((
            GainsFile::from_toml_str(&text, &source)?,
            LqrWeights::from_gains_toml(&text, &source)?,
        ))
    }

    /// `Q = diag(1/e_max²)` (angles in rad) of the regulated state [`STATE_NAMES`].
    pub fn state_weight(&self) -> SVector<f64, N_E> {
        let max = [
            self.altitude_m,
            self.speed_mps,
            self.gamma_deg.to_radians(),
            self.theta_deg.to_radians(),
            self.q_deg_s.to_radians(),
            self.altitude_integral_m_s,
            self.speed_integral_m,
        ];
        SVector::from_fn(|i, _| 1.0 / (max[i] * max[i]))
    }

    /// `R = diag(1/u_max²)` of the inputs (η, δ rad).
    pub fn input_weight(&self) -> SVector<f64, 2> {
        let max = [self.eta, self.delta_deg.to_radians()];
        SVector::from_fn(|i, _| 1.0 / (max[i] * max[i]))
    }
}

/// The design at one reference: the trim, the augmented linearisation and its LQR.
#[derive(Debug, Clone, PartialEq)]
pub struct LqrDesignPoint {
    /// The controller's model trimmed at the reference (level flight).
    pub trim: TrimPoint,
    /// The trim respects the input and AoA limits; when it does not (the equilibrium needs
    /// more throttle than there is, say), the design is made at the equilibrium all the
    /// same, and the saturated commands hold the nearest they can.
    pub trim_within_limits: bool,
    /// The augmented state matrix `A_e` (7×7).
    pub a: SMatrix<f64, N_E, N_E>,
    /// The augmented input matrix `B_e` (7×2).
    pub b: SMatrix<f64, N_E, 2>,
    /// The gain K (2×7): `u = u₀ − K e`.
    pub k: SMatrix<f64, 2, N_E>,
    /// The Riccati solution P (7×7): `W = eᵀ P e`.
    pub p: SMatrix<f64, N_E, N_E>,
    /// The eigenvalues of `A_e − B_e K`, 1/s.
    pub closed_loop_eigenvalues: Vec<Complex>,
    /// The Riccati equation's relative residual.
    pub relative_residual: f64,
}

impl LqrDesignPoint {
    /// Trims `model` at (h₀ m, V₀ m/s), linearises it there (one dual-number evaluation)
    /// and solves the Riccati equation of the augmented system with `weights`.
    pub fn design(
        model: &DesignVehicle,
        weights: &LqrWeights,
        altitude_m: f64,
        speed_mps: f64,
    ) -> Result<LqrDesignPoint, DesignError> {
        weights.validate()?;
        model.check_operating_point(altitude_m, speed_mps)?;
        let law_error = |message: String| DesignError::Law { law: NAME, message };
        // An equilibrium beyond a limit (a model-error case whose drag the throttle cannot
        // hold) is still the point to linearise at: the commands then saturate there.
        let (t, trim_within_limits) =
            match trim(model, altitude_m, speed_mps, &TrimSettings::default()) {
                Ok(t) => (t, true),
                Err(TrimError::LimitViolated { point, .. }) => (*point, false),
                Err(e) => {
                    return Err(law_error(format!(
                        "no equilibrium of the controller's model at the reference \
                         ({altitude_m} m, {speed_mps} m/s) to design on: {e}"
                    )))
                }
            };
        let j = jacobians(model, &t.state(), &t.input(), &[]);
        let mut a = SMatrix::<f64, N_E, N_E>::zeros();
        let mut b = SMatrix::<f64, N_E, 2>::zeros();
        a.fixed_view_mut::<5, 5>(0, 0).copy_from(&j.a);
        b.fixed_view_mut::<5, 2>(0, 0).copy_from(&j.b);
        a[(5, 0)] = 1.0; // ż_h = h − h₀
        a[(6, 1)] = 1.0; // ż_V = V − V₀
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(
            weights.state_weight().as_slice(),
        ));
        let r = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(
            weights.input_weight().as_slice(),
        ));
        let da = DMatrix::from_column_slice(N_E, N_E, a.as_slice());
        let db = DMatrix::from_column_slice(N_E, 2, b.as_slice());
        let CareSolution {
            p,
            k,
            closed_loop_eigenvalues,
            relative_residual,
        } = solve_care(&da, &db, &q, &r).map_err(|e: AnalysisError| {
            law_error(format!(
                "no LQR gain at the reference ({altitude_m} m, {speed_mps} m/s): {e}"
            ))
        })?;
        Ok(LqrDesignPoint {
            trim: t,
            trim_within_limits,
            a,
            b,
            k: SMatrix::from_column_slice(k.as_slice()),
            p: SMatrix::from_column_slice(p.as_slice()),
            closed_loop_eigenvalues,
            relative_residual,
        })
    }
}

/// The gain-scheduled LQR with integral action (crate docs).
#[derive(Debug, Clone, PartialEq)]
pub struct LqrLaw {
    model: DesignVehicle,
    weights: LqrWeights,
    limits: InputLimits,
    reference: Reference,
    point: LqrDesignPoint,
    /// (z_h m·s, z_V m).
    integrals: [f64; 2],
}

impl LqrLaw {
    /// The LQR on `model` with `weights`, designed at the reference (h₀ m, V₀ m/s).
    pub fn new(
        model: DesignVehicle,
        weights: LqrWeights,
        altitude_m: f64,
        speed_mps: f64,
    ) -> Result<LqrLaw, DesignError> {
        let point = LqrDesignPoint::design(&model, &weights, altitude_m, speed_mps)?;
        let limits = model.limits();
        let reference = Reference::at_trim(&model, &point.trim);
        Ok(LqrLaw {
            model,
            weights,
            limits,
            reference,
            point,
            integrals: [0.0; 2],
        })
    }

    /// The design at the current reference and mass.
    pub fn design_point(&self) -> &LqrDesignPoint {
        &self.point
    }

    /// The weights.
    pub fn weights(&self) -> &LqrWeights {
        &self.weights
    }

    /// The controller's model.
    pub fn model(&self) -> &DesignVehicle {
        &self.model
    }

    /// The regulated state e at the measured `x` (unclipped), with the integrators.
    pub fn regulated_state(&self, x: &StateVector<f64>) -> SVector<f64, N_E> {
        let t = &self.point.trim;
        SVector::from([
            x[0] - t.altitude_m,
            x[1] - t.speed_mps,
            x[2],
            x[3] - t.alpha_rad,
            x[4],
            self.integrals[0],
            self.integrals[1],
        ])
    }

    fn clipped(&self, e: &SVector<f64, N_E>) -> (SVector<f64, N_E>, bool) {
        let mut c = *e;
        c[0] = e[0].clamp(-self.weights.altitude_clip_m, self.weights.altitude_clip_m);
        c[1] = e[1].clamp(-self.weights.speed_clip_mps, self.weights.speed_clip_mps);
        (c, c[0] != e[0] || c[1] != e[1])
    }
}

impl FlightLaw for LqrLaw {
    type Gain = f64;

    fn name(&self) -> &'static str {
        NAME
    }

    #[inline]
    fn control(&self, x: &StateVector<f64>, _u_held: &InputVector<f64>) -> ControlOutput {
        let e = self.regulated_state(x);
        let (ec, _) = self.clipped(&e);
        let du = self.point.k * ec;
        let t = &self.point.trim;
        let eta_command = t.eta - du[0];
        let delta_command_rad = t.delta_rad - du[1];
        let (el, eh) = self.limits.eta;
        let (dl, dh) = self.limits.delta_rad;
        let eta = eta_command.clamp(el, eh);
        let delta_rad = delta_command_rad.clamp(dl, dh);
        let alpha = x[3] - x[2];
        let (al, ah) = self.limits.alpha_rad;
        let saturations = Saturations {
            eta: eta != eta_command,
            alpha: !(al..=ah).contains(&alpha),
            pitch: false,
            delta: delta_rad != delta_command_rad,
        };
        ControlOutput {
            eta,
            delta_rad,
            eta_command,
            delta_command_rad,
            theta_c_rad: t.alpha_rad,
            theta_c_dot_rad_s: 0.0,
            q_c_rad_s: 0.0,
            q_c_dot_rad_s2: 0.0,
            gamma_d_rad: x[2],
            saturations,
        }
    }

    fn set_reference(&mut self, altitude_m: f64, speed_mps: f64) -> Result<(), DesignError> {
        self.point = LqrDesignPoint::design(&self.model, &self.weights, altitude_m, speed_mps)?;
        self.reference = Reference::at_trim(&self.model, &self.point.trim);
        self.integrals = [0.0; 2];
        Ok(())
    }

    fn set_mass(&mut self, mass_kg: f64) {
        self.model.set_mass(mass_kg);
        // The trim moves with the mass; a reference the lighter model cannot trim keeps
        // the design it has (the flight goes on with the last gain).
        if let Ok(point) = LqrDesignPoint::design(
            &self.model,
            &self.weights,
            self.reference.altitude_m,
            self.reference.speed_mps,
        ) {
            self.point = point;
            self.reference = Reference::at_trim(&self.model, &self.point.trim);
        }
    }

    fn reference(&self) -> &Reference {
        &self.reference
    }

    fn limits(&self) -> &InputLimits {
        &self.limits
    }

    fn speed_of_sound_mps(&self) -> f64 {
        self.model.environment.speed_of_sound_mps
    }

    fn lyapunov_values(&self, x: &StateVector<f64>, _out: &ControlOutput) -> [f64; 3] {
        let e = self.regulated_state(x);
        let w = (e.transpose() * self.point.p * e)[(0, 0)];
        [w; 3]
    }

    fn lyapunov_labels(&self) -> [&'static str; 3] {
        ["", "", "W = eᵀPe [s]"]
    }

    /// `Ẇ = 2 ėᵀPe` with `ė = (ẋ, ż)`, `ż` the integrators' rate in [`FlightLaw::advance`]
    /// (zero while it holds them), from one evaluation of W on `Dual64` in that direction.
    fn lyapunov_rate(
        &self,
        x: &StateVector<f64>,
        xdot: &StateVector<f64>,
        out: &ControlOutput,
    ) -> Option<f64> {
        let e = self.regulated_state(x);
        let (_, clipped) = self.clipped(&e);
        let running = !(out.saturations.any() || clipped);
        let z_rate = if running { [e[0], e[1]] } else { [0.0; 2] };
        let edot = [
            xdot[0], xdot[1], xdot[2], xdot[3], xdot[4], z_rate[0], z_rate[1],
        ];
        let ed: SVector<num_dual::Dual64, N_E> =
            SVector::from_fn(|i, _| num_dual::Dual64::new(e[i], edot[i]));
        let p = self.point.p.map(num_dual::Dual64::from);
        Some((ed.transpose() * p * ed)[(0, 0)].eps)
    }

    fn advance(&mut self, x: &StateVector<f64>, out: &ControlOutput, dt_s: f64) {
        // Conditional integration (crate docs).
        let (_, clipped) = self.clipped(&self.regulated_state(x));
        if !(out.saturations.any() || clipped) {
            self.integrals[0] += dt_s * (x[0] - self.point.trim.altitude_m);
            self.integrals[1] += dt_s * (x[1] - self.point.trim.speed_mps);
        }
    }

    fn state_names(&self) -> &'static [&'static str] {
        &INTEGRATOR_NAMES
    }

    fn states(&self) -> &[f64] {
        &self.integrals
    }
}

/// The recipe of a flight's LQR ([`LawDesign`]): the controller's model scaled by the
/// flight's model-error case, at the scenario's start mass, designed at its first
/// reference.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LqrDesign {
    /// The weights.
    pub weights: LqrWeights,
}

impl LawDesign for LqrDesign {
    type Law = LqrLaw;

    fn build(
        &self,
        params: &VehicleParams,
        scenario: &Scenario,
        case: &ModelScaling,
    ) -> Result<LqrLaw, AnalysisError> {
        let model = DesignVehicle::with_scaling(params, scenario.start.mass_kg, case)?;
        let r0 = &scenario.references[0];
        let v0 = r0.mach * params.environment.speed_of_sound_mps;
        Ok(LqrLaw::new(model, self.weights, r0.altitude_m, v0)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use waverider_analysis::flight::{simulate, SimulationSettings};
    use waverider_analysis::integrate::rk4_step;
    use waverider_model::TruthVehicle;

    fn at_24km_mach5() -> (DesignVehicle, LqrLaw) {
        let params = VehicleParams::default_vehicle();
        let model = DesignVehicle::new(&params, 5000.0).unwrap();
        let law = LqrLaw::new(model.clone(), LqrWeights::default(), 24_000.0, 1500.0).unwrap();
        (model, law)
    }

    /// The augmented A and B equal a central finite-difference Jacobian of the model's
    /// vector field at the trim (the design reads them off one dual evaluation), the
    /// Riccati residual is at rounding level, the closed loop is stable, and K = R⁻¹BᵀP.
    #[test]
    fn design_point_is_the_lqr_of_the_finite_difference_linearisation() {
        let (model, law) = at_24km_mach5();
        let d = law.design_point();
        assert!(d.relative_residual < 1e-12, "{}", d.relative_residual);
        assert!(d.closed_loop_eigenvalues.iter().all(|e| e.re < 0.0));
        let (x0, u0) = (d.trim.state(), d.trim.input());
        let steps = [1e-2, 1.0, 1e-6, 1e-6, 1e-6];
        for j in 0..5 {
            let mut xp = x0;
            let mut xm = x0;
            xp[j] += steps[j];
            xm[j] -= steps[j];
            let fd = (model.derivatives(&xp, &u0) - model.derivatives(&xm, &u0)) / (2.0 * steps[j]);
            for i in 0..5 {
                let scale = fd[i].abs().max(d.a[(i, j)].abs()).max(1e-9);
                assert!(
                    (fd[i] - d.a[(i, j)]).abs() < 1e-5 * scale + 1e-12,
                    "A[{i},{j}] {} vs fd {}",
                    d.a[(i, j)],
                    fd[i]
                );
            }
        }
        for j in 0..2 {
            let (mut up, mut um) = (u0, u0);
            up[j] += 1e-6;
            um[j] -= 1e-6;
            let fd = (model.derivatives(&x0, &up) - model.derivatives(&x0, &um)) / 2e-6;
            for i in 0..5 {
                let scale = fd[i].abs().max(d.b[(i, j)].abs()).max(1e-9);
                assert!((fd[i] - d.b[(i, j)]).abs() < 1e-5 * scale, "B[{i},{j}]");
            }
        }
        assert_eq!((d.a[(5, 0)], d.a[(6, 1)]), (1.0, 1.0));
        let r = SMatrix::<f64, 2, 2>::from_diagonal(&law.weights().input_weight());
        let k = r.try_inverse().unwrap() * d.b.transpose() * d.p;
        assert!((k - d.k).norm() < 1e-10 * d.k.norm());
    }

    /// At the trim of its own model, with the integrators at zero, the law commands the trim
    /// inputs back and W = 0; W is positive away from it (P ≻ 0).
    #[test]
    fn at_the_trim_the_law_commands_the_trim_and_w_vanishes() {
        let (_, law) = at_24km_mach5();
        let t = law.design_point().trim;
        let out = law.control(&t.state(), &t.input());
        assert!((out.eta - t.eta).abs() < 1e-15 && (out.delta_rad - t.delta_rad).abs() < 1e-15);
        assert_eq!(law.lyapunov_values(&t.state(), &out), [0.0; 3]);
        let mut x = t.state();
        x[0] += 5.0;
        assert!(law.lyapunov_values(&x, &out)[2] > 0.0);
        assert!(law.design_point().p.symmetric_eigenvalues().min() > 0.0);
    }

    /// Near the trim the flight is the linear loop: along a flight on the controller's own
    /// model from a 5 m, 1 m/s offset, the rate of W (a finite difference of the recorded W)
    /// matches −eᵀ(Q + KᵀRK)e of the linear design to a few per cent, and W decays.
    #[test]
    fn near_the_trim_w_decreases_at_the_rate_of_the_linear_design() {
        let (model, law) = at_24km_mach5();
        let d = law.design_point().clone();
        let mut x = d.trim.state();
        x[0] += 5.0;
        x[1] += 1.0;
        let q = SMatrix::<f64, N_E, N_E>::from_diagonal(&law.weights().state_weight());
        let r = SMatrix::<f64, 2, 2>::from_diagonal(&law.weights().input_weight());
        let m = q + d.k.transpose() * r * d.k;
        // Fly by hand on the design model (RK4 at the law's 0.01 s hold), mass held.
        let mut law = law;
        let (dt, mut w_prev, mut e_prev) = (0.01, f64::NAN, SVector::<f64, N_E>::zeros());
        let mut compared = 0;
        for k in 0..2000 {
            let out = law.control(&x, &d.trim.input());
            let u = SVector::from([out.eta, out.delta_rad]);
            let w = law.lyapunov_values(&x, &out)[2];
            let e = law.regulated_state(&x);
            if k > 0 && k % 100 == 0 {
                let rate = (w - w_prev) / dt;
                let em = (e + e_prev) * 0.5;
                let expected = -(em.transpose() * m * em)[(0, 0)];
                assert!(
                    (rate - expected).abs() < 0.05 * expected.abs(),
                    "t = {} s: dW/dt {rate} vs {expected}",
                    k as f64 * dt
                );
                compared += 1;
            }
            assert!(!out.saturations.any());
            w_prev = w;
            e_prev = e;
            law.advance(&x, &out, dt);
            x = rk4_step(
                &mut |_, x: &StateVector<f64>| model.derivatives(x, &u),
                0.0,
                &x,
                dt,
            );
        }
        assert!(compared >= 19);
    }

    /// The LQR flies the paper's cruise (five 1000-s segments, 20 km Mach 4 → 30 km Mach 8)
    /// on the truth plant, whose tables, inlet and thrust moment its design model does not
    /// know: its integral action removes the steady error of every segment the throttle
    /// can hold (the first four end within 1 m and 1e-4 Mach; the paper's law, without
    /// integral action, leaves tens to hundreds of metres there), and the last, where
    /// the throttle saturates at Mach 8, still ends within 10 m.
    #[test]
    fn integral_action_removes_the_truth_plants_steady_errors_in_the_paper_cruise() {
        let params = VehicleParams::default_vehicle();
        let sc = Scenario::load("paper-cruise", &params).unwrap();
        let case = sc.case("nominal").unwrap();
        let law = LqrDesign::default().build(&params, &sc, &case).unwrap();
        let plant = TruthVehicle::new(&params, sc.start.mass_kg).unwrap();
        let settings = SimulationSettings {
            record: false,
            ..SimulationSettings::default()
        };
        let r = simulate(&plant, law, &sc, "nominal", &settings, |_| {}).unwrap();
        let s = &r.summary;
        assert!(s.completed, "{s:?}");
        assert_eq!(s.segments.len(), 5);
        for seg in &s.segments[..4] {
            assert!(seg.final_altitude_error_m.abs() < 1.0, "{seg:?}");
            assert!(seg.final_mach_error.abs() < 1e-4, "{seg:?}");
        }
        assert!(s.segments[4].final_altitude_error_m.abs() < 10.0);
        assert_eq!(s.law, NAME);
    }

    #[test]
    fn bad_weights_and_unknown_keys_are_named() {
        let e = LqrWeights::from_gains_toml("law = \"lqr\"\n[lqr]\naltitude_m = -1.0\n", "g.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("lqr.altitude_m") && e.contains("-1"), "{e}");
        let e = LqrWeights::from_gains_toml("[lqr]\naltitud_m = 1.0\n", "g.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("altitud_m") && e.contains("g.toml"), "{e}");
        let w = LqrWeights::from_gains_toml("[lqr]\nspeed_mps = 3.0\n", "g.toml").unwrap();
        assert_eq!(w.speed_mps, 3.0);
        assert_eq!(w.altitude_m, LqrWeights::default().altitude_m);
    }
}
