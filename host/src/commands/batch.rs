//! `vestib batch`: independent work (participant files, sweep points) as tasks of a
//! batch directory (`vestib::batch`): plan -> run (one task, a Slurm array, or all
//! here) -> status -> merge into the single-machine command's files. What each kind's
//! task does lives here, beside the commands it reuses (`epochs`, `counts`, `sweep`);
//! the bookkeeping (manifest, hashes, atomic parts, resume, sbatch) is the library's.

use super::CmdResult;
use crate::cli::batch::{
    BatchCommand, MergeArgs, PlanCountsArgs, PlanEpochsArgs, PlanKind, PlanOpts, PlanSweepArgs,
    Reparse, RunArgs, SlurmArgs, StatusArgs,
};
use crate::cli::{CountsArgs, EpochsArgs};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use vestib::batch::{
    self, slurm, Estimate, Grouping, Input, Kind, Manifest, Ran, Task, TaskState, WorkReport,
};

/// Runs one `vestib batch` verb.
pub fn run(c: &BatchCommand) -> CmdResult {
    match c {
        BatchCommand::Plan(p) => match &p.kind {
            PlanKind::Epochs(a) => plan_epochs(a),
            PlanKind::Counts(a) => plan_counts(a),
            PlanKind::Sweep(a) => plan_sweep(a),
        },
        BatchCommand::Run(a) => run_tasks(a),
        BatchCommand::Status(a) => status(a),
        BatchCommand::Merge(a) => merge(a),
        BatchCommand::Slurm(a) => slurm_scripts(a),
    }
}

// ---- the kinds' settings as words -----------------------------------------------

/// `vestib epochs` settings as its flags, every one spelled out (cut points as
/// numbers, so a cut-point file read at plan time is what every task uses).
fn epochs_words(e: &super::epochs::Epochs) -> Vec<String> {
    let p = &e.params;
    let mut w: Vec<String> = vec![
        "--nonwear".into(),
        p.nonwear.name().into(),
        "--nonwear-axis".into(),
        p.nonwear_axis.name().into(),
        "--min-wear-h".into(),
        p.min_wear_h.to_string(),
        "--min-days".into(),
        p.min_days.to_string(),
        "--cutpoints".into(),
        format!(
            "{},{},{}",
            p.cutpoints.light_min, p.cutpoints.moderate_min, p.cutpoints.vigorous_min
        ),
    ];
    if let Some(z) = p.timezone {
        w.extend(["--timezone".into(), z.name().to_string()]);
    }
    for (on, flag) in [
        (e.per_epoch, "--per-epoch"),
        (p.filled_as_nonwear, "--filled-as-nonwear"),
        (e.plot, "--plot"),
    ] {
        if on {
            w.push(flag.into());
        }
    }
    w
}

/// The epochs settings of manifest `m` for `files`, writing into `out`.
fn epochs_of(
    m: &Manifest,
    files: Vec<PathBuf>,
    out: &Path,
) -> Result<super::epochs::Epochs, String> {
    let mut words: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    if words.is_empty() {
        // The flags alone still parse (the settings.json of the merge).
        words.push("-".into());
    }
    words.extend(m.args.iter().cloned());
    let mut e = Reparse::<EpochsArgs>::words(&words)?.settings()?;
    e.out_dir = out.to_path_buf();
    Ok(e)
}

// ---- plan ------------------------------------------------------------------------

fn plan_epochs(a: &PlanEpochsArgs) -> CmdResult {
    let e = a.epochs.settings()?;
    unique_stems(&e.files, "participant")?;
    let words = epochs_words(&e);
    let out_dir = e.out_dir.clone();
    let command = format!(
        "vestib epochs <the {} inputs> {} --out-dir {}",
        e.files.len(),
        words.join(" "),
        out_dir.display()
    );
    plan_files(
        Kind::Epochs,
        &e.files,
        words,
        command,
        out_dir,
        a.files_per_task,
        &a.plan,
    )
}

