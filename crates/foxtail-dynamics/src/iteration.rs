//! The integrator's Newton iteration matrices, factorised by block elimination over
//! the bristles.
//!
//! Radau IIA needs, at every change of step size, one real and one complex
//! factorisation of `lambda - J` (see [`crate::radau`]); in the second-order form that
//! is `E(lambda) = lambda - B - A / lambda` with `A = da/dq`, `B = da/dv`. `E` itself
//! is dense: `a = M^-1 f` couples every bristle to every other through the body. But
//! with `R = d/dy [f - M a0]` the residual Jacobian of [`crate::jacobian`]
//! (`M A = R_q`, `M B = R_v`),
//!
//! `lambda M E(lambda) = G(lambda) = lambda^2 M - lambda R_v - R_q`,
//!
//! and `G` has the same block-arrow shape as `M` and `R`: bristle `k`'s rows touch only
//! its own links and the free body coordinates. So `E x2 = r2 + A r1 / lambda` is
//! solved as `G x2 = lambda M r2 + R_q r1`, with `G` eliminated bristle by bristle (a
//! small pivoted LU of each `G_kk`, then the body's Schur complement
//! `S = G_bb - sum_k G_bk G_kk^-1 G_kb`, also pivoted). `G` is `lambda M` times the
//! dense reduced form's matrix, so the solution is the same up to round-off (the
//! scaling and the pivot order differ). For the 16-bristle x
//! 5-link robot (83 free coordinates, 3 of them the body's) it is about 25 000 flops
//! for both factorisations instead of about 1.9 million for faer's dense LU of the
//! `83 x 83` real and complex matrices, and it needs no `M^-1` column solves in the
//! Jacobian. On the carangiform gait (three 2 s cycles, 27 700 steps, 31 000
//! factorisations) the run went from 8.3 s to 4.5 s wall with the same steps to within
//! 0.3 % and the same travel per cycle to 1e-6.
//!
//! `G` is formed from `M`, `R_v` and `R_q` directly, while the dense `E` first
//! multiplies them by `M^-1` (tiny link inertias against the steep slope of a stuck
//! tip's friction law at Table 1's regularisation). On the backward drags the step-size
//! controller takes far fewer steps with `G` (the 13.9 mm drag 400 instead of 3616, the
//! 14.0 mm one 44 000 instead of 67 000, with 2.5 instead of 3.1 Newton iterations per
//! step on the first), with the same sliding forces to 1e-13; we attribute that to
//! round-off in the dense form, which the drags' erratic step counts had shown before.
//!
//! Pivoting is partial within each bristle block and within the Schur complement; the
//! elimination order (bristles first, the body last) is fixed. That order can fail
//! where a dense LU would not: `G_kk = lambda^2 M_kk - lambda R_v,kk - R_q,kk` is
//! singular when `lambda` is an eigenvalue of bristle `k` with its segment held, which
//! nothing rules out (Radau's complex `lambda` has `Re lambda^2 < 0`, and friction makes
//! `R_q,kk` unsymmetric). For small steps `lambda^2 M_kk` dominates and for long ones
//! the root spring's stiffness does, so it is not expected in practice, and it is not
//! silent: a zero or non-finite pivot is reported as a singular matrix, and the
//! integrator halves the step as it does for the dense factorisation (five in a row end
//! the run with an error).

use faer::c64;

pub use crate::blocks::MassBlocks;
use crate::blocks::{all_finite, lu_factor, lu_solve_factored, Scalar};
use crate::model::Model;

/// What an unknown of a block is: link `j` of bristle `k`, or held contact point `p`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Unknown {
    Link(usize, usize),
    Point(usize),
}

/// One factorised `G(lambda)`.
#[derive(Debug, Clone, Default)]
struct BlockLu<T> {
    lambda: T,
    /// Per block (cluster): what each of its unknowns is.
    what: Vec<Vec<Unknown>>,
    /// Per block (cluster of bristles): the unknowns of its block, as indices into
    /// `rhs` (its links' free indices, then `nf + p` for each held contact point `p`
    /// on it).
    idx: Vec<Vec<usize>>,
    /// Per block: where each of its bristles' unknowns start in `idx` (its links,
    /// then its held points), with the block's size last.
    parts: Vec<Vec<usize>>,
    /// A bristle block's right-hand side / solution, gathered.
    yk: Vec<T>,
    /// Per block: the block-tridiagonal factors of `G_kk` ([`ChainLu`]),
    /// `X_k = G_kk^-1 G_kb` (row-major `n x nbf`) and `G_bk` (row-major `nbf x n`).
    gkk: Vec<ChainLu<T>>,
    xkb: Vec<Vec<T>>,
    gbk: Vec<Vec<T>>,
    /// The body's Schur complement, factorised, and its pivots.
    schur: Vec<T>,
    schur_piv: Vec<usize>,
    /// Right-hand side / solution, free-indexed, and the body unknowns.
    rhs: Vec<T>,
    xb: Vec<T>,
}

