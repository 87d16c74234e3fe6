//! The firmware calibration of a recording: its metadata (units, offsets,
//! sensitivities, full scale, placement) with the user's overrides over them; and the
//! six-position static calibration that measures offsets and sensitivities.

use crate::recording::Recording;
use std::path::PathBuf;
use vestib_firmware::calibrate::{AxisCalibration, SixPositionCalibrator, SixPositionParams};
use vestib_firmware::frame::{RemapError, AXIS_NAMES};
use vestib_firmware::{AccUnit, AxisRemap, Calibration, GyroUnit, STANDARD_GRAVITY_MPS2};

pub use super::units_check::check_units;

/// Overrides of a recording's own calibration metadata (from the command line).
#[derive(Clone, Debug, Default)]
pub struct CalibrationOverrides {
    /// Unit of the accelerometer values.
    pub acc_unit: Option<AccUnit>,
    /// Unit of the gyroscope values.
    pub gyro_unit: Option<GyroUnit>,
    /// Per-axis raw reading at 0 g, in the accelerometer unit.
    pub acc_offset: Option<[f64; 3]>,
    /// Per-axis raw change per g, in the accelerometer unit per g.
    pub acc_sensitivity: Option<[f64; 3]>,
    /// Sensor axes onto the head frame, `+x,-z,+y` style.
    pub placement: Option<String>,
    /// Keep declared units the data do not fit, with a warning (`--force-unit`).
    pub force_unit: bool,
}

/// Why a recording cannot be calibrated or run through an estimator: the recording,
/// what is missing and the flag that gives it.
#[derive(Debug, thiserror::Error)]
pub enum MotionError {
    /// Neither the file nor the flags say the accelerometer unit.
    #[error("{}: the accelerometer unit is not known; pass --acc-unit V|g|m/s2|counts", source_path.display())]
    NoAccUnit {
        /// The recording.
        source_path: PathBuf,
    },
    /// Neither the file nor the flags say the gyroscope unit.
    #[error("{}: the gyroscope unit is not known; pass --gyro-unit deg/s|rad/s", source_path.display())]
    NoGyroUnit {
        /// The recording.
        source_path: PathBuf,
    },
    /// Volts or counts without an offset and a sensitivity.
    #[error(
        "{}: raw {unit:?} need an offset and a sensitivity ({what}); pass --acc-offset \
         X,Y,Z and --acc-sensitivity X,Y,Z (or run `vestib calibrate` on a six-position \
         recording)",
        source_path.display(),
        what = if *unit == AccUnit::Volts { "V at 0 g and V/g" } else { "counts at 0 g and counts/g" }
    )]
    NoOffsetSensitivity {
        /// The recording.
        source_path: PathBuf,
        /// Its unit.
        unit: AccUnit,
    },
    /// A zero or non-finite sensitivity.
    #[error("{}: sensitivity of axis {} is {value}; it must be a non-zero number", source_path.display(), AXIS_NAMES[*axis])]
    BadSensitivity {
        /// The recording.
        source_path: PathBuf,
        /// 0 = x, 1 = y, 2 = z.
        axis: usize,
        /// The sensitivity given.
        value: f64,
    },
    /// A placement that is not a proper rotation of the axes.
    #[error("{}: placement `{placement}`: {error}", source_path.display())]
    Placement {
        /// The recording.
        source_path: PathBuf,
        /// The placement given.
        placement: String,
        /// Why it was refused.
        error: RemapError,
    },
    /// `--method fusion` on a recording without a gyroscope.
    #[error(
        "{}: --method fusion needs gyroscope columns, and this recording has none; use \
         --method tilt or pendulum, or name them with --gyro COL,COL,COL",
        source_path.display()
    )]
    NoGyro {
        /// The recording.
        source_path: PathBuf,
    },
    /// A pendulum radius outside 0 < R < 2 m.
    #[error("{flag} {value}: expected a radius in metres, 0 < R < 2")]
    Radius {
        /// The flag that sets it.
        flag: &'static str,
        /// The radius given (or read from the recording).
        value: f64,
    },
    /// A filter needs the sample rate and the recording does not give it.
    #[error("{}: --lowpass-hz needs the sample rate; pass --rate-hz", source_path.display())]
    NoRate {
        /// The recording.
        source_path: PathBuf,
    },
    /// A filter that cannot be built at this rate.
    #[error("{}: --lowpass-hz: {message}", source_path.display())]
    Filter {
        /// The recording.
        source_path: PathBuf,
        /// The firmware's reason.
        message: String,
    },
    /// The six-position calibration cannot tell which axis is vertical.
    #[error(
        "{}: raw {unit:?} need nominal `acc_offset` and `acc_sensitivity` metadata to tell \
         which axis is vertical",
        source_path.display()
    )]
    NoNominalCalibration {
        /// The recording.
        source_path: PathBuf,
        /// Its unit.
        unit: AccUnit,
    },
    /// At rest the accelerometer does not read 1 g in its declared unit.
    #[error("{}", acc_unit_message(source_path, *declared, *at_rest_g, *fits))]
    AccUnitMismatch {
        /// The recording.
        source_path: PathBuf,
        /// The unit declared (flag or file).
        declared: AccUnit,
        /// The median magnitude of the stillest windows in that unit, g.
        at_rest_g: f64,
        /// The unit the raw values fit, when one does.
        fits: Option<AccUnit>,
    },
    /// The gyroscope's angles are 57 times off the accelerometer's tilts, or its peak
    /// speed is beyond any head's, in the declared unit.
    #[error(
        "{}: the gyroscope does not fit its declared unit {declared}: {}; the data fit \
         {fits}: pass --gyro-unit {fits}\n  hint: --force-unit keeps {declared} with a warning",
        source_path.display(),
        match turned_per_tilt {
            Some(r) => format!("between still postures it turns {r:.3} times the tilt the accelerometer shows (about 1 or more when right), peak {peak_deg_s:.0} deg/s"),
            None => format!("its peak speed is {peak_deg_s:.0} deg/s"),
        }
    )]
    GyroUnitMismatch {
        /// The recording.
        source_path: PathBuf,
        /// The unit declared (flag or file).
        declared: GyroUnit,
        /// The unit the data fit.
        fits: GyroUnit,
        /// Integrated angle over tilt between still postures (median), when there are
        /// such postures.
        turned_per_tilt: Option<f64>,
        /// Peak angular speed in the declared unit, deg/s.
        peak_deg_s: f64,
    },
    /// Both the accelerometer and the gyroscope do not fit their declared units.
    #[error("{}", errors.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n"))]
    UnitMismatches {
        /// One error per sensor.
        errors: Vec<MotionError>,
    },
    /// The estimates do not make a head motion (no samples, times that go back).
    #[error(transparent)]
    Sampled(#[from] vestib_sim::motion::SampledError),
    /// The six postures were not all found.
    #[error("{}: {message}", source_path.display())]
    SixPosition {
        /// The recording.
        source_path: PathBuf,
        /// The firmware's reason.
        message: String,
    },
}

