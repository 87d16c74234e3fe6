//! Crosstabs and the rows of SPSS's "Chi-Square Tests" table (CROSSTABS
//! /STATISTICS=CHISQ), with Fisher's exact test for 2 x 2 tables.

use super::describe::categories;
use super::dist::chi2_sf;
use super::error::{Result, StatsError};
use serde::Serialize;

/// A two-way frequency table of two categorical variables.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Crosstab {
    /// Categories of the first variable (rows), sorted as in
    /// [`crate::study::stats::frequencies`] (numerically when all are numbers).
    pub row_labels: Vec<String>,
    /// Categories of the second variable (columns), sorted likewise.
    pub col_labels: Vec<String>,
    /// `counts[row][col]`.
    pub counts: Vec<Vec<u64>>,
    /// Rows left out because either value was missing (empty after trimming).
    pub dropped: usize,
}

/// Cross-tabulates `a` (rows) by `b` (columns). A pair with an empty value (after
/// trimming) in either is dropped and counted in [`Crosstab::dropped`]; only
/// categories that occur in complete pairs get a row or column (as SPSS, which
/// drops incomplete cases listwise). If the lengths differ, the extra values of the
/// longer slice count as incomplete pairs.
pub fn crosstab(a: &[String], b: &[String]) -> Crosstab {
    let n = a.len().min(b.len());
    let complete: Vec<usize> = (0..n)
        .filter(|&i| !a[i].trim().is_empty() && !b[i].trim().is_empty())
        .collect();
    let dropped = a.len().max(b.len()) - complete.len();
    let ca: Vec<String> = complete.iter().map(|&i| a[i].clone()).collect();
    let cb: Vec<String> = complete.iter().map(|&i| b[i].clone()).collect();
    let (row_labels, ri) = categories(&ca);
    let (col_labels, ci) = categories(&cb);
    let mut counts = vec![vec![0u64; col_labels.len()]; row_labels.len()];
    for (r, c) in ri.iter().zip(&ci) {
        if let (Some(r), Some(c)) = (r, c) {
            counts[*r][*c] += 1;
        }
    }
    Crosstab {
        row_labels,
        col_labels,
        counts,
        dropped,
    }
}

/// Fisher's exact test of a 2 x 2 table [[a, b], [c, d]].
///
/// Under independence with fixed margins, a is hypergeometric: N = a+b+c+d, row-1
/// total K = a+b, column-1 total m = a+c, P(X = x) = C(K, x) C(N-K, m-x) / C(N, m).
/// * `p_less` = P(X <= a), `p_greater` = P(X >= a) (scipy's alternative="less" /
///   "greater": odds ratio < 1 / > 1);
/// * `p_two_sided` = sum of P(X = x) over all x with P(X = x) <= P(X = a) (1 + 1e-7),
///   the rule of R's fisher.test (relative tolerance 1e-7 for probabilities equal up
///   to rounding). scipy 1.17 uses 1 + 1e-14 instead; both count mathematically
///   equal probabilities, and they differ only for probabilities that are
///   different but closer than 1e-7 relatively.
/// * SPSS prints `p_two_sided` as "Exact Sig. (2-sided)" and min(p_less, p_greater)
///   as "Exact Sig. (1-sided)".
///
/// Exact arithmetic scheme: the probabilities are built from the mode outwards with
/// the ratio P(x+1)/P(x) = (K-x)(m-x) / ((x+1)(N-K-m+x+1)) and normalized by their
/// sum, so no factorial, ln-gamma or normal approximation is involved (relative error
/// of order (support size) x 1e-16). Probabilities below about 1e-308 of the mode's
/// underflow to 0.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FisherExact {
    /// Two-sided p-value.
    pub p_two_sided: f64,
    /// One-sided p, P(X <= a).
    pub p_less: f64,
    /// One-sided p, P(X >= a).
    pub p_greater: f64,
}

