//! ActiLife epoch CSV export.
//!
//! Ten header lines (line 1 `------------ Data File Created By ActiGraph ... date
//! format M/d/yyyy ... -----------`, then `Serial Number:`, `Start Time`, `Start
//! Date`, `Epoch Period (hh:mm:ss)`, `Download Time`, `Download Date`, `Current
//! Memory Address:`, `Current Battery Voltage: ... Mode = N`, and a dashes line), an
//! optional column-header line (`Date,Time,Axis1,Axis2,Axis3,Steps,Lux,...`), then
//! one row per epoch. With a column header, columns are found by name. Without one,
//! rows may start with Date, Time; the count columns are Axis1, Axis2, Axis3 and,
//! for modes 61 and 12 as listed by other readers, Steps comes fourth in mode 61.

use super::actilife_header::{
    at, bad, parse_hms, read_header, rows_reader, split_preamble, table_error, Header,
};
use super::{DeviceFileError, EpochRecording};
use crate::table;
use std::path::Path;

/// Reads an ActiLife epoch CSV file into an [`EpochRecording`] (no time zone: the
/// export does not state one). Header key/value lines go to `settings`.
pub fn read_epoch_csv(path: &Path) -> Result<EpochRecording, DeviceFileError> {
    let bytes = std::fs::read(path).map_err(|e| {
        DeviceFileError::new(path, "cannot read the file")
            .caused_by(e)
            .hint("check the path and that the file is readable")
    })?;
    read_epoch_csv_text(path, &String::from_utf8_lossy(&bytes))
}

/// [`read_epoch_csv`] on text already read (e.g. decompressed); `path` names it in
/// errors. The ten header lines, then the rows through the one table reader.
pub fn read_epoch_csv_text(path: &Path, text: &str) -> Result<EpochRecording, DeviceFileError> {
    let text = text.trim_start_matches('\u{feff}');
    let (preamble, body_offset) = split_preamble(path, text, "epoch")?;
    let mut rec = EpochRecording::default();
    let header = read_header(path, &preamble)?;
    epoch_settings(path, &header, &mut rec)?;
    let mut reader = rows_reader(path, &text[body_offset..])?;
    let layout = match &mut reader {
        Some(r) => column_layout(path, r, header.mode, &mut rec)?,
        None => Layout::default(),
    };
    if let Some(r) = &mut reader {
        read_rows(path, r, &layout, &header, &mut rec)?;
    }
    finish(&mut rec, &layout, header.start_s);
    Ok(rec)
}

/// The header's serial, settings and epoch length into `rec`; an epoch export needs
/// an epoch period above 0.
fn epoch_settings(
    path: &Path,
    header: &Header,
    rec: &mut EpochRecording,
) -> Result<(), DeviceFileError> {
    rec.serial = header.serial.clone();
    rec.settings = header.settings.clone();
    match header.epoch {
        Some((s, _)) if s > 0 => rec.epoch_s = s,
        Some((_, line)) if header.rate_hz.is_some() => {
            return Err(DeviceFileError::new(
                path,
                "Epoch Period 00:00:00 and a sample rate on line 1: this is ActiLife's RAW CSV export (acceleration samples), not epoch counts",
            )
            .at(at(line))
            .hint(format!(
                "count it first: vestib counts {} --epoch-s 60 --out counts.csv, then vestib epochs counts.csv",
                path.display()
            )))
        }
        Some((_, line)) => {
            let v = rec
                .settings
                .iter()
                .find(|(k, _)| k == "Epoch Period (hh:mm:ss)")
                .map_or("", |(_, v)| v.as_str());
            return Err(bad(path, line, "Epoch Period", v, "hh:mm:ss > 0"));
        }
        None => {
            return Err(
                DeviceFileError::new(path, "no 'Epoch Period (hh:mm:ss)' header line")
                    .at(at(5))
                    .hint(
                        "the epoch length is needed to place epochs in time; re-export from ActiLife",
                    ),
            )
        }
    }
    Ok(())
}

