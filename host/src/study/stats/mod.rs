//! Statistics for the study analysis: the numbers SPSS Statistics 24 prints for
//! the thesis's analyses, in plain Rust with every formula documented.
//!
//! | SPSS procedure / table | here |
//! | --- | --- |
//! | DESCRIPTIVES, EXAMINE ("Descriptive Statistics") | [`describe`] -> [`Descriptives`] |
//! | FREQUENCIES ("Frequency", "Percent", "Valid Percent", "Cumulative Percent") | [`frequencies`] -> [`Frequency`] |
//! | RANK /TIES=MEAN | [`average_ranks`] |
//! | NONPAR CORR /PRINT=SPEARMAN ("Correlations") | [`spearman`] -> [`Spearman`]; permutation p: [`spearman_permutation`] |
//! | LOGISTIC REGRESSION ("Variables in the Equation", "Omnibus Tests", "Model Summary", "Classification Table") | [`logit`] -> [`Logit`] |
//! | LOGISTIC REGRESSION /PRINT=GOODFIT ("Hosmer and Lemeshow Test") | [`hosmer_lemeshow`] -> [`HosmerLemeshow`] |
//! | CROSSTABS /STATISTICS=CHISQ ("Chi-Square Tests"), /EXACT | [`crosstab`], [`chi_square`] -> [`ChiSquareTests`], [`fisher_exact`] |
//!
//! Conventions: NaN is a missing value (dropped listwise where several variables
//! are involved); +-infinity is an error. Errors are [`StatsError`], whose messages
//! name the variable; nothing here panics on user data. Every result type is
//! `serde::Serialize` (NaN and infinity serialize as JSON `null`).
//!
//! Reference values: `tests/peer/stats_fixtures.py` (numpy, scipy, statsmodels)
//! writes `tests/fixtures/stats/*.json`, which the unit tests compare to 1e-8
//! relative. Sources: IBM SPSS Statistics 24 Algorithms; Hosmer & Lemeshow (2000),
//! Applied Logistic Regression, 2nd ed.; Agresti (2002), Categorical Data Analysis,
//! 2nd ed.; the scipy.stats and statsmodels documentation.

mod chi2;
mod describe;
mod dist;
mod error;
mod hosmer_lemeshow;
mod linalg;
mod logit;
mod rank;
mod spearman;
#[cfg(test)]
mod testutil;

pub use chi2::{
    chi_square, crosstab, fisher_exact, linear_by_linear, ChiSquareSummary, ChiSquareTests,
    Crosstab, FisherExact,
};
pub use describe::{describe, frequencies, Descriptives, Frequency};
pub use dist::{chi2_sf, normal_two_sided, t_two_sided_from_r};
pub use error::{Result, StatsError};
pub use hosmer_lemeshow::{hosmer_lemeshow, HlGroup, HosmerLemeshow};
pub use logit::{
    logit, Classification, Coefficient, Logit, LogitOptions, Omnibus, COLLINEARITY_TOL,
    PERFECT_FIT_EPS, Z_975,
};
pub use rank::average_ranks;
pub use spearman::{
    spearman, spearman_named, spearman_permutation, spearman_permutation_named, PermutationP,
    Spearman, EXACT_PERMUTATION_MAX_N,
};

/// The API as the `vestib stats` commands and the study report use it (field types
/// included): a compile-time contract for the callers in `output/stats.rs` and
/// `study/report.rs`.
#[cfg(test)]
mod api_contract {
    use super::*;

    fn show<T: std::fmt::Display>(t: T) -> String {
        t.to_string()
    }

