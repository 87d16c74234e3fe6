//! The ten header lines ActiLife writes above its CSV exports, epoch and RAW alike.
//!
//! Line 1 `------------ Data File Created By ActiGraph GT3X+ ActiLife v6.13.4 Firmware
//! v1.7.2 date format M/d/yyyy at 30 Hz  Filter Normal -----------` (the device, the
//! date format of every date in the file and, in RAW exports, the sample rate), then
//! `Serial Number:`, `Start Time`, `Start Date`, `Epoch Period (hh:mm:ss)` (00:00:00 in
//! RAW exports), `Download Time`, `Download Date`, `Current Memory Address:`, `Current
//! Battery Voltage: ... Mode = N`, and a dashes line (REFERENCE.md section 9; the same
//! layout MIMSunit's `import_actigraph_meta` reads).

use super::{DeviceFileError, Location};
use crate::table::{self, Options, TableError};
use std::path::Path;

/// Lines in ActiLife's header.
pub(super) const HEADER_LINES: usize = 10;

/// Header keys kept in `settings` with their values.
const HEADER_KEYS: [&str; 8] = [
    "Serial Number",
    "Start Time",
    "Start Date",
    "Epoch Period (hh:mm:ss)",
    "Download Time",
    "Download Date",
    "Current Memory Address",
    "Current Battery Voltage",
];

/// What the header lines say.
pub(super) struct Header {
    /// The date format of line 1 as written (`M/d/yyyy`, `dd/MM/yyyy`, ...).
    pub date_format: String,
    /// The order of day, month and year in that format.
    pub order: DateOrder,
    /// Start Date + Start Time, device-clock seconds since 1970.
    pub start_s: Option<f64>,
    /// `Mode = N` of the battery line.
    pub mode: Option<u32>,
    /// `Serial Number:`.
    pub serial: Option<String>,
    /// `Epoch Period (hh:mm:ss)` in seconds, with its line: 0 in RAW exports.
    pub epoch: Option<(u32, usize)>,
    /// `at N Hz` of line 1 (RAW exports), Hz.
    pub rate_hz: Option<f64>,
    /// The device named on line 1 (`GT3X+`, `wGT3X-BT`, ...).
    pub device: Option<String>,
    /// Every key/value line in file order (`Mode` last, when the battery line has it).
    pub settings: Vec<(String, String)>,
}

/// The ten header lines (CR removed) and the byte offset of the line after them;
/// `what` names the export in the error ("epoch", "RAW").
pub(super) fn split_preamble<'t>(
    path: &Path,
    text: &'t str,
    what: &str,
) -> Result<(Vec<&'t str>, usize), DeviceFileError> {
    let mut lines = Vec::with_capacity(HEADER_LINES);
    let mut offset = 0;
    for line in text.split_inclusive('\n').take(HEADER_LINES) {
        offset += line.len();
        lines.push(line.trim_end_matches(['\n', '\r']));
    }
    if lines.len() < HEADER_LINES || !lines[0].contains("ActiGraph") {
        return Err(DeviceFileError::new(
            path,
            "expected ActiLife's 10 header lines starting '------------ Data File Created By ActiGraph'",
        )
        .at(at(1))
        .hint(format!(
            "export the {what} file from ActiLife with its header, or read the data with the generic CSV reader"
        )));
    }
    Ok((lines, offset))
}

/// Reads the header's lines: line 1's device, date format and rate, then the key/value
/// lines.
pub(super) fn read_header(path: &Path, lines: &[&str]) -> Result<Header, DeviceFileError> {
    let date_format = lines[0]
        .split("date format")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .unwrap_or("M/d/yyyy")
        .to_owned();
    let order = DateOrder::from_format(&date_format).ok_or_else(|| {
        DeviceFileError::new(path, format!("unknown date format '{date_format}'"))
            .at(at(1))
            .hint("expected a format such as M/d/yyyy or dd/MM/yyyy")
    })?;
    let mut h = Header {
        rate_hz: line1_rate_hz(lines[0]),
        device: line1_device(lines[0]),
        date_format,
        order,
        start_s: None,
        mode: None,
        serial: None,
        epoch: None,
        settings: Vec::new(),
    };
    let mut start_date = None;
    let mut start_time = None;
    for (i, line) in lines[1..HEADER_LINES - 1].iter().enumerate() {
        let line_no = i + 2;
        let value_after = |key: &str| {
            line.strip_prefix(key)
                .map(|v| v.trim().trim_start_matches(':').trim())
        };
        if let Some(v) = value_after("Serial Number") {
            h.serial = Some(v.to_owned()).filter(|v| !v.is_empty());
        } else if let Some(v) = value_after("Start Time") {
            start_time =
                Some(parse_hms(v).ok_or_else(|| bad(path, line_no, "Start Time", v, "HH:MM:SS"))?);
        } else if let Some(v) = value_after("Start Date") {
            start_date = Some(
                h.order
                    .parse(v)
                    .ok_or_else(|| bad(path, line_no, "Start Date", v, &h.date_format))?,
            );
        } else if let Some(v) = value_after("Epoch Period (hh:mm:ss)") {
            let s = parse_hms_span(v)
                .filter(|s| *s <= MAX_EPOCH_PERIOD_S)
                .ok_or_else(|| {
                    bad(path, line_no, "Epoch Period", v, "hh:mm:ss of at most 01:00:00")
                        .hint("ActiLife writes epochs of 00:00:01 to 00:01:00; fix the header line or re-export the file")
                })?;
            h.epoch = Some((s, line_no));
        } else if let Some(v) = value_after("Current Battery Voltage") {
            h.mode = v
                .split("Mode =")
                .nth(1)
                .and_then(|m| m.trim().parse::<u32>().ok());
        }
        let key = HEADER_KEYS.iter().find(|k| line.starts_with(**k));
        match key {
            Some(k) => h
                .settings
                .push(((*k).to_owned(), value_after(k).unwrap_or("").to_owned())),
            None => h.settings.push((line.trim().to_owned(), String::new())),
        }
    }
    if let Some(m) = h.mode {
        h.settings.push(("Mode".to_owned(), m.to_string()));
    }
    h.start_s = match (start_date, start_time) {
        (Some(d), Some(t)) => Some(d as f64 * 86_400.0 + t as f64),
        _ => None,
    };
    Ok(h)
}

