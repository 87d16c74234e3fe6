//! `.gt3x` raw acceleration (GT3X+, wGT3X-BT, ActiGraph Link, firmware that writes
//! `log.bin`).
//!
//! The file is a zip with `info.txt` ("Key: Value" lines) and `log.bin`, a sequence
//! of records: header `<BBLH` (0x1E separator, type, u32 local Unix seconds, u16
//! payload size), payload, and a checksum byte, the one's complement of the XOR of
//! header and payload. Each activity record holds one second of samples:
//!
//! - type 0x00 ACTIVITY: 12-bit two's complement values packed big-endian, in
//!   **Y, X, Z** order (the legacy ordering);
//! - type 0x1A ACTIVITY2: little-endian i16 in X, Y, Z order;
//! - type 0x1B ACTIVITY3 (as pygt3x reads it): 12-bit packed in X, Y, Z order.
//!
//! Values are divided by the Acceleration Scale (counts per g). While the device is
//! in idle sleep it writes no activity records; the missing seconds are filled with
//! the last sample and flagged in [`RawRecording::filled`], as ActiLife and pygt3x
//! do. [`RawRecording::acc_g`] is always in X, Y, Z order.
//!
//! [`stream_gt3x`] is the decoder: it reads `log.bin` (or `activity.bin`) through the
//! zip entry's reader, record by record, and hands each record's samples, and each
//! filled gap as one run, to a [`RawSink`]; nothing of the recording is kept.
//! [`read_gt3x`] collects that stream into a [`RawRecording`].

use super::{
    dotnet_ticks_to_unix_s, parse_utc_offset_s, Collected, DeviceFileError, Location, RawSink,
};
use std::fs::File;
use std::io::{self, BufRead, BufReader, Read};
use std::path::Path;
use vestib_firmware::frame::AxisOrder;

/// Acceleration Scale (counts per g) of the 12-bit GT3X+ / wGT3X+ / wGT3X-BT
/// activity format, used when `info.txt` has no "Acceleration Scale" line
/// (actigraph/GT3X-File-Format, LogRecords/Activity.md: "Scale the resultant by
/// 341.0").
pub const DEFAULT_SCALE_GT3X_PLUS: f64 = 341.0;

/// Acceleration Scale of the ActiGraph Link (serial numbers starting "TAS"), used
/// when `info.txt` has no "Acceleration Scale" line; Link files normally state it
/// (`example.gt3x`: 256.0, range +-8 g in i16).
pub const DEFAULT_SCALE_LINK: f64 = 256.0;

const SEPARATOR: u8 = 0x1E;
const HEADER_LEN: usize = 8;

/// Record types that matter here (actigraph/GT3X-File-Format README.md).
const TYPE_ACTIVITY: u8 = 0x00;
const TYPE_EVENT: u8 = 0x03;
const TYPE_ACTIVITY2: u8 = 0x1A;
const TYPE_ACTIVITY3: u8 = 0x1B;

/// EVENT payloads marking entry into and exit from idle sleep mode (as pygt3x).
const EVENT_IDLE_SLEEP_ENTER: u8 = 0x08;
const EVENT_IDLE_SLEEP_EXIT: u8 = 0x09;

/// Individual warnings of one kind listed before only the total is reported.
const MAX_LISTED: usize = 10;

/// The longest forward gap between log records that is filled with the last sample,
/// s: [`crate::limits::GAP_FILL_S`], a day. ActiGraph devices stop writing activity
/// records only in idle sleep, which lasts as long as the device lies still; a device
/// taken off for the night or a day is back on the body within a day. A longer jump (a
/// 30-day gap, or a second field of 2^32 - 1 in a damaged record) is a broken timestamp,
/// and filling it would ask for terabytes from a file of a few hundred bytes, so the
/// reading ends there with a warning and keeps the samples before it. When `info.txt`
/// states both Start Date and Last Sample Time, a gap may also be no longer than that
/// declared span.
fn max_fill_gap_s() -> u32 {
    crate::limits::GAP_FILL_S.get() as u32
}

/// The largest `info.txt` read, bytes: 64 KiB. A real `info.txt` is a few hundred
/// bytes (some twenty "Key: Value" lines); anything larger is not one, and a zip entry
/// could otherwise inflate to gigabytes.
pub const MAX_INFO_TXT_BYTES: u64 = 64 * 1024;

/// Sample rates accepted from `info.txt`, Hz: ActiGraph devices record at 30 to 100 Hz
/// in steps of 10, and the count algorithm also takes 32, 64, 128 and 256 Hz; nothing
/// outside 30-256 Hz is a rate vestib can use, and the rate sizes the per-record
/// buffers.
pub const SAMPLE_RATE_RANGE_HZ: std::ops::RangeInclusive<f64> = 30.0..=256.0;

/// Acceleration Scale values accepted from `info.txt`, counts per g: 1 to 100 000. The
/// devices write 341 (12-bit, +-6 g) or 256 (Link, i16, +-8 g); a 16-bit value needs at
/// least 1 count per g to mean anything, and a scale above 100 000 would put the whole
/// i16 range below 0.33 g.
pub const ACCELERATION_SCALE_RANGE: std::ops::RangeInclusive<f64> = 1.0..=100_000.0;

/// What a `.gt3x` file says about its samples, returned by [`stream_gt3x`] after
/// the last one.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Gt3xMeta {
    /// Sample rate from `info.txt`, Hz.
    pub sample_rate_hz: f64,
    /// Time of sample 0 (the first activity record's second), local Unix seconds: the
    /// device's local clock as stated, not converted to UTC.
    pub start_unix_s: f64,
    /// `info.txt` Start Date (the programmed start), local Unix seconds.
    pub info_start_unix_s: Option<f64>,
    /// `info.txt` TimeZone as written, e.g. `-05:00:00`.
    pub timezone: Option<String>,
    /// `timezone` as seconds east of UTC, when it parses.
    pub utc_offset_s: Option<i32>,
    /// `info.txt` Serial Number.
    pub serial: Option<String>,
    /// `info.txt` Device Type, e.g. `Link`.
    pub device_type: Option<String>,
    /// Counts per g the raw values were divided by.
    pub acceleration_scale: f64,
    /// Samples given to the sink, filled ones included.
    pub samples: usize,
    /// Of them, samples filled in.
    pub filled_samples: usize,
    /// Problems the reader got past: bad checksums, truncation, gaps, defaults used.
    pub warnings: Vec<String>,
}

/// Raw acceleration from a `.gt3x` file: what the file says ([`Gt3xMeta`], reached
/// through this type as if its own fields) and every sample. Sample `i` is at
/// `start_unix_s + i / sample_rate_hz`, on the device's local clock as stated (the
/// first activity record's second), not converted to UTC.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawRecording {
    /// Rate, start, time zone, serial, scale and warnings.
    pub meta: Gt3xMeta,
    /// Acceleration, g, in **X, Y, Z** order (the 0x00 payload's Y, X, Z is
    /// reordered). ActiLife's Axis1, Axis2, Axis3 are Y, X, Z of these.
    pub acc_g: Vec<[f32; 3]>,
    /// `filled[i]` is true when sample `i` was not in the file but repeated from the
    /// last sample to fill an idle-sleep gap (or a record skipped for a bad checksum).
    pub filled: Vec<bool>,
}

