//! What a head-motion run found: ranges of pitch and roll, peak angular velocity,
//! flagged samples, timing issues, skipped records.

use super::{angular_rate_dps, MotionRun};
use crate::recording::Recording;

/// Summary of a run, printed by `vestib motion`; angles in degrees (pitch + = nose
/// down, roll + = right ear down).
#[derive(Clone, Debug, serde::Serialize)]
pub struct MotionSummary {
    pub method: &'static str,
    pub samples: usize,
    pub duration_s: f64,
    pub rate_hz: f64,
    pub pitch_range_deg: (f64, f64),
    pub roll_range_deg: (f64, f64),
    pub pendulum_angle_range_deg: Option<(f64, f64)>,
    pub peak_angular_velocity_dps: f64,
    pub flagged_samples: usize,
    pub flag_counts: Vec<(String, usize)>,
    pub timing_issues: usize,
    pub skipped_records: usize,
}

/// The summary of `run` over `rec`.
pub fn summarize(rec: &Recording, run: &MotionRun) -> MotionSummary {
    let e = &run.estimates;
    let range = |it: &mut dyn Iterator<Item = f64>| {
        it.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
    };
    let pitch = range(&mut e.iter().map(|e| (e.pitch_rad as f64).to_degrees()));
    let roll = range(&mut e.iter().map(|e| (e.roll_rad as f64).to_degrees()));
    let pend = e.first().and_then(|f| f.pendulum).map(|_| {
        range(
            &mut e
                .iter()
                .filter_map(|e| e.pendulum)
                .map(|p| (p.angle_rad as f64).to_degrees()),
        )
    });
    let rate = angular_rate_dps(run);
    let peak = rate.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let mut counts: Vec<(String, usize)> = Vec::new();
    let mut flagged = 0;
    for est in e {
        if !est.flags.is_empty() {
            flagged += 1;
        }
        for name in est.flags.names() {
            match counts.iter_mut().find(|(n, _)| n == name) {
                Some(c) => c.1 += 1,
                None => counts.push((name.to_string(), 1)),
            }
        }
    }
    let duration = match (rec.t_s.first(), rec.t_s.last()) {
        (Some(a), Some(b)) => b - a,
        _ => 0.0,
    };
    let rate_hz = rec.meta.rate_hz.unwrap_or_else(|| {
        if duration > 0.0 {
            (rec.t_s.len() - 1) as f64 / duration
        } else {
            0.0
        }
    });
    MotionSummary {
        method: run.method.name(),
        samples: e.len(),
        duration_s: duration,
        rate_hz,
        pitch_range_deg: pitch,
        roll_range_deg: roll,
        pendulum_angle_range_deg: pend,
        peak_angular_velocity_dps: peak,
        flagged_samples: flagged,
        flag_counts: counts,
        timing_issues: rec.timing.len(),
        skipped_records: rec.skipped.len(),
    }
}
