//! Scripted repositioning maneuvers as keyframed head orientations.
//!
//! Every maneuver is a [`KeyframeMotion`]: still positions joined by minimum-jerk
//! slerps. Orientations are built as `head = body * neck`:
//!
//! - body sitting upright, facing +x (north): the identity; lying back (supine, nose up,
//!   top of the head toward -x): `Ry(-90)`; rolled about the body's long axis from
//!   supine: `Ry(-90) Rz(phi)` (phi > 0 rolls onto the left side); dropped sideways from
//!   sitting onto a side (Semont, Gufoni): `Rx(+90)` onto the right, `Rx(-90)` onto the
//!   left;
//! - neck: `Ry(-extension) Rz(turn)`: extension tilts the head back (nose up) about the
//!   body's left-right axis, then the head turns about its own long axis (turn > 0 to
//!   the left, the yaw convention).
//!
//! [`Side`] is the affected ear. Angles are degrees, times seconds. Every maneuver
//! starts and ends sitting upright, facing forward, still for `settle_s`. Steps carry
//! labels (listed with each params struct) so that a caller can find, e.g., the
//! Dix-Hallpike position with [`KeyframeMotion::step`].
//!
//! Defaults follow REFERENCE section 5 and the papers and guideline it cites:
//! Bhattacharyya et al. 2017, AAO-HNS clinical practice guideline on BPPV (Otolaryngol
//! Head Neck Surg 156:S1-S47) for the Dix-Hallpike test; Epley 1992 (Otolaryngol Head
//! Neck Surg 107:399) for the canalith repositioning procedure; Semont et al. 1988
//! (Adv Otorhinolaryngol 42:290) for the liberatory maneuver; Lempert & Tiel-Wilck 1996
//! (Laryngoscope 106:476) for the barbecue roll; Gufoni et al. 1998 (Acta
//! Otorhinolaryngol Ital 18:363) for the Gufoni maneuver. Transition durations are not
//! prescribed by these sources; the defaults (2 s, 1 s for the "brisk" drops, 1.5 s for
//! the Semont swing) are a comfortable clinical pace, and are parameters.
//!
//! Parameters deserialize from scene files and `--param KEY=VALUE` (snake_case keys with
//! units, unknown keys rejected; enum values kebab-case): see [`ManeuverSpec`].

use super::keyframes::{KeyframeError, KeyframeMotion};
use crate::math::{rot_x_deg, rot_y_deg, rot_z_deg, Rotation, Vector};
use crate::UnknownName;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The affected ear.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Side {
    /// The left ear is affected (`left`; `l` also parses).
    Left,
    /// The right ear is affected (`right`; `r` also parses).
    Right,
}

impl Side {
    pub(crate) fn opposite(self) -> Self {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }

    /// Sign of a turn toward this side about an upward (or head-ward) axis: +1 for the
    /// left, -1 for the right (yaw + is to the left). Also the sign of a roll about the
    /// body's long axis that brings this side down from supine.
    pub fn toward(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }

    pub(crate) fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

impl std::str::FromStr for Side {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        match s.trim().to_ascii_lowercase().as_str() {
            "left" | "l" => Ok(Side::Left),
            "right" | "r" => Ok(Side::Right),
            _ => Err(UnknownName {
                what: "a side",
                given: s.into(),
                choices: "left or right",
            }),
        }
    }
}

/// Why a maneuver could not be declared or built. `maneuver` is the maneuver's
/// [`ManeuverKind::name`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ManeuverError {
    /// A scene names a maneuver that does not exist.
    #[error("unknown maneuver `{name}`: expected one of {known}")]
    UnknownManeuver {
        /// The name as given.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
    /// A preset that the maneuver does not have.
    #[error("unknown preset `{preset}` for {maneuver}: expected one of: {known}")]
    UnknownPreset {
        /// The maneuver.
        maneuver: &'static str,
        /// The preset as given.
        preset: String,
        /// The maneuver's presets, comma-separated, or "(none for this maneuver)".
        known: String,
    },
    /// The parameter keys do not fit the maneuver's params struct (an unknown key, a
    /// wrong type).
    #[error("{maneuver} parameters: {}", .source.message())]
    Params {
        /// The maneuver.
        maneuver: &'static str,
        /// Why the keys did not decode into the params struct.
        source: toml::de::Error,
    },
    /// A parameter is out of its range.
    #[error("{maneuver}: `{param}` = {value}: expected {expected}")]
    InvalidParam {
        /// The maneuver.
        maneuver: &'static str,
        /// The parameter's key, e.g. `"hold_s"`.
        param: &'static str,
        /// Its value, in the key's unit (deg or s).
        value: f64,
        /// The accepted range, in words.
        expected: &'static str,
    },
    /// The keyframes the parameters lead to are invalid.
    #[error("{maneuver}: {source}")]
    Keyframes {
        /// The maneuver.
        maneuver: &'static str,
        /// Why the keyframed motion failed.
        source: KeyframeError,
    },
}

// ---------------------------------------------------------------------------------
// Postures.

/// Sitting upright with the head turned `turn_deg` (yaw, + left).
fn sitting(turn_deg: f64) -> Rotation {
    rot_z_deg(turn_deg)
}

/// The neck: extension (nose up about the body's left-right axis), then a turn about
/// the head's long axis.
fn neck(extension_deg: f64, turn_deg: f64) -> Rotation {
    rot_y_deg(-extension_deg) * rot_z_deg(turn_deg)
}

/// Supine rolled by `roll_deg` about the body's long axis (+ onto the left side).
fn supine_body(roll_deg: f64) -> Rotation {
    rot_y_deg(-90.0) * rot_z_deg(roll_deg)
}

/// Lying on `side` after a sideways drop from sitting (Semont, Gufoni).
fn lateral_body(side: Side) -> Rotation {
    lateral_body_below(side, 0.0)
}

/// Lying on `side`, the head `below_deg` further down than the horizontal (the body's
/// long axis tilted head-down past the bed: Obrist et al. 2016's "below the horizontal
/// line", the SemontPLUS position).
fn lateral_body_below(side: Side, below_deg: f64) -> Rotation {
    rot_x_deg(-side.toward() * (90.0 + below_deg))
}

fn head(body: Rotation, neck: Rotation) -> Rotation {
    body * neck
}

// ---------------------------------------------------------------------------------
// Parameter checks.

struct Check {
    maneuver: &'static str,
}

