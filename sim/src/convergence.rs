//! Error against run time of a lumped canal scene over a ladder of time steps, for
//! each integrator: `vestib convergence SCENE --vary dt`.
//!
//! The reference is the closed-form solution where one exists (a velocity step with a
//! ramp, or a sinusoid, about a fixed head axis, no otoconia; [`crate::cupula::exact`]),
//! else a run with the exponential integrator at an eighth of the finest step. The
//! error of a run is `max |V - V_ref| / max |V_ref|` over every canal and output.

use crate::cupula::exact;
use crate::geometry::CanalId;
use crate::integrate::IntegratorKind;
use crate::motion::profiles::Profile;
use crate::motion::{HeadMotion, MotionSpec};
use crate::scene::{Scene, SceneError, SceneMotion};
use crate::simulation::{simulate, SimError, SimulationSetup};
use std::time::Instant;

/// Fewest and most halvings of the step.
pub const LEVELS: std::ops::RangeInclusive<usize> = 2..=12;

/// What the runs are compared against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reference {
    /// The closed-form solution of the lumped model.
    ClosedForm,
    /// A run with the exponential integrator at an eighth of the finest step.
    FineRun,
}

impl Reference {
    /// In words, as the study's header says it.
    pub fn describe(self) -> &'static str {
        match self {
            Reference::ClosedForm => "the closed-form solution",
            Reference::FineRun => "a run with dt/8 of the finest (exponential)",
        }
    }
}

/// One integrator at one time step.
#[derive(Clone, Debug)]
pub struct DtRun {
    /// The integrator.
    pub integrator: IntegratorKind,
    /// The time step, s.
    pub dt_s: f64,
    /// `max |V - V_ref| / max |V_ref|`; NaN when the run failed.
    pub rel_error: f64,
    /// Run time, s.
    pub wall_s: f64,
    /// `log2(e_prev / e)` from the previous (twice as large) step of the integrator.
    pub observed_order: Option<f64>,
    /// Why the run failed, if it did (an explicit integrator beyond its stability
    /// limit).
    pub failure: Option<SimError>,
}

/// How a study reports while it runs.
pub trait LadderObserver {
    /// Once, when the reference is known: what it is and the output spacing, s.
    fn start(&mut self, reference: Reference, out_every_s: f64);
    /// After each run.
    fn row(&mut self, run: &DtRun);
}

/// Why a study could not run.
#[derive(Debug, thiserror::Error)]
pub enum ConvergenceError {
    /// The scene's motion could not be built.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The reference run failed.
    #[error("{0}")]
    Reference(SimError),
}

/// What to vary and over which steps.
#[derive(Clone, Debug)]
pub struct Ladder {
    /// Only these integrators (every one when empty).
    pub integrators: Vec<IntegratorKind>,
    /// Number of halvings of the step, clamped to [`LEVELS`].
    pub levels: usize,
    /// Largest step, s; default 8 x the scene's.
    pub dt_max_s: Option<f64>,
}

