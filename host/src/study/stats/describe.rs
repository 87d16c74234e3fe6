//! Descriptive statistics and frequency tables, as SPSS's DESCRIPTIVES / EXAMINE and
//! FREQUENCIES print them.

use super::error::{Result, StatsError};
use serde::Serialize;
use std::cmp::Ordering;

/// Summary of one numeric variable (SPSS "Descriptive Statistics").
///
/// * `n`: valid (non-NaN) values; `missing`: NaN values ("system-missing").
/// * `mean` = sum / n.
/// * `variance` = sum (x - mean)^2 / (n - 1) and `sd` = sqrt(variance), the
///   sample (n - 1) versions SPSS prints (IBM SPSS Statistics 24 Algorithms,
///   DESCRIPTIVES); `None` when n < 2 (SPSS prints a blank / ".").
/// * `median`: the middle order statistic, or the mean of the two middle ones
///   for even n (SPSS EXAMINE's default HAVERAGE definition gives the same value for
///   the 50th percentile; numpy.median too).
/// * `min`, `max`, `sum`.
///
/// With n = 0 (all missing) `mean`, `min`, `max` and `median` are NaN (serialized as
/// `null`) and `sum` is 0.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Descriptives {
    /// Number of valid (non-NaN) values.
    pub n: usize,
    /// Number of missing (NaN) values.
    pub missing: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (n - 1 denominator); `None` for n < 2.
    pub sd: Option<f64>,
    /// Sample variance (n - 1 denominator); `None` for n < 2.
    pub variance: Option<f64>,
    /// Smallest valid value.
    pub min: f64,
    /// Largest valid value.
    pub max: f64,
    /// Median.
    pub median: f64,
    /// Sum of the valid values.
    pub sum: f64,
}

/// Neumaier-compensated sum (exact to about one rounding for any order).
pub(crate) fn compensated_sum(values: impl Iterator<Item = f64>) -> f64 {
    let mut s = 0.0f64;
    let mut c = 0.0f64;
    for v in values {
        let t = s + v;
        if s.abs() >= v.abs() {
            c += (s - t) + v;
        } else {
            c += (v - t) + s;
        }
        s = t;
    }
    s + c
}

/// Median of a slice without NaN (sorted copy). NaN for an empty slice.
pub(crate) fn median_of(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// Descriptive statistics of `values`, NaN = missing.
///
/// Formulas: see [`Descriptives`]. The variance uses the corrected two-pass algorithm
/// (Chan, Golub & LeVeque 1983): sum (x - m)^2 - (sum (x - m))^2 / n with m the
/// compensated mean, which is exact to a few roundings even for data with a large
/// mean (e.g. minutes/day around 500).
///
/// # Errors
/// [`StatsError::NonFinite`] for +-infinity (the variable is called `value` in the
/// message; callers add the column name).
pub fn describe(values: &[f64]) -> Result<Descriptives> {
    let mut valid = Vec::with_capacity(values.len());
    for (i, &v) in values.iter().enumerate() {
        if v.is_nan() {
            continue;
        }
        if !v.is_finite() {
            return Err(StatsError::NonFinite {
                variable: "value".into(),
                index: i,
                value: v,
            });
        }
        valid.push(v);
    }
    let n = valid.len();
    let missing = values.len() - n;
    if n == 0 {
        return Ok(Descriptives {
            n,
            missing,
            mean: f64::NAN,
            sd: None,
            variance: None,
            min: f64::NAN,
            max: f64::NAN,
            median: f64::NAN,
            sum: 0.0,
        });
    }
    let sum = compensated_sum(valid.iter().copied());
    let mean = sum / n as f64;
    let (variance, sd) = if n >= 2 {
        let ss = compensated_sum(valid.iter().map(|&x| (x - mean) * (x - mean)));
        let s1 = compensated_sum(valid.iter().map(|&x| x - mean));
        let var = ((ss - s1 * s1 / n as f64) / (n - 1) as f64).max(0.0);
        (Some(var), Some(var.sqrt()))
    } else {
        (None, None)
    };
    let min = valid.iter().copied().fold(f64::INFINITY, f64::min);
    let max = valid.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok(Descriptives {
        n,
        missing,
        mean,
        sd,
        variance,
        min,
        max,
        median: median_of(&valid),
        sum,
    })
}

/// One row of a frequency table (SPSS FREQUENCIES).
///
/// For a valid value: `percent` = 100 count / (all rows), `valid_percent` =
/// 100 count / (non-missing rows), `cumulative_percent` = running sum of
/// `valid_percent` in table order. The missing row (if any) comes last, has
/// `value == ""` and `missing == true`, and its `valid_percent` and
/// `cumulative_percent` are NaN (JSON `null`), as SPSS leaves them blank.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Frequency {
    /// The category as written (trimmed); `""` for the missing row.
    pub value: String,
    /// True for the missing row.
    pub missing: bool,
    /// Number of rows with this value.
    pub count: usize,
    /// Percent of all rows.
    pub percent: f64,
    /// Percent of the non-missing rows (NaN for the missing row).
    pub valid_percent: f64,
    /// Cumulative valid percent (NaN for the missing row).
    pub cumulative_percent: f64,
}

