//! The study's epoch outputs: days and participants as CSV (serde rows), every minute
//! with its flags, and a participant's recording drawn over the days.

use super::plot;
use super::OutputError;
use crate::clock::{format_clock, naive_of};
use crate::study::epochs::{Minute, StudyParams};
use serde::Serialize;
use std::io::Write;
use std::path::Path;
use vestib_firmware::epochs::{CutPoints, Intensity};

/// The settings the tables were made with (`settings.json` beside them): the non-wear
/// rule and the counts it looked at, the cut points, validity and time zone, and how
/// raw inputs were counted.
pub fn settings_json(p: &StudyParams) -> serde_json::Value {
    let raw = crate::study::epochs::raw_counts_settings();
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
        "raw_files_counted_as": {
            "algorithm": "ActiGraph activity counts (Neishabouri et al. 2022, as agcounts)",
            "epoch_s": raw.epoch_s,
            "axis_order": raw.axis_order.map_or_else(
                || "the reader's: Axis1 = Y, Axis2 = X, Axis3 = Z for ActiGraph files, x, y, z otherwise".to_string(),
                |o| o.to_string()
            ),
            "applies_to": ".gt3x, .cwa and ActiLife RAW CSV inputs (vestib counts FILE --epoch-s 60)",
        },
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

/// Axis-1 counts per minute over the days of a recording, into `path` (PNG or SVG),
/// titled with `input`: the intensity classes as bands between the cut points, named
/// beside the plot, and non-wear shaded grey behind the counts. The time axis is the
/// device's local clock, with a tick at the start of each local day as the tables
/// split them (`Minute::local_date`).
pub fn plot_week(
    path: &Path,
    input: &Path,
    mins: &[Minute],
    cuts: CutPoints,
) -> Result<(), OutputError> {
    let t: Vec<f64> = mins.iter().map(|m| m.clock_s).collect();
    let cpm: Vec<f64> = mins.iter().map(|m| m.counts[0] as f64).collect();
    let (light, moderate, vigorous) = (
        f64::from(cuts.light_min),
        f64::from(cuts.moderate_min),
        f64::from(cuts.vigorous_min),
    );
    let band = |i: Intensity, y0: f64, y1: f64, color| plot::Band {
        name: i.name(),
        y0,
        y1,
        color,
    };
    let panel = plot::Panel {
        y_label: "axis 1 counts/min",
        series: vec![plot::Series::line("counts/min", &t, &cpm, plot::BLUE_)],
        bands: vec![
            band(Intensity::Sedentary, 0.0, light, plot::GREY_),
            band(Intensity::Light, light, moderate, plot::GREEN_),
            band(Intensity::Moderate, moderate, vigorous, plot::ORANGE_),
            band(Intensity::Vigorous, vigorous, f64::INFINITY, plot::RED_),
        ],
        shade: Some(plot::Shade {
            label: "non-wear",
            spans: nonwear_spans(mins),
            color: plot::GREY_,
        }),
    };
    let axis = plot::TimeAxis::Labelled {
        desc: "local date and time (the device's clock)".into(),
        ticks: day_ticks(mins),
    };
    let title = plot::figure_title(&[input], "axis 1 counts per minute, wear and intensity");
    plot::plot_panels(path, &title, &axis, &[panel])
}

/// The intervals of consecutive non-wear minutes, device-clock s (each minute to its
/// end).
fn nonwear_spans(mins: &[Minute]) -> Vec<(f64, f64)> {
    let mut spans: Vec<(f64, f64)> = Vec::new();
    for m in mins.iter().filter(|m| !m.wear) {
        match spans.last_mut() {
            Some(last) if (m.clock_s - last.1).abs() < 1.0 => last.1 = m.clock_s + 60.0,
            _ => spans.push((m.clock_s, m.clock_s + 60.0)),
        }
    }
    spans
}

/// Time-axis ticks: the first minute of each local day, `Tue 13 Jun`, and the start
/// of the recording with its time of day when the first day starts more than a
/// quarter of a day later; for a recording of under two days, every 6 h between them.
fn day_ticks(mins: &[Minute]) -> Vec<(f64, String)> {
    let Some(first) = mins.first() else {
        return Vec::new();
    };
    let mut days: Vec<(f64, String)> = Vec::new();
    for w in mins.windows(2) {
        if w[1].local_date != w[0].local_date {
            days.push((w[1].clock_s, w[1].local_date.format("%a %d %b").to_string()));
        }
    }
    let span_s = mins.last().map_or(0.0, |m| m.clock_s) - first.clock_s;
    let mut ticks = Vec::new();
    if days.first().is_none_or(|d| d.0 - first.clock_s > 21_600.0) {
        let label = format!(
            "{} {}",
            first.local_date.format("%a %d %b"),
            naive_of(first.clock_s).format("%H:%M")
        );
        ticks.push((first.clock_s, label));
    }
    if span_s < 2.0 * 86_400.0 {
        let mut t = first.clock_s - first.clock_s.rem_euclid(21_600.0) + 21_600.0;
        while t < first.clock_s + span_s {
            let near_day = days.iter().any(|d| (d.0 - t).abs() < 3_600.0);
            if !near_day && t - first.clock_s > 3_600.0 {
                ticks.push((t, naive_of(t).format("%H:%M").to_string()));
            }
            t += 21_600.0;
        }
    }
    ticks.extend(days);
    ticks.sort_by(|a, b| a.0.total_cmp(&b.0));
    ticks
}
