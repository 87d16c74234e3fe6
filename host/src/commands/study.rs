//! `vestib study`: the thesis' PA/dizziness report from participants.csv, DHI answers
//! and participant information.

use super::CmdResult;
use std::path::PathBuf;
use vestib::output::study::write_report;
use vestib::study::report::{analyse, StudySettings};

/// What `vestib study` was asked.
#[derive(Clone, Debug)]
pub struct Study {
    /// The inputs and the analysis' options.
    pub settings: StudySettings,
    /// Output folder.
    pub out_dir: PathBuf,
}

/// Analyse, print what was noticed, write the report.
pub fn run(a: &Study) -> CmdResult {
    let report = analyse(&a.settings).map_err(|e| e.to_string())?;
    for w in &report.joined.dhi_warnings {
        eprintln!("warning: {}: {w}", a.settings.dhi.display());
    }
    for n in &report.joined.notes {
        eprintln!("note: {n}");
    }
    write_report(&a.out_dir, &report, &a.settings).map_err(|e| e.to_string())?;
    println!(
        "{} participants analysed ({} with dizziness), {} noted; wrote {}/report.md, report.json, analysis.csv, the tables as CSV and dhi_vs_pa.png",
        report.joined.rows.len(),
        report.sample.dizzy,
        report.joined.notes.len(),
        a.out_dir.display()
    );
    Ok(())
}
