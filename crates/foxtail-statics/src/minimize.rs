//! Energy minimisation for the conservative formulations of the statics.
//!
//! Two conservative problems are minimised here:
//! - the dead-load problem of MODEL.md: with the tip force frozen in direction and
//!   magnitude, P (sigma, 1), equilibria are the stationary points of
//!   Pi(theta) = U(theta) - P (sigma x_E(theta) + y_E(theta));
//! - the sticking tip on the compliant ground, regularised by a stiff tangential
//!   spring: E(theta) = U + K_G/2 max(d,0)^2 + K_s/2 (x_E - X)^2 (rigid ground:
//!   K_s/2 d^2 in place of the contact term), plus, with joint wall contact, the
//!   joints' contact springs sum_j K_G/2 max(d_j,0)^2 on either ground (the joints
//!   of a stuck bristle are frictionless, [`crate::system`]). Its minima are the
//!   shapes a stuck bristle snaps to when its branch ends.
//!
//! The minimiser is a modified Newton method: the Hessian is shifted by tau I until
//! its Cholesky factorisation exists (so every step descends), with an Armijo
//! backtracking line search; at a saddle with vanishing gradient it steps along the
//! direction of most negative curvature.

use foxtail_model::trig::sin_cos;
use foxtail_model::BristleSetup;

use crate::linalg::{cholesky_solve, symmetric_eigen};

/// Which conservative energy to minimise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EnergyKind {
    /// Pi = U - P (sigma x_E + y_E): dead tip load of magnitude `normal_force_n`
    /// (vertical part) and tangential part `ratio` times it.
    DeadLoad {
        /// Vertical tip load N, N.
        normal_force_n: f64,
        /// F_x / N.
        ratio: f64,
    },
    /// Stuck tip regularised by a tangential spring of stiffness `stick_n_per_m`.
    Stick {
        /// Root height y_B, m.
        body_height_m: f64,
        /// Target tip x relative to root, m.
        tip_dx_m: f64,
        /// Tangential (and, on a rigid ground, normal) regularising stiffness, N/m.
        stick_n_per_m: f64,
        /// Rigid ground (bilateral normal spring of the same stiffness) or the
        /// compliant contact law.
        rigid: bool,
        /// Whether the joints between links touch the ground (the compliant law).
        joint_wall_contact: bool,
    },
}

/// An energy functional on the link angles.
#[derive(Debug, Clone)]
pub struct Energy<'a> {
    /// The bristle.
    pub setup: &'a BristleSetup,
    /// Which energy.
    pub kind: EnergyKind,
}

impl Energy<'_> {
    /// Value, gradient and (row-major) Hessian at theta.
    pub fn eval(&self, theta: &[f64], grad: &mut [f64], hess: &mut [f64]) -> f64 {
        let s = self.setup;
        let c = &s.linkage;
        let n = theta.len();
        let l = c.link_length_m;
        grad.fill(0.0);
        hess.fill(0.0);
        c.add_potential_gradient(theta, 0.0, s.gravity_m_s2, grad);
        c.add_potential_hessian(theta, s.gravity_m_s2, hess);
        let mut e = c.elastic_energy_j(theta, 0.0) + c.gravity_energy_j(theta, s.gravity_m_s2);
        let (dx, dy) = c.tip_offset_m(theta);
        match self.kind {
            EnergyKind::DeadLoad {
                normal_force_n: p,
                ratio,
            } => {
                e -= p * (ratio * dx + dy);
                for (i, t) in theta.iter().enumerate() {
                    let (si, ci) = sin_cos(*t);
                    grad[i] += p * l * (ratio * ci - si);
                    hess[i * n + i] += p * l * (-ratio * si - ci);
                }
            }
            EnergyKind::Stick {
                body_height_m,
                tip_dx_m,
                stick_n_per_m: ks,
                rigid,
                joint_wall_contact,
            } => {
                let d = s.ground_height_m - (body_height_m + dy);
                let (kd, active) = if rigid {
                    (ks, true)
                } else {
                    (s.contact.static_stiffness_n_per_m(d), d > 0.0)
                };
                let ex = dx - tip_dx_m;
                e += 0.5 * ks * ex * ex;
                if active {
                    e += 0.5 * kd * d * d;
                }
                let trig: Vec<(f64, f64)> = theta.iter().map(|t| sin_cos(*t)).collect();
                for i in 0..n {
                    let (si, ci) = trig[i];
                    // x_E: d(dx)/dtheta_i = -l cos, d = y_G - y_B - dy: dd/dtheta_i = -l sin
                    grad[i] += ks * ex * (-l * ci);
                    hess[i * n + i] += ks * ex * (l * si);
                    if active {
                        grad[i] += kd * d * (-l * si);
                        hess[i * n + i] += kd * d * (-l * ci);
                    }
                    for j in 0..n {
                        let (sj, cj) = trig[j];
                        hess[i * n + j] += ks * l * l * ci * cj;
                        if active {
                            hess[i * n + j] += kd * l * l * si * sj;
                        }
                    }
                }
                if joint_wall_contact {
                    e += add_joint_contact(s, &trig, body_height_m, grad, hess);
                }
            }
        }
        e
    }
}

