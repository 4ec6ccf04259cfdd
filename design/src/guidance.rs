//! Guidance (29)–(32): attitude and throttle commands that make Ẇ₀ ≤ 0 where unsaturated.
//!
//! ```text
//! θ_c = θ₀ − V ψ'(h − h₀) / (g ρ(h) φ(V)) − k_γ γ                       (32a)
//! θ_c ← γ + sat(θ_c − γ, α_min, α_max)                                   (32c)
//! X   = ρ₀ Λ(V) − g cos γ + V ψ_e'(g h + V²/2 − E₀)   (= ∂W₀/∂V)
//! η_c = η_bal − k_η m X / (ρ(h) Φ(α)),   η = sat(η_c, η_min, η_max)      (32b, 32c)
//! ```
//!
//! With model-error estimates ([`crate::law::TrimCorrection`], the integral law of
//! `docs/integral-law.md`) θ_c and η_c take their compensation (I3):
//!
//! ```text
//! θ_c ← θ_c − b̂  (before (32c))        η_c ← η_c − m d̂ / (ρ(h) Φ(α))
//! ```

use crate::law::{ControlLaw, LeverMode};
use crate::lyapunov::sat;
use crate::scalar::{certainly_above, certainly_below, sat_gain, GainScalar, Side, WithGains};
use nalgebra::SVector;
use num_dual::DualNum;
use waverider_model::plant::{GAMMA, H, Q, THETA, V};
use waverider_model::propulsion::design_thrust_per_density;
use waverider_model::{Plant, StateVector};

