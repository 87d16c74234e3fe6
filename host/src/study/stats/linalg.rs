//! Small dense symmetric linear algebra (p x p, p = number of coefficients) on faer:
//! a Jacobi-scaled Cholesky inverse and a diagonally pivoted Cholesky rank test.
//! Matrices are row-major `Vec<f64>` of length p * p at this module's boundary.
//!
//! The rank test ([`pivoted_cholesky`]) keeps its own loop: faer's pivoted LLT
//! (`linalg::cholesky::llt_pivoting`) stops at its own numerical-rank tolerance,
//! n eps max|a_ii|, whereas the collinearity rule needs SPSS's tolerance criterion,
//! stopping when a column's 1 - R^2 on the columns taken falls to
//! [`super::COLLINEARITY_TOL`] (1e-10, six orders above faer's).

use faer::linalg::solvers::DenseSolveCore;
use faer::{Col, Mat, Side};

/// Inverse of a symmetric positive-definite matrix `a` (p x p), or `None` when it is
/// not numerically positive definite.
///
/// The matrix is first scaled to unit diagonal, S = D A D with D = diag(a_ii^-1/2)
/// (Jacobi scaling, so that predictors in minutes/day and a 0/1 constant are treated
/// alike), then S = L L^T (faer's Cholesky) and A^-1 = D S^-1 D. A pivot L_jj^2 of S
/// at or below `rel_tol` (it equals 1 - R^2 of that column on the previous ones, in
/// the metric of S) counts as singular.
pub(crate) fn spd_inverse(a: &[f64], p: usize, rel_tol: f64) -> Option<Vec<f64>> {
    let mut d = vec![0.0; p];
    for i in 0..p {
        let v = a[i * p + i];
        if v.is_nan() || v <= 0.0 || !v.is_finite() {
            return None;
        }
        d[i] = 1.0 / v.sqrt();
    }
    let s = Mat::from_fn(p, p, |i, j| a[i * p + j] * d[i] * d[j]);
    let llt = s.llt(Side::Lower).ok()?;
    let l = llt.L();
    if (0..p).any(|j| {
        let pivot = l[(j, j)] * l[(j, j)];
        pivot.is_nan() || pivot <= rel_tol
    }) {
        return None;
    }
    let s_inv = llt.inverse();
    let mut inv = vec![0.0; p * p];
    for i in 0..p {
        for j in 0..p {
            inv[i * p + j] = s_inv[(i, j)] * d[i] * d[j];
        }
    }
    if inv.iter().all(|v| v.is_finite()) {
        Some(inv)
    } else {
        None
    }
}

/// `a` (p x p) times `v`.
pub(crate) fn mat_vec(a: &[f64], p: usize, v: &[f64]) -> Vec<f64> {
    let a = Mat::from_fn(p, p, |i, j| a[i * p + j]);
    let v = Col::from_fn(p, |i| v[i]);
    let av = &a * &v;
    (0..p).map(|i| av[i]).collect()
}

/// Result of [`pivoted_cholesky`].
pub(crate) struct Pivoted {
    /// Columns accepted, in pivot order (the first `rank` of the permutation).
    pub accepted: Vec<usize>,
    /// Columns whose residual diagonal fell below the tolerance: each is (within
    /// tolerance) a linear combination of the accepted ones.
    pub rejected: Vec<usize>,
}

