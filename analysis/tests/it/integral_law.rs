//! The integral law (docs/integral-law.md) against the paper's: zero steady error under
//! constant model errors, tracking on the truth plant, limits kept.

use waverider_analysis::flight::{
    build_control_law, simulate, Flight, Observer, SimulationSettings, StepView, Summary,
};
use waverider_analysis::scenario::{Scenario, BUILTIN_CASES};
use waverider_design::{FlightLaw, Gains, IntegralGains, IntegralLaw, LeverMode};
use waverider_model::{DesignVehicle, MassStatePlant, TruthVehicle, VehicleParams};

fn fly<P: MassStatePlant>(plant: &P, sc: &Scenario, case: &str, integral: bool) -> Summary {
    fly_with(plant, sc, case, integral.then(IntegralGains::default))
}

/// The climb governor (I10) switched off: a band larger than any energy deficit.
fn without_governor() -> IntegralGains {
    IntegralGains {
        energy_band_m: 1e9,
        ..IntegralGains::default()
    }
}

/// The paper's law (`None`) or the integral law with `integral` gains.
fn fly_with<P: MassStatePlant>(
    plant: &P,
    sc: &Scenario,
    case: &str,
    integral: Option<IntegralGains>,
) -> Summary {
    let p = VehicleParams::default_vehicle();
    let scaling = sc.case(case).unwrap();
    let law = build_control_law(&p, sc, &scaling, Gains::default(), LeverMode::Reference).unwrap();
    let settings = SimulationSettings::default();
    if let Some(gains) = integral {
        let law = IntegralLaw::new(law, gains).unwrap();
        simulate(plant, law, sc, case, &settings, |_| {})
            .unwrap()
            .summary
    } else {
        simulate(plant, law, sc, case, &settings, |_| {})
            .unwrap()
            .summary
    }
}

/// A trimmed start at 24 km, Mach 5, holding that reference for `duration_s`.
fn hold(duration_s: f64) -> Scenario {
    let p = VehicleParams::default_vehicle();
    let text = format!(
        "name = \"hold\"\nduration_s = {duration_s}\n[start]\nkind = \"trimmed\"\naltitude_m = 24000.0\nmach = 5.0\nmass_kg = 5000.0\n[[references]]\nt_s = 0.0\naltitude_m = 24000.0\nmach = 5.0\n"
    );
    Scenario::from_toml_str(&text, "hold", &p).unwrap()
}

#[test]
fn on_the_design_plant_with_constant_errors_the_steady_error_vanishes() {
    // The class the law is designed for: the plant is the design model, the controller's
    // model is it scaled by constant factors. The paper's law settles with an offset (its
    // rest point balances ψ'(h − h₀) and X against the error); the integral law's rest
    // point is h = h₀, V = V₀. What is left is the lag of a PI loop behind the slow ramp
    // of the trim as fuel burns (about 0.6 kg/s): a constant error of order
    // T_I · (dh/dt of the paper law's offset) and c_d · (dX/dt): measured 0.9 m and
    // 1.6e-4 Mach at 1200 s with the high-torque case (bounds 2 m, 5e-4 here), against the
    // paper law's offset of tens of metres.
    let p = VehicleParams::default_vehicle();
    let plant = DesignVehicle::new(&p, 5000.0).unwrap();
    let sc = hold(1200.0);
    for case in ["paper-low-torque", "paper-high-torque"] {
        let paper = fly(&plant, &sc, case, false);
        let integral = fly(&plant, &sc, case, true);
        let (pe, ie) = (&paper.segments[0], &integral.segments[0]);
        assert!(
            pe.final_altitude_error_m.abs() > 20.0 || pe.final_mach_error.abs() > 0.005,
            "{case}: the paper's law should keep an offset: {pe:?}"
        );
        assert!(
            ie.final_altitude_error_m.abs() < 2.0 && ie.final_mach_error.abs() < 5e-4,
            "{case}: {ie:?}"
        );
    }
}

