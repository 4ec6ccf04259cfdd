//! `waverider vehicle`.

use super::table::{num, KeyValues};
use super::{load_vehicle, to_json, Cli};
use clap::Args;
use waverider_model::DEFAULT_VEHICLE_TOML;

/// Show the embedded default vehicle file, or check and summarise a vehicle file.
///
/// Without --print-default, validates the file given with --vehicle (or the embedded
/// default) and prints a summary.
#[derive(Debug, Args)]
pub struct VehicleArgs {
    /// Print the embedded default vehicle file (TOML, every key documented) and exit.
    #[arg(long)]
    pub print_default: bool,
    /// Print the (validated) vehicle parameters as JSON.
    #[arg(long, conflicts_with = "print_default")]
    pub json: bool,
}

pub fn run(cli: &Cli, a: &VehicleArgs) -> anyhow::Result<String> {
    if a.print_default {
        return Ok(DEFAULT_VEHICLE_TOML.to_string());
    }
    let p = load_vehicle(cli)?;
    if a.json {
        return to_json(&p);
    }
    let source = cli
        .vehicle
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "embedded default".into());
    let mut t = KeyValues::default();
    t.row("name", &p.name, "")
        .row("source", source, "")
        .row("initial mass", num(p.mass.initial_kg), "kg")
        .row("dry mass", num(p.mass.dry_kg), "kg")
        .row(
            "pitch inertia J0",
            num(p.mass.pitch_inertia_kg_m2),
            "kg m^2",
        )
        .row("reference length", num(p.geometry.reference_length_m), "m")
        .row("reference area", num(p.geometry.reference_area_m2), "m^2")
        .row(
            "altitude envelope",
            format!(
                "{} .. {}",
                p.envelope.altitude_min_m, p.envelope.altitude_max_m
            ),
            "m",
        )
        .row(
            "Mach envelope",
            format!("{} .. {}", p.envelope.mach_min, p.envelope.mach_max),
            "",
        )
        .row(
            "alpha limits",
            format!("{} .. {}", p.limits.alpha_min_deg, p.limits.alpha_max_deg),
            "deg",
        )
        .row(
            "delta limits",
            format!("{} .. {}", p.limits.delta_min_deg, p.limits.delta_max_deg),
            "deg",
        )
        .row(
            "eta limits",
            format!("{} .. {}", p.limits.eta_min, p.limits.eta_max),
            "",
        );
    Ok(t.render("vehicle file: valid"))
}
