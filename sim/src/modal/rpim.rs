//! Radial Point Interpolation Method (RPIM) for linear elastodynamics (free vibration).
//!
//! Discretisation used by the thesis (Santos 2019, with Belinha; REFERENCE section 7):
//!
//! * influence domain ("support") of a point `x` = the `n` nodes nearest to `x`
//!   (16 in 2D, 27 in 3D), ties broken by node index;
//! * multiquadric RBF `R(r) = (r^2 + (c d_c)^2)^p` with `c = 1.42`, `p = 1.03`
//!   (Wang & Liu 2002, Int J Numer Meth Eng 54:1623-1648; Liu 2009, "Meshfree Methods:
//!   Moving Beyond the Finite Element Method", 2nd ed., CRC, ch. 3), `c` dimensionless;
//! * polynomial augmentation: constant ("RPIM 1", thesis default), linear or quadratic;
//! * background integration: 3x3 Gauss points per background quadrilateral (2D, plane
//!   strain) or one point per tetrahedron at its centroid with weight = volume (3D);
//! * `K = sum_q w_q B^T D B`, consistent `M = sum_q w_q rho Phi^T Phi`.
//!
//! **Local nodal spacing `d_c`.** For a support `S` (a set of nodes) we use the mean,
//! over the nodes of `S`, of the distance to the nearest *other* node of `S`. On a regular
//! grid of spacing `h` this is exactly `h`. It depends on the support only (not on the
//! evaluation point), so with the support fixed the moment matrix `G` is constant and
//! `d phi = G^-1 d[r; p]` is the exact gradient. (Liu's `d_c = D_s / (sqrt(n_D) - 1)` uses
//! the size of the support domain instead; both coincide with `h` on a regular grid up to
//! boundary effects.)
//!
//! All interpolation work is done in the dimensionless local coordinates
//! `xi = (y - x) / d_c`, which leaves the shape functions unchanged (they are invariant
//! under translation, under rescaling of the RBF block and under a change of polynomial
//! basis of the same span) and makes the condition number of `G` scale-free.
//!
//! The RPIM shape functions interpolate (`phi_i(x_j) = delta_ij`), so clamped nodes are
//! removed exactly as in FEM. They are discontinuous where the support changes, so RPIM
//! is non-conforming; with a linear (or quadratic) polynomial basis the shape functions
//! reproduce linear fields exactly and pass the patch test; with the constant basis only
//! constants are reproduced exactly (linear fields to within the RBF interpolation error).
//!
//! The moment matrix is factored by faer's partial-pivoting LU; the 1-norm condition
//! estimate (Hager/Higham, LAPACK's `dlacon` strategy) runs on its solves.

// Index loops over small fixed-size arrays read more clearly than iterator chains here.
#![allow(clippy::needless_range_loop)]

use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::{MatMut, MatRef};
use rayon::prelude::*;
use std::fmt;

/// Polynomial terms appended to the RBF basis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolyBasis {
    /// `1` ("RPIM 1", the thesis default).
    Constant,
    /// `1, x, y[, z]` ("RPIM 2").
    Linear,
    /// `1, x, y[, z], x^2, xy, ...` ("RPIM 3").
    Quadratic,
}

impl PolyBasis {
    /// Number of polynomial terms in `dim` dimensions.
    pub(crate) fn n_terms(self, dim: usize) -> usize {
        match self {
            PolyBasis::Constant => 1,
            PolyBasis::Linear => 1 + dim,
            PolyBasis::Quadratic => 1 + dim + dim * (dim + 1) / 2,
        }
    }
}

/// RPIM parameters. `Default` gives the thesis values.
#[derive(Clone, Debug, PartialEq)]
pub struct RpimParams {
    /// Dimensionless multiquadric shape parameter (multiple of the local nodal spacing
    /// `d_c`): `R(r) = (r^2 + (c d_c)^2)^p`. Thesis / Wang & Liu (2002): 1.42.
    pub c: f64,
    /// Multiquadric exponent. Thesis / Wang & Liu (2002): 1.03. `p = 1` exactly makes the
    /// RBF matrix rank-deficient (rank <= dim + 2) and is rejected as ill-conditioned.
    pub p: f64,
    /// Nodes per influence domain in 2D (thesis: 16).
    pub n_support_2d: usize,
    /// Nodes per influence domain in 3D (thesis: 27).
    pub n_support_3d: usize,
    /// Polynomial augmentation (thesis: constant, "RPIM 1").
    pub basis: PolyBasis,
    /// Largest accepted 1-norm condition estimate of the moment matrix `G` (default 1e14).
    pub max_condition: f64,
}

impl Default for RpimParams {
    fn default() -> Self {
        RpimParams {
            c: 1.42,
            p: 1.03,
            n_support_2d: 16,
            n_support_3d: 27,
            basis: PolyBasis::Constant,
            max_condition: 1e14,
        }
    }
}

impl RpimParams {
    /// Support size for a `dim`-dimensional problem (`dim <= 2`: 2D value, else 3D).
    pub(crate) fn n_support(&self, dim: usize) -> usize {
        if dim <= 2 {
            self.n_support_2d
        } else {
            self.n_support_3d
        }
    }
}

/// Errors of the RPIM shape functions and assembly.
#[derive(Clone, Debug, PartialEq)]
pub enum RpimError {
    /// The moment matrix `G` at `point` is singular or its 1-norm condition estimate
    /// exceeds `RpimParams::max_condition` (`condition` is `inf` for an exactly zero pivot).
    IllConditioned {
        /// The point's coordinates (2 or 3), m.
        point: Vec<f64>,
        /// The 1-norm condition estimate of `G` (`inf` for an exactly zero pivot).
        condition: f64,
    },
    /// Two support nodes of `point` coincide.
    DuplicateNodes {
        /// The point's coordinates (2 or 3), m.
        point: Vec<f64>,
        /// The two coinciding nodes' indices, smaller first.
        nodes: [usize; 2],
    },
    /// The multiquadric parameters are not finite, or `c < 0`.
    InvalidRbf {
        /// The shape parameter (dimensionless).
        c: f64,
        /// The exponent.
        p: f64,
    },
    /// Fewer support nodes than the polynomial basis needs.
    TooFewSupportNodes {
        /// The support nodes available.
        available: usize,
        /// The basis.
        basis: PolyBasis,
        /// The space dimension.
        dim: usize,
        /// The basis' number of terms: the support needs more nodes than this.
        n_terms: usize,
    },
    /// A node's coordinates are not finite.
    NonFiniteNode {
        /// The node's index.
        node: usize,
    },
    /// The cell-material list and the cells differ in length.
    CellMaterialCount {
        /// How many cells there are.
        n_cells: usize,
        /// How many cell materials were given.
        n_cell_materials: usize,
    },
    /// A material is unphysical.
    InvalidMaterial {
        /// The material's index.
        index: usize,
        /// Young's modulus, Pa.
        youngs_pa: f64,
        /// Poisson's ratio.
        poisson: f64,
        /// Density, kg/m^3.
        density_kg_m3: f64,
    },
    /// A cell's material index is out of range.
    UnknownMaterial {
        /// The cell's index.
        cell: usize,
        /// Its material index.
        material: usize,
        /// How many materials were given.
        n_materials: usize,
    },
    /// A background cell (quadrilateral in 2D, tetrahedron in 3D) references a node
    /// that does not exist.
    MissingNode {
        /// The space dimension, 2 or 3.
        dim: usize,
        /// The cell's index.
        cell: usize,
        /// The node it references.
        node: usize,
        /// How many nodes there are.
        n_nodes: usize,
    },
    /// A background quadrilateral is degenerate or folded (its Jacobian is zero,
    /// non-finite or changes sign).
    FoldedCell {
        /// The cell's index.
        cell: usize,
        /// The Jacobian determinant at the offending Gauss point, m^2.
        det_j: f64,
    },
    /// A background tetrahedron has zero or non-finite volume.
    FlatTetrahedron {
        /// The tetrahedron's index.
        tet: usize,
    },
}

