//! # vestib-sim
//!
//! What a head motion does inside the ear. Data flow of a simulation step:
//! [`motion`] (head orientation, angular velocity and acceleration, specific force)
//! -> per canal: the angular acceleration about its plane normal ([`geometry`]) and the
//! pressure of the otoconia ([`otoconia`]) drive the lumped cupula-endolymph system
//! ([`cupula`]), advanced by an `integrate::Integrator` -> outputs.
//!
//! Units are SI throughout (m, s, kg, Pa, m^3). Frames: the head frame of
//! `vestib-firmware` (x nasal, y left, z up; Reid's frame) and the earth frame NWU;
//! rotations map head-frame vectors into the earth frame.
//!
//! Modules, by where the data is:
//! - [`math`]: the 3-D vocabulary (nalgebra vectors, rotations, quaternions) and the
//!   rotation helpers (Euler convention, exp/log maps);
//! - [`motion`]: head-motion sources (maneuvers, profiles, keyframes, sampled motion,
//!   the firmware's estimates in [`motion::estimated`]) and rigid-head kinematics;
//! - [`scene`]: scene files of three kinds, read once into [`scene::SceneFile`];
//! - [`geometry`], [`otoconia`], [`cupula`], [`integrate`], [`simulation`],
//!   [`summary`], [`live`]: the lumped canals, their otoconia and integrators, the run
//!   loop, its summary, and the live (streamed) run;
//! - [`modal`]: cupula free vibration (FEM, RPIM, NNRPIM; thesis Contributions IV-V);
//! - [`sph`]: endolymph by weakly compressible SPH and its validation cases
//!   ([`sph::cases`]; thesis Contributions I-III);
//! - [`constants`]: physical constants with their sources.

#![warn(missing_docs)]

pub mod constants;
pub mod convergence;
pub mod cupula;
pub mod eye;
pub mod geometry;
pub mod integrate;
pub mod limits;
pub mod live;
pub mod math;
pub mod modal;
pub mod motion;
mod names;
pub mod otoconia;
pub mod random;
pub mod scene;
pub mod simulation;
pub mod sph;
pub mod summary;

pub use names::UnknownName;
