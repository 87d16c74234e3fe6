//! `vestib stats describe|spearman|logit|chi2`: one analysis of a CSV's columns,
//! printed as SPSS lays it out or as JSON.

use super::CmdResult;
use std::path::PathBuf;
use std::time::Instant;
use vestib::output::stats as out;
use vestib::study::analysis;
use vestib::table::Table;

/// Which analysis.
#[derive(Clone, Debug)]
pub enum Test {
    /// Descriptives of numeric columns, frequencies of text columns.
    Describe,
    /// Spearman's rho of each column with `y`, with a permutation p when asked.
    Spearman {
        /// The other variable.
        y: String,
        /// Random permutations for a permutation p.
        permutations: Option<usize>,
        /// Seed of the permutations.
        seed: u64,
    },
    /// Binary logistic regression of `y` with its Hosmer-Lemeshow test.
    Logit {
        /// The outcome.
        y: String,
        /// The value of `y` that counts as the event, for text outcomes.
        event: Option<String>,
        /// Hosmer-Lemeshow groups.
        hl_groups: usize,
    },
    /// Crosstab of the (one) column by `y` with its chi-square tests.
    Chi2 {
        /// The columns of the crosstab.
        y: String,
    },
}

/// What `vestib stats` was asked.
#[derive(Clone, Debug)]
pub struct Stats {
    /// The analysis.
    pub test: Test,
    /// The data.
    pub file: PathBuf,
    /// The columns it runs on.
    pub x: Vec<String>,
    /// Print JSON instead of tables.
    pub json: bool,
    /// Print the time spent reading and fitting on stderr.
    pub timings: bool,
}

/// Read the table, run the analysis, print.
pub fn run(a: &Stats) -> CmdResult {
    let t0 = Instant::now();
    let table = Table::read(&a.file).map_err(|e| e.to_string())?;
    let read_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let text = analyse(&table, a).map_err(|e| e.to_string())?;
    let fit_s = t1.elapsed().as_secs_f64();
    print!("{text}");
    if a.timings {
        eprintln!(
            "timings: read {read_s:.3} s ({} rows), analysis {fit_s:.3} s",
            table.len()
        );
    }
    Ok(())
}

fn analyse(t: &Table, a: &Stats) -> Result<String, analysis::AnalysisError> {
    let json = |v: serde_json::Value| format!("{v:#}\n");
    Ok(match &a.test {
        Test::Describe => {
            let cols = analysis::describe_columns(t, &a.x)?;
            match a.json {
                true => json(out::describe_json(&cols)),
                false => out::describe_tables(&cols),
            }
        }
        Test::Spearman {
            y,
            permutations,
            seed,
        } => {
            let r = analysis::spearman_pairs(t, &a.x, y, *permutations, *seed)?;
            match a.json {
                true => json(out::spearman_json(y, &r)),
                false => out::spearman_table(y, &r).render(),
            }
        }
        Test::Logit {
            y,
            event,
            hl_groups,
        } => {
            let fit = analysis::fit_logit(t, &a.x, y, event.as_deref(), *hl_groups)?;
            match a.json {
                true => json(out::logit_json(&fit.fit, fit.hosmer_lemeshow.as_ref().ok())),
                false => out::logit_report(&fit, t.len()),
            }
        }
        Test::Chi2 { y } => {
            let (ct, r) = analysis::crosstab_tests(t, &a.x[0], y)?;
            if a.json {
                json(out::chi2_json(&ct, &r))
            } else {
                if let Some(w) = &r.warning {
                    eprintln!("warning: {w}");
                }
                out::chi2_tables(&a.x[0], y, &ct, &r)
            }
        }
    })
}
