//! `vestib simulate` / `vestib convergence` of an SPH scene (a TOML file with an `[sph]`
//! table): endolymph by weakly compressible SPH ([`vestib_sim::sph`]) on a case with an
//! analytic solution, the run's error against it over time, and the outputs users
//! expect: CSV and PNG of the measured quantity against the analytic one, the velocity
//! profile, particle fields as VTK (`--vtk-every N`), run statistics and `--json`.
//!
//! The scene format and the cases are `vestib_sim::scene::sph` and
//! `vestib_sim::sph::cases`.

use crate::commands::CmdResult;
use crate::plot::{plot_panels, plot_scatter, Panel, ScatterPanel, Series, BLUE_, ORANGE_};
use crate::table::TextTable;
use crate::vtk::{CellKind, Grid};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::Instant;
use vestib_sim::scene::{SphScene, SphSpec};
use vestib_sim::sph::canal::{lumped_response, section_discharge, SealingCupula};
use vestib_sim::sph::cases::Case;
use vestib_sim::sph::torus::{reduced_discharge, rotating_frame, Torus};
use vestib_sim::sph::Sph;

/// One run's results.
#[derive(Clone, Debug, serde::Serialize)]
struct RunResult {
    particles_across: usize,
    fluid_particles: usize,
    wall_particles: usize,
    steps: usize,
    wall_s: f64,
    particle_updates_per_s: f64,
    /// Poiseuille: relative L2 velocity error at the end; torus: largest discharge error
    /// over the samples relative to |Q(0)|.
    error: f64,
    max_density_error: f64,
    max_particles_outside: usize,
    /// `(t, measured, analytic)`: centreline velocity (m/s) or discharge (m^3/s).
    series: Vec<(f64, f64, f64)>,
    /// `(position, measured, analytic)` across the channel or the section S1 at the end.
    profile: Vec<(f64, f64, f64)>,
    /// Particle snapshots written.
    vtk_files: usize,
    /// Run time of the reduced model on the same samples, s (profile cases).
    reduced_wall_s: Option<f64>,
    /// Canal: `(t, V SPH, V reduced)`, the cupula's volume displacement, m^3.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    cupula: Vec<(f64, f64, f64)>,
    /// Canal: largest difference of the cupula's volume displacement from the reduced
    /// model's, over its largest |V|.
    #[serde(skip_serializing_if = "Option::is_none")]
    cupula_error: Option<f64>,
    /// Canal: spacing, m, and sound speed, m/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    dx_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    c0_m_s: Option<f64>,
    /// Otoconium settling: the sphere's terminal speed against the reference.
    #[serde(skip_serializing_if = "Option::is_none")]
    settling: Option<SettlingSummary>,
}

/// The settling sphere's result.
#[derive(Clone, Debug, serde::Serialize)]
struct SettlingSummary {
    /// Terminal speed: the time-weighted mean over the run's last quarter, m/s.
    terminal_m_s: f64,
    /// Wall-corrected Stokes speed of the volume-equivalent sphere, m/s.
    reference_m_s: f64,
    /// `terminal / reference - 1`.
    signed_error: f64,
    /// Volume-equivalent radius of the sphere's particles, m.
    sphere_radius_m: f64,
    /// Bohlin's wall factor `lambda_w(a / R_c)`.
    wall_factor: f64,
    /// Relative change of the mean from the quarter before the last.
    drift: f64,
    /// `v a / nu`.
    reynolds: f64,
    sphere_particles: usize,
}

/// Fluid and wall particles as a `.vtu` point cloud: velocity, density, pressure (the
/// walls' extrapolated one), and a `wall` flag (ParaView: Point Gaussian representation).
fn particles_vtu<const D: usize>(path: &Path, sph: &Sph<D>) -> Result<(), String> {
    let pad =
        |x: &[f64; D]| -> [f64; 3] { std::array::from_fn(|k| if k < D { x[k] } else { 0.0 }) };
    let mut g = Grid::default();
    let (mut vel, mut rho, mut p, mut kind) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (i, x) in sph.x.iter().enumerate() {
        g.points.push(pad(x));
        vel.push(pad(&sph.v[i]));
        rho.push(sph.rho[i]);
        p.push(sph.pressure(i));
        kind.push(0.0);
    }
    for (w, x) in sph.wall_x.iter().enumerate() {
        g.points.push(pad(x));
        vel.push(pad(&sph.wall_v[w]));
        rho.push(sph.params.rho0_kg_m3);
        p.push(sph.wall_pressure(w));
        kind.push(1.0);
    }
    g.cells = (0..g.points.len())
        .map(|i| (CellKind::Vertex, vec![i]))
        .collect();
    g.point_vectors = vec![("velocity".into(), vel)];
    g.point_scalars = vec![
        ("density".into(), rho),
        ("pressure".into(), p),
        ("wall".into(), kind),
    ];
    g.write(path)
}

