//! The binary sample frame: one IMU sample per COBS packet, CRC-32C protected.
//!
//! ## Layout
//!
//! Before COBS encoding, all fields little-endian, floats IEEE 754 binary32:
//!
//! | offset | size | field       | type    | meaning                                          |
//! |-------:|-----:|-------------|---------|--------------------------------------------------|
//! | 0      | 1    | `magic`     | u8      | always `0xA5`                                    |
//! | 1      | 1    | `version`   | u8      | always `1` (this layout)                         |
//! | 2      | 4    | `seq`       | u32     | frame counter, +1 per frame, wraps to 0          |
//! | 6      | 8    | `t_us`      | u64     | device timestamp, microseconds, any origin       |
//! | 14     | 1    | `acc_unit`  | u8      | 0 = g, 1 = m/s^2, 2 = volts, 3 = raw ADC counts  |
//! | 15     | 1    | `gyro_unit` | u8      | 0 = no gyroscope, 1 = deg/s, 2 = rad/s           |
//! | 16     | 12   | `acc`       | 3 x f32 | accelerometer x, y, z (sensor axes), `acc_unit`  |
//! | 28     | 12   | `gyro`      | 3 x f32 | gyroscope x, y, z; **absent** if `gyro_unit` = 0 |
//! | 28/40  | 4    | `crc`       | u32     | CRC-32C (below) of all bytes before it           |
//!
//! The CRC is CRC-32C (Castagnoli), `CRC-32/ISCSI` in Greg Cook's CRC catalogue:
//! polynomial 0x1EDC6F41 processed LSB first (reflected 0x82F63B78), initial value and
//! final XOR 0xFFFFFFFF, check value `crc32c(b"123456789") == 0xE3069283`.
//!
//! A frame is 32 bytes without gyroscope and 44 with. It is then COBS-encoded (Cheshire
//! & Baker 1999; always exactly one byte longer, as both are under 254 bytes) and
//! followed by one 0x00 delimiter, so it takes **34 or 46 bytes on the wire**
//! ([`MAX_ENCODED_LEN`] = 46). At 115200 baud 8N1 (11520 bytes/s) that is at most 338
//! accelerometer or 250 IMU frames per second.
//!
//! Sender recipe: fill the 32/44 bytes, append `crc32c(bytes)` little-endian, COBS-encode,
//! send, send 0x00. A sender may send a lone 0x00 at start-up so that the receiver drops
//! whatever partial packet it had.
//!
//! ## Receiving
//!
//! [`FrameDecoder`] takes bytes one at a time and answers at each 0x00. Checks, in
//! order: packet length ([`FrameError::TooLong`]), COBS ([`FrameError::BadCobs`]),
//! `magic`, `version`, length 32 or 44, CRC, unit codes, length matching `gyro_unit`.
//! Every bad packet is counted ([`FrameStats`]) and dropped; the decoder starts afresh
//! after each delimiter, so the next intact frame always decodes. Lost frames show as
//! gaps in `seq` ([`seq_gap`]).

use super::cobs;
use super::crc::crc32c;
use crate::units::{AccUnit, GyroUnit};
use core::fmt;

/// First byte of every frame.
pub(crate) const FRAME_MAGIC: u8 = 0xA5;
/// The layout version this module reads and writes.
pub(crate) const FRAME_VERSION: u8 = 1;
/// Bytes before the sample values: magic, version, seq, t_us, acc_unit, gyro_unit.
pub(crate) const HEADER_LEN: usize = 16;
/// Frame length before COBS without a gyroscope, bytes (CRC included).
pub(crate) const FRAME_LEN_ACC: usize = HEADER_LEN + 12 + 4;
/// Frame length before COBS with a gyroscope, bytes (CRC included).
pub(crate) const FRAME_LEN_IMU: usize = HEADER_LEN + 24 + 4;
/// Longest frame before COBS, bytes.
pub(crate) const MAX_FRAME_LEN: usize = FRAME_LEN_IMU;
/// Longest COBS packet of a frame, without the delimiter, bytes: 45.
pub(crate) const MAX_PACKET_LEN: usize = cobs::max_encoded_len(MAX_FRAME_LEN);
/// Longest frame on the wire: COBS-encoded, with the trailing 0x00, bytes: 46.
pub const MAX_ENCODED_LEN: usize = MAX_PACKET_LEN + 1;

const _: () = assert!(FRAME_LEN_ACC == 32 && FRAME_LEN_IMU == 44 && MAX_ENCODED_LEN == 46);

impl AccUnit {
    /// The frame's `acc_unit` code: 0 = g, 1 = m/s^2, 2 = volts, 3 = raw ADC counts.
    pub const fn code(self) -> u8 {
        match self {
            Self::G => 0,
            Self::Mps2 => 1,
            Self::Volts => 2,
            Self::AdcCounts => 3,
        }
    }

    /// The unit of an `acc_unit` code; `None` for codes above 3.
    pub const fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(Self::G),
            1 => Some(Self::Mps2),
            2 => Some(Self::Volts),
            3 => Some(Self::AdcCounts),
            _ => None,
        }
    }
}

impl GyroUnit {
    /// The frame's `gyro_unit` code: 1 = deg/s, 2 = rad/s (0, "no gyroscope", is
    /// `Option::None` on [`SampleFrame::gyro`]).
    pub const fn code(self) -> u8 {
        match self {
            Self::DegPerS => 1,
            Self::RadPerS => 2,
        }
    }

