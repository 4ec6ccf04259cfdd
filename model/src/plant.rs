//! The public plant traits: what a vehicle must provide for trim, linearisation and the lever.
//!
//! The generic layer is the longitudinal vector field `ẋ = f(x, u)` on the state
//! `x = (h, V, γ, θ, q)` (m, m/s, rad, rad, rad/s) and the inputs `u = (η, δ)` (throttle
//! fraction, elevator rad). Implement [`Plant`] for your own vehicle and the trim
//! ([`crate::trim()`]) and linearisation (in `waverider-analysis`) work unchanged. The narrower
//! [`ForceMoment`] trait exposes forces and the pitching moment, which the reduction-point
//! lever ([`crate::lever`]) needs.
//!
//! Every method is generic over the scalar `D: DualNum<Primitive = f64> + Copy` so that the
//! same code gives values (`f64`), Jacobians (`DualSVec64<N>`) and Lie derivatives
//! (`Dual64`, nested duals). Branch only on `.re()`.

use crate::atmosphere::Environment;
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

/// Limits on the trim and control variables, SI (rad). Built with [`InputLimits::new`]
/// outside this crate (`#[non_exhaustive]`: a new field is not a breaking change).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct InputLimits {
    /// Angle-of-attack range, rad.
    pub alpha_rad: (f64, f64),
    /// Elevator range, rad.
    pub delta_rad: (f64, f64),
    /// Throttle range.
    pub eta: (f64, f64),
}

/// A starting point for the trim Newton iteration: (α rad, η, δ rad). Built with
/// [`TrimGuess::new`] outside this crate (`#[non_exhaustive]`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct TrimGuess {
    /// Angle of attack, rad.
    pub alpha_rad: f64,
    /// Throttle.
    pub eta: f64,
    /// Elevator, rad.
    pub delta_rad: f64,
}

impl InputLimits {
    /// Limits on α (rad), δ (rad) and η, each `(min, max)`.
    pub fn new(alpha_rad: (f64, f64), delta_rad: (f64, f64), eta: (f64, f64)) -> InputLimits {
        InputLimits {
            alpha_rad,
            delta_rad,
            eta,
        }
    }
}

impl TrimGuess {
    /// A guess (α rad, η, δ rad).
    pub fn new(alpha_rad: f64, eta: f64, delta_rad: f64) -> TrimGuess {
        TrimGuess {
            alpha_rad,
            eta,
            delta_rad,
        }
    }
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
///
/// Thrust has two places: `thrust_n` along the velocity (the paper's Assumption 1, used by
/// the built-in vehicles) and `thrust_body_n` along the body x-axis, which makes the angle
/// of attack `α = θ − γ` with the velocity (most published vehicle models, e.g. the
/// Winged-Cone of `examples/unstable_vehicle.rs`). The rigid body (11) resolves the
/// second into `T_b cos α` along and `T_b sin α` perpendicular to the velocity; a vehicle
/// need not fold `T_b sin α` into its lift.
///
/// Built with [`Forces::new`] (and [`Forces::with_body_thrust`]) outside this crate
/// (`#[non_exhaustive]`: a new field, as `thrust_body_n` was, is not a breaking change).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Forces<D> {
    /// Lift, perpendicular to the velocity (aerodynamic only), N.
    pub lift_n: D,
    /// Drag, along −velocity, N.
    pub drag_n: D,
    /// Thrust along the velocity (Assumption 1), N.
    pub thrust_n: D,
    /// Thrust along the body x-axis, N; `None` when the vehicle has none (the built-in
    /// vehicles), and then the rigid body evaluates exactly the arithmetic of a
    /// velocity-aligned thrust alone, with no trigonometry of α added to the hot path.
    ///
    /// The lever (14) uses `∂L/∂δ`: a body thrust that depends on the elevator is not part
    /// of it.
    pub thrust_body_n: Option<D>,
    /// Pitching moment about the centre of mass, N·m.
    pub pitching_moment_nm: D,
}

