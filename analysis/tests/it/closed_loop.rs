//! The control law in closed loop: Lie derivatives, Lyapunov derivatives and integrator
//! accuracy, each against an independent computation.

use nalgebra::SVector;
use num_dual::Dual64;
use waverider_analysis::flight::{
    build_control_law, simulate, FlightSettings, Integrator, SimulationResult, SimulationSettings,
    Trajectory,
};
use waverider_analysis::integrate::{rk4_step, AdaptiveSettings, Dopri5};
use waverider_analysis::scenario::{Scenario, BUILTIN_CASES};
use waverider_design::{ControlLaw, Gains, LeverMode};
use waverider_model::{
    DesignVehicle, InputVector, MassStatePlant, MassStateVector, StateVector, TruthVehicle,
    VehicleParams,
};

fn params() -> VehicleParams {
    VehicleParams::default_vehicle()
}

fn fly(
    scenario: &str,
    case: &str,
    design_plant: bool,
    settings: &SimulationSettings,
) -> (ControlLaw, SimulationResult) {
    let p = params();
    let sc = Scenario::load(scenario, &p).unwrap();
    let scaling = sc.case(case).unwrap();
    let law = build_control_law(&p, &sc, &scaling, Gains::default(), LeverMode::Reference).unwrap();
    let res = if design_plant {
        let plant = DesignVehicle::new(&p, p.mass.initial_kg).unwrap();
        simulate(&plant, law.clone(), &sc, case, settings, |_| {}).unwrap()
    } else {
        let plant = TruthVehicle::new(&p, p.mass.initial_kg).unwrap();
        simulate(&plant, law.clone(), &sc, case, settings, |_| {}).unwrap()
    };
    (law, res)
}

fn sample(tr: &Trajectory, k: usize) -> (MassStateVector<f64>, InputVector<f64>) {
    let s = &tr.samples[k];
    (
        SVector::from([
            s.altitude_m,
            s.speed_mps,
            s.gamma_deg.to_radians(),
            s.theta_deg.to_radians(),
            s.q_deg_s.to_radians(),
            s.mass_kg,
        ]),
        SVector::from([s.eta, s.delta_deg.to_radians()]),
    )
}

fn five(x: &MassStateVector<f64>) -> StateVector<f64> {
    SVector::from([x[0], x[1], x[2], x[3], x[4]])
}

/// Flow of `f` for time `t` (may be negative) by 20 RK4 substeps (error ~ (t/20)⁵).
fn flow<const N: usize>(
    f: &mut impl FnMut(&SVector<f64, N>) -> SVector<f64, N>,
    x: &SVector<f64, N>,
    t: f64,
) -> SVector<f64, N> {
    let mut y = *x;
    let n = 20;
    for i in 0..n {
        y = rk4_step(
            &mut |_, z: &SVector<f64, N>| f(z),
            i as f64 * t / n as f64,
            &y,
            t / n as f64,
        );
    }
    y
}

#[test]
fn lie_derivatives_from_ad_equal_finite_differences_along_the_controller_model() {
    // θ̇_c and q̇_c are Lie derivatives along the feedback form with the inputs held: the
    // independent check integrates that same vector field forward and backward by h and
    // differences θ_c and q_c along the flow (central difference, error O(h²)).
    let (law, res) = fly(
        "unhealthy-launch",
        "nominal",
        false,
        &SimulationSettings::default(),
    );
    let tr = &res.trajectory;
    let mut checked = 0;
    for t_check in [0.3, 0.8, 2.0, 5.0, 12.0, 30.0, 55.0] {
        let k = (t_check / 0.01) as usize;
        if tr.samples[k].saturation_bits != 0 {
            continue; // a saturation switching inside the stencil would break the difference
        }
        let (xm, u) = sample(tr, k);
        let x = law.to_feedback_coordinates(&five(&xm));
        let xd: StateVector<Dual64> =
            SVector::from_fn(|i, _| Dual64::new(x[i], law.model().feedback_form(&x, &u)[i]));
        let vc = law.virtual_controls(&xd, &u.map(Dual64::from_re));
        let (theta_c_dot, q_c_dot) = (vc.theta_c.eps, vc.q_c.eps);
        // The inner Lie derivative evaluated on its own equals the outer one's first part.
        assert!((vc.theta_c_dot.re - theta_c_dot).abs() <= 1e-12 * theta_c_dot.abs().max(1e-6));
        let mut field = |z: &StateVector<f64>| law.model().feedback_form(z, &u);
        // Central differences at h and h/2 combined by Richardson extrapolation:
        // truncation O(h⁴) even through the fast short-period transient.
        let h = 2e-4;
        let mut central = |h: f64| {
            let vp = law.virtual_controls(&flow(&mut field, &x, h), &u);
            let vm = law.virtual_controls(&flow(&mut field, &x, -h), &u);
            (
                (vp.theta_c - vm.theta_c) / (2.0 * h),
                (vp.q_c - vm.q_c) / (2.0 * h),
            )
        };
        let (t1, q1) = central(h);
        let (t2, q2) = central(h / 2.0);
        let fd_theta = (4.0 * t2 - t1) / 3.0;
        let fd_q = (4.0 * q2 - q1) / 3.0;
        // Rounding ≈ 10 ε |value| / h absolute.
        let round = |v: f64| 10.0 * f64::EPSILON * v.abs().max(1e-3) / h;
        let vc0 = law.virtual_controls(&x, &u);
        assert!(
            (fd_theta - theta_c_dot).abs() <= 1e-7 * theta_c_dot.abs() + round(vc0.theta_c),
            "t = {t_check}: θ̇_c AD {theta_c_dot} vs FD {fd_theta}"
        );
        assert!(
            (fd_q - q_c_dot).abs() <= 1e-6 * q_c_dot.abs() + round(vc0.q_c),
            "t = {t_check}: q̇_c AD {q_c_dot} vs FD {fd_q}"
        );
        checked += 1;
    }
    assert!(checked >= 5, "only {checked} unsaturated points");
}

