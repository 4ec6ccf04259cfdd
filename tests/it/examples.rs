//! The user-defined vehicle of `examples/custom_vehicle.rs`, compiled into this test and
//! run through the same public API (trim, linearisation, modes, zeros).

#[allow(dead_code)]
#[path = "../../examples/custom_vehicle.rs"]
mod custom_vehicle;

use waverider_analysis::ModeKind;

#[test]
fn custom_vehicle_trims_and_linearises() {
    let (t, lin) = custom_vehicle::run().expect("the example trims and linearises");
    // Newton converged; a transport cruises at a few degrees AoA and part throttle.
    assert!(t.residual_norm < 1e-9, "{}", t.residual_norm);
    let alpha = t.alpha_rad.to_degrees();
    assert!(alpha > 0.0 && alpha < 6.0, "alpha {alpha}");
    assert!(t.eta > 0.2 && t.eta < 1.0, "eta {}", t.eta);
    // A classical aircraft: a short period of a few rad/s, damped, and a phugoid of about
    // a minute (Lanchester: T ≈ π √2 V / g ≈ 75 s at 230 m/s).
    let sp = lin
        .modes
        .iter()
        .find(|m| m.name == ModeKind::ShortPeriod)
        .expect("short period");
    assert!(sp.natural_frequency_rad_s > 0.8 && sp.natural_frequency_rad_s < 6.0);
    assert!(sp.damping_ratio > 0.1 && sp.damping_ratio < 1.0);
    let ph = lin
        .modes
        .iter()
        .find(|m| m.name == ModeKind::Phugoid)
        .expect("phugoid");
    let period = ph.period_s.unwrap();
    assert!(period > 40.0 && period < 150.0, "phugoid {period} s");
    // The elevator's lift gives δ → h a right-half-plane zero on this aircraft too.
    assert!(!lin.zeros_of("h").unwrap().minimum_phase);
}

/// The statically unstable Winged-Cone of `examples/unstable_vehicle.rs`, compiled into
/// this test: trim, report, modes and zeros through the public traits only (issue 6,
/// item 7).
#[allow(dead_code)]
#[path = "../../examples/unstable_vehicle.rs"]
mod unstable_vehicle;

mod winged_cone {
    //! Independent reference computations for the Winged-Cone, in the source's own US
    //! customary units (Wang & Stengel 2000; Xu, Mirmirani & Ioannou 2004), so that the
    //! example's SI conversion is checked too.

    /// lbf per (slug ft / s²) is 1; N per lbf (exact: 0.45359237 kg · 9.80665 m/s²).
    pub const LBF_N: f64 = 4.448_221_615_260_5;
    /// Pa per lbf/ft².
    pub const PSF_PA: f64 = LBF_N / (0.3048 * 0.3048);

    pub const MASS_SLUG: f64 = 9375.0;
    pub const S_FT2: f64 = 3603.0;
    pub const CBAR_FT: f64 = 80.0;
    pub const IYY_SLUG_FT2: f64 = 7.0e6;
    pub const H_FT: f64 = 110_000.0;
    pub const V_FT_S: f64 = 15_060.0;

    pub fn density_slug_ft3(h_ft: f64) -> f64 {
        0.00238 * (-h_ft / 24_000.0).exp()
    }
    pub fn qbar_psf() -> f64 {
        0.5 * density_slug_ft3(H_FT) * V_FT_S * V_FT_S
    }
    pub fn cl(a: f64) -> f64 {
        0.6203 * a
    }
    pub fn cd(a: f64) -> f64 {
        0.6450 * a * a + 0.0043378 * a + 0.003772
    }
    pub fn cm_alpha(a: f64) -> f64 {
        -0.035 * a * a + 0.036617 * a + 5.3261e-6
    }
    /// Spherical-Earth gravity minus centripetal acceleration at the design point, ft/s².
    pub fn net_gravity_ft_s2() -> f64 {
        let r = 20_903_500.0 + H_FT;
        1.39e16 / (r * r) - V_FT_S * V_FT_S / r
    }