impl Check {
    fn duration(&self, param: &'static str, v: f64) -> Result<(), ManeuverError> {
        self.ok(
            param,
            v,
            v.is_finite() && v > 0.0,
            "a finite duration > 0 s",
        )
    }
    fn hold(&self, param: &'static str, v: f64) -> Result<(), ManeuverError> {
        self.ok(
            param,
            v,
            v.is_finite() && v >= 0.0,
            "a finite duration >= 0 s",
        )
    }
    fn angle(&self, param: &'static str, v: f64, max: f64) -> Result<(), ManeuverError> {
        self.ok(
            param,
            v,
            v.is_finite() && v.abs() <= max,
            "an angle within the range of the maneuver",
        )
    }
    fn ok(
        &self,
        param: &'static str,
        value: f64,
        ok: bool,
        expected: &'static str,
    ) -> Result<(), ManeuverError> {
        if ok {
            Ok(())
        } else {
            Err(ManeuverError::InvalidParam {
                maneuver: self.maneuver,
                param,
                value,
                expected,
            })
        }
    }
    fn build(
        &self,
        b: super::keyframes::KeyframeBuilder,
        name: String,
    ) -> Result<KeyframeMotion, ManeuverError> {
        b.build(&name).map_err(|source| ManeuverError::Keyframes {
            maneuver: self.maneuver,
            source,
        })
    }
}

fn holds_or<const N: usize>(holds: Option<[f64; N]>, hold_s: f64) -> [f64; N] {
    holds.unwrap_or([hold_s; N])
}

// ---------------------------------------------------------------------------------
// Dix-Hallpike.

/// The Dix-Hallpike test toward the affected side (AAO-HNS 2017; REFERENCE section 5).
///
/// Steps: `start` (hold), `turn head` (sitting, yaw `head_turn_deg` toward the affected
/// side), `lie back`, `dix-hallpike` (hold: supine, neck extended, affected ear down),
/// `sit up` (head still turned), `face forward`, `end` (hold).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DixHallpikeParams {
    /// Head turn toward the affected ear, deg. Default 45.
    pub head_turn_deg: f64,
    /// Neck extension below horizontal in the supine position, deg. Default 20.
    pub neck_extension_deg: f64,
    /// Duration of each move, s. Default 2.
    pub transition_s: f64,
    /// Hold in the Dix-Hallpike position, s. Default 30 (20-60 s observation).
    pub hold_s: f64,
    /// Stillness sitting at the start and the end, s. Default 1.
    pub settle_s: f64,
}

impl Default for DixHallpikeParams {
    fn default() -> Self {
        Self {
            head_turn_deg: 45.0,
            neck_extension_deg: 20.0,
            transition_s: 2.0,
            hold_s: 30.0,
            settle_s: 1.0,
        }
    }
}

impl DixHallpikeParams {
    /// The Dix-Hallpike test for the affected `side` (the steps listed above), rotating
    /// about the labyrinth; an error names the first parameter out of range.
    pub fn build(&self, side: Side) -> Result<KeyframeMotion, ManeuverError> {
        let c = Check {
            maneuver: "dix-hallpike",
        };
        c.angle("head_turn_deg", self.head_turn_deg, 90.0)?;
        c.angle("neck_extension_deg", self.neck_extension_deg, 60.0)?;
        c.duration("transition_s", self.transition_s)?;
        c.hold("hold_s", self.hold_s)?;
        c.hold("settle_s", self.settle_s)?;
        let turn = side.toward() * self.head_turn_deg;
        let t = self.transition_s;
        let b = KeyframeMotion::starting_at(Rotation::identity())
            .hold("start", self.settle_s)
            .move_to("turn head", sitting(turn), t)
            .move_to(
                "lie back",
                head(supine_body(0.0), neck(self.neck_extension_deg, turn)),
                t,
            )
            .hold("dix-hallpike", self.hold_s)
            .move_to("sit up", sitting(turn), t)
            .move_to("face forward", Rotation::identity(), t)
            .hold("end", self.settle_s);
        c.build(b, format!("dix-hallpike {}", side.name()))
    }
}

// ---------------------------------------------------------------------------------
// Epley.

/// The Epley canalith repositioning procedure for the posterior canal of the affected
/// side (Epley 1992; REFERENCE section 5).
///
/// Steps: `start` (hold), `turn head` (sitting, yaw `head_turn_deg` toward the affected
/// side), `lie back`, `dix-hallpike` (hold), `turn head to healthy side` (supine, by
/// `healthy_turn_deg` toward the healthy side, neck still extended), `head to healthy
/// side` (hold), `roll onto healthy side` (body and head together by `roll_deg` about
/// the body's long axis: the face turns toward the floor), `healthy side` (hold), `sit
/// up` (head still turned toward the healthy side), `face forward`, `end` (hold).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EpleyParams {
    /// Initial head turn toward the affected ear, deg. Default 45.
    pub head_turn_deg: f64,
    /// Neck extension in the supine positions, deg. Default 20 (REFERENCE: 20-30).
    pub neck_extension_deg: f64,
    /// Supine head turn toward the healthy side, deg. Default 90.
    pub healthy_turn_deg: f64,
    /// Roll of body and head onto the healthy side, deg. Default 90.
    pub roll_deg: f64,
    /// Duration of each move, s. Default 2.
    pub transition_s: f64,
    /// Hold in each of the three lying positions, s. Default 30.
    pub hold_s: f64,
    /// Per-position holds (Dix-Hallpike, head to the healthy side, healthy side), s;
    /// overrides `hold_s`. Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub holds_s: Option<[f64; 3]>,
    /// Stillness sitting at the start and the end, s. Default 1.
    pub settle_s: f64,
}

impl Default for EpleyParams {
    fn default() -> Self {
        Self {
            head_turn_deg: 45.0,
            neck_extension_deg: 20.0,
            healthy_turn_deg: 90.0,
            roll_deg: 90.0,
            transition_s: 2.0,
            hold_s: 30.0,
            holds_s: None,
            settle_s: 1.0,
        }
    }
}

impl EpleyParams {
    /// The thesis' simulated Epley (Contribution III, Fig. 7): 19 s in all, the supine
    /// step with the 90-degree head turn toward the healthy side between 5.4 s and
    /// 11.5 s. The thesis gives no other timing; this preset uses 1.5-s moves, 0.5 s of
    /// stillness at each end and holds of 1.9, 4.6 and 2.5 s so that the head turn
    /// starts at 5.4 s and its hold ends at 11.5 s.
    pub fn thesis_19s() -> Self {
        Self {
            transition_s: 1.5,
            holds_s: Some([1.9, 4.6, 2.5]),
            settle_s: 0.5,
            ..Self::default()
        }
    }