/// Runs the ladder of `scene`, returning every run in order (integrator by
/// integrator, largest step first) and telling `obs` as it goes.
pub fn dt_ladder(
    scene: &Scene,
    ladder: &Ladder,
    obs: &mut dyn LadderObserver,
) -> Result<Vec<DtRun>, ConvergenceError> {
    let motion = scene.build_motion()?;
    let base = scene.setup(motion.as_ref());
    let integrators = if ladder.integrators.is_empty() {
        IntegratorKind::ALL.to_vec()
    } else {
        ladder.integrators.clone()
    };
    let levels = ladder.levels.clamp(*LEVELS.start(), *LEVELS.end());
    let dts: Vec<f64> = (0..levels)
        .map(|k| ladder.dt_max_s.unwrap_or(base.dt_s * 8.0) / 2f64.powi(k as i32))
        .collect();
    let out_every = dts[0];
    // The finest run (the reference at an eighth of the finest step) within the limits,
    // before anything is run or allocated.
    crate::simulation::run_size(base.duration_s, dts[levels - 1] / 8.0, out_every)
        .map_err(ConvergenceError::Reference)?;
    let (kind, reference) = reference(scene, &base, motion.as_ref(), dts[levels - 1], out_every)?;
    obs.start(kind, out_every);
    let scale = reference
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(1e-30);
    let mut rows = Vec::new();
    for &k in &integrators {
        let mut prev: Option<f64> = None;
        for &dt in &dts {
            let mut s = base.clone();
            s.dt_s = dt;
            s.integrator = k;
            s.output_every_s = out_every;
            let t0 = Instant::now();
            let res = simulate(&s, motion.as_ref());
            let wall_s = t0.elapsed().as_secs_f64();
            let (rel_error, failure) = match res {
                Ok(r) => {
                    let e = r
                        .canals
                        .iter()
                        .zip(&reference)
                        .flat_map(|(c, rf)| c.volume_m3.iter().zip(rf).map(|(v, w)| (v - w).abs()))
                        .fold(0.0f64, f64::max)
                        / scale;
                    (e, None)
                }
                Err(e) => (f64::NAN, Some(e)),
            };
            let observed_order = match prev {
                Some(p) if rel_error.is_finite() && rel_error > 0.0 && p > 0.0 => {
                    Some((p / rel_error).log2())
                }
                _ => None,
            };
            let run = DtRun {
                integrator: k,
                dt_s: dt,
                rel_error,
                wall_s,
                observed_order,
                failure,
            };
            obs.row(&run);
            rows.push(run);
            prev = Some(rel_error).filter(|e| e.is_finite());
        }
    }
    Ok(rows)
}

/// The reference volume traces, per canal, at every output.
fn reference(
    scene: &Scene,
    base: &SimulationSetup,
    motion: &dyn HeadMotion,
    finest_dt_s: f64,
    out_every: f64,
) -> Result<(Reference, Vec<Vec<f64>>), ConvergenceError> {
    if let Some(f) = closed_form(scene, base) {
        let n = (base.duration_s / out_every).round() as usize;
        let traces = base
            .canals
            .iter()
            .map(|&c| (0..=n).map(|i| f(c, i as f64 * out_every)).collect())
            .collect();
        return Ok((Reference::ClosedForm, traces));
    }
    let mut fine = base.clone();
    fine.dt_s = finest_dt_s / 8.0;
    fine.output_every_s = out_every;
    fine.integrator = IntegratorKind::Exponential;
    let r = simulate(&fine, motion).map_err(ConvergenceError::Reference)?;
    Ok((
        Reference::FineRun,
        r.canals.iter().map(|c| c.volume_m3.clone()).collect(),
    ))
}

/// A canal's volume displacement at a time, m^3.
type Trace = Box<dyn Fn(CanalId, f64) -> f64>;

/// The closed form, where one exists: a velocity step or ramp or sinusoid about a fixed
/// head axis, no otoconia.
fn closed_form(scene: &Scene, setup: &SimulationSetup) -> Option<Trace> {
    if !setup.otoconia.is_empty() {
        return None;
    }
    let SceneMotion::Spec(MotionSpec::Profile(p)) = &scene.motion else {
        return None;
    };
    let cup = setup.cupula;
    let axis = p.axis;
    let proj = move |c: CanalId| axis.dot(&c.arc_normal());
    match p.profile {
        Profile::Step(s) if s.rise_s > 0.0 => {
            let (w, start, rise) = (s.rate_deg_s.to_radians(), s.start_s, s.rise_s);
            Some(Box::new(move |c, t| {
                if t <= start {
                    0.0
                } else {
                    exact::velocity_ramp(&cup, w * proj(c), rise, t - start)[0]
                }
            }))
        }
        Profile::Sinusoid(s) if s.phase_deg == 0.0 => {
            let (w, f) = (s.amplitude_deg_s.to_radians(), s.frequency_hz);
            Some(Box::new(move |c, t| {
                exact::sinusoidal_velocity(&cup, w * proj(c), f, t)[0]
            }))
        }
        _ => None,
    }
}
