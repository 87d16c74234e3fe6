//! `vestib batch` on a real Slurm (the one-node cluster of `slurm_cluster`): a cohort
//! of 200 participant-weeks of raw 30 Hz `.gt3x` and a 500-point sweep, each submitted
//! with `vestib batch slurm --submit` as a job array and a dependent merge, whose
//! merged files must equal the single-machine command's byte for byte; then a second
//! sweep run in which one task is cancelled while it runs, the merge refuses, and a
//! resubmission runs only that task and completes the merge.
//!
//! `VESTIB_SLURM_COHORT=N` sets the cohort's size (default 200). Skipped without Slurm
//! (`slurm_cluster::Cluster::start`), failing instead under `VESTIB_REQUIRE_SLURM=1`.

use crate::cli_batch::{ok, same_files};
use crate::slurm_cluster::{Cluster, JobEnd};
use crate::util::{vestib_bin, workspace_root};
use std::path::Path;
use std::process::Output;
use std::time::{Duration, Instant};

/// `vestib ARGS` in `dir` with the cluster's environment (its sbatch, its conf).
fn vestib(c: &Cluster, dir: &Path, args: &[&str]) -> Output {
    c.command(vestib_bin())
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run vestib")
}

/// The job ids that `vestib batch slurm --submit` printed: (array, merge).
fn submitted(stdout: &str) -> (Option<u64>, u64) {
    let id = |what: &str| {
        stdout.lines().find_map(|l| {
            l.strip_prefix(&format!("submitted {what} job "))
                .and_then(|r| r.split_whitespace().next())
                .and_then(|n| n.parse::<u64>().ok())
        })
    };
    (
        id("array"),
        id("merge").unwrap_or_else(|| panic!("no merge job in {stdout}")),
    )
}

fn completed(ends: &std::collections::BTreeMap<String, JobEnd>, c: &Cluster) {
    for (job, end) in ends {
        assert_eq!(end.state, "COMPLETED", "job {job}: {end:?}\n{}", c.logs());
    }
}

