//! ActiGraph counts from the raw GT3X recording equal ActiLife's own 5 s counts of the
//! same recording (the AGD file it exported), every epoch and axis; and the `vestib
//! counts` command writes them.

use crate::util::{run_vestib, shared_data};
use vestib::recording::ReadOptions;
use vestib::study::counts::{counts, read_raw};
use vestib::study::devices::read_agd;

#[test]
fn gt3x_counts_equal_actilife_agd_exactly() {
    let test = "gt3x_counts_equal_actilife_agd_exactly";
    let (Some(gt3x), Some(agd)) = (
        shared_data("actigraph/example.gt3x", test),
        shared_data("actigraph/example5sec.agd", test),
    ) else {
        return;
    };
    let raw = read_raw(&gt3x, None, &ReadOptions::default()).unwrap();
    assert_eq!(raw.axis_names, ["y", "x", "z"]);
    let ours = counts(&raw, 5).unwrap();
    let actilife = read_agd(&agd).unwrap();
    assert_eq!(actilife.epoch_s, 5);
    assert_eq!(ours.len(), actilife.axis1.len());
    let mut equal = 0;
    for (i, c) in ours.iter().enumerate() {
        let a = [actilife.axis1[i], actilife.axis2[i], actilife.axis3[i]];
        assert_eq!(*c, a, "epoch {i}");
        equal += 1;
    }
    println!(
        "{equal} of {} five-second epochs equal ActiLife's on all three axes",
        ours.len()
    );
    // The epochs start where ActiLife's do.
    assert_eq!(raw.start_s, actilife.start_unix_s);
}

#[test]
fn counts_command_writes_the_csv() {
    let Some(gt3x) = shared_data("actigraph/example.gt3x", "counts_command_writes_the_csv") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c.csv");
    let o = run_vestib(
        dir.path(),
        &[
            "counts",
            gt3x.to_str().unwrap(),
            "--epoch-s",
            "5",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["epochs"], 36);
    assert_eq!(j["totals"], serde_json::json!([6513, 10420, 9018]));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("timestamp,axis1,axis2,axis3,vm,filled_samples")
    );
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("2023-06-13 08:34:00,171,92,261,"),
        "{text}"
    );
    // A bad epoch length is a clear error.
    let o = run_vestib(
        dir.path(),
        &["counts", gt3x.to_str().unwrap(), "--epoch-s", "0"],
    );
    assert!(!o.status.success());
}

/// `raw` written as ActiLife's RAW CSV export (the ten header lines, then
/// `Timestamp,Accelerometer X,Accelerometer Y,Accelerometer Z` rows, or the three
/// accelerometer columns alone; `host/src/study/devices/actilife_raw.rs` cites the
/// layout): values exactly as decoded, or rounded to `decimals` as ActiLife prints
/// them; dates in `date_format` (`M/d/yyyy` or `dd/MM/yyyy`).
fn write_raw_csv(
    path: &std::path::Path,
    raw: &vestib::study::devices::RawRecording,
    timestamps: bool,
    decimals: Option<usize>,
    date_format: &str,
) {
    use std::fmt::Write;
    let date = |t: f64| {
        let c = vestib::clock::format_clock(t); // YYYY-MM-DD HH:MM:SS
        let (y, m, d) = (&c[0..4], c[5..7].trim_start_matches('0'), &c[8..10]);
        let day = if date_format == "M/d/yyyy" {
            format!("{m}/{}/{y}", d.trim_start_matches('0'))
        } else {
            format!("{d}/{:0>2}/{y}", m)
        };
        (day, c[11..].to_string())
    };
    let (start_date, start_time) = date(raw.start_unix_s);
    let mut s = String::new();
    write!(
        s,
        "------------ Data File Created By ActiGraph GT3X+ ActiLife v6.13.4 Firmware v1.7.2 date format {date_format} at {} Hz  Filter Normal -----------\r\n\
Serial Number: {}\r\nStart Time {start_time}\r\nStart Date {start_date}\r\nEpoch Period (hh:mm:ss) 00:00:00\r\n\
Download Time 08:39:41\r\nDownload Date {start_date}\r\nCurrent Memory Address: 0\r\n\
Current Battery Voltage: 4.19     Mode = 12\r\n--------------------------------------------------\r\n",
        raw.sample_rate_hz,
        raw.serial.as_deref().unwrap_or("TAS1H52220588"),
    )
    .unwrap();
    s += if timestamps {
        "Timestamp,Accelerometer X,Accelerometer Y,Accelerometer Z\r\n"
    } else {
        "Accelerometer X,Accelerometer Y,Accelerometer Z\r\n"
    };
    let value = |v: f32| match decimals {
        Some(d) => format!("{:.*}", d, f64::from(v)),
        None => format!("{}", f64::from(v)),
    };
    for (i, a) in raw.acc_g.iter().enumerate() {
        if timestamps {
            let t = raw.start_unix_s + i as f64 / raw.sample_rate_hz;
            let (d, hms) = date(t.floor());
            let ms = ((t - t.floor()) * 1000.0).round() as u32;
            write!(s, "{d} {hms}.{ms:03},").unwrap();
        }
        writeln!(s, "{},{},{}\r", value(a[0]), value(a[1]), value(a[2])).unwrap();
    }
    std::fs::write(path, s).unwrap();
}

