//! Vehicles flown with their mass as a state: the vector field a simulator integrates.
//!
//! ```text
//! x = (h, V, γ, θ, q, m),   ẋ = (ḣ, V̇, γ̇, θ̇, q̇, ṁ),   ṁ = −T / (g I_sp(M, η))
//! ```
//!
//! and the ground speed `V cos γ`, integrated into the distance flown. Once `m ≤ m_dry` the
//! engine has no propellant: thrust and ṁ are zero. The pitch inertia follows the mass,
//! `J = J₀ m/m₀`. [`MassStatePlant`] is what the closed-loop simulator of
//! `waverider-analysis` needs from a vehicle; both built-in vehicles implement it (the design
//! model with the vehicle file's fuel burn, so that a `--plant design` run has the same kind
//! of mass history as a truth run).

use crate::error::ModelError;
use crate::params::{EnvelopeParams, VehicleParams};
use crate::plant::{InputVector, Plant, DELTA, GAMMA, H, THETA, V};
use crate::trim::{trim, TrimError, TrimPoint, TrimSettings};
use nalgebra::SVector;
use num_dual::DualNum;

/// State of the simulated vehicle with its mass: `(h, V, γ, θ, q, m)`.
pub type MassStateVector<D> = SVector<D, 6>;
/// Index of the mass (kg) in a [`MassStateVector`].
pub const MASS: usize = 5;

/// A vehicle whose mass is a state: fuel burn, and a domain outside which its model is not
/// valid. Generic over the scalar like [`Plant`], so that a whole flight can run on dual
/// numbers.
pub trait MassStatePlant: Plant + Sized {
    /// `(ḣ, V̇, γ̇, θ̇, q̇, ṁ)` at `x = (h, V, γ, θ, q, m)` with inputs `u`, and the ground
    /// speed `V cos γ` (m/s).
    fn mass_state_derivatives<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &MassStateVector<D>,
        u: &InputVector<D>,
    ) -> (MassStateVector<D>, D);

    /// Refuses states and inputs outside the model's domain, naming the first quantity out.
    fn check_domain(
        &self,
        x: &MassStateVector<f64>,
        u: &InputVector<f64>,
    ) -> Result<(), ModelError>;

    /// Mass below which there is no propellant, kg.
    fn dry_mass_kg(&self) -> f64;

    /// Name for reports (`truth`, `design`, …; default `custom`).
    fn name(&self) -> &'static str {
        "custom"
    }

    /// The same vehicle evaluated at another mass (kg), for trims along a flight.
    fn at_mass(&self, mass_kg: f64) -> Result<Self, ModelError>;

    /// Level-flight trim at (h m, V m/s) and mass m kg (limits checked).
    fn trim_at_mass(
        &self,
        altitude_m: f64,
        speed_mps: f64,
        mass_kg: f64,
    ) -> Result<TrimPoint, TrimError> {
        trim(
            &self.at_mass(mass_kg)?,
            altitude_m,
            speed_mps,
            &TrimSettings::default(),
        )
    }
}

/// Where the built-in models are valid in flight: the vehicle file's altitude envelope and
/// the range of the aerodynamic table grid (α, δ, Mach), the same for both built-in models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightDomain {
    /// Altitude range, m.
    pub altitude_m: (f64, f64),
    /// Angle of attack range, rad.
    pub alpha_rad: (f64, f64),
    /// Elevator range, rad.
    pub delta_rad: (f64, f64),
    /// Mach range.
    pub mach: (f64, f64),
    /// Speed of sound of the Mach number, m/s.
    pub speed_of_sound_mps: f64,
}

impl FlightDomain {
    /// The domain of `params`: `[envelope]` altitudes and the `[truth.table_grid]` ends.
    pub fn new(params: &VehicleParams) -> FlightDomain {
        let grid = &params.truth.table_grid;
        let ends = |g: &[f64]| (g[0], g[g.len() - 1]);
        let rad = |(a, b): (f64, f64)| (a.to_radians(), b.to_radians());
        let EnvelopeParams {
            altitude_min_m,
            altitude_max_m,
            ..
        } = params.envelope;
        FlightDomain {
            altitude_m: (altitude_min_m, altitude_max_m),
            alpha_rad: rad(ends(&grid.alpha_deg)),
            delta_rad: rad(ends(&grid.delta_deg)),
            mach: ends(&grid.mach),
            speed_of_sound_mps: params.environment.speed_of_sound_mps,
        }
    }

    /// Checks a state and input: every component finite, then altitude, Mach, α (deg) and
    /// δ (deg) inside their ranges. Names the first quantity that is out.
    pub fn check(&self, x: &MassStateVector<f64>, u: &InputVector<f64>) -> Result<(), ModelError> {
        for (i, name) in [
            "altitude_m",
            "speed_mps",
            "gamma_rad",
            "theta_rad",
            "q_rad_s",
            "mass_kg",
        ]
        .iter()
        .enumerate()
        {
            if !x[i].is_finite() {
                return Err(ModelError::OutOfEnvelope {
                    name: (*name).into(),
                    value: x[i],
                    min: f64::NEG_INFINITY,
                    max: f64::INFINITY,
                });
            }
        }
        let (a, d, m) = (self.alpha_rad, self.delta_rad, self.mach);
        ModelError::check_range("altitude_m", x[H], self.altitude_m.0, self.altitude_m.1)?;
        ModelError::check_range("mach", x[V] / self.speed_of_sound_mps, m.0, m.1)?;
        ModelError::check_range(
            "alpha_deg",
            (x[THETA] - x[GAMMA]).to_degrees(),
            a.0.to_degrees(),
            a.1.to_degrees(),
        )?;
        ModelError::check_range(
            "delta_deg",
            u[DELTA].to_degrees(),
            d.0.to_degrees(),
            d.1.to_degrees(),
        )
    }
}
