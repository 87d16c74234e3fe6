//! Lumped cupula-endolymph dynamics in volume form (REFERENCE section 3; Steinhausen
//! 1933, Van Buskirk 1976, Rabbitt, Damiano & Grant 2004, "Biomechanics of the
//! semicircular canals and otolith organs", in The Vestibular System, Springer).
//!
//! The state is `[V, V']`: `V` is the endolymph volume displaced through the duct past
//! the cupula, m^3, positive in the canal's +s direction (away from the ampulla,
//! ampullofugal), and
//!
//! ```text
//! M V'' + R V' + K V = P(t),   P = P_rot + P_particles,
//! M = rho L_d / (pi a^2)           inertance of the duct, Pa s^2/m^3
//! R = 8 mu L_d / (pi a^4)          Poiseuille resistance of the duct, Pa s/m^3
//! K = R / T_l                      cupula stiffness, Pa/m^3
//! P_rot = -rho 2 pi R_loop^2 alpha_n
//! ```
//!
//! `alpha_n` is the head's angular acceleration about the canal's arc normal: the fluid
//! in the closed loop (area `pi R_loop^2`, circulation integral `2 * area`) lags the
//! head. The short time constant is `T_s = M / R = rho a^2 / (8 mu)` (3.76 ms) and the
//! long one `T_l = R / K` (5 s); the free response decays with the two real
//! eigenvalues `~ -1/T_s` and `~ -1/T_l` (overdamped while `T_l > 4 T_s`). The cupula
//! is a membrane across the ampulla of radius `r_c` with a paraboloid profile, so its
//! apex moves `2 V / (pi r_c^2)`.
//!
//! [`exact`] holds the closed-form responses used by the tests and by
//! `vestib convergence`.

use crate::constants::{
    AMPULLA_RADIUS_M, CANAL_MAJOR_RADIUS_M, DUCT_RADIUS_M, ENDOLYMPH_DENSITY_KG_M3,
    ENDOLYMPH_VISCOSITY_PA_S,
};
use crate::integrate::SecondOrderSystem;
use std::f64::consts::PI;

/// Fraction of the canal loop's circumference taken by the narrow membranous duct
/// (about 240 degrees of the 360-degree loop; the rest is ampulla, utricle and common
/// crus, whose wide lumen adds little inertance or resistance). Our modelling choice,
/// in line with the duct arc lengths of Curthoys & Oman 1987.
pub const DUCT_ARC_FRACTION: f64 = 2.0 / 3.0;

/// Long (cupula restoring) time constant, s: 5 s, the textbook value (REFERENCE
/// section 3; Rabbitt, Damiano & Grant 2004; 4-13 s in the literature).
pub const LONG_TIME_CONSTANT_S: f64 = 5.0;

/// Parameters of one canal's cupula-endolymph system. `Copy`; defaults are the human
/// values of [`crate::constants`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default)]
pub struct CupulaParams {
    /// Radius of the canal loop `R_loop`, m. Default 3.2e-3
    /// ([`CANAL_MAJOR_RADIUS_M`]).
    pub loop_radius_m: f64,
    /// Inner radius of the membranous duct `a`, m. Default 0.16e-3 ([`DUCT_RADIUS_M`]).
    pub duct_radius_m: f64,
    /// Length of the duct `L_d`, m. Default `DUCT_ARC_FRACTION * 2 pi R_loop` =
    /// 13.40e-3.
    pub duct_length_m: f64,
    /// Radius of the ampulla, over which the cupula spans, `r_c`, m. Default 0.6e-3
    /// ([`AMPULLA_RADIUS_M`]).
    pub ampulla_radius_m: f64,
    /// Endolymph density `rho`, kg/m^3. Default 1000.
    pub density_kg_m3: f64,
    /// Endolymph dynamic viscosity `mu`, Pa s. Default 0.85e-3.
    pub viscosity_pa_s: f64,
    /// Long time constant `T_l = R / K`, s. Default 5 ([`LONG_TIME_CONSTANT_S`]).
    pub long_time_constant_s: f64,
    /// Short time constant `T_s = M / R`, s, overriding the Poiseuille value
    /// `rho a^2 / (8 mu)` (3.76e-3 s by default) by scaling the inertance `M`; the
    /// resistance, drive and geometry are unchanged. Default `None`.
    pub short_time_constant_override_s: Option<f64>,
}

impl Default for CupulaParams {
    fn default() -> Self {
        CupulaParams {
            loop_radius_m: CANAL_MAJOR_RADIUS_M,
            duct_radius_m: DUCT_RADIUS_M,
            duct_length_m: DUCT_ARC_FRACTION * 2.0 * PI * CANAL_MAJOR_RADIUS_M,
            ampulla_radius_m: AMPULLA_RADIUS_M,
            density_kg_m3: ENDOLYMPH_DENSITY_KG_M3,
            viscosity_pa_s: ENDOLYMPH_VISCOSITY_PA_S,
            long_time_constant_s: LONG_TIME_CONSTANT_S,
            short_time_constant_override_s: None,
        }
    }
}

