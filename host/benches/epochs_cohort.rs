//! Cohort benchmark: the `vestib epochs` pipeline (60 s aggregation of 5 s epochs,
//! Troiano non-wear, cut points, MVPA bouts, local days, per-day and per-participant
//! rows) over 1000 synthetic participant-weeks (7 days of 5 s epochs each, generated
//! per participant so memory stays bounded), on the rayon pool vs one thread
//! (baseline, same run).

use rayon::prelude::*;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;
use vestib::study::devices::EpochRecording;
use vestib::study::epochs::{minutes, summarize, NonWearRule, StudyParams};
use vestib_firmware::epochs::CutPoints;

fn week(seed: u64) -> EpochRecording {
    let n = 7 * 86_400 / 5;
    let t0 = 1_700_000_000.0;
    let mut x = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 33) as u32
    };
    let mut a = [
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    ];
    for i in 0..n {
        let hour = (i * 5 / 3600) % 24;
        let awake = (7..23).contains(&hour);
        for axis in a.iter_mut() {
            axis.push(if awake { next() % 400 } else { 0 });
        }
    }
    let [a1, a2, a3] = a;
    EpochRecording {
        epoch_s: 5,
        start_unix_s: t0,
        timezone: None,
        serial: None,
        axis1: a1,
        axis2: a2,
        axis3: a3,
        steps: None,
        timestamps_unix_s: (0..n).map(|i| t0 + 5.0 * i as f64).collect(),
        settings: Vec::new(),
        warnings: Vec::new(),
        filled_samples: None,
    }
}

fn main() {
    let p = StudyParams {
        nonwear: NonWearRule::Troiano,
        nonwear_axis: vestib::study::epochs::NonWearAxis::Axis1,
        cutpoints: CutPoints::default(),
        min_wear_h: 8.0,
        min_days: 5,
        timezone: Some("Europe/Lisbon".parse().unwrap()),
        filled_as_nonwear: false,
    };
    let one = |i: u64| {
        let rec = week(i);
        let m = minutes(&rec, &p).unwrap();
        black_box(summarize("p", Path::new("p"), &m, &p));
    };
    let n = 1000u64;
    let t = Instant::now();
    (0..100).for_each(one);
    let serial_per = t.elapsed().as_secs_f64() / 100.0;
    let t = Instant::now();
    (0..n).into_par_iter().for_each(one);
    let par = t.elapsed().as_secs_f64();
    println!("vestib epochs pipeline: {n} participant-weeks of 5 s epochs (120 960 epochs each)\n");
    println!("| run | wall (s) | participant-weeks/s | ratio to one thread |");
    println!("|---|---:|---:|---:|");
    println!(
        "| one thread, 100 weeks, scaled to {n} (baseline) | {:.2} | {:.0} | 1.00 |",
        serial_per * n as f64,
        1.0 / serial_per
    );
    println!(
        "| rayon pool ({} threads), {n} weeks | {par:.2} | {:.0} | {:.2} |",
        rayon::current_num_threads(),
        n as f64 / par,
        par / (serial_per * n as f64)
    );
}
