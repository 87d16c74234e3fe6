//! A free-vibration study as a `[modal]` scene declares it ([`crate::scene::modal`]):
//! the geometry meshed at the thesis' refinement levels, each method assembling `K` and
//! `M`, the lowest modes by shift-invert Lanczos ([`run_study`]), then what the study
//! measures: the error against run time over the meshes, the cross-comparison of the
//! methods' mode shapes on the finest mesh, which mode moves the cupula along the
//! canal, and the analytic checks (52 Hz scaling, Euler-Bernoulli for the cantilever).

use super::compare::{cross_compare, CrossComparison};
use super::eigen::EigenOptions;
use super::fem::{Discretization, Fem, QuadIntegration, TetFormulation};
use super::geometry::{self, CupulaGeometry};
use super::material::Material;
use super::mesh::{self, Mesh2, Mesh3};
use super::nnrpim::{InfluenceCell, Nnrpim, NnrpimParams};
use super::rpim::{PolyBasis, Rpim, RpimParams};
use super::ModalError;
use crate::scene::ModalSpec;
use crate::UnknownName;
use serde::Serialize;
use std::time::Instant;

/// The plane-strain verification cantilever: 1 mm x 0.1 mm of cupula material,
/// clamped at x = 0; levels 20 x 2 ... 160 x 16 quads.
pub const CANTILEVER_L_M: f64 = 1e-3;
/// See [`CANTILEVER_L_M`]: the cantilever's height, m.
pub const CANTILEVER_H_M: f64 = 1e-4;

/// Region of the endolymph in the 2D meshes with `endolymph = true`.
const ENDOLYMPH_REGION: u8 = 1;

/// The first mode the thesis tunes the cupula to, Hz (Santos 2019, Contribution IV).
const THESIS_TARGET_HZ: f64 = 52.0;

/// Why a study could not run.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A refinement level outside M1-M4.
    #[error("level {0}: the levels are 1-4 (M1-M4)")]
    Level(usize),
    /// Otoconia smaller than every element of the mesh.
    #[error(
        "M{level}: the otoconia ({size_um} um) are smaller than the mesh's elements; use a \
         finer level or larger otoconia"
    )]
    OtoconiaTooSmall {
        /// The level.
        level: usize,
        /// The otoconia's size, um.
        size_um: f64,
    },
    /// An unknown geometry.
    #[error("[modal] geometry = \"{}\": use {}", .0.given, .0.choices)]
    Geometry(UnknownName),
    /// An unknown method.
    #[error("[modal] methods: {0}")]
    Method(UnknownName),
    /// Assembling or solving failed.
    #[error("{method} on M{level}: {source}")]
    Solve {
        /// The method's name.
        method: String,
        /// The level.
        level: usize,
        /// Why.
        #[source]
        source: ModalError,
    },
    /// The cupula's share of the kinetic energy could not be assembled.
    #[error("cupula energy share: {0}")]
    EnergyShare(#[source] ModalError),
    /// The scene declares no runs.
    #[error("[modal]: no methods or no levels to run")]
    Empty,
}

/// A mesh of either dimension.
#[derive(Clone, Debug)]
pub enum StudyMesh {
    /// Quadrilaterals (plane strain).
    D2(Mesh2),
    /// Tetrahedra.
    D3(Mesh3),
}

impl StudyMesh {
    /// Nodes of the mesh.
    pub fn nodes(&self) -> usize {
        match self {
            StudyMesh::D2(m) => m.nodes.len(),
            StudyMesh::D3(m) => m.nodes.len(),
        }
    }

    /// Elements of the mesh.
    pub fn elements(&self) -> usize {
        match self {
            StudyMesh::D2(m) => m.quads.len(),
            StudyMesh::D3(m) => m.tets.len(),
        }
    }
}