/// A cupula parameter that cannot describe a canal.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum CupulaParamError {
    /// A field that must be positive and finite is not.
    #[error("cupula parameter {name} = {value} {unit} must be a positive, finite number; {fix}")]
    NotPositive {
        /// The field's name in [`CupulaParams`], e.g. `"duct_radius_m"`.
        name: &'static str,
        /// The value given, in `unit`.
        value: f64,
        /// The field's unit, e.g. `"m"` or `"Pa s"`.
        unit: &'static str,
        /// What to give instead, with a typical human value.
        fix: &'static str,
    },
    /// The duct is longer than the canal loop it is part of.
    #[error(
        "cupula duct_length_m = {duct_length_m} m is longer than its loop (2 pi loop_radius_m = {circumference_m} m); \
         use at most the circumference, e.g. (2/3) of it = {suggested_m:.4e} m"
    )]
    DuctLongerThanLoop {
        /// The duct length given (`duct_length_m`), m.
        duct_length_m: f64,
        /// The loop's circumference `2 pi loop_radius_m`, m.
        circumference_m: f64,
        /// A valid duct length, [`DUCT_ARC_FRACTION`] of the circumference, m.
        suggested_m: f64,
    },
    /// The time constants make the cupula critically damped or oscillating (`T_l <= 4 T_s`)
    /// instead of overdamped.
    #[error(
        "cupula is not overdamped: long_time_constant_s = {long_s} s must exceed 4 x the short time constant \
         ({short_s:.4e} s); raise long_time_constant_s (4-13 s in humans) or lower short_time_constant_override_s"
    )]
    NotOverdamped {
        /// The short time constant `T_s = M / R` (override or Poiseuille value), s.
        short_s: f64,
        /// The long time constant `T_l = R / K` given (`long_time_constant_s`), s.
        long_s: f64,
    },
}

impl CupulaParams {
    /// The defaults with both time constants set (the short one through
    /// `short_time_constant_override_s`).
    pub fn with_time_constants(short_s: f64, long_s: f64) -> Self {
        CupulaParams {
            long_time_constant_s: long_s,
            short_time_constant_override_s: Some(short_s),
            ..Self::default()
        }
    }

