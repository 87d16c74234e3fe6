//! The command line: arguments parsed into one subcommand enum, each handed to its
//! module.

use crate::motion::Method;
use crate::synth::Maneuver;
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "vestib",
    version,
    about = "Vestibular biomechanics from head-worn accelerometers",
    long_about = "vestib turns head-worn accelerometer recordings into head motion (angle, \
                  displacement, orientation) with the methods of Santos (FEUP 2019), and \
                  makes synthetic recordings with ground truth.\n\nConventions: head frame \
                  x nasal, y left, z up; pitch + = nose down (flexion), roll + = right ear \
                  down; earth frame NWU; quaternions rotate head into earth."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Head motion from a recording: pitch, roll, up-vector (+ orientation with a
    /// gyroscope, + angle/displacement with the pendulum method) as CSV, a summary and
    /// an optional plot.
    Motion(MotionArgs),
    /// Write synthetic recordings from a known motion, with ground truth.
    #[command(subcommand)]
    Synth(SynthCommand),
    /// Six-position static calibration: per-axis offset and sensitivity from a
    /// recording of the sensor held still with each axis up and down.
    Calibrate(CalibrateArgs),
    /// Run a canal scene (TOML): cupula deflection per canal, otoconia paths and
    /// events, plots and a summary.
    Simulate(SimulateArgs),
    /// Replay a recorded maneuver through the canal simulator: what each cupula (and,
    /// with --scene, each otoconium) did during it.
    Replay(ReplayArgs),
    /// Error against run time over a ladder of time steps, for every integrator.
    Convergence(ConvergenceArgs),
    /// ActiGraph activity counts from raw acceleration (GT3X, Axivity CWA, ActiLife RAW
    /// CSV or a raw CSV in g), identical to ActiLife's (the open-sourced algorithm).
    Counts(CountsArgs),
    /// Study summaries from epoch files (AGD, ActiLife CSV, `vestib counts` output):
    /// minutes, wear, intensity minutes and MVPA bouts per participant-day and per
    /// participant.
    Epochs(EpochsArgs),
    /// Score Dizziness Handicap Inventory answers: total 0-100, physical, functional
    /// and emotional subscales, severity band; a missing or invalid answer makes that
    /// participant's score missing with the reason.
    Dhi(DhiArgs),
    /// Statistics on any CSV, printed as SPSS lays them out: describe (descriptives and
    /// frequencies), spearman (rank correlation), logit (binary logistic regression
    /// with Hosmer-Lemeshow) and chi2 (crosstab, Pearson, Yates, Fisher).
    Stats(StatsArgs),
    /// The PA/dizziness study report of the thesis (Contribution VI) from `vestib
    /// epochs` participants.csv, DHI answers and participant information.
    Study(StudyArgs),
    /// Write a WAV tone at a computed cupula resonance (a cupula scene's modes.json), for
    /// research on the thesis' sound-therapy hypothesis for cupulolithiasis. A research
    /// tool, not a treatment: untested on people; the sound level at the ear is not
    /// controlled by the file.
    Tone(ToneArgs),
    /// List the serial ports of this machine: path, type (USB, PCI, Bluetooth,
    /// unknown) and, for USB, VID:PID, manufacturer, product and serial number.
    #[command(
        long_about = "List the serial ports of this machine. On Linux the list comes \
                      from sysfs (/sys/class/tty), read directly (vestib is built without \
                      libudev): path, type (USB, PCI, Bluetooth or unknown), and for USB \
                      adapters VID:PID, manufacturer, product and serial number, with the \
                      kernel driver. Legacy ttyS* placeholders of the 8250 driver (no UART \
                      behind them) are left out; pseudo-terminals are never listed."
    )]
    Ports(PortsArgs),
    /// Read a head-worn sensor streaming over a serial port, live: head pitch and roll
    /// (and, with --scene, each cupula), counters of what arrived damaged, and
    /// optionally a vestib recording of every intact sample.
    #[command(
        long_about = "Read a head-worn sensor over a serial port, live. Each intact \
                      sample (a vestib frame with a good CRC, or a complete CSV line \
                      `t,ax,ay,az[,gx,gy,gz]`) goes through the head-motion pipeline \
                      (calibration, then Mahony fusion with a gyroscope or accelerometer tilt \
                      without, as `vestib motion --method auto`) and, with --scene, the \
                      canal simulator. Damaged frames, stray text lines and over-long records \
                      are counted and skipped; frames repeated or out of order are dropped by \
                      sequence number and gaps in the numbering counted. On a terminal the \
                      view redraws in place up to 5 times a second; otherwise a status line \
                      goes to stderr every 5 s. If the port goes away (read error, hang-up), \
                      vestib reopens it every 0.5 s until --reconnect-timeout-s. It ends on \
                      Ctrl-C, after --max-samples intact samples, or after --idle-timeout-s \
                      without one, and prints the counters.\n\n\
                      Units: frames carry their own; CSV lines do not, so say them with \
                      --acc-unit and --gyro-unit (default g and deg/s). g and m/s2 need no \
                      calibration; V and counts need --acc-offset and --acc-sensitivity."
    )]
    Stream(StreamArgs),
    /// Play a recording out of a serial port or a pseudo-terminal as a sensor would
    /// (vestib frames or CSV lines), at its own pace or faster, optionally damaged,
    /// interrupted and written down (--truth), to test `vestib stream` without
    /// hardware.
    #[command(long_about = "Play a recording out of a serial port, or out of a \
                      pseudo-terminal pair that vestib creates (--pty), as a sensor would: \
                      vestib frames (sequence number from 0, device time from the sample \
                      time, units from the recording) or CSV lines `t,ax,ay,az[,gx,gy,gz]` \
                      after a header line. Paced at the recording's own timing, --rate-x \
                      times faster. It can damage the stream (--corrupt), add stray text \
                      lines (--stray-every), repeat frames (--repeat-every), drop the \
                      connection and come back (--disconnect-after-s), and write what it sent \
                      with which samples arrived intact (--truth), to test `vestib stream` \
                      without hardware. With --pty the slave path is the first line printed \
                      on stdout. A report (samples sent, bytes, bytes corrupted and dropped, \
                      stray lines) is printed at the end.")]
    Emulate(EmulateArgs),
}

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
    #[arg(long, default_value = "frame", value_parser = parse_from_str::<crate::serial::Protocol>)]
    pub protocol: crate::serial::Protocol,
    /// Unit of the accelerometer values: g, m/s2, V or counts (V and counts need
    /// --acc-offset and --acc-sensitivity). Default: the frame's own unit; g for CSV.
    #[arg(long, value_name = "UNIT", value_parser = parse_acc_unit)]
    pub acc_unit: Option<vestib_firmware::AccUnit>,
    /// Unit of the gyroscope values: deg/s or rad/s. Default: the frame's own unit;
    /// deg/s for CSV.
    #[arg(long, value_name = "UNIT", value_parser = parse_gyro_unit)]
    pub gyro_unit: Option<vestib_firmware::GyroUnit>,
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
    /// Stop after this many intact samples. Default: no limit.
    #[arg(long, value_name = "N")]
    pub max_samples: Option<u64>,
    /// Stop after this many seconds without an intact sample. Default: never.
    #[arg(long, value_name = "S")]
    pub idle_timeout_s: Option<f64>,
    /// When the port goes away, try to reopen it every 0.5 s for this many seconds,
    /// then give up (exit status 1, counters printed, recording kept).
    #[arg(long, value_name = "S", default_value_t = 30.0)]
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
    #[arg(long, default_value = "frame", value_parser = parse_from_str::<crate::serial::EmulateProtocol>)]
    pub protocol: crate::serial::EmulateProtocol,
    /// Baud rate of --port (and the pace of `--protocol raw`).
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// Speed-up over the recording's own timing: 1 = real time, 10 = ten times faster,
    /// 0 = as fast as the reader takes it.
    #[arg(long, value_name = "K", default_value_t = 1.0)]
    pub rate_x: f64,
    /// Damage, probability P: each byte has a bit flipped with probability P and is
    /// dropped with probability P/2; before each sample a stray text line is inserted
    /// with probability P.
    #[arg(long, value_name = "P", default_value_t = 0.0)]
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
    #[arg(long, value_name = "T")]
    pub disconnect_after_s: Option<f64>,
    /// Seconds between dropping the connection and coming back (a new pair with
    /// --pty), then playing on from the next sample.
    #[arg(long, value_name = "D", default_value_t = 1.0)]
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
    #[arg(long, value_name = "S", default_value_t = 5.0)]
    pub linger_s: f64,
    /// Print the final report as JSON (one object, after the slave path with --pty).
    #[arg(long)]
    pub json: bool,
}