/// The LU factors of one block `G_kk` of bristles pressing on each other, ordered
/// along their row: only neighbours touch, so `G_kk` is block tridiagonal (each
/// bristle's links and held points a diagonal block `D_i`, its pair forces' coupling to
/// the next bristle `U_i` above and `L_i` below), and block elimination along the row,
/// `D'_0 = D_0`, `W_i = D'_i^-1 U_i`, `D'_(i+1) = D_(i+1) - L_i W_i`, costs linear time
/// in the number of bristles where a dense LU of the block would cost the cube of its
/// size (a whole 8-bristle row of 5 links: about 5 000 flops instead of 43 000).
/// Pivoting is partial within each `D'_i`, not across bristles: as for the bristles
/// against the body (the module's note), the elimination order is fixed, and a
/// singular `D'_i` is reported, not hidden. A block of one bristle is its `D_0`,
/// factorised exactly as a dense block.
#[derive(Debug, Clone)]
struct ChainLu<T> {
    /// Per bristle `i` of the block: the LU factors of `D'_i` and their pivots.
    diag: Vec<Vec<T>>,
    piv: Vec<Vec<usize>>,
    /// Per bristle `i` but the last: `W_i` (row-major, bristle `i`'s unknowns by the
    /// next one's) and `L_i` (row-major, the next one's by bristle `i`'s).
    w: Vec<Vec<T>>,
    l: Vec<Vec<T>>,
    /// A column of `U_i`, solved.
    col: Vec<T>,
}

impl<T> Default for ChainLu<T> {
    fn default() -> Self {
        ChainLu {
            diag: Vec::new(),
            piv: Vec::new(),
            w: Vec::new(),
            l: Vec::new(),
            col: Vec::new(),
        }
    }
}

impl<T: Scalar> ChainLu<T> {
    /// Factorise the block whose entry (r, c) is `entry(r, c)` (block-local
    /// indices), bristle `i`'s unknowns being `parts[i]..parts[i + 1]`. False if a
    /// `D'_i` is singular.
    fn factor(&mut self, parts: &[usize], entry: impl Fn(usize, usize) -> T) -> bool {
        let nb = parts.len() - 1;
        self.diag.resize(nb, Vec::new());
        self.piv.resize(nb, Vec::new());
        self.w.resize(nb.saturating_sub(1), Vec::new());
        self.l.resize(nb.saturating_sub(1), Vec::new());
        for i in 0..nb {
            let (a0, a1) = (parts[i], parts[i + 1]);
            let s = a1 - a0;
            let d = &mut self.diag[i];
            d.clear();
            for r in a0..a1 {
                d.extend((a0..a1).map(|c| entry(r, c)));
            }
            if i > 0 {
                // D'_i = D_i - L_(i-1) W_(i-1)
                let sp = a0 - parts[i - 1];
                let (l, w) = (&self.l[i - 1], &self.w[i - 1]);
                for r in 0..s {
                    for c in 0..s {
                        let mut acc = T::ZERO;
                        for k in 0..sp {
                            acc += l[r * sp + k] * w[k * s + c];
                        }
                        d[r * s + c] -= acc;
                    }
                }
            }
            if !lu_factor(d, s, &mut self.piv[i]) {
                return false;
            }
            if i + 1 < nb {
                let (b0, b1) = (a1, parts[i + 2]);
                let sn = b1 - b0;
                let l = &mut self.l[i];
                l.clear();
                for r in b0..b1 {
                    l.extend((a0..a1).map(|c| entry(r, c)));
                }
                // W_i = D'_i^-1 U_i, one column of U_i at a time
                let w = &mut self.w[i];
                w.clear();
                w.resize(s * sn, T::ZERO);
                for c in 0..sn {
                    self.col.clear();
                    self.col.extend((a0..a1).map(|r| entry(r, b0 + c)));
                    lu_solve_factored(&self.diag[i], s, &self.piv[i], &mut self.col);
                    for (r, &v) in self.col.iter().enumerate() {
                        w[r * sn + c] = v;
                    }
                }
            }
        }
        true
    }

    /// Solve `G_kk y = b` in place (`y` holds `b`, block-local order).
    fn solve(&self, parts: &[usize], y: &mut [T]) {
        let nb = parts.len() - 1;
        for i in 0..nb {
            let (a0, a1) = (parts[i], parts[i + 1]);
            if i > 0 {
                let p0 = parts[i - 1];
                let sp = a0 - p0;
                let l = &self.l[i - 1];
                for r in 0..a1 - a0 {
                    let mut acc = T::ZERO;
                    for k in 0..sp {
                        acc += l[r * sp + k] * y[p0 + k];
                    }
                    y[a0 + r] -= acc;
                }
            }
            lu_solve_factored(&self.diag[i], a1 - a0, &self.piv[i], &mut y[a0..a1]);
        }
        for i in (0..nb.saturating_sub(1)).rev() {
            let (a0, a1, b1) = (parts[i], parts[i + 1], parts[i + 2]);
            let sn = b1 - a1;
            let w = &self.w[i];
            for r in 0..a1 - a0 {
                let mut acc = T::ZERO;
                for c in 0..sn {
                    acc += w[r * sn + c] * y[a1 + c];
                }
                y[a0 + r] -= acc;
            }
        }
    }
}

