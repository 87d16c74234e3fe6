//! The canal with its ampulla in SPH (thesis Contribution I): a closed ring of endolymph
//! whose lumen widens from the slender duct into the ampulla, sealed there by the
//! cupula, turned about the ring's axis and solved in the canal's rotating frame.
//!
//! ## Geometry
//!
//! The ring's centre line is the circle of radius `R` in the `x-y` plane about the `z`
//! axis (also the rotation axis). At azimuth `phi` (arc length `s = R phi` from the
//! cupula, which sits at `phi = 0`, the `x > 0` half of the `y = 0` plane) the lumen is
//! the disc of radius `r(|s|)` of `CanalDimensions::radius_at`: the ampulla radius at
//! the cupula, narrowing with a cosine taper to the duct radius over the ampulla length,
//! on both sides of the cupula (the thesis' ring is closed through the utricle, which
//! we fold into the ampulla bulb). Its volume is exactly `R int pi r^2 dphi` (the
//! centroid of each section lies on the centre line). The section S1 where the discharge
//! is reported is opposite the cupula, in the duct (`phi = pi`).
//!
//! ## The sealing cupula
//!
//! The cupula is an elastic diaphragm across the ampulla that moves with the endolymph:
//! its volume displacement `V` is the volume that has passed the cupula's section
//! (`dV/dt = sum_slab v_phi V_i / l`, the discharge averaged over a slab of thickness
//! `l = 4 dx` at the cupula), and it pushes back with the pressure jump `K V` of the
//! lumped cupula model ([`crate::cupula::CupulaParams::stiffness`], `K = R_duct / T_l`),
//! so the SPH flow and the reduced model share one cupula. The deflection is about a
//! micrometre, far below any particle spacing, so moving wall particles could not
//! represent it; the jump is imposed as a body force, in one of two gauges ([`Gauge`]):
//!
//! - [`Gauge::Slab`], the literal membrane: `-K V / (rho0 l)` along the canal on the
//!   fluid in the slab (its integral across the slab is the jump `K V`, as
//!   immersed-boundary methods impose a membrane), with the rotating frame's Euler,
//!   Coriolis and centrifugal forces where they act.
//! - [`Gauge::Duct`] (the default): the loop's two circulations, the Euler force's
//!   potential part `-alpha R^2 2 pi` and the cupula's `-K V / rho0`, spread along the
//!   ring in proportion to the lumen's Poiseuille resistance per unit angle, with
//!   Coriolis and the Euler force's rotational remainder where they act and no
//!   centrifugal force. For an incompressible fluid this differs from the slab by the
//!   gradient of a single-valued potential: the same flow, another pressure.
//!
//! ## Gravity and compressibility
//!
//! Gravity along the rotation axis (the thesis' set-up) only adds a hydrostatic pressure
//! to an incompressible flow with no free surface, so it is left out: at the sound
//! speeds used here its 12 Pa across the ampulla would compress the weakly compressible
//! fluid by several per cent.
//!
//! The gauge matters because of the fluid's artificial compressibility. Wherever the
//! incompressible endolymph would hold a pressure difference at once (the Euler force's
//! pressure gradient along the wide ampulla, the cupula's jump `K V`), the weakly
//! compressible one must first compress one side of the ampulla and expand the other,
//! which takes a volume flux through the cupula's section of order `V_ampulla dp /
//! (rho0 c0^2)`; when the difference eases, the compressed side empties back through
//! the cupula's section too, not through the duct. The ampulla holds half of the
//! ring's fluid and the cupula's true displacement is only about 1.6 nl (a 2.7 um apex
//! deflection), so in the slab gauge at `c0 = 10 Omega (R + r_ampulla)` the cupula's
//! volume runs 50 % ahead of the duct's during w1's rise and ends at an eighth of it;
//! it needs `c0` forty times the largest wall speed to be 40 % low (BENCHMARKS.md). In
//! the duct gauge each section's drive balances its own resistance, the pressure stays
//! nearly uniform and the cupula's volume follows the duct's within 3 % at ten times
//! the wall speed.

use super::solver::{SetupError, Sph, SphError, SphParams};
use super::torus::rotating_frame;
use crate::geometry::CanalDimensions;
use crate::integrate::{integrate, Exponential, SecondOrderSystem};
use std::f64::consts::PI;

