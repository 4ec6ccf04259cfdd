//! Your own control law through every workflow its capabilities allow.
//!
//! A law of this example's own, written only through the workbench's public API: a **PD
//! pitch autopilot under a flight-path guidance**, with a proportional speed loop on the
//! throttle. At the reference (h₀, V₀) the controller's model is trimmed in level flight
//! (α₀, η₀, δ₀) and, with `e = (h − h₀, V − V₀, γ, θ − α₀, q)`,
//!
//! ```text
//! γ_c = sat(−(h − h₀) / (V₀ τ_h), ±γ_max)          flight-path command
//! θ_c = α₀ + γ_c                                     attitude that flies it at the trim AoA
//! δ   = sat(δ₀ − s (k_θ (θ − θ_c) + k_q q))          PD on the pitch (s: the sign of ∂q̇/∂δ)
//! η   = sat(η₀ − k_V (V − V₀))                       P on the speed
//! ```
//!
//! with `k_θ = ω²/|∂q̇/∂δ|`, `k_q = 2ζω/|∂q̇/∂δ|`, `k_V = 1/(τ_V ∂V̇/∂η)` from the model's
//! Jacobians at the trim (one dual-number evaluation), recomputed at every reference switch
//! and fuel refresh. The control map is written **once over any scalar** ([`LawScalar`]),
//! so the same code flies on `f64`, gives the closed loop's exact Jacobian on dual numbers,
//! and is enclosed over boxes on the interval scalars.
//!
//! Its Lyapunov function is `W = eᵀPe` with `A_clᵀP + PA_cl = −Q` (the closed loop's
//! Jacobian `A_cl` by dual numbers, `Q = diag(1/e_max²)`), so that along the linearised loop
//! `Ẇ = −eᵀQe`.
//!
//! What it runs through: `simulate` and campaigns (it implements [`FlightLaw`] and
//! [`LawDesign`]); `verify region` and `verify certify` (it implements [`CertifiableLaw`]:
//! W and Ẇ along its closed loop on its own model); the closed loop's modes of `schedule
//! --closed-loop` (it implements [`LinearisableLaw`]). What it cannot: `verify flight`'s
//! decomposition of Ẇ into the paper's proof terms and the gain tuning need the paper's
//! structure, and are refused by name ([`DesignError::MissingCapability`]).

use nalgebra::{SMatrix, SVector};
use num_dual::DualSVec64;
use waverider_analysis::closed_loop::{linearised_closed_loop, LinearisableLaw};
use waverider_analysis::flight::{simulate, LawDesign, SimulationSettings, StartDesign, Summary};
use waverider_analysis::linearize::jacobians;
use waverider_analysis::montecarlo::{run_campaign, summarise, Campaign, CampaignProblem};
use waverider_analysis::riccati::solve_lyapunov_equation;
use waverider_analysis::scenario::Scenario;
use waverider_analysis::verify::certify::shell::{
    certify_law_shell, recheck_law_shell, sample_law_region, CertifiableLaw, LawRegionSettings,
    LevelLimit, QuadraticLyapunov, ShellCertificate, ShellCoordinate, ShellSettings,
};
use waverider_analysis::verify::{verify_flight, VerifyFlightSettings};
use waverider_analysis::AnalysisError;
use waverider_design::{ControlOutput, DesignError, FlightLaw, LawScalar, Reference, Saturations};
use waverider_interval::clamp_sound;
use waverider_model::{
    trim, DesignVehicle, InputLimits, InputVector, ModelScaling, Plant, StateVector, TrimError,
    TrimPoint, TrimSettings, TruthVehicle, VehicleParams,
};

/// The law's name.
pub const NAME: &str = "pd-pitch";

