//! Closed-loop simulation: the paper's controller flying a simulated vehicle.
//!
//! The state is `(h, V, γ, θ, q, m)` plus the ground distance `ẋ = V cos γ`. At the start of
//! each step the controls are computed from the measured state (perfect measurements) and
//! held through the step (zero-order hold). Fixed-step RK4 (default dt = 0.01 s) or, as the
//! accuracy reference, Dormand–Prince 5(4) with error control over each hold interval. The
//! run stops with an error event on a non-finite state or when the state leaves the model's
//! domain. Buffers are allocated once before the loop: no allocation per step.

use crate::error::AnalysisError;
use crate::integrate::{rk4_step, AdaptiveSettings, Dopri5};
use crate::scenario::{Scenario, StartKind};
use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use waverider_design::{ControlLaw, Gains, LeverMode};
use waverider_model::params::TruthParams;
use waverider_model::plant::{rigid_body_with_ground_speed, GAMMA, H, Q, THETA, V};
use waverider_model::propulsion::{fuel_flow_kg_s, specific_impulse_s};
use waverider_model::trim::{trim, TrimPoint, TrimSettings};
use waverider_model::vehicle::{MassStateVector, MASS};
use waverider_model::{
    DesignVehicle, InputVector, ModelError, ModelScaling, StateVector, TrimError, TruthAeroSource,
    TruthVehicle, VehicleParams,
};

/// A vehicle the simulator can fly: the vector field with the mass as a state.
pub trait SimulatedPlant: Send + Sync {
    /// `(ḣ, V̇, γ̇, θ̇, q̇, ṁ)` at `x = (h, V, γ, θ, q, m)` with inputs `u`, and the ground
    /// speed `V cos γ` (m/s).
    fn derivatives(
        &self,
        x: &MassStateVector<f64>,
        u: &InputVector<f64>,
    ) -> (MassStateVector<f64>, f64);
    /// Refuses states outside the model's domain, naming the quantity.
    fn check_domain(
        &self,
        x: &MassStateVector<f64>,
        u: &InputVector<f64>,
    ) -> Result<(), ModelError>;
    /// Mass below which there is no propellant, kg.
    fn dry_mass_kg(&self) -> f64;
    /// Trim of this plant at (h m, V m/s) and mass m kg.
    fn trim_at(
        &self,
        altitude_m: f64,
        speed_mps: f64,
        mass_kg: f64,
    ) -> Result<TrimPoint, TrimError>;
    /// Name for reports (`truth`, `design`, …).
    fn name(&self) -> &'static str;
}

impl SimulatedPlant for TruthVehicle {
    #[inline]
    fn derivatives(
        &self,
        x: &MassStateVector<f64>,
        u: &InputVector<f64>,
    ) -> (MassStateVector<f64>, f64) {
        self.derivatives_with_ground_speed(x, u)
    }
    fn check_domain(
        &self,
        x: &MassStateVector<f64>,
        u: &InputVector<f64>,
    ) -> Result<(), ModelError> {
        TruthVehicle::check_domain(self, x, u)
    }
    fn dry_mass_kg(&self) -> f64 {
        self.mass.dry_kg
    }
    fn trim_at(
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
    fn name(&self) -> &'static str {
        "truth"
    }
}

/// The design model flown as the simulated vehicle (`--plant design`): the control-oriented
/// aerodynamics and thrust, with the truth model's fuel burn so that the mass history is the
/// same kind as in a truth run.
#[derive(Debug, Clone)]
pub struct DesignPlant {
    vehicle: DesignVehicle,
    fuel: TruthParams,
    domain: TruthVehicle,
}

impl DesignPlant {
    /// The unscaled design model of `params`.
    pub fn new(params: &VehicleParams) -> Result<DesignPlant, ModelError> {
        Ok(DesignPlant {
            vehicle: DesignVehicle::new(params, params.mass.initial_kg)?,
            fuel: params.truth.clone(),
            domain: TruthVehicle::new(params, params.mass.initial_kg)?,
        })
    }
}

