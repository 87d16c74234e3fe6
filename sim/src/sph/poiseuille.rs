//! Start-up of plane Poiseuille flow: fluid at rest between walls at `y = 0` and
//! `y = d`, driven from `t = 0` by a body force `F` along `x`, periodic in `x`. The
//! analytic solution (e.g. Morris, Fox & Zhu 1997, J. Comput. Phys. 136:214, eq. 21,
//! with the walls at 0 and d):
//! `u(y, t) = F / (2 nu) y (d - y) - sum_{n odd} 4 F d^2 / (nu pi^3 n^3) sin(n pi y / d)
//! exp(-n^2 pi^2 nu t / d^2)`.

use super::solver::{SetupError, Sph, SphError, SphParams};
use std::f64::consts::PI;

/// The channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Channel {
    /// Width `d` between the walls, m.
    pub width_m: f64,
    /// Periodic length along `x`, m.
    pub length_m: f64,
    /// Body force per unit mass `F`, m/s^2.
    pub force_mps2: f64,
    /// Kinematic viscosity, m^2/s.
    pub nu_m2_s: f64,
}

impl Channel {
    /// The analytic velocity `u(y, t)`, m/s (series to relative 1e-15).
    pub fn velocity(&self, y_m: f64, t_s: f64) -> f64 {
        let (d, f, nu) = (self.width_m, self.force_mps2, self.nu_m2_s);
        let mut u = f / (2.0 * nu) * y_m * (d - y_m);
        let mut n = 1;
        loop {
            let nf = n as f64;
            let term = 4.0 * f * d * d / (nu * PI.powi(3) * nf.powi(3))
                * (nf * PI * y_m / d).sin()
                * (-nf * nf * PI * PI * nu * t_s / (d * d)).exp();
            u -= term;
            if term.abs() < 1e-16 * (f * d * d / nu) || n > 10_001 {
                break;
            }
            n += 2;
        }
        u
    }

    /// Steady centreline speed `F d^2 / (8 nu)`, m/s.
    pub(crate) fn u_max(&self) -> f64 {
        self.force_mps2 * self.width_m * self.width_m / (8.0 * self.nu_m2_s)
    }

