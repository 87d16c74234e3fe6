//! `vestib simulate` of a free-vibration scene (a TOML file with a `[modal]` table):
//! the cupula (or a verification cantilever) meshed at the thesis' refinement levels,
//! each declared method assembling `K` and `M` ([`vestib_sim::modal`]), the lowest
//! modes by shift-invert Lanczos, and the outputs of [`crate::modal_output`]: the
//! frequency table (thesis Tables 1-2 layout), error against run time over the meshes,
//! `modes.json` (for `vestib tone`), and the finest mesh's mode shapes as `.vtu`.
//!
//! The scene format is `vestib_sim::scene::modal`.

use crate::commands::CmdResult;
use crate::modal_output::{
    cross_table, frequency_table, write_modes_json, write_modes_vtu, ModalRow,
};
use crate::vtk::CellKind;
use std::path::{Path, PathBuf};
use std::time::Instant;
use vestib_sim::modal::compare::cross_compare;
use vestib_sim::modal::eigen::EigenOptions;
use vestib_sim::modal::fem::{Discretization, Fem, QuadIntegration, TetFormulation};
use vestib_sim::modal::geometry::{self, CupulaGeometry};
use vestib_sim::modal::material::Material;
use vestib_sim::modal::mesh::{self, Mesh2, Mesh3};
use vestib_sim::scene::{ModalScene, ModalSpec};

/// A mesh of either dimension.
enum AnyMesh {
    D2(Mesh2),
    D3(Mesh3),
}

impl AnyMesh {
    fn nodes(&self) -> usize {
        match self {
            AnyMesh::D2(m) => m.nodes.len(),
            AnyMesh::D3(m) => m.nodes.len(),
        }
    }
    fn elements(&self) -> usize {
        match self {
            AnyMesh::D2(m) => m.quads.len(),
            AnyMesh::D3(m) => m.tets.len(),
        }
    }
}

/// The plane-strain verification cantilever: 1 mm x 0.1 mm of cupula material,
/// clamped at x = 0; levels 20 x 2 ... 160 x 16 quads.
const CANTILEVER_L_M: f64 = 1e-3;
const CANTILEVER_H_M: f64 = 1e-4;

fn build_mesh(spec: &ModalSpec, level: usize) -> Result<(AnyMesh, Vec<Material>), String> {
    if !(1..=4).contains(&level) {
        return Err(format!("level {level}: the levels are 1-4 (M1-M4)"));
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
                let changed = geometry::add_inclusions(&mut m, &inc, region);
                if changed == 0 {
                    return Err(format!(
                        "M{level}: the otoconia ({} um) are smaller than the mesh's elements; use a finer level or larger otoconia",
                        spec.otoconium_size_um
                    ));
                }
            }
            AnyMesh::D2(m)
        }
        "cupula-3d" => {
            let (nx, ny, nz) = geometry::CUPULA_3D_LEVELS[level - 1];
            AnyMesh::D3(geometry::cupula_3d(&g, nx, ny, nz))
        }
        "cantilever-2d" => {
            let nx = 10 * (1 << level);
            AnyMesh::D2(mesh::rectangle(CANTILEVER_L_M, CANTILEVER_H_M, nx, nx / 10))
        }
        other => {
            return Err(format!(
                "[modal] geometry = \"{other}\": use cupula-2d, cupula-3d or cantilever-2d"
            ))
        }
    };
    Ok((mesh, mats))
}

