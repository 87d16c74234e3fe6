//! The flags of the simulation commands (`simulate`, `replay`, `convergence`, `tone`).

use super::recording::InputArgs;
use super::values::*;
use crate::motion::Method;
use clap::Args;
use std::path::PathBuf;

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
