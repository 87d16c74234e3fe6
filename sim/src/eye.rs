//! From the cupulae to the eyes: canal afferents, the vestibulo-ocular reflex with
//! velocity storage, and the positional nystagmus a clinician observes.
//!
//! 1. **Afferents** (Goldberg & Fernández 1971, J Neurophysiol 34:635 and 34:661,
//!    squirrel monkey): each canal's afferents fire at a resting rate, about 90
//!    spikes/s, modulated by the cupula's deflection. The drive here is the canal's
//!    equivalent head velocity `v` (deg/s, signed like the excitation: `CanalReading`),
//!    so the rate is `r0 + g v`, with a smaller slope on the inhibitory side and no
//!    firing below zero: excitation is the stronger (Ewald's second law), and a canal
//!    inhibited past `-r0 / g_inh` falls silent (the inhibitory cut-off). Centrally the
//!    signal is read against the resting rate, `s = (rate - r0) / g_exc`, deg/s.
//! 2. **Head velocity from the six canals**: each canal reports rotation about its own
//!    excitatory axis `n_k` (Ewald's first law; the axes of Della Santina et al. 2005,
//!    `geometry`), so the brain's estimate is the least-squares `w = (sum_6 n n^T)^-1
//!    sum_k s_k n_k` over all six canals; a canal the scene does not simulate counts as
//!    at rest. This is the canal-to-eye-muscle mapping in matrix form: each canal's
//!    signal turns the eyes about that canal's axis (Cohen, Suzuki & Bender 1964,
//!    Ann Otol Rhinol Laryngol 73:153, for the muscles each canal drives).
//! 3. **Velocity storage** (Raphan, Matsuo & Cohen 1979, Exp Brain Res 35:229): a
//!    leaky integrator charged by the canal signal, `dx/dt = -x / T_vs + k_vs w`,
//!    adds to the direct path and lengthens the VOR's time constant from the cupula's
//!    (about 5 s) to the 15-20 s of the human yaw VOR. Storage acts about the head's
//!    yaw axis only: the human torsional VOR has little (Seidman, Leigh, Tomsak, Grant
//!    & Dell'Osso 1995, Vision Res 35:679), and leaving the vertical VOR to the
//!    cupulae too is a modelling choice (its storage is smaller than in yaw).
//!    `velocity_storage = false` turns it off.
//! 4. **Slow-phase eye velocity** = `-(gain (w + x))` per head axis, with the 3-D VOR
//!    gains of normal humans in the dark (Tweed, Sievering, Misslisch, Fetter, Zee &
//!    Koenig 1994, J Neurophysiol 72:2467: the torsional gain well below the vertical
//!    and horizontal ones).
//!
//! **Sign convention** (`eye.csv`, the figure, `summary.json`): eye angular velocity
//! about the head's axes (x forward, y left, z up), right-hand rule: `+x` torsion moves
//! the upper pole of the eye toward the right ear, `+y` moves the gaze down, `+z`
//! moves the gaze to the left. A nystagmus is named by its fast phase, opposite to the
//! slow phase: a slow phase down (`+y`) is an upbeating nystagmus.
//!
//! The positional **nystagmus** is what a clinician sees with the head held still: the
//! runs of output times where the head turns slower than 2 deg/s and the otoconia's
//! part of the slow phase (the slow phase minus that of the same motion without
//! otoconia, as for the positional response in `summary`) is at least
//! `nystagmus_threshold_dps` (default 2 deg/s, about where video
//! oculography and the eye see it: Squires et al. 2004, Biophys J 86:2283, relate 30 pL
//! of cupula volume to about 2 deg/s).

use crate::geometry::CanalId;
use crate::math::Vector;
use crate::simulation::SimOutput;
use serde::{Deserialize, Serialize};

