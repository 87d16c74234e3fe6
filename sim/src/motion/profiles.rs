//! Analytic angular-velocity profiles about a fixed head axis.
//!
//! The head starts upright and turns about a unit axis `n` fixed in the head frame at
//! the rate `w(t)`; because the axis is fixed, the orientation is exactly
//! `R(t) = exp(theta(t) n)` with `theta` the closed-form integral of `w`, the head-frame
//! angular velocity is `w n` and the angular acceleration `w' n`. The specific force is
//! gravity in the head frame plus, with a pivot offset, the acceleration of the
//! labyrinth about the pivot (`kinematics::specific_force_at`).
//!
//! Shapes: a velocity [`StepParams`] (linear rise), a [`RampParams`] (constant angular
//! acceleration), a [`SinusoidParams`], and the thesis' smooth steps
//! [`Profile::W1`] / [`Profile::W2`] ([`ThesisStepParams`]).
//!
//! ## The thesis' profiles w1 and w2
//!
//! Contribution I (thesis section "Boundary conditions", Fig. 6) imposes two angular
//! velocity functions, "profile w1" and "profile w2", that take the canal from rest to
//! pi/2 rad/s, after Selva et al. 2010 and Wu et al. 2011. The thesis plots them but
//! gives no formulas; its text fixes three facts: both end at pi/2 rad/s, both have
//! "stabilized (after a 0.5 s period)", and at t = 0.1 s the velocity under w1 is
//! "three times higher", "in accordance with the velocity applied ... as shown in
//! Fig. 6". We therefore choose smooth closed forms with those properties (our
//! choice, not the thesis' formulas): the quintic minimum-jerk rise
//! `w(t) = W S((t - t0) / T)`, `S(u) = 10u^3 - 15u^4 + 6u^5` (zero angular acceleration
//! and jerk at both ends), with `T = 0.5 s` for w2 and `T = 0.3247 s` for w1, the rise
//! for which `w1(0.1 s) = 3 w2(0.1 s)` (S(0.1/0.3247) = 3 S(0.2) to 4 digits).

use super::kinematics;
use super::{HeadMotion, HeadState};
use crate::math::{exp_map, Vector};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use thiserror::Error;

/// Rise time used for an ideal velocity step (`rise_s = 0`), s. The rate ramps
/// linearly over this time, so the angular acceleration is `rate / IDEAL_STEP_RISE_S`
/// for 1 us and zero otherwise: its integral is the step, but a solver whose steps
/// are longer than 1 us sees the step in the angular velocity, not in the
/// acceleration. Give `rise_s` longer than the time step to resolve it.
pub const IDEAL_STEP_RISE_S: f64 = 1e-6;

/// Rise time of the thesis' profile w2, s (quintic rise, "stabilized after 0.5 s").
pub const W2_RISE_S: f64 = 0.5;

/// Rise time of the thesis' profile w1, s: w1(0.1 s) = 3 w2(0.1 s) (see the module
/// documentation).
pub const W1_RISE_S: f64 = 0.3247;

/// A velocity step: 0 until `start_s`, a linear rise over `rise_s`, then `rate_deg_s`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StepParams {
    /// Final rate, deg/s. Default 90 (pi/2 rad/s, the thesis' rate).
    pub rate_deg_s: f64,
    /// Start of the rise, s. Default 0.
    pub start_s: f64,
    /// Rise time, s; 0 is an ideal step ([`IDEAL_STEP_RISE_S`]). Default 0.
    pub rise_s: f64,
}

impl Default for StepParams {
    fn default() -> Self {
        Self {
            rate_deg_s: 90.0,
            start_s: 0.0,
            rise_s: 0.0,
        }
    }
}

/// A constant angular acceleration from `start_s`, for `ramp_s` (then a constant rate)
/// or for ever.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RampParams {
    /// Angular acceleration, deg/s^2. Default 90.
    pub accel_deg_s2: f64,
    /// Start, s. Default 0.
    pub start_s: f64,
    /// Duration of the acceleration, s; none = to the end. Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ramp_s: Option<f64>,
}

impl Default for RampParams {
    fn default() -> Self {
        Self {
            accel_deg_s2: 90.0,
            start_s: 0.0,
            ramp_s: None,
        }
    }
}