/// The chi-square tests of an r x c table, as SPSS's "Chi-Square Tests" rows
/// (Agresti 2002, "Categorical Data Analysis", 2nd ed., sec. 3.2; IBM SPSS
/// Statistics 24 Algorithms, CROSSTABS).
///
/// With row totals R_i, column totals C_j, N the total and E_ij = R_i C_j / N:
/// * Pearson: `chi2` = sum (O - E)^2 / E, `df` = (r-1)(c-1), `p` upper tail.
/// * Likelihood ratio: `likelihood_ratio` = G^2 = 2 sum_{O>0} O ln(O / E), same df
///   (scipy chi2_contingency(lambda_="log-likelihood", correction=False)).
/// * Linear-by-linear association: `linear_by_linear` = (N - 1) r^2, r the Pearson
///   correlation of the row and column scores over the N cases, df 1. The scores here
///   are the category positions 1..r and 1..c; SPSS uses the variables' numeric
///   codes, which give the same value when the codes are equally spaced (0/1,
///   1..5, ...); see [`linear_by_linear`] for other scores.
/// * 2 x 2 only: Yates' continuity correction `yates_chi2` = sum (max(0, |O - E| -
///   0.5))^2 / E (SPSS "Continuity Correction"; scipy's correction=True moves each O
///   by at most 0.5 towards E, the same thing), df 1; and Fisher's exact test
///   [`FisherExact`]; `None` for other tables.
/// * `cells_expected_below_5`, `min_expected`, and `warning` =
///   "n cells (x%) have expected count less than 5. The minimum expected count is
///   m." (SPSS's footnote) when any E < 5.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChiSquareTests {
    /// Total count N ("N of Valid Cases").
    pub n: u64,
    /// Number of rows r.
    pub rows: usize,
    /// Number of columns c.
    pub cols: usize,
    /// Expected counts E_ij.
    pub expected: Vec<Vec<f64>>,
    /// Pearson chi-square.
    pub chi2: f64,
    /// (r - 1)(c - 1).
    pub df: usize,
    /// p of the Pearson chi-square.
    pub p: f64,
    /// Likelihood-ratio chi-square G^2 (df = `df`).
    pub likelihood_ratio: f64,
    /// p of G^2.
    pub likelihood_ratio_p: f64,
    /// Linear-by-linear association (N - 1) r^2, df 1.
    pub linear_by_linear: f64,
    /// p of the linear-by-linear statistic.
    pub linear_by_linear_p: f64,
    /// Yates-corrected chi-square (2 x 2 only).
    pub yates_chi2: Option<f64>,
    /// p of the Yates-corrected chi-square (2 x 2 only).
    pub yates_p: Option<f64>,
    /// Fisher's exact two-sided p (2 x 2 only; = `fisher.p_two_sided`).
    pub fisher_p: Option<f64>,
    /// Fisher's exact test (2 x 2 only).
    pub fisher: Option<FisherExact>,
    /// Cells with expected count < 5.
    pub cells_expected_below_5: usize,
    /// Smallest expected count.
    pub min_expected: f64,
    /// SPSS's footnote when any expected count is below 5.
    pub warning: Option<String>,
}

/// The `{"chi2","df","p","yates_chi2","yates_p","fisher_p"}` summary of a table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChiSquareSummary {
    /// Pearson chi-square.
    pub chi2: f64,
    /// Degrees of freedom.
    pub df: usize,
    /// p of the Pearson chi-square.
    pub p: f64,
    /// Yates-corrected chi-square (2 x 2 only).
    pub yates_chi2: Option<f64>,
    /// Its p (2 x 2 only).
    pub yates_p: Option<f64>,
    /// Fisher's exact two-sided p (2 x 2 only).
    pub fisher_p: Option<f64>,
}

impl ChiSquareTests {
    /// The summary a CLI emits as JSON.
    pub fn summary(&self) -> ChiSquareSummary {
        ChiSquareSummary {
            chi2: self.chi2,
            df: self.df,
            p: self.p,
            yates_chi2: self.yates_chi2,
            yates_p: self.yates_p,
            fisher_p: self.fisher_p,
        }
    }
}

/// Shape and margins of a validated table.
struct Margins {
    r: usize,
    c: usize,
    row_tot: Vec<u64>,
    col_tot: Vec<u64>,
    n: u64,
}

