//! Epoch files -> minutes -> wear -> per-day and per-participant physical-activity
//! summaries, as in the thesis' study (Contribution VI) and NHANES.
//!
//! [`analyse_file`] is the pipeline of one participant's file: read the epochs (AGD,
//! ActiLife epoch CSV or `vestib counts` output; a raw `.gt3x` or `.cwa` is counted
//! first, in 60 s epochs, by [`crate::study::counts`]),
//! aggregate them to 60 s ([`EpochAggregator`]: sums, the incomplete last minute kept),
//! mark non-wear (Troiano/NCI on axis 1 or Choi on the vector magnitude), classify
//! each worn minute with the cut points, find MVPA bouts, and split the minutes into
//! local days. Time: ActiGraph devices keep a local clock that does not follow daylight
//! saving; with `--timezone ZONE` (IANA, e.g. Europe/Lisbon) the start is placed in
//! that zone and every minute's local date follows it, so the days around a change are
//! 23 h and 25 h long. Without it, days are split at the device clock's midnight.

use crate::clock::naive_of;
use crate::recording::ReadOptions;
use crate::study::counts::{self, CountsError, CountsSettings};
use crate::study::devices::{self, DeviceFileError, EpochRecording};
use chrono::{NaiveDate, TimeZone};
use std::path::{Path, PathBuf};
use vestib_firmware::epochs::{
    AggregateError, BoutParams, Choi2011, ChoiParams, CutPoints, Epoch, EpochAggregator, Intensity,
    MvpaBouts, NonWearDetector, Segment, Troiano2008, TroianoParams,
};

/// Which non-wear rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NonWearRule {
    /// Troiano et al. 2008 / NCI: >= 60 min of zeros, 2 min spikes <= 100.
    Troiano,
    /// Choi et al. 2011: >= 90 min of zeros, 2 min spikes with 30 min zero windows.
    Choi,
}

crate::named!(NonWearRule, "non-wear rule", { Troiano => "troiano", Choi => "choi" });

/// Which counts a non-wear rule looks at.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NonWearAxis {
    /// Axis 1 (ActiLife's default for both Troiano and "Choi Default").
    #[default]
    Axis1,
    /// The vector magnitude of the three axes (ActiLife's Choi "use vector magnitude").
    Vm,
}

crate::named!(NonWearAxis, "non-wear axis", { Axis1 => "axis1", Vm => "vm" });

/// Settings of the study pipeline.
#[derive(Clone, Debug)]
pub struct StudyParams {
    /// The non-wear rule.
    pub nonwear: NonWearRule,
    /// The counts the rule looks at (axis 1 by default, as ActiLife).
    pub nonwear_axis: NonWearAxis,
    pub cutpoints: CutPoints,
    /// A day is valid with at least this many hours of wear. Thesis 8, NHANES 10.
    pub min_wear_h: f64,
    /// A participant is valid with at least this many valid days. Thesis 5, NHANES 4.
    pub min_days: usize,
    /// IANA time zone for splitting days, if known.
    pub timezone: Option<chrono_tz::Tz>,
    /// Treat minutes with reader-filled (idle-sleep) samples as non-wear.
    pub filled_as_nonwear: bool,
}

/// One minute after aggregation and classification.
#[derive(Clone, Copy, Debug)]
pub struct Minute {
    /// Device-clock seconds since 1970 at the minute's start.
    pub clock_s: f64,
    pub local_date: NaiveDate,
    pub counts: [u32; 3],
    pub steps: u32,
    pub wear: bool,
    pub intensity: Intensity,
    pub in_bout: bool,
    /// Epochs of the minute present (fewer in a partial last minute).
    pub epochs: u32,
    /// Raw samples of the minute that were filled in, not recorded.
    pub filled_samples: u32,
}

/// A participant-day.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Day {
    pub participant: String,
    pub date: String,
    /// Minutes of data that day (1440, or 1380 / 1500 across a DST change).
    pub minutes: usize,
    pub wear_minutes: usize,
    pub valid: bool,
    pub sedentary_min: usize,
    pub light_min: usize,
    pub moderate_min: usize,
    pub vigorous_min: usize,
    pub mvpa_bout_min: usize,
    /// Mean axis-1 counts per worn minute.
    pub counts_per_min: f64,
}

/// A participant over all days.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Participant {
    pub participant: String,
    pub file: String,
    pub days: usize,
    pub valid_days: usize,
    pub valid: bool,
    pub sedentary_min_per_day: f64,
    pub light_min_per_day: f64,
    pub moderate_min_per_day: f64,
    pub vigorous_min_per_day: f64,
    pub mvpa_bout_min_per_day: f64,
    pub counts_per_min: f64,
    pub timezone: String,
}