    /// The unit of a `gyro_unit` code; `None` for 0 (no gyroscope) and codes above 2.
    pub const fn from_code(code: u8) -> Option<Self> {
        match code {
            1 => Some(Self::DegPerS),
            2 => Some(Self::RadPerS),
            _ => None,
        }
    }
}

/// One raw sample as it travels in a frame: the values are in the device's units
/// (calibration happens on the receiving side, see [`crate::calibrate`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleFrame {
    /// Frame counter, +1 per frame, wrapping.
    pub seq: u32,
    /// Device timestamp, microseconds, any origin.
    pub t_us: u64,
    /// Unit of `acc`.
    pub acc_unit: AccUnit,
    /// Accelerometer x, y, z in the sensor's axes, in `acc_unit`.
    pub acc: [f32; 3],
    /// Gyroscope unit and x, y, z, when the device has one.
    pub gyro: Option<(GyroUnit, [f32; 3])>,
}

impl Default for SampleFrame {
    /// Frame 0 at t = 0, accelerometer-only, zeros in g.
    fn default() -> Self {
        Self {
            seq: 0,
            t_us: 0,
            acc_unit: AccUnit::G,
            acc: [0.0; 3],
            gyro: None,
        }
    }
}

impl SampleFrame {
    /// Length of this frame before COBS: [`FRAME_LEN_ACC`] or [`FRAME_LEN_IMU`].
    pub(crate) const fn raw_len(&self) -> usize {
        if self.gyro.is_some() {
            FRAME_LEN_IMU
        } else {
            FRAME_LEN_ACC
        }
    }

    /// Length of this frame on the wire (COBS and delimiter): 34 or 46 bytes.
    pub const fn encoded_len(&self) -> usize {
        cobs::max_encoded_len(self.raw_len()) + 1
    }

    /// Bit-exact equality (floats compared by their bits, so NaN payloads and -0.0
    /// count): what a decoded frame must satisfy against the one that was sent.
    pub fn bit_eq(&self, other: &Self) -> bool {
        let bits = |v: [f32; 3]| v.map(f32::to_bits);
        self.seq == other.seq
            && self.t_us == other.t_us
            && self.acc_unit == other.acc_unit
            && bits(self.acc) == bits(other.acc)
            && match (self.gyro, other.gyro) {
                (None, None) => true,
                (Some((ua, a)), Some((ub, b))) => ua == ub && bits(a) == bits(b),
                _ => false,
            }
    }
}

/// Why a frame could not be written or a packet was not a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// The output buffer is too small ([`MAX_ENCODED_LEN`] always suffices).
    BufferTooSmall,
    /// More than [`FrameDecoder::CAPACITY`] (45) bytes before a delimiter; they were
    /// dropped.
    TooLong,
    /// The packet is not valid COBS (a corrupted or lost byte).
    BadCobs,
    /// The CRC does not match.
    BadCrc {
        /// CRC-32C of the received bytes before the CRC field.
        expected: u32,
        /// The CRC the frame carried in its last 4 bytes.
        got: u32,
    },
    /// The first byte is not the magic `0xA5`.
    BadMagic,
    /// The version byte is not `1`, the layout this module reads.
    UnsupportedVersion,
    /// The decoded length `len` (bytes, before COBS) is not 32 or 44, or does not match
    /// `gyro_unit`.
    BadLength {
        /// The decoded length, bytes.
        len: usize,
    },
    /// A line of text (printable ASCII with a letter, at least 4 bytes) between two
    /// delimiters: a device's boot message or log line, not a damaged frame.
    Text,
    /// `acc_unit` above 3 or `gyro_unit` above 2.
    UnknownUnit,
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BufferTooSmall => write!(f, "output buffer too small for a frame"),
            Self::TooLong => write!(f, "packet longer than {MAX_PACKET_LEN} bytes, dropped"),
            Self::BadCobs => write!(f, "invalid COBS packet"),
            Self::BadCrc { expected, got } => {
                write!(
                    f,
                    "CRC mismatch: computed {expected:#010x}, frame has {got:#010x}"
                )
            }
            Self::BadMagic => write!(f, "first byte is not the frame magic {FRAME_MAGIC:#04x}"),
            Self::UnsupportedVersion => {
                write!(f, "frame version is not {FRAME_VERSION}")
            }
            Self::BadLength { len } => write!(
                f,
                "frame is {len} bytes, expected {FRAME_LEN_ACC} (no gyro) or {FRAME_LEN_IMU}"
            ),
            Self::UnknownUnit => write!(f, "unknown acc_unit or gyro_unit code"),
            Self::Text => write!(f, "a line of text, not a frame"),
        }
    }
}

impl core::error::Error for FrameError {}

