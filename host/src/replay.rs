//! Canal simulations driven by the host: a recorded maneuver replayed through the
//! head-motion pipeline and the canal simulator ([`replay`]), and a canal scene whose
//! motion is scripted or a recording ([`run_canal_scene`]).
//!
//! The data travel: recording ([`crate::recording`]) -> head motion
//! ([`crate::motion::sampled_motion`]) -> the scene's canals, cupulae and otoconia
//! (`vestib_sim::simulation`) -> a [`CanalRun`]; `crate::output::sim` writes it.

use crate::motion::{self, CalibrationOverrides, Method, MotionError, MotionRun, MotionSummary};
use crate::output::progress::Progress;
use crate::recording::{self, ReadError, ReadOptions, Recording};
use std::path::PathBuf;
use vestib_sim::eye::{EyeParams, EyeTrace};
use vestib_sim::geometry::{CanalDimensions, CanalId};
use vestib_sim::integrate::IntegratorKind;
use vestib_sim::motion::HeadMotion;
use vestib_sim::scene::{Scene, SceneError, SceneMotion};
use vestib_sim::simulation::{simulate, simulate_observed, SimError, SimOutput, SimulationSetup};
use vestib_sim::summary::{clinical, Summary};

/// The positional-response threshold of a replay without a scene, pL.
pub const DEFAULT_THRESHOLD_PL: f64 = 30.0;

/// How to replay a recording.
#[derive(Clone, Debug)]
pub struct ReplaySettings {
    /// The head-motion method.
    pub method: Method,
    /// Calibration over the recording's metadata.
    pub calibration: CalibrationOverrides,
    /// A scene whose canals, cupulae and otoconia to use (its motion is replaced by the
    /// recording); default both labyrinths, lumped cupulae, no otoconia.
    pub scene: Option<PathBuf>,
    /// Butterworth low-pass of the calibrated accelerometer, -3 dB in Hz.
    pub lowpass_hz: Option<f32>,
}

/// Why a replay or a scene could not run.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The recording could not be read.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The recording could not be calibrated or estimated.
    #[error(transparent)]
    Motion(#[from] MotionError),
    /// The scene could not be read or its motion built.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The scene's `[motion] method` is not a method.
    #[error("{}: [motion] {message}", scene.display())]
    Method {
        /// The scene.
        scene: PathBuf,
        /// Why.
        message: String,
    },
    /// The simulation stopped.
    #[error("{}: {source}", path.display())]
    Sim {
        /// The scene or recording.
        path: PathBuf,
        /// Why.
        #[source]
        source: SimError,
    },
}

/// A canal simulation's results.
pub struct CanalRun {
    /// Every canal's and otoconium's traces.
    pub out: SimOutput,
    /// What a clinician reads of them.
    pub summary: Summary,
    /// The eyes' slow phase over the run (`eye.csv`).
    pub eye: EyeTrace,
    /// The title of the outputs (the scene's name, or `replay`).
    pub title: String,
    /// What the recording's reader got past (a scene whose motion is a recording).
    pub warnings: Vec<String>,
}

/// A recording replayed: the head motion and what the canals did.
pub struct Replay {
    /// The estimator's run.
    pub motion: MotionRun,
    /// The head motion's summary.
    pub head: MotionSummary,
    /// The canals.
    pub canals: CanalRun,
}

/// Replays `rec` through the head-motion pipeline and the canal simulator.
pub fn replay(rec: &Recording, s: &ReplaySettings) -> Result<Replay, ReplayError> {
    let (motion, run) = motion::sampled_motion(rec, s.method, &s.calibration, s.lowpass_hz)?;
    let (setup, threshold, eye, title) = match &s.scene {
        Some(p) => {
            let scene = Scene::from_file(p)?;
            let mut setup = scene.setup(&motion);
            setup.duration_s = motion.duration_s();
            (setup, scene.threshold_pl, scene.eye, scene.name.clone())
        }
        None => (
            default_setup(rec, motion.duration_s()),
            DEFAULT_THRESHOLD_PL,
            EyeParams::default(),
            "replay".to_string(),
        ),
    };
    let out = simulate_shown(&setup, &motion, &title).map_err(|source| ReplayError::Sim {
        path: rec.source.clone(),
        source,
    })?;
    let (mut summary, eye) = clinical(&out, threshold, &eye);
    if !run.has_gyro {
        summary.notes.push(
            "no gyroscope: yaw (turning about the vertical) is not observable, and the \
             angular velocities are estimated from the change of tilt"
                .to_string(),
        );
    }
    Ok(Replay {
        head: motion::summarize(rec, &run),
        motion: run,
        canals: CanalRun {
            out,
            summary,
            eye,
            title,
            warnings: Vec::new(),
        },
    })
}

