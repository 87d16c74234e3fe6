//! Sensitivity and uncertainty: one canal scene run over ranges of its parameters
//! (`vestib sweep`). The algorithm, in [`Plan::new`] and [`Plan::run`]:
//!
//! 1. Read the scene as a TOML document; resolve each `--vary` to the scene key it sets
//!    ([`param`]: dotted paths and aliases) and check that the scene takes the key at
//!    both ends of its range, each alone, so a misspelt key fails before any run.
//! 2. The design ([`design`]): every run's values, grid or seeded Latin hypercube,
//!    bounded before it is allocated.
//! 3. Each run, independently and in parallel (rayon; `jobs` threads): the document
//!    with the run's values set, parsed as a scene file is, run exactly as `vestib
//!    simulate` runs it ([`crate::replay::run_canal_scene`]), and reduced to its
//!    [`Outcome`] at once (the traces are dropped; no file is written per run).
//!
//! A run depends on its values only, and results are kept by run index, so a sweep
//! gives the same outcomes on any number of threads. A run that fails stops the sweep
//! with the run's number and values.

pub mod design;
pub mod outcome;
pub mod param;

pub use design::{DesignKind, DesignName, MAX_RUNS};
pub use outcome::{Outcome, Sensitivity, OUTCOME_COLUMNS};
pub use param::{Param, Vary};

use crate::replay::{run_canal_scene, ReplayError};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use vestib_sim::scene::{Scene, SceneFile};

/// Why a sweep cannot be planned or did not finish.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The scene file cannot be read or is not TOML.
    #[error("{}: {message}", path.display())]
    Scene {
        /// The scene file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// No `--vary`, too many, or two that set the same key.
    #[error("{0}")]
    Params(String),
    /// A `--vary` names no parameter.
    #[error(transparent)]
    Unknown(#[from] param::UnknownParam),
    /// A `--vary` does not fit the scene: its path, or the scene with its value.
    #[error("--vary {vary}: {message}")]
    Rejected {
        /// The flag as given.
        vary: String,
        /// Why, from the path setter or the scene parser.
        message: String,
    },
    /// The design would be too large.
    #[error(transparent)]
    TooManyRuns(#[from] design::TooManyRuns),
    /// A run failed.
    #[error("run {run} ({values}): {message}")]
    Run {
        /// The run's number, from 0 (the `run` column).
        run: usize,
        /// Its values, `radius_um = 5, T_l_s = 4.5`.
        values: String,
        /// Why.
        message: String,
    },
    /// The thread pool could not be built.
    #[error("--jobs {jobs}: cannot start the threads: {message}")]
    Threads {
        /// Threads asked for.
        jobs: usize,
        /// Why.
        message: String,
    },
}

/// A sweep ready to run: the scene document, the parameters and every run's values.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The scene file.
    pub scene_path: PathBuf,
    /// Its `[scene] name`.
    pub scene_name: String,
    /// The parameters, in command-line order.
    pub params: Vec<Param>,
    /// The design.
    pub design: DesignKind,
    /// `values[run][j]`: parameter j's value in the run, as applied (integer keys
    /// rounded).
    pub values: Vec<Vec<f64>>,
    /// The scene document the values are set in.
    doc: toml::Table,
}

/// A finished sweep's outcomes, by run.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SweepRuns {
    /// `outcomes[run]`.
    pub outcomes: Vec<Outcome>,
    /// Whether the scene has loose otoconia (else clearance is empty).
    pub loose_otoconia: bool,
    /// What the first run's recording reader got past (a scene whose motion is a
    /// recording; every run reads the same one).
    pub warnings: Vec<String>,
    /// Threads used.
    pub threads: usize,
}

/// What one run leaves: its outcome, whether its scene had loose otoconia, what its
/// recording reader got past.
struct OneRun {
    outcome: Outcome,
    loose_otoconia: bool,
    warnings: Vec<String>,
}