    /// The Epley maneuver for the affected `side` (the steps listed above), rotating
    /// about the labyrinth; an error names the first parameter out of range.
    pub fn build(&self, side: Side) -> Result<KeyframeMotion, ManeuverError> {
        let c = Check { maneuver: "epley" };
        c.angle("head_turn_deg", self.head_turn_deg, 90.0)?;
        c.angle("neck_extension_deg", self.neck_extension_deg, 60.0)?;
        c.angle("healthy_turn_deg", self.healthy_turn_deg, 135.0)?;
        c.angle("roll_deg", self.roll_deg, 135.0)?;
        c.duration("transition_s", self.transition_s)?;
        c.hold("hold_s", self.hold_s)?;
        c.hold("settle_s", self.settle_s)?;
        let holds = holds_or(self.holds_s, self.hold_s);
        for h in holds {
            c.hold("holds_s", h)?;
        }
        let healthy = side.opposite();
        let turn1 = side.toward() * self.head_turn_deg;
        let turn2 = turn1 + healthy.toward() * self.healthy_turn_deg;
        let ext = self.neck_extension_deg;
        let t = self.transition_s;
        let b = KeyframeMotion::starting_at(Rotation::identity())
            .hold("start", self.settle_s)
            .move_to("turn head", sitting(turn1), t)
            .move_to("lie back", head(supine_body(0.0), neck(ext, turn1)), t)
            .hold("dix-hallpike", holds[0])
            .move_to(
                "turn head to healthy side",
                head(supine_body(0.0), neck(ext, turn2)),
                t,
            )
            .hold("head to healthy side", holds[1])
            .move_to(
                "roll onto healthy side",
                head(
                    supine_body(healthy.toward() * self.roll_deg),
                    neck(ext, turn2),
                ),
                t,
            )
            .hold("healthy side", holds[2])
            .move_to("sit up", sitting(turn2), t)
            .move_to("face forward", Rotation::identity(), t)
            .hold("end", self.settle_s);
        c.build(b, format!("epley {}", side.name()))
    }
}

// ---------------------------------------------------------------------------------
// Semont.

/// The Semont liberatory maneuver for the posterior canal of the affected side
/// (Semont et al. 1988; REFERENCE section 5).
///
/// Steps: `start` (hold), `turn head` (sitting, yaw `head_turn_deg` toward the healthy
/// side), `lie on affected side` (brisk sideways drop), `affected side` (hold: nose
/// up), `swing to healthy side` (a fast 180-degree swing through sitting, about the
/// earth-fixed forward axis, head turn kept: the nose ends toward the floor), `healthy
/// side` (hold), `sit up`, `face forward`, `end` (hold).
///
/// `affected_below_deg` and `healthy_below_deg` take the head below the earth
/// horizontal in the two lying positions (the swing grows to `180 + both` degrees).
/// Obrist et al. 2016 (Front Neurol 7:150, in vitro canal model) found that without
/// such an extension the Semont did not reposition their particles whatever the
/// holds, and that 20 degrees below the horizontal with holds of at least 16 s (50 um
/// diameter; twice that for 36 um) did; the swing's speed (90-180 deg/s) mattered
/// little. Preset `semont-plus`: the SemontPLUS of Strupp et al. 2023 (Front Neurol
/// 14:1107479), 60 degrees below the horizontal on the affected side.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SemontParams {
    /// Head turn toward the healthy side, deg (negative turns toward the affected
    /// side, as some sources describe). Default 45.
    pub head_turn_deg: f64,
    /// Duration of the drop onto the affected side, s. Default 1.
    pub drop_s: f64,
    /// Duration of the 180-degree swing, s. Default 1.5.
    pub swing_s: f64,
    /// Duration of the other moves, s. Default 2.
    pub transition_s: f64,
    /// Hold on each side, s. Default 30 (often 1-3 min).
    pub hold_s: f64,
    /// Per-side holds (affected side, healthy side), s; overrides `hold_s`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub holds_s: Option<[f64; 2]>,
    /// Head below the earth horizontal lying on the affected side, deg. Default 0
    /// (Semont et al. 1988).
    pub affected_below_deg: f64,
    /// Head below the earth horizontal lying on the healthy side, deg. Default 0.
    pub healthy_below_deg: f64,
    /// Stillness sitting at the start and the end, s. Default 1.
    pub settle_s: f64,
}

impl Default for SemontParams {
    fn default() -> Self {
        Self {
            head_turn_deg: 45.0,
            drop_s: 1.0,
            swing_s: 1.5,
            transition_s: 2.0,
            hold_s: 30.0,
            holds_s: None,
            affected_below_deg: 0.0,
            healthy_below_deg: 0.0,
            settle_s: 1.0,
        }
    }
}

impl SemontParams {
    /// SemontPLUS (Strupp et al. 2023, Front Neurol 14:1107479): lying on the affected
    /// side the head hangs 60 degrees below the earth horizontal; the rest as the
    /// Semont.
    pub fn semont_plus() -> Self {
        Self {
            affected_below_deg: 60.0,
            ..Self::default()
        }
    }
}

impl SemontParams {
    /// The Semont maneuver for the affected `side` (the steps listed above), rotating
    /// about the labyrinth; an error names the first parameter out of range.
    pub fn build(&self, side: Side) -> Result<KeyframeMotion, ManeuverError> {
        let c = Check { maneuver: "semont" };
        c.angle("head_turn_deg", self.head_turn_deg, 90.0)?;
        c.duration("drop_s", self.drop_s)?;
        c.duration("swing_s", self.swing_s)?;
        c.duration("transition_s", self.transition_s)?;
        c.hold("hold_s", self.hold_s)?;
        c.hold("settle_s", self.settle_s)?;
        let holds = holds_or(self.holds_s, self.hold_s);
        for h in holds {
            c.hold("holds_s", h)?;
        }
        c.angle("affected_below_deg", self.affected_below_deg, 90.0)?;
        c.angle("healthy_below_deg", self.healthy_below_deg, 90.0)?;
        let healthy = side.opposite();
        let turn = healthy.toward() * self.head_turn_deg;
        let n = rot_z_deg(turn);
        // Swing about the earth's forward axis (+x): from the affected side down,
        // up through sitting, onto the healthy side. Rolling toward the right is +x.
        let swing_deg =
            -healthy.toward() * (180.0 + self.affected_below_deg + self.healthy_below_deg);
        let b = KeyframeMotion::starting_at(Rotation::identity())
            .hold("start", self.settle_s)
            .move_to("turn head", sitting(turn), self.transition_s)
            .move_to(
                "lie on affected side",
                head(lateral_body_below(side, self.affected_below_deg), n),
                self.drop_s,
            )
            .hold("affected side", holds[0])
            .rotate_about(
                "swing to healthy side",
                &Rotation::identity(),
                &Vector::x(),
                swing_deg,
                self.swing_s,
            )
            .hold("healthy side", holds[1])
            .move_to("sit up", sitting(turn), self.transition_s)
            .move_to("face forward", Rotation::identity(), self.transition_s)
            .hold("end", self.settle_s);
        c.build(b, format!("semont {}", side.name()))
    }
}

