//! The SPH validation cases of the scene files ([`crate::scene::sph`]): a 2D Poiseuille
//! channel, the canal torus under a velocity step or the thesis' profiles, the canal
//! ring with its ampulla sealed by the cupula, and a settling otoconium; each case's
//! time scale and run length.

use crate::cupula::CupulaParams;
use crate::geometry::CanalDimensions;
use crate::motion::profiles::{Profile, ThesisStepParams};
use crate::scene::sph::SphSpec;
use crate::sph::canal::{Canal, Gauge};
use crate::sph::poiseuille::Channel;
use crate::sph::settling::Settling;
use crate::sph::torus::Torus;

/// The SPH validation cases, each with its analytic or reduced reference.
#[derive(Clone, Debug)]
pub enum Case {
    /// `poiseuille-2d`: start-up of the plane Poiseuille flow (series solution).
    Channel(Channel),
    /// `spinup-torus`: the torus after an angular velocity step (Bessel series).
    Torus {
        /// The canal torus.
        torus: Torus,
        /// The step, rad/s.
        omega_rad_s: f64,
        /// Turning walls and fluid at rest instead of the rotating frame.
        inertial: bool,
    },
    /// `profile-torus`: the torus under the thesis' profile (reduced axisymmetric model).
    Profile {
        /// The canal torus.
        torus: Torus,
        /// The head's angular velocity profile.
        profile: Profile,
    },
    /// `profile-canal`: the canal ring with its ampulla sealed by the cupula (lumped
    /// model on the same ring).
    Canal {
        /// The ring and its ampulla.
        canal: Canal,
        /// The head's angular velocity profile.
        profile: Profile,
        /// The cupula's lumped parameters (its stiffness seals the ampulla).
        cupula: CupulaParams,
        /// Where the cupula's force acts.
        gauge: Gauge,
    },
    /// `otoconium-settling`: a sphere settling on a sealed tube's axis (wall-corrected
    /// Stokes).
    Settling(Settling),
}

/// The thesis' profile named by `profile = "w1" | "w2"`.
pub(crate) fn thesis_profile(s: &SphSpec) -> Result<Profile, String> {
    let p = ThesisStepParams::default();
    match s.profile.as_deref() {
        Some("w1") => Ok(Profile::W1(p)),
        Some("w2") => Ok(Profile::W2(p)),
        other => Err(format!(
            "[sph] case = \"{}\": profile = {other:?}; use \"w1\" or \"w2\"",
            s.case
        )),
    }
}

fn need(v: Option<f64>, key: &str, case: &str) -> Result<f64, String> {
    match v {
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => Err(format!("[sph] {key} = {x}: must be positive")),
        None => Err(format!("[sph] case = \"{case}\" needs {key}")),
    }
}

