//! The flags of the simulation commands (`simulate`, `replay`, `convergence`, `tone`).

use super::recording::{read_options, CalibrationArgs, InputArgs};
use super::values::*;
use clap::Args;
use std::path::PathBuf;
use vestib::motion::Method;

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
    #[command(flatten)]
    pub calibration: CalibrationArgs,
    /// Butterworth low-pass of the calibrated accelerometer before the estimator, -3 dB
    /// frequency in Hz (as `vestib motion --lowpass-hz`).
    #[arg(long, value_name = "HZ")]
    pub lowpass_hz: Option<f32>,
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
    /// Which mode (1-based). Default: the first audible one (the lowest at or above 20 Hz).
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

impl ToneArgs {
    /// The validated settings of `vestib tone`.
    pub fn settings(&self) -> Result<crate::commands::tone::Tone, String> {
        use crate::commands::tone::ToneFrequency;
        let frequency = match (&self.from, self.frequency_hz) {
            (Some(p), None) => ToneFrequency::Mode {
                from: p.clone(),
                mode: self.mode,
            },
            (None, Some(f)) => ToneFrequency::Hz(f),
            (Some(_), Some(_)) => {
                return Err("give either --from RESULT.json or --frequency-hz, not both".into())
            }
            (None, None) => {
                return Err(
                    "give --from RESULT.json (a cupula scene's modes.json) or --frequency-hz"
                        .into(),
                )
            }
        };
        if !(self.seconds.is_finite() && self.seconds > 0.0 && self.seconds <= 3600.0) {
            return Err(format!(
                "--seconds {}: give a duration between 0 and 3600 s",
                self.seconds
            ));
        }
        if !(self.amplitude > 0.0 && self.amplitude <= 1.0) {
            return Err(format!(
                "--amplitude {}: give a fraction of full scale in (0, 1]",
                self.amplitude
            ));
        }
        Ok(crate::commands::tone::Tone {
            frequency,
            seconds: self.seconds,
            amplitude: self.amplitude,
            out: self.out.clone(),
        })
    }
}

impl SimulateArgs {
    /// The validated settings of `vestib simulate`.
    pub fn settings(&self) -> Result<crate::commands::simulate::Simulate, String> {
        if let Some(dt) = self.dt_s {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(format!("--dt-s {dt}: give a time step > 0 s"));
            }
        }
        Ok(crate::commands::simulate::Simulate {
            scene: self.scene.clone(),
            out: self.out.clone(),
            dt_s: self.dt_s,
            integrator: self.integrator,
            json: self.json,
            vtk_every: self.vtk_every,
        })
    }
}

impl ReplayArgs {
    /// The validated settings of `vestib replay`.
    pub fn settings(&self) -> Result<crate::commands::replay::ReplayCmd, String> {
        Ok(crate::commands::replay::ReplayCmd {
            file: self.file.clone(),
            read: read_options(&self.input)?,
            settings: vestib::replay::ReplaySettings {
                method: self.method,
                calibration: self.calibration.overrides(&self.input),
                scene: self.scene.clone(),
                lowpass_hz: self.lowpass_hz,
            },
            out: self.out.clone(),
            json: self.json,
        })
    }
}

impl ConvergenceArgs {
    /// The validated settings of `vestib convergence`.
    pub fn settings(&self) -> Result<crate::commands::convergence::Convergence, String> {
        if let Some(dt) = self.dt_max_s {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(format!("--dt-max-s {dt}: give a time step > 0 s"));
            }
        }
        Ok(crate::commands::convergence::Convergence {
            scene: self.scene.clone(),
            vary: self.vary.clone(),
            ladder: vestib_sim::convergence::Ladder {
                integrators: self.integrator.into_iter().collect(),
                levels: self.levels,
                dt_max_s: self.dt_max_s,
            },
            out: self.out.clone(),
        })
    }
}
