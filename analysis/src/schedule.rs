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

/// Writes the schedule as CSV (one row per point; a missing mode or zero is empty), atomically.
pub fn write_schedule_csv(
    points: &[SchedulePoint],
    path: &std::path::Path,
) -> Result<(), AnalysisError> {
    use std::io::Write;
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    crate::output::write_atomic_with(path, |w| {
        writeln!(w, "{SCHEDULE_CSV_HEADER}")?;
        for p in points {
            let sp = p.mode(ModeKind::ShortPeriod);
            let ph = p.mode(ModeKind::Phugoid);
            let hm = p.mode(ModeKind::Height);
            writeln!(
                w,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                p.model,
                p.mass_kg,
                p.mach,
                p.altitude_m,
                p.alpha_deg,
                p.delta_deg,
                p.eta,
                p.lift_to_drag,
                u8::from(p.feasible),
                p.lever_m,
                opt(sp.map(|m| m.natural_frequency_rad_s)),
                opt(sp.map(|m| m.damping_ratio)),
                opt(ph.map(|m| m.natural_frequency_rad_s)),
                opt(ph.map(|m| m.damping_ratio)),
                opt(ph.and_then(|m| m.period_s)),
                opt(hm.and_then(|m| m.time_constant_s)),
                opt(p.rhp_zero_h()),
                opt(p.rhp_zero_h_d()),
            )?;
        }
        Ok(())
    })
}

/// File stems of the schedule figures.
#[cfg(feature = "plot")]
pub const SCHEDULE_STEMS: [&str; 3] = ["schedule_trim", "schedule_eigenvalues", "schedule_zeros"];

/// The schedule's figures, written into the existing directory `dir` (PNG and SVG):
/// `schedule_trim` (α, δ, η against Mach per model and mass, the limits dashed, infeasible
/// points marked), `schedule_eigenvalues` (every eigenvalue in the complex plane, per model)
/// and `schedule_zeros` (the right-half-plane zero of δ → h and of δ → h_D against Mach).
#[cfg(feature = "plot")]
pub fn write_schedule_figures(
    points: &[SchedulePoint],
    params: &VehicleParams,
    dir: &std::path::Path,
) -> Result<Vec<std::path::PathBuf>, AnalysisError> {
    use crate::plot::{write_figure, Figure, LineStyle, Panel, Series};
    let series =
        |label: String, x: Vec<f64>, y: Vec<f64>, style: LineStyle| Series { label, x, y, style };
    let mut groups: Vec<(ModelKind, f64)> = Vec::new();
    for p in points {
        if !groups.contains(&(p.model, p.mass_kg)) {
            groups.push((p.model, p.mass_kg));
        }
    }
    let of = |g: &(ModelKind, f64)| -> Vec<&SchedulePoint> {
        points
            .iter()
            .filter(|p| (p.model, p.mass_kg) == *g)
            .collect()
    };
    let (m0, m1) = (
        points.iter().map(|p| p.mach).fold(f64::INFINITY, f64::min),
        points
            .iter()
            .map(|p| p.mach)
            .fold(f64::NEG_INFINITY, f64::max),
    );
    let l = &params.limits;
    let limits = |lo: f64, hi: f64| {
        series(
            "limits".into(),
            vec![m0, m1, f64::NAN, m0, m1],
            vec![hi, hi, f64::NAN, lo, lo],
            LineStyle::Dashed,
        )
    };
    let panel = |label: &str, f: fn(&SchedulePoint) -> f64, lim: Option<(f64, f64)>| {
        let mut s: Vec<Series> = groups
            .iter()
            .map(|g| {
                let ps = of(g);
                series(
                    format!("{} {} kg", g.0, g.1),
                    ps.iter().map(|p| p.mach).collect(),
                    ps.iter().map(|p| f(p)).collect(),
                    LineStyle::Solid,
                )
            })
            .collect();
        let bad: Vec<&SchedulePoint> = points.iter().filter(|p| !p.feasible).collect();
        if !bad.is_empty() {
            s.push(series(
                "infeasible (beyond a limit)".into(),
                bad.iter().map(|p| p.mach).collect(),
                bad.iter().map(|p| f(p)).collect(),
                LineStyle::Markers,
            ));
        }
        if let Some((lo, hi)) = lim {
            s.push(limits(lo, hi));
        }
        Panel::new(label, s)
    };
    let trim = Figure {
        title: "trim along the reference schedule h(M)".into(),
        x_label: "Mach".into(),
        panels: vec![
            panel(
                "α [deg]",
                |p| p.alpha_deg,
                Some((l.alpha_min_deg, l.alpha_max_deg)),
            ),
            panel(
                "δ [deg]",
                |p| p.delta_deg,
                Some((l.delta_min_deg, l.delta_max_deg)),
            ),
            panel("η", |p| p.eta, Some((l.eta_min, l.eta_max))),
        ],
        width_px: 1100,
        height_px: 120 + 3 * 220,
    };
    let eig = Figure {
        title: "eigenvalues along the schedule".into(),
        x_label: "Re λ [1/s]".into(),
        panels: vec![Panel::new(
            "Im λ [1/s]",
            groups
                .iter()
                .map(|g| {
                    let ps = of(g);
                    let all: Vec<&Complex> = ps.iter().flat_map(|p| p.eigenvalues.iter()).collect();
                    series(
                        format!("{} {} kg", g.0, g.1),
                        all.iter().map(|c| c.re).collect(),
                        all.iter().map(|c| c.im).collect(),
                        LineStyle::Markers,
                    )
                })
                .collect(),
        )],
        width_px: 900,
        height_px: 700,
    };
    let zero = |f: fn(&SchedulePoint) -> Option<f64>| -> Vec<Series> {
        groups
            .iter()
            .map(|g| {
                let ps = of(g);
                series(
                    format!("{} {} kg", g.0, g.1),
                    ps.iter().map(|p| p.mach).collect(),
                    ps.iter().map(|p| f(p).unwrap_or(f64::NAN)).collect(),
                    LineStyle::Solid,
                )
            })
            .collect()
    };
    // A channel with no right-half-plane zero anywhere is said so on its panel (a zero line)
    // rather than left empty.
    let or_none = |s: Vec<Series>| -> Vec<Series> {
        if s.iter().any(|x| x.y.iter().any(|v| v.is_finite())) {
            s
        } else {
            vec![series(
                "no right-half-plane zero (minimum phase)".into(),
                vec![m0, m1],
                vec![0.0, 0.0],
                LineStyle::Dashed,
            )]
        }
    };
    let zeros = Figure {
        title: "right-half-plane zeros of δ → h (centre of mass) and δ → h_D (point D)".into(),
        x_label: "Mach".into(),
        panels: vec![
            Panel::new("RHP zero of δ → h [1/s]", or_none(zero(|p| p.rhp_zero_h()))),
            Panel::new(
                "RHP zero of δ → h_D [1/s]",
                or_none(zero(|p| p.rhp_zero_h_d())),
            ),
        ],
        width_px: 1100,
        height_px: 120 + 2 * 240,
    };
    let mut paths = Vec::new();
    for (stem, fig) in SCHEDULE_STEMS.iter().zip([trim, eig, zeros]) {
        paths.extend(write_figure(&fig, &dir.join(stem))?);
    }
    Ok(paths)
}
