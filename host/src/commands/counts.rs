//! `vestib counts`: a raw recording -> ActiGraph activity counts per epoch, as CSV.

use super::CmdResult;
use std::path::{Path, PathBuf};
use vestib::output;
use vestib::study::counts::{self, CountsRun, CountsSettings};

/// What `vestib counts` was asked.
#[derive(Clone, Debug)]
pub struct Counts {
    /// The raw recording.
    pub file: PathBuf,
    /// Epoch length, axis order, reading options.
    pub settings: CountsSettings,
    /// Output CSV; default `<FILE stem>.counts<N>s.csv` next to the input.
    pub out: Option<PathBuf>,
    /// Print a JSON summary.
    pub json: bool,
}

/// Reads, counts, writes the CSV, reports.
pub fn run(a: &Counts) -> CmdResult {
    let run = counts::count_file(&a.file, &a.settings).map_err(|e| e.to_string())?;
    for w in &run.info.warnings {
        eprintln!("warning: {w}");
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| default_out(&a.file, a.settings.epoch_s));
    output::counts::write_counts_csv(&out, &run).map_err(|e| e.to_string())?;
    report(&run, &out, a.json);
    Ok(())
}

fn default_out(file: &Path, epoch_s: u16) -> PathBuf {
    let stem = file
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("counts");
    file.with_file_name(format!("{stem}.counts{epoch_s}s.csv"))
}

fn report(run: &CountsRun, out: &Path, json: bool) {
    let raw = &run.info;
    if json {
        let j = serde_json::json!({
            "file": run.path.display().to_string(),
            "sample_rate_hz": raw.rate_hz,
            "epoch_s": run.epoch_s,
            "epochs": run.epochs.len(),
            "axes": raw.axis_names,
            "timezone": raw.timezone,
            "filled_samples": run.filled_samples(),
            "totals": run.totals(),
            "out": out.display().to_string(),
        });
        println!("{j}");
        return;
    }
    println!(
        "{}: {} samples at {} Hz -> {} epochs of {} s (axis1..3 = {}), total counts {:?}{}",
        run.path.display(),
        run.samples,
        raw.rate_hz,
        run.epochs.len(),
        run.epoch_s,
        raw.axis_names.join(","),
        run.totals(),
        raw.timezone
            .as_ref()
            .map(|z| format!(", device time zone {z}"))
            .unwrap_or_default()
    );
    println!("wrote {}", out.display());
}
