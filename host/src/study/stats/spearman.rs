//! Spearman's rank correlation with its t-based p-value (as SPSS NONPAR CORR and
//! scipy.stats.spearmanr print it) and an optional permutation p-value.

use super::describe::compensated_sum;
use super::dist::t_two_sided_from_r;
use super::error::{Result, StatsError};
use super::rank::average_ranks;
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use serde::Serialize;

/// Spearman's rho of two variables.
///
/// * `r`: Pearson's correlation of the average ranks ([`average_ranks`]) of the
///   complete pairs -- the tie-corrected Spearman coefficient of SPSS (IBM SPSS
///   Statistics 24 Algorithms, NONPAR CORR) and scipy.stats.spearmanr.
/// * `df` = n - 2, `t` = r sqrt(df / (1 - r^2)) (infinite for |r| = 1).
/// * `p`: two-sided, P(|T_df| >= |t|) = I_{1-r^2}(df/2, 1/2); 0 when |r| = 1
///   (scipy does the same).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spearman {
    /// Complete pairs used.
    pub n: usize,
    /// Pairs dropped because x or y was NaN.
    pub dropped: usize,
    /// Spearman's rho.
    pub r: f64,
    /// t statistic (infinite for |r| = 1; JSON null then).
    pub t: f64,
    /// Degrees of freedom, n - 2.
    pub df: usize,
    /// Two-sided p-value from Student's t.
    pub p: f64,
}

/// A permutation p-value for Spearman's rho (two-sided, |r| rule).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PermutationP {
    /// The p-value.
    pub p: f64,
    /// Permutations evaluated: n! when `exact`, else the requested Monte-Carlo count.
    pub resamples: usize,
    /// The RNG seed (unused when `exact`).
    pub seed: u64,
    /// True when all n! orderings were enumerated.
    pub exact: bool,
}

/// Complete pairs and their centred ranks.
struct Ranked {
    n: usize,
    dropped: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    saa: f64,
    sbb: f64,
}

fn ranked(x: &[f64], y: &[f64], x_name: &str, y_name: &str) -> Result<Ranked> {
    if x.len() != y.len() {
        return Err(StatsError::LengthMismatch {
            what: y_name.to_string(),
            expected: x.len(),
            found: y.len(),
        });
    }
    let mut xs = Vec::with_capacity(x.len());
    let mut ys = Vec::with_capacity(y.len());
    for i in 0..x.len() {
        for (v, name) in [(x[i], x_name), (y[i], y_name)] {
            if v.is_infinite() {
                return Err(StatsError::NonFinite {
                    variable: name.to_string(),
                    index: i,
                    value: v,
                });
            }
        }
        if !x[i].is_nan() && !y[i].is_nan() {
            xs.push(x[i]);
            ys.push(y[i]);
        }
    }
    let n = xs.len();
    if n < 3 {
        return Err(StatsError::TooFewObservations {
            what: format!("Spearman correlation of `{x_name}` and `{y_name}`"),
            n,
            min: 3,
        });
    }
    for (v, name) in [(&xs, x_name), (&ys, y_name)] {
        if v.iter().all(|&t| t == v[0]) {
            return Err(StatsError::ConstantVariable {
                name: name.to_string(),
                value: v[0],
                consequence: "the rank correlation is undefined (scipy returns nan)".into(),
            });
        }
    }
    // Average ranks have mean (n + 1) / 2 exactly.
    let m = 0.5 * (n as f64 + 1.0);
    let a: Vec<f64> = average_ranks(&xs).iter().map(|r| r - m).collect();
    let b: Vec<f64> = average_ranks(&ys).iter().map(|r| r - m).collect();
    let saa = compensated_sum(a.iter().map(|v| v * v));
    let sbb = compensated_sum(b.iter().map(|v| v * v));
    Ok(Ranked {
        n,
        dropped: x.len() - n,
        a,
        b,
        saa,
        sbb,
    })
}

impl Ranked {
    fn r_of(&self, sab: f64) -> f64 {
        (sab / (self.saa * self.sbb).sqrt()).clamp(-1.0, 1.0)
    }
    fn r(&self) -> f64 {
        self.r_of(compensated_sum(
            self.a.iter().zip(&self.b).map(|(p, q)| p * q),
        ))
    }
}

