//! Small dense linear algebra for the Newton loops.
//!
//! The systems solved here have n + 0..2 unknowns (n = link count, 1 to ~40). For
//! such sizes faer's LU spends most of its time in allocation and dispatch: measured
//! with `cargo bench -p foxtail-statics -- lu` on this machine, a 12 x 12 solve takes
//! about 0.5 us hand-written against 1.8 us through faer (see the bench
//! `lu_faer_vs_small`). The hot loops therefore use [`SmallLu`], an in-place
//! partial-pivoting LU over reusable buffers; faer is used where it earns its keep
//! (eigenvalues for the stability verdicts, and the cross-check in the tests).

use faer::{Mat, Side};

use crate::system::StructuredJacobian;

/// LU factorisation with partial pivoting, in place, over reusable storage.
#[derive(Debug, Clone, Default)]
pub struct SmallLu {
    n: usize,
    lu: Vec<f64>,
    piv: Vec<usize>,
    sign: f64,
}

/// The matrix was singular to working precision at this pivot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularPivot {
    /// Index of the failing pivot.
    pub index: usize,
}

impl SmallLu {
    /// Factor the row-major n x n matrix `a` (copied).
    pub fn factor(&mut self, a: &[f64], n: usize) -> Result<(), SingularPivot> {
        self.n = n;
        self.lu.clear();
        self.lu.extend_from_slice(&a[..n * n]);
        self.piv.clear();
        self.piv.extend(0..n);
        self.sign = 1.0;
        let scale = a[..n * n]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(f64::MIN_POSITIVE);
        let lu = &mut self.lu;
        for k in 0..n {
            let mut p = k;
            let mut best = lu[k * n + k].abs();
            for i in (k + 1)..n {
                let v = lu[i * n + k].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if best <= scale * 1e-15 {
                return Err(SingularPivot { index: k });
            }
            if p != k {
                for j in 0..n {
                    lu.swap(k * n + j, p * n + j);
                }
                self.piv.swap(k, p);
                self.sign = -self.sign;
            }
            let inv = 1.0 / lu[k * n + k];
            // row updates over slices (no bounds checks in the inner loop)
            let (top, bottom) = lu.split_at_mut((k + 1) * n);
            let pivot_row = &top[k * n + k + 1..k * n + n];
            for row in bottom.chunks_exact_mut(n) {
                let f = row[k] * inv;
                row[k] = f;
                if f != 0.0 {
                    for (x, p) in row[k + 1..].iter_mut().zip(pivot_row) {
                        *x -= f * p;
                    }
                }
            }
        }
        Ok(())
    }

    /// Solve A x = b in place (b becomes x), using `work` as scratch of length n.
    pub fn solve_in_place(&self, b: &mut [f64], work: &mut Vec<f64>) {
        let n = self.n;
        work.clear();
        work.extend(self.piv.iter().map(|&p| b[p]));
        let lu = &self.lu;
        for i in 0..n {
            let row = &lu[i * n..i * n + i];
            let s: f64 = row.iter().zip(&work[..i]).map(|(a, b)| a * b).sum();
            work[i] -= s;
        }
        for i in (0..n).rev() {
            let row = &lu[i * n + i + 1..(i + 1) * n];
            let s: f64 = row.iter().zip(&work[i + 1..n]).map(|(a, b)| a * b).sum();
            work[i] = (work[i] - s) / lu[i * n + i];
        }
        b[..n].copy_from_slice(&work[..n]);
    }

    /// Sign of det(A): +1 or -1.
    pub fn det_sign(&self) -> f64 {
        let n = self.n;
        let mut s = self.sign;
        for i in 0..n {
            if self.lu[i * n + i] < 0.0 {
                s = -s;
            }
        }
        s
    }
}

/// Solver for a [`StructuredJacobian`] J = B + U V^T, B = blockdiag(A, I_k) with A
/// tridiagonal: O(n) per factorisation and solve, against O(n^3) for the dense LU.
/// Written here rather than taken from faer because faer has no banded or
/// low-rank-update solvers and its dense LU at these sizes is slower still
/// (module docs).
///
/// - A: tridiagonal LU with partial pivoting (the algorithm of LAPACK's dgttrf and
///   dgttrs), so an indefinite moment block (a bristle past a buckling load) is
///   fine.
/// - U V^T: Woodbury, x = y - Z (I + V^T Z)^-1 V^T y with y = B^-1 b, Z = B^-1 U,
///   the r x r capacitance factored by [`SmallLu`].
/// - det J = det A det(I + V^T Z) (the matrix determinant lemma), for the sign.
/// - Woodbury loses accuracy when A is nearly singular though J is not. Every
///   solve therefore checks its componentwise backward error in O(n r) and, above
///   1e-10, solves again with a dense partial-pivoting LU of J (also used when A or
///   the capacitance has a zero pivot). The answer is always that of a stable
///   solver; the structure only makes the usual case fast.
#[derive(Debug, Clone, Default)]
pub struct StructuredLu {
    n: usize,
    dim: usize,
    rank: usize,
    tri: TridiagonalLu,
    z: Vec<f64>,
    zt: Vec<f64>,
    cols: Vec<usize>,
    cap: SmallLu,
    cap_m: Vec<f64>,
    dense: SmallLu,
    dense_m: Vec<f64>,
    dense_ready: bool,
    structured_ok: bool,
    sign: f64,
    y: Vec<f64>,
    w: Vec<f64>,
    scale: Vec<f64>,
    work: Vec<f64>,
    /// Solves that needed the dense fallback (for tests and diagnostics).
    pub dense_solves: usize,
}

impl StructuredLu {
    /// Factor J. Fails only when J itself is singular to working precision.
    pub fn factor(&mut self, j: &StructuredJacobian) -> Result<(), SingularPivot> {
        let (n, dim, rank) = (j.n, j.dim, j.rank);
        self.n = n;
        self.dim = dim;
        self.rank = rank;
        self.dense_ready = false;
        self.structured_ok = self.factor_structured(j);
        if self.structured_ok {
            Ok(())
        } else {
            self.factor_dense(j)
        }
    }

