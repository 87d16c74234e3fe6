//! The clinician's picture through the binary: the predicted positional nystagmus of
//! `vestib simulate` (summary.json `nystagmus`, the text, eye.csv, eye.png) against the
//! clinical picture of posterior-canal BPPV (Bhattacharyya et al. 2017, the clinical
//! practice guideline): the Dix-Hallpike toward the affected ear gives an upbeating
//! nystagmus, torsional toward the lower (affected) ear, after a latency, lasting under
//! a minute, and it reverses on sitting up; the other side mirrors it.

use crate::util::{run_vestib, workspace_root};
use serde_json::Value;

/// The bundled right Dix-Hallpike scene with five otoconia (one is below the 2 deg/s a
/// clinician sees) and 40 s sitting before and after, mirrored for `side = "left"`.
fn dix_hallpike(dir: &std::path::Path, side: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(
        workspace_root().join("sim/scenes/dix-hallpike-right-posterior.toml"),
    )
    .unwrap()
    .replace("radius_um = 7.5", "radius_um = 7.5\ncount = 5")
    .replace(
        "side = \"right\"",
        &format!("side = \"{side}\"\nsettle_s = 40"),
    )
    .replace("canals = [\"right\"]", &format!("canals = [\"{side}\"]"))
    .replace("right-posterior\"\n", &format!("{side}-posterior\"\n"));
    let p = dir.join(format!("dh-{side}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn posterior_canalithiasis_in_the_dix_hallpike_beats_up_and_toward_the_lower_ear() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (side, other) in [("right", "left"), ("left", "right")] {
        let scene = dix_hallpike(d, side);
        let out = d.join(format!("out-{side}"));
        let o = run_vestib(
            d,
            &[
                "simulate",
                scene.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--json",
            ],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s: Value = serde_json::from_slice(&o.stdout).unwrap();
        let episodes = s["nystagmus"].as_array().unwrap();
        assert_eq!(episodes.len(), 2, "{side}: {episodes:#?}");
        // Lying in the Dix-Hallpike position (the head still from about 43 s).
        let lying = &episodes[0];
        assert_eq!(lying["fast_phase"]["vertical"], "up", "{side}: {lying}");
        assert_eq!(lying["fast_phase"]["torsional"], side, "{side}: {lying}");
        let latency = lying["latency_s"].as_f64().unwrap();
        assert!((0.5..10.0).contains(&latency), "{side}: latency {latency}");
        let duration = lying["duration_s"].as_f64().unwrap();
        assert!(duration > 10.0 && duration < 60.0, "{side}: {duration} s");
        let peak = lying["peak_spv_deg_s"].as_f64().unwrap();
        assert!(peak > 3.0 && peak < 60.0, "{side}: peak {peak} deg/s");
        // The affected ear is the lower one: gravity points toward it in the head.
        let gy = lying["gravity_in_head"][1].as_f64().unwrap();
        assert!(
            if side == "right" { gy < -0.5 } else { gy > 0.5 },
            "{side}: gravity {}",
            lying["gravity_in_head"]
        );
        // Sitting up: the otoconia fall back toward the cupula and the nystagmus
        // reverses.
        let sitting = &episodes[1];
        assert!(sitting["start_s"].as_f64().unwrap() > lying["end_s"].as_f64().unwrap());
        assert_eq!(
            sitting["fast_phase"]["vertical"], "down",
            "{side}: {sitting}"
        );
        assert_eq!(
            sitting["fast_phase"]["torsional"], other,
            "{side}: {sitting}"
        );
        // The text says it in words, and eye.csv holds the slow phase.
        let o = run_vestib(
            d,
            &[
                "simulate",
                scene.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
        );
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(
            text.contains("upbeating")
                && text.contains(&format!("torsional toward the {side} ear, latency")),
            "{text}"
        );
        let eye = std::fs::read_to_string(out.join("eye.csv")).unwrap();
        assert!(
            eye.starts_with("t_s,torsion_dps,vertical_dps,horizontal_dps,positional_torsion_dps")
        );
        // At the lying episode's peak, the positional slow phase in eye.csv is the
        // summary's (downward slow phase: + vertical).
        let t_peak = lying["peak_t_s"].as_f64().unwrap();
        let row: Vec<f64> = eye
            .lines()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .map(|c| c.parse().unwrap_or(f64::NAN))
                    .collect::<Vec<f64>>()
            })
            .find(|r| (r[0] - t_peak).abs() < 1e-6)
            .unwrap();
        let want = lying["peak_slow_phase_dps"].as_array().unwrap();
        for k in 0..3 {
            assert!(
                (row[4 + k] - want[k].as_f64().unwrap()).abs() < 1e-4,
                "{row:?}"
            );
        }
        assert!(row[5] > 0.0, "slow phase down");
        assert!(out.join("eye.png").exists());
    }
}
