//! The control law against the paper's closed forms (`docs/control-law.md`): the
//! reference quantities, the integrals in the Lyapunov functions, their derivatives (19),
//! (23), (31), the guidance (32a–c) and the pitch loop (37), (40), each evaluated separately
//! here from the numbers of `docs/model.md` §10 and `docs/control-law.md` §9 (module
//! [`doc`], which does not call the library); and every dual-number rate and Lie derivative
//! against a central difference.

use nalgebra::SVector;
use num_dual::{first_derivative, gradient, Dual64, DualSVec64};
use proptest::prelude::*;
use waverider_design::{sat, saturated_integral, ControlLaw, Gains, LeverMode};
use waverider_model::plant::{H, THETA, V};
use waverider_model::{DesignVehicle, InputVector, Plant, StateVector, VehicleParams};

/// The default vehicle and gains as `docs/model.md` §10 and `docs/control-law.md` §9 state them,
/// and the closed forms of `docs/control-law.md` built on them, written out without the
/// library. SI, rad.
mod doc {
    pub const G: f64 = 9.8;
    pub const M0: f64 = 5000.0;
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
    pub const ALPHA_MIN: f64 = -2.0 * std::f64::consts::PI / 180.0;
    pub const ALPHA_MAX: f64 = 8.0 * std::f64::consts::PI / 180.0;
    // Default gains.
    pub const K_H: f64 = 8e-5;
    pub const H_BAR: f64 = 0.04;
    pub const K_GAMMA: f64 = 2.0;
    pub const K_ETA: f64 = 1.0;
    pub const K_E: f64 = 2e-8;
    pub const E_BAR: f64 = 2e-3;
    pub const K_THETA: f64 = 1.0;
    pub const Q_BAR: f64 = 5.0 * std::f64::consts::PI / 180.0;
    pub const C_THETA: f64 = 1e4;
    pub const C_Q: f64 = 1e4;
    pub const K_Q: f64 = 5.0;

    pub fn rho(h: f64) -> f64 {
        (0.63 - 1.54e-4 * h).exp()
    }
    pub fn s(v: f64) -> f64 {
        1.0 / (0.3 + 0.13 * v / 300.0)
    }
    pub fn cl_alpha_eff() -> f64 {
        CL_A - CL_D * CM_A / CM_D
    }
    pub fn alpha_l0() -> f64 {
        -(CL0 - CL_D * CM0 / CM_D) / cl_alpha_eff()
    }
    /// φ(V) = V² S_ref S(V) C_Lα,eff / (2m).
    pub fn phi(v: f64, m: f64) -> f64 {
        v * v * S_REF * s(v) * cl_alpha_eff() / (2.0 * m)
    }
    /// Maximal thrust per density Φ(α).
    pub fn phi_thrust(alpha: f64) -> f64 {
        PHI0 + PHI_A * alpha
    }
    /// (24) η_bal = C_D(α, δ) S_ref S(V) V² / (2 Φ(α)).
    pub fn eta_bal(v: f64, alpha: f64, delta: f64) -> f64 {
        let cl = CL0 + CL_A * alpha + CL_D * delta;
        (CD0 + CD_L * cl * cl) * S_REF * s(v) * v * v / (2.0 * phi_thrust(alpha))
    }
    /// e = (ρ(h) Φ(α)/m)(η − η_bal).
    pub fn e(h: f64, v: f64, alpha: f64, eta: f64, delta: f64, m: f64) -> f64 {
        rho(h) * phi_thrust(alpha) / m * (eta - eta_bal(v, alpha, delta))
    }
    /// Lever (14) l_e(V) = −(J/(m l_ref)) (C_Lδ/C_mδ) S(V), J = J₀ m/m₀.
    pub fn lever(v: f64) -> f64 {
        -(J0 / (M0 * L_REF)) * (CL_D / CM_D) * s(v)
    }
    /// q̇ of the design model: q̄ S_ref l_ref C_m(α, δ, q) / J.
    pub fn q_dot(h: f64, v: f64, alpha: f64, q: f64, delta: f64, m: f64) -> f64 {
        let cm = CM0 + CM_A * alpha + CM_D * delta + CM_Q * q * L_REF / (2.0 * v);
        0.5 * rho(h) * v * v * S_REF * L_REF * cm / (J0 * m / M0)
    }

