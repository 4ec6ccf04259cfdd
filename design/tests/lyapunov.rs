//! The Lyapunov functions against the paper's closed-form derivatives (19), (23), (31) and
//! against closed-form integrals.

use nalgebra::SVector;
use num_dual::{first_derivative, Dual64};
use proptest::prelude::*;
use waverider_design::{sat, saturated_integral, ControlLaw, Gains, LeverMode};
use waverider_model::plant::{GAMMA, H, THETA, V};
use waverider_model::{DesignVehicle, StateVector, VehicleParams};

fn law_at(h0: f64, mach0: f64, mass: f64) -> ControlLaw {
    let p = VehicleParams::default_vehicle();
    let model = DesignVehicle::new(&p, mass).unwrap();
    ControlLaw::new(
        model,
        Gains::default(),
        LeverMode::Reference,
        h0,
        mach0 * 300.0,
    )
    .unwrap()
}

/// Ẇ along a given ẋ: one dual evaluation of `w` at x + ε ẋ.
fn rate(
    w: impl Fn(&StateVector<Dual64>) -> Dual64,
    x: &StateVector<f64>,
    xdot: &StateVector<f64>,
) -> f64 {
    let xd: StateVector<Dual64> = SVector::from_fn(|i, _| Dual64::new(x[i], xdot[i]));
    w(&xd).eps
}

#[test]
fn speed_integral_by_gauss_legendre_matches_the_closed_form() {
    // ∫ v²/(s₀ + c v) dv = (1/c³)(w²/2 − 2 s₀ w + s₀² ln w), w = s₀ + c v, so that
    // ρ₀∫(Λ − Λ₀)dv has a closed form to compare the quadrature with (γ = 0, h = h₀).
    let law = law_at(24_000.0, 5.0, 4500.0);
    let r = *law.reference();
    let p = VehicleParams::default_vehicle();
    let (s0, c) = (
        p.environment.similitude_offset,
        p.environment.similitude_mach_slope / 300.0,
    );
    let k = r.alpha_bar0_rad * law.model().phi(1.0f64) * (s0 + c); // Λ(v) = k v²/(s₀ + c v)
    let anti = |v: f64| {
        let w = s0 + c * v;
        (w * w / 2.0 - 2.0 * s0 * w + s0 * s0 * w.ln()) / (c * c * c)
    };
    // (Not too close to V₀: the closed form cancels catastrophically there.)
    for dv in [-400.0, -50.0, 5.0, 80.0, 600.0] {
        let v = r.speed_mps + dv;
        let exact = r.rho0 * (k * (anti(v) - anti(r.speed_mps)) - r.lambda0 * dv);
        let x = SVector::from([r.altitude_m, v, 0.0, r.theta0_rad, 0.0]);
        let gl = law.w_phugoid(&x);
        assert!(
            (gl - exact).abs() <= 1e-10 * exact.abs().max(1e-12),
            "dv {dv}: {gl} vs {exact}"
        );
    }
}

