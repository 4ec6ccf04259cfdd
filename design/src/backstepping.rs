//! Backstepping (33)–(40): the pitch-rate command and the elevator.
//!
//! ```text
//! q_c    = θ̇_c − g ρ(h) φ(V) sin γ / c_θ − sat(k_θ (θ − θ_c), −q̄, q̄)                (37)
//! q̇_des  = q̇_c − (c_θ/c_q)(θ − θ_c) − k_q (q − q_c)
//! δ      = sat((J q̇_des / (q̄ S_ref l_ref) − C_m0(α, q)) / C_mδ, δ_min, δ_max)        (40)
//! ```
//!
//! θ̇_c and q̇_c are Lie derivatives along the feedback form (15) with the inputs held at their
//! last values: θ̇_c from `Dual<D>` at `x + ε f(x, u)` inside the generic [`ControlLaw::virtual_controls`],
//! q̇_c from evaluating that whole function once more on `Dual64` at `x + ε f(x, u)` — nested
//! dual numbers give the second-order Lie derivative of θ_c exactly.

use crate::law::ControlLaw;
use crate::scalar::{certainly_above, certainly_below, sat_gain, sat_with, GainScalar, WithGains};
use nalgebra::SVector;
use num_dual::{Dual, DualNum};
use serde::{Deserialize, Serialize};
use waverider_model::aero::{design_static_moment_coefficient, pitch_damping_coefficient};
use waverider_model::plant::{DELTA, GAMMA, Q, THETA, V};
use waverider_model::{InputVector, StateVector};

/// The virtual controls at a state, generic over the scalar.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VirtualControls<D> {
    /// θ_c (32a, 32c), rad.
    pub theta_c: D,
    /// θ̇_c = L_f θ_c, rad/s.
    pub theta_c_dot: D,
    /// q_c (37), rad/s.
    pub q_c: D,
    /// ρ(h) at the state, kg/m³ (computed on the way, reused by the caller).
    pub density: D,
    /// φ(V) at the state (computed on the way).
    pub phi: D,
    /// The AoA saturation of θ_c is active.
    pub alpha_saturated: bool,
    /// The saturation of k_θ(θ − θ_c) is active.
    pub pitch_saturated: bool,
}

/// Which saturations were active in one control computation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Saturations {
    /// Throttle at a limit.
    pub eta: bool,
    /// Attitude command limited by the AoA bounds.
    pub alpha: bool,
    /// k_θ(θ − θ_c) saturated at ±q̄.
    pub pitch: bool,
    /// Elevator at a limit.
    pub delta: bool,
}

impl Saturations {
    /// Any saturation active.
    pub fn any(&self) -> bool {
        self.eta || self.alpha || self.pitch || self.delta
    }
}

/// Everything one control computation produces (on the scalar of the gains, `f64` by
/// default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ControlOutput<S = f64> {
    /// Throttle to apply.
    pub eta: S,
    /// Elevator to apply, rad.
    pub delta_rad: S,
    /// Throttle command before saturation.
    pub eta_command: S,
    /// Elevator command before saturation, rad.
    pub delta_command_rad: S,
    /// θ_c, rad.
    pub theta_c_rad: S,
    /// θ̇_c, rad/s.
    pub theta_c_dot_rad_s: S,
    /// q_c, rad/s.
    pub q_c_rad_s: S,
    /// q̇_c, rad/s².
    pub q_c_dot_rad_s2: S,
    /// γ_D, rad.
    pub gamma_d_rad: S,
    /// Active saturations.
    pub saturations: Saturations,
}