impl std::ops::Deref for RawRecording {
    type Target = Gt3xMeta;
    fn deref(&self) -> &Gt3xMeta {
        &self.meta
    }
}

impl std::ops::DerefMut for RawRecording {
    fn deref_mut(&mut self) -> &mut Gt3xMeta {
        &mut self.meta
    }
}

impl RawRecording {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.acc_g.len()
    }

    pub fn is_empty(&self) -> bool {
        self.acc_g.is_empty()
    }

    /// Time of sample `i`, local Unix seconds.
    pub fn time_unix_s(&self, i: usize) -> f64 {
        self.start_unix_s + i as f64 / self.sample_rate_hz
    }

    /// Runs of filled samples as `(first index, length)`.
    pub fn filled_runs(&self) -> Vec<(usize, usize)> {
        let mut runs = Vec::new();
        let mut i = 0;
        while i < self.filled.len() {
            if self.filled[i] {
                let start = i;
                while i < self.filled.len() && self.filled[i] {
                    i += 1;
                }
                runs.push((start, i - start));
            } else {
                i += 1;
            }
        }
        runs
    }

    /// Number of filled samples.
    pub fn filled_count(&self) -> usize {
        self.filled.iter().filter(|f| **f).count()
    }
}

/// Reads a `.gt3x` file: `info.txt` for rate, scale, start, serial and time zone, then
/// every `log.bin` record. Records with a bad checksum are skipped with a warning; a
/// truncated `log.bin` keeps the complete records and warns; idle-sleep gaps are
/// filled with the last sample and flagged. [`stream_gt3x`], collected.
pub fn read_gt3x(path: &Path) -> Result<RawRecording, DeviceFileError> {
    let mut all = Collected::default();
    let m = stream_gt3x(path, &mut all)?;
    Ok(RawRecording {
        meta: m,
        acc_g: all.acc_g,
        filled: all.filled,
    })
}

/// Decodes a `.gt3x` file into `sink` (X, Y, Z in g, a record at a time; gaps as
/// filled runs) and returns what the file says about the samples. The same reading,
/// checks and warnings as [`read_gt3x`], in the memory of one record.
pub fn stream_gt3x<S: RawSink + ?Sized>(
    path: &Path,
    sink: &mut S,
) -> Result<Gt3xMeta, DeviceFileError> {
    let file = File::open(path).map_err(|e| {
        DeviceFileError::new(path, "cannot open the file")
            .caused_by(e)
            .hint("check the path and that the file is readable")
    })?;
    let mut zip = zip::ZipArchive::new(BufReader::new(file)).map_err(|e| {
        DeviceFileError::new(path, "not a readable zip archive; a .gt3x file is a zip")
            .caused_by(e)
            .hint("the file may be truncated or not a .gt3x; re-export it from ActiLife or the device")
    })?;

    let info_text = {
        let mut entry = zip.by_name("info.txt").map_err(|e| {
            DeviceFileError::new(path, "the archive has no info.txt")
                .caused_by(e)
                .hint("a .gt3x holds info.txt and log.bin; this may be another zip file")
        })?;
        let mut bytes = Vec::new();
        (&mut entry)
            .take(MAX_INFO_TXT_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(|e| {
                DeviceFileError::new(path, "cannot read info.txt")
                    .at(Location::Entry("info.txt".into()))
                    .caused_by(e)
            })?;
        if bytes.len() as u64 > MAX_INFO_TXT_BYTES {
            return Err(DeviceFileError::new(
                path,
                format!(
                    "info.txt is larger than {} KiB (it declares {} bytes); expected a few hundred bytes of 'Key: Value' lines",
                    MAX_INFO_TXT_BYTES / 1024,
                    entry.size()
                ),
            )
            .at(Location::Entry("info.txt".into()))
            .hint("this is not an ActiGraph .gt3x (the limit is MAX_INFO_TXT_BYTES); re-export the file from ActiLife"));
        }
        String::from_utf8_lossy(&bytes).into_owned()
    };
    let info = Info::parse(path, &info_text)?;

    let names: Vec<String> = zip.file_names().map(str::to_owned).collect();
    let read_error = |e| {
        DeviceFileError::new(path, "cannot read activity.bin")
            .at(Location::Entry("activity.bin".into()))
            .caused_by(e)
    };
    if !names.iter().any(|n| n == "log.bin") && names.iter().any(|n| n == "activity.bin") {
        let entry = zip.by_name("activity.bin").map_err(read_error)?;
        return decode_activity_bin(entry, &info, sink)
            .map_err(|e| read_error(zip::result::ZipError::Io(e)));
    }
    let log = match zip.by_name("log.bin") {
        Ok(entry) => entry,
        Err(e) => {
            return Err(DeviceFileError::new(path, "the archive has no log.bin")
                .caused_by(e)
                .hint("a .gt3x holds info.txt and log.bin (or activity.bin for devices before firmware 2.5); re-export the file"));
        }
    };
    Ok(decode_log(log, &info, sink))
}

/// Bytes of `activity.bin` read at a time: 9 bytes hold exactly two 36-bit samples.
const ACTIVITY_BIN_CHUNK: usize = 9 * 1024;

/// Decodes the legacy layout (NHANES-era GT3X, firmware <= 2.5.0): `activity.bin` is
/// one continuous stream of 12-bit samples stored Y, X, Z (36 bits per sample, no
/// record headers or timestamps), starting at info.txt's Start Date, at the sample rate.
/// A trailing partial sample is dropped with a warning.
fn decode_activity_bin<R: Read, S: RawSink + ?Sized>(
    mut reader: R,
    info: &Info,
    sink: &mut S,
) -> io::Result<Gt3xMeta> {
    let mut out = Out::new(info, sink);
    let mut bytes = vec![0u8; ACTIVITY_BIN_CHUNK];
    let mut raw = Vec::with_capacity(ACTIVITY_BIN_CHUNK * 2 / 9);
    let mut total_bytes = 0usize;
    loop {
        let got = super::read_full(&mut reader, &mut bytes)?;
        total_bytes += got;
        raw.clear();
        // Whole chunks end on a sample boundary; only the last may hold a partial one.
        unpack_12bit(&bytes[..got], STORED_YXZ, &mut raw);
        out.recorded(&raw, info.scale);
        if got < bytes.len() {
            break;
        }
    }
    // Up to 11 bits of byte padding are normal; a whole 12-bit value or more is a cut.
    let trailing_bits = total_bytes * 8 - out.meta.samples * 36;
    if trailing_bits >= 12 {
        out.meta.warnings.push(format!(
            "activity.bin: {trailing_bits} trailing bits do not make a whole sample; dropped (the file may be truncated)"
        ));
    }
    Ok(out.meta)
}

/// What `info.txt` says that the decoder needs.
#[derive(Clone, Debug, Default)]
struct Info {
    sample_rate_hz: f64,
    samples_per_s: usize,
    scale: f64,
    scale_warning: Option<String>,
    start_unix_s: Option<f64>,
    /// `Last Sample Time`, local Unix seconds, when stated.
    last_sample_unix_s: Option<f64>,
    timezone: Option<String>,
    serial: Option<String>,
    device_type: Option<String>,
}

impl Info {
    /// The longest gap filled, seconds: [`max_fill_gap_s`], or the span `info.txt`
    /// declares (Start Date to Last Sample Time) when that is shorter.
    fn max_gap_s(&self) -> u32 {
        match (self.start_unix_s, self.last_sample_unix_s) {
            (Some(start), Some(last)) if last >= start => {
                (last - start).ceil().min(max_fill_gap_s() as f64) as u32
            }
            _ => max_fill_gap_s(),
        }
    }
}

/// The decoder's output side: the sink, what has gone into it, and the metadata.
struct Out<'s, S: RawSink + ?Sized> {
    sink: &'s mut S,
    meta: Gt3xMeta,
    /// The last sample given, g (what a gap is filled with).
    last: Option<[f64; 3]>,
    /// One record's samples in g, reused.
    buf: Vec<[f64; 3]>,
}

