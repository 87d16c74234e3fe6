//! Raw acceleration -> ActiGraph activity counts, with the firmware's count algorithm
//! (the one ActiLife uses, open-sourced by ActiGraph; `vestib_firmware::activity`).
//!
//! [`count_file`] is the pipeline: [`read_raw`] (GT3X, Axivity CWA, ActiLife RAW CSV
//! or any raw CSV in g or m/s^2, with its axes in the output order) -> [`counts`] of
//! every complete epoch -> a [`CountsRun`], which `vestib counts` writes and the study
//! pipeline turns into epochs ([`CountsRun::to_epochs`]).

use crate::recording::{self, ReadError, ReadOptions};
use crate::study::devices::{self, cwa::CwaError, DeviceFileError, EpochRecording};
use std::path::{Path, PathBuf};
use vestib_firmware::activity::{ActivityCounter, CountsParams, CountsParamsError};
use vestib_firmware::frame::AxisOrder;
use vestib_firmware::{AccUnit, STANDARD_GRAVITY_MPS2};

/// Raw acceleration ready for counting: samples in the order of the output axes.
#[derive(Clone, Debug)]
pub struct RawForCounts {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Start on the device's clock, s since 1970 (local time as the device keeps it).
    pub start_s: f64,
    /// Acceleration, g, output axes 1, 2, 3.
    pub samples_g: Vec<[f64; 3]>,
    /// Names of the three output axes (`y`, `x`, `z` for ActiGraph files).
    pub axis_names: [String; 3],
    /// The device's time zone as its file states it.
    pub timezone: Option<String>,
    /// Per raw sample: filled in by the reader (idle sleep), not recorded.
    pub filled: Vec<bool>,
    /// What the reader got past, each naming the file.
    pub warnings: Vec<String>,
}

/// Device warnings as sentences that name the file.
fn named(path: &Path, warnings: Vec<String>) -> Vec<String> {
    warnings
        .into_iter()
        .map(|w| format!("{}: {w}", path.display()))
        .collect()
}

/// How to count a file.
#[derive(Clone, Debug)]
pub struct CountsSettings {
    /// Epoch length, s (1-3600).
    pub epoch_s: u16,
    /// Output axis order; default ActiLife's y, x, z for ActiGraph files, x, y, z for
    /// the others.
    pub axis_order: Option<AxisOrder>,
    /// How to read a raw CSV (columns, units, rate).
    pub read: ReadOptions,
}

