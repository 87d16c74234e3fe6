//! VTK XML unstructured grids (`.vtu`, ASCII) for ParaView: points, cells (quads,
//! triangles, tetrahedra, hexahedra), point vectors (mode shapes as displacements,
//! "Warp By Vector" in ParaView animates them) and point/cell scalars. Format: VTK file
//! formats, "UnstructuredGrid" XML (Kitware, VTK User's Guide 11th ed., ch. 19).

use super::OutputError;
use std::fmt::Write as _;
use std::path::Path;

/// VTK cell types used here.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellKind {
    /// A point (particle clouds).
    Vertex = 1,
    /// A 3-node triangle.
    Triangle = 5,
    /// A 4-node quadrilateral.
    Quad = 9,
    /// A 4-node tetrahedron.
    Tetra = 10,
    /// An 8-node hexahedron.
    Hexahedron = 12,
}

impl CellKind {
    fn nodes(self) -> usize {
        match self {
            CellKind::Vertex => 1,
            CellKind::Triangle => 3,
            CellKind::Quad | CellKind::Tetra => 4,
            CellKind::Hexahedron => 8,
        }
    }
}

/// An unstructured grid with data.
#[derive(Clone, Debug, Default)]
pub struct Grid {
    /// Points, m (2D meshes have z = 0).
    pub points: Vec<[f64; 3]>,
    /// Cells: their kind and point indices.
    pub cells: Vec<(CellKind, Vec<usize>)>,
    /// Named point vectors (e.g. `mode_1` displacements).
    pub point_vectors: Vec<(String, Vec<[f64; 3]>)>,
    /// Named point scalars.
    pub point_scalars: Vec<(String, Vec<f64>)>,
    /// Named cell scalars (e.g. the region: cupula, endolymph, otoconium).
    pub cell_scalars: Vec<(String, Vec<f64>)>,
}

impl Grid {
    /// Checks the sizes and indices, then writes `path`.
    pub fn write(&self, path: &Path) -> Result<(), OutputError> {
        self.check().map_err(|message| OutputError::Invalid {
            path: path.to_path_buf(),
            message,
        })?;
        std::fs::write(path, self.to_xml()).map_err(OutputError::write(path))
    }

    /// Every cell's node count and indices, and every field's length.
    fn check(&self) -> Result<(), String> {
        let np = self.points.len();
        for (i, (k, c)) in self.cells.iter().enumerate() {
            if c.len() != k.nodes() {
                return Err(format!(
                    "vtu: cell {i} ({k:?}) has {} nodes, expected {}",
                    c.len(),
                    k.nodes()
                ));
            }
            if let Some(&bad) = c.iter().find(|&&n| n >= np) {
                return Err(format!(
                    "vtu: cell {i} refers to point {bad}, but there are {np} points"
                ));
            }
        }
        let fields = self
            .point_vectors
            .iter()
            .map(|(n, v)| ("point vector", n, v.len(), np))
            .chain(
                self.point_scalars
                    .iter()
                    .map(|(n, v)| ("point scalar", n, v.len(), np)),
            )
            .chain(
                self.cell_scalars
                    .iter()
                    .map(|(n, v)| ("cell scalar", n, v.len(), self.cells.len())),
            );
        for (kind, name, len, want) in fields {
            if len != want {
                let of = if kind == "cell scalar" {
                    "cells"
                } else {
                    "points"
                };
                return Err(format!(
                    "vtu: {kind} `{name}` has {len} values for {want} {of}"
                ));
            }
        }
        Ok(())
    }

    /// The file's text. Numbers use Rust's shortest round-trip format.
    pub fn to_xml(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "<?xml version=\"1.0\"?>");
        let _ = writeln!(
            s,
            "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">"
        );
        let _ = writeln!(s, "<UnstructuredGrid>");
        let _ = writeln!(
            s,
            "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
            self.points.len(),
            self.cells.len()
        );
        let vec3 = |s: &mut String, name: &str, v: &[[f64; 3]]| {
            let _ = writeln!(
                s,
                "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"ascii\">"
            );
            for p in v {
                let _ = writeln!(s, "{} {} {}", p[0], p[1], p[2]);
            }
            let _ = writeln!(s, "</DataArray>");
        };
        let scalar = |s: &mut String, name: &str, v: &[f64]| {
            let _ = writeln!(
                s,
                "<DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">"
            );
            for x in v {
                let _ = writeln!(s, "{x}");
            }
            let _ = writeln!(s, "</DataArray>");
        };
        let _ = writeln!(s, "<PointData>");
        for (n, v) in &self.point_vectors {
            vec3(&mut s, n, v);
        }
        for (n, v) in &self.point_scalars {
            scalar(&mut s, n, v);
        }
        let _ = writeln!(s, "</PointData>");
        let _ = writeln!(s, "<CellData>");
        for (n, v) in &self.cell_scalars {
            scalar(&mut s, n, v);
        }
        let _ = writeln!(s, "</CellData>");
        let _ = writeln!(s, "<Points>");
        vec3(&mut s, "Points", &self.points);
        let _ = writeln!(s, "</Points>");
        let _ = writeln!(s, "<Cells>");
        let _ = writeln!(
            s,
            "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
        );
        for (_, c) in &self.cells {
            let line: Vec<String> = c.iter().map(|n| n.to_string()).collect();
            let _ = writeln!(s, "{}", line.join(" "));
        }
        let _ = writeln!(s, "</DataArray>");
        let _ = writeln!(
            s,
            "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">"
        );
        let mut off = 0;
        for (_, c) in &self.cells {
            off += c.len();
            let _ = writeln!(s, "{off}");
        }
        let _ = writeln!(s, "</DataArray>");
        let _ = writeln!(
            s,
            "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">"
        );
        for (k, _) in &self.cells {
            let _ = writeln!(s, "{}", *k as u8);
        }
        let _ = writeln!(s, "</DataArray>");
        let _ = writeln!(s, "</Cells>");
        let _ = writeln!(s, "</Piece>");
        let _ = writeln!(s, "</UnstructuredGrid>");
        let _ = writeln!(s, "</VTKFile>");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_two_quad_grid_with_a_mode() {
        let g = Grid {
            points: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [2.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
                [2.0, 1.0, 0.0],
            ],
            cells: vec![
                (CellKind::Quad, vec![0, 1, 4, 3]),
                (CellKind::Quad, vec![1, 2, 5, 4]),
            ],
            point_vectors: vec![("mode_1".into(), vec![[0.0, 0.5, 0.0]; 6])],
            point_scalars: vec![],
            cell_scalars: vec![("region".into(), vec![0.0, 1.0])],
        };
        let x = g.to_xml();
        assert!(x.contains("NumberOfPoints=\"6\" NumberOfCells=\"2\""));
        assert!(x.contains("0 1 4 3\n1 2 5 4\n"));
        assert!(x.contains("Name=\"offsets\" format=\"ascii\">\n4\n8\n"));
        assert!(x.contains("Name=\"types\" format=\"ascii\">\n9\n9\n"));
        assert!(x.contains("Name=\"mode_1\" NumberOfComponents=\"3\""));
        // Every opened DataArray is closed.
        assert_eq!(
            x.matches("<DataArray").count(),
            x.matches("</DataArray>").count()
        );
        let mut bad = g.clone();
        bad.cells[1].1[2] = 9;
        let dir = tempfile::tempdir().unwrap();
        let e = bad
            .write(&dir.path().join("g.vtu"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("cell 1 refers to point 9, but there are 6 points"),
            "{e}"
        );
    }
}
