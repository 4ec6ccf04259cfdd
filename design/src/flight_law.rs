//! What the flight core needs of a control law: the [`FlightLaw`] trait.
//!
//! Every workflow of `waverider-analysis` that flies (simulate, verify flight, tuning,
//! campaigns, the report) takes its law through this trait, so that a second law — or a
//! user's own — plugs into all of them without a copy of any workflow. The paper's law
//! ([`ControlLaw`]) implements it.
//!
//! A flight calls, at each control instant `t_k = k dt` (zero-order hold):
//!
//! ```text
//! reference switch → set_reference(h₀, V₀)     fuel-gauge refresh → set_mass(m)
//! u_k = control(x(t_k), u_{k−1})               observers see the law through `&dyn FlightLaw`
//! ```
//!
//! **Capabilities.** Some analyses need more than a control map: the decomposition of Ẇ₂
//! into the terms of the paper's proof (`verify flight`), the switch surfaces of θ_c and the
//! interval evaluation of the law (`verify region`, `verify certify`). A law exposes them
//! through [`FlightLaw::paper_structure`]; a law without one answers `None`, and the
//! analysis refuses it with [`DesignError::MissingCapability`]
//! ([`FlightLaw::require_paper_structure`]), never with a panic.

use crate::backstepping::ControlOutput;
use crate::error::DesignError;
use crate::integral::IntegralLaw;
use crate::law::{ControlLaw, Reference};
use crate::scalar::{GainScalar, WithGains};
use num_dual::Dual;
use waverider_model::{InputLimits, InputVector, StateVector};

/// The labels of the paper's Lyapunov functions W₀, W₁, W₂ ([`FlightLaw::lyapunov_labels`]).
pub const PAPER_LYAPUNOV_LABELS: [&str; 3] = ["W₀ [m²/s³]", "W₁ [m²/s³]", "W₂ [m²/s³]"];

/// A control law the flight core can fly.
///
/// The trait is object safe: observers see the law as `&dyn FlightLaw<Gain = G>`, while
/// the flight's own loop calls the concrete type (monomorphised, no dynamic dispatch in
/// the hot path).
pub trait FlightLaw: Send + Sync {
    /// The scalar of the gains: `f64` for flying, `DualSVec64<N>` for flights that carry
    /// sensitivities to N gains (tuning).
    type Gain: GainScalar;

    /// A short name for summaries and reports (`"paper"` for [`ControlLaw`]).
    fn name(&self) -> &'static str;

    /// One control computation from the measured centre-of-mass state `x = (h, V, γ, θ, q)`
    /// (m, m/s, rad, rad, rad/s) and the inputs `u_held = (η, δ rad)` applied over the last
    /// hold interval.
    fn control(
        &self,
        x: &StateVector<Self::Gain>,
        u_held: &InputVector<Self::Gain>,
    ) -> ControlOutput<Self::Gain>;

    /// Changes the reference to (h₀ m, V₀ m/s); refused outside the law's model envelope.
    fn set_reference(&mut self, altitude_m: f64, speed_mps: f64) -> Result<(), DesignError>;

    /// The fuel-gauge refresh: the law's model takes the measured mass (kg).
    fn set_mass(&mut self, mass_kg: f64);

    /// The current reference and what the law derived from it.
    fn reference(&self) -> &Reference;

    /// The input limits the law saturates its commands to.
    fn limits(&self) -> &InputLimits;

    /// The speed of sound (m/s) with which the law's reference generator turns a scenario's
    /// Mach numbers into speeds (and with which a flight reports Mach numbers).
    fn speed_of_sound_mps(&self) -> f64;

    /// The law's Lyapunov functions `[W₀, W₁, W₂]` at the measured state `x`, from the
    /// control `out` just computed there (recorded along flights).
    fn lyapunov_values(
        &self,
        x: &StateVector<Self::Gain>,
        out: &ControlOutput<Self::Gain>,
    ) -> [Self::Gain; 3];

    /// The labels (with units) of the three values of [`FlightLaw::lyapunov_values`], as
    /// figures show them; an empty label marks a value that is not a function of its own (a
    /// law with one function fills the three values with it and labels the last). The
    /// default: the paper's W₀ (29), W₁ (35), W₂ (38).
    fn lyapunov_labels(&self) -> [&'static str; 3] {
        PAPER_LYAPUNOV_LABELS
    }

    /// The end of a control instant: a law with states of its own (integrators,
    /// estimates) advances them over the hold interval `dt_s` that follows, from the
    /// measured state `x` and the control `out` just computed there. Called once per
    /// control instant, after the observers saw the instant. The default (the paper's law,
    /// which has no states) does nothing.
    fn advance(
        &mut self,
        _x: &StateVector<Self::Gain>,
        _out: &ControlOutput<Self::Gain>,
        _dt_s: f64,
    ) {
    }

