//! vestib's own counts CSV, as `vestib counts` writes it: a header
//! `timestamp,axis1,axis2,axis3,vm[,filled_samples]`, then one row per epoch with the
//! device-clock time `YYYY-MM-DD HH:MM:SS` and whole counts.

use super::{DeviceFileError, EpochRecording, Location};
use crate::clock::parse_clock;
use crate::table::{self, Options, TableError};
use std::path::Path;

/// The header's first four names, by which the file is recognised.
pub const COUNTS_CSV_HEADER: &str = "timestamp,axis1,axis2,axis3";

/// Whether `text` starts like a counts CSV.
pub fn is_counts_csv(text: &str) -> bool {
    text.trim_start_matches('\u{feff}')
        .starts_with(COUNTS_CSV_HEADER)
}

/// Reads a counts CSV's text; `path` names it in messages.
pub fn read_counts_csv_text(path: &Path, text: &str) -> Result<EpochRecording, DeviceFileError> {
    let text = text.trim_start_matches('\u{feff}');
    let table_err =
        |e: TableError| DeviceFileError::new(path, "cannot read the counts").caused_by(e);
    let mut reader = table::Reader::new(path, text, 1, Options::default()).map_err(table_err)?;
    let column = |name: &str| reader.headers().iter().position(|h| h == name);
    let cols = [
        column("timestamp"),
        column("axis1"),
        column("axis2"),
        column("axis3"),
    ];
    let filled_col = column("filled_samples");
    let [Some(tc), Some(c1), Some(c2), Some(c3)] = cols else {
        return Err(DeviceFileError::new(
            path,
            format!("expected the header {COUNTS_CSV_HEADER}[,vm[,filled_samples]]"),
        )
        .at(Location::Line {
            entry: None,
            line: reader.header_line(),
        }));
    };
    let mut rec = EpochRecording::default();
    let mut filled = Vec::new();
    while let Some((line, row)) = reader.next_row().map_err(table_err)? {
        let bad = |what: String| {
            DeviceFileError::new(path, what).at(Location::Line { entry: None, line })
        };
        let t = parse_clock(&row[tc]).ok_or_else(|| {
            bad(format!(
                "`{}` is not a YYYY-MM-DD HH:MM:SS (or ISO 8601) time",
                &row[tc]
            ))
        })?;
        let count = |k: usize| {
            row[k]
                .parse::<u32>()
                .map_err(|_| bad(format!("column {}: `{}` is not a count", k + 1, &row[k])))
        };
        rec.timestamps_unix_s.push(t);
        rec.axis1.push(count(c1)?);
        rec.axis2.push(count(c2)?);
        rec.axis3.push(count(c3)?);
        if let Some(k) = filled_col {
            filled.push(count(k)?);
        }
    }
    let ts = &rec.timestamps_unix_s;
    if ts.len() < 2 {
        return Err(DeviceFileError::new(
            path,
            "needs at least two epochs to know their length",
        ));
    }
    let epoch = (ts[1] - ts[0]).round();
    if epoch < 1.0 {
        return Err(DeviceFileError::new(
            path,
            "epochs are not increasing in time",
        ));
    }
    rec.epoch_s = epoch as u32;
    rec.start_unix_s = ts[0];
    rec.filled_samples = filled_col.map(|_| filled);
    Ok(rec)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_csv_round_trip_and_errors() {
        let p = Path::new("c.csv");
        let text = "timestamp,axis1,axis2,axis3,vm,filled_samples\n\
                    2023-06-13 08:34:00,10,20,30,37.417,0\n\
                    2023-06-13 08:35:00,0,0,0,0.000,1800\n";
        assert!(is_counts_csv(text));
        let rec = read_counts_csv_text(p, text).unwrap();
        assert_eq!(rec.epoch_s, 60);
        assert_eq!(rec.start_unix_s, 1_686_645_240.0);
        assert_eq!(
            (rec.axis1.clone(), rec.axis3.clone()),
            (vec![10, 0], vec![30, 0])
        );
        assert_eq!(rec.filled_samples, Some(vec![0, 1800]));
        let e = read_counts_csv_text(p, &text.replace(",20,", ",x,"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("c.csv, line 2: column 3: `x` is not a count"),
            "{e}"
        );
        let e = read_counts_csv_text(p, &text.replace("08:35:00", "8h35"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 3: `2023-06-13 8h35` is not a YYYY-MM-DD"),
            "{e}"
        );
    }
}
