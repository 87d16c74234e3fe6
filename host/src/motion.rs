//! The head-motion pipeline over a whole recording: raw samples -> calibration ->
//! one estimator -> a table of estimates, a summary, CSV and plots.

use crate::recording::Recording;
use std::fmt;
use std::io::Write;
use vestib_firmware::filter::{Biquad3, BiquadKind, ButterworthParams};
use vestib_firmware::motion::{MahonyParams, PendulumParams, TiltParams};
use vestib_firmware::{
    AccUnit, AccelerometerTilt, AxisRemap, Calibration, GyroUnit, HeadMotionEstimator,
    MahonyFusion, MotionEstimate, PlanarPendulum,
};

/// Which estimator to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Fusion when the recording has gyroscope columns, else tilt.
    Auto,
    /// Pitch and roll from the direction of the specific force.
    Tilt,
    /// The thesis' planar flexion-extension model (pivot radius from the recording or
    /// `--pivot-radius-m`).
    Pendulum,
    /// Gyroscope + accelerometer (Mahony) fusion: full orientation.
    Fusion,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::Tilt => "tilt",
            Method::Pendulum => "pendulum",
            Method::Fusion => "fusion",
        }
    }
}

/// Everything the pipeline needs besides the samples.
#[derive(Clone, Debug)]
pub struct MotionConfig {
    pub method: Method,
    pub calibration: Calibration,
    /// Butterworth low-pass on the calibrated accelerometer before the estimator,
    /// -3 dB cut-off in Hz; `None` for none.
    pub lowpass_hz: Option<f32>,
    pub tilt: TiltParams,
    pub pendulum: PendulumParams,
    pub mahony: MahonyParams,
}

/// Overrides of a recording's own calibration metadata (from the command line).
#[derive(Clone, Debug, Default)]
pub struct CalibrationOverrides {
    pub acc_unit: Option<AccUnit>,
    pub gyro_unit: Option<GyroUnit>,
    pub acc_offset: Option<[f64; 3]>,
    pub acc_sensitivity: Option<[f64; 3]>,
    pub placement: Option<String>,
}

/// Why the pipeline cannot run on a recording.
#[derive(Debug)]
pub struct PipelineError(pub String);

impl fmt::Display for PipelineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PipelineError {}

/// Builds the firmware calibration from the recording's metadata and the overrides.
pub fn calibration_for(
    rec: &Recording,
    o: &CalibrationOverrides,
) -> Result<Calibration, PipelineError> {
    let src = rec.source.display();
    let unit = o.acc_unit.or(rec.meta.acc_unit).ok_or_else(|| {
        PipelineError(format!(
            "{src}: the accelerometer unit is not known; pass --acc-unit V|g|m/s2|counts"
        ))
    })?;
    let mut cal = Calibration::for_unit(unit);
    let offset = o.acc_offset.or(rec.meta.acc_offset);
    let sens = o.acc_sensitivity.or(rec.meta.acc_sensitivity);
    match (unit, offset, sens) {
        (AccUnit::Volts | AccUnit::AdcCounts, None, _)
        | (AccUnit::Volts | AccUnit::AdcCounts, _, None) => {
            let what = if unit == AccUnit::Volts {
                "V at 0 g and V/g"
            } else {
                "counts at 0 g and counts/g"
            };
            return Err(PipelineError(format!(
                "{src}: raw {unit:?} need an offset and a sensitivity ({what}); pass \
                 --acc-offset X,Y,Z and --acc-sensitivity X,Y,Z (or run `vestib calibrate` \
                 on a six-position recording)"
            )));
        }
        _ => {}
    }
    for i in 0..3 {
        if let Some(off) = offset {
            cal.acc[i].offset = off[i] as f32;
        }
        if let Some(s) = sens {
            if s[i] == 0.0 || !s[i].is_finite() {
                return Err(PipelineError(format!(
                    "{src}: sensitivity of axis {} is {}; it must be a non-zero number",
                    vestib_firmware::frame::AXIS_NAMES[i],
                    s[i]
                )));
            }
            cal.acc[i].sensitivity = s[i] as f32;
        }
    }
    if let Some((lo, hi)) = rec.meta.acc_full_scale {
        cal.acc_full_scale = (lo as f32, hi as f32);
    }
    if let Some(u) = o.gyro_unit.or(rec.meta.gyro_unit) {
        cal.gyro_unit = u;
    } else if rec.gyro.is_some() {
        return Err(PipelineError(format!(
            "{src}: the gyroscope unit is not known; pass --gyro-unit deg/s|rad/s"
        )));
    }
    if let Some(p) = o.placement.as_ref().or(rec.meta.placement.as_ref()) {
        cal.remap = AxisRemap::parse(p)
            .map_err(|e| PipelineError(format!("{src}: placement `{p}`: {e}")))?;
    }
    Ok(cal)
}

