//! `vestib batch` through the binary, on one machine: a cohort of epoch files with a
//! raw `.gt3x` and a bad file among them, and a sweep, each planned, run as tasks and
//! merged into exactly the files the single-machine command writes; a rerun resumes
//! (only missing tasks run), an input changed after the plan fails its task, and the
//! Slurm array script asks for what it should. (`slurm_batch` runs the same on a
//! real Slurm.)

use crate::util::{run_vestib, workspace_root};
use std::path::{Path, PathBuf};
use std::process::Output;

/// stdout of a vestib run that must succeed (else its stderr and stdout).
pub fn ok(o: &Output, what: &str) -> String {
    assert!(
        o.status.success(),
        "{what}: {}\n{}",
        String::from_utf8_lossy(&o.stderr),
        String::from_utf8_lossy(&o.stdout)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn vestib(dir: &Path, args: &[&str]) -> Output {
    run_vestib(dir, args)
}

fn files_in(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

/// Every file of `a` is in `b` with the same bytes, and `b` has no other.
pub fn same_files(a: &Path, b: &Path) {
    let names = |d: &Path| -> Vec<String> {
        files_in(d)
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect()
    };
    assert_eq!(names(a), names(b), "{} vs {}", a.display(), b.display());
    for f in files_in(a) {
        let g = b.join(f.file_name().unwrap());
        assert!(
            std::fs::read(&f).unwrap() == std::fs::read(&g).unwrap(),
            "{} and {} differ",
            f.display(),
            g.display()
        );
    }
}

#[test]
fn a_cohort_batch_merges_to_the_single_machine_files_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        &vestib(d, &["synth", "cohort", "--n", "14", "--out-dir", "cohort"]),
        "synth",
    );
    let inputs = d.join("cohort/epochs");
    vestib::testdata::raw_files::write_activity_gt3x(&inputs.join("R01.gt3x"), 7200, 30).unwrap();
    std::fs::write(inputs.join("BAD.csv"), "not,an,epoch,file\n1,2\n").unwrap();
    let mut files: Vec<String> = files_in(&inputs)
        .iter()
        .map(|p| p.strip_prefix(d).unwrap().display().to_string())
        .collect();
    files.sort();
    let flags = ["--min-wear-h", "1", "--min-days", "1", "--per-epoch"];
    let mut single: Vec<&str> = vec!["epochs"];
    single.extend(files.iter().map(String::as_str));
    single.extend(flags);
    single.extend(["--out-dir", "single"]);
    // One bad file: the single-machine run reports it and writes the rest.
    ok(&vestib(d, &single), "vestib epochs");
    let mut plan: Vec<&str> = vec!["batch", "plan", "epochs"];
    plan.extend(files.iter().map(String::as_str));
    plan.extend(flags);
    plan.extend(["--out-dir", "merged", "--files-per-task", "4", "--out", "b"]);
    let out = ok(&vestib(d, &plan), "batch plan");
    assert!(
        out.contains("planned 4 tasks of epochs over 16 inputs"),
        "{out}"
    );
    assert!(
        out.contains("CPU-hours") && out.contains("suggested per task --mem"),
        "{out}"
    );
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("b/manifest.json")).unwrap()).unwrap();
    assert_eq!(m["inputs"].as_array().unwrap().len(), 16);
    assert_eq!(m["inputs"][0]["sha256"].as_str().unwrap().len(), 64);
    // The largest file (the .gt3x) is in task 0, with its size-neighbours.
    let t0: Vec<u64> = m["tasks"][0]["inputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert!(t0.contains(&(files.iter().position(|f| f.ends_with("R01.gt3x")).unwrap() as u64)));
    // One task through the Slurm environment: its index and CPUs.
    let o = std::process::Command::new(crate::util::vestib_bin())
        .args(["batch", "run", "b"])
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env("SLURM_CPUS_PER_TASK", "1")
        .current_dir(d)
        .output()
        .unwrap();
    let bad_task = (0..4)
        .find(|t| {
            m["tasks"][*t]["inputs"]
                .as_array()
                .unwrap()
                .iter()
                .any(|i| files[i.as_u64().unwrap() as usize].ends_with("BAD.csv"))
        })
        .unwrap();
    assert_eq!(
        o.status.success(),
        bad_task != 1,
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rec: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(d.join("b/parts/00001/record.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(rec["threads"], 1);
    // The rest here: the bad file fails its own task, the others go on.
    let o = vestib(d, &["batch", "run", "b", "--all", "--threads", "2"]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("BAD.csv"), "{e}");
    let o = vestib(d, &["batch", "status", "b"]);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(
        !o.status.success()
            && s.contains(&format!("failed  task {bad_task}"))
            && s.contains("BAD.csv"),
        "{s}"
    );
    let merged = ok(&vestib(d, &["batch", "merge", "b"]), "batch merge");
    assert!(merged.contains("1 tasks failed"), "{merged}");
    same_files(&d.join("single"), &d.join("merged"));
    // Resume: a lost part is the only task that runs again; the others are untouched.
    let keep = (0..4).find(|t| *t != bad_task).unwrap();
    let lost = (0..4).rev().find(|t| *t != bad_task).unwrap();
    let stamp = |t: usize| {
        std::fs::metadata(d.join(format!("b/parts/{t:05}/record.json")))
            .unwrap()
            .modified()
            .unwrap()
    };
    let before = stamp(keep);
    std::fs::remove_dir_all(d.join(format!("b/parts/{lost:05}"))).unwrap();
    let o = vestib(d, &["batch", "run", "b", "--all"]);
    let s = String::from_utf8_lossy(&o.stdout);
    // The lost task and the failed one run (the bad file fails again); two are skipped.
    assert!(s.contains("1 task run, 2 already done, 1 failed"), "{s}");
    assert_eq!(stamp(keep), before);
    // The Slurm scripts: only the tasks not done, at most K at once, one CPU each.
    let out = ok(
        &vestib(
            d,
            &[
                "batch",
                "slurm",
                "b",
                "--max-concurrent",
                "3",
                "--partition",
                "short",
            ],
        ),
        "batch slurm",
    );
    let script = std::fs::read_to_string(d.join("b/slurm/array.sbatch")).unwrap();
    assert!(
        script.contains(&format!("#SBATCH --array={bad_task}%3")),
        "{out}\n{script}"
    );
    for want in [
        "#SBATCH --partition=short",
        "#SBATCH --cpus-per-task=1",
        "#SBATCH --mem=",
        "#SBATCH --time=",
        "batch run",
    ] {
        assert!(script.contains(want), "{want}: {script}");
    }
    let merge = std::fs::read_to_string(d.join("b/slurm/merge.sbatch")).unwrap();
    assert!(merge.contains("batch merge"), "{merge}");
    // An input changed after the plan fails its task and says so.
    std::fs::write(inputs.join("P01.csv"), "changed\n").unwrap();
    let p01 = files.iter().position(|f| f.ends_with("P01.csv")).unwrap();
    let t = (0..4)
        .find(|t| {
            m["tasks"][*t]["inputs"]
                .as_array()
                .unwrap()
                .iter()
                .any(|i| i.as_u64() == Some(p01 as u64))
        })
        .unwrap();
    std::fs::remove_dir_all(d.join(format!("b/parts/{t:05}"))).unwrap();
    let o = vestib(d, &["batch", "run", "b", "--task", &t.to_string()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("changed since the plan"),
        "{e}"
    );
}

#[test]
fn a_sweep_batch_merges_to_the_single_machine_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = workspace_root().join("sim/scenes/dix-hallpike-right-posterior-population.toml");
    let scene = scene.to_str().unwrap();
    let design = [
        "--design",
        "lhs",
        "--runs",
        "20",
        "--seed",
        "3",
        "--vary",
        "viscosity=0.00085:0.001",
        "--vary",
        "T_l=4:6",
    ];
    let mut single = vec!["sweep", scene];
    single.extend(design);
    single.extend(["--out", "single", "--jobs", "2"]);
    ok(&vestib(d, &single), "vestib sweep");
    let mut plan = vec!["batch", "plan", "sweep", scene];
    plan.extend(design);
    plan.extend([
        "--points-per-task",
        "3",
        "--out-dir",
        "merged",
        "--out",
        "b",
    ]);
    let out = ok(&vestib(d, &plan), "batch plan sweep");
    assert!(
        out.contains("planned 7 tasks of sweep over 20 sweep points"),
        "{out}"
    );
    ok(&vestib(d, &["batch", "run", "b", "--all"]), "batch run");
    ok(&vestib(d, &["batch", "status", "b"]), "batch status");
    ok(&vestib(d, &["batch", "merge", "b"]), "batch merge");
    same_files(&d.join("single"), &d.join("merged"));
    // Nothing to merge without every part.
    std::fs::remove_dir_all(d.join("b/parts/00004")).unwrap();
    let o = vestib(d, &["batch", "merge", "b"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("tasks 4 have no part"),
        "{e}"
    );
}

/// `vestib batch plan counts`: each raw file's counts CSV as `vestib counts FILE
/// --out DIR/<stem>.counts<N>s.csv` writes it.
#[test]
fn a_counts_batch_writes_what_vestib_counts_writes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir_all(d.join("raw")).unwrap();
    std::fs::create_dir_all(d.join("single")).unwrap();
    for (name, secs) in [("A", 3600), ("B", 5400), ("C", 1800)] {
        let f = d.join(format!("raw/{name}.gt3x"));
        vestib::testdata::raw_files::write_activity_gt3x(&f, secs, 30).unwrap();
        let out = format!("single/{name}.counts10s.csv");
        ok(
            &vestib(
                d,
                &[
                    "counts",
                    f.to_str().unwrap(),
                    "--epoch-s",
                    "10",
                    "--out",
                    &out,
                ],
            ),
            "vestib counts",
        );
    }
    ok(
        &vestib(
            d,
            &[
                "batch",
                "plan",
                "counts",
                "raw/A.gt3x",
                "raw/B.gt3x",
                "raw/C.gt3x",
                "--epoch-s",
                "10",
                "--files-per-task",
                "2",
                "--out-dir",
                "merged",
                "--out",
                "b",
            ],
        ),
        "batch plan counts",
    );
    ok(&vestib(d, &["batch", "run", "b", "--all"]), "batch run");
    ok(&vestib(d, &["batch", "merge", "b"]), "batch merge");
    same_files(&d.join("single"), &d.join("merged"));
}

#[test]
fn batch_verbs_explain_themselves_and_refuse_bad_options() {
    let dir = tempfile::tempdir().unwrap();
    for verb in ["plan", "run", "status", "merge", "slurm"] {
        let o = vestib(dir.path(), &["batch", verb, "--help"]);
        let h = ok(&o, verb);
        assert!(h.contains("Example"), "{verb}: {h}");
    }
    let o = vestib(dir.path(), &["batch", "run", "nowhere", "--task", "0"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("nowhere"), "{e}");
    std::fs::write(dir.path().join("a.csv"), "x\n").unwrap();
    let o = vestib(
        dir.path(),
        &[
            "batch",
            "plan",
            "epochs",
            "a.csv",
            "--files-per-task",
            "0",
            "--out",
            "b",
        ],
    );
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("--files-per-task 0"),
        "{e}"
    );
}
