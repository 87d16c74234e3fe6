//! Axivity AX3 / AX6 `.cwa` raw-file reader (the UK Biobank accelerometer).
//!
//! [`read_cwa`] turns a `.cwa` file into a [`CwaRecording`]: one uniform stream of
//! acceleration in g (and angular rate in deg/s for AX6), shaped like
//! [`super::RawRecording`], so it can go into the same ActiGraph-style counts
//! code. It collects [`stream_cwa`], the decoder, which reads the 512-byte blocks in
//! order through a buffered reader and hands each block's samples (and each filled
//! gap, as one run) to a [`RawSink`], keeping nothing of the recording.
//!
//! # Format, as implemented (OpenMovement `cwa.h`, `cwa-convert` / `omconvert`)
//!
//! All fields little-endian. The file is a sequence of 512-byte blocks.
//!
//! **Header ("MD", 0x444D)** at offset 0. `packetLength` (@2) is 1020 for current
//! firmware, so the header is `packetLength + 4 = 1024` bytes = blocks 0 and 1,
//! and data starts at block 2. The reader uses `ceil((packetLength + 4) / 512)`
//! and falls back to 2 (with a warning) when that is outside 1..=8.
//! Fields used: `hardwareType` @4 (u8; 0x64 = AX6, else AX3), `deviceId` @5 (u16),
//! `sessionId` @7 (u32), `upperDeviceId` @11 (u16, 0xFFFF read as 0),
//! `sensorConfig` @35 (u8, AX6: low nibble n gives gyro range 8000 >> n deg/s;
//! 0x00 / 0xFF = accel only), `samplingRate` @36 (rate code, below).
//!
//! **Data block ("AX", 0x5841)**, `packetLength` @2 = 508:
//! `deviceFractional` @4 (u16; top bit set: low 15 bits are a fraction of a
//! second, used as a 16-bit fraction `(v & 0x7FFF) << 1` / 65536), `sessionId` @6,
//! `sequenceId` @10, `timestamp` @14 (packed `YYYYYYMM MMDDDDDh hhhhmmmm mmssssss`,
//! year - 2000), `lightScale` @18 (top 3 bits n: unpacked accel unit is
//! 1 / 2^(8+n) g; bits 10..12: gyro range 8000 >> m deg/s, used only when the
//! header gives none), `temperature` @20, `events` @22, `battery` @23,
//! `sampleRate` @24 (rate code), `numAxesBPS` @25 (high nibble axes 3 / 6 / 9,
//! low nibble 0 = packed, 2 = unpacked int16), `timestampOffset` @26 (i16),
//! `sampleCount` @28 (u16), samples @30..510, `checksum` @510: the 256 u16 words
//! of the block sum to 0 (mod 2^16).
//!
//! **Rate code**: frequency `3200 / (1 << (15 - (code & 15)))` Hz, range
//! `16 >> (code >> 6)` g (100 Hz = code 10; 0x4A = 100 Hz +/-8 g).
//!
//! **Samples**: unpacked 3-axis: `x, y, z` int16 times the accel unit. Packed
//! (AX3 only, 4 bytes/sample): u32 `eezzzzzz zzzzyyyy yyyyyyxx xxxxxxxx`, each
//! axis a signed 10-bit value shifted left by the 2-bit exponent e, then / 256 g.
//! AX6 6-axis unpacked: `gx, gy, gz, ax, ay, az`; gyro deg/s = raw * range / 32768
//! (the omconvert convention), accel as unpacked above.
//!
//! **Timing**: with `T` = block timestamp (+ fraction when present), the
//! firmware's backwards-compatibility shim is undone as in OpenMovement's readers:
//! `timestampOffset += (fraction16 * (int)freq) >> 16`; the time of the block's
//! first sample is `T - timestampOffset / freq`. The timestamp is the device's
//! local clock, reported as if it were UTC (no time-zone conversion).
//!
//! # Policy
//!
//! * Header must be present and valid, else [`CwaError::Format`] (block 0).
//! * A block whose checksum fails is skipped; one counted warning summarises all.
//! * Blocks that are not "AX" (erased 0xFF / 0x00 space, other packet types),
//!   blocks with an unsupported layout (old rate-code-0 format, 9-axis
//!   magnetometer, impossible sample count) or a rate / axis layout different
//!   from the first data block are skipped with counted warnings.
//! * A trailing partial block (file length not a multiple of 512) is dropped with
//!   a warning.
//! * Samples of the kept blocks are concatenated into one stream at the first
//!   data block's rate (the header rate is only checked against it). Gaps
//!   (timestamp jumps of more than 1 s + 2 samples from where the previous block
//!   should have ended, or sequence-id jumps) are reported in warnings; a forward
//!   gap (up to [`crate::limits::GAP_FILL_S`] and `GAP_FILL_SAMPLES`) is filled with the
//!   last sample and flagged in `filled`, so that sample `i` is at
//!   `start_unix_s + i / rate` throughout (up to the device's clock drift; no
//!   resampling). A longer forward jump ends the reading there, with a warning,
//!   keeping the samples before it.
//! * No data blocks at all is an error.

use super::{Collected, RawSink};

use crate::limits::{GAP_FILL_S, GAP_FILL_SAMPLES};
use std::fmt::Write as _;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

/// Block size of a `.cwa` file.
pub const BLOCK_LEN: usize = 512;

