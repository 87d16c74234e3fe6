//! The head-motion pipeline, one sample at a time: calibration -> estimator (Mahony
//! fusion with a gyroscope, accelerometer tilt without, as `vestib motion --method
//! auto` chooses) -> with a scene, the canals stepped to the sample's time.

use super::{Layout, SerialError, WireSample};
use crate::motion::{calibration_for, CalibrationOverrides, MotionError};
use crate::recording::{Recording, RecordingMeta};
use std::path::{Path, PathBuf};
use vestib_firmware::motion::{MahonyParams, TiltParams};
use vestib_firmware::{
    AccelerometerTilt, Calibration, HeadMotionEstimator, MahonyFusion, MotionEstimate,
};
use vestib_sim::live::{LiveCanal, LiveCanals};
use vestib_sim::math::{UnitQuat, Vector};
use vestib_sim::motion::estimated;

/// The firmware calibration for a stream of `layout`, with the same checks and messages
/// as for a recording (volts and counts need an offset and a sensitivity). The units
/// are the layout's; `overrides` gives offsets, sensitivities and placement.
pub fn calibration(
    port: &str,
    layout: Layout,
    overrides: &CalibrationOverrides,
) -> Result<Calibration, MotionError> {
    let rec = Recording {
        source: PathBuf::from(port),
        meta: RecordingMeta {
            acc_unit: Some(layout.acc_unit),
            gyro_unit: layout.gyro_unit,
            ..RecordingMeta::default()
        },
        gyro: layout.gyro_unit.map(|_| Vec::new()),
        ..Recording::default()
    };
    let overrides = CalibrationOverrides {
        acc_unit: None,
        gyro_unit: None,
        ..overrides.clone()
    };
    calibration_for(&rec, &overrides)
}

/// The head now, from the latest sample.
#[derive(Clone, Copy, Debug)]
pub struct HeadNow {
    pub t_s: f64,
    pub pitch_deg: f64,
    pub roll_deg: f64,
    /// `fusion` or `tilt`.
    pub method: &'static str,
}

/// Calibration, estimator and (optionally) canals for one stream layout.
pub struct LiveHead {
    layout: Layout,
    calibration: Calibration,
    estimator: Box<dyn HeadMotionEstimator>,
    last: Option<MotionEstimate>,
    /// The previous orientation (time, quaternion), for the angular velocity of
    /// tilt-only estimates.
    prev_q: Option<(f64, UnitQuat)>,
    canals: Option<LiveCanals>,
    /// Why the canals stopped, if they did.
    pub canal_error: Option<String>,
}

impl LiveHead {
    pub fn new(
        port: &str,
        layout: Layout,
        overrides: &CalibrationOverrides,
        canals: Option<LiveCanals>,
    ) -> Result<Self, MotionError> {
        let calibration = calibration(port, layout, overrides)?;
        let estimator: Box<dyn HeadMotionEstimator> = match layout.gyro_unit {
            Some(_) => Box::new(MahonyFusion::new(MahonyParams::default())),
            None => Box::new(AccelerometerTilt::new(TiltParams::default())),
        };
        Ok(Self {
            layout,
            calibration,
            estimator,
            last: None,
            prev_q: None,
            canals,
            canal_error: None,
        })
    }

    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// One sample of this head's layout through the pipeline.
    pub fn push(&mut self, s: &WireSample) {
        let gyro = s.gyro.map(|(_, g)| g.to_f32());
        let imu = self.calibration.apply(s.t_s, s.acc.to_f32(), gyro);
        let mut latest = None;
        self.estimator.process(&imu, &mut |e| latest = Some(e));
        let Some(e) = latest else {
            return;
        };
        self.last = Some(e);
        if self.canals.is_none() {
            return;
        }
        let q = estimated::orientation(&e);
        let omega = estimated::gyro_minus_bias(&imu, &e).unwrap_or_else(|| match self.prev_q {
            Some((t0, q0)) => estimated::angular_velocity(&q0, &q, e.t_s - t0),
            None => Vector::zeros(),
        });
        self.prev_q = Some((e.t_s, q));
        if let Some(c) = self.canals.as_mut() {
            if let Err(err) = c.step(e.t_s, q, omega) {
                self.canal_error = Some(err.to_string());
                self.canals = None;
            }
        }
    }

    pub fn head(&self) -> Option<HeadNow> {
        self.last.map(|e| HeadNow {
            t_s: e.t_s,
            pitch_deg: (e.pitch_rad as f64).to_degrees(),
            roll_deg: (e.roll_rad as f64).to_degrees(),
            method: self.estimator.name(),
        })
    }

    /// Each canal's cupula now (empty without a scene or before the first sample).
    pub fn canals(&self) -> Vec<LiveCanal> {
        self.canals.as_ref().map(|c| c.canals()).unwrap_or_default()
    }

    pub fn has_scene(&self) -> bool {
        self.canals.is_some()
    }
}

/// The scene's canals for `--scene`.
pub fn load_scene(path: &Path) -> Result<LiveCanals, SerialError> {
    LiveCanals::from_scene_file(path).map_err(|source| SerialError::Scene {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::serial::Triple;
    use vestib_firmware::{AccUnit, GyroUnit};

    fn sample(t_s: f64, acc: [f32; 3], gyro: Option<[f32; 3]>) -> WireSample {
        WireSample {
            seq: None,
            t_s,
            acc_unit: AccUnit::G,
            acc: Triple::F32(acc),
            gyro: gyro.map(|g| (GyroUnit::DegPerS, Triple::F32(g))),
        }
    }

    #[test]
    fn tilt_without_gyro_and_fusion_with() {
        let layout = Layout {
            acc_unit: AccUnit::G,
            gyro_unit: None,
        };
        let mut h = LiveHead::new("p", layout, &CalibrationOverrides::default(), None).expect("g");
        // Nose down 30 deg: up = (-sin 30, 0, cos 30).
        let s30 = 0.5f32;
        let c30 = 0.75f32.sqrt();
        h.push(&sample(0.0, [-s30, 0.0, c30], None));
        let now = h.head().expect("estimate");
        assert_eq!(now.method, "tilt");
        assert!((now.pitch_deg - 30.0).abs() < 0.01, "{now:?}");
        let layout = Layout {
            acc_unit: AccUnit::G,
            gyro_unit: Some(GyroUnit::DegPerS),
        };
        let mut h = LiveHead::new("p", layout, &CalibrationOverrides::default(), None).expect("g");
        for i in 0..400 {
            h.push(&sample(i as f64 * 0.005, [0.0, 0.0, 1.0], Some([0.0; 3])));
        }
        let now = h.head().expect("estimate");
        assert_eq!(now.method, "fusion");
        assert!(
            now.pitch_deg.abs() < 0.01 && now.roll_deg.abs() < 0.01,
            "{now:?}"
        );
    }

    #[test]
    fn volts_need_offset_and_sensitivity() {
        let layout = Layout {
            acc_unit: AccUnit::Volts,
            gyro_unit: None,
        };
        let e = calibration("/dev/ttyUSB0", layout, &CalibrationOverrides::default())
            .expect_err("volts")
            .to_string();
        assert!(e.contains("--acc-offset"), "{e}");
        let flags = CalibrationOverrides {
            acc_offset: Some([1.5; 3]),
            acc_sensitivity: Some([0.3; 3]),
            ..CalibrationOverrides::default()
        };
        assert!(calibration("/dev/ttyUSB0", layout, &flags).is_ok());
    }
}
