//! Binary logistic regression by Newton-Raphson (IRLS), printing what SPSS's
//! LOGISTIC REGRESSION prints: "Variables in the Equation", "Omnibus Tests of Model
//! Coefficients", "Model Summary" and the "Classification Table".
//!
//! Model: P(y = 1 | x) = 1 / (1 + exp(-(b_1 x_1 + ... + b_k x_k + b_0))), fitted by
//! maximum likelihood (Hosmer & Lemeshow 2000, "Applied Logistic Regression", 2nd
//! ed., ch. 1-2; IBM SPSS Statistics 24 Algorithms, LOGISTIC REGRESSION).

use super::describe::compensated_sum;
use super::dist::{chi2_sf, normal_two_sided};
use super::error::{Result, StatsError};
use super::linalg::{mat_vec, pivoted_cholesky, regress_in_gram, spd_inverse};
use serde::Serialize;

/// 97.5 % point of the standard normal (scipy.stats.norm.ppf(0.975)), for the 95 %
/// Wald confidence interval of exp(B) that SPSS prints with `/PRINT=CI(95)`.
pub const Z_975: f64 = 1.959963984540054;

/// A fitted probability within this distance of 0 or 1 (on the side of the observed
/// outcome) counts as a perfect prediction in the separation rule.
pub const PERFECT_FIT_EPS: f64 = 1e-10;

/// Tolerance of the collinearity test: a predictor whose 1 - R^2 on the others
/// (intercept included, i.e. after centring) is at most this is "exactly"
/// collinear (variance inflation factor >= 1e10).
pub const COLLINEARITY_TOL: f64 = 1e-10;

/// Iteration controls of [`logit`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LogitOptions {
    /// Maximum Newton-Raphson iterations (default 100).
    pub max_iter: usize,
    /// Convergence: stop when |b_j(t) - b_j(t-1)| < tol max(1, |b_j(t)|) for every j
    /// (absolute for |b| <= 1, relative beyond; default 1e-10).
    pub tol: f64,
    /// Classification cut-off: predicted 1 when the fitted probability is > cut
    /// (default 0.5, SPSS's CUT(.5)).
    pub cut: f64,
}

impl Default for LogitOptions {
    fn default() -> Self {
        LogitOptions {
            max_iter: 100,
            tol: 1e-10,
            cut: 0.5,
        }
    }
}

/// One row of SPSS's "Variables in the Equation".
///
/// * `b`: the maximum-likelihood coefficient B.
/// * `se` = sqrt of the diagonal of (X^T W X)^-1 at the estimate, W = diag(p(1-p))
///   (the inverse observed = expected information).
/// * `wald` = (b / se)^2, `df` = 1, `p` = P(chi2(1) >= wald) = erfc(|b/se| / sqrt 2)
///   (statsmodels reports z = b/se and the same two-sided normal p).
/// * `odds_ratio` = exp(b) ("Exp(B)"); `ci_low`, `ci_high` = exp(b -+ 1.959963984540054
///   se), the 95 % Wald interval of Exp(B) (statsmodels `exp(conf_int())`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Coefficient {
    /// Predictor name, or "const" for the intercept (SPSS: "Constant").
    pub name: String,
    /// Coefficient B.
    pub b: f64,
    /// Standard error of B.
    pub se: f64,
    /// Wald chi-square, (B / SE)^2.
    pub wald: f64,
    /// Degrees of freedom of the Wald test (always 1).
    pub df: usize,
    /// p-value of the Wald test ("Sig.").
    pub p: f64,
    /// Exp(B).
    pub odds_ratio: f64,
    /// Lower 95 % limit of Exp(B).
    pub ci_low: f64,
    /// Upper 95 % limit of Exp(B).
    pub ci_high: f64,
}

/// SPSS's "Omnibus Tests of Model Coefficients" (Model row): the likelihood-ratio
/// test of all predictors, chi2 = 2 (LL1 - LL0) with df = k predictors.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Omnibus {
    /// 2 (LL1 - LL0).
    pub chi2: f64,
    /// Number of predictors.
    pub df: usize,
    /// P(chi2(df) >= chi2).
    pub p: f64,
}

/// SPSS's "Classification Table" at a cut-off.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Classification {
    /// The cut-off: predicted 1 when the fitted probability is > cut.
    pub cut: f64,
    /// `counts[observed][predicted]`, observed and predicted in 0, 1 order.
    pub counts: [[u64; 2]; 2],
    /// "Percentage Correct" of the observed-0 and observed-1 rows.
    pub percent_correct: [f64; 2],
    /// "Overall Percentage".
    pub overall_percent: f64,
}

/// A fitted binary logistic regression (see [`logit`]).
///
/// * `ll0` = n1 ln(n1/n) + n0 ln(n0/n), the intercept-only log-likelihood (closed
///   form); `ll1` the fitted model's; `minus2ll` = -2 ll1 ("-2 Log likelihood").
/// * `cox_snell_r2` = 1 - exp(-(2/n)(ll1 - ll0)) (Cox & Snell 1989);
///   `nagelkerke_r2` = cox_snell_r2 / (1 - exp(2 ll0 / n)) (Nagelkerke 1991), as in
///   SPSS's "Model Summary".
/// * `iterations`: Newton-Raphson iterations to full convergence
///   ([`LogitOptions::tol`]). `spss_iterations`: the first iteration after which the
///   largest coefficient change was < 0.001. SPSS stops there (its default
///   CRITERIA = BCON(.001) ITERATE(20)) and prints "Estimation terminated at
///   iteration number m because parameter estimates changed by less than .001";
///   its printed 3-decimal values agree with ours, which are iterated to full
///   precision. Both counts start from b = 0 for the predictors and the
///   intercept-only estimate b_0 = ln(n1/n0), as SPSS's Block 1 does.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Logit {
    /// Observations used (complete rows).
    pub n: usize,
    /// Rows dropped because y or a predictor was NaN (listwise deletion).
    pub dropped: usize,
    /// Observations with y = 1 among the used ones.
    pub n_events: usize,
    /// Predictors in the given order, then "const" (SPSS's order).
    pub coefficients: Vec<Coefficient>,
    /// Covariance matrix of the coefficients (same order), (X^T W X)^-1.
    pub covariance: Vec<Vec<f64>>,
    /// Intercept-only log-likelihood.
    pub ll0: f64,
    /// Log-likelihood of the fitted model.
    pub ll1: f64,
    /// -2 ll1.
    pub minus2ll: f64,
    /// Likelihood-ratio test of the model against the intercept-only one.
    pub omnibus: Omnibus,
    /// Cox & Snell R^2.
    pub cox_snell_r2: f64,
    /// Nagelkerke R^2.
    pub nagelkerke_r2: f64,
    /// Newton-Raphson iterations done.
    pub iterations: usize,
    /// Iteration at which SPSS's criterion (change < 0.001) was first met.
    pub spss_iterations: usize,
    /// Whether max |change| < tol was reached within max_iter.
    pub converged: bool,
    /// Fitted probabilities of the used rows, in input order.
    pub fitted: Vec<f64>,
    /// 0-based input indices of the used rows (`fitted[i]` belongs to `used_rows[i]`).
    pub used_rows: Vec<usize>,
    /// Classification table at [`LogitOptions::cut`].
    pub classification: Classification,
}

