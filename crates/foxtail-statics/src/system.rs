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

use foxtail_model::trig::sin_cos_into;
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

    /// Index of the unknown F_x (pinned tip only).
    pub fn fx_index(&self) -> Option<usize> {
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
    /// `jac` (dim x dim), the dense form of [`Self::structured_jacobian`]. `work`
    /// receives the 2n values (cos and sin) the Jacobian is built from.
    pub fn evaluate(
        &self,
        z: &[f64],
        r: &mut [f64],
        jac: Option<&mut [f64]>,
        work: &mut Vec<f64>,
    ) -> TipState {
        let tip = self.residual(z, r, work);
        if let Some(jac) = jac {
            let mut sj = StructuredJacobian::default();
            self.structured_jacobian(&tip, work, &mut sj);
            sj.to_dense(jac);
        }
        tip
    }

    /// The residual `r` (length dim) at `z`. `work` receives cos theta_i (first n)
    /// and sin theta_i (next n), for [`Self::structured_jacobian`] at the same point.
    pub fn residual(&self, z: &[f64], r: &mut [f64], work: &mut Vec<f64>) -> TipState {
        let s = self.setup;
        let chain = &s.linkage;
        let n = chain.n_links;
        let l = chain.link_length_m;
        let theta = &z[..n];
        work.clear();
        work.resize(2 * n, 0.0);
        let (cos_part, sin_part) = work.split_at_mut(n);
        sin_cos_into(theta, sin_part, cos_part);
        let (cs, sn) = work.split_at(n);
        let sum_c: f64 = cs.iter().sum();
        let sum_s: f64 = sn.iter().sum();
        let tip_dx = -l * sum_s;
        let tip_dy = -l * sum_c;

        let (normal, penetration) = match self.normal {
            NormalMode::Penalty { body_height_m } => {
                let d = s.ground_height_m - (body_height_m + tip_dy);
                (s.contact.static_normal_force_n(d), d)
            }
            NormalMode::Rigid { body_height_m } => {
                let d = s.ground_height_m - (body_height_m + tip_dy);
                (z[self.n_index().unwrap()], d)
            }
            NormalMode::Dead { normal_force_n } => (
                normal_force_n,
                s.contact.penetration_for_force_m(normal_force_n),
            ),
        };
        let fx = match self.tangential {
            TangentialMode::Ratio(sigma) => sigma * normal,
            TangentialMode::Pinned { .. } => z[self.fx_index().unwrap()],
        };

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
        TipState {
            normal_force_n: normal,
            friction_force_n: fx,
            tip_dx_m: tip_dx,
            tip_dy_m: tip_dy,
            penetration_m: penetration,
        }
    }

    /// The exact Jacobian at the point [`Self::residual`] just evaluated (`tip` and
    /// `work` from that call), in its structure (see [`StructuredJacobian`]):
    /// - the moment block is the spring Hessian (tridiagonal: each linkage spring
    ///   joins neighbouring links) plus diagonal terms (gravity, and the tip forces
    ///   at frozen magnitude);
    /// - on the penalty ground N(theta) follows the shape: rank one,
    ///   dR_i/dtheta_j += l (sigma cos theta_i - sin theta_i) dN/dtheta_j with
    ///   dN/dtheta_j = -K_G l sin theta_j;
    /// - each extra unknown (F_x pinned, N rigid) borders the block with one column
    ///   (its moment arm) and one row (its constraint).
    pub fn structured_jacobian(&self, tip: &TipState, work: &[f64], sj: &mut StructuredJacobian) {
        let s = self.setup;
        let chain = &s.linkage;
        let n = chain.n_links;
        let l = chain.link_length_m;
        let (cs, sn) = work[..2 * n].split_at(n);
        let dim = self.dim();
        let (normal, fx) = (tip.normal_force_n, tip.friction_force_n);
        let ratio = match self.tangential {
            TangentialMode::Ratio(sigma) => sigma,
            TangentialMode::Pinned { .. } => 0.0,
        };
        let dn_coef = match self.normal {
            NormalMode::Penalty { .. } => {
                -s.contact.static_stiffness_n_per_m(tip.penetration_m) * l
            }
            _ => 0.0,
        };
        let rank = usize::from(dn_coef != 0.0) + 2 * (dim - n);
        sj.reset(n, dim, rank);
        chain.add_potential_hessian_tridiagonal_trig(
            cs.iter().copied(),
            s.gravity_m_s2,
            &mut sj.diag,
            &mut sj.off,
        );
        for i in 0..n {
            // d/dtheta_i of l (F_x cos - N sin) at frozen forces
            sj.diag[i] += l * (-fx * sn[i] - normal * cs[i]);
        }
        let mut c = 0;
        if dn_coef != 0.0 {
            let u = sj.u_col_mut(c);
            for i in 0..n {
                u[i] = l * (ratio * cs[i] - sn[i]);
            }
            let v = sj.v_col_mut(c);
            for j in 0..n {
                v[j] = dn_coef * sn[j];
            }
            c += 1;
        }
        for (k, fx_row) in [(self.fx_index(), true), (self.n_index(), false)] {
            let Some(k) = k else { continue };
            // column k: the unknown's moment arm in every moment row
            let u = sj.u_col_mut(c);
            for i in 0..n {
                u[i] = if fx_row {
                    l * cs[i]
                } else {
                    l * (ratio * cs[i] - sn[i])
                };
            }
            sj.v_col_mut(c)[k] = 1.0;
            // row k: the constraint's dependence on the angles
            sj.u_col_mut(c + 1)[k] = 1.0;
            let v = sj.v_col_mut(c + 1);
            for j in 0..n {
                v[j] = if fx_row { -l * cs[j] } else { -l * sn[j] };
            }
            v[k] = -1.0;
            c += 2;
        }
        debug_assert_eq!(c, rank);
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
            e += s.contact.elastic_energy_j(tip.penetration_m);
        }
        e
    }
}