/// The structured iteration matrices: the Jacobian's blocks frozen at its point, and
/// the factorisations of `G` at the integrator's real and complex `lambda`.
#[derive(Debug, Clone, Default)]
pub struct BlockIteration {
    /// Free coordinates.
    nf: usize,
    /// Free indices of the free body coordinates.
    body: Vec<usize>,
    /// Per bristle: (first free index, link count).
    bristles: Vec<(usize, usize)>,
    /// Mass blocks at the Jacobian's point.
    pub(crate) mass: MassBlocks,
    /// `[R_q | R_v]`, column-major `nf x 2 nf` (structural zeros included, never read).
    pub(crate) r: Vec<f64>,
    /// Held sticking (see [`crate::jacobian`]): per contact point, `Some(p)` if its
    /// friction is held as an unknown; empty when nothing is held (no algebraic states).
    pub(crate) held: Vec<Option<usize>>,
    /// `dg/dy` (column-major, `2 nf` columns of one row per point), `dr/dF`
    /// (column-major, `nf` rows per point) and `dg_p/dF_p`.
    pub(crate) gy: Vec<f64>,
    pub(crate) rf: Vec<f64>,
    pub(crate) gf: Vec<f64>,
    /// Per bristle: its first contact point and its point count.
    points: Vec<(usize, usize)>,
    /// The blocks of the elimination: groups of bristles pressing on each other
    /// (bristle indices, in their order along the row; each bristle alone when none
    /// touches), with the coupling between them kept in their block
    /// ([`crate::pairs`], [`ChainLu`]).
    clusters: Vec<Vec<usize>>,
    /// Per block: whether its bristles form a chain along the row (each touching only
    /// the ones before and after it), so that it is eliminated bristle by bristle.
    chain: Vec<bool>,
    /// Contact points (the algebraic states when held).
    np: usize,
    real: BlockLu<f64>,
    complex: BlockLu<c64>,
    /// The complex right-hand side.
    cr: Vec<c64>,
}

impl BlockIteration {
    /// Empty buffers laid out for `model`'s free coordinates.
    pub fn for_model(model: &Model) -> Self {
        BlockIteration {
            nf: model.n_free(),
            body: model
                .free_body
                .iter()
                .map(|&b| model.free_of[b].expect("free body coordinate"))
                .collect(),
            bristles: model
                .bristles
                .iter()
                .map(|b| {
                    let f0 = model.free_of[b.offset].expect("bristle links are free");
                    (f0, b.chain.n_links)
                })
                .collect(),
            points: model
                .bristles
                .iter()
                .scan(8 * model.segments.len(), |at, b| {
                    *at += b.chain.n_links;
                    Some((*at - b.chain.n_links, b.chain.n_links))
                })
                .collect(),
            np: model.n_contact_points(),
            clusters: (0..model.bristles.len()).map(|k| vec![k]).collect(),
            ..Default::default()
        }
    }

    /// The pressing pairs of the Jacobian's point (bristle indices): the bristles are
    /// grouped into the blocks of the elimination by them (connected components).
    pub(crate) fn set_coupling(&mut self, touching: &[(usize, usize)]) {
        let nbr = self.bristles.len();
        let mut root: Vec<usize> = (0..nbr).collect();
        fn find(root: &mut [usize], mut k: usize) -> usize {
            while root[k] != k {
                root[k] = root[root[k]];
                k = root[k];
            }
            k
        }
        for &(a, b) in touching {
            let (ra, rb) = (find(&mut root, a), find(&mut root, b));
            root[ra.max(rb)] = ra.min(rb);
        }
        self.clusters.clear();
        let mut of = vec![usize::MAX; nbr];
        for k in 0..nbr {
            let r = find(&mut root, k);
            if of[r] == usize::MAX {
                of[r] = self.clusters.len();
                self.clusters.push(Vec::new());
            }
            self.clusters[of[r]].push(k);
        }
        self.chain.clear();
        if touching.is_empty() {
            // every bristle alone (`block_unknowns` reads a missing entry as a chain)
            return;
        }
        // along the row: neighbours are consecutive in it, so a block is a path of
        // touching pairs, walked from its end with the smaller index
        let mut next: Vec<Vec<usize>> = vec![Vec::new(); nbr];
        for &(a, b) in touching {
            if a != b && !next[a].contains(&b) {
                next[a].push(b);
                next[b].push(a);
            }
        }
        for blk in &mut self.clusters {
            // a block is a chain when no bristle has more than two neighbours (no
            // coupling skips along it) and a walk from an end covers it; anything else
            // (never built by the pairs) keeps the index order, one dense part
            // (`block_unknowns`)
            let start = blk.iter().copied().find(|&k| next[k].len() == 1);
            let chain = match start {
                _ if blk.len() < 2 => true,
                Some(start) if blk.iter().all(|&k| next[k].len() <= 2) => {
                    let mut path = vec![start];
                    while let Some(&k) = next[path[path.len() - 1]]
                        .iter()
                        .find(|k| !path.contains(k))
                    {
                        path.push(k);
                    }
                    let covers = path.len() == blk.len();
                    if covers {
                        *blk = path;
                    }
                    covers
                }
                _ => false,
            };
            self.chain.push(chain);
        }
    }

