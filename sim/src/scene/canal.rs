//! Canal scenes (a `[labyrinth]` table): the lumped canals, otoconia and head motion a
//! file declares, and only those. Every table rejects unknown keys, naming them.
//!
//! ```toml
//! [scene]
//! name = "epley-right-posterior"
//! description = "Epley maneuver for right posterior-canal canalithiasis"
//! duration_s = 60            # default: the motion's duration
//! dt_s = 0.001               # integrator step, s (default 0.001)
//! output_every_s = 0.01      # default 0.01
//! integrator = "exponential" # exponential (default, L-stable) | tr-bdf2 | rk4
//! threshold_pl = 30          # response threshold for latency/duration, pL (default 30)
//!
//! [labyrinth]
//! canals = ["right-posterior", "right-horizontal", "right-anterior"]  # or "right", "left", "both"
//! duct_radius_um = 160       # optional (default 160, Curthoys & Oman 1987)
//!
//! [cupula]                   # optional; the lumped volume model
//! long_time_constant_s = 5
//! short_time_constant_s = 0.00376   # default: rho a^2 / (8 mu) of the duct
//!
//! [endolymph]                # optional
//! density_kg_m3 = 1000
//! viscosity_pa_s = 0.00085
//!
//! [[otoconia]]               # zero or more
//! canal = "right-posterior"
//! radius_um = 7.5
//! at = "lowest"              # lowest | cupula | middle | end, or s_mm = 2.0
//! count = 1                  # identical otoconia at the same place
//! attached = false           # true: stuck to the cupula (cupulolithiasis)
//! attachment = "canal"       # attached: canal | utricular | midplane (default) face
//! attachment_offset_um = 57.5  # its centre from the cupula's mid-plane (default:
//!                            # 50 um half-thickness + its radius; `CupulaFace`)
//!
//! [[otoconia]]               # a clump: otoconia moving together as one body
//! canal = "right-posterior"
//! clump_radii_um = [7.5, 7.5, 5, 10]
//!
//! [[otoconia]]               # a population: sizes and starts drawn with a seed
//! canal = "right-posterior"
//! population = 20
//! diameter_um = [3, 30]      # default: the published 3-30 um
//! size = "log-uniform"       # or "uniform"
//! spread_mm = 0.5            # starts uniform within +-0.5 mm of `at`
//! seed = 1                 # default 1
//!
//! [otoconia_model]           # optional: how otoconia cross the lumen (`Transport`)
//! transport = "wall"         # axis (default) | wall: near-wall drag, friction
//! gap_ratio = 0.05           # gap at the wall, otoconium radii
//! friction = 0.0             # Coulomb coefficient on the wall
//! utricle = "settle"         # absorb (default) | settle: may re-enter a canal
//!
//! [eye]                      # optional: afferents, VOR, velocity storage (`eye`)
//! velocity_storage = true
//! vor_gain = [0.6, 0.9, 0.95]  # about the head's x (torsion), y, z
//!
//! [motion]                   # see `motion::spec` (maneuver, profile, keyframes,
//! kind = "maneuver"          # omega-csv) or kind = "recording" (vestib replay)
//! name = "epley"
//! side = "right"
//! ```

use crate::cupula::CupulaParams;
use crate::geometry::{CanalDimensions, CanalId, Labyrinth};
use crate::integrate::IntegratorKind;
use crate::limits;
use crate::math::Vector;
use crate::motion::{HeadMotion, MotionSpec};
use crate::otoconia::{
    CupulaFace, Fluid, Location, OtoconiumParams, Transport, Utricle, CUPULA_HALF_THICKNESS_M,
};
use crate::simulation::{OtoconiumSpec, SimulationSetup};
use serde::Deserialize;
use std::path::{Path, PathBuf};

