//! Head motion as CSV (one row per estimate), as a plot, and the summary as text.

use super::plot::{self, Panel, Series};
use super::OutputError;
use crate::motion::{angular_rate_dps, Method, MotionRun, MotionSummary};
use std::fmt;
use std::io::Write;
use std::path::Path;
use vestib_firmware::motion::MotionEstimate;
use vestib_firmware::sample::SampleFlags;

/// Writes the estimates of `run` to `path` (`write_motion`).
pub fn write_motion_csv(path: &Path, run: &MotionRun) -> Result<(), OutputError> {
    let file = std::fs::File::create(path).map_err(OutputError::write(path))?;
    write_motion(file, run).map_err(OutputError::write(path))
}

/// Writes the estimates as CSV: `t_s, pitch_deg, roll_deg, up_x, up_y, up_z`, then
/// `q_w, q_x, q_y, q_z` for fusion, `angle_rad, angvel_rad_s, angacc_rad_s2, disp_y_m,
/// disp_z_m` for the pendulum, and `flags` (names joined by `|`).
fn write_motion<W: Write>(w: W, run: &MotionRun) -> std::io::Result<()> {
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

/// Angles and angular velocity over time, into `path` (PNG or SVG); `input` names the
/// recording in the title. Roll (and yaw, with fusion) are drawn as angles that wrap
/// at +-180 deg: their lines break there.
pub fn plot_motion(path: &Path, input: &Path, run: &MotionRun) -> Result<(), OutputError> {
    // An estimate held over a bad sample (or before the first good one) measured
    // nothing: it is drawn as a gap.
    let unmeasured =
        SampleFlags(SampleFlags::NON_FINITE.0 | SampleFlags::HELD.0 | SampleFlags::UNINITIALIZED.0);
    let rate_dps = angular_rate_dps(run);
    let gap = |e: &MotionEstimate, v: f64| {
        if e.flags.intersects(unmeasured) {
            f64::NAN
        } else {
            v
        }
    };
    let each = |f: &dyn Fn(&MotionEstimate) -> f64| -> Vec<f64> {
        run.estimates.iter().map(|e| gap(e, f(e))).collect()
    };
    let t: Vec<f64> = run.estimates.iter().map(|e| e.t_s).collect();
    let pitch = each(&|e| (e.pitch_rad as f64).to_degrees());
    let roll = each(&|e| (e.roll_rad as f64).to_degrees());
    let yaw = each(&yaw_deg);
    let rate: Vec<f64> = run
        .estimates
        .iter()
        .zip(rate_dps)
        .map(|(e, r)| gap(e, r))
        .collect();
    let mut angle = vec![Series::line("pitch (+ nose down)", &t, &pitch, plot::BLUE_)];
    if run.method != Method::Pendulum {
        angle.push(Series::line("roll (+ right ear down)", &t, &roll, plot::ORANGE_).angle_deg());
    }
    if run.method == Method::Fusion {
        angle.push(Series::line("yaw (+ to the left; drifts)", &t, &yaw, plot::RED_).angle_deg());
    }
    let rate_label = match (run.has_gyro, run.method) {
        (true, _) => "|gyro|",
        (false, Method::Pendulum) => "w' (pendulum)",
        _ => "rate of tilt",
    };
    let panels = [
        Panel::new("angle (deg)", angle),
        Panel::new(
            "angular velocity (deg/s)",
            vec![Series::line(rate_label, &t, &rate, plot::GREEN_)],
        ),
    ];
    let title = plot::figure_title(&[input], &format!("head motion by {}", run.method.name()));
    plot::plot_panels(path, &title, &plot::TimeAxis::Seconds, &panels)
}

/// Heading about the earth's vertical of a fusion estimate, deg in [-180, 180]
/// (Z-Y-X yaw of the head-to-earth quaternion; + turns the nose to the left). NaN
/// without an orientation.
fn yaw_deg(e: &MotionEstimate) -> f64 {
    match e.orientation {
        Some(q) => {
            let (w, x, y, z) = (q.w as f64, q.x as f64, q.y as f64, q.z as f64);
            (2.0 * (w * z + x * y))
                .atan2(1.0 - 2.0 * (y * y + z * z))
                .to_degrees()
        }
        None => f64::NAN,
    }
}

/// The summary as `vestib motion` prints it, one quantity per line.
pub struct SummaryText<'a>(pub &'a MotionSummary);

impl fmt::Display for SummaryText<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = self.0;
        writeln!(f, "method            {}", s.method)?;
        writeln!(f, "samples           {}", s.samples)?;
        writeln!(f, "duration          {:.3} s", s.duration_s)?;
        writeln!(f, "rate              {:.2} Hz", s.rate_hz)?;
        writeln!(
            f,
            "pitch             {:.1} .. {:.1} deg (range {:.1} deg; + = nose down)",
            s.pitch_range_deg.0,
            s.pitch_range_deg.1,
            s.pitch_range_deg.1 - s.pitch_range_deg.0
        )?;
        writeln!(
            f,
            "roll              {:.1} .. {:.1} deg (+ = right ear down)",
            s.roll_range_deg.0, s.roll_range_deg.1
        )?;
        if let Some((lo, hi)) = s.pendulum_angle_range_deg {
            writeln!(
                f,
                "pendulum angle    {lo:.1} .. {hi:.1} deg (range {:.1} deg)",
                hi - lo
            )?;
        }
        writeln!(
            f,
            "peak ang. vel.    {:.1} deg/s",
            s.peak_angular_velocity_dps
        )?;
        write!(f, "flagged samples   {}", s.flagged_samples)?;
        if !s.flag_counts.is_empty() {
            let parts: Vec<String> = s
                .flag_counts
                .iter()
                .map(|(n, c)| format!("{n} {c}"))
                .collect();
            write!(f, " ({})", parts.join(", "))?;
        }
        writeln!(f)?;
        writeln!(f, "timing issues     {}", s.timing_issues)?;
        write!(f, "skipped records   {}", s.skipped_records)
    }
}
