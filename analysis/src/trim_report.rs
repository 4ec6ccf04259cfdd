//! Useful numbers at a trim point, for reports: Mach number, dynamic pressure, forces, L/D.
//!
//! Built from the public traits alone, so that a vehicle of one's own gets the same report
//! as the built-in ones: the forces come from [`ForceMoment::forces`], the Mach number and
//! the dynamic pressure from [`ForceMoment::air_data`] (a vehicle that does not provide air
//! data gets a report without them). [`TrimReport::with_air_data`] takes the air data
//! explicitly, e.g. [`AirData::from_environment`] of a vehicle file.

use serde::{Deserialize, Serialize};
use waverider_model::plant::AirData;
use waverider_model::{ForceMoment, TrimPoint};

/// Useful numbers at a trim point, for reports: attitude, L/D, thrust, Mach, q̄.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrimReport {
    /// The converged, feasible trim.
    pub point: TrimPoint,
    /// Mach number `V / a`, if the vehicle provides air data.
    pub mach: Option<f64>,
    /// Aerodynamic lift-to-drag ratio `L / D` at the trim.
    pub lift_to_drag: f64,
    /// Lift (aerodynamic, perpendicular to the velocity), N.
    pub lift_n: f64,
    /// Drag, N.
    pub drag_n: f64,
    /// Thrust along the velocity, N.
    pub thrust_n: f64,
    /// Thrust along the body axis, N (`None` for vehicles whose thrust is along the
    /// velocity, as the built-in ones).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thrust_body_n: Option<f64>,
    /// Dynamic pressure `½ ρ V²`, Pa, if the vehicle provides air data.
    pub dynamic_pressure_pa: Option<f64>,
}

impl TrimReport {
    /// Evaluates the forces of `vehicle` at `point`, and its air data
    /// ([`ForceMoment::air_data`]) for the Mach number and the dynamic pressure.
    pub fn new<P: ForceMoment>(vehicle: &P, point: &TrimPoint) -> TrimReport {
        let air = vehicle.air_data(point.altitude_m, point.speed_mps);
        TrimReport::with_air_data(vehicle, point, air)
    }

    /// As [`TrimReport::new`] with the air data given (`None`: leave Mach and q̄ out).
    ///
    /// ```
    /// use waverider_analysis::TrimReport;
    /// use waverider_model::plant::AirData;
    /// use waverider_model::{trim, DesignVehicle, TrimSettings, VehicleParams};
    /// let p = VehicleParams::default_vehicle();
    /// let v = DesignVehicle::new(&p, 5000.0).unwrap();
    /// let t = trim(&v, 20_000.0, 1200.0, &TrimSettings::default()).unwrap();
    /// let air = AirData::from_environment(&p.environment, t.altitude_m, t.speed_mps);
    /// let r = TrimReport::with_air_data(&v, &t, Some(air));
    /// assert!((r.mach.unwrap() - 4.0).abs() < 1e-12); // 1200 m/s at a = 300 m/s
    /// assert!(r.lift_to_drag > 1.0 && r.thrust_body_n.is_none());
    /// ```
    pub fn with_air_data<P: ForceMoment>(
        vehicle: &P,
        point: &TrimPoint,
        air: Option<AirData>,
    ) -> TrimReport {
        let f = vehicle.forces(&point.state(), &point.input());
        TrimReport {
            point: *point,
            mach: air.map(|a| point.speed_mps / a.speed_of_sound_mps),
            lift_to_drag: f.lift_n / f.drag_n,
            lift_n: f.lift_n,
            drag_n: f.drag_n,
            thrust_n: f.thrust_n,
            thrust_body_n: f.thrust_body_n,
            dynamic_pressure_pa: air.map(|a| a.dynamic_pressure_pa),
        }
    }
}

#[cfg(test)]
mod builtin_air_data_tests {
    use super::*;
    use crate::BuiltinVehicle;
    use waverider_model::{trim, ModelKind, TrimSettings, VehicleParams};

    #[test]
    fn built_in_vehicles_report_their_mach_and_dynamic_pressure() {
        // docs/model.md §2, §10.2: a_s = 300 m/s, ρ(h) = exp(0.63 − 1.54e-4 h).
        let p = VehicleParams::default_vehicle();
        for kind in [ModelKind::Design, ModelKind::Truth] {
            let v = BuiltinVehicle::new(&p, kind, 5000.0).unwrap();
            let t = trim(&v, 20_000.0, 1200.0, &TrimSettings::default()).unwrap();
            let r = TrimReport::new(&v, &t);
            assert_eq!(r.mach, Some(4.0));
            let q = 0.5 * (0.63f64 - 1.54e-4 * 20_000.0).exp() * 1200.0 * 1200.0;
            let got = r.dynamic_pressure_pa.unwrap();
            assert!((got - q).abs() <= 1e-12 * q, "{kind}: {got} vs {q}");
        }
    }
}