use super::{RawCanalScene, SceneError, SceneFile};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLabyrinth {
    canals: Vec<String>,
    duct_radius_um: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCupula {
    #[serde(default)]
    model: Option<String>,
    long_time_constant_s: Option<f64>,
    short_time_constant_s: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawEndolymph {
    density_kg_m3: Option<f64>,
    viscosity_pa_s: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawOtoconium {
    canal: String,
    radius_um: Option<f64>,
    density_kg_m3: Option<f64>,
    at: Option<String>,
    s_mm: Option<f64>,
    count: Option<usize>,
    #[serde(default)]
    attached: bool,
    attachment: Option<String>,
    attachment_offset_um: Option<f64>,
    clump_radii_um: Option<Vec<f64>>,
    population: Option<usize>,
    diameter_um: Option<[f64; 2]>,
    size: Option<String>,
    spread_mm: Option<f64>,
    seed: Option<u64>,
}

/// The `[otoconia_model]` table: how loose otoconia move across the lumen
/// ([`Transport`]).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawOtoconiaModel {
    transport: Option<String>,
    utricle: Option<String>,
    gap_ratio: Option<f64>,
    friction: Option<f64>,
}

impl RawOtoconiaModel {
    fn utricle(&self) -> Result<Utricle, String> {
        match self.utricle.as_deref() {
            None | Some("absorb") => Ok(Utricle::Absorb),
            Some("settle") => Ok(Utricle::Settle),
            Some(other) => Err(format!(
                "[otoconia_model]: utricle = \"{other}\": use absorb (default: repositioned for good) or settle (settles, may re-enter a canal)"
            )),
        }
    }

    fn transport(&self) -> Result<Transport, String> {
        let here = "[otoconia_model]";
        match self.transport.as_deref() {
            None | Some("axis") => {
                if self.gap_ratio.is_some() || self.friction.is_some() {
                    return Err(format!(
                        "{here}: gap_ratio and friction belong to transport = \"wall\""
                    ));
                }
                Ok(Transport::OnAxis)
            }
            Some("wall") => {
                let gap_ratio = self.gap_ratio.unwrap_or(DEFAULT_GAP_RATIO);
                if !(gap_ratio.is_finite() && (0.001..=0.5).contains(&gap_ratio)) {
                    return Err(format!(
                        "{here}: gap_ratio = {gap_ratio}: use 0.001 to 0.5 otoconium radii"
                    ));
                }
                let friction = self.friction.unwrap_or(0.0);
                if !(friction.is_finite() && (0.0..=2.0).contains(&friction)) {
                    return Err(format!("{here}: friction = {friction}: use 0 to 2"));
                }
                Ok(Transport::Wall {
                    gap_ratio,
                    friction,
                })
            }
            Some(other) => Err(format!(
                "{here}: transport = \"{other}\": use axis (default) or wall"
            )),
        }
    }
}

/// The gap between an otoconium at the wall and the wall, in its radii, when a scene
/// does not give one: 5% (a roughness scale; the near-wall drag grows only with its
/// logarithm: 2.2 at 10%, 2.6 at 5%, 3.4 at 1%).
const DEFAULT_GAP_RATIO: f64 = 0.05;

/// The published size range of human otoconia, diameter, um (the thesis, after its
/// ref. 22; REFERENCE section 4): a population's default `diameter_um`.
const OTOCONIA_DIAMETER_RANGE_UM: [f64; 2] = [3.0, 30.0];

/// Largest time step of a canal run, s (`[scene] dt_s`, and the `--dt-s` and
/// `--dt-max-s` flags that override it): the cupula's long time constant is about 5 s,
/// so a coarser step resolves nothing.
pub const MAX_DT_S: f64 = 1.0;

/// Densest otoconium a scene may declare, kg/m^3: calcite is 2710 (the default);
/// 20 000 (about gold's) leaves room for heavy test particles and rejects typos whose
/// settling speed no step resolves.
const MAX_OTOCONIUM_DENSITY_KG_M3: f64 = 20_000.0;

/// A recording named by a scene's `[motion] kind = "recording"`, replayed by the host.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordingRef {
    /// Always `recording` (the `[motion]` tag).
    pub kind: String,
    /// Path relative to the scene file.
    pub path: PathBuf,
    /// Head-motion method (`auto`, `tilt`, `fusion`, `pendulum`). Default auto.
    #[serde(default)]
    pub method: Option<String>,
    /// Sensor axes onto the head frame, `+x,-z,+y` style.
    #[serde(default)]
    pub placement: Option<String>,
}

/// What drives the scene.
#[derive(Clone, Debug, PartialEq)]
pub enum SceneMotion {
    /// A motion the simulator builds (maneuver, profile, keyframes, omega CSV).
    Spec(MotionSpec),
    /// A recording the host reads and turns into head motion.
    Recording(RecordingRef),
}

/// Where an otoconium starts, before the head's initial posture is known.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StartAt {
    /// The canal's lowest point in the head's initial posture.
    Lowest,
    /// On the cupula (s = 0).
    Cupula,
    /// Half way along the canal.
    Middle,
    /// Just before the non-ampullary end.
    End,
    /// At this arc length from the cupula, m.
    ArcLength(f64),
}

