//! The files accelerometer studies come in: raw acceleration and epoch counts.
//!
//! ActiGraph:
//! - [`read_gt3x`]: a `.gt3x` zip (`info.txt` + `log.bin` records) to
//!   [`RawRecording`], acceleration in g, axes in X, Y, Z order.
//! - [`read_agd`]: an ActiLife `.agd` SQLite database to [`EpochRecording`], counts
//!   per epoch with ActiLife's Axis1, Axis2, Axis3 (Axis1 = the device's Y axis,
//!   Axis2 = X, Axis3 = Z; REFERENCE.md section 9).
//!
//! Times are the device's local clock, written as if it were UTC ("local Unix
//! seconds"): ActiGraph stores local wall time, and the offset, when the file says it,
//! is in `timezone`. Formats: actigraph/GT3X-File-Format on GitHub (README.md,
//! LogRecords/Activity.md, info.txt.md), checked against pygt3x.
//!
//! Also ActiLife's epoch CSV export ([`read_epoch_csv`]), Axivity's `.cwa` raw files
//! ([`cwa`]) and vestib's own counts CSV ([`counts_csv`]).
//!
//! The binary raw readers decode as a stream: [`stream_gt3x`] and [`cwa::stream_cwa`]
//! hand their samples, a record or block at a time, to a [`RawSink`] and keep nothing
//! of the recording, so counting a week of 100 Hz data takes the memory of one record.
//! The whole-file readers ([`read_gt3x`], [`cwa::read_cwa`]) are those streams
//! collected. The CSV readers stream too: their first 8 MiB are read as a whole file
//! is (header, columns, units, rate, every check), the rows after them parsed with
//! that layout a MiB at a time ([`actilife_raw::stream_actilife_raw`],
//! `crate::recording::open_stream`, both on `crate::table::for_each_chunk`).

mod actilife_header;
pub mod actilife_raw;
mod agd;
pub mod counts_csv;
pub mod cwa;
pub mod epoch_csv;
mod gt3x;

pub use agd::read_agd;
pub use counts_csv::read_counts_csv_text;
pub use epoch_csv::read_epoch_csv;
pub use gt3x::{
    read_gt3x, stream_gt3x, Gt3xMeta, RawRecording, DEFAULT_SCALE_GT3X_PLUS, DEFAULT_SCALE_LINK,
};

use crate::limits;
use std::fmt;
use std::path::{Path, PathBuf};

/// Where a streaming raw reader puts its samples, in file order. Sample `i` of the
/// stream (recorded and filled alike) is at `start + i / rate`.
pub trait RawSink {
    /// The sample rate, Hz: called once, before any samples.
    fn rate(&mut self, rate_hz: f64);
    /// Samples as the file holds them: acceleration in g, in the reader's axis order
    /// (X, Y, Z for every device here).
    fn recorded(&mut self, acc_g: &[[f64; 3]]);
    /// `n` samples the reader filled in where the file has none (idle sleep, a record
    /// skipped for its checksum, a gap between blocks), each `acc_g`, the last sample
    /// before them. Given as a run, never as `n` values.
    fn filled(&mut self, acc_g: [f64; 3], n: usize);
    /// Angular rate, deg/s, X, Y, Z, of the samples the next [`RawSink::recorded`]
    /// call gives (AX6 `.cwa` files only); ignored unless a sink wants it.
    fn recorded_gyro(&mut self, _gyro_dps: &[[f64; 3]]) {}
}

/// A [`RawSink`] that keeps every sample, for the whole-file readers (the device
/// values are `f32` widened to `f64`, so narrowing them back is exact).
#[derive(Clone, Debug, Default)]
pub(crate) struct Collected {
    pub rate_hz: f64,
    pub acc_g: Vec<[f32; 3]>,
    pub gyro_dps: Vec<[f32; 3]>,
    pub filled: Vec<bool>,
}

impl RawSink for Collected {
    fn rate(&mut self, rate_hz: f64) {
        self.rate_hz = rate_hz;
    }
    fn recorded(&mut self, acc_g: &[[f64; 3]]) {
        self.acc_g.extend(acc_g.iter().map(|v| v.map(|c| c as f32)));
        self.filled.resize(self.acc_g.len(), false);
    }
    fn filled(&mut self, acc_g: [f64; 3], n: usize) {
        self.acc_g
            .resize(self.acc_g.len() + n, acc_g.map(|c| c as f32));
        self.filled.resize(self.acc_g.len(), true);
        if let Some(&g) = self.gyro_dps.last() {
            self.gyro_dps.resize(self.acc_g.len(), g);
        }
    }
    fn recorded_gyro(&mut self, gyro_dps: &[[f64; 3]]) {
        self.gyro_dps
            .extend(gyro_dps.iter().map(|v| v.map(|c| c as f32)));
    }
}