/// A decoded `.cwa` file: one uniform sample stream.
#[derive(Debug, Clone, PartialEq)]
pub struct CwaRecording {
    /// Sample rate of the data blocks (the first kept block's rate code), Hz.
    pub sample_rate_hz: f64,
    /// Time of sample 0 (first kept data block), device local clock as UTC-like
    /// Unix seconds. Sample `i` is at `start_unix_s + i / sample_rate_hz` (forward
    /// gaps are filled).
    pub start_unix_s: f64,
    /// Header device id (`deviceId | upperDeviceId << 16`).
    pub device_id: Option<u32>,
    /// Header session id.
    pub session_id: Option<u32>,
    /// Acceleration, g, X, Y, Z as stored by the device.
    pub acc_g: Vec<[f32; 3]>,
    /// Angular rate, deg/s, X, Y, Z (AX6 6-axis files only), same length as `acc_g`.
    pub gyro_dps: Option<Vec<[f32; 3]>>,
    /// Per sample: filled in by the reader over a gap between blocks (the last sample
    /// repeated, as ActiGraph idle-sleep gaps are), not recorded. Same length as
    /// `acc_g`.
    pub filled: Vec<bool>,
    /// Problems the reader got past: bad checksums, truncation, gaps, skipped blocks.
    pub warnings: Vec<String>,
}

/// Why a `.cwa` file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CwaError {
    #[error("{}: cannot read file: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(
        "{}: 512-byte block {block} (byte offset {}): expected {expected}, found {found}; hint: {hint}",
        path.display(), block * BLOCK_LEN as u64
    )]
    Format {
        path: PathBuf,
        block: u64,
        expected: String,
        found: String,
        hint: String,
    },
}

/// Rate code to (frequency Hz, range +/- g).
pub fn decode_rate_code(code: u8) -> (f64, u32) {
    let freq = 3200.0 / f64::from(1u32 << (15 - u32::from(code & 0x0f)));
    let range = 16u32 >> (code >> 6);
    (freq, range)
}

/// Packed CWA timestamp to Unix seconds (clock taken as UTC). `None` for 0 and for a
/// date that does not exist (a damaged block).
pub fn decode_timestamp(v: u32) -> Option<i64> {
    if v == 0 {
        return None;
    }
    let year = 2000 + i64::from(v >> 26);
    let month = i64::from((v >> 22) & 0x0f);
    let day = i64::from((v >> 17) & 0x1f);
    let hour = i64::from((v >> 12) & 0x1f);
    let min = i64::from((v >> 6) & 0x3f);
    let sec = i64::from(v & 0x3f);
    let days = crate::clock::days_since_1970(year, month, day)?;
    Some(days * 86400 + hour * 3600 + min * 60 + sec)
}

fn u16_at(b: &[u8], o: usize) -> u16 {
    u16::from_le_bytes([b[o], b[o + 1]])
}
fn i16_at(b: &[u8], o: usize) -> i16 {
    i16::from_le_bytes([b[o], b[o + 1]])
}
fn u32_at(b: &[u8], o: usize) -> u32 {
    u32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]])
}

/// True when the 256 little-endian u16 words of `block` sum to 0 mod 2^16.
pub fn checksum_ok(block: &[u8]) -> bool {
    block.chunks_exact(2).fold(0u16, |s, w| {
        s.wrapping_add(u16::from_le_bytes([w[0], w[1]]))
    }) == 0
}

/// What a `.cwa` file says about its samples, returned by [`stream_cwa`] after the
/// last one.
#[derive(Debug, Clone, PartialEq)]
pub struct CwaMeta {
    /// Sample rate of the data blocks, Hz (as [`CwaRecording::sample_rate_hz`]).
    pub sample_rate_hz: f64,
    /// Time of sample 0 (as [`CwaRecording::start_unix_s`]).
    pub start_unix_s: f64,
    /// Header device id.
    pub device_id: u32,
    /// Header session id.
    pub session_id: u32,
    /// Axes of the data blocks: 3 (AX3, AX6 accelerometer only) or 6 (AX6 with gyro).
    pub axes: u8,
    /// Samples given to the sink, filled ones included.
    pub samples: usize,
    /// Of them, samples filled in over gaps.
    pub filled_samples: usize,
    /// Problems the reader got past.
    pub warnings: Vec<String>,
}

/// Read and decode a `.cwa` file. See the module docs for the format and policy.
/// [`stream_cwa`], collected.
pub fn read_cwa(path: &Path) -> Result<CwaRecording, CwaError> {
    let mut all = Collected::default();
    let m = stream_cwa(path, &mut all)?;
    Ok(collected(m, all))
}

/// Decodes a `.cwa` file into `sink`, block by block from a buffered reader: the
/// same checks and warnings as [`read_cwa`], in the memory of one block.
pub fn stream_cwa<S: RawSink + ?Sized>(path: &Path, sink: &mut S) -> Result<CwaMeta, CwaError> {
    let io_err = |source| CwaError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io_err)?;
    let len = file.metadata().map_err(io_err)?.len();
    decode_blocks(path, BufReader::with_capacity(1 << 16, file), len, sink)
}

fn collected(m: CwaMeta, all: Collected) -> CwaRecording {
    CwaRecording {
        sample_rate_hz: m.sample_rate_hz,
        start_unix_s: m.start_unix_s,
        device_id: Some(m.device_id),
        session_id: Some(m.session_id),
        acc_g: all.acc_g,
        gyro_dps: (m.axes == 6).then_some(all.gyro_dps),
        filled: all.filled,
        warnings: m.warnings,
    }
}

#[derive(Default)]
struct Skips {
    count: usize,
    first: Option<usize>,
}
impl Skips {
    fn add(&mut self, block: usize) {
        self.count += 1;
        self.first.get_or_insert(block);
    }
    fn warn(&self, what: &str, out: &mut Vec<String>) {
        if let Some(first) = self.first {
            out.push(format!(
                "skipped {} block(s) {what} (first at block {first})",
                self.count
            ));
        }
    }
}