/// The local date of a device-clock time: with a zone, the device's start is read as
/// that zone's local time and later instants follow the zone's offset changes.
fn local_dates(clock_s: &[f64], tz: Option<chrono_tz::Tz>) -> Vec<NaiveDate> {
    let naive = naive_of;
    match (tz, clock_s.first()) {
        (Some(tz), Some(&t0)) => {
            let start_local = naive(t0);
            let start_utc = tz
                .from_local_datetime(&start_local)
                .earliest()
                .map(|d| d.naive_utc())
                .unwrap_or(start_local);
            clock_s
                .iter()
                .map(|&t| {
                    let utc = start_utc
                        + chrono::Duration::milliseconds(((t - t0) * 1000.0).round() as i64);
                    tz.from_utc_datetime(&utc).date_naive()
                })
                .collect()
        }
        _ => clock_s.iter().map(|&t| naive(t).date()).collect(),
    }
}

/// Minutes of a recording with wear, intensity and bouts.
pub fn minutes(rec: &EpochRecording, p: &StudyParams) -> Result<Vec<Minute>, AggregateError> {
    let mut agg = EpochAggregator::new(rec.epoch_s, 60)?;
    let mut mins: Vec<(f64, vestib_firmware::epochs::Aggregated)> = Vec::new();
    let mut start = None;
    for i in 0..rec.axis1.len() {
        let e = Epoch {
            counts: [rec.axis1[i], rec.axis2[i], rec.axis3[i]],
            steps: rec.steps.as_ref().map_or(0, |s| s[i]),
            filled_samples: rec.filled_samples.as_ref().map_or(0, |f| f[i]),
        };
        let t = rec.timestamps_unix_s[i];
        start.get_or_insert(t);
        if let Some(m) = agg.push(e) {
            mins.push((start.take().unwrap_or(t), m));
        }
    }
    if let Some(m) = agg.finish() {
        mins.push((start.unwrap_or(0.0), m));
    }
    // Non-wear on the rule's signal.
    let signal: Vec<u32> = mins
        .iter()
        .map(|(_, m)| match p.nonwear_axis {
            NonWearAxis::Axis1 => m.epoch.counts[0],
            NonWearAxis::Vm => m.epoch.vector_magnitude().round() as u32,
        })
        .collect();
    let mut detector: Box<dyn NonWearDetector> = match p.nonwear {
        NonWearRule::Troiano => Box::new(Troiano2008::new(TroianoParams::default())),
        NonWearRule::Choi => Box::new(Choi2011::new(ChoiParams::default())),
    };
    let mut nonwear = vec![false; mins.len()];
    let mark = |s: Segment, v: &mut Vec<bool>| {
        for k in s.start..s.start + s.len {
            v[k as usize] = s.flag;
        }
    };
    let mut segs = Vec::new();
    for &c in &signal {
        detector.push(c, &mut |s| segs.push(s));
    }
    detector.finish(&mut |s| segs.push(s));
    for s in segs {
        mark(s, &mut nonwear);
    }
    // Minutes the device did not record (idle sleep filled in by the reader) are
    // non-wear when asked.
    if p.filled_as_nonwear {
        for (nw, (_, m)) in nonwear.iter_mut().zip(&mins) {
            if m.epoch.filled_samples > 0 {
                *nw = true;
            }
        }
    }
    let mut bouts = MvpaBouts::new(BoutParams {
        threshold: p.cutpoints.moderate_min,
        ..Default::default()
    });
    let mut in_bout = vec![false; mins.len()];
    let mut bsegs = Vec::new();
    for ((_, m), nw) in mins.iter().zip(&nonwear) {
        bouts.push(if *nw { 0 } else { m.epoch.counts[0] }, &mut |s| {
            bsegs.push(s)
        });
    }
    bouts.finish(&mut |s| bsegs.push(s));
    for s in bsegs {
        mark(s, &mut in_bout);
    }
    let clocks: Vec<f64> = mins.iter().map(|(t, _)| *t).collect();
    let dates = local_dates(&clocks, p.timezone);
    Ok(mins
        .iter()
        .enumerate()
        .map(|(i, (t, m))| Minute {
            clock_s: *t,
            local_date: dates[i],
            counts: m.epoch.counts,
            steps: m.epoch.steps,
            wear: !nonwear[i],
            intensity: p.cutpoints.classify(m.epoch.counts[0]),
            in_bout: in_bout[i],
            epochs: m.inputs,
            filled_samples: m.epoch.filled_samples,
        })
        .collect())
}

