//! Errors of scenario loading and resolution.

use foxtail_dynamics::DynamicsError;
use foxtail_model::overrides::OverrideError;
use foxtail_statics::StaticsError;
use thiserror::Error;

/// What can go wrong loading or resolving a scenario. [`ScenarioError::is_bad_input`]
/// separates the user's input (exit 2 in the CLI) from a solver that failed on valid
/// input (exit 1).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("reading scenario {path}: {message}")]
    Read {
        /// The path as given.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The text is not a valid scenario (serde's message names the field, line and column).
    #[error("scenario {origin}: {message}")]
    Parse {
        /// Where the text came from (the path, with the overrides if any).
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// A `--set` override names no field of the scenario.
    #[error("scenario {origin}: {source}")]
    Override {
        /// Where the text came from.
        origin: String,
        /// The override's error.
        source: OverrideError,
    },
    /// A field of the scenario is out of range (found while building the model).
    #[error(transparent)]
    Invalid(#[from] DynamicsError),
    /// A statics solve behind a start failed.
    #[error("{field}: {source}")]
    Statics {
        /// The scenario field whose start needed the solve.
        field: String,
        /// The statics error.
        source: StaticsError,
    },
}

impl ScenarioError {
    /// True when the user's input is at fault (a bad field or value), false when a
    /// solver failed on valid input.
    pub fn is_bad_input(&self) -> bool {
        match self {
            ScenarioError::Statics { source, .. } => !matches!(
                source,
                StaticsError::NotConverged { .. } | StaticsError::QpFailed { .. }
            ),
            ScenarioError::Invalid(DynamicsError::Integration { .. }) => false,
            _ => true,
        }
    }
}