fn plan_counts(a: &PlanCountsArgs) -> CmdResult {
    unique_stems(&a.files, "output")?;
    if a.epoch_s == 0 {
        return Err("--epoch-s 0: give the epoch length in seconds, e.g. 60".into());
    }
    let mut words = vec!["--epoch-s".to_string(), a.epoch_s.to_string()];
    if let Some(o) = a.axis_order {
        words.extend(["--axis-order".into(), o.to_string()]);
    }
    let command = format!(
        "vestib counts FILE {} --out {}/<FILE stem>.counts{}s.csv, for each of the {} inputs",
        words.join(" "),
        a.out_dir.display(),
        a.epoch_s,
        a.files.len()
    );
    plan_files(
        Kind::Counts,
        &a.files,
        words,
        command,
        a.out_dir.clone(),
        a.files_per_task,
        &a.plan,
    )
}

/// Participants (and counts outputs) are named by file stem: two inputs of one stem
/// would write over each other.
fn unique_stems(files: &[PathBuf], what: &str) -> CmdResult {
    let mut seen: BTreeMap<String, &PathBuf> = BTreeMap::new();
    for f in files {
        let stem = vestib::study::epochs::participant_name(f);
        if let Some(first) = seen.insert(stem.clone(), f) {
            return Err(format!(
                "{} and {} have the same {what} name `{stem}`; rename one (the file stem names it)",
                first.display(),
                f.display()
            ));
        }
    }
    Ok(())
}

/// The common part of the file kinds' plans: hash, measure, group, write.
fn plan_files(
    kind: Kind,
    files: &[PathBuf],
    args: Vec<String>,
    command: String,
    out_dir: PathBuf,
    files_per_task: Option<usize>,
    o: &PlanOpts,
) -> CmdResult {
    let inputs = batch::hash_inputs(files)?;
    let mut m = manifest(kind, args, command, out_dir, inputs)?;
    let per_byte = if o.no_estimate {
        None
    } else {
        sample_files(&m)?
    };
    let grouping = match (files_per_task, o.target_task_min) {
        (Some(0), _) => return Err("--files-per-task 0: give at least 1".into()),
        (Some(n), _) => Grouping::FilesPerTask(n),
        (None, Some(min)) => {
            if per_byte.is_none() {
                return Err("--target-task-min needs the measured cost: drop --no-estimate".into());
            }
            if !(min.is_finite() && min > 0.0) {
                return Err(format!(
                    "--target-task-min {min}: give minutes above 0, e.g. 20"
                ));
            }
            Grouping::TargetCpuS(min * 60.0)
        }
        (None, None) => Grouping::FilesPerTask(1),
    };
    let rate = per_byte.as_ref().map_or(0.0, |(_, c)| *c);
    let groups = batch::group_inputs(&m.inputs, grouping, &|i| m.inputs[i].bytes as f64 * rate);
    check_tasks(groups.len())?;
    m.tasks = groups
        .into_iter()
        .enumerate()
        .map(|(id, inputs)| Task {
            id,
            estimated_cpu_s: inputs
                .iter()
                .map(|&i| m.inputs[i].bytes as f64 * rate)
                .sum(),
            inputs,
            points: None,
        })
        .collect();
    if let Some((sample, rate)) = per_byte {
        m.estimate = Some(estimate(&m, sample, rate, "byte", o.concurrency));
    }
    finish_plan(&m, &o.out)
}

