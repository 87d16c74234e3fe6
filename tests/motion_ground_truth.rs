//! Head motion against exact ground truth.
//!
//! Synthetic recordings are generated from known kinematics (minimum-jerk postures
//! about a neck pivot, specific force from second differences of the sensor position
//! plus gravity) and run through the same calibration and estimators as `vestib
//! motion`. The thesis' flexion-extension (Contribution II: -40, +52, 0 deg with
//! reversals near 1.2 s and 3.2 s) checks the planar pendulum; a slow posture sequence
//! checks tilt. Errors are RMS over every sample unless stated.

use crate::util::{angle_deg, rms};
use vestib::motion::{self, CalibrationOverrides, Method, MotionConfig};
use vestib::synth::{synthesize, Maneuver, SensorModel, Synthetic};
use vestib_firmware::calibrate::{SixPositionCalibrator, SixPositionParams};
use vestib_firmware::motion::{MahonyParams, PendulumParams, TiltParams};
use vestib_firmware::Calibration;

fn config(method: Method, calibration: Calibration) -> MotionConfig {
    MotionConfig {
        method,
        calibration,
        lowpass_hz: None,
        tilt: TiltParams::default(),
        pendulum: PendulumParams::default(),
        mahony: MahonyParams::default(),
    }
}

fn nominal_calibration(s: &Synthetic) -> Calibration {
    motion::calibration_for(&s.recording, &CalibrationOverrides::default()).unwrap()
}

/// Six-position calibration from a synthetic calibration recording of the same sensor.
fn six_position(sensor: &SensorModel) -> Calibration {
    let cal_rec = synthesize(Maneuver::SixPosition, sensor, 0.0).unwrap();
    let mut six = SixPositionCalibrator::new(SixPositionParams {
        nominal_offset: 1.5,
        nominal_sensitivity: 0.3,
        ..Default::default()
    });
    for v in &cal_rec.recording.acc {
        six.push(v.map(|x| x as f32));
    }
    six.finish_segment();
    let mut cal = nominal_calibration(&cal_rec);
    cal.acc = six.solve().expect("all six postures found");
    cal
}

fn pendulum_rms_deg(s: &Synthetic, cal: Calibration) -> f64 {
    let run = motion::run_motion(&s.recording, &config(Method::Pendulum, cal)).unwrap();
    assert_eq!(run.estimates.len(), s.truth.len());
    rms(run.estimates.iter().zip(&s.truth).map(|(e, t)| {
        assert_eq!(e.t_s, (t.t_s * 1e6).round() / 1e6);
        (e.pendulum.unwrap().angle_rad as f64 - t.angle_rad).to_degrees()
    }))
}

#[test]
fn pendulum_recovers_noiseless_flexion_extension() {
    let s = synthesize(Maneuver::FlexionExtension, &SensorModel::default(), 0.2).unwrap();
    let err = pendulum_rms_deg(&s, nominal_calibration(&s));
    println!("pendulum, noiseless flexion-extension: {err:.4} deg RMS");
    assert!(err < 0.1, "{err} deg RMS");
    // The thesis' eq. 1 displacement of Q at R_Q = 0.2 m follows from the angle.
    let run = motion::run_motion(
        &s.recording,
        &config(Method::Pendulum, nominal_calibration(&s)),
    )
    .unwrap();
    let disp_err = rms(run.estimates.iter().zip(&s.truth).map(|(e, t)| {
        let p = e.pendulum.unwrap();
        ((p.disp_y_m as f64 - 0.2 * t.angle_rad.sin()).powi(2)
            + (p.disp_z_m as f64 - 0.2 * t.angle_rad.cos()).powi(2))
        .sqrt()
    }));
    println!("pendulum, displacement of Q: {:.4} mm RMS", disp_err * 1e3);
    // 0.1 deg at R_Q = 0.2 m is 0.35 mm of arc.
    assert!(disp_err < 0.2 * 0.1f64.to_radians(), "{disp_err} m");
}

