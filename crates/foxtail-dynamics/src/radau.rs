//! Adaptive three-stage Radau IIA integrator (order 5) for stiff first-order systems.
//!
//! # Method
//!
//! [`integrate`] advances `y' = f(t, y)` with the three-stage Radau IIA collocation method
//! (nodes `c = ((4 - sqrt 6)/10, (4 + sqrt 6)/10, 1)`, classical order 5, stage order 3),
//! following Hairer & Wanner's RADAU5 (*Solving Ordinary Differential Equations II*,
//! section IV.8) step for step:
//!
//! * **Stage equations.** The `3n` nonlinear equations for the stage increments
//!   `Z = (z1, z2, z3)` are solved by simplified Newton iterations with the Jacobian `J`
//!   frozen at the start of the step. The Radau matrix `A` is diagonalised,
//!   `T^-1 A^-1 T = diag(gamma, alpha + i beta)`, so each iteration needs one real
//!   `n x n` solve with `gamma/h - J` and one complex `n x n` solve with
//!   `(alpha + i beta)/h - J` instead of one `3n x 3n` solve.
//! * **Newton control.** The contraction rate `theta` is estimated from successive
//!   increments; the iteration stops when `theta/(1-theta) * |dZ| <= kappa`, with RADAU5's
//!   `kappa = max(10 eps/rtol', min(0.03, sqrt(rtol')))`. If the rate predicts no convergence
//!   within `max_newton_iterations`, the step is retried with a smaller `h` (RADAU5's
//!   `0.8 * q^(-1/(4+k))` reduction); divergence (`theta >= 0.99`), a non-finite increment
//!   or too many iterations halves `h`. Newton starts from the previous step's
//!   collocation polynomial extrapolated to the new nodes (zero on the first step).
//! * **Starting step.** `RadauSettings::initial_step` is used as given (clipped to
//!   `max_step` and the interval); a value `<= 0` selects the Hairer–Nørsett–Wanner
//!   (II.4) guess from `|y0|`, `|f(t0, y0)|` and one explicit Euler probe.
//!
//! # Error control
//!
//! The embedded estimate is RADAU5's: with `gamma0 = 1/gamma`,
//! `err = (I - h gamma0 J)^-1 [gamma0 h f(t, y) + e1 z1 + e2 z2 + e3 z3]`, which costs one
//! extra back-substitution with the already factorised real matrix (the "extra `gamma0`
//! solve"). The filter `(I - h gamma0 J)^-1` keeps the estimate bounded for stiff
//! components. On the first step and after a rejection, if that estimate fails, it is
//! *refined* by one more `f` evaluation at `y + err` and a second solve, which removes the
//! spurious rejections the plain estimate causes at `h |lambda| >> 1`.
//!
//! The weighted RMS norm uses `sc_i = atol_i' + rtol' |y_i|` (the state at the start of the
//! step). Like RADAU5, the user's tolerances are mapped to `rtol' = 0.1 rtol^(2/3)` and
//! `atol_i' = atol_i rtol'/rtol` so that the *global* error comes out roughly proportional
//! to `rtol` (the estimate is only `O(h^4)` while the method is order 5).
//!
//! Step sizes follow `h_new = h * fac * err^(-1/4)` with `fac = min(0.9, 0.9 (1 + 2 nit) /
//! (newt + 2 nit))`, bounded to `h_new/h in [1/5, 8]`, combined with Gustafsson's predictive
//! controller `h_new = h fac (h/h_acc) (err_acc/err^2)^(1/4)` (the smaller of the two is
//! taken) after accepted steps. After a rejection the step may not grow on the next
//! accepted step; a rejected first step is retried with `h/10`.
//!
//! # Jacobian and LU reuse
//!
//! * The Jacobian (analytic via [`OdeSystem::jacobian`] or forward differences with
//!   increments `sqrt(eps * max(1e-5, |y_j|))`, `n` extra `f` evaluations) is kept across
//!   steps. It is recomputed only after an accepted step whose Newton iteration converged
//!   slowly (`theta > RadauSettings::jacobian_reuse_theta`, default 0.001 as in RADAU5; a
//!   single-iteration convergence counts as fast), and after a rejection or Newton failure
//!   unless it was already evaluated at the current point.
//! * The two LU factorisations are redone whenever `h` changes, except that after an
//!   accepted step with a fast-converging Newton iteration a proposed ratio
//!   `h_new/h in [1, 1.2]` keeps `h` *and* the factorisations unchanged.
//!
//! # Linear algebra
//!
//! A second-order system ([`OdeSystem::second_order_half`]: `y = (q, v)` with `q' = v`)
//! has `J = [[0, I], [A, B]]`, and `(lambda - J) x = r` reduces exactly to
//! `(lambda - B - A / lambda) x2 = r2 + A r1 / lambda`, `x1 = (r1 + x2) / lambda`
//! (RADAU5's `M1 > 0` case): both factorisations are `m x m` instead of `2m x 2m`, 8x
//! fewer flops, at the price of one product with `A` per solve. The 16-bristle robot
//! (m = 83) uses it.
//!
//! The real system is factorised with faer's partial-pivoting LU on an `f64` matrix and the
//! complex one with the same routine on a `c64` matrix, both through faer's low-level
//! in-place API with sequential execution and workspace allocated once per [`integrate`]
//! call (no allocation inside the step loop). A hand-written column-major LU with a real
//! `2n x 2n` formulation of the complex system was measured against this (release build,
//! 2-core machine, one real + one complex factorisation):
//!
//! | n   | faer f64 + c64 | hand f64 + 2n f64 | solves (faer / hand) |
//! |-----|----------------|-------------------|----------------------|
//! | 20  | 5.9 us         | 7.9 us            | 1.5 / 1.1 us         |
//! | 80  | 103 us         | 316 us            | 7.0 / 8.7 us         |
//! | 200 | 0.91 ms        | 4.2 ms            | 28 / 47 us           |
//!
//! faer wins at every size for the factorisations (the `2n` real system costs about four
//! times the flops of the complex one), and the solves are comparable, so faer is used.
//!
//! A system whose iteration matrices have structure the dense LU cannot see may factorise
//! and solve them itself ([`OdeSystem::solves_iteration_matrices`]): the integrator then
//! calls [`OdeSystem::decompose`], [`OdeSystem::solve_real`] and
//! [`OdeSystem::solve_complex`] where it would use faer, with the same `fac1` and
//! `(alpha + i beta)/h`, and the Newton iteration, error estimate and reuse rules are
//! unchanged. The robot model does this ([`crate::iteration`]): its matrices are
//! block-arrow shaped once multiplied by the mass matrix, and eliminating them bristle by
//! bristle halved the wall time of the carangiform gait (8.3 s to 4.5 s for three cycles).
//!
//! # Why Radau IIA
//!
//! The target systems (link chains with stiff, lightly damped torsional modes at tens of
//! kHz, penalty contacts with `1e-8 s` time constants, steep regularised friction) need a
//! method that is
//!
//! * **L-stable** — `R(inf) = 0`, so unresolved stiff contact and spring modes are damped
//!   out in one step instead of ringing as with the trapezoidal rule;
//! * **stiffly accurate** — the last stage is the step result, so the solution satisfies
//!   the stage equations exactly and there is no order reduction for very stiff
//!   (singular-perturbation-like) components;
//! * **high order** — order 5 at every step, while BDF methods are A-stable only up to
//!   order 2 (second Dahlquist barrier) and BDF3–5 lose stability near the imaginary axis,
//!   which forces a BDF code to drop to order 1–2 or to tiny steps on lightly damped
//!   oscillatory modes. A reference computation on this problem class needed about 70x
//!   fewer steps with Radau IIA than with BDF.
//!
//! The method is slightly dissipative on undamped oscillations (`|R(i y)| < 1`), with an
//! amplitude error per step of order `(omega h)^6`.
//!
//! # Dense output
//!
//! Samples are evaluated from the collocation polynomial of the step that contains them.
//! It is exact at the step ends and `O(h^4)` (stage order 3) in between, so on very long
//! steps the samples are less accurate than the step ends (decay test: 1.7e-4 between
//! 0.7 s steps at `rtol = 1e-6`, 5e-7 with `max_step = 0.02`). Bound `max_step` to a
//! few sample intervals when the samples themselves must meet the tolerance.
//!
//! # Tolerances
//!
//! Give `atol` one entry per state for mechanical states `y = (q, q_dot)`:
//!
//! * rates are larger than coordinates by the characteristic frequency, so
//!   `atol(q_dot) ~ omega * atol(q)` for the slowest motion that must be resolved;
//! * slip velocities must be resolved well below the friction regularisation velocity
//!   `v_reg`: use `atol(q_dot) <= 0.1 v_reg` (in contact-point units). In the stick-slip
//!   test (`v_reg = 1e-6`) `atol_v = 1e-7` needs ~330 steps for 5 s, `1e-5` needs ~5200
//!   steps and `1e-3` ~13 000, and both loose settings end in the wrong state;
//! * with finite differences, the increment `sqrt(eps |v|)` (~5e-9 for `|v| = 0.1`) must be
//!   much smaller than `v_reg`; for `v_reg` below ~1e-7 supply an analytic Jacobian.
//!
//! `rtol` and `atol` are transformed as described under *Error control*; the achieved
//! global error is typically below `rtol` (relative) and `atol` (absolute).

// The numerical kernels mirror RADAU5 and index several work vectors in lockstep.
#![allow(clippy::needless_range_loop)]

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::perm::PermRef;
use faer::{c64, Conj, Mat, MatMut, Par};