// ---------------------------------------------------------------------------------
// BBQ roll.

/// The barbecue (Lempert) roll for the horizontal canal of the affected side (Lempert
/// & Tiel-Wilck 1996; REFERENCE section 5): supine, then rolls of body and head about
/// the body's long axis toward the healthy side in steps of `step_deg`, `total_deg` in
/// all, then sitting up.
///
/// Steps: `start` (hold), `lie back`, `supine` (hold), then for k = 1, 2, ...: `roll k`
/// and its hold `position k`, then `sit up`, `end` (hold).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BbqRollParams {
    /// Each roll toward the healthy side, deg. Default 90.
    pub step_deg: f64,
    /// Total roll, deg; a whole number of steps, 270-360 in the sources. Default 270.
    pub total_deg: f64,
    /// Duration of each move, s. Default 2.
    pub transition_s: f64,
    /// Hold in each position (supine and after each roll), s. Default 30 (15-60).
    pub hold_s: f64,
    /// Stillness sitting at the start and the end, s. Default 1.
    pub settle_s: f64,
}

impl Default for BbqRollParams {
    fn default() -> Self {
        Self {
            step_deg: 90.0,
            total_deg: 270.0,
            transition_s: 2.0,
            hold_s: 30.0,
            settle_s: 1.0,
        }
    }
}

impl BbqRollParams {
    /// The barbecue roll for the affected `side` (the steps listed above), rotating
    /// about the labyrinth; an error names the first parameter out of range.
    pub fn build(&self, side: Side) -> Result<KeyframeMotion, ManeuverError> {
        let c = Check {
            maneuver: "bbq-roll",
        };
        c.ok(
            "step_deg",
            self.step_deg,
            self.step_deg.is_finite() && self.step_deg > 0.0 && self.step_deg < 180.0,
            "a step in (0, 180) deg",
        )?;
        let n_steps = (self.total_deg / self.step_deg).round();
        c.ok(
            "total_deg",
            self.total_deg,
            self.total_deg.is_finite()
                && self.total_deg > 0.0
                && self.total_deg <= 720.0
                && (n_steps * self.step_deg - self.total_deg).abs() < 1e-9,
            "a whole number of steps, at most 720 deg",
        )?;
        // Sitting up from prone is a half turn with no natural direction.
        let end = self.total_deg.rem_euclid(360.0);
        c.ok(
            "total_deg",
            self.total_deg,
            (end - 180.0).abs() > 45.0,
            "a roll that does not end face down (sitting up from prone is not modelled)",
        )?;
        c.duration("transition_s", self.transition_s)?;
        c.hold("hold_s", self.hold_s)?;
        c.hold("settle_s", self.settle_s)?;
        let dir = side.opposite().toward();
        let mut b = KeyframeMotion::starting_at(Rotation::identity())
            .hold("start", self.settle_s)
            .move_to("lie back", supine_body(0.0), self.transition_s)
            .hold("supine", self.hold_s);
        for k in 1..=n_steps as usize {
            let phi = dir * self.step_deg * k as f64;
            b = b
                .move_to(&format!("roll {k}"), supine_body(phi), self.transition_s)
                .hold(&format!("position {k}"), self.hold_s);
        }
        let b = b
            .move_to("sit up", Rotation::identity(), self.transition_s)
            .hold("end", self.settle_s);
        c.build(b, format!("bbq-roll {}", side.name()))
    }
}

// ---------------------------------------------------------------------------------
// Gufoni.

/// Which form of horizontal-canal BPPV the Gufoni maneuver treats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GufoniVariant {
    /// Geotropic nystagmus (canalithiasis of the posterior arm): lie on the healthy
    /// side, then turn the head nose-down.
    Geotropic,
    /// Apogeotropic nystagmus: lie on the affected side, then turn the head nose-up.
    Apogeotropic,
}

/// The Gufoni maneuver for the horizontal canal of the affected side (Gufoni et al.
/// 1998; REFERENCE section 5).
///
/// Steps: `start` (hold), `lie on side` (brisk sideways drop from sitting onto the
/// healthy side for the geotropic variant, the affected side for the apogeotropic),
/// `side` (hold), `turn head` (45 deg nose-down, resp. nose-up), `head turned` (hold),
/// `sit up` (head still turned), `face forward`, `end` (hold).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GufoniParams {
    /// Which form of horizontal-canal BPPV is treated. Default geotropic.
    pub variant: GufoniVariant,
    /// Head turn in the lateral position, deg. Default 45.
    pub head_turn_deg: f64,
    /// Duration of the drop onto the side, s. Default 1 ("quick").
    pub drop_s: f64,
    /// Duration of the other moves, s. Default 2.
    pub transition_s: f64,
    /// Hold in each position, s. Default 120 (2 min).
    pub hold_s: f64,
    /// Per-position holds (on the side, head turned), s; overrides `hold_s`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub holds_s: Option<[f64; 2]>,
    /// Stillness sitting at the start and the end, s. Default 1.
    pub settle_s: f64,
}

impl Default for GufoniParams {
    fn default() -> Self {
        Self {
            variant: GufoniVariant::Geotropic,
            head_turn_deg: 45.0,
            drop_s: 1.0,
            transition_s: 2.0,
            hold_s: 120.0,
            holds_s: None,
            settle_s: 1.0,
        }
    }
}

impl GufoniParams {
    /// The Gufoni maneuver for the affected `side` (the steps listed above), rotating
    /// about the labyrinth; an error names the first parameter out of range.
    pub fn build(&self, side: Side) -> Result<KeyframeMotion, ManeuverError> {
        let c = Check { maneuver: "gufoni" };
        c.angle("head_turn_deg", self.head_turn_deg, 90.0)?;
        c.duration("drop_s", self.drop_s)?;
        c.duration("transition_s", self.transition_s)?;
        c.hold("hold_s", self.hold_s)?;
        c.hold("settle_s", self.settle_s)?;
        let holds = holds_or(self.holds_s, self.hold_s);
        for h in holds {
            c.hold("holds_s", h)?;
        }
        // Lying on side D, a yaw toward D turns the nose to the floor.
        let (down, nose_down) = match self.variant {
            GufoniVariant::Geotropic => (side.opposite(), true),
            GufoniVariant::Apogeotropic => (side, false),
        };
        let turn = down.toward() * self.head_turn_deg * if nose_down { 1.0 } else { -1.0 };
        let body = lateral_body(down);
        let b = KeyframeMotion::starting_at(Rotation::identity())
            .hold("start", self.settle_s)
            .move_to("lie on side", body, self.drop_s)
            .hold("side", holds[0])
            .move_to("turn head", head(body, rot_z_deg(turn)), self.transition_s)
            .hold("head turned", holds[1])
            .move_to("sit up", sitting(turn), self.transition_s)
            .move_to("face forward", Rotation::identity(), self.transition_s)
            .hold("end", self.settle_s);
        let v = match self.variant {
            GufoniVariant::Geotropic => "geotropic",
            GufoniVariant::Apogeotropic => "apogeotropic",
        };
        c.build(b, format!("gufoni {v} {}", side.name()))
    }
}

