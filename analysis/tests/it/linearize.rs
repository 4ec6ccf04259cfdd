//! Linearisation checks, each against an independent computation (central finite
//! differences of the vector field, eigenvalues of the finite-difference A) or against the
//! documented behaviour of the default vehicle (docs/model.md §10.1).

use nalgebra::DMatrix;
use waverider_analysis::linearize::{jacobians, linearize, siso_zeros, Output};
use waverider_analysis::modes::{eigenvalues, Complex};
use waverider_analysis::ModeKind;
use waverider_model::plant::{DELTA, N_INPUTS, N_STATES};
use waverider_model::{
    lever_at, solve_equilibrium, trim, DesignVehicle, Plant, TrimPoint, TrimSettings, TruthVehicle,
    VehicleParams,
};

/// The operating points the issue names, (altitude m, Mach, mass kg).
const POINTS: [(f64, f64, f64); 4] = [
    (20_000.0, 4.0, 5000.0),
    (24_000.0, 5.0, 5000.0),
    (26_000.0, 6.0, 4000.0),
    (30_000.0, 8.0, 3000.0),
];

fn params() -> VehicleParams {
    VehicleParams::default_vehicle()
}

fn design_trim(h: f64, mach: f64, m: f64) -> (DesignVehicle, TrimPoint) {
    let v = DesignVehicle::new(&params(), m).unwrap();
    let t = trim(&v, h, mach * 300.0, &TrimSettings::default()).unwrap();
    (v, t)
}

/// Central differences of f at (x, u) with a step relative to each variable's scale.
/// Scales: h 1 m, V 1 m/s, angles 1e-3 rad... times 1e-4; error O(step²).
fn fd_jacobian<P: Plant>(
    plant: &P,
    t: &TrimPoint,
    forward_only: bool,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let x0 = t.state();
    let u0 = t.input();
    let steps = [1e-2, 1e-3, 1e-7, 1e-7, 1e-7, 1e-7, 1e-7];
    let mut a = DMatrix::zeros(N_STATES, N_STATES);
    let mut b = DMatrix::zeros(N_STATES, N_INPUTS);
    for j in 0..N_STATES + N_INPUTS {
        let s = steps[j];
        let eval = |d: f64| {
            let mut x = x0;
            let mut u = u0;
            if j < N_STATES {
                x[j] += d;
            } else {
                u[j - N_STATES] += d;
            }
            plant.derivatives(&x, &u)
        };
        let col = if forward_only {
            (eval(s) - eval(0.0)) / s
        } else {
            (eval(s) - eval(-s)) / (2.0 * s)
        };
        for i in 0..N_STATES {
            if j < N_STATES {
                a[(i, j)] = col[i];
            } else {
                b[(i, j - N_STATES)] = col[i];
            }
        }
    }
    (a, b)
}

/// Entry-wise agreement, relative to the largest entry of the same row (rows mix units).
fn assert_close_rows(name: &str, dual: &DMatrix<f64>, fd: &DMatrix<f64>, rel: f64) {
    for i in 0..dual.nrows() {
        let scale = dual
            .row(i)
            .iter()
            .chain(fd.row(i).iter())
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        for j in 0..dual.ncols() {
            let (d, f) = (dual[(i, j)], fd[(i, j)]);
            assert!(
                (d - f).abs() <= rel * scale + 1e-14,
                "{name}[{i},{j}]: dual {d:e} vs finite difference {f:e} (row scale {scale:e})"
            );
        }
    }
}

fn sorted(mut v: Vec<Complex>) -> Vec<Complex> {
    v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    v
}

fn assert_same_spectrum(dual: &[Complex], fd: &[Complex], rel: f64) {
    let (d, f) = (sorted(dual.to_vec()), sorted(fd.to_vec()));
    assert_eq!(d.len(), f.len());
    for (x, y) in d.iter().zip(&f) {
        let err = (x.re - y.re).hypot(x.im - y.im);
        assert!(
            err <= rel * x.abs().max(1e-6),
            "eigenvalue {x:?} (dual A) vs {y:?} (finite-difference A)"
        );
    }
}

