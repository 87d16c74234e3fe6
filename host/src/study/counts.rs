//! Raw acceleration -> ActiGraph activity counts, with the firmware's count algorithm
//! (the one ActiLife uses, open-sourced by ActiGraph; `vestib_firmware::activity`).
//!
//! [`count_file`] is the pipeline, and it streams: [`stream_raw`] decodes the file (GT3X
//! records, Axivity CWA blocks, ActiLife RAW CSV rows or the rows of any raw CSV in g
//! or m/s^2) into a sink that puts the axes in the output order, and the sink feeds
//! chunks of samples straight into the firmware's `ActivityCounter`, keeping only the
//! counts and the filled-sample tally of each epoch. The result is a [`CountsRun`],
//! which `vestib counts` writes and the study pipeline turns into epochs
//! ([`CountsRun::to_epochs`]). Memory does not grow with the recording (BENCHMARKS.md,
//! "Counts in bounded memory"): a CSV's first 8 MiB settle its layout, unit and rate
//! (and are checked against the unit), the rest is parsed a MiB at a time. vestib's own
//! CSV recordings (session-length) are read whole.
//!
//! The whole-file route, [`read_raw`] -> [`counts`], collects the same stream into a
//! [`RawForCounts`]; tests check that both give the same counts.

use crate::recording::{self, ReadError, ReadOptions};
use crate::study::devices::{self, cwa::CwaError, DeviceFileError, EpochRecording, RawSink};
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

/// What a raw file says about its samples, known once they have been streamed.
#[derive(Clone, Debug)]
pub struct RawInfo {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Start on the device's clock, s since 1970 (local time as the device keeps it).
    pub start_s: f64,
    /// Names of the three output axes (`y`, `x`, `z` for ActiGraph files).
    pub axis_names: [String; 3],
    /// The device's time zone as its file states it.
    pub timezone: Option<String>,
    /// What the reader got past, each naming the file.
    pub warnings: Vec<String>,
}

/// Reads a raw file for counting, whole. ActiGraph files give ActiLife's axis order
/// (Axis1 = Y, Axis2 = X, Axis3 = Z); other files keep their column order unless
/// `axis_order` says otherwise. [`stream_raw`], collected.
pub fn read_raw(
    path: &Path,
    axis_order: Option<AxisOrder>,
    read: &ReadOptions,
) -> Result<RawForCounts, CountsError> {
    #[derive(Default)]
    struct Collect {
        samples_g: Vec<[f64; 3]>,
        filled: Vec<bool>,
    }
    impl RawSink for Collect {
        fn rate(&mut self, _rate_hz: f64) {}
        fn recorded(&mut self, acc_g: &[[f64; 3]]) {
            self.samples_g.extend_from_slice(acc_g);
            self.filled.resize(self.samples_g.len(), false);
        }
        fn filled(&mut self, acc_g: [f64; 3], n: usize) {
            self.samples_g.resize(self.samples_g.len() + n, acc_g);
            self.filled.resize(self.samples_g.len(), true);
        }
    }
    let mut all = Collect::default();
    let info = stream_raw(path, axis_order, read, &mut all)?;
    Ok(RawForCounts {
        rate_hz: info.rate_hz,
        start_s: info.start_s,
        samples_g: all.samples_g,
        axis_names: info.axis_names,
        timezone: info.timezone,
        filled: all.filled,
        warnings: info.warnings,
    })
}

/// Decodes a raw file into `sink`, its axes in the output order (ActiGraph files:
/// ActiLife's Axis1 = Y, Axis2 = X, Axis3 = Z; others their column order unless
/// `axis_order` says otherwise), a record, block or bounded run of rows at a time.
pub fn stream_raw(
    path: &Path,
    axis_order: Option<AxisOrder>,
    read: &ReadOptions,
    sink: &mut dyn RawSink,
) -> Result<RawInfo, CountsError> {
    stream_raw_sized(path, axis_order, read, sink, StreamSizes::default())
}

/// How a stream is cut: samples per call of the counter, and for text files the bytes
/// read whole at the start (layout, units, rate) and the bytes read at a time after
/// them. Any sizes give the same counts; tests use small ones to cut records, rows
/// and epochs.
#[derive(Clone, Copy, Debug)]
pub struct StreamSizes {
    /// Samples handed to the counter at a time.
    pub samples: usize,
    /// A text file's first bytes, read whole ([`recording::STREAM_HEAD_BYTES`]).
    pub head_bytes: usize,
    /// Text read at a time after them.
    pub chunk_bytes: usize,
}

