//! An otoconium settling along the axis of a sealed tube (the canal duct), two-way
//! coupled to the SPH fluid, against the wall-corrected Stokes speed
//! `v = (rho_p - rho_f) V g / (6 pi mu a lambda_w(a / R_c))` with Bohlin's (1960) wall
//! factor [`wall_factor`] (Happel & Brenner 1965, sec. 7-4).
//!
//! Set-up: a cubic lattice of spacing `dx = 2 a_p / n` (`n` particles across the sphere's
//! diameter). The sphere is the lattice points within `a_p` of its centre, made a
//! `RigidBody` of wall particles; the fluid fills the tube `rho_xy < R_c`, `|z| < H`
//! (`H` about `a_p` plus the cap gap) around it, at rest; fixed dummy walls three
//! spacings thick close the tube and its caps. The reference uses the volume-equivalent
//! radius of the sphere's particles, `a = (3 N_s dx^3 / (4 pi))^(1/3)`, and the nominal
//! tube radius `R_c`.
//!
//! Reduced gravity: the fluid feels no gravity (its hydrostatic pressure, which only
//! balances gravity in an incompressible fluid, is removed) and the sphere is driven by
//! its submerged weight `(rho_p - rho_f) V g` along `-z` plus the fluid's load; its mass
//! is the full `rho_p V`. The sphere translates in all three components (the lateral ones
//! stay at zero by symmetry); it does not rotate, and the torque on it, zero by symmetry
//! on the axis, is reported. At density ratio 2.7 the explicit coupling (the body's
//! acceleration from the last rate evaluation) is stable: the added mass `rho_f V / 2`
//! is a fifth of the body's.
//!
//! Sound speed: in the sealed tube the back flow around the sphere needs a pressure
//! difference `dp ~ F / (pi R_c^2)` (F the drag) between the halves of the tube, and
//! building it compresses the fluid below the sphere (and expands it above) by
//! `dp / (2 c0^2)`. Until that mass `pi R_c^2 L dp / (4 c0^2)` (L the tube length) has been
//! carried across by the sphere's displacement `rho pi a^2 dz`, the sphere settles too
//! fast: the excess displacement is `dz = 1.5 L lambda_w nu v / (a c0^2)`, so the
//! compressibility transient lasts `tau_c = 1.5 L lambda_w nu / (a c0^2)` (measured:
//! at `c0 = 2 nu / h` and 4 particles across, a 70 % overshoot decaying over about one
//! viscous time `R_c^2 / nu`). `c0` is chosen so that `tau_c` is
//! `compressibility_time_viscous` viscous times, and not below `2 nu / h`, where the
//! acoustic step `0.25 h / c0` reaches the viscous step `0.125 h^2 / nu` (a lower `c0`
//! gains nothing). At the defaults `c0` is about 0.9 m/s, over 2000 times the settling
//! speed, and the density error stays below 0.05 %.

use super::solver::{RigidBody, SetupError, Sph, SphError, SphParams};
use crate::otoconia::{wall_factor, Fluid, OtoconiumParams};
use std::f64::consts::PI;
use std::ops::Range;

/// Layers of fixed wall particles behind the tube's surfaces (the support is `2 h = 3
/// dx` at the default `h / dx = 1.5`).
const WALL_LAYERS: usize = 3;

