//! Hostile input through the binary under a memory limit and a timeout (issue 18): each
//! class of input that once exhausted memory, ran without end or printed NaN (bombs,
//! time gaps, a hanging SQLite file, impossible scenes and options, non-finite and huge
//! values) now gives a clear error or a warning within seconds, in under 200 MB.
//!
//! Each run has its address space capped at 1 GiB (`setrlimit(RLIMIT_AS)`, so a
//! regression fails here instead of swapping the machine), is killed after 60 s, and
//! its peak resident memory is its `VmHWM` (`/proc/PID/status`), read every 5 ms while
//! it runs. (`wait4`'s `ru_maxrss` would not do: Linux keeps the forking test
//! process's own resident size in it across `execve`.)

use crate::util::vestib_bin;
use std::io::{Read, Write};
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use vestib::testdata::raw_files::{gt3x_activity2, gt3x_record, write_gt3x};

/// Address-space cap of each run, bytes.
const ADDRESS_SPACE: u64 = 1 << 30;
/// Longest a run may take before it is killed (a debug build beside the suite).
const TIMEOUT: Duration = Duration::from_secs(60);
/// What every case must stay under: peak resident memory, bytes, and wall time.
const MAX_RSS: u64 = 200 << 20;
const MAX_WALL: Duration = Duration::from_secs(20);

struct Limited {
    ok: bool,
    stderr: String,
    rss: u64,
    wall: Duration,
}

/// Runs vestib ARGS in `dir` under the caps.
fn run_limited(dir: &Path, args: &[&str]) -> Limited {
    let mut cmd = Command::new(vestib_bin());
    cmd.args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    // SAFETY: setrlimit is async-signal-safe; nothing else runs between fork and exec.
    unsafe {
        cmd.pre_exec(|| {
            let lim = libc::rlimit {
                rlim_cur: ADDRESS_SPACE,
                rlim_max: ADDRESS_SPACE,
            };
            if libc::setrlimit(libc::RLIMIT_AS, &lim) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let start = Instant::now();
    let mut child = cmd.spawn().expect("start vestib");
    let mut err_pipe = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err_pipe.read_to_string(&mut s);
        s
    });
    let status_file = format!("/proc/{}/status", child.id());
    let mut rss = 0;
    let status = loop {
        if let Some(hwm) = std::fs::read_to_string(&status_file).ok().and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("VmHWM:"))?.to_string();
            line.split_whitespace().nth(1)?.parse::<u64>().ok()
        }) {
            rss = rss.max(hwm * 1024);
        }
        if let Some(status) = child.try_wait().expect("wait for vestib") {
            break status;
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            panic!("{args:?} ran past {TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Limited {
        ok: status.success(),
        stderr: reader.join().unwrap(),
        rss,
        wall: start.elapsed(),
    }
}

/// Runs a case and checks the caps, that it did not panic and that stderr names every
/// one of `needles`; returns whether it succeeded.
fn case(dir: &Path, args: &[&str], needles: &[&str]) -> bool {
    let r = run_limited(dir, args);
    let what = format!(
        "{args:?} ({:.1} s, {} MB): {}",
        r.wall.as_secs_f64(),
        r.rss >> 20,
        r.stderr
    );
    assert!(!r.stderr.contains("panicked"), "panicked: {what}");
    assert!(
        !r.stderr.contains("memory allocation") && !r.stderr.contains("capacity overflow"),
        "ran out of memory: {what}"
    );
    assert!(r.rss < MAX_RSS, "over {} MB: {what}", MAX_RSS >> 20);
    assert!(r.wall < MAX_WALL, "over {MAX_WALL:?}: {what}");
    for n in needles {
        assert!(r.stderr.contains(n), "no `{n}` in {what}");
    }
    eprintln!("{what}");
    r.ok
}

/// A `.gt3x` at 30 Hz with one ACTIVITY2 record at each of `seconds` and `info`.
fn gt3x(path: &Path, info: &str, seconds: &[u32]) {
    let samples = vec![[1i16, 2, 256]; 30];
    write_gt3x(std::fs::File::create(path).unwrap(), info, |log| {
        for &s in seconds {
            log.write_all(&gt3x_record(0x1A, s, &gt3x_activity2(&samples), false))?;
        }
        Ok(())
    })
    .unwrap();
}

const INFO: &str = "Serial Number: TAS1\nSample Rate: 30\nAcceleration Scale: 256.0\n";

