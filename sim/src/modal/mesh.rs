//! Meshes for the modal models: 4-node quadrilaterals in 2D, 4-node tetrahedra in 3D,
//! each element tagged with a region (index into a material list), each node flagged
//! clamped or free. Structured generators for verification.

/// A 2D mesh of 4-node quadrilaterals (nodes counter-clockwise), coordinates in m.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh2 {
    /// Node coordinates `[x, y]`, m.
    pub nodes: Vec<[f64; 2]>,
    /// Element connectivity, counter-clockwise.
    pub quads: Vec<[usize; 4]>,
    /// Per element: index into the material list.
    pub region: Vec<u8>,
    /// Per node: both displacement components fixed to zero.
    pub clamped: Vec<bool>,
}

/// A 3D mesh of 4-node tetrahedra, coordinates in m.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh3 {
    /// Node coordinates `[x, y, z]`, m.
    pub nodes: Vec<[f64; 3]>,
    /// Element connectivity (either orientation).
    pub tets: Vec<[usize; 4]>,
    /// Per element: index into the material list.
    pub region: Vec<u8>,
    /// Per node: all three displacement components fixed to zero.
    pub clamped: Vec<bool>,
}

impl Mesh2 {
    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }
}

impl Mesh3 {
    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }
}

/// Node index of grid point `(i, j)` in an `(nx + 1) x (ny + 1)` grid, x fastest.
pub(crate) fn grid_index_2d(i: usize, j: usize, nx: usize) -> usize {
    j * (nx + 1) + i
}

/// Structured `nx x ny` quad mesh mapped from the unit square `(u, v)` by `map`;
/// nodes x-fastest (`index = j (nx + 1) + i`), region 0, nothing clamped.
pub(crate) fn mapped_quads(nx: usize, ny: usize, map: impl Fn(f64, f64) -> [f64; 2]) -> Mesh2 {
    let mut nodes = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            nodes.push(map(i as f64 / nx as f64, j as f64 / ny as f64));
        }
    }
    let mut quads = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            quads.push([
                grid_index_2d(i, j, nx),
                grid_index_2d(i + 1, j, nx),
                grid_index_2d(i + 1, j + 1, nx),
                grid_index_2d(i, j + 1, nx),
            ]);
        }
    }
    let n = nodes.len();
    Mesh2 {
        nodes,
        region: vec![0; quads.len()],
        quads,
        clamped: vec![false; n],
    }
}

/// Rectangle `[0, lx] x [0, ly]`, m, with `nx x ny` quads, the `x = 0` edge clamped
/// (a cantilever). Nodes x-fastest: `index = j (nx + 1) + i`.
pub fn rectangle(lx_m: f64, ly_m: f64, nx: usize, ny: usize) -> Mesh2 {
    let mut mesh = mapped_quads(nx, ny, |u, v| [u * lx_m, v * ly_m]);
    for (c, p) in mesh.clamped.iter_mut().zip(&mesh.nodes) {
        *c = p[0] == 0.0;
    }
    mesh
}

/// Node index of grid point `(i, j, k)` in an `(nx + 1)(ny + 1)(nz + 1)` grid.
pub(crate) fn grid_index_3d(i: usize, j: usize, k: usize, nx: usize, ny: usize) -> usize {
    (k * (ny + 1) + j) * (nx + 1) + i
}

/// Structured `nx x ny x nz` hexahedra, each split into 6 tetrahedra (Kuhn's
/// subdivision: every tet follows a monotone path from the hex's lowest to highest
/// corner, so every face diagonal runs from a face's lowest to highest corner in all
/// hexes and the mesh is conforming), mapped from the unit cube by `map`. Region 0,
/// nothing clamped.
pub(crate) fn mapped_tets(
    nx: usize,
    ny: usize,
    nz: usize,
    map: impl Fn(f64, f64, f64) -> [f64; 3],
) -> Mesh3 {
    let mut nodes = Vec::with_capacity((nx + 1) * (ny + 1) * (nz + 1));
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                nodes.push(map(
                    i as f64 / nx as f64,
                    j as f64 / ny as f64,
                    k as f64 / nz as f64,
                ));
            }
        }
    }
    const PERMS: [[usize; 3]; 6] = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let mut tets = Vec::with_capacity(6 * nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                for perm in PERMS {
                    let mut c = [i, j, k];
                    let mut tet = [grid_index_3d(c[0], c[1], c[2], nx, ny); 4];
                    for (s, &axis) in perm.iter().enumerate() {
                        c[axis] += 1;
                        tet[s + 1] = grid_index_3d(c[0], c[1], c[2], nx, ny);
                    }
                    tets.push(tet);
                }
            }
        }
    }
    let n = nodes.len();
    Mesh3 {
        nodes,
        region: vec![0; tets.len()],
        tets,
        clamped: vec![false; n],
    }
}

/// Box `[0, lx] x [0, ly] x [0, lz]`, m, `nx x ny x nz` hexes of 6 tets each, the
/// `x = 0` face clamped.
pub fn box_mesh(lx_m: f64, ly_m: f64, lz_m: f64, nx: usize, ny: usize, nz: usize) -> Mesh3 {
    let mut mesh = mapped_tets(nx, ny, nz, |u, v, w| [u * lx_m, v * ly_m, w * lz_m]);
    for (c, p) in mesh.clamped.iter_mut().zip(&mesh.nodes) {
        *c = p[0] == 0.0;
    }
    mesh
}