// ---------------------------------------------------------------------------------
// Supine roll test.

/// The supine roll test (Pagnini-McClure) for horizontal-canal BPPV (AAO-HNS 2017,
/// Bhattacharyya et al., Otolaryngol Head Neck Surg 156:S1; McClure 1985, J
/// Otolaryngol 14:30): lying supine with the head flexed `neck_flexion_deg` (30 deg
/// brings the horizontal canals into the earth-vertical plane), the head is turned
/// quickly 90 deg to one side and held while the nystagmus is observed, brought back to
/// the middle, then turned to the other side. The affected side is turned to first.
///
/// Steps: `start` (hold), `lie back`, `supine` (hold), `turn to affected side`,
/// `affected side` (hold), `back to middle`, `middle` (hold), `turn to healthy side`,
/// `healthy side` (hold), `back to middle 2`, `sit up`, `end` (hold).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SupineRollParams {
    /// Head flexion (chin toward the chest) lying supine, deg. Default 30.
    pub neck_flexion_deg: f64,
    /// Head turn to each side, deg. Default 90.
    pub head_turn_deg: f64,
    /// Duration of each head turn, s. Default 1 ("quickly").
    pub turn_s: f64,
    /// Duration of lying back and sitting up, s. Default 2.
    pub transition_s: f64,
    /// Hold with the head turned to each side, s. Default 45 (the nystagmus is
    /// observed for up to a minute).
    pub hold_s: f64,
    /// Hold supine with the head in the middle, before and between the turns, s.
    /// Default 60 (until the nystagmus of the first side has subsided and the
    /// otoconia have settled again).
    pub middle_s: f64,
    /// Stillness sitting at the start and the end, s. Default 1.
    pub settle_s: f64,
}

impl Default for SupineRollParams {
    fn default() -> Self {
        Self {
            neck_flexion_deg: 30.0,
            head_turn_deg: 90.0,
            turn_s: 1.0,
            transition_s: 2.0,
            hold_s: 45.0,
            middle_s: 60.0,
            settle_s: 1.0,
        }
    }
}

impl SupineRollParams {
    /// The supine roll test, affected `side` first (the steps listed above), rotating
    /// about the labyrinth; an error names the first parameter out of range.
    pub fn build(&self, side: Side) -> Result<KeyframeMotion, ManeuverError> {
        let c = Check {
            maneuver: "supine-roll",
        };
        c.angle("neck_flexion_deg", self.neck_flexion_deg, 60.0)?;
        c.angle("head_turn_deg", self.head_turn_deg, 120.0)?;
        c.duration("turn_s", self.turn_s)?;
        c.duration("transition_s", self.transition_s)?;
        c.hold("hold_s", self.hold_s)?;
        c.hold("middle_s", self.middle_s)?;
        c.hold("settle_s", self.settle_s)?;
        let ext = -self.neck_flexion_deg;
        let lying = |turn: f64| head(supine_body(0.0), neck(ext, turn));
        let affected = side.toward() * self.head_turn_deg;
        let healthy = side.opposite().toward() * self.head_turn_deg;
        let b = KeyframeMotion::starting_at(Rotation::identity())
            .hold("start", self.settle_s)
            .move_to("lie back", lying(0.0), self.transition_s)
            .hold("supine", self.middle_s)
            .move_to("turn to affected side", lying(affected), self.turn_s)
            .hold("affected side", self.hold_s)
            .move_to("back to middle", lying(0.0), self.turn_s)
            .hold("middle", self.middle_s)
            .move_to("turn to healthy side", lying(healthy), self.turn_s)
            .hold("healthy side", self.hold_s)
            .move_to("back to middle 2", lying(0.0), self.turn_s)
            .move_to("sit up", Rotation::identity(), self.transition_s)
            .hold("end", self.settle_s);
        c.build(b, format!("supine-roll {}", side.name()))
    }
}

// ---------------------------------------------------------------------------------
// Yacovino.

/// The Yacovino maneuver for anterior-canal BPPV (Yacovino, Hain & Gualtieri 2009, J
/// Neurol 256:1851): from sitting, lie back with the head hanging straight
/// `head_hanging_deg` below the horizontal (at least 30), then bring the head forward,
/// chin to chest, still supine, then sit up with the head kept flexed; 30 s in each
/// position. It does not depend on the side.
///
/// Steps: `start` (hold), `lie back`, `head hanging` (hold), `chin to chest`, `flexed`
/// (hold), `sit up`, `sitting flexed` (hold), `head up`, `end` (hold).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct YacovinoParams {
    /// Head hanging below the horizontal, deg. Default 30.
    pub head_hanging_deg: f64,
    /// Head flexion chin to chest, deg (supine, then sitting). Default 45.
    pub flexion_deg: f64,
    /// Duration of each move, s. Default 2.
    pub transition_s: f64,
    /// Hold in each of the three positions, s. Default 30.
    pub hold_s: f64,
    /// Stillness sitting at the start and the end, s. Default 1.
    pub settle_s: f64,
}

impl Default for YacovinoParams {
    fn default() -> Self {
        Self {
            head_hanging_deg: 30.0,
            flexion_deg: 45.0,
            transition_s: 2.0,
            hold_s: 30.0,
            settle_s: 1.0,
        }
    }
}

