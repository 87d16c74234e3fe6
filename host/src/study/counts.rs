//! `vestib counts`: ActiGraph activity counts from a raw recording (GT3X, Axivity CWA,
//! ActiLife RAW CSV or any raw CSV in g), with the firmware's count algorithm.

use crate::cli::CountsArgs;
use crate::commands::{read, CmdResult};
use crate::study::devices;
use std::io::Write;
use std::path::Path;
use vestib_firmware::activity::{ActivityCounter, CountsParams};

/// Raw acceleration ready for counting: samples in the order of the output axes.
pub struct RawForCounts {
    pub rate_hz: f64,
    /// Start on the device's clock, s since 1970 (local time as the device keeps it).
    pub start_s: f64,
    pub samples_g: Vec<[f64; 3]>,
    /// Names of the three output axes.
    pub axis_names: [String; 3],
    pub timezone: Option<String>,
    /// Per raw sample: filled in by the reader (idle sleep), not recorded.
    pub filled: Vec<bool>,
    pub warnings: Vec<String>,
}

/// Reads a raw file for counting. ActiGraph files give ActiLife's axis order
/// (Axis1 = Y, Axis2 = X, Axis3 = Z); other files keep their column order unless
/// `axis_order` (e.g. `y,x,z`) says otherwise.
pub fn read_raw(
    path: &Path,
    axis_order: Option<&str>,
    input: &crate::cli::InputArgs,
) -> Result<RawForCounts, String> {
    let is_gt3x = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gt3x"));
    let is_cwa = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("cwa"));
    let (rate_hz, start_s, xyz, timezone, filled, warnings, default_order) = if is_cwa {
        // Axivity AX3/AX6: X, Y, Z in g; no ActiGraph axis naming.
        let r = crate::study::devices::cwa::read_cwa(path).map_err(|e| e.to_string())?;
        let xyz: Vec<[f64; 3]> = r.acc_g.iter().map(|v| v.map(|c| c as f64)).collect();
        let n = xyz.len();
        (
            r.sample_rate_hz,
            r.start_unix_s,
            xyz,
            None,
            vec![false; n],
            r.warnings,
            "x,y,z",
        )
    } else if is_gt3x {
        let r = devices::read_gt3x(path).map_err(|e| e.to_string())?;
        let xyz: Vec<[f64; 3]> = r.acc_g.iter().map(|v| v.map(|c| c as f64)).collect();
        let filled = r.filled.clone();
        (
            r.sample_rate_hz,
            r.start_unix_s,
            xyz,
            r.timezone.clone(),
            filled,
            r.warnings.clone(),
            "y,x,z",
        )
    } else {
        // ActiLife RAW CSV: line 1 says "... ActiLife v6.13.4 ... at 30 Hz ..." and the
        // values are in g; take the rate from there unless the user gave one.
        let mut input = input.clone();
        if let Some(hz) = actilife_raw_rate(path) {
            input.rate_hz = input.rate_hz.or(Some(hz));
            input.acc_unit = input.acc_unit.or(Some(vestib_firmware::AccUnit::G));
        }
        let input = &input;
        let rec = read(path, input)?;
        let unit = input.acc_unit.or(rec.meta.acc_unit);
        let scale = match unit {
            Some(vestib_firmware::AccUnit::G) | None => 1.0,
            Some(vestib_firmware::AccUnit::Mps2) => {
                1.0 / vestib_firmware::STANDARD_GRAVITY_MPS2 as f64
            }
            Some(u) => {
                return Err(format!(
                    "{}: counts need acceleration in g or m/s2, not {u:?}",
                    path.display()
                ))
            }
        };
        let rate = rec
            .meta
            .rate_hz
            .or_else(|| crate::recording::median_step_s(&rec.t_s).map(|h| 1.0 / h))
            .ok_or_else(|| {
                format!(
                    "{}: the sample rate is not known; pass --rate-hz",
                    path.display()
                )
            })?;
        let xyz = rec.acc.iter().map(|v| v.map(|c| c * scale)).collect();
        (
            rate,
            rec.t_s.first().copied().unwrap_or(0.0),
            xyz,
            None,
            vec![false; rec.acc.len()],
            Vec::new(),
            "x,y,z",
        )
    };
    let order = parse_order(axis_order.unwrap_or(default_order))?;
    let names = ["x", "y", "z"];
    let samples_g = xyz
        .iter()
        .map(|v| [v[order[0]], v[order[1]], v[order[2]]])
        .collect();
    Ok(RawForCounts {
        rate_hz,
        start_s,
        samples_g,
        axis_names: order.map(|i| names[i].to_string()),
        timezone,
        filled,
        warnings,
    })
}