impl SimulatedPlant for DesignPlant {
    #[inline]
    fn derivatives(
        &self,
        x: &MassStateVector<f64>,
        u: &InputVector<f64>,
    ) -> (MassStateVector<f64>, f64) {
        let v = &self.vehicle;
        let env = &v.environment;
        let m = x[MASS];
        let burning = m > v.mass_properties().dry_kg;
        let eta = if burning { u[0] } else { 0.0 };
        let f = v.forces_from(x[H], x[V], x[THETA] - x[GAMMA], x[Q], eta, u[1]);
        let mdot = if burning {
            let isp = specific_impulse_s(&self.fuel, env.mach(x[V]), eta);
            fuel_flow_kg_s(f.thrust_n, isp, env.gravity_mps2)
        } else {
            0.0
        };
        let x5 = SVector::from([x[0], x[1], x[2], x[3], x[4]]);
        let j = v.mass_properties().pitch_inertia_at(m);
        let (d, ground) = rigid_body_with_ground_speed(&x5, &f, m, j, env.gravity_mps2);
        (SVector::from([d[0], d[1], d[2], d[3], d[4], mdot]), ground)
    }
    fn check_domain(
        &self,
        x: &MassStateVector<f64>,
        u: &InputVector<f64>,
    ) -> Result<(), ModelError> {
        self.domain.check_domain(x, u)
    }
    fn dry_mass_kg(&self) -> f64 {
        self.vehicle.mass_properties().dry_kg
    }
    fn trim_at(
        &self,
        altitude_m: f64,
        speed_mps: f64,
        mass_kg: f64,
    ) -> Result<TrimPoint, TrimError> {
        let mut v = self.vehicle.clone();
        let mp = v.mass_properties();
        ModelError::check_range("mass_kg", mass_kg, mp.dry_kg, mp.initial_kg)?;
        v.set_mass(mass_kg);
        trim(&v, altitude_m, speed_mps, &TrimSettings::default())
    }
    fn name(&self) -> &'static str {
        "design"
    }
}

/// The simulated vehicle chosen at run time.
// One value per run, built once and borrowed by the loop: the size difference is harmless.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum SimPlant {
    /// The truth model.
    Truth(TruthVehicle),
    /// The design model with fuel burn.
    Design(DesignPlant),
}

impl SimPlant {
    /// The truth model with its coefficients from `truth_aero` (`Some`), or the design model
    /// of `params` (`None`), at `mass_kg`.
    pub fn new(
        params: &VehicleParams,
        truth_aero: Option<TruthAeroSource>,
        mass_kg: f64,
    ) -> Result<SimPlant, ModelError> {
        Ok(if let Some(source) = truth_aero {
            SimPlant::Truth(TruthVehicle::new(params, mass_kg)?.with_aero_source(source))
        } else {
            SimPlant::Design(DesignPlant::new(params)?)
        })
    }
}

macro_rules! dispatch {
    ($self:expr, $p:ident => $e:expr) => {
        match $self {
            SimPlant::Truth($p) => $e,
            SimPlant::Design($p) => $e,
        }
    };
}

impl SimulatedPlant for SimPlant {
    #[inline]
    fn derivatives(
        &self,
        x: &MassStateVector<f64>,
        u: &InputVector<f64>,
    ) -> (MassStateVector<f64>, f64) {
        dispatch!(self, p => SimulatedPlant::derivatives(p, x, u))
    }
    fn check_domain(
        &self,
        x: &MassStateVector<f64>,
        u: &InputVector<f64>,
    ) -> Result<(), ModelError> {
        dispatch!(self, p => SimulatedPlant::check_domain(p, x, u))
    }
    fn dry_mass_kg(&self) -> f64 {
        dispatch!(self, p => p.dry_mass_kg())
    }
    fn trim_at(
        &self,
        altitude_m: f64,
        speed_mps: f64,
        mass_kg: f64,
    ) -> Result<TrimPoint, TrimError> {
        dispatch!(self, p => p.trim_at(altitude_m, speed_mps, mass_kg))
    }
    fn name(&self) -> &'static str {
        dispatch!(self, p => p.name())
    }
}