fn check_table(counts: &[Vec<u64>]) -> Result<Margins> {
    let r = counts.len();
    if r == 0 || counts[0].is_empty() {
        return Err(StatsError::Empty {
            what: "contingency table".into(),
        });
    }
    let c = counts[0].len();
    for (i, row) in counts.iter().enumerate() {
        if row.len() != c {
            return Err(StatsError::LengthMismatch {
                what: format!("table row {i}"),
                expected: c,
                found: row.len(),
            });
        }
    }
    if r < 2 || c < 2 {
        return Err(StatsError::InvalidArgument(format!(
            "a chi-square test needs at least 2 rows and 2 columns (the table is {r} x {c}): \
             one of the variables has a single category"
        )));
    }
    let row_tot: Vec<u64> = counts.iter().map(|row| row.iter().sum()).collect();
    let col_tot: Vec<u64> = (0..c)
        .map(|j| counts.iter().map(|row| row[j]).sum())
        .collect();
    let n: u64 = row_tot.iter().sum();
    if n == 0 {
        return Err(StatsError::Empty {
            what: "contingency table (all counts are 0)".into(),
        });
    }
    if let Some(i) = row_tot.iter().position(|&t| t == 0) {
        return Err(StatsError::ZeroMargin {
            kind: "row",
            index: i,
            label: String::new(),
        });
    }
    if let Some(j) = col_tot.iter().position(|&t| t == 0) {
        return Err(StatsError::ZeroMargin {
            kind: "column",
            index: j,
            label: String::new(),
        });
    }
    Ok(Margins {
        r,
        c,
        row_tot,
        col_tot,
        n,
    })
}

/// Linear-by-linear association M^2 = (N - 1) r^2 (df 1) of a table with the given
/// row and column scores (SPSS uses the variables' numeric codes), and its p.
///
/// r is the Pearson correlation of (row score, column score) over the N cases:
/// r = sum_ij n_ij (u_i - ubar)(v_j - vbar) / sqrt(sum_i R_i (u_i - ubar)^2 sum_j C_j
/// (v_j - vbar)^2) (Agresti 2002, sec. 3.4.1).
///
/// # Errors
/// As [`chi_square`], and score vectors of the wrong length or with zero variance.
pub fn linear_by_linear(
    counts: &[Vec<u64>],
    row_scores: &[f64],
    col_scores: &[f64],
) -> Result<(f64, f64)> {
    let Margins {
        r,
        c,
        row_tot,
        col_tot,
        n,
    } = check_table(counts)?;
    if row_scores.len() != r || col_scores.len() != c {
        return Err(StatsError::InvalidArgument(format!(
            "linear_by_linear: {} row and {} column scores for a {r} x {c} table",
            row_scores.len(),
            col_scores.len()
        )));
    }
    let nf = n as f64;
    let um: f64 = (0..r)
        .map(|i| row_tot[i] as f64 * row_scores[i])
        .sum::<f64>()
        / nf;
    let vm: f64 = (0..c)
        .map(|j| col_tot[j] as f64 * col_scores[j])
        .sum::<f64>()
        / nf;
    let mut cov = 0.0;
    for i in 0..r {
        for j in 0..c {
            cov += counts[i][j] as f64 * (row_scores[i] - um) * (col_scores[j] - vm);
        }
    }
    let vu: f64 = (0..r)
        .map(|i| row_tot[i] as f64 * (row_scores[i] - um).powi(2))
        .sum();
    let vv: f64 = (0..c)
        .map(|j| col_tot[j] as f64 * (col_scores[j] - vm).powi(2))
        .sum();
    if !(vu > 0.0 && vv > 0.0) {
        return Err(StatsError::InvalidArgument(
            "linear_by_linear: the scores have no variance over the table".into(),
        ));
    }
    let rr = cov / (vu * vv).sqrt();
    let m2 = (nf - 1.0) * rr * rr;
    Ok((m2, chi2_sf(m2, 1.0)))
}

