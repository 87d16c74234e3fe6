//! Stage 1 of the count algorithm: any supported raw rate -> 30 Hz, rounded to 3
//! decimals of g, exactly as ActiLife and `agcounts` 0.2.6 do it.
//!
//! Two resamplers, chosen by the raw rate:
//!
//! - [`Rational30`] for 30-100 Hz in steps of 10: zero-stuff by `L`, the first-order
//!   low-pass `y[k] = a L (u[k] + u[k-1]) - b y[k-1]` (skipped at 30, 60, 90 Hz), keep
//!   every `M`-th sample starting with the first.
//! - [`Pow2To30`] for 32, 64, 128, 256 Hz: zero-stuff to 256 Hz (times the factor) and
//!   a centred 255-tap FIR (numpy `convolve(.., "same")`), a one-pole low-pass started
//!   in its steady state, then linear interpolation onto the 30 Hz grid whose last
//!   sample agcounts sets to zero.
//!
//! Both are causal except the centred FIR, which is run with a delay of 127 samples
//! at 256 Hz (0.5 s); [`Pow2To30::finish`] flushes it with the zero padding numpy uses.
//! Every value is `f64`: see the module docs of [`super::counts`].

/// `round(x, 3)` as numpy computes it: `rint(x * 1000) / 1000`, ties to even.
/// Below 2^51 in magnitude, adding and subtracting 1.5 * 2^52 rounds to the nearest
/// integer with ties to even under IEEE 754 default rounding: the value `rint`
/// returns (a rounded zero may come out +0 instead of -0, which no later step can
/// tell apart), inline (libm's `rint` is an out-of-line call: 14 % of the run time).
#[inline(always)]
pub(crate) fn round_3_decimals(x: f64) -> f64 {
    const ROUNDER: f64 = 6_755_399_441_055_744.0;
    let y = x * 1000.0;
    let r = if y.abs() < 2_251_799_813_685_248.0 {
        (y + ROUNDER) - ROUNDER
    } else {
        libm::rint(y)
    };
    r / 1000.0
}

/// Zero-stuff/low-pass/decimate resampler for 30-100 Hz (multiples of 10).
/// Memory: 72 bytes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rational30 {
    /// `a L` with `a = pi / (pi + 2L)`.
    a_l: f64,
    /// `-b` with `b = (pi - 2L) / (pi + 2L)`.
    neg_b: f64,
    /// Previous zero-stuffed sample `u[k-1]` per axis.
    u_prev: [f64; 3],
    /// Previous low-pass output `y[k-1]` per axis.
    y_prev: [f64; 3],
    /// Up-sampling factor L.
    l: u8,
    /// Down-sampling factor M.
    m: u8,
    /// Whether the low-pass runs (not at 30, 60, 90 Hz).
    low_pass: bool,
    /// Index of the next zero-stuffed sample, modulo M.
    phase: u8,
}

impl Rational30 {
    /// `(L, M)` of ActiLife for a rate, `None` if the rate is not 30-100 Hz in tens.
    pub(crate) fn factors(sample_rate_hz: u16) -> Option<(u8, u8)> {
        Some(match sample_rate_hz {
            30 => (1, 1),
            40 => (3, 4),
            50 => (3, 5),
            60 => (1, 2),
            70 => (3, 7),
            80 => (3, 8),
            90 => (1, 3),
            100 => (3, 10),
            _ => return None,
        })
    }

    /// `None` for an unsupported rate.
    pub(crate) fn new(sample_rate_hz: u16) -> Option<Self> {
        let (l, m) = Self::factors(sample_rate_hz)?;
        let pi = core::f64::consts::PI;
        let two_l = 2.0 * l as f64;
        let a = pi / (pi + two_l);
        let b = (pi - two_l) / (pi + two_l);
        Some(Self {
            // agcounts multiplies the scalars first: (a * L) * (u[k] + u[k-1]).
            a_l: a * l as f64,
            neg_b: -b,
            u_prev: [0.0; 3],
            y_prev: [0.0; 3],
            l,
            m,
            low_pass: !matches!(sample_rate_hz, 30 | 60 | 90),
            phase: 0,
        })
    }

    /// `Some(M)` when this is a plain decimation by M (30, 60, 90 Hz: L = 1, no
    /// low-pass): the 30 Hz samples are the raw samples at phase 0, rounded.
    pub(crate) fn plain_decimation(&self) -> Option<u8> {
        (self.l == 1 && !self.low_pass).then_some(self.m)
    }

    /// Index of the next zero-stuffed sample, modulo M.
    pub(crate) fn phase(&self) -> u8 {
        self.phase
    }

