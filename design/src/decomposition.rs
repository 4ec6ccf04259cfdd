//! The time derivatives of W₀, W₁, W₂ along the feedback form (15), split into the terms of
//! the paper's proof: what each saturation, the heterogeneous atmosphere and the held inputs
//! cost, beside the definite terms that make the certificate.
//!
//! At a state x (D coordinates, γ ≡ γ_D), with the inputs `u_held` that the law held inside its
//! Lie derivatives and in η_bal (the previous step's) and the inputs `u` it applied, along
//! f = (15) at `u`:
//!
//! ```text
//! Ẇ₀ = phugoid + flight-path damping + atmosphere + α-saturation + attitude lag
//!      + throttle + η-saturation + throttle hold
//! Ẇ₁ = Ẇ₀ − attitude lag + attitude + pitch saturation + pitch-rate lag
//! Ẇ₂ = Ẇ₁ − pitch-rate lag + pitch rate + δ-saturation + pitch-rate hold
//!
//! phugoid              = −g ρ(h) φ(V) γ sin γ                                  ≤ 0   (23)
//! flight-path damping  = −k_γ g ρ φ γ sin γ                                   ≤ 0   (31), (32a)
//! atmosphere           =  g sin γ (ρ(h) − ρ₀)(Λ(V) − Λ₀ V/V₀)                        (23)
//! α-saturation         =  g ρ φ sin γ (θ_c − θ_c,raw)      θ_c,raw: (32a) before (32c)
//! attitude lag         =  g ρ φ sin γ (θ − θ_c)            (cancelled in Ẇ₁ by q_c (37))
//! throttle             = −k_η X²                                              ≤ 0   (32b)
//! η-saturation         =  (ρ Φ(α)/m)(η − η_c) X
//! throttle hold        =  (ρ Φ(α)/m)(η_bal(δ_held) − η_bal(δ)) X
//! attitude             = −c_θ k_θ (θ − θ_c)²                                  ≤ 0   (36)
//! pitch saturation     =  c_θ (θ − θ_c)(k_θ(θ − θ_c) − sat(k_θ(θ − θ_c), ±q̄))   ≥ 0
//! pitch-rate lag       =  c_θ (θ − θ_c)(q − q_c)           (cancelled in Ẇ₂ by δ (40))
//! pitch rate           = −c_q k_q (q − q_c)²                                  ≤ 0   (39)
//! δ-saturation         =  c_q (q − q_c)(q̇ − q̇_des)        q̇ at the applied δ
//! pitch-rate hold      =  c_q (q − q_c)((q̇_c,held − q̇_c) − k_q (q_c − q_c,held))
//! ```
//!
//! with X = ∂W₀/∂V, e = (ρΦ/m)(η − η_bal), and q_c, q̇_c the virtual control and its Lie
//! derivative at the applied inputs (those of W₂'s definition along the flow), q_c,held and
//! q̇_c,held those the law computed with `u_held`. Each saturation term is the gap between
//! the saturated and the unsaturated form of its own equation, so that the definite terms
//! are written unsaturated: a saturation term is what Ẇ gains because that saturation is
//! active. The two hold terms vanish when the inputs do not change between steps (the
//! law's choice of holding them inside the Lie derivatives removes an algebraic loop).
//!
//! Derivation: Ẇ₀ = ∇W₀·f expands into (23) + sin γ (V ψ' + g ρ φ (θ − θ₀)) + e X (31);
//! θ = θ_c,raw + (θ_c − θ_c,raw) + (θ − θ_c) and (32a) turn the middle bracket into the
//! flight-path damping, the α-saturation and the attitude lag; η = η_c + (η − η_c) with
//! (32b) turns e X into the throttle, η-saturation and throttle-hold terms. The others follow
//! from W₁, W₂ (35), (38) with (37) and q̇ = q̇_des + (q̇ − q̇_des) from (40).
//!
//! The sums are independent of the dual-number Ẇ along (15) ([`ControlLaw::decompose`]
//! returns both): their difference, the `residual`, is round-off.

use crate::law::ControlLaw;
use crate::lyapunov::{sat, LyapunovRates};
use serde::{Deserialize, Serialize};
use waverider_model::plant::{DELTA, ETA, GAMMA, H, Q, THETA, V};
use waverider_model::propulsion::design_thrust_per_density;
use waverider_model::{InputVector, Plant, StateVector};

/// One of the three Lyapunov functions of the law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LyapunovFunction {
    /// W₀ (29), guidance.
    W0,
    /// W₁ (35), with the attitude error.
    W1,
    /// W₂ (38), with the pitch-rate error.
    W2,
}

impl LyapunovFunction {
    /// W₀, W₁, W₂.
    pub const ALL: [LyapunovFunction; 3] = [
        LyapunovFunction::W0,
        LyapunovFunction::W1,
        LyapunovFunction::W2,
    ];

