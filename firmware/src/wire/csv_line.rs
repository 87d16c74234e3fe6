//! Text lines of samples, as hobby and lab devices print them over serial.
//!
//! An Arduino with an ADXL345 or MPU6050 typically prints `t,ax,ay,az` or
//! `t,ax,ay,az,gx,gy,gz` per sample at 115200 baud, sometimes after a header line and
//! between boot messages. [`CsvLineParser`] takes the bytes one at a time and classifies
//! each line:
//!
//! - **Sample**: 4 or 7 fields that all parse as finite numbers: `t, ax, ay, az` and
//!   optionally `gx, gy, gz`, in the device's units (this parser converts nothing).
//! - **Header**: 4 or 7 fields that are all non-numeric identifiers (an ASCII letter or
//!   `_`, then letters, digits or `_ . - / ( ) [ ] ^ *`, e.g. `t,ax,ay,az` or
//!   `time_ms ax[g] ay[g] az[g]`).
//! - **Stray**: anything else: boot messages, `# comments`, a wrong number of fields,
//!   NaN or infinite values, empty fields (`1,,2,3`), bytes that are not UTF-8.
//!
//! Blank lines are ignored. Lines end at `\n` or `\r` (so `\r\n` and a lone `\r` work).
//! Fields are separated by `,` or `;` (with optional spaces around them) or, when a
//! line has neither, by runs of spaces and tabs; one trailing separator (`1,2,3,4,`) is
//! allowed, as is a UTF-8 byte-order mark before the first line.
//!
//! Numbers are parsed from the field text by `core`'s `f64::from_str`, exactly what
//! `str::parse::<f64>()` does on the host, so both give bit-equal values (correctly
//! rounded: `0.1` is the `f64` nearest to 0.1). On an MCU that parser costs some 10-20
//! KiB of flash; it is linked only when this module is used.

use core::str;

/// One parsed sample line, in the device's units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CsvSample {
    /// The first field: the device's time stamp in whatever unit it prints (s, ms, us).
    pub t: f64,
    /// Accelerometer x, y, z in the device's unit and axes.
    pub acc: [f64; 3],
    /// Gyroscope x, y, z in the device's unit and axes, on 7-field lines.
    pub gyro: Option<[f64; 3]>,
}

/// What one line was.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LineEvent {
    /// A sample line.
    Sample(CsvSample),
    /// A header line (column names).
    Header,
    /// A line that was neither.
    Stray {
        /// Length of the line in bytes, without the line end.
        len: usize,
    },
    /// A line longer than the parser's capacity; it was dropped.
    TooLong,
}

/// What a [`CsvLineParser`] has seen. Counters wrap. Every non-blank line adds exactly
/// one to `samples`, `headers`, `stray` or `too_long`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CsvStats {
    /// Sample lines.
    pub samples: u32,
    /// Header lines.
    pub headers: u32,
    /// Stray lines.
    pub stray: u32,
    /// Lines longer than the capacity.
    pub too_long: u32,
    /// Bytes pushed, line ends included.
    pub bytes: u64,
}

impl CsvStats {
    /// All non-blank lines.
    pub const fn lines(&self) -> u32 {
        self.samples
            .wrapping_add(self.headers)
            .wrapping_add(self.stray)
            .wrapping_add(self.too_long)
    }
}

