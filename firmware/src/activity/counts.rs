//! ActiGraph activity counts, streaming and allocation-free, bit-exact with ActiGraph's
//! open-sourced algorithm (`agcounts` 0.2.6, Neishabouri et al. 2022, Sci Rep;
//! the same numbers as ActiLife).
//!
//! [`ActivityCounter::push`] reads like the algorithm:
//!
//! 1. resample to 30 Hz and round to 3 decimals of g (`resample.rs`);
//! 2. band-pass IIR (`BPF_B`, `BPF_A`), started in its steady state for the first
//!    30 Hz sample (scipy `lfilter_zi` times that sample);
//! 3. gain `COUNTS_GAIN` = 17.127 counts per g;
//! 4. `|y|`, below 4 -> 0, above 128 -> 128, floor;
//! 5. 10 Hz: floor of the mean of non-overlapping blocks of 3;
//! 6. sum of `10 * epoch_s` blocks per epoch.
//!
//! An incomplete last epoch is dropped, as agcounts does (its docstring's
//! `ceil(n_samples / freq)` is not what its code does). Output axes keep the input
//! order: with X, Y, Z raw data ActiLife's Axis1 = Y, Axis2 = X, Axis3 = Z.
//!
//! ## Precision
//!
//! Everything before the floor runs in `f64`, as agcounts (numpy float64) does, with
//! the same operation order as numpy and scipy's `lfilter`, so the values are the same
//! doubles and the counts the same integers. The counts are floors of `|17.127 y|` and
//! of block means, so any difference in the filtered value moves a count whenever the
//! value sits near an integer, and the 8th-order band-pass (poles near z = 1) amplifies
//! rounding: with the band-pass alone in `f32` (scipy, on the 100 Hz fixture), 8 of 30
//! five-second epochs differ from agcounts by 1-2 counts. On a Cortex-M4F
//! (single-precision FPU) `f64` is software-emulated but still correctly rounded; the
//! band-pass costs 17 multiplications and 16 additions per axis per 30 Hz sample, the
//! 32-128 Hz FIR 32-128 multiply-adds per axis per 256 Hz sample (its non-zero taps).
//!
//! Non-finite input (NaN, infinity) has no meaning in agcounts; here an axis holds its
//! last finite value (0 before the first), so a bad sample cannot poison the filters.
//!
//! ## Where it can still differ from agcounts
//!
//! At 32/64/128 Hz numpy's convolution may sum the 255-tap FIR in another order (BLAS
//! `ddot`), so a 256 Hz value may differ in its last bit; that only shows if it moves
//! the 3-decimal rounding of a 30 Hz sample, which needs the value within ~1e-16 of a
//! rounding tie (not seen in the fixtures). A 32-128 Hz recording
//! shorter than 255 samples at 256 Hz (under 1 s) is treated differently by numpy's
//! "same" mode, but it yields no complete epoch anyway.

use super::resample::{round_3_decimals, Pow2To30, Rational30};
use core::fmt;

/// Band-pass numerator of ActiLife (agcounts `INPUT_COEFFICIENTS`; the trailing 0 is
/// ActiLife's, kept so the filter is the same 8 states).
pub const BPF_B: [f64; 9] = [
    -0.009341062898525,
    -0.025470289659360,
    -0.004235264826105,
    0.044152415456420,
    0.036493718347760,
    -0.011893961934740,
    -0.022917390623150,
    -0.006788163862310,
    0.000000000000000,
];

/// Band-pass denominator of ActiLife (agcounts `OUTPUT_COEFFICIENTS`), `a0 = 1`.
pub const BPF_A: [f64; 9] = [
    1.0,
    -3.63367395910957,
    5.03689812757486,
    -3.09612247819666,
    0.50620507633883,
    0.32421701566682,
    -0.15685485875559,
    0.01949130205890,
    0.0,
];

/// scipy 1.17.1 `lfilter_zi(BPF_B, BPF_A)` (`repr` of each value): the filter state for
/// a constant input of 1. Times the first sample it starts the filter in its steady
/// state. Stored rather than solved on the device so the start matches bit for bit.
pub const BPF_ZI: [f64; 8] = [
    0.00934106283625817,
    0.034811352721875514,
    0.03904661723434884,
    -0.005105798029285434,
    -0.041599516408565226,
    -0.02970555449401319,
    -0.00678816386109634,
    0.0,
];

/// Counts per filtered g: `(3 / 4096) / (2.6 / 256) * 237.5 = 17.1274038...`, ActiLife's
/// value (the firmware of the devices used 17.128125). Evaluated in this order, as
/// agcounts does, so the double is the same.
pub(crate) const COUNTS_GAIN: f64 = (3.0 / 4096.0) / (2.6 / 256.0) * 237.5;

/// Below this the filtered, scaled value counts 0 (dead-band).
pub(crate) const DEAD_BAND: f64 = 4.0;

/// Above this it counts this (saturation), per 30 Hz sample.
pub(crate) const SATURATION: f64 = 128.0;

