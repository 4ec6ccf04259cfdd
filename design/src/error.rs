//! The error type of the design crate.

use thiserror::Error;

/// Errors of the control-law layer.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DesignError {
    /// A gains file could not be parsed (syntax, unknown or missing key).
    #[error("gains file {source_name}: {message}")]
    Parse {
        /// Where the text came from.
        source_name: String,
        /// The parser's message, naming the key.
        message: String,
    },
    /// A gain or setting has an unusable value.
    #[error("{name} = {}: {reason}", waverider_model::error::DisplayNumber(*.value))]
    InvalidSetting {
        /// Name of the setting, as in the file.
        name: String,
        /// The offending value.
        value: f64,
        /// What it must satisfy.
        reason: String,
    },
    /// An analysis needs a capability the law does not have (see
    /// [`crate::FlightLaw::paper_structure`]).
    #[error("{workflow} needs a capability that law {law:?} does not have: {capability}")]
    MissingCapability {
        /// The law's name.
        law: &'static str,
        /// The capability asked for.
        capability: &'static str,
        /// The workflow that asked.
        workflow: &'static str,
    },
    /// A law of its own (a user's, or one written only through the public traits such as
    /// the LQR) could not do what was asked: `message` says what, with the quantity and its
    /// value.
    #[error("law {law:?}: {message}")]
    Law {
        /// The law's name.
        law: &'static str,
        /// What failed.
        message: String,
    },
    /// The model layer refused something (reference outside the envelope, …).
    #[error(transparent)]
    Model(#[from] waverider_model::ModelError),
}
