//! Gyroscope + accelerometer fusion: the explicit complementary filter of Mahony,
//! Hamel & Pflimlin (2008), "Nonlinear complementary filters on the special orthogonal
//! group", IEEE Trans. Automatic Control 53(5):1203-1218, eq. (32) with one vector
//! measurement (gravity) and gyro-bias estimation.
//!
//! The orientation `q` (head -> earth, NWU) is integrated from the bias-corrected gyro
//! with the exact exponential map over the actual time step. The measured specific-force
//! direction `a` (up, at rest) is compared with the predicted up-vector `v = R(q)^T e_z`;
//! the error `e = a x v` is fed back as an angular-rate correction `kp e` and integrated
//! into the bias estimate `b_dot = -ki e`. Samples whose |specific force| is not close
//! to 1 g carry linear acceleration and get no correction (gyro only), as do saturated
//! or non-finite accelerometer samples. During the first `init_s` seconds, and only
//! while the head is still, the gain is raised so the filter converges from its
//! first-sample guess quickly. Yaw drifts with
//! the gyro bias about the vertical, which no accelerometer can observe.

use super::{HeadMotionEstimator, MotionEstimate};
use crate::calibrate::STANDARD_GRAVITY_MPS2;
use crate::math::{add, cross, is_finite3, norm, normalize, scale, Vec3};
use crate::quat::Quat;
use crate::sample::{ImuSample, SampleClock, SampleFlags};

/// Parameters of [`MahonyFusion`]. `Copy + Default`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MahonyParams {
    /// Proportional gain k_P, 1/s: the inverse of the time constant with which the
    /// accelerometer pulls the tilt back. Default 0.5 1/s (x-io Fusion's default gain
    /// is also 0.5). On the real recordings in `tests/fusion_vs_imufusion.rs`, 0.5
    /// gives 0.46 / 1.16 deg RMS (x-IMU3 / NGIMU), 1.0 gives 0.84 / 0.74, 2.0 gives
    /// 1.45 / 0.98.
    pub kp: f32,
    /// Integral gain k_I, 1/s^2, for the gyro bias. Default 0.02 1/s^2. 0 disables
    /// bias estimation.
    pub ki: f32,
    /// Proportional gain during start-up, 1/s. Default 10 1/s.
    pub init_kp: f32,
    /// Longest start-up period, s. Default 1.0 s.
    pub init_s: f32,
    /// The start-up period ends early at the first sample turning faster than this,
    /// rad/s: a high gain only helps while the head is still, and during motion it
    /// pulls the estimate toward a gravity direction polluted by linear acceleration.
    /// Default 0.35 rad/s (20 deg/s).
    pub init_max_rate_rad_s: f32,
    /// A sample whose |specific force| differs from `gravity_mps2` by more than this
    /// fraction gets no accelerometer correction. Default 1.0: only free fall and
    /// impacts beyond 2 g are rejected. A tight threshold (0.15) was measured to hurt:
    /// on the violent NGIMU recording it raised the error from 1.16 to 2.5 deg RMS,
    /// because over long fast motion the gyro alone drifts further than the
    /// accelerometer's mean direction misleads; the low gain averages the linear
    /// acceleration out instead.
    pub reject_fraction: f32,
    /// Bound on each component of the bias estimate, rad/s. Default 0.1 rad/s
    /// (5.7 deg/s, beyond the zero-rate offset of any MEMS gyro worth using).
    pub max_bias_rad_s: f32,
    /// Local gravity, m/s^2. Default 9.80665.
    pub gravity_mps2: f32,
    /// Longest time step integrated as is, s; longer gaps are flagged and stepped with
    /// this value. Default 0.1 s.
    pub max_dt_s: f32,
}

impl Default for MahonyParams {
    fn default() -> Self {
        Self {
            kp: 0.5,
            ki: 0.02,
            init_kp: 10.0,
            init_s: 1.0,
            init_max_rate_rad_s: 0.35,
            reject_fraction: 1.0,
            max_bias_rad_s: 0.1,
            gravity_mps2: STANDARD_GRAVITY_MPS2,
            max_dt_s: 0.1,
        }
    }
}

