//! Tail probabilities used by the tests, written as the special functions they are
//! (via `statrs`), so that small p-values keep their relative precision (no `1 - cdf`).
//!
//! Accuracy, measured against scipy.special 1.17 (gammaincc, betainc): the
//! regularized incomplete gamma function of statrs 0.18 to about 3e-14 relative, the
//! incomplete beta function to about 2e-13. statrs's `erfc` is NOT used: it is off by
//! up to 1e-10 relative (e.g. erfc(1)); the normal tail is computed as the chi-square(1)
//! tail Q(1/2, z^2/2) instead.

use statrs::function::beta::beta_reg;
use statrs::function::gamma::gamma_ur;

/// Upper tail of the chi-square distribution, P(X >= x) for X ~ chi2(df).
///
/// chi2(df) upper tail = Q(df/2, x/2), the regularized upper incomplete gamma
/// function (Abramowitz & Stegun 26.4.19; for df = 1 this is erfc(sqrt(x/2))).
/// `x <= 0` gives 1; `df <= 0` gives NaN (no distribution).
pub fn chi2_sf(x: f64, df: f64) -> f64 {
    if x.is_nan() || df.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    if x <= 0.0 {
        return 1.0;
    }
    if x == f64::INFINITY {
        return 0.0;
    }
    gamma_ur(0.5 * df, 0.5 * x).clamp(0.0, 1.0)
}

/// Two-sided p of a standard normal deviate z: P(|Z| >= |z|) = erfc(|z| / sqrt 2),
/// computed as the chi-square(1) upper tail of z^2 (the Wald test), Q(1/2, z^2/2).
pub fn normal_two_sided(z: f64) -> f64 {
    if z.is_nan() {
        return f64::NAN;
    }
    chi2_sf(z * z, 1.0)
}

/// Two-sided p of Student's t with `df` degrees of freedom for a correlation r,
/// t = r sqrt(df / (1 - r^2)).
///
/// P(|T| >= |t|) = I_{df/(df+t^2)}(df/2, 1/2) (regularized incomplete beta,
/// Abramowitz & Stegun 26.5.27 / 26.7.1); with t from r, df/(df + t^2) = 1 - r^2, so
/// the p-value is I_{1-r^2}(df/2, 1/2) and needs no t at all. |r| = 1 gives 0.
pub fn t_two_sided_from_r(r: f64, df: f64) -> f64 {
    if r.is_nan() || df.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    // (1 - r)(1 + r) keeps precision for |r| near 1.
    let x = ((1.0 - r) * (1.0 + r)).clamp(0.0, 1.0);
    if x == 0.0 {
        return 0.0;
    }
    beta_reg(0.5 * df, 0.5, x).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        // scipy.stats.chi2.sf(3.841458820694124, 1) = 0.05
        assert!((chi2_sf(3.841458820694124, 1.0) - 0.05).abs() < 1e-15);
        // scipy.special.erfc(1.0)
        assert!((normal_two_sided(std::f64::consts::SQRT_2) - 0.15729920705028513).abs() < 1e-15);
        // scipy.stats.chi2.sf(15.50731305586545, 8) = 0.05
        assert!((chi2_sf(15.50731305586545, 8.0) - 0.05).abs() < 1e-13);
        // scipy.stats.norm.sf(1.959963984540054) * 2 = 0.05
        assert!((normal_two_sided(1.959963984540054) - 0.05).abs() < 1e-15);
        assert_eq!(t_two_sided_from_r(1.0, 3.0), 0.0);
        assert_eq!(t_two_sided_from_r(-1.0, 3.0), 0.0);
        assert!((t_two_sided_from_r(0.0, 3.0) - 1.0).abs() < 1e-15);
        assert_eq!(chi2_sf(0.0, 2.0), 1.0);
        assert!(chi2_sf(1.0, 0.0).is_nan());
    }
}
