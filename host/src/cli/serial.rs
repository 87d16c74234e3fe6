//! The flags of the serial commands (`ports`, `stream`, `emulate`), and their
//! settings.

use super::recording::{read_options, CalibrationArgs, InputArgs};
use super::values::*;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct PortsArgs {
    /// Print the list as JSON (path, kind, vid, pid, manufacturer, product,
    /// serial_number, driver, bus; unknown fields are null).
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct StreamArgs {
    /// The serial port (e.g. /dev/ttyUSB0, /dev/ttyACM0, COM3), a pseudo-terminal
    /// (/dev/pts/N) or a symlink to one (`vestib emulate --link`).
    pub port: String,
    /// Baud rate (ignored by USB CDC devices and pseudo-terminals).
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// What the device sends: `frame` (vestib's COBS frames with CRC-32C, sequence
    /// number and device time) or `csv` (text lines `t,ax,ay,az[,gx,gy,gz]`, t in s).
    #[arg(long, default_value = "frame", value_parser = parse_from_str::<vestib::serial::Protocol>)]
    pub protocol: vestib::serial::Protocol,
    /// Unit of the accelerometer values: g, m/s2, V or counts (V and counts need
    /// --acc-offset and --acc-sensitivity). Default: the frame's own unit; g for CSV.
    #[arg(long, value_name = "UNIT", value_parser = parse_acc_unit)]
    pub acc_unit: Option<vestib_firmware::AccUnit>,
    /// Unit of the gyroscope values: deg/s or rad/s. Default: the frame's own unit;
    /// deg/s for CSV.
    #[arg(long, value_name = "UNIT", value_parser = parse_gyro_unit)]
    pub gyro_unit: Option<vestib_firmware::GyroUnit>,
    /// Keep going when the first seconds do not fit the units (at rest 1 g): a warning
    /// instead of refusing to stream and record.
    #[arg(long)]
    pub force_unit: bool,
    #[command(flatten)]
    pub calibration: CalibrationArgs,
    /// Write every intact sample, as it arrives, into this vestib recording (device
    /// time in s, values as received, exactly); flushed every second, so a killed run
    /// loses at most the last second. `vestib replay FILE` reads it.
    #[arg(long, value_name = "FILE")]
    pub record: Option<PathBuf>,
    /// Also run this scene's canals (cupula and otoconia; its motion is replaced by
    /// the stream) live, and show each cupula's displaced volume, pL.
    #[arg(long, value_name = "SCENE.toml")]
    pub scene: Option<PathBuf>,
    /// With --scene: write the live canals, one row per sample, in the layout and sign
    /// convention of replay's canals.csv (t_s, head_speed_dps, then per canal
    /// <canal>_volume_pl, _apex_um, _equiv_dps; + excites the canal). The canals run one
    /// sample behind the stream (a tilt-only sample's angular velocity comes from the
    /// next one, as in a replay).
    #[arg(long, value_name = "FILE.csv", requires = "scene")]
    pub canals_out: Option<PathBuf>,
    /// Stop after this many intact samples. Default: no limit.
    #[arg(long, value_name = "N")]
    pub max_samples: Option<u64>,
    /// Stop after this many seconds without an intact sample, whether the port is
    /// there or has gone away: the device or emulator has finished. This is a normal
    /// end (exit status 0, counters printed). 0: never.
    #[arg(value_parser = parse_finite, long, value_name = "S", default_value_t = 10.0)]
    pub idle_timeout_s: f64,
    /// When the port goes away, try to reopen it every 0.5 s for this many seconds,
    /// then give up (exit status 1, counters printed, recording kept). Only this is an
    /// error: with an idle timeout shorter than this, a port that goes away and stays
    /// away ends the stream normally at the idle timeout.
    #[arg(value_parser = parse_finite, long, value_name = "S", default_value_t = 30.0)]
    pub reconnect_timeout_s: f64,
    /// Print the final counters as JSON (and no live view; status lines go to stderr).
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct EmulateArgs {
    /// The serial port to write to (e.g. a USB adapter looped to another). Not with
    /// --pty.
    pub port: Option<String>,
    /// The recording to play (any layout `vestib motion` reads), or with `--protocol
    /// raw` any file, sent byte for byte.
    #[arg(long, value_name = "FILE")]
    pub recording: PathBuf,
    #[command(flatten)]
    pub input: InputArgs,
    /// What to send: `frame` (vestib COBS frames), `csv` (text lines) or `raw` (the
    /// file's bytes as they are, e.g. a capture, at --baud / 10 bytes per second).
    #[arg(long, default_value = "frame", value_parser = parse_from_str::<vestib::serial::EmulateProtocol>)]
    pub protocol: vestib::serial::EmulateProtocol,
    /// Baud rate of --port (and the pace of `--protocol raw`).
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// Speed-up over the recording's own timing: 1 = real time, 10 = ten times faster,
    /// 0 = as fast as the reader takes it.
    #[arg(value_parser = parse_finite, long, value_name = "K", default_value_t = 1.0)]
    pub rate_x: f64,
    /// Damage, probability P: each byte has a bit flipped with probability P and is
    /// dropped with probability P/2; before each sample a stray text line is inserted
    /// with probability P.
    #[arg(value_parser = parse_finite, long, value_name = "P", default_value_t = 0.0)]
    pub corrupt: f64,
    /// Seed of the damage (the same seed damages the same bytes).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Create a pseudo-terminal pair and write to its master; the slave path (what
    /// `vestib stream` opens) is printed as the first line on stdout.
    #[arg(long)]
    pub pty: bool,
    /// With --pty: also make PATH a symlink to the slave, replaced atomically when a
    /// reconnect makes a new pair, and removed at the end.
    #[arg(long, value_name = "PATH")]
    pub link: Option<PathBuf>,
    /// Drop the connection after this many seconds (with --pty both ends are closed,
    /// so the reader sees a hang-up and what it had not read yet is lost).
    #[arg(value_parser = parse_finite, long, value_name = "T")]
    pub disconnect_after_s: Option<f64>,
    /// Seconds between dropping the connection and coming back (a new pair with
    /// --pty), then playing on from the next sample.
    #[arg(value_parser = parse_finite, long, value_name = "D", default_value_t = 1.0)]
    pub reconnect_after_s: f64,
    /// How many times to drop the connection, each --disconnect-after-s after the
    /// last (re)connection.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub disconnects: u32,
    /// Insert a stray text line (a device's log message) before every Nth sample.
    #[arg(long, value_name = "N")]
    pub stray_every: Option<u64>,
    /// Send every Nth sample's frame twice (duplicates the reader must drop).
    #[arg(long, value_name = "N")]
    pub repeat_every: Option<u64>,
    /// CSV: no header line at the start (and after each reconnect).
    #[arg(long)]
    pub no_header: bool,
    /// Write every sample sent to this CSV: seq, t_s, values as sent, and whether it
    /// can arrive intact (none of its bytes, nor the delimiter before it, damaged) or
    /// was lost in a dropped connection.
    #[arg(long, value_name = "FILE")]
    pub truth: Option<PathBuf>,
    /// At the end, wait up to this many seconds for the reader to take what is still
    /// buffered before closing.
    #[arg(value_parser = parse_finite, long, value_name = "S", default_value_t = 5.0)]
    pub linger_s: f64,
    /// Print the final report as JSON (one object, after the slave path with --pty).
    #[arg(long)]
    pub json: bool,
}

impl EmulateArgs {
    /// The validated settings of `vestib emulate`.
    pub fn settings(&self) -> Result<crate::commands::emulate::Emulate, String> {
        let settings = vestib::serial::emulate::EmulateSettings {
            port: self.port.clone(),
            protocol: self.protocol,
            baud: self.baud,
            rate_x: self.rate_x,
            corrupt: self.corrupt,
            seed: self.seed,
            pty: self.pty,
            link: self.link.clone(),
            disconnect_after_s: self.disconnect_after_s,
            reconnect_after_s: self.reconnect_after_s,
            disconnects: self.disconnects,
            stray_every: self.stray_every,
            repeat_every: self.repeat_every,
            no_header: self.no_header,
            truth: self.truth.clone(),
            linger_s: self.linger_s,
        };
        settings.validate().map_err(|e| e.to_string())?;
        Ok(crate::commands::emulate::Emulate {
            recording: self.recording.clone(),
            read: read_options(&self.input)?,
            settings,
            json: self.json,
        })
    }
}

impl StreamArgs {
    /// The validated settings of `vestib stream`.
    pub fn settings(&self) -> Result<vestib::serial::stream::StreamSettings, String> {
        let c = &self.calibration;
        if let Some(p) = &c.placement {
            vestib_firmware::AxisRemap::parse(p).map_err(|e| format!("--placement `{p}`: {e}"))?;
        }
        check_seconds("--idle-timeout-s", Some(self.idle_timeout_s))?;
        check_seconds("--reconnect-timeout-s", Some(self.reconnect_timeout_s))?;
        Ok(vestib::serial::stream::StreamSettings {
            port: self.port.clone(),
            baud: self.baud,
            protocol: self.protocol,
            acc_unit: self.acc_unit,
            gyro_unit: self.gyro_unit,
            calibration: vestib::motion::CalibrationOverrides {
                acc_offset: c.acc_offset,
                acc_sensitivity: c.acc_sensitivity,
                placement: c.placement.clone(),
                force_unit: self.force_unit,
                ..Default::default()
            },
            record: self.record.clone(),
            scene: self.scene.clone(),
            canals_out: self.canals_out.clone(),
            max_samples: self.max_samples,
            idle_timeout_s: (self.idle_timeout_s > 0.0).then_some(self.idle_timeout_s),
            reconnect_timeout_s: self.reconnect_timeout_s,
            json: self.json,
        })
    }
}