impl Plan {
    /// Reads `scene`, resolves and checks `varies` against it and computes the design.
    pub fn new(scene: &Path, varies: &[Vary], design: DesignKind) -> Result<Self, SweepError> {
        let scene_err = |message: String| SweepError::Scene {
            path: scene.to_path_buf(),
            message,
        };
        let text = std::fs::read_to_string(scene)
            .map_err(|e| scene_err(format!("cannot read the scene: {e}")))?;
        // The scene as it is, first: its own errors with its own line numbers.
        let base = SceneFile::from_toml(&text, scene)
            .and_then(SceneFile::into_canal)
            .map_err(|e| scene_err(e.message))?;
        let doc: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| scene_err(e.message().to_string()))?;
        let params = resolve_all(varies)?;
        for p in &params {
            for end in [p.vary.lo, p.vary.hi] {
                scene_with(&doc, scene, &[p], &[p.applied(end)]).map_err(|message| {
                    SweepError::Rejected {
                        vary: p.vary.to_string(),
                        message,
                    }
                })?;
            }
        }
        let values = match design {
            DesignKind::Grid => {
                let points: Vec<usize> = params
                    .iter()
                    .map(|p| p.vary.points.unwrap_or(design::DEFAULT_POINTS))
                    .collect();
                design::grid_runs(&points)?;
                let axes: Vec<Vec<f64>> = params
                    .iter()
                    .zip(&points)
                    .map(|(p, &n)| design::linspace(p.vary.lo, p.vary.hi, n))
                    .collect();
                design::grid(&axes)?
            }
            DesignKind::Lhs { runs, seed } => {
                let ranges: Vec<(f64, f64)> =
                    params.iter().map(|p| (p.vary.lo, p.vary.hi)).collect();
                design::latin_hypercube(&ranges, runs, seed)?
            }
        };
        let values = values
            .into_iter()
            .map(|row| {
                row.iter()
                    .zip(&params)
                    .map(|(v, p)| p.applied(*v))
                    .collect()
            })
            .collect();
        Ok(Plan {
            scene_path: scene.to_path_buf(),
            scene_name: base.name,
            params,
            design,
            values,
            doc,
        })
    }

    /// Number of runs.
    pub fn runs(&self) -> usize {
        self.values.len()
    }

    /// The scene of run `run` (its values set in the document, parsed).
    pub fn scene(&self, run: usize) -> Result<Scene, SweepError> {
        let err = |message: String| SweepError::Run {
            run,
            values: self.describe_values(run),
            message,
        };
        let values = self.values.get(run).ok_or_else(|| {
            err(format!(
                "the sweep has {} runs, numbered from 0",
                self.runs()
            ))
        })?;
        let refs: Vec<&Param> = self.params.iter().collect();
        scene_with(&self.doc, &self.scene_path, &refs, values).map_err(err)
    }

    /// `radius_um = 5, T_l_s = 4.5`: run `run`'s values (empty past the last run).
    pub fn describe_values(&self, run: usize) -> String {
        self.params
            .iter()
            .zip(self.values.get(run).map_or(&[][..], Vec::as_slice))
            .map(|(p, v)| format!("{} = {v}", p.column))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Runs every run on `jobs` threads (`None`: all cores), calling `done(n)` with the
    /// number finished after each; outcomes by run index.
    pub fn run(
        &self,
        jobs: Option<usize>,
        done: &(dyn Fn(usize) + Sync),
    ) -> Result<SweepRuns, SweepError> {
        self.run_points(0..self.runs(), jobs, done)
    }

    /// Runs `points` (a range of run indices; a batch task's share) on `jobs` threads
    /// (`None`: the current pool), as [`Self::run`]: outcomes in run order.
    pub fn run_points(
        &self,
        points: std::ops::Range<usize>,
        jobs: Option<usize>,
        done: &(dyn Fn(usize) + Sync),
    ) -> Result<SweepRuns, SweepError> {
        let points = points.start.min(self.runs())..points.end.min(self.runs());
        let Some(jobs) = jobs else {
            return self.run_here(points, done);
        };
        rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build()
            .map_err(|e| SweepError::Threads {
                jobs,
                message: e.to_string(),
            })?
            .install(|| self.run_here(points, done))
    }

    /// [`Self::run_points`] in the current rayon pool.
    fn run_here(
        &self,
        points: std::ops::Range<usize>,
        done: &(dyn Fn(usize) + Sync),
    ) -> Result<SweepRuns, SweepError> {
        let finished = AtomicUsize::new(0);
        let failed = AtomicBool::new(false);
        let results: Vec<Option<Result<OneRun, SweepError>>> = points
            .into_par_iter()
            .map(|run| {
                // After a failure the rest are skipped; the lowest failed run is reported.
                if failed.load(Ordering::Relaxed) {
                    return None;
                }
                let r = self.one_run(run);
                if r.is_err() {
                    failed.store(true, Ordering::Relaxed);
                }
                done(finished.fetch_add(1, Ordering::Relaxed) + 1);
                Some(r)
            })
            .collect();
        let mut outcomes = Vec::with_capacity(results.len());
        let (mut loose_otoconia, mut warnings) = (false, None);
        for r in results.into_iter().flatten() {
            let r = r?;
            loose_otoconia |= r.loose_otoconia;
            warnings.get_or_insert(r.warnings);
            outcomes.push(r.outcome);
        }
        Ok(SweepRuns {
            outcomes,
            loose_otoconia,
            warnings: warnings.unwrap_or_default(),
            threads: rayon::current_num_threads(),
        })
    }

    /// Run `run`.
    fn one_run(&self, run: usize) -> Result<OneRun, SweepError> {
        let scene = self.scene(run)?;
        let (r, _) = run_canal_scene(&scene).map_err(|e| SweepError::Run {
            run,
            values: self.describe_values(run),
            message: match e {
                ReplayError::Scene(s) => s.message,
                other => other.to_string(),
            },
        })?;
        Ok(OneRun {
            outcome: Outcome::of(&r.summary),
            loose_otoconia: scene.otoconia.iter().any(|o| !o.attached),
            warnings: r.warnings,
        })
    }
}