/// The physical set-up and the run's length. `Copy`; [`Default`] is the largest
/// otoconium in a narrow duct.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settling {
    /// Nominal sphere radius `a_p`, m: the sphere is the lattice points closer than this
    /// to its centre. Default 15 um (the largest otoconia, 30 um across; REFERENCE
    /// section 4).
    pub sphere_radius_m: f64,
    /// Tube radius `R_c`, m. Default 50 um, so `k = a_p / R_c = 0.3`.
    pub tube_radius_m: f64,
    /// Gap between the sphere's surface and each cap, m. Default 100 um (`2 R_c`; a
    /// sphere's disturbance in a tube decays along it like `exp(-4.47 z / R_c)`, Happel
    /// & Brenner 1965 sec. 7-4).
    pub cap_gap_m: f64,
    /// Sphere density, kg/m^3. Default 2700 (calcite).
    pub sphere_density_kg_m3: f64,
    /// The endolymph (density 1000 kg/m^3, viscosity 0.85 mPa s).
    pub fluid: Fluid,
    /// Gravity along `-z`, m/s^2. Default standard gravity.
    pub gravity_mps2: f64,
    /// Duration of the compressibility transient `tau_c` in viscous times `R_c^2 / nu`,
    /// which sets `c0` (see the module doc). Default 0.02.
    pub compressibility_time_viscous: f64,
    /// Run length in viscous times of the tube, `t_end = duration R_c^2 / nu`. Default
    /// 0.6: the slowest tube mode decays as `exp(-5.78 nu t / R_c^2)`, to 7 % at the
    /// start of the averaging window (0.45) and 3 % at its end; measured, the mean over
    /// the last quarter differs by 0.1 % from the quarter before at 4 and 6 across.
    pub duration_viscous_times: f64,
    /// The terminal speed is the time-weighted mean settling speed over this last
    /// fraction of the run. Default 0.25.
    pub averaging_fraction: f64,
    /// Rayon over particles (results are identical either way). Default true.
    pub parallel: bool,
}

impl Default for Settling {
    fn default() -> Self {
        Settling {
            sphere_radius_m: 15e-6,
            tube_radius_m: 50e-6,
            cap_gap_m: 100e-6,
            sphere_density_kg_m3: crate::constants::OTOCONIA_DENSITY_KG_M3,
            fluid: Fluid::default(),
            gravity_mps2: crate::constants::STANDARD_GRAVITY_MPS2,
            compressibility_time_viscous: 0.02,
            duration_viscous_times: 0.6,
            averaging_fraction: 0.25,
            parallel: true,
        }
    }
}

/// What one resolution of the set-up is (from `Settling::sph`).
#[derive(Clone, Debug, PartialEq)]
pub struct SettlingLattice {
    /// Particles across the sphere's diameter.
    pub n_across: usize,
    /// Lattice spacing, m.
    pub dx_m: f64,
    /// The fluid fills `|z| < half_length_m`, m.
    pub half_length_m: f64,
    /// The sphere's particles, indices into the walls.
    pub sphere_walls: Range<usize>,
    /// Volume-equivalent sphere radius `(3 N_s dx^3 / (4 pi))^(1/3)`, m.
    pub sphere_radius_m: f64,
    /// Area-equivalent radius of the fluid's lattice section far from the sphere
    /// (for comparison with the nominal `R_c` the reference uses), m.
    pub tube_section_radius_m: f64,
    /// `lambda_w(a / R_c)`.
    pub wall_factor: f64,
    /// Wall-corrected Stokes speed, m/s.
    pub reference_m_s: f64,
    /// Submerged weight `(rho_p - rho_f) V g`, N.
    pub submerged_weight_n: f64,
    /// Sound speed, m/s.
    pub c0_m_s: f64,
    /// Run length, s.
    pub t_end_s: f64,
}

/// The sphere after one step (passed to the `each` callback of [`Settling::run`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettlingState {
    /// Time at the end of the step, s.
    pub t_s: f64,
    /// Settling speed `-v_z`, m/s.
    pub speed_m_s: f64,
    /// Sphere velocity, m/s.
    pub v_m_s: [f64; 3],
    /// Sphere centre, m.
    pub centre_m: [f64; 3],
    /// Hydrodynamic force, N.
    pub fluid_force_n: [f64; 3],
    /// Hydrodynamic torque about the centre, N m.
    pub fluid_torque_nm: [f64; 3],
}

/// One sample of the settling time series.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettlingSample {
    /// Time, s.
    pub t_s: f64,
    /// Settling speed `-v_z`, m/s.
    pub speed_m_s: f64,
    /// Wall-corrected Stokes speed, m/s.
    pub reference_m_s: f64,
}

