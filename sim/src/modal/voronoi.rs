//! The Voronoi diagram of a node cloud restricted to a domain, in 2D and 3D, for the
//! natural neighbour radial point interpolation method (NNRPIM; Belinha 2014,
//! "Meshless Methods in Biomechanics", Springer, ch. 3; Dinis, Natal Jorge & Belinha
//! 2007, CMAME 196:2009-2028).
//!
//! The domain is given as a union of convex cells: the background mesh's
//! quadrilaterals (2D) or tetrahedra (3D). The Voronoi cell of node `i` restricted to
//! the domain is the union, over the background cells, of the convex *pieces*
//! `cell ∩ {x : |x - x_i| <= |x - x_j| for all j}`. Each piece is computed by clipping
//! the background cell with the bisector half-spaces of the nodes that can matter,
//! which is exact for non-convex domains (the cupula's crista bump) and gives every
//! piece the material of its background cell.
//!
//! Candidate nodes of a background cell with centroid `g` and radius `r` (largest
//! centroid-to-corner distance): a point `y` of the cell belongs to node `i` only if
//! `|x_i - g| <= d_min + 2 r`, and the bisector of `i` and `j` can cut the cell only if
//! `|x_j - g| < |x_i - g| + 2 r`; so all nodes within `d_min + 4 r` of `g` are
//! gathered, and nothing outside that ball can change a piece.
//!
//! Natural neighbours: `i` and `j` are natural neighbours when their restricted cells
//! share an edge (2D) or face (3D) of positive measure (above `1e-9` of the cell size,
//! so the zero-length edges of co-circular nodes on a regular grid do not count). The
//! relation is made symmetric.
//!
//! Points are `[f64; D]` arrays like the rest of the modal code (meshes, RPIM supports),
//! which is generic over the dimension; the three small helpers below (`sub`, `dot`,
//! `cross`) serve that generic code, not the simulator's 3-D kinematics
//! ([`crate::math`]).

use super::rpim::NodeGrid;
use rayon::prelude::*;

/// Relative tolerance of the clipping predicates (fraction of the background cell's
/// radius).
const EPS_REL: f64 = 1e-10;
/// Shared edge length (2D) or face area (3D, as its square root) below which two cells
/// are not natural neighbours, as a fraction of the background cell's radius.
const NEIGHBOUR_REL: f64 = 1e-9;

/// What generated an edge (2D) or face (3D) of a piece.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Label {
    /// The background cell's boundary.
    Cell,
    /// The bisector between the owner and this node.
    Bisector(usize),
}

/// A convex piece of a restricted Voronoi cell in 2D: a counter-clockwise polygon.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Piece2 {
    /// The node whose Voronoi cell this piece belongs to.
    pub owner: usize,
    /// The background cell (quad) that contains the piece.
    pub cell: usize,
    /// Vertices, counter-clockwise.
    pub polygon: Vec<[f64; 2]>,
    /// Area, m^2.
    pub area: f64,
}

/// A convex piece of a restricted Voronoi cell in 3D: a polyhedron given by its faces,
/// each face's vertices counter-clockwise seen from outside.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Piece3 {
    /// The node whose Voronoi cell this piece belongs to.
    pub owner: usize,
    /// The background cell (tetrahedron) that contains the piece.
    pub cell: usize,
    /// Faces, each counter-clockwise seen from outside.
    pub faces: Vec<Vec<[f64; 3]>>,
    /// Volume, m^3.
    pub volume: f64,
}

/// A restricted Voronoi diagram: the pieces of every node's cell and the natural
/// neighbours.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Voronoi<P> {
    /// All pieces, grouped by background cell, then by owner.
    pub pieces: Vec<P>,
    /// `neighbours[i]`: the natural neighbours of node `i`, sorted, without `i`.
    pub neighbours: Vec<Vec<usize>>,
    /// Measure (area or volume) of each node's restricted cell: the nodal integration
    /// weight.
    pub cell_measure: Vec<f64>,
}

impl<P> Voronoi<P> {
    /// First-degree influence cell of node `i`: `i` and its natural neighbours, sorted.
    pub(crate) fn first_degree(&self, i: usize) -> Vec<usize> {
        let mut s = self.neighbours[i].clone();
        s.push(i);
        s.sort_unstable();
        s
    }

