//! ActiGraph counts of a raw file, timed, for `bench/counts_vs_agcounts.sh`:
//! `counts_file <raw.i16> <rate Hz> <epoch s> [runs] [counts.u32]`.
//!
//! The raw file holds little-endian `i16` in units of 1e-4 g, three per sample (x, y, z);
//! each is fed to [`ActivityCounter`] as `k as f64 / 10000.0`, the same double numpy
//! computes for `k / 10000.0`. The file is read and converted once, before timing; each
//! of `runs` (default 5) runs times only the counting loop (a fresh counter, `push` for
//! every sample, `finish`). Printed: one `run <i> <wall s>` line per run, then
//! `median_s`, `epochs`, `total` (per axis) and the first and last epoch's counts. With
//! a fifth argument the epoch counts of the last run are written there as little-endian
//! `u32`, three per epoch, for an exact comparison.

use std::hint::black_box;
use std::time::Instant;
use vestib_firmware::activity::{ActivityCounter, CountsParams};

fn usage() -> ! {
    eprintln!("usage: counts_file <raw.i16> <rate Hz> <epoch s> [runs] [counts.u32]");
    std::process::exit(2)
}

/// How the counter is fed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Path {
    /// `push` per sample (the device's streaming path).
    Push,
    /// `push_slice` on the whole recording (its AVX2 loop at 30, 60, 90 Hz where the
    /// processor has AVX2 and FMA).
    Slice,
}

fn count(raw: &[[f64; 3]], params: CountsParams, path: Path) -> Vec<[u32; 3]> {
    let mut counter = ActivityCounter::new(params).unwrap_or_else(|e| {
        eprintln!("counts_file: {e}");
        std::process::exit(2)
    });
    let mut out = Vec::with_capacity(raw.len() / (params.sample_rate_hz as usize).max(1));
    match path {
        Path::Push => {
            for s in raw {
                if let Some(e) = counter.push(*s) {
                    out.push(e.counts);
                }
            }
        }
        Path::Slice => counter.push_slice(raw, |e| out.push(e.counts)),
    }
    out.extend(counter.finish().map(|e| e.counts));
    out
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if !(4..=6).contains(&args.len()) {
        usage();
    }
    let rate: u16 = args[2].parse().unwrap_or_else(|_| usage());
    let epoch: u16 = args[3].parse().unwrap_or_else(|_| usage());
    let runs: usize = match args.get(4) {
        Some(r) => r.parse().unwrap_or_else(|_| usage()),
        None => 5,
    };
    let params = CountsParams {
        sample_rate_hz: rate,
        epoch_s: epoch,
    };

    let bytes = std::fs::read(&args[1]).unwrap_or_else(|e| {
        eprintln!("counts_file: {}: {e}", args[1]);
        std::process::exit(1)
    });
    if bytes.len() % 6 != 0 {
        eprintln!(
            "counts_file: {} is not a whole number of 3 x i16 samples",
            args[1]
        );
        std::process::exit(1);
    }
    let raw: Vec<[f64; 3]> = bytes
        .chunks_exact(6)
        .map(|c| {
            let k = |i: usize| i16::from_le_bytes([c[2 * i], c[2 * i + 1]]) as f64 / 10000.0;
            [k(0), k(1), k(2)]
        })
        .collect();
    drop(bytes);
    println!("samples {}", raw.len());

    let path = match std::env::var("COUNTS_PATH").as_deref() {
        Ok("push") => Path::Push,
        Ok("slice") | Err(_) => Path::Slice,
        Ok(other) => {
            eprintln!("counts_file: COUNTS_PATH={other}: expected push or slice");
            std::process::exit(2)
        }
    };
    println!("path {path:?}");
    // Whether `push_slice` can take its AVX2 loop (it checks the same with `cpuid`).
    #[cfg(target_arch = "x86_64")]
    let simd =
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma");
    #[cfg(not(target_arch = "x86_64"))]
    let simd = false;
    println!("avx2_fma {}", if simd { "yes" } else { "no" });

    let mut walls = Vec::with_capacity(runs.max(1));
    let mut counts = Vec::new();
    for i in 0..runs.max(1) {
        let start = Instant::now();
        counts = count(black_box(&raw), params, path);
        let wall = start.elapsed().as_secs_f64();
        black_box(&counts);
        println!("run {i} {wall:.6}");
        walls.push(wall);
    }
    walls.sort_by(|a, b| a.total_cmp(b));
    let n = walls.len();
    let median = if n % 2 == 1 {
        walls[n / 2]
    } else {
        0.5 * (walls[n / 2 - 1] + walls[n / 2])
    };
    println!("median_s {median:.6}");

    let mut total = [0u64; 3];
    for c in &counts {
        for a in 0..3 {
            total[a] += c[a] as u64;
        }
    }
    let show = |c: Option<&[u32; 3]>| match c {
        Some(c) => format!("{} {} {}", c[0], c[1], c[2]),
        None => "-".to_string(),
    };
    println!("epochs {}", counts.len());
    println!("total {} {} {}", total[0], total[1], total[2]);
    println!("first {}", show(counts.first()));
    println!("last {}", show(counts.last()));

    if let Some(path) = args.get(5) {
        let out: Vec<u8> = counts
            .iter()
            .flat_map(|c| c.iter().flat_map(|v| v.to_le_bytes()))
            .collect();
        std::fs::write(path, out).unwrap_or_else(|e| {
            eprintln!("counts_file: {path}: {e}");
            std::process::exit(1)
        });
    }
}