/// Writes particles every `every` steps from inside a run's callback, keeping the first
/// error.
struct VtkWriter<'a> {
    every: usize,
    dir: &'a Path,
    count: usize,
    error: Option<String>,
}

impl VtkWriter<'_> {
    fn maybe<const D: usize>(&mut self, sph: &Sph<D>) {
        if self.every == 0 || sph.stats.steps % self.every != 0 || self.error.is_some() {
            return;
        }
        let path = self
            .dir
            .join(format!("particles-{:06}.vtu", sph.stats.steps));
        match particles_vtu(&path, sph) {
            Ok(()) => self.count += 1,
            Err(e) => self.error = Some(e),
        }
    }

    fn finish(self) -> Result<usize, String> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.count),
        }
    }
}

impl RunResult {
    /// The counters of a finished run with its error, series and profile.
    #[allow(clippy::too_many_arguments)]
    fn of<const D: usize>(
        sph: &Sph<D>,
        n: usize,
        wall_s: f64,
        error: f64,
        outside: usize,
        series: Vec<(f64, f64, f64)>,
        profile: Vec<(f64, f64, f64)>,
        reduced_wall_s: Option<f64>,
    ) -> Self {
        RunResult {
            particles_across: n,
            fluid_particles: sph.n_fluid(),
            wall_particles: sph.wall_x.len(),
            steps: sph.stats.steps,
            wall_s,
            particle_updates_per_s: (sph.n_fluid() * sph.stats.steps) as f64 / wall_s,
            error,
            max_density_error: sph.stats.max_density_error,
            max_particles_outside: outside,
            series,
            profile,
            vtk_files: 0,
            reduced_wall_s,
            cupula: Vec::new(),
            cupula_error: None,
            dx_m: Some(sph.params.dx_m),
            c0_m_s: Some(sph.params.c0_m_s),
            settling: None,
        }
    }
}

/// Axial velocity across the section at azimuth 0 (`side = 1`, the `x > 0` half-plane)
/// or pi (`side = -1`) in the plane `z = 0`: `(r - R, v_phi, analytic(r - R))`, sorted by
/// `r - R`.
fn section_profile(
    sph: &Sph<3>,
    major_radius_m: f64,
    side: f64,
    analytic: impl Fn(f64) -> f64,
) -> Vec<(f64, f64, f64)> {
    let dx = sph.params.dx_m;
    let mut pts: Vec<(f64, f64, f64)> = sph
        .x
        .iter()
        .zip(&sph.v)
        .filter(|(x, _)| side * x[0] > 0.0 && x[1].abs() < dx && x[2].abs() < dx)
        .map(|(x, v)| {
            let r = side * x[0] - major_radius_m;
            (r, side * v[1], analytic(r))
        })
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts
}