/// Sufficient statistics of one pass over the rows at a given beta.
struct Pass {
    ll: f64,
    grad: Vec<f64>,
    info: Vec<f64>,
    /// Rows whose fitted probability is within PERFECT_FIT_EPS of their outcome.
    n_perfect: usize,
}

/// log(1 + exp(-|t|)) and exp(-|t|): the stable parts of the logistic functions.
#[inline]
fn logistic_parts(eta: f64) -> (f64, f64, f64, f64) {
    let e = (-eta.abs()).exp();
    let l = e.ln_1p();
    let inv = 1.0 / (1.0 + e);
    // p = P(y = 1), q = 1 - p, both without cancellation.
    let (p, q) = if eta >= 0.0 {
        (inv, e * inv)
    } else {
        (e * inv, inv)
    };
    (p, q, l, eta.max(0.0))
}

/// True when `new` is a lower log-likelihood than `old` beyond rounding (or NaN).
fn lower_ll(new: f64, old: f64) -> bool {
    new.is_nan() || new < old - 1e-12 * (1.0 + old.abs())
}

/// Rows per block of [`Design::pass`].
const BLOCK_ROWS: usize = 1 << 15;

/// Row-major design (predictors then the constant 1) and the 0/1 outcome.
struct Design {
    n: usize,
    p: usize,
    z: Vec<f64>,
    y: Vec<u8>,
}

impl Design {
    /// The used rows of `x` (predictors, then the constant 1) and `y`, row-major.
    fn new(y: &[f64], x: &[Vec<f64>], used_rows: &[usize]) -> Self {
        let p = x.len() + 1;
        let mut z = Vec::with_capacity(used_rows.len() * p);
        let mut yy = Vec::with_capacity(used_rows.len());
        for &i in used_rows {
            for col in x {
                z.push(col[i]);
            }
            z.push(1.0);
            yy.push(y[i] as u8);
        }
        Design {
            n: used_rows.len(),
            p,
            z,
            y: yy,
        }
    }

    /// One pass: log-likelihood, score X^T (y - p) and information X^T W X (upper
    /// triangle, then mirrored), accumulated row by row.
    ///
    /// Per row, with e = exp(-|eta|): p = 1/(1+e) or e/(1+e) by the sign of eta,
    /// and log(1 + exp(eta)) = max(eta, 0) + log1p(e), so ln L_i = y eta - log(1 +
    /// exp(eta)) never takes log(0) and p(1-p) never cancels.
    ///
    /// Rows are taken in fixed blocks of [`BLOCK_ROWS`], passed in parallel (rayon)
    /// and summed in block order, so the result does not depend on the number of
    /// threads; data up to one block is summed row by row as in a serial loop.
    fn pass(&self, beta: &[f64]) -> Pass {
        use rayon::prelude::*;
        let p = self.p;
        let blocks: Vec<Pass> = self
            .z
            .par_chunks(BLOCK_ROWS * p)
            .zip(self.y.par_chunks(BLOCK_ROWS))
            .map(|(z, y)| Self::pass_block(p, z, y, beta))
            .collect();
        let mut total = Pass {
            ll: 0.0,
            grad: vec![0.0; p],
            info: vec![0.0; p * p],
            n_perfect: 0,
        };
        for b in blocks {
            total.ll += b.ll;
            total.n_perfect += b.n_perfect;
            for (t, v) in total.grad.iter_mut().zip(&b.grad) {
                *t += v;
            }
            for (t, v) in total.info.iter_mut().zip(&b.info) {
                *t += v;
            }
        }
        total
    }

    fn pass_block(p: usize, z: &[f64], y: &[u8], beta: &[f64]) -> Pass {
        // Fixed-size accumulators (unrolled by the compiler) for up to 9 coefficients.
        match p {
            2 => Self::pass_fixed::<2>(z, y, beta),
            3 => Self::pass_fixed::<3>(z, y, beta),
            4 => Self::pass_fixed::<4>(z, y, beta),
            5 => Self::pass_fixed::<5>(z, y, beta),
            6 => Self::pass_fixed::<6>(z, y, beta),
            7 => Self::pass_fixed::<7>(z, y, beta),
            8 => Self::pass_fixed::<8>(z, y, beta),
            9 => Self::pass_fixed::<9>(z, y, beta),
            _ => Self::pass_dyn(p, z, y, beta),
        }
    }

    /// One row's contribution: (ln L_i, y - p, p(1-p), perfectly predicted?).
    #[inline(always)]
    fn row_terms(eta: f64, yi: u8) -> (f64, f64, f64, bool) {
        let (pi, qi, l, pos) = logistic_parts(eta);
        // ln(1 + exp(eta)) = pos + l; ln L_i = y eta - ln(1 + exp(eta)).
        let (lli, r, miss) = if yi == 1 {
            (eta - pos - l, qi, qi)
        } else {
            (-(pos + l), -pi, pi)
        };
        (lli, r, pi * qi, miss < PERFECT_FIT_EPS)
    }