    /// Whether the Jacobian blocks are all finite.
    pub fn is_finite(&self) -> bool {
        all_finite(&self.r)
            && all_finite(&self.gy)
            && all_finite(&self.rf)
            && all_finite(&self.gf)
            && all_finite(&self.mass.mbb)
            && self.mass.mkk.iter().all(|b| all_finite(b))
            && self.mass.mkb.iter().all(|b| all_finite(b))
    }

    /// `R_q[i][j]` and `R_v[i][j]` (free indices).
    #[inline]
    fn rq(&self, i: usize, j: usize) -> f64 {
        self.r[j * self.nf + i]
    }
    #[inline]
    fn rv(&self, i: usize, j: usize) -> f64 {
        self.r[(self.nf + j) * self.nf + i]
    }

    /// Factorise `G(fac1)` and `G(alpha + i beta)`. False if either is singular.
    pub fn decompose(&mut self, fac1: f64, lambda: c64) -> bool {
        if self.clusters.is_empty() {
            self.set_coupling(&[]);
        }
        let mut real = std::mem::take(&mut self.real);
        let mut complex = std::mem::take(&mut self.complex);
        let ok = self.factor(&mut real, fac1) && self.factor(&mut complex, lambda);
        self.real = real;
        self.complex = complex;
        ok
    }

    /// The unknowns of block `c` into `idx` (indices into the right-hand side) and
    /// `what`, and where each bristle's start into `parts` (the block's size last):
    /// bristle by bristle along a chain, its links then its held points; otherwise all
    /// the links, then all the held points, as one part.
    fn block_unknowns(
        &self,
        c: usize,
        idx: &mut Vec<usize>,
        what: &mut Vec<Unknown>,
        parts: &mut Vec<usize>,
    ) {
        idx.clear();
        what.clear();
        parts.clear();
        let links = |k: usize, idx: &mut Vec<usize>, what: &mut Vec<Unknown>| {
            let (f0, n) = self.bristles[k];
            idx.extend(f0..f0 + n);
            what.extend((0..n).map(|j| Unknown::Link(k, j)));
        };
        let held = |k: usize, idx: &mut Vec<usize>, what: &mut Vec<Unknown>| {
            if self.held.is_empty() {
                return;
            }
            let (p0, np_k) = self.points[k];
            for p in (p0..p0 + np_k).filter(|&p| self.held[p].is_some()) {
                idx.push(self.nf + p);
                what.push(Unknown::Point(p));
            }
        };
        let blk = &self.clusters[c];
        if self.chain.get(c).copied().unwrap_or(true) {
            for &k in blk {
                parts.push(idx.len());
                links(k, idx, what);
                held(k, idx, what);
            }
        } else {
            parts.push(0);
            for &k in blk {
                links(k, idx, what);
            }
            for &k in blk {
                held(k, idx, what);
            }
        }
        parts.push(idx.len());
    }

