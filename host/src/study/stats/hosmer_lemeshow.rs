//! The Hosmer-Lemeshow goodness-of-fit test ("deciles of risk") of a binary
//! logistic regression, with SPSS-like grouping.

use super::dist::chi2_sf;
use super::error::{Result, StatsError};
use serde::Serialize;

/// One group of SPSS's "Contingency Table for Hosmer and Lemeshow Test".
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HlGroup {
    /// Observations in the group.
    pub n: usize,
    /// Observed y = 1.
    pub observed_1: f64,
    /// Expected y = 1: the sum of the fitted probabilities.
    pub expected_1: f64,
    /// Observed y = 0.
    pub observed_0: f64,
    /// Expected y = 0: n - expected_1.
    pub expected_0: f64,
    /// Smallest fitted probability in the group.
    pub p_low: f64,
    /// Largest fitted probability in the group.
    pub p_high: f64,
}

/// The Hosmer-Lemeshow test (SPSS's "Hosmer and Lemeshow Test" table).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HosmerLemeshow {
    /// The groups, in increasing order of fitted probability.
    pub groups: Vec<HlGroup>,
    /// sum over groups of (O1 - E1)^2 / E1 + (O0 - E0)^2 / E0.
    pub chi2: f64,
    /// Number of groups formed minus 2.
    pub df: usize,
    /// P(chi2(df) >= chi2).
    pub p: f64,
}