    /// Level flight of the source's equations at the design point (γ = q = 0):
    /// `T cos α = D`, `L + T sin α = m (μ/r² − V²/r)`, `C_M = 0`, i.e.
    /// `q̄ S (C_L + C_D tan α) = m g_net`, solved for α by bisection, then
    /// `β = C_D / (0.02576 cos α)` (β < 1) and `δ = α − C_M(α) / 0.0292`.
    /// Returns `(α rad, β, δ rad)`.
    pub fn level_flight_trim() -> (f64, f64, f64) {
        let qs = qbar_psf() * S_FT2;
        let weight = MASS_SLUG * net_gravity_ft_s2();
        let excess = |a: f64| qs * (cl(a) + cd(a) * a.tan()) - weight;
        let (mut lo, mut hi) = (0.0, 0.2);
        assert!(excess(lo) < 0.0 && excess(hi) > 0.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if excess(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let a = 0.5 * (lo + hi);
        let beta = cd(a) / (0.02576 * a.cos());
        assert!(beta < 1.0);
        (a, beta, a - cm_alpha(a) / 0.0292)
    }
}

fn winged_cone() -> unstable_vehicle::Analysis {
    unstable_vehicle::run().expect("the Winged-Cone trims and linearises")
}

#[test]
fn winged_cone_trims_where_the_source_equations_do() {
    let t = winged_cone().trim;
    // Newton on the dual-number Jacobian drives the residual to rounding (tolerance 1e-11).
    assert!(t.residual_norm < 1e-11, "{}", t.residual_norm);
    // Against the independent bisection in US units: the constant gravity of the example
    // is chosen so that its level-flight trim is the source's spherical-Earth one. What may
    // separate them is the trim residual r: a γ̇ error r moves α by r·mV/(q̄S C_Lα) ≈ 23 s·r,
    // which moves β by dβ/dα ≈ 1.7 times as much and δ by 0.25 times; V̇ and q̇ errors add
    // 0.12 s²/m·r to β and 0.3 s²·r to δ. So 50 r, plus 1e-14 for the rounding of the unit
    // conversion (~1e-16 relative). Losing the body-axis thrust's T sin α would move α by
    // 2e-4 rad.
    let (alpha, beta, delta) = winged_cone::level_flight_trim();
    let tol = 50.0 * t.residual_norm + 1e-14;
    for (name, got, want) in [
        ("alpha", t.alpha_rad, alpha),
        ("beta", t.eta, beta),
        ("delta", t.delta_rad, delta),
    ] {
        assert!(
            (got - want).abs() < tol,
            "{name}: {got} vs {want} (tolerance {tol:e})"
        );
    }
}

#[test]
fn winged_cone_report_comes_from_the_traits_alone() {
    let r = winged_cone().report;
    // The source's design point is Mach 15 at 15 060 ft/s; the 1976 standard atmosphere
    // (a ≈ 305.95 m/s at 33.5 km) gives 15.003.
    let mach = r.mach.expect("the vehicle provides air data");
    assert!((mach - 15.0).abs() < 0.01, "Mach {mach}");
    // q̄ = ½ ρ V² in lbf/ft², converted (rounding only).
    let qbar = winged_cone::qbar_psf() * winged_cone::PSF_PA;
    let q = r.dynamic_pressure_pa.unwrap();
    assert!((q - qbar).abs() < 1e-14 * qbar, "{q} vs {qbar}");
    // Forces at the trim's α in lbf, converted: the same polynomials, in the other unit
    // system, so they agree to rounding (a few ulps; 1e-13).
    let alpha_trim = r.point.alpha_rad;
    let qs_n = winged_cone::qbar_psf() * winged_cone::S_FT2 * winged_cone::LBF_N;
    let lift = qs_n * winged_cone::cl(alpha_trim);
    let drag = qs_n * winged_cone::cd(alpha_trim);
    assert!(
        (r.lift_n - lift).abs() < 1e-13 * lift,
        "{} vs {lift}",
        r.lift_n
    );
    assert!(
        (r.drag_n - drag).abs() < 1e-13 * drag,
        "{} vs {drag}",
        r.drag_n
    );
    assert!((r.lift_to_drag - lift / drag).abs() < 1e-13 * lift / drag);
    // All the thrust is along the body axis, and it balances the drag, T cos α = D, to
    // the trim residual times the mass and rounding.
    assert_eq!(r.thrust_n, 0.0);
    let tb = r.thrust_body_n.expect("body-axis thrust");
    let imbalance = (tb * alpha_trim.cos() - drag).abs();
    assert!(imbalance <= r.point.mass_kg * r.point.residual_norm + 1e-13 * drag);
}

/// Central differences of the vector field (test only): steps h 1 m, V 1e-2 m/s, angles
/// and rate 1e-7; truncation O(step²) and rounding ε|f|/step move the eigenvalues by
/// ~1e-9 relative, below the 1e-7 asked of them.
fn fd_state_jacobian<P: waverider_model::Plant>(
    plant: &P,
    t: &waverider_model::TrimPoint,
) -> nalgebra::DMatrix<f64> {
    let (x0, u0) = (t.state(), t.input());
    let steps = [1.0, 1e-2, 1e-7, 1e-7, 1e-7];
    nalgebra::DMatrix::from_fn(5, 5, |i, j| {
        let eval = |d: f64| {
            let mut x = x0;
            x[j] += d;
            plant.derivatives(&x, &u0)[i]
        };
        (eval(steps[j]) - eval(-steps[j])) / (2.0 * steps[j])
    })
}

#[test]
fn winged_cone_eigenvalues_match_a_finite_difference_jacobian() {
    use waverider_analysis::modes::{eigenvalues, NEUTRAL_REL_TOL};
    let a = winged_cone();
    let t = a.trim;
    let fd = eigenvalues(&fd_state_jacobian(
        &unstable_vehicle::WingedCone::default(),
        &t,
    ))
    .unwrap();
    let dual = &a.linearization.eigenvalues;
    assert_eq!(dual.len(), 5);
    let radius = dual.iter().fold(0.0_f64, |r, z| r.max(z.abs()));
    let floor = NEUTRAL_REL_TOL * radius;
    // Both spectra sorted by |λ| (the module's order): the four physical roots agree to
    // 1e-7 relative; the fifth is zero to rounding in both (1e-19 and 1e-14 1/s).
    for (x, y) in dual.iter().zip(&fd) {
        if x.abs() <= floor {
            assert!(
                y.abs() <= floor,
                "neutral root {x:?} vs finite difference {y:?}"
            );
        } else {
            let err = (x.re - y.re).hypot(x.im - y.im);
            assert!(
                err <= 1e-7 * x.abs(),
                "{x:?} (dual) vs {y:?} (finite difference)"
            );
        }
    }
}

#[test]
fn winged_cone_short_period_is_a_real_pair_with_a_pitch_divergence() {
    use waverider_analysis::ModeKind;
    let a = winged_cone();
    let sp: Vec<_> = a
        .linearization
        .modes
        .iter()
        .filter(|m| m.name == ModeKind::ShortPeriod)
        .collect();
    assert_eq!(sp.len(), 2, "{:?}", a.linearization.modes);
    assert!(sp
        .iter()
        .all(|m| m.real_pair && m.eigenvalue.im == 0.0 && !m.neutral));
    let up = sp
        .iter()
        .find(|m| m.eigenvalue.re > 0.0)
        .expect("a positive root");
    let down = sp
        .iter()
        .find(|m| m.eigenvalue.re < 0.0)
        .expect("a negative root");
    assert_eq!(
        up.label(),
        "short period (real pair, unstable: pitch divergence)"
    );
    assert!(!up.stable && up.damping_ratio == -1.0);
    assert!((up.time_constant_s.unwrap() * up.eigenvalue.re - 1.0).abs() < 1e-12);
    assert_eq!(down.label(), "short period (real pair)");
    assert!(down.stable);

    // Independent check: the two-state (α, q) short-period approximation from the source's
    // coefficients in US units, α̇ = q − Z_α α, q̇ = M_α α + M_q q, with
    // Z_α = ∂γ̇/∂α = q̄S (C_Lα + C_D)/(mV) (the body thrust's T cos α = D at the trim),
    // M_α = q̄Sc̄/I_yy (∂C_M(α)/∂α − 0.0292), M_q = q̄Sc̄/I_yy · c̄/(2V) · C_Mq(α), whose
    // roots are λ = ½(M_q − Z_α) ± √(¼(M_q + Z_α)² + M_α): real because M_α > 0 (static
    // instability). It leaves out the coupling through speed and altitude, whose loop gain
    // A[γ, V]·A[V, θ] ≈ 6e-7 · 14 ≈ 9e-6 1/s² is ~1e-5 of λ² ≈ 0.6 1/s²: a relative shift
    // of the roots of order 1e-5 to 1e-4; 5e-4 is asked.
    use winged_cone::*;
    let (al, _, _) = level_flight_trim();
    let qs = qbar_psf() * S_FT2;
    let z_alpha = qs * (0.6203 + cd(al)) / (MASS_SLUG * V_FT_S);
    let k = qs * CBAR_FT / IYY_SLUG_FT2;
    let m_alpha = k * (-0.07 * al + 0.036617 - 0.0292);
    assert!(m_alpha > 0.0, "statically unstable: M_alpha = {m_alpha}");
    let m_q = k * CBAR_FT / (2.0 * V_FT_S) * (-6.796 * al * al + 0.3015 * al - 0.2289);
    let centre = 0.5 * (m_q - z_alpha);
    let half = (0.25 * (m_q + z_alpha).powi(2) + m_alpha).sqrt();
    for (got, want) in [
        (up.eigenvalue.re, centre + half),
        (down.eigenvalue.re, centre - half),
    ] {
        assert!(
            (got - want).abs() < 5e-4 * want.abs(),
            "{got} vs two-state {want}"
        );
    }
}

#[test]
fn winged_cone_altitude_root_is_neutral() {
    use waverider_analysis::modes::NEUTRAL_REL_TOL;
    use waverider_analysis::ModeKind;
    use waverider_model::plant::{GAMMA, H, V};
    let a = winged_cone();
    let lin = &a.linearization;
    let radius = lin.eigenvalues.iter().fold(0.0_f64, |r, z| r.max(z.abs()));
    let h = lin
        .modes
        .iter()
        .find(|m| m.name == ModeKind::Height)
        .expect("the altitude root is named");
    assert!(h.neutral && !h.stable, "{h:?}");
    assert!(h.natural_frequency_rad_s <= NEUTRAL_REL_TOL * radius);
    assert!(h.time_constant_s.is_none() && h.period_s.is_none() && h.damping_ratio == 0.0);
    assert_eq!(h.label(), "height mode (neutral)");
    // Why it is zero (closed form): every force is ∝ ρ(h) V² and gravity is constant, so at
    // q = 0 ∂f/∂h = −f_F/H and ∂f/∂V = 2 f_F/V for the force part f_F of f; the force
    // balance of the trim leaves only γ̇'s lift term, and the h and V columns of A are
    // proportional, A[:, h] = −V/(2H) A[:, V]: A is singular.
    let am = lin.a_matrix();
    let (v, scale_h) = (a.trim.speed_mps, 24_000.0 * 0.3048);
    let ratio = -v / (2.0 * scale_h);
    assert!(
        (am[(GAMMA, H)] - ratio * am[(GAMMA, V)]).abs() < 1e-14 * am[(GAMMA, H)].abs(),
        "{} vs {}",
        am[(GAMMA, H)],
        ratio * am[(GAMMA, V)]
    );
    // The ḣ, V̇, θ̇, q̇ rows: the force balance leaves the trim residual r there,
    // ∂/∂h = −r/H and ∂/∂V = 2r/V, plus rounding of the cancelling terms (each ~1e-4;
    // 1e-18 is ~50 ulps of them).
    let r = a.trim.residual_norm;
    for i in [H, V, 3, 4] {
        assert!(am[(i, H)].abs() <= r / scale_h + 1e-18, "row {i}: {am}");
        assert!(am[(i, V)].abs() <= 2.0 * r / v + 1e-18, "row {i}: {am}");
    }
    // The other four roots are not neutral.
    assert_eq!(lin.modes.iter().filter(|m| m.neutral).count(), 1);
}

/// The whole workbench from Rust on a user's truth plant (`examples/whole_workbench.rs`),
/// compiled into this test (issue 17, item 6).
#[allow(dead_code)]
#[path = "../../examples/whole_workbench.rs"]
mod whole_workbench;

mod workbench {
    use super::whole_workbench::{tour, MisjudgedPlant};
    use serde_json::Value;
    use waverider_model::plant::{Q, V};
    use waverider_model::{
        DesignVehicle, ForceMoment, MassStatePlant, Plant, TruthVehicle, VehicleParams,
    };

    /// Every number of `golden` found in `ours` at the same path, to 1e-12 relative (the
    /// golden tests' tolerance); returns how many were compared.
    fn compare(path: &str, golden: &Value, ours: &Value) -> usize {
        match (golden, ours) {
            (Value::Number(a), Value::Number(b)) => {
                let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
                assert!(
                    a == b || (a - b).abs() <= 1e-12 * a.abs().max(b.abs()),
                    "{path}: CLI {a} vs library {b}"
                );
                1
            }
            (Value::Object(a), Value::Object(b)) => a
                .iter()
                .filter_map(|(k, v)| b.get(k).map(|w| compare(&format!("{path}.{k}"), v, w)))
                .sum(),
            (Value::Array(a), Value::Array(b)) => {
                assert_eq!(a.len(), b.len(), "{path}: lengths");
                a.iter()
                    .zip(b)
                    .enumerate()
                    .map(|(i, (v, w))| compare(&format!("{path}[{i}]"), v, w))
                    .sum()
            }
            (a, b) => {
                assert_eq!(a, b, "{path}");
                0
            }
        }
    }

    #[test]
    fn the_misjudged_plant_is_the_design_model_with_its_drag_and_moment_changed() {
        // Closed form of the example's plant against the design model it wraps:
        // ΔV̇ = −0.1 D/m, Δq̇ = −0.1 M_y/J, nothing else.
        let p = VehicleParams::default_vehicle();
        let design = DesignVehicle::new(&p, 5000.0).unwrap();
        let plant = MisjudgedPlant::new(&p, 5000.0).unwrap();
        let x = nalgebra::SVector::from([24_000.0, 1500.0, 0.01, 0.07, 0.002]);
        let u = nalgebra::SVector::from([0.4, 0.05]);
        let (a, b) = (plant.derivatives(&x, &u), design.derivatives(&x, &u));
        let f = design.forces(&x, &u);
        for i in 0..5 {
            let want = match i {
                V => -0.1 * f.drag_n / 5000.0,
                Q => -0.1 * f.pitching_moment_nm / design.pitch_inertia_kg_m2(),
                _ => 0.0,
            };
            assert!(
                (a[i] - b[i] - want).abs() <= 1e-12 * b[i].abs().max(want.abs()).max(1e-9),
                "component {i}: {} vs {want}",
                a[i] - b[i]
            );
        }
    }

    #[test]
    fn the_whole_workbench_runs_on_a_user_plant_and_matches_the_cli_on_the_built_in_one() {
        let p = VehicleParams::default_vehicle();
        // The built-in truth vehicle through the library's problem objects gives the CLI's
        // numbers (`simulate --scenario altitude-step --case nominal --json`, golden file).
        let truth = TruthVehicle::new(&p, p.mass.initial_kg).unwrap();
        let on_truth = tour(&p, &truth, 2).expect("the tour on the built-in truth vehicle");
        let golden: Value = serde_json::from_str(
            &std::fs::read_to_string(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/tests/golden/sim_step_nominal_json.out"
            ))
            .unwrap(),
        )
        .unwrap();
        let ours = serde_json::to_value(&on_truth.step).unwrap();
        // Every number of the CLI's summary has its counterpart in the library's.
        let n = compare("", &golden, &ours);
        assert_eq!(
            n,
            count_numbers(&golden),
            "numbers of the golden summary compared"
        );

        // The user's plant: more drag needs more throttle at the same trim (η up), Newton's
        // residual vanishes, and every workflow runs on it.
        let plant = MisjudgedPlant::new(&p, p.mass.initial_kg).unwrap();
        let f = tour(&p, &plant, 2).expect("the tour on the user's plant");
        assert!(f.trim.residual_norm < 1e-9, "{}", f.trim.residual_norm);
        assert!(f.trim.eta > design_trim_eta(&p), "{}", f.trim.eta);
        assert!(f.step.completed && f.tuned_step.completed);
        // The region check is on the controller's model: the same on both plants.
        assert_eq!(
            f.region_violation_fraction,
            on_truth.region_violation_fraction
        );
        // Tuning for two iterations moved the gains, on this plant.
        assert_ne!(f.tuned, waverider_design::Gains::default());
        assert!((0.0..=1.0).contains(&f.campaign_success_rate));
        // Model error of the controller's kind leaves an altitude error at the end of the
        // step on the user's plant (the paper's open problem (iii)): not zero.
        let last = f.step.segments.last().unwrap();
        assert!(last.final_altitude_error_m.abs() > 1.0, "{last:?}");
        eprintln!(
            "user plant: trim eta {:.4}; step final h error {:.1} m, M error {:.4}; verify {:?}; \
             tune {:?}; tuned step final h error {:.1} m; campaign success {:.2}",
            f.trim.eta,
            last.final_altitude_error_m,
            last.final_mach_error,
            f.verify_outcome,
            f.tune_status,
            f.tuned_step.segments.last().unwrap().final_altitude_error_m,
            f.campaign_success_rate
        );
    }

    /// How many numbers `v` holds.
    fn count_numbers(v: &Value) -> usize {
        match v {
            Value::Number(_) => 1,
            Value::Object(o) => o.values().map(count_numbers).sum(),
            Value::Array(a) => a.iter().map(count_numbers).sum(),
            _ => 0,
        }
    }

    /// η of the design model's own trim at (24 km, Mach 5), full mass.
    fn design_trim_eta(p: &VehicleParams) -> f64 {
        let d = DesignVehicle::new(p, p.mass.initial_kg).unwrap();
        d.trim_at_mass(24_000.0, 1500.0, p.mass.initial_kg)
            .unwrap()
            .eta
    }
}

/// A user's own law, `examples/own_law.rs` (issue 30, item 4): a PD pitch autopilot under a
/// flight-path guidance, through every workflow its capabilities allow.
#[allow(dead_code)]
#[path = "../../examples/own_law.rs"]
mod own_law;

#[test]
fn a_users_own_law_flies_is_certified_and_is_refused_where_it_lacks_a_capability() {
    use waverider_analysis::flight::LawDesign;
    use waverider_analysis::scenario::Scenario;
    use waverider_analysis::verify::certify::CertifyOutcome;
    use waverider_model::{ModelScaling, VehicleParams};

    let params = VehicleParams::default_vehicle();
    let scenario = Scenario::load("altitude-step", &params).unwrap();
    let law = own_law::PdPitchDesign::default()
        .build(&params, &scenario, &ModelScaling::default())
        .unwrap();
    // The closed loop's Jacobian from one dual-number evaluation of the law's generic code
    // against central differences of the same closed loop in f64.
    let a = law.closed_loop_jacobian();
    for j in 0..5 {
        let h = [1e-3, 1e-4, 1e-6, 1e-6, 1e-6][j];
        let mut plus = [0.0; 5];
        let mut minus = [0.0; 5];
        plus[j] = h;
        minus[j] = -h;
        let (fp, fm) = (law.closed_loop(&plus), law.closed_loop(&minus));
        for i in 0..5 {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            let scale = a.column(j).amax().max(1e-12);
            assert!(
                (fd - a[(i, j)]).abs() <= 1e-6 * scale,
                "dA[{i},{j}]: AD {} vs FD {fd}",
                a[(i, j)]
            );
        }
    }
    // W's P solves the Lyapunov equation of that Jacobian (residual to rounding).
    let w = law.lyapunov_function();
    let tuning = own_law::PdTuning::default();
    let q = nalgebra::SMatrix::<f64, 5, 5>::from_diagonal(&nalgebra::SVector::from(
        tuning.e_max.map(|e| 1.0 / (e * e)),
    ));
    let residual = a.transpose() * w.p() + w.p() * a + q;
    assert!(residual.norm() <= 1e-9 * q.norm(), "{residual}");

    let f = own_law::run().unwrap();
    assert!(
        f.closed_loop_real_parts.iter().all(|re| *re < 0.0),
        "{:?}",
        f.closed_loop_real_parts
    );
    // The altitude step on the truth plant: completed, near the new reference (a PD law
    // keeps a steady error against the plant its model misjudges).
    assert!(f.step.completed);
    assert!(
        (f.step.r#final.altitude_m - 26_000.0).abs() < 500.0,
        "{}",
        f.step.r#final.altitude_m
    );
    assert!(
        (f.step.r#final.mach - 6.0).abs() < 0.02,
        "{}",
        f.step.r#final.mach
    );
    // The certificate of the default shell, re-checked; the sampling of a box four times the
    // linear level agrees (no increase found inside the certified shell).
    let c = &f.certificate.summary;
    assert_eq!(c.outcome, CertifyOutcome::Certified, "{:?}", c.failure());
    assert!(c.level_ratio() >= 10.0);
    assert!(f.recheck_valid);
    assert!(
        f.sampled_level > c.settings.c2,
        "{} vs {}",
        f.sampled_level,
        c.settings.c2
    );
    assert!((0.0..=1.0).contains(&f.campaign_success_rate));
    // Without the paper's structure, verify flight refuses it by name.
    assert!(
        f.verify_flight_refusal.contains("pd-pitch"),
        "{}",
        f.verify_flight_refusal
    );
}