impl<'s, S: RawSink + ?Sized> Out<'s, S> {
    /// No samples yet, what info.txt says; tells the sink the rate.
    fn new(info: &Info, sink: &'s mut S) -> Self {
        let mut meta = Gt3xMeta {
            sample_rate_hz: info.sample_rate_hz,
            start_unix_s: info.start_unix_s.unwrap_or(0.0),
            info_start_unix_s: info.start_unix_s,
            timezone: info.timezone.clone(),
            utc_offset_s: info.timezone.as_deref().and_then(parse_utc_offset_s),
            serial: info.serial.clone(),
            device_type: info.device_type.clone(),
            acceleration_scale: info.scale,
            ..Default::default()
        };
        if let Some(w) = &info.scale_warning {
            meta.warnings.push(w.clone());
        }
        sink.rate(info.sample_rate_hz);
        Self {
            sink,
            meta,
            last: None,
            buf: Vec::with_capacity(info.samples_per_s),
        }
    }

    /// Raw values divided by `scale` (as `f32`, the precision the whole-file reader
    /// keeps) into the sink.
    fn recorded(&mut self, raw: &[[i16; 3]], scale: f64) {
        if raw.is_empty() {
            return;
        }
        let inv_scale = 1.0 / scale;
        self.buf.clear();
        self.buf.extend(
            raw.iter()
                .map(|s| s.map(|v| f64::from((v as f64 * inv_scale) as f32))),
        );
        self.sink.recorded(&self.buf);
        self.meta.samples += raw.len();
        self.last = self.buf.last().copied();
    }
}

impl Info {
    fn parse(path: &Path, text: &str) -> Result<Self, DeviceFileError> {
        let mut info = Info::default();
        let mut rate: Option<(f64, usize)> = None;
        let mut scale: Option<f64> = None;
        let at_line = |line: usize| Location::Line {
            entry: Some("info.txt".into()),
            line,
        };
        for (i, raw) in text.lines().enumerate() {
            let line_no = i + 1;
            let line = raw.trim_start_matches('\u{feff}').trim();
            // "Key: Value"; the value may hold colons (TimeZone: -05:00:00).
            let Some((key, value)) = line.split_once(':') else {
                continue;
            };
            let value = value.trim();
            match key.trim() {
                "Sample Rate" => {
                    let hz: f64 = value.parse().map_err(|_| {
                        DeviceFileError::new(
                            path,
                            format!("Sample Rate '{value}' is not a number; expected Hz, e.g. 100"),
                        )
                        .at(at_line(line_no))
                    })?;
                    if !(SAMPLE_RATE_RANGE_HZ.contains(&hz) && hz.fract() == 0.0) {
                        return Err(DeviceFileError::new(
                            path,
                            format!("Sample Rate {value} Hz: expected a whole number of Hz from 30 to 256"),
                        )
                        .at(at_line(line_no))
                        .hint("ActiGraph devices record at 30 to 100 Hz in steps of 10 (or 32-256); the file may be damaged"));
                    }
                    rate = Some((hz, line_no));
                }
                "Acceleration Scale" => {
                    let s: f64 = value
                        .parse()
                        .ok()
                        .filter(|s: &f64| ACCELERATION_SCALE_RANGE.contains(s))
                        .ok_or_else(|| {
                            DeviceFileError::new(
                                path,
                                format!("Acceleration Scale '{value}': expected a number of counts per g from 1 to 100000, e.g. 256.0"),
                            )
                            .at(at_line(line_no))
                            .hint("ActiGraph devices write 341.0 or 256.0; the file may be damaged")
                        })?;
                    scale = Some(s);
                }
                "Start Date" => {
                    let ticks: i64 = value.parse().map_err(|_| {
                        DeviceFileError::new(
                            path,
                            format!("Start Date '{value}': expected .NET ticks (an integer)"),
                        )
                        .at(at_line(line_no))
                    })?;
                    info.start_unix_s = (ticks > 0).then(|| dotnet_ticks_to_unix_s(ticks));
                }
                // Only bounds gaps; a value that does not parse is ignored.
                "Last Sample Time" => {
                    info.last_sample_unix_s = value
                        .parse::<i64>()
                        .ok()
                        .filter(|t| *t > 0)
                        .map(dotnet_ticks_to_unix_s);
                }
                "TimeZone" => info.timezone = Some(value.to_owned()).filter(|v| !v.is_empty()),
                "Serial Number" => info.serial = Some(value.to_owned()).filter(|v| !v.is_empty()),
                "Device Type" => {
                    info.device_type = Some(value.to_owned()).filter(|v| !v.is_empty())
                }
                _ => {}
            }
        }
        let Some((hz, _)) = rate else {
            return Err(DeviceFileError::new(path, "info.txt has no 'Sample Rate: <Hz>' line")
                .at(Location::Entry("info.txt".into()))
                .hint("the sample rate is needed to place samples in time; the file may be damaged"));
        };
        info.sample_rate_hz = hz;
        info.samples_per_s = hz as usize;
        info.scale = match scale {
            Some(s) => s,
            None => {
                let link = info.serial.as_deref().is_some_and(|s| s.starts_with("TAS"));
                let s = if link {
                    DEFAULT_SCALE_LINK
                } else {
                    DEFAULT_SCALE_GT3X_PLUS
                };
                info.scale_warning = Some(format!(
                    "info.txt has no Acceleration Scale; used {s} counts/g ({})",
                    if link {
                        "ActiGraph Link, serial TAS..."
                    } else {
                        "GT3X+/wGT3X-BT default"
                    }
                ));
                s
            }
        };
        Ok(info)
    }
}

/// Counts of what the decoder got past, turned into warnings at the end.
#[derive(Default)]
struct Tally {
    bad_checksums: usize,
    stray_bytes: u64,
    stray_runs: usize,
    odd_sizes: usize,
    odd_size_first: Option<String>,
    gaps: usize,
    gap_samples: usize,
    gaps_unexplained: usize,
    gap_first_unexplained: Option<String>,
    backwards: usize,
    backwards_first: Option<String>,
    no_last_value: usize,
}

/// One record of `log.bin` as read.
enum Record {
    /// A record with a good checksum: type, second, payload size, and where it is
    /// (`record N (byte B)`).
    Good {
        kind: u8,
        second: u32,
        size: usize,
        place: String,
    },
    /// A record whose checksum failed (skipped, counted).
    BadChecksum,
    /// The end of `log.bin`, or where it could not be read on (a warning says why).
    End,
}