/// A finished settling run.
#[derive(Clone, Debug, PartialEq)]
pub struct SettlingRun {
    /// The particle lattice and the reference values it was compared with.
    pub lattice: SettlingLattice,
    /// Fluid particles.
    pub n_fluid: usize,
    /// Fixed wall particles (tube and caps).
    pub n_tube_walls: usize,
    /// The sphere's particles.
    pub n_sphere: usize,
    /// Time steps taken.
    pub steps: usize,
    /// One sample per step.
    pub series: Vec<SettlingSample>,
    /// Time-weighted mean settling speed over the last `averaging_fraction` of the
    /// run, m/s.
    pub terminal_m_s: f64,
    /// `terminal / reference - 1`.
    pub relative_error: f64,
    /// The same mean over the window before the last, relative to the terminal speed,
    /// `(terminal - previous) / terminal`: how much the transient still moves the
    /// estimate.
    pub drift: f64,
    /// Largest `|rho / rho0 - 1|`.
    pub max_density_error: f64,
    /// Most fluid particles at any step more than `dx / 2` outside the tube or its caps
    /// or more than `dx / 2` inside the sphere's volume-equivalent surface.
    pub escaped: usize,
    /// Largest distance of the sphere's centre from the axis, m.
    pub max_off_axis_m: f64,
    /// Largest `|torque|` on the sphere, N m.
    pub max_torque_nm: f64,
    /// Reynolds number `v a / nu` at the terminal speed.
    pub reynolds: f64,
}

impl Settling {
    /// Kinematic viscosity, m^2/s.
    pub(crate) fn nu_m2_s(&self) -> f64 {
        self.fluid.viscosity_pa_s / self.fluid.density_kg_m3
    }