#[test]
fn on_the_truth_plant_every_trimmable_cruise_segment_ends_on_its_reference() {
    // The bound: |h − h₀| ≤ 10 m, |M − M₀| ≤ 0.005 at the end of every segment the
    // throttle can hold (η ≤ 1). The last segment (30 km, Mach 8) can be held: without the
    // climb governor (I10) the law climbs to 30 km first and then cannot gain the speed
    // there (full throttle through the whole segment, 0.36–0.57 Mach short at its end);
    // with it the law gains the speed lower and ends on the reference (measured −0.1,
    // −0.7, −0.8 m), throttle below 1 for the last half of the segment.
    let p = VehicleParams::default_vehicle();
    let plant = TruthVehicle::new(&p, p.mass.initial_kg).unwrap();
    let sc = Scenario::load("paper-cruise", &p).unwrap();
    for case in BUILTIN_CASES {
        let s = fly(&plant, &sc, case, true);
        assert!(s.completed, "{case}");
        let n = s.segments.len();
        for (i, g) in s.segments.iter().enumerate() {
            assert!(
                g.final_altitude_error_m.abs() <= 10.0 && g.final_mach_error.abs() <= 0.005,
                "{case} segment {i}: {g:?}"
            );
        }
        let last = &s.segments[n - 1];
        assert!(last.full_throttle_fraction < 0.9, "{case}: {last:?}");
        let ungoverned = fly_with(&plant, &sc, case, Some(without_governor()));
        let g = &ungoverned.segments[n - 1];
        assert!(
            g.full_throttle_fraction > 0.99 && g.final_mach_error < -0.3,
            "{case} without the governor: {g:?}"
        );
        assert!(
            s.min_alpha_deg_after_1s >= -2.0 && s.max_alpha_deg_after_1s <= 8.0,
            "{case}: {s:?}"
        );
        assert!(s.max_abs_q_deg_s_after_1s <= 10.0, "{case}");
    }
}

#[test]
fn the_altitude_step_keeps_the_aoa_bound_and_reaches_the_new_reference() {
    // The step asks for 2 km and one Mach number more at once. Without the climb governor
    // (I10) the law climbs first (2 km at the AoA bound (32c), within 10 m) and then
    // accelerates at 26 km, where full throttle gains energy at a third of the rate at
    // 24 km: still at full throttle and 0.06–0.18 Mach short at the end. With it the
    // energy is gained at 24 km and the climb follows: the 10 m and 0.005 Mach at
    // the end (measured −0.2 m / 0.0000, −0.9 m / +0.0005, −4.0 m / −0.0001 for the
    // nominal, low- and high-torque cases). α within [−2°, 8°] after 1 s.
    let p = VehicleParams::default_vehicle();
    let plant = TruthVehicle::new(&p, p.mass.initial_kg).unwrap();
    let sc = Scenario::load("altitude-step", &p).unwrap();
    for case in BUILTIN_CASES {
        let s = fly(&plant, &sc, case, true);
        let g = s.segments.last().unwrap();
        assert!(
            g.final_altitude_error_m.abs() <= 10.0 && g.final_mach_error.abs() <= 0.005,
            "{case}: {g:?}"
        );
        assert!(g.full_throttle_fraction < 0.9, "{case}: {g:?}");
        assert!(
            s.min_alpha_deg_after_1s >= -2.0 && s.max_alpha_deg_after_1s <= 8.0,
            "{case}: {s:?}"
        );
        let ungoverned = fly_with(&plant, &sc, case, Some(without_governor()));
        let u = ungoverned.segments.last().unwrap();
        assert!(
            u.final_altitude_error_m.abs() <= 10.0
                && u.full_throttle_fraction > 0.99
                && u.final_mach_error < -0.05,
            "{case} without the governor: {u:?}"
        );
    }
}

/// Records the estimates and the extended function's estimate part along a flight.
struct Estimates(Vec<[f64; 3]>, Vec<(f64, f64)>);

impl Observer for Estimates {
    fn step(&mut self, v: &StepView<'_>) {
        let s = v.law.states();
        self.0.push([s[0], s[1], s[2]]);
        self.1.push((
            v.state[0] - v.reference.altitude_m,
            v.mach() - v.reference.mach,
        ));
    }
}

