//! ActiLife's RAW CSV export ("Export > RAW to CSV", with or without timestamps).
//!
//! The ten header lines of every ActiLife export ([`super::actilife_header`]: line 1
//! names the device, the date format and `at N Hz`; Start Date and Start Time place
//! sample 0), an optional column-header line (`Timestamp,Accelerometer X,Accelerometer
//! Y,Accelerometer Z`, or the three accelerometer columns alone), then one row per
//! sample, acceleration in g, in the device's **X, Y, Z** order. Timestamps, when
//! exported, are `M/d/yyyy HH:MM:SS.fff` in the header's date format, or ISO 8601
//! (`2016-05-05T00:00:00.0000000`) in IMU exports. This is the layout MIMSunit's
//! `import_actigraph_csv` reads (10 header lines, an 11th optional column header,
//! timestamp then X, Y, Z).
//!
//! ActiLife's count axes are Axis1 = Y, Axis2 = X, Axis3 = Z of these columns, as for a
//! `.gt3x` (REFERENCE.md section 9); `study::counts` maps them the same way for both.

use super::actilife_header::{
    at, looks_like_time, parse_hms_frac, read_header, rows_reader, split_preamble, table_error,
    Header, HEADER_LINES,
};
use super::DeviceFileError;
use crate::table::{self, cells};
use std::path::Path;

/// A RAW CSV export: acceleration in g, X, Y, Z, and what its header says.
#[derive(Clone, Debug, Default)]
pub struct ActiLifeRaw {
    /// Sample rate, Hz: the header's `at N Hz`, else the timestamps' (over their span,
    /// a whole number of Hz when within 1e-4 of one).
    pub sample_rate_hz: f64,
    /// Time of sample 0, device-clock seconds since 1970: the header's Start Date and
    /// Start Time, else the first timestamp.
    pub start_unix_s: f64,
    /// `Serial Number:` of the header.
    pub serial: Option<String>,
    /// The device line 1 names (`GT3X+`, `wGT3XBT`, ...).
    pub device: Option<String>,
    /// Acceleration, g, in the columns' X, Y, Z order.
    pub acc_g: Vec<[f64; 3]>,
    /// Whether the rows carry timestamps.
    pub timestamped: bool,
    /// What the reader got past (a header start that differs from the first row, ...).
    pub warnings: Vec<String>,
}

/// Whether `text` starts as ActiLife's exports do (`... Data File Created By
/// ActiGraph ...` on line 1).
pub fn is_actilife_export(text: &str) -> bool {
    let first = text
        .trim_start_matches('\u{feff}')
        .lines()
        .next()
        .unwrap_or("");
    first.contains("Data File Created By ActiGraph")
}

/// Whether the ten header lines are those of a RAW export (epoch period 00:00:00),
/// not of an epoch export.
pub fn is_raw_export(text: &str) -> bool {
    let text = text.trim_start_matches('\u{feff}');
    is_actilife_export(text)
        && text.lines().take(HEADER_LINES).any(|l| {
            l.strip_prefix("Epoch Period (hh:mm:ss)")
                .is_some_and(|v| v.trim() == "00:00:00")
        })
}

/// Reads a RAW CSV export; `rate_hz` (the user's `--rate-hz`) overrides the header's.
pub fn read_actilife_raw(
    path: &Path,
    rate_hz: Option<f64>,
) -> Result<ActiLifeRaw, DeviceFileError> {
    let text = table::read_text(path).map_err(|e| {
        DeviceFileError::new(path, "cannot read the file")
            .caused_by(e)
            .hint("check the path and that the file is readable")
    })?;
    read_actilife_raw_text(path, &text, rate_hz)
}

/// [`read_actilife_raw`] on text already read; `path` names it in errors.
pub fn read_actilife_raw_text(
    path: &Path,
    text: &str,
    rate_hz: Option<f64>,
) -> Result<ActiLifeRaw, DeviceFileError> {
    let text = text.trim_start_matches('\u{feff}');
    let (preamble, body_offset) = split_preamble(path, text, "RAW")?;
    let header = read_header(path, &preamble)?;
    let mut raw = ActiLifeRaw {
        serial: header.serial.clone(),
        device: header.device.clone(),
        ..ActiLifeRaw::default()
    };
    let body = &text[body_offset..];
    let mut times = Vec::new();
    if let Some(mut reader) = rows_reader(path, body)? {
        let layout = columns(path, &reader)?;
        raw.timestamped = layout.time.is_some();
        read_rows(
            path,
            &mut reader,
            &layout,
            &header,
            &mut raw.acc_g,
            &mut times,
        )?;
    }
    raw.sample_rate_hz = sample_rate(path, rate_hz, &header, &times)?;
    raw.start_unix_s = start(&header, &times, raw.sample_rate_hz, &mut raw.warnings).ok_or_else(
        || {
            DeviceFileError::new(
                path,
                "neither the header's Start Date/Start Time nor the rows say when the recording began",
            )
            .hint("re-export from ActiLife with the full header or with timestamps")
        },
    )?;
    Ok(raw)
}