/// How two category labels are ordered: numerically when both parse as finite
/// numbers, else as strings.
fn label_order(numeric: bool) -> impl Fn(&(String, f64), &(String, f64)) -> Ordering {
    move |a, b| {
        if numeric {
            a.1.total_cmp(&b.1)
        } else {
            a.0.cmp(&b.0)
        }
    }
}

/// Parses a label as a finite number, normalizing -0 to 0.
pub(crate) fn parse_finite(s: &str) -> Option<f64> {
    s.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .map(|v| if v == 0.0 { 0.0 } else { v })
}

/// Sorted distinct category labels of `values` (blank = missing, skipped), plus a
/// map from each (trimmed) input string to its category index.
///
/// When every non-missing value parses as a finite number, categories are numbers:
/// "1" and "1.0" are the same category (labelled by the first spelling seen) and
/// they are ordered numerically (2 before 10); otherwise they are distinct strings
/// in byte order.
pub(crate) fn categories(values: &[String]) -> (Vec<String>, Vec<Option<usize>>) {
    let trimmed: Vec<&str> = values.iter().map(|s| s.trim()).collect();
    let numeric = trimmed
        .iter()
        .filter(|s| !s.is_empty())
        .all(|s| parse_finite(s).is_some());
    // key -> first label
    let mut keys: Vec<(String, f64)> = Vec::new();
    let mut index_of_key = std::collections::HashMap::<String, usize>::new();
    let key = |s: &str| -> String {
        if numeric {
            format!("{:?}", parse_finite(s).unwrap_or(0.0))
        } else {
            s.to_string()
        }
    };
    for s in trimmed.iter().filter(|s| !s.is_empty()) {
        let k = key(s);
        if let std::collections::hash_map::Entry::Vacant(slot) = index_of_key.entry(k) {
            slot.insert(keys.len());
            keys.push((s.to_string(), parse_finite(s).unwrap_or(0.0)));
        }
    }
    let mut order: Vec<usize> = (0..keys.len()).collect();
    let cmp = label_order(numeric);
    order.sort_by(|&a, &b| cmp(&keys[a], &keys[b]));
    let mut rank = vec![0usize; keys.len()];
    for (r, &i) in order.iter().enumerate() {
        rank[i] = r;
    }
    let labels: Vec<String> = order.iter().map(|&i| keys[i].0.clone()).collect();
    let idx = trimmed
        .iter()
        .map(|s| {
            if s.is_empty() {
                None
            } else {
                index_of_key.get(&key(s)).map(|&i| rank[i])
            }
        })
        .collect();
    (labels, idx)
}