/// One method on one mesh: the row of the thesis' frequency tables.
#[derive(Clone, Debug, Serialize)]
pub struct ModalRun {
    /// `FEM`, `RPIM`, ...
    pub method: String,
    /// `M1`..`M4`.
    pub mesh: String,
    /// Nodes of the mesh.
    pub nodes: usize,
    /// Elements of the mesh.
    pub elements: usize,
    /// The lowest natural frequencies, Hz.
    pub frequencies_hz: Vec<f64>,
    /// Assembly + eigen solve, s.
    pub wall_s: f64,
}

/// A solved run: its row, the mesh, the materials and the mode shapes (every node, 3
/// components, m; 2D shapes have z = 0).
#[derive(Clone, Debug)]
pub struct Solved {
    /// The row.
    pub run: ModalRun,
    /// The mesh it ran on.
    pub mesh: StudyMesh,
    /// The materials, by region.
    pub mats: Vec<Material>,
    /// One displacement field per mode.
    pub shapes: Vec<Vec<[f64; 3]>>,
}

/// One row of the error against run time: a run's target-mode frequency against the
/// reference run's.
#[derive(Clone, Debug)]
pub struct ConvergenceRow {
    /// The method's name.
    pub method: String,
    /// `M1`..`M4`.
    pub mesh: String,
    /// Nodes of the mesh.
    pub nodes: usize,
    /// The target mode's frequency, Hz.
    pub frequency_hz: f64,
    /// `|f - f_ref| / f_ref`.
    pub relative_error: f64,
    /// Observed order from the previous mesh of the same method, with the spacing `h ~
    /// nodes^(-1/dim)`.
    pub observed_order: Option<f64>,
    /// Run time, s.
    pub wall_s: f64,
}

/// Everything a modal study measured.
#[derive(Clone, Debug)]
pub struct ModalStudy {
    /// Every run, method by method, level by level.
    pub solved: Vec<Solved>,
    /// The reference run: the finest mesh of the first method.
    pub reference: usize,
    /// The reference's target-mode frequency, Hz.
    pub reference_hz: f64,
    /// The mode the study is about, from 1.
    pub target_mode: usize,
    /// The finest level run.
    pub finest: usize,
    /// The error against run time, in run order.
    pub convergence: Vec<ConvergenceRow>,
    /// Each pair of methods on the finest mesh, mode by mode.
    pub cross: Vec<CrossComparison>,
    /// Per mode of the reference run, the share of the cupula's squared displacement
    /// along the canal (x).
    pub along_canal_share: Vec<f64>,
    /// With endolymph: per mode of the reference run, the share of its kinetic energy
    /// in the cupula.
    pub cupula_energy_share: Option<Vec<f64>>,
    /// What the numbers say, one sentence each.
    pub notes: Vec<String>,
}

impl ModalStudy {
    /// The rows of the runs.
    pub fn runs(&self) -> Vec<ModalRun> {
        self.solved.iter().map(|s| s.run.clone()).collect()
    }

    /// The runs on the finest mesh.
    pub fn on_finest(&self) -> impl Iterator<Item = &Solved> {
        let mesh = format!("M{}", self.finest);
        self.solved.iter().filter(move |s| s.run.mesh == mesh)
    }
}

/// Runs every method at every level of `spec`, calling `on_run` after each, then
/// measures the study.
pub fn run_study(
    spec: &ModalSpec,
    on_run: &mut dyn FnMut(&ModalRun),
) -> Result<ModalStudy, StudyError> {
    let mut solved = Vec::new();
    for m in &spec.methods {
        for &level in &spec.levels {
            let s = solve(spec, m, level)?;
            on_run(&s.run);
            solved.push(s);
        }
    }
    if solved.is_empty() {
        return Err(StudyError::Empty);
    }
    let reference = solved
        .iter()
        .enumerate()
        .filter(|(_, s)| s.run.method == solved[0].run.method)
        .max_by_key(|(_, s)| s.run.nodes)
        .map(|(i, _)| i)
        .unwrap_or(0);
    let k = spec.target_mode.saturating_sub(1);
    let reference_hz = solved[reference]
        .run
        .frequencies_hz
        .get(k)
        .copied()
        .unwrap_or(f64::NAN);
    let finest = spec.levels.iter().max().copied().unwrap_or(1);
    let mut study = ModalStudy {
        convergence: convergence(spec, &solved, reference_hz),
        cross: cross_on_finest(&solved, finest),
        along_canal_share: along_canal_share(&solved[reference], spec.endolymph),
        cupula_energy_share: None,
        notes: Vec::new(),
        solved,
        reference,
        reference_hz,
        target_mode: spec.target_mode,
        finest,
    };
    notes(spec, &mut study)?;
    Ok(study)
}

