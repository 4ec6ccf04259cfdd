//! Trim and linearisation along the reference schedule (`waverider schedule`).
//!
//! For every Mach number of an even grid and every mass, at the schedule's altitude
//! h(M) = 20 000 + 2 500 (M − 4) m (clamped, [`reference_altitude_m`]): the equilibrium of
//! the chosen models (solved even where it needs a value beyond a limit, which is then named),
//! its α, δ, η and L/D, the lever l_e (14), the modes (short period, phugoid, height mode) and
//! the transmission zeros of δ → h and δ → h_D — the same computations as `trim`, `lever` and
//! `linearize`, one point after another, evaluated in parallel and kept in grid order.

use crate::error::AnalysisError;
use crate::linearize::linearize;
use crate::modes::{Complex, Mode, ModeKind};
use crate::operating_point::{reference_altitude_m, OperatingPoint};
use crate::output::Plain;
use crate::trim_report::TrimReport;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use waverider_model::{ModelKind, TrimSettings, VehicleParams};

/// What to compute along the schedule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduleSettings {
    /// Lowest Mach number (default 4).
    pub mach_min: f64,
    /// Highest Mach number (default 8).
    pub mach_max: f64,
    /// Grid points, 2 … 1000 (default 17: every quarter Mach).
    pub points: usize,
    /// Masses, kg (default: full and dry + 10 % of the propellant).
    pub masses_kg: Vec<f64>,
    /// Models (default: design and truth).
    pub models: Vec<ModelKind>,
}

/// Most grid points accepted.
pub const MAX_SCHEDULE_POINTS: usize = 1000;

impl ScheduleSettings {
    /// The defaults for `params`.
    pub fn for_vehicle(params: &VehicleParams) -> ScheduleSettings {
        let m = &params.mass;
        ScheduleSettings {
            mach_min: 4.0,
            mach_max: 8.0,
            points: 17,
            masses_kg: vec![m.initial_kg, m.dry_kg + 0.1 * (m.initial_kg - m.dry_kg)],
            models: vec![ModelKind::Design, ModelKind::Truth],
        }
    }

    /// Mach range inside the envelope and in order, 2 … 1000 points, masses within
    /// [dry, initial], at least one model.
    pub fn validate(&self, params: &VehicleParams) -> Result<(), AnalysisError> {
        let e = &params.envelope;
        for (name, v) in [("mach_min", self.mach_min), ("mach_max", self.mach_max)] {
            waverider_model::ModelError::check_range(name, v, e.mach_min, e.mach_max)?;
        }
        if self.mach_min >= self.mach_max {
            return Err(AnalysisError::InvalidInput {
                name: "mach_min".into(),
                value: self.mach_min,
                reason: format!("must be below mach_max = {}", self.mach_max),
            });
        }
        if !(2..=MAX_SCHEDULE_POINTS).contains(&self.points) {
            return Err(AnalysisError::InvalidInput {
                name: "points".into(),
                value: self.points as f64,
                reason: format!("must be between 2 and {MAX_SCHEDULE_POINTS}"),
            });
        }
        if self.masses_kg.is_empty() || self.models.is_empty() {
            return Err(AnalysisError::InvalidInput {
                name: if self.models.is_empty() {
                    "models"
                } else {
                    "masses_kg"
                }
                .into(),
                value: 0.0,
                reason: "the list is empty".into(),
            });
        }
        for &m in &self.masses_kg {
            waverider_model::ModelError::check_range(
                "mass_kg",
                m,
                params.mass.dry_kg,
                params.mass.initial_kg,
            )?;
        }
        Ok(())
    }

    /// The Mach grid.
    pub fn machs(&self) -> Vec<f64> {
        (0..self.points)
            .map(|i| {
                self.mach_min
                    + (self.mach_max - self.mach_min) * i as f64 / (self.points - 1) as f64
            })
            .collect()
    }
}

/// One point of the schedule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SchedulePoint {
    /// The model.
    pub model: ModelKind,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Mach number.
    pub mach: f64,
    /// Altitude of the schedule, m.
    pub altitude_m: f64,
    /// Trim AoA, deg.
    pub alpha_deg: f64,
    /// Trim elevator, deg.
    pub delta_deg: f64,
    /// Trim throttle.
    pub eta: f64,
    /// Lift-to-drag ratio at the trim.
    pub lift_to_drag: f64,
    /// Inside every limit.
    pub feasible: bool,
    /// The limits the equilibrium needs beyond (`eta = 1.08 > 1`, …).
    pub violations: Vec<String>,
    /// Lever l_e, m.
    pub lever_m: f64,
    /// Eigenvalues of A, 1/s.
    pub eigenvalues: Vec<Complex>,
    /// The classified modes.
    pub modes: Vec<Mode>,
    /// Zeros of δ → h.
    pub zeros_h: Vec<Complex>,
    /// Zeros of δ → h_D.
    pub zeros_h_d: Vec<Complex>,
}

impl SchedulePoint {
    /// The first mode of a kind.
    pub fn mode(&self, kind: ModeKind) -> Option<&Mode> {
        self.modes.iter().find(|m| m.name == kind)
    }

    /// The largest real part of a right-half-plane zero of δ → h (CoM), or `None`.
    pub fn rhp_zero_h(&self) -> Option<f64> {
        largest_rhp(&self.zeros_h)
    }

    /// The same for δ → h_D (point D).
    pub fn rhp_zero_h_d(&self) -> Option<f64> {
        largest_rhp(&self.zeros_h_d)
    }
}

fn largest_rhp(z: &[Complex]) -> Option<f64> {
    z.iter()
        .filter(|c| c.re > 0.0)
        .map(|c| c.re)
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
}

