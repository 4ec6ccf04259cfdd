//! Reference checks of the model layer, each against an independent computation: the
//! default vehicle's formulas written out again below from `docs/model.md`
//! (module [`doc`], which does not call the library), closed-form equilibria derived from them,
//! an independent fixed-point solver for the truth model, and central finite differences.

use nalgebra::{SMatrix, SVector};
use num_dual::{jacobian, DualSVec64};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use waverider_model::aero::truth_coefficient_formulas;
use waverider_model::plant::{InputVector, StateVector};
use waverider_model::{
    lever_at, limit_violations, solve_equilibrium, trim, trim_manifold, DesignVehicle, ForceMoment,
    ModelError, Plant, TrimError, TrimPoint, TrimSettings, TruthAeroSource, TruthVehicle,
    VehicleParams,
};
use waverider_model::{MassStatePlant, MASS};

fn params() -> VehicleParams {
    VehicleParams::default_vehicle()
}

/// The default vehicle as `docs/model.md` (§3, §4, §10) states it, written out here
/// without calling the library, so that every expected value below has that page as its
/// source. SI units, angles in rad.
mod doc {
    pub const G: f64 = 9.8;
    pub const M0: f64 = 5000.0;
    pub const M_DRY: f64 = 2500.0;
    pub const J0: f64 = 2.0e4;
    pub const L_REF: f64 = 6.9;
    pub const S_REF: f64 = 7.0;
    pub const CL0: f64 = 0.005;
    pub const CL_A: f64 = 1.2;
    pub const CL_D: f64 = 0.12;
    pub const CD0: f64 = 0.012;
    pub const CD_L: f64 = 1.5;
    pub const CM0: f64 = 0.025;
    pub const CM_A: f64 = -0.06;
    pub const CM_D: f64 = -0.12;
    pub const CM_Q: f64 = -1.0;
    pub const PHI0: f64 = 3.9e5;
    pub const PHI_A: f64 = 1.1e6;
    /// Thrust pitching-moment arm z_T, m.
    pub const Z_T: f64 = -0.05;

    /// ρ(h) = exp(0.63 − 1.54e-4 h).
    pub fn rho(h: f64) -> f64 {
        (0.63 - 1.54e-4 * h).exp()
    }
    /// S(V) = 1/(0.3 + 0.13 V/300).
    pub fn s(v: f64) -> f64 {
        1.0 / (0.3 + 0.13 * v / 300.0)
    }
    /// C_Lα,eff = C_Lα − C_Lδ C_mα/C_mδ (docs/model.md §7, reduction point).
    pub fn cl_alpha_eff() -> f64 {
        CL_A - CL_D * CM_A / CM_D
    }
    /// α_L0 = −C_L0,eff / C_Lα,eff with C_L0,eff = C_L0 − C_Lδ C_m00/C_mδ.
    pub fn alpha_l0() -> f64 {
        -(CL0 - CL_D * CM0 / CM_D) / cl_alpha_eff()
    }
    /// φ(V) = V² S_ref S(V) C_Lα,eff / (2m).
    pub fn phi(v: f64, m: f64) -> f64 {
        v * v * S_REF * s(v) * cl_alpha_eff() / (2.0 * m)
    }
    /// Design trim in closed form, (α, η, δ): q = q̇ = 0 gives C_m = 0, so
    /// δ = −(C_m00 + C_mα α)/C_mδ; γ̇ = 0 at γ = 0 gives L = m g, i.e. the trim relation (16)
    /// α = α_L0 + g/(ρ(h) φ(V)); V̇ = 0 gives T = D, η = D/(ρ(h) Φ(α)).
    pub fn design_trim(h: f64, v: f64, m: f64) -> (f64, f64, f64) {
        let alpha = alpha_l0() + G / (rho(h) * phi(v, m));
        let delta = -(CM0 + CM_A * alpha) / CM_D;
        let cl = CL0 + CL_A * alpha + CL_D * delta;
        let drag = 0.5 * rho(h) * v * v * S_REF * s(v) * (CD0 + CD_L * cl * cl);
        let eta = drag / (rho(h) * (PHI0 + PHI_A * alpha));
        (alpha, eta, delta)
    }
    /// Design lift-to-drag ratio C_L/C_D at (α, δ) (the similitude factor cancels).
    pub fn design_lift_to_drag(alpha: f64, delta: f64) -> f64 {
        let cl = CL0 + CL_A * alpha + CL_D * delta;
        cl / (CD0 + CD_L * cl * cl)
    }
    /// Lever (14): l_e = −(J/(m l_ref)) (C_Lδ/C_mδ) S(V), J = J₀ m/m₀ (so m cancels).
    pub fn lever(v: f64) -> f64 {
        -(J0 / (M0 * L_REF)) * (CL_D / CM_D) * s(v)
    }