/// Decode `.cwa` bytes; `path` is only used in messages.
pub fn decode_cwa(path: &Path, bytes: &[u8]) -> Result<CwaRecording, CwaError> {
    let mut all = Collected::default();
    let m = decode_blocks(path, bytes, bytes.len() as u64, &mut all)?;
    Ok(collected(m, all))
}

/// The header, then every data block in order through a `Decoder` into `sink`, then
/// the warnings of what was skipped. `len` is the file's length in bytes (for the
/// partial-block warning, given first as the whole-file reader did).
fn decode_blocks<R: Read, S: RawSink + ?Sized>(
    path: &Path,
    mut reader: R,
    len: u64,
    sink: &mut S,
) -> Result<CwaMeta, CwaError> {
    let io_err = |source| CwaError::Io {
        path: path.to_path_buf(),
        source,
    };
    let fmt_err = |block: usize, expected: &str, found: String, hint: &str| CwaError::Format {
        path: path.to_path_buf(),
        block: block as u64,
        expected: expected.to_string(),
        found,
        hint: hint.to_string(),
    };
    let mut warnings = Vec::new();
    let mut blk = [0u8; BLOCK_LEN];
    let got = super::read_full(&mut reader, &mut blk).map_err(io_err)?;
    let header = Header::parse(&blk[..got], &mut warnings)
        .map_err(|(expected, found, hint)| fmt_err(0, expected, found, hint))?;
    let n_full = usize::try_from(len / BLOCK_LEN as u64).unwrap_or(usize::MAX);
    if len % BLOCK_LEN as u64 != 0 {
        warnings.push(format!(
            "file ends with a partial block {} ({} of 512 bytes); dropped (truncated file)",
            n_full,
            len % BLOCK_LEN as u64
        ));
    }
    let mut d = Decoder::new(&header);
    // Blocks 1.. in order; a short read is the partial block (or a file that changed).
    for bi in 1.. {
        if super::read_full(&mut reader, &mut blk).map_err(io_err)? < BLOCK_LEN {
            break;
        }
        if bi >= header.first_data_block {
            d.block(bi, &blk, &mut warnings, sink);
            if d.stopped {
                break;
            }
        }
    }
    d.warn(&mut warnings);
    let Some((_, axes, _)) = d.layout else {
        return Err(fmt_err(
            header.first_data_block,
            "at least one valid \"AX\" data block",
            format!(
                "none in {} block(s) after the header ({} bad checksum, {} not AX, {} unsupported)",
                n_full.saturating_sub(header.first_data_block),
                d.bad_checksum.count,
                d.not_ax.count,
                d.unsupported.count
            ),
            "the device may not have recorded, or the file is truncated/corrupt",
        ));
    };
    Ok(CwaMeta {
        sample_rate_hz: d.rate_hz,
        start_unix_s: d.start_unix_s,
        device_id: header.device_id,
        session_id: header.session_id,
        axes,
        samples: d.samples,
        filled_samples: d.filled_samples,
        warnings,
    })
}

/// What the "MD" header says.
struct Header {
    first_data_block: usize,
    device_id: u32,
    session_id: u32,
    /// `samplingRate` code (0: not stated).
    rate_code: u8,
    /// AX6 gyro range from `sensorConfig`, deg/s.
    gyro_range: Option<f64>,
}

impl Header {
    /// The header block; an error is (expected, found, hint) of block 0.
    fn parse(
        bytes: &[u8],
        warnings: &mut Vec<String>,
    ) -> Result<Self, (&'static str, String, &'static str)> {
        if bytes.len() < BLOCK_LEN {
            return Err((
                "a 512-byte \"MD\" header block",
                format!("a {}-byte file", bytes.len()),
                "the file is empty or cut short; is it a complete .cwa download?",
            ));
        }
        let magic = u16_at(bytes, 0);
        if magic != 0x444D {
            return Err((
                "header packet \"MD\" (0x444D)",
                format!("0x{magic:04X}"),
                "not an Axivity .cwa file (or a .cwa converted to another format, e.g. .csv/.wav)",
            ));
        }
        let header_len = usize::from(u16_at(bytes, 2)) + 4;
        let mut first_data_block = header_len.div_ceil(BLOCK_LEN);
        if !(1..=8).contains(&first_data_block) {
            warnings.push(format!(
                "header packetLength {} is implausible; assuming data starts at block 2",
                header_len - 4
            ));
            first_data_block = 2;
        }
        let is_ax6 = bytes[4] == 0x64;
        let lower_id = u32::from(u16_at(bytes, 5));
        let upper_id = match u16_at(bytes, 11) {
            0xffff => 0,
            u => u32::from(u),
        };
        let sensor_config = bytes[35];
        let gyro_range = if is_ax6 && sensor_config != 0 && sensor_config != 0xff {
            Some(8000.0 / f64::from(1u32 << (sensor_config & 0x0f).min(15)))
        } else {
            None
        };
        Ok(Self {
            first_data_block,
            device_id: lower_id | (upper_id << 16),
            session_id: u32_at(bytes, 7),
            rate_code: bytes[36],
            gyro_range,
        })
    }
}

/// The fields of an "AX" data block that decoding needs.
struct DataBlock {
    dev_frac: u16,
    session: u32,
    seq: u32,
    ts: u32,
    light_scale: u16,
    rate_code: u8,
    ts_offset: i32,
    count: usize,
    axes: u8,
    packing: u8,
}

/// Why a block is not decoded.
enum Skip {
    NotAx,
    BadChecksum,
    Unsupported,
}

