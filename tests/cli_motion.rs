//! The real `vestib` binary end to end: `motion` on the bundled recordings (every
//! method), `synth` and `calibrate`, and the errors a user sees on bad input.

use crate::util::{recording, recording_body, run_vestib};
use std::path::Path;

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn header(csv: &Path) -> String {
    std::fs::read_to_string(csv)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string()
}

/// A number printed after `label` in the summary.
fn summary_range(out: &str, label: &str) -> (f64, f64) {
    let line = out
        .lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("{label} in {out}"));
    let nums: Vec<f64> = line[label.len()..]
        .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .filter_map(|s| s.parse().ok())
        .collect();
    (nums[0], nums[1])
}

#[test]
fn pendulum_on_the_flexion_extension_recording() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fe.csv");
    let png = dir.path().join("fe.png");
    let rec = recording("flexion-extension.csv");
    let o = run_vestib(
        dir.path(),
        &[
            "motion",
            rec.to_str().unwrap(),
            "--method",
            "pendulum",
            "--out",
            out.to_str().unwrap(),
            "--plot",
            png.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("method            pendulum"), "{text}");
    // The thesis' range of motion: -40 then +52 deg.
    let (lo, hi) = summary_range(&text, "pendulum angle");
    assert!(
        (lo + 40.0).abs() < 0.1 && (hi - 52.0).abs() < 0.1,
        "{lo} {hi}"
    );
    assert!(text.contains("samples           1101"), "{text}");
    assert_eq!(
        header(&out),
        "t_s,pitch_deg,roll_deg,up_x,up_y,up_z,angle_rad,angvel_rad_s,angacc_rad_s2,disp_y_m,disp_z_m,flags"
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap().lines().count(), 1102);
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert!(bytes.len() > 10_000, "a real plot, not an empty image");
}

#[test]
fn auto_method_uses_fusion_with_a_gyroscope_and_writes_the_quaternion() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.csv");
    let rec = recording("postures-imu.csv");
    let o = run_vestib(
        dir.path(),
        &[
            "motion",
            rec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(j["method"], "fusion");
    assert_eq!(
        header(&out),
        "t_s,pitch_deg,roll_deg,up_x,up_y,up_z,q_w,q_x,q_y,q_z,flags"
    );
    // The posture sequence pitches from -60 to +30 deg.
    let (lo, hi) = (
        j["pitch_range_deg"][0].as_f64().unwrap(),
        j["pitch_range_deg"][1].as_f64().unwrap(),
    );
    assert!(
        (lo + 60.0).abs() < 1.5 && (hi - 30.0).abs() < 1.5,
        "{lo} {hi}"
    );
}

#[test]
fn tilt_on_the_posture_recording_and_svg_plot() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.csv");
    let svg = dir.path().join("t.svg");
    let rec = recording("postures.csv");
    let o = run_vestib(
        dir.path(),
        &[
            "motion",
            rec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--plot",
            svg.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("method            tilt"));
    assert_eq!(header(&out), "t_s,pitch_deg,roll_deg,up_x,up_y,up_z,flags");
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
}

#[test]
fn synth_then_calibrate_then_motion() {
    let dir = tempfile::tempdir().unwrap();
    let six = dir.path().join("six.csv");
    let o = run_vestib(
        dir.path(),
        &[
            "synth",
            "maneuver",
            "six-position",
            "--out",
            six.to_str().unwrap(),
            "--noise-g",
            "0.01",
            "--offset-error-g",
            "0.05",
            "--gain-error",
            "0.03",
            "--seed",
            "11",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.path().join("six.truth.csv").exists());
    let o = run_vestib(dir.path(), &["calibrate", six.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    // Compare with the sensor errors of the same seed, recomputed in-process.
    let sensor = vestib::synth::SensorModel {
        noise_g: 0.01,
        offset_error_g: 0.05,
        gain_error: 0.03,
        seed: 11,
        ..Default::default()
    };
    let truth = vestib::synth::synthesize(vestib::synth::Maneuver::SixPosition, &sensor, 0.0)
        .unwrap()
        .errors;
    for i in 0..3 {
        let off = j["acc_offset"][i].as_f64().unwrap();
        let sens = j["acc_sensitivity"][i].as_f64().unwrap();
        let true_off = 1.5 + 0.3 * truth.offset_g[i];
        let true_sens = 0.3 * (1.0 + truth.gain[i]);
        assert!(
            (off - true_off).abs() < 0.3 * 0.002,
            "axis {i}: {off} vs {true_off}"
        );
        assert!(
            (sens - true_sens).abs() < 0.3 * 0.002,
            "axis {i}: {sens} vs {true_sens}"
        );
    }
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn wrong_column_count_names_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "bad.csv",
        "t_s,ax_g,ay_g,az_g\n0.00,0,0,1\n0.01,0,0\n0.02,0,0,1\n",
    );
    let o = run_vestib(dir.path(), &["motion", &f]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("bad.csv") && e.contains("line 3"), "{e}");
    assert!(e.contains("expected 4 fields"), "{e}");
}

#[test]
fn text_in_a_number_field_names_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "text.csv",
        "t_s,ax_g,ay_g,az_g\n0.00,0,0,1\n0.01,0,abc,1\n",
    );
    let o = run_vestib(dir.path(), &["motion", &f]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("text.csv") && e.contains("line 3") && e.contains("column 3"),
        "{e}"
    );
    assert!(e.contains("abc") && e.contains("expected a number"), "{e}");
}

#[test]
fn empty_file_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "empty.csv", "");
    let o = run_vestib(dir.path(), &["motion", &f]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("empty.csv") && e.contains("empty"), "{e}");
}