/// Mahony explicit complementary filter. Memory: 88 bytes.
///
/// # Examples
///
/// A head at rest, level, with a still gyroscope: the filter stays level.
///
/// ```
/// use vestib_firmware::{ImuSample, MahonyFusion, STANDARD_GRAVITY_MPS2};
///
/// let mut fusion = MahonyFusion::default();
/// for i in 0..400 {
///     let s = ImuSample::imu(i as f64 * 0.005, [0.0, 0.0, STANDARD_GRAVITY_MPS2], [0.0; 3]);
///     let e = fusion.update(&s);
///     assert!(e.pitch_rad.abs() < 1e-6 && e.roll_rad.abs() < 1e-6);
/// }
/// assert!((fusion.orientation().w - 1.0).abs() < 1e-6);
/// ```
#[derive(Clone, Debug)]
pub struct MahonyFusion {
    params: MahonyParams,
    clock: SampleClock,
    q: Quat,
    /// Integral term; the bias estimate is its negative.
    integral: Vec3,
    /// Seconds since initialisation.
    elapsed_s: f32,
    /// Still in the start-up period.
    starting: bool,
    initialized: bool,
}

impl MahonyFusion {
    /// A filter before its first sample, which levels the orientation (yaw 0).
    pub fn new(params: MahonyParams) -> Self {
        Self {
            params,
            clock: SampleClock::default(),
            q: Quat::IDENTITY,
            integral: [0.0; 3],
            elapsed_s: 0.0,
            starting: true,
            initialized: false,
        }
    }

    /// Current orientation, head -> earth.
    pub fn orientation(&self) -> Quat {
        self.q
    }
}

impl MahonyFusion {
    /// Consumes one calibrated sample and returns its estimate (no latency).
    pub fn update(&mut self, s: &ImuSample) -> MotionEstimate {
        let p = self.params;
        let (dt, mut flags) = self.clock.step(s.t_s, p.max_dt_s);
        flags |= s.flags;
        if !is_finite3(s.acc_mps2) {
            flags |= SampleFlags::NON_FINITE;
        }
        let gyro = match s.gyro_rad_s {
            Some(w) if is_finite3(w) => Some(w),
            _ => {
                flags |= SampleFlags::GYRO_INVALID;
                None
            }
        };
        let acc_dir = if is_finite3(s.acc_mps2) && !flags.contains(SampleFlags::SATURATED) {
            let n = norm(s.acc_mps2);
            let d = normalize(s.acc_mps2);
            if (n - p.gravity_mps2).abs() > p.reject_fraction * p.gravity_mps2 {
                flags |= SampleFlags::DYNAMIC;
                None
            } else {
                d
            }
        } else {
            None
        };

        if !self.initialized {
            match acc_dir.or_else(|| normalize(s.acc_mps2).filter(|_| is_finite3(s.acc_mps2))) {
                Some(a) if !flags.contains(SampleFlags::SATURATED) => {
                    // Level the head frame: rotate the measured up onto earth +z, yaw 0.
                    self.q = Quat::from_two_vectors(a, [0.0, 0.0, 1.0]);
                    self.initialized = true;
                    self.elapsed_s = 0.0;
                    self.starting = true;
                }
                _ => flags |= SampleFlags::UNINITIALIZED,
            }
        } else if let Some(dt) = dt {
            self.elapsed_s += dt;
            let turning = gyro.is_some_and(|w| norm(w) > p.init_max_rate_rad_s);
            if self.elapsed_s >= p.init_s || turning {
                self.starting = false;
            }
            let starting = self.starting;
            let mut omega = add(gyro.unwrap_or([0.0; 3]), self.integral);
            if let Some(a) = acc_dir {
                let e = cross(a, self.q.up_in_body());
                let kp = if starting { p.init_kp } else { p.kp };
                if !starting && gyro.is_some() {
                    for i in 0..3 {
                        self.integral[i] = (self.integral[i] + p.ki * e[i] * dt)
                            .clamp(-p.max_bias_rad_s, p.max_bias_rad_s);
                    }
                }
                omega = add(omega, scale(e, kp));
            }
            if gyro.is_some() || acc_dir.is_some() {
                self.q = (self.q * Quat::from_rotation_vector(scale(omega, dt))).normalized();
            } else {
                flags |= SampleFlags::HELD;
            }
        } else if flags.contains(SampleFlags::NON_MONOTONIC) {
            flags |= SampleFlags::HELD;
        }

        let mut e = MotionEstimate::from_up(s.t_s, self.q.up_in_body(), flags);
        e.orientation = Some(self.q);
        e.gyro_bias_rad_s = Some(scale(self.integral, -1.0));
        e
    }
}