impl Default for StreamSizes {
    fn default() -> Self {
        Self {
            samples: COUNT_CHUNK_SAMPLES,
            head_bytes: recording::STREAM_HEAD_BYTES,
            chunk_bytes: CSV_CHUNK_BYTES,
        }
    }
}

fn stream_raw_sized(
    path: &Path,
    axis_order: Option<AxisOrder>,
    read: &ReadOptions,
    sink: &mut dyn RawSink,
    sizes: StreamSizes,
) -> Result<RawInfo, CountsError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let kind = match ext.as_str() {
        "cwa" => RawKind::Cwa,
        "gt3x" => RawKind::Gt3x,
        "agd" => {
            return Err(CountsError::EpochExport {
                path: path.to_path_buf(),
            })
        }
        _ => match actilife_export(path) {
            Some(ActiLifeExport::Raw) => RawKind::ActiLifeRaw,
            Some(ActiLifeExport::Epochs) => {
                return Err(CountsError::EpochExport {
                    path: path.to_path_buf(),
                })
            }
            None => RawKind::Csv,
        },
    };
    let default_order = match kind {
        RawKind::Gt3x | RawKind::ActiLifeRaw => AxisOrder::ACTILIFE,
        RawKind::Cwa | RawKind::Csv => AxisOrder::XYZ,
    };
    let order = axis_order.unwrap_or(default_order);
    let mut sink = InOrder {
        order,
        sink,
        buf: Vec::new(),
    };
    let mut info = match kind {
        RawKind::Cwa => stream_cwa(path, &mut sink)?,
        RawKind::Gt3x => stream_gt3x(path, &mut sink)?,
        RawKind::ActiLifeRaw => stream_actilife_raw(path, read, &mut sink, sizes)?,
        RawKind::Csv => stream_raw_csv(path, read, &mut sink, sizes)?,
    };
    info.axis_names = order.names().map(String::from);
    Ok(info)
}

/// The raw file kinds counted.
#[derive(Clone, Copy)]
enum RawKind {
    Cwa,
    Gt3x,
    ActiLifeRaw,
    Csv,
}

/// A sink that puts each sample's axes in the output order, then passes it on.
struct InOrder<'s> {
    order: AxisOrder,
    sink: &'s mut dyn RawSink,
    buf: Vec<[f64; 3]>,
}

impl RawSink for InOrder<'_> {
    fn rate(&mut self, rate_hz: f64) {
        self.sink.rate(rate_hz);
    }
    fn recorded(&mut self, acc_g: &[[f64; 3]]) {
        self.buf.clear();
        self.buf.extend(acc_g.iter().map(|v| self.order.apply(*v)));
        self.sink.recorded(&self.buf);
    }
    fn filled(&mut self, acc_g: [f64; 3], n: usize) {
        self.sink.filled(self.order.apply(acc_g), n);
    }
}

/// Axivity AX3/AX6: X, Y, Z in g; no ActiGraph axis naming.
fn stream_cwa(path: &Path, sink: &mut dyn RawSink) -> Result<RawInfo, CountsError> {
    let m = devices::cwa::stream_cwa(path, sink)?;
    Ok(RawInfo {
        rate_hz: m.sample_rate_hz,
        start_s: m.start_unix_s,
        axis_names: AxisOrder::XYZ.names().map(String::from),
        timezone: None,
        warnings: named(path, m.warnings),
    })
}

