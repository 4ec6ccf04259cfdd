//! `verify region` and `verify certify` of the integral law: W_I (I4) and its rate (I9)
//! over the box extended by the estimates (`docs/integral-law.md` §10b).
//!
//! References: Ẇ_I of a sample against a central difference of W_I itself along the flow
//! with the estimates moving (the flow is the model's (11), the estimates' rates those the
//! sample reports); the decomposition adding up to Ẇ_I; with zero estimates the compensated
//! law is the paper's bit for bit, so W_I = W₂ and Ẇ_I − Ẇ₂ is the estimate hold alone; the
//! quadratic homogeneity of Ẇ_I at the rest point (the same fraction of increases in a box
//! and in the box shrunk tenfold), and the altitude integral as its cause (with T_I → ∞ no
//! increase is left near the rest point).

use waverider_analysis::verify::{
    certify::CertifyProblem, verify_region, Cause, EstimateBox, RegionPoint, RegionProblem,
    RegionResult, RegionSettings,
};
use waverider_analysis::{AnalysisError, OperatingPoint};
use waverider_design::{ControlLaw, Gains, IntegralGains, IntegralLaw, LeverMode};
use waverider_model::{
    DesignVehicle, InputVector, ModelScaling, Plant, StateVector, VehicleParams,
};

const POINT: OperatingPoint = OperatingPoint {
    altitude_m: 24_000.0,
    mach: 5.0,
    mass_kg: 5000.0,
};

/// The default box (offsets and estimates) divided by `shrink`.
fn settings(shrink: f64, samples: usize) -> RegionSettings {
    RegionSettings {
        samples,
        ..RegionSettings::default()
    }
    .shrunk(shrink)
}

fn check(integral: IntegralGains, settings: RegionSettings) -> (RegionResult, Vec<RegionPoint>) {
    let p = VehicleParams::default_vehicle();
    RegionProblem::new(POINT, Gains::default())
        .with_integral_law(integral)
        .with_settings(settings)
        .check(&p)
        .unwrap()
}

#[test]
fn the_rate_of_w_i_is_the_derivative_of_w_i_along_the_flow_with_the_estimates_moving() {
    // Shrunk tenfold the box has no saturation (ψ' saturates at 500 m), so W_I is smooth
    // along the flow: central difference with step s of W_I(x + s ẋ, β̂ + s a) at the sample's
    // inputs held, O(s²), against the sample's dual-number Ẇ_I.
    let params = VehicleParams::default_vehicle();
    let (_, points) = check(IntegralGains::default(), settings(10.0, 64));
    let model =
        DesignVehicle::with_scaling(&params, POINT.mass_kg, &ModelScaling::default()).unwrap();
    let v0 = POINT.mach * params.environment.speed_of_sound_mps;
    let paper = ControlLaw::new(
        model.clone(),
        Gains::default(),
        LeverMode::Reference,
        POINT.altitude_m,
        v0,
    )
    .unwrap();
    let base = IntegralLaw::new(paper, IntegralGains::default()).unwrap();
    let weights = base.weights();
    let mut checked = 0;
    for p in points.iter().filter(|p| !p.saturations.any()) {
        let e = p.extended.expect("the integral law's samples carry W_I");
        let x = StateVector::from(p.state);
        let u = InputVector::from(p.inputs);
        let xdot = model.derivatives(&x, &u);
        let w_i = |s: f64| {
            let mut law = base.clone();
            let beta: [f64; 3] = std::array::from_fn(|i| e.estimates[i] + s * e.rates[i]);
            law.set_estimates(beta);
            let xs = x + xdot * s;
            let l = law.paper_law();
            l.w2(&l.to_feedback_coordinates(&xs), &u)
                + (0..3)
                    .map(|i| 0.5 * weights[i] * beta[i] * beta[i])
                    .sum::<f64>()
        };
        assert!(
            (w_i(0.0) - e.w_i).abs() <= 1e-12 * e.w_i,
            "{} {}",
            w_i(0.0),
            e.w_i
        );
        let s = 1e-3;
        let fd = (w_i(s) - w_i(-s)) / (2.0 * s);
        assert!(
            (fd - e.w_i_dot).abs() <= 1e-6 * p.scale + 1e-9,
            "dW_I/dt {} against the difference {fd} (scale {})",
            e.w_i_dot,
            p.scale
        );
        // The contributions and the definite part add up to Ẇ_I.
        let sum: f64 = p.contributions.iter().sum::<f64>() + p.definite;
        assert!(
            (sum - e.w_i_dot).abs() <= 1e-9 * p.scale,
            "{sum} {}",
            e.w_i_dot
        );
        checked += 1;
    }
    assert!(checked >= 32, "only {checked} unsaturated samples");
}