#[test]
fn anti_windup_recovers_from_a_thrust_limited_segment_without_overshoot() {
    // 300 s at a reference the throttle cannot hold (30 km, Mach 8: full throttle) and then
    // back to 28 km, Mach 7 which it can. With the update of d̂ held while η is at the limit
    // it pushes to (I7), d̂ does not wind up during the first segment (it stays within half
    // its bound), and the recovery ends on the feasible reference without overshoot (below).
    let p = VehicleParams::default_vehicle();
    let text = "name = \"windup\"\nduration_s = 1300.0\n[start]\nkind = \"trimmed\"\naltitude_m = 28000.0\nmach = 7.0\nmass_kg = 4000.0\n[[references]]\nt_s = 0.0\naltitude_m = 30000.0\nmach = 8.0\n[[references]]\nt_s = 300.0\naltitude_m = 28000.0\nmach = 7.0\n";
    let sc = Scenario::from_toml_str(text, "windup", &p).unwrap();
    let plant = TruthVehicle::new(&p, 4000.0).unwrap();
    // The governor (I10) off: this test is about the estimates under a thrust limit, which
    // the governor would avoid by flying the first segment lower.
    let s = fly_with(&plant, &sc, "nominal", Some(without_governor()));
    assert!(
        s.segments[0].full_throttle_fraction > 0.99,
        "{:?}",
        s.segments[0]
    );
    let g = &s.segments[1];
    assert!(
        g.final_altitude_error_m.abs() <= 10.0 && g.final_mach_error.abs() <= 0.005,
        "{g:?}"
    );
    // The estimate of the specific force stays bounded well inside d̄ during the limit.
    let scaling = sc.case("nominal").unwrap();
    let law = build_control_law(&p, &sc, &scaling, Gains::default(), LeverMode::Reference).unwrap();
    let law = IntegralLaw::new(law, without_governor()).unwrap();
    let d_bar = IntegralGains::default().specific_force_bound_mps2;
    let f = Flight::new(&plant, law, &sc, Default::default()).unwrap();
    let mut rec = Estimates(Vec::new(), Vec::new());
    f.run(&mut rec).unwrap();
    let worst = rec.0[..30_000]
        .iter()
        .map(|e| e[1].abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 0.5 * d_bar,
        "d̂ wound up to {worst} m/s² (bound {d_bar})"
    );
    assert_eq!(FlightLaw::name(f.law()), "integral");
    // The recovery to the feasible reference after the switch at 300 s. The integral law
    // arrives at it from 30 km and Mach 6.4 (it held the infeasible reference's altitude and
    // gave up speed), the paper's law from 28.5 km and Mach 7.06. Without wind-up the
    // recovery does not overshoot: the Mach number approaches Mach 7 from below without
    // passing it by more than 0.01, and the descent undershoots 28 km by less than the
    // paper law's own descent does (measured −122 m against −633 m).
    let after = &rec.1[30_000..];
    let lowest = after.iter().map(|e| e.0).fold(f64::INFINITY, f64::min);
    let fastest = after.iter().map(|e| e.1).fold(f64::NEG_INFINITY, f64::max);
    let paper =
        build_control_law(&p, &sc, &scaling, Gains::default(), LeverMode::Reference).unwrap();
    let mut errors = Vec::new();
    struct Track<'a>(&'a mut Vec<(f64, f64)>);
    impl Observer for Track<'_> {
        fn step(&mut self, v: &StepView<'_>) {
            self.0.push((
                v.state[0] - v.reference.altitude_m,
                v.mach() - v.reference.mach,
            ));
        }
    }
    let f = Flight::new(&plant, paper, &sc, Default::default()).unwrap();
    f.run(&mut Track(&mut errors)).unwrap();
    let lowest_paper = errors[30_000..]
        .iter()
        .map(|e| e.0)
        .fold(f64::INFINITY, f64::min);
    assert!(rec.1[30_000].1 < -0.5, "{:?}", rec.1[30_000]);
    assert!(fastest <= 0.01, "Mach overshoot {fastest}");
    assert!(
        lowest > lowest_paper && lowest > -200.0,
        "altitude undershoot {lowest} m (paper's law {lowest_paper} m)"
    );
}

