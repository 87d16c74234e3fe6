//! Keyframed head orientations joined by slerp with minimum-jerk timing.
//!
//! Between two keyframes with orientations `R0` and `R1` the head turns about one axis
//! fixed in the head frame: `R(t) = R0 exp(s(tau) phi)`, `phi = log(R0^T R1)` (the
//! shorter arc, angle < 180 deg; [`KeyframeBuilder::rotate_by`] allows longer turns),
//! `s` the minimum-jerk scaling of `tau = (t - t0) / (t1 - t0)`. Because `exp(s phi)`
//! commutes with `phi`, the head-frame angular velocity is exactly
//! `omega = R^T dR/dt = phi ds/dt` and `alpha = d omega/dt = phi d^2s/dt^2`: both vanish
//! at every keyframe. Consecutive equal keyframes are holds.
//!
//! The specific force is taken at the labyrinth, `pivot_offset_m` (head frame) from a
//! pivot fixed in the earth: `alpha x p + omega x (omega x p) - R^T g`
//! (`kinematics::specific_force_at`). The default offset 0 rotates the head about
//! the labyrinth itself, so only gravity remains.

use super::kinematics::{self, HeadTrajectory};
use super::{HeadMotion, HeadState};
use crate::math::{exp_map, log_map, orthonormality_error, Rotation, Vector};
use std::cmp::Ordering;
use thiserror::Error;

/// Below this angle (rad) a move is treated as a hold.
const HOLD_ANGLE_RAD: f64 = 1e-12;

/// Closest a shortest-arc move may come to 180 deg (rad) before its axis is ambiguous.
const MAX_SLERP_ANGLE_RAD: f64 = core::f64::consts::PI - 1e-6;

/// Largest accepted deviation of a keyframe from a rotation matrix
/// ([`orthonormality_error`]).
const MAX_ORTHONORMALITY_ERROR: f64 = 1e-6;

/// A keyframe: the head's orientation (head -> earth) at a time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Keyframe {
    /// Time, s.
    pub t_s: f64,
    /// Orientation head -> earth (checked to be orthonormal when the motion is built).
    pub rotation: Rotation,
}

/// One step of a keyframed motion: a hold or a move from `start` to `end`.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// What the step is (`"Dix-Hallpike position"`, ...); empty if unnamed.
    pub label: String,
    /// Start time, s.
    pub start_s: f64,
    /// End time, s.
    pub end_s: f64,
    /// Orientation at `start_s`.
    pub start: Rotation,
    /// Orientation at `end_s`.
    pub end: Rotation,
    /// Rotation vector of the move in the head frame at `start` (axis * angle, rad);
    /// zero for a hold.
    pub phi_rad: Vector,
}

impl Step {
    /// Whether the head stays still during the step.
    pub fn is_hold(&self) -> bool {
        self.phi_rad.norm() < HOLD_ANGLE_RAD
    }
    /// Length of the step, s.
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }
}

/// Why a keyframed motion could not be built; indices count from 0.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum KeyframeError {
    /// No keyframes were given.
    #[error("a keyframed motion needs at least one keyframe")]
    Empty,
    /// A keyframe's time is not after the previous keyframe's (or is NaN).
    #[error(
        "keyframe {index}: time {t_s} s is not after the previous keyframe's {prev_s} s: \
         keyframe times must increase"
    )]
    TimeNotIncreasing {
        /// The keyframe's index.
        index: usize,
        /// Its time, s.
        t_s: f64,
        /// The previous keyframe's time, s.
        prev_s: f64,
    },
    /// The first keyframe's time is negative (or NaN).
    #[error("keyframe 0: time {t_s} s: the motion starts at 0; give times >= 0")]
    NegativeTime {
        /// The first keyframe's time, s.
        t_s: f64,
    },
    /// A keyframe's orientation is not a rotation matrix.
    #[error(
        "keyframe {index}: not a rotation matrix (orthonormality error {error:e}): \
         give an orthonormal matrix with determinant +1, or a quaternion"
    )]
    NotARotation {
        /// The keyframe's index (with [`KeyframeBuilder`], the index of the step that
        /// moves to it).
        index: usize,
        /// Largest deviation of `R^T R` from the identity and of `det R` from 1
        /// (dimensionless; at most 1e-6 is accepted).
        error: f64,
    },
    /// A shortest-arc move turns so close to 180 deg that its axis is ambiguous.
    #[error(
        "step {index} (`{label}`): the move turns {angle_deg:.3} deg, too close to 180 deg \
         for a shortest-arc slerp: add an intermediate keyframe or use `rotate_by`"
    )]
    AmbiguousHalfTurn {
        /// The step's index.
        index: usize,
        /// The step's label (empty if unnamed).
        label: String,
        /// The move's angle, deg.
        angle_deg: f64,
    },
    /// A step's duration is not finite and positive.
    #[error("step {index} (`{label}`): duration {duration_s} s: expected a finite duration > 0")]
    BadDuration {
        /// The step's index.
        index: usize,
        /// The step's label (empty if unnamed).
        label: String,
        /// The duration given, s.
        duration_s: f64,
    },
    /// A step's rotation vector has a NaN or infinite component.
    #[error("step {index} (`{label}`): a non-finite rotation vector")]
    NonFinite {
        /// The step's index.
        index: usize,
        /// The step's label (empty if unnamed).
        label: String,
    },
}

