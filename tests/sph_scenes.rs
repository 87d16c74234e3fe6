//! SPH scenes through `vestib simulate` and `vestib convergence`, against the analytic
//! Poiseuille start-up series, the thin-torus spin-up Bessel series, the lumped model of
//! the canal with its cupula, and wall-corrected Stokes settling.

use crate::util::{run_vestib, workspace_root};
use serde_json::Value;

fn simulate(dir: &std::path::Path, scene: &std::path::Path, extra: &[&str]) -> Value {
    let mut args = vec![
        "simulate",
        scene.to_str().unwrap(),
        "--out",
        "out",
        "--json",
    ];
    args.extend_from_slice(extra);
    let o = run_vestib(dir, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn poiseuille_scene_meets_the_two_percent_target() {
    let dir = tempfile::tempdir().unwrap();
    let scene = workspace_root().join("sim/scenes/sph-poiseuille-2d.toml");
    // Not on a terminal, the run prints a status line (here every 0.2 s) with the
    // share done, the elapsed time and an estimate of what is left, then its total.
    let o = std::process::Command::new(crate::util::vestib_bin())
        .args([
            "simulate",
            scene.to_str().unwrap(),
            "--out",
            "out",
            "--json",
        ])
        .args(["--vtk-every", "500"])
        .env("VESTIB_STATUS_EVERY_S", "0.2")
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let status: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("sph sph-poiseuille-2d: "))
        .collect();
    assert!(status.len() >= 2, "{err}");
    assert!(
        status.iter().any(|l| l.contains("% (")
            && l.contains(" steps), ")
            && l.contains(" elapsed, ~")
            && l.ends_with(" left")),
        "{err}"
    );
    assert!(
        status
            .last()
            .unwrap()
            .starts_with("sph sph-poiseuille-2d: done in "),
        "{err}"
    );
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let run = &v["run"];
    let e = run["error"].as_f64().unwrap();
    assert!(e < 0.02, "L2 error {e}");
    assert_eq!(run["max_particles_outside"], 0);
    assert!(run["max_density_error"].as_f64().unwrap() < 0.01);
    assert!(run["vtk_files"].as_u64().unwrap() >= 2, "{run}");
    for f in [
        "centreline.csv",
        "centreline.png",
        "profile.csv",
        "profile.png",
        "summary.json",
    ] {
        assert!(dir.path().join("out").join(f).exists(), "{f}");
    }
    let vtu = std::fs::read_to_string(dir.path().join("out/particles-000500.vtu")).unwrap();
    assert!(vtu.contains("Name=\"velocity\"") && vtu.contains("NumberOfPoints=\"1920\""));
    // The centreline series follows the analytic start-up to 2 % of the final speed.
    let csv = std::fs::read_to_string(dir.path().join("out/centreline.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    let last = rows.last().unwrap()[2];
    for r in &rows {
        assert!((r[1] - r[2]).abs() < 0.02 * last, "{r:?}");
    }
}

#[test]
fn torus_spin_up_and_convergence_ladder() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("torus.toml");
    std::fs::write(
        &p,
        "[scene]\nname = \"t\"\ndescription = \"torus\"\n[sph]\ncase = \"spinup-torus\"\nmajor_radius_mm = 3.2\ntube_radius_mm = 0.16\nomega_rad_s = 1.0\nparticles_across = 8\nt_end_over_tau = 0.5\nmach_factor = 20\nsamples = 2\n",
    )
    .unwrap();
    let v = simulate(dir.path(), &p, &[]);
    let e = v["run"]["error"].as_f64().unwrap();
    // Discharge within 5 % of |Q(0)| of the Bessel series at 8 particles across.
    assert!(e < 0.05, "{e}");
    assert_eq!(v["run"]["max_particles_outside"], 0);
    // The same spin-up in the inertial frame (turning walls, fluid at rest) agrees
    // with the rotating frame's run to 0.5 % of |Q(0)| (measured: the ladders agree to
    // 0.05 points, BENCHMARKS.md).
    let text = std::fs::read_to_string(&p).unwrap();
    std::fs::write(&p, format!("{text}frame = \"inertial\"\n")).unwrap();
    let vi = simulate(dir.path(), &p, &[]);
    let ei = vi["run"]["error"].as_f64().unwrap();
    assert!((ei - e).abs() < 0.005, "{ei} vs {e}");
    assert_eq!(vi["run"]["max_particles_outside"], 0);
    let p = dir.path().join("channel.toml");
    std::fs::write(
        &p,
        "[scene]\nname = \"c\"\ndescription = \"channel\"\n[sph]\ncase = \"poiseuille-2d\"\nwidth_mm = 0.32\nu_max_mm_s = 1.0\nparticles_across = 10\nlevels = [10, 20]\nt_end_over_tau = 0.2\n",
    )
    .unwrap();
    let o = run_vestib(
        dir.path(),
        &["convergence", p.to_str().unwrap(), "--out", "conv"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(dir.path().join("conv/convergence.csv")).unwrap();
    let errs: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
        .collect();
    assert!(errs.len() == 2 && errs[1] < errs[0], "{csv}");
}

#[test]
fn thesis_profile_w1_against_the_reduced_model() {
    // The torus under w1 for its first 30 ms at 6 particles across: the S1 discharge
    // has the reduced model's sign and growth, within 50 % (the coarse lattice tube's
    // effective radius enters Q as a^4; the ladder is in BENCHMARKS.md).
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("w1.toml");
    std::fs::write(
        &p,
        "[scene]\nname = \"w\"\ndescription = \"w1\"\n[sph]\ncase = \"profile-torus\"\nprofile = \"w1\"\nmajor_radius_mm = 3.2\ntube_radius_mm = 0.16\nparticles_across = 6\nt_end_s = 0.03\nsamples = 3\n",
    )
    .unwrap();
    let v = simulate(dir.path(), &p, &[]);
    let run = &v["run"];
    let e = run["error"].as_f64().unwrap();
    assert!(e < 0.5, "{e}");
    assert_eq!(run["max_particles_outside"], 0);
    assert!(run["reduced_wall_s"].as_f64().unwrap() > 0.0);
    let series = run["series"].as_array().unwrap();
    let last = series.last().unwrap().as_array().unwrap();
    let (q, qr) = (last[1].as_f64().unwrap(), last[2].as_f64().unwrap());
    assert!(q < 0.0 && qr < 0.0, "{q} {qr}");
}

#[test]
fn canal_with_ampulla_and_cupula_against_the_lumped_model() {
    // The canal ring with its ampulla at the thesis' coarsest resolution (1790 fluid
    // particles, 2.9 across the duct) under w1 for 0.1 s. Measured: the S1 discharge is
    // 37 % above the lumped model (the coarse lattice duct is too wide; 20 % at 7410,
    // BENCHMARKS.md) and the cupula's volume 18 % below it at the end (it lags while
    // the ampulla fills).
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("canal.toml");
    std::fs::write(
        &p,
        "[scene]\nname = \"c\"\ndescription = \"canal\"\n[sph]\ncase = \"profile-canal\"\nprofile = \"w1\"\nfluid_particles = 1790\nt_end_s = 0.1\nmach_factor = 20\nsamples = 4\n",
    )
    .unwrap();
    let v = simulate(dir.path(), &p, &[]);
    let run = &v["run"];
    let n = run["fluid_particles"].as_u64().unwrap();
    assert!((1750..1830).contains(&n), "{n}");
    assert!(run["error"].as_f64().unwrap() < 0.5, "{run}");
    assert_eq!(run["max_particles_outside"], 0);
    assert!(run["max_density_error"].as_f64().unwrap() < 0.01);
    let cupula = run["cupula"].as_array().unwrap();
    let last = cupula.last().unwrap().as_array().unwrap();
    let (vs, vr) = (last[1].as_f64().unwrap(), last[2].as_f64().unwrap());
    assert!(vs < 0.0 && vr < 0.0, "{vs} {vr}");
    assert!((vs / vr - 1.0).abs() < 0.3, "{vs} vs {vr}");
    for f in ["cupula.csv", "cupula.png", "discharge.csv", "profile.csv"] {
        assert!(dir.path().join("out").join(f).exists(), "{f}");
    }
}

#[test]
fn otoconium_settles_through_the_cli() {
    // The plumbing of the settling scene at 4 particles across the sphere for 0.3 ms
    // (a sixth of the scene's run; measured 116 % of the reference, against 127 % over
    // the full run at this coarse resolution): the accuracy at full length is asserted
    // by vestib_sim::sph::settling's tests and the ladder in BENCHMARKS.md.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("settle.toml");
    std::fs::write(
        &p,
        "[scene]\nname = \"s\"\ndescription = \"settling\"\n[sph]\ncase = \"otoconium-settling\"\nparticles_across = 4\nt_end_s = 0.0003\n",
    )
    .unwrap();
    let v = simulate(dir.path(), &p, &["--vtk-every", "50"]);
    let run = &v["run"];
    assert_eq!(run["max_particles_outside"], 0);
    let st = &run["settling"];
    let (speed, reference) = (
        st["terminal_m_s"].as_f64().unwrap(),
        st["reference_m_s"].as_f64().unwrap(),
    );
    // Bohlin's factor at k = 0.295 and the volume-equivalent radius of 32 particles.
    assert!(
        (st["wall_factor"].as_f64().unwrap() - 2.329).abs() < 2e-3,
        "{st}"
    );
    assert!(
        (speed / reference - 1.16).abs() < 0.1,
        "{speed} {reference}"
    );
    for f in [
        "settling.csv",
        "settling.png",
        "profile.csv",
        "summary.json",
        "particles-000050.vtu",
    ] {
        assert!(dir.path().join("out").join(f).exists(), "{f}");
    }
}

#[test]
fn bad_sph_scenes_are_explained() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.toml");
    std::fs::write(
        &p,
        "[scene]\nname = \"x\"\n[sph]\ncase = \"poiseuille-2d\"\nparticles_across = 10\nt_end_over_tau = 0.1\n",
    )
    .unwrap();
    let o = run_vestib(dir.path(), &["simulate", p.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("needs width_mm"), "{e}");
    std::fs::write(
        &p,
        "[scene]\nname = \"x\"\n[sph]\ncase = \"dam-break\"\nparticles_across = 10\nt_end_over_tau = 0.1\n",
    )
    .unwrap();
    let o = run_vestib(dir.path(), &["simulate", p.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("use poiseuille-2d, spinup-torus, profile-torus"),
        "{e}"
    );
    std::fs::write(
        &p,
        "[scene]\nname = \"x\"\n[sph]\ncase = \"profile-canal\"\nprofile = \"w1\"\nt_end_s = 0.1\n",
    )
    .unwrap();
    let o = run_vestib(dir.path(), &["simulate", p.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("needs fluid_particles >= 100"), "{e}");
    std::fs::write(
        &p,
        "[scene]\nname = \"x\"\n[sph]\ncase = \"profile-canal\"\nprofile = \"w1\"\nfluid_particles = 500\nt_end_s = 0.1\n",
    )
    .unwrap();
    let o = run_vestib(dir.path(), &["simulate", p.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("fewer than 2.5 particles across"), "{e}");
}