/// The comparison table of the note and `docs/integral-law.md`:
/// `cargo test --release -p waverider-analysis --test it integral_law:: -- --ignored --nocapture`.
#[test]
#[ignore]
fn print_the_comparison_table() {
    let p = VehicleParams::default_vehicle();
    let plant = TruthVehicle::new(&p, p.mass.initial_kg).unwrap();
    for name in ["paper-cruise", "altitude-step", "unhealthy-launch"] {
        let sc = Scenario::load(name, &p).unwrap();
        for case in BUILTIN_CASES {
            for integral in [false, true] {
                let s = fly(&plant, &sc, case, integral);
                let ends: Vec<String> = s
                    .segments
                    .iter()
                    .map(|g| {
                        format!(
                            "{:+.1} m {:+.4} (full η {:.2})",
                            g.final_altitude_error_m, g.final_mach_error, g.full_throttle_fraction
                        )
                    })
                    .collect();
                println!(
                    "| {name} | {case} | {} | {} | α [{:.2}, {:.2}]° | max|q| {:.2} (after 1 s {:.2}) °/s | fuel {:.1} kg | η sat {:.3} |",
                    if integral { "integral" } else { "paper" },
                    ends.join(" / "),
                    s.min_alpha_deg_after_1s,
                    s.max_alpha_deg_after_1s,
                    s.max_abs_q_deg_s,
                    s.max_abs_q_deg_s_after_1s,
                    s.fuel_used_kg,
                    s.saturation_fractions.eta,
                );
            }
        }
    }
}

#[test]
#[ignore]
fn print_the_long_step() {
    let p = VehicleParams::default_vehicle();
    let plant = TruthVehicle::new(&p, p.mass.initial_kg).unwrap();
    let mut sc = Scenario::load("altitude-step", &p).unwrap();
    sc.duration_s = 1000.0;
    for case in BUILTIN_CASES {
        for integral in [false, true] {
            let s = fly(&plant, &sc, case, integral);
            let g = s.segments.last().unwrap();
            println!(
                "long step {case} {integral}: {:+.1} m {:+.4} full {:.2} | alpha max {:.2}",
                g.final_altitude_error_m,
                g.final_mach_error,
                g.full_throttle_fraction,
                s.max_alpha_deg_after_1s
            );
        }
    }
}

/// `verify flight` with the integral law: the corrected model's functions (I1), (I3).
fn verify_integral(
    scenario: &str,
    case: &str,
    kind: waverider_model::ModelKind,
) -> waverider_analysis::verify::FlightVerification {
    use waverider_analysis::flight::FlightSettings;
    use waverider_analysis::verify::{verify_flight, IncreaseTolerance, VerifyFlightSettings};
    let p = VehicleParams::default_vehicle();
    let sc = Scenario::load(scenario, &p).unwrap();
    let c = sc.case(case).unwrap();
    let law = build_control_law(&p, &sc, &c, Gains::default(), LeverMode::Reference).unwrap();
    let law = IntegralLaw::new(law, IntegralGains::default()).unwrap();
    let plant = waverider_analysis::BuiltinVehicle::new(&p, kind, sc.start.mass_kg).unwrap();
    let settings = VerifyFlightSettings {
        flight: FlightSettings::default(),
        tolerance: IncreaseTolerance::default(),
        record_every: 1000,
    };
    verify_flight(&plant, law, &sc, case, &settings, |_| {})
        .unwrap()
        .0
}

