//! Mode-shape figures of a free-vibration study, PNG or SVG by file extension (as
//! [`super::plot`]): one panel per mode, the deformed mesh over the undeformed one (light
//! grey), filled by the displacement magnitude on a viridis colour map with a colour bar,
//! clamped nodes marked in red, x and y in mm at equal scale. Each mode is drawn with its
//! largest displacement [`DEFORMATION_FRACTION`] of the model's largest side (mode shapes
//! have no absolute amplitude).
//!
//! 2D meshes draw their quadrilaterals. 3D meshes draw the boundary triangles of the
//! tetrahedra (faces of exactly one tet) projected orthographically onto the x-y plane,
//! the plane containing the canal axis (x along the canal), seen from +z: faces turned
//! away are skipped and the rest painted far to near (painter's algorithm), so a mode
//! swaying along the canal shows as motion in x, and one across the ampulla (z) only by
//! its colour.

use super::plot::{plot_format, register_font, PlotFormat, RED_};
use super::OutputError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use vestib_sim::modal::mesh::{Mesh2, Mesh3};

/// The mesh whose mode shapes are drawn.
#[derive(Clone, Copy, Debug)]
pub enum ModeMesh<'a> {
    /// Quadrilaterals in the x-y plane.
    D2(&'a Mesh2),
    /// Tetrahedra; their boundary is drawn projected onto the x-y plane.
    D3(&'a Mesh3),
}

/// The largest displacement of each drawn mode, as a fraction of the model's largest
/// side (bounding box).
pub const DEFORMATION_FRACTION: f64 = 0.15;

/// Matplotlib's viridis at 0, 1/8, ..., 1.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 82, 139),
    (44, 114, 142),
    (33, 145, 140),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// The viridis colour of `t` in [0, 1] (dark purple to yellow), linear between nine
/// samples of matplotlib's map; `t` is clamped to [0, 1] and NaN is 0.
pub fn viridis(t: f64) -> RGBColor {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let lerp = |p: u8, q: u8| (f64::from(p) + f * (f64::from(q) - f64::from(p))).round() as u8;
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// `c` darkened by the factor `f` in [0, 1].
fn shade(c: RGBColor, f: f64) -> RGBColor {
    let d = |v: u8| (f64::from(v) * f).round() as u8;
    RGBColor(d(c.0), d(c.1), d(c.2))
}

/// Light grey of the undeformed shape, its outline, the deformed outline.
const GHOST_FILL: RGBColor = RGBColor(228, 228, 228);
const GHOST_EDGE: RGBColor = RGBColor(150, 150, 150);
const OUTLINE: RGBColor = RGBColor(40, 40, 40);
const SUBTITLE: RGBColor = RGBColor(80, 80, 80);

/// Draws the mode shapes `shapes` (per mode, per node displacement `[ux, uy, uz]`; `uz`
/// is ignored in 2D) of `mesh` into `path` (`.png` or `.svg`), one panel per mode
/// titled with its frequency from `freqs_hz` (where given), under the figure `title`.
pub fn plot_modes(
    path: &Path,
    title: &str,
    mesh: ModeMesh,
    shapes: &[Vec<[f64; 3]>],
    freqs_hz: &[f64],
) -> Result<(), OutputError> {
    let fail = |message: String| OutputError::Plot {
        path: path.to_path_buf(),
        message,
    };
    let format = plot_format(path)?;
    let fig = Figure::new(title, mesh, shapes, freqs_hz).map_err(fail)?;
    register_font();
    let size = fig.layout.size;
    match format {
        PlotFormat::Png => fig.render(BitMapBackend::new(path, size).into_drawing_area()),
        PlotFormat::Svg => fig.render(SVGBackend::new(path, size).into_drawing_area()),
    }
    .map(|_| ())
    .map_err(fail)
}

/// The boundary triangles of a tetrahedral mesh (faces of exactly one tet), in a fixed
/// order, each counter-clockwise seen from outside. Indices must be in range.
fn boundary_triangles(mesh: &Mesh3) -> Vec<[usize; 3]> {
    // (sorted corners, oriented face) of every tet face; a face shared by two tets
    // appears twice. Sorting (not hashing) keeps the output order deterministic.
    let mut faces: Vec<([usize; 3], [usize; 3])> = Vec::with_capacity(4 * mesh.tets.len());
    for tet in &mesh.tets {
        for skip in 0..4 {
            let mut f = [0; 3];
            let mut n = 0;
            for (c, &v) in tet.iter().enumerate() {
                if c != skip {
                    f[n] = v;
                    n += 1;
                }
            }
            let p = |i: usize| mesh.nodes[i];
            let (a, b, c, o) = (p(f[0]), p(f[1]), p(f[2]), p(tet[skip]));
            let d = |x: [f64; 3], y: [f64; 3]| [x[0] - y[0], x[1] - y[1], x[2] - y[2]];
            let (e1, e2, e3) = (d(b, a), d(c, a), d(o, a));
            let normal = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            // Outward: the normal points away from the tet's fourth corner.
            if normal[0] * e3[0] + normal[1] * e3[1] + normal[2] * e3[2] > 0.0 {
                f.swap(1, 2);
            }
            let mut key = f;
            key.sort_unstable();
            faces.push((key, f));
        }
    }
    faces.sort_unstable();
    let mut out = Vec::new();
    let mut i = 0;
    while i < faces.len() {
        let mut j = i + 1;
        while j < faces.len() && faces[j].0 == faces[i].0 {
            j += 1;
        }
        if j - i == 1 {
            out.push(faces[i].1);
        }
        i = j;
    }
    out
}

/// The outline of a patch of `faces` (corners, region): the edges of exactly one face,
/// and those between faces of different regions (material interfaces), in a fixed
/// order.
fn outline_edges<'a>(faces: impl Iterator<Item = (&'a [usize], u8)>) -> Vec<[usize; 2]> {
    let mut edges: Vec<([usize; 2], u8)> = Vec::new();
    for (f, region) in faces {
        for k in 0..f.len() {
            let (a, b) = (f[k], f[(k + 1) % f.len()]);
            edges.push(([a.min(b), a.max(b)], region));
        }
    }
    edges.sort_unstable();
    let mut out = Vec::new();
    let mut i = 0;
    while i < edges.len() {
        let mut j = i + 1;
        while j < edges.len() && edges[j].0 == edges[i].0 {
            j += 1;
        }
        if j - i == 1 || edges[i].1 != edges[j - 1].1 {
            out.push(edges[i].0);
        }
        i = j;
    }
    out
}