/// The afferent, VOR and velocity-storage parameters (a canal scene's `[eye]` table).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EyeParams {
    /// Afferent resting discharge, spikes/s (Goldberg & Fernández 1971: mean 90 in
    /// the squirrel monkey).
    pub resting_rate_sps: f64,
    /// Afferent sensitivity on the excitatory side, (spikes/s) per (deg/s) of
    /// equivalent head velocity (order of the regular afferents' mid-band gain,
    /// Goldberg & Fernández 1971 II).
    pub excitatory_gain_sps_per_dps: f64,
    /// The same on the inhibitory side: smaller (Ewald's second law; the ratio is a
    /// modelling choice, 0.8 of the excitatory gain by default).
    pub inhibitory_gain_sps_per_dps: f64,
    /// VOR gain about the head's x (torsion), y (pitch) and z (yaw) axes (Tweed et al.
    /// 1994: about 0.6 torsional, 0.9 vertical, 0.95 horizontal in the dark).
    pub vor_gain: [f64; 3],
    /// Velocity storage on (Raphan, Matsuo & Cohen 1979).
    pub velocity_storage: bool,
    /// Its time constant, s (15 s: the human yaw VOR's time constant, against the
    /// cupula's 5 s).
    pub storage_time_constant_s: f64,
    /// Its charging gain, 1/s (0.1: a 60 deg/s step then decays with about 15 s).
    pub storage_gain_per_s: f64,
    /// Slow-phase speed from which a positional nystagmus counts, deg/s.
    pub nystagmus_threshold_dps: f64,
}

impl Default for EyeParams {
    fn default() -> Self {
        Self {
            resting_rate_sps: 90.0,
            excitatory_gain_sps_per_dps: 0.5,
            inhibitory_gain_sps_per_dps: 0.4,
            vor_gain: [0.6, 0.9, 0.95],
            velocity_storage: true,
            storage_time_constant_s: 15.0,
            storage_gain_per_s: 0.1,
            nystagmus_threshold_dps: 2.0,
        }
    }
}

impl EyeParams {
    /// The first parameter out of its range, with the range.
    pub fn validate(&self) -> Result<(), String> {
        let checks: [(&str, f64, f64, f64); 6] = [
            ("resting_rate_sps", self.resting_rate_sps, 0.0, 1000.0),
            (
                "excitatory_gain_sps_per_dps",
                self.excitatory_gain_sps_per_dps,
                1e-6,
                100.0,
            ),
            (
                "inhibitory_gain_sps_per_dps",
                self.inhibitory_gain_sps_per_dps,
                1e-6,
                100.0,
            ),
            (
                "storage_time_constant_s",
                self.storage_time_constant_s,
                0.01,
                1000.0,
            ),
            ("storage_gain_per_s", self.storage_gain_per_s, 0.0, 10.0),
            (
                "nystagmus_threshold_dps",
                self.nystagmus_threshold_dps,
                0.01,
                1000.0,
            ),
        ];
        for (name, v, lo, hi) in checks {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(format!("[eye] {name} = {v}: expected {lo} to {hi}"));
            }
        }
        for (axis, g) in ["x", "y", "z"].iter().zip(self.vor_gain) {
            if !(g.is_finite() && (0.0..=2.0).contains(&g)) {
                return Err(format!(
                    "[eye] vor_gain ({axis}) = {g}: expected 0 to 2 (1 = the eyes turn as \
                     far as the head)"
                ));
            }
        }
        Ok(())
    }

    /// One canal's central signal, deg/s, from its equivalent head velocity `v`
    /// (deg/s): the afferent rate read against its resting rate.
    pub fn canal_signal_dps(&self, v_dps: f64) -> f64 {
        let r0 = self.resting_rate_sps;
        let g = if v_dps >= 0.0 {
            self.excitatory_gain_sps_per_dps
        } else {
            self.inhibitory_gain_sps_per_dps
        };
        let rate = (r0 + g * v_dps).max(0.0);
        (rate - r0) / self.excitatory_gain_sps_per_dps
    }
}