/// `w(t) = A sin(2 pi f t + phase)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SinusoidParams {
    /// Peak rate, deg/s. Default 60 (the rotary-chair range; no canonical value).
    pub amplitude_deg_s: f64,
    /// Frequency, Hz. Default 0.5.
    pub frequency_hz: f64,
    /// Phase, deg. Default 0 (starts at rest, accelerating).
    pub phase_deg: f64,
}

impl Default for SinusoidParams {
    fn default() -> Self {
        Self {
            amplitude_deg_s: 60.0,
            frequency_hz: 0.5,
            phase_deg: 0.0,
        }
    }
}

/// The thesis' smooth steps w1 and w2 (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ThesisStepParams {
    /// Final rate, deg/s. Default 90 (pi/2 rad/s).
    pub rate_deg_s: f64,
    /// Start of the rise, s. Default 0.
    pub start_s: f64,
}

impl Default for ThesisStepParams {
    fn default() -> Self {
        Self {
            rate_deg_s: 90.0,
            start_s: 0.0,
        }
    }
}

/// The rate of turn as a function of time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Profile {
    /// A velocity step with a linear rise.
    Step(StepParams),
    /// A constant angular acceleration.
    Ramp(RampParams),
    /// A sinusoidal rate.
    Sinusoid(SinusoidParams),
    /// The thesis' profile w1: quintic rise to the rate over [`W1_RISE_S`].
    W1(ThesisStepParams),
    /// The thesis' profile w2: quintic rise to the rate over [`W2_RISE_S`].
    W2(ThesisStepParams),
}

/// Which profile, by its scene-file name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum ProfileShape {
    Step,
    Ramp,
    Sinusoid,
    W1,
    W2,
}

/// Why a profile motion could not be declared or built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ProfileError {
    /// The rotation axis is zero or not finite.
    #[error("profile axis {axis:?}: expected a finite, non-zero vector (head frame)")]
    BadAxis {
        /// The axis as given, head frame.
        axis: [f64; 3],
    },
    /// A parameter (or the duration) is out of its range.
    #[error("profile `{param}` = {value}: expected {expected}")]
    InvalidParam {
        /// The parameter's key, e.g. `"frequency_hz"`.
        param: &'static str,
        /// Its value, in the key's unit.
        value: f64,
        /// The accepted range, in words.
        expected: &'static str,
    },
    /// The keys do not fit the shape's params struct (an unknown key, a wrong type).
    #[error("{shape} profile parameters: {}", .source.message())]
    Params {
        /// The shape's scene-file name (`step`, `ramp`, `sinusoid`, `w1`, `w2`).
        shape: &'static str,
        /// Why the keys did not decode into the params struct.
        source: toml::de::Error,
    },
}

/// Minimum-jerk rise `W S(u)` over `rise` from `t0`: (rate, accel, angle) in rad units.
fn quintic(w: f64, t0: f64, rise: f64, t: f64) -> (f64, f64, f64) {
    let dt = t - t0;
    if dt <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    if dt >= rise {
        // Integral of S over [0, 1] is 1/2.
        return (w, 0.0, w * (0.5 * rise + dt - rise));
    }
    let u = dt / rise;
    let angle = w * rise * u.powi(4) * (2.5 - 3.0 * u + u * u);
    (
        w * kinematics::min_jerk(u),
        w * kinematics::min_jerk_rate(u) / rise,
        angle,
    )
}