    /// Checks every field; the error names the field and a valid value.
    pub(crate) fn validate(&self) -> Result<(), CupulaParamError> {
        let fields: [(&'static str, f64, &'static str, &'static str); 7] = [
            (
                "loop_radius_m",
                self.loop_radius_m,
                "m",
                "use the canal's radius of curvature in metres, e.g. 3.2e-3",
            ),
            (
                "duct_radius_m",
                self.duct_radius_m,
                "m",
                "use the duct's inner radius in metres, e.g. 0.16e-3",
            ),
            (
                "duct_length_m",
                self.duct_length_m,
                "m",
                "use the duct's length in metres, e.g. 13.4e-3 (2/3 of the loop)",
            ),
            (
                "ampulla_radius_m",
                self.ampulla_radius_m,
                "m",
                "use the ampulla's radius in metres, e.g. 0.6e-3",
            ),
            (
                "density_kg_m3",
                self.density_kg_m3,
                "kg/m^3",
                "endolymph is about 1000 kg/m^3",
            ),
            (
                "viscosity_pa_s",
                self.viscosity_pa_s,
                "Pa s",
                "endolymph is about 0.85e-3 Pa s (not mPa s)",
            ),
            (
                "long_time_constant_s",
                self.long_time_constant_s,
                "s",
                "the textbook value is 5 s",
            ),
        ];
        for (name, value, unit, fix) in fields {
            if !(value.is_finite() && value > 0.0) {
                return Err(CupulaParamError::NotPositive {
                    name,
                    value,
                    unit,
                    fix,
                });
            }
        }
        if let Some(value) = self.short_time_constant_override_s {
            if !(value.is_finite() && value > 0.0) {
                return Err(CupulaParamError::NotPositive {
                    name: "short_time_constant_override_s",
                    value,
                    unit: "s",
                    fix: "leave it unset for the Poiseuille value rho a^2 / (8 mu) (3.76e-3 s), or give seconds",
                });
            }
        }
        let circumference_m = 2.0 * PI * self.loop_radius_m;
        if self.duct_length_m > circumference_m {
            return Err(CupulaParamError::DuctLongerThanLoop {
                duct_length_m: self.duct_length_m,
                circumference_m,
                suggested_m: DUCT_ARC_FRACTION * circumference_m,
            });
        }
        let short_s = self.short_time_constant_s();
        if self.long_time_constant_s <= 4.0 * short_s {
            return Err(CupulaParamError::NotOverdamped {
                short_s,
                long_s: self.long_time_constant_s,
            });
        }
        Ok(())
    }

    /// `rho a^2 / (8 mu)`, s: the short time constant of Poiseuille flow in the duct.
    pub(crate) fn poiseuille_short_time_constant_s(&self) -> f64 {
        self.density_kg_m3 * self.duct_radius_m.powi(2) / (8.0 * self.viscosity_pa_s)
    }

    /// `T_s = M / R`, s: the override if set, else the Poiseuille value.
    pub(crate) fn short_time_constant_s(&self) -> f64 {
        self.short_time_constant_override_s
            .unwrap_or_else(|| self.poiseuille_short_time_constant_s())
    }

    /// `M = rho L_d / (pi a^2)`, Pa s^2/m^3, scaled by `T_s / (rho a^2 / 8 mu)` when
    /// the short time constant is overridden.
    pub(crate) fn inertance(&self) -> f64 {
        let m = self.density_kg_m3 * self.duct_length_m / (PI * self.duct_radius_m.powi(2));
        match self.short_time_constant_override_s {
            Some(ts) => m * ts / self.poiseuille_short_time_constant_s(),
            None => m,
        }
    }

    /// `R = 8 mu L_d / (pi a^4)`, Pa s/m^3.
    pub(crate) fn resistance(&self) -> f64 {
        8.0 * self.viscosity_pa_s * self.duct_length_m / (PI * self.duct_radius_m.powi(4))
    }

    /// `K = R / T_l`, Pa/m^3.
    pub fn stiffness(&self) -> f64 {
        self.resistance() / self.long_time_constant_s
    }

    /// `rho 2 pi R_loop^2`, kg/m: pressure per unit angular acceleration (the loop's
    /// circulation `2 * area` times the density).
    pub(crate) fn rotation_drive_per_alpha(&self) -> f64 {
        self.density_kg_m3 * 2.0 * PI * self.loop_radius_m.powi(2)
    }

    /// Pressure across the cupula from a head angular acceleration `alpha_rad_s2` about
    /// the canal's arc normal, Pa: `-rho 2 pi R_loop^2 alpha` (the endolymph lags the
    /// head, so a positive acceleration drives flow in -s).
    pub(crate) fn rotation_drive_pa(&self, alpha_rad_s2: f64) -> f64 {
        -self.rotation_drive_per_alpha() * alpha_rad_s2
    }

    /// Apex displacement of the cupula, m, for a displaced volume `volume_m3`: a
    /// paraboloid of base radius `r_c` holding `V` has apex height `2 V / (pi r_c^2)`.
    pub(crate) fn apex_deflection_m(&self, volume_m3: f64) -> f64 {
        2.0 * volume_m3 / (PI * self.ampulla_radius_m.powi(2))
    }

    /// The system `M V'' + R V' + K V = P` for an [`crate::integrate::Integrator`].
    pub(crate) fn system(&self) -> SecondOrderSystem {
        SecondOrderSystem {
            m: self.inertance(),
            r: self.resistance(),
            k: self.stiffness(),
        }
    }

    /// A bound on `max(|V|, |V'|)` (m^3, m^3/s) for `crate::integrate::check_step`:
    /// ten times an upper bound on the state that any motion starting from rest (head
    /// velocity 0 at t = 0) can reach while the head's angular velocity about the
    /// canal normal stays within `max_head_velocity_rad_s` and the otoconia's pressure
    /// within `max_particle_pressure_pa`. Anything larger is a numerical blow-up.
    ///
    /// Derivation: with `G` the impulse response of `V` to `P / M`, integrating the
    /// rotation drive by parts (head velocity 0 at the start) gives
    /// `|V| <= kappa Omega int|G'| + (P / M) int|G|` and
    /// `|V'| <= kappa Omega (1 + int|G''|) + (P / M) int|G'|`, `kappa = rho 2 pi R^2 / M`;
    /// with the eigenvalues `l1, l2`: `int|G| <= (1/|l1| + 1/|l2|) / |l1 - l2|`,
    /// `int|G'| <= 2 / |l1 - l2|`, `int|G''| <= (|l1| + |l2|) / |l1 - l2|`.
    pub fn state_bound(&self, max_head_velocity_rad_s: f64, max_particle_pressure_pa: f64) -> f64 {
        let (l1, l2) = exact::eigenvalues(self);
        let gap = (l1 - l2).abs();
        let kappa_omega =
            self.rotation_drive_per_alpha() / self.inertance() * max_head_velocity_rad_s.abs();
        let g = max_particle_pressure_pa.abs() / self.inertance();
        let int_g = (1.0 / l1.abs() + 1.0 / l2.abs()) / gap;
        let int_g1 = 2.0 / gap;
        let int_g2 = (l1.abs() + l2.abs()) / gap;
        let v = kappa_omega * int_g1 + g * int_g;
        let v_dot = kappa_omega * (1.0 + int_g2) + g * int_g1;
        10.0 * v.max(v_dot)
    }
}

/// Closed-form responses of `V` (as `[V, V']`, m^3 and m^3/s) from rest, for the
/// overdamped system (`T_l > 4 T_s`; the functions return NaN otherwise). All three
/// head motions are about the canal's arc normal and start at `t = 0`.
///
/// With `b = R/M`, `c = K/M` and the eigenvalues `l1` (slow, `~ -1/T_l`) and `l2`
/// (fast, `~ -1/T_s`), the response to a constant drive `P / M = g` from rest is
/// `V = g (expm1(l1 t)/l1 - expm1(l2 t)/l2) / (l1 - l2)`, and the free response from
/// `[V0, V0']` is `((V0' - l2 V0) e^{l1 t} - (V0' - l1 V0) e^{l2 t}) / (l1 - l2)`.
pub mod exact {
    use super::CupulaParams;
    use crate::integrate::State2;
    use std::f64::consts::PI;

    /// `(slow, fast)` eigenvalues, 1/s, roots of `l^2 + b l + c = 0`
    /// (`fast = -(b + sqrt(b^2 - 4c)) / 2`, `slow = c / fast`).
    pub fn eigenvalues(p: &CupulaParams) -> (f64, f64) {
        let sys = p.system();
        let (b, c) = (sys.r / sys.m, sys.k / sys.m);
        let fast = -0.5 * (b + (b * b - 4.0 * c).sqrt());
        (c / fast, fast)
    }

    /// Free response from `x0 = [V0, V0']` after `t` seconds.
    pub fn free_response(p: &CupulaParams, x0: State2, t: f64) -> State2 {
        let (l1, l2) = eigenvalues(p);
        let (a1, a2) = (x0[1] - l2 * x0[0], x0[1] - l1 * x0[0]);
        let (e1, e2) = ((l1 * t).exp(), (l2 * t).exp());
        let d = l1 - l2;
        [(a1 * e1 - a2 * e2) / d, (l1 * a1 * e1 - l2 * a2 * e2) / d]
    }