/// One otoconium as a scene declares it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OtoconiumDecl {
    /// The canal it starts in.
    pub canal: CanalId,
    /// Radius and density.
    pub params: OtoconiumParams,
    /// Where in the canal it starts.
    pub at: StartAt,
    /// Stuck to the cupula (cupulolithiasis).
    pub attached: bool,
    /// The face of the cupula it is stuck to (attached ones).
    pub face: CupulaFace,
    /// Added to the start's arc length once it is resolved (a population's spread), m;
    /// the result is kept inside the canal.
    pub offset_m: f64,
}

/// A parsed canal scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// `[scene] name`.
    pub name: String,
    /// `[scene] description` (may be empty).
    pub description: String,
    /// The file it was read from (anchors relative paths).
    pub source: PathBuf,
    /// The canals simulated, each once.
    pub canals: Vec<CanalId>,
    /// The canals' dimensions (`[labyrinth] duct_radius_um`; the rest default).
    pub dims: CanalDimensions,
    /// The lumped cupula model.
    pub cupula: CupulaParams,
    /// The endolymph.
    pub fluid: Fluid,
    /// The declared otoconia (`count` copies each).
    pub otoconia: Vec<OtoconiumDecl>,
    /// The integrator of the cupula-endolymph system.
    pub integrator: IntegratorKind,
    /// Time step, s.
    pub dt_s: f64,
    /// Output interval, s (at least one step).
    pub output_every_s: f64,
    /// End time, s (default: the motion's duration).
    pub duration_s: Option<f64>,
    /// Response threshold for latency and duration, pL.
    pub threshold_pl: f64,
    /// What drives the scene.
    pub motion: SceneMotion,
    /// Afferents, VOR and velocity storage (`[eye]`, optional; [`crate::eye`]).
    pub eye: crate::eye::EyeParams,
    /// How loose otoconia move across the lumen (`[otoconia_model]`, optional).
    pub transport: Transport,
    /// What the utricles do with otoconia (`[otoconia_model] utricle`).
    pub utricle: Utricle,
}

const CANAL_CHOICES: &str = "left-anterior, left-horizontal, left-posterior, right-anterior, \
     right-horizontal, right-posterior, or left, right, both";

impl Scene {
    /// Reads a canal scene file (an error names the file, and says so if the file is
    /// another kind of scene).
    pub fn from_file(path: &Path) -> Result<Self, SceneError> {
        SceneFile::from_file(path)?.into_canal()
    }

