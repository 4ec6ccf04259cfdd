//! The integral law: the paper's guidance and backstepping with estimates of the model
//! error that remove the asymptotic errors (the paper's open problem (iii)).
//!
//! Derivation, with the equation numbers cited here: `docs/integral-law.md`.
//!
//! ```text
//! corrected model (I1)   V γ̇_D = ρ φ (θ − α_L0 + b̂) − g cos γ_D      V̇ = e − g sin γ_D + d̂
//!                        q̇ = q̇_model(δ) + r̂
//! compensation   (I3)    θ_c = (32a) − b̂  (then (32c))               η_c = (32b) − m d̂ / (ρ Φ(α))
//!                        δ = (40) with q̇_des − r̂
//! extended function (I4) W_I = W₂ + (c_b/2)(b̂ − b)² + (c_d/2)(d̂ − d)² + (c_r/2)(r̂ − r)²
//! updates        (I5)    ḃ̂ = (ρ φ / V) ∂W₂/∂γ_D / c_b + a_h / T_I,   a_h = V ψ'(h − h₀) / (g ρ φ)
//!                        ḋ̂ = ∂W₂/∂V / c_d        ṙ̂ = ∂W₂/∂q / c_r
//! projection     (I6)    |b̂| ≤ b̄,  |d̂| ≤ d̄,  |r̂| ≤ r̄
//! anti-windup    (I7)    ḃ̂ = 0 while θ_c is AoA-bounded (32c), k_θ(θ − θ_c) at ±q̄ (37),
//!                        δ at a limit (40) or ψ' saturated; ḋ̂ = 0 while η is at the
//!                        limit the update pushes it to, or ψ_e' saturated; ṙ̂ = 0 while δ
//!                        is at a limit
//! ```
//!
//! The gradient parts of (I5) cancel, in Ẇ_I, the terms the unknown constant errors
//! (b, d, r) add to Ẇ₀ (31) and Ẇ₂ (39); the integral part `a_h / T_I` leaves the one new indefinite term
//! `c_b (b̂ − b) a_h / T_I`, which vanishes at h = h₀. At a rest point of (I5) with γ_D = 0
//! `a_h = 0` (so h = h₀), X = 0 (so V = V₀) and q = q_c (so θ = θ_c): zero steady error
//! whatever the constant errors, which the paper's law cannot give (at its rest point ψ'(h − h₀) and
//! X balance the model error).
//!
//! The estimates are the law's own states: they are held inside the Lie derivatives of the
//! control instant (like the inputs, [choice]) and advanced once per hold interval by
//! forward Euler with the projection (I6) ([`FlightLaw::advance`]).

use crate::backstepping::ControlOutput;
use crate::error::DesignError;
use crate::flight_law::FlightLaw;
use crate::law::{ControlLaw, Reference, TrimCorrection};
use crate::scalar::{sat_gain, GainScalar, WithGains};
use num_dual::Dual;
use serde::{Deserialize, Serialize};
use waverider_model::plant::{GAMMA, H, Q, V};
use waverider_model::{InputLimits, InputVector, StateVector};

/// The gains and bounds of the integral law's estimates (the `[integral]` table of a
/// gains file).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegralGains<G = f64> {
    /// T_I: integral time of the altitude term of (32a) in the update of b̂ (I5), s
    /// (default 30). Smaller is faster and less damped.
    pub t_integral_s: G,
    /// c_b: weight of (b̂ − b)² in W_I (I4), in the units of c_θ (default 1e5). The
    /// gradient part of ḃ̂ (I5) is `g ρ φ sin γ_D / c_b`.
    pub c_attitude: G,
    /// c_d: weight of (d̂ − d)² in W_I (I4), s (default 50): ḋ̂ = X / c_d (I5).
    pub c_specific_force_s: G,
    /// b̄: bound of the attitude-offset estimate |b̂| (I6), deg (default 6).
    pub attitude_bound_deg: G,
    /// d̄: bound of the specific-force estimate |d̂| (I6), m/s² (default 5).
    pub specific_force_bound_mps2: G,
    /// c_r: weight of (r̂ − r)² in W_I (I4), s² times the units of c_q (default 1000):
    /// ṙ̂ = ∂W₂/∂q / c_r = c_q (q − q_c) / c_r (I5), q_c at the applied inputs.
    pub c_pitch_s2: G,
    /// r̄: bound of the pitch-acceleration estimate |r̂| (I6), deg/s² (default 300).
    pub pitch_acceleration_bound_deg_s2: G,
    /// Δ_E: the energy band of the climb governor (I10), m (default 200). A climb to the
    /// reference altitude is deferred while the vehicle's energy is short of the
    /// reference's by more than g·Δ_E: the altitude the law steers to is
    /// `h_g = h₀ − max(0, (E₀ − E)/g − Δ_E)`, no lower than where the reference was set.
    /// Within the band the governor does nothing (the law near its reference is the one of
    /// (I3)–(I7)); a band larger than any energy deficit switches it off.
    pub energy_band_m: G,
}

/// The names of the integral law's gains, in file order.
pub const INTEGRAL_GAIN_NAMES: [&str; 8] = [
    "t_integral_s",
    "c_attitude",
    "c_specific_force_s",
    "attitude_bound_deg",
    "specific_force_bound_mps2",
    "c_pitch_s2",
    "pitch_acceleration_bound_deg_s2",
    "energy_band_m",
];

