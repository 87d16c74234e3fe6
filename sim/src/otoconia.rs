//! Loose and attached otoconia: overdamped Stokes motion along the ducts, the pressure
//! each one puts on its canal's cupula, and what happens to them (events).
//!
//! An otoconium of radius r in endolymph relaxes to its terminal velocity within
//! `2 rho_p r^2 / (9 mu)` (40 us for r = 7.5 um, 1.8 ms for 50 um), far below the
//! head-motion time scales, so its velocity along the duct is the overdamped balance
//! (Squires et al. 2004; Rajguru et al. 2004):
//!
//! ```text
//! v = u_fluid + (rho_p - rho_f) (4/3) pi r^3 g_t / (6 pi mu r lambda_w(r / a))
//! ```
//!
//! with `g_t` the component of the effective gravity `-f` (f: specific force in the
//! head frame) along the duct's +s tangent, `u_fluid` the mean endolymph velocity in the
//! lumen (cupula volume velocity / local lumen area) and `lambda_w` the wall correction
//! for a sphere on the axis of a tube (Bohlin 1960, as tabulated by Happel & Brenner
//! 1965). The particle is treated as on the duct's axis (on-axis drag and pressure).
//! Its drag loads the endolymph: on the axis of a tube of radius a a point force F
//! raises the pressure across the cupula by `2 F / (pi a^2)` (Squires et al. 2004,
//! J Biomech 37:1137, with b = 0), so the same particle pushes about
//! `(a_ampulla / a)^2 ~ 14` times harder in the narrow duct than in the ampulla. An
//! otoconium attached to the cupula (cupulolithiasis) does not move and presses the
//! cupula with its submerged weight over the cupula's area, making it sensitive to
//! gravity. Its weight acts along the duct's axis where it sits, on one face of the
//! cupula ([`CupulaFace`]).
//!
//! Topology: a canal's s = 0 end is the cupula (a wall: the particle rests against it);
//! the horizontal canal's s = L end opens into the utricle; the anterior and posterior
//! canals' s = L ends meet at the common crus, where the particle takes whichever of
//! the three ducts gravity points down most (and stays if none), and the crus opens into
//! the utricle. A particle that reaches the utricle is repositioned and stays there.

use crate::geometry::{CanalId, CanalKind, Ear, Labyrinth};
use crate::math::Vector;
use std::f64::consts::PI;

/// Half the thickness of the cupula along the duct, m: where its faces lie from its
/// mid-plane (s = 0). A modelling value, not a measurement: the human cupula spans the
/// ampulla as a thick membrane (Selva, Oman & Stone 2009, J Vestib Res 19:95, whose
/// finite-element cupulae are some tens of um thick at the centre; no published value
/// of its thickness along the duct was found), so 50 um; a scene sets its own with
/// `attachment_offset_um`.
pub const CUPULA_HALF_THICKNESS_M: f64 = 50e-6;

/// Which face of the cupula an attached otoconium sits on (cupulolithiasis): the canal
/// side (toward the duct, s > 0) or the utricular side (toward the utricle, s < 0).
///
/// Its submerged weight pushes the cupula along the duct's axis at its own place,
/// `s = +d` on the canal face, `-d` on the utricular face (d: the cupula's
/// half-thickness plus the otoconium's radius, or a scene's `attachment_offset_um`).
/// The axis turns by `2 d / R` (R: the canal's radius) from one face to the other, so the
/// head position in which the weight has no component along the axis, the **null
/// position** of heavy-cupula nystagmus, differs between the faces, and in a position
/// between the two nulls the two faces give nystagmus of opposite direction. Clinically
/// the null ("neutral point") of heavy-cupula nystagmus lies 26.5 +- 11.6 deg of yaw
/// from supine toward the affected side (Hiruma et al. 2011, Auris Nasus Larynx 38:46;
/// 31.6 +- 22.4 deg in Ichijo 2016, Eur Arch Otorhinolaryngol 273:311); the faces move
/// the model's null by `d / R` each way (about 1 deg), well inside that spread.
/// `Midplane` puts the weight at s = 0 (the model before faces; the default).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum CupulaFace {
    /// On the cupula's mid-plane (s = 0).
    #[default]
    Midplane,
    /// On the canal side, its centre `offset_m` into the duct.
    Canal {
        /// Distance of the otoconium's centre from the mid-plane, m.
        offset_m: f64,
    },
    /// On the utricular side, its centre `offset_m` toward the utricle.
    Utricular {
        /// Distance of the otoconium's centre from the mid-plane, m.
        offset_m: f64,
    },
}

impl CupulaFace {
    /// Signed arc length where the weight acts, m (+ canal side).
    pub fn s_m(self) -> f64 {
        match self {
            CupulaFace::Midplane => 0.0,
            CupulaFace::Canal { offset_m } => offset_m,
            CupulaFace::Utricular { offset_m } => -offset_m,
        }
    }

    /// The face in words (`canal side`), or `None` on the mid-plane.
    pub fn name(self) -> Option<&'static str> {
        match self {
            CupulaFace::Midplane => None,
            CupulaFace::Canal { .. } => Some("canal side"),
            CupulaFace::Utricular { .. } => Some("utricular side"),
        }
    }
}

/// What an otoconium (or a clump of them moving together) is. `Copy`; defaults: one
/// 7.5 um radius calcite otoconium (REFERENCE section 4: 3-30 um diameter; 7.5 um is
/// Squires' "average" particle).
///
/// A **clump** of N otoconia moves as one body: its mass is theirs, its radius the
/// volume-equivalent `(sum r_i^3)^(1/3)`, and its Stokes drag that of the
/// volume-equivalent sphere times the dynamic shape factor `kappa` (Hinds 1999,
/// Aerosol Technology, 2nd ed., Table 3.2: 1.12 for two touching spheres, 1.15 for a
/// compact cluster of three, 1.17 for four or more), so a clump settles
/// `N^(2/3) / kappa` times faster than its members alone (equal members).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OtoconiumParams {
    /// Radius (volume-equivalent for a clump), m.
    pub radius_m: f64,
    /// Density, kg/m^3. Default 2700 (calcite).
    pub density_kg_m3: f64,
    /// Dynamic shape factor: drag over the volume-equivalent sphere's. 1 for one
    /// otoconium ([`clump_shape_factor`]).
    pub drag_factor: f64,
    /// How many otoconia move together (1: a single otoconium).
    pub members: usize,
}

