//! The control-oriented (reduced) model of the design vehicle: effective lift, zero-lift
//! angle, the trim relation (16) and the feedback (lower-triangular) form (15).
//!
//! After the change to point D the lift acting on D is affine in α:
//!
//! ```text
//! C_Lα,eff = C_Lα − C_Lδ C_mα / C_mδ,     C_L0,eff = C_L0 − C_Lδ C_m00 / C_mδ
//! α_L0 = −C_L0,eff / C_Lα,eff,  ᾱ = α − α_L0
//! φ(V) = V² S_ref S(V) C_Lα,eff / (2m),     L_D/m = ρ(h) ᾱ φ(V)
//! trim relation:  ρ(h₀) φ(V₀) ᾱ₀ = g
//! ```

use crate::aero::{
    design_drag_coefficient, design_static_moment_coefficient, pitch_damping_coefficient,
};
use crate::plant::{InputVector, StateVector, DELTA, ETA, GAMMA, H, Q, THETA, V};
use crate::propulsion::design_thrust_per_density;
use crate::vehicle::DesignVehicle;
use crate::Plant;
use nalgebra::SVector;
use num_dual::DualNum;
use serde::{Deserialize, Serialize};

/// Effective coefficients of the reduced model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EffectiveLift {
    /// `C_Lα,eff = C_Lα − C_Lδ C_mα / C_mδ`, 1/rad.
    pub cl_alpha_eff: f64,
    /// `C_L0,eff = C_L0 − C_Lδ C_m00 / C_mδ`.
    pub cl0_eff: f64,
    /// Zero-lift angle `α_L0 = −C_L0,eff / C_Lα,eff`, rad.
    pub alpha_l0_rad: f64,
}

impl DesignVehicle {
    /// Closed-form lever (14) `l_e(V) = −(J/(m l_ref)) (C_Lδ/C_mδ) S(V)`, m.
    #[inline]
    pub fn lever_closed_form<D: DualNum<Primitive = f64> + Copy>(&self, speed_mps: D) -> D {
        let a = self.aero();
        self.environment.similitude(speed_mps)
            * (-self.pitch_inertia() / (self.mass_kg() * self.geometry().reference_length_m)
                * a.cl_delta
                / a.cm_delta)
    }

    /// Body-axis trim AoA from the trim relation: `α₀ = α_L0 + g / (ρ(h₀) φ(V₀))`, rad.
    pub fn trim_relation_alpha<D: DualNum<Primitive = f64> + Copy>(
        &self,
        altitude_m: D,
        speed_mps: D,
    ) -> D {
        (self.environment.density(altitude_m) * self.phi(speed_mps)).recip()
            * self.environment.gravity_mps2
            + self.effective_lift().alpha_l0_rad
    }

    /// Balancing throttle (24) `η_bal = C_D(α,δ) S_ref S(V) V² / (2 Φ(α))`.
    #[inline]
    pub fn balancing_throttle<D: DualNum<Primitive = f64> + Copy>(
        &self,
        speed_mps: D,
        alpha: D,
        delta: D,
    ) -> D {
        design_drag_coefficient(self.aero(), alpha, delta)
            * self.environment.similitude(speed_mps)
            * speed_mps
            * speed_mps
            * (0.5 * self.geometry().reference_area_m2)
            / design_thrust_per_density(self.propulsion(), alpha)
    }

    /// The feedback form (15) on `x = (h, V, γ_D, θ, q)` with `α = θ − γ_D`:
    ///
    /// ```text
    /// ḣ = V sin γ,  V̇ = e − g sin γ,  γ̇ = (ρ(h)(θ − γ − α_L0) φ(V) − g cos γ)/V,
    /// θ̇ = q,  J q̇ = q̄ S_ref l_ref C_m(α, δ, q),   e = (ρ(h) Φ(α)/m)(η − η_bal)
    /// ```
    #[inline]
    pub fn feedback_form<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
    ) -> StateVector<D> {
        self.feedback_form_terms(x, u).xdot
    }

    /// [`DesignVehicle::feedback_form`] together with the intermediate terms a controller
    /// reuses (`ρ(h)`, `φ(V)`, `sin γ`), so that each is computed once per scalar type.
    #[inline]
    pub fn feedback_form_terms<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
    ) -> FeedbackTerms<D> {
        let env = &self.environment;
        let g = env.gravity_mps2;
        let (h, v, gamma, theta, q) = (x[H], x[V], x[GAMMA], x[THETA], x[Q]);
        let alpha = theta - gamma;
        let rho = env.density(h);
        let phi = self.phi(v);
        let (sg, cg) = gamma.sin_cos();
        let e = self.propulsive_balance_at_density(rho, v, alpha, u[ETA], u[DELTA]);
        let lift_d = rho * (alpha - self.effective_lift().alpha_l0_rad) * phi;
        let inv_v = v.recip();
        let cm = design_static_moment_coefficient(self.aero(), alpha, u[DELTA])
            + pitch_damping_coefficient(
                self.aero().cm_q,
                q,
                inv_v,
                self.geometry().reference_length_m,
            );
        let qbar = rho * v * v * 0.5;
        let geo = self.geometry();
        FeedbackTerms {
            xdot: SVector::from([
                v * sg,
                e - sg * g,
                (lift_d - cg * g) * inv_v,
                q,
                qbar * cm * (geo.reference_area_m2 * geo.reference_length_m / self.pitch_inertia()),
            ]),
            density: rho,
            phi,
            sin_gamma: sg,
        }
    }

    /// Propulsive balance `e = (T − D)/m = (ρ Φ(α)/m)(η − η_bal)`, m/s².
    #[inline]
    pub fn propulsive_balance<D: DualNum<Primitive = f64> + Copy>(
        &self,
        altitude_m: D,
        speed_mps: D,
        alpha: D,
        eta: D,
        delta: D,
    ) -> D {
        let rho = self.environment.density(altitude_m);
        self.propulsive_balance_at_density(rho, speed_mps, alpha, eta, delta)
    }

    /// [`DesignVehicle::propulsive_balance`] with the density `ρ(h)` already known.
    #[inline]
    pub fn propulsive_balance_at_density<D: DualNum<Primitive = f64> + Copy>(
        &self,
        density: D,
        speed_mps: D,
        alpha: D,
        eta: D,
        delta: D,
    ) -> D {
        density * design_thrust_per_density(self.propulsion(), alpha) / self.mass_kg()
            * (eta - self.balancing_throttle(speed_mps, alpha, delta))
    }
}

/// The feedback form's vector field and the terms computed on the way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeedbackTerms<D> {
    /// `(ḣ, V̇, γ̇_D, θ̇, q̇)` of (15).
    pub xdot: StateVector<D>,
    /// `ρ(h)`, kg/m³.
    pub density: D,
    /// `φ(V)`.
    pub phi: D,
    /// `sin γ_D`.
    pub sin_gamma: D,
}
