//! One function per subcommand: validated arguments in, files and a report out.

pub mod counts;
pub mod dhi;
pub mod epochs;
pub mod stats;
pub mod study;

use crate::cli::{CalibrateArgs, InputArgs, MotionArgs, SynthArgs};
use crate::motion::{self, CalibrationOverrides, MotionConfig};
use crate::output::plot::{self, Panel, Series};
use crate::recording::{self, ColumnSpec, DelimitedOptions, ReadOptions, Recording};
use crate::synth::{self, SensorModel};
use std::path::{Path, PathBuf};
use vestib_firmware::calibrate::{SixPositionCalibrator, SixPositionParams};
use vestib_firmware::motion::{MahonyParams, PendulumParams, TiltParams};
use vestib_firmware::AccUnit;

/// A failed command: the message is printed as is.
pub type CmdResult = Result<(), String>;

/// A progress bar over `len` items called `what` (`files`, `steps`), drawn on stderr
/// when there are at least two; hidden otherwise.
pub fn progress(len: usize, what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{bar:40}} {{pos}}/{{len}} {what} {{msg}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    if len < 2 {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    bar
}

fn columns3(flag: &str, s: &str) -> Result<[ColumnSpec; 3], String> {
    let parts: Vec<ColumnSpec> = s.split(',').map(|p| ColumnSpec::parse(p.trim())).collect();
    <[ColumnSpec; 3]>::try_from(parts)
        .map_err(|_| format!("--{flag} `{s}`: expected three columns separated by commas"))
}

pub fn read_options(a: &InputArgs) -> Result<ReadOptions, String> {
    Ok(ReadOptions {
        delimited: DelimitedOptions {
            acc: a.acc.as_deref().map(|s| columns3("acc", s)).transpose()?,
            gyro: a.gyro.as_deref().map(|s| columns3("gyro", s)).transpose()?,
            time: a.time.as_deref().map(ColumnSpec::parse),
            acc_unit: a.acc_unit,
            gyro_unit: a.gyro_unit,
            time_unit: a.time_unit,
            rate_hz: a.rate_hz,
            delimiter: a.delimiter,
        },
    })
}

pub fn read(path: &Path, a: &InputArgs) -> Result<Recording, String> {
    let rec = recording::read_samples(path, &read_options(a)?).map_err(|e| e.to_string())?;
    for w in rec.warnings() {
        eprintln!("warning: {w}");
    }
    Ok(rec)
}

fn default_out(input: &Path, suffix: &str) -> PathBuf {
    let stem = input
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("recording");
    input.with_file_name(format!("{stem}{suffix}"))
}

/// The calibration flags of `motion` and `replay`, over the file's metadata.
pub fn overrides(
    input: &InputArgs,
    acc_offset: Option<[f64; 3]>,
    acc_sensitivity: Option<[f64; 3]>,
    placement: &Option<String>,
) -> CalibrationOverrides {
    CalibrationOverrides {
        acc_unit: input.acc_unit,
        gyro_unit: input.gyro_unit,
        acc_offset,
        acc_sensitivity,
        placement: placement.clone(),
    }
}

pub fn motion(a: &MotionArgs) -> CmdResult {
    let rec = read(&a.file, &a.input)?;
    let overrides = overrides(&a.input, a.acc_offset, a.acc_sensitivity, &a.placement);
    let calibration = motion::calibration_for(&rec, &overrides).map_err(|e| e.to_string())?;
    let pivot = a.pivot_radius_m.or(rec.meta.pivot_radius_m).unwrap_or(0.20);
    for (name, v) in [
        ("--pivot-radius-m", pivot),
        ("--point-radius-m", a.point_radius_m),
    ] {
        if !(v.is_finite() && v > 0.0 && v < 2.0) {
            return Err(format!(
                "{name} {v}: expected a radius in metres, 0 < R < 2"
            ));
        }
    }
    let cfg = MotionConfig {
        method: a.method,
        calibration,
        lowpass_hz: a.lowpass_hz,
        tilt: TiltParams::default(),
        pendulum: PendulumParams {
            sensor_radius_m: pivot as f32,
            point_radius_m: a.point_radius_m as f32,
            ..Default::default()
        },
        mahony: MahonyParams::default(),
    };
    let run = motion::run_motion(&rec, &cfg).map_err(|e| e.to_string())?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| default_out(&a.file, ".motion.csv"));
    let file = std::fs::File::create(&out)
        .map_err(|e| format!("{}: cannot create the output: {e}", out.display()))?;
    motion::write_motion_csv(file, &run).map_err(|e| format!("{}: {e}", out.display()))?;
    let summary = motion::summarize(&rec, &run);
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?
        );
    } else {
        println!("{}", a.file.display());
        println!("{summary}");
        println!("wrote             {}", out.display());
    }
    if let Some(p) = &a.plot {
        plot_motion(p, &a.file, &run)?;
        if !a.json {
            println!("plot              {}", p.display());
        }
    }
    Ok(())
}