/// Why a raw file could not be counted.
#[derive(Debug, thiserror::Error)]
pub enum CountsError {
    /// A raw CSV could not be read.
    #[error(transparent)]
    Recording(#[from] ReadError),
    /// A GT3X file could not be read.
    #[error(transparent)]
    Device(#[from] DeviceFileError),
    /// A CWA file could not be read.
    #[error(transparent)]
    Cwa(#[from] CwaError),
    /// Counts need acceleration in g.
    #[error("{}: counts need acceleration in g or m/s2, not {unit}\n  hint: pass --acc-unit g or m/s2 if the values are in one of them", path.display())]
    Unit {
        /// The file.
        path: PathBuf,
        /// The unit it is in.
        unit: AccUnit,
    },
    /// An ActiLife epoch export given to be counted.
    #[error("{}: this is an ActiLife epoch export: its counts are already made\n  hint: read it with `vestib epochs {}`", path.display(), path.display())]
    EpochExport {
        /// The file.
        path: PathBuf,
    },
    /// The data do not fit the declared unit.
    #[error(transparent)]
    Units {
        /// Which unit the data fit.
        source: crate::motion::MotionError,
    },
    /// No rate in the file and none given.
    #[error("{}: the sample rate is not known; pass --rate-hz", path.display())]
    NoRate {
        /// The file.
        path: PathBuf,
    },
    /// The count algorithm runs at whole rates of 30-100 Hz and epochs of 1-3600 s.
    #[error("{}: {source}", path.display())]
    Counter {
        /// The file.
        path: PathBuf,
        /// Why the samples cannot be counted.
        #[source]
        source: CounterError,
    },
}

/// Why [`counts`] cannot count samples (no file is named: [`CountsError::Counter`]
/// adds it).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum CounterError {
    /// A sample rate that is not a whole number of Hz.
    #[error(
        "sample rate {rate_hz} Hz is not a whole number of Hz: the ActiGraph count \
         algorithm takes 30-100 Hz in steps of 10, or 32, 64, 128, 256 Hz"
    )]
    FractionalRate {
        /// The rate, Hz.
        rate_hz: f64,
    },
    /// A rate or an epoch length the firmware's count algorithm does not take.
    #[error(transparent)]
    Params(#[from] CountsParamsError),
}

/// Reads a raw file for counting. ActiGraph files give ActiLife's axis order
/// (Axis1 = Y, Axis2 = X, Axis3 = Z); other files keep their column order unless
/// `axis_order` says otherwise.
pub fn read_raw(
    path: &Path,
    axis_order: Option<AxisOrder>,
    read: &ReadOptions,
) -> Result<RawForCounts, CountsError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let (mut raw, default_order) = match ext.as_str() {
        "cwa" => (read_cwa(path)?, AxisOrder::XYZ),
        "gt3x" => (read_gt3x(path)?, AxisOrder::ACTILIFE),
        "agd" => {
            return Err(CountsError::EpochExport {
                path: path.to_path_buf(),
            })
        }
        _ => match actilife_export(path) {
            Some(ActiLifeExport::Raw) => (read_actilife_raw(path, read)?, AxisOrder::ACTILIFE),
            Some(ActiLifeExport::Epochs) => {
                return Err(CountsError::EpochExport {
                    path: path.to_path_buf(),
                })
            }
            None => (read_raw_csv(path, read)?, AxisOrder::XYZ),
        },
    };
    let order = axis_order.unwrap_or(default_order);
    for v in &mut raw.samples_g {
        *v = order.apply(*v);
    }
    raw.axis_names = order.names().map(String::from);
    Ok(raw)
}

/// Axivity AX3/AX6: X, Y, Z in g; no ActiGraph axis naming.
fn read_cwa(path: &Path) -> Result<RawForCounts, CountsError> {
    let r = devices::cwa::read_cwa(path)?;
    Ok(RawForCounts {
        rate_hz: r.sample_rate_hz,
        start_s: r.start_unix_s,
        samples_g: r.acc_g.iter().map(|v| v.map(f64::from)).collect(),
        axis_names: AxisOrder::XYZ.names().map(String::from),
        timezone: None,
        filled: vec![false; r.acc_g.len()],
        warnings: named(path, r.warnings),
    })
}

fn read_gt3x(path: &Path) -> Result<RawForCounts, CountsError> {
    let r = devices::read_gt3x(path)?;
    Ok(RawForCounts {
        rate_hz: r.sample_rate_hz,
        start_s: r.start_unix_s,
        samples_g: r.acc_g.iter().map(|v| v.map(f64::from)).collect(),
        axis_names: AxisOrder::XYZ.names().map(String::from),
        timezone: r.timezone,
        filled: r.filled,
        warnings: named(path, r.warnings),
    })
}

/// Which ActiLife export a text file is, from its first ten lines.
enum ActiLifeExport {
    /// RAW to CSV: acceleration in g.
    Raw,
    /// Epoch counts.
    Epochs,
}

/// The ActiLife export `path` is, if it is one (read from its first 4 KiB).
fn actilife_export(path: &Path) -> Option<ActiLifeExport> {
    use std::io::Read;
    let mut head = Vec::with_capacity(4096);
    std::fs::File::open(path)
        .ok()?
        .take(4096)
        .read_to_end(&mut head)
        .ok()?;
    let text = String::from_utf8_lossy(&head);
    if !devices::actilife_raw::is_actilife_export(&text) {
        return None;
    }
    Some(if devices::actilife_raw::is_raw_export(&text) {
        ActiLifeExport::Raw
    } else {
        ActiLifeExport::Epochs
    })
}