#[test]
fn lyapunov_rates_from_one_dual_evaluation_equal_central_differences_along_the_flight() {
    // Ẇ from W(x + ε ẋ) with ẋ the simulated (truth) plant's vector field, against the
    // central difference of W along that plant's flow with the same held inputs.
    let p = params();
    let plant = TruthVehicle::new(&p, p.mass.initial_kg).unwrap();
    for scenario in ["unhealthy-launch", "altitude-step"] {
        let (law, res) = fly(
            scenario,
            "paper-low-torque",
            false,
            &SimulationSettings::default(),
        );
        let tr = &res.trajectory;
        for t_check in [0.5, 3.0, 20.0, 45.0] {
            let k = (t_check / 0.01) as usize;
            let (xm, u) = sample(tr, k);
            let (d, _) = plant.mass_state_derivatives(&xm, &u);
            let rates = law.lyapunov_along(&five(&xm), &five(&d), &u);
            let mut field = |z: &MassStateVector<f64>| plant.mass_state_derivatives(z, &u).0;
            let h = 1e-3;
            let xp = flow(&mut field, &xm, h);
            let xn = flow(&mut field, &xm, -h);
            let w = |z: &MassStateVector<f64>| {
                let x = law.to_feedback_coordinates(&five(z));
                [law.w_h(&x), law.w0(&x), law.w1(&x), law.w2(&x, &u)]
            };
            let (wp, wn) = (w(&xp), w(&xn));
            let ad = [rates.w_h_dot, rates.w0_dot, rates.w1_dot, rates.w2_dot];
            let vals = [rates.w_h, rates.w0, rates.w1, rates.w2];
            let now = w(&xm);
            for i in 0..4 {
                assert!((vals[i] - now[i]).abs() <= 1e-12 * now[i].abs().max(1.0));
                let fd = (wp[i] - wn[i]) / (2.0 * h);
                // Scale: the size of W's variation over the stencil.
                let scale = ad[i].abs().max(1e-6 * now[i].abs());
                assert!(
                    (fd - ad[i]).abs() <= 1e-5 * scale + 1e-9,
                    "{scenario} t = {t_check}: W{i} rate AD {} vs FD {fd}",
                    ad[i]
                );
            }
        }
    }
}

