//! [`BuiltinVehicle`]: the one run-time choice between the two built-in vehicle models.
//! It dispatches [`Plant`], [`ForceMoment`] and [`MassStatePlant`] to the design or the truth
//! model, so that commands which take `--model design|truth` or `--plant truth|design` call
//! one generic code path (trim, linearisation and flights alike).

use waverider_model::num_dual::DualNum;
use waverider_model::plant::{AirData, CoefficientScales, Forces, InputLimits, TrimGuess};
use waverider_model::{
    DesignVehicle, ForceMoment, InputVector, MassStatePlant, MassStateVector, ModelError,
    ModelKind, Plant, StateVector, TruthAeroSource, TruthVehicle, VehicleParams,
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