/// Where the date, time, counts and steps are: by name after a column-header line,
/// else by position (Date, Time when the first field looks like a date; Steps fourth
/// in mode 61, as other readers list it).
fn column_layout(
    path: &Path,
    reader: &table::Reader,
    mode: Option<u32>,
    rec: &mut EpochRecording,
) -> Result<Layout, DeviceFileError> {
    let names: Vec<String> = reader
        .headers()
        .iter()
        .map(|h| h.to_ascii_lowercase())
        .collect();
    if names.first().is_some_and(|n| n != "1") {
        let find = |name: &str| names.iter().position(|c| c == name);
        let axis1 = find("axis1").ok_or_else(|| {
            DeviceFileError::new(
                path,
                format!("column header has no Axis1 (columns: {})", names.join(", ")),
            )
            .at(at(reader.header_line()))
        })?;
        return Ok(Layout {
            date_time: find("date").zip(find("time")),
            axes: [Some(axis1), find("axis2"), find("axis3")],
            steps: find("steps"),
        });
    }
    let ncols = names.len();
    let dated = reader
        .first_cell()
        .is_some_and(|f| f.contains('/') || f.contains('.') || f.contains('-'));
    let o = if dated { 2 } else { 0 };
    let three = ncols >= o + 3;
    let steps = (mode == Some(61) && ncols >= o + 4).then_some(o + 3);
    rec.warnings.push(format!(
        "no column-header line; read columns as {}Axis1{}{} (mode {})",
        if dated { "Date, Time, " } else { "" },
        if three { ", Axis2, Axis3" } else { "" },
        if steps.is_some() { ", Steps" } else { "" },
        mode.map_or("unknown".to_owned(), |m| m.to_string())
    ));
    Ok(Layout {
        date_time: dated.then_some((0, 1)),
        axes: [Some(o), three.then_some(o + 1), three.then_some(o + 2)],
        steps,
    })
}

/// Every row's counts, steps and time into `rec`.
fn read_rows(
    path: &Path,
    reader: &mut table::Reader,
    layout: &Layout,
    header: &Header,
    rec: &mut EpochRecording,
) -> Result<(), DeviceFileError> {
    let mut steps = Vec::new();
    while let Some((line_no, fields)) = reader.next_row().map_err(|e| table_error(path, e))? {
        let cell = |col: usize| fields.get(col).unwrap_or("");
        let count = |col: usize, name: &str| -> Result<u32, DeviceFileError> {
            let f = cell(col);
            f.parse::<f64>()
                .ok()
                .filter(|v| *v >= 0.0 && v.fract() == 0.0 && *v <= u32::MAX as f64)
                .map(|v| v as u32)
                .ok_or_else(|| {
                    DeviceFileError::new(
                        path,
                        format!(
                            "{name} '{f}' in column {}: expected a whole number of counts >= 0",
                            col + 1
                        ),
                    )
                    .at(at(line_no))
                })
        };
        let [a1, a2, a3] = layout.axes;
        rec.axis1.push(count(a1.unwrap_or(0), "Axis1")?);
        rec.axis2
            .push(a2.map(|c| count(c, "Axis2")).transpose()?.unwrap_or(0));
        rec.axis3
            .push(a3.map(|c| count(c, "Axis3")).transpose()?.unwrap_or(0));
        if let Some(c) = layout.steps {
            steps.push(count(c, "Steps")?);
        }
        let t = match layout.date_time {
            Some((dc, tc)) => {
                let (d, tm) = (cell(dc), cell(tc));
                let day = header
                    .order
                    .parse(d)
                    .ok_or_else(|| bad(path, line_no, "Date", d, &header.date_format))?;
                let s = parse_hms(tm).ok_or_else(|| bad(path, line_no, "Time", tm, "HH:MM:SS"))?;
                day as f64 * 86_400.0 + s as f64
            }
            None => match header.start_s {
                Some(s) => s + rec.timestamps_unix_s.len() as f64 * rec.epoch_s as f64,
                None => {
                    return Err(DeviceFileError::new(
                        path,
                        "rows have no Date/Time and the header has no Start Date/Start Time",
                    )
                    .at(at(line_no))
                    .hint("re-export with timestamps or with the full header"))
                }
            },
        };
        rec.timestamps_unix_s.push(t);
    }
    rec.steps = layout.steps.map(|_| steps);
    Ok(())
}

/// The start, and warnings about missing axes and irregular epochs.
fn finish(rec: &mut EpochRecording, layout: &Layout, header_start: Option<f64>) {
    if layout.axes[1].is_none() {
        rec.warnings
            .push("only Axis1 is present; Axis2 and Axis3 are set to 0".into());
    }
    rec.start_unix_s = header_start
        .or_else(|| rec.timestamps_unix_s.first().copied())
        .unwrap_or(0.0);
    let step = rec.epoch_s as f64;
    let t = &rec.timestamps_unix_s;
    let odd = (1..t.len()).filter(|&i| t[i] - t[i - 1] != step).count();
    if odd > 0 {
        rec.warnings.push(format!(
            "{odd} epochs are not {} s after the one before",
            rec.epoch_s
        ));
    }
    if let (Some(h), Some(first)) = (header_start, t.first()) {
        if h != *first {
            rec.warnings.push(format!(
                "first row is at {first}, header Start Date/Time says {h}"
            ));
        }
    }
}