/// Streaming line parser holding at most `CAP` bytes of one line (the line end not
/// counted). Longer lines are dropped up to their line end and reported once, as
/// [`LineEvent::TooLong`]. No allocation. Memory: `CAP + 40` bytes on a 64-bit host
/// (168 for `CsvLineParser<128>`), `CAP + 32` on a 32-bit MCU (160), with `CAP` a
/// multiple of 8.
///
/// # Examples
///
/// A header line and a sample line, fed byte by byte.
///
/// ```
/// use vestib_firmware::wire::csv_line::{CsvLineParser, CsvSample, LineEvent};
///
/// let mut parser = CsvLineParser::<128>::new();
/// let text = b"t,ax,ay,az\r\n0.005,0.01,-0.02,1.0\r\n";
/// let events: Vec<_> = text.iter().filter_map(|&b| parser.push(b)).collect();
/// let sample = CsvSample { t: 0.005, acc: [0.01, -0.02, 1.0], gyro: None };
/// assert_eq!(events, [LineEvent::Header, LineEvent::Sample(sample)]);
/// ```
#[derive(Clone, Debug, Default)]
pub struct CsvLineParser<const CAP: usize> {
    line: heapless::Vec<u8, CAP>,
    /// The current line overflowed `line`; drop bytes up to the line end.
    overflow: bool,
    stats: CsvStats,
}

impl<const CAP: usize> CsvLineParser<CAP> {
    /// Most bytes of one line held.
    pub const CAPACITY: usize = CAP;

    /// An empty parser.
    pub const fn new() -> Self {
        Self {
            line: heapless::Vec::new(),
            overflow: false,
            stats: CsvStats {
                samples: 0,
                headers: 0,
                stray: 0,
                too_long: 0,
                bytes: 0,
            },
        }
    }

    /// Takes one byte. Returns the line's event at a line end (`\n` or `\r`) that ends a
    /// non-blank line, `None` otherwise.
    pub fn push(&mut self, byte: u8) -> Option<LineEvent> {
        self.stats.bytes = self.stats.bytes.wrapping_add(1);
        if byte == b'\n' || byte == b'\r' {
            return self.end_line();
        }
        if !self.overflow && self.line.push(byte).is_err() {
            self.overflow = true;
            self.line.clear();
        }
        None
    }

    /// Ends the last line of a stream that did not end with a line end, as `push(b'\n')`
    /// would (without counting a byte). `None` if nothing was pending.
    pub fn finish(&mut self) -> Option<LineEvent> {
        self.end_line()
    }

    /// Drops the partial line (if any), keeping the counters.
    pub fn reset(&mut self) {
        self.line.clear();
        self.overflow = false;
    }

    /// Bytes of the current line held (0 while an over-long line is being dropped).
    /// Never more than `CAP`.
    pub fn buffered_len(&self) -> usize {
        self.line.len()
    }

    /// The counters so far.
    pub fn stats(&self) -> CsvStats {
        self.stats
    }

    fn end_line(&mut self) -> Option<LineEvent> {
        let event = if self.overflow {
            Some(LineEvent::TooLong)
        } else {
            classify_line(&self.line)
        };
        self.overflow = false;
        self.line.clear();
        let s = &mut self.stats;
        let counter = match event? {
            LineEvent::Sample(_) => &mut s.samples,
            LineEvent::Header => &mut s.headers,
            LineEvent::Stray { .. } => &mut s.stray,
            LineEvent::TooLong => &mut s.too_long,
        };
        *counter = counter.wrapping_add(1);
        event
    }
}

/// Whether `field` is a column name: an ASCII letter or `_`, then letters, digits or
/// `_ . - / ( ) [ ] ^ *`, and not something `f64::from_str` reads (`inf`, `NaN`).
fn is_identifier(field: &str) -> bool {
    let mut bytes = field.bytes();
    let first_ok = matches!(bytes.next(), Some(b) if b.is_ascii_alphabetic() || b == b'_');
    first_ok
        && bytes.all(|b| b.is_ascii_alphanumeric() || b"_.-/()[]^*".contains(&b))
        && field.parse::<f64>().is_err()
}

