//! Scramjet propulsion (section II.C).
//!
//! Thrust acts along the velocity (Assumption 1): `T = ρ(h) Φ(α) η`, `ρ(h)Φ(α)` being the
//! maximal available thrust and η ∈ [0, 1] the controlled fraction.
//!
//! * design model: `Φ(α) = Φ₀ + Φ_α α`;
//! * truth model: nonlinear inlet `Φ_t(α, M) = Φ₀ (1 + a₁ α + a₂ α²)(1 + c (M − M_ref))`,
//!   thrust pitching moment `M_T = z_T T`, specific impulse
//!   `I_sp(M, η) = I₀ (1 + k_M (M − M_I)²)(e₀ + e₁ η)` and fuel flow `ṁ = −T / (g I_sp)`.

use crate::params::{PropulsionParams, TruthParams};
use num_dual::DualNum;

/// Design-model maximal thrust per density `Φ(α) = Φ₀ + Φ_α α`, N·m³/kg.
#[inline]
pub fn design_thrust_per_density<D: DualNum<Primitive = f64> + Copy>(
    p: &PropulsionParams,
    alpha: D,
) -> D {
    alpha * p.thrust_alpha_n_m3_per_kg_rad + p.thrust_base_n_m3_per_kg
}

/// Truth-model inlet `Φ_t(α, M) = Φ₀ (1 + a₁ α + a₂ α²)(1 + c (M − M_ref))`, N·m³/kg.
#[inline]
pub fn truth_thrust_per_density<D: DualNum<Primitive = f64> + Copy>(
    p: &PropulsionParams,
    t: &TruthParams,
    alpha: D,
    mach: D,
) -> D {
    let inlet = alpha * (alpha * t.inlet_alpha_sq + t.inlet_alpha) + 1.0;
    let mach_factor = (mach - t.inlet_mach_ref) * t.inlet_mach_slope + 1.0;
    inlet * mach_factor * p.thrust_base_n_m3_per_kg
}

/// Specific impulse `I_sp(M, η) = I₀ (1 + k_M (M − M_I)²)(e₀ + e₁ η)`, s.
#[inline]
pub fn specific_impulse_s<D: DualNum<Primitive = f64> + Copy>(
    t: &TruthParams,
    mach: D,
    eta: D,
) -> D {
    let dm = mach - t.isp_mach_ref;
    (dm * dm * t.isp_mach_sq + 1.0) * (eta * t.isp_eta_slope + t.isp_eta_offset) * t.isp_ref_s
}

/// Fuel mass flow `ṁ = −T / (g I_sp)`, kg/s (negative: mass decreases).
#[inline]
pub fn fuel_flow_kg_s<D: DualNum<Primitive = f64> + Copy>(
    thrust_n: D,
    isp_s: D,
    gravity_mps2: f64,
) -> D {
    -thrust_n / (isp_s * gravity_mps2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::VehicleParams;
    use num_dual::{first_derivative, Dual64};

    #[test]
    fn truth_inlet_slope_at_zero_matches_the_design_slope() {
        // docs/model.md §4.2, §10.2: Φ_t(α, M) = 3.9e5 (1 + 2.8205 α − 6 α²)(1 − 0.03 (M − 6)),
        // so at M = 6: Φ_t(0) = 3.9e5 and Φ_t'(0) = 3.9e5 · 2.8205 exactly (closed form), which
        // is the design slope Φ_α = 1.1e6 to the four decimals of a₁ = 1.1e6/3.9e5 = 2.820513…
        // (half a unit of the last digit: 5e-5 · 3.9e5 = 19.5 N·m³/kg).
        let p = VehicleParams::default_vehicle();
        let (phi, dphi) = first_derivative(
            |a: Dual64| truth_thrust_per_density(&p.propulsion, &p.truth, a, Dual64::from(6.0)),
            0.0,
        );
        assert_eq!(phi, 3.9e5);
        assert!((dphi - 3.9e5 * 2.8205).abs() < 1e-9 * dphi, "{dphi}");
        assert!((dphi - p.propulsion.thrust_alpha_n_m3_per_kg_rad).abs() < 19.5);
        // Off the reference Mach the inlet loses 3 % per Mach: Φ_t(0, 8) = 3.9e5 · 0.94.
        let phi8: f64 = truth_thrust_per_density(&p.propulsion, &p.truth, 0.0, 8.0);
        assert!((phi8 - 3.9e5 * 0.94).abs() < 1e-9 * phi8);
    }

    #[test]
    fn isp_at_reference_is_the_formula() {
        let p = VehicleParams::default_vehicle();
        // I_sp(6, 0.5) = 2600 · 1 · (1.1 − 0.1) = 2600 s; I_sp(8, 1) = 2600 · 0.84 · 0.9.
        assert!((specific_impulse_s(&p.truth, 6.0_f64, 0.5) - 2600.0).abs() < 1e-9);
        assert!((specific_impulse_s(&p.truth, 8.0_f64, 1.0) - 2600.0 * 0.84 * 0.9).abs() < 1e-9);
    }
}