fn plot_motion(path: &Path, input: &Path, run: &motion::MotionRun) -> CmdResult {
    let t: Vec<f64> = run.estimates.iter().map(|e| e.t_s).collect();
    let pitch: Vec<f64> = run
        .estimates
        .iter()
        .map(|e| (e.pitch_rad as f64).to_degrees())
        .collect();
    let roll: Vec<f64> = run
        .estimates
        .iter()
        .map(|e| (e.roll_rad as f64).to_degrees())
        .collect();
    let rate = motion::angular_rate_dps(run);
    let mut angle = vec![Series {
        label: "pitch (+ nose down)",
        t_s: &t,
        y: &pitch,
        color: plot::BLUE_,
    }];
    if run.method != motion::Method::Pendulum {
        angle.push(Series {
            label: "roll (+ right ear down)",
            t_s: &t,
            y: &roll,
            color: plot::ORANGE_,
        });
    }
    let rate_label = match (run.has_gyro, run.method) {
        (true, _) => "|gyro|",
        (false, motion::Method::Pendulum) => "w' (pendulum)",
        _ => "rate of tilt",
    };
    let panels = [
        Panel {
            y_label: "angle (deg)",
            series: angle,
        },
        Panel {
            y_label: "angular velocity (deg/s)",
            series: vec![Series {
                label: rate_label,
                t_s: &t,
                y: &rate,
                color: plot::GREEN_,
            }],
        },
    ];
    let title = format!(
        "{} ({})",
        input
            .file_name()
            .and_then(|s| s.to_str())
            .unwrap_or("recording"),
        run.method.name()
    );
    Ok(plot::plot_panels(path, &title, &panels)?)
}