/// The tuning of the PD autopilot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdTuning {
    /// The pitch loop's natural frequency ω, rad/s.
    pub pitch_frequency_rad_s: f64,
    /// The pitch loop's damping ratio ζ.
    pub pitch_damping: f64,
    /// The altitude time constant τ_h, s.
    pub altitude_time_s: f64,
    /// The flight-path command's limit γ_max, rad.
    pub gamma_max_rad: f64,
    /// The speed loop's time constant τ_V, s.
    pub speed_time_s: f64,
    /// `Q = diag(1/e_max²)` of W: the largest acceptable (h, V, γ, θ, q) offsets (m, m/s,
    /// rad, rad, rad/s).
    pub e_max: [f64; 5],
}

impl Default for PdTuning {
    fn default() -> PdTuning {
        PdTuning {
            pitch_frequency_rad_s: 3.0,
            pitch_damping: 0.8,
            altitude_time_s: 20.0,
            gamma_max_rad: 2f64.to_radians(),
            speed_time_s: 20.0,
            e_max: [
                100.0,
                10.0,
                1f64.to_radians(),
                1f64.to_radians(),
                1f64.to_radians(),
            ],
        }
    }
}

/// The PD autopilot at one reference: the trim, the gains and W.
#[derive(Debug, Clone)]
pub struct PdPitchLaw {
    model: DesignVehicle,
    tuning: PdTuning,
    limits: InputLimits,
    trim: TrimPoint,
    reference: Reference,
    /// The sign of ∂q̇/∂δ.
    elevator_sign: f64,
    k_theta: f64,
    k_q: f64,
    k_v: f64,
    /// W = eᵀPe with its modal coordinates.
    w: QuadraticLyapunov<5>,
}

impl PdPitchLaw {
    /// The law on `model` at the reference (h₀ m, V₀ m/s).
    pub fn new(
        model: DesignVehicle,
        tuning: PdTuning,
        altitude_m: f64,
        speed_mps: f64,
    ) -> Result<PdPitchLaw, DesignError> {
        let limits = model.limits();
        let trim = trim_at(&model, altitude_m, speed_mps)?;
        let mut law = PdPitchLaw {
            reference: Reference::at_trim(&model, &trim),
            trim,
            model,
            tuning,
            limits,
            elevator_sign: 1.0,
            k_theta: 0.0,
            k_q: 0.0,
            k_v: 0.0,
            w: QuadraticLyapunov::new(&SMatrix::identity(), &SMatrix::identity())
                .map_err(law_error)?,
        };
        law.design()?;
        Ok(law)
    }

    /// Gains from the Jacobians at the trim, then W from the closed loop's Jacobian.
    fn design(&mut self) -> Result<(), DesignError> {
        let t = self.trim;
        let j = jacobians(&self.model, &t.state(), &t.input(), &[]);
        let b_q_delta = j.b[(4, 1)];
        let b_v_eta = j.b[(1, 0)];
        if b_q_delta == 0.0 || b_v_eta <= 0.0 {
            return Err(law_error(format!(
                "the trim has no pitch control (dq/dt / d delta = {b_q_delta}) or no speed \
                 control (dV/dt / d eta = {b_v_eta})"
            )));
        }
        let tu = &self.tuning;
        self.elevator_sign = b_q_delta.signum();
        self.k_theta = tu.pitch_frequency_rad_s.powi(2) / b_q_delta.abs();
        self.k_q = 2.0 * tu.pitch_damping * tu.pitch_frequency_rad_s / b_q_delta.abs();
        self.k_v = 1.0 / (tu.speed_time_s * b_v_eta);
        let a_cl = self.closed_loop_jacobian();
        let q =
            SMatrix::<f64, 5, 5>::from_diagonal(&SVector::from(tu.e_max.map(|e| 1.0 / (e * e))));
        let p = solve_lyapunov_equation(&a_cl, &q).map_err(|e| {
            law_error(format!(
                "the closed loop is not stable at the reference: {e}"
            ))
        })?;
        self.w = QuadraticLyapunov::new(&p, &q).map_err(|e| {
            law_error(format!(
                "the closed loop is not stable at the reference: {e}"
            ))
        })?;
        self.reference = Reference::at_trim(&self.model, &t);
        Ok(())
    }

