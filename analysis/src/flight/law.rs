//! How a workflow builds the law of each flight it flies: [`LawDesign`].
//!
//! Workflows that fly many flights (campaigns, tuning validation, the report) build a
//! fresh law per flight: the controller's model scaled by that flight's model-error case,
//! at the scenario's start mass, tracking its first reference. A [`LawDesign`] is that
//! recipe, so a workflow takes "the law" as a parameter without knowing which law it is.
//! [`PaperLaw`] is the paper's guidance and backstepping with given gains.

use super::start::build_control_law;
use crate::error::AnalysisError;
use crate::scenario::Scenario;
use waverider_design::{ControlLaw, FlightLaw, Gains, LeverMode};
use waverider_model::{ModelScaling, VehicleParams};

/// A recipe for the law of one flight.
pub trait LawDesign: Sync {
    /// The law it builds.
    type Law: FlightLaw<Gain = f64> + Clone;

    /// The law for `scenario` on `params`' design model scaled by `case` (the controller's
    /// model error), at the scenario's start mass and first reference.
    fn build(
        &self,
        params: &VehicleParams,
        scenario: &Scenario,
        case: &ModelScaling,
    ) -> Result<Self::Law, AnalysisError>;
}

/// The paper's law ([`ControlLaw`]) with `gains` and the lever chosen by `lever_mode`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperLaw {
    /// The gains.
    pub gains: Gains,
    /// How the lever of point D is chosen (Remark 3; default: frozen at V₀).
    pub lever_mode: LeverMode,
}

impl PaperLaw {
    /// The paper's law with `gains` and the paper's lever l_e(V₀).
    pub fn new(gains: Gains) -> PaperLaw {
        PaperLaw {
            gains,
            lever_mode: LeverMode::Reference,
        }
    }
}

impl LawDesign for PaperLaw {
    type Law = ControlLaw;

    fn build(
        &self,
        params: &VehicleParams,
        scenario: &Scenario,
        case: &ModelScaling,
    ) -> Result<ControlLaw, AnalysisError> {
        build_control_law(params, scenario, case, self.gains, self.lever_mode)
    }
}
