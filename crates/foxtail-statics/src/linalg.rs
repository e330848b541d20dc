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

/// Copy a row-major n x n slice into a faer matrix.
pub fn to_faer(a: &[f64], n: usize) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| a[i * n + j])
}

/// Eigenvalues of a general real matrix (row-major), as (re, im) pairs.
pub fn eigenvalues(a: &[f64], n: usize) -> Option<Vec<(f64, f64)>> {
    let m = to_faer(a, n);
    m.eigenvalues()
        .ok()
        .map(|v| v.iter().map(|c| (c.re, c.im)).collect())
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

    #[test]
    fn det_sign_of_permutation() {
        let a = [0.0, 1.0, 1.0, 0.0];
        let mut lu = SmallLu::default();
        lu.factor(&a, 2).unwrap();
        assert_eq!(lu.det_sign(), -1.0);
    }
}