/// `log.bin` read record by record.
struct LogReader<R: Read> {
    log: BufReader<R>,
    offset: u64,
    index: usize,
    payload: Vec<u8>,
}

impl<R: Read> LogReader<R> {
    /// The next record, its payload in `self.payload[..size]`; problems that end the
    /// log become warnings in `rec`.
    fn next(&mut self, warnings: &mut Vec<String>, tally: &mut Tally) -> Record {
        let (offset, index) = (self.offset, self.index);
        // Find the next separator; zero bytes between records do occur and are harmless.
        match skip_to_separator(&mut self.log) {
            Ok(0) => {}
            Ok(n) => {
                tally.stray_bytes += n;
                tally.stray_runs += 1;
                self.offset += n;
            }
            Err(e) => {
                warnings.push(format!(
                    "log.bin could not be read past byte {offset} ({e}); kept the {index} records before it"
                ));
                return Record::End;
            }
        }
        let offset = self.offset;
        let mut header = [0u8; HEADER_LEN];
        let got = match super::read_full(&mut self.log, &mut header) {
            Ok(n) => n,
            Err(e) => {
                warnings.push(format!(
                    "log.bin could not be read at byte {offset} ({e}); kept the {index} records before it"
                ));
                return Record::End;
            }
        };
        if got == 0 {
            return Record::End;
        }
        self.index += 1;
        let place = format!("record {} (byte {offset})", self.index);
        if got < HEADER_LEN {
            warnings.push(format!(
                "log.bin is truncated: {place} has {got} of {HEADER_LEN} header bytes; kept the {index} complete records before it"
            ));
            return Record::End;
        }
        let kind = header[1];
        let second = u32::from_le_bytes([header[2], header[3], header[4], header[5]]);
        let size = u16::from_le_bytes([header[6], header[7]]) as usize;
        self.payload.resize(size + 1, 0);
        let got = match super::read_full(&mut self.log, &mut self.payload) {
            Ok(n) => n,
            Err(e) => {
                warnings.push(format!(
                    "log.bin could not be read in {place} ({e}); kept the {index} records before it"
                ));
                return Record::End;
            }
        };
        if got < size + 1 {
            warnings.push(format!(
                "log.bin is truncated: {place} (type 0x{kind:02X}, second {second}) declares {size} payload bytes + 1 checksum byte but only {got} remain; kept the {index} complete records before it"
            ));
            return Record::End;
        }
        self.offset += (HEADER_LEN + size + 1) as u64;
        if self.payload[size] != record_checksum(&header, &self.payload[..size]) {
            tally.bad_checksums += 1;
            if tally.bad_checksums <= MAX_LISTED {
                warnings.push(format!(
                    "bad checksum in log.bin {place} (type 0x{kind:02X}, second {second}); record skipped"
                ));
            }
            return Record::BadChecksum;
        }
        Record::Good {
            kind,
            second,
            size,
            place,
        }
    }
}

/// Where the samples stand in time while `log.bin` is decoded.
#[derive(Default)]
struct Timeline {
    /// The second the next activity record should start at, once one has been read.
    next_s: Option<u32>,
    first_s: Option<u32>,
    idle_sleep_since: Option<u32>,
    last_record_s: Option<u32>,
}

/// Decodes `log.bin` from `reader` into `sink`. Never fails: problems become
/// warnings.
fn decode_log<R: Read, S: RawSink + ?Sized>(reader: R, info: &Info, sink: &mut S) -> Gt3xMeta {
    let mut out = Out::new(info, sink);
    let per_s = info.samples_per_s;
    let mut log = LogReader {
        log: BufReader::with_capacity(1 << 16, reader),
        offset: 0,
        index: 0,
        payload: Vec::with_capacity(1024),
    };
    let mut tally = Tally::default();
    let mut time = Timeline::default();
    let mut raw: Vec<[i16; 3]> = Vec::with_capacity(per_s);
    loop {
        let (kind, second, size, place) = match log.next(&mut out.meta.warnings, &mut tally) {
            Record::End => break,
            Record::BadChecksum => continue,
            Record::Good {
                kind,
                second,
                size,
                place,
            } => (kind, second, size, place),
        };
        time.last_record_s = Some(second);
        if !unpack_record(
            kind,
            second,
            &log.payload[..size],
            &place,
            &mut raw,
            &mut time,
            &mut tally,
        ) {
            continue;
        }
        if raw.len() != per_s {
            let expected = format!("{per_s} samples per record, got {}", raw.len());
            note_odd(&mut tally, &place, size, &expected);
        }
        if !place_in_time(&mut out, &mut tally, &mut time, second, info, &place) {
            break;
        }
        out.recorded(&raw, info.scale);
        time.next_s = Some(second.saturating_add(raw.len().div_ceil(per_s) as u32));
    }
    finish_log(&mut out, &mut tally, &time, info);
    out.meta
}

/// The samples of one record into `raw` (cleared first); events update the idle-sleep
/// state. `false` when the record holds no samples.
fn unpack_record(
    kind: u8,
    second: u32,
    body: &[u8],
    place: &str,
    raw: &mut Vec<[i16; 3]>,
    time: &mut Timeline,
    tally: &mut Tally,
) -> bool {
    raw.clear();
    let size = body.len();
    match kind {
        TYPE_ACTIVITY if size > 1 => unpack_12bit(body, STORED_YXZ, raw),
        // A 1-byte ACTIVITY record marks a USB connection, not samples.
        TYPE_ACTIVITY => return false,
        TYPE_ACTIVITY3 if size > 1 => unpack_12bit(body, AxisOrder::XYZ, raw),
        TYPE_ACTIVITY2 => {
            if size % 6 != 0 {
                note_odd(tally, place, size, "a multiple of 6 (i16 X, Y, Z)");
            }
            unpack_i16(body, raw);
        }
        TYPE_EVENT => {
            match body {
                [EVENT_IDLE_SLEEP_ENTER] => time.idle_sleep_since = Some(second),
                // The next activity record ends the sleep (and fills the gap).
                [EVENT_IDLE_SLEEP_EXIT] => {}
                _ => {}
            }
            return false;
        }
        _ => return false,
    }
    !raw.is_empty()
}

/// Places a record in time: fills a gap since the last one (explained when the
/// device announced idle sleep), notes time going back. `false` (with a warning) when
/// the gap is longer than [`Info::max_gap_s`]: the reading ends before this record.
fn place_in_time<S: RawSink + ?Sized>(
    out: &mut Out<S>,
    tally: &mut Tally,
    time: &mut Timeline,
    second: u32,
    info: &Info,
    place: &str,
) -> bool {
    match time.next_s {
        None => time.first_s = Some(second),
        Some(next) if second > next => {
            if !gap_fits(out, info, next, second, place) {
                return false;
            }
            let explained = time.idle_sleep_since.is_some();
            fill_gap(
                out,
                tally,
                (second - next) as usize * info.samples_per_s,
                explained,
                place,
            );
        }
        Some(next) if second < next => {
            tally.backwards += 1;
            tally.backwards_first.get_or_insert_with(|| {
                format!(
                    "{place} is at second {second}, before second {next} which was already read"
                )
            });
        }
        Some(_) => {}
    }
    time.idle_sleep_since = None;
    true
}

