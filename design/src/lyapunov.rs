//! Lyapunov functions (18), (22), (29), (35), (38), generic over the scalar, and their time
//! derivatives from one dual-number evaluation at `x + ε ẋ`.
//!
//! ```text
//! Λ(V)  = ᾱ₀ φ(V),   ρ₀ Λ(V₀) = g
//! W     = ρ₀ ∫_{V₀}^{V} (Λ(v) − Λ(V₀)) dv + g V (1 − cos γ)                       (18)
//! W_h   = W + g (Λ(V₀)/V₀) ∫_{h₀}^{h} (ρ₀ − ρ(s)) ds                                (22)
//! W₀    = W_h + ψ(h − h₀) + ψ_e(g h + V²/2 − E₀),  ψ(s) = ∫₀^s sat(k_h r, ±h̄) dr     (29)
//! W₁    = W₀ + (c_θ/2)(θ − θ_c)²                                                    (35)
//! W₂    = W₁ + (c_q/2)(q − q_c)²                                                    (38)
//! ```
//!
//! ∫Λ is Gauss–Legendre quadrature with nodes scaled to [V₀, V]; the density and saturation
//! integrals are closed forms. Units: m²/s³ (ρΛ is an acceleration, times a speed).

use crate::law::ControlLaw;
use crate::quadrature::gauss_legendre;
use crate::scalar::{
    abs_sound, certainly_above, certainly_below, sat_with, GainScalar, Piecewise, Side, WithGains,
};
use nalgebra::SVector;
use num_dual::{Dual, DualNum};
use serde::{Deserialize, Serialize};
use waverider_model::plant::{GAMMA, H, Q, THETA, V};
use waverider_model::{InputVector, StateVector};

/// `sat(r, lo, hi) = min(max(r, lo), hi)`, branching on the real part only (sound on
/// interval boxes: [`sat_with`]).
#[inline]
pub fn sat<D: DualNum<Primitive = f64> + Copy + Piecewise>(r: D, lo: f64, hi: f64) -> D {
    sat_with(r, lo, hi, || D::from(lo), || D::from(hi))
}

/// `∫₀^s sat(k r, −c, c) dr` in closed form: `k s²/2` where `|k s| ≤ c`, else `c|s| − c²/(2k)`.
/// The slope `k` and the level `c` are gains (of scalar `G`, `f64` by default).
#[inline]
///
/// The branch is decided on `k s` against `±c` (the `f64` comparison `|s k| <= c`); on an
/// interval box across `|k s| = c` the result is the hull of both forms (the function is
/// C¹ there).
pub fn saturated_integral<G: GainScalar, D: WithGains<G>>(s: D, k: G, c: G) -> D {
    let quadratic = || (s * s).mul_gain(k * 0.5);
    let linear = || abs_sound(s).mul_gain(c) - D::gain(c * c / (k * 2.0));
    if D::POINT {
        return if (s.re() * k.re()).abs() <= c.re() {
            quadratic()
        } else {
            linear()
        };
    }
    // The function is C¹ across |k s| = c (both forms have value c²/(2k) and slope ±c there),
    // so the hull of the two forms encloses its values and its derivatives, and a mean-value
    // form across the switch stays valid: the straddles inside (of the switch, and of |s| in
    // the linear form) are not reported.
    waverider_interval::joined_smoothly(|| {
        let ks = s.mul_gain(k);
        let c0 = c.re();
        let inside = !certainly_below(&ks, -c0) && matches!(ks.side(c0), Side::Below | Side::At);
        if inside {
            quadratic()
        } else if certainly_below(&ks, -c0) || certainly_above(&ks, c0) {
            linear()
        } else {
            quadratic().hull(&linear())
        }
    })
}

/// Offsets that a caller built a state from, and so knows exactly (see
/// [`ControlLaw::w2_along`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnownOffsets<D> {
    /// γ_D, rad.
    pub gamma_d_rad: D,
    /// θ − θ_c, rad.
    pub theta_error_rad: D,
    /// q − q_c, rad/s.
    pub q_error_rad_s: D,
}

