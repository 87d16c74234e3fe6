//! `vestib simulate`: a scene file, whichever kind it declares: the canals (cupula
//! deflection, otoconia), the cupula's free vibration (modal), or endolymph by SPH.

use super::replay::folder_for;
use super::CmdResult;
use std::path::{Path, PathBuf};
use vestib::output::plot::figure_title;
use vestib::output::{modal, sim, sph};
use vestib::replay::{run_canal_scene, CanalRun};
use vestib_sim::geometry::CanalDimensions;
use vestib_sim::integrate::IntegratorKind;
use vestib_sim::scene::{ModalScene, SceneFile, SceneMotion, SphScene};

/// What `vestib simulate` was asked.
#[derive(Clone, Debug)]
pub struct Simulate {
    /// The scene file.
    pub scene: PathBuf,
    /// Output folder; default `<scene stem>-out`.
    pub out: Option<PathBuf>,
    /// Canal scenes: the time step over the scene's, s.
    pub dt_s: Option<f64>,
    /// Canal scenes: the integrator over the scene's.
    pub integrator: Option<IntegratorKind>,
    /// Print the summary as JSON.
    pub json: bool,
    /// SPH scenes: particle snapshots every N steps.
    pub vtk_every: Option<usize>,
}

/// The scene, parsed once, to the run of its kind.
pub fn run(a: &Simulate) -> CmdResult {
    // Modal and SPH scenes write to `<name>-out` in the current directory.
    let dir = |name: &str| a.out.clone().unwrap_or_else(|| PathBuf::from(name));
    match SceneFile::from_file(&a.scene).map_err(|e| e.to_string())? {
        SceneFile::Sph(s) => sph_scene(&s, &dir(&format!("{}-out", s.head.name)), a),
        SceneFile::Modal(m) => {
            modal_scene(&m, &a.scene, &dir(&format!("{}-out", m.head.name)), a.json)
        }
        SceneFile::Canal(mut scene) => {
            if let Some(dt) = a.dt_s {
                scene.dt_s = dt;
            }
            if let Some(k) = a.integrator {
                scene.integrator = k;
            }
            let (r, motion) = run_canal_scene(&scene).map_err(|e| e.to_string())?;
            for w in &r.warnings {
                eprintln!("warning: {w}");
            }
            if !a.json {
                println!("{}: {motion}", scene.name);
            }
            // The figures name the scene file, and the recording it replays.
            let mut inputs = vec![a.scene.as_path()];
            if let SceneMotion::Recording(rec) = &scene.motion {
                inputs.push(rec.path.as_path());
            }
            report(
                &r,
                &figure_title(&inputs, &scene.name),
                &a.out
                    .clone()
                    .unwrap_or_else(|| folder_for(&a.scene, "-out")),
                a.json,
            )
        }
    }
}

/// Writes a canal run's files into `dir`, the figures under `title`, and prints its
/// summary (text or JSON).
pub fn report(r: &CanalRun, title: &str, dir: &Path, json: bool) -> CmdResult {
    sim::write_all(
        dir,
        title,
        &r.out,
        &r.summary,
        &r.eye,
        CanalDimensions::default(),
    )
    .map_err(|e| e.to_string())?;
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&r.summary).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    print!("{}", sim::describe(&r.summary));
    println!(
        "outputs in {}/ (canals.csv, eye.csv, events.csv, summary.json, cupula.png, eye.png{})",
        dir.display(),
        if r.out.otoconia.is_empty() {
            ""
        } else {
            ", otoconia.csv, otoconia.png"
        }
    );
    Ok(())
}

/// A free-vibration study: every method and mesh, the tables, the mode shapes.
/// `input` is the scene file, named in the figures' titles.
pub fn modal_scene(scene: &ModalScene, input: &Path, dir: &Path, json: bool) -> CmdResult {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
    let runs = scene.spec.methods.len() * scene.spec.levels.len();
    let progress =
        vestib::output::progress::Progress::start(&format!("modal study {}", scene.head.name));
    let mut done = 0;
    let study = vestib_sim::modal::study::run_study(&scene.spec, &mut |r| {
        done += 1;
        progress.println(&format!(
            "{} {}: {} nodes, f1 = {:.3} Hz, {:.3} s",
            r.method,
            r.mesh,
            r.nodes,
            r.frequencies_hz.first().copied().unwrap_or(f64::NAN),
            r.wall_s
        ));
        progress.set(
            done as f64 / runs.max(1) as f64,
            format!("{done}/{runs} meshes solved"),
        );
    })
    .map_err(|e| e.to_string())?;
    progress.finish();
    let tables = modal::write_study(dir, scene, input, &study).map_err(|e| e.to_string())?;
    if json {
        let v = modal::study_json(scene, &study);
        println!(
            "{}",
            serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    println!("{}", scene.head.description);
    print!("{}", tables.frequencies.render());
    println!();
    print!("{}", tables.convergence.render());
    println!();
    print!("{}", tables.cross.render());
    for n in &study.notes {
        println!("{n}");
    }
    println!(
        "wrote {0}/frequencies.csv, convergence.csv, cross_comparison.csv, modes.json, modes-*.vtu (ParaView: Warp By Vector on mode_k) and modes-*.png (mode-shape figures)",
        dir.display()
    );
    Ok(())
}

/// An SPH case at the scene's resolution: the run, its files, its summary.
fn sph_scene(scene: &SphScene, dir: &Path, a: &Simulate) -> CmdResult {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
    let mut obs = sph::RunOutputs::new(
        a.vtk_every.unwrap_or(0),
        dir,
        &format!("sph {}", scene.head.name),
    );
    let result =
        vestib_sim::sph::cases::run(&scene.spec, &scene.case, scene.spec.resolution(), &mut obs);
    let vtk_files = obs.finish().map_err(|e| e.to_string())?;
    let mut r = result.map_err(|e| e.to_string())?;
    r.vtk_files = vtk_files;
    let title = figure_title(&[a.scene.as_path()], &scene.head.description);
    let files = sph::write_outputs(dir, &title, &scene.case, &r).map_err(|e| e.to_string())?;
    let summary = sph::summary_json(scene, &r, &files);
    let text = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    std::fs::write(dir.join("summary.json"), &text)
        .map_err(|e| format!("{}: {e}", dir.display()))?;
    if a.json {
        println!("{text}");
        return Ok(());
    }
    print!("{}", sph::describe_run(scene, &r));
    println!(
        "wrote {} in {}{}",
        files.join(", "),
        dir.display(),
        if a.vtk_every.is_some() {
            " and particles-*.vtu (ParaView: Point Gaussian)"
        } else {
            ""
        }
    );
    Ok(())
}
