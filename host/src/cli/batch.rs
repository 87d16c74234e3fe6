//! The flags of `vestib batch` (plan, run, status, merge, slurm).

use super::sim::SweepDesignArgs;
use super::study::EpochsArgs;
use super::values::{parse_finite, parse_from_str};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Subcommand, Debug)]
pub enum BatchCommand {
    /// Plan a batch: the tasks, their inputs' hashes and the measured cost.
    #[command(
        long_about = "Plan a batch of independent work in BATCH_DIR (--out): a \
                      manifest.json with the vestib version, the kind's exact settings, the \
                      size and SHA-256 of every input, and the tasks: for epochs and counts \
                      one per input file, or groups of files of similar size \
                      (--files-per-task N, or --target-task-min M from the measured cost); \
                      for sweep one per chunk of sweep points (--points-per-task N or \
                      --target-task-min M). Unless --no-estimate, a sample of the work is run \
                      here first and the plan prints the CPU-hours and the wall time of the \
                      array at --concurrency tasks at once, with the memory it measured.\n\n\
                      Examples:\n  \
                      vestib batch plan epochs cohort/*.gt3x --out-dir results --out study.batch\n  \
                      vestib batch plan epochs cohort/*.gt3x --target-task-min 20 --concurrency 320 --out study.batch\n  \
                      vestib batch plan counts raw/*.cwa --epoch-s 60 --out-dir counts --out counts.batch\n  \
                      vestib batch plan sweep sim/scenes/dix-hallpike-right-posterior-population.toml \\\n    \
                      --design lhs --runs 1000 --vary radius=3:15 --points-per-task 50 --out-dir dh-sweep --out dh.batch"
    )]
    Plan(PlanArgs),
    /// Run one task (`--task I`, default $SLURM_ARRAY_TASK_ID) or every task (`--all`).
    #[command(
        long_about = "Run one task of a batch (--task I, or $SLURM_ARRAY_TASK_ID \
                      inside a Slurm array) or every task not yet done (--all, on this \
                      machine's rayon pool). Each task writes its part to \
                      BATCH_DIR/parts/NNNNN atomically (a temporary folder, then a rename) \
                      with the SHA-256 of each file; a task whose part exists and matches is \
                      skipped, so a rerun resumes. Threads per task: --threads, else \
                      $SLURM_CPUS_PER_TASK, else all cores; never more. A bad input fails \
                      its own task with the usual error (kept in the part and in `batch \
                      status`); the other tasks go on.\n\n\
                      Examples:\n  \
                      vestib batch run study.batch --task 3\n  \
                      vestib batch run study.batch --all --threads 2"
    )]
    Run(RunArgs),
    /// Which tasks are done, missing or failed (with their errors).
    #[command(long_about = "List a batch's tasks by state: done (part whole and \
                      matching), failed (with the error text and the inputs it held) and \
                      missing (never run, or a part that no longer matches). Exit status 0 \
                      when every task is done.\n\nExample:\n  vestib batch status study.batch")]
    Status(StatusArgs),
    /// Merge the parts in task order into the files the single-machine command writes.
    #[command(long_about = "Merge a batch's parts into exactly the files the \
                      single-machine command writes, byte for byte: for epochs days.csv, \
                      participants.csv, settings.json (and per-participant files); for \
                      counts one <stem>.counts<N>s.csv per input; for sweep sweep.csv, \
                      design.json and the figures. Failed tasks are listed with the inputs \
                      they held; missing tasks stop the merge unless --partial.\n\n\
                      Example:\n  vestib batch merge study.batch")]
    Merge(MergeArgs),
    /// Write (and with --submit, submit) the sbatch scripts: a job array and a merge.
    #[command(
        long_about = "Write BATCH_DIR/slurm/array.sbatch (a job array over the \
                      tasks not yet done, --array=...%K with --max-concurrent K) and \
                      merge.sbatch (vestib batch merge, submitted with \
                      --dependency=afterany on the array). --mem and --time default to \
                      suggestions from the plan's measured cost (1.5 x the measured peak \
                      memory + 256 MB; twice the longest task's estimate + 5 min). With \
                      --submit, calls sbatch for both and prints the job ids.\n\n\
                      Examples:\n  \
                      vestib batch slurm study.batch --partition short --max-concurrent 100 --submit\n  \
                      vestib batch slurm study.batch --cpus-per-task 4 --mem 2G --time 00:30:00"
    )]
    Slurm(SlurmArgs),
}

#[derive(Args, Debug)]
pub struct PlanArgs {
    #[command(subcommand)]
    pub kind: PlanKind,
}

#[derive(Subcommand, Debug)]
pub enum PlanKind {
    /// `vestib epochs` over participant files (epoch or raw files).
    Epochs(PlanEpochsArgs),
    /// `vestib counts` of each raw file.
    Counts(PlanCountsArgs),
    /// `vestib sweep` of a canal scene.
    Sweep(PlanSweepArgs),
}

