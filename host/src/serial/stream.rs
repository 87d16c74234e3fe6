//! The streaming loop of `vestib stream`: read a port, decode, keep each intact sample
//! once, run it through the live pipeline, show and record it; reopen the port when it
//! goes away; stop on Ctrl-C, a sample count or silence, and report the counters.

use super::canals_out::CanalsOut;
use super::decode::{CsvUnits, DecodeCounts, StreamDecoder};
use super::live::{load_scene, LiveHead};
use super::record::{Meta, Recorder};
use super::seq::{SeqTracker, SeqVerdict};
use super::view::{RateMeter, Snapshot, View};
use super::{interrupted, Protocol, SerialError, WireSample};
use crate::motion::CalibrationOverrides;
use serialport::SerialPort;
use std::io::{ErrorKind, IsTerminal, Read};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use vestib_firmware::{AccUnit, GyroUnit};

/// What to stream and how (the settings of `vestib stream`, validated).
#[derive(Clone, Debug)]
pub struct StreamSettings {
    /// The serial port or pseudo-terminal.
    pub port: String,
    /// Baud rate.
    pub baud: u32,
    /// What the device sends.
    pub protocol: Protocol,
    /// Unit of the accelerometer values, over the frames' own (CSV default g).
    pub acc_unit: Option<AccUnit>,
    /// Unit of the gyroscope values, over the frames' own (CSV default deg/s).
    pub gyro_unit: Option<GyroUnit>,
    /// Offsets, sensitivities and placement over the stream's units.
    pub calibration: CalibrationOverrides,
    /// Write every intact sample into this vestib recording.
    pub record: Option<PathBuf>,
    /// Also run this scene's canals live.
    pub scene: Option<PathBuf>,
    /// Write the live canals, one row per sample, in `canals.csv`'s layout.
    pub canals_out: Option<PathBuf>,
    /// Stop after this many intact samples.
    pub max_samples: Option<u64>,
    /// Stop after this many seconds without an intact sample.
    pub idle_timeout_s: Option<f64>,
    /// Give up on a port that went away after this many seconds.
    pub reconnect_timeout_s: f64,
    /// No live view (the report will be printed as JSON); status lines on stderr.
    pub json: bool,
}

/// How a stream ended: the counters, why it stopped, and an error if it stopped on one.
#[derive(Debug)]
pub struct StreamOutcome {
    /// The final counters.
    pub report: StreamReport,
    /// Why it stopped, in words.
    pub why: String,
    /// The recording written and its samples, with `--record`.
    pub recording: Option<(PathBuf, u64)>,
    /// What went wrong, when it ended on an error (the report is still valid).
    pub error: Option<SerialError>,
    /// Whether the view was drawn on a terminal (the report then starts on a new line).
    pub on_terminal: bool,
}

/// Time a read waits for bytes before the loop looks at its clocks.
const READ_TIMEOUT: Duration = Duration::from_millis(100);
/// Time between two attempts to reopen a port that went away.
const REOPEN_EVERY: Duration = Duration::from_millis(500);

/// Why a stream ended.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// Ctrl-C or SIGTERM.
    Interrupted,
    /// `--max-samples` intact samples arrived.
    MaxSamples,
    /// `--idle-timeout-s` passed without an intact sample.
    IdleTimeout,
    /// The port did not come back within `--reconnect-timeout-s`.
    PortGone,
    /// An error (units that cannot be calibrated, a recording that cannot be written).
    Failed,
}

impl StopReason {
    fn describe(&self, a: &StreamSettings) -> String {
        match self {
            StopReason::Interrupted => "interrupted (Ctrl-C or SIGTERM)".into(),
            StopReason::MaxSamples => format!(
                "{} intact samples (--max-samples)",
                a.max_samples.unwrap_or(0)
            ),
            StopReason::IdleTimeout => format!(
                "no intact sample for {} s (--idle-timeout-s)",
                a.idle_timeout_s.unwrap_or(0.0)
            ),
            StopReason::PortGone => format!(
                "{} did not come back within {} s (--reconnect-timeout-s)",
                a.port, a.reconnect_timeout_s
            ),
            StopReason::Failed => "on an error".into(),
        }
    }
}

