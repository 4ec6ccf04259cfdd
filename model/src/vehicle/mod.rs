//! The two built-in vehicles, both implementing [`Plant`](crate::Plant),
//! [`ForceMoment`](crate::ForceMoment) and [`MassStatePlant`](crate::MassStatePlant):
//!
//! * [`design`]: [`DesignVehicle`], the control-oriented model (11) the controller is designed
//!   on (and can fly with the vehicle file's fuel burn);
//! * [`truth`]: [`TruthVehicle`], the simulation model (tables, nonlinear inlet, thrust
//!   moment, fuel burn).
//!
//! What both share (the model choice, limits, the mass and envelope checks, the coefficient
//! scales) is here.

mod design;
mod truth;

pub use design::DesignVehicle;
pub use truth::{FlightCondition, TruthAeroSource, TruthVehicle};

use crate::atmosphere::Environment;
use crate::error::ModelError;
use crate::params::{EnvelopeParams, Geometry, LimitParams, MassParams};
use crate::plant::{CoefficientScales, InputLimits};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Which built-in model to evaluate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// The control-oriented model the controller is designed on.
    Design,
    /// The simulation model: tables, nonlinear inlet, thrust moment.
    Truth,
}

impl fmt::Display for ModelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ModelKind::Design => "design",
            ModelKind::Truth => "truth",
        })
    }
}

impl FromStr for ModelKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "design" => Ok(ModelKind::Design),
            "truth" => Ok(ModelKind::Truth),
            other => Err(format!(
                "unknown model {other:?} (expected design or truth)"
            )),
        }
    }
}

/// Converts the `[limits]` section (degrees) to SI input limits.
pub fn input_limits(l: &LimitParams) -> InputLimits {
    InputLimits {
        alpha_rad: (l.alpha_min_deg.to_radians(), l.alpha_max_deg.to_radians()),
        delta_rad: (l.delta_min_deg.to_radians(), l.delta_max_deg.to_radians()),
        eta: (l.eta_min, l.eta_max),
    }
}

pub(crate) fn check_mass(mass: &MassParams, mass_kg: f64) -> Result<(), ModelError> {
    ModelError::check_range("mass_kg", mass_kg, mass.dry_kg, mass.initial_kg)
}

pub(crate) fn check_envelope(
    env: &Environment,
    envelope: &EnvelopeParams,
    altitude_m: f64,
    speed_mps: f64,
) -> Result<(), ModelError> {
    ModelError::check_range(
        "altitude_m",
        altitude_m,
        envelope.altitude_min_m,
        envelope.altitude_max_m,
    )?;
    ModelError::check_range(
        "mach",
        env.mach(speed_mps),
        envelope.mach_min,
        envelope.mach_max,
    )
}

pub(crate) fn coefficient_scales(
    env: &Environment,
    g: &Geometry,
    altitude_m: f64,
    speed_mps: f64,
) -> CoefficientScales {
    let qs = env.dynamic_pressure(altitude_m, speed_mps) * g.reference_area_m2;
    CoefficientScales {
        force_n: qs * env.similitude(speed_mps),
        moment_nm: qs * g.reference_length_m,
    }
}