/// Which analysis `vestib stats` runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum StatsTest {
    /// n, mean, SD, median, min, max of numeric columns; frequencies of text columns.
    Describe,
    /// Spearman rank correlation of each --x column with --y (ties averaged).
    Spearman,
    /// Binary logistic regression of --y (0/1 or two labels) on the --x columns.
    Logit,
    /// Crosstab of --x by --y with Pearson chi-square (Yates and Fisher for 2 x 2).
    Chi2,
}

#[derive(Args, Debug)]
pub struct StatsArgs {
    /// The analysis.
    #[arg(value_enum)]
    pub test: StatsTest,
    /// The data: a CSV file with a header line (comma, semicolon or tab).
    pub file: PathBuf,
    /// Column(s): predictors (logit), variables to correlate with --y (spearman), rows
    /// of the crosstab (chi2), variables to describe (describe). Comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    pub x: Vec<String>,
    /// Column: outcome (logit), the other variable (spearman), columns of the crosstab
    /// (chi2). Not used by describe.
    #[arg(long)]
    pub y: Option<String>,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// logit: the value of --y that counts as the event (1), for text outcomes other
    /// than yes/no.
    #[arg(long)]
    pub event: Option<String>,
    /// logit: groups of the Hosmer-Lemeshow test.
    #[arg(long, default_value_t = 10)]
    pub hl_groups: usize,
    /// spearman: also a permutation p-value from this many random permutations (exact
    /// enumeration when n <= 8).
    #[arg(long)]
    pub permutations: Option<usize>,
    /// Seed of the permutation test.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print the time spent reading and fitting on stderr.
    #[arg(long)]
    pub timings: bool,
}