    fn factor_dense(&mut self, j: &StructuredJacobian) -> Result<(), SingularPivot> {
        let dim = j.dim;
        self.dense_m.resize(dim * dim, 0.0);
        j.to_dense(&mut self.dense_m);
        self.dense.factor(&self.dense_m, dim)?;
        self.dense_ready = true;
        self.sign = self.dense.det_sign();
        Ok(())
    }

    fn factor_structured(&mut self, j: &StructuredJacobian) -> bool {
        let n = j.n;
        let scale = j
            .diag
            .iter()
            .chain(&j.off)
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(f64::MIN_POSITIVE);
        let Some(mut sign) = self.tri.factor(&j.diag, &j.off, 1e-14 * scale) else {
            return false;
        };
        // Z = B^-1 U and the capacitance I + V^T Z.
        let (dim, rank) = (j.dim, j.rank);
        // The columns with a nonzero top (moment-row) part are solved together,
        // row-interleaved so the solves' dependency chains overlap; the others
        // (unit columns of the extra unknowns) pass through B unchanged.
        self.z.clear();
        self.z.extend_from_slice(&j.u);
        self.cols.clear();
        self.cols
            .extend((0..rank).filter(|&c| j.u_col(c)[..n].iter().any(|v| *v != 0.0)));
        let m = self.cols.len();
        self.zt.clear();
        self.zt.resize(n * m, 0.0);
        for (k, &c) in self.cols.iter().enumerate() {
            for i in 0..n {
                self.zt[i * m + k] = self.z[c * dim + i];
            }
        }
        self.tri.solve_rows(&mut self.zt, m);
        for (k, &c) in self.cols.iter().enumerate() {
            for i in 0..n {
                self.z[c * dim + i] = self.zt[i * m + k];
            }
        }
        self.cap_m.clear();
        self.cap_m.resize(rank * rank, 0.0);
        for a in 0..rank {
            let v = j.v_col(a);
            for b in 0..rank {
                let z = &self.z[b * dim..(b + 1) * dim];
                let dot: f64 = v.iter().zip(z).map(|(x, y)| x * y).sum();
                self.cap_m[a * rank + b] = dot + if a == b { 1.0 } else { 0.0 };
            }
        }
        if rank > 0 {
            if self.cap.factor(&self.cap_m, rank).is_err() {
                return false;
            }
            sign *= self.cap.det_sign();
        }
        self.sign = sign;
        true
    }