    fn factor<T: Scalar>(&self, lu: &mut BlockLu<T>, lambda: T) -> bool {
        let nbf = self.body.len();
        let l2 = lambda * lambda;
        let g =
            |m: f64, i: usize, j: usize| l2 * m - lambda * self.rv(i, j) - T::real(self.rq(i, j));
        lu.lambda = lambda;
        lu.schur.clear();
        for (r, &a) in self.body.iter().enumerate() {
            for (c, &b) in self.body.iter().enumerate() {
                lu.schur.push(g(self.mass.mbb[r * nbf + c], a, b));
            }
        }
        let nblk = self.clusters.len();
        for v in [&mut lu.xkb, &mut lu.gbk] {
            v.resize(nblk, Vec::new());
        }
        lu.gkk.resize(nblk, ChainLu::default());
        lu.parts.resize(nblk, Vec::new());
        lu.idx.resize(nblk, Vec::new());
        lu.what.resize(nblk, Vec::new());
        let (nf, np) = (self.nf, self.np);
        // held sticking: a held point's row is its friction equation g, its column
        // the friction unknown F (the v rows times lambda M: `- lambda dr/dF`; the g
        // row times -lambda: `dg/dq + lambda dg/dv` and `lambda dg/dF`)
        let gq = |p: usize, j: usize| self.gy[j * np + p];
        let gv = |p: usize, j: usize| self.gy[(nf + j) * np + p];
        let g_row = |p: usize, j: usize| T::real(gq(p, j)) + lambda * gv(p, j);
        let f_col = |i: usize, p: usize| -(lambda * self.rf[p * nf + i]);
        let mkk = |k: usize, i: usize, j: usize| {
            let n = self.bristles[k].1;
            self.mass.mkk[k][i * n + j]
        };
        let mkb = |k: usize, i: usize, c: usize| self.mass.mkb[k][i * nbf + c];
        for blk in 0..nblk {
            let (idx, what, parts) = (&mut lu.idx[blk], &mut lu.what[blk], &mut lu.parts[blk]);
            self.block_unknowns(blk, idx, what, parts);
            let m = idx.len();
            let (idx, what, parts) = (&lu.idx[blk], &lu.what[blk], &lu.parts[blk]);
            let entry = |a: usize, b: usize| {
                let (ri, cj) = (idx[a], idx[b]);
                match (what[a], what[b]) {
                    // the links of two bristles share no mass (they meet only
                    // through the body), only the pair forces' R entries
                    (Unknown::Link(k, i), Unknown::Link(k2, j)) => {
                        g(if k == k2 { mkk(k, i, j) } else { 0.0 }, ri, cj)
                    }
                    (Unknown::Link(..), Unknown::Point(p)) => f_col(ri, p),
                    (Unknown::Point(p), Unknown::Link(..)) => g_row(p, cj),
                    (Unknown::Point(p), Unknown::Point(p2)) if p == p2 => lambda * self.gf[p],
                    (Unknown::Point(_), Unknown::Point(_)) => T::ZERO,
                }
            };
            if !lu.gkk[blk].factor(parts, entry) {
                return false;
            }
            // X_k = G_kk^-1 G_kb, one body column at a time
            let xkb = &mut lu.xkb[blk];
            xkb.clear();
            xkb.resize(m * nbf, T::ZERO);
            let col = &mut lu.rhs;
            for (c, &b) in self.body.iter().enumerate() {
                col.clear();
                col.extend(idx.iter().zip(what.iter()).map(|(&ri, w)| match *w {
                    Unknown::Link(k, i) => g(mkb(k, i, c), ri, b),
                    Unknown::Point(p) => g_row(p, b),
                }));
                lu.gkk[blk].solve(&lu.parts[blk], col);
                for i in 0..m {
                    xkb[i * nbf + c] = col[i];
                }
            }
            // G_bk, and S -= G_bk X_k
            let gbk = &mut lu.gbk[blk];
            gbk.clear();
            for (r, &a) in self.body.iter().enumerate() {
                for (&cj, w) in idx.iter().zip(what.iter()) {
                    gbk.push(match *w {
                        Unknown::Link(k, j) => g(mkb(k, j, r), a, cj),
                        Unknown::Point(p) => f_col(a, p),
                    });
                }
                for c in 0..nbf {
                    let mut s = T::ZERO;
                    for j in 0..m {
                        s += gbk[r * m + j] * xkb[j * nbf + c];
                    }
                    lu.schur[r * nbf + c] -= s;
                }
            }
        }
        nbf == 0 || lu_factor(&mut lu.schur, nbf, &mut lu.schur_piv)
    }

    /// `out = lambda M r2 + R_q r1` (free-indexed), the right-hand side of `G x2`;
    /// with held sticking, then one entry per contact point: `-lambda r3 - dg/dq r1`
    /// for a held one, and the solution `x3 = -r3` of a parked one (`g = F`).
    fn reduced_rhs<T: Scalar>(&self, lambda: T, r1: &[T], r2: &[T], r3: &[T], out: &mut Vec<T>) {
        let nf = self.nf;
        let nbf = self.body.len();
        out.clear();
        out.resize(nf + r3.len(), T::ZERO);
        if !self.held.is_empty() {
            let np = self.np;
            for (p, held) in self.held.iter().enumerate() {
                out[nf + p] = match held {
                    None => -r3[p],
                    Some(_) => {
                        let mut s = -(lambda * r3[p]);
                        for (j, &x) in r1.iter().enumerate() {
                            let d = self.gy[j * np + p];
                            if d != 0.0 {
                                s -= x * d;
                            }
                        }
                        s
                    }
                };
            }
        }
        // R_q r1 by columns: a bristle's column touches its own rows, its touching
        // neighbours' (the rows of its block) and the body's. Slices cut to each run of
        // rows first, so the loops carry no bounds checks; every entry of `out` takes
        // its terms in the same order as a loop over the columns and then the rows.
        let body = &self.body;
        for blk in &self.clusters {
            for &k in blk {
                let (f0, n) = self.bristles[k];
                for (j, &x) in (f0..f0 + n).zip(&r1[f0..f0 + n]) {
                    let col = &self.r[j * nf..(j + 1) * nf];
                    for &m in blk {
                        let (g0, gn) = self.bristles[m];
                        axpy(&mut out[g0..g0 + gn], x, &col[g0..g0 + gn]);
                    }
                    for &a in body {
                        out[a] += x * col[a];
                    }
                }
            }
        }
        for &b in body {
            let x = r1[b];
            axpy(&mut out[..nf], x, &self.r[b * nf..(b + 1) * nf]);
        }
        // lambda M r2
        let mbb = &self.mass.mbb;
        for (r, &a) in body.iter().enumerate() {
            let mut s = T::ZERO;
            for (&b, &m) in body.iter().zip(&mbb[r * nbf..(r + 1) * nbf]) {
                s += r2[b] * m;
            }
            out[a] += lambda * s;
        }
        for (k, &(f0, n)) in self.bristles.iter().enumerate() {
            let (mkk, mkb) = (&self.mass.mkk[k][..n * n], &self.mass.mkb[k][..n * nbf]);
            let r2k = &r2[f0..f0 + n];
            for i in 0..n {
                let mut s = T::ZERO;
                for (&x, &m) in r2k.iter().zip(&mkk[i * n..(i + 1) * n]) {
                    s += x * m;
                }
                let mrow = &mkb[i * nbf..(i + 1) * nbf];
                for (&b, &m) in body.iter().zip(mrow) {
                    s += r2[b] * m;
                }
                out[f0 + i] += lambda * s;
                // the body rows: M_bk r2_k = M_kb^T r2_k
                let x = r2k[i];
                for (&b, &m) in body.iter().zip(mrow) {
                    out[b] += lambda * (x * m);
                }
            }
        }
    }