/// Fisher's exact test of [[a, b], [c, d]] (formulas: [`FisherExact`]).
pub fn fisher_exact(a: u64, b: u64, c: u64, d: u64) -> FisherExact {
    let big_k = a + b; // row 1 total
    let m = a + c; // column 1 total
    let n = a + b + c + d;
    if n == 0 || big_k == 0 || m == 0 || big_k == n || m == n {
        // One table only with these margins.
        return FisherExact {
            p_two_sided: 1.0,
            p_less: 1.0,
            p_greater: 1.0,
        };
    }
    let lo = (big_k + m).saturating_sub(n);
    let hi = big_k.min(m);
    let len = (hi - lo + 1) as usize;
    // mode of the hypergeometric distribution
    let mode =
        (((big_k + 1) as f64 * (m + 1) as f64 / (n + 2) as f64).floor() as u64).clamp(lo, hi);
    let mut w = vec![0.0f64; len];
    let im = (mode - lo) as usize;
    w[im] = 1.0;
    let (kf, mf, nf) = (big_k as f64, m as f64, n as f64);
    // upwards: P(x+1)/P(x) = (K-x)(m-x) / ((x+1)(N-K-m+x+1))
    for i in im..len - 1 {
        let x = (lo + i as u64) as f64;
        w[i + 1] = w[i] * ((kf - x) * (mf - x)) / ((x + 1.0) * (nf - kf - mf + x + 1.0));
    }
    // downwards: P(x-1)/P(x) = x (N-K-m+x) / ((K-x+1)(m-x+1))
    for i in (1..=im).rev() {
        let x = (lo + i as u64) as f64;
        w[i - 1] = w[i] * (x * (nf - kf - mf + x)) / ((kf - x + 1.0) * (mf - x + 1.0));
    }
    // Sum small to large (the tails first) for accuracy.
    let sum_sorted = |mut v: Vec<f64>| -> f64 {
        v.sort_by(f64::total_cmp);
        v.iter().sum()
    };
    let total = sum_sorted(w.clone());
    let ia = (a - lo) as usize;
    let pa = w[ia];
    let p_less = (sum_sorted(w[..=ia].to_vec()) / total).min(1.0);
    let p_greater = (sum_sorted(w[ia..].to_vec()) / total).min(1.0);
    let cutoff = pa * (1.0 + 1e-7);
    let p_two = (sum_sorted(w.iter().copied().filter(|&v| v <= cutoff).collect()) / total).min(1.0);
    FisherExact {
        p_two_sided: p_two,
        p_less,
        p_greater,
    }
}

