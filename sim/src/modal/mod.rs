//! Free vibration (modal analysis) of the cupula, thesis Contributions IV-V (Santos
//! 2019; REFERENCE section 7): the generalized eigenproblem `K phi = w^2 M phi` of a
//! linear elastic cupula (optionally with endolymph as a very soft solid and attached
//! otoconia), plane strain in 2D, solid in 3D.
//!
//! Data flow: a mesh ([`mesh`], [`geometry`]) and materials ([`material`]) -> a
//! [`fem::Discretization`] (FEM [`fem::Fem`], RPIM [`rpim::Rpim`], NNRPIM
//! [`nnrpim::Nnrpim`] on the restricted Voronoi diagram of `voronoi`) assembles `K`,
//! `M` triplets over all DOFs -> `assemble_free`
//! removes the clamped DOFs (nodal methods with the Kronecker delta property) and builds
//! sparse matrices ([`sparse`]) -> `eigen::lowest_modes` -> [`FreeDofs::expand`] puts
//! mode shapes back on all nodes. [`modes_2d`] / [`modes_3d`] run the whole chain.

pub mod compare;
pub mod eigen;
pub mod fem;
pub mod geometry;
pub mod material;
pub mod mesh;
pub mod nnrpim;
pub mod rpim;
pub mod sparse;
pub mod study;
mod voronoi;

pub use voronoi::VoronoiError;

#[cfg(test)]
mod tests;

use eigen::{EigenError, EigenOptions, Modes};
use fem::Discretization;
use material::Material;
use mesh::{Mesh2, Mesh3};
use rpim::{PolyBasis, RpimError};
use sparse::{FreeDofs, SparseMat};
use std::fmt;

/// Why assembling a modal model failed.
#[derive(Clone, Debug, PartialEq)]
pub enum ModalError {
    /// An element has (near) zero or negative area/volume.
    DegenerateElement {
        /// The element's index.
        element: usize,
        /// Its area (2D, m^2) or volume (3D, m^3).
        measure: f64,
    },
    /// An element's region has no material.
    MissingMaterial {
        /// The element's index.
        element: usize,
        /// Its region (material index).
        region: usize,
        /// How many materials were given.
        n_materials: usize,
    },
    /// A material is unphysical.
    InvalidMaterial {
        /// The material's index.
        region: usize,
    },
    /// Mesh arrays disagree in length or reference missing nodes.
    MeshInconsistent {
        /// Which arrays disagree.
        what: &'static str,
    },
    /// A triplet lies outside the matrix.
    IndexOutOfRange {
        /// The triplet's row.
        row: usize,
        /// The triplet's column.
        col: usize,
        /// The matrix size.
        n: usize,
    },
    /// A triplet value is NaN or infinite.
    NonFinite {
        /// The triplet's row.
        row: usize,
        /// The triplet's column.
        col: usize,
    },
    /// Every DOF is clamped.
    NoFreeDofs,
    /// The sparse matrix could not be allocated.
    OutOfMemory,
    /// The eigen solve failed.
    Eigen(EigenError),
    /// RPIM could not build its shape functions or integration points.
    Rpim(RpimError),
    /// NNRPIM could not build the Voronoi diagram of its nodes.
    Voronoi(VoronoiError),
    /// An NNRPIM influence cell has too few nodes for the polynomial basis.
    InfluenceCellTooSmall {
        /// The node that owns the cell.
        node: usize,
        /// The nodes in the cell.
        n_nodes: usize,
        /// The basis.
        basis: PolyBasis,
        /// The space dimension.
        dim: usize,
    },
    /// The moment matrix of an NNRPIM influence cell is singular or ill-conditioned.
    IllConditionedCell {
        /// The node that owns the cell.
        node: usize,
        /// The nodes in the cell.
        n_nodes: usize,
        /// The node's position, m.
        position_m: Vec<f64>,
        /// The 1-norm condition estimate (`inf` for an exactly zero pivot).
        condition: f64,
        /// The largest condition accepted (`NnrpimParams::max_condition`).
        max_condition: f64,
    },
}