    /// Sign of det J: +1 or -1.
    pub fn det_sign(&self) -> f64 {
        self.sign
    }

    /// Solve J x = b in place (b becomes x). `j` must be the matrix last factored.
    pub fn solve_in_place(&mut self, j: &StructuredJacobian, b: &mut [f64]) {
        let (n, dim, rank) = (self.n, self.dim, self.rank);
        if self.structured_ok {
            self.y.clear();
            self.y.extend_from_slice(&b[..dim]);
            self.tri.solve_rows(&mut self.y[..n], 1);
            if rank > 0 {
                self.w.clear();
                for c in 0..rank {
                    let v = j.v_col(c);
                    self.w.push(v.iter().zip(&self.y).map(|(a, b)| a * b).sum());
                }
                self.cap.solve_in_place(&mut self.w, &mut self.work);
                for c in 0..rank {
                    let (wc, z) = (self.w[c], &self.z[c * dim..(c + 1) * dim]);
                    for (yi, zi) in self.y.iter_mut().zip(z) {
                        *yi -= wc * zi;
                    }
                }
            }
            // componentwise backward error |J y - b|_i <= tol (|J| |y| + |b|)_i
            self.w.resize(dim.max(rank), 0.0);
            self.scale.resize(dim, 0.0);
            j.mul_with_scale(&self.y, &mut self.w[..dim], &mut self.scale);
            let good =
                (0..dim).all(|i| (self.w[i] - b[i]).abs() <= 1e-10 * (self.scale[i] + b[i].abs()));
            if good {
                b[..dim].copy_from_slice(&self.y);
                return;
            }
        }
        self.dense_solves += 1;
        if !self.dense_ready && self.factor_dense(j).is_err() {
            b[..dim].fill(f64::NAN); // caller sees a non-finite step and stops
            return;
        }
        self.dense.solve_in_place(b, &mut self.work);
    }
}

/// LU factors of a symmetric tridiagonal matrix with partial pivoting, in the layout
/// of LAPACK's dgttrf: L's multipliers `dl`, U's diagonal (stored as reciprocals),
/// first and second superdiagonals `du`, `du2` (the second is fill from row swaps).
#[derive(Debug, Clone, Default)]
struct TridiagonalLu {
    dl: Vec<f64>,
    d_inv: Vec<f64>,
    du: Vec<f64>,
    du2: Vec<f64>,
    swapped: Vec<bool>,
}

impl TridiagonalLu {
    /// Factor the matrix with diagonal `diag` and off-diagonal `off` (dgttrf).
    /// Returns the sign of its determinant, or None if a pivot is at most `tiny`.
    fn factor(&mut self, diag: &[f64], off: &[f64], tiny: f64) -> Option<f64> {
        let n = diag.len();
        let d = &mut self.d_inv;
        d.clear();
        d.extend_from_slice(diag);
        self.dl.clear();
        self.dl.extend_from_slice(off);
        self.du.clear();
        self.du.extend_from_slice(off);
        self.du2.clear();
        self.du2.resize(n.saturating_sub(2), 0.0);
        self.swapped.clear();
        self.swapped.resize(n.saturating_sub(1), false);
        let (dl, du) = (&mut self.dl, &mut self.du);
        let mut sign = 1.0;
        // eliminate the subdiagonal, swapping rows i and i+1 when the subdiagonal
        // entry is the larger pivot
        for i in 0..n.saturating_sub(1) {
            if d[i].abs() >= dl[i].abs() {
                if d[i] != 0.0 {
                    let f = dl[i] / d[i];
                    dl[i] = f;
                    d[i + 1] -= f * du[i];
                }
            } else {
                let f = d[i] / dl[i];
                d[i] = dl[i];
                dl[i] = f;
                let t = du[i];
                du[i] = d[i + 1];
                d[i + 1] = t - f * d[i + 1];
                if i + 2 < n {
                    self.du2[i] = du[i + 1];
                    du[i + 1] *= -f;
                }
                self.swapped[i] = true;
                sign = -sign;
            }
        }
        for p in d.iter_mut() {
            if p.abs() <= tiny {
                return None;
            }
            if *p < 0.0 {
                sign = -sign;
            }
            *p = 1.0 / *p; // reciprocals: the solves multiply
        }
        Some(sign)
    }

