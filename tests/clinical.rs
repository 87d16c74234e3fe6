//! The bundled clinical scenes through the binary, against the clinical picture of
//! BPPV (Bhattacharyya et al. 2017, AAO-HNS guideline; von Brevern et al. 2015, the
//! Bárány Society criteria) and, for the Semont, the in vitro results of Obrist et al.
//! 2016 (Front Neurol 7:150). Every scene runs for the right ear as bundled and for the
//! left ear mirrored (`side = "left"`, the left canals): the result must mirror, up to
//! the measured left-right asymmetry of the canal planes (Della Santina et al. 2005).

use crate::util::{recording_body, run_vestib, workspace_root};
use serde_json::Value;
use std::path::Path;

/// The bundled scene `name`, for `side` (the right as bundled; the left mirrored:
/// every `right` canal, ear and side becomes `left`).
fn scene_text(name: &str, side: &str) -> String {
    let text = std::fs::read_to_string(workspace_root().join(format!("sim/scenes/{name}.toml")))
        .unwrap_or_else(|e| panic!("scene {name}: {e}"));
    if side == "right" {
        return text;
    }
    text.replace("\"right-", "\"left-")
        .replace("side = \"right\"", "side = \"left\"")
        .replace("canals = [\"right\"]", "canals = [\"left\"]")
}

/// `vestib simulate --json` on `text`; the summary.
fn simulate(dir: &Path, tag: &str, text: &str) -> Value {
    let scene = dir.join(format!("{tag}.toml"));
    std::fs::write(&scene, text).unwrap();
    let out = dir.join(format!("{tag}-out"));
    let o = run_vestib(
        dir,
        &[
            "simulate",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
    );
    assert!(
        o.status.success(),
        "{tag}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

fn run(dir: &Path, name: &str, side: &str) -> Value {
    simulate(dir, &format!("{name}-{side}"), &scene_text(name, side))
}

fn other(side: &str) -> &'static str {
    if side == "right" {
        "left"
    } else {
        "right"
    }
}

fn episodes(s: &Value) -> &Vec<Value> {
    s["nystagmus"].as_array().unwrap()
}

fn num(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
}

/// The ear gravity points toward in an episode (`gravity_in_head` y: + is left).
fn lower_ear(e: &Value) -> Option<&'static str> {
    let gy = e["gravity_in_head"][1].as_f64().unwrap();
    if gy < -0.5 {
        Some("right")
    } else if gy > 0.5 {
        Some("left")
    } else {
        None
    }
}

/// The strongest episode with the head turned so that `ear` is down.
fn strongest_with_ear_down<'a>(s: &'a Value, ear: &str) -> &'a Value {
    episodes(s)
        .iter()
        .filter(|e| lower_ear(e) == Some(ear))
        .max_by(|a, b| num(a, "peak_spv_deg_s").total_cmp(&num(b, "peak_spv_deg_s")))
        .unwrap_or_else(|| panic!("no episode with the {ear} ear down: {:#?}", episodes(s)))
}

/// Horizontal canalithiasis in the supine roll test: geotropic (fast phase toward the
/// lower ear) on both sides, stronger with the affected ear down (Ewald's second law:
/// the otoconia then move ampullopetally, exciting the canal).
#[test]
fn horizontal_canalithiasis_gives_geotropic_nystagmus_stronger_on_the_affected_side() {
    let dir = tempfile::tempdir().unwrap();
    for side in ["right", "left"] {
        let s = run(dir.path(), "supine-roll-right-horizontal", side);
        let affected = strongest_with_ear_down(&s, side);
        let healthy = strongest_with_ear_down(&s, other(side));
        for (e, ear) in [(affected, side), (healthy, other(side))] {
            assert_eq!(e["fast_phase"]["horizontal"], ear, "{side}: {e}");
            assert!(e["description"].as_str().unwrap().contains("(geotropic)"));
            let d = num(e, "duration_s");
            assert!(d > 10.0 && d < 60.0, "{side}: {d} s");
        }
        let (pa, ph) = (
            num(affected, "peak_spv_deg_s"),
            num(healthy, "peak_spv_deg_s"),
        );
        assert!(pa > ph, "{side}: affected {pa} vs healthy {ph} deg/s");
        assert!(pa > 3.0 && pa < 60.0, "{side}: {pa} deg/s");
    }
}