impl Default for IntegralGains {
    fn default() -> Self {
        IntegralGains {
            t_integral_s: 30.0,
            c_attitude: 1e5,
            c_specific_force_s: 50.0,
            attitude_bound_deg: 6.0,
            specific_force_bound_mps2: 5.0,
            c_pitch_s2: 1000.0,
            pitch_acceleration_bound_deg_s2: 300.0,
            energy_band_m: 200.0,
        }
    }
}

impl<G: Copy> IntegralGains<G> {
    /// Every gain through `f(name, value)` (to seed dual-number directions, as
    /// [`crate::Gains::map`]).
    pub fn map<H>(&self, mut f: impl FnMut(&'static str, G) -> H) -> IntegralGains<H> {
        IntegralGains {
            t_integral_s: f("t_integral_s", self.t_integral_s),
            c_attitude: f("c_attitude", self.c_attitude),
            c_specific_force_s: f("c_specific_force_s", self.c_specific_force_s),
            attitude_bound_deg: f("attitude_bound_deg", self.attitude_bound_deg),
            specific_force_bound_mps2: f(
                "specific_force_bound_mps2",
                self.specific_force_bound_mps2,
            ),
            c_pitch_s2: f("c_pitch_s2", self.c_pitch_s2),
            pitch_acceleration_bound_deg_s2: f(
                "pitch_acceleration_bound_deg_s2",
                self.pitch_acceleration_bound_deg_s2,
            ),
            energy_band_m: f("energy_band_m", self.energy_band_m),
        }
    }
}

impl<G: GainScalar> IntegralGains<G> {
    /// The values (real parts).
    pub fn re(&self) -> IntegralGains<f64> {
        self.map(|_, g| g.re())
    }
}

impl IntegralGains {
    /// Every gain must be finite and positive: a non-positive time or weight reverses or
    /// stops the update (I5), and a non-positive bound (I6) excludes the nominal model
    /// (b = d = 0) from the estimates' range.
    pub fn validate(&self) -> Result<(), DesignError> {
        let mut fields = Vec::with_capacity(INTEGRAL_GAIN_NAMES.len());
        let _ = self.map(|name, v| fields.push((name, v)));
        for (name, v) in fields {
            if !(v.is_finite() && v > 0.0) {
                let reason = if name == "energy_band_m" {
                    "the climb governor's energy band must be finite and positive (a band larger than any energy deficit switches the governor off)"
                } else if name.contains("bound") {
                    "the estimate's bound must be finite and positive (a bound ≤ 0 excludes the nominal model, estimate 0)"
                } else {
                    "adaptation times and weights must be finite and positive"
                };
                return Err(DesignError::InvalidSetting {
                    name: format!("integral.{name}"),
                    value: v,
                    reason: reason.into(),
                });
            }
        }
        Ok(())
    }
}

/// Why an estimate did not move over the last interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct EstimateHold {
    /// b̂ held by the anti-windup (I7).
    pub attitude_frozen: bool,
    /// d̂ held by the anti-windup (I7).
    pub specific_force_frozen: bool,
    /// b̂ at its bound (I6).
    pub attitude_at_bound: bool,
    /// d̂ at its bound (I6).
    pub specific_force_at_bound: bool,
    /// r̂ held by the anti-windup (I7).
    pub pitch_frozen: bool,
    /// r̂ at its bound (I6).
    pub pitch_at_bound: bool,
}

/// The two parts of the update rates (I5), per estimate `[b̂ rad/s, d̂ m/s³, r̂ rad/s³]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpdateParts<G = f64> {
    /// The gradient part `∇W₂ · B_i / c_i` (what cancels the model error in Ẇ_I).
    pub gradient: [G; 3],
    /// The altitude integral `a_h / T_I` of ḃ̂, rad/s.
    pub altitude_integral_rad_s: G,
}

impl<G: GainScalar> UpdateParts<G> {
    /// The update rates (I5): the gradient parts, with the altitude integral added to ḃ̂.
    pub fn rates(&self) -> [G; 3] {
        let [b, d, r] = self.gradient;
        [b + self.altitude_integral_rad_s, d, r]
    }
}

impl EstimateHold {
    /// Which updates the anti-windup (I7) held: `[b̂, d̂, r̂]`.
    pub fn frozen(&self) -> [bool; 3] {
        [
            self.attitude_frozen,
            self.specific_force_frozen,
            self.pitch_frozen,
        ]
    }

    /// Which estimates the projection (I6) stopped at a bound: `[b̂, d̂, r̂]`.
    pub fn at_bound(&self) -> [bool; 3] {
        [
            self.attitude_at_bound,
            self.specific_force_at_bound,
            self.pitch_at_bound,
        ]
    }
}

/// The integral law: the paper's [`ControlLaw`] compensating the estimates (b̂, d̂, r̂) of its
/// model error, advanced by (I5)–(I7). Starts from b̂ = d̂ = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegralLaw<G: GainScalar = f64> {
    law: ControlLaw<G>,
    gains: IntegralGains<G>,
    /// [b̂ rad, d̂ m/s², r̂ rad/s²].
    estimates: [G; 3],
    hold: EstimateHold,
    /// The reference asked for, (h₀ m, V₀ m/s); the law underneath steers to the governed
    /// altitude (I10) and this speed.
    target: (f64, f64),
    /// The lowest altitude the governor steers to since the reference was set: the lower of
    /// h₀ and the altitude last measured when it was set (`None` until a control instant
    /// has measured one).
    floor_m: Option<f64>,
    /// The altitude (m) and speed (m/s) measured at the last control instant.
    last_measured: Option<(f64, f64)>,
}