/// The final counters (`--json` prints them as they are).
#[derive(Clone, Debug, serde::Serialize)]
pub struct StreamReport {
    /// Intact samples kept (after dropping repeats), in arrival order.
    pub samples: u64,
    /// Frames that failed a check (CRC, COBS, magic, version, length, units); always 0
    /// for CSV, whose damaged lines count as stray.
    pub corrupted: u64,
    /// Of those, CRC mismatches.
    pub crc_errors: u64,
    /// CSV lines that were neither samples nor headers.
    pub stray: u64,
    /// Records longer than the decoder holds.
    pub too_long: u64,
    /// CSV header lines.
    pub headers: u64,
    /// Runs of frames missing by sequence number.
    pub seq_gaps: u64,
    /// Frames missing in those runs.
    pub missing_by_seq: u64,
    /// Repeated or out-of-order frames dropped.
    pub duplicates: u64,
    /// Restarts of the device's frame counter.
    pub restarts: u64,
    /// Bytes received.
    pub bytes: u64,
    /// Times the port came back after going away (and delivered data).
    pub reconnects: u64,
    /// Wall-clock time from start to end, s.
    pub duration_s: f64,
    /// Arrival rate of intact samples between the first and the last, Hz.
    pub rate_hz: f64,
    /// Device time from the first to the last intact sample, s.
    pub device_duration_s: f64,
    /// Sample rate in device time, Hz.
    pub device_rate_hz: f64,
    /// Samples written to `--record` (samples whose units differ from the first
    /// sample's are not).
    pub recorded: u64,
    /// Samples with other units or columns than the first (not run or recorded).
    pub layout_mismatches: u64,
    pub stop: StopReason,
    /// Why the canal simulation stopped early, if it did.
    pub canal_error: Option<String>,
}

/// Everything one run of `vestib stream` holds.
struct Session<'a> {
    a: &'a StreamSettings,
    started: Instant,
    decoder: StreamDecoder,
    seq: SeqTracker,
    head: Option<LiveHead>,
    scene: Option<vestib_sim::live::LiveCanals>,
    flags: CalibrationOverrides,
    recorder: Option<Recorder>,
    canals_out: Option<CanalsOut>,
    view: View,
    rate: RateMeter,
    batch: Vec<WireSample>,
    kept: u64,
    reconnects: u64,
    layout_mismatches: u64,
    first: Option<(Instant, f64)>,
    last: Option<(Instant, f64)>,
    /// When the port was lost, while it is away.
    outage_since: Option<Instant>,
    /// The port was reopened and has delivered nothing yet.
    reopened: bool,
    notice: Option<String>,
    fatal: Option<SerialError>,
    /// The first samples, held until [`UNIT_CHECK_S`] of them show whether the data fit
    /// the declared units; `None` once checked.
    pending: Option<Vec<WireSample>>,
}

/// Seconds of samples checked against the declared units before any is recorded.
const UNIT_CHECK_S: f64 = 2.0;

fn open(port: &str, baud: u32) -> serialport::Result<Box<dyn SerialPort>> {
    serialport::new(port, baud).timeout(READ_TIMEOUT).open()
}

fn recording_meta(a: &StreamSettings) -> Meta {
    let mut m: Meta = Vec::new();
    let three = |v: [f64; 3]| format!("{},{},{}", v[0], v[1], v[2]);
    let c = &a.calibration;
    if let Some(v) = c.acc_offset {
        m.push(("acc_offset".into(), three(v)));
    }
    if let Some(v) = c.acc_sensitivity {
        m.push(("acc_sensitivity".into(), three(v)));
    }
    if let Some(p) = &c.placement {
        m.push(("placement".into(), p.clone()));
    }
    m.push(("source".into(), "vestib stream".into()));
    m.push(("port".into(), a.port.clone()));
    m.push(("protocol".into(), a.protocol.name().into()));
    m.push(("baud".into(), a.baud.to_string()));
    m.push((
        "started_utc".into(),
        chrono::Utc::now().format("%Y-%m-%dT%H:%M:%SZ").to_string(),
    ));
    let command: Vec<String> = std::env::args().collect();
    m.push((
        "command".into(),
        command.join(" ").replace(['\n', '\r'], " "),
    ));
    m
}

