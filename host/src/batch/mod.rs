//! Batches of independent work (participant files, sweep points) run as tasks: a
//! manifest planned once, tasks run anywhere (a Slurm job array, or locally) that each
//! write one part atomically, and a merge of the parts in task order into exactly the
//! files the single-machine command writes.
//!
//! A batch directory holds:
//!
//! ```text
//! manifest.json          what to do: vestib version, kind, settings, inputs (size and
//!                        SHA-256), tasks, the measured cost estimate
//! parts/00007/           task 7's outputs and record.json (each file's SHA-256); the
//!                        directory is written as parts/.00007.tmp-* and renamed, so a
//!                        part exists whole or not at all
//! parts/00007.failed.json  why task 7 failed (its error text and inputs)
//! slurm/                 the sbatch scripts and the tasks' logs
//! ```
//!
//! A task is **done** when its part exists, its record names this manifest (by its
//! SHA-256) and every file matches its checksum; a done task is skipped, so reruns
//! resume. What a task does is its kind's ([`Kind`]); the commands supply it, this
//! module keeps the bookkeeping.

pub mod slurm;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::io::Read;
use std::path::{Path, PathBuf};

/// The manifest's file name in a batch directory.
pub const MANIFEST: &str = "manifest.json";

/// Most tasks a batch may have (a Slurm array's default `MaxArraySize` is 1001; sites
/// raise it; 100 000 tasks is far beyond any).
pub const MAX_TASKS: usize = 100_000;

/// Most inputs a batch may have (UK Biobank's 100 000 recordings fit).
pub const MAX_INPUTS: usize = 1_000_000;

/// What the tasks do.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// `vestib epochs` over participant files: days.csv, participants.csv,
    /// settings.json (and per-participant files when asked).
    Epochs,
    /// `vestib counts` of each raw file: `<stem>.counts<N>s.csv` per file.
    Counts,
    /// `vestib sweep` of a scene: sweep.csv, design.json, the figures.
    Sweep,
}

impl Kind {
    /// The kind as a command name.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Epochs => "epochs",
            Kind::Counts => "counts",
            Kind::Sweep => "sweep",
        }
    }
}

/// One input file, as it was when the batch was planned.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Input {
    /// As given (relative to [`Manifest::cwd`]).
    pub path: PathBuf,
    /// Size, bytes.
    pub bytes: u64,
    /// SHA-256 of the content, hex.
    pub sha256: String,
}

/// One task: inputs (epochs, counts) or a range of sweep points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Task {
    /// Its index, from 0 (the Slurm array index).
    pub id: usize,
    /// Indices into [`Manifest::inputs`] (epochs, counts).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub inputs: Vec<usize>,
    /// Sweep points `[first, end)` (sweep).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<[usize; 2]>,
    /// Estimated CPU time, s (from the plan's measured sample).
    pub estimated_cpu_s: f64,
}

/// What the plan measured and what it projects.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// What was measured (`2 files, 41.3 MB` or `3 sweep points`).
    pub sample: String,
    /// CPU seconds per unit of work (per input byte, or per sweep point).
    pub cpu_s_per_unit: f64,
    /// The unit: `byte` or `point`.
    pub unit: String,
    /// Peak resident memory of the measuring process, MB.
    pub peak_rss_mb: f64,
    /// All tasks' CPU time, hours.
    pub total_cpu_h: f64,
    /// Tasks run at once in the projection.
    pub concurrency: usize,
    /// Wall time of the array at that concurrency, s (longest-first list scheduling).
    pub wall_s: f64,
}

/// A batch's plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The vestib that planned it; `batch run` refuses another.
    pub vestib_version: String,
    /// What the tasks do.
    pub kind: Kind,
    /// The kind's settings as command-line arguments (canonical: every setting spelled
    /// out), which every task parses exactly as the single-machine command would.
    pub args: Vec<String>,
    /// The single-machine command that writes the same outputs.
    pub command: String,
    /// Working directory of the plan: tasks and the merge run there, so relative
    /// paths mean what they meant.
    pub cwd: PathBuf,
    /// Where `batch merge` writes the outputs.
    pub out_dir: PathBuf,
    /// Input files (for a sweep: the scene).
    pub inputs: Vec<Input>,
    /// The tasks.
    pub tasks: Vec<Task>,
    /// Sweep points in all (sweep).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<usize>,
    /// The measured cost.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimate: Option<Estimate>,
}