/// The mesh and materials of `spec`'s geometry at `level`.
pub fn build_mesh(
    spec: &ModalSpec,
    level: usize,
) -> Result<(StudyMesh, Vec<Material>), StudyError> {
    if !(1..=4).contains(&level) {
        return Err(StudyError::Level(level));
    }
    let g = CupulaGeometry::default();
    let mut mats = vec![Material::cupula()];
    let mesh = match spec.geometry.as_str() {
        "cupula-2d" => {
            let (nx, ny) = geometry::CUPULA_2D_LEVELS[level - 1];
            let mut m = if spec.endolymph {
                let (ex, ey, side) = geometry::CUPULA_2D_ENDOLYMPH_LEVEL;
                let f = level as f64 / 2.0;
                mats.push(Material::endolymph_soft_solid());
                let scale = |n: usize| ((n as f64 * f).round() as usize).max(2);
                geometry::cupula_2d_with_endolymph(
                    &g,
                    4.0 * g.thickness_m,
                    scale(ex),
                    scale(ey),
                    scale(side),
                )
            } else {
                geometry::cupula_2d(&g, nx, ny)
            };
            if spec.otoconia > 0 {
                let region = mats.len() as u8;
                mats.push(Material::otoconia());
                let inc =
                    geometry::otoconia_on_cupula(&g, spec.otoconia, spec.otoconium_size_um * 1e-6);
                if geometry::add_inclusions(&mut m, &inc, region) == 0 {
                    return Err(StudyError::OtoconiaTooSmall {
                        level,
                        size_um: spec.otoconium_size_um,
                    });
                }
            }
            StudyMesh::D2(m)
        }
        "cupula-3d" => {
            let (nx, ny, nz) = geometry::CUPULA_3D_LEVELS[level - 1];
            StudyMesh::D3(geometry::cupula_3d(&g, nx, ny, nz))
        }
        "cantilever-2d" => {
            let nx = 10 * (1 << level);
            StudyMesh::D2(mesh::rectangle(CANTILEVER_L_M, CANTILEVER_H_M, nx, nx / 10))
        }
        other => {
            return Err(StudyError::Geometry(UnknownName {
                what: "a geometry",
                given: other.into(),
                choices: "cupula-2d, cupula-3d or cantilever-2d",
            }))
        }
    };
    Ok((mesh, mats))
}

/// The discretization a scene's method name stands for.
pub fn method(name: &str) -> Result<Box<dyn Discretization>, StudyError> {
    let rpim = |basis| {
        Box::new(Rpim {
            params: RpimParams {
                basis,
                ..RpimParams::default()
            },
        })
    };
    let nnrpim = |influence| {
        Box::new(Nnrpim {
            params: NnrpimParams {
                influence,
                ..NnrpimParams::default()
            },
        })
    };
    Ok(match name {
        "fem" => Box::new(Fem::default()),
        "fem-sri" => Box::new(Fem {
            quad_integration: QuadIntegration::SelectiveReduced,
            ..Fem::default()
        }),
        "fem-anp" => Box::new(Fem {
            quad_integration: QuadIntegration::SelectiveReduced,
            tet_formulation: TetFormulation::AverageNodalPressure,
        }),
        "rpim" => Box::new(Rpim::default()),
        "rpim-linear" => rpim(PolyBasis::Linear),
        "rpim-quadratic" => rpim(PolyBasis::Quadratic),
        "nnrpim" | "nnrpim-v1" => nnrpim(InfluenceCell::First),
        "nnrpim-v2" => nnrpim(InfluenceCell::Second),
        other => {
            return Err(StudyError::Method(UnknownName {
                what: "a method",
                given: other.into(),
                choices: "fem, fem-sri, fem-anp, rpim (constant basis, \"RPIM 1\"), \
                          rpim-linear, rpim-quadratic, nnrpim-v1 (first-degree natural \
                          neighbours; also `nnrpim`) or nnrpim-v2 (second degree)",
            }))
        }
    })
}