    /// Parses canal-scene text; `path` names it in errors and anchors relative paths.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, SceneError> {
        SceneFile::from_toml(text, path)?.into_canal()
    }

    /// The scene from its parsed tables, in the order a reader checks them: the canals,
    /// the cupula and endolymph, the otoconia, the time stepping, the motion.
    pub(super) fn from_raw(raw: RawCanalScene, path: &Path) -> Result<Self, SceneError> {
        let err = |message: String| SceneError {
            path: path.to_path_buf(),
            message,
        };
        let canals = declared_canals(&raw.labyrinth).map_err(err)?;
        let dims = canal_dimensions(&raw.labyrinth).map_err(err)?;
        let (mut cupula, fluid) =
            cupula_and_fluid(raw.cupula.as_ref(), raw.endolymph.as_ref()).map_err(err)?;
        cupula.duct_radius_m = dims.duct_radius_m;
        cupula
            .validate()
            .map_err(|e| err(format!("[labyrinth]/[cupula]: {e}")))?;
        let otoconia = otoconia(&raw.otoconia, &canals, &fluid, &dims).map_err(err)?;
        let meta = &raw.meta;
        let dt_s = meta.dt_s.unwrap_or(1e-3);
        if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= MAX_DT_S) {
            return Err(err(format!(
                "[scene] dt_s = {}: use a step in (0, {MAX_DT_S}] s",
                super::num(dt_s)
            )));
        }
        let output_every_s = meta.output_every_s.unwrap_or(0.01);
        if !(output_every_s > 0.0 && limits::DURATION_S.allows(output_every_s)) {
            return Err(err(format!(
                "[scene] output_every_s = {}: use a positive interval in s, {} \
                 (it is rounded to whole steps of dt_s)",
                super::num(output_every_s),
                limits::DURATION_S.hint()
            )));
        }
        let output_every_s = output_every_s.max(dt_s);
        if let Some(d) = meta.duration_s {
            if !(d > 0.0 && limits::DURATION_S.allows(d)) {
                return Err(err(format!(
                    "[scene] duration_s = {}: use a positive number of seconds, {}",
                    super::num(d),
                    limits::DURATION_S.hint()
                )));
            }
            if let Err(e) = crate::simulation::run_size(d, dt_s, output_every_s) {
                return Err(err(format!("[scene] duration_s / dt_s: {e}")));
            }
        }
        let threshold_pl = meta.threshold_pl.unwrap_or(30.0);
        if !(threshold_pl > 0.0 && threshold_pl <= 1e6) {
            return Err(err(format!(
                "[scene] threshold_pl = {}: use a volume in (0, 1e6] pL (default 30)",
                super::num(threshold_pl)
            )));
        }
        let motion = scene_motion(raw.motion, path).map_err(err)?;
        let eye = raw.eye.unwrap_or_default();
        eye.validate().map_err(err)?;
        let (transport, utricle) = match &raw.otoconia_model {
            Some(m) => (m.transport().map_err(err)?, m.utricle().map_err(err)?),
            None => (Transport::OnAxis, Utricle::Absorb),
        };
        Ok(Scene {
            name: raw.head.name,
            description: raw.head.description,
            source: path.to_path_buf(),
            canals,
            dims,
            cupula,
            fluid,
            otoconia,
            integrator: meta.integrator.unwrap_or_default(),
            dt_s,
            output_every_s,
            duration_s: meta.duration_s,
            // Squires et al. 2004: ~30 pL of cupula volume displacement, ~2 deg/s of
            // nystagmus, is about the perception threshold.
            threshold_pl,
            motion,
            eye,
            transport,
            utricle,
        })
    }

    /// The motion of a scene that names one (not a recording).
    pub fn build_motion(&self) -> Result<Box<dyn HeadMotion>, SceneError> {
        let err = |message: String| SceneError {
            path: self.source.clone(),
            message,
        };
        match &self.motion {
            SceneMotion::Spec(s) => s
                .build(self.source.parent().unwrap_or(Path::new(".")))
                .map_err(|e| err(format!("[motion]: {e}"))),
            SceneMotion::Recording(r) => Err(err(format!(
                "[motion] is the recording {}: run it with `vestib replay` or `vestib simulate` (the host reads recordings)",
                r.path.display()
            ))),
        }
    }

    /// The simulation setup for a given motion: otoconia placed in the head's initial
    /// posture.
    pub fn setup(&self, motion: &dyn HeadMotion) -> SimulationSetup {
        let dims = self.dims;
        let lab = Labyrinth::new(dims);
        let g0 = -motion.state(0.0).specific_force_mps2;
        let otoconia = self
            .otoconia
            .iter()
            .map(|o| {
                let c = lab.canal(o.canal);
                let s_m = match o.at {
                    StartAt::Lowest => lowest_point(&lab, o.canal, g0),
                    StartAt::Cupula => 0.0,
                    StartAt::Middle => 0.5 * c.length_m(),
                    StartAt::End => c.length_m() * 0.999,
                    StartAt::ArcLength(s) => s,
                };
                let s_m = (s_m + o.offset_m).clamp(0.0, c.length_m() * 0.999);
                OtoconiumSpec {
                    params: o.params,
                    start: Location::Canal {
                        canal: o.canal,
                        s_m,
                    },
                    attached: o.attached,
                    face: o.face,
                }
            })
            .collect();
        SimulationSetup {
            canals: self.canals.clone(),
            cupula: self.cupula,
            dims,
            fluid: self.fluid,
            transport: self.transport,
            utricle: self.utricle,
            otoconia,
            integrator: self.integrator,
            dt_s: self.dt_s,
            duration_s: self.duration_s.unwrap_or_else(|| motion.duration_s()),
            output_every_s: self.output_every_s,
        }
    }
}

/// Arc length of a canal's lowest point (furthest along gravity `g`), m; without
/// gravity there is none, and the middle of the canal is used.
pub fn lowest_point(lab: &Labyrinth, canal: CanalId, g: Vector) -> f64 {
    let c = lab.canal(canal);
    if g.dot(&g) < 1e-12 {
        return 0.5 * c.length_m();
    }
    let n = 2000;
    (0..=n)
        .map(|i| c.length_m() * i as f64 / n as f64)
        .max_by(|a, b| c.position(*a).dot(&g).total_cmp(&c.position(*b).dot(&g)))
        .unwrap_or(0.0)
}