fn plan_sweep(a: &PlanSweepArgs) -> CmdResult {
    let (design, command) = a.sweep.settings()?;
    let plan = vestib::sweep::Plan::new(&a.sweep.scene, &a.sweep.vary, design)
        .map_err(|e| e.to_string())?;
    let out_dir = a
        .out_dir
        .clone()
        .unwrap_or_else(|| super::replay::folder_for(&a.sweep.scene, "-sweep"));
    let inputs = batch::hash_inputs(std::slice::from_ref(&a.sweep.scene))?;
    let mut m = manifest(Kind::Sweep, a.sweep.args(design), command, out_dir, inputs)?;
    let points = plan.runs();
    m.points = Some(points);
    let per_point = if a.plan.no_estimate {
        None
    } else {
        let n = points.min(3);
        let (c0, t0) = (batch::cpu_time_s(), std::time::Instant::now());
        plan.run_points(0..n, Some(1), &|_| {})
            .map_err(|e| format!("the measured sample: {e}"))?;
        let cpu = (batch::cpu_time_s() - c0).max(t0.elapsed().as_secs_f64() * 0.5);
        Some((
            format!("{n} sweep point{}", if n == 1 { "" } else { "s" }),
            cpu / n.max(1) as f64,
        ))
    };
    let per_task = match (a.points_per_task, a.plan.target_task_min) {
        (Some(0), _) => return Err("--points-per-task 0: give at least 1".into()),
        (Some(n), _) => n,
        (None, Some(min)) => {
            let Some((_, c)) = &per_point else {
                return Err("--target-task-min needs the measured cost: drop --no-estimate".into());
            };
            if !(min.is_finite() && min > 0.0) {
                return Err(format!(
                    "--target-task-min {min}: give minutes above 0, e.g. 20"
                ));
            }
            ((min * 60.0 / c.max(1e-9)).floor() as usize).max(1)
        }
        (None, None) => 25,
    };
    let ranges = batch::point_ranges(points, per_task);
    check_tasks(ranges.len())?;
    let rate = per_point.as_ref().map_or(0.0, |(_, c)| *c);
    m.tasks = ranges
        .into_iter()
        .enumerate()
        .map(|(id, r)| Task {
            id,
            inputs: Vec::new(),
            points: Some(r),
            estimated_cpu_s: (r[1] - r[0]) as f64 * rate,
        })
        .collect();
    if let Some((sample, rate)) = per_point {
        m.estimate = Some(estimate(&m, sample, rate, "point", a.plan.concurrency));
    }
    finish_plan(&m, &a.plan.out)
}

fn check_tasks(n: usize) -> CmdResult {
    if n > batch::MAX_TASKS {
        return Err(format!(
            "{n} tasks: a batch holds at most {}; group more work per task",
            batch::MAX_TASKS
        ));
    }
    if n == 0 {
        return Err("nothing to do: no inputs or points".into());
    }
    Ok(())
}

fn manifest(
    kind: Kind,
    args: Vec<String>,
    command: String,
    out_dir: PathBuf,
    inputs: Vec<Input>,
) -> Result<Manifest, String> {
    Ok(Manifest {
        vestib_version: env!("CARGO_PKG_VERSION").into(),
        kind,
        args,
        command,
        cwd: std::env::current_dir().map_err(|e| format!("the current directory: {e}"))?,
        out_dir,
        inputs,
        tasks: Vec::new(),
        points: None,
        estimate: None,
    })
}

/// Runs the median-size input (then the next ones if it fails, up to three) through
/// its kind's work in a scratch folder: what was measured, CPU s per input byte.
fn sample_files(m: &Manifest) -> Result<Option<(String, f64)>, String> {
    let mut order: Vec<usize> = (0..m.inputs.len()).collect();
    order.sort_by_key(|&i| m.inputs[i].bytes);
    let mid = order.len() / 2;
    let scratch = tempdir()?;
    for &i in order[mid..].iter().chain(order[..mid].iter().rev()).take(3) {
        let (c0, t0) = (batch::cpu_time_s(), std::time::Instant::now());
        match file_work(m, &[i], &scratch) {
            Ok(r) if r.errors.is_empty() => {
                let cpu = (batch::cpu_time_s() - c0).max(t0.elapsed().as_secs_f64() * 0.5);
                let b = m.inputs[i].bytes.max(1);
                return Ok(Some((
                    format!("{} ({:.1} MB)", m.inputs[i].path.display(), b as f64 / 1e6),
                    cpu / b as f64,
                )));
            }
            Ok(r) => eprintln!("warning: the measured sample: {}", r.errors.join("; ")),
            Err(e) => eprintln!("warning: the measured sample: {e}"),
        }
    }
    eprintln!("warning: no input could be measured; the plan has no cost estimate");
    Ok(None)
}