impl Default for MahonyFusion {
    fn default() -> Self {
        Self::new(MahonyParams::default())
    }
}

impl HeadMotionEstimator for MahonyFusion {
    fn name(&self) -> &'static str {
        "fusion"
    }

    fn process(&mut self, s: &ImuSample, emit: &mut dyn FnMut(MotionEstimate)) {
        emit(self.update(s));
    }

    fn reset(&mut self) {
        *self = Self::new(self.params);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::angle_between;

    /// A head pitching sinusoidally (about +y) with a constant gyro bias: the filter
    /// tracks the up-vector and learns the bias.
    #[test]
    fn tracks_pitching_and_estimates_bias() {
        let mut f = MahonyFusion::default();
        let bias = [0.02f32, -0.015, 0.01];
        let (amp, om) = (0.6f32, 2.0f32);
        let g = STANDARD_GRAVITY_MPS2;
        let mut worst_late = 0.0f32;
        let mut last = None;
        for i in 0..40_000 {
            let t = i as f32 * 0.005;
            let pitch = amp * (om * t).sin();
            let rate = amp * om * (om * t).cos();
            let up = [-pitch.sin(), 0.0, pitch.cos()];
            let s = ImuSample::imu(t as f64, scale(up, g), [bias[0], rate + bias[1], bias[2]]);
            let e = f.update(&s);
            if t > 150.0 {
                worst_late = worst_late.max(angle_between(e.up, up));
            }
            last = Some(e);
        }
        // The z bias is only partly observable while the head pitches about y; what is
        // left of it tilts the estimate by at most |b_z| / kp = 1.1 deg.
        assert!(worst_late.to_degrees() < 1.1, "{}", worst_late.to_degrees());
        let b = last.unwrap().gyro_bias_rad_s.unwrap();
        // x and y biases are observable through gravity; z is (mostly) not while the
        // head only pitches, so it is not checked.
        assert!(
            (b[0] - bias[0]).abs() < 2e-3 && (b[1] - bias[1]).abs() < 2e-3,
            "{b:?}"
        );
    }

    /// Hours of spinning at 200 Hz keep the quaternion normalised and finite.
    #[test]
    fn long_runs_stay_normalized() {
        let mut f = MahonyFusion::default();
        let mut e = None;
        for i in 0..720_000u32 {
            let t = i as f64 * 0.005;
            let s = ImuSample::imu(t, [0.3, -0.2, 9.8], [3.0, -7.0, 11.0]);
            e = Some(f.update(&s));
        }
        let q = e.unwrap().orientation.unwrap();
        assert!((q.norm() - 1.0).abs() < 1e-5, "{q:?}");
    }

    #[test]
    fn bad_samples_do_not_poison_state() {
        let mut f = MahonyFusion::default();
        f.update(&ImuSample::imu(0.0, [0.0, 0.0, 9.81], [0.0; 3]));
        let e = f.update(&ImuSample::imu(
            0.005,
            [f32::NAN, 0.0, 9.81],
            [f32::NAN, 0.0, 0.0],
        ));
        assert!(e
            .flags
            .contains(SampleFlags::NON_FINITE | SampleFlags::GYRO_INVALID));
        assert!(e.orientation.unwrap().w.is_finite());
        let e = f.update(&ImuSample::imu(0.010, [0.0, 0.0, 9.81], [0.0; 3]));
        assert!(angle_between(e.up, [0.0, 0.0, 1.0]) < 1e-4);
    }
}
