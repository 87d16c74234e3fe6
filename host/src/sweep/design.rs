//! Designs: which parameter values each run gets, a pure function of the parameters'
//! ranges (and, for a Latin hypercube, the seed), computed before any run.
//!
//! - [`grid`]: the Cartesian product of each parameter's N points (linspace LO..HI,
//!   both ends included; N = 1 is LO), the last parameter varying fastest.
//! - [`latin_hypercube`]: n runs; each parameter's range is cut into n equal strata and
//!   every stratum holds exactly one run's value (McKay, Beckman & Conover 1979,
//!   Technometrics 21(2):239-245), uniform within it; the strata are paired across
//!   parameters by independent random permutations.
//!
//! The random numbers come from the simulator's one generator,
//! [`vestib_sim::random::SplitMix64`] (a pure function of the seed on every platform,
//! the same that draws scene populations): uniforms are the top 53 bits over 2^53,
//! permutations are Fisher-Yates with rejection-sampled integers. Per parameter, in
//! command-line order: the n - 1 draws of the shuffle, then n uniforms.

use vestib_sim::random::SplitMix64;

/// Most runs a sweep may have.
pub const MAX_RUNS: usize = 1_000_000;

/// Grid points of a parameter without `:N`.
pub const DEFAULT_POINTS: usize = 5;

/// Runs of a Latin hypercube without `--runs`.
pub const DEFAULT_RUNS: usize = 100;

/// Seed of a Latin hypercube without `--seed`.
pub const DEFAULT_SEED: u64 = 1;

/// How the runs' values are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DesignKind {
    /// Every combination of each parameter's points.
    Grid,
    /// A seeded Latin hypercube of `runs` rows.
    Lhs {
        /// Rows.
        runs: usize,
        /// The seed; the same seed gives the same design.
        seed: u64,
    },
}

/// The names of the designs (`--design`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DesignName {
    Grid,
    Lhs,
}

crate::named!(DesignName, "sweep design", { Grid => "grid", Lhs => "lhs" });

impl DesignKind {
    /// `grid` or `lhs`.
    pub fn name(self) -> &'static str {
        match self {
            DesignKind::Grid => DesignName::Grid.name(),
            DesignKind::Lhs { .. } => DesignName::Lhs.name(),
        }
    }
}

/// A design that would be too large.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "{what} make {runs} runs, more than the {MAX_RUNS} a sweep may have; use fewer points \
     or split the ranges over several sweeps"
)]
pub struct TooManyRuns {
    /// What asked for them (`the grid's 1001 x 1001 points`).
    pub what: String,
    /// How many (saturating).
    pub runs: u128,
}

/// `n` evenly spaced values from `lo` to `hi`, both included (`lo` alone for n = 1).
pub fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| match i {
            0 => lo,
            _ if i + 1 == n => hi,
            _ => lo + (hi - lo) * i as f64 / (n - 1) as f64,
        })
        .collect()
}

/// The number of grid runs of these point counts, checked against [`MAX_RUNS`] before
/// anything is allocated.
pub fn grid_runs(points: &[usize]) -> Result<usize, TooManyRuns> {
    let runs = points
        .iter()
        .try_fold(1u128, |acc, &n| acc.checked_mul(n as u128))
        .unwrap_or(u128::MAX);
    if runs > MAX_RUNS as u128 {
        let sizes: Vec<String> = points.iter().map(usize::to_string).collect();
        return Err(TooManyRuns {
            what: format!("the grid's {} points", sizes.join(" x ")),
            runs,
        });
    }
    Ok(runs as usize)
}

