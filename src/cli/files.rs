//! `waverider gains` and `waverider scenario`: the embedded gains and scenario files, to copy
//! and edit, and a check of one's own.

use super::table::{num, Table};
use super::{load_vehicle, to_json, Cli};
use clap::Args;
use std::path::PathBuf;
use waverider_analysis::scenario::{Scenario, EMBEDDED_SCENARIOS};
use waverider_analysis::AnalysisError;
use waverider_design::{Gains, GainsFile, IntegralGains, LawKind, DEFAULT_GAINS_TOML};
use waverider_lqr::LqrWeights;

/// Show the embedded default gains file, or check a gains file.
///
/// Without --print-default, validates FILE (or the default) and prints the gains: the law it
/// selects (`law = "paper" | "integral" | "lqr"`), the paper's gains, the integral law's
/// `[integral]` table and, for the LQR, its `[lqr]` weights (validated whatever the law).
#[derive(Debug, Args)]
pub struct GainsArgs {
    /// Print the embedded default gains file (TOML, every key documented) and exit.
    #[arg(long)]
    pub print_default: bool,
    /// A gains file to check.
    #[arg(value_name = "FILE", conflicts_with = "print_default")]
    pub file: Option<PathBuf>,
    /// Print the (validated) gains as JSON.
    #[arg(long, conflicts_with = "print_default")]
    pub json: bool,
}

pub fn run_gains(cli: &Cli, a: &GainsArgs) -> anyhow::Result<String> {
    // The gains do not depend on the vehicle, but a vehicle file given is checked: a bad
    // one is refused rather than ignored.
    if cli.vehicle.is_some() {
        load_vehicle(cli)?;
    }
    if a.print_default {
        return Ok(DEFAULT_GAINS_TOML.to_string());
    }
    // The file's [lqr] table is validated too, and shown when the file selects the LQR.
    let (file, weights) = match &a.file {
        Some(path) => LqrWeights::read_gains_file(path).map_err(AnalysisError::from)?,
        None => (GainsFile::default(), LqrWeights::default()),
    };
    let lqr = (file.law == LawKind::Lqr).then_some(&weights);
    if a.json {
        return to_json(&GainsJson {
            law: file.law,
            gains: &file.gains,
            integral: &file.integral,
            lqr,
        });
    }
    let mut text = format!("gains (valid)\n{}", file.to_toml_string());
    if let Some(w) = lqr {
        text.push_str(&format!("\n{}", w.to_toml_table()));
    }
    Ok(text)
}

/// `gains --json`: the paper's gains at the top level (as before the integral law), the
/// law and the `[integral]` table beside them.
#[derive(serde::Serialize)]
struct GainsJson<'a> {
    law: LawKind,
    #[serde(flatten)]
    gains: &'a Gains,
    integral: &'a IntegralGains,
    /// The LQR's weights, when the file selects the LQR.
    #[serde(skip_serializing_if = "Option::is_none")]
    lqr: Option<&'a LqrWeights>,
}

/// List the embedded scenarios, print one as TOML, or check a scenario file.
#[derive(Debug, Args)]
pub struct ScenarioArgs {
    /// Print this embedded scenario's file (TOML) to copy and edit.
    #[arg(long, value_name = "NAME")]
    pub print: Option<String>,
    /// A scenario name or file to check against the vehicle's envelope.
    #[arg(value_name = "NAME|FILE", conflicts_with = "print")]
    pub scenario: Option<String>,
    /// Print the (validated) scenario as JSON.
    #[arg(long, conflicts_with = "print")]
    pub json: bool,
}

pub fn run_scenario(cli: &Cli, a: &ScenarioArgs) -> anyhow::Result<String> {
    if let Some(name) = &a.print {
        return match EMBEDDED_SCENARIOS.iter().find(|(n, _)| n == name) {
            Some((_, text)) => Ok(text.to_string()),
            None => Err(AnalysisError::NoEmbeddedScenario {
                name: name.clone(),
                embedded: EMBEDDED_SCENARIOS.map(|(n, _)| n.to_string()).to_vec(),
            }
            .into()),
        };
    }
    let params = load_vehicle(cli)?;
    let names: Vec<&str> = match &a.scenario {
        Some(s) => vec![s.as_str()],
        None => EMBEDDED_SCENARIOS.iter().map(|(n, _)| *n).collect(),
    };
    let scenarios = names
        .iter()
        .map(|n| Scenario::load(n, &params))
        .collect::<Result<Vec<_>, _>>()?;
    if a.json {
        return to_json(&scenarios);
    }
    let mut t = Table::new(&["name", "start", "references", "duration_s", "description"]);
    for s in &scenarios {
        t.push(vec![
            s.name.clone(),
            format!(
                "{:?} {} m, Mach {}",
                s.start.kind,
                num(s.start.altitude_m),
                num(s.start.mach)
            ),
            s.references.len().to_string(),
            num(s.duration_s),
            s.description.clone(),
        ]);
    }
    Ok(format!("scenarios (valid)\n{}", t.render()))
}