impl YacovinoParams {
    /// The Yacovino maneuver (the steps listed above; `side` only names it), rotating
    /// about the labyrinth; an error names the first parameter out of range.
    pub fn build(&self, side: Side) -> Result<KeyframeMotion, ManeuverError> {
        let c = Check {
            maneuver: "yacovino",
        };
        c.angle("head_hanging_deg", self.head_hanging_deg, 60.0)?;
        c.angle("flexion_deg", self.flexion_deg, 80.0)?;
        c.duration("transition_s", self.transition_s)?;
        c.hold("hold_s", self.hold_s)?;
        c.hold("settle_s", self.settle_s)?;
        let t = self.transition_s;
        let b = KeyframeMotion::starting_at(Rotation::identity())
            .hold("start", self.settle_s)
            .move_to(
                "lie back",
                head(supine_body(0.0), neck(self.head_hanging_deg, 0.0)),
                t,
            )
            .hold("head hanging", self.hold_s)
            .move_to(
                "chin to chest",
                head(supine_body(0.0), neck(-self.flexion_deg, 0.0)),
                t,
            )
            .hold("flexed", self.hold_s)
            .move_to("sit up", neck(-self.flexion_deg, 0.0), t)
            .hold("sitting flexed", self.hold_s)
            .move_to("head up", Rotation::identity(), t)
            .hold("end", self.settle_s);
        c.build(b, format!("yacovino {}", side.name()))
    }
}

// ---------------------------------------------------------------------------------
// Sham.

/// Which sham.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShamVariant {
    /// Lie straight back and sit up again, no head turn (the default).
    LieBack,
    /// The Epley maneuver performed toward the healthy side (the mirror image).
    HealthySideEpley,
}

/// A sham maneuver for posterior-canal BPPV of the affected side.
///
/// The default, `lie-back`, lies straight back (no head turn, neck `neck_extension_deg`)
/// and sits up again. Why it should not reposition a posterior-canal otoconium: the
/// motion is a rotation about the interaural axis only, back and forth. Lying back
/// lets the particle sink from the ampullary end toward the lowest part of the canal's
/// arc; sitting up reverses the same rotation and returns it to the ampulla. Leaving
/// the canal through the common crus needs a net rotation of about 180 deg in the
/// canal's plane in one sense, which the Epley builds from the head turn toward the
/// healthy side and the roll onto that side; here the net rotation is zero. Steps:
/// `start` (hold), `lie back`, `supine` (hold), `sit up`, `end` (hold).
///
/// `healthy-side-epley` is [`EpleyParams`] (with this struct's timing) for the other
/// ear, a sham used in controlled trials; it exposes the affected canal to a different
/// sequence whose repositioning effect is not zero by construction, so it is not the
/// default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShamParams {
    /// Which sham. Default `lie-back`.
    pub variant: ShamVariant,
    /// Neck extension when lying back, deg (lie-back). Default 0.
    pub neck_extension_deg: f64,
    /// Duration of each move, s. Default 2.
    pub transition_s: f64,
    /// Hold lying (each lying position for the Epley variant), s. Default 30.
    pub hold_s: f64,
    /// Stillness sitting at the start and the end, s. Default 1.
    pub settle_s: f64,
}

impl Default for ShamParams {
    fn default() -> Self {
        Self {
            variant: ShamVariant::LieBack,
            neck_extension_deg: 0.0,
            transition_s: 2.0,
            hold_s: 30.0,
            settle_s: 1.0,
        }
    }
}

impl ShamParams {
    /// The sham maneuver for the affected `side` (the steps listed above), rotating
    /// about the labyrinth; an error names the first parameter out of range.
    pub fn build(&self, side: Side) -> Result<KeyframeMotion, ManeuverError> {
        let c = Check { maneuver: "sham" };
        c.angle("neck_extension_deg", self.neck_extension_deg, 60.0)?;
        c.duration("transition_s", self.transition_s)?;
        c.hold("hold_s", self.hold_s)?;
        c.hold("settle_s", self.settle_s)?;
        match self.variant {
            ShamVariant::LieBack => {
                let b = KeyframeMotion::starting_at(Rotation::identity())
                    .hold("start", self.settle_s)
                    .move_to(
                        "lie back",
                        head(supine_body(0.0), neck(self.neck_extension_deg, 0.0)),
                        self.transition_s,
                    )
                    .hold("supine", self.hold_s)
                    .move_to("sit up", Rotation::identity(), self.transition_s)
                    .hold("end", self.settle_s);
                c.build(b, format!("sham (lie back) {}", side.name()))
            }
            ShamVariant::HealthySideEpley => {
                let e = EpleyParams {
                    transition_s: self.transition_s,
                    hold_s: self.hold_s,
                    settle_s: self.settle_s,
                    ..EpleyParams::default()
                };
                // The motion is the mirrored Epley; the patient's affected side is `side`.
                Ok(e.build(side.opposite())?
                    .with_name(&format!("sham (healthy-side epley) {}", side.name())))
            }
        }
    }
}

// ---------------------------------------------------------------------------------
// Registry.

/// The scripted maneuvers by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ManeuverKind {
    /// `dix-hallpike`: the diagnostic test ([`DixHallpikeParams`]).
    DixHallpike,
    /// `epley`: posterior-canal repositioning ([`EpleyParams`]).
    Epley,
    /// `semont`: the posterior-canal liberatory maneuver ([`SemontParams`]).
    Semont,
    /// `bbq-roll`: the horizontal-canal barbecue roll ([`BbqRollParams`]).
    BbqRoll,
    /// `gufoni`: the horizontal-canal Gufoni maneuver ([`GufoniParams`]).
    Gufoni,
    /// `sham`: a control maneuver ([`ShamParams`]).
    Sham,
    /// `supine-roll`: the horizontal-canal diagnostic test ([`SupineRollParams`]).
    SupineRoll,
    /// `yacovino`: anterior-canal repositioning ([`YacovinoParams`]).
    Yacovino,
}

impl ManeuverKind {
    /// All eight maneuvers (in this order in the lists of known names).
    pub const ALL: [Self; 8] = [
        Self::DixHallpike,
        Self::Epley,
        Self::Semont,
        Self::BbqRoll,
        Self::Gufoni,
        Self::Sham,
        Self::SupineRoll,
        Self::Yacovino,
    ];