/// The data rows of a `vestib counts` CSV without its filled-samples column.
fn count_rows(path: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(head, _)| head).to_string())
        .collect()
}

#[test]
fn raw_csv_export_counts_equal_the_gt3x_it_came_from() {
    let test = "raw_csv_export_counts_equal_the_gt3x_it_came_from";
    let Some(gt3x) = shared_data("actigraph/example.gt3x", test) else {
        return;
    };
    let raw = vestib::study::devices::read_gt3x(&gt3x).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let count = |input: &std::path::Path, out: &str| {
        let out = dir.path().join(out);
        let o = run_vestib(
            dir.path(),
            &[
                "counts",
                input.to_str().unwrap(),
                "--epoch-s",
                "5",
                "--out",
                out.to_str().unwrap(),
            ],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        count_rows(&out)
    };
    let from_gt3x = count(&gt3x, "gt3x.csv");
    assert_eq!(from_gt3x.len(), 37, "header + 36 epochs");
    for (timestamps, date_format) in [(true, "M/d/yyyy"), (false, "dd/MM/yyyy")] {
        let csv = dir.path().join(format!("raw-{timestamps}.csv"));
        write_raw_csv(&csv, &raw, timestamps, None, date_format);
        // Same counts, same Axis1 = Y mapping, same epoch timestamps (2023-06-13 08:34:00 on).
        assert_eq!(count(&csv, &format!("csv-{timestamps}.csv")), from_gt3x);
    }
    // Printed with 3 decimals, as ActiLife writes its RAW CSV, the counts are
    // agcounts' on that CSV (tests/peer/agcounts_fixtures.py; its X, Y, Z columns are
    // ActiLife's Axis2, Axis1, Axis3).
    let fixture: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(
            crate::util::workspace_root()
                .join("tests/fixtures/agcounts/example_rawcsv_3dp_5s.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let csv3 = dir.path().join("raw-3dp.csv");
    write_raw_csv(&csv3, &raw, true, Some(3), "M/d/yyyy");
    let rows = count(&csv3, "csv-3dp.csv");
    let expected = fixture["agcounts_xyz"].as_array().unwrap();
    assert_eq!(rows.len(), expected.len() + 1);
    for (row, xyz) in rows[1..].iter().zip(expected) {
        let c: Vec<u64> = row
            .split(',')
            .skip(1)
            .take(3)
            .map(|v| v.parse().unwrap())
            .collect();
        let xyz: Vec<u64> = xyz
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        assert_eq!(c, [xyz[1], xyz[0], xyz[2]], "{row}");
    }
    assert!(
        fixture["epochs_differing_from_full_precision"]
            .as_u64()
            .unwrap()
            > 0
    );
    // `vestib epochs` counts a RAW export (and the .gt3x) itself, as `vestib counts
    // FILE` then `vestib epochs` of its output do: the same days and participants.
    let tables = |input: &std::path::Path, tag: &str| {
        let sub = dir.path().join(tag);
        std::fs::create_dir_all(&sub).unwrap();
        let ext = input.extension().unwrap().to_str().unwrap();
        let named = sub.join(format!("P01.{ext}"));
        std::fs::copy(input, &named).unwrap();
        let out = sub.join("out");
        let o = run_vestib(
            &sub,
            &[
                "epochs",
                named.to_str().unwrap(),
                "--min-wear-h",
                "0",
                "--min-days",
                "1",
                "--out-dir",
                out.to_str().unwrap(),
            ],
        );
        assert!(
            o.status.success(),
            "{tag}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let settings = std::fs::read_to_string(out.join("settings.json")).unwrap();
        assert!(settings.contains("\"raw_files_counted_as\""), "{settings}");
        ["days.csv", "participants.csv"].map(|f| {
            std::fs::read_to_string(out.join(f))
                .unwrap()
                .replace(named.to_str().unwrap(), "P01")
        })
    };
    let counted = dir.path().join("counted60.csv");
    let o = run_vestib(
        dir.path(),
        &[
            "counts",
            gt3x.to_str().unwrap(),
            "--out",
            counted.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let two_step = tables(&counted, "two-step");
    assert!(two_step[0].lines().count() >= 2, "{}", two_step[0]);
    assert_eq!(tables(&gt3x, "gt3x"), two_step);
    let full = dir.path().join("raw-true.csv");
    assert_eq!(tables(&full, "rawcsv"), two_step);
    // An epoch export given to `vestib counts` names the command that reads it.
    let Some(agd) = shared_data("actigraph/example5sec.agd", test) else {
        return;
    };
    let epochs = vestib::study::devices::read_agd(&agd).unwrap();
    let mut text = String::from(
        "------------ Data File Created By ActiGraph GT3X+ ActiLife v6.13.4 Firmware v1.7.2 date format M/d/yyyy Filter Normal -----------\r\n\
Serial Number: TAS1H52220588\r\nStart Time 08:34:00\r\nStart Date 6/13/2023\r\nEpoch Period (hh:mm:ss) 00:00:05\r\n\
Download Time 08:39:41\r\nDownload Date 6/13/2023\r\nCurrent Memory Address: 0\r\n\
Current Battery Voltage: 4.19     Mode = 12\r\n--------------------------------------------------\r\n",
    );
    for i in 0..epochs.axis1.len() {
        text += &format!(
            "{},{},{}\r\n",
            epochs.axis1[i], epochs.axis2[i], epochs.axis3[i]
        );
    }
    let ep = dir.path().join("epochs.csv");
    std::fs::write(&ep, text).unwrap();
    let o = run_vestib(dir.path(), &["counts", ep.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("epoch export") && e.contains("vestib epochs"),
        "{e}"
    );
}

/// A file given to the wrong command says what it is and which command reads it.
#[test]
fn activity_files_given_to_the_wrong_command_name_the_right_one() {
    let test = "activity_files_given_to_the_wrong_command_name_the_right_one";
    let (Some(gt3x), Some(agd)) = (
        shared_data("actigraph/example.gt3x", test),
        shared_data("actigraph/example5sec.agd", test),
    ) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for (cmd, file, what, right) in [
        ("motion", &gt3x, ".gt3x", "vestib counts"),
        ("replay", &gt3x, ".gt3x", "vestib counts"),
        ("motion", &agd, ".agd", "vestib epochs"),
        ("counts", &agd, "epoch", "vestib epochs"),
    ] {
        let o = run_vestib(dir.path(), &[cmd, file.to_str().unwrap()]);
        assert!(!o.status.success(), "{cmd} {file:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(what) && e.contains(right), "{cmd}: {e}");
        assert!(!e.contains("UTF-8"), "{cmd}: {e}");
    }
}
