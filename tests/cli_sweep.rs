//! `vestib sweep` through the binary: a canal scene run over ranges of its parameters.
//! The physics a radius sweep of the right Dix-Hallpike must show: a larger otoconium
//! settles faster (Stokes: the terminal speed grows as r^2) and pushes harder (its
//! weight, r^3), so the nystagmus starts sooner and its peak slow-phase velocity grows,
//! and the smallest one pushes the cupula too little to be seen; each row is the run
//! `vestib simulate` makes of the scene with that radius written in. Then the
//! properties of the sweep itself: the same bytes on one thread and two, a Latin
//! hypercube with one value in each stratum that depends on the seed only, and clear
//! errors for bad ranges and names.

use crate::util::{run_vestib, workspace_root};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn dix_hallpike() -> PathBuf {
    workspace_root().join("sim/scenes/dix-hallpike-right-posterior.toml")
}

/// Runs `vestib sweep` in `dir`; its stdout, or the test fails with its stderr.
fn sweep(dir: &Path, args: &[&str]) -> String {
    let o = run_vestib(dir, &[&["sweep"], args].concat());
    assert!(
        o.status.success(),
        "vestib sweep {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// sweep.csv as a header and rows of cells.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

/// The column `name` of `rows` under `header`, as numbers (`None` for an empty cell).
fn column(header: &[String], rows: &[Vec<String>], name: &str) -> Vec<Option<f64>> {
    let j = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    rows.iter()
        .map(|r| (!r[j].is_empty()).then(|| r[j].parse().unwrap()))
        .collect()
}

#[test]
fn a_radius_sweep_of_the_dix_hallpike_follows_stokes_settling() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = dix_hallpike();
    let text = sweep(
        d,
        &[
            scene.to_str().unwrap(),
            "--vary",
            "radius=5:15:3",
            "--out",
            "r",
        ],
    );
    assert!(text.contains("3 runs (grid of radius_um 3)"), "{text}");
    let (header, rows) = read_csv(&d.join("r/sweep.csv"));
    assert_eq!(
        header,
        [
            "run",
            "radius_um",
            "clearance",
            "peak_spv_deg_s",
            "latency_s",
            "duration_s",
            "episodes"
        ]
    );
    assert_eq!(rows.len(), 3);
    let col = |n: &str| column(&header, &rows, n);
    assert_eq!(col("run"), [Some(0.0), Some(1.0), Some(2.0)]);
    assert_eq!(col("radius_um"), [Some(5.0), Some(10.0), Some(15.0)]);
    // A Dix-Hallpike is a test, not a treatment: the otoconium stays in the canal.
    assert_eq!(col("clearance"), [Some(0.0); 3]);
    let (peak, latency, duration, episodes) = (
        col("peak_spv_deg_s"),
        col("latency_s"),
        col("duration_s"),
        col("episodes"),
    );
    // 5 um settles 4 x slower than 10 um (r^2) and pushes 8 x less (r^3): no
    // nystagmus above the threshold, and the empty cells say so.
    assert_eq!((peak[0], latency[0], duration[0]), (Some(0.0), None, None));
    assert_eq!(episodes[0], Some(0.0));
    // Larger otoconia settle faster: the nystagmus comes sooner and beats harder.
    let (l10, l15) = (latency[1].unwrap(), latency[2].unwrap());
    assert!(l15 < l10, "latency {l10} s at 10 um, {l15} s at 15 um");
    let (p10, p15) = (peak[1].unwrap(), peak[2].unwrap());
    assert!(0.0 < p10 && p10 < p15, "peak {p10} then {p15} deg/s");
    // (The episode's duration is the time above the SPV threshold: the 15 um push is
    // so much stronger that it stays above it longer, though it settles sooner.)
    assert!(duration[1].unwrap() > 0.0 && duration[2].unwrap() > 0.0);
    for f in [
        "design.json",
        "peak_spv.png",
        "latency.png",
        "duration.png",
        "episodes.png",
    ] {
        assert!(d.join("r").join(f).is_file(), "{f}");
    }
    let design: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("r/design.json")).unwrap()).unwrap();
    assert_eq!(design["design"], "grid");
    assert_eq!(design["runs"], 3);
    assert_eq!(design["parameters"][0]["path"], "otoconia.radius_um");
    assert_eq!(design["parameters"][0]["points"], 3);

    // Row 1 is `vestib simulate` of the scene with 10 um written in.
    let edited = std::fs::read_to_string(&scene)
        .unwrap()
        .replace("radius_um = 7.5", "radius_um = 10");
    let p = d.join("dh-10um.toml");
    std::fs::write(&p, edited).unwrap();
    let o = run_vestib(
        d,
        &["simulate", p.to_str().unwrap(), "--out", "sim10", "--json"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: Value = serde_json::from_slice(&o.stdout).unwrap();
    let episodes10 = s["nystagmus"].as_array().unwrap();
    assert_eq!(episodes[1], Some(episodes10.len() as f64));
    let strongest = episodes10
        .iter()
        .max_by(|a, b| {
            a["peak_spv_deg_s"]
                .as_f64()
                .unwrap()
                .total_cmp(&b["peak_spv_deg_s"].as_f64().unwrap())
        })
        .unwrap();
    assert_eq!(peak[1], strongest["peak_spv_deg_s"].as_f64());
    assert_eq!(latency[1], strongest["latency_s"].as_f64());
    assert_eq!(duration[1], strongest["duration_s"].as_f64());
}

#[test]
fn one_thread_and_two_write_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = dix_hallpike();
    for jobs in ["1", "2"] {
        sweep(
            d,
            &[
                scene.to_str().unwrap(),
                "--design",
                "lhs",
                "--runs",
                "8",
                "--vary",
                "radius=8:16",
                "--vary",
                "count=1:3",
                "--vary",
                "viscosity=0.00085:0.001",
                "--jobs",
                jobs,
                "--out",
                &format!("j{jobs}"),
            ],
        );
    }
    for f in ["sweep.csv", "design.json"] {
        let (a, b) = (
            std::fs::read(d.join("j1").join(f)).unwrap(),
            std::fs::read(d.join("j2").join(f)).unwrap(),
        );
        assert_eq!(a, b, "{f} differs between --jobs 1 and --jobs 2");
    }
    let (header, rows) = read_csv(&d.join("j1/sweep.csv"));
    assert_eq!(rows.len(), 8);
    // Integer keys get integers, in range.
    for c in column(&header, &rows, "count") {
        let c = c.unwrap();
        assert!(c.fract() == 0.0 && (1.0..=3.0).contains(&c), "{c}");
    }
}