    /// The name in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::DixHallpike => "dix-hallpike",
            Self::Epley => "epley",
            Self::Semont => "semont",
            Self::BbqRoll => "bbq-roll",
            Self::Gufoni => "gufoni",
            Self::Sham => "sham",
            Self::SupineRoll => "supine-roll",
            Self::Yacovino => "yacovino",
        }
    }

    pub(crate) fn from_name(name: &str) -> Result<Self, ManeuverError> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| ManeuverError::UnknownManeuver {
                name: name.into(),
                known: Self::ALL.map(|k| k.name()).join(", "),
            })
    }

    /// The maneuver with its default parameters.
    pub fn default_params(self) -> ManeuverParams {
        match self {
            Self::DixHallpike => ManeuverParams::DixHallpike(Default::default()),
            Self::Epley => ManeuverParams::Epley(Default::default()),
            Self::Semont => ManeuverParams::Semont(Default::default()),
            Self::BbqRoll => ManeuverParams::BbqRoll(Default::default()),
            Self::Gufoni => ManeuverParams::Gufoni(Default::default()),
            Self::Sham => ManeuverParams::Sham(Default::default()),
            Self::SupineRoll => ManeuverParams::SupineRoll(Default::default()),
            Self::Yacovino => ManeuverParams::Yacovino(Default::default()),
        }
    }

    /// Named parameter sets: `thesis-19s` for the Epley ([`EpleyParams::thesis_19s`]).
    pub(crate) fn presets(self) -> &'static [&'static str] {
        match self {
            Self::Epley => &["thesis-19s"],
            Self::Semont => &["semont-plus"],
            _ => &[],
        }
    }

    pub(crate) fn preset(self, preset: &str) -> Result<ManeuverParams, ManeuverError> {
        match (self, preset) {
            (Self::Epley, "thesis-19s") => Ok(ManeuverParams::Epley(EpleyParams::thesis_19s())),
            (Self::Semont, "semont-plus") => {
                Ok(ManeuverParams::Semont(SemontParams::semont_plus()))
            }
            _ => Err(ManeuverError::UnknownPreset {
                maneuver: self.name(),
                preset: preset.into(),
                known: if self.presets().is_empty() {
                    "(none for this maneuver)".into()
                } else {
                    self.presets().join(", ")
                },
            }),
        }
    }
}

impl std::fmt::Display for ManeuverKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The parameters of one maneuver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ManeuverParams {
    /// The Dix-Hallpike test's parameters.
    DixHallpike(DixHallpikeParams),
    /// The Epley maneuver's parameters.
    Epley(EpleyParams),
    /// The Semont maneuver's parameters.
    Semont(SemontParams),
    /// The barbecue roll's parameters.
    BbqRoll(BbqRollParams),
    /// The Gufoni maneuver's parameters.
    Gufoni(GufoniParams),
    /// The sham maneuver's parameters.
    Sham(ShamParams),
    /// The supine roll test's parameters.
    SupineRoll(SupineRollParams),
    /// The Yacovino maneuver's parameters.
    Yacovino(YacovinoParams),
}

impl ManeuverParams {
    pub(crate) fn kind(&self) -> ManeuverKind {
        match self {
            Self::DixHallpike(_) => ManeuverKind::DixHallpike,
            Self::Epley(_) => ManeuverKind::Epley,
            Self::Semont(_) => ManeuverKind::Semont,
            Self::BbqRoll(_) => ManeuverKind::BbqRoll,
            Self::Gufoni(_) => ManeuverKind::Gufoni,
            Self::Sham(_) => ManeuverKind::Sham,
            Self::SupineRoll(_) => ManeuverKind::SupineRoll,
            Self::Yacovino(_) => ManeuverKind::Yacovino,
        }
    }

    /// The maneuver for the affected `side`, rotating about the labyrinth (pivot offset
    /// 0; see [`KeyframeMotion::with_pivot_offset`]).
    pub fn build(&self, side: Side) -> Result<KeyframeMotion, ManeuverError> {
        match self {
            Self::DixHallpike(p) => p.build(side),
            Self::Epley(p) => p.build(side),
            Self::Semont(p) => p.build(side),
            Self::BbqRoll(p) => p.build(side),
            Self::Gufoni(p) => p.build(side),
            Self::Sham(p) => p.build(side),
            Self::SupineRoll(p) => p.build(side),
            Self::Yacovino(p) => p.build(side),
        }
    }

    /// These parameters with the keys of `table` replaced (the keys of the params
    /// struct: unknown keys and wrong types are errors that name them).
    pub(crate) fn with_overrides(&self, table: &toml::Table) -> Result<Self, ManeuverError> {
        if table.is_empty() {
            return Ok(*self);
        }
        let kind = self.kind();
        let err = |source: toml::de::Error| ManeuverError::Params {
            maneuver: kind.name(),
            source,
        };
        let mut base = match self {
            Self::DixHallpike(p) => toml::Table::try_from(p),
            Self::Epley(p) => toml::Table::try_from(p),
            Self::Semont(p) => toml::Table::try_from(p),
            Self::BbqRoll(p) => toml::Table::try_from(p),
            Self::Gufoni(p) => toml::Table::try_from(p),
            Self::Sham(p) => toml::Table::try_from(p),
            Self::SupineRoll(p) => toml::Table::try_from(p),
            Self::Yacovino(p) => toml::Table::try_from(p),
        }
        // Writing a params struct as a table does not fail (numbers, arrays, names);
        // should it, its message reads like a decoding error's.
        .map_err(|e| err(<toml::de::Error as serde::de::Error>::custom(e)))?;
        for (k, v) in table {
            base.insert(k.clone(), v.clone());
        }
        let v = toml::Value::Table(base);
        Ok(match kind {
            ManeuverKind::DixHallpike => Self::DixHallpike(v.try_into().map_err(err)?),
            ManeuverKind::Epley => Self::Epley(v.try_into().map_err(err)?),
            ManeuverKind::Semont => Self::Semont(v.try_into().map_err(err)?),
            ManeuverKind::BbqRoll => Self::BbqRoll(v.try_into().map_err(err)?),
            ManeuverKind::Gufoni => Self::Gufoni(v.try_into().map_err(err)?),
            ManeuverKind::Sham => Self::Sham(v.try_into().map_err(err)?),
            ManeuverKind::SupineRoll => Self::SupineRoll(v.try_into().map_err(err)?),
            ManeuverKind::Yacovino => Self::Yacovino(v.try_into().map_err(err)?),
        })
    }
}

/// A maneuver as a scene file declares it:
///
/// ```toml
/// [motion]
/// kind = "maneuver"        # (the scene's motion tag, see `MotionSpec`)
/// name = "epley"           # dix-hallpike | epley | semont | bbq-roll | gufoni | sham |
///                          # supine-roll | yacovino
/// side = "right"           # the affected ear
/// preset = "thesis-19s"    # optional: start from a named parameter set
/// pivot_offset_m = [0, 0, 0.1]  # optional: labyrinth relative to the pivot, head frame
/// hold_s = 30              # any keys of the maneuver's params struct
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(try_from = "RawManeuverSpec")]
pub struct ManeuverSpec {
    /// The affected ear.
    pub side: Side,
    /// Which maneuver, with its parameters (checked: they build).
    pub params: ManeuverParams,
    /// Labyrinth position relative to the earth-fixed pivot, head frame, m. Default 0.
    pub pivot_offset_m: Vector,
}

