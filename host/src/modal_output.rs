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

/// Modal assurance criterion of two mode shapes, `(a . b)^2 / ((a . a)(b . b))`: 1 for
/// the same shape (up to scale and sign), 0 for orthogonal ones.
pub fn mac(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let dot = |x: &[[f64; 3]], y: &[[f64; 3]]| -> f64 {
        x.iter()
            .zip(y)
            .map(|(u, v)| u[0] * v[0] + u[1] * v[1] + u[2] * v[2])
            .sum()
    };
    let (ab, aa, bb) = (dot(a, b), dot(a, a), dot(b, b));
    if aa == 0.0 || bb == 0.0 {
        return 0.0;
    }
    ab * ab / (aa * bb)
}

/// Mode `mode` (1-based) of method `a` against the mode of method `b` that matches it
/// best (largest MAC), with the thesis' mean |xi| (eq. 29-30).
#[derive(Clone, Debug, Serialize)]
pub struct CrossComparison {
    pub a: String,
    pub b: String,
    pub mode: usize,
    /// The matching mode of `b` (1-based); differs from `mode` when the methods order
    /// close modes differently.
    pub paired_mode: usize,
    pub mac: f64,
    pub mean_xi: f64,
}

/// Cross-compares every mode of `a` with its best match among the modes of `b`.
pub fn cross_compare(
    a_name: &str,
    a: &[Vec<[f64; 3]>],
    b_name: &str,
    b: &[Vec<[f64; 3]>],
) -> Vec<CrossComparison> {
    a.iter()
        .enumerate()
        .filter_map(|(m, sa)| {
            let (j, best) = b
                .iter()
                .enumerate()
                .map(|(j, sb)| (j, mac(sa, sb)))
                .max_by(|x, y| x.1.total_cmp(&y.1))?;
            let xi = cross_comparison(sa, &b[j])?;
            Some(CrossComparison {
                a: a_name.into(),
                b: b_name.into(),
                mode: m + 1,
                paired_mode: j + 1,
                mac: best,
                mean_xi: xi,
            })
        })
        .collect()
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
        // MAC pairs swapped modes: b's second mode is a's first.
        let m1 = vec![[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        let m2 = vec![[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]];
        assert_eq!(
            mac(
                &m1,
                &m1.iter().map(|u| u.map(|c| -3.0 * c)).collect::<Vec<_>>()
            ),
            1.0
        );
        assert_eq!(mac(&m1, &m2), 0.0);
        let cc = cross_compare("A", &[m1.clone(), m2.clone()], "B", &[m2, m1]);
        assert_eq!((cc[0].paired_mode, cc[1].paired_mode), (2, 1));
        assert_eq!((cc[0].mean_xi, cc[0].mac), (0.0, 1.0));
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
