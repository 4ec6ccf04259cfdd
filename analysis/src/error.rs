//! The error type of the analysis crate.

use thiserror::Error;
use waverider_design::DesignError;
use waverider_model::{ManifoldError, ModelError, TrimError};

/// Everything that can go wrong in the analysis layer, wrapping the layers below.
#[derive(Debug, Error)]
pub enum AnalysisError {
    /// Bad parameters or a request outside the envelope.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A trim that failed, or violates a limit.
    #[error(transparent)]
    Trim(#[from] TrimError),
    /// A trim manifold that could not be traced.
    #[error(transparent)]
    Manifold(#[from] ManifoldError),
    /// A linear-algebra failure (eigenvalues, zeros).
    #[error(transparent)]
    Linear(#[from] crate::modes::LinearError),
    /// The control law refused a setting or reference.
    #[error(transparent)]
    Design(#[from] DesignError),
    /// A user-supplied value is unusable.
    #[error("{name} = {}: {reason}", waverider_model::error::DisplayNumber(*.value))]
    InvalidInput {
        /// Name of the quantity, with its unit.
        name: String,
        /// The value given.
        value: f64,
        /// What it must satisfy.
        reason: String,
    },
    /// A user-supplied text (a path, a name, `I/N`) is unusable: quoted as given.
    #[error("{name} = {value:?}: {reason}")]
    InvalidText {
        /// Name of the option or quantity.
        name: String,
        /// The text given.
        value: String,
        /// What it must satisfy.
        reason: String,
    },
    /// A request is refused for a reason that is not one value (a missing option, a file
    /// that does not parse, settings that do not go together).
    #[error("{what}: {reason}")]
    Refused {
        /// What is refused (an option, a file).
        what: String,
        /// Why.
        reason: String,
    },
    /// A scenario name that is neither embedded nor an existing file.
    #[error("scenario {name:?} is neither an embedded scenario ({}) nor an existing file", .embedded.join(", "))]
    UnknownScenario {
        /// The name given.
        name: String,
        /// The embedded scenarios.
        embedded: Vec<String>,
    },
    /// `--print NAME` of a scenario that is not embedded.
    #[error("no embedded scenario {name:?} (embedded: {})", .embedded.join(", "))]
    NoEmbeddedScenario {
        /// The name given.
        name: String,
        /// The embedded scenarios.
        embedded: Vec<String>,
    },
    /// A model-error case that is neither built in nor defined by the scenario.
    #[error("unknown case {name:?} (known: {})", .known.join(", "))]
    UnknownCase {
        /// The name given.
        name: String,
        /// The built-in and the scenario's cases.
        known: Vec<String>,
    },
    /// A scenario file that cannot be read or parsed.
    #[error("scenario file {source_name}: {message}")]
    ScenarioFile {
        /// The file (or embedded name).
        source_name: String,
        /// What is wrong, with the parser's location.
        message: String,
    },
    /// A scenario that parses but is not a usable flight (missing start values, no
    /// reference, a built-in case redefined).
    #[error("scenario {scenario}: {message}")]
    InvalidScenario {
        /// The scenario's name.
        scenario: String,
        /// What is wrong.
        message: String,
    },
    /// Figures asked of a run whose trajectory was not recorded.
    #[error("no figures for {run}: the trajectory was not recorded")]
    NothingRecorded {
        /// The run (scenario, case, plant).
        run: String,
    },
    /// The integrator failed.
    #[error(transparent)]
    Integrate(#[from] crate::integrate::IntegrateError),
    /// Writing an output file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A certificate that cannot exist for the law asked for, with the measurement that
    /// shows it (a failed computation, exit code 1).
    #[error("no certificate of strict decrease for the {law} law: {reason}")]
    NotCertifiable {
        /// The law.
        law: String,
        /// Why, with the figures measured.
        reason: String,
    },
    /// The computation was asked to stop ([`crate::interrupt::request`]: Ctrl-C, SIGTERM,
    /// Python's `KeyboardInterrupt`) before it finished: no result; every file already
    /// written is whole, none is half-written (a campaign keeps its finished runs).
    #[error("interrupted before the end: no result (the files already written are whole; a campaign keeps its finished runs for --resume)")]
    Interrupted,
}

impl AnalysisError {
    /// [`AnalysisError::InvalidInput`]: the quantity `name`, its `value` and why it is
    /// refused.
    pub fn invalid_input(name: impl Into<String>, value: f64, reason: impl Into<String>) -> Self {
        AnalysisError::InvalidInput {
            name: name.into(),
            value,
            reason: reason.into(),
        }
    }

    /// [`AnalysisError::InvalidText`]: the option or quantity `name`, the `value` as given
    /// and why it is refused.
    pub fn invalid_text(
        name: impl Into<String>,
        value: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        AnalysisError::InvalidText {
            name: name.into(),
            value: value.into(),
            reason: reason.into(),
        }
    }

    /// [`AnalysisError::Refused`]: `what` is refused, and why.
    pub fn refused(what: impl Into<String>, reason: impl Into<String>) -> Self {
        AnalysisError::Refused {
            what: what.into(),
            reason: reason.into(),
        }
    }

    /// `true` when the error is the user's request (bad file, out of range, NaN, unknown
    /// name; exit code 2), `false` when a computation on a valid request failed (no trim, no
    /// convergence, I/O; exit code 1).
    pub fn is_bad_input(&self) -> bool {
        match self {
            AnalysisError::Model(_)
            | AnalysisError::Design(_)
            | AnalysisError::InvalidInput { .. }
            | AnalysisError::InvalidText { .. }
            | AnalysisError::Refused { .. }
            | AnalysisError::UnknownScenario { .. }
            | AnalysisError::NoEmbeddedScenario { .. }
            | AnalysisError::UnknownCase { .. }
            | AnalysisError::ScenarioFile { .. }
            | AnalysisError::InvalidScenario { .. }
            | AnalysisError::NothingRecorded { .. } => true,
            AnalysisError::Trim(t) => matches!(t, TrimError::Request(_)),
            AnalysisError::Manifold(m) => matches!(m, ManifoldError::Request(_)),
            AnalysisError::Integrate(crate::integrate::IntegrateError::InvalidSettings {
                ..
            }) => true,
            AnalysisError::Linear(_)
            | AnalysisError::Integrate(_)
            | AnalysisError::Io { .. }
            | AnalysisError::NotCertifiable { .. }
            | AnalysisError::Interrupted => false,
        }
    }
}

/// An error and its sources on one line (`context: cause`), a source left out where the
/// line already ends with it (transparent wrappers): the message the CLI prints after
/// `error: ` and the Python package raises.
pub fn one_line(e: &(dyn std::error::Error + 'static)) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut cause = Some(e);
    while let Some(c) = cause {
        let s = c.to_string().replace('\n', " ");
        if !parts.last().is_some_and(|last| last.ends_with(&s)) {
            parts.push(s);
        }
        cause = c.source();
    }
    parts.join(": ")
}
