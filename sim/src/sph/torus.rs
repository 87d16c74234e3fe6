//! A rigid torus of endolymph (the canal without its ampulla; REFERENCE section 6):
//! particle set-up, the rotating-frame body force, the discharge through a section, and
//! the analytic spin-up of a thin torus after an angular-velocity step `W` at `t = 0`:
//! `Q(t) = -W R pi a^2 sum_n (4 / j_n^2) exp(-j_n^2 nu t / a^2)`, `j_n` the zeros of
//! `J0` (the fluid lags the wall; slowest time constant `a^2 / (5.783 nu)`).
//!
//! The torus lies in the `x-y` plane around the `z` axis, which is also the rotation
//! axis. Positions are in the canal's frame, which turns at `Omega(t)` about `z`; the
//! fluid then feels `-dOmega/dt z x r - 2 Omega z x v + Omega^2 (x, y, 0)` (Euler,
//! Coriolis and centrifugal accelerations).

use super::solver::{Sph, SphError, SphParams};
use std::f64::consts::PI;

/// The torus: major radius `R` (of the centre line) and tube radius `a`, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Torus {
    /// Major radius `R`, of the tube's centre line, m.
    pub major_radius_m: f64,
    /// Tube (minor) radius `a`, m.
    pub tube_radius_m: f64,
}

/// `J_n(x)` by the trapezoidal rule on Bessel's integral `1/pi int_0^pi cos(n t - x
/// sin t) dt` (spectrally accurate for the periodic integrand; 1e-15 for `x < 40`).
pub(crate) fn bessel_j(n: u32, x: f64) -> f64 {
    let m = 64 + (2.0 * x.abs()) as usize;
    let mut s = 0.0;
    for k in 0..=m {
        let t = PI * k as f64 / m as f64;
        let w = if k == 0 || k == m { 0.5 } else { 1.0 };
        s += w * (n as f64 * t - x * t.sin()).cos();
    }
    s / m as f64
}

/// The first `n` positive zeros of `J0` (Newton from McMahon's asymptotic guess, with
/// `J0' = -J1`).
pub(crate) fn j0_zeros(n: usize) -> Vec<f64> {
    (1..=n)
        .map(|k| {
            let b = (k as f64 - 0.25) * PI;
            let mut x = b + 1.0 / (8.0 * b);
            for _ in 0..30 {
                let step = bessel_j(0, x) / -bessel_j(1, x);
                x -= step;
                if step.abs() < 1e-15 * x {
                    break;
                }
            }
            x
        })
        .collect()
}

impl Torus {
    /// Distance of `x` from the tube's centre line, m.
    pub fn tube_distance(&self, x: &[f64; 3]) -> f64 {
        let rho = (x[0] * x[0] + x[1] * x[1]).sqrt();
        ((rho - self.major_radius_m).powi(2) + x[2] * x[2]).sqrt()
    }

