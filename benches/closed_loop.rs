//! Closed-loop benchmarks: one control step (guidance + backstepping with the first- and
//! second-order Lie derivatives by nested dual numbers) plus one RK4 step of the
//! table-lookup truth model, and the whole 5000 s paper-cruise flight (500,000 steps).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::SVector;
use waverider_analysis::flight::{build_control_law, simulate, SimulationSettings};
use waverider_analysis::integrate::rk4_step;
use waverider_analysis::scenario::Scenario;
use waverider_design::{FlightLaw, Gains, IntegralGains, IntegralLaw, LeverMode};
use waverider_model::{
    trim, MassStatePlant, TrimSettings, TruthAeroSource, TruthVehicle, VehicleParams,
};

fn closed_loop_step(c: &mut Criterion) {
    let p = VehicleParams::default_vehicle();
    let truth = TruthVehicle::new(&p, 5000.0).unwrap();
    let sc = Scenario::load("altitude-step", &p).unwrap();
    let mut law = build_control_law(
        &p,
        &sc,
        &sc.case("nominal").unwrap(),
        Gains::default(),
        LeverMode::Reference,
    )
    .unwrap();
    // A state off the reference so that no branch is trivial: the step at t = 10 s.
    law.set_reference(26_000.0, 1800.0).unwrap();
    let t = trim(&truth, 24_000.0, 1500.0, &TrimSettings::default()).unwrap();
    let x5 = t.state();
    let x7: SVector<f64, 7> = SVector::from([x5[0], x5[1], 0.01, x5[3] + 0.01, 0.002, 5000.0, 0.0]);
    let u0 = t.input();

    c.bench_function("controller (θ_c, θ̇_c, q_c, q̇_c, δ, η)", |b| {
        b.iter(|| law.control(black_box(&x5), black_box(&u0)))
    });
    // The integral law at the same state, with estimates away from zero so that every
    // correction and the gradient of W₂ in its update are exercised: its control, and its
    // control plus the update of the estimates (FlightLaw::advance).
    let mut integral = IntegralLaw::new(law.clone(), IntegralGains::default()).unwrap();
    integral.set_estimates([0.01, -0.5, -0.2]);
    c.bench_function("integral law: controller", |b| {
        b.iter(|| FlightLaw::control(&integral, black_box(&x5), black_box(&u0)))
    });
    let mut advancing = integral.clone();
    c.bench_function("integral law: controller + estimate update", |b| {
        // The estimates move a little each iteration (projected onto their bounds).
        b.iter(|| {
            let out = FlightLaw::control(&advancing, black_box(&x5), black_box(&u0));
            advancing.advance(&x5, &out, 0.01);
            advancing.estimates()
        })
    });
    c.bench_function("truth model RK4 step (4 table-lookup evaluations)", |b| {
        b.iter(|| truth_rk4_step(&truth, black_box(&x7), &u0))
    });
    let analytic = truth.clone().with_aero_source(TruthAeroSource::Formulas);
    for (name, plant) in [
        (
            "closed-loop step, analytic truth (formulas, no tables)",
            &analytic,
        ),
        ("closed-loop step (controller + truth RK4 step)", &truth),
    ] {
        c.bench_function(name, |b| {
            b.iter(|| {
                let x = black_box(&x7);
                let out = law.control(
                    &SVector::from([x[0], x[1], x[2], x[3], x[4]]),
                    black_box(&u0),
                );
                truth_rk4_step(plant, x, &SVector::from([out.eta, out.delta_rad]))
            })
        });
    }
}

/// One RK4 step of the truth model with the distance flown, inputs held (as the simulator).
fn truth_rk4_step(
    truth: &TruthVehicle,
    x: &SVector<f64, 7>,
    u: &SVector<f64, 2>,
) -> SVector<f64, 7> {
    let mut rhs = |_t: f64, z: &SVector<f64, 7>| {
        let xm = SVector::from([z[0], z[1], z[2], z[3], z[4], z[5]]);
        let (d, ground) = truth.mass_state_derivatives(&xm, u);
        SVector::from([d[0], d[1], d[2], d[3], d[4], d[5], ground])
    };
    rk4_step(&mut rhs, 0.0, x, 0.01)
}