    fn pass_fixed<const P: usize>(z: &[f64], y: &[u8], beta: &[f64]) -> Pass {
        let mut b = [0.0; P];
        b.copy_from_slice(&beta[..P]);
        let mut grad = [0.0; P];
        let mut info = [[0.0; P]; P];
        let mut ll = 0.0;
        let mut n_perfect = 0usize;
        for (row, &yi) in z.chunks_exact(P).zip(y) {
            let row: &[f64; P] = row.try_into().expect("chunks_exact(P)");
            let mut eta = 0.0;
            for j in 0..P {
                eta += row[j] * b[j];
            }
            let (lli, r, w, perfect) = Self::row_terms(eta, yi);
            ll += lli;
            n_perfect += usize::from(perfect);
            for j in 0..P {
                let wz = w * row[j];
                grad[j] += r * row[j];
                for l in j..P {
                    info[j][l] += wz * row[l];
                }
            }
        }
        let mut full = vec![0.0; P * P];
        for j in 0..P {
            for l in j..P {
                full[j * P + l] = info[j][l];
                full[l * P + j] = info[j][l];
            }
        }
        Pass {
            ll,
            grad: grad.to_vec(),
            info: full,
            n_perfect,
        }
    }

    fn pass_dyn(p: usize, z: &[f64], y: &[u8], beta: &[f64]) -> Pass {
        let mut grad = vec![0.0; p];
        let mut info = vec![0.0; p * p];
        let mut ll = 0.0;
        let mut n_perfect = 0usize;
        for (row, &yi) in z.chunks_exact(p).zip(y) {
            let mut eta = 0.0;
            for j in 0..p {
                eta += row[j] * beta[j];
            }
            let (lli, r, w, perfect) = Self::row_terms(eta, yi);
            ll += lli;
            n_perfect += usize::from(perfect);
            for j in 0..p {
                let wz = w * row[j];
                grad[j] += r * row[j];
                let hrow = &mut info[j * p..(j + 1) * p];
                for l in j..p {
                    hrow[l] += wz * row[l];
                }
            }
        }
        for j in 0..p {
            for l in 0..j {
                info[j * p + l] = info[l * p + j];
            }
        }
        Pass {
            ll,
            grad,
            info,
            n_perfect,
        }
    }

    fn fitted(&self, beta: &[f64]) -> Vec<f64> {
        self.z
            .chunks_exact(self.p)
            .map(|row| {
                let eta: f64 = row.iter().zip(beta).map(|(a, b)| a * b).sum();
                logistic_parts(eta).0
            })
            .collect()
    }
}

/// Binary logistic regression of `y` (0/1, NaN = missing) on the predictor columns
/// `x` (each a column of `y.len()` values, NaN = missing) named `names`, with an
/// intercept.
///
/// **Estimation.** Newton-Raphson, which for the logit link is Fisher scoring /
/// IRLS (Agresti 2002, "Categorical Data Analysis", 2nd ed., sec. 5.5; McCullagh &
/// Nelder 1989): b(t+1) = b(t) + (X^T W X)^-1 X^T (y - p), W = diag(p(1-p)), from
/// b = 0 for the predictors and b_0 = ln(n1/n0). Each iteration is one pass over
/// the rows (row-major, no n x n or per-iteration n x k temporaries): O(n k^2).
/// If a step lowers the log-likelihood it is halved (up to 30 times; plain
/// Newton-Raphson never needs this on data with a finite MLE from this start, but
/// it makes the iteration safe). Iteration stops when every |change of b_j| <
/// `opts.tol` max(1, |b_j|) (default tol 1e-10) or after `opts.max_iter`
/// iterations. Standard errors
/// come from the inverse information at the final estimate. Formulas of every
/// printed statistic: [`Coefficient`], [`Logit`], [`Omnibus`].
///
/// **Missing values.** Rows with NaN in y or in any predictor are dropped
/// (listwise, as SPSS does); their count is [`Logit::dropped`].
///
/// **Not estimable** (checked in this order, each an error that names the cause):
/// 1. a predictor that is constant over the used rows (numerically: its standard
///    deviation is at most 1e-9 of its largest |value|) ->
///    [`StatsError::ConstantPredictor`];
/// 2. an outcome that is all 0 or all 1 -> [`StatsError::NotEstimable`];
/// 3. fewer used rows than coefficients + 1 -> [`StatsError::TooFewObservations`];
/// 4. exactly collinear predictors: a diagonally pivoted Cholesky factorization of
///    the predictors' correlation matrix (i.e. of X^T X after centring and scaling,
///    which includes collinearity with the intercept, e.g. minutes of all
///    intensities summing to 1440) whose residual 1 - R^2 falls to <=
///    [`COLLINEARITY_TOL`] -> [`StatsError::Collinear`], naming the predictor that
///    is a combination of the others and those others;
/// 5. **separation** -> [`StatsError::NotEstimable`]. Rule: an observation is
///    *perfectly predicted* when its fitted probability is within
///    [`PERFECT_FIT_EPS`] (1e-10) of its observed outcome. *Complete separation*:
///    at some iterate all observations are perfectly predicted (the
///    log-likelihood is then within n 1e-10 of its bound 0). *Quasi-complete
///    separation*: some (not all) observations are perfectly predicted and the
///    iteration either fails to converge in `max_iter` iterations while the
///    coefficients are still moving (the last step changed some b_j by more than
///    1e-6 of a predictor standard deviation's worth of linear predictor, |step_j|
///    sd_j > 1e-6, sd = 1 for the constant; separating coefficients grow by about one
///    unit of the linear predictor per iteration) or the information matrix becomes
///    numerically singular (the
///    weights p(1-p) of the separated observations vanish). In both cases the
///    maximum-likelihood estimates do not exist (Albert & Anderson 1984,
///    Biometrika 71:1-10); SPSS only warns and prints huge, meaningless B and S.E.,
///    statsmodels warns (PerfectSeparationWarning / ConvergenceWarning).
///    A converged fit is never declared separated.
/// 6. a singular information matrix without perfectly predicted observations
///    -> [`StatsError::NotEstimable`].
///
/// A fit that merely does not reach `tol` in `max_iter` iterations without any sign
/// of separation is returned with `converged = false`.
///
/// # Errors
/// See above; also [`StatsError::LengthMismatch`] (names or columns of the wrong
/// length), [`StatsError::NonFinite`] (+-inf), [`StatsError::OutcomeNotBinary`]
/// (with the 0-based row index and value), [`StatsError::InvalidArgument`] (no
/// predictors, bad options).
pub fn logit(y: &[f64], x: &[Vec<f64>], names: &[String], opts: LogitOptions) -> Result<Logit> {
    validate(y, x, names, &opts)?;
    let k = x.len();
    let p = k + 1;
    // Listwise deletion.
    let used_rows: Vec<usize> = (0..y.len())
        .filter(|&i| !y[i].is_nan() && x.iter().all(|c| !c[i].is_nan()))
        .collect();
    let n = used_rows.len();
    if n == 0 {
        return Err(StatsError::TooFewObservations {
            what: "logistic regression".into(),
            n,
            min: p + 1,
        });
    }
    let (means, sds) = predictor_moments(x, names, &used_rows)?;
    let n_events = check_outcome(y, &used_rows, k)?;
    check_collinearity(x, names, &used_rows, &means, &sds)?;
    let design = Design::new(y, x, &used_rows);
    let fit = newton(&design, n_events, &opts, names, &sds)?;
    let cov = final_covariance(&design, &fit, names, &sds)?;
    Ok(summarize_fit(
        design,
        fit,
        cov,
        names,
        n_events,
        y.len() - n,
        used_rows,
        &opts,
    ))
}

