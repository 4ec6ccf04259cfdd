//! The simulation ("truth") vehicle: tables, nonlinear inlet, thrust moment, fuel burn.

use crate::aero::{pitch_damping_coefficient, truth_coefficient_formulas, AeroTables};
use crate::atmosphere::Environment;
use crate::error::ModelError;
use crate::mass_state::{FlightDomain, MassStatePlant, MassStateVector, MASS};
use crate::params::{
    AeroParams, EnvelopeParams, Geometry, LimitParams, MassParams, PropulsionParams, TruthParams,
    VehicleParams,
};
use crate::plant::{
    rigid_body_from_inverses, AirData, CoefficientScales, ForceMoment, Forces, InputLimits,
    InputVector, Plant, StateVector, TrimGuess, DELTA, ETA, GAMMA, H, Q, THETA, V,
};
use crate::propulsion::{fuel_flow_kg_s, specific_impulse_s, truth_thrust_per_density};
use nalgebra::SVector;
use num_dual::DualNum;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

use super::design::design_trim_guess;
use super::{check_envelope, check_mass, coefficient_scales, input_limits};
use crate::vehicle::DesignVehicle;

/// The simulation ("truth") vehicle: table-lookup aerodynamics, nonlinear inlet, thrust
/// pitching moment, fuel burn (`ṁ = −T/(g I_sp)`, no thrust once the propellant is gone).
#[derive(Debug, Clone)]
pub struct TruthVehicle {
    /// Atmosphere and gravity.
    pub environment: Environment,
    /// Reference geometry.
    pub geometry: Geometry,
    /// Base aerodynamic coefficients (pitch damping C_mq is read from here).
    pub aero: AeroParams,
    /// Base propulsion.
    pub propulsion: PropulsionParams,
    /// The truth model's extra terms.
    pub truth: TruthParams,
    /// Mass properties.
    pub mass: MassParams,
    /// Limits.
    pub limits: LimitParams,
    /// Request envelope.
    pub envelope: EnvelopeParams,
    tables: Arc<AeroTables>,
    aero_source: TruthAeroSource,
    /// The design model with the same base coefficients and mass (for the trim guess).
    design_twin: DesignVehicle,
    mass_kg: f64,
    hot: TruthConstants,
    domain: FlightDomain,
}

/// Where the truth model takes its aerodynamic coefficients from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum TruthAeroSource {
    /// Trilinear interpolation of the generated tables (the simulator's default).
    #[default]
    Tables,
    /// The generating formulas evaluated directly (an analytic truth model: for comparison
    /// with tools that need one, and to measure what the interpolation changes).
    Formulas,
}

/// Constants of the truth model's hot path, computed once (divisions out of the loop).
#[derive(Debug, Clone, Copy)]
struct TruthConstants {
    /// `1 / a_s`, s/m.
    inv_speed_of_sound: f64,
    /// `m₀ / J₀`, so that `1/J = (m₀/J₀) / m`.
    mass_per_inertia: f64,
}

/// The flight condition the truth model's forces are evaluated at, generic over the scalar.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightCondition<D> {
    /// Altitude h, m.
    pub altitude_m: D,
    /// Speed V, m/s.
    pub speed_mps: D,
    /// Angle of attack α = θ − γ, rad.
    pub alpha_rad: D,
    /// Pitch rate q, rad/s.
    pub q_rad_s: D,
    /// Throttle η.
    pub eta: D,
    /// Elevator δ, rad.
    pub delta_rad: D,
    /// Mass m, kg.
    pub mass_kg: D,
}

impl<D: DualNum<Primitive = f64> + Copy> FlightCondition<D> {
    /// The condition at the mass state `x = (h, V, γ, θ, q, m)` with inputs `u = (η, δ)`.
    #[inline]
    pub fn of(x: &MassStateVector<D>, u: &InputVector<D>) -> FlightCondition<D> {
        FlightCondition {
            altitude_m: x[H],
            speed_mps: x[V],
            alpha_rad: x[THETA] - x[GAMMA],
            q_rad_s: x[Q],
            eta: u[ETA],
            delta_rad: u[DELTA],
            mass_kg: x[MASS],
        }
    }
}

