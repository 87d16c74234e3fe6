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
use vestib_sim::live::LiveCanals;
use vestib_sim::math::{UnitQuat, Vector};
use vestib_sim::motion::estimated;
use vestib_sim::motion::sampled::MotionSample;
use vestib_sim::simulation::CanalReading;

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

/// A sample waiting for the next one before the canals are stepped to it.
#[derive(Clone, Copy, Debug)]
struct Held {
    t_s: f64,
    q: UnitQuat,
    /// Bias-corrected gyroscope rate, rad/s (fusion only).
    gyro: Option<Vector>,
    force: Vector,
}

/// The canals were stepped to this sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CanalStep {
    /// Device time, s.
    pub t_s: f64,
    /// The head's angular speed there, deg/s.
    pub head_speed_dps: f64,
}

/// Calibration, estimator and (optionally) canals for one stream layout.
pub struct LiveHead {
    layout: Layout,
    calibration: Calibration,
    estimator: Box<dyn HeadMotionEstimator>,
    last: Option<MotionEstimate>,
    /// The latest sample, held until the next one gives its angular velocity (for a
    /// tilt-only estimate, from the change of orientation to the next sample, as a
    /// replay takes it): the canals run one sample behind.
    held: Option<Held>,
    /// The last sample the canals were stepped to (time, orientation).
    stepped: Option<(f64, UnitQuat)>,
    /// The last finite specific force, head frame, m/s^2 (held over bad samples).
    force: Vector,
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
            held: None,
            stepped: None,
            force: Vector::new(0.0, 0.0, vestib_sim::constants::STANDARD_GRAVITY_MPS2),
            canals,
            canal_error: None,
        })
    }

    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// One sample of this head's layout through the pipeline. With a scene, the canals
    /// are stepped to the previous sample; what was stepped is returned.
    pub fn push(&mut self, s: &WireSample) -> Option<CanalStep> {
        let gyro = s.gyro.map(|(_, g)| g.to_f32());
        let imu = self.calibration.apply(s.t_s, s.acc.to_f32(), gyro);
        let mut latest = None;
        self.estimator.process(&imu, &mut |e| latest = Some(e));
        let e = latest?;
        self.last = Some(e);
        self.canals.as_ref()?;
        let f = Vector::from(imu.acc_mps2.map(f64::from));
        if f.iter().all(|v| v.is_finite()) {
            self.force = f;
        }
        let next = Held {
            t_s: e.t_s,
            q: estimated::orientation(&e),
            gyro: estimated::gyro_minus_bias(&imu, &e),
            force: self.force,
        };
        let held = self.held.replace(next)?;
        let omega = held
            .gyro
            .unwrap_or_else(|| estimated::angular_velocity(&held.q, &next.q, next.t_s - held.t_s));
        self.step_canals(&held, omega)
    }

    /// The end of the stream: the canals are stepped to the last sample (its angular
    /// velocity, without a gyroscope, from the change since the one before).
    pub fn finish(&mut self) -> Option<CanalStep> {
        let held = self.held.take()?;
        let omega = held.gyro.unwrap_or_else(|| match self.stepped {
            Some((t0, q0)) => estimated::angular_velocity(&q0, &held.q, held.t_s - t0),
            None => Vector::zeros(),
        });
        self.step_canals(&held, omega)
    }

    fn step_canals(&mut self, held: &Held, omega: Vector) -> Option<CanalStep> {
        let c = self.canals.as_mut()?;
        let sample = MotionSample::from_quat(held.t_s, &held.q, omega, held.force);
        if let Err(err) = c.step(sample) {
            self.canal_error = Some(err.to_string());
            self.canals = None;
            return None;
        }
        self.stepped = Some((held.t_s, held.q));
        Some(CanalStep {
            t_s: held.t_s,
            head_speed_dps: omega.norm().to_degrees(),
        })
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
    pub fn canals(&self) -> Vec<CanalReading> {
        self.canals.as_ref().map(|c| c.canals()).unwrap_or_default()
    }

    /// Cupula apex deflection per m^3 (with a scene, after the first sample).
    pub fn apex_per_volume_m_per_m3(&self) -> Option<f64> {
        self.canals.as_ref()?.apex_per_volume_m_per_m3()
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
