//! The whole workbench from Rust, on a truth plant of one's own: no CLI, no files.
//!
//! The user's plant is the design model of the embedded vehicle with 10 % more drag and a
//! pitching moment 10 % less effective than the controller believes, written through the
//! public plant traits ([`Plant`], [`ForceMoment`] of the wrapped model, [`MassStatePlant`]).
//! On it: trim, fly the altitude step with the paper's law, verify the Lyapunov functions
//! along that flight, check a region of the controller's model, tune the paper's gains
//! against the user's plant, and run a 100-run campaign.
//!
//! ```text
//! cargo run --release --features examples --example whole_workbench
//! ```

use nalgebra::SVector;
use num_dual::DualNum;
use waverider_analysis::flight::{
    build_control_law, simulate, PaperLaw, SimulationSettings, Summary,
};
use waverider_analysis::montecarlo::{run_campaign, summarise, Campaign, CampaignProblem};
use waverider_analysis::scenario::Scenario;
use waverider_analysis::tune::{LawTuningProblem, Targets, TuneSettings, TuneStatus};
use waverider_analysis::verify::{verify_flight, Outcome, RegionProblem, VerifyFlightSettings};
use waverider_analysis::{AnalysisError, OperatingPoint};
use waverider_design::{Gains, LeverMode};
use waverider_model::plant::{Q, V};
use waverider_model::{
    DesignVehicle, ForceMoment, InputLimits, InputVector, MassStatePlant, MassStateVector,
    ModelError, ModelScaling, Plant, StateVector, TrimGuess, TrimPoint, VehicleParams, MASS,
};

/// The design model with the drag multiplied by `drag_factor` and the pitching moment by
/// `moment_factor`: `m V̇ += −(k_D − 1) D`, `J q̇ += (k_M − 1) M_y` on top of (11).
#[derive(Debug, Clone)]
pub struct MisjudgedPlant {
    inner: DesignVehicle,
    drag_factor: f64,
    moment_factor: f64,
    /// J₀ / m₀ of the vehicle file (J = J₀ m / m₀ along a flight), m².
    inertia_per_mass: f64,
}

impl MisjudgedPlant {
    /// +10 % drag, −10 % pitching-moment effectiveness, at `mass_kg`.
    pub fn new(params: &VehicleParams, mass_kg: f64) -> Result<MisjudgedPlant, ModelError> {
        Ok(MisjudgedPlant {
            inner: DesignVehicle::new(params, mass_kg)?,
            drag_factor: 1.1,
            moment_factor: 0.9,
            inertia_per_mass: params.mass.pitch_inertia_kg_m2 / params.mass.initial_kg,
        })
    }

    /// Adds the misjudged drag and moment to the rates `xdot` of the state `x` at mass `m`.
    fn correct<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
        m: D,
        xdot: &mut [D],
    ) {
        let f = self.inner.forces(x, u);
        let j = m * self.inertia_per_mass;
        xdot[V] -= f.drag_n * (self.drag_factor - 1.0) / m;
        xdot[Q] += f.pitching_moment_nm * (self.moment_factor - 1.0) / j;
    }
}

impl Plant for MisjudgedPlant {
    fn derivatives<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &StateVector<D>,
        u: &InputVector<D>,
    ) -> StateVector<D> {
        let mut d = self.inner.derivatives(x, u);
        self.correct(x, u, D::from(self.inner.mass_kg()), d.as_mut_slice());
        d
    }
    fn limits(&self) -> InputLimits {
        self.inner.limits()
    }
    fn mass_kg(&self) -> f64 {
        self.inner.mass_kg()
    }
    fn check_operating_point(&self, altitude_m: f64, speed_mps: f64) -> Result<(), ModelError> {
        self.inner.check_operating_point(altitude_m, speed_mps)
    }
    fn trim_guess(&self, altitude_m: f64, speed_mps: f64) -> TrimGuess {
        self.inner.trim_guess(altitude_m, speed_mps)
    }
}

impl MassStatePlant for MisjudgedPlant {
    fn mass_state_derivatives<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &MassStateVector<D>,
        u: &InputVector<D>,
    ) -> (MassStateVector<D>, D) {
        let (mut d, ground) = self.inner.mass_state_derivatives(x, u);
        let x5 = SVector::from([x[0], x[1], x[2], x[3], x[4]]);
        self.correct(&x5, u, x[MASS], &mut d.as_mut_slice()[..5]);
        (d, ground)
    }
    fn check_domain(
        &self,
        x: &MassStateVector<f64>,
        u: &InputVector<f64>,
    ) -> Result<(), ModelError> {
        self.inner.check_domain(x, u)
    }
    fn dry_mass_kg(&self) -> f64 {
        self.inner.dry_mass_kg()
    }
    fn name(&self) -> &'static str {
        "misjudged"
    }
    fn at_mass(&self, mass_kg: f64) -> Result<MisjudgedPlant, ModelError> {
        Ok(MisjudgedPlant {
            inner: self.inner.at_mass(mass_kg)?,
            ..self.clone()
        })
    }
}

