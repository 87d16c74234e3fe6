//! The statistics on a table's columns, as `vestib stats` and the study report run
//! them: the columns are read from a [`Table`] (missing cells dropped as each analysis
//! says), the numbers come from [`crate::study::stats`].

use crate::study::stats::{self, Descriptives, Frequency, HosmerLemeshow, Logit, PermutationP};
use crate::table::{Table, TableError};

/// Why an analysis of a table could not run.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// A column is missing or holds what the analysis cannot use.
    #[error(transparent)]
    Table(#[from] TableError),
    /// `describe` without columns found no numeric one.
    #[error("{}: no column holds numbers; name the columns to describe with --x", path.display())]
    NoNumericColumn {
        /// The table.
        path: std::path::PathBuf,
    },
    /// The statistics refused the data; `what` names the variables.
    #[error("{what}: {source}")]
    Stats {
        /// The variables, e.g. `light_min_per_day vs dhi_total`.
        what: String,
        /// Why.
        #[source]
        source: stats::StatsError,
    },
}

fn stats_err(what: impl Into<String>) -> impl FnOnce(stats::StatsError) -> AnalysisError {
    let what = what.into();
    move |source| AnalysisError::Stats { what, source }
}

/// One described column: numeric (descriptives) or text (frequencies).
#[derive(Clone, Debug)]
pub enum ColumnSummary {
    /// A column of numbers (and missing cells).
    Numeric {
        /// The column's name as in the header.
        name: String,
        /// n, mean, SD, median, min, max.
        descriptives: Descriptives,
    },
    /// A column holding text.
    Text {
        /// The column's name as in the header.
        name: String,
        /// One row per value, missing last.
        frequencies: Vec<Frequency>,
        /// Rows, missing included.
        total: usize,
    },
}

/// Descriptives of the numeric columns, frequencies of the others; with no `names`,
/// every column that holds numbers (and only numbers or missing cells).
pub fn describe_columns(t: &Table, names: &[String]) -> Result<Vec<ColumnSummary>, AnalysisError> {
    let all_numeric: Vec<String>;
    let names = if names.is_empty() {
        all_numeric = (0..t.headers.len())
            .filter(|&c| match t.numeric_at(c) {
                Ok(v) => v.iter().any(|x| !x.is_nan()),
                // A number out of range is an error below, not a text column.
                Err(e) => matches!(e, TableError::OutOfRange { .. }),
            })
            .map(|c| t.headers[c].clone())
            .collect();
        if all_numeric.is_empty() {
            return Err(AnalysisError::NoNumericColumn {
                path: t.path.clone(),
            });
        }
        &all_numeric[..]
    } else {
        names
    };
    names
        .iter()
        .map(|name| {
            let c = t.column(name)?;
            let header = t.headers[c].clone();
            Ok(match t.numeric_at(c) {
                Err(e @ TableError::OutOfRange { .. }) => return Err(e.into()),
                Ok(v) => ColumnSummary::Numeric {
                    descriptives: stats::describe(&v).map_err(stats_err(format!("`{name}`")))?,
                    name: header,
                },
                Err(_) => {
                    let values = t.text(name)?;
                    ColumnSummary::Text {
                        frequencies: stats::frequencies(&values),
                        total: values.len(),
                        name: header,
                    }
                }
            })
        })
        .collect()
}

/// A Spearman correlation of one column with `y`, and its permutation p when asked.
#[derive(Clone, Debug)]
pub struct SpearmanPair {
    /// The column's name as in the header.
    pub x: String,
    /// rho, p, n.
    pub result: stats::Spearman,
    /// The permutation test, when asked.
    pub permutation: Option<PermutationP>,
}

/// Spearman of each of `xs` with `y`, on the pairs where both are present.
pub fn spearman_pairs(
    t: &Table,
    xs: &[String],
    y: &str,
    permutations: Option<usize>,
    seed: u64,
) -> Result<Vec<SpearmanPair>, AnalysisError> {
    let yv = t.numeric(y)?;
    let y_name = t.headers[t.column(y)?].clone();
    xs.iter()
        .map(|x| {
            let xv = t.numeric(x)?;
            // Errors name the columns as the header writes them.
            let names = (t.headers[t.column(x)?].as_str(), y_name.as_str());
            let what = format!("{} vs {}", names.0, names.1);
            let result = stats::spearman_named(&xv, &yv, names.0, names.1)
                .map_err(stats_err(what.clone()))?;
            let permutation = match permutations {
                Some(n) => Some(
                    stats::spearman_permutation_named(&xv, &yv, names, n, seed)
                        .map_err(stats_err(what))?,
                ),
                None => None,
            };
            Ok(SpearmanPair {
                x: names.0.to_string(),
                result,
                permutation,
            })
        })
        .collect()
}

/// A logistic regression and its Hosmer-Lemeshow test (which can fail on its own,
/// e.g. with too few distinct fitted values).
#[derive(Clone, Debug)]
pub struct LogitFit {
    /// The regression.
    pub fit: Logit,
    /// The goodness-of-fit test, or why it was not computed.
    pub hosmer_lemeshow: Result<HosmerLemeshow, stats::StatsError>,
}

/// The logit of `y` (0/1 or two labels, `event` = 1) on the `xs` columns with its
/// Hosmer-Lemeshow test in `hl_groups` groups, rows with a missing value dropped.
pub fn fit_logit(
    t: &Table,
    xs: &[String],
    y: &str,
    event: Option<&str>,
    hl_groups: usize,
) -> Result<LogitFit, AnalysisError> {
    use rayon::prelude::*;
    let yv = t.binary(y, event)?;
    // Columns parse independently: in parallel (a million rows of text each).
    let cols: Vec<Vec<f64>> = xs
        .par_iter()
        .map(|x| t.numeric(x))
        .collect::<Result<_, _>>()?;
    let names: Vec<String> = xs
        .iter()
        .map(|x| t.column(x).map(|c| t.headers[c].clone()))
        .collect::<Result<_, _>>()?;
    let fit = stats::logit(&yv, &cols, &names, stats::LogitOptions::default())
        .map_err(stats_err(format!("logistic regression of `{y}`")))?;
    let y_used: Vec<f64> = fit.used_rows.iter().map(|&i| yv[i]).collect();
    let hosmer_lemeshow = stats::hosmer_lemeshow(&y_used, &fit.fitted, hl_groups);
    Ok(LogitFit {
        fit,
        hosmer_lemeshow,
    })
}

/// Crosstab of two text columns and its chi-square tests.
pub fn crosstab_tests(
    t: &Table,
    x: &str,
    y: &str,
) -> Result<(stats::Crosstab, stats::ChiSquareTests), AnalysisError> {
    let ct = stats::crosstab(&t.text(x)?, &t.text(y)?);
    let tests = stats::chi_square(&ct.counts).map_err(stats_err(format!("{x} by {y}")))?;
    Ok((ct, tests))
}