/// Horizontal cupulolithiasis: apogeotropic (fast phase toward the upper ear) on both
/// sides, persisting while the position is held (the 45-s hold of each side ends 1 s
/// before the head turns back), stronger with the healthy ear down.
#[test]
fn horizontal_cupulolithiasis_gives_persistent_apogeotropic_nystagmus() {
    let dir = tempfile::tempdir().unwrap();
    for side in ["right", "left"] {
        let s = run(
            dir.path(),
            "supine-roll-right-horizontal-cupulolithiasis",
            side,
        );
        let affected = strongest_with_ear_down(&s, side);
        let healthy = strongest_with_ear_down(&s, other(side));
        for (e, up) in [(affected, other(side)), (healthy, side)] {
            assert_eq!(e["fast_phase"]["horizontal"], up, "{side}: {e}");
            assert!(e["description"]
                .as_str()
                .unwrap()
                .contains("(apogeotropic)"));
            // Persistent: it lasts to the end of the hold, 30 s and more of 45.
            let d = num(e, "duration_s");
            assert!(d > 30.0, "{side}: {d} s: {e}");
        }
        // The supine roll's holds: turned to the affected side 64-109 s, to the
        // healthy side 171-216 s (settle 1, lie back 2, middle 60, turns 1 s).
        assert!((num(affected, "end_s") - 109.0).abs() < 1.5, "{affected}");
        assert!((num(healthy, "end_s") - 216.0).abs() < 1.5, "{healthy}");
        assert!(num(healthy, "peak_spv_deg_s") > num(affected, "peak_spv_deg_s"));
    }
}

/// The head yaw from supine (toward the right ear, deg) at which the right horizontal
/// canal's axis at arc length `s_m` is level: where the weight of otoconia attached
/// there has no component along the duct (the null of heavy-cupula nystagmus). Supine
/// with the head turned by phi puts gravity at (-cos phi, -sin phi, 0) in the head.
fn supine_null_yaw_deg(s_m: f64) -> f64 {
    use vestib_sim::geometry::{CanalDimensions, CanalId, Labyrinth};
    let lab = Labyrinth::new(CanalDimensions::default());
    let t = lab
        .canal(CanalId::parse("right-horizontal").unwrap())
        .tangent(s_m);
    // -cos(phi) t_x - sin(phi) t_y = 0, phi in (-90, 90] (nulls come 180 deg apart).
    let phi = (-t[0]).atan2(t[1]).to_degrees();
    if phi > 90.0 {
        phi - 180.0
    } else if phi <= -90.0 {
        phi + 180.0
    } else {
        phi
    }
}

/// Right horizontal cupulolithiasis held still in supine, the head turned `yaw_deg`
/// toward the right ear, `face` = the attachment; its summary.
fn supine_turned_heavy_cupula(dir: &Path, yaw_deg: f64, face: &str) -> Value {
    // Head -> earth: supine (pitch -90 deg about the head's y) then the head's own
    // yaw of -phi about its z (right ear down).
    let (h1, h2) = ((-45f64).to_radians(), (-yaw_deg / 2.0).to_radians());
    let q = [
        h1.cos() * h2.cos(),
        h1.sin() * h2.sin(),
        h2.cos() * h1.sin(),
        h1.cos() * h2.sin(),
    ];
    let text = format!(
        r#"[scene]
name = "heavy-cupula-{face}"
dt_s = 0.005
output_every_s = 0.05
duration_s = 40

[labyrinth]
canals = ["right"]

[[otoconia]]
canal = "right-horizontal"
radius_um = 30
count = 50
attached = true
attachment = "{face}"

[motion]
kind = "keyframes"
keys = [ {{ t_s = 0, quat = [{}, {}, {}, {}] }} ]
"#,
        q[0], q[1], q[2], q[3]
    );
    simulate(dir, &format!("heavy-cupula-{face}"), &text)
}

