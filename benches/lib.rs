//! Shared helpers of the criterion benchmarks in this folder (run with
//! `cargo bench -p entrain-benches`).

use entrain_base::random::{SplitMix64, Stream};

/// Seeded inputs, so every run benchmarks the same ones: the shared SplitMix64 stream.
#[derive(Debug, Clone)]
pub struct SplitMix(pub SplitMix64);

impl SplitMix {
    /// The stream of `seed`.
    pub fn new(seed: u64) -> Self {
        Self(SplitMix64(seed))
    }

    /// A uniform number in [−1, 1).
    pub fn unit(&mut self) -> f64 {
        self.0.uniform() * 2.0 - 1.0
    }

    /// A vector with components uniform in [−scale, scale).
    pub fn vec(&mut self, scale: f64) -> entrain::contact::glam::DVec3 {
        entrain::contact::glam::DVec3::new(self.unit(), self.unit(), self.unit()) * scale
    }
}
