//! The labyrinth: three semicircular canals per ear, placed with the canal-plane normals
//! of Della Santina et al. (2005), each a circular duct of major radius R with an
//! ampulla at one end, parametrised by arc length s from the cupula (s = 0) to the
//! non-ampullary end (s = L); the anterior and posterior canals' non-ampullary ends
//! meet in the common crus, which opens into the utricle, as do the ampullae and the
//! horizontal canal's non-ampullary end.
//!
//! ## Orientation and sign conventions
//!
//! Della Santina's table gives, per canal, a unit normal with the property that a head
//! rotation about an L vector (right-hand rule) excites that left canal and one about
//! an R vector inhibits that right canal. The excitatory axis `e` is therefore `+n` on
//! the left and `-n` on the right. Endolymph lags the head, so a rotation that excites
//! must push endolymph the excitatory way through the duct: ampullofugally for the
//! vertical canals and ampullopetally for the horizontal ones (Ewald's second and
//! third laws). With `s` increasing away from the ampulla, this fixes the sense in which
//! `s` runs around the canal: counter-clockwise about the *arc normal*
//! `m = -e` (vertical canals) or `m = +e` (horizontal canals). A head angular
//! acceleration `alpha` then drives the endolymph with `-alpha . m`, and the canal's
//! afferent excitation has the sign of `+V` (vertical) or `-V` (horizontal), V being
//! the volume displaced in +s (ampullofugal) direction.
//!
//! ## Placement
//!
//! Each canal's centre sits at one major radius from the vestibule, toward the canal's
//! anatomical direction (lateral-posterior for the horizontal canal, superior for the
//! anterior, posterior and slightly inferior for the posterior canal; e.g. Bradshaw et
//! al. 2010, JARO 11:145),
//! projected into the canal plane; the duct spans `arc_deg` of the circle and the gap
//! faces the vestibule. Tests check the landmarks this must reproduce: the horizontal
//! ampulla is anterior, the posterior ampulla is the canal's lowest point region when
//! upright, the anterior and posterior non-ampullary ends lie close together (the
//! common crus) above the vestibule.

use crate::constants::{AMPULLA_RADIUS_M, CANAL_MAJOR_RADIUS_M, DUCT_RADIUS_M};
use crate::math::Vector;
use std::f64::consts::PI;
use std::fmt;

/// Which inner ear: the labyrinth is modelled for both.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Ear {
    /// The left ear (+y side of the head frame).
    Left,
    /// The right ear (-y side of the head frame).
    Right,
}

/// Which of an ear's three semicircular canals.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum CanalKind {
    /// The anterior (superior) vertical canal; its non-ampullary end joins the common crus.
    Anterior,
    /// The horizontal (lateral) canal; both its ends open into the utricle.
    Horizontal,
    /// The posterior vertical canal; its non-ampullary end joins the common crus.
    Posterior,
}

/// One canal of one ear.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CanalId {
    /// The ear the canal belongs to.
    pub ear: Ear,
    /// Which of the ear's three canals.
    pub kind: CanalKind,
}

impl CanalId {
    /// All six canals: left ear then right, each anterior, horizontal, posterior (the
    /// order of [`Labyrinth::canals`]).
    pub const ALL: [CanalId; 6] = [
        CanalId {
            ear: Ear::Left,
            kind: CanalKind::Anterior,
        },
        CanalId {
            ear: Ear::Left,
            kind: CanalKind::Horizontal,
        },
        CanalId {
            ear: Ear::Left,
            kind: CanalKind::Posterior,
        },
        CanalId {
            ear: Ear::Right,
            kind: CanalKind::Anterior,
        },
        CanalId {
            ear: Ear::Right,
            kind: CanalKind::Horizontal,
        },
        CanalId {
            ear: Ear::Right,
            kind: CanalKind::Posterior,
        },
    ];

