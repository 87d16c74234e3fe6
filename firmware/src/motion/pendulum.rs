//! The thesis' planar-pendulum head model (Santos et al., Contribution II, eq. 1-3),
//! with gravity, estimated by an extended Kalman filter.
//!
//! The head rotates by `w(t)` about a pivot O (the neck) in one plane. The sensor P sits
//! at radius `R_P` from O; at `w = 0` P is straight above O. In the plane, with unit
//! vectors `e_t` (direction P moves for increasing w) and `e_r` (from O to P), both fixed
//! to the head, P's acceleration is `a = R_P w'' e_t - R_P w'^2 e_r` (eq. 3). The
//! thesis matches `a` to the accelerometer, but an accelerometer measures the specific
//! force `f = a - g`, and gravity (`|g|` up) has components `-|g| sin w` along `e_t` and
//! `|g| cos w` along `e_r`. So the measurement model here is
//!
//! ```text
//! f_t = R_P w'' - |g| sin w
//! f_r = |g| cos w - R_P w'^2
//! ```
//!
//! Gravity is the larger term for head motion (|g| vs R_P w'' ~ 1 m/s^2), and it is what
//! makes `w` itself observable; the thesis' "normalized to zero mean" step removes only
//! its average, which is right only while the head's angle stays near its mean.
//!
//! ## Why a fixed-lag solver and not a Kalman filter
//!
//! The tangential equation `R_P w'' - |g| sin w = f_t` is an inverted pendulum: its
//! homogeneous solutions grow and decay as `exp(+-lambda t)`, `lambda = sqrt(|g|/R_P)`
//! (7 1/s for 0.2 m). The growing one (the head "falling" about the pivot) leaves `f_t`
//! unchanged and shows in `f_r` only at second order, so any causal filter (an EKF on
//! `(w, w', w'')` was tried and diverged by tens of degrees on noiseless data) lets it
//! run away. The bounded solution is unique, though: it is the two-sided response with
//! kernel `exp(-lambda |t|)`, and its anti-causal half decays within a few
//! `1/lambda = 0.14 s`. So the estimator keeps a window of the last `W = 7N/8` samples
//! (a buffer of `N`, the rest slack so the window moves without copying every sample)
//! and solves the boundary-value problem over it: left boundary = the angle already emitted,
//! right boundary = the gravity direction of the newest sample corrected for the
//! centripetal and tangential terms of the previous solution,
//! `w_n = atan2(R_P w'' - f_t, f_r + R_P w'^2)`. One Newton step on the tridiagonal
//! system (second differences on the actual, possibly jittered, time grid) per sample,
//! warm-started from the previous window, and the oldest interior sample is emitted.
//! The right boundary's error reaches the emitted sample attenuated by
//! `exp(-lambda W dt)` (4e-4 for the default W = 224 samples at 200 Hz); noise in `f_t` is
//! filtered by the `1/(|g| + R_P omega^2)` response. The price is a latency of `W - 1`
//! samples (1.1 s at 200 Hz); [`HeadMotionEstimator::finish`] drains the window at the
//! end of a recording. `f_r` enters through the right boundary. The out-of-plane axis
//! is ignored. The second point Q (the inner ear) at radius `R_Q` moves as
//! `u = (0, R_Q sin w, R_Q cos w)` (eq. 1).

use super::{HeadMotionEstimator, MotionEstimate};
use crate::calibrate::STANDARD_GRAVITY_MPS2;
use crate::frame::SignedAxis;
use crate::math::{atan2, cos, is_finite3, sin};
use crate::sample::{ImuSample, SampleClock, SampleFlags};

/// Newton steps per sample. The equations are nearly linear (gravity is ~0.1 % of
/// the second-difference terms at 200 Hz) and the window is warm-started, so one step
/// converges to f32 precision (checked by `tracks_flexion_with_jittered_timestamps`).
const NEWTON_ITERS: usize = 1;