/// Head orientations at given times, joined by minimum-jerk slerps (see the module
/// documentation). Starts at t = 0 with the first step.
#[derive(Clone, Debug)]
pub struct KeyframeMotion {
    name: String,
    steps: Vec<Step>,
    start: Rotation,
    /// Labyrinth position relative to the earth-fixed pivot, head frame, m.
    pivot_offset_m: Vector,
}

impl KeyframeMotion {
    /// A builder starting at orientation `start` at t = 0.
    pub fn starting_at(start: Rotation) -> KeyframeBuilder {
        KeyframeBuilder {
            start,
            current: start,
            t_s: 0.0,
            steps: Vec::new(),
            error: None,
        }
    }

    /// From keyframes (times >= 0 and increasing; if the first is later than 0 the
    /// motion holds its orientation until then). Moves take the shorter arc; equal
    /// consecutive keyframes are holds.
    pub(crate) fn from_keyframes(name: &str, keys: &[Keyframe]) -> Result<Self, KeyframeError> {
        let first = keys.first().ok_or(KeyframeError::Empty)?;
        if first.t_s.is_nan() || first.t_s < 0.0 {
            return Err(KeyframeError::NegativeTime { t_s: first.t_s });
        }
        for (index, k) in keys.iter().enumerate() {
            let error = orthonormality_error(k.rotation.matrix());
            if error.is_nan() || error > MAX_ORTHONORMALITY_ERROR {
                return Err(KeyframeError::NotARotation { index, error });
            }
            if index > 0 && k.t_s.partial_cmp(&keys[index - 1].t_s) != Some(Ordering::Greater) {
                return Err(KeyframeError::TimeNotIncreasing {
                    index,
                    t_s: k.t_s,
                    prev_s: keys[index - 1].t_s,
                });
            }
        }
        let mut b = Self::starting_at(first.rotation);
        if first.t_s > 0.0 {
            b = b.hold("", first.t_s);
        }
        for w in keys.windows(2) {
            b = b.move_to("", w[1].rotation, w[1].t_s - w[0].t_s);
        }
        b.build(name)
    }

    /// The same motion about a pivot: `offset_m` is the labyrinth (or sensor) position
    /// relative to the earth-fixed pivot, head frame, m.
    pub fn with_pivot_offset(mut self, offset_m: Vector) -> Self {
        self.pivot_offset_m = offset_m;
        self
    }

    /// The same motion under another name (for reports).
    pub(crate) fn with_name(mut self, name: &str) -> Self {
        self.name = name.into();
        self
    }

    /// The motion's name (for reports).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The steps, in order.
    pub fn steps(&self) -> &[Step] {
        &self.steps
    }

    /// The holds, in order.
    pub fn holds(&self) -> impl Iterator<Item = &Step> {
        self.steps.iter().filter(|s| s.is_hold())
    }

    /// The first step whose label is `label`.
    pub fn step(&self, label: &str) -> Option<&Step> {
        self.steps.iter().find(|s| s.label == label)
    }

    /// Orientation at the end.
    pub fn end_rotation(&self) -> Rotation {
        self.steps.last().map_or(self.start, |s| s.end)
    }

    /// Orientation, head-frame angular velocity and angular acceleration at `t_s`
    /// (clamped to [0, duration]).
    pub(crate) fn kinematics(&self, t_s: f64) -> (Rotation, Vector, Vector) {
        let still = Vector::zeros();
        let Some(last) = self.steps.last() else {
            return (self.start, still, still);
        };
        if t_s.is_nan() || t_s <= 0.0 {
            return (self.steps[0].start, still, still);
        }
        if t_s >= last.end_s {
            return (last.end, still, still);
        }
        let i = self.steps.partition_point(|s| s.end_s <= t_s);
        let s = &self.steps[i];
        if s.is_hold() {
            return (s.start, still, still);
        }
        let dur = s.duration_s();
        let tau = (t_s - s.start_s) / dur;
        let r = s.start * exp_map(&(s.phi_rad * kinematics::min_jerk(tau)));
        let omega = s.phi_rad * (kinematics::min_jerk_rate(tau) / dur);
        let alpha = s.phi_rad * (kinematics::min_jerk_accel(tau) / (dur * dur));
        (r, omega, alpha)
    }
}