impl<'a> Session<'a> {
    fn new(a: &'a StreamSettings) -> Result<Self, SerialError> {
        let scene = a.scene.as_deref().map(load_scene).transpose()?;
        let recorder = a
            .record
            .as_deref()
            .map(|p| Recorder::create(p, recording_meta(a)))
            .transpose()?;
        let canals_out = a.canals_out.as_deref().map(CanalsOut::create).transpose()?;
        let csv_units = CsvUnits {
            acc: a.acc_unit.unwrap_or(AccUnit::G),
            gyro: a.gyro_unit.unwrap_or(GyroUnit::DegPerS),
        };
        Ok(Self {
            a,
            started: Instant::now(),
            decoder: StreamDecoder::new(a.protocol, csv_units),
            seq: SeqTracker::default(),
            head: None,
            scene,
            flags: a.calibration.clone(),
            recorder,
            canals_out,
            view: View::new(std::io::stdout().is_terminal() && !a.json),
            rate: RateMeter::default(),
            batch: Vec::new(),
            kept: 0,
            reconnects: 0,
            layout_mismatches: 0,
            first: None,
            last: None,
            outage_since: None,
            reopened: false,
            notice: None,
            fatal: None,
            pending: Some(Vec::new()),
        })
    }

    /// The units of the first samples against their data (at rest 1 g, the gyroscope
    /// as far as gravity tilts): refuse, or with `--force-unit` warn; then the held
    /// samples go on to the pipeline and the recording.
    fn check_pending(&mut self) {
        let Some(pending) = self.pending.take() else {
            return;
        };
        if let Some(first) = pending.first() {
            let layout = first.layout();
            let same: Vec<&WireSample> = pending.iter().filter(|s| s.layout() == layout).collect();
            let rec = crate::recording::Recording {
                source: std::path::PathBuf::from(&self.a.port),
                meta: crate::recording::RecordingMeta {
                    acc_unit: Some(layout.acc_unit),
                    gyro_unit: layout.gyro_unit,
                    ..Default::default()
                },
                t_s: same.iter().map(|s| s.t_s).collect(),
                acc: same.iter().map(|s| s.acc.to_f32().map(f64::from)).collect(),
                gyro: layout.gyro_unit.map(|_| {
                    same.iter()
                        .map(|s| s.gyro.map_or([0.0; 3], |g| g.1.to_f32().map(f64::from)))
                        .collect()
                }),
                ..Default::default()
            };
            let checked = super::live::calibration(&self.a.port, layout, &self.flags)
                .and_then(|cal| crate::motion::checked_units(&rec, &cal, &self.flags));
            match checked {
                Ok(warnings) => {
                    for w in warnings {
                        if let Some(r) = self.recorder.as_mut() {
                            r.note(&w);
                        }
                        self.say(format!("warning: {w}"));
                    }
                }
                Err(e) => {
                    // Never leave a recording whose unit header contradicts its data.
                    if let Some(r) = self.recorder.take() {
                        let path = r.path().to_path_buf();
                        drop(r);
                        let _ = std::fs::remove_file(path);
                    }
                    self.fatal = Some(SerialError::Units {
                        seconds: UNIT_CHECK_S,
                        source: e,
                    });
                    return;
                }
            }
        }
        let now = Instant::now();
        for s in pending {
            self.deliver(s, now);
        }
    }

    /// Bytes from the port.
    fn feed(&mut self, bytes: &[u8]) {
        if self.reopened {
            // The port came back and delivers: that is a reconnect.
            self.reopened = false;
            self.outage_since = None;
            self.reconnects += 1;
            let text = format!("reconnect {}: {} is back", self.reconnects, self.a.port);
            if let Some(r) = self.recorder.as_mut() {
                r.note(&text);
            }
            self.say(text);
        }
        let mut batch = std::mem::take(&mut self.batch);
        self.decoder.feed(bytes, &mut |s| batch.push(s));
        let now = Instant::now();
        let before = self.kept;
        for s in batch.drain(..) {
            if self.done_by_count() || self.fatal.is_some() {
                break;
            }
            self.sample(s, now);
        }
        self.batch = batch;
        self.rate.add(now, self.kept - before);
    }