fn bar(len: u64, quiet: bool) -> ProgressBar {
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template("{bar:40} {percent}% simulated time, {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    if quiet {
        b.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    b
}

/// Runs one resolution; writes VTK every `vtk_every` steps into `vtk_dir`.
fn run_case(
    spec: &SphSpec,
    case: &Case,
    n: usize,
    vtk: Option<(usize, &Path)>,
    quiet: bool,
) -> Result<RunResult, String> {
    let t_end = case.t_end_s(spec);
    let samples = spec.samples.max(1);
    let pb = bar(1000, quiet);
    let mut series = Vec::new();
    let mut outside = 0usize;
    let mut writer = VtkWriter {
        every: vtk.map_or(0, |v| v.0),
        dir: vtk.map_or(Path::new("."), |v| v.1),
        count: 0,
        error: None,
    };
    let t0 = Instant::now();
    let result = match case {
        Case::Channel(c) => {
            let mut sph = c
                .sph(n, 4, spec.mach_factor)
                .map_err(|e| format!("SPH set-up: {e}"))?;
            let f = c.force_mps2;
            let body = move |_t: f64, _x: &[f64; 2], _v: &[f64; 2]| [f, 0.0];
            let d = c.width_m;
            for k in 1..=samples {
                let target = t_end * k as f64 / samples as f64;
                sph.run_until(&body, target, |s| {
                    let out = s
                        .x
                        .iter()
                        .filter(|x| x[1] < -0.5 * s.params.dx_m || x[1] > d + 0.5 * s.params.dx_m)
                        .count();
                    outside = outside.max(out);
                    writer.maybe(s);
                })
                .map_err(|e| e.to_string())?;
                // Centreline speed: particles in the middle row.
                let dx = sph.params.dx_m;
                let (mut s, mut m) = (0.0, 0usize);
                for (x, v) in sph.x.iter().zip(&sph.v) {
                    if (x[1] - 0.5 * d).abs() < dx {
                        s += v[0];
                        m += 1;
                    }
                }
                series.push((sph.t_s, s / m.max(1) as f64, c.velocity(0.5 * d, sph.t_s)));
                pb.set_position((1000.0 * target / t_end) as u64);
                pb.set_message(format!("{} steps", sph.stats.steps));
            }
            let mut rows: Vec<(f64, f64, usize)> = vec![(0.0, 0.0, 0); n];
            for (x, v) in sph.x.iter().zip(&sph.v) {
                let j = ((x[1] / d * n as f64).floor().max(0.0) as usize).min(n - 1);
                rows[j].1 += v[0];
                rows[j].2 += 1;
            }
            let profile = rows
                .iter()
                .enumerate()
                .map(|(j, r)| {
                    let y = (j as f64 + 0.5) * d / n as f64;
                    (y, r.1 / r.2.max(1) as f64, c.velocity(y, sph.t_s))
                })
                .collect();
            RunResult::of(
                &sph,
                n,
                t0.elapsed().as_secs_f64(),
                c.l2_error(&sph),
                outside,
                series,
                profile,
                None,
            )
        }
        Case::Profile { torus, profile } => {
            let profile = *profile;
            let dx = 2.0 * torus.tube_radius_m / n as f64;
            let wmax = (0..=100)
                .map(|k| profile.rate_rad_s(t_end * k as f64 / 100.0).abs())
                .fold(0.0, f64::max);
            // The fluid starts at rest in the canal; c0 from the largest wall speed.
            let c0 = spec.mach_factor * wmax * (torus.major_radius_m + torus.tube_radius_m);
            let mut sph = torus
                .filled(dx, spec.nu_m2_s, c0)
                .map_err(|e| format!("SPH set-up: {e}"))?;
            let body = move |t: f64, x: &[f64; 3], v: &[f64; 3]| {
                rotating_frame(profile.rate_rad_s(t), profile.accel_rad_s2(t), x, v)
            };
            let times: Vec<f64> = (0..=samples)
                .map(|k| t_end * k as f64 / samples as f64)
                .collect();
            let tr = Instant::now();
            let reduced = reduced_discharge(
                torus,
                spec.nu_m2_s,
                &|t| profile.accel_rad_s2(t),
                &times,
                1e-5,
            );
            let reduced_wall_s = tr.elapsed().as_secs_f64();
            let scale = reduced.iter().map(|q| q.abs()).fold(0.0, f64::max);
            let mut worst: f64 = 0.0;
            series.push((0.0, 0.0, 0.0));
            for k in 1..=samples {
                sph.run_until(&body, times[k], |s| {
                    outside = outside.max(torus.outside(s, 0.5 * dx));
                    writer.maybe(s);
                })
                .map_err(|e| e.to_string())?;
                let q = torus.discharge(&sph, 0.0);
                worst = worst.max((q - reduced[k]).abs() / scale);
                series.push((sph.t_s, q, reduced[k]));
                pb.set_position((1000.0 * times[k] / t_end) as u64);
                pb.set_message(format!("{} steps", sph.stats.steps));
            }
            // No analytic profile for the reduced model (it gives the discharge only).
            let pts = section_profile(&sph, torus.major_radius_m, 1.0, |_| f64::NAN);
            RunResult::of(
                &sph,
                n,
                t0.elapsed().as_secs_f64(),
                worst,
                outside,
                series,
                pts,
                Some(reduced_wall_s),
            )
        }
        Case::Canal {
            canal,
            profile,
            cupula,
            gauge,
        } => {
            let profile = *profile;
            let dx = canal.spacing_for(n);
            let wmax = (0..=100)
                .map(|k| profile.rate_rad_s(t_end * k as f64 / 100.0).abs())
                .fold(0.0, f64::max);
            let big_r = canal.dims.major_radius_m;
            let c0 = spec.mach_factor * wmax * (big_r + canal.dims.ampulla_radius_m);
            let mut sph = canal
                .filled(dx, spec.nu_m2_s, c0)
                .map_err(|e| format!("SPH set-up: {e}"))?;
            let rho = sph.params.rho0_kg_m3;
            let k = cupula.stiffness();
            let mut cu = SealingCupula::new(k, dx, rho);
            let times: Vec<f64> = (0..=samples)
                .map(|k| t_end * k as f64 / samples as f64)
                .collect();
            let tr = Instant::now();
            let sys = canal.lumped(rho, spec.nu_m2_s * rho, k);
            let reduced =
                lumped_response(canal, &sys, rho, &|t| profile.accel_rad_s2(t), &times, 1e-4);
            let reduced_wall_s = tr.elapsed().as_secs_f64();
            let width = 4.0 * dx;
            let q_scale = reduced.iter().map(|x| x[1].abs()).fold(0.0, f64::max);
            let v_scale = reduced.iter().map(|x| x[0].abs()).fold(0.0, f64::max);
            let (mut worst_q, mut worst_v): (f64, f64) = (0.0, 0.0);
            series.push((0.0, 0.0, 0.0));
            let mut cupula_series = vec![(0.0, 0.0, 0.0)];
            let dt0 = sph.time_step().max(1e-300);
            for k in 1..=samples {
                while sph.t_s < times[k] * (1.0 - 1e-12) {
                    let c = cu;
                    let g = *gauge;
                    let body = move |t: f64, x: &[f64; 3], v: &[f64; 3]| {
                        canal.body_force(
                            g,
                            profile.rate_rad_s(t),
                            profile.accel_rad_s2(t),
                            &c,
                            x,
                            v,
                        )
                    };
                    let dt = sph
                        .step(&body, times[k] - sph.t_s)
                        .map_err(|e| e.to_string())?;
                    if dt < 1e-12 * dt0 && sph.t_s < times[k] * (1.0 - 1e-9) {
                        return Err(vestib_sim::sph::SphError::StepCollapsed {
                            t_s: sph.t_s,
                            dt_s: dt,
                        }
                        .to_string());
                    }
                    cu.advance(&sph, dt);
                    outside = outside.max(canal.outside(&sph, 0.5 * dx));
                    writer.maybe(&sph);
                }
                // S1: opposite the cupula, in the duct.
                let q = section_discharge(&sph, std::f64::consts::PI, width);
                worst_q = worst_q.max((q - reduced[k][1]).abs() / q_scale);
                worst_v = worst_v.max((cu.volume_m3 - reduced[k][0]).abs() / v_scale);
                series.push((sph.t_s, q, reduced[k][1]));
                cupula_series.push((sph.t_s, cu.volume_m3, reduced[k][0]));
                pb.set_position((1000.0 * times[k] / t_end) as u64);
                pb.set_message(format!("{} steps", sph.stats.steps));
            }
            // The reduced model's discharge as a quasi-steady Poiseuille profile in the duct.
            let a = canal.dims.duct_radius_m;
            let q_end = reduced[samples][1];
            let pts = section_profile(&sph, big_r, -1.0, |r| {
                2.0 * q_end / (std::f64::consts::PI * a * a) * (1.0 - (r / a).powi(2)).max(0.0)
            });
            let mut r = RunResult::of(
                &sph,
                n,
                t0.elapsed().as_secs_f64(),
                worst_q,
                outside,
                series,
                pts,
                Some(reduced_wall_s),
            );
            r.cupula = cupula_series;
            r.cupula_error = Some(worst_v);
            r
        }
        Case::Settling(st) => {
            let mut profile = Vec::new();
            let t_run = case.t_end_s(spec);
            let run = st
                .run(n, Some(t_run), |sph, state| {
                    writer.maybe(sph);
                    if state.t_s >= t_run * (1.0 - 1e-9) {
                        // The axial velocity across the tube at the sphere's height.
                        let dx = sph.params.dx_m;
                        let c = state.centre_m;
                        profile = sph
                            .x
                            .iter()
                            .zip(&sph.v)
                            .filter(|(x, _)| (x[2] - c[2]).abs() < dx && x[1].abs() < dx)
                            .map(|(x, v)| (x[0], v[2], f64::NAN))
                            .collect();
                        profile.sort_by(|a, b| a.0.total_cmp(&b.0));
                    }
                    pb.set_position((1000.0 * state.t_s / t_run) as u64);
                    pb.set_message(format!("{} steps", sph.stats.steps));
                })
                .map_err(|e| e.to_string())?;
            let wall_s = t0.elapsed().as_secs_f64();
            // Every step is a sample; keep about 200 rows.
            let every = (run.series.len() / 200).max(1);
            let series = run
                .series
                .iter()
                .enumerate()
                .filter(|(i, _)| i % every == 0 || *i + 1 == run.series.len())
                .map(|(_, s)| (s.t_s, s.speed_m_s, s.reference_m_s))
                .collect();
            RunResult {
                particles_across: n,
                fluid_particles: run.n_fluid,
                wall_particles: run.n_tube_walls + run.n_sphere,
                steps: run.steps,
                wall_s,
                particle_updates_per_s: (run.n_fluid * run.steps) as f64 / wall_s,
                error: run.relative_error.abs(),
                max_density_error: run.max_density_error,
                max_particles_outside: run.escaped,
                series,
                profile,
                vtk_files: 0,
                reduced_wall_s: None,
                cupula: Vec::new(),
                cupula_error: None,
                dx_m: Some(run.lattice.dx_m),
                c0_m_s: Some(run.lattice.c0_m_s),
                settling: Some(SettlingSummary {
                    terminal_m_s: run.terminal_m_s,
                    reference_m_s: run.lattice.reference_m_s,
                    signed_error: run.relative_error,
                    sphere_radius_m: run.lattice.sphere_radius_m,
                    wall_factor: run.lattice.wall_factor,
                    drift: run.drift,
                    reynolds: run.reynolds,
                    sphere_particles: run.n_sphere,
                }),
            }
        }
        Case::Torus {
            torus,
            omega_rad_s,
            inertial: true,
        } => {
            let w = *omega_rad_s;
            let dx = 2.0 * torus.tube_radius_m / n as f64;
            let (mut sph, initial) = torus
                .spin_up_inertial(dx, spec.nu_m2_s, w, spec.mach_factor)
                .map_err(|e| format!("SPH set-up: {e}"))?;
            let q0 = torus.spin_up_discharge(w, spec.nu_m2_s, 0.0).abs();
            let mut worst: f64 = 0.0;
            // Positions and velocities relative to the turning tube, in its own frame.
            let in_tube = |s: &Sph<3>, i: usize| -> ([f64; 3], [f64; 3]) {
                let (sn, cs) = (-w * s.t_s).sin_cos();
                let (x, v) = (s.x[i], s.v[i]);
                let rel = [v[0] + w * x[1], v[1] - w * x[0], v[2]];
                (
                    [cs * x[0] - sn * x[1], sn * x[0] + cs * x[1], x[2]],
                    [cs * rel[0] - sn * rel[1], sn * rel[0] + cs * rel[1], rel[2]],
                )
            };
            let leaks = |s: &Sph<3>| {
                (0..s.n_fluid())
                    .filter(|&i| {
                        torus.tube_distance(&in_tube(s, i).0) > torus.tube_radius_m + 0.5 * dx
                    })
                    .count()
            };
            let mut theta = 0.0;
            series.push((
                0.0,
                torus.relative_mean_discharge(&sph, w),
                torus.spin_up_discharge(w, spec.nu_m2_s, 0.0),
            ));
            for k in 1..=samples {
                let target = t_end * k as f64 / samples as f64;
                Torus::run_inertial(&mut sph, &initial, &|_| w, &mut theta, target, |s| {
                    outside = outside.max(leaks(s));
                    writer.maybe(s);
                })
                .map_err(|e| e.to_string())?;
                let q = torus.relative_mean_discharge(&sph, w);
                let qa = torus.spin_up_discharge(w, spec.nu_m2_s, sph.t_s);
                worst = worst.max((q - qa).abs() / q0);
                series.push((sph.t_s, q, qa));
                pb.set_position((1000.0 * target / t_end) as u64);
                pb.set_message(format!("{} steps", sph.stats.steps));
            }
            let t_end_run = sph.t_s;
            let mut pts: Vec<(f64, f64, f64)> = (0..sph.n_fluid())
                .map(|i| in_tube(&sph, i))
                .filter(|(x, _)| x[0] > 0.0 && x[1].abs() < dx && x[2].abs() < dx)
                .map(|(x, v)| {
                    let r = x[0] - torus.major_radius_m;
                    (
                        r,
                        v[1],
                        torus.spin_up_velocity(w, spec.nu_m2_s, r.abs(), t_end_run),
                    )
                })
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            RunResult::of(
                &sph,
                n,
                t0.elapsed().as_secs_f64(),
                worst,
                outside,
                series,
                pts,
                None,
            )
        }
        Case::Torus {
            torus, omega_rad_s, ..
        } => {
            let w = *omega_rad_s;
            let dx = 2.0 * torus.tube_radius_m / n as f64;
            let mut sph = torus
                .spin_up(dx, spec.nu_m2_s, w, spec.mach_factor)
                .map_err(|e| format!("SPH set-up: {e}"))?;
            let body = move |_t: f64, x: &[f64; 3], v: &[f64; 3]| rotating_frame(w, 0.0, x, v);
            let q0 = torus.spin_up_discharge(w, spec.nu_m2_s, 0.0).abs();
            let mut worst: f64 = 0.0;
            let discharge = |s: &Sph<3>| torus.mean_discharge(s);
            series.push((
                0.0,
                discharge(&sph),
                torus.spin_up_discharge(w, spec.nu_m2_s, 0.0),
            ));
            for k in 1..=samples {
                let target = t_end * k as f64 / samples as f64;
                sph.run_until(&body, target, |s| {
                    outside = outside.max(torus.outside(s, 0.5 * dx));
                    writer.maybe(s);
                })
                .map_err(|e| e.to_string())?;
                let q = discharge(&sph);
                let qa = torus.spin_up_discharge(w, spec.nu_m2_s, sph.t_s);
                worst = worst.max((q - qa).abs() / q0);
                series.push((sph.t_s, q, qa));
                pb.set_position((1000.0 * target / t_end) as u64);
                pb.set_message(format!("{} steps", sph.stats.steps));
            }
            let t_end_run = sph.t_s;
            let pts = section_profile(&sph, torus.major_radius_m, 1.0, |r| {
                torus.spin_up_velocity(w, spec.nu_m2_s, r.abs(), t_end_run)
            });
            RunResult::of(
                &sph,
                n,
                t0.elapsed().as_secs_f64(),
                worst,
                outside,
                series,
                pts,
                None,
            )
        }
    };
    pb.finish_and_clear();
    let mut result = result;
    result.vtk_files = writer.finish()?;
    Ok(result)
}

fn write_outputs(
    dir: &Path,
    title: &str,
    case: &Case,
    r: &RunResult,
) -> Result<Vec<String>, String> {
    let (what, unit, scale, pos) = match case {
        Case::Channel(_) => ("centreline velocity", "mm/s", 1e3, "y (mm)"),
        Case::Torus { .. } | Case::Profile { .. } => ("discharge", "nl/s", 1e12, "r - R (mm)"),
        Case::Canal { .. } => ("discharge at S1", "nl/s", 1e12, "r - R at S1 (mm)"),
        Case::Settling(_) => ("settling speed", "um/s", 1e6, "x across the tube (mm)"),
    };
    let mut t = TextTable::new(
        title,
        &[
            "t (s)",
            &format!("SPH ({unit})"),
            &format!("analytic ({unit})"),
        ],
    );
    for &(ts, m, a) in &r.series {
        t.row(vec![
            format!("{ts:.6}"),
            format!("{:.6e}", m * scale),
            format!("{:.6e}", a * scale),
        ]);
    }
    let name = match case {
        Case::Channel(_) => "centreline",
        Case::Torus { .. } | Case::Profile { .. } | Case::Canal { .. } => "discharge",
        Case::Settling(_) => "settling",
    };
    t.write_csv(&dir.join(format!("{name}.csv")))?;
    let ts: Vec<f64> = r.series.iter().map(|s| s.0).collect();
    let m: Vec<f64> = r.series.iter().map(|s| s.1 * scale).collect();
    let a: Vec<f64> = r.series.iter().map(|s| s.2 * scale).collect();
    let label = format!("{what} ({unit})");
    plot_panels(
        &dir.join(format!("{name}.png")),
        title,
        &[Panel {
            y_label: &label,
            series: vec![
                Series {
                    label: "SPH",
                    t_s: &ts,
                    y: &m,
                    color: BLUE_,
                },
                Series {
                    label: "analytic",
                    t_s: &ts,
                    y: &a,
                    color: ORANGE_,
                },
            ],
        }],
    )?;
    let mut p = TextTable::new(
        "velocity profile at the end",
        &[pos, "SPH (mm/s)", "analytic (mm/s)"],
    );
    for &(x, m, a) in &r.profile {
        p.row(vec![
            format!("{:.6}", x * 1e3),
            format!("{:.6e}", m * 1e3),
            format!("{:.6e}", a * 1e3),
        ]);
    }
    p.write_csv(&dir.join("profile.csv"))?;
    let sph_pts: Vec<(f64, f64)> = r.profile.iter().map(|q| (q.0 * 1e3, q.1 * 1e3)).collect();
    let ana_pts: Vec<(f64, f64)> = r.profile.iter().map(|q| (q.0 * 1e3, q.2 * 1e3)).collect();
    plot_scatter(
        &dir.join("profile.png"),
        &format!("{title}: velocity profile at the end"),
        &[
            ScatterPanel {
                title: "SPH",
                x_label: pos,
                y_label: "velocity (mm/s)",
                points: &sph_pts,
            },
            ScatterPanel {
                title: "analytic",
                x_label: pos,
                y_label: "velocity (mm/s)",
                points: &ana_pts,
            },
        ],
    )?;
    let mut files = vec![
        format!("{name}.csv"),
        format!("{name}.png"),
        "profile.csv".into(),
        "profile.png".into(),
    ];
    if !r.cupula.is_empty() {
        let mut c = TextTable::new(
            "cupula volume displacement",
            &[
                "t (s)",
                "SPH (pl)",
                "reduced (pl)",
                "SPH pressure jump (Pa)",
            ],
        );
        let k = match case {
            Case::Canal { cupula, .. } => cupula.stiffness(),
            _ => f64::NAN,
        };
        for &(ts, m, a) in &r.cupula {
            c.row(vec![
                format!("{ts:.6}"),
                format!("{:.6e}", m * 1e15),
                format!("{:.6e}", a * 1e15),
                format!("{:.6e}", k * m),
            ]);
        }
        c.write_csv(&dir.join("cupula.csv"))?;
        let ts: Vec<f64> = r.cupula.iter().map(|s| s.0).collect();
        let m: Vec<f64> = r.cupula.iter().map(|s| s.1 * 1e15).collect();
        let a: Vec<f64> = r.cupula.iter().map(|s| s.2 * 1e15).collect();
        plot_panels(
            &dir.join("cupula.png"),
            &format!("{title}: cupula volume displacement"),
            &[Panel {
                y_label: "cupula volume (pl)",
                series: vec![
                    Series {
                        label: "SPH",
                        t_s: &ts,
                        y: &m,
                        color: BLUE_,
                    },
                    Series {
                        label: "reduced (lumped)",
                        t_s: &ts,
                        y: &a,
                        color: ORANGE_,
                    },
                ],
            }],
        )?;
        files.push("cupula.csv".into());
        files.push("cupula.png".into());
    }
    Ok(files)
}

/// The resolution a scene asks for: fluid particles (profile-canal) or particles across.
/// `vestib simulate` of an SPH scene.
pub fn run(
    scene: &SphScene,
    out: Option<&Path>,
    json: bool,
    vtk_every: Option<usize>,
) -> CmdResult {
    let case = &scene.case;
    let dir: PathBuf = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(format!("{}-out", scene.head.name)));
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
    let r = run_case(
        &scene.spec,
        case,
        scene.spec.resolution(),
        vtk_every.map(|n| (n, dir.as_path())),
        json,
    )?;
    let files = write_outputs(&dir, &scene.head.description, case, &r)?;
    let metric = match case {
        Case::Channel(_) => "relative L2 velocity error at the end",
        Case::Torus { .. } => "largest discharge error / |Q(0)|",
        Case::Profile { .. } | Case::Canal { .. } => {
            "largest difference of the S1 discharge from the reduced model / its largest |Q|"
        }
        Case::Settling(_) => {
            "|terminal settling speed / wall-corrected Stokes speed - 1| (fluid particles \
             outside: escaped the tube or inside the sphere)"
        }
    };
    let summary = serde_json::json!({
        "scene": scene.head.name,
        "case": scene.spec.case,
        "run": r,
        "error_metric": metric,
        "files": files,
    });
    std::fs::write(
        dir.join("summary.json"),
        serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?,
    )
    .map_err(|e| format!("{}: {e}", dir.display()))?;
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?
        );
    } else {
        println!("{}", scene.head.description);
        println!(
            "{} fluid + {} wall particles, {} steps in {:.2} s ({:.3e} particle-updates/s)",
            r.fluid_particles, r.wall_particles, r.steps, r.wall_s, r.particle_updates_per_s
        );
        println!(
            "{metric}: {:.3} %; largest density error {:.3} %; particles outside the fluid domain: {}",
            100.0 * r.error,
            100.0 * r.max_density_error,
            r.max_particles_outside
        );
        if let Some(e) = r.cupula_error {
            let last = r.cupula.last().copied().unwrap_or_default();
            println!(
                "cupula volume at the end: SPH {:.3} pl, reduced {:.3} pl; largest difference \
                 {:.2} % of the reduced model's largest (vestib_sim::sph::canal explains \
                 what limits it: the duct's resolution, and in the slab gauge the sound \
                 speed)",
                last.1 * 1e15,
                last.2 * 1e15,
                100.0 * e
            );
        }
        if let Some(st) = &r.settling {
            println!(
                "terminal speed {:.2} um/s, wall-corrected Stokes {:.2} um/s (a = {:.2} um \
                 volume-equivalent, lambda_w = {:.3}, {} sphere particles); Re = {:.2e}, \
                 drift of the mean {:.2} %",
                st.terminal_m_s * 1e6,
                st.reference_m_s * 1e6,
                st.sphere_radius_m * 1e6,
                st.wall_factor,
                st.sphere_particles,
                st.reynolds,
                100.0 * st.drift
            );
        }
        if let Some(w) = r.reduced_wall_s {
            println!("run time: SPH {:.2} s, reduced model {:.4} s", r.wall_s, w);
        }
        println!(
            "wrote {} in {}{}",
            files.join(", "),
            dir.display(),
            if vtk_every.is_some() {
                " and particles-*.vtu (ParaView: Point Gaussian)"
            } else {
                ""
            }
        );
    }
    Ok(())
}

