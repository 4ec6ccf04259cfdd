//! `verify region` against what the paper proves and what it leaves open.
//!
//! References: (19) proves Ẇ ≤ 0 for a homogeneous atmosphere, and with the guidance and
//! backstepping every added term is definite while no saturation acts; (23)'s extra term
//! g sin γ (ρ(h) − ρ₀)(Λ(V) − Λ₀ V/V₀) is positive where sin γ · (h − h₀) · (V − V₀) < 0 (ρ
//! decreases with h; Λ(V)/V grows with V, so the last factor has the sign of V − V₀), and it
//! can only win where the definite terms are small: γ ≈ 0 and X = ∂W₀/∂V ≈ 0.

use waverider_analysis::verify::{
    verify_region, AtmosphereModel, Cause, RegionBox, RegionCenter, RegionFlow, RegionOutcome,
    RegionPoint, RegionProblem, RegionResult, RegionSettings,
};
use waverider_analysis::OperatingPoint;
use waverider_design::Gains;
use waverider_model::{ModelScaling, VehicleParams};

fn region(mass_kg: f64, settings: RegionSettings) -> (RegionResult, Vec<RegionPoint>) {
    let p = VehicleParams::default_vehicle();
    let point = OperatingPoint {
        altitude_m: 24_000.0,
        mach: 5.0,
        mass_kg,
    };
    RegionProblem::new(point, Gains::default())
        .with_settings(settings)
        .check(&p)
        .unwrap()
}

/// A box small enough that no saturation acts at (24 km, Mach 5): ±100 m, ±10 m/s, ±0.1°,
/// θ − θ_c within ±0.1°, q − q_c within ±0.2°/s.
const SMALL: RegionBox = RegionBox {
    altitude_m: 100.0,
    speed_mps: 10.0,
    gamma_deg: 0.1,
    theta_deg: 0.1,
    q_deg_s: 0.2,
};

#[test]
fn homogeneous_atmosphere_feedback_form_and_no_saturation_decrease_everywhere_as_19_proves() {
    let settings = RegionSettings {
        half_widths: SMALL,
        flow: RegionFlow::FeedbackForm,
        atmosphere: AtmosphereModel::Homogeneous,
        ..RegionSettings::default()
    };
    let (r, points) = region(4500.0, settings);
    assert!(points
        .iter()
        .all(|p| !p.saturations.any() && p.inputs_converged));
    assert_eq!(r.outcome, RegionOutcome::NoViolationFound, "{:?}", r.worst);
    assert_eq!(r.violations, 0);
    assert_eq!(r.evidence, "sampling");
    // The atmosphere term is exactly zero (ρ ≡ ρ₀), and nothing but round-off is left of the
    // indefinite terms: Ẇ₂ is the sum of the definite ones.
    for p in &points {
        assert_eq!(p.contributions[Cause::Atmosphere as usize], 0.0);
        assert!((p.w2_dot - p.definite).abs() <= 1e-9 * p.scale, "{p:?}");
    }
    // With the full dynamics (11), what the reduction to point D neglects shows up: a
    // contribution of its own, far above round-off, which here adds damping (no violation).
    let (full, points) = region(
        4500.0,
        RegionSettings {
            flow: RegionFlow::Full,
            ..settings
        },
    );
    assert_eq!(
        full.outcome,
        RegionOutcome::NoViolationFound,
        "{:?}",
        full.worst
    );
    let reduction = points
        .iter()
        .map(|p| p.contributions[Cause::Reduction as usize].abs() / p.scale)
        .fold(0.0, f64::max);
    assert!(reduction > 1e-3, "{reduction}");
}