    /// One intact sample off the wire.
    fn sample(&mut self, mut s: WireSample, now: Instant) {
        if let Some(u) = self.a.acc_unit {
            s.acc_unit = u;
        }
        if let (Some(u), Some(g)) = (self.a.gyro_unit, s.gyro.as_mut()) {
            g.0 = u;
        }
        if let Some(seq) = s.seq {
            match self.seq.check(seq) {
                SeqVerdict::Drop => return,
                SeqVerdict::Restart => {
                    if let Some(r) = self.recorder.as_mut() {
                        r.note(&format!(
                            "restart: the device's frame counter went back to {seq}"
                        ));
                    }
                }
                SeqVerdict::Keep { .. } => {}
            }
        }
        self.kept += 1;
        if self.first.is_none() {
            self.first = Some((now, s.t_s));
        }
        self.last = Some((now, s.t_s));
        if let Some(p) = self.pending.as_mut() {
            let span = p.first().map_or(0.0, |f| s.t_s - f.t_s);
            p.push(s);
            if span >= UNIT_CHECK_S || p.len() >= 20_000 {
                self.check_pending();
            }
            return;
        }
        self.deliver(s, now);
    }

    /// A checked sample to the live pipeline and the recording.
    fn deliver(&mut self, s: WireSample, _now: Instant) {
        if self.fatal.is_some() {
            return;
        }
        if self.head.is_none() {
            match LiveHead::new(&self.a.port, s.layout(), &self.flags, self.scene.take()) {
                Ok(h) => self.head = Some(h),
                Err(e) => {
                    self.fatal = Some(e.into());
                    return;
                }
            }
        }
        if let Some(h) = self.head.as_mut() {
            if h.layout() == s.layout() {
                let step = h.push(&s);
                self.write_canals(step);
            } else {
                self.layout_mismatches += 1;
            }
        }
        if let Some(r) = self.recorder.as_mut() {
            r.push(&s);
        }
    }

    /// A row of `--canals-out` for a step of the live canals.
    fn write_canals(&mut self, step: Option<super::live::CanalStep>) {
        let (Some(step), Some(out), Some(h)) = (step, self.canals_out.as_mut(), self.head.as_ref())
        else {
            return;
        };
        if let Err(e) = out.push(h, step) {
            self.fatal = Some(e);
            self.canals_out = None;
        }
    }

    fn done_by_count(&self) -> bool {
        self.a.max_samples.is_some_and(|n| self.kept >= n)
    }

    /// Why to stop now, if it is time.
    fn stop_reason(&self) -> Option<StopReason> {
        if interrupted() {
            return Some(StopReason::Interrupted);
        }
        if self.done_by_count() {
            return Some(StopReason::MaxSamples);
        }
        if let Some(idle) = self.a.idle_timeout_s {
            let since = self.last.map(|(t, _)| t).unwrap_or(self.started);
            if since.elapsed().as_secs_f64() >= idle {
                return Some(StopReason::IdleTimeout);
            }
        }
        if let Some(t) = self.outage_since {
            if t.elapsed().as_secs_f64() >= self.a.reconnect_timeout_s {
                return Some(StopReason::PortGone);
            }
        }
        None
    }

    /// A notice: on the terminal view, or as a line on stderr.
    fn say(&mut self, text: String) {
        if !self.view.is_tty() {
            eprintln!("{text}");
        }
        self.notice = Some(text);
    }

    /// The port went away: keep the counts, forget any partial record, and reopen it
    /// every [`REOPEN_EVERY`] until it is back or it is time to stop.
    fn reconnect(&mut self, why: &str) -> Result<Box<dyn SerialPort>, StopReason> {
        self.decoder.reset();
        self.seq.reconnected();
        if self.outage_since.is_none() {
            self.outage_since = Some(Instant::now());
            self.say(format!(
                "{} went away ({why}); reopening it every {} s for up to {} s",
                self.a.port,
                REOPEN_EVERY.as_secs_f64(),
                self.a.reconnect_timeout_s
            ));
        }
        self.reopened = false;
        let mut next_try = Instant::now();
        loop {
            if let Some(r) = self.stop_reason() {
                return Err(r);
            }
            if Instant::now() >= next_try {
                next_try += REOPEN_EVERY;
                if let Ok(p) = open(&self.a.port, self.a.baud) {
                    self.reopened = true;
                    return Ok(p);
                }
            }
            self.tick();
            std::thread::sleep(
                READ_TIMEOUT.min(next_try.saturating_duration_since(Instant::now())),
            );
        }
    }