    /// The state just after an ideal step of head angular velocity `omega_rad_s` at
    /// `t = 0` (an impulse of angular acceleration): `V = 0`, `V' = -rho 2 pi R^2 Omega / M`.
    pub fn velocity_step_initial_state(p: &CupulaParams, omega_rad_s: f64) -> State2 {
        [0.0, p.rotation_drive_pa(omega_rad_s) / p.inertance()]
    }

    /// (a) Response to an ideal step of head angular velocity `omega_rad_s` at `t = 0`:
    /// `V = V'(0) (e^{l1 t} - e^{l2 t}) / (l1 - l2)`.
    pub fn velocity_step(p: &CupulaParams, omega_rad_s: f64, t: f64) -> State2 {
        if t < 0.0 {
            return [0.0, 0.0];
        }
        free_response(p, velocity_step_initial_state(p, omega_rad_s), t)
    }

    /// Response from rest to a constant pressure `pressure_pa` applied from `t = 0`.
    pub fn constant_pressure(p: &CupulaParams, pressure_pa: f64, t: f64) -> State2 {
        if t <= 0.0 {
            return [0.0, 0.0];
        }
        let (l1, l2) = eigenvalues(p);
        let g = pressure_pa / p.inertance();
        let d = l1 - l2;
        [
            g * ((l1 * t).exp_m1() / l1 - (l2 * t).exp_m1() / l2) / d,
            g * ((l1 * t).exp() - (l2 * t).exp()) / d,
        ]
    }

    /// (b) Response to a head velocity ramp from 0 to `omega_rad_s` over `ramp_s`
    /// (constant acceleration `omega / ramp_s` on `[0, ramp_s]`, then constant
    /// velocity): [`constant_pressure`] up to `ramp_s`, then the free response from
    /// the state reached there.
    pub fn velocity_ramp(p: &CupulaParams, omega_rad_s: f64, ramp_s: f64, t: f64) -> State2 {
        let pressure = p.rotation_drive_pa(omega_rad_s / ramp_s);
        if t <= ramp_s {
            constant_pressure(p, pressure, t)
        } else {
            free_response(p, constant_pressure(p, pressure, ramp_s), t - ramp_s)
        }
    }

    /// (c) Response to a head angular velocity `omega_rad_s sin(2 pi f t)` from rest
    /// (acceleration `omega 2 pi f cos(2 pi f t)` for `t >= 0`), transient included:
    /// the steady state `Re(H g0 e^{i w t})`, `H = 1 / (c - w^2 + i b w)`, plus the free
    /// response that cancels its initial state.
    pub fn sinusoidal_velocity(p: &CupulaParams, omega_rad_s: f64, freq_hz: f64, t: f64) -> State2 {
        if t < 0.0 {
            return [0.0, 0.0];
        }
        let sys = p.system();
        let (b, c) = (sys.r / sys.m, sys.k / sys.m);
        let w = 2.0 * PI * freq_hz;
        let g0 = p.rotation_drive_pa(omega_rad_s * w) / sys.m;
        let (re, im) = (c - w * w, b * w);
        let den = re * re + im * im;
        let (h_re, h_im) = (re / den, -im / den);
        let steady = |t: f64| {
            let (s, co) = (w * t).sin_cos();
            [
                g0 * (h_re * co - h_im * s),
                g0 * w * (-h_re * s - h_im * co),
            ]
        };
        let x_p0 = steady(0.0);
        let x_p = steady(t);
        let x_h = free_response(p, [-x_p0[0], -x_p0[1]], t);
        [x_p[0] + x_h[0], x_p[1] + x_h[1]]
    }
}

#[cfg(test)]
mod tests {
    //! The cupula's parameters and closed forms, and the integrators against them on
    //! the head motions the simulator sees: velocity steps, ramps, head impulses,
    //! sinusoids and vibration, at the human time constants and at T_s / T_l = 1e-5.

    use super::*;
    use crate::integrate::{
        integrate, Exponential, InstabilityError, Integrator, Rk4, State2, TrBdf2,
    };

    const DEG: f64 = std::f64::consts::PI / 180.0;

    /// Integrates piecewise: each `(t_end, u)` segment from the previous end, so that
    /// breakpoints fall on step boundaries. Samples after every step.
    fn run(
        integ: &dyn Integrator,
        p: &CupulaParams,
        x0: State2,
        segments: &[(f64, &dyn Fn(f64) -> f64)],
        dt: f64,
        bound: f64,
    ) -> Result<Vec<(f64, State2)>, InstabilityError> {
        let sys = p.system();
        let (mut t0, mut x) = (0.0, x0);
        let mut out = Vec::new();
        for &(t1, u) in segments {
            x = integrate(integ, &sys, x, t0, t1, dt, u, bound, &mut |t, x| {
                out.push((t, x))
            })?;
            t0 = t1;
        }
        Ok(out)
    }

    /// `max |V - V_exact| / max |V_exact|` over the samples (`i` = 0: V, 1: V').
    fn rel_error(traj: &[(f64, State2)], exact: &dyn Fn(f64) -> State2, i: usize) -> f64 {
        let (mut err, mut scale) = (0.0f64, 0.0f64);
        for &(t, x) in traj {
            let e = exact(t);
            err = err.max((x[i] - e[i]).abs());
            scale = scale.max(e[i].abs());
        }
        err / scale
    }