impl fmt::Display for RpimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RpimError::IllConditioned { point, condition } => write!(
                f,
                "RPIM moment matrix is ill-conditioned at point {point:?}: 1-norm condition \
                 estimate {condition:.3e}; increase the shape parameter c, use an exponent p \
                 away from an integer (p = 1 makes the multiquadric matrix singular), add \
                 nodes or a different polynomial basis, or check for duplicate or collinear \
                 nodes"
            ),
            RpimError::DuplicateNodes { point, nodes } => write!(
                f,
                "RPIM support of point {point:?} contains duplicate nodes {} and {} (zero \
                 distance); merge or remove duplicate nodes",
                nodes[0], nodes[1]
            ),
            RpimError::InvalidRbf { c, p } => write!(
                f,
                "RPIM: invalid input: RBF parameters c = {c}, p = {p} (need finite c >= 0 and \
                 finite p)"
            ),
            RpimError::TooFewSupportNodes {
                available,
                basis,
                dim,
                n_terms,
            } => write!(
                f,
                "RPIM: invalid input: {available} support nodes available but the {basis:?} \
                 basis in {dim}D needs more than {n_terms}"
            ),
            RpimError::NonFiniteNode { node } => {
                write!(
                    f,
                    "RPIM: invalid input: node {node} has non-finite coordinates"
                )
            }
            RpimError::CellMaterialCount {
                n_cells,
                n_cell_materials,
            } => write!(
                f,
                "RPIM: invalid input: {n_cells} cells but {n_cell_materials} cell materials"
            ),
            RpimError::InvalidMaterial {
                index,
                youngs_pa,
                poisson,
                density_kg_m3,
            } => write!(
                f,
                "RPIM: invalid input: material {index}: E = {youngs_pa}, nu = {poisson}, rho = \
                 {density_kg_m3} (need E > 0, -1 < nu < 0.5, rho > 0)"
            ),
            RpimError::UnknownMaterial {
                cell,
                material,
                n_materials,
            } => write!(
                f,
                "RPIM: invalid input: cell {cell} has material {material} but only \
                 {n_materials} materials"
            ),
            RpimError::MissingNode {
                dim,
                cell,
                node,
                n_nodes,
            } => {
                let what = if *dim == 2 { "cell" } else { "tetrahedron" };
                write!(
                    f,
                    "RPIM: invalid input: {what} {cell} references node {node} (only {n_nodes} \
                     nodes)"
                )
            }
            RpimError::FoldedCell { cell, det_j } => write!(
                f,
                "RPIM: invalid input: background cell {cell} is degenerate or folded (det J = \
                 {det_j:e})"
            ),
            RpimError::FlatTetrahedron { tet } => write!(
                f,
                "RPIM: invalid input: tetrahedron {tet} has zero or non-finite volume"
            ),
        }
    }
}

impl std::error::Error for RpimError {}

/// K or M as triplets `(row dof, column dof, value)`; `dof = dim * node + component`.
/// Entries with the same `(row, col)` appear at most once.
pub(crate) type Triplets = Vec<(usize, usize, f64)>;

// ---------------------------------------------------------------------------------------
// Nearest-neighbour search on a uniform bucket grid
// ---------------------------------------------------------------------------------------

/// Uniform bucket grid over the nodes for k-nearest-neighbour queries.
#[derive(Clone, Debug)]
pub(crate) struct NodeGrid<'a, const D: usize> {
    nodes: &'a [[f64; D]],
    lo: [f64; D],
    h: f64,
    dims: [usize; D],
    cell_start: Vec<usize>,
    cell_nodes: Vec<usize>,
}

impl<'a, const D: usize> NodeGrid<'a, D> {
    /// Builds the grid (about two nodes per bucket).
    pub(crate) fn new(nodes: &'a [[f64; D]]) -> Self {
        let mut lo = [0.0; D];
        let mut hi = [0.0; D];
        if let Some(first) = nodes.first() {
            lo = *first;
            hi = *first;
        }
        for x in nodes {
            for k in 0..D {
                lo[k] = lo[k].min(x[k]);
                hi[k] = hi[k].max(x[k]);
            }
        }
        let max_ext = (0..D).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        let n = nodes.len().max(1);
        let mut h = if max_ext > 0.0 {
            let floor = max_ext * 1e-3;
            let vol: f64 = (0..D).map(|k| (hi[k] - lo[k]).max(floor)).product();
            (2.0 * vol / n as f64).powf(1.0 / D as f64)
        } else {
            1.0
        };
        let mut dims = [1usize; D];
        loop {
            let mut total = 1usize;
            for k in 0..D {
                dims[k] = ((hi[k] - lo[k]) / h).floor() as usize + 1;
                total = total.saturating_mul(dims[k]);
            }
            if total <= 4 * n + 16 {
                break;
            }
            h *= 1.5;
        }
        let mut grid = NodeGrid {
            nodes,
            lo,
            h,
            dims,
            cell_start: Vec::new(),
            cell_nodes: Vec::new(),
        };
        let ncell: usize = dims.iter().product();
        let mut count = vec![0usize; ncell + 1];
        let cells: Vec<usize> = nodes
            .iter()
            .map(|x| grid.linear(&grid.cell_of(x)))
            .collect();
        for &c in &cells {
            count[c + 1] += 1;
        }
        for i in 0..ncell {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut cell_nodes = vec![0usize; nodes.len()];
        for (i, &c) in cells.iter().enumerate() {
            cell_nodes[fill[c]] = i;
            fill[c] += 1;
        }
        grid.cell_start = count;
        grid.cell_nodes = cell_nodes;
        grid
    }

    fn cell_of(&self, x: &[f64; D]) -> [usize; D] {
        let mut c = [0usize; D];
        for k in 0..D {
            let t = ((x[k] - self.lo[k]) / self.h).floor();
            c[k] = if t.is_nan() || t < 0.0 {
                0
            } else {
                (t as usize).min(self.dims[k] - 1)
            };
        }
        c
    }

    fn linear(&self, c: &[usize; D]) -> usize {
        let mut idx = 0;
        for k in (0..D).rev() {
            idx = idx * self.dims[k] + c[k];
        }
        idx
    }

    /// All nodes within `radius` of `x` as `(squared distance, node)`, sorted by
    /// distance and then by node index. `out` is cleared first.
    pub(crate) fn within(&self, x: &[f64; D], radius: f64, out: &mut Vec<(f64, usize)>) {
        out.clear();
        if self.nodes.is_empty() || radius.is_nan() || radius < 0.0 {
            return;
        }
        let r2 = radius * radius;
        let mut lo = [0usize; D];
        let mut hi = [0usize; D];
        for k in 0..D {
            let a = ((x[k] - radius - self.lo[k]) / self.h).floor();
            let b = ((x[k] + radius - self.lo[k]) / self.h).floor();
            lo[k] = if a.is_nan() || a < 0.0 {
                0
            } else {
                (a as usize).min(self.dims[k] - 1)
            };
            hi[k] = if b.is_nan() || b < 0.0 {
                0
            } else {
                (b as usize).min(self.dims[k] - 1)
            };
        }
        let mut c = lo;
        'cells: loop {
            let li = self.linear(&c);
            for &i in &self.cell_nodes[self.cell_start[li]..self.cell_start[li + 1]] {
                let y = &self.nodes[i];
                let d2: f64 = (0..D).map(|k| (y[k] - x[k]) * (y[k] - x[k])).sum();
                if d2 <= r2 {
                    out.push((d2, i));
                }
            }
            let mut k = 0;
            loop {
                if k == D {
                    break 'cells;
                }
                if c[k] < hi[k] {
                    c[k] += 1;
                    break;
                }
                c[k] = lo[k];
                k += 1;
            }
        }
        out.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    }

    /// The `n` nodes nearest to `x` as `(squared distance, node)`, sorted by distance and
    /// then by node index (deterministic tie-break). `out` is cleared first; fewer than
    /// `n` entries are returned only if there are fewer nodes.
    pub(crate) fn nearest(&self, x: &[f64; D], n: usize, out: &mut Vec<(f64, usize)>) {
        out.clear();
        let n = n.min(self.nodes.len());
        if n == 0 {
            return;
        }
        let c0 = self.cell_of(x);
        let order = |a: &(f64, usize), b: &(f64, usize)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        let mut r = 0usize;
        loop {
            // Visit the cells at Chebyshev distance exactly r from c0.
            let mut lo = [0usize; D];
            let mut hi = [0usize; D];
            let mut covers_all = true;
            for k in 0..D {
                lo[k] = c0[k].saturating_sub(r);
                hi[k] = (c0[k] + r).min(self.dims[k] - 1);
                if lo[k] > 0 || hi[k] < self.dims[k] - 1 {
                    covers_all = false;
                }
            }
            let mut c = lo;
            'cells: loop {
                let cheb = (0..D).map(|k| c[k].abs_diff(c0[k])).max().unwrap_or(0);
                if cheb == r {
                    let li = self.linear(&c);
                    for &i in &self.cell_nodes[self.cell_start[li]..self.cell_start[li + 1]] {
                        let y = &self.nodes[i];
                        let d2: f64 = (0..D).map(|k| (y[k] - x[k]) * (y[k] - x[k])).sum();
                        out.push((d2, i));
                    }
                }
                // odometer increment
                let mut k = 0;
                loop {
                    if k == D {
                        break 'cells;
                    }
                    if c[k] < hi[k] {
                        c[k] += 1;
                        break;
                    }
                    c[k] = lo[k];
                    k += 1;
                }
            }
            if covers_all {
                break;
            }
            if out.len() >= n {
                out.select_nth_unstable_by(n - 1, order);
                out.truncate(n);
                // Unvisited nodes are at distance >= r h from x.
                let bound = r as f64 * self.h;
                let kth = out.iter().map(|e| e.0).fold(0.0, f64::max);
                if kth < bound * bound {
                    break;
                }
            }
            r += 1;
        }
        if out.len() > n {
            out.select_nth_unstable_by(n - 1, order);
            out.truncate(n);
        }
        out.sort_unstable_by(order);
    }
}