    /// Second-degree influence cell of node `i`: the first-degree cell and the natural
    /// neighbours of its members, sorted.
    pub(crate) fn second_degree(&self, i: usize) -> Vec<usize> {
        let mut s = self.first_degree(i);
        for &j in &self.neighbours[i] {
            s.extend_from_slice(&self.neighbours[j]);
        }
        s.sort_unstable();
        s.dedup();
        s
    }
}

/// Why a restricted Voronoi diagram could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum VoronoiError {
    /// A background cell has zero or non-finite area (2D) or volume (3D).
    DegenerateCell {
        /// The cell's index.
        cell: usize,
        /// The space dimension, 2 or 3.
        dim: usize,
        /// Its area, m^2, or volume, m^3.
        measure: f64,
    },
    /// A background quadrilateral is not strictly convex.
    NotConvex {
        /// The cell's index.
        cell: usize,
    },
    /// A background cell references a node that does not exist.
    MissingNode {
        /// The cell's index.
        cell: usize,
        /// The node it references.
        node: usize,
        /// How many nodes there are.
        n_nodes: usize,
    },
    /// Two nodes coincide.
    DuplicateNodes([usize; 2]),
    /// A node's restricted cell is empty (the node lies outside the meshed domain).
    EmptyCell {
        /// The node's index.
        node: usize,
    },
    /// The pieces do not tile a background cell (numerical trouble); `rel_error` is the
    /// relative area/volume mismatch.
    Tiling {
        /// The background cell's index.
        cell: usize,
        /// `|sum of pieces - cell| / cell` of the area (2D) or volume (3D).
        rel_error: f64,
    },
}

impl std::fmt::Display for VoronoiError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            VoronoiError::DegenerateCell { cell, dim, measure } => {
                let what = if *dim == 2 { "area" } else { "volume" };
                write!(
                    f,
                    "Voronoi: background cell {cell}: zero or non-finite {what} {measure:e}"
                )
            }
            VoronoiError::NotConvex { cell } => write!(
                f,
                "Voronoi: background cell {cell}: the quadrilateral is not strictly convex; \
                 split it into triangles or remesh"
            ),
            VoronoiError::MissingNode {
                cell,
                node,
                n_nodes,
            } => write!(
                f,
                "Voronoi: background cell {cell}: references node {node} (only {n_nodes} nodes)"
            ),
            VoronoiError::DuplicateNodes([a, b]) => write!(
                f,
                "Voronoi: nodes {a} and {b} coincide; merge or remove duplicate nodes"
            ),
            VoronoiError::EmptyCell { node } => write!(
                f,
                "Voronoi: node {node} owns no part of the domain (it lies outside the \
                 background mesh); remove it or mesh the region it belongs to"
            ),
            VoronoiError::Tiling { cell, rel_error } => write!(
                f,
                "Voronoi: the pieces of background cell {cell} miss {rel_error:.2e} of its \
                 measure; the node cloud is probably degenerate there"
            ),
        }
    }
}

impl std::error::Error for VoronoiError {}

fn sub<const D: usize>(a: &[f64; D], b: &[f64; D]) -> [f64; D] {
    std::array::from_fn(|k| a[k] - b[k])
}

fn dot<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    (0..D).map(|k| a[k] * b[k]).sum()
}

fn dist2<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    let d = sub(a, b);
    dot(&d, &d)
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The candidate nodes of a background cell, nearest first, and the cell's centroid
/// and radius.
#[derive(Default)]
struct Candidates {
    near: Vec<(f64, usize)>, // (distance to centroid, node)
}

fn gather<const D: usize>(
    grid: &NodeGrid<'_, D>,
    corners: &[[f64; D]],
    out: &mut Candidates,
    scratch: &mut Vec<(f64, usize)>,
) -> ([f64; D], f64) {
    let n = corners.len() as f64;
    let g: [f64; D] = std::array::from_fn(|k| corners.iter().map(|c| c[k]).sum::<f64>() / n);
    let r = corners
        .iter()
        .map(|c| dist2(c, &g).sqrt())
        .fold(0.0, f64::max);
    grid.nearest(&g, 1, scratch);
    let d_min = scratch.first().map_or(0.0, |e| e.0.sqrt());
    // Slightly beyond the bound so that round-off cannot drop a node on it.
    grid.within(&g, (d_min + 4.0 * r) * (1.0 + 1e-9), scratch);
    out.near.clear();
    out.near
        .extend(scratch.iter().map(|&(d2, i)| (d2.sqrt(), i)));
    (g, r)
}

