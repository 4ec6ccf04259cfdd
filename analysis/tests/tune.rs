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
                let law = build_control_law(&p, &sc, &case, r.gains, LeverMode::Reference).unwrap();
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
    let t = validate_gains(&p, &r.gains, &["unhealthy-launch"], &["nominal"], 1.0).unwrap();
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
    let text = r.gains.to_toml_string();
    assert_eq!(Gains::from_toml_str(&text, "tuned").unwrap(), r.gains);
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