/// Classifies one line without its line end: `None` for a blank line. What
/// [`CsvLineParser`] does at each line end, usable on whole lines read some other way.
pub(crate) fn classify_line(line: &[u8]) -> Option<LineEvent> {
    let stray = Some(LineEvent::Stray { len: line.len() });
    let Ok(text) = str::from_utf8(line) else {
        return stray;
    };
    let text = text.strip_prefix('\u{feff}').unwrap_or(text).trim();
    if text.is_empty() {
        return None;
    }
    if text.starts_with('#') {
        return stray;
    }
    let delimited = text.contains([',', ';']);
    let text = text.strip_suffix([',', ';']).unwrap_or(text);
    let fields = text
        .split(move |c: char| {
            if delimited {
                c == ',' || c == ';'
            } else {
                c == ' ' || c == '\t'
            }
        })
        .map(str::trim)
        .filter(move |f| delimited || !f.is_empty());
    let mut values = [0.0f64; 7];
    let mut n = 0usize;
    let mut numeric = true;
    let mut names = true;
    for field in fields {
        if n == values.len() {
            return stray;
        }
        match field.parse::<f64>() {
            Ok(v) if v.is_finite() && numeric => values[n] = v,
            _ => numeric = false,
        }
        names = names && is_identifier(field);
        if !numeric && !names {
            return stray;
        }
        n += 1;
    }
    if n != 4 && n != 7 {
        return stray;
    }
    if numeric {
        Some(LineEvent::Sample(CsvSample {
            t: values[0],
            acc: [values[1], values[2], values[3]],
            gyro: (n == 7).then_some([values[4], values[5], values[6]]),
        }))
    } else if names {
        Some(LineEvent::Header)
    } else {
        stray
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::string::String;
    use std::vec::Vec;

    fn events<const CAP: usize>(p: &mut CsvLineParser<CAP>, bytes: &[u8]) -> Vec<LineEvent> {
        let mut out = Vec::new();
        for &b in bytes {
            out.extend(p.push(b));
            assert!(p.buffered_len() <= CAP);
        }
        out.extend(p.finish());
        out
    }

    fn parse_all(text: &str) -> (Vec<LineEvent>, CsvStats) {
        let mut p = CsvLineParser::<128>::new();
        let e = events(&mut p, text.as_bytes());
        (e, p.stats())
    }

    fn acc(t: f64, a: [f64; 3]) -> LineEvent {
        LineEvent::Sample(CsvSample {
            t,
            acc: a,
            gyro: None,
        })
    }

    #[test]
    fn header_samples_and_stray_lines() {
        let text = "ADXL345 boot v1.2\n\
                    # 200 Hz, g\n\
                    t,ax,ay,az\n\
                    0.000,0.01,-0.02,1.00\n\
                    0.005,0.02,-0.01,0.99\n\
                    \n\
                    oops,1,2,3\n\
                    0.010,1e-3,+2.5E2,-.5\n";
        let (e, s) = parse_all(text);
        assert_eq!(
            e,
            std::vec![
                LineEvent::Stray { len: 17 },
                LineEvent::Stray { len: 11 },
                LineEvent::Header,
                acc(0.0, [0.01, -0.02, 1.0]),
                acc(0.005, [0.02, -0.01, 0.99]),
                LineEvent::Stray { len: 10 },
                acc(0.010, [1e-3, 250.0, -0.5]),
            ]
        );
        assert_eq!(
            s,
            CsvStats {
                samples: 3,
                headers: 1,
                stray: 3,
                too_long: 0,
                bytes: text.len() as u64
            }
        );
        assert_eq!(s.lines(), 7);
    }

    #[test]
    fn headers_of_several_spellings() {
        for h in [
            "time,ax,ay,az",
            "timestamp;acc_x;acc_y;acc_z",
            "t_ms ax[g] ay[g] az[g]",
            "t, ax(m/s^2), ay(m/s^2), az(m/s^2), gx, gy, gz",
            "TIME\tAX\tAY\tAZ",
        ] {
            assert_eq!(classify_line(h.as_bytes()), Some(LineEvent::Header), "{h}");
        }
        // Wrong count, a number among names, NaN spelled as a name: stray.
        for s in [
            "t,ax,ay",
            "t,ax,ay,az,temp",
            "t,ax,1,az",
            "nan,inf,ax,ay",
            "t,ax,ay,az!",
        ] {
            assert!(
                matches!(classify_line(s.as_bytes()), Some(LineEvent::Stray { .. })),
                "{s}"
            );
        }
    }

    #[test]
    fn crlf_and_lone_cr() {
        let (e, s) = parse_all("t,ax,ay,az\r\n1,2,3,4\r\n5,6,7,8\r9,10,11,12");
        assert_eq!(
            e,
            std::vec![
                LineEvent::Header,
                acc(1.0, [2.0, 3.0, 4.0]),
                acc(5.0, [6.0, 7.0, 8.0]),
                acc(9.0, [10.0, 11.0, 12.0]),
            ]
        );
        assert_eq!(s.lines(), 4);
    }

    #[test]
    fn separators() {
        let want = acc(12.5, [0.25, -1.0, 9.81]);
        for line in [
            "12.5,0.25,-1,9.81",
            "12.5, 0.25, -1, 9.81",
            "12.5;0.25;-1;9.81",
            "12.5 0.25 -1 9.81",
            "  12.5\t0.25   -1\t\t9.81  ",
            "12.5,0.25,-1,9.81,",
            "\u{feff}12.5,0.25,-1,9.81",
        ] {
            assert_eq!(classify_line(line.as_bytes()), Some(want), "{line:?}");
        }
        for line in ["12.5,,0.25,-1,9.81", "12.5,0.25,-1,,", "12.5 0.25,-1 9.81"] {
            assert!(
                matches!(
                    classify_line(line.as_bytes()),
                    Some(LineEvent::Stray { .. })
                ),
                "{line:?}"
            );
        }
        assert_eq!(classify_line(b"   \t "), None);
    }

    #[test]
    fn seven_field_lines() {
        let (e, _) = parse_all("t,ax,ay,az,gx,gy,gz\n0.01,0,0,1,10.5,-3,0.125\n1,2,3,4,5,6\n");
        assert_eq!(e.len(), 3);
        assert_eq!(e[0], LineEvent::Header);
        assert_eq!(
            e[1],
            LineEvent::Sample(CsvSample {
                t: 0.01,
                acc: [0.0, 0.0, 1.0],
                gyro: Some([10.5, -3.0, 0.125]),
            })
        );
        assert_eq!(e[2], LineEvent::Stray { len: 11 });
        assert!(matches!(
            classify_line(b"1,2,3,4,5,6,7,8"),
            Some(LineEvent::Stray { len: 15 })
        ));
    }

    #[test]
    fn non_finite_values_are_stray() {
        for line in [
            "1,nan,2,3",
            "1,2,inf,3",
            "1,2,3,-infinity",
            "1e400,0,0,1",
            "1,2,3,NaN",
        ] {
            assert!(
                matches!(
                    classify_line(line.as_bytes()),
                    Some(LineEvent::Stray { .. })
                ),
                "{line}"
            );
        }
        // Subnormal and tiny values are finite samples.
        assert!(matches!(
            classify_line(b"1e-320,0,0,1"),
            Some(LineEvent::Sample(_))
        ));
    }

    #[test]
    fn non_utf8_is_stray_and_the_next_line_parses() {
        let mut bytes = b"1,2,3,4\n".to_vec();
        bytes.extend([0xFF, 0xFE, b',', 0xC3, b'\n']);
        bytes.extend(b"\xE2\x82,1,2,3\n5,6,7,8\n");
        let mut p = CsvLineParser::<64>::new();
        let e = events(&mut p, &bytes);
        assert_eq!(
            e,
            std::vec![
                acc(1.0, [2.0, 3.0, 4.0]),
                LineEvent::Stray { len: 4 },
                LineEvent::Stray { len: 8 },
                acc(5.0, [6.0, 7.0, 8.0]),
            ]
        );
        assert_eq!(p.stats().stray, 2);
    }

    #[test]
    fn too_long_lines_are_dropped_and_reported_once() {
        let mut p = CsvLineParser::<16>::new();
        let mut bytes = b"1,2,3,4\n".to_vec();
        bytes.extend(std::iter::repeat_n(b'x', 100));
        bytes.extend(b"\r\n5,6,7,8\n");
        // Exactly 16 bytes fit; 17 do not.
        bytes.extend(b"1.00000,2,3,4.00\n1.000000,2,3,4.00\n");
        bytes.extend(std::iter::repeat_n(b'7', 40));
        let e = events(&mut p, &bytes);
        assert_eq!(
            e,
            std::vec![
                acc(1.0, [2.0, 3.0, 4.0]),
                LineEvent::TooLong,
                acc(5.0, [6.0, 7.0, 8.0]),
                acc(1.0, [2.0, 3.0, 4.0]),
                LineEvent::TooLong,
                LineEvent::TooLong,
            ]
        );
        let s = p.stats();
        assert_eq!((s.samples, s.too_long, s.lines()), (3, 3, 6));
        assert_eq!(s.bytes, bytes.len() as u64);
        assert_eq!(p.finish(), None);
    }

    #[test]
    fn finish_and_reset() {
        let mut p = CsvLineParser::<32>::default();
        for &b in b"1,2,3" {
            assert_eq!(p.push(b), None);
        }
        p.reset();
        for &b in b"4,5,6,7" {
            assert_eq!(p.push(b), None);
        }
        assert_eq!(p.finish(), Some(acc(4.0, [5.0, 6.0, 7.0])));
        assert_eq!(p.finish(), None);
        assert_eq!(CsvLineParser::<32>::CAPACITY, 32);
    }

    /// The values are the ones `str::parse::<f64>` gives for the same text, bit for bit,
    /// including digits beyond what an `f64` holds.
    #[test]
    fn numbers_match_str_parse_bit_for_bit() {
        let fields = [
            "0.1",
            "-0.0",
            "2.2250738585072011e-308",
            "9007199254740993",
            "1.00000000000000011102230246251565404236316680908203125",
            "123456789012345678901234567890e-10",
            "5e-324",
            "1.7976931348623157e308",
            "+.5",
            "7.",
        ];
        for w in fields.windows(4) {
            let line = w.join(",");
            let Some(LineEvent::Sample(s)) = classify_line(line.as_bytes()) else {
                panic!("{line}");
            };
            let got = [s.t, s.acc[0], s.acc[1], s.acc[2]];
            for (g, f) in got.iter().zip(w) {
                assert_eq!(g.to_bits(), f.parse::<f64>().unwrap().to_bits(), "{f}");
            }
        }
    }

    /// Seven finite values of one of three kinds, from raw bits (cheap to generate):
    /// any finite `f64` (subnormals, 1e308), `f32`-range values, or short decimals.
    fn values(bits: [u64; 7], kind: u8) -> [f64; 7] {
        bits.map(|b| {
            let v = match kind {
                0 => f64::from_bits(b),
                1 => f32::from_bits(b as u32) as f64,
                _ => (b as i64 % 20_000_000) as f64 / 1000.0,
            };
            if v.is_finite() {
                v
            } else {
                -0.0
            }
        })
    }

    /// A sample with the text of its line (shortest round-trip or exponent format).
    fn arb_sample_line() -> impl Strategy<Value = (CsvSample, String)> {
        (
            any::<[u64; 7]>(),
            0u8..3,
            any::<bool>(),
            any::<bool>(),
            0usize..4,
        )
            .prop_map(|(bits, kind, gyro, exp, sep)| {
                let v = values(bits, kind);
                let n = if gyro { 7 } else { 4 };
                let sep = [",", ", ", ";", " \t"][sep];
                let text: Vec<String> = v[..n]
                    .iter()
                    .map(|x| {
                        if exp {
                            std::format!("{x:e}")
                        } else {
                            std::format!("{x}")
                        }
                    })
                    .collect();
                let s = CsvSample {
                    t: v[0],
                    acc: [v[1], v[2], v[3]],
                    gyro: gyro.then_some([v[4], v[5], v[6]]),
                };
                (s, text.join(sep))
            })
    }

    #[derive(Clone, Debug)]
    enum Line {
        Sample(CsvSample, String),
        Garbage(Vec<u8>),
    }

    fn bits(s: &CsvSample) -> Vec<u64> {
        let mut v = std::vec![s.t.to_bits()];
        v.extend(s.acc.map(f64::to_bits));
        v.extend(s.gyro.into_iter().flatten().map(f64::to_bits));
        v
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 512,
            failure_persistence: None,
            ..ProptestConfig::default()
        })]

        /// Any bytes: no panic, never more than `CAP` held, counters consistent.
        #[test]
        fn arbitrary_bytes(
            raw in proptest::collection::vec(any::<u8>(), 0..1500),
            text in any::<bool>(),
        ) {
            // Either raw bytes, or mostly number-like text with line ends.
            const ALPHABET: &[u8] = b"0123456789012345.,,;eE+-  \t\r\n\n\nnaif#tx\xFF\xC3";
            let bytes: Vec<u8> = if text {
                raw.iter().map(|&b| ALPHABET[b as usize % ALPHABET.len()]).collect()
            } else {
                raw
            };
            let mut p = CsvLineParser::<48>::new();
            let e = events(&mut p, &bytes);
            let s = p.stats();
            prop_assert_eq!(s.bytes, bytes.len() as u64);
            prop_assert_eq!(s.lines() as usize, e.len());
            prop_assert_eq!(
                s.samples as usize,
                e.iter().filter(|x| matches!(x, LineEvent::Sample(_))).count()
            );
            for x in &e {
                if let LineEvent::Sample(v) = x {
                    prop_assert!(bits(v).iter().all(|b| f64::from_bits(*b).is_finite()));
                }
            }
        }

        /// Sample lines between garbage lines: every sample line comes back bit-exact,
        /// in order, and the counters add up.
        #[test]
        fn samples_survive_garbage_lines(
            lines in proptest::collection::vec(prop_oneof![
                3 => arb_sample_line().prop_map(|(s, t)| Line::Sample(s, t)),
                1 => proptest::collection::vec(any::<u8>(), 0..200).prop_map(|g| Line::Garbage(
                    g.into_iter().map(|b| if b == b'\n' || b == b'\r' { b' ' } else { b }).collect()
                )),
            ], 0..40),
            crlf in any::<bool>(),
        ) {
            let end: &[u8] = if crlf { b"\r\n" } else { b"\n" };
            let mut bytes = Vec::new();
            let mut want = Vec::new();
            for l in &lines {
                match l {
                    Line::Sample(s, text) => {
                        bytes.extend(text.as_bytes());
                        want.push(*s);
                    }
                    Line::Garbage(g) => bytes.extend(g),
                }
                bytes.extend(end);
            }
            // `{}` writes every digit (1e300 is 301 characters), so a roomy line buffer.
            let mut p = CsvLineParser::<4096>::new();
            let e = events(&mut p, &bytes);
            // Random garbage is practically never 4 or 7 numbers: every sample seen is
            // one that was sent.
            let got: Vec<CsvSample> = e
                .iter()
                .filter_map(|x| match x {
                    LineEvent::Sample(s) => Some(*s),
                    _ => None,
                })
                .collect();
            prop_assert_eq!(got.len(), want.len());
            for (g, w) in got.iter().zip(&want) {
                prop_assert_eq!(bits(g), bits(w));
            }
            let s = p.stats();
            prop_assert_eq!(s.samples as usize, want.len());
            prop_assert_eq!(s.lines() as usize, e.len());
            prop_assert_eq!(s.too_long, 0);
        }
    }
}
