//! Convergence ladder of the SPH otoconium settling in a sealed tube against the
//! wall-corrected Stokes speed (`vestib_sim::sph::settling`).
//!
//! `cargo run --release -p vestib-sim --example sph_settling -- [n ...] [--duration T]
//! [--tau-c E] [--series]`: `n` particles across the sphere's diameter (default 6 8 10
//! 12), `T` the run length in viscous times `R_c^2 / nu` (default 0.6), `--tau-c E` the
//! compressibility transient that sets c0 (default 0.02), `--series` prints every 50th
//! sample of the speed history.
//!
//! Measured (release, 2 cores, defaults: a_p = 15 um, R_c = 50 um, caps 100 um from the
//! sphere, 0.6 R_c^2 / nu = 1.76 ms, terminal = mean over the last quarter; error =
//! terminal / reference - 1, the reference using the lattice sphere's volume-equivalent
//! radius; wall times marked * ran alongside compiles and tests; the results are
//! deterministic, identical on a rerun):
//!
//! | across | fluid | steps | terminal (um/s) | reference (um/s) | error | wall (s) |
//! |---:|---:|---:|---:|---:|---:|---:|
//! | 4 | 4 168 | 551 | 518.70 | 408.26 | +27.05 % | 17.6* (test) |
//! | 6 | 14 400 | 841 | 485.96 | 434.99 | +11.72 % | 68.4 |
//! | 8 | 34 192 | 1 122 | 445.15 | 418.99 | +6.24 % | 155.0 |
//! | 9 | 48 256 | 1 254 | 434.49 | 416.09 | +4.42 % | 402.0* |
//! | 10 | 65 720 | 1 389 | 434.66 | 420.08 | +3.47 % | 227.5 |
//! | 12 | 115 376 | 1 672 | 426.54 | 414.78 | +2.83 % | 899.6 |
//!
//! The error falls at about second order in `h / a` (too fast: the kernel support hangs
//! over the sphere's convex surface); 9 across is the coarsest within 5 %. The speed
//! rings by about +-0.6 % (the sealed tube's compressibility) over the averaging
//! window; the mean of the last quarter differs from the quarter before by 0.06-0.25 %.
//! Density error about 1e-4 at every resolution, no fluid particle escaped, the
//! sphere's centre stays on the axis to 1e-21 m and the torque on it is at rounding.

use std::time::Instant;
use vestib_sim::sph::settling::Settling;

fn main() {
    let mut ns = Vec::new();
    let mut set = Settling::default();
    let mut series = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--series" => series = true,
            "--tau-c" => match args.next().and_then(|t| t.parse().ok()) {
                Some(t) => set.compressibility_time_viscous = t,
                None => {
                    eprintln!("--tau-c needs the compressibility time in viscous times");
                    std::process::exit(2);
                }
            },
            "--duration" => match args.next().and_then(|t| t.parse().ok()) {
                Some(t) => set.duration_viscous_times = t,
                None => {
                    eprintln!("--duration needs a number of viscous times R_c^2 / nu");
                    std::process::exit(2);
                }
            },
            n => match n.parse() {
                Ok(n) => ns.push(n),
                Err(_) => {
                    eprintln!("'{n}' is not a particle count across the sphere (e.g. 8)");
                    std::process::exit(2);
                }
            },
        }
    }
    if ns.is_empty() {
        ns = vec![6, 8, 10, 12];
    }
    println!(
        "sphere a_p = {:.1} um, tube R_c = {:.1} um, cap gap {:.1} um, {} viscous times, mean over the last {:.0} %",
        set.sphere_radius_m * 1e6,
        set.tube_radius_m * 1e6,
        set.cap_gap_m * 1e6,
        set.duration_viscous_times,
        100.0 * set.averaging_fraction
    );
    println!(
        "| across | fluid | walls | sphere | a (um) | k | steps | terminal (um/s) | reference (um/s) | error | drift | max drho | escaped | wall (s) |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for n in ns {
        let start = Instant::now();
        let run = match set.run(n, None, |_, _| {}) {
            Ok(r) => r,
            Err(e) => {
                println!("| {n} | failed: {e} |");
                continue;
            }
        };
        let wall = start.elapsed().as_secs_f64();
        let l = &run.lattice;
        println!(
            "| {n} | {} | {} | {} | {:.3} | {:.4} | {} | {:.2} | {:.2} | {:+.2} % | {:+.2} % | {:.2e} | {} | {:.1} |",
            run.n_fluid,
            run.n_tube_walls,
            run.n_sphere,
            l.sphere_radius_m * 1e6,
            l.sphere_radius_m / set.tube_radius_m,
            run.steps,
            run.terminal_m_s * 1e6,
            l.reference_m_s * 1e6,
            100.0 * run.relative_error,
            100.0 * run.drift,
            run.max_density_error,
            run.escaped,
            wall
        );
        println!(
            "    dx = {:.3} um, c0 = {:.3} m/s, Re = {:.2e}, tube section radius {:.3} um (nominal {:.1}), off-axis {:.2e} m, torque {:.2e} N m, weight {:.3e} N",
            l.dx_m * 1e6,
            l.c0_m_s,
            run.reynolds,
            l.tube_section_radius_m * 1e6,
            set.tube_radius_m * 1e6,
            run.max_off_axis_m,
            run.max_torque_nm,
            l.submerged_weight_n
        );
        if series {
            for s in run.series.iter().step_by(50) {
                println!(
                    "    t = {:.4e} s ({:.3} R^2/nu): {:.3} um/s ({:.4} of reference)",
                    s.t_s,
                    s.t_s / l.t_end_s * set.duration_viscous_times,
                    s.speed_m_s * 1e6,
                    s.speed_m_s / s.reference_m_s
                );
            }
        }
    }
}
