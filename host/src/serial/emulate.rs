//! A sensor played from a recording (`vestib emulate`). Each sample becomes a unit of
//! bytes (a frame, or a CSV line), optionally preceded by a stray text line and
//! followed by a repeat; the bytes are damaged on request ([`Damage`]), paced at the
//! recording's timing (times `--rate-x`), and written to a port or a pseudo-terminal
//! (`Link`), which can be dropped and made anew. The truth of what was sent, and
//! whether each sample can arrive intact, is written with `--truth`.
//!
//! A sample can arrive intact when none of its bytes were damaged and the delimiter
//! before it (the previous record's `0x00` or line end) arrived too: a lost delimiter
//! joins two records into one bad one. A sample is lost with a dropped connection when
//! any of its bytes were still unread in the pseudo-terminal when the pair was closed:
//! the emulator reads them out of its own slave end first, which counts them (a reader
//! racing it for the last bytes can make that count slightly high).

use super::EmulateProtocol;
use crate::recording::Recording;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serialport::SerialPort;
use std::fmt::Write as _;
use std::io::{ErrorKind, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use vestib_firmware::wire::frame::{encode_frame, SampleFrame, MAX_ENCODED_LEN};
use vestib_firmware::{AccUnit, GyroUnit};

/// Stray lines a device might print between samples (none is a header or a sample).
const STRAY_LINES: [&str; 7] = [
    "boot: vestib-imu v0.3 ready",
    "I2C: no ACK from 0x68, retrying",
    "MPU6050 connected",
    "# battery 3.71 V",
    "calibrating gyro... done",
    "WARN fifo overflow",
    "Free RAM: 1432 bytes",
];

/// Bytes per write in `--protocol raw`.
const RAW_CHUNK: usize = 64;
/// Time the reader's queue must stay empty at the end before the link is closed.
const DRAINED_FOR: Duration = Duration::from_millis(200);

use super::SerialError;

/// A failed step of the emulation.
type CmdResult = Result<(), SerialError>;

/// What to play and how (the settings of `vestib emulate`, validated by
/// [`EmulateSettings::validate`]).
#[derive(Clone, Debug)]
pub struct EmulateSettings {
    /// The serial port to write to (not with `pty`).
    pub port: Option<String>,
    /// What to send.
    pub protocol: EmulateProtocol,
    /// Baud rate of the port (and the pace of the raw protocol).
    pub baud: u32,
    /// Speed-up over the recording's timing (0: as fast as the reader takes it).
    pub rate_x: f64,
    /// Probability per byte of a flipped bit (half as likely: a dropped byte).
    pub corrupt: f64,
    /// Seed of the damage.
    pub seed: u64,
    /// Create a pseudo-terminal pair and write to its master.
    pub pty: bool,
    /// With `pty`: a symlink to the slave, kept pointing at the current pair.
    pub link: Option<PathBuf>,
    /// Drop the connection after this many seconds.
    pub disconnect_after_s: Option<f64>,
    /// Seconds between dropping the connection and coming back.
    pub reconnect_after_s: f64,
    /// How many times to drop the connection.
    pub disconnects: u32,
    /// Insert a stray text line before every Nth sample.
    pub stray_every: Option<u64>,
    /// Send every Nth sample's frame twice.
    pub repeat_every: Option<u64>,
    /// CSV: no header line.
    pub no_header: bool,
    /// Write every sample sent, and whether it can arrive intact, to this CSV.
    pub truth: Option<PathBuf>,
    /// At the end, wait up to this many seconds for the reader.
    pub linger_s: f64,
}

impl EmulateSettings {
    /// Checks the settings against each other; the message names the flag.
    pub fn validate(&self) -> Result<(), SerialError> {
        check_args(self)
    }
}

/// What to play: a recording's samples, or a file's bytes as they are.
pub enum Source {
    /// The samples of a recording (frames or CSV lines).
    Recording(Box<Recording>),
    /// Bytes sent as they are (`--protocol raw`).
    Raw(Vec<u8>),
}

/// What the emulator tells the user while it runs.
pub enum Notice<'a> {
    /// How the reader must be told the CSV units.
    CsvHint(&'a str),
    /// The pseudo-terminal's slave path, ready to be opened (with `pty`).
    PtyReady(&'a str),
    /// The connection was dropped on purpose (`disconnect_after_s`).
    Dropped {
        /// Seconds it had been up.
        after_s: f64,
        /// Bytes the reader had not taken, lost with it.
        unread: u64,
        /// Seconds until it comes back.
        back_in_s: f64,
    },
    /// The connection is back, at this path.
    Connected(&'a str),
}

/// One sample to send: its frame or line, and the text of its values for the truth.
struct Encoded {
    bytes: Vec<u8>,
    /// `seq,t_s,ax,...` as sent.
    truth: String,
}

/// The recording, ready to be sent in one protocol.
struct Samples {
    rec: Recording,
    protocol: EmulateProtocol,
    /// Frames: factor and offset to g per axis for volts/counts; `None` sends as is.
    to_g: Option<([f64; 3], [f64; 3])>,
    acc_unit: AccUnit,
    gyro_unit: Option<GyroUnit>,
}

impl Samples {
    fn new(rec: Recording, protocol: EmulateProtocol) -> Result<Self, SerialError> {
        let source = |message: String| SerialError::Source {
            path: rec.source.clone(),
            message,
        };
        let unit = rec.meta.acc_unit;
        let gyro_unit = match (&rec.gyro, rec.meta.gyro_unit) {
            (None, _) => None,
            (Some(_), Some(u)) => Some(u),
            (Some(_), None) if protocol == EmulateProtocol::Csv => Some(GyroUnit::DegPerS),
            (Some(_), None) => {
                return Err(source(
                    "the gyroscope unit is not known, and frames state it; pass --gyro-unit \
                     deg/s|rad/s"
                        .into(),
                ))
            }
        };
        let (acc_unit, to_g) = match (protocol, unit) {
            (EmulateProtocol::Csv, u) => (u.unwrap_or(AccUnit::G), None),
            (_, Some(u @ (AccUnit::G | AccUnit::Mps2))) => (u, None),
            (_, Some(u @ (AccUnit::Volts | AccUnit::AdcCounts))) => {
                match (rec.meta.acc_offset, rec.meta.acc_sensitivity) {
                    (Some(off), Some(sens)) => (AccUnit::G, Some((off, sens))),
                    _ => {
                        return Err(source(format!(
                            "the accelerometer is in {} without its calibration \
                             (acc_offset and acc_sensitivity), so it cannot be sent in g; \
                             send it as --protocol csv (the reader then needs \
                             --acc-offset/--acc-sensitivity), or add the calibration to \
                             the file's metadata",
                            u.name()
                        )))
                    }
                }
            }
            (_, None) => {
                return Err(source(
                    "the accelerometer unit is not known, and frames state it; pass \
                     --acc-unit g|m/s2 (or V|counts with the calibration in the file)"
                        .into(),
                ))
            }
        };
        if protocol == EmulateProtocol::Frame {
            if let Some(i) = rec.t_s.iter().position(|t| !(*t >= 0.0 && t.is_finite())) {
                return Err(source(format!(
                    "sample {} has time {} s; frames carry the device time as unsigned \
                     microseconds",
                    i + 1,
                    rec.t_s[i]
                )));
            }
        }
        Ok(Self {
            rec,
            protocol,
            to_g,
            acc_unit,
            gyro_unit,
        })
    }

    /// What `vestib stream` needs to be told about CSV lines, which carry no units.
    fn csv_hint(&self) -> String {
        let m = &self.rec.meta;
        let mut flags = format!("--protocol csv --acc-unit {}", self.acc_unit.name());
        if let Some(u) = self.gyro_unit {
            let _ = write!(flags, " --gyro-unit {}", u.name());
        }
        if let (AccUnit::Volts | AccUnit::AdcCounts, Some(o), Some(s)) =
            (self.acc_unit, m.acc_offset, m.acc_sensitivity)
        {
            let _ = write!(
                flags,
                " --acc-offset {},{},{} --acc-sensitivity {},{},{}",
                o[0], o[1], o[2], s[0], s[1], s[2]
            );
        }
        format!("emulate: CSV lines carry no units; read them with `vestib stream PORT {flags}`")
    }

    fn len(&self) -> usize {
        self.rec.t_s.len()
    }

    /// The CSV header line.
    fn csv_header(&self) -> &'static [u8] {
        match self.gyro_unit {
            Some(_) => b"t,ax,ay,az,gx,gy,gz\n",
            None => b"t,ax,ay,az\n",
        }
    }

    /// The truth file's header.
    fn truth_header(&self) -> String {
        let mut h = String::from("seq,t_s,ax,ay,az");
        if self.gyro_unit.is_some() {
            h.push_str(",gx,gy,gz");
        }
        h.push_str(",intact,bytes_corrupted,bytes_dropped,lost_at_disconnect,connection\n");
        h
    }

    /// Sample `i` with sequence number `seq`.
    fn encode(&self, i: usize, seq: u32) -> Encoded {
        let rec = &self.rec;
        let mut truth = String::new();
        match self.protocol {
            EmulateProtocol::Frame => {
                let acc: [f32; 3] = core::array::from_fn(|k| {
                    let v = rec.acc[i][k];
                    match self.to_g {
                        Some((off, sens)) => ((v - off[k]) / sens[k]) as f32,
                        None => v as f32,
                    }
                });
                let gyro = rec
                    .gyro
                    .as_ref()
                    .zip(self.gyro_unit)
                    .map(|(g, u)| (u, g[i].map(|v| v as f32)));
                let t_us = (rec.t_s[i] * 1e6).round() as u64;
                let f = SampleFrame {
                    seq,
                    t_us,
                    acc_unit: self.acc_unit,
                    acc,
                    gyro,
                };
                let mut buf = [0u8; MAX_ENCODED_LEN];
                let n = encode_frame(&f, &mut buf).expect("MAX_ENCODED_LEN holds any frame");
                let _ = write!(
                    truth,
                    "{seq},{},{},{},{}",
                    t_us as f64 / 1e6,
                    acc[0],
                    acc[1],
                    acc[2]
                );
                if let Some((_, g)) = gyro {
                    let _ = write!(truth, ",{},{},{}", g[0], g[1], g[2]);
                }
                Encoded {
                    bytes: buf[..n].to_vec(),
                    truth,
                }
            }
            EmulateProtocol::Csv | EmulateProtocol::Raw => {
                let a = rec.acc[i];
                let mut line = format!("{},{},{},{}", rec.t_s[i], a[0], a[1], a[2]);
                if let Some(g) = &rec.gyro {
                    let g = g[i];
                    let _ = write!(line, ",{},{},{}", g[0], g[1], g[2]);
                }
                let _ = write!(truth, "{seq},{line}");
                line.push('\n');
                Encoded {
                    bytes: line.into_bytes(),
                    truth,
                }
            }
        }
    }
}

/// Bit flips and drops, seeded.
pub struct Damage {
    rng: StdRng,
    /// Probability per byte of a flipped bit (and of a stray line per sample).
    p: f64,
    pub bytes_corrupted: u64,
    pub bytes_dropped: u64,
}

/// What [`Damage::apply`] did to one record.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Harm {
    pub corrupted: u32,
    pub dropped: u32,
    /// The last byte (the delimiter) arrived unchanged.
    pub delimiter_ok: bool,
}

impl Harm {
    pub fn none(self) -> bool {
        self.corrupted == 0 && self.dropped == 0
    }
}

impl Damage {
    pub fn new(p: f64, seed: u64) -> Self {
        Self {
            rng: StdRng::seed_from_u64(seed),
            p,
            bytes_corrupted: 0,
            bytes_dropped: 0,
        }
    }

    /// Whether to insert a stray line before this sample (probability p).
    pub fn stray_now(&mut self) -> bool {
        self.p > 0.0 && self.rng.gen::<f64>() < self.p
    }

    pub fn stray_text(&mut self) -> &'static str {
        STRAY_LINES[self.rng.gen_range(0..STRAY_LINES.len())]
    }

    /// `bytes` as they go out: each byte has a bit flipped with probability p, or is
    /// dropped with probability p/2.
    pub fn apply(&mut self, bytes: &[u8], out: &mut Vec<u8>) -> Harm {
        let mut h = Harm {
            delimiter_ok: true,
            ..Harm::default()
        };
        if self.p <= 0.0 {
            out.extend_from_slice(bytes);
            return h;
        }
        for (k, &b) in bytes.iter().enumerate() {
            let r: f64 = self.rng.gen();
            let last = k + 1 == bytes.len();
            if r < self.p {
                out.push(b ^ (1 << self.rng.gen_range(0..8)));
                h.corrupted += 1;
                h.delimiter_ok &= !last;
            } else if r < 1.5 * self.p {
                h.dropped += 1;
                h.delimiter_ok &= !last;
            } else {
                out.push(b);
            }
        }
        self.bytes_corrupted += h.corrupted as u64;
        self.bytes_dropped += h.dropped as u64;
        h
    }
}