#[derive(Args, Debug)]
pub struct DhiArgs {
    /// Answers: wide (an id column and 25 item columns dhi1..dhi25) or long (id, item,
    /// answer) CSV.
    pub file: PathBuf,
    /// Answer scale: `pt5` (the thesis' Portuguese version, 0-4 per item) or
    /// `original` (Jacobson & Newman 1990: no 0, sometimes 2, yes 4).
    #[arg(long, default_value = "pt5")]
    pub scale: String,
    /// Severity bands: `thesis` (none 0, light 1-15, mild 16-35, moderate 36-53,
    /// severe 54-100), `jacobson`, or custom `label:min-max,...` covering 0-100.
    #[arg(long, default_value = "thesis")]
    pub bands: String,
    /// Write the scores here (CSV: id,total,physical,functional,emotional,severity,...).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the scores and summary as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct StudyArgs {
    /// Physical activity per participant: `vestib epochs` participants.csv (columns
    /// participant, valid, sedentary/light/moderate/vigorous_min_per_day).
    #[arg(long)]
    pub pa: PathBuf,
    /// DHI answers (as for `vestib dhi`) of the participants who reported dizziness.
    #[arg(long)]
    pub dhi: PathBuf,
    /// Participant information: id, and optionally dizziness (yes/no), sport_impact
    /// (high/low), age_years, bmi_kg_m2. Without it, dizziness = has DHI answers.
    #[arg(long)]
    pub participants: Option<PathBuf>,
    /// DHI answer scale (see `vestib dhi`).
    #[arg(long, default_value = "pt5")]
    pub scale: String,
    /// DHI severity bands (see `vestib dhi`).
    #[arg(long, default_value = "thesis")]
    pub bands: String,
    /// DHI score of participants without dizziness (not given the DHI, as in the
    /// thesis) in the correlations: `zero` (no handicap) or `missing` (left out).
    #[arg(long, default_value = "zero", value_parser = parse_from_str::<NoDizzinessScore>)]
    pub no_dizziness_score: NoDizzinessScore,
    /// Also permutation p-values for the Spearman correlations (this many).
    #[arg(long)]
    pub permutations: Option<usize>,
    /// Seed of the permutation test.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder: report.md, report.json, the tables as CSV, the figures as PNG.
    #[arg(long, default_value = "study-out")]
    pub out_dir: PathBuf,
}

pub use crate::study::report::NoDizzinessScore;

#[derive(Args, Debug)]
pub struct EpochsArgs {
    /// Epoch files, one per participant (the file stem names the participant).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Non-wear rule: troiano or choi.
    #[arg(long, default_value = "troiano", value_parser = parse_from_str::<crate::study::epochs::NonWearRule>)]
    pub nonwear: crate::study::epochs::NonWearRule,
    /// Hours of wear for a valid day (thesis 8; NHANES 10).
    #[arg(long, default_value_t = 8.0)]
    pub min_wear_h: f64,
    /// Valid days for a valid participant (thesis 5; NHANES 4).
    #[arg(long, default_value_t = 5)]
    pub min_days: usize,
    /// Cut points: `troiano` (Troiano 2008: 100, 2020, 5999 counts/min) or
    /// `LIGHT,MODERATE,VIGOROUS` lower bounds, or a file holding them.
    #[arg(long, default_value = "troiano")]
    pub cutpoints: String,
    /// IANA time zone of the devices' local clock (e.g. Europe/Lisbon), for days split
    /// at local midnight across daylight-saving changes. Default: the device clock.
    #[arg(long)]
    pub timezone: Option<String>,
    /// Also write every minute with its flags (<participant>.minutes.csv).
    #[arg(long)]
    pub per_epoch: bool,
    /// Count minutes with samples the reader filled in (the device's idle sleep) as
    /// non-wear (needs `vestib counts` output, which carries them).
    #[arg(long)]
    pub filled_as_nonwear: bool,
    /// Also draw each participant's recording (<participant>.png).
    #[arg(long)]
    pub plot: bool,
    /// Output folder for days.csv and participants.csv.
    #[arg(long, default_value = "epochs-out")]
    pub out_dir: PathBuf,
}

