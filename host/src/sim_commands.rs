//! `vestib simulate`, `vestib replay` and `vestib convergence`: scenes and recordings
//! through the canal simulator.

use crate::cli::{ConvergenceArgs, ReplayArgs, SimulateArgs};
use crate::commands::{read, CmdResult};
use crate::motion::{self as head, CalibrationOverrides, Method, MotionConfig, MotionRun};
use crate::plot;
use crate::recording::Recording;
use crate::sim_output;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use vestib_firmware::motion::{MahonyParams, PendulumParams, TiltParams};
use vestib_firmware::ImuSample;
use vestib_sim::cupula::exact;
use vestib_sim::geometry::CanalDimensions;
use vestib_sim::integrate::IntegratorKind;
use vestib_sim::motion::estimated::{self, RateSource};
use vestib_sim::motion::profiles::Profile;
use vestib_sim::motion::{HeadMotion, MotionSpec, SampledMotion};
use vestib_sim::scene::{Scene, SceneFile, SceneMotion};
use vestib_sim::simulation::{simulate as run_sim, SimOutput, SimulationSetup};
use vestib_sim::summary::{summarize, Summary};

fn default_dir(input: &Path, suffix: &str) -> PathBuf {
    let stem = input.file_stem().and_then(|s| s.to_str()).unwrap_or("run");
    PathBuf::from(format!("{stem}{suffix}"))
}

fn report(out: &SimOutput, summary: &Summary, title: &str, dir: &Path, json: bool) -> CmdResult {
    sim_output::write_all(dir, title, out, summary, CanalDimensions::default())?;
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(summary).map_err(|e| e.to_string())?
        );
    } else {
        print!("{}", sim_output::describe(summary));
        println!(
            "outputs in {}/ (canals.csv, events.csv, summary.json, cupula.png{})",
            dir.display(),
            if out.otoconia.is_empty() {
                ""
            } else {
                ", otoconia.csv, otoconia.png"
            }
        );
    }
    Ok(())
}

pub fn simulate(a: &SimulateArgs) -> CmdResult {
    let mut scene = match SceneFile::from_file(&a.scene).map_err(|e| e.to_string())? {
        SceneFile::Sph(s) => {
            return crate::sph_commands::run(&s, a.out.as_deref(), a.json, a.vtk_every)
        }
        SceneFile::Modal(m) => return crate::modal_commands::run(&m, a.out.as_deref(), a.json),
        SceneFile::Canal(scene) => scene,
    };
    if let Some(dt) = a.dt_s {
        scene.dt_s = dt;
    }
    if let Some(k) = a.integrator {
        scene.integrator = k;
    }
    let motion: Box<dyn HeadMotion> = match &scene.motion {
        SceneMotion::Spec(_) => scene.build_motion().map_err(|e| e.to_string())?,
        SceneMotion::Recording(r) => {
            let rec = read(&r.path, &Default::default())?;
            let method = match r.method.as_deref() {
                None | Some("auto") => Method::Auto,
                Some("tilt") => Method::Tilt,
                Some("fusion") => Method::Fusion,
                Some("pendulum") => Method::Pendulum,
                Some(m) => {
                    return Err(format!(
                        "{}: [motion] method = \"{m}\": use auto, tilt, fusion or pendulum",
                        scene.source.display()
                    ))
                }
            };
            let overrides = CalibrationOverrides {
                placement: r.placement.clone(),
                ..Default::default()
            };
            Box::new(recording_motion(&rec, method, &overrides, None)?.0)
        }
    };
    let setup = scene.setup(motion.as_ref());
    let out =
        run_sim(&setup, motion.as_ref()).map_err(|e| format!("{}: {e}", scene.source.display()))?;
    let summary = summarize(&out, scene.threshold_pl);
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| default_dir(&a.scene, "-out"));
    if !a.json {
        println!("{}: {}", scene.name, motion.describe());
    }
    report(&out, &summary, &scene.name, &dir, a.json)
}

/// The head motion of a recording, through the firmware pipeline: calibration, the
/// head-motion estimator, then [`estimated::sampled_motion`] (orientation from the
/// estimator, angular velocity from the bias-corrected gyroscope for fusion or else
/// from the change of orientation, specific force from the calibrated accelerometer).
pub fn recording_motion(
    rec: &Recording,
    method: Method,
    overrides: &CalibrationOverrides,
    lowpass_hz: Option<f32>,
) -> Result<(SampledMotion, MotionRun), String> {
    let calibration = head::calibration_for(rec, overrides).map_err(|e| e.to_string())?;
    let pivot = rec.meta.pivot_radius_m.unwrap_or(0.2) as f32;
    let cfg = MotionConfig {
        method,
        calibration,
        lowpass_hz,
        tilt: TiltParams::default(),
        pendulum: PendulumParams {
            sensor_radius_m: pivot,
            ..Default::default()
        },
        mahony: MahonyParams::default(),
    };
    let run = head::run_motion(rec, &cfg).map_err(|e| e.to_string())?;
    let samples: Vec<ImuSample> = (0..run.estimates.len())
        .map(|i| {
            cfg.calibration.apply(
                rec.t_s[i],
                rec.acc[i].map(|v| v as f32),
                rec.gyro.as_ref().map(|g| g[i].map(|v| v as f32)),
            )
        })
        .collect();
    let rates = if run.method == Method::Fusion {
        RateSource::GyroMinusBias
    } else {
        RateSource::OrientationChange
    };
    let name = format!("{} ({})", rec.source.display(), run.method.name());
    let motion = estimated::sampled_motion(&name, &run.estimates, &samples, rates)
        .map_err(|e| e.to_string())?;
    Ok((motion, run))
}