/// Values of the Lyapunov functions and their time derivatives along a vector field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct LyapunovRates {
    /// W_h (22).
    pub w_h: f64,
    /// Ẇ_h.
    pub w_h_dot: f64,
    /// W₀ (29).
    pub w0: f64,
    /// Ẇ₀.
    pub w0_dot: f64,
    /// W₁ (35).
    pub w1: f64,
    /// Ẇ₁.
    pub w1_dot: f64,
    /// W₂ (38).
    pub w2: f64,
    /// Ẇ₂.
    pub w2_dot: f64,
}

impl<G: GainScalar> ControlLaw<G> {
    /// `Λ(V) = ᾱ₀ φ(V)`.
    #[inline]
    pub fn lambda<D: WithGains<G>>(&self, speed_mps: D) -> D {
        self.model.phi(speed_mps) * self.reference.alpha_bar0_rad
    }

    /// The phugoid function (18): `ρ₀ ∫_{V₀}^{V} (Λ(v) − Λ₀) dv + g V (1 − cos γ)`.
    pub fn w_phugoid<D: WithGains<G>>(&self, x: &StateVector<D>) -> D {
        let r = &self.reference;
        let g = self.model.environment.gravity_mps2;
        let v0 = D::from(r.speed_mps);
        let integral = gauss_legendre(v0, x[V], |v| self.lambda(v) - r.lambda0);
        integral * r.rho0 + x[V] * (-x[GAMMA].cos() + 1.0) * g
    }

    /// (22): `W_h = W + g (Λ₀/V₀) ∫_{h₀}^{h} (ρ₀ − ρ(s)) ds` (closed-form density integral).
    pub fn w_h<D: WithGains<G>>(&self, x: &StateVector<D>) -> D {
        let r = &self.reference;
        let env = &self.model.environment;
        let h0 = D::from(r.altitude_m);
        let alt = (x[H] - h0) * r.rho0 - env.density_integral(h0, x[H]);
        self.w_phugoid(x) + alt * (env.gravity_mps2 * r.lambda0 / r.speed_mps)
    }

    /// (29): `W₀ = W_h + ψ(h − h₀) + ψ_e(g h + V²/2 − E₀)`.
    pub fn w0<D: WithGains<G>>(&self, x: &StateVector<D>) -> D {
        let r = &self.reference;
        let k = &self.gains;
        let g = self.model.environment.gravity_mps2;
        let de = x[H] * g + x[V] * x[V] * 0.5 - r.energy0;
        self.w_h(x)
            + saturated_integral(x[H] - r.altitude_m, k.k_h, k.h_bar)
            + saturated_integral(de, k.k_e, k.e_bar)
    }

    /// (35): `W₁ = W₀ + (c_θ/2)(θ − θ_c)²`.
    pub fn w1<D: WithGains<G>>(&self, x: &StateVector<D>) -> D {
        let e = x[THETA] - self.theta_c(x).0;
        self.w0(x) + (e * e).mul_gain(self.gains.c_theta * 0.5)
    }

    /// The cross term `C = k_h (h − h₀) V₀ sin γ_D` (m²/s⁴) of the strict function
    /// `W_τ = W₂ + τ C` (τ in s; `C ≈ ψ'(h − h₀) ḣ` inside the altitude saturation).
    ///
    /// Why: along the feedback form (15) Ẇ₂ is only negative *semi*definite: it vanishes on
    /// the curve `γ_D = 0, X = 0, θ = θ_c, q = q_c` at every altitude (the convergence of h is
    /// LaSalle's argument, not strict decrease). On that curve
    /// `Ċ = k_h (h − h₀) V₀ γ̇_D` with `V γ̇_D = (ρ(h) − ρ₀) Λ(V) − V ψ_e' − V ψ'/g`, which has
    /// the sign of `−(h − h₀)`: a small τ > 0 makes the decrease strict there, at the price
    /// of the indefinite terms `τ k_h V₀ (V sin² γ_D + (h − h₀) (γ̇_D − γ̇_D|curve))` elsewhere,
    /// which the certificate has to dominate.
    pub fn strict_cross_term<D: WithGains<G>>(&self, x: &StateVector<D>) -> D {
        let r = &self.reference;
        (x[H] - r.altitude_m).mul_gain(self.gains.k_h) * x[GAMMA].sin() * r.speed_mps
    }