/// Heavy cupula: the null position, where the nystagmus stops and reverses, lies in
/// yaw from supine toward the affected ear (Hiruma et al. 2011, Auris Nasus Larynx
/// 38:46: 26.5 +- 11.6 deg; Ichijo 2016: 31.6 +- 22.4 deg). The model's lies on that
/// side but only 2.7 deg from supine: its horizontal ampulla's axis runs almost exactly
/// lateral (the canal placement in `geometry`), where the clinical null says about 25
/// deg off (BENCHMARKS.md). The face of the cupula the otoconia sit on moves the null
/// by about d / R each way, so held at the mid-plane's null the two faces beat in
/// opposite directions.
#[test]
fn the_heavy_cupulas_null_lies_toward_the_affected_ear_and_the_face_moves_it() {
    let null = supine_null_yaw_deg(0.0);
    assert!(
        null > 0.0 && null <= 26.5 + 11.6,
        "model null {null:.1} deg from supine toward the right ear"
    );
    let d = 50e-6 + 30e-6;
    let shift = supine_null_yaw_deg(d) - null;
    eprintln!("heavy-cupula null: mid-plane {null:.2} deg, canal face {shift:+.2} deg");
    assert!(shift.abs() > 0.5 && shift.abs() < 2.0, "{shift}");
    let dir = tempfile::tempdir().unwrap();
    let beat = |face: &str| {
        let s = supine_turned_heavy_cupula(dir.path(), null, face);
        let e = episodes(&s)
            .iter()
            .max_by(|a, b| num(a, "peak_spv_deg_s").total_cmp(&num(b, "peak_spv_deg_s")))
            .unwrap_or_else(|| panic!("{face}: no nystagmus at the mid-plane's null"))
            .clone();
        assert_eq!(
            s["otoconia"][0]["attachment"],
            format!("{face} side"),
            "{face}"
        );
        // Persistent: from the first seconds to the end of the 40 s.
        assert!(
            num(&e, "end_s") > 39.0 && num(&e, "duration_s") > 30.0,
            "{face}: {e}"
        );
        e["fast_phase"]["horizontal"].as_str().unwrap().to_string()
    };
    let (canal, utricular) = (beat("canal"), beat("utricular"));
    assert_ne!(canal, utricular);
}

/// Anterior canalithiasis, head hanging: downbeating, torsional toward the affected
/// ear, after a latency.
#[test]
fn anterior_canalithiasis_gives_downbeating_nystagmus() {
    let dir = tempfile::tempdir().unwrap();
    for side in ["right", "left"] {
        let s = run(dir.path(), "dix-hallpike-right-anterior", side);
        let e = episodes(&s)
            .first()
            .unwrap_or_else(|| panic!("{side}: no nystagmus"));
        assert_eq!(e["fast_phase"]["vertical"], "down", "{side}: {e}");
        assert_eq!(e["fast_phase"]["torsional"], side, "{side}: {e}");
        assert!(num(e, "latency_s") > 1.0, "{e}");
        assert!(num(e, "duration_s") < 60.0, "{e}");
    }
}

/// The treatment maneuvers clear their canals for both ears; the sham clears none.
#[test]
fn maneuvers_clear_their_canals_and_the_sham_does_not() {
    let dir = tempfile::tempdir().unwrap();
    for name in [
        "semont-right-posterior",
        "epley-right-posterior",
        "gufoni-right-horizontal",
        "bbq-roll-right-horizontal",
        "epley-thesis-19s",
    ] {
        for side in ["right", "left"] {
            let s = run(dir.path(), name, side);
            assert_eq!(s["clearance"].as_f64(), Some(1.0), "{name} {side}: {s:#}");
            for o in s["otoconia"].as_array().unwrap() {
                let v = o["verdict"].as_str().unwrap();
                assert!(v.contains(&format!("{side} utricle")), "{name} {side}: {v}");
            }
        }
    }
    for side in ["right", "left"] {
        let s = run(dir.path(), "sham-right", side);
        assert_eq!(s["clearance"].as_f64(), Some(0.0), "sham {side}");
    }
}