impl<G: GainScalar> ControlLaw<G> {
    /// θ_c, θ̇_c and q_c at `x` (D coordinates) with inputs `u` held, generic over the scalar.
    #[inline]
    pub fn virtual_controls<D: WithGains<G>>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
    ) -> VirtualControls<D>
    where
        Dual<D>: WithGains<G>,
    {
        self.virtual_controls_with(x, u, |e| e)
    }

    /// [`Self::virtual_controls`] with the attitude error `θ − θ_c` passed through `error`
    /// before the pitch term of (37) uses it: a caller that built `x` from a known error
    /// replaces the recomputed difference (on intervals, twice as wide as θ_c) by it.
    #[inline]
    pub fn virtual_controls_with<D: WithGains<G>>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
        error: impl Fn(D) -> D,
    ) -> VirtualControls<D>
    where
        Dual<D>: WithGains<G>,
    {
        let terms = self.model.feedback_form_terms(x, u);
        let f = self.corrected_flow(terms.xdot, x, terms.density, terms.phi);
        let xd: StateVector<Dual<D>> = SVector::from_fn(|i, _| Dual::new(x[i], f[i]));
        let (tc, alpha_saturated) = self.theta_c(&xd);
        let (theta_c, theta_c_dot) = (tc.re, tc.eps);
        let g = self.model.environment.gravity_mps2;
        // g ρ(h) φ(V) sin γ / c_θ
        let coupling =
            (terms.density * terms.phi * terms.sin_gamma).mul_gain(G::from(g) / self.gains.c_theta);
        let pitch = error(x[THETA] - theta_c).mul_gain(self.gains.k_theta_per_s);
        let q_bar = self.q_bar_rad_s.re();
        let pitch_saturated = certainly_above(&pitch, q_bar) || certainly_below(&pitch, -q_bar);
        let q_c = theta_c_dot - coupling - sat_gain(pitch, self.q_bar_rad_s);
        VirtualControls {
            theta_c,
            theta_c_dot,
            q_c,
            density: terms.density,
            phi: terms.phi,
            alpha_saturated,
            pitch_saturated,
        }
    }

    /// `[W₀, W₁, W₂]` at the measured state `x_cm`, reusing the virtual controls of `out`
    /// (the control computed at that state): `W₁ = W₀ + (c_θ/2)(θ − θ_c)²`,
    /// `W₂ = W₁ + (c_q/2)(q − q_c)²`.
    pub fn lyapunov_values(&self, x_cm: &StateVector<G>, out: &ControlOutput<G>) -> [G; 3] {
        let x = self.to_feedback_coordinates(x_cm);
        let w0 = self.w0(&x);
        let e_theta = x[THETA] - out.theta_c_rad;
        let e_q = x[Q] - out.q_c_rad_s;
        let w1 = w0 + self.gains.c_theta * 0.5 * e_theta * e_theta;
        [w0, w1, w1 + self.gains.c_q * 0.5 * e_q * e_q]
    }

    /// One control computation from the measured centre-of-mass state `x_cm` and the inputs
    /// applied during the last step `u_held` (used inside the Lie derivatives and for η_bal).
    ///
    /// Generic over the evaluation scalar `D` (the flights use `D = G`; the interval
    /// certificate evaluates it on interval boxes).
    pub fn control<D: WithGains<G>>(
        &self,
        x_cm: &StateVector<D>,
        u_held: &InputVector<D>,
    ) -> ControlOutput<D>
    where
        Dual<D>: WithGains<G>,
        Dual<Dual<D>>: WithGains<G>,
    {
        let x = self.to_feedback_coordinates(x_cm);
        let terms = self.model.feedback_form_terms(&x, u_held);
        let f = self.corrected_flow(terms.xdot, &x, terms.density, terms.phi);
        let xd: StateVector<Dual<D>> = SVector::from_fn(|i, _| Dual::new(x[i], f[i]));
        let ud = u_held.map(Dual::from_re);
        let vc = self.virtual_controls(&xd, &ud);
        let theta_c = vc.theta_c.re;
        let q_c = vc.q_c.re;
        let q_c_dot = vc.q_c.eps;
        let k = &self.gains;
        let e_theta = x[THETA] - theta_c;
        let e_q = x[Q] - q_c;
        let q_dot_des = q_c_dot - e_theta.mul_gain(k.c_theta / k.c_q) - e_q.mul_gain(k.k_q_per_s);
        // (I3): the corrected model's q̇ is the design model's plus r̂.
        let q_dot_des = match &self.correction {
            Some(c) => q_dot_des - D::gain(c.pitch_acceleration_rad_s2),
            None => q_dot_des,
        };

        let m = &self.model;
        let alpha = x[THETA] - x[GAMMA];
        let (rho, phi) = (vc.density.re, vc.phi.re);
        let qbar = rho * 0.5 * x[V] * x[V];
        let cm0 = design_static_moment_coefficient(m.aero(), alpha, D::zero())
            + pitch_damping_coefficient(
                m.aero().cm_q,
                x[Q],
                x[V].recip(),
                m.geometry().reference_length_m,
            );
        let delta_command = (q_dot_des * m.pitch_inertia()
            / (qbar * m.geometry().reference_area_m2 * m.geometry().reference_length_m)
            - cm0)
            / m.aero().cm_delta;
        let (dlo, dhi) = self.limits.delta_rad;
        let delta = clamp(delta_command, dlo, dhi);

        let eta_command = self.eta_c_at(&x, u_held[DELTA], rho, phi);
        let (elo, ehi) = self.limits.eta;
        let eta = clamp(eta_command, elo, ehi);

        ControlOutput {
            eta,
            delta_rad: delta,
            eta_command,
            delta_command_rad: delta_command,
            theta_c_rad: theta_c,
            theta_c_dot_rad_s: vc.theta_c_dot.re,
            q_c_rad_s: q_c,
            q_c_dot_rad_s2: q_c_dot,
            gamma_d_rad: x[GAMMA],
            saturations: Saturations {
                eta: certainly_below(&eta_command, elo) || certainly_above(&eta_command, ehi),
                alpha: vc.alpha_saturated,
                pitch: vc.pitch_saturated,
                delta: certainly_below(&delta_command, dlo) || certainly_above(&delta_command, dhi),
            },
        }
    }
}

/// `x` clamped to `[lo, hi]` by its real part (`f64::clamp` for `f64`: NaN stays NaN).
#[inline]
fn clamp<S: DualNum<Primitive = f64> + Copy + waverider_interval::Piecewise>(
    x: S,
    lo: f64,
    hi: f64,
) -> S {
    sat_with(x, lo, hi, || S::from(lo), || S::from(hi))
}