/// Slow-phase eye velocity at each output time of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EyeTrace {
    /// The run's output times, s.
    pub t_s: Vec<f64>,
    /// Slow-phase eye angular velocity about the head's x, y, z axes, deg/s (see the
    /// module's sign convention): the whole VOR, to the head's motion and the
    /// otoconia alike.
    pub slow_phase_dps: Vec<Vector>,
    /// The otoconia's part of it: the slow phase minus that of the same motion without
    /// otoconia (the cupulae's head-only state), deg/s. This is the positional
    /// nystagmus of BPPV; the VOR to the head's own turns and their after-response are
    /// the rest.
    pub positional_dps: Vec<Vector>,
}

/// `(sum over the six canals of n n^T)^-1`: the least-squares head velocity from
/// signals along the canals' excitatory axes.
fn canal_inverse() -> crate::math::Matrix {
    let m = CanalId::ALL
        .iter()
        .map(|c| {
            let n = c.excitatory_axis();
            n * n.transpose()
        })
        .fold(crate::math::Matrix::zeros(), |a, b| a + b);
    // The six axes span space (three roughly orthogonal pairs), so m is invertible.
    m.try_inverse()
        .unwrap_or_else(crate::math::Matrix::identity)
}

/// The eyes' slow phase over a run's canal traces, and its otoconia's part.
pub fn slow_phase(out: &SimOutput, p: &EyeParams) -> EyeTrace {
    let total = vor(out, p, |c, i| c.equivalent_velocity_dps[i]);
    let per_m3 = out.equivalent_dps_per_m3;
    let head_only = vor(out, p, |c, i| {
        c.equivalent_velocity_dps[i] - c.otoconia_excitation_m3[i] * per_m3
    });
    EyeTrace {
        t_s: out.t_s.clone(),
        positional_dps: total.iter().zip(&head_only).map(|(a, b)| a - b).collect(),
        slow_phase_dps: total,
    }
}

/// The VOR's slow phase when each canal's equivalent velocity at output `i` is
/// `drive(canal, i)`, deg/s.
fn vor(
    out: &SimOutput,
    p: &EyeParams,
    drive: impl Fn(&crate::simulation::CanalTrace, usize) -> f64,
) -> Vec<Vector> {
    let inv = canal_inverse();
    let n = out.t_s.len();
    let mut eye = Vec::with_capacity(n);
    // Storage about the yaw axis only (see the module documentation).
    let storage_axes = [0.0, 0.0, 1.0];
    let mut x = Vector::zeros();
    let mut prev: Option<(f64, Vector)> = None;
    for i in 0..n {
        let sum = out
            .canals
            .iter()
            .map(|c| c.canal.excitatory_axis() * p.canal_signal_dps(drive(c, i)))
            .fold(Vector::zeros(), |a, b| a + b);
        let w = inv * sum;
        if let (true, Some((t0, w0))) = (p.velocity_storage, prev) {
            let h = out.t_s[i] - t0;
            if h > 0.0 {
                // Exact for w linear over the interval.
                let tc = p.storage_time_constant_s;
                let e = (-h / tc).exp();
                let k = p.storage_gain_per_s;
                for a in 0..3 {
                    let (u0, u1) = (w0[a], w[a]);
                    let charge =
                        u0 * tc * (1.0 - e) + (u1 - u0) / h * (tc * h - tc * tc * (1.0 - e));
                    x[a] = x[a] * e + k * storage_axes[a] * charge;
                }
            }
        }
        prev = Some((out.t_s[i], w));
        let total = w + x;
        eye.push(Vector::new(
            -p.vor_gain[0] * total[0],
            -p.vor_gain[1] * total[1],
            -p.vor_gain[2] * total[2],
        ));
    }
    eye
}

/// Which way the fast phase of each component beats; `None`: the component is below
/// the threshold ([`Nystagmus`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FastPhase {
    /// `left` or `right` (the gaze's direction in the fast phase).
    pub horizontal: Option<&'static str>,
    /// `up` or `down`.
    pub vertical: Option<&'static str>,
    /// The ear toward which the upper pole of the eye beats: `left` or `right`.
    pub torsional: Option<&'static str>,
}

