//! `vestib epochs`: epoch files -> minutes -> wear -> per-day and per-participant
//! physical-activity summaries, as in the thesis' study (Contribution VI) and NHANES.
//!
//! Per file: read the epochs (AGD, ActiLife epoch CSV or `vestib counts` output),
//! aggregate them to 60 s ([`EpochAggregator`]: sums, the incomplete last minute kept),
//! mark non-wear (Troiano/NCI on axis 1 or Choi on the vector magnitude), classify
//! each worn minute with the cut points, find MVPA bouts, and split the minutes into
//! local days. Time: ActiGraph devices keep a local clock that does not follow daylight
//! saving; with `--timezone ZONE` (IANA, e.g. Europe/Lisbon) the start is placed in
//! that zone and every minute's local date follows it, so the days around a change are
//! 23 h and 25 h long. Without it, days are split at the device clock's midnight.

use crate::cli::EpochsArgs;
use crate::clock::naive_of;
use crate::commands::CmdResult;
use crate::study::devices::{self, EpochRecording};
use chrono::{NaiveDate, TimeZone};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::io::Write;
use std::path::Path;
use vestib_firmware::epochs::{
    BoutParams, Choi2011, ChoiParams, CutPoints, Epoch, EpochAggregator, Intensity, MvpaBouts,
    NonWearDetector, Segment, Troiano2008, TroianoParams,
};

/// Which non-wear rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum NonWearRule {
    /// Troiano et al. 2008 / NCI: >= 60 min of zeros on axis 1, 2 min spikes <= 100.
    Troiano,
    /// Choi et al. 2011: >= 90 min of zeros on the vector magnitude, 2 min spikes with
    /// 30 min zero windows.
    Choi,
}

