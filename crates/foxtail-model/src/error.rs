//! Errors raised while building or validating a model.

use thiserror::Error;

/// Everything that can be wrong with a model description.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// A numeric field is outside its physical range.
    #[error("invalid value for `{field}`: {value} ({requirement})")]
    OutOfRange {
        /// Dotted path of the offending field, as written in the config.
        field: String,
        /// The value that was given.
        value: f64,
        /// What the value must satisfy, phrased as a fix.
        requirement: &'static str,
    },
    /// The JSON could not be parsed or has unknown or missing fields.
    #[error("config error: {message}")]
    Parse {
        /// serde_json's message, which names the field and the position.
        message: String,
    },
}

impl ModelError {
    /// Shorthand for an out-of-range error.
    pub fn out_of_range(field: impl Into<String>, value: f64, requirement: &'static str) -> Self {
        ModelError::OutOfRange {
            field: field.into(),
            value,
            requirement,
        }
    }
}

/// Check that `value` is finite and strictly positive.
pub(crate) fn positive(field: &str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ModelError::out_of_range(
            field,
            value,
            "must be a finite number > 0",
        ))
    }
}

/// Check that `value` is finite and not negative.
pub(crate) fn non_negative(field: &str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ModelError::out_of_range(
            field,
            value,
            "must be a finite number >= 0",
        ))
    }
}