    /// Solve `G x = lu.rhs` in place.
    fn solve_g<T: Scalar>(&self, lu: &mut BlockLu<T>) {
        let nbf = self.body.len();
        let mut xb = std::mem::take(&mut lu.xb);
        xb.clear();
        xb.extend(self.body.iter().map(|&a| lu.rhs[a]));
        let mut yk = std::mem::take(&mut lu.yk);
        for k in 0..self.clusters.len() {
            let idx = &lu.idx[k];
            let m = idx.len();
            yk.clear();
            yk.extend(idx.iter().map(|&i| lu.rhs[i]));
            lu.gkk[k].solve(&lu.parts[k], &mut yk);
            for (&i, &v) in idx.iter().zip(yk.iter()) {
                lu.rhs[i] = v;
            }
            let gbk = &lu.gbk[k];
            for r in 0..nbf {
                let mut s = T::ZERO;
                for j in 0..m {
                    s += gbk[r * m + j] * yk[j];
                }
                xb[r] -= s;
            }
        }
        lu.yk = yk;
        if nbf > 0 {
            lu_solve_factored(&lu.schur, nbf, &lu.schur_piv, &mut xb);
        }
        for (r, &a) in self.body.iter().enumerate() {
            lu.rhs[a] = xb[r];
        }
        for k in 0..self.clusters.len() {
            let xkb = &lu.xkb[k];
            for (i, &ri) in lu.idx[k].iter().enumerate() {
                let mut s = T::ZERO;
                for c in 0..nbf {
                    s += xkb[i * nbf + c] * xb[c];
                }
                lu.rhs[ri] -= s;
            }
        }
        lu.xb = xb;
    }

    /// Solve `(fac1 - J) x = b` in place (`x = (x1, x2)`, `2 nf` entries).
    pub fn solve_real(&mut self, x: &mut [f64]) {
        let nf = self.nf;
        let mut lu = std::mem::take(&mut self.real);
        let lambda = lu.lambda;
        let (r1, rest) = x.split_at_mut(nf);
        let (r2, r3) = rest.split_at_mut(nf);
        self.reduced_rhs(lambda, r1, r2, r3, &mut lu.rhs);
        self.solve_g(&mut lu);
        let inv = 1.0 / lambda;
        for ((a, b), x2) in r1.iter_mut().zip(r2.iter_mut()).zip(&lu.rhs) {
            *a = (*a + x2) * inv;
            *b = *x2;
        }
        r3.copy_from_slice(&lu.rhs[nf..]);
        self.real = lu;
    }

    /// Solve `((alpha + i beta) - J) (re + i im) = b` in place.
    pub fn solve_complex(&mut self, re: &mut [f64], im: &mut [f64]) {
        let nf = self.nf;
        let mut lu = std::mem::take(&mut self.complex);
        let lambda = lu.lambda;
        let mut r = std::mem::take(&mut self.cr);
        r.clear();
        r.extend(re.iter().zip(im.iter()).map(|(a, b)| c64::new(*a, *b)));
        self.reduced_rhs(lambda, &r[..nf], &r[nf..2 * nf], &r[2 * nf..], &mut lu.rhs);
        self.solve_g(&mut lu);
        let inv = lambda.inv();
        for i in 0..nf {
            let x2 = lu.rhs[i];
            let x1 = (r[i] + x2) * inv;
            re[i] = x1.re;
            im[i] = x1.im;
            re[nf + i] = x2.re;
            im[nf + i] = x2.im;
        }
        for (i, x3) in lu.rhs[nf..].iter().enumerate() {
            re[2 * nf + i] = x3.re;
            im[2 * nf + i] = x3.im;
        }
        self.complex = lu;
        self.cr = r;
    }
}