/// Both labyrinths, lumped cupulae, no otoconia, at the recording's own rate (its
/// median step, within 0.1-10 ms).
fn default_setup(rec: &Recording, duration_s: f64) -> SimulationSetup {
    let step = recording::median_step_s(&rec.t_s)
        .unwrap_or(0.005)
        .clamp(1e-4, 0.01);
    SimulationSetup {
        canals: CanalId::ALL.to_vec(),
        cupula: Default::default(),
        dims: CanalDimensions::default(),
        fluid: Default::default(),
        transport: Default::default(),
        utricle: Default::default(),
        otoconia: Vec::new(),
        integrator: IntegratorKind::default(),
        dt_s: step,
        duration_s,
        output_every_s: step.max(0.01),
    }
}

/// The head motion of a canal scene: scripted, or a recording through the head-motion
/// pipeline (the recording's own metadata, the scene's method and placement), with
/// what the recording's reader got past.
pub fn scene_motion(scene: &Scene) -> Result<(Box<dyn HeadMotion>, Vec<String>), ReplayError> {
    match &scene.motion {
        SceneMotion::Spec(_) => Ok((scene.build_motion()?, Vec::new())),
        SceneMotion::Recording(r) => {
            let rec = recording::read_samples(&r.path, &ReadOptions::default())?;
            let method = match r.method.as_deref() {
                None => Method::Auto,
                Some(m) => m.parse().map_err(|e| ReplayError::Method {
                    scene: scene.source.clone(),
                    message: format!("method = \"{m}\": {e}"),
                })?,
            };
            let overrides = CalibrationOverrides {
                placement: r.placement.clone(),
                ..Default::default()
            };
            let (motion, run) = motion::sampled_motion(&rec, method, &overrides, None)?;
            let mut warnings = rec.warnings();
            warnings.extend(run.warnings);
            Ok((Box::new(motion), warnings))
        }
    }
}

/// Runs `setup` with a progress bar (or, in a log, a status line every 10 s) when the
/// run takes more than a few seconds: above 1e7 canal- or otoconium-steps.
fn simulate_shown(
    setup: &SimulationSetup,
    motion: &dyn HeadMotion,
    name: &str,
) -> Result<SimOutput, SimError> {
    // Refused before any display starts when it is beyond the limits.
    let (steps, _) =
        vestib_sim::simulation::run_size(setup.duration_s, setup.dt_s, setup.output_every_s)?;
    if steps * (setup.canals.len() + setup.otoconia.len()) as f64 <= 1e7 {
        return simulate(setup, motion);
    }
    let progress = Progress::start(&format!("simulate {name}"));
    let out = simulate_observed(setup, motion, &mut |f| progress.set(f, ""));
    progress.finish();
    out
}

/// Runs a canal scene; returns the run and the description of its motion.
pub fn run_canal_scene(scene: &Scene) -> Result<(CanalRun, String), ReplayError> {
    let (motion, warnings) = scene_motion(scene)?;
    let setup = scene.setup(motion.as_ref());
    let out = simulate_shown(&setup, motion.as_ref(), &scene.name).map_err(|source| {
        ReplayError::Sim {
            path: scene.source.clone(),
            source,
        }
    })?;
    let (summary, eye) = clinical(&out, scene.threshold_pl, &scene.eye);
    let run = CanalRun {
        out,
        summary,
        eye,
        title: scene.name.clone(),
        warnings,
    };
    Ok((run, motion.describe()))
}
