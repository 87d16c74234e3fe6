//! Finite elements: plane-strain 4-node quadrilaterals (2D) and linear tetrahedra (3D),
//! consistent mass (REFERENCE section 7: `K = int B^T c B`, `M = int rho H^T H`).
//!
//! Q4 stiffness and mass use 2x2 Gauss points (exact for the mass on parallelograms).
//! Fully integrated Q4 locks in bending and near incompressibility (plane strain,
//! nu -> 0.5: the volumetric term `lambda (div u)^2` cannot vanish at all four points);
//! [`QuadIntegration::SelectiveReduced`] integrates the `lambda` part at the single
//! centre point (Hughes 1980, "Generalization of selective integration procedures to
//! anisotropic and nonlinear media", IJNME 15), which removes the volumetric locking.
//! Tet4: constant strain, `B` in closed form, `M_ij = rho V / 20 (1 + delta_ij)` per
//! component. The standard Tet4 locks volumetrically as nu -> 0.5 (one `div u`
//! constraint per element against about 3 DOFs per node / 5-6 elements per node);
//! [`TetFormulation::AverageNodalPressure`] evaluates the volumetric energy with
//! nodal-averaged volumetric strains instead (Bonet & Burton 1998, "A simple average
//! nodal pressure tetrahedral element for incompressible and nearly incompressible
//! dynamic explicit applications", Commun. Numer. Meth. Eng. 14:437-449), which leaves
//! about one constraint per node.

use super::material::Material;
use super::mesh::{Mesh2, Mesh3};
use super::sparse::Triplets;
use super::ModalError;

/// A spatial discretisation that assembles `K` and `M` over all DOFs (node-major: 2 or
/// 3 per node). FEM here; RPIM / NNRPIM plug in the same way.
pub trait Discretization {
    /// Method name for reports, e.g. "FEM Q4".
    fn name(&self) -> String;
    /// `(K, M)` triplets of a plane-strain 2D mesh (per unit thickness, 1 m).
    fn assemble_2d(
        &self,
        mesh: &Mesh2,
        mats: &[Material],
    ) -> Result<(Triplets, Triplets), ModalError>;
    /// `(K, M)` triplets of a 3D mesh.
    fn assemble_3d(
        &self,
        mesh: &Mesh3,
        mats: &[Material],
    ) -> Result<(Triplets, Triplets), ModalError>;
}

/// Quadrature of the Q4 stiffness.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum QuadIntegration {
    /// 2x2 Gauss points for all of `K` (standard; locks as nu -> 0.5). Default.
    #[default]
    Full,
    /// 2x2 for the shear (`mu`) part, 1 point for the volumetric (`lambda`) part.
    SelectiveReduced,
}

/// Volumetric part of the Tet4 stiffness.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TetFormulation {
    /// Constant-strain tetrahedron, `K_e = V_e B^T D B` (locks as nu -> 0.5). Default.
    #[default]
    Standard,
    /// Average nodal pressure (Bonet & Burton 1998), linear elastic: `D` is split into
    /// a deviatoric part (`mu`, integrated per element as usual) and a volumetric part
    /// (bulk modulus `kappa = lambda + 2 mu / 3`) whose energy is `1/2 sum_a kappa_a
    /// V_a theta_a^2` with the nodal volumetric strain `theta_a = sum_{e ∋ a} (V_e / 4)
    /// div u_e / V_a`, `V_a = sum_{e ∋ a} V_e / 4`. At material interfaces the average
    /// runs only over the elements of one region: one `theta` per (node, region).
    AverageNodalPressure,
}

/// The finite element method: Q4 plane strain in 2D, Tet4 in 3D.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Fem {
    /// Q4 stiffness quadrature (2D only). Default [`QuadIntegration::Full`].
    pub quad_integration: QuadIntegration,
    /// Tet4 volumetric formulation (3D only). Default [`TetFormulation::Standard`].
    pub tet_formulation: TetFormulation,
}

/// Element stiffness (8x8) and scalar mass (4x4) of a Q4.
type Q4Matrices = ([[f64; 8]; 8], [[f64; 4]; 4]);

/// Relative Jacobian below which an element is degenerate (area or volume ~ 0).
const DEGENERATE_REL: f64 = 1e-12;

fn material<'a>(mats: &'a [Material], region: &[u8], e: usize) -> Result<&'a Material, ModalError> {
    let r = *region.get(e).ok_or(ModalError::MeshInconsistent {
        what: "region has fewer entries than elements",
    })? as usize;
    let m = mats.get(r).ok_or(ModalError::MissingMaterial {
        element: e,
        region: r,
        n_materials: mats.len(),
    })?;
    if !m.is_valid() {
        return Err(ModalError::InvalidMaterial { region: r });
    }
    Ok(m)
}

