//! Recordings as they come off a sensor: raw values in the sensor's units, with what is
//! known about units, calibration and placement. Readers for each file layout live in
//! the submodules; [`read_recording`] picks one by extension and content.

mod delimited;
mod vestib_csv;
mod wav;

pub use delimited::{read_delimited, ColumnSpec, ColumnSpecError, DelimitedOptions, DelimitedRest};
pub use vestib_csv::{read_vestib_csv, write_vestib_csv, VESTIB_FORMAT_TAG};
pub use wav::{read_wav, write_wav, WavSidecar};

use std::fmt;
use std::path::{Path, PathBuf};
pub use vestib_firmware::TimeUnit;
use vestib_firmware::{AccUnit, GyroUnit};

/// What is known about a recording besides its samples. Every field is optional
/// because generic files say little; the command line fills the gaps.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RecordingMeta {
    /// Nominal sample rate, Hz.
    pub rate_hz: Option<f64>,
    /// Unit of the accelerometer columns.
    pub acc_unit: Option<AccUnit>,
    /// Unit of the gyroscope columns.
    pub gyro_unit: Option<GyroUnit>,
    /// Raw reading at 0 g per sensor axis (acc unit).
    pub acc_offset: Option<[f64; 3]>,
    /// Raw change per g per sensor axis (acc unit per g, e.g. V/g).
    pub acc_sensitivity: Option<[f64; 3]>,
    /// Raw full-scale limits (low, high) of the accelerometer, acc unit.
    pub acc_full_scale: Option<(f64, f64)>,
    /// Sensor axes -> head frame, `+x,-z,+y` style.
    pub placement: Option<String>,
    /// Pivot-to-sensor radius R_P for the pendulum method, m.
    pub pivot_radius_m: Option<f64>,
    /// Any other `key: value` metadata, in file order.
    pub extra: Vec<(String, String)>,
}

/// A recording: time stamps in seconds and raw sensor values.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// File it came from.
    pub source: PathBuf,
    pub meta: RecordingMeta,
    /// Sample times, s (from the file's time column, or index / rate).
    pub t_s: Vec<f64>,
    /// Raw accelerometer values, sensor axes, in `meta.acc_unit`.
    pub acc: Vec<[f64; 3]>,
    /// Raw gyroscope values, sensor axes, in `meta.gyro_unit`, when present.
    pub gyro: Option<Vec<[f64; 3]>>,
    /// Problems found in the time axis (gaps, non-monotonic stamps), kept, not hidden.
    pub timing: Vec<TimingIssue>,
    /// Records that could not be used and were skipped (with why), when the reader
    /// keeps going past them.
    pub skipped: Vec<SkippedRecord>,
}

/// Something wrong with the time axis, found by [`check_timing`].
#[derive(Clone, Debug, PartialEq)]
pub enum TimingIssue {
    /// Time went backwards or stood still between samples `index - 1` and `index`.
    NonMonotonic {
        index: usize,
        line: Option<usize>,
        dt_s: f64,
    },
    /// The time column does not increase at `broken` steps, and `--rate-hz` was given:
    /// the times are index / rate instead.
    Replaced {
        /// Steps where time stood still or went back.
        broken: usize,
        /// The rate the times were made from, Hz.
        rate_hz: f64,
    },
    /// The step before sample `index` is more than 1.5 times the median step.
    Gap {
        index: usize,
        line: Option<usize>,
        dt_s: f64,
        median_dt_s: f64,
    },
}

impl fmt::Display for TimingIssue {
    /// One line for the report: `sample 12 (line 14): gap of 0.0400 s (median step
    /// 0.0050 s)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let at = |index: &usize, line: &Option<usize>| {
            format!(
                "sample {index}{}",
                line.map(|l| format!(" (line {l})")).unwrap_or_default()
            )
        };
        match self {
            TimingIssue::Replaced { broken, rate_hz } => write!(
                f,
                "the time column does not increase at {broken} steps; times are sample \
                 number / --rate-hz ({rate_hz} Hz) instead"
            ),
            TimingIssue::NonMonotonic { index, line, dt_s } => write!(
                f,
                "{}: time does not increase (step {dt_s:.6} s)",
                at(index, line)
            ),
            TimingIssue::Gap {
                index,
                line,
                dt_s,
                median_dt_s,
            } => write!(
                f,
                "{}: gap of {dt_s:.4} s (median step {median_dt_s:.4} s)",
                at(index, line)
            ),
        }
    }
}

/// How many timing issues [`Recording::warnings`] lists before counting the rest.
const TIMING_ISSUES_SHOWN: usize = 5;