/// One sample in the window.
#[derive(Clone, Copy, Debug)]
struct Slot {
    t_s: f64,
    /// Step from the previous sample, s (first sample of a run: 0).
    h: f32,
    /// Tangential specific force, m/s^2.
    ft: f32,
    /// Angle, rad, with its sine and cosine kept up to date incrementally (see
    /// `apply_delta`).
    w: f32,
    sw: f32,
    cw: f32,
    /// Second-difference weights of the previous and the next sample,
    /// `D2 w = a (w_prev - w) + c (w_next - w)`, 1/s^2; set when the next sample
    /// arrives, so the Newton step divides only once per unknown.
    a: f32,
    c: f32,
    flags: SampleFlags,
}

const EMPTY_SLOT: Slot = Slot {
    t_s: 0.0,
    h: 0.0,
    ft: 0.0,
    w: 0.0,
    sw: 0.0,
    cw: 1.0,
    a: 0.0,
    c: 0.0,
    flags: SampleFlags::NONE,
};

/// Parameters of [`PlanarPendulum`]. `Copy + Default`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PendulumParams {
    /// R_P: distance from the pivot O to the sensor P, m. Default 0.20 m (the thesis'
    /// neck-to-head radius, Contribution II section 2.2).
    pub sensor_radius_m: f32,
    /// R_Q: distance from O to the point Q whose displacement is reported, m. Default
    /// 0.20 m, the thesis' neck-to-inner-ear distance.
    pub point_radius_m: f32,
    /// Head-frame axis along `e_t`, the direction P moves for increasing w.
    /// Default +x (nasal): positive w is flexion (nose down), as head pitch.
    pub tangential_axis: SignedAxis,
    /// Head-frame axis along `e_r`, from the pivot to the sensor. Default +z (up).
    pub radial_axis: SignedAxis,
    /// Local gravity, m/s^2. Default 9.80665.
    pub gravity_mps2: f32,
    /// Longest time step integrated as is, s; after a longer gap the window is drained
    /// and the solution restarts from the tilt of the next sample. Default 0.1 s.
    pub max_dt_s: f32,
}

impl Default for PendulumParams {
    fn default() -> Self {
        Self {
            sensor_radius_m: 0.20,
            point_radius_m: 0.20,
            tangential_axis: SignedAxis::PLUS_X,
            radial_axis: SignedAxis::PLUS_Z,
            gravity_mps2: STANDARD_GRAVITY_MPS2,
            max_dt_s: 0.1,
        }
    }
}

/// Kinematics of the planar pendulum at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PendulumState {
    /// The angle w about the pivot, rad: 0 with the sensor straight above the pivot,
    /// positive towards `e_t` (flexion with the default axes).
    pub angle_rad: f32,
    /// Angular velocity w', rad/s.
    pub angvel_rad_s: f32,
    /// Angular acceleration w'', rad/s^2.
    pub angacc_rad_s2: f32,
    /// Q's position relative to the pivot along the plane's horizontal axis,
    /// `R_Q sin w`, m (thesis eq. 1, y component).
    pub disp_y_m: f32,
    /// Q's position relative to the pivot along the vertical, `R_Q cos w`, m (eq. 1,
    /// z component).
    pub disp_z_m: f32,
}

