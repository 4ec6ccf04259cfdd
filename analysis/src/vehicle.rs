//! Choosing a built-in vehicle model at run time and naming an operating point.
//!
//! [`BuiltinVehicle`] dispatches [`Plant`], [`ForceMoment`] and [`MassStatePlant`] to the
//! design or the truth model, so that commands which take `--model design|truth` or
//! `--plant truth|design` call one generic code path (trim, linearisation and flights alike).
//! [`OperatingPoint`] is a request in the units a user types (altitude m, Mach, mass kg);
//! [`OperatingPoint::trim`] validates it against the vehicle file and trims.

use crate::AnalysisError;
use serde::{Deserialize, Serialize};
use waverider_model::num_dual::DualNum;
use waverider_model::plant::{AirData, CoefficientScales, Forces, InputLimits, TrimGuess};
use waverider_model::{
    limit_violations, solve_equilibrium, trim, DesignVehicle, ForceMoment, InputVector,
    LimitViolation, MassStatePlant, MassStateVector, ModelError, ModelKind, Plant, StateVector,
    TrimPoint, TrimSettings, TruthAeroSource, TruthVehicle, VehicleParams,
};

/// One of the two built-in vehicle models, chosen at run time: the one type behind
/// `--model` (trim, linearisation, lever) and `--plant` (the simulated vehicle of a flight).
// One value per request or flight, borrowed by the numerics: the size difference is harmless.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum BuiltinVehicle {
    /// The control-oriented design model (flown with the vehicle file's fuel burn).
    Design(DesignVehicle),
    /// The simulation (truth) model: tables, nonlinear inlet, thrust moment, fuel burn.
    Truth(TruthVehicle),
}

impl BuiltinVehicle {
    /// Builds the chosen model of `params` at `mass_kg` (refused outside [dry, initial] mass);
    /// the truth model takes its coefficients from the tables.
    pub fn new(params: &VehicleParams, kind: ModelKind, mass_kg: f64) -> Result<Self, ModelError> {
        Ok(match kind {
            ModelKind::Design => BuiltinVehicle::Design(DesignVehicle::new(params, mass_kg)?),
            ModelKind::Truth => BuiltinVehicle::Truth(TruthVehicle::new(params, mass_kg)?),
        })
    }

    /// The truth model with its coefficients from `source` (ignored by the design model).
    pub fn with_truth_aero(self, source: TruthAeroSource) -> Self {
        match self {
            BuiltinVehicle::Truth(t) => BuiltinVehicle::Truth(t.with_aero_source(source)),
            design => design,
        }
    }

    /// Which model this is.
    pub fn kind(&self) -> ModelKind {
        match self {
            BuiltinVehicle::Design(_) => ModelKind::Design,
            BuiltinVehicle::Truth(_) => ModelKind::Truth,
        }
    }
}

macro_rules! dispatch {
    ($self:expr, $v:ident => $e:expr) => {
        match $self {
            BuiltinVehicle::Design($v) => $e,
            BuiltinVehicle::Truth($v) => $e,
        }
    };
}

impl MassStatePlant for BuiltinVehicle {
    #[inline]
    fn mass_state_derivatives<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &MassStateVector<D>,
        u: &InputVector<D>,
    ) -> (MassStateVector<D>, D) {
        dispatch!(self, v => v.mass_state_derivatives(x, u))
    }

    fn check_domain(
        &self,
        x: &MassStateVector<f64>,
        u: &InputVector<f64>,
    ) -> Result<(), ModelError> {
        dispatch!(self, v => v.check_domain(x, u))
    }

    fn dry_mass_kg(&self) -> f64 {
        dispatch!(self, v => v.dry_mass_kg())
    }

    fn name(&self) -> &'static str {
        dispatch!(self, v => MassStatePlant::name(v))
    }

    fn at_mass(&self, mass_kg: f64) -> Result<Self, ModelError> {
        Ok(match self {
            BuiltinVehicle::Design(v) => BuiltinVehicle::Design(v.at_mass(mass_kg)?),
            BuiltinVehicle::Truth(v) => BuiltinVehicle::Truth(MassStatePlant::at_mass(v, mass_kg)?),
        })
    }
}

impl Plant for BuiltinVehicle {
    #[inline]
    fn derivatives<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
    ) -> StateVector<D> {
        dispatch!(self, v => v.derivatives(x, u))
    }

    fn limits(&self) -> InputLimits {
        dispatch!(self, v => v.limits())
    }

    fn mass_kg(&self) -> f64 {
        dispatch!(self, v => v.mass_kg())
    }

    fn check_operating_point(&self, altitude_m: f64, speed_mps: f64) -> Result<(), ModelError> {
        dispatch!(self, v => v.check_operating_point(altitude_m, speed_mps))
    }

    fn trim_guess(&self, altitude_m: f64, speed_mps: f64) -> TrimGuess {
        dispatch!(self, v => v.trim_guess(altitude_m, speed_mps))
    }
}

