//! ActiGraph counts: the firmware's streaming [`ActivityCounter`] against ActiGraph's
//! own open-sourced implementation (PyPI `agcounts` 0.2.6, Neishabouri et al. 2022),
//! which reproduces ActiLife.
//!
//! The fixtures come from `tests/peer/agcounts_fixtures.py`: for each of the 12
//! supported rates (30-100 Hz in tens, and 32/64/128/256 Hz, whose resampler is a
//! different one) a synthetic 150 s three-axis signal (sinusoids 0.3-5 Hz up to ~2 g,
//! an 8-14 Hz burst, still periods, a spike) stored as integers of 1e-4 g, and
//! agcounts' counts for 1, 5, 10 and 60 s epochs. Both sides read `int / 10000.0`, so
//! they see the same doubles. The counts must be equal, every epoch and every axis,
//! including which incomplete last epoch is dropped; also for the signal cut to exactly
//! 150 s, and for a 40 g step at the end of a 32-256 Hz recording, which exposes how
//! the power-of-two resampler ends.

use std::path::PathBuf;
use vestib_firmware::activity::{ActivityCounter, CountsParams};

fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/agcounts")
}

fn read_raw(rate: u16) -> Vec<[f64; 3]> {
    let path = fixtures().join(format!("raw_{rate}hz.csv"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .enumerate()
        .map(|(i, line)| {
            let mut v = [0.0; 3];
            for (a, field) in line.split(',').enumerate() {
                let units: i64 = field
                    .parse()
                    .unwrap_or_else(|e| panic!("{} line {}: {e}", path.display(), i + 1));
                v[a] = units as f64 / 10000.0;
            }
            v
        })
        .collect()
}

fn rust_counts(rate: u16, epoch_s: u16, raw: &[[f64; 3]]) -> Vec<[u32; 3]> {
    let mut c = ActivityCounter::new(CountsParams {
        sample_rate_hz: rate,
        epoch_s,
    })
    .unwrap();
    let mut out = Vec::new();
    for (i, s) in raw.iter().enumerate() {
        if let Some(e) = c.push(*s) {
            assert_eq!(
                e.index as usize,
                out.len(),
                "{rate} Hz, epoch {epoch_s} s, sample {i}"
            );
            out.push(e.counts);
        }
    }
    out.extend(c.finish().map(|e| e.counts));
    // The batched path gives the same counts, fed in uneven slices (chunk and epoch
    // boundaries fall anywhere), also mixed with single pushes.
    let mut sliced = Vec::new();
    let mut rest = raw;
    let mut k = 0usize;
    while !rest.is_empty() {
        let len = (37 + 101 * k % 1013).min(rest.len());
        let (head, tail) = rest.split_at(len);
        if k % 3 == 2 {
            for s in head {
                sliced.extend(c.push(*s).map(|e| e.counts));
            }
        } else {
            c.push_slice(head, |e| sliced.push(e.counts));
        }
        rest = tail;
        k += 1;
    }
    sliced.extend(c.finish().map(|e| e.counts));
    assert_eq!(
        sliced, out,
        "{rate} Hz, epoch {epoch_s} s: push_slice vs push"
    );
    out
}

fn counts_json() -> serde_json::Value {
    let path = fixtures().join("counts.json");
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

fn expected(json: &serde_json::Value, rate: u16, epoch_s: u16) -> Vec<[u32; 3]> {
    json["rates"][rate.to_string()]["epochs"][epoch_s.to_string()]
        .as_array()
        .unwrap_or_else(|| panic!("no fixture for {rate} Hz, {epoch_s} s"))
        .iter()
        .map(|row| {
            let r = row.as_array().unwrap();
            [0, 1, 2].map(|a| r[a].as_u64().unwrap() as u32)
        })
        .collect()
}

fn check_rate(rate: u16) {
    let json = counts_json();
    let raw = read_raw(rate);
    assert_eq!(
        raw.len() as u64,
        json["rates"][rate.to_string()]["samples"].as_u64().unwrap(),
        "{rate} Hz raw length"
    );
    for epoch_s in [1u16, 5, 10, 60] {
        let want = expected(&json, rate, epoch_s);
        let got = rust_counts(rate, epoch_s, &raw);
        // What `vestib counts` computes (batched, flushed at the end): the same.
        let host = vestib::study::counts::counts(
            &vestib::study::counts::RawForCounts {
                rate_hz: rate as f64,
                start_s: 0.0,
                samples_g: raw.clone(),
                axis_names: ["x", "y", "z"].map(String::from),
                timezone: None,
                filled: vec![false; raw.len()],
                warnings: Vec::new(),
            },
            epoch_s,
        )
        .unwrap();
        assert_eq!(host, want, "{rate} Hz, {epoch_s} s: vestib counts");
        assert_eq!(
            got.len(),
            want.len(),
            "{rate} Hz, {epoch_s} s epochs: number of epochs"
        );
        let diffs: Vec<(usize, [u32; 3], [u32; 3])> = got
            .iter()
            .zip(&want)
            .enumerate()
            .filter(|(_, (g, w))| g != w)
            .map(|(i, (g, w))| (i, *g, *w))
            .collect();
        assert!(
            diffs.is_empty(),
            "{rate} Hz, {epoch_s} s: {} of {} epochs differ (index, rust, agcounts): {:?}",
            diffs.len(),
            want.len(),
            &diffs[..diffs.len().min(5)]
        );
    }
    // Exactly 150 s: the last 1 s epoch is complete and, at 32-256 Hz, ends with the
    // FIR tail and agcounts' zeroed last 30 Hz sample.
    let entry = &json["rates"][rate.to_string()];
    let n = entry["exact_length_samples"].as_u64().unwrap() as usize;
    let want = rows(&entry["exact_length_epochs_1s"]);
    assert_eq!(
        rust_counts(rate, 1, &raw[..n]),
        want,
        "{rate} Hz, first {n} samples, 1 s"
    );
}

fn rows(v: &serde_json::Value) -> Vec<[u32; 3]> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|row| {
            let r = row.as_array().unwrap();
            [0, 1, 2].map(|a| r[a].as_u64().unwrap() as u32)
        })
        .collect()
}

/// A 40 g step in the last second makes the end of the power-of-two path (the centred
/// FIR's zero padding, the zeroed last 30 Hz sample) visible in the last epoch.
#[test]
fn pow2_end_of_recording_matches_agcounts() {
    let json = counts_json();
    for case in json["pow2_end_step"].as_array().unwrap() {
        let rate = case["rate"].as_u64().unwrap() as u16;
        let n = case["samples"].as_u64().unwrap() as usize;
        let at = case["step_at"].as_u64().unwrap() as usize;
        let step = [0, 1, 2].map(|a| case["step_g"][a].as_f64().unwrap());
        let raw: Vec<[f64; 3]> = (0..n)
            .map(|i| if i >= at { step } else { [0.0; 3] })
            .collect();
        assert_eq!(
            rust_counts(rate, 1, &raw),
            rows(&case["epochs_1s"]),
            "{rate} Hz"
        );
    }
}

/// `finish` resets the counter: a second recording through the same counter gives the
/// same counts as a fresh one.
#[test]
fn counter_is_reusable_after_finish() {
    for rate in [50u16, 64] {
        let raw = read_raw(rate);
        let mut c = ActivityCounter::new(CountsParams {
            sample_rate_hz: rate,
            epoch_s: 10,
        })
        .unwrap();
        let mut runs = [Vec::new(), Vec::new()];
        for run in &mut runs {
            for s in &raw {
                run.extend(c.push(*s).map(|e| e.counts));
            }
            run.extend(c.finish().map(|e| e.counts));
        }
        assert_eq!(runs[0], runs[1], "{rate} Hz");
        assert_eq!(runs[0], expected(&counts_json(), rate, 10), "{rate} Hz");
    }
}

macro_rules! rate_tests {
    ($($name:ident: $rate:expr,)*) => {$(
        #[test]
        fn $name() {
            check_rate($rate);
        }
    )*};
}

rate_tests! {
    counts_equal_agcounts_at_30hz: 30,
    counts_equal_agcounts_at_40hz: 40,
    counts_equal_agcounts_at_50hz: 50,
    counts_equal_agcounts_at_60hz: 60,
    counts_equal_agcounts_at_70hz: 70,
    counts_equal_agcounts_at_80hz: 80,
    counts_equal_agcounts_at_90hz: 90,
    counts_equal_agcounts_at_100hz: 100,
    counts_equal_agcounts_at_32hz: 32,
    counts_equal_agcounts_at_64hz: 64,
    counts_equal_agcounts_at_128hz: 128,
    counts_equal_agcounts_at_256hz: 256,
}

/// agcounts' 5 s counts of `example.gt3x` agree with ActiLife's `example5sec.agd`
/// (checked by the fixture script, recorded in the fixture); the firmware's side of that
/// comparison needs the gt3x reader and is done where the file is read.
#[test]
fn gt3x_fixture_records_agcounts_equal_to_actilife() {
    let path = fixtures().join("example_gt3x_5s.json");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(v["agcounts_equals_actilife"], serde_json::Value::Bool(true));
    assert_eq!(v["agcounts_xyz"].as_array().unwrap().len(), 36);
}