pub fn replay(a: &ReplayArgs) -> CmdResult {
    let rec = read(&a.file, &a.input)?;
    let overrides =
        crate::commands::overrides(&a.input, a.acc_offset, a.acc_sensitivity, &a.placement);
    let (motion, run) = recording_motion(&rec, a.method, &overrides, None)?;
    let (setup, threshold, title) = match &a.scene {
        Some(p) => {
            let scene = Scene::from_file(p).map_err(|e| e.to_string())?;
            let mut setup = scene.setup(&motion);
            setup.duration_s = motion.duration_s();
            (setup, scene.threshold_pl, scene.name.clone())
        }
        None => {
            // Both labyrinths, lumped cupulae, no otoconia; the recording's own rate.
            let step = crate::recording::median_step_s(&rec.t_s)
                .unwrap_or(0.005)
                .clamp(1e-4, 0.01);
            let setup = SimulationSetup {
                canals: vestib_sim::geometry::CanalId::ALL.to_vec(),
                cupula: Default::default(),
                dims: CanalDimensions::default(),
                fluid: Default::default(),
                otoconia: Vec::new(),
                integrator: IntegratorKind::default(),
                dt_s: step,
                duration_s: motion.duration_s(),
                output_every_s: step.max(0.01),
            };
            (setup, 30.0, "replay".to_string())
        }
    };
    let out = run_sim(&setup, &motion).map_err(|e| format!("{}: {e}", a.file.display()))?;
    let summary = summarize(&out, threshold);
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| default_dir(&a.file, "-replay"));
    let hs = head::summarize(&rec, &run);
    if !a.json {
        println!(
            "{} -> head motion by {} ({} samples, {:.1} s)",
            a.file.display(),
            run.method.name(),
            hs.samples,
            hs.duration_s
        );
        println!(
            "head: pitch {:.0} .. {:.0} deg, roll {:.0} .. {:.0} deg, peak {:.0} deg/s",
            hs.pitch_range_deg.0,
            hs.pitch_range_deg.1,
            hs.roll_range_deg.0,
            hs.roll_range_deg.1,
            hs.peak_angular_velocity_dps
        );
    }
    report(&out, &summary, &title, &dir, a.json)
}

pub fn convergence(a: &ConvergenceArgs) -> CmdResult {
    let scene = match SceneFile::from_file(&a.scene).map_err(|e| e.to_string())? {
        // An SPH scene: error against run time over its particle resolutions.
        SceneFile::Sph(s) => return crate::sph_commands::convergence(&s, a.out.as_deref()),
        // A free-vibration scene: error against run time over its meshes, per method.
        SceneFile::Modal(m) => return crate::modal_commands::run(&m, a.out.as_deref(), false),
        SceneFile::Canal(scene) => scene,
    };
    if a.vary != "dt" {
        return Err(format!(
            "--vary {}: only `dt` can be varied for lumped scenes",
            a.vary
        ));
    }
    let motion = scene.build_motion().map_err(|e| e.to_string())?;
    let base = scene.setup(motion.as_ref());
    let integrators: Vec<IntegratorKind> = match &a.integrator {
        Some(k) => vec![*k],
        None => IntegratorKind::ALL.to_vec(),
    };
    let levels = a.levels.clamp(2, 12);
    let dts: Vec<f64> = (0..levels)
        .map(|k| a.dt_max_s.unwrap_or(base.dt_s * 8.0) / 2f64.powi(k as i32))
        .collect();
    let out_every = dts[0];
    let analytic = analytic_reference(&scene, &base);
    let reference: Vec<Vec<f64>> = match &analytic {
        Some(f) => {
            let n = (base.duration_s / out_every).round() as usize;
            base.canals
                .iter()
                .map(|&c| (0..=n).map(|i| f(c, i as f64 * out_every)).collect())
                .collect()
        }
        None => {
            let mut fine = base.clone();
            fine.dt_s = dts[levels - 1] / 8.0;
            fine.output_every_s = out_every;
            fine.integrator = IntegratorKind::Exponential;
            let r = run_sim(&fine, motion.as_ref()).map_err(|e| e.to_string())?;
            r.canals.iter().map(|c| c.volume_m3.clone()).collect()
        }
    };
    let scale = reference
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(1e-30);
    let which = if analytic.is_some() {
        "the closed-form solution"
    } else {
        "a run with dt/8 of the finest (exponential)"
    };
    println!("{}: error against {which}; max |V - V_ref| / max |V_ref| over all canals and outputs every {out_every} s", scene.name);
    println!(
        "{:<12} {:>10} {:>12} {:>12} {:>8}",
        "integrator", "dt_s", "rel_error", "wall_ms", "order"
    );
    let mut rows = Vec::new();
    for k in &integrators {
        let mut prev: Option<f64> = None;
        for &dt in &dts {
            let mut s = base.clone();
            s.dt_s = dt;
            s.integrator = *k;
            s.output_every_s = out_every;
            let t0 = std::time::Instant::now();
            let res = run_sim(&s, motion.as_ref());
            let wall = t0.elapsed().as_secs_f64();
            let (err, note) = match res {
                Ok(r) => {
                    let e = r
                        .canals
                        .iter()
                        .zip(&reference)
                        .flat_map(|(c, rf)| c.volume_m3.iter().zip(rf).map(|(v, w)| (v - w).abs()))
                        .fold(0.0f64, f64::max)
                        / scale;
                    (e, String::new())
                }
                Err(e) => (f64::NAN, format!("  {e}")),
            };
            let order = match prev {
                Some(p) if err.is_finite() && err > 0.0 && p > 0.0 => {
                    format!("{:.2}", (p / err).log2())
                }
                _ => "-".into(),
            };
            println!(
                "{:<12} {:>10.3e} {:>12.3e} {:>12.3} {:>8}{note}",
                k.name(),
                dt,
                err,
                wall * 1e3,
                order
            );
            rows.push((k.name(), dt, err, wall));
            prev = Some(err).filter(|e| e.is_finite());
        }
    }
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| default_dir(&a.scene, "-convergence"));
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut csv = String::from("integrator,dt_s,rel_error,wall_s\n");
    for (k, dt, e, w) in &rows {
        csv += &format!("{k},{dt},{e},{w}\n");
    }
    std::fs::write(dir.join("convergence.csv"), csv).map_err(|e| e.to_string())?;
    plot_work_precision(&dir.join("convergence.png"), &scene.name, &rows)?;
    println!(
        "wrote {}/convergence.csv and convergence.png",
        dir.display()
    );
    Ok(())
}