/// Why a batch step failed: each names the file or task and what to do.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// A file or folder of the batch or an input could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A task's work failed: its text, from the command that ran it.
    #[error("task {task}: {message}")]
    Task {
        /// The task.
        task: usize,
        /// The work's error.
        message: String,
    },
    /// Anything else, in words (a damaged manifest, a bad option, sbatch's answer).
    #[error("{0}")]
    Msg(String),
}

impl From<String> for BatchError {
    fn from(s: String) -> Self {
        BatchError::Msg(s)
    }
}

/// The binary's commands report errors as text.
impl From<BatchError> for String {
    fn from(e: BatchError) -> Self {
        e.to_string()
    }
}

/// A batch step's result.
pub type BatchResult<T> = Result<T, BatchError>;

/// The [`BatchError::Io`] of `path`.
fn io(path: &Path) -> impl FnOnce(std::io::Error) -> BatchError + '_ {
    move |source| BatchError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// SHA-256 of a file, hex.
pub fn sha256_file(path: &Path) -> BatchResult<String> {
    let mut f = std::fs::File::open(path).map_err(io(path))?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = f.read(&mut buf).map_err(io(path))?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(hex(&h.finalize()))
}

/// SHA-256 of bytes, hex.
pub fn sha256_bytes(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

fn hex(d: &[u8]) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// The inputs, hashed (size and SHA-256), in the order given.
pub fn hash_inputs(paths: &[PathBuf]) -> BatchResult<Vec<Input>> {
    if paths.len() > MAX_INPUTS {
        return Err(BatchError::Msg(format!(
            "{} inputs: a batch holds at most {MAX_INPUTS}; split the cohort into several batches",
            paths.len()
        )));
    }
    use rayon::prelude::*;
    paths
        .par_iter()
        .map(|p| {
            let bytes = std::fs::metadata(p).map_err(io(p))?.len();
            Ok(Input {
                path: p.clone(),
                bytes,
                sha256: sha256_file(p)?,
            })
        })
        .collect()
}

/// How inputs are grouped into tasks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Grouping {
    /// N files per task.
    FilesPerTask(usize),
    /// As many files as fill about this many CPU seconds (at least one per task).
    TargetCpuS(f64),
}

/// Groups of input indices: the inputs sorted by size (largest first, ties in input
/// order), cut into consecutive groups, so a task holds files of similar size.
/// `cost(i)` is input i's estimated CPU seconds.
pub fn group_inputs(
    inputs: &[Input],
    grouping: Grouping,
    cost: &dyn Fn(usize) -> f64,
) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..inputs.len()).collect();
    order.sort_by(|&a, &b| inputs[b].bytes.cmp(&inputs[a].bytes).then(a.cmp(&b)));
    let mut groups: Vec<Vec<usize>> = Vec::new();
    match grouping {
        Grouping::FilesPerTask(n) => {
            for chunk in order.chunks(n.max(1)) {
                groups.push(chunk.to_vec());
            }
        }
        Grouping::TargetCpuS(target) => {
            let mut current: Vec<usize> = Vec::new();
            let mut sum = 0.0;
            for i in order {
                let c = cost(i);
                if !current.is_empty() && sum + c > target {
                    groups.push(std::mem::take(&mut current));
                    sum = 0.0;
                }
                current.push(i);
                sum += c;
            }
            if !current.is_empty() {
                groups.push(current);
            }
        }
    }
    groups
}

/// Sweep points `0..points` in consecutive chunks of `per_task`.
pub fn point_ranges(points: usize, per_task: usize) -> Vec<[usize; 2]> {
    let per = per_task.max(1);
    (0..points)
        .step_by(per)
        .map(|a| [a, (a + per).min(points)])
        .collect()
}

/// Wall time of running tasks of `costs` seconds on `slots` at once, longest first
/// (list scheduling: each next task on the slot that frees first).
pub fn makespan_s(costs: &[f64], slots: usize) -> f64 {
    let mut sorted: Vec<f64> = costs.to_vec();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let mut free = vec![0.0f64; slots.max(1)];
    for c in sorted {
        let (i, _) = free
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .unwrap_or((0, &0.0));
        free[i] += c;
    }
    free.into_iter().fold(0.0, f64::max)
}