fn tempdir() -> Result<PathBuf, String> {
    let d = std::env::temp_dir().join(format!("vestib-batch-sample-{}", std::process::id()));
    std::fs::create_dir_all(&d).map_err(|e| format!("{}: {e}", d.display()))?;
    Ok(d)
}

fn estimate(m: &Manifest, sample: String, rate: f64, unit: &str, k: Option<usize>) -> Estimate {
    let concurrency = k
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let costs: Vec<f64> = m.tasks.iter().map(|t| t.estimated_cpu_s).collect();
    Estimate {
        sample,
        cpu_s_per_unit: rate,
        unit: unit.into(),
        peak_rss_mb: batch::peak_rss_mb(),
        total_cpu_h: costs.iter().sum::<f64>() / 3600.0,
        concurrency,
        wall_s: batch::makespan_s(&costs, concurrency),
    }
}

fn finish_plan(m: &Manifest, dir: &Path) -> CmdResult {
    if dir.join(batch::MANIFEST).exists() {
        let old = Manifest::read(dir)?;
        if old != *m {
            // A new plan makes the old parts stale (their records name the old manifest).
            eprintln!(
                "warning: {} held another plan; its parts will be run again",
                dir.display()
            );
        }
    }
    m.write(dir)?;
    let _ = std::fs::remove_dir_all(
        std::env::temp_dir().join(format!("vestib-batch-sample-{}", std::process::id())),
    );
    println!(
        "planned {} tasks of {} over {} in {}/{}",
        m.tasks.len(),
        m.kind.name(),
        match m.points {
            Some(p) => format!("{p} sweep points"),
            None => format!(
                "{} inputs ({:.1} MB)",
                m.inputs.len(),
                m.inputs.iter().map(|i| i.bytes).sum::<u64>() as f64 / 1e6
            ),
        },
        dir.display(),
        batch::MANIFEST
    );
    if let Some(e) = &m.estimate {
        let per = if e.unit == "byte" {
            format!("{:.2} CPU s per MB", e.cpu_s_per_unit * 1e6)
        } else {
            format!("{:.3} CPU s per point", e.cpu_s_per_unit)
        };
        println!(
            "measured on {}: {per}, peak memory {:.0} MB",
            e.sample, e.peak_rss_mb
        );
        println!(
            "estimate: {:.3} CPU-hours; wall {} at {} tasks at once (1 CPU each); \
             suggested per task --mem {} --time {}",
            e.total_cpu_h,
            human_s(e.wall_s),
            e.concurrency,
            slurm::suggest_mem(m),
            slurm::suggest_time(m, 1)
        );
    }
    println!(
        "next: vestib batch run {0} --all (here), or vestib batch slurm {0} --submit",
        dir.display()
    );
    Ok(())
}

fn human_s(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.1} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

// ---- run -------------------------------------------------------------------------

/// Reads the manifest, checks the version and goes to the plan's directory.
fn open(dir: &Path) -> Result<(PathBuf, Manifest), String> {
    let dir = std::fs::canonicalize(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let m = Manifest::read(&dir)?;
    if m.vestib_version != env!("CARGO_PKG_VERSION") {
        return Err(format!(
            "{}: planned with vestib {}, this is {}; run it with that version or plan it again",
            dir.display(),
            m.vestib_version,
            env!("CARGO_PKG_VERSION")
        ));
    }
    std::env::set_current_dir(&m.cwd).map_err(|e| {
        format!(
            "the plan's working directory {}: {e}; plan the batch again from where its inputs are",
            m.cwd.display()
        )
    })?;
    Ok((dir, m))
}

fn run_tasks(a: &RunArgs) -> CmdResult {
    let (dir, m) = open(&a.dir)?;
    let threads = batch::task_threads(a.threads)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("{threads} threads: {e}"))?;
    let ids: Vec<usize> = if a.all {
        (0..m.tasks.len()).collect()
    } else {
        vec![batch::task_id(a.task)?]
    };
    // With --all the tasks share the pool; a single task uses all of it.
    let per_task = if a.all { 1 } else { threads };
    let bar = super::progress(ids.len(), "tasks");
    let results: Vec<(usize, Result<Ran, String>)> = pool.install(|| {
        ids.par_iter()
            .map(|&id| {
                let r = batch::run_task(&dir, &m, id, per_task, &|t, tmp| {
                    task_work(&m, t, tmp, per_task)
                })
                .map_err(String::from);
                bar.inc(1);
                (id, r)
            })
            .collect()
    });
    bar.finish_and_clear();
    let (mut ran, mut skipped, mut failed) = (0, 0, 0);
    for (id, r) in &results {
        match r {
            Ok(Ran::Skipped) => skipped += 1,
            Ok(Ran::Done) => ran += 1,
            Ok(Ran::DoneWithErrors(errs)) => {
                failed += 1;
                for e in errs {
                    eprintln!("error: task {id}: {e}");
                }
            }
            Err(e) => {
                failed += 1;
                eprintln!("error: {e}");
            }
        }
    }
    println!(
        "{}: {ran} task{} run, {skipped} already done, {failed} failed ({} threads)",
        dir.display(),
        if ran == 1 { "" } else { "s" },
        threads
    );
    if failed > 0 {
        return Err(format!(
            "{failed} task{} failed; `vestib batch status {}` lists why",
            if failed == 1 { "" } else { "s" },
            dir.display()
        ));
    }
    Ok(())
}