impl<G: GainScalar> ControlLaw<G> {
    /// Centre-of-mass state → D coordinates: `γ_D = γ + l_e q / V`.
    #[inline]
    pub fn to_feedback_coordinates<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x_cm: &StateVector<D>,
    ) -> StateVector<D> {
        let lever = match self.lever_mode {
            LeverMode::Reference => D::from(self.reference.lever_m),
            LeverMode::Speed => self.model.lever_closed_form(x_cm[V]),
        };
        SVector::from([
            x_cm[H],
            x_cm[V],
            x_cm[GAMMA] + lever * x_cm[Q] / x_cm[V],
            x_cm[THETA],
            x_cm[Q],
        ])
    }

    /// Attitude command θ_c (32a) with the AoA saturation (32c); the flag tells whether the
    /// saturation is active. `x` in D coordinates.
    #[inline]
    pub fn theta_c<D: WithGains<G>>(&self, x: &StateVector<D>) -> (D, bool) {
        let raw = self.theta_c_unsaturated(x);
        let alpha_c = raw - x[GAMMA];
        let (lo, hi) = self.limits.alpha_rad;
        let saturated = certainly_below(&alpha_c, lo) || certainly_above(&alpha_c, hi);
        (x[GAMMA] + sat(alpha_c, lo, hi), saturated)
    }

    /// Whether `x` (a box, for interval types) may contain a kink of θ_c: the AoA command
    /// `θ_c − γ_D` at a limit of (32c), or `|k_h (h − h₀)| = h̄` in ψ'. There θ̇_c, and with it
    /// q_c (37) and W₂ (38), *jump*, so Ẇ₂ < 0 on both sides does not prove that W₂
    /// decreases across. Always `false` for point types.
    pub fn theta_c_may_kink<D: WithGains<G>>(&self, x: &StateVector<D>) -> bool {
        if D::POINT {
            return false;
        }
        self.theta_c_switch_arguments(x)
            .iter()
            .any(|(v, (lo, hi))| v.side(*lo) == Side::Straddles || v.side(*hi) == Side::Straddles)
    }

    /// The arguments of θ_c's saturations with their switch points: the AoA command
    /// `θ_c − γ_D` of (32c) with the AoA limits, and `k_h (h − h₀)` of ψ' with `±h̄`. θ_c is
    /// smooth where each argument lies strictly between its two switch points (or beyond
    /// both); it has a kink where one equals a switch point. `x` in D coordinates.
    pub fn theta_c_switch_arguments<D: WithGains<G>>(
        &self,
        x: &StateVector<D>,
    ) -> [(D, (f64, f64)); 2] {
        let alpha_c = self.theta_c_unsaturated(x) - x[GAMMA];
        let dh = (x[H] - self.reference.altitude_m).mul_gain(self.gains.k_h);
        let h_bar = self.gains.h_bar.re();
        [(alpha_c, self.limits.alpha_rad), (dh, (-h_bar, h_bar))]
    }

    /// The attitude command (32a) before the AoA saturation (32c):
    /// `θ₀ − V ψ'(h − h₀) / (g ρ(h) φ(V)) − k_γ γ`. `x` in D coordinates.
    #[inline]
    pub fn theta_c_unsaturated<D: WithGains<G>>(&self, x: &StateVector<D>) -> D {
        let r = &self.reference;
        let k = &self.gains;
        let g = self.model.environment.gravity_mps2;
        let rho = self.model.environment.density(x[H]);
        let psi_prime = sat_gain((x[H] - r.altitude_m).mul_gain(k.k_h), k.h_bar);
        let paper = -x[V] * psi_prime / (rho * self.model.phi(x[V]) * g)
            - x[GAMMA].mul_gain(k.k_gamma)
            + r.theta0_rad;
        match &self.correction {
            // (I3): the attitude the corrected model needs for the same lift.
            Some(c) => paper - D::gain(c.attitude_rad),
            None => paper,
        }
    }

    /// Whether the altitude saturation ψ'(h − h₀) = sat(k_h (h − h₀), ±h̄) and the energy
    /// saturation ψ_e'(g h + V²/2 − E₀) = sat(k_e ΔE, ±Ē) are active at altitude `h` (m) and
    /// speed `v` (m/s) (strictly beyond their levels), by the gains' values.
    pub fn guidance_saturations(&self, h: f64, v: f64) -> (bool, bool) {
        let (k, r) = (self.gains.re(), &self.reference);
        let g = self.model.environment.gravity_mps2;
        let de = g * h + 0.5 * v * v - r.energy0;
        (
            ((h - r.altitude_m) * k.k_h).abs() > k.h_bar,
            (de * k.k_e).abs() > k.e_bar,
        )
    }

    /// `X = ∂W₀/∂V = ρ₀ Λ(V) − g cos γ + V ψ_e'(g h + V²/2 − E₀)`.
    #[inline]
    pub fn energy_gradient<D: WithGains<G>>(&self, x: &StateVector<D>) -> D {
        self.energy_gradient_at(x, self.model.phi(x[V]))
    }

    /// [`ControlLaw::energy_gradient`] with `φ(V)` already known.
    #[inline]
    pub fn energy_gradient_at<D: WithGains<G>>(&self, x: &StateVector<D>, phi: D) -> D {
        let r = &self.reference;
        let k = &self.gains;
        let g = self.model.environment.gravity_mps2;
        let de = x[H] * g + x[V] * x[V] * 0.5 - r.energy0;
        // ρ₀ Λ(V) with Λ = ᾱ₀ φ(V).
        phi * (r.alpha_bar0_rad * r.rho0) - x[GAMMA].cos() * g
            + x[V] * sat_gain(de.mul_gain(k.k_e), k.e_bar)
    }

    /// Throttle command before saturation (32b), with η_bal at the last elevator `delta_held`:
    /// `η_c = η_bal − k_η m X / (ρ Φ(α))`.
    #[inline]
    pub fn eta_c<D: WithGains<G>>(&self, x: &StateVector<D>, delta_held: D) -> D {
        let rho = self.model.environment.density(x[H]);
        self.eta_c_at(x, delta_held, rho, self.model.phi(x[V]))
    }

    /// [`ControlLaw::eta_c`] with `ρ(h)` and `φ(V)` already known.
    #[inline]
    pub fn eta_c_at<D: WithGains<G>>(
        &self,
        x: &StateVector<D>,
        delta_held: D,
        density: D,
        phi: D,
    ) -> D {
        let alpha = x[THETA] - x[GAMMA];
        let thrust_per_density = design_thrust_per_density(self.model.propulsion(), alpha);
        let paper = self.model.balancing_throttle(x[V], alpha, delta_held)
            - self
                .energy_gradient_at(x, phi)
                .mul_gain(self.gains.k_eta * self.model.mass_kg())
                / (density * thrust_per_density);
        match &self.correction {
            // (I3): e = −k_η X − d̂, so that the corrected model's e + d̂ = −k_η X.
            Some(c) => {
                paper
                    - D::gain(c.specific_force_mps2) * self.model.mass_kg()
                        / (density * thrust_per_density)
            }
            None => paper,
        }
    }
}
