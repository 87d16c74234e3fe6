//! Cell-linked list for the SPH neighbour search: cells of edge `>= h` (half the kernel
//! support `2h`) over a fixed box, optionally periodic per axis (minimum-image
//! distances), searched two cells each way: in 3D the 5^3 half-cells hold 58 % of the
//! candidates of the 3^3 full-support cells. Particles are binned by a stable counting
//! sort, so neighbours are visited in a fixed order and results do not depend on the
//! thread count; along `x` the five cells of a row are one contiguous run.

// Index loops over small fixed-size arrays read more clearly than iterator chains here.
#![allow(clippy::needless_range_loop)]

/// Cells searched each way from a particle's own: cells are `support / REACH` wide.
const REACH: i64 = 2;

/// A cell-linked list over `[lo, hi]`.
#[derive(Clone, Debug)]
pub(crate) struct CellList<const D: usize> {
    lo: [f64; D],
    cell: [f64; D],
    dims: [usize; D],
    period: [Option<f64>; D],
    start: Vec<usize>,
    sorted: Vec<usize>,
    scratch: Vec<usize>,
}

/// Why a cell list cannot be built.
#[derive(Clone, Debug, PartialEq)]
pub enum CellError {
    /// A periodic axis is shorter than three kernel supports (`2 REACH + 1` cells):
    /// `2h` is too large for the period.
    PeriodTooShort {
        /// The periodic axis (0 = x, 1 = y, 2 = z).
        axis: usize,
        /// Its period (the box's length along it), m.
        period: f64,
        /// The kernel support `2h`, m.
        support: f64,
    },
    /// The box is empty or not finite.
    BadBox,
}

impl std::fmt::Display for CellError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CellError::PeriodTooShort {
                axis,
                period,
                support,
            } => write!(
                f,
                "periodic axis {axis} of length {period:e} m holds fewer than 3 cells of the \
                 kernel support {support:e} m; make the periodic box longer or the particles \
                 finer"
            ),
            CellError::BadBox => write!(f, "the particle box is empty or not finite"),
        }
    }
}

impl<const D: usize> CellList<D> {
    /// Cells of edge at least `support / REACH` over `[lo, hi]`; `period[k] = Some(L)`
    /// makes axis `k` periodic with period `L = hi[k] - lo[k]` (cells then tile it
    /// exactly).
    pub(crate) fn new(
        lo: [f64; D],
        hi: [f64; D],
        support: f64,
        periodic: [bool; D],
    ) -> Result<Self, CellError> {
        let mut dims = [1usize; D];
        let edge = support / REACH as f64;
        let mut cell = [edge; D];
        let mut period = [None; D];
        for k in 0..D {
            let len = hi[k] - lo[k];
            if !(len.is_finite() && len > 0.0 && support > 0.0) {
                return Err(CellError::BadBox);
            }
            let n = ((len / edge).floor() as usize).max(1);
            if periodic[k] {
                if n < (2 * REACH + 1) as usize {
                    return Err(CellError::PeriodTooShort {
                        axis: k,
                        period: len,
                        support,
                    });
                }
                period[k] = Some(len);
                cell[k] = len / n as f64;
                dims[k] = n;
            } else {
                dims[k] = (len / edge).ceil().max(1.0) as usize;
            }
        }
        Ok(CellList {
            lo,
            cell,
            dims,
            period,
            start: Vec::new(),
            sorted: Vec::new(),
            scratch: Vec::new(),
        })
    }

    /// Minimum-image difference `a - b`.
    #[inline]
    pub(crate) fn delta(&self, a: &[f64; D], b: &[f64; D]) -> [f64; D] {
        let mut d = [0.0; D];
        for k in 0..D {
            d[k] = a[k] - b[k];
            if let Some(l) = self.period[k] {
                d[k] -= l * (d[k] / l).round();
            }
        }
        d
    }

    /// Wraps a position into the periodic box.
    #[inline]
    pub(crate) fn wrap(&self, x: &mut [f64; D]) {
        for k in 0..D {
            if let Some(l) = self.period[k] {
                x[k] = self.lo[k] + (x[k] - self.lo[k]).rem_euclid(l);
            }
        }
    }

    #[inline]
    fn coord(&self, x: &[f64; D]) -> [usize; D] {
        let mut c = [0usize; D];
        for k in 0..D {
            let t = ((x[k] - self.lo[k]) / self.cell[k]).floor();
            c[k] = if t.is_nan() || t < 0.0 {
                0
            } else {
                (t as usize).min(self.dims[k] - 1)
            };
        }
        c
    }