#[derive(Args, Debug)]
pub struct CountsArgs {
    /// The raw recording.
    pub file: PathBuf,
    #[command(flatten)]
    pub input: InputArgs,
    /// Epoch length, s.
    #[arg(long, default_value_t = 60)]
    pub epoch_s: u16,
    /// Output axis order, e.g. `y,x,z`. Default: ActiLife's Axis1 = Y, Axis2 = X,
    /// Axis3 = Z for ActiGraph files, x,y,z for the others.
    #[arg(long, value_name = "A,B,C", value_parser = parse_from_str::<vestib_firmware::frame::AxisOrder>)]
    pub axis_order: Option<vestib_firmware::frame::AxisOrder>,
    /// Output CSV (`timestamp, axis1, axis2, axis3, vm`). Default: <FILE stem>.counts<N>s.csv.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Print a JSON summary.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// The scene file (see sim/scenes/ for examples).
    pub scene: PathBuf,
    /// Output folder. Default: <scene stem>-out in the current directory.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Override the scene's time step, s.
    #[arg(long, value_name = "S")]
    pub dt_s: Option<f64>,
    /// Override the scene's integrator: exponential, tr-bdf2, rk4.
    #[arg(long, value_parser = parse_integrator)]
    pub integrator: Option<vestib_sim::integrate::IntegratorKind>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// SPH scenes: write the particles (velocity, density) as .vtu every N steps.
    #[arg(long, value_name = "N")]
    pub vtk_every: Option<usize>,
}

