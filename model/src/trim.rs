//! Trim of the full model (11): at `(h, V, γ = 0, q = 0)` solve `V̇ = γ̇ = q̇ = 0` for
//! `(α, η, δ)` (θ = α since γ = 0).
//!
//! Newton's method with the exact 3×3 Jacobian from dual numbers (`DualSVec64<3>`) and a
//! backtracking line search on the row-equilibrated residual norm. The solution is then
//! checked against the limits — a trim that needs η > 1 or an elevator beyond its travel is
//! refused with the violated limit, never clamped.

use crate::error::ModelError;
use crate::plant::{InputVector, Plant, StateVector, GAMMA, Q, V};
use nalgebra::{Matrix3, SVector, Vector3};
use num_dual::{jacobian, DualNum, DualSVec64};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Newton settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrimSettings {
    /// Converged when `‖(V̇, γ̇, q̇)‖₂` (SI) falls below this (default 1e-11).
    pub tolerance: f64,
    /// Iteration limit (default 60).
    pub max_iterations: usize,
}

impl Default for TrimSettings {
    fn default() -> Self {
        TrimSettings {
            tolerance: 1e-11,
            max_iterations: 60,
        }
    }
}

/// A converged equilibrium.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrimPoint {
    /// Altitude h, m.
    pub altitude_m: f64,
    /// Speed V, m/s.
    pub speed_mps: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Angle of attack α (= θ at γ = 0), rad.
    pub alpha_rad: f64,
    /// Throttle η.
    pub eta: f64,
    /// Elevator δ, rad.
    pub delta_rad: f64,
    /// `‖(V̇, γ̇, q̇)‖₂` at the solution (m/s², rad/s, rad/s² mixed, SI).
    pub residual_norm: f64,
    /// Newton iterations used.
    pub iterations: usize,
}

impl TrimPoint {
    /// The trimmed state `(h, V, 0, α, 0)`.
    pub fn state(&self) -> StateVector<f64> {
        SVector::from([self.altitude_m, self.speed_mps, 0.0, self.alpha_rad, 0.0])
    }

    /// The trim inputs `(η, δ)`.
    pub fn input(&self) -> InputVector<f64> {
        SVector::from([self.eta, self.delta_rad])
    }
}

/// One violated limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LimitViolation {
    /// Name of the quantity with its unit (`alpha_deg`, `delta_deg`, `eta`).
    pub name: String,
    /// Value needed by the equilibrium.
    pub value: f64,
    /// Lowest allowed value.
    pub min: f64,
    /// Highest allowed value.
    pub max: f64,
}

impl std::fmt::Display for LimitViolation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.value > self.max {
            write!(
                f,
                "{} = {:.4} exceeds its maximum {}",
                self.name, self.value, self.max
            )
        } else {
            write!(
                f,
                "{} = {:.4} is below its minimum {}",
                self.name, self.value, self.min
            )
        }
    }
}

/// Why a trim was not produced.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrimError {
    /// The request itself is invalid (outside the envelope, NaN, bad mass).
    #[error(transparent)]
    Request(#[from] ModelError),
    /// Newton did not converge.
    #[error("trim did not converge at altitude {altitude_m} m, speed {speed_mps} m/s after {iterations} iterations: last residual {residual_norm:.3e} (alpha {alpha_rad:.5} rad, eta {eta:.5}, delta {delta_rad:.5} rad)")]
    NoConvergence {
        /// Altitude, m.
        altitude_m: f64,
        /// Speed, m/s.
        speed_mps: f64,
        /// Iterations done.
        iterations: usize,
        /// Last residual norm.
        residual_norm: f64,
        /// Last α iterate, rad.
        alpha_rad: f64,
        /// Last η iterate.
        eta: f64,
        /// Last δ iterate, rad.
        delta_rad: f64,
    },
    /// The equilibrium exists but needs a value beyond a limit.
    #[error("no feasible trim at altitude {} m, speed {} m/s, mass {} kg: {}", .point.altitude_m, .point.speed_mps, .point.mass_kg, join(.violations))]
    LimitViolated {
        /// Every violated limit.
        violations: Vec<LimitViolation>,
        /// The (infeasible) equilibrium, as evidence.
        point: Box<TrimPoint>,
    },
}

fn join(v: &[LimitViolation]) -> String {
    v.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join("; ")
}

/// Residual `(V̇, γ̇, q̇)` at `(h, V, 0, θ, 0)` with `z = (θ, η, δ)`.
fn residual<P: Plant, D: DualNum<Primitive = f64> + Copy>(
    plant: &P,
    altitude_m: f64,
    speed_mps: f64,
    z: &SVector<D, 3>,
) -> SVector<D, 3> {
    let x = SVector::from([
        D::from(altitude_m),
        D::from(speed_mps),
        D::zero(),
        z[0],
        D::zero(),
    ]);
    let u = SVector::from([z[1], z[2]]);
    let f = plant.derivatives(&x, &u);
    SVector::from([f[V], f[GAMMA], f[Q]])
}

