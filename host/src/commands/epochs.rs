//! `vestib epochs`: one epoch (or raw) file per participant -> days.csv and
//! participants.csv, optionally every minute and a figure per participant.

use super::{progress, CmdResult};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use vestib::output::epochs::{plot_week, write_minutes_csv, write_rows_csv, write_settings_json};
use vestib::study::epochs::{analyse_file, Day, FileResult, Participant, StudyParams};

/// What `vestib epochs` was asked.
#[derive(Clone, Debug)]
pub struct Epochs {
    /// One file per participant (the file stem names the participant).
    pub files: Vec<PathBuf>,
    /// Non-wear rule, cut points, validity and time zone.
    pub params: StudyParams,
    /// Also write every minute (`<participant>.minutes.csv`).
    pub per_epoch: bool,
    /// Also draw each participant's recording (`<participant>.png`).
    pub plot: bool,
    /// Output folder.
    pub out_dir: PathBuf,
}

/// Every file through the pipeline in parallel, then the two tables.
pub fn run(a: &Epochs) -> CmdResult {
    std::fs::create_dir_all(&a.out_dir).map_err(|e| format!("{}: {e}", a.out_dir.display()))?;
    let bar = progress(a.files.len(), "files");
    let results: Vec<Result<(Vec<Day>, Participant), String>> = a
        .files
        .par_iter()
        .map(|f| {
            let r = analyse_file(f, &a.params)
                .map_err(|e| e.to_string())
                .and_then(|r| write_per_file(a, f, r));
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    let (mut days, mut people, mut failed) = (Vec::new(), Vec::new(), 0);
    for r in results {
        match r {
            Ok((d, p)) => {
                days.extend(d);
                people.push(p);
            }
            Err(e) => {
                eprintln!("error: {e}");
                failed += 1;
            }
        }
    }
    write_rows_csv(&a.out_dir.join("days.csv"), &days).map_err(|e| e.to_string())?;
    write_rows_csv(&a.out_dir.join("participants.csv"), &people).map_err(|e| e.to_string())?;
    write_settings_json(&a.out_dir.join("settings.json"), &a.params).map_err(|e| e.to_string())?;
    report(a, &people, days.len(), failed);
    if failed > 0 && people.is_empty() {
        return Err("no file could be read".into());
    }
    Ok(())
}

/// The warnings, the per-participant files asked for; the rows to keep.
pub fn write_per_file(
    a: &Epochs,
    input: &Path,
    r: FileResult,
) -> Result<(Vec<Day>, Participant), String> {
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    let file = |ext: &str| a.out_dir.join(format!("{}.{ext}", r.name));
    if a.per_epoch {
        write_minutes_csv(&file("minutes.csv"), &r.minutes).map_err(|e| e.to_string())?;
    }
    if a.plot {
        plot_week(&file("png"), input, &r.minutes, a.params.cutpoints)
            .map_err(|e| e.to_string())?;
    }
    Ok((r.days, r.participant))
}

fn report(a: &Epochs, people: &[Participant], days: usize, failed: usize) {
    let p = &a.params;
    let mut t = vestib::output::text_table::TextTable::new(
        "Participants",
        &[
            "Participant",
            "Days",
            "Valid days",
            "Valid",
            "Why not",
            "MVPA min/day",
        ],
    );
    let mut sorted: Vec<&Participant> = people.iter().collect();
    sorted.sort_by(|x, y| x.participant.cmp(&y.participant));
    for q in sorted {
        let why = if q.valid {
            String::new()
        } else {
            format!(
                "{} of {} days have >= {} h of wear; needs {}",
                q.valid_days, q.days, p.min_wear_h, p.min_days
            )
        };
        t.row(vec![
            q.participant.clone(),
            q.days.to_string(),
            q.valid_days.to_string(),
            if q.valid { "yes" } else { "no" }.to_string(),
            why,
            format!("{:.1}", q.moderate_min_per_day + q.vigorous_min_per_day),
        ]);
    }
    print!("{}", t.render());
    let valid = people.iter().filter(|p| p.valid).count();
    println!(
        "{} participants ({} valid: >= {} days with >= {} h of wear, non-wear by {} on {}), {} days; {} files failed",
        people.len(),
        valid,
        p.min_days,
        p.min_wear_h,
        p.nonwear,
        p.nonwear_axis,
        days,
        failed
    );
    println!(
        "wrote {}/days.csv, participants.csv and settings.json",
        a.out_dir.display()
    );
}