/// Peak resident memory of this process so far, MB (Linux `/proc/self/status`
/// VmHWM; 0 where unknown).
pub fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|t| {
            t.lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

/// CPU time (user + system, all threads) of this process so far, s (Linux
/// `/proc/self/stat` fields 14 and 15, in USER_HZ = 100 ticks per second, fixed by the
/// kernel's ABI; 0 where unknown).
pub fn cpu_time_s() -> f64 {
    let Ok(t) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // The command name (field 2) is in parentheses and may hold spaces.
    let Some(rest) = t.rsplit_once(')').map(|(_, r)| r) else {
        return 0.0;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    // After ")": field 3 is f[0], so utime (14) is f[11] and stime (15) f[12].
    let tick = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}

impl Manifest {
    /// Reads `dir/manifest.json`.
    pub fn read(dir: &Path) -> BatchResult<Self> {
        let p = dir.join(MANIFEST);
        let text = std::fs::read_to_string(&p).map_err(|e| {
            format!(
                "{}: {e}; a batch directory is made by `vestib batch plan ... --out {}`",
                p.display(),
                dir.display()
            )
        })?;
        let m: Manifest = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a vestib batch manifest: {e}", p.display()))?;
        if m.tasks.len() > MAX_TASKS || m.inputs.len() > MAX_INPUTS {
            return Err(BatchError::Msg(format!(
                "{}: {} tasks and {} inputs, more than a batch holds ({MAX_TASKS}, {MAX_INPUTS})",
                p.display(),
                m.tasks.len(),
                m.inputs.len()
            )));
        }
        for (i, t) in m.tasks.iter().enumerate() {
            if t.id != i || t.inputs.iter().any(|&k| k >= m.inputs.len()) {
                return Err(BatchError::Msg(format!(
                    "{}: task {i} is damaged (its id or an input index is out of place); plan the batch again",
                    p.display()
                )));
            }
        }
        Ok(m)
    }

    /// Writes `dir/manifest.json` (atomically: a temporary file, then rename).
    pub fn write(&self, dir: &Path) -> BatchResult<()> {
        std::fs::create_dir_all(dir.join("parts")).map_err(io(dir))?;
        let text =
            serde_json::to_string_pretty(self).map_err(|e| BatchError::Msg(e.to_string()))? + "\n";
        write_atomic(&dir.join(MANIFEST), text.as_bytes())
    }

    /// SHA-256 of the manifest file: what a part's record names.
    pub fn digest(dir: &Path) -> BatchResult<String> {
        sha256_file(&dir.join(MANIFEST))
    }

    /// The task `id`, or an error naming the range.
    pub fn task(&self, id: usize) -> BatchResult<&Task> {
        self.tasks.get(id).ok_or_else(|| {
            BatchError::Msg(format!(
                "task {id}: this batch has tasks 0 to {}",
                self.tasks.len().saturating_sub(1)
            ))
        })
    }
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> BatchResult<()> {
    let tmp = tmp_name(path);
    std::fs::write(&tmp, bytes).map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))
}

fn tmp_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    path.with_file_name(format!(".{name}.tmp-{}-{nanos}", std::process::id()))
}

/// A finished task's record (`parts/NNNNN/record.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The task.
    pub task: usize,
    /// SHA-256 of the manifest it was run for.
    pub manifest_sha256: String,
    /// Each file of the part and its SHA-256, sorted by name.
    pub files: Vec<(String, String)>,
    /// Inputs of the task that failed and why (the task failed; the rest of its part
    /// is kept and merged, as the single-machine command keeps the other files).
    #[serde(default)]
    pub errors: Vec<String>,
    /// Wall time of the task, s.
    pub wall_s: f64,
    /// CPU time of the task's process, s.
    pub cpu_s: f64,
    /// Peak resident memory of the task's process, MB.
    pub peak_rss_mb: f64,
    /// Threads the task used.
    pub threads: usize,
}

/// `parts/NNNNN` of task `id`.
pub fn part_dir(dir: &Path, id: usize) -> PathBuf {
    dir.join("parts").join(format!("{id:05}"))
}

fn failed_path(dir: &Path, id: usize) -> PathBuf {
    dir.join("parts").join(format!("{id:05}.failed.json"))
}

