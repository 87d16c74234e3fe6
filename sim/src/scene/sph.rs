//! SPH scene files (a `[sph]` table): endolymph by weakly compressible SPH
//! ([`crate::sph`]) on a case with an analytic solution ([`crate::sph::cases`]).
//!
//!
//! ```toml
//! [scene]
//! name = "sph-poiseuille-2d"
//! description = "..."
//!
//! [sph]
//! case = "poiseuille-2d"     # poiseuille-2d | spinup-torus | profile-torus |
//!                            # profile-canal | otoconium-settling
//! nu_m2_s = 0.85e-6          # kinematic viscosity (endolymph)
//! particles_across = 40      # channel width / dx, or tube diameter / dx
//! levels = [10, 20, 40]      # resolutions of `vestib convergence` (profile-canal:
//!                            # fluid particle counts)
//! t_end_over_tau = 0.2       # end time in units of d^2/nu (channel) or
//!                            # a^2/(5.783 nu) (torus)
//! mach_factor = 10           # c0 = mach_factor x the largest flow speed
//! samples = 20               # rows of the time series
//! # poiseuille-2d:
//! width_mm = 0.32
//! length_mm = 0.32           # periodic length (default: the width)
//! u_max_mm_s = 1.0           # steady centreline speed; sets the body force
//! # spinup-torus:
//! major_radius_mm = 3.2
//! tube_radius_mm = 0.16
//! omega_rad_s = 1.0          # angular velocity step at t = 0
//! frame = "rotating"         # or "inertial": turning walls, fluid at rest (comparison)
//! # profile-torus (the torus geometry keys above, and):
//! profile = "w1"             # the thesis' w1 or w2 (pi/2 rad/s), compared with the
//!                            # reduced axisymmetric model
//! t_end_s = 0.1              # end time in s (instead of t_end_over_tau)
//! # profile-canal: the canal ring with its ampulla, sealed by the cupula (profile,
//! # major_radius_mm, tube_radius_mm (the duct), t_end_s as above, and):
//! fluid_particles = 13637    # resolution as a fluid particle count (instead of
//!                            # particles_across; the thesis used 1790, 7410, 13637)
//! ampulla_radius_mm = 0.6    # default: vestib_sim::geometry::CanalDimensions
//! ampulla_length_mm = 1.2    # taper from the ampulla to the duct
//! long_time_constant_s = 5   # the cupula's T_l; K = R_duct / T_l (CupulaParams)
//! # otoconium-settling: a rigid sphere settling on the axis of a sealed tube
//! # (vestib_sim::sph::settling), particles_across = across the sphere's diameter:
//! sphere_radius_um = 15      # default 15 (the largest otoconia)
//! tube_radius_um = 50        # default 50 (k = 0.3)
//! cupula_force = "duct"      # "duct": the Euler force's and the cupula's circulations
//!                            # act along the duct; "slab": where they act, the
//!                            # cupula as a membrane slab (vestib_sim::sph::canal::Gauge)
//! ```