/// Reads a RAW CSV export as a stream (`vestib counts` of a week-long export): its first
/// `head_bytes`, to a line end, as [`read_actilife_raw_text`] reads a file (header,
/// columns, rate, start, every check), then the rows after them with the same columns,
/// `chunk_bytes` of text at a time. The rate goes to `sink` first, then every row's X,
/// Y, Z (g) in file order; the export returned holds no samples. A file of at most
/// `head_bytes` is read whole.
pub fn stream_actilife_raw(
    path: &Path,
    rate_hz: Option<f64>,
    head_bytes: usize,
    chunk_bytes: usize,
    sink: &mut dyn super::RawSink,
) -> Result<ActiLifeRaw, DeviceFileError> {
    use std::io::Read;
    let cannot_read = |e: std::io::Error| {
        DeviceFileError::new(path, "cannot read the file")
            .caused_by(e)
            .hint("check the path and that the file is readable")
    };
    let len = std::fs::metadata(path).map_err(cannot_read)?.len();
    if len <= head_bytes as u64 {
        let mut raw = read_actilife_raw(path, rate_hz)?;
        sink.rate(raw.sample_rate_hz);
        sink.recorded(&raw.acc_g);
        raw.acc_g = Vec::new();
        return Ok(raw);
    }
    let mut bytes = Vec::with_capacity(head_bytes);
    std::fs::File::open(path)
        .and_then(|file| file.take(head_bytes as u64).read_to_end(&mut bytes))
        .map_err(cannot_read)?;
    let cut = bytes.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1);
    bytes.truncate(cut);
    let at = bytes.len() as u64;
    let text = table::text_of(path, bytes).map_err(|e| table_error(path, e))?;
    let mut raw = read_actilife_raw_text(path, &text, rate_hz)?;
    sink.rate(raw.sample_rate_hz);
    sink.recorded(&raw.acc_g);
    raw.acc_g = Vec::new();
    // The same columns and header for the rest (read again from the head: cheap).
    let (preamble, body_offset) = split_preamble(path, &text, "RAW")?;
    let header = read_header(path, &preamble)?;
    let Some(reader) = rows_reader(path, &text[body_offset..])? else {
        return Err(DeviceFileError::new(
            path,
            format!("no data rows in the first {} MiB", head_bytes >> 20),
        )
        .hint("this does not look like an ActiLife RAW export"));
    };
    let layout = columns(path, &reader)?;
    let delimiter = reader.delimiter();
    let first_line = text.bytes().filter(|b| *b == b'\n').count() + 1;
    let (mut acc, mut times) = (Vec::new(), Vec::new());
    let read = table::for_each_chunk(path, at, chunk_bytes, first_line, |chunk, line| {
        if chunk.trim().is_empty() {
            return Ok(());
        }
        let opts = table::Options {
            delimiter: Some(delimiter),
            no_header: true,
            ..table::Options::default()
        };
        let mut reader =
            table::Reader::new(path, chunk, line, opts).map_err(|e| table_error(path, e))?;
        acc.clear();
        times.clear();
        read_rows(path, &mut reader, &layout, &header, &mut acc, &mut times)?;
        sink.recorded(&acc);
        Ok(())
    });
    match read {
        Ok(()) => Ok(raw),
        Err(table::ChunkError::Rows(e)) => Err(e),
        Err(table::ChunkError::Table(e)) => Err(table_error(path, e)),
    }
}

/// Where the timestamp and X, Y, Z are.
struct Layout {
    time: Option<usize>,
    xyz: [usize; 3],
}