    /// `right-posterior` style name, as in scene files and CSV headers.
    pub fn name(self) -> &'static str {
        match (self.ear, self.kind) {
            (Ear::Left, CanalKind::Anterior) => "left-anterior",
            (Ear::Left, CanalKind::Horizontal) => "left-horizontal",
            (Ear::Left, CanalKind::Posterior) => "left-posterior",
            (Ear::Right, CanalKind::Anterior) => "right-anterior",
            (Ear::Right, CanalKind::Horizontal) => "right-horizontal",
            (Ear::Right, CanalKind::Posterior) => "right-posterior",
        }
    }

    /// The canal whose [`CanalId::name`] is `s` (e.g. `"right-posterior"`), or `None`.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == s)
    }

    /// Della Santina et al. 2005 (JARO 6:191), Table 1, unit normals in Reid's frame
    /// (+x nasal, +y left, +z superior): mean of the measured human labyrinths.
    pub(crate) fn della_santina_normal(self) -> Vector {
        match self.name() {
            "left-anterior" => Vector::new(-0.58954, 0.78750, -0.17971),
            "left-horizontal" => Vector::new(-0.31645, -0.04108, 0.94772),
            "left-posterior" => Vector::new(-0.69611, -0.66820, -0.26257),
            "right-anterior" => Vector::new(-0.58905, -0.78928, -0.17334),
            "right-horizontal" => Vector::new(-0.32891, 0.03566, 0.94369),
            _ => Vector::new(-0.69248, 0.66561, -0.27826),
        }
    }

    /// Head rotation about this axis (right-hand rule) excites the canal.
    pub(crate) fn excitatory_axis(self) -> Vector {
        let n = self.della_santina_normal().normalize();
        match self.ear {
            Ear::Left => n,
            Ear::Right => -n,
        }
    }

    /// +1 if ampullofugal endolymph flow (V > 0) excites this canal (vertical canals),
    /// -1 if it inhibits (horizontal canals).
    pub(crate) fn excitation_sign(self) -> f64 {
        if self.kind == CanalKind::Horizontal {
            -1.0
        } else {
            1.0
        }
    }

    /// The arc normal m: s runs counter-clockwise about it.
    pub fn arc_normal(self) -> Vector {
        self.excitatory_axis() * -self.excitation_sign()
    }
}

impl fmt::Display for CanalId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Dimensions of a canal and its ampulla. `Copy + Default`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CanalDimensions {
    /// Major radius of the canal loop, m. Default 3.2 mm (Curthoys & Oman 1987).
    pub major_radius_m: f64,
    /// Inner radius of the slender duct, m. Default 0.16 mm (Curthoys & Oman 1987).
    pub duct_radius_m: f64,
    /// Radius of the ampulla at the cupula, m. Default 0.6 mm.
    pub ampulla_radius_m: f64,
    /// Arc length over which the ampulla narrows to the duct, m. Default 1.2 mm
    /// (the human ampulla is ~1-2 mm long; Curthoys & Oman 1987).
    pub ampulla_length_m: f64,
    /// Angle of the loop occupied by the duct and ampulla, deg; the rest of the loop
    /// is the utricle. Default 240 deg.
    pub arc_deg: f64,
}

impl Default for CanalDimensions {
    fn default() -> Self {
        Self {
            major_radius_m: CANAL_MAJOR_RADIUS_M,
            duct_radius_m: DUCT_RADIUS_M,
            ampulla_radius_m: AMPULLA_RADIUS_M,
            ampulla_length_m: 1.2e-3,
            arc_deg: 240.0,
        }
    }
}

impl CanalDimensions {
    /// Arc length from the cupula to the non-ampullary end, m.
    pub(crate) fn length_m(&self) -> f64 {
        self.major_radius_m * self.arc_deg.to_radians()
    }

    /// Lumen radius at arc length s: the ampulla radius at the cupula narrowing with a
    /// cosine taper to the duct radius at `ampulla_length_m`.
    pub(crate) fn radius_at(&self, s_m: f64) -> f64 {
        if s_m >= self.ampulla_length_m {
            return self.duct_radius_m;
        }
        let x = (s_m / self.ampulla_length_m).clamp(0.0, 1.0);
        let w = 0.5 * (1.0 + (PI * x).cos());
        self.duct_radius_m + (self.ampulla_radius_m - self.duct_radius_m) * w
    }
}

/// One canal placed in the head: a circular arc.
#[derive(Clone, Debug)]
pub struct Canal {
    /// Which canal this is.
    pub id: CanalId,
    /// Its loop, duct and ampulla dimensions.
    pub dims: CanalDimensions,
    /// Centre of the loop, head frame, m (relative to the head's origin at the
    /// labyrinth of that ear).
    pub center_m: Vector,
    /// In-plane unit vector from the centre toward the vestibule (middle of the gap).
    u_gap: Vector,
    /// `m x u_gap`.
    v_gap: Vector,
    /// Arc normal m.
    pub arc_normal: Vector,
    /// Half the gap angle, rad.
    half_gap_rad: f64,
}

