//! Settings of a flight: how the closed loop is integrated, and the criteria that statistics
//! judge it by. Flat public fields with units and defaults, `validate()` with a typed error.

use crate::error::AnalysisError;
use crate::integrate::AdaptiveSettings;
use serde::{Deserialize, Serialize};
use waverider_design::LeverMode;

/// Which integrator advances the plant over each hold interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Integrator {
    /// Classic fixed-step RK4, one step per hold interval.
    Rk4,
    /// Dormand–Prince 5(4) with error control inside each hold interval.
    Dopri5 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
    },
}

impl Integrator {
    /// `"rk4"` or `"dopri5"` with `tolerance` as its relative and absolute tolerance. The
    /// tolerance must lie in (0, 1e-2) even with RK4, which ignores it (a typed value still
    /// has to be one).
    pub fn named(name: &str, tolerance: f64) -> Result<Integrator, AnalysisError> {
        if !(tolerance.is_finite() && tolerance > 0.0 && tolerance < 1e-2) {
            return Err(AnalysisError::invalid_input(
                "tolerance (rtol)",
                tolerance,
                "must lie in (0, 1e-2)",
            ));
        }
        match name {
            "rk4" => Ok(Integrator::Rk4),
            "dopri5" => Ok(Integrator::Dopri5 {
                rtol: tolerance,
                atol: tolerance,
            }),
            other => Err(AnalysisError::InvalidText {
                name: "integrator".into(),
                value: other.into(),
                reason: "must be \"rk4\" or \"dopri5\"".into(),
            }),
        }
    }
}

/// How a flight is flown: the control period, the integrator, the fuel gauge, the lever.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlightSettings {
    /// Control period and RK4 step, s (default 0.01).
    pub dt_s: f64,
    /// Integrator (default RK4).
    pub integrator: Integrator,
    /// Period of the controller's mass (fuel-gauge) refresh, s (default 10).
    pub mass_refresh_s: f64,
    /// Lever of point D: frozen at the reference speed (default) or following V.
    pub lever_mode: LeverMode,
}

impl Default for FlightSettings {
    fn default() -> Self {
        FlightSettings {
            dt_s: 0.01,
            integrator: Integrator::Rk4,
            mass_refresh_s: 10.0,
            lever_mode: LeverMode::Reference,
        }
    }
}

/// The longest fuel-gauge refresh or sampling period accepted, s (a flight of 1e6 s is
/// eleven days; a longer period is never one).
pub const MAX_PERIOD_S: f64 = 1e6;

impl FlightSettings {
    /// Refuses non-positive or non-finite periods and unusable tolerances, naming them;
    /// `duration_s` bounds the number of steps (at most 5e7).
    pub fn validate(&self, duration_s: f64) -> Result<(), AnalysisError> {
        if !(self.dt_s.is_finite() && self.dt_s > 0.0 && self.dt_s <= 1.0) {
            return Err(AnalysisError::invalid_input(
                "dt_s",
                self.dt_s,
                "must lie in (0, 1] s",
            ));
        }
        if duration_s / self.dt_s > 5e7 {
            return Err(AnalysisError::invalid_input(
                "dt_s",
                self.dt_s,
                "would need more than 5e7 steps",
            ));
        }
        if !(self.mass_refresh_s.is_finite()
            && self.mass_refresh_s >= self.dt_s
            && self.mass_refresh_s <= MAX_PERIOD_S)
        {
            return Err(AnalysisError::invalid_input(
                "mass_refresh_s",
                self.mass_refresh_s,
                format!("must lie in [dt_s, {MAX_PERIOD_S:e}] s"),
            ));
        }
        if let Integrator::Dopri5 { rtol, atol } = self.integrator {
            // An accuracy reference: a tolerance of 1 % or more is not one.
            for (name, v) in [("tolerance (rtol)", rtol), ("tolerance (atol)", atol)] {
                if !(v.is_finite() && v > 0.0 && v < 1e-2) {
                    return Err(AnalysisError::invalid_input(
                        name,
                        v,
                        "must lie in (0, 1e-2)",
                    ));
                }
            }
            AdaptiveSettings {
                rtol,
                atol,
                ..AdaptiveSettings::default()
            }
            .validate()?;
        }
        Ok(())
    }
}