fn method(name: &str) -> Result<Box<dyn Discretization>, String> {
    match name {
        "fem" => Ok(Box::new(Fem::default())),
        "fem-sri" => Ok(Box::new(Fem {
            quad_integration: QuadIntegration::SelectiveReduced,
            ..Fem::default()
        })),
        "fem-anp" => Ok(Box::new(Fem {
            quad_integration: QuadIntegration::SelectiveReduced,
            tet_formulation: TetFormulation::AverageNodalPressure,
        })),
        "rpim" => Ok(Box::new(vestib_sim::modal::rpim::Rpim::default())),
        "rpim-linear" | "rpim-quadratic" => {
            use vestib_sim::modal::rpim::{PolyBasis, Rpim, RpimParams};
            let basis = if name == "rpim-linear" {
                PolyBasis::Linear
            } else {
                PolyBasis::Quadratic
            };
            Ok(Box::new(Rpim {
                params: RpimParams {
                    basis,
                    ..RpimParams::default()
                },
            }))
        }
        "nnrpim" | "nnrpim-v1" | "nnrpim-v2" => {
            use vestib_sim::modal::nnrpim::{InfluenceCell, Nnrpim, NnrpimParams};
            let influence = if name == "nnrpim-v2" {
                InfluenceCell::Second
            } else {
                InfluenceCell::First
            };
            Ok(Box::new(Nnrpim {
                params: NnrpimParams {
                    influence,
                    ..NnrpimParams::default()
                },
            }))
        }
        other => Err(format!(
            "[modal] methods: `{other}` is not a method; use fem, fem-sri, fem-anp, rpim (constant basis, \"RPIM 1\"), rpim-linear, rpim-quadratic, nnrpim-v1 (first-degree natural neighbours; also `nnrpim`) or nnrpim-v2 (second degree)"
        )),
    }
}

/// One solved run: the row, and the mesh and mode shapes (all nodes, 3 components).
struct Solved {
    row: ModalRow,
    mesh: AnyMesh,
    mats: Vec<Material>,
    shapes: Vec<Vec<[f64; 3]>>,
}

/// Region of the endolymph in [`build_mesh`]'s 2D meshes with `endolymph = true`.
const ENDOLYMPH_REGION: u8 = 1;

