//! Hostile input (issue 18) through the binary: every f64 flag is finite and bounded
//! (one parser), time steps stay in the scene's (0, 1] s, runs beyond the step cap are
//! refused with the estimate: a clear error naming the option, never a panic, an endless
//! run or NaN. (Counts that set the work, and the memory and time each class takes, are
//! in `resource_limits.rs`.)

use crate::util::run_vestib;

/// A canal scene with `extra` in its `[scene]` table.
fn scene(dir: &std::path::Path, extra: &str) -> String {
    let text = format!(
        "[scene]\nname = \"h\"\n{extra}\n[labyrinth]\ncanals = [\"right\"]\n[motion]\n\
         kind = \"keyframes\"\nkeys = [ {{ t_s = 0 }}, {{ t_s = 1 }} ]\n"
    );
    let p = dir.join("h.toml");
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

/// Runs vestib, expects a failure whose stderr has every one of `needles`.
fn refused(dir: &std::path::Path, args: &[&str], needles: &[&str]) {
    let out = run_vestib(dir, args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: no `{n}` in: {err}");
    }
}

#[test]
fn non_finite_and_huge_time_steps_are_refused_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene(dir.path(), "");
    for v in ["nan", "inf", "1e308"] {
        refused(
            dir.path(),
            &["simulate", &s, "--dt-s", v],
            &["--dt-s", "finite"],
        );
        refused(
            dir.path(),
            &["convergence", &s, "--dt-max-s", v],
            &["--dt-max-s", "finite"],
        );
    }
    for v in ["0", "2", "-1"] {
        let (dt, dt_max) = (format!("--dt-s={v}"), format!("--dt-max-s={v}"));
        refused(dir.path(), &["simulate", &s, &dt], &["--dt-s", "(0, 1]"]);
        refused(
            dir.path(),
            &["convergence", &s, &dt_max],
            &["--dt-max-s", "(0, 1]"],
        );
    }
}

#[test]
fn other_f64_flags_go_through_the_same_finite_parser() {
    let dir = tempfile::tempdir().unwrap();
    refused(
        dir.path(),
        &["epochs", "x.csv", "--min-wear-h", "nan"],
        &["--min-wear-h", "finite"],
    );
    refused(
        dir.path(),
        &["motion", "x.csv", "--acc-offset", "1e308,0,0"],
        &["--acc-offset", "finite"],
    );
}

#[test]
fn a_scene_beyond_the_step_cap_is_refused_with_the_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene(dir.path(), "duration_s = 1e308");
    refused(
        dir.path(),
        &["simulate", &s],
        &["[scene] duration_s = 1e308", "86400"],
    );
    let s = scene(dir.path(), "duration_s = 80000\ndt_s = 1e-5");
    refused(
        dir.path(),
        &["simulate", &s],
        &[
            "[scene] duration_s / dt_s",
            "8.000e9 steps",
            "at most 1e8 integrator steps",
        ],
    );
    // --dt-s cannot smuggle in what the scene would refuse.
    let s = scene(dir.path(), "duration_s = 80000");
    refused(
        dir.path(),
        &["simulate", &s, "--dt-s", "1e-5"],
        &["8.000e9 steps", "at most 1e8 integrator steps"],
    );
}
