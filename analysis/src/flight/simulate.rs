//! `simulate`: a flight composed of the recorder, the tracking statistics and the progress
//! observers, and the summary it produces.

use super::core::{Event, Flight, Observer, Progress, StepView};
use super::observers::{
    ProgressObserver, Recorder, SaturationFractions, SegmentSummary, TrackingObserver,
};
use super::sample::Trajectory;
use super::settings::{Integrator, SimulationSettings};
use crate::error::AnalysisError;
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};
use waverider_design::FlightLaw;
use waverider_model::plant::{GAMMA, H, Q, THETA, V};
use waverider_model::{MassStatePlant, MASS};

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
    /// The law that flew ([`FlightLaw::name`]; left out of the JSON for the paper's).
    #[serde(default = "paper_law_name", skip_serializing_if = "is_paper_law")]
    pub law: String,
    /// The law's own states at the last control instant ([`FlightLaw::state_names`]: the
    /// integral law's estimates), empty for the paper's law.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub final_law_states: Vec<(String, f64)>,
    /// The labels of the recorded columns w0, w1, w2 ([`FlightLaw::lyapunov_labels`]; left
    /// out of the JSON when they are the paper's).
    #[serde(
        default = "paper_lyapunov_labels",
        skip_serializing_if = "is_paper_lyapunov_labels"
    )]
    pub lyapunov_labels: [String; 3],
}

fn paper_lyapunov_labels() -> [String; 3] {
    waverider_design::PAPER_LYAPUNOV_LABELS.map(String::from)
}

fn is_paper_lyapunov_labels(labels: &[String; 3]) -> bool {
    *labels == paper_lyapunov_labels()
}

/// The default of a result's `law` field (serde): the paper's law.
pub(crate) fn paper_law_name() -> String {
    "paper".into()
}

/// A result's `law` field is left out of the JSON for the paper's law (serde).
pub(crate) fn is_paper_law(name: &String) -> bool {
    name == "paper"
}

/// Keeps the law's own states at the last control instant it saw (no allocation after
/// the first instant).
#[derive(Debug, Default)]
struct LawStates {
    names: &'static [&'static str],
    values: Vec<f64>,
}

impl Observer for LawStates {
    #[inline]
    fn step(&mut self, v: &StepView<'_>) {
        self.names = v.law.state_names();
        self.values.clear();
        self.values.extend_from_slice(v.law.states());
    }
}

impl LawStates {
    fn named(&self) -> Vec<(String, f64)> {
        self.names
            .iter()
            .zip(&self.values)
            .map(|(n, x)| (n.to_string(), *x))
            .collect()
    }
}

/// A run's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulationResult {
    /// The summary.
    pub summary: Summary,
    /// The trajectory (empty when recording is off).
    pub trajectory: Trajectory,
}

/// Flies `scenario` with `law` against `plant`, recording the trajectory (unless
/// `settings.record` is off) and the tracking statistics. `progress` is called every 4096
/// control instants and at the end.
///
/// The plant is any [`MassStatePlant`], the law any [`FlightLaw`] (the paper's
/// [`waverider_design::ControlLaw`] from [`super::build_control_law`], or a user's own).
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
    let mut law_states = LawStates::default();
    let law_name = flight.law().name().to_string();
    let lyapunov_labels = flight.law().lyapunov_labels().map(String::from);
    let (end, trajectory) = if settings.record {
        let mut recorder = Recorder::new(settings.sample_s, dt, flight.n_steps());
        let end =
            flight.run(&mut (&mut tracking, &mut recorder, &mut progress, &mut law_states))?;
        (end, recorder.into_trajectory())
    } else {
        let end = flight.run(&mut (&mut tracking, &mut progress, &mut law_states))?;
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
        law: law_name,
        final_law_states: law_states.named(),
        lyapunov_labels,
    };
    Ok(SimulationResult {
        summary,
        trajectory,
    })
}