    /// The reference quantities of a law tracking (h₀, V₀) at mass m.
    #[derive(Debug, Clone, Copy)]
    pub struct Ref {
        pub h0: f64,
        pub v0: f64,
        pub m: f64,
        /// θ₀ = α_L0 + g/(ρ₀ φ(V₀)) (trim relation (16)).
        pub theta0: f64,
        pub rho0: f64,
        /// Λ₀ = ᾱ₀ φ(V₀).
        pub lambda0: f64,
        pub e0: f64,
    }
    impl Ref {
        pub fn new(h0: f64, v0: f64, m: f64) -> Ref {
            let theta0 = alpha_l0() + G / (rho(h0) * phi(v0, m));
            Ref {
                h0,
                v0,
                m,
                theta0,
                rho0: rho(h0),
                lambda0: (theta0 - alpha_l0()) * phi(v0, m),
                e0: G * h0 + 0.5 * v0 * v0,
            }
        }
        /// Λ(V) = ᾱ₀ φ(V).
        pub fn lambda(&self, v: f64) -> f64 {
            (self.theta0 - alpha_l0()) * phi(v, self.m)
        }
        /// (23): Ẇ_h at θ = θ₀, e = 0, in the true atmosphere.
        pub fn w_h_dot(&self, h: f64, v: f64, gamma: f64) -> f64 {
            -G * rho(h) * phi(v, self.m) * gamma * gamma.sin()
                + G * gamma.sin()
                    * (rho(h) - self.rho0)
                    * (self.lambda(v) - self.lambda0 * v / self.v0)
        }
        /// X = ∂W₀/∂V = ρ₀ Λ(V) − g cos γ + V ψ_e'(g h + V²/2 − E₀).
        pub fn x(&self, h: f64, v: f64, gamma: f64) -> f64 {
            let de = G * h + 0.5 * v * v - self.e0;
            self.rho0 * self.lambda(v) - G * gamma.cos() + v * (K_E * de).clamp(-E_BAR, E_BAR)
        }
        /// (32a) before the AoA saturation: θ₀ − V ψ'(h − h₀)/(g ρ φ) − k_γ γ.
        pub fn theta_c_raw(&self, h: f64, v: f64, gamma: f64) -> f64 {
            let psi_p = (K_H * (h - self.h0)).clamp(-H_BAR, H_BAR);
            self.theta0 - v * psi_p / (G * rho(h) * phi(v, self.m)) - K_GAMMA * gamma
        }
        /// (32c): γ + sat(θ_c − γ, α_min, α_max).
        pub fn theta_c(&self, h: f64, v: f64, gamma: f64) -> f64 {
            gamma + (self.theta_c_raw(h, v, gamma) - gamma).clamp(ALPHA_MIN, ALPHA_MAX)
        }
    }
}

fn law_at(h0: f64, mach0: f64, mass: f64) -> ControlLaw {
    law_with(h0, mach0, mass, LeverMode::Reference)
}

