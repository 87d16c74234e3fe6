//! Free-vibration scenes through `vestib simulate`, and `vestib tone` from their
//! result. The references are analytic (Euler-Bernoulli with the plane-strain modulus)
//! and the methods' agreement on the same mesh; the FEM matrices themselves are checked
//! against scikit-fem in `vestib-sim`'s modal tests.

use crate::util::{run_vestib, workspace_root};
use serde_json::Value;

fn simulate_json(scene: &str, out: &std::path::Path) -> Value {
    let path = workspace_root().join("sim/scenes").join(scene);
    let o = run_vestib(
        out,
        &["simulate", path.to_str().unwrap(), "--out", "out", "--json"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Not on a terminal: one line per mesh solved, then the total time.
    let err = String::from_utf8_lossy(&o.stderr);
    let name = scene.trim_end_matches(".toml");
    assert!(
        err.lines()
            .any(|l| l.starts_with(&format!("modal study {name}: done in "))),
        "{err}"
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

fn f1(v: &Value, method: &str, mesh: &str) -> f64 {
    v["runs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["method"].as_str().unwrap().starts_with(method) && r["mesh"] == mesh)
        .unwrap_or_else(|| panic!("{method} {mesh} in {v}"))["frequencies_hz"][0]
        .as_f64()
        .unwrap()
}

#[test]
fn cantilever_converges_to_euler_bernoulli_and_methods_agree() {
    let dir = tempfile::tempdir().unwrap();
    let v = simulate_json("cantilever-2d.toml", dir.path());
    // Euler-Bernoulli, plane strain: w = 1.875104^2 / L^2 sqrt(E' H^2 / (12 rho)),
    // L = 1 mm, H = 0.1 mm, E = 5 Pa, nu = 0.49, rho = 1000 kg/m^3.
    let e = 5.0 / (1.0 - 0.49f64 * 0.49);
    let w = 1.875104f64.powi(2) / 1e-6 * (e * 1e-8 / 12.0 / 1000.0).sqrt();
    let eb = w / (2.0 * std::f64::consts::PI);
    let sri = f1(&v, "FEM (Q4 selective", "M4");
    let rpim = f1(&v, "RPIM", "M4");
    let full = f1(&v, "FEM (Q4 plane strain", "M4");
    // Shear (Timoshenko) lowers the first mode below Euler-Bernoulli, by < 3 %.
    assert!(sri < eb && sri > 0.97 * eb, "SRI {sri} vs EB {eb}");
    // RPIM converges to the same value from above.
    let rpim_m2 = f1(&v, "RPIM", "M2");
    assert!(
        rpim_m2 > rpim && (rpim - sri).abs() < 0.01 * sri,
        "RPIM {rpim_m2} -> {rpim} vs {sri}"
    );
    // NNRPIM converges to the same value from above: v2 (second-degree influence
    // cells) within 1 % of the SRI FEM on M4 at nu = 0.49; v1, which locks more at
    // this near-incompressible nu, within 6 %.
    let v2 = f1(&v, "NNRPIM v2", "M4");
    assert!(v2 > sri && v2 < 1.01 * sri, "NNRPIM v2 {v2} vs {sri}");
    let (v1_m2, v1) = (f1(&v, "NNRPIM v1", "M2"), f1(&v, "NNRPIM v1", "M4"));
    assert!(
        v1_m2 > v1 && v1 > sri && v1 < 1.06 * sri,
        "NNRPIM v1 {v1_m2} -> {v1}"
    );
    // Fully integrated Q4 locks at nu = 0.49: stiffer, converging slowly from above.
    assert!(full > sri * 1.02, "full Q4 {full} vs SRI {sri}");
    // modes.json feeds `vestib tone`: by default its first audible mode (the
    // cantilever's third, ~20.0 Hz), saying which.
    let o = run_vestib(
        dir.path(),
        &[
            "tone",
            "--from",
            "out/modes.json",
            "--seconds",
            "0.5",
            "--out",
            "t.wav",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains("mode 3 of") && said.contains("the first audible one"),
        "{said}"
    );
    // The cantilever's first mode (~1.3 Hz) is not audible: a clear refusal.
    let o = run_vestib(
        dir.path(),
        &[
            "tone",
            "--from",
            "out/modes.json",
            "--mode",
            "1",
            "--seconds",
            "0.5",
            "--out",
            "t.wav",
        ],
    );
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("outside the audible range"), "{e}");
    let o = run_vestib(
        dir.path(),
        &[
            "tone",
            "--frequency-hz",
            "52",
            "--seconds",
            "0.5",
            "--out",
            "t.wav",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let wav = std::fs::read(dir.path().join("t.wav")).unwrap();
    assert_eq!(&wav[..4], b"RIFF");
    assert_eq!(u32::from_le_bytes(wav[24..28].try_into().unwrap()), 48_000);
    assert_eq!(wav.len(), 44 + 2 * 24_000);
    let vtu = std::fs::read_to_string(dir.path().join("out/modes-rpim-1.vtu")).unwrap();
    assert!(vtu.contains("NumberOfPoints=\"2737\"") && vtu.contains("Name=\"mode_1\""));
    // The mode-shape figure next to it.
    let png = std::fs::read(dir.path().join("out/modes-rpim-1.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn cupula_2d_methods_agree_and_the_52_hz_scale_is_stated() {
    let dir = tempfile::tempdir().unwrap();
    let v = simulate_json("cupula-2d.toml", dir.path());
    let sri = f1(&v, "FEM (Q4 selective", "M4");
    let rpim = f1(&v, "RPIM", "M4");
    assert!((rpim - sri).abs() < 0.01 * sri, "RPIM {rpim} vs FEM {sri}");
    // NNRPIM with first- and second-degree influence cells agrees too (the thesis'
    // Table 1 finds all methods within ~2 % on M4).
    for nn in ["NNRPIM v1", "NNRPIM v2"] {
        let f = f1(&v, nn, "M4");
        assert!((f - sri).abs() < 0.01 * sri, "{nn} {f} vs FEM {sri}");
    }
    // Converging: M3 -> M4 moves less than M1 -> M2.
    let d12 = (f1(&v, "FEM (Q4 selective", "M1") - f1(&v, "FEM (Q4 selective", "M2")).abs();
    let d34 = (f1(&v, "FEM (Q4 selective", "M3") - sri).abs();
    assert!(d34 < d12, "{d12} {d34}");
    let notes = v["notes"].as_array().unwrap();
    assert!(
        notes.iter().any(|n| n.as_str().unwrap().contains("52 Hz")),
        "{v}"
    );
    let modes: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("out/modes.json")).unwrap())
            .unwrap();
    assert_eq!(modes["target_mode"], 1);
    assert!((modes["modes"][0]["frequency_hz"].as_f64().unwrap() - sri).abs() < 1e-12);
}

#[test]
fn bad_modal_scenes_are_explained() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.toml");
    std::fs::write(
        &p,
        "[scene]\nname = \"x\"\n[modal]\ngeometry = \"sphere\"\n",
    )
    .unwrap();
    let o = run_vestib(dir.path(), &["simulate", p.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("geometry = \"sphere\": use cupula-2d, cupula-3d or cantilever-2d"),
        "{e}"
    );
    std::fs::write(
        &p,
        "[scene]\nname = \"x\"\n[modal]\ngeometry = \"cupula-2d\"\nmethods = [\"bem\"]\n",
    )
    .unwrap();
    let o = run_vestib(dir.path(), &["simulate", p.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("`bem` is not a method"), "{e}");
    assert!(e.contains("fem-anp"), "{e}");
}

/// In 3D the first mode of the standard (volumetrically locking) Tet4 moves the cupula
/// across the ampulla; the second is the one tangent to the canal, as the thesis reports
/// (its Table 2 target mode). The locking-free methods order them the other way round
/// (next test).
#[test]
fn the_3d_mode_tangent_to_the_canal_is_the_second() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("c3.toml");
    std::fs::write(
        &p,
        "[scene]\nname = \"c3\"\n[modal]\ngeometry = \"cupula-3d\"\nmethods = [\"fem\"]\nlevels = [1]\nmodes = 4\ntarget_mode = 2\n",
    )
    .unwrap();
    let o = run_vestib(
        dir.path(),
        &["simulate", p.to_str().unwrap(), "--out", "out", "--json"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let share: Vec<f64> = v["along_canal_share"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_f64().unwrap())
        .collect();
    assert!(share[0] < 0.1 && share[1] > 0.9, "{share:?}");
}

/// The average nodal pressure Tet4 (`fem-anp`) does not lock at nu = 0.49: it is
/// softer than the standard Tet4 on the same mesh (M4: 16.88 against 19.38 Hz; RPIM
/// 16.48 Hz; a 3x finer ANP mesh 16.22 Hz), and like RPIM its first mode is the one
/// tangent to the canal.
#[test]
fn fem_anp_unlocks_the_3d_cupula() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("c3.toml");
    std::fs::write(
        &p,
        "[scene]\nname = \"c3\"\n[modal]\ngeometry = \"cupula-3d\"\nmethods = [\"fem-anp\", \"fem\"]\nlevels = [1]\nmodes = 4\ntarget_mode = 1\n",
    )
    .unwrap();
    let o = run_vestib(
        dir.path(),
        &["simulate", p.to_str().unwrap(), "--out", "out", "--json"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let anp = f1(&v, "FEM-ANP", "M1");
    let tet4 = f1(&v, "FEM (", "M1");
    // M1: ANP 17.92 Hz, Tet4 19.88 Hz.
    assert!(anp < 0.95 * tet4, "ANP {anp} vs Tet4 {tet4}");
    let share = v["along_canal_share"][0].as_f64().unwrap();
    assert!(share > 0.9, "{v}");
}

/// With endolymph (a very soft solid in a clamped chamber) the lowest modes are modes
/// of the endolymph: their kinetic energy is almost all outside the cupula (M1: shares
/// <= 0.003 for modes 1-6, 7.3-10.3 Hz, against 16.7 Hz for the cupula alone).
#[test]
fn endolymph_scene_reports_the_cupula_energy_share() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("e.toml");
    std::fs::write(
        &p,
        "[scene]\nname = \"e\"\n[modal]\ngeometry = \"cupula-2d\"\nendolymph = true\nmethods = [\"fem-sri\"]\nlevels = [1]\nmodes = 6\n",
    )
    .unwrap();
    let o = run_vestib(
        dir.path(),
        &["simulate", p.to_str().unwrap(), "--out", "out", "--json"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let share: Vec<f64> = v["cupula_energy_share"]
        .as_array()
        .unwrap_or_else(|| panic!("{v}"))
        .iter()
        .map(|s| s.as_f64().unwrap())
        .collect();
    assert_eq!(share.len(), 6);
    assert!(share.iter().all(|&s| (0.0..0.05).contains(&s)), "{share:?}");
    let notes = v["notes"].as_array().unwrap();
    assert!(
        notes
            .iter()
            .any(|n| n.as_str().unwrap().contains("modes of the soft endolymph")),
        "{v}"
    );
    // Without endolymph there is no share.
    std::fs::write(
        &p,
        "[scene]\nname = \"e\"\n[modal]\ngeometry = \"cupula-2d\"\nmethods = [\"fem-sri\"]\nlevels = [1]\nmodes = 2\n",
    )
    .unwrap();
    let o = run_vestib(
        dir.path(),
        &["simulate", p.to_str().unwrap(), "--out", "out", "--json"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["cupula_energy_share"].is_null(), "{v}");
}
