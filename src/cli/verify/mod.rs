//! `waverider verify`: where the Lyapunov certificate holds, where it fails and why.

use crate::cli::Cli;
use clap::{Args, Subcommand};
use serde::Serialize;

/// Verify the decrease of the Lyapunov functions W₀ (29), W₁ (35), W₂ (38).
#[derive(Debug, Args)]
pub struct VerifyArgs {
    #[command(subcommand)]
    pub command: VerifyCommand,
}

/// The checks.
#[derive(Debug, Subcommand)]
pub enum VerifyCommand {
    Flight(FlightArgs),
    Region(RegionArgs),
    Certify(CertifyArgs),
    CheckCertificate(CheckCertificateArgs),
}

/// Runs the subcommand: each lives in its own file (`flight.rs`, `region.rs`, `certify.rs`).
pub fn run(cli: &Cli, a: &VerifyArgs) -> anyhow::Result<String> {
    match &a.command {
        VerifyCommand::Flight(f) => run_flight(cli, f),
        VerifyCommand::Region(r) => run_region(cli, r),
        VerifyCommand::Certify(c) => run_certify(cli, c),
        VerifyCommand::CheckCertificate(c) => run_check_certificate(cli, c),
    }
}

/// Intervals listed in the table at most, the largest rises (all are in the JSON).
const TABLE_INTERVALS: usize = 20;

/// A unit enum's serde name (`feedback-form`, …).
fn serde_plain<T: Serialize>(v: &T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|j| j.as_str().map(str::to_string))
        .unwrap_or_default()
}

mod certify;
mod flight;
mod region;

use certify::{run_certify, run_check_certificate, CertifyArgs, CheckCertificateArgs};
use flight::{run_flight, FlightArgs};
use region::{run_region, RegionArgs, RegionProblemArgs};