impl DataBlock {
    fn parse(blk: &[u8]) -> Result<Self, Skip> {
        if u16_at(blk, 0) != 0x5841 {
            return Err(Skip::NotAx);
        }
        if !checksum_ok(blk) {
            return Err(Skip::BadChecksum);
        }
        if u16_at(blk, 2) != 508 {
            return Err(Skip::Unsupported);
        }
        let axes_bps = blk[25];
        let (axes, packing) = (axes_bps >> 4, axes_bps & 0x0f);
        let bytes_per_sample = match (axes, packing) {
            (3, 0) => 4,
            (3, 2) => 6,
            (6, 2) => 12,
            _ => 0,
        };
        let count = usize::from(u16_at(blk, 28));
        let rate_code = blk[24];
        if rate_code == 0 || bytes_per_sample == 0 || count * bytes_per_sample > 480 {
            return Err(Skip::Unsupported);
        }
        Ok(Self {
            dev_frac: u16_at(blk, 4),
            session: u32_at(blk, 6),
            seq: u32_at(blk, 10),
            ts: u32_at(blk, 14),
            light_scale: u16_at(blk, 18),
            rate_code,
            ts_offset: i32::from(i16_at(blk, 26)),
            count,
            axes,
            packing,
        })
    }
}

/// The stream being decoded, block after block.
struct Decoder {
    session_id: u32,
    header_rate_code: u8,
    header_gyro_range: Option<f64>,
    bad_checksum: Skips,
    not_ax: Skips,
    unsupported: Skips,
    mismatched: Skips,
    other_session: Skips,
    no_timestamp: Skips,
    gaps: Vec<String>,
    n_gaps: usize,
    gap_total_s: f64,
    /// (rate code low nibble, axes, packing) of the first kept block.
    layout: Option<(u8, u8, u8)>,
    rate_hz: f64,
    start_unix_s: f64,
    /// Samples given to the sink so far, and of them filled in.
    samples: usize,
    filled_samples: usize,
    /// The last sample given, g (what a gap is filled with).
    last: Option<[f64; 3]>,
    /// One block's acceleration (g) and angular rate (deg/s), reused.
    acc: Vec<[f64; 3]>,
    gyro: Vec<[f64; 3]>,
    /// (t0, count, seq) of the previous kept block.
    prev: Option<(f64, usize, u32)>,
    gyro_default_used: bool,
    /// Set when a gap too long to fill ended the reading (the warning says where).
    stopped: bool,
}

impl Decoder {
    fn new(h: &Header) -> Self {
        Self {
            session_id: h.session_id,
            header_rate_code: h.rate_code,
            header_gyro_range: h.gyro_range,
            bad_checksum: Skips::default(),
            not_ax: Skips::default(),
            unsupported: Skips::default(),
            mismatched: Skips::default(),
            other_session: Skips::default(),
            no_timestamp: Skips::default(),
            gaps: Vec::new(),
            n_gaps: 0,
            gap_total_s: 0.0,
            layout: None,
            rate_hz: 0.0,
            start_unix_s: 0.0,
            samples: 0,
            filled_samples: 0,
            last: None,
            acc: Vec::with_capacity(120),
            gyro: Vec::with_capacity(40),
            prev: None,
            gyro_default_used: false,
            stopped: false,
        }
    }

    /// One 512-byte block: skipped (counted), or its samples given to the sink.
    fn block<S: RawSink + ?Sized>(
        &mut self,
        bi: usize,
        blk: &[u8],
        warnings: &mut Vec<String>,
        sink: &mut S,
    ) {
        let b = match DataBlock::parse(blk) {
            Ok(b) => b,
            Err(Skip::NotAx) => return self.not_ax.add(bi),
            Err(Skip::BadChecksum) => return self.bad_checksum.add(bi),
            Err(Skip::Unsupported) => return self.unsupported.add(bi),
        };
        let this_layout = (b.rate_code & 0x0f, b.axes, b.packing);
        match self.layout {
            None => {
                self.layout = Some(this_layout);
                self.rate_hz = decode_rate_code(b.rate_code).0;
                sink.rate(self.rate_hz);
                let hc = self.header_rate_code;
                if hc != 0 && (hc & 0x0f) != (b.rate_code & 0x0f) {
                    warnings.push(format!(
                        "header rate code 0x{hc:02X} ({} Hz) differs from data block {bi} (0x{:02X}, {} Hz); using the data blocks' rate",
                        decode_rate_code(hc).0,
                        b.rate_code,
                        self.rate_hz
                    ));
                }
            }
            Some(l) if l != this_layout => return self.mismatched.add(bi),
            Some(_) => {}
        }
        if b.session != 0 && b.session != self.session_id {
            self.other_session.add(bi);
        }
        self.timing(bi, &b, warnings, sink);
        if self.stopped {
            return;
        }
        self.unpack(&b, &blk[30..510]);
        if !self.acc.is_empty() {
            if b.axes == 6 {
                sink.recorded_gyro(&self.gyro);
            }
            sink.recorded(&self.acc);
            self.samples += self.acc.len();
            self.last = self.acc.last().copied();
        }
    }

