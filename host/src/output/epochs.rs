//! The study's epoch outputs: days and participants as CSV (serde rows), every minute
//! with its flags, and a participant's recording drawn over the days.

use super::plot::{self, Panel, Series};
use super::OutputError;
use crate::clock::format_clock;
use crate::study::epochs::{Minute, StudyParams};
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// The settings the tables were made with (`settings.json` beside them): the non-wear
/// rule and the counts it looked at, the cut points, validity and time zone.
pub fn settings_json(p: &StudyParams) -> serde_json::Value {
    serde_json::json!({
        "vestib_version": env!("CARGO_PKG_VERSION"),
        "nonwear_rule": p.nonwear.name(),
        "nonwear_axis": p.nonwear_axis.name(),
        "cutpoints_counts_per_min": {
            "light": p.cutpoints.light_min,
            "moderate": p.cutpoints.moderate_min,
            "vigorous": p.cutpoints.vigorous_min,
        },
        "min_wear_h": p.min_wear_h,
        "min_days": p.min_days,
        "timezone": p.timezone.map(|z| z.name().to_string()),
        "filled_as_nonwear": p.filled_as_nonwear,
    })
}

/// [`settings_json`] written to `path`.
pub fn write_settings_json(path: &Path, p: &StudyParams) -> Result<(), OutputError> {
    let text = serde_json::to_string_pretty(&settings_json(p)).unwrap_or_default();
    std::fs::write(path, text + "\n").map_err(OutputError::write(path))
}

/// Rows as CSV with a header from their field names (`days.csv`, `participants.csv`).
pub fn write_rows_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<(), OutputError> {
    let io = |e: csv::Error| OutputError::Write {
        path: path.to_path_buf(),
        source: e.into(),
    };
    let mut w = csv::Writer::from_path(path).map_err(io)?;
    for r in rows {
        w.serialize(r).map_err(io)?;
    }
    w.flush().map_err(OutputError::write(path))
}

/// Every minute: `clock, local_date, axis1, axis2, axis3, steps, epochs,
/// filled_samples, wear, intensity, mvpa_bout`.
pub fn write_minutes_csv(path: &Path, mins: &[Minute]) -> Result<(), OutputError> {
    let file = std::fs::File::create(path).map_err(OutputError::write(path))?;
    write_minutes(std::io::BufWriter::new(file), mins).map_err(OutputError::write(path))
}

fn write_minutes<W: Write>(mut w: W, mins: &[Minute]) -> std::io::Result<()> {
    writeln!(
        w,
        "clock,local_date,axis1,axis2,axis3,steps,epochs,filled_samples,wear,intensity,mvpa_bout"
    )?;
    for m in mins {
        writeln!(
            w,
            "{},{},{},{},{},{},{},{},{},{},{}",
            format_clock(m.clock_s),
            m.local_date,
            m.counts[0],
            m.counts[1],
            m.counts[2],
            m.steps,
            m.epochs,
            m.filled_samples,
            u8::from(m.wear),
            m.intensity.name(),
            u8::from(m.in_bout)
        )?;
    }
    w.flush()
}

/// Axis-1 counts per minute, wear and intensity class over the days of a recording.
pub fn plot_week(path: &Path, name: &str, mins: &[Minute]) -> Result<(), OutputError> {
    let t0 = mins.first().map_or(0.0, |m| m.clock_s);
    let t: Vec<f64> = mins.iter().map(|m| (m.clock_s - t0) / 86_400.0).collect();
    let cpm: Vec<f64> = mins.iter().map(|m| m.counts[0] as f64).collect();
    let wear: Vec<f64> = mins
        .iter()
        .map(|m| if m.wear { 1.0 } else { 0.0 })
        .collect();
    let class: Vec<f64> = mins.iter().map(|m| m.intensity as u8 as f64).collect();
    let panels = [
        Panel {
            y_label: "axis 1 counts/min",
            series: vec![Series {
                label: "counts/min",
                t_s: &t,
                y: &cpm,
                color: plot::BLUE_,
            }],
        },
        Panel {
            y_label: "worn (1) / intensity (0-3)",
            series: vec![
                Series {
                    label: "worn",
                    t_s: &t,
                    y: &wear,
                    color: plot::GREEN_,
                },
                Series {
                    label: "intensity class",
                    t_s: &t,
                    y: &class,
                    color: plot::ORANGE_,
                },
            ],
        },
    ];
    plot::plot_panels(
        path,
        &format!("{name} (x axis: days from the start)"),
        &panels,
    )
}
