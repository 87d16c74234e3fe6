//! Shared helpers for vestib's cross-crate and end-to-end tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

pub use vestib::testdata::{shared_data, workspace_root};

/// The `vestib` binary of this build profile, built on first use (a no-op when it is
/// up to date). Tests run the real binary, as a user would.
pub fn vestib_bin() -> &'static Path {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        // target/<profile>/deps/<test-binary> -> target/<profile>/vestib
        let exe = std::env::current_exe().expect("test executable path");
        let profile_dir = exe
            .parent()
            .and_then(Path::parent)
            .expect("target/<profile>");
        let release = profile_dir.file_name().is_some_and(|n| n == "release");
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut cmd = Command::new(cargo);
        // The same features as the tests' own build of the library, so only the binary
        // itself is compiled here.
        cmd.args([
            "build",
            "-q",
            "-p",
            "vestib",
            "--bin",
            "vestib",
            "--features",
            "testdata",
        ]);
        if release {
            cmd.arg("--release");
        }
        let target_dir = profile_dir.parent().expect("target dir");
        cmd.env("CARGO_TARGET_DIR", target_dir)
            .current_dir(workspace_root());
        let status = cmd.status().expect("run cargo build for the vestib binary");
        assert!(status.success(), "building the vestib binary failed");
        profile_dir.join(format!("vestib{}", std::env::consts::EXE_SUFFIX))
    })
}

/// Runs `vestib ARGS` in `dir` and returns its output.
pub fn run_vestib(dir: &Path, args: &[&str]) -> Output {
    Command::new(vestib_bin())
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run vestib")
}

/// A bundled recording under `recordings/`.
pub fn recording(name: &str) -> PathBuf {
    workspace_root().join("recordings").join(name)
}

/// Root mean square of a sequence.
pub fn rms(values: impl IntoIterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for v in values {
        s += v * v;
        n += 1;
    }
    if n == 0 {
        f64::NAN
    } else {
        (s / n as f64).sqrt()
    }
}

/// Angle between two 3-vectors, degrees (atan2 form, accurate near 0 and 180).
pub fn angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    let c = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let cn = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    cn.atan2(d).to_degrees()
}