/// One method at one level: mesh, assemble, the lowest modes, the shapes on all nodes.
pub fn solve(spec: &ModalSpec, m_name: &str, level: usize) -> Result<Solved, StudyError> {
    let (mesh, mats) = build_mesh(spec, level)?;
    let disc = method(m_name)?;
    let t = Instant::now();
    let opts = EigenOptions::default();
    let solve_err = |source| StudyError::Solve {
        method: disc.name(),
        level,
        source,
    };
    let (sys, modes, dim) = match &mesh {
        StudyMesh::D2(m) => {
            let (s, md) =
                super::modes_2d(disc.as_ref(), m, &mats, spec.modes, opts).map_err(solve_err)?;
            (s, md, 2)
        }
        StudyMesh::D3(m) => {
            let (s, md) =
                super::modes_3d(disc.as_ref(), m, &mats, spec.modes, opts).map_err(solve_err)?;
            (s, md, 3)
        }
    };
    let wall_s = t.elapsed().as_secs_f64();
    let shapes = modes
        .vectors
        .iter()
        .map(|v| {
            let all = sys.dofs.expand(v);
            all.chunks(dim)
                .map(|c| [c[0], c[1], if dim == 3 { c[2] } else { 0.0 }])
                .collect()
        })
        .collect();
    Ok(Solved {
        run: ModalRun {
            method: disc.name(),
            mesh: format!("M{level}"),
            nodes: mesh.nodes(),
            elements: mesh.elements(),
            frequencies_hz: modes.freqs_hz.clone(),
            wall_s,
        },
        mesh,
        mats,
        shapes,
    })
}

/// Each run's target-mode frequency against the reference, with the observed order
/// between successive meshes of a method: `log(e_prev / e) / log(h_prev / h)`, `h ~
/// nodes^(-1/dim)`.
fn convergence(spec: &ModalSpec, solved: &[Solved], f_ref: f64) -> Vec<ConvergenceRow> {
    let k = spec.target_mode.saturating_sub(1);
    let dim = if spec.geometry.ends_with("3d") {
        3.0
    } else {
        2.0
    };
    let mut prev: Option<(&str, f64, usize)> = None;
    let mut rows = Vec::new();
    for s in solved {
        let r = &s.run;
        let f = r.frequencies_hz.get(k).copied().unwrap_or(f64::NAN);
        let e = (f - f_ref).abs() / f_ref;
        let observed_order = match prev {
            Some((m, ep, np)) if m == r.method && e > 0.0 && ep > 0.0 && r.nodes > np => {
                Some((ep / e).ln() / ((r.nodes as f64 / np as f64).ln() / dim))
            }
            _ => None,
        };
        prev = Some((&r.method, e, r.nodes));
        rows.push(ConvergenceRow {
            method: r.method.clone(),
            mesh: r.mesh.clone(),
            nodes: r.nodes,
            frequency_hz: f,
            relative_error: e,
            observed_order,
            wall_s: r.wall_s,
        });
    }
    rows
}

/// Every pair of methods on the finest mesh, each mode against the best-matching (MAC)
/// mode of the other.
fn cross_on_finest(solved: &[Solved], finest: usize) -> Vec<CrossComparison> {
    let mesh = format!("M{finest}");
    let on_finest: Vec<&Solved> = solved.iter().filter(|s| s.run.mesh == mesh).collect();
    let mut cross = Vec::new();
    for (ia, a) in on_finest.iter().enumerate() {
        for b in &on_finest[ia + 1..] {
            cross.extend(cross_compare(
                &a.run.method,
                &a.shapes,
                &b.run.method,
                &b.shapes,
            ));
        }
    }
    cross
}