    /// `w0`, `w1`, `w2`.
    pub fn name(self) -> &'static str {
        match self {
            LyapunovFunction::W0 => "w0",
            LyapunovFunction::W1 => "w1",
            LyapunovFunction::W2 => "w2",
        }
    }

    /// Index 0, 1, 2.
    pub fn index(self) -> usize {
        self as usize
    }

    /// Value of this function in `r`.
    pub fn value(self, r: &LyapunovRates) -> f64 {
        [r.w0, r.w1, r.w2][self.index()]
    }

    /// Time derivative of this function in `r`.
    pub fn rate(self, r: &LyapunovRates) -> f64 {
        [r.w0_dot, r.w1_dot, r.w2_dot][self.index()]
    }
}

/// A term of the decomposition (see the module documentation for its formula).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Term {
    /// `−g ρ φ γ sin γ ≤ 0` (23).
    Phugoid,
    /// `−k_γ g ρ φ γ sin γ ≤ 0` (31), (32a).
    FlightPathDamping,
    /// `g sin γ (ρ − ρ₀)(Λ(V) − Λ₀ V/V₀)` (23), indefinite.
    Atmosphere,
    /// `g ρ φ sin γ (θ_c − θ_c,raw)`: the AoA bound (32c) on θ_c.
    AlphaSaturation,
    /// `g ρ φ sin γ (θ − θ_c)`: W₀'s cross term, cancelled in W₁.
    AttitudeLag,
    /// `−k_η X² ≤ 0` (32b).
    Throttle,
    /// `(ρΦ/m)(η − η_c) X`: the throttle limits (32c).
    EtaSaturation,
    /// `(ρΦ/m)(η_bal(δ_held) − η_bal(δ)) X`: η_bal at the previous elevator.
    ThrottleHold,
    /// `−c_θ k_θ (θ − θ_c)² ≤ 0` (36).
    Attitude,
    /// `c_θ (θ − θ_c)(k_θ(θ − θ_c) − sat(k_θ(θ − θ_c), ±q̄)) ≥ 0`: the q̄ saturation of (37).
    PitchSaturation,
    /// `c_θ (θ − θ_c)(q − q_c)`: W₁'s cross term, cancelled in W₂.
    PitchRateLag,
    /// `−c_q k_q (q − q_c)² ≤ 0` (39).
    PitchRate,
    /// `c_q (q − q_c)(q̇ − q̇_des)`: the elevator limits (40).
    DeltaSaturation,
    /// `c_q (q − q_c)((q̇_c,held − q̇_c) − k_q (q_c − q_c,held))`: q_c and q̇_c at the
    /// previous inputs.
    PitchRateHold,
}

/// Number of [`Term`]s.
pub const N_TERMS: usize = 14;

impl Term {
    /// Every term, in the order of [`LyapunovTerms::values`].
    pub const ALL: [Term; N_TERMS] = [
        Term::Phugoid,
        Term::FlightPathDamping,
        Term::Atmosphere,
        Term::AlphaSaturation,
        Term::AttitudeLag,
        Term::Throttle,
        Term::EtaSaturation,
        Term::ThrottleHold,
        Term::Attitude,
        Term::PitchSaturation,
        Term::PitchRateLag,
        Term::PitchRate,
        Term::DeltaSaturation,
        Term::PitchRateHold,
    ];

    /// Kebab-case name (`phugoid`, `eta-saturation`, …), as in files.
    pub fn name(self) -> &'static str {
        match self {
            Term::Phugoid => "phugoid",
            Term::FlightPathDamping => "flight-path-damping",
            Term::Atmosphere => "atmosphere",
            Term::AlphaSaturation => "alpha-saturation",
            Term::AttitudeLag => "attitude-lag",
            Term::Throttle => "throttle",
            Term::EtaSaturation => "eta-saturation",
            Term::ThrottleHold => "throttle-hold",
            Term::Attitude => "attitude",
            Term::PitchSaturation => "pitch-saturation",
            Term::PitchRateLag => "pitch-rate-lag",
            Term::PitchRate => "pitch-rate",
            Term::DeltaSaturation => "delta-saturation",
            Term::PitchRateHold => "pitch-rate-hold",
        }
    }

    /// The term is ≤ 0 everywhere (the certificate's terms).
    pub fn definite(self) -> bool {
        matches!(
            self,
            Term::Phugoid
                | Term::FlightPathDamping
                | Term::Throttle
                | Term::Attitude
                | Term::PitchRate
        )
    }

    /// The term enters the time derivative of `f`.
    pub fn enters(self, f: LyapunovFunction) -> bool {
        use LyapunovFunction::*;
        match self {
            Term::AttitudeLag => f == W0,
            Term::Attitude | Term::PitchSaturation => f != W0,
            Term::PitchRateLag => f == W1,
            Term::PitchRate | Term::DeltaSaturation | Term::PitchRateHold => f == W2,
            _ => true,
        }
    }
}

/// The terms of Ẇ₀, Ẇ₁, Ẇ₂ along the feedback form at one state, in the order of
/// [`Term::ALL`]; units of W per second (m²/s³ · 1/s).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LyapunovTerms {
    /// One value per [`Term`].
    pub values: [f64; N_TERMS],
}

impl LyapunovTerms {
    /// The value of `term`.
    #[inline]
    pub fn get(&self, term: Term) -> f64 {
        self.values[term as usize]
    }