    fn check(&self, n_across: usize) -> Result<(), SphError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let s = self;
        if n_across < 2 {
            return Err(SphError::Setup(SetupError::SphereTooCoarse { n_across }));
        }
        if !(pos(s.sphere_radius_m) && pos(s.tube_radius_m) && pos(s.cap_gap_m)) {
            return Err(SphError::Setup(SetupError::SettlingSizes {
                sphere_radius_m: s.sphere_radius_m,
                tube_radius_m: s.tube_radius_m,
                cap_gap_m: s.cap_gap_m,
            }));
        }
        let k = s.sphere_radius_m / s.tube_radius_m;
        if k >= 0.6 {
            return Err(SphError::Setup(SetupError::SphereTooWide { ratio: k }));
        }
        if !(pos(s.sphere_density_kg_m3)
            && pos(s.fluid.density_kg_m3)
            && pos(s.fluid.viscosity_pa_s)
            && pos(s.gravity_mps2)
            && s.sphere_density_kg_m3 > s.fluid.density_kg_m3)
        {
            return Err(SphError::Setup(SetupError::SettlingPhysics {
                sphere_density_kg_m3: s.sphere_density_kg_m3,
                fluid_density_kg_m3: s.fluid.density_kg_m3,
                viscosity_pa_s: s.fluid.viscosity_pa_s,
                gravity_mps2: s.gravity_mps2,
            }));
        }
        if !(pos(s.compressibility_time_viscous) && pos(s.duration_viscous_times)) {
            return Err(SphError::Setup(SetupError::SettlingTimes {
                compressibility: s.compressibility_time_viscous,
                duration: s.duration_viscous_times,
            }));
        }
        if !(s.averaging_fraction > 0.0 && s.averaging_fraction <= 0.5) {
            return Err(SphError::Setup(SetupError::AveragingFraction(
                s.averaging_fraction,
            )));
        }
        Ok(())
    }

    /// The SPH set-up at `n_across` particles across the sphere's diameter: fluid at rest,
    /// the sphere a [`RigidBody`] at rest (the last walls).
    pub(crate) fn sph(&self, n_across: usize) -> Result<(Sph<3>, SettlingLattice), SphError> {
        self.check(n_across)?;
        let (ap, rc) = (self.sphere_radius_m, self.tube_radius_m);
        let dx = 2.0 * ap / n_across as f64;
        // Lattice points at (i + off) dx: an even count across the sphere sits on cell
        // centres, an odd one on the points; the tube's axis is a symmetry axis of both.
        let off = if n_across % 2 == 0 { 0.5 } else { 0.0 };
        // The caps lie half a spacing beyond the last fluid layer: H = (m + off + 1/2) dx.
        let m = ((ap + self.cap_gap_m) / dx - off - 0.5).round().max(0.0);
        let half = (m + off + 0.5) * dx;
        let layers = WALL_LAYERS as f64 * dx;
        let (r_out, z_out) = (rc + layers, half + layers);
        let nr = (r_out / dx).ceil() as i64 + 1;
        let nz = (z_out / dx).ceil() as i64 + 1;
        let (mut fluid, mut walls, mut sphere) = (Vec::new(), Vec::new(), Vec::new());
        // The fluid's lattice section away from the sphere.
        let mut section = 0usize;
        for ky in -nr..=nr {
            for kx in -nr..=nr {
                let (x, y) = ((kx as f64 + off) * dx, (ky as f64 + off) * dx);
                if x * x + y * y < rc * rc {
                    section += 1;
                }
            }
        }
        for kz in -nz..=nz {
            let z = (kz as f64 + off) * dx;
            for ky in -nr..=nr {
                let y = (ky as f64 + off) * dx;
                for kx in -nr..=nr {
                    let x = (kx as f64 + off) * dx;
                    let rho = (x * x + y * y).sqrt();
                    if rho >= r_out || z.abs() >= z_out {
                        continue;
                    }
                    let p = [x, y, z];
                    if rho < rc && z.abs() < half {
                        if (x * x + y * y + z * z).sqrt() < ap {
                            sphere.push(p);
                        } else {
                            fluid.push(p);
                        }
                    } else {
                        walls.push(p);
                    }
                }
            }
        }
        let nu = self.nu_m2_s();
        let rho_f = self.fluid.density_kg_m3;
        let mut params = SphParams::new(dx, nu, 1.0);
        params.rho0_kg_m3 = rho_f;
        params.parallel = self.parallel;
        let volume = sphere.len() as f64 * dx.powi(3);
        let a = (3.0 * volume / (4.0 * PI)).cbrt();
        // tau_c = 1.5 L lambda_w nu / (a c0^2) = eps R_c^2 / nu (module doc).
        let lambda = wall_factor(a / rc);
        let c_tau =
            nu / rc * (1.5 * 2.0 * half * lambda / (a * self.compressibility_time_viscous)).sqrt();
        params.c0_m_s = c_tau.max(2.0 * nu / params.h_m());
        let otoconium = OtoconiumParams {
            radius_m: a,
            density_kg_m3: self.sphere_density_kg_m3,
            ..OtoconiumParams::default()
        };
        let weight = otoconium.force_n(&self.fluid, self.gravity_mps2);
        let lattice = SettlingLattice {
            n_across,
            dx_m: dx,
            half_length_m: half,
            sphere_walls: walls.len()..walls.len() + sphere.len(),
            sphere_radius_m: a,
            tube_section_radius_m: (section as f64 * dx * dx / PI).sqrt(),
            wall_factor: lambda,
            reference_m_s: otoconium.settling_velocity(&self.fluid, self.gravity_mps2, rc),
            submerged_weight_n: weight,
            c0_m_s: params.c0_m_s,
            t_end_s: self.duration_viscous_times * rc * rc / nu,
        };
        walls.extend_from_slice(&sphere);
        let v = vec![[0.0; 3]; fluid.len()];
        let pad = dx;
        let mut sph = Sph::new(
            params,
            fluid,
            v,
            walls,
            [-(r_out + pad), -(r_out + pad), -(z_out + pad)],
            [r_out + pad, r_out + pad, z_out + pad],
            [false; 3],
        )?;
        sph.set_rigid_body(RigidBody::at_rest(
            lattice.sphere_walls.clone(),
            self.sphere_density_kg_m3 * volume,
            [0.0, 0.0, -weight],
            [0.0; 3],
        ))?;
        Ok((sph, lattice))
    }

    /// Fluid particles more than `dx / 2` outside the tube or inside the sphere.
    fn escaped(&self, sph: &Sph<3>, lattice: &SettlingLattice, centre: &[f64; 3]) -> usize {
        let tol = 0.5 * lattice.dx_m;
        let (rc, half) = (self.tube_radius_m + tol, lattice.half_length_m + tol);
        let inner = lattice.sphere_radius_m - tol;
        sph.x
            .iter()
            .filter(|x| {
                let r2 = x[0] * x[0] + x[1] * x[1];
                let d: [f64; 3] = std::array::from_fn(|k| x[k] - centre[k]);
                let s2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                r2 > rc * rc || x[2].abs() > half || s2 < inner * inner
            })
            .count()
    }

    /// Settles the sphere from rest at `n_across` particles across its diameter until
    /// `t_end_s` (`None`: `duration_viscous_times R_c^2 / nu`), calling `each` after
    /// every step.
    pub fn run(
        &self,
        n_across: usize,
        t_end_s: Option<f64>,
        mut each: impl FnMut(&Sph<3>, &SettlingState),
    ) -> Result<SettlingRun, SphError> {
        let (mut sph, mut lattice) = self.sph(n_across)?;
        let t_end = t_end_s.unwrap_or(lattice.t_end_s);
        if !(t_end.is_finite() && t_end > 0.0) {
            return Err(SphError::Setup(SetupError::RunLength(t_end)));
        }
        lattice.t_end_s = t_end;
        let no_gravity = |_: f64, _: &[f64; 3], _: &[f64; 3]| [0.0; 3];
        let mut series = Vec::new();
        let mut dts = Vec::new();
        let (mut escaped, mut off_axis, mut torque) = (0usize, 0.0f64, 0.0f64);
        let dt0 = {
            sph.rates(&no_gravity)?;
            sph.time_step()
        };
        while sph.t_s < t_end * (1.0 - 1e-12) {
            let dt = sph.step(&no_gravity, t_end - sph.t_s)?;
            if dt < 1e-12 * dt0 && sph.t_s < t_end * (1.0 - 1e-9) {
                return Err(SphError::StepCollapsed {
                    t_s: sph.t_s,
                    dt_s: dt,
                });
            }
            let b = sph
                .rigid_body()
                .ok_or(SphError::Setup(SetupError::SphereMissing))?;
            let state = SettlingState {
                t_s: sph.t_s,
                speed_m_s: -b.v_m_s[2],
                v_m_s: b.v_m_s,
                centre_m: b.centre_m,
                fluid_force_n: b.load.force_n,
                fluid_torque_nm: b.load.torque_nm,
            };
            escaped = escaped.max(self.escaped(&sph, &lattice, &b.centre_m));
            off_axis = off_axis.max(b.centre_m[0].hypot(b.centre_m[1]));
            let tq = b.load.torque_nm;
            torque = torque.max((tq[0] * tq[0] + tq[1] * tq[1] + tq[2] * tq[2]).sqrt());
            series.push(SettlingSample {
                t_s: sph.t_s,
                speed_m_s: state.speed_m_s,
                reference_m_s: lattice.reference_m_s,
            });
            dts.push(dt);
            each(&sph, &state);
        }
        let f = self.averaging_fraction;
        let window_mean = |from: f64, to: f64| {
            let (mut s, mut w) = (0.0, 0.0);
            for (x, dt) in series.iter().zip(&dts) {
                if x.t_s > from && x.t_s <= to {
                    s += x.speed_m_s * dt;
                    w += dt;
                }
            }
            if w > 0.0 {
                s / w
            } else {
                f64::NAN
            }
        };
        let terminal = window_mean((1.0 - f) * t_end, t_end);
        let previous = window_mean((1.0 - 2.0 * f) * t_end, (1.0 - f) * t_end);
        let n_sphere = lattice.sphere_walls.len();
        Ok(SettlingRun {
            n_fluid: sph.n_fluid(),
            n_tube_walls: sph.wall_x.len() - n_sphere,
            n_sphere,
            steps: sph.stats.steps,
            terminal_m_s: terminal,
            relative_error: terminal / lattice.reference_m_s - 1.0,
            drift: (terminal - previous) / terminal,
            max_density_error: sph.stats.max_density_error,
            escaped,
            max_off_axis_m: off_axis,
            max_torque_nm: torque,
            reynolds: terminal * lattice.sphere_radius_m / self.nu_m2_s(),
            series,
            lattice,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settles_near_the_wall_corrected_stokes_speed_at_4_across() {
        // 4 particles across the sphere (a = 14.77 um volume-equivalent, k = 0.295):
        // measured +27.05 %, too fast: the kernel support (2h = 0.75 of the sphere's
        // diameter) hangs over the convex surface, so the no-slip coupling is too weak.
        // The error falls about as 0.5 (h / a)^2 (+11.7 % at 6 across; the example's
        // ladder). Bound: the measured value to within 1.5 points either way, so that
        // a change to the coupling that moves it shows up.
        let set = Settling::default();
        let run = set.run(4, None, |_, _| {}).unwrap();
        println!(
            "4 across: {} fluid, {} steps, terminal {:.2} um/s vs {:.2} um/s ({:+.2} %), drift \
             {:+.3} %, density error {:.2e}",
            run.n_fluid,
            run.steps,
            run.terminal_m_s * 1e6,
            run.lattice.reference_m_s * 1e6,
            100.0 * run.relative_error,
            100.0 * run.drift,
            run.max_density_error
        );
        assert_eq!(run.escaped, 0);
        assert!(run.max_density_error < 0.01, "{}", run.max_density_error);
        assert!(
            run.drift.abs() < 0.02,
            "transient not decayed: {}",
            run.drift
        );
        assert!(
            run.relative_error > 0.255 && run.relative_error < 0.285,
            "{}",
            run.relative_error
        );
        assert!(run.reynolds < 0.02, "{}", run.reynolds);
        // On the axis: no lateral motion or torque beyond rounding.
        assert!(run.max_off_axis_m < 1e-9 * run.lattice.dx_m);
        let r = run.lattice.sphere_radius_m;
        assert!(run.max_torque_nm < 1e-9 * run.lattice.submerged_weight_n * r);
        assert_eq!(run.series.len(), run.steps);
    }

    /// A sphere in a fully periodic box of fluid (no fixed walls): every fluid-fluid
    /// pair force is antisymmetric and the body's load is minus what its particles do to
    /// the fluid, so `sum m v + M V` changes by exactly `F_ext t` (to rounding).
    #[test]
    fn fluid_and_body_momentum_change_by_the_external_impulse() {
        let n = 12;
        let dx = 5e-6;
        let l = n as f64 * dx;
        let c = 0.5 * l;
        let (mut fluid, mut sphere) = (Vec::new(), Vec::new());
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    let p = [i, j, k].map(|q| (q as f64 + 0.5) * dx);
                    let r2: f64 = p.iter().map(|x| (x - c) * (x - c)).sum();
                    if r2 < (2.0 * dx) * (2.0 * dx) {
                        sphere.push(p);
                    } else {
                        fluid.push(p);
                    }
                }
            }
        }
        let u = 1e-3;
        let v: Vec<[f64; 3]> = fluid
            .iter()
            .map(|p| {
                let s = (2.0 * PI * p[2] / l).sin();
                let t = (2.0 * PI * p[0] / l).cos();
                [u * s, 0.3 * u * t, 0.2 * u * s * t]
            })
            .collect();
        let nu = 0.85e-6;
        let params = SphParams::new(dx, nu, 0.5);
        let ns = sphere.len();
        let mut sph = Sph::new(params, fluid, v, sphere, [0.0; 3], [l; 3], [true; 3]).unwrap();
        let mass = 2700.0 * ns as f64 * dx.powi(3);
        let f_ext = [2e-10, -1e-10, -3e-10];
        let mut body = RigidBody::at_rest(0..ns, mass, f_ext, [c; 3]);
        body.v_m_s = [-0.5 * u, 0.2 * u, 0.1 * u];
        sph.set_rigid_body(body).unwrap();
        let momentum = |s: &Sph<3>| -> [f64; 3] {
            let b = s.rigid_body().unwrap();
            std::array::from_fn(|k| {
                s.v.iter().map(|v| s.mass * v[k]).sum::<f64>() + b.mass_kg * b.v_m_s[k]
            })
        };
        let scale = |s: &Sph<3>| -> f64 {
            let b = s.rigid_body().unwrap();
            s.v.iter().map(|v| s.mass * norm3(v)).sum::<f64>() + b.mass_kg * norm3(&b.v_m_s)
        };
        let p0 = momentum(&sph);
        let no_force = |_: f64, _: &[f64; 3], _: &[f64; 3]| [0.0; 3];
        let load = sph.rates(&no_force).unwrap();
        assert_eq!(load, sph.rigid_body().unwrap().load);
        assert!(load.force_n.iter().any(|f| f.abs() > 0.0));
        for _ in 0..20 {
            sph.step(&no_force, 1.0).unwrap();
        }
        let p1 = momentum(&sph);
        let t = sph.t_s;
        let tol = 1e-10 * scale(&sph);
        let mut load_impulse = 0.0f64;
        for k in 0..3 {
            let change = p1[k] - p0[k];
            assert!(
                (change - f_ext[k] * t).abs() < tol,
                "axis {k}: momentum change {change:e} vs impulse {:e} (tolerance {tol:e})",
                f_ext[k] * t
            );
            load_impulse = load_impulse.max(sph.rigid_body().unwrap().load.force_n[k].abs() * t);
        }
        // The test is not vacuous: the fluid's load on the body is far above the
        // tolerance (it moves momentum between fluid and body).
        assert!(load_impulse > 1e3 * tol, "{load_impulse:e} vs {tol:e}");
    }

    fn norm3(v: &[f64; 3]) -> f64 {
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    }

    #[test]
    fn serial_and_parallel_settling_are_identical() {
        let set = Settling::default();
        let (mut a, _) = set.sph(4).unwrap();
        let (mut b, _) = set.sph(4).unwrap();
        b.params.parallel = false;
        let no_gravity = |_: f64, _: &[f64; 3], _: &[f64; 3]| [0.0; 3];
        for _ in 0..25 {
            a.step(&no_gravity, 1.0).unwrap();
            b.step(&no_gravity, 1.0).unwrap();
        }
        assert_eq!(a.x, b.x);
        assert_eq!(a.v, b.v);
        assert_eq!(a.rho, b.rho);
        assert_eq!(a.wall_x, b.wall_x);
        assert_eq!(a.rigid_body(), b.rigid_body());
        assert!(a.rigid_body().unwrap().v_m_s[2] < 0.0);
    }

    #[test]
    fn bad_set_ups_are_errors_that_say_what_to_do() {
        let set = Settling::default();
        let msg = |r: Result<(Sph<3>, SettlingLattice), SphError>| match r {
            Err(SphError::Setup(m)) => m.to_string(),
            Err(e) => panic!("expected a set-up error, got {e}"),
            Ok(_) => panic!("expected a set-up error"),
        };
        assert!(msg(set.sph(1)).contains("at least 2"));
        let wide = Settling {
            sphere_radius_m: 40e-6,
            ..set
        };
        assert!(msg(wide.sph(6)).contains("widen the tube"));
        let light = Settling {
            sphere_density_kg_m3: 900.0,
            ..set
        };
        assert!(msg(light.sph(6)).contains("denser than the fluid"));
        let window = Settling {
            averaging_fraction: 0.8,
            ..set
        };
        assert!(msg(window.sph(6)).contains("averaging fraction"));
        assert!(matches!(
            set.run(4, Some(-1.0), |_, _| {}),
            Err(SphError::Setup(_))
        ));
        // A rigid body outside the walls, or without mass.
        let (mut sph, lattice) = set.sph(4).unwrap();
        let nw = sph.wall_x.len();
        let e = sph
            .set_rigid_body(RigidBody::at_rest(nw - 2..nw + 5, 1.0, [0.0; 3], [0.0; 3]))
            .unwrap_err();
        assert!(e.to_string().contains("append the body's particles"), "{e}");
        let e = sph
            .set_rigid_body(RigidBody::at_rest(
                lattice.sphere_walls,
                0.0,
                [0.0; 3],
                [0.0; 3],
            ))
            .unwrap_err();
        assert!(e.to_string().contains("positive and finite"), "{e}");
    }
}