/// The estimates of a recording, one per sample, and what was noticed on the way.
pub struct MotionRun {
    /// The method that ran (never `Auto`).
    pub method: Method,
    pub estimates: Vec<MotionEstimate>,
    pub has_gyro: bool,
    /// Gyro magnitude per sample (rad/s, calibrated), when present.
    pub gyro_norm_rad_s: Option<Vec<f32>>,
}

/// Runs calibration and the chosen estimator over every sample.
pub fn run_motion(rec: &Recording, cfg: &MotionConfig) -> Result<MotionRun, PipelineError> {
    let has_gyro = rec.gyro.is_some();
    let method = match cfg.method {
        Method::Auto if has_gyro => Method::Fusion,
        Method::Auto => Method::Tilt,
        Method::Fusion if !has_gyro => {
            return Err(PipelineError(format!(
                "{}: --method fusion needs gyroscope columns, and this recording has none; \
                 use --method tilt or pendulum, or name them with --gyro COL,COL,COL",
                rec.source.display()
            )))
        }
        m => m,
    };
    let mut est: Box<dyn HeadMotionEstimator> = match method {
        Method::Tilt => Box::new(AccelerometerTilt::new(cfg.tilt)),
        Method::Pendulum => Box::new(PlanarPendulum::<256>::new(cfg.pendulum)),
        Method::Fusion => Box::new(MahonyFusion::new(cfg.mahony)),
        Method::Auto => unreachable!("resolved above"),
    };
    let mut lowpass = match cfg.lowpass_hz {
        Some(cutoff_hz) => {
            let rate_hz = rec
                .meta
                .rate_hz
                .or_else(|| crate::recording::median_step_s(&rec.t_s).map(|h| 1.0 / h))
                .ok_or_else(|| {
                    PipelineError(format!(
                        "{}: --lowpass-hz needs the sample rate; pass --rate-hz",
                        rec.source.display()
                    ))
                })?;
            let p = ButterworthParams {
                kind: BiquadKind::LowPass,
                cutoff_hz,
                rate_hz: rate_hz as f32,
            };
            Some(Biquad3::butterworth(p).map_err(|e| {
                PipelineError(format!("{}: --lowpass-hz: {e}", rec.source.display()))
            })?)
        }
        None => None,
    };
    let mut estimates = Vec::with_capacity(rec.t_s.len());
    let mut gyro_norm = has_gyro.then(|| Vec::with_capacity(rec.t_s.len()));
    for i in 0..rec.t_s.len() {
        let acc = rec.acc[i].map(|v| v as f32);
        let gyro = rec.gyro.as_ref().map(|g| g[i].map(|v| v as f32));
        let mut s = cfg.calibration.apply(rec.t_s[i], acc, gyro);
        if let Some(f) = lowpass.as_mut() {
            s.acc_mps2 = f.update(s.acc_mps2);
        }
        if let (Some(n), Some(w)) = (gyro_norm.as_mut(), s.gyro_rad_s) {
            n.push((w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt());
        }
        est.process(&s, &mut |e| estimates.push(e));
    }
    est.finish(&mut |e| estimates.push(e));
    Ok(MotionRun {
        method,
        estimates,
        has_gyro,
        gyro_norm_rad_s: gyro_norm,
    })
}

/// Angular velocity per estimate for plots and the summary, deg/s: the gyro magnitude
/// when there is one, the pendulum's w', or else the rate of change of the up-vector.
pub fn angular_rate_dps(run: &MotionRun) -> Vec<f64> {
    if let Some(g) = &run.gyro_norm_rad_s {
        return g.iter().map(|w| (*w as f64).to_degrees()).collect();
    }
    let e = &run.estimates;
    if e.first().is_some_and(|e| e.pendulum.is_some()) {
        return e
            .iter()
            .map(|e| {
                e.pendulum
                    .map(|p| (p.angvel_rad_s as f64).to_degrees())
                    .unwrap_or(0.0)
            })
            .collect();
    }
    let mut out = vec![0.0; e.len()];
    for i in 1..e.len() {
        let dt = e[i].t_s - e[i - 1].t_s;
        if dt > 0.0 {
            let ang = vestib_firmware::math::angle_between(e[i].up, e[i - 1].up) as f64;
            out[i] = ang.to_degrees() / dt;
        }
    }
    out
}

/// Summary of a run, printed by `vestib motion`.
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

impl fmt::Display for MotionSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "method            {}", self.method)?;
        writeln!(f, "samples           {}", self.samples)?;
        writeln!(f, "duration          {:.3} s", self.duration_s)?;
        writeln!(f, "rate              {:.2} Hz", self.rate_hz)?;
        writeln!(
            f,
            "pitch             {:.1} .. {:.1} deg (range {:.1} deg; + = nose down)",
            self.pitch_range_deg.0,
            self.pitch_range_deg.1,
            self.pitch_range_deg.1 - self.pitch_range_deg.0
        )?;
        writeln!(
            f,
            "roll              {:.1} .. {:.1} deg (+ = right ear down)",
            self.roll_range_deg.0, self.roll_range_deg.1
        )?;
        if let Some((lo, hi)) = self.pendulum_angle_range_deg {
            writeln!(
                f,
                "pendulum angle    {lo:.1} .. {hi:.1} deg (range {:.1} deg)",
                hi - lo
            )?;
        }
        writeln!(
            f,
            "peak ang. vel.    {:.1} deg/s",
            self.peak_angular_velocity_dps
        )?;
        write!(f, "flagged samples   {}", self.flagged_samples)?;
        if !self.flag_counts.is_empty() {
            let parts: Vec<String> = self
                .flag_counts
                .iter()
                .map(|(n, c)| format!("{n} {c}"))
                .collect();
            write!(f, " ({})", parts.join(", "))?;
        }
        writeln!(f)?;
        writeln!(f, "timing issues     {}", self.timing_issues)?;
        write!(f, "skipped records   {}", self.skipped_records)
    }
}