impl Default for OtoconiumParams {
    fn default() -> Self {
        Self {
            radius_m: 7.5e-6,
            density_kg_m3: crate::constants::OTOCONIA_DENSITY_KG_M3,
            drag_factor: 1.0,
            members: 1,
        }
    }
}

/// The dynamic shape factor of a compact clump of `n` touching spheres (Hinds 1999,
/// Table 3.2): 1 for one, 1.12 for two, 1.15 for three, 1.17 for four or more.
pub fn clump_shape_factor(n: usize) -> f64 {
    match n {
        0 | 1 => 1.0,
        2 => 1.12,
        3 => 1.15,
        _ => 1.17,
    }
}

impl OtoconiumParams {
    /// A clump of otoconia of radii `radii_m` (m) moving together, of one density.
    pub fn clump(radii_m: &[f64], density_kg_m3: f64) -> Self {
        let v: f64 = radii_m.iter().map(|r| r.powi(3)).sum();
        Self {
            radius_m: v.cbrt(),
            density_kg_m3,
            drag_factor: clump_shape_factor(radii_m.len()),
            members: radii_m.len().max(1),
        }
    }

    /// Mass, kg.
    pub fn mass_kg(&self) -> f64 {
        self.density_kg_m3 * self.volume_m3()
    }
}

/// The endolymph as the particles see it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fluid {
    /// Endolymph density, kg/m^3. Default 1000
    /// ([`crate::constants::ENDOLYMPH_DENSITY_KG_M3`]).
    pub density_kg_m3: f64,
    /// Endolymph dynamic viscosity, Pa s. Default 0.85e-3
    /// ([`crate::constants::ENDOLYMPH_VISCOSITY_PA_S`]).
    pub viscosity_pa_s: f64,
}

impl Default for Fluid {
    fn default() -> Self {
        Self {
            density_kg_m3: crate::constants::ENDOLYMPH_DENSITY_KG_M3,
            viscosity_pa_s: crate::constants::ENDOLYMPH_VISCOSITY_PA_S,
        }
    }
}

/// How loose otoconia move across a duct's lumen (a scene's `[otoconia_model]`).
///
/// `OnAxis` (the default, and the model of every scene before it): each otoconium
/// stays on the duct's axis, with Bohlin's on-axis drag and the full on-axis pressure
/// `2 F / (pi a^2)` (Squires et al. 2004).
///
/// `Wall`: the otoconium also moves across the lumen under gravity's component
/// perpendicular to the duct (Stokes drag with the on-axis wall factor), and within a
/// second or so reaches the wall, where it rests at a gap `gap_ratio * r` (surface
/// roughness). Along the duct it then slides with the near-wall drag of a sphere
/// translating parallel to a plane wall near contact, `lambda = (8/15) ln(r / gap) +
/// 0.9588` (Goldman, Cox & Brenner 1967, Chem Eng Sci 22:637, eq. 2.65; 2.56 for
/// gap = 0.05 r), less a Coulomb friction `friction * N` on the wall's normal
/// reaction N (the submerged weight pressed into the wall); the endolymph carries it
/// with the Poiseuille velocity at its radial position b, `2 u_mean (1 - b^2/a^2)`.
/// What it presses on the cupula drops off the axis the same way: a point force F at
/// radius b in a Poiseuille tube raises the pressure across the tube by `2 F (1 -
/// b^2/a^2) / (pi a^2)` (Lorentz reciprocal theorem with the Poiseuille flow; Squires
/// et al. 2004 give the axial case b = 0), F being the drag it exerts on the fluid,
/// not the part of its weight the wall or friction carries. In the common crus it is
/// treated as on the axis.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Transport {
    /// On the duct's axis.
    #[default]
    OnAxis,
    /// Across the lumen to the wall, then along it.
    Wall {
        /// Gap between the otoconium and the wall at contact, in otoconium radii (0.001
        /// to 0.5; the near-contact drag needs it small).
        gap_ratio: f64,
        /// Coulomb friction coefficient on the wall (0: none).
        friction: f64,
    },
}

/// What becomes of an otoconium that reaches a utricle (a scene's `[otoconia_model]
/// utricle`).
///
/// `Absorb` (the default, and the model of every scene before it): it is repositioned
/// and stays there. `Settle`: the utricle is a region of its own, the ball about the
/// vestibule through the horizontal canal's non-ampullary opening (radius 3.2 mm with the
/// default loop); the otoconium settles in it at its free Stokes speed and slides along
/// its wall, and it re-enters a duct whose opening it reaches while gravity points into
/// that duct: the horizontal canal's non-ampullary end (a disc of the duct's radius on
/// the wall) or the common crus (a disc of the crus's radius at the vestibule), from
/// which the crus junction takes it into the anterior or posterior canal. A posterior
/// canal otoconium can so end in the horizontal canal after a roll (canal conversion,
/// a known complication of repositioning maneuvers). The ampullae are closed by their
/// cupulae.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Utricle {
    /// Repositioned for good.
    #[default]
    Absorb,
    /// Settles in the utricle and may re-enter a canal.
    Settle,
}

/// Near-wall drag factor for a sphere translating parallel to a plane wall at a gap
/// `gap_ratio` radii (Goldman, Cox & Brenner 1967, the lubrication limit; above 0.1
/// radius the far-field series of Faxen, `1 / (1 - 9/16 k + 1/8 k^3 - 45/256 k^4 -
/// 1/16 k^5)` with `k = r / h`, h the centre's distance from the wall, Happel & Brenner
/// 1965 sec. 7-4).
pub fn near_wall_factor(gap_ratio: f64) -> f64 {
    if gap_ratio < 0.1 {
        (8.0 / 15.0) * (1.0 / gap_ratio.max(1e-6)).ln() + 0.9588
    } else {
        let k = 1.0 / (1.0 + gap_ratio);
        1.0 / (1.0 - 9.0 / 16.0 * k + k.powi(3) / 8.0 - 45.0 / 256.0 * k.powi(4) - k.powi(5) / 16.0)
    }
}