/// What task `t` of `m` does, writing into `tmp`.
fn task_work(m: &Manifest, t: &Task, tmp: &Path, threads: usize) -> Result<WorkReport, String> {
    // The inputs must be what was planned: results belong to their hashes.
    for &i in &t.inputs {
        let input = &m.inputs[i];
        let now = batch::sha256_file(&input.path)?;
        if now != input.sha256 {
            return Err(format!(
                "{}: changed since the plan (SHA-256 {} then, {now} now); plan the batch again",
                input.path.display(),
                &input.sha256[..12.min(input.sha256.len())]
            ));
        }
    }
    match m.kind {
        Kind::Epochs | Kind::Counts => file_work(m, &t.inputs, tmp),
        Kind::Sweep => {
            let [a, b] = t
                .points
                .ok_or("a sweep task without points; plan the batch again")?;
            let (plan, _) = sweep_plan(m)?;
            let runs = plan
                .run_points(a..b, Some(threads), &|_| {})
                .map_err(|e| e.to_string())?;
            let text = serde_json::to_string(&runs).map_err(|e| e.to_string())?;
            std::fs::write(tmp.join("outcomes.json"), text)
                .map_err(|e| format!("{}: {e}", tmp.display()))?;
            Ok(WorkReport::default())
        }
    }
}

/// The chunk of input `i`'s rows in a part: `rows.0000012.days.csv`.
fn rows_name(i: usize, table: &str) -> String {
    format!("rows.{i:07}.{table}.csv")
}

/// The file kinds' work on inputs `idx` into `dir`: each input as the single-machine
/// command treats it; a failing input is an error of the task, the others are kept.
fn file_work(m: &Manifest, idx: &[usize], dir: &Path) -> Result<WorkReport, String> {
    let mut report = WorkReport::default();
    match m.kind {
        Kind::Epochs => {
            let files: Vec<PathBuf> = idx.iter().map(|&i| m.inputs[i].path.clone()).collect();
            let e = epochs_of(m, files, dir)?;
            for &i in idx {
                let path = &m.inputs[i].path;
                let r = vestib::study::epochs::analyse_file(path, &e.params)
                    .map_err(|e| e.to_string())
                    .and_then(|r| super::epochs::write_per_file(&e, path, r));
                match r {
                    Ok((days, participant)) => {
                        for (table, bytes) in [
                            ("days", csv_bytes(&days)?),
                            ("participants", csv_bytes(&[participant])?),
                        ] {
                            let p = dir.join(rows_name(i, table));
                            std::fs::write(&p, bytes)
                                .map_err(|e| format!("{}: {e}", p.display()))?;
                        }
                    }
                    Err(e) => report.errors.push(e),
                }
            }
        }
        Kind::Counts => {
            for &i in idx {
                let path = &m.inputs[i].path;
                let mut words = vec![path.display().to_string()];
                words.extend(m.args.iter().cloned());
                let c = Reparse::<CountsArgs>::words(&words)?;
                let name = format!(
                    "{}.counts{}s.csv",
                    vestib::study::epochs::participant_name(path),
                    c.epoch_s
                );
                let mut s = c.settings()?;
                s.out = Some(dir.join(name));
                if let Err(e) = super::counts::run(&s) {
                    report.errors.push(format!("{}: {e}", path.display()));
                }
            }
        }
        Kind::Sweep => return Err("a sweep has no input files".into()),
    }
    Ok(report)
}