    /// The sum of the terms that enter Ẇ of `f`.
    pub fn rate(&self, f: LyapunovFunction) -> f64 {
        Term::ALL
            .iter()
            .filter(|t| t.enters(f))
            .map(|&t| self.get(t))
            .sum()
    }
}

/// The decomposition at one state: the dual-number Ẇ along the feedback form (15) and its
/// terms.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LyapunovDecomposition {
    /// W and Ẇ along (15) at the applied inputs, one dual evaluation.
    pub feedback_form: LyapunovRates,
    /// The terms, from the formulas of the module documentation.
    pub terms: LyapunovTerms,
}

impl LyapunovDecomposition {
    /// `Ẇ (dual number) − Σ terms` for `f`: round-off when the decomposition is complete.
    pub fn residual(&self, f: LyapunovFunction) -> f64 {
        f.rate(&self.feedback_form) - self.terms.rate(f)
    }
}

impl ControlLaw {
    /// Ẇ₀, Ẇ₁, Ẇ₂ along the feedback form (15) at the centre-of-mass state `x_cm` and their
    /// terms (module documentation), for the inputs `u_held` the law held in its computation
    /// (the previous step's) and `u` it applied.
    pub fn decompose(
        &self,
        x_cm: &StateVector<f64>,
        u_held: &InputVector<f64>,
        u: &InputVector<f64>,
    ) -> LyapunovDecomposition {
        let law = self.control(x_cm, u_held);
        let flow = self.control(x_cm, u);
        let x = self.to_feedback_coordinates(x_cm);
        let m = &self.model;
        let k = &self.gains;
        let r = &self.reference;
        let g = m.environment.gravity_mps2;
        let (h, speed, gamma, theta, q) = (x[H], x[V], x[GAMMA], x[THETA], x[Q]);
        let rho = m.environment.density(h);
        let phi = m.phi(speed);
        let sin_gamma = gamma.sin();
        let alpha = theta - gamma;
        let mass = m.mass_kg();
        let thrust_per_mass = rho * design_thrust_per_density(m.propulsion(), alpha) / mass;
        let x_gradient = self.energy_gradient_at(&x, phi);
        let lift_gain = g * rho * phi * sin_gamma;

        let theta_c = law.theta_c_rad;
        let theta_c_raw = self.theta_c_unsaturated(&x);
        let e_theta = theta - theta_c;
        let e_q = q - flow.q_c_rad_s;
        let e_q_held = q - law.q_c_rad_s;
        let q_dot_des = law.q_c_dot_rad_s2 - (k.c_theta / k.c_q) * e_theta - k.k_q_per_s * e_q_held;
        // q̇ of the corrected model (I1): the model's plus r̂ (the paper's law: the model's).
        let q_dot = {
            let terms = m.feedback_form_terms(&x, u);
            self.corrected_flow(terms.xdot, &x, terms.density, terms.phi)[Q]
        };
        let pitch = k.k_theta_per_s * e_theta;
        let lambda = r.alpha_bar0_rad * phi;

        let mut values = [0.0; N_TERMS];
        let mut set = |t: Term, v: f64| values[t as usize] = v;
        set(Term::Phugoid, -g * rho * phi * gamma * sin_gamma);
        set(
            Term::FlightPathDamping,
            -k.k_gamma * g * rho * phi * gamma * sin_gamma,
        );
        set(
            Term::Atmosphere,
            g * sin_gamma * (rho - r.rho0) * (lambda - r.lambda0 * speed / r.speed_mps),
        );
        set(Term::AlphaSaturation, lift_gain * (theta_c - theta_c_raw));
        set(Term::AttitudeLag, lift_gain * e_theta);
        set(Term::Throttle, -k.k_eta * x_gradient * x_gradient);
        set(
            Term::EtaSaturation,
            thrust_per_mass * (u[ETA] - law.eta_command) * x_gradient,
        );
        set(
            Term::ThrottleHold,
            thrust_per_mass
                * (m.balancing_throttle(speed, alpha, u_held[DELTA])
                    - m.balancing_throttle(speed, alpha, u[DELTA]))
                * x_gradient,
        );
        set(
            Term::Attitude,
            -k.c_theta * k.k_theta_per_s * e_theta * e_theta,
        );
        set(
            Term::PitchSaturation,
            k.c_theta * e_theta * (pitch - sat(pitch, -self.q_bar_rad_s, self.q_bar_rad_s)),
        );
        set(Term::PitchRateLag, k.c_theta * e_theta * e_q);
        set(Term::PitchRate, -k.c_q * k.k_q_per_s * e_q * e_q);
        set(Term::DeltaSaturation, k.c_q * e_q * (q_dot - q_dot_des));
        set(
            Term::PitchRateHold,
            k.c_q
                * e_q
                * ((law.q_c_dot_rad_s2 - flow.q_c_dot_rad_s2)
                    - k.k_q_per_s * (flow.q_c_rad_s - law.q_c_rad_s)),
        );
        LyapunovDecomposition {
            feedback_form: self.lyapunov_along_feedback_form(x_cm, u),
            terms: LyapunovTerms { values },
        }
    }
}
