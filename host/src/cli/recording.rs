//! The flags of the commands that read a recording (`motion`, `calibrate`, `replay`,
//! `emulate`, `counts`) and of `synth maneuver`, and their settings.

use super::values::*;
use clap::Args;
use std::path::PathBuf;
use vestib::motion::Method;
use vestib::synth::Maneuver;

/// How to read a recording (shared by the commands that read one).
#[derive(Args, Debug, Clone, Default)]
pub struct InputArgs {
    /// Accelerometer columns (names or 1-based numbers), e.g. `--acc "Acc X,Acc Y,Acc Z"`
    /// or `--acc 2,3,4`. Default: detected from the header.
    #[arg(long, value_name = "COL,COL,COL")]
    pub acc: Option<String>,
    /// Gyroscope columns, as --acc. Default: detected from the header.
    #[arg(long, value_name = "COL,COL,COL")]
    pub gyro: Option<String>,
    /// Time column (name or number). Default: detected from the header.
    #[arg(long, value_name = "COL")]
    pub time: Option<String>,
    /// Unit of the accelerometer values: V (needs --acc-offset/--acc-sensitivity unless
    /// the file states them), counts, g, m/s2.
    #[arg(long, value_name = "UNIT", value_parser = parse_acc_unit)]
    pub acc_unit: Option<vestib_firmware::AccUnit>,
    /// Unit of the gyroscope values: deg/s or rad/s.
    #[arg(long, value_name = "UNIT", value_parser = parse_gyro_unit)]
    pub gyro_unit: Option<vestib_firmware::GyroUnit>,
    /// Unit of the time column: s, ms, us.
    #[arg(long, value_name = "UNIT", value_parser = parse_time_unit)]
    pub time_unit: Option<vestib_firmware::TimeUnit>,
    /// Sample rate when the file has no time column, Hz.
    #[arg(value_parser = parse_finite, long, value_name = "HZ")]
    pub rate_hz: Option<f64>,
    /// Field delimiter of a delimited file: one ASCII character, `tab`, or `space`
    /// (runs of whitespace). Default: detected.
    #[arg(long, value_name = "CHAR", value_parser = parse_delimiter)]
    pub delimiter: Option<u8>,
    /// Keep the declared units even when the data do not fit them (at rest an
    /// accelerometer reads 1 g; a gyroscope turns as far as gravity tilts): the mismatch
    /// becomes a warning instead of an error.
    #[arg(long)]
    pub force_unit: bool,
}

/// The calibration flags over a recording's or a stream's own metadata (shared by
/// `motion`, `replay` and `stream`).
#[derive(Args, Debug, Clone, Default)]
pub struct CalibrationArgs {
    /// Per-axis raw reading at 0 g, in the accelerometer unit (V or counts),
    /// overriding the file's metadata.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_triple)]
    pub acc_offset: Option<[f64; 3]>,
    /// Per-axis raw change per g, in the accelerometer unit per g (e.g. V/g),
    /// overriding the file's metadata.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_triple)]
    pub acc_sensitivity: Option<[f64; 3]>,
    /// Sensor axes onto the head frame (x nasal, y left, z up), e.g. `+x,-z,+y`.
    /// Default: the file's placement, else identity.
    #[arg(long, value_name = "REMAP", allow_hyphen_values = true)]
    pub placement: Option<String>,
}

impl CalibrationArgs {
    /// These flags with the units of `input` over a recording's metadata.
    pub fn overrides(&self, input: &InputArgs) -> vestib::motion::CalibrationOverrides {
        vestib::motion::CalibrationOverrides {
            acc_unit: input.acc_unit,
            gyro_unit: input.gyro_unit,
            acc_offset: self.acc_offset,
            acc_sensitivity: self.acc_sensitivity,
            placement: self.placement.clone(),
            force_unit: input.force_unit,
        }
    }
}

