//! `vestib stream` against `vestib emulate` over pseudo-terminals, end to end.
//!
//! The emulator plays a recording as a sensor would and writes the truth of what it
//! sent: each sample's sequence number and values, and whether it can arrive intact
//! (none of its bytes damaged, nor the delimiter before it, and not lost with a dropped
//! connection). The invariants: every intact sample is in `stream`'s recording exactly
//! once, in order, with the same text (so the same bits); every recorded sample is one
//! the emulator sent; the counters account for the rest. The tests share the machine's
//! pseudo-terminals and run one at a time.

use crate::util::{recording, run_vestib, vestib_bin, workspace_root};
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdout, Command, Output, Stdio};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// One test at a time: they create and close pseudo-terminals and time their runs.
fn serial() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A 60 s, 200 Hz recording in g and deg/s in `dir` (an Epley with 15 s holds,
/// 6-axis, with sensor noise).
fn sixty_seconds(dir: &Path) -> PathBuf {
    let out = dir.join("epley-60s.csv");
    let o = run_vestib(
        dir,
        &[
            "synth",
            "maneuver",
            "epley",
            "--acc-unit",
            "g",
            "--gyro",
            "--hold-s",
            "15.25",
            "--noise-g",
            "0.005",
            "--gyro-noise-dps",
            "0.1",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    out
}

/// A running `vestib emulate --pty`; killed if the test fails before it ends.
struct Emulator {
    child: Option<Child>,
    stdout: BufReader<ChildStdout>,
    /// The slave path it printed first.
    slave: String,
}

impl Emulator {
    fn start(dir: &Path, args: &[&str]) -> Self {
        let mut child = Command::new(vestib_bin())
            .arg("emulate")
            .args(args)
            .args(["--pty", "--json"])
            .current_dir(dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start vestib emulate");
        let mut stdout = BufReader::new(child.stdout.take().unwrap());
        let mut slave = String::new();
        stdout.read_line(&mut slave).unwrap();
        let slave = slave.trim().to_string();
        assert!(slave.starts_with("/dev/"), "first line: {slave:?}");
        Self {
            child: Some(child),
            stdout,
            slave,
        }
    }

    /// Waits for the end; its report.
    fn finish(mut self) -> serde_json::Value {
        let mut child = self.child.take().unwrap();
        let mut rest = String::new();
        self.stdout.read_to_string(&mut rest).unwrap();
        let mut err = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        let status = child.wait().unwrap();
        assert!(status.success(), "emulate failed: {err}");
        eprintln!("emulate: {err}{rest}");
        serde_json::from_str(rest.trim()).unwrap_or_else(|e| panic!("{e}: {rest:?}"))
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        if let Some(c) = self.child.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// Runs `vestib stream ARGS --json`: its output and report.
fn stream(dir: &Path, args: &[&str]) -> (Output, serde_json::Value) {
    let mut all = vec!["stream"];
    all.extend_from_slice(args);
    all.push("--json");
    let o = run_vestib(dir, &all);
    assert!(
        o.status.success(),
        "stream failed: {}{}",
        text(&o.stdout),
        text(&o.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    eprintln!("stream: {report}");
    (o, report)
}

/// One sample as the truth file has it.
#[derive(Debug)]
struct Sent {
    seq: u64,
    /// `t_s,ax,ay,az[,gx,gy,gz]` as sent.
    values: String,
    intact: bool,
    lost: bool,
    connection: u64,
}

fn read_truth(path: &Path) -> Vec<Sent> {
    let t = std::fs::read_to_string(path).unwrap();
    let mut lines = t.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let n_values = header.iter().position(|h| *h == "intact").unwrap() - 1;
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Sent {
                seq: f[0].parse().unwrap(),
                values: f[1..=n_values].join(","),
                intact: f[n_values + 1] == "1",
                lost: f[n_values + 4] == "1",
                connection: f[n_values + 5].parse().unwrap(),
            }
        })
        .collect()
}

/// The sample lines of a vestib recording, as written.
fn recorded_lines(path: &Path) -> Vec<String> {
    let t = std::fs::read_to_string(path).unwrap();
    assert!(
        t.starts_with("# vestib-recording v1\n"),
        "{}",
        &t[..t.len().min(200)]
    );
    t.lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(str::to_string)
        .collect()
}

/// The truth index of each recorded line; panics on a line that was never sent.
fn match_recorded(truth: &[Sent], recorded: &[String]) -> Vec<usize> {
    let index: std::collections::HashMap<&str, usize> = truth
        .iter()
        .enumerate()
        .map(|(i, s)| (s.values.as_str(), i))
        .collect();
    recorded
        .iter()
        .map(|l| {
            *index
                .get(l.as_str())
                .unwrap_or_else(|| panic!("recorded a sample that was never sent: {l}"))
        })
        .collect()
}

fn u(v: &serde_json::Value, key: &str) -> u64 {
    v[key]
        .as_u64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

#[test]
fn frames_with_damage_every_intact_sample_once_in_order() {
    let _guard = serial();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let rec = sixty_seconds(d);
    let rec = rec.to_str().unwrap();
    let truth = d.join("truth.csv");
    let live = d.join("live.csv");
    let emu = Emulator::start(
        d,
        &[
            "--recording",
            rec,
            "--protocol",
            "frame",
            "--rate-x",
            "0",
            "--corrupt",
            "0.001",
            "--seed",
            "3",
            "--repeat-every",
            "97",
            "--truth",
            truth.to_str().unwrap(),
        ],
    );
    let (_, r) = stream(
        d,
        &[
            &emu.slave,
            "--record",
            live.to_str().unwrap(),
            "--idle-timeout-s",
            "2",
        ],
    );
    let e = emu.finish();
    let sent = read_truth(&truth);
    assert_eq!(sent.len(), 11_951, "60 s at 200 Hz");
    assert_eq!(u(&e, "samples_sent"), 11_951);
    let recorded = recorded_lines(&live);
    let idx = match_recorded(&sent, &recorded);

    // Every intact sample exactly once, in order, bit-equal (same shortest text).
    let intact: Vec<usize> = (0..sent.len()).filter(|&i| sent[i].intact).collect();
    assert_eq!(idx, intact);
    assert_eq!(u(&e, "samples_intact") as usize, intact.len());
    let damaged = sent.len() - intact.len();
    assert!(
        damaged > 100,
        "0.1 % of ~550 000 bytes damaged: {damaged} samples"
    );

    // The counters account for it: the damaged samples are the frames missing by
    // sequence number, each damaged record was counted as bad, repeats were dropped.
    assert_eq!(u(&r, "samples") as usize, intact.len());
    assert_eq!(u(&r, "recorded") as usize, intact.len());
    let (first, last) = (sent[intact[0]].seq, sent[*intact.last().unwrap()].seq);
    assert_eq!(
        u(&r, "missing_by_seq"),
        last - first + 1 - intact.len() as u64
    );
    let bad = u(&r, "corrupted") + u(&r, "too_long");
    assert!(u(&r, "crc_errors") > 0);
    // A flipped or dropped byte spoils at most two packets (a stray 0x00 splits one),
    // and a lost delimiter joins two records into one bad packet.
    // Stray text lines between frames are counted as stray, not as bad frames (all
    // but the few a flipped byte spoiled).
    let stray = u(&e, "stray_lines");
    let seen_stray = u(&r, "stray");
    assert!(
        stray > 0 && seen_stray <= stray && seen_stray * 10 >= stray * 9,
        "{seen_stray} of {stray} stray lines"
    );
    assert!(
        bad + seen_stray >= (damaged as u64 + stray) / 2,
        "{bad} bad for {damaged} damaged"
    );
    assert!(
        bad <= damaged as u64 + (stray - seen_stray) + u(&e, "bytes_corrupted"),
        "{bad} bad for {damaged} damaged"
    );
    assert!(u(&e, "repeats") > 100);
    assert!(u(&r, "duplicates") > 0 && u(&r, "duplicates") <= u(&e, "repeats"));
    assert_eq!(u(&r, "bytes"), u(&e, "bytes"));
    assert_eq!(u(&r, "reconnects"), 0);
    assert_eq!(r["stop"], "idle_timeout");
}

#[test]
fn dropped_connection_is_reopened_through_the_link() {
    let _guard = serial();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let rec = sixty_seconds(d);
    let rec = rec.to_str().unwrap();
    let truth = d.join("truth.csv");
    let live = d.join("live.csv");
    let link = d.join("imu");
    // 60 s at 20 x: 3 s of sending, dropped after 1 s, back 1 s later.
    let emu = Emulator::start(
        d,
        &[
            "--recording",
            rec,
            "--rate-x",
            "20",
            "--corrupt",
            "0.001",
            "--link",
            link.to_str().unwrap(),
            "--disconnect-after-s",
            "1",
            "--reconnect-after-s",
            "1",
            "--truth",
            truth.to_str().unwrap(),
        ],
    );
    let started = Instant::now();
    assert_eq!(
        std::fs::read_link(&link).unwrap().to_str().unwrap(),
        emu.slave
    );
    let reader = Command::new(vestib_bin())
        .args(["stream", link.to_str().unwrap(), "--record"])
        .arg(&live)
        .args(["--idle-timeout-s", "3", "--json"])
        .current_dir(d)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The reader stalls from 0.3 s to 1.6 s (SIGSTOP), so that when the emulator drops
    // the pair at 1 s it still holds samples nobody read: they die with it.
    let signal = |sig: &str| {
        let ok = Command::new("kill")
            .args([sig, &reader.id().to_string()])
            .status()
            .unwrap()
            .success();
        assert!(ok, "kill {sig}");
    };
    std::thread::sleep(Duration::from_millis(300).saturating_sub(started.elapsed()));
    signal("-STOP");
    let stopped_at = started.elapsed();
    std::thread::sleep(Duration::from_millis(1600).saturating_sub(started.elapsed()));
    signal("-CONT");
    let o = reader.wait_with_output().unwrap();
    assert!(o.status.success(), "stream failed: {}", text(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    eprintln!("stream: {r}");
    let e = emu.finish();
    assert!(!link.exists(), "the link is removed at the end");
    let sent = read_truth(&truth);
    let recorded = recorded_lines(&live);
    let idx = match_recorded(&sent, &recorded);
    assert_eq!(u(&r, "reconnects"), 1);
    assert_eq!(u(&e, "disconnects"), 1);
    assert!(
        sent.iter().any(|s| s.connection == 1),
        "samples after the reconnect"
    );

    // Once each, in order.
    assert!(idx.windows(2).all(|w| w[0] < w[1]), "in order, no repeats");
    // Every intact sample arrived; any other one recorded is one the emulator counted
    // as lost only because it raced the reader for the last bytes of the dying pair.
    let got: std::collections::HashSet<usize> = idx.iter().copied().collect();
    for (i, s) in sent.iter().enumerate() {
        if s.intact {
            assert!(got.contains(&i), "intact sample {} not recorded", s.seq);
        }
    }
    for &i in &idx {
        assert!(
            sent[i].intact || (sent[i].lost && sent[i].connection == 0),
            "{:?}",
            sent[i]
        );
    }
    // The samples lost in the dying pair are gaps in the frame numbering, with the
    // damaged ones.
    let lost = sent.iter().filter(|s| s.lost).count() as u64;
    assert_eq!(u(&e, "lost_at_disconnect"), lost);
    let (first, last) = (sent[idx[0]].seq, sent[*idx.last().unwrap()].seq);
    assert_eq!(
        u(&r, "missing_by_seq"),
        last - first + 1 - recorded.len() as u64
    );
    eprintln!(
        "lost with the connection: {lost} samples; recorded {} of {}",
        recorded.len(),
        sent.len()
    );
    if stopped_at < Duration::from_millis(900) {
        assert!(
            lost > 100,
            "the stalled reader left samples in the dropped pair"
        );
        assert!(u(&r, "seq_gaps") > 0);
    }
    let notes = std::fs::read_to_string(&live).unwrap();
    assert!(
        notes.contains("\n# reconnect 1: "),
        "noted in the recording"
    );
}

#[test]
fn csv_lines_with_stray_text_and_a_header() {
    let _guard = serial();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let truth = d.join("truth.csv");
    let live = d.join("live.csv");
    let rec = recording("epley-right.csv");
    let emu = Emulator::start(
        d,
        &[
            "--recording",
            rec.to_str().unwrap(),
            "--protocol",
            "csv",
            "--rate-x",
            "0",
            "--stray-every",
            "50",
            "--truth",
            truth.to_str().unwrap(),
        ],
    );
    let (_, r) = stream(
        d,
        &[
            &emu.slave,
            "--protocol",
            "csv",
            "--acc-unit",
            "g",
            "--gyro-unit",
            "deg/s",
            "--record",
            live.to_str().unwrap(),
            "--idle-timeout-s",
            "1.5",
        ],
    );
    let e = emu.finish();
    let sent = read_truth(&truth);
    assert_eq!(sent.len(), 3801);
    let recorded = recorded_lines(&live);
    let idx = match_recorded(&sent, &recorded);
    assert_eq!(idx, (0..sent.len()).collect::<Vec<_>>());
    // The CSV line is the recording's own text: f64 shortest round trip both ways.
    let original = recorded_lines(&rec);
    assert_eq!(recorded, original);
    assert_eq!(u(&r, "stray"), u(&e, "stray_lines"));
    assert_eq!(u(&e, "stray_lines"), 3801 / 50);
    assert_eq!(u(&r, "headers"), 1);
    assert_eq!((u(&r, "corrupted"), u(&r, "too_long")), (0, 0));
    assert_eq!(u(&r, "samples"), 3801);

    // The live recording replays to the same summary as the source recording: every
    // canal's peak and positional response, every otoconium's path and events.
    let scene = workspace_root().join("sim/scenes/epley-right-posterior.toml");
    let summary = |input: &Path, out: &str| -> serde_json::Value {
        let o = run_vestib(
            d,
            &[
                "replay",
                input.to_str().unwrap(),
                "--scene",
                scene.to_str().unwrap(),
                "--out",
                d.join(out).to_str().unwrap(),
            ],
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
        let mut v: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(d.join(out).join("summary.json")).unwrap(),
        )
        .unwrap();
        let m = v.as_object_mut().unwrap();
        m.remove("wall_time_s");
        m.remove("real_time_factor");
        v
    };
    let (a, b) = (
        summary(&rec, "replay-source"),
        summary(&live, "replay-live"),
    );
    assert!(a["canals"].as_array().is_some_and(|c| c.len() == 6), "{a}");
    assert_eq!(
        a, b,
        "replay of the live recording differs from the source's"
    );
}

#[test]
fn garbage_only_ends_by_idle_timeout_with_counters() {
    let _guard = serial();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let garbage = d.join("garbage.bin");
    // Deterministic noise (xorshift), 20 kB.
    let mut x = 0x9E37_79B9_7F4A_7C15u64;
    let bytes: Vec<u8> = (0..20_000)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 24) as u8
        })
        .collect();
    std::fs::write(&garbage, &bytes).unwrap();
    for protocol in ["frame", "csv"] {
        let emu = Emulator::start(
            d,
            &[
                "--recording",
                garbage.to_str().unwrap(),
                "--protocol",
                "raw",
                "--rate-x",
                "0",
            ],
        );
        let started = std::time::Instant::now();
        let (_, r) = stream(
            d,
            &[&emu.slave, "--protocol", protocol, "--idle-timeout-s", "1"],
        );
        let e = emu.finish();
        assert!(started.elapsed().as_secs_f64() < 10.0);
        assert_eq!(r["stop"], "idle_timeout", "{protocol}");
        assert_eq!(u(&r, "samples"), 0, "{protocol}");
        assert_eq!(u(&r, "bytes"), bytes.len() as u64, "{protocol}");
        assert_eq!(u(&e, "bytes"), bytes.len() as u64);
        let noticed = u(&r, "corrupted") + u(&r, "too_long") + u(&r, "stray");
        assert!(noticed > 10, "{protocol}: {r}");
    }
}

#[test]
fn recording_written_live_replays_unchanged() {
    let _guard = serial();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let live = d.join("live.csv");
    let scene = workspace_root().join("sim/scenes/epley-right-posterior.toml");
    let emu = Emulator::start(
        d,
        &[
            "--recording",
            recording("epley-right.csv").to_str().unwrap(),
            "--rate-x",
            "0",
        ],
    );
    let (_, r) = stream(
        d,
        &[
            &emu.slave,
            "--record",
            live.to_str().unwrap(),
            "--scene",
            scene.to_str().unwrap(),
            "--max-samples",
            "3000",
            "--idle-timeout-s",
            "5",
        ],
    );
    drop(emu);
    assert_eq!(r["stop"], "max_samples");
    assert_eq!(u(&r, "samples"), 3000);
    assert!(r["canal_error"].is_null(), "{r}");
    let o = run_vestib(
        d,
        &[
            "replay",
            live.to_str().unwrap(),
            "--scene",
            scene.to_str().unwrap(),
            "--out",
            d.join("replay").to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = text(&o.stdout);
    assert!(
        s.contains("head motion by fusion (3000 samples, 15.0 s)"),
        "{s}"
    );
    assert!(d.join("replay/summary.json").exists());
}

/// A stream whose emulator finishes is not a failure: with the default idle timeout
/// (10 s) `vestib stream` ends with exit 0 and its counters, saying the port went away;
/// only `--reconnect-timeout-s` passing first is an error.
#[test]
fn a_finished_emulator_ends_the_stream_normally() {
    let _guard = serial();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let rec = recording("epley-right.csv");
    let emu = Emulator::start(d, &["--recording", rec.to_str().unwrap(), "--rate-x", "0"]);
    let slave = emu.slave.clone();
    let o = run_vestib(d, &["stream", &slave]);
    let e = emu.finish();
    let out = text(&o.stdout);
    assert!(o.status.success(), "{out}{}", text(&o.stderr));
    assert!(
        out.contains("stopped: no intact sample for 10 s (--idle-timeout-s)"),
        "{out}"
    );
    assert!(out.contains("had gone away"), "{out}");
    let sent = u(&e, "samples_intact");
    assert!(
        out.contains(&format!("samples      {sent} intact")),
        "{out}"
    );
    // A port that stays away past a shorter --reconnect-timeout-s is the error.
    let emu = Emulator::start(d, &["--recording", rec.to_str().unwrap(), "--rate-x", "0"]);
    let slave = emu.slave.clone();
    let o = run_vestib(d, &["stream", &slave, "--reconnect-timeout-s", "1"]);
    emu.finish();
    assert!(!o.status.success(), "{}", text(&o.stdout));
    assert!(
        text(&o.stdout).contains("did not come back within 1 s"),
        "{}",
        text(&o.stdout)
    );
}

/// A canal CSV as (header, rows of numbers).
fn canal_table(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// The one sign convention: `vestib stream --scene --canals-out` and `vestib replay`
/// of the same recording give the same canals, column for column (excitation-signed
/// volume, apex, equivalent velocity), to 1e-6, with a gyroscope (rates from it) and
/// without (rates from the change of tilt to the next sample, as in a replay).
#[test]
fn live_canals_equal_the_replay_of_the_same_recording() {
    let _guard = serial();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (name, gyro) in [("six-axis", true), ("acc-only", false)] {
        let rec = d.join(format!("{name}.csv"));
        let mut args = vec![
            "synth",
            "maneuver",
            "epley",
            "--acc-unit",
            "g",
            "--hold-s",
            "2",
            "--noise-g",
            "0.005",
            "--out",
        ];
        args.push(rec.to_str().unwrap());
        if gyro {
            args.extend(["--gyro", "--gyro-noise-dps", "0.1"]);
        }
        let o = run_vestib(d, &args);
        assert!(o.status.success(), "{}", text(&o.stderr));
        // The scene steps at the recording's 5 ms, so both runs step on one grid.
        let scene = d.join(format!("{name}.toml"));
        std::fs::write(
            &scene,
            format!(
                "[scene]\nname = \"live-vs-replay\"\nduration_s = 1\ndt_s = 0.005\n\
                 output_every_s = 0.005\n[labyrinth]\ncanals = [\"both\"]\n\
                 [[otoconia]]\ncanal = \"right-posterior\"\nradius_um = 10\n\
                 [motion]\nkind = \"recording\"\npath = \"{name}.csv\"\n"
            ),
        )
        .unwrap();
        let out = d.join(format!("replay-{name}"));
        let o = run_vestib(
            d,
            &[
                "replay",
                rec.to_str().unwrap(),
                "--scene",
                scene.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
        let live = d.join(format!("live-{name}.csv"));
        let emu = Emulator::start(d, &["--recording", rec.to_str().unwrap(), "--rate-x", "0"]);
        let (_, r) = stream(
            d,
            &[
                &emu.slave,
                "--scene",
                scene.to_str().unwrap(),
                "--canals-out",
                live.to_str().unwrap(),
                "--idle-timeout-s",
                "1.5",
            ],
        );
        emu.finish();
        assert_eq!(r["stop"], "idle_timeout", "{name}");
        assert!(r["canal_error"].is_null(), "{r}");
        let (h_live, live) = canal_table(&live);
        let (h_replay, replay) = canal_table(&out.join("canals.csv"));
        assert_eq!(h_live, h_replay, "{name}");
        assert_eq!(h_live.len(), 2 + 6 * 3, "{name}: six canals");
        assert_eq!(live.len(), replay.len(), "{name}: one row per sample");
        assert!(live.len() > 3000, "{name}: {} rows", live.len());
        let mut peak = 0.0f64;
        for (i, (a, b)) in live.iter().zip(&replay).enumerate() {
            assert!(
                (a[0] - b[0]).abs() < 1e-9,
                "{name} row {i}: t {} vs {}",
                a[0],
                b[0]
            );
            for k in 2..a.len() {
                assert!(
                    (a[k] - b[k]).abs() <= 1e-6,
                    "{name} row {i} {}: live {} replay {}",
                    h_live[k],
                    a[k],
                    b[k]
                );
                peak = peak.max(b[k].abs());
            }
        }
        // The runs did something: the Epley moves tens of pL.
        assert!(peak > 50.0, "{name}: largest value {peak}");
    }
}

#[test]
fn ports_lists_or_says_none() {
    let o = run_vestib(Path::new("."), &["ports"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = text(&o.stdout);
    assert!(
        s.starts_with("no serial ports found") || s.starts_with("/dev/") || s.starts_with("COM"),
        "{s}"
    );
    let o = run_vestib(Path::new("."), &["ports", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for p in v.as_array().unwrap() {
        assert!(p["path"].is_string() && p["kind"].is_string(), "{p}");
    }
}

#[test]
fn bad_ports_and_arguments_are_explained() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_vestib(
        dir.path(),
        &["stream", "/dev/no-such-port", "--idle-timeout-s", "1"],
    );
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(
        e.contains("cannot open /dev/no-such-port") && e.contains("vestib ports"),
        "{e}"
    );
    let rec = recording("epley-right.csv");
    let o = run_vestib(
        dir.path(),
        &["emulate", "--recording", rec.to_str().unwrap()],
    );
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("--pty"), "{}", text(&o.stderr));
    let o = run_vestib(
        dir.path(),
        &[
            "emulate",
            "--pty",
            "--recording",
            rec.to_str().unwrap(),
            "--rate-x=-1",
        ],
    );
    assert!(
        text(&o.stderr).contains("--rate-x -1"),
        "{}",
        text(&o.stderr)
    );
}

/// `vestib stream` checks the first seconds against the declared units before it
/// records: a unit flag the data do not fit stops it with the unit they fit and leaves
/// no recording; `--force-unit` streams and records with a warning.
#[test]
fn a_stream_whose_data_contradict_its_units_is_not_recorded() {
    let _guard = serial();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let rec = sixty_seconds(d);
    for force in [false, true] {
        let emu = Emulator::start(d, &["--recording", rec.to_str().unwrap(), "--rate-x", "0"]);
        let live = d.join(format!("live-{force}.csv"));
        let mut args = vec![
            "stream".to_string(),
            emu.slave.clone(),
            "--acc-unit".into(),
            "m/s2".into(),
            "--record".into(),
            live.to_str().unwrap().into(),
            "--idle-timeout-s".into(),
            "2".into(),
            "--json".into(),
        ];
        if force {
            args.push("--force-unit".into());
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = run_vestib(d, &args);
        drop(emu);
        let e = text(&o.stderr);
        if force {
            assert!(o.status.success(), "{e}");
            assert!(e.contains("warning") && e.contains("--acc-unit g"), "{e}");
            assert!(std::fs::read_to_string(&live)
                .unwrap()
                .contains("--force-unit"));
        } else {
            assert!(!o.status.success(), "{e}");
            assert!(
                e.contains("first 2 s") && e.contains("the data fit g: pass --acc-unit g"),
                "{e}"
            );
            assert!(!live.exists(), "a contradicting recording was left behind");
        }
    }
}
