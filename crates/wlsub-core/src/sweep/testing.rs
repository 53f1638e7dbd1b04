//! A small deterministic generator of test data.

use crate::samples::SplitMix64;

/// Random test data from the crate's reproducible generator.
pub struct Rng(SplitMix64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng(SplitMix64::new(seed))
    }

    /// Uniform in `[-1, 1)`.
    pub fn signed(&mut self) -> f64 {
        2.0 * self.0.uniform() - 1.0
    }

    /// Uniform in `0..n`.
    pub fn below(&mut self, n: usize) -> usize {
        (self.0.next_u64() % n as u64) as usize
    }

    /// `n` points with coordinates in `[-10, 10)`.
    pub fn points<const D: usize>(&mut self, n: usize) -> Vec<[f64; D]> {
        (0..n)
            .map(|_| std::array::from_fn(|_| 10.0 * self.signed()))
            .collect()
    }
}

/// A thread pool with more threads than the machine may have, so splits really happen.
pub fn pool() -> rayon::ThreadPool {
    match rayon::ThreadPoolBuilder::new().num_threads(4).build() {
        Ok(p) => p,
        Err(e) => panic!("thread pool: {e}"),
    }
}