// ---------------------------------------------------------------------------------------
// Dense LU with partial pivoting (faer) and a 1-norm condition estimate
// ---------------------------------------------------------------------------------------

/// The moment matrix's LU: faer's partial-pivoting LU of the row-major `n x n` matrix
/// put in `a`, with the Hager/Higham 1-norm condition estimate on top of its solves.
#[derive(Clone, Debug, Default)]
pub(super) struct DenseLu {
    pub(super) n: usize,
    /// The row-major `n x n` matrix to factor.
    pub(super) a: Vec<f64>,
    lu: Option<PartialPivLu<f64>>,
}

impl DenseLu {
    /// Factors the row-major `n x n` matrix held in `self.a`; `false` on a zero or
    /// non-finite pivot (a diagonal entry of U).
    pub(super) fn factor(&mut self) -> bool {
        let n = self.n;
        let lu = PartialPivLu::new(MatRef::from_row_major_slice(&self.a[..n * n], n, n));
        let pivots = lu.U().diagonal().column_vector();
        let ok = pivots.iter().all(|d| *d != 0.0 && d.is_finite());
        self.lu = Some(lu);
        ok
    }

    fn factors(&self) -> &PartialPivLu<f64> {
        self.lu.as_ref().expect("DenseLu::factor before a solve")
    }

    /// Solves `A x = b` in place.
    pub(super) fn solve(&self, b: &mut [f64]) {
        self.solve_columns(b, 1);
    }

    /// Solves `A X = B` in place for the `k` right-hand sides stored one after the
    /// other (column-major `n x k`) in `b`.
    pub(super) fn solve_columns(&self, b: &mut [f64], k: usize) {
        let n = self.n;
        self.factors()
            .solve_in_place(MatMut::from_column_major_slice_mut(&mut b[..n * k], n, k));
    }

    /// Solves `A^T x = b` in place.
    fn solve_transpose(&self, b: &mut [f64]) {
        let n = self.n;
        self.factors()
            .solve_transpose_in_place(MatMut::from_column_major_slice_mut(&mut b[..n], n, 1));
    }

    /// Hager/Higham estimate of `||A^-1||_1` (LAPACK `dlacon` strategy), using `x`, `y`
    /// as scratch of length `n`.
    pub(super) fn inv_norm1_estimate(&self, x: &mut Vec<f64>, y: &mut Vec<f64>) -> f64 {
        let n = self.n;
        let norm1 = |v: &[f64]| v.iter().map(|t| t.abs()).sum::<f64>();
        let sign = |t: f64| if t >= 0.0 { 1.0 } else { -1.0 };
        x.clear();
        x.resize(n, 1.0 / n as f64);
        self.solve(x);
        let mut est = norm1(x);
        if n > 1 {
            // xi = sign(A^-1 x); z = A^-T xi
            y.clear();
            y.extend(x.iter().map(|&t| sign(t)));
            let mut xi: Vec<f64> = y.clone();
            self.solve_transpose(y);
            let mut jlast = usize::MAX;
            for _ in 0..5 {
                let j = (0..n)
                    .max_by(|&a, &b| y[a].abs().total_cmp(&y[b].abs()).then(b.cmp(&a)))
                    .unwrap_or(0);
                if j == jlast {
                    break;
                }
                jlast = j;
                x.clear();
                x.resize(n, 0.0);
                x[j] = 1.0;
                self.solve(x);
                let old = est;
                est = norm1(x);
                let same = x.iter().zip(&xi).all(|(&t, &s)| sign(t) == s);
                if same || est <= old {
                    est = est.max(old);
                    break;
                }
                xi.clear();
                xi.extend(x.iter().map(|&t| sign(t)));
                y.clear();
                y.extend_from_slice(&xi);
                self.solve_transpose(y);
            }
            // Higham's alternative vector guards against the classic failure cases.
            x.clear();
            let mut alt = 1.0;
            for i in 0..n {
                x.push(alt * (1.0 + i as f64 / (n - 1) as f64));
                alt = -alt;
            }
            self.solve(x);
            est = est.max(2.0 * norm1(x) / (3.0 * n as f64));
        }
        est
    }
}

// ---------------------------------------------------------------------------------------
// Shape functions
// ---------------------------------------------------------------------------------------

/// RPIM shape functions at one point.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ShapeFunctions<const D: usize> {
    /// Support nodes (nearest first).
    pub nodes: Vec<usize>,
    /// `phi_i(x)` for each support node.
    pub phi: Vec<f64>,
    /// `grad phi_i(x)` for each support node.
    pub grad: Vec<[f64; D]>,
    /// Local nodal spacing `d_c` of the support (see module docs).
    pub dc: f64,
    /// 1-norm condition estimate of the moment matrix `G` (dimensionless coordinates).
    pub condition: f64,
}

/// Evaluates RPIM shape functions repeatedly without per-point allocation.
#[derive(Clone, Debug)]
pub(crate) struct ShapeEvaluator<'a, const D: usize> {
    grid: NodeGrid<'a, D>,
    params: RpimParams,
    n_support: usize,
    cand: Vec<(f64, usize)>,
    local: Vec<[f64; D]>,
    lu: DenseLu,
    rhs: Vec<f64>,
    s1: Vec<f64>,
    s2: Vec<f64>,
}

pub(super) fn poly_eval<const D: usize>(basis: PolyBasis, xi: &[f64; D], out: &mut [f64]) {
    out[0] = 1.0;
    if basis == PolyBasis::Constant {
        return;
    }
    out[1..=D].copy_from_slice(xi);
    if basis == PolyBasis::Quadratic {
        let mut t = 1 + D;
        for a in 0..D {
            for b in a..D {
                out[t] = xi[a] * xi[b];
                t += 1;
            }
        }
    }
}

impl<'a, const D: usize> ShapeEvaluator<'a, D> {
    /// Validates the parameters and builds the neighbour grid.
    pub(crate) fn new(nodes: &'a [[f64; D]], params: &RpimParams) -> Result<Self, RpimError> {
        let m = params.basis.n_terms(D);
        let n_support = params.n_support(D).min(nodes.len());
        if !(params.c.is_finite() && params.c >= 0.0 && params.p.is_finite()) {
            return Err(RpimError::InvalidRbf {
                c: params.c,
                p: params.p,
            });
        }
        if n_support < m + 1 {
            return Err(RpimError::TooFewSupportNodes {
                available: n_support,
                basis: params.basis,
                dim: D,
                n_terms: m,
            });
        }
        if let Some(i) = nodes.iter().position(|x| x.iter().any(|t| !t.is_finite())) {
            return Err(RpimError::NonFiniteNode { node: i });
        }
        Ok(ShapeEvaluator {
            grid: NodeGrid::new(nodes),
            params: params.clone(),
            n_support,
            cand: Vec::new(),
            local: Vec::new(),
            lu: DenseLu::default(),
            rhs: Vec::new(),
            s1: Vec::new(),
            s2: Vec::new(),
        })
    }

    /// Support size used.
    pub(crate) fn n_support(&self) -> usize {
        self.n_support
    }