/// One positional nystagmus: the otoconia's part of the slow phase
/// ([`EyeTrace::positional_dps`]) at least the threshold while the head is held still.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Nystagmus {
    /// First output time of the episode, s.
    pub start_s: f64,
    /// Last output time of the episode, s.
    pub end_s: f64,
    /// From the head coming to rest to the start, s.
    pub latency_s: f64,
    /// `end_s - start_s`, s.
    pub duration_s: f64,
    /// Largest slow-phase speed, deg/s.
    pub peak_spv_deg_s: f64,
    /// When it occurred, s.
    pub peak_t_s: f64,
    /// The slow-phase velocity there, deg/s, head axes x, y, z.
    pub peak_slow_phase_dps: [f64; 3],
    /// Unit vector of gravity in head coordinates (x forward, y left, z up), mean over
    /// the episode.
    pub gravity_in_head: [f64; 3],
    /// The fast phase's direction per component; a component below
    /// max(1 deg/s, 20 % of the peak) is `null`.
    pub fast_phase: FastPhase,
    /// In words: `upbeating, torsional toward the right ear, latency 2.1 s, 24.0 s,
    /// peak 31 deg/s`.
    pub description: String,
}

/// Head speeds below this count as "still", deg/s (as the positional response).
const STILL_DPS: f64 = crate::summary::STILL_DPS;

/// The positional nystagmus episodes of a run.
pub fn nystagmus(out: &SimOutput, eye: &EyeTrace, p: &EyeParams) -> Vec<Nystagmus> {
    let n = eye.t_s.len().min(out.head_speed_dps.len());
    let held = held_still(&eye.t_s[..n], &out.head_speed_dps[..n]);
    // Runs above the threshold, with the start of their hold.
    let mut runs: Vec<((usize, usize), f64)> = Vec::new();
    let mut still_from: Option<f64> = None;
    let mut current: Option<(usize, usize)> = None;
    let close = |range: (usize, usize), still_from: f64, runs: &mut Vec<((usize, usize), f64)>| {
        runs.push((range, still_from));
    };
    for (i, &still) in held.iter().enumerate() {
        if !still {
            if let (Some(r), Some(s)) = (current.take(), still_from) {
                close(r, s, &mut runs);
            }
            still_from = None;
            continue;
        }
        let from = *still_from.get_or_insert(eye.t_s[i]);
        let on = eye.positional_dps[i].norm() >= p.nystagmus_threshold_dps;
        match (on, current) {
            (true, None) => current = Some((i, i)),
            (true, Some((a, _))) => current = Some((a, i)),
            (false, Some(r)) => {
                close(r, from, &mut runs);
                current = None;
            }
            (false, None) => {}
        }
    }
    if let (Some(r), Some(s)) = (current, still_from) {
        close(r, s, &mut runs);
    }
    // Within one hold, runs apart by less than MIN_EPISODE_S are one nystagmus that
    // dipped below the threshold (noise of a recorded motion); a run shorter than
    // that is not one a clinician would report.
    let mut merged: Vec<((usize, usize), f64)> = Vec::new();
    for (r, from) in runs {
        match merged.last_mut() {
            Some((last, f)) if *f == from && eye.t_s[r.0] - eye.t_s[last.1] < MIN_EPISODE_S => {
                last.1 = r.1;
            }
            _ => merged.push((r, from)),
        }
    }
    merged
        .into_iter()
        .filter(|((a, b), _)| eye.t_s[*b] - eye.t_s[*a] >= MIN_EPISODE_S)
        .map(|(r, from)| episode(out, eye, r, from, p))
        .collect()
}

/// Shortest positional nystagmus reported, and the longest dip below the threshold
/// within one, s.
const MIN_EPISODE_S: f64 = 0.5;

/// Shortest stillness that counts as a held position, s: a pause between two moves of
/// a maneuver is not one.
const MIN_HOLD_S: f64 = 1.0;

