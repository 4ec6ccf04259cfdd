//! The trim manifold (16): for a fixed ᾱ₀ the curve `ρ(h₀) φ(V₀) ᾱ₀ = g` in (h₀, V₀).
//!
//! Traced by natural-parameter continuation in Mach: the tangent `dh/dV = −G_V/G_h` of
//! `G(h, V) = ln(ρ(h) φ(V) ᾱ₀ / g)` predicts the next altitude, Newton on G (derivatives from
//! dual numbers) corrects it. At every point the full model (11) is trimmed (Newton, started
//! from the previous point) to give δ and η, and their feasibility is marked.

use crate::error::ModelError;
use crate::trim::{limit_violations, solve_equilibrium, TrimSettings};
use crate::vehicle::DesignVehicle;
use crate::Plant;
use num_dual::{first_derivative, Dual64, DualNum};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// One point of a trim manifold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ManifoldPoint {
    /// Mach number M₀.
    pub mach: f64,
    /// Speed V₀, m/s.
    pub speed_mps: f64,
    /// Altitude h₀ on the curve, m.
    pub altitude_m: f64,
    /// `|G(h₀, V₀)|` after the corrector (dimensionless, log of the lift/weight ratio).
    pub relation_residual: f64,
    /// Trim elevator from the full model, deg (None when h₀ leaves the envelope).
    pub delta_deg: Option<f64>,
    /// Trim throttle from the full model (None when h₀ leaves the envelope).
    pub eta: Option<f64>,
    /// Full-model trim AoA, deg (equals the curve's α₀ to rounding).
    pub full_trim_alpha_deg: Option<f64>,
    /// The elevator is within its limits.
    pub delta_feasible: bool,
    /// The throttle is within its limits.
    pub eta_feasible: bool,
    /// h₀ lies inside the request envelope.
    pub in_envelope: bool,
}

/// A trim manifold for one trim AoA.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifoldCurve {
    /// Body-axis trim AoA α₀, deg.
    pub alpha_deg: f64,
    /// `ᾱ₀ = α₀ − α_L0`, deg.
    pub alpha_bar_deg: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// The points, by increasing Mach.
    pub points: Vec<ManifoldPoint>,
}

/// Why a manifold could not be traced.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ManifoldError {
    /// Bad request (NaN, α₀ at or below the zero-lift angle, Mach range).
    #[error(transparent)]
    Request(#[from] ModelError),
    /// The corrector did not converge.
    #[error("trim manifold for alpha {alpha_deg} deg: corrector did not converge at Mach {mach} (residual {residual:.3e})")]
    NoConvergence {
        /// α₀, deg.
        alpha_deg: f64,
        /// Mach where it failed.
        mach: f64,
        /// Last residual.
        residual: f64,
    },
}

/// Most points a manifold may be traced with.
pub const MAX_MANIFOLD_POINTS: usize = 10_000;

