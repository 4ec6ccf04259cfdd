//! Ẇ from one dual-number evaluation per instant against the recorded W along every
//! embedded scenario (the flight core's `LyapunovObserver`).

use waverider_analysis::flight::{build_control_law, Flight, FlightSettings, LyapunovObserver};
use waverider_analysis::scenario::{Scenario, EMBEDDED_SCENARIOS};
use waverider_design::{Gains, LeverMode};
use waverider_model::{TruthVehicle, VehicleParams};

#[test]
fn dual_number_rates_equal_the_change_of_the_recorded_w_along_every_embedded_scenario() {
    let p = VehicleParams::default_vehicle();
    for (name, _) in EMBEDDED_SCENARIOS {
        let sc = Scenario::load(name, &p).unwrap();
        let case = sc.case("nominal").unwrap();
        let law =
            build_control_law(&p, &sc, &case, Gains::default(), LeverMode::Reference).unwrap();
        let plant = TruthVehicle::new(&p, sc.start.mass_kg).unwrap();
        let flight = Flight::new(&plant, law, &sc, FlightSettings::default()).unwrap();
        let mut obs = LyapunovObserver::new(&plant, flight.n_steps());
        let end = flight.run(&mut obs).unwrap();
        assert!(end.completed, "{name}");
        let (rel, checked) = obs.max_ad_fd_rel_error();
        println!(
            "{name}: AD vs FD relative {rel:?} over {checked} intervals, worst at {:?} s",
            obs.worst_at_s()
        );
        // Every interval but those across a reference switch or a fuel-gauge refresh (one
        // per 10 s) is checked.
        assert!(
            checked as f64 >= 0.99 * end.steps as f64,
            "{name}: {checked}"
        );
        for (i, r) in rel.iter().enumerate() {
            assert!(*r < 1e-3, "{name}: W{i} AD vs FD {r:.3e}");
        }
        assert_eq!(obs.samples().len(), end.steps + 1);
    }
}