/// The canal dimensions: the defaults with `[labyrinth] duct_radius_um` (0.05 to 0.3
/// mm: human ducts are 0.1-0.2 mm in radius, Curthoys & Oman 1987).
fn canal_dimensions(lab: &RawLabyrinth) -> Result<CanalDimensions, String> {
    let mut dims = CanalDimensions::default();
    if let Some(a) = lab.duct_radius_um {
        if !(a.is_finite() && (50.0..=300.0).contains(&a)) {
            return Err(format!(
                "[labyrinth] duct_radius_um = {a}: use 50 to 300 um (human ducts: 100-200)"
            ));
        }
        dims.duct_radius_m = a * 1e-6;
    }
    Ok(dims)
}

/// The canals `[labyrinth] canals` declares, each once, in the order given.
fn declared_canals(lab: &RawLabyrinth) -> Result<Vec<CanalId>, String> {
    let err = |m: String| m;
    let mut canals = Vec::new();
    for c in &lab.canals {
        let add: Vec<CanalId> = match c.as_str() {
            "both" => CanalId::ALL.to_vec(),
            "left" => CanalId::ALL[..3].to_vec(),
            "right" => CanalId::ALL[3..].to_vec(),
            name => vec![CanalId::parse(name).ok_or_else(|| {
                err(format!(
                    "[labyrinth] canals: `{name}` is not a canal; use {CANAL_CHOICES}"
                ))
            })?],
        };
        for id in add {
            if !canals.contains(&id) {
                canals.push(id);
            }
        }
    }
    if canals.is_empty() {
        return Err(err(format!(
            "[labyrinth] canals is empty: declare at least one of {CANAL_CHOICES}"
        )));
    }
    Ok(canals)
}

/// The cupula and endolymph of `[cupula]` and `[endolymph]` (defaults where absent).
fn cupula_and_fluid(
    cup: Option<&RawCupula>,
    endolymph: Option<&RawEndolymph>,
) -> Result<(CupulaParams, Fluid), String> {
    let err = |m: String| m;
    let mut cupula = CupulaParams::default();
    if let Some(c) = cup {
        if let Some(m) = &c.model {
            if m != "lumped" {
                return Err(err(format!("[cupula] model = \"{m}\": the only model is \"lumped\" (volume form of the torsion pendulum)")));
            }
        }
        if let Some(t) = c.long_time_constant_s {
            cupula.long_time_constant_s = t;
        }
        if let Some(t) = c.short_time_constant_s {
            cupula.short_time_constant_override_s = Some(t);
        }
    }
    let mut fluid = Fluid::default();
    if let Some(e) = endolymph {
        if let Some(d) = e.density_kg_m3 {
            fluid.density_kg_m3 = d;
            cupula.density_kg_m3 = d;
        }
        if let Some(v) = e.viscosity_pa_s {
            fluid.viscosity_pa_s = v;
            cupula.viscosity_pa_s = v;
        }
    }
    cupula
        .validate()
        .map_err(|e| err(format!("[cupula]/[endolymph]: {e}")))?;
    Ok((cupula, fluid))
}