/// Reads from `r` until `buf` is full or the input ends (a short read is not the end);
/// returns the bytes read. The binary readers' one way to take a record or block.
pub(crate) fn read_full<R: std::io::Read>(r: &mut R, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// Epoch counts, whichever file they came from (`.agd`, ActiLife epoch CSV, `vestib
/// counts` output).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EpochRecording {
    /// Epoch length, s (`.agd`: `settings.epochlength`).
    pub epoch_s: u32,
    /// The recording's start, local Unix seconds (`.agd`: `settings.startdatetime`;
    /// the first row's time when the file does not say).
    pub start_unix_s: f64,
    /// Time zone setting as written, when the file has one.
    pub timezone: Option<String>,
    /// The device's serial number (`.agd`: `settings.deviceserial`).
    pub serial: Option<String>,
    /// ActiLife Axis1 (device Y) counts per epoch.
    pub axis1: Vec<u32>,
    /// ActiLife Axis2 (device X) counts per epoch.
    pub axis2: Vec<u32>,
    /// ActiLife Axis3 (device Z) counts per epoch.
    pub axis3: Vec<u32>,
    /// Steps per epoch, when the `data` table has a `steps` column.
    pub steps: Option<Vec<u32>>,
    /// Start of each epoch, local Unix seconds, ascending.
    pub timestamps_unix_s: Vec<f64>,
    /// Raw samples per epoch that the reader filled in (idle sleep), when known
    /// (`vestib counts` output carries them; ActiLife files do not).
    pub filled_samples: Option<Vec<u32>>,
    /// The file's settings, name and value, in file order (`.agd`: every `settings`
    /// row in settingID order; epoch CSV: the header lines).
    pub settings: Vec<(String, String)>,
    /// Problems the reader got past: gaps, count mismatches.
    pub warnings: Vec<String>,
}

impl EpochRecording {
    /// Number of epochs.
    pub fn len(&self) -> usize {
        self.axis1.len()
    }

    /// Whether there are no epochs.
    pub fn is_empty(&self) -> bool {
        self.axis1.is_empty()
    }

    /// Vector magnitude of epoch `i`'s counts, sqrt(a1^2 + a2^2 + a3^2).
    pub fn vector_magnitude(&self, i: usize) -> f64 {
        vestib_firmware::activity::vector_magnitude([self.axis1[i], self.axis2[i], self.axis3[i]])
    }
}

/// Reads any supported epoch file: `.agd`, an ActiLife epoch CSV or a `vestib counts`
/// CSV, either of the two also gzip-compressed (`.csv.gz`).
pub fn read_epochs(path: &Path) -> Result<EpochRecording, DeviceFileError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if ext == "agd" {
        return read_agd(path);
    }
    let bytes = if ext == "gz" {
        read_gzip(path)?
    } else {
        std::fs::read(path).map_err(|e| {
            DeviceFileError::new(path, "cannot read the file")
                .caused_by(e)
                .hint("check the path and that the file is readable")
        })?
    };
    let text = crate::table::text_of(path, bytes)
        .map_err(|e| DeviceFileError::new(path, "not a text epoch file").caused_by(e))?;
    if counts_csv::is_counts_csv(&text) {
        read_counts_csv_text(path, &text)
    } else {
        epoch_csv::read_epoch_csv_text(path, &text)
    }
}

/// The bytes of a gzip-compressed file (`.csv.gz`; several members are read as one),
/// within [`limits::GZIP_INFLATED_BYTES`] and [`limits::GZIP_RATIO`].
fn read_gzip(path: &Path) -> Result<Vec<u8>, DeviceFileError> {
    read_gzip_capped(path, limits::GZIP_INFLATED_BYTES.get() as u64)
}