impl<D> Forces<D> {
    /// Lift and drag (N), thrust along the velocity (N) and the pitching moment (N·m); no
    /// body-axis thrust.
    pub fn new(lift_n: D, drag_n: D, thrust_n: D, pitching_moment_nm: D) -> Forces<D> {
        Forces {
            lift_n,
            drag_n,
            thrust_n,
            thrust_body_n: None,
            pitching_moment_nm,
        }
    }

    /// The same forces with a thrust `thrust_body_n` (N) along the body x-axis.
    pub fn with_body_thrust(self, thrust_body_n: D) -> Forces<D> {
        Forces {
            thrust_body_n: Some(thrust_body_n),
            ..self
        }
    }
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

    /// Air data at an altitude (m) and speed (m/s): the speed of sound and the dynamic
    /// pressure, for reports (Mach number, q̄). Default: none, and a report then leaves
    /// them out; a vehicle with an atmosphere model should return them.
    fn air_data(&self, _altitude_m: f64, _speed_mps: f64) -> Option<AirData> {
        None
    }
}

/// Air data at one operating point, for reports.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AirData {
    /// Speed of sound, m/s (the Mach number is `V / speed_of_sound_mps`).
    pub speed_of_sound_mps: f64,
    /// Dynamic pressure `q̄ = ½ ρ V²`, Pa.
    pub dynamic_pressure_pa: f64,
}

