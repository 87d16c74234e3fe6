//! A vestib recording written as samples arrive (the format of
//! `crate::recording::write_vestib_csv`, which `vestib replay` reads): the tag and
//! metadata when the first sample shows the units, then one line per intact sample in
//! arrival order, device time in s and values with Rust's shortest round-trip text,
//! so they read back bit for bit. Events (reconnects, counter restarts) go in as `#`
//! comment lines, which readers skip.
//!
//! Lines are collected in memory and written whole at least once a second
//! (`FLUSH_EVERY`): a killed process loses at most the last second and never leaves a
//! half-written line behind.

use super::{Layout, SerialError, WireSample};
use crate::recording::VESTIB_FORMAT_TAG;
use std::fmt::Write as _;
use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Longest time lines stay in memory before they are written.
pub(crate) const FLUSH_EVERY: Duration = Duration::from_secs(1);
/// Pending bytes that trigger a write before the second is up.
const FLUSH_BYTES: usize = 1 << 16;

/// Metadata of the recording besides the units: `(key, value)` pairs written as `#
/// key: value`, in order. Known keys (`acc_offset`, `placement`, ...) must hold values
/// the reader accepts; others are kept as extra metadata.
pub type Meta = Vec<(String, String)>;

/// Writes a recording incrementally.
pub struct Recorder {
    path: PathBuf,
    file: File,
    meta: Meta,
    /// The layout of the header, once written.
    layout: Option<Layout>,
    pending: String,
    last_flush: Instant,
    /// Samples written (or pending).
    pub samples: u64,
    /// Samples not recorded because their units or columns differ from the first's.
    pub layout_mismatches: u64,
}

impl Recorder {
    /// Creates (truncates) `path`; nothing is written before the first sample.
    pub fn create(path: &Path, meta: Meta) -> Result<Self, SerialError> {
        let file = File::create(path).map_err(|source| SerialError::Record {
            path: path.to_path_buf(),
            source,
        })?;
        for (k, v) in &meta {
            debug_assert!(!k.is_empty() && !v.contains(['\n', '\r']), "{k}: {v}");
        }
        Ok(Self {
            path: path.to_path_buf(),
            file,
            meta,
            layout: None,
            pending: String::new(),
            last_flush: Instant::now(),
            samples: 0,
            layout_mismatches: 0,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn header(&mut self, layout: Layout) {
        let p = &mut self.pending;
        let _ = writeln!(p, "{VESTIB_FORMAT_TAG} v1");
        let _ = writeln!(p, "# acc_unit: {}", layout.acc_unit.name());
        if let Some(u) = layout.gyro_unit {
            let _ = writeln!(p, "# gyro_unit: {}", u.name());
        }
        for (k, v) in &self.meta {
            let v = v.trim();
            if v.is_empty() {
                let _ = writeln!(p, "# {k}:");
            } else {
                let _ = writeln!(p, "# {k}: {v}");
            }
        }
        p.push_str(match layout.gyro_unit {
            Some(_) => "t_s,ax,ay,az,gx,gy,gz\n",
            None => "t_s,ax,ay,az\n",
        });
        self.layout = Some(layout);
    }

    /// Adds a sample; returns whether it was recorded (its layout matches the first
    /// sample's).
    pub fn push(&mut self, s: &WireSample) -> bool {
        let layout = s.layout();
        match self.layout {
            None => self.header(layout),
            Some(l) if l != layout => {
                self.layout_mismatches += 1;
                return false;
            }
            Some(_) => {}
        }
        let _ = write!(self.pending, "{}", s.t_s);
        s.acc.write_csv(&mut self.pending);
        if let Some((_, g)) = s.gyro {
            g.write_csv(&mut self.pending);
        }
        self.pending.push('\n');
        self.samples += 1;
        true
    }

    /// A `# text` comment line (after the header; before it, nothing is written).
    pub fn note(&mut self, text: &str) {
        if self.layout.is_some() {
            let text = text.replace(['\n', '\r'], " ");
            let _ = writeln!(self.pending, "# {text}");
        }
    }

    /// Writes what is pending if a second has passed or much is waiting.
    pub fn tick(&mut self) -> io::Result<()> {
        if self.last_flush.elapsed() >= FLUSH_EVERY || self.pending.len() >= FLUSH_BYTES {
            self.flush()?;
        }
        Ok(())
    }

    /// Writes what is pending, whole lines in one write.
    pub fn flush(&mut self) -> io::Result<()> {
        self.last_flush = Instant::now();
        if self.pending.is_empty() {
            return Ok(());
        }
        self.file.write_all(self.pending.as_bytes())?;
        self.pending.clear();
        self.file.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::{read_recording, ReadOptions};
    use crate::serial::Triple;
    use vestib_firmware::{AccUnit, GyroUnit};

    #[test]
    fn reads_back_bit_for_bit() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("live.csv");
        let meta = vec![
            ("placement".to_string(), "+x,-z,+y".to_string()),
            ("port".to_string(), "/dev/pts/7".to_string()),
        ];
        let mut r = Recorder::create(&path, meta).expect("create");
        let values = [0.1f32, -0.0, 1.0e-7, 9.80665, f32::MIN_POSITIVE, 1.0 / 3.0];
        for i in 0..6 {
            let s = WireSample {
                seq: Some(i),
                t_s: 123_456_789_f64 / 1e6 + i as f64 * 0.005,
                acc_unit: AccUnit::G,
                acc: Triple::F32([values[i as usize], 0.5, -1.0]),
                gyro: Some((GyroUnit::DegPerS, Triple::F32([values[5 - i as usize]; 3]))),
            };
            assert!(r.push(&s));
            if i == 2 {
                r.note("reconnect 1");
            }
        }
        let other = WireSample {
            seq: Some(9),
            t_s: 1.0,
            acc_unit: AccUnit::Mps2,
            acc: Triple::F32([0.0; 3]),
            gyro: None,
        };
        assert!(!r.push(&other));
        assert_eq!(r.layout_mismatches, 1);
        r.flush().expect("flush");
        let rec = read_recording(&path, &ReadOptions::default()).expect("reads");
        assert_eq!(rec.t_s.len(), 6);
        assert_eq!(rec.meta.acc_unit, Some(AccUnit::G));
        assert_eq!(rec.meta.gyro_unit, Some(GyroUnit::DegPerS));
        assert_eq!(rec.meta.placement.as_deref(), Some("+x,-z,+y"));
        for i in 0..6 {
            assert_eq!((rec.acc[i][0] as f32).to_bits(), values[i].to_bits());
            let g = rec.gyro.as_ref().expect("gyro")[i];
            assert_eq!((g[2] as f32).to_bits(), values[5 - i].to_bits());
            assert_eq!(rec.t_s[i], 123_456_789_f64 / 1e6 + i as f64 * 0.005);
        }
    }
}
