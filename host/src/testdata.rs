//! Where tests find the third-party recordings in `../shared/data`.
//!
//! A fresh clone has no `../shared`; tests then print that they skipped. Under
//! `VESTIB_REQUIRE_SHARED_DATA=1` (set by `.ci/run`) a missing file is a failure.

use std::path::{Path, PathBuf};

/// The workspace root (the directory holding the top-level `Cargo.toml`).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("host/ has a parent")
        .to_path_buf()
}

/// `../shared/data/<rel>` relative to the workspace root, if it exists. When it does not,
/// prints a skip notice naming `test`, or panics if `VESTIB_REQUIRE_SHARED_DATA=1`.
pub fn shared_data(rel: &str, test: &str) -> Option<PathBuf> {
    let path = workspace_root()
        .join("..")
        .join("shared")
        .join("data")
        .join(rel);
    if path.exists() {
        return Some(path);
    }
    if std::env::var("VESTIB_REQUIRE_SHARED_DATA").is_ok_and(|v| v == "1") {
        panic!(
            "{test}: {} is missing and VESTIB_REQUIRE_SHARED_DATA=1",
            path.display()
        );
    }
    eprintln!("{test}: skipped, {} not found", path.display());
    None
}

/// Raw-device files built to the layouts the devices write, for tests and the
/// bounded-memory benchmark (`host/examples/week_files.rs`).
pub mod raw_files {
    use std::io::{self, Write};

    /// The SQL of an `.agd` built to hang: ActiLife's settings table, and a `data` that
    /// is a recursive view, rows without end (issue 18).
    pub const RECURSIVE_AGD_SQL: &str = "CREATE TABLE settings (settingID INTEGER PRIMARY KEY, settingName VARCHAR(64), settingValue VARCHAR(8192));
         INSERT INTO settings (settingName, settingValue) VALUES ('epochlength', '60');
         CREATE VIEW data AS WITH RECURSIVE r(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM r)
           SELECT x AS dataTimestamp, x AS axis1, x AS axis2, x AS axis3 FROM r;";

    /// A `.gt3x` `log.bin` record: `<BBLH` header (0x1E, type, second, payload size),
    /// payload, and the checksum byte, the one's complement of the XOR of header and
    /// payload (actigraph/GT3X-File-Format README.md). `bad_checksum` writes it wrong.
    pub fn gt3x_record(kind: u8, second: u32, payload: &[u8], bad_checksum: bool) -> Vec<u8> {
        let mut r = vec![0x1E, kind];
        r.extend_from_slice(&second.to_le_bytes());
        r.extend_from_slice(&(payload.len() as u16).to_le_bytes());
        r.extend_from_slice(payload);
        let x = r.iter().fold(0u8, |acc, b| acc ^ b);
        r.push(if bad_checksum { x } else { !x });
        r
    }

    /// An ACTIVITY2 (0x1A) payload: little-endian i16 X, Y, Z.
    pub fn gt3x_activity2(samples: &[[i16; 3]]) -> Vec<u8> {
        samples
            .iter()
            .flat_map(|s| s.iter().flat_map(|v| v.to_le_bytes()))
            .collect()
    }

    /// Writes a `.gt3x` zip of `info.txt` and `log.bin`, `log` writing the records
    /// (streamed into the deflate writer, so a week needs no buffer of it).
    pub fn write_gt3x<W: Write + io::Seek>(
        out: W,
        info: &str,
        log: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    ) -> io::Result<()> {
        let mut w = zip::ZipWriter::new(out);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .large_file(true);
        w.start_file("info.txt", opts)?;
        w.write_all(info.as_bytes())?;
        w.start_file("log.bin", opts)?;
        log(&mut w)?;
        w.finish()?;
        Ok(())
    }

    /// A `.cwa` timestamp: `YYYYYYMM MMDDDDDh hhhhmmmm mmssssss`, year - 2000.
    pub fn cwa_timestamp(y: u32, mo: u32, d: u32, h: u32, mi: u32, s: u32) -> u32 {
        ((y - 2000) << 26) | (mo << 22) | (d << 17) | (h << 12) | (mi << 6) | s
    }

    /// The 1024-byte AX3 "MD" header (OpenMovement `cwa.h`): device 0x1234, session
    /// 777, `rate_code` (0x4A = 100 Hz, +-8 g).
    pub fn cwa_header(rate_code: u8) -> Vec<u8> {
        let mut h = vec![0u8; 1024];
        h[0..2].copy_from_slice(&0x444Du16.to_le_bytes());
        h[2..4].copy_from_slice(&1020u16.to_le_bytes());
        h[5..7].copy_from_slice(&0x1234u16.to_le_bytes());
        h[7..11].copy_from_slice(&777u32.to_le_bytes());
        h[36] = rate_code;
        h
    }

