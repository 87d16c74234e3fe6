//! Statistics as SPSS's output viewer lays them out ("Descriptive Statistics",
//! "Correlations", "Variables in the Equation", "Omnibus Tests of Model Coefficients",
//! "Model Summary", "Hosmer and Lemeshow Test", "Crosstabulation", "Chi-Square
//! Tests"), and as JSON with fixed keys for other tools.

use super::text_table::{spss, TextTable};
use crate::study::analysis::{ColumnSummary, SpearmanPair};
use crate::study::stats;
use serde_json::{json, Value};

/// The numeric columns' "Descriptive Statistics" table, then a frequency table per text
/// column.
pub fn describe_tables(columns: &[ColumnSummary]) -> String {
    let mut numeric = TextTable::new(
        "Descriptive Statistics",
        &[
            "",
            "N",
            "Missing",
            "Minimum",
            "Maximum",
            "Mean",
            "Std. Deviation",
            "Median",
        ],
    );
    let mut freq_tables = Vec::new();
    for c in columns {
        match c {
            ColumnSummary::Numeric {
                name,
                descriptives: d,
            } => numeric.row(vec![
                name.clone(),
                d.n.to_string(),
                d.missing.to_string(),
                spss(d.min, 3),
                spss(d.max, 3),
                spss(d.mean, 3),
                d.sd.map_or(".".into(), |s| spss(s, 3)),
                spss(d.median, 3),
            ]),
            ColumnSummary::Text {
                name,
                frequencies,
                total,
            } => freq_tables.push(frequency_table(name, frequencies, *total).render()),
        }
    }
    let mut out = String::new();
    if !numeric.rows.is_empty() {
        out.push_str(&numeric.render());
    }
    for f in freq_tables {
        out.push('\n');
        out.push_str(&f);
    }
    out
}

/// SPSS's FREQUENCIES table of one text column.
fn frequency_table(name: &str, f: &[stats::Frequency], total: usize) -> TextTable {
    let mut ft = TextTable::new(
        name,
        &[
            "",
            "Frequency",
            "Percent",
            "Valid Percent",
            "Cumulative Percent",
        ],
    );
    for r in f {
        let missing = r.value.is_empty();
        let valid = |v: f64| {
            if missing {
                String::new()
            } else {
                format!("{v:.1}")
            }
        };
        ft.row(vec![
            if missing {
                "Missing".into()
            } else {
                r.value.clone()
            },
            r.count.to_string(),
            format!("{:.1}", r.percent),
            valid(r.valid_percent),
            valid(r.cumulative_percent),
        ]);
    }
    ft.row(vec![
        "Total".into(),
        total.to_string(),
        "100.0".into(),
        String::new(),
        String::new(),
    ]);
    ft
}

/// The JSON of `vestib stats describe --json`.
pub fn describe_json(columns: &[ColumnSummary]) -> Value {
    let vars: Vec<Value> = columns
        .iter()
        .map(|c| match c {
            ColumnSummary::Numeric { name, descriptives } => {
                json!({"name": name, "descriptives": descriptives})
            }
            ColumnSummary::Text {
                name, frequencies, ..
            } => json!({"name": name, "frequencies": frequencies}),
        })
        .collect();
    json!({ "variables": vars })
}

/// The SPSS "Correlations" table (Spearman's rho) of several variables with one.
pub fn spearman_table(y: &str, results: &[SpearmanPair]) -> TextTable {
    let mut headers = vec!["Spearman's rho".to_string(), String::new()];
    headers.extend(results.iter().map(|r| r.x.clone()));
    let mut tt = TextTable {
        title: "Correlations".into(),
        headers,
        ..TextTable::default()
    };
    let cells = |f: &dyn Fn(&stats::Spearman, &Option<stats::PermutationP>) -> String| {
        results
            .iter()
            .map(|r| f(&r.result, &r.permutation))
            .collect::<Vec<_>>()
    };
    let mut row = |label: &str, first: &str, v: Vec<String>| {
        let mut r = vec![first.to_string(), label.to_string()];
        r.extend(v);
        tt.rows.push(r);
    };
    row("Correlation Coefficient", y, cells(&|r, _| spss(r.r, 3)));
    row("Sig. (2-tailed)", "", cells(&|r, _| spss(r.p, 3)));
    if results.iter().any(|r| r.permutation.is_some()) {
        row(
            "Sig. (permutation)",
            "",
            cells(&|_, p| p.as_ref().map_or(String::new(), |p| spss(p.p, 3))),
        );
    }
    row("N", "", cells(&|r, _| r.n.to_string()));
    if let Some(p) = results.first().and_then(|r| r.permutation.as_ref()) {
        tt.note(if p.exact {
            "Permutation p: exact, over all orderings.".to_string()
        } else {
            format!(
                "Permutation p: {} random permutations, seed {}, p = (1 + b) / (1 + m).",
                p.resamples, p.seed
            )
        });
    }
    tt
}