/// The grid of `axes` (each parameter's values): one row per combination, the last
/// parameter varying fastest.
pub fn grid(axes: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, TooManyRuns> {
    let sizes: Vec<usize> = axes.iter().map(Vec::len).collect();
    let runs = grid_runs(&sizes)?;
    let mut rows = Vec::with_capacity(runs);
    for r in 0..runs {
        let mut row = vec![0.0; axes.len()];
        let mut rest = r;
        for (j, axis) in axes.iter().enumerate().rev() {
            row[j] = axis[rest % axis.len()];
            rest /= axis.len();
        }
        rows.push(row);
    }
    Ok(rows)
}

/// A Latin hypercube of `runs` rows over `ranges` (`(lo, hi)` per parameter), from
/// `seed` (see the module documentation for the draws).
pub fn latin_hypercube(
    ranges: &[(f64, f64)],
    runs: usize,
    seed: u64,
) -> Result<Vec<Vec<f64>>, TooManyRuns> {
    if runs > MAX_RUNS {
        return Err(TooManyRuns {
            what: "--runs".into(),
            runs: runs as u128,
        });
    }
    let mut rng = SplitMix64::new(seed);
    let mut rows = vec![vec![0.0; ranges.len()]; runs];
    let mut strata: Vec<usize> = (0..runs).collect();
    for (j, &(lo, hi)) in ranges.iter().enumerate() {
        for (i, s) in strata.iter_mut().enumerate() {
            *s = i;
        }
        rng.shuffle(&mut strata);
        for (row, &k) in rows.iter_mut().zip(&strata) {
            let u = (k as f64 + rng.next_f64()) / runs as f64;
            row[j] = lo + (hi - lo) * u;
        }
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linspace_includes_both_ends() {
        assert_eq!(linspace(5.0, 15.0, 3), [5.0, 10.0, 15.0]);
        assert_eq!(linspace(0.1, 0.3, 3)[2], 0.3);
        assert_eq!(linspace(2.0, 4.0, 1), [2.0]);
        assert_eq!(linspace(1.0, 2.0, 5), [1.0, 1.25, 1.5, 1.75, 2.0]);
    }

    #[test]
    fn the_grid_is_every_combination_last_fastest() {
        let g = grid(&[vec![1.0, 2.0], vec![10.0, 20.0, 30.0]]).unwrap();
        assert_eq!(
            g,
            [
                [1.0, 10.0],
                [1.0, 20.0],
                [1.0, 30.0],
                [2.0, 10.0],
                [2.0, 20.0],
                [2.0, 30.0]
            ]
        );
        assert_eq!(grid_runs(&[1000, 1000]), Ok(1_000_000));
        let e = grid_runs(&[1001, 1000]).unwrap_err();
        assert_eq!(e.runs, 1_001_000);
        assert!(e.to_string().contains("1001 x 1000"), "{e}");
        // Far past u128 is still an error, not an overflow.
        assert!(grid_runs(&[usize::MAX; 4]).is_err());
        assert!(latin_hypercube(&[(0.0, 1.0)], MAX_RUNS + 1, 1).is_err());
    }

    #[test]
    fn each_stratum_holds_one_value_of_each_parameter() {
        let ranges = [(5.0, 15.0), (4.0, 6.0), (-1.0, 1.0)];
        for (runs, seed) in [(1, 1), (7, 3), (100, 1), (1000, 99)] {
            let rows = latin_hypercube(&ranges, runs, seed).unwrap();
            assert_eq!(rows.len(), runs);
            for (j, &(lo, hi)) in ranges.iter().enumerate() {
                let mut hits = vec![0; runs];
                for r in &rows {
                    let v = r[j];
                    assert!(v >= lo && v < hi, "{v} outside [{lo}, {hi})");
                    hits[((v - lo) / (hi - lo) * runs as f64) as usize] += 1;
                }
                assert!(hits.iter().all(|h| *h == 1), "{runs} runs, {j}: {hits:?}");
            }
        }
    }

    #[test]
    fn the_design_is_a_function_of_the_seed() {
        let r = [(0.0, 1.0), (10.0, 20.0)];
        let a = latin_hypercube(&r, 50, 7).unwrap();
        assert_eq!(a, latin_hypercube(&r, 50, 7).unwrap());
        assert_ne!(a, latin_hypercube(&r, 50, 8).unwrap());
        // The parameters are paired at random, not stratum k with stratum k.
        let stratum = |j: usize| -> Vec<usize> {
            let (lo, hi) = r[j];
            a.iter()
                .map(|row| ((row[j] - lo) / (hi - lo) * 50.0) as usize)
                .collect()
        };
        assert_ne!(stratum(0), stratum(1));
    }
}