    /// (38): `W₂ = W₁ + (c_q/2)(q − q_c)²`; q_c contains θ̇_c along the feedback form with the
    /// inputs `u` held.
    pub fn w2<D: WithGains<G>>(&self, x: &StateVector<D>, u: &InputVector<D>) -> D
    where
        Dual<D>: WithGains<G>,
    {
        let vc = self.virtual_controls(x, u);
        let e = x[THETA] - vc.theta_c;
        let eq = x[Q] - vc.q_c;
        self.w0(x)
            + (e * e).mul_gain(self.gains.c_theta * 0.5)
            + (eq * eq).mul_gain(self.gains.c_q * 0.5)
    }
}

impl ControlLaw {
    /// Values and time derivatives of W_h, W₀, W₁, W₂ at the centre-of-mass state `x_cm`
    /// moving with `ẋ_cm` (any vector field: the simulated plant, the controller's model, …),
    /// inputs `u` held. One evaluation with `Dual64` at `x_cm + ε ẋ_cm`, through the change to
    /// D coordinates: no hand-derived Ẇ.
    pub fn lyapunov_along(
        &self,
        x_cm: &StateVector<f64>,
        xdot_cm: &StateVector<f64>,
        u: &InputVector<f64>,
    ) -> LyapunovRates {
        let xd: StateVector<Dual<f64>> = SVector::from_fn(|i, _| Dual::new(x_cm[i], xdot_cm[i]));
        self.lyapunov_rates_at(&self.to_feedback_coordinates(&xd), u)
    }

    /// W_h, W₀, W₁, W₂ and their time derivatives along the feedback form (15) — the vector
    /// field the paper's proof assumes — at the D-coordinate state of `x_cm`, inputs `u` held:
    /// one `Dual64` evaluation at `x_D + ε f(x_D, u)`.
    pub fn lyapunov_along_feedback_form(
        &self,
        x_cm: &StateVector<f64>,
        u: &InputVector<f64>,
    ) -> LyapunovRates {
        let x = self.to_feedback_coordinates(x_cm);
        let terms = self.model.feedback_form_terms(&x, u);
        // The corrected model's feedback form (I1) when the law has estimates.
        let f = self.corrected_flow(terms.xdot, &x, terms.density, terms.phi);
        let xd: StateVector<Dual<f64>> = SVector::from_fn(|i, _| Dual::new(x[i], f[i]));
        self.lyapunov_rates_at(&xd, u)
    }

    /// `(W_τ, Ẇ_τ)` with `W_τ = W₂ + τ C` ([`Self::strict_cross_term`]; `τ = 0` is the paper's
    /// W₂) at the centre-of-mass state `x_cm` moving with `ẋ_cm`, inputs `u` held, generic
    /// over the scalar: the same evaluation as [`Self::lyapunov_along`] (one dual number
    /// through the change to D coordinates), on intervals for the certificate.
    ///
    /// `known`: the D-coordinate flight-path angle and the errors `θ − θ_c`, `q − q_c` of
    /// `x_cm` when the caller built the state from them (and so knows them exactly). They
    /// replace the recomputed values, whose interval enclosures would carry the widths of
    /// the lever term, θ_c and q_c twice (once in the state, once subtracted); their time
    /// derivatives are computed as without them. With them, W₂'s value is
    /// `W₀(h, V, γ_D) + (c_θ/2) e_θ² + (c_q/2) e_q² (+ τ C)`: no saturation of the law
    /// enters it.
    pub fn w2_along<D: WithGains<f64>>(
        &self,
        x_cm: &StateVector<D>,
        xdot_cm: &StateVector<D>,
        u: &InputVector<D>,
        cross_time_s: f64,
        known: Option<&KnownOffsets<D>>,
    ) -> (D, D)
    where
        Dual<D>: WithGains<f64>,
        Dual<Dual<D>>: WithGains<f64>,
    {
        let xd: StateVector<Dual<D>> = SVector::from_fn(|i, _| Dual::new(x_cm[i], xdot_cm[i]));
        let mut x = self.to_feedback_coordinates(&xd);
        let ud = u.map(Dual::from_re);
        let with = |e: Dual<D>, value: Option<D>| match value {
            Some(v) => Dual::new(v, e.eps),
            None => e,
        };
        x[GAMMA] = with(x[GAMMA], known.map(|k| k.gamma_d_rad));
        let e_theta = known.map(|k| k.theta_error_rad);
        let vc = self.virtual_controls_with(&x, &ud, |e| with(e, e_theta));
        let e = with(x[THETA] - vc.theta_c, e_theta);
        let eq = with(x[Q] - vc.q_c, known.map(|k| k.q_error_rad_s));
        let w2 =
            self.w0(&x) + e * e * (0.5 * self.gains.c_theta) + eq * eq * (0.5 * self.gains.c_q);
        let w = if cross_time_s == 0.0 {
            w2
        } else {
            w2 + self.strict_cross_term(&x) * cross_time_s
        };
        (w.re, w.eps)
    }