/// The JSON of `vestib stats spearman --json`: one object, or an array for several
/// `--x` columns.
pub fn spearman_json(y: &str, results: &[SpearmanPair]) -> Value {
    let obj = |r: &SpearmanPair| {
        let s = &r.result;
        let mut o = json!({"x": r.x, "y": y, "n": s.n, "r": s.r, "p": s.p});
        if let Some(p) = &r.permutation {
            o["permutation_p"] = json!(p.p);
            o["permutations"] = json!(p.resamples);
            o["exact"] = json!(p.exact);
        }
        o
    };
    if results.len() == 1 {
        obj(&results[0])
    } else {
        Value::Array(results.iter().map(obj).collect())
    }
}

/// The logit's coefficient table in SPSS's "Variables in the Equation" layout.
fn logit_table(fit: &stats::Logit) -> TextTable {
    let mut tt = TextTable::new(
        "Variables in the Equation",
        &[
            "",
            "B",
            "S.E.",
            "Wald",
            "df",
            "Sig.",
            "Exp(B)",
            "95% C.I. Lower",
            "95% C.I. Upper",
        ],
    );
    for c in &fit.coefficients {
        tt.row(vec![
            if c.name == "const" {
                "Constant".into()
            } else {
                c.name.clone()
            },
            spss(c.b, 3),
            spss(c.se, 3),
            spss(c.wald, 3),
            "1".into(),
            spss(c.p, 3),
            spss(c.odds_ratio, 3),
            if c.name == "const" {
                String::new()
            } else {
                spss(c.ci_low, 3)
            },
            if c.name == "const" {
                String::new()
            } else {
                spss(c.ci_high, 3)
            },
        ]);
    }
    let names: Vec<&str> = fit
        .coefficients
        .iter()
        .filter(|c| c.name != "const")
        .map(|c| c.name.as_str())
        .collect();
    tt.note(format!(
        "a. Variable(s) entered on step 1: {}.",
        names.join(", ")
    ));
    tt
}

/// "Model Summary", "Omnibus Tests" and "Hosmer and Lemeshow Test" as one block.
fn logit_summary_tables(fit: &stats::Logit, hl: Option<&stats::HosmerLemeshow>) -> String {
    let mut om = TextTable::new(
        "Omnibus Tests of Model Coefficients",
        &["", "Chi-square", "df", "Sig."],
    );
    om.row(vec![
        "Model".into(),
        spss(fit.omnibus.chi2, 3),
        fit.omnibus.df.to_string(),
        spss(fit.omnibus.p, 3),
    ]);
    let mut ms = TextTable::new(
        "Model Summary",
        &[
            "Step",
            "-2 Log likelihood",
            "Cox & Snell R Square",
            "Nagelkerke R Square",
        ],
    );
    ms.row(vec![
        "1".into(),
        spss(fit.minus2ll, 3),
        spss(fit.cox_snell_r2, 3),
        spss(fit.nagelkerke_r2, 3),
    ]);
    ms.note(format!(
        "a. Estimation terminated at iteration number {} (full convergence); SPSS's \
         criterion (parameter change < .001) is met at iteration {}.",
        fit.iterations, fit.spss_iterations
    ));
    let mut out = om.render();
    out.push('\n');
    out.push_str(&ms.render());
    if let Some(hl) = hl {
        let mut h = TextTable::new(
            "Hosmer and Lemeshow Test",
            &["Step", "Chi-square", "df", "Sig."],
        );
        h.row(vec![
            "1".into(),
            spss(hl.chi2, 3),
            hl.df.to_string(),
            spss(hl.p, 3),
        ]);
        out.push('\n');
        out.push_str(&h.render());
        let mut ct = TextTable::new(
            "Contingency Table for Hosmer and Lemeshow Test",
            &[
                "Group",
                "y = 0 Observed",
                "y = 0 Expected",
                "y = 1 Observed",
                "y = 1 Expected",
                "Total",
            ],
        );
        for (i, g) in hl.groups.iter().enumerate() {
            ct.row(vec![
                (i + 1).to_string(),
                spss(g.observed_0, 0),
                spss(g.expected_0, 3),
                spss(g.observed_1, 0),
                spss(g.expected_1, 3),
                g.n.to_string(),
            ]);
        }
        out.push('\n');
        out.push_str(&ct.render());
    }
    out
}

/// `vestib stats logit`: the rows left out, the model tables, the Hosmer-Lemeshow
/// test (or why it was not computed) and the coefficients.
pub fn logit_report(fit: &crate::study::analysis::LogitFit, rows: usize) -> String {
    let (f, hl) = (&fit.fit, &fit.hosmer_lemeshow);
    let mut out = String::new();
    if f.dropped > 0 {
        out.push_str(&format!(
            "{} of {} rows left out (a missing value in --y or an --x column).\n\n",
            f.dropped, rows
        ));
    }
    out.push_str(&logit_summary_tables(f, hl.as_ref().ok()));
    if let Err(e) = hl {
        out.push_str(&format!("\nHosmer and Lemeshow Test: not computed: {e}\n"));
    }
    out.push('\n');
    out.push_str(&logit_table(f).render());
    out
}