impl Profile {
    /// The scene-file name of the shape.
    pub(crate) fn shape_name(&self) -> &'static str {
        match self {
            Profile::Step(_) => "step",
            Profile::Ramp(_) => "ramp",
            Profile::Sinusoid(_) => "sinusoid",
            Profile::W1(_) => "w1",
            Profile::W2(_) => "w2",
        }
    }

    /// Rate, angular acceleration and turned angle at `t_s` (rad/s, rad/s^2, rad).
    pub(crate) fn eval(&self, t: f64) -> (f64, f64, f64) {
        match *self {
            Profile::Step(p) => {
                let w = p.rate_deg_s.to_radians();
                let rise = if p.rise_s > 0.0 {
                    p.rise_s
                } else {
                    IDEAL_STEP_RISE_S
                };
                let dt = t - p.start_s;
                if dt <= 0.0 {
                    (0.0, 0.0, 0.0)
                } else if dt < rise {
                    (w * dt / rise, w / rise, 0.5 * w * dt * dt / rise)
                } else {
                    (w, 0.0, w * (0.5 * rise + dt - rise))
                }
            }
            Profile::Ramp(p) => {
                let a = p.accel_deg_s2.to_radians();
                let dt = t - p.start_s;
                let end = p.ramp_s.unwrap_or(f64::INFINITY);
                if dt <= 0.0 {
                    (0.0, 0.0, 0.0)
                } else if dt < end {
                    (a * dt, a, 0.5 * a * dt * dt)
                } else {
                    let w = a * end;
                    (w, 0.0, 0.5 * a * end * end + w * (dt - end))
                }
            }
            Profile::Sinusoid(p) => {
                let amp = p.amplitude_deg_s.to_radians();
                let om = 2.0 * PI * p.frequency_hz;
                let ph = p.phase_deg.to_radians();
                let x = om * t + ph;
                (
                    amp * x.sin(),
                    amp * om * x.cos(),
                    amp / om * (ph.cos() - x.cos()),
                )
            }
            Profile::W1(p) => quintic(p.rate_deg_s.to_radians(), p.start_s, W1_RISE_S, t),
            Profile::W2(p) => quintic(p.rate_deg_s.to_radians(), p.start_s, W2_RISE_S, t),
        }
    }

    /// The rate of turn `w` at `t_s` (s), rad/s.
    pub fn rate_rad_s(&self, t_s: f64) -> f64 {
        self.eval(t_s).0
    }
    /// The angular acceleration `w'` at `t_s` (s), rad/s^2.
    pub fn accel_rad_s2(&self, t_s: f64) -> f64 {
        self.eval(t_s).1
    }
    /// The angle turned since t = 0, `theta = int_0^t w`, at `t_s` (s), rad.
    pub fn angle_rad(&self, t_s: f64) -> f64 {
        self.eval(t_s).2
    }

    fn validate(&self) -> Result<(), ProfileError> {
        let bad = |param, value, expected| {
            Err(ProfileError::InvalidParam {
                param,
                value,
                expected,
            })
        };
        let finite = |param: &'static str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                bad(param, v, "a finite number")
            }
        };
        match *self {
            Profile::Step(p) => {
                finite("rate_deg_s", p.rate_deg_s)?;
                finite("start_s", p.start_s)?;
                if !(p.rise_s.is_finite() && p.rise_s >= 0.0) {
                    return bad("rise_s", p.rise_s, "a rise time >= 0 s (0 = ideal step)");
                }
            }
            Profile::Ramp(p) => {
                finite("accel_deg_s2", p.accel_deg_s2)?;
                finite("start_s", p.start_s)?;
                if let Some(r) = p.ramp_s {
                    if !(r.is_finite() && r > 0.0) {
                        return bad("ramp_s", r, "a duration > 0 s");
                    }
                }
            }
            Profile::Sinusoid(p) => {
                finite("amplitude_deg_s", p.amplitude_deg_s)?;
                finite("phase_deg", p.phase_deg)?;
                if !(p.frequency_hz.is_finite() && p.frequency_hz > 0.0) {
                    return bad("frequency_hz", p.frequency_hz, "a frequency > 0 Hz");
                }
            }
            Profile::W1(p) | Profile::W2(p) => {
                finite("rate_deg_s", p.rate_deg_s)?;
                finite("start_s", p.start_s)?;
            }
        }
        Ok(())
    }

    /// The profile `shape` with its defaults overridden by `table` (the params struct's
    /// keys; unknown keys are errors).
    pub(crate) fn from_table(
        shape: ProfileShape,
        table: &toml::Table,
    ) -> Result<Self, ProfileError> {
        let v = toml::Value::Table(table.clone());
        let err = |shape: &'static str| {
            move |source: toml::de::Error| ProfileError::Params { shape, source }
        };
        let p = match shape {
            ProfileShape::Step => Profile::Step(v.try_into().map_err(err("step"))?),
            ProfileShape::Ramp => Profile::Ramp(v.try_into().map_err(err("ramp"))?),
            ProfileShape::Sinusoid => Profile::Sinusoid(v.try_into().map_err(err("sinusoid"))?),
            ProfileShape::W1 => Profile::W1(v.try_into().map_err(err("w1"))?),
            ProfileShape::W2 => Profile::W2(v.try_into().map_err(err("w2"))?),
        };
        p.validate()?;
        Ok(p)
    }
}

