//! The static equilibrium equations of one lower bristle with its body held fixed
//! (paper section 3.1, eq. 7 and 8 for one link; MODEL.md "Static equilibrium").
//!
//! Unknowns z = (theta_1..theta_n, F_x?, N?) (F_x when the tip is pinned, N on a rigid ground). The moment balance of every link is
//!   R_i = dU/dtheta_i + l (F_x cos theta_i - N sin theta_i) = 0,
//! i.e. dU/dtheta = J_E^T (F_x, N) with the tip Jacobian J_E. How N and F_x are
//! determined is chosen per problem:
//!
//! - [`NormalMode::Penalty`]: compliant ground, N = K_G max(d, 0) with
//!   d = y_G - y_E (eq. 1 without the rate term);
//! - [`NormalMode::Rigid`]: rigid ground, N is an unknown with the constraint d = 0;
//! - [`NormalMode::Dead`]: N is a given dead load, the body height is an output.
//! - [`TangentialMode::Ratio`]: sliding, F_x = sigma N (sigma = 0 neutral,
//!   -mu_k forward, +mu_k backward: the eq. 2 friction at full slip);
//! - [`TangentialMode::Pinned`]: sticking, the tip's x relative to the root is held
//!   at a target and F_x is the unknown reaction.
//!
//! The Jacobian is exact (checked against finite differences in the tests). With
//! friction following N it is unsymmetric: it is the tangent stiffness used for the
//! stability of sliding equilibria.

use foxtail_model::BristleSetup;

/// How the normal force at the tip is determined.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalMode {
    /// Compliant ground N = K_G max(d, 0); root held at this height, m.
    Penalty {
        /// Height of the bristle root (body) y_B, m.
        body_height_m: f64,
    },
    /// Rigid ground: tip on the wall (d = 0), N unknown; root at this height, m.
    Rigid {
        /// Height of the bristle root (body) y_B, m.
        body_height_m: f64,
    },
    /// Dead load: N fixed, height follows.
    Dead {
        /// The normal force, N.
        normal_force_n: f64,
    },
}

/// How the tangential tip force is determined.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TangentialMode {
    /// F_x = ratio * N.
    Ratio(f64),
    /// Tip x relative to the root held at `tip_dx_m`; F_x unknown.
    Pinned {
        /// Target tip x minus root x, m.
        tip_dx_m: f64,
    },
}

/// Forces and geometry at a point z, computed alongside the residual.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TipState {
    /// Normal force on the tip, N (>= 0 on the penalty ground).
    pub normal_force_n: f64,
    /// Tangential force on the tip, N (+x forward).
    pub friction_force_n: f64,
    /// Tip x relative to the root, m.
    pub tip_dx_m: f64,
    /// Tip y relative to the root, m (negative: below).
    pub tip_dy_m: f64,
    /// Penetration d = y_G - y_E, m (for Dead mode: N / K_G).
    pub penetration_m: f64,
}

/// One equilibrium problem: a bristle, a normal mode and a tangential mode.
#[derive(Debug, Clone)]
pub struct EquilibriumSystem<'a> {
    /// The bristle and its ground.
    pub setup: &'a BristleSetup,
    /// How N is set.
    pub normal: NormalMode,
    /// How F_x is set.
    pub tangential: TangentialMode,
}

impl<'a> EquilibriumSystem<'a> {
    /// Build a system.
    pub fn new(setup: &'a BristleSetup, normal: NormalMode, tangential: TangentialMode) -> Self {
        EquilibriumSystem {
            setup,
            normal,
            tangential,
        }
    }

    /// Number of links.
    pub fn n_links(&self) -> usize {
        self.setup.linkage.n_links
    }

    fn fx_index(&self) -> Option<usize> {
        match self.tangential {
            TangentialMode::Pinned { .. } => Some(self.n_links()),
            TangentialMode::Ratio(_) => None,
        }
    }

    fn n_index(&self) -> Option<usize> {
        match self.normal {
            NormalMode::Rigid { .. } => {
                Some(self.n_links() + usize::from(self.fx_index().is_some()))
            }
            _ => None,
        }
    }

