//! `vestib stream --canals-out FILE.csv`: the live canals written as they are stepped,
//! one row per sample, in `canals.csv`'s layout and sign convention
//! (`crate::output::sim::write_canals_row`), so a streamed and a replayed recording
//! can be compared column by column.

use super::live::{CanalStep, LiveHead};
use super::SerialError;
use crate::output::sim::{write_canals_header, write_canals_row};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The open `--canals-out` file.
pub struct CanalsOut {
    path: PathBuf,
    w: BufWriter<File>,
    header: bool,
    /// Rows written.
    pub rows: u64,
}

impl CanalsOut {
    /// Creates (truncates) the file.
    pub fn create(path: &Path) -> Result<Self, SerialError> {
        let f = File::create(path).map_err(|source| SerialError::CanalsWrite {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Self {
            path: path.to_path_buf(),
            w: BufWriter::new(f),
            header: false,
            rows: 0,
        })
    }

    /// One row for a step of `head`'s canals (the header before the first).
    pub fn push(&mut self, head: &LiveHead, step: CanalStep) -> Result<(), SerialError> {
        let readings = head.canals();
        let apex = head.apex_per_volume_m_per_m3().unwrap_or(0.0);
        let wrote = (|| {
            if !self.header {
                write_canals_header(&mut self.w, readings.iter().map(|r| r.canal))?;
                self.header = true;
            }
            write_canals_row(
                &mut self.w,
                step.t_s,
                step.head_speed_dps,
                readings.iter().map(|r| (r.excitation_m3, r.equivalent_dps)),
                apex,
            )
        })();
        self.rows += 1;
        wrote.map_err(|source| self.error(source))
    }

    /// Writes out what is buffered.
    pub fn flush(&mut self) -> Result<(), SerialError> {
        let r = self.w.flush();
        r.map_err(|source| self.error(source))
    }

    fn error(&self, source: std::io::Error) -> SerialError {
        SerialError::CanalsWrite {
            path: self.path.clone(),
            source,
        }
    }
}