impl Recording {
    /// What a reader got past, one line each, for the user: every skipped record,
    /// the first `TIMING_ISSUES_SHOWN` timing issues and how many more there are.
    pub fn warnings(&self) -> Vec<String> {
        let src = self.source.display();
        let mut out: Vec<String> = self
            .skipped
            .iter()
            .map(|s| format!("{src}, line {}: skipped: {}", s.line, s.reason))
            .collect();
        out.extend(
            self.timing
                .iter()
                .take(TIMING_ISSUES_SHOWN)
                .map(|issue| format!("{src}: {issue}")),
        );
        if self.timing.len() > TIMING_ISSUES_SHOWN {
            out.push(format!(
                "{src}: {} more timing issues",
                self.timing.len() - TIMING_ISSUES_SHOWN
            ));
        }
        let broken = self
            .timing
            .iter()
            .filter(|i| matches!(i, TimingIssue::NonMonotonic { .. }))
            .count();
        if broken > 0 {
            out.push(format!(
                "{src}: the time column does not increase at {broken} steps; if its times \
                 are broken, pass --rate-hz HZ to time the samples by their number instead"
            ));
        }
        out
    }
}

/// A record that a reader skipped.
#[derive(Clone, Debug, PartialEq)]
pub struct SkippedRecord {
    /// 1-based line (text files) or record number.
    pub line: usize,
    pub reason: String,
}

/// A read failure that names the file, where in it, what was expected and what to do.
#[derive(Debug, thiserror::Error)]
pub struct ReadError {
    pub path: PathBuf,
    /// 1-based line, when the problem is on one.
    pub line: Option<usize>,
    /// 1-based column (field) number, when the problem is in one.
    pub column: Option<usize>,
    /// What went wrong and what was expected.
    pub message: String,
    /// What the user can do about it.
    pub hint: Option<String>,
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(line) = self.line {
            write!(f, ", line {line}")?;
        }
        if let Some(col) = self.column {
            write!(f, ", column {col}")?;
        }
        write!(f, ": {}", self.message)?;
        if let Some(h) = &self.hint {
            write!(f, "\n  hint: {h}")?;
        }
        Ok(())
    }
}

impl ReadError {
    pub fn new(path: &Path, message: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            line: None,
            column: None,
            message: message.into(),
            hint: None,
        }
    }
    /// A reading error of the table layer ([`crate::table::for_each_chunk`]) in this
    /// type's terms.
    pub fn from_table(path: &Path, e: crate::table::TableError) -> Self {
        use crate::table::TableError as T;
        match e {
            T::Read { path, source } => {
                ReadError::new(&path, format!("cannot read the file: {source}"))
                    .hint("check the path and that you may read it")
            }
            T::NotUtf8 { path, line } => ReadError::new(&path, "the file is not UTF-8 text")
                .at_line(line)
                .hint("re-export the recording as UTF-8 text"),
            T::Syntax {
                path,
                line,
                message,
            } => {
                let e = ReadError::new(&path, message)
                    .hint("this is not a delimited text file of samples");
                match line {
                    Some(l) => e.at_line(l),
                    None => e,
                }
            }
            other => ReadError::new(path, other.to_string()),
        }
    }

    pub fn at_line(mut self, line: usize) -> Self {
        self.line = Some(line);
        self
    }
    pub fn at_column(mut self, column: usize) -> Self {
        self.column = Some(column);
        self
    }
    pub fn hint(mut self, hint: impl Into<String>) -> Self {
        self.hint = Some(hint.into());
        self
    }
}

/// Highest sample rate a recording may state, Hz: 1 MHz, far above any accelerometer
/// (MEMS parts sample at up to a few kHz, lab sensors at tens of kHz); a larger rate is a
/// typo, and the rate sets the time of every sample.
pub const MAX_RATE_HZ: f64 = 1e6;

/// Whether `rate_hz` is a usable sample rate: positive and at most [`MAX_RATE_HZ`].
pub fn valid_rate_hz(rate_hz: f64) -> bool {
    rate_hz > 0.0 && rate_hz <= MAX_RATE_HZ
}

/// Largest magnitude of a time stamp, s: 1e11 s is some 3000 years, beyond any clock a
/// recording uses (Unix time, a device's seconds since power-on). A stamp that is NaN,
/// infinite or beyond it is a damaged value or a wrong `--time-unit`; it cannot be held
/// like a sensor's out-of-range reading, since every later step depends on it.
pub const MAX_TIME_STAMP_S: f64 = 1e11;

/// `Ok` for a usable time stamp (finite, at most [`MAX_TIME_STAMP_S`] in magnitude);
/// otherwise the error naming the file, line and column.
pub(crate) fn check_time_stamp(
    path: &Path,
    line: usize,
    column: usize,
    t_s: f64,
) -> Result<(), ReadError> {
    if t_s.abs() <= MAX_TIME_STAMP_S {
        return Ok(());
    }
    Err(ReadError::new(
        path,
        format!(
            "the time stamp is {t_s:e} s: expected a finite time of at most \
             {MAX_TIME_STAMP_S:e} s in magnitude"
        ),
    )
    .at_line(line)
    .at_column(column)
    .hint("fix or delete the line; if every stamp is this large, check --time-unit"))
}

