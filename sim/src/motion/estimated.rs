//! Head motion from the firmware's estimates: what `vestib replay` and `vestib stream`
//! turn a recording or a live sensor into before the canals see it.
//!
//! Per sample the estimator (`vestib_firmware::motion`) gives a
//! [`MotionEstimate`] and calibration gives an [`ImuSample`]:
//! - orientation ([`orientation`]): the estimator's quaternion when it tracks full
//!   orientation (fusion), otherwise the levelling rotation of its up-vector with no
//!   yaw (`leveling_rotation`; tilt-only methods cannot see heading);
//! - angular velocity: the gyroscope minus the estimator's bias when the rates come
//!   from a fused gyroscope ([`RateSource::GyroMinusBias`]), otherwise the change of
//!   orientation between neighbouring samples ([`angular_velocity`]);
//! - specific force: the calibrated accelerometer; a non-finite sample (flagged by the
//!   firmware) holds the last finite one rather than inventing data.

use super::{MotionSample, SampledError, SampledMotion};
use crate::constants::STANDARD_GRAVITY_MPS2;
use crate::math::{
    log_map, quat_from_rotation, quat_wxyz, rotation_zyx, Rotation, UnitQuat, Vector,
};
use vestib_firmware::{ImuSample, MotionEstimate};

/// Where the head's angular velocity comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RateSource {
    /// The gyroscope minus the estimator's bias, where both are there and finite;
    /// the change of orientation elsewhere.
    GyroMinusBias,
    /// The change of orientation between neighbouring samples.
    OrientationChange,
}

/// The rotation head -> earth that takes the head-frame up-vector `up` to earth +z
/// with zero yaw: pitch and roll in the firmware's convention (`up` need not be unit).
pub(crate) fn leveling_rotation(up: &Vector) -> Rotation {
    let n = up.norm().max(1e-12);
    let u = up / n;
    let pitch = (-u[0]).atan2((u[1] * u[1] + u[2] * u[2]).sqrt());
    let roll = u[1].atan2(u[2]);
    rotation_zyx(0.0, pitch, roll)
}

/// Orientation head -> earth of an estimate: the estimator's quaternion, or for a
/// tilt-only estimate the levelling rotation of its up-vector (no yaw).
pub fn orientation(e: &MotionEstimate) -> UnitQuat {
    match e.orientation {
        Some(q) => quat_wxyz(q.w as f64, q.x as f64, q.y as f64, q.z as f64),
        None => {
            let up = Vector::from(e.up.map(|v| v as f64));
            quat_from_rotation(&leveling_rotation(&up))
        }
    }
}

/// Head-frame angular velocity that turns orientation `a` into `b` in `dt_s`, rad/s
/// (the rotation vector of `a^T b` over `dt_s`); zero when `dt_s <= 0`.
pub fn angular_velocity(a: &UnitQuat, b: &UnitQuat, dt_s: f64) -> Vector {
    if dt_s <= 0.0 {
        return Vector::zeros();
    }
    let rel = a.to_rotation_matrix().inverse() * b.to_rotation_matrix();
    log_map(&rel) / dt_s
}

/// The gyroscope minus the estimator's bias, rad/s, where both are there and the rate
/// is finite.
pub fn gyro_minus_bias(sample: &ImuSample, e: &MotionEstimate) -> Option<Vector> {
    let w = sample
        .gyro_rad_s
        .filter(|w| w.iter().all(|v| v.is_finite()))?;
    let b = e.gyro_bias_rad_s?;
    Some(Vector::from_fn(|k, _| (w[k] - b[k]) as f64))
}