fn law_with(h0: f64, mach0: f64, mass: f64, lever: LeverMode) -> ControlLaw {
    let p = VehicleParams::default_vehicle();
    let model = DesignVehicle::new(&p, mass).unwrap();
    ControlLaw::new(model, Gains::default(), lever, h0, mach0 * 300.0).unwrap()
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

/// d/dt g(t) at t = 0 by central differences at steps τ and τ/2 combined by Richardson
/// extrapolation: truncation O(τ⁴ g⁽⁵⁾), rounding ≈ 2 ε |g| / τ.
fn central(g: impl Fn(f64) -> f64, tau: f64) -> f64 {
    let d = |t: f64| (g(t) - g(-t)) / (2.0 * t);
    (4.0 * d(tau / 2.0) - d(tau)) / 3.0
}

/// Step along the straight line x ± τ ẋ, s. The Lyapunov functions are smooth between their
/// saturation kinks (which the tests keep out of the stencil), so the extrapolated truncation
/// error is negligible (measured: below 3e-10 absolute even at τ = 1e-2); what is left is
/// rounding. W is a sum of terms of size g V (e.g. g V (1 − cos γ) with 1 − cos γ rounded
/// to ε, ρ₀ ∫Λ dv ≈ g ΔV) that nearly cancel, so each evaluation errs by ≈ ε g V ≈ 3e-12 and
/// the difference by ≈ ε g V / τ (measured: 4e-9 at τ = 1e-3, 4e-8 at 1e-4, scaling as 1/τ).
const TAU: f64 = 1e-3;

/// Relative agreement asked of a dual-number rate and its central difference…
const FD_REL: f64 = 1e-8;

/// … over the rounding of the difference, `10 ε g V / τ` (a factor of about 8 over the
/// measured worst case).
fn fd_rounding(speed_mps: f64) -> f64 {
    10.0 * f64::EPSILON * 9.8 * speed_mps / TAU
}

/// Rounding of a central difference with step τ of a function g along x + t ẋ, from the
/// rounding of the state itself (ε |x_i| in each component, through ∂g/∂x_i) and of g:
/// `10 ε (Σ |x_i ∂g/∂x_i| + |g|) / τ` (a factor of a few over the measured worst case).
fn state_rounding(grad: &StateVector<f64>, x: &StateVector<f64>, value: f64) -> f64 {
    let s: f64 = (0..5).map(|i| (x[i] * grad[i]).abs()).sum();
    10.0 * f64::EPSILON * (s + value.abs()) / TAU
}

/// Which branch every saturation of the law is on at x (D coordinates): θ_c's AoA limit,
/// k_θ(θ − θ_c)'s limit, ψ' and ψ_e'. A stencil must not straddle a change.
fn branches(law: &ControlLaw, x: &StateVector<f64>, u: &InputVector<f64>) -> [bool; 4] {
    let r = law.reference();
    let k = law.gains();
    let vc = law.virtual_controls(x, u);
    let de = 9.8 * x[H] + 0.5 * x[V] * x[V] - r.energy0;
    [
        vc.alpha_saturated,
        vc.pitch_saturated,
        (k.k_h * (x[H] - r.altitude_m)).abs() > k.h_bar,
        (k.k_e * de).abs() > k.e_bar,
    ]
}

fn along(x: &StateVector<f64>, f: &StateVector<f64>, t: f64) -> StateVector<f64> {
    x + f * t
}

#[test]
fn reference_quantities_are_the_trim_relation() {
    // θ₀ from ρ(h₀) φ(V₀) (θ₀ − α_L0) = g, ρ₀ Λ(V₀) = g, E₀ = g h₀ + V₀²/2, l_e(V₀) of (14);
    // also after the fuel-gauge refresh to another mass. All are a few roundings apart.
    for (h0, mach0, m, m2) in [
        (20_000.0, 4.0, 5000.0, 4200.0),
        (26_000.0, 6.0, 4000.0, 3000.0),
        (30_000.0, 8.0, 3000.0, 2600.0),
    ] {
        let mut law = law_at(h0, mach0, m);
        for mass in [m, m2] {
            if mass != m {
                law.set_mass(mass);
            }
            let r = *law.reference();
            let d = doc::Ref::new(h0, mach0 * 300.0, mass);
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs();
            assert!(
                close(r.theta0_rad, d.theta0),
                "{} vs {}",
                r.theta0_rad,
                d.theta0
            );
            assert!(close(r.alpha_bar0_rad, d.theta0 - doc::alpha_l0()));
            assert!(close(r.rho0, d.rho0));
            assert!(close(r.lambda0, d.lambda0));
            assert!(
                close(r.rho0 * r.lambda0, doc::G),
                "ρ₀Λ₀ = {}",
                r.rho0 * r.lambda0
            );
            assert!(close(r.energy0, d.e0));
            assert!(close(r.lever_m, doc::lever(mach0 * 300.0)));
            let inside = d.theta0 >= doc::ALPHA_MIN && d.theta0 <= doc::ALPHA_MAX;
            assert_eq!(r.trim_within_alpha_limits, inside);
        }
    }
}

#[test]
fn speed_integral_by_gauss_legendre_matches_the_closed_form() {
    // ∫ v²/(s₀ + c v) dv = (1/c³)(w²/2 − 2 s₀ w + s₀² ln w), w = s₀ + c v, so that
    // ρ₀∫(Λ − Λ₀)dv has a closed form to compare the quadrature with (γ = 0, h = h₀).
    // 8-point Gauss–Legendre on this smooth rational integrand over ≤ 600 m/s errs by
    // < 1e-15 relative; the closed form itself cancels (a difference of two antiderivatives
    // ≈ 1e8 times larger than the result at dv = 5 m/s), which sets the bound.
    let law = law_at(24_000.0, 5.0, 4500.0);
    let r = *law.reference();
    let d = doc::Ref::new(24_000.0, 1500.0, 4500.0);
    let (s0, c) = (0.3, 0.13 / 300.0);
    // Λ(v) = k v²/(s₀ + c v).
    let k = (d.theta0 - doc::alpha_l0()) * doc::S_REF * doc::cl_alpha_eff() / (2.0 * 4500.0);
    let anti = |v: f64| {
        let w = s0 + c * v;
        (w * w / 2.0 - 2.0 * s0 * w + s0 * s0 * w.ln()) / (c * c * c)
    };
    // (Not too close to V₀: the closed form cancels catastrophically there.)
    for dv in [-400.0, -50.0, 5.0, 80.0, 600.0] {
        let v = r.speed_mps + dv;
        let exact = d.rho0 * (k * (anti(v) - anti(d.v0)) - d.lambda0 * dv);
        // Cancellation: ε times the size of the terms that cancel.
        let cancel = 4.0 * f64::EPSILON * d.rho0 * k * anti(v).abs();
        let x = SVector::from([r.altitude_m, v, 0.0, r.theta0_rad, 0.0]);
        let gl = law.w_phugoid(&x);
        assert!(
            (gl - exact).abs() <= 1e-13 * exact.abs() + cancel,
            "dv {dv}: {gl} vs {exact} (cancellation {cancel:e})"
        );
    }
}

#[test]
fn saturation_integral_is_c1_with_derivative_sat() {
    let (k, c) = (doc::K_H, doc::H_BAR); // ψ of the default gains: breakpoints at ±500 m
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
        let (psi, d) = first_derivative(|s: Dual64| saturated_integral(s, k, c), s);
        assert!((d - sat(k * s, -c, c)).abs() < 1e-15, "s {s}");
        // The value, against the integral of sat written per branch.
        let expected = if s.abs() <= c / k {
            k * s * s / 2.0
        } else {
            c * s.abs() - c * c / (2.0 * k)
        };
        assert!(
            (psi - expected).abs() <= 1e-15 * expected.abs().max(1.0),
            "s {s}"
        );
    }
    // Continuity at the breakpoint b = c/k: ψ(b(1 ± 1e-12)) differ by ψ'(b) · 2e-12 b
    // = c · 2e-12 · b = 4e-11, plus the rounding of ψ(b) = c²/(2k) = 10 (≈ 2e-15).
    let b = c / k;
    let jump =
        saturated_integral(b * (1.0 + 1e-12), k, c) - saturated_integral(b * (1.0 - 1e-12), k, c);
    assert!((jump - c * 2e-12 * b).abs() < 1e-14, "jump {jump}");
}