    /// Like [`rel_error`] over the samples at `t >= t_from`, still relative to the
    /// peak over all samples.
    fn rel_error_from(traj: &[(f64, State2)], exact: &dyn Fn(f64) -> State2, t_from: f64) -> f64 {
        let scale = traj
            .iter()
            .map(|&(t, _)| exact(t)[0].abs())
            .fold(0.0, f64::max);
        let err = traj
            .iter()
            .filter(|(t, _)| *t >= t_from)
            .map(|&(t, x)| (x[0] - exact(t)[0]).abs())
            .fold(0.0, f64::max);
        err / scale
    }

    fn peak_abs(traj: &[(f64, State2)], i: usize) -> f64 {
        traj.iter().map(|(_, x)| x[i].abs()).fold(0.0, f64::max)
    }

    #[test]
    fn default_derived_values() {
        let p = CupulaParams::default();
        p.validate().unwrap();
        let ts = p.short_time_constant_s();
        let (l1, l2) = exact::eigenvalues(&p);
        println!(
            "defaults: L_d = {:.4e} m, M = {:.4e} Pa s^2/m^3, R = {:.4e} Pa s/m^3, K = {:.4e} Pa/m^3, \
             T_s = {ts:.4e} s, eigenvalues {l1:.6} and {l2:.3} 1/s (decay times {:.6} s and {:.4e} s), \
             drive {:.4e} Pa per rad/s^2, apex {:.4e} m per m^3",
            p.duct_length_m,
            p.inertance(),
            p.resistance(),
            p.stiffness(),
            -1.0 / l1,
            -1.0 / l2,
            p.rotation_drive_per_alpha(),
            p.apex_deflection_m(1.0)
        );
        assert!((p.duct_length_m - 13.404e-3).abs() < 1e-6);
        assert!((ts - 1000.0 * 0.16e-3f64.powi(2) / (8.0 * 0.85e-3)).abs() < 1e-15);
        assert!((ts - 3.76e-3).abs() < 0.01e-3, "{ts}");
        assert!((p.inertance() / p.resistance() - ts).abs() < 1e-15);
        assert!((p.resistance() / p.stiffness() - 5.0).abs() < 1e-12);
        // The slow decay time is T_l (1 + sqrt(1 - 4 T_s/T_l)) / 2 ~ T_l - T_s.
        assert!((-1.0 / l1 - (5.0 - ts)).abs() < 1e-5);
        // Overriding T_s scales only the inertance.
        let q = CupulaParams::with_time_constants(50e-6, 5.0);
        assert!((q.short_time_constant_s() - 50e-6).abs() < 1e-18);
        assert!((q.inertance() / q.resistance() - 50e-6).abs() < 1e-15);
        assert_eq!(q.resistance(), p.resistance());
    }

    #[test]
    fn validate_names_the_parameter_and_the_fix() {
        let p = CupulaParams {
            duct_radius_m: -1.0,
            ..CupulaParams::default()
        };
        let e = p.validate().unwrap_err().to_string();
        println!("{e}");
        assert!(e.contains("duct_radius_m") && e.contains("0.16e-3"), "{e}");
        let p = CupulaParams {
            viscosity_pa_s: f64::NAN,
            ..CupulaParams::default()
        };
        assert!(p
            .validate()
            .unwrap_err()
            .to_string()
            .contains("viscosity_pa_s"));
        let p = CupulaParams {
            short_time_constant_override_s: Some(0.0),
            ..CupulaParams::default()
        };
        assert!(p
            .validate()
            .unwrap_err()
            .to_string()
            .contains("short_time_constant_override_s"));
        let e = CupulaParams::with_time_constants(2.0, 5.0)
            .validate()
            .unwrap_err();
        println!("{e}");
        assert!(matches!(e, CupulaParamError::NotOverdamped { .. }));
        let p = CupulaParams {
            duct_length_m: 0.1,
            ..CupulaParams::default()
        };
        assert!(matches!(
            p.validate(),
            Err(CupulaParamError::DuctLongerThanLoop { .. })
        ));
        let p: CupulaParams = toml::from_str("long_time_constant_s = 13.2").unwrap();
        assert_eq!(
            p,
            CupulaParams {
                long_time_constant_s: 13.2,
                ..CupulaParams::default()
            }
        );
    }

    /// Central-difference residual of `M V'' + R V' + K V - P(t)` and of `V' - dV/dt`,
    /// relative to the largest term.
    fn residuals(
        p: &CupulaParams,
        f: &dyn Fn(f64) -> State2,
        pressure: &dyn Fn(f64) -> f64,
        t: f64,
    ) -> (f64, f64) {
        let h = 1e-7;
        let (xm, x, xp) = (f(t - h), f(t), f(t + h));
        let dv = (xp[0] - xm[0]) / (2.0 * h);
        let ddv = (xp[1] - xm[1]) / (2.0 * h);
        let terms = [
            p.inertance() * ddv,
            p.resistance() * x[1],
            p.stiffness() * x[0],
            pressure(t),
        ];
        let scale = terms.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let ode = (terms[0] + terms[1] + terms[2] - terms[3]).abs() / scale;
        let kin = (dv - x[1]).abs() / x[1].abs().max(dv.abs());
        (ode, kin)
    }

