//! Errors of the paper studies.

use thiserror::Error;

/// Why a study could not run.
#[derive(Debug, Error)]
pub enum PaperError {
    /// A study config could not be read.
    #[error("cannot read {path}: {message}")]
    Read {
        /// File.
        path: String,
        /// The I/O error.
        message: String,
    },
    /// A study config is invalid (unknown field, bad value).
    #[error("{path}: {message}")]
    Config {
        /// File.
        path: String,
        /// What is wrong, naming the field.
        message: String,
    },
    /// A scenario the study runs could not be loaded or resolved.
    #[error("{file}: {source}")]
    Scenario {
        /// Scenario file.
        file: String,
        /// The error.
        source: foxtail_scenario::ScenarioError,
    },
    /// A bristle config the study builds is invalid.
    #[error("bristle config: {0}")]
    Model(#[from] foxtail_model::ModelError),
    /// A statics solve failed where the study needs its result.
    #[error("statics: {what}: {source}")]
    Statics {
        /// Which quantity.
        what: String,
        /// The solver error.
        source: foxtail_statics::StaticsError,
    },
    /// A simulation failed.
    #[error("simulation of {file} failed: {message}")]
    Simulation {
        /// Scenario file.
        file: String,
        /// The integrator's error.
        message: String,
    },
    /// A study's data did not contain what its check needs.
    #[error("{0}")]
    Missing(String),
}

impl PaperError {
    /// Whether the error is the user's input (exit 2) rather than a solver failure.
    pub fn is_bad_input(&self) -> bool {
        match self {
            PaperError::Read { .. } | PaperError::Config { .. } | PaperError::Model(_) => true,
            PaperError::Scenario { source, .. } => source.is_bad_input(),
            _ => false,
        }
    }
}
