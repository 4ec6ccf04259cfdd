//! `simulate`: a flight composed of the recorder, the tracking statistics and the progress
//! observers, and the summary it produces.

use super::core::{Event, Flight, Progress};
use super::observers::{ProgressObserver, Recorder, TrackingObserver};
use super::sample::Trajectory;
use super::settings::{Integrator, SimulationSettings};
use crate::error::AnalysisError;
use crate::scenario::{Scenario, StartKind};
use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use waverider_design::{ControlLaw, FlightLaw, GainScalar, Gains, LeverMode};
use waverider_model::plant::{GAMMA, H, Q, THETA, V};
use waverider_model::{
    DesignVehicle, InputVector, MassStatePlant, MassStateVector, ModelScaling, VehicleParams, MASS,
};

/// Tracking performance over one reference segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentSummary {
    /// Segment start, s.
    pub start_s: f64,
    /// Segment end, s.
    pub end_s: f64,
    /// Reference altitude, m.
    pub reference_altitude_m: f64,
    /// Reference Mach number.
    pub reference_mach: f64,
    /// h − h₀ at the end of the segment, m (the asymptotic error).
    pub final_altitude_error_m: f64,
    /// M − M₀ at the end of the segment.
    pub final_mach_error: f64,
    /// Mean |h − h₀| over the last 10 % of the segment, m.
    pub mean_abs_altitude_error_last_tenth_m: f64,
    /// Mean |M − M₀| over the last 10 % of the segment.
    pub mean_abs_mach_error_last_tenth: f64,
    /// Fraction of the segment flown at full throttle.
    pub full_throttle_fraction: f64,
    /// Within the criteria's tolerances (default 50 m and 0.01 Mach) at the end of the segment.
    pub converged: bool,
}

/// The final state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FinalState {
    /// Time, s.
    pub t_s: f64,
    /// Altitude, m.
    pub altitude_m: f64,
    /// Mach number.
    pub mach: f64,
    /// Flight-path angle, deg.
    pub gamma_deg: f64,
    /// Angle of attack, deg.
    pub alpha_deg: f64,
    /// Pitch rate, deg/s.
    pub q_deg_s: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Distance flown, km.
    pub distance_km: f64,
}

/// Fractions of the run during which each saturation was active.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct SaturationFractions {
    /// Throttle at a limit.
    pub eta: f64,
    /// Attitude command limited by the AoA bounds.
    pub alpha: f64,
    /// k_θ(θ − θ_c) at ±q̄.
    pub pitch: f64,
    /// Elevator at a limit.
    pub delta: f64,
}

/// The summary of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Model-error case.
    pub case: String,
    /// Simulated plant (`truth` or `design`).
    pub plant: String,
    /// Integrator used.
    pub integrator: Integrator,
    /// Control period, s.
    pub dt_s: f64,
    /// Steps taken.
    pub steps: usize,
    /// Simulated time reached, s.
    pub duration_s: f64,
    /// The run reached the scenario's end.
    pub completed: bool,
    /// The final state.
    pub r#final: FinalState,
    /// Largest AoA over the run, deg.
    pub max_alpha_deg: f64,
    /// Smallest AoA over the run, deg.
    pub min_alpha_deg: f64,
    /// From when the `…_after_1s` peaks are taken: the settling time of the criteria, s
    /// (default 1; the key names keep the default).
    pub settling_time_s: f64,
    /// Largest AoA from the settling time on, deg.
    pub max_alpha_deg_after_1s: f64,
    /// Smallest AoA from the settling time on, deg.
    pub min_alpha_deg_after_1s: f64,
    /// Largest |q|, deg/s.
    pub max_abs_q_deg_s: f64,
    /// Largest |q| from the settling time on, deg/s.
    pub max_abs_q_deg_s_after_1s: f64,
    /// Propellant burnt, kg.
    pub fuel_used_kg: f64,
    /// Saturation activity.
    pub saturation_fractions: SaturationFractions,
    /// Tracking per reference segment.
    pub segments: Vec<SegmentSummary>,
    /// Events (propellant exhausted, domain exit, …).
    pub events: Vec<Event>,
}

/// A run's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulationResult {
    /// The summary.
    pub summary: Summary,
    /// The trajectory (empty when recording is off).
    pub trajectory: Trajectory,
}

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

/// Flies `scenario` with `law` against `plant`, recording the trajectory (unless
/// `settings.record` is off) and the tracking statistics. `progress` is called every 4096
/// control instants and at the end.
///
/// The plant is any [`MassStatePlant`], the law any [`FlightLaw`] (the paper's
/// [`ControlLaw`] from [`build_control_law`], or a user's own).
pub fn simulate<P: MassStatePlant, L: FlightLaw<Gain = f64> + Clone>(
    plant: &P,
    law: L,
    scenario: &Scenario,
    case_name: &str,
    settings: &SimulationSettings,
    progress: impl FnMut(Progress),
) -> Result<SimulationResult, AnalysisError> {
    settings.validate(scenario.duration_s)?;
    let flight = Flight::new(plant, law, scenario, settings.flight)?;
    let sos = flight.speed_of_sound_mps();
    let dt = settings.flight.dt_s;
    let mut tracking = TrackingObserver::new(settings.criteria, scenario);
    let mut progress = ProgressObserver::new(scenario.duration_s, progress);
    let (end, trajectory) = if settings.record {
        let mut recorder = Recorder::new(settings.sample_s, dt, flight.n_steps());
        let end = flight.run(&mut (&mut tracking, &mut recorder, &mut progress))?;
        (end, recorder.into_trajectory())
    } else {
        let end = flight.run(&mut (&mut tracking, &mut progress))?;
        (end, Trajectory::default())
    };
    let x = end.state;
    let peaks = tracking.peaks();
    let summary = Summary {
        scenario: scenario.name.clone(),
        case: case_name.to_string(),
        plant: plant.name().to_string(),
        integrator: settings.flight.integrator,
        dt_s: dt,
        steps: end.steps,
        duration_s: end.t_s,
        completed: end.completed,
        r#final: FinalState {
            t_s: end.t_s,
            altitude_m: x[H],
            mach: x[V] / sos,
            gamma_deg: x[GAMMA].to_degrees(),
            alpha_deg: (x[THETA] - x[GAMMA]).to_degrees(),
            q_deg_s: x[Q].to_degrees(),
            mass_kg: x[MASS],
            distance_km: x[super::core::DISTANCE] / 1000.0,
        },
        max_alpha_deg: peaks.max_alpha_deg,
        min_alpha_deg: peaks.min_alpha_deg,
        settling_time_s: settings.criteria.settling_time_s,
        max_alpha_deg_after_1s: peaks.max_alpha_deg_settled,
        min_alpha_deg_after_1s: peaks.min_alpha_deg_settled,
        max_abs_q_deg_s: peaks.max_abs_q_deg_s,
        max_abs_q_deg_s_after_1s: peaks.max_abs_q_deg_s_settled,
        fuel_used_kg: end.initial_mass_kg - x[MASS],
        saturation_fractions: tracking.saturation_fractions(),
        segments: tracking.segments(scenario, end.t_s),
        events: end.events,
    };
    Ok(SimulationResult {
        summary,
        trajectory,
    })
}