/// Hosmer-Lemeshow test of fitted probabilities `p_hat` against outcomes `y` (0/1)
/// with about `groups` groups (SPSS and the textbook use 10).
///
/// **Grouping rule (the only one implemented).** Sort the N observations by
/// fitted probability. Observations with exactly equal fitted probability -- in a
/// logistic model, the same covariate pattern -- form a *tie block* that is never
/// split. The cut points are the type-1 (inverse empirical distribution) g-quantiles
/// of the fitted probabilities, q_k = p_(ceil(k N / g)), k = 1..g-1, and group k is
/// the right-closed interval (q_{k-1}, q_k] (q_0 = -inf, q_g = +inf). Equivalently: a
/// tie block whose first observation has sorted 1-based position s goes to group
/// floor(g (s - 1) / N) + 1. Groups left empty (a tie block spanning a cut point
/// swallows the next group) are dropped, so fewer than g groups can result, and
/// df = (groups formed) - 2 shrinks with them. Without ties the group sizes are
/// ceil(kN/g) - ceil((k-1)N/g), e.g. 6,5,5,5,5,6,5,5,5,5 for N = 52.
///
/// **Relation to SPSS.** IBM SPSS Statistics 24 Algorithms (LOGISTIC REGRESSION,
/// "Hosmer-Lemeshow Goodness-of-Fit Statistic") forms the groups by the deciles of
/// the sorted predicted probabilities, keeps observations with the same covariate
/// pattern ("blocks") in one group and so may form fewer than 10 groups. This rule
/// is that construction with the decile boundary placement stated exactly. The
/// manual's text does not pin down on which side of a boundary an observation at
/// a non-integer decile position (kN/10 not an integer) or a block spanning a
/// boundary goes, and no SPSS output was available to check this: with N not a
/// multiple of 10, or with tie blocks across a boundary, SPSS's group sizes (and so
/// chi2) may differ from these. The statistic on given groups is the same.
///
/// **Relation to SAS.** PROC LOGISTIC's LACKFIT uses a sequential rule instead:
/// target size M = floor(N/10 + 0.5); a tie block of size b joins the current
/// group (holding c) while c < M and c + floor(b/2) <= M, else it opens a new group,
/// and a last group of at most floor(0.05 N) is merged into the previous one. It can
/// form more than 10 groups (11 for the 32 Spector observations: ten of 3 and one of
/// 2). `tests/peer/stats_fixtures.py` records the SAS-rule result for information.
///
/// **Statistic** (Hosmer & Lemeshow 2000, "Applied Logistic Regression", 2nd ed.,
/// sec. 5.2.2, eq. 5.9): with group sizes n_j, O1 = sum y, E1 = sum p_hat, O0 = n_j -
/// O1, E0 = n_j - E1: chi2 = sum_j (O1 - E1)^2/E1 + (O0 - E0)^2/E0 = sum_j (O1 -
/// E1)^2 / (E1 (1 - E1/n_j)), compared with chi2(g - 2).
///
/// # Errors
/// Length mismatch; y not 0/1 or p_hat outside [0, 1] or non-finite (NaN not
/// allowed: pass the used rows only, e.g. [`crate::study::stats::Logit::used_rows`]);
/// `groups < 3`; fewer than 3 groups formed (df would be < 1); a group whose
/// expected count of 0 or 1 is zero.
pub fn hosmer_lemeshow(y: &[f64], p_hat: &[f64], groups: usize) -> Result<HosmerLemeshow> {
    if y.len() != p_hat.len() {
        return Err(StatsError::LengthMismatch {
            what: "p_hat".into(),
            expected: y.len(),
            found: p_hat.len(),
        });
    }
    if groups < 3 {
        return Err(StatsError::InvalidArgument(format!(
            "hosmer_lemeshow: at least 3 groups are needed (got {groups})"
        )));
    }
    let n = y.len();
    if n == 0 {
        return Err(StatsError::Empty { what: "y".into() });
    }
    for i in 0..n {
        if !(y[i] == 0.0 || y[i] == 1.0) {
            return Err(StatsError::OutcomeNotBinary {
                name: "y".into(),
                index: i,
                value: y[i],
            });
        }
        if !(0.0..=1.0).contains(&p_hat[i]) {
            return Err(StatsError::InvalidArgument(format!(
                "hosmer_lemeshow: p_hat row {i} is {}, not a probability",
                p_hat[i]
            )));
        }
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| p_hat[a].total_cmp(&p_hat[b]));

    let mut out: Vec<HlGroup> = Vec::new();
    let mut current: Option<usize> = None;
    let mut s = 0;
    while s < n {
        let mut e = s;
        while e + 1 < n && p_hat[order[e + 1]] == p_hat[order[s]] {
            e += 1;
        }
        // block = sorted positions s..=e (0-based); group label floor(g s / N).
        let label = groups * s / n;
        if current != Some(label) {
            out.push(HlGroup {
                n: 0,
                observed_1: 0.0,
                expected_1: 0.0,
                observed_0: 0.0,
                expected_0: 0.0,
                p_low: p_hat[order[s]],
                p_high: p_hat[order[s]],
            });
            current = Some(label);
        }
        let g = out.last_mut().expect("a group was just pushed");
        for &i in &order[s..=e] {
            g.n += 1;
            g.observed_1 += y[i];
            g.expected_1 += p_hat[i];
        }
        g.p_high = p_hat[order[e]];
        s = e + 1;
    }
    let mut chi2 = 0.0;
    for (j, g) in out.iter_mut().enumerate() {
        g.observed_0 = g.n as f64 - g.observed_1;
        g.expected_0 = g.n as f64 - g.expected_1;
        if g.expected_1 <= 0.0 || g.expected_0 <= 0.0 {
            return Err(StatsError::NotEstimable {
                reason: format!(
                    "Hosmer-Lemeshow group {} has an expected count of {} equal to 0 \
                     (all fitted probabilities {}): the statistic is undefined",
                    j + 1,
                    if g.expected_1 <= 0.0 {
                        "y = 1"
                    } else {
                        "y = 0"
                    },
                    if g.expected_1 <= 0.0 { "0" } else { "1" }
                ),
            });
        }
        chi2 += (g.observed_1 - g.expected_1).powi(2) / g.expected_1
            + (g.observed_0 - g.expected_0).powi(2) / g.expected_0;
    }
    if out.len() < 3 {
        return Err(StatsError::NotEstimable {
            reason: format!(
                "the Hosmer-Lemeshow test formed only {} group(s) (ties in the fitted \
                 probabilities, i.e. few covariate patterns): at least 3 are needed for \
                 df = groups - 2 >= 1",
                out.len()
            ),
        });
    }
    let df = out.len() - 2;
    Ok(HosmerLemeshow {
        p: chi2_sf(chi2, df as f64),
        groups: out,
        chi2,
        df,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::stats::logit::{logit, LogitOptions};
    use crate::study::stats::testutil::{close, fixture, num, nums};
    use serde_json::Value;

    fn check(h: &HosmerLemeshow, want: &Value) {
        let wg = want["groups"].as_array().unwrap();
        assert_eq!(h.groups.len(), wg.len());
        for (g, w) in h.groups.iter().zip(wg) {
            assert_eq!(g.n as u64, w["n"].as_u64().unwrap());
            assert_eq!(g.observed_1, num(&w["observed_1"]));
            assert_eq!(g.observed_0, num(&w["observed_0"]));
            close("hl.expected", g.expected_1, num(&w["expected_1"]));
            close("hl.expected", g.expected_0, num(&w["expected_0"]));
            close("hl.p_range", g.p_low, num(&w["p_low"]));
            close("hl.p_range", g.p_high, num(&w["p_high"]));
        }
        close("hl.chi2", h.chi2, num(&want["chi2"]));
        close("hl.p", h.p, num(&want["p"]));
        assert_eq!(h.df as u64, want["df"].as_u64().unwrap());
    }

    #[test]
    fn matches_independent_python_on_statsmodels_fits() {
        for (file, y_key) in [
            ("spector.json", "GRADE"),
            ("study.json", "dizzy"),
            ("hl_ties.json", "y"),
        ] {
            let f = fixture(file);
            let y = nums(&f["data"][y_key]);
            // on the peer's (statsmodels) fitted probabilities
            let h = hosmer_lemeshow(&y, &nums(&f["logit"]["fitted"]), 10).unwrap();
            check(&h, &f["hosmer_lemeshow"]);
        }
    }

    #[test]
    fn matches_on_our_own_fits() {
        let f = fixture("spector.json");
        let names: Vec<String> = ["GPA", "TUCE", "PSI"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let x: Vec<Vec<f64>> = names.iter().map(|n| nums(&f["data"][n.as_str()])).collect();
        let y = nums(&f["data"]["GRADE"]);
        let fit = logit(&y, &x, &names, LogitOptions::default()).unwrap();
        let h = hosmer_lemeshow(&y, &fit.fitted, 10).unwrap();
        check(&h, &f["hosmer_lemeshow"]);
        assert_eq!(
            h.groups.iter().map(|g| g.n).collect::<Vec<_>>(),
            [4, 3, 3, 3, 3, 4, 3, 3, 3, 3]
        );

        // ties: 6 covariate patterns -> fewer than 10 groups, blocks never split
        let f = fixture("hl_ties.json");
        let names: Vec<String> = ["level", "sex"].iter().map(|s| s.to_string()).collect();
        let x: Vec<Vec<f64>> = names.iter().map(|n| nums(&f["data"][n.as_str()])).collect();
        let y = nums(&f["data"]["y"]);
        let fit = logit(&y, &x, &names, LogitOptions::default()).unwrap();
        let h = hosmer_lemeshow(&y, &fit.fitted, 10).unwrap();
        check(&h, &f["hosmer_lemeshow"]);
        assert!(h.groups.len() < 10);
        for g in &h.groups {
            assert_eq!(g.p_low, g.p_high, "one covariate pattern per group here");
        }
    }

    #[test]
    fn grouping_rule_by_hand() {
        // 12 distinct probabilities, 10 groups: sizes ceil(12k/10) - ceil(12(k-1)/10)
        let p: Vec<f64> = (1..=12).map(|i| i as f64 / 13.0).collect();
        let y: Vec<f64> = (0..12).map(|i| (i % 2) as f64).collect();
        let h = hosmer_lemeshow(&y, &p, 10).unwrap();
        let sizes: Vec<usize> = h.groups.iter().map(|g| g.n).collect();
        assert_eq!(sizes, [2, 1, 1, 1, 1, 2, 1, 1, 1, 1]);
        assert_eq!(h.df, 8);
        // a tie block of 5 at positions 2..=6 (1-based) swallows groups 2..=5
        let p = [0.1, 0.2, 0.2, 0.2, 0.2, 0.2, 0.3, 0.4, 0.5, 0.6];
        let y = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 1.0];
        let h = hosmer_lemeshow(&y, &p, 10).unwrap();
        let sizes: Vec<usize> = h.groups.iter().map(|g| g.n).collect();
        assert_eq!(sizes, [1, 5, 1, 1, 1, 1]);
        assert_eq!(h.df, 4);
        let g = &h.groups[1];
        assert_eq!((g.observed_1, g.observed_0), (2.0, 3.0));
        assert!((g.expected_1 - 1.0).abs() < 1e-15);
        // chi2 by hand: sum (O1 - E1)^2 / (E1 (1 - E1 / n))
        let want: f64 = h
            .groups
            .iter()
            .map(|g| {
                (g.observed_1 - g.expected_1).powi(2)
                    / (g.expected_1 * (1.0 - g.expected_1 / g.n as f64))
            })
            .sum();
        assert!((h.chi2 - want).abs() < 1e-12 * want);
    }

    #[test]
    fn errors() {
        assert!(hosmer_lemeshow(&[0.0, 1.0], &[0.5], 10).is_err());
        assert!(hosmer_lemeshow(&[0.0, 1.0, 2.0], &[0.5; 3], 10).is_err());
        assert!(hosmer_lemeshow(&[0.0, 1.0, 1.0], &[0.5, f64::NAN, 0.2], 10).is_err());
        assert!(hosmer_lemeshow(&[0.0, 1.0, 1.0], &[0.1, 0.2, 0.3], 2).is_err());
        let e = hosmer_lemeshow(&[0.0, 1.0, 1.0, 0.0], &[0.5; 4], 10).unwrap_err();
        assert!(e.to_string().contains("only 1 group"), "{e}");
        assert!(hosmer_lemeshow(&[], &[], 10).is_err());
    }
}