/// Solves for the equilibrium without checking the limits (the manifold marks feasibility
/// itself). Use [`trim`] for a checked trim.
pub fn solve_equilibrium<P: Plant>(
    plant: &P,
    altitude_m: f64,
    speed_mps: f64,
    start: Option<[f64; 3]>,
    settings: &TrimSettings,
) -> Result<TrimPoint, TrimError> {
    plant.check_operating_point(altitude_m, speed_mps)?;
    let guess = plant.trim_guess(altitude_m, speed_mps);
    let mut z = Vector3::from(start.unwrap_or([guess.alpha_rad, guess.eta, guess.delta_rad]));
    let eval = |z: &Vector3<f64>| -> (Vector3<f64>, Matrix3<f64>) {
        jacobian(
            |zd: SVector<DualSVec64<3>, 3>| residual(plant, altitude_m, speed_mps, &zd),
            z,
        )
    };
    let (mut r, mut jac) = eval(&z);
    // Row equilibration from the first Jacobian: the merit function weighs V̇, γ̇, q̇ alike.
    let mut weight = Vector3::zeros();
    for i in 0..3 {
        let n = jac.row(i).norm();
        weight[i] = if n > 0.0 && n.is_finite() {
            1.0 / n
        } else {
            1.0
        };
    }
    let merit = |r: &Vector3<f64>| r.component_mul(&weight).norm();
    let fail = |iterations: usize, r: &Vector3<f64>, z: &Vector3<f64>| TrimError::NoConvergence {
        altitude_m,
        speed_mps,
        iterations,
        residual_norm: r.norm(),
        alpha_rad: z[0],
        eta: z[1],
        delta_rad: z[2],
    };
    let converged = |iterations: usize, r: &Vector3<f64>, z: &Vector3<f64>| TrimPoint {
        altitude_m,
        speed_mps,
        mass_kg: plant.mass_kg(),
        alpha_rad: z[0],
        eta: z[1],
        delta_rad: z[2],
        residual_norm: r.norm(),
        iterations,
    };
    for iteration in 0..=settings.max_iterations {
        if !r.iter().all(|v| v.is_finite()) {
            return Err(fail(iteration, &r, &z));
        }
        if r.norm() < settings.tolerance {
            return Ok(converged(iteration, &r, &z));
        }
        if iteration == settings.max_iterations {
            break;
        }
        let Some(step) = jac.lu().solve(&(-r)) else {
            return Err(fail(iteration, &r, &z));
        };
        // Backtracking (Armijo) on the equilibrated norm.
        let m0 = merit(&r);
        let mut lambda = 1.0;
        let mut accepted = None;
        while lambda > 1e-6 {
            let zn = z + step * lambda;
            let (rn, jn) = eval(&zn);
            if rn.iter().all(|v| v.is_finite()) && merit(&rn) <= (1.0 - 1e-4 * lambda) * m0 {
                accepted = Some((zn, rn, jn));
                break;
            }
            lambda *= 0.5;
        }
        match accepted {
            Some((zn, rn, jn)) => {
                z = zn;
                r = rn;
                jac = jn;
            }
            None => {
                // No decrease along the Newton direction: at rounding level this is
                // convergence if the residual is already tiny, otherwise a failure.
                if r.norm() < 1e3 * settings.tolerance {
                    return Ok(converged(iteration, &r, &z));
                }
                return Err(fail(iteration, &r, &z));
            }
        }
    }
    Err(fail(settings.max_iterations, &r, &z))
}

/// The limits a trim point violates (empty if feasible).
pub fn limit_violations<P: Plant>(plant: &P, point: &TrimPoint) -> Vec<LimitViolation> {
    let l = plant.limits();
    let mut out = Vec::new();
    let mut check = |name: &str, value: f64, (min, max): (f64, f64)| {
        // Tolerate rounding at the boundary.
        let tol = 1e-12 * (1.0 + max.abs().max(min.abs()));
        if value > max + tol || value < min - tol {
            out.push(LimitViolation {
                name: name.into(),
                value,
                min,
                max,
            });
        }
    };
    check(
        "alpha_deg",
        point.alpha_rad.to_degrees(),
        (l.alpha_rad.0.to_degrees(), l.alpha_rad.1.to_degrees()),
    );
    check(
        "delta_deg",
        point.delta_rad.to_degrees(),
        (l.delta_rad.0.to_degrees(), l.delta_rad.1.to_degrees()),
    );
    check("eta", point.eta, l.eta);
    out
}

/// Trims the plant at `(h, V)` and checks the limits.
///
/// ```
/// use waverider_model::{trim, DesignVehicle, TrimSettings, VehicleParams};
/// let p = VehicleParams::default_vehicle();
/// let v = DesignVehicle::new(&p, 5000.0).unwrap();
/// let t = trim(&v, 20_000.0, 1200.0, &TrimSettings::default()).unwrap();
/// assert!(t.residual_norm < 1e-10);
/// assert!(t.alpha_rad.to_degrees() > 1.0 && t.alpha_rad.to_degrees() < 7.5);
/// ```
pub fn trim<P: Plant>(
    plant: &P,
    altitude_m: f64,
    speed_mps: f64,
    settings: &TrimSettings,
) -> Result<TrimPoint, TrimError> {
    let point = solve_equilibrium(plant, altitude_m, speed_mps, None, settings)?;
    let violations = limit_violations(plant, &point);
    if violations.is_empty() {
        Ok(point)
    } else {
        Err(TrimError::LimitViolated {
            violations,
            point: Box::new(point),
        })
    }
}