/// The otoconia of the `[[otoconia]]` tables (each `count` times), in declared canals.
fn otoconia(
    raw: &[RawOtoconium],
    canals: &[CanalId],
    fluid: &Fluid,
    dims: &CanalDimensions,
) -> Result<Vec<OtoconiumDecl>, String> {
    let err = |m: String| m;
    let mut otoconia = Vec::new();
    for (i, o) in raw.iter().enumerate() {
        let here = format!("[[otoconia]] #{}", i + 1);
        let canal = CanalId::parse(&o.canal).ok_or_else(|| {
            err(format!(
                "{here}: canal = \"{}\" is not a canal; use one of {CANAL_CHOICES}",
                o.canal
            ))
        })?;
        if !canals.contains(&canal) {
            return Err(err(format!(
                "{here} is in the {canal} canal, which [labyrinth] canals does not declare; add \"{canal}\" there"
            )));
        }
        let sizes = Sizes::of(o).map_err(|m| format!("{here}: {m}"))?;
        let at = match (o.at.as_deref(), o.s_mm) {
            (Some(_), Some(_)) => {
                return Err(err(format!("{here}: give either `at` or `s_mm`, not both")))
            }
            (None, Some(s)) if s >= 0.0 && s * 1e-3 <= dims.length_m() => {
                StartAt::ArcLength(s * 1e-3)
            }
            (None, Some(s)) => {
                return Err(err(format!(
                    "{here}: s_mm = {s} is outside the canal (0 to {:.2} mm from the cupula)",
                    dims.length_m() * 1e3
                )))
            }
            (None | Some("lowest"), None) => StartAt::Lowest,
            (Some("cupula"), None) => StartAt::Cupula,
            (Some("middle"), None) => StartAt::Middle,
            (Some("end"), None) => StartAt::End,
            (Some(other), None) => {
                return Err(err(format!(
                    "{here}: at = \"{other}\": use lowest, cupula, middle or end (or s_mm)"
                )))
            }
        };
        if o.attached && !matches!(at, StartAt::Cupula) && o.at.is_some() {
            return Err(err(format!("{here}: an attached otoconium sits on the cupula; drop `at` or use at = \"cupula\"")));
        }
        let density = o
            .density_kg_m3
            .unwrap_or(crate::constants::OTOCONIA_DENSITY_KG_M3);
        if !(density > fluid.density_kg_m3 && density <= MAX_OTOCONIUM_DENSITY_KG_M3) {
            return Err(err(format!("{here}: density_kg_m3 = {} must exceed the endolymph's {} for the otoconium to sink, and be at most {MAX_OTOCONIUM_DENSITY_KG_M3:.0}", super::num(density), fluid.density_kg_m3)));
        }
        let at = if o.attached { StartAt::Cupula } else { at };
        let face = match (&o.attachment, o.attached) {
            (Some(_), false) => {
                return Err(err(format!(
                    "{here}: attachment names the face of the cupula an attached otoconium sits on; add attached = true"
                )))
            }
            (None, _) if o.attachment_offset_um.is_some() => {
                return Err(err(format!(
                    "{here}: attachment_offset_um places an attached otoconium on a face; add attachment = \"canal\" or \"utricular\""
                )))
            }
            (None, _) => FaceAt::Midplane,
            (Some(f), true) => match f.as_str() {
                "midplane" if o.attachment_offset_um.is_some() => {
                    return Err(err(format!(
                        "{here}: attachment = \"midplane\" sits at the mid-plane; drop attachment_offset_um"
                    )))
                }
                "midplane" => FaceAt::Midplane,
                "canal" => FaceAt::Canal,
                "utricular" => FaceAt::Utricular,
                other => {
                    return Err(err(format!(
                        "{here}: attachment = \"{other}\": use canal, utricular or midplane"
                    )))
                }
            },
        };
        let face_offset_m = match o.attachment_offset_um {
            None => None,
            Some(d) if d.is_finite() && d >= 0.0 && d * 1e-6 <= dims.ampulla_radius_m => {
                Some(d * 1e-6)
            }
            Some(d) => {
                return Err(err(format!(
                    "{here}: attachment_offset_um = {d}: use 0 to the ampulla's radius, {:.0} um",
                    dims.ampulla_radius_m * 1e6
                )))
            }
        };
        let count = o.count.unwrap_or(1);
        if count == 0 || count > 1000 {
            return Err(err(format!("{here}: count = {count}: use 1 to 1000")));
        }
        let spread_m = match o.spread_mm {
            None => 0.0,
            Some(_) if sizes.population().is_none() => {
                return Err(err(format!(
                    "{here}: spread_mm spreads a population's starts; add population = N"
                )))
            }
            Some(s) if s.is_finite() && s >= 0.0 && s * 1e-3 <= dims.length_m() => s * 1e-3,
            Some(s) => {
                return Err(err(format!(
                    "{here}: spread_mm = {s}: use 0 to the canal's {:.1} mm",
                    dims.length_m() * 1e3
                )))
            }
        };
        if o.seed.is_some() && sizes.population().is_none() {
            return Err(err(format!(
                "{here}: seed draws a population; add population = N"
            )));
        }
        let n = count.saturating_mul(sizes.population().unwrap_or(1));
        if !limits::OTOCONIA.allows(otoconia.len().saturating_add(n) as f64) {
            return Err(err(format!(
                "{here}: {n} more otoconia make {} in the scene: {}; use fewer",
                otoconia.len().saturating_add(n),
                limits::OTOCONIA.hint()
            )));
        }
        let mut rng = crate::random::SplitMix64::new(o.seed.unwrap_or(1));
        for _ in 0..count {
            for params in sizes.draw(density, &mut rng) {
                let offset_m = if spread_m > 0.0 {
                    rng.uniform(-spread_m, spread_m)
                } else {
                    0.0
                };
                let d = face_offset_m.unwrap_or(CUPULA_HALF_THICKNESS_M + params.radius_m);
                let face = match face {
                    FaceAt::Midplane => CupulaFace::Midplane,
                    FaceAt::Canal => CupulaFace::Canal { offset_m: d },
                    FaceAt::Utricular => CupulaFace::Utricular { offset_m: d },
                };
                otoconia.push(OtoconiumDecl {
                    canal,
                    params,
                    at,
                    attached: o.attached,
                    face,
                    offset_m,
                });
            }
        }
    }
    Ok(otoconia)
}

