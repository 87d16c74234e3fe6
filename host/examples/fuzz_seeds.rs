//! Seeds for the fuzz targets that need binary inputs (`fuzz/run.sh` calls it): a small
//! `.gt3x`, a `.cwa` with a gap, and a WAV recording with its sidecar, built to the
//! devices' layouts by the same writers the tests use. Usage: `fuzz_seeds DIR` writes
//! `DIR/gt3x/`, `DIR/cwa/` and `DIR/wav/`.

use std::path::Path;
use vestib::recording::{read_recording, write_wav, ReadOptions};
use vestib::testdata::raw_files::{
    cwa_block, cwa_header, cwa_timestamp, gt3x_activity2, gt3x_record, write_gt3x,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args().nth(1).ok_or("usage: fuzz_seeds DIR")?;
    let dir = Path::new(&dir);
    for sub in ["gt3x", "cwa", "wav"] {
        std::fs::create_dir_all(dir.join(sub))?;
    }
    // GT3X: 3 s at 30 Hz, idle sleep between seconds 1 and 5 (a gap filled).
    let info = "Serial Number: TAS1H52220588\nDevice Type: Link\nSample Rate: 30\n\
                Start Date: 638222420400000000\nLast Sample Time: 638222420500000000\n\
                Acceleration Scale: 256.0\nTimeZone: 01:00:00\n";
    let samples: Vec<[i16; 3]> = (0..30).map(|i| [i, -i, 256]).collect();
    let mut bytes = std::io::Cursor::new(Vec::new());
    write_gt3x(&mut bytes, info, |log| {
        for s in [0u32, 1, 5] {
            log.write_all(&gt3x_record(0x1A, s, &gt3x_activity2(&samples), false))?;
        }
        Ok(())
    })?;
    std::fs::write(dir.join("gt3x/tiny.gt3x"), bytes.into_inner())?;
    // CWA: AX3 at 100 Hz, three blocks, a 2 s gap before the third.
    let vals: Vec<[i16; 3]> = (0..80).map(|i| [i, 3, 256]).collect();
    let ts = cwa_timestamp(2024, 3, 1, 10, 0, 0);
    let mut f = cwa_header(0x4A);
    f.extend(cwa_block(0, ts, 0, 0x4A, &vals));
    f.extend(cwa_block(1, ts + 1, 0, 0x4A, &vals));
    f.extend(cwa_block(2, ts + 3, 0, 0x4A, &vals));
    std::fs::write(dir.join("cwa/tiny.cwa"), f)?;
    // WAV + sidecar, as the wav target reads them: sidecar, 0xFF, WAV bytes.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut rec = read_recording(
        &root.join("recordings/postures-imu.csv"),
        &ReadOptions::default(),
    )?;
    rec.t_s.truncate(64);
    rec.acc.truncate(64);
    if let Some(g) = rec.gyro.as_mut() {
        g.truncate(64);
    }
    let tmp = std::env::temp_dir().join(format!("vestib-seed-{}", std::process::id()));
    std::fs::create_dir_all(&tmp)?;
    let wav = tmp.join("seed.wav");
    write_wav(&wav, &rec)?;
    let mut seed = std::fs::read(tmp.join("seed.json"))?;
    seed.push(0xFF);
    seed.extend(std::fs::read(&wav)?);
    std::fs::write(dir.join("wav/postures.bin"), seed)?;
    std::fs::remove_dir_all(&tmp)?;
    Ok(())
}