/// The message of [`MotionError::AccUnitMismatch`].
fn acc_unit_message(
    path: &std::path::Path,
    declared: AccUnit,
    at_rest_g: f64,
    fits: Option<AccUnit>,
) -> String {
    let what = match fits {
        Some(f @ (AccUnit::Volts | AccUnit::AdcCounts)) => format!(
            "the data fit {f}: pass --acc-unit {f} with --acc-offset and --acc-sensitivity (or run `vestib calibrate`)"
        ),
        Some(f) => format!("the data fit {f}: pass --acc-unit {f}"),
        None => "check --acc-unit, and --acc-offset/--acc-sensitivity for volts or counts".to_string(),
    };
    format!(
        "{}: at rest the accelerometer reads {at_rest_g:.3} g in its declared unit {declared}, not about 1 g; {what}\n  hint: --force-unit keeps {declared} with a warning",
        path.display()
    )
}

/// The accelerometer unit: the one given, else the recording's.
fn acc_unit(rec: &Recording, given: Option<AccUnit>) -> Result<AccUnit, MotionError> {
    given
        .or(rec.meta.acc_unit)
        .ok_or_else(|| MotionError::NoAccUnit {
            source_path: rec.source.clone(),
        })
}

/// Builds the firmware calibration from the recording's metadata and the overrides.
pub fn calibration_for(
    rec: &Recording,
    o: &CalibrationOverrides,
) -> Result<Calibration, MotionError> {
    let source_path = rec.source.clone();
    let unit = acc_unit(rec, o.acc_unit)?;
    let mut cal = Calibration::for_unit(unit);
    let offset = o.acc_offset.or(rec.meta.acc_offset);
    let sens = o.acc_sensitivity.or(rec.meta.acc_sensitivity);
    let raw = matches!(unit, AccUnit::Volts | AccUnit::AdcCounts);
    if raw && (offset.is_none() || sens.is_none()) {
        return Err(MotionError::NoOffsetSensitivity { source_path, unit });
    }
    for i in 0..3 {
        if let Some(off) = offset {
            cal.acc[i].offset = off[i] as f32;
        }
        if let Some(s) = sens {
            if s[i] == 0.0 || !s[i].is_finite() {
                return Err(MotionError::BadSensitivity {
                    source_path,
                    axis: i,
                    value: s[i],
                });
            }
            cal.acc[i].sensitivity = s[i] as f32;
        }
    }
    if let Some((lo, hi)) = rec.meta.acc_full_scale {
        cal.acc_full_scale = (lo as f32, hi as f32);
    }
    if let Some(u) = o.gyro_unit.or(rec.meta.gyro_unit) {
        cal.gyro_unit = u;
    } else if rec.gyro.is_some() {
        return Err(MotionError::NoGyroUnit { source_path });
    }
    if let Some(p) = o.placement.as_ref().or(rec.meta.placement.as_ref()) {
        cal.remap = AxisRemap::parse(p).map_err(|error| MotionError::Placement {
            source_path,
            placement: p.clone(),
            error,
        })?;
    }
    Ok(cal)
}