    /// The names of the law's own states, with units (`"b_hat_rad"`…); empty for a law
    /// without states.
    fn state_names(&self) -> &'static [&'static str] {
        &[]
    }

    /// The law's own states, in the order of [`FlightLaw::state_names`].
    fn states(&self) -> &[Self::Gain] {
        &[]
    }

    /// The capability of `verify flight` for a law without the paper's structure: the rate
    /// of its Lyapunov function ([`FlightLaw::lyapunov_values`]'s last value) along the
    /// flight at the measured state `x`, given the plant's vector field `xdot = f(x, u)` there
    /// and the control `out` just computed, with the law's own states moving at the rate at
    /// which [`FlightLaw::advance`] moves them. A law computes it exactly (one dual-number
    /// evaluation of W in the direction `(ẋ, ż)`). `None` (the default): no such rate.
    fn lyapunov_rate(
        &self,
        _x: &StateVector<Self::Gain>,
        _xdot: &StateVector<Self::Gain>,
        _out: &ControlOutput<Self::Gain>,
    ) -> Option<Self::Gain> {
        None
    }

    /// The capability of the paper's structure: the law as the paper's guidance and
    /// backstepping ([`ControlLaw`]), whose Ẇ₂ decomposes into the terms of the proof and
    /// whose θ_c has known switch surfaces. `None` (the default) for a law without it.
    fn paper_structure(&self) -> Option<&ControlLaw<Self::Gain>> {
        None
    }

    /// The capability of the extended function W_I (I4) of `docs/integral-law.md`: the law's
    /// states are estimates of the model error entering along the directions B of (I2),
    /// with weights, update rates and a preview of their next values
    /// ([`IntegralLaw`]). `None` (the default) for a law without estimates.
    fn estimate_structure(&self) -> Option<&IntegralLaw<Self::Gain>> {
        None
    }

    /// [`FlightLaw::paper_structure`], or a typed error naming the law and the workflow
    /// that needs it.
    fn require_paper_structure(
        &self,
        workflow: &'static str,
    ) -> Result<&ControlLaw<Self::Gain>, DesignError> {
        self.paper_structure()
            .ok_or(DesignError::MissingCapability {
                law: self.name(),
                capability:
                    "the paper's structure (decomposition of dW2/dt, switch surfaces of theta_c)",
                workflow,
            })
    }
}

impl<G: GainScalar> FlightLaw for ControlLaw<G>
where
    Dual<G>: WithGains<G>,
    Dual<Dual<G>>: WithGains<G>,
{
    type Gain = G;

    fn name(&self) -> &'static str {
        "paper"
    }

    #[inline]
    fn control(&self, x: &StateVector<G>, u_held: &InputVector<G>) -> ControlOutput<G> {
        ControlLaw::control(self, x, u_held)
    }

    fn set_reference(&mut self, altitude_m: f64, speed_mps: f64) -> Result<(), DesignError> {
        ControlLaw::set_reference(self, altitude_m, speed_mps)
    }

    fn set_mass(&mut self, mass_kg: f64) {
        ControlLaw::set_mass(self, mass_kg)
    }

    fn reference(&self) -> &Reference {
        ControlLaw::reference(self)
    }

    fn limits(&self) -> &InputLimits {
        ControlLaw::limits(self)
    }

    fn speed_of_sound_mps(&self) -> f64 {
        self.model().environment.speed_of_sound_mps
    }

    fn lyapunov_values(&self, x: &StateVector<G>, out: &ControlOutput<G>) -> [G; 3] {
        ControlLaw::lyapunov_values(self, x, out)
    }

    fn paper_structure(&self) -> Option<&ControlLaw<G>> {
        Some(self)
    }
}

/// One of the workbench's laws, chosen at run time (a gains file's `law = "…"`, the CLI's
/// `--law`): the paper's or the integral law, dispatched by a `match` per call.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyLaw<G: GainScalar = f64> {
    /// The paper's law.
    Paper(ControlLaw<G>),
    /// The integral law ([`IntegralLaw`]).
    Integral(IntegralLaw<G>),
}

macro_rules! each_law {
    ($self:expr, $law:ident => $body:expr) => {
        match $self {
            AnyLaw::Paper($law) => $body,
            AnyLaw::Integral($law) => $body,
        }
    };
}