/// Whether the gap from second `next` to `second` may be filled; if not, warns that
/// the reading ends at `place` and why.
fn gap_fits<S: RawSink + ?Sized>(
    out: &mut Out<S>,
    info: &Info,
    next: u32,
    second: u32,
    place: &str,
) -> bool {
    let gap = second - next;
    let max = info.max_gap_s();
    if gap <= max {
        return true;
    }
    let why = if max < max_fill_gap_s() {
        format!("the {max} s info.txt declares from Start Date to Last Sample Time")
    } else {
        crate::limits::GAP_FILL_S.hint()
    };
    out.meta.warnings.push(format!(
        "{place} of log.bin is at second {second}, {gap} s ({:.1} h) after second {next} where the samples stopped; a gap longer than {why} is a damaged timestamp, not idle sleep, so reading stopped there and kept the {} samples before it",
        gap as f64 / 3600.0,
        out.meta.samples
    ));
    false
}

/// After the last record: idle sleep left open, the start, the tallies as warnings.
fn finish_log<S: RawSink + ?Sized>(
    out: &mut Out<S>,
    tally: &mut Tally,
    time: &Timeline,
    info: &Info,
) {
    // Idle sleep entered and never left before the end: fill up to the last record.
    if let (Some(_), Some(next), Some(last)) =
        (time.idle_sleep_since, time.next_s, time.last_record_s)
    {
        if last > next && gap_fits(out, info, next, last, "the last record") {
            let n = (last - next) as usize * info.samples_per_s;
            fill_gap(out, tally, n, true, "the end of log.bin");
        }
    }
    let meta = &mut out.meta;
    match (time.first_s, info.start_unix_s) {
        (Some(first), Some(start)) => {
            meta.start_unix_s = first as f64;
            if (first as f64 - start).abs() >= 1.0 {
                meta.warnings.push(format!(
                    "first activity record is at local Unix second {first}, info.txt Start Date is {start}; samples are timed from the first record"
                ));
            }
        }
        (Some(first), None) => meta.start_unix_s = first as f64,
        (None, _) => meta
            .warnings
            .push("log.bin holds no activity samples".into()),
    }
    push_tally(&mut meta.warnings, tally);
}

fn note_odd(tally: &mut Tally, place: &str, size: usize, expected: &str) {
    tally.odd_sizes += 1;
    tally
        .odd_size_first
        .get_or_insert_with(|| format!("{place}: payload of {size} bytes, expected {expected}"));
}

/// Gives the sink `n` copies of the last sample, as one filled run.
fn fill_gap<S: RawSink + ?Sized>(
    out: &mut Out<S>,
    tally: &mut Tally,
    n: usize,
    explained: bool,
    place: &str,
) {
    let Some(last) = out.last else {
        tally.no_last_value += 1;
        return;
    };
    tally.gaps += 1;
    tally.gap_samples += n;
    if !explained {
        tally.gaps_unexplained += 1;
        tally.gap_first_unexplained.get_or_insert_with(|| {
            format!("{n} samples before {place} (sample {})", out.meta.samples)
        });
    }
    out.sink.filled(last, n);
    out.meta.samples += n;
    out.meta.filled_samples += n;
}

fn push_tally(warnings: &mut Vec<String>, t: &Tally) {
    if t.bad_checksums > MAX_LISTED {
        warnings.push(format!(
            "{} records in all had a bad checksum and were skipped (first {MAX_LISTED} listed)",
            t.bad_checksums
        ));
    }
    if t.stray_runs > 0 {
        warnings.push(format!(
            "skipped {} stray bytes in {} places between records",
            t.stray_bytes, t.stray_runs
        ));
    }
    if t.odd_sizes > 0 {
        warnings.push(format!(
            "{} activity records had an unexpected size; first: {}",
            t.odd_sizes,
            t.odd_size_first.as_deref().unwrap_or("")
        ));
    }
    if t.gaps > 0 {
        let mut w = format!(
            "filled {} gap(s) ({} samples) by repeating the last sample; see `filled`",
            t.gaps, t.gap_samples
        );
        if t.gaps_unexplained > 0 {
            w.push_str(&format!(
                "; {} of them without an idle-sleep event (missing or skipped records), first: {}",
                t.gaps_unexplained,
                t.gap_first_unexplained.as_deref().unwrap_or("")
            ));
        }
        warnings.push(w);
    }
    if t.backwards > 0 {
        warnings.push(format!(
            "{} activity records went back in time and were appended in file order; first: {}",
            t.backwards,
            t.backwards_first.as_deref().unwrap_or("")
        ));
    }
    if t.no_last_value > 0 {
        warnings.push(format!(
            "{} gaps before the first sample could not be filled",
            t.no_last_value
        ));
    }
}

/// Skips bytes up to the next record separator (or the end); returns how many.
fn skip_to_separator<R: BufRead>(r: &mut R) -> io::Result<u64> {
    let mut skipped = 0u64;
    loop {
        let buf = match r.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if buf.is_empty() {
            return Ok(skipped);
        }
        match buf.iter().position(|b| *b == SEPARATOR) {
            Some(i) => {
                r.consume(i);
                return Ok(skipped + i as u64);
            }
            None => {
                let n = buf.len();
                r.consume(n);
                skipped += n as u64;
            }
        }
    }
}

/// One's complement of the XOR of header and payload bytes.
fn record_checksum(header: &[u8; HEADER_LEN], payload: &[u8]) -> u8 {
    let x = header.iter().chain(payload).fold(0u8, |acc, b| acc ^ b);
    !x
}

/// The payload order of ACTIVITY (0x00) records and `activity.bin`: Y, X, Z; read back
/// into X, Y, Z by the same swap ([`AxisOrder::ACTILIFE`] is its own inverse).
const STORED_YXZ: AxisOrder = AxisOrder::ACTILIFE;

/// Unpacks 12-bit two's complement values (big-endian bit order, 36 bits per
/// sample) stored in `order` into X, Y, Z samples. A trailing partial sample is
/// ignored.
fn unpack_12bit(bytes: &[u8], order: AxisOrder, out: &mut Vec<[i16; 3]>) {
    let n_values = bytes.len() * 2 / 3;
    let value = |k: usize| -> i16 {
        let bit = k * 12;
        let i = bit / 8;
        let v = if bit % 8 == 0 {
            ((bytes[i] as u16) << 4) | ((bytes[i + 1] as u16) >> 4)
        } else {
            (((bytes[i] & 0x0F) as u16) << 8) | bytes[i + 1] as u16
        };
        // Sign-extend 12 to 16 bits.
        ((v << 4) as i16) >> 4
    };
    for s in 0..n_values / 3 {
        out.push(order.apply([value(3 * s), value(3 * s + 1), value(3 * s + 2)]));
    }
}