/// Q4 shape-function derivatives w.r.t. (xi, eta) at a point.
fn q4_dshape(xi: f64, eta: f64) -> [[f64; 2]; 4] {
    const S: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
    let mut d = [[0.0; 2]; 4];
    for (a, s) in S.iter().enumerate() {
        d[a] = [
            0.25 * s[0] * (1.0 + s[1] * eta),
            0.25 * s[1] * (1.0 + s[0] * xi),
        ];
    }
    d
}

fn q4_shape(xi: f64, eta: f64) -> [f64; 4] {
    [
        0.25 * (1.0 - xi) * (1.0 - eta),
        0.25 * (1.0 + xi) * (1.0 - eta),
        0.25 * (1.0 + xi) * (1.0 + eta),
        0.25 * (1.0 - xi) * (1.0 + eta),
    ]
}

/// Physical gradients of the 4 shape functions and det J at (xi, eta).
fn q4_grad(x: &[[f64; 2]; 4], xi: f64, eta: f64) -> ([[f64; 2]; 4], f64) {
    let d = q4_dshape(xi, eta);
    let mut j = [[0.0; 2]; 2]; // j[r][c] = d x_c / d xi_r
    for a in 0..4 {
        for r in 0..2 {
            for c in 0..2 {
                j[r][c] += d[a][r] * x[a][c];
            }
        }
    }
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let inv = [
        [j[1][1] / det, -j[0][1] / det],
        [-j[1][0] / det, j[0][0] / det],
    ];
    let mut g = [[0.0; 2]; 4];
    for a in 0..4 {
        for c in 0..2 {
            g[a][c] = inv[c][0] * d[a][0] + inv[c][1] * d[a][1];
        }
    }
    (g, det)
}

impl Fem {
    fn q4_element(
        &self,
        x: &[[f64; 2]; 4],
        mat: &Material,
        e: usize,
    ) -> Result<Q4Matrices, ModalError> {
        let g = 1.0 / 3f64.sqrt();
        let pts = [(-g, -g), (g, -g), (g, g), (-g, g)];
        let (lam, mu) = (mat.lame_lambda_pa(), mat.shear_modulus_pa());
        let diag2 = {
            let dx = [x[2][0] - x[0][0], x[2][1] - x[0][1]];
            let dy = [x[3][0] - x[1][0], x[3][1] - x[1][1]];
            (dx[0] * dx[0] + dx[1] * dx[1]).max(dy[0] * dy[0] + dy[1] * dy[1])
        };
        let mut ke = [[0.0; 8]; 8];
        let mut me = [[0.0; 4]; 4];
        // Stiffness of one point: strain [exx, eyy, gxy] = B u, u = [u0x, u0y, u1x, ...].
        let mut add_k = |gr: &[[f64; 2]; 4], w: f64, lam_w: f64, mu_w: f64| {
            for a in 0..4 {
                for b in 0..4 {
                    let (ax, ay, bx, by) = (gr[a][0], gr[a][1], gr[b][0], gr[b][1]);
                    // B_a^T D B_b with D = lambda m m^T + mu diag(2, 2, 1).
                    let kxx = lam_w * ax * bx + mu_w * (2.0 * ax * bx + ay * by);
                    let kyy = lam_w * ay * by + mu_w * (2.0 * ay * by + ax * bx);
                    let kxy = lam_w * ax * by + mu_w * ay * bx;
                    let kyx = lam_w * ay * bx + mu_w * ax * by;
                    ke[2 * a][2 * b] += w * kxx;
                    ke[2 * a + 1][2 * b + 1] += w * kyy;
                    ke[2 * a][2 * b + 1] += w * kxy;
                    ke[2 * a + 1][2 * b] += w * kyx;
                }
            }
        };
        for &(xi, eta) in &pts {
            let (gr, det) = q4_grad(x, xi, eta);
            if det.is_nan() || det <= DEGENERATE_REL * diag2 {
                return Err(ModalError::DegenerateElement {
                    element: e,
                    measure: det,
                });
            }
            let lam_here = match self.quad_integration {
                QuadIntegration::Full => lam,
                QuadIntegration::SelectiveReduced => 0.0,
            };
            add_k(&gr, det, lam_here, mu);
            let n = q4_shape(xi, eta);
            for a in 0..4 {
                for b in 0..4 {
                    me[a][b] += mat.density_kg_m3 * n[a] * n[b] * det;
                }
            }
        }
        if self.quad_integration == QuadIntegration::SelectiveReduced {
            let (gr, det) = q4_grad(x, 0.0, 0.0);
            add_k(&gr, 4.0 * det, lam, 0.0);
        }
        Ok((ke, me))
    }
}