    #[test]
    fn closed_forms_satisfy_the_equation_and_start_from_rest() {
        for p in [
            CupulaParams::default(),
            CupulaParams::with_time_constants(50e-6, 5.0),
        ] {
            let omega = 100.0 * DEG;
            let (tr, f) = (0.1, 2.0);
            let w = 2.0 * PI * f;
            let ramp_p = p.rotation_drive_pa(omega / tr);
            type Case = (
                &'static str,
                Box<dyn Fn(f64) -> State2>,
                Box<dyn Fn(f64) -> f64>,
            );
            let cases: [Case; 3] = [
                (
                    "step",
                    Box::new(move |t| exact::velocity_step(&p, omega, t)),
                    Box::new(|_| 0.0),
                ),
                (
                    "ramp",
                    Box::new(move |t| exact::velocity_ramp(&p, omega, tr, t)),
                    Box::new(move |t| if t < tr { ramp_p } else { 0.0 }),
                ),
                (
                    "sinusoid",
                    Box::new(move |t| exact::sinusoidal_velocity(&p, omega, f, t)),
                    Box::new(move |t| p.rotation_drive_pa(omega * w * (w * t).cos())),
                ),
            ];
            let ts = p.short_time_constant_s();
            for (name, v, pr) in &cases {
                let mut worst = (0.0f64, 0.0f64);
                for t in [2.0 * ts, 10.0 * ts, 0.05, 0.09, 0.11, 0.3, 1.0, 4.0] {
                    let (ode, kin) = residuals(&p, v.as_ref(), pr.as_ref(), t);
                    worst = (worst.0.max(ode), worst.1.max(kin));
                }
                println!(
                    "T_s = {ts:.2e}: {name:8} ODE residual {:.1e}, V' vs dV/dt {:.1e}",
                    worst.0, worst.1
                );
                assert!(worst.0 < 1e-5 && worst.1 < 1e-6, "{name}: {worst:?}");
            }
            // Initial states and the ramp's continuity at its end.
            let (v0, ic) = (
                exact::velocity_step(&p, omega, 0.0),
                exact::velocity_step_initial_state(&p, omega),
            );
            assert!(
                v0[0].abs() < 1e-15 * ic[1].abs() * ts
                    && (v0[1] - ic[1]).abs() < 1e-14 * ic[1].abs(),
                "{v0:?}"
            );
            let s0 = exact::sinusoidal_velocity(&p, omega, f, 0.0);
            let (v_amp, vd_amp) = (omega * ts * ic[1].abs() / omega, ic[1].abs());
            assert!(
                s0[0].abs() < 1e-12 * v_amp && s0[1].abs() < 1e-12 * vd_amp,
                "{s0:?}"
            );
            let (a, b) = (
                exact::velocity_ramp(&p, omega, tr, tr),
                exact::velocity_ramp(&p, omega, tr, tr * (1.0 + 1e-12)),
            );
            assert!(
                (a[0] - b[0]).abs() < 1e-9 * a[0].abs() && (a[1] - b[1]).abs() < 1e-6 * a[1].abs()
            );
            // A ramp of vanishing duration is the step (delayed by half the ramp).
            let tiny = 1e-7;
            let (r, s) = (
                exact::velocity_ramp(&p, omega, tiny, 1.0),
                exact::velocity_step(&p, omega, 1.0 - 0.5 * tiny),
            );
            assert!((r[0] - s[0]).abs() < 1e-9 * s[0].abs(), "{r:?} {s:?}");
        }
    }

    #[test]
    fn exponential_matches_the_closed_forms() {
        let p = CupulaParams::default(); // T_s = 3.76 ms, T_l = 5 s
        let omega = 100.0 * DEG;
        let bound = p.state_bound(omega, 0.0);
        // (a) Velocity step, from the post-impulse state, dt = 5 ms (200 Hz), 20 s.
        let x0 = exact::velocity_step_initial_state(&p, omega);
        let traj = run(&Exponential, &p, x0, &[(20.0, &|_| 0.0)], 5e-3, bound).unwrap();
        let exact_step = |t: f64| exact::velocity_step(&p, omega, t);
        let (e0, e1) = (
            rel_error(&traj, &exact_step, 0),
            rel_error(&traj, &exact_step, 1),
        );
        println!("exponential, step 100 deg/s, dt = 5 ms: rel error V {e0:.2e}, V' {e1:.2e}");
        assert!(e0 < 1e-6 && e1 < 1e-6);
        // (b) Velocity ramp to 100 deg/s in 0.1 s, dt = 5 ms, breakpoint on a step.
        let tr = 0.1;
        let pa = p.rotation_drive_pa(omega / tr);
        let traj = run(
            &Exponential,
            &p,
            [0.0, 0.0],
            &[(tr, &|_| pa), (20.0, &|_| 0.0)],
            5e-3,
            bound,
        )
        .unwrap();
        let exact_ramp = |t: f64| exact::velocity_ramp(&p, omega, tr, t);
        let (e0, e1) = (
            rel_error(&traj, &exact_ramp, 0),
            rel_error(&traj, &exact_ramp, 1),
        );
        println!(
            "exponential, ramp to 100 deg/s in 0.1 s, dt = 5 ms: rel error V {e0:.2e}, V' {e1:.2e}"
        );
        assert!(e0 < 1e-6 && e1 < 1e-6);
        // (c) Sinusoid 100 deg/s at 2 Hz from rest, 2 s. Input linear over each step is
        // the only approximation: error ~ (2 pi f dt)^2 / 12 = 1.3e-7 at dt = 1e-4 s.
        let (f, dt) = (2.0, 1e-4);
        let w = 2.0 * PI * f;
        let u = |t: f64| p.rotation_drive_pa(omega * w * (w * t).cos());
        let traj = run(&Exponential, &p, [0.0, 0.0], &[(2.0, &u)], dt, bound).unwrap();
        let exact_sin = |t: f64| exact::sinusoidal_velocity(&p, omega, f, t);
        let (e0, e1) = (
            rel_error(&traj, &exact_sin, 0),
            rel_error(&traj, &exact_sin, 1),
        );
        println!(
            "exponential, sinusoid 100 deg/s 2 Hz, dt = 1e-4 s: rel error V {e0:.2e}, V' {e1:.2e}"
        );
        assert!(e0 < 1e-6 && e1 < 1e-6);
    }