/// Obrist et al. 2016: without going below the horizontal the Semont does not
/// reposition, whatever the holds; 20 degrees below does with long enough holds, and
/// smaller particles need longer holds (they found about twice as long for 36 as for
/// 50 um; Stokes settling predicts (50/36)^2 = 1.9).
#[test]
fn the_semont_needs_the_head_below_the_horizontal_and_long_enough_holds() {
    let dir = tempfile::tempdir().unwrap();
    let base = scene_text("semont-right-posterior", "right");
    let with = |below: &str, hold: &str, radius: &str| {
        base.replace(
            "affected_below_deg = 20",
            &format!("affected_below_deg = {below}"),
        )
        .replace(
            "healthy_below_deg = 20",
            &format!("healthy_below_deg = {below}"),
        )
        .replace("hold_s = 45", &format!("hold_s = {hold}"))
        .replace("duration_s = 170", "duration_s = 260")
        .replace("radius_um = 10", &format!("radius_um = {radius}"))
        .replace("radius_um = 7.5", &format!("radius_um = {radius}"))
    };
    for hold in ["30", "60", "90"] {
        let s = simulate(dir.path(), &format!("flat-{hold}"), &with("0", hold, "10"));
        assert_eq!(s["clearance"].as_f64(), Some(0.0), "0 deg, {hold} s holds");
    }
    // The shortest hold (5-s grid) that clears, for two radii in the ratio 36:50.
    let shortest = |radius: &str| {
        (1..=20)
            .map(|k| 5 * k)
            .find(|h| {
                let s = simulate(
                    dir.path(),
                    &format!("r{radius}-{h}"),
                    &with("20", &h.to_string(), radius),
                );
                s["clearance"].as_f64() == Some(1.0)
            })
            .unwrap_or_else(|| panic!("{radius} um: no hold up to 100 s clears"))
    };
    let (small, large) = (shortest("7.2"), shortest("10"));
    let ratio = small as f64 / large as f64;
    assert!(
        (1.4..2.6).contains(&ratio),
        "{small} s vs {large} s: {ratio}"
    );
}

/// A population is a pure function of its seed; another seed draws another one.
#[test]
fn a_population_is_drawn_from_its_seed() {
    let dir = tempfile::tempdir().unwrap();
    let text = scene_text("dix-hallpike-right-posterior-population", "right");
    let radii = |s: &Value| -> Vec<f64> {
        s["otoconia"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| num(o, "radius_um"))
            .collect()
    };
    let a = simulate(dir.path(), "a", &text);
    let b = simulate(dir.path(), "b", &text);
    let c = simulate(dir.path(), "c", &text.replace("seed = 1", "seed = 2"));
    assert_eq!(radii(&a), radii(&b));
    assert_eq!(a["nystagmus"], b["nystagmus"]);
    assert_ne!(radii(&a), radii(&c));
    let r = radii(&a);
    assert_eq!(r.len(), 20);
    // Diameters within the published 3-30 um, spread over both decades' halves.
    assert!(r.iter().all(|r| (1.5..=15.0).contains(r)), "{r:?}");
    assert!(
        r.iter().any(|r| *r < 4.7) && r.iter().any(|r| *r > 4.8),
        "{r:?}"
    );
    // One upbeating, torsional nystagmus toward the right ear while lying.
    let e = &episodes(&a)[0];
    assert_eq!(e["fast_phase"]["vertical"], "up");
    assert_eq!(e["fast_phase"]["torsional"], "right");
    // The scene's 5-ms steps against 1-ms steps: the same picture.
    let fine = simulate(
        dir.path(),
        "fine",
        &text.replace("dt_s = 0.005", "dt_s = 0.001"),
    );
    let f = &episodes(&fine)[0];
    for key in ["latency_s", "duration_s", "peak_spv_deg_s"] {
        let (x, y) = (num(e, key), num(f, key));
        assert!((x - y).abs() <= 0.02 * y.abs() + 0.1, "{key}: {x} vs {y}");
    }
}