    /// Periodic work: flush the recording, draw.
    fn tick(&mut self) {
        if let Some(r) = self.recorder.as_mut() {
            if let Err(e) = r.tick() {
                self.fatal = Some(SerialError::RecordWrite {
                    path: r.path().to_path_buf(),
                    source: e,
                });
            }
        }
        let now = Instant::now();
        if self.view.due(now) {
            let canals = self.head.as_ref().map(|h| h.canals()).unwrap_or_default();
            let state = match self.outage_since {
                Some(t) => format!("reconnecting ({:.1} s)", t.elapsed().as_secs_f64()),
                None => "connected".into(),
            };
            let snap = Snapshot {
                port: &self.a.port,
                state,
                elapsed_s: self.started.elapsed().as_secs_f64(),
                head: self.head.as_ref().and_then(|h| h.head()),
                canals: &canals,
                rate_hz: self.rate.rate_hz(now),
                counters: self.counters(),
                recording: self
                    .recorder
                    .as_ref()
                    .map(|r| format!("{} ({} samples)", r.path().display(), r.samples)),
                notice: self.notice.as_deref(),
            };
            self.view.draw(now, &snap);
        }
    }

    fn counters(&self) -> Vec<(&'static str, u64)> {
        let c = self.decoder.counts();
        vec![
            ("samples", self.kept),
            ("corrupted", c.corrupted),
            ("stray", c.stray),
            ("too_long", c.too_long),
            ("seq_gaps", self.seq.seq_gaps),
            ("duplicates", self.seq.duplicates),
            ("bytes", c.bytes),
            ("reconnects", self.reconnects),
        ]
    }

    fn report(&self, stop: StopReason) -> StreamReport {
        let c: DecodeCounts = self.decoder.counts();
        let (rate_hz, device_duration_s, device_rate_hz) = match (self.first, self.last) {
            (Some((w0, t0)), Some((w1, t1))) if self.kept > 1 => {
                let wall = w1.duration_since(w0).as_secs_f64();
                let dev = t1 - t0;
                let per = |d: f64| {
                    if d > 0.0 {
                        (self.kept - 1) as f64 / d
                    } else {
                        0.0
                    }
                };
                (per(wall), dev, per(dev))
            }
            _ => (0.0, 0.0, 0.0),
        };
        StreamReport {
            samples: self.kept,
            corrupted: c.corrupted,
            crc_errors: c.crc_errors,
            stray: c.stray,
            too_long: c.too_long,
            headers: c.headers,
            seq_gaps: self.seq.seq_gaps,
            missing_by_seq: self.seq.missing_by_seq,
            duplicates: self.seq.duplicates,
            restarts: self.seq.restarts,
            bytes: c.bytes,
            reconnects: self.reconnects,
            duration_s: self.started.elapsed().as_secs_f64(),
            rate_hz,
            device_duration_s,
            device_rate_hz,
            recorded: self.recorder.as_ref().map_or(0, |r| r.samples),
            layout_mismatches: self.layout_mismatches
                + self.recorder.as_ref().map_or(0, |r| r.layout_mismatches),
            stop,
            canal_error: self.head.as_ref().and_then(|h| h.canal_error.clone()),
        }
    }
}

/// Streams until it is time to stop (see [`StopReason`]); an error only when the port
/// cannot be opened or the session cannot start (a scene or a recording that cannot be
/// made).
pub fn run(a: &StreamSettings) -> Result<StreamOutcome, SerialError> {
    let mut s = Session::new(a)?;
    let mut port = open(&a.port, a.baud).map_err(|e| SerialError::Open {
        port: a.port.clone(),
        message: e.to_string(),
        hint: Some(
            "`vestib ports` lists the serial ports; `vestib emulate --pty` prints the \
             pseudo-terminal to open"
                .into(),
        ),
    })?;
    super::install_sigint();
    s.view.start();
    if a.protocol == Protocol::Csv && a.acc_unit.is_none() && !a.json {
        s.say(
            "csv: values taken as g and deg/s (say otherwise with --acc-unit, --gyro-unit)".into(),
        );
    }
    let mut buf = vec![0u8; 4096];
    let stop = loop {
        if s.fatal.is_some() {
            break StopReason::Failed;
        }
        if let Some(r) = s.stop_reason() {
            break r;
        }
        let lost = match port.read(&mut buf) {
            Ok(0) => Some("end of file".to_string()),
            Ok(n) => {
                s.feed(&buf[..n]);
                None
            }
            Err(e) if matches!(e.kind(), ErrorKind::TimedOut | ErrorKind::Interrupted) => None,
            Err(e) if e.kind() == ErrorKind::BrokenPipe => Some("hang-up".to_string()),
            Err(e) => Some(e.to_string()),
        };
        if let Some(why) = lost {
            if interrupted() {
                break StopReason::Interrupted;
            }
            drop(port);
            match s.reconnect(&why) {
                Ok(p) => port = p,
                Err(r) => break r,
            }
        }
        s.tick();
    };
    Ok(finish(&mut s, stop))
}

