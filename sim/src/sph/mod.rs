//! Endolymph flow by smoothed particle hydrodynamics (thesis Contributions I-III;
//! REFERENCE section 6): a weakly compressible SPH solver ([`solver`]) with the Wendland
//! C2 kernel (`kernel`) and a cell-linked neighbour list ([`cells`]), validated on
//! flows with analytic solutions ([`poiseuille`]).

pub mod canal;
pub mod cases;
pub mod cells;
mod kernel;
pub mod poiseuille;
pub mod settling;
pub mod solver;
pub mod torus;

pub use solver::{SetupError, Sph, SphError, SphParams, SphStats};
