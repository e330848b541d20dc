//! The rigid-ground equilibrium as a sequence of quadratic programs (clarabel): the
//! tip may not penetrate the wall (y_E >= y_G, an inequality), the wall pushes with
//! N >= 0, and sliding friction F_x = sigma N follows N.
//!
//! Friction that follows N is not conservative, so it is handled by an outer
//! iteration on the friction load: with the friction frozen at F_x = sigma P, the
//! problem min U(theta) - sigma P x_E(theta) s.t. d(theta) <= 0 is a conservative
//! contact problem, solved by SQP; its contact multiplier is N(P). A secant
//! iteration on N(P) = P closes the loop. Each QP is
//!   min 1/2 p^T W p + (dU/dtheta + sigma P l cos theta)^T p
//!   s.t. d(theta_k) + (dd/dtheta) p <= 0   (then |p_i| limited to p_max),
//! with W the Hessian of the Lagrangian at the current multiplier plus an
//! augmented-Lagrangian term on the contact row (shifted only if still indefinite);
//! the multiplier of the contact row is N. At the fixed point the KKT conditions
//! are exactly the equilibrium equations of [`crate::system`] with
//! `NormalMode::Rigid`, and the complementarity N >= 0, d <= 0, N d = 0. This is an
//! independent route to the same equilibria, used to cross-check the rigid-ground
//! Newton and the penalty model as K_G grows.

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

/// Solve the rigid-ground equilibrium in `case` at `body_height_m` from `start`:
/// outer secant iteration on the friction load, inner SQP.
pub fn rigid_equilibrium_sqp(
    setup: &BristleSetup,
    body_height_m: f64,
    case: LoadCase,
    start: &[f64],
    max_iterations: usize,
) -> Result<RigidSolution, StaticsError> {
    let sigma = case.friction_ratio(setup.contact.mu_k);
    let mut sol = frozen_friction_sqp(setup, body_height_m, sigma, 0.0, start, max_iterations)?;
    if sigma == 0.0 {
        return Ok(sol);
    }
    let (mut p0, mut g0) = (0.0, sol.normal_force_n);
    let mut p1 = sol.normal_force_n;
    let mut total = sol.iterations;
    let mut qp = sol.qp_iterations;
    for _ in 0..60 {
        sol = frozen_friction_sqp(
            setup,
            body_height_m,
            sigma,
            p1,
            &sol.angles_rad,
            max_iterations,
        )?;
        total += sol.iterations;
        qp += sol.qp_iterations;
        let g1 = sol.normal_force_n - p1;
        if g1.abs() <= 1e-11 * (1.0 + p1.abs()) {
            sol.iterations = total;
            sol.qp_iterations = qp;
            return Ok(sol);
        }
        let slope = (g1 - g0) / (p1 - p0);
        let next = if slope.is_finite() && slope != 0.0 {
            p1 - g1 / slope
        } else {
            sol.normal_force_n
        };
        (p0, g0, p1) = (p1, g1, next.max(0.0));
    }
    Err(StaticsError::NotConverged {
        what: "rigid-ground friction iteration",
        iterations: 60,
        residual: (sol.normal_force_n - p1).abs(),
    })
}

/// The conservative rigid-ground problem with the friction frozen at F_x = sigma P.
fn frozen_friction_sqp(
    setup: &BristleSetup,
    body_height_m: f64,
    sigma: f64,
    friction_load_n: f64,
    start: &[f64],
    max_iterations: usize,
) -> Result<RigidSolution, StaticsError> {
    let chain = &setup.linkage;
    let n = chain.n_links;
    let l = chain.link_length_m;
    let fx = sigma * friction_load_n;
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
        let (_, dy) = chain.tip_offset_m(&theta);
        let d = setup.ground_height_m - (body_height_m + dy);
        let mut a_row = vec![0.0; n];
        for i in 0..n {
            let (si, ci) = theta[i].sin_cos();
            grad[i] += l * fx * ci;
            w[i * n + i] += l * (-fx * si - lambda * ci);
            a_row[i] = -l * si;
        }
        // Augmented-Lagrangian term rho/2 (a^T p + d)^2 while the tip is at the wall:
        // zero with zero gradient on the linearised contact, so it leaves the QP's
        // KKT point unchanged when the contact is active, but it makes W positive
        // definite whenever the Hessian reduced to the contact's tangent space is,
        // so no shift (which would slow convergence) is needed. Away from the wall it
        // is left out: it would pull the tip toward the wall.
        let rho = if d > -1e-6 * setup.geometry.length_m {
            1e3 * kscale / (l * l)
        } else {
            0.0
        };
        if rho > 0.0 {
            for i in 0..n {
                grad[i] += rho * d * a_row[i];
                for j in 0..n {
                    w[i * n + j] += rho * a_row[i] * a_row[j];
                }
            }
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
        // One row: the linearised contact. Always feasible; the step is
        // limited afterwards to p_max per angle.
        let m = 1;
        let a_mat = CscMatrix::new(1, n, (0..=n).collect(), vec![0; n], a_row.clone());
        let b = vec![-d];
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
        let scale = if step > p_max { p_max / step } else { 1.0 };
        // The force along the contact row is the multiplier plus the augmented
        // term's share, rho (b^T p + d): the interior-point solution leaves a tiny
        // slack that rho would otherwise turn into a visible force error.
        let row: f64 = a_row.iter().zip(&sol.x).map(|(a, p)| a * p).sum::<f64>() + d;
        let new_lambda = sol.z[0] + rho * row;
        for i in 0..n {
            theta[i] += scale * sol.x[i];
        }
        let dl = (new_lambda - lambda).abs();
        lambda = new_lambda;
        last_step = step;
        if step < 1e-10 && dl < 1e-9 * (1.0 + lambda) {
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
