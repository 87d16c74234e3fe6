//! Filters: second-order Butterworth sections and a running mean.

use crate::math::{sqrt, tan, Vec3};
use core::f32::consts::PI;
use core::fmt;
use heapless::HistoryBuffer;

/// Low-pass or high-pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BiquadKind {
    /// Passes what is below the cut-off; gain 1 at DC.
    LowPass,
    /// Passes what is above the cut-off; gain 0 at DC.
    HighPass,
}

/// Design of a 2nd-order Butterworth section. `Copy + Default`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ButterworthParams {
    /// Low-pass or high-pass. Default low-pass.
    pub kind: BiquadKind,
    /// -3 dB cut-off frequency, Hz. Default 5 Hz.
    pub cutoff_hz: f32,
    /// Sample rate, Hz. Default 200 Hz (the thesis' BIOPAC rate).
    pub rate_hz: f32,
}

impl Default for ButterworthParams {
    fn default() -> Self {
        Self {
            kind: BiquadKind::LowPass,
            cutoff_hz: 5.0,
            rate_hz: 200.0,
        }
    }
}

/// Why a filter could not be designed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FilterDesignError {
    /// The cut-off must lie strictly between 0 and the Nyquist frequency rate/2.
    CutoffOutOfRange {
        /// The cut-off asked for, Hz.
        cutoff_hz: f32,
        /// Half the sample rate, Hz.
        nyquist_hz: f32,
    },
}

impl fmt::Display for FilterDesignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::CutoffOutOfRange {
                cutoff_hz,
                nyquist_hz,
            } => write!(
                f,
                "cut-off {cutoff_hz} Hz must be > 0 and below the Nyquist frequency {nyquist_hz} Hz"
            ),
        }
    }
}

impl core::error::Error for FilterDesignError {}

/// Coefficients of `H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BiquadCoefficients {
    /// Numerator `b0, b1, b2`.
    pub b: [f32; 3],
    /// Denominator `a1, a2` (`a0` is 1).
    pub a: [f32; 2],
}

impl BiquadCoefficients {
    /// Butterworth (Q = 1/sqrt 2) by the bilinear transform with the cut-off pre-warped,
    /// so the -3 dB point is exactly at `cutoff_hz` (RBJ Audio EQ Cookbook form).
    pub fn butterworth(p: ButterworthParams) -> Result<Self, FilterDesignError> {
        let nyquist_hz = p.rate_hz / 2.0;
        if !(p.cutoff_hz > 0.0 && p.cutoff_hz < nyquist_hz) {
            return Err(FilterDesignError::CutoffOutOfRange {
                cutoff_hz: p.cutoff_hz,
                nyquist_hz,
            });
        }
        let k = tan(PI * p.cutoff_hz / p.rate_hz);
        let q_inv = sqrt(2.0);
        let norm = 1.0 / (1.0 + k * q_inv + k * k);
        let a = [2.0 * (k * k - 1.0) * norm, (1.0 - k * q_inv + k * k) * norm];
        let b = match p.kind {
            BiquadKind::LowPass => {
                let b0 = k * k * norm;
                [b0, 2.0 * b0, b0]
            }
            BiquadKind::HighPass => [norm, -2.0 * norm, norm],
        };
        Ok(Self { b, a })
    }

    /// Gain at DC, `H(1)`.
    pub fn dc_gain(&self) -> f32 {
        (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1])
    }
}

/// A biquad on three axes at once, transposed direct form II. The first sample
/// initialises the state to the steady state for a constant input equal to it, so a
/// low-pass starts at the signal instead of ringing up from zero (and a high-pass starts
/// at zero). Memory: 48 bytes.
///
/// # Examples
///
/// A Butterworth low-pass passes DC with gain 1, from the first sample on.
///
/// ```
/// use vestib_firmware::filter::{Biquad3, ButterworthParams};
///
/// let mut lp = Biquad3::butterworth(ButterworthParams::default()).unwrap();
/// for _ in 0..100 {
///     let y = lp.update([0.1, -0.2, 9.81]);
///     assert!((y[0] - 0.1).abs() < 1e-4 && (y[1] + 0.2).abs() < 1e-4);
///     assert!((y[2] - 9.81).abs() < 1e-4);
/// }
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Biquad3 {
    c: BiquadCoefficients,
    z1: Vec3,
    z2: Vec3,
    started: bool,
}

