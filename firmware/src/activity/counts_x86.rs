//! Steps 1-6 of the count algorithm for 30, 60 and 90 Hz with AVX2 and FMA, used by
//! [`ActivityCounter::push_slice`] on x86-64 processors that have both (checked at run
//! time with `cpuid`, once). The same counts as [`ActivityCounter::push`], bit for bit
//! (tested in `counts.rs`, and against agcounts in `tests/`).
//!
//! The 30 Hz samples go through in chunks of [`CHUNK`], in three passes:
//!
//! 1. rounding to 3 decimals, four values per vector (the chunk's values in order, axes
//!    interleaved). `rint(1000 x)` is `(1000 x + 1.5 * 2^52) - 1.5 * 2^52`, and the
//!    division `k / 1000` of that integer is `q + (k - 1000 q) / 1000` with
//!    `q = k * 0.001` and both corrections as fused multiply-adds (Markstein): the
//!    correctly rounded quotient, the same double as the division, checked for every
//!    `|k| <= 2^26`, which is all this pass takes (`|1000 x| < 2^26`, 67 000 g);
//! 2. the band-pass, one 256-bit vector per sample (the three axes in lanes 0-2, lane 3
//!    is the next sample's first value, filtered along and never used), every operation
//!    of [`BandPass::filter`](super::counts) as one vector instruction in its order:
//!    `(z + x b) - y a`, multiplications and additions rounded apart (no fused
//!    multiply-add here); then gain, `|.|`, dead-band, saturation and floor. This pass
//!    is bound by the serial chain `y[n] -> a1 y[n] -> z0 -> y[n+1]`, one multiplication
//!    and two additions per sample (about 9 cycles), the rest runs in its shadow;
//! 3. the 10 Hz block and epoch sums in integer lanes, a block of three samples at a
//!    time.
//!
//! The values are the per-sample path's, bit for bit, also the filter state carried
//! over between calls (tested). Where the paths differ in how:
//!
//! - A value that is not finite, or out of the rounding pass' range, takes the
//!   per-value path: the axis' last finite value (looked up backwards in the slice,
//!   else the counter's from earlier calls), then [`round_3_decimals`], as
//!   [`ActivityCounter::push`] does.
//!
//! This is the one module of the crate with `unsafe` code: the calls of the
//! `#[target_feature]` functions (sound because `cpuid` said the processor has AVX2 and
//! FMA) and unaligned vector loads and stores, each inside its slice (checked).
#![allow(unsafe_code)]

use super::counts::{
    ActivityCounter, EpochCounts, BPF_A, BPF_B, BPF_ZI, COUNTS_GAIN, DEAD_BAND, SATURATION,
};
use super::resample::round_3_decimals;
use core::arch::x86_64::*;
use core::sync::atomic::{AtomicU8, Ordering};

/// 30 Hz samples per chunk. The chunk's staged values live on the stack:
/// `3 * CHUNK + 4` rounded inputs (`f64`) and `CHUNK` trimmed samples (4 x `u32`),
/// 10 KiB.
pub(super) const CHUNK: usize = 256;

/// `1.5 * 2^52`: adding and subtracting it rounds to an integer, ties to even.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// The rounding pass takes `|1000 x| < 2^26`; the FMA division is checked on all of it.
const FAST_LIMIT: f64 = 67_108_864.0;

/// 0: not checked yet, 1: no, 2: AVX2 and FMA.
static FAST: AtomicU8 = AtomicU8::new(0);

/// Whether the processor supports AVX2 and FMA, and the operating system saves the
/// 256-bit registers: `cpuid` leaf 1 (FMA, OSXSAVE, AVX), `xgetbv` (XMM and YMM state)
/// and leaf 7 (AVX2). Checked once.
pub(super) fn available() -> bool {
    match FAST.load(Ordering::Relaxed) {
        1 => false,
        2 => true,
        _ => {
            let yes = detect();
            FAST.store(if yes { 2 } else { 1 }, Ordering::Relaxed);
            yes
        }
    }
}