/// How the plan groups, measures and projects.
#[derive(Args, Debug, Clone)]
pub struct PlanOpts {
    /// The batch directory to create.
    #[arg(long, value_name = "BATCH_DIR")]
    pub out: PathBuf,
    /// Group the work so each task takes about M minutes of CPU (from the measured
    /// sample), e.g. --target-task-min 20.
    #[arg(value_parser = parse_finite, long, value_name = "M")]
    pub target_task_min: Option<f64>,
    /// Tasks at once for the wall-time projection, e.g. the array's %K or a cluster's
    /// cores. Default: this machine's cores.
    #[arg(long, value_name = "K")]
    pub concurrency: Option<usize>,
    /// Skip the measured sample (no cost estimate, no --target-task-min).
    #[arg(long)]
    pub no_estimate: bool,
}

#[derive(Args, Debug)]
pub struct PlanEpochsArgs {
    #[command(flatten)]
    pub epochs: EpochsArgs,
    /// Input files per task (grouped by size). Default 1.
    #[arg(long, value_name = "N", conflicts_with = "target_task_min")]
    pub files_per_task: Option<usize>,
    #[command(flatten)]
    pub plan: PlanOpts,
}

#[derive(Args, Debug)]
pub struct PlanCountsArgs {
    /// Raw recordings (.gt3x, .cwa, ActiLife RAW CSV, raw CSV in g with a detectable
    /// header).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Epoch length, s.
    #[arg(long, default_value_t = 60)]
    pub epoch_s: u16,
    /// Output axis order, e.g. `y,x,z`. Default: the reader's (see `vestib counts`).
    #[arg(long, value_name = "A,B,C", value_parser = parse_from_str::<vestib_firmware::frame::AxisOrder>)]
    pub axis_order: Option<vestib_firmware::frame::AxisOrder>,
    /// Where `batch merge` writes the counts CSVs.
    #[arg(long, default_value = "counts-out")]
    pub out_dir: PathBuf,
    /// Input files per task (grouped by size). Default 1.
    #[arg(long, value_name = "N", conflicts_with = "target_task_min")]
    pub files_per_task: Option<usize>,
    #[command(flatten)]
    pub plan: PlanOpts,
}

#[derive(Args, Debug)]
pub struct PlanSweepArgs {
    #[command(flatten)]
    pub sweep: SweepDesignArgs,
    /// Where `batch merge` writes sweep.csv, design.json and the figures. Default:
    /// <scene stem>-sweep.
    #[arg(long)]
    pub out_dir: Option<PathBuf>,
    /// Sweep points per task. Default 25.
    #[arg(long, value_name = "N", conflicts_with = "target_task_min")]
    pub points_per_task: Option<usize>,
    #[command(flatten)]
    pub plan: PlanOpts,
}

#[derive(Args, Debug)]
pub struct RunArgs {
    /// The batch directory.
    pub dir: PathBuf,
    /// The task to run. Default: $SLURM_ARRAY_TASK_ID.
    #[arg(long, value_name = "I", conflicts_with = "all")]
    pub task: Option<usize>,
    /// Run every task not yet done, here.
    #[arg(long)]
    pub all: bool,
    /// Threads. Default: $SLURM_CPUS_PER_TASK, else all cores.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

#[derive(Args, Debug)]
pub struct StatusArgs {
    /// The batch directory.
    pub dir: PathBuf,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The batch directory.
    pub dir: PathBuf,
    /// Merge the parts there are even if tasks are missing (the outputs then lack
    /// their inputs; they are listed).
    #[arg(long)]
    pub partial: bool,
}

#[derive(Args, Debug)]
pub struct SlurmArgs {
    /// The batch directory.
    pub dir: PathBuf,
    /// Partition (default: the cluster's).
    #[arg(long, value_name = "P")]
    pub partition: Option<String>,
    /// Time limit per task, e.g. 00:30:00. Default: suggested from the plan.
    #[arg(long, value_name = "T")]
    pub time: Option<String>,
    /// Memory per task, e.g. 2G. Default: suggested from the plan.
    #[arg(long, value_name = "M")]
    pub mem: Option<String>,
    /// Tasks at once (the array's %K).
    #[arg(long, value_name = "K")]
    pub max_concurrent: Option<usize>,
    /// CPUs per task (its threads).
    #[arg(long, value_name = "C", default_value_t = 1)]
    pub cpus_per_task: usize,
    /// Submit both scripts with sbatch and print the job ids.
    #[arg(long)]
    pub submit: bool,
}

/// Parses a kind's own arguments as its command does (`epochs FILES ARGS...`).
#[derive(Parser, Debug)]
#[command(no_binary_name = true)]
pub struct Reparse<T: Args> {
    #[command(flatten)]
    pub inner: T,
}

impl<T: Args> Reparse<T> {
    /// `words` parsed as T's flags, or the error clap gives.
    pub fn words(words: &[String]) -> Result<T, String> {
        Self::try_parse_from(words)
            .map(|r| r.inner)
            .map_err(|e| format!("the manifest's settings: {e}"))
    }
}