/// How a write ended.
enum Written {
    All,
    /// The deadline came first, after this many bytes.
    Deadline(usize),
    Interrupted,
}

/// Where the bytes go: a port, or a pseudo-terminal pair (both ends held, so that it
/// stays raw and alive while no reader has it open).
enum Link {
    Port(Box<dyn SerialPort>),
    #[cfg(unix)]
    Pty {
        master: serialport::TTYPort,
        slave: serialport::TTYPort,
    },
}

impl Link {
    fn open(a: &EmulateSettings) -> Result<(Link, String), SerialError> {
        if a.pty {
            return open_pty(a);
        }
        let port = a.port.as_deref().ok_or_else(|| {
            SerialError::Settings(
                "emulate needs a PORT to write to, or --pty to create a pseudo-terminal".into(),
            )
        })?;
        let p = serialport::new(port, a.baud)
            .timeout(Duration::from_millis(100))
            .open()
            .map_err(|e| SerialError::Open {
                port: port.to_string(),
                message: e.to_string(),
                hint: None,
            })?;
        Ok((Link::Port(p), port.to_string()))
    }

    fn writer(&mut self) -> &mut dyn Write {
        match self {
            Link::Port(p) => p,
            #[cfg(unix)]
            Link::Pty { master, .. } => master,
        }
    }