/// How the six-position calibration looks for still postures.
#[derive(Clone, Copy, Debug)]
pub struct SixPositionSettings {
    /// The accelerometer unit, overriding the file's.
    pub acc_unit: Option<AccUnit>,
    /// Samples per stillness block (at least 2).
    pub block_len: u16,
    /// A block is still when every axis' SD is below this, g.
    pub max_std_g: f32,
    /// Keep going when the data do not fit the unit (a warning instead of the error).
    pub force_unit: bool,
}

/// The result of a six-position calibration.
#[derive(Clone, Debug)]
pub struct SixPosition {
    /// The unit the offsets and sensitivities are in.
    pub unit: AccUnit,
    /// Offset and sensitivity of the x, y and z axes.
    pub axes: [AxisCalibration; 3],
    /// What the calibration kept going past (a unit forced with `--force-unit`).
    pub warnings: Vec<String>,
    /// Still segments that did not fit a posture.
    pub rejected_segments: u16,
}

/// Measures each axis' offset and sensitivity from a recording of the sensor held
/// still with each axis up and down (any order).
pub fn six_position(rec: &Recording, s: &SixPositionSettings) -> Result<SixPosition, MotionError> {
    let source_path = rec.source.clone();
    let unit = acc_unit(rec, s.acc_unit)?;
    let (nominal_offset, nominal_sensitivity) = match unit {
        AccUnit::G => (0.0, 1.0),
        AccUnit::Mps2 => (0.0, STANDARD_GRAVITY_MPS2 as f64),
        AccUnit::Volts | AccUnit::AdcCounts => {
            match (rec.meta.acc_offset, rec.meta.acc_sensitivity) {
                (Some(o), Some(s)) => (o[0], s[0]),
                _ => return Err(MotionError::NoNominalCalibration { source_path, unit }),
            }
        }
    };
    // The six postures read 1 g each in the right unit: the same check as every
    // other input path, before anything is solved.
    let overrides = CalibrationOverrides {
        acc_unit: Some(unit),
        force_unit: s.force_unit,
        ..Default::default()
    };
    let warnings = check_units(rec, &calibration_for(rec, &overrides)?, unit, s.force_unit)?;
    let mut cal = SixPositionCalibrator::new(SixPositionParams {
        nominal_offset: nominal_offset as f32,
        nominal_sensitivity: nominal_sensitivity as f32,
        block_len: s.block_len.max(2),
        max_std_g: s.max_std_g,
        ..Default::default()
    });
    for v in &rec.acc {
        cal.push(v.map(|x| x as f32));
    }
    cal.finish_segment();
    let axes = cal.solve().map_err(|e| MotionError::SixPosition {
        source_path,
        // A forced unit that does not fit is the likely cause: say so.
        message: format!(
            "{e}{}",
            warnings
                .iter()
                .map(|w| format!("\n  note: {w}"))
                .collect::<String>()
        ),
    })?;
    Ok(SixPosition {
        unit,
        axes,
        rejected_segments: cal.rejected_segments(),
        warnings,
    })
}
