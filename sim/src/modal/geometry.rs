//! Parametric cupula shapes for the modal models, meshed at refinement levels whose
//! node counts are close to the thesis meshes (Santos 2019, Contribution IV; REFERENCE
//! section 7: 2D M1-M4 153/417/897/3320 nodes, 3D 350/692/1151/2128 nodes).
//!
//! The 2D section lies in the plane containing the canal axis: `x` along the canal
//! (the cupula's thickness direction, +x toward the utricle), `y` from the crista
//! (`y = 0`) to the ampulla roof (`y = height`). The cupula is a wedge spanning the
//! ampulla: thickness `thickness_m` on the crista, tapering linearly to
//! `top_thickness_m` at the roof, sitting on a parabolic crista bump of height
//! `crista_height_m`. The thesis gives no dimensions (its figures are missing) and we
//! found no citable human cupula thickness, so the values are round, stated choices:
//! height 1.2 mm = the ampulla diameter `2 AMPULLA_RADIUS_M` of
//! [`crate::constants`] (the cupula spans the ampulla, Selva, Oman & Stone 2009), base
//! thickness 0.6 mm, top 0.4 mm, crista bump 0.2 mm. Frequencies of a fixed material
//! scale as `1 / scale` with the dimensions ([`scale_for_frequency`]).
//!
//! Clamping (our choice, stated): the base on the crista is clamped (thesis), and by
//! default the top too, where the cupula attaches to the ampulla roof
//! ([`CupulaGeometry::roof_attached`]); the canal-facing and utricle-facing surfaces
//! are free. With endolymph all outer boundaries of the ampulla chamber are clamped
//! (thesis).

use super::mesh::{grid_index_2d, mapped_quads, mapped_tets, Mesh2, Mesh3};
use crate::constants::AMPULLA_RADIUS_M;

/// Cupula dimensions. `Copy`; defaults in the field docs (see the module docs for
/// their sources).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CupulaGeometry {
    /// Crista-to-roof height, m. Default 1.2e-3 (`2 AMPULLA_RADIUS_M`).
    pub height_m: f64,
    /// Thickness along the canal axis at the crista, m. Default 0.6e-3.
    pub thickness_m: f64,
    /// Thickness along the canal axis at the roof, m. Default 0.4e-3.
    pub top_thickness_m: f64,
    /// Height of the crista bump under the cupula's centre, m. Default 0.2e-3.
    pub crista_height_m: f64,
    /// Width across the ampulla (3D extrusion, `z`), m. Default 1.2e-3.
    pub width_m: f64,
    /// Whether the top is clamped to the ampulla roof. Default true.
    pub roof_attached: bool,
}

impl Default for CupulaGeometry {
    fn default() -> Self {
        CupulaGeometry {
            height_m: 2.0 * AMPULLA_RADIUS_M,
            thickness_m: 0.6e-3,
            top_thickness_m: 0.4e-3,
            crista_height_m: 0.2e-3,
            width_m: 2.0 * AMPULLA_RADIUS_M,
            roof_attached: true,
        }
    }
}

/// 2D quad divisions `(nx, ny)` of levels M1-M4: 153, 420, 903, 3320 nodes (thesis
/// 153, 417, 897, 3320).
pub const CUPULA_2D_LEVELS: [(usize, usize); 4] = [(8, 16), (14, 27), (20, 42), (39, 82)];

/// 3D hex divisions `(nx, ny, nz)` (6 tets each) of levels M1-M4: 350, 693, 1155, 2128
/// nodes (thesis 350, 692, 1151, 2128).
pub const CUPULA_3D_LEVELS: [(usize, usize, usize); 4] =
    [(4, 9, 6), (6, 10, 8), (6, 14, 10), (7, 18, 13)];

impl CupulaGeometry {
    /// All lengths multiplied by `s`.
    pub fn scaled(&self, s: f64) -> Self {
        CupulaGeometry {
            height_m: s * self.height_m,
            thickness_m: s * self.thickness_m,
            top_thickness_m: s * self.top_thickness_m,
            crista_height_m: s * self.crista_height_m,
            width_m: s * self.width_m,
            roof_attached: self.roof_attached,
        }
    }

    /// Thickness at height fraction `v` in [0, 1], m.
    fn thickness_at(&self, v: f64) -> f64 {
        self.thickness_m * (1.0 - v) + self.top_thickness_m * v
    }

    /// Point of the cupula at reference coordinates `(u, v)` in the unit square.
    fn map(&self, u: f64, v: f64) -> [f64; 2] {
        let bump = self.crista_height_m * (1.0 - (2.0 * u - 1.0).powi(2));
        [
            (u - 0.5) * self.thickness_at(v),
            bump * (1.0 - v) + self.height_m * v,
        ]
    }
}

/// The cupula alone, `nx x ny` quads (region 0); base clamped, roof clamped if
/// attached.
pub fn cupula_2d(g: &CupulaGeometry, nx: usize, ny: usize) -> Mesh2 {
    let mut mesh = mapped_quads(nx, ny, |u, v| g.map(u, v));
    for i in 0..=nx {
        mesh.clamped[grid_index_2d(i, 0, nx)] = true;
        if g.roof_attached {
            mesh.clamped[grid_index_2d(i, ny, nx)] = true;
        }
    }
    mesh
}

