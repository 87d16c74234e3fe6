//! Ranks with ties averaged.

/// 1-based ranks of `values`, ties getting the mean of the ranks they span
/// (scipy.stats.rankdata(method="average"); SPSS RANK /TIES=MEAN, and the ranks
/// SPSS's NONPAR CORR uses for Spearman's rho).
///
/// A tie block occupying sorted positions i..=j (0-based) gets rank
/// (i + j) / 2 + 1. NaN values are left out of the ranking and get rank NaN (scipy
/// would make every rank NaN); the other values are ranked among themselves.
/// O(n log n).
pub fn average_ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).filter(|&i| !values[i].is_nan()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut ranks = vec![f64::NAN; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        // -0.0 and 0.0 are equal values (total_cmp only orders them).
        while j + 1 < order.len() && values[order[j + 1]] == values[order[i]] {
            j += 1;
        }
        let r = 0.5 * (i + j) as f64 + 1.0;
        for &k in &order[i..=j] {
            ranks[k] = r;
        }
        i = j + 1;
    }
    ranks
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::stats::testutil::{fixture, nums};

    #[test]
    fn ranks_match_scipy_rankdata() {
        let f = fixture("spearman.json");
        for case in f["rankdata"].as_array().unwrap() {
            let got = average_ranks(&nums(&case["x"]));
            assert_eq!(got, nums(&case["ranks"]), "{case}");
        }
        for case in f["cases"].as_array().unwrap() {
            assert_eq!(average_ranks(&nums(&case["x"])), nums(&case["rank_x"]));
            assert_eq!(average_ranks(&nums(&case["y"])), nums(&case["rank_y"]));
        }
    }

    #[test]
    fn ties_and_nan() {
        assert_eq!(
            average_ranks(&[10.0, 20.0, 10.0, 30.0]),
            [1.5, 3.0, 1.5, 4.0]
        );
        assert_eq!(average_ranks(&[5.0; 3]), [2.0; 3]);
        let r = average_ranks(&[2.0, f64::NAN, 1.0, -0.0, 0.0]);
        assert_eq!(r[0], 4.0);
        assert!(r[1].is_nan());
        assert_eq!(&r[2..], &[3.0, 1.5, 1.5]);
        assert!(average_ranks(&[]).is_empty());
    }
}