/// Writes the estimates as CSV: `t_s, pitch_deg, roll_deg, up_x, up_y, up_z`, then
/// `q_w, q_x, q_y, q_z` for fusion, `angle_rad, angvel_rad_s, angacc_rad_s2, disp_y_m,
/// disp_z_m` for the pendulum, and `flags` (names joined by `|`).
pub fn write_motion_csv<W: Write>(w: W, run: &MotionRun) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(w);
    let quat = run.method == Method::Fusion;
    let pend = run.method == Method::Pendulum;
    write!(w, "t_s,pitch_deg,roll_deg,up_x,up_y,up_z")?;
    if quat {
        write!(w, ",q_w,q_x,q_y,q_z")?;
    }
    if pend {
        write!(w, ",angle_rad,angvel_rad_s,angacc_rad_s2,disp_y_m,disp_z_m")?;
    }
    writeln!(w, ",flags")?;
    for e in &run.estimates {
        write!(
            w,
            "{:.6},{:.4},{:.4},{:.6},{:.6},{:.6}",
            e.t_s,
            // `+ 0.0` turns -0.0 into 0.0, so upright prints as 0.0000.
            (e.pitch_rad as f64).to_degrees() + 0.0,
            (e.roll_rad as f64).to_degrees() + 0.0,
            e.up[0],
            e.up[1],
            e.up[2]
        )?;
        if quat {
            let q = e.orientation.unwrap_or_default();
            write!(w, ",{:.7},{:.7},{:.7},{:.7}", q.w, q.x, q.y, q.z)?;
        }
        if pend {
            match e.pendulum {
                Some(p) => write!(
                    w,
                    ",{:.7},{:.6},{:.5},{:.7},{:.7}",
                    p.angle_rad, p.angvel_rad_s, p.angacc_rad_s2, p.disp_y_m, p.disp_z_m
                )?,
                None => write!(w, ",,,,,")?,
            }
        }
        let names: Vec<&str> = e.flags.names().collect();
        writeln!(w, ",{}", names.join("|"))?;
    }
    w.flush()
}