/// Writes the frame before COBS (the table in the module docs) into `out` and returns
/// its length, 32 or 44 bytes.
pub(crate) fn write_raw_frame(f: &SampleFrame, out: &mut [u8]) -> Result<usize, FrameError> {
    let len = f.raw_len();
    let Some(out) = out.get_mut(..len) else {
        return Err(FrameError::BufferTooSmall);
    };
    out[0] = FRAME_MAGIC;
    out[1] = FRAME_VERSION;
    out[2..6].copy_from_slice(&f.seq.to_le_bytes());
    out[6..14].copy_from_slice(&f.t_us.to_le_bytes());
    out[14] = f.acc_unit.code();
    out[15] = f.gyro.map_or(0, |(u, _)| u.code());
    let mut at = HEADER_LEN;
    let mut put = |v: [f32; 3]| {
        for x in v {
            out[at..at + 4].copy_from_slice(&x.to_le_bytes());
            at += 4;
        }
    };
    put(f.acc);
    if let Some((_, g)) = f.gyro {
        put(g);
    }
    let crc = crc32c(&out[..len - 4]);
    out[len - 4..].copy_from_slice(&crc.to_le_bytes());
    Ok(len)
}

/// Writes the frame as it goes on the wire into `out`: COBS-encoded and followed by the
/// 0x00 delimiter. Returns the number of bytes written, 34 or 46 (at most
/// [`MAX_ENCODED_LEN`]).
pub fn encode_frame(f: &SampleFrame, out: &mut [u8]) -> Result<usize, FrameError> {
    let mut raw = [0u8; MAX_FRAME_LEN];
    let len = write_raw_frame(f, &mut raw)?;
    let n = cobs::encode(&raw[..len], out).map_err(|_| FrameError::BufferTooSmall)?;
    let Some(d) = out.get_mut(n) else {
        return Err(FrameError::BufferTooSmall);
    };
    *d = cobs::DELIMITER;
    Ok(n + 1)
}

fn read_f32x3(b: &[u8]) -> [f32; 3] {
    core::array::from_fn(|i| {
        let at = 4 * i;
        f32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
    })
}

/// Reads a frame before COBS (the bytes between the delimiters, already decoded),
/// checking everything the module docs list.
pub(crate) fn parse_raw_frame(raw: &[u8]) -> Result<SampleFrame, FrameError> {
    let len = raw.len();
    if len < 2 {
        return Err(FrameError::BadLength { len });
    }
    if raw[0] != FRAME_MAGIC {
        return Err(FrameError::BadMagic);
    }
    if raw[1] != FRAME_VERSION {
        return Err(FrameError::UnsupportedVersion);
    }
    if len != FRAME_LEN_ACC && len != FRAME_LEN_IMU {
        return Err(FrameError::BadLength { len });
    }
    let (body, crc) = raw.split_at(len - 4);
    let got = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
    let expected = crc32c(body);
    if expected != got {
        return Err(FrameError::BadCrc { expected, got });
    }
    let acc_unit = AccUnit::from_code(raw[14]).ok_or(FrameError::UnknownUnit)?;
    let gyro_unit = match raw[15] {
        0 => None,
        c => Some(GyroUnit::from_code(c).ok_or(FrameError::UnknownUnit)?),
    };
    let want = if gyro_unit.is_some() {
        FRAME_LEN_IMU
    } else {
        FRAME_LEN_ACC
    };
    if len != want {
        return Err(FrameError::BadLength { len });
    }
    Ok(SampleFrame {
        seq: u32::from_le_bytes([raw[2], raw[3], raw[4], raw[5]]),
        t_us: u64::from_le_bytes([
            raw[6], raw[7], raw[8], raw[9], raw[10], raw[11], raw[12], raw[13],
        ]),
        acc_unit,
        acc: read_f32x3(&raw[16..28]),
        gyro: gyro_unit.map(|u| (u, read_f32x3(&raw[28..40]))),
    })
}

/// Number of frames missing between two received sequence numbers, wrapping:
/// `seq_gap(5, 6) == 0`, `seq_gap(5, 8) == 2`, `seq_gap(u32::MAX, 0) == 0`. A repeated or
/// older `next` gives a huge count (`seq_gap(6, 6) == u32::MAX`); treat gaps of
/// 2^31 or more as reordering or a device restart rather than loss.
pub const fn seq_gap(prev: u32, next: u32) -> u32 {
    next.wrapping_sub(prev).wrapping_sub(1)
}

/// What a [`FrameDecoder`] has seen. Counters wrap. Every non-empty packet (bytes
/// between two delimiters) adds exactly one to `frames_ok`, `text_lines`,
/// `crc_errors`, `cobs_errors`, `too_long` or `other_errors`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Frames decoded.
    pub frames_ok: u32,
    /// Packets with a CRC mismatch ([`FrameError::BadCrc`]).
    pub crc_errors: u32,
    /// Packets that were not valid COBS ([`FrameError::BadCobs`]).
    pub cobs_errors: u32,
    /// Packets longer than [`FrameDecoder::CAPACITY`] ([`FrameError::TooLong`]).
    pub too_long: u32,
    /// Packets with a bad magic, version, length or unit.
    pub other_errors: u32,
    /// Packets that were a line of text ([`FrameError::Text`]): not counted as errors.
    pub text_lines: u32,
    /// Bytes pushed, delimiters included.
    pub bytes: u64,
}

impl FrameStats {
    /// All bad packets.
    pub const fn errors(&self) -> u32 {
        self.crc_errors
            .wrapping_add(self.cobs_errors)
            .wrapping_add(self.too_long)
            .wrapping_add(self.other_errors)
    }

    /// All non-empty packets: good frames, text lines and errors.
    pub const fn packets(&self) -> u32 {
        self.frames_ok
            .wrapping_add(self.text_lines)
            .wrapping_add(self.errors())
    }
}

