//! The control law's data: the controller's own model, its gains, its limits and the current
//! reference with the quantities derived from it.

use crate::error::DesignError;
use crate::gains::Gains;
use crate::scalar::GainScalar;
use num_dual::Dual64;
use serde::{Deserialize, Serialize};
use waverider_model::{DesignVehicle, InputLimits, Plant};

/// How the lever of point D is chosen (Remark 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LeverMode {
    /// `l_e(V₀)`, frozen at the reference speed (the paper's choice, default).
    #[default]
    Reference,
    /// `l_e(V)`, following the measured speed.
    Speed,
}

/// The reference `(h₀, V₀)` and what the guidance derives from it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    /// h₀, m.
    pub altitude_m: f64,
    /// V₀, m/s.
    pub speed_mps: f64,
    /// Trim attitude θ₀ = α₀ from `ρ(h₀) φ(V₀) (θ₀ − α_L0) = g`, rad.
    pub theta0_rad: f64,
    /// ᾱ₀ = θ₀ − α_L0, rad.
    pub alpha_bar0_rad: f64,
    /// ρ₀ = ρ(h₀), kg/m³.
    pub rho0: f64,
    /// Λ(V₀) = ᾱ₀ φ(V₀) (so ρ₀ Λ(V₀) = g).
    pub lambda0: f64,
    /// E₀ = g h₀ + V₀²/2, J/kg.
    pub energy0: f64,
    /// Lever l_e(V₀), m.
    pub lever_m: f64,
    /// θ₀ lies inside the AoA limits. When it does not, the controller's model cannot trim
    /// at the reference: the AoA saturation (32c) then holds the command at the limit.
    pub trim_within_alpha_limits: bool,
}

impl Reference {
    /// The reference record of a law that designs at a trim `t` of its model (the trim's
    /// attitude, the density and the lever there), for a law of one's own: what a flight
    /// reports of a reference. `Λ₀ = g/ρ₀` is the trim's lift balance (equal to the paper's
    /// ᾱ₀ φ(V₀) where the model's lift is the paper's).
    pub fn at_trim(model: &DesignVehicle, t: &waverider_model::TrimPoint) -> Reference {
        let env = model.environment;
        let rho0 = env.density(t.altitude_m);
        let (lo, hi) = model.limits().alpha_rad;
        Reference {
            altitude_m: t.altitude_m,
            speed_mps: t.speed_mps,
            theta0_rad: t.alpha_rad,
            alpha_bar0_rad: t.alpha_rad - model.effective_lift().alpha_l0_rad,
            rho0,
            lambda0: env.gravity_mps2 / rho0,
            energy0: env.gravity_mps2 * t.altitude_m + 0.5 * t.speed_mps * t.speed_mps,
            lever_m: waverider_model::lever_at(model, &t.state(), &t.input()).lever_m,
            trim_within_alpha_limits: (lo..=hi).contains(&t.alpha_rad),
        }
    }
}

/// The guidance-and-backstepping control law of the paper, on the controller's model.
///
/// The controller knows only the design model (possibly scaled by a model-error case); it
/// works in D coordinates `x = (h, V, γ_D, θ, q)`, `γ_D = γ + l_e q / V`.
///
/// Generic over the scalar of the gains `G` (default `f64`; see [`crate::scalar`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlLaw<G: GainScalar = f64> {
    pub(crate) model: DesignVehicle,
    pub(crate) gains: Gains<G>,
    pub(crate) limits: InputLimits,
    pub(crate) lever_mode: LeverMode,
    pub(crate) reference: Reference,
    /// q̄ in rad/s (from the gains' deg/s).
    pub(crate) q_bar_rad_s: G,
    /// The model-error estimates a law built on this one compensates
    /// (`docs/integral-law.md`, (I3)); `None` for the paper's law, which then computes
    /// exactly what it did without them.
    pub(crate) correction: Option<TrimCorrection<G>>,
}

/// Estimates of the controller's model error, compensated by certainty equivalence
/// (`docs/integral-law.md`, (I1)–(I3)): the model is believed to be
///
/// ```text
/// V γ̇_D = ρ(h) φ(V) (θ − α_L0 + b̂) − g cos γ_D      V̇ = e − g sin γ_D + d̂
/// J q̇ = q̄ S_ref l_ref C_m + J r̂
/// ```
///
/// so the guidance commands `θ_c = (32a) − b̂` (before the AoA bound (32c)),
/// `η_c = (32b) − m d̂ / (ρ(h) Φ(α))`, and the elevator (40) aims at `q̇_des − r̂`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrimCorrection<G = f64> {
    /// b̂: the lift error as an attitude offset, rad (positive: the vehicle lifts more
    /// than the model at the same attitude).
    pub attitude_rad: G,
    /// d̂: the specific-force error along the velocity, m/s² (positive: the vehicle
    /// accelerates more than the model at the same throttle).
    pub specific_force_mps2: G,
    /// r̂: the pitch-acceleration error, rad/s² (positive: the vehicle pitches up faster
    /// than the model at the same elevator); the elevator (40) is computed for
    /// `q̇_des − r̂`.
    pub pitch_acceleration_rad_s2: G,
}

