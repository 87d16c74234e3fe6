//! Comparing the mode shapes of two discretizations: the modal assurance criterion
//! ([`mac`]) pairs modes, the thesis' cross-comparison ([`cross_comparison`], eq. 29-30)
//! measures how far apart the paired shapes are.

use serde::Serialize;

/// The thesis' cross-comparison of two mode shapes (eq. 29-30): per node
/// xi = |phi_a - phi_b| / |phi_b| of the displacement magnitudes, averaged over the
/// nodes where phi_b is not negligible (above 1e-6 of its largest). The two modes are
/// normalised to unit maximum and given the same sign first.
pub fn cross_comparison(a: &[[f64; 3]], b: &[[f64; 3]]) -> Option<f64> {
    if a.len() != b.len() || a.is_empty() {
        return None;
    }
    let norm = |v: &[[f64; 3]]| {
        let m: Vec<f64> = v
            .iter()
            .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
            .collect();
        let max = m.iter().cloned().fold(0.0, f64::max);
        (m, max)
    };
    let (ma, xa) = norm(a);
    let (mb, xb) = norm(b);
    if xa == 0.0 || xb == 0.0 {
        return None;
    }
    let mut sum = 0.0;
    let mut n = 0usize;
    for (pa, pb) in ma.iter().zip(&mb) {
        let (pa, pb) = (pa / xa, pb / xb);
        if pb > 1e-6 {
            sum += (pa - pb).abs() / pb;
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f64)
}

/// Modal assurance criterion of two mode shapes, `(a . b)^2 / ((a . a)(b . b))`: 1 for
/// the same shape (up to scale and sign), 0 for orthogonal ones.
pub fn mac(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let dot = |x: &[[f64; 3]], y: &[[f64; 3]]| -> f64 {
        x.iter()
            .zip(y)
            .map(|(u, v)| u[0] * v[0] + u[1] * v[1] + u[2] * v[2])
            .sum()
    };
    let (ab, aa, bb) = (dot(a, b), dot(a, a), dot(b, b));
    if aa == 0.0 || bb == 0.0 {
        return 0.0;
    }
    ab * ab / (aa * bb)
}

/// Mode `mode` (1-based) of method `a` against the mode of method `b` that matches it
/// best (largest MAC), with the thesis' mean |xi| (eq. 29-30).
#[derive(Clone, Debug, Serialize)]
pub struct CrossComparison {
    /// The first method's name.
    pub a: String,
    /// The second method's name.
    pub b: String,
    /// The mode of `a`, 1-based.
    pub mode: usize,
    /// The matching mode of `b` (1-based); differs from `mode` when the methods order
    /// close modes differently.
    pub paired_mode: usize,
    /// MAC of the pair (1: the same shape).
    pub mac: f64,
    /// The thesis' mean |xi| of the pair (0: the same shape).
    pub mean_xi: f64,
}

/// Cross-compares every mode of `a` with its best match among the modes of `b`.
pub fn cross_compare(
    a_name: &str,
    a: &[Vec<[f64; 3]>],
    b_name: &str,
    b: &[Vec<[f64; 3]>],
) -> Vec<CrossComparison> {
    a.iter()
        .enumerate()
        .filter_map(|(m, sa)| {
            let (j, best) = b
                .iter()
                .enumerate()
                .map(|(j, sb)| (j, mac(sa, sb)))
                .max_by(|x, y| x.1.total_cmp(&y.1))?;
            let xi = cross_comparison(sa, &b[j])?;
            Some(CrossComparison {
                a: a_name.into(),
                b: b_name.into(),
                mode: m + 1,
                paired_mode: j + 1,
                mac: best,
                mean_xi: xi,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross_comparison_and_mac_pair_swapped_modes() {
        let a = vec![[0.0, 1.0, 0.0], [0.0, 2.0, 0.0]];
        assert_eq!(cross_comparison(&a, &a), Some(0.0));
        let b = vec![[0.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        // a normalised: 0.5, 1; b: 1, 1 -> (0.5 + 0) / 2.
        assert_eq!(cross_comparison(&a, &b), Some(0.25));
        // MAC pairs swapped modes: b's second mode is a's first.
        let m1 = vec![[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        let m2 = vec![[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]];
        assert_eq!(
            mac(
                &m1,
                &m1.iter().map(|u| u.map(|c| -3.0 * c)).collect::<Vec<_>>()
            ),
            1.0
        );
        assert_eq!(mac(&m1, &m2), 0.0);
        let cc = cross_compare("A", &[m1.clone(), m2.clone()], "B", &[m2, m1]);
        assert_eq!((cc[0].paired_mode, cc[1].paired_mode), (2, 1));
        assert_eq!((cc[0].mean_xi, cc[0].mac), (0.0, 1.0));
    }
}
