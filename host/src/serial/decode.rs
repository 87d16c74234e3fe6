//! Bytes off the wire -> intact samples, with counts of everything else. One decoder
//! per protocol from `vestib_firmware::wire`, fed one byte at a time; a bad record is
//! counted and skipped and the next one decodes (the firmware decoders resynchronize at
//! the next delimiter).

use super::{Protocol, Triple, WireSample};
use vestib_firmware::wire::csv_line::{CsvLineParser, LineEvent};
use vestib_firmware::wire::frame::FrameDecoder;
use vestib_firmware::{AccUnit, GyroUnit};

/// Longest CSV line kept, bytes (longer ones are counted as too long): room for seven
/// full-precision `f64` fields.
pub(crate) const CSV_LINE_CAP: usize = 256;

/// What the decoders have seen, summed over reconnects.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct DecodeCounts {
    /// Bytes received.
    pub bytes: u64,
    /// Intact samples decoded (before dropping repeats).
    pub samples: u64,
    /// Frames that failed a check (CRC, COBS, magic, version, length, unit code). CSV
    /// lines carry no check: a damaged one counts as stray, or goes unnoticed.
    pub corrupted: u64,
    /// Of those, CRC mismatches.
    pub crc_errors: u64,
    /// CSV: lines that are neither a sample nor a header (boot messages, damaged lines).
    pub stray: u64,
    /// CSV header lines.
    pub headers: u64,
    /// Records longer than the decoder holds (a lost delimiter, or not this protocol).
    pub too_long: u64,
}

impl DecodeCounts {
    fn add(&mut self, o: &DecodeCounts) {
        self.bytes += o.bytes;
        self.samples += o.samples;
        self.corrupted += o.corrupted;
        self.crc_errors += o.crc_errors;
        self.stray += o.stray;
        self.headers += o.headers;
        self.too_long += o.too_long;
    }
}

/// Units CSV lines are in, as they do not say (`--acc-unit`, `--gyro-unit`).
#[derive(Clone, Copy, Debug)]
pub struct CsvUnits {
    pub acc: AccUnit,
    pub gyro: GyroUnit,
}

enum Inner {
    Frame(FrameDecoder),
    Csv(Box<CsvLineParser<CSV_LINE_CAP>>, CsvUnits),
}

/// A protocol's decoder whose counts survive [`StreamDecoder::reset`].
pub struct StreamDecoder {
    inner: Inner,
    /// Counts of decoders before the last reset.
    before: DecodeCounts,
}

impl StreamDecoder {
    pub fn new(protocol: Protocol, csv_units: CsvUnits) -> Self {
        let inner = match protocol {
            Protocol::Frame => Inner::Frame(FrameDecoder::new()),
            Protocol::Csv => Inner::Csv(Box::new(CsvLineParser::new()), csv_units),
        };
        Self {
            inner,
            before: DecodeCounts::default(),
        }
    }

    /// Feeds `bytes`, calling `on_sample` for each intact sample in order.
    pub fn feed(&mut self, bytes: &[u8], on_sample: &mut dyn FnMut(WireSample)) {
        match &mut self.inner {
            Inner::Frame(d) => {
                for &b in bytes {
                    if let Some(Ok(f)) = d.push(b) {
                        on_sample(WireSample {
                            seq: Some(f.seq),
                            t_s: f.t_us as f64 / 1e6,
                            acc_unit: f.acc_unit,
                            acc: Triple::F32(f.acc),
                            gyro: f.gyro.map(|(u, g)| (u, Triple::F32(g))),
                        });
                    }
                }
            }
            Inner::Csv(p, units) => {
                for &b in bytes {
                    if let Some(LineEvent::Sample(s)) = p.push(b) {
                        on_sample(WireSample {
                            seq: None,
                            t_s: s.t,
                            acc_unit: units.acc,
                            acc: Triple::F64(s.acc),
                            gyro: s.gyro.map(|g| (units.gyro, Triple::F64(g))),
                        });
                    }
                }
            }
        }
    }