/// `at 30 Hz` on line 1, Hz.
fn line1_rate_hz(line: &str) -> Option<f64> {
    let words: Vec<&str> = line.split_whitespace().collect();
    words
        .windows(3)
        .find(|w| w[0] == "at" && w[2].starts_with("Hz"))
        .and_then(|w| w[1].parse::<f64>().ok())
        .filter(|hz| hz.is_finite() && *hz > 0.0)
}

/// The device after `Data File Created By ActiGraph` on line 1.
fn line1_device(line: &str) -> Option<String> {
    let rest = line.split("Created By ActiGraph").nth(1)?;
    let word = rest.split_whitespace().next()?;
    (word != "ActiLife" && !word.starts_with('-')).then(|| word.to_owned())
}

/// A line of the file.
pub(super) fn at(line: usize) -> Location {
    Location::Line { entry: None, line }
}

/// `what` `value` on `line` is not `expected`.
pub(super) fn bad(
    path: &Path,
    line: usize,
    what: &str,
    value: &str,
    expected: &str,
) -> DeviceFileError {
    DeviceFileError::new(path, format!("{what} '{value}': expected {expected}")).at(at(line))
}

/// The table reader's error (wrong number of fields, quoting) as an ActiLife
/// reader's.
pub(super) fn table_error(path: &Path, e: TableError) -> DeviceFileError {
    match e {
        TableError::FieldCount {
            line,
            found,
            expected,
            header_line,
            delimiter,
            ..
        } => DeviceFileError::new(
            path,
            format!("expected {expected} fields as on line {header_line}, found {found}"),
        )
        .at(at(line))
        .hint(format!(
            "check for a missing or extra delimiter ({delimiter}) on that line, or a \
             truncated file"
        )),
        TableError::Syntax { line, message, .. } => {
            let e = DeviceFileError::new(path, format!("cannot read the CSV: {message}"))
                .hint("check the quoting of that line");
            match line {
                Some(l) => e.at(at(l)),
                None => e,
            }
        }
        other => {
            DeviceFileError::new(path, "the rows after the header cannot be read").caused_by(other)
        }
    }
}

/// The rows after the header: with a column-header line when the first field of the
/// first line holds a letter and is not a date-time, else numbered columns. `None`
/// when there are no rows.
pub(super) fn rows_reader<'t>(
    path: &'t Path,
    body: &'t str,
) -> Result<Option<table::Reader<'t>>, DeviceFileError> {
    let Some(first) = body.lines().find(|l| !l.trim().is_empty()) else {
        return Ok(None);
    };
    let cell = first.split([',', ';', '\t']).next().unwrap_or("").trim();
    let named = cell.chars().any(|c| c.is_ascii_alphabetic()) && !looks_like_time(cell);
    let opts = Options {
        no_header: !named,
        ..Options::default()
    };
    table::Reader::new(path, body, HEADER_LINES + 1, opts)
        .map(Some)
        .map_err(|e| table_error(path, e))
}

/// A date-time cell (`5/5/2016 00:00:00.000`, `2016-05-05T00:00:00`).
pub(super) fn looks_like_time(cell: &str) -> bool {
    cell.contains(':') && cell.chars().next().is_some_and(|c| c.is_ascii_digit())
}

