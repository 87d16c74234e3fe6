//! Natural Neighbour Radial Point Interpolation Method (NNRPIM) for free vibration, as
//! the thesis used it (Santos 2019, Contributions IV-V, section 2; Belinha 2014,
//! "Meshless Methods in Biomechanics", Springer, ch. 3; Dinis, Natal Jorge & Belinha
//! 2007, CMAME 196:2009-2028; REFERENCE section 7).
//!
//! * **Connectivity** from the Voronoi diagram of the nodes restricted to the domain
//!   (`voronoi`): an integration point in the Voronoi cell of node `i` is
//!   interpolated by `i`'s *first-degree* influence cell (`i` and its natural
//!   neighbours, "NNRPIM v1", 3-9 nodes in 2D) or *second-degree* cell (adding the
//!   neighbours' neighbours, "v2").
//! * **Integration** on sub-cells of the Voronoi cells. A *piece* is a Voronoi cell
//!   intersected with one background element. 2D: each piece is split into
//!   quadrilaterals `(x_i, midpoint of edge k-1, vertex k, midpoint of edge k)` (the
//!   thesis' Fig. 1c; centred on the piece centroid when the node lies outside the
//!   piece) with `gauss_2d x gauss_2d` Gauss-Legendre points. 3D (default
//!   [`SubCells3::Piece`]): one point at each piece's centroid, weight = its volume.
//!   The thesis' 2D quadrilaterals are exactly the Voronoi cell intersected with the
//!   Delaunay triangles around the node, so a Voronoi cell intersected with the
//!   tetrahedra around the node is their 3D counterpart. [`SubCells3::Pyramids`]
//!   splits each piece further into pyramids from the node to its faces (about 3x the
//!   points; on the 3D cupula M4 the first frequency moves by 0.2 %).
//! * **Shape functions**: radial point interpolation with the multiquadric
//!   `R(r) = (r^2 + c^2)^p`, `p = 1.0001` (not 1: `p = 1` makes the moment matrix
//!   singular) and `c = gamma w` with `gamma = 0.0001` (thesis), and a constant
//!   polynomial basis. They interpolate (`phi_i(x_j) = delta_ij`), so clamped nodes are
//!   removed as in FEM.
//!
//! **The shape parameter, our reading.** The thesis gives "for integration point I with
//! an integration weight w_I, c_I = gamma w_I". We work in the dimensionless local
//! coordinates of the influence cell (lengths divided by its nodal spacing `d_c`, as
//! for RPIM, so the result does not depend on the unit of length) and take as the
//! weight the measure of node `i`'s Voronoi cell in those units (NNRPIM "is in fact a
//! nodal integration scheme": the cell is the node's integration weight). So all points
//! of one cell share one `c` and one factorised moment matrix. With `gamma = 1e-4`,
//! `c^2 ~ 1e-8` against `r^2 ~ 1` between nodes; a test shows the frequencies do not
//! move when `gamma` changes tenfold.

// Index loops over small fixed-size arrays read more clearly than iterator chains here.
#![allow(clippy::needless_range_loop)]

use super::fem::Discretization;
use super::material::Material;
use super::mesh::{Mesh2, Mesh3};
use super::rpim::{assemble_shapes, check_materials, poly_eval, DenseLu, PolyBasis, Triplets};
use super::voronoi::{
    face_centroid, face_vector_area, polygon_area, polygon_centroid, polyhedron_volume_centroid,
    voronoi_2d, voronoi_3d, Piece2, Piece3, Voronoi,
};
use super::ModalError;
use rayon::prelude::*;

/// Which natural neighbours interpolate a point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum InfluenceCell {
    /// The node and its natural neighbours ("NNRPIM v1"). Default.
    #[default]
    First,
    /// Also the natural neighbours of those ("NNRPIM v2").
    Second,
}

/// 3D integration sub-cells of a Voronoi piece.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SubCells3 {
    /// One point per piece (Voronoi cell intersected with a background tetrahedron), at
    /// its centroid. Default.
    #[default]
    Piece,
    /// One pyramid per face of the piece, apex at the node (or the piece centroid),
    /// one point at each pyramid's centroid.
    Pyramids,
}