/// Settings of the count algorithm. `Copy + Default`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CountsParams {
    /// Raw sample rate, Hz: 30, 40, 50, 60, 70, 80, 90, 100, or 32, 64, 128, 256.
    /// Default 30 Hz (GT1M).
    pub sample_rate_hz: u16,
    /// Epoch length, s, at least 1. Default 5 s (the thesis' protocol).
    pub epoch_s: u16,
}

impl Default for CountsParams {
    fn default() -> Self {
        Self {
            sample_rate_hz: 30,
            epoch_s: 5,
        }
    }
}

impl CountsParams {
    /// The rates the algorithm accepts.
    pub(crate) const SUPPORTED_RATES_HZ: [u16; 12] =
        [30, 40, 50, 60, 70, 80, 90, 100, 32, 64, 128, 256];

    /// Checks the rate and the epoch length.
    pub fn validate(&self) -> Result<(), CountsParamsError> {
        if !Self::SUPPORTED_RATES_HZ.contains(&self.sample_rate_hz) {
            return Err(CountsParamsError::UnsupportedSampleRate {
                sample_rate_hz: self.sample_rate_hz,
            });
        }
        if self.epoch_s == 0 {
            return Err(CountsParamsError::ZeroEpoch);
        }
        Ok(())
    }

    /// 10 Hz blocks per epoch.
    pub(crate) fn blocks_per_epoch(&self) -> u32 {
        self.epoch_s as u32 * 10
    }
}

/// Why [`CountsParams`] were rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CountsParamsError {
    /// The raw rate is not one ActiGraph's resamplers handle.
    UnsupportedSampleRate {
        /// The rejected rate, Hz.
        sample_rate_hz: u16,
    },
    /// The epoch must be at least 1 s.
    ZeroEpoch,
}

impl fmt::Display for CountsParamsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::UnsupportedSampleRate { sample_rate_hz } => write!(
                f,
                "sample rate {sample_rate_hz} Hz is not supported by the ActiGraph count \
                 algorithm: use 30-100 Hz in steps of 10, or 32, 64, 128, 256 Hz"
            ),
            Self::ZeroEpoch => write!(f, "epoch length 0 s: the epoch must be at least 1 s"),
        }
    }
}

impl core::error::Error for CountsParamsError {}

/// Counts of one complete epoch, axes in the input order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EpochCounts {
    /// Epoch number since the start (or the last [`ActivityCounter::finish`]), from 0.
    pub index: u32,
    /// Activity counts of the epoch per axis, in the order of the samples' axes.
    pub counts: [u32; 3],
}

/// Vector magnitude `sqrt(c0^2 + c1^2 + c2^2)` of three axes' counts: the one formula
/// for every epoch and file (ActiLife's "Vector Magnitude").
pub fn vector_magnitude(counts: [u32; 3]) -> f64 {
    let [a, b, c] = counts.map(|v| v as f64);
    libm::sqrt(a * a + b * b + c * c)
}

impl EpochCounts {
    /// [`vector_magnitude`] of the epoch's counts.
    pub fn vector_magnitude(&self) -> f64 {
        vector_magnitude(self.counts)
    }
}

/// The 30 Hz resampler of a rate.
// No allocation on the device, so no Box: the counter has the size of the larger
// resampler whatever the rate, and that size is documented.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
enum Resampler {
    Rational(Rational30),
    Pow2(Pow2To30),
}

/// The band-pass on three axes, direct form II transposed in scipy `lfilter`'s operation
/// order. Memory: 200 bytes.
#[derive(Clone, Copy, Debug)]
pub(super) struct BandPass {
    pub(super) z: [[f64; 8]; 3],
    pub(super) started: bool,
}

impl BandPass {
    const fn new() -> Self {
        Self {
            z: [[0.0; 8]; 3],
            started: false,
        }
    }

    fn filter(&mut self, x: [f64; 3]) -> [f64; 3] {
        if !self.started {
            for a in 0..3 {
                self.z[a] = BPF_ZI.map(|zi| zi * x[a]);
            }
            self.started = true;
        }
        let mut y = [0.0; 3];
        for a in 0..3 {
            let z = &mut self.z[a];
            let xn = x[a];
            let yn = z[0] + BPF_B[0] * xn;
            for n in 0..7 {
                z[n] = z[n + 1] + xn * BPF_B[n + 1] - yn * BPF_A[n + 1];
            }
            z[7] = BPF_B[8] * xn - BPF_A[8] * yn;
            y[a] = yn;
        }
        y
    }
}

/// 30 Hz samples staged per chunk by [`ActivityCounter::push_slice`]: the chunk buffers
/// live on the stack (`SLICE_CHUNK` x (32 + 32 + 16) bytes = 10 KiB).
pub(crate) const SLICE_CHUNK: usize = 128;

