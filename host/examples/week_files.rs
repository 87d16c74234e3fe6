//! Writes one long recording as a `.gt3x`, a `.cwa` and an ActiLife RAW CSV, for the
//! bounded-memory benchmark (`bench/counts_memory.sh`, BENCHMARKS.md "Counts in
//! bounded memory"). The three hold the same samples
//! (`vestib::testdata::raw_files::activity_signal`, 1/256 g), written as a stream.
//!
//!   cargo run --release -p vestib --features testdata --example week_files -- DIR [DAYS] [RATE_HZ]

use chrono::{Datelike, Timelike};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;
use vestib::testdata::raw_files::{
    activity_signal, cwa_block, cwa_header, cwa_timestamp, write_activity_gt3x,
};

/// 2023-06-13 08:00:00, device local time as Unix seconds.
const START_S: i64 = vestib::testdata::raw_files::ACTIVITY_START_S;

fn main() -> io::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = Path::new(args.first().map(String::as_str).unwrap_or("."));
    let days: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(7);
    let rate: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(100);
    let seconds = days * 86_400;
    // Which files: KINDS="gt3x cwa csv" (all, the default) or a subset.
    let kinds = std::env::var("KINDS").unwrap_or_else(|_| "gt3x cwa csv".into());
    let want = |k: &str| kinds.split_whitespace().any(|w| w == k);
    if want("gt3x") {
        gt3x(&dir.join("week.gt3x"), seconds, rate)?;
    }
    if want("cwa") {
        cwa(&dir.join("week.cwa"), seconds, rate)?;
    }
    if want("csv") {
        csv(&dir.join("week_raw.csv"), seconds, rate)?;
    }
    println!("{} samples per file", seconds * u64::from(rate));
    Ok(())
}

fn gt3x(path: &Path, seconds: u64, rate: u32) -> io::Result<()> {
    write_activity_gt3x(path, seconds, rate)
}

fn cwa(path: &Path, seconds: u64, rate: u32) -> io::Result<()> {
    // Rate code: 3200 / 2^(15 - code) Hz, +-8 g (0x40): 100 Hz is 0x4A.
    let code = (0..16u8)
        .find(|c| 3200 >> (15 - c) == rate)
        .ok_or_else(|| io::Error::other(format!("{rate} Hz is not a .cwa rate")))?;
    let rate_code = 0x40 | code;
    let mut w = BufWriter::new(File::create(path)?);
    w.write_all(&cwa_header(rate_code))?;
    let n = seconds * u64::from(rate);
    let mut samples = Vec::with_capacity(80);
    let (mut i, mut seq) = (0u64, 0u32);
    while i < n {
        samples.clear();
        samples.extend((i..(i + 80).min(n)).map(|k| activity_signal(k, rate)));
        // The timestamp is the first whole second at or after the block's first sample,
        // valid at sample `offset` of the block.
        let whole = i.div_ceil(u64::from(rate));
        let offset = (whole * u64::from(rate) - i) as i16;
        let t = chrono::DateTime::from_timestamp(START_S + whole as i64, 0)
            .ok_or_else(|| io::Error::other("time out of range"))?
            .naive_utc();
        let ts = cwa_timestamp(
            t.year() as u32,
            t.month(),
            t.day(),
            t.hour(),
            t.minute(),
            t.second(),
        );
        w.write_all(&cwa_block(seq, ts, offset, rate_code, &samples))?;
        i += samples.len() as u64;
        seq += 1;
    }
    w.flush()
}

fn csv(path: &Path, seconds: u64, rate: u32) -> io::Result<()> {
    let mut w = BufWriter::with_capacity(1 << 20, File::create(path)?);
    write!(
        w,
        "------------ Data File Created By ActiGraph GT3X+ ActiLife v6.13.4 Firmware v1.7.2 date format M/d/yyyy at {rate} Hz  Filter Normal -----------\r\n\
         Serial Number: CLE2B21130054\r\nStart Time 08:00:00\r\nStart Date 6/13/2023\r\nEpoch Period (hh:mm:ss) 00:00:00\r\n\
         Download Time 10:00:00\r\nDownload Date 6/20/2023\r\nCurrent Memory Address: 0\r\n\
         Current Battery Voltage: 4.1     Mode = 12\r\n--------------------------------------------------\r\n\
         Accelerometer X,Accelerometer Y,Accelerometer Z\r\n"
    )?;
    for i in 0..seconds * u64::from(rate) {
        let [x, y, z] = activity_signal(i, rate).map(|v| f64::from(v) / 256.0);
        // Four decimals hold k / 256 to within 0.2e-4 g; both binaries read the same text.
        writeln!(w, "{x:.4},{y:.4},{z:.4}\r")?;
    }
    w.flush()
}