    /// Forgets a partial record (after a reconnect: what was cut off never completes),
    /// keeping the counts.
    pub fn reset(&mut self) {
        self.before.add(&self.current());
        match &mut self.inner {
            Inner::Frame(d) => *d = FrameDecoder::new(),
            Inner::Csv(p, _) => **p = CsvLineParser::new(),
        }
    }

    fn current(&self) -> DecodeCounts {
        match &self.inner {
            Inner::Frame(d) => {
                let s = d.stats();
                DecodeCounts {
                    bytes: s.bytes,
                    samples: s.frames_ok as u64,
                    corrupted: (s.crc_errors + s.cobs_errors + s.other_errors) as u64,
                    crc_errors: s.crc_errors as u64,
                    stray: s.text_lines as u64,
                    headers: 0,
                    too_long: s.too_long as u64,
                }
            }
            Inner::Csv(p, _) => {
                let s = p.stats();
                DecodeCounts {
                    bytes: s.bytes,
                    samples: s.samples as u64,
                    corrupted: 0,
                    crc_errors: 0,
                    stray: s.stray as u64,
                    headers: s.headers as u64,
                    too_long: s.too_long as u64,
                }
            }
        }
    }

    /// Everything seen so far, over all resets.
    pub fn counts(&self) -> DecodeCounts {
        let mut c = self.before;
        c.add(&self.current());
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vestib_firmware::wire::frame::{encode_frame, SampleFrame, MAX_ENCODED_LEN};

    fn frame(seq: u32) -> Vec<u8> {
        let f = SampleFrame {
            seq,
            t_us: 5_000 * seq as u64,
            acc_unit: AccUnit::G,
            acc: [0.1, -0.2, 0.98],
            gyro: Some((GyroUnit::DegPerS, [1.5, 0.0, -3.25])),
        };
        let mut buf = [0u8; MAX_ENCODED_LEN];
        let n = encode_frame(&f, &mut buf).expect("encodes");
        buf[..n].to_vec()
    }

    fn units() -> CsvUnits {
        CsvUnits {
            acc: AccUnit::G,
            gyro: GyroUnit::DegPerS,
        }
    }

    #[test]
    fn frames_decode_and_damage_is_counted() {
        let mut bytes = frame(0);
        let mut bad = frame(1);
        bad[5] ^= 0x10;
        bytes.extend(bad);
        bytes.extend(frame(2));
        let mut d = StreamDecoder::new(Protocol::Frame, units());
        let mut got = Vec::new();
        // In two chunks that split a frame.
        d.feed(&bytes[..40], &mut |s| got.push(s));
        d.feed(&bytes[40..], &mut |s| got.push(s));
        assert_eq!(
            got.iter().map(|s| s.seq).collect::<Vec<_>>(),
            [Some(0), Some(2)]
        );
        assert_eq!(got[1].t_s, 0.01);
        assert!(got[0].acc.bit_eq(Triple::F32([0.1, -0.2, 0.98])));
        let c = d.counts();
        assert_eq!(
            (c.samples, c.corrupted, c.bytes),
            (2, 1, bytes.len() as u64)
        );
    }

    #[test]
    fn reset_drops_the_partial_record_and_keeps_counts() {
        let mut d = StreamDecoder::new(Protocol::Csv, units());
        let mut got = Vec::new();
        d.feed(b"t,ax,ay,az\nhello\n0.005,0.1,0.2,1\n0.01,0.1", &mut |s| {
            got.push(s)
        });
        d.reset();
        d.feed(b"0.015,0.1,0.2,1\n", &mut |s| got.push(s));
        assert_eq!(got.len(), 2);
        assert_eq!(got[1].t_s, 0.015);
        assert!(got[0].acc.bit_eq(Triple::F64([0.1, 0.2, 1.0])));
        let c = d.counts();
        assert_eq!((c.samples, c.stray, c.headers), (2, 1, 1));
    }
}