#[test]
fn zip_and_gzip_bombs_are_refused_before_they_inflate() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // info.txt padded to 64 MiB: a few hundred bytes in a real file.
    let info = format!("{INFO}{}", " ".repeat(64 << 20));
    gt3x(&d.join("info-bomb.gt3x"), &info, &[0, 1]);
    assert!(!case(
        d,
        &["counts", "info-bomb.gt3x"],
        &["info-bomb.gt3x", "info.txt"]
    ));
    // A .csv.gz epoch file that inflates to 2.5 GB (a 2.4 MB file).
    let mut gz = flate2::write::GzEncoder::new(
        std::fs::File::create(d.join("bomb.csv.gz")).unwrap(),
        flate2::Compression::fast(),
    );
    let zeros = vec![b'0'; 1 << 20];
    for _ in 0..2500 {
        gz.write_all(&zeros).unwrap();
    }
    gz.finish().unwrap();
    assert!(!case(
        d,
        &["epochs", "bomb.csv.gz", "--out-dir", "o"],
        &["bomb.csv.gz", "trailer", "--allow-large"]
    ));
}

#[test]
fn time_gaps_of_days_end_the_reading_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // GT3X: a record at second 2^32 - 1, and a 30-day jump, after three seconds.
    gt3x(&d.join("jump.gt3x"), INFO, &[0, 1, 2, u32::MAX]);
    gt3x(&d.join("month.gt3x"), INFO, &[0, 1, 2, 30 * 86_400]);
    for f in ["jump.gt3x", "month.gt3x"] {
        let out = format!("{f}.counts.csv");
        assert!(case(
            d,
            &["counts", f, "--epoch-s", "1", "--out", &out],
            &["reading stopped", "--allow-large"]
        ));
    }
    // CWA: a block stamped 14 days after the one before.
    use vestib::testdata::raw_files::{cwa_block, cwa_header, cwa_timestamp};
    let vals = vec![[0i16, 0, 256]; 80];
    let mut f = cwa_header(0x4A);
    let ts = cwa_timestamp(2024, 3, 1, 10, 0, 0);
    for k in 0..4 {
        f.extend(cwa_block(k, ts + k, 0, 0x4A, &vals));
    }
    f.extend(cwa_block(
        4,
        cwa_timestamp(2024, 3, 15, 10, 0, 0),
        0,
        0x4A,
        &vals,
    ));
    std::fs::write(d.join("gap.cwa"), f).unwrap();
    assert!(case(
        d,
        &["counts", "gap.cwa", "--epoch-s", "1", "--out", "gap.csv"],
        &["reading stopped", "--allow-large"]
    ));
}

#[test]
fn a_sqlite_file_built_to_hang_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let db = rusqlite::Connection::open(d.join("recursive.agd")).unwrap();
    db.execute_batch(vestib::testdata::raw_files::RECURSIVE_AGD_SQL)
        .unwrap();
    drop(db);
    assert!(!case(
        d,
        &["epochs", "recursive.agd", "--out-dir", "o"],
        &["recursive.agd", "view"]
    ));
}

/// A canal scene: `scene` goes in `[scene]`, `rest` after `[motion]`.
fn canal_scene(d: &Path, name: &str, scene: &str, rest: &str) -> String {
    let text = format!(
        "[scene]\nname = \"h\"\n{scene}\n[labyrinth]\ncanals = [\"right\"]\n[motion]\n\
         kind = \"keyframes\"\nkeys = [ {{ t_s = 0 }}, {{ t_s = 1 }} ]\n{rest}"
    );
    std::fs::write(d.join(name), text).unwrap();
    name.to_string()
}