/// The sample rate stated on line 1 of an ActiLife RAW CSV export (`... at 30 Hz ...`).
pub fn actilife_raw_rate(path: &Path) -> Option<f64> {
    use std::io::BufRead;
    let f = std::fs::File::open(path).ok()?;
    let mut line = String::new();
    std::io::BufReader::new(f).read_line(&mut line).ok()?;
    if !line.contains("ActiLife") && !line.contains("ActiGraph") {
        return None;
    }
    let words: Vec<&str> = line.split_whitespace().collect();
    words
        .windows(3)
        .find(|w| w[0] == "at" && w[2].starts_with("Hz"))
        .and_then(|w| w[1].parse().ok())
}

fn parse_order(s: &str) -> Result<[usize; 3], String> {
    let idx: Vec<usize> = s
        .split(',')
        .map(|p| match p.trim().to_ascii_lowercase().as_str() {
            "x" => Ok(0),
            "y" => Ok(1),
            "z" => Ok(2),
            other => Err(format!(
                "--axis-order `{s}`: `{other}` is not x, y or z (example: y,x,z)"
            )),
        })
        .collect::<Result<_, _>>()?;
    let order: [usize; 3] = idx
        .try_into()
        .map_err(|_| format!("--axis-order `{s}`: give three axes, e.g. y,x,z"))?;
    if order[0] == order[1] || order[1] == order[2] || order[0] == order[2] {
        return Err(format!(
            "--axis-order `{s}`: each of x, y, z must appear once"
        ));
    }
    Ok(order)
}

/// Counts of every complete epoch (the incomplete last one is dropped, as agcounts and
/// ActiLife do).
pub fn counts(raw: &RawForCounts, epoch_s: u16) -> Result<Vec<[u32; 3]>, String> {
    let rate = raw.rate_hz.round();
    if (raw.rate_hz - rate).abs() > 1e-6 || !(1.0..=u16::MAX as f64).contains(&rate) {
        return Err(format!(
            "sample rate {} Hz is not a whole number of Hz",
            raw.rate_hz
        ));
    }
    let params = CountsParams {
        sample_rate_hz: rate as u16,
        epoch_s,
    };
    let mut counter = ActivityCounter::new(params).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    counter.push_slice(&raw.samples_g, |e| out.push(e.counts));
    // The 32-128 Hz resampler still holds 0.5 s, which may complete a last epoch.
    out.extend(counter.finish().map(|e| e.counts));
    Ok(out)
}

/// `YYYY-MM-DD HH:MM:SS` of seconds since 1970 on the device's clock (proleptic
/// Gregorian calendar; Hinnant's civil-from-days).
pub fn format_clock(t_s: f64) -> String {
    let secs = t_s.floor() as i64;
    let (days, sod) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}",
        sod / 3600,
        sod % 3600 / 60,
        sod % 60
    )
}

