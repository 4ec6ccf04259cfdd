//! The public plant traits: what a vehicle must provide for trim, linearisation and the lever.
//!
//! The generic layer is the longitudinal vector field `ẋ = f(x, u)` on the state
//! `x = (h, V, γ, θ, q)` (m, m/s, rad, rad, rad/s) and the inputs `u = (η, δ)` (throttle
//! fraction, elevator rad). Implement [`Plant`] for your own vehicle and the trim
//! ([`crate::trim`]) and linearisation (in `waverider-analysis`) work unchanged. The narrower
//! [`ForceMoment`] trait exposes forces and the pitching moment, which the reduction-point
//! lever ([`crate::lever`]) needs.
//!
//! Every method is generic over the scalar `D: DualNum<Primitive = f64> + Copy` so that the
//! same code gives values (`f64`), Jacobians (`DualSVec64<N>`) and Lie derivatives
//! (`Dual64`, nested duals). Branch only on `.re()`.

use crate::error::ModelError;
use nalgebra::SVector;
use num_dual::DualNum;
use serde::{Deserialize, Serialize};

/// Number of longitudinal states (h, V, γ, θ, q).
pub const N_STATES: usize = 5;
/// Number of inputs (η, δ).
pub const N_INPUTS: usize = 2;
/// Index of the altitude h (m) in the state vector.
pub const H: usize = 0;
/// Index of the speed V (m/s).
pub const V: usize = 1;
/// Index of the flight-path angle γ (rad).
pub const GAMMA: usize = 2;
/// Index of the pitch attitude θ (rad).
pub const THETA: usize = 3;
/// Index of the pitch rate q (rad/s).
pub const Q: usize = 4;
/// Index of the throttle η in the input vector.
pub const ETA: usize = 0;
/// Index of the elevator δ (rad) in the input vector.
pub const DELTA: usize = 1;
/// State names in order, as used in reports.
pub const STATE_NAMES: [&str; N_STATES] = ["h", "V", "gamma", "theta", "q"];
/// Input names in order.
pub const INPUT_NAMES: [&str; N_INPUTS] = ["eta", "delta"];

/// Longitudinal state vector `(h, V, γ, θ, q)`.
pub type StateVector<D> = SVector<D, N_STATES>;
/// Input vector `(η, δ)`.
pub type InputVector<D> = SVector<D, N_INPUTS>;

/// Limits on the trim and control variables, SI (rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InputLimits {
    /// Angle-of-attack range, rad.
    pub alpha_rad: (f64, f64),
    /// Elevator range, rad.
    pub delta_rad: (f64, f64),
    /// Throttle range.
    pub eta: (f64, f64),
}

/// A starting point for the trim Newton iteration: (α rad, η, δ rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrimGuess {
    /// Angle of attack, rad.
    pub alpha_rad: f64,
    /// Throttle.
    pub eta: f64,
    /// Elevator, rad.
    pub delta_rad: f64,
}

/// A longitudinal vehicle model `ẋ = f(x, u)`.
///
/// ```
/// use waverider_model::{DesignVehicle, Plant, VehicleParams};
/// use nalgebra::SVector;
/// let vehicle = DesignVehicle::new(&VehicleParams::default_vehicle(), 5000.0).unwrap();
/// let x: SVector<f64, 5> = SVector::from([20_000.0, 1200.0, 0.0, 0.05, 0.0]);
/// let u = SVector::from([0.3, 0.18]);
/// let xdot = vehicle.derivatives(&x, &u);
/// assert!(xdot[0].abs() < 1e-12); // ḣ = V sin γ = 0 at γ = 0
/// ```
pub trait Plant: Send + Sync {
    /// The vector field `f(x, u)`.
    fn derivatives<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
    ) -> StateVector<D>;

    /// Limits that a trim must respect (it is refused, never clamped, if it does not).
    fn limits(&self) -> InputLimits;

    /// Mass the model is evaluated at, kg.
    fn mass_kg(&self) -> f64;

    /// Checks that a requested operating point (altitude m, speed m/s) is one the model is
    /// valid at. The default accepts any finite positive speed.
    fn check_operating_point(&self, altitude_m: f64, speed_mps: f64) -> Result<(), ModelError> {
        ModelError::check_range("altitude_m", altitude_m, f64::MIN, f64::MAX)?;
        ModelError::check_range("speed_mps", speed_mps, f64::MIN_POSITIVE, f64::MAX)
    }

    /// Starting point for the trim Newton iteration.
    fn trim_guess(&self, _altitude_m: f64, _speed_mps: f64) -> TrimGuess {
        TrimGuess {
            alpha_rad: 0.05,
            eta: 0.5,
            delta_rad: 0.0,
        }
    }
}