#[allow(unused_unsafe)] // `__cpuid*` are safe functions in newer Rust, unsafe in 1.85
fn detect() -> bool {
    // SAFETY: every x86-64 processor has `cpuid`.
    let max_leaf = unsafe { __cpuid(0) }.eax;
    if max_leaf < 7 {
        return false;
    }
    // SAFETY: as above.
    let ecx = unsafe { __cpuid(1) }.ecx;
    let (fma, osxsave, avx) = (ecx & 1 << 12 != 0, ecx & 1 << 27 != 0, ecx & 1 << 28 != 0);
    if !(fma && osxsave && avx) {
        return false;
    }
    // SAFETY: OSXSAVE is set: the OS enabled `xgetbv`.
    if unsafe { xcr0() } & 0b110 != 0b110 {
        return false;
    }
    // SAFETY: leaf 7 exists (checked above).
    let ebx = unsafe { __cpuid_count(7, 0) }.ebx;
    ebx & 1 << 5 != 0
}

#[target_feature(enable = "xsave")]
unsafe fn xcr0() -> u64 {
    _xgetbv(0)
}

/// Steps 1-6 for the raw samples `samples[first + g * m]`, `g` in `0..kept` (the 30 Hz
/// samples of a plain decimation by `m`; the samples between them only matter for the
/// last finite value). Completed epochs go to `sink`.
///
/// Panics unless [`available`], or if `first + (kept - 1) * m` is outside `samples`.
pub(super) fn push_decimated(
    counter: &mut ActivityCounter,
    samples: &[[f64; 3]],
    first: usize,
    m: usize,
    kept: usize,
    sink: &mut impl FnMut(EpochCounts),
) {
    if kept == 0 {
        return;
    }
    assert!(m >= 1 && first + (kept - 1) * m < samples.len());
    assert!(available());
    // SAFETY: the processor has AVX2 and FMA (asserted); the indices are inside
    // `samples` (asserted).
    unsafe { run(counter, samples, first, m, kept, sink) }
}

/// The value each axis holds at a sample (its own if finite, else the last finite one
/// before it), as [`ActivityCounter::push`] keeps it: looked up backwards in the slice,
/// down to the last sample looked up before (so a long run of NaN costs one pass),
/// else the counter's from earlier calls.
struct Held {
    /// The counter's last finite values before the slice.
    before: [f64; 3],
    /// Per axis, the last index looked up and the value held there.
    last: [Option<(usize, f64)>; 3],
}

impl Held {
    fn new(before: [f64; 3]) -> Self {
        Self {
            before,
            last: [None; 3],
        }
    }

    /// The value axis `a` holds at `samples[k]`; `k` must not be below an index already
    /// looked up for that axis.
    fn at(&mut self, samples: &[[f64; 3]], k: usize, a: usize) -> f64 {
        let (from, otherwise) = match self.last[a] {
            Some((j, v)) => (j + 1, v),
            None => (0, self.before[a]),
        };
        let v = samples[from.min(k + 1)..=k]
            .iter()
            .rev()
            .map(|s| s[a])
            .find(|v| v.is_finite())
            .unwrap_or(otherwise);
        self.last[a] = Some((k, v));
        v
    }
}

/// # Safety
///
/// The processor must support AVX2 and FMA, and `first + (kept - 1) * m` must be
/// inside `samples`.
#[target_feature(enable = "avx,avx2,fma")]
unsafe fn run(
    counter: &mut ActivityCounter,
    samples: &[[f64; 3]],
    first: usize,
    m: usize,
    kept: usize,
    sink: &mut impl FnMut(EpochCounts),
) {
    let mut held = Held::new(counter.last_finite);
    let mut z: [__m256d; 8] = core::array::from_fn(|n| {
        let z = &counter.band_pass.z;
        _mm256_set_pd(0.0, z[2][n], z[1][n], z[0][n])
    });
    let mut sums = Sums::load(counter);

    let mut x = [0.0f64; 3 * CHUNK + 4];
    let mut t = [_mm_setzero_si128(); CHUNK];
    let mut done = 0;
    while done < kept {
        let c = (kept - done).min(CHUNK);
        let k0 = first + done * m;
        if m == 1 {
            round_contiguous(samples, k0, c, &mut held, &mut x);
        } else {
            round_strided(samples, k0, m, c, &mut held, &mut x);
        }
        x[3 * c] = 0.0; // lane 3 of the chunk's last sample
        if !counter.band_pass.started {
            let x0 = _mm256_loadu_pd(x.as_ptr());
            for (zn, zi) in z.iter_mut().zip(BPF_ZI) {
                *zn = _mm256_mul_pd(_mm256_set1_pd(zi), x0);
            }
            counter.band_pass.started = true;
        }
        // The next chunk's raw samples, to be fetched from memory while this one filters.
        let ahead = samples.as_ptr().wrapping_add(k0 + c * m) as *const f64;
        band_pass(&mut z, &x[..3 * c + 4], &mut t[..c], ahead, 3 * m);
        sums.add(&t[..c], sink);
        done += c;
    }

    let mut lanes = [[0.0f64; 4]; 8];
    for (l, zn) in lanes.iter_mut().zip(z) {
        _mm256_storeu_pd(l.as_mut_ptr(), zn);
    }
    for ax in 0..3 {
        for n in 0..8 {
            counter.band_pass.z[ax][n] = lanes[n][ax];
        }
    }
    sums.store(counter);
}