    /// (11) at (x, u) from the forces `[L, D, T, M_y]`, mass m and inertia J.
    pub fn rigid_body(x: [f64; 5], f: [f64; 4], m: f64, j: f64) -> [f64; 5] {
        let [_, v, gamma, _, q] = x;
        [
            v * gamma.sin(),
            (f[2] - f[1]) / m - G * gamma.sin(),
            (f[0] / m - G * gamma.cos()) / v,
            q,
            f[3] / j,
        ]
    }
    /// Design forces `[L, D, T, M_y]` (docs/model.md §3–4, (2)–(9), with the coefficients of §10).
    pub fn design_forces(x: [f64; 5], u: [f64; 2]) -> [f64; 4] {
        let [h, v, gamma, theta, q] = x;
        let [eta, delta] = u;
        let alpha = theta - gamma;
        let qs = 0.5 * rho(h) * v * v * S_REF;
        let cl = CL0 + CL_A * alpha + CL_D * delta;
        let cm = CM0 + CM_A * alpha + CM_D * delta + CM_Q * q * L_REF / (2.0 * v);
        [
            qs * s(v) * cl,
            qs * s(v) * (CD0 + CD_L * cl * cl),
            rho(h) * (PHI0 + PHI_A * alpha) * eta,
            qs * L_REF * cm,
        ]
    }
    /// Truth forces on the generating formulas, `[L, D, T, M_y]` (thrust while m > m_dry).
    pub fn truth_forces(x: [f64; 5], u: [f64; 2], m: f64) -> [f64; 4] {
        let [h, v, gamma, theta, q] = x;
        let [eta, delta] = u;
        let alpha = theta - gamma;
        let mach = v / 300.0;
        let qs = 0.5 * rho(h) * v * v * S_REF;
        let c = truth_coefficients(alpha, delta, mach);
        let thrust = if m > M_DRY {
            rho(h) * truth_thrust_per_density(alpha, mach) * eta
        } else {
            0.0
        };
        let cm = c[2] + CM_Q * q * L_REF / (2.0 * v);
        [qs * c[0], qs * c[1], thrust, qs * L_REF * cm + Z_T * thrust]
    }
    /// The feedback form (15) on (h, V, γ_D, θ, q).
    pub fn feedback_form(x: [f64; 5], u: [f64; 2], m: f64) -> [f64; 5] {
        let [h, v, gamma, theta, q] = x;
        let [eta, delta] = u;
        let alpha = theta - gamma;
        let cl = CL0 + CL_A * alpha + CL_D * delta;
        let eta_bal =
            (CD0 + CD_L * cl * cl) * S_REF * s(v) * v * v / (2.0 * (PHI0 + PHI_A * alpha));
        let e = rho(h) * (PHI0 + PHI_A * alpha) / m * (eta - eta_bal);
        let cm = CM0 + CM_A * alpha + CM_D * delta + CM_Q * q * L_REF / (2.0 * v);
        [
            v * gamma.sin(),
            e - G * gamma.sin(),
            (rho(h) * (alpha - alpha_l0()) * phi(v, m) - G * gamma.cos()) / v,
            q,
            0.5 * rho(h) * v * v * S_REF * L_REF * cm / (J0 * m / M0),
        ]
    }

    /// Truth coefficients `[C_L, C_D, C_m,s]` (the tables' generating formulas).
    pub fn truth_coefficients(a: f64, d: f64, mach: f64) -> [f64; 3] {
        let s = 1.0 / (0.3 + 0.13 * mach);
        let cl_lin = CL0 + CL_A * a + CL_D * d;
        [
            s * (cl_lin + 1.0 * a * a.abs()),
            s * (CD0 + CD_L * cl_lin * cl_lin + 0.05 * d * d),
            CM0 + CM_A * a - 0.5 * a * a.abs() + CM_D * d + 0.05 * d * d,
        ]
    }
    /// Truth inlet Φ_t(α, M) = 3.9e5 (1 + 2.8205 α − 6 α²)(1 − 0.03 (M − 6)).
    pub fn truth_thrust_per_density(a: f64, mach: f64) -> f64 {
        3.9e5 * (1.0 + 2.8205 * a - 6.0 * a * a) * (1.0 - 0.03 * (mach - 6.0))
    }
    /// I_sp = 2600 (1 − 0.04 (M − 6)²)(1.1 − 0.2 η), s.
    pub fn isp(mach: f64, eta: f64) -> f64 {
        2600.0 * (1.0 - 0.04 * (mach - 6.0) * (mach - 6.0)) * (1.1 - 0.2 * eta)
    }

