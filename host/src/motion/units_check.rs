//! Whether a recording's data fit the units it declares.
//!
//! At rest an accelerometer reads 1 g, whatever it is mounted on; so the median
//! magnitude over the recording's stillest windows, in the declared unit, must be near
//! 1 g. When it is not, the raw values are tried as the other units (about 1 means g,
//! about 9.8 means m/s^2, 0-3.6 V per axis means volts, large integers mean ADC
//! counts) and the error names the one that fits and the flag that sets it. A
//! gyroscope is checked against the accelerometer: between two still postures the
//! head turned at least as far as gravity's direction moved, so the integrated angular
//! speed divided by that tilt is at least about 1 in the right unit, and 57 times
//! smaller (rad/s read as deg/s) or larger (deg/s read as rad/s) in the wrong one.
//! `--force-unit` turns a mismatch into a warning.

use super::MotionError;
use crate::recording::{median_step_s, Recording};
use vestib_firmware::{AccUnit, Calibration, GyroUnit, STANDARD_GRAVITY_MPS2};

/// Length of a stillness window, s.
const WINDOW_S: f64 = 0.5;
/// At rest, the declared unit must give 1 g within this range.
const REST_G: (f64, f64) = (0.8, 1.25);
/// The quantile of window spread below which (times 2) a window counts as still.
const STILL_SHARE: f64 = 0.2;
/// A tilt between two still postures large enough to test the gyroscope, rad (15 deg).
const MIN_TILT_RAD: f64 = 0.26;
/// Degrees in a radian.
const DEG_PER_RAD: f64 = 57.295_779_513_082_32;

/// One stillness window: where it is and what it read.
#[derive(Clone, Copy, Debug)]
struct Window {
    /// First and one-past-last sample.
    range: (usize, usize),
    /// Largest per-axis standard deviation of the calibrated values, m/s^2.
    spread: f64,
    /// Mean calibrated acceleration, m/s^2.
    mean: [f64; 3],
    /// Mean raw value per axis, in the declared unit.
    raw_mean: [f64; 3],
}

/// Checks the declared accelerometer and gyroscope units of `rec` against its data.
/// Returns the warnings of a forced mismatch; a mismatch not forced is an error that
/// names the unit the data fit.
pub fn check_units(
    rec: &Recording,
    cal: &Calibration,
    declared_acc: AccUnit,
    force: bool,
) -> Result<Vec<String>, MotionError> {
    let mut warnings = Vec::new();
    let windows = windows(rec, cal);
    let still = stillest(&windows);
    if still.is_empty() {
        return Ok(warnings);
    }
    let mut problems = Vec::new();
    if let Some(e) = acc_mismatch(rec, declared_acc, &still) {
        problems.push(e);
    }
    if rec.gyro.is_some() {
        if let Some(e) = gyro_mismatch(rec, cal, cal.gyro_unit, &still) {
            problems.push(e);
        }
    }
    if force {
        for e in problems {
            warnings.push(format!("{e} (kept as declared: --force-unit)"));
        }
        return Ok(warnings);
    }
    match problems.len() {
        0 => Ok(warnings),
        1 => Err(problems.remove(0)),
        _ => Err(MotionError::UnitMismatches { errors: problems }),
    }
}

/// Windows of `WINDOW_S` over the calibrated accelerometer.
fn windows(rec: &Recording, cal: &Calibration) -> Vec<Window> {
    let rate = rec
        .meta
        .rate_hz
        .or_else(|| median_step_s(&rec.t_s).map(|h| 1.0 / h))
        .filter(|r| r.is_finite() && *r > 0.0)
        .unwrap_or(100.0);
    let n = ((WINDOW_S * rate).round() as usize).clamp(5, 10_000);
    let mut out = Vec::new();
    let mut start = 0;
    while start + n <= rec.acc.len() {
        let range = (start, start + n);
        let mut sum = [0.0; 3];
        let mut sum2 = [0.0; 3];
        let mut raw_sum = [0.0; 3];
        let mut ok = true;
        for raw in &rec.acc[range.0..range.1] {
            let a = cal.apply(0.0, raw.map(|v| v as f32), None).acc_mps2;
            for k in 0..3 {
                let v = f64::from(a[k]);
                ok &= v.is_finite() && raw[k].is_finite();
                sum[k] += v;
                sum2[k] += v * v;
                raw_sum[k] += raw[k];
            }
        }
        if ok {
            let nf = n as f64;
            let mean = sum.map(|s| s / nf);
            let spread = (0..3)
                .map(|k| (sum2[k] / nf - mean[k] * mean[k]).max(0.0).sqrt())
                .fold(0.0, f64::max);
            out.push(Window {
                range,
                spread,
                mean,
                raw_mean: raw_sum.map(|s| s / nf),
            });
        }
        start += n;
    }
    out
}

