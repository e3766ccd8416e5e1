//! Shared helpers: a seeded generator and random configurations.
#![allow(dead_code)]

use waiter_kinematics::Chain;

/// SplitMix64: a tiny deterministic generator for fixed-seed tests.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A configuration strictly inside the limits (a `shrink` fraction of
    /// each range off either end).
    pub fn configuration(&mut self, chain: &Chain, shrink: f64) -> Vec<f64> {
        chain
            .joints()
            .iter()
            .map(|j| {
                let (lo, hi) = (j.limits.lower, j.limits.upper);
                let (lo, hi) = if lo.is_finite() {
                    (lo, hi)
                } else {
                    (-3.0, 3.0)
                };
                let margin = shrink * (hi - lo);
                self.uniform(lo + margin, hi - margin)
            })
            .collect()
    }
}