    /// The block's first-sample time; a jump from where the previous block ended is a
    /// gap, forward gaps of up to [`GAP_FILL_S`] filled with the last sample; a
    /// longer one stops the reading (`self.stopped`, with a warning).
    fn timing<S: RawSink + ?Sized>(
        &mut self,
        bi: usize,
        b: &DataBlock,
        warnings: &mut Vec<String>,
        sink: &mut S,
    ) {
        let rate_hz = self.rate_hz;
        let mut ts_offset = b.ts_offset;
        let mut t = match decode_timestamp(b.ts) {
            Some(s) => s as f64,
            None => {
                self.no_timestamp.add(bi);
                // continue the stream's clock
                self.prev
                    .map(|(t0, c, _)| t0 + c as f64 / rate_hz)
                    .unwrap_or(0.0)
                    + f64::from(ts_offset) / rate_hz
            }
        };
        if b.dev_frac & 0x8000 != 0 {
            let frac16 = i64::from(b.dev_frac & 0x7fff) << 1;
            ts_offset += ((frac16 * rate_hz as i64) >> 16) as i32;
            t += frac16 as f64 / 65536.0;
        }
        let t0 = t - f64::from(ts_offset) / rate_hz;
        match self.prev {
            None => self.start_unix_s = t0,
            Some((pt0, pc, pseq)) => {
                let jump = t0 - (pt0 + pc as f64 / rate_hz);
                let seq_jump = b.seq != pseq.wrapping_add(1);
                let fill = jump * rate_hz;
                let (max_s, max_fill) = (GAP_FILL_S, GAP_FILL_SAMPLES);
                if !(max_s.allows(jump) && max_fill.allows(fill)) {
                    warnings.push(format!(
                        "data block {bi}: timestamp {jump:+.0} s ({:.1} h, {fill:.0} samples at {rate_hz} Hz) after the previous block's end (sample {}); a forward gap beyond {} or {} is a damaged timestamp, so reading stopped there and kept the {} samples before it",
                        jump / 3600.0,
                        self.samples,
                        max_s.hint(),
                        max_fill.hint(),
                        self.samples
                    ));
                    self.stopped = true;
                    return;
                }
                if jump.abs() > 1.0 + 2.0 / rate_hz || seq_jump {
                    self.gap(bi, jump, seq_jump.then_some((pseq, b.seq)), sink);
                }
            }
        }
        self.prev = Some((t0, b.count, b.seq));
    }

    /// A gap of `jump` s before block `bi`: counted, described (the first ten), and a
    /// forward one (bounded by `timing`) filled with the last sample so that time stays
    /// uniform; a backward jump is not.
    fn gap<S: RawSink + ?Sized>(
        &mut self,
        bi: usize,
        jump: f64,
        seq: Option<(u32, u32)>,
        sink: &mut S,
    ) {
        self.n_gaps += 1;
        self.gap_total_s += jump;
        let fill = if jump > 0.0 {
            (jump * self.rate_hz).round() as usize
        } else {
            0
        };
        let before = self.samples;
        if let (Some(a), true) = (self.last, fill > 0) {
            sink.filled(a, fill);
            self.samples += fill;
            self.filled_samples += fill;
        }
        if self.gaps.len() < 10 {
            let mut g = format!(
                "gap before block {bi}: timestamp {jump:+.3} s from the previous block's end (sample {}), {}",
                before,
                if fill > 0 { format!("filled with {fill} copies of the last sample") } else { "not filled".to_string() }
            );
            if let Some((pseq, seq)) = seq {
                let _ = write!(g, "; sequence id {pseq} -> {seq}");
            }
            self.gaps.push(g);
        }
    }

    /// Unpacks the block's samples into `self.acc` (and `self.gyro`): packed or
    /// unpacked 3-axis, or AX6 6-axis. Values are rounded to `f32`, the precision of
    /// [`CwaRecording`].
    fn unpack(&mut self, b: &DataBlock, data: &[u8]) {
        self.acc.clear();
        self.gyro.clear();
        let unit = 1.0 / f64::from(1u32 << (8 + (b.light_scale >> 13)));
        match (b.axes, b.packing) {
            (3, 0) => {
                for s in 0..b.count {
                    let v = u32_at(data, s * 4);
                    let e = v >> 30;
                    let mut xyz = [0f64; 3];
                    for (k, out) in xyz.iter_mut().enumerate() {
                        let raw = ((v >> (10 * k)) & 0x3ff) as u16;
                        let se = i32::from(((raw << 6) as i16) >> 6);
                        *out = f64::from(((se << e) as f64 / 256.0) as f32);
                    }
                    self.acc.push(xyz);
                }
            }
            (3, 2) => {
                for s in 0..b.count {
                    let o = s * 6;
                    self.acc.push(
                        [0, 2, 4]
                            .map(|k| f64::from((f64::from(i16_at(data, o + k)) * unit) as f32)),
                    );
                }
            }
            (6, 2) => {
                let gyro_range = self.header_gyro_range.unwrap_or_else(|| {
                    let m = (b.light_scale >> 10) & 7;
                    if m != 0 {
                        8000.0 / f64::from(1u32 << m)
                    } else {
                        self.gyro_default_used = true;
                        2000.0
                    }
                });
                for s in 0..b.count {
                    let o = s * 12;
                    self.gyro.push([0, 2, 4].map(|k| {
                        f64::from((f64::from(i16_at(data, o + k)) * gyro_range / 32768.0) as f32)
                    }));
                    self.acc.push(
                        [6, 8, 10]
                            .map(|k| f64::from((f64::from(i16_at(data, o + k)) * unit) as f32)),
                    );
                }
            }
            _ => unreachable!("DataBlock::parse keeps these layouts only"),
        }
    }