impl HeadMotion for KeyframeMotion {
    fn state(&self, t_s: f64) -> HeadState {
        let (rotation, omega, alpha) = self.kinematics(t_s);
        HeadState {
            t_s,
            rotation,
            omega_rad_s: omega,
            alpha_rad_s2: alpha,
            specific_force_mps2: kinematics::specific_force_at(
                &rotation,
                &omega,
                &alpha,
                &self.pivot_offset_m,
            ),
        }
    }

    fn duration_s(&self) -> f64 {
        self.steps.last().map_or(0.0, |s| s.end_s)
    }

    fn describe(&self) -> String {
        let holds = self.holds().count();
        format!(
            "{} ({} steps, {} holds, {:.1} s)",
            self.name,
            self.steps.len(),
            holds,
            HeadMotion::duration_s(self)
        )
    }
}

/// The sensor view of the same motion: [`kinematics::sample`] differentiates it
/// numerically (used to cross-check the analytic terms).
impl HeadTrajectory for KeyframeMotion {
    fn rotation(&self, t_s: f64) -> Rotation {
        self.kinematics(t_s).0
    }
    fn sensor_offset_m(&self) -> Vector {
        self.pivot_offset_m
    }
}

/// Builds a [`KeyframeMotion`] step by step; the first error is reported by
/// [`KeyframeBuilder::build`].
#[derive(Clone, Debug)]
pub struct KeyframeBuilder {
    start: Rotation,
    current: Rotation,
    t_s: f64,
    steps: Vec<Step>,
    error: Option<KeyframeError>,
}

impl KeyframeBuilder {
    /// Stay still for `duration_s` (0 adds nothing).
    pub fn hold(self, label: &str, duration_s: f64) -> Self {
        if duration_s == 0.0 {
            return self;
        }
        self.push(label, Vector::zeros(), duration_s)
    }

    /// Turn to `target` along the shorter arc in `duration_s`. An equal target is a
    /// hold.
    pub fn move_to(self, label: &str, target: Rotation, duration_s: f64) -> Self {
        if self.error.is_some() {
            return self;
        }
        let index = self.steps.len();
        let error = orthonormality_error(target.matrix());
        if error.is_nan() || error > MAX_ORTHONORMALITY_ERROR {
            return self.fail(KeyframeError::NotARotation { index, error });
        }
        let phi = log_map(&(self.current.inverse() * target));
        let angle = phi.norm();
        if angle > MAX_SLERP_ANGLE_RAD {
            return self.fail(KeyframeError::AmbiguousHalfTurn {
                index,
                label: label.into(),
                angle_deg: angle.to_degrees(),
            });
        }
        let mut b = self.push(label, phi, duration_s);
        if let Some(last) = b.steps.last_mut() {
            // End exactly on the requested keyframe, not on exp(log(.)) of it.
            last.end = target;
            b.current = target;
        }
        b
    }

    /// Turn by the head-frame rotation vector `phi_rad` (axis * angle, any angle,
    /// e.g. a 180-deg swing in one direction) in `duration_s`.
    pub fn rotate_by(self, label: &str, phi_rad: Vector, duration_s: f64) -> Self {
        self.push(label, phi_rad, duration_s)
    }

    /// Turn by `angle_deg` about `axis` given in the frame `frame` (head -> earth,
    /// expressed like an orientation; e.g. the body's orientation to turn about a body
    /// axis). Positive by the right-hand rule.
    pub(crate) fn rotate_about(
        self,
        label: &str,
        frame: &Rotation,
        axis: &Vector,
        angle_deg: f64,
        duration_s: f64,
    ) -> Self {
        // The axis in the head frame: current^T frame axis.
        let n = axis.norm();
        let a_earth = frame * (axis * (1.0 / n));
        let a_head = self.current.inverse_transform_vector(&a_earth);
        self.push(label, a_head * angle_deg.to_radians(), duration_s)
    }