/// Argument checks: names and lengths, options, no infinities, a 0/1 outcome.
fn validate(y: &[f64], x: &[Vec<f64>], names: &[String], opts: &LogitOptions) -> Result<()> {
    let k = x.len();
    if k == 0 {
        return Err(StatsError::InvalidArgument(
            "logit: at least one predictor is needed".into(),
        ));
    }
    if names.len() != k {
        return Err(StatsError::LengthMismatch {
            what: "names".into(),
            expected: k,
            found: names.len(),
        });
    }
    if opts.tol.is_nan() || opts.tol <= 0.0 || !(0.0..=1.0).contains(&opts.cut) {
        return Err(StatsError::InvalidArgument(format!(
            "logit: tol must be > 0 and cut in [0, 1] (got tol {}, cut {})",
            opts.tol, opts.cut
        )));
    }
    let n_in = y.len();
    for (col, name) in x.iter().zip(names) {
        if col.len() != n_in {
            return Err(StatsError::LengthMismatch {
                what: name.clone(),
                expected: n_in,
                found: col.len(),
            });
        }
        if let Some(i) = col.iter().position(|v| v.is_infinite()) {
            return Err(StatsError::NonFinite {
                variable: name.clone(),
                index: i,
                value: col[i],
            });
        }
    }
    for (i, &v) in y.iter().enumerate() {
        if !(v.is_nan() || v == 0.0 || v == 1.0) {
            return Err(StatsError::OutcomeNotBinary {
                name: "y".into(),
                index: i,
                value: v,
            });
        }
    }
    Ok(())
}

/// Rule 1 of [`logit`]: every predictor varies over the used rows. Returns their
/// means and standard deviations (for the collinearity test and the separation
/// diagnosis).
fn predictor_moments(
    x: &[Vec<f64>],
    names: &[String],
    used_rows: &[usize],
) -> Result<(Vec<f64>, Vec<f64>)> {
    let n = used_rows.len();
    let mut means = vec![0.0; x.len()];
    let mut sds = vec![0.0; x.len()];
    for (j, col) in x.iter().enumerate() {
        let first = col[used_rows[0]];
        let m = compensated_sum(used_rows.iter().map(|&i| col[i])) / n as f64;
        let ss = compensated_sum(used_rows.iter().map(|&i| (col[i] - m) * (col[i] - m)));
        let sd = (ss / n as f64).sqrt();
        let max_abs = used_rows.iter().map(|&i| col[i].abs()).fold(0.0, f64::max);
        if used_rows.iter().all(|&i| col[i] == first) || sd <= 1e-9 * max_abs {
            return Err(StatsError::ConstantPredictor {
                name: names[j].clone(),
                value: if sd == 0.0 { first } else { m },
            });
        }
        means[j] = m;
        sds[j] = sd;
    }
    Ok((means, sds))
}

/// Rules 2 and 3 of [`logit`]: both outcomes occur, and there are more rows than
/// coefficients. Returns the number of events (y = 1).
fn check_outcome(y: &[f64], used_rows: &[usize], k: usize) -> Result<usize> {
    let n = used_rows.len();
    let p = k + 1;
    let n_events = used_rows.iter().filter(|&&i| y[i] == 1.0).count();
    if n_events == 0 || n_events == n {
        return Err(StatsError::NotEstimable {
            reason: format!(
                "the outcome is {} in all {n} used rows: a logistic regression needs both \
                 outcomes (0 and 1); the intercept would be {}infinite",
                if n_events == 0 { 0 } else { 1 },
                if n_events == 0 { "-" } else { "+" }
            ),
        });
    }
    if n < p + 1 {
        return Err(StatsError::TooFewObservations {
            what: format!("logistic regression with {k} predictor(s) and a constant"),
            n,
            min: p + 1,
        });
    }
    Ok(n_events)
}

/// Where the Newton-Raphson iteration ended.
struct Fit {
    beta: Vec<f64>,
    pass: Pass,
    iterations: usize,
    spss_iterations: Option<usize>,
    converged: bool,
    last_step: Vec<f64>,
}

/// Rule 5 of [`logit`]: the error for (quasi-)complete separation, naming the
/// predictors that move most (in standard-deviation units): the separating ones.
fn separation(
    pass: &Pass,
    n: usize,
    it: usize,
    why: &str,
    step: &[f64],
    names: &[String],
    sds: &[f64],
) -> StatsError {
    let k = names.len();
    let kind = if pass.n_perfect == n {
        "complete separation"
    } else {
        "quasi-complete separation"
    };
    let moves: Vec<f64> = (0..k).map(|j| (step[j] * sds[j]).abs()).collect();
    let top = moves.iter().copied().fold(0.0, f64::max);
    let culprits: Vec<String> = (0..k)
        .filter(|&j| top > 0.0 && moves[j] >= 0.1 * top)
        .map(|j| format!("`{}`", names[j]))
        .collect();
    StatsError::NotEstimable {
        reason: format!(
            "{kind}: {} of {n} observations are predicted perfectly (fitted probability \
             within 1e-10 of the observed 0/1) after {it} iteration(s), {why}; the \
             predictor(s) {} (nearly) perfectly predict the outcome and the \
             maximum-likelihood estimates do not exist (they diverge to infinity). SPSS \
             would stop with a warning and print meaningless numbers; drop or combine \
             the predictor(s), or use a penalized (Firth) logistic regression",
            pass.n_perfect,
            if culprits.is_empty() {
                "in the model".to_string()
            } else {
                culprits.join(", ")
            },
        ),
    }
}

