//! The control-oriented design vehicle (11).

use crate::aero::{
    design_drag_coefficient, design_lift_coefficient, design_static_moment_coefficient,
    pitch_damping_coefficient,
};
use crate::atmosphere::Environment;
use crate::error::ModelError;
use crate::mass_state::{FlightDomain, MassStatePlant, MassStateVector, MASS};
use crate::params::{
    AeroParams, EnvelopeParams, Geometry, LimitParams, MassParams, ModelScaling, PropulsionParams,
    TruthParams, VehicleParams,
};
use crate::plant::{
    rigid_body, rigid_body_with_ground_speed, AirData, CoefficientScales, ForceMoment, Forces,
    InputLimits, InputVector, Plant, StateVector, TrimGuess, DELTA, ETA, GAMMA, H, Q, THETA, V,
};
use crate::propulsion::{design_thrust_per_density, fuel_flow_kg_s, specific_impulse_s};
use crate::reduced::EffectiveLift;
use nalgebra::SVector;
use num_dual::DualNum;
use std::sync::Arc;

use super::{check_envelope, check_mass, coefficient_scales, input_limits};

/// The control-oriented vehicle (11) with the coefficients of `[aero]` and `[propulsion]`,
/// optionally multiplied by a model-error case, at a fixed mass.
///
/// The coefficients are fixed at construction (quantities derived from them, such as the
/// effective lift and `φ(V)`'s constant, are cached); only the mass changes afterwards.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignVehicle {
    /// Atmosphere and gravity.
    pub environment: Environment,
    /// Limits.
    pub limits: LimitParams,
    /// Request envelope.
    pub envelope: EnvelopeParams,
    geometry: Geometry,
    aero: AeroParams,
    propulsion: PropulsionParams,
    mass: MassParams,
    mass_kg: f64,
    derived: Derived,
    /// The vehicle file's fuel burn (`I_sp(M, η)` of `[truth]`), used when the design model
    /// is flown with its mass as a state.
    fuel: Arc<TruthParams>,
    domain: FlightDomain,
}

/// Quantities derived from the coefficients and the mass, cached for the hot paths.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Derived {
    effective_lift: EffectiveLift,
    /// `S_ref C_Lα,eff / (2m)` so that `φ(V) = V² S(V) ·` this.
    phi_coefficient: f64,
    /// `J = J₀ m/m₀`.
    pitch_inertia: f64,
}

impl Derived {
    fn new(aero: &AeroParams, geometry: &Geometry, mass: &MassParams, mass_kg: f64) -> Derived {
        let cl_alpha_eff = aero.cl_alpha - aero.cl_delta * aero.cm_alpha / aero.cm_delta;
        let cl0_eff = aero.cl0 - aero.cl_delta * aero.cm0 / aero.cm_delta;
        Derived {
            effective_lift: EffectiveLift {
                cl_alpha_eff,
                cl0_eff,
                alpha_l0_rad: -cl0_eff / cl_alpha_eff,
            },
            phi_coefficient: geometry.reference_area_m2 * cl_alpha_eff / (2.0 * mass_kg),
            pitch_inertia: mass.pitch_inertia_at(mass_kg),
        }
    }
}

impl DesignVehicle {
    /// The design model at `mass_kg` (between the dry and the initial mass).
    pub fn new(params: &VehicleParams, mass_kg: f64) -> Result<DesignVehicle, ModelError> {
        DesignVehicle::with_scaling(params, mass_kg, &ModelScaling::default())
    }

    /// The design model with its coefficients multiplied by `scaling` (model error).
    pub fn with_scaling(
        params: &VehicleParams,
        mass_kg: f64,
        scaling: &ModelScaling,
    ) -> Result<DesignVehicle, ModelError> {
        check_mass(&params.mass, mass_kg)?;
        scaling.validate("scaling")?;
        let aero = params.aero.scaled(scaling);
        Ok(DesignVehicle {
            environment: params.environment,
            geometry: params.geometry,
            derived: Derived::new(&aero, &params.geometry, &params.mass, mass_kg),
            aero,
            propulsion: PropulsionParams {
                thrust_base_n_m3_per_kg: params.propulsion.thrust_base_n_m3_per_kg * scaling.thrust,
                thrust_alpha_n_m3_per_kg_rad: params.propulsion.thrust_alpha_n_m3_per_kg_rad
                    * scaling.thrust,
            },
            mass: params.mass,
            limits: params.limits,
            envelope: params.envelope,
            mass_kg,
            fuel: Arc::new(params.truth.clone()),
            domain: FlightDomain::new(params),
        })
    }

    /// Changes the mass (the controller's fuel-gauge refresh). Clamped to [dry, initial] mass
    /// because a fuel gauge cannot read outside it.
    pub fn set_mass(&mut self, mass_kg: f64) {
        self.mass_kg = mass_kg.clamp(self.mass.dry_kg, self.mass.initial_kg);
        self.derived = Derived::new(&self.aero, &self.geometry, &self.mass, self.mass_kg);
    }

    /// Pitch inertia at the current mass, `J = J₀ m/m₀`, kg·m².
    #[inline]
    pub fn pitch_inertia(&self) -> f64 {
        self.derived.pitch_inertia
    }

    /// The aerodynamic coefficients (scaled by the model-error case, if any).
    #[inline]
    pub fn aero(&self) -> &AeroParams {
        &self.aero
    }

    /// The propulsion coefficients (scaled).
    #[inline]
    pub fn propulsion(&self) -> &PropulsionParams {
        &self.propulsion
    }