/// An ActiLife RAW CSV export: its header's start, rate and serial; X, Y, Z in g.
fn read_actilife_raw(path: &Path, read: &ReadOptions) -> Result<RawForCounts, CountsError> {
    let r = devices::actilife_raw::read_actilife_raw(path, read.delimited.rate_hz)?;
    let n = r.acc_g.len();
    Ok(RawForCounts {
        rate_hz: r.sample_rate_hz,
        start_s: r.start_unix_s,
        samples_g: r.acc_g,
        axis_names: AxisOrder::XYZ.names().map(String::from),
        timezone: None,
        filled: vec![false; n],
        warnings: named(path, r.warnings),
    })
}

/// Any other delimited raw file, in g or m/s^2.
fn read_raw_csv(path: &Path, read: &ReadOptions) -> Result<RawForCounts, CountsError> {
    let rec = recording::read_samples(path, read)?;
    let unit = read.delimited.acc_unit.or(rec.meta.acc_unit);
    let scale = match unit {
        Some(AccUnit::G) | None => 1.0,
        Some(AccUnit::Mps2) => 1.0 / STANDARD_GRAVITY_MPS2 as f64,
        Some(unit) => {
            return Err(CountsError::Unit {
                path: path.to_path_buf(),
                unit,
            })
        }
    };
    // Counts need g: the data must read 1 g at rest in the unit they are taken in.
    let declared = unit.unwrap_or(AccUnit::G);
    let cal = vestib_firmware::Calibration::for_unit(declared);
    let mut warnings = rec.warnings();
    warnings.extend(
        crate::motion::calibration::check_units(&rec, &cal, declared, read.force_unit)
            .map_err(|source| CountsError::Units { source })?,
    );
    let rate_hz = rec
        .meta
        .rate_hz
        .or_else(|| recording::median_step_s(&rec.t_s).map(|h| 1.0 / h))
        .ok_or_else(|| CountsError::NoRate {
            path: path.to_path_buf(),
        })?;
    Ok(RawForCounts {
        rate_hz,
        start_s: rec.t_s.first().copied().unwrap_or(0.0),
        samples_g: rec.acc.iter().map(|v| v.map(|c| c * scale)).collect(),
        axis_names: AxisOrder::XYZ.names().map(String::from),
        timezone: None,
        filled: vec![false; rec.acc.len()],
        warnings,
    })
}

/// Counts of every complete epoch (the incomplete last one is dropped, as agcounts and
/// ActiLife do).
pub fn counts(raw: &RawForCounts, epoch_s: u16) -> Result<Vec<[u32; 3]>, CounterError> {
    let rate = raw.rate_hz.round();
    if (raw.rate_hz - rate).abs() > 1e-6 || !(1.0..=u16::MAX as f64).contains(&rate) {
        return Err(CounterError::FractionalRate {
            rate_hz: raw.rate_hz,
        });
    }
    let params = CountsParams {
        sample_rate_hz: rate as u16,
        epoch_s,
    };
    let mut counter = ActivityCounter::new(params)?;
    let mut out = Vec::new();
    counter.push_slice(&raw.samples_g, |e| out.push(e.counts));
    // The 32-128 Hz resampler still holds 0.5 s, which may complete a last epoch.
    out.extend(counter.finish().map(|e| e.counts));
    Ok(out)
}

/// A raw file and its counts.
#[derive(Clone, Debug)]
pub struct CountsRun {
    /// The file.
    pub path: PathBuf,
    /// The samples counted.
    pub raw: RawForCounts,
    /// Epoch length, s.
    pub epoch_s: u16,
    /// Counts of axes 1, 2, 3 per complete epoch.
    pub epochs: Vec<[u32; 3]>,
}