impl TruthVehicle {
    /// The truth model at `mass_kg`; the tables are generated once and shared (`Arc`).
    pub fn new(params: &VehicleParams, mass_kg: f64) -> Result<TruthVehicle, ModelError> {
        check_mass(&params.mass, mass_kg)?;
        let tables = AeroTables::generate(
            &params.aero,
            &params.truth,
            &params.environment,
            &params.truth.table_grid,
        );
        Ok(TruthVehicle {
            environment: params.environment,
            geometry: params.geometry,
            aero: params.aero,
            propulsion: params.propulsion,
            truth: params.truth.clone(),
            mass: params.mass,
            limits: params.limits,
            envelope: params.envelope,
            tables: Arc::new(tables),
            aero_source: TruthAeroSource::Tables,
            design_twin: DesignVehicle::new(params, mass_kg)?,
            mass_kg,
            hot: TruthConstants {
                inv_speed_of_sound: 1.0 / params.environment.speed_of_sound_mps,
                mass_per_inertia: params.mass.initial_kg / params.mass.pitch_inertia_kg_m2,
            },
            domain: FlightDomain::new(params),
        })
    }

    /// The same vehicle at another mass (shares the tables).
    pub fn at_mass(&self, mass_kg: f64) -> Result<TruthVehicle, ModelError> {
        check_mass(&self.mass, mass_kg)?;
        let mut v = self.clone();
        v.mass_kg = mass_kg;
        v.design_twin.set_mass(mass_kg);
        Ok(v)
    }

    /// The same vehicle with its coefficients from `source` (tables or formulas).
    pub fn with_aero_source(mut self, source: TruthAeroSource) -> TruthVehicle {
        self.aero_source = source;
        self
    }

    /// Where the coefficients come from.
    pub fn aero_source(&self) -> TruthAeroSource {
        self.aero_source
    }

    /// The aerodynamic tables.
    #[inline]
    pub fn tables(&self) -> &AeroTables {
        &self.tables
    }

    /// Forces, moment and fuel flow at the flight condition `c` (h, V, α, q, η, δ, m).
    /// Returns `(forces, ṁ)`; thrust and ṁ are zero once `m ≤ m_dry`.
    #[inline]
    pub fn forces_and_fuel_flow<D: DualNum<Primitive = f64> + Copy>(
        &self,
        c: &FlightCondition<D>,
    ) -> (Forces<D>, D) {
        self.forces_with_inverse_speed(c, c.speed_mps.recip())
    }

    /// [`TruthVehicle::forces_and_fuel_flow`] given `1/V` as well (shared with the rigid body).
    #[inline]
    fn forces_with_inverse_speed<D: DualNum<Primitive = f64> + Copy>(
        &self,
        c: &FlightCondition<D>,
        inv_speed: D,
    ) -> (Forces<D>, D) {
        let FlightCondition {
            altitude_m,
            speed_mps,
            alpha_rad: alpha,
            q_rad_s: q,
            eta,
            delta_rad: delta,
            mass_kg,
        } = *c;
        let env = &self.environment;
        let g = &self.geometry;
        let rho = env.density(altitude_m);
        let mach = speed_mps * self.hot.inv_speed_of_sound;
        let qbar_s = rho * speed_mps * speed_mps * (0.5 * g.reference_area_m2);
        let [cl, cd, cm_static] = match self.aero_source {
            TruthAeroSource::Tables => self.tables.lookup(alpha, delta, mach),
            TruthAeroSource::Formulas => {
                truth_coefficient_formulas(&self.aero, &self.truth, env, alpha, delta, mach)
            }
        };
        let cm = cm_static
            + pitch_damping_coefficient(self.aero.cm_q, q, inv_speed, g.reference_length_m);
        let (thrust, mdot) = if mass_kg.re() > self.mass.dry_kg {
            let t =
                rho * truth_thrust_per_density(&self.propulsion, &self.truth, alpha, mach) * eta;
            let isp = specific_impulse_s(&self.truth, mach, eta);
            (t, fuel_flow_kg_s(t, isp, env.gravity_mps2))
        } else {
            (D::zero(), D::zero())
        };
        (
            Forces {
                lift_n: qbar_s * cl,
                drag_n: qbar_s * cd,
                thrust_n: thrust,
                thrust_body_n: None,
                pitching_moment_nm: qbar_s * cm * g.reference_length_m
                    + thrust * self.truth.thrust_offset_m,
            },
            mdot,
        )
    }
}

