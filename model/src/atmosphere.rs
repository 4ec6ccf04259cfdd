//! Atmosphere, Mach number and the hypersonic similitude factor.
//!
//! * density `ρ(h) = exp(a − b h)` (eq. 1; a = 0.63, b = 1.54e-4 /m for the default),
//! * Mach number `M = V / a_s` (a_s = 300 m/s),
//! * similitude factor `S(V) = 1 / (s₀ + s₁ M)` (eq. 3), which multiplies the
//!   aerodynamic force coefficients but not the moment,
//! * dynamic pressure `q̄ = ½ ρ V²`.

use num_dual::DualNum;
use serde::{Deserialize, Serialize};

/// Atmosphere and gravity of the vehicle file's `[environment]` section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    /// `a` in `ρ(h) = exp(a − b h)` (default 0.63).
    pub density_log_offset: f64,
    /// `b` in `ρ(h) = exp(a − b h)`, 1/m (default 1.54e-4).
    pub density_decay_per_m: f64,
    /// Gravity `g`, m/s² (default 9.8, constant).
    pub gravity_mps2: f64,
    /// Speed of sound used for the Mach number, m/s (default 300).
    pub speed_of_sound_mps: f64,
    /// `s₀` in `S(V) = 1/(s₀ + s₁ M)` (default 0.3).
    pub similitude_offset: f64,
    /// `s₁` in `S(V) = 1/(s₀ + s₁ M)` (default 0.13).
    pub similitude_mach_slope: f64,
}

impl Environment {
    /// Air density `ρ(h) = exp(a − b h)`, kg/m³.
    #[inline]
    pub fn density<D: DualNum<Primitive = f64> + Copy>(&self, altitude_m: D) -> D {
        (altitude_m * (-self.density_decay_per_m) + self.density_log_offset).exp()
    }

    /// `∫_{h₀}^{h} ρ(s) ds = (ρ(h₀) − ρ(h)) / b`, kg/m², in closed form; `ρ₀ (h − h₀)` in a
    /// homogeneous atmosphere (b = 0).
    #[inline]
    pub fn density_integral<D: DualNum<Primitive = f64> + Copy>(&self, h0: D, h: D) -> D {
        if self.density_decay_per_m == 0.0 {
            return (h - h0) * self.density(h0);
        }
        (self.density(h0) - self.density(h)) / self.density_decay_per_m
    }

    /// The homogeneous atmosphere of the paper's (17)–(19): ρ(h) ≡ ρ(h₀) (b = 0,
    /// a = ln ρ(h₀)); gravity, speed of sound and similitude unchanged.
    pub fn homogeneous_at(&self, altitude_m: f64) -> Environment {
        Environment {
            density_log_offset: self.density(altitude_m).ln(),
            density_decay_per_m: 0.0,
            ..*self
        }
    }

    /// Mach number `M = V / a_s`.
    #[inline]
    pub fn mach<D: DualNum<Primitive = f64> + Copy>(&self, speed_mps: D) -> D {
        speed_mps / self.speed_of_sound_mps
    }

    /// Similitude factor `S(V) = 1 / (s₀ + s₁ V/a_s)`.
    #[inline]
    pub fn similitude<D: DualNum<Primitive = f64> + Copy>(&self, speed_mps: D) -> D {
        (self.mach(speed_mps) * self.similitude_mach_slope + self.similitude_offset).recip()
    }

    /// Dynamic pressure `q̄ = ½ ρ(h) V²`, Pa.
    #[inline]
    pub fn dynamic_pressure<D: DualNum<Primitive = f64> + Copy>(
        &self,
        altitude_m: D,
        speed_mps: D,
    ) -> D {
        self.density(altitude_m) * speed_mps * speed_mps * 0.5
    }

    /// Altitude at which the density equals `rho`, m: `h = (a − ln ρ)/b`.
    pub fn altitude_for_density(&self, rho: f64) -> f64 {
        (self.density_log_offset - rho.ln()) / self.density_decay_per_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::{first_derivative, Dual64};

    fn env() -> Environment {
        crate::VehicleParams::default_vehicle().environment
    }

    #[test]
    fn density_matches_equation_1() {
        // ρ(20 km) = exp(0.63 − 3.08) = exp(−2.45), by hand.
        let e = env();
        assert!((e.density(20_000.0_f64) - (-2.45f64).exp()).abs() < 1e-15);
        // Round trip h → ρ → h: the relative rounding of ρ (≈ 2e-16) becomes 2e-16/b ≈ 1.4e-12 m,
        // plus ulp(27 345) ≈ 4e-12 m.
        assert!((e.altitude_for_density(e.density(27_345.0_f64)) - 27_345.0).abs() < 1e-10);
    }

    #[test]
    fn density_integral_matches_quadrature() {
        // Independent check: composite Simpson rule of ρ over [h0, h]. Its truncation error,
        // (h − h0) Δh⁴ b⁴ ρ / 180 ≈ 2e-17 relative, is far below the rounding of the
        // 2000-term sum (≈ 1e-14 relative): bound 1e-13.
        let e = env();
        let (h0, h) = (21_000.0, 26_500.0);
        let n = 2000;
        let dh = (h - h0) / n as f64;
        let mut s = e.density::<f64>(h0) + e.density::<f64>(h);
        for i in 1..n {
            let w = if i % 2 == 1 { 4.0 } else { 2.0 };
            s += w * e.density::<f64>(h0 + i as f64 * dh);
        }
        let simpson = s * dh / 3.0;
        assert!((e.density_integral::<f64>(h0, h) - simpson).abs() < 1e-13 * simpson.abs());
    }

    #[test]
    fn the_homogeneous_atmosphere_has_the_reference_density_everywhere() {
        // ρ ≡ ρ(h₀): the density at any altitude, and ∫ρ = ρ₀ (h − h₀) (closed form).
        let e = env();
        let h0 = 24_000.0;
        let hom = e.homogeneous_at(h0);
        let rho0 = e.density::<f64>(h0);
        for h in [10_000.0, 24_000.0, 31_234.5] {
            assert!((hom.density::<f64>(h) - rho0).abs() <= 1e-15 * rho0);
        }
        let i = hom.density_integral::<f64>(h0, 25_500.0);
        assert!((i - rho0 * 1500.0).abs() <= 1e-12 * i);
    }

    #[test]
    fn similitude_derivative_is_exact() {
        // d S/dV = −s₁/a_s · S², closed form.
        let e = env();
        let v = 1800.0;
        let (s, ds) = first_derivative(|v: Dual64| e.similitude(v), v);
        let expected = -e.similitude_mach_slope / e.speed_of_sound_mps * s * s;
        assert!((ds - expected).abs() < 1e-16);
    }
}
