//! Gyro fusion on real IMU recordings against the device's own orientation, compared
//! with x-io's Fusion AHRS (PyPI `imufusion`) on the same files with the same metric.
//!
//! Metric (as in `tests/peer/imufusion_up_error.py`, whose output is the fixture
//! `tests/fixtures/imufusion_up_error.json`): the angle between the estimated up-vector
//! in the sensor frame and the up-vector of the device quaternion with the nearest
//! time stamp, RMS over the samples at least 2 s after the first. The NGIMU file stores
//! earth-to-sensor quaternions (checked here from the gyroscope, not assumed), so they
//! are conjugated before use; the x-IMU3 file stores sensor-to-earth.

use crate::util::{angle_deg, rms, shared_data, workspace_root};
use std::path::Path;
use vestib::motion::{self, CalibrationOverrides, Method, MotionConfig, MotionRun};
use vestib::recording::{read_recording, ReadOptions, Recording};
use vestib_firmware::motion::{MahonyParams, PendulumParams, TiltParams};

struct DeviceQuat {
    t_s: Vec<f64>,
    q: Vec<[f64; 4]>,
}

fn read_device_quaternions(path: &Path, time_scale: f64) -> DeviceQuat {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = DeviceQuat {
        t_s: Vec::new(),
        q: Vec::new(),
    };
    for line in text.lines().skip(1).filter(|l| !l.trim().is_empty()) {
        let v: Vec<f64> = line.split(',').map(|s| s.trim().parse().unwrap()).collect();
        out.t_s.push(v[0] * time_scale);
        out.q.push([v[1], v[2], v[3], v[4]]);
    }
    out
}

fn up_of(q: [f64; 4]) -> [f64; 3] {
    let [w, x, y, z] = q;
    let u = [
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    ];
    let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
    u.map(|c| c / n)
}

fn conj(q: [f64; 4]) -> [f64; 4] {
    [q[0], -q[1], -q[2], -q[3]]
}

/// Median cosine between the gyro and the rotation axis of consecutive device
/// quaternions read as sensor-to-earth (body-frame increment q_k^-1 q_k+1), over
/// samples turning faster than 20 deg/s: +1 if the file is sensor-to-earth, -1 if it
/// is earth-to-sensor.
fn convention_check(rec: &Recording, dev: &DeviceQuat) -> f64 {
    let gyro = rec.gyro.as_ref().unwrap();
    let mut cosines = Vec::new();
    for k in 0..dev.q.len() - 1 {
        let (a, b) = (dev.q[k], dev.q[k + 1]);
        // d = conj(a) * b
        let c = conj(a);
        let d = [
            c[0] * b[0] - c[1] * b[1] - c[2] * b[2] - c[3] * b[3],
            c[0] * b[1] + c[1] * b[0] + c[2] * b[3] - c[3] * b[2],
            c[0] * b[2] - c[1] * b[3] + c[2] * b[0] + c[3] * b[1],
            c[0] * b[3] + c[1] * b[2] - c[2] * b[1] + c[3] * b[0],
        ];
        let axis = if d[0] < 0.0 {
            [-d[1], -d[2], -d[3]]
        } else {
            [d[1], d[2], d[3]]
        };
        let i = nearest(&rec.t_s, dev.t_s[k]);
        let g = gyro[i];
        let gn = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        let an = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        if gn > 20.0 && an > 0.0 {
            cosines.push((axis[0] * g[0] + axis[1] * g[1] + axis[2] * g[2]) / (an * gn));
        }
    }
    cosines.sort_by(f64::total_cmp);
    cosines[cosines.len() / 2]
}

fn nearest(ts: &[f64], t: f64) -> usize {
    let i = ts.partition_point(|&x| x < t);
    if i == 0 {
        0
    } else if i >= ts.len() {
        ts.len() - 1
    } else if (ts[i] - t).abs() < (t - ts[i - 1]).abs() {
        i
    } else {
        i - 1
    }
}

fn up_error_rms(
    rec: &Recording,
    run: &MotionRun,
    dev: &DeviceQuat,
    conjugate: bool,
) -> (f64, usize) {
    let t0 = rec.t_s[0];
    let errs: Vec<f64> = run
        .estimates
        .iter()
        .filter(|e| e.t_s - t0 >= 2.0)
        .map(|e| {
            let q = dev.q[nearest(&dev.t_s, e.t_s)];
            let q = if conjugate { conj(q) } else { q };
            angle_deg([e.up[0] as f64, e.up[1] as f64, e.up[2] as f64], up_of(q))
        })
        .collect();
    (rms(errs.iter().copied()), errs.len())
}

fn run(rec: &Recording, method: Method) -> MotionRun {
    let cal = motion::calibration_for(rec, &CalibrationOverrides::default()).unwrap();
    let cfg = MotionConfig {
        method,
        calibration: cal,
        lowpass_hz: None,
        tilt: TiltParams::default(),
        pendulum: PendulumParams::default(),
        mahony: MahonyParams::default(),
    };
    motion::run_motion(rec, &cfg).unwrap()
}

fn fixture() -> serde_json::Value {
    let path = workspace_root().join("tests/fixtures/imufusion_up_error.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn check(name: &str, sensors: &str, quats: &str, time_scale: f64, expect_conjugate: bool) {
    let test = format!("fusion_vs_imufusion/{name}");
    let (Some(sensors), Some(quats)) = (shared_data(sensors, &test), shared_data(quats, &test))
    else {
        return;
    };
    let rec = read_recording(&sensors, &ReadOptions::default()).unwrap();
    let dev = read_device_quaternions(&quats, time_scale);
    let cos = convention_check(&rec, &dev);
    assert!(
        cos.abs() > 0.8,
        "{name}: quaternion convention unclear (median cos {cos})"
    );
    let conjugate = cos < 0.0;
    assert_eq!(conjugate, expect_conjugate, "{name}: median cos {cos}");
    let fx = fixture();
    let peer = fx["datasets"][name]["imufusion_rms_deg"].as_f64().unwrap();
    let peer_n = fx["datasets"][name]["n_samples_compared"].as_u64().unwrap() as usize;
    let fusion = run(&rec, Method::Fusion);
    let (ours, n) = up_error_rms(&rec, &fusion, &dev, conjugate);
    let (tilt, _) = up_error_rms(&rec, &run(&rec, Method::Tilt), &dev, conjugate);
    let (other, _) = up_error_rms(&rec, &fusion, &dev, !conjugate);
    let accel = fx["datasets"][name]["accel_tilt_rms_deg"].as_f64().unwrap();
    println!(
        "{name}: fusion {ours:.3} deg RMS vs imufusion {peer:.3} ({n} samples); tilt \
         {tilt:.3} deg (raw accelerometer direction {accel:.3}); fusion against the \
         device quaternion read the other way round {other:.3} deg (gyro/quaternion \
         median cos {cos:.3})"
    );
    assert_eq!(n, peer_n, "same samples compared as the peer");
    assert!(
        ours <= peer,
        "{name}: {ours} deg RMS is worse than imufusion's {peer}"
    );
}

#[test]
fn xio3_fusion_no_worse_than_imufusion() {
    check(
        "xio3",
        "imu/xio3/Inertial.csv",
        "imu/xio3/Quaternion.csv",
        1e-6,
        false,
    );
}

#[test]
fn ngimu_fusion_no_worse_than_imufusion() {
    check(
        "ngimu",
        "imu/ngimu/sensors.csv",
        "imu/ngimu/quaternion.csv",
        1.0,
        true,
    );
}