/// A first-order ODE y' = f(t, y).
pub trait OdeSystem {
    /// Number of states.
    fn dim(&self) -> usize;
    /// Evaluate f(t, y) into dy.
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]);
    /// Dense Jacobian df/dy, row-major dim x dim, written into `jac`. Return false to ask the
    /// integrator for a finite-difference Jacobian instead (the default).
    fn jacobian(&mut self, _t: f64, _y: &[f64], _jac: &mut [f64]) -> bool {
        false
    }
    /// `Some(m)` if the system is second order in first-order form: `dim() = 2m`, the
    /// state is positions then velocities, and `f_i(t, y) = y_(m+i)` exactly for `i < m`.
    /// The Jacobian is then `[[0, I], [A, B]]`; the integrator factorises `m x m`
    /// matrices instead of `2m x 2m` ones and reads only the last `m` rows of `jac`
    /// (an analytic [`OdeSystem::jacobian`] need not fill the first `m`). Default `None`.
    fn second_order_half(&self) -> Option<usize> {
        None
    }
    /// True if the system factorises and solves the iteration matrices itself, with
    /// [`OdeSystem::decompose`], [`OdeSystem::solve_real`] and
    /// [`OdeSystem::solve_complex`], from the Jacobian of its last
    /// [`OdeSystem::jacobian`] call. That call must then return true; it need not fill
    /// `jac`, but a non-finite entry written there is still reported as a non-finite
    /// Jacobian. Default false (the integrator's dense LU).
    fn solves_iteration_matrices(&self) -> bool {
        false
    }
    /// Factorise `fac1 - J` and `lambda - J` at the last Jacobian; false if either is
    /// singular. Only called if [`OdeSystem::solves_iteration_matrices`].
    fn decompose(&mut self, _fac1: f64, _lambda: c64) -> bool {
        false
    }
    /// Solve `(fac1 - J) x = b` in place (all `dim()` states).
    fn solve_real(&mut self, _x: &mut [f64]) {}
    /// Solve `(lambda - J) (re + i im) = b` in place.
    fn solve_complex(&mut self, _re: &mut [f64], _im: &mut [f64]) {}
    /// True when the caller asks the run to end now (a user's Ctrl-C): checked after
    /// every accepted step, so a run stops within one step of the request even where
    /// the samples are far apart in wall time (a stiff stretch); the integration then
    /// ends as a sample callback's [`Control::Stop`] does. Default: never.
    fn stop_requested(&self) -> bool {
        false
    }
    /// Number of switching functions (default 0: the right-hand side is smooth).
    ///
    /// A system with switching functions is piecewise smooth. It holds a *mode* that
    /// selects the smooth piece its right-hand side (and Jacobian) use, extended beyond
    /// the piece's region by the same formula; [`OdeSystem::lock_modes`] chooses the
    /// mode from a state and [`OdeSystem::switching`] says where the held mode stops
    /// describing the system. The integrator holds the mode over each step and locates
    /// the first sign change of a switching function on the step's dense output (an
    /// *event*); the step is cut there and the integration restarts with the mode of
    /// the new state (see *Events* in the module docs).
    fn n_switching(&self) -> usize {
        0
    }
    /// Choose the mode for the state `(t, y)`; the right-hand side uses it until the
    /// next call. Called at the start and at every event.
    fn lock_modes(&mut self, _t: f64, _y: &[f64]) {}
    /// The switching functions of the held mode at `(t, y)` into `g` (`n_switching()`
    /// entries): each is `>= 0` while the held mode is the system's mode at `(t, y)`,
    /// and one turns negative where the system leaves it. After `lock_modes(t, y)`
    /// none may be negative at `(t, y)`.
    fn switching(&mut self, _t: f64, _y: &[f64], _g: &mut [f64]) {}
    /// Number of *algebraic* states, the last ones of `y` (default 0). Their rows of
    /// the system are `0 = f_i(t, y)` (a zero row of the mass matrix: the equations are
    /// `M y' = f` with `M = diag(I, 0)`), as in RADAU5 with a mass matrix. They are
    /// left out of the error estimate (they carry no error of their own: the
    /// differential states they feed do) but kept in the Newton iteration's norm.
    /// Needs [`OdeSystem::solves_iteration_matrices`], whose solves then handle
    /// `fac1 M - J` (the algebraic rows are `-J`); a second-order system's
    /// [`OdeSystem::second_order_half`] `m` then satisfies `2 m + n_alg = dim`.
    fn n_algebraic(&self) -> usize {
        0
    }
    /// Make the algebraic states consistent with the mode just chosen by
    /// [`OdeSystem::lock_modes`] (called right after it, with the same `(t, y)`).
    fn consistent_algebraic(&mut self, _t: f64, _y: &mut [f64]) {}
}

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
        }
    }
}

fn invalid(field: &'static str, reason: impl Into<String>) -> IntegrationError {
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

/// Work counters of one integration run.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct IntegrationStats {
    /// Accepted steps.
    pub steps: usize,
    /// Steps rejected by the error test.
    pub rejected_steps: usize,
    /// Evaluations of `f`, including those spent on finite-difference Jacobians.
    pub rhs_evals: usize,
    /// Jacobian evaluations (analytic or finite-difference).
    pub jacobian_evals: usize,
    /// Evaluations of `f` spent on finite-difference Jacobians (0 with an analytic one).
    pub jacobian_rhs_evals: usize,
    /// LU factorisations; each counts the real and the complex matrix together.
    pub lu_factorizations: usize,
    /// Simplified Newton iterations (each costs 3 `f` evaluations and 2 solves).
    pub newton_iterations: usize,
    /// Step attempts abandoned because Newton diverged or converged too slowly.
    pub newton_failures: usize,
    /// Size of the last accepted step (s).
    pub last_step: f64,
    /// Smallest accepted step (s); 0 until a step has been accepted.
    pub min_step_taken: f64,
    /// Events located (switching functions changing sign; steps cut there).
    pub events: usize,
    /// Evaluations of the switching functions while locating events.
    pub event_evals: usize,
}

/// Why an integration run failed.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum IntegrationError {
    /// The step size fell below `min_step` (or below round-off relative to `t`).
    #[error("step size underflow at t = {t} s (h = {h} s)")]
    StepSizeUnderflow {
        /// Time of the last accepted state.
        t: f64,
        /// The step size that was too small.
        h: f64,
    },
    /// More than `max_steps` step attempts.
    #[error("too many steps ({steps}) before t = {t} s")]
    TooManySteps {
        /// Time of the last accepted state.
        t: f64,
        /// Step attempts made.
        steps: usize,
    },
    /// The state, `f` or the Jacobian became non-finite at an accepted point.
    #[error("non-finite state at t = {t} s")]
    NonFinite {
        /// Time of the offending state.
        t: f64,
    },
    /// A setting or argument is invalid.
    #[error("invalid integrator setting `{field}`: {reason}")]
    InvalidSetting {
        /// Name of the setting or argument.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The iteration matrix was singular five times in a row.
    #[error("singular iteration matrix at t = {t} s")]
    SingularMatrix {
        /// Time of the last accepted state.
        t: f64,
    },
}

/// What the sample callback asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Keep integrating.
    Continue,
    /// End the run now; [`integrate`] returns `Ok` with `stopped = true`.
    Stop,
}

/// Result of a successful (or deliberately stopped) run.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Final time: `t_end`, or the sample time at which the callback returned `Stop`.
    pub t: f64,
    /// State at `t` (from dense output if the run was stopped at a sample).
    pub y: Vec<f64>,
    /// Work counters.
    pub stats: IntegrationStats,
    /// True if the sample callback ended the run with [`Control::Stop`].
    pub stopped: bool,
}

/// A failed run: the error and the last accepted state.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// What went wrong.
    pub error: IntegrationError,
    /// Time of the last accepted state (where the failure happened).
    pub t: f64,
    /// Last accepted state.
    pub y: Vec<f64>,
    /// Work counters up to the failure.
    pub stats: IntegrationStats,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.error)
    }
}

impl std::error::Error for Failure {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.error)
    }
}

/// Method coefficients of RADAU5.
struct Coeffs {
    c1: f64,
    c2: f64,
    c1m1: f64,
    c2m1: f64,
    c1mc2: f64,
    dd1: f64,
    dd2: f64,
    dd3: f64,
    /// Real eigenvalue of `A^-1` (`gamma`).
    u1: f64,
    /// Complex eigenvalue pair of `A^-1` (`alpha +- i beta`).
    alph: f64,
    beta: f64,
}

/// Transformation `T` (and its inverse) diagonalising the Radau IIA matrix, digits as in
/// RADAU5 (`T32 = 1`, `T33 = 0`).
#[allow(clippy::excessive_precision)]
mod tmat {
    pub(super) const T11: f64 = 9.123_239_487_089_294_279_2e-2;
    pub(super) const T12: f64 = -0.141_255_295_020_954_208_43;
    pub(super) const T13: f64 = -3.002_919_410_514_742_449_2e-2;
    pub(super) const T21: f64 = 0.241_717_932_707_107_018_96;
    pub(super) const T22: f64 = 0.204_129_352_293_799_931_99;
    pub(super) const T23: f64 = 0.382_942_112_757_261_937_79;
    pub(super) const T31: f64 = 0.966_048_182_615_092_936_19;
    pub(super) const TI11: f64 = 4.325_579_890_063_155_351_0;
    pub(super) const TI12: f64 = 0.339_199_251_815_809_869_54;
    pub(super) const TI13: f64 = 0.541_770_539_935_874_871_19;
    pub(super) const TI21: f64 = -4.178_718_591_551_904_727_3;
    pub(super) const TI22: f64 = -0.327_682_820_761_062_387_08;
    pub(super) const TI23: f64 = 0.476_623_554_500_550_451_96;
    pub(super) const TI31: f64 = -0.502_872_634_945_786_875_95;
    pub(super) const TI32: f64 = 2.571_926_949_855_605_429_2;
    pub(super) const TI33: f64 = -0.596_039_204_828_224_924_97;
}
use tmat::*;

/// Step-size safety factor.
const SAFE: f64 = 0.9;
/// Largest step decrease factor `h/h_new`.
const FACL: f64 = 5.0;
/// Smallest step decrease factor `h/h_new` (i.e. largest increase 8x).
const FACR: f64 = 0.125;
/// Range of `h_new/h` that keeps the current step size and LU factorisations.
const QUOT1: f64 = 1.0;
const QUOT2: f64 = 1.2;

impl Coeffs {
    fn new() -> Self {
        let sq6 = 6f64.sqrt();
        let c1 = (4.0 - sq6) / 10.0;
        let c2 = (4.0 + sq6) / 10.0;
        let c81 = 81f64.cbrt();
        let c9 = 9f64.cbrt();
        let u1 = (6.0 + c81 - c9) / 30.0;
        let alph = (12.0 - c81 + c9) / 60.0;
        let beta = (c81 + c9) * 3f64.sqrt() / 60.0;
        let cno = alph * alph + beta * beta;
        Self {
            c1,
            c2,
            c1m1: c1 - 1.0,
            c2m1: c2 - 1.0,
            c1mc2: c1 - c2,
            dd1: -(13.0 + 7.0 * sq6) / 3.0,
            dd2: (-13.0 + 7.0 * sq6) / 3.0,
            dd3: -1.0 / 3.0,
            u1: 1.0 / u1,
            alph: alph / cno,
            beta: beta / cno,
        }
    }
}

/// LU factorisations of `gamma/h - J` (real) and `(alpha + i beta)/h - J` (complex),
/// with all faer workspace allocated up front.
///
/// For a second-order system ([`OdeSystem::second_order_half`] = `Some(m)`, so
/// `J = [[0, I], [A, B]]` with `m x m` blocks) the `2m x 2m` systems are reduced to
/// `m x m` ones, as RADAU5 does for its `M1 > 0` case: `(lambda - J) (x1, x2) = (r1, r2)`
/// is `x1 = (r1 + x2) / lambda` with `(lambda - B - A / lambda) x2 = r2 + A r1 / lambda`.
/// That is exact (no approximation of `J`), and it cuts each factorisation by 8x.
struct Linear {
    /// Dimension of the factorised matrices (`m` when reduced, else `n`).
    n: usize,
    /// `Some(m)` for the reduced second-order form.
    half: Option<usize>,
    /// The system factorises and solves (see [`OdeSystem::solves_iteration_matrices`]).
    own: bool,
    /// The block `A = df_v/dq` (row-major `m x m`) kept for the right-hand sides.
    a_blk: Vec<f64>,
    fac1: f64,
    lam: c64,
    rbuf: Vec<f64>,
    e1: Mat<f64>,
    p1: Vec<usize>,
    p1_inv: Vec<usize>,
    e2: Mat<c64>,
    p2: Vec<usize>,
    p2_inv: Vec<usize>,
    factor_mem1: MemBuffer,
    factor_mem2: MemBuffer,
    solve_mem1: MemBuffer,
    solve_mem2: MemBuffer,
    cbuf: Vec<c64>,
}