    /// Sets the phase after samples were decimated outside [`Self::push`]
    /// (see [`Self::plain_decimation`]).
    pub(crate) fn set_phase(&mut self, phase: u8) {
        self.phase = phase % self.m;
    }

    /// One raw sample in g; at most one 30 Hz sample (rounded to 3 decimals) out.
    pub(crate) fn push(&mut self, x: [f64; 3]) -> Option<[f64; 3]> {
        let mut out = None;
        for j in 0..self.l {
            let u = if j == 0 { x } else { [0.0; 3] };
            let mut v = u;
            if self.low_pass {
                for i in 0..3 {
                    let w = self.a_l * (u[i] + self.u_prev[i]);
                    v[i] = w + self.neg_b * self.y_prev[i];
                    self.y_prev[i] = v[i];
                }
                self.u_prev = u;
            }
            if self.phase == 0 {
                out = Some(v.map(round_3_decimals));
            }
            self.phase = (self.phase + 1) % self.m;
        }
        out
    }
}

/// Centred low-pass FIR applied at 256 Hz after zero-stuffing 32/64/128 Hz data, copied
/// from agcounts 0.2.6 `pow2.upsample_to_256hz` (ActiGraph's constants, 6 decimals).
/// Symmetric, 255 taps, centre tap 0.125 at index 127.
pub(crate) const POW2_FIR: [f64; 255] = [
    -0.000001, -0.000002, -0.000004, -0.000005, -0.000006, -0.000006, -0.000004, 0.000000,
    0.000005, 0.000011, 0.000017, 0.000022, 0.000023, 0.000020, 0.000013, -0.000000, -0.000016,
    -0.000033, -0.000049, -0.000059, -0.000061, -0.000052, -0.000031, -0.000000, 0.000038,
    0.000077, 0.000111, 0.000132, 0.000133, 0.000112, 0.000066, -0.000000, -0.000078, -0.000156,
    -0.000222, -0.000260, -0.000259, -0.000214, -0.000125, 0.000000, 0.000145, 0.000288, 0.000404,
    0.000469, 0.000464, 0.000380, 0.000220, -0.000000, -0.000250, -0.000493, -0.000687, -0.000791,
    -0.000777, -0.000632, -0.000363, 0.000000, 0.000409, 0.000801, 0.001108, 0.001269, 0.001240,
    0.001003, 0.000574, -0.000000, -0.000639, -0.001246, -0.001715, -0.001956, -0.001903,
    -0.001534, -0.000873, 0.000000, 0.000966, 0.001875, 0.002574, 0.002926, 0.002839, 0.002280,
    0.001295, -0.000000, -0.001425, -0.002762, -0.003783, -0.004293, -0.004158, -0.003335,
    -0.001892, 0.000000, 0.002078, 0.004025, 0.005513, 0.006257, 0.006061, 0.004866, 0.002763,
    -0.000000, -0.003045, -0.005909, -0.008115, -0.009237, -0.008981, -0.007240, -0.004131,
    0.000000, 0.004606, 0.009005, 0.012468, 0.014325, 0.014075, 0.011483, 0.006641, -0.000000,
    -0.007655, -0.015271, -0.021640, -0.025543, -0.025900, -0.021926, -0.013250, 0.000000,
    0.017180, 0.037161, 0.058432, 0.079245, 0.097796, 0.112422, 0.121780, 0.125000, 0.121780,
    0.112422, 0.097796, 0.079245, 0.058432, 0.037161, 0.017180, 0.000000, -0.013250, -0.021926,
    -0.025900, -0.025543, -0.021640, -0.015271, -0.007655, -0.000000, 0.006641, 0.011483, 0.014075,
    0.014325, 0.012468, 0.009005, 0.004606, 0.000000, -0.004131, -0.007240, -0.008981, -0.009237,
    -0.008115, -0.005909, -0.003045, -0.000000, 0.002763, 0.004866, 0.006061, 0.006257, 0.005513,
    0.004025, 0.002078, 0.000000, -0.001892, -0.003335, -0.004158, -0.004293, -0.003783, -0.002762,
    -0.001425, -0.000000, 0.001295, 0.002280, 0.002839, 0.002926, 0.002574, 0.001875, 0.000966,
    0.000000, -0.000873, -0.001534, -0.001903, -0.001956, -0.001715, -0.001246, -0.000639,
    -0.000000, 0.000574, 0.001003, 0.001240, 0.001269, 0.001108, 0.000801, 0.000409, 0.000000,
    -0.000363, -0.000632, -0.000777, -0.000791, -0.000687, -0.000493, -0.000250, -0.000000,
    0.000220, 0.000380, 0.000464, 0.000469, 0.000404, 0.000288, 0.000145, 0.000000, -0.000125,
    -0.000214, -0.000259, -0.000260, -0.000222, -0.000156, -0.000078, -0.000000, 0.000066,
    0.000112, 0.000133, 0.000132, 0.000111, 0.000077, 0.000038, -0.000000, -0.000031, -0.000052,
    -0.000061, -0.000059, -0.000049, -0.000033, -0.000016, -0.000000, 0.000013, 0.000020, 0.000023,
    0.000022, 0.000017, 0.000011, 0.000005, 0.000000, -0.000004, -0.000006, -0.000006, -0.000005,
    -0.000004, -0.000002, -0.000001,
];

