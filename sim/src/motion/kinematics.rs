//! Rigid head kinematics in f64: the sensor's specific force and angular velocity for a
//! head turning about a fixed pivot, orientations integrated from angular velocity,
//! minimum-jerk timing and Euler-angle postures. The vectors, rotations and rotation
//! helpers are [`crate::math`]'s; conventions of the firmware: head frame x nasal, y
//! left, z up; earth NWU (z up); orientations rotate head into earth.
//!
//! Used by the synthetic recordings of the host (`vestib synth`) and by the head-motion
//! sources of this crate.

use crate::constants::STANDARD_GRAVITY_MPS2;
use crate::math::{exp_map, rotation_zyx, Matrix, Rotation, Vector};

/// The head's up direction in the head frame (`R^T` of earth +z).
pub fn up_in_head(r: &Rotation) -> Vector {
    r.matrix().row(2).transpose()
}

/// Specific force at a point `p_m` (head frame, m, relative to a pivot fixed in the
/// earth) of a head with orientation `r`, angular velocity `omega` and angular
/// acceleration `alpha` (head frame): `alpha x p + omega x (omega x p) - R^T g`, with
/// `g = (0, 0, -g0)` in the earth frame. At rest upright: `(0, 0, g0)`.
pub(crate) fn specific_force_at(
    r: &Rotation,
    omega: &Vector,
    alpha: &Vector,
    p_m: &Vector,
) -> Vector {
    let acc = alpha.cross(p_m) + omega.cross(&omega.cross(p_m));
    acc + r.inverse_transform_vector(&Vector::new(0.0, 0.0, STANDARD_GRAVITY_MPS2))
}

/// Integrates head-frame angular velocity samples into orientations with the exact
/// exponential map over each interval, using the interval's mean angular velocity
/// (trapezoid; exact for a fixed axis with a linearly varying rate). Starts from
/// `start`; returns one orientation per sample.
pub(crate) fn integrate_omega(
    start: &Rotation,
    t_s: &[f64],
    omega_rad_s: &[Vector],
) -> Vec<Rotation> {
    let mut out = Vec::with_capacity(t_s.len());
    let mut r = *start;
    for i in 0..t_s.len() {
        if i > 0 {
            let dt = t_s[i] - t_s[i - 1];
            let w = (omega_rad_s[i - 1] + omega_rad_s[i]) * 0.5;
            r *= exp_map(&(w * dt));
        }
        out.push(r);
    }
    out
}

/// The motion of a head as a function of time.
pub trait HeadTrajectory {
    /// Orientation head -> earth at `t_s`.
    fn rotation(&self, t_s: f64) -> Rotation;
    /// Sensor position relative to the (earth-fixed) pivot, head frame, m.
    fn sensor_offset_m(&self) -> Vector;
}

/// Everything a sensor at the trajectory's offset would measure, and the truth.
#[derive(Clone, Copy, Debug)]
pub struct KinematicSample {
    /// Time, s.
    pub t_s: f64,
    /// Orientation head -> earth.
    pub rotation: Rotation,
    /// Angular velocity in the head frame, rad/s.
    pub omega_rad_s: Vector,
    /// Specific force at the sensor, head frame, m/s^2.
    pub specific_force_mps2: Vector,
}

/// Samples a trajectory: angular velocity from `R^T dR/dt` and the sensor's
/// acceleration from second central differences of its earth-frame position (step 1e-4
/// s: truncation ~1e-9 m/s^2, round-off ~1e-9 m/s^2 for positions of 0.2 m).
pub fn sample(traj: &dyn HeadTrajectory, t_s: f64) -> KinematicSample {
    let h = 1e-4;
    let r0 = traj.rotation(t_s);
    let rm = traj.rotation(t_s - h);
    let rp = traj.rotation(t_s + h);
    let off = traj.sensor_offset_m();
    let (p0, pm, pp) = (r0 * off, rm * off, rp * off);
    let acc = (pp - p0 * 2.0 + pm) / (h * h);
    // Specific force = a - g, g = (0, 0, -g0) in the earth frame.
    let f_earth = acc + Vector::new(0.0, 0.0, STANDARD_GRAVITY_MPS2);
    // Omega^ = R^T dR/dt.
    let rdot: Matrix = (rp.matrix() - rm.matrix()) / (2.0 * h);
    let w = r0.matrix().tr_mul(&rdot);
    KinematicSample {
        t_s,
        rotation: r0,
        omega_rad_s: Vector::new(
            0.5 * (w[(2, 1)] - w[(1, 2)]),
            0.5 * (w[(0, 2)] - w[(2, 0)]),
            0.5 * (w[(1, 0)] - w[(0, 1)]),
        ),
        specific_force_mps2: r0.inverse_transform_vector(&f_earth),
    }
}

/// Minimum-jerk time scaling on [0, 1] (Flash & Hogan 1985): zero velocity and
/// acceleration at both ends.
pub(crate) fn min_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
}

/// d/dtau of [`min_jerk`]: `30 tau^2 - 60 tau^3 + 30 tau^4` (0 outside [0, 1]).
pub(crate) fn min_jerk_rate(tau: f64) -> f64 {
    if !(0.0..=1.0).contains(&tau) {
        return 0.0;
    }
    30.0 * tau * tau * (1.0 - tau) * (1.0 - tau)
}

