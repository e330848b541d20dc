//! The rigid-ground equilibrium as a sequence of quadratic programs (clarabel): the
//! tip may not penetrate the wall (y_E >= y_G, an inequality), the wall pushes with
//! N >= 0, and sliding friction F_x = sigma N follows N.
//!
//! Each iteration solves, for the step p from theta_k,
//!   min 1/2 p^T W p + (dU/dtheta + sigma N_k l cos theta)^T p
//!   s.t. d(theta_k) + (dd/dtheta) p <= 0,  |p_i| <= p_max,
//! with W the Hessian of the Lagrangian at the current multiplier (shifted to be
//! positive definite), friction taken as a dead load from the previous multiplier
//! N_k; the multiplier of the contact row is the new N. At a fixed point p = 0 and
//! the KKT conditions are exactly the equilibrium equations of [`crate::system`]
//! with `NormalMode::Rigid` and the complementarity N >= 0, d <= 0, N d = 0. This is
//! an independent route to the same equilibria, used to cross-check the penalty
//! model as K_G grows.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use foxtail_model::BristleSetup;

use crate::equilibrium::LoadCase;
use crate::linalg::symmetric_eigenvalues;
use crate::StaticsError;

/// A rigid-ground equilibrium from the SQP.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidSolution {
    /// Link angles, rad.
    pub angles_rad: Vec<f64>,
    /// Normal force (the contact multiplier), N.
    pub normal_force_n: f64,
    /// SQP iterations.
    pub iterations: usize,
    /// Interior-point iterations summed over all QPs.
    pub qp_iterations: u32,
    /// Final max |p|, rad.
    pub last_step_rad: f64,
}

fn upper_csc(w: &[f64], n: usize) -> CscMatrix<f64> {
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..n {
        for i in 0..=j {
            let v = 0.5 * (w[i * n + j] + w[j * n + i]);
            if v != 0.0 || i == j {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

/// Solve the rigid-ground equilibrium in `case` at `body_height_m` from `start`.
pub fn rigid_equilibrium_sqp(
    setup: &BristleSetup,
    body_height_m: f64,
    case: LoadCase,
    start: &[f64],
    max_iterations: usize,
) -> Result<RigidSolution, StaticsError> {
    let chain = &setup.linkage;
    let n = chain.n_links;
    let l = chain.link_length_m;
    let sigma = case.friction_ratio(setup.contact.mu_k);
    let kscale = chain.k_else_n_m_per_rad;
    let p_max = 0.3;
    let mut theta = start[..n].to_vec();
    let mut lambda = 0.0;
    let mut qp_iterations = 0;
    let mut last_step = f64::INFINITY;
    for it in 1..=max_iterations {
        let mut grad = vec![0.0; n];
        chain.add_potential_gradient(&theta, 0.0, setup.gravity_m_s2, &mut grad);
        let mut w = vec![0.0; n * n];
        chain.add_potential_hessian(&theta, setup.gravity_m_s2, &mut w);
        let (dx, dy) = chain.tip_offset_m(&theta);
        let _ = dx;
        let d = setup.ground_height_m - (body_height_m + dy);
        let mut a_row = vec![0.0; n];
        for i in 0..n {
            let (si, ci) = theta[i].sin_cos();
            grad[i] += sigma * lambda * l * ci;
            w[i * n + i] += l * (-sigma * lambda * si - lambda * ci);
            a_row[i] = -l * si;
        }
        let min_eig = symmetric_eigenvalues(&w, n).map(|v| v[0]).unwrap_or(0.0);
        let shift = if min_eig < 0.01 * kscale {
            0.01 * kscale - min_eig
        } else {
            0.0
        };
        for i in 0..n {
            w[i * n + i] += shift;
        }
        let p_mat = upper_csc(&w, n);
        // A = [a_row; I; -I] (rows), in CSC by columns.
        let m = 1 + 2 * n;
        let mut colptr = vec![0usize];
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        for (j, a) in a_row.iter().enumerate() {
            rowval.extend([0, 1 + j, 1 + n + j]);
            nzval.extend([*a, 1.0, -1.0]);
            colptr.push(rowval.len());
        }
        let a_mat = CscMatrix::new(m, n, colptr, rowval, nzval);
        let mut b = vec![p_max; m];
        b[0] = -d;
        let cones = [SupportedConeT::NonnegativeConeT(m)];
        let settings = DefaultSettings {
            verbose: false,
            tol_gap_abs: 1e-14,
            tol_gap_rel: 1e-12,
            tol_feas: 1e-12,
            ..DefaultSettings::default()
        };
        let mut solver =
            DefaultSolver::new(&p_mat, &grad, &a_mat, &b, &cones, settings).map_err(|e| {
                StaticsError::QpFailed {
                    message: format!("{e:?}"),
                }
            })?;
        solver.solve();
        let sol = &solver.solution;
        qp_iterations += sol.iterations;
        if !matches!(
            sol.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) {
            return Err(StaticsError::QpFailed {
                message: format!("status {:?} at SQP iteration {it}", sol.status),
            });
        }
        let step = sol.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let new_lambda = sol.z[0];
        for i in 0..n {
            theta[i] += sol.x[i];
        }
        let dl = (new_lambda - lambda).abs();
        lambda = new_lambda;
        last_step = step;
        if step < 1e-11 && dl < 1e-10 * (1.0 + lambda) {
            return Ok(RigidSolution {
                angles_rad: theta,
                normal_force_n: lambda,
                iterations: it,
                qp_iterations,
                last_step_rad: step,
            });
        }
    }
    Err(StaticsError::NotConverged {
        what: "rigid-ground SQP",
        iterations: max_iterations,
        residual: last_step,
    })
}