type Reference = Box<dyn Fn(vestib_sim::geometry::CanalId, f64) -> f64>;

/// The closed form, where one exists: a velocity step or ramp or sinusoid about a fixed
/// head axis, no otoconia.
fn analytic_reference(scene: &Scene, setup: &SimulationSetup) -> Option<Reference> {
    if !setup.otoconia.is_empty() {
        return None;
    }
    let SceneMotion::Spec(MotionSpec::Profile(p)) = &scene.motion else {
        return None;
    };
    let cup = setup.cupula;
    let axis = p.axis;
    let proj = move |c: vestib_sim::geometry::CanalId| axis.dot(&c.arc_normal());
    match p.profile {
        Profile::Step(s) if s.rise_s > 0.0 => {
            let (w, start, rise) = (s.rate_deg_s.to_radians(), s.start_s, s.rise_s);
            Some(Box::new(move |c, t| {
                if t <= start {
                    0.0
                } else {
                    exact::velocity_ramp(&cup, w * proj(c), rise, t - start)[0]
                }
            }))
        }
        Profile::Sinusoid(s) if s.phase_deg == 0.0 => {
            let (w, f) = (s.amplitude_deg_s.to_radians(), s.frequency_hz);
            Some(Box::new(move |c, t| {
                exact::sinusoidal_velocity(&cup, w * proj(c), f, t)[0]
            }))
        }
        _ => None,
    }
}

fn plot_work_precision(
    path: &Path,
    title: &str,
    rows: &[(&'static str, f64, f64, f64)],
) -> CmdResult {
    plot::register_font();
    let ok: Vec<_> = rows
        .iter()
        .filter(|r| r.2.is_finite() && r.2 > 0.0 && r.3 > 0.0)
        .collect();
    if ok.is_empty() {
        return Ok(());
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for r in &ok {
        x0 = x0.min(r.3);
        x1 = x1.max(r.3);
        y0 = y0.min(r.2);
        y1 = y1.max(r.2);
    }
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    let err = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{title}: work-precision"), ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (x0 * 0.7..x1 * 1.4).log_scale(),
            (y0 * 0.5..y1 * 2.0).log_scale(),
        )
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("wall time (s)")
        .y_desc("relative error")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    for (i, name) in ["exponential", "tr-bdf2", "rk4"].iter().enumerate() {
        let pts: Vec<(f64, f64)> = ok
            .iter()
            .filter(|r| r.0 == *name)
            .map(|r| (r.3, r.2))
            .collect();
        if pts.is_empty() {
            continue;
        }
        let col = [plot::BLUE_, plot::ORANGE_, plot::GREEN_][i];
        chart
            .draw_series(LineSeries::new(pts.clone(), col.stroke_width(2)))
            .map_err(err)?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
        chart
            .draw_series(pts.iter().map(|p| Circle::new(*p, 4, col.filled())))
            .map_err(err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}