impl Discretization for Fem {
    fn name(&self) -> String {
        let q4 = match self.quad_integration {
            QuadIntegration::Full => "Q4 plane strain",
            QuadIntegration::SelectiveReduced => "Q4 selective reduced",
        };
        match self.tet_formulation {
            TetFormulation::Standard => format!("FEM ({q4} / Tet4)"),
            TetFormulation::AverageNodalPressure => {
                format!("FEM-ANP ({q4} / Tet4 average nodal pressure)")
            }
        }
    }

    fn assemble_2d(
        &self,
        mesh: &Mesh2,
        mats: &[Material],
    ) -> Result<(Triplets, Triplets), ModalError> {
        check_sizes(
            mesh.nodes.len(),
            mesh.clamped.len(),
            mesh.quads.len(),
            mesh.region.len(),
        )?;
        let mut kt = Vec::with_capacity(64 * mesh.quads.len());
        let mut mt = Vec::with_capacity(32 * mesh.quads.len());
        for (e, quad) in mesh.quads.iter().enumerate() {
            let mat = material(mats, &mesh.region, e)?;
            let mut x = [[0.0; 2]; 4];
            for (a, &n) in quad.iter().enumerate() {
                x[a] = *mesh.nodes.get(n).ok_or(ModalError::MeshInconsistent {
                    what: "element references a missing node",
                })?;
            }
            let (ke, me) = self.q4_element(&x, mat, e)?;
            for a in 0..4 {
                for b in 0..4 {
                    for r in 0..2 {
                        for c in 0..2 {
                            kt.push((2 * quad[a] + r, 2 * quad[b] + c, ke[2 * a + r][2 * b + c]));
                        }
                        mt.push((2 * quad[a] + r, 2 * quad[b] + r, me[a][b]));
                    }
                }
            }
        }
        Ok((kt, mt))
    }

    fn assemble_3d(
        &self,
        mesh: &Mesh3,
        mats: &[Material],
    ) -> Result<(Triplets, Triplets), ModalError> {
        check_sizes(
            mesh.nodes.len(),
            mesh.clamped.len(),
            mesh.tets.len(),
            mesh.region.len(),
        )?;
        let anp = self.tet_formulation == TetFormulation::AverageNodalPressure;
        let mut kt = Vec::with_capacity(144 * mesh.tets.len());
        let mut mt = Vec::with_capacity(48 * mesh.tets.len());
        // ANP: per element, its gradients, volume and bulk modulus.
        let mut vol_parts: Vec<([[f64; 3]; 4], f64, f64)> = Vec::new();
        for (e, tet) in mesh.tets.iter().enumerate() {
            let mat = material(mats, &mesh.region, e)?;
            let mut x = [[0.0; 3]; 4];
            for (a, &n) in tet.iter().enumerate() {
                x[a] = *mesh.nodes.get(n).ok_or(ModalError::MeshInconsistent {
                    what: "element references a missing node",
                })?;
            }
            let (grad, vol) = tet4_grad(&x);
            let h2 = (1..4)
                .map(|a| (0..3).map(|c| (x[a][c] - x[0][c]).powi(2)).sum::<f64>())
                .fold(0.0f64, f64::max);
            if vol.is_nan() || vol <= DEGENERATE_REL * h2 * h2.sqrt() {
                return Err(ModalError::DegenerateElement {
                    element: e,
                    measure: vol,
                });
            }
            let (lam, mu) = (mat.lame_lambda_pa(), mat.shear_modulus_pa());
            // D = kappa m m^T + mu (diag(2, 2, 2, 1, 1, 1) - 2/3 m m^T): ANP keeps the
            // deviatoric part here (lambda -> -2 mu / 3) and adds kappa below.
            let lam_elem = if anp {
                let kappa = lam + 2.0 * mu / 3.0;
                vol_parts.push((grad, vol, kappa));
                -2.0 * mu / 3.0
            } else {
                lam
            };
            for a in 0..4 {
                for b in 0..4 {
                    let ga = grad[a];
                    let gb = grad[b];
                    let gdot: f64 = (0..3).map(|c| ga[c] * gb[c]).sum();
                    for r in 0..3 {
                        for c in 0..3 {
                            // B_a^T D B_b, D isotropic: lambda ga_r gb_c + mu (ga_c gb_r + delta_rc ga.gb).
                            let delta = if r == c { gdot } else { 0.0 };
                            let k = lam_elem * ga[r] * gb[c] + mu * (ga[c] * gb[r] + delta);
                            kt.push((3 * tet[a] + r, 3 * tet[b] + c, vol * k));
                        }
                        let m = mat.density_kg_m3 * vol / 20.0 * if a == b { 2.0 } else { 1.0 };
                        mt.push((3 * tet[a] + r, 3 * tet[b] + r, m));
                    }
                }
            }
        }
        if anp {
            anp_volumetric(mesh, &vol_parts, &mut kt);
        }
        Ok((kt, mt))
    }
}

