//! Endolymph flow by smoothed particle hydrodynamics (thesis Contributions I-III;
//! REFERENCE section 6): a weakly compressible SPH solver ([`solver`]) with the Wendland
//! C2 kernel (`kernel`) and a cell-linked neighbour list ([`cells`]), validated on
//! flows with analytic solutions ([`poiseuille`]).

pub mod canal;
pub mod cases;
// Documented module by module (issue 14); these still have undocumented items.
#[allow(missing_docs)]
pub mod cells;
mod kernel;
pub mod poiseuille;
#[allow(missing_docs)]
pub mod settling;
#[allow(missing_docs)]
pub mod solver;
#[allow(missing_docs)]
pub mod torus;

pub use solver::{SetupError, Sph, SphError, SphParams, SphStats};