/// The median of the positive steps of `t_s`, s, if there is one.
pub fn median_step_s(t_s: &[f64]) -> Option<f64> {
    let mut steps: Vec<f64> = t_s
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect();
    if steps.is_empty() {
        return None;
    }
    let mid = steps.len() / 2;
    let (_, median, _) = steps.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    Some(*median)
}

/// Finds non-monotonic stamps and gaps (> 1.5 x the median step). `lines[i]`, when
/// given, is the 1-based file line of sample i, for the report.
pub fn check_timing(t_s: &[f64], lines: Option<&[usize]>) -> Vec<TimingIssue> {
    let Some(median) = median_step_s(t_s) else {
        return Vec::new();
    };
    let line_of = |i: usize| lines.and_then(|l| l.get(i).copied());
    let mut out = Vec::new();
    for i in 1..t_s.len() {
        let dt = t_s[i] - t_s[i - 1];
        if dt <= 0.0 {
            out.push(TimingIssue::NonMonotonic {
                index: i,
                line: line_of(i),
                dt_s: dt,
            });
        } else if dt > 1.5 * median {
            out.push(TimingIssue::Gap {
                index: i,
                line: line_of(i),
                dt_s: dt,
                median_dt_s: median,
            });
        }
    }
    out
}

/// Options that apply to every reader (from the command line).
#[derive(Clone, Debug, Default)]
pub struct ReadOptions {
    /// Columns, units, rate and delimiter of a delimited file.
    pub delimited: DelimitedOptions,
    /// Keep declared units the data do not fit, with a warning (`--force-unit`).
    pub force_unit: bool,
}

/// [`read_recording`], and an error when the file holds no sample.
pub fn read_samples(path: &Path, opts: &ReadOptions) -> Result<Recording, ReadError> {
    let rec = read_recording(path, opts)?;
    if rec.t_s.is_empty() {
        return Err(ReadError::new(path, "no samples found")
            .hint("check that the file holds a header and rows of numbers"));
    }
    Ok(rec)
}

/// What an activity monitor's file is, from its first bytes, and the command that reads
/// it: a `.gt3x` (a zip), an `.agd` (SQLite), an Axivity `.cwa` (`MD` blocks), an
/// ActiLife epoch or RAW CSV export.
fn activity_file(bytes: &[u8]) -> Option<(&'static str, &'static str)> {
    if bytes.starts_with(b"PK\x03\x04") {
        return Some(("a zip archive (an ActiGraph .gt3x raw file?)", "counts"));
    }
    if bytes.starts_with(b"SQLite format 3\0") {
        return Some((
            "an SQLite database (an ActiLife .agd epoch file?)",
            "epochs",
        ));
    }
    if bytes.starts_with(b"MD") && bytes.len() >= 512 && bytes.get(2..4) == Some(&[0xFC, 0x03]) {
        return Some(("an Axivity .cwa raw file", "counts"));
    }
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]);
    if crate::study::devices::actilife_raw::is_raw_export(&head) {
        return Some((
            "an ActiLife RAW CSV export (activity-monitor acceleration)",
            "counts",
        ));
    }
    if crate::study::devices::actilife_raw::is_actilife_export(&head) {
        return Some(("an ActiLife epoch CSV export (activity counts)", "epochs"));
    }
    None
}

/// A recording read as a stream, for passes over a long file that need only its
/// accelerometer in order (`vestib counts` of a week): its first bytes are read as a
/// whole file is ([`read_recording`]: layout, columns, units, rate, every check), and
/// the rows after them, parsed with that layout, are handed on a chunk at a time by
/// [`DelimitedRest::for_each`]. A file of at most `head_bytes` is read whole. vestib's
/// own CSV (session-length recordings) and WAV files are always read whole.
#[derive(Debug)]
pub struct RecordingStream {
    /// The first bytes of the file as a recording (all of it when it is short).
    pub head: Recording,
    /// The rows after them, when the file is longer.
    pub rest: Option<DelimitedRest>,
}

/// How much of a long file [`open_stream`] reads whole: 8 MiB, about 50 minutes of a
/// 100 Hz file with a time column and three axes.
pub const STREAM_HEAD_BYTES: usize = 8 << 20;