#[test]
fn verify_flight_checks_the_integral_laws_functions_with_the_estimates_held_per_interval() {
    // The dual-number Ẇ against the change of W over each hold interval, with the law as
    // it was over that interval (the estimates move at its end): the same 1e-3 as the
    // paper's functions, W_I included. The decomposition on the corrected model is complete (residual
    // round-off), and the estimates' moves are counted as jumps, not as rates.
    for (scenario, case, kind) in [
        (
            "unhealthy-launch",
            "paper-high-torque",
            waverider_model::ModelKind::Design,
        ),
        (
            "altitude-step",
            "paper-low-torque",
            waverider_model::ModelKind::Truth,
        ),
    ] {
        let v = verify_integral(scenario, case, kind);
        assert_eq!(v.law, "integral");
        assert!(v.completed, "{scenario}");
        assert!(
            v.max_ad_fd_rel_error < 1e-3,
            "{scenario}: {}",
            v.max_ad_fd_rel_error
        );
        assert!(v.ad_fd_intervals_checked > 1000, "{scenario}");
        assert!(
            v.max_decomposition_residual < 1e-9,
            "{scenario}: {}",
            v.max_decomposition_residual
        );
        let j = v.estimate_jumps.expect("the integral law has states");
        assert!(j.count > 1000, "{scenario}: {j:?}");
        // The extended function W_I: the model error of Ẇ₂ lies in the directions of (I2)
        // (what is outside them is round-off, on the truth plant too: its h and θ rows are
        // kinematic), its change over each interval agrees with its rate, its split is
        // complete, and no increase is left to the model error or unexplained: what the
        // updates do not cancel is named (the error's drift, a held update, a saturation).
        use waverider_analysis::verify::{Cause, CheckedFunction};
        let e = v.extended.as_ref().expect("the integral law has W_I");
        assert!(e.check.max_outside_rel < 1e-9, "{scenario}: {:?}", e.check);
        assert!(e.check.max_rel_error < 1e-3, "{scenario}: {:?}", e.check);
        let w_i = v
            .functions
            .iter()
            .find(|f| f.function == CheckedFunction::WI);
        assert!(
            w_i.is_some_and(|f| f.max_decomposition_residual < 1e-9),
            "{scenario}: {w_i:?}"
        );
        for i in v
            .increase_intervals
            .iter()
            .filter(|i| i.function == CheckedFunction::WI)
        {
            assert!(
                !matches!(i.cause, Cause::ModelError | Cause::Unexplained),
                "{scenario}: {i:?}"
            );
        }
        println!("{scenario} {case}: outcome {:?}, jumps {j:?}", v.outcome);
        for f in &v.functions {
            println!(
                "  {:?}: increasing {:.3} of the time, {} intervals",
                f.function, f.fraction_of_time_increasing, f.intervals
            );
        }
        let mut causes = std::collections::BTreeMap::new();
        for i in &v.increase_intervals {
            *causes
                .entry(format!("{:?} {:?}", i.function, i.cause))
                .or_insert(0usize) += 1;
        }
        println!("  causes {causes:?}");
    }
}

/// The extended function W_I along `scenario` with `case`'s errors on the design plant (the
/// class the law is designed for), printed: its check, its increases by cause, the
/// integrals of its parts.
fn print_extended(v: &waverider_analysis::verify::FlightVerification) {
    use waverider_analysis::verify::CheckedFunction;
    let e = v.extended.as_ref().expect("the integral law has W_I");
    println!(
        "{} {} [{}]: outcome {:?}; W_I check {:.2e} at {:.2} s (outside {:.2e} of max model error {:.3e}); \
         ∫model error {:.4e}, along directions {:.4e}; parts {:?}; β range {:?}",
        v.scenario,
        v.case,
        v.plant,
        v.outcome,
        e.check.max_rel_error,
        e.check.worst_at_s,
        e.check.max_outside_rel,
        e.check.largest_model_error_w2,
        e.model_error_w2,
        e.along_directions,
        e.parts,
        e.equivalent_error_range
    );
    let mut causes = std::collections::BTreeMap::new();
    for i in v
        .increase_intervals
        .iter()
        .filter(|i| i.function == CheckedFunction::WI)
    {
        let c = causes.entry(i.cause.name()).or_insert((0usize, 0.0f64));
        c.0 += 1;
        c.1 += i.rise;
    }
    for f in &v.functions {
        println!(
            "  {}: increasing {:.4} of the time, {} intervals, largest rise {:.3e}, ad-fd {:.2e}, residual {:.2e}",
            f.function.name(),
            f.fraction_of_time_increasing,
            f.intervals,
            f.largest_rise,
            f.max_ad_fd_rel_error,
            f.max_decomposition_residual
        );
    }
    println!("  W_I increases by cause (count, Σ rise): {causes:?}");
}