#[derive(Args, Debug)]
pub struct MotionArgs {
    /// The recording: vestib CSV, a delimited IMU file (CSV/TSV/...), or WAV with a
    /// JSON sidecar.
    pub file: PathBuf,
    #[command(flatten)]
    pub input: InputArgs,
    /// Estimator: auto (fusion with a gyroscope, else tilt), tilt, pendulum, fusion.
    #[arg(long, default_value = "auto", value_parser = parse_from_str::<Method>)]
    pub method: Method,
    /// Output CSV. Default: <FILE stem>.motion.csv next to the input.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Also draw angle and angular velocity over time into this PNG or SVG.
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub calibration: CalibrationArgs,
    /// Pendulum: pivot-to-sensor radius R_P, m. Default: the file's `pivot_radius_m`,
    /// else 0.20.
    #[arg(value_parser = parse_finite, long, value_name = "M")]
    pub pivot_radius_m: Option<f64>,
    /// Pendulum: pivot-to-point radius R_Q of the reported displacement, m.
    #[arg(value_parser = parse_finite, long, value_name = "M", default_value_t = 0.20)]
    pub point_radius_m: f64,
    /// Low-pass the calibrated accelerometer (2nd-order Butterworth, -3 dB at HZ)
    /// before the estimator. Default: none.
    #[arg(value_parser = parse_finite_f32, long, value_name = "HZ")]
    pub lowpass_hz: Option<f32>,
    /// Print the summary as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct SynthArgs {
    /// Which maneuver.
    #[arg(value_parser = maneuver_parser())]
    pub name: Maneuver,
    /// Output recording (vestib CSV). Default: <name>.csv in the current directory.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Sample rate, Hz.
    #[arg(value_parser = parse_finite, long, default_value_t = 200.0)]
    pub rate_hz: f64,
    /// Output unit: V (BIOPAC-style analog: 1.5 V at 0 g, 0.300 V/g, 0-3 V rails) or g.
    #[arg(long, default_value = "V", value_parser = parse_acc_unit)]
    pub acc_unit: vestib_firmware::AccUnit,
    /// White noise per axis, g (standard deviation).
    #[arg(value_parser = parse_finite, long, default_value_t = 0.0)]
    pub noise_g: f64,
    /// Bound of the per-axis offset error, g (each axis drawn in [-B, B] with --seed).
    #[arg(value_parser = parse_finite, long, default_value_t = 0.0)]
    pub offset_error_g: f64,
    /// Bound of the per-axis relative gain error (0.03 = 3 %).
    #[arg(value_parser = parse_finite, long, default_value_t = 0.0)]
    pub gain_error: f64,
    /// Offset drift, g/s.
    #[arg(value_parser = parse_finite, long, default_value_t = 0.0)]
    pub drift_g_per_s: f64,
    /// Also write gyroscope columns (deg/s).
    #[arg(long)]
    pub gyro: bool,
    /// Gyro white noise, deg/s.
    #[arg(value_parser = parse_finite, long, default_value_t = 0.0)]
    pub gyro_noise_dps: f64,
    /// Pivot-to-sensor radius, m (the sensor moves on a sphere of this radius).
    #[arg(value_parser = parse_finite, long, default_value_t = 0.20)]
    pub pivot_radius_m: f64,
    /// Seed of the sensor errors and noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Clinical maneuvers: the affected ear, left or right. Default right.
    #[arg(long, value_name = "SIDE", value_parser = parse_side)]
    pub side: Option<vestib_sim::motion::Side>,
    /// Clinical maneuvers: hold in each position, s (the maneuver's `hold_s`).
    #[arg(value_parser = parse_finite, long, value_name = "S")]
    pub hold_s: Option<f64>,
    /// Clinical maneuvers: duration of each move, s (the maneuver's `transition_s`).
    #[arg(value_parser = parse_finite, long, value_name = "S")]
    pub transition_s: Option<f64>,
    /// Clinical maneuvers: a named parameter set (epley: `thesis-19s`, the thesis'
    /// 19-s Epley with the supine head turn at 5.4-11.5 s).
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// Clinical maneuvers: any parameter of the maneuver, e.g. `--param
    /// neck_extension_deg=30`, `--param variant=apogeotropic` (gufoni), `--param
    /// holds_s=[10,20,30]` (epley); repeatable. Unknown keys are errors that list the
    /// known ones.
    #[arg(long = "param", value_name = "KEY=VALUE", value_parser = parse_key_value)]
    pub params: Vec<(String, String)>,
}