/// The canal ring with its ampulla. `Copy`; see the module documentation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Canal {
    /// Major radius, duct radius, ampulla radius and taper length (the arc angle is not
    /// used: the ring is closed).
    pub dims: CanalDimensions,
}

/// Azimuth of `x` about the `z` axis, rad, in `(-pi, pi]`.
fn azimuth(x: &[f64; 3]) -> f64 {
    x[1].atan2(x[0])
}

impl Canal {
    /// Lumen radius at azimuth `phi_rad` (the cupula at 0), m.
    pub(crate) fn lumen_radius(&self, phi_rad: f64) -> f64 {
        let phi = phi_rad.rem_euclid(2.0 * PI);
        let phi = phi.min(2.0 * PI - phi);
        self.dims.radius_at(self.dims.major_radius_m * phi)
    }

    /// Approximate signed distance of `x` outside the lumen wall, m (negative inside): the
    /// radial excess `d - r(phi)` in the section's plane, divided by
    /// `sqrt(1 + (dr/ds)^2)` for the taper's slope.
    pub(crate) fn wall_excess(&self, x: &[f64; 3]) -> f64 {
        let rho = (x[0] * x[0] + x[1] * x[1]).sqrt();
        let d = ((rho - self.dims.major_radius_m).powi(2) + x[2] * x[2]).sqrt();
        let phi = azimuth(x);
        let r = self.lumen_radius(phi);
        let e = 1e-6;
        let slope =
            (self.lumen_radius(phi + e) - self.lumen_radius(phi - e)) / (2.0 * e * rho.max(1e-12));
        (d - r) / (1.0 + slope * slope).sqrt()
    }

    /// `int_0^2pi f(r(phi)) dphi` of a function of the lumen radius (midpoint rule, 4096
    /// panels: spectrally accurate for the periodic integrand).
    fn around(&self, f: impl Fn(f64) -> f64) -> f64 {
        let n = 4096;
        let h = 2.0 * PI / n as f64;
        (0..n)
            .map(|k| h * f(self.lumen_radius((k as f64 + 0.5) * h)))
            .sum()
    }

    /// Fluid volume `R int_0^2pi pi r(phi)^2 dphi`, m^3.
    pub(crate) fn volume_m3(&self) -> f64 {
        self.dims.major_radius_m * self.around(|r| PI * r * r)
    }

