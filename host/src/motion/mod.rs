//! The head-motion pipeline over a whole recording: raw samples -> calibration
//! ([`calibration`]) -> one estimator ([`run_motion`]) -> a table of estimates and a
//! [`summary`]; `crate::output::motion` writes them as CSV and plots.

pub mod calibration;
pub mod sampled;
pub mod summary;
mod units_check;

pub use calibration::{calibration_for, CalibrationOverrides, MotionError};
pub use sampled::sampled_motion;
pub use summary::{summarize, MotionSummary};

use crate::recording::Recording;
use vestib_firmware::filter::{Biquad3, BiquadKind, ButterworthParams};
use vestib_firmware::motion::{MahonyParams, PendulumParams, TiltParams};
use vestib_firmware::{
    AccelerometerTilt, Calibration, HeadMotionEstimator, MahonyFusion, MotionEstimate,
    PlanarPendulum,
};

/// Which estimator to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Fusion when the recording has gyroscope columns, else tilt.
    Auto,
    /// Pitch and roll from the direction of the specific force.
    Tilt,
    /// The thesis' planar flexion-extension model (pivot radius from the recording or
    /// `--pivot-radius-m`).
    Pendulum,
    /// Gyroscope + accelerometer (Mahony) fusion: full orientation.
    Fusion,
}

crate::named!(Method, "head-motion method", {
    Auto => "auto",
    Tilt => "tilt",
    Pendulum => "pendulum",
    Fusion => "fusion",
});

/// Everything the pipeline needs besides the samples.
#[derive(Clone, Debug)]
pub struct MotionConfig {
    pub method: Method,
    pub calibration: Calibration,
    /// Butterworth low-pass on the calibrated accelerometer before the estimator,
    /// -3 dB cut-off in Hz; `None` for none.
    pub lowpass_hz: Option<f32>,
    pub tilt: TiltParams,
    pub pendulum: PendulumParams,
    pub mahony: MahonyParams,
}

/// How to estimate head motion from a recording (the settings of `vestib motion`).
#[derive(Clone, Debug)]
pub struct MotionSettings {
    /// The estimator.
    pub method: Method,
    /// Calibration over the recording's metadata.
    pub calibration: CalibrationOverrides,
    /// Pendulum: pivot-to-sensor radius R_P, m; default the recording's
    /// `pivot_radius_m`, else 0.20.
    pub pivot_radius_m: Option<f64>,
    /// Pendulum: pivot-to-point radius R_Q of the reported displacement, m.
    pub point_radius_m: f64,
    /// Butterworth low-pass of the calibrated accelerometer, -3 dB in Hz.
    pub lowpass_hz: Option<f32>,
}

/// The head-motion pipeline of a recording: its calibration (metadata and
/// overrides), the estimator's parameters, and every sample through both.
pub fn estimate(rec: &Recording, s: &MotionSettings) -> Result<MotionRun, MotionError> {
    let calibration = calibration_for(rec, &s.calibration)?;
    let unit_warnings = checked_units(rec, &calibration, &s.calibration)?;
    let pivot = s.pivot_radius_m.or(rec.meta.pivot_radius_m).unwrap_or(0.20);
    for (flag, value) in [
        ("--pivot-radius-m", pivot),
        ("--point-radius-m", s.point_radius_m),
    ] {
        if !(value.is_finite() && value > 0.0 && value < 2.0) {
            return Err(MotionError::Radius { flag, value });
        }
    }
    let cfg = MotionConfig {
        method: s.method,
        calibration,
        lowpass_hz: s.lowpass_hz,
        tilt: TiltParams::default(),
        pendulum: PendulumParams {
            sensor_radius_m: pivot as f32,
            point_radius_m: s.point_radius_m as f32,
            ..Default::default()
        },
        mahony: MahonyParams::default(),
    };
    let mut run = run_motion(rec, &cfg)?;
    run.warnings = unit_warnings;
    Ok(run)
}

/// [`check_units`](calibration::check_units) of a recording with its calibration:
/// the declared units against the data.
pub fn checked_units(
    rec: &Recording,
    calibration: &vestib_firmware::Calibration,
    o: &CalibrationOverrides,
) -> Result<Vec<String>, MotionError> {
    match o.acc_unit.or(rec.meta.acc_unit) {
        Some(unit) => calibration::check_units(rec, calibration, unit, o.force_unit),
        None => Ok(Vec::new()),
    }
}