/// Divisions of the 2D model with endolymph: cupula `nx x ny`, `n_side` columns of
/// endolymph each side: (14 + 2 * 18 + 1) x 28 = 1428 nodes (thesis 1417).
pub const CUPULA_2D_ENDOLYMPH_LEVEL: (usize, usize, usize) = (14, 27, 18);

/// The cupula (region 0) in an ampulla chamber of length `chamber_length_m` along the
/// canal filled with endolymph (region 1), all outer boundaries clamped. The floor is at
/// `y = 0` with the crista bump under the cupula; the roof at `y = height`.
pub fn cupula_2d_with_endolymph(
    g: &CupulaGeometry,
    chamber_length_m: f64,
    nx: usize,
    ny: usize,
    n_side: usize,
) -> Mesh2 {
    let ncols = nx + 2 * n_side;
    let half = 0.5 * chamber_length_m;
    let mut mesh = mapped_quads(ncols, ny, |uu, v| {
        let i = uu * ncols as f64; // column coordinate
        let w = 0.5 * g.thickness_at(v);
        let ns = n_side as f64;
        if i <= ns {
            [-half + (i / ns) * (half - w), g.height_m * v]
        } else if i >= ns + nx as f64 {
            [w + ((i - ns - nx as f64) / ns) * (half - w), g.height_m * v]
        } else {
            g.map((i - ns) / nx as f64, v)
        }
    });
    for (e, quad) in mesh.quads.iter().enumerate() {
        let col = quad[0] % (ncols + 1);
        mesh.region[e] = if col >= n_side && col < n_side + nx {
            0
        } else {
            1
        };
    }
    for j in 0..=ny {
        for i in 0..=ncols {
            if j == 0 || j == ny || i == 0 || i == ncols {
                mesh.clamped[grid_index_2d(i, j, ncols)] = true;
            }
        }
    }
    mesh
}

/// An axis-aligned rectangular inclusion, m: elements whose centroid lies inside are
/// reassigned to a region by [`add_inclusions`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inclusion {
    /// Centre `[x, y]`, m.
    pub center_m: [f64; 2],
    /// Half sizes `[hx, hy]`, m.
    pub half_size_m: [f64; 2],
}

/// `count` square otoconia of side `size_m` inside the cupula against its utricular
/// face (+x), spaced `1.5 size_m` apart in height around 3/4 of the height (our choice:
/// the thesis figures showing their position are missing).
pub fn otoconia_on_cupula(g: &CupulaGeometry, count: usize, size_m: f64) -> Vec<Inclusion> {
    (0..count)
        .map(|k| {
            let y = 0.75 * g.height_m + 1.5 * size_m * (k as f64 - 0.5 * (count as f64 - 1.0));
            let x = 0.5 * g.thickness_at(y / g.height_m) - 0.5 * size_m;
            Inclusion {
                center_m: [x, y],
                half_size_m: [0.5 * size_m; 2],
            }
        })
        .collect()
}

/// Reassigns to `region` the region-0 elements whose centroid lies in an inclusion;
/// returns how many elements changed.
pub fn add_inclusions(mesh: &mut Mesh2, inclusions: &[Inclusion], region: u8) -> usize {
    let mut changed = 0;
    for (e, quad) in mesh.quads.iter().enumerate() {
        if mesh.region[e] != 0 {
            continue;
        }
        let c = quad.iter().fold([0.0; 2], |a, &n| {
            [
                a[0] + 0.25 * mesh.nodes[n][0],
                a[1] + 0.25 * mesh.nodes[n][1],
            ]
        });
        let inside = inclusions.iter().any(|inc| {
            (c[0] - inc.center_m[0]).abs() <= inc.half_size_m[0]
                && (c[1] - inc.center_m[1]).abs() <= inc.half_size_m[1]
        });
        if inside {
            mesh.region[e] = region;
            changed += 1;
        }
    }
    changed
}

/// The 2D cupula extruded across the ampulla (`z` in `[-width/2, width/2]`), `nx x ny x
/// nz` hexes of 6 tets; base clamped, roof clamped if attached.
pub fn cupula_3d(g: &CupulaGeometry, nx: usize, ny: usize, nz: usize) -> Mesh3 {
    let mut mesh = mapped_tets(nx, ny, nz, |u, v, w| {
        let p = g.map(u, v);
        [p[0], p[1], (w - 0.5) * g.width_m]
    });
    let layer = nx + 1;
    for (n, c) in mesh.clamped.iter_mut().enumerate() {
        let j = (n / layer) % (ny + 1);
        *c = j == 0 || (g.roof_attached && j == ny);
    }
    mesh
}

/// Length scale `s` at which a first frequency `f1_hz` (of the unscaled geometry)
/// becomes `target_hz`: linear elastodynamics with fixed materials gives `f(s) = f(1) /
/// s`, so `s = f1 / target`.
pub fn scale_for_frequency(f1_hz: f64, target_hz: f64) -> f64 {
    f1_hz / target_hz
}