/// What the tracking statistics of a flight call converged and settled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackingCriteria {
    /// A segment has converged when |h − h₀| at its end is at most this, m (default 50).
    pub altitude_tolerance_m: f64,
    /// … and |M − M₀| at its end at most this (default 0.01).
    pub mach_tolerance: f64,
    /// The AoA and pitch-rate ranges "after the transient" start at this time, s (default 1:
    /// a free start such as the unhealthy launch begins outside the AoA limits).
    pub settling_time_s: f64,
    /// The mean tracking errors of a segment are taken over this last fraction of it
    /// (default 0.1, the last tenth).
    pub tail_fraction: f64,
}

impl Default for TrackingCriteria {
    fn default() -> Self {
        TrackingCriteria {
            altitude_tolerance_m: 50.0,
            mach_tolerance: 0.01,
            settling_time_s: 1.0,
            tail_fraction: 0.1,
        }
    }
}

impl TrackingCriteria {
    /// Refuses negative or non-finite tolerances and a tail fraction outside (0, 1].
    pub fn validate(&self) -> Result<(), AnalysisError> {
        for (name, v) in [
            ("altitude_tolerance_m", self.altitude_tolerance_m),
            ("mach_tolerance", self.mach_tolerance),
            ("settling_time_s", self.settling_time_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(AnalysisError::invalid_input(
                    name,
                    v,
                    "must be finite and non-negative",
                ));
            }
        }
        if !(self.tail_fraction > 0.0 && self.tail_fraction <= 1.0) {
            return Err(AnalysisError::invalid_input(
                "tail_fraction",
                self.tail_fraction,
                "must lie in (0, 1]",
            ));
        }
        Ok(())
    }
}

/// Settings of [`crate::flight::simulate`]: the flight, what is recorded, and the criteria.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSettings {
    /// How the flight is flown.
    pub flight: FlightSettings,
    /// Record one sample every this many seconds (default: every step).
    pub sample_s: Option<f64>,
    /// Keep the trajectory (default true); false keeps only the summary.
    pub record: bool,
    /// Convergence and settling criteria of the summary.
    pub criteria: TrackingCriteria,
}

impl Default for SimulationSettings {
    fn default() -> Self {
        SimulationSettings {
            flight: FlightSettings::default(),
            sample_s: None,
            record: true,
            criteria: TrackingCriteria::default(),
        }
    }
}

impl SimulationSettings {
    /// Validates every part for a flight of `duration_s`, naming the first bad field.
    pub fn validate(&self, duration_s: f64) -> Result<(), AnalysisError> {
        self.flight.validate(duration_s)?;
        if let Some(s) = self.sample_s {
            if !(s.is_finite() && s >= self.flight.dt_s && s <= MAX_PERIOD_S) {
                return Err(AnalysisError::invalid_input(
                    "sample_s",
                    s,
                    format!("must lie in [dt_s, {MAX_PERIOD_S:e}] s"),
                ));
            }
        }
        self.criteria.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_fields_are_named() {
        assert!(SimulationSettings::default().validate(5000.0).is_ok());
        let mut s = SimulationSettings::default();
        s.flight.dt_s = 0.0;
        assert!(s
            .validate(10.0)
            .unwrap_err()
            .to_string()
            .contains("dt_s = 0"));
        let s = SimulationSettings {
            sample_s: Some(0.001),
            ..SimulationSettings::default()
        };
        assert!(s
            .validate(10.0)
            .unwrap_err()
            .to_string()
            .contains("sample_s"));
        let mut s = SimulationSettings::default();
        s.criteria.tail_fraction = 0.0;
        assert!(s
            .validate(10.0)
            .unwrap_err()
            .to_string()
            .contains("tail_fraction"));
        let mut s = SimulationSettings::default();
        s.criteria.altitude_tolerance_m = f64::NAN;
        assert!(s
            .validate(10.0)
            .unwrap_err()
            .to_string()
            .contains("altitude_tolerance_m"));
        let mut s = SimulationSettings::default();
        s.flight.mass_refresh_s = 0.001;
        assert!(s
            .validate(10.0)
            .unwrap_err()
            .to_string()
            .contains("mass_refresh_s"));
        let mut s = SimulationSettings::default();
        s.flight.integrator = Integrator::Dopri5 {
            rtol: 0.5,
            atol: 1e-9,
        };
        assert!(s
            .validate(10.0)
            .unwrap_err()
            .to_string()
            .contains("tolerance (rtol) = 0.5"));
        // 1e4 s at 1e-4 s is 1e8 steps: refused before any allocation.
        let mut s = SimulationSettings::default();
        s.flight.dt_s = 1e-4;
        assert!(s.validate(1e4).unwrap_err().to_string().contains("5e7"));
    }
}