/// Fixed-lag boundary-value solver for the planar pendulum with a buffer of `N`
/// samples and a window of `7N/8` (default N = 256: a 224-sample window, 1.1 s of
/// latency at 200 Hz, boundary error attenuated by exp(-7.8) for R_P = 0.2 m).
/// Memory: `48 N + 96` bytes (12 384 bytes for N = 256).
///
/// # Examples
///
/// A head held still at 0.2 rad of flexion: the estimates come out one window later, the
/// last ones at [`finish`](HeadMotionEstimator::finish), one per sample, all at 0.2 rad.
///
/// ```
/// use vestib_firmware::{HeadMotionEstimator, ImuSample, PlanarPendulum, STANDARD_GRAVITY_MPS2};
///
/// let w = 0.2f32;
/// let f = [-w.sin(), 0.0, w.cos()].map(|u| u * STANDARD_GRAVITY_MPS2);
/// let mut pendulum = PlanarPendulum::<16>::default();
/// let mut out = Vec::new();
/// for i in 0..40 {
///     pendulum.process(&ImuSample::accel(i as f64 * 0.005, f), &mut |e| out.push(e));
/// }
/// assert!(out.len() < 40);
/// pendulum.finish(&mut |e| out.push(e));
/// assert_eq!(out.len(), 40);
/// assert!(out.iter().all(|e| (e.pendulum.unwrap().angle_rad - w).abs() < 1e-4));
/// ```
#[derive(Clone, Debug)]
pub struct PlanarPendulum<const N: usize = 256> {
    params: PendulumParams,
    clock: SampleClock,
    /// The window is `slot[start..start + len]`, oldest first; its first entry is the
    /// last emitted sample (left boundary). Emitting advances `start`; the window is
    /// moved back to the front of the buffer only when it reaches the end, once every
    /// `N / 8` samples, instead of shifting every sample.
    slot: [Slot; N],
    start: usize,
    /// Thomas-algorithm scratch.
    cp: [f32; N],
    dp: [f32; N],
    len: usize,
    /// Last valid in-plane specific force, held over invalid samples.
    last_f: Option<(f32, f32)>,
    /// Angle of the previously emitted sample (for w' at the left end).
    prev_emitted_w: Option<(f64, f32)>,
    /// Radial specific force of the newest sample, m/s^2.
    fr_last: f32,
}

impl<const N: usize> PlanarPendulum<N> {
    /// An estimator with an empty window. Panics if `N < 8`.
    pub fn new(params: PendulumParams) -> Self {
        assert!(N >= 8, "the pendulum buffer needs at least 8 samples");
        Self {
            params,
            clock: SampleClock::default(),
            slot: [EMPTY_SLOT; N],
            start: 0,
            cp: [0.0; N],
            dp: [0.0; N],
            len: 0,
            last_f: None,
            prev_emitted_w: None,
            fr_last: 0.0,
        }
    }

    /// The parameters this estimator was built with.
    pub fn params(&self) -> &PendulumParams {
        &self.params
    }

    /// Most samples the window holds: the buffer minus the slack that lets emitting
    /// advance `start` without moving the window every sample.
    const WINDOW: usize = N - N / 8;

    /// The window, oldest first.
    fn win(&self) -> &[Slot] {
        &self.slot[self.start..self.start + self.len]
    }

    fn win_mut(&mut self) -> &mut [Slot] {
        &mut self.slot[self.start..self.start + self.len]
    }

    /// Right boundary: the gravity direction of the newest sample corrected with the
    /// tangential and centripetal terms of the current solution,
    /// `w_n = atan2(R_P w'' - f_t, f_r + R_P w'^2)`, with w' and w'' taken from the
    /// solution's newest samples.
    fn boundary_angle(&self, ft: f32, fr: f32) -> f32 {
        let rp = self.params.sensor_radius_m;
        let g = self.params.gravity_mps2;
        let win = self.win();
        let [.., prev, last] = win else {
            return atan2(-ft, fr);
        };
        let wd = (last.w - prev.w) / last.h;
        let wdd = (last.ft + g * last.sw) / rp;
        atan2(rp * wdd - ft, fr + rp * wd * wd)
    }

    /// One Newton step for `R_P D2(w) - g sin w - f_t = 0` (second differences on the
    /// actual time grid) at the interior samples 1..len-2, with the first (already
    /// emitted) and the last (the boundary angle) fixed. Tridiagonal, solved by the
    /// Thomas algorithm; diagonally dominant while |w| < 90 deg.
    fn newton_step(&mut self) {
        let n = self.len;
        if n < 3 {
            return;
        }
        let rp = self.params.sensor_radius_m;
        let g = self.params.gravity_mps2;
        let Self {
            slot,
            start,
            cp,
            dp,
            ..
        } = self;
        let win = &mut slot[*start..*start + n];
        let m = n - 2; // unknowns: window indices 1..=n-2
        for k in 0..m {
            let (prev, cur, next) = (&win[k], &win[k + 1], &win[k + 2]);
            let (a, c) = (cur.a, cur.c);
            // Residual from the differences, which keeps the cancellation small.
            let d2 = c * (next.w - cur.w) - a * (cur.w - prev.w);
            let resid = rp * d2 - g * cur.sw - cur.ft;
            let sub = if k == 0 { 0.0 } else { rp * a };
            let sup = if k == m - 1 { 0.0 } else { rp * c };
            let diag = -rp * (a + c) - g * cur.cw;
            let (cprev, dprev) = if k == 0 {
                (0.0, 0.0)
            } else {
                (cp[k - 1], dp[k - 1])
            };
            let r = 1.0 / (diag - sub * cprev);
            cp[k] = sup * r;
            dp[k] = (-resid - sub * dprev) * r;
        }
        let mut next = 0.0f32;
        for k in (0..m).rev() {
            let delta = dp[k] - cp[k] * next;
            win[k + 1].apply_delta(delta);
            next = delta;
        }
    }

