//! `waverider lever`.

use super::table::{num, KeyValues};
use super::{load_vehicle, to_json, Cli, ModelArg};
use clap::Args;
use serde::Serialize;
use waverider_analysis::operating_point::altitude_or_reference;
use waverider_analysis::OperatingPoint;
use waverider_model::{lever_at, LeverReport, LimitViolation, ModelKind, TrimSettings};

/// The reduction-point lever l_e (14) at a trim, with the partials it is built from.
///
/// l_e = −J (∂L/∂δ) / (m ∂M_y/∂δ) at the level-flight equilibrium, and the elevator's
/// effect on γ̇ before and on γ̇_D = γ̇ + l_e (q̇ V − q V̇)/V² after the change of point.
///
/// The default altitude follows the paper's reference schedule: 20 km at Mach 4 to 30 km
/// at Mach 8, linear in Mach (h = 20000 + 2500 (M − 4) m), clamped to [20 km, 30 km] and
/// to the vehicle's envelope. The lever exists whether or not the equilibrium is feasible:
/// an equilibrium beyond a limit (e.g. η > 1) is used and the violation is reported.
#[derive(Debug, Args)]
pub struct LeverArgs {
    /// Mach number.
    #[arg(long, value_name = "X", allow_hyphen_values = true)]
    pub mach: f64,
    /// Altitude, m [default: the reference schedule above].
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub altitude: Option<f64>,
    /// Mass, kg [default: the vehicle file's initial mass].
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    pub mass: Option<f64>,
    /// Model to evaluate.
    #[arg(long, value_enum, default_value_t = ModelArg::Design)]
    pub model: ModelArg,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Serialize)]
struct LeverJson {
    model: ModelKind,
    altitude_m: f64,
    altitude_source: &'static str,
    mach: f64,
    speed_mps: f64,
    mass_kg: f64,
    alpha_deg: f64,
    delta_deg: f64,
    eta: f64,
    trim_feasible: bool,
    violations: Vec<LimitViolation>,
    #[serde(flatten)]
    lever: LeverReport,
}

pub fn run(cli: &Cli, a: &LeverArgs) -> anyhow::Result<String> {
    let params = load_vehicle(cli)?;
    let kind: ModelKind = a.model.into();
    let (altitude, source) = altitude_or_reference(&params, a.altitude, a.mach)?;
    let op = OperatingPoint::new(&params, altitude, a.mach, a.mass);
    let (vehicle, point, violations) = op.equilibrium(&params, kind, &TrimSettings::default())?;
    let lever = lever_at(&vehicle, &point.state(), &point.input());
    let doc = LeverJson {
        model: kind,
        altitude_m: altitude,
        altitude_source: source,
        mach: a.mach,
        speed_mps: point.speed_mps,
        mass_kg: point.mass_kg,
        alpha_deg: point.alpha_rad.to_degrees(),
        delta_deg: point.delta_rad.to_degrees(),
        eta: point.eta,
        trim_feasible: violations.is_empty(),
        violations,
        lever,
    };
    if a.json {
        return to_json(&doc);
    }
    let mut t = KeyValues::default();
    t.row(
        "altitude",
        format!("{} ({})", num(doc.altitude_m), source),
        "m",
    )
    .row("Mach", num(doc.mach), "")
    .row("mass", num(doc.mass_kg), "kg")
    .row("trim alpha", format!("{:.4}", doc.alpha_deg), "deg")
    .row("trim delta", format!("{:.4}", doc.delta_deg), "deg")
    .row("trim eta", format!("{:.5}", doc.eta), "")
    .row(
        "lever l_e",
        format!("{:.5}", lever.lever_m),
        "m (ahead of the CoM)",
    )
    .row("dL/ddelta", num(lever.dlift_ddelta_n_per_rad), "N/rad")
    .row(
        "dM_y/ddelta",
        num(lever.dmoment_ddelta_nm_per_rad),
        "N m/rad",
    );
    if let Some(c) = lever.cl_delta_per_rad {
        t.row("dC_L/ddelta (L = qbar S_ref S(V) C_L)", num(c), "1/rad");
    }
    if let Some(c) = lever.cm_delta_per_rad {
        t.row("dC_m/ddelta", num(c), "1/rad");
    }
    t.row(
        "dgamma_dot/ddelta (before, CoM)",
        format!("{:.6e}", lever.dgamma_dot_ddelta),
        "1/s per rad",
    )
    .row(
        "dgamma_D_dot/ddelta (after, point D)",
        format!("{:.3e}", lever.dgamma_d_dot_ddelta),
        "1/s per rad",
    );
    let mut s = t.render(&format!("lever of the reduction point D ({kind} model)"));
    for v in &doc.violations {
        s.push_str(&format!(
            "  note: this equilibrium is not a feasible trim: {v}\n"
        ));
    }
    Ok(s)
}