#[test]
fn phugoid_function_decreases_exactly_as_equation_19() {
    // Homogeneous atmosphere ρ = ρ₀, θ fixed at θ₀, e = 0:
    //   ḣ = V sin γ, V̇ = −g sin γ, γ̇ = (ρ₀ (θ₀ − γ − α_L0) φ(V) − g cos γ)/V.
    // Equation (19): Ẇ = −g ρ₀ φ(V) γ sin γ. Check (a) the dual-number Ẇ equals the formula
    // pointwise, (b) W(t) − W(0) equals ∫Ẇ dt integrated alongside by DOPRI5 at tight tolerance.
    let p = params();
    let sc = Scenario::load("paper-cruise", &p).unwrap();
    let law = build_control_law(
        &p,
        &sc,
        &sc.case("nominal").unwrap(),
        Gains::default(),
        LeverMode::Reference,
    )
    .unwrap();
    let r = *law.reference();
    let g = p.environment.gravity_mps2;
    let alpha_l0 = law.model().effective_lift().alpha_l0_rad;
    let field = |z: &SVector<f64, 4>| -> SVector<f64, 4> {
        let (v, gamma) = (z[1], z[2]);
        let phi = law.model().phi(v);
        let lift = r.rho0 * (r.theta0_rad - gamma - alpha_l0) * phi;
        SVector::from([
            v * gamma.sin(),
            -g * gamma.sin(),
            (lift - g * gamma.cos()) / v,
            -g * r.rho0 * phi * gamma * gamma.sin(),
        ])
    };
    let state5 = |z: &SVector<f64, 4>| -> StateVector<f64> {
        SVector::from([z[0], z[1], z[2], r.theta0_rad, 0.0])
    };
    // Start off the reference: 60 m/s fast and climbing at 1.5°.
    let mut z: SVector<f64, 4> =
        SVector::from([r.altitude_m, r.speed_mps + 60.0, 1.5f64.to_radians(), 0.0]);
    let w_start = law.w_phugoid(&state5(&z));
    let mut dopri = Dopri5::<4>::new(AdaptiveSettings {
        rtol: 1e-12,
        atol: 1e-12,
        ..AdaptiveSettings::default()
    })
    .unwrap();
    let mut rhs = |_t: f64, z: &SVector<f64, 4>| field(z);
    let mut max_rel = 0.0f64;
    for step in 0..200 {
        let t0 = step as f64 * 2.0;
        z = dopri.integrate(&mut rhs, t0, t0 + 2.0, &z).unwrap().0;
        // (a) pointwise: W at x + ε ẋ.
        let f = field(&z);
        let x: StateVector<Dual64> = SVector::from_fn(|i, _| {
            let s = state5(&z);
            let d = [f[0], f[1], f[2], 0.0, 0.0];
            Dual64::new(s[i], d[i])
        });
        let w_dot = law.w_phugoid(&x).eps;
        assert!(
            (w_dot - f[3]).abs() <= 1e-9 * f[3].abs().max(1e-9),
            "Ẇ {w_dot} vs (19) {}",
            f[3]
        );
        // (b) integral balance.
        let w_now = law.w_phugoid(&state5(&z));
        let balance = (w_now - w_start) - z[3];
        max_rel = max_rel.max(balance.abs() / w_start.abs());
    }
    assert!(max_rel < 1e-9, "W(t) − W(0) − ∫Ẇ relative {max_rel}");
    // W really decreased (the phugoid is damped by the −γ in the AoA).
    assert!(law.w_phugoid(&state5(&z)) < w_start);
}

#[test]
fn rk4_at_10_ms_agrees_with_the_adaptive_integrator() {
    // Same controller sampling (every 10 ms, zero-order hold); only the integration of each
    // hold interval differs. Over the 60 s unhealthy launch (the most dynamic flight: q up to
    // 21 deg/s in the pull-up, across table kinks) the measured worst differences are
    // |Δh| 0.34 mm, |ΔV| 1.3e-5 m/s, |Δθ| 6.9e-7 rad, |Δq| 3.0e-6 rad/s; the bounds below
    // are those with a factor of about 3 of margin.
    let rk = SimulationSettings::default();
    let dp = SimulationSettings {
        flight: FlightSettings {
            integrator: Integrator::Dopri5 {
                rtol: 1e-11,
                atol: 1e-11,
            },
            ..FlightSettings::default()
        },
        ..SimulationSettings::default()
    };
    let (_, a) = fly("unhealthy-launch", "nominal", false, &rk);
    let (_, b) = fly("unhealthy-launch", "nominal", false, &dp);
    let (ta, tb) = (&a.trajectory, &b.trajectory);
    assert_eq!(ta.len(), tb.len());
    let mut worst = [0.0f64; 4];
    for k in 0..ta.len() {
        worst[0] = worst[0].max((ta.samples[k].altitude_m - tb.samples[k].altitude_m).abs());
        worst[1] = worst[1].max((ta.samples[k].speed_mps - tb.samples[k].speed_mps).abs());
        worst[2] = worst[2].max(
            (ta.samples[k].theta_deg - tb.samples[k].theta_deg)
                .abs()
                .to_radians(),
        );
        worst[3] = worst[3].max(
            (ta.samples[k].q_deg_s - tb.samples[k].q_deg_s)
                .abs()
                .to_radians(),
        );
    }
    println!(
        "RK4 vs DOPRI5: |Δh| {:.3e} m, |ΔV| {:.3e} m/s, |Δθ| {:.3e} rad, |Δq| {:.3e} rad/s",
        worst[0], worst[1], worst[2], worst[3]
    );
    assert!(worst[0] < 1e-3, "{worst:?}");
    assert!(worst[1] < 4e-5, "{worst:?}");
    assert!(worst[2] < 2e-6, "{worst:?}");
    assert!(worst[3] < 1e-5, "{worst:?}");
}