/// Newton-Raphson from the intercept-only estimate, halving steps that lower the
/// log-likelihood; stops on convergence, on `max_iter`, or with an error on
/// separation or a singular information matrix (rules 5 and 6 of [`logit`]).
fn newton(
    design: &Design,
    n_events: usize,
    opts: &LogitOptions,
    names: &[String],
    sds: &[f64],
) -> Result<Fit> {
    let (k, p) = (names.len(), design.p);
    let n1 = n_events as f64;
    let n0 = (design.n - n_events) as f64;
    let mut beta = vec![0.0; p];
    beta[k] = (n1 / n0).ln();
    let mut pass = design.pass(&beta);
    let (mut iterations, mut spss_iterations, mut converged) = (0usize, None, false);
    let mut last_step = vec![0.0; p];
    let sep = |pass: &Pass, it: usize, why: &str, step: &[f64]| {
        separation(pass, design.n, it, why, step, names, sds)
    };
    while iterations < opts.max_iter {
        if pass.n_perfect == design.n {
            let why = "and the log-likelihood has reached its bound 0";
            return Err(sep(&pass, iterations, why, &last_step));
        }
        let Some(inv) = spd_inverse(&pass.info, p, 1e-14) else {
            if pass.n_perfect > 0 {
                let why = "and the information matrix became singular";
                return Err(sep(&pass, iterations, why, &last_step));
            }
            return Err(StatsError::NotEstimable {
                reason: format!(
                    "the information matrix X'WX is singular at iteration {iterations} \
                     (numerically collinear predictors in the weighted data)"
                ),
            });
        };
        let mut step = mat_vec(&inv, p, &pass.grad);
        let mut trial: Vec<f64> = beta.iter().zip(&step).map(|(b, s)| b + s).collect();
        let mut next = design.pass(&trial);
        let mut halvings = 0;
        while lower_ll(next.ll, pass.ll) && halvings < 30 {
            for s in &mut step {
                *s *= 0.5;
            }
            trial = beta.iter().zip(&step).map(|(b, s)| b + s).collect();
            next = design.pass(&trial);
            halvings += 1;
        }
        iterations += 1;
        let change = step.iter().fold(0.0f64, |m, s| m.max(s.abs()));
        let small = step
            .iter()
            .zip(&trial)
            .all(|(s, b)| s.abs() < opts.tol * b.abs().max(1.0));
        beta = trial;
        pass = next;
        last_step = step;
        if spss_iterations.is_none() && change < 0.001 {
            spss_iterations = Some(iterations);
        }
        if small {
            converged = true;
            break;
        }
        if !change.is_finite() || !pass.ll.is_finite() {
            break;
        }
    }
    let moving = (0..p).any(|j| last_step[j].abs() * if j < k { sds[j] } else { 1.0 } > 1e-6);
    if !converged && pass.n_perfect > 0 && moving {
        let why = "and the coefficients are still growing (no convergence)";
        return Err(sep(&pass, iterations, why, &last_step));
    }
    if !beta.iter().all(|b| b.is_finite()) {
        return Err(StatsError::NotEstimable {
            reason: "the Newton-Raphson iteration diverged (non-finite coefficients)".into(),
        });
    }
    Ok(Fit {
        beta,
        pass,
        iterations,
        spss_iterations,
        converged,
        last_step,
    })
}

/// (X^T W X)^-1 at the estimate, or the separation / singularity error.
fn final_covariance(design: &Design, fit: &Fit, names: &[String], sds: &[f64]) -> Result<Vec<f64>> {
    if let Some(cov) = spd_inverse(&fit.pass.info, design.p, 1e-14) {
        return Ok(cov);
    }
    if fit.pass.n_perfect > 0 {
        return Err(separation(
            &fit.pass,
            design.n,
            fit.iterations,
            "and the information matrix is singular",
            &fit.last_step,
            names,
            sds,
        ));
    }
    Err(StatsError::NotEstimable {
        reason: "the information matrix X'WX is singular at the estimate".into(),
    })
}

/// Every printed statistic of the fit: coefficients, model summary, classification.
#[allow(clippy::too_many_arguments)]
fn summarize_fit(
    design: Design,
    fit: Fit,
    cov: Vec<f64>,
    names: &[String],
    n_events: usize,
    dropped: usize,
    used_rows: Vec<usize>,
    opts: &LogitOptions,
) -> Logit {
    let (k, p, n) = (names.len(), design.p, design.n);
    let coefficients = (0..p)
        .map(|j| {
            let b = fit.beta[j];
            let se = cov[j * p + j].sqrt();
            let zv = b / se;
            Coefficient {
                name: if j < k {
                    names[j].clone()
                } else {
                    "const".into()
                },
                b,
                se,
                wald: zv * zv,
                df: 1,
                p: normal_two_sided(zv),
                odds_ratio: b.exp(),
                ci_low: (b - Z_975 * se).exp(),
                ci_high: (b + Z_975 * se).exp(),
            }
        })
        .collect();
    let nf = n as f64;
    let n1 = n_events as f64;
    let n0 = nf - n1;
    let ll0 = n1 * (n1 / nf).ln() + n0 * (n0 / nf).ln();
    let ll1 = fit.pass.ll;
    let chi2 = 2.0 * (ll1 - ll0);
    // 1 - exp(-x) via expm1 keeps precision for small R^2.
    let cox_snell_r2 = -(-(2.0 / nf) * (ll1 - ll0)).exp_m1();
    let nagelkerke_r2 = cox_snell_r2 / -(2.0 * ll0 / nf).exp_m1();
    let fitted = design.fitted(&fit.beta);
    let classification = classify(&fitted, &design.y, opts.cut);
    Logit {
        n,
        dropped,
        n_events,
        coefficients,
        covariance: cov.chunks_exact(p).map(|r| r.to_vec()).collect(),
        ll0,
        ll1,
        minus2ll: -2.0 * ll1,
        omnibus: Omnibus {
            chi2,
            df: k,
            p: chi2_sf(chi2, k as f64),
        },
        cox_snell_r2,
        nagelkerke_r2,
        iterations: fit.iterations,
        spss_iterations: fit.spss_iterations.unwrap_or(fit.iterations),
        converged: fit.converged,
        fitted,
        used_rows,
        classification,
    }
}

