//! Errors of the statics solvers.

use thiserror::Error;

/// What can go wrong when solving for static equilibria.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum StaticsError {
    /// The model description was invalid.
    #[error(transparent)]
    Model(#[from] foxtail_model::ModelError),
    /// The body is too high for the bristle to reach the ground.
    #[error("body height {height_mm:.4} mm is above the bristle's reach ({reach_mm:.4} mm = ground + bristle length): lower `height_mm` or lengthen the bristle")]
    HeightAboveReach {
        /// Requested height, mm.
        height_mm: f64,
        /// Highest reachable height, mm.
        reach_mm: f64,
    },
    /// A height at or below the ground.
    #[error("body height {height_mm:.4} mm must be above the ground ({ground_mm:.4} mm)")]
    HeightBelowGround {
        /// Requested height, mm.
        height_mm: f64,
        /// Ground height, mm.
        ground_mm: f64,
    },
    /// The reference vertical force must press down.
    #[error("vertical force `fy_n` = {fy_n} N must be negative (pressing the body down onto the ground), e.g. -0.001")]
    NonPressingForce {
        /// The given F_y, N.
        fy_n: f64,
    },
    /// Newton's method did not converge.
    #[error("{what}: Newton did not converge in {iterations} iterations (scaled residual {residual:.3e}); try a start shape closer to the solution or a looser `newton_tolerance`")]
    NotConverged {
        /// Which solve.
        what: &'static str,
        /// Iterations used.
        iterations: usize,
        /// Final scaled residual.
        residual: f64,
    },
    /// The rigid-ground QP solver failed.
    #[error("rigid-ground QP: {message}")]
    QpFailed {
        /// Solver status or setup error.
        message: String,
    },
    /// A solver setting is out of range.
    #[error("invalid setting `{field}` = {value}: {requirement}")]
    InvalidSetting {
        /// Setting name.
        field: &'static str,
        /// Given value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
}