    /// Fluid and wall particles on a cubic lattice of spacing `dx` (nodes at half
    /// spacings, so the cupula's and S1's plane `y = 0` falls between layers): fluid in
    /// the lumen, `layers` spacings of wall behind its surface.
    pub(crate) fn particles(&self, dx: f64, layers: usize) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
        let (lo, hi) = self.bounds(dx, layers);
        let n: [i64; 3] = std::array::from_fn(|k| ((hi[k] - lo[k]) / dx).ceil() as i64);
        let i0: [i64; 3] = std::array::from_fn(|k| (lo[k] / dx).floor() as i64);
        let thick = layers as f64 * dx;
        let (mut fluid, mut wall) = (Vec::new(), Vec::new());
        for k in i0[2]..i0[2] + n[2] {
            for j in i0[1]..i0[1] + n[1] {
                for i in i0[0]..i0[0] + n[0] {
                    let p = [
                        (i as f64 + 0.5) * dx,
                        (j as f64 + 0.5) * dx,
                        (k as f64 + 0.5) * dx,
                    ];
                    let e = self.wall_excess(&p);
                    if e < 0.0 {
                        fluid.push(p);
                    } else if e < thick {
                        wall.push(p);
                    }
                }
            }
        }
        (fluid, wall)
    }

    fn bounds(&self, dx: f64, layers: usize) -> ([f64; 3], [f64; 3]) {
        let a = self.dims.ampulla_radius_m.max(self.dims.duct_radius_m);
        let ext = self.dims.major_radius_m + a + (layers as f64 + 2.0) * dx;
        let ez = a + (layers as f64 + 2.0) * dx;
        ([-ext, -ext, -ez], [ext, ext, ez])
    }

    /// The lattice spacing that puts `n_fluid` particles in the lumen (within 0.5 %,
    /// or the closest of a few secant steps from `(V / n)^(1/3)`), m.
    pub fn spacing_for(&self, n_fluid: usize) -> f64 {
        let target = n_fluid.max(1) as f64;
        let count = |dx: f64| self.particles(dx, 0).0.len() as f64;
        let mut dx = (self.volume_m3() / target).cbrt();
        let mut best = (f64::INFINITY, dx);
        for _ in 0..6 {
            let c = count(dx);
            let miss = (c / target - 1.0).abs();
            if miss < best.0 {
                best = (miss, dx);
            }
            if miss < 0.005 || c == 0.0 {
                break;
            }
            // N ~ V / dx^3.
            dx *= (c / target).cbrt();
        }
        best.1
    }

    /// The canal filled with fluid at rest (3 wall layers), sound speed `c0_m_s`.
    pub fn filled(&self, dx: f64, nu_m2_s: f64, c0_m_s: f64) -> Result<Sph<3>, SphError> {
        let d = &self.dims;
        if !(d.major_radius_m > d.ampulla_radius_m
            && d.ampulla_radius_m >= d.duct_radius_m
            && d.duct_radius_m > 0.0
            && d.ampulla_length_m > 0.0
            && d.ampulla_length_m < PI * d.major_radius_m)
        {
            return Err(SphError::Setup(SetupError::CanalDimensions(*d)));
        }
        if dx > 0.8 * d.duct_radius_m {
            return Err(SphError::Setup(SetupError::CanalTooCoarse {
                dx_m: dx,
                duct_radius_m: d.duct_radius_m,
            }));
        }
        let layers = 3;
        let (x, wall) = self.particles(dx, layers);
        let v = vec![[0.0; 3]; x.len()];
        let (lo, hi) = self.bounds(dx, layers);
        // The cupula's pressure jump is held by its body force; density diffusion must not
        // carry mass across it (SphParams::hydrostatic_diffusion).
        let params = SphParams {
            hydrostatic_diffusion: true,
            ..SphParams::new(dx, nu_m2_s, c0_m_s)
        };
        Sph::new(params, x, v, wall, lo, hi, [false; 3])
    }

    /// Fluid particles further than `tolerance_m` beyond the lumen wall.
    pub fn outside(&self, sph: &Sph<3>, tolerance_m: f64) -> usize {
        sph.x
            .iter()
            .filter(|x| self.wall_excess(x) > tolerance_m)
            .count()
    }

    /// The lumped model of this ring sealed by a cupula of stiffness `k_pa_m3`
    /// (REFERENCE section 3, volume form): `M V'' + R V' + K V = P` with the plug-flow
    /// inertance `M = rho R int dphi / (pi r^2)` and the Poiseuille resistance
    /// `R = 8 mu R int dphi / (pi r^4)` integrated along the ring's own lumen.
    pub fn lumped(&self, rho_kg_m3: f64, mu_pa_s: f64, k_pa_m3: f64) -> SecondOrderSystem {
        let big_r = self.dims.major_radius_m;
        SecondOrderSystem {
            m: rho_kg_m3 * big_r * self.around(|a| 1.0 / (PI * a * a)),
            r: 8.0 * mu_pa_s * big_r * self.around(|a| 1.0 / (PI * a.powi(4))),
            k: k_pa_m3,
        }
    }

    /// The [`Gauge::Duct`] of this ring.
    pub(crate) fn duct_gauge(&self) -> Gauge {
        Gauge::Duct {
            inv_r4_integral: self.around(|r| r.powi(-4)),
        }
    }

    /// Body force per unit mass at `x` moving at `v` in the canal's frame turning at
    /// `omega` (rad/s) with rate `alpha` (rad/s^2) about `z`, with the cupula's restoring
    /// force, m/s^2, applied as `gauge` says.
    #[allow(clippy::too_many_arguments)]
    pub fn body_force(
        &self,
        gauge: Gauge,
        omega: f64,
        alpha: f64,
        cupula: &SealingCupula,
        x: &[f64; 3],
        v: &[f64; 3],
    ) -> [f64; 3] {
        match gauge {
            Gauge::Slab => {
                let a = rotating_frame(omega, alpha, x, v);
                let f = cupula.slab_acceleration(x);
                [a[0] + f[0], a[1] + f[1], a[2] + f[2]]
            }
            Gauge::Duct { inv_r4_integral } => {
                let r2 = x[0] * x[0] + x[1] * x[1];
                // Coriolis -2 Omega z x v and the Euler force -alpha z x r.
                let mut a = [
                    2.0 * omega * v[1] + alpha * x[1],
                    -2.0 * omega * v[0] - alpha * x[0],
                    0.0,
                ];
                if r2 <= 0.0 {
                    return a;
                }
                // Forces c / rho_xy e_phi = c (-y, x) / rho_xy^2 have the potential c phi.
                // Remove the Euler force's -alpha R^2 everywhere and spread it, with the
                // cupula's -K V / rho0, as r(phi)^-4.
                let big_r2 = self.dims.major_radius_m.powi(2);
                let total = -alpha * big_r2 * 2.0 * PI - cupula.pressure_pa() / cupula.rho0_kg_m3;
                let share = self.lumen_radius(azimuth(x)).powi(-4) / inv_r4_integral;
                let c = alpha * big_r2 + total * share;
                a[0] -= c * x[1] / r2;
                a[1] += c * x[0] / r2;
                a
            }
        }
    }

    /// Inertial pressure around the ring for an angular acceleration `alpha` about `z`,
    /// Pa, in the `+phi` sense: `-rho alpha 2 pi R^2` (the section's mean distance from
    /// the axis is `R`).
    pub(crate) fn drive_pa(&self, rho_kg_m3: f64, alpha_rad_s2: f64) -> f64 {
        -rho_kg_m3 * alpha_rad_s2 * 2.0 * PI * self.dims.major_radius_m.powi(2)
    }
}

