//! The error type of the model crate.

use thiserror::Error;

/// A number as an error message shows it: plainly in [1e-4, 1e15), in exponent form beyond
/// (`1e308`, not 309 digits), `NaN` and `inf` as Rust writes them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplayNumber(pub f64);

impl std::fmt::Display for DisplayNumber {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        let a = v.abs();
        if v.is_finite() && v != 0.0 && !(1e-4..1e15).contains(&a) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}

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
    #[error("{name} = {}: {reason}", DisplayNumber(*.value))]
    InvalidParameter {
        /// Dotted name of the parameter, as in the vehicle file.
        name: String,
        /// The offending value.
        value: f64,
        /// What it must satisfy.
        reason: String,
    },
    /// A requested operating point or quantity lies outside the model's envelope.
    #[error("{name} = {} is outside the envelope [{min}, {max}]", DisplayNumber(*.value))]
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

#[cfg(test)]
mod tests {
    use super::DisplayNumber;

    #[test]
    fn numbers_in_messages_are_short_beyond_the_plain_range() {
        let shown = |v: f64| DisplayNumber(v).to_string();
        // Plain inside [1e-4, 1e15), exponent form outside, as Rust's `{}` and `{:e}` write.
        assert_eq!(shown(24000.0), "24000");
        assert_eq!(shown(-5.0), "-5");
        assert_eq!(shown(0.001), "0.001");
        assert_eq!(shown(0.0), "0");
        assert_eq!(shown(1e13), "10000000000000");
        assert_eq!(shown(1e308), "1e308");
        assert_eq!(shown(-2.5e-7), "-2.5e-7");
        assert_eq!(shown(18446744073709551616.0), "1.8446744073709552e19");
        assert_eq!(shown(f64::NAN), "NaN");
        assert_eq!(shown(f64::NEG_INFINITY), "-inf");
    }
}