/// Drag increase for a sphere of radius r moving along the axis of a tube of radius
/// a, `k = r / a`: Bohlin's (1960) series, `1 / (1 - 2.10444 k + 2.08877 k^3 -
/// 0.94813 k^5 - 1.372 k^6 + 3.87 k^8 - 4.19 k^10)` (Happel & Brenner 1965, Low Reynolds
/// Number Hydrodynamics, sec. 7-4), valid to k ~ 0.6; k is clamped there.
pub fn wall_factor(k: f64) -> f64 {
    let k = k.clamp(0.0, 0.6);
    let (k2, k3) = (k * k, k * k * k);
    let k5 = k3 * k2;
    let d = 1.0 - 2.10444 * k + 2.08877 * k3 - 0.94813 * k5 - 1.372 * k5 * k + 3.87 * k5 * k3
        - 4.19 * k5 * k5;
    1.0 / d
}

impl OtoconiumParams {
    pub(crate) fn volume_m3(&self) -> f64 {
        4.0 / 3.0 * PI * self.radius_m.powi(3)
    }

    /// Submerged weight along the duct, N, for an effective gravity component
    /// `g_along_mps2` along +s.
    pub(crate) fn force_n(&self, fluid: &Fluid, g_along_mps2: f64) -> f64 {
        (self.density_kg_m3 - fluid.density_kg_m3) * self.volume_m3() * g_along_mps2
    }

    /// Velocity relative to the fluid along +s, m/s, in a lumen of radius `lumen_m`.
    pub(crate) fn settling_velocity(&self, fluid: &Fluid, g_along_mps2: f64, lumen_m: f64) -> f64 {
        let drag = 6.0
            * PI
            * fluid.viscosity_pa_s
            * self.radius_m
            * self.drag_factor
            * wall_factor(self.radius_m / lumen_m);
        self.force_n(fluid, g_along_mps2) / drag
    }
}

/// Where an otoconium is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Location {
    /// In a canal's duct or ampulla.
    Canal {
        /// The canal.
        canal: CanalId,
        /// Arc length from the cupula (0) toward the non-ampullary end, m.
        s_m: f64,
    },
    /// In a common crus.
    Crus {
        /// The ear whose crus it is.
        ear: Ear,
        /// Distance from the anterior-posterior junction toward the utricle, m.
        s_m: f64,
    },
    /// In the utricle: repositioned.
    Utricle {
        /// The ear whose utricle it is.
        ear: Ear,
    },
}

impl Location {
    pub(crate) fn describe(&self) -> String {
        match self {
            Location::Canal { canal, s_m } => {
                format!("{canal} canal, {:.2} mm from the cupula", s_m * 1e3)
            }
            Location::Crus { ear, s_m } => {
                format!("{} common crus, {:.2} mm", ear_name(*ear), s_m * 1e3)
            }
            Location::Utricle { ear } => format!("{} utricle", ear_name(*ear)),
        }
    }

    /// Head-frame position, m (relative to that ear's vestibule).
    pub(crate) fn position(&self, lab: &Labyrinth) -> Vector {
        match *self {
            Location::Canal { canal, s_m } => lab.canal(canal).position(s_m),
            Location::Crus { ear, s_m } => lab.crus(ear).position(s_m),
            Location::Utricle { .. } => Vector::zeros(),
        }
    }
}

/// `left` or `right`, as in reports and CSV columns.
pub fn ear_name(ear: Ear) -> &'static str {
    match ear {
        Ear::Left => "left",
        Ear::Right => "right",
    }
}

/// Something that happened to an otoconium.
#[derive(Clone, Debug, PartialEq)]
pub enum EventKind {
    /// Left the canals into the utricle: repositioned.
    EnteredUtricle {
        /// The ear whose utricle it entered.
        ear: Ear,
    },
    /// Left the utricle into a duct ([`Utricle::Settle`]): a canal, or the common crus
    /// when `canal` is `None`.
    LeftUtricle {
        /// The ear whose utricle it left.
        ear: Ear,
        /// The canal it entered (`None`: the common crus).
        canal: Option<CanalId>,
    },
    /// Moved into a canal it was not in (through the common crus).
    EnteredCanal {
        /// The canal it entered.
        canal: CanalId,
    },
    /// Moved into the common crus.
    EnteredCrus {
        /// The ear whose crus it entered.
        ear: Ear,
    },
    /// Reached the cupula and rests against it.
    ReachedCupula {
        /// The canal whose cupula it reached.
        canal: CanalId,
    },
    /// Has moved slower than 1 um/s for 1 s.
    CameToRest {
        /// Where it rests.
        at: Location,
    },
}

/// Something that happened to one otoconium, and when.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Simulation time, s.
    pub t_s: f64,
    /// The otoconium's index in the setup's `otoconia`.
    pub otoconium: usize,
    /// What happened.
    pub kind: EventKind,
}

impl Event {
    /// One line for reports: `t = 12.34 s: otoconium 0 entered the right utricle
    /// (repositioned)`.
    pub fn describe(&self) -> String {
        let what = match &self.kind {
            EventKind::EnteredUtricle { ear } => {
                format!("entered the {} utricle (repositioned)", ear_name(*ear))
            }
            EventKind::LeftUtricle { ear, canal } => match canal {
                Some(c) => format!("left the {} utricle into the {c} canal", ear_name(*ear)),
                None => format!("left the {} utricle into the common crus", ear_name(*ear)),
            },
            EventKind::EnteredCanal { canal } => format!("moved into the {canal} canal"),
            EventKind::EnteredCrus { ear } => format!("entered the {} common crus", ear_name(*ear)),
            EventKind::ReachedCupula { canal } => format!("reached the {canal} cupula"),
            EventKind::CameToRest { at } => format!("came to rest: {}", at.describe()),
        };
        format!("t = {:.2} s: otoconium {} {what}", self.t_s, self.otoconium)
    }
}

/// What an otoconium moves in during one step.
#[derive(Clone, Copy)]
pub(crate) struct Surroundings<'a> {
    pub lab: &'a Labyrinth,
    pub fluid: &'a Fluid,
    /// Effective gravity (minus the specific force), head frame, m/s^2.
    pub g_eff: Vector,
    /// How otoconia move across the lumen.
    pub transport: Transport,
    /// What the utricles do with them.
    pub utricle: Utricle,
    /// Endolymph volume velocity of each canal, m^3/s (ampullofugal positive).
    pub flow_m3_s: &'a dyn Fn(CanalId) -> f64,
}

/// A speed below which an otoconium counts as still, m/s, and for how long it must
/// stay so to be "at rest", s.
const REST_SPEED_M_S: f64 = 1e-6;
const REST_TIME_S: f64 = 1.0;