    /// Writes `bytes`, waiting while the reader is behind, until `deadline`.
    fn write_all(
        &mut self,
        bytes: &[u8],
        deadline: Option<Instant>,
    ) -> Result<Written, SerialError> {
        let mut done = 0;
        while done < bytes.len() {
            if super::interrupted() {
                return Ok(Written::Interrupted);
            }
            if deadline.is_some_and(|d| Instant::now() >= d) {
                return Ok(Written::Deadline(done));
            }
            match self.writer().write(&bytes[done..]) {
                Ok(n) => done += n,
                Err(e) if matches!(e.kind(), ErrorKind::TimedOut | ErrorKind::Interrupted) => {}
                Err(e) if e.kind() == ErrorKind::WouldBlock => {
                    std::thread::sleep(Duration::from_millis(5))
                }
                Err(e) => return Err(SerialError::Write(e)),
            }
        }
        Ok(Written::All)
    }

    /// Before closing a pseudo-terminal: reads out what the reader has not taken yet
    /// (from the slave end this side holds; the kernel's queue and the buffers before
    /// it) and returns how many bytes that was: they are lost with the connection.
    fn take_unread(&mut self) -> Option<u64> {
        match self {
            Link::Port(_) => None,
            #[cfg(unix)]
            Link::Pty { slave, .. } => {
                use std::io::Read;
                slave.set_timeout(Duration::from_millis(20)).ok()?;
                let mut buf = [0u8; 4096];
                let mut n = 0u64;
                while let Ok(k @ 1..) = slave.read(&mut buf) {
                    n += k as u64;
                }
                Some(n)
            }
        }
    }