/// Four values rounded to 3 decimals (see the module docs), valid where the value is in
/// the pass' range (finite, `|1000 x| < 2^26`), and `|1000 x|` (any NaN positive).
#[target_feature(enable = "avx,avx2,fma")]
#[inline]
unsafe fn round4(v: __m256d) -> (__m256d, __m256d) {
    let abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
    let rounder = _mm256_set1_pd(ROUNDER);
    let t = _mm256_mul_pd(v, _mm256_set1_pd(1000.0));
    let k = _mm256_sub_pd(_mm256_add_pd(t, rounder), rounder);
    let inv = _mm256_set1_pd(0.001);
    let q = _mm256_mul_pd(k, inv);
    let e = _mm256_fnmadd_pd(_mm256_set1_pd(1000.0), q, k); // k - 1000 q, exact
    (_mm256_fmadd_pd(e, inv, q), _mm256_and_pd(t, abs_mask))
}

/// Which lanes of `|1000 x|` (from [`round4`]) are out of the pass' range, as a
/// `movemask` (bit set: out; NaN is out).
#[target_feature(enable = "avx,avx2,fma")]
#[inline]
unsafe fn out_of_range(abs_t: __m256d) -> i32 {
    _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_NLT_UQ>(
        abs_t,
        _mm256_set1_pd(FAST_LIMIT),
    ))
}

/// Step 1 for the samples `k0..k0 + c` (`m = 1`): `x[3 i + a]` is sample `k0 + i`, axis
/// `a`, rounded. The vector loop has no call in it (a call would cost the vector
/// registers); the values it cannot take are redone after it, in order.
#[target_feature(enable = "avx,avx2,fma")]
#[inline]
unsafe fn round_contiguous(
    samples: &[[f64; 3]],
    k0: usize,
    c: usize,
    held: &mut Held,
    x: &mut [f64; 3 * CHUNK + 4],
) {
    let src = samples[k0..k0 + c].as_flattened();
    let n = src.len();
    // The largest `|1000 x|` of the chunk, as the high 32 bits of each lane's bit
    // pattern (for non-negative doubles the bit patterns are in the values' order, NaN
    // and infinity above all): 2 instructions per vector where a per-vector check takes 5.
    let mut largest = _mm256_setzero_si256();
    for v in 0..n / 4 {
        let (r, abs_t) = round4(_mm256_loadu_pd(src.as_ptr().add(4 * v)));
        _mm256_storeu_pd(x.as_mut_ptr().add(4 * v), r);
        largest = _mm256_max_epu32(largest, _mm256_castpd_si256(abs_t));
    }
    // 0x4190_0000 is the high half of 2^26, whose low half is 0.
    let high_halves = _mm256_and_si256(largest, _mm256_set1_epi64x(0x7fff_ffff_0000_0000));
    let all_in = _mm256_movemask_pd(_mm256_castsi256_pd(_mm256_cmpgt_epi64(
        high_halves,
        _mm256_set1_epi64x(0x418f_ffff_ffff_ffff),
    ))) == 0;
    let redo = |x: &mut [f64; 3 * CHUNK + 4], held: &mut Held, j: usize| {
        let (k, a) = (k0 + j / 3, j % 3);
        x[j] = round_3_decimals(held.at(samples, k, a));
    };
    if !all_in {
        for v in 0..n / 4 {
            let (_, abs_t) = round4(_mm256_loadu_pd(src.as_ptr().add(4 * v)));
            let out = out_of_range(abs_t);
            for l in 0..4 {
                if out & 1 << l != 0 {
                    redo(x, held, 4 * v + l);
                }
            }
        }
    }
    for j in n / 4 * 4..n {
        redo(x, held, j);
    }
}