/// The face a table's attached otoconia sit on, before each one's radius sets its
/// offset.
#[derive(Clone, Copy)]
enum FaceAt {
    Midplane,
    Canal,
    Utricular,
}

/// What one `[[otoconia]]` table makes: one otoconium of `radius_um`, one clump of
/// `clump_radii_um`, or a population of `population` otoconia with diameters drawn
/// from `diameter_um` (default the published 3-30 um), log-uniform (default: as many
/// per decade of size) or uniform.
enum Sizes {
    One(f64),
    Clump(Vec<f64>),
    Population {
        n: usize,
        lo_um: f64,
        hi_um: f64,
        log: bool,
    },
}

impl Sizes {
    fn of(o: &RawOtoconium) -> Result<Self, String> {
        let radius_ok = |r: f64| r.is_finite() && r > 0.0 && r <= 500.0;
        match (o.radius_um, &o.clump_radii_um, o.population) {
            (Some(r), None, None) => {
                if !radius_ok(r) {
                    return Err(format!(
                        "radius_um = {r} must be a positive number of micrometres, at most 500"
                    ));
                }
                if o.diameter_um.is_some() || o.size.is_some() {
                    return Err("diameter_um and size describe a population; add population = N or drop them".into());
                }
                Ok(Self::One(r))
            }
            (None, Some(radii), None) => {
                if radii.is_empty() || radii.len() > 1000 {
                    return Err(format!(
                        "clump_radii_um has {} radii: give 1 to 1000",
                        radii.len()
                    ));
                }
                if let Some(r) = radii.iter().find(|r| !radius_ok(**r)) {
                    return Err(format!(
                        "clump_radii_um: {r} is not a radius in um (positive, at most 500)"
                    ));
                }
                Ok(Self::Clump(radii.clone()))
            }
            (None, None, Some(n)) => {
                if n == 0 || !limits::OTOCONIA.allows(n as f64) {
                    return Err(format!(
                        "population = {n}: use at least 1, {}",
                        limits::OTOCONIA.hint()
                    ));
                }
                let [lo, hi] = o.diameter_um.unwrap_or(OTOCONIA_DIAMETER_RANGE_UM);
                if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi && hi <= 1000.0)
                {
                    return Err(format!(
                        "diameter_um = [{lo}, {hi}]: give [smallest, largest] in um, 0 < smallest <= largest <= 1000"
                    ));
                }
                let log = match o.size.as_deref() {
                    None | Some("log-uniform") => true,
                    Some("uniform") => false,
                    Some(other) => {
                        return Err(format!(
                            "size = \"{other}\": use log-uniform (default) or uniform"
                        ))
                    }
                };
                Ok(Self::Population {
                    n,
                    lo_um: lo,
                    hi_um: hi,
                    log,
                })
            }
            (None, None, None) => Err(
                "give radius_um (one otoconium), clump_radii_um (a clump) or population (a size distribution)".into(),
            ),
            _ => Err("give only one of radius_um, clump_radii_um and population".into()),
        }
    }

    fn population(&self) -> Option<usize> {
        match self {
            Self::Population { n, .. } => Some(*n),
            _ => None,
        }
    }

    /// The otoconia (or the clump) of one copy.
    fn draw(&self, density: f64, rng: &mut crate::random::SplitMix64) -> Vec<OtoconiumParams> {
        let one = |r_um: f64| OtoconiumParams {
            radius_m: r_um * 1e-6,
            density_kg_m3: density,
            ..OtoconiumParams::default()
        };
        match self {
            Self::One(r) => vec![one(*r)],
            Self::Clump(radii) => {
                let m: Vec<f64> = radii.iter().map(|r| r * 1e-6).collect();
                vec![OtoconiumParams::clump(&m, density)]
            }
            &Self::Population {
                n,
                lo_um,
                hi_um,
                log,
            } => (0..n)
                .map(|_| {
                    let d = if log {
                        (rng.uniform(lo_um.ln(), hi_um.ln())).exp()
                    } else {
                        rng.uniform(lo_um, hi_um)
                    };
                    one(0.5 * d)
                })
                .collect(),
        }
    }
}

