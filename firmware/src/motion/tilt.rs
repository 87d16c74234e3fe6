//! Pitch and roll from the direction of the specific force.

use super::{HeadMotionEstimator, MotionEstimate};
use crate::calibrate::STANDARD_GRAVITY_MPS2;
use crate::math::{add, is_finite3, norm, normalize, scale, sub, Vec3};
use crate::sample::{ImuSample, SampleClock, SampleFlags};

/// Parameters of [`AccelerometerTilt`]. `Copy + Default`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TiltParams {
    /// Time constant of the first-order low-pass on the up-vector, s. Default 0.02 s
    /// (against sensor noise, well above head-motion bandwidth). 0 disables smoothing.
    pub tau_s: f32,
    /// A sample whose |specific force| differs from `gravity_mps2` by more than this
    /// fraction is dynamic: its direction is not gravity's, and the estimate holds.
    /// Default 0.5 (50 %). Without a gyroscope, holding trades one error for another:
    /// on the real recordings of `tests/fusion_vs_imufusion.rs`, fast rotation
    /// (x-IMU3) wants no smoothing and no rejection (raw direction 9.2 deg RMS; 0.1 and
    /// 0.05 s give 29.6 deg), violent shaking (NGIMU) wants both (8.8 deg raw, 3.5
    /// with 0.1 and 0.05 s). The default (10.7 / 6.2 deg) keeps near the raw
    /// direction during rotation; use fusion when a gyroscope exists.
    pub reject_fraction: f32,
    /// Local gravity, m/s^2. Default 9.80665 (standard gravity).
    pub gravity_mps2: f32,
    /// Longest time step integrated as is, s; longer gaps are flagged. Default 0.1 s.
    pub max_dt_s: f32,
}

impl Default for TiltParams {
    fn default() -> Self {
        Self {
            tau_s: 0.02,
            reject_fraction: 0.5,
            gravity_mps2: STANDARD_GRAVITY_MPS2,
            max_dt_s: 0.1,
        }
    }
}

/// Tilt from gravity: at rest an accelerometer measures `f = -g`, i.e. `|g|` pointing
/// up, so `up = f / |f|`. Linear acceleration adds to `f` and tilts it; samples whose
/// magnitude is not close to 1 g are rejected (held), and the rest are smoothed with a
/// first-order low-pass whose coefficient uses the actual time step. Rotation about the
/// vertical (yaw) is not observable. Memory: 48 bytes.
///
/// # Examples
///
/// A head pitched 30 deg nose down at rest: the accelerometer measures gravity's up-vector
/// rotated by -30 deg about +y, and the estimate is a pitch of +30 deg.
///
/// ```
/// use vestib_firmware::{AccelerometerTilt, ImuSample, STANDARD_GRAVITY_MPS2};
///
/// let pitch = 30f32.to_radians();
/// let f = [-pitch.sin(), 0.0, pitch.cos()].map(|u| u * STANDARD_GRAVITY_MPS2);
/// let mut tilt = AccelerometerTilt::default();
/// let e = tilt.update(&ImuSample::accel(0.0, f));
/// assert!((e.pitch_rad.to_degrees() - 30.0).abs() < 1e-4);
/// assert!(e.roll_rad.abs() < 1e-6 && e.flags.is_empty());
/// ```
#[derive(Clone, Debug)]
pub struct AccelerometerTilt {
    params: TiltParams,
    clock: SampleClock,
    up: Option<Vec3>,
}

impl AccelerometerTilt {
    /// An estimator before its first sample, which sets the up-vector.
    pub fn new(params: TiltParams) -> Self {
        Self {
            params,
            clock: SampleClock::default(),
            up: None,
        }
    }
}

impl AccelerometerTilt {
    /// Consumes one calibrated sample and returns its estimate (no latency).
    pub fn update(&mut self, s: &ImuSample) -> MotionEstimate {
        let p = self.params;
        let (dt, mut flags) = self.clock.step(s.t_s, p.max_dt_s);
        flags |= s.flags;
        let f = s.acc_mps2;
        let usable = is_finite3(f) && !flags.contains(SampleFlags::SATURATED);
        let measured = if usable {
            let n = norm(f);
            if (n - p.gravity_mps2).abs() > p.reject_fraction * p.gravity_mps2 {
                flags |= SampleFlags::DYNAMIC;
                None
            } else {
                normalize(f)
            }
        } else {
            if !is_finite3(f) {
                flags |= SampleFlags::NON_FINITE;
            }
            None
        };
        match (self.up, measured) {
            (None, Some(m)) => self.up = Some(m),
            (Some(up), Some(m)) => {
                let alpha = match dt {
                    Some(dt) if p.tau_s > 0.0 => dt / (p.tau_s + dt),
                    Some(_) => 1.0,
                    None => 0.0,
                };
                let blended = add(up, scale(sub(m, up), alpha));
                self.up = Some(normalize(blended).unwrap_or(m));
            }
            (Some(_), None) => flags |= SampleFlags::HELD,
            (None, None) => flags |= SampleFlags::UNINITIALIZED,
        }
        MotionEstimate::from_up(s.t_s, self.up.unwrap_or([0.0, 0.0, 1.0]), flags)
    }
}

impl Default for AccelerometerTilt {
    fn default() -> Self {
        Self::new(TiltParams::default())
    }
}

impl HeadMotionEstimator for AccelerometerTilt {
    fn name(&self) -> &'static str {
        "tilt"
    }

    fn process(&mut self, s: &ImuSample, emit: &mut dyn FnMut(MotionEstimate)) {
        emit(self.update(s));
    }

    fn reset(&mut self) {
        self.clock.reset();
        self.up = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::up_from_pitch_roll;

    #[test]
    fn still_posture_gives_exact_angles() {
        let mut t = AccelerometerTilt::default();
        let up = up_from_pitch_roll(0.4, -0.3);
        let mut e = t.update(&ImuSample::accel(0.0, scale(up, 9.80665)));
        for i in 1..50 {
            e = t.update(&ImuSample::accel(i as f64 * 0.005, scale(up, 9.80665)));
        }
        assert!((e.pitch_rad - 0.4).abs() < 1e-5 && (e.roll_rad + 0.3).abs() < 1e-5);
        assert!(e.flags.is_empty());
    }

    #[test]
    fn holds_on_dynamic_nan_and_saturated_samples() {
        let mut t = AccelerometerTilt::default();
        t.update(&ImuSample::accel(0.0, [0.0, 0.0, 9.81]));
        let e = t.update(&ImuSample::accel(0.005, [5.0, 0.0, 18.0]));
        assert!(e.flags.contains(SampleFlags::DYNAMIC | SampleFlags::HELD));
        assert!(e.pitch_rad.abs() < 1e-6);
        let e = t.update(&ImuSample::accel(0.010, [f32::NAN, 0.0, 9.81]));
        assert!(e
            .flags
            .contains(SampleFlags::NON_FINITE | SampleFlags::HELD));
        let mut sat = ImuSample::accel(0.015, [9.81, 0.0, 0.0]);
        sat.flags = SampleFlags::SATURATED;
        let e = t.update(&sat);
        assert!(e.flags.contains(SampleFlags::HELD) && e.pitch_rad.abs() < 1e-6);
        assert!(e.up.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn uninitialized_until_first_usable_sample() {
        let mut t = AccelerometerTilt::default();
        let e = t.update(&ImuSample::accel(0.0, [f32::INFINITY, 0.0, 0.0]));
        assert!(e.flags.contains(SampleFlags::UNINITIALIZED));
        assert_eq!(e.up, [0.0, 0.0, 1.0]);
    }
}