/// Streaming receiver of [`SampleFrame`]s: push the bytes from the serial port one at
/// a time, in whatever chunks they arrive. No allocation; it keeps at most
/// [`Self::CAPACITY`] bytes. Memory: 96 bytes on a 64-bit host, 88 bytes on a 32-bit
/// MCU (thumbv7em).
///
/// # Examples
///
/// A frame encoded for the wire decodes, byte by byte, to the same sample.
///
/// ```
/// use vestib_firmware::wire::frame::{encode_frame, FrameDecoder, SampleFrame, MAX_ENCODED_LEN};
/// use vestib_firmware::{AccUnit, GyroUnit};
///
/// let sent = SampleFrame {
///     seq: 7,
///     t_us: 1_000_000,
///     acc_unit: AccUnit::G,
///     acc: [0.01, -0.02, 1.0],
///     gyro: Some((GyroUnit::DegPerS, [1.5, 0.0, -3.0])),
/// };
/// let mut bytes = [0u8; MAX_ENCODED_LEN];
/// let n = encode_frame(&sent, &mut bytes).unwrap();
/// let mut decoder = FrameDecoder::new();
/// let got: Vec<_> = bytes[..n].iter().filter_map(|&b| decoder.push(b)).collect();
/// assert_eq!(got, [Ok(sent)]);
/// assert_eq!(decoder.stats().frames_ok, 1);
/// ```
#[derive(Clone, Debug, Default)]
pub struct FrameDecoder {
    buf: heapless::Vec<u8, MAX_PACKET_LEN>,
    /// The current packet overflowed `buf`; drop bytes up to the next delimiter.
    overflow: bool,
    /// Every byte of the current packet so far is printable ASCII or white space.
    text: bool,
    /// The current packet has an ASCII letter.
    letter: bool,
    stats: FrameStats,
}

impl FrameDecoder {
    /// Most bytes held between delimiters.
    pub const CAPACITY: usize = MAX_PACKET_LEN;

    /// A decoder waiting for the first delimiter-terminated packet. The bytes before the
    /// first 0x00 are treated as a packet too; a partial frame there is counted as an
    /// error, so senders may start with a lone 0x00.
    pub const fn new() -> Self {
        Self {
            buf: heapless::Vec::new(),
            overflow: false,
            text: true,
            letter: false,
            stats: FrameStats {
                frames_ok: 0,
                crc_errors: 0,
                cobs_errors: 0,
                too_long: 0,
                other_errors: 0,
                text_lines: 0,
                bytes: 0,
            },
        }
    }

    /// Takes one byte. Returns `None` except at a 0x00 delimiter that ends a non-empty
    /// packet, where it returns the frame or why the packet was dropped. Empty packets
    /// (0x00 right after 0x00) are ignored. A packet longer than [`Self::CAPACITY`] is
    /// dropped and reported once, as [`FrameError::TooLong`] at its delimiter.
    pub fn push(&mut self, byte: u8) -> Option<Result<SampleFrame, FrameError>> {
        self.stats.bytes = self.stats.bytes.wrapping_add(1);
        if byte != cobs::DELIMITER {
            self.text &= matches!(byte, 0x20..=0x7e | b'\t' | b'\r' | b'\n');
            self.letter |= byte.is_ascii_alphabetic();
            if !self.overflow && self.buf.push(byte).is_err() {
                self.overflow = true;
                self.buf.clear();
            }
            return None;
        }
        let is_text = self.text && self.letter && (self.overflow || self.buf.len() >= 4);
        self.text = true;
        self.letter = false;
        let result = if is_text {
            Err(FrameError::Text)
        } else if self.overflow {
            Err(FrameError::TooLong)
        } else if self.buf.is_empty() {
            return None;
        } else {
            match cobs::decode_in_place(&mut self.buf) {
                Ok(len) => parse_raw_frame(&self.buf[..len]),
                Err(_) => Err(FrameError::BadCobs),
            }
        };
        self.overflow = false;
        self.buf.clear();
        let s = &mut self.stats;
        let counter = match result {
            Ok(_) => &mut s.frames_ok,
            Err(FrameError::BadCrc { .. }) => &mut s.crc_errors,
            Err(FrameError::BadCobs) => &mut s.cobs_errors,
            Err(FrameError::TooLong) => &mut s.too_long,
            Err(FrameError::Text) => &mut s.text_lines,
            Err(_) => &mut s.other_errors,
        };
        *counter = counter.wrapping_add(1);
        Some(result)
    }

    /// Drops the partial packet (if any), keeping the counters.
    pub fn reset(&mut self) {
        self.buf.clear();
        self.overflow = false;
        self.text = true;
        self.letter = false;
    }

    /// Bytes of the current, not yet delimited packet that are held (0 while an
    /// over-long packet is being dropped). Never more than [`Self::CAPACITY`].
    pub fn buffered_len(&self) -> usize {
        self.buf.len()
    }

    /// The counters so far.
    pub fn stats(&self) -> FrameStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::vec::Vec;

    fn wire(f: &SampleFrame) -> Vec<u8> {
        let mut out = [0u8; MAX_ENCODED_LEN];
        let n = encode_frame(f, &mut out).unwrap();
        assert_eq!(n, f.encoded_len());
        out[..n].to_vec()
    }