#[derive(Default)]
struct Layout {
    /// Date and Time column indices.
    date_time: Option<(usize, usize)>,
    /// Axis1, Axis2, Axis3 column indices.
    axes: [Option<usize>; 3],
    steps: Option<usize>,
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "------------ Data File Created By ActiGraph GT3X+ ActiLife v6.13.4 Firmware v1.7.2 date format M/d/yyyy Filter Normal -----------\r\n\
Serial Number: TAS1H52220588\r\n\
Start Time 08:34:00\r\n\
Start Date 6/13/2023\r\n\
Epoch Period (hh:mm:ss) 00:00:05\r\n\
Download Time 08:39:41\r\n\
Download Date 6/13/2023\r\n\
Current Memory Address: 0\r\n\
Current Battery Voltage: 4.19     Mode = 61\r\n\
--------------------------------------------------\r\n";

    fn write(dir: &Path, name: &str, body: &str) -> std::path::PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, format!("{HEADER}{body}")).unwrap();
        p
    }

    #[test]
    fn reads_a_file_with_column_header() {
        let dir = tempfile::tempdir().unwrap();
        let p = write(
            dir.path(),
            "h.csv",
            "Date,Time,Axis1,Axis2,Axis3,Steps,Lux,Inclinometer Off,Inclinometer Standing,Inclinometer Sitting,Inclinometer Lying,Vector Magnitude\r\n\
6/13/2023,08:34:00,171,92,261,1,0,0,5,0,0,325.28\r\n\
6/13/2023,08:34:05,253,46,389,2,0,0,5,0,0,466.29\r\n",
        );
        let rec = read_epoch_csv(&p).unwrap();
        assert!(rec.warnings.is_empty(), "{:?}", rec.warnings);
        assert_eq!(rec.epoch_s, 5);
        assert_eq!(rec.serial.as_deref(), Some("TAS1H52220588"));
        // Same start as example5sec.agd's startdatetime.
        assert_eq!(rec.start_unix_s, 1_686_645_240.0);
        assert_eq!(
            rec.timestamps_unix_s,
            vec![1_686_645_240.0, 1_686_645_245.0]
        );
        assert_eq!(rec.axis1, vec![171, 253]);
        assert_eq!(rec.axis2, vec![92, 46]);
        assert_eq!(rec.axis3, vec![261, 389]);
        assert_eq!(rec.steps, Some(vec![1, 2]));
        assert!(rec.settings.contains(&("Mode".to_owned(), "61".to_owned())));
        assert!(rec
            .settings
            .contains(&("Epoch Period (hh:mm:ss)".to_owned(), "00:00:05".to_owned())));
    }

    #[test]
    fn reads_a_headerless_day_first_file() {
        let dir = tempfile::tempdir().unwrap();
        let body = "171,92,261,1,0,0,5,0,0\r\n253,46,389,2,0,0,5,0,0\r\n";
        let p = dir.path().join("n.csv");
        std::fs::write(
            &p,
            format!(
                "{}{body}",
                HEADER
                    .replace("M/d/yyyy", "dd/MM/yyyy")
                    .replace("Start Date 6/13/2023", "Start Date 13/06/2023")
            ),
        )
        .unwrap();
        let rec = read_epoch_csv(&p).unwrap();
        assert_eq!(rec.start_unix_s, 1_686_645_240.0);
        assert_eq!(rec.timestamps_unix_s[1], 1_686_645_245.0);
        assert_eq!(rec.axis3, vec![261, 389]);
        assert_eq!(rec.steps, Some(vec![1, 2]));
        assert_eq!(rec.warnings.len(), 1, "{:?}", rec.warnings);
        assert!(rec.warnings[0].contains("no column-header line"));
    }

    #[test]
    fn bad_rows_name_line_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let p = write(
            dir.path(),
            "b.csv",
            "Date,Time,Axis1,Axis2,Axis3\r\n6/13/2023,08:34:00,171,x,261\r\n",
        );
        let e = read_epoch_csv(&p).unwrap_err();
        assert!(
            e.to_string()
                .contains("b.csv, line 12: Axis2 'x' in column 4"),
            "{e}"
        );

        let other = dir.path().join("o.csv");
        std::fs::write(&other, "t,x,y,z\n0,1,2,3\n").unwrap();
        let e = read_epoch_csv(&other).unwrap_err();
        assert!(
            e.to_string()
                .contains("o.csv, line 1: expected ActiLife's 10 header lines"),
            "{e}"
        );
        assert!(e.hint.is_some());
    }
    /// Issue 18: `Epoch Period 000020000000:01:00` wrapped `h * 3600` in u32 (a panic
    /// in debug builds); a huge year reached the date arithmetic. Both are errors
    /// naming the line now.
    #[test]
    fn huge_epoch_period_and_year_are_errors_naming_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let body = "Date,Time,Axis1\r\n6/13/2023,08:34:00,1\r\n";
        for (from, to, want) in [
            (
                "00:00:05",
                "000020000000:01:00",
                "line 5: Epoch Period '000020000000:01:00'",
            ),
            ("00:00:05", "4294967295:00:00", "line 5: Epoch Period"),
            ("00:00:05", "02:00:00", "at most 01:00:00"),
            (
                "Start Date 6/13/2023",
                "Start Date 6/13/99999999",
                "line 4: Start Date",
            ),
            (
                "Start Date 6/13/2023",
                "Start Date 6/13/2200",
                "line 4: Start Date",
            ),
            (
                "Start Time 08:34:00",
                "Start Time 4294967295:00:00",
                "line 3: Start Time",
            ),
        ] {
            let p = dir.path().join("e.csv");
            std::fs::write(&p, format!("{}{body}", HEADER.replace(from, to))).unwrap();
            let e = read_epoch_csv(&p).unwrap_err().to_string();
            assert!(e.contains("e.csv") && e.contains(want), "{to}: {e}");
        }
        let p = write(
            dir.path(),
            "y.csv",
            "Date,Time,Axis1\r\n6/13/300000,08:34:00,1\r\n",
        );
        let e = read_epoch_csv(&p).unwrap_err().to_string();
        assert!(e.contains("line 12: Date '6/13/300000'"), "{e}");
    }

    /// Odd inputs (fuzz-style) never panic: every one is a result, good or an error.
    #[test]
    fn odd_inputs_never_panic() {
        let path = Path::new("odd.csv");
        let odd_values = [
            "",
            " ",
            ":",
            "::",
            ":::",
            "1:",
            ":1",
            "\u{0663}\u{0663}:\u{0663}\u{0663}",
            "\u{ff11}:00:00",
            "99999999999999999999999:00:00",
            "-1:00:00",
            "+1:00:00",
            "00:60:00",
            "1.5:00",
            "é",
            "00:00:0é",
            "\u{feff}",
            "\0",
            "/",
            "//",
            "1/1/",
            "13/13/13",
            "0/0/0",
            "2/30/2023",
            "1/1/-5",
            "\u{0663}/\u{0663}/2023",
        ];
        let mut cases: Vec<String> = vec![
            String::new(),
            "\n".repeat(20),
            ",".repeat(20),
            format!("{HEADER}"),
            format!("{HEADER}\r\n\r\n,\r\n;\r\n"),
            format!("{HEADER},,,\r\n,,,\r\n"),
            format!("{HEADER}Date,Time,Axis1\r\n"),
            format!("{HEADER}Date,Time,Axis1\r\n,,\r\n"),
            format!("{HEADER}\u{e9}\u{e9}\u{e9}\r\n\u{e9},\u{e9}\r\n"),
            format!("{HEADER}Axis1\r\n99999999999999999999999999\r\n1e400\r\nNaN\r\n-0\r\n"),
            HEADER.replace("date format M/d/yyyy", "date format"),
            HEADER.replace("date format M/d/yyyy", "date format \u{e9}"),
            HEADER.replace("Mode = 61", "Mode = 99999999999999999999"),
            HEADER.replace("GT3X+", "at \u{e9} Hz"),
        ];
        for v in odd_values {
            for key in ["Start Time 08:34:00", "Start Date 6/13/2023", "00:00:05"] {
                let to = match key {
                    "00:00:05" => v.to_owned(),
                    k => format!("{} {v}", &k[..10]),
                };
                cases.push(format!("{}Axis1\r\n1\r\n", HEADER.replace(key, &to)));
            }
            cases.push(format!("{HEADER}Date,Time,Axis1\r\n{v},{v},{v}\r\n"));
            cases.push(format!("{HEADER}{v}\r\n{v}\r\n"));
        }
        for text in &cases {
            let _ = read_epoch_csv_text(path, text);
            let _ = read_epoch_csv_text(path, &text.replace("\r\n", "\n"));
            // Cut at every char boundary of the header's end: truncated files too.
            for (i, _) in text.char_indices().filter(|(i, _)| i % 37 == 0) {
                let _ = read_epoch_csv_text(path, &text[..i]);
            }
        }
    }
}