/// Per mode, the share of its kinetic energy outside the endolymph (the cupula and any
/// attached otoconia): `u^T M_c u / u^T M u` with `M` the consistent FEM mass of the
/// whole mesh and `M_c` that of the non-endolymph elements, `u` the mode's nodal
/// values (for every method, so RPIM modes are weighed with the FEM mass too).
fn cupula_energy_share(
    mesh: &Mesh2,
    mats: &[Material],
    shapes: &[Vec<[f64; 3]>],
) -> Result<Vec<f64>, String> {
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
            .map_err(|e| format!("cupula energy share: {e}"))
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

fn solve(spec: &ModalSpec, m_name: &str, level: usize) -> Result<Solved, String> {
    let (mesh, mats) = build_mesh(spec, level)?;
    let disc = method(m_name)?;
    let t = Instant::now();
    let opts = EigenOptions::default();
    let (sys, modes, dim) = match &mesh {
        AnyMesh::D2(m) => {
            let (s, md) = vestib_sim::modal::modes_2d(disc.as_ref(), m, &mats, spec.modes, opts)
                .map_err(|e| format!("{} on M{level}: {e}", disc.name()))?;
            (s, md, 2)
        }
        AnyMesh::D3(m) => {
            let (s, md) = vestib_sim::modal::modes_3d(disc.as_ref(), m, &mats, spec.modes, opts)
                .map_err(|e| format!("{} on M{level}: {e}", disc.name()))?;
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
        row: ModalRow {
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

fn vtu_of(path: &Path, s: &Solved, scale_m: f64) -> Result<(), String> {
    type Cells = Vec<(CellKind, Vec<usize>)>;
    let flags = |c: &[bool]| {
        c.iter()
            .map(|&b| f64::from(u8::from(b)))
            .collect::<Vec<f64>>()
    };
    let (points, cells, region, clamped): (Vec<[f64; 3]>, Cells, Vec<f64>, Vec<f64>) = match &s.mesh
    {
        AnyMesh::D2(m) => (
            m.nodes.iter().map(|p| [p[0], p[1], 0.0]).collect(),
            m.quads
                .iter()
                .map(|q| (CellKind::Quad, q.to_vec()))
                .collect(),
            m.region.iter().map(|&r| r as f64).collect(),
            flags(&m.clamped),
        ),
        AnyMesh::D3(m) => (
            m.nodes.clone(),
            m.tets
                .iter()
                .map(|q| (CellKind::Tetra, q.to_vec()))
                .collect(),
            m.region.iter().map(|&r| r as f64).collect(),
            flags(&m.clamped),
        ),
    };
    write_modes_vtu(path, &points, &cells, &region, &clamped, &s.shapes, scale_m)
}

/// Runs a modal scene; writes into `out_dir`.
pub fn run(scene: &ModalScene, out: Option<&Path>, json: bool) -> CmdResult {
    let spec = &scene.spec;
    let out_dir: PathBuf = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(format!("{}-out", scene.head.name)));
    std::fs::create_dir_all(&out_dir)
        .map_err(|e| format!("{}: cannot create: {e}", out_dir.display()))?;
    let mut solved: Vec<Solved> = Vec::new();
    for m in &spec.methods {
        for &level in &spec.levels {
            let s = solve(spec, m, level)?;
            eprintln!(
                "{} M{level}: {} nodes, f1 = {:.3} Hz, {:.3} s",
                s.row.method,
                s.row.nodes,
                s.row.frequencies_hz.first().copied().unwrap_or(f64::NAN),
                s.row.wall_s
            );
            solved.push(s);
        }
    }
    let rows: Vec<ModalRow> = solved.iter().map(|s| s.row.clone()).collect();
    let title = format!("{}: natural frequencies (Hz)", scene.head.name);
    let table = frequency_table(&title, &rows);
    table.write_csv(&out_dir.join("frequencies.csv"))?;

    // Error against run time: each run's target-mode frequency against the finest
    // mesh of the first method.
    let k = spec.target_mode - 1;
    let reference = solved
        .iter()
        .enumerate()
        .filter(|(_, s)| s.row.method == solved[0].row.method)
        .max_by_key(|(_, s)| s.row.nodes)
        .map(|(i, _)| i)
        .unwrap_or(0);
    let f_ref = rows[reference]
        .frequencies_hz
        .get(k)
        .copied()
        .unwrap_or(f64::NAN);
    let mut conv = crate::table::TextTable::new(
        &format!(
            "Error against run time (mode {}; reference {} {} = {:.4} Hz)",
            spec.target_mode, rows[reference].method, rows[reference].mesh, f_ref
        ),
        &[
            "Method",
            "Mesh",
            "Nodes",
            "f (Hz)",
            "Relative error",
            "Observed order",
            "Time (s)",
        ],
    );
    // Observed order between successive meshes of a method: log(e_prev / e) /
    // log(h_prev / h), with the spacing h ~ nodes^(-1/dim).
    let dim = if spec.geometry.ends_with("3d") {
        3.0
    } else {
        2.0
    };
    let mut prev: Option<(&str, f64, usize)> = None;
    for r in &rows {
        let f = r.frequencies_hz.get(k).copied().unwrap_or(f64::NAN);
        let e = (f - f_ref).abs() / f_ref;
        let order = match prev {
            Some((m, ep, np)) if m == r.method && e > 0.0 && ep > 0.0 && r.nodes > np => {
                format!(
                    "{:.2}",
                    (ep / e).ln() / ((r.nodes as f64 / np as f64).ln() / dim)
                )
            }
            _ => String::new(),
        };
        prev = Some((&r.method, e, r.nodes));
        conv.row(vec![
            r.method.clone(),
            r.mesh.clone(),
            r.nodes.to_string(),
            format!("{f:.4}"),
            format!("{e:.3e}"),
            order,
            format!("{:.3}", r.wall_s),
        ]);
    }
    conv.write_csv(&out_dir.join("convergence.csv"))?;

    // Cross-comparison of mode shapes between methods on the same (finest) mesh, each
    // mode against the best-matching (MAC) mode of the other method.
    let mut cross = Vec::new();
    let finest = spec.levels.iter().max().copied().unwrap_or(1);
    let on_finest: Vec<&Solved> = solved
        .iter()
        .filter(|s| s.row.mesh == format!("M{finest}"))
        .collect();
    for (ia, a) in on_finest.iter().enumerate() {
        for b in &on_finest[ia + 1..] {
            cross.extend(cross_compare(
                &a.row.method,
                &a.shapes,
                &b.row.method,
                &b.shapes,
            ));
        }
    }
    let cross_t = cross_table(&cross);
    cross_t.write_csv(&out_dir.join("cross_comparison.csv"))?;

    write_modes_json(
        &out_dir.join("modes.json"),
        &scene.head.name,
        &rows,
        reference,
        spec.target_mode,
    )?;
    for s in solved.iter().filter(|s| s.row.mesh == format!("M{finest}")) {
        let name: String = s
            .row
            .method
            .to_lowercase()
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
            .collect::<String>()
            .split('-')
            .filter(|p| !p.is_empty())
            .collect::<Vec<_>>()
            .join("-");
        vtu_of(&out_dir.join(format!("modes-{name}.vtu")), s, 1e-4)?;
        crate::modal_plot::plot_modes(
            &out_dir.join(format!("modes-{name}.png")),
            &format!(
                "{}, {} ({} nodes): mode shapes",
                s.row.method, s.row.mesh, s.row.nodes
            ),
            match &s.mesh {
                AnyMesh::D2(m) => crate::modal_plot::ModeMesh::D2(m),
                AnyMesh::D3(m) => crate::modal_plot::ModeMesh::D3(m),
            },
            &s.shapes,
            &s.row.frequencies_hz,
        )?;
    }

    let mut notes = Vec::new();
    // Which mode moves the cupula along the canal (x, the canal axis at the cupula):
    // the share of the squared nodal displacement in x, per mode of the reference run,
    // over the cupula's nodes (with endolymph, the nodes of cupula elements only, so the
    // soft endolymph's motion does not count).
    let on_cupula: Vec<bool> = match (&solved[reference].mesh, spec.endolymph) {
        (AnyMesh::D2(m), true) => {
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
    let x_share: Vec<f64> = solved[reference]
        .shapes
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
        .collect();
    if let Some(k) = x_share.iter().position(|&s| s > 0.5) {
        notes.push(format!(
            "Mode {} ({:.3} Hz, {} {}) is the first whose motion of the cupula is mostly along the canal (x share {:.2}): the mode tangent to the canal. x shares of modes 1-{}: {}.",
            k + 1,
            rows[reference].frequencies_hz[k],
            rows[reference].method,
            rows[reference].mesh,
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
    let mut cupula_share: Option<Vec<f64>> = None;
    if let (true, AnyMesh::D2(m)) = (spec.endolymph, &solved[reference].mesh) {
        let share = cupula_energy_share(m, &solved[reference].mats, &solved[reference].shapes)?;
        let r = &rows[reference];
        let list = share
            .iter()
            .map(|s| format!("{s:.3}"))
            .collect::<Vec<_>>()
            .join(", ");
        notes.push(match share.iter().position(|&s| s >= 0.5) {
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
        });
        cupula_share = Some(share);
    }
    if spec.geometry == "cupula-2d" && !spec.endolymph && spec.otoconia == 0 {
        let g = CupulaGeometry::default();
        let s = geometry::scale_for_frequency(f_ref, 52.0);
        notes.push(format!(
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
        notes.push(format!(
            "Euler-Bernoulli first mode (plane strain E'): {:.4} Hz; the finest FEM is {:+.2} % from it (Timoshenko shear and Poisson effects lower it by 1-3 % at H/L = 0.1).",
            w / (2.0 * std::f64::consts::PI),
            100.0 * (f_ref / (w / (2.0 * std::f64::consts::PI)) - 1.0)
        ));
    }
    if json {
        let v = serde_json::json!({
            "scene": scene.head.name,
            "runs": rows,
            "target_mode": spec.target_mode,
            "reference": {"method": rows[reference].method, "mesh": rows[reference].mesh, "frequency_hz": f_ref},
            "cross_comparison": cross,
            "along_canal_share": x_share,
            "cupula_energy_share": cupula_share,
            "notes": notes,
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?
        );
    } else {
        println!("{}", scene.head.description);
        print!("{}", table.render());
        println!();
        print!("{}", conv.render());
        println!();
        print!("{}", cross_t.render());
        for n in &notes {
            println!("{n}");
        }
        println!(
            "wrote {0}/frequencies.csv, convergence.csv, cross_comparison.csv, modes.json, modes-*.vtu (ParaView: Warp By Vector on mode_k) and modes-*.png (mode-shape figures)",
            out_dir.display()
        );
    }
    Ok(())
}
