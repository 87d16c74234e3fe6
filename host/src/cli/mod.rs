//! The command line, and the only place that knows clap: the flags of each
//! subcommand ([`recording`], [`sim`], [`study`], [`serial`]) are parsed into one
//! [`Command`] and turned, once, into the validated settings that the subcommand's
//! module in [`crate::commands`] takes (ripgrep's flags -> HiArgs pattern). Value
//! parsers live in [`values`].

pub mod batch;
pub mod recording;
pub mod serial;
pub mod sim;
pub mod study;
pub mod values;

pub use recording::{CalibrateArgs, MotionArgs, SynthArgs};
pub use serial::{EmulateArgs, PortsArgs, StreamArgs};
pub use sim::{ConvergenceArgs, ReplayArgs, SimulateArgs, SweepArgs, ToneArgs};
pub use study::{CountsArgs, DhiArgs, EpochsArgs, StatsArgs, StudyArgs, SynthCohortArgs};

use clap::{Parser, Subcommand};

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
    /// Raise every resource limit (steps and outputs of a run, simulated duration,
    /// otoconia, SPH particles, time gaps filled, bytes inflated, permutations,
    /// synthetic participants) to its large value, for the rare run that needs it.
    /// Without it, a request beyond a limit is refused up front with its estimate;
    /// ARCHITECTURE.md ("Limits") lists them.
    #[arg(long, global = true)]
    pub allow_large: bool,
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
    /// Run a canal scene over ranges of its parameters (grid or seeded Latin
    /// hypercube, in parallel): one row per run with clearance, peak slow-phase
    /// velocity, latency, duration and episodes, and a figure of each outcome against
    /// each parameter.
    #[command(long_about = "Run a canal scene over ranges of its parameters, for \
                      sensitivity and uncertainty studies. Each run is the scene with the \
                      varied keys set in the file's TOML before it is read, run exactly as \
                      `vestib simulate` runs it. Designs: grid (every combination of each \
                      parameter's N points, LO to HI inclusive) or lhs (a Latin hypercube of \
                      --runs rows from --seed: each parameter's range cut into --runs equal \
                      strata, one value in each). Runs go in parallel on --jobs threads with a \
                      progress bar on stderr; the results are the same on any number of \
                      threads.\n\n\
                      Outputs in --out: sweep.csv (run, one column per parameter, then \
                      clearance = mass fraction of the loose otoconia repositioned, \
                      peak_spv_deg_s = the strongest positional nystagmus' peak slow-phase \
                      velocity (0 without one), latency_s and duration_s of that episode \
                      (empty without one), episodes), design.json (what reproduces the sweep), \
                      clearance.png, peak_spv.png, latency.png, duration.png and episodes.png \
                      (each outcome against each parameter). The summary on stdout gives the \
                      wall time, each outcome's range and, per parameter, each outcome at the \
                      low and high end of its range with Spearman's rho.\n\n\
                      Examples:\n  \
                      vestib sweep sim/scenes/dix-hallpike-right-posterior.toml --vary radius=5:15:3\n  \
                      vestib sweep sim/scenes/epley-right-posterior.toml --vary hold=5:30:6 --vary radius=3:15:5\n  \
                      vestib sweep sim/scenes/dix-hallpike-right-posterior.toml --design lhs --runs 1000 \\\n    \
                      --vary count=1:10 --vary viscosity=0.00085:0.001 --vary T_l=4:6 --seed 7 --jobs 2")]
    Sweep(SweepArgs),
    /// Cohorts and sweeps as batches of independent tasks: plan (with a measured cost
    /// estimate), run one task, all here or as a Slurm job array, status, merge into
    /// exactly the single-machine command's files.
    #[command(
        subcommand,
        long_about = "Cohorts and sweeps as batches of independent \
                      tasks, run on one machine or as a Slurm job array with the same \
                      results byte for byte. `plan` writes the manifest (settings, inputs' \
                      SHA-256, tasks, measured cost), `run` runs a task (or --all), \
                      `status` lists done, failed and missing tasks, `merge` writes the \
                      single-machine command's files, `slurm` writes and submits the sbatch \
                      scripts.\n\n\
                      Example (a cluster):\n  \
                      vestib batch plan epochs cohort/*.gt3x --out-dir results --out study.batch\n  \
                      vestib batch slurm study.batch --max-concurrent 100 --submit\n  \
                      vestib batch status study.batch\n\n\
                      Example (here):\n  \
                      vestib batch run study.batch --all && vestib batch merge study.batch"
    )]
    Batch(batch::BatchCommand),
    /// ActiGraph activity counts from raw acceleration (GT3X, Axivity CWA, ActiLife RAW
    /// CSV or a raw CSV in g), identical to ActiLife's (the open-sourced algorithm).
    Counts(CountsArgs),
    /// Study summaries from epoch files (AGD, ActiLife CSV, `vestib counts` output) or
    /// raw files (.gt3x, .cwa, ActiLife RAW CSV, counted in 60 s epochs on the way):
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

#[derive(Subcommand, Debug)]
pub enum SynthCommand {
    /// A recording of a maneuver from its exact kinematics, plus <OUT stem>.truth.csv.
    Maneuver(SynthArgs),
    /// A demonstration PA/dizziness cohort with a known, stated effect (see
    /// `vestib::study::cohort`): a week of epochs per participant, DHI answers for those
    /// who report dizziness, participant information and the truth.
    Cohort(SynthCohortArgs),
}
