//! The schedule against closed forms of the design model: the altitude rule, the trim
//! relation (16), the lever (14), and the throttle limit as the only infeasibility.

use waverider_analysis::schedule::{schedule, ScheduleSettings};
use waverider_model::{DesignVehicle, ModelKind, VehicleParams};

#[test]
fn design_points_follow_the_schedule_the_trim_relation_and_the_closed_form_lever() {
    let p = VehicleParams::default_vehicle();
    let s = ScheduleSettings {
        points: 9,
        ..ScheduleSettings::for_vehicle(&p)
    };
    let points = schedule(&p, &s).unwrap();
    assert_eq!(points.len(), 2 * 2 * 9);
    for pt in points.iter().filter(|x| x.model == ModelKind::Design) {
        // h = 20000 + 2500 (M − 4) m inside [20, 30] km (Mach 4 … 8 stays inside).
        assert!((pt.altitude_m - (20_000.0 + 2_500.0 * (pt.mach - 4.0))).abs() < 1e-9);
        let m = DesignVehicle::new(&p, pt.mass_kg).unwrap();
        let v = pt.mach * p.environment.speed_of_sound_mps;
        // (16): ρ(h) φ(V) (α − α_L0) = g, exact for the design model's level trim.
        let alpha = m.trim_relation_alpha(pt.altitude_m, v).to_degrees();
        assert!(
            (pt.alpha_deg - alpha).abs() < 1e-8,
            "M {}: {} vs {alpha}",
            pt.mach,
            pt.alpha_deg
        );
        // (14) in closed form: l_e = −(J/(m l_ref)) (C_Lδ/C_mδ) S(V).
        let lever = m.lever_closed_form(v);
        assert!(
            (pt.lever_m - lever).abs() <= 1e-9 * lever.abs(),
            "{} vs {lever}",
            pt.lever_m
        );
        // The elevator acts on lift: δ → h is non-minimum phase at every point.
        assert!(pt.rhp_zero_h().is_some(), "M {}", pt.mach);
        // At full mass the throttle runs out above Mach 6.5 (η > 1), nothing else.
        if !pt.feasible {
            assert!(
                pt.eta > 1.0 && pt.violations.iter().all(|v| v.contains("eta")),
                "{:?}",
                pt.violations
            );
        }
        assert_eq!(pt.feasible, pt.eta <= 1.0);
    }
}

#[test]
fn bad_requests_name_the_quantity() {
    let p = VehicleParams::default_vehicle();
    let base = ScheduleSettings::for_vehicle(&p);
    let err = |s: ScheduleSettings| schedule(&p, &s).unwrap_err().to_string();
    assert!(err(ScheduleSettings {
        mach_min: 7.0,
        mach_max: 5.0,
        ..base.clone()
    })
    .contains("mach_min = 7"));
    assert!(err(ScheduleSettings {
        points: 1,
        ..base.clone()
    })
    .contains("points = 1"));
    assert!(err(ScheduleSettings {
        mach_max: 12.0,
        ..base.clone()
    })
    .contains("mach_max = 12"));
    assert!(err(ScheduleSettings {
        masses_kg: vec![9000.0],
        ..base.clone()
    })
    .contains("mass_kg = 9000"));
}