    /// An AX3 "AX" data block of up to 80 unpacked int16 samples (1/256 g), session
    /// 777: sequence id `seq`, timestamp `ts` valid at sample `ts_offset`, and the
    /// checksum that makes its 256 words sum to 0.
    pub fn cwa_block(
        seq: u32,
        ts: u32,
        ts_offset: i16,
        rate_code: u8,
        samples: &[[i16; 3]],
    ) -> [u8; 512] {
        let mut k = [0u8; 512];
        k[0..2].copy_from_slice(&0x5841u16.to_le_bytes());
        k[2..4].copy_from_slice(&508u16.to_le_bytes());
        k[6..10].copy_from_slice(&777u32.to_le_bytes());
        k[10..14].copy_from_slice(&seq.to_le_bytes());
        k[14..18].copy_from_slice(&ts.to_le_bytes());
        k[24] = rate_code;
        k[25] = 0x32;
        k[26..28].copy_from_slice(&ts_offset.to_le_bytes());
        k[28..30].copy_from_slice(&(samples.len().min(80) as u16).to_le_bytes());
        for (i, s) in samples.iter().take(80).enumerate() {
            for (a, v) in s.iter().enumerate() {
                let o = 30 + i * 6 + a * 2;
                k[o..o + 2].copy_from_slice(&v.to_le_bytes());
            }
        }
        let sum = k[..510].chunks_exact(2).fold(0u16, |s, w| {
            s.wrapping_add(u16::from_le_bytes([w[0], w[1]]))
        });
        k[510..512].copy_from_slice(&0u16.wrapping_sub(sum).to_le_bytes());
        k
    }

    /// 2023-06-13 08:00:00, the start of [`write_activity_gt3x`]'s recordings (device
    /// local time as Unix seconds).
    pub const ACTIVITY_START_S: i64 = 1_686_643_200;

    /// Writes `seconds` of [`activity_signal`] at `rate_hz` as a `.gt3x` (one ACTIVITY2
    /// record per second, scale 256), streamed: a week needs no buffer of it. What the
    /// cohort benchmarks and the cluster test count.
    pub fn write_activity_gt3x(
        path: &std::path::Path,
        seconds: u64,
        rate_hz: u32,
    ) -> io::Result<()> {
        // Seconds from 0001-01-01 to 1970-01-01 (.NET ticks in info.txt).
        const DOTNET_EPOCH_TO_UNIX_S: i64 = 62_135_596_800;
        let ticks = (ACTIVITY_START_S + DOTNET_EPOCH_TO_UNIX_S) * 10_000_000;
        let info = format!(
            "Serial Number: TAS1H52220588\nDevice Type: Link\nSample Rate: {rate_hz}\nStart Date: {ticks}\nAcceleration Scale: 256.0\nTimeZone: 00:00:00\n"
        );
        let file = io::BufWriter::new(std::fs::File::create(path)?);
        write_gt3x(file, &info, |log| {
            let mut samples = Vec::with_capacity(rate_hz as usize);
            for s in 0..seconds {
                samples.clear();
                let i0 = s * u64::from(rate_hz);
                samples.extend((0..u64::from(rate_hz)).map(|k| activity_signal(i0 + k, rate_hz)));
                let second = (ACTIVITY_START_S as u64 + s) as u32;
                log.write_all(&gt3x_record(0x1A, second, &gt3x_activity2(&samples), false))?;
            }
            Ok(())
        })
    }

    /// A deterministic three-axis signal in 1/256 g, sample `i` at `rate_hz`: gravity
    /// on z, and in 40 of every 60 minutes a walking-like sway (1.9 Hz and 0.7 Hz) of a
    /// level that changes from minute to minute, so epochs count differently.
    pub fn activity_signal(i: u64, rate_hz: u32) -> [i16; 3] {
        let t = i as f64 / f64::from(rate_hz);
        let minute = (t / 60.0) as u64;
        let active = minute % 60 < 40;
        let level = if active {
            ((minute.wrapping_mul(2_654_435_761) >> 7) % 100) as f64 / 100.0
        } else {
            0.0
        };
        let tau = std::f64::consts::TAU;
        let x = 0.6 * level * (tau * 1.9 * t).sin();
        let y = 0.3 * level * (tau * 0.7 * t + 1.0).sin() + 0.05;
        let z = 1.0 + 0.4 * level * (tau * 1.9 * t + 0.5).cos();
        [x, y, z].map(|g| (g * 256.0).round() as i16)
    }
}
