//! The Wendland C2 kernel (Wendland 1995, Adv. Comput. Math. 4:389; Dehnen & Aly 2012,
//! MNRAS 425:1068, Table 1), support radius `2h`:
//! `W(q) = sigma_D (1 - q/2)^4 (1 + 2q)` for `q = r/h < 2`, with `sigma_2 = 7 / (4 pi
//! h^2)` and `sigma_3 = 21 / (16 pi h^3)` (REFERENCE section 6).

use std::f64::consts::PI;

/// Wendland C2 in `D` dimensions with smoothing length `h`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct WendlandC2<const D: usize> {
    h: f64,
    sigma: f64,
}

impl<const D: usize> WendlandC2<D> {
    /// The kernel of smoothing length `h_m` (support `2 h_m`). `D` must be 2 or 3.
    pub(crate) fn new(h_m: f64) -> Self {
        let sigma = match D {
            2 => 7.0 / (4.0 * PI * h_m * h_m),
            3 => 21.0 / (16.0 * PI * h_m * h_m * h_m),
            _ => panic!("Wendland C2 is defined here for D = 2 or 3, not {D}"),
        };
        WendlandC2 { h: h_m, sigma }
    }

    /// Smoothing length, m.
    pub(crate) fn h(&self) -> f64 {
        self.h
    }

    /// Support radius `2h`, m.
    pub(crate) fn support(&self) -> f64 {
        2.0 * self.h
    }

    /// `W(r)`, 1/m^D.
    #[inline]
    pub(crate) fn w(&self, r: f64) -> f64 {
        let q = r / self.h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        let t2 = t * t;
        self.sigma * t2 * t2 * (1.0 + 2.0 * q)
    }

    /// `F(r)` such that `grad_i W(|x_i - x_j|) = F(r) (x_i - x_j)`: `F = -5 sigma / h^2
    /// (1 - q/2)^3` (from `dW/dq = -5 q sigma (1 - q/2)^3`), 1/m^(D+2).
    #[inline]
    pub(crate) fn grad_factor(&self, r: f64) -> f64 {
        let q = r / self.h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        -5.0 * self.sigma / (self.h * self.h) * t * t * t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integrates `W` over its support on a fine lattice: it is normalised, and the
    /// gradient factor is the derivative of `W`.
    #[test]
    fn normalised_and_consistent() {
        let h = 0.37;
        let k2 = WendlandC2::<2>::new(h);
        let n = 400;
        let d = 4.0 * h / n as f64;
        let mut s = 0.0;
        for i in 0..n {
            for j in 0..n {
                let x = -2.0 * h + (i as f64 + 0.5) * d;
                let y = -2.0 * h + (j as f64 + 0.5) * d;
                s += k2.w((x * x + y * y).sqrt()) * d * d;
            }
        }
        assert!((s - 1.0).abs() < 1e-4, "2D integral {s}");
        let k3 = WendlandC2::<3>::new(h);
        // Radial integral 4 pi int_0^2h W r^2 dr by the midpoint rule.
        let m = 20000;
        let dr = 2.0 * h / m as f64;
        let s3: f64 = (0..m)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                4.0 * PI * r * r * k3.w(r) * dr
            })
            .sum();
        assert!((s3 - 1.0).abs() < 1e-8, "3D integral {s3}");
        for r in [0.1 * h, 0.9 * h, 1.7 * h] {
            let e = 1e-6 * h;
            let dw = (k3.w(r + e) - k3.w(r - e)) / (2.0 * e);
            assert!((dw - k3.grad_factor(r) * r).abs() < 1e-6 * dw.abs());
        }
        assert_eq!(k3.w(2.0 * h), 0.0);
        assert_eq!(k2.grad_factor(2.5 * h), 0.0);
    }
}