impl Canal {
    fn new(id: CanalId, dims: CanalDimensions, vestibule_m: Vector) -> Self {
        let m = id.arc_normal();
        // Anatomical direction from the vestibule toward the canal's centre (right ear;
        // mirrored for the left), before projection into the canal plane.
        let mirror = if id.ear == Ear::Left { -1.0 } else { 1.0 };
        let toward = match id.kind {
            CanalKind::Horizontal => Vector::new(-0.45, -0.85 * mirror, 0.0),
            CanalKind::Anterior => Vector::new(0.35, -0.35 * mirror, 0.85),
            CanalKind::Posterior => Vector::new(-0.75, -0.25 * mirror, -0.2),
        };
        let far = (toward - m * toward.dot(&m)).normalize();
        let center = vestibule_m + far * dims.major_radius_m;
        let u_gap = -far;
        let v_gap = m.cross(&u_gap);
        let half_gap_rad = 0.5 * (2.0 * PI - dims.arc_deg.to_radians());
        Self {
            id,
            dims,
            center_m: center,
            u_gap,
            v_gap,
            arc_normal: m,
            half_gap_rad,
        }
    }

    /// Arc length of the duct from the cupula (s = 0) to the non-ampullary end
    /// (s = L), m: `major_radius_m * arc_deg` in radians.
    pub fn length_m(&self) -> f64 {
        self.dims.length_m()
    }

    fn angle(&self, s_m: f64) -> f64 {
        self.half_gap_rad + s_m / self.dims.major_radius_m
    }

    /// Point on the duct's centre line at arc length s, head frame, m.
    pub fn position(&self, s_m: f64) -> Vector {
        let th = self.angle(s_m);
        let r = self.dims.major_radius_m;
        self.center_m + (self.u_gap * (r * th.cos()) + self.v_gap * (r * th.sin()))
    }

    /// Unit vector from the centre line at s toward the loop's centre (in the canal's
    /// plane, across the duct), head frame.
    pub(crate) fn inward(&self, s_m: f64) -> Vector {
        let th = self.angle(s_m);
        -(self.u_gap * th.cos() + self.v_gap * th.sin())
    }

    /// Unit tangent in the +s direction (away from the ampulla), head frame.
    pub fn tangent(&self, s_m: f64) -> Vector {
        let th = self.angle(s_m);
        self.u_gap * -th.sin() + self.v_gap * th.cos()
    }

    /// In-plane coordinates (m) of a head-frame point, for drawing the canal: along
    /// `u_gap` and `m x u_gap` from the centre.
    pub fn plane_coordinates(&self, p: Vector) -> (f64, f64) {
        let d = p - self.center_m;
        (d.dot(&self.u_gap), d.dot(&self.v_gap))
    }
}

/// A straight duct: the common crus, from the junction of the anterior and posterior
/// non-ampullary ends to the utricle.
#[derive(Clone, Debug)]
pub struct Crus {
    /// The ear whose anterior and posterior canals it joins.
    pub ear: Ear,
    /// Start at the junction: midpoint of the anterior and posterior canals'
    /// non-ampullary ends, head frame, m.
    pub start_m: Vector,
    /// End at the utricle, head frame, m.
    pub end_m: Vector,
    /// Lumen radius, m. Default 0.2 mm (the crus is wider than the ducts).
    pub radius_m: f64,
}

impl Crus {
    pub(crate) fn length_m(&self) -> f64 {
        (self.end_m - self.start_m).norm()
    }
    /// Unit vector from the junction toward the utricle, head frame.
    pub(crate) fn tangent(&self) -> Vector {
        (self.end_m - self.start_m).normalize()
    }
    /// Point at arc length `s_m` from the junction, head frame, m.
    pub(crate) fn position(&self, s_m: f64) -> Vector {
        self.start_m + self.tangent() * s_m
    }
}

/// Both ears' canals and crura.
#[derive(Clone, Debug)]
pub struct Labyrinth {
    /// The six canals, in [`CanalId::ALL`] order.
    pub canals: Vec<Canal>,
    /// The two common crura, left ear then right.
    pub crura: Vec<Crus>,
}