/// Per output time: the head turns slower than [`STILL_DPS`] and stays so for at least
/// [`MIN_HOLD_S`].
fn held_still(t: &[f64], speed_dps: &[f64]) -> Vec<bool> {
    let mut held = vec![false; t.len()];
    let mut i = 0;
    while i < t.len() {
        if speed_dps[i] >= STILL_DPS {
            i += 1;
            continue;
        }
        let start = i;
        while i < t.len() && speed_dps[i] < STILL_DPS {
            i += 1;
        }
        if t[i - 1] - t[start] >= MIN_HOLD_S {
            held[start..i].iter_mut().for_each(|h| *h = true);
        }
    }
    held
}

fn episode(
    out: &SimOutput,
    eye: &EyeTrace,
    (a, b): (usize, usize),
    still_from: f64,
    p: &EyeParams,
) -> Nystagmus {
    let peak = (a..=b)
        .max_by(|&i, &j| {
            eye.positional_dps[i]
                .norm()
                .total_cmp(&eye.positional_dps[j].norm())
        })
        .unwrap_or(a);
    let spv = eye.positional_dps[peak];
    let g = (a..=b)
        .filter_map(|i| out.gravity_head_mps2.get(i))
        .fold(Vector::zeros(), |s, v| s + v);
    let g = if g.norm() > 0.0 { g / g.norm() } else { g };
    let cut = (0.2 * spv.norm()).max(1.0);
    let dir = |v: f64, pos: &'static str, neg: &'static str| {
        (v.abs() >= cut).then_some(if v > 0.0 { pos } else { neg })
    };
    // The fast phase beats opposite to the slow phase.
    let fast_phase = FastPhase {
        horizontal: dir(spv[2], "right", "left"),
        vertical: dir(spv[1], "up", "down"),
        torsional: dir(spv[0], "left", "right"),
    };
    let (start_s, end_s) = (eye.t_s[a], eye.t_s[b]);
    let mut n = Nystagmus {
        start_s,
        end_s,
        latency_s: start_s - still_from,
        duration_s: end_s - start_s,
        peak_spv_deg_s: spv.norm(),
        peak_t_s: eye.t_s[peak],
        peak_slow_phase_dps: [spv[0], spv[1], spv[2]],
        gravity_in_head: [g[0], g[1], g[2]],
        fast_phase,
        description: String::new(),
    };
    n.description = describe(&n, p);
    n
}