/// Rows as the single-machine command's CSV writer writes them (header first, nothing
/// for no rows).
fn csv_bytes<T: serde::Serialize>(rows: &[T]) -> Result<Vec<u8>, String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(|e| e.to_string())?;
    }
    w.into_inner().map_err(|e| e.to_string())
}

fn sweep_plan(m: &Manifest) -> Result<(vestib::sweep::Plan, String), String> {
    let scene = &m
        .inputs
        .first()
        .ok_or("a sweep batch without its scene")?
        .path;
    let mut words = vec![scene.display().to_string()];
    words.extend(m.args.iter().cloned());
    let d = Reparse::<crate::cli::sim::SweepDesignArgs>::words(&words)?;
    let (design, command) = d.settings()?;
    let plan = vestib::sweep::Plan::new(&d.scene, &d.vary, design).map_err(|e| e.to_string())?;
    Ok((plan, command))
}

// ---- status ----------------------------------------------------------------------

fn states(dir: &Path, m: &Manifest) -> Result<Vec<TaskState>, String> {
    let digest = Manifest::digest(dir)?;
    Ok((0..m.tasks.len())
        .into_par_iter()
        .map(|id| batch::task_state(dir, id, &digest))
        .collect())
}

fn inputs_of(m: &Manifest, t: &Task) -> String {
    match t.points {
        Some([a, b]) => format!("sweep points {a} to {}", b.saturating_sub(1)),
        None => t
            .inputs
            .iter()
            .map(|&i| m.inputs[i].path.display().to_string())
            .collect::<Vec<_>>()
            .join(", "),
    }
}

fn status(a: &StatusArgs) -> CmdResult {
    let (dir, m) = open(&a.dir)?;
    let st = states(&dir, &m)?;
    let mut done = Vec::new();
    let mut failed: Vec<(usize, String)> = Vec::new();
    let mut missing: Vec<(usize, Option<String>)> = Vec::new();
    for (id, s) in st.iter().enumerate() {
        match s {
            TaskState::Done(_) => done.push(id),
            TaskState::DoneWithErrors(r) => failed.push((id, r.errors.join("; "))),
            TaskState::Failed(e) => failed.push((id, e.clone())),
            TaskState::Missing(why) => missing.push((id, why.clone())),
        }
    }
    if a.json {
        let j = serde_json::json!({
            "batch": dir.display().to_string(),
            "kind": m.kind.name(),
            "tasks": m.tasks.len(),
            "done": done,
            "failed": failed.iter().map(|(id, e)| serde_json::json!({
                "task": id, "error": e, "inputs": inputs_of(&m, &m.tasks[*id])})).collect::<Vec<_>>(),
            "missing": missing.iter().map(|(id, why)| serde_json::json!({
                "task": id, "why": why})).collect::<Vec<_>>(),
        });
        println!("{j}");
    } else {
        println!(
            "{} ({}): {} tasks: {} done, {} failed, {} missing",
            dir.display(),
            m.kind.name(),
            m.tasks.len(),
            done.len(),
            failed.len(),
            missing.len()
        );
        for (id, e) in &failed {
            println!(
                "  failed  task {id} ({}): {e}",
                inputs_of(&m, &m.tasks[*id])
            );
        }
        for (id, why) in &missing {
            match why {
                Some(w) => println!("  missing task {id}: {w}"),
                None => println!("  missing task {id}"),
            }
        }
    }
    if done.len() == m.tasks.len() {
        Ok(())
    } else {
        Err(format!(
            "{} of {} tasks not done",
            m.tasks.len() - done.len(),
            m.tasks.len()
        ))
    }
}