/// The `[motion]` table: a recording for the host, or a motion spec.
fn scene_motion(table: toml::Table, path: &Path) -> Result<SceneMotion, String> {
    let err = |m: String| m;
    let kind = table.get("kind").and_then(|k| k.as_str()).unwrap_or("");
    let motion = if kind == "recording" {
        let r: RecordingRef = toml::Value::Table(table.clone())
            .try_into()
            .map_err(|e: toml::de::Error| err(format!("[motion]: {}", e.message())))?;
        SceneMotion::Recording(RecordingRef {
            path: path.parent().unwrap_or(Path::new(".")).join(&r.path),
            ..r
        })
    } else {
        let spec: MotionSpec =
            toml::Value::Table(table.clone())
                .try_into()
                .map_err(|e: toml::de::Error| {
                    err(format!(
                "[motion]: {} (kind is one of maneuver, profile, keyframes, omega-csv, recording)",
                e.message()
            ))
                })?;
        SceneMotion::Spec(spec)
    };
    Ok(motion)
}

#[cfg(test)]
mod tests {
    //! Hostile scene values (issue 18): refused at parse time, naming the key and the
    //! range, never a capacity overflow, an endless run or NaN downstream.

    use super::*;

    const HEAD: &str = "[labyrinth]\ncanals = [\"right\"]\n[motion]\nkind = \"keyframes\"\n\
                        keys = [ { t_s = 0 }, { t_s = 1 } ]\n";

    fn parse(scene: &str, rest: &str) -> Result<Scene, String> {
        let text = format!("[scene]\nname = \"h\"\n{scene}\n{HEAD}{rest}");
        Scene::from_toml(&text, Path::new("h.toml")).map_err(|e| e.to_string())
    }

    #[test]
    fn time_stepping_keys_must_be_finite_and_in_range() {
        for (line, key) in [
            ("duration_s = 1e308", "duration_s = 1e308"),
            ("duration_s = nan", "duration_s = NaN"),
            ("duration_s = inf", "duration_s = inf"),
            ("output_every_s = nan", "output_every_s = NaN"),
            ("output_every_s = -1", "output_every_s = -1"),
            ("threshold_pl = nan", "threshold_pl = NaN"),
            ("dt_s = nan", "dt_s = NaN"),
        ] {
            let e = parse(line, "").unwrap_err();
            assert!(e.starts_with("h.toml: [scene] ") && e.contains(key), "{e}");
            assert!(e.contains("use"), "{e}");
        }
        // Within a day, but more steps than the cap: the estimate and the keys.
        let e = parse("duration_s = 80000\ndt_s = 1e-6", "").unwrap_err();
        assert!(
            e.contains("[scene] duration_s / dt_s") && e.contains("8.000e10 steps"),
            "{e}"
        );
        assert!(e.contains("at most 1e8 integrator steps"), "{e}");
        assert!(parse("duration_s = 60\ndt_s = 0.001", "").is_ok());
    }

    #[test]
    fn otoconia_are_bounded_across_tables_and_their_density_is_checked() {
        let one = "[[otoconia]]\ncanal = \"right-posterior\"\nradius_um = 7.5\ncount = 1000\n";
        let e = parse("", &one.repeat(11)).unwrap_err();
        assert!(
            e.contains("[[otoconia]] #11") && e.contains("at most 10000 otoconia per scene"),
            "{e}"
        );
        let pop = "[[otoconia]]\ncanal = \"right-posterior\"\npopulation = 10000\ncount = 2\n";
        let e = parse("", pop).unwrap_err();
        assert!(e.contains("20000 more otoconia"), "{e}");
        assert!(parse("", &one.repeat(10)).is_ok());
        for d in ["nan", "1e308", "inf"] {
            let t = format!(
                "[[otoconia]]\ncanal = \"right-posterior\"\nradius_um = 7.5\ndensity_kg_m3 = {d}\n"
            );
            let e = parse("", &t).unwrap_err();
            assert!(
                e.contains("density_kg_m3") && e.contains("at most 20000"),
                "{e}"
            );
        }
    }
}