/// A Jacobian of the form J = B + U V^T (dim x dim), with B = blockdiag(A, I_k): A
/// the symmetric tridiagonal n x n moment block, I_k an identity over the k extra
/// unknowns (cancelled by U V^T, whose extra block is -I_k), and U, V of `rank`
/// columns. Stored this way Newton solves it in O(n) (see
/// [`crate::linalg::StructuredLu`]) instead of O(n^3).
#[derive(Debug, Clone, Default)]
pub struct StructuredJacobian {
    /// Link count n.
    pub n: usize,
    /// Unknowns, n + k.
    pub dim: usize,
    /// Low-rank columns.
    pub rank: usize,
    /// A_ii.
    pub diag: Vec<f64>,
    /// A_{i,i+1} = A_{i+1,i} (n - 1 values).
    pub off: Vec<f64>,
    /// U, column-major (dim x rank).
    pub u: Vec<f64>,
    /// V, column-major (dim x rank).
    pub v: Vec<f64>,
}

impl StructuredJacobian {
    fn reset(&mut self, n: usize, dim: usize, rank: usize) {
        self.n = n;
        self.dim = dim;
        self.rank = rank;
        self.diag.clear();
        self.diag.resize(n, 0.0);
        self.off.clear();
        self.off.resize(n.saturating_sub(1), 0.0);
        self.u.clear();
        self.u.resize(dim * rank, 0.0);
        self.v.clear();
        self.v.resize(dim * rank, 0.0);
    }

    fn u_col_mut(&mut self, c: usize) -> &mut [f64] {
        &mut self.u[c * self.dim..(c + 1) * self.dim]
    }

    fn v_col_mut(&mut self, c: usize) -> &mut [f64] {
        &mut self.v[c * self.dim..(c + 1) * self.dim]
    }

    /// Column c of U.
    pub fn u_col(&self, c: usize) -> &[f64] {
        &self.u[c * self.dim..(c + 1) * self.dim]
    }

    /// Column c of V.
    pub fn v_col(&self, c: usize) -> &[f64] {
        &self.v[c * self.dim..(c + 1) * self.dim]
    }

    /// The dense matrix, row-major, into `out` (dim x dim).
    pub fn to_dense(&self, out: &mut [f64]) {
        let (n, dim) = (self.n, self.dim);
        out[..dim * dim].fill(0.0);
        for i in 0..n {
            out[i * dim + i] = self.diag[i];
            if i + 1 < n {
                out[i * dim + i + 1] = self.off[i];
                out[(i + 1) * dim + i] = self.off[i];
            }
        }
        for i in n..dim {
            out[i * dim + i] = 1.0;
        }
        for c in 0..self.rank {
            let (u, v) = (self.u_col(c), self.v_col(c));
            for i in 0..dim {
                if u[i] != 0.0 {
                    for j in 0..dim {
                        out[i * dim + j] += u[i] * v[j];
                    }
                }
            }
        }
    }

    /// y = J x and, into `abs`, |A| |x| + sum_c |U_c| (|V_c| . |x|) (the scale of
    /// each product's terms, for a componentwise backward-error check).
    pub fn mul_with_scale(&self, x: &[f64], y: &mut [f64], abs: &mut [f64]) {
        let (n, dim) = (self.n, self.dim);
        for i in 0..n {
            let mut s = self.diag[i] * x[i];
            let mut a = (self.diag[i] * x[i]).abs();
            if i > 0 {
                s += self.off[i - 1] * x[i - 1];
                a += (self.off[i - 1] * x[i - 1]).abs();
            }
            if i + 1 < n {
                s += self.off[i] * x[i + 1];
                a += (self.off[i] * x[i + 1]).abs();
            }
            y[i] = s;
            abs[i] = a;
        }
        for i in n..dim {
            y[i] = x[i];
            abs[i] = x[i].abs();
        }
        for c in 0..self.rank {
            let (u, v) = (self.u_col(c), self.v_col(c));
            let (mut vx, mut vax) = (0.0, 0.0);
            for j in 0..dim {
                vx += v[j] * x[j];
                vax += (v[j] * x[j]).abs();
            }
            for i in 0..dim {
                y[i] += u[i] * vx;
                abs[i] += u[i].abs() * vax;
            }
        }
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