/// The still windows, in time order: those whose spread is at most twice that of the
/// `STILL_SHARE` quantile (so every window of every still posture counts, not only the
/// stillest few).
fn stillest(windows: &[Window]) -> Vec<Window> {
    if windows.is_empty() {
        return Vec::new();
    }
    let mut spreads: Vec<f64> = windows.iter().map(|w| w.spread).collect();
    spreads.sort_by(f64::total_cmp);
    let q = spreads[((spreads.len() as f64 * STILL_SHARE) as usize).min(spreads.len() - 1)];
    windows
        .iter()
        .filter(|w| w.spread <= 2.0 * q)
        .copied()
        .collect()
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The accelerometer mismatch, if the still windows do not read 1 g.
fn acc_mismatch(rec: &Recording, declared: AccUnit, still: &[Window]) -> Option<MotionError> {
    let g = f64::from(STANDARD_GRAVITY_MPS2);
    let at_rest_g = median(still.iter().map(|w| norm(w.mean) / g).collect());
    if (REST_G.0..=REST_G.1).contains(&at_rest_g) {
        return None;
    }
    let raw_norm = median(still.iter().map(|w| norm(w.raw_mean)).collect());
    let per_axis_in = |lo: f64, hi: f64| {
        still
            .iter()
            .all(|w| w.raw_mean.iter().all(|v| (lo..=hi).contains(v)))
    };
    let whole = rec
        .acc
        .iter()
        .take(10_000)
        .flatten()
        .all(|v| v.fract() == 0.0);
    let fits = if (REST_G.0..=REST_G.1).contains(&raw_norm) {
        Some(AccUnit::G)
    } else if (REST_G.0 * g..=REST_G.1 * g).contains(&raw_norm) {
        Some(AccUnit::Mps2)
    } else if per_axis_in(0.0, 3.6) {
        Some(AccUnit::Volts)
    } else if whole && raw_norm > 50.0 {
        Some(AccUnit::AdcCounts)
    } else {
        None
    };
    Some(MotionError::AccUnitMismatch {
        source_path: rec.source.clone(),
        declared,
        at_rest_g,
        fits: fits.filter(|f| *f != declared),
    })
}

/// The gyroscope mismatch, if its angles are 57 times off the accelerometer's tilts
/// or its peak speed is beyond any head's in the declared unit.
fn gyro_mismatch(
    rec: &Recording,
    cal: &Calibration,
    declared: GyroUnit,
    still: &[Window],
) -> Option<MotionError> {
    let gyro = rec.gyro.as_ref()?;
    let to_rad = f64::from(declared.to_rad_s());
    // Angle turned between consecutive still windows (integrated |w|), against the
    // angle between their gravity directions.
    let mut ratios = Vec::new();
    for pair in still.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let cos = (dot(a.mean, b.mean) / (norm(a.mean) * norm(b.mean))).clamp(-1.0, 1.0);
        let tilt = cos.acos();
        if tilt.is_nan() || tilt < MIN_TILT_RAD {
            continue;
        }
        let mid = |w: Window| (w.range.0 + w.range.1) / 2;
        let (i0, i1) = (mid(a), mid(b).min(gyro.len()).min(rec.t_s.len()));
        let mut turned = 0.0;
        for i in i0 + 1..i1 {
            let dt = rec.t_s[i] - rec.t_s[i - 1];
            let w = cal.remap.apply(gyro[i].map(|v| v as f32));
            let w = norm(w.map(f64::from)) * to_rad;
            if dt.is_finite() && dt > 0.0 && w.is_finite() {
                turned += w * dt;
            }
        }
        ratios.push(turned / tilt);
    }
    let peak = gyro
        .iter()
        .map(|w| norm(*w) * to_rad)
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let ratio = (!ratios.is_empty()).then(|| median(ratios));
    let fits = match declared {
        GyroUnit::DegPerS if ratio.is_some_and(|r| r < 0.25 && r * DEG_PER_RAD >= 0.6) => {
            Some(GyroUnit::RadPerS)
        }
        GyroUnit::RadPerS
            if peak > 40.0 || ratio.is_some_and(|r| r > 15.0 && r / DEG_PER_RAD >= 0.6) =>
        {
            Some(GyroUnit::DegPerS)
        }
        _ => None,
    }?;
    Some(MotionError::GyroUnitMismatch {
        source_path: rec.source.clone(),
        declared,
        fits,
        turned_per_tilt: ratio,
        peak_deg_s: peak * DEG_PER_RAD,
    })
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::RecordingMeta;

    /// 10 s at 100 Hz: still flat, a 90-degree pitch over 2 s, still tilted; the
    /// accelerometer in g scaled by `acc_scale`, the gyroscope in rad/s scaled by
    /// `gyro_scale`.
    fn recording(
        acc_scale: f64,
        gyro_scale: f64,
        acc_unit: AccUnit,
        gyro_unit: GyroUnit,
    ) -> Recording {
        let n = 1000;
        let mut acc = Vec::new();
        let mut gyro = Vec::new();
        for i in 0..n {
            let t = i as f64 / 100.0;
            let (theta, w) = if t < 4.0 {
                (0.0, 0.0)
            } else if t < 6.0 {
                let u = (t - 4.0) / 2.0;
                (
                    std::f64::consts::FRAC_PI_2 * u,
                    std::f64::consts::FRAC_PI_2 / 2.0,
                )
            } else {
                (std::f64::consts::FRAC_PI_2, 0.0)
            };
            acc.push([theta.sin() * acc_scale, 0.0, theta.cos() * acc_scale]);
            gyro.push([0.0, w * gyro_scale, 0.0]);
        }
        Recording {
            t_s: (0..n).map(|i| i as f64 / 100.0).collect(),
            acc,
            gyro: Some(gyro),
            meta: RecordingMeta {
                rate_hz: Some(100.0),
                acc_unit: Some(acc_unit),
                gyro_unit: Some(gyro_unit),
                ..RecordingMeta::default()
            },
            ..Recording::default()
        }
    }

    fn check(rec: &Recording, force: bool) -> Result<Vec<String>, MotionError> {
        let o = super::super::CalibrationOverrides::default();
        let cal = super::super::calibration_for(rec, &o).unwrap();
        check_units(rec, &cal, rec.meta.acc_unit.unwrap(), force)
    }

    #[test]
    fn right_units_pass_and_wrong_ones_name_the_unit_that_fits() {
        let g = f64::from(STANDARD_GRAVITY_MPS2);
        assert!(
            check(&recording(1.0, 1.0, AccUnit::G, GyroUnit::RadPerS), false)
                .unwrap()
                .is_empty()
        );
        assert!(check(
            &recording(1.0, DEG_PER_RAD, AccUnit::G, GyroUnit::DegPerS),
            false
        )
        .unwrap()
        .is_empty());
        // m/s^2 declared as g.
        let e = check(&recording(g, 1.0, AccUnit::G, GyroUnit::RadPerS), false).unwrap_err();
        assert!(
            matches!(
                e,
                MotionError::AccUnitMismatch {
                    fits: Some(AccUnit::Mps2),
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("--acc-unit m/s2"), "{e}");
        // g declared as m/s^2.
        let e = check(
            &recording(1.0, 1.0, AccUnit::Mps2, GyroUnit::RadPerS),
            false,
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                MotionError::AccUnitMismatch {
                    fits: Some(AccUnit::G),
                    ..
                }
            ),
            "{e}"
        );
        // rad/s declared as deg/s, and deg/s declared as rad/s.
        let e = check(&recording(1.0, 1.0, AccUnit::G, GyroUnit::DegPerS), false).unwrap_err();
        assert!(e.to_string().contains("--gyro-unit rad/s"), "{e}");
        let e = check(
            &recording(1.0, DEG_PER_RAD, AccUnit::G, GyroUnit::RadPerS),
            false,
        )
        .unwrap_err();
        assert!(e.to_string().contains("--gyro-unit deg/s"), "{e}");
        // Forced: a warning that still names the unit.
        let w = check(&recording(g, 1.0, AccUnit::G, GyroUnit::RadPerS), true).unwrap();
        assert!(
            w.len() == 1 && w[0].contains("m/s2") && w[0].contains("--force-unit"),
            "{w:?}"
        );
    }
}
