//! The `[motion]` table of a scene file: which head motion drives the simulation.
//!
//! ```toml
//! [motion]                       # a scripted maneuver (see `ManeuverSpec`)
//! kind = "maneuver"
//! name = "epley"
//! side = "right"
//! hold_s = 30
//!
//! [motion]                       # an analytic profile about a fixed head axis
//! kind = "profile"
//! shape = "sinusoid"             # step | ramp | sinusoid | w1 | w2
//! axis = [0, 0, 1]               # head frame, normalised
//! duration_s = 10
//! amplitude_deg_s = 60           # the shape's own keys (see `profiles`)
//! frequency_hz = 0.5
//!
//! [motion]                       # keyframed orientations
//! kind = "keyframes"
//! keys = [ { t_s = 0 }, { t_s = 2, pitch_deg = -90 }, { t_s = 3, quat = [1, 0, 0, 0] } ]
//!
//! [motion]                       # angular velocity from a CSV `t_s,wx,wy,wz`
//! kind = "omega-csv"
//! csv = "turn.csv"               # relative to the scene file
//! unit = "deg/s"                 # or "rad/s"
//! ```
//!
//! Every kind accepts `pivot_offset_m = [x, y, z]` (the labyrinth relative to an
//! earth-fixed pivot, head frame, m; default 0) except `omega-csv`, whose specific
//! force is gravity only. Unknown keys are errors that name them.

use super::keyframes::{Keyframe, KeyframeError, KeyframeMotion};
use super::maneuvers::{ManeuverError, ManeuverSpec};
use super::profiles::{Profile, ProfileError, ProfileMotion, ProfileShape};
use super::sampled::{AngularUnit, SampledError, SampledMotion};
use super::HeadMotion;
use crate::math::{quat_wxyz, rotation_zyx, Vector};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A head motion as declared in a scene file (see the module documentation).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum MotionSpec {
    /// `kind = "maneuver"`: a scripted repositioning maneuver.
    Maneuver(ManeuverSpec),
    /// `kind = "profile"`: an analytic rate profile about a fixed head axis.
    Profile(ProfileSpec),
    /// `kind = "keyframes"`: keyframed orientations.
    Keyframes(KeyframesSpec),
    /// `kind = "omega-csv"`: head-frame angular velocity from a CSV file.
    OmegaCsv(OmegaCsvSpec),
}