    /// Number of unknowns.
    pub fn dim(&self) -> usize {
        self.n_links()
            + usize::from(self.fx_index().is_some())
            + usize::from(self.n_index().is_some())
    }

    /// Per-equation scale: moment rows by k_else (rad-equivalent), constraint rows by
    /// the link length (fraction of a link).
    pub fn row_scale(&self, i: usize) -> f64 {
        if i < self.n_links() {
            1.0 / self.setup.linkage.k_else_n_m_per_rad
        } else {
            1.0 / self.setup.linkage.link_length_m
        }
    }

    /// Evaluate the residual `r` (length dim) and, if given, the row-major Jacobian
    /// `jac` (dim x dim). `work` must hold 2n values (cos and sin).
    pub fn evaluate(
        &self,
        z: &[f64],
        r: &mut [f64],
        jac: Option<&mut [f64]>,
        work: &mut Vec<f64>,
    ) -> TipState {
        let s = self.setup;
        let chain = &s.linkage;
        let n = chain.n_links;
        let l = chain.link_length_m;
        let theta = &z[..n];
        work.clear();
        work.resize(2 * n, 0.0);
        for (i, t) in theta.iter().enumerate() {
            let (s, c) = t.sin_cos();
            work[i] = c;
            work[n + i] = s;
        }
        let (cs, sn) = work.split_at(n);
        let sum_c: f64 = cs.iter().sum();
        let sum_s: f64 = sn.iter().sum();
        let tip_dx = -l * sum_s;
        let tip_dy = -l * sum_c;

        // Normal force and its sensitivity dN/dtheta_j = dn_coef * sin theta_j.
        let (normal, dn_coef, penetration) = match self.normal {
            NormalMode::Penalty { body_height_m } => {
                let d = s.ground_height_m - (body_height_m + tip_dy);
                let k = s.contact.stiffness_n_per_m;
                if d > 0.0 {
                    (k * d, -k * l, d)
                } else {
                    (0.0, 0.0, d)
                }
            }
            NormalMode::Rigid { body_height_m } => {
                let d = s.ground_height_m - (body_height_m + tip_dy);
                (z[self.n_index().unwrap()], 0.0, d)
            }
            NormalMode::Dead { normal_force_n } => (
                normal_force_n,
                0.0,
                s.contact.penetration_for_force_m(normal_force_n),
            ),
        };
        let (fx, ratio) = match self.tangential {
            TangentialMode::Ratio(sigma) => (sigma * normal, sigma),
            TangentialMode::Pinned { .. } => (z[self.fx_index().unwrap()], 0.0),
        };

        let dim = self.dim();
        r[..n].fill(0.0);
        chain.add_potential_gradient_trig(
            theta,
            sn.iter().copied(),
            0.0,
            s.gravity_m_s2,
            &mut r[..n],
        );
        for i in 0..n {
            r[i] += l * (fx * cs[i] - normal * sn[i]);
        }
        if let Some(k) = self.fx_index() {
            if let TangentialMode::Pinned { tip_dx_m } = self.tangential {
                r[k] = tip_dx - tip_dx_m;
            }
        }
        if let Some(k) = self.n_index() {
            r[k] = penetration;
        }

        if let Some(jac) = jac {
            jac[..dim * dim].fill(0.0);
            // Potential Hessian into the top-left n x n block (stride dim).
            chain.add_potential_hessian_strided_trig(
                n,
                cs.iter().copied(),
                s.gravity_m_s2,
                jac,
                dim,
            );
            for i in 0..n {
                // d/dtheta_i of l (F_x cos - N sin) at frozen forces
                jac[i * dim + i] += l * (-fx * sn[i] - normal * cs[i]);
                // forces following the shape through N(theta)
                if dn_coef != 0.0 {
                    let a = l * (ratio * cs[i] - sn[i]);
                    for j in 0..n {
                        jac[i * dim + j] += a * dn_coef * sn[j];
                    }
                }
            }
            if let Some(k) = self.fx_index() {
                for i in 0..n {
                    jac[i * dim + k] = l * cs[i];
                    jac[k * dim + i] = -l * cs[i];
                }
            }
            if let Some(k) = self.n_index() {
                for i in 0..n {
                    jac[i * dim + k] = l * (ratio * cs[i] - sn[i]);
                    jac[k * dim + i] = -l * sn[i];
                }
            }
        }
        TipState {
            normal_force_n: normal,
            friction_force_n: fx,
            tip_dx_m: tip_dx,
            tip_dy_m: tip_dy,
            penetration_m: penetration,
        }
    }

