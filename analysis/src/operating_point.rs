//! [`OperatingPoint`]: a request in the units a user types (altitude m, Mach, mass kg);
//! [`OperatingPoint::trim`] validates it against the vehicle file and trims. And the paper's
//! reference schedule h(M).

use crate::AnalysisError;
use serde::{Deserialize, Serialize};
use waverider_model::{
    limit_violations, solve_equilibrium, trim, LimitViolation, ModelError, ModelKind, TrimPoint,
    TrimSettings, VehicleParams,
};

use crate::{BuiltinVehicle, TrimReport};
use waverider_model::plant::AirData;

/// An operating-point request in user units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatingPoint {
    /// Altitude, m.
    pub altitude_m: f64,
    /// Mach number (speed = Mach × the vehicle file's speed of sound).
    pub mach: f64,
    /// Mass, kg (default: the vehicle file's initial mass).
    pub mass_kg: f64,
}

impl OperatingPoint {
    /// A request at the vehicle's initial mass when `mass_kg` is `None`.
    pub fn new(
        params: &VehicleParams,
        altitude_m: f64,
        mach: f64,
        mass_kg: Option<f64>,
    ) -> OperatingPoint {
        OperatingPoint {
            altitude_m,
            mach,
            mass_kg: mass_kg.unwrap_or(params.mass.initial_kg),
        }
    }

    /// Speed, m/s.
    pub fn speed_mps(&self, params: &VehicleParams) -> f64 {
        self.mach * params.environment.speed_of_sound_mps
    }

    /// Checks every field (finite, mass within [dry, initial], altitude and Mach in the
    /// envelope), naming the first one that is out.
    pub fn validate(&self, params: &VehicleParams) -> Result<(), ModelError> {
        let e = &params.envelope;
        ModelError::check_range("mach", self.mach, e.mach_min, e.mach_max)?;
        ModelError::check_range(
            "altitude_m",
            self.altitude_m,
            e.altitude_min_m,
            e.altitude_max_m,
        )?;
        ModelError::check_range(
            "mass_kg",
            self.mass_kg,
            params.mass.dry_kg,
            params.mass.initial_kg,
        )
    }

    /// Builds the chosen model at this mass and trims it here (limits checked).
    pub fn trim(
        &self,
        params: &VehicleParams,
        kind: ModelKind,
        settings: &TrimSettings,
    ) -> Result<(BuiltinVehicle, TrimPoint), AnalysisError> {
        self.validate(params)?;
        let vehicle = BuiltinVehicle::new(params, kind, self.mass_kg)?;
        let point = trim(&vehicle, self.altitude_m, self.speed_mps(params), settings)?;
        Ok((vehicle, point))
    }

    /// [`Self::trim`], then its [`TrimReport`] with the air data of the vehicle file's
    /// environment (the built-in vehicles' own): what `waverider trim` prints.
    pub fn trim_report(
        &self,
        params: &VehicleParams,
        kind: ModelKind,
        settings: &TrimSettings,
    ) -> Result<TrimReport, AnalysisError> {
        let (vehicle, point) = self.trim(params, kind, settings)?;
        let air = AirData::from_environment(&params.environment, point.altitude_m, point.speed_mps);
        Ok(TrimReport::with_air_data(&vehicle, &point, Some(air)))
    }

    /// Builds the chosen model and solves for the equilibrium here **without** refusing it
    /// when it needs a value beyond a limit; the violated limits are returned alongside
    /// (used by the lever, which exists whether or not the throttle suffices).
    pub fn equilibrium(
        &self,
        params: &VehicleParams,
        kind: ModelKind,
        settings: &TrimSettings,
    ) -> Result<(BuiltinVehicle, TrimPoint, Vec<LimitViolation>), AnalysisError> {
        self.validate(params)?;
        let vehicle = BuiltinVehicle::new(params, kind, self.mass_kg)?;
        let point = solve_equilibrium(
            &vehicle,
            self.altitude_m,
            self.speed_mps(params),
            None,
            settings,
        )?;
        let violations = limit_violations(&vehicle, &point);
        Ok((vehicle, point, violations))
    }
}

/// The paper's reference schedule: 20 km at Mach 4 to 30 km at Mach 8, linear in Mach,
/// `h = 20 000 + 2 500 (M − 4)` m, clamped to [20 km, 30 km] and then to the vehicle's
/// altitude envelope. Used as the default altitude of `waverider lever`.
pub fn reference_altitude_m(params: &VehicleParams, mach: f64) -> f64 {
    let h = (20_000.0 + 2_500.0 * (mach - 4.0)).clamp(20_000.0, 30_000.0);
    h.clamp(
        params.envelope.altitude_min_m,
        params.envelope.altitude_max_m,
    )
}

/// The altitude of a request at `mach`: `altitude_m` when one is given (`"given"`), else the
/// [reference schedule's](reference_altitude_m) (`"reference schedule"`), the Mach number
/// first checked against the vehicle's envelope. What `waverider lever` (and the Python
/// `lever`) fly when no altitude is typed.
pub fn altitude_or_reference(
    params: &VehicleParams,
    altitude_m: Option<f64>,
    mach: f64,
) -> Result<(f64, &'static str), ModelError> {
    match altitude_m {
        Some(h) => Ok((h, "given")),
        None => {
            ModelError::check_range(
                "mach",
                mach,
                params.envelope.mach_min,
                params.envelope.mach_max,
            )?;
            Ok((reference_altitude_m(params, mach), "reference schedule"))
        }
    }
}
