//! Lowest modes of `K phi = w^2 M phi` by shift-invert Lanczos (sparse), and a dense
//! generalized solver for checks.
//!
//! Shift-invert: with `A = K - sigma M` factored once (sparse Cholesky, or LU when a
//! nonzero shift makes `A` indefinite), the operator `S = A^-1 M` is self-adjoint in
//! the M-inner product and has eigenvalues `theta = 1 / (w^2 - sigma)`, largest in
//! magnitude for the modes nearest `sigma`. Lanczos builds an M-orthonormal Krylov
//! basis `Q` of `S` with full reorthogonalisation (two Gram-Schmidt passes per step:
//! simple and robust for the 10^4 DOFs and 10-20 modes here; Parlett, "The Symmetric
//! Eigenvalue Problem", 1998, ch. 13), Rayleigh-Ritz on the tridiagonal `T = Q^T M S Q`
//! gives `theta`, and `w^2 = sigma + 1 / theta`. Convergence is judged on the true
//! residual `||K phi - w^2 M phi|| / ||K phi||`; the basis grows (doubling) until every
//! requested mode passes.

use super::sparse::{dot, norm, SparseMat};
use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use std::f64::consts::PI;
use std::fmt;
use std::time::Instant;

/// Settings of `lowest_modes`. `Copy`; see [`Default`] for the defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EigenOptions {
    /// Shift `sigma`, (rad/s)^2: the modes nearest `w^2 = sigma` are found. Default 0
    /// (lowest modes; needs `K` positive definite, i.e. enough DOFs clamped).
    pub shift_rad2_s2: f64,
    /// Convergence tolerance on the normwise backward error `||K phi - w^2 M phi|| /
    /// ((||K|| + |w^2| ||M||) ||phi||)` (infinity norms), dimensionless. Default 1e-12.
    /// (The relative residual `||r|| / ||K phi||` of [`Modes::residuals`] has a floor of
    /// about `eps w_max^2 / w^2`, which for slender beams exceeds 1e-10.)
    pub tol: f64,
    /// Initial Krylov dimension; 0 = `max(2 k + 20, 40)` for `k` modes. Default 0.
    pub krylov_dim: usize,
    /// Seed of the deterministic start vector. Default 1.
    pub seed: u64,
}

impl Default for EigenOptions {
    fn default() -> Self {
        EigenOptions {
            shift_rad2_s2: 0.0,
            tol: 1e-12,
            krylov_dim: 0,
            seed: 1,
        }
    }
}

/// Modes of `K phi = w^2 M phi`, ascending in `w^2`.
#[derive(Clone, Debug, PartialEq)]
pub struct Modes {
    /// Natural frequencies `f = w / (2 pi)`, Hz (0 for a negative `w^2`).
    pub freqs_hz: Vec<f64>,
    /// Eigenvalues `w^2`, (rad/s)^2.
    pub omega2: Vec<f64>,
    /// Mode shapes over the free DOFs, M-normalised (`phi^T M phi = 1`).
    pub vectors: Vec<Vec<f64>>,
    /// Relative residuals `||K phi - w^2 M phi|| / ||K phi||`.
    pub residuals: Vec<f64>,
    /// Normwise backward errors `||r|| / ((||K|| + |w^2| ||M||) ||phi||)`.
    pub backward_errors: Vec<f64>,
    /// Final Krylov dimension (the matrix size for [`dense_modes`]).
    pub krylov_dim: usize,
    /// Wall time of the solve (factorisation included), s.
    pub wall_s: f64,
}

/// Why an eigen solve failed.
#[derive(Clone, Debug, PartialEq)]
pub enum EigenError {
    /// `K` and `M` differ in size.
    SizeMismatch {
        /// `K`'s size (rows = columns).
        k: usize,
        /// `M`'s size (rows = columns).
        m: usize,
    },
    /// More modes asked than DOFs exist.
    TooManyModes {
        /// The modes asked for.
        requested: usize,
        /// The free DOFs (the matrix size).
        n_dofs: usize,
    },
    /// `K - sigma M` could not be factored.
    SingularShift {
        /// The shift `sigma` (a value of `w^2`), (rad/s)^2.
        shift_rad2_s2: f64,
    },
    /// `K - sigma M` is not positive definite at a zero shift.
    NotPositiveDefinite {
        /// The shift `sigma` (a value of `w^2`), (rad/s)^2; 0 when this is raised.
        shift_rad2_s2: f64,
    },
    /// `M` is not positive definite (dense solver).
    MassNotPositiveDefinite,
    /// The requested modes did not reach the tolerance with the full Krylov space.
    NoConvergence {
        /// The Krylov dimension reached (the matrix size).
        krylov_dim: usize,
        /// The largest normwise backward error of the requested modes (as in
        /// [`Modes::backward_errors`]), against `EigenOptions::tol`.
        worst_residual: f64,
    },
    /// The dense symmetric eigensolver failed.
    DenseEigen,
}