#[derive(Args, Debug)]
pub struct ReplayArgs {
    /// The recording (any layout `vestib motion` reads).
    pub file: PathBuf,
    #[command(flatten)]
    pub input: InputArgs,
    /// A scene whose canals, cupula and otoconia to use (its motion is replaced by the
    /// recording). Default: both labyrinths, lumped cupulae, no otoconia.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Head-motion method: auto (fusion with a gyroscope, else tilt), tilt, pendulum,
    /// fusion.
    #[arg(long, default_value = "auto", value_parser = parse_from_str::<Method>)]
    pub method: Method,
    /// Per-axis raw reading at 0 g, overriding the file's metadata.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_triple)]
    pub acc_offset: Option<[f64; 3]>,
    /// Per-axis raw change per g, overriding the file's metadata.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_triple)]
    pub acc_sensitivity: Option<[f64; 3]>,
    /// Sensor axes onto the head frame, e.g. `+x,-z,+y`.
    #[arg(long, value_name = "REMAP", allow_hyphen_values = true)]
    pub placement: Option<String>,
    /// Output folder. Default: <recording stem>-replay in the current directory.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct ConvergenceArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// What to vary: dt.
    #[arg(long, default_value = "dt")]
    pub vary: String,
    /// Only this integrator (default: all three).
    #[arg(long, value_parser = parse_integrator)]
    pub integrator: Option<vestib_sim::integrate::IntegratorKind>,
    /// Number of halvings of the step.
    #[arg(long, default_value_t = 6)]
    pub levels: usize,
    /// Largest step, s. Default: 8 x the scene's dt.
    #[arg(long, value_name = "S")]
    pub dt_max_s: Option<f64>,
    /// Output folder for convergence.csv and convergence.png.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

/// How to read a recording (shared by the commands that read one).
#[derive(Args, Debug, Clone, Default)]
pub struct InputArgs {
    /// Accelerometer columns (names or 1-based numbers), e.g. `--acc "Acc X,Acc Y,Acc Z"`
    /// or `--acc 2,3,4`. Default: detected from the header.
    #[arg(long, value_name = "COL,COL,COL")]
    pub acc: Option<String>,
    /// Gyroscope columns, as --acc. Default: detected from the header.
    #[arg(long, value_name = "COL,COL,COL")]
    pub gyro: Option<String>,
    /// Time column (name or number). Default: detected from the header.
    #[arg(long, value_name = "COL")]
    pub time: Option<String>,
    /// Unit of the accelerometer values: V (needs --acc-offset/--acc-sensitivity unless
    /// the file states them), counts, g, m/s2.
    #[arg(long, value_name = "UNIT", value_parser = parse_acc_unit)]
    pub acc_unit: Option<vestib_firmware::AccUnit>,
    /// Unit of the gyroscope values: deg/s or rad/s.
    #[arg(long, value_name = "UNIT", value_parser = parse_gyro_unit)]
    pub gyro_unit: Option<vestib_firmware::GyroUnit>,
    /// Unit of the time column: s, ms, us.
    #[arg(long, value_name = "UNIT", value_parser = parse_time_unit)]
    pub time_unit: Option<vestib_firmware::TimeUnit>,
    /// Sample rate when the file has no time column, Hz.
    #[arg(long, value_name = "HZ")]
    pub rate_hz: Option<f64>,
    /// Field delimiter of a delimited file: one ASCII character, `tab`, or `space`
    /// (runs of whitespace). Default: detected.
    #[arg(long, value_name = "CHAR", value_parser = parse_delimiter)]
    pub delimiter: Option<u8>,
}

/// The calibration flags over a recording's or a stream's own metadata (shared by
/// `motion`, `replay` and `stream`).
#[derive(Args, Debug, Clone, Default)]
pub struct CalibrationArgs {
    /// Per-axis raw reading at 0 g, in the accelerometer unit (V or counts),
    /// overriding the file's metadata.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_triple)]
    pub acc_offset: Option<[f64; 3]>,
    /// Per-axis raw change per g, in the accelerometer unit per g (e.g. V/g),
    /// overriding the file's metadata.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_triple)]
    pub acc_sensitivity: Option<[f64; 3]>,
    /// Sensor axes onto the head frame (x nasal, y left, z up), e.g. `+x,-z,+y`.
    /// Default: the file's placement, else identity.
    #[arg(long, value_name = "REMAP", allow_hyphen_values = true)]
    pub placement: Option<String>,
}

impl CalibrationArgs {
    /// These flags with the units of `input` over a recording's metadata.
    pub fn overrides(&self, input: &InputArgs) -> crate::motion::CalibrationOverrides {
        crate::motion::CalibrationOverrides {
            acc_unit: input.acc_unit,
            gyro_unit: input.gyro_unit,
            acc_offset: self.acc_offset,
            acc_sensitivity: self.acc_sensitivity,
            placement: self.placement.clone(),
        }
    }
}

#[derive(Args, Debug)]
pub struct MotionArgs {
    /// The recording: vestib CSV, a delimited IMU file (CSV/TSV/...), or WAV with a
    /// JSON sidecar.
    pub file: PathBuf,
    #[command(flatten)]
    pub input: InputArgs,
    /// Estimator: auto (fusion with a gyroscope, else tilt), tilt, pendulum, fusion.
    #[arg(long, default_value = "auto", value_parser = parse_from_str::<Method>)]
    pub method: Method,
    /// Output CSV. Default: <FILE stem>.motion.csv next to the input.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Also draw angle and angular velocity over time into this PNG or SVG.
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub calibration: CalibrationArgs,
    /// Pendulum: pivot-to-sensor radius R_P, m. Default: the file's `pivot_radius_m`,
    /// else 0.20.
    #[arg(long, value_name = "M")]
    pub pivot_radius_m: Option<f64>,
    /// Pendulum: pivot-to-point radius R_Q of the reported displacement, m.
    #[arg(long, value_name = "M", default_value_t = 0.20)]
    pub point_radius_m: f64,
    /// Low-pass the calibrated accelerometer (2nd-order Butterworth, -3 dB at HZ)
    /// before the estimator. Default: none.
    #[arg(long, value_name = "HZ")]
    pub lowpass_hz: Option<f32>,
    /// Print the summary as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Subcommand, Debug)]
pub enum SynthCommand {
    /// A recording of a maneuver from its exact kinematics, plus <OUT stem>.truth.csv.
    Maneuver(SynthArgs),
    /// A demonstration PA/dizziness cohort with a known, stated effect (see
    /// `vestib::synth_cohort`): a week of epochs per participant, DHI answers for those
    /// who report dizziness, participant information and the truth.
    Cohort(SynthCohortArgs),
}

#[derive(Args, Debug)]
pub struct SynthArgs {
    /// Which maneuver.
    #[arg(value_enum)]
    pub name: Maneuver,
    /// Output recording (vestib CSV). Default: <name>.csv in the current directory.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Sample rate, Hz.
    #[arg(long, default_value_t = 200.0)]
    pub rate_hz: f64,
    /// Output unit: V (BIOPAC-style analog: 1.5 V at 0 g, 0.300 V/g, 0-3 V rails) or g.
    #[arg(long, default_value = "V", value_parser = parse_acc_unit)]
    pub acc_unit: vestib_firmware::AccUnit,
    /// White noise per axis, g (standard deviation).
    #[arg(long, default_value_t = 0.0)]
    pub noise_g: f64,
    /// Bound of the per-axis offset error, g (each axis drawn in [-B, B] with --seed).
    #[arg(long, default_value_t = 0.0)]
    pub offset_error_g: f64,
    /// Bound of the per-axis relative gain error (0.03 = 3 %).
    #[arg(long, default_value_t = 0.0)]
    pub gain_error: f64,
    /// Offset drift, g/s.
    #[arg(long, default_value_t = 0.0)]
    pub drift_g_per_s: f64,
    /// Also write gyroscope columns (deg/s).
    #[arg(long)]
    pub gyro: bool,
    /// Gyro white noise, deg/s.
    #[arg(long, default_value_t = 0.0)]
    pub gyro_noise_dps: f64,
    /// Pivot-to-sensor radius, m (the sensor moves on a sphere of this radius).
    #[arg(long, default_value_t = 0.20)]
    pub pivot_radius_m: f64,
    /// Seed of the sensor errors and noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Clinical maneuvers: the affected ear, left or right. Default right.
    #[arg(long, value_name = "SIDE", value_parser = parse_side)]
    pub side: Option<vestib_sim::motion::Side>,
    /// Clinical maneuvers: hold in each position, s (the maneuver's `hold_s`).
    #[arg(long, value_name = "S")]
    pub hold_s: Option<f64>,
    /// Clinical maneuvers: duration of each move, s (the maneuver's `transition_s`).
    #[arg(long, value_name = "S")]
    pub transition_s: Option<f64>,
    /// Clinical maneuvers: a named parameter set (epley: `thesis-19s`, the thesis'
    /// 19-s Epley with the supine head turn at 5.4-11.5 s).
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// Clinical maneuvers: any parameter of the maneuver, e.g. `--param
    /// neck_extension_deg=30`, `--param variant=apogeotropic` (gufoni), `--param
    /// holds_s=[10,20,30]` (epley); repeatable. Unknown keys are errors that list the
    /// known ones.
    #[arg(long = "param", value_name = "KEY=VALUE", value_parser = parse_key_value)]
    pub params: Vec<(String, String)>,
}

#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// A recording of the six still postures (any order, a few seconds each).
    pub file: PathBuf,
    #[command(flatten)]
    pub input: InputArgs,
    /// Samples per stillness block.
    #[arg(long, default_value_t = 100)]
    pub block_len: u16,
    /// A block is still when every axis' SD is below this, g.
    #[arg(long, default_value_t = 0.03)]
    pub max_std_g: f32,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

fn parse_acc_unit(s: &str) -> Result<vestib_firmware::AccUnit, String> {
    s.parse().map_err(|e| format!("`{s}`: {e}"))
}

/// Any `FromStr` type whose error displays, as a clap value parser.
fn parse_from_str<T: std::str::FromStr>(s: &str) -> Result<T, String>
where
    T::Err: std::fmt::Display,
{
    s.parse::<T>().map_err(|e| e.to_string())
}

/// The DHI answer scale and severity bands of `--scale` and `--bands`.
fn dhi_scale_and_bands(
    scale: &str,
    bands: &str,
) -> Result<(crate::study::dhi::Scale, crate::study::dhi::SeverityBands), String> {
    let scale = scale.parse().map_err(|e| format!("--scale: {e}"))?;
    let bands = bands.parse().map_err(|e| format!("--bands: {e}"))?;
    Ok((scale, bands))
}

/// Three column names or numbers, `X,Y,Z`.
fn columns3(flag: &str, s: &str) -> Result<[crate::recording::ColumnSpec; 3], String> {
    let parts: Vec<crate::recording::ColumnSpec> = s
        .split(',')
        .map(|p| crate::recording::ColumnSpec::parse(p.trim()))
        .collect();
    <[crate::recording::ColumnSpec; 3]>::try_from(parts)
        .map_err(|_| format!("--{flag} `{s}`: expected three columns separated by commas"))
}

/// The reading options of the input flags.
pub fn read_options(a: &InputArgs) -> Result<crate::recording::ReadOptions, String> {
    Ok(crate::recording::ReadOptions {
        delimited: crate::recording::DelimitedOptions {
            acc: a.acc.as_deref().map(|s| columns3("acc", s)).transpose()?,
            gyro: a.gyro.as_deref().map(|s| columns3("gyro", s)).transpose()?,
            time: a.time.as_deref().map(crate::recording::ColumnSpec::parse),
            acc_unit: a.acc_unit,
            gyro_unit: a.gyro_unit,
            time_unit: a.time_unit,
            rate_hz: a.rate_hz,
            delimiter: a.delimiter,
        },
    })
}

impl MotionArgs {
    /// The validated settings of `vestib motion`.
    pub fn settings(&self) -> Result<crate::commands::motion::Motion, String> {
        Ok(crate::commands::motion::Motion {
            file: self.file.clone(),
            read: read_options(&self.input)?,
            motion: crate::motion::MotionSettings {
                method: self.method,
                calibration: self.calibration.overrides(&self.input),
                pivot_radius_m: self.pivot_radius_m,
                point_radius_m: self.point_radius_m,
                lowpass_hz: self.lowpass_hz,
            },
            out: self.out.clone(),
            plot: self.plot.clone(),
            json: self.json,
        })
    }
}

impl CalibrateArgs {
    /// The validated settings of `vestib calibrate`.
    pub fn settings(&self) -> Result<crate::commands::calibrate::Calibrate, String> {
        Ok(crate::commands::calibrate::Calibrate {
            file: self.file.clone(),
            read: read_options(&self.input)?,
            settings: crate::motion::calibration::SixPositionSettings {
                acc_unit: self.input.acc_unit,
                block_len: self.block_len,
                max_std_g: self.max_std_g,
            },
            json: self.json,
        })
    }
}

impl SynthArgs {
    /// The validated settings of `vestib synth maneuver`.
    pub fn settings(&self) -> Result<crate::commands::synth::SynthManeuver, String> {
        if !(self.pivot_radius_m >= 0.0 && self.pivot_radius_m < 2.0) {
            return Err(format!(
                "--pivot-radius-m {}: expected 0 <= R < 2 m",
                self.pivot_radius_m
            ));
        }
        let mut options = crate::synth::ManeuverOptions {
            side: self.side,
            preset: self.preset.clone(),
            params: Vec::new(),
        };
        for (key, v) in [("hold_s", self.hold_s), ("transition_s", self.transition_s)] {
            if let Some(v) = v {
                options.params.push((key.into(), v.to_string()));
            }
        }
        options.params.extend(self.params.iter().cloned());
        Ok(crate::commands::synth::SynthManeuver {
            name: self.name,
            sensor: crate::synth::SensorModel {
                rate_hz: self.rate_hz,
                acc_unit: self.acc_unit,
                offset_error_g: self.offset_error_g,
                gain_error: self.gain_error,
                noise_g: self.noise_g,
                drift_g_per_s: self.drift_g_per_s,
                gyro: self.gyro,
                gyro_noise_dps: self.gyro_noise_dps,
                seed: self.seed,
                ..Default::default()
            },
            options,
            pivot_radius_m: self.pivot_radius_m,
            out: self.out.clone(),
        })
    }
}

/// A number of seconds >= 0, for `flag`.
fn check_seconds(flag: &str, v: Option<f64>) -> Result<(), String> {
    match v {
        Some(s) if !(s >= 0.0 && s.is_finite()) => {
            Err(format!("{flag}: expected a number of seconds >= 0"))
        }
        _ => Ok(()),
    }
}

impl EmulateArgs {
    /// The validated settings of `vestib emulate`.
    pub fn settings(&self) -> Result<crate::commands::emulate::Emulate, String> {
        let settings = crate::serial::emulate::EmulateSettings {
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
        settings.validate()?;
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
    pub fn settings(&self) -> Result<crate::serial::stream::StreamSettings, String> {
        let c = &self.calibration;
        if let Some(p) = &c.placement {
            vestib_firmware::AxisRemap::parse(p).map_err(|e| format!("--placement `{p}`: {e}"))?;
        }
        check_seconds("--idle-timeout-s", self.idle_timeout_s)?;
        check_seconds("--reconnect-timeout-s", Some(self.reconnect_timeout_s))?;
        Ok(crate::serial::stream::StreamSettings {
            port: self.port.clone(),
            baud: self.baud,
            protocol: self.protocol,
            acc_unit: self.acc_unit,
            gyro_unit: self.gyro_unit,
            calibration: crate::serial::live::CalibrationFlags {
                acc_offset: c.acc_offset,
                acc_sensitivity: c.acc_sensitivity,
                placement: c.placement.clone(),
            },
            record: self.record.clone(),
            scene: self.scene.clone(),
            max_samples: self.max_samples,
            idle_timeout_s: self.idle_timeout_s,
            reconnect_timeout_s: self.reconnect_timeout_s,
            json: self.json,
        })
    }
}

impl SynthCohortArgs {
    /// The settings of `vestib synth cohort` (checked when it runs).
    pub fn settings(&self) -> crate::commands::synth::SynthCohort {
        crate::commands::synth::SynthCohort {
            settings: crate::study::cohort::CohortSettings {
                n: self.n,
                seed: self.seed,
                days: self.days,
                epoch_s: self.epoch_s,
            },
            gzip: self.gzip,
            out_dir: self.out_dir.clone(),
        }
    }
}

impl StudyArgs {
    /// The validated settings of `vestib study`.
    pub fn settings(&self) -> Result<crate::commands::study::Study, String> {
        let (scale, bands) = dhi_scale_and_bands(&self.scale, &self.bands)?;
        Ok(crate::commands::study::Study {
            settings: crate::study::report::StudySettings {
                pa: self.pa.clone(),
                dhi: self.dhi.clone(),
                participants: self.participants.clone(),
                scale,
                bands,
                bands_name: self.bands.clone(),
                no_dizziness_score: self.no_dizziness_score,
                permutations: self.permutations,
                seed: self.seed,
            },
            out_dir: self.out_dir.clone(),
        })
    }
}

impl DhiArgs {
    /// The validated settings of `vestib dhi`.
    pub fn settings(&self) -> Result<crate::commands::dhi::Dhi, String> {
        let (scale, bands) = dhi_scale_and_bands(&self.scale, &self.bands)?;
        Ok(crate::commands::dhi::Dhi {
            file: self.file.clone(),
            scale,
            bands,
            out: self.out.clone(),
            json: self.json,
        })
    }
}

impl StatsArgs {
    /// The validated settings of `vestib stats`: --y where the test needs one, one
    /// --x column for chi2.
    pub fn settings(&self) -> Result<crate::commands::stats::Stats, String> {
        use crate::commands::stats::Test;
        let name = format!("{:?}", self.test).to_lowercase();
        let y = || {
            self.y
                .clone()
                .ok_or_else(|| format!("vestib stats {name}: --y column is required"))
        };
        let test = match self.test {
            StatsTest::Describe => Test::Describe,
            StatsTest::Spearman => Test::Spearman {
                y: y()?,
                permutations: self.permutations,
                seed: self.seed,
            },
            StatsTest::Logit => Test::Logit {
                y: y()?,
                event: self.event.clone(),
                hl_groups: self.hl_groups,
            },
            StatsTest::Chi2 => {
                let y = y()?;
                if self.x.len() != 1 {
                    return Err(format!(
                        "vestib stats chi2: --x takes one column (got {}: {})",
                        self.x.len(),
                        self.x.join(",")
                    ));
                }
                Test::Chi2 { y }
            }
        };
        Ok(crate::commands::stats::Stats {
            test,
            file: self.file.clone(),
            x: self.x.clone(),
            json: self.json,
            timings: self.timings,
        })
    }
}

impl EpochsArgs {
    /// The validated settings of `vestib epochs`.
    pub fn settings(&self) -> Result<crate::commands::epochs::Epochs, String> {
        // A file holding the cut points, or the cut points themselves.
        let cut = std::path::Path::new(&self.cutpoints);
        let text = if cut.is_file() {
            std::fs::read_to_string(cut)
                .map_err(|e| format!("--cutpoints {}: {e}", cut.display()))?
        } else {
            self.cutpoints.clone()
        };
        let cutpoints = crate::study::epochs::parse_cutpoints(&text)
            .map_err(|e| format!("--cutpoints {e}, or a file holding them"))?;
        let timezone = match &self.timezone {
            Some(z) => Some(z.parse::<chrono_tz::Tz>().map_err(|_| {
                format!(
                    "--timezone `{z}`: not an IANA time zone name (e.g. Europe/Lisbon, \
                     America/New_York)"
                )
            })?),
            None => None,
        };
        Ok(crate::commands::epochs::Epochs {
            files: self.files.clone(),
            params: crate::study::epochs::StudyParams {
                nonwear: self.nonwear,
                cutpoints,
                min_wear_h: self.min_wear_h,
                min_days: self.min_days,
                timezone,
                filled_as_nonwear: self.filled_as_nonwear,
            },
            per_epoch: self.per_epoch,
            plot: self.plot,
            out_dir: self.out_dir.clone(),
        })
    }
}

impl CountsArgs {
    /// The validated settings of `vestib counts`.
    pub fn settings(&self) -> Result<crate::commands::counts::Counts, String> {
        Ok(crate::commands::counts::Counts {
            file: self.file.clone(),
            settings: crate::study::counts::CountsSettings {
                epoch_s: self.epoch_s,
                axis_order: self.axis_order,
                read: read_options(&self.input)?,
            },
            out: self.out.clone(),
            json: self.json,
        })
    }
}

fn parse_side(s: &str) -> Result<vestib_sim::motion::Side, String> {
    s.parse()
}

fn parse_key_value(s: &str) -> Result<(String, String), String> {
    match s.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(format!("`{s}`: expected KEY=VALUE, e.g. hold_s=30")),
    }
}

fn parse_gyro_unit(s: &str) -> Result<vestib_firmware::GyroUnit, String> {
    s.parse().map_err(|e| format!("`{s}`: {e}"))
}

fn parse_time_unit(s: &str) -> Result<vestib_firmware::TimeUnit, String> {
    s.parse().map_err(|e| format!("`{s}`: {e}"))
}

fn parse_integrator(s: &str) -> Result<vestib_sim::integrate::IntegratorKind, String> {
    s.parse()
        .map_err(|e: vestib_sim::integrate::UnknownIntegrator| e.to_string())
}

fn parse_delimiter(s: &str) -> Result<u8, String> {
    match s {
        "tab" | "\\t" => Ok(b'\t'),
        "space" | " " => Ok(b' '),
        _ if s.len() == 1 && s.is_ascii() => Ok(s.as_bytes()[0]),
        _ => Err(format!(
            "`{s}`: expected one ASCII character, `tab` or `space`"
        )),
    }
}

fn parse_triple(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            format!("`{s}`: expected three numbers separated by commas, e.g. 1.5,1.5,1.5")
        })?;
    <[f64; 3]>::try_from(v).map_err(|_| format!("`{s}`: expected exactly three numbers"))
}

#[derive(Args, Debug)]
pub struct SynthCohortArgs {
    /// Participants (the thesis had 52).
    #[arg(long, default_value_t = 52)]
    pub n: usize,
    /// Random seed: the same seed writes the same cohort.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Days of recording per participant.
    #[arg(long, default_value_t = 7)]
    pub days: usize,
    /// Epoch length, s: 60, or 5 as the thesis recorded (12 times larger files).
    #[arg(long, default_value_t = 60)]
    pub epoch_s: u32,
    /// Write the epoch files gzip-compressed (`P01.csv.gz`; `vestib epochs` reads them).
    #[arg(long)]
    pub gzip: bool,
    /// Output folder: epochs/, dhi.csv, info.csv, truth.csv.
    #[arg(long, default_value = "cohort")]
    pub out_dir: PathBuf,
}

#[derive(Args, Debug)]
pub struct ToneArgs {
    /// A cupula scene's modes.json (from `vestib simulate`).
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Which mode (1-based). Default: the result's target mode.
    #[arg(long)]
    pub mode: Option<usize>,
    /// Or the frequency itself, Hz.
    #[arg(long)]
    pub frequency_hz: Option<f64>,
    /// Duration, s.
    #[arg(long, default_value_t = 10.0)]
    pub seconds: f64,
    /// Peak amplitude, fraction of full scale.
    #[arg(long, default_value_t = 0.5)]
    pub amplitude: f64,
    /// Output WAV file.
    #[arg(long, default_value = "tone.wav")]
    pub out: PathBuf,
}