#[test]
fn a_latin_hypercube_fills_every_stratum_and_follows_its_seed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = dix_hallpike();
    let run = |seed: &str, out: &str| {
        sweep(
            d,
            &[
                scene.to_str().unwrap(),
                "--design",
                "lhs",
                "--runs",
                "10",
                "--seed",
                seed,
                "--vary",
                "radius=8:15",
                "--vary",
                "T_l=4:6",
                "--out",
                out,
            ],
        );
        std::fs::read(d.join(out).join("sweep.csv")).unwrap()
    };
    let a = run("3", "a");
    let (header, rows) = read_csv(&d.join("a/sweep.csv"));
    assert_eq!(rows.len(), 10);
    for (name, lo, hi) in [("radius_um", 8.0, 15.0), ("T_l_s", 4.0, 6.0)] {
        let mut hits = [0; 10];
        for v in column(&header, &rows, name) {
            let v = v.unwrap();
            assert!((lo..hi).contains(&v), "{name} = {v}");
            hits[((v - lo) / (hi - lo) * 10.0) as usize] += 1;
        }
        assert_eq!(
            hits, [1; 10],
            "{name}: one value in each tenth of its range"
        );
    }
    assert_eq!(run("3", "b"), a, "the same seed, the same sweep");
    assert_ne!(run("4", "c"), a, "another seed, another design");
    let design: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("a/design.json")).unwrap()).unwrap();
    assert_eq!(
        (design["design"].as_str(), design["seed"].as_u64()),
        (Some("lhs"), Some(3))
    );
    assert!(design["command"]
        .as_str()
        .unwrap()
        .ends_with("--vary radius=8:15 --vary T_l=4:6 --design lhs --runs 10 --seed 3"));
}

#[test]
fn bad_ranges_and_names_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = dix_hallpike();
    let s = scene.to_str().unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["--vary", "foo=1:2"],
            &[
                "`foo` is not a parameter",
                "viscosity, long_time_constant, T_l",
            ],
        ),
        (
            &["--vary", "endolymph.viscosity=0.00085:0.001"],
            &[
                "--vary endolymph.viscosity=",
                "unknown field `viscosity`",
                "viscosity_pa_s",
            ],
        ),
        (&["--vary", "radius=15:5"], &["LO = 15 is above HI = 5"]),
        (
            &["--vary", "radius=5:15:0"],
            &["N = `0`", "whole number >= 1"],
        ),
        (
            &["--vary", "radius=nan:15"],
            &["LO `nan` is not a finite number"],
        ),
        (
            &["--vary", "radius=5:15:1001", "--vary", "T_l=4:6:1000"],
            &[
                "1001 x 1000 points make 1001000 runs",
                "more than the 1000000",
            ],
        ),
        (
            &[
                "--design",
                "lhs",
                "--runs",
                "2000000",
                "--vary",
                "radius=5:15",
            ],
            &["--runs 2000000: give 1 to 1000000 runs"],
        ),
        (
            &["--design", "lhs", "--vary", "radius=5:15:3"],
            &["--vary radius=5:15:3: :N is the number of grid points"],
        ),
        (
            &["--vary", "start=0:20"],
            &["otoconia.s_mm = 20", "outside the canal"],
        ),
        (
            &["--vary", "motion.name=1:2"],
            &["`motion.name` holds a string", "only numeric keys"],
        ),
        (&["--vary", "radius=5:15", "--jobs", "0"], &["--jobs 0"]),
    ];
    for (args, expected) in cases {
        let o = run_vestib(d, &[&["sweep", s, "--out", "bad"], *args].concat());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        for e in *expected {
            assert!(err.contains(e), "{args:?}: expected `{e}` in: {err}");
        }
        assert!(!d.join("bad").exists(), "{args:?} wrote outputs");
    }
    // The help lists the aliases from their one table, with an example.
    let o = run_vestib(d, &["sweep", "--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    for a in vestib::sweep::param::ALIASES {
        assert!(help.contains(a.name) && help.contains(a.path), "{}", a.name);
    }
    assert!(help.contains("--vary radius=5:15:3"), "{help}");
}
