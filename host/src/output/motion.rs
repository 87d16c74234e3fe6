//! Head motion as CSV (one row per estimate), as a plot, and the summary as text.

use super::plot::{self, Panel, Series};
use super::OutputError;
use crate::motion::{angular_rate_dps, Method, MotionRun, MotionSummary};
use std::fmt;
use std::io::Write;
use std::path::Path;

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

/// Angle and angular velocity over time, into `path` (PNG or SVG); `input` names the
/// recording in the title.
pub fn plot_motion(path: &Path, input: &Path, run: &MotionRun) -> Result<(), OutputError> {
    let t: Vec<f64> = run.estimates.iter().map(|e| e.t_s).collect();
    let pitch: Vec<f64> = run
        .estimates
        .iter()
        .map(|e| (e.pitch_rad as f64).to_degrees())
        .collect();
    let roll: Vec<f64> = run
        .estimates
        .iter()
        .map(|e| (e.roll_rad as f64).to_degrees())
        .collect();
    let rate = angular_rate_dps(run);
    let mut angle = vec![Series {
        label: "pitch (+ nose down)",
        t_s: &t,
        y: &pitch,
        color: plot::BLUE_,
    }];
    if run.method != Method::Pendulum {
        angle.push(Series {
            label: "roll (+ right ear down)",
            t_s: &t,
            y: &roll,
            color: plot::ORANGE_,
        });
    }
    let rate_label = match (run.has_gyro, run.method) {
        (true, _) => "|gyro|",
        (false, Method::Pendulum) => "w' (pendulum)",
        _ => "rate of tilt",
    };
    let panels = [
        Panel {
            y_label: "angle (deg)",
            series: angle,
        },
        Panel {
            y_label: "angular velocity (deg/s)",
            series: vec![Series {
                label: rate_label,
                t_s: &t,
                y: &rate,
                color: plot::GREEN_,
            }],
        },
    ];
    let title = format!(
        "{} ({})",
        input
            .file_name()
            .and_then(|s| s.to_str())
            .unwrap_or("recording"),
        run.method.name()
    );
    plot::plot_panels(path, &title, &panels)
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
