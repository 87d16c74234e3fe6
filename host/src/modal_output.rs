//! Outputs of a free-vibration (modal) study: the frequency table laid out as the
//! thesis' Tables 1 and 2 (one row per method and mesh, one column per mode), as text,
//! CSV and `modes.json` (which `vestib tone` reads), and the mode shapes as VTK for
//! ParaView.

use crate::table::TextTable;
use crate::vtk::{CellKind, Grid};
use serde::Serialize;
use std::path::Path;
use vestib_sim::modal::compare::CrossComparison;

/// One method on one mesh.
#[derive(Clone, Debug, Serialize)]
pub struct ModalRow {
    /// `FEM`, `RPIM`, ...
    pub method: String,
    /// `M1`..`M4`, or a refinement label.
    pub mesh: String,
    pub nodes: usize,
    pub elements: usize,
    pub frequencies_hz: Vec<f64>,
    /// Assembly + eigen solve, s.
    pub wall_s: f64,
}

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
) -> Result<(), String> {
    let r = rows
        .get(reference)
        .ok_or_else(|| "modes.json: no result rows".to_string())?;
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
    std::fs::write(
        path,
        serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?,
    )
    .map_err(|e| format!("{}: {e}", path.display()))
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
) -> Result<(), String> {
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
            crate::tone::frequency_from_result(&p, None).unwrap(),
            (57.17, 1)
        );
    }
}
