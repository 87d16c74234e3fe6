//! The flags of the simulation commands (`simulate`, `replay`, `convergence`, `tone`).

use super::recording::{read_options, CalibrationArgs, InputArgs};
use super::values::*;
use clap::Args;
use std::path::PathBuf;
use vestib::motion::Method;

// The largest time step a flag may set is the scene's own rule for `[scene] dt_s`.
use vestib_sim::scene::canal::MAX_DT_S;

#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// The scene file (see sim/scenes/ for examples).
    pub scene: PathBuf,
    /// Output folder. Default: <scene stem>-out in the current directory.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Override the scene's time step, s.
    #[arg(value_parser = parse_finite, long, value_name = "S")]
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
    #[arg(value_parser = parse_finite_f32, long, value_name = "HZ")]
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
    #[arg(value_parser = parse_finite, long, value_name = "S")]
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
    #[arg(value_parser = parse_finite, long)]
    pub frequency_hz: Option<f64>,
    /// Duration, s.
    #[arg(value_parser = parse_finite, long, default_value_t = 10.0)]
    pub seconds: f64,
    /// Peak amplitude, fraction of full scale.
    #[arg(value_parser = parse_finite, long, default_value_t = 0.5)]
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
            // The scene's own rule for `[scene] dt_s`: the flag cannot bypass it.
            check_range("--dt-s", dt, 0.0, MAX_DT_S, "s (the scene's dt_s range)")?;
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
            check_range(
                "--dt-max-s",
                dt,
                0.0,
                MAX_DT_S,
                "s (the scene's dt_s range)",
            )?;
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

#[derive(Args, Debug)]
pub struct SweepArgs {
    #[command(flatten)]
    pub design: SweepDesignArgs,
    /// Output folder for sweep.csv, design.json and the figures. Default: <scene
    /// stem>-sweep in the current directory.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Threads, e.g. --jobs 2. Default: all cores. The results do not depend on it.
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
}

/// What a sweep runs: the scene, the varied parameters and the design (shared by
/// `vestib sweep` and `vestib batch plan sweep`).
#[derive(Args, Debug, Clone)]
pub struct SweepDesignArgs {
    /// The canal scene file (see sim/scenes/), run as `vestib simulate` runs it.
    pub scene: PathBuf,
    /// A parameter and its range, NAME=LO:HI[:N] (N grid points, default 5); repeat
    /// for several. NAME is a dotted path into the scene or an alias, e.g. --vary
    /// radius=5:15:3 --vary endolymph.viscosity_pa_s=0.00085:0.001.
    #[arg(
        long = "vary",
        value_name = "NAME=LO:HI[:N]",
        required = true,
        value_parser = parse_from_str::<vestib::sweep::Vary>,
        long_help = vary_help()
    )]
    pub vary: Vec<vestib::sweep::Vary>,
    /// grid: every combination of each parameter's N points (LO to HI, both
    /// included); lhs: a Latin hypercube of --runs rows from --seed.
    #[arg(long, default_value = "grid", value_parser = parse_from_str::<vestib::sweep::DesignName>)]
    pub design: vestib::sweep::DesignName,
    /// Latin hypercube rows (--design lhs), e.g. --runs 1000. Default 100.
    #[arg(long, value_name = "N")]
    pub runs: Option<usize>,
    /// Latin hypercube seed (--design lhs): the same seed gives the same design on any
    /// machine and vestib version. Default 1.
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
}

