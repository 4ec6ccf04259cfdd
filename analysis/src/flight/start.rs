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
    let model = DesignVehicle::with_scaling(params, scenario.start.mass_kg, case)?;
    let r0 = &scenario.references[0];
    let v0 = r0.mach * params.environment.speed_of_sound_mps;
    Ok(ControlLaw::new(
        model,
        gains,
        lever_mode,
        r0.altitude_m,
        v0,
    )?)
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