/// A sampled head motion from per-sample estimates and their calibrated samples (one
/// each, same order): see the module documentation. The angular velocity of sample `i`
/// from orientations is taken forward, from `i` to `i + 1`, and backward at the last
/// sample.
pub fn sampled_motion(
    name: &str,
    estimates: &[MotionEstimate],
    samples: &[ImuSample],
    rates: RateSource,
) -> Result<SampledMotion, SampledError> {
    if estimates.len() != samples.len() {
        return Err(SampledError::EstimateCountMismatch {
            name: name.into(),
            estimates: estimates.len(),
            samples: samples.len(),
        });
    }
    let quats: Vec<UnitQuat> = estimates.iter().map(orientation).collect();
    let n = quats.len();
    let from_orientation = |i: usize| {
        if n < 2 {
            return Vector::zeros();
        }
        let (a, b) = if i + 1 < n { (i, i + 1) } else { (i - 1, i) };
        angular_velocity(&quats[a], &quats[b], estimates[b].t_s - estimates[a].t_s)
    };
    let mut out = Vec::with_capacity(n);
    let mut last_f = Vector::new(0.0, 0.0, STANDARD_GRAVITY_MPS2);
    for (i, (e, s)) in estimates.iter().zip(samples).enumerate() {
        let gyro = match rates {
            RateSource::GyroMinusBias => gyro_minus_bias(s, e),
            RateSource::OrientationChange => None,
        };
        let omega = gyro.unwrap_or_else(|| from_orientation(i));
        let f = Vector::from(s.acc_mps2.map(|v| v as f64));
        if f.iter().all(|v| v.is_finite()) {
            last_f = f;
        }
        out.push(MotionSample::from_quat(e.t_s, &quats[i], omega, last_f));
    }
    SampledMotion::new(name, out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{exp_map, UnitQuat};
    use crate::motion::HeadMotion;
    use vestib_firmware::{Quat, SampleFlags};

    fn sample(t_s: f64, acc: [f32; 3], gyro: Option<[f32; 3]>) -> ImuSample {
        ImuSample {
            t_s,
            acc_mps2: acc,
            gyro_rad_s: gyro,
            flags: SampleFlags::NONE,
        }
    }

    #[test]
    fn leveling_rotation_puts_up_on_earth_z_with_no_yaw() {
        for up in [[0.3, -0.2, 0.9], [0.0, 0.0, 2.0], [-0.7, 0.7, 0.1]] {
            let up = Vector::from(up);
            let r = leveling_rotation(&up);
            assert!((r * up.normalize() - Vector::z()).norm() < 1e-15, "{up:?}");
            // No yaw: the nose stays in the earth's x-z plane.
            assert!((r * Vector::x())[1].abs() < 1e-15, "{up:?}");
        }
        let e = MotionEstimate::from_up(0.0, [0.0, 0.6, 0.8], SampleFlags::NONE);
        let q = orientation(&e);
        assert!(q.w >= 0.0);
        let want = leveling_rotation(&Vector::from(e.up.map(f64::from)));
        assert!(
            (q.to_rotation_matrix().matrix() - want.matrix())
                .abs()
                .max()
                < 1e-12
        );
    }

    #[test]
    fn angular_velocity_inverts_a_constant_rate() {
        let a = crate::math::rotation_zyx(0.4, -0.2, 0.7);
        let w = Vector::new(0.3, -1.1, 0.5);
        let dt = 0.005;
        let b = a * exp_map(&(w * dt));
        let got = angular_velocity(
            &UnitQuat::from_rotation_matrix(&a),
            &UnitQuat::from_rotation_matrix(&b),
            dt,
        );
        assert!((got - w).norm() < 1e-9, "{got:?}");
        assert_eq!(
            angular_velocity(&UnitQuat::identity(), &UnitQuat::identity(), 0.0),
            Vector::zeros()
        );
    }

    #[test]
    fn fusion_rates_are_gyro_minus_bias_and_bad_samples_hold_the_force() {
        let q = Quat {
            w: 1.0,
            x: 0.0,
            y: 0.0,
            z: 0.0,
        };
        let est = |t_s: f64| MotionEstimate {
            orientation: Some(q),
            gyro_bias_rad_s: Some([0.01, 0.0, -0.02]),
            ..MotionEstimate::from_up(t_s, [0.0, 0.0, 1.0], SampleFlags::NONE)
        };
        let estimates = [est(0.0), est(0.01), est(0.02)];
        let samples = [
            sample(0.0, [0.0, 0.0, 9.8], Some([0.11, 0.0, 0.08])),
            sample(0.01, [f32::NAN, 0.0, 9.8], Some([f32::NAN, 0.0, 0.0])),
            sample(0.02, [1.0, 0.0, 9.7], Some([0.11, 0.2, 0.08])),
        ];
        let m = sampled_motion("t", &estimates, &samples, RateSource::GyroMinusBias).unwrap();
        let s = m.samples();
        assert!((s[0].omega_rad_s - Vector::new(0.1, 0.0, 0.1)).norm() < 1e-7);
        // The non-finite gyro falls back to the (still) orientation; the non-finite
        // force holds the last finite one.
        assert_eq!(s[1].omega_rad_s, Vector::zeros());
        assert_eq!(s[1].specific_force_mps2, s[0].specific_force_mps2);
        assert!((s[2].specific_force_mps2[0] - 1.0).abs() < 1e-12);
        // Without the fused gyro, rates come from the orientation only.
        let m = sampled_motion("t", &estimates, &samples, RateSource::OrientationChange).unwrap();
        assert_eq!(m.state(0.0).omega_rad_s, Vector::zeros());
        let e =
            sampled_motion("t", &estimates[..2], &samples, RateSource::GyroMinusBias).unwrap_err();
        assert!(
            e.to_string().contains("2 head-motion estimates but 3"),
            "{e}"
        );
    }
}
