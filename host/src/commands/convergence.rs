//! `vestib convergence`: error against run time of a scene: over the time steps of
//! each integrator (canal scenes), over the particle resolutions (SPH), over the
//! meshes of each method (modal).

use super::replay::folder_for;
use super::simulate::modal_scene;
use super::CmdResult;
use std::path::PathBuf;
use vestib::output::{convergence as out, sph};
use vestib_sim::convergence::{dt_ladder, DtRun, Ladder, LadderObserver, Reference};
use vestib_sim::scene::{SceneFile, SphScene};

/// What `vestib convergence` was asked.
#[derive(Clone, Debug)]
pub struct Convergence {
    /// The scene file.
    pub scene: PathBuf,
    /// What to vary (canal scenes: `dt`).
    pub vary: String,
    /// Integrators, halvings and the largest step.
    pub ladder: Ladder,
    /// Output folder (canal scenes default `<scene stem>-convergence`).
    pub out: Option<PathBuf>,
}

/// Prints the ladder's table as it is computed.
struct Printer<'a>(&'a str);

impl LadderObserver for Printer<'_> {
    fn start(&mut self, reference: Reference, out_every_s: f64) {
        println!("{}", out::ladder_header(self.0, reference, out_every_s));
    }
    fn row(&mut self, run: &DtRun) {
        println!("{}", out::ladder_row(run));
    }
}

/// The scene's kind to its study; the tables and files.
pub fn run(a: &Convergence) -> CmdResult {
    let scene = match SceneFile::from_file(&a.scene).map_err(|e| e.to_string())? {
        SceneFile::Sph(s) => return sph_levels(&s, a),
        SceneFile::Modal(m) => {
            let dir = a
                .out
                .clone()
                .unwrap_or_else(|| PathBuf::from(format!("{}-out", m.head.name)));
            return modal_scene(&m, &a.scene, &dir, false);
        }
        SceneFile::Canal(scene) => *scene,
    };
    if a.vary != "dt" {
        return Err(format!(
            "--vary {}: only `dt` can be varied for lumped scenes",
            a.vary
        ));
    }
    let runs =
        dt_ladder(&scene, &a.ladder, &mut Printer(&scene.name)).map_err(|e| e.to_string())?;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| folder_for(&a.scene, "-convergence"));
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    out::write_ladder_csv(&dir.join("convergence.csv"), &runs).map_err(|e| e.to_string())?;
    let title = vestib::output::plot::figure_title(&[a.scene.as_path()], &scene.name);
    out::plot_work_precision(&dir.join("convergence.png"), &title, &runs)
        .map_err(|e| e.to_string())?;
    println!(
        "wrote {}/convergence.csv and convergence.png",
        dir.display()
    );
    Ok(())
}

/// An SPH case over its resolutions.
fn sph_levels(scene: &SphScene, a: &Convergence) -> CmdResult {
    let levels = if scene.spec.levels.is_empty() {
        vec![scene.spec.resolution()]
    } else {
        scene.spec.levels.clone()
    };
    let mut progress =
        sph::LadderProgress::new(&format!("sph ladder {}", scene.head.name), &levels);
    let rows =
        vestib_sim::sph::cases::convergence(&scene.spec, &scene.case, &levels, &mut progress)
            .map_err(|e| e.to_string())?;
    progress.finish();
    let t = sph::convergence_table(scene, &rows);
    print!("{}", t.render());
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        t.write_csv(&dir.join("convergence.csv"))
            .map_err(|e| e.to_string())?;
        println!("wrote {}/convergence.csv", dir.display());
    }
    Ok(())
}