/// Per-day rows and the participant row of one file.
pub fn summarize(
    participant: &str,
    file: &Path,
    mins: &[Minute],
    p: &StudyParams,
) -> (Vec<Day>, Participant) {
    let mut days: Vec<Day> = Vec::new();
    for m in mins {
        let date = m.local_date.to_string();
        if days.last().is_none_or(|d| d.date != date) {
            days.push(Day {
                participant: participant.to_string(),
                date,
                minutes: 0,
                wear_minutes: 0,
                valid: false,
                sedentary_min: 0,
                light_min: 0,
                moderate_min: 0,
                vigorous_min: 0,
                mvpa_bout_min: 0,
                counts_per_min: 0.0,
            });
        }
        let d = days.last_mut().expect("pushed above");
        d.minutes += 1;
        if m.wear {
            d.wear_minutes += 1;
            d.counts_per_min += m.counts[0] as f64;
            match m.intensity {
                Intensity::Sedentary => d.sedentary_min += 1,
                Intensity::Light => d.light_min += 1,
                Intensity::Moderate => d.moderate_min += 1,
                Intensity::Vigorous => d.vigorous_min += 1,
            }
            if m.in_bout {
                d.mvpa_bout_min += 1;
            }
        }
    }
    for d in &mut days {
        d.counts_per_min = if d.wear_minutes > 0 {
            d.counts_per_min / d.wear_minutes as f64
        } else {
            0.0
        };
        d.valid = d.wear_minutes as f64 >= p.min_wear_h * 60.0;
    }
    let valid: Vec<&Day> = days.iter().filter(|d| d.valid).collect();
    let mean = |f: &dyn Fn(&Day) -> f64| {
        if valid.is_empty() {
            0.0
        } else {
            valid.iter().map(|d| f(d)).sum::<f64>() / valid.len() as f64
        }
    };
    let participant_row = Participant {
        participant: participant.to_string(),
        file: file.display().to_string(),
        days: days.len(),
        valid_days: valid.len(),
        valid: valid.len() >= p.min_days,
        sedentary_min_per_day: mean(&|d| d.sedentary_min as f64),
        light_min_per_day: mean(&|d| d.light_min as f64),
        moderate_min_per_day: mean(&|d| d.moderate_min as f64),
        vigorous_min_per_day: mean(&|d| d.vigorous_min as f64),
        mvpa_bout_min_per_day: mean(&|d| d.mvpa_bout_min as f64),
        counts_per_min: mean(&|d| d.counts_per_min),
        timezone: p
            .timezone
            .map(|z| z.name().to_string())
            .unwrap_or_else(|| "device clock".into()),
    };
    (days, participant_row)
}

/// The file name without its extension (`P01.csv` and `P01.csv.gz` both name `P01`).
pub fn participant_name(path: &Path) -> String {
    let name = path
        .file_name()
        .and_then(|s| s.to_str())
        .unwrap_or("participant");
    let name = name.strip_suffix(".gz").unwrap_or(name);
    match name.rsplit_once('.') {
        Some((stem, _)) if !stem.is_empty() => stem.to_string(),
        _ => name.to_string(),
    }
}

/// Cut points from text: `troiano` ([`CutPoints::TROIANO_2008`]) or the light,
/// moderate and vigorous lower bounds in counts/min (`100,2020,5999`; commas or white
/// space between them).
pub fn parse_cutpoints(text: &str) -> Result<CutPoints, CutPointsError> {
    if text.trim().eq_ignore_ascii_case("troiano") {
        return Ok(CutPoints::TROIANO_2008);
    }
    let given = || text.trim().to_string();
    let v: Vec<u32> = text
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|p| !p.is_empty())
        .map(|p| p.parse::<u32>())
        .collect::<Result<_, _>>()
        .map_err(|_| CutPointsError::NotNumbers { given: given() })?;
    match v.as_slice() {
        &[light_min, moderate_min, vigorous_min]
            if light_min < moderate_min && moderate_min < vigorous_min =>
        {
            Ok(CutPoints {
                light_min,
                moderate_min,
                vigorous_min,
            })
        }
        _ => Err(CutPointsError::NotThreeIncreasing { given: given() }),
    }
}

