//! Live sensors over a serial port. A sample travels:
//!
//! serial bytes -> [`decode`] (vestib frames: COBS + CRC-32C, or CSV lines; damaged
//! records counted and skipped) -> [`seq`] (repeated or reordered frames dropped, gaps
//! counted) -> [`live`] (calibration and one head-motion estimator per sample, and with
//! a scene the canals stepped as samples arrive) -> [`view`] (terminal or status line)
//! and [`record`] (a vestib recording, written as samples arrive).
//!
//! [`stream`] is `vestib stream`, the loop that reads the port, reopens it when it goes
//! away, and stops on Ctrl-C, a sample count or silence. [`emulate`] is `vestib
//! emulate`, a sensor played from a recording into a port or a pseudo-terminal, with
//! damage and disconnections on request and the truth of what it sent. [`ports`] is
//! `vestib ports`.

pub mod canals_out;
pub mod decode;
pub mod emulate;
pub mod live;
pub mod ports;
pub mod record;
pub mod seq;
pub mod stream;
pub mod view;

use std::fmt::Write as _;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Once;
use vestib_firmware::{AccUnit, GyroUnit};

/// What a device sends (`vestib stream --protocol`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Protocol {
    /// vestib's binary frames (firmware `wire::frame`): COBS-delimited, CRC-32C,
    /// with sequence number, device time (us) and units in every frame.
    Frame,
    /// Text lines `t,ax,ay,az[,gx,gy,gz]` (firmware `wire::csv_line`), t in s; header
    /// and stray lines are skipped.
    Csv,
}

crate::named!(Protocol, "protocol", { Frame => "frame", Csv => "csv" });

/// What `vestib emulate` sends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EmulateProtocol {
    /// vestib's binary frames, one per sample.
    Frame,
    /// A header line, then one text line `t,ax,ay,az[,gx,gy,gz]` per sample.
    Csv,
    /// The file's bytes as they are (e.g. a capture of a serial session).
    Raw,
}

crate::named!(EmulateProtocol, "protocol", {
    Frame => "frame",
    Csv => "csv",
    Raw => "raw",
});

/// Three values as they arrived: `f32` from a frame, `f64` from a CSV line. Kept in
/// their own type so that a recording writes them back with the shortest text that
/// reads back to the same bits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Triple {
    F32([f32; 3]),
    F64([f64; 3]),
}

impl Triple {
    /// The values as `f32`, as the firmware stages take them.
    pub fn to_f32(self) -> [f32; 3] {
        match self {
            Triple::F32(v) => v,
            Triple::F64(v) => v.map(|x| x as f32),
        }
    }

    /// Appends `,x,y,z` with Rust's shortest round-trip formatting of the original
    /// type.
    pub fn write_csv(self, out: &mut String) {
        // Writing into a String cannot fail.
        let _ = match self {
            Triple::F32(v) => write!(out, ",{},{},{}", v[0], v[1], v[2]),
            Triple::F64(v) => write!(out, ",{},{},{}", v[0], v[1], v[2]),
        };
    }

    /// Bit-exact equality (NaN equals NaN with the same bits, -0 differs from 0).
    pub fn bit_eq(self, other: Triple) -> bool {
        match (self, other) {
            (Triple::F32(a), Triple::F32(b)) => (0..3).all(|i| a[i].to_bits() == b[i].to_bits()),
            (Triple::F64(a), Triple::F64(b)) => (0..3).all(|i| a[i].to_bits() == b[i].to_bits()),
            _ => false,
        }
    }
}

/// One intact sample as it came off the wire, in the device's units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WireSample {
    /// The frame's sequence number; CSV lines have none.
    pub seq: Option<u32>,
    /// Device time, s (a frame's `t_us` / 1e6, or a CSV line's `t`).
    pub t_s: f64,
    pub acc_unit: AccUnit,
    pub acc: Triple,
    pub gyro: Option<(GyroUnit, Triple)>,
}

impl WireSample {
    /// What columns and units a recording of this sample needs.
    pub fn layout(&self) -> Layout {
        Layout {
            acc_unit: self.acc_unit,
            gyro_unit: self.gyro.map(|(u, _)| u),
        }
    }
}

/// Units and columns of a stream: a recording holds samples of one layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub acc_unit: AccUnit,
    /// `None` without a gyroscope.
    pub gyro_unit: Option<GyroUnit>,
}