// ---- merge -----------------------------------------------------------------------

fn merge(a: &MergeArgs) -> CmdResult {
    let (dir, m) = open(&a.dir)?;
    let st = states(&dir, &m)?;
    let missing: Vec<usize> = (0..st.len())
        .filter(|&i| matches!(st[i], TaskState::Missing(_) | TaskState::Failed(_)))
        .collect();
    let failed: Vec<(usize, String)> = st
        .iter()
        .enumerate()
        .filter_map(|(i, s)| match s {
            TaskState::DoneWithErrors(r) => Some((i, r.errors.join("; "))),
            TaskState::Failed(e) => Some((i, e.clone())),
            _ => None,
        })
        .collect();
    for (id, e) in &failed {
        eprintln!(
            "error: task {id} failed ({}): {e}",
            inputs_of(&m, &m.tasks[*id])
        );
    }
    if !missing.is_empty() && (!a.partial || m.kind == Kind::Sweep) {
        return Err(format!(
            "tasks {} have no part; run them (`vestib batch run {} --task I`, or \
             `vestib batch slurm {} --submit` again){}",
            batch::array_spec(&missing),
            dir.display(),
            dir.display(),
            if m.kind == Kind::Sweep {
                ""
            } else {
                ", or merge what there is with --partial"
            }
        ));
    }
    let out = m.out_dir.clone();
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let files = match m.kind {
        Kind::Epochs => merge_epochs(&dir, &m, &st)?,
        Kind::Counts => merge_copies(&dir, &st, &out)?,
        Kind::Sweep => merge_sweep(&dir, &m)?,
    };
    println!(
        "merged {} of {} tasks into {}/ ({files}){}",
        st.iter()
            .filter(|s| matches!(s, TaskState::Done(_) | TaskState::DoneWithErrors(_)))
            .count(),
        m.tasks.len(),
        out.display(),
        if failed.is_empty() {
            String::new()
        } else {
            format!("; {} tasks failed (listed above)", failed.len())
        }
    );
    Ok(())
}

/// Copies every file of the done parts except the records and row chunks into `out`;
/// how many.
fn merge_copies(dir: &Path, st: &[TaskState], out: &Path) -> Result<String, String> {
    let mut n = 0;
    for (id, s) in st.iter().enumerate() {
        let (TaskState::Done(r) | TaskState::DoneWithErrors(r)) = s else {
            continue;
        };
        for (name, _) in &r.files {
            if name.starts_with("rows.") {
                continue;
            }
            let from = batch::part_dir(dir, id).join(name);
            let to = out.join(name);
            std::fs::copy(&from, &to).map_err(|e| format!("{}: {e}", to.display()))?;
            n += 1;
        }
    }
    Ok(format!("{n} files"))
}

fn merge_epochs(dir: &Path, m: &Manifest, st: &[TaskState]) -> Result<String, String> {
    let out = &m.out_dir;
    // Input index -> the task holding it (done parts only).
    let mut holder: Vec<Option<usize>> = vec![None; m.inputs.len()];
    for (id, s) in st.iter().enumerate() {
        if matches!(s, TaskState::Done(_) | TaskState::DoneWithErrors(_)) {
            for &i in &m.tasks[id].inputs {
                holder[i] = Some(id);
            }
        }
    }
    for table in ["days", "participants"] {
        let mut chunks = Vec::new();
        for (i, h) in holder.iter().enumerate() {
            let Some(id) = h else { continue };
            let p = batch::part_dir(dir, *id).join(rows_name(i, table));
            // An input that failed has no rows (as in the single-machine run).
            if let Ok(b) = std::fs::read(&p) {
                chunks.push(b);
            }
        }
        let p = out.join(format!("{table}.csv"));
        batch::write_atomic(&p, &batch::concat_csv_chunks(&chunks))?;
    }
    let e = epochs_of(m, Vec::new(), out)?;
    vestib::output::epochs::write_settings_json(&out.join("settings.json"), &e.params)
        .map_err(|e| e.to_string())?;
    let extra = merge_copies(dir, st, out)?;
    Ok(format!(
        "days.csv, participants.csv, settings.json and {extra} per participant"
    ))
}

