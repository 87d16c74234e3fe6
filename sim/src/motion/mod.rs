//! Head motion sources: anything that says, at time t, how the head is oriented and
//! moving. Scenes drive the canals from one of these.

use crate::math::{Rotation, Vector};

/// The head at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadState {
    /// Time, s.
    pub t_s: f64,
    /// Orientation, head frame -> earth frame (NWU).
    pub rotation: Rotation,
    /// Angular velocity of the head, head frame, rad/s.
    pub omega_rad_s: Vector,
    /// Angular acceleration of the head (d omega / dt, in the head frame), rad/s^2.
    pub alpha_rad_s2: Vector,
    /// Specific force at the labyrinth (acceleration minus gravity), head frame,
    /// m/s^2: `[0, 0, 9.81]` upright at rest. Loose otoconia feel `-specific_force`.
    pub specific_force_mps2: Vector,
}

/// A head motion over time.
pub trait HeadMotion: Send + Sync {
    /// The head at `t_s` (clamped to the source's time span).
    fn state(&self, t_s: f64) -> HeadState;
    /// End time, s (motion starts at 0).
    fn duration_s(&self) -> f64;
    /// A short description for reports.
    fn describe(&self) -> String;
}

pub mod estimated;
pub mod keyframes;
pub mod kinematics;
pub mod maneuvers;
pub mod profiles;
pub mod sampled;
pub mod spec;

pub use keyframes::{KeyframeError, KeyframeMotion, Step};
pub use maneuvers::{ManeuverError, ManeuverKind, ManeuverParams, ManeuverSpec, Side};
pub use profiles::{Profile, ProfileError, ProfileMotion};
pub use sampled::{AngularUnit, MotionSample, SampledError, SampledMotion};
pub use spec::{MotionSpec, MotionSpecError};