/// The band-pass of a chunk of 30 Hz samples, lane-major: `x[i]` holds sample `i` of
/// the three axes in lanes 0-2 (lane 3 is padding, zero), `z[n]` state `n` of each
/// lane, `y[i]` the output. Every lane runs exactly the operations of
/// [`BandPass::filter`], so the values are the same doubles; the layout lets the
/// compiler put one sample of all axes in vector registers, where
/// the per-sample path runs the axes one after the other. Only arithmetic in the
/// loop: the trimming is a separate pass, off the filter's dependency chain.
#[inline(always)]
fn band_pass_lanes(z: &mut [[f64; 4]; 8], x: &[[f64; 4]], y: &mut [[f64; 4]]) {
    /// `z + x b - y a` per lane, in this order (as `lfilter`).
    #[inline(always)]
    fn step(z: [f64; 4], x: [f64; 4], b: f64, y: [f64; 4], a: f64) -> [f64; 4] {
        [
            z[0] + x[0] * b - y[0] * a,
            z[1] + x[1] * b - y[1] * a,
            z[2] + x[2] * b - y[2] * a,
            z[3] + x[3] * b - y[3] * a,
        ]
    }
    let (b, a) = (BPF_B, BPF_A);
    let [mut z0, mut z1, mut z2, mut z3, mut z4, mut z5, mut z6, mut z7] = *z;
    for (xn, yo) in x.iter().zip(y.iter_mut()) {
        let xn = *xn;
        let yn = step(z0, xn, b[0], [0.0; 4], 0.0);
        z0 = step(z1, xn, b[1], yn, a[1]);
        z1 = step(z2, xn, b[2], yn, a[2]);
        z2 = step(z3, xn, b[3], yn, a[3]);
        z3 = step(z4, xn, b[4], yn, a[4]);
        z4 = step(z5, xn, b[5], yn, a[5]);
        z5 = step(z6, xn, b[6], yn, a[6]);
        z6 = step(z7, xn, b[7], yn, a[7]);
        z7 = [
            b[8] * xn[0] - a[8] * yn[0],
            b[8] * xn[1] - a[8] * yn[1],
            b[8] * xn[2] - a[8] * yn[2],
            b[8] * xn[3] - a[8] * yn[3],
        ];
        *yo = yn;
    }
    *z = [z0, z1, z2, z3, z4, z5, z6, z7];
}

/// [`round_3_decimals`] of every lane, in a loop the compiler can vectorise: the
/// 1.5 * 2^52 rounding is exact below 2^51 in magnitude; a chunk with any larger
/// value (over 2e12 g) takes the per-value path with libm's `rint`.
#[inline(always)]
fn round_3_decimals_lanes(x: &mut [[f64; 4]]) {
    const ROUNDER: f64 = 6_755_399_441_055_744.0;
    const LIMIT: f64 = 2_251_799_813_685_248.0;
    let small = x.iter().all(|v| {
        v.iter()
            .fold(true, |ok, &c| ok & ((c * 1000.0).abs() < LIMIT))
    });
    if !small {
        for v in x.iter_mut() {
            *v = v.map(round_3_decimals);
        }
        return;
    }
    for v in x.iter_mut() {
        for c in v.iter_mut() {
            *c = ((*c * 1000.0 + ROUNDER) - ROUNDER) / 1000.0;
        }
    }
}

/// Steps 3-4: gain, `|.|`, dead-band, saturation, floor. Returns 0 or 4..=128.
#[inline(always)]
pub(crate) fn trim(filtered: f64) -> u32 {
    let v = libm::fabs(COUNTS_GAIN * filtered);
    let v = if v < DEAD_BAND {
        0.0
    } else if v > SATURATION {
        SATURATION
    } else {
        v
    };
    // v is in [0, 128]: truncation is the floor, without libm's out-of-line call.
    v as u32
}

/// Streaming ActiGraph counts on three axes.
///
/// Memory: 3 432 bytes whatever the rate (`size_of`, checked in `lib.rs`): the
/// resampler (3 168 bytes, the FIR ring of the 32-128 Hz path), the band-pass state
/// (3 x 8 `f64`), the last finite input and the block and epoch accumulators.
///
/// # Examples
///
/// One second of a still, zero signal at 30 Hz is one 1 s epoch of zero counts.
///
/// ```
/// use vestib_firmware::activity::{ActivityCounter, CountsParams};
///
/// let params = CountsParams { sample_rate_hz: 30, epoch_s: 1 };
/// let mut counter = ActivityCounter::new(params).unwrap();
/// let epochs: Vec<_> = (0..30).filter_map(|_| counter.push([0.0; 3])).collect();
/// assert_eq!(epochs.len(), 1);
/// assert_eq!(epochs[0].counts, [0, 0, 0]);
/// ```
#[derive(Clone, Debug)]
pub struct ActivityCounter {
    pub(super) params: CountsParams,
    resampler: Resampler,
    pub(super) band_pass: BandPass,
    pub(super) last_finite: [f64; 3],
    /// Sum of the trimmed 30 Hz values of the current 10 Hz block.
    pub(super) block_sum: [u32; 3],
    /// Sum of the 10 Hz values of the current epoch.
    pub(super) epoch_sum: [u32; 3],
    /// 30 Hz samples in the current block (0..3).
    pub(super) block_len: u8,
    /// 10 Hz blocks in the current epoch.
    pub(super) epoch_len: u32,
    /// Index of the epoch being filled.
    pub(super) epoch_index: u32,
}