/// SPSS's "Classification Table" of fitted probabilities against 0/1 outcomes.
fn classify(fitted: &[f64], y: &[u8], cut: f64) -> Classification {
    let mut counts = [[0u64; 2]; 2];
    for (f, &yi) in fitted.iter().zip(y) {
        counts[yi as usize][usize::from(*f > cut)] += 1;
    }
    let pc = |row: [u64; 2], j: usize| {
        let t = row[0] + row[1];
        if t == 0 {
            f64::NAN
        } else {
            100.0 * row[j] as f64 / t as f64
        }
    };
    Classification {
        cut,
        counts,
        percent_correct: [pc(counts[0], 0), pc(counts[1], 1)],
        overall_percent: 100.0 * (counts[0][0] + counts[1][1]) as f64 / fitted.len() as f64,
    }
}

/// Rule 4 of [`logit`]: pivoted Cholesky of the predictors' correlation matrix.
fn check_collinearity(
    x: &[Vec<f64>],
    names: &[String],
    rows: &[usize],
    means: &[f64],
    sds: &[f64],
) -> Result<()> {
    let k = x.len();
    if k < 2 {
        return Ok(());
    }
    let mut c = vec![0.0; k * k];
    let mut buf = vec![0.0; k];
    for &i in rows {
        for j in 0..k {
            buf[j] = (x[j][i] - means[j]) / sds[j];
        }
        for j in 0..k {
            for l in j..k {
                c[j * k + l] += buf[j] * buf[l];
            }
        }
    }
    let nf = rows.len() as f64;
    for j in 0..k {
        for l in j..k {
            c[j * k + l] /= nf;
            c[l * k + j] = c[j * k + l];
        }
    }
    let piv = pivoted_cholesky(&c, k, COLLINEARITY_TOL);
    let Some(&j) = piv.rejected.first() else {
        return Ok(());
    };
    let (beta, resid) =
        regress_in_gram(&c, k, &piv.accepted, j).unwrap_or((vec![1.0; piv.accepted.len()], 0.0));
    let mut involved: Vec<usize> = piv
        .accepted
        .iter()
        .zip(&beta)
        .filter(|(_, b)| b.abs() > 1e-6)
        .map(|(&i, _)| i)
        .collect();
    involved.sort_unstable();
    let others: Vec<String> = involved
        .iter()
        .map(|&i| format!("`{}`", names[i]))
        .collect();
    let mut all: Vec<usize> = involved.clone();
    all.push(j);
    all.sort_unstable();
    Err(StatsError::Collinear {
        names: all.iter().map(|&i| names[i].clone()).collect(),
        detail: format!(
            "`{}` is a linear combination of {} and the constant (1 - R^2 = {:.1e}, at most \
             {:.0e})",
            names[j],
            if others.is_empty() {
                "the other predictors".to_string()
            } else {
                others.join(", ")
            },
            resid.max(0.0),
            COLLINEARITY_TOL
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::stats::testutil::{close, fixture, num, nums};
    use serde_json::Value;

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    /// Compares a fit with the statsmodels record written by the peer script.
    fn assert_matches_statsmodels(fit: &Logit, want: &Value) {
        let names: Vec<String> = want["names"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect();
        assert_eq!(fit.coefficients.len(), names.len());
        for (i, c) in fit.coefficients.iter().enumerate() {
            assert_eq!(c.name, names[i]);
            assert_eq!(c.df, 1);
            let w = |key: &str| num(&want[key][i]);
            close("logit.b", c.b, w("params"));
            close("logit.se", c.se, w("bse"));
            close("logit.wald", c.wald, w("wald"));
            close("logit.wald", c.wald, w("z").powi(2));
            close("logit.p", c.p, w("pvalues"));
            close("logit.odds_ratio", c.odds_ratio, w("odds_ratio"));
            close("logit.ci", c.ci_low, w("or_ci_low"));
            close("logit.ci", c.ci_high, w("or_ci_high"));
        }
        close("logit.ll1", fit.ll1, num(&want["llf"]));
        close("logit.minus2ll", fit.minus2ll, num(&want["minus2ll"]));
        // statsmodels' llnull is a numerical (Nelder-Mead + BFGS) fit, good to ~1e-10;
        // ours is the closed form, compared with the closed form the peer computed.
        close("logit.ll0_vs_statsmodels", fit.ll0, num(&want["llnull"]));
        close(
            "logit.cox_snell_vs_statsmodels",
            fit.cox_snell_r2,
            num(&want["cox_snell_r2"]),
        );
        close(
            "logit.nagelkerke_vs_statsmodels",
            fit.nagelkerke_r2,
            num(&want["nagelkerke_r2"]),
        );
        close(
            "logit.omnibus_chi2_vs_statsmodels",
            fit.omnibus.chi2,
            num(&want["omnibus_chi2"]),
        );
        close(
            "logit.omnibus_p_vs_statsmodels",
            fit.omnibus.p,
            num(&want["omnibus_p"]),
        );
        close("logit.ll0", fit.ll0, num(&want["llnull_closed_form"]));
        close(
            "logit.cox_snell",
            fit.cox_snell_r2,
            num(&want["cox_snell_r2_closed_form"]),
        );
        close(
            "logit.nagelkerke",
            fit.nagelkerke_r2,
            num(&want["nagelkerke_r2_closed_form"]),
        );
        close(
            "logit.omnibus_chi2",
            fit.omnibus.chi2,
            num(&want["omnibus_chi2_closed_form"]),
        );
        close(
            "logit.omnibus_p",
            fit.omnibus.p,
            num(&want["omnibus_p_closed_form"]),
        );
        assert_eq!(fit.omnibus.df as u64, want["omnibus_df"].as_u64().unwrap());
        // McFadden's pseudo R^2 (statsmodels prsquared, from its llnull)
        close(
            "logit.mcfadden_vs_statsmodels",
            1.0 - fit.ll1 / fit.ll0,
            num(&want["prsquared"]),
        );
        for (a, b) in fit.fitted.iter().zip(nums(&want["fitted"])) {
            close("logit.fitted", *a, b);
        }
        assert!(fit.converged);
        assert!(fit.spss_iterations <= fit.iterations);
    }

    fn columns(data: &Value, names: &[&str]) -> Vec<Vec<f64>> {
        names.iter().map(|n| nums(&data[*n])).collect()
    }

    #[test]
    fn spector_matches_statsmodels() {
        let f = fixture("spector.json");
        let x = columns(&f["data"], &["GPA", "TUCE", "PSI"]);
        let y = nums(&f["data"]["GRADE"]);
        let fit = logit(
            &y,
            &x,
            &strings(&["GPA", "TUCE", "PSI"]),
            LogitOptions::default(),
        )
        .unwrap();
        assert_eq!((fit.n, fit.dropped, fit.n_events), (32, 0, 11));
        assert_matches_statsmodels(&fit, &f["logit"]);
        // Published values (Spector & Mazzeo 1980; Greene, Econometric Analysis, table
        // 21.1): B(GPA) 2.826, B(const) -13.021, -2LL 25.779.
        assert!((fit.coefficients[0].b - 2.826).abs() < 5e-4);
        assert!((fit.coefficients[3].b + 13.021).abs() < 5e-4);
        assert!((fit.minus2ll - 25.779).abs() < 5e-4);
        // Classification table at .5 (counted from the statsmodels fitted values).
        let fitted = nums(&f["logit"]["fitted"]);
        let mut want = [[0u64; 2]; 2];
        for (p, yy) in fitted.iter().zip(&y) {
            want[*yy as usize][usize::from(*p > 0.5)] += 1;
        }
        assert_eq!(fit.classification.counts, want);
        let correct = (want[0][0] + want[1][1]) as f64;
        assert!((fit.classification.overall_percent - 100.0 * correct / 32.0).abs() < 1e-12);
    }

    #[test]
    fn study_like_fit_matches_statsmodels() {
        let f = fixture("study.json");
        let names: Vec<String> = f["names"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect();
        let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
        let x = columns(&f["data"], &refs);
        let y = nums(&f["data"]["dizzy"]);
        let fit = logit(&y, &x, &names, LogitOptions::default()).unwrap();
        assert_eq!(fit.n, 52);
        assert_matches_statsmodels(&fit, &f["logit"]);
        let f = fixture("hl_ties.json");
        let x = columns(&f["data"], &["level", "sex"]);
        let fit = logit(
            &nums(&f["data"]["y"]),
            &x,
            &strings(&["level", "sex"]),
            Default::default(),
        )
        .unwrap();
        assert_matches_statsmodels(&fit, &f["logit"]);
    }

    #[test]
    fn n5_works() {
        let f = fixture("logit_edge.json");
        let c = &f["n5"];
        let fit = logit(
            &nums(&c["y"]),
            &[nums(&c["x"])],
            &strings(&["x"]),
            Default::default(),
        )
        .unwrap();
        assert_eq!(fit.n, 5);
        assert_matches_statsmodels(&fit, &c["logit"]);
    }

    #[test]
    fn missing_rows_dropped_listwise() {
        let f = fixture("spector.json");
        let mut x = columns(&f["data"], &["GPA", "TUCE", "PSI"]);
        let mut y = nums(&f["data"]["GRADE"]);
        let full = logit(
            &y,
            &x,
            &strings(&["GPA", "TUCE", "PSI"]),
            Default::default(),
        )
        .unwrap();
        // append two incomplete rows: the fit must not change
        y.extend([1.0, f64::NAN]);
        x[0].extend([f64::NAN, 3.0]);
        x[1].extend([20.0, 20.0]);
        x[2].extend([1.0, 0.0]);
        let fit = logit(
            &y,
            &x,
            &strings(&["GPA", "TUCE", "PSI"]),
            Default::default(),
        )
        .unwrap();
        assert_eq!((fit.n, fit.dropped), (32, 2));
        assert_eq!(fit.used_rows, (0..32).collect::<Vec<_>>());
        assert_eq!(fit.coefficients, full.coefficients);
    }

    #[test]
    fn complete_separation_is_not_estimable() {
        let f = fixture("logit_edge.json");
        let c = &f["complete_separation"];
        // statsmodels only warns (recorded by the peer script)
        let sm = c["statsmodels"]["warnings"].to_string();
        assert!(sm.contains("PerfectSeparationWarning"), "{sm}");
        let e = logit(
            &nums(&c["y"]),
            &[nums(&c["x"])],
            &strings(&["x"]),
            Default::default(),
        )
        .unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, StatsError::NotEstimable { .. }), "{msg}");
        assert!(
            msg.starts_with("not estimable: complete separation"),
            "{msg}"
        );
        assert!(msg.contains("`x`"), "{msg}");
        // the CLI test's data set
        let e = logit(
            &[0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
            &[vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]],
            &strings(&["x"]),
            Default::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("complete separation"), "{e}");
    }

    #[test]
    fn quasi_complete_separation_is_not_estimable() {
        let f = fixture("logit_edge.json");
        let c = &f["quasi_separation"];
        let sm = c["statsmodels"]["warnings"].to_string();
        assert!(sm.contains("ConvergenceWarning"), "{sm}");
        let e = logit(
            &nums(&c["y"]),
            &[nums(&c["x"]), nums(&c["z"])],
            &strings(&["x", "z"]),
            Default::default(),
        )
        .unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with("not estimable: quasi-complete separation"),
            "{msg}"
        );
        assert!(msg.contains("8 of 10"), "{msg}");
        assert!(msg.contains("`x`"), "{msg}");
        // a 0/1 predictor with an empty cell: y = 1 whenever d = 1
        let d = [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0];
        let yy = [0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0];
        let e = logit(&yy, &[d.to_vec()], &strings(&["d"]), Default::default()).unwrap_err();
        assert!(e.to_string().contains("quasi-complete separation"), "{e}");
    }

    #[test]
    fn a_perfectly_predicted_outlier_is_not_separation() {
        // Overlapping outcomes for x in 1..=30, plus one far outlier whose fitted
        // probability is below 1e-10 at the (finite) MLE.
        let mut x: Vec<f64> = (1..=30).map(f64::from).collect();
        let mut y: Vec<f64> = x.iter().map(|&v| f64::from(u8::from(v < 15.0))).collect();
        for i in [3, 9, 17, 24] {
            y[i] = 1.0 - y[i];
        }
        x.push(400.0);
        y.push(0.0);
        let fit = logit(&y, &[x], &strings(&["x"]), Default::default()).unwrap();
        assert!(fit.converged);
        assert!(fit.fitted[30] < PERFECT_FIT_EPS, "{}", fit.fitted[30]);
    }

    #[test]
    fn constant_and_degenerate_inputs_are_named() {
        let f = fixture("logit_edge.json");
        let c = &f["constant"];
        // statsmodels silently returns numbers here (recorded)
        assert!(c["statsmodels"]["raised"].is_null());
        let e = logit(
            &nums(&c["y"]),
            &[nums(&c["sedentary_min"]), nums(&c["light_min"])],
            &strings(&["sedentary_min", "light_min"]),
            Default::default(),
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "predictor `light_min` is constant (all 42.0): it cannot be estimated; drop it"
        );
        // the CLI test's data set
        let e = logit(
            &[0.0, 1.0, 0.0, 1.0, 1.0],
            &[vec![1.0, 2.0, 3.0, 4.0, 5.0], vec![5.0; 5]],
            &strings(&["x", "c"]),
            Default::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("`c` is constant"), "{e}");

        let c = &f["collinear"];
        let e = logit(
            &nums(&c["y"]),
            &[
                nums(&c["sedentary_min"]),
                nums(&c["moderate_min"]),
                nums(&c["light_min"]),
            ],
            &strings(&["sedentary_min", "moderate_min", "light_min"]),
            Default::default(),
        )
        .unwrap_err();
        let msg = e.to_string();
        assert!(
            matches!(e, StatsError::Collinear { ref names, .. } if names.len() == 3),
            "{msg}"
        );
        assert!(msg.contains("exactly collinear"), "{msg}");
        assert!(
            msg.contains("`sedentary_min`") && msg.contains("`light_min`"),
            "{msg}"
        );

        let x = vec![vec![1.0, 2.0, 3.0, 4.0]];
        let e = logit(&[1.0; 4], &x, &strings(&["x"]), Default::default()).unwrap_err();
        assert!(e.to_string().contains("outcome is 1 in all 4"), "{e}");
        let e = logit(
            &[0.0, 1.0, 2.0, 0.0],
            &x,
            &strings(&["x"]),
            Default::default(),
        )
        .unwrap_err();
        assert_eq!(
            e,
            StatsError::OutcomeNotBinary {
                name: "y".into(),
                index: 2,
                value: 2.0
            }
        );
        assert!(e.to_string().contains("row 2"));
        let e = logit(&[0.0, 1.0, 0.0], &x, &strings(&["x"]), Default::default()).unwrap_err();
        assert!(matches!(e, StatsError::LengthMismatch { .. }), "{e}");
        let e = logit(
            &[0.0, 1.0],
            &[vec![1.0, 2.0]],
            &strings(&["x"]),
            Default::default(),
        )
        .unwrap_err();
        assert!(matches!(e, StatsError::TooFewObservations { .. }), "{e}");
        let xi = vec![vec![1.0, f64::INFINITY, 3.0, 4.0]];
        let e = logit(
            &[0.0, 1.0, 0.0, 1.0],
            &xi,
            &strings(&["x"]),
            Default::default(),
        )
        .unwrap_err();
        assert!(matches!(e, StatsError::NonFinite { index: 1, .. }), "{e}");
        let e = logit(&[0.0, 1.0, 0.0, 1.0], &[], &[], Default::default()).unwrap_err();
        assert!(matches!(e, StatsError::InvalidArgument(_)), "{e}");
        let e = logit(&[0.0, 1.0, 0.0, 1.0], &x, &[], Default::default()).unwrap_err();
        assert!(matches!(e, StatsError::LengthMismatch { .. }), "{e}");
    }

    #[test]
    fn spss_iteration_count_and_json() {
        let f = fixture("spector.json");
        let x = columns(&f["data"], &["GPA", "TUCE", "PSI"]);
        let fit = logit(
            &nums(&f["data"]["GRADE"]),
            &x,
            &strings(&["GPA", "TUCE", "PSI"]),
            Default::default(),
        )
        .unwrap();
        assert!(fit.spss_iterations >= 3 && fit.spss_iterations < fit.iterations);
        assert!(fit.iterations <= 12, "{}", fit.iterations);
        let j = serde_json::to_value(&fit).unwrap();
        assert_eq!(j["coefficients"][3]["name"], "const");
        assert_eq!(j["omnibus"]["df"], 3);
    }

    #[test]
    fn fixed_and_dynamic_passes_agree() {
        let f = fixture("study.json");
        let names: Vec<String> = f["names"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect();
        let x: Vec<Vec<f64>> = names.iter().map(|n| nums(&f["data"][n.as_str()])).collect();
        let y = nums(&f["data"]["dizzy"]);
        let p = x.len() + 1;
        let mut z = Vec::new();
        for i in 0..y.len() {
            for col in &x {
                z.push(col[i]);
            }
            z.push(1.0);
        }
        let design = Design {
            n: y.len(),
            p,
            z,
            y: y.iter().map(|&v| v as u8).collect(),
        };
        let beta = [0.001, -0.002, 0.01, 0.02, -0.5];
        let (a, b) = (
            design.pass(&beta),
            Design::pass_dyn(design.p, &design.z, &design.y, &beta),
        );
        assert_eq!((a.ll, a.n_perfect), (b.ll, b.n_perfect));
        assert_eq!(a.grad, b.grad);
        assert_eq!(a.info, b.info);
        // Over several blocks the parallel pass sums block by block: the same sums to
        // rounding, whatever the thread count.
        let reps = 3 * BLOCK_ROWS / y.len() + 2;
        let big = Design {
            n: reps * design.n,
            p,
            z: design.z.repeat(reps),
            y: design.y.repeat(reps),
        };
        let (a, b) = (big.pass(&beta), Design::pass_dyn(p, &big.z, &big.y, &beta));
        assert!((a.ll - b.ll).abs() <= 1e-12 * b.ll.abs());
        for (u, v) in a.grad.iter().zip(&b.grad).chain(a.info.iter().zip(&b.info)) {
            assert!((u - v).abs() <= 1e-11 * v.abs().max(1.0), "{u} vs {v}");
        }
        // 9 predictors (10 coefficients) take the dynamic path: same fit as statsmodels'
        // 4-predictor one plus 5 noise columns must still converge.
        let mut x9 = x.clone();
        for k in 0..5 {
            let mut rng = <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(k);
            x9.push(
                (0..y.len())
                    .map(|_| rand::Rng::gen_range(&mut rng, 0.0..10.0))
                    .collect(),
            );
        }
        let names9: Vec<String> = (0..9).map(|i| format!("v{i}")).collect();
        let fit = logit(&y, &x9, &names9, Default::default()).unwrap();
        assert!(fit.converged);
        assert_eq!(fit.coefficients.len(), 10);
    }
}