/// One otoconium and its state.
#[derive(Clone, Debug)]
pub(crate) struct Otoconium {
    pub id: usize,
    pub params: OtoconiumParams,
    pub location: Location,
    /// Attached to its canal's cupula (cupulolithiasis): does not move.
    pub attached: bool,
    /// The face of the cupula it is attached to (ignored for a loose one).
    pub face: CupulaFace,
    /// Velocity along its duct at the last step, m/s.
    pub velocity_m_s: f64,
    /// Off-axis position in its duct's cross-section, m: along the duct's inward
    /// direction and along the canal's arc normal (0 on the axis; [`Transport::Wall`]).
    pub radial_m: [f64; 2],
    /// Position in its utricle, head frame relative to the vestibule, m
    /// ([`Utricle::Settle`]; the mouth it came through otherwise).
    pub utricle_m: Vector,
    placed: bool,
    still_for_s: f64,
    resting: bool,
}

impl Otoconium {
    pub(crate) fn new(
        id: usize,
        params: OtoconiumParams,
        location: Location,
        attached: bool,
    ) -> Self {
        Self {
            id,
            params,
            location,
            attached,
            face: CupulaFace::Midplane,
            velocity_m_s: 0.0,
            radial_m: [0.0, 0.0],
            utricle_m: Vector::zeros(),
            placed: false,
            still_for_s: 0.0,
            resting: false,
        }
    }

    /// Head-frame position relative to its ear's vestibule, m.
    pub(crate) fn position(&self, lab: &Labyrinth) -> Vector {
        match self.location {
            Location::Utricle { .. } => self.utricle_m,
            l => l.position(lab),
        }
    }

    /// Settles in the utricle for `dt` ([`Utricle::Settle`]) and re-enters a duct whose
    /// opening it reaches while gravity points into it.
    fn settle_in_utricle(
        &mut self,
        t_s: f64,
        dt: f64,
        env: &Surroundings,
        events: &mut Vec<Event>,
    ) {
        let Location::Utricle { ear } = self.location else {
            return;
        };
        let lab = env.lab;
        let hc = lab.canal(CanalId {
            ear,
            kind: CanalKind::Horizontal,
        });
        let crus = lab.crus(ear);
        let radius = hc.position(hc.length_m()).norm();
        let mobility = 1.0
            / (6.0
                * PI
                * env.fluid.viscosity_pa_s
                * self.params.radius_m
                * self.params.drag_factor);
        let dv = (self.params.density_kg_m3 - env.fluid.density_kg_m3) * self.params.volume_m3();
        let v = env.g_eff * (dv * mobility);
        let mut p = self.utricle_m + v * dt;
        let limit = (radius - self.params.radius_m).max(0.0);
        if p.norm() > limit {
            p *= limit / p.norm();
        }
        self.velocity_m_s = (p - self.utricle_m).norm() / dt;
        self.utricle_m = p;
        let r = self.params.radius_m;
        let hc_mouth = hc.position(hc.length_m());
        let into_hc = -hc.tangent(hc.length_m());
        let into_crus = -crus.tangent();
        let reach = |mouth: Vector, opening: f64| (p - mouth).norm() <= opening + r;
        let (canal, location) =
            if reach(hc_mouth, hc.dims.duct_radius_m) && env.g_eff.dot(&into_hc) > 0.0 {
                (
                    Some(hc.id),
                    Location::Canal {
                        canal: hc.id,
                        s_m: hc.length_m() * (1.0 - 1e-6),
                    },
                )
            } else if reach(crus.end_m, crus.radius_m) && env.g_eff.dot(&into_crus) > 0.0 {
                (
                    None,
                    Location::Crus {
                        ear,
                        s_m: crus.length_m() * (1.0 - 1e-6),
                    },
                )
            } else {
                return;
            };
        self.location = location;
        self.radial_m = [0.0, 0.0];
        self.placed = false;
        events.push(Event {
            t_s: t_s + dt,
            otoconium: self.id,
            kind: EventKind::LeftUtricle { ear, canal },
        });
    }

    /// Distance from its duct's axis over the lumen radius there (0 on the axis; 0 in
    /// the crus and the utricle).
    pub(crate) fn radial_fraction(&self, lab: &Labyrinth) -> f64 {
        match self.location {
            Location::Canal { canal, s_m } => {
                let a = lab.canal(canal).dims.radius_at(s_m);
                self.radial_m[0].hypot(self.radial_m[1]) / a
            }
            _ => 0.0,
        }
    }

    /// Largest off-axis distance at arc length s of `canal` (touching the wall at the
    /// gap), m.
    fn radial_limit(&self, lab: &Labyrinth, canal: CanalId, s_m: f64, gap_ratio: f64) -> f64 {
        let a = lab.canal(canal).dims.radius_at(s_m);
        (a - self.params.radius_m * (1.0 + gap_ratio)).max(0.0)
    }

    /// Whether it touches the wall (within 0.1% of the limit).
    fn at_wall(&self, limit_m: f64) -> bool {
        limit_m > 0.0 && self.radial_m[0].hypot(self.radial_m[1]) >= 0.999 * limit_m
    }

    /// Gravity's components across the duct at s (inward, arc normal), m/s^2.
    fn g_across(lab: &Labyrinth, canal: CanalId, s_m: f64, g_eff: Vector) -> [f64; 2] {
        let c = lab.canal(canal);
        [g_eff.dot(&c.inward(s_m)), g_eff.dot(&c.arc_normal)]
    }

    /// Puts it where a resting otoconium is under effective gravity `g_eff`: on the
    /// wall below its duct's axis (wall transport; before the first step, and on
    /// entering a duct from the utricle).
    pub(crate) fn place_at_wall(&mut self, lab: &Labyrinth, g_eff: Vector, gap_ratio: f64) {
        self.placed = true;
        let Location::Canal { canal, s_m } = self.location else {
            return;
        };
        let g = Self::g_across(lab, canal, s_m, g_eff);
        let limit = self.radial_limit(lab, canal, s_m, gap_ratio);
        let gn = g[0].hypot(g[1]);
        if gn > 0.0 {
            self.radial_m = [g[0] / gn * limit, g[1] / gn * limit];
        }
    }