    /// Shape functions and gradients at `x`, written into `out` (buffers reused).
    pub(crate) fn eval(
        &mut self,
        x: &[f64; D],
        out: &mut ShapeFunctions<D>,
    ) -> Result<(), RpimError> {
        let nodes = self.grid.nodes;
        let n = self.n_support;
        let basis = self.params.basis;
        let m = basis.n_terms(D);
        let (c, p) = (self.params.c, self.params.p);
        self.grid.nearest(x, n, &mut self.cand);
        out.nodes.clear();
        out.nodes.extend(self.cand.iter().map(|e| e.1));

        // Local nodal spacing: mean nearest-neighbour distance within the support.
        let mut max_d2: f64 = 0.0;
        for &(d2, _) in &self.cand {
            max_d2 = max_d2.max(d2);
        }
        let mut sum_nn = 0.0;
        for (a, &ia) in out.nodes.iter().enumerate() {
            let xa = &nodes[ia];
            let mut best = f64::INFINITY;
            for (b, &ib) in out.nodes.iter().enumerate() {
                if a != b {
                    let xb = &nodes[ib];
                    let d2: f64 = (0..D).map(|k| (xa[k] - xb[k]) * (xa[k] - xb[k])).sum();
                    if d2 < best {
                        best = d2;
                    }
                }
            }
            sum_nn += best.sqrt();
        }
        let diam = 2.0 * max_d2.sqrt();
        // Duplicate detection: zero (to round-off) distance between two support nodes.
        for a in 0..n {
            for b in a + 1..n {
                let (xa, xb) = (&nodes[out.nodes[a]], &nodes[out.nodes[b]]);
                let d2: f64 = (0..D).map(|k| (xa[k] - xb[k]) * (xa[k] - xb[k])).sum();
                if d2.sqrt() <= 1e-12 * diam || d2 == 0.0 {
                    let (i, j) = (
                        out.nodes[a].min(out.nodes[b]),
                        out.nodes[a].max(out.nodes[b]),
                    );
                    return Err(RpimError::DuplicateNodes {
                        point: x.to_vec(),
                        nodes: [i, j],
                    });
                }
            }
        }
        let dc = sum_nn / n as f64;
        out.dc = dc;

        self.local.clear();
        for &i in &out.nodes {
            let mut xi = [0.0; D];
            for k in 0..D {
                xi[k] = (nodes[i][k] - x[k]) / dc;
            }
            self.local.push(xi);
        }

        // Moment matrix G = [[R, P], [P^T, 0]] (row-major).
        let nm = n + m;
        let c2 = c * c;
        self.lu.n = nm;
        self.lu.a.clear();
        self.lu.a.resize(nm * nm, 0.0);
        let g = &mut self.lu.a;
        let mut pv = [0.0f64; 16];
        for a in 0..n {
            for b in a..n {
                let r2: f64 = (0..D)
                    .map(|k| (self.local[a][k] - self.local[b][k]).powi(2))
                    .sum();
                let v = (r2 + c2).powf(p);
                g[a * nm + b] = v;
                g[b * nm + a] = v;
            }
            poly_eval(basis, &self.local[a], &mut pv[..m]);
            for t in 0..m {
                g[a * nm + n + t] = pv[t];
                g[(n + t) * nm + a] = pv[t];
            }
        }
        let mut gnorm: f64 = 0.0;
        for j in 0..nm {
            let s: f64 = (0..nm).map(|i| g[i * nm + j].abs()).sum();
            gnorm = gnorm.max(s);
        }
        if !self.lu.factor() {
            return Err(RpimError::IllConditioned {
                point: x.to_vec(),
                condition: f64::INFINITY,
            });
        }
        let inv = self.lu.inv_norm1_estimate(&mut self.s1, &mut self.s2);
        let cond = gnorm * inv;
        out.condition = cond;
        if !cond.is_finite() || cond > self.params.max_condition {
            return Err(RpimError::IllConditioned {
                point: x.to_vec(),
                condition: if cond.is_nan() { f64::INFINITY } else { cond },
            });
        }

        // Right-hand sides at xi = 0: [r(0); p(0)] and D derivative columns.
        self.rhs.clear();
        self.rhs.resize(nm * (D + 1), 0.0);
        for a in 0..n {
            let r2: f64 = (0..D).map(|k| self.local[a][k].powi(2)).sum();
            let base = r2 + c2;
            self.rhs[a] = base.powf(p);
            let dr = -2.0 * p * base.powf(p - 1.0);
            for k in 0..D {
                self.rhs[(k + 1) * nm + a] = dr * self.local[a][k];
            }
        }
        self.rhs[n] = 1.0;
        if basis != PolyBasis::Constant {
            for k in 0..D {
                self.rhs[(k + 1) * nm + n + 1 + k] = 1.0;
            }
        }
        self.lu.solve_columns(&mut self.rhs, D + 1);
        out.phi.clear();
        out.grad.clear();
        for a in 0..n {
            out.phi.push(self.rhs[a]);
            let mut gr = [0.0; D];
            for k in 0..D {
                gr[k] = self.rhs[(k + 1) * nm + a] / dc;
            }
            out.grad.push(gr);
        }
        if out.phi.iter().any(|v| !v.is_finite())
            || out.grad.iter().any(|g| g.iter().any(|v| !v.is_finite()))
        {
            return Err(RpimError::IllConditioned {
                point: x.to_vec(),
                condition: f64::INFINITY,
            });
        }
        Ok(())
    }
}

/// Shape functions at a single point (builds a neighbour grid; for many points use
/// `ShapeEvaluator`).
pub fn shape_functions<const D: usize>(
    nodes: &[[f64; D]],
    x: &[f64; D],
    params: &RpimParams,
) -> Result<ShapeFunctions<D>, RpimError> {
    let mut ev = ShapeEvaluator::new(nodes, params)?;
    let mut out = ShapeFunctions::default();
    ev.eval(x, &mut out)?;
    Ok(out)
}

// ---------------------------------------------------------------------------------------
// Assembly
// ---------------------------------------------------------------------------------------

/// Lame parameters `(lambda, mu)` of an isotropic material (3D / plane strain).
pub(super) fn lame(e: f64, nu: f64) -> (f64, f64) {
    (
        e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
        e / (2.0 * (1.0 + nu)),
    )
}

pub(super) fn check_materials(
    cell_material: &[usize],
    n_cells: usize,
    materials: &[(f64, f64, f64)],
) -> Result<(), RpimError> {
    if cell_material.len() != n_cells {
        return Err(RpimError::CellMaterialCount {
            n_cells,
            n_cell_materials: cell_material.len(),
        });
    }
    for (i, &(e, nu, rho)) in materials.iter().enumerate() {
        let ok = e.is_finite() && e > 0.0 && nu > -1.0 && nu < 0.5 && rho.is_finite() && rho > 0.0;
        if !ok {
            return Err(RpimError::InvalidMaterial {
                index: i,
                youngs_pa: e,
                poisson: nu,
                density_kg_m3: rho,
            });
        }
    }
    if let Some((c, &m)) = cell_material
        .iter()
        .enumerate()
        .find(|(_, &m)| m >= materials.len())
    {
        return Err(RpimError::UnknownMaterial {
            cell: c,
            material: m,
            n_materials: materials.len(),
        });
    }
    Ok(())
}

/// Integration point: position, weight, material index.
type QuadPoint<const D: usize> = ([f64; D], f64, usize);

/// Assembles K and M from integration points (shared by 2D and 3D).
fn assemble_points<const D: usize>(
    nodes: &[[f64; D]],
    points: &[QuadPoint<D>],
    materials: &[(f64, f64, f64)],
    params: &RpimParams,
) -> Result<(Triplets, Triplets), RpimError> {
    let mut ev = ShapeEvaluator::new(nodes, params)?;
    let ns = ev.n_support();
    // Pass 1: shape functions of every point, stored flat (ns per point).
    let np = points.len();
    let mut sup = Vec::with_capacity(np * ns);
    let mut phi = Vec::with_capacity(np * ns);
    let mut grad = Vec::with_capacity(np * ns);
    let mut sf = ShapeFunctions::<D>::default();
    for (x, _, _) in points {
        ev.eval(x, &mut sf)?;
        sup.extend_from_slice(&sf.nodes);
        phi.extend_from_slice(&sf.phi);
        grad.extend_from_slice(&sf.grad);
    }
    let start: Vec<usize> = (0..=np).map(|q| q * ns).collect();
    let wm: Vec<(f64, usize)> = points.iter().map(|&(_, w, m)| (w, m)).collect();
    Ok(assemble_shapes(
        nodes.len(),
        &wm,
        &start,
        &sup,
        &phi,
        &grad,
        materials,
    ))
}