/// Inflating stops beyond `cap` bytes, or beyond [`limits::GZIP_RATIO`] times the
/// file's size once past 64 MiB; a last member whose trailer (ISIZE, the size modulo
/// 2^32, RFC 1952 section 2.3.1) already says more than `cap` is refused before any
/// inflating.
fn read_gzip_capped(path: &Path, cap: u64) -> Result<Vec<u8>, DeviceFileError> {
    use std::io::{Read, Seek, SeekFrom};
    let open_err = |e: std::io::Error| {
        DeviceFileError::new(path, "cannot read the file")
            .caused_by(e)
            .hint("check the path and that the file is readable")
    };
    let mut file = std::fs::File::open(path).map_err(open_err)?;
    let compressed = file.metadata().map_err(open_err)?.len();
    let too_big = |what: String| {
        DeviceFileError::new(path, what).hint(format!(
            "an epoch file is expected to be far smaller (a year of 1-s epochs is under 2 GB): \
             this is not an epoch CSV, or holds far more than one recording; split it, or \
             decompress it and check what it holds ({})",
            limits::GZIP_INFLATED_BYTES.hint()
        ))
    };
    if compressed >= 18 {
        let mut isize = [0u8; 4];
        file.seek(SeekFrom::End(-4))
            .and_then(|_| file.read_exact(&mut isize))
            .and_then(|_| file.seek(SeekFrom::Start(0)).map(|_| ()))
            .map_err(open_err)?;
        let declared = u64::from(u32::from_le_bytes(isize));
        if declared > cap {
            return Err(too_big(format!(
                "its gzip trailer says it inflates to {} MiB, more than {} MiB",
                declared >> 20,
                cap >> 20
            )));
        }
    }
    let by_ratio = (limits::GZIP_RATIO.get() * compressed as f64) as u64;
    let stop = cap.min(by_ratio.max(64 << 20));
    let mut bytes = Vec::new();
    flate2::read::MultiGzDecoder::new(std::io::BufReader::new(file))
        .take(stop + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| {
            DeviceFileError::new(path, "not a readable gzip file")
                .caused_by(e)
                .hint("decompress it or check it is complete")
        })?;
    if bytes.len() as u64 > stop {
        return Err(too_big(format!(
            "inflates to more than {} MiB ({} times its {compressed} bytes)",
            stop >> 20,
            bytes.len() as u64 / compressed.max(1)
        )));
    }
    Ok(bytes)
}

/// Seconds from 0001-01-01 (the .NET `DateTime` epoch) to 1970-01-01.
pub const DOTNET_EPOCH_TO_UNIX_S: i64 = 62_135_596_800;

/// .NET ticks per second (a tick is 100 ns).
const DOTNET_TICKS_PER_S: i64 = 10_000_000;

/// .NET ticks (100 ns since 0001-01-01, local time in ActiGraph files) to local Unix
/// seconds: `ticks / 1e7 - 62135596800`.
pub fn dotnet_ticks_to_unix_s(ticks: i64) -> f64 {
    let whole_s = ticks.div_euclid(DOTNET_TICKS_PER_S) - DOTNET_EPOCH_TO_UNIX_S;
    let frac_ticks = ticks.rem_euclid(DOTNET_TICKS_PER_S);
    whole_s as f64 + frac_ticks as f64 / DOTNET_TICKS_PER_S as f64
}

/// Parses an ActiGraph UTC offset such as `-05:00:00`, `+01:00` or `05:30:00` to
/// seconds east of UTC.
pub fn parse_utc_offset_s(text: &str) -> Option<i32> {
    let t = text.trim();
    let (sign, rest) = match t.as_bytes().first()? {
        b'-' => (-1, &t[1..]),
        b'+' => (1, &t[1..]),
        _ => (1, t),
    };
    let mut parts = rest.split(':');
    let h: i32 = parts.next()?.trim().parse().ok()?;
    let m: i32 = parts.next().map_or(Some(0), |p| p.trim().parse().ok())?;
    let s: i32 = parts.next().map_or(Some(0), |p| p.trim().parse().ok())?;
    if parts.next().is_some()
        || !(0..=14).contains(&h)
        || !(0..60).contains(&m)
        || !(0..60).contains(&s)
    {
        return None;
    }
    Some(sign * (h * 3600 + m * 60 + s))
}

/// Where in an ActiGraph file a problem is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Location {
    /// An entry of the `.gt3x` zip, e.g. `info.txt`.
    Entry(String),
    /// 1-based line of a text entry or file.
    Line { entry: Option<String>, line: usize },
    /// 1-based `log.bin` record and its byte offset in `log.bin`.
    Record { index: usize, offset: u64 },
    /// A `settings` row of an `.agd` file, by name.
    Setting(String),
    /// 1-based row of the `.agd` `data` table in timestamp order.
    Row(usize),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Entry(name) => write!(f, "entry {name}"),
            Self::Line {
                entry: Some(name),
                line,
            } => write!(f, "{name} line {line}"),
            Self::Line { entry: None, line } => write!(f, "line {line}"),
            Self::Record { index, offset } => {
                write!(f, "log.bin record {index} (byte {offset})")
            }
            Self::Setting(name) => write!(f, "setting '{name}'"),
            Self::Row(row) => write!(f, "data row {row}"),
        }
    }
}