impl fmt::Display for EigenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EigenError::SizeMismatch { k, m } => {
                write!(f, "K is {k}x{k} but M is {m}x{m}: assemble both over the same DOFs")
            }
            EigenError::TooManyModes { requested, n_dofs } => write!(
                f,
                "{requested} modes requested but only {n_dofs} free DOFs: ask for fewer modes or refine the mesh"
            ),
            EigenError::SingularShift { shift_rad2_s2 } => write!(
                f,
                "K - sigma M is singular at sigma = {shift_rad2_s2} (rad/s)^2: the shift is an eigenvalue; move it slightly"
            ),
            EigenError::NotPositiveDefinite { shift_rad2_s2 } => write!(
                f,
                "K - sigma M is not positive definite at sigma = {shift_rad2_s2} (rad/s)^2: clamp enough DOFs to remove rigid-body modes, or give a negative shift"
            ),
            EigenError::MassNotPositiveDefinite => {
                write!(f, "M is not positive definite: check densities are positive and elements are not degenerate")
            }
            EigenError::NoConvergence { krylov_dim, worst_residual } => write!(
                f,
                "Lanczos did not converge with a Krylov space of dimension {krylov_dim} (worst backward error {worst_residual:.3e}): loosen EigenOptions::tol or use dense_modes"
            ),
            EigenError::DenseEigen => write!(f, "the dense symmetric eigensolver did not converge"),
        }
    }
}

impl std::error::Error for EigenError {}

/// `x = (K - sigma M)^-1 b` by a factorisation made once.
enum ShiftInvert {
    Llt(faer::sparse::linalg::solvers::Llt<usize, f64>),
    Lu(Box<faer::sparse::linalg::solvers::Lu<usize, f64>>),
}

impl ShiftInvert {
    fn new(k: &SparseMat, m: &SparseMat, sigma: f64) -> Result<Self, EigenError> {
        let a = if sigma == 0.0 {
            k.clone()
        } else {
            k.lin_comb(1.0, m, -sigma)
                .map_err(|_| EigenError::SingularShift {
                    shift_rad2_s2: sigma,
                })?
        };
        match a.as_faer().sp_cholesky(Side::Lower) {
            Ok(llt) => Ok(ShiftInvert::Llt(llt)),
            Err(_) if sigma == 0.0 => Err(EigenError::NotPositiveDefinite {
                shift_rad2_s2: sigma,
            }),
            Err(_) => a
                .as_faer()
                .sp_lu()
                .map(|lu| ShiftInvert::Lu(Box::new(lu)))
                .map_err(|_| EigenError::SingularShift {
                    shift_rad2_s2: sigma,
                }),
        }
    }

    fn solve(&self, b: &[f64]) -> Vec<f64> {
        let mut x = Mat::from_fn(b.len(), 1, |i, _| b[i]);
        match self {
            ShiftInvert::Llt(f) => f.solve_in_place(x.as_mut()),
            ShiftInvert::Lu(f) => f.solve_in_place(x.as_mut()),
        }
        (0..b.len()).map(|i| x[(i, 0)]).collect()
    }
}

/// Deterministic start vector with entries of both signs, none near zero.
fn start_vector(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            if u < 0.5 {
                -0.5 - u
            } else {
                u
            }
        })
        .collect()
}

