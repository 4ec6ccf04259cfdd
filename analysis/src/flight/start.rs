//! The start of a flight: the paper's law for a scenario, and the initial state and held
//! inputs on the simulated plant.

use crate::error::AnalysisError;
use crate::scenario::{Scenario, StartKind};
use nalgebra::SVector;
use waverider_design::{ControlLaw, GainScalar, Gains, LeverMode};
use waverider_model::{
    DesignVehicle, InputVector, MassStatePlant, MassStateVector, ModelScaling, VehicleParams,
};

/// The controller of a scenario: the design model scaled by `case`, at the start mass,
/// tracking the first reference.
pub fn build_control_law<G: GainScalar>(
    params: &VehicleParams,
    scenario: &Scenario,
    case: &ModelScaling,
    gains: Gains<G>,
    lever_mode: LeverMode,
) -> Result<ControlLaw<G>, AnalysisError> {
    let start = StartDesign::of(params, scenario, case)?;
    Ok(ControlLaw::new(
        start.model,
        gains,
        lever_mode,
        start.altitude_m,
        start.speed_mps,
    )?)
}

/// What the controller of a scenario's flight is designed on: `params`' design model scaled
/// by `case` (the controller's model error) at the scenario's start mass, and the first
/// reference (h₀, V₀ = Mach × the vehicle's speed of sound). Any law's [`super::LawDesign`]
/// starts here.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct StartDesign {
    /// The controller's model.
    pub model: DesignVehicle,
    /// h₀, m.
    pub altitude_m: f64,
    /// V₀, m/s.
    pub speed_mps: f64,
}

impl StartDesign {
    /// The start design of `scenario` under `case`.
    pub fn of(
        params: &VehicleParams,
        scenario: &Scenario,
        case: &ModelScaling,
    ) -> Result<StartDesign, AnalysisError> {
        let r0 = &scenario.references[0];
        Ok(StartDesign {
            model: DesignVehicle::with_scaling(params, scenario.start.mass_kg, case)?,
            altitude_m: r0.altitude_m,
            speed_mps: r0.mach * params.environment.speed_of_sound_mps,
        })
    }
}

/// Initial state and held inputs of a scenario on `plant`.
pub fn initial_conditions<P: MassStatePlant>(
    plant: &P,
    speed_of_sound_mps: f64,
    scenario: &Scenario,
) -> Result<(MassStateVector<f64>, InputVector<f64>), AnalysisError> {
    let a = speed_of_sound_mps;
    let s = &scenario.start;
    let r0 = &scenario.references[0];
    // A trimmed start holds its own trim inputs; a free start holds the trim inputs of the
    // simulated plant at the first reference. One trim either way.
    let (x0, u0) = match s.kind {
        StartKind::Trimmed => {
            let t = plant.trim_at_mass(s.altitude_m, s.mach * a, s.mass_kg)?;
            let x = t.state();
            (
                SVector::from([x[0], x[1], x[2], x[3], x[4], s.mass_kg]),
                t.input(),
            )
        }
        StartKind::Free => {
            let r = plant.trim_at_mass(r0.altitude_m, r0.mach * a, s.mass_kg)?;
            let x = SVector::from([
                s.altitude_m,
                s.mach * a,
                s.gamma_deg.unwrap_or(0.0).to_radians(),
                s.theta_deg.unwrap_or(0.0).to_radians(),
                s.q_deg_s.unwrap_or(0.0).to_radians(),
                s.mass_kg,
            ]);
            (x, r.input())
        }
    };
    Ok((x0, u0))
}