impl ActivityCounter {
    /// A counter at the start of a recording, or why `params` are not supported.
    pub fn new(params: CountsParams) -> Result<Self, CountsParamsError> {
        params.validate()?;
        let resampler = match Rational30::new(params.sample_rate_hz) {
            Some(r) => Resampler::Rational(r),
            None => Resampler::Pow2(Pow2To30::new(params.sample_rate_hz).ok_or(
                CountsParamsError::UnsupportedSampleRate {
                    sample_rate_hz: params.sample_rate_hz,
                },
            )?),
        };
        Ok(Self {
            params,
            resampler,
            band_pass: BandPass::new(),
            last_finite: [0.0; 3],
            block_sum: [0; 3],
            epoch_sum: [0; 3],
            block_len: 0,
            epoch_len: 0,
            epoch_index: 0,
        })
    }

    /// The settings this counter was built with.
    pub fn params(&self) -> CountsParams {
        self.params
    }

    /// One raw sample, g, at `params.sample_rate_hz`. Returns an epoch's counts when
    /// this sample completes it (at most one per sample).
    pub fn push(&mut self, acc_g: [f64; 3]) -> Option<EpochCounts> {
        for a in 0..3 {
            if acc_g[a].is_finite() {
                self.last_finite[a] = acc_g[a];
            }
        }
        let x = self.last_finite;
        let at_30hz = match &mut self.resampler {
            Resampler::Rational(r) => r.push(x),
            Resampler::Pow2(r) => r.push(x).map(|v| v.map(round_3_decimals)),
        };
        at_30hz.and_then(|s| self.push_30hz(s))
    }

    /// Many raw samples at once, the same counts as [`Self::push`] on each in turn
    /// (bit-exact, tested). `sink` gets each completed epoch. Slices may have any length
    /// and may be mixed with `push`; call [`Self::finish`] at the end.
    ///
    /// At 30, 60 and 90 Hz on an x86-64 processor with AVX2 and FMA (detected at run
    /// time) the samples go through the vector loop of `counts_x86.rs`, about 5x faster
    /// than the portable path (BENCHMARKS.md, "Counts: seven days at 30 Hz"); stack:
    /// 11 KiB. Otherwise the 30 Hz samples are staged in chunks of `SLICE_CHUNK` (128),
    /// rounded in one vectorisable pass, and band-passed with the three axes as the
    /// lanes of one `[f64; 4]`, about twice as fast as `push`; stack: 10 KiB.
    pub fn push_slice(&mut self, samples: &[[f64; 3]], mut sink: impl FnMut(EpochCounts)) {
        #[cfg(target_arch = "x86_64")]
        if super::counts_x86::available() {
            if let Resampler::Rational(r) = &mut self.resampler {
                if let Some(m) = r.plain_decimation() {
                    let (m, phase) = (m as usize, r.phase() as usize);
                    let n = samples.len();
                    // The samples at phase 0 are kept: the first at `(m - phase) % m`.
                    let first = (m - phase) % m;
                    let kept = if n > first {
                        (n - first).div_ceil(m)
                    } else {
                        0
                    };
                    r.set_phase(((phase + n) % m) as u8);
                    super::counts_x86::push_decimated(self, samples, first, m, kept, &mut sink);
                    for a in 0..3 {
                        let last = samples.iter().rev().map(|s| s[a]).find(|v| v.is_finite());
                        if let Some(v) = last {
                            self.last_finite[a] = v;
                        }
                    }
                    return;
                }
            }
        }
        self.push_slice_portable(samples, &mut sink)
    }

    /// [`Self::push_slice`] without the x86-64 vector loop.
    fn push_slice_portable(&mut self, samples: &[[f64; 3]], mut sink: impl FnMut(EpochCounts)) {
        let mut staged = [[0.0f64; 4]; SLICE_CHUNK];
        let mut n = 0;
        // 30, 60, 90 Hz: no low-pass, keep every M-th sample (Rational30 with L = 1),
        // written out here so the loop is a strided copy with rounding.
        if let Resampler::Rational(r) = &mut self.resampler {
            if let Some(m) = r.plain_decimation() {
                let mut phase = r.phase();
                let mut held = self.last_finite;
                for s in samples {
                    for a in 0..3 {
                        held[a] = if s[a].is_finite() { s[a] } else { held[a] };
                    }
                    if phase == 0 {
                        staged[n] = [held[0], held[1], held[2], 0.0];
                        n += 1;
                        if n == SLICE_CHUNK {
                            round_3_decimals_lanes(&mut staged);
                            self.push_30hz_chunk(&staged, &mut sink);
                            n = 0;
                        }
                    }
                    phase += 1;
                    if phase == m {
                        phase = 0;
                    }
                }
                self.last_finite = held;
                round_3_decimals_lanes(&mut staged[..n]);
                if let Resampler::Rational(r) = &mut self.resampler {
                    r.set_phase(phase);
                }
                self.push_30hz_chunk(&staged[..n], &mut sink);
                return;
            }
        }
        for s in samples {
            for a in 0..3 {
                if s[a].is_finite() {
                    self.last_finite[a] = s[a];
                }
            }
            let x = self.last_finite;
            let at_30hz = match &mut self.resampler {
                Resampler::Rational(r) => r.push(x),
                Resampler::Pow2(r) => r.push(x).map(|v| v.map(round_3_decimals)),
            };
            if let Some(v) = at_30hz {
                staged[n] = [v[0], v[1], v[2], 0.0];
                n += 1;
                if n == SLICE_CHUNK {
                    self.push_30hz_chunk(&staged, &mut sink);
                    n = 0;
                }
            }
        }
        self.push_30hz_chunk(&staged[..n], &mut sink);
    }