/// Why streaming or emulating could not start or go on: what, where, and (in the
/// message) the flag or the fix.
#[derive(Debug, thiserror::Error)]
pub enum SerialError {
    /// The first seconds of the stream do not fit its declared units: nothing recorded.
    #[error("the first {seconds} s of the stream: {source}\n  (nothing was recorded)")]
    Units {
        /// How much of the stream was checked, s.
        seconds: f64,
        /// Which unit the data fit.
        #[source]
        source: crate::motion::MotionError,
    },
    /// Settings that do not fit together; the message names the flag.
    #[error("{0}")]
    Settings(String),
    /// A recording that cannot be sent as asked (units, times).
    #[error("{}: {message}", path.display())]
    Source {
        /// The recording.
        path: std::path::PathBuf,
        /// Why, and what to pass.
        message: String,
    },
    /// A port that cannot be opened.
    #[error("cannot open {port}: {message}{}", hint.as_deref().map(|h| format!("\n  hint: {h}")).unwrap_or_default())]
    Open {
        /// The port.
        port: String,
        /// The system's reason.
        message: String,
        /// What to do.
        hint: Option<String>,
    },
    /// A pseudo-terminal that cannot be made, or a link to it.
    #[error("{0}")]
    Pty(String),
    /// Writing to the port failed.
    #[error("writing: {0}")]
    Write(std::io::Error),
    /// The `--record` file cannot be created.
    #[error(
        "--record {}: cannot create the file: {source}\n  hint: check that the folder \
         exists and that you may write there",
        path.display()
    )]
    Record {
        /// The recording.
        path: std::path::PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// Writing the `--canals-out` file failed while streaming.
    #[error("--canals-out {}: {source}", path.display())]
    CanalsWrite {
        /// The file.
        path: std::path::PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// Writing the `--record` file failed while streaming.
    #[error("--record {}: {source}", path.display())]
    RecordWrite {
        /// The recording.
        path: std::path::PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The stream's units cannot be calibrated (volts or counts without an offset and
    /// a sensitivity, a bad placement); the message names the flags to pass.
    #[error(transparent)]
    Calibration(#[from] crate::motion::MotionError),
    /// The port went away and did not come back within `--reconnect-timeout-s`.
    #[error("{port} went away and did not come back within {timeout_s} s")]
    PortGone {
        /// The port.
        port: String,
        /// How long vestib waited, s.
        timeout_s: f64,
    },
    /// The `--truth` file cannot be written.
    #[error("--truth {}: {source}", path.display())]
    Truth {
        /// The truth file.
        path: std::path::PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The `--scene` of the live pipeline cannot be read.
    #[error("--scene {}: {source}", path.display())]
    Scene {
        /// The scene file.
        path: std::path::PathBuf,
        /// Why.
        #[source]
        source: vestib_sim::scene::SceneError,
    },
}

/// Set by the Ctrl-C / SIGTERM handler of [`install_sigint`].
static STOP: AtomicBool = AtomicBool::new(false);

/// Whether Ctrl-C was pressed (SIGINT) or the process was asked to end (SIGTERM).
/// [`install_sigint`] sets up the handler.
pub fn interrupted() -> bool {
    STOP.load(Ordering::Relaxed)
}

/// Makes Ctrl-C (and SIGTERM) set a flag that [`interrupted`] reads, instead of killing
/// the process, so that `stream` and `emulate` can end cleanly (flush, report, remove
/// links). The handler is the `ctrlc` crate's (its `termination` feature adds SIGTERM
/// and SIGHUP); installing it more than once is harmless.
pub fn install_sigint() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // Fails only if another handler was installed by someone else; then Ctrl-C
        // ends the process as usual, and the recording was flushed within a second.
        let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::Relaxed));
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triples_print_shortest_round_trip() {
        let mut s = String::new();
        Triple::F32([0.1, -0.0, 1.0e-7]).write_csv(&mut s);
        Triple::F64([0.1, 1.0 / 3.0, -2.5]).write_csv(&mut s);
        assert_eq!(s, ",0.1,-0,0.0000001,0.1,0.3333333333333333,-2.5");
        // The f32 text read as f64 and narrowed is the same f32.
        let back: f64 = "0.0000001".parse().expect("number");
        assert_eq!((back as f32).to_bits(), 1.0e-7f32.to_bits());
        assert!(Triple::F32([0.0; 3]).bit_eq(Triple::F32([0.0; 3])));
        assert!(!Triple::F32([0.0; 3]).bit_eq(Triple::F32([-0.0, 0.0, 0.0])));
    }
}
