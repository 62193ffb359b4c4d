//! Shared helpers of the criterion benchmarks in this folder (run with
//! `cargo bench -p entrain-benches`).

/// SplitMix64: a seeded generator with no dependency, so every run benchmarks the same inputs.
#[derive(Debug, Clone)]
pub struct SplitMix(pub u64);

impl SplitMix {
    /// A uniform number in [−1, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    /// A vector with components uniform in [−scale, scale).
    pub fn vec(&mut self, scale: f64) -> entrain::contact::glam::DVec3 {
        entrain::contact::glam::DVec3::new(self.unit(), self.unit(), self.unit()) * scale
    }
}