/// Settings of the study pipeline.
#[derive(Clone, Debug)]
pub struct StudyParams {
    pub nonwear: NonWearRule,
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
pub fn minutes(rec: &EpochRecording, p: &StudyParams) -> Result<Vec<Minute>, String> {
    let mut agg = EpochAggregator::new(rec.epoch_s, 60).map_err(|e| e.to_string())?;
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
        .map(|(_, m)| match p.nonwear {
            NonWearRule::Troiano => m.epoch.counts[0],
            NonWearRule::Choi => m.epoch.vector_magnitude().round() as u32,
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

fn write_csv<T: serde::Serialize>(path: &Path, rows: &[T]) -> Result<(), String> {
    let mut w = csv::Writer::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    for r in rows {
        w.serialize(r)
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    w.flush().map_err(|e| format!("{}: {e}", path.display()))
}

fn write_minutes(path: &Path, mins: &[Minute]) -> Result<(), String> {
    let mut w = std::io::BufWriter::new(
        std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?,
    );
    let io = |e: std::io::Error| format!("{}: {e}", path.display());
    writeln!(
        w,
        "clock,local_date,axis1,axis2,axis3,steps,epochs,filled_samples,wear,intensity,mvpa_bout"
    )
    .map_err(io)?;
    for m in mins {
        writeln!(
            w,
            "{},{},{},{},{},{},{},{},{},{},{}",
            crate::clock::format_clock(m.clock_s),
            m.local_date,
            m.counts[0],
            m.counts[1],
            m.counts[2],
            m.steps,
            m.epochs,
            m.filled_samples,
            u8::from(m.wear),
            m.intensity.name(),
            u8::from(m.in_bout)
        )
        .map_err(io)?;
    }
    w.flush().map_err(io)
}

fn plot_week(path: &Path, name: &str, mins: &[Minute]) -> Result<(), String> {
    let t0 = mins.first().map_or(0.0, |m| m.clock_s);
    let t: Vec<f64> = mins.iter().map(|m| (m.clock_s - t0) / 86_400.0).collect();
    let cpm: Vec<f64> = mins.iter().map(|m| m.counts[0] as f64).collect();
    let wear: Vec<f64> = mins
        .iter()
        .map(|m| if m.wear { 1.0 } else { 0.0 })
        .collect();
    let class: Vec<f64> = mins.iter().map(|m| m.intensity as u8 as f64).collect();
    let panels = [
        crate::output::plot::Panel {
            y_label: "axis 1 counts/min",
            series: vec![crate::output::plot::Series {
                label: "counts/min",
                t_s: &t,
                y: &cpm,
                color: crate::output::plot::BLUE_,
            }],
        },
        crate::output::plot::Panel {
            y_label: "worn (1) / intensity (0-3)",
            series: vec![
                crate::output::plot::Series {
                    label: "worn",
                    t_s: &t,
                    y: &wear,
                    color: crate::output::plot::GREEN_,
                },
                crate::output::plot::Series {
                    label: "intensity class",
                    t_s: &t,
                    y: &class,
                    color: crate::output::plot::ORANGE_,
                },
            ],
        },
    ];
    crate::output::plot::plot_panels(
        path,
        &format!("{name} (x axis: days from the start)"),
        &panels,
    )
}

pub fn run(a: &EpochsArgs) -> CmdResult {
    let cutpoints = match a.cutpoints.as_str() {
        "troiano" => CutPoints::TROIANO_2008,
        other => parse_cutpoints(other)?,
    };
    let timezone = match &a.timezone {
        Some(z) => Some(z.parse::<chrono_tz::Tz>().map_err(|_| format!("--timezone `{z}`: not an IANA time zone name (e.g. Europe/Lisbon, America/New_York)"))?),
        None => None,
    };
    let params = StudyParams {
        nonwear: a.nonwear,
        cutpoints,
        min_wear_h: a.min_wear_h,
        min_days: a.min_days,
        timezone,
        filled_as_nonwear: a.filled_as_nonwear,
    };
    std::fs::create_dir_all(&a.out_dir).map_err(|e| format!("{}: {e}", a.out_dir.display()))?;
    let bar = ProgressBar::new(a.files.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} files {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    if a.files.len() < 2 {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let results: Vec<Result<(Vec<Day>, Participant), String>> = a
        .files
        .par_iter()
        .map(|f| {
            let r = (|| {
                let rec = devices::read_epochs(f).map_err(|e| e.to_string())?;
                for w in &rec.warnings {
                    eprintln!("warning: {}: {w}", f.display());
                }
                let mins = minutes(&rec, &params)?;
                let name = participant_name(f);
                if a.per_epoch {
                    write_minutes(&a.out_dir.join(format!("{name}.minutes.csv")), &mins)?;
                }
                if a.plot {
                    plot_week(&a.out_dir.join(format!("{name}.png")), &name, &mins)?;
                }
                Ok(summarize(&name, f, &mins, &params))
            })();
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    let mut days = Vec::new();
    let mut people = Vec::new();
    let mut failed = 0;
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
    write_csv(&a.out_dir.join("days.csv"), &days)?;
    write_csv(&a.out_dir.join("participants.csv"), &people)?;
    let valid = people.iter().filter(|p| p.valid).count();
    println!(
        "{} participants ({} valid: >= {} days with >= {} h of wear, non-wear by {:?}), {} days; {} files failed",
        people.len(),
        valid,
        params.min_days,
        params.min_wear_h,
        params.nonwear,
        days.len(),
        failed
    );
    println!(
        "wrote {}/days.csv and participants.csv",
        a.out_dir.display()
    );
    if failed > 0 && people.is_empty() {
        return Err("no file could be read".into());
    }
    Ok(())
}

fn parse_cutpoints(s: &str) -> Result<CutPoints, String> {
    let text = if Path::new(s).exists() {
        std::fs::read_to_string(s).map_err(|e| format!("{s}: {e}"))?
    } else {
        s.to_string()
    };
    let v: Vec<u32> = text
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|p| !p.is_empty())
        .map(|p| p.parse::<u32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("--cutpoints `{s}`: expected `troiano`, or light,moderate,vigorous lower bounds in counts/min (e.g. 100,2020,5999), or a file holding them"))?;
    match v.as_slice() {
        &[light_min, moderate_min, vigorous_min] if light_min < moderate_min && moderate_min < vigorous_min => {
            Ok(CutPoints { light_min, moderate_min, vigorous_min })
        }
        _ => Err(format!("--cutpoints `{s}`: need three increasing numbers: light, moderate, vigorous lower bounds")),
    }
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
        assert!(parse_cutpoints("100,50,5999").is_err());
        assert!(parse_cutpoints("abc").is_err());
    }
}
