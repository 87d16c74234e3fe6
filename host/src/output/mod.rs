//! Rendering: everything vestib writes for people and for other tools (text tables as
//! SPSS lays them out, CSV, JSON, PNG/SVG plots, VTK files). The library modules
//! compute; these modules only format and write.

pub mod cohort;
pub mod convergence;
pub mod counts;
pub mod dhi;
pub mod epochs;
pub mod modal;
pub mod modal_plot;
pub mod motion;
pub mod plot;
pub mod progress;
pub mod sim;
pub mod sph;
pub mod stats;
pub mod study;
pub mod sweep;
pub mod text_table;
pub mod tone;
pub mod vtk;

use std::path::{Path, PathBuf};

/// Why an output could not be written: the file and what to do.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Creating or writing the file failed.
    #[error(
        "{}: cannot write the file: {source}\n  hint: check that the folder exists and \
         that you may write there",
        path.display()
    )]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// What vestib was about to write does not hold together (a bug: say how it came
    /// about).
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is inconsistent.
        message: String,
    },
    /// Drawing a figure failed, or its file name asks for a format vestib cannot draw.
    #[error("{}: {message}", path.display())]
    Plot {
        /// The figure's file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl OutputError {
    /// A write error of `path`.
    pub fn write(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
        move |source| OutputError::Write {
            path: path.to_path_buf(),
            source,
        }
    }
}