    fn estimate_at(&self, i: usize) -> MotionEstimate {
        let p = self.params;
        let win = self.win();
        let cur = win[i];
        // w' by central difference where both neighbours exist.
        let slope =
            |(t0, w0): (f64, f32), (t1, w1): (f64, f32)| ((w1 - w0) as f64 / (t1 - t0)) as f32;
        let before = if i > 0 {
            Some((win[i - 1].t_s, win[i - 1].w))
        } else {
            self.prev_emitted_w
        };
        let after = win.get(i + 1).map(|s| (s.t_s, s.w));
        let wd = match (before, after) {
            (Some(b), Some(a)) => slope(b, a),
            (Some(b), None) => slope(b, (cur.t_s, cur.w)),
            (None, Some(a)) => slope((cur.t_s, cur.w), a),
            (None, None) => 0.0,
        };
        let wdd = (cur.ft + p.gravity_mps2 * cur.sw) / p.sensor_radius_m;
        let mut up = [0.0f32; 3];
        for (axis, v) in [(p.tangential_axis, -cur.sw), (p.radial_axis, cur.cw)] {
            up[axis.axis as usize] += if axis.negative { -v } else { v };
        }
        let mut e = MotionEstimate::from_up(cur.t_s, up, cur.flags);
        e.pendulum = Some(PendulumState {
            angle_rad: cur.w,
            angvel_rad_s: wd,
            angacc_rad_s2: wdd,
            disp_y_m: p.point_radius_m * cur.sw,
            disp_z_m: p.point_radius_m * cur.cw,
        });
        e
    }

    /// Drops the oldest window entry (already emitted as the left boundary).
    fn shift(&mut self) {
        let first = self.win()[0];
        self.prev_emitted_w = Some((first.t_s, first.w));
        self.start += 1;
        self.len -= 1;
    }

    /// Appends a sample, moving the window to the front of the buffer when it has
    /// reached the end.
    fn push(&mut self, slot: Slot) {
        if self.start + self.len == N {
            self.slot.copy_within(self.start..N, 0);
            self.start = 0;
        }
        if let Some(prev) = self.win_mut().last_mut() {
            // The previous sample now has both neighbours: its second-difference
            // weights on the (possibly jittered) grid, 2/(h0 (h0 + h1)) and
            // 2/(h1 (h0 + h1)).
            let (h0, h1) = (prev.h, slot.h);
            let inv = 2.0 / (h0 * h1 * (h0 + h1));
            prev.a = inv * h1;
            prev.c = inv * h0;
        }
        self.slot[self.start + self.len] = slot;
        self.len += 1;
    }

    fn drain(&mut self, emit: &mut dyn FnMut(MotionEstimate)) {
        // No more data. A recording ends at rest (a maneuver's last posture), where
        // the static tilt of the last sample is exact, so it is the final boundary.
        // (The corrected angle of `boundary_angle` would feed the window's own growing
        // mode back into the boundary here.)
        let fr = self.fr_last;
        if let Some(last) = self.win_mut().last_mut() {
            last.set_angle(atan2(-last.ft, fr));
        }
        for _ in 0..3 {
            self.newton_step();
        }
        for i in 1..self.len {
            emit(self.estimate_at(i));
        }
        self.len = 0;
        self.start = 0;
        self.prev_emitted_w = None;
    }
}