/// The `n_modes` modes nearest the shift (the lowest for the default zero shift) of
/// `K phi = w^2 M phi`, by shift-invert Lanczos; see the module docs.
pub(crate) fn lowest_modes(
    k: &SparseMat,
    m: &SparseMat,
    n_modes: usize,
    opts: EigenOptions,
) -> Result<Modes, EigenError> {
    let t0 = Instant::now();
    let n = k.n();
    if m.n() != n {
        return Err(EigenError::SizeMismatch { k: n, m: m.n() });
    }
    if n_modes > n || n_modes == 0 {
        return Err(EigenError::TooManyModes {
            requested: n_modes,
            n_dofs: n,
        });
    }
    let sigma = opts.shift_rad2_s2;
    let op = ShiftInvert::new(k, m, sigma)?;
    let mut target = if opts.krylov_dim == 0 {
        (2 * n_modes + 20).max(40)
    } else {
        opts.krylov_dim
    };
    target = target.clamp(n_modes, n);

    // M-orthonormal basis q_i, with M q_i kept to make M-inner products cheap.
    let mut q: Vec<Vec<f64>> = Vec::new();
    let mut mq: Vec<Vec<f64>> = Vec::new();
    let mut alpha: Vec<f64> = Vec::new();
    let mut beta: Vec<f64> = Vec::new(); // beta[j] couples q_j and q_{j+1}
    let mut next = start_vector(n, opts.seed);
    let mut restarts = 0u64;
    let mut fresh = false; // `next` is a restart direction, not coupled to the last q
    loop {
        while q.len() < target {
            // `next` is the unnormalised candidate for the next basis vector.
            let mut w = next;
            for _ in 0..2 {
                for (qi, mqi) in q.iter().zip(&mq) {
                    let c = dot(mqi, &w);
                    w.iter_mut().zip(qi).for_each(|(a, b)| *a -= c * b);
                }
            }
            let mw = m.mul_vec(&w);
            let bnorm = dot(&w, &mw).max(0.0).sqrt();
            let t_norm = alpha
                .iter()
                .chain(&beta)
                .fold(0.0f64, |a, &b| a.max(b.abs()));
            if !q.is_empty() && !fresh && bnorm <= 1e-13 * t_norm {
                // Invariant subspace: continue with a fresh direction, decoupled.
                restarts += 1;
                next = start_vector(n, opts.seed.wrapping_add(restarts));
                fresh = true;
                continue;
            }
            let qj: Vec<f64> = w.iter().map(|x| x / bnorm).collect();
            let mqj: Vec<f64> = mw.iter().map(|x| x / bnorm).collect();
            if !q.is_empty() && !fresh {
                // beta of the previous step is the norm just computed.
                *beta.last_mut().expect("beta pushed with each step") = bnorm;
            }
            let mut v = op.solve(&mqj);
            let a = dot(&mqj, &v);
            v.iter_mut().zip(&qj).for_each(|(x, y)| *x -= a * y);
            if let (Some(qp), Some(&b)) = (q.last(), beta.last()) {
                v.iter_mut().zip(qp).for_each(|(x, y)| *x -= b * y);
            }
            fresh = false;
            q.push(qj);
            mq.push(mqj);
            alpha.push(a);
            beta.push(0.0);
            next = v;
        }
        let dim = q.len();
        let t = Mat::from_fn(dim, dim, |i, j| {
            if i == j {
                alpha[i]
            } else if i == j + 1 {
                beta[j]
            } else if j == i + 1 {
                beta[i]
            } else {
                0.0
            }
        });
        let evd = t
            .self_adjoint_eigen(Side::Lower)
            .map_err(|_| EigenError::DenseEigen)?;
        let theta: Vec<f64> = (0..dim).map(|i| evd.S()[i]).collect();
        let mut order: Vec<usize> = (0..dim).collect();
        order.sort_by(|&a, &b| theta[b].abs().total_cmp(&theta[a].abs()));
        let mut pairs: Vec<(f64, Vec<f64>)> = order[..n_modes]
            .iter()
            .map(|&i| {
                let mut x = vec![0.0; n];
                for (j, qj) in q.iter().enumerate() {
                    let c = evd.U()[(j, i)];
                    x.iter_mut().zip(qj).for_each(|(a, b)| *a += c * b);
                }
                (sigma + 1.0 / theta[i], x)
            })
            .collect();
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let modes = finish(k, m, pairs, dim, t0);
        // A singular K can slip through the Cholesky on round-off pivots: its rigid-body
        // modes then appear with w^2 ~ 0 relative to the spectrum's scale.
        if sigma == 0.0 && modes.omega2[0] <= 1e-14 * k.norm_inf() / m.norm_inf() {
            return Err(EigenError::NotPositiveDefinite {
                shift_rad2_s2: sigma,
            });
        }
        let worst = modes.backward_errors.iter().fold(0.0f64, |a, &b| a.max(b));
        if worst <= opts.tol {
            return Ok(modes);
        }
        if dim >= n {
            return Err(EigenError::NoConvergence {
                krylov_dim: dim,
                worst_residual: worst,
            });
        }
        target = (2 * dim).min(n);
    }
}