    /// The inputs `(η, δ)` and their unsaturated commands at the offsets `e` (any scalar).
    pub fn commands<D: LawScalar>(&self, e: &[D; 5]) -> ([D; 2], [D; 2]) {
        let t = &self.trim;
        let tu = &self.tuning;
        let gamma_c = clamp_sound(
            &(e[0] * (-1.0 / (t.speed_mps * tu.altitude_time_s))),
            -tu.gamma_max_rad,
            tu.gamma_max_rad,
        );
        // θ − θ_c = (α₀ + e_θ) − (α₀ + γ_c)
        let pitch = (e[3] - gamma_c) * self.k_theta + e[4] * self.k_q;
        let delta_command = -(pitch * self.elevator_sign) + t.delta_rad;
        let eta_command = -(e[1] * self.k_v) + t.eta;
        let (el, eh) = self.limits.eta;
        let (dl, dh) = self.limits.delta_rad;
        (
            [
                clamp_sound(&eta_command, el, eh),
                clamp_sound(&delta_command, dl, dh),
            ],
            [eta_command, delta_command],
        )
    }

    /// The offsets `e` of a state from the trim, on any scalar.
    fn offsets<D: LawScalar>(&self, x: &StateVector<D>) -> [D; 5] {
        let t = &self.trim;
        [
            x[0] - t.altitude_m,
            x[1] - t.speed_mps,
            x[2],
            x[3] - t.alpha_rad,
            x[4],
        ]
    }

    /// The state at offsets `e`, on any scalar.
    fn state_at<D: LawScalar>(&self, e: &[D; 5]) -> StateVector<D> {
        let t = &self.trim;
        StateVector::from([
            e[0] + t.altitude_m,
            e[1] + t.speed_mps,
            e[2],
            e[3] + t.alpha_rad,
            e[4],
        ])
    }

    /// `ė = f(x₀ + e, u(e))`: the closed loop on the law's own model, on any scalar.
    pub fn closed_loop<D: LawScalar>(&self, e: &[D; 5]) -> [D; 5] {
        let (u, _) = self.commands(e);
        let xdot = self
            .model
            .derivatives(&self.state_at(e), &InputVector::from(u));
        std::array::from_fn(|i| xdot[i])
    }

    /// `A_cl = ∂ė/∂e` at the trim, from one evaluation on dual numbers.
    pub fn closed_loop_jacobian(&self) -> SMatrix<f64, 5, 5> {
        let e: [DualSVec64<5>; 5] =
            std::array::from_fn(|i| DualSVec64::<5>::from_re(0.0).derivative(i));
        let edot = self.closed_loop(&e);
        SMatrix::from_fn(|i, j| edot[i].eps.0.as_ref().map_or(0.0, |g| g[j]))
    }

    /// W.
    pub fn lyapunov_function(&self) -> &QuadraticLyapunov<5> {
        &self.w
    }