impl ForceMoment for BuiltinVehicle {
    #[inline]
    fn forces<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
    ) -> Forces<D> {
        dispatch!(self, v => v.forces(x, u))
    }

    fn pitch_inertia_kg_m2(&self) -> f64 {
        dispatch!(self, v => v.pitch_inertia_kg_m2())
    }

    fn coefficient_scales(&self, altitude_m: f64, speed_mps: f64) -> Option<CoefficientScales> {
        dispatch!(self, v => v.coefficient_scales(altitude_m, speed_mps))
    }

    fn air_data(&self, altitude_m: f64, speed_mps: f64) -> Option<AirData> {
        dispatch!(self, v => v.air_data(altitude_m, speed_mps))
    }
}

/// An operating-point request in user units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatingPoint {
    /// Altitude, m.
    pub altitude_m: f64,
    /// Mach number (speed = Mach × the vehicle file's speed of sound).
    pub mach: f64,
    /// Mass, kg (default: the vehicle file's initial mass).
    pub mass_kg: f64,
}

impl OperatingPoint {
    /// A request at the vehicle's initial mass when `mass_kg` is `None`.
    pub fn new(
        params: &VehicleParams,
        altitude_m: f64,
        mach: f64,
        mass_kg: Option<f64>,
    ) -> OperatingPoint {
        OperatingPoint {
            altitude_m,
            mach,
            mass_kg: mass_kg.unwrap_or(params.mass.initial_kg),
        }
    }

    /// Speed, m/s.
    pub fn speed_mps(&self, params: &VehicleParams) -> f64 {
        self.mach * params.environment.speed_of_sound_mps
    }

    /// Checks every field (finite, mass within [dry, initial], altitude and Mach in the
    /// envelope), naming the first one that is out.
    pub fn validate(&self, params: &VehicleParams) -> Result<(), ModelError> {
        let e = &params.envelope;
        ModelError::check_range("mach", self.mach, e.mach_min, e.mach_max)?;
        ModelError::check_range(
            "altitude_m",
            self.altitude_m,
            e.altitude_min_m,
            e.altitude_max_m,
        )?;
        ModelError::check_range(
            "mass_kg",
            self.mass_kg,
            params.mass.dry_kg,
            params.mass.initial_kg,
        )
    }

    /// Builds the chosen model at this mass and trims it here (limits checked).
    pub fn trim(
        &self,
        params: &VehicleParams,
        kind: ModelKind,
        settings: &TrimSettings,
    ) -> Result<(BuiltinVehicle, TrimPoint), AnalysisError> {
        self.validate(params)?;
        let vehicle = BuiltinVehicle::new(params, kind, self.mass_kg)?;
        let point = trim(&vehicle, self.altitude_m, self.speed_mps(params), settings)?;
        Ok((vehicle, point))
    }

    /// Builds the chosen model and solves for the equilibrium here **without** refusing it
    /// when it needs a value beyond a limit; the violated limits are returned alongside
    /// (used by the lever, which exists whether or not the throttle suffices).
    pub fn equilibrium(
        &self,
        params: &VehicleParams,
        kind: ModelKind,
        settings: &TrimSettings,
    ) -> Result<(BuiltinVehicle, TrimPoint, Vec<LimitViolation>), AnalysisError> {
        self.validate(params)?;
        let vehicle = BuiltinVehicle::new(params, kind, self.mass_kg)?;
        let point = solve_equilibrium(
            &vehicle,
            self.altitude_m,
            self.speed_mps(params),
            None,
            settings,
        )?;
        let violations = limit_violations(&vehicle, &point);
        Ok((vehicle, point, violations))
    }
}

/// The paper's reference schedule: 20 km at Mach 4 to 30 km at Mach 8, linear in Mach,
/// `h = 20 000 + 2 500 (M − 4)` m, clamped to [20 km, 30 km] and then to the vehicle's
/// altitude envelope. Used as the default altitude of `waverider lever`.
pub fn reference_altitude_m(params: &VehicleParams, mach: f64) -> f64 {
    let h = (20_000.0 + 2_500.0 * (mach - 4.0)).clamp(20_000.0, 30_000.0);
    h.clamp(
        params.envelope.altitude_min_m,
        params.envelope.altitude_max_m,
    )
}