/// A clump settles faster than its members alone: four 7.5 um otoconia as one body
/// have the drag of the volume-equivalent sphere times Hinds' 1.17, so they settle
/// 4^(2/3) / 1.17 = 2.16 times faster, and the Dix-Hallpike nystagmus comes sooner
/// and ends sooner.
#[test]
fn a_clump_settles_faster_than_its_members() {
    let dir = tempfile::tempdir().unwrap();
    let single = scene_text("dix-hallpike-right-posterior", "right")
        .replace("radius_um = 7.5", "radius_um = 7.5\ncount = 4");
    let clump = scene_text("dix-hallpike-right-posterior", "right")
        .replace("radius_um = 7.5", "clump_radii_um = [7.5, 7.5, 7.5, 7.5]");
    let s = simulate(dir.path(), "single", &single);
    let c = simulate(dir.path(), "clump", &clump);
    let (es, ec) = (&episodes(&s)[0], &episodes(&c)[0]);
    let o = &c["otoconia"][0];
    assert_eq!(o["members"], 4);
    assert!((num(o, "radius_um") - 7.5 * 4f64.cbrt()).abs() < 1e-9);
    assert!(
        num(ec, "duration_s") < 0.75 * num(es, "duration_s"),
        "{es} {ec}"
    );
    assert!(num(ec, "latency_s") <= num(es, "latency_s"), "{es} {ec}");
}

/// Every bundled clinical scene mirrors for the left ear: the same number of episodes,
/// vertical components equal, horizontal and torsional ones swapped, peaks within the
/// canal planes' measured asymmetry.
#[test]
fn every_clinical_scene_mirrors_for_the_left_ear() {
    let dir = tempfile::tempdir().unwrap();
    let swap = |v: &Value| match v.as_str() {
        Some("left") => Value::from("right"),
        Some("right") => Value::from("left"),
        _ => v.clone(),
    };
    for name in [
        "dix-hallpike-right-posterior",
        "dix-hallpike-right-anterior",
        "supine-roll-right-horizontal",
        "supine-roll-right-horizontal-cupulolithiasis",
        "semont-right-posterior",
        "epley-right-posterior",
        "gufoni-right-horizontal",
        "bbq-roll-right-horizontal",
        "sham-right",
        "epley-thesis-19s",
    ] {
        let r = run(dir.path(), name, "right");
        let l = run(dir.path(), name, "left");
        assert_eq!(r["clearance"], l["clearance"], "{name}");
        // Every episode a clinician would report (4 deg/s and more) on one side has
        // its mirror image, starting within 3 s, on the other.
        for (x, y) in [(&r, &l), (&l, &r)] {
            for a in episodes(x)
                .iter()
                .filter(|e| num(e, "peak_spv_deg_s") >= 4.0)
            {
                let b = episodes(y)
                    .iter()
                    .find(|b| (num(a, "start_s") - num(b, "start_s")).abs() < 3.0)
                    .unwrap_or_else(|| panic!("{name}: no mirror of {a} in {:#?}", episodes(y)));
                let (fa, fb) = (&a["fast_phase"], &b["fast_phase"]);
                assert_eq!(fa["vertical"], fb["vertical"], "{name}: {a} vs {b}");
                assert_eq!(
                    swap(&fa["horizontal"]),
                    fb["horizontal"],
                    "{name}: {a} vs {b}"
                );
                assert_eq!(
                    swap(&fa["torsional"]),
                    fb["torsional"],
                    "{name}: {a} vs {b}"
                );
                let (pa, pb) = (num(a, "peak_spv_deg_s"), num(b, "peak_spv_deg_s"));
                assert!((pa - pb).abs() <= 0.15 * pa.max(pb), "{name}: {pa} vs {pb}");
            }
        }
    }
}

/// The README's first command: the bundled clinical-timing Epley recording (regenerated
/// by its documented command, so it is not stale) replayed with the Epley scene gives
/// the clinician's picture (upbeating, torsional toward the right ear, in the
/// Dix-Hallpike position) and clears the canal.
#[test]
fn the_readme_replay_predicts_the_nystagmus_and_clears() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let rec = workspace_root().join("recordings/epley-right-clinical.csv");
    let again = d.join("again.csv");
    let o = run_vestib(
        d,
        &[
            "synth",
            "maneuver",
            "epley",
            "--side",
            "right",
            "--rate-hz",
            "100",
            "--acc-unit",
            "g",
            "--gyro",
            "--noise-g",
            "0.005",
            "--gyro-noise-dps",
            "0.1",
            "--param",
            "settle_s=40",
            "--out",
            again.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        recording_body(&again) == recording_body(&rec),
        "recordings/epley-right-clinical.csv is stale"
    );
    let out = d.join("replay");
    let scene = workspace_root().join("sim/scenes/epley-right-posterior.toml");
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
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("verdict: cleared (100% of the loose otoconia's mass repositioned: 2 of 2)"),
        "{text}"
    );
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["clearance"].as_f64(), Some(1.0));
    let first = &episodes(&s)[0];
    assert_eq!(first["fast_phase"]["vertical"], "up", "{first}");
    assert_eq!(first["fast_phase"]["torsional"], "right", "{first}");
    assert_eq!(lower_ear(first), Some("right"), "{first}");
    // No flicker: every reported episode lasts at least half a second.
    assert!(episodes(&s).iter().all(|e| num(e, "duration_s") >= 0.5));
}