impl Linear {
    /// With `own` (the system solves its own iteration matrices) the dense buffers are
    /// left empty and the `*_by` methods hand every call to the system.
    fn new(n_states: usize, half: Option<usize>, own: bool) -> Self {
        let n = half.unwrap_or(n_states);
        let dense = if own { 0 } else { n };
        Self {
            n,
            half,
            own,
            a_blk: if half.is_some() {
                vec![0.0; dense * dense]
            } else {
                Vec::new()
            },
            fac1: 0.0,
            lam: c64::new(0.0, 0.0),
            rbuf: vec![0.0; dense],
            e1: Mat::zeros(dense, dense),
            p1: vec![0; dense],
            p1_inv: vec![0; dense],
            e2: Mat::zeros(dense, dense),
            p2: vec![0; dense],
            p2_inv: vec![0; dense],
            factor_mem1: MemBuffer::new(factor::lu_in_place_scratch::<usize, f64>(
                dense,
                dense,
                Par::Seq,
                Default::default(),
            )),
            factor_mem2: MemBuffer::new(factor::lu_in_place_scratch::<usize, c64>(
                dense,
                dense,
                Par::Seq,
                Default::default(),
            )),
            solve_mem1: MemBuffer::new(solve::solve_in_place_scratch::<usize, f64>(
                dense,
                1,
                Par::Seq,
            )),
            solve_mem2: MemBuffer::new(solve::solve_in_place_scratch::<usize, c64>(
                dense,
                1,
                Par::Seq,
            )),
            cbuf: vec![c64::new(0.0, 0.0); dense],
        }
    }

    /// [`Linear::decompose`], or the system's own when it solves its iteration matrices.
    fn decompose_by<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        jac: &[f64],
        fac1: f64,
        alphn: f64,
        betan: f64,
    ) -> bool {
        if self.own {
            sys.decompose(fac1, c64::new(alphn, betan))
        } else {
            self.decompose(jac, fac1, alphn, betan)
        }
    }

    /// [`Linear::solve_real`], or the system's own.
    fn solve_real_by<S: OdeSystem>(&mut self, sys: &mut S, x: &mut [f64]) {
        if self.own {
            sys.solve_real(x);
        } else {
            self.solve_real(x);
        }
    }

    /// [`Linear::solve_complex`], or the system's own.
    fn solve_complex_by<S: OdeSystem>(&mut self, sys: &mut S, re: &mut [f64], im: &mut [f64]) {
        if self.own {
            sys.solve_complex(re, im);
        } else {
            self.solve_complex(re, im);
        }
    }

    /// Form and factorise both iteration matrices from the row-major Jacobian
    /// (`n_states x n_states`; in the second-order form only its last `m` rows are read).
    /// Returns false if either is (numerically) singular.
    fn decompose(&mut self, jac: &[f64], fac1: f64, alphn: f64, betan: f64) -> bool {
        let n = self.n;
        self.fac1 = fac1;
        self.lam = c64::new(alphn, betan);
        // (lambda - B - A / lambda) for the reduced form; lambda - J (A = 0) otherwise
        let (stride, off) = match self.half {
            None => (n, 0),
            Some(m) => {
                // rows m.. of the 2m x 2m Jacobian are [A | B]
                for i in 0..m {
                    let row = &jac[(m + i) * 2 * m..(m + i) * 2 * m + m];
                    self.a_blk[i * m..(i + 1) * m].copy_from_slice(row);
                }
                (2 * m, m)
            }
        };
        let b = |i: usize, j: usize| jac[(off + i) * stride + off + j];
        let a_blk = &self.a_blk;
        let a = |i: usize, j: usize| if off > 0 { a_blk[i * n + j] } else { 0.0 };
        let (inv1, inv2) = (1.0 / fac1, self.lam.inv());
        for j in 0..n {
            let col = self.e1.col_as_slice_mut(j);
            for (i, c) in col.iter_mut().enumerate() {
                *c = -b(i, j) - a(i, j) * inv1;
            }
            col[j] += fac1;
            let col = self.e2.col_as_slice_mut(j);
            for (i, c) in col.iter_mut().enumerate() {
                *c = c64::new(-b(i, j), 0.0) - inv2 * a(i, j);
            }
            col[j] += self.lam;
        }
        factor::lu_in_place(
            self.e1.as_mut(),
            &mut self.p1,
            &mut self.p1_inv,
            Par::Seq,
            MemStack::new(&mut self.factor_mem1),
            Default::default(),
        );
        factor::lu_in_place(
            self.e2.as_mut(),
            &mut self.p2,
            &mut self.p2_inv,
            Par::Seq,
            MemStack::new(&mut self.factor_mem2),
            Default::default(),
        );
        (0..n).all(|i| {
            let d1 = self.e1[(i, i)];
            let d2 = self.e2[(i, i)];
            d1 != 0.0
                && d1.is_finite()
                && (d2.re != 0.0 || d2.im != 0.0)
                && d2.re.is_finite()
                && d2.im.is_finite()
        })
    }

    /// `A r` for the reduced form, into `self.rbuf`.
    fn a_times(&mut self, r: &[f64]) {
        let m = self.n;
        for (out, a) in self.rbuf.iter_mut().zip(self.a_blk.chunks_exact(m)) {
            *out = dot(a, &r[..m]);
        }
    }

    /// `A re` and `A im` in one pass over `A` (the complex solve), into `cbuf`.
    fn a_times_complex(&mut self, re: &[f64], im: &[f64]) {
        let m = self.n;
        for (out, a) in self.cbuf.iter_mut().zip(self.a_blk.chunks_exact(m)) {
            *out = c64::new(dot(a, &re[..m]), dot(a, &im[..m]));
        }
    }

    /// Solve `(gamma/h - J) x = b` in place.
    fn solve_real(&mut self, x: &mut [f64]) {
        let n = self.n;
        let (target, half) = match self.half {
            None => (&mut x[..], None),
            Some(m) => {
                let (r1, r2) = x.split_at_mut(m);
                self.a_times(r1);
                let inv1 = 1.0 / self.fac1;
                for (r, a) in r2.iter_mut().zip(&self.rbuf) {
                    *r += a * inv1;
                }
                (r2, Some(inv1))
            }
        };
        solve::solve_in_place_with_conj(
            self.e1.as_ref(),
            self.e1.as_ref(),
            PermRef::new_checked(&self.p1, &self.p1_inv, n),
            Conj::No,
            MatMut::from_column_major_slice_mut(target, n, 1),
            Par::Seq,
            MemStack::new(&mut self.solve_mem1),
        );
        if let Some(inv1) = half {
            let (x1, x2) = x.split_at_mut(n);
            for (a, b) in x1.iter_mut().zip(x2.iter()) {
                *a = (*a + b) * inv1;
            }
        }
    }

    /// Solve `((alpha + i beta)/h - J) (re + i im) = b` in place.
    fn solve_complex(&mut self, re: &mut [f64], im: &mut [f64]) {
        let n = self.n;
        match self.half {
            None => {
                for ((c, r), i) in self.cbuf.iter_mut().zip(re.iter()).zip(im.iter()) {
                    *c = c64::new(*r, *i);
                }
            }
            Some(m) => {
                let inv = self.lam.inv();
                // r2 + A r1 / lambda
                self.a_times_complex(&re[..m], &im[..m]);
                for (c, (r, i)) in self.cbuf.iter_mut().zip(re[m..].iter().zip(&im[m..])) {
                    *c = c64::new(*r, *i) + inv * *c;
                }
            }
        }
        solve::solve_in_place_with_conj(
            self.e2.as_ref(),
            self.e2.as_ref(),
            PermRef::new_checked(&self.p2, &self.p2_inv, n),
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut self.cbuf, n, 1),
            Par::Seq,
            MemStack::new(&mut self.solve_mem2),
        );
        match self.half {
            None => {
                for ((c, r), i) in self.cbuf.iter().zip(re.iter_mut()).zip(im.iter_mut()) {
                    *r = c.re;
                    *i = c.im;
                }
            }
            Some(m) => {
                let inv = self.lam.inv();
                for (i, c) in self.cbuf.iter().enumerate() {
                    let x1 = (c64::new(re[i], im[i]) + c) * inv;
                    re[i] = x1.re;
                    im[i] = x1.im;
                    re[m + i] = c.re;
                    im[m + i] = c.im;
                }
            }
        }
    }
}

/// Dot product with four accumulators (vectorises; the reduced solves' matrix-vector
/// products are a visible share of a run).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    acc[0] + acc[1] + acc[2] + acc[3] + tail
}

/// All per-run work buffers.
struct Work {
    n: usize,
    rtol: f64,
    atol: Vec<f64>,
    scal: Vec<f64>,
    /// `f(t, y)` at the start of the current step.
    fx: Vec<f64>,
    z1: Vec<f64>,
    z2: Vec<f64>,
    z3: Vec<f64>,
    f1: Vec<f64>,
    f2: Vec<f64>,
    f3: Vec<f64>,
    cont1: Vec<f64>,
    cont2: Vec<f64>,
    cont3: Vec<f64>,
    ytmp: Vec<f64>,
    ftmp: Vec<f64>,
    ysample: Vec<f64>,
    /// [`Work::locate_event`]'s buffers: the crossing functions and the switching
    /// functions at a trial time (kept across events).
    ev_crossing: Vec<usize>,
    ev_g: Vec<f64>,
    /// Row-major Jacobian.
    jac: Vec<f64>,
    lin: Linear,
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Weighted RMS norm.
fn wrms(v: &[f64], scal: &[f64]) -> f64 {
    let s: f64 = v.iter().zip(scal).map(|(x, s)| (x / s) * (x / s)).sum();
    (s / v.len() as f64).sqrt()
}

/// Scaled error estimate, floored at 1e-10 as in RADAU5; non-finite maps to `f64::MAX`
/// (a rejection with the largest step reduction).
fn error_norm(v: &[f64], scal: &[f64]) -> f64 {
    let e = wrms(v, scal);
    if e.is_finite() {
        e.max(1e-10)
    } else {
        f64::MAX
    }
}

impl Work {
    fn new(n: usize, half: Option<usize>, own: bool, settings: &RadauSettings) -> Self {
        // RADAU5's tolerance transformation (global error ~ rtol).
        let rtol = 0.1 * settings.rtol.powf(2.0 / 3.0);
        let ratio = rtol / settings.rtol;
        let atol = (0..n)
            .map(|i| {
                let a = if settings.atol.len() == 1 {
                    settings.atol[0]
                } else {
                    settings.atol[i]
                };
                a * ratio
            })
            .collect();
        let v = || vec![0.0; n];
        Self {
            n,
            rtol,
            atol,
            scal: v(),
            fx: v(),
            z1: v(),
            z2: v(),
            z3: v(),
            f1: v(),
            f2: v(),
            f3: v(),
            cont1: v(),
            cont2: v(),
            cont3: v(),
            ytmp: v(),
            ftmp: v(),
            ysample: v(),
            ev_crossing: Vec::new(),
            ev_g: Vec::new(),
            jac: vec![0.0; n * n],
            lin: Linear::new(n, half, own),
        }
    }

    fn update_scal(&mut self, y: &[f64]) {
        for ((s, a), y) in self.scal.iter_mut().zip(&self.atol).zip(y) {
            *s = (a + self.rtol * y.abs()).max(f64::MIN_POSITIVE);
        }
    }