/// A head turning about a fixed head axis with an analytic rate profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileMotion {
    axis: Vector,
    profile: Profile,
    duration_s: f64,
    pivot_offset_m: Vector,
}

impl ProfileMotion {
    /// About `axis` (head frame, normalised here) for `duration_s`.
    pub fn new(axis: Vector, profile: Profile, duration_s: f64) -> Result<Self, ProfileError> {
        let n = axis.norm();
        if !(n.is_finite() && n > 0.0) {
            return Err(ProfileError::BadAxis { axis: axis.into() });
        }
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(ProfileError::InvalidParam {
                param: "duration_s",
                value: duration_s,
                expected: "a duration > 0 s",
            });
        }
        profile.validate()?;
        Ok(Self {
            axis: axis * (1.0 / n),
            profile,
            duration_s,
            pivot_offset_m: Vector::zeros(),
        })
    }

    /// Labyrinth position relative to the earth-fixed pivot, head frame, m.
    pub(crate) fn with_pivot_offset(mut self, offset_m: Vector) -> Self {
        self.pivot_offset_m = offset_m;
        self
    }

    /// The unit axis, head frame.
    pub fn axis(&self) -> Vector {
        self.axis
    }
}

impl HeadMotion for ProfileMotion {
    fn state(&self, t_s: f64) -> HeadState {
        let t = t_s.clamp(0.0, self.duration_s);
        let (w, a, theta) = self.profile.eval(t);
        let rotation = exp_map(&(self.axis * theta));
        let omega = self.axis * w;
        let alpha = self.axis * a;
        HeadState {
            t_s,
            rotation,
            omega_rad_s: omega,
            alpha_rad_s2: alpha,
            specific_force_mps2: kinematics::specific_force_at(
                &rotation,
                &omega,
                &alpha,
                &self.pivot_offset_m,
            ),
        }
    }

    fn duration_s(&self) -> f64 {
        self.duration_s
    }

    fn describe(&self) -> String {
        let a = self.axis;
        format!(
            "{} profile about [{:.3}, {:.3}, {:.3}] (head frame), {:.3} s",
            self.profile.shape_name(),
            a[0],
            a[1],
            a[2],
            self.duration_s
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_and_accelerations_are_derivatives_of_the_angle() {
        let profiles = [
            Profile::Step(StepParams {
                rise_s: 0.2,
                start_s: 0.1,
                ..Default::default()
            }),
            Profile::Ramp(RampParams {
                ramp_s: Some(0.5),
                ..Default::default()
            }),
            Profile::Sinusoid(SinusoidParams {
                phase_deg: 30.0,
                ..Default::default()
            }),
            Profile::W1(Default::default()),
            Profile::W2(Default::default()),
        ];
        let h = 1e-6;
        for p in profiles {
            for &t in &[0.05, 0.15, 0.23, 0.4, 0.77, 1.3] {
                let (w, a, _) = p.eval(t);
                let dth = (p.angle_rad(t + h) - p.angle_rad(t - h)) / (2.0 * h);
                let dw = (p.rate_rad_s(t + h) - p.rate_rad_s(t - h)) / (2.0 * h);
                assert!((dth - w).abs() < 1e-8, "{p:?} t {t}: {dth} vs {w}");
                assert!((dw - a).abs() < 1e-5, "{p:?} t {t}: {dw} vs {a}");
            }
        }
    }

    #[test]
    fn w1_is_three_times_w2_at_0_1_s_and_both_settle_by_0_5_s() {
        let w1 = Profile::W1(Default::default());
        let w2 = Profile::W2(Default::default());
        let ratio = w1.rate_rad_s(0.1) / w2.rate_rad_s(0.1);
        assert!((ratio - 3.0).abs() < 1e-3, "{ratio}");
        for p in [w1, w2] {
            assert!((p.rate_rad_s(0.5) - PI / 2.0).abs() < 1e-15);
            assert_eq!(p.accel_rad_s2(0.6), 0.0);
            assert_eq!(p.accel_rad_s2(0.0), 0.0);
        }
    }
}
