//! A recording as head motion for the canal simulator: calibration, the head-motion
//! estimator, then `vestib_sim::motion::estimated::sampled_motion` (orientation from
//! the estimator, angular velocity from the bias-corrected gyroscope for fusion or else
//! from the change of orientation, specific force from the calibrated accelerometer).
//! `vestib replay`, `vestib simulate` of a scene whose motion is a recording, the
//! tests and the benchmarks all take this one path.

use super::MotionRun;
use super::{calibration_for, run_motion, CalibrationOverrides, Method, MotionConfig, MotionError};
use crate::recording::Recording;
use vestib_firmware::motion::{MahonyParams, PendulumParams, TiltParams};
use vestib_firmware::ImuSample;
use vestib_sim::motion::estimated::{self, RateSource};
use vestib_sim::motion::SampledMotion;

/// The head motion of `rec` by `method`, and the estimator's run it came from. The
/// pendulum's pivot radius is the recording's `pivot_radius_m`, else 0.2 m.
pub fn sampled_motion(
    rec: &Recording,
    method: Method,
    overrides: &CalibrationOverrides,
    lowpass_hz: Option<f32>,
) -> Result<(SampledMotion, MotionRun), MotionError> {
    let calibration = calibration_for(rec, overrides)?;
    let unit_warnings = super::checked_units(rec, &calibration, overrides)?;
    let pivot = rec.meta.pivot_radius_m.unwrap_or(0.2) as f32;
    let cfg = MotionConfig {
        method,
        calibration,
        lowpass_hz,
        tilt: TiltParams::default(),
        pendulum: PendulumParams {
            sensor_radius_m: pivot,
            ..Default::default()
        },
        mahony: MahonyParams::default(),
    };
    let mut run = run_motion(rec, &cfg)?;
    run.warnings = unit_warnings;
    let samples: Vec<ImuSample> = (0..run.estimates.len())
        .map(|i| {
            cfg.calibration.apply(
                rec.t_s[i],
                rec.acc[i].map(|v| v as f32),
                rec.gyro.as_ref().map(|g| g[i].map(|v| v as f32)),
            )
        })
        .collect();
    let rates = if run.method == Method::Fusion {
        RateSource::GyroMinusBias
    } else {
        RateSource::OrientationChange
    };
    let name = format!("{} ({})", rec.source.display(), run.method.name());
    let motion = estimated::sampled_motion(&name, &run.estimates, &samples, rates)?;
    Ok((motion, run))
}