/// What the tour found on a plant.
#[derive(Debug)]
pub struct Findings {
    /// The plant's trim at (24 km, Mach 5), full mass.
    pub trim: TrimPoint,
    /// The altitude step flown with the paper's default gains.
    pub step: Summary,
    /// The outcome of `verify flight` along that step.
    pub verify_outcome: Outcome,
    /// `verify region` at (24 km, Mach 5) on the controller's model: violation fraction.
    pub region_violation_fraction: f64,
    /// The tuning's status and the tuned gains.
    pub tune_status: TuneStatus,
    /// The tuned gains.
    pub tuned: Gains,
    /// The altitude step flown with the tuned gains.
    pub tuned_step: Summary,
    /// Success rate of 100 unhealthy launches (seed 1), default gains.
    pub campaign_success_rate: f64,
}

/// Runs the tour on `plant` (any [`MassStatePlant`] at the vehicle's full mass).
pub fn tour<P: MassStatePlant + Clone>(
    params: &VehicleParams,
    plant: &P,
    tune_iterations: usize,
) -> Result<Findings, AnalysisError> {
    let sos = params.environment.speed_of_sound_mps;
    let trim = plant.trim_at_mass(24_000.0, 5.0 * sos, params.mass.initial_kg)?;
    let step_scenario = Scenario::load("altitude-step", params)?;
    let fly = |gains: Gains| -> Result<Summary, AnalysisError> {
        let law = build_control_law(
            params,
            &step_scenario,
            &ModelScaling::default(),
            gains,
            LeverMode::Reference,
        )?;
        let flown = simulate(
            &plant.at_mass(step_scenario.start.mass_kg)?,
            law,
            &step_scenario,
            "nominal",
            &SimulationSettings::default(),
            |_| {},
        )?;
        Ok(flown.summary)
    };
    let step = fly(Gains::default())?;
    let law = build_control_law(
        params,
        &step_scenario,
        &ModelScaling::default(),
        Gains::default(),
        LeverMode::Reference,
    )?;
    let (verification, _) = verify_flight(
        &plant.at_mass(step_scenario.start.mass_kg)?,
        law,
        &step_scenario,
        "nominal",
        &VerifyFlightSettings::default(),
        |_| {},
    )?;
    let point = OperatingPoint::new(params, 24_000.0, 5.0, None);
    let (region, _) = RegionProblem::new(point, Gains::default()).check(params)?;
    let settings = TuneSettings {
        max_iterations: tune_iterations,
        ..TuneSettings::for_vehicle(params)
    };
    let (tuned, tuned_law) = LawTuningProblem::new(
        params,
        plant,
        PaperLaw::new(Gains::default()),
        Targets::default(),
        settings,
    )?
    .tune(|_| {})?;
    let tuned_step = fly(tuned_law.gains)?;
    let launch = Scenario::load("unhealthy-launch", params)?;
    let campaign = Campaign::default();
    let problem = CampaignProblem {
        params,
        plant,
        law: &PaperLaw::new(Gains::default()),
        scenario: &launch,
        campaign: &campaign,
        seed: 1,
    };
    let indices: Vec<usize> = (0..100).collect();
    let runs: Vec<_> = run_campaign(&problem, &indices, None, 0, &|_| {})?
        .into_iter()
        .map(|(r, _)| r)
        .collect();
    Ok(Findings {
        trim,
        step,
        verify_outcome: verification.outcome,
        region_violation_fraction: region.violation_fraction,
        tune_status: tuned.status,
        tuned: tuned_law.gains,
        tuned_step,
        campaign_success_rate: summarise(&runs).success_rate,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let params = VehicleParams::default_vehicle();
    let plant = MisjudgedPlant::new(&params, params.mass.initial_kg)?;
    let f = tour(&params, &plant, 12)?;
    let last = |s: &Summary| {
        s.segments
            .last()
            .map(|g| (g.final_altitude_error_m, g.final_mach_error))
    };
    println!(
        "trim at 24 km, Mach 5: alpha {:.3} deg, eta {:.3}, delta {:.3} deg",
        f.trim.alpha_rad.to_degrees(),
        f.trim.eta,
        f.trim.delta_rad.to_degrees()
    );
    println!(
        "altitude step, default gains: final (h - h0, M - M0) = {:?}",
        last(&f.step)
    );
    println!("verify flight: {:?}", f.verify_outcome);
    println!(
        "verify region (controller's model): violation fraction {:.4}",
        f.region_violation_fraction
    );
    println!(
        "tune: {:?}; altitude step, tuned gains: final {:?}",
        f.tune_status,
        last(&f.tuned_step)
    );
    println!(
        "100 unhealthy launches: success rate {:.2}",
        f.campaign_success_rate
    );
    Ok(())
}