/// Assembles `K = sum_q w_q B_q^T D B_q` and the consistent `M = sum_q w_q rho Phi_q^T
/// Phi_q` from shape functions already evaluated at the integration points: point `q`
/// has weight and material `wm[q]` and its support nodes, values and gradients in
/// `sup`, `phi`, `grad` at `start[q]..start[q + 1]` (shared by RPIM and NNRPIM).
pub(super) fn assemble_shapes<const D: usize>(
    nn: usize,
    wm: &[(f64, usize)],
    start_q: &[usize],
    sup: &[usize],
    phi: &[f64],
    grad: &[[f64; D]],
    materials: &[(f64, f64, f64)],
) -> (Triplets, Triplets) {
    // Point of each flat support entry.
    let mut point_of = vec![0usize; sup.len()];
    for q in 0..wm.len() {
        point_of[start_q[q]..start_q[q + 1]].fill(q);
    }
    // Pass 2: node -> (point, local index) incidence in CSR form.
    let mut start = vec![0usize; nn + 1];
    for &i in sup {
        start[i + 1] += 1;
    }
    for i in 0..nn {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut inc = vec![0usize; sup.len()];
    for (flat, &i) in sup.iter().enumerate() {
        inc[fill[i]] = flat;
        fill[i] += 1;
    }
    let mat: Vec<(f64, f64, f64)> = materials
        .iter()
        .map(|&(e, nu, rho)| {
            let (l, mu) = lame(e, nu);
            (l, mu, rho)
        })
        .collect();
    // Pass 3: row by row with a sparse accumulator over column nodes; blocks of rows
    // in parallel, concatenated in row order (deterministic).
    let block = nn.div_ceil(4 * rayon::current_num_threads().max(1)).max(1);
    let parts: Vec<(Triplets, Triplets)> = (0..nn.div_ceil(block))
        .into_par_iter()
        .map(|b| {
            let rows = b * block..((b + 1) * block).min(nn);
            let mut slot = vec![usize::MAX; nn];
            let mut touched: Vec<usize> = Vec::new();
            let mut kacc: Vec<[[f64; D]; D]> = Vec::new();
            let mut macc: Vec<f64> = Vec::new();
            let mut kt = Vec::new();
            let mut mt = Vec::new();
            for i in rows {
                for &flat in &inc[start[i]..start[i + 1]] {
                    let q = point_of[flat];
                    let (w, mi) = wm[q];
                    let (lam, mu, rho) = mat[mi];
                    let ga = grad[flat];
                    let wpa = w * rho * phi[flat];
                    for b in start_q[q]..start_q[q + 1] {
                        let j = sup[b];
                        if slot[j] == usize::MAX {
                            slot[j] = touched.len();
                            touched.push(j);
                            kacc.push([[0.0; D]; D]);
                            macc.push(0.0);
                        }
                        let s = slot[j];
                        let gb = grad[b];
                        let dot: f64 = (0..D).map(|k| ga[k] * gb[k]).sum();
                        let blk = &mut kacc[s];
                        // B_a^T D B_b for isotropic D: lam a_r b_s + mu a_s b_r + mu
                        // delta_rs a.b
                        for r in 0..D {
                            for t in 0..D {
                                blk[r][t] += w * (lam * ga[r] * gb[t] + mu * ga[t] * gb[r]);
                            }
                            blk[r][r] += w * mu * dot;
                        }
                        macc[s] += wpa * phi[b];
                    }
                }
                let mut order: Vec<usize> = (0..touched.len()).collect();
                order.sort_unstable_by_key(|&s| touched[s]);
                for s in order {
                    let j = touched[s];
                    for r in 0..D {
                        for t in 0..D {
                            kt.push((D * i + r, D * j + t, kacc[s][r][t]));
                        }
                        mt.push((D * i + r, D * j + r, macc[s]));
                    }
                    slot[j] = usize::MAX;
                }
                touched.clear();
                kacc.clear();
                macc.clear();
            }
            (kt, mt)
        })
        .collect();
    let nk = parts.iter().map(|p| p.0.len()).sum();
    let nmm = parts.iter().map(|p| p.1.len()).sum();
    let (mut kt, mut mt) = (Vec::with_capacity(nk), Vec::with_capacity(nmm));
    for (k, m) in parts {
        kt.extend(k);
        mt.extend(m);
    }
    (kt, mt)
}

/// 2D plane-strain RPIM stiffness and consistent mass over all DOFs
/// (`dof = 2 * node + component`), integrated with 3x3 Gauss points per background
/// quadrilateral (`cells`, corners counter-clockwise or clockwise, bilinear map).
/// `materials[k] = (E [Pa], nu, rho)`; `cell_material[c]` indexes `materials`.
pub(crate) fn assemble_2d(
    nodes: &[[f64; 2]],
    cells: &[[usize; 4]],
    cell_material: &[usize],
    materials: &[(f64, f64, f64)],
    params: &RpimParams,
) -> Result<(Triplets, Triplets), RpimError> {
    check_materials(cell_material, cells.len(), materials)?;
    let g = (0.6f64).sqrt();
    let gp = [(-g, 5.0 / 9.0), (0.0, 8.0 / 9.0), (g, 5.0 / 9.0)];
    let mut points = Vec::with_capacity(cells.len() * 9);
    for (ci, cell) in cells.iter().enumerate() {
        if let Some(&bad) = cell.iter().find(|&&v| v >= nodes.len()) {
            return Err(RpimError::MissingNode {
                dim: 2,
                cell: ci,
                node: bad,
                n_nodes: nodes.len(),
            });
        }
        let xc = cell.map(|v| nodes[v]);
        let mut sign = 0.0;
        for &(eta, we) in &gp {
            for &(xi, wx) in &gp {
                let n = [
                    0.25 * (1.0 - xi) * (1.0 - eta),
                    0.25 * (1.0 + xi) * (1.0 - eta),
                    0.25 * (1.0 + xi) * (1.0 + eta),
                    0.25 * (1.0 - xi) * (1.0 + eta),
                ];
                let dxi = [
                    -0.25 * (1.0 - eta),
                    0.25 * (1.0 - eta),
                    0.25 * (1.0 + eta),
                    -0.25 * (1.0 + eta),
                ];
                let deta = [
                    -0.25 * (1.0 - xi),
                    -0.25 * (1.0 + xi),
                    0.25 * (1.0 + xi),
                    0.25 * (1.0 - xi),
                ];
                let mut x = [0.0; 2];
                let mut j = [[0.0; 2]; 2];
                for a in 0..4 {
                    for k in 0..2 {
                        x[k] += n[a] * xc[a][k];
                        j[0][k] += dxi[a] * xc[a][k];
                        j[1][k] += deta[a] * xc[a][k];
                    }
                }
                let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
                if det == 0.0 || !det.is_finite() || det * sign < 0.0 {
                    return Err(RpimError::FoldedCell {
                        cell: ci,
                        det_j: det,
                    });
                }
                sign = det.signum();
                points.push((x, wx * we * det.abs(), cell_material[ci]));
            }
        }
    }
    assemble_points(nodes, &points, materials, params)
}

/// 3D RPIM stiffness and consistent mass over all DOFs (`dof = 3 * node + component`),
/// integrated with one point per background tetrahedron (centroid, weight = volume).
pub(crate) fn assemble_3d(
    nodes: &[[f64; 3]],
    tets: &[[usize; 4]],
    cell_material: &[usize],
    materials: &[(f64, f64, f64)],
    params: &RpimParams,
) -> Result<(Triplets, Triplets), RpimError> {
    check_materials(cell_material, tets.len(), materials)?;
    let mut points = Vec::with_capacity(tets.len());
    for (ci, t) in tets.iter().enumerate() {
        if let Some(&bad) = t.iter().find(|&&v| v >= nodes.len()) {
            return Err(RpimError::MissingNode {
                dim: 3,
                cell: ci,
                node: bad,
                n_nodes: nodes.len(),
            });
        }
        let x = t.map(|v| nodes[v]);
        let e = |a: usize| [x[a][0] - x[0][0], x[a][1] - x[0][1], x[a][2] - x[0][2]];
        let (a, b, c) = (e(1), e(2), e(3));
        let det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0]);
        let vol = det.abs() / 6.0;
        if vol == 0.0 || !vol.is_finite() {
            return Err(RpimError::FlatTetrahedron { tet: ci });
        }
        let mut cen = [0.0; 3];
        for p in &x {
            for k in 0..3 {
                cen[k] += 0.25 * p[k];
            }
        }
        points.push((cen, vol, cell_material[ci]));
    }
    assemble_points(nodes, &points, materials, params)
}

/// RPIM behind the modal models' common trait: the mesh's nodes are the field nodes
/// and its elements the background integration cells (3x3 Gauss points per quad in
/// 2D, the centroid of each tetrahedron in 3D), as in the thesis.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rpim {
    /// Support sizes, radial and polynomial bases, conditioning limit; the default is
    /// the thesis' "RPIM 1" (16/27 nodes, c = 1.42, p = 1.03, constant basis).
    pub params: RpimParams,
}

impl Rpim {
    fn materials(mats: &[super::material::Material]) -> Vec<(f64, f64, f64)> {
        mats.iter()
            .map(|m| (m.youngs_pa, m.poisson, m.density_kg_m3))
            .collect()
    }
}

impl super::fem::Discretization for Rpim {
    fn name(&self) -> String {
        let k = match self.params.basis {
            PolyBasis::Constant => 1,
            PolyBasis::Linear => 2,
            PolyBasis::Quadratic => 3,
        };
        format!("RPIM {k}")
    }

    fn assemble_2d(
        &self,
        mesh: &super::mesh::Mesh2,
        mats: &[super::material::Material],
    ) -> Result<(Triplets, Triplets), super::ModalError> {
        let cm: Vec<usize> = mesh.region.iter().map(|&r| r as usize).collect();
        assemble_2d(
            &mesh.nodes,
            &mesh.quads,
            &cm,
            &Self::materials(mats),
            &self.params,
        )
        .map_err(super::ModalError::Rpim)
    }