/// `y += x c` entry by entry (the slices of one length), the iteration solves' inner
/// loop.
#[inline(always)]
fn axpy<T: Scalar>(y: &mut [T], x: T, c: &[f64]) {
    for (y, &c) in y.iter_mut().zip(c) {
        *y += x * c;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A matrix whose partial pivoting swaps rows at later steps too (the case an
    /// interleaved swap-and-eliminate solve gets wrong).
    fn matrix(n: usize) -> Vec<f64> {
        let mut state = 12345u64;
        (0..n * n)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            })
            .collect()
    }

    fn check<T: Scalar + std::fmt::Debug>(n: usize, shift: T) {
        let a: Vec<T> = matrix(n).into_iter().map(|v| T::real(v) + shift).collect();
        let mut lu = a.clone();
        let mut piv = Vec::new();
        assert!(lu_factor(&mut lu, n, &mut piv));
        assert!(
            piv.iter().enumerate().skip(1).any(|(k, &p)| p != k),
            "the test matrix must swap after the first step: {piv:?}"
        );
        let b: Vec<T> = (0..n).map(|i| T::real(i as f64 + 1.0)).collect();
        let mut x = b.clone();
        lu_solve_factored(&lu, n, &piv, &mut x);
        for i in 0..n {
            let mut s = T::ZERO;
            for j in 0..n {
                s += a[i * n + j] * x[j];
            }
            let r = (s - b[i]).size();
            assert!(r < 1e-12 * n as f64, "row {i}: residual {r:e}");
        }
    }

    #[test]
    fn lu_solves_with_later_row_swaps() {
        for n in [5, 10, 20] {
            check(n, 0.0);
            check(n, c64::new(0.0, 0.3));
        }
    }

    /// Held sticking: the block elimination with friction unknowns in the bristle
    /// blocks solves the first-order DAE iteration system `(lambda M_dae - J) x = b`
    /// (`M_dae = diag(I, I, 0)`, `J = [[0, I, 0], [A, B, C], [g_q, g_v, g_F]]` with
    /// `M (A, B, C) = (R_q, R_v, R_F)`) to round-off, against a dense solve of that
    /// system assembled independently from the same blocks (random, with the
    /// structure's zeros: a bristle's rows and columns touch only its own links and
    /// the body), for held and parked points, real and complex lambda.
    // Over 150 lines, kept whole on purpose: the independent dense reference is
    // assembled inline, block by block, so a reader can check it against the
    // equations above without following it into helpers shared with the code tested.
    #[test]
    fn friction_unknowns_solve_the_dense_dae_system() {
        dense_dae_check(&[3, 2], &[]);
    }

    /// Two bristles pressing on each other (issue 25): their links' residual columns
    /// reach each other's rows, and the block iteration keeps them in one block.
    #[test]
    fn touching_bristles_solve_the_dense_dae_system_as_one_block() {
        dense_dae_check(&[3, 2], &[(0, 1)]);
    }

    /// Three bristles in a row, the middle one (index 2) touching both others and the
    /// outer two not each other: the block is eliminated bristle by bristle along the
    /// row (0, 2, 1, not the index order), through both of its couplings.
    #[test]
    fn a_touching_row_is_eliminated_along_the_row() {
        dense_dae_check(&[3, 2, 4], &[(0, 2), (2, 1)]);
    }

    fn dense_dae_check(links: &[usize], touching: &[(usize, usize)]) {
        let mut state = 987654321u64;
        let mut rnd = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        // 2 body coordinates (free 0, 1), then the bristles' links (free 2..);
        // contact points: 2 corner points, then one per link; every third point from
        // the third on is parked, the rest of the bristle points held
        let nb = 2usize;
        let nf = nb + links.iter().sum::<usize>();
        let np = 2 + links.iter().sum::<usize>();
        let held: Vec<Option<usize>> = (0..np)
            .map(|p| (p >= 2 && p % 3 != 0).then_some(p))
            .collect();
        let bristles: Vec<(usize, usize)> = links
            .iter()
            .scan(nb, |at, &n| {
                *at += n;
                Some((*at - n, n))
            })
            .collect();
        let points: Vec<(usize, usize)> = links
            .iter()
            .scan(2, |at, &n| {
                *at += n;
                Some((*at - n, n))
            })
            .collect();
        let owner = |i: usize| {
            bristles
                .iter()
                .position(|&(f0, n)| (f0..f0 + n).contains(&i))
        };
        let point_owner = |p: usize| points.iter().position(|&(p0, n)| (p0..p0 + n).contains(&p));
        // a symmetric positive definite mass matrix with the arrow structure
        let mut m = vec![0.0; nf * nf];
        for i in 0..nf {
            for j in 0..=i {
                let coupled = owner(i).is_none() || owner(j).is_none() || owner(i) == owner(j);
                if coupled {
                    let v = if i == j {
                        4.0 + rnd().abs()
                    } else {
                        0.3 * rnd()
                    };
                    m[i * nf + j] = v;
                    m[j * nf + i] = v;
                }
            }
        }
        let structural = |i: usize, j: usize| match (owner(i), owner(j)) {
            (Some(a), Some(b)) => {
                a == b || touching.contains(&(a, b)) || touching.contains(&(b, a))
            }
            _ => true,
        };
        let mut r = vec![0.0; nf * 2 * nf];
        for c in 0..2 * nf {
            for i in 0..nf {
                if structural(i, c % nf) {
                    r[c * nf + i] = rnd();
                }
            }
        }
        let mut gy = vec![0.0; 2 * nf * np];
        let mut rf = vec![0.0; nf * np];
        let mut gf = vec![1.0; np];
        for p in 0..np {
            if held[p].is_none() {
                continue;
            }
            let k = point_owner(p);
            for j in 0..nf {
                if owner(j).is_none() || owner(j) == k {
                    gy[j * np + p] = rnd();
                    gy[(nf + j) * np + p] = rnd();
                    rf[p * nf + j] = rnd();
                }
            }
            gf[p] = 1e-3 * (1.0 + rnd().abs());
        }
        let body = vec![0usize, 1];
        let mass = MassBlocks {
            mbb: (0..nb * nb).map(|x| m[(x / nb) * nf + x % nb]).collect(),
            mkk: bristles
                .iter()
                .map(|&(f0, n)| {
                    (0..n * n)
                        .map(|x| m[(f0 + x / n) * nf + f0 + x % n])
                        .collect()
                })
                .collect(),
            mkb: bristles
                .iter()
                .map(|&(f0, n)| {
                    (0..n * nb)
                        .map(|x| m[(f0 + x / nb) * nf + x % nb])
                        .collect()
                })
                .collect(),
        };
        let mut it = BlockIteration {
            nf,
            body,
            bristles: bristles.clone(),
            mass,
            r: r.clone(),
            held: held.clone(),
            gy: gy.clone(),
            rf: rf.clone(),
            gf: gf.clone(),
            points,
            np,
            ..Default::default()
        };
        if !touching.is_empty() {
            it.set_coupling(touching);
        }
        // the dense first-order Jacobian: M^-1 by solving with the dense M
        let n = 2 * nf + np;
        let minv_cols = |col: &dyn Fn(usize) -> f64| -> Vec<f64> {
            let mut a = m.clone();
            let mut piv = Vec::new();
            assert!(lu_factor(&mut a, nf, &mut piv));
            let mut b: Vec<f64> = (0..nf).map(col).collect();
            lu_solve_factored(&a, nf, &piv, &mut b);
            b
        };
        let mut jac = vec![0.0; n * n];
        for i in 0..nf {
            jac[i * n + nf + i] = 1.0;
        }
        for c in 0..2 * nf {
            let x = minv_cols(&|i| r[c * nf + i]);
            for i in 0..nf {
                jac[(nf + i) * n + c] = x[i];
            }
        }
        for p in 0..np {
            let x = minv_cols(&|i| rf[p * nf + i]);
            for i in 0..nf {
                jac[(nf + i) * n + 2 * nf + p] = x[i];
            }
            for c in 0..2 * nf {
                jac[(2 * nf + p) * n + c] = gy[c * np + p];
            }
            jac[(2 * nf + p) * n + 2 * nf + p] = gf[p];
        }
        let (fac1, lambda) = (3.7, c64::new(2.7, 3.1));
        assert!(it.decompose(fac1, lambda));
        let b: Vec<f64> = (0..n).map(|_| rnd()).collect();
        let bi: Vec<f64> = (0..n).map(|_| rnd()).collect();
        for (lam, imag) in [(c64::new(fac1, 0.0), false), (lambda, true)] {
            let mut a: Vec<c64> = jac.iter().map(|v| c64::new(-v, 0.0)).collect();
            for i in 0..2 * nf {
                a[i * n + i] += lam;
            }
            let mut piv = Vec::new();
            assert!(lu_factor(&mut a, n, &mut piv));
            let mut want: Vec<c64> = (0..n)
                .map(|i| c64::new(b[i], if imag { bi[i] } else { 0.0 }))
                .collect();
            lu_solve_factored(&a, n, &piv, &mut want);
            let (mut re, mut im) = (b.clone(), bi.clone());
            if imag {
                it.solve_complex(&mut re, &mut im);
            } else {
                it.solve_real(&mut re);
                im.fill(0.0);
            }
            for i in 0..n {
                let e = (c64::new(re[i], im[i]) - want[i]).norm();
                assert!(
                    e < 1e-10 * (1.0 + want[i].norm()),
                    "complex {imag}: state {i}: {} vs {}",
                    c64::new(re[i], im[i]),
                    want[i]
                );
            }
        }
    }

    #[test]
    fn lu_reports_a_singular_matrix() {
        let mut a = vec![1.0, 2.0, 2.0, 4.0];
        assert!(!lu_factor(&mut a, 2, &mut Vec::new()));
        let mut a = vec![1.0, f64::NAN, 0.0, 1.0];
        assert!(!lu_factor(&mut a, 2, &mut Vec::new()));
    }
}