    /// Bytes written but not yet read on the other side, where that can be known.
    fn unread(&self) -> Option<u32> {
        match self {
            Link::Port(_) => None,
            #[cfg(unix)]
            Link::Pty { slave, .. } => slave.bytes_to_read().ok(),
        }
    }

    /// At the end: waits until the reader has taken everything (up to `max`).
    fn drain(&mut self, max: Duration) {
        let start = Instant::now();
        match self {
            Link::Port(p) => {
                let _ = p.flush();
            }
            #[cfg(unix)]
            Link::Pty { .. } => {
                let mut empty_since: Option<Instant> = None;
                while start.elapsed() < max && !super::interrupted() {
                    match self.unread() {
                        Some(0) => {
                            let t = *empty_since.get_or_insert_with(Instant::now);
                            if t.elapsed() >= DRAINED_FOR {
                                return;
                            }
                        }
                        _ => empty_since = None,
                    }
                    std::thread::sleep(Duration::from_millis(20));
                }
            }
        }
    }
}

#[cfg(unix)]
fn open_pty(a: &EmulateSettings) -> Result<(Link, String), SerialError> {
    let (master, slave) = serialport::TTYPort::pair()
        .map_err(|e| SerialError::Pty(format!("cannot create a pseudo-terminal pair: {e}")))?;
    let path = slave
        .name()
        .ok_or_else(|| SerialError::Pty("the pseudo-terminal has no slave path".into()))?;
    if let Some(link) = &a.link {
        point_link(link, &path).map_err(SerialError::Pty)?;
    }
    Ok((Link::Pty { master, slave }, path))
}