impl Biquad3 {
    /// A filter with these coefficients, started by its first sample.
    pub fn new(c: BiquadCoefficients) -> Self {
        Self {
            c,
            z1: [0.0; 3],
            z2: [0.0; 3],
            started: false,
        }
    }

    /// A 2nd-order Butterworth filter ([`BiquadCoefficients::butterworth`]), or why the
    /// cut-off cannot be designed.
    pub fn butterworth(p: ButterworthParams) -> Result<Self, FilterDesignError> {
        Ok(Self::new(BiquadCoefficients::butterworth(p)?))
    }

    /// Filters one sample. A non-finite input is passed through without touching the
    /// state, so one bad sample does not poison the filter forever.
    pub fn update(&mut self, x: Vec3) -> Vec3 {
        if !crate::math::is_finite3(x) {
            return x;
        }
        let BiquadCoefficients { b, a } = self.c;
        if !self.started {
            let g = self.c.dc_gain();
            for i in 0..3 {
                let y = g * x[i];
                self.z2[i] = b[2] * x[i] - a[1] * y;
                self.z1[i] = b[1] * x[i] - a[0] * y + self.z2[i];
            }
            self.started = true;
        }
        let mut y = [0.0f32; 3];
        for i in 0..3 {
            y[i] = b[0] * x[i] + self.z1[i];
            self.z1[i] = b[1] * x[i] - a[0] * y[i] + self.z2[i];
            self.z2[i] = b[2] * x[i] - a[1] * y[i];
        }
        y
    }

    /// Forgets the state: the next sample starts the filter as the first one did.
    pub fn reset(&mut self) {
        self.z1 = [0.0; 3];
        self.z2 = [0.0; 3];
        self.started = false;
    }
}

/// Mean of the last `N` samples on three axes (fewer while filling up), with the window
/// length chosen at compile time (`RunningMean<200>` = 1 s at 200 Hz). The sum is kept
/// in f64 and rebuilt from the window every `N` samples, so it does not drift over hours.
/// Memory: `12 N + 48` bytes.
///
/// # Examples
///
/// The mean of the last four samples.
///
/// ```
/// use vestib_firmware::filter::RunningMean;
///
/// let mut mean = RunningMean::<4>::default();
/// let mut m = [0.0; 3];
/// for v in [1.0, 2.0, 3.0, 4.0, 5.0] {
///     m = mean.update([v, 0.0, -v]);
/// }
/// assert_eq!(m, [3.5, 0.0, -3.5]);
/// ```
#[derive(Clone, Debug)]
pub struct RunningMean<const N: usize> {
    window: HistoryBuffer<Vec3, N>,
    sum: [f64; 3],
    since_rebuild: usize,
}

impl<const N: usize> Default for RunningMean<N> {
    fn default() -> Self {
        Self {
            window: HistoryBuffer::new(),
            sum: [0.0; 3],
            since_rebuild: 0,
        }
    }
}

impl<const N: usize> RunningMean<N> {
    /// Adds a sample and returns the mean of the window. Non-finite samples are
    /// skipped (the current mean is returned).
    pub fn update(&mut self, x: Vec3) -> Vec3 {
        if crate::math::is_finite3(x) {
            if self.window.len() == N {
                let old = *self.window.oldest_ordered().next().expect("full window");
                for i in 0..3 {
                    self.sum[i] -= old[i] as f64;
                }
            }
            self.window.write(x);
            for i in 0..3 {
                self.sum[i] += x[i] as f64;
            }
            self.since_rebuild += 1;
            if self.since_rebuild >= N {
                self.sum = [0.0; 3];
                for v in self.window.oldest_ordered() {
                    for i in 0..3 {
                        self.sum[i] += v[i] as f64;
                    }
                }
                self.since_rebuild = 0;
            }
        }
        self.mean()
    }

    /// Mean of the window (zero before the first sample).
    pub fn mean(&self) -> Vec3 {
        let n = self.window.len().max(1) as f64;
        [
            (self.sum[0] / n) as f32,
            (self.sum[1] / n) as f32,
            (self.sum[2] / n) as f32,
        ]
    }

    /// Samples in the window, at most `N`.
    pub fn len(&self) -> usize {
        self.window.len()
    }