/// The nystagmus in a clinician's words.
fn describe(n: &Nystagmus, _p: &EyeParams) -> String {
    let mut parts = Vec::new();
    if let Some(v) = n.fast_phase.vertical {
        parts.push(format!("{v}beating"));
    }
    if let Some(h) = n.fast_phase.horizontal {
        // Toward the lower ear: geotropic; away from it: apogeotropic (said of a
        // nystagmus that is mainly horizontal, as in horizontal-canal BPPV).
        let [x, y, z] = n.peak_slow_phase_dps.map(f64::abs);
        let mainly_horizontal = z >= x && z >= y;
        let lower = match n.gravity_in_head[1] {
            _ if !mainly_horizontal => None,
            y if y > 0.5 => Some("left"),
            y if y < -0.5 => Some("right"),
            _ => None,
        };
        let tropic = match lower {
            Some(l) if l == h => " (geotropic)",
            Some(_) => " (apogeotropic)",
            None => "",
        };
        parts.push(format!("horizontal, beating to the {h}{tropic}"));
    }
    if let Some(t) = n.fast_phase.torsional {
        parts.push(format!("torsional toward the {t} ear"));
    }
    if parts.is_empty() {
        parts.push("weak in every component".into());
    }
    format!(
        "{}, latency {:.1} s, {:.1} s, peak {:.0} deg/s",
        parts.join(", "),
        n.latency_s,
        n.duration_s,
        n.peak_spv_deg_s
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn afferents_are_asymmetric_and_cut_off() {
        let p = EyeParams::default();
        assert_eq!(p.canal_signal_dps(0.0), 0.0);
        assert!((p.canal_signal_dps(10.0) - 10.0).abs() < 1e-12);
        // Inhibition: 0.8 of the excitation, silent below -r0 / g_inh = -225 deg/s.
        assert!((p.canal_signal_dps(-10.0) + 8.0).abs() < 1e-12);
        assert!((p.canal_signal_dps(-1000.0) + 180.0).abs() < 1e-9);
        assert!((p.canal_signal_dps(-225.0) + 180.0).abs() < 1e-9);
    }

    /// A yaw velocity step seen by all six canals as the cupula's decay, `60 e^(-t/5)`
    /// deg/s along each axis: with symmetric afferents the canals give it back
    /// exactly, and velocity storage adds `60 k (e^(-t/T) - e^(-t/5)) / (1/5 - 1/T)`,
    /// the solution of `x' = -x/T + k w`; the slow phase is minus the yaw gain times
    /// the sum. Without storage it is the canals' decay alone.
    #[test]
    fn velocity_storage_matches_its_analytic_step_response() {
        use crate::simulation::CanalTrace;
        let (tau, n, h) = (5.0, 3001, 0.01);
        let t: Vec<f64> = (0..n).map(|i| i as f64 * h).collect();
        let w = |t: f64| Vector::new(0.0, 0.0, 60.0 * (-t / tau).exp());
        let canals = CanalId::ALL
            .iter()
            .map(|&c| CanalTrace {
                canal: c,
                volume_m3: vec![0.0; n],
                excitation_m3: vec![0.0; n],
                otoconia_excitation_m3: vec![0.0; n],
                equivalent_velocity_dps: t
                    .iter()
                    .map(|&t| c.excitatory_axis().dot(&w(t)))
                    .collect(),
            })
            .collect();
        let out = SimOutput {
            t_s: t.clone(),
            canals,
            otoconia: Vec::new(),
            events: Vec::new(),
            head_speed_dps: vec![0.0; n],
            gravity_head_mps2: vec![Vector::new(0.0, 0.0, -9.81); n],
            head_orientation: Vec::new(),
            steps: n,
            dt_s: h,
            integrator: "exponential",
            wall_time_s: 0.0,
            apex_per_volume_m_per_m3: 0.0,
            equivalent_dps_per_m3: 0.0,
        };
        let mut p = EyeParams {
            inhibitory_gain_sps_per_dps: 0.5,
            ..EyeParams::default()
        };
        let (big_t, k, g) = (
            p.storage_time_constant_s,
            p.storage_gain_per_s,
            p.vor_gain[2],
        );
        let eye = slow_phase(&out, &p);
        let mut worst = 0.0f64;
        for (i, &ti) in t.iter().enumerate() {
            let x =
                60.0 * k * ((-ti / big_t).exp() - (-ti / tau).exp()) / (1.0 / tau - 1.0 / big_t);
            let want = -g * (w(ti)[2] + x);
            let e = eye.slow_phase_dps[i];
            worst = worst.max((e[2] - want).abs());
            assert!(e[0].abs() < 1e-9 && e[1].abs() < 1e-9, "{e:?}");
        }
        // The storage ODE is integrated exactly for a rate linear between outputs: the
        // exponential's curvature over 0.01 s leaves an error of order 1e-4 deg/s.
        assert!(worst < 1e-3, "worst {worst} deg/s");
        // The slow phase outlasts the cupula: at 15 s it is still a quarter of its start.
        let at15 = eye.slow_phase_dps[1500][2] / eye.slow_phase_dps[0][2];
        assert!(at15 > 0.25, "{at15}");
        p.velocity_storage = false;
        let eye = slow_phase(&out, &p);
        for (i, &ti) in t.iter().enumerate() {
            assert!((eye.slow_phase_dps[i][2] + g * w(ti)[2]).abs() < 1e-9);
        }
        assert!(eye.positional_dps.iter().all(|v| v.norm() < 1e-12));
    }

    #[test]
    fn the_canal_inverse_recovers_a_rotation_from_six_signals() {
        let inv = canal_inverse();
        let w = Vector::new(10.0, -20.0, 30.0);
        let sum = CanalId::ALL
            .iter()
            .map(|c| c.excitatory_axis() * c.excitatory_axis().dot(&w))
            .fold(Vector::zeros(), |a, b| a + b);
        assert!((inv * sum - w).norm() < 1e-9);
    }
}