    /// Steps 2-6 for a chunk of 30 Hz samples (rounded, lane-major), see
    /// [`Self::push_slice`].
    #[inline(always)]
    fn push_30hz_chunk(&mut self, x: &[[f64; 4]], sink: &mut impl FnMut(EpochCounts)) {
        let Some(first) = x.first() else {
            return;
        };
        if !self.band_pass.started {
            for a in 0..3 {
                self.band_pass.z[a] = BPF_ZI.map(|zi| zi * first[a]);
            }
            self.band_pass.started = true;
        }
        let mut z = [[0.0f64; 4]; 8];
        for (n, zn) in z.iter_mut().enumerate() {
            for a in 0..3 {
                zn[a] = self.band_pass.z[a][n];
            }
        }
        let mut filtered = [[0.0f64; 4]; SLICE_CHUNK];
        let filtered = &mut filtered[..x.len()];
        band_pass_lanes(&mut z, x, filtered);
        for (n, zn) in z.iter().enumerate() {
            for a in 0..3 {
                self.band_pass.z[a][n] = zn[a];
            }
        }
        let mut trimmed = [[0u32; 4]; SLICE_CHUNK];
        let trimmed = &mut trimmed[..x.len()];
        for (t, y) in trimmed.iter_mut().zip(filtered.iter()) {
            for l in 0..4 {
                t[l] = trim(y[l]);
            }
        }
        for t in trimmed.iter() {
            if let Some(e) = self.add_trimmed([t[0], t[1], t[2]]) {
                sink(e);
            }
        }
    }

    /// End of the recording. The 32-128 Hz path still holds 0.5 s of samples in its
    /// centred FIR; they are flushed (with numpy's zero padding) and may complete one
    /// last epoch, which is returned. A then still incomplete epoch is dropped, as
    /// agcounts does. The counter is reset, ready for a new recording.
    pub fn finish(&mut self) -> Option<EpochCounts> {
        let mut last = None;
        if let Resampler::Pow2(r) = &mut self.resampler {
            let mut tail = [[0.0f64; 3]; 24];
            let mut n = 0;
            r.finish(|s| {
                if n < tail.len() {
                    tail[n] = s;
                    n += 1;
                }
            });
            for s in &tail[..n] {
                if let Some(e) = self.push_30hz(s.map(round_3_decimals)) {
                    last = Some(e);
                }
            }
        }
        *self = Self::new(self.params).expect("params were validated");
        last
    }

    /// Steps 2-6 for one 30 Hz sample (already rounded to 3 decimals).
    fn push_30hz(&mut self, x: [f64; 3]) -> Option<EpochCounts> {
        let y = self.band_pass.filter(x);
        self.add_trimmed(y.map(trim))
    }