    /// Solve for `m` right-hand sides stored row-major (n x m) in `b` (dgttrs),
    /// row-interleaved so the columns' dependency chains overlap.
    fn solve_rows(&self, b: &mut [f64], m: usize) {
        let n = self.d_inv.len();
        if n == 0 || m == 0 {
            return;
        }
        let (dl, du, du2) = (&self.dl, &self.du, &self.du2);
        for i in 0..n - 1 {
            let (top, rest) = b[i * m..].split_at_mut(m);
            let next = &mut rest[..m];
            if self.swapped[i] {
                for (x, y) in top.iter_mut().zip(next.iter_mut()) {
                    let t = *x;
                    *x = *y;
                    *y = t - dl[i] * *x;
                }
            } else {
                for (x, y) in top.iter().zip(next.iter_mut()) {
                    *y -= dl[i] * x;
                }
            }
        }
        for i in (0..n).rev() {
            for k in 0..m {
                let mut v = b[i * m + k];
                if i + 1 < n {
                    v -= du[i] * b[(i + 1) * m + k];
                }
                if i + 2 < n {
                    v -= du2[i] * b[(i + 2) * m + k];
                }
                b[i * m + k] = v * self.d_inv[i];
            }
        }
    }
}

/// Copy a row-major n x n slice into a faer matrix.
pub fn to_faer(a: &[f64], n: usize) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| a[i * n + j])
}

/// Eigenvalues of a general real matrix (row-major), as (re, im) pairs, in no
/// particular order.
///
/// Small matrices (the stability verdicts: n x n for an n-link bristle) go through
/// [`hessenberg_qr_eigenvalues`]: faer's general eigen-solver takes about 15 us for
/// a 10 x 10 matrix here, most of it set-up, against about 2 us for the classic
/// Hessenberg QR below (`cargo bench -p foxtail-statics --bench statics -- eigenvalues`).
/// faer remains the fallback if the QR iteration does not converge.
pub fn eigenvalues(a: &[f64], n: usize) -> Option<Vec<(f64, f64)>> {
    if let Some(v) = hessenberg_qr_eigenvalues(a, n) {
        return Some(v);
    }
    faer_eigenvalues(a, n)
}

/// Eigenvalues by faer's general eigen-solver.
pub fn faer_eigenvalues(a: &[f64], n: usize) -> Option<Vec<(f64, f64)>> {
    let m = to_faer(a, n);
    m.eigenvalues()
        .ok()
        .map(|v| v.iter().map(|c| (c.re, c.im)).collect())
}

