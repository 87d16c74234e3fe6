//! Declared units checked against the data, through the binary (issue 15): at rest an
//! accelerometer reads 1 g, and a gyroscope turns at least as far as gravity tilts.
//! A wrong unit is an error that names the unit the data fit and its flag;
//! `--force-unit` keeps going with a warning that still names it.

use crate::util::{recording, run_vestib};
use std::path::{Path, PathBuf};

/// `recordings/postures-imu.csv` (g, deg/s) with its accelerometer values times
/// `acc_factor` and its gyroscope values times `gyro_factor`, headers unchanged, and
/// without its metadata block when `plain` (a generic CSV: `t_s,ax,...`).
fn rescaled(dir: &Path, name: &str, acc_factor: f64, gyro_factor: f64) -> PathBuf {
    let text = std::fs::read_to_string(recording("postures-imu.csv")).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        let fields: Vec<&str> = line.split(',').collect();
        if line.starts_with('#') || fields.len() != 7 || fields[0] == "t_s" {
            out += line;
        } else {
            let v: Vec<f64> = fields.iter().map(|f| f.parse().unwrap()).collect();
            out += &format!(
                "{},{},{},{},{},{},{}",
                v[0],
                v[1] * acc_factor,
                v[2] * acc_factor,
                v[3] * acc_factor,
                v[4] * gyro_factor,
                v[5] * gyro_factor,
                v[6] * gyro_factor
            );
        }
        out.push('\n');
    }
    let p = dir.join(name);
    std::fs::write(&p, out).unwrap();
    p
}

fn err(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn wrong_units_stop_with_the_unit_that_fits_or_warn_when_forced() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // The file as it is passes.
    let ok = run_vestib(
        d,
        &[
            "motion",
            recording("postures-imu.csv").to_str().unwrap(),
            "--out",
            "m.csv",
        ],
    );
    assert!(ok.status.success(), "{}", err(&ok));
    assert!(!err(&ok).contains("warning"), "{}", err(&ok));

    // m/s^2 written under `acc_unit: g`.
    let mps2 = rescaled(d, "mps2.csv", 9.80665, 1.0);
    let f = mps2.to_str().unwrap();
    for cmd in ["motion", "replay"] {
        let o = run_vestib(d, &[cmd, f, "--out", "o"]);
        assert!(!o.status.success(), "{cmd}");
        let e = err(&o);
        assert!(
            e.contains("9.8") && e.contains("--acc-unit m/s2"),
            "{cmd}: {e}"
        );
    }
    let o = run_vestib(d, &["motion", f, "--acc-unit", "m/s2", "--out", "m2.csv"]);
    assert!(o.status.success(), "{}", err(&o));
    let o = run_vestib(d, &["motion", f, "--force-unit", "--out", "m3.csv"]);
    assert!(o.status.success(), "{}", err(&o));
    let e = err(&o);
    assert!(
        e.contains("warning") && e.contains("m/s2") && e.contains("--force-unit"),
        "{e}"
    );

    // rad/s written under `gyro_unit: deg/s`.
    let rad = rescaled(d, "rad.csv", 1.0, std::f64::consts::PI / 180.0);
    let f = rad.to_str().unwrap();
    let o = run_vestib(d, &["replay", f, "--out", "r"]);
    assert!(!o.status.success());
    assert!(err(&o).contains("--gyro-unit rad/s"), "{}", err(&o));
    let o = run_vestib(d, &["replay", f, "--gyro-unit", "rad/s", "--out", "r2"]);
    assert!(o.status.success(), "{}", err(&o));

    // deg/s declared as rad/s on the command line.
    let o = run_vestib(
        d,
        &[
            "motion",
            recording("postures-imu.csv").to_str().unwrap(),
            "--gyro-unit",
            "rad/s",
            "--out",
            "m4.csv",
        ],
    );
    assert!(!o.status.success());
    assert!(err(&o).contains("--gyro-unit deg/s"), "{}", err(&o));
}