#[test]
fn volts_without_calibration_ask_for_it() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "v.csv",
        "t_s,ax,ay,az\n0.000,1.5,1.5,1.8\n0.005,1.5,1.5,1.8\n",
    );
    let o = run_vestib(dir.path(), &["motion", &f, "--acc-unit", "V"]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("--acc-offset") && e.contains("--acc-sensitivity"),
        "{e}"
    );
    // With them it runs, and 0.3 V above 1.5 V on z is upright: pitch 0.
    let out = dir.path().join("v.motion.csv");
    let o = run_vestib(
        dir.path(),
        &[
            "motion",
            &f,
            "--acc-unit",
            "V",
            "--acc-offset",
            "1.5,1.5,1.5",
            "--acc-sensitivity",
            "0.3,0.3,0.3",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let row = std::fs::read_to_string(out)
        .unwrap()
        .lines()
        .nth(2)
        .unwrap()
        .to_string();
    assert!(row.starts_with("0.005000,0.0000,0.0000,"), "{row}");
}

#[test]
fn missing_file_and_bad_flags() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_vestib(dir.path(), &["motion", "nope.csv"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("nope.csv"), "{}", stderr(&o));
    let o = run_vestib(dir.path(), &["motion", "x.csv", "--acc-unit", "furlongs"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("not an accelerometer unit"),
        "{}",
        stderr(&o)
    );
    let o = run_vestib(dir.path(), &["--help"]);
    assert!(o.status.success() && stdout(&o).contains("motion"));
}

#[test]
fn real_ngimu_file_as_it_is_with_auto_detection() {
    let Some(f) = crate::util::shared_data("imu/ngimu/sensors.csv", "real_ngimu_file_as_it_is")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ngimu.csv");
    let o = run_vestib(
        dir.path(),
        &[
            "motion",
            f.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(j["method"], "fusion");
    assert_eq!(j["samples"], 499);
    // Median step of the NGIMU's time column: 20.25 ms.
    assert!(
        (j["rate_hz"].as_f64().unwrap() - 49.385).abs() < 0.01,
        "{j}"
    );
}

#[test]
fn gaps_and_non_monotonic_time_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("time_s;acc_x_g;acc_y_g;acc_z_g\n");
    for i in 0..50 {
        let t = if i == 30 {
            0.25
        } else {
            i as f64 * 0.01 + if i > 40 { 0.5 } else { 0.0 }
        };
        text.push_str(&format!("{t};0;0;1\n"));
    }
    let f = write(dir.path(), "gaps.csv", &text);
    let o = run_vestib(dir.path(), &["motion", &f, "--delimiter", ";"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("does not increase") && e.contains("gap of"),
        "{e}"
    );
    assert!(stdout(&o).contains("timing issues     3"), "{}", stdout(&o));
}

#[test]
fn wav_with_sidecar_and_a_lowpass() {
    // A noisy still posture (pitch 30 deg) written as float WAV + JSON sidecar.
    let dir = tempfile::tempdir().unwrap();
    let sensor = vestib::synth::SensorModel {
        acc_unit: vestib_firmware::AccUnit::G,
        noise_g: 0.02,
        ..Default::default()
    };
    let s = vestib::synth::synthesize(vestib::synth::Maneuver::Postures, &sensor, 0.2).unwrap();
    let wav = dir.path().join("postures.wav");
    vestib::recording::write_wav(&wav, &s.recording).unwrap();
    let out = dir.path().join("w.csv");
    let w = wav.to_str().unwrap();
    let o = run_vestib(
        dir.path(),
        &[
            "motion",
            w,
            "--out",
            out.to_str().unwrap(),
            "--lowpass-hz",
            "2",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // Pitch at 7 s (the 30 deg flexion hold), from the CSV.
    let text = std::fs::read_to_string(&out).unwrap();
    let row: Vec<&str> = text.lines().nth(1 + 1400).unwrap().split(',').collect();
    assert_eq!(row[0], "7.000000");
    let pitch: f64 = row[1].parse().unwrap();
    assert!((pitch - 30.0).abs() < 0.3, "{pitch}");
    let o = run_vestib(dir.path(), &["motion", w, "--lowpass-hz", "150"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("Nyquist"), "{}", stderr(&o));
}

/// The bundled recordings are what their documented commands make, and the noisy one,
/// calibrated with `vestib calibrate` and replayed, matches its ground truth.
#[test]
fn bundled_recordings_reproduce_and_replay_against_truth() {
    let dir = tempfile::tempdir().unwrap();
    let fresh = dir.path().join("fe-noisy.csv");
    let o = run_vestib(
        dir.path(),
        &[
            "synth",
            "maneuver",
            "flexion-extension",
            "--noise-g",
            "0.01",
            "--offset-error-g",
            "0.05",
            "--gain-error",
            "0.03",
            "--seed",
            "7",
            "--out",
            fresh.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let bundled = recording("flexion-extension-noisy.csv");
    assert!(
        recording_body(&fresh) == recording_body(&bundled),
        "recordings/flexion-extension-noisy.csv is stale"
    );

    let o = run_vestib(
        dir.path(),
        &[
            "calibrate",
            recording("six-position-noisy.csv").to_str().unwrap(),
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let join = |k: &str| {
        (0..3)
            .map(|i| j[k][i].as_f64().unwrap().to_string())
            .collect::<Vec<_>>()
            .join(",")
    };
    let (off, sens) = (join("acc_offset"), join("acc_sensitivity"));
    let out = dir.path().join("replay.csv");
    let o = run_vestib(
        dir.path(),
        &[
            "motion",
            bundled.to_str().unwrap(),
            "--method",
            "pendulum",
            "--acc-offset",
            &off,
            "--acc-sensitivity",
            &sens,
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let truth = vestib::synth::read_truth(&recording("flexion-extension-noisy.truth.csv")).unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    let angles: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(6).unwrap().parse().unwrap())
        .collect();
    assert_eq!(angles.len(), truth.len());
    let err = crate::util::rms(
        angles
            .iter()
            .zip(&truth)
            .map(|(a, t)| (a - t.angle_rad).to_degrees()),
    );
    println!("replay of the calibrated noisy recording through the CLI: {err:.3} deg RMS");
    assert!(err < 1.5, "{err}");
}

/// An Xsens MT Manager text export as found: `//` preamble stating the sample rate,
/// tab-separated rows that end with a tab, Acc_* in m/s^2 and Gyr_* in rad/s without
/// units in their names. The rate comes from the preamble; the two unknown units are
/// one error listing both flags; with them (columns named as written) it runs, and a
/// wrong unit names the right one.
#[test]
fn xsens_export_with_trailing_tabs_and_a_stated_rate() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from(
        "// General information:\n//  MT Manager version: 4.8.0\n// Device settings:\n\
         //  Sample rate: 100.0Hz\n//  Filter Profile: human (46.1)\n\
         PacketCounter\tSampleTimeFine\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\t\n",
    );
    for i in 0..1000 {
        let t = i as f64 / 100.0;
        let quarter = std::f64::consts::FRAC_PI_2;
        let (th, w) = match t {
            t if t < 4.0 => (0.0, 0.0),
            t if t < 6.0 => (quarter * (t - 4.0) / 2.0, quarter / 2.0),
            _ => (quarter, 0.0),
        };
        let g = 9.80665;
        text += &format!(
            "{i}\t{}\t{}\t0\t{}\t0\t{w}\t0\t\n",
            10_000 * i,
            g * th.sin(),
            g * th.cos()
        );
    }
    let f = write(dir.path(), "xsens.txt", &text);
    let o = run_vestib(dir.path(), &["motion", &f, "--out", "a.csv"]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("2 things cannot be resolved")
            && e.contains("--acc-unit")
            && e.contains("--gyro-unit"),
        "{e}"
    );
    let o = run_vestib(
        dir.path(),
        &[
            "motion",
            &f,
            "--acc",
            "Acc_X,Acc_Y,Acc_Z",
            "--gyro",
            "Gyr_X,Gyr_Y,Gyr_Z",
            "--acc-unit",
            "m/s2",
            "--gyro-unit",
            "rad/s",
            "--json",
            "--out",
            "b.csv",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(j["rate_hz"].as_f64(), Some(100.0), "{j}");
    assert_eq!(j["samples"].as_u64(), Some(1000), "{j}");
    let o = run_vestib(
        dir.path(),
        &[
            "motion",
            &f,
            "--acc-unit",
            "g",
            "--gyro-unit",
            "deg/s",
            "--out",
            "c.csv",
        ],
    );
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("--acc-unit m/s2") && e.contains("--gyro-unit rad/s"),
        "{e}"
    );
}

/// A time column with repeated stamps: a warning that says `--rate-hz` fixes it; with
/// `--rate-hz` the samples are timed by their number, and the warning says so.
#[test]
fn rate_hz_overrides_a_broken_time_column_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("time_s,ax_g,ay_g,az_g\n");
    for i in 0..600 {
        let t = if i % 3 == 0 {
            12.0 + i as f64 / 100.0
        } else {
            12.0
        };
        text += &format!("{t},{},0,1\n", 0.3 * (i as f64 / 50.0).sin());
    }
    let f = write(dir.path(), "broken.csv", &text);
    let o = run_vestib(dir.path(), &["motion", &f, "--out", "a.csv"]);
    assert!(stderr(&o).contains("pass --rate-hz"), "{}", stderr(&o));
    let o = run_vestib(
        dir.path(),
        &["motion", &f, "--rate-hz", "100", "--json", "--out", "b.csv"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("does not increase at 400 steps") && e.contains("--rate-hz (100 Hz)"),
        "{e}"
    );
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(j["rate_hz"].as_f64(), Some(100.0), "{j}");
    assert!(
        (j["duration_s"].as_f64().unwrap() - 5.99).abs() < 1e-9,
        "{j}"
    );
}

/// `replay` of an accelerometer-only recording says that yaw is not observable and
/// that speeds come from tilt (text and summary.json), and takes `--lowpass-hz` as
/// `motion` does.
#[test]
fn replay_without_a_gyroscope_says_what_it_cannot_see() {
    let dir = tempfile::tempdir().unwrap();
    let rec = crate::util::recording("flexion-extension.csv");
    let o = run_vestib(
        dir.path(),
        &[
            "replay",
            rec.to_str().unwrap(),
            "--lowpass-hz",
            "5",
            "--out",
            "r",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("note: no gyroscope: yaw") && out.contains("change of tilt"),
        "{out}"
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("r/summary.json")).unwrap())
            .unwrap();
    assert!(
        j["notes"][0].as_str().unwrap().contains("not observable"),
        "{j}"
    );
    // With a gyroscope there is no such note.
    let imu = crate::util::recording("postures-imu.csv");
    let o = run_vestib(
        dir.path(),
        &["replay", imu.to_str().unwrap(), "--out", "r2"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stdout(&o).contains("not observable"));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("r2/summary.json")).unwrap())
            .unwrap();
    assert!(j.get("notes").is_none(), "{j}");
}
