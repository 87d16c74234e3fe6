//! One module per subcommand. Each reads as named stages: validated settings (from
//! `crate::cli`) -> one library call -> outputs (`vestib::output`) and a report on
//! stdout; a failure is a message for the user.

pub mod batch;
pub mod calibrate;
pub mod convergence;
pub mod counts;
pub mod dhi;
pub mod emulate;
pub mod epochs;
pub mod motion;
pub mod ports;
pub mod replay;
pub mod simulate;
pub mod stats;
pub mod stream;
pub mod study;
pub mod sweep;
pub mod synth;
pub mod tone;

use std::path::{Path, PathBuf};
use vestib::recording::{self, ReadOptions, Recording};

/// A failed command: the message is printed as is.
pub type CmdResult = Result<(), String>;

/// A progress bar over `len` items called `what` (`files`, `steps`), drawn on stderr
/// when there are at least two; hidden otherwise.
pub fn progress(len: usize, what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{bar:40}} {{pos}}/{{len}} {what} {{msg}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    if len < 2 {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    bar
}

/// Reads a recording with at least one sample and prints what the reader got past.
pub fn read_recording(path: &Path, opts: &ReadOptions) -> Result<Recording, String> {
    let rec = recording::read_samples(path, opts).map_err(|e| e.to_string())?;
    for w in rec.warnings() {
        eprintln!("warning: {w}");
    }
    Ok(rec)
}

/// `input` with its extension replaced by `suffix` (`walk.csv` -> `walk.motion.csv`).
pub fn sibling(input: &Path, suffix: &str) -> PathBuf {
    let stem = input
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("recording");
    input.with_file_name(format!("{stem}{suffix}"))
}