/// Eigenvalues of a general real matrix (row-major) by reduction to upper
/// Hessenberg form (Gaussian elimination with pivoting) and the Francis
/// double-shift QR iteration: the EISPACK algorithms elmhes and hqr (Wilkinson and
/// Reinsch, Handbook for Automatic Computation II, 1971), as given in Numerical
/// Recipes section 11.5 and 11.6, transcribed with 1-based indices. None if an
/// eigenvalue needs more than 30 iterations.
pub fn hessenberg_qr_eigenvalues(a_in: &[f64], n: usize) -> Option<Vec<(f64, f64)>> {
    if n == 0 {
        return Some(Vec::new());
    }
    let w = n + 1;
    let mut a = vec![0.0; w * w];
    for i in 0..n {
        for j in 0..n {
            a[(i + 1) * w + j + 1] = a_in[i * n + j];
        }
    }
    let at = |i: usize, j: usize| i * w + j;
    // elmhes
    for m in 2..n {
        let mut x: f64 = 0.0;
        let mut i = m;
        for j in m..=n {
            if a[at(j, m - 1)].abs() > x.abs() {
                x = a[at(j, m - 1)];
                i = j;
            }
        }
        if i != m {
            for j in (m - 1)..=n {
                a.swap(at(i, j), at(m, j));
            }
            for j in 1..=n {
                a.swap(at(j, i), at(j, m));
            }
        }
        if x != 0.0 {
            for i in (m + 1)..=n {
                let mut y = a[at(i, m - 1)];
                if y != 0.0 {
                    y /= x;
                    a[at(i, m - 1)] = y;
                    for j in m..=n {
                        a[at(i, j)] -= y * a[at(m, j)];
                    }
                    for j in 1..=n {
                        a[at(j, m)] += y * a[at(j, i)];
                    }
                }
            }
        }
    }
    for i in 1..=n {
        for j in 1..i.saturating_sub(1) {
            a[at(i, j)] = 0.0; // the multipliers elmhes left below the subdiagonal
        }
    }
    // hqr
    let mut wr = vec![0.0; w];
    let mut wi = vec![0.0; w];
    let mut anorm = 0.0;
    for i in 1..=n {
        for j in i.saturating_sub(1).max(1)..=n {
            anorm += a[at(i, j)].abs();
        }
    }
    let sign = |a: f64, b: f64| if b >= 0.0 { a.abs() } else { -a.abs() };
    let mut nn = n;
    let mut t = 0.0;
    let (mut p, mut q, mut r, mut s, mut x, mut y, mut z, mut ww);
    while nn >= 1 {
        let mut its = 0;
        loop {
            let mut l = nn;
            while l >= 2 {
                s = a[at(l - 1, l - 1)].abs() + a[at(l, l)].abs();
                if s == 0.0 {
                    s = anorm;
                }
                if a[at(l, l - 1)].abs() + s == s {
                    a[at(l, l - 1)] = 0.0;
                    break;
                }
                l -= 1;
            }
            x = a[at(nn, nn)];
            if l == nn {
                wr[nn] = x + t;
                wi[nn] = 0.0;
                nn -= 1;
            } else {
                y = a[at(nn - 1, nn - 1)];
                ww = a[at(nn, nn - 1)] * a[at(nn - 1, nn)];
                if l == nn - 1 {
                    p = 0.5 * (y - x);
                    q = p * p + ww;
                    z = q.abs().sqrt();
                    x += t;
                    if q >= 0.0 {
                        z = p + sign(z, p);
                        wr[nn - 1] = x + z;
                        wr[nn] = x + z;
                        if z != 0.0 {
                            wr[nn] = x - ww / z;
                        }
                        wi[nn - 1] = 0.0;
                        wi[nn] = 0.0;
                    } else {
                        wr[nn - 1] = x + p;
                        wr[nn] = x + p;
                        wi[nn - 1] = -z;
                        wi[nn] = z;
                    }
                    nn -= 2;
                } else {
                    if its == 30 {
                        return None;
                    }
                    if its == 10 || its == 20 {
                        // exceptional shift
                        t += x;
                        for i in 1..=nn {
                            a[at(i, i)] -= x;
                        }
                        s = a[at(nn, nn - 1)].abs() + a[at(nn - 1, nn - 2)].abs();
                        x = 0.75 * s;
                        y = x;
                        ww = -0.4375 * s * s;
                    }
                    its += 1;
                    let mut m = nn - 2;
                    loop {
                        z = a[at(m, m)];
                        r = x - z;
                        s = y - z;
                        p = (r * s - ww) / a[at(m + 1, m)] + a[at(m, m + 1)];
                        q = a[at(m + 1, m + 1)] - z - r - s;
                        r = a[at(m + 2, m + 1)];
                        s = p.abs() + q.abs() + r.abs();
                        p /= s;
                        q /= s;
                        r /= s;
                        if m == l {
                            break;
                        }
                        let u = a[at(m, m - 1)].abs() * (q.abs() + r.abs());
                        let v = p.abs()
                            * (a[at(m - 1, m - 1)].abs() + z.abs() + a[at(m + 1, m + 1)].abs());
                        if u + v == v {
                            break;
                        }
                        m -= 1;
                    }
                    for i in (m + 2)..=nn {
                        a[at(i, i - 2)] = 0.0;
                        if i != m + 2 {
                            a[at(i, i - 3)] = 0.0;
                        }
                    }
                    for k in m..nn {
                        if k != m {
                            p = a[at(k, k - 1)];
                            q = a[at(k + 1, k - 1)];
                            r = 0.0;
                            if k != nn - 1 {
                                r = a[at(k + 2, k - 1)];
                            }
                            x = p.abs() + q.abs() + r.abs();
                            if x != 0.0 {
                                p /= x;
                                q /= x;
                                r /= x;
                            }
                        }
                        s = sign((p * p + q * q + r * r).sqrt(), p);
                        if s != 0.0 {
                            if k == m {
                                if l != m {
                                    a[at(k, k - 1)] = -a[at(k, k - 1)];
                                }
                            } else {
                                a[at(k, k - 1)] = -s * x;
                            }
                            p += s;
                            x = p / s;
                            y = q / s;
                            z = r / s;
                            q /= p;
                            r /= p;
                            for j in k..=nn {
                                p = a[at(k, j)] + q * a[at(k + 1, j)];
                                if k != nn - 1 {
                                    p += r * a[at(k + 2, j)];
                                    a[at(k + 2, j)] -= p * z;
                                }
                                a[at(k + 1, j)] -= p * y;
                                a[at(k, j)] -= p * x;
                            }
                            let mmin = if nn < k + 3 { nn } else { k + 3 };
                            for i in l..=mmin {
                                p = x * a[at(i, k)] + y * a[at(i, k + 1)];
                                if k != nn - 1 {
                                    p += z * a[at(i, k + 2)];
                                    a[at(i, k + 2)] -= p * r;
                                }
                                a[at(i, k + 1)] -= p * q;
                                a[at(i, k)] -= p;
                            }
                        }
                    }
                }
            }
            if nn < 1 || l + 1 >= nn {
                break;
            }
        }
    }
    let out: Vec<(f64, f64)> = (1..=n).map(|i| (wr[i], wi[i])).collect();
    out.iter()
        .all(|(re, im)| re.is_finite() && im.is_finite())
        .then_some(out)
}

