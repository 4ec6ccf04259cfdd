//! Argument definitions (clap derive) and dispatch, one file per command.

pub mod error;
mod files;
pub(crate) mod law;
mod lever;
mod linearize;
mod manifold;
mod montecarlo;
mod report;
mod schedule;
mod simulate;
mod table;
mod trim;
mod tune;
mod vehicle_file;
mod verify;

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use waverider_model::{ModelKind, VehicleParams};

/// Control-design workbench for an airbreathing hypersonic vehicle (Poulain et al.,
/// AIAA 2009-7290).
///
/// Lengths are in metres, speeds in Mach, masses in kg, angles in degrees on the command
/// line (radians in matrices). Every command prints a table, or JSON with --json.
/// Exit codes: 0 success, 2 bad input, 1 a computation that failed.
#[derive(Debug, Parser)]
#[command(name = "waverider", version, propagate_version = true)]
pub struct Cli {
    /// Vehicle file (TOML) to use instead of the embedded default
    /// (`waverider vehicle --print-default` shows its format).
    #[arg(long, global = true, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,

    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    // Each command's help text is the doc comment of its argument struct.
    Trim(trim::TrimArgs),
    Manifold(manifold::ManifoldArgs),
    Lever(lever::LeverArgs),
    Linearize(linearize::LinearizeArgs),
    Simulate(simulate::SimulateArgs),
    Gains(files::GainsArgs),
    Scenario(files::ScenarioArgs),
    Vehicle(vehicle_file::VehicleArgs),
    Verify(verify::VerifyArgs),
    Schedule(schedule::ScheduleArgs),
    Montecarlo(montecarlo::MonteCarloArgs),
    Tune(tune::TuneArgs),
    Report(report::ReportArgs),
}

/// Which built-in model to evaluate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelArg {
    /// The control-oriented design model (what the controller knows).
    Design,
    /// The simulation ("truth") model: tables, nonlinear inlet, thrust moment.
    Truth,
}

impl From<ModelArg> for ModelKind {
    fn from(m: ModelArg) -> Self {
        match m {
            ModelArg::Design => ModelKind::Design,
            ModelArg::Truth => ModelKind::Truth,
        }
    }
}

/// The level-flight operating point shared by `trim` and `linearize`.
#[derive(Debug, clap::Args)]
pub struct OperatingPointArgs {
    /// Altitude, m.
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub altitude: f64,
    /// Mach number.
    #[arg(long, value_name = "X", allow_hyphen_values = true)]
    pub mach: f64,
    /// Mass, kg [default: the vehicle file's initial mass].
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    pub mass: Option<f64>,
    /// Model to evaluate.
    #[arg(long, value_enum, default_value_t = ModelArg::Design)]
    pub model: ModelArg,
}

/// Loads the vehicle file named by `--vehicle`, or the embedded default.
pub fn load_vehicle(cli: &Cli) -> anyhow::Result<VehicleParams> {
    match &cli.vehicle {
        Some(path) => Ok(VehicleParams::from_file(path)?),
        None => Ok(VehicleParams::default_vehicle()),
    }
}

/// The paths a command wrote, as the `files` it prints and puts in its JSON.
pub(crate) fn file_names(paths: &[std::path::PathBuf]) -> impl Iterator<Item = String> + '_ {
    paths.iter().map(|p| p.display().to_string())
}

/// Pretty JSON with a trailing newline.
pub fn to_json<T: serde::Serialize>(value: &T) -> anyhow::Result<String> {
    Ok(serde_json::to_string_pretty(value)? + "\n")
}

/// Runs the command and returns what to print on stdout.
pub fn run(cli: &Cli) -> anyhow::Result<String> {
    match &cli.command {
        Command::Trim(a) => trim::run(cli, a),
        Command::Manifold(a) => manifold::run(cli, a),
        Command::Lever(a) => lever::run(cli, a),
        Command::Linearize(a) => linearize::run(cli, a),
        Command::Simulate(a) => simulate::run(cli, a),
        Command::Gains(a) => files::run_gains(cli, a),
        Command::Scenario(a) => files::run_scenario(cli, a),
        Command::Vehicle(a) => vehicle_file::run(cli, a),
        Command::Verify(a) => verify::run(cli, a),
        Command::Schedule(a) => schedule::run(cli, a),
        Command::Montecarlo(a) => montecarlo::run(cli, a),
        Command::Tune(a) => tune::run(cli, a),
        Command::Report(a) => report::run(cli, a),
    }
}