#[cfg(not(unix))]
fn open_pty(_a: &EmulateSettings) -> Result<(Link, String), SerialError> {
    Err(SerialError::Pty(
        "--pty needs a Unix system (pseudo-terminals)".into(),
    ))
}

/// Makes `link` a symlink to `target`, atomically (a new link renamed over the old).
#[cfg(unix)]
fn point_link(link: &Path, target: &str) -> Result<(), String> {
    let name = link
        .file_name()
        .ok_or_else(|| format!("--link {}: not a file path", link.display()))?;
    let tmp = link.with_file_name(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let _ = std::fs::remove_file(&tmp);
    std::os::unix::fs::symlink(target, &tmp)
        .and_then(|_| std::fs::rename(&tmp, link))
        .map_err(|e| format!("--link {}: {e}", link.display()))
}

#[cfg(not(unix))]
fn point_link(link: &Path, _target: &str) -> Result<(), String> {
    Err(format!("--link {}: needs a Unix system", link.display()))
}

/// One line of the truth file, filled in as the sample goes out.
struct TruthRow {
    text: String,
    intact: bool,
    corrupted: u32,
    dropped: u32,
    lost: bool,
    connection: u32,
}

/// The end-of-run report.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct EmulateReport {
    /// Samples sent (each once, not counting repeats).
    pub samples_sent: u64,
    /// Of those, samples that can arrive intact (see the module docs).
    pub samples_intact: u64,
    /// Samples lost with a dropped connection (unread when it was closed).
    pub lost_at_disconnect: u64,
    /// Frames sent a second time (`--repeat-every`).
    pub repeats: u64,
    /// Bytes written.
    pub bytes: u64,
    pub bytes_corrupted: u64,
    pub bytes_dropped: u64,
    pub stray_lines: u64,
    pub disconnects: u32,
    pub duration_s: f64,
    /// The slave path of the last pseudo-terminal, or the port.
    pub path: String,
}

/// The pacing clock: when each sample is due.
struct Pace {
    start: Instant,
    t0_s: f64,
    rate_x: f64,
}

impl Pace {
    fn due(&self, t_s: f64) -> Option<Instant> {
        if self.rate_x <= 0.0 {
            return None;
        }
        let after = ((t_s - self.t0_s) / self.rate_x).max(0.0);
        Some(self.start + Duration::from_secs_f64(after))
    }

    /// Resumes with the sample at `t_s` due now.
    fn rebase(&mut self, t_s: f64) {
        self.start = Instant::now();
        self.t0_s = t_s;
    }
}

/// Sleeps until `until`, in short steps; false if Ctrl-C came first.
fn sleep_until(until: Instant) -> bool {
    loop {
        if super::interrupted() {
            return false;
        }
        let now = Instant::now();
        if now >= until {
            return true;
        }
        std::thread::sleep((until - now).min(Duration::from_millis(50)));
    }
}

/// The sender: link, damage, bookkeeping of what went where.
struct Sender<'a> {
    a: &'a EmulateSettings,
    notify: &'a mut dyn FnMut(Notice),
    /// `None` while the connection is dropped.
    link: Option<Link>,
    path: String,
    damage: Damage,
    connection: u32,
    connected_at: Instant,
    disconnect_at: Option<Instant>,
    /// Whether the last record's delimiter went out unchanged.
    delimiter_ok: bool,
    /// Bytes written on this connection, and for each truth row sent on it, the byte
    /// offset just past its last byte.
    written: u64,
    ends: Vec<(usize, u64)>,
    report: EmulateReport,
    scratch: Vec<u8>,
}

/// What happened to one record.
enum Sent {
    /// Written; its harm.
    Out(Harm),
    /// The connection was dropped (deadline) before it was all written.
    Cut,
    Interrupted,
}

impl<'a> Sender<'a> {
    fn deadline(&self) -> Option<Instant> {
        self.disconnect_at
    }