#[test]
fn saturation_integral_is_c1_with_derivative_sat() {
    let (k, c) = (8e-5, 0.04); // ψ of the default gains: breakpoints at ±500 m
    for s in [
        -2000.0,
        -500.0 - 1e-9,
        -499.9,
        0.0,
        123.0,
        500.0,
        500.1,
        5000.0,
    ] {
        let (_, d) = first_derivative(|s: Dual64| saturated_integral(s, k, c), s);
        assert!((d - sat(k * s, -c, c)).abs() < 1e-15, "s {s}");
    }
    // Continuity at the breakpoint: k s²/2 = c s − c²/(2k) at s = c/k.
    let b = c / k;
    assert!(
        (saturated_integral(b * (1.0 - 1e-12), k, c) - saturated_integral(b * (1.0 + 1e-12), k, c))
            .abs()
            < 1e-9
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn w_h_rate_with_fixed_attitude_and_no_thrust_is_equation_23(
        dh in -1500.0f64..1500.0, dv in -150.0f64..150.0, gamma in -0.05f64..0.05,
        h0 in 21_000.0f64..29_000.0, mach0 in 4.5f64..7.5,
    ) {
        let law = law_at(h0, mach0, 4000.0);
        let r = *law.reference();
        let m = law.model();
        let g = m.environment.gravity_mps2;
        let x = SVector::from([h0 + dh, r.speed_mps + dv, gamma, r.theta0_rad, 0.0]);
        // θ = θ₀, e = 0, true atmosphere: V̇ = −g sin γ, V γ̇ = ρ(h)(θ₀ − γ − α_L0)φ − g cos γ.
        let mut f = m.feedback_form(&x, &SVector::from([0.0, 0.0]));
        f[V] = -g * gamma.sin();
        let rho = m.environment.density(x[H]);
        let lam = |v: f64| law.lambda(v);
        let eq23 = -g * rho * m.phi(x[V]) * gamma * gamma.sin()
            + g * gamma.sin() * (rho - r.rho0) * (lam(x[V]) - r.lambda0 * x[V] / r.speed_mps);
        let ad = rate(|z| law.w_h(z), &x, &f);
        prop_assert!((ad - eq23).abs() <= 1e-9 * eq23.abs().max(1e-9), "{ad} vs {eq23}");
    }

    #[test]
    fn w0_rate_is_equation_31_and_the_guidance_makes_the_added_terms_negative(
        dh in -1500.0f64..1500.0, dv in -150.0f64..150.0, gamma in -0.05f64..0.05,
        dtheta in -0.02f64..0.02, eta in 0.0f64..1.0, delta in 0.05f64..0.3,
    ) {
        let law = law_at(25_000.0, 6.0, 4000.0);
        let r = *law.reference();
        let m = law.model();
        let g = m.environment.gravity_mps2;
        let k = law.gains();
        let x = SVector::from([r.altitude_m + dh, r.speed_mps + dv, gamma, r.theta0_rad + dtheta, 0.0]);
        let u = SVector::from([eta, delta]);
        let f = m.feedback_form(&x, &u);
        let ad = rate(|z| law.w0(z), &x, &f);
        // (31): Ẇ₀ = Ẇ_h|θ₀,e=0 + sin γ (V ψ'(h − h₀) + g ρ φ (θ − θ₀)) + e X.
        let mut f_h = f;
        f_h[V] = -g * gamma.sin();
        f_h[GAMMA] = (m.environment.density(x[H]) * (r.theta0_rad - gamma - m.effective_lift().alpha_l0_rad)
            * m.phi(x[V]) - g * gamma.cos()) / x[V];
        let w_h_dot = rate(|z| law.w_h(z), &x, &f_h);
        let rho = m.environment.density(x[H]);
        let psi_p = sat(k.k_h * dh, -k.h_bar, k.h_bar);
        let e = f[V] + g * gamma.sin();
        let eq31 = w_h_dot
            + gamma.sin() * (x[V] * psi_p + g * rho * m.phi(x[V]) * (x[THETA] - r.theta0_rad))
            + e * law.energy_gradient(&x);
        prop_assert!((ad - eq31).abs() <= 1e-8 * eq31.abs().max(1e-8), "{ad} vs {eq31}");
        // With θ = θ_c (unsaturated) and e = −k_η X the added terms are −gρφk_γ γ sinγ − k_η X².
        let (theta_c, saturated) = law.theta_c(&x);
        prop_assume!(!saturated);
        let mut xc = x;
        xc[THETA] = theta_c;
        let mut fc = m.feedback_form(&xc, &u);
        let xx = law.energy_gradient(&xc);
        fc[V] = -k.k_eta * xx - g * gamma.sin();
        let mut fch = fc;
        fch[V] = -g * gamma.sin();
        fch[GAMMA] = (rho * (r.theta0_rad - gamma - m.effective_lift().alpha_l0_rad) * m.phi(x[V])
            - g * gamma.cos()) / x[V];
        let lhs = rate(|z| law.w0(z), &xc, &fc) - rate(|z| law.w_h(z), &xc, &fch);
        let rhs = -g * rho * m.phi(x[V]) * k.k_gamma * gamma * gamma.sin() - k.k_eta * xx * xx;
        prop_assert!(rhs <= 0.0);
        prop_assert!((lhs - rhs).abs() <= 1e-8 * rhs.abs().max(1e-8), "{lhs} vs {rhs}");
    }

    #[test]
    fn w0_vanishes_only_at_the_reference(
        dh in -1500.0f64..1500.0, dv in -150.0f64..150.0, gamma in -0.05f64..0.05,
    ) {
        let law = law_at(26_000.0, 6.0, 4000.0);
        let r = *law.reference();
        let at = |dh: f64, dv: f64, g: f64| law.w0(&SVector::from([r.altitude_m + dh, r.speed_mps + dv, g, r.theta0_rad, 0.0]));
        prop_assert!(at(0.0, 0.0, 0.0).abs() < 1e-12);
        prop_assume!(dh.abs() > 1.0 || dv.abs() > 0.1 || gamma.abs() > 1e-4);
        prop_assert!(at(dh, dv, gamma) > 0.0);
    }
}