/// Diagonally pivoted Cholesky factorization of a symmetric positive semi-definite
/// matrix `c` with unit diagonal (a correlation matrix), as a rank test.
///
/// At each step the remaining column with the largest residual diagonal is taken
/// (Higham 2002, "Accuracy and Stability of Numerical Algorithms", sec. 10.3,
/// Cholesky with complete pivoting); the residual diagonal of a column is 1 - R^2 of
/// its regression on the columns already taken. The factorization stops when the
/// largest residual is <= `tol`; the remaining columns are rejected.
pub(crate) fn pivoted_cholesky(c: &[f64], p: usize, tol: f64) -> Pivoted {
    let mut a = c.to_vec();
    let mut perm: Vec<usize> = (0..p).collect();
    let mut rank = 0;
    for k in 0..p {
        // pivot: largest remaining diagonal
        let (mut best, mut best_v) = (k, f64::NEG_INFINITY);
        for i in k..p {
            let v = a[perm[i] * p + perm[i]];
            if v > best_v {
                best = i;
                best_v = v;
            }
        }
        if best_v.is_nan() || best_v <= tol {
            break;
        }
        perm.swap(k, best);
        let pk = perm[k];
        let lkk = best_v.sqrt();
        // Schur complement update of the remaining block (outer-product form).
        let col: Vec<f64> = (k + 1..p).map(|i| a[perm[i] * p + pk] / lkk).collect();
        for (ii, i) in (k + 1..p).enumerate() {
            for (jj, j) in (k + 1..p).enumerate() {
                a[perm[i] * p + perm[j]] -= col[ii] * col[jj];
            }
        }
        rank += 1;
    }
    Pivoted {
        accepted: perm[..rank].to_vec(),
        rejected: perm[rank..].to_vec(),
    }
}

/// Least-squares coefficients of column `j` on the columns `on` in the Gram (here:
/// correlation) matrix `c`: solves C[on, on] beta = C[on, j]. Returns beta and
/// 1 - R^2 = C[j, j] - C[j, on] beta. `None` if C[on, on] is singular.
pub(crate) fn regress_in_gram(
    c: &[f64],
    p: usize,
    on: &[usize],
    j: usize,
) -> Option<(Vec<f64>, f64)> {
    let q = on.len();
    let mut sub = vec![0.0; q * q];
    for (a, &ia) in on.iter().enumerate() {
        for (b, &ib) in on.iter().enumerate() {
            sub[a * q + b] = c[ia * p + ib];
        }
    }
    let rhs: Vec<f64> = on.iter().map(|&i| c[i * p + j]).collect();
    let inv = spd_inverse(&sub, q, 1e-14)?;
    let beta = mat_vec(&inv, q, &rhs);
    let explained: f64 = beta.iter().zip(&rhs).map(|(b, r)| b * r).sum();
    Some((beta, c[j * p + j] - explained))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_of_a_known_matrix() {
        // [[4, 2], [2, 3]]^-1 = [[3, -2], [-2, 4]] / 8
        let inv = spd_inverse(&[4.0, 2.0, 2.0, 3.0], 2, 1e-14).unwrap();
        let want = [0.375, -0.25, -0.25, 0.5];
        for (a, b) in inv.iter().zip(want) {
            assert!((a - b).abs() < 1e-15);
        }
        // badly scaled but well conditioned
        let a = [1e8, 1e3, 1e3, 1.0];
        let inv = spd_inverse(&a, 2, 1e-14).unwrap();
        let prod = [
            a[0] * inv[0] + a[1] * inv[2],
            a[0] * inv[1] + a[1] * inv[3],
            a[2] * inv[0] + a[3] * inv[2],
            a[2] * inv[1] + a[3] * inv[3],
        ];
        for (x, y) in prod.iter().zip([1.0, 0.0, 0.0, 1.0]) {
            assert!((x - y).abs() < 1e-10, "{prod:?}");
        }
        assert!(spd_inverse(&[1.0, 1.0, 1.0, 1.0], 2, 1e-14).is_none());
        assert!(spd_inverse(&[0.0], 1, 1e-14).is_none());
    }

    #[test]
    fn pivoted_rank() {
        // x3 = x1 + x2 in correlation form: x1, x2 uncorrelated, unit variance.
        let s = 0.5f64.sqrt();
        let c = [1.0, 0.0, s, 0.0, 1.0, s, s, s, 1.0];
        let piv = pivoted_cholesky(&c, 3, 1e-10);
        assert_eq!(piv.accepted.len(), 2);
        assert_eq!(piv.rejected.len(), 1);
        let j = piv.rejected[0];
        let (beta, resid) = regress_in_gram(&c, 3, &piv.accepted, j).unwrap();
        assert!(resid.abs() < 1e-12);
        assert!(beta.iter().all(|b| b.abs() > 0.1));
        let id = [1.0, 0.0, 0.0, 1.0];
        assert_eq!(pivoted_cholesky(&id, 2, 1e-10).rejected.len(), 0);
    }
}