    #[test]
    fn callers_compile_and_serialize() {
        let d: Descriptives = describe(&[1.0, 2.0, f64::NAN]).unwrap();
        let _: (String, String, f64, f64, f64, f64) =
            (show(d.n), show(d.missing), d.min, d.max, d.mean, d.median);
        assert_eq!(d.sd.map_or(".".to_string(), |s| format!("{s:.3}")), "0.707");
        let values: Vec<String> = vec!["a".into(), String::new()];
        let f: Vec<Frequency> = frequencies(&values);
        let _: (bool, String, f64, f64, f64) = (
            f[0].value.is_empty(),
            show(f[0].count),
            f[0].percent,
            f[0].valid_percent,
            f[0].cumulative_percent,
        );
        let j = serde_json::json!({"descriptives": d, "frequencies": f});
        assert!(j["frequencies"][1]["valid_percent"].is_null());

        let (x, y) = (vec![1.0, 2.0, 3.0, 4.0], vec![1.0, 3.0, 2.0, 4.0]);
        let s: Spearman = spearman(&x, &y).unwrap();
        let _: (f64, f64, String) = (s.r, s.p, show(s.n));
        let p: PermutationP = spearman_permutation(&x, &y, 100, 1).unwrap();
        let _: (f64, String, u64, bool) = (p.p, show(p.resamples), p.seed, p.exact);

        let yv = vec![0.0, 1.0, 0.0, 1.0, 1.0, f64::NAN];
        let cols = vec![vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]];
        let names = vec!["x".to_string()];
        let fit: Logit = logit(&yv, &cols, &names, LogitOptions::default()).unwrap();
        for c in &fit.coefficients {
            let _: (bool, f64, f64, f64, f64, f64, f64, f64) = (
                c.name == "const",
                c.b,
                c.se,
                c.wald,
                c.p,
                c.odds_ratio,
                c.ci_low,
                c.ci_high,
            );
        }
        let _: (f64, String, f64, f64, f64, f64) = (
            fit.omnibus.chi2,
            show(fit.omnibus.df),
            fit.omnibus.p,
            fit.minus2ll,
            fit.cox_snell_r2,
            fit.nagelkerke_r2,
        );
        let _: (String, String, bool) = (
            show(fit.iterations),
            show(fit.spss_iterations),
            fit.dropped > 0,
        );
        let used: Vec<usize> = (0..yv.len())
            .filter(|&i| !yv[i].is_nan() && cols.iter().all(|c| !c[i].is_nan()))
            .collect();
        assert_eq!(used, fit.used_rows);
        let y_used: Vec<f64> = used.iter().map(|&i| yv[i]).collect();
        let hl = hosmer_lemeshow(&y_used, &fit.fitted, 10).map_err(|e| e.to_string());
        if let Ok(h) = &hl {
            for g in &h.groups {
                let _: (f64, f64, f64, f64, String) = (
                    g.observed_0,
                    g.expected_0,
                    g.observed_1,
                    g.expected_1,
                    show(g.n),
                );
            }
            let _: (f64, String, f64) = (h.chi2, show(h.df), h.p);
        }
        let _ = serde_json::json!({"n": fit.n, "omnibus": {"df": fit.omnibus.df}});

        let a: Vec<String> = ["0", "1", "1", "0"].iter().map(|s| s.to_string()).collect();
        let b: Vec<String> = ["0", "1", "0", "1"].iter().map(|s| s.to_string()).collect();
        let ct: Crosstab = crosstab(&a, &b);
        let r: ChiSquareTests = chi_square(&ct.counts).unwrap();
        let _: u64 = ct.counts[0].iter().sum::<u64>();
        let _: (f64, String, f64, f64, f64, f64, f64, String, f64) = (
            r.chi2,
            show(r.df),
            r.p,
            r.likelihood_ratio,
            r.likelihood_ratio_p,
            r.linear_by_linear,
            r.linear_by_linear_p,
            show(r.n),
            r.min_expected,
        );
        if let (Some(c), Some(p)) = (r.yates_chi2, r.yates_p) {
            let _: (f64, f64) = (c, p);
        }
        let fe: &FisherExact = r.fisher.as_ref().unwrap();
        let _: f64 = fe.p_less.min(fe.p_greater) + fe.p_two_sided;
        let _: f64 = r.cells_expected_below_5 as f64;
        let _: Option<&String> = r.warning.as_ref();
        let _ = serde_json::json!({"rows": ct.row_labels, "columns": ct.col_labels,
            "counts": ct.counts, "warning": r.warning, "fisher_p": r.fisher_p});
    }
}
