//! Scene files: one TOML file declares one scene of one of three kinds, read once into
//! a [`SceneFile`]:
//!
//! | kind | its table | what runs |
//! |---|---|---|
//! | canal ([`canal`]) | `[labyrinth]` (with `[motion]`) | the lumped canals and otoconia under a head motion |
//! | free vibration ([`modal`]) | `[modal]` | the cupula's natural frequencies and modes |
//! | SPH ([`sph`]) | `[sph]` | endolymph flow by SPH on a case with a reference |
//!
//! Every kind shares the `[scene]` head ([`SceneHead`]: `name`, `description`); a canal
//! scene's `[scene]` also sets its time stepping. The kind is the one of those three
//! tables that is present; a file with none or several is an error that names the file
//! and the kinds.

pub mod canal;
pub mod modal;
pub mod sph;

pub use canal::{lowest_point, OtoconiumDecl, RecordingRef, Scene, SceneMotion, StartAt};
pub use modal::{ModalScene, ModalSpec};
pub use sph::{SphScene, SphSpec};

use crate::integrate::IntegratorKind;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The `[scene]` keys every kind of scene has.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneHead {
    /// Short name; default output folders are `<name>-out`.
    pub name: String,
    /// One line for reports (may be empty).
    pub description: String,
}

/// A scene file of any kind.
#[derive(Clone, Debug)]
pub enum SceneFile {
    /// Lumped canals under a head motion (`[labyrinth]`); boxed, as the SPH case.
    Canal(Box<Scene>),
    /// Cupula free vibration (`[modal]`).
    Modal(ModalScene),
    /// SPH endolymph flow (`[sph]`); boxed, its case is the largest of the three.
    Sph(Box<SphScene>),
}

/// A scene that cannot be used: the file, where in it and what to do.
#[derive(Clone, Debug, PartialEq, Error)]
#[error("{}: {message}", path.display())]
pub struct SceneError {
    /// The scene file.
    pub path: PathBuf,
    /// What is wrong (with the line or table) and the fix.
    pub message: String,
}

/// The `[scene]` table: the shared head and a canal scene's time stepping.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMeta {
    name: String,
    #[serde(default)]
    description: String,
    duration_s: Option<f64>,
    dt_s: Option<f64>,
    output_every_s: Option<f64>,
    integrator: Option<IntegratorKind>,
    threshold_pl: Option<f64>,
}

impl RawMeta {
    /// The head and the canal-only keys.
    fn split(self) -> (SceneHead, RawCanalMeta) {
        (
            SceneHead {
                name: self.name,
                description: self.description,
            },
            RawCanalMeta {
                duration_s: self.duration_s,
                dt_s: self.dt_s,
                output_every_s: self.output_every_s,
                integrator: self.integrator,
                threshold_pl: self.threshold_pl,
            },
        )
    }
}

/// The `[scene]` keys only a canal scene reads.
struct RawCanalMeta {
    duration_s: Option<f64>,
    dt_s: Option<f64>,
    output_every_s: Option<f64>,
    integrator: Option<IntegratorKind>,
    threshold_pl: Option<f64>,
}

impl RawCanalMeta {
    /// The keys that are set, as written in the file.
    fn keys(&self) -> Vec<&'static str> {
        let set = [
            ("duration_s", self.duration_s.is_some()),
            ("dt_s", self.dt_s.is_some()),
            ("output_every_s", self.output_every_s.is_some()),
            ("integrator", self.integrator.is_some()),
            ("threshold_pl", self.threshold_pl.is_some()),
        ];
        set.iter().filter(|(_, s)| *s).map(|(k, _)| *k).collect()
    }
}

/// Every table any kind of scene may have, read in one pass (so that errors keep
/// their line numbers).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    scene: RawMeta,
    labyrinth: Option<canal::RawLabyrinth>,
    cupula: Option<canal::RawCupula>,
    endolymph: Option<canal::RawEndolymph>,
    #[serde(default)]
    otoconia: Vec<canal::RawOtoconium>,
    motion: Option<toml::Table>,
    eye: Option<crate::eye::EyeParams>,
    otoconia_model: Option<canal::RawOtoconiaModel>,
    modal: Option<ModalSpec>,
    sph: Option<SphSpec>,
}

