//! The error type of the model crate.

use thiserror::Error;

/// Everything that can go wrong in the model layer: bad parameters, requests outside the
/// envelope, and trims that fail or violate a limit.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// A vehicle file could not be parsed (syntax, unknown key, missing key, wrong type).
    #[error("vehicle file {source_name}: {message}")]
    Parse {
        /// Where the text came from (a path or "embedded default").
        source_name: String,
        /// The parser's message, naming the key.
        message: String,
    },
    /// A parameter has a value the model cannot use.
    #[error("{name} = {value}: {reason}")]
    InvalidParameter {
        /// Dotted name of the parameter, as in the vehicle file.
        name: String,
        /// The offending value.
        value: f64,
        /// What it must satisfy.
        reason: String,
    },
    /// A requested operating point or quantity lies outside the model's envelope.
    #[error("{name} = {value} is outside the envelope [{min}, {max}]")]
    OutOfEnvelope {
        /// Name of the quantity, with its unit.
        name: String,
        /// Requested value.
        value: f64,
        /// Lowest accepted value.
        min: f64,
        /// Highest accepted value.
        max: f64,
    },
}

impl ModelError {
    /// Checks that `value` is finite and lies in `[min, max]`.
    pub fn check_range(name: &str, value: f64, min: f64, max: f64) -> Result<(), ModelError> {
        if value.is_finite() && value >= min && value <= max {
            Ok(())
        } else {
            Err(ModelError::OutOfEnvelope {
                name: name.to_string(),
                value,
                min,
                max,
            })
        }
    }
}
