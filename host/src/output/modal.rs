//! Outputs of a free-vibration (modal) study: the frequency table laid out as the
//! thesis' Tables 1 and 2 (one row per method and mesh, one column per mode), as text,
//! CSV and `modes.json` (which `vestib tone` reads), and the mode shapes as VTK for
//! ParaView.

use super::modal_plot::{plot_modes, ModeMesh};
use super::text_table::TextTable;
use super::vtk::{CellKind, Grid};
use super::OutputError;
use std::path::Path;
use vestib_sim::modal::compare::CrossComparison;
use vestib_sim::modal::study::{ConvergenceRow, ModalRun, ModalStudy, Solved, StudyMesh};
use vestib_sim::scene::ModalScene;

/// One method on one mesh (a row of the frequency table).
pub type ModalRow = ModalRun;

/// The thesis' table: methods x meshes x modes (Hz, 2 decimals).
pub fn frequency_table(title: &str, rows: &[ModalRow]) -> TextTable {
    let n_modes = rows
        .iter()
        .map(|r| r.frequencies_hz.len())
        .max()
        .unwrap_or(0);
    let mut headers: Vec<String> = ["Method", "Mesh", "Nodes", "Elements"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    headers.extend((1..=n_modes).map(|k| format!("Mode {k} (Hz)")));
    headers.push("Time (s)".into());
    let mut t = TextTable {
        title: title.into(),
        headers,
        ..TextTable::default()
    };
    for r in rows {
        let mut cells = vec![
            r.method.clone(),
            r.mesh.clone(),
            r.nodes.to_string(),
            r.elements.to_string(),
        ];
        cells.extend((0..n_modes).map(|k| {
            r.frequencies_hz
                .get(k)
                .map_or(String::new(), |f| format!("{f:.2}"))
        }));
        cells.push(format!("{:.3}", r.wall_s));
        t.row(cells);
    }
    t
}

/// `modes.json`: the rows, and the modes of the reference row (the finest mesh of the
/// first method) as `{"mode", "frequency_hz"}`, with the target mode.
pub fn write_modes_json(
    path: &Path,
    scene: &str,
    rows: &[ModalRow],
    reference: usize,
    target_mode: usize,
) -> Result<(), OutputError> {
    let r = rows.get(reference).ok_or_else(|| OutputError::Invalid {
        path: path.to_path_buf(),
        message: "modes.json: no result rows".into(),
    })?;
    let modes: Vec<serde_json::Value> = r
        .frequencies_hz
        .iter()
        .enumerate()
        .map(|(k, f)| serde_json::json!({"mode": k + 1, "frequency_hz": f}))
        .collect();
    let v = serde_json::json!({
        "scene": scene,
        "method": r.method,
        "mesh": r.mesh,
        "target_mode": target_mode,
        "modes": modes,
        "runs": rows,
    });
    let text = serde_json::to_string_pretty(&v).unwrap_or_default();
    std::fs::write(path, text).map_err(OutputError::write(path))
}

/// Mode shapes of one mesh as a `.vtu`: points (2D at z = 0), cells, the region of
/// each cell, and one displacement vector field per mode (`mode_1`, ...), scaled so
/// the largest displacement is `scale_m`.
pub fn write_modes_vtu(
    path: &Path,
    points: &[[f64; 3]],
    cells: &[(CellKind, Vec<usize>)],
    region: &[f64],
    clamped: &[f64],
    modes: &[Vec<[f64; 3]>],
    scale_m: f64,
) -> Result<(), OutputError> {
    let point_vectors = modes
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let max = m
                .iter()
                .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
                .fold(0.0, f64::max);
            let s = if max > 0.0 { scale_m / max } else { 0.0 };
            (
                format!("mode_{}", k + 1),
                m.iter().map(|u| u.map(|c| c * s)).collect(),
            )
        })
        .collect();
    Grid {
        points: points.to_vec(),
        cells: cells.to_vec(),
        point_vectors,
        point_scalars: vec![("clamped".into(), clamped.to_vec())],
        cell_scalars: vec![("region".into(), region.to_vec())],
    }
    .write(path)
}