    /// Feeds `bytes`, returning every result with the index of the byte that produced it.
    fn feed(d: &mut FrameDecoder, bytes: &[u8]) -> Vec<(usize, Result<SampleFrame, FrameError>)> {
        let mut out = Vec::new();
        for (i, &b) in bytes.iter().enumerate() {
            if let Some(r) = d.push(b) {
                out.push((i, r));
            }
            assert!(d.buffered_len() <= FrameDecoder::CAPACITY);
        }
        out
    }

    fn results(bytes: &[u8]) -> (Vec<Result<SampleFrame, FrameError>>, FrameStats) {
        let mut d = FrameDecoder::new();
        let r = feed(&mut d, bytes).into_iter().map(|(_, r)| r).collect();
        (r, d.stats())
    }

    fn frame(i: u32, gyro: bool) -> SampleFrame {
        let x = i as f32;
        SampleFrame {
            seq: i.wrapping_add(u32::MAX - 50),
            t_us: 5_000 * i as u64 + (1 << 40),
            acc_unit: AccUnit::from_code((i % 4) as u8).unwrap(),
            acc: [0.01 * x, -0.02 * x, 1.0 + 1e-3 * x],
            gyro: gyro.then(|| {
                let u = GyroUnit::from_code(1 + (i % 2) as u8).unwrap();
                (u, [-x, 0.5 * x, 1e-30 * x])
            }),
        }
    }

    /// A raw frame with a valid CRC after `edit` changed it.
    fn raw_with(gyro: bool, edit: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
        let mut raw = std::vec![0u8; MAX_FRAME_LEN];
        let n = write_raw_frame(&frame(3, gyro), &mut raw).unwrap();
        raw.truncate(n);
        edit(&mut raw);
        let n = raw.len();
        if n >= 4 {
            let crc = crc32c(&raw[..n - 4]);
            raw[n - 4..].copy_from_slice(&crc.to_le_bytes());
        }
        raw
    }

    fn packet(raw: &[u8]) -> Vec<u8> {
        let mut out = std::vec![0u8; cobs::max_encoded_len(raw.len()) + 1];
        let n = cobs::encode(raw, &mut out).unwrap();
        out.truncate(n);
        out.push(0);
        out
    }

    #[test]
    fn layout_matches_the_table() {
        let f = SampleFrame {
            seq: 0x0403_0201,
            t_us: 0x0C0B_0A09_0807_0605,
            acc_unit: AccUnit::Mps2,
            acc: [1.0, -2.0, 0.5],
            gyro: Some((GyroUnit::RadPerS, [0.25, 0.0, -0.0])),
        };
        let mut raw = [0u8; MAX_FRAME_LEN];
        assert_eq!(write_raw_frame(&f, &mut raw), Ok(44));
        assert_eq!(
            raw[..16],
            [0xA5, 1, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 1, 2]
        );
        assert_eq!(raw[16..20], 1.0f32.to_le_bytes());
        assert_eq!(raw[20..24], [0x00, 0x00, 0x00, 0xC0]);
        assert_eq!(raw[36..40], [0, 0, 0, 0x80]);
        assert_eq!(raw[40..44], crc32c(&raw[..40]).to_le_bytes());
        let acc_only = SampleFrame { gyro: None, ..f };
        assert_eq!(write_raw_frame(&acc_only, &mut raw), Ok(32));
        assert_eq!(raw[15], 0);
        assert_eq!(raw[28..32], crc32c(&raw[..28]).to_le_bytes());
        assert_eq!(acc_only.encoded_len(), 34);
        assert_eq!(f.encoded_len(), MAX_ENCODED_LEN);
    }

    #[test]
    fn unit_codes_round_trip() {
        for c in 0..=255u8 {
            if let Some(u) = AccUnit::from_code(c) {
                assert_eq!(u.code(), c);
            }
            if let Some(u) = GyroUnit::from_code(c) {
                assert_eq!(u.code(), c);
            }
        }
        assert_eq!(AccUnit::from_code(4), None);
        assert_eq!(GyroUnit::from_code(0), None);
        assert_eq!(GyroUnit::from_code(3), None);
        assert_eq!(AccUnit::AdcCounts.code(), 3);
        assert_eq!(GyroUnit::DegPerS.code(), 1);
    }

    #[test]
    fn many_frames_round_trip_across_the_seq_wrap() {
        let sent: Vec<SampleFrame> = (0..200).map(|i| frame(i, i % 3 != 0)).collect();
        assert!(sent.iter().any(|f| f.seq == u32::MAX) && sent.iter().any(|f| f.seq == 0));
        let stream: Vec<u8> = sent.iter().flat_map(wire).collect();
        let (got, stats) = results(&stream);
        assert_eq!(got.len(), sent.len());
        let mut prev: Option<u32> = None;
        for (g, s) in got.iter().zip(&sent) {
            let g = g.as_ref().unwrap();
            assert!(g.bit_eq(s), "{g:?} != {s:?}");
            if let Some(p) = prev {
                assert_eq!(seq_gap(p, g.seq), 0);
            }
            prev = Some(g.seq);
        }
        assert_eq!(stats.frames_ok, 200);
        assert_eq!(stats.errors(), 0);
        assert_eq!(stats.bytes, stream.len() as u64);
    }

