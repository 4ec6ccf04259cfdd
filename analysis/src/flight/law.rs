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
use waverider_design::{
    AnyLaw, ControlLaw, FlightLaw, Gains, GainsFile, IntegralGains, IntegralLaw, LawKind, LeverMode,
};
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

/// The integral law ([`IntegralLaw`], `docs/integral-law.md`): the paper's law with `gains`
/// and the estimates' `integral` gains, the estimates starting at zero in every flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegralLawDesign {
    /// The paper's gains underneath.
    pub gains: Gains,
    /// The estimates' gains and bounds.
    pub integral: IntegralGains,
    /// How the lever of point D is chosen.
    pub lever_mode: LeverMode,
}

impl LawDesign for IntegralLawDesign {
    type Law = IntegralLaw;

    fn build(
        &self,
        params: &VehicleParams,
        scenario: &Scenario,
        case: &ModelScaling,
    ) -> Result<IntegralLaw, AnalysisError> {
        let paper = build_control_law(params, scenario, case, self.gains, self.lever_mode)?;
        Ok(IntegralLaw::new(paper, self.integral)?)
    }
}

/// The law a gains file (or `--law`) selects, as one [`LawDesign`] whose flights fly an
/// [`AnyLaw`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LawChoice {
    /// The paper's law.
    Paper(PaperLaw),
    /// The integral law.
    Integral(IntegralLawDesign),
}

impl LawChoice {
    /// The law `kind` with the gains of `file` and the lever `lever_mode`. The LQR is not
    /// one of this crate's laws (the `waverider-lqr` crate builds it through the public
    /// traits): asked for here, it is refused by name.
    pub fn new(
        kind: LawKind,
        file: &GainsFile,
        lever_mode: LeverMode,
    ) -> Result<LawChoice, AnalysisError> {
        Ok(match kind {
            LawKind::Paper => LawChoice::Paper(PaperLaw {
                gains: file.gains,
                lever_mode,
            }),
            LawKind::Integral => LawChoice::Integral(IntegralLawDesign {
                gains: file.gains,
                integral: file.integral,
                lever_mode,
            }),
            LawKind::Lqr => {
                return Err(waverider_design::DesignError::Law {
                    law: "lqr",
                    message: "not one of the analysis crate's built-in laws: the front end \
                              builds it with waverider_lqr::LqrDesign"
                        .into(),
                }
                .into())
            }
        })
    }

    /// Which law.
    pub fn kind(&self) -> LawKind {
        match self {
            LawChoice::Paper(_) => LawKind::Paper,
            LawChoice::Integral(_) => LawKind::Integral,
        }
    }

    /// The paper's gains (of the law itself, or underneath the integral law).
    pub fn gains(&self) -> &Gains {
        match self {
            LawChoice::Paper(p) => &p.gains,
            LawChoice::Integral(i) => &i.gains,
        }
    }
}

impl LawDesign for LawChoice {
    type Law = AnyLaw;

    fn build(
        &self,
        params: &VehicleParams,
        scenario: &Scenario,
        case: &ModelScaling,
    ) -> Result<AnyLaw, AnalysisError> {
        Ok(match self {
            LawChoice::Paper(p) => AnyLaw::Paper(p.build(params, scenario, case)?),
            LawChoice::Integral(i) => AnyLaw::Integral(i.build(params, scenario, case)?),
        })
    }
}