#[test]
fn every_scenario_and_case_flies_to_the_end_inside_the_aoa_bound() {
    let p = params();
    for scenario in ["paper-cruise", "altitude-step", "unhealthy-launch"] {
        for case in BUILTIN_CASES {
            let settings = SimulationSettings {
                record: false,
                ..SimulationSettings::default()
            };
            let (_, res) = fly(scenario, case, false, &settings);
            let s = &res.summary;
            assert!(s.completed, "{scenario}/{case}: {:?}", s.events);
            assert!(
                s.max_alpha_deg_after_1s <= p.limits.alpha_max_deg,
                "{scenario}/{case}: alpha {}",
                s.max_alpha_deg_after_1s
            );
            assert!(s.min_alpha_deg_after_1s >= p.limits.alpha_min_deg);
            assert!(
                s.r#final.q_deg_s.abs() < 0.5,
                "{scenario}/{case}: q {}",
                s.r#final.q_deg_s
            );
            // Bounded errors (the paper's claim under model error). The bounds are 1.25 × the
            // worst end-of-segment errors of these nine flights as computed by the independent
            // implementation they were checked against (to 1 m and 1e-4 Mach): 1125 m
            // (altitude-step, high torque) and 0.18 Mach (paper-cruise, high torque, first
            // segment). A segment flown at full throttle (the engine cannot hold 30 km,
            // Mach 8: η = 1.66 would be needed) is thrust-limited and stays below its Mach
            // reference instead.
            for seg in &s.segments {
                assert!(
                    seg.final_altitude_error_m.abs() < 1.25 * 1125.0,
                    "{scenario}/{case}: {seg:?}"
                );
                if seg.full_throttle_fraction > 0.9 {
                    assert!(seg.final_mach_error < 0.0, "{scenario}/{case}: {seg:?}");
                } else {
                    assert!(
                        seg.final_mach_error.abs() < 1.25 * 0.18,
                        "{scenario}/{case}: {seg:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn against_the_truth_model_even_the_nominal_case_keeps_an_asymptotic_error() {
    // The controller knows only the design model: the trimmed truth start is not its
    // equilibrium, so the first segment ends measurably off the reference.
    let (_, res) = fly(
        "paper-cruise",
        "nominal",
        false,
        &SimulationSettings {
            record: false,
            ..Default::default()
        },
    );
    // The independently checked flight ends its first segment 201.7 m off: an offset, not
    // convergence within the 50 m of the default criteria.
    let first = &res.summary.segments[0];
    let tol = waverider_analysis::flight::TrackingCriteria::default().altitude_tolerance_m;
    assert!(first.final_altitude_error_m.abs() > tol, "{first:?}");
    assert!(!first.converged, "{first:?}");
    // The last segment accelerates from Mach 7 to 8 while climbing to 30 km with a small
    // thrust margin: level trim there needs η = 1.66 at 5000 kg (the `trim` command's
    // refusal in the README) and still 0.93 at the run's final 2611 kg (the truth trim,
    // computed here as the independent check), so the segment is flown at full throttle.
    let p = params();
    let light = TruthVehicle::new(&p, 2611.0).unwrap();
    let t = waverider_model::trim(&light, 30_000.0, 2400.0, &Default::default()).unwrap();
    assert!(t.eta > 0.9, "{t:?}");
    let last = res.summary.segments.last().unwrap();
    assert!(last.full_throttle_fraction > 0.9, "{last:?}");
}

#[test]
fn on_its_own_model_the_nominal_controller_converges_to_every_reference() {
    let (_, res) = fly(
        "paper-cruise",
        "nominal",
        true,
        &SimulationSettings {
            record: false,
            ..Default::default()
        },
    );
    assert!(res.summary.completed);
    for seg in &res.summary.segments {
        assert!(seg.converged, "{seg:?}");
        assert!(seg.final_altitude_error_m.abs() < 50.0 && seg.final_mach_error.abs() < 0.01);
    }
}

#[test]
fn w2_does_not_increase_along_the_nominal_unhealthy_launch_except_under_saturation() {
    // The controller flies its own model (nominal case, design plant). At every control step
    // Ẇ₂ along the plant's vector field (one dual evaluation) must be ≤ 0 where no saturation
    // is active; the saturated intervals are reported. Against the truth plant the model error
    // makes Ẇ₂ positive at times (measured: about a third of the steps after the pull-up),
    // which is why this certificate is stated on the controller's model.
    let p = params();
    let plant = DesignVehicle::new(&p, p.mass.initial_kg).unwrap();
    let (mut law, res) = fly(
        "unhealthy-launch",
        "nominal",
        true,
        &SimulationSettings::default(),
    );
    let tr = &res.trajectory;
    let mut saturated: Vec<(f64, f64, u8)> = Vec::new();
    let mut max_unsat_rate = f64::NEG_INFINITY;
    for k in 0..tr.len() - 1 {
        if k > 0 && k % 1000 == 0 {
            law.set_mass(tr.samples[k].mass_kg); // the simulator's 10 s fuel-gauge refresh
        }
        let (xm, u) = sample(tr, k);
        let (d, _) = plant.mass_state_derivatives(&xm, &u);
        let rates = law.lyapunov_along(&five(&xm), &five(&d), &u);
        let bits = tr.samples[k].saturation_bits;
        if bits != 0 {
            match saturated.last_mut() {
                Some(last) if (tr.samples[k].t_s - last.1 - 0.01).abs() < 1e-9 => {
                    last.1 = tr.samples[k].t_s;
                    last.2 |= bits;
                }
                _ => saturated.push((tr.samples[k].t_s, tr.samples[k].t_s, bits)),
            }
        } else {
            max_unsat_rate = max_unsat_rate.max(rates.w2_dot / rates.w2);
            assert!(
                rates.w2_dot <= 0.0,
                "t = {}: Ẇ₂ = {} > 0 unsaturated",
                tr.samples[k].t_s,
                rates.w2_dot
            );
        }
    }
    println!("saturated intervals (start s, end s, bits 1 η 2 AoA 4 k_θ 8 δ): {saturated:?}");
    println!("largest unsaturated Ẇ₂/W₂: {max_unsat_rate:.3e} 1/s");
    // The saturations are confined to the pull-up (measured: 0 to 4.26 s).
    assert!(saturated.iter().all(|s| s.1 < 5.0), "{saturated:?}");
    assert!(tr.samples.last().unwrap().w2 < 1e-2 * tr.samples[0].w2);
}

#[test]
fn table_interpolation_changes_the_flight_only_slightly() {
    // The same flight on the interpolated tables and on their generating formulas: the
    // difference is the interpolation error (1° × 2.5° × 0.5 Mach cells), measured here as a
    // few metres of altitude after the 400 s altitude step (measured: Δh ≈ −1.0 m, ΔM ≈ −7e-4).
    let p = params();
    let sc = Scenario::load("altitude-step", &p).unwrap();
    let case = sc.case("nominal").unwrap();
    let law = build_control_law(&p, &sc, &case, Gains::default(), LeverMode::Reference).unwrap();
    let settings = SimulationSettings {
        record: false,
        ..SimulationSettings::default()
    };
    let tables = TruthVehicle::new(&p, 5000.0).unwrap();
    let formulas = tables
        .clone()
        .with_aero_source(waverider_model::TruthAeroSource::Formulas);
    let a = simulate(&tables, law.clone(), &sc, "nominal", &settings, |_| {}).unwrap();
    let b = simulate(&formulas, law, &sc, "nominal", &settings, |_| {}).unwrap();
    let (fa, fb) = (a.summary.r#final, b.summary.r#final);
    println!(
        "tables vs formulas after 400 s: Δh {:.3} m, ΔM {:.2e}",
        fa.altitude_m - fb.altitude_m,
        fa.mach - fb.mach
    );
    assert!(
        fa.altitude_m != fb.altitude_m,
        "the two sources must differ"
    );
    // The independent implementation these flights were checked against gives −1.02 m and
    // −7.3e-4 Mach for the same pair (to 1 m and 1e-4 Mach); the bounds allow 10 × that.
    assert!((fa.altitude_m - fb.altitude_m).abs() < 10.0);
    assert!((fa.mach - fb.mach).abs() < 7.3e-3);
}