/// Discharge through the section at azimuth `phi_rad` from the particles in a slab of
/// thickness `width_m` about its half-plane: `sum v_phi V_i / width`, m^3/s, positive in
/// `+phi` (counter-clockwise about `z`).
pub fn section_discharge(sph: &Sph<3>, phi_rad: f64, width_m: f64) -> f64 {
    let (s, c) = phi_rad.sin_cos();
    let mut q = 0.0;
    for (i, (x, v)) in sph.x.iter().zip(&sph.v).enumerate() {
        let along = x[0] * c + x[1] * s;
        let off = -x[0] * s + x[1] * c;
        if along > 0.0 && off.abs() < 0.5 * width_m {
            q += (-v[0] * s + v[1] * c) * sph.mass / sph.rho[i];
        }
    }
    q / width_m
}

/// Where the loop's driving and restoring forces act (module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Gauge {
    /// The rotating frame's Euler force where it acts and the cupula's pressure jump in
    /// a slab at the cupula: the literal set-up, whose pressure gradients the weakly
    /// compressible fluid must hold by compressing the ampulla.
    Slab,
    /// The same circulations spread along the ring in proportion to the lumen's
    /// Poiseuille resistance per unit angle, `r(phi)^-4` (the default; built by
    /// `Canal::duct_gauge`): the Euler force's potential part `-alpha R^2 grad phi`
    /// and the cupula's `-K V / rho0` are redistributed so that each section's drive
    /// balances its own viscous resistance, the centrifugal force is left out (a
    /// single-valued potential). For incompressible flow these differ from
    /// [`Gauge::Slab`] by the gradient of a single-valued potential, so only the
    /// pressure changes, while the weakly compressible fluid no longer has to compress
    /// the ampulla to hold pressure gradients that an incompressible one holds at once.
    Duct {
        /// `int_0^2pi r(phi)^-4 dphi`, m^-4.
        inv_r4_integral: f64,
    },
}

/// The sealing cupula at azimuth 0 (module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SealingCupula {
    /// `K`, Pa/m^3.
    pub stiffness_pa_m3: f64,
    /// Slab thickness `l`, m.
    pub slab_m: f64,
    /// Reference density, kg/m^3.
    pub rho0_kg_m3: f64,
    /// Volume displacement `V` in `+phi`, m^3.
    pub volume_m3: f64,
    /// Discharge through the cupula at the last update, m^3/s.
    pub discharge_m3_s: f64,
}

impl SealingCupula {
    /// A cupula at rest for a fluid of spacing `dx` (slab `4 dx`).
    pub fn new(stiffness_pa_m3: f64, dx_m: f64, rho0_kg_m3: f64) -> Self {
        SealingCupula {
            stiffness_pa_m3,
            slab_m: 4.0 * dx_m,
            rho0_kg_m3,
            volume_m3: 0.0,
            discharge_m3_s: 0.0,
        }
    }

    /// Pressure jump across the cupula, Pa (positive when it pushes toward `-phi`).
    pub(crate) fn pressure_pa(&self) -> f64 {
        self.stiffness_pa_m3 * self.volume_m3
    }

