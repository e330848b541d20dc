//! Damped Newton iteration with a backtracking line search on the merit function
//! phi(z) = 1/2 |W R(z)|^2 (W the row scales of the system), solving the equilibrium
//! equations of [`crate::system`].
//!
//! A free function over reusable buffers ([`NewtonWorkspace`]) so it can be tested
//! alone and called in hot loops without allocating.

use crate::linalg::SmallLu;
use crate::system::{EquilibriumSystem, TipState};

/// Settings of the Newton solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonSettings {
    /// Convergence when max_i |W_i R_i| is below this (rad-equivalent for moment
    /// rows, fraction of a link for constraint rows). Default 1e-10.
    pub tolerance: f64,
    /// Iteration cap. Default 50.
    pub max_iterations: usize,
    /// Largest change of any link angle in one step, rad. Default 0.5.
    pub max_step_rad: f64,
    /// Give up after this many iterations unless the residual has fallen a
    /// hundredfold (for branch searches from rough start shapes). Default None.
    pub give_up_after: Option<usize>,
    /// Step halvings tried by the line search before the iteration stops. Default 30.
    pub max_backtracks: usize,
}

impl Default for NewtonSettings {
    fn default() -> Self {
        NewtonSettings {
            tolerance: 1e-10,
            max_iterations: 50,
            max_step_rad: 0.5,
            give_up_after: None,
            max_backtracks: 30,
        }
    }
}

/// Outcome of a Newton solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonReport {
    /// Iterations taken.
    pub iterations: usize,
    /// Final scaled residual (max norm).
    pub residual: f64,
    /// Whether the tolerance was met.
    pub converged: bool,
    /// Sign of det(J) at the solution (+1 or -1; 0 if singular).
    pub det_sign: f64,
    /// Forces and tip geometry at the final point.
    pub tip: TipState,
}

/// Reusable buffers for [`newton_solve`].
#[derive(Debug, Clone, Default)]
pub struct NewtonWorkspace {
    r: Vec<f64>,
    jac: Vec<f64>,
    dz: Vec<f64>,
    trial: Vec<f64>,
    r_trial: Vec<f64>,
    trig: Vec<f64>,
    solve: Vec<f64>,
    lu: SmallLu,
}

impl NewtonWorkspace {
    /// The Jacobian at the last accepted point (row-major), valid after a solve.
    pub fn jacobian(&self) -> &[f64] {
        &self.jac
    }
}

fn merit(sys: &EquilibriumSystem, r: &[f64]) -> (f64, f64) {
    let mut sum = 0.0;
    let mut max = 0.0f64;
    for (i, v) in r.iter().enumerate() {
        let w = v * sys.row_scale(i);
        sum += w * w;
        max = max.max(w.abs());
    }
    (0.5 * sum, max)
}

/// Solve R(z) = 0 from the starting point in `z` (overwritten with the result).
pub fn newton_solve(
    sys: &EquilibriumSystem,
    z: &mut [f64],
    ws: &mut NewtonWorkspace,
    settings: &NewtonSettings,
) -> NewtonReport {
    let dim = sys.dim();
    let n = sys.n_links();
    ws.r.resize(dim, 0.0);
    ws.jac.resize(dim * dim, 0.0);
    ws.dz.resize(dim, 0.0);
    ws.trial.resize(dim, 0.0);
    ws.r_trial.resize(dim, 0.0);
    let mut tip = sys.evaluate(z, &mut ws.r, Some(&mut ws.jac), &mut ws.trig);
    let (mut phi, mut res) = merit(sys, &ws.r);
    let initial_res = res;
    let mut iterations = 0;
    let mut det_sign;
    loop {
        let factored = ws.lu.factor(&ws.jac, dim).is_ok();
        det_sign = if factored { ws.lu.det_sign() } else { 0.0 };
        if res <= settings.tolerance || iterations >= settings.max_iterations || !factored {
            break;
        }
        // A start that has not cut its residual a hundredfold by then is wandering.
        if settings.give_up_after == Some(iterations) && res > 1e-2 * initial_res {
            break;
        }
        iterations += 1;
        for i in 0..dim {
            ws.dz[i] = -ws.r[i];
        }
        ws.lu.solve_in_place(&mut ws.dz, &mut ws.solve);
        let big = ws.dz[..n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if !big.is_finite() {
            break;
        }
        let mut alpha = if big > settings.max_step_rad {
            settings.max_step_rad / big
        } else {
            1.0
        };
        let mut accepted = false;
        for _ in 0..settings.max_backtracks {
            for i in 0..dim {
                ws.trial[i] = z[i] + alpha * ws.dz[i];
            }
            sys.evaluate(&ws.trial, &mut ws.r_trial, None, &mut ws.trig);
            let (phi_t, _) = merit(sys, &ws.r_trial);
            if phi_t.is_finite() && phi_t <= (1.0 - 1e-4 * alpha) * phi {
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            break;
        }
        z[..dim].copy_from_slice(&ws.trial[..dim]);
        tip = sys.evaluate(z, &mut ws.r, Some(&mut ws.jac), &mut ws.trig);
        let m = merit(sys, &ws.r);
        phi = m.0;
        res = m.1;
    }
    NewtonReport {
        iterations,
        residual: res,
        converged: res <= settings.tolerance,
        det_sign,
        tip,
    }
}