/// Which mode moves the cupula along the canal (x, the canal axis at the cupula): per
/// mode the share of the squared nodal displacement in x over the cupula's nodes (with
/// endolymph, the nodes of cupula elements only, so the soft endolymph's motion does
/// not count).
fn along_canal_share(s: &Solved, endolymph: bool) -> Vec<f64> {
    let on_cupula: Vec<bool> = match (&s.mesh, endolymph) {
        (StudyMesh::D2(m), true) => {
            let mut on = vec![false; m.nodes.len()];
            for (q, &r) in m.quads.iter().zip(&m.region) {
                if r == 0 {
                    for &n in q {
                        on[n] = true;
                    }
                }
            }
            on
        }
        (mesh, _) => vec![true; mesh.nodes()],
    };
    s.shapes
        .iter()
        .map(|m| {
            let (x, all) = m
                .iter()
                .zip(&on_cupula)
                .filter(|(_, &on)| on)
                .fold((0.0, 0.0), |(x, a), (u, _)| {
                    (x + u[0] * u[0], a + u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
                });
            if all > 0.0 {
                x / all
            } else {
                0.0
            }
        })
        .collect()
}

/// Per mode, the share of its kinetic energy outside the endolymph (the cupula and any
/// attached otoconia): `u^T M_c u / u^T M u` with `M` the consistent FEM mass of the
/// whole mesh and `M_c` that of the non-endolymph elements, `u` the mode's nodal
/// values (for every method, so RPIM modes are weighed with the FEM mass too).
pub fn cupula_energy_share(
    mesh: &Mesh2,
    mats: &[Material],
    shapes: &[Vec<[f64; 3]>],
) -> Result<Vec<f64>, StudyError> {
    let cupula = Mesh2 {
        quads: (mesh.quads.iter().zip(&mesh.region))
            .filter(|(_, &r)| r != ENDOLYMPH_REGION)
            .map(|(q, _)| *q)
            .collect(),
        region: (mesh.region.iter().copied())
            .filter(|&r| r != ENDOLYMPH_REGION)
            .collect(),
        ..mesh.clone()
    };
    let mass = |m: &Mesh2| {
        Fem::default()
            .assemble_2d(m, mats)
            .map(|(_, mt)| mt)
            .map_err(StudyError::EnergyShare)
    };
    let (m_all, m_cup) = (mass(mesh)?, mass(&cupula)?);
    let energy = |mt: &[(usize, usize, f64)], u: &[[f64; 3]]| -> f64 {
        mt.iter()
            .map(|&(i, j, v)| u[i / 2][i % 2] * v * u[j / 2][j % 2])
            .sum()
    };
    Ok(shapes
        .iter()
        .map(|u| {
            let all = energy(&m_all, u);
            if all > 0.0 {
                energy(&m_cup, u) / all
            } else {
                0.0
            }
        })
        .collect())
}

/// The study's sentences: the mode along the canal, the cupula mode with endolymph,
/// the 52 Hz scaling of the bare 2D cupula, Euler-Bernoulli for the cantilever.
fn notes(spec: &ModalSpec, st: &mut ModalStudy) -> Result<(), StudyError> {
    let r = st.solved[st.reference].run.clone();
    let x_share = &st.along_canal_share;
    if let Some(k) = x_share.iter().position(|&s| s > 0.5) {
        st.notes.push(format!(
            "Mode {} ({:.3} Hz, {} {}) is the first whose motion of the cupula is mostly along the canal (x share {:.2}): the mode tangent to the canal. x shares of modes 1-{}: {}.",
            k + 1,
            r.frequencies_hz[k],
            r.method,
            r.mesh,
            x_share[k],
            x_share.len(),
            x_share
                .iter()
                .map(|s| format!("{s:.2}"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    // With endolymph the lowest modes can be modes of the soft endolymph: the share of
    // each mode's kinetic energy in the cupula tells which modes move the cupula.
    if let (true, StudyMesh::D2(m)) = (spec.endolymph, &st.solved[st.reference].mesh) {
        let refr = &st.solved[st.reference];
        let share = cupula_energy_share(m, &refr.mats, &refr.shapes)?;
        st.notes.push(cupula_mode_note(&share, &r));
        st.cupula_energy_share = Some(share);
    }
    if spec.geometry == "cupula-2d" && !spec.endolymph && spec.otoconia == 0 {
        let g = CupulaGeometry::default();
        let s = geometry::scale_for_frequency(st.reference_hz, THESIS_TARGET_HZ);
        st.notes.push(format!(
            "The first mode is 52 Hz (the thesis' target) for this shape scaled by {s:.3}: height {:.3} mm, thickness {:.3}-{:.3} mm (frequencies scale as 1/length).",
            s * g.height_m * 1e3,
            s * g.thickness_m * 1e3,
            s * g.top_thickness_m * 1e3
        ));
    }
    if spec.geometry == "cantilever-2d" {
        // Euler-Bernoulli with E' = E / (1 - nu^2) (plane strain), per unit thickness.
        let mat = Material::cupula();
        let e = mat.youngs_pa / (1.0 - mat.poisson * mat.poisson);
        let (l, h) = (CANTILEVER_L_M, CANTILEVER_H_M);
        let w =
            1.875104f64.powi(2) / (l * l) * (e * h * h * h / 12.0 / (mat.density_kg_m3 * h)).sqrt();
        let f_eb = w / (2.0 * std::f64::consts::PI);
        st.notes.push(format!(
            "Euler-Bernoulli first mode (plane strain E'): {f_eb:.4} Hz; the finest FEM is {:+.2} % from it (Timoshenko shear and Poisson effects lower it by 1-3 % at H/L = 0.1).",
            100.0 * (st.reference_hz / f_eb - 1.0)
        ));
    }
    Ok(())
}

/// Which mode is the cupula's, from each mode's share of kinetic energy in the cupula.
fn cupula_mode_note(share: &[f64], r: &ModalRun) -> String {
    let list = share
        .iter()
        .map(|s| format!("{s:.3}"))
        .collect::<Vec<_>>()
        .join(", ");
    match share.iter().position(|&s| s >= 0.5) {
        Some(k) => format!(
            "Mode {} ({:.3} Hz, {} {}) is the lowest whose kinetic energy is mostly in the cupula (share {:.3}): the cupula mode. Cupula energy shares of modes 1-{}: {list}.",
            k + 1, r.frequencies_hz[k], r.method, r.mesh, share[k], share.len()
        ),
        None => {
            let (k, s) = share
                .iter()
                .enumerate()
                .fold((0, 0.0), |b, (k, &s)| if s > b.1 { (k, s) } else { b });
            format!(
                "No mode among the lowest {} ({} {}) has most of its kinetic energy in the cupula: they are modes of the soft endolymph (largest cupula share {s:.3}, mode {} at {:.3} Hz), and the cupula's own motion is spread over many of them (sim/examples/endolymph_modes.rs). Cupula energy shares of modes 1-{}: {list}.",
                share.len(), r.method, r.mesh, k + 1, r.frequencies_hz[k], share.len()
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_geometries_and_methods_say_what_to_use() {
        let spec: ModalSpec = toml::from_str("geometry = \"sphere\"").unwrap();
        let e = build_mesh(&spec, 1).unwrap_err();
        assert!(
            matches!(&e, StudyError::Geometry(n) if n.given == "sphere"),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "[modal] geometry = \"sphere\": use cupula-2d, cupula-3d or cantilever-2d"
        );
        let e = method("bem").err().unwrap();
        assert!(
            matches!(&e, StudyError::Method(n) if n.given == "bem"),
            "{e:?}"
        );
        let msg = e.to_string();
        assert!(
            msg.starts_with("[modal] methods: `bem` is not a method: use fem, fem-sri, fem-anp")
                && msg.ends_with("nnrpim-v2 (second degree)"),
            "{msg}"
        );
    }
}