    /// Fluid and wall particles on a cubic lattice of spacing `dx`: fluid inside the
    /// tube, `layers` spacings of wall behind its surface.
    pub(crate) fn particles(&self, dx: f64, layers: usize) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
        let (r, a) = (self.major_radius_m, self.tube_radius_m);
        let outer = a + layers as f64 * dx;
        let ext = r + outer;
        let n = (ext / dx).ceil() as i64;
        let nz = (outer / dx).ceil() as i64;
        let (mut fluid, mut wall) = (Vec::new(), Vec::new());
        for k in -nz..nz {
            for j in -n..n {
                for i in -n..n {
                    let p = [
                        (i as f64 + 0.5) * dx,
                        (j as f64 + 0.5) * dx,
                        (k as f64 + 0.5) * dx,
                    ];
                    let d = self.tube_distance(&p);
                    if d < a {
                        fluid.push(p);
                    } else if d < outer {
                        wall.push(p);
                    }
                }
            }
        }
        (fluid, wall)
    }

    /// The SPH set-up for a spin-up from rest to `omega_rad_s`: fluid at rest in the
    /// inertial frame, so `v = -Omega z x r` relative to the canal; `c0 = mach_factor
    /// Omega R`.
    pub fn spin_up(
        &self,
        dx: f64,
        nu_m2_s: f64,
        omega_rad_s: f64,
        mach_factor: f64,
    ) -> Result<Sph<3>, SphError> {
        let c0 = mach_factor * omega_rad_s.abs() * (self.major_radius_m + self.tube_radius_m);
        let mut sph = self.filled(dx, nu_m2_s, c0)?;
        for (v, p) in sph.v.iter_mut().zip(&sph.x) {
            *v = [omega_rad_s * p[1], -omega_rad_s * p[0], 0.0];
        }
        Ok(sph)
    }

    /// The inertial-frame spin-up (for comparison with the rotating frame): fluid at rest,
    /// walls turning at `omega_rad_s` about `z` from `t = 0` (their velocity `Omega z x
    /// r`; move them with `Torus::turn_walls`); `c0 = mach_factor Omega R`. Returns the
    /// SPH set-up and the walls' initial positions.
    pub fn spin_up_inertial(
        &self,
        dx: f64,
        nu_m2_s: f64,
        omega_rad_s: f64,
        mach_factor: f64,
    ) -> Result<(Sph<3>, Vec<[f64; 3]>), SphError> {
        let c0 = mach_factor * omega_rad_s.abs() * (self.major_radius_m + self.tube_radius_m);
        let mut sph = self.filled(dx, nu_m2_s, c0)?;
        let initial = sph.wall_x.clone();
        Self::turn_walls(&mut sph, &initial, 0.0, omega_rad_s);
        Ok((sph, initial))
    }

    /// Puts the walls at their `initial` positions turned by `theta_rad` about `z`, moving
    /// at `Omega z x r`. The walls' centripetal acceleration (`Omega^2 R`, a pressure
    /// change of `rho Omega^2 R dx` over a wall layer) is left out of their pressure
    /// extrapolation.
    pub(crate) fn turn_walls(
        sph: &mut Sph<3>,
        initial: &[[f64; 3]],
        theta_rad: f64,
        omega_rad_s: f64,
    ) {
        let (s, c) = theta_rad.sin_cos();
        for (w, p) in initial.iter().enumerate() {
            let x = [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]];
            sph.wall_x[w] = x;
            sph.wall_v[w] = [-omega_rad_s * x[1], omega_rad_s * x[0], 0.0];
        }
    }

    /// Like [`Torus::mean_discharge`] for the velocity relative to walls turning at
    /// `omega_rad_s` (inertial frame), m^3/s.
    pub fn relative_mean_discharge(&self, sph: &Sph<3>, omega_rad_s: f64) -> f64 {
        let mut q = 0.0;
        for (i, (x, v)) in sph.x.iter().zip(&sph.v).enumerate() {
            let r2 = x[0] * x[0] + x[1] * x[1];
            if r2 > 0.0 {
                // v_phi / rho_xy, less the walls' Omega.
                q += ((x[0] * v[1] - x[1] * v[0]) / r2 - omega_rad_s) * sph.mass / sph.rho[i];
            }
        }
        q / (2.0 * PI)
    }

    /// Runs the inertial frame to `t_end_s` with the walls turning at `omega(t)` (rad/s)
    /// from their `initial` positions, their angle `theta` (rad, carried in and out)
    /// advanced by the trapezoidal rule; the walls are put where they are at the end of
    /// each step before its rates are evaluated. `each` after every step.
    pub fn run_inertial(
        sph: &mut Sph<3>,
        initial: &[[f64; 3]],
        omega: &dyn Fn(f64) -> f64,
        theta_rad: &mut f64,
        t_end_s: f64,
        mut each: impl FnMut(&Sph<3>),
    ) -> Result<(), SphError> {
        let still = |_t: f64, _x: &[f64; 3], _v: &[f64; 3]| [0.0; 3];
        if sph.stats.steps == 0 && sph.t_s == 0.0 {
            sph.rates(&still)?;
        }
        while sph.t_s < t_end_s * (1.0 - 1e-12) {
            // The step the solver will take (it depends on the fluid only).
            let t = sph.t_s;
            let dt = sph.time_step().min(t_end_s - t);
            *theta_rad += 0.5 * (omega(t) + omega(t + dt)) * dt;
            Self::turn_walls(sph, initial, *theta_rad, omega(t + dt));
            sph.step(&still, dt)?;
            each(sph);
        }
        Ok(())
    }

    /// The torus filled with fluid at rest relative to the canal (3 wall layers), sound
    /// speed `c0_m_s`.
    pub fn filled(&self, dx: f64, nu_m2_s: f64, c0_m_s: f64) -> Result<Sph<3>, SphError> {
        let layers = 3;
        let (x, wall) = self.particles(dx, layers);
        let v = vec![[0.0; 3]; x.len()];
        let params = SphParams::new(dx, nu_m2_s, c0_m_s);
        let ext = self.major_radius_m + self.tube_radius_m + (layers as f64 + 1.0) * dx;
        let ez = self.tube_radius_m + (layers as f64 + 1.0) * dx;
        Sph::new(
            params,
            x,
            v,
            wall,
            [-ext, -ext, -ez],
            [ext, ext, ez],
            [false; 3],
        )
    }

    /// Discharge through the section at azimuth `phi` (the half-plane through the `z`
    /// axis), m^3/s, positive counter-clockwise about `z`: particles within `dx` of the
    /// plane, `Q = sum_i v_phi,i V_i / (2 dx)`.
    pub fn discharge(&self, sph: &Sph<3>, phi_rad: f64) -> f64 {
        super::canal::section_discharge(sph, phi_rad, 2.0 * sph.params.dx_m)
    }

    /// Discharge averaged over all sections, m^3/s, positive counter-clockwise: since
    /// `int_0^2pi Q(phi) dphi = int_V v_phi / rho_xy dV`, `Q = sum_i v_phi,i V_i /
    /// (2 pi rho_xy,i)` with `rho_xy` the distance from the `z` axis. It uses every
    /// particle, so it is far less noisy than one section; the two agree when the flow
    /// is the same through every section (incompressible, symmetric).
    pub fn mean_discharge(&self, sph: &Sph<3>) -> f64 {
        let mut q = 0.0;
        for (i, (x, v)) in sph.x.iter().zip(&sph.v).enumerate() {
            let r2 = x[0] * x[0] + x[1] * x[1];
            if r2 > 0.0 {
                // v_phi / rho_xy = (x v_y - y v_x) / rho_xy^2
                q += (x[0] * v[1] - x[1] * v[0]) / r2 * sph.mass / sph.rho[i];
            }
        }
        q / (2.0 * PI)
    }

    /// Analytic thin-torus discharge after a step `W` at `t = 0`, m^3/s.
    pub fn spin_up_discharge(&self, omega_rad_s: f64, nu_m2_s: f64, t_s: f64) -> f64 {
        let a = self.tube_radius_m;
        let sum: f64 = j0_zeros(200)
            .iter()
            .map(|j| 4.0 / (j * j) * (-j * j * nu_m2_s * t_s / (a * a)).exp())
            .sum();
        // sum_n 4 / j_n^2 = 1; the truncated tail at t = 0 is ~ 4 / (pi^2 200) ~ 0.2 %.
        -omega_rad_s * self.major_radius_m * PI * a * a * sum
    }

    /// Analytic thin-torus axial velocity relative to the wall at distance `r_m` from
    /// the tube's centre line, m/s: `-W R sum_n 2 J0(j_n r / a) / (j_n J1(j_n))
    /// exp(-j_n^2 nu t / a^2)` (at `t = 0` the series converges slowly; it is summed to
    /// 400 terms).
    pub fn spin_up_velocity(&self, omega_rad_s: f64, nu_m2_s: f64, r_m: f64, t_s: f64) -> f64 {
        let a = self.tube_radius_m;
        let sum: f64 = j0_zeros(400)
            .iter()
            .map(|j| {
                2.0 * bessel_j(0, j * r_m / a) / (j * bessel_j(1, *j))
                    * (-j * j * nu_m2_s * t_s / (a * a)).exp()
            })
            .sum();
        -omega_rad_s * self.major_radius_m * sum
    }

    /// Fluid particles further than `tolerance_m` beyond the tube wall.
    pub fn outside(&self, sph: &Sph<3>, tolerance_m: f64) -> usize {
        sph.x
            .iter()
            .filter(|x| self.tube_distance(x) > self.tube_radius_m + tolerance_m)
            .count()
    }
}