    /// Moves it across the lumen for `dt` (wall transport), keeping it inside; one not
    /// yet placed is put on the wall first ([`Self::place_at_wall`]).
    fn move_across(&mut self, dt: f64, env: &Surroundings, gap_ratio: f64) {
        let Location::Canal { canal, s_m } = self.location else {
            self.radial_m = [0.0, 0.0];
            return;
        };
        let lab = env.lab;
        if !self.placed {
            self.place_at_wall(lab, env.g_eff, gap_ratio);
            return;
        }
        let g = Self::g_across(lab, canal, s_m, env.g_eff);
        let limit = self.radial_limit(lab, canal, s_m, gap_ratio);
        let a = lab.canal(canal).dims.radius_at(s_m);
        let mobility = 1.0
            / (6.0
                * PI
                * env.fluid.viscosity_pa_s
                * self.params.radius_m
                * self.params.drag_factor
                * wall_factor(self.params.radius_m / a));
        let dv = (self.params.density_kg_m3 - env.fluid.density_kg_m3) * self.params.volume_m3();
        let mut b = [
            self.radial_m[0] + dt * dv * g[0] * mobility,
            self.radial_m[1] + dt * dv * g[1] * mobility,
        ];
        let r = b[0].hypot(b[1]);
        if r > limit {
            let k = if r > 0.0 { limit / r } else { 0.0 };
            b = [b[0] * k, b[1] * k];
        }
        self.radial_m = b;
    }

    /// The force it exerts on the endolymph along +s (drag: weight along the duct less
    /// what the wall's friction takes) and its radial position over the lumen radius,
    /// at `loc` in a canal; the same as the weight along the duct on the axis.
    fn force_on_fluid(
        &self,
        lab: &Labyrinth,
        fluid: &Fluid,
        g_eff: Vector,
        transport: Transport,
        canal: CanalId,
        s_m: f64,
    ) -> (f64, f64, bool) {
        let c = lab.canal(canal);
        let f = self.params.force_n(fluid, g_eff.dot(&c.tangent(s_m)));
        let Transport::Wall {
            gap_ratio,
            friction,
        } = transport
        else {
            return (f, 0.0, false);
        };
        let a = c.dims.radius_at(s_m);
        let b = self.radial_m[0].hypot(self.radial_m[1]);
        let limit = self.radial_limit(lab, canal, s_m, gap_ratio);
        if !self.at_wall(limit) {
            return (f, b / a, false);
        }
        // The wall's normal reaction: the weight across the duct pressing outward.
        let g = Self::g_across(lab, canal, s_m, g_eff);
        let pressing = if b > 0.0 {
            (g[0] * self.radial_m[0] + g[1] * self.radial_m[1]) / b
        } else {
            0.0
        };
        let normal = self.params.force_n(fluid, pressing.max(0.0));
        let sliding = (f.abs() - friction * normal).max(0.0);
        (sliding.copysign(f), b / a, true)
    }

    /// Pressure this otoconium adds across its canal's cupula (positive: ampullofugal),
    /// Pa, for effective gravity `g_eff` (head frame, m/s^2).
    pub(crate) fn cupula_pressure(
        &self,
        lab: &Labyrinth,
        fluid: &Fluid,
        g_eff: Vector,
        transport: Transport,
    ) -> Option<(CanalId, f64)> {
        let Location::Canal { canal, s_m } = self.location else {
            return None;
        };
        let c = lab.canal(canal);
        let p = if self.attached {
            let f = self
                .params
                .force_n(fluid, g_eff.dot(&c.tangent(s_m + self.face.s_m())));
            f / (PI * c.dims.ampulla_radius_m.powi(2))
        } else {
            let (f, frac, _) = self.force_on_fluid(lab, fluid, g_eff, transport, canal, s_m);
            let a = c.dims.radius_at(s_m);
            2.0 * f * (1.0 - frac * frac) / (PI * a * a)
        };
        Some((canal, p))
    }

    /// Advances the otoconium by `dt` in `env`; pushes events.
    pub(crate) fn advance(
        &mut self,
        t_s: f64,
        dt: f64,
        env: &Surroundings,
        events: &mut Vec<Event>,
    ) {
        let Surroundings {
            lab,
            fluid,
            g_eff,
            transport,
            utricle,
            flow_m3_s,
        } = *env;
        if self.attached {
            self.velocity_m_s = 0.0;
            return;
        }
        if matches!(self.location, Location::Utricle { .. }) {
            self.velocity_m_s = 0.0;
            if utricle == Utricle::Settle {
                self.settle_in_utricle(t_s, dt, env, events);
            }
            return;
        }
        if let Transport::Wall { gap_ratio, .. } = transport {
            self.move_across(dt, env, gap_ratio);
        }
        // Substeps of at most 5 um of travel keep the midpoint rule accurate around
        // the ends and the bends.
        let v0 = self.velocity(lab, fluid, g_eff, transport, flow_m3_s, self.location);
        let n = ((v0.abs() * dt / 5e-6).ceil() as usize).clamp(1, 10_000);
        let h = dt / n as f64;
        let mut moved = 0.0;
        for i in 0..n {
            let t = t_s + i as f64 * h;
            let v1 = self.velocity(lab, fluid, g_eff, transport, flow_m3_s, self.location);
            let mid = self.displaced(self.location, 0.5 * h * v1);
            let v2 = self.velocity(lab, fluid, g_eff, transport, flow_m3_s, mid);
            moved += (h * v2).abs();
            self.move_by(h * v2, t + h, lab, g_eff, events);
            self.velocity_m_s = v2;
            if matches!(self.location, Location::Utricle { .. }) {
                break;
            }
        }
        // Rest detection.
        let speed = moved / dt;
        if speed < REST_SPEED_M_S {
            self.still_for_s += dt;
            if self.still_for_s >= REST_TIME_S && !self.resting {
                self.resting = true;
                events.push(Event {
                    t_s: t_s + dt,
                    otoconium: self.id,
                    kind: EventKind::CameToRest { at: self.location },
                });
            }
        } else {
            self.still_for_s = 0.0;
            self.resting = false;
        }
    }