    /// Level-flight equilibrium of the truth formulas (not the tables), (α, η, δ), by a
    /// fixed-point iteration on the three balances, each solved in closed form for one
    /// unknown: lift L = m g for α (quadratic, α > 0), moment C_m q̄ S_ref l_ref + z_T T = 0
    /// for δ (quadratic, the small root), thrust T = D for η. The couplings (δ in the lift,
    /// T in the moment) are weak, so the iteration contracts by ~1e-2 per sweep.
    pub fn truth_trim_formulas(h: f64, v: f64, m: f64) -> (f64, f64, f64) {
        let mach = v / 300.0;
        let qs = 0.5 * rho(h) * v * v * S_REF;
        let s = 1.0 / (0.3 + 0.13 * mach);
        let (mut alpha, mut delta, mut thrust) = (0.05, 0.0, 0.0);
        for _ in 0..200 {
            // s (C_L0 + C_Lα α + C_Lδ δ + α²) = m g / q̄S  →  α² + C_Lα α + c = 0.
            let c = CL0 + CL_D * delta - m * G / (qs * s);
            alpha = 0.5 * (-CL_A + (CL_A * CL_A - 4.0 * c).sqrt());
            // 0.05 δ² + C_mδ δ + k = 0.
            let k = CM0 + CM_A * alpha - 0.5 * alpha * alpha + Z_T * thrust / (qs * L_REF);
            delta = (-CM_D - (CM_D * CM_D - 0.2 * k).sqrt()) / 0.1;
            thrust = qs * truth_coefficients(alpha, delta, mach)[1];
        }
        let eta = thrust / (rho(h) * truth_thrust_per_density(alpha, mach));
        (alpha, eta, delta)
    }
}

/// The operating points the issue names, (altitude m, Mach, mass kg).
const POINTS: [(f64, f64, f64); 4] = [
    (20_000.0, 4.0, 5000.0),
    (24_000.0, 5.0, 5000.0),
    (26_000.0, 6.0, 4000.0),
    (30_000.0, 8.0, 3000.0),
];

/// How close a converged trim must be to the closed form (α, δ in rad; η relative). Newton
/// converges quadratically (γ̇ and q̇ are affine in α and δ, only the drag is not), so the
/// last step leaves a residual at rounding level (≈ 1e-15, far below the 1e-11 stopping
/// tolerance) and the trim differs from the closed form by rounding times the condition of
/// the 3×3 Jacobian (measured ≤ 4e-16).
const TRIM_MATCH: f64 = 1e-13;

fn assert_matches_design_closed_form(t: &TrimPoint, h: f64, v: f64, m: f64) {
    let (alpha, eta, delta) = doc::design_trim(h, v, m);
    assert!(
        (t.alpha_rad - alpha).abs() < TRIM_MATCH,
        "{h} {v}: alpha {} vs closed form {alpha}",
        t.alpha_rad
    );
    assert!(
        (t.delta_rad - delta).abs() < TRIM_MATCH,
        "{h} {v}: delta {} vs closed form {delta}",
        t.delta_rad
    );
    assert!(
        (t.eta - eta).abs() < TRIM_MATCH * eta,
        "{h} {v}: eta {} vs closed form {eta}",
        t.eta
    );
}

#[test]
fn design_trim_converges_and_matches_the_trim_relation() {
    // The design vehicle's own start is its closed-form trim (Newton would stop at once), so
    // start from a perturbed guess: 1.5° more AoA, 0.2 more throttle, 3° less elevator.
    let p = params();
    let s = TrimSettings::default();
    for (h, mach, m) in POINTS {
        let v = DesignVehicle::new(&p, m).unwrap();
        let speed = mach * 300.0;
        let (a0, e0, d0) = doc::design_trim(h, speed, m);
        let start = [a0 + 1.5f64.to_radians(), e0 + 0.2, d0 - 3f64.to_radians()];
        let t = solve_equilibrium(&v, h, speed, Some(start), &s).unwrap();
        assert!(t.iterations >= 1, "{h} {mach}: {t:?}");
        assert!(t.residual_norm < 1e-10, "{h} {mach}: {}", t.residual_norm);
        // Independent recomputation of the residual from the vector field.
        assert!(v.derivatives(&t.state(), &t.input()).norm() < 1e-10);
        // The trim relation α = α_L0 + g/(ρ(h) φ(V)) and the closed-form δ and η.
        assert_matches_design_closed_form(&t, h, speed, m);
        assert!(
            (t.alpha_rad - v.trim_relation_alpha(h, speed)).abs() < TRIM_MATCH,
            "the library's trim relation"
        );
        // docs/model.md §10.1: trim AoA between 1° and 7.5° on the reference schedule, trim
        // elevator of roughly 8–15° (checked on the closed form above, to its rounding).
        let a = t.alpha_rad.to_degrees();
        assert!(a > 1.0 && a < 7.5, "alpha {a}");
        let d = t.delta_rad.to_degrees();
        assert!(d > 7.5 && d < 15.5, "delta {d}");
        // These four points are feasible: the checked trim agrees with the unchecked one.
        assert!(limit_violations(&v, &t).is_empty());
        let checked = trim(&v, h, speed, &s).unwrap();
        assert_matches_design_closed_form(&checked, h, speed, m);
    }
}