    /// The warnings of everything skipped, assumed and filled.
    fn warn(&self, warnings: &mut Vec<String>) {
        self.bad_checksum
            .warn("with a bad checksum (data lost there)", warnings);
        self.not_ax.warn(
            "that are not \"AX\" data packets (erased or other packet type)",
            warnings,
        );
        self.unsupported.warn(
            "with an unsupported layout (old rate-code-0 format, magnetometer, or bad length/sample count)",
            warnings,
        );
        self.mismatched.warn(
            "whose rate or axis layout differs from the first data block",
            warnings,
        );
        self.other_session.warn(
            "whose session id differs from the header's (kept)",
            warnings,
        );
        self.no_timestamp.warn(
            "with no timestamp (time continued from the previous block)",
            warnings,
        );
        if self.gyro_default_used {
            warnings
                .push("AX6 gyro range not stated in header or blocks; assumed 2000 deg/s".into());
        }
        if self.n_gaps > 0 {
            warnings.extend(self.gaps.iter().cloned());
            warnings.push(format!(
                "{} gap(s) between data blocks, net {:+.3} s; forward gaps are filled with the last sample (flagged in `filled`)",
                self.n_gaps, self.gap_total_s
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Packed timestamp for a date-time.
    fn pack_ts(y: u32, mo: u32, d: u32, h: u32, mi: u32, s: u32) -> u32 {
        ((y - 2000) << 26) | (mo << 22) | (d << 17) | (h << 12) | (mi << 6) | s
    }

    fn header(hardware: u8, rate_code: u8, sensor_config: u8) -> Vec<u8> {
        let mut h = vec![0u8; 1024];
        h[0..2].copy_from_slice(&0x444Du16.to_le_bytes());
        h[2..4].copy_from_slice(&1020u16.to_le_bytes());
        h[4] = hardware;
        h[5..7].copy_from_slice(&0x1234u16.to_le_bytes());
        h[7..11].copy_from_slice(&777u32.to_le_bytes());
        h[11..13].copy_from_slice(&0x0001u16.to_le_bytes());
        h[35] = sensor_config;
        h[36] = rate_code;
        h
    }

    struct Blk {
        seq: u32,
        ts: u32,
        frac: u16, // raw deviceFractional field
        light: u16,
        rate_code: u8,
        axes_bps: u8,
        ts_offset: i16,
        count: u16,
        samples: Vec<u8>,
    }

    fn block(b: &Blk) -> Vec<u8> {
        let mut k = vec![0u8; 512];
        k[0..2].copy_from_slice(&0x5841u16.to_le_bytes());
        k[2..4].copy_from_slice(&508u16.to_le_bytes());
        k[4..6].copy_from_slice(&b.frac.to_le_bytes());
        k[6..10].copy_from_slice(&777u32.to_le_bytes());
        k[10..14].copy_from_slice(&b.seq.to_le_bytes());
        k[14..18].copy_from_slice(&b.ts.to_le_bytes());
        k[18..20].copy_from_slice(&b.light.to_le_bytes());
        k[24] = b.rate_code;
        k[25] = b.axes_bps;
        k[26..28].copy_from_slice(&b.ts_offset.to_le_bytes());
        k[28..30].copy_from_slice(&b.count.to_le_bytes());
        k[30..30 + b.samples.len()].copy_from_slice(&b.samples);
        let sum = k[..510].chunks_exact(2).fold(0u16, |s, w| {
            s.wrapping_add(u16::from_le_bytes([w[0], w[1]]))
        });
        k[510..512].copy_from_slice(&0u16.wrapping_sub(sum).to_le_bytes());
        assert!(checksum_ok(&k));
        k
    }

    fn unpacked(vals: &[[i16; 3]]) -> Vec<u8> {
        vals.iter()
            .flat_map(|v| v.iter().flat_map(|x| x.to_le_bytes()))
            .collect()
    }

    fn packed(vals: &[([i16; 3], u32)]) -> Vec<u8> {
        vals.iter()
            .flat_map(|(v, e)| {
                let w = (u32::from(v[0] as u16) & 0x3ff)
                    | ((u32::from(v[1] as u16) & 0x3ff) << 10)
                    | ((u32::from(v[2] as u16) & 0x3ff) << 20)
                    | (e << 30);
                w.to_le_bytes()
            })
            .collect()
    }

    /// AX3 unpacked block `seq` at 100 Hz, starting `seq * 0.8 s` after 2020-01-02 03:04:05.
    fn ax3_block(seq: u32, vals: &[[i16; 3]]) -> Vec<u8> {
        // 80 samples at 100 Hz = 0.8 s per block; express as whole second + offset.
        let t_ms = seq as i64 * 800;
        let whole = t_ms.div_euclid(1000) + 1; // timestamp second after the block start
        let off_samples = (whole * 1000 - t_ms) / 10; // sample index where `whole` is valid
        block(&Blk {
            seq,
            ts: pack_ts(2020, 1, 2, 3, 4, 5 + whole as u32),
            frac: 0,
            light: 0,
            rate_code: 0x4A,
            axes_bps: 0x32,
            ts_offset: off_samples as i16,
            count: vals.len() as u16,
            samples: unpacked(vals),
        })
    }

    fn block_vals(seq: u32) -> Vec<[i16; 3]> {
        (0..80)
            .map(|i| [i as i16 - 40 + seq as i16, 256, -512])
            .collect()
    }

    fn write(bytes: &[u8]) -> tempfile::NamedTempFile {
        let mut f = tempfile::Builder::new().suffix(".cwa").tempfile().unwrap();
        std::io::Write::write_all(&mut f, bytes).unwrap();
        f
    }

    const T0: f64 = 1577934245.0; // 2020-01-02T03:04:05Z

    #[test]
    fn rate_code_decodes() {
        assert_eq!(decode_rate_code(10), (100.0, 16));
        assert_eq!(decode_rate_code(0x4A), (100.0, 8));
        assert_eq!(decode_rate_code(0x8A), (100.0, 4));
        assert_eq!(decode_rate_code(0xCA), (100.0, 2));
        assert_eq!(decode_rate_code(0x4C), (400.0, 8));
        assert_eq!(decode_rate_code(0x46).0, 6.25);
        assert_eq!(
            decode_timestamp(pack_ts(2020, 1, 2, 3, 4, 5)),
            Some(T0 as i64)
        );
        assert_eq!(
            decode_timestamp(pack_ts(2000, 3, 1, 0, 0, 0)),
            Some(951868800)
        );
        assert_eq!(decode_timestamp(0), None);
    }

    #[test]
    fn ax3_unpacked_round_trip() {
        let mut f = header(0x17, 0x4A, 0);
        for seq in 0..3 {
            f.extend(ax3_block(seq, &block_vals(seq)));
        }
        let tmp = write(&f);
        let r = read_cwa(tmp.path()).unwrap();
        assert_eq!(r.sample_rate_hz, 100.0);
        assert_eq!(r.device_id, Some(0x0001_1234));
        assert_eq!(r.session_id, Some(777));
        assert!(r.gyro_dps.is_none());
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
        assert!(
            (r.start_unix_s - T0).abs() < 1e-9,
            "{}",
            r.start_unix_s - T0
        );
        assert_eq!(r.acc_g.len(), 240);
        for seq in 0..3u32 {
            for (i, v) in block_vals(seq).iter().enumerate() {
                let got = r.acc_g[seq as usize * 80 + i];
                assert_eq!(got, [v[0] as f32 / 256.0, 1.0, -2.0]);
            }
        }
    }

    #[test]
    fn ax3_packed_round_trip() {
        let vals: Vec<([i16; 3], u32)> = (0..120)
            .map(|i| ([i as i16 - 60, 511, -512], (i % 4) as u32))
            .collect();
        let mut f = header(0x17, 0x4A, 0);
        f.extend(block(&Blk {
            seq: 0,
            ts: pack_ts(2020, 1, 2, 3, 4, 5),
            frac: 0,
            light: 0,
            rate_code: 0x4A,
            axes_bps: 0x30,
            ts_offset: 0,
            count: 120,
            samples: packed(&vals),
        }));
        let r = read_cwa(write(&f).path()).unwrap();
        assert_eq!(r.acc_g.len(), 120);
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
        assert_eq!(r.start_unix_s, T0);
        for (i, (v, e)) in vals.iter().enumerate() {
            let m = (1i32 << e) as f32;
            let want = [
                v[0] as f32 * m / 256.0,
                511.0 * m / 256.0,
                -512.0 * m / 256.0,
            ];
            assert_eq!(r.acc_g[i], want, "sample {i}");
        }
        assert_eq!(
            r.acc_g[3],
            [-57.0 * 8.0 / 256.0, 511.0 * 8.0 / 256.0, -16.0]
        );
    }

    #[test]
    fn fractional_timestamp_undoes_shim() {
        // fraction 0.5 s (15-bit 0x4000 -> 16-bit 0x8000); firmware stored an offset
        // reduced by 50 samples; true first-sample time is the whole second T.
        let mut f = header(0x17, 0x4A, 0);
        f.extend(block(&Blk {
            seq: 0,
            ts: pack_ts(2020, 1, 2, 3, 4, 5),
            frac: 0x8000 | 0x4000,
            light: 0,
            rate_code: 0x4A,
            axes_bps: 0x32,
            ts_offset: 0,
            count: 80,
            samples: unpacked(&block_vals(0)),
        }));
        let r = read_cwa(write(&f).path()).unwrap();
        assert!(
            (r.start_unix_s - T0).abs() < 1e-9,
            "{}",
            r.start_unix_s - T0
        );
    }

    #[test]
    fn bad_checksum_block_skipped_with_one_warning() {
        let mut f = header(0x17, 0x4A, 0);
        for seq in 0..3 {
            let mut b = ax3_block(seq, &block_vals(seq));
            if seq == 1 {
                b[100] ^= 0x55;
            }
            f.extend(b);
        }
        let r = read_cwa(write(&f).path()).unwrap();
        // The lost block's time is filled with the last good sample (80 flagged).
        assert_eq!(r.acc_g.len(), 240);
        assert_eq!(r.filled.iter().filter(|f| **f).count(), 80);
        let cks: Vec<_> = r
            .warnings
            .iter()
            .filter(|w| w.contains("checksum"))
            .collect();
        assert_eq!(cks.len(), 1, "{:?}", r.warnings);
        assert!(
            cks[0].contains("1 block(s)") && cks[0].contains("block 3"),
            "{}",
            cks[0]
        );
        // the loss is also reported as a gap (sequence 0 -> 2)
        assert!(
            r.warnings.iter().any(|w| w.contains("gap before block 4")),
            "{:?}",
            r.warnings
        );
        // Block 2 follows the 80 filled samples, which repeat block 0's last one.
        assert_eq!(r.acc_g[160][0], (-40.0 + 2.0) / 256.0);
        assert_eq!(r.acc_g[80], r.acc_g[79]);
        assert!(r.filled[80] && !r.filled[79] && !r.filled[160]);
        assert_eq!(r.acc_g[0][0], -40.0 / 256.0);
    }

    #[test]
    fn truncated_file_keeps_complete_blocks() {
        let mut f = header(0x17, 0x4A, 0);
        for seq in 0..3 {
            f.extend(ax3_block(seq, &block_vals(seq)));
        }
        f.truncate(f.len() - 200);
        let r = read_cwa(write(&f).path()).unwrap();
        assert_eq!(r.acc_g.len(), 160);
        assert_eq!(r.warnings.len(), 1, "{:?}", r.warnings);
        assert!(r.warnings[0].contains("truncated"));
    }

    /// Issue 18: a block 13 days on was filled (at 3200 Hz, 3.6 billion samples); a
    /// gap beyond a day or 8.64 million samples now ends the reading with a warning.
    #[test]
    fn hostile_time_jump_ends_the_reading() {
        use crate::testdata::raw_files::{cwa_block, cwa_header, cwa_timestamp};
        for (rate_code, ts2, kept) in [
            // 100 Hz, 13 days on: too long.
            (0x4A, cwa_timestamp(2020, 1, 15, 3, 4, 0), 80),
            // 3200 Hz, 1 h on: 11.5 million samples, too many.
            (0x4F, cwa_timestamp(2020, 1, 2, 4, 4, 0), 80),
            // 100 Hz, 1 h on: filled.
            (0x4A, cwa_timestamp(2020, 1, 2, 4, 4, 0), 160 + 360_000 - 80),
        ] {
            let mut f = cwa_header(rate_code);
            let vals = [[1i16, 2, 256]; 80];
            f.extend(cwa_block(
                0,
                cwa_timestamp(2020, 1, 2, 3, 4, 0),
                0,
                rate_code,
                &vals,
            ));
            f.extend(cwa_block(1, ts2, 0, rate_code, &vals));
            f.extend(cwa_block(2, ts2 + 1, 0, rate_code, &vals));
            let t = std::time::Instant::now();
            let r = read_cwa(write(&f).path()).unwrap();
            assert!(t.elapsed().as_secs() < 5);
            if kept == 80 {
                assert_eq!(r.acc_g.len(), 80, "{:?}", r.warnings);
                let w = r
                    .warnings
                    .iter()
                    .find(|w| w.contains("reading stopped"))
                    .expect("warning");
                assert!(
                    w.contains("data block 3") && w.contains("--allow-large"),
                    "{w}"
                );
            } else {
                assert!(r.acc_g.len() >= kept, "{} {:?}", r.acc_g.len(), r.warnings);
            }
        }
    }

    #[test]
    fn time_gap_is_warned() {
        let mut f = header(0x17, 0x4A, 0);
        f.extend(ax3_block(0, &block_vals(0)));
        let mut b = Blk {
            seq: 1,
            ts: pack_ts(2020, 1, 2, 3, 4, 20),
            frac: 0,
            light: 0,
            rate_code: 0x4A,
            axes_bps: 0x32,
            ts_offset: 0,
            count: 80,
            samples: unpacked(&block_vals(1)),
        };
        f.extend(block(&b));
        b.seq = 2;
        b.ts = pack_ts(2020, 1, 2, 3, 4, 21); // 0.8 s later would be 20.8; within tolerance
        b.ts_offset = 20;
        f.extend(block(&b));
        let r = read_cwa(write(&f).path()).unwrap();
        // 240 recorded samples plus 14.2 s at 100 Hz filled in.
        assert_eq!(r.acc_g.len(), 240 + 1420);
        let gaps: Vec<_> = r
            .warnings
            .iter()
            .filter(|w| w.starts_with("gap before"))
            .collect();
        assert_eq!(gaps.len(), 1, "{:?}", r.warnings);
        assert!(gaps[0].contains("+14.200 s"), "{}", gaps[0]);
        // The gap is filled with the last sample, flagged, so time stays uniform.
        assert_eq!(r.filled.len(), r.acc_g.len());
        let n_filled = r.filled.iter().filter(|f| **f).count();
        assert_eq!(n_filled as f64, (14.2 * r.sample_rate_hz).round());
        let first = r.filled.iter().position(|f| *f).unwrap();
        assert_eq!(r.acc_g[first], r.acc_g[first - 1]);
    }

    #[test]
    fn ax6_decodes_gyro_and_accel() {
        // header sensorConfig 0x02 -> 2000 deg/s; block accel scale bits 3 -> 1/2048 g
        let vals: Vec<[i16; 6]> = (0..40)
            .map(|i| [16384, -8192, i as i16, 2048, -1024, 4096 + i as i16])
            .collect();
        let samples: Vec<u8> = vals
            .iter()
            .flat_map(|v| v.iter().flat_map(|x| x.to_le_bytes()))
            .collect();
        let mut f = header(0x64, 0x4A, 0x02);
        f.extend(block(&Blk {
            seq: 0,
            ts: pack_ts(2020, 1, 2, 3, 4, 5),
            frac: 0,
            light: 3 << 13,
            rate_code: 0x4A,
            axes_bps: 0x62,
            ts_offset: 0,
            count: 40,
            samples,
        }));
        let r = read_cwa(write(&f).path()).unwrap();
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
        let g = r.gyro_dps.as_ref().unwrap();
        assert_eq!((r.acc_g.len(), g.len()), (40, 40));
        for (i, (gi, ai)) in g.iter().zip(&r.acc_g).enumerate() {
            assert_eq!(*gi, [1000.0, -500.0, i as f32 * 2000.0 / 32768.0]);
            assert_eq!(*ai, [1.0, -0.5, (4096.0 + i as f32) / 2048.0]);
        }
    }

    #[test]
    fn bad_header_and_empty_file_are_errors() {
        let mut f = header(0x17, 0x4A, 0);
        f[0] = b'X';
        let tmp = write(&f);
        let e = read_cwa(tmp.path()).unwrap_err().to_string();
        assert!(
            e.contains("block 0") && e.contains("\"MD\"") && e.contains(".cwa"),
            "{e}"
        );
        assert!(e.contains(&tmp.path().display().to_string()), "{e}");

        let e = read_cwa(write(&header(0x17, 0x4A, 0)).path())
            .unwrap_err()
            .to_string();
        assert!(e.contains("block 2") && e.contains("valid \"AX\""), "{e}");

        let e = read_cwa(Path::new("/nonexistent/x.cwa")).unwrap_err();
        assert!(matches!(e, CwaError::Io { .. }));
    }
}
