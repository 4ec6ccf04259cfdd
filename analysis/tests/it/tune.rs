//! `tune` on the default vehicle: the tuned gains checked by simulation, independently of the
//! tuner (its own flights are not reused): the limits after the recovery window in every
//! flight of the tuning set, and the launch's pitch-rate peak inside the window.

use waverider_analysis::flight::{
    build_control_law, simulate, SimulationSettings, TrackingCriteria,
};
use waverider_analysis::scenario::Scenario;
use waverider_analysis::tune::{tune, validate_gains, Family, Targets, TuneSettings, TuneStatus};
use waverider_design::{Gains, LeverMode};
use waverider_model::{TruthVehicle, VehicleParams};

#[test]
fn the_tuned_gains_hold_the_limits_in_every_tuning_flight_and_lower_the_launch_peak() {
    let p = VehicleParams::default_vehicle();
    let s = TuneSettings::for_vehicle(&p);
    let r = tune(&p, &Gains::default(), &Targets::default(), &s, |_| {}).unwrap();
    let gains = r.gains.expect("the paper's tuned gains");
    assert_eq!(r.law, "paper");
    // The default problem converges (README: `status converged`); an iteration limit is a
    // failure of the tuning, not a pass.
    assert_eq!(
        r.status,
        TuneStatus::Converged,
        "after {} iterations",
        r.iterations
    );
    // Every flight of the tuning set, simulated with the tuned gains: after the window (the
    // tracking statistics' settling time set to it) α within its limits and |q| ≤ q_max +
    // 0.1°/s.
    let criteria = TrackingCriteria {
        settling_time_s: s.window_s,
        ..TrackingCriteria::default()
    };
    for name in &s.scenarios {
        for case_name in &s.cases {
            for &m in &s.masses_kg {
                let mut sc = Scenario::load(name, &p).unwrap();
                sc.start.mass_kg = m;
                let case = sc.case(case_name).unwrap();
                let plant = TruthVehicle::new(&p, m).unwrap();
                let law = build_control_law(&p, &sc, &case, gains, LeverMode::Reference).unwrap();
                let settings = SimulationSettings {
                    record: false,
                    criteria,
                    ..SimulationSettings::default()
                };
                let sum = simulate(&plant, law, &sc, case_name, &settings, |_| {})
                    .unwrap()
                    .summary;
                let what = format!("{name} / {case_name} / {m} kg");
                assert!(sum.completed, "{what}");
                assert!(
                    sum.max_alpha_deg_after_1s <= s.alpha_max_deg,
                    "{what}: {}",
                    sum.max_alpha_deg_after_1s
                );
                assert!(
                    sum.min_alpha_deg_after_1s >= s.alpha_min_deg,
                    "{what}: {}",
                    sum.min_alpha_deg_after_1s
                );
                assert!(
                    sum.max_abs_q_deg_s_after_1s <= s.q_max_deg_s + 0.1,
                    "{what}: {}",
                    sum.max_abs_q_deg_s_after_1s
                );
            }
        }
    }
    // The launch's peak |q| inside the window: 21.1°/s with the default gains (the issue's
    // 21–22.5°/s over the cases), lower with the tuned ones.
    let d = validate_gains(
        &p,
        &Gains::default(),
        &["unhealthy-launch"],
        &["nominal"],
        1.0,
    )
    .unwrap();
    let t = validate_gains(&p, &gains, &["unhealthy-launch"], &["nominal"], 1.0).unwrap();
    assert!(
        d[0].max_abs_q_window_deg_s > 21.0,
        "{}",
        d[0].max_abs_q_window_deg_s
    );
    assert!(
        t[0].max_abs_q_window_deg_s < 21.0,
        "{}",
        t[0].max_abs_q_window_deg_s
    );
    // The tuned file is a valid gains file.
    let text = gains.to_toml_string();
    assert_eq!(Gains::from_toml_str(&text, "tuned").unwrap(), gains);
}