    #[test]
    fn peak_deflection_of_a_100_dps_step() {
        let p = CupulaParams::default();
        let omega = 100.0 * DEG;
        let x0 = exact::velocity_step_initial_state(&p, omega);
        let traj = run(&Exponential, &p, x0, &[(1.0, &|_| 0.0)], 1e-4, f64::MAX).unwrap();
        let (peak_v, t_peak) = traj
            .iter()
            .map(|&(t, x)| (x[0].abs(), t))
            .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
        let apex = p.apex_deflection_m(peak_v);
        // Estimate: V_peak ~ |V'(0)| T_s = 2 pi R^2 Omega T_s (pi a^2) / L_d.
        let estimate = x0[1].abs() * p.short_time_constant_s();
        println!(
            "100 deg/s step: peak |V| = {:.3e} m^3 ({:.2} pL) at t = {:.1} ms (estimate |V'(0)| T_s = {:.3e}), \
             mean cupula displacement {:.3} um, apex deflection {:.3} um, duct fluid displacement {:.1} um",
            peak_v,
            peak_v * 1e15,
            t_peak * 1e3,
            estimate,
            peak_v / (PI * p.ampulla_radius_m.powi(2)) * 1e6,
            apex * 1e6,
            peak_v / (PI * p.duct_radius_m.powi(2)) * 1e6
        );
        assert!((peak_v / estimate - 1.0).abs() < 0.01);
        // Order of micrometres (Oman & Young 1972: the cupula's middle moves < ~3 um in
        // vigorous natural motion). This lumped model gives 4.47 um at the apex and
        // 2.23 um mean (V / (pi r_c^2)) for 100 deg/s: V_peak ~ 1.5 R Omega T_s pi a^2
        // (the full-loop drive over the duct-only inertance), spread over the ampulla.
        // Consistency check: 2 deg/s ~ 50 pL here, ~30 pL in Squires et al. 2004.
        assert!((1e-6..1e-5).contains(&apex), "apex {apex:e} m");
    }

    #[test]
    fn deflection_decays_with_the_long_time_constant() {
        let p = CupulaParams::default();
        let omega = 100.0 * DEG;
        let x0 = exact::velocity_step_initial_state(&p, omega);
        let traj = run(&Exponential, &p, x0, &[(20.0, &|_| 0.0)], 0.01, f64::MAX).unwrap();
        // Least-squares slope of ln|V| over t in [1, 20] s.
        let pts: Vec<(f64, f64)> = traj
            .iter()
            .filter(|(t, _)| *t >= 1.0)
            .map(|&(t, x)| (t, x[0].abs().ln()))
            .collect();
        let n = pts.len() as f64;
        let (mt, my) = (
            pts.iter().map(|q| q.0).sum::<f64>() / n,
            pts.iter().map(|q| q.1).sum::<f64>() / n,
        );
        let slope = pts.iter().map(|q| (q.0 - mt) * (q.1 - my)).sum::<f64>()
            / pts.iter().map(|q| (q.0 - mt).powi(2)).sum::<f64>();
        let tau = -1.0 / slope;
        println!(
            "fitted decay time {tau:.5} s (T_l = {} s, T_l - T_s = {:.5} s)",
            p.long_time_constant_s,
            5.0 - p.short_time_constant_s()
        );
        assert!((tau / p.long_time_constant_s - 1.0).abs() < 0.02);
    }