/// Why a declared motion could not be built.
#[derive(Debug, Error)]
pub enum MotionSpecError {
    /// The maneuver could not be built.
    #[error(transparent)]
    Maneuver(#[from] ManeuverError),
    /// The profile could not be built.
    #[error(transparent)]
    Profile(#[from] ProfileError),
    /// The keyframes do not make a motion.
    #[error("keyframes: {0}")]
    Keyframes(#[from] KeyframeError),
    /// The angular-velocity CSV could not be read.
    #[error(transparent)]
    Sampled(#[from] SampledError),
    /// A keyframe entry gives both Euler angles and a quaternion.
    #[error("keyframes: key {index}: give either yaw_deg/pitch_deg/roll_deg or quat, not both")]
    KeyAnglesAndQuat {
        /// The entry's index in `keys`, from 0.
        index: usize,
    },
    /// A keyframe entry's quaternion is not of unit norm (within 1e-3) or not finite.
    #[error("keyframes: key {index}: quat {quat:?} is not a unit quaternion [w, x, y, z]")]
    KeyNotUnitQuat {
        /// The entry's index in `keys`, from 0.
        index: usize,
        /// The quaternion as given, `[w, x, y, z]`.
        quat: [f64; 4],
    },
}

impl MotionSpec {
    /// The motion; relative paths are taken from `base_dir` (the scene file's folder).
    pub(crate) fn build(&self, base_dir: &Path) -> Result<Box<dyn HeadMotion>, MotionSpecError> {
        Ok(match self {
            MotionSpec::Maneuver(m) => Box::new(m.build()?),
            MotionSpec::Profile(p) => Box::new(p.build()?),
            MotionSpec::Keyframes(k) => Box::new(k.build()?),
            MotionSpec::OmegaCsv(c) => Box::new(SampledMotion::from_omega_csv(
                &base_dir.join(&c.csv),
                c.unit,
            )?),
        })
    }
}

/// An analytic profile: `shape`, `axis`, `duration_s`, optional `pivot_offset_m`, and
/// the shape's keys.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(try_from = "RawProfileSpec")]
pub struct ProfileSpec {
    /// Rotation axis, head frame (any non-zero length; normalised when built).
    pub axis: Vector,
    /// The rate of turn over time.
    pub profile: Profile,
    /// Length of the motion, s.
    pub duration_s: f64,
    /// Labyrinth position relative to the earth-fixed pivot, head frame, m. Default 0.
    pub pivot_offset_m: Vector,
}

#[derive(Deserialize)]
struct RawProfileSpec {
    shape: ProfileShape,
    axis: [f64; 3],
    duration_s: f64,
    #[serde(default)]
    pivot_offset_m: Option<[f64; 3]>,
    #[serde(flatten)]
    params: toml::Table,
}

impl TryFrom<RawProfileSpec> for ProfileSpec {
    type Error = ProfileError;
    fn try_from(raw: RawProfileSpec) -> Result<Self, ProfileError> {
        let spec = Self {
            axis: Vector::from(raw.axis),
            profile: Profile::from_table(raw.shape, &raw.params)?,
            duration_s: raw.duration_s,
            pivot_offset_m: raw.pivot_offset_m.map_or(Vector::zeros(), Vector::from),
        };
        spec.build()?;
        Ok(spec)
    }
}

impl ProfileSpec {
    pub(crate) fn build(&self) -> Result<ProfileMotion, ProfileError> {
        Ok(
            ProfileMotion::new(self.axis, self.profile, self.duration_s)?
                .with_pivot_offset(self.pivot_offset_m),
        )
    }
}

/// Keyframed orientations: `keys` (each `t_s` plus either `yaw_deg`/`pitch_deg`/
/// `roll_deg`, default 0, or `quat = [w, x, y, z]`), optional `name` and
/// `pivot_offset_m`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyframesSpec {
    /// The keyframes, times >= 0 and increasing (the motion holds the first
    /// orientation until the first time).
    pub keys: Vec<KeyframeEntry>,
    /// The motion's name in reports. Default `keyframes`.
    #[serde(default)]
    pub name: Option<String>,
    /// Labyrinth position relative to the earth-fixed pivot, head frame, m. Default 0.
    #[serde(default, deserialize_with = "crate::math::toml_array::option_vector")]
    pub pivot_offset_m: Option<Vector>,
}

/// One keyframe of a scene file: a time and an orientation (head -> earth) given
/// either as Euler angles `R = Rz(yaw) Ry(pitch) Rx(roll)` or as a quaternion.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyframeEntry {
    /// Time, s.
    pub t_s: f64,
    /// Yaw, deg, + to the left (about +z up). Default 0.
    #[serde(default)]
    pub yaw_deg: Option<f64>,
    /// Pitch, deg, + nose down. Default 0.
    #[serde(default)]
    pub pitch_deg: Option<f64>,
    /// Roll, deg, + right ear down. Default 0.
    #[serde(default)]
    pub roll_deg: Option<f64>,
    /// Orientation as a unit quaternion `[w, x, y, z]` (scalar first; norm within
    /// 1e-3 of 1), instead of the angles.
    #[serde(default)]
    pub quat: Option<[f64; 4]>,
}

impl KeyframesSpec {
    pub(crate) fn build(&self) -> Result<KeyframeMotion, MotionSpecError> {
        let mut keys = Vec::with_capacity(self.keys.len());
        for (index, k) in self.keys.iter().enumerate() {
            let euler = k.yaw_deg.is_some() || k.pitch_deg.is_some() || k.roll_deg.is_some();
            let rotation = match (k.quat, euler) {
                (Some(_), true) => return Err(MotionSpecError::KeyAnglesAndQuat { index }),
                (Some(q), false) => {
                    let n = (q.iter().map(|c| c * c).sum::<f64>()).sqrt();
                    if !(n.is_finite() && (n - 1.0).abs() < 1e-3) {
                        return Err(MotionSpecError::KeyNotUnitQuat { index, quat: q });
                    }
                    quat_wxyz(q[0], q[1], q[2], q[3]).to_rotation_matrix()
                }
                (None, _) => rotation_zyx(
                    k.yaw_deg.unwrap_or(0.0).to_radians(),
                    k.pitch_deg.unwrap_or(0.0).to_radians(),
                    k.roll_deg.unwrap_or(0.0).to_radians(),
                ),
            };
            keys.push(Keyframe {
                t_s: k.t_s,
                rotation,
            });
        }
        let name = self.name.as_deref().unwrap_or("keyframes");
        Ok(KeyframeMotion::from_keyframes(name, &keys)?
            .with_pivot_offset(self.pivot_offset_m.unwrap_or_else(Vector::zeros)))
    }
}

/// Angular velocity from a CSV file (`t_s,wx,wy,wz`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OmegaCsvSpec {
    /// The CSV file (header `t_s,wx,wy,wz`), relative to the scene file's folder.
    pub csv: PathBuf,
    /// The unit of `wx`, `wy`, `wz`.
    pub unit: AngularUnit,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Scene {
        motion: MotionSpec,
    }

    fn parse(text: &str) -> Result<MotionSpec, String> {
        toml::from_str::<Scene>(text)
            .map(|s| s.motion)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn every_kind_parses_and_builds() {
        let dir = std::env::temp_dir().join(format!("vestib-spec-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("w.csv"), "t_s,wx,wy,wz\n0,0,0,10\n1,0,0,10\n").unwrap();
        let texts = [
            "[motion]\nkind = \"maneuver\"\nname = \"epley\"\nside = \"right\"\nhold_s = 30",
            "[motion]\nkind = \"maneuver\"\nname = \"gufoni\"\nside = \"left\"\n\
             variant = \"apogeotropic\"\npivot_offset_m = [0, 0, 0.1]",
            "[motion]\nkind = \"profile\"\nshape = \"w1\"\naxis = [0, 0, 2]\nduration_s = 1",
            "[motion]\nkind = \"profile\"\nshape = \"step\"\naxis = [0, 1, 0]\n\
             duration_s = 1\nrise_s = 0.1\nrate_deg_s = 45",
            "[motion]\nkind = \"keyframes\"\nkeys = [{ t_s = 0 }, { t_s = 2, pitch_deg = -90 }, \
             { t_s = 3, quat = [1, 0, 0, 0] }]",
            "[motion]\nkind = \"omega-csv\"\ncsv = \"w.csv\"\nunit = \"deg/s\"",
        ];
        let durations = [104.0, 249.0, 1.0, 1.0, 3.0, 1.0];
        for (text, d) in texts.iter().zip(durations) {
            let m = parse(text).unwrap().build(&dir).unwrap();
            assert!(
                (m.duration_s() - d).abs() < 1e-12,
                "{text}: {}",
                m.duration_s()
            );
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn bad_keyframe_orientations_are_typed() {
        let build = |keys: &str| {
            parse(&format!("[motion]\nkind = \"keyframes\"\nkeys = [{keys}]"))
                .unwrap()
                .build(Path::new("."))
                .err()
                .unwrap()
        };
        let e = build("{ t_s = 0 }, { t_s = 1, yaw_deg = 10, quat = [1, 0, 0, 0] }");
        assert!(
            matches!(e, MotionSpecError::KeyAnglesAndQuat { index: 1 }),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "keyframes: key 1: give either yaw_deg/pitch_deg/roll_deg or quat, not both"
        );
        let e = build("{ t_s = 0, quat = [2, 0, 0, 0] }");
        assert!(
            matches!(e, MotionSpecError::KeyNotUnitQuat { index: 0, quat } if quat[0] == 2.0),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "keyframes: key 0: quat [2.0, 0.0, 0.0, 0.0] is not a unit quaternion [w, x, y, z]"
        );
    }

    #[test]
    fn mistakes_are_named() {
        let m = "[motion]\nkind = \"maneuver\"\nname = \"epley\"";
        let p = "[motion]\nkind = \"profile\"\naxis = [0, 0, 1]\nduration_s = 1";
        let cases = [
            (
                "[motion]\nkind = \"spin\"".to_string(),
                "unknown variant `spin`",
            ),
            (m.to_string(), "missing field `side`"),
            (format!("{m}\nside = \"up\""), "unknown variant `up`"),
            (
                format!("{p}\nshape = \"sinusoid\"\nfrequency = 2"),
                "unknown field `frequency`",
            ),
            (
                "[motion]\nkind = \"profile\"\nshape = \"ramp\"\naxis = [0, 0, 0]\nduration_s = 1"
                    .to_string(),
                "profile axis",
            ),
            (
                "[motion]\nkind = \"keyframes\"\nkeys = [{ t_s = 0, yaw = 3 }]".to_string(),
                "unknown field `yaw`",
            ),
            (
                "[motion]\nkind = \"omega-csv\"\ncsv = \"w.csv\"\nunit = \"rpm\"".to_string(),
                "unknown variant `rpm`",
            ),
        ];
        for (text, want) in cases {
            let e = parse(&text).unwrap_err();
            assert!(e.contains(want), "{text}: {e}");
        }
    }
}