/// NNRPIM parameters; `Default` gives the thesis' values.
#[derive(Clone, Debug, PartialEq)]
pub struct NnrpimParams {
    /// Influence cells. Default first degree.
    pub influence: InfluenceCell,
    /// Multiquadric exponent. Thesis: 1.0001 (Santos 2019, Contribution V, section 2).
    pub p: f64,
    /// Shape-parameter factor `gamma` in `c = gamma w` (module docs). Thesis: 0.0001.
    pub gamma: f64,
    /// Polynomial augmentation. Thesis: constant.
    pub basis: PolyBasis,
    /// Gauss-Legendre points per direction on each 2D quadrilateral sub-cell (1-4).
    /// Default 1.
    pub gauss_2d: usize,
    /// 3D sub-cells. Default one point per piece.
    pub subcells_3d: SubCells3,
    /// Largest accepted 1-norm condition estimate of a moment matrix (dimensionless
    /// coordinates). Default 1e14.
    pub max_condition: f64,
}

impl Default for NnrpimParams {
    fn default() -> Self {
        NnrpimParams {
            influence: InfluenceCell::First,
            p: 1.0001,
            gamma: 1e-4,
            basis: PolyBasis::Constant,
            gauss_2d: 1,
            subcells_3d: SubCells3::Piece,
            max_condition: 1e14,
        }
    }
}

/// NNRPIM behind the modal models' common trait: the mesh's nodes are the field nodes;
/// its elements only define the domain (and the material of each integration point).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Nnrpim {
    /// Influence cells, radial and polynomial bases, integration, conditioning limit;
    /// the default is the thesis' NNRPIMv1 (first-degree cells, p = 1.0001,
    /// gamma = 1e-4, constant basis).
    pub params: NnrpimParams,
}

/// Integration point: position, weight, material index; grouped by owner node.
type Point<const D: usize> = ([f64; D], f64, usize);

/// Statistics of one NNRPIM discretisation.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct NnrpimStats {
    /// Integration points.
    pub points: usize,
    /// Smallest, mean and largest influence-cell size.
    pub support_min: usize,
    pub support_mean: f64,
    pub support_max: usize,
    /// Largest 1-norm condition estimate of a moment matrix.
    pub max_condition: f64,
}

fn poly_grad<const D: usize>(basis: PolyBasis, xi: &[f64; D], out: &mut [[f64; D]]) {
    for g in out.iter_mut() {
        *g = [0.0; D];
    }
    if basis == PolyBasis::Constant {
        return;
    }
    for k in 0..D {
        out[1 + k][k] = 1.0;
    }
    if basis == PolyBasis::Quadratic {
        let mut t = 1 + D;
        for a in 0..D {
            for b in a..D {
                out[t][a] += xi[b];
                out[t][b] += xi[a];
                t += 1;
            }
        }
    }
}

/// Shape functions of all points of one owner node, appended to the flat buffers.
struct OwnerShapes<const D: usize> {
    sup: Vec<usize>,
    phi: Vec<f64>,
    grad: Vec<[f64; D]>,
    counts: Vec<usize>,
    condition: f64,
}