// ---------------------------------------------------------------------------------------
// 2D
// ---------------------------------------------------------------------------------------

/// Signed area of a polygon (counter-clockwise positive).
pub(crate) fn polygon_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|k| {
            let (a, b) = (p[k], p[(k + 1) % n]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum::<f64>()
        * 0.5
}

/// Area centroid of a polygon.
pub(crate) fn polygon_centroid(p: &[[f64; 2]]) -> [f64; 2] {
    let n = p.len();
    let (mut cx, mut cy, mut a2) = (0.0, 0.0, 0.0);
    let o = p[0];
    for k in 1..n.saturating_sub(1) {
        let (b, c) = (sub(&p[k], &o), sub(&p[k + 1], &o));
        let w = b[0] * c[1] - b[1] * c[0];
        cx += w * (b[0] + c[0]) / 3.0;
        cy += w * (b[1] + c[1]) / 3.0;
        a2 += w;
    }
    if a2 == 0.0 {
        let m = p.len() as f64;
        return [
            p.iter().map(|v| v[0]).sum::<f64>() / m,
            p.iter().map(|v| v[1]).sum::<f64>() / m,
        ];
    }
    [o[0] + cx / a2, o[1] + cy / a2]
}

/// Clips a labelled polygon (vertex `k` carries the label of edge `k -> k+1`) to
/// `n . x <= b`. Returns whether anything was cut.
fn clip_polygon(
    poly: &mut Vec<([f64; 2], Label)>,
    n: [f64; 2],
    b: f64,
    eps: f64,
    label: Label,
    out: &mut Vec<([f64; 2], Label)>,
) -> bool {
    if poly.iter().all(|(v, _)| dot(&n, v) - b <= eps) {
        return false;
    }
    out.clear();
    let m = poly.len();
    for k in 0..m {
        let (cur, lc) = poly[k];
        let (nxt, _) = poly[(k + 1) % m];
        let dc = dot(&n, &cur) - b;
        let dn = dot(&n, &nxt) - b;
        let cin = dc <= eps;
        let nin = dn <= eps;
        if cin {
            if nin {
                out.push((cur, lc));
            } else {
                // Leaving: keep cur (edge continues to the crossing), then the cut edge.
                out.push((cur, lc));
                if dc < -eps {
                    let t = dc / (dc - dn);
                    let x = [
                        cur[0] + t * (nxt[0] - cur[0]),
                        cur[1] + t * (nxt[1] - cur[1]),
                    ];
                    out.push((x, label));
                } else {
                    // cur lies on the line: the cut edge starts at cur.
                    out.last_mut().expect("just pushed").1 = label;
                }
            }
        } else if nin && dn < -eps {
            // Entering: the crossing starts the rest of this edge.
            let t = dc / (dc - dn);
            let x = [
                cur[0] + t * (nxt[0] - cur[0]),
                cur[1] + t * (nxt[1] - cur[1]),
            ];
            out.push((x, lc));
        }
    }
    std::mem::swap(poly, out);
    true
}

/// The restricted Voronoi diagram of `nodes` over the union of the convex quads
/// `quads` (corners in either orientation).
pub(crate) fn voronoi_2d(
    nodes: &[[f64; 2]],
    quads: &[[usize; 4]],
) -> Result<Voronoi<Piece2>, VoronoiError> {
    check_nodes(nodes)?;
    let grid = NodeGrid::new(nodes);
    let per_cell: Vec<CellPieces<Piece2>> = quads
        .par_iter()
        .enumerate()
        .map_init(Scratch::default, |st, (e, q)| {
            cell_2d(nodes, &grid, e, q, st)
        })
        .collect::<Result<_, _>>()?;
    let (pieces, pairs) = flatten(per_cell);
    finish(nodes.len(), pieces, pairs, |p: &Piece2| (p.owner, p.area))
}

/// The pieces of one background cell and the natural-neighbour pairs they show.
type CellPieces<P> = (Vec<P>, Vec<(usize, usize)>);

/// Per-thread buffers of the cell loops.
#[derive(Default)]
struct Scratch {
    cand: Candidates,
    near: Vec<(f64, usize)>,
    poly: Vec<([f64; 2], Label)>,
    tmp: Vec<([f64; 2], Label)>,
}

fn flatten<P>(per_cell: Vec<CellPieces<P>>) -> CellPieces<P> {
    let mut pieces = Vec::new();
    let mut pairs = Vec::new();
    for (p, q) in per_cell {
        pieces.extend(p);
        pairs.extend(q);
    }
    (pieces, pairs)
}

/// The pieces of one background quad and the natural-neighbour pairs they show.
fn cell_2d(
    nodes: &[[f64; 2]],
    grid: &NodeGrid<'_, 2>,
    e: usize,
    q: &[usize; 4],
    st: &mut Scratch,
) -> Result<CellPieces<Piece2>, VoronoiError> {
    let mut pieces = Vec::new();
    let mut pairs = Vec::new();
    let Scratch {
        cand,
        near,
        poly,
        tmp,
    } = st;
    let mut corners: Vec<[f64; 2]> = corners(nodes, e, q)?.to_vec();
    let area = polygon_area(&corners);
    if area < 0.0 {
        corners.reverse();
    }
    let area = area.abs();
    let (_, r) = gather(grid, &corners, cand, near);
    if area.is_nan() || area <= 1e-14 * r * r {
        return Err(VoronoiError::DegenerateCell {
            cell: e,
            dim: 2,
            measure: area,
        });
    }
    for k in 0..4 {
        let (a, b, c) = (corners[k], corners[(k + 1) % 4], corners[(k + 2) % 4]);
        let (u, v) = (sub(&b, &a), sub(&c, &b));
        if u[0] * v[1] - u[1] * v[0] <= 0.0 {
            return Err(VoronoiError::NotConvex { cell: e });
        }
    }
    let eps = EPS_REL * r;
    let d_min = cand.near[0].0;
    let mut covered = 0.0;
    for (ci, &(di, i)) in cand.near.iter().enumerate() {
        if di > d_min + 2.0 * r {
            break;
        }
        poly.clear();
        poly.extend(corners.iter().map(|&v| (v, Label::Cell)));
        let xi = nodes[i];
        let mut empty = false;
        for (cj, &(dj, j)) in cand.near.iter().enumerate() {
            if cj == ci {
                continue;
            }
            if dj > di + 2.0 * r {
                break;
            }
            let xj = nodes[j];
            let n = sub(&xj, &xi);
            let mid = [0.5 * (xi[0] + xj[0]), 0.5 * (xi[1] + xj[1])];
            // Scale the predicate to a distance.
            let nn = dot(&n, &n).sqrt();
            let (n, bb) = ([n[0] / nn, n[1] / nn], dot(&n, &mid) / nn);
            if clip_polygon(poly, n, bb, eps, Label::Bisector(j), tmp) && poly.len() < 3 {
                empty = true;
                break;
            }
        }
        if empty {
            continue;
        }
        let pts: Vec<[f64; 2]> = poly.iter().map(|p| p.0).collect();
        let a = polygon_area(&pts);
        if a <= 1e-12 * area {
            continue;
        }
        covered += a;
        let m = poly.len();
        for k in 0..m {
            if let Label::Bisector(j) = poly[k].1 {
                let len = dist2(&poly[k].0, &poly[(k + 1) % m].0).sqrt();
                if len > NEIGHBOUR_REL * r {
                    pairs.push((i.min(j), i.max(j)));
                }
            }
        }
        pieces.push(Piece2 {
            owner: i,
            cell: e,
            polygon: pts,
            area: a,
        });
    }
    check_tiling(e, covered, area, 1e-9)?;
    Ok((pieces, pairs))
}

/// The corners of background cell `e`, or the error naming a missing node.
fn corners<const D: usize, const K: usize>(
    nodes: &[[f64; D]],
    e: usize,
    cell: &[usize; K],
) -> Result<[[f64; D]; K], VoronoiError> {
    if let Some(&bad) = cell.iter().find(|&&v| v >= nodes.len()) {
        return Err(VoronoiError::MissingNode {
            cell: e,
            node: bad,
            n_nodes: nodes.len(),
        });
    }
    Ok(cell.map(|v| nodes[v]))
}

/// The pieces of cell `e` must cover its `measure` to relative `tol`.
fn check_tiling(e: usize, covered: f64, measure: f64, tol: f64) -> Result<(), VoronoiError> {
    let rel = (covered - measure).abs() / measure;
    if rel > tol {
        return Err(VoronoiError::Tiling {
            cell: e,
            rel_error: rel,
        });
    }
    Ok(())
}

fn check_nodes<const D: usize>(nodes: &[[f64; D]]) -> Result<(), VoronoiError> {
    let mut idx: Vec<usize> = (0..nodes.len()).collect();
    idx.sort_unstable_by(|&a, &b| {
        nodes[a]
            .iter()
            .zip(&nodes[b])
            .map(|(x, y)| x.total_cmp(y))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    for w in idx.windows(2) {
        if nodes[w[0]] == nodes[w[1]] {
            return Err(VoronoiError::DuplicateNodes([
                w[0].min(w[1]),
                w[0].max(w[1]),
            ]));
        }
    }
    Ok(())
}

fn finish<P>(
    n_nodes: usize,
    pieces: Vec<P>,
    mut pairs: Vec<(usize, usize)>,
    owner_measure: impl Fn(&P) -> (usize, f64),
) -> Result<Voronoi<P>, VoronoiError> {
    pairs.sort_unstable();
    pairs.dedup();
    let mut neighbours = vec![Vec::new(); n_nodes];
    for (a, b) in pairs {
        neighbours[a].push(b);
        neighbours[b].push(a);
    }
    for nb in &mut neighbours {
        nb.sort_unstable();
    }
    let mut cell_measure = vec![0.0; n_nodes];
    for p in &pieces {
        let (o, m) = owner_measure(p);
        cell_measure[o] += m;
    }
    if let Some(node) = cell_measure.iter().position(|&m| m <= 0.0) {
        return Err(VoronoiError::EmptyCell { node });
    }
    Ok(Voronoi {
        pieces,
        neighbours,
        cell_measure,
    })
}

// ---------------------------------------------------------------------------------------
// 3D
// ---------------------------------------------------------------------------------------

/// A convex polyhedron as labelled faces.
type Poly3 = Vec<(Vec<[f64; 3]>, Label)>;

/// Vector area of a polygon (Newell): its length is the area, its direction the normal
/// of a counter-clockwise face.
pub(crate) fn face_vector_area(f: &[[f64; 3]]) -> [f64; 3] {
    let n = f.len();
    let mut s = [0.0; 3];
    let o = f[0];
    for k in 1..n.saturating_sub(1) {
        let c = cross(&sub(&f[k], &o), &sub(&f[k + 1], &o));
        for t in 0..3 {
            s[t] += 0.5 * c[t];
        }
    }
    s
}

/// Area centroid of a planar polygon in 3D.
pub(crate) fn face_centroid(f: &[[f64; 3]]) -> [f64; 3] {
    let o = f[0];
    let mut acc = [0.0; 3];
    let mut wsum = 0.0;
    for k in 1..f.len().saturating_sub(1) {
        let c = cross(&sub(&f[k], &o), &sub(&f[k + 1], &o));
        let w = dot(&c, &c).sqrt();
        for t in 0..3 {
            acc[t] += w * (o[t] + f[k][t] + f[k + 1][t]) / 3.0;
        }
        wsum += w;
    }
    if wsum == 0.0 {
        let m = f.len() as f64;
        return std::array::from_fn(|t| f.iter().map(|v| v[t]).sum::<f64>() / m);
    }
    acc.map(|a| a / wsum)
}

/// Volume and centroid of a closed polyhedron with outward counter-clockwise faces.
pub(crate) fn polyhedron_volume_centroid(faces: &[Vec<[f64; 3]>]) -> (f64, [f64; 3]) {
    // Reference point: the vertex average (inside a convex polyhedron).
    let mut o = [0.0; 3];
    let mut nv = 0.0;
    for f in faces {
        for v in f {
            for t in 0..3 {
                o[t] += v[t];
            }
            nv += 1.0;
        }
    }
    if nv == 0.0 {
        return (0.0, o);
    }
    o = o.map(|x| x / nv);
    let mut vol = 0.0;
    let mut c = [0.0; 3];
    for f in faces {
        let a = f[0];
        for k in 1..f.len().saturating_sub(1) {
            let (b, d) = (f[k], f[k + 1]);
            let v = dot(&sub(&a, &o), &cross(&sub(&b, &o), &sub(&d, &o))) / 6.0;
            vol += v;
            for t in 0..3 {
                c[t] += v * (o[t] + a[t] + b[t] + d[t]) / 4.0;
            }
        }
    }
    if vol == 0.0 {
        return (0.0, o);
    }
    (vol, c.map(|x| x / vol))
}

/// Clips a convex polyhedron to `n . x <= b` (`n` unit). Returns whether anything was
/// cut; an empty result has no faces.
fn clip_polyhedron(poly: &mut Poly3, n: [f64; 3], b: f64, eps: f64, label: Label) -> bool {
    if poly
        .iter()
        .all(|(f, _)| f.iter().all(|v| dot(&n, v) - b <= eps))
    {
        return false;
    }
    let mut out: Poly3 = Vec::with_capacity(poly.len() + 1);
    let mut cap: Vec<[f64; 3]> = Vec::new();
    for (f, l) in poly.iter() {
        let m = f.len();
        let mut g = Vec::with_capacity(m + 1);
        for k in 0..m {
            let (cur, nxt) = (f[k], f[(k + 1) % m]);
            let dc = dot(&n, &cur) - b;
            let dn = dot(&n, &nxt) - b;
            if dc <= eps {
                g.push(cur);
                if dc >= -eps {
                    cap.push(cur);
                }
            }
            if (dc < -eps && dn > eps) || (dc > eps && dn < -eps) {
                let t = dc / (dc - dn);
                let x = std::array::from_fn(|t2| cur[t2] + t * (nxt[t2] - cur[t2]));
                g.push(x);
                cap.push(x);
            }
        }
        dedup_ring(&mut g, eps);
        if g.len() >= 3 {
            out.push((g, *l));
        }
    }
    // The cap: the cut points ordered around their centre, counter-clockwise about n.
    let mut uniq: Vec<[f64; 3]> = Vec::with_capacity(cap.len());
    for p in cap {
        if !uniq.iter().any(|q| dist2(q, &p) <= eps * eps * 4.0) {
            uniq.push(p);
        }
    }
    if uniq.len() >= 3 && !out.is_empty() {
        let m = uniq.len() as f64;
        let c: [f64; 3] = std::array::from_fn(|t| uniq.iter().map(|v| v[t]).sum::<f64>() / m);
        let seed = if n[0].abs() < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let u = {
            let w = cross(&n, &seed);
            let l = dot(&w, &w).sqrt();
            w.map(|x| x / l)
        };
        let v = cross(&n, &u);
        uniq.sort_by(|p, q| {
            let (dp, dq) = (sub(p, &c), sub(q, &c));
            let ap = dot(&dp, &v).atan2(dot(&dp, &u));
            let aq = dot(&dq, &v).atan2(dot(&dq, &u));
            ap.total_cmp(&aq)
        });
        out.push((uniq, label));
    }
    if out.len() < 4 {
        out.clear();
    }
    *poly = out;
    true
}

/// Removes consecutive (cyclically) coincident vertices.
fn dedup_ring(g: &mut Vec<[f64; 3]>, eps: f64) {
    let tol = 4.0 * eps * eps;
    g.dedup_by(|a, b| dist2(a, b) <= tol);
    while g.len() > 1 && dist2(&g[0], &g[g.len() - 1]) <= tol {
        g.pop();
    }
}

/// The restricted Voronoi diagram of `nodes` over the union of the tetrahedra `tets`.
pub(crate) fn voronoi_3d(
    nodes: &[[f64; 3]],
    tets: &[[usize; 4]],
) -> Result<Voronoi<Piece3>, VoronoiError> {
    check_nodes(nodes)?;
    let grid = NodeGrid::new(nodes);
    let per_cell: Vec<CellPieces<Piece3>> = tets
        .par_iter()
        .enumerate()
        .map_init(
            || (Candidates::default(), Vec::new()),
            |(cand, near), (e, t)| cell_3d(nodes, &grid, e, t, cand, near),
        )
        .collect::<Result<_, _>>()?;
    let (pieces, pairs) = flatten(per_cell);
    finish(nodes.len(), pieces, pairs, |p: &Piece3| (p.owner, p.volume))
}

/// The pieces of one background tetrahedron and the natural-neighbour pairs they show.
fn cell_3d(
    nodes: &[[f64; 3]],
    grid: &NodeGrid<'_, 3>,
    e: usize,
    t: &[usize; 4],
    cand: &mut Candidates,
    near: &mut Vec<(f64, usize)>,
) -> Result<CellPieces<Piece3>, VoronoiError> {
    let mut pieces = Vec::new();
    let mut pairs = Vec::new();
    let x = corners(nodes, e, t)?;
    let (g, r) = gather(grid, &x, cand, near);
    let det = dot(
        &sub(&x[1], &x[0]),
        &cross(&sub(&x[2], &x[0]), &sub(&x[3], &x[0])),
    );
    let volume = det.abs() / 6.0;
    if volume.is_nan() || volume <= 1e-14 * r * r * r {
        return Err(VoronoiError::DegenerateCell {
            cell: e,
            dim: 3,
            measure: volume,
        });
    }
    // Faces opposite each vertex, oriented outward.
    let tet_faces: Vec<(Vec<[f64; 3]>, Label)> = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]]
        .iter()
        .map(|f| {
            let mut pts = vec![x[f[0]], x[f[1]], x[f[2]]];
            let area = face_vector_area(&pts);
            let fc = face_centroid(&pts);
            if dot(&area, &sub(&fc, &g)) < 0.0 {
                pts.swap(1, 2);
            }
            (pts, Label::Cell)
        })
        .collect();
    let eps = EPS_REL * r;
    let d_min = cand.near[0].0;
    let mut covered = 0.0;
    for (ci, &(di, i)) in cand.near.iter().enumerate() {
        if di > d_min + 2.0 * r {
            break;
        }
        let mut poly = tet_faces.clone();
        let xi = nodes[i];
        for (cj, &(dj, j)) in cand.near.iter().enumerate() {
            if cj == ci {
                continue;
            }
            if dj > di + 2.0 * r {
                break;
            }
            let xj = nodes[j];
            let n = sub(&xj, &xi);
            let nn = dot(&n, &n).sqrt();
            let mid: [f64; 3] = std::array::from_fn(|k| 0.5 * (xi[k] + xj[k]));
            let n = n.map(|c| c / nn);
            let bb = dot(&n, &mid);
            clip_polyhedron(&mut poly, n, bb, eps, Label::Bisector(j));
            if poly.is_empty() {
                break;
            }
        }
        if poly.is_empty() {
            continue;
        }
        let faces: Vec<Vec<[f64; 3]>> = poly.iter().map(|f| f.0.clone()).collect();
        let (v, _) = polyhedron_volume_centroid(&faces);
        if v <= 1e-12 * volume {
            continue;
        }
        covered += v;
        for (f, l) in &poly {
            if let Label::Bisector(j) = *l {
                let a = face_vector_area(f);
                if dot(&a, &a).sqrt().sqrt() > NEIGHBOUR_REL * r {
                    pairs.push((i.min(j), i.max(j)));
                }
            }
        }
        pieces.push(Piece3 {
            owner: i,
            cell: e,
            faces,
            volume: v,
        });
    }
    check_tiling(e, covered, volume, 1e-8)?;
    Ok((pieces, pairs))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modal::mesh::{box_mesh, mapped_quads, rectangle};

    #[test]
    fn square_grid_cells_and_neighbours() {
        // A regular 4 x 3 grid of unit squares: interior cells are unit squares,
        // edge cells halves, corners quarters; natural neighbours are the 4 axis
        // neighbours (the diagonal ones share only a point).
        let mesh = rectangle(4.0, 3.0, 4, 3);
        let v = voronoi_2d(&mesh.nodes, &mesh.quads).unwrap();
        let total: f64 = v.cell_measure.iter().sum();
        assert!((total - 12.0).abs() < 1e-12, "{total}");
        let idx = |i: usize, j: usize| j * 5 + i;
        assert!((v.cell_measure[idx(1, 1)] - 1.0).abs() < 1e-12);
        assert!((v.cell_measure[idx(0, 1)] - 0.5).abs() < 1e-12);
        assert!((v.cell_measure[idx(0, 0)] - 0.25).abs() < 1e-12);
        assert_eq!(
            v.neighbours[idx(2, 1)],
            vec![idx(2, 0), idx(1, 1), idx(3, 1), idx(2, 2)]
        );
        assert_eq!(v.neighbours[idx(0, 0)], vec![idx(1, 0), idx(0, 1)]);
        assert_eq!(v.first_degree(idx(2, 1)).len(), 5);
        // Second degree of an interior node on a square grid: the diamond |di|+|dj|<=2.
        assert_eq!(v.second_degree(idx(2, 1)).len(), 12); // 13 minus the one outside (2,-1)
    }

    #[test]
    fn random_cloud_matches_brute_force_ownership() {
        // A jittered grid: every piece's vertices are nearest (to tolerance) to its
        // owner among all nodes, and the cells tile the domain.
        let mut mesh = mapped_quads(7, 5, |u, v| [u * 2.0, v * 1.5]);
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for (k, p) in mesh.nodes.iter_mut().enumerate() {
            let (i, j) = (k % 8, k / 8);
            if i > 0 && i < 7 && j > 0 && j < 5 {
                p[0] += 0.08 * rnd();
                p[1] += 0.08 * rnd();
            }
        }
        let v = voronoi_2d(&mesh.nodes, &mesh.quads).unwrap();
        let total: f64 = v.cell_measure.iter().sum();
        assert!((total - 3.0).abs() < 1e-12, "{total}");
        for p in &v.pieces {
            for x in &p.polygon {
                let d_own = dist2(x, &mesh.nodes[p.owner]).sqrt();
                let d_min = mesh
                    .nodes
                    .iter()
                    .map(|y| dist2(x, y).sqrt())
                    .fold(f64::INFINITY, f64::min);
                assert!(d_own - d_min < 1e-9, "piece of {} not nearest", p.owner);
            }
        }
        // Neighbours are symmetric and each interior node has 3..=9 of them.
        for (i, nb) in v.neighbours.iter().enumerate() {
            for &j in nb {
                assert!(v.neighbours[j].contains(&i));
            }
            assert!((2..=9).contains(&nb.len()), "node {i}: {nb:?}");
        }
    }

    #[test]
    fn cube_cells_tile_the_box() {
        let mesh = box_mesh(3.0, 2.0, 2.0, 3, 2, 2);
        let v = voronoi_3d(&mesh.nodes, &mesh.tets).unwrap();
        let total: f64 = v.cell_measure.iter().sum();
        assert!((total - 12.0).abs() < 1e-10, "{total}");
        let idx = |i: usize, j: usize, k: usize| (k * 3 + j) * 4 + i;
        // The centre node (1,1,1) owns a unit cube; its neighbours are the 6 axis
        // neighbours.
        assert!((v.cell_measure[idx(1, 1, 1)] - 1.0).abs() < 1e-10);
        assert!((v.cell_measure[idx(0, 0, 0)] - 0.125).abs() < 1e-10);
        assert_eq!(v.neighbours[idx(1, 1, 1)].len(), 6);
        // Each piece's centroid is nearest to its owner.
        for p in &v.pieces {
            let (_, c) = polyhedron_volume_centroid(&p.faces);
            let d_own = dist2(&c, &mesh.nodes[p.owner]);
            for y in &mesh.nodes {
                assert!(d_own <= dist2(&c, y) + 1e-12);
            }
        }
    }

    #[test]
    fn bad_inputs_are_reported() {
        let nodes = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0]];
        let e = voronoi_2d(&nodes, &[[0, 1, 2, 3]]).unwrap_err();
        assert_eq!(e, VoronoiError::DuplicateNodes([1, 4]));
        let nodes = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [5.0, 5.0]];
        let e = voronoi_2d(&nodes, &[[0, 1, 2, 3]]).unwrap_err();
        assert_eq!(e, VoronoiError::EmptyCell { node: 4 });
        let nodes = vec![[0.0, 0.0], [1.0, 0.0], [0.2, 0.2], [0.0, 1.0]];
        let e = voronoi_2d(&nodes, &[[0, 1, 2, 3]]).unwrap_err();
        assert_eq!(e, VoronoiError::NotConvex { cell: 0 });
        assert!(e.to_string().contains("split it into triangles"), "{e}");
        let e = voronoi_2d(&nodes, &[[0, 1, 2, 9]]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "Voronoi: background cell 0: references node 9 (only 4 nodes)"
        );
    }
}
