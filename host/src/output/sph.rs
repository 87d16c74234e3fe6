//! The outputs of an SPH run: the measured quantity against its reference (CSV and
//! PNG), the velocity profile at the end, the cupula's volume displacement (canal),
//! particle snapshots as VTK for ParaView (`--vtk-every N`), the run's summary as JSON
//! and text, and the convergence table over resolutions.

use super::plot::{
    plot_panels, plot_scatter, Panel, ScatterPanel, Series, TimeAxis, BLUE_, ORANGE_,
};
use super::text_table::TextTable;
use super::vtk::{CellKind, Grid};
use super::OutputError;
use std::path::{Path, PathBuf};
use vestib_sim::scene::SphScene;
use vestib_sim::sph::cases::{Case, CaseRun, ConvergenceRow, Particles, RunObserver};
use vestib_sim::sph::Sph;

/// Fluid and wall particles as a `.vtu` point cloud: velocity, density, pressure (the
/// walls' extrapolated one), and a `wall` flag (ParaView: Point Gaussian representation).
fn particles_vtu<const D: usize>(path: &Path, sph: &Sph<D>) -> Result<(), OutputError> {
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

/// The observer of a run: its progress over the simulated time (a bar with elapsed
/// time and an estimate of what is left on a terminal, a status line every 10 s
/// otherwise: [`super::progress`]), and a particle snapshot every `every` steps into
/// `dir` (none with `every = 0`), keeping the first write error.
pub struct RunOutputs {
    every: usize,
    dir: PathBuf,
    progress: super::progress::Progress,
    /// Snapshots written.
    pub vtk_files: usize,
    error: Option<OutputError>,
}

impl RunOutputs {
    /// Snapshots every `every` steps into `dir`; the progress of `what` on stderr.
    pub fn new(every: usize, dir: &Path, what: &str) -> Self {
        Self {
            every,
            dir: dir.to_path_buf(),
            progress: super::progress::Progress::start(what),
            vtk_files: 0,
            error: None,
        }
    }

    fn snapshot<const D: usize>(&mut self, sph: &Sph<D>) {
        if self.every == 0 || sph.stats.steps % self.every != 0 || self.error.is_some() {
            return;
        }
        let path = self
            .dir
            .join(format!("particles-{:06}.vtu", sph.stats.steps));
        match particles_vtu(&path, sph) {
            Ok(()) => self.vtk_files += 1,
            Err(e) => self.error = Some(e),
        }
    }

    /// Clears the bar; the snapshots written, or the first write error.
    pub fn finish(self) -> Result<usize, OutputError> {
        self.progress.finish();
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.vtk_files),
        }
    }
}

impl RunObserver for RunOutputs {
    fn step(&mut self, particles: Particles<'_>) {
        match particles {
            Particles::Plane(s) => self.snapshot(s),
            Particles::Space(s) => self.snapshot(s),
        }
    }

    fn progress(&mut self, fraction: f64, steps: usize) {
        self.progress.set(fraction, format!("{steps} steps"));
    }
}

/// The progress of a resolution ladder (`vestib convergence` of an SPH scene): one
/// display over every level, each level weighted by its expected cost, n^3 for n
/// particles across (particles ~ n^2 in the plane, time steps ~ n; an estimate, so the
/// time left is marked `~`).
pub struct LadderProgress {
    progress: super::progress::Progress,
    levels: Vec<usize>,
    level: usize,
    last: f64,
}

impl LadderProgress {
    /// The progress of `what` over runs at `levels` particles across.
    pub fn new(what: &str, levels: &[usize]) -> Self {
        Self {
            progress: super::progress::Progress::start(what),
            levels: levels.to_vec(),
            level: 0,
            last: 0.0,
        }
    }

    /// Ends the display.
    pub fn finish(self) {
        self.progress.finish();
    }
}

