//! Test helpers: the Python peer's JSON fixtures and tolerant comparisons.

use serde_json::Value;

/// Reads `tests/fixtures/stats/<name>` (written by `tests/peer/stats_fixtures.py`).
pub fn fixture(name: &str) -> Value {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/fixtures/stats/");
    let path = format!("{dir}{name}");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A JSON number, or NaN for `null` (the peer writes NaN/inf as null).
pub fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// A JSON array of numbers (null -> NaN).
pub fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(num)
        .collect()
}

/// Asserts |a - b| <= 1e-8 |b|, or |a - b| <= 1e-12 near zero, and prints the
/// relative difference as `RELDIFF <stat> <value>` (collected for the report with
/// `cargo test -- --nocapture | grep RELDIFF`).
pub fn close(stat: &str, a: f64, b: f64) {
    close_tol(stat, a, b, 1e-8);
}

/// [`close`] with another relative tolerance.
pub fn close_tol(stat: &str, a: f64, b: f64, rel: f64) {
    let d = (a - b).abs();
    let r = if b == 0.0 { d } else { d / b.abs() };
    println!("RELDIFF {stat} {r:.3e}");
    assert!(
        d <= rel * b.abs() || d <= 1e-12 || (a == b),
        "{stat}: {a} vs reference {b} (relative {r:.3e})"
    );
}