#[test]
fn the_exponential_atmosphere_violates_where_23s_extra_term_is_positive() {
    // A box above the reference (h − h₀ = 1500 ± 300 m), slower (V − V₀ = −8 ± 3 m/s), with a
    // small positive γ_D (0.001 ± 0.001°) and θ = θ_c, q = q_c: sin γ (h − h₀)(V − V₀) < 0,
    // so the term is positive. There X = ρ₀Λ(V) − g cos γ + V ψ_e'(ΔE) crosses zero: the
    // speed deficit's −g (d ln φ/d ln V) ΔV/V₀ ≈ −0.07 against V k_e (g Δh + V₀ ΔV) ≈ +0.08,
    // so the throttle term −k_η X² vanishes inside the box and, at γ ≈ 0, so do the phugoid
    // and flight-path damping terms.
    let small = RegionBox {
        altitude_m: 300.0,
        speed_mps: 3.0,
        gamma_deg: 0.001,
        theta_deg: 0.0,
        q_deg_s: 0.0,
    };
    let placed = RegionSettings {
        half_widths: small,
        center: RegionCenter {
            altitude_m: 1500.0,
            speed_mps: -8.0,
            gamma_deg: 0.001,
            ..RegionCenter::default()
        },
        flow: RegionFlow::FeedbackForm,
        ..RegionSettings::default()
    };
    let (r, points) = region(4500.0, placed);
    assert_eq!(r.outcome, RegionOutcome::Violated);
    assert!(r.violations > 0);
    assert_eq!(r.worst.cause, Some(Cause::Atmosphere));
    for p in points.iter().filter(|p| p.violates()) {
        assert!(!p.saturations.any());
        assert_eq!(
            waverider_analysis::verify::dominant_cause(&p.contributions),
            Cause::Atmosphere
        );
    }
    // The box has no level set (it does not contain the reference).
    assert_eq!(r.level_set_c, None);
    // The mirror image in γ makes the term negative: nothing to find.
    let mirrored = RegionSettings {
        center: RegionCenter {
            gamma_deg: -0.001,
            ..placed.center
        },
        ..placed
    };
    let (m, _) = region(4500.0, mirrored);
    assert_eq!(m.outcome, RegionOutcome::NoViolationFound, "{:?}", m.worst);
}

#[test]
fn the_default_gains_violate_in_the_issue_box_at_24_km_mach_5_and_threads_do_not_matter() {
    // (24 km, Mach 5) at the initial mass, ±2000 m, ±150 m/s, ±2°, θ = θ_c, q = q_c. The
    // trim AoA is 4.87°: descending at γ_D = −2° the command θ_c asks for more than the 8°
    // AoA limit, which cuts the cancellation of (31): the violations are alpha-saturation.
    let settings = RegionSettings {
        half_widths: RegionBox {
            theta_deg: 0.0,
            q_deg_s: 0.0,
            ..RegionBox::default()
        },
        threads: Some(1),
        ..RegionSettings::default()
    };
    let (one, points) = region(5000.0, settings);
    assert_eq!(one.outcome, RegionOutcome::Violated);
    assert_eq!(one.worst.cause, Some(Cause::AlphaSaturation));
    assert!(one.worst.saturations.alpha);
    assert!(points
        .iter()
        .filter(|p| p.violates())
        .all(|p| p.saturations.alpha));
    // The level set is bounded by the least W₂ of a violation (below it, none was found).
    let c = one.level_set_c.unwrap();
    assert!(points.iter().filter(|p| p.w2 < c).all(|p| !p.violates()));
    let (two, _) = region(
        5000.0,
        RegionSettings {
            threads: Some(2),
            ..settings
        },
    );
    assert_eq!(
        serde_json::to_string(&one).unwrap(),
        serde_json::to_string(&two).unwrap()
    );
}

#[test]
fn bad_requests_are_refused_naming_the_quantity() {
    let p = VehicleParams::default_vehicle();
    let run = |alt: f64, s: RegionSettings| {
        let point = OperatingPoint {
            altitude_m: alt,
            mach: 5.0,
            mass_kg: 4500.0,
        };
        let problem = RegionProblem::new(point, Gains::default())
            .with_case("nominal", ModelScaling::default())
            .with_settings(s);
        verify_region(&p, &problem).unwrap_err().to_string()
    };
    let e = run(
        24_000.0,
        RegionSettings {
            samples: 0,
            ..RegionSettings::default()
        },
    );
    assert!(e.contains("samples = 0"), "{e}");
    let e = run(
        24_000.0,
        RegionSettings {
            half_widths: RegionBox {
                speed_mps: -1.0,
                ..RegionBox::default()
            },
            ..RegionSettings::default()
        },
    );
    assert!(e.contains("speed_mps = -1"), "{e}");
    let e = run(45_000.0, RegionSettings::default());
    assert!(e.contains("altitude_m = 45000"), "{e}");
    let e = run(39_000.0, RegionSettings::default());
    assert!(e.contains("box altitude_m = 41000"), "{e}");
}