    /// The value of [`Self::w2_along`] with `known` offsets, without its time derivative:
    /// `W_τ = W₀(h, V, γ_D) + (c_θ/2) e_θ² + (c_q/2) e_q² + τ C(h, γ_D)` at the D-coordinate
    /// altitude h (m), speed V (m/s) and flight-path angle γ_D (rad), with the errors
    /// `e_θ = θ − θ_c` (rad) and `e_q = q − q_c` (rad/s) given. No input and no Lie derivative
    /// enters it (the inputs only move θ_c and q_c, which the errors already measure from),
    /// so it encloses W on a box of offsets far more cheaply than [`Self::w2_along`]: what
    /// the certificate's re-check of the leaves outside the shell uses. Same operations as
    /// [`Self::w2_along`]'s value, so the `f64` result is the same to the bit.
    pub fn w_tau_at_errors<D: WithGains<f64>>(
        &self,
        d_coordinates: [D; 3],
        e_theta_rad: D,
        e_q_rad_s: D,
        cross_time_s: f64,
    ) -> D {
        let [h, v, gamma_d] = d_coordinates;
        let zero = D::zero();
        let x = StateVector::from([h, v, gamma_d, zero, zero]);
        let w2 = self.w0(&x)
            + e_theta_rad * e_theta_rad * (0.5 * self.gains.c_theta)
            + e_q_rad_s * e_q_rad_s * (0.5 * self.gains.c_q);
        if cross_time_s == 0.0 {
            w2
        } else {
            w2 + self.strict_cross_term(&x) * cross_time_s
        }
    }

    /// `[W_h, W₀, W₁, W₂]` at a dual D-coordinate state `x = x_D + ε ẋ_D`, inputs `u` held.
    fn lyapunov_duals<D: WithGains<f64>>(
        &self,
        x: &StateVector<Dual<D>>,
        u: &InputVector<D>,
    ) -> [Dual<D>; 4]
    where
        Dual<D>: WithGains<f64>,
        Dual<Dual<D>>: WithGains<f64>,
    {
        let ud = u.map(Dual::from_re);
        let w_h = self.w_h(x);
        let w0 = self.w0(x);
        let vc = self.virtual_controls(x, &ud);
        let e = x[THETA] - vc.theta_c;
        let eq = x[Q] - vc.q_c;
        let w1 = w0 + e * e * (0.5 * self.gains.c_theta);
        let w2 = w1 + eq * eq * (0.5 * self.gains.c_q);
        [w_h, w0, w1, w2]
    }

    /// The functions at a dual D-coordinate state `x = x_D + ε ẋ_D`.
    fn lyapunov_rates_at(&self, x: &StateVector<Dual<f64>>, u: &InputVector<f64>) -> LyapunovRates {
        let [w_h, w0, w1, w2] = self.lyapunov_duals(x, u);
        LyapunovRates {
            w_h: w_h.re,
            w_h_dot: w_h.eps,
            w0: w0.re,
            w0_dot: w0.eps,
            w1: w1.re,
            w1_dot: w1.eps,
            w2: w2.re,
            w2_dot: w2.eps,
        }
    }
}
