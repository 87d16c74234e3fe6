//! Outputs of a free-vibration (modal) study: the frequency table laid out as the
//! thesis' Tables 1 and 2 (one row per method and mesh, one column per mode), as text,
//! CSV and `modes.json` (which `vestib tone` reads), and the mode shapes as VTK for
//! ParaView.

use crate::table::TextTable;
use crate::vtk::{CellKind, Grid};
use serde::Serialize;
use std::path::Path;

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

/// The thesis' cross-comparison of two mode shapes (eq. 29-30): per node
/// xi = |phi_a - phi_b| / |phi_b| of the displacement magnitudes, averaged over the
/// nodes where phi_b is not negligible (above 1e-6 of its largest). The two modes are
/// normalised to unit maximum and given the same sign first.
pub fn cross_comparison(a: &[[f64; 3]], b: &[[f64; 3]]) -> Option<f64> {
    if a.len() != b.len() || a.is_empty() {
        return None;
    }
    let norm = |v: &[[f64; 3]]| {
        let m: Vec<f64> = v
            .iter()
            .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
            .collect();
        let max = m.iter().cloned().fold(0.0, f64::max);
        (m, max)
    };
    let (ma, xa) = norm(a);
    let (mb, xb) = norm(b);
    if xa == 0.0 || xb == 0.0 {
        return None;
    }
    let mut sum = 0.0;
    let mut n = 0usize;
    for (pa, pb) in ma.iter().zip(&mb) {
        let (pa, pb) = (pa / xa, pb / xb);
        if pb > 1e-6 {
            sum += (pa - pb).abs() / pb;
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let a = vec![[0.0, 1.0, 0.0], [0.0, 2.0, 0.0]];
        assert_eq!(cross_comparison(&a, &a), Some(0.0));
        let b = vec![[0.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        // a normalised: 0.5, 1; b: 1, 1 -> (0.5 + 0) / 2.
        assert_eq!(cross_comparison(&a, &b), Some(0.25));
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.json");
        write_modes_json(&p, "s", &rows, 0, 1).unwrap();
        assert_eq!(
            crate::tone::frequency_from_result(&p, None).unwrap(),
            (57.17, 1)
        );
    }
}