#[test]
fn pendulum_with_noise_offsets_and_gain_errors_after_six_position_calibration() {
    let sensor = SensorModel {
        noise_g: 0.01,
        offset_error_g: 0.05,
        gain_error: 0.03,
        seed: 7,
        ..Default::default()
    };
    let s = synthesize(Maneuver::FlexionExtension, &sensor, 0.2).unwrap();
    let calibrated = pendulum_rms_deg(&s, six_position(&sensor));
    let uncalibrated = pendulum_rms_deg(&s, nominal_calibration(&s));
    println!(
        "pendulum, 0.01 g noise, offsets <= 0.05 g, gains <= 3 %: {calibrated:.3} deg RMS \
         after six-position calibration, {uncalibrated:.3} deg with the nominal one"
    );
    assert!(calibrated < 1.5, "{calibrated} deg RMS");
}

fn still_tilt_rms_deg(s: &Synthetic, cal: Calibration) -> (f64, usize) {
    let run = motion::run_motion(&s.recording, &config(Method::Tilt, cal)).unwrap();
    // Still samples: the truth's angular velocity is zero and was zero for the
    // filter's settling time (0.5 s = 10 time constants) before.
    let rate = s.recording.meta.rate_hz.unwrap();
    let settle = (0.5 * rate) as usize;
    let still: Vec<bool> = s
        .truth
        .iter()
        .map(|t| t.omega_rad_s.iter().all(|w| w.abs() < 1e-9))
        .collect();
    let errs: Vec<f64> = (settle..s.truth.len())
        .filter(|&i| still[i - settle..=i].iter().all(|&b| b))
        .map(|i| {
            let u = run.estimates[i].up;
            angle_deg([u[0] as f64, u[1] as f64, u[2] as f64], s.truth[i].up)
        })
        .collect();
    (rms(errs.iter().copied()), errs.len())
}

#[test]
fn tilt_on_still_postures() {
    let clean = synthesize(Maneuver::Postures, &SensorModel::default(), 0.2).unwrap();
    let (err, n) = still_tilt_rms_deg(&clean, nominal_calibration(&clean));
    println!("tilt, noiseless still postures: {err:.5} deg RMS over {n} samples");
    assert!(n > 4000, "{n}");
    assert!(err < 0.5, "{err}");

    let sensor = SensorModel {
        noise_g: 0.01,
        offset_error_g: 0.05,
        gain_error: 0.03,
        seed: 3,
        ..Default::default()
    };
    let noisy = synthesize(Maneuver::Postures, &sensor, 0.2).unwrap();
    let (err, n) = still_tilt_rms_deg(&noisy, six_position(&sensor));
    let (raw, _) = still_tilt_rms_deg(&noisy, nominal_calibration(&noisy));
    println!(
        "tilt, 0.01 g noise + sensor errors, still postures: {err:.3} deg RMS after \
         six-position calibration ({raw:.3} deg uncalibrated), {n} samples"
    );
    assert!(err < 0.5, "{err}");
}

#[test]
fn fusion_tracks_the_posture_sequence_with_a_gyroscope() {
    let sensor = SensorModel {
        gyro: true,
        noise_g: 0.01,
        gyro_noise_dps: 0.1,
        ..Default::default()
    };
    let s = synthesize(Maneuver::Postures, &sensor, 0.2).unwrap();
    let run =
        motion::run_motion(&s.recording, &config(Method::Auto, nominal_calibration(&s))).unwrap();
    assert_eq!(run.method, Method::Fusion);
    let err = rms(run
        .estimates
        .iter()
        .zip(&s.truth)
        .skip(200)
        .map(|(e, t)| angle_deg([e.up[0] as f64, e.up[1] as f64, e.up[2] as f64], t.up)));
    println!("fusion, postures with gyro: {err:.3} deg RMS (up-vector, after 1 s)");
    assert!(err < 1.0, "{err}");
}
