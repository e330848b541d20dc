//! The integrator's settings and their validation (each error names the field).

use super::report::IntegrationError;

/// Settings of the Radau IIA integrator.
#[derive(Debug, Clone, PartialEq)]
pub struct RadauSettings {
    /// Relative tolerance (default 1e-6). Mapped internally to `0.1 rtol^(2/3)` as in RADAU5.
    pub rtol: f64,
    /// Absolute tolerances, one per component; a single entry applies to all components
    /// (default `[1e-9]`). Zero is allowed only for components that never pass through 0.
    pub atol: Vec<f64>,
    /// First trial step in seconds (default 1e-6); `<= 0` selects an automatic guess.
    pub initial_step: f64,
    /// Largest step in seconds (default infinity).
    pub max_step: f64,
    /// Smallest step the controller may ask for (default 1e-14 s); below it the run fails
    /// with [`IntegrationError::StepSizeUnderflow`]. A final step shortened to land on
    /// `t_end` is exempt.
    pub min_step: f64,
    /// Largest number of step attempts (accepted and rejected, default 10 000 000).
    pub max_steps: usize,
    /// Largest number of simplified Newton iterations per step (default 7).
    pub max_newton_iterations: usize,
    /// Newton contraction rate above which the Jacobian is recomputed after an accepted
    /// step (default 0.001, RADAU5's value for cheap Jacobians). Raise it to ~0.1 when
    /// Jacobians are expensive (large `n` with finite differences); a negative value
    /// recomputes the Jacobian after every step.
    pub jacobian_reuse_theta: f64,
    /// A file to append the per-attempt step trace to ([`super::STEP_TRACE_ENV`]);
    /// default: the path in the environment variable `FOXTAIL_STEP_TRACE`, if set.
    /// It changes nothing the integrator computes.
    pub step_trace: Option<std::path::PathBuf>,
    /// With the step trace on, a file to append each attempt's scaled error per
    /// state group to ([`super::STEP_TRACE_GROUPS_ENV`], [`super::OdeSystem::state_groups`]);
    /// default: the path in the environment variable `FOXTAIL_STEP_TRACE_GROUPS`, if
    /// set. It changes nothing the integrator computes.
    pub step_trace_groups: Option<std::path::PathBuf>,
}

impl Default for RadauSettings {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: vec![1e-9],
            initial_step: 1e-6,
            max_step: f64::INFINITY,
            min_step: 1e-14,
            max_steps: 10_000_000,
            max_newton_iterations: 7,
            jacobian_reuse_theta: 0.001,
            step_trace: std::env::var_os(super::STEP_TRACE_ENV).map(Into::into),
            step_trace_groups: std::env::var_os(super::STEP_TRACE_GROUPS_ENV).map(Into::into),
        }
    }
}

pub(super) fn invalid(field: &'static str, reason: impl Into<String>) -> IntegrationError {
    IntegrationError::InvalidSetting {
        field,
        reason: reason.into(),
    }
}

impl RadauSettings {
    /// Check the settings for a system with `dim` states.
    pub fn validate(&self, dim: usize) -> Result<(), IntegrationError> {
        if !(self.rtol.is_finite() && self.rtol > 10.0 * f64::EPSILON) {
            return Err(invalid(
                "rtol",
                format!("must be finite and > 10 eps, got {}", self.rtol),
            ));
        }
        if self.atol.len() != 1 && self.atol.len() != dim {
            return Err(invalid(
                "atol",
                format!(
                    "needs 1 or {dim} entries (one per state), got {}",
                    self.atol.len()
                ),
            ));
        }
        if let Some((i, a)) = self
            .atol
            .iter()
            .enumerate()
            .find(|(_, a)| !(a.is_finite() && **a >= 0.0))
        {
            return Err(invalid(
                "atol",
                format!("entry {i} must be finite and >= 0, got {a}"),
            ));
        }
        if self.initial_step.is_nan() || self.initial_step == f64::INFINITY {
            return Err(invalid(
                "initial_step",
                format!("must be finite, got {}", self.initial_step),
            ));
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return Err(invalid(
                "max_step",
                format!("must be > 0, got {}", self.max_step),
            ));
        }
        if !(self.min_step.is_finite() && self.min_step >= 0.0 && self.min_step < self.max_step) {
            return Err(invalid(
                "min_step",
                format!(
                    "must be finite, >= 0 and below max_step ({}), got {}",
                    self.max_step, self.min_step
                ),
            ));
        }
        if self.max_steps == 0 {
            return Err(invalid("max_steps", "must be at least 1"));
        }
        if !(1..=100).contains(&self.max_newton_iterations) {
            return Err(invalid(
                "max_newton_iterations",
                format!("must be in 1..=100, got {}", self.max_newton_iterations),
            ));
        }
        if !self.jacobian_reuse_theta.is_finite() {
            return Err(invalid(
                "jacobian_reuse_theta",
                format!("must be finite, got {}", self.jacobian_reuse_theta),
            ));
        }
        Ok(())
    }
}