    /// Evaluate the Jacobian at `(t, y)`; `self.fx` must hold `f(t, y)`.
    fn jacobian<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &[f64],
        stats: &mut IntegrationStats,
    ) -> Result<(), IntegrationError> {
        let n = self.n;
        stats.jacobian_evals += 1;
        let analytic = sys.jacobian(t, y, &mut self.jac);
        if !analytic && self.lin.own {
            return Err(IntegrationError::InvalidSetting {
                field: "jacobian",
                reason: "a system that solves its own iteration matrices must evaluate its \
                         Jacobian (OdeSystem::jacobian returned false)"
                    .into(),
            });
        }
        if !analytic {
            self.ytmp.copy_from_slice(y);
            for j in 0..n {
                let ysafe = y[j];
                let delt = (f64::EPSILON * ysafe.abs().max(1e-5)).sqrt();
                self.ytmp[j] = ysafe + delt;
                sys.rhs(t, &self.ytmp, &mut self.ftmp);
                for i in 0..n {
                    self.jac[i * n + j] = (self.ftmp[i] - self.fx[i]) / delt;
                }
                self.ytmp[j] = ysafe;
            }
            stats.rhs_evals += n;
            stats.jacobian_rhs_evals += n;
        }
        // in the second-order form the first m rows are never read
        let read = match self.lin.half {
            Some(m) => &self.jac[m * n..],
            None => &self.jac[..],
        };
        if all_finite(read) {
            Ok(())
        } else {
            Err(IntegrationError::NonFinite { t })
        }
    }

    /// Hand every sample time up to `limit` to `on_sample`, by dense output from the
    /// last accepted step ending at `(t, y)` with size `h`; `next` advances past them.
    /// Returns the sample time at which `on_sample` asked to stop (the state is then in
    /// `ysample`).
    #[allow(clippy::too_many_arguments)]
    fn emit_samples(
        &mut self,
        k: &Coeffs,
        t: f64,
        h: f64,
        y: &[f64],
        times: &[f64],
        next: &mut usize,
        limit: f64,
        on_sample: &mut impl FnMut(f64, &[f64]) -> Control,
    ) -> Option<f64> {
        while *next < times.len() && times[*next] <= limit {
            let ts = times[*next];
            self.dense(k, ts, t, h, y);
            *next += 1;
            if on_sample(ts, &self.ysample) == Control::Stop {
                return Some(ts);
            }
        }
        None
    }

    /// The time of the first sign change, in the step `[t_start, t]` of size `h` ending
    /// at `y`, of the switching functions that are negative at its end (`g_new`; `g_old`
    /// at its start, all `>= 0`): the Illinois variant of regula falsi on their minimum
    /// along the dense output, to a bracket `[a, b]` narrower than `tol`. Returns `b`,
    /// the first time found past the sign change, so the mode chosen there is the new
    /// one.
    #[allow(clippy::too_many_arguments)]
    fn locate_event<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        k: &Coeffs,
        t_start: f64,
        t: f64,
        h: f64,
        y: &[f64],
        g_old: &[f64],
        g_new: &[f64],
        tol: f64,
        stats: &mut IntegrationStats,
    ) -> f64 {
        let mut crossing = std::mem::take(&mut self.ev_crossing);
        crossing.clear();
        crossing.extend((0..g_new.len()).filter(|&i| g_new[i] < 0.0));
        let min_over = |g: &[f64]| crossing.iter().map(|&i| g[i]).fold(f64::INFINITY, f64::min);
        let (mut a, mut fa) = (t_start, min_over(g_old).max(0.0));
        let (mut b, mut fb) = (t, min_over(g_new));
        let mut g = std::mem::take(&mut self.ev_g);
        g.resize(g_new.len(), 0.0);
        let mut side = 0i8;
        let mut iterations = 0usize;
        while b - a > tol && iterations < 200 {
            iterations += 1;
            // regula falsi, with a bisection every fourth try as a guard
            let mut c = if iterations % 4 == 0 || fa - fb <= 0.0 {
                0.5 * (a + b)
            } else {
                (a * fb - b * fa) / (fb - fa)
            };
            // keep clear of the ends so the bracket shrinks
            let margin = 0.25 * tol;
            c = c.clamp(a + margin, b - margin);
            self.dense(k, c, t, h, y);
            sys.switching(c, &self.ysample, &mut g);
            stats.event_evals += 1;
            let fc = min_over(&g);
            if fc < 0.0 {
                b = c;
                fb = fc;
                if side == -1 {
                    fa *= 0.5;
                }
                side = -1;
            } else {
                a = c;
                fa = fc;
                if side == 1 {
                    fb *= 0.5;
                }
                side = 1;
            }
        }
        self.ev_crossing = crossing;
        self.ev_g = g;
        b
    }

    /// Dense output at `ts` from the last accepted step ending at `(t, y)` with size `h`.
    fn dense(&mut self, k: &Coeffs, ts: f64, t: f64, h: f64, y: &[f64]) {
        let s = (ts - t) / h;
        for i in 0..self.n {
            self.ysample[i] = y[i]
                + s * (self.cont1[i]
                    + (s - k.c2m1) * (self.cont2[i] + (s - k.c1m1) * self.cont3[i]));
        }
    }
}

/// Hairer–Nørsett–Wanner starting step guess (one extra `f` evaluation).
fn initial_step_guess<S: OdeSystem>(
    sys: &mut S,
    t0: f64,
    y: &[f64],
    w: &mut Work,
    hmax: f64,
    stats: &mut IntegrationStats,
) -> f64 {
    let d0 = wrms(y, &w.scal);
    let d1 = wrms(&w.fx, &w.scal);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    }
    .min(hmax);
    for i in 0..w.n {
        w.ytmp[i] = y[i] + h0 * w.fx[i];
    }
    sys.rhs(t0 + h0, &w.ytmp, &mut w.ftmp);
    stats.rhs_evals += 1;
    for i in 0..w.n {
        w.ftmp[i] -= w.fx[i];
    }
    let d2 = wrms(&w.ftmp, &w.scal) / h0;
    let dm = d1.max(d2);
    let h1 = if dm <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / dm).powf(0.25)
    };
    let h = (100.0 * h0).min(h1).min(hmax);
    if h.is_finite() && h > 0.0 {
        h
    } else {
        1e-6f64.min(hmax)
    }
}

/// What has to be redone before the next step attempt.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Need {
    Jacobian,
    Decompose,
    Step,
}

/// How the Newton iteration ended.
enum Newton {
    Converged,
    /// Diverged or too many iterations: halve the step.
    Failed,
    /// Converging too slowly: retry with the step multiplied by this factor.
    Slow(f64),
}