#[test]
fn impossible_scenes_and_recordings_are_refused_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = canal_scene(d, "forever.toml", "duration_s = 1e308", "");
    assert!(!case(
        d,
        &["simulate", &s, "--out", "o"],
        &["duration_s", "--allow-large"]
    ));
    let s = canal_scene(d, "tiny-dt.toml", "duration_s = 100\ndt_s = 1e-9", "");
    assert!(!case(
        d,
        &["simulate", &s, "--out", "o"],
        &["steps", "--allow-large"]
    ));
    let s = canal_scene(d, "ladder.toml", "duration_s = 100", "");
    assert!(!case(
        d,
        &["convergence", &s, "--dt-max-s", "1e-9", "--out", "o"],
        &["steps", "--allow-large"]
    ));
    // 1000 tables of 1000 otoconia each.
    let tables =
        "[[otoconia]]\ncanal = \"right-posterior\"\nradius_um = 5\ncount = 1000\n".repeat(1000);
    let s = canal_scene(d, "crowd.toml", "", &tables);
    assert!(!case(
        d,
        &["simulate", &s, "--out", "o"],
        &["otoconia", "--allow-large"]
    ));
    // An otoconium of NaN density was reported as "integrator went unstable".
    let s = canal_scene(
        d,
        "nan-density.toml",
        "",
        "[[otoconia]]\ncanal = \"right-posterior\"\nradius_um = 5\ndensity_kg_m3 = nan\n",
    );
    assert!(!case(
        d,
        &["simulate", &s, "--out", "o"],
        &["density_kg_m3 = NaN"]
    ));
    // An SPH torus at 2000 particles across.
    std::fs::write(
        d.join("sph.toml"),
        "[scene]\nname = \"s\"\n[sph]\ncase = \"spinup-torus\"\nmajor_radius_mm = 3.2\n\
         tube_radius_mm = 0.16\nomega_rad_s = 1.0\nparticles_across = 2000\nt_end_over_tau = 1\n",
    )
    .unwrap();
    assert!(!case(
        d,
        &["simulate", "sph.toml", "--out", "o"],
        &["particles", "--allow-large"]
    ));
    // A free-vibration scene with an otoconium of a metre.
    std::fs::write(
        d.join("modal.toml"),
        "[scene]\nname = \"m\"\n[modal]\ngeometry = \"cupula-2d\"\notoconia = 1\n\
         otoconium_size_um = 1e6\n",
    )
    .unwrap();
    assert!(!case(
        d,
        &["simulate", "modal.toml", "--out", "o"],
        &["otoconium_size_um"]
    ));
    // A recording whose stamps span 1e10 s: replayed, it would be 1e13 steps.
    std::fs::write(
        d.join("span.csv"),
        "t_s,ax_g,ay_g,az_g\n0,0,0,1\n1e10,0,0,1\n2e10,0,0,1\n",
    )
    .unwrap();
    assert!(!case(
        d,
        &["replay", "span.csv", "--out", "o"],
        &["steps", "--allow-large"]
    ));
}

#[test]
fn non_finite_and_huge_values_are_errors_naming_the_place() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut rec = String::from("t_s,ax_g,ay_g,az_g\n");
    for i in 0..200 {
        let t = if i == 120 {
            "nan".to_string()
        } else {
            format!("{}", i as f64 * 0.01)
        };
        rec.push_str(&format!("{t},0.01,0.02,1\n"));
    }
    std::fs::write(d.join("tnan.csv"), &rec).unwrap();
    assert!(!case(
        d,
        &["motion", "tnan.csv", "--out", "o"],
        &["tnan.csv", "line 122", "column 1", "time stamp"]
    ));
    std::fs::write(d.join("tbig.csv"), rec.replace("\nnan,", "\n1e306,")).unwrap();
    assert!(!case(
        d,
        &["motion", "tbig.csv", "--out", "o"],
        &["line 122", "time stamp"]
    ));
    // A statistics column holding 1e308 (its square overflows).
    let mut t = String::from("id,x,y\n");
    for i in 0..20 {
        let x = if i == 3 {
            "1e308".to_string()
        } else {
            format!("{}", i)
        };
        t.push_str(&format!("P{i},{x},{}\n", (i * 7) % 2));
    }
    std::fs::write(d.join("st.csv"), t).unwrap();
    for test in ["describe", "spearman", "logit"] {
        assert!(!case(
            d,
            &["stats", test, "st.csv", "--x", "x", "--y", "y"],
            &["st.csv", "line 5", "`x`", "1e308"]
        ));
    }
    // Options.
    assert!(!case(
        d,
        &["epochs", "st.csv", "--min-wear-h", "nan"],
        &["--min-wear-h"]
    ));
    assert!(!case(
        d,
        &["motion", "tnan.csv", "--acc-offset", "NaN,0,0"],
        &["--acc-offset"]
    ));
}

#[test]
fn counts_that_set_the_work_are_capped_and_allow_large_raises_the_cap() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut t = String::from("x,y\n");
    for (x, y) in [(1, 2), (2, 1), (3, 4), (4, 3), (5, 5)] {
        t.push_str(&format!("{x},{y}\n"));
    }
    std::fs::write(d.join("five.csv"), t).unwrap();
    let args = [
        "stats",
        "spearman",
        "five.csv",
        "--x",
        "x",
        "--y",
        "y",
        "--permutations",
    ];
    let huge = [&args[..], &["18446744073709551615"]].concat();
    assert!(!case(d, &huge, &["--permutations", "--allow-large"]));
    let over = [&args[..], &["20000000"]].concat();
    assert!(!case(
        d,
        &over,
        &["--permutations", "--allow-large raises it to 1e9"]
    ));
    // Five rows are permuted exactly, so the larger count costs nothing.
    let allowed = [&over[..], &["--allow-large"]].concat();
    assert!(case(d, &allowed, &[]));
    assert!(!case(
        d,
        &["synth", "cohort", "--n", "100000000", "--out-dir", "c"],
        &["--n", "--allow-large"]
    ));
}