pub fn run(a: &CountsArgs) -> CmdResult {
    let raw = read_raw(&a.file, a.axis_order.as_deref(), &a.input)?;
    for w in &raw.warnings {
        eprintln!("warning: {}: {w}", a.file.display());
    }
    let epochs = counts(&raw, a.epoch_s)?;
    let out = a.out.clone().unwrap_or_else(|| {
        let stem = a
            .file
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("counts");
        a.file
            .with_file_name(format!("{stem}.counts{}s.csv", a.epoch_s))
    });
    let mut w = std::io::BufWriter::new(
        std::fs::File::create(&out).map_err(|e| format!("{}: {e}", out.display()))?,
    );
    let io = |e: std::io::Error| format!("{}: {e}", out.display());
    writeln!(w, "timestamp,axis1,axis2,axis3,vm,filled_samples").map_err(io)?;
    let per_epoch = (raw.rate_hz * a.epoch_s as f64).round() as usize;
    let mut totals = [0u64; 3];
    for (i, c) in epochs.iter().enumerate() {
        let vm = c.iter().map(|v| (*v as f64).powi(2)).sum::<f64>().sqrt();
        let t = raw.start_s + i as f64 * a.epoch_s as f64;
        // Filled samples among the raw samples of this epoch's span.
        let span =
            (i * per_epoch).min(raw.filled.len())..((i + 1) * per_epoch).min(raw.filled.len());
        let filled = raw.filled[span].iter().filter(|f| **f).count();
        writeln!(
            w,
            "{},{},{},{},{vm:.3},{filled}",
            format_clock(t),
            c[0],
            c[1],
            c[2]
        )
        .map_err(io)?;
        for k in 0..3 {
            totals[k] += c[k] as u64;
        }
    }
    w.flush().map_err(io)?;
    if a.json {
        let j = serde_json::json!({
            "file": a.file.display().to_string(),
            "sample_rate_hz": raw.rate_hz,
            "epoch_s": a.epoch_s,
            "epochs": epochs.len(),
            "axes": raw.axis_names,
            "timezone": raw.timezone,
            "filled_samples": raw.filled.iter().filter(|f| **f).count(),
            "totals": totals,
            "out": out.display().to_string(),
        });
        println!("{j}");
    } else {
        println!(
            "{}: {} samples at {} Hz -> {} epochs of {} s (axis1..3 = {}), total counts {:?}{}",
            a.file.display(),
            raw.samples_g.len(),
            raw.rate_hz,
            epochs.len(),
            a.epoch_s,
            raw.axis_names.join(","),
            totals,
            raw.timezone
                .as_ref()
                .map(|z| format!(", device time zone {z}"))
                .unwrap_or_default()
        );
        println!("wrote {}", out.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_format() {
        assert_eq!(format_clock(0.0), "1970-01-01 00:00:00");
        assert_eq!(format_clock(1_686_645_240.0), "2023-06-13 08:34:00");
        assert_eq!(format_clock(951_782_400.0), "2000-02-29 00:00:00");
    }

    #[test]
    fn actilife_raw_csv_is_read_with_its_rate() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("raw.csv");
        let mut text = String::from(
            "------------ Data File Created By ActiGraph GT3X+ ActiLife v6.13.4 Firmware v1.7.2 date format M/d/yyyy at 30 Hz  Filter Normal -----------\r\n\
             Serial Number: CLE2B21130054\r\nStart Time 08:00:00\r\nStart Date 6/13/2023\r\nEpoch Period (hh:mm:ss) 00:00:00\r\n\
             Download Time 10:00:00\r\nDownload Date 6/13/2023\r\nCurrent Memory Address: 0\r\n\
             Current Battery Voltage: 4.1     Mode = 12\r\n--------------------------------------------------\r\n\
             Accelerometer X,Accelerometer Y,Accelerometer Z\r\n",
        );
        for i in 0..600 {
            let t = i as f64 / 30.0;
            text += &format!(
                "{:.3},{:.3},{:.3}\r\n",
                0.5 * (6.0 * t).sin(),
                0.1,
                1.0 + 0.3 * (3.0 * t).cos()
            );
        }
        std::fs::write(&p, text).unwrap();
        assert_eq!(actilife_raw_rate(&p), Some(30.0));
        let raw = read_raw(&p, None, &crate::cli::InputArgs::default()).unwrap();
        assert_eq!(raw.rate_hz, 30.0);
        assert_eq!(raw.samples_g.len(), 600);
        let c = counts(&raw, 10).unwrap();
        assert_eq!(c.len(), 2);
        assert!(c[0][0] > 0 && c[0][1] == 0, "{c:?}");
    }

    #[test]
    fn axis_orders() {
        assert_eq!(parse_order("y,x,z").unwrap(), [1, 0, 2]);
        assert!(parse_order("x,x,z").is_err());
        assert!(parse_order("x,y").is_err());
    }
}