/// The reduced (axisymmetric, thin-torus) model of the discharge under any angular
/// acceleration `dOmega/dt(t)` about the torus axis, fluid at rest at `t = 0`: Duhamel's
/// integral of the step response, i.e. one exponential mode per Bessel zero,
/// `q_n' = -lambda_n q_n - c_n dOmega/dt`, `lambda_n = j_n^2 nu / a^2`, `c_n = 4 R pi a^2 /
/// j_n^2`, `Q = sum q_n`, advanced exactly for an acceleration linear over each substep.
pub fn reduced_discharge(
    torus: &Torus,
    nu_m2_s: f64,
    omega_dot: &dyn Fn(f64) -> f64,
    times_s: &[f64],
    substep_s: f64,
) -> Vec<f64> {
    let a = torus.tube_radius_m;
    let zeros = j0_zeros(200);
    let lam: Vec<f64> = zeros.iter().map(|j| j * j * nu_m2_s / (a * a)).collect();
    let c: Vec<f64> = zeros
        .iter()
        .map(|j| 4.0 * torus.major_radius_m * PI * a * a / (j * j))
        .collect();
    let mut q = vec![0.0; zeros.len()];
    let mut t = 0.0;
    let mut out = Vec::with_capacity(times_s.len());
    for &target in times_s {
        while t < target - 1e-15 {
            let h = substep_s.min(target - t);
            let (a0, a1) = (omega_dot(t), omega_dot(t + h));
            for n in 0..q.len() {
                let e = (-lam[n] * h).exp();
                let i0 = (1.0 - e) / lam[n];
                let i1 = (h / lam[n] - i0 / lam[n]) / h;
                q[n] = e * q[n] - c[n] * (a0 * i0 + (a1 - a0) * i1);
            }
            t += h;
        }
        out.push(q.iter().sum());
    }
    out
}