#[test]
#[ignore = "prints W_I along the flights of the design plant with each constant error case"]
fn print_the_extended_function_on_the_design_plant() {
    let only = std::env::var("ONLY_SCENARIO").ok();
    for scenario in ["paper-cruise", "altitude-step", "unhealthy-launch"] {
        if only.as_deref().is_some_and(|o| o != scenario) {
            continue;
        }
        for case in BUILTIN_CASES {
            let v = verify_integral(scenario, case, waverider_model::ModelKind::Design);
            print_extended(&v);
        }
    }
    for case in BUILTIN_CASES {
        let v = verify_integral("altitude-step", case, waverider_model::ModelKind::Truth);
        print_extended(&v);
    }
}

/// The class (I2) exactly: the design model plus constant errors β = (b, d, r) along the
/// directions B of the corrected model, in centre-of-mass coordinates through the change to
/// D coordinates with the constant lever `lever_m` (γ_D = γ + l q / V):
/// `γ̇ += ρ φ b / V + l q d / V² − l r / V`, `V̇ += d`, `q̇ += r`. It burns no fuel, so
/// that the controller's fuel-gauge mass is exact and β is constant.
#[derive(Debug, Clone)]
struct AdditiveErrorPlant {
    inner: DesignVehicle,
    error: [f64; 3],
    lever_m: f64,
}

impl AdditiveErrorPlant {
    fn add<D: num_dual::DualNum<Primitive = f64> + Copy>(&self, x: &[D], xdot: &mut [D]) {
        use waverider_model::plant::{GAMMA, H, Q, V};
        let [b, d, r] = self.error;
        let rho_phi = self.inner.environment.density(x[H]) * self.inner.phi(x[V]);
        let l = self.lever_m;
        xdot[GAMMA] += rho_phi * b / x[V] + x[Q] * (l * d) / (x[V] * x[V]) - x[V].recip() * (l * r);
        xdot[V] += D::from(d);
        xdot[Q] += D::from(r);
    }
}

impl waverider_model::Plant for AdditiveErrorPlant {
    fn derivatives<D: num_dual::DualNum<Primitive = f64> + Copy>(
        &self,
        x: &waverider_model::StateVector<D>,
        u: &waverider_model::InputVector<D>,
    ) -> waverider_model::StateVector<D> {
        let mut d = self.inner.derivatives(x, u);
        self.add(x.as_slice(), d.as_mut_slice());
        d
    }
    fn limits(&self) -> waverider_model::InputLimits {
        self.inner.limits()
    }
    fn mass_kg(&self) -> f64 {
        self.inner.mass_kg()
    }
}

impl MassStatePlant for AdditiveErrorPlant {
    fn mass_state_derivatives<D: num_dual::DualNum<Primitive = f64> + Copy>(
        &self,
        x: &waverider_model::MassStateVector<D>,
        u: &waverider_model::InputVector<D>,
    ) -> (waverider_model::MassStateVector<D>, D) {
        let (mut d, ground) = self.inner.mass_state_derivatives(x, u);
        let x5: Vec<D> = x.iter().take(5).copied().collect();
        self.add(&x5, &mut d.as_mut_slice()[..5]);
        d[waverider_model::MASS] = D::zero();
        (d, ground)
    }
    fn check_domain(
        &self,
        x: &waverider_model::MassStateVector<f64>,
        u: &waverider_model::InputVector<f64>,
    ) -> Result<(), waverider_model::ModelError> {
        self.inner.check_domain(x, u)
    }
    fn dry_mass_kg(&self) -> f64 {
        self.inner.dry_mass_kg()
    }
    fn name(&self) -> &'static str {
        "design-additive-error"
    }
    fn at_mass(&self, mass_kg: f64) -> Result<Self, waverider_model::ModelError> {
        Ok(AdditiveErrorPlant {
            inner: self.inner.at_mass(mass_kg)?,
            ..self.clone()
        })
    }
}