    #[test]
    fn non_finite_values_travel_bit_exact() {
        let f = SampleFrame {
            acc: [f32::NAN, f32::INFINITY, f32::from_bits(0x7FC0_1234)],
            gyro: Some((
                GyroUnit::DegPerS,
                [-0.0, f32::NEG_INFINITY, f32::MIN_POSITIVE],
            )),
            ..SampleFrame::default()
        };
        let (got, _) = results(&wire(&f));
        assert!(got[0].as_ref().unwrap().bit_eq(&f));
    }

    #[test]
    fn seq_gap_wraps() {
        assert_eq!(seq_gap(5, 6), 0);
        assert_eq!(seq_gap(5, 8), 2);
        assert_eq!(seq_gap(u32::MAX, 0), 0);
        assert_eq!(seq_gap(u32::MAX - 1, 2), 3);
        assert_eq!(seq_gap(6, 6), u32::MAX);
        assert!(seq_gap(7, 6) >= 1 << 31);
    }

    #[test]
    fn encode_needs_room() {
        let f = frame(1, true);
        for len in 0..f.encoded_len() {
            let mut out = std::vec![0u8; len];
            assert_eq!(encode_frame(&f, &mut out), Err(FrameError::BufferTooSmall));
        }
        let mut out = [0u8; 31];
        assert_eq!(
            write_raw_frame(&frame(1, false), &mut out),
            Err(FrameError::BufferTooSmall)
        );
    }

    #[test]
    fn every_error_kind() {
        let mut good = raw_with(true, |_| {});
        let crc_ok = crc32c(&good[..40]);
        good[20] ^= 0x01;
        let bad_crc = packet(&good);
        let cases: Vec<(Vec<u8>, FrameError)> = std::vec![
            (
                bad_crc,
                FrameError::BadCrc {
                    expected: crc32c(&good[..40]),
                    got: crc_ok,
                },
            ),
            (std::vec![0x05, 0xA5, 0x01, 0x00], FrameError::BadCobs),
            (std::vec![0x09, 0xA5, 0x01, 0x02, 0x00], FrameError::BadCobs),
            (
                packet(&raw_with(true, |r| r[0] = 0x5A)),
                FrameError::BadMagic
            ),
            (
                packet(&raw_with(true, |r| r[1] = 2)),
                FrameError::UnsupportedVersion
            ),
            (packet(&[0xA5]), FrameError::BadLength { len: 1 }),
            (packet(&[]), FrameError::BadLength { len: 0 }),
            (
                packet(&raw_with(true, |r| r.truncate(40))),
                FrameError::BadLength { len: 40 }
            ),
            (
                packet(&raw_with(false, |r| r.push(0))),
                FrameError::BadLength { len: 33 }
            ),
            // gyro_unit says none, but the frame has 44 bytes, and the other way round.
            (
                packet(&raw_with(true, |r| r[15] = 0)),
                FrameError::BadLength { len: 44 }
            ),
            (
                packet(&raw_with(false, |r| r[15] = 1)),
                FrameError::BadLength { len: 32 }
            ),
            (
                packet(&raw_with(true, |r| r[14] = 4)),
                FrameError::UnknownUnit
            ),
            (
                packet(&raw_with(true, |r| r[15] = 3)),
                FrameError::UnknownUnit
            ),
            (
                std::vec![0x33; 200].into_iter().chain([0]).collect(),
                FrameError::TooLong
            ),
        ];
        for (bytes, want) in &cases {
            let mut d = FrameDecoder::new();
            let got = feed(&mut d, bytes);
            assert_eq!(got.len(), 1, "{want:?}");
            assert_eq!(got[0], (bytes.len() - 1, Err(*want)));
            let s = d.stats();
            assert_eq!(s.packets(), 1);
            assert_eq!(s.frames_ok, 0);
            match want {
                FrameError::BadCrc { .. } => assert_eq!(s.crc_errors, 1),
                FrameError::BadCobs => assert_eq!(s.cobs_errors, 1),
                FrameError::TooLong => assert_eq!(s.too_long, 1),
                _ => assert_eq!(s.other_errors, 1),
            }
            // And the decoder is ready for the next frame.
            let f = frame(9, true);
            let next = feed(&mut d, &wire(&f));
            assert!(next[0].1.as_ref().unwrap().bit_eq(&f), "{want:?}");
            std::println!("{want}");
        }
    }

    #[test]
    fn empty_packets_are_ignored() {
        let f = frame(1, false);
        let mut bytes = std::vec![0, 0, 0];
        bytes.extend(wire(&f));
        bytes.extend([0, 0]);
        bytes.extend(wire(&f));
        let (got, stats) = results(&bytes);
        assert_eq!(got.len(), 2);
        assert_eq!(stats.packets(), 2);
        assert_eq!(stats.frames_ok, 2);
    }

