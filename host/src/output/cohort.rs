//! A synthetic cohort on disk: `epochs/<id>.csv[.gz]` (ActiLife epoch CSV, as
//! ActiLife 6.10 wrote the thesis' files), `info.csv`, `dhi.csv` (pt5 answers) and
//! `truth.csv`.

use super::OutputError;
use crate::study::cohort::{Participant, TruthRow};
use crate::study::dhi::N_ITEMS;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes each participant's epochs as it comes and collects the tables.
pub struct CohortWriter {
    dir: PathBuf,
    epoch_s: u32,
    gzip: bool,
    info: String,
    dhi: String,
    truth: Vec<TruthRow>,
}

impl CohortWriter {
    /// A writer into `dir` (its `epochs/` folder is created).
    pub fn new(dir: &Path, epoch_s: u32, gzip: bool) -> Result<Self, OutputError> {
        let epochs = dir.join("epochs");
        std::fs::create_dir_all(&epochs).map_err(OutputError::write(&epochs))?;
        let mut dhi = String::from("id");
        for i in 1..=N_ITEMS {
            dhi.push_str(&format!(",dhi{i}"));
        }
        dhi.push('\n');
        Ok(Self {
            dir: dir.to_path_buf(),
            epoch_s,
            gzip,
            info: String::from("id,age_years,bmi_kg_m2,sport_impact,dizziness\n"),
            dhi,
            truth: Vec::new(),
        })
    }

    /// One participant: the epoch file now, the table rows for [`CohortWriter::finish`].
    pub fn add(&mut self, p: Participant) -> Result<(), OutputError> {
        let id = &p.truth.id;
        self.info.push_str(&format!(
            "{id},{},{:.1},{},{}\n",
            p.age_years, p.bmi_kg_m2, p.sport_impact, p.truth.dizziness
        ));
        if let Some(answers) = p.dhi_answers {
            self.dhi.push_str(id);
            for v in answers {
                self.dhi.push_str(&format!(",{v}"));
            }
            self.dhi.push('\n');
        }
        let name = if self.gzip {
            format!("{id}.csv.gz")
        } else {
            format!("{id}.csv")
        };
        let days = p.minutes.len() / 1440;
        let text = epoch_csv(&p.minutes, self.epoch_s, days);
        write_file(&self.dir.join("epochs").join(name), &text, self.gzip)?;
        self.truth.push(p.truth);
        Ok(())
    }

    /// Writes info.csv, dhi.csv and truth.csv; returns the truth rows.
    pub fn finish(self) -> Result<Vec<TruthRow>, OutputError> {
        write_file(&self.dir.join("info.csv"), &self.info, false)?;
        write_file(&self.dir.join("dhi.csv"), &self.dhi, false)?;
        let path = self.dir.join("truth.csv");
        super::epochs::write_rows_csv(&path, &self.truth)?;
        Ok(self.truth)
    }
}

/// ActiLife's epoch CSV export: the ten header lines, a column header, one row per
/// epoch. Axis 1 only (the vertical axis of a hip-worn GT1M; the cut points and
/// Troiano's non-wear use it alone). Each minute's count is split over its epochs in
/// equal shares, the remainder on the first epochs, so the minute sums back exactly.
fn epoch_csv(minutes: &[u32], epoch_s: u32, days: usize) -> String {
    let mut text = format!(
        "------------ Data File Created By ActiGraph GT1M ActiLife v6.10.2 Firmware v7.5.0 \
         date format M/d/yyyy Filter Normal -----------\r\n\
         Serial Number: VESTIBSYNTH\r\n\
         Start Time 00:00:00\r\n\
         Start Date 3/3/2014\r\n\
         Epoch Period (hh:mm:ss) 00:{:02}:{:02}\r\n\
         Download Time 00:00:00\r\n\
         Download Date 3/{}/2014\r\n\
         Current Memory Address: 0\r\n\
         Current Battery Voltage: 4.10     Mode = 0\r\n\
         --------------------------------------------------\r\n\
         Axis1\r\n",
        epoch_s / 60,
        epoch_s % 60,
        (3 + days).min(31)
    );
    let per_min = 60 / epoch_s;
    for &c in minutes {
        for k in 0..per_min {
            let share = c / per_min + u32::from(k < c % per_min);
            text.push_str(&format!("{share}\r\n"));
        }
    }
    text
}

fn write_file(path: &Path, text: &str, gzip: bool) -> Result<(), OutputError> {
    if !gzip {
        return std::fs::write(path, text).map_err(OutputError::write(path));
    }
    let file = std::fs::File::create(path).map_err(OutputError::write(path))?;
    let mut enc = flate2::write::GzEncoder::new(file, flate2::Compression::best());
    enc.write_all(text.as_bytes())
        .and_then(|_| enc.finish().map(|_| ()))
        .map_err(OutputError::write(path))
}