fn merge_sweep(dir: &Path, m: &Manifest) -> Result<String, String> {
    let (plan, command) = sweep_plan(m)?;
    let mut outcomes = Vec::with_capacity(plan.runs());
    let (mut loose, mut warnings, mut wall, mut threads) = (false, None, 0.0, 0);
    for t in &m.tasks {
        let part = batch::part_dir(dir, t.id);
        let text = std::fs::read_to_string(part.join("outcomes.json"))
            .map_err(|e| format!("{}: {e}", part.display()))?;
        let r: vestib::sweep::SweepRuns =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", part.display()))?;
        loose |= r.loose_otoconia;
        warnings.get_or_insert(r.warnings);
        threads = threads.max(r.threads);
        outcomes.extend(r.outcomes);
        if let Ok(rec) = std::fs::read_to_string(part.join("record.json")) {
            if let Ok(rec) = serde_json::from_str::<batch::Record>(&rec) {
                wall += rec.wall_s;
            }
        }
    }
    if outcomes.len() != plan.runs() {
        return Err(format!(
            "the parts hold {} outcomes for {} sweep points; plan the batch again",
            outcomes.len(),
            plan.runs()
        ));
    }
    let runs = vestib::sweep::SweepRuns {
        outcomes,
        loose_otoconia: loose,
        warnings: warnings.unwrap_or_default(),
        threads,
    };
    let files = vestib::output::sweep::write_all(&m.out_dir, &plan, &runs, &command)
        .map_err(|e| e.to_string())?;
    print!("{}", vestib::output::sweep::describe(&plan, &runs, wall));
    Ok(files.join(", "))
}

// ---- slurm -----------------------------------------------------------------------

fn slurm_scripts(a: &SlurmArgs) -> CmdResult {
    let (dir, m) = open(&a.dir)?;
    if !(1..=1024).contains(&a.cpus_per_task) {
        return Err(format!(
            "--cpus-per-task {}: give 1 to 1024",
            a.cpus_per_task
        ));
    }
    if a.max_concurrent == Some(0) {
        return Err("--max-concurrent 0: give at least 1".into());
    }
    let st = states(&dir, &m)?;
    let todo: Vec<usize> = (0..st.len()).filter(|&i| !st[i].is_done()).collect();
    let exe = std::env::current_exe().map_err(|e| format!("this vestib's path: {e}"))?;
    let o = slurm::SlurmOptions {
        partition: a.partition.clone(),
        time: a.time.clone(),
        mem: a.mem.clone(),
        max_concurrent: a.max_concurrent,
        cpus_per_task: a.cpus_per_task,
    };
    if todo.is_empty() {
        println!(
            "{}: every task is done; `vestib batch merge {}` merges them",
            dir.display(),
            dir.display()
        );
        if !a.submit {
            return Ok(());
        }
    }
    let ids = if todo.is_empty() {
        vec![0]
    } else {
        todo.clone()
    };
    let (array, merge) = slurm::write_scripts(&dir, &m, &ids, &o, &exe)?;
    println!(
        "wrote {} ({} tasks: --array={}) and {}",
        array.display(),
        todo.len(),
        batch::array_spec(&ids),
        merge.display()
    );
    if !a.submit {
        println!(
            "submit: id=$(sbatch --parsable {}) && sbatch --dependency=afterany:$id {}",
            array.display(),
            merge.display()
        );
        return Ok(());
    }
    let merge_id = if todo.is_empty() {
        slurm::sbatch(&merge, &[])?
    } else {
        let array_id = slurm::sbatch(&array, &[])?;
        println!("submitted array job {array_id} ({} tasks)", todo.len());
        slurm::sbatch(&merge, &[format!("--dependency=afterany:{array_id}")])?
    };
    println!("submitted merge job {merge_id}");
    Ok(())
}