impl fmt::Display for ModalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModalError::DegenerateElement { element, measure } => write!(
                f,
                "element {element} is degenerate or inverted (Jacobian/volume {measure:.3e}): give quad nodes counter-clockwise and remove zero-area/zero-volume elements"
            ),
            ModalError::MissingMaterial { element, region, n_materials } => write!(
                f,
                "element {element} has region {region} but only {n_materials} materials were given: pass one Material per region"
            ),
            ModalError::InvalidMaterial { region } => write!(
                f,
                "material {region} is unphysical: need E > 0, -1 < nu < 0.5 and density > 0"
            ),
            ModalError::MeshInconsistent { what } => write!(f, "inconsistent mesh: {what}"),
            ModalError::IndexOutOfRange { row, col, n } => {
                write!(f, "matrix entry ({row}, {col}) outside a {n}x{n} matrix: check the DOF numbering")
            }
            ModalError::NonFinite { row, col } => {
                write!(f, "matrix entry ({row}, {col}) is not finite: check coordinates and materials")
            }
            ModalError::NoFreeDofs => write!(f, "every DOF is clamped: free at least one node"),
            ModalError::OutOfMemory => write!(f, "out of memory building a sparse matrix"),
            ModalError::Eigen(e) => write!(f, "eigen solve: {e}"),
            ModalError::Rpim(e) => write!(f, "{e}"),
            ModalError::Voronoi(e) => write!(f, "{e}"),
            ModalError::InfluenceCellTooSmall {
                node,
                n_nodes,
                basis,
                dim,
            } => write!(
                f,
                "NNRPIM: node {node}'s influence cell has {n_nodes} nodes, too few for the \
                 {basis:?} basis in {dim}D; use the second-degree influence cell or a constant \
                 basis"
            ),
            ModalError::IllConditionedCell {
                node,
                n_nodes,
                position_m,
                condition,
                max_condition,
            } => write!(
                f,
                "NNRPIM: the moment matrix of node {node}'s influence cell ({n_nodes} nodes at \
                 {position_m:?}) is ill-conditioned (1-norm condition estimate {condition:.3e} > \
                 {max_condition:.1e}); use p away from 1 (p = 1 exactly is singular), gamma > 0, \
                 or check for duplicate or collinear nodes"
            ),
        }
    }
}

impl std::error::Error for ModalError {}

impl From<EigenError> for ModalError {
    fn from(e: EigenError) -> Self {
        ModalError::Eigen(e)
    }
}

impl From<RpimError> for ModalError {
    fn from(e: RpimError) -> Self {
        ModalError::Rpim(e)
    }
}

impl From<VoronoiError> for ModalError {
    fn from(e: VoronoiError) -> Self {
        ModalError::Voronoi(e)
    }
}

/// `K` and `M` over the free DOFs, and the map back to all DOFs.
#[derive(Clone, Debug)]
pub struct FreeSystem {
    /// Stiffness over the free DOFs, N/m (per unit thickness in 2D).
    pub k: SparseMat,
    /// Mass over the free DOFs, kg.
    pub m: SparseMat,
    /// Free / all DOF numbering.
    pub dofs: FreeDofs,
}

/// Removes clamped DOFs from all-DOF triplets and assembles sparse `K`, `M`.
pub(crate) fn assemble_free(
    k: &[(usize, usize, f64)],
    m: &[(usize, usize, f64)],
    dofs: FreeDofs,
) -> Result<FreeSystem, ModalError> {
    if dofs.n_free() == 0 {
        return Err(ModalError::NoFreeDofs);
    }
    Ok(FreeSystem {
        k: dofs.reduce(k)?,
        m: dofs.reduce(m)?,
        dofs,
    })
}

/// Assembles a 2D mesh with `method` and removes its clamped nodes.
pub(crate) fn free_system_2d(
    method: &dyn Discretization,
    mesh: &Mesh2,
    mats: &[Material],
) -> Result<FreeSystem, ModalError> {
    let (k, m) = method.assemble_2d(mesh, mats)?;
    assemble_free(&k, &m, FreeDofs::from_nodes(&mesh.clamped, 2))
}

/// Assembles a 3D mesh with `method` and removes its clamped nodes.
pub(crate) fn free_system_3d(
    method: &dyn Discretization,
    mesh: &Mesh3,
    mats: &[Material],
) -> Result<FreeSystem, ModalError> {
    let (k, m) = method.assemble_3d(mesh, mats)?;
    assemble_free(&k, &m, FreeDofs::from_nodes(&mesh.clamped, 3))
}

/// The lowest `n_modes` modes of a 2D mesh (vectors over the free DOFs; use
/// [`FreeDofs::expand`] on the system for all nodes).
pub fn modes_2d(
    method: &dyn Discretization,
    mesh: &Mesh2,
    mats: &[Material],
    n_modes: usize,
    opts: EigenOptions,
) -> Result<(FreeSystem, Modes), ModalError> {
    let sys = free_system_2d(method, mesh, mats)?;
    let modes = eigen::lowest_modes(&sys.k, &sys.m, n_modes, opts)?;
    Ok((sys, modes))
}

/// The lowest `n_modes` modes of a 3D mesh.
pub fn modes_3d(
    method: &dyn Discretization,
    mesh: &Mesh3,
    mats: &[Material],
    n_modes: usize,
    opts: EigenOptions,
) -> Result<(FreeSystem, Modes), ModalError> {
    let sys = free_system_3d(method, mesh, mats)?;
    let modes = eigen::lowest_modes(&sys.k, &sys.m, n_modes, opts)?;
    Ok((sys, modes))
}