    /// Velocity along the duct at `loc`, m/s.
    fn velocity(
        &self,
        lab: &Labyrinth,
        fluid: &Fluid,
        g_eff: Vector,
        transport: Transport,
        flow: &dyn Fn(CanalId) -> f64,
        loc: Location,
    ) -> f64 {
        match loc {
            Location::Canal { canal, s_m } => {
                let c = lab.canal(canal);
                let a = c.dims.radius_at(s_m);
                let u_mean = flow(canal) / (PI * a * a);
                let v = match transport {
                    Transport::OnAxis => {
                        u_mean
                            + self
                                .params
                                .settling_velocity(fluid, g_eff.dot(&c.tangent(s_m)), a)
                    }
                    Transport::Wall { gap_ratio, .. } => {
                        let (f, frac, wall) =
                            self.force_on_fluid(lab, fluid, g_eff, transport, canal, s_m);
                        let lambda = if wall {
                            near_wall_factor(gap_ratio)
                        } else {
                            wall_factor(self.params.radius_m / a)
                        };
                        let drag = 6.0
                            * PI
                            * fluid.viscosity_pa_s
                            * self.params.radius_m
                            * self.params.drag_factor
                            * lambda;
                        2.0 * u_mean * (1.0 - frac * frac) + f / drag
                    }
                };
                // Against the cupula it cannot go further.
                if s_m <= 0.0 && v < 0.0 {
                    0.0
                } else {
                    v
                }
            }
            Location::Crus { ear, .. } => {
                let cr = lab.crus(ear);
                self.params
                    .settling_velocity(fluid, g_eff.dot(&cr.tangent()), cr.radius_m)
            }
            Location::Utricle { .. } => 0.0,
        }
    }

    /// Location after moving by `ds` along the current duct, ignoring junctions
    /// (for the midpoint evaluation).
    fn displaced(&self, loc: Location, ds: f64) -> Location {
        match loc {
            Location::Canal { canal, s_m } => Location::Canal {
                canal,
                s_m: (s_m + ds).max(0.0),
            },
            Location::Crus { ear, s_m } => Location::Crus { ear, s_m: s_m + ds },
            u => u,
        }
    }

    /// Moves by `ds` and resolves the ends of the ducts.
    fn move_by(
        &mut self,
        ds: f64,
        t_s: f64,
        lab: &Labyrinth,
        g_eff: Vector,
        events: &mut Vec<Event>,
    ) {
        let id = self.id;
        let mut push = |kind| {
            events.push(Event {
                t_s,
                otoconium: id,
                kind,
            })
        };
        self.location = match self.location {
            Location::Canal { canal, s_m } => {
                let c = lab.canal(canal);
                let s = s_m + ds;
                if s <= 0.0 {
                    if s_m > 0.0 {
                        push(EventKind::ReachedCupula { canal });
                    }
                    Location::Canal { canal, s_m: 0.0 }
                } else if s >= c.length_m() {
                    if canal.kind == CanalKind::Horizontal {
                        push(EventKind::EnteredUtricle { ear: canal.ear });
                        self.utricle_m = c.position(c.length_m());
                        Location::Utricle { ear: canal.ear }
                    } else {
                        self.junction(canal.ear, Some(canal), lab, g_eff, &mut push)
                    }
                } else {
                    Location::Canal { canal, s_m: s }
                }
            }
            Location::Crus { ear, s_m } => {
                let s = s_m + ds;
                if s >= lab.crus(ear).length_m() {
                    push(EventKind::EnteredUtricle { ear });
                    self.utricle_m = lab.crus(ear).end_m;
                    Location::Utricle { ear }
                } else if s < 0.0 {
                    self.junction(ear, None, lab, g_eff, &mut push)
                } else {
                    Location::Crus { ear, s_m: s }
                }
            }
            u => u,
        };
    }