/// The parameters of `varies`: at least one, at most [`param::MAX_PARAMS`], no two
/// setting the same key.
fn resolve_all(varies: &[Vary]) -> Result<Vec<Param>, SweepError> {
    if varies.is_empty() {
        return Err(SweepError::Params(
            "give at least one --vary NAME=LO:HI[:N], e.g. --vary radius=5:15:3".into(),
        ));
    }
    if varies.len() > param::MAX_PARAMS {
        return Err(SweepError::Params(format!(
            "{} --vary flags: a sweep varies at most {}",
            varies.len(),
            param::MAX_PARAMS
        )));
    }
    let params = varies
        .iter()
        .map(Param::resolve)
        .collect::<Result<Vec<_>, _>>()?;
    for (i, a) in params.iter().enumerate() {
        for b in &params[..i] {
            if a.path.overlaps(&b.path) || a.column == b.column {
                return Err(SweepError::Params(format!(
                    "--vary {} and --vary {} both set {}; vary each key once",
                    b.vary, a.vary, a.path
                )));
            }
        }
    }
    Ok(params)
}

/// The scene `doc` (read from `path`) with `params` set to `values`, parsed as a scene
/// file is; the message of what does not fit.
fn scene_with(
    doc: &toml::Table,
    path: &Path,
    params: &[&Param],
    values: &[f64],
) -> Result<Scene, String> {
    let mut doc = doc.clone();
    for (p, v) in params.iter().zip(values) {
        param::set_number(&mut doc, &p.path, &p.toml_value(*v)).map_err(|e| e.to_string())?;
    }
    let text = toml::to_string(&doc).map_err(|e| format!("cannot write the scene: {e}"))?;
    SceneFile::from_toml(&text, path)
        .and_then(SceneFile::into_canal)
        .map_err(|e| {
            let values: Vec<String> = params
                .iter()
                .zip(values)
                .map(|(p, v)| format!("{} = {v}", p.path))
                .collect();
            format!(
                "{} with {}: {}",
                path.display(),
                values.join(", "),
                without_line(&e.message)
            )
        })
}

