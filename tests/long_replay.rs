//! A 2 h replay stays finite and its tilt does not drift.
//!
//! Two hours of a 50 Hz 6-axis recording (the head nodding and turning about an oblique
//! axis, 0.3 Hz, 40 deg/s, with 0.01 g and 0.2 deg/s of noise and a 0.5 deg/s gyro bias
//! on every axis) go through `vestib replay`'s path: Mahony fusion, then the six-canal
//! simulator. The up-vector is checked against the truth over the last 10 minutes;
//! yaw, which gravity cannot correct, is reported.

use crate::util::angle_deg;
use rand::{Rng, SeedableRng};
use vestib::motion::{CalibrationOverrides, Method};
use vestib::recording::{Recording, RecordingMeta};
use vestib_firmware::{AccUnit, GyroUnit};
use vestib_sim::geometry::{CanalDimensions, CanalId};
use vestib_sim::math::{quat_wxyz, Vector};
use vestib_sim::motion::kinematics::up_in_head;
use vestib_sim::motion::profiles::{Profile, SinusoidParams};
use vestib_sim::motion::{HeadMotion, ProfileMotion};
use vestib_sim::simulation::{simulate, SimulationSetup};

#[test]
fn two_hour_replay_is_finite_and_tilt_does_not_drift() {
    let (rate, secs) = (50.0, 7200.0);
    let p = Profile::Sinusoid(SinusoidParams {
        amplitude_deg_s: 40.0,
        frequency_hz: 0.3,
        phase_deg: 0.0,
    });
    let truth = ProfileMotion::new(Vector::new(0.6, 0.0, 0.8), p, secs).unwrap();
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let n = (secs * rate) as usize;
    let mut rec = Recording {
        meta: RecordingMeta {
            rate_hz: Some(rate),
            acc_unit: Some(AccUnit::G),
            gyro_unit: Some(GyroUnit::DegPerS),
            ..Default::default()
        },
        gyro: Some(Vec::with_capacity(n)),
        ..Default::default()
    };
    for i in 0..n {
        let t = i as f64 / rate;
        let s = truth.state(t);
        rec.t_s.push(t);
        let f: [f64; 3] = s.specific_force_mps2.into();
        rec.acc
            .push(f.map(|v| v / 9.80665 + rng.gen_range(-0.017..0.017)));
        let w: [f64; 3] = s.omega_rad_s.into();
        rec.gyro
            .as_mut()
            .unwrap()
            .push(w.map(|w| w.to_degrees() + 0.5 + rng.gen_range(-0.35..0.35)));
    }
    let (motion, run) = vestib::motion::sampled_motion(
        &rec,
        Method::Fusion,
        &CalibrationOverrides::default(),
        None,
    )
    .unwrap();
    let (mut worst_tilt, mut last_yaw) = (0.0f64, 0.0f64);
    for (i, e) in run.estimates.iter().enumerate().step_by(50) {
        let r = truth.state(rec.t_s[i]).rotation;
        let up = up_in_head(&r);
        let est = [e.up[0] as f64, e.up[1] as f64, e.up[2] as f64];
        assert!(est.iter().all(|v| v.is_finite()));
        if rec.t_s[i] > secs - 600.0 {
            worst_tilt = worst_tilt.max(angle_deg(est, up.into()));
        }
        // Yaw error: the rotation between the true and the estimated orientation,
        // projected on the vertical.
        let q = e.orientation.unwrap();
        let re = quat_wxyz(q.w as f64, q.x as f64, q.y as f64, q.z as f64).to_rotation_matrix();
        let fe = [re[(0, 0)], re[(1, 0)]];
        let ft = [r[(0, 0)], r[(1, 0)]];
        last_yaw = (ft[0] * fe[1] - ft[1] * fe[0])
            .atan2(ft[0] * fe[0] + ft[1] * fe[1])
            .to_degrees();
    }
    println!("2 h replay: worst tilt error over the last 10 min {worst_tilt:.3} deg; heading drift at the end {last_yaw:.1} deg (gyro bias 0.5 deg/s on each axis)");
    assert!(worst_tilt < 2.0, "{worst_tilt}");
    let setup = SimulationSetup {
        canals: CanalId::ALL.to_vec(),
        cupula: Default::default(),
        dims: CanalDimensions::default(),
        fluid: Default::default(),
        transport: Default::default(),
        utricle: Default::default(),
        otoconia: Vec::new(),
        integrator: Default::default(),
        dt_s: 1.0 / rate,
        duration_s: motion.duration_s(),
        output_every_s: 1.0,
    };
    let out = simulate(&setup, &motion).unwrap();
    assert!(out
        .canals
        .iter()
        .all(|c| c.volume_m3.iter().all(|v| v.is_finite())));
    assert_eq!(out.t_s.len() as f64, secs + 1.0);
}
