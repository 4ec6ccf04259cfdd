//! The decomposition of Ẇ₀, Ẇ₁, Ẇ₂ into the terms of the proof against the dual-number
//! derivative along the feedback form (15): the terms are hand-derived formulas
//! (`design/src/decomposition.rs`), the rate is one dual evaluation of W at x + ε f(x, u) —
//! two independent computations that must agree to round-off at every state, saturated or
//! not, whatever inputs are held and applied.

use nalgebra::SVector;
use proptest::prelude::*;
use waverider_design::{ControlLaw, Gains, LeverMode, LyapunovFunction, Term};
use waverider_model::plant::{GAMMA, H, V};
use waverider_model::{DesignVehicle, InputVector, StateVector, VehicleParams};

fn law(h0: f64, mach0: f64, mass: f64, lever: LeverMode) -> ControlLaw {
    let p = VehicleParams::default_vehicle();
    let model = DesignVehicle::new(&p, mass).unwrap();
    ControlLaw::new(model, Gains::default(), lever, h0, mach0 * 300.0).unwrap()
}

fn state(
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

/// Round-off scale of a sum of terms: the sum of the terms' magnitudes (each is a product of
/// a few rounded factors and errs by a few ε of its size), or the rate's if larger. The
/// residual is asked to stay below 1e-12 of it, about 5000 ε (measured: below 1e-14 over
/// these states; a missing or wrong term shows at its own size, 1e-6 to 1 of the scale).
fn scale(d: &waverider_design::LyapunovDecomposition, f: LyapunovFunction) -> f64 {
    Term::ALL
        .iter()
        .filter(|t| t.enters(f))
        .map(|&t| d.terms.get(t).abs())
        .sum::<f64>()
        .max(f.rate(&d.feedback_form).abs())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn the_terms_sum_to_the_dual_number_rate_along_the_feedback_form(
        dh in -4000.0f64..4000.0, dv in -400.0f64..400.0, gamma in -0.1f64..0.1,
        dtheta in -0.15f64..0.15, q in -0.2f64..0.2,
        eta_held in 0.0f64..1.0, delta_held in -0.25f64..0.4,
        eta in -0.2f64..1.3, delta in -0.3f64..0.5, applied_is_law in proptest::bool::ANY,
        h0 in 21_000.0f64..29_000.0, mach0 in 4.5f64..7.5, mass in 3000.0f64..5000.0,
        speed_lever in proptest::bool::ANY,
    ) {
        let mode = if speed_lever { LeverMode::Speed } else { LeverMode::Reference };
        let law = law(h0, mach0, mass, mode);
        let x = state(&law, (dh, dv, gamma, dtheta, q));
        let held: InputVector<f64> = SVector::from([eta_held, delta_held]);
        // The identity holds for any applied input; the flight applies the law's output.
        let applied: InputVector<f64> = if applied_is_law {
            let out = law.control(&x, &held);
            SVector::from([out.eta, out.delta_rad])
        } else {
            SVector::from([eta, delta])
        };
        let d = law.decompose(&x, &held, &applied);
        for f in LyapunovFunction::ALL {
            let r = d.residual(f);
            prop_assert!(r.abs() <= 1e-12 * scale(&d, f),
                "{}: residual {r:e} of rate {:e} (scale {:e})", f.name(), f.rate(&d.feedback_form), scale(&d, f));
        }
        // The definite terms are ≤ 0 and the pitch-saturation loss ≥ 0, by their formulas.
        for t in Term::ALL.iter().filter(|t| t.definite()) {
            prop_assert!(d.terms.get(*t) <= 0.0, "{} = {}", t.name(), d.terms.get(*t));
        }
        prop_assert!(d.terms.get(Term::PitchSaturation) >= 0.0);
    }

    #[test]
    fn without_saturation_or_input_change_only_the_proof_terms_remain(
        dh in -200.0f64..200.0, dv in -20.0f64..20.0, gamma in -0.005f64..0.005,
        dtheta in -0.005f64..0.005, q in -0.005f64..0.005,
    ) {
        // Near the trim at 24 km, Mach 5 no saturation is active. Holding the law's own
        // output (a fixed point u = control(x, u), reached by iterating) removes the hold
        // terms, and every saturation term is zero (the saturated and unsaturated forms
        // coincide). Then Ẇ₂ is the paper's: (23) + the four definite terms.
        let law = law(24_000.0, 5.0, 4500.0, LeverMode::Reference);
        let x = state(&law, (dh, dv, gamma, dtheta, q));
        let mut u: InputVector<f64> = SVector::from([0.3, 0.05]);
        let mut change = f64::INFINITY;
        for _ in 0..30 {
            let out = law.control(&x, &u);
            let next = SVector::from([out.eta, out.delta_rad]);
            change = (next - u).abs().max();
            u = next;
        }
        prop_assert!(change < 1e-14, "the fixed-point iteration moved by {change:e}");
        let out = law.control(&x, &u);
        prop_assert!(!out.saturations.any(), "{:?}", out.saturations);
        let d = law.decompose(&x, &u, &u);
        for t in [Term::EtaSaturation, Term::PitchSaturation] {
            prop_assert_eq!(d.terms.get(t), 0.0, "{}", t.name());
        }
        // Unsaturated, θ_c = γ + (θ_c,raw − γ) and q̇(δ_c) = q̇_des hold to rounding only;
        // the hold terms vanish with the fixed point.
        let big = scale(&d, LyapunovFunction::W2);
        for t in [Term::AlphaSaturation, Term::DeltaSaturation, Term::ThrottleHold, Term::PitchRateHold] {
            prop_assert!(d.terms.get(t).abs() <= 1e-10 * big, "{} = {:e} of {big:e}", t.name(), d.terms.get(t));
        }
    }
}

#[test]
fn the_atmosphere_term_has_the_sign_of_sin_gamma_times_h_minus_h0_times_v0_minus_v() {
    // (23): g sin γ (ρ(h) − ρ₀)(Λ(V) − Λ₀ V/V₀). ρ decreases with h; Λ(V)/V = ᾱ₀ φ(V)/V
    // increases with V (φ ∝ V² S(V) = V²/(s₀ + s₁ M) grows faster than V), so
    // Λ(V) − Λ₀ V/V₀ has the sign of V − V₀: the term is positive above the reference, fast,
    // descending (and in the mirrored cases).
    let law = law(24_000.0, 5.0, 4500.0, LeverMode::Reference);
    let u: InputVector<f64> = SVector::from([0.3, 0.05]);
    for (dh, dv, gamma, positive) in [
        (1000.0, 100.0, -0.01, true),
        (-1000.0, -100.0, -0.01, true),
        (1000.0, -100.0, 0.01, true),
        (1000.0, 100.0, 0.01, false),
        (-1000.0, 100.0, -0.01, false),
    ] {
        let x = state(&law, (dh, dv, gamma, 0.0, 0.0));
        let a = law.decompose(&x, &u, &u).terms.get(Term::Atmosphere);
        assert_eq!(a > 0.0, positive, "({dh}, {dv}, {gamma}): {a}");
        // Closed form at that state.
        let r = law.reference();
        let env = &law.model().environment;
        let lambda = |v: f64| r.alpha_bar0_rad * law.model().phi(v);
        let xd = law.to_feedback_coordinates(&x);
        let expected = 9.8
            * xd[GAMMA].sin()
            * (env.density(xd[H]) - r.rho0)
            * (lambda(xd[V]) - r.lambda0 * xd[V] / r.speed_mps);
        assert!(
            (a - expected).abs() <= 1e-12 * expected.abs(),
            "{a} vs {expected}"
        );
    }
}