    /// The reference geometry.
    #[inline]
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// The mass properties of the vehicle file.
    #[inline]
    pub fn mass_properties(&self) -> &MassParams {
        &self.mass
    }

    /// The effective lift of point D (cached).
    #[inline]
    pub fn effective_lift(&self) -> EffectiveLift {
        self.derived.effective_lift
    }

    /// `φ(V) = V² S_ref S(V) C_Lα,eff / (2m)`.
    #[inline]
    pub fn phi<D: DualNum<Primitive = f64> + Copy>(&self, speed_mps: D) -> D {
        speed_mps
            * speed_mps
            * self.environment.similitude(speed_mps)
            * self.derived.phi_coefficient
    }

    /// Forces from the aerodynamic variables directly (α, δ rad; q rad/s).
    #[inline]
    pub fn forces_from<D: DualNum<Primitive = f64> + Copy>(
        &self,
        altitude_m: D,
        speed_mps: D,
        alpha: D,
        q: D,
        eta: D,
        delta: D,
    ) -> Forces<D> {
        let env = &self.environment;
        let g = &self.geometry;
        let rho = env.density(altitude_m);
        let qbar_s = rho * speed_mps * speed_mps * (0.5 * g.reference_area_m2);
        let force_scale = qbar_s * env.similitude(speed_mps);
        let cm = design_static_moment_coefficient(&self.aero, alpha, delta)
            + pitch_damping_coefficient(self.aero.cm_q, q, speed_mps.recip(), g.reference_length_m);
        Forces {
            lift_n: force_scale * design_lift_coefficient(&self.aero, alpha, delta),
            drag_n: force_scale * design_drag_coefficient(&self.aero, alpha, delta),
            thrust_n: rho * design_thrust_per_density(&self.propulsion, alpha) * eta,
            thrust_body_n: None,
            pitching_moment_nm: qbar_s * cm * g.reference_length_m,
        }
    }
}

impl Plant for DesignVehicle {
    #[inline]
    fn derivatives<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
    ) -> StateVector<D> {
        let f = self.forces(x, u);
        rigid_body(
            x,
            &f,
            D::from(self.mass_kg),
            D::from(self.pitch_inertia()),
            self.environment.gravity_mps2,
        )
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
        design_trim_guess(self, altitude_m, speed_mps)
    }
}

/// The design model flown with its mass as a state (`--plant design`): the control-oriented
/// forces (the vehicle's stored mass is not used: the flown mass is the state), the vehicle
/// file's fuel burn `ṁ = −T/(g I_sp(M, η))` and no thrust once `m ≤ m_dry`, `J = J₀ m/m₀`.
impl MassStatePlant for DesignVehicle {
    #[inline]
    fn mass_state_derivatives<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &MassStateVector<D>,
        u: &InputVector<D>,
    ) -> (MassStateVector<D>, D) {
        let env = &self.environment;
        let m = x[MASS];
        let burning = m.re() > self.mass.dry_kg;
        let eta = if burning { u[ETA] } else { D::zero() };
        let f = self.forces_from(x[H], x[V], x[THETA] - x[GAMMA], x[Q], eta, u[DELTA]);
        let mdot = if burning {
            let isp = specific_impulse_s(&self.fuel, env.mach(x[V]), eta);
            fuel_flow_kg_s(f.thrust_n, isp, env.gravity_mps2)
        } else {
            D::zero()
        };
        let x5 = SVector::from([x[H], x[V], x[GAMMA], x[THETA], x[Q]]);
        // J = J₀ m / m₀.
        let j = m * self.mass.pitch_inertia_kg_m2 / self.mass.initial_kg;
        let (d, ground) = rigid_body_with_ground_speed(&x5, &f, m, j, env.gravity_mps2);
        (SVector::from([d[0], d[1], d[2], d[3], d[4], mdot]), ground)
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
        "design"
    }

    fn at_mass(&self, mass_kg: f64) -> Result<DesignVehicle, ModelError> {
        check_mass(&self.mass, mass_kg)?;
        let mut v = self.clone();
        v.set_mass(mass_kg);
        Ok(v)
    }
}

/// Closed-form starting point from the control-oriented relations: lift = weight with
/// C_m = 0, throttle = drag / maximal thrust.
pub(super) fn design_trim_guess(v: &DesignVehicle, altitude_m: f64, speed_mps: f64) -> TrimGuess {
    let a = &v.aero;
    let env = &v.environment;
    let qs = env.dynamic_pressure(altitude_m, speed_mps)
        * v.geometry.reference_area_m2
        * env.similitude(speed_mps);
    let cl_needed = v.mass_kg * env.gravity_mps2 / qs;
    let lift = v.effective_lift();
    let alpha = (cl_needed - lift.cl0_eff) / lift.cl_alpha_eff;
    let delta = -(a.cm0 + a.cm_alpha * alpha) / a.cm_delta;
    let f = v.forces_from(altitude_m, speed_mps, alpha, 0.0, 1.0, delta);
    let eta = if f.thrust_n > 0.0 {
        f.drag_n / f.thrust_n
    } else {
        0.5
    };
    TrimGuess {
        alpha_rad: alpha,
        eta,
        delta_rad: delta,
    }
}

impl ForceMoment for DesignVehicle {
    #[inline]
    fn forces<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
    ) -> Forces<D> {
        self.forces_from(x[H], x[V], x[THETA] - x[GAMMA], x[Q], u[ETA], u[DELTA])
    }

    #[inline]
    fn pitch_inertia_kg_m2(&self) -> f64 {
        self.pitch_inertia()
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