/// States near a reference, in D coordinates, and held inputs.
fn state_near(
    law: &ControlLaw,
    (dh, dv, gamma, dtheta, q): (f64, f64, f64, f64, f64),
) -> StateVector<f64> {
    let r = law.reference();
    SVector::from([
        r.altitude_m + dh,
        r.speed_mps + dv,
        gamma,
        r.theta0_rad + dtheta,
        q,
    ])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn w_h_rate_with_fixed_attitude_and_no_thrust_is_equation_23(
        dh in -1500.0f64..1500.0, dv in -150.0f64..150.0, gamma in -0.05f64..0.05,
        h0 in 21_000.0f64..29_000.0, mach0 in 4.5f64..7.5,
    ) {
        let law = law_at(h0, mach0, 4000.0);
        let d = doc::Ref::new(h0, mach0 * 300.0, 4000.0);
        let x = state_near(&law, (dh, dv, gamma, 0.0, 0.0));
        // θ = θ₀, e = 0, true atmosphere: ḣ = V sin γ, V̇ = −g sin γ,
        // V γ̇ = ρ(h)(θ₀ − γ − α_L0)φ − g cos γ (the vector field under (23)).
        let (h, v) = (x[H], x[V]);
        let f = SVector::from([
            v * gamma.sin(),
            -doc::G * gamma.sin(),
            (doc::rho(h) * (d.theta0 - gamma - doc::alpha_l0()) * doc::phi(v, 4000.0)
                - doc::G * gamma.cos()) / v,
            0.0,
            0.0,
        ]);
        let eq23 = d.w_h_dot(h, v, gamma);
        let ad = rate(|z| law.w_h(z), &x, &f);
        prop_assert!((ad - eq23).abs() <= 1e-9 * eq23.abs().max(1e-9), "{ad} vs {eq23}");
    }

    #[test]
    fn w0_rate_is_equation_31_and_the_guidance_leaves_only_its_damping_terms(
        dh in -1500.0f64..1500.0, dv in -150.0f64..150.0, gamma in -0.05f64..0.05,
        dtheta in -0.02f64..0.02, eta in 0.0f64..1.0, delta in 0.05f64..0.3,
    ) {
        let m = 4000.0;
        let law = law_at(25_000.0, 6.0, m);
        let d = doc::Ref::new(25_000.0, 1800.0, m);
        let x = state_near(&law, (dh, dv, gamma, dtheta, 0.0));
        let (h, v, theta) = (x[H], x[V], x[THETA]);
        let u = SVector::from([eta, delta]);
        let f = law.model().feedback_form(&x, &u);
        let ad = rate(|z| law.w0(z), &x, &f);
        // (31), every term in closed form: Ẇ₀ = Ẇ_h|θ₀,e=0 (23)
        //   + sin γ (V ψ'(h − h₀) + g ρ φ (θ − θ₀)) + e X.
        let rho = doc::rho(h);
        let phi = doc::phi(v, m);
        let psi_p = (doc::K_H * dh).clamp(-doc::H_BAR, doc::H_BAR);
        let e = doc::e(h, v, theta - gamma, eta, delta, m);
        let eq31 = d.w_h_dot(h, v, gamma)
            + gamma.sin() * (v * psi_p + doc::G * rho * phi * (theta - d.theta0))
            + e * d.x(h, v, gamma);
        prop_assert!((ad - eq31).abs() <= 1e-8 * eq31.abs().max(1e-8), "{ad} vs {eq31}");
        // With θ = θ_c (unsaturated) and e = −k_η X, (31) minus (23) is what the guidance
        // leaves: −g ρ φ k_γ γ sin γ − k_η X² (docs/control-law.md §4.2).
        let theta_c = d.theta_c_raw(h, v, gamma);
        if theta_c - gamma <= doc::ALPHA_MIN || theta_c - gamma >= doc::ALPHA_MAX {
            return Ok(());
        }
        let mut xc = x;
        xc[THETA] = theta_c;
        let mut fc = law.model().feedback_form(&xc, &u);
        let xx = d.x(h, v, gamma);
        fc[V] = -doc::K_ETA * xx - doc::G * gamma.sin();
        let lhs = rate(|z| law.w0(z), &xc, &fc) - d.w_h_dot(h, v, gamma);
        let rhs = -doc::G * rho * phi * doc::K_GAMMA * gamma * gamma.sin() - doc::K_ETA * xx * xx;
        // The two terms are of different sizes; compare at the larger one's scale.
        let scale = (doc::G * rho * phi * doc::K_GAMMA * gamma * gamma.sin()).abs()
            + doc::K_ETA * xx * xx + 1e-8;
        prop_assert!((lhs - rhs).abs() <= 1e-8 * scale, "{lhs} vs {rhs}");
    }

    #[test]
    fn energy_gradient_is_the_speed_derivative_of_w0(
        dh in -1500.0f64..1500.0, dv in -150.0f64..150.0, gamma in -0.05f64..0.05,
    ) {
        // X = ∂W₀/∂V (the derivation of (32b)): the library's X against its closed form and
        // against a central difference of W₀ in V.
        let law = law_at(27_000.0, 7.0, 3500.0);
        let d = doc::Ref::new(27_000.0, 2100.0, 3500.0);
        let x = state_near(&law, (dh, dv, gamma, 0.0, 0.0));
        let u = SVector::from([0.5, 0.1]);
        let b = |dv: f64| { let mut y = x; y[V] += dv; branches(&law, &y, &u) };
        prop_assume!(b(1e-2) == b(0.0) && b(-1e-2) == b(0.0));
        let xx = law.energy_gradient(&x);
        let cf = d.x(x[H], x[V], gamma);
        // X is a sum of terms of size g that cancel near the reference: rounding ≈ ε times
        // their sum.
        let terms = d.rho0 * d.lambda(x[V]) + doc::G + x[V] * doc::E_BAR;
        prop_assert!((xx - cf).abs() <= 10.0 * f64::EPSILON * terms, "{xx} vs {cf}");
        let w = |t: f64| { let mut y = x; y[V] += t; law.w0(&y) };
        let fd = central(w, 1e-2);
        // Rounding of W₀ (≈ 1e3 m²/s² · ε / 1e-2 m/s ≈ 1e-11), truncation ≈ (1e-2)⁴ W₀⁽⁵⁾.
        prop_assert!((fd - xx).abs() <= 1e-9 * xx.abs().max(1.0), "FD {fd} vs {xx}");
    }

    #[test]
    fn dual_rates_of_w_h_w0_w1_w2_equal_central_differences(
        dh in -1500.0f64..1500.0, dv in -150.0f64..150.0, gamma in -0.05f64..0.05,
        dtheta in -0.02f64..0.02, q in -0.05f64..0.05, eta in 0.0f64..1.0,
        delta in 0.05f64..0.3,
    ) {
        // One dual evaluation at x + ε ẋ against W(x ± τ ẋ), with ẋ the feedback form.
        let law = law_at(24_000.0, 5.0, 4500.0);
        let x = state_near(&law, (dh, dv, gamma, dtheta, q));
        let u = SVector::from([eta, delta]);
        let ud = u.map(Dual64::from);
        let f = law.model().feedback_form(&x, &u);
        // No saturation may switch inside the stencil (the functions have kinks there).
        let b = |t: f64| branches(&law, &along(&x, &f, t), &u);
        prop_assume!(b(TAU) == b(0.0) && b(-TAU) == b(0.0));
        let w_dual = |z: &StateVector<Dual64>| [law.w_h(z), law.w0(z), law.w1(z), law.w2(z, &ud)];
        let w_real = |z: &StateVector<f64>| [law.w_h(z), law.w0(z), law.w1(z), law.w2(z, &u)];
        for (i, name) in ["W_h", "W0", "W1", "W2"].iter().enumerate() {
            let ad = rate(|z| w_dual(z)[i], &x, &f);
            let fd = central(|t| w_real(&along(&x, &f, t))[i], TAU);
            let w = w_real(&x)[i];
            prop_assert!(
                (ad - fd).abs() <= FD_REL * ad.abs() + fd_rounding(x[V]),
                "{name}: AD {ad} vs FD {fd} (W = {w})"
            );
        }
    }

    #[test]
    fn lyapunov_along_a_centre_of_mass_field_equals_central_differences(
        dh in -1500.0f64..1500.0, dv in -150.0f64..150.0, gamma in -0.05f64..0.05,
        dtheta in -0.02f64..0.02, q in -0.05f64..0.05, eta in 0.0f64..1.0,
        delta in 0.05f64..0.3, speed_lever in proptest::bool::ANY,
    ) {
        // `lyapunov_along` goes through the change to D coordinates (γ_D = γ + l_e q/V):
        // against W(D(x_cm ± τ ẋ_cm)) with ẋ_cm the design plant's centre-of-mass field.
        let mode = if speed_lever { LeverMode::Speed } else { LeverMode::Reference };
        let law = law_with(24_000.0, 5.0, 4500.0, mode);
        let x = state_near(&law, (dh, dv, gamma, dtheta, q));
        let u = SVector::from([eta, delta]);
        let f = law.model().derivatives(&x, &u);
        let rates = law.lyapunov_along(&x, &f, &u);
        let b = |t: f64| branches(&law, &law.to_feedback_coordinates(&along(&x, &f, t)), &u);
        prop_assume!(b(TAU) == b(0.0) && b(-TAU) == b(0.0));
        let w = |t: f64| {
            let z = law.to_feedback_coordinates(&along(&x, &f, t));
            [law.w_h(&z), law.w0(&z), law.w1(&z), law.w2(&z, &u)]
        };
        let now = w(0.0);
        let vals = [rates.w_h, rates.w0, rates.w1, rates.w2];
        let ad = [rates.w_h_dot, rates.w0_dot, rates.w1_dot, rates.w2_dot];
        for i in 0..4 {
            prop_assert!((vals[i] - now[i]).abs() <= 1e-14 * now[i].abs().max(1e-300));
            let fd = central(|t| w(t)[i], TAU);
            prop_assert!(
                (ad[i] - fd).abs() <= FD_REL * ad[i].abs() + fd_rounding(x[V]),
                "W{i}: AD {} vs FD {fd}", ad[i]
            );
        }
    }

    #[test]
    fn lie_derivatives_of_the_virtual_controls_equal_central_differences(
        dh in -1500.0f64..1500.0, dv in -150.0f64..150.0, gamma in -0.05f64..0.05,
        dtheta in -0.02f64..0.02, q in -0.05f64..0.05, eta in 0.0f64..1.0,
        delta in 0.05f64..0.3,
    ) {
        // θ̇_c (inner dual) and q̇_c (outer dual over the whole virtual-control computation)
        // are directional derivatives of the functions x ↦ θ_c(x), x ↦ q_c(x) along the
        // feedback form with the inputs held: central differences along x ± τ f(x, u).
        let law = law_at(26_000.0, 6.0, 4000.0);
        let x_cm = state_near(&law, (dh, dv, gamma, dtheta, q));
        let u = SVector::from([eta, delta]);
        let x = law.to_feedback_coordinates(&x_cm);
        let f = law.model().feedback_form(&x, &u);
        let b = |t: f64| branches(&law, &along(&x, &f, t), &u);
        prop_assume!(b(TAU) == b(0.0) && b(-TAU) == b(0.0));
        let out = law.control(&x_cm, &u);
        let vc = |t: f64| law.virtual_controls(&along(&x, &f, t), &u);
        let fd_theta = central(|t| vc(t).theta_c, TAU);
        let fd_q = central(|t| vc(t).q_c, TAU);
        // Here the rounding that matters is that of the state x + t f itself (ulp(h) ≈ 4e-12 m
        // moves θ_c by ≈ 3e-16 rad through ψ'), so it is bounded from the gradients.
        let ud = u.map(DualSVec64::<5>::from);
        let (_, g_theta) = gradient(|z: SVector<DualSVec64<5>, 5>| law.theta_c(&z).0, &x);
        let (_, g_q) = gradient(|z: SVector<DualSVec64<5>, 5>| law.virtual_controls(&z, &ud).q_c, &x);
        prop_assert!(
            (out.theta_c_dot_rad_s - fd_theta).abs()
                <= FD_REL * out.theta_c_dot_rad_s.abs() + state_rounding(&g_theta, &x, out.theta_c_rad),
            "θ̇_c {} vs FD {fd_theta}", out.theta_c_dot_rad_s
        );
        prop_assert!(
            (out.q_c_dot_rad_s2 - fd_q).abs()
                <= FD_REL * out.q_c_dot_rad_s2.abs() + state_rounding(&g_q, &x, out.q_c_rad_s),
            "q̇_c {} vs FD {fd_q}", out.q_c_dot_rad_s2
        );
    }

    #[test]
    fn the_control_is_equations_32_37_and_40(
        dh in -3000.0f64..3000.0, dv in -300.0f64..300.0, gamma in -0.08f64..0.08,
        dtheta in -0.1f64..0.1, q in -0.1f64..0.1, eta in 0.0f64..1.0,
        delta in -0.2f64..0.4, speed_lever in proptest::bool::ANY,
    ) {
        // Each output of `control` against its equation evaluated here: D coordinates,
        // θ_c (32a, 32c), η (32b, 32c) through e = −k_η X, q_c (37), and the elevator (40)
        // through the moment it produces, q̇ = q̇_des, on the controller's model.
        let m = 4500.0;
        let mode = if speed_lever { LeverMode::Speed } else { LeverMode::Reference };
        let law = law_with(24_000.0, 5.0, m, mode);
        let d = doc::Ref::new(24_000.0, 1500.0, m);
        let x_cm = state_near(&law, (dh, dv, gamma, dtheta, q));
        let u: InputVector<f64> = SVector::from([eta, delta]);
        let out = law.control(&x_cm, &u);
        let (h, v, theta) = (x_cm[H], x_cm[V], x_cm[THETA]);
        let lever = if speed_lever { doc::lever(v) } else { doc::lever(d.v0) };
        let gamma_d = gamma + lever * q / v;
        let tight = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-12 * scale;
        prop_assert!(tight(out.gamma_d_rad, gamma_d, 1.0), "{} vs {gamma_d}", out.gamma_d_rad);
        // θ_c with its saturation flag.
        let tc = d.theta_c(h, v, gamma_d);
        prop_assert!(tight(out.theta_c_rad, tc, 1.0), "θ_c {} vs {tc}", out.theta_c_rad);
        let raw_alpha = d.theta_c_raw(h, v, gamma_d) - gamma_d;
        prop_assert_eq!(out.saturations.alpha, !(doc::ALPHA_MIN..=doc::ALPHA_MAX).contains(&raw_alpha));
        // The throttle command gives e = −k_η X at the held elevator; η is its saturation.
        let alpha = theta - gamma_d;
        let e = doc::e(h, v, alpha, out.eta_command, delta, m);
        let xx = d.x(h, v, gamma_d);
        let e_scale = doc::rho(h) * doc::phi_thrust(alpha) / m; // e per unit of throttle
        prop_assert!(tight(e, -doc::K_ETA * xx, e_scale), "e {e} vs {}", -doc::K_ETA * xx);
        prop_assert_eq!(out.eta, out.eta_command.clamp(0.0, 1.0));
        prop_assert_eq!(out.saturations.eta, out.eta != out.eta_command);
        // (37) from the reported θ̇_c.
        let pitch = doc::K_THETA * (theta - out.theta_c_rad);
        let q_c = out.theta_c_dot_rad_s
            - doc::G * doc::rho(h) * doc::phi(v, m) * gamma_d.sin() / doc::C_THETA
            - pitch.clamp(-doc::Q_BAR, doc::Q_BAR);
        prop_assert!(tight(out.q_c_rad_s, q_c, 1.0), "q_c {} vs {q_c}", out.q_c_rad_s);
        prop_assert_eq!(out.saturations.pitch, pitch.abs() > doc::Q_BAR);
        // (40): the commanded elevator makes the model's q̇ equal q̇_des.
        let q_dot_des = out.q_c_dot_rad_s2
            - doc::C_THETA / doc::C_Q * (theta - out.theta_c_rad)
            - doc::K_Q * (q - out.q_c_rad_s);
        let q_dot = doc::q_dot(h, v, alpha, q, out.delta_command_rad, m);
        // Scale: q̇ of one radian of elevator.
        let per_rad = (doc::q_dot(h, v, alpha, q, 1.0, m) - doc::q_dot(h, v, alpha, q, 0.0, m)).abs();
        prop_assert!(tight(q_dot, q_dot_des, per_rad), "q̇ {q_dot} vs q̇_des {q_dot_des}");
        let (dlo, dhi) = (-15f64.to_radians(), 25f64.to_radians());
        prop_assert_eq!(out.delta_rad, out.delta_command_rad.clamp(dlo, dhi));
        prop_assert_eq!(out.saturations.delta, out.delta_rad != out.delta_command_rad);
    }

    #[test]
    fn w0_vanishes_only_at_the_reference(
        dh in -1500.0f64..1500.0, dv in -150.0f64..150.0, gamma in -0.05f64..0.05,
    ) {
        let law = law_at(26_000.0, 6.0, 4000.0);
        let at = |dh: f64, dv: f64, g: f64| law.w0(&state_near(&law, (dh, dv, g, 0.0, 0.0)));
        // At the reference every term is an integral over an empty interval or 1 − cos 0;
        // only the rounding of E₀ (≈ 1e-10 J/kg, squared by ψ_e) is left.
        prop_assert!(at(0.0, 0.0, 0.0).abs() < 1e-15);
        prop_assume!(dh.abs() > 1.0 || dv.abs() > 0.1 || gamma.abs() > 1e-4);
        prop_assert!(at(dh, dv, gamma) > 0.0);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// The strict function `W_τ = W₂ + τ k_h (h − h₀) V₀ sin γ_D`: its value is W₂ plus the
    /// closed-form cross term, and its rate (one dual evaluation) is the central difference
    /// of its value along the design model's flow, inputs held.
    #[test]
    fn the_strict_function_is_w2_plus_the_cross_term_and_its_rate_is_d_dt(
        dh in -400.0f64..400.0, dv in -30.0f64..30.0, gamma in -0.02f64..0.02,
        dtheta in -0.02f64..0.02, q in -0.02f64..0.02, tau in 0.0f64..10.0,
    ) {
        let law = law_at(24_000.0, 5.0, 5000.0);
        let model = law.model().clone();
        let r = *law.reference();
        let x = state_near(&law, (dh, dv, gamma, dtheta, q));
        let u = InputVector::from([0.5, 0.02]);
        let f = model.derivatives(&x, &u);
        let (w2, _) = law.w2_along(&x, &f, &u, 0.0, None);
        let (w, w_dot) = law.w2_along(&x, &f, &u, tau, None);
        let gamma_d = x[2] + r.lever_m * x[4] / x[V];
        let cross = doc::K_H * dh * r.speed_mps * gamma_d.sin();
        prop_assert!((w - (w2 + tau * cross)).abs() <= 1e-12 * w.abs().max(1.0), "{w} vs {w2} + {tau}·{cross}");
        let fd = central(|t| law.w2_along(&along(&x, &f, t), &f, &u, tau, None).0, TAU);
        prop_assert!(
            (w_dot - fd).abs() <= FD_REL * w_dot.abs() + 10.0 * fd_rounding(x[V]),
            "{w_dot} vs {fd}"
        );
    }
}

/// Boxes where θ_c has a kink (and W₂, through θ̇_c in q_c, jumps): the AoA command at a
/// limit of (32c), or |k_h (h − h₀)| = h̄. Never for a point.
#[test]
fn theta_c_may_kink_exactly_on_boxes_across_the_aoa_and_altitude_switches() {
    use waverider_interval::Interval;
    let law = law_at(24_000.0, 5.0, 5000.0);
    let r = *law.reference();
    let iv = |lo: f64, hi: f64| Interval::try_new(lo, hi).unwrap();
    let boxed = |dh: (f64, f64), gamma: (f64, f64)| -> StateVector<Interval> {
        SVector::from([
            iv(r.altitude_m + dh.0, r.altitude_m + dh.1),
            Interval::point(r.speed_mps),
            iv(gamma.0, gamma.1),
            Interval::point(0.0),
            Interval::point(0.0),
        ])
    };
    // The AoA command at h = h₀ is θ₀ − (1 + k_γ) γ: at the 8° limit for
    // γ* = (θ₀ − 8°)/(1 + k_γ) (doc constants), at −2° for (θ₀ + 2°)/(1 + k_γ).
    let hi_switch = (r.theta0_rad - doc::ALPHA_MAX) / (1.0 + doc::K_GAMMA);
    let lo_switch = (r.theta0_rad - doc::ALPHA_MIN) / (1.0 + doc::K_GAMMA);
    let h_switch = doc::H_BAR / doc::K_H;
    assert!(law.theta_c_may_kink(&boxed((-1.0, 1.0), (hi_switch - 1e-4, hi_switch + 1e-4))));
    assert!(law.theta_c_may_kink(&boxed((-1.0, 1.0), (lo_switch - 1e-4, lo_switch + 1e-4))));
    assert!(!law.theta_c_may_kink(&boxed((-1.0, 1.0), (hi_switch + 1e-3, lo_switch - 1e-3))));
    assert!(!law.theta_c_may_kink(&boxed((-1.0, 1.0), (hi_switch - 2e-3, hi_switch - 1e-3))));
    // Across |k_h (h − h₀)| = h̄, γ inside the AoA range.
    assert!(law.theta_c_may_kink(&boxed((h_switch - 1.0, h_switch + 1.0), (-1e-4, 1e-4))));
    assert!(law.theta_c_may_kink(&boxed((-h_switch - 1.0, -h_switch + 1.0), (-1e-4, 1e-4))));
    assert!(!law.theta_c_may_kink(&boxed((h_switch - 20.0, h_switch - 10.0), (-1e-4, 1e-4))));
    // Points never.
    let x = state_near(&law, (h_switch, 0.0, hi_switch, 0.0, 0.0));
    assert!(!law.theta_c_may_kink(&x));
}