/// The cross-comparisons as a table: one row per pair of methods, one column per mode;
/// a cell reads `0.0123` or, when the best-matching mode of the second method has
/// another number, `0.0123 (m4)`.
pub fn cross_table(items: &[CrossComparison]) -> TextTable {
    let n_modes = items.iter().map(|c| c.mode).max().unwrap_or(0);
    let mut headers = vec!["Method A".to_string(), "Method B".to_string()];
    headers.extend((1..=n_modes).map(|k| format!("Mode {k}")));
    let mut t = TextTable {
        title: "Cross-comparison of mode shapes on the finest mesh (thesis eq. 29-30): mean |xi|, modes paired by MAC".into(),
        headers,
        ..TextTable::default()
    };
    let mut pairs: Vec<(&str, &str)> = items.iter().map(|c| (c.a.as_str(), c.b.as_str())).collect();
    pairs.dedup();
    for (a, b) in pairs {
        let mut cells = vec![a.to_string(), b.to_string()];
        for k in 1..=n_modes {
            cells.push(
                items
                    .iter()
                    .find(|c| c.a == a && c.b == b && c.mode == k)
                    .map_or(String::new(), |c| {
                        if c.paired_mode == c.mode {
                            format!("{:.4}", c.mean_xi)
                        } else {
                            format!("{:.4} (m{})", c.mean_xi, c.paired_mode)
                        }
                    }),
            );
        }
        t.row(cells);
    }
    t
}