/// The `[otoconia_model]` options through the binary: at the wall the otoconia's
/// radial position is tracked (`otoconia.csv` `radial_fraction`, near 1 when resting)
/// and the Dix-Hallpike nystagmus is weaker than on the axis; with settling utricles the
/// Epley still clears and the repositioned otoconia have a position in the utricle;
/// an unknown option is an error that names the choices.
#[test]
fn otoconia_model_options_run_through_the_binary() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let dh = scene_text("dix-hallpike-right-posterior", "right")
        .replace("radius_um = 7.5", "radius_um = 7.5\ncount = 5");
    let axis = simulate(d, "axis", &dh);
    let wall = simulate(
        d,
        "wall",
        &format!("{dh}\n[otoconia_model]\ntransport = \"wall\"\nfriction = 0.1\n"),
    );
    let peak = |s: &Value| num(&episodes(s)[0], "peak_spv_deg_s");
    assert!(
        peak(&wall) < peak(&axis),
        "{} vs {}",
        peak(&wall),
        peak(&axis)
    );
    let csv = std::fs::read_to_string(d.join("wall-out/otoconia.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "radial_fraction").unwrap();
    // Resting on the wall from the first output (t = 0) to the last.
    for row in [csv.lines().nth(1).unwrap(), csv.lines().last().unwrap()] {
        let cells: Vec<&str> = row.split(',').collect();
        let frac: f64 = cells[col].parse().unwrap();
        assert!(frac > 0.9 && frac < 1.0, "{row}");
    }
    let ep = scene_text("epley-right-posterior", "right");
    let s = simulate(
        d,
        "settle",
        &format!("{ep}\n[otoconia_model]\nutricle = \"settle\"\n"),
    );
    assert_eq!(s["clearance"].as_f64(), Some(1.0));
    let csv = std::fs::read_to_string(d.join("settle-out/otoconia.csv")).unwrap();
    let last: Vec<&str> = csv.lines().last().unwrap().split(',').collect();
    assert_eq!(last[2], "right-utricle");
    let xyz: f64 = last[4..7]
        .iter()
        .map(|v| v.parse::<f64>().unwrap().powi(2))
        .sum();
    assert!(
        xyz.sqrt() > 0.5,
        "settled {} mm from the vestibule",
        xyz.sqrt()
    );
    let bad = d.join("bad.toml");
    std::fs::write(
        &bad,
        format!("{ep}\n[otoconia_model]\nutricle = \"keep\"\n"),
    )
    .unwrap();
    let o = run_vestib(d, &["simulate", bad.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("utricle = \"keep\"") && e.contains("settle"),
        "{e}"
    );
    // A face for a loose otoconium, an unknown face, an offset past the ampulla.
    let cupulo = scene_text("supine-roll-right-horizontal-cupulolithiasis", "right");
    for (from, to, says) in [
        ("attached = true", "attached = false", "add attached = true"),
        (
            "attachment = \"canal\"",
            "attachment = \"crista\"",
            "use canal, utricular or midplane",
        ),
        (
            "attachment = \"canal\"",
            "attachment = \"canal\"\nattachment_offset_um = 900",
            "use 0 to the ampulla's radius, 600 um",
        ),
    ] {
        std::fs::write(&bad, cupulo.replace(from, to)).unwrap();
        let o = run_vestib(d, &["simulate", bad.to_str().unwrap()]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && e.contains(says), "{to}: {e}");
    }
}
