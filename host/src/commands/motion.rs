//! `vestib motion`: a recording -> head motion per sample (CSV), a summary, a plot.

use super::{read_recording, sibling, CmdResult};
use std::path::PathBuf;
use vestib::motion::{self, MotionSettings};
use vestib::output::motion::{plot_motion, write_motion_csv, SummaryText};
use vestib::recording::ReadOptions;

/// What `vestib motion` was asked.
#[derive(Clone, Debug)]
pub struct Motion {
    /// The recording.
    pub file: PathBuf,
    /// How to read it.
    pub read: ReadOptions,
    /// Estimator, calibration, radii, filter.
    pub motion: MotionSettings,
    /// Output CSV; default `<FILE stem>.motion.csv` next to the input.
    pub out: Option<PathBuf>,
    /// Also draw angle and angular velocity into this PNG or SVG.
    pub plot: Option<PathBuf>,
    /// Print the summary as JSON.
    pub json: bool,
}

/// Read, estimate, write the CSV, report, plot.
pub fn run(a: &Motion) -> CmdResult {
    let rec = read_recording(&a.file, &a.read)?;
    let run = motion::estimate(&rec, &a.motion).map_err(|e| e.to_string())?;
    for w in &run.warnings {
        eprintln!("warning: {w}");
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| sibling(&a.file, ".motion.csv"));
    write_motion_csv(&out, &run).map_err(|e| e.to_string())?;
    let summary = motion::summarize(&rec, &run);
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?
        );
    } else {
        println!("{}", a.file.display());
        println!("{}", SummaryText(&summary));
        println!("wrote             {}", out.display());
    }
    if let Some(p) = &a.plot {
        plot_motion(p, &a.file, &run).map_err(|e| e.to_string())?;
        if !a.json {
            println!("plot              {}", p.display());
        }
    }
    Ok(())
}