#[test]
fn cohort_and_sweep_arrays_on_slurm_merge_to_the_single_machine_files_and_resume() {
    let t0 = Instant::now();
    let Some(c) = Cluster::start() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let k = c.cpus().to_string();

    // The cohort: one week at 30 Hz, hard-linked as every participant (each is read
    // and counted in full).
    let n: usize = std::env::var("VESTIB_SLURM_COHORT")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200);
    std::fs::create_dir(d.join("cohort")).unwrap();
    let week = d.join("week.gt3x");
    vestib::testdata::raw_files::write_activity_gt3x(&week, 7 * 86_400, 30).unwrap();
    let mut files = Vec::new();
    for i in 1..=n {
        let f = format!("cohort/P{i:03}.gt3x");
        std::fs::hard_link(&week, d.join(&f)).unwrap();
        files.push(f);
    }
    let mut single: Vec<&str> = vec!["epochs"];
    single.extend(files.iter().map(String::as_str));
    single.extend(["--out-dir", "single"]);
    ok(&vestib(&c, d, &single), "vestib epochs");
    let mut plan: Vec<&str> = vec!["batch", "plan", "epochs"];
    plan.extend(files.iter().map(String::as_str));
    plan.extend([
        "--files-per-task",
        "10",
        "--out-dir",
        "merged",
        "--out",
        "cohort.batch",
    ]);
    ok(&vestib(&c, d, &plan), "batch plan epochs");
    let out = ok(
        &vestib(
            &c,
            d,
            &[
                "batch",
                "slurm",
                "cohort.batch",
                "--max-concurrent",
                &k,
                "--submit",
            ],
        ),
        "batch slurm",
    );
    let (array, merge) = submitted(&out);
    let array = array.expect("an array job");
    completed(&c.wait_done(&[array, merge], Duration::from_secs(900)), &c);
    same_files(&d.join("single"), &d.join("merged"));
    let cohort_s = t0.elapsed().as_secs_f64();

    // The sweep: 500 points in 10 tasks.
    let scene = workspace_root().join("sim/scenes/dix-hallpike-right-posterior-population.toml");
    let scene = scene.to_str().unwrap();
    let design = [
        "--design",
        "lhs",
        "--runs",
        "500",
        "--seed",
        "11",
        "--vary",
        "viscosity=0.00085:0.001",
        "--vary",
        "T_l=4:6",
    ];
    let mut sweep = vec!["sweep", scene];
    sweep.extend(design);
    sweep.extend(["--out", "sweep-single"]);
    ok(&vestib(&c, d, &sweep), "vestib sweep");
    for b in ["sweep.batch", "sweep2.batch"] {
        let mut plan = vec!["batch", "plan", "sweep", scene];
        plan.extend(design);
        let merged = format!("{b}-merged");
        plan.extend(["--points-per-task", "50", "--out-dir", &merged, "--out", b]);
        ok(&vestib(&c, d, &plan), "batch plan sweep");
    }
    let out = ok(
        &vestib(
            &c,
            d,
            &[
                "batch",
                "slurm",
                "sweep.batch",
                "--max-concurrent",
                &k,
                "--submit",
            ],
        ),
        "batch slurm sweep",
    );
    let (array, merge) = submitted(&out);
    completed(
        &c.wait_done(&[array.unwrap(), merge], Duration::from_secs(400)),
        &c,
    );
    same_files(&d.join("sweep-single"), &d.join("sweep.batch-merged"));

    // The second sweep: task 5 is cancelled while it runs.
    let out = ok(
        &vestib(
            &c,
            d,
            &[
                "batch",
                "slurm",
                "sweep2.batch",
                "--max-concurrent",
                &k,
                "--submit",
            ],
        ),
        "batch slurm sweep2",
    );
    let (array, merge) = submitted(&out);
    let array = array.unwrap();
    let parts = d.join("sweep2.batch/parts");
    let running = Instant::now();
    loop {
        let tmp = std::fs::read_dir(&parts).unwrap().any(|e| {
            e.unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with(".00005.tmp-")
        });
        if tmp {
            break;
        }
        assert!(
            running.elapsed() < Duration::from_secs(400),
            "task 5 never started\n{}",
            c.logs()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    c.cancel(format!("{array}_5"));
    let ends = c.wait_done(&[array, merge], Duration::from_secs(400));
    assert_eq!(ends[&format!("{array}_5")].state, "CANCELLED", "{ends:?}");
    // The merge ran after the array (afterany) and refused: task 5 has no part.
    assert_ne!(ends[&merge.to_string()].state, "COMPLETED", "{ends:?}");
    let status = ok_or_fail(vestib(&c, d, &["batch", "status", "sweep2.batch"]));
    assert!(
        status.contains("9 done, 0 failed, 1 missing") && status.contains("missing task 5"),
        "{status}"
    );
    let stamp = |t: usize| {
        std::fs::metadata(parts.join(format!("{t:05}/record.json")))
            .unwrap()
            .modified()
            .unwrap()
    };
    let before: Vec<_> = (0..10).filter(|&t| t != 5).map(stamp).collect();
    // The resubmission: an array of the one missing task, then the merge.
    let out = ok(
        &vestib(&c, d, &["batch", "slurm", "sweep2.batch", "--submit"]),
        "batch slurm resubmit",
    );
    assert!(out.contains("(1 tasks: --array=5)"), "{out}");
    let (array, merge) = submitted(&out);
    let array = array.unwrap();
    let ends = c.wait_done(&[array, merge], Duration::from_secs(400));
    completed(&ends, &c);
    assert_eq!(
        ends.keys()
            .filter(|k| k.starts_with(&format!("{array}_")))
            .count(),
        1,
        "{ends:?}"
    );
    let after: Vec<_> = (0..10).filter(|&t| t != 5).map(stamp).collect();
    assert_eq!(before, after, "only task 5 ran again");
    same_files(&d.join("sweep-single"), &d.join("sweep2.batch-merged"));
    eprintln!(
        "slurm batch test: cohort of {n} participant-weeks in {cohort_s:.1} s, all in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
}

/// stdout of a command that may exit non-zero (`batch status` with tasks missing).
fn ok_or_fail(o: Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}
