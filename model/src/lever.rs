//! The reduction point D and its lever (12)–(14).
//!
//! Point D lies a distance `l_e` ahead of the centre of mass on the body axis. Its path angle
//! is `γ_D = γ + l_e q / V` and `m V γ̇_D = L − m g cos γ + m l_e q̇`. Choosing
//!
//! ```text
//! l_e = −J (∂L/∂δ) / (m ∂M_y/∂δ) = −(J/(m l_ref)) (∂C_L/∂δ)/(∂C_m/∂δ) S(V)      (14)
//! ```
//!
//! cancels δ from `γ̇_D`. The two partials come from one dual-number evaluation of the forces
//! at the trim point, so the same code works on the affine design model and on table lookup.

use crate::plant::{ForceMoment, InputVector, StateVector, DELTA, GAMMA, Q, V};
use num_dual::Dual64;
use serde::{Deserialize, Serialize};

/// The lever and the evidence that it cancels the elevator's effect on `γ̇_D`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LeverReport {
    /// `l_e`, m (positive = ahead of the centre of mass).
    pub lever_m: f64,
    /// `∂L/∂δ`, N/rad.
    pub dlift_ddelta_n_per_rad: f64,
    /// `∂M_y/∂δ`, N·m/rad.
    pub dmoment_ddelta_nm_per_rad: f64,
    /// `∂C_L/∂δ` in the paper's convention (`L = q̄ S_ref S(V) C_L`), 1/rad, if the vehicle
    /// defines reference scales.
    pub cl_delta_per_rad: Option<f64>,
    /// `∂C_m/∂δ` (`M_y = q̄ S_ref l_ref C_m`), 1/rad, if defined.
    pub cm_delta_per_rad: Option<f64>,
    /// `∂γ̇/∂δ` of the centre of mass, 1/s per rad (the non-minimum-phase path).
    pub dgamma_dot_ddelta: f64,
    /// `∂γ̇_D/∂δ` of point D with this lever, 1/s per rad (zero to rounding).
    pub dgamma_d_dot_ddelta: f64,
}

/// Computes the lever at `(x, u)` (normally a trim point) with the partials from dual numbers.
pub fn lever_at<P: ForceMoment>(
    plant: &P,
    x: &StateVector<f64>,
    u: &InputVector<f64>,
) -> LeverReport {
    let xd = x.map(Dual64::from);
    let mut ud = u.map(Dual64::from);
    ud[DELTA].eps = 1.0;
    let f = plant.forces(&xd, &ud);
    let dl = f.lift_n.eps;
    let dm = f.pitching_moment_nm.eps;
    let lever = -plant.pitch_inertia_kg_m2() * dl / (plant.mass_kg() * dm);
    let xdot = plant.derivatives(&xd, &ud);
    // γ_D = γ + l_e q / V  ⇒  γ̇_D = γ̇ + l_e (q̇ V − q V̇) / V².
    let v = xd[V];
    let gamma_d_dot = xdot[GAMMA] + (xdot[Q] * v - xd[Q] * xdot[V]) * lever / (v * v);
    let scales = plant.coefficient_scales(x[0], x[1]);
    LeverReport {
        lever_m: lever,
        dlift_ddelta_n_per_rad: dl,
        dmoment_ddelta_nm_per_rad: dm,
        cl_delta_per_rad: scales.map(|s| dl / s.force_n),
        cm_delta_per_rad: scales.map(|s| dm / s.moment_nm),
        dgamma_dot_ddelta: xdot[GAMMA].eps,
        dgamma_d_dot_ddelta: gamma_d_dot.eps,
    }
}
