//! Activity counts as CSV: `timestamp, axis1, axis2, axis3, vm, filled_samples`, one
//! row per epoch (the layout `vestib epochs` reads back, `study::devices::counts_csv`).

use super::OutputError;
use crate::clock::format_clock;
use crate::study::counts::CountsRun;
use std::io::Write;
use std::path::Path;

/// Writes the epochs of `run` to `path`.
pub fn write_counts_csv(path: &Path, run: &CountsRun) -> Result<(), OutputError> {
    let file = std::fs::File::create(path).map_err(OutputError::write(path))?;
    write_counts(std::io::BufWriter::new(file), run).map_err(OutputError::write(path))
}

/// [`write_counts_csv`] to any writer.
fn write_counts<W: Write>(mut w: W, run: &CountsRun) -> std::io::Result<()> {
    writeln!(w, "timestamp,axis1,axis2,axis3,vm,filled_samples")?;
    for (i, c) in run.epochs.iter().enumerate() {
        let vm = vestib_firmware::activity::vector_magnitude(*c);
        writeln!(
            w,
            "{},{},{},{},{vm:.3},{}",
            format_clock(run.epoch_start_s(i)),
            c[0],
            c[1],
            c[2],
            run.filled_in_epoch(i)
        )?;
    }
    w.flush()
}