/// Step 1 for the samples `k0, k0 + m, ..` (`c` of them), into `x` as
/// [`round_contiguous`] writes it.
#[target_feature(enable = "avx,avx2,fma")]
#[inline]
unsafe fn round_strided(
    samples: &[[f64; 3]],
    k0: usize,
    m: usize,
    c: usize,
    held: &mut Held,
    x: &mut [f64; 3 * CHUNK + 4],
) {
    let mut out = [0u8; CHUNK];
    let mut any = 0;
    for (i, o) in out[..c].iter_mut().enumerate() {
        let s = samples[k0 + i * m];
        let (r, abs_t) = round4(_mm256_set_pd(0.0, s[2], s[1], s[0]));
        // Lane 3 lands on the next sample's first value, which overwrites it.
        _mm256_storeu_pd(x.as_mut_ptr().add(3 * i), r);
        let bad = out_of_range(abs_t);
        *o = bad as u8;
        any |= bad;
    }
    if any != 0 {
        for (i, &o) in out[..c].iter().enumerate() {
            for a in 0..3 {
                if o & 1 << a != 0 {
                    x[3 * i + a] = round_3_decimals(held.at(samples, k0 + i * m, a));
                }
            }
        }
    }
}

/// Steps 2-4: the band-pass of the samples in `x` (laid out as [`round_contiguous`]
/// writes them, `3 t.len() + 1` values), in `BandPass::filter`'s order, trimmed into
/// `t`. Each step also prefetches the cache line at `ahead + i * stride` (any address: a prefetch
/// does not fault, and the pointer is never read).
#[target_feature(enable = "avx,avx2,fma")]
#[inline]
unsafe fn band_pass(
    z: &mut [__m256d; 8],
    x: &[f64],
    t: &mut [__m128i],
    ahead: *const f64,
    stride: usize,
) {
    // The last sample's lane 3 is `x[3 * t.len()]`.
    assert!(x.len() > 3 * t.len());
    // The constants as full vectors in memory, not known to the compiler as splats: it
    // then takes them as memory operands (one instruction each) instead of a broadcast
    // and the operation, which leaves the front end room for the serial chain
    // (measured: ~10 % of this pass).
    let coefficients: [[__m256d; 9]; 2] = core::hint::black_box([
        core::array::from_fn(|n| _mm256_set1_pd(BPF_B[n])),
        core::array::from_fn(|n| _mm256_set1_pd(BPF_A[n])), // a[0] = 1 unused
    ]);
    let trim_constants: [__m256d; 4] = core::hint::black_box([
        _mm256_set1_pd(COUNTS_GAIN),
        _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX)),
        _mm256_set1_pd(DEAD_BAND),
        _mm256_set1_pd(SATURATION),
    ]);
    let [b, a] = &coefficients;
    let [mut z0, mut z1, mut z2, mut z3, mut z4, mut z5, mut z6, mut z7] = *z;
    let mut p = x.as_ptr();
    let mut ahead = ahead;
    for to in t.iter_mut() {
        _mm_prefetch::<_MM_HINT_T0>(ahead as *const i8);
        ahead = ahead.wrapping_add(stride);
        let x = _mm256_loadu_pd(p);
        p = p.add(3);
        let yn = _mm256_add_pd(z0, _mm256_mul_pd(b[0], x));
        let step = |z: __m256d, n: usize| {
            _mm256_sub_pd(
                _mm256_add_pd(z, _mm256_mul_pd(x, b[n])),
                _mm256_mul_pd(yn, a[n]),
            )
        };
        z0 = step(z1, 1);
        z1 = step(z2, 2);
        z2 = step(z3, 3);
        z3 = step(z4, 4);
        z4 = step(z5, 5);
        z5 = step(z6, 6);
        z6 = step(z7, 7);
        z7 = _mm256_sub_pd(_mm256_mul_pd(b[8], x), _mm256_mul_pd(a[8], yn));
        *to = trim(yn, &trim_constants);
    }
    *z = [z0, z1, z2, z3, z4, z5, z6, z7];
}