impl<G: GainScalar> ControlLaw<G> {
    /// A control law on `model` with `gains`, tracking the reference (h₀ m, V₀ m/s).
    pub fn new(
        model: DesignVehicle,
        gains: Gains<G>,
        lever_mode: LeverMode,
        altitude_m: f64,
        speed_mps: f64,
    ) -> Result<ControlLaw<G>, DesignError> {
        gains.re().validate()?;
        let limits = model.limits();
        let mut law = ControlLaw {
            model,
            gains,
            limits,
            lever_mode,
            reference: Reference {
                altitude_m,
                speed_mps,
                theta0_rad: 0.0,
                alpha_bar0_rad: 0.0,
                rho0: 0.0,
                lambda0: 0.0,
                energy0: 0.0,
                lever_m: 0.0,
                trim_within_alpha_limits: true,
            },
            // `f64::to_radians` is `x · (π/180)`: the same product for every G.
            q_bar_rad_s: gains.q_bar_deg_s * (std::f64::consts::PI / 180.0),
            correction: None,
        };
        law.set_reference(altitude_m, speed_mps)?;
        Ok(law)
    }

    /// Changes the reference (h₀ m, V₀ m/s) and recomputes θ₀, ρ₀, Λ(V₀), E₀ and l_e(V₀).
    /// A reference outside the model's envelope is refused; one whose trim AoA lies outside
    /// the AoA limits is accepted and flagged in [`Reference::trim_within_alpha_limits`].
    pub fn set_reference(&mut self, altitude_m: f64, speed_mps: f64) -> Result<(), DesignError> {
        self.model.check_operating_point(altitude_m, speed_mps)?;
        self.reference.altitude_m = altitude_m;
        self.reference.speed_mps = speed_mps;
        self.refresh_reference();
        Ok(())
    }

    fn refresh_reference(&mut self) {
        let env = &self.model.environment;
        let r = &mut self.reference;
        let (h0, v0) = (r.altitude_m, r.speed_mps);
        r.theta0_rad = self.model.trim_relation_alpha(h0, v0);
        r.alpha_bar0_rad = r.theta0_rad - self.model.effective_lift().alpha_l0_rad;
        r.rho0 = env.density(h0);
        r.lambda0 = r.alpha_bar0_rad * self.model.phi(v0);
        r.energy0 = env.gravity_mps2 * h0 + 0.5 * v0 * v0;
        r.lever_m = self.model.lever_closed_form(v0);
        let (lo, hi) = self.limits.alpha_rad;
        r.trim_within_alpha_limits = r.theta0_rad >= lo && r.theta0_rad <= hi;
    }

    /// Keeps the reference's altitude-derived terms (ρ₀, θ₀, Λ₀) and sets its energy E₀
    /// (J/kg) to another value: the climb governor of the integral law (I10) steers to a
    /// governed altitude with the energy of the target reference.
    pub(crate) fn set_reference_energy(&mut self, energy0: f64) {
        self.reference.energy0 = energy0;
    }

    /// The fuel-gauge refresh: the controller's model takes the measured mass (kg).
    pub fn set_mass(&mut self, mass_kg: f64) {
        self.model.set_mass(mass_kg);
        self.refresh_reference();
    }

    /// The current reference.
    #[inline]
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// The controller's model.
    #[inline]
    pub fn model(&self) -> &DesignVehicle {
        &self.model
    }

    /// The gains.
    #[inline]
    pub fn gains(&self) -> &Gains<G> {
        &self.gains
    }

    /// The limits the law saturates to.
    #[inline]
    pub fn limits(&self) -> &InputLimits {
        &self.limits
    }

    /// How the lever is chosen.
    pub fn lever_mode(&self) -> LeverMode {
        self.lever_mode
    }

    /// The model-error estimates the law compensates (`None`: the paper's law).
    #[inline]
    pub fn correction(&self) -> Option<&TrimCorrection<G>> {
        self.correction.as_ref()
    }

    /// The feedback form `f` (15) at `x` (D coordinates) corrected by the estimates (I1):
    /// `γ̇_D += ρ(h) φ(V) b̂ / V`, `V̇ += d̂`, `q̇ += r̂`; `f` itself without estimates. The
    /// Lie derivatives θ̇_c, q̇_c are taken along it, so that the backstepping is certainty
    /// equivalent (`docs/integral-law.md`, (I3)).
    #[inline]
    pub fn corrected_flow<D: crate::scalar::WithGains<G>>(
        &self,
        mut f: waverider_model::StateVector<D>,
        x: &waverider_model::StateVector<D>,
        density: D,
        phi: D,
    ) -> waverider_model::StateVector<D> {
        use waverider_model::plant::{GAMMA, Q, V};
        if let Some(c) = &self.correction {
            f[GAMMA] += density * phi * D::gain(c.attitude_rad) / x[V];
            f[V] += D::gain(c.specific_force_mps2);
            f[Q] += D::gain(c.pitch_acceleration_rad_s2);
        }
        f
    }

