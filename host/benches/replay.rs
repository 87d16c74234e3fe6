//! Replay benchmark: a 10 min, 200 Hz 6-axis recording (the head turning about an
//! oblique axis at 0.3 Hz, 40 deg/s, with gravity) through `vestib replay`'s path: the
//! firmware's Mahony fusion over every sample, then the canal simulator with both
//! labyrinths at the recording's step. Baseline in the same run: the fusion alone.

use std::hint::black_box;
use std::time::Instant;
use vestib::motion::{CalibrationOverrides, Method};
use vestib::recording::{Recording, RecordingMeta};
use vestib_firmware::{AccUnit, GyroUnit};
use vestib_sim::geometry::{CanalDimensions, CanalId};
use vestib_sim::math::Vector;
use vestib_sim::motion::profiles::{Profile, SinusoidParams};
use vestib_sim::motion::{HeadMotion, ProfileMotion};
use vestib_sim::simulation::{simulate, SimulationSetup};

fn recording() -> Recording {
    let axis = Vector::new(0.6, 0.0, 0.8);
    let p = Profile::Sinusoid(SinusoidParams {
        amplitude_deg_s: 40.0,
        frequency_hz: 0.3,
        phase_deg: 0.0,
    });
    let m = ProfileMotion::new(axis, p, 600.0).unwrap();
    let n = 600 * 200;
    let mut rec = Recording {
        meta: RecordingMeta {
            rate_hz: Some(200.0),
            acc_unit: Some(AccUnit::G),
            gyro_unit: Some(GyroUnit::DegPerS),
            ..Default::default()
        },
        gyro: Some(Vec::with_capacity(n)),
        ..Default::default()
    };
    for i in 0..n {
        let t = i as f64 / 200.0;
        let s = m.state(t);
        rec.t_s.push(t);
        rec.acc
            .push(s.specific_force_mps2.map(|v| v / 9.80665).into());
        rec.gyro
            .as_mut()
            .unwrap()
            .push(s.omega_rad_s.map(f64::to_degrees).into());
    }
    rec
}

fn main() {
    let rec = recording();
    let o = CalibrationOverrides::default();
    let (mut fusion_only, mut full) = (Vec::new(), Vec::new());
    for _ in 0..7 {
        let t = Instant::now();
        let (motion, _) =
            black_box(vestib::motion::sampled_motion(&rec, Method::Fusion, &o, None).unwrap());
        fusion_only.push(t.elapsed().as_secs_f64());
        let setup = SimulationSetup {
            canals: CanalId::ALL.to_vec(),
            cupula: Default::default(),
            dims: CanalDimensions::default(),
            fluid: Default::default(),
            transport: Default::default(),
            utricle: Default::default(),
            otoconia: Vec::new(),
            integrator: Default::default(),
            dt_s: 0.005,
            duration_s: motion.duration_s(),
            output_every_s: 0.01,
        };
        black_box(simulate(&setup, &motion).unwrap());
        full.push(t.elapsed().as_secs_f64());
    }
    for v in [&mut fusion_only, &mut full] {
        v.sort_by(f64::total_cmp);
    }
    let (f, a) = (fusion_only[3], full[3]);
    println!("vestib replay path: 10 min at 200 Hz (120 000 samples), median of 7 runs\n");
    println!("| stage | median wall (s) | real-time factor | ratio to fusion |");
    println!("|---|---:|---:|---:|");
    println!(
        "| fusion -> sampled head motion (baseline) | {f:.3} | {:.0} | 1.00 |",
        600.0 / f
    );
    println!(
        "| + six-canal simulation (dt 5 ms) | {a:.3} | {:.0} | {:.2} |",
        600.0 / a,
        a / f
    );
}