/// M-normalises, computes residuals and frequencies.
fn finish(
    k: &SparseMat,
    m: &SparseMat,
    pairs: Vec<(f64, Vec<f64>)>,
    dim: usize,
    t0: Instant,
) -> Modes {
    let mut out = Modes {
        freqs_hz: Vec::new(),
        omega2: Vec::new(),
        vectors: Vec::new(),
        residuals: Vec::new(),
        backward_errors: Vec::new(),
        krylov_dim: dim,
        wall_s: 0.0,
    };
    let (k_norm, m_norm) = (k.norm_inf(), m.norm_inf());
    for (w2, mut x) in pairs {
        let mnorm = m.inner(&x, &x).sqrt();
        x.iter_mut().for_each(|v| *v /= mnorm);
        let kx = k.mul_vec(&x);
        let mx = m.mul_vec(&x);
        let r: Vec<f64> = kx.iter().zip(&mx).map(|(a, b)| a - w2 * b).collect();
        out.residuals
            .push(norm(&r) / norm(&kx).max(f64::MIN_POSITIVE));
        let x_inf = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let r_inf = r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        out.backward_errors
            .push(r_inf / ((k_norm + w2.abs() * m_norm) * x_inf).max(f64::MIN_POSITIVE));
        out.freqs_hz.push(w2.max(0.0).sqrt() / (2.0 * PI));
        out.omega2.push(w2);
        out.vectors.push(x);
    }
    out.wall_s = t0.elapsed().as_secs_f64();
    out
}

/// All-dense generalized solve for small problems and checks: `M = L L^T`, the
/// symmetric eigenproblem of `L^-1 K L^-T`, `phi = L^-T y`. Returns the lowest
/// `n_modes` modes.
pub fn dense_modes(k: &SparseMat, m: &SparseMat, n_modes: usize) -> Result<Modes, EigenError> {
    let t0 = Instant::now();
    let n = k.n();
    if m.n() != n {
        return Err(EigenError::SizeMismatch { k: n, m: m.n() });
    }
    if n_modes > n || n_modes == 0 {
        return Err(EigenError::TooManyModes {
            requested: n_modes,
            n_dofs: n,
        });
    }
    let kd = k.to_dense();
    let md = m.to_dense();
    let llt = md
        .llt(Side::Lower)
        .map_err(|_| EigenError::MassNotPositiveDefinite)?;
    let l = llt.L().to_owned();
    // X = L^-1 K, then C = L^-1 X^T = L^-1 K L^-T (K symmetric).
    let lower_solve = |b: &Mat<f64>| -> Mat<f64> {
        let mut x = b.clone();
        for c in 0..n {
            for i in 0..n {
                let mut s = x[(i, c)];
                for j in 0..i {
                    s -= l[(i, j)] * x[(j, c)];
                }
                x[(i, c)] = s / l[(i, i)];
            }
        }
        x
    };
    let x = lower_solve(&kd);
    let mut c = lower_solve(&x.transpose().to_owned());
    // Symmetrise round-off.
    for i in 0..n {
        for j in 0..i {
            let v = 0.5 * (c[(i, j)] + c[(j, i)]);
            c[(i, j)] = v;
            c[(j, i)] = v;
        }
    }
    let evd = c
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| EigenError::DenseEigen)?;
    let pairs = (0..n_modes)
        .map(|i| {
            // phi = L^-T y: back substitution with L^T.
            let mut phi: Vec<f64> = (0..n).map(|r| evd.U()[(r, i)]).collect();
            for r in (0..n).rev() {
                let mut s = phi[r];
                for j in r + 1..n {
                    s -= l[(j, r)] * phi[j];
                }
                phi[r] = s / l[(r, r)];
            }
            (evd.S()[i], phi)
        })
        .collect();
    Ok(finish(k, m, pairs, n, t0))
}