    #[inline]
    fn linear(&self, c: &[usize; D]) -> usize {
        let mut idx = 0;
        for k in (0..D).rev() {
            idx = idx * self.dims[k] + c[k];
        }
        idx
    }

    /// Bins the particles (stable: within a cell, by index).
    pub(crate) fn build(&mut self, x: &[[f64; D]]) {
        let ncell: usize = self.dims.iter().product();
        self.start.clear();
        self.start.resize(ncell + 1, 0);
        self.scratch.clear();
        for p in x {
            let c = self.linear(&self.coord(p));
            self.scratch.push(c);
            self.start[c + 1] += 1;
        }
        for i in 0..ncell {
            self.start[i + 1] += self.start[i];
        }
        self.sorted.clear();
        self.sorted.resize(x.len(), 0);
        let mut fill = self.start.clone();
        for (i, &c) in self.scratch.iter().enumerate() {
            self.sorted[fill[c]] = i;
            fill[c] += 1;
        }
    }

    /// Calls `f(j, x_i - x_j, r)` for every particle `j` (including `i` itself if it is
    /// in `x`) with `r < support`, in a fixed order.
    #[inline]
    pub(crate) fn for_each_neighbour(
        &self,
        xi: &[f64; D],
        x: &[[f64; D]],
        support: f64,
        mut f: impl FnMut(usize, [f64; D], f64),
    ) {
        let c0 = self.coord(xi);
        let s2 = support * support;
        let n0 = self.dims[0] as i64;
        let mut visit = |li_from: usize, li_to: usize| {
            for &j in &self.sorted[self.start[li_from]..self.start[li_to + 1]] {
                let d = self.delta(xi, &x[j]);
                let r2: f64 = d.iter().map(|t| t * t).sum();
                if r2 < s2 {
                    f(j, d, r2.sqrt());
                }
            }
        };
        // Offsets of the axes above x; x is walked as a run.
        let mut off = [-REACH; D];
        loop {
            let mut c = [0usize; D];
            let mut ok = true;
            for k in 1..D {
                let t = c0[k] as i64 + off[k];
                let n = self.dims[k] as i64;
                if self.period[k].is_some() {
                    c[k] = t.rem_euclid(n) as usize;
                } else if t < 0 || t >= n {
                    ok = false;
                    break;
                } else {
                    c[k] = t as usize;
                }
            }
            if ok {
                let (lo, hi) = (c0[0] as i64 - REACH, c0[0] as i64 + REACH);
                if self.period[0].is_some() && (lo < 0 || hi >= n0) {
                    // A wrapped row: cell by cell, in offset order.
                    for t in lo..=hi {
                        c[0] = t.rem_euclid(n0) as usize;
                        let li = self.linear(&c);
                        visit(li, li);
                    }
                } else {
                    c[0] = lo.max(0) as usize;
                    let from = self.linear(&c);
                    c[0] = hi.min(n0 - 1) as usize;
                    let to = self.linear(&c);
                    visit(from, to);
                }
            }
            let mut k = 1;
            loop {
                if k >= D {
                    return;
                }
                if off[k] < REACH {
                    off[k] += 1;
                    break;
                }
                off[k] = -REACH;
                k += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbours_match_brute_force_with_periodicity() {
        let mut s = 7u64;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let x: Vec<[f64; 2]> = (0..500).map(|_| [rnd() * 1.0, rnd() * 0.5]).collect();
        let support = 0.11;
        let mut cl = CellList::new([0.0, 0.0], [1.0, 0.5], support, [true, false]).unwrap();
        cl.build(&x);
        for (i, xi) in x.iter().enumerate().step_by(7) {
            let mut got = Vec::new();
            cl.for_each_neighbour(xi, &x, support, |j, _, _| got.push(j));
            got.sort_unstable();
            let mut want: Vec<usize> = (0..x.len())
                .filter(|&j| {
                    let mut dx = xi[0] - x[j][0];
                    dx -= dx.round();
                    let dy = xi[1] - x[j][1];
                    (dx * dx + dy * dy).sqrt() < support
                })
                .collect();
            want.sort_unstable();
            assert_eq!(got, want, "particle {i}");
        }
        assert!(matches!(
            CellList::<2>::new([0.0, 0.0], [0.2, 1.0], 0.1, [true, false]),
            Err(CellError::PeriodTooShort { axis: 0, .. })
        ));
    }
}