/// Computes the schedule (every model × mass × Mach), in that order.
pub fn schedule(
    params: &VehicleParams,
    settings: &ScheduleSettings,
) -> Result<Vec<SchedulePoint>, AnalysisError> {
    settings.validate(params)?;
    let mut jobs = Vec::new();
    for &model in &settings.models {
        for &m in &settings.masses_kg {
            for mach in settings.machs() {
                jobs.push((model, m, mach));
            }
        }
    }
    jobs.par_iter()
        .map(|&(model, mass_kg, mach)| {
            let altitude_m = reference_altitude_m(params, mach);
            let op = OperatingPoint::new(params, altitude_m, mach, Some(mass_kg));
            let (vehicle, point, violations) =
                op.equilibrium(params, model, &TrimSettings::default())?;
            let report = TrimReport::new(&vehicle, &point);
            let lin = linearize(&vehicle, &point, None)?;
            let zeros = |o: &str| lin.zeros_of(o).map(|z| z.zeros.clone()).unwrap_or_default();
            Ok(SchedulePoint {
                model,
                mass_kg,
                mach,
                altitude_m,
                alpha_deg: point.alpha_rad.to_degrees(),
                delta_deg: point.delta_rad.to_degrees(),
                eta: point.eta,
                lift_to_drag: report.lift_to_drag,
                feasible: violations.is_empty(),
                violations: violations.iter().map(|v| v.to_string()).collect(),
                lever_m: lin.lever_m.unwrap_or(f64::NAN),
                eigenvalues: lin.eigenvalues.clone(),
                zeros_h: zeros("h"),
                zeros_h_d: zeros("h_D"),
                modes: lin.modes,
            })
        })
        .collect()
}

/// The columns of `schedule.csv`.
pub const SCHEDULE_CSV_HEADER: &str =
    "model,mass_kg,mach,altitude_m,alpha_deg,delta_deg,eta,lift_to_drag,feasible,lever_m,\
short_period_omega_rad_s,short_period_zeta,phugoid_omega_rad_s,phugoid_zeta,phugoid_period_s,\
height_time_constant_s,rhp_zero_h,rhp_zero_h_d";

/// One row of `schedule.csv`: numbers in `Display` form, a missing mode or zero empty.
#[derive(Debug, Serialize)]
struct ScheduleRow {
    model: String,
    mass_kg: Plain,
    mach: Plain,
    altitude_m: Plain,
    alpha_deg: Plain,
    delta_deg: Plain,
    eta: Plain,
    lift_to_drag: Plain,
    feasible: u8,
    lever_m: Plain,
    short_period_omega_rad_s: Option<Plain>,
    short_period_zeta: Option<Plain>,
    phugoid_omega_rad_s: Option<Plain>,
    phugoid_zeta: Option<Plain>,
    phugoid_period_s: Option<Plain>,
    height_time_constant_s: Option<Plain>,
    rhp_zero_h: Option<Plain>,
    rhp_zero_h_d: Option<Plain>,
}

impl From<&SchedulePoint> for ScheduleRow {
    fn from(p: &SchedulePoint) -> Self {
        let sp = p.mode(ModeKind::ShortPeriod);
        let ph = p.mode(ModeKind::Phugoid);
        let hm = p.mode(ModeKind::Height);
        ScheduleRow {
            model: p.model.to_string(),
            mass_kg: Plain(p.mass_kg),
            mach: Plain(p.mach),
            altitude_m: Plain(p.altitude_m),
            alpha_deg: Plain(p.alpha_deg),
            delta_deg: Plain(p.delta_deg),
            eta: Plain(p.eta),
            lift_to_drag: Plain(p.lift_to_drag),
            feasible: u8::from(p.feasible),
            lever_m: Plain(p.lever_m),
            short_period_omega_rad_s: sp.map(|m| Plain(m.natural_frequency_rad_s)),
            short_period_zeta: sp.map(|m| Plain(m.damping_ratio)),
            phugoid_omega_rad_s: ph.map(|m| Plain(m.natural_frequency_rad_s)),
            phugoid_zeta: ph.map(|m| Plain(m.damping_ratio)),
            phugoid_period_s: ph.and_then(|m| m.period_s).map(Plain),
            height_time_constant_s: hm.and_then(|m| m.time_constant_s).map(Plain),
            rhp_zero_h: p.rhp_zero_h().map(Plain),
            rhp_zero_h_d: p.rhp_zero_h_d().map(Plain),
        }
    }
}

/// Writes the schedule as CSV (one row per point; a missing mode or zero is empty), atomically.
pub fn write_schedule_csv(
    points: &[SchedulePoint],
    path: &std::path::Path,
) -> Result<(), AnalysisError> {
    let header: Vec<&str> = SCHEDULE_CSV_HEADER.split(',').collect();
    crate::output::write_csv(path, &header, points.iter().map(ScheduleRow::from))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_csv_header_is_the_row_type() {
        let p = SchedulePoint {
            model: ModelKind::Design,
            mass_kg: 4000.0,
            mach: 5.0,
            altitude_m: 22_500.0,
            alpha_deg: 2.0,
            delta_deg: 1.0,
            eta: 0.5,
            lift_to_drag: 4.0,
            feasible: true,
            violations: Vec::new(),
            lever_m: 3.0,
            eigenvalues: Vec::new(),
            modes: Vec::new(),
            zeros_h: Vec::new(),
            zeros_h_d: Vec::new(),
        };
        assert_eq!(
            crate::output::csv_field_names(&ScheduleRow::from(&p)),
            SCHEDULE_CSV_HEADER
        );
    }
}