/// Eigenvalues of a symmetric matrix (row-major), ascending.
pub fn symmetric_eigenvalues(a: &[f64], n: usize) -> Option<Vec<f64>> {
    let m = to_faer(a, n);
    m.self_adjoint_eigenvalues(Side::Lower).ok()
}

/// Eigen-decomposition of a symmetric matrix: (ascending values, column-major vectors).
pub fn symmetric_eigen(a: &[f64], n: usize) -> Option<(Vec<f64>, Vec<Vec<f64>>)> {
    let m = to_faer(a, n);
    let e = m.self_adjoint_eigen(Side::Lower).ok()?;
    let s = e.S();
    let u = e.U();
    let values: Vec<f64> = (0..n).map(|i| s[i]).collect();
    let vectors = (0..n)
        .map(|k| (0..n).map(|i| u[(i, k)]).collect())
        .collect();
    Some((values, vectors))
}

/// Solve A x = b with faer's partial-pivoting LU (reference path for tests/benches).
pub fn faer_solve(a: &[f64], n: usize, b: &[f64]) -> Vec<f64> {
    use faer::linalg::solvers::Solve;
    let m = to_faer(a, n);
    let rhs = faer::Col::from_fn(n, |i| b[i]);
    let x = m.partial_piv_lu().solve(&rhs);
    (0..n).map(|i| x[i]).collect()
}