/// Twice the signed area of a polygon (positive counter-clockwise).
fn signed_area2(p: &[[f64; 2]], f: &[usize]) -> f64 {
    (0..f.len())
        .map(|k| {
            let (a, b) = (p[f[k]], p[f[(k + 1) % f.len()]]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum()
}

/// What is drawn of a mesh, in mm: the nodes projected onto x-y, their depth z, the
/// polygons (quads, or boundary triangles whose 4th corner repeats the 3rd).
struct Scene {
    xy: Vec<[f64; 2]>,
    z: Vec<f64>,
    faces: Vec<[usize; 4]>,
    corners: usize,
    /// Faces filled grey for the undeformed shape (3D: those facing +z).
    ghost: Vec<usize>,
    /// The undeformed shape's outline (drawn deformed too).
    outline: Vec<[usize; 2]>,
    /// Clamped nodes on the drawn surface.
    marked: Vec<usize>,
    /// Largest side of the bounding box.
    extent_mm: f64,
    solid: bool,
}

impl Scene {
    fn new(mesh: ModeMesh) -> Result<Self, String> {
        type Parts<'m> = (
            Vec<[f64; 2]>,
            Vec<f64>,
            &'m [bool],
            Vec<[usize; 4]>,
            Vec<u8>,
            usize,
            bool,
        );
        let (xy, z, clamped, faces, region, corners, solid): Parts = match mesh {
            ModeMesh::D2(m) => {
                let n = m.nodes.len();
                if let Some(q) = m.quads.iter().find(|q| q.iter().any(|&i| i >= n)) {
                    return Err(format!("quad {q:?} names a node beyond the {n} nodes"));
                }
                (
                    m.nodes.iter().map(|p| [p[0] * 1e3, p[1] * 1e3]).collect(),
                    vec![0.0; n],
                    m.clamped.as_slice(),
                    m.quads.clone(),
                    (0..m.quads.len())
                        .map(|q| m.region.get(q).copied().unwrap_or(0))
                        .collect(),
                    4,
                    false,
                )
            }
            ModeMesh::D3(m) => {
                let n = m.nodes.len();
                if let Some(t) = m.tets.iter().find(|t| t.iter().any(|&i| i >= n)) {
                    return Err(format!("tet {t:?} names a node beyond the {n} nodes"));
                }
                (
                    m.nodes.iter().map(|p| [p[0] * 1e3, p[1] * 1e3]).collect(),
                    m.nodes.iter().map(|p| p[2] * 1e3).collect(),
                    m.clamped.as_slice(),
                    boundary_triangles(m)
                        .into_iter()
                        .map(|t| [t[0], t[1], t[2], t[2]])
                        .collect(),
                    Vec::new(),
                    3,
                    true,
                )
            }
        };
        if xy.is_empty() || faces.is_empty() {
            return Err("the mesh has no nodes or no elements to draw".into());
        }
        if xy.iter().any(|p| !p[0].is_finite() || !p[1].is_finite())
            || z.iter().any(|v| !v.is_finite())
        {
            return Err("the mesh has non-finite node coordinates".into());
        }
        let side = |v: &mut dyn Iterator<Item = f64>| {
            let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
            hi - lo
        };
        let extent_mm = side(&mut xy.iter().map(|p| p[0]))
            .max(side(&mut xy.iter().map(|p| p[1])))
            .max(side(&mut z.iter().copied()));
        let ghost: Vec<usize> = if solid {
            let eps = 1e-9 * extent_mm * extent_mm;
            (0..faces.len())
                .filter(|&f| signed_area2(&xy, &faces[f][..corners]) > eps)
                .collect()
        } else {
            (0..faces.len()).collect()
        };
        let outline = outline_edges(
            ghost
                .iter()
                .map(|&f| (&faces[f][..corners], region.get(f).copied().unwrap_or(0))),
        );
        let mut on_surface = vec![false; xy.len()];
        for &f in &ghost {
            for &i in &faces[f][..corners] {
                on_surface[i] = true;
            }
        }
        let marked = (0..xy.len())
            .filter(|&i| on_surface[i] && clamped.get(i).copied().unwrap_or(false))
            .collect();
        Ok(Scene {
            xy,
            z,
            faces,
            corners,
            ghost,
            outline,
            marked,
            extent_mm,
            solid,
        })
    }
}

/// One mode drawn: deformed positions (mm) and |u| / max |u| per node.
struct Deformed {
    xy: Vec<[f64; 2]>,
    z: Vec<f64>,
    magnitude: Vec<f64>,
}

impl Deformed {
    fn new(scene: &Scene, u: &[[f64; 3]], mode: usize) -> Result<Self, String> {
        if u.len() != scene.xy.len() {
            return Err(format!(
                "mode {mode} has {} nodal displacements for {} nodes",
                u.len(),
                scene.xy.len()
            ));
        }
        // In 2D only the in-plane components exist.
        let uz = |v: &[f64; 3]| if scene.solid { v[2] } else { 0.0 };
        let norm: Vec<f64> = u
            .iter()
            .map(|v| (v[0] * v[0] + v[1] * v[1] + uz(v) * uz(v)).sqrt())
            .collect();
        if norm.iter().any(|n| !n.is_finite()) {
            return Err(format!("mode {mode} has non-finite displacements"));
        }
        let max = norm.iter().copied().fold(0.0, f64::max);
        let s = if max > 0.0 {
            DEFORMATION_FRACTION * scene.extent_mm / max
        } else {
            0.0
        };
        let inv = if max > 0.0 { 1.0 / max } else { 0.0 };
        Ok(Deformed {
            xy: scene
                .xy
                .iter()
                .zip(u)
                .map(|(p, v)| [p[0] + s * v[0], p[1] + s * v[1]])
                .collect(),
            z: scene.z.iter().zip(u).map(|(p, v)| p + s * uz(v)).collect(),
            magnitude: norm.iter().map(|n| n * inv).collect(),
        })
    }
}

/// Pixel sizes of the figure: a grid of panels, a title band on top and the colour bar
/// on the right.
struct Layout {
    cols: usize,
    rows: usize,
    panel: (u32, u32),
    size: (u32, u32),
}

const TITLE_H: u32 = 64;
const CAPTION_H: u32 = 26;
const COLOR_BAR_W: u32 = 130;
const MARGIN: u32 = 8;
const MARGIN_RIGHT: u32 = 16;
const X_LABELS: u32 = 46;
const Y_LABELS: u32 = 62;

impl Layout {
    /// `aspect` is the width / height of the drawn data.
    fn new(n_panels: usize, aspect: f64) -> Self {
        let cols = if n_panels > 9 {
            4
        } else {
            n_panels.clamp(1, 3)
        };
        let rows = n_panels.div_ceil(cols).max(1);
        // About 330 x 330 px of plot per panel, at the data's aspect ratio.
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let h = (110_000.0 / aspect).sqrt();
        let (w, h) = ((aspect * h).clamp(200.0, 720.0), h.clamp(200.0, 600.0));
        let panel = (
            w.round() as u32 + Y_LABELS + MARGIN + MARGIN_RIGHT,
            h.round() as u32 + X_LABELS + 2 * MARGIN + CAPTION_H,
        );
        Layout {
            cols,
            rows,
            panel,
            size: (
                cols as u32 * panel.0 + COLOR_BAR_W,
                TITLE_H + rows as u32 * panel.1,
            ),
        }
    }
}

/// Where a panel's data coordinates (mm) fall in the image: the pixels of the plot's
/// lower-left `(x0, y0)` and upper-right `(x1, y1)` corners.
#[cfg_attr(not(test), allow(dead_code))] // the tests find pixels of known points
#[derive(Clone, Copy, Debug)]
struct PanelMap {
    x: (f64, f64),
    y: (f64, f64),
    lower_left: (i32, i32),
    upper_right: (i32, i32),
}

#[cfg_attr(not(test), allow(dead_code))]
impl PanelMap {
    fn pixel(&self, p: [f64; 2]) -> (i32, i32) {
        let fx = (p[0] - self.x.0) / (self.x.1 - self.x.0);
        let fy = (p[1] - self.y.0) / (self.y.1 - self.y.0);
        let lerp = |a: i32, b: i32, f: f64| (f64::from(a) + f * f64::from(b - a)).round() as i32;
        (
            lerp(self.lower_left.0, self.upper_right.0, fx),
            lerp(self.lower_left.1, self.upper_right.1, fy),
        )
    }
}

/// Everything to draw.
struct Figure {
    title: String,
    scene: Scene,
    modes: Vec<Deformed>,
    captions: Vec<String>,
    /// The data range shared by the panels (mm), before equal-aspect padding.
    x: (f64, f64),
    y: (f64, f64),
    layout: Layout,
}

impl Figure {
    fn new(
        title: &str,
        mesh: ModeMesh,
        shapes: &[Vec<[f64; 3]>],
        freqs_hz: &[f64],
    ) -> Result<Self, String> {
        if shapes.is_empty() {
            return Err("no mode shapes to draw".into());
        }
        let scene = Scene::new(mesh)?;
        let modes = shapes
            .iter()
            .enumerate()
            .map(|(k, u)| Deformed::new(&scene, u, k + 1))
            .collect::<Result<Vec<_>, _>>()?;
        let captions = (0..shapes.len())
            .map(|k| match freqs_hz.get(k) {
                Some(f) if f.is_finite() => format!("Mode {}: {f:.2} Hz", k + 1),
                _ => format!("Mode {}", k + 1),
            })
            .collect();
        let (mut x, mut y) = (
            (f64::INFINITY, f64::NEG_INFINITY),
            (f64::INFINITY, f64::NEG_INFINITY),
        );
        for p in scene
            .xy
            .iter()
            .chain(modes.iter().flat_map(|m| m.xy.iter()))
        {
            x = (x.0.min(p[0]), x.1.max(p[0]));
            y = (y.0.min(p[1]), y.1.max(p[1]));
        }
        let pad = 0.04 * scene.extent_mm.max(1e-9);
        let (x, y) = ((x.0 - pad, x.1 + pad), (y.0 - pad, y.1 + pad));
        let layout = Layout::new(modes.len(), (x.1 - x.0) / (y.1 - y.0));
        let subtitle = format!(
            "displacement exaggerated: max |u| drawn as {:.0} % of the model's largest side ({:.2} mm); colour |u| / max |u| per mode{}",
            100.0 * DEFORMATION_FRACTION,
            scene.extent_mm,
            if scene.solid {
                "; surface seen from +z (x-y plane)"
            } else {
                ""
            }
        );
        Ok(Figure {
            title: format!("{title}\n{subtitle}"),
            scene,
            modes,
            captions,
            x,
            y,
            layout,
        })
    }

    fn render<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, Shift>,
    ) -> Result<Vec<PanelMap>, String>
    where
        DB::ErrorType: 'static,
    {
        // Text needs the embedded font whichever entry point draws (tests render
        // directly).
        register_font();
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plot: {e}");
        root.fill(&WHITE).map_err(err)?;
        let (head, body) = root.split_vertically(TITLE_H);
        let (w, _) = head.dim_in_pixel();
        let center_top = Pos::new(HPos::Center, VPos::Top);
        let mut lines = self.title.lines();
        if let Some(t) = lines.next() {
            head.draw(&Text::new(
                t.to_string(),
                (w as i32 / 2, 8),
                TextStyle::from(("sans-serif", 22).into_font()).pos(center_top),
            ))
            .map_err(err)?;
        }
        for (k, t) in lines.enumerate() {
            head.draw(&Text::new(
                t.to_string(),
                (w as i32 / 2, 38 + 18 * k as i32),
                ("sans-serif", 14)
                    .into_font()
                    .color(&SUBTITLE)
                    .pos(center_top),
            ))
            .map_err(err)?;
        }
        let (grid, bar) = body.split_horizontally(self.layout.cols as u32 * self.layout.panel.0);
        let cells = grid.split_evenly((self.layout.rows, self.layout.cols));
        let mut maps = Vec::with_capacity(self.modes.len());
        for ((cell, mode), caption) in cells.iter().zip(&self.modes).zip(&self.captions) {
            maps.push(self.panel(cell, mode, caption)?);
        }
        self.color_bar(&bar)?;
        root.present().map_err(err)?;
        Ok(maps)
    }

    fn panel<DB: DrawingBackend>(
        &self,
        cell: &DrawingArea<DB, Shift>,
        mode: &Deformed,
        caption: &str,
    ) -> Result<PanelMap, String>
    where
        DB::ErrorType: 'static,
    {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plot: {e}");
        let (cap, body) = cell.split_vertically(CAPTION_H);
        let (cw, _) = cap.dim_in_pixel();
        cap.draw(&Text::new(
            caption.to_string(),
            ((Y_LABELS + MARGIN + cw - MARGIN_RIGHT) as i32 / 2, 6),
            TextStyle::from(("sans-serif", 17).into_font()).pos(Pos::new(HPos::Center, VPos::Top)),
        ))
        .map_err(err)?;
        let builder = || {
            let mut b = ChartBuilder::on(&body);
            b.margin(MARGIN)
                .margin_right(MARGIN_RIGHT)
                .x_label_area_size(X_LABELS)
                .y_label_area_size(Y_LABELS);
            b
        };
        // Equal scale in x and y: measure the plot area, then widen the shorter range.
        let (px, py) = builder()
            .build_cartesian_2d(0f64..1f64, 0f64..1f64)
            .map_err(err)?
            .plotting_area()
            .get_pixel_range();
        let (pw, ph) = (
            f64::from((px.end - px.start).max(1)),
            f64::from((py.end - py.start).max(1)),
        );
        let (dx, dy) = (self.x.1 - self.x.0, self.y.1 - self.y.0);
        let mm_per_px = (dx / pw).max(dy / ph);
        let (cx, cy) = (0.5 * (self.x.0 + self.x.1), 0.5 * (self.y.0 + self.y.1));
        let x = (cx - 0.5 * pw * mm_per_px, cx + 0.5 * pw * mm_per_px);
        let y = (cy - 0.5 * ph * mm_per_px, cy + 0.5 * ph * mm_per_px);
        let mut chart = builder()
            .build_cartesian_2d(x.0..x.1, y.0..y.1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("x (mm, along canal)")
            .y_desc("y (mm)")
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
            .light_line_style(WHITE.mix(0.0))
            .bold_line_style(BLACK.mix(0.06))
            .draw()
            .map_err(err)?;

        let s = &self.scene;
        let c = s.corners;
        let poly = |p: &[[f64; 2]], f: &[usize; 4]| -> Vec<(f64, f64)> {
            f[..c].iter().map(|&i| (p[i][0], p[i][1])).collect()
        };
        // The undeformed shape.
        chart
            .draw_series(
                s.ghost
                    .iter()
                    .map(|&f| Polygon::new(poly(&s.xy, &s.faces[f]), GHOST_FILL.filled())),
            )
            .map_err(err)?;
        let edge = |p: &[[f64; 2]], e: &[usize; 2]| -> Vec<(f64, f64)> {
            e.iter().map(|&i| (p[i][0], p[i][1])).collect()
        };
        chart
            .draw_series(
                s.outline
                    .iter()
                    .map(|e| PathElement::new(edge(&s.xy, e), GHOST_EDGE.stroke_width(1))),
            )
            .map_err(err)?;

        // The deformed shape: in 3D the faces turned toward +z, far to near.
        let mut order: Vec<(f64, usize)> = if s.solid {
            let eps = 1e-9 * s.extent_mm * s.extent_mm;
            (0..s.faces.len())
                .filter(|&f| signed_area2(&mode.xy, &s.faces[f][..c]) > eps)
                .map(|f| {
                    let depth = s.faces[f][..c].iter().map(|&i| mode.z[i]).sum::<f64>();
                    (depth, f)
                })
                .collect()
        } else {
            (0..s.faces.len()).map(|f| (0.0, f)).collect()
        };
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        // Element edges where the elements are large enough on screen to show them.
        let area_px: f64 = s
            .ghost
            .iter()
            .map(|&f| signed_area2(&s.xy, &s.faces[f][..c]).abs() * 0.5)
            .sum::<f64>()
            / (mm_per_px * mm_per_px);
        let cell_px = (area_px / s.ghost.len().max(1) as f64).sqrt();
        let mesh_lines = cell_px >= 9.0;
        for &(_, f) in &order {
            let face = &s.faces[f];
            let t = face[..c].iter().map(|&i| mode.magnitude[i]).sum::<f64>() / c as f64;
            let color = viridis(t);
            let pts = poly(&mode.xy, face);
            chart
                .draw_series(std::iter::once(Polygon::new(pts.clone(), color.filled())))
                .map_err(err)?;
            // The same colour around the edge closes the rasteriser's seams between
            // neighbours; darker where the mesh is to be seen.
            let mut ring = pts;
            if let Some(&first) = ring.first() {
                ring.push(first);
            }
            let stroke = if mesh_lines {
                shade(color, 0.7).stroke_width(1)
            } else {
                color.stroke_width(1)
            };
            chart
                .draw_series(std::iter::once(PathElement::new(ring, stroke)))
                .map_err(err)?;
        }
        chart
            .draw_series(
                s.outline
                    .iter()
                    .map(|e| PathElement::new(edge(&mode.xy, e), OUTLINE.stroke_width(1))),
            )
            .map_err(err)?;
        chart
            .draw_series(
                s.marked
                    .iter()
                    .map(|&i| Circle::new((mode.xy[i][0], mode.xy[i][1]), 2, RED_.filled())),
            )
            .map_err(err)?;
        Ok(PanelMap {
            x,
            y,
            lower_left: chart.backend_coord(&(x.0, y.0)),
            upper_right: chart.backend_coord(&(x.1, y.1)),
        })
    }

    /// The colour bar of |u| / max |u| and the legend, at the top of `area`.
    fn color_bar<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plot: {e}");
        let (_, h) = area.dim_in_pixel();
        let (x0, x1) = (14, 38);
        let top = (CAPTION_H + MARGIN + 30) as i32;
        let height = (h as i32 - top - 90).clamp(60, 320);
        let font = TextStyle::from(("sans-serif", 13).into_font());
        area.draw(&Text::new(
            "|u| / max |u|",
            (6, top - 24),
            ("sans-serif", 14).into_font(),
        ))
        .map_err(err)?;
        for k in 0..height {
            let t = 1.0 - f64::from(k) / f64::from(height - 1);
            area.draw(&Rectangle::new(
                [(x0, top + k), (x1, top + k + 1)],
                viridis(t).filled(),
            ))
            .map_err(err)?;
        }
        area.draw(&Rectangle::new(
            [(x0, top), (x1, top + height)],
            OUTLINE.stroke_width(1),
        ))
        .map_err(err)?;
        for k in 0..=4 {
            let y = top + (height - 1) * (4 - k) / 4;
            area.draw(&PathElement::new(
                vec![(x1, y), (x1 + 5, y)],
                OUTLINE.stroke_width(1),
            ))
            .map_err(err)?;
            area.draw(&Text::new(
                format!("{:.2}", f64::from(k) / 4.0),
                (x1 + 8, y),
                font.clone().pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(err)?;
        }
        let mut y = top + height + 26;
        area.draw(&Circle::new((x0 + 6, y), 3, RED_.filled()))
            .map_err(err)?;
        area.draw(&Text::new(
            "clamped",
            (x0 + 16, y),
            font.clone().pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(err)?;
        y += 22;
        area.draw(&Rectangle::new(
            [(x0, y - 6), (x0 + 12, y + 6)],
            GHOST_FILL.filled(),
        ))
        .map_err(err)?;
        area.draw(&Rectangle::new(
            [(x0, y - 6), (x0 + 12, y + 6)],
            GHOST_EDGE.stroke_width(1),
        ))
        .map_err(err)?;
        area.draw(&Text::new(
            "undeformed",
            (x0 + 16, y),
            font.pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(err)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vestib_sim::modal::mesh::{box_mesh, rectangle};

    /// Decodes an RGB(A) 8-bit PNG: (width, height, bytes per pixel, pixels).
    fn read_png(path: &Path) -> (u32, u32, usize, Vec<u8>) {
        let bytes = std::fs::read(path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        let bpp = match info.color_type {
            png::ColorType::Rgb => 3,
            png::ColorType::Rgba => 4,
            c => panic!("colour type {c:?}"),
        };
        buf.truncate(info.buffer_size());
        (info.width, info.height, bpp, buf)
    }

    fn pixel(img: &(u32, u32, usize, Vec<u8>), (x, y): (i32, i32)) -> [u8; 3] {
        let (w, _, bpp, buf) = img;
        let i = (y as usize * *w as usize + x as usize) * bpp;
        [buf[i], buf[i + 1], buf[i + 2]]
    }

    fn close(a: [u8; 3], b: RGBColor, tol: i32) -> bool {
        (i32::from(a[0]) - i32::from(b.0)).abs() <= tol
            && (i32::from(a[1]) - i32::from(b.1)).abs() <= tol
            && (i32::from(a[2]) - i32::from(b.2)).abs() <= tol
    }

    #[test]
    fn colour_map_endpoints_and_clamping() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(0.5), RGBColor(33, 145, 140));
        assert_eq!(viridis(-3.0), viridis(0.0));
        assert_eq!(viridis(7.0), viridis(1.0));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
        // Green rises monotonically along viridis.
        let g: Vec<u8> = (0..=20).map(|k| viridis(k as f64 / 20.0).1).collect();
        assert!(g.windows(2).all(|w| w[0] <= w[1]), "{g:?}");
    }

    #[test]
    fn boundary_of_a_tet_box_is_12_n2_outward_triangles() {
        for n in 1..=3 {
            let m = box_mesh(1.0, 1.0, 1.0, n, n, n);
            let tris = boundary_triangles(&m);
            assert_eq!(tris.len(), 12 * n * n, "n = {n}");
            for t in &tris {
                let p: Vec<[f64; 3]> = t.iter().map(|&i| m.nodes[i]).collect();
                let e1 = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
                let e2 = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
                let nrm = [
                    e1[1] * e2[2] - e1[2] * e2[1],
                    e1[2] * e2[0] - e1[0] * e2[2],
                    e1[0] * e2[1] - e1[1] * e2[0],
                ];
                // Every corner is on the box surface, and the normal points outward
                // (away from the centre).
                let c: Vec<f64> = (0..3)
                    .map(|d| (p[0][d] + p[1][d] + p[2][d]) / 3.0)
                    .collect();
                let out: f64 = (0..3).map(|d| nrm[d] * (c[d] - 0.5)).sum();
                assert!(out > 0.0, "n = {n}: {t:?} points inward");
            }
        }
        // 2D outline of a 3 x 2 quad grid: 2 (3 + 2) edges.
        let r = rectangle(3.0, 2.0, 3, 2);
        assert_eq!(outline_edges(r.quads.iter().map(|q| (&q[..], 0))).len(), 10);
        // With the first column another material: and the 2 edges between them.
        let with = |q: usize| (&r.quads[q][..], u8::from(q % 3 == 0));
        assert_eq!(outline_edges((0..r.quads.len()).map(with)).len(), 12);
    }

    /// A cantilever-like field: u_y = (x / L)^2, zero at the clamped x = 0 edge.
    fn bending(nodes: impl Iterator<Item = f64>, l: f64) -> Vec<[f64; 3]> {
        nodes.map(|x| [0.0, (x / l).powi(2), 0.0]).collect()
    }

    #[test]
    fn renders_2d_modes_with_the_colour_map() {
        let (l, h) = (2e-3, 0.5e-3);
        let m = rectangle(l, h, 8, 4);
        let u = bending(m.nodes.iter().map(|p| p[0]), l);
        // A second mode: rigid-looking sway in x, |u| = 1 everywhere but clamped nodes.
        let sway: Vec<[f64; 3]> = m
            .clamped
            .iter()
            .map(|&c| if c { [0.0; 3] } else { [1.0, 0.0, 0.0] })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("modes.png");
        plot_modes(
            &path,
            "test",
            ModeMesh::D2(&m),
            &[u.clone(), sway.clone()],
            &[10.0, 20.0],
        )
        .unwrap();
        let fig = Figure::new("test", ModeMesh::D2(&m), &[u.clone(), sway], &[10.0, 20.0]).unwrap();
        assert_eq!(fig.captions[0], "Mode 1: 10.00 Hz");
        let img = read_png(&path);
        assert_eq!((img.0, img.1), fig.layout.size);
        assert_eq!(fig.layout.cols, 2);
        // The pixel map of the panels, from an identical render.
        let maps = fig
            .render(
                BitMapBackend::new(&dir.path().join("again.png"), fig.layout.size)
                    .into_drawing_area(),
            )
            .unwrap();
        assert_eq!(maps.len(), 2);
        // Equal scale: pixels per mm the same in x and y.
        let mp = maps[0];
        let sx = f64::from(mp.upper_right.0 - mp.lower_left.0) / (mp.x.1 - mp.x.0);
        let sy = f64::from(mp.lower_left.1 - mp.upper_right.1) / (mp.y.1 - mp.y.0);
        assert!((sx / sy - 1.0).abs() < 0.02, "{sx} {sy} px/mm");
        // Mode 1: the tip (last column of quads, mean |u| (7/8)^2/2 + 1/2) against the
        // first column at the clamp (mean (1/8)^2 / 2), both at mid-height, deformed.
        let d = &fig.modes[0];
        let at = |x_mm: f64| {
            let s = DEFORMATION_FRACTION * fig.scene.extent_mm;
            // Mid-height of the second row of quads (y = 0.125-0.25 mm).
            [x_mm, 0.1875 + s * (x_mm / 2.0).powi(2)]
        };
        let tip = pixel(&img, mp.pixel(at(1.875)));
        let root = pixel(&img, mp.pixel(at(0.125)));
        assert!(
            close(tip, viridis((0.875f64.powi(2) + 1.0) / 2.0), 3),
            "tip {tip:?}"
        );
        assert!(
            close(root, viridis(0.125f64.powi(2) / 2.0), 3),
            "root {root:?}"
        );
        assert!(tip != root);
        assert!((d.magnitude.iter().copied().fold(0.0, f64::max) - 1.0).abs() < 1e-12);
        // The undeformed tip below the deformed one is light grey (ghost), not white.
        let ghost = pixel(&img, mp.pixel([1.95, 0.02]));
        assert!(close(ghost, GHOST_FILL, 2), "ghost {ghost:?}");
    }

    #[test]
    fn renders_3d_boundary_with_the_colour_map() {
        let (l, h, w) = (2e-3, 0.5e-3, 0.5e-3);
        let m = box_mesh(l, h, w, 8, 2, 2);
        let u = bending(m.nodes.iter().map(|p| p[0]), l);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("modes3.png");
        let t = std::time::Instant::now();
        plot_modes(
            &path,
            "box",
            ModeMesh::D3(&m),
            std::slice::from_ref(&u),
            &[],
        )
        .unwrap();
        let elapsed = t.elapsed();
        let fig = Figure::new("box", ModeMesh::D3(&m), &[u], &[]).unwrap();
        assert_eq!(fig.captions[0], "Mode 1");
        // Only the z = w face looks toward +z: 8 x 2 squares of 2 triangles.
        assert_eq!(fig.scene.ghost.len(), 32);
        // Clamped and on that face: the 3 nodes of x = 0, z = w.
        assert_eq!(fig.scene.marked.len(), 3);
        let img = read_png(&path);
        assert_eq!((img.0, img.1), fig.layout.size);
        let maps = fig
            .render(
                BitMapBackend::new(&dir.path().join("again.png"), fig.layout.size)
                    .into_drawing_area(),
            )
            .unwrap();
        let mp = maps[0];
        let s = DEFORMATION_FRACTION * fig.scene.extent_mm;
        let at = |x_mm: f64, y_mm: f64| [x_mm, y_mm + s * (x_mm / 2.0).powi(2)];
        // Each square of the z = w face is cut along y = x (local); the triangle above
        // the cut of the last column has mean |u| (2 (7/8)^2 + 1) / 3, below
        // ((7/8)^2 + 2) / 3; the first column's 0.005 and 0.010.
        let tip = pixel(&img, mp.pixel(at(1.8, 0.2)));
        let root = pixel(&img, mp.pixel(at(0.1, 0.2)));
        assert!(
            close(tip, viridis((2.0 * 0.875f64.powi(2) + 1.0) / 3.0), 3)
                || close(tip, viridis((0.875f64.powi(2) + 2.0) / 3.0), 3),
            "tip {tip:?}"
        );
        assert!(close(root, viridis(0.0), 4), "root {root:?}");
        assert!(elapsed.as_secs_f64() < 5.0, "{elapsed:?}");
    }

    /// Two unit cubes overlapping in x-y, the far one (z in [0, 1] mm) moving along z
    /// (|u| = 1, yellow), the near one (z in [2, 3] mm, shifted by 0.5 mm in x) still
    /// (purple): where they overlap the near one must be on top.
    #[test]
    fn painter_draws_the_nearer_surface_on_top() {
        let far = box_mesh(1e-3, 1e-3, 1e-3, 2, 2, 2);
        let mut m = far.clone();
        let n = far.nodes.len();
        m.nodes
            .extend(far.nodes.iter().map(|p| [p[0] + 0.5e-3, p[1], p[2] + 2e-3]));
        m.tets.extend(far.tets.iter().map(|t| t.map(|i| i + n)));
        m.region.extend(&far.region);
        m.clamped = vec![false; 2 * n];
        let u: Vec<[f64; 3]> = (0..2 * n)
            .map(|i| if i < n { [0.0, 0.0, 1.0] } else { [0.0; 3] })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("two.png");
        let fig = Figure::new("two", ModeMesh::D3(&m), std::slice::from_ref(&u), &[]).unwrap();
        let maps = fig
            .render(BitMapBackend::new(&path, fig.layout.size).into_drawing_area())
            .unwrap();
        let img = read_png(&path);
        let far_only = pixel(&img, maps[0].pixel([0.2, 0.6]));
        let overlap = pixel(&img, maps[0].pixel([0.8, 0.6]));
        assert!(close(far_only, viridis(1.0), 2), "far {far_only:?}");
        assert!(close(overlap, viridis(0.0), 2), "overlap {overlap:?}");
    }

    #[test]
    fn svg_and_bad_input() {
        let m = rectangle(1e-3, 1e-3, 2, 2);
        let u = vec![[0.0, 1.0, 0.0]; m.nodes.len()];
        let dir = tempfile::tempdir().unwrap();
        let svg = dir.path().join("m.svg");
        plot_modes(
            &svg,
            "t",
            ModeMesh::D2(&m),
            std::slice::from_ref(&u),
            &[1.0],
        )
        .unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.starts_with("<svg") && text.contains("Mode 1: 1.00 Hz"));
        let bad = dir.path().join("m.pdf");
        let e = plot_modes(&bad, "t", ModeMesh::D2(&m), std::slice::from_ref(&u), &[])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.pdf") && e.contains("unknown plot format"),
            "{e}"
        );
        let png = dir.path().join("m.png");
        let e = plot_modes(&png, "t", ModeMesh::D2(&m), &[u[..3].to_vec()], &[])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.png") && e.contains("3 nodal displacements for 9"),
            "{e}"
        );
        let e = plot_modes(&png, "t", ModeMesh::D2(&m), &[], &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("no mode shapes"), "{e}");
        let mut nan = u.clone();
        nan[4][1] = f64::NAN;
        let e = plot_modes(&png, "t", ModeMesh::D2(&m), &[nan], &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("non-finite"), "{e}");
        let mut broken = m.clone();
        broken.quads[0][2] = 99;
        let e = plot_modes(
            &png,
            "t",
            ModeMesh::D2(&broken),
            std::slice::from_ref(&u),
            &[],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("beyond the 9 nodes"), "{e}");
        let missing = dir.path().join("no/such/dir/m.png");
        let e = plot_modes(&missing, "t", ModeMesh::D2(&m), &[u], &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("no/such/dir/m.png"), "{e}");
    }
}