    /// The head impulse: 6000 deg/s^2 until 300 deg/s (50 ms), then either holding
    /// 300 deg/s ("hold") or decelerating at the same rate back to rest ("stop").
    #[test]
    fn head_impulse_stays_bounded_and_matches_the_closed_form() {
        let (accel, peak) = (6000.0 * DEG, 300.0 * DEG);
        let tr = peak / accel;
        for p in [
            CupulaParams::default(),
            CupulaParams::with_time_constants(50e-6, 5.0),
        ] {
            let pa = p.rotation_drive_pa(accel);
            let bound = p.state_bound(peak, 0.0);
            let hold = |t: f64| exact::velocity_ramp(&p, peak, tr, t);
            let stop = |t: f64| {
                let (a, b) = (
                    exact::velocity_ramp(&p, peak, tr, t),
                    exact::velocity_ramp(&p, peak, tr, t - tr),
                );
                [a[0] - b[0], a[1] - b[1]]
            };
            let hold_segments: [(f64, &dyn Fn(f64) -> f64); 2] = [(tr, &|_| pa), (2.0, &|_| 0.0)];
            let stop_segments: [(f64, &dyn Fn(f64) -> f64); 3] =
                [(tr, &|_| pa), (2.0 * tr, &|_| -pa), (2.0, &|_| 0.0)];
            let ts = p.short_time_constant_s();
            let peak_apex = p.apex_deflection_m(
                run(&Exponential, &p, [0.0; 2], &hold_segments, 1e-4, bound)
                    .map(|t| peak_abs(&t, 0))
                    .unwrap(),
            );
            println!(
                "head impulse, T_s = {ts:.2e} s: peak apex deflection {:.2} um (hold)",
                peak_apex * 1e6
            );
            for integ in [&Exponential as &dyn Integrator, &TrBdf2, &Rk4] {
                for dt in [1e-3, 5e-3, 0.1] {
                    for (name, segs, exact) in [
                        ("hold", &hold_segments[..], &hold as &dyn Fn(f64) -> State2),
                        ("stop", &stop_segments[..], &stop),
                    ] {
                        let res = run(integ, &p, [0.0; 2], segs, dt, bound);
                        let stable = integ.max_stable_dt(&p.system()).is_none_or(|lim| dt <= lim);
                        match res {
                            Ok(traj) => {
                                let e = rel_error(&traj, exact, 0);
                                let e_late = rel_error_from(&traj, exact, 0.2);
                                println!(
                                    "  {:12} {name} dt = {dt:5}: peak-relative error in V {e:.2e} (t >= 0.2 s: {e_late:.2e})",
                                    integ.name()
                                );
                                assert!(
                                    stable,
                                    "{} should have been caught at dt = {dt}",
                                    integ.name()
                                );
                                let tol = match integ.name() {
                                    "exponential" => 1e-9,
                                    _ if dt <= 1e-3 => 1e-2,
                                    _ => 0.5,
                                };
                                assert!(e < tol, "{} {name} dt = {dt}: {e:e}", integ.name());
                                // TR-BDF2 damps the fast mode by |R(z)| ~ 0.1-0.15 per
                                // step at z = -13..-27 (dt = 0.05-0.1 s): 1.5 % is left
                                // at 0.2 s after the "stop" at dt = 0.1 s.
                                let tol_late = if dt <= 5e-3 { 1e-3 } else { 5e-2 };
                                assert!(
                                    e_late < tol_late,
                                    "{} {name} dt = {dt}: late {e_late:e}",
                                    integ.name()
                                );
                            }
                            Err(err) => {
                                println!("  {:12} {name} dt = {dt:5}: {err}", integ.name());
                                assert!(!stable, "{err}");
                            }
                        }
                    }
                }
            }
        }
    }

    /// A 52 Hz head vibration of 10 deg/s amplitude from rest.
    #[test]
    fn vibration_52_hz_stays_bounded_and_matches_the_closed_form() {
        let (omega, f) = (10.0 * DEG, 52.0);
        let w = 2.0 * PI * f;
        for p in [
            CupulaParams::default(),
            CupulaParams::with_time_constants(50e-6, 5.0),
        ] {
            let bound = p.state_bound(omega, 0.0);
            let u = |t: f64| p.rotation_drive_pa(omega * w * (w * t).cos());
            let exact = |t: f64| exact::sinusoidal_velocity(&p, omega, f, t);
            let ts = p.short_time_constant_s();
            let fine = run(&Exponential, &p, [0.0; 2], &[(1.0, &u)], 1e-5, bound).unwrap();
            let amp: f64 = fine
                .iter()
                .filter(|(t, _)| *t > 0.5)
                .map(|(_, x)| x[0].abs())
                .fold(0.0, f64::max);
            println!(
                "52 Hz, 10 deg/s, T_s = {ts:.2e} s: steady amplitude {:.3e} m^3, apex {:.1} nm; exponential dt = 1e-5 rel error {:.1e}",
                amp,
                p.apex_deflection_m(amp) * 1e9,
                rel_error(&fine, &exact, 0)
            );
            for integ in [&Exponential as &dyn Integrator, &TrBdf2, &Rk4] {
                for dt in [1e-4, 1e-3, 5e-3, 0.1] {
                    let stable = integ.max_stable_dt(&p.system()).is_none_or(|lim| dt <= lim);
                    match run(integ, &p, [0.0; 2], &[(1.0, &u)], dt, bound) {
                        Ok(traj) => {
                            let e = rel_error(&traj, &exact, 0);
                            println!("  {:12} dt = {dt:6}: rel error V {e:.2e}", integ.name());
                            assert!(
                                stable,
                                "{} should have been caught at dt = {dt}",
                                integ.name()
                            );
                            // Bounded by the physics (`run` checks every step against
                            // `bound`) at every dt; accurate only where dt resolves the
                            // 52 Hz input (dt = 0.1 s samples it as a 2 Hz alias).
                            assert!(traj
                                .iter()
                                .all(|(_, x)| x[0].abs().max(x[1].abs()) <= bound));
                            if dt <= 1e-4 {
                                // Exponential: (w dt)^2 / 12 = 8.9e-5; TR-BDF2 up to
                                // (w dt)^2 = 1.1e-3 when stiff; RK4 at |lambda dt| = 2
                                // (T_s = 50 us) is stable but not yet asymptotic: 3.2e-3.
                                assert!(e < 5e-3, "{} dt = {dt}: {e:e}", integ.name());
                            }
                        }
                        Err(err) => {
                            println!("  {:12} dt = {dt:6}: {err}", integ.name());
                            assert!(!stable, "{err}");
                        }
                    }
                }
            }
        }
    }
}