    /// Damages and writes one record.
    fn send(&mut self, bytes: &[u8]) -> Result<Sent, SerialError> {
        let mut out = std::mem::take(&mut self.scratch);
        out.clear();
        let harm = self.damage.apply(bytes, &mut out);
        let deadline = self.deadline();
        let link = self.link.as_mut().ok_or_else(|| {
            SerialError::Write(std::io::Error::new(
                ErrorKind::NotConnected,
                "the connection is closed",
            ))
        })?;
        let r = link.write_all(&out, deadline)?;
        let n = match r {
            Written::All => out.len(),
            Written::Deadline(n) => n,
            Written::Interrupted => 0,
        };
        self.written += n as u64;
        self.report.bytes += n as u64;
        self.scratch = out;
        Ok(match r {
            Written::All => Sent::Out(harm),
            Written::Deadline(_) => Sent::Cut,
            Written::Interrupted => Sent::Interrupted,
        })
    }

    /// A stray text line (in frame mode followed by a delimiter, as a separate bad
    /// packet). Returns false if the connection was cut meanwhile.
    fn stray(&mut self, frames: bool) -> Result<bool, SerialError> {
        let mut bytes = self.damage.stray_text().as_bytes().to_vec();
        bytes.push(b'\n');
        if frames {
            bytes.push(0);
        }
        self.report.stray_lines += 1;
        Ok(match self.send(&bytes)? {
            Sent::Out(h) => {
                self.delimiter_ok = h.delimiter_ok;
                true
            }
            Sent::Cut | Sent::Interrupted => false,
        })
    }

    /// Drops the connection: marks the rows still unread as lost, closes both ends,
    /// waits, and opens anew.
    fn disconnect(
        &mut self,
        truth: &mut [TruthRow],
        header: Option<&[u8]>,
    ) -> Result<bool, SerialError> {
        let unread = self.link.as_mut().and_then(Link::take_unread).unwrap_or(0);
        let read_up_to = self.written.saturating_sub(unread);
        for &(row, end) in &self.ends {
            if end > read_up_to {
                truth[row].lost = true;
            }
        }
        self.ends.clear();
        self.report.disconnects += 1;
        // Both ends closed: the reader sees a hang-up.
        self.link = None;
        (self.notify)(Notice::Dropped {
            after_s: self.connected_at.elapsed().as_secs_f64(),
            unread,
            back_in_s: self.a.reconnect_after_s,
        });
        if !sleep_until(Instant::now() + Duration::from_secs_f64(self.a.reconnect_after_s)) {
            return Ok(false);
        }
        let (link, path) = Link::open(self.a)?;
        (self.notify)(Notice::Connected(&path));
        self.link = Some(link);
        self.path = path;
        self.connection += 1;
        self.connected_at = Instant::now();
        self.written = 0;
        self.delimiter_ok = true;
        self.disconnect_at = self.next_disconnect();
        if let Some(h) = header {
            if let Sent::Out(harm) = self.send(h)? {
                self.delimiter_ok = harm.delimiter_ok;
            }
        }
        Ok(true)
    }

    fn next_disconnect(&self) -> Option<Instant> {
        let t = self.a.disconnect_after_s?;
        (self.report.disconnects < self.a.disconnects)
            .then(|| self.connected_at + Duration::from_secs_f64(t))
    }
}

fn check_args(a: &EmulateSettings) -> Result<(), SerialError> {
    check_settings(a).map_err(SerialError::Settings)
}

fn check_settings(a: &EmulateSettings) -> Result<(), String> {
    if !(a.rate_x >= 0.0 && a.rate_x.is_finite()) {
        return Err(format!(
            "--rate-x {}: expected a speed-up >= 0 (1 = real time, 0 = as fast as possible)",
            a.rate_x
        ));
    }
    if !(0.0..=0.5).contains(&a.corrupt) {
        return Err(format!(
            "--corrupt {}: expected a probability per byte between 0 and 0.5",
            a.corrupt
        ));
    }
    if a.pty && a.port.is_some() {
        return Err("give either a PORT or --pty, not both".into());
    }
    if a.link.is_some() && !a.pty {
        return Err("--link needs --pty (it points at the pseudo-terminal's slave)".into());
    }
    for (flag, v) in [
        ("--disconnect-after-s", a.disconnect_after_s),
        ("--reconnect-after-s", Some(a.reconnect_after_s)),
        ("--linger-s", Some(a.linger_s)),
    ] {
        if v.is_some_and(|s| !(s >= 0.0 && s.is_finite())) {
            return Err(format!("{flag}: expected a number of seconds >= 0"));
        }
    }
    if a.stray_every == Some(0) || a.repeat_every == Some(0) {
        return Err("--stray-every and --repeat-every count samples: use 1 or more".into());
    }
    if a.protocol == EmulateProtocol::Raw && a.truth.is_some() {
        return Err("--truth lists samples; with --protocol raw there are none".into());
    }
    Ok(())
}