#[test]
fn with_the_estimates_pinned_at_zero_w_i_is_the_papers_w2() {
    // β̂ = 0: the compensated law is the paper's bit for bit, so the samples are the paper's
    // (same states, W₂ and Ẇ₂) and W_I = W₂; Ẇ_I adds the estimate hold J = (∂W₂/∂β̂)·a only
    // (the estimates' part Σ c_i β̂_i a_i is zero).
    let params = VehicleParams::default_vehicle();
    let pinned = RegionSettings {
        samples: 256,
        estimates: EstimateBox {
            attitude_deg: 0.0,
            specific_force_mps2: 0.0,
            pitch_acceleration_deg_s2: 0.0,
        },
        ..RegionSettings::default()
    };
    let (_, integral) = check(IntegralGains::default(), pinned);
    let (_, paper) = verify_region(
        &params,
        &RegionProblem::new(POINT, Gains::default()).with_settings(pinned),
    )
    .unwrap();
    for (i, p) in integral.iter().zip(&paper) {
        let e = i.extended.unwrap();
        assert_eq!(i.state, p.state);
        assert_eq!(i.w2.to_bits(), p.w2.to_bits());
        assert_eq!(i.w2_dot.to_bits(), p.w2_dot.to_bits());
        assert_eq!(e.w_i.to_bits(), p.w2.to_bits());
        let hold = i.contributions[Cause::EstimateHold as usize];
        assert!((e.w_i_dot - (p.w2_dot + hold)).abs() <= 1e-12 * i.scale);
    }
}

#[test]
fn the_altitude_integral_makes_the_rate_indefinite_at_every_scale() {
    // Near the rest point Ẇ_I is a quadratic form: the fraction of the box where it is
    // positive does not change when the box shrinks tenfold, and the largest increase shrinks
    // with the square of the scale. The cause is the altitude integral: with T_I = 1e12 s
    // (no integral) no increase is left near the rest point.
    let (ten, _) = check(IntegralGains::default(), settings(10.0, 8192));
    let (hundred, _) = check(IntegralGains::default(), settings(100.0, 8192));
    assert!(ten.violations > 100, "{}", ten.violations);
    assert_eq!(ten.worst.cause, Some(Cause::AltitudeIntegral));
    assert_eq!(hundred.worst.cause, Some(Cause::AltitudeIntegral));
    let (f10, f100) = (ten.violation_fraction, hundred.violation_fraction);
    assert!((f10 - f100).abs() < 0.1 * f10, "{f10} {f100}");
    let (r10, r100) = (
        ten.worst.extended.unwrap().w_i_dot,
        hundred.worst.extended.unwrap().w_i_dot,
    );
    assert!((r10 / r100 - 100.0).abs() < 20.0, "{r10} {r100}");
    let no_integral = IntegralGains {
        t_integral_s: 1e12,
        ..IntegralGains::default()
    };
    let (r, _) = check(no_integral, settings(10.0, 8192));
    assert_eq!(r.violations, 0, "{:?}", r.worst);
}

#[test]
fn certify_refuses_the_integral_law_with_the_measured_obstruction() {
    let params = VehicleParams::default_vehicle();
    let spec = RegionProblem::new(POINT, Gains::default())
        .with_integral_law(IntegralGains::default())
        .with_settings(RegionSettings {
            samples: 2048,
            ..RegionSettings::default()
        });
    let e = CertifyProblem::new(&params, &spec, 3.0).err().unwrap();
    assert!(matches!(e, AnalysisError::NotCertifiable { .. }), "{e}");
    assert!(!e.is_bad_input());
    let text = e.to_string();
    assert!(
        text.contains("altitude-integral") && text.contains("shrunk 100x"),
        "{text}"
    );
}

#[test]
fn an_estimate_box_reaching_the_projection_bound_is_refused_by_name() {
    let params = VehicleParams::default_vehicle();
    let spec = RegionProblem::new(POINT, Gains::default())
        .with_integral_law(IntegralGains::default())
        .with_settings(RegionSettings {
            estimates: EstimateBox {
                attitude_deg: 6.0,
                ..EstimateBox::default()
            },
            ..RegionSettings::default()
        });
    let e = spec.check(&params).unwrap_err().to_string();
    assert!(
        e.contains("attitude_deg = 6") && e.contains("integral.attitude_bound_deg"),
        "{e}"
    );
}