/// Which integrator advances the plant over each hold interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Integrator {
    /// Classic fixed-step RK4, one step per hold interval.
    Rk4,
    /// Dormand–Prince 5(4) with error control inside each hold interval.
    Dopri5 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
    },
}

/// Simulation settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSettings {
    /// Control period and RK4 step, s (default 0.01).
    pub dt_s: f64,
    /// Integrator (default RK4).
    pub integrator: Integrator,
    /// Record one sample every this many seconds (default: every step).
    pub sample_s: Option<f64>,
    /// Period of the controller's mass (fuel-gauge) refresh, s (default 10).
    pub mass_refresh_s: f64,
    /// Lever of point D: frozen at the reference speed (default) or following V.
    pub lever_mode: LeverMode,
    /// Keep the trajectory (default true); false keeps only the summary.
    pub record: bool,
}

impl Default for SimulationSettings {
    fn default() -> Self {
        SimulationSettings {
            dt_s: 0.01,
            integrator: Integrator::Rk4,
            sample_s: None,
            mass_refresh_s: 10.0,
            lever_mode: LeverMode::Reference,
            record: true,
        }
    }
}

impl SimulationSettings {
    /// Refuses non-positive or non-finite periods, naming them.
    pub fn validate(&self, duration_s: f64) -> Result<(), AnalysisError> {
        let bad = |name: &str, v: f64, reason: &str| AnalysisError::InvalidInput {
            name: name.into(),
            value: v,
            reason: reason.into(),
        };
        if !(self.dt_s.is_finite() && self.dt_s > 0.0 && self.dt_s <= 1.0) {
            return Err(bad("dt_s", self.dt_s, "must lie in (0, 1] s"));
        }
        if duration_s / self.dt_s > 5e7 {
            return Err(bad("dt_s", self.dt_s, "would need more than 5e7 steps"));
        }
        if let Some(s) = self.sample_s {
            if !(s.is_finite() && s >= self.dt_s) {
                return Err(bad("sample_s", s, "must be at least dt_s"));
            }
        }
        if !(self.mass_refresh_s.is_finite() && self.mass_refresh_s >= self.dt_s) {
            return Err(bad(
                "mass_refresh_s",
                self.mass_refresh_s,
                "must be at least dt_s",
            ));
        }
        if let Integrator::Dopri5 { rtol, atol } = self.integrator {
            AdaptiveSettings {
                rtol,
                atol,
                ..AdaptiveSettings::default()
            }
            .validate()?;
        }
        Ok(())
    }
}

/// The recorded trajectory, one entry per sample (struct of arrays, preallocated).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Time, s.
    pub t_s: Vec<f64>,
    /// Altitude, m.
    pub altitude_m: Vec<f64>,
    /// Speed, m/s.
    pub speed_mps: Vec<f64>,
    /// Mach number.
    pub mach: Vec<f64>,
    /// Flight-path angle γ (centre of mass), deg.
    pub gamma_deg: Vec<f64>,
    /// Pitch attitude, deg.
    pub theta_deg: Vec<f64>,
    /// Angle of attack, deg.
    pub alpha_deg: Vec<f64>,
    /// Pitch rate, deg/s.
    pub q_deg_s: Vec<f64>,
    /// Throttle applied over the following step.
    pub eta: Vec<f64>,
    /// Elevator applied over the following step, deg.
    pub delta_deg: Vec<f64>,
    /// Mass, kg.
    pub mass_kg: Vec<f64>,
    /// W₀ (29).
    pub w0: Vec<f64>,
    /// W₁ (35).
    pub w1: Vec<f64>,
    /// W₂ (38).
    pub w2: Vec<f64>,
    /// Ground distance flown, km.
    pub distance_km: Vec<f64>,
    /// Reference altitude, m.
    pub reference_altitude_m: Vec<f64>,
    /// Reference Mach number.
    pub reference_mach: Vec<f64>,
    /// Attitude command θ_c, deg.
    pub theta_c_deg: Vec<f64>,
    /// Active saturations as bits: 1 η, 2 AoA (θ_c), 4 k_θ, 8 δ.
    pub saturation_bits: Vec<u8>,
}