/// Half-length of [`POW2_FIR`]: numpy's "same" convolution centres it, so output `k`
/// needs the zero-stuffed input up to `k + 127`.
const FIR_HALF: u32 = 127;

/// Ring of the last raw samples the FIR needs: at 64 Hz (factor 4 up to 256 Hz)
/// `255 / 4 + 1 = 64`; 128 covers factor 2 (128 Hz) with room, factor 1 needs none.
const RING: usize = 128;

/// `1 - decay` of ActiGraph's one-pole low-pass at 256 Hz (agcounts `taso_lpf`).
const TASO_B: f64 = 0.307990357416655;

/// scipy `lfilter_zi([a], [1, -a])` for `a = 1 - TASO_B`, i.e. `a^2 / (1 - a)`, as
/// scipy 1.17.1 returns it (`repr`), so the steady-state start matches bit for bit.
const TASO_ZI: f64 = 1.5548452537444055;

/// 256 / 30 as a double, the 30 Hz grid step in 256 Hz samples.
const STEP_256_TO_30: f64 = 256.0 / 30.0;

/// Resampler for 32, 64, 128, 256 Hz -> 30 Hz (agcounts `pow2.resample_to_30hz`).
///
/// Memory: 3 168 bytes, nearly all of it the FIR's ring of 128 three-axis `f64` samples
/// (used at 32-128 Hz; at 256 Hz the FIR is skipped but the ring is still there).
#[derive(Clone, Debug)]
pub(crate) struct Pow2To30 {
    /// Raw samples times the factor (the zero-stuffed stream's non-zero values).
    ring: [[f64; 3]; RING],
    /// Previous 256 Hz low-passed sample, for the interpolation.
    prev_256: [f64; 3],
    /// One-pole low-pass state `z` per axis.
    taso_z: [f64; 3],
    /// The last interpolated 30 Hz sample, held back because agcounts replaces the
    /// very last one by zero.
    held: [f64; 3],
    /// Raw samples received.
    n_in: u32,
    /// Next FIR output index (256 Hz).
    next_k: u32,
    /// 256 Hz samples through the one-pole low-pass.
    n_256: u32,
    /// Next 30 Hz output index.
    next_j: u32,
    /// 30 Hz samples handed on (not counting `held`).
    emitted: u32,
    /// 256 / raw rate: 8, 4, 2 or 1.
    factor: u8,
    has_held: bool,
}

impl Pow2To30 {
    /// `None` unless the rate is 32, 64, 128 or 256 Hz.
    pub(crate) fn new(sample_rate_hz: u16) -> Option<Self> {
        let factor = match sample_rate_hz {
            32 => 8,
            64 => 4,
            128 => 2,
            256 => 1,
            _ => return None,
        };
        Some(Self {
            ring: [[0.0; 3]; RING],
            prev_256: [0.0; 3],
            taso_z: [0.0; 3],
            held: [0.0; 3],
            n_in: 0,
            next_k: 0,
            n_256: 0,
            next_j: 0,
            emitted: 0,
            factor,
            has_held: false,
        })
    }

    /// One raw sample in g; at most one 30 Hz sample (not yet rounded) out.
    pub(crate) fn push(&mut self, x: [f64; 3]) -> Option<[f64; 3]> {
        let mut out = None;
        if self.factor == 1 {
            self.n_in += 1;
            if let Some(y) = self.at_256(x) {
                out = Some(y);
            }
            return out;
        }
        let f = self.factor as f64;
        self.ring[self.n_in as usize % RING] = x.map(|v| v * f);
        self.n_in += 1;
        // Zero-stuffed length is now n_in * factor; output k is complete once
        // k + 127 < n_in * factor.
        let known = self.n_in * self.factor as u32;
        while self.next_k + FIR_HALF < known {
            let y = self.fir(self.next_k);
            self.next_k += 1;
            if let Some(s) = self.at_256(y) {
                out = Some(s);
            }
        }
        out
    }