use super::{SceneError, SceneHead};
use crate::sph::cases::Case;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
/// The `[sph]` table (see the module documentation for the keys of each case).
pub struct SphSpec {
    /// The case: `poiseuille-2d`, `spinup-torus`, `profile-torus`, `profile-canal` or `otoconium-settling`.
    pub case: String,
    #[serde(default = "default_nu")]
    /// Kinematic viscosity, m^2/s (default: the endolymph's).
    pub nu_m2_s: f64,
    #[serde(default)]
    /// Resolution: particles across the channel width, the tube diameter or the sphere's diameter.
    pub particles_across: usize,
    /// Resolution of `profile-canal` as a fluid particle count (instead of `particles_across`).
    pub fluid_particles: Option<usize>,
    #[serde(default)]
    /// Resolutions of `vestib convergence` (`profile-canal`: fluid particle counts).
    pub levels: Vec<usize>,
    #[serde(default)]
    /// End time in units of the case's time scale ([`Case::tau_s`]).
    pub t_end_over_tau: f64,
    #[serde(default = "default_mach")]
    /// Sound speed `c0` as a multiple of the largest flow speed (default 10).
    pub mach_factor: f64,
    #[serde(default = "default_samples")]
    /// Rows of the time series (default 20).
    pub samples: usize,
    /// `poiseuille-2d`: channel width, mm.
    pub width_mm: Option<f64>,
    /// `poiseuille-2d`: periodic length, mm (default: the width).
    pub length_mm: Option<f64>,
    /// `poiseuille-2d`: steady centreline speed, mm/s; sets the body force.
    pub u_max_mm_s: Option<f64>,
    /// Torus and canal: major radius, mm.
    pub major_radius_mm: Option<f64>,
    /// Torus and canal: tube (duct) radius, mm.
    pub tube_radius_mm: Option<f64>,
    /// `spinup-torus`: angular velocity step at t = 0, rad/s.
    pub omega_rad_s: Option<f64>,
    /// `profile-torus`, `profile-canal`: the thesis' profile `w1` or `w2`.
    pub profile: Option<String>,
    /// End time, s (instead of `t_end_over_tau`).
    pub t_end_s: Option<f64>,
    /// `profile-canal`: ampulla radius, mm (default: [`crate::geometry::CanalDimensions`]).
    pub ampulla_radius_mm: Option<f64>,
    /// `profile-canal`: taper length from the ampulla to the duct, mm.
    pub ampulla_length_mm: Option<f64>,
    /// `profile-canal`: the cupula's long time constant, s.
    pub long_time_constant_s: Option<f64>,
    /// `profile-canal`: where the cupula's force acts, `duct` (default) or `slab`.
    pub cupula_force: Option<String>,
    /// `spinup-torus`: `rotating` (default) or `inertial` (turning walls).
    pub frame: Option<String>,
    /// `otoconium-settling`: sphere radius, um (default 15).
    pub sphere_radius_um: Option<f64>,
    /// `otoconium-settling`: tube radius, um (default 50).
    pub tube_radius_um: Option<f64>,
}

/// The endolymph's kinematic viscosity, m^2/s.
pub(crate) fn default_nu() -> f64 {
    crate::constants::ENDOLYMPH_VISCOSITY_PA_S / crate::constants::ENDOLYMPH_DENSITY_KG_M3
}
fn default_mach() -> f64 {
    10.0
}
fn default_samples() -> usize {
    20
}

/// A parsed SPH scene: the shared head, the `[sph]` table and the case it declares.
#[derive(Clone, Debug)]
pub struct SphScene {
    /// Name and description.
    pub head: SceneHead,
    /// The file it was read from.
    pub source: PathBuf,
    /// The `[sph]` table as written.
    pub spec: SphSpec,
    /// The case, checked.
    pub case: Case,
}

impl SphSpec {
    /// The run's resolution: `fluid_particles` if given, else `particles_across`.
    pub fn resolution(&self) -> usize {
        self.fluid_particles.unwrap_or(self.particles_across)
    }
}

impl SphScene {
    /// Checks the `[sph]` table and builds its case; `path` names the file in errors.
    pub(crate) fn new(head: SceneHead, spec: SphSpec, path: &Path) -> Result<Self, SceneError> {
        let err = |message: String| SceneError {
            path: path.to_path_buf(),
            message,
        };
        let s = &spec;
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if s.case == "profile-canal" {
            if s.fluid_particles.is_none_or(|n| n < 100) || !positive(s.nu_m2_s) {
                return Err(err(
                    "[sph] case = \"profile-canal\" needs fluid_particles >= 100 (the thesis \
                     used 1790, 7410 and 13637) and nu_m2_s > 0"
                        .into(),
                ));
            }
        } else if s.particles_across < 4 || !positive(s.nu_m2_s) {
            return Err(err(
                "[sph] needs particles_across >= 4 and nu_m2_s > 0".into()
            ));
        }
        let case = Case::from_spec(s).map_err(err)?;
        case.checked_t_end_s(s).map_err(err)?;
        let limit = crate::limits::SPH_PARTICLES;
        for n in std::iter::once(s.resolution()).chain(s.levels.iter().copied()) {
            let estimate = case.particle_estimate(n);
            if !limit.allows(estimate) {
                return Err(err(format!(
                    "[sph] resolution {n} places about {estimate:.3e} particles: {}; use a \
                     coarser resolution",
                    limit.hint()
                )));
            }
        }
        Ok(Self {
            head,
            source: path.to_path_buf(),
            spec,
            case,
        })
    }
}