/// The names of the integral law's states ([`FlightLaw::state_names`]).
pub const INTEGRAL_STATE_NAMES: [&str; 3] = ["b_hat_rad", "d_hat_mps2", "r_hat_rad_s2"];

impl<G: GainScalar> IntegralLaw<G> {
    /// The integral law on top of `law` (the paper's, whose gains and model it keeps),
    /// with its own `gains`; the estimates start at zero.
    pub fn new(mut law: ControlLaw<G>, gains: IntegralGains<G>) -> Result<Self, DesignError> {
        gains.re().validate()?;
        let zero = G::zero();
        law.set_correction(Some(TrimCorrection {
            attitude_rad: zero,
            specific_force_mps2: zero,
            pitch_acceleration_rad_s2: zero,
        }));
        let r = law.reference();
        let target = (r.altitude_m, r.speed_mps);
        Ok(IntegralLaw {
            law,
            gains,
            estimates: [zero; 3],
            hold: EstimateHold::default(),
            target,
            floor_m: None,
            last_measured: None,
        })
    }

    /// The reference asked for, (h₀ m, V₀ m/s). [`FlightLaw::reference`] is the one the
    /// law steers to, at the governed altitude (I10).
    pub fn target(&self) -> (f64, f64) {
        self.target
    }

    /// The energy term ψ_e of (29) and the throttle law (32b) keep the target's energy
    /// `E₀ = g h₀ + V₀²/2` while the altitude is governed (I10): the whole deficit is
    /// asked of the throttle, only the climb waits.
    fn keep_target_energy(&mut self) {
        let (h0, v0) = self.target;
        if self.law.reference().altitude_m != h0 {
            let g = self.law.model().environment.gravity_mps2;
            self.law.set_reference_energy(g * h0 + 0.5 * v0 * v0);
        }
    }

    /// Steers the law to the governed altitude (I10) at the measured altitude `h` (m) and
    /// speed `v` (m/s), with the target's speed and energy.
    fn govern(&mut self, h: f64, v: f64) {
        let floor = *self.floor_m.get_or_insert(h.min(self.target.0));
        let h_g = self.governed_altitude_m(h, v, floor);
        // Outside the model's envelope (a floor measured beyond it) the target is kept.
        if h_g != self.law.reference().altitude_m
            && self.law.set_reference(h_g, self.target.1).is_err()
        {
            let _ = self.law.set_reference(self.target.0, self.target.1);
        }
        self.keep_target_energy();
    }

    /// The climb governor (I10): the altitude the law steers to at the measured
    /// centre-of-mass altitude `h_m` (m) and speed `v_mps` (m/s),
    /// `h_g = min(h₀, max(floor, h₀ − max(0, (E₀ − E)/g − Δ_E)))` with `E = g h + V²/2`, and
    /// the floor the lower of h₀ and the altitude last measured when the reference was set.
    ///
    /// Why: at full throttle the specific excess power `(T − D) V / m` of an airbreathing
    /// vehicle falls steeply with altitude (the scramjet's thrust goes with ρ): on the
    /// default vehicle at Mach 5.5, 2680 W/kg at 24 km, 1790 at 25 km, 930 at 26 km. Asked
    /// for 2 km and one Mach number more at once, the law climbs first and then gains the
    /// energy where it is gained slowest. Deferring the climb until the energy is nearly
    /// there gains it low and fast; the energy itself is the altitude the law may climb to
    /// at the reference speed.
    pub fn governed_altitude_m(&self, h_m: f64, v_mps: f64, floor_m: f64) -> f64 {
        let (h0, v0) = self.target;
        let g = self.law.model().environment.gravity_mps2;
        let deficit_m = (g * (h0 - h_m) + 0.5 * (v0 * v0 - v_mps * v_mps)) / g;
        let band = self.gains.energy_band_m.re();
        (h0 - (deficit_m - band).max(0.0)).max(floor_m).min(h0)
    }

    /// The paper's law underneath, with the current estimates compensated.
    pub fn paper_law(&self) -> &ControlLaw<G> {
        &self.law
    }

    /// The integral gains.
    pub fn integral_gains(&self) -> &IntegralGains<G> {
        &self.gains
    }

    /// The estimates `[b̂ rad, d̂ m/s², r̂ rad/s²]`.
    pub fn estimates(&self) -> [G; 3] {
        self.estimates
    }

    /// The estimates' part of W_I (I4) at b = d = r = 0:
    /// `(c_b/2) b̂² + (c_d/2) d̂² + (c_r/2) r̂²`.
    pub fn estimate_weights(&self) -> G {
        let [b, d, r] = self.estimates;
        let k = &self.gains;
        k.c_attitude * 0.5 * b * b + k.c_specific_force_s * 0.5 * d * d + k.c_pitch_s2 * 0.5 * r * r
    }

    /// Why the estimates did not move over the last interval.
    pub fn hold(&self) -> EstimateHold {
        self.hold
    }

    /// Sets the estimates `[b̂ rad, d̂ m/s², r̂ rad/s²]`, projected onto their bounds (I6):
    /// a start from a known estimate, or a test.
    pub fn set_estimates(&mut self, estimates: [G; 3]) {
        let bounds = self.bounds();
        self.estimates = std::array::from_fn(|i| project(estimates[i], bounds[i]).0);
        self.sync_correction();
    }