    /// The motion, or the first error of the steps given.
    pub fn build(self, name: &str) -> Result<KeyframeMotion, KeyframeError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        Ok(KeyframeMotion {
            name: name.into(),
            steps: self.steps,
            start: self.start,
            pivot_offset_m: Vector::zeros(),
        })
    }

    fn fail(mut self, e: KeyframeError) -> Self {
        self.error.get_or_insert(e);
        self
    }

    fn push(mut self, label: &str, phi: Vector, duration_s: f64) -> Self {
        if self.error.is_some() {
            return self;
        }
        let index = self.steps.len();
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return self.fail(KeyframeError::BadDuration {
                index,
                label: label.into(),
                duration_s,
            });
        }
        if !phi.iter().all(|c| c.is_finite()) {
            return self.fail(KeyframeError::NonFinite {
                index,
                label: label.into(),
            });
        }
        let end = if phi.norm() < HOLD_ANGLE_RAD {
            self.current
        } else {
            self.current * exp_map(&phi)
        };
        let phi = if phi.norm() < HOLD_ANGLE_RAD {
            Vector::zeros()
        } else {
            phi
        };
        self.steps.push(Step {
            label: label.into(),
            start_s: self.t_s,
            end_s: self.t_s + duration_s,
            start: self.current,
            end,
            phi_rad: phi,
        });
        self.t_s += duration_s;
        self.current = end;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constants::STANDARD_GRAVITY_MPS2;
    use crate::math::{angle_between, rot_y_deg, rot_z_deg, rotation_zyx, Matrix};

    fn example() -> KeyframeMotion {
        KeyframeMotion::starting_at(Rotation::identity())
            .hold("still", 0.5)
            .move_to("turn", rotation_zyx(0.8, -0.4, 0.3), 1.2)
            .hold("hold", 0.4)
            .move_to("back", rot_y_deg(-100.0), 2.0)
            .build("example")
            .unwrap()
    }

    #[test]
    fn analytic_terms_match_numerical_differentiation() {
        let m = example().with_pivot_offset(Vector::new(0.05, -0.02, 0.15));
        for &t in &[0.7, 1.1, 1.6, 2.4, 3.3, 3.9] {
            let s = m.state(t);
            let k = kinematics::sample(&m, t);
            for a in 0..3 {
                assert!((s.omega_rad_s[a] - k.omega_rad_s[a]).abs() < 1e-7, "t {t}");
                assert!(
                    (s.specific_force_mps2[a] - k.specific_force_mps2[a]).abs() < 1e-5,
                    "t {t}: {:?} vs {:?}",
                    s.specific_force_mps2,
                    k.specific_force_mps2
                );
            }
            let h = 1e-5;
            let (wp, wm) = (m.state(t + h).omega_rad_s, m.state(t - h).omega_rad_s);
            for a in 0..3 {
                let d = (wp[a] - wm[a]) / (2.0 * h);
                assert!((s.alpha_rad_s2[a] - d).abs() < 1e-6, "t {t}");
            }
        }
    }

    #[test]
    fn holds_are_still_and_at_rest_specific_force_is_gravity() {
        let m = example();
        let s = m.state(1.9);
        assert_eq!(s.omega_rad_s, Vector::zeros());
        let g = s.rotation.inverse() * Vector::new(0.0, 0.0, STANDARD_GRAVITY_MPS2);
        assert_eq!(s.specific_force_mps2, g);
        assert_eq!(
            m.state(0.2).specific_force_mps2,
            Vector::new(0.0, 0.0, STANDARD_GRAVITY_MPS2)
        );
    }

    #[test]
    fn from_keyframes_rejects_bad_input() {
        let k = |t, r| Keyframe {
            t_s: t,
            rotation: r,
        };
        let i = Rotation::identity();
        assert_eq!(
            KeyframeMotion::from_keyframes("x", &[k(0.0, i), k(0.0, i)]).unwrap_err(),
            KeyframeError::TimeNotIncreasing {
                index: 1,
                t_s: 0.0,
                prev_s: 0.0
            }
        );
        let mut m = Matrix::identity();
        m[(0, 0)] = 2.0;
        let bad = Rotation::from_matrix_unchecked(m);
        assert!(matches!(
            KeyframeMotion::from_keyframes("x", &[k(0.0, i), k(1.0, bad)]),
            Err(KeyframeError::NotARotation { index: 1, .. })
        ));
        let half = rot_z_deg(180.0);
        let e = KeyframeMotion::from_keyframes("x", &[k(0.0, i), k(1.0, half)]).unwrap_err();
        assert!(e.to_string().contains("rotate_by"), "{e}");
        // The same half turn is fine in one declared direction.
        let m = KeyframeMotion::starting_at(i)
            .rotate_by("swing", Vector::new(0.0, 0.0, core::f64::consts::PI), 1.0)
            .build("x")
            .unwrap();
        assert!(angle_between(&m.end_rotation(), &half) < 1e-12);
        assert!(m.state(0.5).omega_rad_s[2] > 0.0);
    }
}