/// Adds the ANP volumetric stiffness `sum_(a, r) kappa_r V_ar b_ar b_ar^T` to `kt`:
/// `b_ar` is the sparse row with `theta_ar = b_ar . u`, the volume-weighted mean of `div
/// u_e` over the elements `e` of region `r` that contain node `a`, `V_ar = sum V_e / 4`.
/// Written as `(kappa_r / V_ar) w w^T` with `w = sum_e (V_e / 4) grad(div)_e`.
/// `parts[e] = (gradients, volume, kappa)` of element `e`.
fn anp_volumetric(mesh: &Mesh3, parts: &[([[f64; 3]; 4], f64, f64)], kt: &mut Triplets) {
    let n = mesh.nodes.len();
    // Elements of each node, CSR.
    let mut start = vec![0usize; n + 1];
    for tet in &mesh.tets {
        for &a in tet {
            start[a + 1] += 1;
        }
    }
    for a in 0..n {
        start[a + 1] += start[a];
    }
    let mut fill = start.clone();
    let mut elems = vec![0usize; start[n]];
    for (e, tet) in mesh.tets.iter().enumerate() {
        for &a in tet {
            elems[fill[a]] = e;
            fill[a] += 1;
        }
    }
    let mut group: Vec<usize> = Vec::new();
    let mut w: Vec<(usize, f64)> = Vec::new();
    for a in 0..n {
        group.clear();
        group.extend_from_slice(&elems[start[a]..start[a + 1]]);
        group.sort_unstable_by_key(|&e| (mesh.region[e], e));
        for same in group.chunk_by(|&e, &f| mesh.region[e] == mesh.region[f]) {
            w.clear();
            let mut v_a = 0.0;
            let kappa = parts[same[0]].2;
            for &e in same {
                let (grad, vol, _) = &parts[e];
                v_a += vol / 4.0;
                for (&node, g) in mesh.tets[e].iter().zip(grad) {
                    for (c, gc) in g.iter().enumerate() {
                        w.push((3 * node + c, vol / 4.0 * gc));
                    }
                }
            }
            w.sort_unstable_by_key(|t| t.0);
            let mut merged: Vec<(usize, f64)> = Vec::with_capacity(w.len());
            for &(d, v) in &w {
                match merged.last_mut() {
                    Some(t) if t.0 == d => t.1 += v,
                    _ => merged.push((d, v)),
                }
            }
            let s = kappa / v_a;
            for &(i, wi) in &merged {
                for &(j, wj) in &merged {
                    kt.push((i, j, s * wi * wj));
                }
            }
        }
    }
}

fn check_sizes(
    n_nodes: usize,
    n_clamped: usize,
    n_elems: usize,
    n_region: usize,
) -> Result<(), ModalError> {
    if n_clamped != n_nodes {
        return Err(ModalError::MeshInconsistent {
            what: "clamped must have one entry per node",
        });
    }
    if n_region != n_elems {
        return Err(ModalError::MeshInconsistent {
            what: "region must have one entry per element",
        });
    }
    Ok(())
}

/// Shape-function gradients of a linear tet and its (unsigned) volume.
fn tet4_grad(x: &[[f64; 3]; 4]) -> ([[f64; 3]; 4], f64) {
    // J columns = edges from node 0; grad N_{1..3} = rows of J^-1.
    let e = |a: usize| [x[a][0] - x[0][0], x[a][1] - x[0][1], x[a][2] - x[0][2]];
    let (a, b, c) = (e(1), e(2), e(3));
    let cross = |u: [f64; 3], v: [f64; 3]| {
        [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ]
    };
    let bc = cross(b, c);
    let det = a[0] * bc[0] + a[1] * bc[1] + a[2] * bc[2];
    // Rows of J^-1 (J = [a b c] as columns): (b x c, c x a, a x b) / det.
    let rows = [bc, cross(c, a), cross(a, b)];
    let mut g = [[0.0; 3]; 4];
    for i in 0..3 {
        for k in 0..3 {
            g[i + 1][k] = rows[i][k] / det;
            g[0][k] -= g[i + 1][k];
        }
    }
    (g, det.abs() / 6.0)
}