    /// End of the recording: the FIR's tail (zero padding past the end, as numpy's
    /// "same" mode), then agcounts' last 30 Hz sample, which is always 0. Calls `sink`
    /// for each remaining 30 Hz sample (at most 17) and resets to the initial state.
    pub(crate) fn finish(&mut self, mut sink: impl FnMut([f64; 3])) {
        if self.factor > 1 {
            let m = self.n_in * self.factor as u32;
            while self.next_k < m {
                let y = self.fir(self.next_k);
                self.next_k += 1;
                if let Some(s) = self.at_256(y) {
                    sink(s);
                }
            }
        }
        // agcounts: out has floor(m * 30 / 256) rows; all but the last are
        // interpolated, the last stays 0.
        let m = self.n_256 as u64;
        let out_len = (m * 30 / 256) as u32;
        if out_len > 0 {
            if self.has_held && self.emitted + 1 < out_len {
                sink(self.held);
                self.emitted += 1;
            }
            while self.emitted < out_len {
                sink([0.0; 3]);
                self.emitted += 1;
            }
        }
        *self = Self::new(match self.factor {
            8 => 32,
            4 => 64,
            2 => 128,
            _ => 256,
        })
        .expect("the rate was valid");
    }

    /// FIR output `k` of the zero-stuffed stream: `sum_i u[k + 127 - i] h[i]`.
    fn fir(&self, k: u32) -> [f64; 3] {
        let fac = self.factor as u32;
        let len = self.n_in * fac;
        let top = k + FIR_HALF; // index of u multiplied by h[0]
        let mut acc = [0.0f64; 3];
        // The first tap i >= 0 whose u index top - i is a multiple of the factor and
        // inside the stream (u = 0 past the end and before the start).
        let mut i = (top % fac) as i64;
        if top >= len {
            // first multiple of fac below len, expressed as a tap index
            let last_q = (len - 1) / fac * fac;
            i = (top - last_q) as i64;
        }
        while i < 255 && (i as u32) <= top {
            let q = top - i as u32;
            let p = (q / fac) as usize;
            let u = &self.ring[p % RING];
            let h = POW2_FIR[i as usize];
            for a in 0..3 {
                acc[a] += u[a] * h;
            }
            i += fac as i64;
        }
        acc
    }

    /// One 256 Hz sample into the one-pole low-pass and the interpolation onto the
    /// 30 Hz grid. Returns the previously held 30 Hz sample when a new one is made.
    fn at_256(&mut self, s: [f64; 3]) -> Option<[f64; 3]> {
        let a = 1.0 - TASO_B;
        // agcounts scales the input by b / a (in that order) and filters with
        // y = a x + z, z' = a y (scipy lfilter, direct form II transposed).
        let x = s.map(|v| TASO_B * v / a);
        if self.n_256 == 0 {
            self.taso_z = x.map(|v| TASO_ZI * v);
        }
        let mut y = [0.0; 3];
        for i in 0..3 {
            y[i] = self.taso_z[i] + a * x[i];
            self.taso_z[i] = 0.0 * x[i] - (-a) * y[i];
        }
        let k = self.n_256;
        self.n_256 += 1;
        let prev = self.prev_256;
        self.prev_256 = y;
        // 30 Hz sample j sits at t = (256/30)(j+1) in 256 Hz samples and interpolates
        // between samples floor(t) - 1 and floor(t).
        let t = STEP_256_TO_30 * (self.next_j as f64 + 1.0);
        let idx1 = libm::floor(t) as u32;
        if idx1 != k {
            return None;
        }
        let mut v = [0.0; 3];
        for i in 0..3 {
            let d = y[i] - prev[i];
            let b_s = prev[i] - d * idx1 as f64;
            v[i] = t * d + b_s;
        }
        self.next_j += 1;
        let out = if self.has_held {
            self.emitted += 1;
            Some(self.held)
        } else {
            None
        };
        self.held = v;
        self.has_held = true;
        out
    }
}

#[cfg(test)]
mod rounding_tests {
    use super::round_3_decimals;

    /// The inline rounding equals libm's `rint` on values around the ties.
    #[test]
    fn inline_rounding_equals_rint() {
        let mut x = -3.0f64;
        while x < 3.0 {
            for v in [x, x + 0.0005, x - 0.0005, x + 1e-12] {
                let want = libm::rint(v * 1000.0) / 1000.0;
                assert_eq!(round_3_decimals(v), want, "{v}");
            }
            x += 0.000_731;
        }
        assert_eq!(round_3_decimals(2.5e-3), libm::rint(2.5) / 1000.0);
        assert_eq!(round_3_decimals(1e300), libm::rint(1e303) / 1000.0);
    }
}