/// Steps 3-4: gain, `|.|`, dead-band (a NaN counts 0, as in `trim`), saturation, floor;
/// `c` holds the gain, the mask of `|.|`, the dead-band and the saturation.
#[target_feature(enable = "avx,avx2,fma")]
#[inline]
unsafe fn trim(y: __m256d, c: &[__m256d; 4]) -> __m128i {
    let v = _mm256_and_pd(_mm256_mul_pd(y, c[0]), c[1]);
    let v = _mm256_andnot_pd(_mm256_cmp_pd::<_CMP_NGE_UQ>(v, c[2]), v);
    _mm256_cvttpd_epi32(_mm256_min_pd(v, c[3]))
}

/// Steps 5-6 state: the 10 Hz block and epoch sums in integer lanes (lane 3 unused).
struct Sums {
    block_sum: __m128i,
    epoch_sum: __m128i,
    block_len: u32,
    epoch_len: u32,
    epoch_index: u32,
    blocks_per_epoch: u32,
}

impl Sums {
    #[target_feature(enable = "avx,avx2,fma")]
    #[inline]
    unsafe fn load(c: &ActivityCounter) -> Self {
        let [b0, b1, b2] = c.block_sum.map(|v| v as i32);
        let [e0, e1, e2] = c.epoch_sum.map(|v| v as i32);
        Self {
            block_sum: _mm_set_epi32(0, b2, b1, b0),
            epoch_sum: _mm_set_epi32(0, e2, e1, e0),
            block_len: c.block_len as u32,
            epoch_len: c.epoch_len,
            epoch_index: c.epoch_index,
            blocks_per_epoch: c.params.blocks_per_epoch(),
        }
    }

    #[target_feature(enable = "avx,avx2,fma")]
    #[inline]
    unsafe fn store(&self, c: &mut ActivityCounter) {
        let (bs, es) = (lanes(self.block_sum), lanes(self.epoch_sum));
        c.block_sum = [bs[0], bs[1], bs[2]];
        c.epoch_sum = [es[0], es[1], es[2]];
        c.block_len = self.block_len as u8;
        c.epoch_len = self.epoch_len;
        c.epoch_index = self.epoch_index;
    }

    /// Steps 5-6 for the trimmed samples `t`: the blocks of 3, the epochs.
    #[target_feature(enable = "avx,avx2,fma")]
    #[inline]
    unsafe fn add(&mut self, t: &[__m128i], sink: &mut impl FnMut(EpochCounts)) {
        let mut rest = t;
        // Until the current block is complete, a sample at a time.
        while self.block_len != 0 {
            let Some((&t0, tail)) = rest.split_first() else {
                return;
            };
            self.block_sum = _mm_add_epi32(self.block_sum, t0);
            self.block_len += 1;
            if self.block_len == 3 {
                self.end_block(sink);
            }
            rest = tail;
        }
        // Whole blocks, up to the end of an epoch at a time (no call in the inner loop,
        // so the sums stay in registers).
        let mut blocks = rest.chunks_exact(3);
        loop {
            let take = ((self.blocks_per_epoch - self.epoch_len) as usize).min(blocks.len());
            if take == 0 {
                break;
            }
            let mut sum = self.epoch_sum;
            for b in blocks.by_ref().take(take) {
                sum = _mm_add_epi32(
                    sum,
                    mean_floor(_mm_add_epi32(_mm_add_epi32(b[0], b[1]), b[2])),
                );
            }
            self.epoch_sum = sum;
            self.epoch_len += take as u32 - 1;
            self.block_sum = _mm_setzero_si128();
            self.end_epoch_if_complete(sink);
        }
        for &t0 in blocks.remainder() {
            self.block_sum = _mm_add_epi32(self.block_sum, t0);
            self.block_len += 1;
        }
    }