    /// The half-spaces `a·e ≤ m` where the law is linear: elevator and throttle limits,
    /// the flight-path clip, the AoA limits.
    fn half_spaces(&self) -> [(SVector<f64, 5>, f64, &'static str); 8] {
        let t = &self.trim;
        let tu = &self.tuning;
        let c = -1.0 / (t.speed_mps * tu.altitude_time_s); // γ_c = c e_h
                                                           // δ − δ₀ = −s (k_θ (e_θ − c e_h) + k_q e_q)
        let d = SVector::from([
            self.elevator_sign * self.k_theta * c,
            0.0,
            0.0,
            -self.elevator_sign * self.k_theta,
            -self.elevator_sign * self.k_q,
        ]);
        let n = SVector::from([0.0, -self.k_v, 0.0, 0.0, 0.0]); // η − η₀
        let g = SVector::from([c, 0.0, 0.0, 0.0, 0.0]); // γ_c
        let aoa = SVector::from([0.0, 0.0, -1.0, 1.0, 0.0]); // α − α₀
        let lim = &self.limits;
        [
            (
                d,
                lim.delta_rad.1 - t.delta_rad,
                "the elevator's upper limit",
            ),
            (
                -d,
                t.delta_rad - lim.delta_rad.0,
                "the elevator's lower limit",
            ),
            (n, lim.eta.1 - t.eta, "the throttle's upper limit"),
            (-n, t.eta - lim.eta.0, "the throttle's lower limit"),
            (g, tu.gamma_max_rad, "the flight-path command's limit"),
            (-g, tu.gamma_max_rad, "the flight-path command's limit"),
            (aoa, lim.alpha_rad.1 - t.alpha_rad, "the upper AoA limit"),
            (-aoa, t.alpha_rad - lim.alpha_rad.0, "the lower AoA limit"),
        ]
    }

    /// The largest level of W whose sublevel set lies where the law is linear.
    pub fn level_limit(&self) -> LevelLimit {
        self.w
            .level_limit(self.half_spaces())
            .expect("eight half-spaces")
    }
}

fn law_error(e: impl std::fmt::Display) -> DesignError {
    DesignError::Law {
        law: NAME,
        message: e.to_string(),
    }
}

/// The trim at the reference. An equilibrium beyond a limit (a model-error case whose drag
/// the throttle cannot hold) is still the point to design at: the commands saturate there.
fn trim_at(
    model: &DesignVehicle,
    altitude_m: f64,
    speed_mps: f64,
) -> Result<TrimPoint, DesignError> {
    model.check_operating_point(altitude_m, speed_mps)?;
    match trim(model, altitude_m, speed_mps, &TrimSettings::default()) {
        Ok(t) => Ok(t),
        Err(TrimError::LimitViolated { point, .. }) => Ok(*point),
        Err(e) => Err(law_error(format!(
            "no trim of the controller's model at ({altitude_m} m, {speed_mps} m/s): {e}"
        ))),
    }
}

impl FlightLaw for PdPitchLaw {
    type Gain = f64;

    fn name(&self) -> &'static str {
        NAME
    }

    fn control(&self, x: &StateVector<f64>, _u_held: &InputVector<f64>) -> ControlOutput {
        let e = self.offsets(x);
        let ([eta, delta_rad], [eta_command, delta_command_rad]) = self.commands(&e);
        let alpha = x[3] - x[2];
        let (al, ah) = self.limits.alpha_rad;
        let t = &self.trim;
        let gamma_c = (e[0] * (-1.0 / (t.speed_mps * self.tuning.altitude_time_s)))
            .clamp(-self.tuning.gamma_max_rad, self.tuning.gamma_max_rad);
        ControlOutput {
            eta,
            delta_rad,
            eta_command,
            delta_command_rad,
            theta_c_rad: t.alpha_rad + gamma_c,
            theta_c_dot_rad_s: 0.0,
            q_c_rad_s: 0.0,
            q_c_dot_rad_s2: 0.0,
            gamma_d_rad: x[2] - gamma_c,
            saturations: Saturations {
                eta: eta != eta_command,
                alpha: !(al..=ah).contains(&alpha),
                pitch: false,
                delta: delta_rad != delta_command_rad,
            },
        }
    }

    fn set_reference(&mut self, altitude_m: f64, speed_mps: f64) -> Result<(), DesignError> {
        self.trim = trim_at(&self.model, altitude_m, speed_mps)?;
        self.design()
    }

    fn set_mass(&mut self, mass_kg: f64) {
        self.model.set_mass(mass_kg);
        let (h, v) = (self.trim.altitude_m, self.trim.speed_mps);
        // A reference the lighter model cannot trim keeps the design it has.
        if let Ok(t) = trim_at(&self.model, h, v) {
            let kept = (self.trim, self.w.clone(), self.reference);
            self.trim = t;
            if self.design().is_err() {
                (self.trim, self.w, self.reference) = kept;
            }
        }
    }

    fn reference(&self) -> &Reference {
        &self.reference
    }