#[test]
fn an_aoa_limit_below_every_trim_is_infeasible_before_any_flight() {
    // α_max = 1° with the 0.5° margin: the truth model trims the launch's reference
    // (22 km, Mach 4) at about 4.3°.
    let p = VehicleParams::default_vehicle();
    let s = TuneSettings {
        alpha_max_deg: 1.0,
        ..TuneSettings::for_vehicle(&p)
    };
    let r = tune(&p, &Gains::default(), &Targets::default(), &s, |_| {}).unwrap();
    match r.status {
        TuneStatus::Infeasible { family, condition } => {
            assert_eq!(family, Family::AlphaMax);
            assert!(
                condition.contains("unhealthy-launch") && condition.contains("alpha"),
                "{condition}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(r.iterations, 0);
}

#[test]
fn the_integral_law_is_tuned_with_its_own_gains_free_and_checked_by_simulation() {
    // The integral law tuned on the launch × the three cases at full mass: its four gains
    // among the free variables (fourteen dual directions), the same AoA and pitch-rate
    // limits. Checked independently: each flight re-simulated with the tuned law built by
    // hand reaches the largest α after the window that the tuner reports (its flights sample
    // every 0.05 s, the summary every step: never lower, at most 0.05° higher); the simulated
    // merit never rises from one iteration to the next (steps are accepted by simulation);
    // the gains file written selects the integral law with the tuned [integral] gains.
    use waverider_analysis::flight::{IntegralLawDesign, LawDesign};
    use waverider_analysis::tune::{TuneVariable, TuningProblem};
    use waverider_design::{GainsFile, IntegralGains, LawKind};
    let p = VehicleParams::default_vehicle();
    let settings = TuneSettings {
        scenarios: vec!["unhealthy-launch".into()],
        masses_kg: vec![p.mass.initial_kg],
        max_iterations: 3,
        ..TuneSettings::for_vehicle(&p)
    };
    let truth = TruthVehicle::new(&p, p.mass.initial_kg).unwrap();
    let start = IntegralGains::default();
    // The paper's problem refuses the integral law's gains as free variables, by name.
    let e = TuningProblem::new(
        &p,
        &truth,
        Gains::default(),
        Targets::for_law(LawKind::Integral),
        settings.clone(),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        e.contains("t_integral_s") || e.contains("c_attitude"),
        "{e}"
    );
    let problem = TuningProblem::new(
        &p,
        &truth,
        Gains::default(),
        Targets::default(),
        settings.clone(),
    )
    .unwrap()
    .with_integral_law(start, Targets::for_law(LawKind::Integral))
    .unwrap();
    let outcome = problem
        .tune_and_validate(&["unhealthy-launch"], |_| {})
        .unwrap();
    let r = &outcome.result;
    assert!(r.status.has_gains(), "{:?}", r.status);
    let tuned = r.integral_gains.expect("the integral law's tuned gains");
    let paper = r.gains.expect("the paper's gains underneath");
    assert_eq!(r.law, "integral");
    assert_eq!(r.start_integral_gains, Some(start));
    for v in [
        TuneVariable::TIntegralS,
        TuneVariable::CAttitude,
        TuneVariable::CSpecificForceS,
        TuneVariable::CPitchS2,
    ] {
        let (_, a, b) = r
            .variables
            .iter()
            .find(|(n, _, _)| n == v.name())
            .unwrap_or_else(|| panic!("{} not free", v.name()));
        // exp(ln x) is x to the last bit or two.
        let given = v.value_in(&Gains::default(), Some(&start));
        assert!((a - given).abs() <= 1e-14 * given, "{a} {given}");
        assert_eq!(*b, v.value_in(&paper, Some(&tuned)));
    }
    for w in r.history.windows(2) {
        assert!(w[1].merit <= w[0].merit, "{:?}", r.history);
    }
    let law = IntegralLawDesign {
        gains: paper,
        integral: tuned,
        lever_mode: LeverMode::Reference,
    };
    let sc = Scenario::load("unhealthy-launch", &p).unwrap();
    for peaks in &r.predicted {
        let case = sc.case(&peaks.case).unwrap();
        let built = law.build(&p, &sc, &case).unwrap();
        let sum = simulate(
            &truth,
            built,
            &sc,
            &peaks.case,
            &SimulationSettings::default(),
            |_| {},
        )
        .unwrap()
        .summary;
        let g = sum.max_alpha_deg_after_1s - (settings.alpha_max_deg - settings.margin_deg);
        assert!(
            g >= peaks.simulated_alpha_max - 1e-9 && g - peaks.simulated_alpha_max < 0.05,
            "{}: {g} against the tuner's {}",
            peaks.case,
            peaks.simulated_alpha_max
        );
    }
    let text = outcome.gains_file("test").unwrap();
    let file = GainsFile::from_toml_str(&text, "tuned").unwrap();
    assert_eq!(file.law, LawKind::Integral);
    assert_eq!(file.integral, tuned);
    assert_eq!(file.gains, paper);
    assert!(outcome.validation.is_some());
}