/// Unpacks little-endian i16 X, Y, Z triplets; trailing bytes are ignored.
fn unpack_i16(bytes: &[u8], out: &mut Vec<[i16; 3]>) {
    out.extend(bytes.chunks_exact(6).map(|c| {
        [
            i16::from_le_bytes([c[0], c[1]]),
            i16::from_le_bytes([c[2], c[3]]),
            i16::from_le_bytes([c[4], c[5]]),
        ]
    }));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdata::shared_data;
    use std::io::Write;

    const EXAMPLE: &str = "actigraph/example.gt3x";

    /// pygt3x 0.7 `FileReader(example.gt3x).to_pandas()` X, Y, Z times 256 (its
    /// Acceleration Scale), first five samples, sample 4999 and the last three.
    const PYGT3X_FIRST: [[i16; 3]; 5] = [
        [-5, 2, 264],
        [0, 1, 265],
        [2, 1, 264],
        [2, 1, 265],
        [2, 1, 264],
    ];
    const PYGT3X_4999: [i16; 3] = [287, 48, 26];
    const PYGT3X_LAST: [[i16; 3]; 3] = [[221, 52, 38], [225, 53, 39], [227, 52, 37]];
    /// pygt3x column sums times 256.
    const PYGT3X_SUMS: [i64; 3] = [4_401_036, 1_172_342, 71_642];

    fn counts(s: [f32; 3], scale: f64) -> [i64; 3] {
        s.map(|v| (v as f64 * scale).round() as i64)
    }

    fn zip_entries(path: &Path) -> Vec<(String, Vec<u8>)> {
        let mut zip = zip::ZipArchive::new(File::open(path).unwrap()).unwrap();
        (0..zip.len())
            .map(|i| {
                let mut e = zip.by_index(i).unwrap();
                let mut bytes = Vec::new();
                e.read_to_end(&mut bytes).unwrap();
                (e.name().to_owned(), bytes)
            })
            .collect()
    }

    fn write_zip(path: &Path, entries: &[(String, Vec<u8>)]) {
        let mut w = zip::ZipWriter::new(File::create(path).unwrap());
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        for (name, bytes) in entries {
            w.start_file(name.as_str(), opts).unwrap();
            w.write_all(bytes).unwrap();
        }
        w.finish().unwrap();
    }

    /// (offset, type, second, size) of every record of a well-formed log.bin.
    fn record_table(log: &[u8]) -> Vec<(usize, u8, u32, usize)> {
        let mut out = Vec::new();
        let mut i = 0;
        while i + HEADER_LEN <= log.len() {
            assert_eq!(log[i], SEPARATOR);
            let size = u16::from_le_bytes([log[i + 6], log[i + 7]]) as usize;
            let second = u32::from_le_bytes(log[i + 2..i + 6].try_into().unwrap());
            out.push((i, log[i + 1], second, size));
            i += HEADER_LEN + size + 1;
        }
        out
    }

    fn record(kind: u8, second: u32, payload: &[u8]) -> Vec<u8> {
        let mut r = vec![SEPARATOR, kind];
        r.extend_from_slice(&second.to_le_bytes());
        r.extend_from_slice(&(payload.len() as u16).to_le_bytes());
        r.extend_from_slice(payload);
        let header: [u8; HEADER_LEN] = r[..HEADER_LEN].try_into().unwrap();
        r.push(record_checksum(&header, payload));
        r
    }

    /// Packs samples given as X, Y, Z into a 0x00 payload (stored Y, X, Z, 12-bit).
    fn pack_activity(samples: &[[i16; 3]]) -> Vec<u8> {
        let values: Vec<u16> = samples
            .iter()
            .flat_map(|s| [s[1], s[0], s[2]])
            .map(|v| (v as u16) & 0x0FFF)
            .collect();
        let mut bits: Vec<bool> = values
            .iter()
            .flat_map(|v| (0..12).rev().map(move |b| (v >> b) & 1 == 1))
            .collect();
        while bits.len() % 8 != 0 {
            bits.push(false);
        }
        bits.chunks(8)
            .map(|c| c.iter().fold(0u8, |acc, b| (acc << 1) | *b as u8))
            .collect()
    }

    /// The NHANES-era layout: activity.bin is a bare 12-bit stream stored Y, X, Z; the
    /// reader returns X, Y, Z.
    #[test]
    fn legacy_activity_bin_is_y_x_z() {
        let dir = tempfile::tempdir().unwrap();
        let samples: Vec<[i16; 3]> = (0..61)
            .map(|i| [i as i16 * 3 - 90, 341 - i as i16, -(i as i16)])
            .collect();
        let path = dir.path().join("nhanes.gt3x");
        write_zip(
            &path,
            &[
                ("info.txt".into(), b"Serial Number: NEO1B41100255\nSample Rate: 30\nStart Date: 634000000000000000\nAcceleration Scale: 341.0\n".to_vec()),
                ("activity.bin".into(), pack_activity(&samples)),
            ],
        );
        let r = read_gt3x(&path).unwrap();
        assert_eq!(r.acc_g.len(), 61);
        for (got, want) in r.acc_g.iter().zip(&samples) {
            for k in 0..3 {
                assert!(
                    (got[k] as f64 - want[k] as f64 / 341.0).abs() < 1e-6,
                    "{got:?} vs {want:?}"
                );
            }
        }
        assert_eq!(r.sample_rate_hz, 30.0);
        assert_eq!(
            r.start_unix_s,
            dotnet_ticks_to_unix_s(634_000_000_000_000_000)
        );
    }

    #[test]
    fn example_gt3x_matches_pygt3x() {
        let Some(path) = shared_data(EXAMPLE, "example_gt3x_matches_pygt3x") else {
            return;
        };
        let rec = read_gt3x(&path).unwrap();
        assert_eq!(rec.sample_rate_hz, 100.0);
        assert_eq!(rec.acceleration_scale, 256.0);
        assert_eq!(rec.len(), 18_000, "100 Hz x 180 s");
        assert_eq!(rec.filled_count(), 0);
        assert!(rec.warnings.is_empty(), "{:?}", rec.warnings);
        assert_eq!(rec.start_unix_s, 1_686_645_240.0);
        assert_eq!(rec.info_start_unix_s, Some(1_686_645_240.0));
        assert_eq!(rec.timezone.as_deref(), Some("-05:00:00"));
        assert_eq!(rec.utc_offset_s, Some(-5 * 3600));
        assert_eq!(rec.serial.as_deref(), Some("TAS1H52220588"));
        assert_eq!(rec.device_type.as_deref(), Some("Link"));
        for (i, want) in PYGT3X_FIRST.iter().enumerate() {
            assert_eq!(
                counts(rec.acc_g[i], 256.0),
                want.map(i64::from),
                "sample {i}"
            );
        }
        assert_eq!(counts(rec.acc_g[4999], 256.0), PYGT3X_4999.map(i64::from));
        for (k, want) in PYGT3X_LAST.iter().enumerate() {
            let i = rec.len() - 3 + k;
            assert_eq!(
                counts(rec.acc_g[i], 256.0),
                want.map(i64::from),
                "sample {i}"
            );
        }
        // Exact: values are k / 256 in f32.
        assert_eq!(rec.acc_g[0], [-5.0 / 256.0, 2.0 / 256.0, 264.0 / 256.0]);
        let mut sums = [0i64; 3];
        for s in &rec.acc_g {
            let c = counts(*s, 256.0);
            (0..3).for_each(|a| sums[a] += c[a]);
        }
        assert_eq!(sums, PYGT3X_SUMS);
        assert_eq!(rec.time_unix_s(17_999), 1_686_645_419.99);
    }

    #[test]
    fn bad_checksum_skips_one_record_and_keeps_the_rest() {
        let Some(path) = shared_data(EXAMPLE, "bad_checksum_skips_one_record_and_keeps_the_rest")
        else {
            return;
        };
        let good = read_gt3x(&path).unwrap();
        let mut entries = zip_entries(&path);
        let log = &mut entries.iter_mut().find(|(n, _)| n == "log.bin").unwrap().1;
        let activity: Vec<_> = record_table(log)
            .into_iter()
            .filter(|r| r.1 == TYPE_ACTIVITY2)
            .collect();
        assert_eq!(activity.len(), 180);
        // Flip one byte inside the payload of the 51st activity record (second 50).
        let (off, _, _, _) = activity[50];
        log[off + HEADER_LEN + 100] ^= 0x5A;
        let dir = tempfile::tempdir().unwrap();
        let bad_path = dir.path().join("corrupt.gt3x");
        write_zip(&bad_path, &entries);

        let rec = read_gt3x(&bad_path).unwrap();
        let checksum_warnings: Vec<_> = rec
            .warnings
            .iter()
            .filter(|w| w.contains("checksum"))
            .collect();
        assert_eq!(checksum_warnings.len(), 1, "{:?}", rec.warnings);
        // The skipped second is filled from the last sample, so timing stays right.
        assert_eq!(rec.len(), 18_000);
        assert_eq!(rec.filled_runs(), vec![(5_000, 100)]);
        assert_eq!(rec.acc_g[..5_000], good.acc_g[..5_000]);
        assert_eq!(rec.acc_g[5_100..], good.acc_g[5_100..]);
        assert!(rec.acc_g[5_000..5_100]
            .iter()
            .all(|s| *s == good.acc_g[4_999]));
    }

    #[test]
    fn truncated_log_keeps_complete_records_and_warns() {
        let Some(path) = shared_data(EXAMPLE, "truncated_log_keeps_complete_records_and_warns")
        else {
            return;
        };
        let good = read_gt3x(&path).unwrap();
        let mut entries = zip_entries(&path);
        let log = &mut entries.iter_mut().find(|(n, _)| n == "log.bin").unwrap().1;
        let activity: Vec<_> = record_table(log)
            .into_iter()
            .filter(|r| r.1 == TYPE_ACTIVITY2)
            .collect();
        // Cut in the middle of the payload of the 121st activity record.
        let (off, _, _, size) = activity[120];
        log.truncate(off + HEADER_LEN + size / 2);
        let dir = tempfile::tempdir().unwrap();
        let cut_path = dir.path().join("truncated.gt3x");
        write_zip(&cut_path, &entries);

        let rec = read_gt3x(&cut_path).unwrap();
        assert_eq!(rec.len(), 120 * 100);
        assert_eq!(rec.acc_g[..], good.acc_g[..12_000]);
        assert_eq!(rec.filled_count(), 0);
        assert_eq!(rec.warnings.len(), 1, "{:?}", rec.warnings);
        assert!(rec.warnings[0].contains("truncated"), "{}", rec.warnings[0]);
        assert!(
            rec.warnings[0].contains("declares 600 payload bytes"),
            "{}",
            rec.warnings[0]
        );
    }

    #[test]
    fn unpacks_the_documented_12bit_example() {
        // actigraph/GT3X-File-Format LogRecords/Activity.md: bytes and Y, X, Z values.
        let bytes = [
            0x00, 0x60, 0x08, 0xEB, 0xD0, 0x07, 0x00, 0x9E, 0xBF, 0x00, 0x70, 0x08, 0xEB, 0xF0,
        ];
        let mut out = Vec::new();
        unpack_12bit(&bytes, STORED_YXZ, &mut out);
        // Returned as X, Y, Z.
        assert_eq!(out, vec![[8, 6, -323], [9, 7, -321], [8, 7, -321]]);
    }

    #[test]
    fn legacy_activity_records_idle_sleep_and_default_scale() {
        let rate = 30usize;
        let t0 = 1_600_000_000u32;
        let second = |k: i16| -> Vec<[i16; 3]> {
            (0..rate as i16)
                .map(|i| [k * 100 + i, -(k * 100 + i), 341 - i])
                .collect()
        };
        let mut log = Vec::new();
        log.extend(record(TYPE_ACTIVITY, t0, &pack_activity(&second(0))));
        log.extend(record(TYPE_ACTIVITY, t0 + 1, &pack_activity(&second(1))));
        log.extend(record(TYPE_EVENT, t0 + 1, &[EVENT_IDLE_SLEEP_ENTER]));
        log.extend(record(0x02, t0 + 2, &[0x10, 0x10])); // battery, ignored
        log.extend([0, 0, 0]); // stray zero bytes between records occur
        log.extend(record(TYPE_EVENT, t0 + 5, &[EVENT_IDLE_SLEEP_EXIT]));
        log.extend(record(TYPE_ACTIVITY, t0 + 5, &pack_activity(&second(5))));
        log.extend(record(TYPE_ACTIVITY, t0 + 6, &[0x01])); // USB connection marker
        let start_ticks = (t0 as i64 + super::super::DOTNET_EPOCH_TO_UNIX_S) * 10_000_000;
        let info = format!(
            "\u{feff}Serial Number: NEO1C16110020\r\nSample Rate: {rate}\r\nStart Date: {start_ticks}\r\nTimeZone: 01:00:00\r\n"
        );
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("legacy.gt3x");
        write_zip(
            &path,
            &[
                ("info.txt".into(), info.into_bytes()),
                ("log.bin".into(), log),
            ],
        );

        let rec = read_gt3x(&path).unwrap();
        assert_eq!(rec.acceleration_scale, DEFAULT_SCALE_GT3X_PLUS);
        assert_eq!(rec.start_unix_s, t0 as f64);
        assert_eq!(rec.utc_offset_s, Some(3600));
        // Seconds 0, 1, filled 2..5, 5.
        assert_eq!(rec.len(), 6 * rate);
        assert_eq!(rec.filled_runs(), vec![(2 * rate, 3 * rate)]);
        let c = |i: usize| counts(rec.acc_g[i], 341.0);
        assert_eq!(c(0), [0, 0, 341]);
        assert_eq!(c(rate + 7), [107, -107, 334]);
        assert_eq!(c(2 * rate), c(2 * rate - 1));
        assert_eq!(c(5 * rate - 1), [129, -129, 312]);
        assert_eq!(c(5 * rate + 3), [503, -503, 338]);
        assert!(
            rec.warnings
                .iter()
                .any(|w| w.contains("no Acceleration Scale")),
            "{:?}",
            rec.warnings
        );
        assert!(
            rec.warnings.iter().any(|w| w.contains("stray bytes")),
            "{:?}",
            rec.warnings
        );
        let gap = rec
            .warnings
            .iter()
            .find(|w| w.contains("filled 1 gap(s) (90 samples)"))
            .expect("gap warning");
        assert!(!gap.contains("without an idle-sleep event"), "{gap}");
        assert!(!rec.warnings.iter().any(|w| w.contains("checksum")));
    }

    #[test]
    fn missing_parts_are_errors_with_hints() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("nope.gt3x");
        let e = read_gt3x(&missing).unwrap_err();
        assert!(
            e.to_string().contains("nope.gt3x: cannot open the file"),
            "{e}"
        );

        let not_zip = dir.path().join("text.gt3x");
        std::fs::write(&not_zip, "Date,Time,Axis1\n").unwrap();
        let e = read_gt3x(&not_zip).unwrap_err();
        assert!(e.to_string().contains("not a readable zip archive"), "{e}");
        assert!(e.hint.is_some());

        let legacy = dir.path().join("legacy.gt3x");
        write_zip(
            &legacy,
            &[
                ("info.txt".into(), b"Sample Rate: 30\n".to_vec()),
                ("activity.bin".into(), vec![0; 9]),
            ],
        );
        let r = read_gt3x(&legacy).unwrap();
        assert_eq!(r.acc_g.len(), 2);
        let none = dir.path().join("none.gt3x");
        write_zip(&none, &[("info.txt".into(), b"Sample Rate: 30\n".to_vec())]);
        let e = read_gt3x(&none).unwrap_err();
        assert!(e.message.contains("no log.bin"), "{e}");
        assert!(e.hint.as_deref().unwrap().contains("activity.bin"), "{e}");

        let no_rate = dir.path().join("norate.gt3x");
        write_zip(
            &no_rate,
            &[
                ("info.txt".into(), b"Serial Number: X\n".to_vec()),
                ("log.bin".into(), vec![]),
            ],
        );
        let e = read_gt3x(&no_rate).unwrap_err();
        assert!(
            e.to_string()
                .contains("norate.gt3x, entry info.txt: info.txt has no 'Sample Rate"),
            "{e}"
        );

        let bad_rate = dir.path().join("badrate.gt3x");
        write_zip(
            &bad_rate,
            &[
                (
                    "info.txt".into(),
                    b"Serial Number: X\nSample Rate: fast\n".to_vec(),
                ),
                ("log.bin".into(), vec![]),
            ],
        );
        let e = read_gt3x(&bad_rate).unwrap_err();
        assert!(
            e.to_string()
                .contains("info.txt line 2: Sample Rate 'fast'"),
            "{e}"
        );
    }
    /// A tiny `.gt3x` of ACTIVITY2 records at the given seconds (30 Hz, scale 256).
    fn tiny_gt3x(dir: &Path, name: &str, info_extra: &str, seconds: &[u32]) -> std::path::PathBuf {
        use crate::testdata::raw_files::{gt3x_activity2, gt3x_record, write_gt3x};
        let path = dir.join(name);
        let info = format!(
            "Serial Number: TAS1\nSample Rate: 30\nAcceleration Scale: 256.0\n{info_extra}"
        );
        let samples = vec![[1i16, 2, 256]; 30];
        write_gt3x(File::create(&path).unwrap(), &info, |log| {
            for s in seconds {
                log.write_all(&gt3x_record(
                    TYPE_ACTIVITY2,
                    *s,
                    &gt3x_activity2(&samples),
                    false,
                ))?;
            }
            Ok(())
        })
        .unwrap();
        path
    }

    /// Issue 18: records at second 0 and 2^32 - 1 asked for terabytes of filled
    /// samples; now the reading stops at the jump with a warning naming the record.
    #[test]
    fn hostile_time_jump_ends_the_segment_with_a_warning() {
        let dir = tempfile::tempdir().unwrap();
        let path = tiny_gt3x(dir.path(), "jump.gt3x", "", &[0, 1, u32::MAX]);
        let t = std::time::Instant::now();
        let r = read_gt3x(&path).unwrap();
        assert!(t.elapsed().as_secs() < 5);
        assert_eq!(r.len(), 60);
        assert_eq!(r.filled_count(), 0);
        let w = r
            .warnings
            .iter()
            .find(|w| w.contains("reading stopped"))
            .expect("gap warning");
        assert!(
            w.contains("record 3") && w.contains("second 4294967295"),
            "{w}"
        );
        assert!(w.contains("--allow-large"), "{w}");

        // 30 days: still too long; 2 h: filled.
        let path = tiny_gt3x(dir.path(), "month.gt3x", "", &[0, 30 * 86_400]);
        assert_eq!(read_gt3x(&path).unwrap().len(), 30);
        let path = tiny_gt3x(dir.path(), "nap.gt3x", "", &[0, 7_200]);
        let r = read_gt3x(&path).unwrap();
        assert_eq!(r.len(), 7_201 * 30);
        assert_eq!(r.filled_count(), 7_199 * 30);
    }

    /// A gap may not be longer than the span info.txt declares.
    #[test]
    fn gap_longer_than_the_declared_span_is_not_filled() {
        let dir = tempfile::tempdir().unwrap();
        let ticks = |s: i64| (s + super::super::DOTNET_EPOCH_TO_UNIX_S) * 10_000_000;
        let extra = format!(
            "Start Date: {}\nLast Sample Time: {}\n",
            ticks(0),
            ticks(600)
        );
        let path = tiny_gt3x(dir.path(), "span.gt3x", &extra, &[0, 3_600]);
        let r = read_gt3x(&path).unwrap();
        assert_eq!(r.len(), 30);
        assert!(
            r.warnings
                .iter()
                .any(|w| w.contains("600 s info.txt declares")),
            "{:?}",
            r.warnings
        );
    }

    #[test]
    fn implausible_rate_and_scale_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        for (info, want) in [
            ("Sample Rate: 4000000000\n", "Sample Rate 4000000000 Hz"),
            ("Sample Rate: 1\n", "Sample Rate 1 Hz"),
            (
                "Sample Rate: 30\nAcceleration Scale: NaN\n",
                "Acceleration Scale 'NaN'",
            ),
            (
                "Sample Rate: 30\nAcceleration Scale: inf\n",
                "Acceleration Scale 'inf'",
            ),
            (
                "Sample Rate: 30\nAcceleration Scale: 1e-300\n",
                "Acceleration Scale '1e-300'",
            ),
        ] {
            let path = dir.path().join("bad.gt3x");
            write_zip(
                &path,
                &[
                    ("info.txt".into(), info.as_bytes().to_vec()),
                    ("log.bin".into(), vec![]),
                ],
            );
            let e = read_gt3x(&path).unwrap_err().to_string();
            assert!(
                e.contains(want) && e.contains("info.txt line"),
                "{info}: {e}"
            );
        }
    }

    /// Issue 18: a zip-bomb info.txt is refused after 64 KiB, not inflated whole.
    #[test]
    fn huge_info_txt_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bomb.gt3x");
        let mut info = b"Sample Rate: 30\n".to_vec();
        info.resize(50 << 20, b' ');
        write_zip(
            &path,
            &[("info.txt".into(), info), ("log.bin".into(), vec![])],
        );
        let e = read_gt3x(&path).unwrap_err().to_string();
        assert!(e.contains("info.txt is larger than 64 KiB"), "{e}");
        assert!(e.contains("bomb.gt3x"), "{e}");
    }
}