    fn limits(&self) -> &InputLimits {
        &self.limits
    }

    fn speed_of_sound_mps(&self) -> f64 {
        self.model.environment.speed_of_sound_mps
    }

    fn lyapunov_values(&self, x: &StateVector<f64>, _out: &ControlOutput) -> [f64; 3] {
        [self.w.value(&self.offsets(x)); 3]
    }

    fn lyapunov_labels(&self) -> [&'static str; 3] {
        ["", "", "W = e'Pe"]
    }
}

impl LinearisableLaw<5> for PdPitchLaw {
    fn law_name(&self) -> &'static str {
        NAME
    }

    fn loop_state_names(&self) -> [&'static str; 5] {
        [
            "h_err_m",
            "v_err_mps",
            "gamma_rad",
            "theta_err_rad",
            "q_rad_s",
        ]
    }

    fn closed_loop<D: LawScalar>(&self, e: &[D; 5]) -> [D; 5] {
        PdPitchLaw::closed_loop(self, e)
    }
}

/// The recipe of a flight's law (campaigns build one per run): the controller's model
/// scaled by the run's model-error case, at the scenario's start mass and first reference.
#[derive(Debug, Clone, Copy, Default)]
pub struct PdPitchDesign {
    /// The tuning.
    pub tuning: PdTuning,
}

impl LawDesign for PdPitchDesign {
    type Law = PdPitchLaw;

    fn build(
        &self,
        params: &VehicleParams,
        scenario: &Scenario,
        case: &ModelScaling,
    ) -> Result<PdPitchLaw, AnalysisError> {
        let s = StartDesign::of(params, scenario, case)?;
        Ok(PdPitchLaw::new(
            s.model,
            self.tuning,
            s.altitude_m,
            s.speed_mps,
        )?)
    }
}

/// The certificate's problem: the law's closed loop on its model in W's modal coordinates,
/// in the box of `{W ≤ 1.1 c₂}`.
pub struct PdShell<'a> {
    law: &'a PdPitchLaw,
    half_width: f64,
}

impl<'a> PdShell<'a> {
    /// The box for a shell up to `c2`.
    pub fn new(law: &'a PdPitchLaw, c2: f64) -> PdShell<'a> {
        PdShell {
            law,
            half_width: (1.1 * c2).sqrt(),
        }
    }
}

impl CertifiableLaw<5> for PdShell<'_> {
    fn law_name(&self) -> &'static str {
        NAME
    }

    fn coordinates(&self) -> [ShellCoordinate; 5] {
        std::array::from_fn(|k| ShellCoordinate {
            name: format!("s{}", k + 1),
            half_width: self.half_width,
        })
    }

    fn lyapunov_and_rate<D: LawScalar>(&self, s: &[D; 5]) -> [D; 2] {
        let w = &self.law.w;
        let e = w.state(s);
        let e_dot = self.law.closed_loop(&e);
        [w.value(&e), w.rate(&e, &e_dot)]
    }

    fn lyapunov<D: LawScalar>(&self, s: &[D; 5]) -> D {
        self.law.w.value(&self.law.w.state(s))
    }

    fn largest_level(&self) -> Option<LevelLimit> {
        Some(self.law.level_limit())
    }
}

/// What the tour found.
#[derive(Debug)]
pub struct OwnLawFindings {
    /// The closed loop's eigenvalues at 24 km, Mach 5 (real parts), 1/s.
    pub closed_loop_real_parts: Vec<f64>,
    /// The altitude step flown on the truth plant.
    pub step: Summary,
    /// The largest level where the law is linear, and what bounds it.
    pub level_limit: LevelLimit,
    /// The certificate of the default shell (c₂ half the largest level, c₁ = c₂/10).
    pub certificate: ShellCertificate,
    /// Its re-check holds.
    pub recheck_valid: bool,
    /// Sampling: the largest sublevel set with no increase of W found.
    pub sampled_level: f64,
    /// The success rate of a 16-run campaign of the altitude step under model-error draws.
    pub campaign_success_rate: f64,
    /// What `verify flight` answers for this law.
    pub verify_flight_refusal: String,
}