/// What a task's part says.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskState {
    /// Done: its part is whole and matches.
    Done(Record),
    /// Its part is whole but some of its inputs failed (the rest is kept).
    DoneWithErrors(Record),
    /// It failed: the error text.
    Failed(String),
    /// Not run (or its part does not match: named in the text).
    Missing(Option<String>),
}

impl TaskState {
    /// Whether the task need not run again.
    pub fn is_done(&self) -> bool {
        matches!(self, TaskState::Done(_))
    }
}

/// The state of task `id` for the manifest of digest `manifest_sha256`.
pub fn task_state(dir: &Path, id: usize, manifest_sha256: &str) -> TaskState {
    let part = part_dir(dir, id);
    let rec_path = part.join("record.json");
    if let Ok(text) = std::fs::read_to_string(&rec_path) {
        let rec: Record = match serde_json::from_str(&text) {
            Ok(r) => r,
            Err(e) => return TaskState::Missing(Some(format!("damaged record.json: {e}"))),
        };
        if rec.manifest_sha256 != manifest_sha256 {
            return TaskState::Missing(Some("part of an earlier plan".into()));
        }
        for (name, sha) in &rec.files {
            match sha256_file(&part.join(name)) {
                Ok(s) if &s == sha => {}
                Ok(_) => {
                    return TaskState::Missing(Some(format!("{name} changed since it was written")))
                }
                Err(e) => return TaskState::Missing(Some(e.to_string())),
            }
        }
        return if rec.errors.is_empty() {
            TaskState::Done(rec)
        } else {
            TaskState::DoneWithErrors(rec)
        };
    }
    if let Ok(text) = std::fs::read_to_string(failed_path(dir, id)) {
        let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
        return TaskState::Failed(
            v["error"]
                .as_str()
                .unwrap_or("failed (damaged failure record)")
                .to_string(),
        );
    }
    TaskState::Missing(None)
}

/// What a task's work reports to [`run_task`].
#[derive(Clone, Debug, Default)]
pub struct WorkReport {
    /// Inputs that failed, with their errors (the task fails; its part is kept).
    pub errors: Vec<String>,
}

/// What [`run_task`] did.
#[derive(Clone, Debug, PartialEq)]
pub enum Ran {
    /// The part was already there and matched.
    Skipped,
    /// Ran and wrote its part.
    Done,
    /// Ran and wrote its part, but some inputs failed (their errors).
    DoneWithErrors(Vec<String>),
}

/// Runs task `id` unless it is done: `work` writes the task's outputs into the
/// temporary folder it is given; the folder then gets its record and is renamed into
/// place. A failure of `work` leaves `parts/NNNNN.failed.json` with its text.
pub fn run_task(
    dir: &Path,
    m: &Manifest,
    id: usize,
    threads: usize,
    work: &dyn Fn(&Task, &Path) -> Result<WorkReport, String>,
) -> BatchResult<Ran> {
    let task = m.task(id)?;
    let digest = Manifest::digest(dir)?;
    if task_state(dir, id, &digest).is_done() {
        return Ok(Ran::Skipped);
    }
    let part = part_dir(dir, id);
    let tmp = tmp_name(&part);
    std::fs::create_dir_all(&tmp).map_err(io(&tmp))?;
    let (t0, c0) = (std::time::Instant::now(), cpu_time_s());
    let result = work(task, &tmp);
    let failed = failed_path(dir, id);
    let report = match result {
        Ok(r) => r,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            let inputs: Vec<String> = task
                .inputs
                .iter()
                .map(|&i| m.inputs[i].path.display().to_string())
                .collect();
            let v = serde_json::json!({"task": id, "error": e, "inputs": inputs, "points": task.points});
            write_atomic(&failed, (v.to_string() + "\n").as_bytes())?;
            return Err(BatchError::Task {
                task: id,
                message: e,
            });
        }
    };
    let mut files: Vec<(String, String)> = Vec::new();
    for entry in std::fs::read_dir(&tmp).map_err(io(&tmp))? {
        let entry = entry.map_err(io(&tmp))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        files.push((name.clone(), sha256_file(&entry.path())?));
    }
    files.sort();
    let rec = Record {
        task: id,
        manifest_sha256: digest,
        files,
        errors: report.errors.clone(),
        wall_s: t0.elapsed().as_secs_f64(),
        cpu_s: cpu_time_s() - c0,
        peak_rss_mb: peak_rss_mb(),
        threads,
    };
    let text =
        serde_json::to_string_pretty(&rec).map_err(|e| BatchError::Msg(e.to_string()))? + "\n";
    std::fs::write(tmp.join("record.json"), text).map_err(io(&tmp))?;
    if part.exists() {
        std::fs::remove_dir_all(&part).map_err(io(&part))?;
    }
    std::fs::rename(&tmp, &part).map_err(io(&part))?;
    let _ = std::fs::remove_file(&failed);
    Ok(if report.errors.is_empty() {
        Ran::Done
    } else {
        Ran::DoneWithErrors(report.errors)
    })
}