impl<G: GainScalar> FlightLaw for AnyLaw<G>
where
    Dual<G>: WithGains<G>,
    Dual<Dual<G>>: WithGains<G>,
{
    type Gain = G;

    fn name(&self) -> &'static str {
        each_law!(self, l => l.name())
    }

    #[inline]
    fn control(&self, x: &StateVector<G>, u_held: &InputVector<G>) -> ControlOutput<G> {
        each_law!(self, l => FlightLaw::control(l, x, u_held))
    }

    fn set_reference(&mut self, altitude_m: f64, speed_mps: f64) -> Result<(), DesignError> {
        each_law!(self, l => FlightLaw::set_reference(l, altitude_m, speed_mps))
    }

    fn set_mass(&mut self, mass_kg: f64) {
        each_law!(self, l => FlightLaw::set_mass(l, mass_kg))
    }

    fn reference(&self) -> &Reference {
        each_law!(self, l => FlightLaw::reference(l))
    }

    fn limits(&self) -> &InputLimits {
        each_law!(self, l => FlightLaw::limits(l))
    }

    fn speed_of_sound_mps(&self) -> f64 {
        each_law!(self, l => FlightLaw::speed_of_sound_mps(l))
    }

    fn lyapunov_values(&self, x: &StateVector<G>, out: &ControlOutput<G>) -> [G; 3] {
        each_law!(self, l => FlightLaw::lyapunov_values(l, x, out))
    }

    fn lyapunov_labels(&self) -> [&'static str; 3] {
        each_law!(self, l => l.lyapunov_labels())
    }

    #[inline]
    fn advance(&mut self, x: &StateVector<G>, out: &ControlOutput<G>, dt_s: f64) {
        each_law!(self, l => l.advance(x, out, dt_s))
    }

    fn state_names(&self) -> &'static [&'static str] {
        each_law!(self, l => l.state_names())
    }

    fn states(&self) -> &[G] {
        each_law!(self, l => l.states())
    }

    fn lyapunov_rate(
        &self,
        x: &StateVector<G>,
        xdot: &StateVector<G>,
        out: &ControlOutput<G>,
    ) -> Option<G> {
        each_law!(self, l => l.lyapunov_rate(x, xdot, out))
    }

    fn paper_structure(&self) -> Option<&ControlLaw<G>> {
        each_law!(self, l => l.paper_structure())
    }

    fn estimate_structure(&self) -> Option<&IntegralLaw<G>> {
        each_law!(self, l => l.estimate_structure())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A law without the paper's structure: the paper's law behind a wrapper that does not
    /// expose it (what a user's own law looks like to the analyses).
    #[derive(Clone)]
    struct Opaque(ControlLaw);

    impl FlightLaw for Opaque {
        type Gain = f64;
        fn name(&self) -> &'static str {
            "opaque"
        }
        fn control(&self, x: &StateVector<f64>, u: &InputVector<f64>) -> ControlOutput {
            self.0.control(x, u)
        }
        fn set_reference(&mut self, h: f64, v: f64) -> Result<(), DesignError> {
            self.0.set_reference(h, v)
        }
        fn set_mass(&mut self, m: f64) {
            self.0.set_mass(m)
        }
        fn reference(&self) -> &Reference {
            self.0.reference()
        }
        fn limits(&self) -> &InputLimits {
            self.0.limits()
        }
        fn speed_of_sound_mps(&self) -> f64 {
            FlightLaw::speed_of_sound_mps(&self.0)
        }
        fn lyapunov_values(&self, x: &StateVector<f64>, out: &ControlOutput) -> [f64; 3] {
            self.0.lyapunov_values(x, out)
        }
    }

    use crate::test_support::paper_law_at_24km_mach5 as paper_law;

    #[test]
    fn a_law_without_the_paper_structure_is_refused_by_name() {
        let (law, _) = paper_law();
        let opaque = Opaque(law.clone());
        let e = opaque.require_paper_structure("verify flight").unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("opaque") && text.contains("verify flight"),
            "{text}"
        );
        assert!(law.require_paper_structure("verify flight").is_ok());
    }

    #[test]
    fn through_the_trait_the_paper_law_commands_its_own_trim_back() {
        // At the trim of its own model the law commands the trim inputs (the closed form of
        // the equilibrium: θ = θ_c, q = q_c = 0, δ cancels the moment), through `dyn`.
        let (law, t) = paper_law();
        let dyn_law: &dyn FlightLaw<Gain = f64> = &law;
        let out = dyn_law.control(&t.state(), &t.input());
        assert!((out.delta_rad - t.delta_rad).abs() < 1e-9, "{out:?}");
        assert!((out.eta - t.eta).abs() < 1e-9, "{out:?}");
        assert_eq!(dyn_law.name(), "paper");
        let w = dyn_law.lyapunov_values(&t.state(), &out);
        // W₂ vanishes at the reference's trim (all three functions are ≥ 0 with equality
        // only there, up to the trim's residual).
        assert!(w.iter().all(|w| w.abs() < 1e-9), "{w:?}");
    }
}