/// The tour: design, fly, sample, certify, campaign, and the refusal.
pub fn run() -> Result<OwnLawFindings, AnalysisError> {
    let params = VehicleParams::default_vehicle();
    let scenario = Scenario::load("altitude-step", &params)?;
    let design = PdPitchDesign::default();
    let law = design.build(&params, &scenario, &ModelScaling::default())?;
    // `schedule --closed-loop`'s capability: the closed loop linearised at its rest point.
    let closed_loop_real_parts = linearised_closed_loop(&law)?
        .eigenvalues
        .iter()
        .map(|z| z.re)
        .collect();
    let truth = TruthVehicle::new(&params, scenario.start.mass_kg)?;
    let step = simulate(
        &truth,
        law.clone(),
        &scenario,
        "nominal",
        &SimulationSettings::default(),
        |_| {},
    )?
    .summary;
    let level_limit = law.level_limit();
    let c2 = 0.5 * level_limit.level;
    let shell = PdShell::new(&law, c2);
    let settings = ShellSettings {
        c1: c2 / 10.0,
        c2,
        max_boxes: 1_000_000,
        max_depth: 60,
        threads: None,
    };
    let certificate = certify_law_shell::<_, 5, 15>(&shell, &settings)?;
    let recheck_valid = recheck_law_shell::<_, 5, 15>(&shell, &certificate)?.valid;
    let wide = PdShell::new(&law, 4.0 * level_limit.level);
    let sampled = sample_law_region::<_, 5>(
        &wide,
        &LawRegionSettings {
            samples: 16_384,
            seed: 0,
            threads: None,
        },
    )?;
    let campaign = Campaign::default();
    let problem = CampaignProblem {
        params: &params,
        plant: &truth,
        law: &design,
        scenario: &scenario,
        campaign: &campaign,
        seed: 1,
    };
    let indices: Vec<usize> = (0..16).collect();
    let runs: Vec<_> = run_campaign(&problem, &indices, None, 0, &|_| {})?
        .into_iter()
        .map(|(r, _)| r)
        .collect();
    let verify_flight_refusal = verify_flight(
        &truth,
        law,
        &scenario,
        "nominal",
        &VerifyFlightSettings::default(),
        |_| {},
    )
    .map(|_| String::new())
    .unwrap_or_else(|e| e.to_string());
    Ok(OwnLawFindings {
        closed_loop_real_parts,
        step,
        level_limit,
        certificate,
        recheck_valid,
        sampled_level: sampled.level_set_c,
        campaign_success_rate: summarise(&runs).success_rate,
        verify_flight_refusal,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let f = run()?;
    println!(
        "closed-loop eigenvalues' real parts at 24 km, Mach 5: {:?}",
        f.closed_loop_real_parts
    );
    let fin = &f.step.r#final;
    println!(
        "altitude step on the truth plant: final {:.1} m, Mach {:.4} (reference 26 km, Mach 6), max |q| {:.2} deg/s",
        fin.altitude_m, fin.mach, f.step.max_abs_q_deg_s
    );
    println!(
        "largest level where the law is linear: W = {:.4} ({})",
        f.level_limit.level, f.level_limit.limited_by
    );
    let c = &f.certificate.summary;
    println!(
        "certificate of {:.4} <= W <= {:.4}: {:?} ({} boxes, {:.1} s), re-check {}",
        c.settings.c1,
        c.settings.c2,
        c.outcome,
        c.boxes,
        c.seconds,
        if f.recheck_valid { "valid" } else { "INVALID" }
    );
    println!(
        "sampling: no increase of W found below W = {:.4}",
        f.sampled_level
    );
    println!(
        "campaign (16 runs, model-error draws): {:.0} % succeed",
        100.0 * f.campaign_success_rate
    );
    println!("verify flight: {}", f.verify_flight_refusal);
    Ok(())
}