/// Integrate from (t0, y0) to t_end. `on_sample(t, y)` is called at every sample time in
/// `sample_times` (sorted, within [t0, t_end]) using dense output, in order, and may stop the run.
/// Also `on_step(t, y, &stats)` after every accepted step (for progress bars); pass |_,_,_| {}.
///
/// Only forward integration (`t_end >= t0`) is supported. Samples at `t0` receive `y0`
/// exactly; all others come from the collocation polynomial of the step containing them
/// (order 3 uniformly, order 5 at step ends). On failure, samples already delivered stay
/// delivered and the [`Failure`] carries the last accepted state.
// The signature (eight arguments, `Failure` by value) is the crate's fixed API; the large
// error type is returned at most once per run.
#[allow(clippy::too_many_arguments, clippy::result_large_err)]
pub fn integrate<S: OdeSystem>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    sample_times: &[f64],
    settings: &RadauSettings,
    mut on_sample: impl FnMut(f64, &[f64]) -> Control,
    mut on_step: impl FnMut(f64, &[f64], &IntegrationStats),
) -> Result<Solution, Failure> {
    let n = sys.dim();
    let early = |error: IntegrationError| Failure {
        error,
        t: t0,
        y: y0.to_vec(),
        stats: IntegrationStats::default(),
    };
    if n == 0 {
        return Err(early(invalid("y0", "the system has no states")));
    }
    if y0.len() != n {
        return Err(early(invalid(
            "y0",
            format!("has {} entries but the system has {n} states", y0.len()),
        )));
    }
    if let Err(e) = settings.validate(n) {
        return Err(early(e));
    }
    let nalg = sys.n_algebraic();
    if nalg > 0 && (nalg >= n || !sys.solves_iteration_matrices()) {
        return Err(early(invalid(
            "n_algebraic",
            format!(
                "{nalg} algebraic states of {n} need fewer than all states and a system \
                 that solves its own iteration matrices"
            ),
        )));
    }
    // the differential states (the error estimate's)
    let nd = n - nalg;
    if let Some(m) = sys.second_order_half() {
        if 2 * m != nd || m == 0 {
            return Err(early(invalid(
                "second_order_half",
                format!("must be half the differential state dimension {nd}, got {m}"),
            )));
        }
    }
    if !t0.is_finite() || !t_end.is_finite() || t_end < t0 {
        return Err(early(invalid(
            "t_end",
            format!("need finite t0 <= t_end, got t0 = {t0}, t_end = {t_end}"),
        )));
    }
    if sample_times.iter().any(|s| !(*s >= t0 && *s <= t_end))
        || sample_times.windows(2).any(|w| w[1] < w[0])
    {
        return Err(early(invalid(
            "sample_times",
            "must be sorted ascending and lie within [t0, t_end]",
        )));
    }

    let k = Coeffs::new();
    let half = sys.second_order_half();
    let mut w = Work::new(n, half, sys.solves_iteration_matrices(), settings);
    let mut stats = IntegrationStats::default();
    let mut t = t0;
    let mut y = y0.to_vec();
    macro_rules! fail {
        ($err:expr) => {
            return Err(Failure {
                error: $err,
                t,
                y,
                stats,
            })
        };
    }

    if !all_finite(&y) {
        fail!(IntegrationError::NonFinite { t });
    }
    // switching functions at the start of the step (`g_old`) and its end (`g_new`)
    let nsw = sys.n_switching();
    let mut g_old = vec![0.0; nsw];
    let mut g_new = vec![0.0; nsw];
    if nsw > 0 {
        sys.lock_modes(t, &y);
        sys.consistent_algebraic(t, &mut y);
        sys.switching(t, &y, &mut g_old);
    }
    sys.rhs(t, &y, &mut w.fx);
    stats.rhs_evals += 1;
    if !all_finite(&w.fx) {
        fail!(IntegrationError::NonFinite { t });
    }
    w.update_scal(&y);

    let mut next_sample = 0usize;
    while next_sample < sample_times.len() && sample_times[next_sample] <= t0 {
        if on_sample(t0, &y) == Control::Stop {
            return Ok(Solution {
                t,
                y,
                stats,
                stopped: true,
            });
        }
        next_sample += 1;
    }
    if t_end - t0 <= 10.0 * f64::EPSILON * t_end.abs() {
        // Empty (or round-off sized) interval: nothing to integrate.
        for &ts in &sample_times[next_sample..] {
            if on_sample(ts, &y) == Control::Stop {
                return Ok(Solution {
                    t: ts,
                    y,
                    stats,
                    stopped: true,
                });
            }
        }
        return Ok(Solution {
            t: t_end,
            y,
            stats,
            stopped: false,
        });
    }

    let nit = settings.max_newton_iterations;
    let thet = settings.jacobian_reuse_theta;
    let fnewt = (10.0 * f64::EPSILON / w.rtol).max(0.03f64.min(w.rtol.sqrt()));
    let cfac = SAFE * (1 + 2 * nit) as f64;
    let hmax = settings.max_step.min(t_end - t0);

    let mut h = if settings.initial_step > 0.0 {
        settings.initial_step
    } else {
        initial_step_guess(sys, t0, &y, &mut w, hmax, &mut stats)
    }
    .min(hmax);
    let mut last = false;
    if t + h * 1.0001 >= t_end {
        h = t_end - t;
        last = true;
    }

    let mut first = true;
    let mut reject = false;
    let mut caljac = false;
    let mut faccon = 1.0f64;
    let mut theta;
    let mut hold = h;
    let mut hacc = h;
    let mut erracc = 1e-2;
    let mut fac1 = 0.0;
    let mut alphn = 0.0;
    let mut betan = 0.0;
    let mut nsing = 0usize;
    let mut attempts = 0usize;
    let mut need = Need::Jacobian;

    loop {
        if (!last && h < settings.min_step) || 0.1 * h <= t.abs() * f64::EPSILON {
            fail!(IntegrationError::StepSizeUnderflow { t, h });
        }
        if need == Need::Jacobian {
            if let Err(e) = w.jacobian(sys, t, &y, &mut stats) {
                fail!(e);
            }
            caljac = true;
            need = Need::Decompose;
        }
        if need == Need::Decompose {
            fac1 = k.u1 / h;
            alphn = k.alph / h;
            betan = k.beta / h;
            stats.lu_factorizations += 1;
            if !w.lin.decompose_by(sys, &w.jac, fac1, alphn, betan) {
                nsing += 1;
                if nsing >= 5 {
                    fail!(IntegrationError::SingularMatrix { t });
                }
                h *= 0.5;
                reject = true;
                last = false;
                need = if caljac {
                    Need::Decompose
                } else {
                    Need::Jacobian
                };
                continue;
            }
        }

        attempts += 1;
        if attempts > settings.max_steps {
            fail!(IntegrationError::TooManySteps {
                t,
                steps: attempts - 1
            });
        }
        let xph = if last { t_end } else { t + h };

        // Starting values for Newton: the previous collocation polynomial.
        if first {
            for v in [
                &mut w.z1, &mut w.z2, &mut w.z3, &mut w.f1, &mut w.f2, &mut w.f3,
            ] {
                v.fill(0.0);
            }
        } else {
            let c3q = h / hold;
            let c1q = k.c1 * c3q;
            let c2q = k.c2 * c3q;
            for i in 0..n {
                let ak1 = w.cont1[i];
                let ak2 = w.cont2[i];
                let ak3 = w.cont3[i];
                let z1i = c1q * (ak1 + (c1q - k.c2m1) * (ak2 + (c1q - k.c1m1) * ak3));
                let z2i = c2q * (ak1 + (c2q - k.c2m1) * (ak2 + (c2q - k.c1m1) * ak3));
                let z3i = c3q * (ak1 + (c3q - k.c2m1) * (ak2 + (c3q - k.c1m1) * ak3));
                w.z1[i] = z1i;
                w.z2[i] = z2i;
                w.z3[i] = z3i;
                w.f1[i] = TI11 * z1i + TI12 * z2i + TI13 * z3i;
                w.f2[i] = TI21 * z1i + TI22 * z2i + TI23 * z3i;
                w.f3[i] = TI31 * z1i + TI32 * z2i + TI33 * z3i;
            }
        }

        // Simplified Newton iteration.
        let mut newt = 0usize;
        faccon = faccon.max(f64::EPSILON).powf(0.8);
        theta = thet.abs();
        let mut dynold = 0.0f64;
        let mut thqold = 0.0f64;
        let outcome = loop {
            if newt >= nit {
                break Newton::Failed;
            }
            for i in 0..n {
                w.ytmp[i] = y[i] + w.z1[i];
            }
            sys.rhs(t + k.c1 * h, &w.ytmp, &mut w.z1);
            for i in 0..n {
                w.ytmp[i] = y[i] + w.z2[i];
            }
            sys.rhs(t + k.c2 * h, &w.ytmp, &mut w.z2);
            for i in 0..n {
                w.ytmp[i] = y[i] + w.z3[i];
            }
            sys.rhs(xph, &w.ytmp, &mut w.z3);
            stats.rhs_evals += 3;
            for i in 0..n {
                let (a1, a2, a3) = (w.z1[i], w.z2[i], w.z3[i]);
                // M z: zero on the algebraic rows
                let mass = if i < nd { 1.0 } else { 0.0 };
                let s2 = -w.f2[i] * mass;
                let s3 = -w.f3[i] * mass;
                w.z1[i] = TI11 * a1 + TI12 * a2 + TI13 * a3 - w.f1[i] * fac1 * mass;
                w.z2[i] = TI21 * a1 + TI22 * a2 + TI23 * a3 + s2 * alphn - s3 * betan;
                w.z3[i] = TI31 * a1 + TI32 * a2 + TI33 * a3 + s3 * alphn + s2 * betan;
            }
            w.lin.solve_real_by(sys, &mut w.z1);
            w.lin.solve_complex_by(sys, &mut w.z2, &mut w.z3);
            newt += 1;
            stats.newton_iterations += 1;
            let mut sum = 0.0;
            for i in 0..n {
                let d = w.scal[i];
                let (a, b, c) = (w.z1[i] / d, w.z2[i] / d, w.z3[i] / d);
                sum += a * a + b * b + c * c;
            }
            let dyno = (sum / (3 * n) as f64).sqrt();
            if !dyno.is_finite() {
                break Newton::Failed;
            }
            if newt > 1 && newt < nit {
                let thq = dyno / dynold;
                theta = if newt == 2 {
                    thq
                } else {
                    (thq * thqold).sqrt()
                };
                thqold = thq;
                if theta < 0.99 {
                    faccon = theta / (1.0 - theta);
                    let dyth = faccon * dyno * theta.powi((nit - 1 - newt) as i32) / fnewt;
                    if dyth >= 1.0 {
                        let qnewt = dyth.clamp(1e-4, 20.0);
                        break Newton::Slow(0.8 * qnewt.powf(-1.0 / (4 + nit - 1 - newt) as f64));
                    }
                } else {
                    break Newton::Failed;
                }
            }
            dynold = dyno.max(f64::EPSILON);
            for i in 0..n {
                let f1i = w.f1[i] + w.z1[i];
                let f2i = w.f2[i] + w.z2[i];
                let f3i = w.f3[i] + w.z3[i];
                w.f1[i] = f1i;
                w.f2[i] = f2i;
                w.f3[i] = f3i;
                w.z1[i] = T11 * f1i + T12 * f2i + T13 * f3i;
                w.z2[i] = T21 * f1i + T22 * f2i + T23 * f3i;
                w.z3[i] = T31 * f1i + f2i;
            }
            if faccon * dyno <= fnewt {
                break Newton::Converged;
            }
        };

        match outcome {
            Newton::Converged => {}
            Newton::Failed | Newton::Slow(_) => {
                stats.newton_failures += 1;
                h *= match outcome {
                    Newton::Slow(f) => f,
                    _ => 0.5,
                };
                reject = true;
                last = false;
                need = if caljac {
                    Need::Decompose
                } else {
                    Need::Jacobian
                };
                continue;
            }
        }

        // Embedded error estimate (with the refined estimate on the first step and after
        // a rejection).
        let hee1 = k.dd1 / h;
        let hee2 = k.dd2 / h;
        let hee3 = k.dd3 / h;
        for i in 0..n {
            // M e + f(y0): the algebraic rows have no mass
            let e = if i < nd {
                hee1 * w.z1[i] + hee2 * w.z2[i] + hee3 * w.z3[i]
            } else {
                0.0
            };
            w.f2[i] = e;
            w.ftmp[i] = e + w.fx[i];
        }
        w.lin.solve_real_by(sys, &mut w.ftmp);
        let mut err = error_norm(&w.ftmp[..nd], &w.scal[..nd]);
        if err >= 1.0 && (first || reject) {
            for i in 0..n {
                w.ytmp[i] = y[i] + w.ftmp[i];
            }
            sys.rhs(t, &w.ytmp, &mut w.f1);
            stats.rhs_evals += 1;
            for i in 0..n {
                w.ftmp[i] = w.f1[i] + w.f2[i];
            }
            w.lin.solve_real_by(sys, &mut w.ftmp);
            err = error_norm(&w.ftmp[..nd], &w.scal[..nd]);
        }

        let fac = SAFE.min(cfac / (newt + 2 * nit) as f64);
        let mut quot = (err.powf(0.25) / fac).clamp(FACR, FACL);
        let mut hnew = h / quot;

        if err < 1.0 {
            // Accepted.
            first = false;
            nsing = 0;
            stats.steps += 1;
            if stats.steps > 1 {
                let facgus =
                    ((hacc / h) * (err * err / erracc).powf(0.25) / SAFE).clamp(FACR, FACL);
                quot = quot.max(facgus);
                hnew = h / quot;
            }
            hacc = h;
            erracc = err.max(1e-2);
            hold = h;
            let t_step_start = t;
            t = xph;
            for i in 0..n {
                y[i] += w.z3[i];
                let z1i = w.z1[i];
                let z2i = w.z2[i];
                w.cont1[i] = (z2i - w.z3[i]) / k.c2m1;
                let ak = (z1i - z2i) / k.c1mc2;
                let acont3 = (ak - z1i / k.c1) / k.c2;
                w.cont2[i] = (ak - w.cont1[i]) / k.c1m1;
                w.cont3[i] = w.cont2[i] - acont3;
            }
            stats.last_step = h;
            stats.min_step_taken = if stats.steps == 1 {
                h
            } else {
                stats.min_step_taken.min(h)
            };
            if !all_finite(&y) {
                fail!(IntegrationError::NonFinite { t });
            }
            w.update_scal(&y);

            // An event in the step: the earliest sign change of the switching functions
            // that ended it negative, on the dense output (which follows the held
            // mode's smooth piece, the system's own right-hand side up to the event).
            let mut event = None;
            if nsw > 0 {
                sys.switching(t, &y, &mut g_new);
                if g_new.iter().any(|g| *g < 0.0) {
                    // to a fraction of the step tied to its error control: a hundredth
                    // of rtol' (so a jump of the right-hand side located late by the
                    // tolerance moves the state by well under the step's error)
                    let tol =
                        (0.01 * w.rtol * (t - t_step_start)).max(4.0 * f64::EPSILON * t.abs());
                    event = Some(w.locate_event(
                        sys,
                        &k,
                        t_step_start,
                        t,
                        hold,
                        &y,
                        &g_old,
                        &g_new,
                        tol,
                        &mut stats,
                    ));
                } else {
                    std::mem::swap(&mut g_old, &mut g_new);
                }
            }

            if let Some(ts) = w.emit_samples(
                &k,
                t,
                hold,
                &y,
                sample_times,
                &mut next_sample,
                event.unwrap_or(t),
                &mut on_sample,
            ) {
                return Ok(Solution {
                    t: ts,
                    y: w.ysample.clone(),
                    stats,
                    stopped: true,
                });
            }
            if let Some(te) = event {
                // cut the step at the event and restart from there in the new mode,
                // as from a first step: Newton from zero, fresh Jacobian and
                // factorisations, the refined error estimate
                w.dense(&k, te, t, hold, &y);
                y.copy_from_slice(&w.ysample);
                t = te;
                stats.events += 1;
                sys.lock_modes(t, &y);
                sys.consistent_algebraic(t, &mut y);
                sys.switching(t, &y, &mut g_old);
                w.update_scal(&y);
                on_step(t, &y, &stats);
                sys.rhs(t, &y, &mut w.fx);
                stats.rhs_evals += 1;
                if !all_finite(&w.fx) {
                    fail!(IntegrationError::NonFinite { t });
                }
                first = true;
                reject = false;
                caljac = false;
                need = Need::Jacobian;
                h = hnew.min(hmax);
                last = false;
                if t + h * 1.0001 >= t_end {
                    h = t_end - t;
                    last = true;
                    if h <= 10.0 * f64::EPSILON * t_end.abs() {
                        return Ok(Solution {
                            t: t_end,
                            y,
                            stats,
                            stopped: false,
                        });
                    }
                }
                continue;
            }
            on_step(t, &y, &stats);
            if sys.stop_requested() {
                return Ok(Solution {
                    t,
                    y,
                    stats,
                    stopped: true,
                });
            }
            caljac = false;
            if last {
                return Ok(Solution {
                    t,
                    y,
                    stats,
                    stopped: false,
                });
            }
            sys.rhs(t, &y, &mut w.fx);
            stats.rhs_evals += 1;
            if !all_finite(&w.fx) {
                fail!(IntegrationError::NonFinite { t });
            }

            hnew = hnew.min(hmax);
            if reject {
                hnew = hnew.min(h);
            }
            reject = false;
            let reuse_jac = theta <= thet;
            if t + hnew * 1.0001 >= t_end {
                h = t_end - t;
                last = true;
                if h <= 10.0 * f64::EPSILON * t_end.abs() {
                    // Round-off remainder: we are at t_end.
                    t = t_end;
                    if let Some(ts) = w.emit_samples(
                        &k,
                        t,
                        hold,
                        &y,
                        sample_times,
                        &mut next_sample,
                        f64::INFINITY,
                        &mut on_sample,
                    ) {
                        return Ok(Solution {
                            t: ts,
                            y: w.ysample.clone(),
                            stats,
                            stopped: true,
                        });
                    }
                    return Ok(Solution {
                        t,
                        y,
                        stats,
                        stopped: false,
                    });
                }
                need = if reuse_jac {
                    Need::Decompose
                } else {
                    Need::Jacobian
                };
            } else {
                let qt = hnew / h;
                if reuse_jac && (QUOT1..=QUOT2).contains(&qt) {
                    need = Need::Step;
                } else {
                    h = hnew;
                    need = if reuse_jac {
                        Need::Decompose
                    } else {
                        Need::Jacobian
                    };
                }
            }
        } else {
            // Rejected.
            reject = true;
            last = false;
            if first {
                h *= 0.1;
            } else {
                h = hnew;
            }
            stats.rejected_steps += 1;
            need = if caljac {
                Need::Decompose
            } else {
                Need::Jacobian
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[allow(clippy::result_large_err)]
    fn run<S: OdeSystem>(
        sys: &mut S,
        y0: &[f64],
        t_end: f64,
        settings: &RadauSettings,
    ) -> Result<Solution, Failure> {
        integrate(
            sys,
            0.0,
            y0,
            t_end,
            &[],
            settings,
            |_, _| Control::Continue,
            |_, _, _| {},
        )
    }

    fn tol(rtol: f64, atol: f64) -> RadauSettings {
        RadauSettings {
            rtol,
            atol: vec![atol],
            ..RadauSettings::default()
        }
    }

    /// y' = -lambda (y - cos t).
    struct Decay {
        lambda: f64,
    }

    impl Decay {
        /// Closed form with y(0) = 0.
        fn exact(&self, t: f64) -> f64 {
            let l = self.lambda;
            let a = l * l / (l * l + 1.0);
            let b = l / (l * l + 1.0);
            a * t.cos() + b * t.sin() - a * (-l * t).exp()
        }
    }

    impl OdeSystem for Decay {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = -self.lambda * (y[0] - t.cos());
        }
    }

    /// Van der Pol in Hairer's scaled form, y1' = y2, y2' = ((1 - y1^2) y2 - y1)/eps.
    struct VanDerPol {
        eps: f64,
        analytic: bool,
        rhs_calls: usize,
    }

    impl VanDerPol {
        fn new(analytic: bool) -> Self {
            Self {
                eps: 1e-6,
                analytic,
                rhs_calls: 0,
            }
        }
    }

    impl OdeSystem for VanDerPol {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
            self.rhs_calls += 1;
            dy[0] = y[1];
            dy[1] = ((1.0 - y[0] * y[0]) * y[1] - y[0]) / self.eps;
        }
        fn jacobian(&mut self, _t: f64, y: &[f64], jac: &mut [f64]) -> bool {
            if !self.analytic {
                return false;
            }
            jac[0] = 0.0;
            jac[1] = 1.0;
            jac[2] = (-2.0 * y[0] * y[1] - 1.0) / self.eps;
            jac[3] = (1.0 - y[0] * y[0]) / self.eps;
            true
        }
    }

    /// Initial value of the IVP test set's VDPOL problem (Mazzia et al.).
    const VDP_Y0: [f64; 2] = [2.0, 0.0];

    fn vdp(rtol: f64, analytic: bool) -> Solution {
        let mut sys = VanDerPol::new(analytic);
        let sol = run(&mut sys, &VDP_Y0, 2.0, &tol(rtol, rtol)).expect("van der Pol");
        assert_eq!(sol.stats.rhs_evals, sys.rhs_calls, "rhs accounting");
        sol
    }

    struct Robertson;

    impl OdeSystem for Robertson {
        fn dim(&self) -> usize {
            3
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
            let r1 = 0.04 * y[0];
            let r2 = 1e4 * y[1] * y[2];
            let r3 = 3e7 * y[1] * y[1];
            dy[0] = -r1 + r2;
            dy[1] = r1 - r2 - r3;
            dy[2] = r3;
        }
    }

    /// x' = v, v' = -omega^2 x.
    struct Oscillator {
        omega: f64,
    }

    impl OdeSystem for Oscillator {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = y[1];
            dy[1] = -self.omega * self.omega * y[0];
        }
        fn jacobian(&mut self, _t: f64, _y: &[f64], jac: &mut [f64]) -> bool {
            jac.copy_from_slice(&[0.0, 1.0, -self.omega * self.omega, 0.0]);
            true
        }
    }

    struct Blowup;

    impl OdeSystem for Blowup {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = y[0] * y[0];
        }
    }

    #[test]
    fn decay_matches_closed_form() {
        for rtol in [1e-4, 1e-6, 1e-8] {
            let mut sys = Decay { lambda: 1000.0 };
            let sol = run(&mut sys, &[0.0], 1.0, &tol(rtol, rtol * 1e-3)).unwrap();
            let exact = sys.exact(1.0);
            let err = (sol.y[0] - exact).abs() / exact.abs();
            eprintln!("decay rtol {rtol:e}: rel err {err:.3e}, {:?}", sol.stats);
            assert!(err < 2.0 * rtol, "rtol {rtol}: rel err {err}");
            assert_eq!(sol.t, 1.0);
        }
    }

    #[test]
    fn van_der_pol_stiff() {
        let start = std::time::Instant::now();
        let sol = vdp(1e-6, false);
        let elapsed = start.elapsed();
        let reference = vdp(1e-10, false);
        eprintln!(
            "vdp rtol 1e-6: {:?} in {:?}\n  y = {:?}\nvdp rtol 1e-10: {:?}\n  y = {:?}",
            sol.stats, elapsed, sol.y, reference.stats, reference.y
        );
        // Reference from the IVP test set (Mazzia et al.), eps = 1e-6, t = 2.
        let literature = [1.706_167_732_170_483, -0.892_809_701_024_797_5];
        for i in 0..2 {
            let rel_ref = (reference.y[i] - literature[i]).abs() / literature[i].abs();
            assert!(rel_ref < 1e-8, "reference component {i}: rel err {rel_ref}");
            let rel = (sol.y[i] - reference.y[i]).abs() / reference.y[i].abs();
            assert!(rel < 1e-4, "component {i}: rel err {rel}");
        }
        assert!(sol.stats.steps < 600, "steps {}", sol.stats.steps);
        // Jacobian and LU reuse.
        assert!(sol.stats.jacobian_evals * 10 < sol.stats.steps * 8);
        assert!(
            sol.stats.lu_factorizations
                < sol.stats.steps + sol.stats.rejected_steps + sol.stats.newton_failures
        );
        assert!(sol.stats.min_step_taken > 0.0 && sol.stats.min_step_taken < 1e-5);
    }

    /// Three masses on stiff nonlinear springs with damping (second order, m = 3), to
    /// compare the reduced `m x m` linear algebra against the full `2m x 2m` one.
    struct StiffTrio {
        declare_second_order: bool,
        analytic: bool,
    }

    impl OdeSystem for StiffTrio {
        fn dim(&self) -> usize {
            6
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
            let (x, v) = y.split_at(3);
            dy[..3].copy_from_slice(v);
            // springs: wall-x0, x0-x1, x1-x2 with k (1 + s^2); dampers on each mass
            let k = [1e6, 3e5, 1e4];
            let s = [x[0], x[1] - x[0], x[2] - x[1]];
            let f: Vec<f64> = (0..3).map(|i| k[i] * s[i] * (1.0 + s[i] * s[i])).collect();
            dy[3] = -f[0] + f[1] - 20.0 * v[0];
            dy[4] = -f[1] + f[2] - 5.0 * v[1] * (1.0 + v[1] * v[1]);
            dy[5] = -f[2] - 0.1 * v[2];
        }
        fn jacobian(&mut self, _t: f64, y: &[f64], jac: &mut [f64]) -> bool {
            if !self.analytic {
                return false;
            }
            let (x, v) = y.split_at(3);
            let k = [1e6, 3e5, 1e4];
            let s = [x[0], x[1] - x[0], x[2] - x[1]];
            let d: Vec<f64> = (0..3).map(|i| k[i] * (1.0 + 3.0 * s[i] * s[i])).collect();
            // only rows 3..6 are read in the second-order form: poison the first three
            let top = if self.declare_second_order {
                f64::NAN
            } else {
                0.0
            };
            jac[..18].fill(top);
            if !self.declare_second_order {
                for i in 0..3 {
                    jac[i * 6 + 3 + i] = 1.0;
                }
            }
            jac[18..].fill(0.0);
            let row = |i: usize, j: usize| (3 + i) * 6 + j;
            jac[row(0, 0)] = -d[0] - d[1];
            jac[row(0, 1)] = d[1];
            jac[row(1, 0)] = d[1];
            jac[row(1, 1)] = -d[1] - d[2];
            jac[row(1, 2)] = d[2];
            jac[row(2, 1)] = d[2];
            jac[row(2, 2)] = -d[2];
            jac[row(0, 3)] = -20.0;
            jac[row(1, 4)] = -5.0 * (1.0 + 3.0 * v[1] * v[1]);
            jac[row(2, 5)] = -0.1;
            true
        }
        fn second_order_half(&self) -> Option<usize> {
            self.declare_second_order.then_some(3)
        }
    }

    #[test]
    fn second_order_reduction_matches_full_linear_algebra() {
        let y0 = [0.01, -0.02, 0.05, 0.0, 3.0, -1.0];
        for analytic in [false, true] {
            let mut full = StiffTrio {
                declare_second_order: false,
                analytic,
            };
            let mut reduced = StiffTrio {
                declare_second_order: true,
                analytic,
            };
            let settings = tol(1e-7, 1e-10);
            let a = run(&mut full, &y0, 0.5, &settings).unwrap();
            let b = run(&mut reduced, &y0, 0.5, &settings).unwrap();
            // The same linear systems solved two ways; round-off flips a few of the
            // controller's decisions over thousands of steps, nothing more.
            let (sa, sb) = (a.stats.steps as f64, b.stats.steps as f64);
            assert!((sa - sb).abs() < 0.01 * sa, "steps {sa} vs {sb}");
            assert!(
                a.stats.steps > 50,
                "the problem must be stiff enough to test"
            );
            for i in 0..6 {
                let scale = a.y[i].abs().max(1e-3);
                assert!(
                    (a.y[i] - b.y[i]).abs() < 1e-6 * scale,
                    "analytic {analytic} component {i}: full {} reduced {}",
                    a.y[i],
                    b.y[i]
                );
            }
        }
        // The reduced solves against the full ones on one matrix, to round-off.
        let m = 4;
        let n = 2 * m;
        let mut jac = vec![0.0; n * n];
        for i in 0..m {
            jac[i * n + m + i] = 1.0;
            for j in 0..n {
                let x = ((i * 7 + j * 13) % 11) as f64 - 5.0;
                jac[(m + i) * n + j] = 1e4 * x + if j == i { -3e5 } else { 0.0 };
            }
        }
        let (fac1, alphn, betan) = (2e3, 1.5e3, 9e2);
        let mut full = Linear::new(n, None, false);
        let mut red = Linear::new(n, Some(m), false);
        assert!(full.decompose(&jac, fac1, alphn, betan));
        assert!(red.decompose(&jac, fac1, alphn, betan));
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
        let c: Vec<f64> = (0..n).map(|i| (i as f64 * 1.3).cos()).collect();
        let (mut x1, mut x2) = (b.clone(), b.clone());
        full.solve_real(&mut x1);
        red.solve_real(&mut x2);
        let (mut re1, mut im1, mut re2, mut im2) = (b.clone(), c.clone(), b.clone(), c.clone());
        full.solve_complex(&mut re1, &mut im1);
        red.solve_complex(&mut re2, &mut im2);
        for (u, v) in [(&x1, &x2), (&re1, &re2), (&im1, &im2)] {
            for i in 0..n {
                assert!(
                    (u[i] - v[i]).abs() <= 1e-12 * u.iter().fold(0.0f64, |a, x| a.max(x.abs())),
                    "entry {i}: full {} reduced {}",
                    u[i],
                    v[i]
                );
            }
        }
        // A wrong half size is refused.
        struct Wrong;
        impl OdeSystem for Wrong {
            fn dim(&self) -> usize {
                3
            }
            fn rhs(&mut self, _t: f64, _y: &[f64], dy: &mut [f64]) {
                dy.fill(0.0);
            }
            fn second_order_half(&self) -> Option<usize> {
                Some(1)
            }
        }
        let e = run(&mut Wrong, &[0.0; 3], 1.0, &tol(1e-6, 1e-9)).unwrap_err();
        assert!(
            e.error.to_string().contains("second_order_half"),
            "{}",
            e.error
        );
    }

    #[test]
    fn robertson_conserves_mass() {
        let mut sys = Robertson;
        let settings = RadauSettings {
            rtol: 1e-6,
            atol: vec![1e-8, 1e-14, 1e-8],
            initial_step: 0.0,
            ..RadauSettings::default()
        };
        let mut worst_sum = 0.0f64;
        let mut most_negative = 0.0f64;
        let mut at40 = None;
        let sol = integrate(
            &mut sys,
            0.0,
            &[1.0, 0.0, 0.0],
            1e5,
            &[40.0],
            &settings,
            |_, y| {
                at40 = Some(y.to_vec());
                Control::Continue
            },
            |_, y, _| {
                worst_sum = worst_sum.max((y.iter().sum::<f64>() - 1.0).abs());
                most_negative = most_negative.min(y.iter().copied().fold(0.0, f64::min));
            },
        )
        .unwrap();
        eprintln!(
            "robertson: {:?}\n  y = {:?}, worst |sum-1| = {worst_sum:e}, min y = {most_negative:e}",
            sol.stats, sol.y
        );
        assert!(worst_sum < 1e-8, "sum drift {worst_sum}");
        assert!(most_negative > -1e-12, "negative state {most_negative}");
        // Classical values at t = 40.
        let y40 = at40.expect("sample at t = 40");
        let expected = [0.715_827_068_7, 9.185_534_764e-6, 0.284_163_745_7];
        for i in 0..3 {
            let rel = (y40[i] - expected[i]).abs() / expected[i];
            assert!(rel < 1e-4, "t = 40, component {i}: rel err {rel}");
        }
        assert!(sol.stats.steps < 500, "steps {}", sol.stats.steps);
    }

    /// Global error (x, v/omega) at t_end against the exact solution, and the amplitude.
    fn oscillator(rtol: f64, periods: f64) -> (f64, f64, IntegrationStats) {
        let omega = 2.0 * PI * 1e4;
        let mut sys = Oscillator { omega };
        let settings = RadauSettings {
            rtol,
            atol: vec![rtol, rtol * omega],
            initial_step: 0.0,
            ..RadauSettings::default()
        };
        let t_end = periods / 1e4;
        let sol = run(&mut sys, &[1.0, 0.0], t_end, &settings).unwrap();
        let (x, u) = (sol.y[0], sol.y[1] / omega);
        let err =
            ((x - (omega * t_end).cos()).powi(2) + (u + (omega * t_end).sin()).powi(2)).sqrt();
        let amp = (x * x + u * u).sqrt();
        (err, amp, sol.stats)
    }

    #[test]
    fn harmonic_oscillator_amplitude_and_convergence() {
        let (_, amp, stats) = oscillator(1e-10, 10.0);
        eprintln!(
            "oscillator rtol 1e-10: amplitude error {:e}, {stats:?}",
            amp - 1.0
        );
        assert!((amp - 1.0).abs() < 1e-5, "amplitude {amp}");
        let (e6, a6, s6) = oscillator(1e-6, 3.0);
        let (e8, a8, s8) = oscillator(1e-8, 3.0);
        eprintln!("oscillator 3 periods: rtol 1e-6 err {e6:e} amp {a6} ({} steps); rtol 1e-8 err {e8:e} amp {a8} ({} steps)", s6.steps, s8.steps);
        assert!(e8 < e6 / 10.0, "no convergence: {e6} -> {e8}");
        assert!((a8 - 1.0).abs() < 1e-5, "amplitude at rtol 1e-8: {a8}");
        assert!(s8.steps > s6.steps);
    }

    /// Samples every 1 ms of the decay problem; returns the worst sample error, the number
    /// of accepted steps and the number of samples that fall strictly inside a step.
    fn dense_decay(rtol: f64, max_step: f64) -> (f64, usize, usize) {
        let mut sys = Decay { lambda: 1000.0 };
        let times: Vec<f64> = (0..=1000).map(|i| i as f64 * 1e-3).collect();
        let mut got = Vec::new();
        let mut step_times = Vec::new();
        let settings = RadauSettings {
            max_step,
            ..tol(rtol, rtol * 1e-3)
        };
        let sol = integrate(
            &mut sys,
            0.0,
            &[0.0],
            1.0,
            &times,
            &settings,
            |t, y| {
                got.push((t, y[0]));
                Control::Continue
            },
            |t, _, _| step_times.push(t),
        )
        .unwrap();
        assert_eq!(got.len(), times.len());
        assert_eq!(got[0], (0.0, 0.0));
        let mut worst = 0.0f64;
        for (&(t, y), &ts) in got.iter().zip(&times) {
            assert_eq!(t, ts, "samples in order at the requested times");
            worst = worst.max((y - sys.exact(t)).abs());
        }
        let interior = times.iter().filter(|t| !step_times.contains(t)).count();
        eprintln!(
            "dense output rtol {rtol:e} max_step {max_step}: worst abs err {worst:e}, {} steps, \
             {interior} interior samples",
            sol.stats.steps
        );
        (worst, sol.stats.steps, interior)
    }

    #[test]
    fn dense_output_between_steps() {
        // With a step limit the collocation polynomial is as accurate as the steps.
        let (worst, steps, interior) = dense_decay(1e-6, 0.02);
        assert!(steps < 200);
        assert!(interior > 900, "samples should fall between steps");
        assert!(worst < 2e-6, "dense output error {worst}");
        // Unlimited steps become very long (h ~ 0.7 s); the interpolant is only O(h^4)
        // accurate there, but it still converges with the tolerance.
        let (w6, steps6, _) = dense_decay(1e-6, f64::INFINITY);
        let (w9, _, _) = dense_decay(1e-9, f64::INFINITY);
        assert!(steps6 < 50);
        assert!(w6 < 5e-4, "dense output error {w6}");
        assert!(
            w9 < w6 / 30.0,
            "dense output does not converge: {w6} -> {w9}"
        );
    }

    #[test]
    fn analytic_and_fd_jacobians_agree() {
        let fd = vdp(1e-6, false);
        let an = vdp(1e-6, true);
        eprintln!("fd {:?}\nanalytic {:?}", fd.stats, an.stats);
        for i in 0..2 {
            let rel = (fd.y[i] - an.y[i]).abs() / an.y[i].abs();
            assert!(rel < 1e-5, "component {i}: {rel}");
        }
        assert_eq!(an.stats.jacobian_rhs_evals, 0);
        assert!(an.stats.jacobian_evals > 0);
        assert_eq!(fd.stats.jacobian_rhs_evals, 2 * fd.stats.jacobian_evals);
        // Apart from the Jacobians, the runs cost about the same.
        let fd_other = fd.stats.rhs_evals - fd.stats.jacobian_rhs_evals;
        assert!(an.stats.rhs_evals as f64 <= 1.2 * fd_other as f64);
    }

    #[test]
    fn blowup_fails_near_singularity() {
        let mut sys = Blowup;
        let mut last_sample = 0.0;
        let times: Vec<f64> = (0..=20).map(|i| i as f64 * 0.1).collect();
        let failure = integrate(
            &mut sys,
            0.0,
            &[1.0],
            2.0,
            &times,
            &RadauSettings::default(),
            |t, _| {
                last_sample = t;
                Control::Continue
            },
            |_, _, _| {},
        )
        .expect_err("y' = y^2 blows up at t = 1");
        eprintln!(
            "blowup: {} at t = {}, y = {:?}, {:?}",
            failure.error, failure.t, failure.y, failure.stats
        );
        // The numerical blow-up time is within the tolerance of the exact one.
        assert!((failure.t - 1.0).abs() < 1e-5, "t = {}", failure.t);
        assert!(
            failure.y[0].is_finite() && failure.y[0] > 1e8,
            "y = {}",
            failure.y[0]
        );
        assert!(matches!(
            failure.error,
            IntegrationError::StepSizeUnderflow { .. } | IntegrationError::NonFinite { .. }
        ));
        assert!(failure.stats.steps > 10);
        assert!(
            (0.9..=1.0).contains(&last_sample),
            "last sample {last_sample}"
        );
    }

    #[test]
    fn halving_tolerance_converges() {
        let reference = vdp(1e-10, true);
        // Scaled distance in units of the requested tolerance.
        let dist = |a: &[f64], b: &[f64], rtol: f64| {
            (0..2)
                .map(|i| (a[i] - b[i]).abs() / (rtol * (1.0 + reference.y[i].abs())))
                .fold(0.0, f64::max)
        };
        let mut errors = Vec::new();
        for rtol in [1e-5, 1e-6, 1e-7] {
            let a = vdp(rtol, true);
            let b = vdp(rtol / 2.0, true);
            let change = dist(&a.y, &b.y, rtol);
            let err = dist(&a.y, &reference.y, rtol);
            eprintln!(
                "rtol {rtol:e}: halving changes the end value by {change:.3} tolerances, \
                 error {err:.3} tolerances"
            );
            // The error control promises errors of about one tolerance unit; halving the
            // tolerance must move the result by less than that.
            assert!(change > 0.0 && change < 1.0, "rtol {rtol}: change {change}");
            assert!(err < 1.0, "rtol {rtol}: error {err}");
            errors.push(err * rtol);
        }
        assert!(errors[2] < errors[0] / 10.0, "no convergence: {errors:?}");
    }

    /// Decay that asks to stop once its right-hand side has been evaluated `after`
    /// times (a Ctrl-C arriving between samples).
    struct StopsSoon {
        decay: Decay,
        calls: usize,
        after: usize,
    }

    impl OdeSystem for StopsSoon {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
            self.calls += 1;
            self.decay.rhs(t, y, dy);
        }
        fn stop_requested(&self) -> bool {
            self.calls >= self.after
        }
    }

    /// A stop request ends the run at the next accepted step, long before the next
    /// sample, with the state there on the solution (not at a sample time).
    #[test]
    fn a_stop_request_ends_the_run_between_samples() {
        let mut sys = StopsSoon {
            decay: Decay { lambda: 1000.0 },
            calls: 0,
            after: 30,
        };
        let mut steps = 0;
        let sol = integrate(
            &mut sys,
            0.0,
            &[0.0],
            10.0,
            &[10.0],
            &RadauSettings::default(),
            |_, _| Control::Continue,
            |_, _, _| steps += 1,
        )
        .unwrap();
        assert!(sol.stopped);
        assert!(sol.t > 0.0 && sol.t < 10.0, "stopped at {}", sol.t);
        assert_eq!(steps, sol.stats.steps, "one check per accepted step");
        assert!((sol.y[0] - sys.decay.exact(sol.t)).abs() < 1e-5);
    }

    #[test]
    fn stop_and_invalid_settings() {
        let mut sys = Decay { lambda: 1000.0 };
        let mut count = 0;
        let sol = integrate(
            &mut sys,
            0.0,
            &[0.0],
            1.0,
            &[0.1, 0.2, 0.3],
            &RadauSettings::default(),
            |_, _| {
                count += 1;
                if count == 2 {
                    Control::Stop
                } else {
                    Control::Continue
                }
            },
            |_, _, _| {},
        )
        .unwrap();
        assert!(sol.stopped);
        assert_eq!(sol.t, 0.2);
        assert!((sol.y[0] - sys.exact(0.2)).abs() < 1e-5);

        let bad = RadauSettings {
            atol: vec![1e-9, 1e-9],
            ..RadauSettings::default()
        };
        assert!(matches!(
            bad.validate(3),
            Err(IntegrationError::InvalidSetting { field: "atol", .. })
        ));
        assert!(RadauSettings {
            rtol: 0.0,
            ..RadauSettings::default()
        }
        .validate(1)
        .is_err());
        assert!(RadauSettings::default().validate(5).is_ok());
        let err = run(&mut sys, &[0.0], 1.0, &bad).unwrap_err();
        assert!(matches!(err.error, IntegrationError::InvalidSetting { .. }));
        let unsorted = integrate(
            &mut sys,
            0.0,
            &[0.0],
            1.0,
            &[0.5, 0.2],
            &RadauSettings::default(),
            |_, _| Control::Continue,
            |_, _, _| {},
        );
        assert!(unsorted.is_err());
    }

    /// Block on a belt (0.1 m/s) held by a spring, with a tanh-regularised Stribeck friction
    /// law: stick-slip with a friction slope of ~6e6 N s/m in the stick band.
    struct StickSlip {
        vreg: f64,
        analytic: bool,
    }

    impl StickSlip {
        const BELT: f64 = 0.1;
    }

    impl OdeSystem for StickSlip {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
            let vrel = y[1] - Self::BELT;
            let mu = (vrel / self.vreg).tanh() * (0.3 + 0.3 * (-vrel.abs() / 0.05).exp());
            dy[0] = y[1];
            dy[1] = -100.0 * y[0] - 9.81 * mu;
        }
        fn jacobian(&mut self, _t: f64, y: &[f64], jac: &mut [f64]) -> bool {
            if !self.analytic {
                return false;
            }
            let vrel = y[1] - Self::BELT;
            let u = vrel / self.vreg;
            let e = 0.3 * (-vrel.abs() / 0.05).exp();
            let dmu =
                (0.3 + e) / (self.vreg * u.cosh().powi(2)) - u.tanh() * e * vrel.signum() / 0.05;
            jac.copy_from_slice(&[0.0, 1.0, -100.0, -9.81 * dmu]);
            true
        }
    }

    #[test]
    fn stick_slip_with_per_component_atol() {
        let vreg = 1e-6;
        let stick_slip = |analytic: bool, rtol: f64, atol_v: f64| {
            let mut sys = StickSlip { vreg, analytic };
            let settings = RadauSettings {
                rtol,
                atol: vec![1e-9, atol_v],
                ..RadauSettings::default()
            };
            let mut slips = 0;
            let mut sticking = true;
            let sol = integrate(
                &mut sys,
                0.0,
                &[0.0, 0.0],
                5.0,
                &[],
                &settings,
                |_, _| Control::Continue,
                |_, y, _| {
                    let now = (y[1] - StickSlip::BELT).abs() < 1e3 * vreg;
                    if sticking && !now {
                        slips += 1;
                    }
                    sticking = now;
                },
            )
            .expect("stick-slip");
            (sol, slips)
        };
        let (reference, _) = stick_slip(true, 1e-9, 1e-11);
        let (an, slips) = stick_slip(true, 1e-6, 0.1 * vreg);
        let (fd, _) = stick_slip(false, 1e-6, 0.1 * vreg);
        eprintln!(
            "stick-slip: reference {:?} {:?}\n  analytic {:?} {:?} ({slips} slips)\n  fd {:?} {:?}",
            reference.y, reference.stats, an.y, an.stats, fd.y, fd.stats
        );
        assert!(
            slips >= 4,
            "expected repeated stick-slip, got {slips} slips"
        );
        for sol in [&an, &fd] {
            assert!(sol.stats.steps < 1000, "steps {}", sol.stats.steps);
            assert!((sol.y[0] - reference.y[0]).abs() < 1e-6, "x {:?}", sol.y);
            assert!((sol.y[1] - reference.y[1]).abs() < 1e-5, "v {:?}", sol.y);
        }
    }

    /// Fixed-fixed chain of `N` masses with stiff springs and stiffness-proportional
    /// damping, y = (x, x'), n = 2N; modes are discrete sines, so it has a closed form.
    struct Chain {
        masses: usize,
        k_over_m: f64,
        beta: f64,
        analytic: bool,
    }

    impl Chain {
        /// Stiffness operator (K/m) x for the fixed-fixed chain.
        fn stiffness(&self, x: &[f64], out: &mut [f64]) {
            let n = self.masses;
            for i in 0..n {
                let left = if i > 0 { x[i - 1] } else { 0.0 };
                let right = if i + 1 < n { x[i + 1] } else { 0.0 };
                out[i] = self.k_over_m * (2.0 * x[i] - left - right);
            }
        }

        fn mode(&self, j: usize, i: usize) -> f64 {
            (PI * (j * (i + 1)) as f64 / (self.masses + 1) as f64).sin()
        }

        fn omega(&self, j: usize) -> f64 {
            2.0 * self.k_over_m.sqrt() * (PI * j as f64 / (2 * (self.masses + 1)) as f64).sin()
        }

        /// Exact displacement of mass `i` at `t` for modal amplitudes `amps` at rest.
        fn exact(&self, amps: &[(usize, f64)], i: usize, t: f64) -> f64 {
            amps.iter()
                .map(|&(j, a)| {
                    let w = self.omega(j);
                    let z = 0.5 * self.beta * w;
                    let wd = w * (1.0 - z * z).sqrt();
                    let q = a
                        * (-z * w * t).exp()
                        * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin());
                    q * self.mode(j, i)
                })
                .sum()
        }
    }

    impl OdeSystem for Chain {
        fn dim(&self) -> usize {
            2 * self.masses
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
            let n = self.masses;
            let (x, v) = y.split_at(n);
            let (dx, dv) = dy.split_at_mut(n);
            dx.copy_from_slice(v);
            self.stiffness(x, dv);
            let mut kv = [0.0; 256];
            self.stiffness(v, &mut kv[..n]);
            for i in 0..n {
                dv[i] = -dv[i] - self.beta * kv[i];
            }
        }
        fn jacobian(&mut self, _t: f64, _y: &[f64], jac: &mut [f64]) -> bool {
            if !self.analytic {
                return false;
            }
            let n = self.masses;
            let dim = 2 * n;
            jac.fill(0.0);
            for i in 0..n {
                jac[i * dim + n + i] = 1.0;
                for (j, kij) in [(i.wrapping_sub(1), -1.0), (i, 2.0), (i + 1, -1.0)] {
                    if j < n {
                        jac[(n + i) * dim + j] = -self.k_over_m * kij;
                        jac[(n + i) * dim + n + j] = -self.beta * self.k_over_m * kij;
                    }
                }
            }
            true
        }
    }

    #[test]
    fn stiff_chain_with_200_states() {
        let amps = [(1usize, 1e-3), (3usize, 3e-4)];
        for analytic in [true, false] {
            let mut sys = Chain {
                masses: 100,
                k_over_m: 1e9,
                beta: 3.2e-7,
                analytic,
            };
            let top = sys.omega(100) / (2.0 * PI);
            let n = sys.masses;
            let mut y0 = vec![0.0; 2 * n];
            for (i, x) in y0[..n].iter_mut().enumerate() {
                *x = amps.iter().map(|&(j, a)| a * sys.mode(j, i)).sum();
            }
            let settings = RadauSettings {
                rtol: 1e-6,
                atol: [vec![1e-9; n], vec![1e-9 * sys.omega(3); n]].concat(),
                ..RadauSettings::default()
            };
            let t_end = 0.02;
            let start = std::time::Instant::now();
            let sol = run(&mut sys, &y0, t_end, &settings).expect("chain");
            let elapsed = start.elapsed();
            let worst = (0..n)
                .map(|i| (sol.y[i] - sys.exact(&amps, i, t_end)).abs())
                .fold(0.0, f64::max);
            eprintln!(
                "chain n = {} (top mode {top:.0} Hz), analytic {analytic}: worst err {worst:e} \
                 in {elapsed:?}, {:?}",
                2 * n,
                sol.stats
            );
            assert!(top > 9e3);
            assert!(worst < 1e-8, "worst displacement error {worst}");
            assert!(sol.stats.steps < 1000, "steps {}", sol.stats.steps);
            // Linear problem: Newton converges at once, so the Jacobian is never redone.
            assert_eq!(sol.stats.jacobian_evals, 1);
        }
    }
}