#[test]
fn design_a_and_b_match_central_differences_and_so_do_the_eigenvalues() {
    for (h, mach, m) in POINTS {
        let (v, t) = design_trim(h, mach, m);
        let j = jacobians(&v, &t.state(), &t.input(), &[]);
        let a = DMatrix::from_fn(5, 5, |r, c| j.a[(r, c)]);
        let b = DMatrix::from_fn(5, 2, |r, c| j.b[(r, c)]);
        let (fa, fb) = fd_jacobian(&v, &t, false);
        // Central differences: truncation O(step²) and rounding ~1e-16/step; 1e-6 of the
        // row scale is well above both.
        assert_close_rows("A", &a, &fa, 1e-6);
        assert_close_rows("B", &b, &fb, 1e-6);
        // The slow modes are ~1e-3 of the largest entries: compare spectra to 1e-4 relative.
        assert_same_spectrum(&eigenvalues(&a).unwrap(), &eigenvalues(&fa).unwrap(), 1e-4);
    }
}

#[test]
fn truth_a_and_b_match_central_differences_inside_a_table_cell() {
    // Off the Mach, α and δ nodes of the tables, where the interpolant is smooth.
    let p = params();
    for (h, mach, m) in [
        (21_000.0, 4.3, 5000.0),
        (25_000.0, 5.7, 4500.0),
        (27_000.0, 6.6, 3500.0),
    ] {
        let v = TruthVehicle::new(&p, m).unwrap();
        let t = solve_equilibrium(&v, h, mach * 300.0, None, &TrimSettings::default()).unwrap();
        let j = jacobians(&v, &t.state(), &t.input(), &[]);
        let a = DMatrix::from_fn(5, 5, |r, c| j.a[(r, c)]);
        let b = DMatrix::from_fn(5, 2, |r, c| j.b[(r, c)]);
        let (fa, fb) = fd_jacobian(&v, &t, false);
        assert_close_rows("A", &a, &fa, 1e-6);
        assert_close_rows("B", &b, &fb, 1e-6);
        assert_same_spectrum(&eigenvalues(&a).unwrap(), &eigenvalues(&fa).unwrap(), 1e-4);
    }
}

#[test]
fn truth_jacobian_on_a_mach_node_is_the_right_sided_one() {
    // V = 1200 m/s is exactly the Mach-4 node of the tables: the interpolant has a kink,
    // and the cell is located from .re() as [4, 4.5], so the dual derivative is the
    // right-sided slope. A forward difference reproduces it; a central one would not.
    let v = TruthVehicle::new(&params(), 5000.0).unwrap();
    let t = solve_equilibrium(&v, 20_000.0, 1200.0, None, &TrimSettings::default()).unwrap();
    let j = jacobians(&v, &t.state(), &t.input(), &[]);
    let a = DMatrix::from_fn(5, 5, |r, c| j.a[(r, c)]);
    let (fa, _) = fd_jacobian(&v, &t, true);
    // Forward differences: O(step) truncation.
    assert_close_rows("A (forward)", &a, &fa, 1e-4);
}

#[test]
fn c_and_d_of_the_outputs_are_exact() {
    let (v, t) = design_trim(20_000.0, 4.0, 5000.0);
    let l = 0.7;
    let outs = [
        Output::Altitude,
        Output::AltitudeAtD { lever_m: l },
        Output::FlightPathAtD { lever_m: l },
        Output::Alpha,
    ];
    let j = jacobians(&v, &t.state(), &t.input(), &outs);
    let th = t.alpha_rad;
    // h_D = h + l sin θ: C = [1, 0, 0, l cos θ, 0].
    assert_eq!(
        j.c.row(0).iter().copied().collect::<Vec<_>>(),
        [1.0, 0.0, 0.0, 0.0, 0.0]
    );
    assert!((j.c[(1, 3)] - l * th.cos()).abs() < 1e-15);
    // γ_D = γ + l q / V at q = 0: C = [0, 0, 1, 0, l/V].
    assert!((j.c[(2, 2)] - 1.0).abs() < 1e-15 && (j.c[(2, 4)] - l / 1200.0).abs() < 1e-15);
    assert_eq!(j.c[(2, 1)], 0.0);
    // α = θ − γ.
    assert_eq!((j.c[(3, 2)], j.c[(3, 3)]), (-1.0, 1.0));
    assert!(j.d.iter().all(|&x| x == 0.0));
    // f vanishes at the trim.
    assert!(j.f.norm() < 1e-10);
}

