//! Verification benchmarks: one Ẇ₂ evaluation with its decomposition into the proof's terms
//! (two control computations, the dual-number rates along the feedback form, the terms), the
//! per-instant work of `verify flight` (plus the rates along the plant and the model), and a
//! 100,000-sample `verify region` check with refinement on all cores.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::SVector;
use waverider_analysis::flight::{build_control_law, FlightSettings};
use waverider_analysis::scenario::Scenario;
use waverider_analysis::verify::{
    verify_flight, verify_region, IncreaseTolerance, RegionBox, RegionSettings,
    VerifyFlightSettings,
};
use waverider_design::{Gains, LeverMode};
use waverider_model::{trim, TrimSettings, TruthVehicle, VehicleParams};

fn decomposition(c: &mut Criterion) {
    let p = VehicleParams::default_vehicle();
    let sc = Scenario::load("altitude-step", &p).unwrap();
    let mut law = build_control_law(
        &p,
        &sc,
        &sc.case("nominal").unwrap(),
        Gains::default(),
        LeverMode::Reference,
    )
    .unwrap();
    // Off the reference, as in the closed-loop benchmark: the step at t = 10 s.
    law.set_reference(26_000.0, 1800.0).unwrap();
    let truth = TruthVehicle::new(&p, 5000.0).unwrap();
    let t = trim(&truth, 24_000.0, 1500.0, &TrimSettings::default()).unwrap();
    let x = t.state();
    let x5 = SVector::from([x[0], x[1], 0.01, x[3] + 0.01, 0.002]);
    let held = t.input();
    let out = law.control(&x5, &held);
    let u = SVector::from([out.eta, out.delta_rad]);
    c.bench_function("dW2/dt along (15) with its decomposition", |b| {
        b.iter(|| law.decompose(black_box(&x5), black_box(&held), black_box(&u)))
    });
}

fn flight(c: &mut Criterion) {
    let p = VehicleParams::default_vehicle();
    let sc = Scenario::load("unhealthy-launch", &p).unwrap();
    let case = sc.case("nominal").unwrap();
    let truth = TruthVehicle::new(&p, sc.start.mass_kg).unwrap();
    let settings = VerifyFlightSettings {
        flight: FlightSettings::default(),
        tolerance: IncreaseTolerance::default(),
        record_every: 1,
    };
    c.bench_function(
        "verify flight, 60 s launch on the truth plant (6000 instants)",
        |b| {
            b.iter(|| {
                let law = build_control_law(&p, &sc, &case, Gains::default(), LeverMode::Reference)
                    .unwrap();
                verify_flight(&truth, law, &sc, "nominal", &settings, |_| {}).unwrap()
            })
        },
    );
}

fn region(c: &mut Criterion) {
    let p = VehicleParams::default_vehicle();
    let settings = RegionSettings {
        samples: 100_000,
        half_widths: RegionBox {
            theta_deg: 0.0,
            q_deg_s: 0.0,
            ..RegionBox::default()
        },
        ..RegionSettings::default()
    };
    let mut g = c.benchmark_group("verify region");
    g.sample_size(10);
    g.bench_function("100,000 samples + 8 refinements, all cores", |b| {
        b.iter(|| verify_region(&p, &spec_24km_mach5(settings)).unwrap())
    });
    g.finish();
}

/// The interval certificate: one box enclosure (input fixed-point enclosure, one point and
/// one `DualVec<Interval, 7>` evaluation of W₂ and Ẇ₂); one 5-D shell box with the
/// second-order form and with the first-order forms alone; the branch and bound of the
/// default box with the shell [0.757, 7.57] on a budget of 20,000 boxes; and the complete
/// (h, V, γ_D) certificate of W₂ + 3 s·C. (The 5-D certificate, about 5 minutes, is timed
/// by one CLI run in the README, not here.)
fn certificate(c: &mut Criterion) {
    use waverider_analysis::verify::certify::{
        certify, BnbSettings, CertifyOutcome, CertifyProblem, ScaledBox,
    };
    let p = VehicleParams::default_vehicle();
    // The problem at (24 km, Mach 5, 5000 kg) on the default box, for W₂ + τ C.
    let problem_with = |cross_time_s: f64| {
        CertifyProblem::new(
            &p,
            &spec_24km_mach5(RegionSettings::default()),
            cross_time_s,
        )
        .unwrap()
    };
    let problem = problem_with(0.0);
    let b = ScaledBox {
        lo: [0.2, -0.3, 0.3, 0.0, -0.2],
        hi: [0.325, -0.175, 0.425, 0.125, -0.075],
    };
    let mut g = c.benchmark_group("verify certify");
    g.bench_function("one box enclosure (W2, W2dot, inputs)", |bch| {
        bch.iter(|| problem.enclose(&b))
    });
    // A box of the 5-D shell of the strict function (W = 1.07 at its centre, half-width
    // 1/80 of the box), where the first-order forms leave Ẇ's sign open and the
    // second-order form proves Ẇ < 0.
    let strict_problem = problem_with(3.0);
    let centre = [0.021, 0.033, 0.083, 0.104, 0.046];
    let shell_box = ScaledBox {
        lo: centre.map(|c| c - 0.0125),
        hi: centre.map(|c| c + 0.0125),
    };
    g.bench_function("one shell box with the second-order form", |bch| {
        bch.iter(|| strict_problem.enclose(&shell_box))
    });
    let first_order = problem_with(3.0).first_order_only();
    g.bench_function("the same box, first-order forms only", |bch| {
        bch.iter(|| first_order.enclose(&shell_box))
    });
    g.sample_size(10);
    let bnb = BnbSettings {
        c1: 0.757,
        c2: 7.57,
        max_boxes: 20_000,
        max_depth: 30,
        max_seconds: None,
    };
    g.bench_function("branch and bound, 20,000 boxes, all cores", |bch| {
        bch.iter(|| certify(&p, &spec_24km_mach5(RegionSettings::default()), 0.0, &bnb).unwrap())
    });
    // A complete certificate: the strict function (τ = 3 s) on the default box with θ = θ_c
    // and q = q_c pinned, shell [0.18, 1.8] (the CLI test's).
    let slice = RegionSettings {
        half_widths: waverider_analysis::verify::RegionBox {
            theta_deg: 0.0,
            q_deg_s: 0.0,
            ..Default::default()
        },
        ..RegionSettings::default()
    };
    let strict = BnbSettings {
        c1: 0.18,
        c2: 1.8,
        max_boxes: 200_000,
        max_depth: 60,
        max_seconds: None,
    };
    g.bench_function(
        "certificate of W2 + 3 s C on (h, V, gamma_D), all cores",
        |bch| {
            bch.iter(|| {
                let c = certify(&p, &spec_24km_mach5(slice), 3.0, &strict).unwrap();
                assert_eq!(c.result.outcome, CertifyOutcome::Certified);
                c
            })
        },
    );
    g.finish();
}

/// The problem at (24 km, Mach 5, 5000 kg), nominal, default gains, with `region`.
fn spec_24km_mach5(region: RegionSettings) -> waverider_analysis::verify::RegionProblem {
    let point = waverider_analysis::OperatingPoint {
        altitude_m: 24_000.0,
        mach: 5.0,
        mass_kg: 5000.0,
    };
    waverider_analysis::verify::RegionProblem::new(point, Gains::default()).with_settings(region)
}

criterion_group!(benches, decomposition, flight, region, certificate);
criterion_main!(benches);
