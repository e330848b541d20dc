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
//! # Layout
//!
//! One file per part, as diffsol's `ode_solver/`: the coefficients (`tableau.rs`), the problem ([`OdeSystem`], `system.rs`), the settings and the report
//! (`settings.rs`, `report.rs`), the per-run buffers (`work.rs`), the iteration
//! matrices' linear algebra (`linear.rs`), the Newton iteration as a free function
//! (`newton.rs`), the error estimate (`estimate.rs`), the step-size controller
//! (`controller.rs`), the Jacobian/LU reuse policy (`jacobian_update.rs`), dense output
//! (`dense.rs`), event location (`events.rs`) and the algebraic states
//! (`algebraic.rs`); the step loop over them (`stepper.rs`: one attempt, the accepted
//! and the rejected step, the restart at an event) is the only file that calls the
//! others, and none of them refers back to it. [`integrate`] (this file) validates
//! the problem and hands it to the step loop.
//!
//! # Events
//!
//! A system with switching functions ([`OdeSystem::n_switching`]) holds its mode over
//! each step. After an accepted step the switching functions are evaluated at its end;
//! if one is negative, the first sign change on the step's dense output is located to
//! `0.01 rtol' h` by the Illinois variant of regula falsi, the step is cut there (its
//! samples up to the event delivered from its polynomial), the mode is chosen anew
//! ([`OdeSystem::lock_modes`], then [`OdeSystem::consistent_algebraic`]) and the run
//! restarts as from a first step: Newton from zero, a fresh Jacobian and
//! factorisations, the refined error estimate, and the step the controller proposed.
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

mod algebraic;
mod controller;
mod dense;
mod estimate;
mod events;
mod jacobian_update;
mod linear;
mod newton;
mod report;
mod settings;
mod stepper;
mod system;
mod tableau;
mod trace;
mod work;

#[cfg(test)]
mod tests;

pub use report::{Control, Failure, IntegrationError, IntegrationStats, Solution};
pub use settings::RadauSettings;
pub use system::OdeSystem;
pub use trace::{STEP_TRACE_ENV, STEP_TRACE_GROUPS_ENV};

use settings::invalid;
use stepper::Stepper;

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
    let nd = match check_problem(sys, t0, y0, t_end, sample_times, settings) {
        Ok(nd) => nd,
        Err(error) => {
            return Err(Failure {
                error,
                t: t0,
                y: y0.to_vec(),
                stats: IntegrationStats::default(),
            })
        }
    };
    let mut stepper = Stepper::new(sys, settings, t0, y0, t_end, nd);
    match stepper.run(sample_times, &mut on_sample, &mut on_step) {
        Ok(solution) => Ok(solution),
        Err(error) => Err(Failure {
            error,
            t: stepper.t,
            y: std::mem::take(&mut stepper.y),
            stats: std::mem::take(&mut stepper.stats),
        }),
    }
}

/// Check the problem before a run; returns the number of differential states.
fn check_problem<S: OdeSystem>(
    sys: &S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    sample_times: &[f64],
    settings: &RadauSettings,
) -> Result<usize, IntegrationError> {
    let n = sys.dim();
    if n == 0 {
        return Err(invalid("y0", "the system has no states"));
    }
    if y0.len() != n {
        return Err(invalid(
            "y0",
            format!("has {} entries but the system has {n} states", y0.len()),
        ));
    }
    settings.validate(n)?;
    let nd = algebraic::differential_states(sys, n)?;
    if let Some(m) = sys.second_order_half() {
        if 2 * m != nd || m == 0 {
            return Err(invalid(
                "second_order_half",
                format!("must be half the differential state dimension {nd}, got {m}"),
            ));
        }
    }
    if !t0.is_finite() || !t_end.is_finite() || t_end < t0 {
        return Err(invalid(
            "t_end",
            format!("need finite t0 <= t_end, got t0 = {t0}, t_end = {t_end}"),
        ));
    }
    if sample_times.iter().any(|s| !(*s >= t0 && *s <= t_end))
        || sample_times.windows(2).any(|w| w[1] < w[0])
    {
        return Err(invalid(
            "sample_times",
            "must be sorted ascending and lie within [t0, t_end]",
        ));
    }
    Ok(nd)
}