impl Case {
    /// The case a `[sph]` table declares, checked (the message names the key).
    pub(crate) fn from_spec(s: &SphSpec) -> Result<Case, String> {
        match s.case.as_str() {
            "poiseuille-2d" => {
                let d = need(s.width_mm, "width_mm", &s.case)? * 1e-3;
                let u = need(s.u_max_mm_s, "u_max_mm_s", &s.case)? * 1e-3;
                let length = match s.length_mm {
                    None => d,
                    v => need(v, "length_mm", &s.case)? * 1e-3,
                };
                Ok(Case::Channel(Channel {
                    width_m: d,
                    length_m: length,
                    force_mps2: 8.0 * s.nu_m2_s * u / (d * d),
                    nu_m2_s: s.nu_m2_s,
                }))
            }
            "spinup-torus" => Ok(Case::Torus {
                torus: Torus {
                    major_radius_m: need(s.major_radius_mm, "major_radius_mm", &s.case)? * 1e-3,
                    tube_radius_m: need(s.tube_radius_mm, "tube_radius_mm", &s.case)? * 1e-3,
                },
                omega_rad_s: need(s.omega_rad_s, "omega_rad_s", &s.case)?,
                inertial: match s.frame.as_deref() {
                    None | Some("rotating") => false,
                    Some("inertial") => true,
                    Some(other) => {
                        return Err(format!(
                            "[sph] frame = \"{other}\": use \"rotating\" (the default) or \
                             \"inertial\""
                        ))
                    }
                },
            }),
            "profile-torus" => {
                let torus = Torus {
                    major_radius_m: need(s.major_radius_mm, "major_radius_mm", &s.case)? * 1e-3,
                    tube_radius_m: need(s.tube_radius_mm, "tube_radius_mm", &s.case)? * 1e-3,
                };
                let profile = thesis_profile(s)?;
                Ok(Case::Profile { torus, profile })
            }
            "profile-canal" => {
                let d = CanalDimensions::default();
                let mm = |v: Option<f64>, key: &str, default_m: f64| match v {
                    None => Ok(default_m),
                    v => need(v, key, &s.case).map(|x| x * 1e-3),
                };
                let dims = CanalDimensions {
                    major_radius_m: mm(s.major_radius_mm, "major_radius_mm", d.major_radius_m)?,
                    duct_radius_m: mm(s.tube_radius_mm, "tube_radius_mm", d.duct_radius_m)?,
                    ampulla_radius_m: mm(
                        s.ampulla_radius_mm,
                        "ampulla_radius_mm",
                        d.ampulla_radius_m,
                    )?,
                    ampulla_length_m: mm(
                        s.ampulla_length_mm,
                        "ampulla_length_mm",
                        d.ampulla_length_m,
                    )?,
                    arc_deg: 360.0,
                };
                let cupula = CupulaParams {
                    long_time_constant_s: match s.long_time_constant_s {
                        None => CupulaParams::default().long_time_constant_s,
                        v => need(v, "long_time_constant_s", &s.case)?,
                    },
                    ..CupulaParams::default()
                };
                cupula.validate().map_err(|e| format!("[sph] {e}"))?;
                let canal = Canal { dims };
                let gauge = match s.cupula_force.as_deref() {
                    None | Some("duct") => canal.duct_gauge(),
                    Some("slab") => Gauge::Slab,
                    Some(other) => {
                        return Err(format!(
                            "[sph] cupula_force = \"{other}\": use \"duct\" (the default) or \
                             \"slab\""
                        ))
                    }
                };
                Ok(Case::Canal {
                    canal,
                    profile: thesis_profile(s)?,
                    cupula,
                    gauge,
                })
            }
            "otoconium-settling" => {
                let d = Settling::default();
                let um = |v: Option<f64>, key: &str, default_m: f64| match v {
                    None => Ok(default_m),
                    v => need(v, key, &s.case).map(|x| x * 1e-6),
                };
                let nu_default = crate::scene::sph::default_nu();
                Ok(Case::Settling(Settling {
                    sphere_radius_m: um(s.sphere_radius_um, "sphere_radius_um", d.sphere_radius_m)?,
                    tube_radius_m: um(s.tube_radius_um, "tube_radius_um", d.tube_radius_m)?,
                    fluid: crate::otoconia::Fluid {
                        viscosity_pa_s: d.fluid.viscosity_pa_s * s.nu_m2_s / nu_default,
                        ..d.fluid
                    },
                    ..d
                }))
            }
            other => Err(format!(
                "[sph] case = \"{other}\": use poiseuille-2d, spinup-torus, profile-torus, \
                 profile-canal or otoconium-settling"
            )),
        }
    }

    /// Time scale of the case, s.
    pub fn tau_s(&self, nu: f64) -> f64 {
        match self {
            Case::Channel(c) => c.width_m * c.width_m / nu,
            Case::Torus { torus, .. } | Case::Profile { torus, .. } => {
                torus.tube_radius_m.powi(2) / (5.783 * nu)
            }
            Case::Canal { canal, .. } => canal.dims.duct_radius_m.powi(2) / (5.783 * nu),
            Case::Settling(s) => s.tube_radius_m.powi(2) / nu,
        }
    }

    /// End time of a run of this case as `s` declares it, s (`s` is the table the case
    /// was built from, whose run length [`crate::scene::SphScene`] checked).
    pub fn t_end_s(&self, s: &SphSpec) -> f64 {
        self.checked_t_end_s(s).unwrap_or(f64::NAN)
    }

    /// End time of a run, s, or why the table gives none.
    pub(crate) fn checked_t_end_s(&self, s: &SphSpec) -> Result<f64, String> {
        if let Case::Settling(st) = self {
            // Its own default run length (Settling::duration_viscous_times).
            return Ok(s
                .t_end_s
                .unwrap_or(st.duration_viscous_times * self.tau_s(s.nu_m2_s)));
        }
        let t = match s.t_end_s {
            Some(t) => t,
            None => s.t_end_over_tau * self.tau_s(s.nu_m2_s),
        };
        if t.is_finite() && t > 0.0 {
            Ok(t)
        } else {
            Err("[sph] give t_end_over_tau > 0 or t_end_s > 0".into())
        }
    }
}