/// The joints' contact springs sum_j K_G/2 max(d_j,0)^2 for a root at `y_b`, the
/// joints' penetrations d_j = y_G - y_B + l sum_{k<=j} cos theta_k (j = 1..n-1):
/// their gradient and Hessian are added to `grad` and `hess`, their energy (J) is
/// returned. `trig` holds (sin, cos) of every angle.
fn add_joint_contact(
    s: &BristleSetup,
    trig: &[(f64, f64)],
    y_b: f64,
    grad: &mut [f64],
    hess: &mut [f64],
) -> f64 {
    let n = trig.len();
    let l = s.linkage.link_length_m;
    let mut e = 0.0;
    let mut cum_c = 0.0;
    for j in 0..n.saturating_sub(1) {
        cum_c += trig[j].1;
        let d = s.ground_height_m - (y_b + -l * cum_c);
        let k = s.contact.static_stiffness_n_per_m(d);
        if k <= 0.0 {
            continue;
        }
        e += s.contact.elastic_energy_j(d);
        // dd_j/dtheta_i = -l sin theta_i for i <= j
        for i in 0..=j {
            let (si, ci) = trig[i];
            grad[i] += k * d * (-l * si);
            hess[i * n + i] += k * d * (-l * ci);
            for m in 0..=j {
                hess[i * n + m] += k * l * l * si * trig[m].0;
            }
        }
    }
    e
}

/// Result of a minimisation.
#[derive(Debug, Clone, PartialEq)]
pub struct MinimizeReport {
    /// Iterations taken.
    pub iterations: usize,
    /// Final energy, J.
    pub energy_j: f64,
    /// Final max |gradient| / k_else.
    pub gradient: f64,
    /// Whether the gradient tolerance was met.
    pub converged: bool,
    /// Smallest Hessian eigenvalue at the end divided by k_else (> 0: a minimum).
    pub min_curvature: f64,
}