impl Slot {
    /// `w += delta`, with sin w and cos w updated by the angle-addition formulas:
    /// Newton corrections are tiny once the window is warm (< 1e-3 rad), and the
    /// series `sin d = d - d^3/6`, `cos d = 1 - d^2/2` are then exact to f32 precision
    /// (errors d^5/120, d^4/24), avoiding two libm calls per unknown (each ~1200
    /// instructions on a Cortex-M4F, where libm's f32 trigonometry runs in software
    /// double precision). One Newton step renormalises (s, c) to the unit circle.
    /// Larger steps call libm.
    #[inline]
    fn apply_delta(&mut self, delta: f32) {
        if delta.abs() < 0.01 {
            self.w += delta;
            let d2 = delta * delta;
            let (sd, cd) = (delta * (1.0 - d2 / 6.0), 1.0 - 0.5 * d2);
            let (s1, c1) = (self.sw * cd + self.cw * sd, self.cw * cd - self.sw * sd);
            let k = 1.5 - 0.5 * (s1 * s1 + c1 * c1);
            self.sw = s1 * k;
            self.cw = c1 * k;
        } else {
            self.set_angle(self.w + delta);
        }
    }

    fn set_angle(&mut self, w: f32) {
        self.w = w;
        self.sw = sin(w);
        self.cw = cos(w);
    }
}

impl<const N: usize> Default for PlanarPendulum<N> {
    fn default() -> Self {
        Self::new(PendulumParams::default())
    }
}