fn paper_cruise(c: &mut Criterion) {
    let p = VehicleParams::default_vehicle();
    let truth = TruthVehicle::new(&p, 5000.0).unwrap();
    let sc = Scenario::load("paper-cruise", &p).unwrap();
    let law = build_control_law(
        &p,
        &sc,
        &sc.case("nominal").unwrap(),
        Gains::default(),
        LeverMode::Reference,
    )
    .unwrap();
    let mut group = c.benchmark_group("paper-cruise 5000 s, 500,000 steps");
    group.sample_size(10);
    let integral = IntegralLaw::new(law.clone(), IntegralGains::default()).unwrap();
    group.bench_function("integral law, summary only", |b| {
        b.iter(|| {
            simulate(
                &truth,
                integral.clone(),
                &sc,
                "nominal",
                &SimulationSettings {
                    record: false,
                    ..SimulationSettings::default()
                },
                |_| {},
            )
            .unwrap()
            .summary
            .steps
        })
    });
    for (name, record) in [("summary only", false), ("recording every step", true)] {
        let settings = SimulationSettings {
            record,
            ..SimulationSettings::default()
        };
        group.bench_function(name, |b| {
            b.iter(|| {
                simulate(&truth, law.clone(), &sc, "nominal", &settings, |_| {})
                    .unwrap()
                    .summary
                    .steps
            })
        });
    }
    group.finish();
}

/// The 60 s unhealthy launch (6000 steps) flown on `DualSVec64<N>` gains: every state
/// carries its derivative with respect to N gains (the tuner's inner loop).
fn dual_launch(c: &mut Criterion) {
    use nalgebra::Const;
    use num_dual::{Derivative, DualSVec64};
    use waverider_analysis::flight::{Flight, FlightSettings, Observer, StepView};
    struct Nothing;
    impl<G: waverider_design::GainScalar> Observer<G> for Nothing {
        fn step(&mut self, _: &StepView<'_, G>) {}
    }
    let p = VehicleParams::default_vehicle();
    let truth = TruthVehicle::new(&p, 5000.0).unwrap();
    let sc = Scenario::load("unhealthy-launch", &p).unwrap();
    let case = sc.case("nominal").unwrap();
    let mut group = c.benchmark_group("unhealthy launch 60 s, 6000 steps");
    group.sample_size(20);
    let law = build_control_law(&p, &sc, &case, Gains::default(), LeverMode::Reference).unwrap();
    let flight = Flight::new(&truth, law, &sc, FlightSettings::default()).unwrap();
    group.bench_function("f64 gains", |b| {
        b.iter(|| flight.run(&mut Nothing).unwrap().steps)
    });
    // What Python's `waverider.simulate("unhealthy-launch", record=False)` calls, for its
    // overhead (README "From Python"): the scenario loaded, the law built, the flight with
    // the summary's observers.
    group.bench_function("simulate as a request (load, build, summary)", |b| {
        b.iter(|| {
            let sc = Scenario::load("unhealthy-launch", &p).unwrap();
            let case = sc.case("nominal").unwrap();
            let law =
                build_control_law(&p, &sc, &case, Gains::default(), LeverMode::Reference).unwrap();
            let settings = SimulationSettings {
                record: false,
                ..SimulationSettings::default()
            };
            simulate(&truth, law, &sc, "nominal", &settings, |_| {})
                .unwrap()
                .summary
                .steps
        })
    });
    let seeded = Gains::default().map(|name, v| {
        let mut d = DualSVec64::<10>::from(v);
        let free = [
            "k_h",
            "h_bar",
            "k_gamma",
            "k_eta",
            "k_e",
            "e_bar",
            "k_theta_per_s",
            "q_bar_deg_s",
            "c_theta",
            "k_q_per_s",
        ];
        if let Some(i) = free.iter().position(|n| *n == name) {
            d.eps = Derivative::derivative_generic(Const::<10>, Const::<1>, i) * v;
        }
        d
    });
    let law = build_control_law(&p, &sc, &case, seeded, LeverMode::Reference).unwrap();
    let flight = Flight::new(&truth, law, &sc, FlightSettings::default()).unwrap();
    group.bench_function("DualSVec64<10> gains (10 sensitivities)", |b| {
        b.iter(|| flight.run(&mut Nothing).unwrap().steps)
    });
    group.finish();
}

criterion_group!(benches, closed_loop_step, paper_cruise, dual_launch);
criterion_main!(benches);