/// Why text names no cut points (the flag is the caller's to add).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CutPointsError {
    /// Neither `troiano` nor whole numbers.
    #[error(
        "`{given}`: expected `troiano`, or light,moderate,vigorous lower bounds in \
         counts/min (e.g. 100,2020,5999)"
    )]
    NotNumbers {
        /// The text given, trimmed.
        given: String,
    },
    /// Numbers, but not three increasing ones.
    #[error("`{given}`: need three increasing numbers: light, moderate, vigorous lower bounds")]
    NotThreeIncreasing {
        /// The text given, trimmed.
        given: String,
    },
}

/// Why a participant's file could not be analysed.
#[derive(Debug, thiserror::Error)]
pub enum EpochsError {
    /// The epoch file could not be read.
    #[error(transparent)]
    Read(#[from] DeviceFileError),
    /// The raw file could not be counted.
    #[error(transparent)]
    Counts(#[from] CountsError),
    /// The epochs cannot be aggregated to minutes (an epoch length that does not divide
    /// 60 s).
    #[error(
        "{}: {source}\n  hint: minutes need epochs whose length divides 60 s (e.g. 1, 5, \
         10, 15, 30 or 60 s); export the file again with such epochs",
        path.display()
    )]
    Epochs {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: AggregateError,
    },
}

/// One participant's file after the pipeline.
#[derive(Clone, Debug)]
pub struct FileResult {
    /// The participant (the file's name without its extension).
    pub name: String,
    /// Every minute with its flags.
    pub minutes: Vec<Minute>,
    /// One row per day.
    pub days: Vec<Day>,
    /// The participant's row.
    pub participant: Participant,
    /// What the readers got past, each naming the file.
    pub warnings: Vec<String>,
}

/// Raw files that [`analyse_file`] counts first (besides ActiLife RAW CSV exports,
/// known by their header: [`is_raw_file`]).
const RAW_EXTENSIONS: [&str; 2] = ["gt3x", "cwa"];

/// How [`analyse_file`] counts a raw file (`.gt3x`, `.cwa`, ActiLife RAW CSV): 60 s
/// epochs, the reader's default axis order (ActiLife's Axis1 = Y, Axis2 = X, Axis3 = Z
/// for ActiGraph files), default reading options: what `vestib counts FILE` does. The
/// one place these settings are chosen; `settings.json` records them.
pub fn raw_counts_settings() -> CountsSettings {
    CountsSettings {
        epoch_s: 60,
        axis_order: None,
        read: ReadOptions::default(),
    }
}

/// Whether `path` is a raw recording that [`analyse_file`] counts first: a `.gt3x` or
/// `.cwa` by extension, or a CSV whose first 4 KiB are an ActiLife RAW CSV header.
pub fn is_raw_file(path: &Path) -> bool {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if RAW_EXTENSIONS.contains(&ext.as_str()) {
        return true;
    }
    if ext != "csv" {
        return false;
    }
    let mut head = [0u8; 4096];
    let n = std::fs::File::open(path)
        .and_then(|mut f| {
            use std::io::Read;
            let mut n = 0;
            while n < head.len() {
                match f.read(&mut head[n..])? {
                    0 => break,
                    k => n += k,
                }
            }
            Ok(n)
        })
        .unwrap_or(0);
    devices::actilife_raw::is_raw_export(&String::from_utf8_lossy(&head[..n]))
}

/// The pipeline of one participant's file: epochs (read, or counted from a raw file in
/// 60 s epochs) -> minutes -> days -> the participant.
pub fn analyse_file(path: &Path, p: &StudyParams) -> Result<FileResult, EpochsError> {
    let (rec, mut warnings) = epochs_of(path)?;
    warnings.extend(
        rec.warnings
            .iter()
            .map(|w| format!("{}: {w}", path.display())),
    );
    let mins = minutes(&rec, p).map_err(|source| EpochsError::Epochs {
        path: path.to_path_buf(),
        source,
    })?;
    let name = participant_name(path);
    let (days, participant) = summarize(&name, path, &mins, p);
    Ok(FileResult {
        name,
        minutes: mins,
        days,
        participant,
        warnings,
    })
}