/// The scene parser's message without its `line N: ` prefix: the line is of the
/// rewritten document, which the user never sees.
fn without_line(message: &str) -> &str {
    message
        .strip_prefix("line ")
        .and_then(|rest| {
            let digits = rest.len() - rest.trim_start_matches(|c: char| c.is_ascii_digit()).len();
            (digits > 0).then(|| rest[digits..].strip_prefix(": "))?
        })
        .unwrap_or(message)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_of_the_rewritten_document_is_dropped() {
        assert_eq!(
            without_line("line 12: unknown field `x`"),
            "unknown field `x`"
        );
        assert_eq!(without_line("unknown field `x`"), "unknown field `x`");
        assert_eq!(without_line("line x: y"), "line x: y");
    }

    fn dix_hallpike() -> PathBuf {
        crate::testdata::workspace_root().join("sim/scenes/dix-hallpike-right-posterior.toml")
    }

    fn vary(s: &str) -> Vary {
        s.parse().unwrap()
    }

    #[test]
    fn a_plan_sets_each_runs_values_in_the_scene() {
        let p = Plan::new(
            &dix_hallpike(),
            &[
                vary("radius=5:15:3"),
                vary("count=1:4:2"),
                vary("T_l=4:6:2"),
            ],
            DesignKind::Grid,
        )
        .unwrap();
        assert_eq!(p.runs(), 12);
        assert_eq!(p.values[0], [5.0, 1.0, 4.0]);
        assert_eq!(p.values[11], [15.0, 4.0, 6.0]);
        let s = p.scene(3).unwrap();
        assert_eq!(p.values[3], [5.0, 4.0, 6.0]);
        assert_eq!(s.otoconia.len(), 4);
        assert!((s.otoconia[0].params.radius_m - 5e-6).abs() < 1e-18);
        assert_eq!(s.cupula.long_time_constant_s, 6.0);
        assert_eq!(p.describe_values(3), "radius_um = 5, count = 4, T_l_s = 6");
        let e = p.scene(12).unwrap_err().to_string();
        assert_eq!(e, "run 12 (): the sweep has 12 runs, numbered from 0");
    }

    #[test]
    fn keys_the_scene_does_not_take_fail_before_any_run() {
        let e = |v: &[&str]| {
            let v: Vec<Vary> = v.iter().map(|s| vary(s)).collect();
            Plan::new(&dix_hallpike(), &v, DesignKind::Grid)
                .unwrap_err()
                .to_string()
        };
        let m = e(&["endolymph.viscosity=1e-3:2e-3"]);
        assert!(
            m.starts_with("--vary endolymph.viscosity=0.001:0.002: ")
                && m.contains("endolymph.viscosity = 0.001")
                && m.contains("unknown field `viscosity`")
                && m.contains("viscosity_pa_s")
                && !m.contains("line "),
            "{m}"
        );
        let m = e(&["start=0:100"]);
        assert!(m.contains("s_mm = 100 is outside the canal"), "{m}");
        let m = e(&["motion.name=1:2"]);
        assert!(m.contains("only numeric keys"), "{m}");
        let m = e(&["radius=1:2", "otoconia.0.radius_um=1:2"]);
        assert!(m.contains("both set otoconia.0.radius_um"), "{m}");
        let m = e(&["radius=1:2:1001", "T_l=4:6:1000"]);
        assert!(m.contains("1001 x 1000 points make 1001000 runs"), "{m}");
    }
}
