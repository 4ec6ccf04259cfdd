//! # waverider-design
//!
//! The paper's control law (Poulain et al., AIAA 2009-7290) on the control-oriented model:
//! Lyapunov functions ([`lyapunov`]), the guidance law ([`guidance`]), the backstepping
//! attitude loop with Lie derivatives by automatic differentiation ([`backstepping`]), the
//! decomposition of the Lyapunov derivatives into the terms of the proof
//! ([`decomposition`]) and the gains ([`gains`]). [`FlightLaw`] is what the flight core
//! and every workflow of `waverider-analysis` need of a law; the paper's law implements it.
//!
//! ```
//! use waverider_design::{ControlLaw, Gains, LeverMode};
//! use waverider_model::{trim, DesignVehicle, TrimSettings, VehicleParams};
//! let p = VehicleParams::default_vehicle();
//! let model = DesignVehicle::new(&p, 5000.0).unwrap();
//! let t = trim(&model, 20_000.0, 1200.0, &TrimSettings::default()).unwrap();
//! let law = ControlLaw::new(model, Gains::default(), LeverMode::Reference, 20_000.0, 1200.0).unwrap();
//! let out = law.control(&t.state(), &t.input());
//! // At the trim of its own model the law commands the trim inputs back.
//! assert!((out.delta_rad - t.delta_rad).abs() < 1e-9);
//! assert!((out.eta - t.eta).abs() < 1e-9);
//! ```
#![warn(missing_docs)]

pub mod backstepping;
pub mod decomposition;
pub mod error;
pub mod flight_law;
pub mod gains;
pub mod guidance;
pub mod integral;
pub mod law;
pub mod lyapunov;
pub mod quadrature;
pub mod scalar;

pub use backstepping::{ControlOutput, Saturations, VirtualControls};
pub use decomposition::{LyapunovDecomposition, LyapunovFunction, LyapunovTerms, Term, N_TERMS};
pub use error::DesignError;
pub use flight_law::{AnyLaw, FlightLaw, PAPER_LYAPUNOV_LABELS};
pub use gains::{Gains, GainsFile, LawKind, DEFAULT_GAINS_TOML, GAIN_NAMES};
pub use integral::{
    EstimateHold, IntegralGains, IntegralLaw, UpdateParts, INTEGRAL_GAIN_NAMES,
    INTEGRAL_STATE_NAMES,
};
pub use law::{ControlLaw, LeverMode, Reference, TrimCorrection};
pub use lyapunov::{sat, saturated_integral, KnownOffsets, LyapunovRates};
pub use scalar::{sat_gain, GainScalar, LawScalar, WithGains};

/// Fixtures shared by the crate's unit tests.
#[cfg(test)]
pub(crate) mod test_support {
    use crate::{ControlLaw, Gains, LeverMode};
    use waverider_model::{trim, DesignVehicle, TrimPoint, TrimSettings, VehicleParams};

    /// The paper's law on the default design model at 5000 kg tracking (24 km, 1500 m/s),
    /// with the model's trim there.
    pub(crate) fn paper_law_at_24km_mach5() -> (ControlLaw, TrimPoint) {
        let p = VehicleParams::default_vehicle();
        let model = DesignVehicle::new(&p, 5000.0).unwrap();
        let t = trim(&model, 24_000.0, 1500.0, &TrimSettings::default()).unwrap();
        let law = ControlLaw::new(
            model,
            Gains::default(),
            LeverMode::Reference,
            24_000.0,
            1500.0,
        )
        .unwrap();
        (law, t)
    }
}