fn stream_gt3x(path: &Path, sink: &mut dyn RawSink) -> Result<RawInfo, CountsError> {
    let m = devices::stream_gt3x(path, sink)?;
    Ok(RawInfo {
        rate_hz: m.sample_rate_hz,
        start_s: m.start_unix_s,
        axis_names: AxisOrder::XYZ.names().map(String::from),
        timezone: m.timezone,
        warnings: named(path, m.warnings),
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

/// Text read at a time from the rest of a long CSV, bytes.
const CSV_CHUNK_BYTES: usize = 1 << 20;

/// Rows handed to the sink at a time by the CSV readers.
const CSV_ROWS_PER_CALL: usize = 4096;

/// An ActiLife RAW CSV export: its header's start, rate and serial; X, Y, Z in g; its
/// first bytes read whole, the rows after them streamed.
fn stream_actilife_raw(
    path: &Path,
    read: &ReadOptions,
    sink: &mut dyn RawSink,
    sizes: StreamSizes,
) -> Result<RawInfo, CountsError> {
    let r = devices::actilife_raw::stream_actilife_raw(
        path,
        read.delimited.rate_hz,
        sizes.head_bytes,
        sizes.chunk_bytes,
        sink,
    )?;
    Ok(RawInfo {
        rate_hz: r.sample_rate_hz,
        start_s: r.start_unix_s,
        axis_names: AxisOrder::XYZ.names().map(String::from),
        timezone: None,
        warnings: named(path, r.warnings),
    })
}

/// Any other delimited raw file, in g or m/s^2: its first
/// [`recording::STREAM_HEAD_BYTES`] read as a whole file is (layout, unit, rate, the
/// unit check on its still windows), the rows after them streamed.
fn stream_raw_csv(
    path: &Path,
    read: &ReadOptions,
    sink: &mut dyn RawSink,
    sizes: StreamSizes,
) -> Result<RawInfo, CountsError> {
    let (head_bytes, chunk_bytes) = (sizes.head_bytes, sizes.chunk_bytes);
    let recording::RecordingStream { mut head, rest } =
        recording::open_stream(path, read, head_bytes)?;
    let unit = read.delimited.acc_unit.or(head.meta.acc_unit);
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
    let unit_warnings =
        crate::motion::calibration::check_units(&head, &cal, declared, read.force_unit)
            .map_err(|source| CountsError::Units { source })?;
    let rate_hz = head
        .meta
        .rate_hz
        .or_else(|| recording::median_step_s(&head.t_s).map(|h| 1.0 / h))
        .ok_or_else(|| CountsError::NoRate {
            path: path.to_path_buf(),
        })?;
    sink.rate(rate_hz);
    let mut rows = Vec::with_capacity(CSV_ROWS_PER_CALL);
    let mut pass = |part: &[[f64; 3]]| {
        for p in part.chunks(CSV_ROWS_PER_CALL) {
            rows.clear();
            rows.extend(p.iter().map(|v| v.map(|c| c * scale)));
            sink.recorded(&rows);
        }
    };
    pass(&head.acc);
    let start_s = head.t_s.first().copied().unwrap_or(0.0);
    head.acc = Vec::new();
    if let Some(rest) = rest {
        let skipped = rest.for_each(path, chunk_bytes, &mut pass)?;
        head.skipped.extend(skipped);
    }
    let mut warnings = head.warnings();
    warnings.extend(unit_warnings);
    Ok(RawInfo {
        rate_hz,
        start_s,
        axis_names: AxisOrder::XYZ.names().map(String::from),
        timezone: None,
        warnings,
    })
}

/// Counts of every complete epoch (the incomplete last one is dropped, as agcounts and
/// ActiLife do).
pub fn counts(raw: &RawForCounts, epoch_s: u16) -> Result<Vec<[u32; 3]>, CounterError> {
    let mut counter = new_counter(raw.rate_hz, epoch_s)?;
    let mut out = Vec::new();
    counter.push_slice(&raw.samples_g, |e| out.push(e.counts));
    // The 32-128 Hz resampler still holds 0.5 s, which may complete a last epoch.
    out.extend(counter.finish().map(|e| e.counts));
    Ok(out)
}

/// The firmware's counter for `rate_hz` and `epoch_s`, if it takes them.
fn new_counter(rate_hz: f64, epoch_s: u16) -> Result<ActivityCounter, CounterError> {
    let rate = rate_hz.round();
    if (rate_hz - rate).abs() > 1e-6 || !(1.0..=u16::MAX as f64).contains(&rate) {
        return Err(CounterError::FractionalRate { rate_hz });
    }
    let params = CountsParams {
        sample_rate_hz: rate as u16,
        epoch_s,
    };
    Ok(ActivityCounter::new(params)?)
}

/// Samples given to the counter at a time by [`count_file`] (96 KiB of samples).
pub const COUNT_CHUNK_SAMPLES: usize = 4096;

/// The counting end of the stream: samples in chunks of `chunk` into the firmware's
/// counter, keeping each complete epoch's counts and each epoch's filled samples.
struct EpochCounter {
    epoch_s: u16,
    chunk: usize,
    /// Made when the reader gives the rate; its error waits for [`Self::finish`].
    counter: Option<Result<ActivityCounter, CounterError>>,
    /// Raw samples per epoch.
    per_epoch: usize,
    buf: Vec<[f64; 3]>,
    epochs: Vec<[u32; 3]>,
    /// Filled samples per epoch, the incomplete last one included.
    filled: Vec<u32>,
    samples: usize,
    filled_total: usize,
}

impl EpochCounter {
    fn new(epoch_s: u16, chunk: usize) -> Self {
        let chunk = chunk.max(1);
        Self {
            epoch_s,
            chunk,
            counter: None,
            per_epoch: 1,
            buf: Vec::with_capacity(chunk),
            epochs: Vec::new(),
            filled: Vec::new(),
            samples: 0,
            filled_total: 0,
        }
    }

    /// Counts the staged samples.
    fn flush(&mut self) {
        if let Some(Ok(counter)) = &mut self.counter {
            let epochs = &mut self.epochs;
            counter.push_slice(&self.buf, |e| epochs.push(e.counts));
        }
        self.buf.clear();
    }

    /// Stages `n` samples, `next` giving each, counting every full chunk.
    fn stage(&mut self, n: usize, mut next: impl FnMut(usize) -> [f64; 3]) {
        let mut i = 0;
        while i < n {
            let take = (self.chunk - self.buf.len()).min(n - i);
            self.buf.extend((i..i + take).map(&mut next));
            i += take;
            if self.buf.len() == self.chunk {
                self.flush();
            }
        }
        self.samples += n;
    }

    /// The last chunk and what the resampler still holds; the epochs, or why the
    /// samples could not be counted. `rate_hz` is the reader's, for a file that gave
    /// no samples (and so no rate) on the way.
    fn finish(mut self, rate_hz: f64) -> Result<Self, CounterError> {
        self.flush();
        let mut counter = match self.counter.take() {
            Some(counter) => counter?,
            None => new_counter(rate_hz, self.epoch_s)?,
        };
        // The 32-128 Hz resampler still holds 0.5 s, which may complete a last epoch.
        self.epochs.extend(counter.finish().map(|e| e.counts));
        Ok(self)
    }
}

impl RawSink for EpochCounter {
    fn rate(&mut self, rate_hz: f64) {
        let counter = new_counter(rate_hz, self.epoch_s);
        if counter.is_ok() {
            self.per_epoch = ((rate_hz * f64::from(self.epoch_s)).round() as usize).max(1);
        }
        self.counter = Some(counter);
    }
    fn recorded(&mut self, acc_g: &[[f64; 3]]) {
        self.stage(acc_g.len(), |i| acc_g[i]);
    }
    fn filled(&mut self, acc_g: [f64; 3], n: usize) {
        // The run's samples in each epoch it covers.
        let (mut at, end) = (self.samples, self.samples + n);
        while at < end {
            let epoch = at / self.per_epoch;
            let upto = ((epoch + 1) * self.per_epoch).min(end);
            if self.filled.len() <= epoch {
                self.filled.resize(epoch + 1, 0);
            }
            self.filled[epoch] += (upto - at) as u32;
            at = upto;
        }
        self.filled_total += n;
        self.stage(n, |_| acc_g);
    }
}

/// A raw file and its counts (not its samples: counting streams).
#[derive(Clone, Debug)]
pub struct CountsRun {
    /// The file.
    pub path: PathBuf,
    /// Sample rate, start, axis names, time zone and warnings of the file.
    pub info: RawInfo,
    /// Raw samples counted, filled ones included.
    pub samples: usize,
    /// Epoch length, s.
    pub epoch_s: u16,
    /// Counts of axes 1, 2, 3 per complete epoch.
    pub epochs: Vec<[u32; 3]>,
    /// Raw samples the reader filled in, per epoch (the incomplete last one too; no
    /// entry for an epoch without any).
    filled_per_epoch: Vec<u32>,
    /// Raw samples the reader filled in, in all.
    filled_total: usize,
}

/// The counting pipeline: stream the file, its axes reordered, into the counter.
pub fn count_file(path: &Path, settings: &CountsSettings) -> Result<CountsRun, CountsError> {
    count_file_sized(path, settings, StreamSizes::default())
}

/// [`count_file`] with the stream cut as `sizes` says (any cut gives the same counts;
/// tests use small ones to cut records, rows and epochs).
pub fn count_file_sized(
    path: &Path,
    settings: &CountsSettings,
    sizes: StreamSizes,
) -> Result<CountsRun, CountsError> {
    let mut counter = EpochCounter::new(settings.epoch_s, sizes.samples);
    let info = stream_raw_sized(
        path,
        settings.axis_order,
        &settings.read,
        &mut counter,
        sizes,
    )?;
    let counted = counter
        .finish(info.rate_hz)
        .map_err(|source| CountsError::Counter {
            path: path.to_path_buf(),
            source,
        })?;
    Ok(CountsRun {
        path: path.to_path_buf(),
        info,
        samples: counted.samples,
        epoch_s: settings.epoch_s,
        epochs: counted.epochs,
        filled_per_epoch: counted.filled,
        filled_total: counted.filled_total,
    })
}

impl CountsRun {
    /// Device-clock start of epoch `i`, s since 1970.
    pub fn epoch_start_s(&self, i: usize) -> f64 {
        self.info.start_s + i as f64 * f64::from(self.epoch_s)
    }

    /// Raw samples of epoch `i` that the reader filled in.
    pub fn filled_in_epoch(&self, i: usize) -> u32 {
        self.filled_per_epoch.get(i).copied().unwrap_or(0)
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
        self.filled_total
    }

    /// The counts as an epoch recording, as if read back from `vestib counts` output
    /// (the reader's warnings stay in `info.warnings`).
    pub fn to_epochs(&self) -> EpochRecording {
        let n = self.epochs.len();
        EpochRecording {
            epoch_s: u32::from(self.epoch_s),
            start_unix_s: self.info.start_s,
            timezone: self.info.timezone.clone(),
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

    use crate::testdata::raw_files::{
        activity_signal, cwa_block, cwa_header, cwa_timestamp, gt3x_activity2, gt3x_record,
        write_gt3x,
    };

    /// Counts, epoch times, filled tallies, rate, start, axes and warnings of the
    /// streaming path, for chunks of 1, 7 and 4096 samples (cutting records, blocks and
    /// epochs), equal those of the whole-file path (`read_raw` -> `counts`, the filled
    /// flags of every sample summed per epoch).
    fn assert_stream_equals_whole(path: &Path, epoch_s: u16) -> RawForCounts {
        let settings = CountsSettings {
            epoch_s,
            axis_order: None,
            read: ReadOptions::default(),
        };
        let raw = read_raw(path, None, &settings.read).unwrap();
        let whole = counts(&raw, epoch_s).unwrap();
        assert!(whole.len() >= 3, "{} epochs", whole.len());
        assert!(whole.iter().any(|c| c.iter().any(|v| *v > 0)), "{whole:?}");
        let per_epoch = (raw.rate_hz * f64::from(epoch_s)).round() as usize;
        // Text files: also read whole only to 2 KiB, then 7 bytes (less than a row)
        // or 1 KiB at a time, so rows and the head's end fall anywhere.
        let sizes = [(1, 8 << 20, 1 << 20), (7, 2048, 7), (4096, 2048, 1024)];
        for (chunk, head_bytes, chunk_bytes) in sizes {
            let sizes = StreamSizes {
                samples: chunk,
                head_bytes,
                chunk_bytes,
            };
            let run = count_file_sized(path, &settings, sizes).unwrap();
            assert_eq!(run.epochs, whole, "chunk {chunk}");
            assert_eq!(run.samples, raw.samples_g.len(), "chunk {chunk}");
            // A CSV's rate is the median step of its head's times: the same rate
            // to rounding (the counter takes it as a whole number of Hz).
            assert!(
                (run.info.rate_hz - raw.rate_hz).abs() < 1e-9 * raw.rate_hz,
                "{} vs {}",
                run.info.rate_hz,
                raw.rate_hz
            );
            assert_eq!(run.info.start_s, raw.start_s);
            assert_eq!(run.info.axis_names, raw.axis_names);
            assert_eq!(run.info.timezone, raw.timezone);
            assert_eq!(run.info.warnings, raw.warnings);
            let n_filled = raw.filled.iter().filter(|f| **f).count();
            assert_eq!(run.filled_samples(), n_filled, "chunk {chunk}");
            let epochs = run.to_epochs();
            for i in 0..whole.len() {
                assert_eq!(
                    epochs.timestamps_unix_s[i],
                    raw.start_s + (i * usize::from(epoch_s)) as f64
                );
                let span = i * per_epoch..((i + 1) * per_epoch).min(raw.filled.len());
                let want = raw.filled[span].iter().filter(|f| **f).count() as u32;
                assert_eq!(run.filled_in_epoch(i), want, "chunk {chunk}, epoch {i}");
            }
        }
        raw
    }

    #[test]
    fn gt3x_counts_stream_with_idle_sleep_and_a_bad_checksum_record() {
        let (rate, t0) = (30u32, 1_686_643_200u32);
        let second = |s: u32| -> Vec<u8> {
            let i0 = u64::from(s) * u64::from(rate);
            let v: Vec<[i16; 3]> = (0..u64::from(rate))
                .map(|k| activity_signal(i0 + k, rate))
                .map(|[x, y, z]| [x + (s as i16 % 7) * 40, y, z])
                .collect();
            gt3x_activity2(&v)
        };
        let mut log = Vec::new();
        for s in 0..40 {
            match s {
                // Idle sleep from second 4 to 8: no activity records.
                4 => log.extend(gt3x_record(0x03, t0 + s, &[0x08], false)),
                5..=7 => {}
                8 => {
                    log.extend(gt3x_record(0x03, t0 + s, &[0x09], false));
                    log.extend(gt3x_record(0x1A, t0 + s, &second(s), false));
                }
                // Second 10's record is damaged: skipped, then filled.
                10 => log.extend(gt3x_record(0x1A, t0 + s, &second(s), true)),
                _ => log.extend(gt3x_record(0x1A, t0 + s, &second(s), false)),
            }
        }
        let ticks = (i64::from(t0) + devices::DOTNET_EPOCH_TO_UNIX_S) * 10_000_000;
        let info = format!("Sample Rate: {rate}\nStart Date: {ticks}\nAcceleration Scale: 256.0\nTimeZone: 02:00:00\n");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sleep.gt3x");
        write_gt3x(std::fs::File::create(&path).unwrap(), &info, |w| {
            std::io::Write::write_all(w, &log)
        })
        .unwrap();
        let raw = assert_stream_equals_whole(&path, 5);
        // Known from the layout: 40 s, of them 4 s asleep (4-7) and 1 s skipped, filled.
        assert_eq!(raw.samples_g.len(), 40 * 30);
        assert_eq!(raw.filled.iter().filter(|f| **f).count(), 5 * 30);
        assert_eq!(raw.start_s, f64::from(t0));
        assert_eq!(raw.axis_names, ["y", "x", "z"]);
        assert!(
            raw.warnings
                .iter()
                .any(|w| w.contains("bad checksum in log.bin")),
            "{:?}",
            raw.warnings
        );
        assert!(
            raw.warnings
                .iter()
                .any(|w| w.contains("filled 2 gap(s) (150 samples)")),
            "{:?}",
            raw.warnings
        );
    }

    #[test]
    fn cwa_counts_stream_across_a_gap_and_a_bad_block() {
        let code = 0x4A; // 100 Hz
        let mut bytes = cwa_header(code);
        for seq in 0..90u32 {
            if (30..35).contains(&seq) {
                continue; // 4 s missing: a gap, filled
            }
            let i = u64::from(seq) * 80;
            let v: Vec<[i16; 3]> = (i..i + 80)
                .map(|k| activity_signal(k + 3 * 60 * 100, 100)) // minute 3: active
                .collect();
            let whole = i.div_ceil(100);
            let offset = (whole * 100 - i) as i16;
            let ts = cwa_timestamp(2023, 6, 13, 8, (whole / 60) as u32, (whole % 60) as u32);
            let mut blk = cwa_block(seq, ts, offset, code, &v);
            if seq == 60 {
                blk[100] ^= 0x11; // bad checksum: skipped
            }
            bytes.extend_from_slice(&blk);
        }
        bytes.extend_from_slice(&[0u8; 100]); // a partial block at the end
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("gap.cwa");
        std::fs::write(&path, &bytes).unwrap();
        let raw = assert_stream_equals_whole(&path, 5);
        assert_eq!(raw.samples_g.len(), 90 * 80);
        assert_eq!(raw.filled.iter().filter(|f| **f).count(), 6 * 80);
        assert_eq!(raw.start_s, 1_686_643_200.0);
        for w in ["bad checksum", "partial block", "gap before block"] {
            assert!(
                raw.warnings.iter().any(|x| x.contains(w)),
                "{w}: {:?}",
                raw.warnings
            );
        }
    }

    #[test]
    fn actilife_raw_and_generic_csv_counts_stream() {
        let dir = tempfile::tempdir().unwrap();
        let mut text = String::from(
            "------------ Data File Created By ActiGraph GT3X+ ActiLife v6.13.4 Firmware v1.7.2 date format M/d/yyyy at 30 Hz  Filter Normal -----------\r\n\
             Serial Number: CLE2B21130054\r\nStart Time 08:00:00\r\nStart Date 6/13/2023\r\nEpoch Period (hh:mm:ss) 00:00:00\r\n\
             Download Time 10:00:00\r\nDownload Date 6/13/2023\r\nCurrent Memory Address: 0\r\n\
             Current Battery Voltage: 4.1     Mode = 12\r\n--------------------------------------------------\r\n\
             Accelerometer X,Accelerometer Y,Accelerometer Z\r\n",
        );
        let mut generic = String::from("t_ms,acc_x_g,acc_y_g,acc_z_g\n");
        for i in 0..1800u64 {
            // Minute 3 of the signal: active (its first minute is still).
            let [x, y, z] = activity_signal(i + 3 * 60 * 30, 30).map(|v| f64::from(v) / 256.0);
            text += &format!("{x:.4},{y:.4},{z:.4}\r\n");
            // At 100 Hz, still for the last 6 s, so the unit check finds 1 g at rest.
            let (x, y, z) = if i >= 1200 {
                (0.0, 0.0, 1.0)
            } else {
                (x, y, z)
            };
            generic += &format!("{},{x:.4},{y:.4},{z:.4}\n", i * 10);
        }
        let p = dir.path().join("raw.csv");
        std::fs::write(&p, text).unwrap();
        let raw = assert_stream_equals_whole(&p, 5);
        assert_eq!((raw.rate_hz, raw.samples_g.len()), (30.0, 1800));
        let p = dir.path().join("generic.csv");
        std::fs::write(&p, generic).unwrap();
        let raw = assert_stream_equals_whole(&p, 5);
        assert_eq!(raw.samples_g.len(), 1800);
        assert!((raw.rate_hz - 100.0).abs() < 1e-9, "{}", raw.rate_hz);
    }

    /// A bad row after a streamed file's head stops it with the whole-file reader's
    /// error (same line, same words); a last row cut short is skipped with its warning.
    #[test]
    fn streamed_csv_rows_fail_and_skip_as_the_whole_file_does() {
        let dir = tempfile::tempdir().unwrap();
        let mut text = String::from("t_s,acc_x_g,acc_y_g,acc_z_g\n");
        for i in 0..3000 {
            let cell = if i == 2500 {
                "x1".to_string()
            } else {
                "0.0".into()
            };
            text += &format!("{},{cell},0.0,1.0\n", i as f64 / 100.0);
        }
        let bad = dir.path().join("bad.csv");
        std::fs::write(&bad, &text).unwrap();
        let settings = CountsSettings {
            epoch_s: 5,
            axis_order: None,
            read: ReadOptions::default(),
        };
        let whole = read_raw(&bad, None, &settings.read)
            .unwrap_err()
            .to_string();
        let sizes = StreamSizes {
            samples: 7,
            head_bytes: 4096,
            chunk_bytes: 100,
        };
        let streamed = count_file_sized(&bad, &settings, sizes)
            .unwrap_err()
            .to_string();
        assert_eq!(streamed, whole);
        assert!(whole.contains("line 2502"), "{whole}");
        // Cut short: the last row lacks its last field and its line end.
        let cut = text.replace("x1", "0.0") + "30.0,0.0,0.0";
        let p = dir.path().join("cut.csv");
        std::fs::write(&p, cut).unwrap();
        let raw = read_raw(&p, None, &settings.read).unwrap();
        let run = count_file_sized(&p, &settings, sizes).unwrap();
        assert_eq!(run.info.warnings, raw.warnings);
        assert!(
            raw.warnings.iter().any(|w| w.contains("skipped")),
            "{:?}",
            raw.warnings
        );
        assert_eq!(run.samples, 3000);
    }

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