/// The chi-square tests of an r x c table of counts (`counts[row][col]`); formulas
/// in [`ChiSquareTests`].
///
/// # Errors
/// An empty table or all counts 0 ([`StatsError::Empty`]); ragged rows; fewer than 2
/// rows or columns; a row or column of zeros ([`StatsError::ZeroMargin`], naming
/// its 0-based index: its expected counts would be 0 -- scipy raises too).
pub fn chi_square(counts: &[Vec<u64>]) -> Result<ChiSquareTests> {
    let Margins {
        r,
        c,
        row_tot,
        col_tot,
        n,
    } = check_table(counts)?;
    let nf = n as f64;
    let mut expected = vec![vec![0.0; c]; r];
    let mut chi2 = 0.0;
    let mut g2 = 0.0;
    let mut below5 = 0usize;
    let mut min_e = f64::INFINITY;
    for i in 0..r {
        for j in 0..c {
            let e = row_tot[i] as f64 * col_tot[j] as f64 / nf;
            expected[i][j] = e;
            let o = counts[i][j] as f64;
            chi2 += (o - e) * (o - e) / e;
            if o > 0.0 {
                g2 += o * (o / e).ln();
            }
            if e < 5.0 {
                below5 += 1;
            }
            min_e = min_e.min(e);
        }
    }
    g2 *= 2.0;
    let df = (r - 1) * (c - 1);
    let dff = df as f64;
    let rs: Vec<f64> = (1..=r).map(|i| i as f64).collect();
    let cs: Vec<f64> = (1..=c).map(|j| j as f64).collect();
    let (lbl, lbl_p) = linear_by_linear(counts, &rs, &cs)?;
    let (yates_chi2, yates_p, fisher) = if r == 2 && c == 2 {
        let mut y = 0.0;
        for i in 0..2 {
            for j in 0..2 {
                let e = expected[i][j];
                let d = ((counts[i][j] as f64 - e).abs() - 0.5).max(0.0);
                y += d * d / e;
            }
        }
        let f = fisher_exact(counts[0][0], counts[0][1], counts[1][0], counts[1][1]);
        (Some(y), Some(chi2_sf(y, 1.0)), Some(f))
    } else {
        (None, None, None)
    };
    let cells = r * c;
    let warning = (below5 > 0).then(|| {
        format!(
            "{below5} cells ({:.1}%) have expected count less than 5. The minimum expected \
             count is {min_e:.2}.",
            100.0 * below5 as f64 / cells as f64
        )
    });
    Ok(ChiSquareTests {
        n,
        rows: r,
        cols: c,
        expected,
        chi2,
        df,
        p: chi2_sf(chi2, dff),
        likelihood_ratio: g2,
        likelihood_ratio_p: chi2_sf(g2, dff),
        linear_by_linear: lbl,
        linear_by_linear_p: lbl_p,
        yates_chi2,
        yates_p,
        fisher_p: fisher.as_ref().map(|f| f.p_two_sided),
        fisher,
        cells_expected_below_5: below5,
        min_expected: min_e,
        warning,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::stats::testutil::{close, fixture, num};
    use serde_json::Value;

    fn table(v: &Value) -> Vec<Vec<u64>> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|r| {
                r.as_array()
                    .unwrap()
                    .iter()
                    .map(|c| c.as_u64().unwrap())
                    .collect()
            })
            .collect()
    }

    #[test]
    fn matches_scipy() {
        let f = fixture("chi2.json");
        let cases = f["cases"].as_array().unwrap();
        assert!(cases.len() >= 10);
        let mut two_by_two = 0;
        for case in cases {
            let name = case["name"].as_str().unwrap();
            let t = table(&case["table"]);
            let r = chi_square(&t).unwrap_or_else(|e| panic!("{name}: {e}"));
            close("chi2.pearson", r.chi2, num(&case["chi2"]));
            close("chi2.pearson_p", r.p, num(&case["p"]));
            assert_eq!(r.df as u64, case["df"].as_u64().unwrap(), "{name}");
            close("chi2.g2", r.likelihood_ratio, num(&case["g2"]));
            close("chi2.g2_p", r.likelihood_ratio_p, num(&case["g2_p"]));
            close(
                "chi2.linear_by_linear",
                r.linear_by_linear,
                num(&case["linear_by_linear"]),
            );
            close(
                "chi2.linear_by_linear_p",
                r.linear_by_linear_p,
                num(&case["linear_by_linear_p"]),
            );
            for (row, want) in r.expected.iter().zip(case["expected"].as_array().unwrap()) {
                for (e, w) in row.iter().zip(want.as_array().unwrap()) {
                    close("chi2.expected", *e, num(w));
                }
            }
            assert_eq!(
                r.cells_expected_below_5 as u64,
                case["cells_expected_below_5"].as_u64().unwrap(),
                "{name}"
            );
            close(
                "chi2.min_expected",
                r.min_expected,
                num(&case["min_expected"]),
            );
            assert_eq!(r.warning.is_some(), r.cells_expected_below_5 > 0);
            if t.len() == 2 && t[0].len() == 2 {
                two_by_two += 1;
                close(
                    "chi2.yates",
                    r.yates_chi2.unwrap(),
                    num(&case["yates_chi2"]),
                );
                close("chi2.yates_p", r.yates_p.unwrap(), num(&case["yates_p"]));
                let fe = r.fisher.as_ref().unwrap();
                close("chi2.fisher_p", fe.p_two_sided, num(&case["fisher_p"]));
                close("chi2.fisher_p", r.fisher_p.unwrap(), num(&case["fisher_p"]));
                close(
                    "chi2.fisher_one_sided",
                    fe.p_less,
                    num(&case["fisher_p_less"]),
                );
                close(
                    "chi2.fisher_one_sided",
                    fe.p_greater,
                    num(&case["fisher_p_greater"]),
                );
            } else {
                assert!(r.yates_chi2.is_none() && r.fisher.is_none() && r.fisher_p.is_none());
            }
        }
        assert!(two_by_two >= 6);
    }

    #[test]
    fn spss_footnote_and_summary_json() {
        let r = chi_square(&[vec![2, 7], vec![8, 2]]).unwrap();
        assert_eq!(r.cells_expected_below_5, 3);
        assert_eq!(
            r.warning.as_deref(),
            Some("3 cells (75.0%) have expected count less than 5. The minimum expected count is 4.26.")
        );
        let j = serde_json::to_value(r.summary()).unwrap();
        let keys: Vec<&String> = j.as_object().unwrap().keys().collect();
        assert_eq!(keys.len(), 6);
        for k in ["chi2", "df", "p", "yates_chi2", "yates_p", "fisher_p"] {
            assert!(j[k].is_number(), "{k}");
        }
        let r = chi_square(&[vec![10, 20, 30], vec![25, 15, 5]]).unwrap();
        let j = serde_json::to_value(r.summary()).unwrap();
        assert!(j["yates_chi2"].is_null() && j["fisher_p"].is_null());
        assert!(r.warning.is_none());
    }

    #[test]
    fn zero_margins_and_bad_tables_are_errors() {
        let e = chi_square(&[vec![0, 0], vec![3, 4]]).unwrap_err();
        assert_eq!(
            e,
            StatsError::ZeroMargin {
                kind: "row",
                index: 0,
                label: String::new()
            }
        );
        assert!(e.to_string().contains("row 0"), "{e}");
        let e = chi_square(&[vec![0, 3], vec![0, 4]]).unwrap_err();
        assert!(e.to_string().starts_with("column 0"), "{e}");
        assert!(chi_square(&[]).is_err());
        assert!(chi_square(&[vec![]]).is_err());
        assert!(chi_square(&[vec![1, 2]]).is_err());
        assert!(chi_square(&[vec![1, 2], vec![3]]).is_err());
        assert!(chi_square(&[vec![0, 0], vec![0, 0]]).is_err());
    }

    #[test]
    fn fisher_by_hand() {
        // [[1, 9], [11, 3]]: the classic tea-tasting-like table; P(X = x) by direct
        // binomial coefficients, N = 24, K = 10, m = 12.
        fn choose(n: u64, k: u64) -> f64 {
            (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
        }
        let pmf = |x: u64| choose(10, x) * choose(14, 12 - x) / choose(24, 12);
        let f = fisher_exact(1, 9, 11, 3);
        let less: f64 = (0..=1).map(pmf).sum();
        let greater: f64 = (1..=10).map(pmf).sum();
        let p1 = pmf(1);
        let two: f64 = (0..=10).map(pmf).filter(|&v| v <= p1 * (1.0 + 1e-7)).sum();
        assert!((f.p_less - less).abs() < 1e-14 * less.max(1e-300) + 1e-16);
        assert!((f.p_greater - greater).abs() < 1e-13);
        assert!((f.p_two_sided - two).abs() < 1e-13 * two);
        // symmetric table: p = 1
        assert_eq!(fisher_exact(5, 5, 5, 5).p_two_sided, 1.0);
    }

    #[test]
    fn crosstab_like_spss() {
        let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        let ct = crosstab(
            &s(&["1", "0", "1", "", "0", "10", "2"]),
            &s(&["yes", "no", "no", "yes", " ", "yes", "no"]),
        );
        assert_eq!(ct.row_labels, ["0", "1", "2", "10"]);
        assert_eq!(ct.col_labels, ["no", "yes"]);
        assert_eq!(
            ct.counts,
            vec![vec![1, 0], vec![1, 1], vec![1, 0], vec![0, 1]]
        );
        assert_eq!(ct.dropped, 2);
        let ct = crosstab(&s(&["a", "b", "a"]), &s(&["x", "y"]));
        assert_eq!(ct.dropped, 1);
        assert_eq!(ct.counts.iter().flatten().sum::<u64>(), 2);
    }
}