/// The columns by name after a column-header line, else by position: timestamp
/// first when the first cell is a date-time, then X, Y, Z.
fn columns(path: &Path, reader: &table::Reader) -> Result<Layout, DeviceFileError> {
    let names: Vec<String> = reader
        .headers()
        .iter()
        .map(|h| h.to_ascii_lowercase())
        .collect();
    if names.first().is_some_and(|n| n != "1") {
        let find = |axis: &str| {
            names.iter().position(|c| {
                c == &format!("accelerometer {axis}") || c == &format!("accelerometer{axis}")
            })
        };
        let (Some(x), Some(y), Some(z)) = (find("x"), find("y"), find("z")) else {
            return Err(DeviceFileError::new(
                path,
                format!(
                    "the column header has no Accelerometer X, Y and Z (columns: {})",
                    reader.headers().join(", ")
                ),
            )
            .at(at(reader.header_line()))
            .hint("export RAW data from ActiLife with its column header, or read the file as a generic CSV with --acc"));
        };
        let time = names.iter().position(|c| c == "timestamp");
        return Ok(Layout {
            time,
            xyz: [x, y, z],
        });
    }
    let timed = reader.first_cell().is_some_and(looks_like_time);
    let o = usize::from(timed);
    if names.len() < o + 3 {
        return Err(DeviceFileError::new(
            path,
            format!(
                "{} columns: expected {}X, Y, Z",
                names.len(),
                if timed { "a timestamp and " } else { "" }
            ),
        )
        .at(at(reader.header_line())));
    }
    Ok(Layout {
        time: timed.then_some(0),
        xyz: [o, o + 1, o + 2],
    })
}

/// Every row's acceleration (and time) into `acc` and `times`.
fn read_rows(
    path: &Path,
    reader: &mut table::Reader,
    layout: &Layout,
    header: &Header,
    acc: &mut Vec<[f64; 3]>,
    times: &mut Vec<f64>,
) -> Result<(), DeviceFileError> {
    const AXES: [&str; 3] = ["Accelerometer X", "Accelerometer Y", "Accelerometer Z"];
    while let Some((line, row)) = reader.next_row().map_err(|e| table_error(path, e))? {
        let mut v = [0.0; 3];
        for (k, &col) in layout.xyz.iter().enumerate() {
            let cell = row.get(col).unwrap_or("");
            v[k] = cells::parse_decimal(cell)
                .filter(|g| g.is_finite())
                .ok_or_else(|| {
                    DeviceFileError::new(
                        path,
                        format!(
                            "{} `{cell}` in column {}: expected a number of g",
                            AXES[k],
                            col + 1
                        ),
                    )
                    .at(at(line))
                })?;
        }
        acc.push(v);
        if let Some(tc) = layout.time {
            let cell = row.get(tc).unwrap_or("");
            let t = parse_timestamp(header, cell).ok_or_else(|| {
                DeviceFileError::new(
                    path,
                    format!(
                        "Timestamp `{cell}`: expected {} HH:MM:SS.fff or ISO 8601",
                        header.date_format
                    ),
                )
                .at(at(line))
            })?;
            times.push(t);
        }
    }
    Ok(())
}

/// A row's timestamp: the header's date format and `HH:MM:SS.fff`, or ISO 8601.
fn parse_timestamp(header: &Header, cell: &str) -> Option<f64> {
    if let Some((t, _zone)) = crate::clock::parse_iso_clock(cell) {
        return Some(t);
    }
    let (date, time) = cell.trim().split_once(' ')?;
    let day = header.order.parse(date)?;
    Some(day as f64 * 86_400.0 + parse_hms_frac(time)?)
}

/// The sample rate: the user's, else the header's `at N Hz`, else the timestamps'.
fn sample_rate(
    path: &Path,
    user: Option<f64>,
    header: &Header,
    times: &[f64],
) -> Result<f64, DeviceFileError> {
    if let Some(hz) = user.or(header.rate_hz) {
        return Ok(hz);
    }
    // Over the whole span: one step of timestamps near 1.3e9 s is only good to 2e-7 s.
    // ActiGraph rates are whole numbers of Hz, so a rate within 1e-4 of one is that one.
    let span_rate = match (times.first(), times.last()) {
        (Some(a), Some(b)) if b > a => Some((times.len() - 1) as f64 / (b - a)),
        _ => None,
    };
    span_rate
        .filter(|hz| hz.is_finite())
        .map(|hz| {
            let whole = hz.round();
            if (hz - whole).abs() <= 1e-4 * whole {
                whole
            } else {
                hz
            }
        })
        .ok_or_else(|| {
            DeviceFileError::new(
                path,
                "the sample rate is not known: line 1 has no `at N Hz` and the rows no timestamps",
            )
            .at(at(1))
            .hint("pass --rate-hz HZ")
        })
}