    /// The bounds (I6) `[b̄ rad, d̄ m/s², r̄ rad/s²]`.
    pub fn bounds(&self) -> [G; 3] {
        let to_rad = std::f64::consts::PI / 180.0;
        [
            self.gains.attitude_bound_deg * to_rad,
            self.gains.specific_force_bound_mps2,
            self.gains.pitch_acceleration_bound_deg_s2 * to_rad,
        ]
    }

    fn sync_correction(&mut self) {
        let [b, d, r] = self.estimates;
        self.law.set_correction(Some(TrimCorrection {
            attitude_rad: b,
            specific_force_mps2: d,
            pitch_acceleration_rad_s2: r,
        }));
    }

    /// The update rates (I5) `[ḃ̂ rad/s, ḋ̂ m/s³, ṙ̂ rad/s³]` at the measured state `x_cm`
    /// with the control `out` computed there (whose inputs the next interval holds),
    /// before the anti-windup:
    ///
    /// ```text
    /// ḃ̂ = (ρ φ / V) ∂W₂/∂γ_D / c_b + a_h / T_I     ḋ̂ = ∂W₂/∂V / c_d     ṙ̂ = ∂W₂/∂q / c_r
    /// ```
    ///
    /// with the gradient of W₂ (38) by one dual-number evaluation per direction (γ_D, V, q).
    pub fn update_rates(&self, x_cm: &StateVector<G>, out: &ControlOutput<G>) -> [G; 3]
    where
        Dual<G>: WithGains<G>,
        Dual<Dual<G>>: WithGains<G>,
    {
        self.update_parts(x_cm, out).rates()
    }

    /// The two parts of the update rates (I5): the gradient part `∇W₂ · B_i / c_i` of each
    /// estimate, which cancels the model error in Ẇ_I (I9), and the altitude integral
    /// `a_h / T_I` of b̂.
    pub fn update_parts(&self, x_cm: &StateVector<G>, out: &ControlOutput<G>) -> UpdateParts<G>
    where
        Dual<G>: WithGains<G>,
        Dual<Dual<G>>: WithGains<G>,
    {
        let law = &self.law;
        let x = law.to_feedback_coordinates(x_cm);
        let u: InputVector<G> = InputVector::from([out.eta, out.delta_rad]);
        let ud = u.map(Dual::from_re);
        let gradient = |i: usize| {
            let mut xd: StateVector<Dual<G>> = x.map(Dual::from_re);
            xd[i].eps = G::one();
            law.w2(&xd, &ud).eps
        };
        let g = law.model().environment.gravity_mps2;
        let rho = law.model().environment.density(x[H]);
        let phi = law.model().phi(x[V]);
        let k = law.gains();
        let r = law.reference();
        let psi_prime = sat_gain((x[H] - r.altitude_m).mul_gain(k.k_h), k.h_bar);
        // a_h = V ψ'(h − h₀) / (g ρ φ): the altitude term of (32a), rad.
        let a_h = x[V] * psi_prime / (rho * phi * g);
        UpdateParts {
            gradient: [
                rho * phi / x[V] * gradient(GAMMA) / self.gains.c_attitude,
                gradient(V) / self.gains.c_specific_force_s,
                gradient(Q) / self.gains.c_pitch_s2,
            ],
            altitude_integral_rad_s: a_h / self.gains.t_integral_s,
        }
    }

    /// The weights `[c_b, c_d, c_r]` of the estimates' errors in W_I (I4).
    pub fn weights(&self) -> [G; 3] {
        let k = &self.gains;
        [k.c_attitude, k.c_specific_force_s, k.c_pitch_s2]
    }

    /// What [`FlightLaw::advance`] will do over the hold interval `dt_s` from the measured
    /// state `x` and the control `out` computed there, without doing it: the estimates at
    /// the interval's end (forward Euler of (I5), the anti-windup (I7), the projection (I6))
    /// and why each did or did not move.
    pub fn next_estimates(
        &self,
        x: &StateVector<G>,
        out: &ControlOutput<G>,
        dt_s: f64,
    ) -> ([G; 3], EstimateHold)
    where
        Dual<G>: WithGains<G>,
        Dual<Dual<G>>: WithGains<G>,
    {
        self.next_estimates_from(x, out, &self.update_parts(x, out), dt_s)
    }

    /// [`IntegralLaw::next_estimates`] from the update rates' `parts` already computed at
    /// `x` with `out` ([`IntegralLaw::update_parts`]).
    pub fn next_estimates_from(
        &self,
        x: &StateVector<G>,
        out: &ControlOutput<G>,
        parts: &UpdateParts<G>,
        dt_s: f64,
    ) -> ([G; 3], EstimateHold) {
        let rates = parts.rates();
        let frozen = self.windup(x, out, rates[1]);
        let bounds = self.bounds();
        let mut estimates = self.estimates;
        let mut at_bound = [false; 3];
        for i in 0..3 {
            if !frozen[i] {
                (estimates[i], at_bound[i]) = project(estimates[i] + rates[i] * dt_s, bounds[i]);
            }
        }
        let hold = EstimateHold {
            attitude_frozen: frozen[0],
            specific_force_frozen: frozen[1],
            attitude_at_bound: at_bound[0],
            specific_force_at_bound: at_bound[1],
            pitch_frozen: frozen[2],
            pitch_at_bound: at_bound[2],
        };
        (estimates, hold)
    }