#[test]
fn counts_of_a_raw_csv_in_the_wrong_unit_name_the_right_one() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A 30 Hz raw CSV in m/s^2 that says g in its header names.
    let mut text = String::from("t_s,ax_g,ay_g,az_g\n");
    for i in 0..30 * 120 {
        let t = i as f64 / 30.0;
        let a = [0.3 * (2.0 * t).sin(), 0.1, 1.0 + 0.2 * (3.0 * t).cos()];
        let a = if (40.0..80.0).contains(&t) {
            [0.0, 0.0, 1.0]
        } else {
            a
        };
        text += &format!(
            "{t},{},{},{}\n",
            a[0] * 9.80665,
            a[1] * 9.80665,
            a[2] * 9.80665
        );
    }
    let p = d.join("raw.csv");
    std::fs::write(&p, text).unwrap();
    let f = p.to_str().unwrap();
    let o = run_vestib(d, &["counts", f, "--epoch-s", "10"]);
    assert!(!o.status.success());
    assert!(err(&o).contains("--acc-unit m/s2"), "{}", err(&o));
    let o = run_vestib(
        d,
        &[
            "counts",
            f,
            "--epoch-s",
            "10",
            "--acc-unit",
            "m/s2",
            "--out",
            "c.csv",
        ],
    );
    assert!(o.status.success(), "{}", err(&o));
}

/// `vestib calibrate` checks the declared unit as every other input path does: six
/// postures in g declared as m/s2, and in m/s2 declared as g, stop with the unit that
/// fits; the right unit calibrates (sensitivity about 1 per g in g, 9.81 in m/s2).
#[test]
fn calibrate_checks_the_declared_unit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let g = d.join("six-g.csv");
    let o = run_vestib(
        d,
        &[
            "synth",
            "maneuver",
            "six-position",
            "--acc-unit",
            "g",
            "--noise-g",
            "0.01",
            "--out",
            g.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", err(&o));
    // The same postures in m/s2, the header still saying g.
    let text = std::fs::read_to_string(&g).unwrap();
    let mps2: String = text
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            match f
                .iter()
                .map(|c| c.parse::<f64>())
                .collect::<Result<Vec<_>, _>>()
            {
                Ok(v) if v.len() == 4 => format!(
                    "{},{},{},{}\n",
                    v[0],
                    v[1] * 9.80665,
                    v[2] * 9.80665,
                    v[3] * 9.80665
                ),
                _ => format!("{l}\n"),
            }
        })
        .collect();
    let m = d.join("six-mps2.csv");
    std::fs::write(&m, mps2).unwrap();
    let o = run_vestib(d, &["calibrate", g.to_str().unwrap(), "--acc-unit", "m/s2"]);
    assert!(!o.status.success());
    assert!(
        err(&o).contains("the data fit g: pass --acc-unit g"),
        "{}",
        err(&o)
    );
    let o = run_vestib(d, &["calibrate", m.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(
        err(&o).contains("the data fit m/s2: pass --acc-unit m/s2"),
        "{}",
        err(&o)
    );
    // Forced, it warns (here the solve then fails, and says why).
    let o = run_vestib(d, &["calibrate", m.to_str().unwrap(), "--force-unit"]);
    assert!(err(&o).contains("--force-unit"), "{}", err(&o));
    for (file, unit, sens) in [(&g, "g", 1.0), (&m, "m/s2", 9.80665)] {
        let o = run_vestib(
            d,
            &[
                "calibrate",
                file.to_str().unwrap(),
                "--acc-unit",
                unit,
                "--json",
            ],
        );
        assert!(o.status.success(), "{unit}: {}", err(&o));
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        for k in 0..3 {
            let s = j["acc_sensitivity"][k].as_f64().unwrap();
            assert!((s / sens - 1.0).abs() < 0.01, "{unit} axis {k}: {s}");
        }
    }
}
