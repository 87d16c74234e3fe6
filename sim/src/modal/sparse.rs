//! Sparse symmetric matrices from element triplets, and the removal of clamped DOFs.
//! The slice `dot` and `norm` below are n-vector helpers of the Lanczos iteration (plain
//! loops over `&[f64]`, kept as they are: they are not 3-D kinematics, and faer's
//! column types would add conversions for two one-line sums).

use super::ModalError;
use faer::sparse::{SparseColMat, Triplet};
use faer::Mat;

/// Element contributions `(row, col, value)`; duplicates are summed on assembly.
pub(crate) type Triplets = Vec<(usize, usize, f64)>;

/// A square sparse matrix in compressed sparse column form (faer), both triangles
/// stored. Built by `SparseMat::from_triplets`.
#[derive(Clone, Debug)]
pub struct SparseMat {
    inner: SparseColMat<usize, f64>,
}

impl SparseMat {
    /// Assembles an `n x n` matrix from triplets, summing duplicates.
    pub(crate) fn from_triplets(
        n: usize,
        triplets: &[(usize, usize, f64)],
    ) -> Result<Self, ModalError> {
        let mut sorted: Vec<(usize, usize, f64)> = triplets.to_vec();
        if let Some(&(r, c, _)) = sorted.iter().find(|&&(r, c, _)| r >= n || c >= n) {
            return Err(ModalError::IndexOutOfRange { row: r, col: c, n });
        }
        if let Some(&(r, c, _)) = sorted.iter().find(|t| !t.2.is_finite()) {
            return Err(ModalError::NonFinite { row: r, col: c });
        }
        sorted.sort_unstable_by_key(|&(r, c, _)| (c, r));
        let mut merged: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(sorted.len());
        for (r, c, v) in sorted {
            match merged.last_mut() {
                Some(t) if t.row == r && t.col == c => t.val += v,
                _ => merged.push(Triplet::new(r, c, v)),
            }
        }
        let inner = SparseColMat::try_new_from_triplets(n, n, &merged)
            .map_err(|_| ModalError::OutOfMemory)?;
        Ok(SparseMat { inner })
    }

    /// Number of rows (= columns).
    pub(crate) fn n(&self) -> usize {
        self.inner.nrows()
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.inner.val().len()
    }

    /// The faer matrix.
    pub(crate) fn as_faer(&self) -> &SparseColMat<usize, f64> {
        &self.inner
    }

    /// `y = A x`.
    pub(crate) fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.n()];
        let sym = self.inner.symbolic();
        let (col_ptr, row_idx, val) = (sym.col_ptr(), sym.row_idx(), self.inner.val());
        for (j, &xj) in x.iter().enumerate() {
            for p in col_ptr[j]..col_ptr[j + 1] {
                y[row_idx[p]] += val[p] * xj;
            }
        }
        y
    }

    /// Infinity norm (max absolute row sum).
    pub(crate) fn norm_inf(&self) -> f64 {
        let mut rows = vec![0.0f64; self.n()];
        for (r, _, v) in self.triplets() {
            rows[r] += v.abs();
        }
        rows.into_iter().fold(0.0, f64::max)
    }

    /// `x^T A y`.
    pub(crate) fn inner(&self, x: &[f64], y: &[f64]) -> f64 {
        dot(x, &self.mul_vec(y))
    }

    /// Entries as triplets (sorted by column, then row).
    pub(crate) fn triplets(&self) -> Triplets {
        let sym = self.inner.symbolic();
        let (col_ptr, row_idx, val) = (sym.col_ptr(), sym.row_idx(), self.inner.val());
        let mut out = Vec::with_capacity(val.len());
        for j in 0..self.n() {
            for p in col_ptr[j]..col_ptr[j + 1] {
                out.push((row_idx[p], j, val[p]));
            }
        }
        out
    }

    /// `a A + b B` (same size).
    pub(crate) fn lin_comb(
        &self,
        a: f64,
        other: &SparseMat,
        b: f64,
    ) -> Result<SparseMat, ModalError> {
        let mut t: Triplets = self
            .triplets()
            .into_iter()
            .map(|(r, c, v)| (r, c, a * v))
            .collect();
        t.extend(other.triplets().into_iter().map(|(r, c, v)| (r, c, b * v)));
        SparseMat::from_triplets(self.n(), &t)
    }

    /// Dense copy, for small checks.
    pub fn to_dense(&self) -> Mat<f64> {
        let mut d = Mat::zeros(self.n(), self.n());
        for (r, c, v) in self.triplets() {
            d[(r, c)] += v;
        }
        d
    }
}

/// Euclidean dot product.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Euclidean norm.
pub(crate) fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// Map between all DOFs (2 or 3 per node, node-major) and the free (unclamped) ones.
#[derive(Clone, Debug, PartialEq)]
pub struct FreeDofs {
    /// For each free DOF, its index among all DOFs.
    pub free_to_full: Vec<usize>,
    /// For each DOF, its free index, or `None` if clamped.
    pub full_to_free: Vec<Option<usize>>,
}

impl FreeDofs {
    /// From a per-DOF clamped flag.
    pub(crate) fn new(clamped_dof: &[bool]) -> Self {
        let mut free_to_full = Vec::new();
        let full_to_free = clamped_dof
            .iter()
            .enumerate()
            .map(|(i, &c)| {
                if c {
                    None
                } else {
                    free_to_full.push(i);
                    Some(free_to_full.len() - 1)
                }
            })
            .collect();
        FreeDofs {
            free_to_full,
            full_to_free,
        }
    }

    /// From per-node clamped flags, `dofs_per_node` DOFs per node (all clamped together).
    pub(crate) fn from_nodes(clamped_node: &[bool], dofs_per_node: usize) -> Self {
        let per_dof: Vec<bool> = clamped_node
            .iter()
            .flat_map(|&c| std::iter::repeat_n(c, dofs_per_node))
            .collect();
        FreeDofs::new(&per_dof)
    }

    /// Number of free DOFs.
    pub(crate) fn n_free(&self) -> usize {
        self.free_to_full.len()
    }

    /// A free-DOF vector expanded to all DOFs, zeros at clamped ones.
    pub fn expand(&self, free: &[f64]) -> Vec<f64> {
        let mut full = vec![0.0; self.full_to_free.len()];
        for (&i, &v) in self.free_to_full.iter().zip(free) {
            full[i] = v;
        }
        full
    }

    /// Keeps the triplets whose row and column are free, renumbered, and assembles them.
    pub(crate) fn reduce(&self, triplets: &[(usize, usize, f64)]) -> Result<SparseMat, ModalError> {
        let n_full = self.full_to_free.len();
        let mut t = Vec::with_capacity(triplets.len());
        for &(r, c, v) in triplets {
            if r >= n_full || c >= n_full {
                return Err(ModalError::IndexOutOfRange {
                    row: r,
                    col: c,
                    n: n_full,
                });
            }
            if let (Some(fr), Some(fc)) = (self.full_to_free[r], self.full_to_free[c]) {
                t.push((fr, fc, v));
            }
        }
        SparseMat::from_triplets(self.n_free(), &t)
    }
}
