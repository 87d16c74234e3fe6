//! # vestib-sim
//!
//! What a head motion does inside the ear. Data flow of a simulation step:
//! [`motion`] (head orientation, angular velocity and acceleration, specific force)
//! -> per canal: the angular acceleration about its plane normal ([`geometry`]) and the
//! pressure of the otoconia ([`otoconia`]) drive the lumped cupula-endolymph system
//! ([`cupula`]), advanced by an [`integrate::Integrator`] -> outputs.
//!
//! Units are SI throughout (m, s, kg, Pa, m^3). Frames: the head frame of
//! `vestib-firmware` (x nasal, y left, z up; Reid's frame) and the earth frame NWU;
//! rotations map head-frame vectors into the earth frame.

pub mod constants;
pub mod cupula;
pub mod geometry;
pub mod integrate;
pub mod live;
pub mod math;
/// Cupula free vibration: FEM modal analysis (thesis Contributions IV-V).
pub mod modal;
pub mod motion;
pub mod otoconia;
pub mod scene;
pub mod simulation;
pub mod sph;
pub mod summary;