/// Frequency table of a categorical variable, like SPSS FREQUENCIES.
///
/// A value that is empty after trimming is missing. Valid categories are sorted by
/// value (numerically when all valid values are numbers, see the rule in the module
/// source: "1" and "1.0" are one category then), followed by one missing row if
/// any value is missing. See [`Frequency`] for the percent columns; SPSS's "Total"
/// row is `values.len()` rows, 100 %.
pub fn frequencies(values: &[String]) -> Vec<Frequency> {
    let (labels, idx) = categories(values);
    let mut counts = vec![0usize; labels.len()];
    let mut missing = 0usize;
    for i in &idx {
        match i {
            Some(k) => counts[*k] += 1,
            None => missing += 1,
        }
    }
    let total = values.len() as f64;
    let valid = (values.len() - missing) as f64;
    let mut out = Vec::with_capacity(labels.len() + 1);
    let mut cum = 0usize;
    for (label, &c) in labels.into_iter().zip(&counts) {
        cum += c;
        out.push(Frequency {
            value: label,
            missing: false,
            count: c,
            percent: 100.0 * c as f64 / total,
            valid_percent: 100.0 * c as f64 / valid,
            cumulative_percent: 100.0 * cum as f64 / valid,
        });
    }
    if missing > 0 {
        out.push(Frequency {
            value: String::new(),
            missing: true,
            count: missing,
            percent: 100.0 * missing as f64 / total,
            valid_percent: f64::NAN,
            cumulative_percent: f64::NAN,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::stats::testutil::{close, fixture, num, nums};

    #[test]
    fn descriptives_match_numpy() {
        let f = fixture("spector.json");
        for var in ["GPA", "TUCE", "GPA_with_missing"] {
            let want = &f["describe"][var];
            let d = describe(&nums(&want["values"])).unwrap();
            assert_eq!(d.n as u64, want["n"].as_u64().unwrap(), "{var}");
            assert_eq!(d.missing as u64, want["missing"].as_u64().unwrap(), "{var}");
            close("describe.mean", d.mean, num(&want["mean"]));
            close("describe.sd", d.sd.unwrap(), num(&want["sd"]));
            close(
                "describe.variance",
                d.variance.unwrap(),
                num(&want["variance"]),
            );
            close("describe.min", d.min, num(&want["min"]));
            close("describe.max", d.max, num(&want["max"]));
            close("describe.median", d.median, num(&want["median"]));
            close("describe.sum", d.sum, num(&want["sum"]));
        }
    }

    #[test]
    fn descriptives_edge_cases() {
        let d = describe(&[f64::NAN, 3.5, f64::NAN]).unwrap();
        assert_eq!((d.n, d.missing), (1, 2));
        assert_eq!(
            (d.mean, d.min, d.max, d.median, d.sum),
            (3.5, 3.5, 3.5, 3.5, 3.5)
        );
        assert_eq!((d.sd, d.variance), (None, None));
        let d = describe(&[f64::NAN]).unwrap();
        assert_eq!(d.n, 0);
        assert!(d.mean.is_nan());
        let d = describe(&[]).unwrap();
        assert_eq!((d.n, d.missing), (0, 0));
        let e = describe(&[1.0, f64::INFINITY]).unwrap_err();
        assert!(matches!(e, StatsError::NonFinite { index: 1, .. }), "{e}");
        // Large mean, small spread: the corrected two-pass variance is exact.
        let d = describe(&[1e9 + 1.0, 1e9 + 2.0, 1e9 + 3.0]).unwrap();
        assert_eq!(d.variance, Some(1.0));
        assert_eq!(d.median, 1e9 + 2.0);
        let d = describe(&[4.0, 1.0, 3.0, 2.0]).unwrap();
        assert_eq!(d.median, 2.5);
        // serializes (NaN -> null)
        let j = serde_json::to_value(describe(&[f64::NAN]).unwrap()).unwrap();
        assert!(j["mean"].is_null() && j["sd"].is_null());
    }

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn frequencies_like_spss() {
        let f = frequencies(&strings(&["2", "10", "", "2", " 1", "10", "1.0", "  "]));
        let vals: Vec<&str> = f.iter().map(|r| r.value.as_str()).collect();
        assert_eq!(vals, ["1", "2", "10", ""]);
        let counts: Vec<usize> = f.iter().map(|r| r.count).collect();
        assert_eq!(counts, [2, 2, 2, 2]);
        assert_eq!(f[0].percent, 25.0);
        assert!((f[0].valid_percent - 100.0 / 3.0).abs() < 1e-12);
        assert!((f[1].cumulative_percent - 200.0 / 3.0).abs() < 1e-12);
        assert_eq!(f[2].cumulative_percent, 100.0);
        assert!(f[3].missing && f[3].valid_percent.is_nan());
        assert_eq!(f[3].percent, 25.0);

        let f = frequencies(&strings(&["yes", "no", "No", "yes", "10"]));
        let vals: Vec<&str> = f.iter().map(|r| r.value.as_str()).collect();
        assert_eq!(vals, ["10", "No", "no", "yes"]);
        assert_eq!(f[3].count, 2);
        assert!(frequencies(&[]).is_empty());
        let f = frequencies(&strings(&["", ""]));
        assert_eq!(f.len(), 1);
        assert!(f[0].missing);
        assert_eq!(f[0].percent, 100.0);
    }
}
