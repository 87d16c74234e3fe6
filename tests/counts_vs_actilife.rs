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
