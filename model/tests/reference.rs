//! Reference checks of the model layer, each against an independent computation.

use nalgebra::{SMatrix, SVector};
use num_dual::{jacobian, DualSVec64};
use proptest::prelude::*;
use waverider_model::plant::{InputVector, StateVector};
use waverider_model::{
    lever_at, solve_equilibrium, trim, trim_manifold, DesignVehicle, Plant, TrimError,
    TrimSettings, TruthVehicle, VehicleParams,
};

fn params() -> VehicleParams {
    VehicleParams::default_vehicle()
}

/// The operating points the issue names, (altitude m, Mach, mass kg).
const POINTS: [(f64, f64, f64); 4] = [
    (20_000.0, 4.0, 5000.0),
    (24_000.0, 5.0, 5000.0),
    (26_000.0, 6.0, 4000.0),
    (30_000.0, 8.0, 3000.0),
];

#[test]
fn design_trim_converges_and_matches_the_trim_relation() {
    let p = params();
    for (h, mach, m) in POINTS {
        let v = DesignVehicle::new(&p, m).unwrap();
        let t = trim(&v, h, mach * 300.0, &TrimSettings::default()).unwrap();
        // Newton residual → 0.
        assert!(t.residual_norm < 1e-10, "{h} {mach}: {}", t.residual_norm);
        // Independent recomputation of the residual from the vector field.
        let f = v.derivatives(&t.state(), &t.input());
        assert!(f.norm() < 1e-10);
        // The control-oriented relation ρ(h₀) φ(V₀) ᾱ₀ = g gives the same α (same equilibrium).
        let alpha_relation = v.trim_relation_alpha(h, mach * 300.0);
        assert!(
            (t.alpha_rad - alpha_relation).abs() < 1e-12,
            "{} vs {}",
            t.alpha_rad,
            alpha_relation
        );
        // Documented ranges: trim AoA 1°–7.5°, elevator 8°–15°.
        let a = t.alpha_rad.to_degrees();
        assert!(a > 1.0 && a < 7.5, "alpha {a}");
        let d = t.delta_rad.to_degrees();
        assert!(d > 7.0 && d < 16.0, "delta {d}");
    }
}

#[test]
fn truth_trim_converges_on_the_tables() {
    let p = params();
    for (h, mach, m) in POINTS {
        let v = TruthVehicle::new(&p, m).unwrap();
        // Unchecked: the truth inlet loses 6 % at Mach 8 and drag grows with δ², so the
        // (30 km, Mach 8, 3000 kg) equilibrium needs η ≈ 1.03 on the simulated plant.
        let t = solve_equilibrium(&v, h, mach * 300.0, None, &TrimSettings::default()).unwrap();
        assert!(t.residual_norm < 1e-10, "{h} {mach}: {}", t.residual_norm);
        assert!(v.derivatives(&t.state(), &t.input()).norm() < 1e-10);
        if mach == 8.0 {
            assert!(t.eta > 1.0 && t.eta < 1.1, "eta {}", t.eta);
        } else {
            assert!(t.eta < 1.0);
        }
    }
}

