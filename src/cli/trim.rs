//! `waverider trim`.

use super::table::{num, KeyValues};
use super::{load_vehicle, to_json, Cli, OperatingPointArgs};
use clap::Args;
use serde::Serialize;
use waverider_analysis::{OperatingPoint, TrimReport};
use waverider_model::{ModelKind, TrimSettings};

/// Trim the vehicle in level flight at an altitude and Mach number.
///
/// Solves V̇ = γ̇ = q̇ = 0 at γ = 0, q = 0 for (α, η, δ) by Newton's method with exact
/// Jacobians.
/// A trim that needs a throttle above 1 or an elevator beyond its travel is refused
/// (exit 1) with the violated limit named.
#[derive(Debug, Args)]
pub struct TrimArgs {
    #[command(flatten)]
    pub point: OperatingPointArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The JSON document of `waverider trim`.
#[derive(Debug, Serialize)]
pub struct TrimJson {
    pub model: ModelKind,
    pub altitude_m: f64,
    pub mach: Option<f64>,
    pub speed_mps: f64,
    pub mass_kg: f64,
    pub alpha_deg: f64,
    pub theta_deg: f64,
    pub gamma_deg: f64,
    pub delta_deg: f64,
    pub eta: f64,
    pub lift_to_drag: f64,
    pub lift_n: f64,
    pub drag_n: f64,
    pub thrust_n: f64,
    pub dynamic_pressure_pa: Option<f64>,
    pub residual_norm: f64,
    pub iterations: usize,
}

impl TrimJson {
    pub fn new(model: ModelKind, r: &TrimReport) -> TrimJson {
        let p = &r.point;
        TrimJson {
            model,
            altitude_m: p.altitude_m,
            mach: r.mach,
            speed_mps: p.speed_mps,
            mass_kg: p.mass_kg,
            alpha_deg: p.alpha_rad.to_degrees(),
            theta_deg: p.alpha_rad.to_degrees(),
            gamma_deg: 0.0,
            delta_deg: p.delta_rad.to_degrees(),
            eta: p.eta,
            lift_to_drag: r.lift_to_drag,
            lift_n: r.lift_n,
            drag_n: r.drag_n,
            thrust_n: r.thrust_n,
            dynamic_pressure_pa: r.dynamic_pressure_pa,
            residual_norm: p.residual_norm,
            iterations: p.iterations,
        }
    }

    pub fn table(&self) -> String {
        let mut t = KeyValues::default();
        t.row("altitude", num(self.altitude_m), "m")
            .row("Mach", or_dash(self.mach), "")
            .row("speed", num(self.speed_mps), "m/s")
            .row("mass", num(self.mass_kg), "kg")
            .row("alpha = theta", format!("{:.4}", self.alpha_deg), "deg")
            .row("elevator delta", format!("{:.4}", self.delta_deg), "deg")
            .row("throttle eta", format!("{:.5}", self.eta), "")
            .row("lift / drag", format!("{:.4}", self.lift_to_drag), "")
            .row("lift", num(self.lift_n), "N")
            .row("drag", num(self.drag_n), "N")
            .row("thrust", num(self.thrust_n), "N")
            .row("dynamic pressure", or_dash(self.dynamic_pressure_pa), "Pa")
            .row(
                "residual |(dV, dgamma, dq)|",
                format!("{:.2e}", self.residual_norm),
                "SI",
            )
            .row("Newton iterations", self.iterations, "");
        t.render(&format!("trim ({} model, level flight)", self.model))
    }
}

/// A number as the tables print it, or `-` when there is none.
fn or_dash(x: Option<f64>) -> String {
    x.map(num).unwrap_or_else(|| "-".into())
}

pub fn run(cli: &Cli, a: &TrimArgs) -> anyhow::Result<String> {
    let params = load_vehicle(cli)?;
    let kind: ModelKind = a.point.model.into();
    let op = OperatingPoint::new(&params, a.point.altitude, a.point.mach, a.point.mass);
    let report = op.trim_report(&params, kind, &TrimSettings::default())?;
    let doc = TrimJson::new(kind, &report);
    if a.json {
        to_json(&doc)
    } else {
        Ok(doc.table())
    }
}