    /// Body height implied by a state: the given one, or for a dead load
    /// y_B = y_G - y_E_offset - N/K_G.
    pub fn body_height_m(&self, tip: &TipState) -> f64 {
        match self.normal {
            NormalMode::Penalty { body_height_m } | NormalMode::Rigid { body_height_m } => {
                body_height_m
            }
            NormalMode::Dead { normal_force_n } => {
                self.setup.ground_height_m
                    - tip.tip_dy_m
                    - self.setup.contact.penetration_for_force_m(normal_force_n)
            }
        }
    }

    /// Total potential energy, J: springs + gravity + the contact spring
    /// K_G/2 max(d,0)^2 (penalty ground only; zero on a rigid ground).
    pub fn energy_j(&self, theta: &[f64], tip: &TipState) -> f64 {
        let s = self.setup;
        let root_y = self.body_height_m(tip);
        let mut e = s.linkage.elastic_energy_j(theta, 0.0)
            + s.linkage.gravity_energy_j(theta, s.gravity_m_s2)
            + s.linkage.link_mass_kg * s.gravity_m_s2 * root_y * theta.len() as f64;
        if let NormalMode::Penalty { .. } = self.normal {
            e += 0.5 * s.contact.stiffness_n_per_m * tip.penetration_m.max(0.0).powi(2);
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fd_check(sys: &EquilibriumSystem, z: &[f64]) {
        let dim = sys.dim();
        let mut r = vec![0.0; dim];
        let mut jac = vec![0.0; dim * dim];
        let mut w = Vec::new();
        sys.evaluate(z, &mut r, Some(&mut jac), &mut w);
        for j in 0..dim {
            let h = if j < sys.n_links() { 1e-7 } else { 1e-9 };
            let mut zp = z.to_vec();
            let mut zm = z.to_vec();
            zp[j] += h;
            zm[j] -= h;
            let mut rp = vec![0.0; dim];
            let mut rm = vec![0.0; dim];
            sys.evaluate(&zp, &mut rp, None, &mut w);
            sys.evaluate(&zm, &mut rm, None, &mut w);
            for i in 0..dim {
                let fd = (rp[i] - rm[i]) / (2.0 * h);
                let scale = jac[i * dim + j].abs().max(1e-3);
                assert!(
                    (fd - jac[i * dim + j]).abs() < 1e-5 * scale,
                    "J[{i},{j}] = {} vs fd {fd}",
                    jac[i * dim + j]
                );
            }
        }
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        let setup = BristleSetup::table1();
        let n = setup.linkage.n_links;
        let theta: Vec<f64> = (0..n)
            .map(|i| 0.3 + 0.05 * i as f64 - 0.02 * (i * i) as f64 / n as f64)
            .collect();
        let h = 14.0e-3;
        for normal in [
            NormalMode::Penalty { body_height_m: h },
            NormalMode::Rigid { body_height_m: h },
            NormalMode::Dead {
                normal_force_n: 0.01,
            },
        ] {
            for tangential in [
                TangentialMode::Ratio(0.4),
                TangentialMode::Ratio(-0.4),
                TangentialMode::Pinned { tip_dx_m: -3e-3 },
            ] {
                let sys = EquilibriumSystem::new(&setup, normal, tangential);
                let mut z = theta.clone();
                z.resize(sys.dim(), 0.013);
                fd_check(&sys, &z);
            }
        }
    }
}
