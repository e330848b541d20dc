//! The problem the integrator solves: a first-order system `y' = f(t, y)`, optionally
//! second order in first-order form, with its own iteration-matrix solves, switching
//! functions (events) and algebraic states (`M y' = f`, `M = diag(I, 0)`).

use faer::c64;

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
    /// `jac`; it reports a non-finite Jacobian by a non-finite *last* entry of `jac`
    /// (the only entry the integrator then checks, instead of scanning an `n x n`
    /// buffer it never reads). Default false (the integrator's dense LU).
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
    /// Named groups of positions, for the step trace's per-group errors
    /// ([`super::STEP_TRACE_GROUPS_ENV`]): each `(name, range)` covers positions
    /// `range` of a second-order system and, through
    /// [`OdeSystem::second_order_half`], the velocities that follow them (a
    /// first-order system's ranges are its states). Default: none.
    fn state_groups(&self) -> Vec<(String, std::ops::Range<usize>)> {
        Vec::new()
    }
    /// True when the caller asks the run to end now (a user's Ctrl-C): checked after
    /// every accepted step, so a run stops within one step of the request even where
    /// the samples are far apart in wall time (a stiff stretch); the integration then
    /// ends as a sample callback's [`Control::Stop`](super::Control::Stop) does. Default: never.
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