/// Task ids as Slurm's `--array` list: `0-3,7,9-12`.
pub fn array_spec(ids: &[usize]) -> String {
    let mut sorted = ids.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < sorted.len() {
        let mut j = i;
        while j + 1 < sorted.len() && sorted[j + 1] == sorted[j] + 1 {
            j += 1;
        }
        parts.push(if i == j {
            sorted[i].to_string()
        } else {
            format!("{}-{}", sorted[i], sorted[j])
        });
        i = j + 1;
    }
    parts.join(",")
}

/// Merges CSV chunks that each carry the same header line into one CSV: the first
/// non-empty chunk whole, the others without their first line. Equal, byte for byte,
/// to writing every row through one CSV writer (which writes the header before its
/// first row, and nothing for no rows).
pub fn concat_csv_chunks(chunks: &[Vec<u8>]) -> Vec<u8> {
    let mut out = Vec::new();
    for c in chunks.iter().filter(|c| !c.is_empty()) {
        if out.is_empty() {
            out.extend_from_slice(c);
        } else if let Some(nl) = c.iter().position(|&b| b == b'\n') {
            out.extend_from_slice(&c[nl + 1..]);
        }
    }
    out
}

/// Threads for a task: `--threads`, else `$SLURM_CPUS_PER_TASK`, else all cores.
pub fn task_threads(flag: Option<usize>) -> BatchResult<usize> {
    if let Some(n) = flag {
        return if (1..=1024).contains(&n) {
            Ok(n)
        } else {
            Err(format!("--threads {n}: give 1 to 1024").into())
        };
    }
    if let Ok(v) = std::env::var("SLURM_CPUS_PER_TASK") {
        return v
            .trim()
            .parse::<usize>()
            .ok()
            .filter(|n| (1..=1024).contains(n))
            .ok_or_else(|| {
                BatchError::Msg(format!(
                    "SLURM_CPUS_PER_TASK={v}: not a thread count; pass --threads N"
                ))
            });
    }
    Ok(std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// The task to run: `--task`, else `$SLURM_ARRAY_TASK_ID`.
pub fn task_id(flag: Option<usize>) -> BatchResult<usize> {
    if let Some(i) = flag {
        return Ok(i);
    }
    match std::env::var("SLURM_ARRAY_TASK_ID") {
        Ok(v) => v.trim().parse().map_err(|_| {
            BatchError::Msg(format!(
                "SLURM_ARRAY_TASK_ID={v}: not a task index; pass --task I"
            ))
        }),
        Err(_) => Err(
            "which task? pass --task I (or run inside a Slurm array, which sets \
             SLURM_ARRAY_TASK_ID), or --all to run every task here"
                .to_string()
                .into(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(bytes: u64) -> Input {
        Input {
            path: PathBuf::from(format!("f{bytes}")),
            bytes,
            sha256: String::new(),
        }
    }

    #[test]
    fn groups_hold_files_of_similar_size_and_every_file_once() {
        let inputs: Vec<Input> = [5, 100, 7, 90, 6, 95].map(input).to_vec();
        let g = group_inputs(&inputs, Grouping::FilesPerTask(2), &|_| 0.0);
        assert_eq!(g, vec![vec![1, 5], vec![3, 2], vec![4, 0]]);
        let cost = |i: usize| inputs[i].bytes as f64;
        let g = group_inputs(&inputs, Grouping::TargetCpuS(200.0), &cost);
        assert_eq!(g, vec![vec![1, 5], vec![3, 2, 4, 0]]);
        // A file bigger than the target still gets its own task.
        let g = group_inputs(&inputs, Grouping::TargetCpuS(1.0), &cost);
        assert_eq!(g.len(), 6);
    }

    #[test]
    fn array_specs_compress_runs_and_point_ranges_cover_all() {
        assert_eq!(array_spec(&[0, 1, 2, 3, 7, 9, 10, 11, 12]), "0-3,7,9-12");
        assert_eq!(array_spec(&[4]), "4");
        assert_eq!(point_ranges(5, 2), vec![[0, 2], [2, 4], [4, 5]]);
        assert!(point_ranges(0, 3).is_empty());
    }

    /// Longest-first list scheduling: 4 tasks of 3, 3, 2, 2 s on 2 slots end at 5 s.
    #[test]
    fn makespan_of_list_scheduling() {
        assert_eq!(makespan_s(&[2.0, 3.0, 2.0, 3.0], 2), 5.0);
        assert_eq!(makespan_s(&[2.0, 3.0], 8), 3.0);
        assert_eq!(makespan_s(&[], 2), 0.0);
    }

    /// The chunks of one CSV writer, concatenated, are that writer's output.
    #[test]
    fn csv_chunks_concatenate_to_one_writers_bytes() {
        #[derive(serde::Serialize)]
        struct Row {
            a: u32,
            b: String,
        }
        let rows = |r: &[(u32, &str)]| {
            let mut w = csv::Writer::from_writer(Vec::new());
            for (a, b) in r {
                w.serialize(Row {
                    a: *a,
                    b: b.to_string(),
                })
                .unwrap();
            }
            w.into_inner().unwrap()
        };
        let all = rows(&[(1, "x"), (2, "y,\"z\""), (3, "w")]);
        let chunks = vec![
            rows(&[]),
            rows(&[(1, "x")]),
            rows(&[]),
            rows(&[(2, "y,\"z\""), (3, "w")]),
        ];
        assert_eq!(concat_csv_chunks(&chunks), all);
        assert!(concat_csv_chunks(&[rows(&[])]).is_empty());
    }

    /// A part is written whole, skipped when it matches, and rerun when a file of it
    /// changes; a failing task leaves its error and no part.
    #[test]
    fn parts_are_atomic_checked_and_resumed() {
        let dir = tempfile::tempdir().unwrap();
        let m = Manifest {
            vestib_version: "test".into(),
            kind: Kind::Counts,
            args: vec![],
            command: String::new(),
            cwd: dir.path().to_path_buf(),
            out_dir: dir.path().join("out"),
            inputs: vec![],
            tasks: (0..2)
                .map(|id| Task {
                    id,
                    inputs: vec![],
                    points: None,
                    estimated_cpu_s: 0.0,
                })
                .collect(),
            points: None,
            estimate: None,
        };
        m.write(dir.path()).unwrap();
        let runs = std::sync::atomic::AtomicUsize::new(0);
        let work = |t: &Task, tmp: &Path| {
            runs.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            if t.id == 1 {
                return Err("input x: broken".to_string());
            }
            std::fs::write(tmp.join("a.csv"), b"a\n1\n").unwrap();
            Ok(WorkReport::default())
        };
        assert_eq!(run_task(dir.path(), &m, 0, 1, &work).unwrap(), Ran::Done);
        assert_eq!(run_task(dir.path(), &m, 0, 1, &work).unwrap(), Ran::Skipped);
        assert_eq!(runs.load(std::sync::atomic::Ordering::Relaxed), 1);
        let e = run_task(dir.path(), &m, 1, 1, &work).unwrap_err();
        assert!(e.to_string().contains("broken"), "{e}");
        let d = Manifest::digest(dir.path()).unwrap();
        assert_eq!(
            task_state(dir.path(), 1, &d),
            TaskState::Failed("input x: broken".into())
        );
        std::fs::write(part_dir(dir.path(), 0).join("a.csv"), b"a\n2\n").unwrap();
        assert!(matches!(
            task_state(dir.path(), 0, &d),
            TaskState::Missing(Some(_))
        ));
        assert_eq!(run_task(dir.path(), &m, 0, 1, &work).unwrap(), Ran::Done);
        // No temporary folder is left behind.
        let left: Vec<_> = std::fs::read_dir(dir.path().join("parts"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp-"))
            .collect();
        assert!(left.is_empty(), "{left:?}");
    }
}