/// Minimise `energy` from `theta` (overwritten). `tolerance` is on max |grad| / k_else.
pub fn minimize(
    energy: &Energy,
    theta: &mut [f64],
    tolerance: f64,
    max_iterations: usize,
) -> MinimizeReport {
    let n = theta.len();
    let kscale = energy.setup.linkage.k_else_n_m_per_rad;
    let mut g = vec![0.0; n];
    let mut h = vec![0.0; n * n];
    let mut gt = vec![0.0; n];
    let mut ht = vec![0.0; n * n];
    let mut trial = vec![0.0; n];
    let mut e = energy.eval(theta, &mut g, &mut h);
    let mut iterations = 0;
    let gnorm = |g: &[f64]| g.iter().fold(0.0f64, |m, v| m.max(v.abs())) / kscale;
    while iterations < max_iterations {
        let gn = gnorm(&g);
        // Direction: shifted Newton; at a stationary point that is not a minimum,
        // the most negative curvature direction.
        let mut p = vec![0.0; n];
        let mut tau = 0.0;
        let hscale = (0..n)
            .fold(0.0f64, |m, i| m.max(h[i * n + i].abs()))
            .max(kscale);
        let mut ok = false;
        for _ in 0..60 {
            let mut a = h.clone();
            for i in 0..n {
                a[i * n + i] += tau;
            }
            for i in 0..n {
                p[i] = -g[i];
            }
            if cholesky_solve(&a, n, &mut p) {
                ok = true;
                break;
            }
            tau = if tau == 0.0 {
                1e-8 * hscale
            } else {
                tau * 10.0
            };
        }
        if gn <= tolerance {
            if tau == 0.0 && ok {
                break; // a minimum
            }
            // saddle: follow negative curvature
            if let Some((vals, vecs)) = symmetric_eigen(&h, n) {
                if vals[0] < 0.0 {
                    let v = &vecs[0];
                    let sign = if v.iter().zip(&g).map(|(a, b)| a * b).sum::<f64>() > 0.0 {
                        -1.0
                    } else {
                        1.0
                    };
                    for i in 0..n {
                        p[i] = sign * 0.05 * v[i];
                    }
                    ok = true;
                } else {
                    break;
                }
            } else {
                break;
            }
        }
        if !ok {
            break;
        }
        iterations += 1;
        let big = p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut alpha = if big > 0.5 { 0.5 / big } else { 1.0 };
        let slope: f64 = p.iter().zip(&g).map(|(a, b)| a * b).sum();
        let mut accepted = false;
        for _ in 0..40 {
            for i in 0..n {
                trial[i] = theta[i] + alpha * p[i];
            }
            let et = energy.eval(&trial, &mut gt, &mut ht);
            // Armijo, or (at round-off level, where energies no longer separate) a
            // falling gradient.
            let armijo = et <= e + 1e-4 * alpha * slope.min(0.0);
            let roundoff =
                (et - e).abs() <= 1e-13 * e.abs().max(f64::MIN_POSITIVE) && gnorm(&gt) < gn;
            if et.is_finite() && (armijo || roundoff) {
                accepted = et < e || gnorm(&gt) < gn;
                if accepted {
                    theta.copy_from_slice(&trial);
                    e = et;
                    std::mem::swap(&mut g, &mut gt);
                    std::mem::swap(&mut h, &mut ht);
                }
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    let gradient = gnorm(&g);
    let min_curvature = symmetric_eigen(&h, n)
        .map(|(v, _)| v[0] / kscale)
        .unwrap_or(f64::NAN);
    MinimizeReport {
        iterations,
        energy_j: e,
        gradient,
        converged: gradient <= tolerance,
        min_curvature,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn energy_derivatives_match_finite_differences() {
        let setup = BristleSetup::table1();
        let n = setup.linkage.n_links;
        let theta: Vec<f64> = (0..n).map(|i| 0.4 - 0.09 * i as f64).collect();
        for kind in [
            EnergyKind::DeadLoad {
                normal_force_n: 0.02,
                ratio: 0.4,
            },
            EnergyKind::Stick {
                body_height_m: 14.2e-3,
                tip_dx_m: -2e-3,
                stick_n_per_m: 1e5,
                rigid: false,
                joint_wall_contact: false,
            },
            // pressed low: most joints in the ground
            EnergyKind::Stick {
                body_height_m: 2.0e-3,
                tip_dx_m: -12e-3,
                stick_n_per_m: 1e5,
                rigid: false,
                joint_wall_contact: true,
            },
            EnergyKind::Stick {
                body_height_m: 14.2e-3,
                tip_dx_m: -2e-3,
                stick_n_per_m: 1e5,
                rigid: true,
                joint_wall_contact: true,
            },
        ] {
            let en = Energy {
                setup: &setup,
                kind,
            };
            let mut g = vec![0.0; n];
            let mut h = vec![0.0; n * n];
            en.eval(&theta, &mut g, &mut h);
            let mut gp = vec![0.0; n];
            let mut gm = vec![0.0; n];
            let mut scratch = vec![0.0; n * n];
            for j in 0..n {
                let eps = 1e-7;
                let mut tp = theta.clone();
                let mut tm = theta.clone();
                tp[j] += eps;
                tm[j] -= eps;
                let ep = en.eval(&tp, &mut gp, &mut scratch);
                let em = en.eval(&tm, &mut gm, &mut scratch);
                let fd = (ep - em) / (2.0 * eps);
                assert!(
                    (fd - g[j]).abs() < 1e-6 * g[j].abs().max(1e-5),
                    "{kind:?} grad {j}"
                );
                for i in 0..n {
                    let fd = (gp[i] - gm[i]) / (2.0 * eps);
                    assert!(
                        (fd - h[i * n + j]).abs() < 1e-5 * h[i * n + j].abs().max(1e-3),
                        "{kind:?} hess {i},{j}"
                    );
                }
            }
        }
    }
}
