//! Epochs: 5 s counts aggregated to 60 s equal agcounts' own 60 s counts of the same
//! raw signal, at every rate; and `vestib epochs` end to end on ActiLife's AGD file and
//! on `vestib counts` output.

use crate::util::{run_vestib, shared_data, workspace_root};
use vestib_firmware::epochs::{Epoch, EpochAggregator};

#[test]
fn five_second_epochs_aggregate_to_agcounts_sixty_second_counts() {
    let text =
        std::fs::read_to_string(workspace_root().join("tests/fixtures/agcounts/counts.json"))
            .unwrap();
    let j: serde_json::Value = serde_json::from_str(&text).unwrap();
    let counts = |v: &serde_json::Value| -> Vec<[u32; 3]> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|e| core::array::from_fn(|k| e[k].as_u64().unwrap() as u32))
            .collect()
    };
    let mut checked = 0;
    for (rate, r) in j["rates"].as_object().unwrap() {
        let five = counts(&r["epochs"]["5"]);
        let sixty = counts(&r["epochs"]["60"]);
        let mut agg = EpochAggregator::new(5, 60).unwrap();
        let ours: Vec<[u32; 3]> = five
            .iter()
            .filter_map(|c| {
                agg.push(Epoch {
                    counts: *c,
                    ..Default::default()
                })
            })
            .map(|m| m.epoch.counts)
            .collect();
        assert_eq!(ours, sixty, "{rate} Hz");
        // ActiLife keeps the incomplete last minute; agcounts drops it.
        assert_eq!(agg.finish().unwrap().inputs as usize, five.len() % 12);
        checked += 1;
    }
    assert_eq!(checked, 12);
}

#[test]
fn epochs_command_on_actilife_agd_and_on_vestib_counts() {
    let Some(agd) = shared_data("actigraph/example5sec.agd", "epochs_command") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let o = run_vestib(
        dir.path(),
        &[
            "epochs",
            agd.to_str().unwrap(),
            "--out-dir",
            "out",
            "--per-epoch",
            "--plot",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let days = std::fs::read_to_string(dir.path().join("out/days.csv")).unwrap();
    let mut lines = days.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("participant,date,minutes,wear_minutes,valid"));
    // 36 five-second epochs: 3 minutes on 2023-06-13, all worn, none valid (< 8 h).
    let row = lines.next().unwrap();
    assert!(row.starts_with("example5sec,2023-06-13,3,3,false"), "{row}");
    let minutes = std::fs::read_to_string(dir.path().join("out/example5sec.minutes.csv")).unwrap();
    // Minute 1 = epochs 1-12 summed: axis 1 is the sum of ActiLife's first twelve.
    let first: Vec<&str> = minutes.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(first[0], "2023-06-13 08:34:00");
    let agd_rec = vestib::study::devices::read_agd(&agd).unwrap();
    let s: u32 = agd_rec.axis1[..12].iter().sum();
    assert_eq!(first[2].parse::<u32>().unwrap(), s);
    assert!(dir.path().join("out/example5sec.png").exists());
    let people = std::fs::read_to_string(dir.path().join("out/participants.csv")).unwrap();
    assert!(
        people.lines().nth(1).unwrap().starts_with("example5sec,"),
        "{people}"
    );
    // A bad time zone is a clear error.
    let o = run_vestib(
        dir.path(),
        &[
            "epochs",
            agd.to_str().unwrap(),
            "--timezone",
            "Mars/Olympus",
        ],
    );
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("IANA"));
}