/// The estimates of a recording, one per sample, and what was noticed on the way.
pub struct MotionRun {
    /// The method that ran (never `Auto`).
    pub method: Method,
    pub estimates: Vec<MotionEstimate>,
    pub has_gyro: bool,
    /// Gyro magnitude per sample (rad/s, calibrated), when present.
    pub gyro_norm_rad_s: Option<Vec<f32>>,
    /// What the run kept going past (a unit forced with `--force-unit`).
    pub warnings: Vec<String>,
}

/// Runs calibration and the chosen estimator over every sample.
pub fn run_motion(rec: &Recording, cfg: &MotionConfig) -> Result<MotionRun, MotionError> {
    let has_gyro = rec.gyro.is_some();
    let method = match cfg.method {
        Method::Auto if has_gyro => Method::Fusion,
        Method::Auto => Method::Tilt,
        Method::Fusion if !has_gyro => {
            return Err(MotionError::NoGyro {
                source_path: rec.source.clone(),
            })
        }
        m => m,
    };
    let mut est: Box<dyn HeadMotionEstimator> = match method {
        Method::Tilt => Box::new(AccelerometerTilt::new(cfg.tilt)),
        Method::Pendulum => Box::new(PlanarPendulum::<256>::new(cfg.pendulum)),
        Method::Fusion => Box::new(MahonyFusion::new(cfg.mahony)),
        Method::Auto => unreachable!("resolved above"),
    };
    let mut lowpass = match cfg.lowpass_hz {
        Some(cutoff_hz) => {
            let rate_hz = rec
                .meta
                .rate_hz
                .or_else(|| crate::recording::median_step_s(&rec.t_s).map(|h| 1.0 / h))
                .ok_or_else(|| MotionError::NoRate {
                    source_path: rec.source.clone(),
                })?;
            let p = ButterworthParams {
                kind: BiquadKind::LowPass,
                cutoff_hz,
                rate_hz: rate_hz as f32,
            };
            Some(Biquad3::butterworth(p).map_err(|e| MotionError::Filter {
                source_path: rec.source.clone(),
                message: e.to_string(),
            })?)
        }
        None => None,
    };
    let mut estimates = Vec::with_capacity(rec.t_s.len());
    let mut gyro_norm = has_gyro.then(|| Vec::with_capacity(rec.t_s.len()));
    for i in 0..rec.t_s.len() {
        let acc = rec.acc[i].map(|v| v as f32);
        let gyro = rec.gyro.as_ref().map(|g| g[i].map(|v| v as f32));
        let mut s = cfg.calibration.apply(rec.t_s[i], acc, gyro);
        if let Some(f) = lowpass.as_mut() {
            s.acc_mps2 = f.update(s.acc_mps2);
        }
        if let (Some(n), Some(w)) = (gyro_norm.as_mut(), s.gyro_rad_s) {
            n.push((w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt());
        }
        est.process(&s, &mut |e| estimates.push(e));
    }
    est.finish(&mut |e| estimates.push(e));
    Ok(MotionRun {
        method,
        estimates,
        has_gyro,
        gyro_norm_rad_s: gyro_norm,
        warnings: Vec::new(),
    })
}

/// Angular velocity per estimate for plots and the summary, deg/s: the gyro magnitude
/// when there is one, the pendulum's w', or else the rate of change of the up-vector.
pub fn angular_rate_dps(run: &MotionRun) -> Vec<f64> {
    if let Some(g) = &run.gyro_norm_rad_s {
        return g.iter().map(|w| (*w as f64).to_degrees()).collect();
    }
    let e = &run.estimates;
    if e.first().is_some_and(|e| e.pendulum.is_some()) {
        return e
            .iter()
            .map(|e| {
                e.pendulum
                    .map(|p| (p.angvel_rad_s as f64).to_degrees())
                    .unwrap_or(0.0)
            })
            .collect();
    }
    let mut out = vec![0.0; e.len()];
    for i in 1..e.len() {
        let dt = e[i].t_s - e[i - 1].t_s;
        if dt > 0.0 {
            let ang = vestib_firmware::math::angle_between(e[i].up, e[i - 1].up) as f64;
            out[i] = ang.to_degrees() / dt;
        }
    }
    out
}
