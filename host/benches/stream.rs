//! Live streaming benchmark: what `vestib stream` does per sample once the bytes are
//! read from the port, without the port. A 60 s, 200 Hz 6-axis recording (the head
//! turning about an oblique axis at 0.3 Hz, 40 deg/s, with gravity) is encoded as vestib
//! frames (COBS + CRC-32C) into one byte buffer, then fed in 64-byte reads (what a USB
//! serial read returns) through the stages:
//!
//! 1. decode only (`StreamDecoder`, the baseline in the same run);
//! 2. decode + head-motion pipeline (calibration, Mahony fusion: `LiveHead`);
//! 3. decode + pipeline + the lumped canal simulator live (`LiveCanals`, both
//!    labyrinths, the Epley scene's cupula and its two otoconia).
//!
//! Throughput: samples per second of wall time (median of 7 runs) and its ratio to a
//! 200 Hz sensor. Latency: per sample, from the moment the read holding the frame's
//! last byte is handed to the decoder to the moment the estimate (and the canals) are
//! updated, median and 99th percentile over every sample of a run.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;
use vestib::motion::CalibrationOverrides;
use vestib::serial::decode::{CsvUnits, StreamDecoder};
use vestib::serial::live::LiveHead;
use vestib::serial::{Layout, Protocol, WireSample};
use vestib_firmware::wire::frame::{encode_frame, SampleFrame, MAX_ENCODED_LEN};
use vestib_firmware::{AccUnit, GyroUnit};
use vestib_sim::live::LiveCanals;
use vestib_sim::math::Vector;
use vestib_sim::motion::profiles::{Profile, SinusoidParams};
use vestib_sim::motion::{HeadMotion, ProfileMotion};

const RATE_HZ: f64 = 200.0;
const SECONDS: f64 = 60.0;
const READ_BYTES: usize = 64;

fn frames() -> Vec<u8> {
    let p = Profile::Sinusoid(SinusoidParams {
        amplitude_deg_s: 40.0,
        frequency_hz: 0.3,
        phase_deg: 0.0,
    });
    let m = ProfileMotion::new(Vector::new(0.6, 0.0, 0.8), p, SECONDS).unwrap();
    let n = (SECONDS * RATE_HZ) as usize;
    let mut bytes = Vec::with_capacity(n * MAX_ENCODED_LEN);
    let mut buf = [0u8; MAX_ENCODED_LEN];
    for i in 0..n {
        let t = i as f64 / RATE_HZ;
        let s = m.state(t);
        let f = SampleFrame {
            seq: i as u32,
            t_us: (t * 1e6).round() as u64,
            acc_unit: AccUnit::G,
            acc: s.specific_force_mps2.map(|v| (v / 9.80665) as f32).into(),
            gyro: Some((
                GyroUnit::DegPerS,
                s.omega_rad_s.map(|v| v.to_degrees() as f32).into(),
            )),
        };
        let len = encode_frame(&f, &mut buf).unwrap();
        bytes.extend_from_slice(&buf[..len]);
    }
    bytes
}

#[derive(Clone, Copy, PartialEq)]
enum Stage {
    Decode,
    Pipeline,
    Canals,
}

/// One run: (wall s, samples, per-sample latencies in ns).
fn run(bytes: &[u8], stage: Stage, scene: &Path) -> (f64, usize, Vec<u64>) {
    let units = CsvUnits {
        acc: AccUnit::G,
        gyro: GyroUnit::DegPerS,
    };
    let mut dec = StreamDecoder::new(Protocol::Frame, units);
    let layout = Layout {
        acc_unit: AccUnit::G,
        gyro_unit: Some(GyroUnit::DegPerS),
    };
    let canals = (stage == Stage::Canals).then(|| LiveCanals::from_scene_file(scene).unwrap());
    let mut head =
        LiveHead::new("bench", layout, &CalibrationOverrides::default(), canals).unwrap();
    let mut latencies = Vec::with_capacity(bytes.len() / 40);
    let mut samples = 0usize;
    let start = Instant::now();
    for chunk in bytes.chunks(READ_BYTES) {
        let arrived = Instant::now();
        dec.feed(chunk, &mut |s: WireSample| {
            if stage != Stage::Decode {
                head.push(&s);
            }
            black_box(&s);
            samples += 1;
            latencies.push(arrived.elapsed().as_nanos() as u64);
        });
    }
    black_box(head.head());
    black_box(head.canals());
    (start.elapsed().as_secs_f64(), samples, latencies)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() {
    let bytes = frames();
    let scene =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../sim/scenes/epley-right-posterior.toml");
    println!(
        "{} frames ({} bytes), {SECONDS} s at {RATE_HZ} Hz, fed in {READ_BYTES}-byte reads",
        (SECONDS * RATE_HZ) as usize,
        bytes.len()
    );
    println!("| stage | median wall (s) | samples/s | x real time (200 Hz) | latency median (us) | latency p99 (us) |");
    println!("|---|---:|---:|---:|---:|---:|");
    for (stage, name) in [
        (Stage::Decode, "decode only (baseline)"),
        (Stage::Pipeline, "decode + calibration + Mahony fusion"),
        (
            Stage::Canals,
            "decode + fusion + live canals (6 cupulae, 2 otoconia)",
        ),
    ] {
        let mut walls = Vec::new();
        let mut lat = Vec::new();
        let mut n = 0;
        for _ in 0..7 {
            let (w, s, l) = run(&bytes, stage, &scene);
            walls.push(w);
            n = s;
            lat = l;
        }
        assert_eq!(n, (SECONDS * RATE_HZ) as usize, "every frame decodes");
        let wall = median(&mut walls);
        lat.sort_unstable();
        let q = |p: f64| lat[((lat.len() - 1) as f64 * p).round() as usize] as f64 / 1e3;
        let rate = n as f64 / wall;
        println!(
            "| {name} | {wall:.4} | {rate:.3e} | {:.0} | {:.2} | {:.2} |",
            rate / RATE_HZ,
            q(0.5),
            q(0.99)
        );
    }
}