/// Builds and factorises the moment matrix of node `i`'s influence cell and evaluates
/// the shape functions at `points`.
fn owner_shapes<const D: usize>(
    nodes: &[[f64; D]],
    i: usize,
    support: &[usize],
    cell_measure: f64,
    points: &[Point<D>],
    params: &NnrpimParams,
) -> Result<OwnerShapes<D>, ModalError> {
    let n = support.len();
    let m = params.basis.n_terms(D);
    if n < m + 1 {
        return Err(ModalError::InfluenceCellTooSmall {
            node: i,
            n_nodes: n,
            basis: params.basis,
            dim: D,
        });
    }
    // Local spacing d_c: mean nearest-neighbour distance within the influence cell.
    let mut sum_nn = 0.0;
    for &a in support {
        let mut best = f64::INFINITY;
        for &b in support {
            if a != b {
                let d2: f64 = (0..D).map(|k| (nodes[a][k] - nodes[b][k]).powi(2)).sum();
                best = best.min(d2);
            }
        }
        sum_nn += best.sqrt();
    }
    let dc = sum_nn / n as f64;
    let xi = nodes[i];
    let local: Vec<[f64; D]> = support
        .iter()
        .map(|&a| std::array::from_fn(|k| (nodes[a][k] - xi[k]) / dc))
        .collect();
    let c = params.gamma * cell_measure / dc.powi(D as i32);
    let (c2, p) = (c * c, params.p);
    let nm = n + m;
    let mut lu = DenseLu::default();
    lu.n = nm;
    lu.a = vec![0.0; nm * nm];
    let mut pv = [0.0f64; 16];
    for a in 0..n {
        for b in a..n {
            let r2: f64 = (0..D).map(|k| (local[a][k] - local[b][k]).powi(2)).sum();
            let v = (r2 + c2).powf(p);
            lu.a[a * nm + b] = v;
            lu.a[b * nm + a] = v;
        }
        poly_eval(params.basis, &local[a], &mut pv[..m]);
        for t in 0..m {
            lu.a[a * nm + n + t] = pv[t];
            lu.a[(n + t) * nm + a] = pv[t];
        }
    }
    let gnorm = (0..nm)
        .map(|j| (0..nm).map(|r| lu.a[r * nm + j].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let ill = |condition: f64| ModalError::IllConditionedCell {
        node: i,
        n_nodes: n,
        position_m: xi.to_vec(),
        condition,
        max_condition: params.max_condition,
    };
    if !lu.factor() {
        return Err(ill(f64::INFINITY));
    }
    let (mut s1, mut s2) = (Vec::new(), Vec::new());
    let cond = gnorm * lu.inv_norm1_estimate(&mut s1, &mut s2);
    if !cond.is_finite() || cond > params.max_condition {
        return Err(ill(if cond.is_nan() { f64::INFINITY } else { cond }));
    }
    let mut out = OwnerShapes {
        sup: Vec::with_capacity(points.len() * n),
        phi: Vec::with_capacity(points.len() * n),
        grad: Vec::with_capacity(points.len() * n),
        counts: Vec::with_capacity(points.len()),
        condition: cond,
    };
    let mut rhs = vec![0.0; nm * (D + 1)];
    let mut pg = [[0.0; D]; 16];
    for (x, _, _) in points {
        let xl: [f64; D] = std::array::from_fn(|k| (x[k] - xi[k]) / dc);
        rhs.fill(0.0);
        for a in 0..n {
            let d: [f64; D] = std::array::from_fn(|k| local[a][k] - xl[k]);
            let base: f64 = d.iter().map(|t| t * t).sum::<f64>() + c2;
            rhs[a] = base.powf(p);
            let dr = -2.0 * p * base.powf(p - 1.0);
            for k in 0..D {
                rhs[(k + 1) * nm + a] = dr * d[k];
            }
        }
        poly_eval(params.basis, &xl, &mut pv[..m]);
        poly_grad(params.basis, &xl, &mut pg[..m]);
        for t in 0..m {
            rhs[n + t] = pv[t];
            for k in 0..D {
                rhs[(k + 1) * nm + n + t] = pg[t][k];
            }
        }
        for col in 0..=D {
            lu.solve(&mut rhs[col * nm..(col + 1) * nm]);
        }
        for a in 0..n {
            let g: [f64; D] = std::array::from_fn(|k| rhs[(k + 1) * nm + a] / dc);
            if !rhs[a].is_finite() || g.iter().any(|v| !v.is_finite()) {
                return Err(ill(f64::INFINITY));
            }
            out.sup.push(support[a]);
            out.phi.push(rhs[a]);
            out.grad.push(g);
        }
        out.counts.push(n);
    }
    Ok(out)
}

/// Shape functions at every point and the assembled `(K, M)`.
fn assemble<const D: usize, P: Sync>(
    nodes: &[[f64; D]],
    vor: &Voronoi<P>,
    points_by_owner: &[Vec<Point<D>>],
    materials: &[(f64, f64, f64)],
    params: &NnrpimParams,
) -> Result<(Triplets, Triplets, NnrpimStats), ModalError> {
    let supports: Vec<Vec<usize>> = (0..nodes.len())
        .map(|i| match params.influence {
            InfluenceCell::First => vor.first_degree(i),
            InfluenceCell::Second => vor.second_degree(i),
        })
        .collect();
    let shapes: Vec<OwnerShapes<D>> = (0..nodes.len())
        .into_par_iter()
        .map(|i| {
            owner_shapes(
                nodes,
                i,
                &supports[i],
                vor.cell_measure[i],
                &points_by_owner[i],
                params,
            )
        })
        .collect::<Result<_, _>>()?;
    let np: usize = points_by_owner.iter().map(Vec::len).sum();
    let mut wm = Vec::with_capacity(np);
    let mut start = Vec::with_capacity(np + 1);
    start.push(0);
    let (mut sup, mut phi, mut grad) = (Vec::new(), Vec::new(), Vec::new());
    for (pts, sh) in points_by_owner.iter().zip(&shapes) {
        for (&(_, w, mi), &cnt) in pts.iter().zip(&sh.counts) {
            wm.push((w, mi));
            start.push(start.last().copied().unwrap_or(0) + cnt);
        }
        sup.extend_from_slice(&sh.sup);
        phi.extend_from_slice(&sh.phi);
        grad.extend_from_slice(&sh.grad);
    }
    let sizes: Vec<usize> = supports.iter().map(Vec::len).collect();
    let stats = NnrpimStats {
        points: np,
        support_min: sizes.iter().copied().min().unwrap_or(0),
        support_mean: sizes.iter().sum::<usize>() as f64 / sizes.len().max(1) as f64,
        support_max: sizes.iter().copied().max().unwrap_or(0),
        max_condition: shapes.iter().map(|s| s.condition).fold(0.0, f64::max),
    };
    let (k, m) = assemble_shapes(nodes.len(), &wm, &start, &sup, &phi, &grad, materials);
    Ok((k, m, stats))
}

/// Gauss-Legendre points and weights on [-1, 1], orders 1-4.
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    match n {
        1 => vec![(0.0, 2.0)],
        2 => {
            let g = 1.0 / 3f64.sqrt();
            vec![(-g, 1.0), (g, 1.0)]
        }
        3 => {
            let g = 0.6f64.sqrt();
            vec![(-g, 5.0 / 9.0), (0.0, 8.0 / 9.0), (g, 5.0 / 9.0)]
        }
        _ => {
            let a = (3.0 / 7.0 - 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt();
            let b = (3.0 / 7.0 + 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt();
            let wa = (18.0 + 30f64.sqrt()) / 36.0;
            let wb = (18.0 - 30f64.sqrt()) / 36.0;
            vec![(-b, wb), (-a, wa), (a, wa), (b, wb)]
        }
    }
}

fn inside_polygon(x: &[f64; 2], poly: &[[f64; 2]], tol: f64) -> bool {
    let m = poly.len();
    (0..m).all(|k| {
        let (a, b) = (poly[k], poly[(k + 1) % m]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len = (ex * ex + ey * ey).sqrt();
        // Signed distance to the left of a->b (inside for a CCW polygon).
        (ex * (x[1] - a[1]) - ey * (x[0] - a[0])) / len >= -tol
    })
}

/// The 2D sub-cell integration points of the pieces (module docs), by owner.
fn points_2d(
    nodes: &[[f64; 2]],
    pieces: &[Piece2],
    region: &[u8],
    gauss: usize,
) -> Vec<Vec<Point<2>>> {
    let gl = gauss_legendre(gauss.clamp(1, 4));
    let mut by_owner = vec![Vec::new(); nodes.len()];
    for pc in pieces {
        let poly = &pc.polygon;
        let m = poly.len();
        let scale = pc.area.sqrt();
        let owner = nodes[pc.owner];
        let c = if inside_polygon(&owner, poly, 1e-9 * scale) {
            owner
        } else {
            polygon_centroid(poly)
        };
        let mat = region[pc.cell] as usize;
        let mid = |a: [f64; 2], b: [f64; 2]| [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
        for k in 0..m {
            let v = poly[k];
            let quad = [
                c,
                mid(poly[(k + m - 1) % m], v),
                v,
                mid(v, poly[(k + 1) % m]),
            ];
            let area = polygon_area(&quad);
            if area <= 1e-12 * pc.area {
                continue;
            }
            // Bilinear map of the quad; fall back to one point if it folds anywhere.
            let map = |s: f64, t: f64| {
                let n = [
                    0.25 * (1.0 - s) * (1.0 - t),
                    0.25 * (1.0 + s) * (1.0 - t),
                    0.25 * (1.0 + s) * (1.0 + t),
                    0.25 * (1.0 - s) * (1.0 + t),
                ];
                let ds = [-(1.0 - t), 1.0 - t, 1.0 + t, -(1.0 + t)];
                let dt = [-(1.0 - s), -(1.0 + s), 1.0 + s, 1.0 - s];
                let mut x = [0.0; 2];
                let mut j = [[0.0; 2]; 2];
                for a in 0..4 {
                    for d in 0..2 {
                        x[d] += n[a] * quad[a][d];
                        j[0][d] += 0.25 * ds[a] * quad[a][d];
                        j[1][d] += 0.25 * dt[a] * quad[a][d];
                    }
                }
                (x, j[0][0] * j[1][1] - j[0][1] * j[1][0])
            };
            let pts: Vec<([f64; 2], f64)> = gl
                .iter()
                .flat_map(|&(t, wt)| gl.iter().map(move |&(s, ws)| (s, t, ws * wt)))
                .map(|(s, t, w)| {
                    let (x, det) = map(s, t);
                    (x, w * det)
                })
                .collect();
            if gl.len() > 1 && pts.iter().all(|p| p.1 > 0.0) {
                by_owner[pc.owner].extend(pts.into_iter().map(|(x, w)| (x, w, mat)));
            } else {
                let x = [
                    0.25 * quad.iter().map(|q| q[0]).sum::<f64>(),
                    0.25 * quad.iter().map(|q| q[1]).sum::<f64>(),
                ];
                by_owner[pc.owner].push((x, area, mat));
            }
        }
    }
    by_owner
}

/// The 3D sub-cell integration points of the pieces (module docs), by owner.
fn points_3d(
    nodes: &[[f64; 3]],
    pieces: &[Piece3],
    region: &[u8],
    sub: SubCells3,
) -> Vec<Vec<Point<3>>> {
    let mut by_owner = vec![Vec::new(); nodes.len()];
    for pc in pieces {
        let mat = region[pc.cell] as usize;
        let (vol, cen) = polyhedron_volume_centroid(&pc.faces);
        if sub == SubCells3::Piece {
            by_owner[pc.owner].push((cen, vol, mat));
            continue;
        }
        let owner = nodes[pc.owner];
        let tol = 1e-9 * vol.cbrt();
        let faces: Vec<([f64; 3], [f64; 3])> = pc
            .faces
            .iter()
            .map(|f| (face_vector_area(f), face_centroid(f)))
            .collect();
        let height = |x: &[f64; 3], (a, fc): &([f64; 3], [f64; 3])| {
            let area = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            let d: f64 = (0..3).map(|k| (fc[k] - x[k]) * a[k]).sum::<f64>() / area;
            (area, d)
        };
        let c = if faces.iter().all(|f| height(&owner, f).1 >= -tol) {
            owner
        } else {
            cen
        };
        for f in &faces {
            let (area, h) = height(&c, f);
            let v = area * h / 3.0;
            if v <= 1e-12 * vol {
                continue;
            }
            let x = std::array::from_fn(|k| c[k] + 0.75 * (f.1[k] - c[k]));
            by_owner[pc.owner].push((x, v, mat));
        }
    }
    by_owner
}

fn materials(
    mats: &[Material],
    region: &[u8],
    n_cells: usize,
) -> Result<Vec<(f64, f64, f64)>, ModalError> {
    let m: Vec<(f64, f64, f64)> = mats
        .iter()
        .map(|m| (m.youngs_pa, m.poisson, m.density_kg_m3))
        .collect();
    let cm: Vec<usize> = region.iter().map(|&r| r as usize).collect();
    check_materials(&cm, n_cells, &m)?;
    Ok(m)
}

impl Nnrpim {
    /// `(K, M)` and statistics of a 2D (plane-strain) mesh.
    pub(crate) fn assemble_2d_stats(
        &self,
        mesh: &Mesh2,
        mats: &[Material],
    ) -> Result<(Triplets, Triplets, NnrpimStats), ModalError> {
        let m = materials(mats, &mesh.region, mesh.quads.len())?;
        let vor = voronoi_2d(&mesh.nodes, &mesh.quads)?;
        let pts = points_2d(&mesh.nodes, &vor.pieces, &mesh.region, self.params.gauss_2d);
        assemble(&mesh.nodes, &vor, &pts, &m, &self.params)
    }

    /// `(K, M)` and statistics of a 3D mesh.
    pub(crate) fn assemble_3d_stats(
        &self,
        mesh: &Mesh3,
        mats: &[Material],
    ) -> Result<(Triplets, Triplets, NnrpimStats), ModalError> {
        let m = materials(mats, &mesh.region, mesh.tets.len())?;
        let vor = voronoi_3d(&mesh.nodes, &mesh.tets)?;
        let pts = points_3d(
            &mesh.nodes,
            &vor.pieces,
            &mesh.region,
            self.params.subcells_3d,
        );
        assemble(&mesh.nodes, &vor, &pts, &m, &self.params)
    }
}

impl Discretization for Nnrpim {
    fn name(&self) -> String {
        match self.params.influence {
            InfluenceCell::First => "NNRPIM v1".into(),
            InfluenceCell::Second => "NNRPIM v2".into(),
        }
    }

    fn assemble_2d(
        &self,
        mesh: &Mesh2,
        mats: &[Material],
    ) -> Result<(Triplets, Triplets), ModalError> {
        self.assemble_2d_stats(mesh, mats).map(|(k, m, _)| (k, m))
    }

    fn assemble_3d(
        &self,
        mesh: &Mesh3,
        mats: &[Material],
    ) -> Result<(Triplets, Triplets), ModalError> {
        self.assemble_3d_stats(mesh, mats).map(|(k, m, _)| (k, m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modal::eigen::EigenOptions;
    use crate::modal::fem::{Fem, QuadIntegration};
    use crate::modal::mesh::{box_mesh, mapped_quads, rectangle};
    use crate::modal::{modes_2d, modes_3d};

    fn jittered_mesh() -> Mesh2 {
        let mut mesh = mapped_quads(6, 5, |u, v| [u * 1.2, v]);
        for (k, p) in mesh.nodes.iter_mut().enumerate() {
            let (i, j) = (k % 7, k / 7);
            if i > 0 && i < 6 && j > 0 && j < 5 {
                p[0] += 0.03 * ((k * 7919) % 13) as f64 / 13.0 - 0.015;
                p[1] += 0.03 * ((k * 104729) % 11) as f64 / 11.0 - 0.015;
            }
        }
        mesh
    }

    #[test]
    fn shape_functions_interpolate_and_reproduce() {
        let mesh = jittered_mesh();
        let vor = voronoi_2d(&mesh.nodes, &mesh.quads).unwrap();
        for (basis, influence) in [
            (PolyBasis::Constant, InfluenceCell::First),
            (PolyBasis::Constant, InfluenceCell::Second),
            (PolyBasis::Linear, InfluenceCell::Second),
        ] {
            let params = NnrpimParams {
                basis,
                influence,
                ..NnrpimParams::default()
            };
            let i = 3 * 7 + 3; // an interior node
            let support = match influence {
                InfluenceCell::First => vor.first_degree(i),
                InfluenceCell::Second => vor.second_degree(i),
            };
            // Kronecker delta at the support nodes.
            let at_nodes: Vec<Point<2>> =
                support.iter().map(|&a| (mesh.nodes[a], 1.0, 0)).collect();
            let sh = owner_shapes(
                &mesh.nodes,
                i,
                &support,
                vor.cell_measure[i],
                &at_nodes,
                &params,
            )
            .unwrap();
            let n = support.len();
            for (q, _) in at_nodes.iter().enumerate() {
                for a in 0..n {
                    let want = if a == q { 1.0 } else { 0.0 };
                    let got = sh.phi[q * n + a];
                    assert!(
                        (got - want).abs() < 1e-7,
                        "{basis:?} phi_{a}(x_{q}) = {got}"
                    );
                }
            }
            // Partition of unity (and linear reproduction with the linear basis) at
            // points inside the cell.
            let x0 = mesh.nodes[i];
            let pts: Vec<Point<2>> = [[0.01, 0.02], [-0.03, 0.01], [0.02, -0.04]]
                .iter()
                .map(|d| ([x0[0] + d[0], x0[1] + d[1]], 1.0, 0))
                .collect();
            let sh =
                owner_shapes(&mesh.nodes, i, &support, vor.cell_measure[i], &pts, &params).unwrap();
            for (q, (x, _, _)) in pts.iter().enumerate() {
                let phi = &sh.phi[q * n..(q + 1) * n];
                let grad = &sh.grad[q * n..(q + 1) * n];
                assert!((phi.iter().sum::<f64>() - 1.0).abs() < 1e-8);
                let gsum: f64 = grad.iter().map(|g| g[0].abs() + g[1].abs()).sum();
                let g0: [f64; 2] = [
                    grad.iter().map(|g| g[0]).sum(),
                    grad.iter().map(|g| g[1]).sum(),
                ];
                assert!(g0[0].abs() + g0[1].abs() < 1e-7 * gsum, "{g0:?}");
                if basis == PolyBasis::Linear {
                    // u = 2 + 3 x - y is interpolated exactly, with its gradient.
                    let u = |p: &[f64; 2]| 2.0 + 3.0 * p[0] - p[1];
                    let val: f64 = (0..n).map(|a| phi[a] * u(&mesh.nodes[support[a]])).sum();
                    let gx: f64 = (0..n)
                        .map(|a| grad[a][0] * u(&mesh.nodes[support[a]]))
                        .sum();
                    assert!((val - u(x)).abs() < 1e-7, "{val} vs {}", u(x));
                    assert!((gx - 3.0).abs() < 1e-6, "{gx}");
                }
            }
        }
    }

    #[test]
    fn p_equal_to_one_is_reported_as_singular() {
        // p = 1 exactly: (r^2 + c^2) has rank <= d + 2, so a cell with more nodes
        // cannot be interpolated; the error says so instead of returning garbage.
        let mesh = rectangle(1.0, 0.1, 10, 2);
        let params = NnrpimParams {
            p: 1.0,
            influence: InfluenceCell::Second,
            ..NnrpimParams::default()
        };
        let err = Nnrpim { params }
            .assemble_2d(&mesh, &[Material::cupula()])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("ill-conditioned") && err.contains("p away from 1"),
            "{err}"
        );
    }

    #[test]
    fn gamma_does_not_move_the_frequencies() {
        // The shape parameter c = gamma w only regularises the diagonal (c^2 ~ 1e-8
        // relative); tenfold changes of gamma leave f1 unchanged to 1e-6.
        let mesh = rectangle(1.0, 0.1, 20, 4);
        let mat = [Material {
            youngs_pa: 1000.0,
            poisson: 0.3,
            density_kg_m3: 1.0,
        }];
        let f = |gamma: f64| {
            let d = Nnrpim {
                params: NnrpimParams {
                    gamma,
                    ..NnrpimParams::default()
                },
            };
            modes_2d(&d, &mesh, &mat, 1, EigenOptions::default())
                .unwrap()
                .1
                .freqs_hz[0]
        };
        let (a, b, c) = (f(1e-5), f(1e-4), f(1e-3));
        assert!(
            (a - b).abs() / b < 1e-6 && (c - b).abs() / b < 1e-6,
            "{a} {b} {c}"
        );
    }

    /// Observed orders `log2(e_k / e_{k+1})` of a sequence of errors on meshes halved
    /// in size.
    fn orders(err: &[f64]) -> Vec<f64> {
        err.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
    }

    #[test]
    fn cantilever_converges_to_the_fem_reference() {
        // Plane-strain cantilever 1 x 0.1 (E = 1000, nu = 0.3, rho = 1): NNRPIM v1 and
        // v2 converge to the same first frequency as a 320 x 32 FEM (selective
        // reduced) reference; v2 is an order of magnitude more accurate (thesis).
        let mat = [Material {
            youngs_pa: 1000.0,
            poisson: 0.3,
            density_kg_m3: 1.0,
        }];
        let sri = Fem {
            quad_integration: QuadIntegration::SelectiveReduced,
            ..Fem::default()
        };
        let f_ref = modes_2d(
            &sri,
            &rectangle(1.0, 0.1, 320, 32),
            &mat,
            1,
            EigenOptions::default(),
        )
        .unwrap()
        .1
        .freqs_hz[0];
        for influence in [InfluenceCell::First, InfluenceCell::Second] {
            let d = Nnrpim {
                params: NnrpimParams {
                    influence,
                    ..NnrpimParams::default()
                },
            };
            let err: Vec<f64> = [(20, 2), (40, 4), (80, 8)]
                .iter()
                .map(|&(nx, ny)| {
                    let f = modes_2d(
                        &d,
                        &rectangle(1.0, 0.1, nx, ny),
                        &mat,
                        1,
                        EigenOptions::default(),
                    )
                    .unwrap()
                    .1
                    .freqs_hz[0];
                    (f - f_ref).abs() / f_ref
                })
                .collect();
            let ord = orders(&err);
            println!("{influence:?}: rel errors {err:.3?}, observed orders {ord:.2?}");
            match influence {
                InfluenceCell::First => {
                    assert!(ord.iter().all(|&o| o > 1.5), "{ord:?}");
                    assert!(err[2] < 0.03, "{err:?}");
                }
                InfluenceCell::Second => {
                    assert!(err[0] > err[1] && err[1] > err[2], "{err:?}");
                    assert!(err[2] < 1e-3, "{err:?}");
                }
            }
        }
    }

    #[test]
    fn box_beam_converges_into_the_timoshenko_range() {
        // 3D cantilever 1 x 0.1 x 0.1 (nu = 0.3): the first bending frequency of v2 lies
        // 0-4 % below Euler-Bernoulli (beta L = 1.875104; shear and rotary inertia lower
        // it by 1-3 % at H/L = 0.1); v1 converges to it at about second order.
        let (e, rho, b) = (1000.0f64, 1.0f64, 0.1f64);
        let f_eb =
            1.875104f64.powi(2) * (e * b * b / 12.0 / rho).sqrt() / (2.0 * std::f64::consts::PI);
        let mat = [Material {
            youngs_pa: e,
            poisson: 0.3,
            density_kg_m3: rho,
        }];
        let f1 = |influence, n: usize| {
            let d = Nnrpim {
                params: NnrpimParams {
                    influence,
                    ..NnrpimParams::default()
                },
            };
            let mesh = box_mesh(1.0, b, b, 10 * n, n, n);
            modes_3d(&d, &mesh, &mat, 1, EigenOptions::default())
                .unwrap()
                .1
                .freqs_hz[0]
        };
        let v2 = f1(InfluenceCell::Second, 3);
        let below = 1.0 - v2 / f_eb;
        let v1: Vec<f64> = [2, 4]
            .iter()
            .map(|&n| f1(InfluenceCell::First, n))
            .collect();
        let err: Vec<f64> = v1.iter().map(|f| (f - v2).abs() / v2).collect();
        println!(
            "v2 30x3x3: f1 {v2:.5} Hz, {:.2} % below EB {f_eb:.5} Hz; v1 20x2x2, 40x4x4: {v1:.5?} Hz, \
             rel diff to v2 {err:.3?}, order {:.2}",
            100.0 * below,
            (err[0] / err[1]).log2()
        );
        assert!(below > 0.0 && below < 0.04, "{v2} vs {f_eb}");
        assert!((err[0] / err[1]).log2() > 1.5 && err[1] < 0.1, "{err:?}");
    }

    #[test]
    fn bad_meshes_are_errors() {
        let mut mesh = rectangle(1.0, 0.1, 4, 2);
        mesh.nodes[6] = mesh.nodes[7];
        let err = Nnrpim::default()
            .assemble_2d(&mesh, &[Material::cupula()])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("coincide") || err.contains("degenerate") || err.contains("convex"),
            "{err}"
        );
        let mesh = rectangle(1.0, 0.1, 4, 2);
        let err = Nnrpim::default()
            .assemble_2d(&mesh, &[])
            .unwrap_err()
            .to_string();
        assert!(err.contains("material"), "{err}");
    }
}