/// The counting pipeline: read, reorder the axes, count.
pub fn count_file(path: &Path, settings: &CountsSettings) -> Result<CountsRun, CountsError> {
    let raw = read_raw(path, settings.axis_order, &settings.read)?;
    let epochs = counts(&raw, settings.epoch_s).map_err(|source| CountsError::Counter {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(CountsRun {
        path: path.to_path_buf(),
        raw,
        epoch_s: settings.epoch_s,
        epochs,
    })
}

impl CountsRun {
    /// Device-clock start of epoch `i`, s since 1970.
    pub fn epoch_start_s(&self, i: usize) -> f64 {
        self.raw.start_s + i as f64 * f64::from(self.epoch_s)
    }

    /// Raw samples of epoch `i` that the reader filled in.
    pub fn filled_in_epoch(&self, i: usize) -> u32 {
        let per_epoch = (self.raw.rate_hz * f64::from(self.epoch_s)).round() as usize;
        let n = self.raw.filled.len();
        let span = (i * per_epoch).min(n)..((i + 1) * per_epoch).min(n);
        self.raw.filled[span].iter().filter(|f| **f).count() as u32
    }

    /// Total counts per axis.
    pub fn totals(&self) -> [u64; 3] {
        let mut t = [0u64; 3];
        for c in &self.epochs {
            for k in 0..3 {
                t[k] += u64::from(c[k]);
            }
        }
        t
    }

    /// Raw samples the reader filled in.
    pub fn filled_samples(&self) -> usize {
        self.raw.filled.iter().filter(|f| **f).count()
    }

    /// The counts as an epoch recording, as if read back from `vestib counts` output
    /// (the reader's warnings stay in `raw.warnings`).
    pub fn to_epochs(&self) -> EpochRecording {
        let n = self.epochs.len();
        EpochRecording {
            epoch_s: u32::from(self.epoch_s),
            start_unix_s: self.raw.start_s,
            timezone: self.raw.timezone.clone(),
            serial: None,
            axis1: self.epochs.iter().map(|c| c[0]).collect(),
            axis2: self.epochs.iter().map(|c| c[1]).collect(),
            axis3: self.epochs.iter().map(|c| c[2]).collect(),
            steps: None,
            timestamps_unix_s: (0..n).map(|i| self.epoch_start_s(i)).collect(),
            filled_samples: Some((0..n).map(|i| self.filled_in_epoch(i)).collect()),
            settings: Vec::new(),
            warnings: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actilife_raw_csv_is_read_with_its_rate() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("raw.csv");
        let mut text = String::from(
            "------------ Data File Created By ActiGraph GT3X+ ActiLife v6.13.4 Firmware v1.7.2 date format M/d/yyyy at 30 Hz  Filter Normal -----------\r\n\
             Serial Number: CLE2B21130054\r\nStart Time 08:00:00\r\nStart Date 6/13/2023\r\nEpoch Period (hh:mm:ss) 00:00:00\r\n\
             Download Time 10:00:00\r\nDownload Date 6/13/2023\r\nCurrent Memory Address: 0\r\n\
             Current Battery Voltage: 4.1     Mode = 12\r\n--------------------------------------------------\r\n\
             Accelerometer X,Accelerometer Y,Accelerometer Z\r\n",
        );
        for i in 0..600 {
            let t = i as f64 / 30.0;
            text += &format!(
                "{:.3},{:.3},{:.3}\r\n",
                0.5 * (6.0 * t).sin(),
                0.1,
                1.0 + 0.3 * (3.0 * t).cos()
            );
        }
        std::fs::write(&p, text).unwrap();
        let raw = read_raw(&p, None, &ReadOptions::default()).unwrap();
        assert_eq!(raw.rate_hz, 30.0);
        assert_eq!(raw.samples_g.len(), 600);
        let c = counts(&raw, 10).unwrap();
        assert_eq!(c.len(), 2);
        // ActiLife's Axis1 is the Y column (constant here), Axis2 the X column.
        assert!(c[0][0] == 0 && c[0][1] > 0, "{c:?}");
    }
}
