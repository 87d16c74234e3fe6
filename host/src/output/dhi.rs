//! DHI scores as CSV: one row per participant, the [`SCORE_COLUMNS`].

use super::OutputError;
use crate::study::dhi::{DhiScore, SCORE_COLUMNS};
use std::io::Write;
use std::path::Path;

/// Writes `scores` as CSV with the [`SCORE_COLUMNS`]; missing values are empty cells.
pub fn write_scores_csv(path: &Path, scores: &[DhiScore]) -> Result<(), OutputError> {
    let file = std::fs::File::create(path).map_err(OutputError::write(path))?;
    write_scores(std::io::BufWriter::new(file), scores).map_err(OutputError::write(path))
}

/// [`write_scores_csv`] to any writer.
fn write_scores<W: Write>(writer: W, scores: &[DhiScore]) -> std::io::Result<()> {
    let mut w = csv::Writer::from_writer(writer);
    w.write_record(SCORE_COLUMNS)?;
    let opt = |v: Option<u32>| v.map(|v| v.to_string()).unwrap_or_default();
    for s in scores {
        w.write_record([
            s.id.clone(),
            opt(s.total),
            opt(s.physical),
            opt(s.functional),
            opt(s.emotional),
            s.severity.clone().unwrap_or_default(),
            s.answered.to_string(),
            s.missing_reason.clone().unwrap_or_default(),
        ])?;
    }
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::dhi::{score_answers, Scale, SeverityBands, N_ITEMS};

    #[test]
    fn scores_csv_and_write_errors() {
        let dir = tempfile::tempdir().unwrap();
        let b = SeverityBands::thesis();
        let points: [Option<u8>; N_ITEMS] = std::array::from_fn(|i| Some((i % 5) as u8));
        let mut missing = points;
        missing[0] = None;
        let scores = [
            score_answers("P1", &points, Scale::Pt5, &b),
            score_answers("P2", &missing, Scale::Pt5, &b),
        ];
        let out = dir.path().join("scores.csv");
        write_scores_csv(&out, &scores).unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some("id,total,physical,functional,emotional,severity,answered,missing_reason")
        );
        assert_eq!(lines.next(), Some("P1,50,12,17,21,moderate,25,"));
        assert_eq!(lines.next(), Some("P2,,,,,,24,item 1 has no answer"));
        let e = write_scores_csv(&dir.path().join("no/such/dir.csv"), &scores)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cannot write the file"), "{e}");
    }
}