/// Solve A x = b for a symmetric positive definite A (row-major, copied) by
/// Cholesky; b becomes x. Returns false, leaving b unspecified, if A is not
/// positive definite.
pub fn cholesky_solve(a: &[f64], n: usize, b: &mut [f64]) -> bool {
    let mut l = a.to_vec();
    for j in 0..n {
        let mut d = l[j * n + j];
        for k in 0..j {
            d -= l[j * n + k] * l[j * n + k];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        l[j * n + j] = d;
        for i in (j + 1)..n {
            let mut s = l[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = s / d;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_lu_matches_faer() {
        let n = 7;
        let a: Vec<f64> = (0..n * n)
            .map(|k| ((k * 37 % 11) as f64 - 5.0) + if k % (n + 1) == 0 { 9.0 } else { 0.0 })
            .collect();
        let b: Vec<f64> = (0..n).map(|i| i as f64 - 2.5).collect();
        let mut lu = SmallLu::default();
        lu.factor(&a, n).unwrap();
        let mut x = b.clone();
        lu.solve_in_place(&mut x, &mut Vec::new());
        let y = faer_solve(&a, n, &b);
        for i in 0..n {
            assert!((x[i] - y[i]).abs() < 1e-12 * (1.0 + y[i].abs()));
        }
        // residual check scaled with the problem (eps * 8 * n)
        for i in 0..n {
            let r: f64 = (0..n).map(|j| a[i * n + j] * x[j]).sum::<f64>() - b[i];
            assert!(r.abs() < f64::EPSILON * 8.0 * n as f64 * 20.0);
        }
    }

    /// Deterministic uniform numbers in [-1, 1) (xorshift64).
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    fn sorted(mut v: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
        v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        v
    }

    #[test]
    fn hessenberg_qr_matches_faer_on_general_matrices() {
        // deterministic pseudo-random matrices, with complex pairs, repeated and
        // zero eigenvalues, of every size the bristle models use
        let mut rnd = uniform(0x2545f4914f6cdd1d);
        let mut cases: Vec<(usize, Vec<f64>, bool)> = Vec::new();
        for n in 1..=16 {
            for _ in 0..20 {
                cases.push((n, (0..n * n).map(|_| rnd()).collect(), false));
            }
            // a rotation block (pure complex pair) and a defective Jordan block
            let mut jordan = vec![0.0; n * n];
            for i in 0..n {
                jordan[i * n + i] = 2.0;
                if i + 1 < n {
                    jordan[i * n + i + 1] = 1.0;
                }
            }
            cases.push((n, jordan, true));
            cases.push((n, vec![0.0; n * n], false));
        }
        cases.push((2, vec![0.0, -1.0, 1.0, 0.0], false));
        for (n, a, defective) in cases {
            let ours = sorted(hessenberg_qr_eigenvalues(&a, n).expect("converges"));
            let theirs = sorted(faer_eigenvalues(&a, n).unwrap());
            let scale = a.iter().fold(1.0f64, |m, v| m.max(v.abs())) * n as f64;
            // a defective eigenvalue of multiplicity n is only determined to
            // eps^(1/n); elsewhere agreement is to round-off
            let tol = if defective {
                4.0 * f64::EPSILON.powf(1.0 / n as f64) * scale
            } else {
                1e-10 * scale
            };
            for (x, y) in ours.iter().zip(&theirs) {
                assert!(
                    (x.0 - y.0).abs() <= tol && (x.1 - y.1).abs() <= tol,
                    "n = {n}: {ours:?} vs faer {theirs:?}"
                );
            }
            // the trace is the sum of the eigenvalues
            let trace: f64 = (0..n).map(|i| a[i * n + i]).sum();
            let sum: f64 = ours.iter().map(|e| e.0).sum();
            assert!(
                (trace - sum).abs() <= 1e-10 * scale,
                "trace {trace} vs {sum}"
            );
        }
    }

    #[test]
    fn structured_solve_matches_dense_lu_with_or_without_fallback() {
        let mut rnd = uniform(0x9e3779b97f4a7c15);
        let mut lu = StructuredLu::default();
        let mut dense = SmallLu::default();
        let mut fallbacks = 0;
        for case in 0..400usize {
            let n = 1 + case % 12;
            let k = case % 3;
            let rank = (case / 3) % 2 + 2 * k;
            let dim = n + k;
            let mut diag: Vec<f64> = (0..n).map(|_| 2.0 * rnd()).collect();
            let off: Vec<f64> = (0..n.saturating_sub(1)).map(|_| rnd()).collect();
            if case % 5 == 0 && n > 1 {
                // A exactly singular (the sum of its rows and columns cancels) while
                // the bordered J is not: the structured path must hand over
                diag.fill(0.0);
                diag[0] = -off[0];
                for i in 1..n {
                    diag[i] = -off[i - 1] - if i + 1 < n { off[i] } else { 0.0 };
                }
            }
            let mut u: Vec<f64> = (0..dim * rank).map(|_| rnd()).collect();
            let mut v: Vec<f64> = (0..dim * rank).map(|_| rnd()).collect();
            // the extra block of U V^T is -I_k, as the equilibrium systems build it
            for c in 0..rank {
                for i in n..dim {
                    u[c * dim + i] = 0.0;
                    v[c * dim + i] = 0.0;
                }
            }
            for q in 0..k {
                let (c1, c2) = (rank - 2 * k + 2 * q, rank - 2 * k + 2 * q + 1);
                for i in 0..n {
                    u[c2 * dim + i] = 0.0;
                }
                v[c1 * dim + n + q] = 1.0;
                u[c2 * dim + n + q] = 1.0;
                v[c2 * dim + n + q] = -1.0;
            }
            let j = StructuredJacobian {
                n,
                dim,
                rank,
                diag,
                off,
                u,
                v,
            };
            let mut a = vec![0.0; dim * dim];
            j.to_dense(&mut a);
            if dense.factor(&a, dim).is_err() {
                continue;
            }
            lu.factor(&j).unwrap();
            assert_eq!(lu.det_sign(), dense.det_sign(), "case {case}");
            let b: Vec<f64> = (0..dim).map(|_| rnd()).collect();
            let mut x = b.clone();
            let before = lu.dense_solves;
            lu.solve_in_place(&j, &mut x);
            fallbacks += lu.dense_solves - before;
            let mut y = b.clone();
            dense.solve_in_place(&mut y, &mut Vec::new());
            let scale = y.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for i in 0..dim {
                assert!(
                    (x[i] - y[i]).abs() <= 1e-8 * scale,
                    "case {case}: {x:?} vs {y:?}"
                );
            }
        }
        // the singular-A cases went through the dense fallback, the rest did not
        assert!((40..=120).contains(&fallbacks), "{fallbacks} fallbacks");
    }

    #[test]
    fn det_sign_of_permutation() {
        let a = [0.0, 1.0, 1.0, 0.0];
        let mut lu = SmallLu::default();
        lu.factor(&a, 2).unwrap();
        assert_eq!(lu.det_sign(), -1.0);
    }
}