/// Non-wear on axis 1 by default (as ActiLife's Troiano and "Choi Default"), on the
/// vector magnitude with `--nonwear-axis vm`; the choice is written to settings.json.
#[test]
fn nonwear_reads_axis1_by_default_and_the_vector_magnitude_when_asked() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // One day of 60 s epochs: 120 minutes with axis 1 at zero but axes 2 and 3 moving
    // (a hip device on its side), the rest light activity on every axis.
    let mut text = String::from("timestamp,axis1,axis2,axis3,vm,filled_samples\n");
    for i in 0..1440 {
        let (h, m) = (i / 60, i % 60);
        let (a1, a2) = if (600..720).contains(&i) {
            (0, 300)
        } else {
            (400, 300)
        };
        let vm = ((a1 * a1 + a2 * a2 + 200 * 200) as f64).sqrt();
        text += &format!("2024-03-04 {h:02}:{m:02}:00,{a1},{a2},200,{vm:.2},0\n");
    }
    let f = d.join("P1.csv");
    std::fs::write(&f, text).unwrap();
    let wear = |args: &[&str], out: &str| {
        let mut all = vec![
            "epochs",
            f.to_str().unwrap(),
            "--out-dir",
            out,
            "--min-days",
            "1",
        ];
        all.extend_from_slice(args);
        let o = run_vestib(d, &all);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let days = std::fs::read_to_string(d.join(out).join("days.csv")).unwrap();
        let header: Vec<&str> = days.lines().next().unwrap().split(',').collect();
        let col = header.iter().position(|c| *c == "wear_minutes").unwrap();
        let row: Vec<&str> = days.lines().nth(1).unwrap().split(',').collect();
        let settings: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(d.join(out).join("settings.json")).unwrap(),
        )
        .unwrap();
        (
            row[col].parse::<usize>().unwrap(),
            settings,
            String::from_utf8_lossy(&o.stdout).into_owned(),
        )
    };
    for rule in ["troiano", "choi"] {
        let (w, s, stdout) = wear(&["--nonwear", rule], &format!("{rule}-axis1"));
        assert_eq!(w, 1440 - 120, "{rule} on axis 1 finds the 120 zero minutes");
        assert_eq!(
            (s["nonwear_rule"].as_str(), s["nonwear_axis"].as_str()),
            (Some(rule), Some("axis1"))
        );
        assert!(
            stdout.contains(&format!("non-wear by {rule} on axis1")),
            "{stdout}"
        );
        let (w, s, _) = wear(
            &["--nonwear", rule, "--nonwear-axis", "vm"],
            &format!("{rule}-vm"),
        );
        assert_eq!(
            w, 1440,
            "{rule} on the vector magnitude sees the other axes move"
        );
        assert_eq!(s["nonwear_axis"], "vm");
    }
}

/// ISO 8601 times (`2024-03-04T10:00:00Z`, with or without a zone) read as the
/// `YYYY-MM-DD HH:MM:SS` ones do: the same days, minute for minute.
#[test]
fn iso_8601_timestamps_read_as_the_plain_ones() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let rows = |iso: bool| {
        let mut text = String::from("timestamp,axis1,axis2,axis3,vm,filled_samples\n");
        for i in 0..2 * 1440 {
            let (day, h, m) = (4 + i / 1440, (i % 1440) / 60, i % 60);
            let c = if (8 * 60..20 * 60).contains(&(i % 1440)) {
                800
            } else {
                0
            };
            let t = if iso {
                format!(
                    "2024-03-{day:02}T{h:02}:{m:02}:00{}",
                    if i % 2 == 0 { "Z" } else { "" }
                )
            } else {
                format!("2024-03-{day:02} {h:02}:{m:02}:00")
            };
            text += &format!("{t},{c},{c},{c},{:.2},0\n", (3.0 * (c * c) as f64).sqrt());
        }
        text
    };
    let mut days = Vec::new();
    for iso in [false, true] {
        let sub = d.join(format!("iso-{iso}"));
        std::fs::create_dir_all(&sub).unwrap();
        let f = sub.join("P1.csv");
        std::fs::write(&f, rows(iso)).unwrap();
        let out = sub.join("out");
        let o = run_vestib(
            d,
            &[
                "epochs",
                f.to_str().unwrap(),
                "--out-dir",
                out.to_str().unwrap(),
                "--min-days",
                "1",
            ],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        days.push(std::fs::read_to_string(out.join("days.csv")).unwrap());
    }
    assert_eq!(days[0], days[1]);
    assert_eq!(days[0].lines().count(), 3, "{}", days[0]);
    // The per-participant table says why a participant is not valid.
    let f = d.join("iso-true/P1.csv");
    let o = run_vestib(
        d,
        &[
            "epochs",
            f.to_str().unwrap(),
            "--out-dir",
            "o3",
            "--min-days",
            "3",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("Participants") && out.contains("2 of 2 days have >= 8 h of wear; needs 3"),
        "{out}"
    );
}