/// `vestib convergence` of an SPH scene: error against run time over its resolutions.
pub fn convergence(scene: &SphScene, out: Option<&Path>) -> CmdResult {
    let case = &scene.case;
    let levels = if scene.spec.levels.is_empty() {
        vec![scene.spec.resolution()]
    } else {
        scene.spec.levels.clone()
    };
    let mut t = TextTable::new(
        &format!("{}: error against run time", scene.head.description),
        &[
            if matches!(case, Case::Canal { .. }) {
                "Fluid particles (target)"
            } else {
                "Particles across"
            },
            "Fluid particles",
            "Steps",
            "Error",
            "Observed order",
            "Cupula error",
            "Wall (s)",
            "Reduced model (s)",
            "Particle-updates/s",
        ],
    );
    let mut prev: Option<(usize, f64)> = None;
    for &n in &levels {
        let r = run_case(&scene.spec, case, n, None, false)?;
        // Canal levels are particle counts: the spacing goes as N^(-1/3).
        let per_spacing = if matches!(case, Case::Canal { .. }) {
            1.0 / 3.0
        } else {
            1.0
        };
        let order = prev
            .filter(|(np, ep)| *np < n && *ep > 0.0 && r.error > 0.0)
            .map_or(String::new(), |(np, ep)| {
                format!(
                    "{:.2}",
                    (ep / r.error).ln() / (per_spacing * (n as f64 / np as f64).ln())
                )
            });
        prev = Some((n, r.error));
        t.row(vec![
            n.to_string(),
            r.fluid_particles.to_string(),
            r.steps.to_string(),
            format!("{:.3e}", r.error),
            order,
            r.cupula_error.map_or(String::new(), |e| format!("{e:.3e}")),
            format!("{:.3}", r.wall_s),
            r.reduced_wall_s
                .map_or(String::new(), |w| format!("{w:.4}")),
            format!("{:.3e}", r.particle_updates_per_s),
        ]);
    }
    print!("{}", t.render());
    if let Some(dir) = out {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        t.write_csv(&dir.join("convergence.csv"))?;
        println!("wrote {}/convergence.csv", dir.display());
    }
    Ok(())
}
