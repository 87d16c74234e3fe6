//! The canal torus under the thesis' profile w1 for its first 0.1 s, solved in the
//! canal's rotating frame (fixed walls, Euler, Coriolis and centrifugal forces) and in
//! the inertial frame (turning walls), each against the reduced axisymmetric model:
//! the relative flow is a few per cent of the wall speed, which is why the rotating
//! frame is the default. The discharge is the mean over all sections in both.
//!
//!     cargo run --release -p vestib-sim --example sph_frames [particles across]
use vestib_sim::motion::profiles::{Profile, ThesisStepParams};
use vestib_sim::sph::torus::{reduced_discharge, rotating_frame, Torus};

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(8);
    let torus = Torus {
        major_radius_m: 3.2e-3,
        tube_radius_m: 0.16e-3,
    };
    let nu = 0.85e-6;
    let profile = Profile::W1(ThesisStepParams::default());
    let t_end = 0.1;
    let samples = 10;
    let dx = 2.0 * torus.tube_radius_m / n as f64;
    let wmax = profile.rate_rad_s(t_end);
    let c0 = 10.0 * wmax * (torus.major_radius_m + torus.tube_radius_m);
    let times: Vec<f64> = (0..=samples)
        .map(|k| t_end * k as f64 / samples as f64)
        .collect();
    let reduced = reduced_discharge(&torus, nu, &|t| profile.accel_rad_s2(t), &times, 1e-5);
    let scale = reduced.iter().map(|q| q.abs()).fold(0.0, f64::max);
    println!("particles across {n}, c0 = {c0:.4} m/s, wall speed at t_end {:.3e} m/s, reduced |Q|max {scale:.3e} m^3/s", wmax * torus.major_radius_m);
    println!("frame     t (s)   Q SPH (m^3/s)   Q reduced   |diff| / |Q|max");
    // Rotating frame.
    let t0 = std::time::Instant::now();
    let mut sph = torus.filled(dx, nu, c0).expect("set-up");
    let body = move |t: f64, x: &[f64; 3], v: &[f64; 3]| {
        rotating_frame(profile.rate_rad_s(t), profile.accel_rad_s2(t), x, v)
    };
    let mut worst_rot: f64 = 0.0;
    for k in 1..=samples {
        sph.run_until(&body, times[k], |_| {})
            .expect("rotating run");
        let q = torus.mean_discharge(&sph);
        let e = (q - reduced[k]).abs() / scale;
        worst_rot = worst_rot.max(e);
        println!(
            "rotating  {:.3}   {q:.4e}   {:.4e}   {:.2} %",
            sph.t_s,
            reduced[k],
            100.0 * e
        );
    }
    let wall_rot = t0.elapsed().as_secs_f64();
    // Inertial frame.
    let t0 = std::time::Instant::now();
    let mut sph = torus.filled(dx, nu, c0).expect("set-up");
    let initial = sph.wall_x.clone();
    let mut theta = 0.0;
    let mut worst_in: f64 = 0.0;
    let omega = |t: f64| profile.rate_rad_s(t);
    for k in 1..=samples {
        Torus::run_inertial(&mut sph, &initial, &omega, &mut theta, times[k], |_| {})
            .expect("inertial run");
        let q = torus.relative_mean_discharge(&sph, omega(sph.t_s));
        let e = (q - reduced[k]).abs() / scale;
        worst_in = worst_in.max(e);
        println!(
            "inertial  {:.3}   {q:.4e}   {:.4e}   {:.2} %",
            sph.t_s,
            reduced[k],
            100.0 * e
        );
    }
    let wall_in = t0.elapsed().as_secs_f64();
    println!(
        "largest difference: rotating {:.2} % ({wall_rot:.1} s), inertial {:.2} % ({wall_in:.1} s)",
        100.0 * worst_rot,
        100.0 * worst_in
    );
}
