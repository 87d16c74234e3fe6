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

    /// Particles (fluid and the three wall layers) a run at `resolution` places, from
    /// the case's bounding geometry, in floating point: what
    /// [`crate::limits::SPH_PARTICLES`] is checked against before anything is built.
    /// `resolution` is particles across (channel width, tube diameter, sphere diameter)
    /// or, for the canal, the fluid count.
    pub fn particle_estimate(&self, resolution: usize) -> f64 {
        let n = resolution as f64;
        // Wall layers on each side, in particle spacings.
        let w = 3.0;
        match self {
            Case::Channel(c) => (c.length_m / (c.width_m / n)) * (n + 2.0 * w),
            Case::Torus { torus, .. } | Case::Profile { torus, .. } => {
                let dx = 2.0 * torus.tube_radius_m / n;
                let r = torus.tube_radius_m + w * dx;
                2.0 * std::f64::consts::PI * torus.major_radius_m * std::f64::consts::PI * r * r
                    / dx.powi(3)
            }
            // The ampulla, its walls and the sealing slab come to about three times the
            // fluid at the thesis' resolutions.
            Case::Canal { .. } => 4.0 * n,
            Case::Settling(st) => {
                let dx = 2.0 * st.sphere_radius_m / n;
                let r = st.tube_radius_m + w * dx;
                let len = 2.0 * (st.sphere_radius_m + st.cap_gap_m) + 2.0 * w * dx;
                std::f64::consts::PI * r * r * len / dx.powi(3)
            }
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

// ---------------------------------------------------------------------------------
// Running a case: build the particles, run to the end with an observer, measure the
// case's quantity at each sample, compare it to the reference.

use crate::sph::canal::{lumped_response, section_discharge, SealingCupula};
use crate::sph::torus::{reduced_discharge, rotating_frame};
use crate::sph::{Sph, SphError};
use serde::Serialize;
use std::time::Instant;

/// `(t or position, measured, reference)`: a sample of a run against its reference.
pub type Triple = (f64, f64, f64);

/// One run of a case at one resolution.
#[derive(Clone, Debug, Serialize)]
pub struct CaseRun {
    /// The resolution: particles across the channel or tube, or for `profile-canal`
    /// the target number of fluid particles.
    pub particles_across: usize,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Wall (and sphere) particles.
    pub wall_particles: usize,
    /// Time steps taken.
    pub steps: usize,
    /// Run time, s.
    pub wall_s: f64,
    /// Fluid particles times steps per second of run time.
    pub particle_updates_per_s: f64,
    /// Poiseuille: relative L2 velocity error at the end; torus and canal: largest
    /// discharge error over the samples relative to the reference's largest |Q|;
    /// settling: |terminal / reference speed - 1|.
    pub error: f64,
    /// Largest `|rho / rho0 - 1|`.
    pub max_density_error: f64,
    /// Most fluid particles outside the fluid domain at any step.
    pub max_particles_outside: usize,
    /// `(t, measured, reference)`: centreline velocity (m/s), discharge (m^3/s) or
    /// settling speed (m/s).
    pub series: Vec<Triple>,
    /// `(position, measured, reference)` across the channel, the section S1 or the
    /// tube at the end: velocity, m/s (reference NaN where there is none).
    pub profile: Vec<Triple>,
    /// Particle snapshots the observer wrote (set by the caller).
    pub vtk_files: usize,
    /// Run time of the reduced model on the same samples, s (profile cases).
    pub reduced_wall_s: Option<f64>,
    /// Canal: `(t, V SPH, V reduced)`, the cupula's volume displacement, m^3.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub cupula: Vec<Triple>,
    /// Canal: largest difference of the cupula's volume displacement from the reduced
    /// model's, over its largest |V|.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cupula_error: Option<f64>,
    /// Particle spacing, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dx_m: Option<f64>,
    /// Sound speed, m/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c0_m_s: Option<f64>,
    /// Otoconium settling: the sphere's terminal speed against the reference.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub settling: Option<SettlingSummary>,
}

/// The settling sphere's result.
#[derive(Clone, Debug, Serialize)]
pub struct SettlingSummary {
    /// Terminal speed: the time-weighted mean over the run's last quarter, m/s.
    pub terminal_m_s: f64,
    /// Wall-corrected Stokes speed of the volume-equivalent sphere, m/s.
    pub reference_m_s: f64,
    /// `terminal / reference - 1`.
    pub signed_error: f64,
    /// Volume-equivalent radius of the sphere's particles, m.
    pub sphere_radius_m: f64,
    /// Bohlin's wall factor `lambda_w(a / R_c)`.
    pub wall_factor: f64,
    /// Relative change of the mean from the quarter before the last.
    pub drift: f64,
    /// `v a / nu`.
    pub reynolds: f64,
    /// The sphere's particles.
    pub sphere_particles: usize,
}

/// The particles of a run, for an observer (2D channel or 3D cases).
pub enum Particles<'a> {
    /// The 2D Poiseuille channel.
    Plane(&'a Sph<2>),
    /// The 3D cases.
    Space(&'a Sph<3>),
}

/// What a case run reports while it runs: every step's particles (for snapshots) and
/// its progress.
pub trait RunObserver {
    /// After every step.
    fn step(&mut self, particles: Particles<'_>);
    /// After every sample: the fraction of the run's simulated time done, and the
    /// steps so far.
    fn progress(&mut self, fraction: f64, steps: usize);
}

/// An observer that ignores everything.
pub struct Quiet;

impl RunObserver for Quiet {
    fn step(&mut self, _: Particles<'_>) {}
    fn progress(&mut self, _: f64, _: usize) {}
}

/// Why a case run failed.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The particles could not be laid out.
    #[error("SPH set-up: {0}")]
    Setup(SphError),
    /// The run stopped (density error, non-finite values, a collapsed step).
    #[error("{0}")]
    Run(#[from] SphError),
}

impl CaseRun {
    /// The counters of a finished run with its error, series and profile.
    #[allow(clippy::too_many_arguments)]
    fn of<const D: usize>(
        sph: &Sph<D>,
        n: usize,
        wall_s: f64,
        error: f64,
        outside: usize,
        series: Vec<Triple>,
        profile: Vec<Triple>,
        reduced_wall_s: Option<f64>,
    ) -> Self {
        CaseRun {
            particles_across: n,
            fluid_particles: sph.n_fluid(),
            wall_particles: sph.wall_x.len(),
            steps: sph.stats.steps,
            wall_s,
            particle_updates_per_s: (sph.n_fluid() * sph.stats.steps) as f64 / wall_s,
            error,
            max_density_error: sph.stats.max_density_error,
            max_particles_outside: outside,
            series,
            profile,
            vtk_files: 0,
            reduced_wall_s,
            cupula: Vec::new(),
            cupula_error: None,
            dx_m: Some(sph.params.dx_m),
            c0_m_s: Some(sph.params.c0_m_s),
            settling: None,
        }
    }
}

/// Axial velocity across the section at azimuth 0 (`side = 1`, the `x > 0` half-plane)
/// or pi (`side = -1`) in the plane `z = 0`: `(r - R, v_phi, reference(r - R))`, sorted
/// by `r - R`.
fn section_profile(
    sph: &Sph<3>,
    major_radius_m: f64,
    side: f64,
    reference: impl Fn(f64) -> f64,
) -> Vec<Triple> {
    let dx = sph.params.dx_m;
    let mut pts: Vec<Triple> = sph
        .x
        .iter()
        .zip(&sph.v)
        .filter(|(x, _)| side * x[0] > 0.0 && x[1].abs() < dx && x[2].abs() < dx)
        .map(|(x, v)| {
            let r = side * x[0] - major_radius_m;
            (r, side * v[1], reference(r))
        })
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts
}

/// The sample times of a run: `samples` equal steps to `t_end`, and 0.
fn sample_times(t_end: f64, samples: usize) -> Vec<f64> {
    (0..=samples)
        .map(|k| t_end * k as f64 / samples as f64)
        .collect()
}

/// Runs case `case` of table `spec` at resolution `n`, telling `obs` every step and
/// sample.
pub fn run(
    spec: &SphSpec,
    case: &Case,
    n: usize,
    obs: &mut dyn RunObserver,
) -> Result<CaseRun, CaseError> {
    let t0 = Instant::now();
    let r = Runner {
        spec,
        t_end: case.t_end_s(spec),
        samples: spec.samples.max(1),
        n,
        t0,
    };
    match case {
        Case::Channel(c) => r.channel(c, obs),
        Case::Profile { torus, profile } => r.profile_torus(torus, *profile, obs),
        Case::Canal {
            canal,
            profile,
            cupula,
            gauge,
        } => r.canal(canal, *profile, cupula, *gauge, obs),
        Case::Settling(st) => r.settling(st, obs),
        Case::Torus {
            torus,
            omega_rad_s,
            inertial: true,
        } => r.torus_inertial(torus, *omega_rad_s, obs),
        Case::Torus {
            torus, omega_rad_s, ..
        } => r.torus_rotating(torus, *omega_rad_s, obs),
    }
}

/// What every case's run needs.
struct Runner<'a> {
    spec: &'a SphSpec,
    t_end: f64,
    samples: usize,
    n: usize,
    t0: Instant,
}

impl Runner<'_> {
    fn elapsed(&self) -> f64 {
        self.t0.elapsed().as_secs_f64()
    }

    /// Plane Poiseuille start-up: the centreline speed at each sample and the profile
    /// across the channel at the end, against the series solution.
    fn channel(&self, c: &Channel, obs: &mut dyn RunObserver) -> Result<CaseRun, CaseError> {
        let (n, t_end) = (self.n, self.t_end);
        let mut sph = c
            .sph(n, 4, self.spec.mach_factor)
            .map_err(CaseError::Setup)?;
        let f = c.force_mps2;
        let body = move |_t: f64, _x: &[f64; 2], _v: &[f64; 2]| [f, 0.0];
        let d = c.width_m;
        let (mut series, mut outside) = (Vec::new(), 0usize);
        for k in 1..=self.samples {
            let target = t_end * k as f64 / self.samples as f64;
            sph.run_until(&body, target, |s| {
                let out =
                    s.x.iter()
                        .filter(|x| x[1] < -0.5 * s.params.dx_m || x[1] > d + 0.5 * s.params.dx_m)
                        .count();
                outside = outside.max(out);
                obs.step(Particles::Plane(s));
            })?;
            // Centreline speed: particles in the middle row.
            let dx = sph.params.dx_m;
            let (mut s, mut m) = (0.0, 0usize);
            for (x, v) in sph.x.iter().zip(&sph.v) {
                if (x[1] - 0.5 * d).abs() < dx {
                    s += v[0];
                    m += 1;
                }
            }
            series.push((sph.t_s, s / m.max(1) as f64, c.velocity(0.5 * d, sph.t_s)));
            obs.progress(target / t_end, sph.stats.steps);
        }
        let mut rows: Vec<(f64, f64, usize)> = vec![(0.0, 0.0, 0); n];
        for (x, v) in sph.x.iter().zip(&sph.v) {
            let j = ((x[1] / d * n as f64).floor().max(0.0) as usize).min(n - 1);
            rows[j].1 += v[0];
            rows[j].2 += 1;
        }
        let profile = rows
            .iter()
            .enumerate()
            .map(|(j, r)| {
                let y = (j as f64 + 0.5) * d / n as f64;
                (y, r.1 / r.2.max(1) as f64, c.velocity(y, sph.t_s))
            })
            .collect();
        let error = c.l2_error(&sph);
        Ok(CaseRun::of(
            &sph,
            n,
            self.elapsed(),
            error,
            outside,
            series,
            profile,
            None,
        ))
    }

    /// The largest |head angular velocity| of a profile over the run, rad/s.
    fn peak_rate(&self, profile: Profile) -> f64 {
        (0..=100)
            .map(|k| profile.rate_rad_s(self.t_end * k as f64 / 100.0).abs())
            .fold(0.0, f64::max)
    }

    /// The torus under the thesis' profile in the rotating frame: the discharge at
    /// each sample against the reduced axisymmetric model.
    fn profile_torus(
        &self,
        torus: &Torus,
        profile: Profile,
        obs: &mut dyn RunObserver,
    ) -> Result<CaseRun, CaseError> {
        let (n, t_end, nu) = (self.n, self.t_end, self.spec.nu_m2_s);
        let dx = 2.0 * torus.tube_radius_m / n as f64;
        // The fluid starts at rest in the canal; c0 from the largest wall speed.
        let c0 = self.spec.mach_factor
            * self.peak_rate(profile)
            * (torus.major_radius_m + torus.tube_radius_m);
        let mut sph = torus.filled(dx, nu, c0).map_err(CaseError::Setup)?;
        let body = move |t: f64, x: &[f64; 3], v: &[f64; 3]| {
            rotating_frame(profile.rate_rad_s(t), profile.accel_rad_s2(t), x, v)
        };
        let times = sample_times(t_end, self.samples);
        let tr = Instant::now();
        let reduced = reduced_discharge(torus, nu, &|t| profile.accel_rad_s2(t), &times, 1e-5);
        let reduced_wall_s = tr.elapsed().as_secs_f64();
        let scale = reduced.iter().map(|q| q.abs()).fold(0.0, f64::max);
        let (mut worst, mut outside): (f64, usize) = (0.0, 0);
        let mut series = vec![(0.0, 0.0, 0.0)];
        for k in 1..=self.samples {
            sph.run_until(&body, times[k], |s| {
                outside = outside.max(torus.outside(s, 0.5 * dx));
                obs.step(Particles::Space(s));
            })?;
            let q = torus.discharge(&sph, 0.0);
            worst = worst.max((q - reduced[k]).abs() / scale);
            series.push((sph.t_s, q, reduced[k]));
            obs.progress(times[k] / t_end, sph.stats.steps);
        }
        // No reference profile for the reduced model (it gives the discharge only).
        let pts = section_profile(&sph, torus.major_radius_m, 1.0, |_| f64::NAN);
        Ok(CaseRun::of(
            &sph,
            n,
            self.elapsed(),
            worst,
            outside,
            series,
            pts,
            Some(reduced_wall_s),
        ))
    }

    /// The canal ring with its ampulla sealed by the cupula under the thesis' profile:
    /// the discharge at S1 and the cupula's volume displacement against the lumped
    /// model on the same ring.
    fn canal(
        &self,
        canal: &Canal,
        profile: Profile,
        cupula: &CupulaParams,
        gauge: Gauge,
        obs: &mut dyn RunObserver,
    ) -> Result<CaseRun, CaseError> {
        let (n, t_end, nu) = (self.n, self.t_end, self.spec.nu_m2_s);
        let dx = canal.spacing_for(n);
        let big_r = canal.dims.major_radius_m;
        let c0 =
            self.spec.mach_factor * self.peak_rate(profile) * (big_r + canal.dims.ampulla_radius_m);
        let mut sph = canal.filled(dx, nu, c0).map_err(CaseError::Setup)?;
        let rho = sph.params.rho0_kg_m3;
        let k = cupula.stiffness();
        let mut cu = SealingCupula::new(k, dx, rho);
        let times = sample_times(t_end, self.samples);
        let tr = Instant::now();
        let sys = canal.lumped(rho, nu * rho, k);
        let reduced = lumped_response(canal, &sys, rho, &|t| profile.accel_rad_s2(t), &times, 1e-4);
        let reduced_wall_s = tr.elapsed().as_secs_f64();
        let width = 4.0 * dx;
        let q_scale = reduced.iter().map(|x| x[1].abs()).fold(0.0, f64::max);
        let v_scale = reduced.iter().map(|x| x[0].abs()).fold(0.0, f64::max);
        let (mut worst_q, mut worst_v, mut outside): (f64, f64, usize) = (0.0, 0.0, 0);
        let mut series = vec![(0.0, 0.0, 0.0)];
        let mut cupula_series = vec![(0.0, 0.0, 0.0)];
        let dt0 = sph.time_step().max(1e-300);
        for k in 1..=self.samples {
            while sph.t_s < times[k] * (1.0 - 1e-12) {
                let c = cu;
                let body = move |t: f64, x: &[f64; 3], v: &[f64; 3]| {
                    canal.body_force(
                        gauge,
                        profile.rate_rad_s(t),
                        profile.accel_rad_s2(t),
                        &c,
                        x,
                        v,
                    )
                };
                let dt = sph.step(&body, times[k] - sph.t_s)?;
                if dt < 1e-12 * dt0 && sph.t_s < times[k] * (1.0 - 1e-9) {
                    return Err(SphError::StepCollapsed {
                        t_s: sph.t_s,
                        dt_s: dt,
                    }
                    .into());
                }
                cu.advance(&sph, dt);
                outside = outside.max(canal.outside(&sph, 0.5 * dx));
                obs.step(Particles::Space(&sph));
            }
            // S1: opposite the cupula, in the duct.
            let q = section_discharge(&sph, std::f64::consts::PI, width);
            worst_q = worst_q.max((q - reduced[k][1]).abs() / q_scale);
            worst_v = worst_v.max((cu.volume_m3 - reduced[k][0]).abs() / v_scale);
            series.push((sph.t_s, q, reduced[k][1]));
            cupula_series.push((sph.t_s, cu.volume_m3, reduced[k][0]));
            obs.progress(times[k] / t_end, sph.stats.steps);
        }
        // The reduced model's discharge as a quasi-steady Poiseuille profile in the duct.
        let a = canal.dims.duct_radius_m;
        let q_end = reduced[self.samples][1];
        let pts = section_profile(&sph, big_r, -1.0, |r| {
            2.0 * q_end / (std::f64::consts::PI * a * a) * (1.0 - (r / a).powi(2)).max(0.0)
        });
        let mut r = CaseRun::of(
            &sph,
            n,
            self.elapsed(),
            worst_q,
            outside,
            series,
            pts,
            Some(reduced_wall_s),
        );
        r.cupula = cupula_series;
        r.cupula_error = Some(worst_v);
        Ok(r)
    }

    /// The settling otoconium: its speed against the wall-corrected Stokes speed, and
    /// the axial velocity across the tube at its height at the end.
    fn settling(&self, st: &Settling, obs: &mut dyn RunObserver) -> Result<CaseRun, CaseError> {
        let t_run = self.t_end;
        let mut profile = Vec::new();
        let run = st.run(self.n, Some(t_run), |sph, state| {
            obs.step(Particles::Space(sph));
            if state.t_s >= t_run * (1.0 - 1e-9) {
                let dx = sph.params.dx_m;
                let c = state.centre_m;
                profile = sph
                    .x
                    .iter()
                    .zip(&sph.v)
                    .filter(|(x, _)| (x[2] - c[2]).abs() < dx && x[1].abs() < dx)
                    .map(|(x, v)| (x[0], v[2], f64::NAN))
                    .collect();
                profile.sort_by(|a, b| a.0.total_cmp(&b.0));
            }
            obs.progress(state.t_s / t_run, sph.stats.steps);
        })?;
        let wall_s = self.elapsed();
        // Every step is a sample; keep about 200 rows.
        let every = (run.series.len() / 200).max(1);
        let series = run
            .series
            .iter()
            .enumerate()
            .filter(|(i, _)| i % every == 0 || *i + 1 == run.series.len())
            .map(|(_, s)| (s.t_s, s.speed_m_s, s.reference_m_s))
            .collect();
        Ok(CaseRun {
            particles_across: self.n,
            fluid_particles: run.n_fluid,
            wall_particles: run.n_tube_walls + run.n_sphere,
            steps: run.steps,
            wall_s,
            particle_updates_per_s: (run.n_fluid * run.steps) as f64 / wall_s,
            error: run.relative_error.abs(),
            max_density_error: run.max_density_error,
            max_particles_outside: run.escaped,
            series,
            profile,
            vtk_files: 0,
            reduced_wall_s: None,
            cupula: Vec::new(),
            cupula_error: None,
            dx_m: Some(run.lattice.dx_m),
            c0_m_s: Some(run.lattice.c0_m_s),
            settling: Some(SettlingSummary {
                terminal_m_s: run.terminal_m_s,
                reference_m_s: run.lattice.reference_m_s,
                signed_error: run.relative_error,
                sphere_radius_m: run.lattice.sphere_radius_m,
                wall_factor: run.lattice.wall_factor,
                drift: run.drift,
                reynolds: run.reynolds,
                sphere_particles: run.n_sphere,
            }),
        })
    }

    /// The torus spin-up with turning walls and the fluid at rest (inertial frame):
    /// the discharge relative to the tube against the Bessel series.
    fn torus_inertial(
        &self,
        torus: &Torus,
        w: f64,
        obs: &mut dyn RunObserver,
    ) -> Result<CaseRun, CaseError> {
        let (n, t_end, nu) = (self.n, self.t_end, self.spec.nu_m2_s);
        let dx = 2.0 * torus.tube_radius_m / n as f64;
        let (mut sph, initial) = torus
            .spin_up_inertial(dx, nu, w, self.spec.mach_factor)
            .map_err(CaseError::Setup)?;
        let q0 = torus.spin_up_discharge(w, nu, 0.0).abs();
        // Positions and velocities relative to the turning tube, in its own frame.
        let in_tube = |s: &Sph<3>, i: usize| -> ([f64; 3], [f64; 3]) {
            let (sn, cs) = (-w * s.t_s).sin_cos();
            let (x, v) = (s.x[i], s.v[i]);
            let rel = [v[0] + w * x[1], v[1] - w * x[0], v[2]];
            (
                [cs * x[0] - sn * x[1], sn * x[0] + cs * x[1], x[2]],
                [cs * rel[0] - sn * rel[1], sn * rel[0] + cs * rel[1], rel[2]],
            )
        };
        let leaks = |s: &Sph<3>| {
            (0..s.n_fluid())
                .filter(|&i| torus.tube_distance(&in_tube(s, i).0) > torus.tube_radius_m + 0.5 * dx)
                .count()
        };
        let (mut worst, mut outside, mut theta): (f64, usize, f64) = (0.0, 0, 0.0);
        let mut series = vec![(
            0.0,
            torus.relative_mean_discharge(&sph, w),
            torus.spin_up_discharge(w, nu, 0.0),
        )];
        for k in 1..=self.samples {
            let target = t_end * k as f64 / self.samples as f64;
            Torus::run_inertial(&mut sph, &initial, &|_| w, &mut theta, target, |s| {
                outside = outside.max(leaks(s));
                obs.step(Particles::Space(s));
            })?;
            let q = torus.relative_mean_discharge(&sph, w);
            let qa = torus.spin_up_discharge(w, nu, sph.t_s);
            worst = worst.max((q - qa).abs() / q0);
            series.push((sph.t_s, q, qa));
            obs.progress(target / t_end, sph.stats.steps);
        }
        let t_end_run = sph.t_s;
        let mut pts: Vec<Triple> = (0..sph.n_fluid())
            .map(|i| in_tube(&sph, i))
            .filter(|(x, _)| x[0] > 0.0 && x[1].abs() < dx && x[2].abs() < dx)
            .map(|(x, v)| {
                let r = x[0] - torus.major_radius_m;
                (r, v[1], torus.spin_up_velocity(w, nu, r.abs(), t_end_run))
            })
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(CaseRun::of(
            &sph,
            n,
            self.elapsed(),
            worst,
            outside,
            series,
            pts,
            None,
        ))
    }

    /// The torus spin-up in the rotating frame: the discharge against the Bessel
    /// series.
    fn torus_rotating(
        &self,
        torus: &Torus,
        w: f64,
        obs: &mut dyn RunObserver,
    ) -> Result<CaseRun, CaseError> {
        let (n, t_end, nu) = (self.n, self.t_end, self.spec.nu_m2_s);
        let dx = 2.0 * torus.tube_radius_m / n as f64;
        let mut sph = torus
            .spin_up(dx, nu, w, self.spec.mach_factor)
            .map_err(CaseError::Setup)?;
        let body = move |_t: f64, x: &[f64; 3], v: &[f64; 3]| rotating_frame(w, 0.0, x, v);
        let q0 = torus.spin_up_discharge(w, nu, 0.0).abs();
        let (mut worst, mut outside): (f64, usize) = (0.0, 0);
        let mut series = vec![(
            0.0,
            torus.mean_discharge(&sph),
            torus.spin_up_discharge(w, nu, 0.0),
        )];
        for k in 1..=self.samples {
            let target = t_end * k as f64 / self.samples as f64;
            sph.run_until(&body, target, |s| {
                outside = outside.max(torus.outside(s, 0.5 * dx));
                obs.step(Particles::Space(s));
            })?;
            let q = torus.mean_discharge(&sph);
            let qa = torus.spin_up_discharge(w, nu, sph.t_s);
            worst = worst.max((q - qa).abs() / q0);
            series.push((sph.t_s, q, qa));
            obs.progress(target / t_end, sph.stats.steps);
        }
        let t_end_run = sph.t_s;
        let pts = section_profile(&sph, torus.major_radius_m, 1.0, |r| {
            torus.spin_up_velocity(w, nu, r.abs(), t_end_run)
        });
        Ok(CaseRun::of(
            &sph,
            n,
            self.elapsed(),
            worst,
            outside,
            series,
            pts,
            None,
        ))
    }
}

/// A case's measured quantity in words, with its unit and scale for tables, and the
/// position of its profile.
pub struct Quantity {
    /// `centreline velocity`, `discharge`, ...
    pub what: &'static str,
    /// The unit of the table columns.
    pub unit: &'static str,
    /// From SI to `unit`.
    pub scale: f64,
    /// The profile's position column.
    pub position: &'static str,
    /// File stem of the series (`centreline`, `discharge`, `settling`).
    pub file: &'static str,
    /// What [`CaseRun::error`] measures.
    pub error_metric: &'static str,
}

impl Case {
    /// What this case measures.
    pub fn quantity(&self) -> Quantity {
        match self {
            Case::Channel(_) => Quantity {
                what: "centreline velocity",
                unit: "mm/s",
                scale: 1e3,
                position: "y (mm)",
                file: "centreline",
                error_metric: "relative L2 velocity error at the end",
            },
            Case::Torus { .. } => Quantity {
                what: "discharge",
                unit: "nl/s",
                scale: 1e12,
                position: "r - R (mm)",
                file: "discharge",
                error_metric: "largest discharge error / |Q(0)|",
            },
            Case::Profile { .. } => Quantity {
                what: "discharge",
                unit: "nl/s",
                scale: 1e12,
                position: "r - R (mm)",
                file: "discharge",
                error_metric: REDUCED_METRIC,
            },
            Case::Canal { .. } => Quantity {
                what: "discharge at S1",
                unit: "nl/s",
                scale: 1e12,
                position: "r - R at S1 (mm)",
                file: "discharge",
                error_metric: REDUCED_METRIC,
            },
            Case::Settling(_) => Quantity {
                what: "settling speed",
                unit: "um/s",
                scale: 1e6,
                position: "x across the tube (mm)",
                file: "settling",
                error_metric: "|terminal settling speed / wall-corrected Stokes speed - 1| \
                               (fluid particles outside: escaped the tube or inside the \
                               sphere)",
            },
        }
    }
}

const REDUCED_METRIC: &str =
    "largest difference of the S1 discharge from the reduced model / its largest |Q|";

/// One row of an SPH convergence study (error against run time over resolutions).
#[derive(Clone, Debug)]
pub struct ConvergenceRow {
    /// The run.
    pub run: CaseRun,
    /// Observed order from the previous resolution, when both errors are positive.
    pub observed_order: Option<f64>,
}

/// Runs every resolution `levels` (or the scene's own resolution) of a case, with the
/// observed order of each error from the one before: the spacing goes as `1 / n`, or as
/// `n^(-1/3)` for the canal's particle counts.
pub fn convergence(
    spec: &SphSpec,
    case: &Case,
    levels: &[usize],
    obs: &mut dyn RunObserver,
) -> Result<Vec<ConvergenceRow>, CaseError> {
    let per_spacing = if matches!(case, Case::Canal { .. }) {
        1.0 / 3.0
    } else {
        1.0
    };
    let mut rows: Vec<ConvergenceRow> = Vec::new();
    let mut prev: Option<(usize, f64)> = None;
    for &n in levels {
        let run = run(spec, case, n, obs)?;
        let observed_order = prev
            .filter(|(np, ep)| *np < n && *ep > 0.0 && run.error > 0.0)
            .map(|(np, ep)| (ep / run.error).ln() / (per_spacing * (n as f64 / np as f64).ln()));
        prev = Some((n, run.error));
        rows.push(ConvergenceRow {
            run,
            observed_order,
        });
    }
    Ok(rows)
}