/// Opens `path` as a [`RecordingStream`] whose head is its first `head_bytes` (to a
/// line end).
pub fn open_stream(
    path: &Path,
    opts: &ReadOptions,
    head_bytes: usize,
) -> Result<RecordingStream, ReadError> {
    use std::io::Read;
    let whole = |opts| {
        Ok(RecordingStream {
            head: read_samples(path, opts)?,
            rest: None,
        })
    };
    let len = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    let is_wav = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("wav"));
    if is_wav || len <= head_bytes as u64 {
        return whole(opts);
    }
    let mut bytes = Vec::with_capacity(head_bytes);
    std::fs::File::open(path)
        .and_then(|f| f.take(head_bytes as u64).read_to_end(&mut bytes))
        .map_err(|e| {
            ReadError::new(path, format!("cannot read the file: {e}"))
                .hint("check the path and that you may read it")
        })?;
    let head_is_vestib = String::from_utf8_lossy(&bytes[..bytes.len().min(256)])
        .trim_start_matches('\u{feff}')
        .trim_start()
        .starts_with(VESTIB_FORMAT_TAG);
    let cut = bytes.iter().rposition(|b| *b == b'\n');
    if activity_file(&bytes).is_some() || head_is_vestib || cut.is_none() {
        // The whole-file reader says what the file is, or reads it.
        return whole(opts);
    }
    bytes.truncate(cut.map_or(0, |i| i + 1));
    let at = bytes.len() as u64;
    let text = utf8_text(path, bytes)?;
    let head = read_delimited(path, &text, &opts.delimited)?;
    Ok(RecordingStream {
        head,
        rest: Some(DelimitedRest::new(text, opts.delimited.clone(), at)),
    })
}

/// The bytes of a recording as text, or an error naming the line of the first byte
/// that is not UTF-8.
fn utf8_text(path: &Path, bytes: Vec<u8>) -> Result<String, ReadError> {
    String::from_utf8(bytes).map_err(|e| {
        let upto = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = upto.iter().filter(|b| **b == b'\n').count() + 1;
        ReadError::new(path, "the file is not UTF-8 text")
            .at_line(line)
            .hint("binary recordings other than WAV are not supported; export CSV")
    })
}

/// Reads a recording of any supported layout: `.wav` -> [`read_wav`]; a text file whose
/// first line is the vestib format tag -> [`read_vestib_csv`]; any other text ->
/// [`read_delimited`].
pub fn read_recording(path: &Path, opts: &ReadOptions) -> Result<Recording, ReadError> {
    let is_wav = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("wav"));
    if is_wav {
        return read_wav(path);
    }
    let bytes = std::fs::read(path).map_err(|e| {
        ReadError::new(path, format!("cannot read the file: {e}"))
            .hint("check the path and that you may read it")
    })?;
    if let Some((what, command)) = activity_file(&bytes) {
        return Err(
            ReadError::new(path, format!("this is {what}, not a head-motion recording")).hint(
                format!("read it with `vestib {command} {}`", path.display()),
            ),
        );
    }
    let text = utf8_text(path, bytes)?;
    if text.trim().is_empty() {
        return Err(
            ReadError::new(path, "the file is empty: expected a header and samples")
                .hint("check that the recording was saved completely"),
        );
    }
    // A byte-order mark before the tag still makes it a vestib recording.
    let first_line = text.trim_start_matches('\u{feff}').lines().next();
    if first_line.is_some_and(|l| l.trim_start().starts_with(VESTIB_FORMAT_TAG)) {
        read_vestib_csv(path, &text, &opts.delimited)
    } else {
        read_delimited(path, &text, &opts.delimited)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn read_recording_picks_the_reader() {
        let dir = tempfile::tempdir().expect("temp dir");
        let vestib = dir.path().join("a.csv");
        std::fs::write(
            &vestib,
            "\u{feff}# vestib-recording v1\n# acc_unit: g\nt_s,ax,ay,az\n0,0,0,1\n",
        )
        .expect("write");
        let rec = read_recording(&vestib, &ReadOptions::default()).expect("vestib");
        assert_eq!(rec.meta.acc_unit, Some(AccUnit::G));
        assert!(rec.meta.extra.is_empty());

        let generic = dir.path().join("b.txt");
        std::fs::write(&generic, "t_s;ax_g;ay_g;az_g\n0;0;0;1\n0.5;0;0;1\n").expect("write");
        let rec = read_recording(&generic, &ReadOptions::default()).expect("generic");
        assert_eq!(rec.meta.rate_hz, Some(2.0));

        let wav = dir.path().join("c.WAV");
        let mut rec = rec;
        rec.meta.extra.clear();
        rec.meta.rate_hz = Some(2.0);
        write_wav(&wav, &rec).expect("write wav");
        let back = read_recording(&wav, &ReadOptions::default()).expect("wav");
        assert_eq!(back.acc, rec.acc);

        let missing = dir.path().join("none.csv");
        let e = read_recording(&missing, &ReadOptions::default()).expect_err("missing");
        assert!(e.message.starts_with("cannot read the file"), "{e}");
    }
}