/// The JSON keys of `vestib stats logit --json`.
pub fn logit_json(fit: &stats::Logit, hl: Option<&stats::HosmerLemeshow>) -> serde_json::Value {
    json!({
        "n": fit.n,
        "coefficients": fit.coefficients.iter().map(|c| json!({
            "name": c.name, "b": c.b, "se": c.se, "wald": c.wald, "p": c.p,
            "odds_ratio": c.odds_ratio, "ci_low": c.ci_low, "ci_high": c.ci_high,
        })).collect::<Vec<_>>(),
        "minus2ll": fit.minus2ll,
        "cox_snell_r2": fit.cox_snell_r2,
        "nagelkerke_r2": fit.nagelkerke_r2,
        "omnibus": {"chi2": fit.omnibus.chi2, "df": fit.omnibus.df, "p": fit.omnibus.p},
        "iterations": fit.iterations,
        "hosmer_lemeshow": hl.map(|h| json!({"chi2": h.chi2, "df": h.df, "p": h.p})),
    })
}

/// SPSS's "Crosstabulation" and "Chi-Square Tests" tables.
pub fn chi2_tables(x: &str, y: &str, ct: &stats::Crosstab, r: &stats::ChiSquareTests) -> String {
    let mut headers = vec![format!("{x} \\ {y}")];
    headers.extend(ct.col_labels.iter().cloned());
    headers.push("Total".into());
    let mut xt = TextTable {
        title: format!("{x} * {y} Crosstabulation (Count)"),
        headers,
        ..TextTable::default()
    };
    let ncol = ct.col_labels.len();
    let mut col_tot = vec![0u64; ncol];
    for (label, row) in ct.row_labels.iter().zip(&ct.counts) {
        let mut cells = vec![label.clone()];
        cells.extend(row.iter().map(|c| c.to_string()));
        cells.push(row.iter().sum::<u64>().to_string());
        for (j, c) in row.iter().enumerate() {
            col_tot[j] += c;
        }
        xt.row(cells);
    }
    let mut cells = vec!["Total".to_string()];
    cells.extend(col_tot.iter().map(|c| c.to_string()));
    cells.push(col_tot.iter().sum::<u64>().to_string());
    xt.row(cells);

    let mut tt = TextTable::new(
        "Chi-Square Tests",
        &[
            "",
            "Value",
            "df",
            "Asymptotic Significance (2-sided)",
            "Exact Sig. (2-sided)",
            "Exact Sig. (1-sided)",
        ],
    );
    tt.row(vec![
        "Pearson Chi-Square".into(),
        spss(r.chi2, 3),
        r.df.to_string(),
        spss(r.p, 3),
        String::new(),
        String::new(),
    ]);
    if let (Some(c), Some(p)) = (r.yates_chi2, r.yates_p) {
        tt.row(vec![
            "Continuity Correction".into(),
            spss(c, 3),
            "1".into(),
            spss(p, 3),
            String::new(),
            String::new(),
        ]);
    }
    tt.row(vec![
        "Likelihood Ratio".into(),
        spss(r.likelihood_ratio, 3),
        r.df.to_string(),
        spss(r.likelihood_ratio_p, 3),
        String::new(),
        String::new(),
    ]);
    if let Some(f) = &r.fisher {
        tt.row(vec![
            "Fisher's Exact Test".into(),
            String::new(),
            String::new(),
            String::new(),
            spss(f.p_two_sided, 3),
            spss(f.p_less.min(f.p_greater), 3),
        ]);
    }
    tt.row(vec![
        "Linear-by-Linear Association".into(),
        spss(r.linear_by_linear, 3),
        "1".into(),
        spss(r.linear_by_linear_p, 3),
        String::new(),
        String::new(),
    ]);
    tt.row(vec![
        "N of Valid Cases".into(),
        r.n.to_string(),
        String::new(),
        String::new(),
        String::new(),
        String::new(),
    ]);
    if r.yates_chi2.is_some() {
        tt.note("a. Computed only for a 2x2 table");
    }
    tt.note(format!(
        "b. {} cells ({:.1}%) have expected count less than 5. The minimum expected count is {}.",
        r.cells_expected_below_5,
        100.0 * r.cells_expected_below_5 as f64 / (ct.counts.len() * ncol).max(1) as f64,
        spss(r.min_expected, 2)
    ));
    let mut out = xt.render();
    out.push('\n');
    out.push_str(&tt.render());
    if let Some(w) = &r.warning {
        out.push_str(&format!("warning: {w}\n"));
    }
    out
}

/// The JSON keys of `vestib stats chi2 --json`.
pub fn chi2_json(ct: &stats::Crosstab, r: &stats::ChiSquareTests) -> serde_json::Value {
    json!({
        "chi2": r.chi2, "df": r.df, "p": r.p,
        "yates_chi2": r.yates_chi2, "yates_p": r.yates_p,
        "fisher_p": r.fisher.as_ref().map(|f| f.p_two_sided),
        "likelihood_ratio": r.likelihood_ratio, "likelihood_ratio_p": r.likelihood_ratio_p,
        "n": r.n, "min_expected": r.min_expected,
        "cells_expected_below_5": r.cells_expected_below_5,
        "rows": ct.row_labels, "columns": ct.col_labels, "counts": ct.counts,
        "warning": r.warning,
    })
}