/// A failure reading an ActiGraph file: which file, where in it, what was expected,
/// and what to do about it.
#[derive(Debug, thiserror::Error)]
pub struct DeviceFileError {
    pub path: PathBuf,
    pub location: Option<Location>,
    /// What went wrong and what was expected.
    pub message: String,
    /// What the user can do about it.
    pub hint: Option<String>,
    /// The underlying I/O, zip or SQLite error, when there is one.
    #[source]
    pub source: Option<Box<dyn std::error::Error + Send + Sync + 'static>>,
}

impl fmt::Display for DeviceFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(loc) = &self.location {
            write!(f, ", {loc}")?;
        }
        write!(f, ": {}", self.message)?;
        if let Some(src) = &self.source {
            write!(f, " ({src})")?;
        }
        if let Some(h) = &self.hint {
            write!(f, "\n  hint: {h}")?;
        }
        Ok(())
    }
}

impl DeviceFileError {
    pub fn new(path: &Path, message: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            location: None,
            message: message.into(),
            hint: None,
            source: None,
        }
    }
    pub fn at(mut self, location: Location) -> Self {
        self.location = Some(location);
        self
    }
    pub fn hint(mut self, hint: impl Into<String>) -> Self {
        self.hint = Some(hint.into());
        self
    }
    pub fn caused_by(mut self, source: impl std::error::Error + Send + Sync + 'static) -> Self {
        self.source = Some(Box::new(source));
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_convert_to_unix_seconds() {
        // example.gt3x Start Date, 2023-06-13 08:34:00 local.
        assert_eq!(
            dotnet_ticks_to_unix_s(638_222_420_400_000_000),
            1_686_645_240.0
        );
        assert_eq!(dotnet_ticks_to_unix_s(621_355_968_000_000_000), 0.0);
        assert_eq!(dotnet_ticks_to_unix_s(621_355_968_005_000_000), 0.5);
    }

    #[test]
    fn utc_offsets_parse() {
        assert_eq!(parse_utc_offset_s("-05:00:00"), Some(-5 * 3600));
        assert_eq!(parse_utc_offset_s("+05:30"), Some(5 * 3600 + 1800));
        assert_eq!(parse_utc_offset_s("01:00:00"), Some(3600));
        assert_eq!(parse_utc_offset_s("Eastern"), None);
    }

    /// Issue 18: a gzip bomb is refused at the cap, naming the file and the cap,
    /// instead of being inflated whole.
    #[test]
    fn gzip_bomb_is_refused_at_the_cap() {
        use std::io::Write;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bomb.csv.gz");
        let mut gz = flate2::write::GzEncoder::new(
            std::fs::File::create(&path).unwrap(),
            flate2::Compression::best(),
        );
        let zeros = vec![b'0'; 1 << 20];
        for _ in 0..8 {
            gz.write_all(&zeros).unwrap();
        }
        gz.finish().unwrap();
        assert_eq!(read_gzip_capped(&path, 16 << 20).unwrap().len(), 8 << 20);
        let e = read_gzip_capped(&path, 4 << 20).unwrap_err().to_string();
        assert!(
            e.contains("bomb.csv.gz") && e.contains("more than 4 MiB"),
            "{e}"
        );
        assert!(
            e.contains("trailer") && e.contains("--allow-large"),
            "refused before inflating: {e}"
        );
        // A second member whose trailer says 1 byte: the trailer passes, inflating stops
        // at the cap.
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .unwrap();
        let mut gz = flate2::write::GzEncoder::new(&mut f, flate2::Compression::best());
        gz.write_all(b"x").unwrap();
        gz.finish().unwrap();
        let e = read_gzip_capped(&path, 4 << 20).unwrap_err().to_string();
        assert!(e.contains("inflates to more than 4 MiB"), "{e}");
    }

    #[test]
    fn errors_name_file_place_and_hint() {
        let e = DeviceFileError::new(Path::new("a.gt3x"), "bad checksum")
            .at(Location::Record {
                index: 3,
                offset: 120,
            })
            .hint("re-download the file");
        assert_eq!(
            e.to_string(),
            "a.gt3x, log.bin record 3 (byte 120): bad checksum\n  hint: re-download the file"
        );
    }
}