/// Flushes the recording and gathers the outcome.
fn finish(s: &mut Session, stop: StopReason) -> StreamOutcome {
    // A stream shorter than the unit check: check what came.
    s.check_pending();
    // The canals run one sample behind: step them to the last one.
    let last = s.head.as_mut().and_then(LiveHead::finish);
    s.write_canals(last);
    if let Some(Err(e)) = s.canals_out.as_mut().map(CanalsOut::flush) {
        s.fatal.get_or_insert(e);
    }
    let stop = if s.fatal.is_some() && !matches!(stop, StopReason::Failed) {
        StopReason::Failed
    } else {
        stop
    };
    s.tick();
    let flushed = match s.recorder.as_mut() {
        Some(r) => r.flush().map_err(|source| SerialError::RecordWrite {
            path: r.path().to_path_buf(),
            source,
        }),
        None => Ok(()),
    };
    let a = s.a;
    let error = match (&stop, s.fatal.take(), flushed) {
        (StopReason::Failed, Some(f), _) => Some(f),
        (_, _, Err(e)) => Some(e),
        (StopReason::PortGone, _, _) => Some(SerialError::PortGone {
            port: a.port.clone(),
            timeout_s: a.reconnect_timeout_s,
        }),
        _ => None,
    };
    let mut why = stop.describe(a);
    if let (StopReason::IdleTimeout, Some(away)) = (&stop, s.outage_since) {
        why += &format!(
            "; {} had gone away {:.1} s before and not come back (the device or emulator \
             finished; an unplugged device that returns within --reconnect-timeout-s \
             resumes the stream)",
            a.port,
            away.elapsed().as_secs_f64()
        );
    }
    StreamOutcome {
        why,
        report: s.report(stop),
        recording: s
            .recorder
            .as_ref()
            .map(|r| (r.path().to_path_buf(), r.samples)),
        error,
        on_terminal: s.view.is_tty(),
    }
}

/// The report as text.
pub fn describe_report(r: &StreamReport, why: &str) -> String {
    let mut o = format!("stopped: {why}\n");
    let mut line = |k: &str, v: String| o.push_str(&format!("{k:<12} {v}\n"));
    line(
        "samples",
        format!(
            "{} intact ({:.1} s of device time, {:.1} Hz)",
            r.samples, r.device_duration_s, r.device_rate_hz
        ),
    );
    line(
        "corrupted",
        format!("{} (CRC {})", r.corrupted, r.crc_errors),
    );
    line(
        "stray",
        format!("{} lines ({} headers)", r.stray, r.headers),
    );
    line("too long", r.too_long.to_string());
    line(
        "seq gaps",
        format!("{} ({} frames missing)", r.seq_gaps, r.missing_by_seq),
    );
    line("duplicates", r.duplicates.to_string());
    if r.restarts > 0 {
        line("restarts", r.restarts.to_string());
    }
    if r.layout_mismatches > 0 {
        line("other units", r.layout_mismatches.to_string());
    }
    line("bytes", r.bytes.to_string());
    line("reconnects", r.reconnects.to_string());
    line(
        "duration",
        format!(
            "{:.1} s ({:.1} samples/s arriving)",
            r.duration_s, r.rate_hz
        ),
    );
    if let Some(e) = &r.canal_error {
        line("canals", format!("stopped early: {e}"));
    }
    o
}
