//! Seeded random streams, reproducible bit for bit on every machine and release.
//!
//! [`SplitMix64`] (Steele, Lea & Flood, "Fast splittable pseudorandom number generators",
//! OOPSLA 2014) is the small generator; [`Xoshiro256`] is xoshiro256** (Blackman & Vigna,
//! "Scrambled linear pseudorandom number generators", ACM TOMS 47, 2021) seeded through
//! SplitMix64 as its authors recommend. Normal deviates come from the Box–Muller transform
//! (Box & Muller, Ann. Math. Stat. 29, 1958), two per pair of uniforms, the second kept for the
//! next call ([`Spare`]).
//!
//! Each stream is part of a data format somewhere (a randomised bed, a virtual experiment's
//! tracking noise): changing how a seed maps to numbers changes those results, so the
//! generators here never change.

/// A source of random 64-bit words, with the uniform deviates derived from them.
pub trait Stream {
    /// The next 64 random bits.
    fn next_u64(&mut self) -> u64;

    /// Uniform in [0, 1), with 53 random bits.
    #[inline]
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in the open interval (0, 1): 53 random bits, offset by half a unit.
    #[inline]
    fn uniform_open(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }
}

/// SplitMix64: one 64-bit word of state.
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl Stream for SplitMix64 {
    #[inline]
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

/// xoshiro256**: 256 bits of state, seeded by four SplitMix64 outputs.
#[derive(Debug, Clone)]
pub struct Xoshiro256 {
    s: [u64; 4],
}

impl Xoshiro256 {
    /// A generator whose whole stream is fixed by `seed`.
    pub fn new(seed: u64) -> Self {
        let mut seeder = SplitMix64(seed);
        Self {
            s: [0; 4].map(|_| seeder.next_u64()),
        }
    }
}

impl Stream for Xoshiro256 {
    #[inline]
    fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }
}

/// The Box–Muller transform: two independent standard normal deviates from a uniform `u1` in
/// (0, 1] (so its logarithm is finite) and a uniform `u2` in [0, 1).
#[inline]
pub fn box_muller(u1: f64, u2: f64) -> (f64, f64) {
    let r = (-2.0 * u1.ln()).sqrt();
    let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
    (r * c, r * s)
}

/// The second deviate of the last Box–Muller pair, handed out by the next call.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Spare(Option<f64>);

impl Spare {
    /// The kept deviate if there is one, else the first of a new pair from the uniforms `draw`
    /// gives (`u1` in (0, 1], `u2` in [0, 1)), keeping the second.
    #[inline]
    pub fn next(&mut self, draw: impl FnOnce() -> (f64, f64)) -> f64 {
        if let Some(z) = self.0.take() {
            return z;
        }
        let (u1, u2) = draw();
        let (a, b) = box_muller(u1, u2);
        self.0 = Some(b);
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference outputs of the published algorithms: SplitMix64 from seed 0 (Vigna's
    /// splitmix64.c), and xoshiro256** seeded by it.
    #[test]
    fn streams_match_the_reference_implementations() {
        let mut s = SplitMix64(0);
        assert_eq!(s.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(s.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        let mut x = Xoshiro256::new(0);
        let first = x.next_u64();
        // s = splitmix(0) outputs; result = rotl(s1 * 5, 7) * 9.
        let s1 = 0x6E78_9E6A_A1B9_65F4u64;
        assert_eq!(first, s1.wrapping_mul(5).rotate_left(7).wrapping_mul(9));
    }

    /// Uniforms stay in their intervals, and normal deviates have mean 0 and variance 1 (to
    /// 4 standard errors over 200,000 draws: 0.009 on the mean, 0.013 on the variance).
    #[test]
    fn deviates_have_their_moments() {
        let mut x = Xoshiro256::new(42);
        let mut spare = Spare::default();
        let n = 200_000;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..n {
            let u = x.uniform();
            assert!((0.0..1.0).contains(&u));
            let v = x.uniform_open();
            assert!(v > 0.0 && v < 1.0);
            let z = spare.next(|| (1.0 - x.uniform(), x.uniform()));
            sum += z;
            sum2 += z * z;
        }
        let mean = sum / n as f64;
        let var = sum2 / n as f64 - mean * mean;
        assert!(mean.abs() < 0.009, "{mean}");
        assert!((var - 1.0).abs() < 0.013, "{var}");
    }
}