impl Trajectory {
    fn with_capacity(n: usize) -> Trajectory {
        let v = || Vec::with_capacity(n);
        Trajectory {
            t_s: v(),
            altitude_m: v(),
            speed_mps: v(),
            mach: v(),
            gamma_deg: v(),
            theta_deg: v(),
            alpha_deg: v(),
            q_deg_s: v(),
            eta: v(),
            delta_deg: v(),
            mass_kg: v(),
            w0: v(),
            w1: v(),
            w2: v(),
            distance_km: v(),
            reference_altitude_m: v(),
            reference_mach: v(),
            theta_c_deg: v(),
            saturation_bits: Vec::with_capacity(n),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// True if nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }
}

/// What happened during a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// The propellant is gone: thrust is zero from here on.
    PropellantExhausted,
    /// The state left the model's domain; the run stopped.
    DomainExit,
    /// A state became NaN or infinite; the run stopped.
    NonFinite,
    /// The integrator failed; the run stopped.
    IntegratorFailure,
    /// The controller refused a reference; the run stopped.
    ReferenceRefused,
    /// The controller's model cannot trim at the reference inside the AoA limits (the
    /// AoA saturation holds the command at the limit); the run goes on.
    ReferenceBeyondAlphaLimits,
}

/// An event with its time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Time, s.
    pub t_s: f64,
    /// What happened.
    pub kind: EventKind,
    /// Details, naming the quantity and the limit.
    pub message: String,
}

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
    /// Within 50 m and 0.01 Mach at the end of the segment.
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
    /// Largest AoA after the first second, deg.
    pub max_alpha_deg_after_1s: f64,
    /// Smallest AoA after the first second, deg.
    pub min_alpha_deg_after_1s: f64,
    /// Largest |q|, deg/s.
    pub max_abs_q_deg_s: f64,
    /// Largest |q| after the first second, deg/s.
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

/// Progress report passed to the observer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Simulated time, s.
    pub t_s: f64,
    /// Scenario duration, s.
    pub duration_s: f64,
}