/// A canal scene's tables.
struct RawCanalScene {
    head: SceneHead,
    meta: RawCanalMeta,
    labyrinth: canal::RawLabyrinth,
    cupula: Option<canal::RawCupula>,
    endolymph: Option<canal::RawEndolymph>,
    otoconia: Vec<canal::RawOtoconium>,
    motion: toml::Table,
    eye: Option<crate::eye::EyeParams>,
    otoconia_model: Option<canal::RawOtoconiaModel>,
}

const KINDS: &str = "a scene declares exactly one of [labyrinth] (canals under a head \
     motion, with [motion]), [modal] (cupula free vibration) or [sph] (SPH flow)";

impl SceneFile {
    /// Reads and parses a scene file.
    pub fn from_file(path: &Path) -> Result<Self, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError {
            path: path.to_path_buf(),
            message: format!("cannot read the scene: {e}"),
        })?;
        Self::from_toml(&text, path)
    }

    /// Parses scene text once and builds the scene of the kind it declares; `path` names
    /// it in errors and anchors relative paths.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, SceneError> {
        let err = |message: String| SceneError {
            path: path.to_path_buf(),
            message,
        };
        let raw: RawFile = toml::from_str(text).map_err(|e| err(toml_message(text, &e)))?;
        let (head, meta) = raw.scene.split();
        match (raw.labyrinth, raw.modal, raw.sph) {
            (Some(labyrinth), None, None) => {
                let motion = raw.motion.ok_or_else(|| {
                    err("[motion] is missing: a canal scene needs a head motion \
                         (see `motion::spec`)"
                        .into())
                })?;
                let canal = RawCanalScene {
                    head,
                    meta,
                    labyrinth,
                    cupula: raw.cupula,
                    endolymph: raw.endolymph,
                    otoconia: raw.otoconia,
                    motion,
                    eye: raw.eye,
                    otoconia_model: raw.otoconia_model,
                };
                Scene::from_raw(canal, path).map(|s| SceneFile::Canal(Box::new(s)))
            }
            (None, modal, sph) if modal.is_some() != sph.is_some() => {
                let (kind, table) = if modal.is_some() {
                    ("free-vibration", "[modal]")
                } else {
                    ("SPH", "[sph]")
                };
                let mut foreign: Vec<String> =
                    meta.keys().iter().map(|k| format!("[scene] {k}")).collect();
                for (name, present) in [
                    ("[cupula]", raw.cupula.is_some()),
                    ("[endolymph]", raw.endolymph.is_some()),
                    ("[[otoconia]]", !raw.otoconia.is_empty()),
                    ("[motion]", raw.motion.is_some()),
                    ("[eye]", raw.eye.is_some()),
                    ("[otoconia_model]", raw.otoconia_model.is_some()),
                ] {
                    if present {
                        foreign.push(name.into());
                    }
                }
                if !foreign.is_empty() {
                    return Err(err(format!(
                        "{} belong(s) to canal scenes: a {kind} scene reads [scene] name and \
                         description and {table}; remove them",
                        foreign.join(", ")
                    )));
                }
                match (modal, sph) {
                    (Some(m), _) => ModalScene::new(head, m, path).map(SceneFile::Modal),
                    (_, Some(s)) => {
                        SphScene::new(head, s, path).map(|s| SceneFile::Sph(Box::new(s)))
                    }
                    _ => unreachable!("exactly one of the two is present"),
                }
            }
            (l, m, s) => {
                let present: Vec<&str> = [
                    ("[labyrinth]", l.is_some()),
                    ("[modal]", m.is_some()),
                    ("[sph]", s.is_some()),
                ]
                .iter()
                .filter(|(_, p)| *p)
                .map(|(t, _)| *t)
                .collect();
                Err(err(if present.is_empty() {
                    format!("{KINDS}; this file has none of them")
                } else {
                    format!("{KINDS}; this file has {}", present.join(" and "))
                }))
            }
        }
    }

    /// The shared head (name and description).
    pub fn head(&self) -> SceneHead {
        match self {
            SceneFile::Canal(s) => SceneHead {
                name: s.name.clone(),
                description: s.description.clone(),
            },
            SceneFile::Modal(m) => m.head.clone(),
            SceneFile::Sph(s) => s.head.clone(),
        }
    }

    /// The canal scene, or an error saying which kind the file is instead.
    pub fn into_canal(self) -> Result<Scene, SceneError> {
        let (path, kind) = match self {
            SceneFile::Canal(s) => return Ok(*s),
            SceneFile::Modal(m) => (m.source, "a free-vibration ([modal])"),
            SceneFile::Sph(s) => (s.source, "an SPH ([sph])"),
        };
        Err(SceneError {
            path,
            message: format!(
                "this is {kind} scene, not a canal scene ([labyrinth]): run it with \
                 `vestib simulate`"
            ),
        })
    }
}