    /// The membrane's body force per unit mass at `x` ([`Gauge::Slab`]), m/s^2:
    /// `-K V / (rho0 l)` along `y` (the canal direction at the cupula) in the slab
    /// `|y| < l / 2, x > 0`, else zero.
    pub(crate) fn slab_acceleration(&self, x: &[f64; 3]) -> [f64; 3] {
        if x[0] > 0.0 && x[1].abs() < 0.5 * self.slab_m {
            [
                0.0,
                -self.pressure_pa() / (self.rho0_kg_m3 * self.slab_m),
                0.0,
            ]
        } else {
            [0.0; 3]
        }
    }

    /// After a step of `dt_s`: `V += Q dt` with `Q` the discharge averaged over the slab
    /// at the cupula.
    pub fn advance(&mut self, sph: &Sph<3>, dt_s: f64) {
        self.discharge_m3_s = section_discharge(sph, 0.0, self.slab_m);
        self.volume_m3 += self.discharge_m3_s * dt_s;
    }
}

/// The lumped model's `(V, V')` (m^3, m^3/s) at `times_s` under the angular acceleration
/// `alpha(t)`, from rest, with the exponential integrator (exact for an input linear over
/// each `substep_s`).
pub fn lumped_response(
    canal: &Canal,
    sys: &SecondOrderSystem,
    rho_kg_m3: f64,
    alpha: &dyn Fn(f64) -> f64,
    times_s: &[f64],
    substep_s: f64,
) -> Vec<[f64; 2]> {
    let drive = |t: f64| canal.drive_pa(rho_kg_m3, alpha(t));
    let mut x = [0.0; 2];
    let mut t = 0.0;
    let mut out = Vec::with_capacity(times_s.len());
    for &target in times_s {
        if target > t {
            // A linear system from rest cannot blow up; the bound only guards NaN.
            x = integrate(
                &Exponential,
                sys,
                x,
                t,
                target,
                substep_s,
                &drive,
                f64::INFINITY,
                &mut |_, _| {},
            )
            .unwrap_or([f64::NAN; 2]);
            t = target;
        }
        out.push(x);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cupula::CupulaParams;
    use crate::sph::torus::Torus;

    fn canal() -> Canal {
        Canal {
            dims: CanalDimensions::default(),
        }
    }

    #[test]
    fn geometry_volume_and_lattice_count() {
        let c = canal();
        // A uniform ring is a torus: 2 pi^2 R a^2.
        let mut torus = c;
        torus.dims.ampulla_radius_m = torus.dims.duct_radius_m;
        let (r, a) = (c.dims.major_radius_m, c.dims.duct_radius_m);
        let exact = 2.0 * PI * PI * r * a * a;
        assert!((torus.volume_m3() / exact - 1.0).abs() < 1e-12);
        // The lumen radius: the ampulla at the cupula, the duct opposite, symmetric.
        assert_eq!(c.lumen_radius(0.0), c.dims.ampulla_radius_m);
        assert_eq!(c.lumen_radius(PI), c.dims.duct_radius_m);
        assert!((c.lumen_radius(0.2) - c.lumen_radius(-0.2)).abs() < 1e-15);
        // The lattice count converges to V / dx^3 and spacing_for hits its target.
        let dx = c.spacing_for(13637);
        let (fluid, wall) = c.particles(dx, 3);
        let n = fluid.len() as f64;
        assert!((n / 13637.0 - 1.0).abs() < 0.005, "{n}");
        // (Lattice counts scatter by about 2 % about V / dx^3 from one spacing to the next.)
        assert!((n * dx.powi(3) / c.volume_m3() - 1.0).abs() < 0.04);
        assert!(wall.len() > fluid.len());
        // Every wall particle is behind the surface, every fluid one inside.
        assert!(fluid.iter().all(|x| c.wall_excess(x) < 0.0));
        assert!(wall.iter().all(|x| c.wall_excess(x) >= 0.0));
    }

    #[test]
    fn lumped_model_reduces_to_the_cupula_model_for_a_uniform_duct() {
        // With no ampulla, the ring's resistance and inertance are those of a duct of
        // length 2 pi R.
        let mut c = canal();
        c.dims.ampulla_radius_m = c.dims.duct_radius_m;
        let p = CupulaParams {
            duct_length_m: 2.0 * PI * c.dims.major_radius_m,
            ..CupulaParams::default()
        };
        let sys = c.lumped(p.density_kg_m3, p.viscosity_pa_s, p.stiffness());
        assert!((sys.r / p.resistance() - 1.0).abs() < 1e-9);
        assert!((sys.m / p.inertance() - 1.0).abs() < 1e-9);
        // The ampulla adds inertance (r^-2) and a little resistance (r^-4).
        let sys_a = canal().lumped(p.density_kg_m3, p.viscosity_pa_s, p.stiffness());
        assert!(sys_a.r < sys.r && sys_a.r > 0.8 * sys.r);
        // Constant acceleration from rest: V tends to P / K over T_l; at t = T_s ... T_l
        // the flow is quasi-steady, V' = P / R.
        let alpha = 10.0;
        let out = lumped_response(&c, &sys, 1000.0, &|_| alpha, &[0.05, 200.0], 1e-4);
        let pdrive = c.drive_pa(1000.0, alpha);
        let tl = sys.r / sys.k;
        let quasi = pdrive / sys.r * (-0.05 / tl).exp();
        assert!(
            (out[0][1] / quasi - 1.0).abs() < 0.01,
            "{:?} {quasi}",
            out[0]
        );
        assert!((out[1][0] / (pdrive / sys.k) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn section_discharge_of_a_rigid_rotation() {
        // Rigid rotation v = w z x r through any section: Q = w int rho dA = w R A.
        let t = Torus {
            major_radius_m: 3.2e-3,
            tube_radius_m: 0.16e-3,
        };
        let dx = t.tube_radius_m / 5.0;
        let mut sph = t.filled(dx, 1e-6, 1.0).unwrap();
        let w = 0.7;
        for (v, x) in sph.v.iter_mut().zip(&sph.x) {
            *v = [-w * x[1], w * x[0], 0.0];
        }
        let q = w * t.major_radius_m * PI * t.tube_radius_m.powi(2);
        for phi in [0.0, 1.0, PI] {
            let got = section_discharge(&sph, phi, 4.0 * dx);
            assert!((got / q - 1.0).abs() < 0.03, "phi {phi}: {got} vs {q}");
        }
    }

    /// A closed 2D box with a membrane slab in the middle pushing `+x` with the pressure
    /// jump `dp`: at rest the density steps by `dp / c0^2` across it. Returns the
    /// measured step over the expected one after `t_s`.
    fn membrane_box(hydrostatic: bool, t_s: f64) -> f64 {
        let (dx, nx, ny, layers) = (1e-5, 40usize, 10usize, 3usize);
        let (len, hgt) = (nx as f64 * dx, ny as f64 * dx);
        let mut x = Vec::new();
        let mut wall = Vec::new();
        let l = layers as i64;
        for j in -l..ny as i64 + l {
            for i in -l..nx as i64 + l {
                let p = [(i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx];
                if (0..nx as i64).contains(&i) && (0..ny as i64).contains(&j) {
                    x.push(p);
                } else {
                    wall.push(p);
                }
            }
        }
        let c0 = 1.0;
        let params = SphParams {
            hydrostatic_diffusion: hydrostatic,
            ..SphParams::new(dx, 1e-6, c0)
        };
        let pad = (layers as f64 + 1.0) * dx;
        let v = vec![[0.0; 2]; x.len()];
        let mut sph = Sph::new(
            params,
            x,
            v,
            wall,
            [-pad, -pad],
            [len + pad, hgt + pad],
            [false; 2],
        )
        .unwrap();
        let (dp, slab) = (3.0, 4.0 * dx);
        let body = move |_t: f64, x: &[f64; 2], _v: &[f64; 2]| {
            if (x[0] - 0.5 * len).abs() < 0.5 * slab {
                [dp / (1000.0 * slab), 0.0]
            } else {
                [0.0; 2]
            }
        };
        sph.run_until(&body, t_s, |_| {}).unwrap();
        let side = |right: bool| {
            let r: Vec<f64> = sph
                .x
                .iter()
                .zip(&sph.rho)
                .filter(|(x, _)| {
                    let off = x[0] - 0.5 * len;
                    if right {
                        off > slab
                    } else {
                        off < -slab
                    }
                })
                .map(|(_, r)| *r)
                .collect();
            r.iter().sum::<f64>() / r.len() as f64
        };
        (side(true) - side(false)) / (dp / (c0 * c0))
    }

    #[test]
    fn density_diffusion_does_not_leak_through_a_membrane() {
        // With the hydrostatic correction the membrane holds its jump; plain delta-SPH
        // diffuses mass through it and the jump decays.
        let held = membrane_box(true, 0.02);
        let leaked = membrane_box(false, 0.02);
        println!("density step / expected: corrected {held:.4}, plain {leaked:.4}");
        assert!((held - 1.0).abs() < 0.05, "{held}");
        // Measured: 0.987 and 0.919.
        assert!(leaked < 0.95 * held, "{leaked} vs {held}");
    }

    /// `oint f . dl` along the centre line of the body force's azimuthal component.
    fn circulation(c: &Canal, gauge: Gauge, alpha: f64, cu: &SealingCupula) -> f64 {
        let n = 20000;
        let r = c.dims.major_radius_m;
        (0..n)
            .map(|k| {
                let phi = -PI + (k as f64 + 0.5) * 2.0 * PI / n as f64;
                let x = [r * phi.cos(), r * phi.sin(), 0.0];
                let f = c.body_force(gauge, 1.3, alpha, cu, &x, &[0.0; 3]);
                (-f[0] * phi.sin() + f[1] * phi.cos()) * r * 2.0 * PI / n as f64
            })
            .sum()
    }

    #[test]
    fn both_gauges_drive_the_loop_alike() {
        // The loop integral of the body force is the drive -alpha 2 pi R^2 less the
        // cupula's K V / rho0, in both gauges; the duct gauge puts it where the lumen's
        // resistance is, so on the centre line the wide ampulla gets (r_duct /
        // r_ampulla)^4 of the duct's azimuthal force (e_phi is +y at the cupula and -y at
        // S1), and off the centre line the rotational remainder besides.
        let c = canal();
        let mut cu = SealingCupula::new(8.9e9, 2e-5, 1000.0);
        cu.volume_m3 = 1e-12;
        let alpha = 7.0;
        let want = -alpha * 2.0 * PI * c.dims.major_radius_m.powi(2) - cu.pressure_pa() / 1000.0;
        for g in [Gauge::Slab, c.duct_gauge()] {
            let got = circulation(&c, g, alpha, &cu);
            assert!((got / want - 1.0).abs() < 2e-3, "{g:?}: {got} vs {want}");
        }
        let x = [c.dims.major_radius_m, 0.0, 0.0];
        let g = c.duct_gauge();
        let tiny = c.body_force(g, 1.3, alpha, &cu, &x, &[0.0; 3])[1];
        let duct = [-c.dims.major_radius_m, 0.0, 0.0];
        let full = c.body_force(g, 1.3, alpha, &cu, &duct, &[0.0; 3])[1];
        // The ampulla's share is (0.16 / 0.6)^4 of the duct's.
        let ratio = (c.dims.duct_radius_m / c.dims.ampulla_radius_m).powi(4);
        assert!((tiny / full + ratio).abs() < 1e-9, "{tiny} {full}");
        // Off the centre line the remainder -alpha (rho - R^2 / rho) drives the swirl.
        let x = [c.dims.major_radius_m + 0.3e-3, 0.0, 0.0];
        let rem = -alpha * (x[0] - c.dims.major_radius_m.powi(2) / x[0]);
        let f0 = c.body_force(g, 0.0, alpha, &cu, &x, &[0.0; 3])[1];
        let onto = c.body_force(
            g,
            0.0,
            alpha,
            &cu,
            &[c.dims.major_radius_m, 0.0, 0.0],
            &[0.0; 3],
        )[1];
        let expect = rem + onto * c.dims.major_radius_m / x[0];
        assert!(
            (f0 - expect).abs() < 1e-12 * expect.abs().max(1.0),
            "{f0} vs {expect}"
        );
    }

    #[test]
    fn cupula_force_integrates_to_the_pressure_jump() {
        let mut cu = SealingCupula::new(8.9e9, 2e-5, 1000.0);
        cu.volume_m3 = 1e-12;
        // rho0 int a dy across the slab = -K V.
        let n = 1000;
        let dy = 2.0 * cu.slab_m / n as f64;
        let jump: f64 = (0..n)
            .map(|k| {
                let y = -cu.slab_m + (k as f64 + 0.5) * dy;
                cu.rho0_kg_m3 * cu.slab_acceleration(&[3.2e-3, y, 0.0])[1] * dy
            })
            .sum();
        assert!((jump + cu.pressure_pa()).abs() < 1e-9 * cu.pressure_pa());
        assert_eq!(cu.slab_acceleration(&[-3.2e-3, 0.0, 0.0]), [0.0; 3]);
    }
}
