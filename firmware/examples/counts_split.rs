//! Can the counts band-pass be split in time and stay bit-exact? A measurement for
//! BENCHMARKS.md ("Counts: seven days at 30 Hz"): `counts_split <raw.i16> [stride]`,
//! the raw file of `bench/counts_vs_agcounts.sh` (30 Hz, little-endian `i16` in 1e-4 g,
//! x, y, z per sample).
//!
//! The idea: cut a recording into segments, start each segment's filter `W` samples
//! early from a guessed state, and use it once its state equals, bit for bit, the state
//! the sequential filter has at the boundary (from then on both run the same operations
//! on the same doubles). This program runs the band-pass exactly as
//! `ActivityCounter` does (scipy `lfilter`'s direct form II transposed, the same
//! coefficients, inputs rounded to 3 decimals) sequentially over the file, and at
//! boundaries every `stride` samples (default 99 733) starts warm-ups `W` samples early
//! from the steady state of the sample there (`lfilter_zi` times it, the best guess for
//! a slowly moving signal) and from zero. Printed per `W`: at how many boundaries the
//! 24 states (3 axes x 8) were bitwise equal, and the median and largest distance in
//! units in the last place. Then, from 40 starting points, how long two runs whose
//! states differ by one unit in the last place of one state take to become equal again
//! (capped at 3 million samples, 28 h).

use std::time::Instant;

use vestib_firmware::activity::counts::{BPF_A as A, BPF_B as B, BPF_ZI as ZI};

type State = [[f64; 8]; 3];

fn round_3_decimals(x: f64) -> f64 {
    const R: f64 = 6_755_399_441_055_744.0;
    ((x * 1000.0 + R) - R) / 1000.0
}

fn step(z: &mut State, x: [f64; 3]) {
    for a in 0..3 {
        let z = &mut z[a];
        let y = z[0] + B[0] * x[a];
        for n in 0..7 {
            z[n] = z[n + 1] + x[a] * B[n + 1] - y * A[n + 1];
        }
        z[7] = B[8] * x[a] - A[8] * y;
    }
}

fn steady(x: [f64; 3]) -> State {
    [0, 1, 2].map(|a| ZI.map(|zi| zi * x[a]))
}

/// Largest distance between two states in units in the last place (as ordered
/// integers), `u64::MAX` if a sign differs.
fn ulps(p: &State, q: &State) -> u64 {
    let mut worst = 0;
    for a in 0..3 {
        for n in 0..8 {
            let (u, v) = (p[a][n], q[a][n]);
            if u.to_bits() == v.to_bits() {
                continue;
            }
            if u.is_sign_negative() != v.is_sign_negative() {
                return u64::MAX;
            }
            worst = worst.max(u.to_bits().abs_diff(v.to_bits()));
        }
    }
    worst
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if !(2..=3).contains(&args.len()) {
        eprintln!("usage: counts_split <raw.i16> [stride]");
        std::process::exit(2);
    }
    let stride: usize = args.get(2).map_or(99_733, |s| s.parse().expect("stride"));
    let bytes = std::fs::read(&args[1]).expect("read the raw file");
    let x: Vec<[f64; 3]> = bytes
        .chunks_exact(6)
        .map(|c| {
            let k = |i: usize| i16::from_le_bytes([c[2 * i], c[2 * i + 1]]) as f64 / 10000.0;
            [0, 1, 2].map(|i| round_3_decimals(k(i)))
        })
        .collect();
    let n = x.len();
    let widths = [
        250usize, 500, 1000, 2000, 4000, 8000, 16_000, 32_000, 64_000,
    ];
    let w_max = *widths.last().unwrap();
    let started = Instant::now();

    // The sequential states at the boundaries.
    let mut z = steady(x[0]);
    let mut truth = Vec::new();
    for (i, s) in x.iter().enumerate() {
        if i >= w_max && i % stride == 0 {
            truth.push((i, z));
        }
        step(&mut z, *s);
    }
    println!(
        "{n} samples, {} boundaries every {stride} samples",
        truth.len()
    );

    for (guess, name) in [(true, "steady state"), (false, "zero")] {
        println!("warm-up from {name}:");
        for &w in &widths {
            let mut dist: Vec<u64> = truth
                .iter()
                .map(|&(b, want)| {
                    let mut z = if guess {
                        steady(x[b - w])
                    } else {
                        [[0.0; 8]; 3]
                    };
                    for s in &x[b - w..b] {
                        step(&mut z, *s);
                    }
                    ulps(&z, &want)
                })
                .collect();
            dist.sort_unstable();
            let equal = dist.iter().filter(|&&d| d == 0).count();
            println!(
                "  W {w:>6}: bitwise equal at {equal} of {}; distance median {} ulp, max {} ulp",
                dist.len(),
                dist[dist.len() / 2],
                dist[dist.len() - 1]
            );
        }
    }

    println!("one state one ulp apart (axis 0, state 3), samples until bitwise equal again:");
    let cap = 3_000_000;
    let starts: Vec<usize> = (0..40).map(|k| 1000 + k * (n / 41)).collect();
    let mut z = steady(x[0]);
    let mut at = Vec::new();
    for (i, s) in x.iter().enumerate() {
        if starts.contains(&i) {
            at.push(z);
        }
        step(&mut z, *s);
    }
    let mut times = Vec::new();
    for (&s, z0) in starts.iter().zip(&at) {
        let mut p = *z0;
        let mut q = *z0;
        q[0][3] = f64::from_bits(q[0][3].to_bits() + 1);
        let mut t = None;
        for (i, v) in x[s..(s + cap).min(n)].iter().enumerate() {
            step(&mut p, *v);
            step(&mut q, *v);
            if ulps(&p, &q) == 0 {
                t = Some(i + 1);
                break;
            }
        }
        times.push(t);
    }
    let first = times.iter().filter(|t| **t == Some(1)).count();
    let mut later: Vec<usize> = times.iter().flatten().copied().filter(|&t| t > 1).collect();
    later.sort_unstable();
    let never = times.iter().filter(|t| t.is_none()).count();
    println!(
        "  {first} of {}: at the next sample; {} later ({later:?} samples); {never} not within {cap}",
        times.len(),
        later.len()
    );
    println!("({:.1} s)", started.elapsed().as_secs_f64());
}