/// A number as an error quotes it: plain, or in exponent form when it is huge or tiny
/// (`1e308` rather than 309 digits).
pub(crate) fn num(x: f64) -> String {
    if x.is_finite() && x != 0.0 && !(1e-4..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// toml's message with the line it points at.
fn toml_message(text: &str, e: &toml::de::Error) -> String {
    match e.span() {
        Some(span) => {
            let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
            format!("line {line}: {}", e.message())
        }
        None => e.message().to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<SceneFile, SceneError> {
        SceneFile::from_toml(text, Path::new("kind.toml"))
    }

    #[test]
    fn the_kind_is_the_one_table_present_and_errors_name_the_file_and_the_kinds() {
        let sph = "[scene]\nname = \"s\"\n[sph]\ncase = \"poiseuille-2d\"\nparticles_across = 8\n\
                   width_mm = 0.32\nu_max_mm_s = 1\nt_end_over_tau = 0.1\n";
        assert!(matches!(parse(sph), Ok(SceneFile::Sph(_))));
        let modal =
            "[scene]\nname = \"m\"\ndescription = \"d\"\n[modal]\ngeometry = \"cupula-2d\"\n";
        let m = parse(modal).unwrap();
        assert_eq!(m.head().description, "d");
        let e = m.into_canal().unwrap_err().to_string();
        assert!(e.starts_with("kind.toml: this is a free-vibration"), "{e}");
        let canal = "[scene]\nname = \"c\"\n[labyrinth]\ncanals = [\"both\"]\n[motion]\n\
                     kind = \"keyframes\"\nkeys = [ { t_s = 0 }, { t_s = 1 } ]\n";
        assert!(matches!(parse(canal), Ok(SceneFile::Canal(_))));

        let none = parse("[scene]\nname = \"x\"\n").unwrap_err().to_string();
        assert!(
            none.starts_with("kind.toml: a scene declares exactly one of [labyrinth]")
                && none.ends_with("this file has none of them"),
            "{none}"
        );
        let both = parse(&format!("{modal}[sph]\ncase = \"poiseuille-2d\"\n"))
            .unwrap_err()
            .to_string();
        assert!(both.ends_with("this file has [modal] and [sph]"), "{both}");
        // Canal-only tables and [scene] keys in another kind are named.
        let e = parse(&modal.replace("description = \"d\"", "dt_s = 0.1"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("[scene] dt_s belong(s) to canal scenes"), "{e}");
        let e = parse(&format!("{sph}[motion]\nkind = \"keyframes\"\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("[motion] belong(s) to canal scenes"), "{e}");
        let e = parse("[scene]\nname = \"c\"\n[labyrinth]\ncanals = [\"both\"]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("[motion] is missing"), "{e}");
        // One parse keeps toml's line numbers.
        let e = parse("[scene]\nname = \"x\"\n\n[sph]\ncase = \"poiseuille-2d\"\nspeed = 1\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 6") && e.contains("unknown field `speed`"),
            "{e}"
        );
    }
}
