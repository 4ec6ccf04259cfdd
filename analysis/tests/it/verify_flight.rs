//! `verify flight` on the embedded scenarios: where W₀, W₁, W₂ increase and why.
//!
//! References: the proof's structure (`design/src/decomposition.rs`): on the controller's own
//! model W₂ can only increase through a saturation or the reduction's neglected terms; what
//! the simulated plant adds is, by definition, the model error; the decomposition is a
//! hand-derived formula checked against the dual-number rate.

use waverider_analysis::flight::{build_control_law, FlightSettings};
use waverider_analysis::scenario::{Scenario, EMBEDDED_SCENARIOS};
use waverider_analysis::verify::{
    verify_flight, Cause, CheckedFunction, FlightVerification, IncreaseTolerance, Outcome,
    VerifyFlightSettings,
};
use waverider_analysis::BuiltinVehicle;
use waverider_design::{Gains, LeverMode, LyapunovFunction};
use waverider_model::{ModelKind, VehicleParams};

fn verify(
    scenario: &str,
    case: &str,
    kind: ModelKind,
    tolerance: IncreaseTolerance,
) -> (
    FlightVerification,
    Vec<waverider_analysis::flight::LyapunovSample>,
) {
    let p = VehicleParams::default_vehicle();
    let sc = Scenario::load(scenario, &p).unwrap();
    let c = sc.case(case).unwrap();
    let law = build_control_law(&p, &sc, &c, Gains::default(), LeverMode::Reference).unwrap();
    let plant = BuiltinVehicle::new(&p, kind, sc.start.mass_kg).unwrap();
    let settings = VerifyFlightSettings {
        flight: FlightSettings::default(),
        tolerance,
        record_every: 1,
    };
    verify_flight(&plant, law, &sc, case, &settings, |_| {}).unwrap()
}

#[test]
fn on_its_own_model_the_launch_never_increases_w2_and_w0_w1_increase_only_through_lags_and_saturations(
) {
    // The nominal unhealthy launch on the design plant: the controller's model is the plant
    // (up to the fuel gauge's stale mass between refreshes). (39) makes Ẇ₂ ≤ 0 wherever δ is
    // not saturated, including when q̄ saturates (the pitch term −c_θ(θ−θ_c) sat(k_θ(θ−θ_c))
    // stays ≤ 0). δ never saturates on this flight, so W₂ must not increase at all — not
    // even by a rounding-sized amount (τ = 0).
    let strict = IncreaseTolerance {
        relative_rate_per_s: 0.0,
        min_relative_rise: 0.0,
    };
    let (v, samples) = verify("unhealthy-launch", "nominal", ModelKind::Design, strict);
    assert!(v.completed);
    assert!(samples.iter().all(|s| !s.saturations.delta));
    let w2: Vec<_> = v
        .increase_intervals
        .iter()
        .filter(|i| i.function == LyapunovFunction::W2)
        .collect();
    assert!(w2.is_empty(), "W2 increases on the design plant: {w2:?}");
    // W₀ and W₁ are not Lyapunov functions of the closed loop by themselves: W₀ increases
    // while θ lags θ_c, W₁ while q lags q_c or k_θ(θ − θ_c) is clipped at ±q̄. With the
    // default tolerance every interval is caused by one of those (or a saturation), and every
    // W₁ interval ends while the pitch saturation still acts (the launch starts with
    // θ − θ_c ≈ −13°: k_θ(θ − θ_c) is at −q̄ for the first two seconds).
    let (v, samples) = verify(
        "unhealthy-launch",
        "nominal",
        ModelKind::Design,
        IncreaseTolerance::default(),
    );
    assert_eq!(v.outcome, Outcome::ExplainedIncreases);
    let pitch_end = samples
        .iter()
        .find(|s| !s.saturations.pitch)
        .map(|s| s.t_s)
        .unwrap();
    assert!(pitch_end > 1.0, "pitch saturation ends at {pitch_end} s");
    for i in &v.increase_intervals {
        // The paper's law has no W_I: no interval of it can appear.
        let allowed: &[Cause] = match i.function {
            CheckedFunction::W0 => &[
                Cause::AttitudeLag,
                Cause::AlphaSaturation,
                Cause::EtaSaturation,
            ],
            CheckedFunction::W1 => &[Cause::PitchSaturation, Cause::PitchRateLag],
            CheckedFunction::W2 | CheckedFunction::WI => &[],
        };
        assert!(allowed.contains(&i.cause), "{i:?}");
        if i.function == LyapunovFunction::W1 {
            assert!(
                i.end_s <= pitch_end,
                "{i:?} ends after the pitch saturation ({pitch_end} s)"
            );
        }
    }
}

#[test]
fn on_the_truth_plant_every_increase_of_w2_is_model_error() {
    // The same launch against the truth model (tables, nonlinear inlet, thrust moment): the
    // controller's own flow still decreases W₂ (previous test), so what makes W₂ increase is
    // the difference of the flows, attributed to `model-error`.
    let (v, _) = verify(
        "unhealthy-launch",
        "nominal",
        ModelKind::Truth,
        IncreaseTolerance::default(),
    );
    assert_eq!(v.outcome, Outcome::ExplainedIncreases);
    let w2: Vec<_> = v
        .increase_intervals
        .iter()
        .filter(|i| i.function == LyapunovFunction::W2)
        .collect();
    assert!(!w2.is_empty());
    for i in w2 {
        assert_eq!(i.cause, Cause::ModelError, "{i:?}");
        // rise = definite + Σ contributions (the contributions add up to Ẇ at every instant;
        // the integrals inherit it up to the rounding of the trapezoid sums).
        let sum: f64 = i.definite + i.contributions.values().sum::<f64>();
        assert!(
            (sum - i.rise).abs() <= 1e-9 * (i.definite.abs() + i.rise.abs()),
            "{i:?}"
        );
    }
}

#[test]
fn along_every_embedded_scenario_the_rates_match_the_recorded_w_and_the_terms_add_up() {
    // AD Ẇ against the change of W over each hold interval (trapezoid), relative to the
    // largest |Ẇ| of the flight: below 1e-3 (the bound; measured ≤ 4.7e-4). The
    // decomposition's residual against the dual-number rate along (15): below 1e-12 of the
    // largest Σ|terms| (round-off; measured ≤ 1e-14).
    for (name, _) in EMBEDDED_SCENARIOS {
        for kind in [ModelKind::Truth, ModelKind::Design] {
            let (v, _) = verify(name, "nominal", kind, IncreaseTolerance::default());
            assert!(v.completed, "{name}");
            assert!(
                v.max_ad_fd_rel_error < 1e-3,
                "{name} {kind:?}: {}",
                v.max_ad_fd_rel_error
            );
            assert!(
                v.max_decomposition_residual < 1e-12,
                "{name} {kind:?}: {:e}",
                v.max_decomposition_residual
            );
            assert_ne!(v.outcome, Outcome::UnexplainedIncreases, "{name} {kind:?}");
            // Each reference switch after the first reference is one jump.
            let sc = Scenario::load(name, &VehicleParams::default_vehicle()).unwrap();
            assert_eq!(v.jumps.len(), sc.references.len() - 1, "{name}");
        }
    }
}