    #[test]
    fn too_long_is_reported_once_and_the_next_frame_decodes() {
        // Binary junk (0xC2 is not ASCII, so none of it is a text line).
        let f = frame(2, true);
        let mut bytes = std::vec![0xC2u8; 1000];
        bytes.push(0);
        bytes.extend(wire(&f));
        let mut d = FrameDecoder::new();
        let got = feed(&mut d, &bytes);
        assert_eq!(got.len(), 2);
        assert_eq!(got[0], (1000, Err(FrameError::TooLong)));
        assert!(got[1].1.as_ref().unwrap().bit_eq(&f));
        assert_eq!(d.stats().too_long, 1);
        // Exactly at capacity is still a packet (not valid COBS: 0xC2 runs past its end).
        let mut bytes = std::vec![0xC2u8; MAX_PACKET_LEN];
        bytes.push(0);
        assert_eq!(results(&bytes).0, std::vec![Err(FrameError::BadCobs)]);
        let mut bytes = std::vec![0xC2u8; MAX_PACKET_LEN + 1];
        bytes.push(0);
        assert_eq!(results(&bytes).0, std::vec![Err(FrameError::TooLong)]);
    }

    #[test]
    fn text_lines_between_delimiters_are_text_not_errors() {
        let f = frame(3, true);
        let mut bytes = b"boot: IMU v2.1 ready\r\n".to_vec();
        bytes.push(0);
        bytes.extend(wire(&f));
        bytes.extend_from_slice(
            b"a much longer log line that runs past the decoder's capacity of 45 bytes\n",
        );
        bytes.push(0);
        let mut d = FrameDecoder::new();
        let got = feed(&mut d, &bytes);
        assert_eq!(got.len(), 3);
        assert_eq!(got[0].1, Err(FrameError::Text));
        assert!(got[1].1.as_ref().unwrap().bit_eq(&f));
        assert_eq!(got[2].1, Err(FrameError::Text));
        let s = d.stats();
        assert_eq!(
            (s.text_lines, s.errors(), s.frames_ok, s.packets()),
            (2, 0, 1, 3)
        );
    }

    #[test]
    fn corrupted_byte_mid_frame_then_resync() {
        let frames: Vec<SampleFrame> = (5..8).map(|i| frame(i, true)).collect();
        let mut bytes: Vec<u8> = frames.iter().flat_map(wire).collect();
        // A data byte in the middle of frame 0's accelerometer values.
        let at = 20;
        assert_ne!(bytes[at], 0);
        bytes[at] = if bytes[at] == 0xFF {
            0x01
        } else {
            bytes[at] ^ 0x10
        };
        assert_ne!(bytes[at], 0);
        let (got, stats) = results(&bytes);
        assert_eq!(got.len(), 3);
        assert!(
            matches!(got[0], Err(FrameError::BadCrc { .. })),
            "{:?}",
            got[0]
        );
        assert!(got[1].as_ref().unwrap().bit_eq(&frames[1]));
        assert!(got[2].as_ref().unwrap().bit_eq(&frames[2]));
        assert_eq!((stats.crc_errors, stats.frames_ok), (1, 2));

        // Corrupting the COBS code byte instead breaks the packet structure.
        let mut bytes: Vec<u8> = frames.iter().flat_map(wire).collect();
        bytes[0] = 0x10;
        let (got, stats) = results(&bytes);
        assert_eq!(got.len(), 3);
        assert!(got[0].is_err());
        assert!(got[1].as_ref().unwrap().bit_eq(&frames[1]));
        assert_eq!(stats.frames_ok, 2);
        assert_eq!(stats.packets(), 3);
    }

    #[test]
    fn dropped_delimiter_merges_two_frames_into_one_error() {
        let frames: Vec<SampleFrame> = (0..3).map(|i| frame(i, i != 1)).collect();
        let mut bytes = Vec::new();
        for (i, f) in frames.iter().enumerate() {
            let mut w = wire(f);
            if i == 0 {
                w.pop();
            }
            bytes.extend(w);
        }
        let (got, stats) = results(&bytes);
        assert_eq!(got.len(), 2);
        assert!(got[0].is_err());
        assert!(got[1].as_ref().unwrap().bit_eq(&frames[2]));
        assert_eq!(stats.frames_ok, 1);
        assert_eq!(stats.packets(), 2);

        // The start of a frame cut short (sender reset) runs into the next frame: the
        // merged packet fits in the buffer and fails a check; the one after decodes.
        let a = frame(5, false);
        let mut bytes = wire(&a)[..10].to_vec();
        bytes.extend(wire(&a));
        bytes.extend(wire(&a));
        let (got, stats) = results(&bytes);
        assert_eq!(got.len(), 2);
        assert!(got[0].is_err());
        assert_ne!(got[0], Err(FrameError::TooLong));
        assert!(got[1].as_ref().unwrap().bit_eq(&a));
        assert_eq!(stats.packets(), 2);
    }

    #[test]
    fn bytes_before_the_first_delimiter_and_chunking() {
        let f = frame(4, true);
        let w = wire(&f);
        // Joining mid-frame: the tail of a frame, then a full frame.
        let mut bytes = w[10..].to_vec();
        bytes.extend(&w);
        let (got, _) = results(&bytes);
        assert_eq!(got.len(), 2);
        assert!(got[0].is_err());
        assert!(got[1].as_ref().unwrap().bit_eq(&f));
        // A partial packet dropped by reset.
        let mut d = FrameDecoder::default();
        feed(&mut d, &w[..20]);
        d.reset();
        assert_eq!(d.buffered_len(), 0);
        let got = feed(&mut d, &w);
        assert_eq!(got.len(), 1);
        assert!(got[0].1.as_ref().unwrap().bit_eq(&f));
    }