#[test]
fn newton_from_a_generic_start_reaches_the_closed_form_equilibrium() {
    // From the trait's generic start (α 0.05 rad, η 0.5, δ 0) the exact-Jacobian Newton
    // iteration with line search reaches the closed-form equilibrium.
    let p = params();
    for (h, mach, m) in POINTS {
        let v = DesignVehicle::new(&p, m).unwrap();
        let speed = mach * 300.0;
        let s = TrimSettings::default();
        let newton = solve_equilibrium(&v, h, speed, Some([0.05, 0.5, 0.0]), &s).unwrap();
        assert!(newton.iterations >= 2, "{newton:?}");
        assert!(newton.residual_norm < 1e-10);
        assert_matches_design_closed_form(&newton, h, speed, m);
    }
}

#[test]
fn trim_lift_to_drag_is_the_closed_form_and_about_3_7_at_mach_8() {
    // L/D from the vehicle's forces at the trim equals C_L/C_D of the closed-form trim;
    // docs/model.md §10.1: "a lift-to-drag ratio of about 3.7 … at Mach 8" (two digits: ±0.05).
    let p = params();
    for (h, mach, m) in POINTS {
        let v = DesignVehicle::new(&p, m).unwrap();
        let t = trim(&v, h, mach * 300.0, &TrimSettings::default()).unwrap();
        let f = v.forces(&t.state(), &t.input());
        let (alpha, _, delta) = doc::design_trim(h, mach * 300.0, m);
        let expected = doc::design_lift_to_drag(alpha, delta);
        let ld = f.lift_n / f.drag_n;
        assert!(
            (ld - expected).abs() < 1e-10 * expected,
            "{ld} vs {expected}"
        );
        // Level flight: lift carries the weight, thrust balances the drag.
        assert!((f.lift_n - m * doc::G).abs() < 1e-9 * m * doc::G);
        assert!((f.thrust_n - f.drag_n).abs() < 1e-9 * f.drag_n);
        if mach == 8.0 {
            assert!((ld - 3.7).abs() < 0.05, "L/D {ld}");
        }
    }
}

#[test]
fn truth_formulas_trim_matches_an_independent_solver() {
    // The truth model evaluated on its generating formulas (no table) against the fixed-point
    // solution of the same balances written out from docs/model.md. Both converge to
    // rounding; the match is limited by the conditioning of the lift balance (×10 margin
    // over TRIM_MATCH).
    let p = params();
    for (h, mach, m) in POINTS {
        let speed = mach * 300.0;
        let v = TruthVehicle::new(&p, m)
            .unwrap()
            .with_aero_source(TruthAeroSource::Formulas);
        let t = solve_equilibrium(&v, h, speed, None, &TrimSettings::default()).unwrap();
        assert!(
            t.iterations >= 1,
            "the design guess is not the truth equilibrium"
        );
        assert!(t.residual_norm < 1e-10);
        let (alpha, eta, delta) = doc::truth_trim_formulas(h, speed, m);
        let tol = 10.0 * TRIM_MATCH;
        assert!(
            (t.alpha_rad - alpha).abs() < tol,
            "{} vs {alpha}",
            t.alpha_rad
        );
        assert!(
            (t.delta_rad - delta).abs() < tol,
            "{} vs {delta}",
            t.delta_rad
        );
        assert!((t.eta - eta).abs() < tol * eta, "{} vs {eta}", t.eta);
    }
}

/// Interpolation error bound of the trilinear tables on the equilibrium, derived from
/// `(h²/8) max|f''|` per axis of the generating formulas at the default grid (1° in α, 2.5°
/// in δ, 0.5 in Mach): C_L has `2 S(M) ≈ 2.4` per rad² in α (the α|α| term) and
/// `S''(M) C_L,lin ≈ 0.06 × 0.15` in Mach, together ≈ 3e-4 on C_L ≈ 0.1 (0.3 %); C_D and
/// C_m are of the same relative size. That moves the trim AoA by ≈ ΔC_L / C_Lα,eff and the
/// throttle by the drag's relative error: bounds 5e-4 rad and 2 %, with some margin.
const TABLE_ALPHA_RAD: f64 = 5e-4;
const TABLE_DELTA_RAD: f64 = 2e-3;
const TABLE_ETA_REL: f64 = 0.02;