#[test]
fn short_period_and_phugoid_are_as_documented() {
    // docs/model.md §10.1: short period lightly damped near 3 rad/s, phugoid very lightly
    // damped with a period of a few minutes.
    for (h, mach, m) in POINTS {
        let (v, t) = design_trim(h, mach, m);
        let lin = linearize(&v, &t, None).unwrap();
        let sp = lin
            .modes
            .iter()
            .find(|m| m.name == ModeKind::ShortPeriod)
            .expect("a short-period mode");
        assert!(
            sp.natural_frequency_rad_s > 2.5 && sp.natural_frequency_rad_s < 4.0,
            "{h} {mach}: short period {} rad/s",
            sp.natural_frequency_rad_s
        );
        assert!(
            sp.damping_ratio > 0.0 && sp.damping_ratio < 0.15,
            "short-period damping {}",
            sp.damping_ratio
        );
        let ph = lin
            .modes
            .iter()
            .find(|m| m.name == ModeKind::Phugoid)
            .expect("a phugoid mode");
        let period = ph.period_s.unwrap();
        assert!(
            period > 120.0 && period < 240.0,
            "{h} {mach}: phugoid period {period} s"
        );
        assert!(ph.damping_ratio > 0.0 && ph.damping_ratio < 0.01);
        // Five eigenvalues: the two pairs and one slow real root (the altitude/speed mode).
        assert_eq!(lin.eigenvalues.len(), 5);
        let real: Vec<_> = lin.eigenvalues.iter().filter(|e| e.im == 0.0).collect();
        assert_eq!(real.len(), 1);
        assert!(real[0].re < 0.0 && real[0].re > -0.01, "{:?}", real[0]);
        // An oscillatory short period and no root at round-off: the default vehicle's modes
        // carry neither qualifier, and its printed names are the plain ones.
        assert!(
            lin.modes.iter().all(|m| !m.neutral && !m.real_pair),
            "{:?}",
            lin.modes
        );
        let labels: Vec<String> = lin.modes.iter().map(|m| m.label()).collect();
        assert_eq!(labels, ["short period", "phugoid", "height mode"]);
    }
}

/// Zeros slower than this (rad/s) are the slow speed/altitude zero that both channels
/// share (throttle held); its sign flips along the envelope (−5e-4 at Mach 4, +2e-4 at
/// Mach 5, −7.5e-5 at Mach 8): a ~1 h time scale, nothing to do with the elevator.
const SLOW: f64 = 0.01;

fn fast_rhp(z: &[Complex]) -> Vec<Complex> {
    z.iter()
        .copied()
        .filter(|z| z.re > 0.0 && z.abs() > SLOW)
        .collect()
}

#[test]
fn the_lever_pushes_the_non_minimum_phase_zero_far_out() {
    // What the numbers say for the default vehicle (checked, not assumed):
    // * δ → h has a real right-half-plane zero of order 10 rad/s (elevator lift acting
    //   against its moment), the classic non-minimum-phase behaviour;
    // * δ → h_D with h_D = h + l_e sin θ and the lever (14) still has one, but ~20× farther
    //   out (≈ 250 rad/s, far beyond the 3 rad/s short period). The residual comes from
    //   (i) ḣ_D = V sin γ + l_e cos θ q, so at trim the δ-cancellation in ḧ_D is off by
    //   the factor cos θ₀, and (ii) pitch damping, which puts q into γ̇_D;
    // * both share one slow zero (|z| < 1e-3 rad/s) whose sign depends on the point.
    for (h, mach, m) in POINTS {
        let (v, t) = design_trim(h, mach, m);
        let lin = linearize(&v, &t, None).unwrap();
        let zh = lin.zeros_of("h").unwrap();
        let zd = lin.zeros_of("h_D").unwrap();
        assert!(!zh.minimum_phase);
        let rhp_h = fast_rhp(&zh.zeros);
        assert_eq!(rhp_h.len(), 1, "{h} {mach}: {:?}", zh.zeros);
        assert_eq!(rhp_h[0].im, 0.0, "a real zero");
        assert!(
            rhp_h[0].re > 5.0 && rhp_h[0].re < 30.0,
            "{h} {mach}: {rhp_h:?}"
        );
        let nearest_d = fast_rhp(&zd.zeros)
            .iter()
            .map(|z| z.abs())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest_d > 10.0 * rhp_h[0].re,
            "{h} {mach}: δ→h_D right-half-plane zero at {nearest_d} vs δ→h at {}",
            rhp_h[0].re
        );
        // The shared slow zero.
        let slow = |z: &[Complex]| -> Vec<Complex> {
            z.iter().copied().filter(|z| z.abs() < SLOW).collect()
        };
        let (sh, sd) = (slow(&zh.zeros), slow(&zd.zeros));
        assert_eq!(
            (sh.len(), sd.len()),
            (1, 1),
            "{:?} {:?}",
            zh.zeros,
            zd.zeros
        );
        assert!(
            (sh[0].re - sd[0].re).abs() < 1e-3 * sh[0].re.abs(),
            "{sh:?} {sd:?}"
        );
        assert!(sh[0].abs() < 1e-3);
        assert_eq!(zd.lever_m, lin.lever_m);
    }
}