impl<const N: usize> HeadMotionEstimator for PlanarPendulum<N> {
    fn name(&self) -> &'static str {
        "pendulum"
    }

    fn latency_samples(&self) -> usize {
        Self::WINDOW - 1
    }

    fn process(&mut self, s: &ImuSample, emit: &mut dyn FnMut(MotionEstimate)) {
        let p = self.params;
        let (_, mut flags) = self.clock.step(s.t_s, p.max_dt_s);
        flags |= s.flags;
        if flags.contains(SampleFlags::NON_MONOTONIC) || !s.t_s.is_finite() {
            // No time step: nothing to solve for; report the current newest state.
            if self.len > 0 {
                let mut e = self.estimate_at(self.len - 1);
                e.flags |= flags | SampleFlags::HELD;
                e.t_s = s.t_s;
                emit(e);
            }
            return;
        }
        if flags.contains(SampleFlags::GAP) {
            self.drain(emit);
        }
        let valid = is_finite3(s.acc_mps2) && !flags.contains(SampleFlags::SATURATED);
        if !is_finite3(s.acc_mps2) {
            flags |= SampleFlags::NON_FINITE;
        }
        let (ft, fr) = if valid {
            let f = (
                p.tangential_axis.pick(s.acc_mps2),
                p.radial_axis.pick(s.acc_mps2),
            );
            self.last_f = Some(f);
            f
        } else if let Some(f) = self.last_f {
            flags |= SampleFlags::HELD;
            f
        } else {
            // Nothing usable yet.
            flags |= SampleFlags::UNINITIALIZED;
            emit(MotionEstimate::from_up(s.t_s, [0.0, 0.0, 1.0], flags));
            return;
        };
        let w_new = self.boundary_angle(ft, fr);
        self.fr_last = fr;
        let h = self
            .win()
            .last()
            .map_or(0.0, |prev| (s.t_s - prev.t_s) as f32);
        let mut slot = Slot {
            t_s: s.t_s,
            h,
            ft,
            flags,
            ..EMPTY_SLOT
        };
        slot.set_angle(w_new);
        self.push(slot);
        if self.len == 1 {
            // First sample of a run: starts at rest at its tilt; emitted at once.
            emit(self.estimate_at(0));
            return;
        }
        for _ in 0..NEWTON_ITERS {
            self.newton_step();
        }
        if self.len == Self::WINDOW {
            emit(self.estimate_at(1));
            self.shift();
        }
    }

    fn finish(&mut self, emit: &mut dyn FnMut(MotionEstimate)) {
        self.drain(emit);
        self.clock.reset();
        self.last_f = None;
    }

    fn reset(&mut self) {
        *self = Self::new(self.params);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::vec::Vec;

    /// w(t) = A sin(2 pi f t) with smooth tapers so that the head starts and ends at
    /// rest, as a recorded maneuver does (t in [0, 10] s).
    fn truth(t: f64) -> f64 {
        let om = 2.0 * core::f64::consts::PI * 0.4;
        let taper = |x: f64| {
            if x <= 0.0 {
                0.0
            } else {
                (1.0 - (-x / 0.3).exp()).powi(3)
            }
        };
        0.8 * (om * t).sin() * taper(t) * taper(9.9 - t)
    }

    fn sample_at(t: f64, rp: f64) -> ImuSample {
        let h = 1e-4;
        let w = truth(t);
        let wd = (truth(t + h) - truth(t - h)) / (2.0 * h);
        let wdd = (truth(t + h) - 2.0 * w + truth(t - h)) / (h * h);
        let g = STANDARD_GRAVITY_MPS2 as f64;
        let ft = rp * wdd - g * w.sin();
        let fr = g * w.cos() - rp * wd * wd;
        ImuSample::accel(t, [ft as f32, 0.0, fr as f32])
    }

    fn run<const N: usize>(
        est: &mut PlanarPendulum<N>,
        samples: &[ImuSample],
    ) -> Vec<MotionEstimate> {
        let mut out = Vec::new();
        for s in samples {
            est.process(s, &mut |e| out.push(e));
        }
        est.finish(&mut |e| out.push(e));
        out
    }

    #[test]
    fn tracks_flexion_with_jittered_timestamps() {
        let mut t = 0.0f64;
        let mut samples = Vec::new();
        for i in 0..2000 {
            samples.push(sample_at(t, 0.2));
            // 200 Hz with +-1 ms deterministic jitter.
            t += 0.005 + 0.001 * ((i * 7919 % 13) as f64 / 6.0 - 1.0);
        }
        let rms_deg = |out: Vec<MotionEstimate>| {
            assert_eq!(out.len(), samples.len());
            let mut sum_sq = 0.0f64;
            for (e, s) in out.iter().zip(&samples) {
                assert_eq!(e.t_s, s.t_s);
                let err = e.pendulum.unwrap().angle_rad as f64 - truth(s.t_s);
                sum_sq += err * err;
            }
            (sum_sq / out.len() as f64).sqrt().to_degrees()
        };
        let long = rms_deg(run(&mut PlanarPendulum::<256>::default(), &samples));
        let short = rms_deg(run(&mut PlanarPendulum::<128>::default(), &samples));
        std::println!("pendulum, 0.8 rad at 0.4 Hz, jittered 200 Hz: N=256 {long:.4} deg RMS, N=128 {short:.4}");
        // The boundary error decays as exp(-lambda N dt): halving the window costs
        // exp(-4.5) ~ 1/90 of accuracy.
        assert!(long < 0.005, "N=256: {long} deg");
        assert!(short < 0.1, "N=128: {short} deg");
    }

    #[test]
    fn survives_nan_saturation_and_gaps() {
        let mut samples = Vec::new();
        for i in 0..400 {
            let t = i as f64 * 0.005 + if i > 200 { 1.0 } else { 0.0 };
            let mut s = sample_at(t, 0.2);
            if i % 37 == 0 {
                s.acc_mps2[0] = f32::NAN;
            }
            if i % 53 == 0 {
                s.flags = SampleFlags::SATURATED;
            }
            samples.push(s);
        }
        let out = run(&mut PlanarPendulum::<256>::default(), &samples);
        assert_eq!(out.len(), samples.len());
        for e in &out {
            assert!(e.up.iter().all(|v| v.is_finite()));
            if !e.flags.contains(SampleFlags::UNINITIALIZED) {
                assert!(e.pendulum.unwrap().angle_rad.is_finite());
            }
        }
        assert!(out.iter().any(|e| e.flags.contains(SampleFlags::GAP)));
        assert!(out[37]
            .flags
            .contains(SampleFlags::NON_FINITE | SampleFlags::HELD));
    }
}