/// d^2/dtau^2 of [`min_jerk`]: `60 tau - 180 tau^2 + 120 tau^3` (0 outside [0, 1]).
pub(crate) fn min_jerk_accel(tau: f64) -> f64 {
    if !(0.0..=1.0).contains(&tau) {
        return 0.0;
    }
    60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
}

/// A head posture: yaw, pitch, roll in degrees (conventions of `rotation_zyx`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Posture {
    /// Yaw, deg (+ nose to the left).
    pub yaw_deg: f64,
    /// Pitch, deg (+ nose down).
    pub pitch_deg: f64,
    /// Roll, deg (+ right ear down).
    pub roll_deg: f64,
}

impl Posture {
    /// Sitting upright, facing ahead.
    pub const UPRIGHT: Self = Self {
        yaw_deg: 0.0,
        pitch_deg: 0.0,
        roll_deg: 0.0,
    };
    /// Upright with the head pitched by `deg` degrees (+ nose down).
    pub fn pitch(deg: f64) -> Self {
        Self {
            pitch_deg: deg,
            ..Self::UPRIGHT
        }
    }
}

/// Postures reached at given times, joined by minimum-jerk moves of each Euler angle;
/// between two equal consecutive keyframes the head is still. (For moves by slerp of
/// the orientation itself, with analytic angular velocity, see
/// [`super::keyframes::KeyframeMotion`].)
#[derive(Clone, Debug)]
pub struct KeyframeTrajectory {
    /// (time s, posture), times increasing.
    pub keys: Vec<(f64, Posture)>,
    /// Sensor position relative to the pivot, head frame, m.
    pub offset_m: Vector,
}

impl KeyframeTrajectory {
    /// Yaw, pitch, roll (rad) at `t_s`.
    pub fn angles_rad(&self, t_s: f64) -> (f64, f64, f64) {
        let k = &self.keys;
        let p = if t_s <= k[0].0 {
            k[0].1
        } else if t_s >= k[k.len() - 1].0 {
            k[k.len() - 1].1
        } else {
            let i = k
                .windows(2)
                .position(|w| t_s >= w[0].0 && t_s < w[1].0)
                .unwrap_or(0);
            let (t0, a) = k[i];
            let (t1, b) = k[i + 1];
            let s = min_jerk((t_s - t0) / (t1 - t0));
            Posture {
                yaw_deg: a.yaw_deg + s * (b.yaw_deg - a.yaw_deg),
                pitch_deg: a.pitch_deg + s * (b.pitch_deg - a.pitch_deg),
                roll_deg: a.roll_deg + s * (b.roll_deg - a.roll_deg),
            }
        };
        (
            p.yaw_deg.to_radians(),
            p.pitch_deg.to_radians(),
            p.roll_deg.to_radians(),
        )
    }

    /// Time of the last keyframe, s.
    pub fn duration_s(&self) -> f64 {
        self.keys.last().map(|k| k.0).unwrap_or(0.0)
    }
}

impl HeadTrajectory for KeyframeTrajectory {
    fn rotation(&self, t_s: f64) -> Rotation {
        let (y, p, r) = self.angles_rad(t_s);
        rotation_zyx(y, p, r)
    }
    fn sensor_offset_m(&self) -> Vector {
        self.offset_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Planar pendulum check against thesis eq. 3 plus gravity, for a pitch-only
    /// trajectory: f_x = R w'' - g sin w, f_z = g cos w - R w'^2, omega_y = w'.
    #[test]
    fn pitch_trajectory_matches_pendulum_equations() {
        let traj = KeyframeTrajectory {
            keys: vec![(0.0, Posture::UPRIGHT), (1.0, Posture::pitch(60.0))],
            offset_m: Vector::new(0.0, 0.0, 0.2),
        };
        let t = 0.4;
        let s = sample(&traj, t);
        // Analytic minimum-jerk derivatives: s' = 30t^2 - 60t^3 + 30t^4,
        // s'' = 60t - 180t^2 + 120t^3.
        let amp = 60f64.to_radians();
        let w = |t: f64| amp * min_jerk(t);
        let wd = amp * min_jerk_rate(t);
        let wdd = amp * min_jerk_accel(t);
        assert!((wd - amp * (30.0 * t * t - 60.0 * t.powi(3) + 30.0 * t.powi(4))).abs() < 1e-12);
        assert!((wdd - amp * (60.0 * t - 180.0 * t * t + 120.0 * t.powi(3))).abs() < 1e-12);
        let g = STANDARD_GRAVITY_MPS2;
        let f = s.specific_force_mps2;
        assert!((f[0] - (0.2 * wdd - g * w(t).sin())).abs() < 1e-5, "{f:?}");
        assert!(
            (f[2] - (g * w(t).cos() - 0.2 * wd * wd)).abs() < 1e-5,
            "{f:?}"
        );
        assert!(f[1].abs() < 1e-9);
        assert!((s.omega_rad_s[1] - wd).abs() < 1e-6);
    }
}