/// Spearman's rho of `x` and `y` ([`Spearman`] has the formulas); pairs with a NaN in
/// either are dropped (listwise). The variables are called `x` and `y` in errors;
/// see [`spearman_named`] for real names.
///
/// # Errors
/// Fewer than 3 complete pairs; a constant variable (scipy returns nan, we say which
/// one); +-infinity; different lengths.
pub fn spearman(x: &[f64], y: &[f64]) -> Result<Spearman> {
    spearman_named(x, y, "x", "y")
}

/// [`spearman`] with the variables' names for the error messages.
pub fn spearman_named(x: &[f64], y: &[f64], x_name: &str, y_name: &str) -> Result<Spearman> {
    let rk = ranked(x, y, x_name, y_name)?;
    let r = rk.r();
    let df = rk.n - 2;
    let one_minus_r2 = (1.0 - r) * (1.0 + r);
    let t = if one_minus_r2 <= 0.0 {
        r.signum() * f64::INFINITY
    } else {
        r * (df as f64 / one_minus_r2).sqrt()
    };
    Ok(Spearman {
        n: rk.n,
        dropped: rk.dropped,
        r,
        t,
        df,
        p: t_two_sided_from_r(r, df as f64),
    })
}

/// Largest n for which [`spearman_permutation`] enumerates all n! orderings.
pub const EXACT_PERMUTATION_MAX_N: usize = 8;

/// Permutation p-value of Spearman's rho (two-sided): the share of orderings of y
/// (against fixed x) whose |r| is at least the observed |r| (minus 1e-12, so that
/// orderings tying the observed value are counted despite rounding).
///
/// * n <= 8 ([`EXACT_PERMUTATION_MAX_N`]): all n! orderings are enumerated (Heap's
///   algorithm) and p = #{|r_perm| >= |r_obs| - 1e-12} / n!, including the
///   observed ordering; `resamples` and `seed` are ignored (`exact = true`,
///   `resamples = n!`). With untied data this equals scipy.stats.permutation_test
///   (permutation_type="pairings", n_resamples=inf), whose two-sided p doubles the
///   smaller one-sided p: the permutation distribution is then symmetric.
/// * n > 8: `resamples` Monte-Carlo shuffles of y (Fisher-Yates, rand 0.8
///   `StdRng::seed_from_u64(seed)`, reproducible for a given seed and rand version),
///   and p = (1 + b) / (1 + resamples), b = #{|r_perm| >= |r_obs| - 1e-12}. The +1
///   counts the observed ordering, which makes the p-value valid (never 0, and
///   P(p <= alpha) <= alpha under H0): Phipson & Smyth (2010), "Permutation
///   P-values should never be zero", Stat. Appl. Genet. Mol. Biol. 9(1):39.
///
/// Pairs with NaN are dropped first, as in [`spearman`].
///
/// # Errors
/// As [`spearman`]; `resamples == 0` for n > 8 is an invalid argument.
pub fn spearman_permutation(
    x: &[f64],
    y: &[f64],
    resamples: usize,
    seed: u64,
) -> Result<PermutationP> {
    spearman_permutation_named(x, y, ("x", "y"), resamples, seed)
}