/// The epochs of a file, and the raw reader's warnings when it was counted.
fn epochs_of(path: &Path) -> Result<(EpochRecording, Vec<String>), EpochsError> {
    if is_raw_file(path) {
        let run = counts::count_file(path, &raw_counts_settings())?;
        return Ok((run.to_epochs(), run.info.warnings.clone()));
    }
    Ok((devices::read_epochs(path)?, Vec::new()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clock::parse_clock;

    fn minute_stream(start: &str, n: usize, cpm: impl Fn(usize) -> u32) -> EpochRecording {
        let t0 = parse_clock(start).unwrap();
        let ts: Vec<f64> = (0..n).map(|i| t0 + 60.0 * i as f64).collect();
        let a: Vec<u32> = (0..n).map(&cpm).collect();
        EpochRecording {
            epoch_s: 60,
            start_unix_s: t0,
            timezone: None,
            serial: None,
            axis1: a.clone(),
            axis2: a.clone(),
            axis3: a,
            steps: None,
            timestamps_unix_s: ts,
            settings: Vec::new(),
            warnings: Vec::new(),
            filled_samples: None,
        }
    }

    fn params(tz: Option<&str>) -> StudyParams {
        StudyParams {
            nonwear: NonWearRule::Troiano,
            nonwear_axis: NonWearAxis::Axis1,
            cutpoints: CutPoints::default(),
            min_wear_h: 8.0,
            min_days: 5,
            timezone: tz.map(|z| z.parse().unwrap()),
            filled_as_nonwear: false,
        }
    }

    #[test]
    fn days_around_daylight_saving_changes_are_23_and_25_hours() {
        // Lisbon: clocks go forward on 2023-03-26 and back on 2023-10-29.
        for (start, date, expect) in [
            ("2023-03-25 00:00:00", "2023-03-26", 23 * 60),
            ("2023-10-28 00:00:00", "2023-10-29", 25 * 60),
        ] {
            let rec = minute_stream(start, 3 * 1440, |_| 500);
            let p = params(Some("Europe/Lisbon"));
            let mins = minutes(&rec, &p).unwrap();
            let (days, _) = summarize("p", Path::new("p"), &mins, &p);
            let d = days.iter().find(|d| d.date == date).unwrap();
            assert_eq!(d.minutes, expect, "{date}");
            // Without a zone, the device clock's days are all 24 h.
            let q = params(None);
            let (days, _) = summarize("p", Path::new("p"), &minutes(&rec, &q).unwrap(), &q);
            assert!(days.iter().all(|d| d.minutes == 1440));
        }
    }

    #[test]
    fn valid_days_and_participants_thesis_vs_nhanes() {
        // 6 days: 9 h of wear each (15 h of zeros at night), light activity.
        let rec = minute_stream("2024-01-01 00:00:00", 6 * 1440, |i| {
            if (i % 1440) >= 7 * 60 && (i % 1440) < 16 * 60 {
                500
            } else {
                0
            }
        });
        let thesis = params(None);
        let (days, p) = summarize(
            "p",
            Path::new("p"),
            &minutes(&rec, &thesis).unwrap(),
            &thesis,
        );
        assert!(days.iter().all(|d| d.wear_minutes == 540 && d.valid));
        assert!(p.valid && p.valid_days == 6);
        assert!((p.light_min_per_day - 540.0).abs() < 1e-9);
        let nhanes = StudyParams {
            min_wear_h: 10.0,
            min_days: 4,
            ..params(None)
        };
        let (_, p) = summarize(
            "p",
            Path::new("p"),
            &minutes(&rec, &nhanes).unwrap(),
            &nhanes,
        );
        assert!(!p.valid && p.valid_days == 0);
    }

    #[test]
    fn filled_idle_sleep_minutes_can_count_as_nonwear() {
        let mut rec = minute_stream("2024-01-01 00:00:00", 600, |_| 500);
        // 30 minutes the device slept through (filled by the reader).
        rec.filled_samples = Some(
            (0..600)
                .map(|i| if (100..130).contains(&i) { 1800 } else { 0 })
                .collect(),
        );
        let mut p = params(None);
        let m = minutes(&rec, &p).unwrap();
        assert_eq!(m.iter().filter(|m| m.wear).count(), 600);
        assert_eq!(m.iter().map(|m| m.filled_samples).sum::<u32>(), 30 * 1800);
        p.filled_as_nonwear = true;
        let m = minutes(&rec, &p).unwrap();
        assert_eq!(m.iter().filter(|m| m.wear).count(), 570);
    }

    #[test]
    fn cutpoints_parse() {
        assert_eq!(
            parse_cutpoints("100,2020,5999").unwrap(),
            CutPoints::TROIANO_2008
        );
        assert_eq!(parse_cutpoints("Troiano").unwrap(), CutPoints::TROIANO_2008);
        assert_eq!("CHOI".parse(), Ok(NonWearRule::Choi));
        assert!("nhanes".parse::<NonWearRule>().is_err());
        assert!(parse_cutpoints("100,50,5999").is_err());
        assert!(parse_cutpoints("abc").is_err());
    }
}
