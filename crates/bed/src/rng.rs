//! A small seeded random generator, so a randomized bed is the same on every machine and release.
//!
//! xoshiro256** (Blackman & Vigna, "Scrambled linear pseudorandom number generators", ACM TOMS 47,
//! 2021) seeded through SplitMix64 (Steele, Lea & Flood, OOPSLA 2014), as its authors recommend;
//! normal deviates by the Box–Muller transform (Box & Muller, Ann. Math. Stat. 29, 1958). The
//! stream for a seed is part of the bed format: changing it changes every randomized bed. The
//! generator and the transform are `entrain-base`'s; this adds the draws a bed needs (truncated
//! normals, points in a disc).

use entrain_base::random::{Spare, Stream, Xoshiro256};

/// Seeded xoshiro256** generator with a cached second Box–Muller deviate.
#[derive(Debug, Clone)]
pub struct Rng {
    stream: Xoshiro256,
    spare: Spare,
}

impl Rng {
    /// A generator whose whole stream is fixed by `seed`.
    pub fn new(seed: u64) -> Self {
        Rng {
            stream: Xoshiro256::new(seed),
            spare: Spare::default(),
        }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.stream.next_u64()
    }

    /// Uniform in [0, 1), with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        self.stream.uniform()
    }

    /// Standard normal deviate (mean 0, standard deviation 1).
    pub fn normal(&mut self) -> f64 {
        let stream = &mut self.stream;
        // 1 − u is in (0, 1], so the logarithm is finite.
        self.spare
            .next(|| (1.0 - stream.uniform(), stream.uniform()))
    }

    /// Normal with `mean` and `std`, truncated to `[lo, hi]` (requires `lo <= mean <= hi`,
    /// `std >= 0`, all finite). `None` only if 10,000 proposals were all refused, which the
    /// proposal choice below makes practically impossible (acceptance is at least about 0.34).
    pub fn truncated_normal(&mut self, mean: f64, std: f64, lo: f64, hi: f64) -> Option<f64> {
        if std == 0.0 || lo == hi {
            return Some(mean.clamp(lo, hi));
        }
        for _ in 0..10_000 {
            if std < hi - lo {
                // Normal proposal: with the mean inside the interval, at least Φ(1) − ½ ≈ 0.34
                // of the mass is inside.
                let x = mean + std * self.normal();
                if (lo..=hi).contains(&x) {
                    return Some(x);
                }
            } else {
                // Uniform proposal, accepted with the normal density ratio (≥ e^−½ here).
                let x = lo + (hi - lo) * self.uniform();
                let a = (x - mean) / std;
                if self.uniform() < (-0.5 * a * a).exp() {
                    return Some(x);
                }
            }
        }
        None
    }

    /// A point uniform in the disc of radius `max` (as `(dx, dy)`).
    pub fn in_disc(&mut self, max: f64) -> (f64, f64) {
        let r = max * self.uniform().sqrt();
        let (s, c) = (std::f64::consts::TAU * self.uniform()).sin_cos();
        (r * c, r * s)
    }

    /// A 2-D normal displacement of standard deviation `std` per axis, truncated to the disc of
    /// radius `max`. `None` only after 10,000 refused proposals (acceptance ≥ 0.39).
    pub fn normal_in_disc(&mut self, std: f64, max: f64) -> Option<(f64, f64)> {
        if std == 0.0 || max == 0.0 {
            return Some((0.0, 0.0));
        }
        for _ in 0..10_000 {
            if std < max {
                let (x, y) = (std * self.normal(), std * self.normal());
                if x * x + y * y <= max * max {
                    return Some((x, y));
                }
            } else {
                let (x, y) = self.in_disc(max);
                if self.uniform() < (-0.5 * (x * x + y * y) / (std * std)).exp() {
                    return Some((x, y));
                }
            }
        }
        None
    }
}