    #[test]
    fn garbage_stream_ends_with_counters_and_no_panic() {
        let mut x = 0x1234_5678u32;
        let mut bytes = Vec::new();
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            // Bias towards 0x00 and short packets, sometimes long ones.
            let b = (x >> 24) as u8;
            bytes.push(if x & 0x3F == 0 { 0 } else { b });
        }
        let mut d = FrameDecoder::new();
        let got = feed(&mut d, &bytes);
        let s = d.stats();
        assert_eq!(s.bytes, bytes.len() as u64);
        assert_eq!(s.frames_ok, 0);
        assert_eq!(s.packets() as usize, got.len());
        assert!(
            s.cobs_errors > 0 && s.too_long > 0 && s.other_errors > 0,
            "{s:?}"
        );
    }

    prop_compose! {
        fn arb_frame()(
            seq in any::<u32>(),
            t_us in any::<u64>(),
            acc_code in 0u8..4,
            // Any bit patterns: NaN payloads, infinities, subnormals, -0.0.
            acc in any::<[u32; 3]>(),
            gyro in proptest::option::of((1u8..3, any::<[u32; 3]>())),
        ) -> SampleFrame {
            SampleFrame {
                seq,
                t_us,
                acc_unit: AccUnit::from_code(acc_code).unwrap(),
                acc: acc.map(f32::from_bits),
                gyro: gyro.map(|(c, g)| (GyroUnit::from_code(c).unwrap(), g.map(f32::from_bits))),
            }
        }
    }

    #[derive(Clone, Debug)]
    enum Piece {
        Frame(SampleFrame),
        Garbage(Vec<u8>),
    }

    fn arb_piece() -> impl Strategy<Value = Piece> {
        prop_oneof![
            3 => arb_frame().prop_map(Piece::Frame),
            // Garbage with plenty of 0x00 and magic bytes.
            1 => proptest::collection::vec(any::<u8>(), 0..80).prop_map(|g| Piece::Garbage(
                g.into_iter().map(|b| match b % 8 { 0 => 0, 1 => FRAME_MAGIC, _ => b }).collect()
            )),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 512,
            failure_persistence: None,
            ..ProptestConfig::default()
        })]

        /// Any bytes: no panic, never more than the capacity held, and the counters
        /// agree with what `push` returned.
        #[test]
        fn arbitrary_bytes(
            raw in proptest::collection::vec(any::<u8>(), 0..1500),
            zeros in prop_oneof![Just(0u8), 1u8..40],
        ) {
            // Bytes below `zeros` become delimiters: from 1/256 (long packets) to 1/6.
            let bytes: Vec<u8> = raw.iter().map(|&b| if b < zeros { 0 } else { b }).collect();
            let mut d = FrameDecoder::new();
            let got = feed(&mut d, &bytes);
            let s = d.stats();
            prop_assert_eq!(s.bytes, bytes.len() as u64);
            prop_assert_eq!(s.packets() as usize, got.len());
            prop_assert_eq!(s.frames_ok as usize, got.iter().filter(|r| r.1.is_ok()).count());
            for (i, _) in &got {
                prop_assert_eq!(bytes[*i], 0);
            }
        }

        /// Frames interleaved with garbage, then some bytes flipped: every frame whose
        /// bytes were untouched and that starts right after a 0x00 (or at the start)
        /// decodes bit-exactly at its own delimiter, nothing else decodes, and the
        /// counters add up.
        #[test]
        fn frames_survive_garbage(
            pieces in proptest::collection::vec(arb_piece(), 1..40),
            flips in proptest::collection::vec((any::<proptest::sample::Index>(), 1u8..=255), 0..4),
        ) {
            let mut bytes = Vec::new();
            // (first byte, delimiter index, frame) of each frame.
            let mut spans = Vec::new();
            for p in &pieces {
                match p {
                    Piece::Frame(f) => {
                        let start = bytes.len();
                        bytes.extend(wire(f));
                        spans.push((start, bytes.len() - 1, *f));
                    }
                    Piece::Garbage(g) => bytes.extend(g),
                }
            }
            let mut touched = std::vec![false; bytes.len()];
            if !bytes.is_empty() {
                for (at, x) in &flips {
                    let i = at.index(bytes.len());
                    bytes[i] ^= x;
                    touched[i] = true;
                }
            }
            let intact: Vec<_> = spans
                .iter()
                .filter(|(s, e, _)| {
                    !touched[*s..=*e].iter().any(|&t| t) && (*s == 0 || bytes[s - 1] == 0)
                })
                .collect();
            let mut d = FrameDecoder::new();
            let got = feed(&mut d, &bytes);
            let ok: Vec<_> = got.iter().filter(|(_, r)| r.is_ok()).collect();
            prop_assert_eq!(ok.len(), intact.len());
            for ((i, r), (_, e, f)) in ok.iter().zip(&intact) {
                prop_assert_eq!(*i, *e);
                let g = r.as_ref().unwrap();
                prop_assert!(g.bit_eq(f), "{:?} != {:?}", g, f);
            }
            let s = d.stats();
            prop_assert_eq!(s.frames_ok as usize, intact.len());
            prop_assert_eq!(s.packets() as usize, got.len());
            prop_assert_eq!(s.bytes, bytes.len() as u64);
            prop_assert!(d.buffered_len() <= FrameDecoder::CAPACITY);
        }
    }
}
