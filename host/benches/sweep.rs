//! Sweep benchmark: `vestib sweep`'s path on the bundled right Dix-Hallpike scene, a
//! 1000-run Latin hypercube (seed 1) over the otoconia's count (1-10 per run), radius
//! (5-15 um) and the cupula's long time constant (4-6 s): the plan (design, each
//! parameter checked against the scene), the runs on the rayon pool (all cores) and,
//! as the baseline in the same run, on one thread (`--jobs 1`), then the files
//! (sweep.csv, design.json, five figures) into a temporary folder. Median of
//! `VESTIB_BENCH_REPS` repetitions (default 3); the two runs' outcomes must be equal.

use std::path::PathBuf;
use std::time::Instant;
use vestib::sweep::{DesignKind, Plan, Vary};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let scene = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../sim/scenes/dix-hallpike-right-posterior.toml");
    let varies: Vec<Vary> = ["count=1:10", "radius=5:15", "T_l=4:6"]
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    let reps: usize = std::env::var("VESTIB_BENCH_REPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .filter(|n| *n >= 1)
        .unwrap_or(3);
    let design = DesignKind::Lhs {
        runs: 1000,
        seed: 1,
    };
    let t = Instant::now();
    let plan = Plan::new(&scene, &varies, design).unwrap();
    let plan_s = t.elapsed().as_secs_f64();
    let otoconia: f64 = plan.values.iter().map(|r| r[0]).sum::<f64>() / plan.runs() as f64;
    let (mut parallel, mut serial) = (Vec::new(), Vec::new());
    let mut outcomes = None;
    let mut threads = 0;
    for _ in 0..reps {
        let t = Instant::now();
        let r = plan.run(None, &|_| {}).unwrap();
        parallel.push(t.elapsed().as_secs_f64());
        threads = r.threads;
        let t = Instant::now();
        let one = plan.run(Some(1), &|_| {}).unwrap();
        serial.push(t.elapsed().as_secs_f64());
        assert_eq!(one.outcomes, r.outcomes, "one thread and the pool differ");
        outcomes = Some(r);
    }
    let runs = outcomes.unwrap();
    let dir = tempfile::tempdir().unwrap();
    let t = Instant::now();
    vestib::output::sweep::write_all(dir.path(), &plan, &runs, "bench").unwrap();
    let write_s = t.elapsed().as_secs_f64();
    let (p, s) = (median(parallel), median(serial));
    println!(
        "vestib sweep: dix-hallpike-right-posterior, LHS of {} runs ({otoconia:.2} otoconia \
         per run on average), median of {reps}\n",
        plan.runs()
    );
    println!("| stage | median wall (s) | runs/s | ratio to one thread |");
    println!("|---|---:|---:|---:|");
    println!("| plan (design, parameters checked) | {plan_s:.3} | | |");
    println!(
        "| runs, one thread (`--jobs 1`, baseline) | {s:.2} | {:.1} | 1.00 |",
        1000.0 / s
    );
    println!(
        "| runs, rayon pool ({threads} threads) | {p:.2} | {:.1} | {:.2} |",
        1000.0 / p,
        p / s
    );
    println!("| files (sweep.csv, design.json, 5 figures) | {write_s:.3} | | |");
    println!(
        "\nplan + pool + files: {:.1} s (the aim: under 60 s on 2 cores)",
        plan_s + p + write_s
    );
}