#[derive(Deserialize)]
struct RawManeuverSpec {
    name: String,
    side: Side,
    #[serde(default)]
    preset: Option<String>,
    #[serde(default)]
    pivot_offset_m: Option<[f64; 3]>,
    #[serde(flatten)]
    params: toml::Table,
}

impl TryFrom<RawManeuverSpec> for ManeuverSpec {
    type Error = ManeuverError;
    fn try_from(raw: RawManeuverSpec) -> Result<Self, ManeuverError> {
        let kind = ManeuverKind::from_name(&raw.name)?;
        let spec = Self::new(kind, raw.side, raw.preset.as_deref(), &raw.params)?;
        Ok(Self {
            pivot_offset_m: raw.pivot_offset_m.map_or(Vector::zeros(), Vector::from),
            ..spec
        })
    }
}

impl ManeuverSpec {
    /// `kind`'s defaults (or `preset`), with `overrides` applied.
    pub(crate) fn new(
        kind: ManeuverKind,
        side: Side,
        preset: Option<&str>,
        overrides: &toml::Table,
    ) -> Result<Self, ManeuverError> {
        let base = match preset {
            Some(p) => kind.preset(p)?,
            None => kind.default_params(),
        };
        let params = base.with_overrides(overrides)?;
        // Validate now, so that a bad scene fails when it is read.
        params.build(side)?;
        Ok(Self {
            side,
            params,
            pivot_offset_m: Vector::zeros(),
        })
    }

    /// From command-line `KEY=VALUE` pairs: each value is read as a TOML value
    /// (`30`, `[1.9, 4.6, 2.5]`, `"geotropic"`), or as a bare string if it is not one
    /// (`variant=apogeotropic`).
    pub fn from_pairs(
        kind: ManeuverKind,
        side: Side,
        preset: Option<&str>,
        pairs: &[(String, String)],
    ) -> Result<Self, ManeuverError> {
        let mut table = toml::Table::new();
        for (k, v) in pairs {
            let value = format!("v = {v}")
                .parse::<toml::Table>()
                .ok()
                .and_then(|mut t| t.remove("v"))
                .unwrap_or_else(|| toml::Value::String(v.clone()));
            table.insert(k.clone(), value);
        }
        Self::new(kind, side, preset, &table)
    }

    /// The maneuver for [`Self::side`], about the pivot [`Self::pivot_offset_m`].
    pub fn build(&self) -> Result<KeyframeMotion, ManeuverError> {
        Ok(self
            .params
            .build(self.side)?
            .with_pivot_offset(self.pivot_offset_m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::HeadMotion;

    #[test]
    fn every_maneuver_builds_for_both_sides_and_starts_and_ends_upright() {
        for kind in ManeuverKind::ALL {
            for side in [Side::Left, Side::Right] {
                let m = kind.default_params().build(side).unwrap();
                let end = m.state(m.duration_s() + 1.0);
                assert_eq!(end.rotation, Rotation::identity(), "{kind} {side:?}");
                assert_eq!(m.state(0.0).rotation, Rotation::identity());
                assert!(m.describe().starts_with(kind.name()), "{}", m.describe());
            }
        }
    }

    #[test]
    fn scene_keys_override_and_unknown_keys_are_named() {
        let spec: ManeuverSpec =
            toml::from_str("name = \"epley\"\nside = \"right\"\nhold_s = 5").unwrap();
        let ManeuverParams::Epley(p) = spec.params else {
            panic!("{spec:?}")
        };
        assert_eq!(p.hold_s, 5.0);
        assert_eq!(p.transition_s, 2.0);
        let e = toml::from_str::<ManeuverSpec>("name = \"epley\"\nside = \"right\"\nhold = 5")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown field `hold`") && e.contains("hold_s"),
            "{e}"
        );
        let e = toml::from_str::<ManeuverSpec>("name = \"roll\"\nside = \"right\"")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown maneuver `roll`") && e.contains("bbq-roll"),
            "{e}"
        );
        let e = toml::from_str::<ManeuverSpec>("name = \"semont\"\nside = \"right\"\nswing_s = 0")
            .unwrap_err()
            .to_string();
        assert!(e.contains("swing_s") && e.contains("> 0"), "{e}");
    }

    #[test]
    fn keys_that_do_not_decode_are_typed_params_errors() {
        let pairs = [("hold".to_string(), "5".to_string())];
        let e =
            ManeuverSpec::from_pairs(ManeuverKind::Epley, Side::Right, None, &pairs).unwrap_err();
        assert!(
            matches!(&e, ManeuverError::Params { maneuver: "epley", source }
                if source.message().starts_with("unknown field `hold`")),
            "{e:?}"
        );
        let msg = e.to_string();
        assert!(
            msg.starts_with("epley parameters: unknown field `hold`, expected one of"),
            "{msg}"
        );
    }

    #[test]
    fn command_line_pairs_take_toml_or_bare_strings() {
        let pairs = |v: &[(&str, &str)]| -> Vec<(String, String)> {
            v.iter()
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect()
        };
        let s = ManeuverSpec::from_pairs(
            ManeuverKind::Gufoni,
            Side::Left,
            None,
            &pairs(&[("variant", "apogeotropic"), ("holds_s", "[10, 20]")]),
        )
        .unwrap();
        let ManeuverParams::Gufoni(p) = s.params else {
            panic!()
        };
        assert_eq!(p.variant, GufoniVariant::Apogeotropic);
        assert_eq!(p.holds_s, Some([10.0, 20.0]));
        let e = ManeuverSpec::from_pairs(ManeuverKind::Sham, Side::Left, Some("fast"), &[])
            .unwrap_err();
        assert!(e.to_string().contains("none for this maneuver"), "{e}");
    }

    #[test]
    fn gufoni_geotropic_right_lies_on_the_left_and_turns_the_nose_down() {
        let m = GufoniParams::default().build(Side::Right).unwrap();
        let side = m.step("side").unwrap().start;
        let left_ear = side * Vector::y();
        assert!(left_ear[2] < -0.99, "{left_ear:?}");
        let turned = m.step("head turned").unwrap().start;
        let nose = turned * Vector::x();
        assert!(
            (nose[2] + 45f64.to_radians().sin()).abs() < 1e-12,
            "{nose:?}"
        );
        let apo = GufoniParams {
            variant: GufoniVariant::Apogeotropic,
            ..Default::default()
        }
        .build(Side::Right)
        .unwrap();
        let r = apo.step("head turned").unwrap().start;
        assert!((r * -Vector::y())[2] < -0.7, "right ear down");
        assert!(((r * Vector::x())[2] - 45f64.to_radians().sin()).abs() < 1e-12);
        assert!((r * Vector::x()).norm() > 0.0);
    }
}
