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
//! ([`cwa`]) and vestib's own counts CSV ([`read_counts_csv`]).

mod agd;
pub mod cwa;
pub mod epoch_csv;
mod gt3x;

pub use agd::{read_agd, EpochRecording};
pub use epoch_csv::read_epoch_csv;
pub use gt3x::{read_gt3x, RawRecording, DEFAULT_SCALE_GT3X_PLUS, DEFAULT_SCALE_LINK};

use std::fmt;
use std::path::{Path, PathBuf};

/// Seconds from 0001-01-01 (the .NET `DateTime` epoch) to 1970-01-01.
pub const DOTNET_EPOCH_TO_UNIX_S: i64 = 62_135_596_800;

/// .NET ticks per second (a tick is 100 ns).
pub const DOTNET_TICKS_PER_S: i64 = 10_000_000;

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
pub struct ActigraphError {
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

impl fmt::Display for ActigraphError {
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

impl ActigraphError {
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

    #[test]
    fn errors_name_file_place_and_hint() {
        let e = ActigraphError::new(Path::new("a.gt3x"), "bad checksum")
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
