//! `vestib sweep`: a canal scene over ranges of its parameters. Settings -> the plan
//! (design, checked against the scene) -> the runs in parallel, with a progress bar ->
//! sweep.csv, design.json, the figures and the text summary.

use super::CmdResult;
use std::path::PathBuf;
use std::time::Instant;
use vestib::output::progress::Progress;
use vestib::sweep::{DesignKind, Plan, Vary};

/// What `vestib sweep` was asked.
#[derive(Clone, Debug)]
pub struct SweepCmd {
    /// The canal scene file.
    pub scene: PathBuf,
    /// The parameters and their ranges, in command-line order.
    pub varies: Vec<Vary>,
    /// Grid or Latin hypercube.
    pub design: DesignKind,
    /// Output folder.
    pub out: PathBuf,
    /// Threads (`None`: all cores).
    pub jobs: Option<usize>,
    /// The command line that reproduces the sweep (for design.json).
    pub command: String,
}

/// Plans, runs and writes the sweep, and prints its summary.
pub fn run(a: &SweepCmd) -> CmdResult {
    let plan = Plan::new(&a.scene, &a.varies, a.design).map_err(|e| e.to_string())?;
    let total = plan.runs();
    let started = Instant::now();
    let progress = Progress::start(&format!("sweep {}", plan.scene_name));
    let runs = plan.run(a.jobs, &|done| {
        progress.set(done as f64 / total as f64, format!("{done}/{total} runs"))
    });
    progress.finish();
    let runs = runs.map_err(|e| e.to_string())?;
    let wall_s = started.elapsed().as_secs_f64();
    for w in &runs.warnings {
        eprintln!("warning: {w}");
    }
    let files = vestib::output::sweep::write_all(&a.out, &plan, &runs, &a.command)
        .map_err(|e| e.to_string())?;
    print!("{}", vestib::output::sweep::describe(&plan, &runs, wall_s));
    println!("outputs in {}/ ({})", a.out.display(), files.join(", "));
    Ok(())
}