/// Plays `source` into the port or pseudo-terminal, with the damage and the
/// disconnections asked for; writes the truth; returns the report.
pub fn run(
    a: &EmulateSettings,
    source: Source,
    notify: &mut dyn FnMut(Notice),
) -> Result<EmulateReport, SerialError> {
    check_args(a)?;
    let started = Instant::now();
    let (samples, raw) = match source {
        Source::Recording(rec) => (Some(Samples::new(*rec, a.protocol)?), None),
        Source::Raw(bytes) => (None, Some(bytes)),
    };
    if let Some(src) = samples
        .as_ref()
        .filter(|s| s.protocol == EmulateProtocol::Csv)
    {
        notify(Notice::CsvHint(&src.csv_hint()));
    }
    let (link, path) = Link::open(a)?;
    if a.pty {
        notify(Notice::PtyReady(&path));
    }
    super::install_sigint();
    let mut s = Sender {
        a,
        notify,
        link: Some(link),
        path,
        damage: Damage::new(a.corrupt, a.seed),
        connection: 0,
        connected_at: Instant::now(),
        disconnect_at: None,
        delimiter_ok: true,
        written: 0,
        ends: Vec::new(),
        report: EmulateReport::default(),
        scratch: Vec::new(),
    };
    s.disconnect_at = s.next_disconnect();
    let mut truth = Vec::new();
    let outcome = match (&samples, &raw) {
        (Some(src), _) => send_samples(&mut s, src, &mut truth),
        (None, Some(bytes)) => send_raw(&mut s, bytes),
        _ => unreachable!("one source"),
    };
    if let (Ok(()), Some(link)) = (&outcome, s.link.as_mut()) {
        link.drain(Duration::from_secs_f64(a.linger_s));
    }
    s.link = None;
    if let Some(l) = &a.link {
        let _ = std::fs::remove_file(l);
    }
    outcome?;
    s.report.path = s.path.clone();
    s.report.samples_intact = truth.iter().filter(|r| r.intact && !r.lost).count() as u64;
    s.report.lost_at_disconnect = truth.iter().filter(|r| r.lost).count() as u64;
    s.report.bytes_corrupted = s.damage.bytes_corrupted;
    s.report.bytes_dropped = s.damage.bytes_dropped;
    s.report.duration_s = started.elapsed().as_secs_f64();
    if let (Some(p), Some(src)) = (&a.truth, &samples) {
        write_truth(p, src, &truth)?;
    }
    Ok(s.report)
}

/// Plays every sample; fills `truth`.
fn send_samples(s: &mut Sender, src: &Samples, truth: &mut Vec<TruthRow>) -> CmdResult {
    let frames = src.protocol == EmulateProtocol::Frame;
    let header = (!frames && !s.a.no_header).then(|| src.csv_header());
    if let Some(h) = header {
        if let Sent::Out(harm) = s.send(h)? {
            s.delimiter_ok = harm.delimiter_ok;
        }
    }
    let mut pace = Pace {
        start: Instant::now(),
        t0_s: src.rec.t_s[0],
        rate_x: s.a.rate_x,
    };
    let mut i = 0;
    while i < src.len() {
        if let Some(due) = pace.due(src.rec.t_s[i]) {
            let until = s.deadline().map_or(due, |d| d.min(due));
            if !sleep_until(until) {
                return Ok(());
            }
        }
        if s.deadline().is_some_and(|d| Instant::now() >= d) {
            if !s.disconnect(truth, header)? {
                return Ok(());
            }
            pace.rebase(src.rec.t_s[i]);
            continue;
        }
        let n = i as u64 + 1;
        let stray = s.damage.stray_now() || s.a.stray_every.is_some_and(|k| n % k == 0);
        if stray && !s.stray(frames)? {
            continue; // cut: disconnect on the next turn, then send this sample
        }
        let enc = src.encode(i, i as u32);
        let copies = if frames && s.a.repeat_every.is_some_and(|k| n % k == 0) {
            2
        } else {
            1
        };
        let row = truth.len();
        truth.push(TruthRow {
            text: enc.truth,
            intact: false,
            corrupted: 0,
            dropped: 0,
            lost: false,
            connection: s.connection,
        });
        s.report.samples_sent += 1;
        for copy in 0..copies {
            match s.send(&enc.bytes)? {
                Sent::Out(h) => {
                    let r = &mut truth[row];
                    r.intact |= s.delimiter_ok && h.none();
                    r.corrupted += h.corrupted;
                    r.dropped += h.dropped;
                    s.delimiter_ok = h.delimiter_ok;
                    s.ends.push((row, s.written));
                    if copy == 1 {
                        s.report.repeats += 1;
                    }
                }
                Sent::Cut => {
                    truth[row].lost = !truth[row].intact;
                    break;
                }
                Sent::Interrupted => return Ok(()),
            }
        }
        i += 1;
    }
    Ok(())
}