impl RunObserver for LadderProgress {
    fn step(&mut self, _: Particles<'_>) {}

    fn progress(&mut self, fraction: f64, steps: usize) {
        // A fraction that falls back is the next level's run.
        if fraction + 1e-9 < self.last && self.level + 1 < self.levels.len() {
            self.level += 1;
        }
        self.last = fraction;
        let cost = |n: usize| (n as f64).powi(3);
        let total: f64 = self.levels.iter().map(|&n| cost(n)).sum();
        let done: f64 = self.levels[..self.level]
            .iter()
            .map(|&n| cost(n))
            .sum::<f64>()
            + cost(self.levels[self.level]) * fraction;
        self.progress.set(
            done / total.max(f64::MIN_POSITIVE),
            format!(
                "level {}/{} ({} across): {steps} steps",
                self.level + 1,
                self.levels.len(),
                self.levels[self.level]
            ),
        );
    }
}

/// Writes the series, profile and (canal) cupula files of run `r` into `dir`; returns
/// their names.
pub fn write_outputs(
    dir: &Path,
    title: &str,
    case: &Case,
    r: &CaseRun,
) -> Result<Vec<String>, OutputError> {
    let q = case.quantity();
    let (what, unit, scale, pos) = (q.what, q.unit, q.scale, q.position);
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
    let name = q.file;
    t.write_csv(&dir.join(format!("{name}.csv")))?;
    let ts: Vec<f64> = r.series.iter().map(|s| s.0).collect();
    let m: Vec<f64> = r.series.iter().map(|s| s.1 * scale).collect();
    let a: Vec<f64> = r.series.iter().map(|s| s.2 * scale).collect();
    let label = format!("{what} ({unit})");
    plot_panels(
        &dir.join(format!("{name}.png")),
        title,
        &TimeAxis::Seconds,
        &[Panel::new(
            &label,
            vec![
                Series::line("SPH", &ts, &m, BLUE_),
                Series::line("analytic", &ts, &a, ORANGE_),
            ],
        )],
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
                x_range: None,
                y_range: None,
            },
            ScatterPanel {
                title: "analytic",
                x_label: pos,
                y_label: "velocity (mm/s)",
                points: &ana_pts,
                x_range: None,
                y_range: None,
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
            &TimeAxis::Seconds,
            &[Panel::new(
                "cupula volume (pl)",
                vec![
                    Series::line("SPH", &ts, &m, BLUE_),
                    Series::line("reduced (lumped)", &ts, &a, ORANGE_),
                ],
            )],
        )?;
        files.push("cupula.csv".into());
        files.push("cupula.png".into());
    }
    Ok(files)
}

/// The run's `summary.json`: scene, case, the run, what its error measures, the files.
pub fn summary_json(scene: &SphScene, r: &CaseRun, files: &[String]) -> serde_json::Value {
    serde_json::json!({
        "scene": scene.head.name,
        "case": scene.spec.case,
        "run": r,
        "error_metric": scene.case.quantity().error_metric,
        "files": files,
    })
}

/// The run as text: particles and speed, the error, the cupula or the settling sphere,
/// the run times.
pub fn describe_run(scene: &SphScene, r: &CaseRun) -> String {
    let mut o = format!("{}\n", scene.head.description);
    let metric = scene.case.quantity().error_metric;
    o += &format!(
        "{} fluid + {} wall particles, {} steps in {:.2} s ({:.3e} particle-updates/s)\n",
        r.fluid_particles, r.wall_particles, r.steps, r.wall_s, r.particle_updates_per_s
    );
    o += &format!(
        "{metric}: {:.3} %; largest density error {:.3} %; particles outside the fluid domain: {}\n",
        100.0 * r.error,
        100.0 * r.max_density_error,
        r.max_particles_outside
    );
    if let Some(e) = r.cupula_error {
        let last = r.cupula.last().copied().unwrap_or_default();
        o += &format!(
            "cupula volume at the end: SPH {:.3} pl, reduced {:.3} pl; largest difference \
             {:.2} % of the reduced model's largest (vestib_sim::sph::canal explains \
             what limits it: the duct's resolution, and in the slab gauge the sound \
             speed)\n",
            last.1 * 1e15,
            last.2 * 1e15,
            100.0 * e
        );
    }
    if let Some(st) = &r.settling {
        o += &format!(
            "terminal speed {:.2} um/s, wall-corrected Stokes {:.2} um/s (a = {:.2} um \
             volume-equivalent, lambda_w = {:.3}, {} sphere particles); Re = {:.2e}, \
             drift of the mean {:.2} %\n",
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
        o += &format!(
            "run time: SPH {:.2} s, reduced model {:.4} s\n",
            r.wall_s, w
        );
    }
    o
}

/// The error against run time over resolutions, as a table.
pub fn convergence_table(scene: &SphScene, rows: &[ConvergenceRow]) -> TextTable {
    let mut t = TextTable::new(
        &format!("{}: error against run time", scene.head.description),
        &[
            if matches!(scene.case, Case::Canal { .. }) {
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
    for row in rows {
        let r = &row.run;
        t.row(vec![
            r.particles_across.to_string(),
            r.fluid_particles.to_string(),
            r.steps.to_string(),
            format!("{:.3e}", r.error),
            row.observed_order
                .map_or(String::new(), |o| format!("{o:.2}")),
            r.cupula_error.map_or(String::new(), |e| format!("{e:.3e}")),
            format!("{:.3}", r.wall_s),
            r.reduced_wall_s
                .map_or(String::new(), |w| format!("{w:.4}")),
            format!("{:.3e}", r.particle_updates_per_s),
        ]);
    }
    t
}