pub fn synth(a: &SynthArgs) -> CmdResult {
    let sensor = SensorModel {
        rate_hz: a.rate_hz,
        acc_unit: a.acc_unit,
        offset_error_g: a.offset_error_g,
        gain_error: a.gain_error,
        noise_g: a.noise_g,
        drift_g_per_s: a.drift_g_per_s,
        gyro: a.gyro,
        gyro_noise_dps: a.gyro_noise_dps,
        seed: a.seed,
        ..Default::default()
    };
    if !(a.pivot_radius_m >= 0.0 && a.pivot_radius_m < 2.0) {
        return Err(format!(
            "--pivot-radius-m {}: expected 0 <= R < 2 m",
            a.pivot_radius_m
        ));
    }
    let mut opts = synth::ManeuverOptions {
        side: a.side,
        preset: a.preset.clone(),
        params: Vec::new(),
    };
    for (key, v) in [("hold_s", a.hold_s), ("transition_s", a.transition_s)] {
        if let Some(v) = v {
            opts.params.push((key.into(), v.to_string()));
        }
    }
    opts.params.extend(a.params.iter().cloned());
    let s = synth::synthesize_with(a.name, &opts, &sensor, a.pivot_radius_m)
        .map_err(|e| e.to_string())?;
    let name = a.name.name();
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{name}.csv")));
    let mut rec = s.recording;
    let command: Vec<String> = std::env::args()
        .skip(1)
        .map(|a| a.trim().to_string())
        .collect();
    rec.meta
        .extra
        .push(("command".into(), format!("vestib {}", command.join(" "))));
    let file = std::fs::File::create(&out)
        .map_err(|e| format!("{}: cannot create the output: {e}", out.display()))?;
    recording::write_vestib_csv(std::io::BufWriter::new(file), &rec)
        .map_err(|e| format!("{}: {e}", out.display()))?;
    let truth = default_out(&out, ".truth.csv");
    synth::write_truth(&truth, &s.truth).map_err(|e| format!("{}: {e}", truth.display()))?;
    println!(
        "wrote {} ({} samples at {} Hz)",
        out.display(),
        rec.t_s.len(),
        a.rate_hz
    );
    println!("truth {}", truth.display());
    println!(
        "sensor errors drawn: offset {:?} g, gain {:?}",
        s.errors.offset_g.map(|v| (v * 1e5).round() / 1e5),
        s.errors.gain.map(|v| (v * 1e5).round() / 1e5)
    );
    Ok(())
}

pub fn calibrate(a: &CalibrateArgs) -> CmdResult {
    let rec = read(&a.file, &a.input)?;
    let unit = a.input.acc_unit.or(rec.meta.acc_unit).ok_or_else(|| {
        format!(
            "{}: the accelerometer unit is not known; pass --acc-unit",
            a.file.display()
        )
    })?;
    let (nominal_offset, nominal_sensitivity) = match unit {
        AccUnit::G => (0.0, 1.0),
        AccUnit::Mps2 => (0.0, vestib_firmware::STANDARD_GRAVITY_MPS2 as f64),
        AccUnit::Volts | AccUnit::AdcCounts => {
            match (rec.meta.acc_offset, rec.meta.acc_sensitivity) {
                (Some(o), Some(s)) => (o[0], s[0]),
                _ => {
                    return Err(format!(
                        "{}: raw {unit:?} need nominal `acc_offset` and `acc_sensitivity` \
                         metadata to tell which axis is vertical",
                        a.file.display()
                    ))
                }
            }
        }
    };
    let mut cal = SixPositionCalibrator::new(SixPositionParams {
        nominal_offset: nominal_offset as f32,
        nominal_sensitivity: nominal_sensitivity as f32,
        block_len: a.block_len.max(2),
        max_std_g: a.max_std_g,
        ..Default::default()
    });
    for v in &rec.acc {
        cal.push(v.map(|x| x as f32));
    }
    cal.finish_segment();
    let axes = cal
        .solve()
        .map_err(|e| format!("{}: {e}", a.file.display()))?;
    let off: Vec<String> = axes.iter().map(|c| format!("{}", c.offset)).collect();
    let sens: Vec<String> = axes.iter().map(|c| format!("{}", c.sensitivity)).collect();
    if a.json {
        let j = serde_json::json!({
            "acc_offset": axes.iter().map(|c| c.offset).collect::<Vec<_>>(),
            "acc_sensitivity": axes.iter().map(|c| c.sensitivity).collect::<Vec<_>>(),
            "unit": format!("{unit:?}"),
            "rejected_segments": cal.rejected_segments(),
        });
        println!("{j}");
    } else {
        println!("{}: six postures found", a.file.display());
        for (i, c) in axes.iter().enumerate() {
            println!(
                "  {}: offset {:.6}  sensitivity {:.6} per g",
                vestib_firmware::frame::AXIS_NAMES[i],
                c.offset,
                c.sensitivity
            );
        }
        println!(
            "use with: --acc-offset {} --acc-sensitivity {}",
            off.join(","),
            sens.join(",")
        );
    }
    Ok(())
}