/// Plays a file's bytes as they are, at `--baud` / 10 bytes per second times
/// `--rate-x`.
fn send_raw(s: &mut Sender, bytes: &[u8]) -> CmdResult {
    let bytes_per_s = s.a.baud as f64 / 10.0 * s.a.rate_x;
    let start = Instant::now();
    let mut at = 0;
    while at < bytes.len() {
        if bytes_per_s > 0.0 {
            let due = start + Duration::from_secs_f64(at as f64 / bytes_per_s);
            let until = s.deadline().map_or(due, |d| d.min(due));
            if !sleep_until(until) {
                return Ok(());
            }
        }
        if s.deadline().is_some_and(|d| Instant::now() >= d) {
            if !s.disconnect(&mut [], None)? {
                return Ok(());
            }
            continue;
        }
        let end = (at + RAW_CHUNK).min(bytes.len());
        match s.send(&bytes[at..end])? {
            Sent::Out(_) | Sent::Cut => at = end,
            Sent::Interrupted => return Ok(()),
        }
    }
    Ok(())
}

fn write_truth(path: &PathBuf, src: &Samples, rows: &[TruthRow]) -> CmdResult {
    let mut o = src.truth_header();
    for r in rows {
        let _ = writeln!(
            o,
            "{},{},{},{},{},{}",
            r.text,
            u8::from(r.intact && !r.lost),
            r.corrupted,
            r.dropped,
            u8::from(r.lost),
            r.connection
        );
    }
    std::fs::write(path, o).map_err(|source| SerialError::Truth {
        path: path.clone(),
        source,
    })
}

/// The report as text.
pub fn describe_report(r: &EmulateReport) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "sent         {} samples ({} can arrive intact, {} lost with a dropped connection, {} repeated)",
        r.samples_sent, r.samples_intact, r.lost_at_disconnect, r.repeats
    );
    let _ = writeln!(
        o,
        "bytes        {} ({} corrupted, {} dropped)",
        r.bytes, r.bytes_corrupted, r.bytes_dropped
    );
    let _ = writeln!(o, "stray lines  {}", r.stray_lines);
    let _ = writeln!(o, "disconnects  {}", r.disconnects);
    let _ = writeln!(o, "duration     {:.1} s", r.duration_s);
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damage_rates_and_delimiters() {
        let mut d = Damage::new(0.01, 7);
        let bytes = vec![b'x'; 1000];
        let mut out = Vec::new();
        let mut corrupted = 0;
        let mut dropped = 0;
        for _ in 0..100 {
            out.clear();
            let h = d.apply(&bytes, &mut out);
            corrupted += h.corrupted;
            dropped += h.dropped;
            assert_eq!(out.len() + h.dropped as usize, bytes.len());
        }
        // 100 000 bytes: ~1000 flipped, ~500 dropped.
        assert!((850..1150).contains(&corrupted), "{corrupted}");
        assert!((400..600).contains(&dropped), "{dropped}");
        assert_eq!(d.bytes_corrupted, corrupted as u64);
        let mut clean = Damage::new(0.0, 1);
        out.clear();
        let h = clean.apply(b"abc\n", &mut out);
        assert!(h.none() && h.delimiter_ok);
        assert_eq!(out, b"abc\n");
    }

    #[test]
    fn pacing_and_rebase() {
        let mut p = Pace {
            start: Instant::now(),
            t0_s: 10.0,
            rate_x: 2.0,
        };
        let d = p.due(12.0).expect("paced") - p.start;
        assert_eq!(d, Duration::from_secs(1));
        p.rebase(20.0);
        assert!(p.due(20.0).expect("paced") <= Instant::now());
        p.rate_x = 0.0;
        assert!(p.due(100.0).is_none());
    }
}