impl Labyrinth {
    /// The full labyrinth (both ears, all canals) with the given dimensions. Each ear's
    /// vestibule is at the origin of its own coordinates (the canals' relative
    /// placement is what matters for gravity and rotation).
    pub fn new(dims: CanalDimensions) -> Self {
        let canals: Vec<Canal> = CanalId::ALL
            .iter()
            .map(|&id| Canal::new(id, dims, Vector::zeros()))
            .collect();
        let mut crura = Vec::new();
        for ear in [Ear::Left, Ear::Right] {
            let find = |k: CanalKind| {
                canals
                    .iter()
                    .find(|c| c.id == CanalId { ear, kind: k })
                    .unwrap()
            };
            let (a, p) = (find(CanalKind::Anterior), find(CanalKind::Posterior));
            let junction = (a.position(a.length_m()) + p.position(p.length_m())) * 0.5;
            crura.push(Crus {
                ear,
                start_m: junction,
                end_m: Vector::zeros(),
                radius_m: 0.2e-3,
            });
        }
        Self { canals, crura }
    }

    /// The canal `id` (all six exist).
    pub fn canal(&self, id: CanalId) -> &Canal {
        self.canals
            .iter()
            .find(|c| c.id == id)
            .expect("all six canals exist")
    }

    pub(crate) fn crus(&self, ear: Ear) -> &Crus {
        self.crura
            .iter()
            .find(|c| c.ear == ear)
            .expect("both crura exist")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn canal(name: &str) -> Canal {
        Labyrinth::new(CanalDimensions::default())
            .canal(CanalId::parse(name).unwrap())
            .clone()
    }

    #[test]
    fn arcs_are_circles_in_the_della_santina_planes() {
        let lab = Labyrinth::new(CanalDimensions::default());
        for c in &lab.canals {
            let n = c.id.della_santina_normal().normalize();
            for i in 0..=10 {
                let s = c.length_m() * i as f64 / 10.0;
                let p = c.position(s);
                assert!(((p - c.center_m).norm() - 3.2e-3).abs() < 1e-12);
                assert!((p - c.center_m).dot(&n).abs() < 1e-12, "{} off plane", c.id);
                assert!(c.tangent(s).dot(&n).abs() < 1e-12);
                // Tangent is the derivative of position.
                let h = 1e-7;
                let d = (c.position(s + h) - c.position(s - h)) * (0.5 / h);
                assert!((d - c.tangent(s)).norm() < 1e-6);
            }
        }
    }

    #[test]
    fn anatomical_landmarks() {
        // Horizontal ampulla anterior to the non-ampullary end.
        for name in ["right-horizontal", "left-horizontal"] {
            let c = canal(name);
            assert!(c.position(0.0)[0] > c.position(c.length_m())[0], "{name}");
        }
        // Posterior ampulla below the non-ampullary (crus) end, upright, and the canal's
        // lowest point just past the ampulla in the duct (where debris settles when
        // sitting, not on the cupula).
        for name in ["right-posterior", "left-posterior"] {
            let c = canal(name);
            assert!(
                c.position(0.0)[2] < c.position(c.length_m())[2] - 1e-3,
                "{name}"
            );
            let lowest = (0..=1000)
                .map(|i| c.length_m() * i as f64 / 1000.0)
                .min_by(|a, b| c.position(*a)[2].total_cmp(&c.position(*b)[2]))
                .unwrap();
            assert!(
                lowest > c.dims.ampulla_length_m && lowest < 4e-3,
                "{name}: {lowest}"
            );
        }
        // Anterior ampulla anterior to its crus end.
        for name in ["right-anterior", "left-anterior"] {
            let c = canal(name);
            assert!(c.position(0.0)[0] > c.position(c.length_m())[0], "{name}");
        }
        // The anterior and posterior non-ampullary ends meet near the crus.
        for ear in ["right", "left"] {
            let a = canal(&format!("{ear}-anterior"));
            let p = canal(&format!("{ear}-posterior"));
            let gap = (a.position(a.length_m()) - p.position(p.length_m())).norm();
            assert!(gap < 3.5e-3, "{ear}: crus ends {gap} m apart");
        }
    }

    #[test]
    fn radius_tapers_from_ampulla_to_duct() {
        let d = CanalDimensions::default();
        assert!((d.radius_at(0.0) - 0.6e-3).abs() < 1e-15);
        assert!((d.radius_at(2e-3) - 0.16e-3).abs() < 1e-15);
        assert!(d.radius_at(0.6e-3) < 0.6e-3 && d.radius_at(0.6e-3) > 0.16e-3);
    }
}
