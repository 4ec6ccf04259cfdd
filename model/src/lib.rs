//! # waverider-model
//!
//! The longitudinal model of an airbreathing hypersonic vehicle (Poulain, Piet-Lahanier,
//! Serre, AIAA 2009-7290), written once and generic over dual numbers
//! (`D: DualNum<Primitive = f64> + Copy`), so that values, Jacobians, levers and Lie
//! derivatives all come from the same code.
//!
//! * [`atmosphere`]: `ρ(h) = exp(a − b h)`, Mach, similitude factor `S(V)`;
//! * [`aero`]: control-oriented coefficients and the truth model's tables;
//! * [`propulsion`]: `T = ρ(h) Φ(α) η`, the truth inlet, `I_sp` and fuel flow;
//! * [`plant`]: the public [`Plant`] / [`ForceMoment`] traits and the rigid body (11);
//! * [`vehicle`]: the built-in [`DesignVehicle`] and [`TruthVehicle`];
//! * [`mass_state`]: [`MassStatePlant`], vehicles flown with their mass as a state (fuel burn);
//! * [`lever`]: the reduction point D and its lever (14);
//! * [`reduced`]: effective lift, α_L0, the trim relation (16) and the feedback form (15);
//! * [`trim`]: Newton trim with exact Jacobians, typed outcomes;
//! * [`manifold`]: the trim manifold by continuation.
#![warn(missing_docs)]

pub mod aero;
pub mod atmosphere;
pub mod error;
pub mod input;
pub mod lever;
pub mod manifold;
pub mod mass_state;
pub mod params;
pub mod plant;
pub mod propulsion;
pub mod reduced;
pub mod trim;
pub mod vehicle;

pub use error::ModelError;
pub use lever::{lever_at, LeverReport};
pub use manifold::{trim_manifold, ManifoldCurve, ManifoldError, ManifoldPoint};
pub use mass_state::{FlightDomain, MassStatePlant, MassStateVector, MASS};
pub use num_dual;
pub use params::{ModelScaling, VehicleParams, DEFAULT_VEHICLE_TOML};
pub use plant::{
    CoefficientScales, ForceMoment, Forces, InputLimits, InputVector, Plant, StateVector, TrimGuess,
};
pub use trim::{
    limit_violations, solve_equilibrium, trim, LimitViolation, TrimError, TrimPoint, TrimSettings,
};
pub use vehicle::{DesignVehicle, FlightCondition, ModelKind, TruthAeroSource, TruthVehicle};