impl MassStatePlant for TruthVehicle {
    /// `(ḣ, V̇, γ̇, θ̇, q̇, ṁ)` with `J = J₀ m/m₀`, and the ground speed `V cos γ`.
    #[inline]
    fn mass_state_derivatives<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &MassStateVector<D>,
        u: &InputVector<D>,
    ) -> (MassStateVector<D>, D) {
        let m = x[MASS];
        let inv_v = x[V].recip();
        let (f, mdot) = self.forces_with_inverse_speed(&FlightCondition::of(x, u), inv_v);
        let x5 = SVector::from([x[H], x[V], x[GAMMA], x[THETA], x[Q]]);
        let inv_m = m.recip();
        // J = J₀ m/m₀  ⇒  1/J = (m₀/J₀)/m.
        let (d5, ground) = rigid_body_from_inverses(
            &x5,
            &f,
            inv_m,
            inv_v,
            inv_m * self.hot.mass_per_inertia,
            self.environment.gravity_mps2,
        );
        (
            SVector::from([d5[0], d5[1], d5[2], d5[3], d5[4], mdot]),
            ground,
        )
    }

    fn check_domain(
        &self,
        x: &MassStateVector<f64>,
        u: &InputVector<f64>,
    ) -> Result<(), ModelError> {
        self.domain.check(x, u)
    }

    fn dry_mass_kg(&self) -> f64 {
        self.mass.dry_kg
    }

    fn name(&self) -> &'static str {
        "truth"
    }

    fn at_mass(&self, mass_kg: f64) -> Result<TruthVehicle, ModelError> {
        TruthVehicle::at_mass(self, mass_kg)
    }
}

impl Plant for TruthVehicle {
    #[inline]
    fn derivatives<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
    ) -> StateVector<D> {
        let m = D::from(self.mass_kg);
        let x6 = SVector::from([x[0], x[1], x[2], x[3], x[4], m]);
        let d = self.mass_state_derivatives(&x6, u).0;
        SVector::from([d[0], d[1], d[2], d[3], d[4]])
    }

    #[inline]
    fn limits(&self) -> InputLimits {
        input_limits(&self.limits)
    }

    #[inline]
    fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    fn check_operating_point(&self, altitude_m: f64, speed_mps: f64) -> Result<(), ModelError> {
        check_envelope(&self.environment, &self.envelope, altitude_m, speed_mps)
    }

    fn trim_guess(&self, altitude_m: f64, speed_mps: f64) -> TrimGuess {
        // The design model's closed-form trim is a good start for the truth model.
        design_trim_guess(&self.design_twin, altitude_m, speed_mps)
    }
}

impl ForceMoment for TruthVehicle {
    #[inline]
    fn forces<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
    ) -> Forces<D> {
        let xm = SVector::from([x[H], x[V], x[GAMMA], x[THETA], x[Q], D::from(self.mass_kg)]);
        self.forces_and_fuel_flow(&FlightCondition::of(&xm, u)).0
    }

    #[inline]
    fn pitch_inertia_kg_m2(&self) -> f64 {
        self.mass.pitch_inertia_at(self.mass_kg)
    }

    fn coefficient_scales(&self, altitude_m: f64, speed_mps: f64) -> Option<CoefficientScales> {
        Some(coefficient_scales(
            &self.environment,
            &self.geometry,
            altitude_m,
            speed_mps,
        ))
    }

    fn air_data(&self, altitude_m: f64, speed_mps: f64) -> Option<AirData> {
        Some(AirData::from_environment(
            &self.environment,
            altitude_m,
            speed_mps,
        ))
    }
}
