//! The closed loop linearised at its rest point (`analysis::closed_loop`), against
//! independent computations: the Jacobian against central differences of the `f64` closed
//! loop (the inputs at the law's fixed point found by iteration, the estimates' rates of the
//! integral law), and the attitude loop's poles against the closed forms of the paper's
//! backstepping, `s² + (k_θ + k_q) s + k_θ k_q + c_θ/c_q`, and of the integral law's,
//! `s³ + (k_θ + k_q) s² + (k_θ k_q + c_θ/c_q + c_q/c_r) s + k_θ c_q/c_r`
//! (`docs/integral-law.md` §7), which the slow loops barely move.

use waverider_analysis::closed_loop::{closed_loop_modes, ClosedLoopModes};
use waverider_analysis::flight::{IntegralLawDesign, LawChoice, PaperLaw};
use waverider_analysis::modes::eigenvalues;
use waverider_analysis::OperatingPoint;
use waverider_design::{ControlLaw, Gains, IntegralGains, IntegralLaw, LeverMode};
use waverider_model::{
    trim, DesignVehicle, InputVector, ModelScaling, Plant, StateVector, TrimSettings, VehicleParams,
};

const POINT: OperatingPoint = OperatingPoint {
    altitude_m: 24_000.0,
    mach: 5.0,
    mass_kg: 5000.0,
};

fn laws() -> [LawChoice; 2] {
    [
        LawChoice::Paper(PaperLaw::new(Gains::default())),
        LawChoice::Integral(IntegralLawDesign {
            gains: Gains::default(),
            integral: IntegralGains::default(),
            lever_mode: LeverMode::Reference,
        }),
    ]
}

/// ż of the `f64` closed loop at z = (x, β̂): the inputs iterated to the law's fixed point.
fn closed_loop_rate(
    model: &DesignVehicle,
    law: &LawChoice,
    z: &[f64],
    u_start: InputVector<f64>,
) -> Vec<f64> {
    let p = VehicleParams::default_vehicle();
    let v0 = POINT.speed_mps(&p);
    let paper = ControlLaw::new(
        model.clone(),
        *law.gains(),
        LeverMode::Reference,
        POINT.altitude_m,
        v0,
    )
    .unwrap();
    let integral = match law {
        LawChoice::Integral(i) => {
            let mut il = IntegralLaw::new(paper.clone(), i.integral).unwrap();
            il.set_estimates([z[5], z[6], z[7]]);
            Some(il)
        }
        LawChoice::Paper(_) => None,
    };
    let l = integral.as_ref().map_or(&paper, |il| il.paper_law());
    let x = StateVector::from_fn(|i, _| z[i]);
    let mut u = u_start;
    for _ in 0..200 {
        let out = l.control(&x, &u);
        let next = InputVector::from([out.eta, out.delta_rad]);
        let change = (next - u).abs().max();
        u = next;
        if change < 1e-15 {
            break;
        }
    }
    let mut rate: Vec<f64> = model.derivatives(&x, &u).iter().copied().collect();
    if let Some(il) = &integral {
        let out = l.control(&x, &u);
        rate.extend(il.applied_rates(&x, &out).1);
    }
    rate
}

fn modes(case: &ModelScaling, law: &LawChoice) -> ClosedLoopModes {
    closed_loop_modes(&VehicleParams::default_vehicle(), POINT, case, law).unwrap()
}

#[test]
fn the_jacobian_is_the_central_difference_of_the_closed_loop() {
    let p = VehicleParams::default_vehicle();
    for case_name in ["nominal", "paper-high-torque"] {
        let case = waverider_analysis::scenario::builtin_case(case_name).unwrap();
        let model = DesignVehicle::with_scaling(&p, POINT.mass_kg, &case).unwrap();
        let t = trim(
            &model,
            POINT.altitude_m,
            POINT.speed_mps(&p),
            &TrimSettings::default(),
        )
        .unwrap();
        for law in laws() {
            let m = modes(&case, &law);
            assert!(m.rest_residual < 1e-9, "{}", m.rest_residual);
            let n = m.states.len();
            let mut z: Vec<f64> = t.state().iter().copied().collect();
            z.resize(n, 0.0);
            // Steps: 1 m, 0.01 m/s, 1e-6 rad, 1e-6 rad, 1e-6 rad/s, 1e-6 rad, 1e-5 m/s², 1e-5 rad/s².
            let steps = [1.0, 1e-2, 1e-6, 1e-6, 1e-6, 1e-6, 1e-5, 1e-5];
            for j in 0..n {
                let (mut zp, mut zm) = (z.clone(), z.clone());
                zp[j] += steps[j];
                zm[j] -= steps[j];
                let fp = closed_loop_rate(&model, &law, &zp, t.input());
                let fm = closed_loop_rate(&model, &law, &zm, t.input());
                let column: Vec<f64> = (0..n).map(|i| (fp[i] - fm[i]) / (2.0 * steps[j])).collect();
                let size = column
                    .iter()
                    .chain((0..n).map(|i| &m.jacobian[i][j]))
                    .fold(0.0f64, |a, v| a.max(v.abs()));
                for (i, fd) in column.iter().enumerate() {
                    assert!(
                        (m.jacobian[i][j] - fd).abs() <= 1e-5 * size + 1e-12,
                        "{case_name} {}: J[{}][{}] = {:e}, difference {fd:e}",
                        m.law,
                        m.states[i],
                        m.states[j],
                        m.jacobian[i][j],
                    );
                }
            }
        }
    }
}

#[test]
fn both_laws_are_stable_and_their_attitude_poles_are_the_closed_forms() {
    let g = Gains::default();
    let ig = IntegralGains::default();
    let [paper, integral] = laws().map(|l| modes(&ModelScaling::default(), &l));
    assert!(paper.stable && integral.stable);
    assert_eq!(
        (paper.eigenvalues.len(), integral.eigenvalues.len()),
        (5, 8)
    );
    // The closed forms' roots, as eigenvalues of companion matrices.
    let companion = |c: &[f64]| {
        let n = c.len();
        nalgebra::DMatrix::from_fn(n, n, |i, j| {
            if i == 0 {
                -c[j]
            } else if j + 1 == i {
                1.0
            } else {
                0.0
            }
        })
    };
    let (kt, kq, ratio) = (g.k_theta_per_s, g.k_q_per_s, g.c_theta / g.c_q);
    let q_over_r = g.c_q / ig.c_pitch_s2;
    let paper_roots = eigenvalues(&companion(&[kt + kq, kt * kq + ratio])).unwrap();
    let integral_roots = eigenvalues(&companion(&[
        kt + kq,
        kt * kq + ratio + q_over_r,
        kt * q_over_r,
    ]))
    .unwrap();
    for (roots, m) in [(&paper_roots, &paper), (&integral_roots, &integral)] {
        for r in roots {
            let nearest = m
                .eigenvalues
                .iter()
                .map(|e| ((e.re - r.re).powi(2) + (e.im - r.im).powi(2)).sqrt())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 0.03 * r.abs(),
                "{}: closed-form pole {r:?} is {nearest} from the nearest of {:?}",
                m.law,
                m.eigenvalues
            );
        }
    }
    // The integral law's slowest mode is slower than the paper's (its extra, integrating
    // poles), and still decays within a minute.
    assert!(integral.slowest_time_constant_s() > paper.slowest_time_constant_s());
    assert!(integral.slowest_time_constant_s() < 60.0);
}