    /// The particle set-up: `n` fluid particles across the width, `layers` rows of wall
    /// particles on each side, sound speed `c0 = mach_factor * u_max`.
    pub fn sph(&self, n: usize, layers: usize, mach_factor: f64) -> Result<Sph<2>, SphError> {
        let dx = self.width_m / n as f64;
        let nx = (self.length_m / dx).round() as usize;
        if nx == 0 || (nx as f64 * dx - self.length_m).abs() > 1e-9 * self.length_m {
            return Err(SphError::Setup(SetupError::PeriodicLength {
                length_m: self.length_m,
                dx_m: dx,
            }));
        }
        let mut x = Vec::with_capacity(nx * n);
        for j in 0..n {
            for i in 0..nx {
                x.push([(i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx]);
            }
        }
        let mut wall = Vec::new();
        for l in 0..layers {
            for i in 0..nx {
                let xi = (i as f64 + 0.5) * dx;
                wall.push([xi, -(l as f64 + 0.5) * dx]);
                wall.push([xi, self.width_m + (l as f64 + 0.5) * dx]);
            }
        }
        let v = vec![[0.0; 2]; x.len()];
        let params = SphParams::new(dx, self.nu_m2_s, mach_factor * self.u_max());
        let pad = (layers as f64 + 1.0) * dx;
        Sph::new(
            params,
            x,
            v,
            wall,
            [0.0, -pad],
            [self.length_m, self.width_m + pad],
            [true, false],
        )
    }

    /// Relative L2 error of the SPH `u` against the analytic profile at the particles.
    pub fn l2_error(&self, sph: &Sph<2>) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for (x, v) in sph.x.iter().zip(&sph.v) {
            let ua = self.velocity(x[1], sph.t_s);
            num += (v[0] - ua) * (v[0] - ua);
            den += ua * ua;
        }
        (num / den).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel() -> Channel {
        // A duct-sized channel (0.32 mm, the membranous duct diameter) of endolymph
        // (nu = 0.85e-6 m^2/s), u_max = 1 mm/s (Re = 0.38).
        let d = 0.32e-3;
        let nu = 0.85e-6;
        Channel {
            width_m: d,
            length_m: d,
            force_mps2: 8.0 * nu * 1e-3 / (d * d),
            nu_m2_s: nu,
        }
    }

    #[test]
    fn a_length_off_the_lattice_is_a_set_up_error() {
        let c = Channel {
            length_m: 1.5e-3,
            ..channel()
        };
        let e = c.sph(10, 3, 10.0).err().unwrap();
        assert_eq!(
            e.to_string(),
            format!(
                "SPH set-up: the periodic length 0.0015 m is not a multiple of the spacing {} m",
                c.width_m / 10.0
            )
        );
    }

    #[test]
    fn series_is_zero_at_rest_and_steady_later() {
        let c = channel();
        for y in [0.1, 0.5, 0.9] {
            let y = y * c.width_m;
            assert!(
                c.velocity(y, 0.0).abs() < 1e-9 * c.u_max(),
                "{}",
                c.velocity(y, 0.0)
            );
            let steady = c.force_mps2 / (2.0 * c.nu_m2_s) * y * (c.width_m - y);
            let late = c.velocity(y, 10.0 * c.width_m * c.width_m / c.nu_m2_s);
            assert!((late - steady).abs() < 1e-12 * c.u_max());
        }
    }

    #[test]
    fn startup_matches_the_series() {
        let c = channel();
        let t_end = 0.2 * c.width_m * c.width_m / c.nu_m2_s;
        let mut errs = Vec::new();
        for n in [20, 40] {
            let mut sph = c.sph(n, 4, 10.0).unwrap();
            sph.run_until(&|_, _, _| [c.force_mps2, 0.0], t_end, |_| {})
                .unwrap();
            let e = c.l2_error(&sph);
            println!(
                "n = {n}: {} particles, {} steps, L2 error {e:.4}, max density error {:.2e}",
                sph.n_fluid(),
                sph.stats.steps,
                sph.stats.max_density_error
            );
            errs.push(e);
        }
        assert!(errs[1] < errs[0], "{errs:?}");
        assert!(errs[1] < 0.02, "{errs:?}");
    }

    #[test]
    fn serial_and_parallel_runs_are_identical() {
        let c = channel();
        let body = |_: f64, _: &[f64; 2], _: &[f64; 2]| [c.force_mps2, 0.0];
        let t_end = 0.02 * c.width_m * c.width_m / c.nu_m2_s;
        let mut a = c.sph(20, 4, 10.0).unwrap();
        let mut b = c.sph(20, 4, 10.0).unwrap();
        b.params.parallel = false;
        a.run_until(&body, t_end, |_| {}).unwrap();
        b.run_until(&body, t_end, |_| {}).unwrap();
        assert!(a.stats.steps > 10);
        assert_eq!(a.x, b.x);
        assert_eq!(a.v, b.v);
        assert_eq!(a.rho, b.rho);
    }

    #[test]
    fn too_low_a_sound_speed_stops_with_a_density_error() {
        // An extreme transverse acceleration: a body force toward the lower wall whose
        // hydrostatic pressure rho g d needs a 5 % density change at this c0 (limit 1 %).
        // The run must stop with the density diagnostic, not run on or produce NaN.
        let c = channel();
        let mut sph = c.sph(10, 4, 10.0).unwrap();
        let c0 = sph.params.c0_m_s;
        let g = 0.05 * c0 * c0 / c.width_m;
        let body = move |_: f64, _: &[f64; 2], _: &[f64; 2]| [0.0, -g];
        let err = sph
            .run_until(&body, 0.2 * c.width_m * c.width_m / c.nu_m2_s, |_| {})
            .unwrap_err();
        assert!(matches!(err, SphError::DensityError { .. }), "{err}");
        assert!(err.to_string().contains("raise the sound speed"), "{err}");
    }

    #[test]
    fn lower_viscosity_stays_stable_and_inside() {
        // nu / 20 (Re ~ 8 at the same force): density error under 1 %, no particle
        // through the walls, finite velocities approaching the (now 20x larger) series.
        let mut c = channel();
        c.nu_m2_s /= 20.0;
        let mut sph = c.sph(20, 4, 10.0).unwrap();
        let body = |_: f64, _: &[f64; 2], _: &[f64; 2]| [c.force_mps2, 0.0];
        let d = c.width_m;
        let mut outside = 0;
        // A short start-up (t = 0.01 d^2 / nu): u ~ F t, still far from steady.
        sph.run_until(&body, 0.01 * d * d / c.nu_m2_s, |s| {
            outside += s.x.iter().filter(|x| x[1] < 0.0 || x[1] > d).count();
        })
        .unwrap();
        assert_eq!(outside, 0);
        assert!(sph.stats.max_density_error < 0.01);
        let e = c.l2_error(&sph);
        assert!(e < 0.05, "{e}");
    }
}