    /// The continuous-time update (I5) with the anti-windup (I7) at the measured state `x_cm`
    /// with the control `out` computed there: the rates' parts, the rates applied
    /// `a = [ḃ̂, ḋ̂, ṙ̂]` (zero where an update is held) and which are held. No projection
    /// (I6): the estimates are taken strictly inside their bounds (what `verify region`
    /// analyses, the law the Lyapunov argument (I9) is about).
    pub fn applied_rates(
        &self,
        x_cm: &StateVector<G>,
        out: &ControlOutput<G>,
    ) -> (UpdateParts<G>, [G; 3], [bool; 3])
    where
        Dual<G>: WithGains<G>,
        Dual<Dual<G>>: WithGains<G>,
    {
        let parts = self.update_parts(x_cm, out);
        let rates = parts.rates();
        let frozen = self.windup(x_cm, out, rates[1]);
        let applied = std::array::from_fn(|i| if frozen[i] { G::zero() } else { rates[i] });
        (parts, applied, frozen)
    }

    /// The anti-windup (I7) at a measured state `x_cm` with the control `out` computed
    /// there and the rate ḋ̂: which of the three updates is held.
    fn windup(&self, x_cm: &StateVector<G>, out: &ControlOutput<G>, d_rate: G) -> [bool; 3] {
        let law = &self.law;
        let (altitude_saturated, energy_saturated) =
            law.guidance_saturations(x_cm[H].re(), x_cm[V].re());
        let s = &out.saturations;
        // While the climb governor (I10) moves h_g between its floor and the target, the
        // altitude error is the lag behind it (about Δ_E), not a lift error: b̂ is held, like
        // under the altitude saturation. (Held at the floor, h_g does not move: b̂ learns.)
        let h_g = law.reference().altitude_m;
        let climbing = h_g != self.target.0 && self.floor_m.is_some_and(|f| h_g > f);
        let attitude = s.alpha || s.pitch || s.delta || altitude_saturated || climbing;
        // d̂ rising lowers η (I3): held at η_min while it rises, at η_max while it falls.
        let (elo, ehi) = law.limits().eta;
        let eta_c = out.eta_command.re();
        let pushes_into_limit =
            (eta_c <= elo && d_rate.re() > 0.0) || (eta_c >= ehi && d_rate.re() < 0.0);
        [attitude, pushes_into_limit || energy_saturated, s.delta]
    }
}

impl IntegralLaw {
    /// The estimate-hold term of (I9), `J = (∂W₂/∂β̂) · a`: how fast W₂ at the fixed
    /// centre-of-mass state `x_cm` with the inputs `u` held moves when the estimates move at
    /// the rates `a` (W₂ depends on β̂ through θ_c (I3) and through q_c, whose θ̇_c is taken
    /// along the corrected model (I1)). One evaluation of the same generic W₂ (38) with the
    /// law's scalar lifted to a dual number whose estimates carry `a` as their derivative:
    /// exact, no hand-derived ∂θ_c/∂β̂.
    pub fn estimate_hold_rate(
        &self,
        x_cm: &StateVector<f64>,
        u: &InputVector<f64>,
        a: &[f64; 3],
    ) -> f64 {
        use num_dual::{Derivative, DualSVec64, DualVec};
        type D1 = DualSVec64<1>;
        let lift = |v: f64| -> D1 { D1::from_re(v) };
        let moving = |v: f64, rate: f64| -> D1 {
            DualVec::new(v, Derivative::some(nalgebra::SVector::from([rate])))
        };
        let law = &self.law;
        let [b, d, r] = self.estimates;
        let mut dual_law = law.lifted::<1>();
        dual_law.set_correction(Some(TrimCorrection {
            attitude_rad: moving(b, a[0]),
            specific_force_mps2: moving(d, a[1]),
            pitch_acceleration_rad_s2: moving(r, a[2]),
        }));
        let x: StateVector<D1> = law.to_feedback_coordinates(x_cm).map(lift);
        let w2 = dual_law.w2(&x, &u.map(lift));
        w2.eps
            .unwrap_generic(nalgebra::Const::<1>, nalgebra::Const::<1>)[0]
    }
}

/// `x` projected onto `[−bound, bound]`, and whether it was at or beyond the bound.
fn project<G: GainScalar>(x: G, bound: G) -> (G, bool) {
    if x.re() > bound.re() {
        (bound, true)
    } else if x.re() < -bound.re() {
        (-bound, true)
    } else {
        (x, false)
    }
}

