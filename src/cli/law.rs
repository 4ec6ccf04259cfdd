//! The law a command flies, as the user names it (`--law`, a gains file's `law = "…"`): the
//! one place of the CLI where the laws are a closed set. The workflows themselves take any
//! law through [`LawDesign`]; a command that reaches a workflow the LQR has no capability
//! for yet refuses it by name ([`FlownLaw::builtin`]).

use clap::ValueEnum;
use std::path::PathBuf;
use waverider_analysis::flight::{IntegralLawDesign, LawChoice, PaperLaw};
use waverider_analysis::AnalysisError;
use waverider_design::{DesignError, GainsFile, LawKind, LeverMode};
use waverider_lqr::{LqrDesign, LqrWeights};

/// The control law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LawArg {
    /// The paper's guidance and backstepping.
    Paper,
    /// The paper's law with model-error estimates and integral action.
    Integral,
    /// A gain-scheduled LQR with integral action on altitude and speed (weights: the gains
    /// file's [lqr] table).
    Lqr,
}

impl From<LawArg> for LawKind {
    fn from(l: LawArg) -> LawKind {
        match l {
            LawArg::Paper => LawKind::Paper,
            LawArg::Integral => LawKind::Integral,
            LawArg::Lqr => LawKind::Lqr,
        }
    }
}

/// A law a command flies: the paper's, the integral law, or the LQR of the `waverider-lqr`
/// crate. A command matches on it once and flies each law's own type (monomorphised: no
/// dispatch per control instant).
#[derive(Debug, Clone, PartialEq)]
pub enum FlownLaw {
    /// The paper's law.
    Paper(PaperLaw),
    /// The integral law.
    Integral(IntegralLawDesign),
    /// The LQR.
    Lqr(LqrDesign),
}

impl FlownLaw {
    /// The law's name as parsed.
    pub fn kind(&self) -> LawKind {
        match self {
            FlownLaw::Paper(_) => LawKind::Paper,
            FlownLaw::Integral(_) => LawKind::Integral,
            FlownLaw::Lqr(_) => LawKind::Lqr,
        }
    }

    /// The built-in law, or a typed error naming what `workflow` needs of a law and the LQR
    /// does not provide (yet).
    pub fn builtin(
        self,
        workflow: &'static str,
        capability: &'static str,
    ) -> Result<LawChoice, AnalysisError> {
        match self {
            FlownLaw::Paper(p) => Ok(LawChoice::Paper(p)),
            FlownLaw::Integral(i) => Ok(LawChoice::Integral(i)),
            FlownLaw::Lqr(_) => Err(DesignError::MissingCapability {
                law: waverider_lqr::NAME,
                capability,
                workflow,
            }
            .into()),
        }
    }
}

/// The law of `--law` (or the gains file's `law`) with the gains of `--gains FILE` (or the
/// default file). The file's `[lqr]` table is checked whichever law flies, so that a
/// mistyped weight is refused by name and never silently ignored.
pub fn load_law(
    path: &Option<PathBuf>,
    law: Option<LawKind>,
    lever_mode: LeverMode,
) -> anyhow::Result<FlownLaw> {
    let (file, weights) = match path {
        Some(path) => LqrWeights::read_gains_file(path).map_err(AnalysisError::from)?,
        None => (GainsFile::default(), LqrWeights::default()),
    };
    Ok(match law.unwrap_or(file.law) {
        LawKind::Lqr => FlownLaw::Lqr(LqrDesign { weights }),
        kind => match LawChoice::new(kind, &file, lever_mode)? {
            LawChoice::Paper(p) => FlownLaw::Paper(p),
            LawChoice::Integral(i) => FlownLaw::Integral(i),
        },
    })
}