    /// At the anterior-posterior junction: take the duct gravity points down most.
    fn junction(
        &self,
        ear: Ear,
        from: Option<CanalId>,
        lab: &Labyrinth,
        g_eff: Vector,
        push: &mut dyn FnMut(EventKind),
    ) -> Location {
        let ant = CanalId {
            ear,
            kind: CanalKind::Anterior,
        };
        let post = CanalId {
            ear,
            kind: CanalKind::Posterior,
        };
        let crus = lab.crus(ear);
        let options = [
            (g_eff.dot(&crus.tangent()), None),
            (
                -g_eff.dot(&lab.canal(ant).tangent(lab.canal(ant).length_m())),
                Some(ant),
            ),
            (
                -g_eff.dot(&lab.canal(post).tangent(lab.canal(post).length_m())),
                Some(post),
            ),
        ];
        let (downhill, best) = options
            .iter()
            .copied()
            .fold((f64::NEG_INFINITY, None), |acc, o| {
                if o.0 > acc.0 {
                    (o.0, o.1)
                } else {
                    acc
                }
            });
        match best {
            None if downhill > 0.0 => {
                push(EventKind::EnteredCrus { ear });
                Location::Crus { ear, s_m: 0.0 }
            }
            Some(canal) if downhill > 0.0 => {
                if Some(canal) != from {
                    push(EventKind::EnteredCanal { canal });
                }
                let c = lab.canal(canal);
                Location::Canal {
                    canal,
                    s_m: c.length_m() - 1e-9,
                }
            }
            // Nothing is downhill: stay at the junction (top of the crus).
            _ => match from {
                Some(canal) => Location::Canal {
                    canal,
                    s_m: lab.canal(canal).length_m() - 1e-9,
                },
                None => Location::Crus { ear, s_m: 0.0 },
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::CanalDimensions;

    /// Free-stream Stokes speeds of REFERENCE section 4 (drho = 1700, mu = 0.85 mPa s,
    /// g = 9.80665): 109, 245, 981 um/s for r = 5, 7.5, 15 um.
    #[test]
    fn free_stokes_speeds() {
        let fluid = Fluid::default();
        for (r_um, v_um_s) in [(5.0, 109.0), (7.5, 245.0), (15.0, 981.0)] {
            let p = OtoconiumParams {
                radius_m: r_um * 1e-6,
                ..Default::default()
            };
            let v = p.settling_velocity(&fluid, 9.80665, 1.0) * 1e6;
            assert!((v - v_um_s).abs() / v_um_s < 0.005, "r {r_um}: {v}");
        }
    }

    #[test]
    fn wall_factor_limits() {
        assert_eq!(wall_factor(0.0), 1.0);
        // Bohlin at k = 0.3: 1 / (1 - 0.63133 + 0.05640 - 0.00230 - 0.00100 + 0.00025 - 0.00002)
        assert!((wall_factor(0.3) - 1.0 / 0.422).abs() < 0.01);
        assert!(wall_factor(0.9).is_finite());
    }

    #[test]
    fn near_wall_factor_follows_goldman_cox_brenner() {
        // (8/15) ln(20) + 0.9588 = 2.5565 at a gap of 0.05 radii.
        assert!((near_wall_factor(0.05) - 2.5565).abs() < 1e-3);
        // The lubrication and far-field branches meet within 10% at 0.1 radii.
        let (lub, far) = (near_wall_factor(0.0999), near_wall_factor(0.1));
        assert!((lub - far).abs() / far < 0.1, "{lub} vs {far}");
        assert!(near_wall_factor(0.01) > near_wall_factor(0.05));
        // Far away: Stokes.
        assert!((near_wall_factor(100.0) - 1.0).abs() < 0.01);
    }

    /// An otoconium on a straight stretch with gravity along the duct and into the
    /// wall: it crosses the lumen in about (a - r) / v_perp, then slides at the free
    /// Stokes speed over the near-wall factor, pressing `(1 - b^2/a^2)` of the axial
    /// pressure on the cupula; friction that carries all its weight along the duct
    /// stops it.
    /// An attached otoconium's weight acts along the axis at its face: in the canal's
    /// plane the null gravity directions of the two faces are `2 d / R` apart, and at the
    /// mid-plane's null the faces press the cupula equally hard in opposite senses, by
    /// `sin(d / R)` of the weight in the plane.
    #[test]
    fn the_cupulas_faces_move_the_null_by_d_over_r() {
        let lab = Labyrinth::new(CanalDimensions::default());
        let hc = CanalId::parse("right-horizontal").unwrap();
        let c = lab.canal(hc);
        let fluid = Fluid::default();
        let params = OtoconiumParams::default();
        let d = CUPULA_HALF_THICKNESS_M + params.radius_m;
        let r = c.dims.major_radius_m;
        let (lab, fluid) = (&lab, &fluid);
        let at = |face| {
            let mut o = Otoconium::new(
                0,
                params,
                Location::Canal {
                    canal: hc,
                    s_m: 0.0,
                },
                true,
            );
            o.face = face;
            move |g: Vector| {
                o.cupula_pressure(lab, fluid, g, Transport::OnAxis)
                    .unwrap()
                    .1
            }
        };
        let mid = at(CupulaFace::Midplane);
        let canal = at(CupulaFace::Canal { offset_m: d });
        let utricular = at(CupulaFace::Utricular { offset_m: d });
        // Gravity in the canal's plane at angle phi from the mid-plane's tangent.
        let t0 = c.tangent(0.0);
        let n = hc.arc_normal().cross(&t0);
        let g = |phi: f64| (t0 * phi.cos() + n * phi.sin()) * 9.81;
        let null = |p: &dyn Fn(Vector) -> f64| {
            // Bisection for p(g(phi)) = 0 with phi near 90 deg.
            let (mut lo, mut hi) = (0.3 * PI, 0.7 * PI);
            assert!(p(g(lo)) * p(g(hi)) < 0.0);
            for _ in 0..80 {
                let m = 0.5 * (lo + hi);
                if p(g(lo)) * p(g(m)) <= 0.0 {
                    hi = m;
                } else {
                    lo = m;
                }
            }
            0.5 * (lo + hi)
        };
        let (n_mid, n_canal, n_utr) = (null(&mid), null(&canal), null(&utricular));
        assert!((n_mid - 0.5 * PI).abs() < 1e-9, "{n_mid}");
        assert!(((n_canal - n_utr).abs() - 2.0 * d / r).abs() < 1e-9);
        assert!(((n_canal - n_mid).abs() - d / r).abs() < 1e-9);
        let full = mid(t0 * 9.81);
        let (pc, pu) = (canal(g(n_mid)), utricular(g(n_mid)));
        assert!(pc * pu < 0.0, "{pc} {pu}");
        assert!((pc.abs() - full.abs() * (d / r).sin()).abs() < 1e-9 * full.abs());
        assert!((pc + pu).abs() < 1e-9 * full.abs());
    }

    #[test]
    fn at_the_wall_it_slides_slower_and_presses_less() {
        let lab = Labyrinth::new(CanalDimensions::default());
        let pc = CanalId::parse("right-posterior").unwrap();
        let c = lab.canal(pc);
        let s0 = 6.0e-3;
        let fluid = Fluid::default();
        let params = OtoconiumParams::default();
        let a = c.dims.radius_at(s0);
        let gap = 0.05;
        let transport = Transport::Wall {
            gap_ratio: gap,
            friction: 0.0,
        };
        // Half of g along +s, the rest outward across the duct (away from the centre).
        let g = c.tangent(s0) * 4.9 - c.inward(s0) * (9.81f64.powi(2) - 4.9f64.powi(2)).sqrt();
        let mut o = Otoconium::new(0, params, Location::Canal { canal: pc, s_m: s0 }, false);
        o.placed = true;
        let env = |transport| Surroundings {
            lab: &lab,
            fluid: &fluid,
            g_eff: g,
            transport,
            utricle: Utricle::Absorb,
            flow_m3_s: &|_| 0.0,
        };
        let mut ev = Vec::new();
        // From the axis to the wall.
        let limit = a - params.radius_m * (1.0 + gap);
        let v_perp = params.settling_velocity(&fluid, g.dot(&-c.inward(s0)), a);
        let mut t = 0.0;
        while !o.at_wall(o.radial_limit(&lab, pc, s0, gap)) && t < 10.0 {
            o.move_across(0.001, &env(transport), gap);
            t += 0.001;
        }
        assert!(
            (t - limit / v_perp).abs() < 0.01,
            "{t} vs {}",
            limit / v_perp
        );
        assert!(t < 1.5, "reaches the wall within about a second: {t} s");
        // Sliding speed and pressure at the wall.
        o.advance(0.0, 0.01, &env(transport), &mut ev);
        let free = params.settling_velocity(&fluid, 4.9, 1.0);
        let want = free / near_wall_factor(gap);
        assert!(
            (o.velocity_m_s - want).abs() < 0.02 * want,
            "{} vs {want}",
            o.velocity_m_s
        );
        let (_, p_wall) = o.cupula_pressure(&lab, &fluid, g, transport).unwrap();
        let frac = limit / a;
        let p_axis = 2.0 * params.force_n(&fluid, 4.9) / (PI * a * a);
        assert!((p_wall - p_axis * (1.0 - frac * frac)).abs() < 0.02 * p_axis);
        assert!(p_wall < 0.2 * p_axis, "{p_wall} vs {p_axis}");
        // Friction 0.6 against tan(30 deg) = 0.577: it stays where it is.
        let stuck = Transport::Wall {
            gap_ratio: gap,
            friction: 0.6,
        };
        o.advance(0.01, 0.01, &env(stuck), &mut ev);
        assert!(o.velocity_m_s.abs() < 1e-12, "{}", o.velocity_m_s);
        let (_, p_stuck) = o.cupula_pressure(&lab, &fluid, g, stuck).unwrap();
        assert!(p_stuck.abs() < 1e-12);
    }

    /// Extreme cases of the wall transport: a particle wider than the duct stays on
    /// the axis, and a step far longer than the crossing time keeps it inside the
    /// lumen; everything stays finite.
    #[test]
    fn wall_transport_survives_extreme_particles_and_steps() {
        let lab = Labyrinth::new(CanalDimensions::default());
        let pc = CanalId::parse("right-posterior").unwrap();
        let c = lab.canal(pc);
        let transport = Transport::Wall {
            gap_ratio: 0.001,
            friction: 2.0,
        };
        let g = c.inward(6e-3) * -9.81 + c.tangent(6e-3) * 9.81;
        let env = Surroundings {
            lab: &lab,
            fluid: &Fluid::default(),
            g_eff: g,
            transport,
            utricle: Utricle::Absorb,
            flow_m3_s: &|_| 1e-9,
        };
        for (r, dt) in [(200e-6, 0.01), (7.5e-6, 5.0), (1e-7, 0.5)] {
            let mut o = Otoconium::new(
                0,
                OtoconiumParams {
                    radius_m: r,
                    ..Default::default()
                },
                Location::Canal {
                    canal: pc,
                    s_m: 6e-3,
                },
                false,
            );
            let mut ev = Vec::new();
            for k in 0..5 {
                o.advance(k as f64 * dt, dt, &env, &mut ev);
                let f = o.radial_fraction(&lab);
                assert!(f.is_finite() && (0.0..=1.0).contains(&f), "r {r}: {f}");
                assert!(o.velocity_m_s.is_finite());
                let (_, p) = o
                    .cupula_pressure(&lab, &Fluid::default(), g, transport)
                    .unwrap();
                assert!(p.is_finite());
            }
        }
    }

    /// Settling in the utricle: from near the vestibule, gravity toward the horizontal
    /// canal's opening carries an otoconium there at its free Stokes speed and into the
    /// canal (canal conversion, with its event); gravity the other way leaves it on the
    /// utricle's far wall.
    #[test]
    fn from_the_utricle_an_otoconium_reenters_the_canal_it_falls_into() {
        let lab = Labyrinth::new(CanalDimensions::default());
        let hc = lab.canal(CanalId::parse("right-horizontal").unwrap());
        let mouth = hc.position(hc.length_m());
        let fluid = Fluid::default();
        let params = OtoconiumParams::default();
        let v = params.settling_velocity(&fluid, 9.81, f64::INFINITY);
        for (sign, enters) in [(1.0, true), (-1.0, false)] {
            let g = mouth.normalize() * (9.81 * sign);
            let env = Surroundings {
                lab: &lab,
                fluid: &fluid,
                g_eff: g,
                transport: Transport::OnAxis,
                utricle: Utricle::Settle,
                flow_m3_s: &|_| 0.0,
            };
            let mut o = Otoconium::new(0, params, Location::Utricle { ear: Ear::Right }, false);
            // A quarter of the way from the vestibule (the crus's mouth) to the canal's.
            o.utricle_m = mouth * 0.25;
            let mut ev = Vec::new();
            let dt = 0.01;
            for k in 0..6000 {
                o.advance(k as f64 * dt, dt, &env, &mut ev);
                if !matches!(o.location, Location::Utricle { .. }) {
                    break;
                }
            }
            if enters {
                assert!(
                    matches!(o.location, Location::Canal { canal, .. } if canal == hc.id),
                    "{:?} {:?} into {}",
                    o.location,
                    o.position(&lab),
                    g.normalize().dot(&-hc.tangent(hc.length_m()))
                );
                let e = ev
                    .iter()
                    .find(|e| matches!(e.kind, EventKind::LeftUtricle { .. }))
                    .unwrap();
                assert_eq!(
                    e.kind,
                    EventKind::LeftUtricle {
                        ear: Ear::Right,
                        canal: Some(hc.id)
                    }
                );
                assert_eq!(e.describe(), format!("t = {:.2} s: otoconium 0 left the right utricle into the right-horizontal canal", e.t_s));
                // It enters once within the opening: the distance less the opening.
                let want = (0.75 * mouth.norm() - hc.dims.duct_radius_m - params.radius_m) / v;
                assert!((e.t_s - want).abs() < 0.05 * want, "{} vs {want}", e.t_s);
            } else {
                assert!(matches!(o.location, Location::Utricle { .. }));
                let far = mouth.norm() - params.radius_m;
                assert!((o.position(&lab) + mouth.normalize() * far).norm() < 1e-9);
                assert!(ev.is_empty(), "{ev:?}");
            }
        }
    }

    #[test]
    fn horizontal_canal_exit_is_repositioning() {
        let lab = Labyrinth::new(CanalDimensions::default());
        let hc = CanalId::parse("right-horizontal").unwrap();
        let c = lab.canal(hc);
        let mut o = Otoconium::new(
            0,
            OtoconiumParams::default(),
            Location::Canal {
                canal: hc,
                s_m: c.length_m() - 1e-6,
            },
            false,
        );
        let mut ev = Vec::new();
        // Gravity along +s at the end: it leaves into the utricle.
        let g = c.tangent(c.length_m()) * 9.8;
        let env = Surroundings {
            lab: &lab,
            fluid: &Fluid::default(),
            g_eff: g,
            transport: Transport::OnAxis,
            utricle: Utricle::Absorb,
            flow_m3_s: &|_| 0.0,
        };
        o.advance(0.0, 0.01, &env, &mut ev);
        assert_eq!(o.location, Location::Utricle { ear: Ear::Right });
        assert!(matches!(
            ev[0].kind,
            EventKind::EnteredUtricle { ear: Ear::Right }
        ));
    }
}