#[test]
fn truth_trim_on_the_tables_is_the_formulas_trim_to_the_interpolation_error() {
    let p = params();
    for (h, mach, m) in POINTS {
        let speed = mach * 300.0;
        let v = TruthVehicle::new(&p, m).unwrap();
        // Unchecked: the (30 km, Mach 8, 3000 kg) equilibrium needs more than full throttle
        // on the simulated plant (the independent solver says so too, below).
        let t = solve_equilibrium(&v, h, speed, None, &TrimSettings::default()).unwrap();
        assert!(
            t.iterations >= 1,
            "the design guess is not the truth equilibrium"
        );
        assert!(t.residual_norm < 1e-10, "{h} {mach}: {}", t.residual_norm);
        assert!(v.derivatives(&t.state(), &t.input()).norm() < 1e-10);
        let (alpha, eta, delta) = doc::truth_trim_formulas(h, speed, m);
        assert!(
            (t.alpha_rad - alpha).abs() < TABLE_ALPHA_RAD,
            "{h} {mach}: alpha {} vs formulas {alpha}",
            t.alpha_rad
        );
        assert!(
            (t.delta_rad - delta).abs() < TABLE_DELTA_RAD,
            "{h} {mach}: delta {} vs formulas {delta}",
            t.delta_rad
        );
        assert!(
            (t.eta - eta).abs() < TABLE_ETA_REL * eta,
            "{h} {mach}: eta {} vs formulas {eta}",
            t.eta
        );
        // Feasibility is decided the same way by both (none is within 2 % of the limit).
        assert!((eta - 1.0).abs() > TABLE_ETA_REL);
        assert_eq!(t.eta > 1.0, eta > 1.0, "{h} {mach}: {} vs {eta}", t.eta);
        assert_eq!(mach == 8.0, eta > 1.0, "only Mach 8 needs η > 1: {eta}");
    }
}

