//! `vestib replay`: a recorded maneuver through the head-motion pipeline and the
//! canal simulator: what each cupula (and otoconium) did during it.

use super::simulate::report;
use super::{read_recording, CmdResult};
use std::path::{Path, PathBuf};
use vestib::output::plot::figure_title;
use vestib::recording::ReadOptions;
use vestib::replay::{replay, ReplaySettings};

/// What `vestib replay` was asked.
#[derive(Clone, Debug)]
pub struct ReplayCmd {
    /// The recording.
    pub file: PathBuf,
    /// How to read it.
    pub read: ReadOptions,
    /// Method, calibration and scene.
    pub settings: ReplaySettings,
    /// Output folder; default `<recording stem>-replay` in the current directory.
    pub out: Option<PathBuf>,
    /// Print the summary as JSON.
    pub json: bool,
}

/// Read, replay, report the head motion, write and report the canals.
pub fn run(a: &ReplayCmd) -> CmdResult {
    let rec = read_recording(&a.file, &a.read)?;
    let r = replay(&rec, &a.settings).map_err(|e| e.to_string())?;
    for w in &r.motion.warnings {
        eprintln!("warning: {w}");
    }
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| folder_for(&a.file, "-replay"));
    if !a.json {
        let hs = &r.head;
        println!(
            "{} -> head motion by {} ({} samples, {:.1} s)",
            a.file.display(),
            r.motion.method.name(),
            hs.samples,
            hs.duration_s
        );
        println!(
            "head: pitch {:.0} .. {:.0} deg, roll {:.0} .. {:.0} deg, peak {:.0} deg/s",
            hs.pitch_range_deg.0,
            hs.pitch_range_deg.1,
            hs.roll_range_deg.0,
            hs.roll_range_deg.1,
            hs.peak_angular_velocity_dps
        );
    }
    let what = match &a.settings.scene {
        Some(_) => format!("replayed in scene {}", r.canals.title),
        None => "replayed".to_string(),
    };
    report(&r.canals, &figure_title(&[&a.file], &what), &dir, a.json)
}

/// `<stem><suffix>` in the current directory: the default output folder of `input`.
pub fn folder_for(input: &Path, suffix: &str) -> PathBuf {
    let stem = input.file_stem().and_then(|s| s.to_str()).unwrap_or("run");
    PathBuf::from(format!("{stem}{suffix}"))
}