/// The error against run time over meshes (target mode against the reference).
pub fn convergence_table(study: &ModalStudy) -> TextTable {
    let r = &study.solved[study.reference].run;
    let mut t = TextTable::new(
        &format!(
            "Error against run time (mode {}; reference {} {} = {:.4} Hz)",
            study.target_mode, r.method, r.mesh, study.reference_hz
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
    for c in &study.convergence {
        let ConvergenceRow {
            method,
            mesh,
            nodes,
            frequency_hz,
            relative_error,
            observed_order,
            wall_s,
        } = c;
        t.row(vec![
            method.clone(),
            mesh.clone(),
            nodes.to_string(),
            format!("{frequency_hz:.4}"),
            format!("{relative_error:.3e}"),
            observed_order.map_or(String::new(), |o| format!("{o:.2}")),
            format!("{wall_s:.3}"),
        ]);
    }
    t
}

/// The three tables of a study: frequencies, error against run time, cross-comparison.
pub struct StudyTables {
    /// Natural frequencies, thesis Tables 1-2 layout.
    pub frequencies: TextTable,
    /// Error against run time.
    pub convergence: TextTable,
    /// Cross-comparison on the finest mesh.
    pub cross: TextTable,
}

/// Writes a study into `dir`: frequencies.csv, convergence.csv, cross_comparison.csv,
/// modes.json, and per method on the finest mesh `modes-<method>.vtu` and `.png`.
pub fn write_study(
    dir: &Path,
    scene: &ModalScene,
    input: &Path,
    study: &ModalStudy,
) -> Result<StudyTables, OutputError> {
    let rows = study.runs();
    let title = format!("{}: natural frequencies (Hz)", scene.head.name);
    let tables = StudyTables {
        frequencies: frequency_table(&title, &rows),
        convergence: convergence_table(study),
        cross: cross_table(&study.cross),
    };
    tables.frequencies.write_csv(&dir.join("frequencies.csv"))?;
    tables.convergence.write_csv(&dir.join("convergence.csv"))?;
    tables.cross.write_csv(&dir.join("cross_comparison.csv"))?;
    write_modes_json(
        &dir.join("modes.json"),
        &scene.head.name,
        &rows,
        study.reference,
        study.target_mode,
    )?;
    for s in study.on_finest() {
        let name = file_name(&s.run.method);
        write_solved_vtu(&dir.join(format!("modes-{name}.vtu")), s, 1e-4)?;
        plot_modes(
            &dir.join(format!("modes-{name}.png")),
            &super::plot::figure_title(
                &[input],
                &format!(
                    "{}, {} ({} nodes): mode shapes",
                    s.run.method, s.run.mesh, s.run.nodes
                ),
            ),
            match &s.mesh {
                StudyMesh::D2(m) => ModeMesh::D2(m),
                StudyMesh::D3(m) => ModeMesh::D3(m),
            },
            &s.shapes,
            &s.run.frequencies_hz,
        )?;
    }
    Ok(tables)
}

/// A method's name as a file name: lower case, runs of other characters as one `-`.
fn file_name(method: &str) -> String {
    method
        .to_lowercase()
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .collect::<String>()
        .split('-')
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join("-")
}

/// A solved run's mesh and mode shapes as a `.vtu` ([`write_modes_vtu`]).
fn write_solved_vtu(path: &Path, s: &Solved, scale_m: f64) -> Result<(), OutputError> {
    type Cells = Vec<(CellKind, Vec<usize>)>;
    let flags = |c: &[bool]| {
        c.iter()
            .map(|&b| f64::from(u8::from(b)))
            .collect::<Vec<f64>>()
    };
    let (points, cells, region, clamped): (Vec<[f64; 3]>, Cells, Vec<f64>, Vec<f64>) = match &s.mesh
    {
        StudyMesh::D2(m) => (
            m.nodes.iter().map(|p| [p[0], p[1], 0.0]).collect(),
            m.quads
                .iter()
                .map(|q| (CellKind::Quad, q.to_vec()))
                .collect(),
            m.region.iter().map(|&r| r as f64).collect(),
            flags(&m.clamped),
        ),
        StudyMesh::D3(m) => (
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

/// The JSON `vestib simulate --json` prints for a study.
pub fn study_json(scene: &ModalScene, study: &ModalStudy) -> serde_json::Value {
    let r = &study.solved[study.reference].run;
    serde_json::json!({
        "scene": scene.head.name,
        "runs": study.runs(),
        "target_mode": study.target_mode,
        "reference": {"method": r.method, "mesh": r.mesh, "frequency_hz": study.reference_hz},
        "cross_comparison": study.cross,
        "along_canal_share": study.along_canal_share,
        "cupula_energy_share": study.cupula_energy_share,
        "notes": study.notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use vestib_sim::modal::compare::cross_compare;

    #[test]
    fn table_and_cross_comparison() {
        let rows = vec![
            ModalRow {
                method: "FEM".into(),
                mesh: "M1".into(),
                nodes: 153,
                elements: 131,
                frequencies_hz: vec![57.17, 120.5],
                wall_s: 0.01,
            },
            ModalRow {
                method: "FEM".into(),
                mesh: "M2".into(),
                nodes: 417,
                elements: 382,
                frequencies_hz: vec![54.7],
                wall_s: 0.02,
            },
        ];
        let t = frequency_table("Table 1", &rows).render();
        assert!(
            t.contains("Mode 2 (Hz)") && t.contains("57.17") && t.contains("120.50"),
            "{t}"
        );
        // Modes swapped between the two methods: the table names the paired mode.
        let m1 = vec![[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        let m2 = vec![[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]];
        let cc = cross_compare("A", &[m1.clone(), m2.clone()], "B", &[m2, m1]);
        let t = cross_table(&cc).render();
        assert!(
            t.contains("0.0000 (m2)") && t.contains("0.0000 (m1)"),
            "{t}"
        );
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.json");
        write_modes_json(&p, "s", &rows, 0, 1).unwrap();
        assert_eq!(
            crate::output::tone::frequency_from_result(&p, None).unwrap(),
            (57.17, 1)
        );
    }
}