#[test]
fn throttle_above_one_is_refused_with_the_limit_named() {
    // docs/model.md §10.1: at 30 km, Mach 8, 5000 kg the drag needs η ≈ 1.66; the closed
    // form gives the exact value.
    let p = params();
    let v = DesignVehicle::new(&p, 5000.0).unwrap();
    let (_, eta, _) = doc::design_trim(30_000.0, 2400.0, 5000.0);
    assert!((eta - 1.66).abs() < 0.005, "the page's rounding: {eta}");
    match trim(&v, 30_000.0, 2400.0, &TrimSettings::default()) {
        Err(TrimError::LimitViolated { violations, point }) => {
            assert_eq!(violations.len(), 1);
            assert_eq!(violations[0].name, "eta");
            assert_eq!((violations[0].min, violations[0].max), (0.0, 1.0));
            assert!(
                (point.eta - eta).abs() < TRIM_MATCH * eta,
                "eta {} vs {eta}",
                point.eta
            );
            assert_eq!(violations[0].value, point.eta);
            assert!(point.residual_norm < 1e-10);
            let msg = TrimError::LimitViolated {
                violations: violations.clone(),
                point: point.clone(),
            }
            .to_string();
            let needle = format!("eta = {eta:.4} exceeds its maximum 1");
            assert!(msg.contains(&needle), "{needle:?} not in {msg:?}");
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn bad_requests_are_refused_before_any_iteration_naming_the_quantity() {
    // The envelope of the vehicle file: altitude [10 km, 40 km], Mach [3, 9]; mass
    // [2500, 5000] kg (docs/model.md §10.2).
    let p = params();
    let v = DesignVehicle::new(&p, 5000.0).unwrap();
    let s = TrimSettings::default();
    for (h, vel, name, min, max) in [
        (f64::NAN, 1200.0, "altitude_m", 10_000.0, 40_000.0),
        (90_000.0, 1200.0, "altitude_m", 10_000.0, 40_000.0),
        (20_000.0, -300.0, "mach", 3.0, 9.0),
        (20_000.0, 2850.0, "mach", 3.0, 9.0),
    ] {
        match trim(&v, h, vel, &s) {
            Err(TrimError::Request(ModelError::OutOfEnvelope {
                name: n,
                min: lo,
                max: hi,
                ..
            })) => assert_eq!((n.as_str(), lo, hi), (name, min, max), "{h} {vel}"),
            other => panic!("{h} {vel}: expected a refusal, got {other:?}"),
        }
    }
    for m in [0.0, f64::NAN, 2499.0, 5001.0] {
        match DesignVehicle::new(&p, m) {
            Err(ModelError::OutOfEnvelope { name, min, max, .. }) => {
                assert_eq!((name.as_str(), min, max), ("mass_kg", doc::M_DRY, doc::M0))
            }
            other => panic!("mass {m}: expected a refusal, got {other:?}"),
        }
    }
}

/// Central-difference Jacobian of f at (x, u) with the step `1e-5 (|z| + scale)`: at least
/// 1e-6 rad in the angles and inputs, 1 mm/s in V, 1 cm in h.
fn fd_jacobian<P: Plant>(
    plant: &P,
    x: &StateVector<f64>,
    u: &InputVector<f64>,
) -> SMatrix<f64, 5, 7> {
    let z: SVector<f64, 7> = SVector::from([x[0], x[1], x[2], x[3], x[4], u[0], u[1]]);
    let scale = [1e3, 1e2, 0.1, 0.1, 0.1, 0.1, 0.1];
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

/// Central differences with steps 1e-5 of each variable's scale: truncation ≈ step² |f'''|/6
/// ≈ 1e-10 of the row's largest entry, rounding ≈ ε |f| / step ≈ 2e-16 · 10 / 1e-6 ≈ 2e-9
/// absolute against row scales of order 10 (measured worst over 20,000 random points:
/// 1.6e-10); 1e-8 of the row's largest entry leaves a factor of about 60.
const FD_REL: f64 = 1e-8;

fn assert_jacobians_agree(exact: &SMatrix<f64, 5, 7>, fd: &SMatrix<f64, 5, 7>) {
    for r in 0..5 {
        // Relative to the row's size: entries that cancel to ~0 are compared at that scale.
        let row_scale = exact.row(r).amax().max(1e-300);
        for c in 0..7 {
            let err = (exact[(r, c)] - fd[(r, c)]).abs();
            assert!(
                err <= FD_REL * row_scale,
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
        // the nodes, where one-sided slopes differ): steps are below 5e-6 rad in α (through
        // γ and θ) and δ, and below 1e-4 in Mach.
        let (ga, gd, gm) = v.tables().grid();
        let away = |g: &[f64], x: f64, w: f64| g.iter().all(|&n| (n - x).abs() > w);
        prop_assume!(away(ga, alpha, 1e-5) && away(gd, delta, 1e-5) && away(gm, mach, 3e-4));
        let x = SVector::from([h, mach * 300.0, gamma, gamma + alpha, q]);
        let u = SVector::from([eta, delta]);
        assert_jacobians_agree(&dual_jacobian(&v, &x, &u), &fd_jacobian(&v, &x, &u));
    }

    #[test]
    fn trim_from_a_perturbed_start_is_the_closed_form_over_the_envelope(
        h in 20_000.0f64..30_000.0, mach in 4.0f64..8.0, m in 3000.0f64..5000.0,
        da in -0.02f64..0.02, de in -0.3f64..0.3, dd in -0.05f64..0.05,
    ) {
        let v = DesignVehicle::new(&params(), m).unwrap();
        let speed = mach * 300.0;
        let (a0, e0, d0) = doc::design_trim(h, speed, m);
        prop_assume!(da.abs() + de.abs() + dd.abs() > 1e-3);
        let t = solve_equilibrium(&v, h, speed, Some([a0 + da, e0 + de, d0 + dd]),
            &TrimSettings::default()).unwrap();
        prop_assert!(t.iterations >= 1);
        prop_assert!(t.residual_norm < 1e-10);
        assert_matches_design_closed_form(&t, h, speed, m);
    }

    #[test]
    fn vector_fields_are_equation_11_and_the_feedback_form_is_15(
        h in 18_000.0f64..32_000.0, mach in 3.5f64..8.5, gamma in -0.1f64..0.1,
        alpha in -0.03f64..0.14, q in -0.15f64..0.15, eta in 0.0f64..1.0,
        delta in -0.2f64..0.4, m in 2500.0f64..5000.0,
    ) {
        // Each model's f(x, u) against (11) with the forces written out from the page, and
        // the design model's feedback form against (15). Same formulas, other association of
        // the sums, so each row agrees to the rounding of the terms it adds (which cancel in
        // part): V for ḣ, (T + D)/m + g for V̇, (|L|/m + g)/V for γ̇, q for θ̇, and
        // q̄ S l Σ|C_m terms| / J + |z_T T| / J for q̇ (C_m's terms are each below 0.1).
        let p = params();
        let xa = [h, mach * 300.0, gamma, gamma + alpha, q];
        let x = SVector::from(xa);
        let u = SVector::from([eta, delta]);
        let j = doc::J0 * m / doc::M0;
        let v = xa[1];
        let close = |a: &StateVector<f64>, b: [f64; 5], f: [f64; 4], what: &str| -> Result<(), TestCaseError> {
            let scales = [
                v,
                (f[2] + f[1]) / m + doc::G,
                (f[0].abs() / m + doc::G) / v,
                q.abs(),
                0.5 * doc::rho(h) * v * v * doc::S_REF * doc::L_REF * 0.1 / j + (doc::Z_T * f[2] / j).abs(),
            ];
            for i in 0..5 {
                prop_assert!(
                    (a[i] - b[i]).abs() <= 1e-14 * scales[i],
                    "{what}[{i}]: {} vs {} (scale {})", a[i], b[i], scales[i]
                );
            }
            Ok(())
        };
        let fd = doc::design_forces(xa, [eta, delta]);
        let design = DesignVehicle::new(&p, m).unwrap();
        close(&design.derivatives(&x, &u), doc::rigid_body(xa, fd, m, j), fd, "design")?;
        close(&design.feedback_form(&x, &u), doc::feedback_form(xa, [eta, delta], m), fd, "feedback form")?;
        let truth = TruthVehicle::new(&p, m).unwrap().with_aero_source(TruthAeroSource::Formulas);
        let ft = doc::truth_forces(xa, [eta, delta], m);
        close(&truth.derivatives(&x, &u), doc::rigid_body(xa, ft, m, j), ft, "truth")?;
    }

    #[test]
    fn truth_formulas_are_the_documented_ones(
        a in -0.2f64..0.27, d in -0.34f64..0.5, mach in 3.0f64..9.0,
    ) {
        let p = params();
        let lib = truth_coefficient_formulas(&p.aero, &p.truth, &p.environment, a, d, mach);
        let doc = doc::truth_coefficients(a, d, mach);
        for c in 0..3 {
            // Same formula, different association of the sums: a few ulps.
            prop_assert!((lib[c] - doc[c]).abs() <= 1e-15 * (1.0 + doc[c].abs()), "{c}: {lib:?} vs {doc:?}");
        }
    }
}

#[test]
fn thrust_and_fuel_flow_follow_the_page_and_stop_at_the_dry_mass() {
    // docs/model.md §4.2, §5: T = ρ Φ_t(α, M) η along the velocity, ṁ = −T/(g I_sp), thrust is
    // zero once m reaches m_dry; J = J₀ m/m₀ in q̇.
    let p = params();
    let (h, v, alpha, q, eta, delta) = (24_000.0, 1500.0, 0.04, 0.01, 0.6, 0.15);
    let x = |m: f64| SVector::from([h, v, 0.0, alpha, q, m]);
    let u = SVector::from([eta, delta]);
    let truth = TruthVehicle::new(&p, 4000.0)
        .unwrap()
        .with_aero_source(TruthAeroSource::Formulas);
    let mach = v / 300.0;
    let thrust = doc::rho(h) * doc::truth_thrust_per_density(alpha, mach) * eta;
    let mdot = -thrust / (doc::G * doc::isp(mach, eta));
    let d = truth.mass_state_derivatives(&x(4000.0), &u).0;
    assert!(
        (d[MASS] - mdot).abs() < 1e-13 * mdot.abs(),
        "{} vs {mdot}",
        d[MASS]
    );
    // Pitch: J q̇ = q̄ S l (C_m,s + C_mq q l/(2V)) + z_T T with J = J₀ m/m₀.
    let qs = 0.5 * doc::rho(h) * v * v * doc::S_REF;
    let cm =
        doc::truth_coefficients(alpha, delta, mach)[2] + doc::CM_Q * q * doc::L_REF / (2.0 * v);
    let qdot = (qs * doc::L_REF * cm + doc::Z_T * thrust) / (doc::J0 * 4000.0 / doc::M0);
    assert!(
        (d[4] - qdot).abs() < 1e-12 * qdot.abs(),
        "{} vs {qdot}",
        d[4]
    );
    // At the dry mass: no thrust, no fuel flow; the speed derivative is the drag alone.
    let dry = truth.mass_state_derivatives(&x(doc::M_DRY), &u).0;
    assert_eq!(dry[MASS], 0.0);
    let drag = qs * doc::truth_coefficients(alpha, delta, mach)[1];
    assert!((dry[1] + drag / doc::M_DRY).abs() < 1e-12 * drag / doc::M_DRY);
    // Just above it the engine still runs.
    let wet = truth.mass_state_derivatives(&x(doc::M_DRY + 1e-6), &u).0;
    assert!(wet[MASS] < 0.0);
}

#[test]
fn lever_cancels_the_elevator_in_gamma_d_and_matches_equation_14() {
    let p = params();
    for (h, mach, m) in POINTS {
        let speed = mach * 300.0;
        for kind in 0..2 {
            let report = if kind == 0 {
                let v = DesignVehicle::new(&p, m).unwrap();
                let t = trim(&v, h, speed, &TrimSettings::default()).unwrap();
                lever_at(&v, &t.state(), &t.input())
            } else {
                let v = TruthVehicle::new(&p, m).unwrap();
                let t = solve_equilibrium(&v, h, speed, None, &TrimSettings::default()).unwrap();
                lever_at(&v, &t.state(), &t.input())
            };
            // Before: the elevator acts on γ̇ (non-minimum phase); after: cancelled to rounding.
            assert!(report.dgamma_dot_ddelta.abs() > 1e-3, "{report:?}");
            assert!(
                report.dgamma_d_dot_ddelta.abs() < 1e-13 * report.dgamma_dot_ddelta.abs().max(1.0),
                "{report:?}"
            );
            if kind == 0 {
                // (14) in closed form from the page's numbers; the design partials are the
                // file's coefficients.
                let c = doc::lever(speed);
                assert!(
                    (report.lever_m - c).abs() < 1e-14 * c,
                    "{} vs {c}",
                    report.lever_m
                );
                assert!((report.cl_delta_per_rad.unwrap() - doc::CL_D).abs() < 1e-14);
                assert!((report.cm_delta_per_rad.unwrap() - doc::CM_D).abs() < 1e-14);
            }
        }
    }
    // docs/model.md §10.1: l_e ≈ 0.7 m at Mach 4 and 0.43 m at Mach 8 (to the page's digits),
    // independent of mass; and the library's closed form is (14).
    assert!((doc::lever(1200.0) - 0.7).abs() < 0.01);
    assert!((doc::lever(2400.0) - 0.43).abs() < 0.005);
    for m in [3000.0, 5000.0] {
        let v = DesignVehicle::new(&p, m).unwrap();
        for speed in [1200.0, 1800.0, 2400.0] {
            let c = doc::lever(speed);
            assert!((v.lever_closed_form(speed) - c).abs() < 1e-15 * c.max(1.0));
        }
    }
}

#[test]
fn manifold_follows_the_closed_form_curve() {
    // For the exponential atmosphere the relation ρ(h₀) φ(V₀) ᾱ₀ = g inverts in closed form:
    // h₀ = (0.63 − ln(g / (ᾱ₀ φ(V₀)))) / 1.54e-4. The corrector stops at |G| < 1e-14 on
    // G = ln(ρ φ ᾱ₀ / g), i.e. |Δh| < 1e-14 / 1.54e-4 ≈ 7e-11 m, plus the rounding of ln and
    // of h itself (ulp(3e4) ≈ 4e-12): bound 1e-9 m.
    let p = params();
    let m = 5000.0;
    let v = DesignVehicle::new(&p, m).unwrap();
    for alpha_deg in [2.0, 4.0, 6.0] {
        let c = trim_manifold(&v, alpha_deg, 4.0, 8.0, 41).unwrap();
        let abar = (alpha_deg.to_radians() - doc::alpha_l0()).to_degrees();
        assert!(
            (c.alpha_bar_deg - abar).abs() < 1e-12,
            "{} vs {abar}",
            c.alpha_bar_deg
        );
        for pt in &c.points {
            let h =
                (0.63 - (doc::G / (abar.to_radians() * doc::phi(pt.speed_mps, m))).ln()) / 1.54e-4;
            assert!((pt.altitude_m - h).abs() < 1e-9, "{} vs {h}", pt.altitude_m);
            // The full-model trim on the curve has the curve's AoA (TRIM_MATCH, in degrees).
            if let Some(a) = pt.full_trim_alpha_deg {
                assert!(
                    (a - alpha_deg).abs() < TRIM_MATCH.to_degrees(),
                    "full trim {a} vs {alpha_deg}"
                );
                let (_, eta, delta) = doc::design_trim(pt.altitude_m, pt.speed_mps, m);
                assert!(
                    (pt.delta_deg.unwrap() - delta.to_degrees()).abs() < TRIM_MATCH.to_degrees()
                );
                assert!((pt.eta.unwrap() - eta).abs() < TRIM_MATCH * eta);
                assert_eq!(pt.eta_feasible, eta <= 1.0);
            }
        }
        // Altitude increases with speed along a manifold (φ grows with V).
        assert!(c
            .points
            .windows(2)
            .all(|w| w[1].altitude_m > w[0].altitude_m));
    }
}