/// Traces the trim manifold of `vehicle` for body-axis trim AoA `alpha_deg` over
/// `[mach_min, mach_max]` with `n_points` points (2 to [`MAX_MANIFOLD_POINTS`]; others are
/// refused).
pub fn trim_manifold(
    vehicle: &DesignVehicle,
    alpha_deg: f64,
    mach_min: f64,
    mach_max: f64,
    n_points: usize,
) -> Result<ManifoldCurve, ManifoldError> {
    if !(2..=MAX_MANIFOLD_POINTS).contains(&n_points) {
        return Err(ModelError::InvalidParameter {
            name: "points".into(),
            value: n_points as f64,
            reason: format!("must lie in [2, {MAX_MANIFOLD_POINTS}]"),
        }
        .into());
    }
    let env = vehicle.environment;
    let lift = vehicle.effective_lift();
    let alpha_l0_deg = lift.alpha_l0_rad.to_degrees();
    let lim = vehicle.limits;
    ModelError::check_range(
        "alpha_deg",
        alpha_deg,
        alpha_l0_deg.max(lim.alpha_min_deg),
        lim.alpha_max_deg,
    )
    .and_then(|_| {
        if alpha_deg > alpha_l0_deg {
            Ok(())
        } else {
            Err(ModelError::OutOfEnvelope {
                name: "alpha_deg (must exceed the zero-lift angle)".into(),
                value: alpha_deg,
                min: alpha_l0_deg,
                max: lim.alpha_max_deg,
            })
        }
    })?;
    let e = vehicle.envelope;
    ModelError::check_range("mach_min", mach_min, e.mach_min, e.mach_max)?;
    ModelError::check_range("mach_max", mach_max, mach_min, e.mach_max)?;
    if mach_max <= mach_min {
        return Err(ModelError::OutOfEnvelope {
            name: "mach_max (must exceed mach_min)".into(),
            value: mach_max,
            min: mach_min,
            max: e.mach_max,
        }
        .into());
    }
    let alpha_bar = (alpha_deg - alpha_l0_deg).to_radians();
    let g = env.gravity_mps2;
    // G(h, V) = ln(ρ(h) φ(V) ᾱ₀ / g).
    let big_g = |h: Dual64, v: Dual64| (env.density(h) * vehicle.phi(v) * (alpha_bar / g)).ln();
    let settings = TrimSettings::default();
    let mut points = Vec::with_capacity(n_points);
    // Start: the exponential atmosphere is log-linear, so Newton from mid-envelope converges
    // in a couple of steps; a general density would converge too (G monotone in h).
    let mut h = 0.5 * (e.altitude_min_m + e.altitude_max_m);
    let mut prev_v: Option<f64> = None;
    let mut slope = 0.0;
    let mut trim_start: Option<[f64; 3]> = None;
    for i in 0..n_points {
        let mach = mach_min + (mach_max - mach_min) * i as f64 / (n_points - 1) as f64;
        let v = mach * env.speed_of_sound_mps;
        if let Some(pv) = prev_v {
            h += slope * (v - pv); // predictor along the tangent
        }
        let mut residual = f64::INFINITY;
        for _ in 0..50 {
            let (gv, gh) = first_derivative(|h| big_g(h, Dual64::from(v)), h);
            residual = gv.abs();
            if residual < 1e-14 {
                break;
            }
            h -= gv / gh;
        }
        if residual.is_nan() || residual >= 1e-12 {
            return Err(ManifoldError::NoConvergence {
                alpha_deg,
                mach,
                residual,
            });
        }
        let (_, gh) = first_derivative(|h| big_g(h, Dual64::from(v)), h);
        let (_, gvv) = first_derivative(|v| big_g(Dual64::from(h), v), v);
        slope = -gvv / gh;
        prev_v = Some(v);

        let in_envelope = h >= e.altitude_min_m && h <= e.altitude_max_m;
        let mut point = ManifoldPoint {
            mach,
            speed_mps: v,
            altitude_m: h,
            relation_residual: residual,
            delta_deg: None,
            eta: None,
            full_trim_alpha_deg: None,
            delta_feasible: false,
            eta_feasible: false,
            in_envelope,
        };
        if in_envelope {
            if let Ok(t) = solve_equilibrium(vehicle, h, v, trim_start, &settings) {
                let violations = limit_violations(vehicle, &t);
                point.delta_deg = Some(t.delta_rad.to_degrees());
                point.eta = Some(t.eta);
                point.full_trim_alpha_deg = Some(t.alpha_rad.to_degrees());
                point.delta_feasible = !violations.iter().any(|v| v.name == "delta_deg");
                point.eta_feasible = !violations.iter().any(|v| v.name == "eta");
                trim_start = Some([t.alpha_rad, t.eta, t.delta_rad]);
            }
        }
        points.push(point);
    }
    Ok(ManifoldCurve {
        alpha_deg,
        alpha_bar_deg: alpha_deg - alpha_l0_deg,
        mass_kg: vehicle.mass_kg(),
        points,
    })
}
