//! Errors of the dynamics crate.

use thiserror::Error;

use crate::radau::IntegrationError;

/// What can go wrong building or running a simulation.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DynamicsError {
    /// A scenario field is invalid.
    #[error("invalid scenario field `{field}`: {reason}")]
    InvalidConfig {
        /// Dotted path of the field.
        field: String,
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// The bristle model rejected a value.
    #[error(transparent)]
    Model(#[from] foxtail_model::ModelError),
    /// The integrator failed.
    #[error("integration failed at t = {t_s:.6} s: {source}")]
    Integration {
        /// Time of failure, s.
        t_s: f64,
        /// The integrator's error.
        source: IntegrationError,
    },
}