/// The rotating-frame acceleration for `Omega(t)` about `z` (rad/s) and its rate
/// `dOmega/dt` (rad/s^2).
pub fn rotating_frame(omega: f64, omega_dot: f64, x: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
    [
        omega_dot * x[1] + 2.0 * omega * v[1] + omega * omega * x[0],
        -omega_dot * x[0] - 2.0 * omega * v[0] + omega * omega * x[1],
        0.0,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bessel_zeros_are_the_tabulated_ones() {
        // Abramowitz & Stegun Table 9.5.
        let z = j0_zeros(3);
        for (got, want) in z
            .iter()
            .zip([2.404825557695773, 5.520078110286311, 8.653727912911013])
        {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        assert!((bessel_j(1, 1.0) - 0.4400505857449335).abs() < 1e-14);
        // The velocity series: zero on the wall, and it integrates to the discharge.
        let torus = Torus {
            major_radius_m: 3.2e-3,
            tube_radius_m: 0.16e-3,
        };
        let (w, nu, t) = (1.0, 0.85e-6, 0.004);
        assert!(torus.spin_up_velocity(w, nu, 0.16e-3, t).abs() < 1e-12);
        let n = 400;
        let a = torus.tube_radius_m;
        let q: f64 = (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * a / n as f64;
                2.0 * PI * r * torus.spin_up_velocity(w, nu, r, t) * a / n as f64
            })
            .sum();
        let qa = torus.spin_up_discharge(w, nu, t);
        assert!((q - qa).abs() < 1e-4 * qa.abs(), "{q} vs {qa}");
        let s: f64 = j0_zeros(2000).iter().map(|j| 4.0 / (j * j)).sum();
        assert!((s - 1.0).abs() < 1e-3, "{s}");
    }

    #[test]
    fn reduced_model_matches_the_constant_acceleration_solution() {
        // Constant alpha from t = 0: Q(t) = -alpha sum_n c_n (1 - exp(-lambda_n t)) /
        // lambda_n, tending to the steady Poiseuille discharge -alpha R pi a^4 / (8 nu)
        // (sum_n 4 / (j_n^4) = 1/8).
        let torus = Torus {
            major_radius_m: 3.2e-3,
            tube_radius_m: 0.16e-3,
        };
        let (alpha, nu) = (2.0, 0.85e-6);
        let a = torus.tube_radius_m;
        let times = [0.0005, 0.002, 0.01, 0.2];
        let q = reduced_discharge(&torus, nu, &|_| alpha, &times, 1e-4);
        for (t, q) in times.iter().zip(&q) {
            let qa: f64 = j0_zeros(2000)
                .iter()
                .map(|j| {
                    let lam = j * j * nu / (a * a);
                    -alpha * 4.0 * torus.major_radius_m * PI * a * a / (j * j)
                        * (1.0 - (-lam * t).exp())
                        / lam
                })
                .sum();
            assert!((q - qa).abs() < 1e-6 * qa.abs(), "t {t}: {q} vs {qa}");
        }
        let steady = -alpha * torus.major_radius_m * PI * a.powi(4) / (8.0 * nu);
        assert!(
            (q[3] - steady).abs() < 1e-6 * steady.abs(),
            "{} vs {steady}",
            q[3]
        );
    }

    #[test]
    fn rotating_frame_terms() {
        // Centrifugal outward, Coriolis to the right of the motion for Omega > 0, Euler
        // against the sense of the spin-up.
        let a = rotating_frame(2.0, 0.0, &[1.0, 0.0, 0.0], &[0.0, 0.0, 0.0]);
        assert_eq!(a, [4.0, 0.0, 0.0]);
        let a = rotating_frame(1.0, 0.0, &[0.0, 0.0, 0.0], &[1.0, 0.0, 0.0]);
        assert_eq!(a, [0.0, -2.0, 0.0]);
        let a = rotating_frame(0.0, 3.0, &[1.0, 0.0, 0.0], &[0.0, 0.0, 0.0]);
        assert_eq!(a, [0.0, -3.0, 0.0]);
    }

    #[test]
    fn inertial_frame_spin_up_follows_the_bessel_series() {
        // The same spin-up with turning walls and the fluid at rest in the inertial
        // frame, a / dx = 3, c0 = 20 Omega R (measured: 3.0 % and 1.7 % of Q(0) at 0.75
        // and 1.5 time constants).
        let torus = Torus {
            major_radius_m: 3.2e-3,
            tube_radius_m: 0.16e-3,
        };
        let (w, nu) = (1.0, 0.85e-6);
        let dx = torus.tube_radius_m / 3.0;
        let (mut sph, initial) = torus.spin_up_inertial(dx, nu, w, 20.0).unwrap();
        let tau = torus.tube_radius_m.powi(2) / (5.783 * nu);
        let q0 = torus.spin_up_discharge(w, nu, 0.0).abs();
        let mut leaks = 0;
        let mut worst: f64 = 0.0;
        let mut theta = 0.0;
        for k in 1..=2 {
            Torus::run_inertial(
                &mut sph,
                &initial,
                &|_| w,
                &mut theta,
                k as f64 * 0.75 * tau,
                |s| {
                    // The tube turns; measure leaks in the tube's own frame.
                    let (sn, cs) = (-w * s.t_s).sin_cos();
                    let back =
                        s.x.iter()
                            .filter(|x| {
                                let p = [cs * x[0] - sn * x[1], sn * x[0] + cs * x[1], x[2]];
                                torus.tube_distance(&p) > torus.tube_radius_m + 0.5 * dx
                            })
                            .count();
                    leaks = leaks.max(back);
                },
            )
            .unwrap();
            let q = torus.relative_mean_discharge(&sph, w);
            let qa = torus.spin_up_discharge(w, nu, sph.t_s);
            let e = (q - qa).abs() / q0;
            println!(
                "inertial t = {:.4} s: Q = {q:.4e}, series {qa:.4e}, error {:.2} % of Q(0)",
                sph.t_s,
                100.0 * e
            );
            worst = worst.max(e);
        }
        assert_eq!(leaks, 0);
        assert!(worst < 0.045, "{worst}");
    }

    #[test]
    fn spin_up_discharge_follows_the_bessel_series() {
        // The canal's torus (R = 3.2 mm, a = 0.16 mm, Curthoys & Oman 1987) of endolymph
        // (nu = 0.85e-6 m^2/s) after a 1 rad/s step; a / dx = 5.
        let torus = Torus {
            major_radius_m: 3.2e-3,
            tube_radius_m: 0.16e-3,
        };
        let (w, nu) = (1.0, 0.85e-6);
        let dx = torus.tube_radius_m / 5.0;
        let mut sph = torus.spin_up(dx, nu, w, 10.0).unwrap();
        let tau = torus.tube_radius_m.powi(2) / (5.783 * nu);
        let body = move |_t: f64, x: &[f64; 3], v: &[f64; 3]| rotating_frame(w, 0.0, x, v);
        let mut worst: f64 = 0.0;
        let mut leaks = 0;
        let q0 = torus.spin_up_discharge(w, nu, 0.0).abs();
        for k in 1..=2 {
            sph.run_until(&body, k as f64 * 0.75 * tau, |s| {
                leaks = leaks.max(torus.outside(s, 0.5 * dx));
            })
            .unwrap();
            let q = torus.mean_discharge(&sph);
            let q_s1 = torus.discharge(&sph, 0.0);
            let qa = torus.spin_up_discharge(w, nu, sph.t_s);
            let e = (q - qa).abs() / q0;
            println!(
                "t = {:.4} s: Q = {q:.4e} (S1 alone {q_s1:.4e}), series {qa:.4e}, error {:.2} % of Q(0), {} fluid particles, {} steps",
                sph.t_s,
                100.0 * e,
                sph.n_fluid(),
                sph.stats.steps
            );
            worst = worst.max(e);
        }
        assert_eq!(leaks, 0);
        assert!(worst < 0.05, "{worst}");
    }
}
