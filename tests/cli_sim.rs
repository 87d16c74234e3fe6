//! `vestib simulate`, `vestib replay` and `vestib convergence` end to end.

use crate::util::{recording, run_vestib, workspace_root};

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn replay_the_bundled_recordings() {
    let dir = tempfile::tempdir().unwrap();
    for (name, method) in [
        ("flexion-extension.csv", "pendulum"),
        ("epley-right.csv", "auto"),
    ] {
        let out = dir.path().join(name);
        let o = run_vestib(
            dir.path(),
            &[
                "replay",
                recording(name).to_str().unwrap(),
                "--method",
                method,
                "--out",
                out.to_str().unwrap(),
            ],
        );
        assert!(o.status.success(), "{name}: {}", text(&o.stderr));
        let s = text(&o.stdout);
        assert!(
            s.contains("cupula responses") && s.contains("right-posterior"),
            "{s}"
        );
        for f in ["canals.csv", "summary.json", "cupula.png", "events.csv"] {
            assert!(out.join(f).exists(), "{name}: {f}");
        }
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(j["canals"].as_array().unwrap().len(), 6);
    }
    // The flexion-extension is a pitch in the sagittal plane: the vertical canals see
    // it, the horizontal canals (normals near the head's z axis) much less.
    let j: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("flexion-extension.csv/summary.json")).unwrap(),
    )
    .unwrap();
    let peak = |c: &str| {
        j["canals"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| x["canal"] == c)
            .unwrap()["peak_pl"]
            .as_f64()
            .unwrap()
            .abs()
    };
    assert!(
        peak("right-anterior") > 3.0 * peak("right-horizontal"),
        "{j}"
    );
}

#[test]
fn replay_with_a_scene_tracks_otoconia() {
    let dir = tempfile::tempdir().unwrap();
    let scene = workspace_root().join("sim/scenes/epley-right-posterior.toml");
    let o = run_vestib(
        dir.path(),
        &[
            "replay",
            recording("epley-right.csv").to_str().unwrap(),
            "--scene",
            scene.to_str().unwrap(),
            "--out",
            "r",
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let j: serde_json::Value = serde_json::from_str(&text(&o.stdout)).unwrap();
    assert_eq!(j["otoconia"].as_array().unwrap().len(), 2);
    assert!(
        dir.path().join("r/otoconia.png").exists() && dir.path().join("r/otoconia.csv").exists()
    );
    // The text: every canal's positional response or why there is none, and one
    // verdict per otoconium, each agreeing with summary.json.
    let o = run_vestib(
        dir.path(),
        &[
            "replay",
            recording("epley-right.csv").to_str().unwrap(),
            "--scene",
            scene.to_str().unwrap(),
            "--out",
            "r2",
        ],
    );
    let out = text(&o.stdout);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let lines: Vec<&str> = out.lines().collect();
    for c in j["canals"].as_array().unwrap() {
        let name = c["canal"].as_str().unwrap();
        let at = lines
            .iter()
            .position(|l| l.trim_start().starts_with(&format!("{name} ")))
            .unwrap_or_else(|| panic!("no line for {name}: {out}"));
        let next = lines[at + 1].trim_start();
        if c["positional_response"].is_null() {
            let share = c["otoconia_peak_pl"].as_f64().unwrap();
            assert!(
                next.starts_with(&format!(
                    "no positional response: the otoconia's share peaks at {share:+.2} pL (threshold 30 pL)"
                )),
                "{name}: {next}"
            );
        } else {
            let latency = c["positional_response"]["latency_s"].as_f64().unwrap();
            assert!(
                next.starts_with(&format!(
                    "positional response while still: latency {latency:.1} s"
                )),
                "{name}: {next}"
            );
        }
    }
    for o in j["otoconia"].as_array().unwrap() {
        let line = format!(
            "otoconium {}: {}",
            o["id"].as_u64().unwrap(),
            o["verdict"].as_str().unwrap()
        );
        assert!(lines.contains(&line.as_str()), "{line}: {out}");
    }
}

#[test]
fn simulate_a_scene_and_bad_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let scene = workspace_root().join("sim/scenes/bbq-roll-right-horizontal.toml");
    let o = run_vestib(
        dir.path(),
        &["simulate", scene.to_str().unwrap(), "--out", "bbq"],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("(repositioned)"),
        "{}",
        text(&o.stdout)
    );
    // One verdict line per otoconium, as a clinician would say it, text and JSON.
    assert!(
        text(&o.stdout).contains("otoconium 0: repositioned into the right utricle at "),
        "{}",
        text(&o.stdout)
    );
    let dh = workspace_root().join("sim/scenes/dix-hallpike-right-posterior.toml");
    let o = run_vestib(
        dir.path(),
        &["simulate", dh.to_str().unwrap(), "--out", "dh", "--json"],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let j: serde_json::Value = serde_json::from_str(&text(&o.stdout)).unwrap();
    let v = j["otoconia"][0]["verdict"].as_str().unwrap();
    assert!(
        v.starts_with("still in the right-posterior canal, ")
            && v.ends_with("mm from the cupula (not cleared)"),
        "{v}"
    );
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[scene]\nname = \"x\"\n[labyrinth]\ncanals = [\"both\"]\nspeed = 3\n[motion]\nkind = \"profile\"\n").unwrap();
    let o = run_vestib(dir.path(), &["simulate", bad.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(
        e.contains("bad.toml") && e.contains("unknown field `speed`") && e.contains("line 5"),
        "{e}"
    );
    let o = run_vestib(
        dir.path(),
        &[
            "simulate",
            scene.to_str().unwrap(),
            "--integrator",
            "rk4",
            "--dt-s",
            "0.05",
            "--out",
            "x",
        ],
    );
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("unstable"), "{}", text(&o.stderr));
}

#[test]
fn convergence_shows_the_orders() {
    let dir = tempfile::tempdir().unwrap();
    let scene = workspace_root().join("sim/scenes/sine-horizontal.toml");
    let o = run_vestib(
        dir.path(),
        &[
            "convergence",
            scene.to_str().unwrap(),
            "--levels",
            "4",
            "--dt-max-s",
            "0.008",
            "--out",
            "c",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = text(&o.stdout);
    let order = |name: &str| -> f64 {
        s.lines()
            .rfind(|l| l.starts_with(name))
            .unwrap()
            .split_whitespace()
            .last()
            .unwrap()
            .parse()
            .unwrap()
    };
    assert!((order("exponential") - 2.0).abs() < 0.3, "{s}");
    assert!((order("tr-bdf2") - 2.0).abs() < 0.3, "{s}");
    assert!((order("rk4") - 4.0).abs() < 0.6, "{s}");
    assert!(dir.path().join("c/convergence.png").exists());
}