    /// Steps 5-6 for one trimmed 30 Hz sample: the 10 Hz block (floor of the mean of
    /// 3) and the epoch sum; returns the epoch this sample completes.
    #[inline(always)]
    fn add_trimmed(&mut self, t: [u32; 3]) -> Option<EpochCounts> {
        for a in 0..3 {
            self.block_sum[a] += t[a];
        }
        self.block_len += 1;
        if self.block_len < 3 {
            return None;
        }
        for a in 0..3 {
            self.epoch_sum[a] += self.block_sum[a] / 3;
        }
        self.block_sum = [0; 3];
        self.block_len = 0;
        self.epoch_len += 1;
        if self.epoch_len < self.params.blocks_per_epoch() {
            return None;
        }
        let out = EpochCounts {
            index: self.epoch_index,
            counts: self.epoch_sum,
        };
        self.epoch_sum = [0; 3];
        self.epoch_len = 0;
        self.epoch_index += 1;
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec::Vec;

    fn run(params: CountsParams, samples: impl IntoIterator<Item = [f64; 3]>) -> Vec<[u32; 3]> {
        let mut c = ActivityCounter::new(params).unwrap();
        let mut out: Vec<[u32; 3]> = samples
            .into_iter()
            .filter_map(|s| c.push(s))
            .map(|e| e.counts)
            .collect();
        out.extend(c.finish().map(|e| e.counts));
        out
    }

    #[test]
    fn all_zero_input_gives_zero_counts_at_every_rate() {
        for &rate in &CountsParams::SUPPORTED_RATES_HZ {
            let p = CountsParams {
                sample_rate_hz: rate,
                epoch_s: 1,
            };
            let out = run(p, (0..rate as usize * 10).map(|_| [0.0; 3]));
            assert_eq!(out.len(), 10, "{rate} Hz");
            assert!(out.iter().all(|c| *c == [0; 3]), "{rate} Hz: {out:?}");
        }
    }

    #[test]
    fn constant_offset_gives_zero_counts_after_start_up() {
        // The steady-state start means a constant gives no transient at all at 30 Hz;
        // the resamplers' own start-up (zero history) may give counts in the first
        // epoch only.
        for &rate in &CountsParams::SUPPORTED_RATES_HZ {
            let p = CountsParams {
                sample_rate_hz: rate,
                epoch_s: 1,
            };
            let out = run(p, (0..rate as usize * 20).map(|_| [1.0, -0.98, 0.25]));
            assert!(
                out[1..out.len() - 1].iter().all(|c| *c == [0; 3]),
                "{rate} Hz: {out:?}"
            );
            if rate == 30 || rate == 60 || rate == 90 {
                assert!(out.iter().all(|c| *c == [0; 3]), "{rate} Hz: {out:?}");
            }
        }
    }

    #[test]
    fn dead_band_and_saturation() {
        assert_eq!(trim(0.0), 0);
        assert_eq!(trim(3.999 / COUNTS_GAIN), 0);
        assert_eq!(trim(-3.999 / COUNTS_GAIN), 0);
        assert_eq!(trim(4.5 / COUNTS_GAIN), 4);
        assert_eq!(trim(-77.9 / COUNTS_GAIN), 77);
        assert_eq!(trim(128.0 / COUNTS_GAIN), 128);
        assert_eq!(trim(1.0e6), 128);
        assert_eq!(trim(-1.0e6), 128);
        // A 0.8 Hz sine of 100 g (inside the 0.29-1.63 Hz pass band) saturates all but
        // the samples near its zero crossings: at most 128 per 30 Hz sample, so at most
        // 128 per 10 Hz block and 1280 per 1 s epoch, and close to it.
        let p = CountsParams {
            sample_rate_hz: 30,
            epoch_s: 1,
        };
        let sine =
            |i: usize| 100.0 * libm::sin(2.0 * core::f64::consts::PI * 0.8 * i as f64 / 30.0);
        let out = run(p, (0..600).map(|i| [sine(i), 0.0, 0.0]));
        assert!(out.iter().all(|c| c[0] <= 1280 && c[1] == 0), "{out:?}");
        assert!(out[2..].iter().all(|c| c[0] >= 1100), "{out:?}");
    }

    #[test]
    fn incomplete_last_epoch_is_dropped() {
        let p = CountsParams {
            sample_rate_hz: 30,
            epoch_s: 5,
        };
        assert_eq!(run(p, (0..30 * 5 * 3 - 1).map(|_| [0.0; 3])).len(), 2);
        assert_eq!(run(p, (0..30 * 5 * 3).map(|_| [0.0; 3])).len(), 3);
    }

    #[test]
    fn unsupported_rate_and_zero_epoch_are_errors() {
        for rate in [0u16, 25, 31, 33, 110, 120, 512] {
            let e = ActivityCounter::new(CountsParams {
                sample_rate_hz: rate,
                epoch_s: 5,
            })
            .unwrap_err();
            assert_eq!(
                e,
                CountsParamsError::UnsupportedSampleRate {
                    sample_rate_hz: rate
                }
            );
            assert!(std::format!("{e}").contains(&std::format!("{rate} Hz")));
        }
        let e = ActivityCounter::new(CountsParams {
            sample_rate_hz: 30,
            epoch_s: 0,
        })
        .unwrap_err();
        assert_eq!(e, CountsParamsError::ZeroEpoch);
    }

    #[test]
    fn non_finite_sample_holds_the_last_value() {
        let p = CountsParams {
            sample_rate_hz: 50,
            epoch_s: 1,
        };
        let clean: Vec<[f64; 3]> = (0..500)
            .map(|i| [libm::sin(i as f64 * 0.3), 0.5, 1.0])
            .collect();
        let mut bad = clean.clone();
        bad[200] = [f64::NAN, f64::INFINITY, 1.0];
        bad[200][0] = f64::NAN;
        let mut held = clean.clone();
        held[200] = [held[199][0], held[199][1], 1.0];
        assert_eq!(run(p, bad), run(p, held));
    }

    #[test]
    fn push_slice_equals_push_with_bad_samples_and_uneven_slices() {
        for rate in [30u16, 50, 60, 64, 90, 100] {
            let p = CountsParams {
                sample_rate_hz: rate,
                epoch_s: 1,
            };
            let mut raw: Vec<[f64; 3]> = (0..rate as usize * 40)
                .map(|i| {
                    let t = i as f64 / rate as f64;
                    [
                        0.9 * libm::sin(5.0 * t),
                        -0.98 + 0.4 * libm::sin(11.0 * t + 1.0),
                        0.3 * libm::cos(3.0 * t),
                    ]
                })
                .collect();
            raw[0][1] = f64::NAN; // before any finite value: held at 0
            raw[333] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
            raw[334][2] = f64::NAN;
            raw[700][0] = 3.0e13; // beyond the fast rounding's range
            let expected = run(p, raw.iter().copied());
            let mut c = ActivityCounter::new(p).unwrap();
            let mut got = Vec::new();
            for chunk in raw.chunks(77) {
                c.push_slice(chunk, |e| got.push(e.counts));
            }
            got.extend(c.finish().map(|e| e.counts));
            assert_eq!(got, expected, "{rate} Hz");
            assert!(expected.iter().any(|e| e[0] > 0), "{rate} Hz: {expected:?}");
        }
    }

    /// A deterministic xorshift generator, uniform in [0, 1).
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// `minutes` of a random walk per axis (steps of up to 0.02 g, pulled back to
    /// gravity), at `rate` Hz, in the 1e-4 g steps of the agcounts fixtures.
    fn random_walk(rate: u16, minutes: usize, seed: u64) -> Vec<[f64; 3]> {
        let mut rng = Rng(seed);
        let mut v = [0.05, -0.98, 0.12];
        (0..rate as usize * 60 * minutes)
            .map(|_| {
                for (a, g) in v.iter_mut().zip([0.05, -0.98, 0.12]) {
                    *a += 0.04 * (rng.next() - 0.5) - 0.01 * (*a - g);
                }
                v.map(|a| libm::round(a * 10000.0) / 10000.0)
            })
            .collect()
    }

    /// `minutes` of still periods, walking and running (1.5-3 Hz steps up to 2 g) and
    /// gravity moving between axes, plus noise, at `rate` Hz.
    fn activity(rate: u16, minutes: usize, seed: u64) -> Vec<[f64; 3]> {
        let mut rng = Rng(seed);
        let n = rate as usize * 60 * minutes;
        let mut level = 0.0;
        let mut phase = 0.0;
        (0..n)
            .map(|i| {
                if i % (rate as usize * 20) == 0 {
                    // A new level every 20 s: still, light, walking or running.
                    level = [0.0, 0.1, 0.5, 1.0][(rng.next() * 4.0) as usize];
                }
                let t = i as f64 / rate as f64;
                phase += 2.0 * core::f64::consts::PI * (1.5 + 1.5 * level) / rate as f64;
                let tilt = libm::sin(2.0 * core::f64::consts::PI * t / 600.0);
                let noise = |r: &mut Rng| 0.01 * (r.next() - 0.5);
                [
                    0.3 * tilt + level * 0.9 * libm::sin(phase) + noise(&mut rng),
                    -0.95 + 0.1 * tilt + level * 2.0 * libm::sin(2.0 * phase) + noise(&mut rng),
                    0.2 - 0.3 * tilt + level * 0.4 * libm::cos(phase + 1.0) + noise(&mut rng),
                ]
            })
            .collect()
    }

    /// Everything a later sample can depend on, bit for bit: the band-pass state (any
    /// NaN as any other), the last finite values and the block and epoch sums.
    fn assert_same_state(a: &ActivityCounter, b: &ActivityCounter, what: &str) {
        assert_eq!(a.band_pass.started, b.band_pass.started, "{what}");
        for ax in 0..3 {
            for n in 0..8 {
                let (u, v) = (a.band_pass.z[ax][n], b.band_pass.z[ax][n]);
                let same = u.to_bits() == v.to_bits() || (u.is_nan() && v.is_nan());
                assert!(same, "{what}: z[{ax}][{n}] {u:e} != {v:e}");
            }
            assert_eq!(
                a.last_finite[ax].to_bits(),
                b.last_finite[ax].to_bits(),
                "{what}"
            );
        }
        assert_eq!(
            (
                a.block_sum,
                a.epoch_sum,
                a.block_len,
                a.epoch_len,
                a.epoch_index
            ),
            (
                b.block_sum,
                b.epoch_sum,
                b.block_len,
                b.epoch_len,
                b.epoch_index
            ),
            "{what}"
        );
    }

    /// `push` per sample against `push_slice` (and its portable path) in slices of the
    /// given lengths (cycled), with the state compared after every slice.
    fn assert_slices_equal_push(p: CountsParams, raw: &[[f64; 3]], lengths: &[usize], what: &str) {
        let mut one = ActivityCounter::new(p).unwrap();
        let mut fast = ActivityCounter::new(p).unwrap();
        let mut portable = ActivityCounter::new(p).unwrap();
        let (mut want, mut got, mut got_portable) = (Vec::new(), Vec::new(), Vec::new());
        let mut at = 0;
        let mut i = 0;
        while at < raw.len() {
            let len = lengths[i % lengths.len()].min(raw.len() - at);
            let slice = &raw[at..at + len];
            want.extend(slice.iter().filter_map(|s| one.push(*s)));
            fast.push_slice(slice, |e| got.push(e));
            portable.push_slice_portable(slice, |e| got_portable.push(e));
            at += len;
            i += 1;
            let what = std::format!("{what}, {} Hz, after sample {at}", p.sample_rate_hz);
            assert_same_state(&one, &fast, &what);
            assert_same_state(&one, &portable, &what);
        }
        want.extend(one.finish());
        got.extend(fast.finish());
        got_portable.extend(portable.finish());
        assert_eq!(got, want, "{what}, {} Hz", p.sample_rate_hz);
        assert_eq!(got_portable, want, "{what}, {} Hz", p.sample_rate_hz);
        assert!(
            want.iter().any(|e| e.counts[0] > 0),
            "{what}: no counts at all"
        );
    }

    /// Slice lengths around the vector loop's chunk of 256 30 Hz samples and the block
    /// of 3, none a multiple of the other, so chunk, block and epoch ends fall anywhere.
    const AWKWARD: [usize; 9] = [1, 2, 255, 256, 257, 1000, 4096, 7, 12_345];

    #[test]
    fn push_slice_is_push_bit_for_bit_on_long_random_walks() {
        for (rate, minutes) in [(30u16, 120), (60, 30), (90, 20), (50, 10), (64, 10)] {
            let raw = random_walk(rate, minutes, 0x5eed + rate as u64);
            for epoch_s in [1u16, 60] {
                let p = CountsParams {
                    sample_rate_hz: rate,
                    epoch_s,
                };
                assert_slices_equal_push(p, &raw, &AWKWARD, "random walk");
            }
        }
    }

    #[test]
    fn push_slice_is_push_bit_for_bit_on_activity() {
        for rate in [30u16, 60, 90, 100] {
            let raw = activity(rate, 60, 7 + rate as u64);
            let p = CountsParams {
                sample_rate_hz: rate,
                epoch_s: 5,
            };
            assert_slices_equal_push(p, &raw, &AWKWARD, "activity");
            assert_slices_equal_push(p, &raw, &[raw.len()], "activity, one slice");
        }
    }

    #[test]
    fn push_slice_is_push_with_non_finite_and_huge_values() {
        for rate in [30u16, 60, 90] {
            let mut raw = activity(rate, 40, 99);
            let n = raw.len();
            raw[0] = [f64::NAN; 3]; // before any finite value: held at 0
            raw[1][2] = f64::INFINITY;
            // A non-finite value at each lane of a 4-value vector, at chunk ends.
            for (k, a) in [(255, 0), (256, 1), (257, 2), (511, 2), (512, 0)] {
                raw[k][a] = f64::NAN;
            }
            // A long run of NaN on one axis across many chunks and slices.
            for s in &mut raw[3000..60_000] {
                s[1] = f64::NAN;
            }
            // Out of the vector rounding's range (|1000 x| >= 2^26) and beyond any
            // filter: a value whose filtered response overflows to infinity and NaN.
            raw[70_000][0] = 67_108.9;
            raw[70_001][0] = -3.0e13;
            raw[n - 100][2] = 1.0e306;
            // The last sample of the recording: loaded without reading past the slice.
            raw[n - 1][0] = f64::NEG_INFINITY;
            let p = CountsParams {
                sample_rate_hz: rate,
                epoch_s: 1,
            };
            assert_slices_equal_push(p, &raw, &AWKWARD, "non-finite");
            assert_slices_equal_push(p, &raw, &[n], "non-finite, one slice");
        }
    }

    #[test]
    fn push_slice_is_push_for_short_recordings_and_mixed_calls() {
        let raw = activity(30, 2, 3);
        for n in [0usize, 1, 2, 3, 4, 29, 30, 31, 255, 256, 257, 900] {
            for rate in [30u16, 60, 90] {
                let p = CountsParams {
                    sample_rate_hz: rate,
                    epoch_s: 1,
                };
                let mut one = ActivityCounter::new(p).unwrap();
                let mut mixed = ActivityCounter::new(p).unwrap();
                let mut want: Vec<EpochCounts> =
                    raw[..n].iter().filter_map(|s| one.push(*s)).collect();
                let mut got = Vec::new();
                // push, push_slice, push, push_slice ...: the phase at 60 and 90 Hz and
                // the block in progress carry over both ways.
                for (i, chunk) in raw[..n].chunks(5).enumerate() {
                    if i % 2 == 0 {
                        got.extend(chunk.iter().filter_map(|s| mixed.push(*s)));
                    } else {
                        mixed.push_slice(chunk, |e| got.push(e));
                    }
                }
                assert_same_state(&one, &mixed, &std::format!("{n} samples, {rate} Hz"));
                want.extend(one.finish());
                got.extend(mixed.finish());
                assert_eq!(got, want, "{n} samples, {rate} Hz");
            }
        }
    }

    #[test]
    fn round_3_decimals_is_numpy_round() {
        assert_eq!(round_3_decimals(0.0005), 0.0); // 0.5 -> 0, ties to even
        assert_eq!(round_3_decimals(0.0015), 0.002);
        assert_eq!(round_3_decimals(-1.23449), -1.234);
        assert_eq!(round_3_decimals(2.0), 2.0);
    }
}

#[cfg(test)]
mod memory_docs {
    //! The byte counts written in this module's and `resample`'s docs.
    use core::mem::size_of;

    #[test]
    fn documented_sizes_hold() {
        assert_eq!(size_of::<super::super::resample::Pow2To30>(), 3168);
        assert_eq!(size_of::<super::super::resample::Rational30>(), 72);
        assert_eq!(size_of::<super::BandPass>(), 200);
        assert_eq!(size_of::<super::ActivityCounter>(), 3432);
    }
}