/// Sample 0's time: the header's start, checked against the first timestamp.
fn start(header: &Header, times: &[f64], rate_hz: f64, warnings: &mut Vec<String>) -> Option<f64> {
    let first = times.first().copied();
    if let (Some(h), Some(f)) = (header.start_s, first) {
        if (h - f).abs() > 0.5 / rate_hz {
            warnings.push(format!(
                "the first row is at {}, the header's Start Date/Start Time say {}; using the header",
                crate::clock::format_clock(f),
                crate::clock::format_clock(h)
            ));
        }
    }
    header.start_s.or(first)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(date_format: &str, rate: &str, start_date: &str) -> String {
        format!(
            "------------ Data File Created By ActiGraph GT3X+ ActiLife v6.13.3 Firmware v2.5.0 date format {date_format} {rate}Filter Normal -----------\r\n\
Serial Number: MOS2E22180349\r\n\
Start Time 10:54:00\r\n\
Start Date {start_date}\r\n\
Epoch Period (hh:mm:ss) 00:00:00\r\n\
Download Time 11:53:14\r\n\
Download Date 6/28/2012\r\n\
Current Memory Address: 0\r\n\
Current Battery Voltage: 4.22     Mode = 12\r\n\
--------------------------------------------------\r\n"
        )
    }

    const T0: f64 = 1_340_794_440.0; // 2012-06-27 10:54:00

    #[test]
    fn reads_timestamped_rows_in_either_date_format() {
        for (fmt, date, stamp) in [
            ("M/d/yyyy", "6/27/2012", "6/27/2012"),
            ("dd/MM/yyyy", "27/06/2012", "27/06/2012"),
        ] {
            let text = format!(
                "{}Timestamp,Accelerometer X,Accelerometer Y,Accelerometer Z\r\n\
{stamp} 10:54:00.000,0.012,-0.023,0.998\r\n\
{stamp} 10:54:00.033,0.016,-0.020,1.002\r\n",
                header(fmt, "at 30 Hz ", date)
            );
            assert!(is_raw_export(&text));
            let r = read_actilife_raw_text(Path::new("r.csv"), &text, None).unwrap();
            assert_eq!(r.sample_rate_hz, 30.0);
            assert_eq!(r.start_unix_s, T0);
            assert_eq!(r.serial.as_deref(), Some("MOS2E22180349"));
            assert_eq!(r.device.as_deref(), Some("GT3X+"));
            assert_eq!(r.acc_g, [[0.012, -0.023, 0.998], [0.016, -0.020, 1.002]]);
            assert!(r.timestamped && r.warnings.is_empty(), "{:?}", r.warnings);
        }
    }

    #[test]
    fn reads_rows_without_timestamps_or_column_header() {
        let text = format!(
            "{}0.012,-0.023,0.998\r\n0.5,0.25,-1\r\n",
            header("M/d/yyyy", "at 100 Hz ", "6/27/2012")
        );
        let r = read_actilife_raw_text(Path::new("r.csv"), &text, None).unwrap();
        assert_eq!((r.sample_rate_hz, r.start_unix_s), (100.0, T0));
        assert_eq!(r.acc_g[1], [0.5, 0.25, -1.0]);
        assert!(!r.timestamped);
        let iso = format!(
            "{}2012-06-27T10:54:00.0000000,0,0,1\r\n2012-06-27T10:54:00.0100000,0,0,1\r\n",
            header("M/d/yyyy", "", "6/27/2012")
        );
        let r = read_actilife_raw_text(Path::new("r.csv"), &iso, None).unwrap();
        assert_eq!(r.sample_rate_hz, 100.0);
        assert!(r.timestamped);
    }

    #[test]
    fn bad_rows_and_missing_rate_are_explained() {
        let text = format!(
            "{}Accelerometer X,Accelerometer Y,Accelerometer Z\r\n0.1,0.2,0.3\r\n0.1,x,0.3\r\n",
            header("M/d/yyyy", "at 30 Hz ", "6/27/2012")
        );
        let e = read_actilife_raw_text(Path::new("r.csv"), &text, None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 13") && e.contains("Accelerometer Y `x`"),
            "{e}"
        );
        let text = format!("{}0.1,0.2,0.3\r\n", header("M/d/yyyy", "", "6/27/2012"));
        let e = read_actilife_raw_text(Path::new("r.csv"), &text, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--rate-hz"), "{e}");
        let r = read_actilife_raw_text(Path::new("r.csv"), &text, Some(50.0)).unwrap();
        assert_eq!(r.sample_rate_hz, 50.0);
        let text = format!(
            "{}Timestamp,Accelerometer X,Accelerometer Y,Accelerometer Z\r\n6/27/2012 11:00:00.000,0,0,1\r\n",
            header("M/d/yyyy", "at 30 Hz ", "6/27/2012")
        );
        let r = read_actilife_raw_text(Path::new("r.csv"), &text, None).unwrap();
        assert_eq!(r.start_unix_s, T0);
        assert!(
            r.warnings[0].contains("Start Date/Start Time"),
            "{:?}",
            r.warnings
        );
    }
}