impl AirData {
    /// The air data of a vehicle file's [`Environment`] (the built-in vehicles): its constant
    /// speed of sound and `q̄ = ½ ρ(h) V²` with the exponential density (1).
    pub fn from_environment(env: &Environment, altitude_m: f64, speed_mps: f64) -> AirData {
        AirData {
            speed_of_sound_mps: env.speed_of_sound_mps,
            dynamic_pressure_pa: env.dynamic_pressure(altitude_m, speed_mps),
        }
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
/// ḣ = V sin γ,  m V̇ = T + T_b cos α − D − m g sin γ,  m V γ̇ = L + T_b sin α − m g cos γ,
/// θ̇ = q,  J q̇ = M_y,  α = θ − γ
/// ```
///
/// with `T` the thrust along the velocity and `T_b` the thrust along the body axis
/// ([`Forces::thrust_body_n`]; the terms are left out when it is `None`).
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
    let mut v_dot = (forces.thrust_n - forces.drag_n) * inv_mass - sg * gravity_mps2;
    let mut normal = forces.lift_n * inv_mass - cg * gravity_mps2;
    // Body-axis thrust as separate additions, so that without it the arithmetic (and the
    // built-in vehicles' results, to the bit) is that of the velocity-aligned thrust alone.
    if let Some(thrust_body) = forces.thrust_body_n {
        let (sa, ca) = (x[THETA] - x[GAMMA]).sin_cos();
        v_dot += thrust_body * ca * inv_mass;
        normal += thrust_body * sa * inv_mass;
    }
    (
        SVector::from([
            v * sg,
            v_dot,
            normal * inv_speed,
            x[Q],
            forces.pitching_moment_nm * inv_pitch_inertia,
        ]),
        v * cg,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::Dual64;

    const G: f64 = 9.81;
    const MASS: f64 = 2.0e4;
    const INERTIA: f64 = 3.0e5;

    /// A state off every special angle: γ = 0.1 rad, θ = 0.15 rad (α = 0.05 rad).
    fn state() -> StateVector<f64> {
        SVector::from([12_000.0, 900.0, 0.1, 0.15, 0.02])
    }

    fn forces(thrust_body_n: Option<f64>) -> Forces<f64> {
        Forces {
            lift_n: 1.5e5,
            drag_n: 4.0e4,
            thrust_n: 1.0e4,
            thrust_body_n,
            pitching_moment_nm: -2.0e3,
        }
    }

    #[test]
    fn body_thrust_is_resolved_along_and_across_the_velocity() {
        // Closed form of (11) with T_b: m V̇ = T + T_b cos α − D − m g sin γ,
        // m V γ̇ = L + T_b sin α − m g cos γ, written out here independently.
        let x = state();
        let tb = 3.0e4;
        let f = rigid_body(&x, &forces(Some(tb)), MASS, INERTIA, G);
        let (alpha, gamma, v) = (x[THETA] - x[GAMMA], x[GAMMA], x[V]);
        let v_dot = (1.0e4 + tb * alpha.cos() - 4.0e4) / MASS - G * gamma.sin();
        let gamma_dot = (1.5e5 + tb * alpha.sin() - MASS * G * gamma.cos()) / (MASS * v);
        // Rounding only: a few ulps of the largest term (~2 m/s², ~1e-2 rad/s).
        assert!((f[V] - v_dot).abs() < 1e-14, "{} vs {v_dot}", f[V]);
        assert!(
            (f[GAMMA] - gamma_dot).abs() < 1e-16,
            "{} vs {gamma_dot}",
            f[GAMMA]
        );
        assert_eq!(f[H], v * gamma.sin());
        assert_eq!(f[THETA], x[Q]);
        assert!((f[Q] + 2.0e3 / INERTIA).abs() < 1e-18);
        // The body thrust changes the two force equations and nothing else.
        let without = rigid_body(&x, &forces(None), MASS, INERTIA, G);
        assert!((f[V] - without[V] - tb * alpha.cos() / MASS).abs() < 1e-14);
        assert!(
            (f[GAMMA] - without[GAMMA] - tb * alpha.sin() / (MASS * v)).abs() < 1e-16,
            "{}",
            f[GAMMA] - without[GAMMA]
        );
    }

    #[test]
    fn without_body_thrust_the_arithmetic_is_that_of_the_velocity_aligned_thrust() {
        // The built-in vehicles' results must not move by one bit: with `None` the rigid
        // body evaluates exactly the expression it had before the body thrust existed,
        // written out here.
        let x = state();
        let f = forces(None);
        let (inv_m, inv_v, inv_j) = (MASS.recip(), x[V].recip(), INERTIA.recip());
        let (xdot, ground) = rigid_body_from_inverses(&x, &f, inv_m, inv_v, inv_j, G);
        let (sg, cg) = x[GAMMA].sin_cos();
        let old = [
            x[V] * sg,
            (f.thrust_n - f.drag_n) * inv_m - sg * G,
            (f.lift_n * inv_m - cg * G) * inv_v,
            x[Q],
            f.pitching_moment_nm * inv_j,
        ];
        for (i, want) in old.iter().enumerate() {
            assert_eq!(xdot[i].to_bits(), want.to_bits(), "component {i}");
        }
        assert_eq!(ground.to_bits(), (x[V] * cg).to_bits());
    }

    #[test]
    fn body_thrust_derivative_with_respect_to_attitude_is_exact() {
        // ∂V̇/∂θ = −T_b sin α / m and ∂γ̇/∂θ = T_b cos α / (m V) (closed form, T_b fixed).
        let x = state();
        let tb = 3.0e4;
        let mut xd = x.map(Dual64::from);
        xd[THETA].eps = 1.0;
        let fd = Forces {
            lift_n: Dual64::from(1.5e5),
            drag_n: Dual64::from(4.0e4),
            thrust_n: Dual64::from(1.0e4),
            thrust_body_n: Some(Dual64::from(tb)),
            pitching_moment_nm: Dual64::from(-2.0e3),
        };
        let f = rigid_body(&xd, &fd, Dual64::from(MASS), Dual64::from(INERTIA), G);
        let alpha = x[THETA] - x[GAMMA];
        let want_v = -tb * alpha.sin() / MASS;
        let want_g = tb * alpha.cos() / (MASS * x[V]);
        assert!((f[V].eps - want_v).abs() < 1e-15 * want_v.abs().max(1.0));
        assert!((f[GAMMA].eps - want_g).abs() < 1e-12 * want_g.abs());
    }
}