/// The longest Epoch Period accepted, seconds: 1 h. ActiLife offers epochs of 1 s to
/// 60 s (and a few minutes when re-integrating); an hour is past any of them, and
/// bounds the times computed from it.
pub(super) const MAX_EPOCH_PERIOD_S: u32 = 3600;

/// The years a date may have: 1900 to 2100. ActiGraph devices date from 2005 on;
/// the span leaves room for clocks never set (2000-01-01) without letting a huge year
/// through to the date arithmetic.
pub(super) const YEAR_RANGE: std::ops::RangeInclusive<i64> = 1900..=2100;

/// `HH:MM:SS` (or `HH:MM`) to seconds, hours below 24 (a time of day; see
/// [`parse_hms_span`] for a duration).
pub(super) fn parse_hms(text: &str) -> Option<u32> {
    parse_hms_span(text).filter(|s| *s < 86_400)
}

/// `HH:MM:SS` (or `HH:MM`) to seconds, any number of hours that fits (checked: a huge
/// hour field is `None`, never a wrapped value).
pub(super) fn parse_hms_span(text: &str) -> Option<u32> {
    let mut parts = text.trim().split(':').map(|p| {
        let p = p.trim();
        // ASCII digits only (`u32::from_str` would take a leading '+').
        (!p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()))
            .then(|| p.parse::<u32>().ok())
            .flatten()
    });
    let h = parts.next()??;
    let m = parts.next()??;
    let s = parts.next().unwrap_or(Some(0))?;
    if parts.next().is_some() || m >= 60 || s >= 60 {
        return None;
    }
    h.checked_mul(3600)?.checked_add(m * 60 + s)
}

/// `HH:MM:SS.fff` (or without the fraction) to seconds.
pub(super) fn parse_hms_frac(text: &str) -> Option<f64> {
    let t = text.trim();
    let (whole, frac) = match t.split_once('.') {
        Some((w, f)) if !f.is_empty() && f.bytes().all(|b| b.is_ascii_digit()) => (w, f),
        Some(_) => return None,
        None => (t, ""),
    };
    let s = parse_hms(whole)? as f64;
    if frac.is_empty() {
        return Some(s);
    }
    // Up to 9 digits (ActiLife writes 3; IMU exports 7): exact to the nanosecond.
    let digits = &frac[..frac.len().min(9)];
    let ns: u64 = digits.parse().ok()?;
    Some(s + ns as f64 / 10f64.powi(digits.len() as i32))
}

/// Order of day, month and year fields in a .NET date format such as `M/d/yyyy`.
#[derive(Clone, Copy)]
pub(super) struct DateOrder([u8; 3]);

impl DateOrder {
    fn from_format(format: &str) -> Option<Self> {
        let mut order = Vec::new();
        for c in format.chars() {
            let k = match c {
                'd' => b'd',
                'M' => b'M',
                'y' => b'y',
                _ => continue,
            };
            if order.last() != Some(&k) {
                order.push(k);
            }
        }
        let mut sorted = order.clone();
        sorted.sort_unstable();
        (sorted == [b'M', b'd', b'y']).then(|| Self([order[0], order[1], order[2]]))
    }

    /// Days since 1970-01-01 of a date in this order.
    pub(super) fn parse(self, text: &str) -> Option<i64> {
        let nums: Vec<i64> = text
            .split(|c: char| !c.is_ascii_digit())
            .filter(|p| !p.is_empty())
            .map(|p| p.parse().ok())
            .collect::<Option<_>>()?;
        if nums.len() != 3 {
            return None;
        }
        let get = |k: u8| self.0.iter().position(|c| *c == k).map_or(0, |i| nums[i]);
        let (y, m, d) = (get(b'y'), get(b'M'), get(b'd'));
        let y = if y < 100 { 2000 + y } else { y };
        if !YEAR_RANGE.contains(&y) {
            return None;
        }
        crate::clock::days_since_1970(y, m, d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_one_device_rate_and_fractions() {
        let l = "------------ Data File Created By ActiGraph wGT3XBT ActiLife v6.13.3 Firmware v1.9.2 date format dd/MM/yyyy at 30 Hz  Filter Normal -----------";
        assert_eq!(line1_rate_hz(l), Some(30.0));
        assert_eq!(line1_device(l).as_deref(), Some("wGT3XBT"));
        assert_eq!(line1_rate_hz("Created By ActiGraph GT3X+ at x Hz"), None);
        assert_eq!(parse_hms_frac("10:54:00.250"), Some(39_240.25));
        assert_eq!(parse_hms_frac("00:00:01"), Some(1.0));
        assert_eq!(parse_hms_frac("00:00:01."), None);
        assert_eq!(parse_hms_frac("00:00:01.2x"), None);
        let o = DateOrder::from_format("dd/MM/yyyy").unwrap();
        assert_eq!(
            o.parse("05/06/2016"),
            crate::clock::days_since_1970(2016, 6, 5)
        );
    }
}
