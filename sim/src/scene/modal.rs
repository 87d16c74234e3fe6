//! Free-vibration scene files (a `[modal]` table): the cupula (or a verification
//! cantilever) meshed at the thesis' refinement levels, each declared method's lowest
//! modes ([`crate::modal`]).
//!
//!
//! ```toml
//! [scene]
//! name = "cupula-2d"
//! description = "..."
//!
//! [modal]
//! geometry = "cupula-2d"   # cupula-2d | cupula-3d | cantilever-2d
//! methods = ["fem"]        # fem, fem-sri (selective reduced integration), fem-anp
//!                          # (Q4 SRI in 2D, average nodal pressure Tet4 in 3D: both
//!                          # free of volumetric locking), rpim, rpim-linear,
//!                          # rpim-quadratic (RPIM 1, 2, 3 of the thesis), nnrpim-v1,
//!                          # nnrpim-v2 (first / second-degree natural neighbour
//!                          # influence cells)
//! levels = [1, 2, 3, 4]    # M1..M4
//! modes = 6
//! target_mode = 1          # the mode `vestib tone` plays by default
//! endolymph = false        # 2D: the cupula in an endolymph-filled chamber (the notes
//!                          # give each mode's share of kinetic energy in the cupula)
//! otoconia = 0             # attached otoconia on the cupula (2D)
//! otoconium_size_um = 50
//! ```

use super::{SceneError, SceneHead};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The `[modal]` table (see the module documentation).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModalSpec {
    /// `cupula-2d`, `cupula-3d` or `cantilever-2d`.
    pub geometry: String,
    /// Discretizations to compare (default `["fem"]`).
    #[serde(default = "default_methods")]
    pub methods: Vec<String>,
    /// Mesh refinement levels M1..M4 (default all four).
    #[serde(default = "default_levels")]
    pub levels: Vec<usize>,
    /// Number of modes to compute (default 6).
    #[serde(default = "default_modes")]
    pub modes: usize,
    /// The mode `vestib tone` plays by default, from 1 (default 1).
    #[serde(default = "one")]
    pub target_mode: usize,
    /// 2D: the cupula in an endolymph-filled chamber.
    #[serde(default)]
    pub endolymph: bool,
    /// Attached otoconia on the cupula (2D).
    #[serde(default)]
    pub otoconia: usize,
    /// Size of each attached otoconium, um (default 50).
    #[serde(default = "default_otoconium_um")]
    pub otoconium_size_um: f64,
}

fn default_methods() -> Vec<String> {
    vec!["fem".into()]
}
fn default_levels() -> Vec<usize> {
    vec![1, 2, 3, 4]
}
fn default_modes() -> usize {
    6
}
fn one() -> usize {
    1
}
fn default_otoconium_um() -> f64 {
    50.0
}

/// Most modes a free-vibration study computes: the thesis reports the first six; beyond
/// 50 the eigen-solves cost more than the study.
const MAX_MODES: usize = 50;

/// Largest attached otoconium (or clump) of a modal scene, um: a third of the cupula's
/// 0.6 mm thickness ([`crate::modal::geometry::CupulaGeometry`]).
const MAX_OTOCONIUM_SIZE_UM: f64 = 200.0;

/// Most attached otoconia of a modal scene (each is a block of mesh elements).
const MAX_MODAL_OTOCONIA: usize = 100;

/// A parsed free-vibration scene.
#[derive(Clone, Debug, PartialEq)]
pub struct ModalScene {
    /// Name and description.
    pub head: SceneHead,
    /// The file it was read from.
    pub source: PathBuf,
    /// The `[modal]` table, checked.
    pub spec: ModalSpec,
}

impl ModalScene {
    /// Checks the `[modal]` table; `path` names the file in errors.
    pub(crate) fn new(head: SceneHead, spec: ModalSpec, path: &Path) -> Result<Self, SceneError> {
        let err = |message: String| SceneError {
            path: path.to_path_buf(),
            message,
        };
        if spec.modes == 0 || spec.modes > MAX_MODES {
            return Err(err(format!(
                "[modal] modes = {}: use 1 to {MAX_MODES}",
                spec.modes
            )));
        }
        if spec.target_mode == 0 || spec.target_mode > spec.modes {
            return Err(err("[modal] needs 1 <= target_mode <= modes".into()));
        }
        if let Some(l) = spec.levels.iter().find(|l| !(1..=4).contains(*l)) {
            return Err(err(format!(
                "[modal] levels: {l} is not a refinement level; use 1 to 4 (M1..M4)"
            )));
        }
        let size = spec.otoconium_size_um;
        if !(size.is_finite() && size > 0.0 && size <= MAX_OTOCONIUM_SIZE_UM) {
            return Err(err(format!(
                "[modal] otoconium_size_um = {}: use a size in (0, {MAX_OTOCONIUM_SIZE_UM}] um \
                 (otoconia are 3-30 um; clumps up to a third of the cupula's thickness)",
                super::num(size)
            )));
        }
        // They are stacked 1.5 sizes apart around 3/4 of the cupula's height (about 1 mm).
        let stack_um = 1.5 * size * spec.otoconia as f64;
        if spec.otoconia > MAX_MODAL_OTOCONIA || stack_um > 500.0 {
            return Err(err(format!(
                "[modal] otoconia = {} of {} um stack {stack_um:.0} um along the cupula: use \
                 at most {MAX_MODAL_OTOCONIA} and a stack of at most 500 um (a quarter of the \
                 cupula's height)",
                spec.otoconia,
                super::num(size)
            )));
        }
        Ok(Self {
            head,
            source: path.to_path_buf(),
            spec,
        })
    }
}