#[test]
fn throttle_above_one_is_refused_with_the_limit_named() {
    // default-vehicle.md: at 30 km, Mach 8, 5000 kg the drag needs η ≈ 1.66.
    let p = params();
    let v = DesignVehicle::new(&p, 5000.0).unwrap();
    match trim(&v, 30_000.0, 2400.0, &TrimSettings::default()) {
        Err(TrimError::LimitViolated { violations, point }) => {
            assert_eq!(violations.len(), 1);
            assert_eq!(violations[0].name, "eta");
            assert!((point.eta - 1.66).abs() < 0.01, "eta {}", point.eta);
            assert!(point.residual_norm < 1e-10);
            let msg = TrimError::LimitViolated {
                violations: violations.clone(),
                point: point.clone(),
            }
            .to_string();
            assert!(
                msg.contains("eta = 1.6") && msg.contains("exceeds its maximum 1"),
                "{msg}"
            );
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn bad_requests_are_refused_before_any_iteration() {
    let p = params();
    let v = DesignVehicle::new(&p, 5000.0).unwrap();
    let s = TrimSettings::default();
    for (h, vel) in [(f64::NAN, 1200.0), (20_000.0, -300.0), (90_000.0, 1200.0)] {
        assert!(matches!(trim(&v, h, vel, &s), Err(TrimError::Request(_))));
    }
    assert!(DesignVehicle::new(&p, 0.0).is_err());
    assert!(DesignVehicle::new(&p, f64::NAN).is_err());
}

/// Central-difference Jacobian of f at (x, u), step relative to each variable's scale.
fn fd_jacobian<P: Plant>(
    plant: &P,
    x: &StateVector<f64>,
    u: &InputVector<f64>,
) -> SMatrix<f64, 5, 7> {
    let z: SVector<f64, 7> = SVector::from([x[0], x[1], x[2], x[3], x[4], u[0], u[1]]);
    let scale = [1.0, 1.0, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3];
    let mut j = SMatrix::<f64, 5, 7>::zeros();
    for k in 0..7 {
        let h = 1e-5 * (z[k].abs() + scale[k]);
        let mut zp = z;
        let mut zm = z;
        zp[k] += h;
        zm[k] -= h;
        let f = |z: &SVector<f64, 7>| {
            plant.derivatives(
                &SVector::from([z[0], z[1], z[2], z[3], z[4]]),
                &SVector::from([z[5], z[6]]),
            )
        };
        j.set_column(k, &((f(&zp) - f(&zm)) / (2.0 * h)));
    }
    j
}

fn dual_jacobian<P: Plant>(
    plant: &P,
    x: &StateVector<f64>,
    u: &InputVector<f64>,
) -> SMatrix<f64, 5, 7> {
    let z: SVector<f64, 7> = SVector::from([x[0], x[1], x[2], x[3], x[4], u[0], u[1]]);
    jacobian(
        |z: SVector<DualSVec64<7>, 7>| {
            plant.derivatives(
                &SVector::from([z[0], z[1], z[2], z[3], z[4]]),
                &SVector::from([z[5], z[6]]),
            )
        },
        &z,
    )
    .1
}

fn assert_jacobians_agree(exact: &SMatrix<f64, 5, 7>, fd: &SMatrix<f64, 5, 7>) {
    for r in 0..5 {
        // Relative to the row's size: entries that cancel to ~0 are compared at that scale.
        let row_scale = exact.row(r).amax().max(1e-300);
        for c in 0..7 {
            let err = (exact[(r, c)] - fd[(r, c)]).abs();
            assert!(
                err <= 1e-6 * row_scale,
                "J[{r},{c}] = {} vs FD {} (row scale {row_scale})",
                exact[(r, c)],
                fd[(r, c)]
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn design_jacobian_equals_central_difference(
        h in 18_000.0f64..32_000.0, mach in 3.5f64..8.5, gamma in -0.1f64..0.1,
        alpha in -0.03f64..0.14, q in -0.15f64..0.15, eta in 0.0f64..1.0,
        delta in -0.2f64..0.4, m in 2600.0f64..5000.0,
    ) {
        let v = DesignVehicle::new(&params(), m).unwrap();
        let x = SVector::from([h, mach * 300.0, gamma, gamma + alpha, q]);
        let u = SVector::from([eta, delta]);
        assert_jacobians_agree(&dual_jacobian(&v, &x, &u), &fd_jacobian(&v, &x, &u));
    }

    #[test]
    fn truth_jacobian_equals_central_difference_inside_a_table_cell(
        h in 18_000.0f64..32_000.0, mach in 3.5f64..8.5, gamma in -0.1f64..0.1,
        alpha in -0.03f64..0.14, q in -0.15f64..0.15, eta in 0.0f64..1.0,
        delta in -0.2f64..0.4,
    ) {
        let v = TruthVehicle::new(&params(), 5000.0).unwrap();
        // Keep the difference stencil inside one table cell (the interpolant has kinks at
        // the nodes, where one-sided slopes differ).
        let (ga, gd, gm) = v.tables().grid();
        let away = |g: &[f64], x: f64, w: f64| g.iter().all(|&n| (n - x).abs() > w);
        prop_assume!(away(ga, alpha, 3e-6) && away(gd, delta, 3e-6) && away(gm, mach, 3e-4));
        let x = SVector::from([h, mach * 300.0, gamma, gamma + alpha, q]);
        let u = SVector::from([eta, delta]);
        assert_jacobians_agree(&dual_jacobian(&v, &x, &u), &fd_jacobian(&v, &x, &u));
    }

    #[test]
    fn trim_residual_vanishes_over_the_envelope(
        h in 20_000.0f64..30_000.0, mach in 4.0f64..8.0, m in 3000.0f64..5000.0,
    ) {
        let v = DesignVehicle::new(&params(), m).unwrap();
        let t = solve_equilibrium(&v, h, mach * 300.0, None, &TrimSettings::default()).unwrap();
        prop_assert!(t.residual_norm < 1e-10);
        prop_assert!((t.alpha_rad - v.trim_relation_alpha(h, mach * 300.0)).abs() < 1e-11);
    }
}

#[test]
fn lever_cancels_the_elevator_in_gamma_d_and_matches_equation_14() {
    let p = params();
    for (h, mach, m) in POINTS {
        let speed = mach * 300.0;
        for kind in 0..2 {
            let (report, closed) = if kind == 0 {
                let v = DesignVehicle::new(&p, m).unwrap();
                let t = trim(&v, h, speed, &TrimSettings::default()).unwrap();
                (
                    lever_at(&v, &t.state(), &t.input()),
                    Some(v.lever_closed_form(speed)),
                )
            } else {
                let v = TruthVehicle::new(&p, m).unwrap();
                let t = solve_equilibrium(&v, h, speed, None, &TrimSettings::default()).unwrap();
                (lever_at(&v, &t.state(), &t.input()), None)
            };
            // Before: the elevator acts on γ̇ (non-minimum phase); after: cancelled to rounding.
            assert!(report.dgamma_dot_ddelta.abs() > 1e-3, "{report:?}");
            assert!(
                report.dgamma_d_dot_ddelta.abs() < 1e-13 * report.dgamma_dot_ddelta.abs().max(1.0),
                "{report:?}"
            );
            if let Some(c) = closed {
                assert!(
                    (report.lever_m - c).abs() < 1e-14 * c,
                    "{} vs {c}",
                    report.lever_m
                );
                // Design partials are the file's coefficients.
                assert!((report.cl_delta_per_rad.unwrap() - 0.12).abs() < 1e-14);
                assert!((report.cm_delta_per_rad.unwrap() + 0.12).abs() < 1e-14);
            }
        }
    }
    // default-vehicle.md: l_e ≈ 0.7 m at Mach 4 and 0.43 m at Mach 8, independent of mass.
    let v = DesignVehicle::new(&p, 5000.0).unwrap();
    assert!((v.lever_closed_form(1200.0_f64) - 0.707).abs() < 0.005);
    assert!((v.lever_closed_form(2400.0_f64) - 0.433).abs() < 0.005);
    let light = DesignVehicle::new(&p, 3000.0).unwrap();
    assert!((light.lever_closed_form(1800.0_f64) - v.lever_closed_form(1800.0_f64)).abs() < 1e-15);
}

#[test]
fn manifold_follows_the_closed_form_curve() {
    // For the exponential atmosphere the relation inverts in closed form:
    // h₀ = (a − ln(g / (ᾱ₀ φ(V₀)))) / b.
    let p = params();
    let v = DesignVehicle::new(&p, 5000.0).unwrap();
    let e = p.environment;
    for alpha_deg in [2.0, 4.0, 6.0] {
        let c = trim_manifold(&v, alpha_deg, 4.0, 8.0, 41).unwrap();
        let abar = c.alpha_bar_deg.to_radians();
        for pt in &c.points {
            let h = (e.density_log_offset - (e.gravity_mps2 / (abar * v.phi(pt.speed_mps))).ln())
                / e.density_decay_per_m;
            assert!((pt.altitude_m - h).abs() < 1e-6, "{} vs {h}", pt.altitude_m);
            if let Some(a) = pt.full_trim_alpha_deg {
                assert!((a - alpha_deg).abs() < 1e-9, "full trim {a} vs {alpha_deg}");
            }
        }
        // Altitude increases with speed along a manifold.
        assert!(c
            .points
            .windows(2)
            .all(|w| w[1].altitude_m > w[0].altitude_m));
    }
}

#[test]
fn newton_from_a_generic_start_reaches_the_closed_form_equilibrium() {
    // The design model's default start is its closed-form trim (so Newton stops at once);
    // from a generic start (α 0.05 rad, η 0.5, δ 0) the exact-Jacobian Newton iteration with
    // line search must reach the same equilibrium, with the residual below 1e-10.
    let p = params();
    for (h, mach, m) in POINTS {
        let v = DesignVehicle::new(&p, m).unwrap();
        let s = TrimSettings::default();
        let closed = solve_equilibrium(&v, h, mach * 300.0, None, &s).unwrap();
        let newton = solve_equilibrium(&v, h, mach * 300.0, Some([0.05, 0.5, 0.0]), &s).unwrap();
        assert!(newton.iterations >= 2, "{newton:?}");
        assert!(newton.residual_norm < 1e-10);
        assert!((newton.alpha_rad - closed.alpha_rad).abs() < 1e-12);
        assert!((newton.delta_rad - closed.delta_rad).abs() < 1e-12);
        assert!((newton.eta - closed.eta).abs() < 1e-12);
    }
}