impl<G: GainScalar> FlightLaw for IntegralLaw<G>
where
    Dual<G>: WithGains<G>,
    Dual<Dual<G>>: WithGains<G>,
{
    type Gain = G;

    fn name(&self) -> &'static str {
        "integral"
    }

    #[inline]
    fn control(&self, x: &StateVector<G>, u_held: &InputVector<G>) -> ControlOutput<G> {
        self.law.control(x, u_held)
    }

    /// Sets the target (h₀, V₀) and applies the climb governor (I10) from the state last
    /// measured, whose altitude is the new floor (before any control instant: the target).
    fn set_reference(&mut self, altitude_m: f64, speed_mps: f64) -> Result<(), DesignError> {
        self.law.set_reference(altitude_m, speed_mps)?;
        self.target = (altitude_m, speed_mps);
        self.floor_m = self.last_measured.map(|(h, _)| h.min(altitude_m));
        if let Some((h, v)) = self.last_measured {
            self.govern(h, v);
        }
        Ok(())
    }

    fn set_mass(&mut self, mass_kg: f64) {
        self.law.set_mass(mass_kg);
        // The refresh recomputed E₀ from the governed altitude: the target's again.
        self.keep_target_energy();
    }

    fn reference(&self) -> &Reference {
        self.law.reference()
    }

    fn limits(&self) -> &InputLimits {
        self.law.limits()
    }

    fn speed_of_sound_mps(&self) -> f64 {
        self.law.model().environment.speed_of_sound_mps
    }

    /// `[W₀, W₁, W₂]` of the compensated law, with the estimates' weights added to W₂:
    /// `W_I` (I4) evaluated at b = d = 0 (the law does not know the true error).
    fn lyapunov_values(&self, x: &StateVector<G>, out: &ControlOutput<G>) -> [G; 3] {
        let [w0, w1, w2] = self.law.lyapunov_values(x, out);
        [w0, w1, w2 + self.estimate_weights()]
    }

    /// The estimates' step (I5)–(I7), then the climb governor (I10) for the next interval.
    fn advance(&mut self, x: &StateVector<G>, out: &ControlOutput<G>, dt_s: f64) {
        (self.estimates, self.hold) = self.next_estimates(x, out, dt_s);
        self.sync_correction();
        let (h, v) = (x[H].re(), x[V].re());
        self.last_measured = Some((h, v));
        self.govern(h, v);
    }

    fn state_names(&self) -> &'static [&'static str] {
        &INTEGRAL_STATE_NAMES
    }

    fn states(&self) -> &[G] {
        &self.estimates
    }

    /// The paper's law underneath, compensating the current estimates: its W₀, W₁, W₂ and
    /// the decomposition of their rates are those of the corrected model (I1), (I3).
    fn paper_structure(&self) -> Option<&ControlLaw<G>> {
        Some(&self.law)
    }

    fn estimate_structure(&self) -> Option<&IntegralLaw<G>> {
        Some(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Gains, GainsFile, LawKind, DEFAULT_GAINS_TOML};
    use waverider_model::Plant;

    use crate::test_support::paper_law_at_24km_mach5 as paper_at_24km_mach5;

    #[test]
    fn with_zero_estimates_the_integral_law_commands_exactly_the_papers() {
        // b̂ = d̂ = r̂ = 0 subtract exact zeros (x − 0 = x in IEEE arithmetic): every output
        // equals the paper law's bit for bit, away from the trim too.
        let (paper, t) = paper_at_24km_mach5();
        let law = IntegralLaw::new(paper.clone(), IntegralGains::default()).unwrap();
        let mut x = t.state();
        x[0] += 150.0;
        x[2] += 0.01;
        x[4] -= 0.002;
        let u = t.input();
        assert_eq!(FlightLaw::control(&law, &x, &u), paper.control(&x, &u));
    }

    #[test]
    fn each_estimate_moves_its_own_command_by_its_compensation() {
        // (I3): b̂ lowers θ_c by b̂ exactly (unsaturated), d̂ lowers η_c by m d̂ / (ρ Φ(α)),
        // r̂ lowers the elevator's q̇_des by r̂: δ_c moves by −r̂ J / (q̄ S l C_mδ).
        let (paper, t) = paper_at_24km_mach5();
        let x = t.state();
        let u = t.input();
        let base = paper.control(&x, &u);
        let mut law = IntegralLaw::new(paper.clone(), IntegralGains::default()).unwrap();
        law.set_estimates([0.01, 0.0, 0.0]);
        let out = FlightLaw::control(&law, &x, &u);
        assert!((out.theta_c_rad - (base.theta_c_rad - 0.01)).abs() < 1e-14);
        law.set_estimates([0.0, 0.5, 0.0]);
        let out = FlightLaw::control(&law, &x, &u);
        let m = paper.model();
        let rho = m.environment.density(x[0]);
        let phi_t =
            waverider_model::propulsion::design_thrust_per_density(m.propulsion(), x[3] - x[2]);
        let expected = base.eta_command - m.mass_kg() * 0.5 / (rho * phi_t);
        assert!((out.eta_command - expected).abs() < 1e-12, "{out:?}");
        law.set_estimates([0.0, 0.0, 0.2]);
        let out = FlightLaw::control(&law, &x, &u);
        let qbar = 0.5 * rho * x[1] * x[1];
        let g = m.geometry();
        let shift = -0.2 * m.pitch_inertia()
            / (qbar * g.reference_area_m2 * g.reference_length_m * m.aero().cm_delta);
        assert!(
            (out.delta_command_rad - (base.delta_command_rad + shift)).abs() < 1e-12,
            "{out:?}"
        );
    }

    #[test]
    fn the_estimates_rest_at_the_trim_and_follow_the_gradient_of_w2_elsewhere() {
        // (I5) at the model's own trim of the reference: every rate is zero (γ = 0, h = h₀,
        // X = 0, q = q_c, W₂ stationary). 100 m above it the rates are the dual-number
        // gradient of W₂, checked here against central differences of W₂ itself, plus the
        // integral term a_h / T_I with a_h = V ψ'/(g ρ φ) in closed form.
        let (paper, t) = paper_at_24km_mach5();
        let law = IntegralLaw::new(paper.clone(), IntegralGains::default()).unwrap();
        let u = t.input();
        let x = t.state();
        let rates = law.update_rates(&x, &paper.control(&x, &u));
        assert!(rates.iter().all(|r| r.abs() < 1e-9), "{rates:?}");
        let mut x = t.state();
        x[0] += 100.0;
        x[2] += 0.002;
        let out = paper.control(&x, &u);
        let rates = law.update_rates(&x, &out);
        let applied = waverider_model::InputVector::from([out.eta, out.delta_rad]);
        let xd = paper.to_feedback_coordinates(&x);
        let fd = |i: usize, step: f64| {
            let (mut a, mut b) = (xd, xd);
            a[i] += step;
            b[i] -= step;
            (paper.w2(&a, &applied) - paper.w2(&b, &applied)) / (2.0 * step)
        };
        let m = paper.model();
        let (rho, phi) = (m.environment.density(xd[0]), m.phi(xd[1]));
        let k = paper.gains();
        let a_h = xd[1] * (k.k_h * 100.0) / (m.environment.gravity_mps2 * rho * phi);
        let g = IntegralGains::default();
        let b_expected = rho * phi / xd[1] * fd(2, 1e-6) / g.c_attitude + a_h / g.t_integral_s;
        let d_expected = fd(1, 1e-3) / g.c_specific_force_s;
        assert!(
            (rates[0] - b_expected).abs() < 1e-6 * b_expected.abs(),
            "{rates:?} {b_expected}"
        );
        assert!(
            (rates[1] - d_expected).abs() < 1e-6 * d_expected.abs(),
            "{rates:?} {d_expected}"
        );
        // ∂W₂/∂q = c_q (q − q_c) with q_c at the applied inputs (those of W₂ along the flow),
        // not the law's own q_c, which holds the previous inputs.
        let r_expected = fd(4, 1e-7) / g.c_pitch_s2;
        assert!(
            (rates[2] - r_expected).abs() < 1e-6 * r_expected.abs(),
            "{rates:?} {r_expected}"
        );
    }

    #[test]
    fn the_estimate_hold_rate_is_the_derivative_of_w2_along_the_estimates() {
        // J = (∂W₂/∂β̂)·a from one dual evaluation, against a central difference of W₂ itself
        // at the same state and inputs with the estimates moved by ±s a (O(s²) error).
        let (paper, t) = paper_at_24km_mach5();
        let mut law = IntegralLaw::new(paper, IntegralGains::default()).unwrap();
        let beta = [0.01, -0.4, 0.05];
        law.set_estimates(beta);
        let mut x = t.state();
        x[0] += 80.0;
        x[2] += 0.003;
        x[4] -= 0.002;
        let u = t.input();
        let a = [2e-4, 3e-3, -1e-3];
        let j = law.estimate_hold_rate(&x, &u, &a);
        let w2_at = |s: f64| {
            let mut l = law.clone();
            l.set_estimates(std::array::from_fn(|i| beta[i] + s * a[i]));
            let p = l.paper_law();
            p.w2(&p.to_feedback_coordinates(&x), &u)
        };
        let s = 1e-3;
        let fd = (w2_at(s) - w2_at(-s)) / (2.0 * s);
        assert!(
            j.abs() > 1e-6,
            "J = {j} should not vanish off the rest point"
        );
        assert!((j - fd).abs() < 1e-6 * j.abs(), "J = {j}, difference {fd}");
        // At zero rates nothing moves.
        assert_eq!(law.estimate_hold_rate(&x, &u, &[0.0; 3]), 0.0);
    }

    #[test]
    fn with_estimates_the_papers_decomposition_is_complete_on_the_corrected_model() {
        // (I3): along the corrected model (I1) the compensation cancels the estimates'
        // terms, so the paper's terms sum to the dual-number Ẇ of every function: the
        // residual is round-off, away from the trim and with all three estimates non-zero.
        let (paper, t) = paper_at_24km_mach5();
        let mut law = IntegralLaw::new(paper, IntegralGains::default()).unwrap();
        law.set_estimates([0.02, -0.8, -0.3]);
        let mut x = t.state();
        x[0] += 120.0;
        x[2] += 0.004;
        x[4] += 0.003;
        let u_held = t.input();
        let out = FlightLaw::control(&law, &x, &u_held);
        let u = waverider_model::InputVector::from([out.eta, out.delta_rad]);
        let d = law.paper_law().decompose(&x, &u_held, &u);
        for f in crate::LyapunovFunction::ALL {
            let scale = d
                .terms
                .values
                .iter()
                .fold(f.rate(&d.feedback_form).abs(), |m, v| m.max(v.abs()));
            assert!(
                d.residual(f).abs() <= 1e-9 * scale,
                "{f:?}: residual {} of {scale}",
                d.residual(f)
            );
        }
    }

    #[test]
    fn projection_and_anti_windup_hold_the_estimates() {
        let (paper, t) = paper_at_24km_mach5();
        let mut law = IntegralLaw::new(paper, IntegralGains::default()).unwrap();
        // Beyond the bound b̄ = 6°: projected onto it.
        law.set_estimates([1.0, -100.0, 0.0]);
        let [b, d, _] = law.estimates();
        assert_eq!(b, 6f64.to_radians());
        assert_eq!(d, -5.0);
        // 1 km above the reference ψ' saturates (k_h · 1000 > h̄): b̂ is held.
        let mut x = t.state();
        x[0] += 1000.0;
        let out = FlightLaw::control(&law, &x, &t.input());
        let before = law.estimates();
        law.advance(&x, &out, 0.01);
        assert_eq!(law.estimates()[0], before[0]);
        assert!(law.hold().attitude_frozen);
    }

    /// The climb governor (I10) against its closed form `h_g = min(h₀, max(floor,
    /// h₀ − max(0, (E₀ − E)/g − Δ_E)))`: asked for 26 km and 1800 m/s from the trim at
    /// 24 km, 1500 m/s (a deficit of 2000 m + (1800² − 1500²)/(2g) ≈ 52.5 km of altitude)
    /// the law steers to the floor, 24 km, with the target's energy; 700 m of deficit
    /// beyond the band leaves it 700 m below the target; inside the band it steers to the
    /// target itself. A descent (energy in surplus) is not governed.
    #[test]
    fn the_climb_governor_defers_the_climb_by_the_energy_deficit() {
        let (paper, t) = paper_at_24km_mach5();
        let mut law = IntegralLaw::new(paper, IntegralGains::default()).unwrap();
        let g = law.paper_law().model().environment.gravity_mps2;
        let band = IntegralGains::default().energy_band_m;
        law.set_reference(26_000.0, 1800.0).unwrap();
        let target_energy = g * 26_000.0 + 0.5 * 1800.0 * 1800.0;
        let x = t.state();
        let step = |law: &mut IntegralLaw, x: &StateVector<f64>| {
            let out = FlightLaw::control(law, x, &t.input());
            law.advance(x, &out, 0.01);
            *law.reference()
        };
        let r = step(&mut law, &x);
        assert_eq!(
            r.altitude_m, 24_000.0,
            "the floor: where the reference was set"
        );
        assert_eq!(r.speed_mps, 1800.0);
        assert_eq!(r.energy0, target_energy);
        assert_eq!(law.target(), (26_000.0, 1800.0));
        // At 24.5 km with the speed that leaves band + 700 m of deficit.
        let h = 24_500.0;
        let deficit = band + 700.0;
        let v = (1800.0f64.powi(2) + 2.0 * g * (26_000.0 - h) - 2.0 * g * deficit).sqrt();
        let mut y = x;
        y[0] = h;
        y[1] = v;
        let r = step(&mut law, &y);
        assert!(
            (r.altitude_m - (26_000.0 - 700.0)).abs() < 1e-6,
            "{}",
            r.altitude_m
        );
        assert_eq!(r.energy0, target_energy);
        // Inside the band: the target, as without the governor.
        y[1] = (1800.0f64.powi(2) + 2.0 * g * (26_000.0 - h) - 2.0 * g * 0.5 * band).sqrt();
        let r = step(&mut law, &y);
        assert_eq!((r.altitude_m, r.energy0), (26_000.0, target_energy));
        // A new reference resets the floor: a descent with energy in surplus is not governed.
        law.set_reference(22_000.0, 1500.0).unwrap();
        let r = step(&mut law, &x);
        assert_eq!(r.altitude_m, 22_000.0);
        assert_eq!(r.energy0, g * 22_000.0 + 0.5 * 1500.0 * 1500.0);
    }

    #[test]
    fn gains_files_select_the_law_and_refuse_bad_integral_gains_by_name() {
        let default = GainsFile::default();
        assert_eq!(default.law, LawKind::Paper);
        assert_eq!(default.integral, IntegralGains::default());
        assert_eq!(default.gains, Gains::default());
        let round = GainsFile::from_toml_str(&default.to_toml_string(), "rt").unwrap();
        assert_eq!(round, default);
        let integral = DEFAULT_GAINS_TOML.replace("law = \"paper\"", "law = \"integral\"");
        assert_eq!(
            GainsFile::from_toml_str(&integral, "t").unwrap().law,
            LawKind::Integral
        );
        // The paper-only reader refuses a file that selects another law.
        let e = Gains::from_toml_str(&integral, "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("law = \"integral\""), "{e}");
        let e = GainsFile::from_toml_str(
            &DEFAULT_GAINS_TOML.replace("law = \"paper\"", "law = \"pid\""),
            "t",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("law = \"pid\"") && e.contains("\"integral\""),
            "{e}"
        );
        for (key, bad) in [
            ("c_specific_force_s = 50.0", "c_specific_force_s = -1"),
            ("attitude_bound_deg = 6.0", "attitude_bound_deg = 0"),
            ("t_integral_s = 30.0", "t_integral_s = nan"),
        ] {
            let e = GainsFile::from_toml_str(&DEFAULT_GAINS_TOML.replace(key, bad), "t")
                .unwrap_err()
                .to_string();
            let name = bad.split(" = ").next().unwrap();
            assert!(e.contains(&format!("integral.{name}")), "{e}");
        }
        // Partial [integral] tables keep the defaults; unknown keys are refused.
        let partial = "law = \"integral\"\n[integral]\nt_integral_s = 60.0\n";
        // The default file without its law and [integral] lines is the paper's gains only.
        let head: String = DEFAULT_GAINS_TOML
            .lines()
            .filter(|l| !l.starts_with("law"))
            .take_while(|l| !l.starts_with("[integral]"))
            .map(|l| format!("{l}\n"))
            .collect();
        let file2 = GainsFile::from_toml_str(&format!("{head}{partial}"), "t").unwrap();
        assert_eq!(file2.integral.t_integral_s, 60.0);
        assert_eq!(
            file2.integral.c_attitude,
            IntegralGains::default().c_attitude
        );
        let e = GainsFile::from_toml_str(&format!("{head}[integral]\nk_i = 1\n"), "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("k_i"), "{e}");
    }
}
