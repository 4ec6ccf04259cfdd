//! # waverider-analysis
//!
//! What users run on the vehicle and its control law: closed-loop simulation against the
//! simulated ("truth") vehicle ([`sim`]), scenarios ([`scenario`]), integrators
//! ([`integrate`]), figures ([`plot`]) and output files ([`output`]).
#![warn(missing_docs)]

pub mod error;
pub mod figures;
pub mod integrate;
pub mod output;
pub mod plot;
pub mod scenario;
pub mod sim;

pub use error::AnalysisError;