    /// Sets the model-error estimates the law compensates (`None` restores the paper's law
    /// exactly).
    pub fn set_correction(&mut self, correction: Option<TrimCorrection<G>>) {
        self.correction = correction;
    }
}

impl ControlLaw {
    /// The same law with its gains (and estimates, if any) lifted to dual numbers with zero
    /// derivatives: the law generic code evaluates when derivatives with respect to
    /// something other than the state are wanted (the estimates, seeded by the caller
    /// through [`ControlLaw::set_correction`]; the closed loop's linearisation).
    pub fn lifted<const N: usize>(&self) -> ControlLaw<num_dual::DualSVec64<N>> {
        let lift = num_dual::DualSVec64::<N>::from_re;
        ControlLaw {
            model: self.model.clone(),
            gains: self.gains.map(|_, g| lift(g)),
            limits: self.limits,
            lever_mode: self.lever_mode,
            reference: self.reference,
            q_bar_rad_s: lift(self.q_bar_rad_s),
            correction: self.correction.map(|c| TrimCorrection {
                attitude_rad: lift(c.attitude_rad),
                specific_force_mps2: lift(c.specific_force_mps2),
                pitch_acceleration_rad_s2: lift(c.pitch_acceleration_rad_s2),
            }),
        }
    }

    /// The controller's full model (11) at the centre-of-mass state `x_cm`, inputs `u`,
    /// corrected by the estimates when the law has them, so that its image in D coordinates
    /// is the corrected feedback form (I1): `V̇ += d̂`, `q̇ += r̂` and
    /// `γ̇ += ρ(h) φ(V) b̂ / V − (∂γ_D/∂V) d̂ − (∂γ_D/∂q) r̂` (with `γ_D = γ + l_e q / V`:
    /// `+ l_e q d̂ / V² − l_e r̂ / V` for a constant lever), what the law believes happens.
    /// The lever terms come from one dual-number derivative of the change of coordinates.
    pub fn model_derivatives(
        &self,
        x_cm: &waverider_model::StateVector<f64>,
        u: &waverider_model::InputVector<f64>,
    ) -> waverider_model::StateVector<f64> {
        use waverider_model::plant::{GAMMA, H, Q, V};
        let mut f = self.model.derivatives(x_cm, u);
        let Some(c) = &self.correction else {
            return f;
        };
        let env = &self.model.environment;
        let lift = env.density(x_cm[H]) * self.model.phi(x_cm[V]) * c.attitude_rad / x_cm[V];
        // ∂γ_D/∂V d̂ + ∂γ_D/∂q r̂: the D-coordinate flight-path angle along (0, d̂, 0, 0, r̂).
        let mut xd: waverider_model::StateVector<Dual64> = x_cm.map(Dual64::from_re);
        xd[V].eps = c.specific_force_mps2;
        xd[Q].eps = c.pitch_acceleration_rad_s2;
        let lever = self.to_feedback_coordinates(&xd)[GAMMA].eps;
        f[GAMMA] += lift - lever;
        f[V] += c.specific_force_mps2;
        f[Q] += c.pitch_acceleration_rad_s2;
        f
    }

    /// The plant's equivalent error β = (b, d, r) of (I2) at the centre-of-mass state
    /// `x_cm` with inputs `u`, for the plant's flow `xdot_cm` (its first five rows): the
    /// constants that make the *uncorrected* feedback form plus `B β` the plant's flow in the
    /// γ_D, V and q rows, `b = Δγ̇_D V / (ρ φ)`, `d = ΔV̇`, `r = Δq̇`, with `Δ` the plant's
    /// D-coordinate rates minus the model's (11). The h and θ rows are kinematic in both.
    /// For the class (I2) β is constant; for the factor cases and the truth plant it varies
    /// with the state, and its drift is what the estimates cannot follow.
    pub fn equivalent_error(
        &self,
        x_cm: &waverider_model::StateVector<f64>,
        xdot_cm: &waverider_model::StateVector<f64>,
        u: &waverider_model::InputVector<f64>,
    ) -> [f64; 3] {
        use waverider_model::plant::{GAMMA, H, Q, V};
        let model = self.model.derivatives(x_cm, u);
        let xd: waverider_model::StateVector<Dual64> =
            waverider_model::StateVector::from_fn(|i, _| {
                Dual64::new(x_cm[i], xdot_cm[i] - model[i])
            });
        let delta = self.to_feedback_coordinates(&xd).map(|d| d.eps);
        let env = &self.model.environment;
        let rho_phi = env.density(x_cm[H]) * self.model.phi(x_cm[V]);
        [delta[GAMMA] * x_cm[V] / rho_phi, delta[V], delta[Q]]
    }
}