    fn assemble_3d(
        &self,
        mesh: &super::mesh::Mesh3,
        mats: &[super::material::Material],
    ) -> Result<(Triplets, Triplets), super::ModalError> {
        let cm: Vec<usize> = mesh.region.iter().map(|&r| r as usize).collect();
        assemble_3d(
            &mesh.nodes,
            &mesh.tets,
            &cm,
            &Self::materials(mats),
            &self.params,
        )
        .map_err(super::ModalError::Rpim)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::{linalg::triangular_solve::solve_lower_triangular_in_place, Mat, Par, Side};

    fn grid_2d(nx: usize, ny: usize, lx: f64, ly: f64) -> (Vec<[f64; 2]>, Vec<[usize; 4]>) {
        let mut nodes = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                nodes.push([
                    lx * i as f64 / (nx - 1) as f64,
                    ly * j as f64 / (ny - 1) as f64,
                ]);
            }
        }
        let mut cells = Vec::new();
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let a = j * nx + i;
                cells.push([a, a + 1, a + 1 + nx, a + nx]);
            }
        }
        (nodes, cells)
    }

    /// Structured box grid, each hex split into 6 Kuhn tetrahedra.
    fn grid_3d(n: [usize; 3], l: [f64; 3]) -> (Vec<[f64; 3]>, Vec<[usize; 4]>) {
        let id = |i: usize, j: usize, k: usize| (k * n[1] + j) * n[0] + i;
        let mut nodes = Vec::new();
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    nodes.push([
                        l[0] * i as f64 / (n[0] - 1) as f64,
                        l[1] * j as f64 / (n[1] - 1) as f64,
                        l[2] * k as f64 / (n[2] - 1) as f64,
                    ]);
                }
            }
        }
        let perms = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ];
        let mut tets = Vec::new();
        for k in 0..n[2] - 1 {
            for j in 0..n[1] - 1 {
                for i in 0..n[0] - 1 {
                    for p in &perms {
                        let mut c = [i, j, k];
                        let mut t = [id(c[0], c[1], c[2]); 4];
                        for (s, &ax) in p.iter().enumerate() {
                            c[ax] += 1;
                            t[s + 1] = id(c[0], c[1], c[2]);
                        }
                        tets.push(t);
                    }
                }
            }
        }
        (nodes, tets)
    }

    /// Deterministic pseudo-random numbers in [0, 1).
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    fn jittered_2d(n: usize, amp: f64) -> Vec<[f64; 2]> {
        let mut s = 7u64;
        let (nodes, _) = grid_2d(n, n, 1.0, 1.0);
        let h = 1.0 / (n - 1) as f64;
        nodes
            .into_iter()
            .map(|x| {
                [
                    x[0] + amp * h * (lcg(&mut s) - 0.5),
                    x[1] + amp * h * (lcg(&mut s) - 0.5),
                ]
            })
            .collect()
    }

    fn params(basis: PolyBasis) -> RpimParams {
        RpimParams {
            basis,
            ..RpimParams::default()
        }
    }

    #[test]
    fn lu_and_condition_estimate() {
        // 3x3 nonsymmetric matrix with known inverse 1-norm.
        let a = [4.0, 1.0, 2.0, 0.5, 3.0, 1.0, 2.0, -1.0, 5.0];
        let mut lu = DenseLu {
            n: 3,
            a: a.to_vec(),
            lu: None,
        };
        assert!(lu.factor());
        let mut b = vec![1.0, 2.0, 3.0];
        lu.solve(&mut b);
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| a[i * 3 + j] * b[j]).sum();
            assert!((r - (i + 1) as f64).abs() < 1e-12);
        }
        let mut bt = vec![1.0, -1.0, 0.5];
        let rhs = bt.clone();
        lu.solve_transpose(&mut bt);
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| a[j * 3 + i] * bt[j]).sum();
            assert!((r - rhs[i]).abs() < 1e-12);
        }
        // exact ||A^-1||_1 from columns of the inverse
        let mut exact: f64 = 0.0;
        for j in 0..3 {
            let mut e = vec![0.0; 3];
            e[j] = 1.0;
            lu.solve(&mut e);
            exact = exact.max(e.iter().map(|v| v.abs()).sum());
        }
        let est = lu.inv_norm1_estimate(&mut Vec::new(), &mut Vec::new());
        assert!(
            est <= exact * (1.0 + 1e-12) && est >= exact / 3.0,
            "{est} {exact}"
        );
        let mut sing = DenseLu {
            n: 2,
            a: vec![1.0, 2.0, 2.0, 4.0],
            lu: None,
        };
        assert!(!sing.factor());
    }

    #[test]
    fn nearest_matches_brute_force() {
        let nodes = jittered_2d(13, 0.9);
        let grid = NodeGrid::new(&nodes);
        let mut out = Vec::new();
        let mut s = 3u64;
        for _ in 0..200 {
            let x = [1.4 * lcg(&mut s) - 0.2, 1.4 * lcg(&mut s) - 0.2];
            grid.nearest(&x, 16, &mut out);
            let mut all: Vec<(f64, usize)> = nodes
                .iter()
                .enumerate()
                .map(|(i, y)| ((y[0] - x[0]).powi(2) + (y[1] - x[1]).powi(2), i))
                .collect();
            all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            all.truncate(16);
            assert_eq!(out, all);
        }
        // ties on a regular grid are broken by index, identically to brute force
        let (reg, _) = grid_2d(9, 9, 1.0, 1.0);
        let g = NodeGrid::new(&reg);
        g.nearest(&[0.5, 0.5], 9, &mut out);
        let ids: Vec<usize> = out.iter().map(|e| e.1).collect();
        assert_eq!(ids, vec![40, 31, 39, 41, 49, 30, 32, 48, 50]);
    }

    fn check_reproduction(basis: PolyBasis, tol: f64) {
        let nodes = jittered_2d(11, 0.6);
        let mut ev = ShapeEvaluator::new(&nodes, &params(basis)).unwrap();
        let mut sf = ShapeFunctions::default();
        let mut s = 11u64;
        let mut worst_lin: f64 = 0.0;
        for _ in 0..100 {
            let x = [lcg(&mut s), lcg(&mut s)];
            ev.eval(&x, &mut sf).unwrap();
            let sum: f64 = sf.phi.iter().sum();
            assert!((sum - 1.0).abs() < tol, "partition of unity {sum}");
            for k in 0..2 {
                let gs: f64 = sf.grad.iter().map(|g| g[k]).sum();
                assert!(gs.abs() < tol * 1e2, "sum grad {gs}");
            }
            for k in 0..2 {
                let xs: f64 = sf
                    .nodes
                    .iter()
                    .zip(&sf.phi)
                    .map(|(&i, f)| f * nodes[i][k])
                    .sum();
                worst_lin = worst_lin.max((xs - x[k]).abs());
                if basis != PolyBasis::Constant {
                    assert!(
                        (xs - x[k]).abs() < tol,
                        "linear reproduction {xs} vs {}",
                        x[k]
                    );
                    for l in 0..2 {
                        let d: f64 = sf
                            .nodes
                            .iter()
                            .zip(&sf.grad)
                            .map(|(&i, g)| g[l] * nodes[i][k])
                            .sum();
                        let want = if k == l { 1.0 } else { 0.0 };
                        assert!((d - want).abs() < tol * 1e2, "grad reproduction {d}");
                    }
                }
                if basis == PolyBasis::Quadratic {
                    let q: f64 = sf
                        .nodes
                        .iter()
                        .zip(&sf.phi)
                        .map(|(&i, f)| f * nodes[i][0] * nodes[i][1])
                        .sum();
                    assert!((q - x[0] * x[1]).abs() < tol);
                }
            }
        }
        println!("{basis:?}: worst |sum phi_i x_i - x| = {worst_lin:.3e}");
    }

    #[test]
    fn reproducing_properties() {
        check_reproduction(PolyBasis::Linear, 1e-10);
        check_reproduction(PolyBasis::Quadratic, 1e-10);
        check_reproduction(PolyBasis::Constant, 1e-10);
        // 3D linear basis
        let (nodes, _) = grid_3d([5, 5, 5], [1.0, 1.0, 1.0]);
        let mut ev = ShapeEvaluator::new(&nodes, &params(PolyBasis::Linear)).unwrap();
        let mut sf = ShapeFunctions::default();
        let x = [0.31, 0.57, 0.44];
        ev.eval(&x, &mut sf).unwrap();
        assert_eq!(sf.nodes.len(), 27);
        assert!((sf.dc - 0.25).abs() < 1e-12);
        for k in 0..3 {
            let xs: f64 = sf
                .nodes
                .iter()
                .zip(&sf.phi)
                .map(|(&i, f)| f * nodes[i][k])
                .sum();
            assert!((xs - x[k]).abs() < 1e-10);
        }
    }

    #[test]
    fn kronecker_delta_at_nodes() {
        for basis in [PolyBasis::Constant, PolyBasis::Linear, PolyBasis::Quadratic] {
            let nodes = jittered_2d(9, 0.5);
            let mut ev = ShapeEvaluator::new(&nodes, &params(basis)).unwrap();
            let mut sf = ShapeFunctions::default();
            for (j, xj) in nodes.iter().enumerate() {
                ev.eval(xj, &mut sf).unwrap();
                assert_eq!(sf.nodes[0], j);
                for (&i, &f) in sf.nodes.iter().zip(&sf.phi) {
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((f - want).abs() < 1e-10, "{basis:?} phi_{i}(x_{j}) = {f}");
                }
            }
        }
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let nodes = jittered_2d(10, 0.6);
        for basis in [PolyBasis::Constant, PolyBasis::Linear] {
            let mut ev = ShapeEvaluator::new(&nodes, &params(basis)).unwrap();
            let (mut s0, mut sp, mut sm) = Default::default();
            let mut rng = 5u64;
            let mut checked = 0;
            while checked < 20 {
                let x = [lcg(&mut rng), lcg(&mut rng)];
                ev.eval(&x, &mut s0).unwrap();
                let h = 1e-6 * s0.dc;
                for k in 0..2 {
                    let (mut xp, mut xm) = (x, x);
                    xp[k] += h;
                    xm[k] -= h;
                    let s0: &ShapeFunctions<2> = &s0;
                    ev.eval(&xp, &mut sp).unwrap();
                    ev.eval(&xm, &mut sm).unwrap();
                    let sp: &ShapeFunctions<2> = &sp;
                    let sm: &ShapeFunctions<2> = &sm;
                    let mut a = sp.nodes.clone();
                    let mut b = sm.nodes.clone();
                    let mut c = s0.nodes.clone();
                    a.sort_unstable();
                    b.sort_unstable();
                    c.sort_unstable();
                    if a != c || b != c {
                        continue; // support changes across the stencil: phi jumps there
                    }
                    for (a, &i) in s0.nodes.iter().enumerate() {
                        let fp = sp.phi[sp.nodes.iter().position(|&j| j == i).unwrap()];
                        let fm = sm.phi[sm.nodes.iter().position(|&j| j == i).unwrap()];
                        let fd = (fp - fm) / (2.0 * h);
                        let g = s0.grad[a][k];
                        assert!(
                            (fd - g).abs() < 1e-6 * (1.0 + g.abs()) / s0.dc,
                            "{fd} vs {g}"
                        );
                    }
                }
                checked += 1;
            }
        }
    }

    #[test]
    fn isotropic_block_equals_bt_d_b() {
        let (e, nu) = (210.0, 0.3);
        let (lam, mu) = lame(e, nu);
        let ga = [0.3, -1.2];
        let gb = [0.7, 0.4];
        let d = [
            [lam + 2.0 * mu, lam, 0.0],
            [lam, lam + 2.0 * mu, 0.0],
            [0.0, 0.0, mu],
        ];
        // plane strain B_a = [[a_x, 0], [0, a_y], [a_y, a_x]]
        let b = |g: [f64; 2]| [[g[0], 0.0], [0.0, g[1]], [g[1], g[0]]];
        let (ba, bb) = (b(ga), b(gb));
        for r in 0..2 {
            for t in 0..2 {
                let mut v = 0.0;
                for i in 0..3 {
                    for j in 0..3 {
                        v += ba[i][r] * d[i][j] * bb[j][t];
                    }
                }
                let dot = ga[0] * gb[0] + ga[1] * gb[1];
                let f =
                    lam * ga[r] * gb[t] + mu * ga[t] * gb[r] + if r == t { mu * dot } else { 0.0 };
                assert!((v - f).abs() < 1e-10);
            }
        }
    }

    fn quad_form(t: &Triplets, u: &[f64]) -> f64 {
        t.iter().map(|&(i, j, v)| u[i] * v * u[j]).sum()
    }

    #[test]
    fn patch_test_constant_strain_energy() {
        let (e, nu) = (1000.0, 0.3);
        let (lam, mu) = lame(e, nu);
        let (nodes, cells) = grid_2d(9, 9, 1.0, 1.0);
        // u = A x with A = [[a, b], [c, d]]
        let a = [[0.01, 0.02], [-0.015, 0.005]];
        let u: Vec<f64> = nodes
            .iter()
            .flat_map(|x| {
                [
                    a[0][0] * x[0] + a[0][1] * x[1],
                    a[1][0] * x[0] + a[1][1] * x[1],
                ]
            })
            .collect();
        let (exx, eyy, gxy) = (a[0][0], a[1][1], a[0][1] + a[1][0]);
        let exact =
            (lam + 2.0 * mu) * (exx * exx + eyy * eyy) + 2.0 * lam * exx * eyy + mu * gxy * gxy;
        for basis in [PolyBasis::Linear, PolyBasis::Quadratic, PolyBasis::Constant] {
            let (k, m) = assemble_2d(
                &nodes,
                &cells,
                &vec![0; cells.len()],
                &[(e, nu, 1.0)],
                &params(basis),
            )
            .unwrap();
            let got = quad_form(&k, &u);
            let rel = (got - exact).abs() / exact;
            println!("2D patch test {basis:?}: u^T K u = {got:.12e}, exact {exact:.12e}, rel err {rel:.3e}");
            if basis == PolyBasis::Constant {
                assert!(rel < 0.2, "constant basis patch error {rel}");
            } else {
                assert!(rel < 1e-10, "{basis:?} patch error {rel}");
            }
            // rigid translation: zero strain energy (partition of unity), mass = rho * area
            let t: Vec<f64> = (0..nodes.len()).flat_map(|_| [1.0, 0.0]).collect();
            assert!(quad_form(&k, &t).abs() < 1e-9 * exact.max(1.0) * 1e3);
            assert!((quad_form(&m, &t) - 1.0).abs() < 1e-10);
        }
        // 3D, linear basis
        let (nodes, tets) = grid_3d([5, 5, 5], [1.0, 1.0, 1.0]);
        let a3 = [
            [0.01, 0.02, -0.01],
            [-0.015, 0.005, 0.03],
            [0.002, -0.004, 0.02],
        ];
        let u: Vec<f64> = nodes
            .iter()
            .flat_map(|x| (0..3).map(move |r| (0..3).map(|c| a3[r][c] * x[c]).sum::<f64>()))
            .collect();
        let eps = |r: usize, c: usize| 0.5 * (a3[r][c] + a3[c][r]);
        let tr = eps(0, 0) + eps(1, 1) + eps(2, 2);
        let mut ee = 0.0;
        for r in 0..3 {
            for c in 0..3 {
                ee += eps(r, c) * eps(r, c);
            }
        }
        let exact = lam * tr * tr + 2.0 * mu * ee;
        for basis in [PolyBasis::Linear, PolyBasis::Constant] {
            let (k, m) = assemble_3d(
                &nodes,
                &tets,
                &vec![0; tets.len()],
                &[(e, nu, 2.0)],
                &params(basis),
            )
            .unwrap();
            let got = quad_form(&k, &u);
            let rel = (got - exact).abs() / exact;
            println!("3D patch test {basis:?}: rel err {rel:.3e}");
            if basis == PolyBasis::Linear {
                assert!(rel < 1e-10);
            }
            let t: Vec<f64> = (0..nodes.len()).flat_map(|_| [0.0, 1.0, 0.0]).collect();
            assert!((quad_form(&m, &t) - 2.0).abs() < 1e-10);
        }
    }

    #[test]
    fn ill_conditioning_and_duplicates_are_reported() {
        let (nodes, _) = grid_2d(8, 8, 1.0, 1.0);
        // p = 1: the matrix (r_ij^2 + c^2) has rank <= 4, so G is singular.
        let bad = RpimParams {
            p: 1.0,
            c: 1e-3,
            ..RpimParams::default()
        };
        let err = shape_functions(&nodes, &[0.43, 0.52], &bad).unwrap_err();
        match &err {
            RpimError::IllConditioned { point, condition } => {
                assert_eq!(point, &vec![0.43, 0.52]);
                assert!(!condition.is_nan() && *condition > 1e14, "{condition}");
                println!("p = 1, c = 1e-3: condition estimate {condition:.3e}");
            }
            other => panic!("unexpected {other:?}"),
        }
        let msg = err.to_string();
        assert!(
            msg.contains("condition") && msg.contains("increase the shape parameter c"),
            "{msg}"
        );
        // thesis parameters are fine
        for basis in [PolyBasis::Constant, PolyBasis::Linear, PolyBasis::Quadratic] {
            let sf = shape_functions(&nodes, &[0.43, 0.52], &params(basis)).unwrap();
            println!(
                "thesis c = 1.42, p = 1.03, {basis:?}: condition {:.3e}",
                sf.condition
            );
            assert!(sf.condition < 1e12);
        }
        // duplicate node
        let mut dup = nodes.clone();
        dup.push(nodes[27]);
        let err = shape_functions(&dup, &nodes[27], &RpimParams::default()).unwrap_err();
        assert_eq!(
            err,
            RpimError::DuplicateNodes {
                point: nodes[27].to_vec(),
                nodes: [27, 64]
            }
        );
        assert!(err.to_string().contains("duplicate"));
        // a cell-based assembly propagates it
        let (n2, cells) = grid_2d(5, 5, 1.0, 1.0);
        let mut n2d = n2.clone();
        n2d.push(n2[12]);
        assert!(matches!(
            assemble_2d(
                &n2d,
                &cells,
                &vec![0; cells.len()],
                &[(1.0, 0.3, 1.0)],
                &RpimParams::default()
            ),
            Err(RpimError::DuplicateNodes { .. })
        ));
    }

    /// Lowest generalized eigenvalues of (K, M) restricted to the free DOFs.
    fn lowest_eigs(
        k: &Triplets,
        m: &Triplets,
        ndof: usize,
        fixed: &[bool],
        count: usize,
    ) -> Vec<f64> {
        let mut map = vec![usize::MAX; ndof];
        let mut nf = 0;
        for d in 0..ndof {
            if !fixed[d] {
                map[d] = nf;
                nf += 1;
            }
        }
        let fill = |t: &Triplets| {
            let mut a = Mat::<f64>::zeros(nf, nf);
            for &(i, j, v) in t {
                if map[i] != usize::MAX && map[j] != usize::MAX {
                    a[(map[i], map[j])] += v;
                }
            }
            a
        };
        let (ka, ma) = (fill(k), fill(m));
        let llt = ma.llt(Side::Lower).expect("M positive definite");
        let l = llt.L();
        let mut x = ka.clone();
        solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
        let mut y = x.transpose().to_owned();
        solve_lower_triangular_in_place(l, y.as_mut(), Par::Seq);
        let s = Mat::<f64>::from_fn(nf, nf, |i, j| 0.5 * (y[(i, j)] + y[(j, i)]));
        let ev = s.self_adjoint_eigenvalues(Side::Lower).unwrap();
        ev[..count].to_vec()
    }

    const BL1: f64 = 1.875104;

    #[test]
    fn cantilever_2d_plane_strain() {
        let (l, h, e, nu, rho): (f64, f64, f64, f64, f64) = (1.0, 0.1, 1000.0, 0.3, 1.0);
        let ep = e / (1.0 - nu * nu);
        let w_eb = BL1 * BL1 / (l * l) * (ep * h * h * h / 12.0 / (rho * h)).sqrt();
        for basis in [PolyBasis::Constant, PolyBasis::Linear] {
            let mut ws = Vec::new();
            for (nx, ny) in [(21, 3), (41, 5), (81, 9)] {
                let (nodes, cells) = grid_2d(nx, ny, l, h);
                let (k, m) = assemble_2d(
                    &nodes,
                    &cells,
                    &vec![0; cells.len()],
                    &[(e, nu, rho)],
                    &params(basis),
                )
                .unwrap();
                let fixed: Vec<bool> = (0..2 * nodes.len())
                    .map(|d| nodes[d / 2][0] == 0.0)
                    .collect();
                let ev = lowest_eigs(&k, &m, 2 * nodes.len(), &fixed, 3);
                assert!(ev[0] > 0.0, "spurious zero-energy mode {ev:?}");
                let w = ev[0].sqrt();
                println!(
                    "2D cantilever {basis:?} {nx}x{ny}: w1 = {w:.5} rad/s, w_EB = {w_eb:.5}, ratio {:.4}, w2/w1 = {:.3}",
                    w / w_eb,
                    ev[1].sqrt() / w
                );
                ws.push(w);
            }
            let fine = *ws.last().unwrap();
            assert!(
                (fine / w_eb - 0.98).abs() < 0.03,
                "{basis:?} fine {fine} vs EB {w_eb}"
            );
            let d1 = (ws[1] - ws[0]).abs();
            let d2 = (ws[2] - ws[1]).abs();
            assert!(d2 < d1, "{basis:?} not converging: {ws:?}");
        }
    }

    #[test]
    fn cantilever_3d_box_beam() {
        let (l, b, e, nu, rho): (f64, f64, f64, f64, f64) = (1.0, 0.1, 1000.0, 0.3, 1.0);
        let w_eb = BL1 * BL1 / (l * l) * (e * b * b / 12.0 / rho).sqrt();
        for basis in [PolyBasis::Constant, PolyBasis::Linear] {
            let mut ws = Vec::new();
            for n in [[21, 3, 3], [31, 4, 4], [41, 5, 5]] {
                let (nodes, tets) = grid_3d(n, [l, b, b]);
                let (k, m) = assemble_3d(
                    &nodes,
                    &tets,
                    &vec![0; tets.len()],
                    &[(e, nu, rho)],
                    &params(basis),
                )
                .unwrap();
                let fixed: Vec<bool> = (0..3 * nodes.len())
                    .map(|d| nodes[d / 3][0] == 0.0)
                    .collect();
                let ev = lowest_eigs(&k, &m, 3 * nodes.len(), &fixed, 3);
                assert!(ev[0] > 0.0, "spurious zero-energy mode {ev:?}");
                let w = ev[0].sqrt();
                println!(
                    "3D box beam {basis:?} {n:?}: w1 = {w:.5} rad/s (w2 = {:.5}), w_EB = {w_eb:.5}, ratio {:.4}",
                    ev[1].sqrt(),
                    w / w_eb
                );
                ws.push(w);
            }
            let fine = *ws.last().unwrap();
            assert!(
                (fine / w_eb - 0.98).abs() < 0.05,
                "{basis:?} fine {fine} vs EB {w_eb}"
            );
        }
    }

    #[test]
    fn assembly_3d_is_symmetric_with_rigid_translations_in_the_null_space() {
        let (nodes, tets) = grid_3d([18, 11, 11], [1.7, 1.0, 1.0]);
        let (k, m) = assemble_3d(
            &nodes,
            &tets,
            &vec![0; tets.len()],
            &[(1.0, 0.3, 1.0)],
            &RpimParams::default(),
        )
        .unwrap();
        let n = 3 * nodes.len();
        let entries: std::collections::HashMap<(usize, usize), f64> =
            k.iter().map(|&(r, c, v)| ((r, c), v)).collect();
        let kmax = k.iter().map(|t| t.2.abs()).fold(0.0, f64::max);
        for (&(r, c), &v) in &entries {
            let t = entries.get(&(c, r)).copied().unwrap_or(0.0);
            assert!(
                (v - t).abs() <= 1e-9 * kmax,
                "K[{r},{c}] = {v} but K[{c},{r}] = {t}"
            );
        }
        // A uniform translation strains nothing: K u = 0 (the constant basis reproduces
        // constants exactly); the mass of a translation is the total mass 1.7 m^3 x 1.
        for comp in 0..3 {
            let mut ku = vec![0.0; n];
            let mut mass = 0.0;
            for &(r, c, v) in &k {
                if c % 3 == comp {
                    ku[r] += v;
                }
            }
            for &(r, c, v) in &m {
                if c % 3 == comp && r % 3 == comp {
                    mass += v;
                }
            }
            let worst = ku.iter().map(|x| x.abs()).fold(0.0, f64::max);
            assert!(worst < 1e-9 * kmax, "component {comp}: |K u| = {worst}");
            assert!((mass - 1.7).abs() < 1e-9, "mass {mass}");
        }
    }

    #[test]
    fn invalid_inputs_name_the_cell_node_or_material() {
        let msg = |e: RpimError| e.to_string();
        let mat = [(5.0, 0.49, 1000.0)];
        let e = check_materials(&[0], 2, &mat).unwrap_err();
        assert_eq!(msg(e), "RPIM: invalid input: 2 cells but 1 cell materials");
        let e = check_materials(&[0], 1, &[(0.0, 0.49, 1000.0)]).unwrap_err();
        assert_eq!(
            msg(e),
            "RPIM: invalid input: material 0: E = 0, nu = 0.49, rho = 1000 (need E > 0, \
             -1 < nu < 0.5, rho > 0)"
        );
        let e = check_materials(&[1], 1, &mat).unwrap_err();
        assert_eq!(
            msg(e),
            "RPIM: invalid input: cell 0 has material 1 but only 1 materials"
        );
        let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let p = RpimParams::default();
        let e = assemble_2d(&square, &[[0, 1, 2, 7]], &[0], &mat, &p).unwrap_err();
        assert_eq!(
            msg(e),
            "RPIM: invalid input: cell 0 references node 7 (only 4 nodes)"
        );
        let e = assemble_2d(&[[0.0; 2]; 4], &[[0, 1, 2, 3]], &[0], &mat, &p).unwrap_err();
        assert_eq!(
            e,
            RpimError::FoldedCell {
                cell: 0,
                det_j: 0.0
            }
        );
        let e = assemble_3d(&[[0.0; 3]; 4], &[[0, 1, 2, 5]], &[0], &mat, &p).unwrap_err();
        assert_eq!(
            msg(e),
            "RPIM: invalid input: tetrahedron 0 references node 5 (only 4 nodes)"
        );
        let e = assemble_3d(&[[0.0; 3]; 4], &[[0, 1, 2, 3]], &[0], &mat, &p).unwrap_err();
        assert_eq!(
            msg(e),
            "RPIM: invalid input: tetrahedron 0 has zero or non-finite volume"
        );
        let bad_c = RpimParams {
            c: -1.0,
            ..p.clone()
        };
        let e = ShapeEvaluator::new(&square, &bad_c).err().unwrap();
        assert_eq!(
            msg(e),
            "RPIM: invalid input: RBF parameters c = -1, p = 1.03 (need finite c >= 0 and \
             finite p)"
        );
        let e = ShapeEvaluator::new(&square, &params(PolyBasis::Quadratic))
            .err()
            .unwrap();
        assert_eq!(
            msg(e),
            "RPIM: invalid input: 4 support nodes available but the Quadratic basis in 2D \
             needs more than 6"
        );
        let nan = [[0.0, 0.0], [f64::NAN, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let e = ShapeEvaluator::new(&nan, &p).err().unwrap();
        assert_eq!(e, RpimError::NonFiniteNode { node: 1 });
    }
}