#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// A recording of the six still postures (any order, a few seconds each).
    pub file: PathBuf,
    #[command(flatten)]
    pub input: InputArgs,
    /// Samples per stillness block.
    #[arg(long, default_value_t = 100)]
    pub block_len: u16,
    /// A block is still when every axis' SD is below this, g.
    #[arg(value_parser = parse_finite_f32, long, default_value_t = 0.03)]
    pub max_std_g: f32,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Three column names or numbers for `--{flag}`.
fn columns3(flag: &str, s: &str) -> Result<[vestib::recording::ColumnSpec; 3], String> {
    vestib::recording::ColumnSpec::parse_three(s).map_err(|e| format!("--{flag}: {e}"))
}

/// The reading options of the input flags.
pub fn read_options(a: &InputArgs) -> Result<vestib::recording::ReadOptions, String> {
    Ok(vestib::recording::ReadOptions {
        delimited: vestib::recording::DelimitedOptions {
            acc: a.acc.as_deref().map(|s| columns3("acc", s)).transpose()?,
            gyro: a.gyro.as_deref().map(|s| columns3("gyro", s)).transpose()?,
            time: a.time.as_deref().map(vestib::recording::ColumnSpec::parse),
            acc_unit: a.acc_unit,
            gyro_unit: a.gyro_unit,
            time_unit: a.time_unit,
            rate_hz: a.rate_hz,
            delimiter: a.delimiter,
        },
        force_unit: a.force_unit,
    })
}

impl MotionArgs {
    /// The validated settings of `vestib motion`.
    pub fn settings(&self) -> Result<crate::commands::motion::Motion, String> {
        Ok(crate::commands::motion::Motion {
            file: self.file.clone(),
            read: read_options(&self.input)?,
            motion: vestib::motion::MotionSettings {
                method: self.method,
                calibration: self.calibration.overrides(&self.input),
                pivot_radius_m: self.pivot_radius_m,
                point_radius_m: self.point_radius_m,
                lowpass_hz: self.lowpass_hz,
            },
            out: self.out.clone(),
            plot: self.plot.clone(),
            json: self.json,
        })
    }
}

impl CalibrateArgs {
    /// The validated settings of `vestib calibrate`.
    pub fn settings(&self) -> Result<crate::commands::calibrate::Calibrate, String> {
        Ok(crate::commands::calibrate::Calibrate {
            file: self.file.clone(),
            read: read_options(&self.input)?,
            settings: vestib::motion::calibration::SixPositionSettings {
                acc_unit: self.input.acc_unit,
                block_len: self.block_len,
                max_std_g: self.max_std_g,
                force_unit: self.input.force_unit,
            },
            json: self.json,
        })
    }
}

impl SynthArgs {
    /// The validated settings of `vestib synth maneuver`.
    pub fn settings(&self) -> Result<crate::commands::synth::SynthManeuver, String> {
        if !(self.pivot_radius_m >= 0.0 && self.pivot_radius_m < 2.0) {
            return Err(format!(
                "--pivot-radius-m {}: expected 0 <= R < 2 m",
                self.pivot_radius_m
            ));
        }
        let mut options = vestib::synth::ManeuverOptions {
            side: self.side,
            preset: self.preset.clone(),
            params: Vec::new(),
        };
        for (key, v) in [("hold_s", self.hold_s), ("transition_s", self.transition_s)] {
            if let Some(v) = v {
                options.params.push((key.into(), v.to_string()));
            }
        }
        options.params.extend(self.params.iter().cloned());
        Ok(crate::commands::synth::SynthManeuver {
            name: self.name,
            sensor: vestib::synth::SensorModel {
                rate_hz: self.rate_hz,
                acc_unit: self.acc_unit,
                offset_error_g: self.offset_error_g,
                gain_error: self.gain_error,
                noise_g: self.noise_g,
                drift_g_per_s: self.drift_g_per_s,
                gyro: self.gyro,
                gyro_noise_dps: self.gyro_noise_dps,
                seed: self.seed,
                ..Default::default()
            },
            options,
            pivot_radius_m: self.pivot_radius_m,
            out: self.out.clone(),
        })
    }
}