/// `--vary`'s long help, with the aliases of `vestib::sweep::param::ALIASES`.
fn vary_help() -> String {
    let mut s = String::from(
        "A parameter and its range, NAME=LO:HI[:N]; repeat for several (each run sets \
         them all). N is the number of grid points (default 5; --design grid only), \
         evenly spaced from LO to HI inclusive.\n\n\
         NAME is a dotted path of keys into the scene file, set before the scene is \
         read, so the scene's own checks apply: endolymph.viscosity_pa_s, \
         cupula.long_time_constant_s, motion.hold_s, otoconia.radius_um (every \
         [[otoconia]] entry), otoconia.0.radius_um (the first only). A missing table \
         such as [endolymph] is created. Integer keys (count) are rounded. Or an alias:\n",
    );
    for a in vestib::sweep::param::ALIASES {
        s += &format!("  {:<19} {} ({})\n", a.name, a.path, a.what);
    }
    s += "\nThe column in sweep.csv is NAME with the key's unit (radius -> radius_um).\n\
          Example: --vary radius=5:15:3 --vary T_l=4:6:3 (9 runs)";
    s
}

impl SweepArgs {
    /// The validated settings of `vestib sweep`.
    pub fn settings(&self) -> Result<crate::commands::sweep::SweepCmd, String> {
        if let Some(j) = self.jobs {
            if !(1..=1024).contains(&j) {
                return Err(format!(
                    "--jobs {j}: give 1 to 1024 threads (or leave it out for all cores)"
                ));
            }
        }
        let (design, command) = self.design.settings()?;
        Ok(crate::commands::sweep::SweepCmd {
            scene: self.design.scene.clone(),
            varies: self.design.vary.clone(),
            design,
            out: self.out.clone().unwrap_or_else(|| {
                crate::commands::replay::folder_for(&self.design.scene, "-sweep")
            }),
            jobs: self.jobs,
            command,
        })
    }
}

impl SweepDesignArgs {
    /// The validated design, and the `vestib sweep` command line that reproduces it
    /// (for design.json; the same from `vestib sweep` and from a batch).
    pub fn settings(&self) -> Result<(vestib::sweep::DesignKind, String), String> {
        use vestib::sweep::design::{DEFAULT_RUNS, DEFAULT_SEED};
        use vestib::sweep::{DesignKind, DesignName, MAX_RUNS};
        let design = match self.design {
            DesignName::Grid => {
                if self.runs.is_some() || self.seed.is_some() {
                    return Err("--runs and --seed set a Latin hypercube: add --design lhs \
                                (a grid's runs are the product of each --vary's :N points)"
                        .into());
                }
                DesignKind::Grid
            }
            DesignName::Lhs => {
                if let Some(v) = self.vary.iter().find(|v| v.points.is_some()) {
                    return Err(format!(
                        "--vary {v}: :N is the number of grid points; with --design lhs each \
                         parameter gets one value per run (--runs), so drop :N"
                    ));
                }
                let runs = self.runs.unwrap_or(DEFAULT_RUNS);
                if runs == 0 || runs > MAX_RUNS {
                    return Err(format!(
                        "--runs {runs}: give 1 to {MAX_RUNS} runs (split larger designs over \
                         several seeds)"
                    ));
                }
                DesignKind::Lhs {
                    runs,
                    seed: self.seed.unwrap_or(DEFAULT_SEED),
                }
            }
        };
        Ok((design, self.command(design)))
    }

    /// The design as `vestib sweep` arguments after the scene, every setting spelled
    /// out: `--vary ... --design lhs --runs N --seed S`.
    pub fn args(&self, design: vestib::sweep::DesignKind) -> Vec<String> {
        let mut a = Vec::new();
        for v in &self.vary {
            a.push("--vary".to_string());
            a.push(v.to_string());
        }
        a.push("--design".into());
        a.push(design.name().to_string());
        if let vestib::sweep::DesignKind::Lhs { runs, seed } = design {
            a.extend([
                "--runs".into(),
                runs.to_string(),
                "--seed".into(),
                seed.to_string(),
            ]);
        }
        a
    }

    fn command(&self, design: vestib::sweep::DesignKind) -> String {
        let mut command = format!("vestib sweep {}", self.scene.display());
        for w in self.args(design) {
            command.push(' ');
            command += &w;
        }
        command
    }
}