/// `verify flight` of the integral law (nominal model) on the additive-error plant.
fn verify_additive(
    sc: &Scenario,
    error: [f64; 3],
) -> waverider_analysis::verify::FlightVerification {
    use waverider_analysis::verify::{verify_flight, VerifyFlightSettings};
    let p = VehicleParams::default_vehicle();
    let c = sc.case("nominal").unwrap();
    let law = build_control_law(&p, sc, &c, Gains::default(), LeverMode::Reference).unwrap();
    let plant = AdditiveErrorPlant {
        inner: DesignVehicle::new(&p, sc.start.mass_kg).unwrap(),
        error,
        lever_m: law.reference().lever_m,
    };
    let law = IntegralLaw::new(law, IntegralGains::default()).unwrap();
    let settings = VerifyFlightSettings {
        record_every: 1000,
        ..VerifyFlightSettings::default()
    };
    verify_flight(&plant, law, sc, "nominal", &settings, |_| {})
        .unwrap()
        .0
}

#[test]
fn on_the_class_of_the_design_the_extended_function_increases_only_under_saturations_or_holds() {
    // The plant is the controller's own model plus constant errors along the directions of
    // (I2): the class the Lyapunov argument (I9) is made for. Along it (24 km, Mach 5 held
    // for 300 s from the trim, the errors unknown to the law), the model error of Ẇ₂ lies
    // in those directions (its part outside them is round-off against the largest model
    // error: the independent check of the cancellation (I8)–(I9)), the gradient updates
    // cancel it, and every increase of W_I is due to a saturation, an update held by the
    // anti-windup, the holds of inputs and estimates or the Euler step — none to the model
    // error or the error's drift (β is constant: the plant burns no fuel). The errors
    // (0.5°, 0.3 m/s², 2°/s²) are of the size of the paper's cases at this point.
    use waverider_analysis::verify::{Cause, CheckedFunction};
    let sc = hold(300.0);
    let error = [0.5f64.to_radians(), 0.3, 2f64.to_radians()];
    let v = verify_additive(&sc, error);
    print_extended(&v);
    let e = v.extended.as_ref().unwrap();
    assert!(v.completed);
    assert!(e.check.max_outside_rel < 1e-6, "{:?}", e.check);
    assert!(e.check.max_rel_error < 1e-3, "{:?}", e.check);
    // ∫ model error of Ẇ₂ = ∫ its part along the directions, to round-off.
    assert!(
        (e.model_error_w2 - e.along_directions).abs() < 1e-6 * e.along_directions.abs().max(1.0),
        "{e:?}"
    );
    // The equivalent error the observer recovers is the plant's, to round-off.
    for (i, range) in e.equivalent_error_range.iter().enumerate() {
        let truth = [error[0].to_degrees(), error[1], error[2].to_degrees()][i];
        assert!(
            (range[0] - truth).abs() < 1e-9 * truth.abs()
                && (range[1] - truth).abs() < 1e-9 * truth.abs(),
            "β_{i}: {range:?} against {truth}"
        );
    }
    let w_i = v
        .functions
        .iter()
        .find(|f| f.function == CheckedFunction::WI)
        .expect("W_I is checked");
    assert!(w_i.max_decomposition_residual < 1e-9, "{w_i:?}");
    let allowed = [
        Cause::EtaSaturation,
        Cause::AlphaSaturation,
        Cause::PitchSaturation,
        Cause::DeltaSaturation,
        Cause::InputHold,
        Cause::EstimateHold,
        Cause::AntiWindup,
        Cause::Projection,
        Cause::EstimateStep,
    ];
    for i in v
        .increase_intervals
        .iter()
        .filter(|i| i.function == CheckedFunction::WI)
    {
        assert!(allowed.contains(&i.cause), "{i:?}");
    }
    // The estimates converge to the plant's errors: the steady state of (I5).
    let last = v.increase_intervals.len();
    println!("{last} intervals");
}