    /// No sample has been added yet.
    pub fn is_empty(&self) -> bool {
        self.window.len() == 0
    }
}

/// Subtracts the running mean of the last `N` samples: the streaming form of the
/// thesis' "normalized to zero mean". Memory: that of [`RunningMean<N>`].
#[derive(Clone, Debug, Default)]
pub struct ZeroMean<const N: usize> {
    mean: RunningMean<N>,
}

impl<const N: usize> ZeroMean<N> {
    /// Adds a sample and returns it minus the mean of the window (this sample included).
    /// A non-finite sample is not added to the window.
    pub fn update(&mut self, x: Vec3) -> Vec3 {
        let m = self.mean.update(x);
        [x[0] - m[0], x[1] - m[1], x[2] - m[2]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gain_at(c: &BiquadCoefficients, f_hz: f32, rate_hz: f32) -> f32 {
        // |H(e^{jw})| evaluated in f64 for a clean reference.
        let w = 2.0 * core::f64::consts::PI * f_hz as f64 / rate_hz as f64;
        let (c1, s1) = (w.cos(), w.sin());
        let (c2, s2) = ((2.0 * w).cos(), (2.0 * w).sin());
        let b = c.b.map(|v| v as f64);
        let a = c.a.map(|v| v as f64);
        let nr = b[0] + b[1] * c1 + b[2] * c2;
        let ni = -(b[1] * s1 + b[2] * s2);
        let dr = 1.0 + a[0] * c1 + a[1] * c2;
        let di = -(a[0] * s1 + a[1] * s2);
        (((nr * nr + ni * ni) / (dr * dr + di * di)).sqrt()) as f32
    }

    /// Butterworth magnitude |H| = 1/sqrt(1 + (f/fc)^2n) holds exactly at the cut-off
    /// (-3 dB) and, with the bilinear pre-warp, only approximately elsewhere.
    #[test]
    fn butterworth_is_minus_3db_at_cutoff() {
        for kind in [BiquadKind::LowPass, BiquadKind::HighPass] {
            let p = ButterworthParams {
                kind,
                cutoff_hz: 10.0,
                rate_hz: 200.0,
            };
            let c = BiquadCoefficients::butterworth(p).unwrap();
            let g = gain_at(&c, 10.0, 200.0);
            assert!(
                (g - core::f32::consts::FRAC_1_SQRT_2).abs() < 1e-5,
                "{kind:?} {g}"
            );
        }
        let lp = BiquadCoefficients::butterworth(ButterworthParams::default()).unwrap();
        assert!((lp.dc_gain() - 1.0).abs() < 1e-5);
        // Two octaves above a 5 Hz cut-off a 2nd-order filter is down ~24 dB.
        let g20 = gain_at(&lp, 20.0, 200.0);
        assert!(g20 < 0.07 && g20 > 0.05, "{g20}");
    }

    #[test]
    fn design_rejects_cutoff_beyond_nyquist() {
        let p = ButterworthParams {
            cutoff_hz: 150.0,
            ..Default::default()
        };
        assert!(BiquadCoefficients::butterworth(p).is_err());
    }

    #[test]
    fn lowpass_starts_in_steady_state_and_skips_nan() {
        let mut f = Biquad3::butterworth(ButterworthParams::default()).unwrap();
        let y = f.update([9.81, 0.0, -1.0]);
        assert!(
            (y[0] - 9.81).abs() < 1e-4 && (y[2] + 1.0).abs() < 1e-5,
            "{y:?}"
        );
        f.update([f32::NAN; 3]);
        let y = f.update([9.81, 0.0, -1.0]);
        assert!((y[0] - 9.81).abs() < 1e-4, "{y:?}");
    }

    #[test]
    fn running_mean_window() {
        let mut m = RunningMean::<4>::default();
        for v in [1.0, 2.0, 3.0, 4.0, 5.0, 6.0] {
            m.update([v, -v, 0.0]);
        }
        assert_eq!(m.mean(), [4.5, -4.5, 0.0]);
        let mut z = ZeroMean::<4>::default();
        let mut last = [0.0; 3];
        for _ in 0..10 {
            last = z.update([2.0, 2.0, 2.0]);
        }
        assert_eq!(last, [0.0; 3]);
    }
}
