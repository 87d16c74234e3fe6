//! The one pseudo-random generator of the simulator: SplitMix64 (Steele, Lea & Flood
//! 2014, "Fast splittable pseudorandom number generators", OOPSLA; the constants of
//! Vigna's reference implementation, <https://prng.di.unimi.it/splitmix64.c>). It is a
//! pure function of its seed on every platform and in every build, so a population or
//! a sweep design drawn with a seed is the same everywhere, serial or parallel.

/// SplitMix64: 64-bit state, period 2^64.
#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// The generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1): the top 53 bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// Uniform in [0, bound) for bound >= 1, without modulo bias: words at or above the
    /// largest multiple of `bound` below 2^64 are drawn again.
    pub fn below(&mut self, bound: u64) -> u64 {
        let bound = bound.max(1);
        // 2^64 mod bound: that many words at the top would favour the low residues.
        let excess = (u64::MAX % bound + 1) % bound;
        loop {
            let x = self.next_u64();
            if x <= u64::MAX - excess {
                return x % bound;
            }
        }
    }

    /// Fisher-Yates (Durstenfeld) in place: for i from the end, swap with a uniform
    /// j <= i.
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = self.below(i as u64 + 1) as usize;
            v.swap(i, j);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first outputs for seed 1234567 of Vigna's splitmix64.c (the test vector
    /// its ports use; re-derived here from the C source with Python integers).
    #[test]
    fn matches_the_reference_sequence() {
        let mut r = SplitMix64::new(1234567);
        let want: [u64; 5] = [
            6457827717110365317,
            3203168211198807973,
            9817491932198370423,
            4593380528125082431,
            16408922859458223821,
        ];
        for w in want {
            assert_eq!(r.next_u64(), w);
        }
    }

    #[test]
    fn uniform_has_the_moments_of_a_uniform() {
        let mut r = SplitMix64::new(7);
        let n = 200_000;
        let x: Vec<f64> = (0..n).map(|_| r.next_f64()).collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        // Standard errors: 1/sqrt(12 n) = 6.5e-4 for the mean.
        assert!((mean - 0.5).abs() < 3e-3, "{mean}");
        assert!((var - 1.0 / 12.0).abs() < 2e-3, "{var}");
        assert!(x.iter().all(|v| (0.0..1.0).contains(v)));
        let mut counts = [0usize; 7];
        for _ in 0..70_000 {
            counts[r.below(7) as usize] += 1;
        }
        assert!(
            counts.iter().all(|&c| (9_500..10_500).contains(&c)),
            "{counts:?}"
        );
        // A bound just above 2^63 rejects almost half the words but stays below it.
        let b = (1u64 << 63) + 1;
        assert!((0..1000).all(|_| r.below(b) < b));
        assert!((0..100).all(|_| r.below(1) == 0));
    }

    #[test]
    fn shuffles_are_uniform() {
        // Each of the 6 orders of 3 items in ~1/6 of 60 000 shuffles (one sigma 0.9 %).
        let mut r = SplitMix64::new(5);
        let mut counts = std::collections::HashMap::new();
        for _ in 0..60_000 {
            let mut v = [0, 1, 2];
            r.shuffle(&mut v);
            *counts.entry(v).or_insert(0usize) += 1;
        }
        assert_eq!(counts.len(), 6);
        for (order, n) in counts {
            assert!((n as f64 / 10_000.0 - 1.0).abs() < 0.05, "{order:?}: {n}");
        }
    }
}