    /// The block in `block_sum` is complete: its floor of the mean to the epoch sum.
    #[target_feature(enable = "avx,avx2,fma")]
    #[inline]
    unsafe fn end_block(&mut self, sink: &mut impl FnMut(EpochCounts)) {
        self.epoch_sum = _mm_add_epi32(self.epoch_sum, mean_floor(self.block_sum));
        self.block_sum = _mm_setzero_si128();
        self.end_epoch_if_complete(sink);
    }

    /// One more block is in `epoch_sum` (and `block_sum` is clear): counts it, and ends
    /// the epoch if that completes it.
    #[target_feature(enable = "avx,avx2,fma")]
    #[inline]
    unsafe fn end_epoch_if_complete(&mut self, sink: &mut impl FnMut(EpochCounts)) {
        self.block_len = 0;
        self.epoch_len += 1;
        if self.epoch_len == self.blocks_per_epoch {
            let counts = lanes(self.epoch_sum);
            sink(EpochCounts {
                index: self.epoch_index,
                counts: [counts[0], counts[1], counts[2]],
            });
            self.epoch_sum = _mm_setzero_si128();
            self.epoch_len = 0;
            self.epoch_index += 1;
        }
    }
}

/// Floor of the mean of a block of three trimmed samples from their sum `s`:
/// `(s * 43691) >> 17`, which is `s / 3` for `0 <= s <= 384` (3 x 128), checked.
#[target_feature(enable = "avx,avx2,fma")]
#[inline]
unsafe fn mean_floor(s: __m128i) -> __m128i {
    _mm_srli_epi32::<17>(_mm_mullo_epi32(s, _mm_set1_epi32(43_691)))
}

#[target_feature(enable = "avx,avx2,fma")]
#[inline]
unsafe fn lanes(v: __m128i) -> [u32; 4] {
    let mut out = [0u32; 4];
    _mm_storeu_si128(out.as_mut_ptr() as *mut __m128i, v);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec::Vec;

    /// The rounding pass against `round_3_decimals` (the division) for `k / 1000` and
    /// `k / 1000` +- a quarter of 0.001, with `k` every integer up to 2^26 in magnitude
    /// (every 61st in a debug build), and past the range.
    #[test]
    fn rounding_pass_is_the_division_on_its_whole_range() {
        if !available() {
            return;
        }
        let step = if cfg!(debug_assertions) { 61 } else { 1 };
        let mut values = Vec::with_capacity(4096);
        let check = |values: &mut Vec<f64>| {
            let n = values.len() / 3 * 3;
            let samples: Vec<[f64; 3]> = values[..n]
                .chunks_exact(3)
                .map(|c| [c[0], c[1], c[2]])
                .collect();
            let mut x = [0.0f64; 3 * CHUNK + 4];
            for (i, chunk) in samples.chunks(CHUNK).enumerate() {
                // SAFETY: the test returned above unless AVX2 and FMA are there.
                unsafe {
                    round_contiguous(chunk, 0, chunk.len(), &mut Held::new([0.0; 3]), &mut x)
                };
                for (j, v) in chunk.as_flattened().iter().enumerate() {
                    let want = round_3_decimals(*v);
                    assert!(
                        x[j].to_bits() == want.to_bits(),
                        "{v:e} (chunk {i}): {} != {want}",
                        x[j]
                    );
                }
            }
            values.clear();
        };
        let limit = 1i64 << 26;
        let mut k = -limit - 1000;
        while k <= limit + 1000 {
            let v = k as f64 / 1000.0;
            values.extend([v, v + 0.00025, v - 0.00025]);
            if values.len() >= 3 * CHUNK * 4 {
                check(&mut values);
            }
            k += step;
        }
        values.extend([1e300, -3.0e13, 2.0e-310, -0.0, 0.0005, 0.0015, -0.0025]);
        check(&mut values);
    }

    #[test]
    fn block_mean_by_multiplication_is_the_floor() {
        for s in 0u32..=384 {
            assert_eq!((s * 43_691) >> 17, s / 3, "{s}");
        }
    }
}