/// The controller of a scenario: the design model scaled by `case`, at the start mass,
/// tracking the first reference.
pub fn build_control_law(
    params: &VehicleParams,
    scenario: &Scenario,
    case: &ModelScaling,
    gains: Gains,
    lever_mode: LeverMode,
) -> Result<ControlLaw, AnalysisError> {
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
pub fn initial_conditions<P: SimulatedPlant>(
    plant: &P,
    params: &VehicleParams,
    scenario: &Scenario,
) -> Result<(MassStateVector<f64>, InputVector<f64>), AnalysisError> {
    let a = params.environment.speed_of_sound_mps;
    let s = &scenario.start;
    let r0 = &scenario.references[0];
    // A trimmed start holds its own trim inputs; a free start holds the trim inputs of the
    // simulated plant at the first reference. One trim either way.
    let (x0, u0) = match s.kind {
        StartKind::Trimmed => {
            let t = plant.trim_at(s.altitude_m, s.mach * a, s.mass_kg)?;
            let x = t.state();
            (
                SVector::from([x[0], x[1], x[2], x[3], x[4], s.mass_kg]),
                t.input(),
            )
        }
        StartKind::Free => {
            let r = plant.trim_at(r0.altitude_m, r0.mach * a, s.mass_kg)?;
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

/// Per-segment accumulators.
#[derive(Clone, Copy, Default)]
struct SegmentAcc {
    steps: usize,
    full_throttle_steps: usize,
    tail_steps: usize,
    tail_abs_h: f64,
    tail_abs_mach: f64,
    last_h_err: f64,
    last_mach_err: f64,
}

/// Flies `scenario` with `law` against `plant`. `progress` is called every few thousand steps.
pub fn simulate<P: SimulatedPlant>(
    plant: &P,
    params: &VehicleParams,
    mut law: ControlLaw,
    scenario: &Scenario,
    case_name: &str,
    settings: &SimulationSettings,
    mut progress: impl FnMut(Progress),
) -> Result<SimulationResult, AnalysisError> {
    settings.validate(scenario.duration_s)?;
    let dt = settings.dt_s;
    let sos = params.environment.speed_of_sound_mps;
    let n_steps = (scenario.duration_s / dt).round() as usize;
    let stride = settings
        .sample_s
        .map(|s| ((s / dt).round() as usize).max(1))
        .unwrap_or(1);
    let refresh_steps = ((settings.mass_refresh_s / dt).round() as usize).max(1);
    let switch_steps: Vec<usize> = scenario
        .references
        .iter()
        .map(|r| (r.t_s / dt).round() as usize)
        .collect();

    let (x0, mut u) = initial_conditions(plant, params, scenario)?;
    let m0 = x0[MASS];
    let mut x: SVector<f64, 7> = SVector::from([x0[0], x0[1], x0[2], x0[3], x0[4], x0[5], 0.0]);
    let dry = plant.dry_mass_kg();
    let mut traj = if settings.record {
        Trajectory::with_capacity(n_steps / stride + 2)
    } else {
        Trajectory::default()
    };
    let mut events = Vec::new();
    let mut segments = vec![SegmentAcc::default(); scenario.references.len()];
    let mut seg = 0usize;
    let mut stats = RunStats::new();
    let mut sat_steps = [0usize; 4];
    let mut dopri = match settings.integrator {
        Integrator::Dopri5 { rtol, atol } => Some(Dopri5::<7>::new(AdaptiveSettings {
            rtol,
            atol,
            ..AdaptiveSettings::default()
        })?),
        Integrator::Rk4 => None,
    };
    let mut propellant_flagged = x[MASS] <= dry;
    let (_, eta_max) = law.limits().eta;
    let mut steps_done = 0usize;
    let mut completed = true;
    flag_reference(&law, 0.0, &mut events);

    for k in 0..=n_steps {
        let t = k as f64 * dt;
        // Reference schedule.
        while seg + 1 < switch_steps.len() && k >= switch_steps[seg + 1] {
            seg += 1;
            let r = scenario.references[seg];
            if let Err(e) = law.set_reference(r.altitude_m, r.mach * sos) {
                events.push(Event {
                    t_s: t,
                    kind: EventKind::ReferenceRefused,
                    message: e.to_string(),
                });
                completed = false;
            } else {
                flag_reference(&law, t, &mut events);
            }
        }
        if !completed {
            break;
        }
        if k > 0 && k % refresh_steps == 0 {
            law.set_mass(x[MASS]);
        }
        let x5: StateVector<f64> = SVector::from([x[0], x[1], x[2], x[3], x[4]]);
        let out = law.control(&x5, &u);
        u = SVector::from([out.eta, out.delta_rad]);

        let r = scenario.references[seg];
        let alpha_deg = (x[THETA] - x[GAMMA]).to_degrees();
        let mach = x[V] / sos;
        let q_deg = x[Q].to_degrees();
        stats.observe(t, alpha_deg, q_deg);
        let sat = &out.saturations;
        for (i, on) in [sat.eta, sat.alpha, sat.pitch, sat.delta]
            .iter()
            .enumerate()
        {
            sat_steps[i] += *on as usize;
        }
        // Segment accumulators.
        {
            let acc = &mut segments[seg];
            let seg_start = switch_steps[seg];
            let seg_end = switch_steps.get(seg + 1).copied().unwrap_or(n_steps);
            acc.steps += 1;
            acc.full_throttle_steps += (out.eta >= eta_max) as usize;
            acc.last_h_err = x[H] - r.altitude_m;
            acc.last_mach_err = mach - r.mach;
            if k * 10 >= seg_start * 10 + (seg_end - seg_start) * 9 {
                acc.tail_steps += 1;
                acc.tail_abs_h += acc.last_h_err.abs();
                acc.tail_abs_mach += acc.last_mach_err.abs();
            }
        }
        if settings.record && (k % stride == 0 || k == n_steps) {
            let [w0, w1, w2] = law.lyapunov_values(&x5, &out);
            traj.t_s.push(t);
            traj.altitude_m.push(x[H]);
            traj.speed_mps.push(x[V]);
            traj.mach.push(mach);
            traj.gamma_deg.push(x[GAMMA].to_degrees());
            traj.theta_deg.push(x[THETA].to_degrees());
            traj.alpha_deg.push(alpha_deg);
            traj.q_deg_s.push(q_deg);
            traj.eta.push(out.eta);
            traj.delta_deg.push(out.delta_rad.to_degrees());
            traj.mass_kg.push(x[MASS]);
            traj.w0.push(w0);
            traj.w1.push(w1);
            traj.w2.push(w2);
            traj.distance_km.push(x[6] / 1000.0);
            traj.reference_altitude_m.push(r.altitude_m);
            traj.reference_mach.push(r.mach);
            traj.theta_c_deg.push(out.theta_c_rad.to_degrees());
            traj.saturation_bits.push(
                sat.eta as u8
                    | (sat.alpha as u8) << 1
                    | (sat.pitch as u8) << 2
                    | (sat.delta as u8) << 3,
            );
        }
        if k == n_steps {
            break;
        }
        if k % 4096 == 0 {
            progress(Progress {
                t_s: t,
                duration_s: scenario.duration_s,
            });
        }

        // Advance one hold interval.
        let mut rhs = |_t: f64, z: &SVector<f64, 7>| -> SVector<f64, 7> {
            let xm: MassStateVector<f64> = SVector::from([z[0], z[1], z[2], z[3], z[4], z[5]]);
            let (d, ground_speed) = plant.derivatives(&xm, &u);
            SVector::from([d[0], d[1], d[2], d[3], d[4], d[5], ground_speed])
        };
        let next = match dopri.as_mut() {
            None => Ok(rk4_step(&mut rhs, t, &x, dt)),
            Some(d) => d.integrate(&mut rhs, t, t + dt, &x).map(|(z, _)| z),
        };
        steps_done = k + 1;
        let t_next = t + dt;
        match next {
            Ok(z) => x = z,
            Err(e) => {
                events.push(Event {
                    t_s: t_next,
                    kind: EventKind::IntegratorFailure,
                    message: e.to_string(),
                });
                completed = false;
                break;
            }
        }
        if x[MASS] <= dry {
            x[MASS] = dry;
            if !propellant_flagged {
                propellant_flagged = true;
                events.push(Event {
                    t_s: t_next,
                    kind: EventKind::PropellantExhausted,
                    message: format!("propellant exhausted: mass reached the dry mass {dry} kg; thrust is zero from here on"),
                });
            }
        }
        let xm: MassStateVector<f64> = SVector::from([x[0], x[1], x[2], x[3], x[4], x[5]]);
        if let Err(e) = plant.check_domain(&xm, &u) {
            let kind = if x.iter().all(|v| v.is_finite()) {
                EventKind::DomainExit
            } else {
                EventKind::NonFinite
            };
            events.push(Event {
                t_s: t_next,
                kind,
                message: format!("the state left the model's domain: {e}"),
            });
            completed = false;
            break;
        }
    }
    progress(Progress {
        t_s: steps_done as f64 * dt,
        duration_s: scenario.duration_s,
    });

    let t_end = steps_done as f64 * dt;
    let seg_summaries = scenario
        .references
        .iter()
        .enumerate()
        .filter(|(i, _)| segments[*i].steps > 0)
        .map(|(i, r)| {
            let a = &segments[i];
            let end_s = scenario
                .references
                .get(i + 1)
                .map(|n| n.t_s)
                .unwrap_or(scenario.duration_s)
                .min(t_end);
            let tail = a.tail_steps.max(1) as f64;
            SegmentSummary {
                start_s: r.t_s,
                end_s,
                reference_altitude_m: r.altitude_m,
                reference_mach: r.mach,
                final_altitude_error_m: a.last_h_err,
                final_mach_error: a.last_mach_err,
                mean_abs_altitude_error_last_tenth_m: a.tail_abs_h / tail,
                mean_abs_mach_error_last_tenth: a.tail_abs_mach / tail,
                full_throttle_fraction: a.full_throttle_steps as f64 / a.steps as f64,
                converged: a.last_h_err.abs() <= 50.0 && a.last_mach_err.abs() <= 0.01,
            }
        })
        .collect();
    let n_ctrl = stats.n.max(1) as f64;
    let summary = Summary {
        scenario: scenario.name.clone(),
        case: case_name.to_string(),
        plant: plant.name().to_string(),
        integrator: settings.integrator,
        dt_s: dt,
        steps: steps_done,
        duration_s: t_end,
        completed,
        r#final: FinalState {
            t_s: t_end,
            altitude_m: x[H],
            mach: x[V] / sos,
            gamma_deg: x[GAMMA].to_degrees(),
            alpha_deg: (x[THETA] - x[GAMMA]).to_degrees(),
            q_deg_s: x[Q].to_degrees(),
            mass_kg: x[MASS],
            distance_km: x[6] / 1000.0,
        },
        max_alpha_deg: stats.max_alpha,
        min_alpha_deg: stats.min_alpha,
        max_alpha_deg_after_1s: stats.max_alpha_late,
        min_alpha_deg_after_1s: stats.min_alpha_late,
        max_abs_q_deg_s: stats.max_q,
        max_abs_q_deg_s_after_1s: stats.max_q_late,
        fuel_used_kg: m0 - x[MASS],
        saturation_fractions: SaturationFractions {
            eta: sat_steps[0] as f64 / n_ctrl,
            alpha: sat_steps[1] as f64 / n_ctrl,
            pitch: sat_steps[2] as f64 / n_ctrl,
            delta: sat_steps[3] as f64 / n_ctrl,
        },
        segments: seg_summaries,
        events,
    };
    Ok(SimulationResult {
        summary,
        trajectory: traj,
    })
}

fn flag_reference(law: &ControlLaw, t_s: f64, events: &mut Vec<Event>) {
    let r = law.reference();
    if !r.trim_within_alpha_limits {
        let (lo, hi) = law.limits().alpha_rad;
        events.push(Event {
            t_s,
            kind: EventKind::ReferenceBeyondAlphaLimits,
            message: format!(
                "the controller's model trims the reference ({} m, {:.0} m/s) at alpha = {:.2} deg, outside [{:.1}, {:.1}] deg: the AoA saturation holds the command",
                r.altitude_m,
                r.speed_mps,
                r.theta0_rad.to_degrees(),
                lo.to_degrees(),
                hi.to_degrees()
            ),
        });
    }
}

struct RunStats {
    n: usize,
    max_alpha: f64,
    min_alpha: f64,
    max_alpha_late: f64,
    min_alpha_late: f64,
    max_q: f64,
    max_q_late: f64,
}

impl RunStats {
    fn new() -> RunStats {
        RunStats {
            n: 0,
            max_alpha: f64::NEG_INFINITY,
            min_alpha: f64::INFINITY,
            max_alpha_late: f64::NEG_INFINITY,
            min_alpha_late: f64::INFINITY,
            max_q: 0.0,
            max_q_late: 0.0,
        }
    }

    #[inline]
    fn observe(&mut self, t: f64, alpha_deg: f64, q_deg: f64) {
        self.n += 1;
        self.max_alpha = self.max_alpha.max(alpha_deg);
        self.min_alpha = self.min_alpha.min(alpha_deg);
        self.max_q = self.max_q.max(q_deg.abs());
        if t >= 1.0 {
            self.max_alpha_late = self.max_alpha_late.max(alpha_deg);
            self.min_alpha_late = self.min_alpha_late.min(alpha_deg);
            self.max_q_late = self.max_q_late.max(q_deg.abs());
        }
    }
}