/// Forces (N) and pitching moment (N·m) of a vehicle, all generic over the scalar.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Forces<D> {
    /// Lift, perpendicular to the velocity, N.
    pub lift_n: D,
    /// Drag, along −velocity, N.
    pub drag_n: D,
    /// Thrust, along the velocity (Assumption 1), N.
    pub thrust_n: D,
    /// Pitching moment about the centre of mass, N·m.
    pub pitching_moment_nm: D,
}

/// Access to the forces and moment, used by the lever (14) and by reports (L/D).
pub trait ForceMoment: Plant {
    /// Forces and moment at `(x, u)`.
    fn forces<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
    ) -> Forces<D>;

    /// Pitch inertia J at the model's mass, kg·m².
    fn pitch_inertia_kg_m2(&self) -> f64;

    /// Force and moment scales `(q̄ S_ref S(V), q̄ S_ref l_ref)` that turn forces into the
    /// paper's coefficients, if the vehicle has such a convention (default: none).
    fn coefficient_scales(&self, _altitude_m: f64, _speed_mps: f64) -> Option<CoefficientScales> {
        None
    }
}

/// Scales turning forces and moments into coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoefficientScales {
    /// `q̄ S_ref S(V)`, N per unit coefficient.
    pub force_n: f64,
    /// `q̄ S_ref l_ref`, N·m per unit coefficient.
    pub moment_nm: f64,
}

/// Rigid-body longitudinal dynamics (11) from forces, mass and inertia:
///
/// ```text
/// ḣ = V sin γ,  m V̇ = T − D − m g sin γ,  m V γ̇ = L − m g cos γ,  θ̇ = q,  J q̇ = M_y
/// ```
#[inline]
pub fn rigid_body<D: DualNum<Primitive = f64> + Copy>(
    x: &StateVector<D>,
    forces: &Forces<D>,
    mass_kg: D,
    pitch_inertia_kg_m2: D,
    gravity_mps2: f64,
) -> StateVector<D> {
    rigid_body_with_ground_speed(x, forces, mass_kg, pitch_inertia_kg_m2, gravity_mps2).0
}

/// [`rigid_body`] and the ground speed `V cos γ` (m/s) from the same `sin_cos`, for
/// simulators that integrate the distance flown.
#[inline]
pub fn rigid_body_with_ground_speed<D: DualNum<Primitive = f64> + Copy>(
    x: &StateVector<D>,
    forces: &Forces<D>,
    mass_kg: D,
    pitch_inertia_kg_m2: D,
    gravity_mps2: f64,
) -> (StateVector<D>, D) {
    rigid_body_from_inverses(
        x,
        forces,
        mass_kg.recip(),
        x[V].recip(),
        pitch_inertia_kg_m2.recip(),
        gravity_mps2,
    )
}

/// The rigid body (11) given `1/m`, `1/V` and `1/J` (hot paths that already have them), and
/// the ground speed `V cos γ`.
#[inline]
pub fn rigid_body_from_inverses<D: DualNum<Primitive = f64> + Copy>(
    x: &StateVector<D>,
    forces: &Forces<D>,
    inv_mass: D,
    inv_speed: D,
    inv_pitch_inertia: D,
    gravity_mps2: f64,
) -> (StateVector<D>, D) {
    let v = x[V];
    let (sg, cg) = x[GAMMA].sin_cos();
    (
        SVector::from([
            v * sg,
            (forces.thrust_n - forces.drag_n) * inv_mass - sg * gravity_mps2,
            (forces.lift_n * inv_mass - cg * gravity_mps2) * inv_speed,
            x[Q],
            forces.pitching_moment_nm * inv_pitch_inertia,
        ]),
        v * cg,
    )
}