#[test]
fn without_pitch_damping_and_with_the_exact_lever_d_is_minimum_phase() {
    // The explanation above, tested: remove C_mq and cancel δ in ḧ_D exactly
    // (lever l_e / cos θ₀ in h_D = h + l sin θ): δ → h_D loses its fast right-half-plane
    // zero, while δ → h keeps its own.
    let mut p = params();
    p.aero.cm_q = 0.0;
    for (h, mach, m) in POINTS {
        let v = DesignVehicle::new(&p, m).unwrap();
        let t = trim(&v, h, mach * 300.0, &TrimSettings::default()).unwrap();
        let l = lever_at(&v, &t.state(), &t.input()).lever_m;
        let zh = siso_zeros(&v, &t, DELTA, Output::Altitude).unwrap();
        let zd = siso_zeros(
            &v,
            &t,
            DELTA,
            Output::AltitudeAtD {
                lever_m: l / t.alpha_rad.cos(),
            },
        )
        .unwrap();
        assert_eq!(fast_rhp(&zh.zeros).len(), 1, "{h} {mach}: {:?}", zh.zeros);
        assert!(fast_rhp(&zd.zeros).is_empty(), "{h} {mach}: {:?}", zd.zeros);
    }
}

#[test]
fn the_serialised_linearisation_is_the_plant_s_jacobian() {
    // The JSON a user reads: its A and B against central finite differences of the design
    // vehicle's vector field at the trim (an independent computation: f64 evaluations only,
    // step 1e-6 relative; truncation and rounding ~1e-7 of the largest entry of the row).
    let (v, t) = design_trim(24_000.0, 5.0, 5000.0);
    let lin = linearize(&v, &t, None).unwrap();
    let json = serde_json::to_value(&lin).unwrap();
    let (x0, u0) = (t.state(), t.input());
    let fd = |col: usize| -> Vec<f64> {
        let (mut xp, mut xm, mut up, mut um) = (x0, x0, u0, u0);
        let h = if col < N_STATES {
            let h = 1e-6 * x0[col].abs().max(1e-3);
            xp[col] += h;
            xm[col] -= h;
            h
        } else {
            let h = 1e-6 * u0[col - N_STATES].abs().max(1e-3);
            up[col - N_STATES] += h;
            um[col - N_STATES] -= h;
            h
        };
        let (fp, fm) = (v.derivatives(&xp, &up), v.derivatives(&xm, &um));
        (0..N_STATES).map(|i| (fp[i] - fm[i]) / (2.0 * h)).collect()
    };
    for col in 0..N_STATES + N_INPUTS {
        let want = fd(col);
        for (i, w) in want.iter().enumerate() {
            let got = if col < N_STATES {
                json["a"][i][col].as_f64().unwrap()
            } else {
                json["b"][i][col - N_STATES].as_f64().unwrap()
            };
            let row_scale = (0..N_STATES)
                .map(|j| json["a"][i][j].as_f64().unwrap().abs())
                .fold(1e-9, f64::max);
            assert!(
                (got - w).abs() <= 1e-5 * row_scale.max(w.abs()),
                "d f{i} / d z{col}: JSON {got} vs finite difference {w}"
            );
        }
    }
    for key in [
        "state_names",
        "input_names",
        "output_names",
        "a",
        "b",
        "c",
        "d",
        "eigenvalues",
        "modes",
        "zeros",
    ] {
        assert!(json.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(json["a"].as_array().unwrap().len(), 5);
    assert_eq!(json["b"][0].as_array().unwrap().len(), 2);
    assert_eq!(json["zeros"][0]["channel"], "delta -> h");
    assert_eq!(json["zeros"][1]["channel"], "delta -> h_D");
}