/// [`spearman_permutation`] with the variables' names for the error messages.
pub fn spearman_permutation_named(
    x: &[f64],
    y: &[f64],
    (x_name, y_name): (&str, &str),
    resamples: usize,
    seed: u64,
) -> Result<PermutationP> {
    let rk = ranked(x, y, x_name, y_name)?;
    let r_obs = rk.r().abs();
    let threshold = r_obs - 1e-12;
    let n = rk.n;
    let mut b = rk.b.clone();
    let stat = |b: &[f64]| -> f64 {
        let mut s = 0.0;
        for i in 0..n {
            s += rk.a[i] * b[i];
        }
        rk.r_of(s).abs()
    };
    if n <= EXACT_PERMUTATION_MAX_N {
        // Heap's algorithm, iterative form: visits all n! orderings once.
        let mut c = vec![0usize; n];
        let mut hits = usize::from(stat(&b) >= threshold);
        let mut total = 1usize;
        let mut i = 1;
        while i < n {
            if c[i] < i {
                if i % 2 == 0 {
                    b.swap(0, i);
                } else {
                    b.swap(c[i], i);
                }
                total += 1;
                hits += usize::from(stat(&b) >= threshold);
                c[i] += 1;
                i = 1;
            } else {
                c[i] = 0;
                i += 1;
            }
        }
        return Ok(PermutationP {
            p: hits as f64 / total as f64,
            resamples: total,
            seed,
            exact: true,
        });
    }
    if resamples == 0 {
        return Err(StatsError::InvalidArgument(
            "spearman_permutation: resamples must be at least 1 for n > 8".into(),
        ));
    }
    let mut rng = StdRng::seed_from_u64(seed);
    let mut hits = 0usize;
    for _ in 0..resamples {
        b.shuffle(&mut rng);
        hits += usize::from(stat(&b) >= threshold);
    }
    Ok(PermutationP {
        p: (1 + hits) as f64 / (1 + resamples) as f64,
        resamples,
        seed,
        exact: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::stats::testutil::{close, fixture, num, nums};

    #[test]
    fn matches_scipy_spearmanr() {
        let mut cases = Vec::new();
        for file in ["spearman.json", "spector.json", "study.json"] {
            let f = fixture(file);
            let list = if file == "spearman.json" {
                f["cases"].clone()
            } else {
                f["spearman"].clone()
            };
            cases.extend(list.as_array().unwrap().clone());
        }
        assert!(cases.len() >= 10);
        for c in &cases {
            let s = spearman(&nums(&c["x"]), &nums(&c["y"])).unwrap();
            assert_eq!(s.n, nums(&c["x"]).len());
            close("spearman.r", s.r, num(&c["r"]));
            close("spearman.p", s.p, num(&c["p"]));
        }
    }

    #[test]
    fn n5_ties_and_perfect() {
        let s = spearman(&[1.0, 2.0, 3.0, 4.0, 5.0], &[2.0, 1.0, 4.0, 3.0, 5.0]).unwrap();
        assert!((s.r - 0.8).abs() < 1e-15);
        assert_eq!(s.df, 3);
        let s = spearman(&[1.0, 2.0, 3.0], &[30.0, 20.0, 10.0]).unwrap();
        assert_eq!((s.r, s.p), (-1.0, 0.0));
        assert_eq!(s.t, f64::NEG_INFINITY);
        // NaN pairs dropped listwise
        let s = spearman(
            &[1.0, f64::NAN, 3.0, 4.0, 5.0],
            &[1.0, 2.0, f64::NAN, 3.0, 2.0],
        )
        .unwrap();
        assert_eq!((s.n, s.dropped), (3, 2));
    }

    #[test]
    fn errors_name_the_problem() {
        let e = spearman(&[1.0, 2.0], &[1.0, 2.0]).unwrap_err();
        assert!(
            matches!(e, StatsError::TooFewObservations { n: 2, min: 3, .. }),
            "{e}"
        );
        let e = spearman_named(&[1.0, 2.0, 3.0], &[4.0, 4.0, 4.0], "light", "dhi").unwrap_err();
        assert!(e.to_string().contains("`dhi` is constant (all 4.0)"), "{e}");
        let e = spearman(&[1.0, 2.0, 3.0], &[1.0, f64::INFINITY, 3.0]).unwrap_err();
        assert!(matches!(e, StatsError::NonFinite { index: 1, .. }), "{e}");
        let e = spearman(&[1.0, 2.0, 3.0], &[1.0, 2.0]).unwrap_err();
        assert!(matches!(e, StatsError::LengthMismatch { .. }), "{e}");
    }

    /// All permutations of 0..n by recursion (independent of Heap's algorithm).
    fn all_perms(n: usize) -> Vec<Vec<usize>> {
        if n == 0 {
            return vec![vec![]];
        }
        let mut out = Vec::new();
        for p in all_perms(n - 1) {
            for pos in 0..=p.len() {
                let mut q = p.clone();
                q.insert(pos, n - 1);
                out.push(q);
            }
        }
        out
    }

    fn brute_force_p(x: &[f64], y: &[f64]) -> f64 {
        let r_obs = spearman(x, y).unwrap().r.abs();
        let perms = all_perms(x.len());
        let hits = perms
            .iter()
            .filter(|p| {
                let yp: Vec<f64> = p.iter().map(|&i| y[i]).collect();
                spearman(x, &yp).unwrap().r.abs() >= r_obs - 1e-12
            })
            .count();
        hits as f64 / perms.len() as f64
    }

    #[test]
    fn exact_permutation_equals_brute_force_and_scipy() {
        let f = fixture("spearman.json");
        let e = &f["exact_permutation"];
        let (x, y) = (nums(&e["x"]), nums(&e["y"]));
        let p = spearman_permutation(&x, &y, 0, 1).unwrap();
        assert!(p.exact);
        assert_eq!(p.resamples, 5040);
        assert_eq!(p.p, brute_force_p(&x, &y));
        close("spearman.permutation_exact_p", p.p, num(&e["p"]));
        // with ties, n = 5 and n = 8
        for (x, y) in [
            (vec![1.0, 2.0, 2.0, 4.0, 5.0], vec![5.0, 3.0, 4.0, 3.0, 1.0]),
            (
                vec![3.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0, 6.0],
                vec![2.0, 7.0, 1.0, 8.0, 2.0, 8.0, 1.0, 8.0],
            ),
            (vec![1.0, 2.0, 3.0], vec![1.0, 3.0, 2.0]),
        ] {
            let p = spearman_permutation(&x, &y, 10, 1).unwrap();
            assert!(p.exact);
            assert_eq!(p.p, brute_force_p(&x, &y), "{x:?} {y:?}");
        }
    }

    #[test]
    fn monte_carlo_permutation_is_near_the_t_p() {
        let f = fixture("spearman.json");
        let c = &f["cases"][0]; // ties, n = 40
        let (x, y) = (nums(&c["x"]), nums(&c["y"]));
        let s = spearman(&x, &y).unwrap();
        let m = 20_000;
        let p = spearman_permutation(&x, &y, m, 42).unwrap();
        assert!(!p.exact);
        assert_eq!((p.resamples, p.seed), (m, 42));
        // Binomial SD of a Monte-Carlo p, floored at 1/m (the +1 rule's resolution).
        let sd = (s.p * (1.0 - s.p) / m as f64).sqrt().max(1.0 / m as f64);
        assert!(
            (p.p - s.p).abs() <= 4.0 * sd,
            "perm {} vs t {} (sd {sd})",
            p.p,
            s.p
        );
        // reproducible with the seed
        assert_eq!(spearman_permutation(&x, &y, m, 42).unwrap().p, p.p);
        assert!(spearman_permutation(&x, &y, 0, 42).is_err());
        // Weaker correlations (p not tiny) between continuous variables, n = 52. (With
        // a 0/1 variable the t approximation itself is off by more than 4 SDs of a
        // 20 000-permutation estimate, e.g. 0.956 vs 0.962 for moderate~dizzy.)
        let f = fixture("study.json");
        let continuous = f["spearman"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| !c["name"].as_str().unwrap().contains("dizzy"))
            .cloned()
            .collect::<Vec<_>>();
        assert_eq!(continuous.len(), 2);
        for c in &continuous {
            let (x, y) = (nums(&c["x"]), nums(&c["y"]));
            let s = spearman(&x, &y).unwrap();
            let p = spearman_permutation(&x, &y, m, 7).unwrap();
            let sd = (s.p * (1.0 - s.p) / m as f64).sqrt().max(1.0 / m as f64);
            println!(
                "{}: permutation p {} vs t p {} (sd {sd:.1e})",
                c["name"], p.p, s.p
            );
            assert!(
                (p.p - s.p).abs() <= 4.0 * sd,
                "{}: perm {} vs t {}",
                c["name"],
                p.p,
                s.p
            );
        }
    }
}
