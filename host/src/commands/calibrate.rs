//! `vestib calibrate`: per-axis offset and sensitivity from a six-position recording.

use super::{read_recording, CmdResult};
use std::path::PathBuf;
use vestib::motion::calibration::{six_position, SixPositionSettings};
use vestib::recording::ReadOptions;
use vestib_firmware::frame::AXIS_NAMES;

/// What `vestib calibrate` was asked.
#[derive(Clone, Debug)]
pub struct Calibrate {
    /// The recording of the six still postures.
    pub file: PathBuf,
    /// How to read it.
    pub read: ReadOptions,
    /// Stillness blocks and the unit.
    pub settings: SixPositionSettings,
    /// Print JSON instead of text.
    pub json: bool,
}

/// Read, solve, print the flags to use.
pub fn run(a: &Calibrate) -> CmdResult {
    let rec = read_recording(&a.file, &a.read)?;
    let cal = six_position(&rec, &a.settings).map_err(|e| e.to_string())?;
    for w in &cal.warnings {
        eprintln!("warning: {w}");
    }
    let (offsets, sens): (Vec<f32>, Vec<f32>) =
        cal.axes.iter().map(|c| (c.offset, c.sensitivity)).unzip();
    if a.json {
        let j = serde_json::json!({
            "acc_offset": offsets,
            "acc_sensitivity": sens,
            "unit": format!("{:?}", cal.unit),
            "rejected_segments": cal.rejected_segments,
        });
        println!("{j}");
        return Ok(());
    }
    println!("{}: six postures found", a.file.display());
    for (name, c) in AXIS_NAMES.iter().zip(&cal.axes) {
        println!(
            "  {name}: offset {:.6}  sensitivity {:.6} per g",
            c.offset, c.sensitivity
        );
    }
    let list = |v: &[f32]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(",")
    };
    println!(
        "use with: --acc-offset {} --acc-sensitivity {}",
        list(&offsets),
        list(&sens)
    );
    Ok(())
}
