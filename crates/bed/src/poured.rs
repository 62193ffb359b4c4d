//! Poured pieces as data: the grain sizes and the settling protocol of a bed piece that the DEM
//! makes by raining grains onto what is below and letting them settle.
//!
//! This crate does not run the DEM (the DEM depends on it, not the other way round): it reads,
//! checks and draws the sizes of a [`PourSpec`]; `entrain_dem::pour` pours it, and
//! `entrain_dem::pour::resolve` turns every `Poured` piece of a [`crate::BedSpec`] into the
//! `Spheres` piece of the settled grains before the bed is built. [`crate::BedSpec::build`] refuses
//! a piece that is still `Poured`, so no bed is ever built from grains nobody settled.

use serde::{Deserialize, Serialize};

use crate::error::{self, BedError, Result};
use crate::limits;
use crate::rng::Rng;

/// Most grains of one poured piece: a pour of n grains costs ~n × 10⁴ particle-steps (~0.5 µs
/// each on the project's 2-core machine), so 2 × 10⁴ grains is minutes, and more is taken for a
/// typo rather than waited for.
pub const MAX_POURED_GRAINS: u32 = 20_000;
/// Range of the friction coefficient of the pour (grain–grain and grain–wall): 0 (frictionless,
/// the densest random packings) to 10 (practically no sliding).
pub const POUR_FRICTION_RANGE: (f64, f64) = (0.0, 10.0);
/// Range of `rest_energy`, the mean kinetic energy per grain over m̄ g d̄ at which the pour is
/// frozen: below 10⁻¹² the creep of a frictional pile never gets there in double precision;
/// above 10⁻² grains still move by a good fraction of a diameter per free-fall time.
pub const REST_ENERGY_RANGE: (f64, f64) = (1e-12, 1e-2);
/// Range of `softness`, the overlap of a grain pressed by its own weight over its diameter,
/// which sets the contact stiffness k = m̄ g/(softness d̄): below 10⁻⁷ the time step makes a pour
/// of a few hundred grains take minutes; above 10⁻³ the grains at the bottom of a pile ten grains
/// deep overlap by ~1 % and the packing is measurably compressed.
pub const SOFTNESS_RANGE: (f64, f64) = (1e-7, 1e-3);
/// Longest simulated pour (s) that may be asked for.
pub const MAX_POUR_TIME_S: f64 = 100.0;
/// Most points of a sieve curve.
pub const MAX_SIEVE_POINTS: usize = 64;

/// A poured piece: `grains` grains with diameters drawn from `diameter` (seeded by `seed`),
/// released on a loose lattice between side walls at `x` and `y`, rained onto what lies below
/// (the fixed spheres of the pieces before this one and the bed's walls), settled with a linear
/// spring–dashpot law with Coulomb friction until the mean kinetic energy per grain is below
/// `rest_energy` × m̄ g d̄, then frozen. The side walls hold the grains only while they settle; they
/// are not walls of the bed. In RON it is the piece kind `Poured(..)` with these fields
/// ([`crate::PieceKind::Poured`], [`crate::PieceKind::pour`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PourSpec {
    /// Seed of the sizes, the release positions and velocities: the same seed gives the same bed,
    /// bit for bit, on any thread count.
    pub seed: u64,
    /// Grains poured, in [1, 20000] ([`MAX_POURED_GRAINS`]).
    pub grains: u32,
    /// Their size distribution.
    pub diameter: GrainSizes,
    /// The side walls in x during the pour (m): (low, high), high > low.
    pub x: (f64, f64),
    /// The side walls in y during the pour (m): (low, high), high > low.
    pub y: (f64, f64),
    /// Friction coefficient μ of every contact of the pour, in [0, 10]. Default 0.5 (the
    /// paper's Table 1).
    pub friction: f64,
    /// Freeze when the mean kinetic energy per grain (translation and spin) is below this times
    /// m̄ g d̄ (the mean grain's weight times its diameter), in [1e-12, 1e-2]. Default 1e-7.
    pub rest_energy: f64,
    /// Longest simulated time of the pour (s), in (0, 100]: a pour not at rest by then is an
    /// error. Default 5.
    pub max_time_s: f64,
    /// Overlap of a grain pressed by its own weight over its diameter: sets the contact
    /// stiffness k = m̄ g/(softness d̄); in [1e-7, 1e-3]. Default 1e-4 (the grains at the
    /// bottom of a pile ten deep then overlap by ~0.5 % of a diameter, and the step is ~20 µs for
    /// 8 mm grains).
    pub softness: f64,
}

/// The default friction of a pour (Table 1's μ).
pub const DEFAULT_POUR_FRICTION: f64 = 0.5;
/// The default rest level of a pour.
pub const DEFAULT_REST_ENERGY: f64 = 1e-7;
/// The default longest pour (s).
pub const DEFAULT_POUR_TIME_S: f64 = 5.0;
/// The default softness of a pour.
pub const DEFAULT_SOFTNESS: f64 = 1e-4;

/// The size distribution of poured grains (diameters in metres). Normal and log-normal are
/// truncated to `[min, max]` by rejection, as the perturbations of other pieces are.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum GrainSizes {
    /// Every grain the same diameter (monodisperse).
    Equal {
        /// Diameter (m), > 0.
        diameter: f64,
    },
    /// Uniform on `[min, max]` by number.
    Uniform {
        /// Smallest diameter (m), > 0.
        min: f64,
        /// Largest diameter (m), ≥ min.
        max: f64,
    },
    /// Normal by number with `mean` and `std` (m), truncated to `[min, max]`.
    Normal {
        /// Mean (m), in [min, max].
        mean: f64,
        /// Standard deviation (m), ≥ 0.
        std: f64,
        /// Smallest diameter (m), > 0.
        min: f64,
        /// Largest diameter (m), ≥ min.
        max: f64,
    },
    /// Log-normal by number: ln d normal with median `median` (m) and standard deviation
    /// `sigma` (the geometric standard deviation is e^sigma), truncated to `[min, max]`.
    LogNormal {
        /// Median (m), in [min, max].
        median: f64,
        /// Standard deviation of ln d, ≥ 0 (≤ 3).
        sigma: f64,
        /// Smallest diameter (m), > 0.
        min: f64,
        /// Largest diameter (m), ≥ min.
        max: f64,
    },
    /// A sieve curve: (diameter (m), fraction passing by mass) pairs, as a sieve analysis gives
    /// them — diameters strictly increasing, fractions non-decreasing from 0 at the first point
    /// to 1 at the last. Between two sieves the mass is spread uniformly in ln d (a straight line
    /// on the usual semi-log grading chart), so the number of grains per ln d there goes as d⁻³.
    Sieve {
        /// The curve, 2 to 64 points.
        curve: Vec<(f64, f64)>,
    },
}

impl GrainSizes {
    /// The smallest and largest diameter the distribution can give (m).
    pub fn range(&self) -> (f64, f64) {
        match self {
            GrainSizes::Equal { diameter } => (*diameter, *diameter),
            GrainSizes::Uniform { min, max }
            | GrainSizes::Normal { min, max, .. }
            | GrainSizes::LogNormal { min, max, .. } => (*min, *max),
            GrainSizes::Sieve { curve } => (
                curve.first().map_or(0.0, |p| p.0),
                curve.last().map_or(0.0, |p| p.0),
            ),
        }
    }

    /// The median diameter by number (m) as the distribution is written: `Equal`'s diameter,
    /// `Uniform`'s midpoint, `Normal`'s mean, `LogNormal`'s median (before truncation), and
    /// for a `Sieve` the diameter half the grains are finer than — not its D50, which is by
    /// mass and coarser (a sieve's fine segments hold many small grains for little mass).
    pub fn median(&self) -> f64 {
        match self {
            GrainSizes::Equal { diameter } => *diameter,
            GrainSizes::Uniform { min, max } => 0.5 * (min + max),
            GrainSizes::Normal { mean, .. } => *mean,
            GrainSizes::LogNormal { median, .. } => *median,
            GrainSizes::Sieve { curve } => {
                // A segment's mass share is uniform in ln d, so its grains per ln d go as d⁻³:
                // from a to x it holds share·(a⁻³ − x⁻³)/(3 ln(b/a)) grains (in units of
                // π/6-volumes), as `sample` weighs them.
                let count = |(a, pa): (f64, f64), (b, pb): (f64, f64), x: f64| {
                    let share = pb - pa;
                    if share <= 0.0 {
                        0.0
                    } else {
                        share * (a.powi(-3) - x.powi(-3)) / (3.0 * (b / a).ln())
                    }
                };
                let total: f64 = curve.windows(2).map(|w| count(w[0], w[1], w[1].0)).sum();
                let mut left = 0.5 * total;
                for w in curve.windows(2) {
                    let (a, b) = (w[0], w[1]);
                    let n = count(a, b, b.0);
                    if n >= left && n > 0.0 {
                        let share = b.1 - a.1;
                        let inv = a.0.powi(-3) - left * 3.0 * (b.0 / a.0).ln() / share;
                        return inv.powf(-1.0 / 3.0).clamp(a.0, b.0);
                    }
                    left -= n;
                }
                curve.last().map_or(0.0, |p| p.0)
            }
        }
    }

    /// Checks the fields; `field` is the path of the distribution (`pieces[0].kind.Poured.diameter`).
    pub fn validate(&self, field: &str) -> Result<()> {
        let f = |name: &str| format!("{field}.{name}");
        let min_max = |name: &str, min: f64, max: f64| -> Result<()> {
            limits::length(|| f(&format!("{name}.min")), min)?;
            limits::length(|| f(&format!("{name}.max")), max)?;
            if max < min {
                return Err(BedError::OutOfRange {
                    field: f(&format!("{name}.max")),
                    value: max,
                    valid: format!(">= min = {min:?} m"),
                });
            }
            Ok(())
        };
        let inside = |name: &str, what: &str, x: f64, min: f64, max: f64| -> Result<()> {
            if !(min..=max).contains(&x) {
                return Err(BedError::OutOfRange {
                    field: f(&format!("{name}.{what}")),
                    value: x,
                    valid: format!("in [min, max] = [{min:?}, {max:?}] m"),
                });
            }
            Ok(())
        };
        match self {
            GrainSizes::Equal { diameter } => {
                limits::length(|| f("Equal.diameter"), *diameter)?;
            }
            GrainSizes::Uniform { min, max } => min_max("Uniform", *min, *max)?,
            GrainSizes::Normal {
                mean,
                std,
                min,
                max,
            } => {
                min_max("Normal", *min, *max)?;
                limits::length_or_zero(|| f("Normal.std"), *std)?;
                inside("Normal", "mean", *mean, *min, *max)?;
            }
            GrainSizes::LogNormal {
                median,
                sigma,
                min,
                max,
            } => {
                min_max("LogNormal", *min, *max)?;
                if !(sigma.is_finite() && (0.0..=3.0).contains(sigma)) {
                    return Err(BedError::OutOfRange {
                        field: f("LogNormal.sigma"),
                        value: *sigma,
                        valid: "in [0, 3] (the standard deviation of ln d; e^3 = 20 is a geometric standard deviation far beyond natural gravels)".into(),
                    });
                }
                inside("LogNormal", "median", *median, *min, *max)?;
            }
            GrainSizes::Sieve { curve } => {
                let field = f("Sieve.curve");
                if !(2..=MAX_SIEVE_POINTS).contains(&curve.len()) {
                    return Err(BedError::Invalid {
                        field,
                        message: format!(
                            "has {} points: give 2 to {MAX_SIEVE_POINTS} (diameter, fraction passing) pairs",
                            curve.len()
                        ),
                    });
                }
                for (k, &(d, p)) in curve.iter().enumerate() {
                    limits::length(|| format!("{field}[{k}].0"), d)?;
                    if !(p.is_finite() && (0.0..=1.0).contains(&p)) {
                        return Err(BedError::OutOfRange {
                            field: format!("{field}[{k}].1"),
                            value: p,
                            valid: "a fraction passing in [0, 1]".into(),
                        });
                    }
                    if k > 0 {
                        let (d0, p0) = curve[k - 1];
                        if d <= d0 {
                            return Err(BedError::OutOfRange {
                                field: format!("{field}[{k}].0"),
                                value: d,
                                valid: format!(
                                    "> the diameter before it ({d0:?} m): sieve diameters strictly increase"
                                ),
                            });
                        }
                        if p < p0 {
                            return Err(BedError::OutOfRange {
                                field: format!("{field}[{k}].1"),
                                value: p,
                                valid: format!(
                                    ">= the fraction before it ({p0:?}): the fraction passing never decreases"
                                ),
                            });
                        }
                    }
                }
                let (first, last) = (curve[0].1, curve[curve.len() - 1].1);
                if first != 0.0 {
                    return Err(BedError::OutOfRange {
                        field: format!("{field}[0].1"),
                        value: first,
                        valid: "0: nothing passes the finest sieve (add a point below the finest grain)".into(),
                    });
                }
                if last != 1.0 {
                    return Err(BedError::OutOfRange {
                        field: format!("{field}[{}].1", curve.len() - 1),
                        value: last,
                        valid: "1: everything passes the coarsest sieve (add a point above the coarsest grain)".into(),
                    });
                }
            }
        }
        Ok(())
    }

    /// One diameter (m) drawn from `rng` (a validated distribution). The draws per grain are part
    /// of the format, as for perturbations: `Equal` draws nothing, `Uniform` one uniform, `Normal`
    /// and `LogNormal` normals until one falls in range, `Sieve` two uniforms (the segment by its
    /// share of the grains, then the diameter in it).
    pub fn sample(&self, rng: &mut Rng) -> f64 {
        match *self {
            GrainSizes::Equal { diameter } => diameter,
            GrainSizes::Uniform { min, max } => min + (max - min) * rng.uniform(),
            GrainSizes::Normal {
                mean,
                std,
                min,
                max,
            } => rng.truncated_normal(mean, std, min, max).unwrap_or(mean),
            GrainSizes::LogNormal {
                median,
                sigma,
                min,
                max,
            } => rng
                .truncated_normal(median.ln(), sigma, min.ln(), max.ln())
                .map_or(median, f64::exp)
                .clamp(min, max),
            GrainSizes::Sieve { ref curve } => {
                // Number of grains in each segment: its mass share over the mean grain volume
                // there, ∫ d⁻³ dln d / ∫ dln d (the constant π/6 cancels).
                let weight = |a: (f64, f64), b: (f64, f64)| {
                    let share = b.1 - a.1;
                    if share <= 0.0 {
                        return 0.0;
                    }
                    share * (a.0.powi(-3) - b.0.powi(-3)) / (3.0 * (b.0 / a.0).ln())
                };
                let total: f64 = curve.windows(2).map(|w| weight(w[0], w[1])).sum();
                let mut u = rng.uniform() * total;
                let mut seg = curve.len() - 2;
                for (k, w) in curve.windows(2).enumerate() {
                    let x = weight(w[0], w[1]);
                    if u < x {
                        seg = k;
                        break;
                    }
                    u -= x;
                }
                // A segment the loop ran past only by rounding must still hold grains.
                while seg > 0 && weight(curve[seg], curve[seg + 1]) == 0.0 {
                    seg -= 1;
                }
                let (a, b) = (curve[seg].0, curve[seg + 1].0);
                // Inverse of the number distribution ∝ d⁻³ in ln d on [a, b].
                let v = rng.uniform();
                let inv = a.powi(-3) - v * (a.powi(-3) - b.powi(-3));
                inv.powf(-1.0 / 3.0).clamp(a, b)
            }
        }
    }
}

impl PourSpec {
    /// Checks every field; `field` is the path of the piece kind (`pieces[0].kind.Poured`).
    pub fn validate(&self, field: &str) -> Result<()> {
        let f = |name: &str| format!("{field}.{name}");
        if !(1..=MAX_POURED_GRAINS).contains(&self.grains) {
            return Err(BedError::OutOfRange {
                field: f("grains"),
                value: f64::from(self.grains),
                valid: format!(
                    "an integer in [1, {MAX_POURED_GRAINS}] (MAX_POURED_GRAINS: a pour of n grains takes ~n × 10⁴ particle-steps)"
                ),
            });
        }
        self.diameter.validate(&f("diameter"))?;
        let (_, d_max) = self.diameter.range();
        for (name, (lo, hi)) in [("x", self.x), ("y", self.y)] {
            error::finite(|| f(&format!("{name}.0")), lo)?;
            error::finite(|| f(&format!("{name}.1")), hi)?;
            for (k, v) in [lo, hi].into_iter().enumerate() {
                if v.abs() > limits::MAX_COORDINATE {
                    return Err(BedError::OutOfRange {
                        field: f(&format!("{name}.{k}")),
                        value: v,
                        valid: "within ±1e6 m (MAX_COORDINATE)".into(),
                    });
                }
            }
            // At least one grain of the largest size must fit between the walls, with room to
            // jitter (the release lattice's spacing is 1.1 of the largest diameter).
            if hi - lo < 1.1 * d_max {
                return Err(BedError::OutOfRange {
                    field: f(&format!("{name}.1")),
                    value: hi,
                    valid: format!(
                        ">= {name}.0 + 1.1 × the largest diameter = {:?} m (the walls must hold at least one grain across)",
                        lo + 1.1 * d_max
                    ),
                });
            }
        }
        let (lo, hi) = POUR_FRICTION_RANGE;
        if !(self.friction.is_finite() && (lo..=hi).contains(&self.friction)) {
            return Err(BedError::OutOfRange {
                field: f("friction"),
                value: self.friction,
                valid: format!("in [{lo}, {hi}] (the Coulomb coefficient μ)"),
            });
        }
        let (lo, hi) = REST_ENERGY_RANGE;
        if !(self.rest_energy.is_finite() && (lo..=hi).contains(&self.rest_energy)) {
            return Err(BedError::OutOfRange {
                field: f("rest_energy"),
                value: self.rest_energy,
                valid: format!(
                    "in [{lo:e}, {hi:e}] (mean kinetic energy per grain over m̄ g d̄ at which the pour is frozen)"
                ),
            });
        }
        if !(self.max_time_s.is_finite()
            && self.max_time_s > 0.0
            && self.max_time_s <= MAX_POUR_TIME_S)
        {
            return Err(BedError::OutOfRange {
                field: f("max_time_s"),
                value: self.max_time_s,
                valid: format!("in (0, {MAX_POUR_TIME_S}] s"),
            });
        }
        let (lo, hi) = SOFTNESS_RANGE;
        if !(self.softness.is_finite() && (lo..=hi).contains(&self.softness)) {
            return Err(BedError::OutOfRange {
                field: f("softness"),
                value: self.softness,
                valid: format!(
                    "in [{lo:e}, {hi:e}] (a grain's overlap under its own weight over its diameter)"
                ),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn draw(sizes: &GrainSizes, n: usize) -> Vec<f64> {
        let mut rng = Rng::new(7);
        (0..n).map(|_| sizes.sample(&mut rng)).collect()
    }

    /// A sieve curve is by mass: the mass fraction of the drawn grains finer than each sieve is
    /// the curve's fraction passing there. The coarsest fifth of the mass is ~1 % of the grains,
    /// so 4 × 10⁵ grains are drawn for a noise of ~0.003 on the fractions.
    #[test]
    fn a_sieve_curve_gives_its_mass_fractions() {
        let curve = vec![(0.002, 0.0), (0.004, 0.3), (0.008, 0.8), (0.016, 1.0)];
        let sizes = GrainSizes::Sieve {
            curve: curve.clone(),
        };
        sizes.validate("d").unwrap();
        let d = draw(&sizes, 400_000);
        let mass: f64 = d.iter().map(|d| d.powi(3)).sum();
        for &(sieve, passing) in &curve[1..curve.len() - 1] {
            let finer: f64 = d.iter().filter(|&&x| x < sieve).map(|d| d.powi(3)).sum();
            assert!(
                (finer / mass - passing).abs() < 0.01,
                "{sieve}: {} against {passing}",
                finer / mass
            );
        }
        assert!(d.iter().all(|&x| (0.002..=0.016).contains(&x)));
    }

    /// A sieve's median by number, by hand on the curve above: per unit of π/6-volume the
    /// segments hold 0.3·(2⁻³ − 4⁻³)/(3 ln 2) = 0.01578, 0.5·(4⁻³ − 8⁻³)/(3 ln 2) = 0.00329 and
    /// 0.2·(8⁻³ − 16⁻³)/(3 ln 2) = 0.000164 grains (d in mm), so half of the 0.01923 falls in
    /// the first segment, where 2⁻³ − x⁻³ = 0.009616 · 3 ln 2 / 0.3, x = 2.578 mm — and the drawn
    /// grains' median is there (4 × 10⁵ draws: the median's noise is ~1e-3 relative, so 5e-3 is
    /// five of those, far below the 2-to-4 mm segment a wrong median would leave; the D50 by
    /// mass is 5.28 mm).
    #[test]
    fn a_sieve_median_is_by_number() {
        let sizes = GrainSizes::Sieve {
            curve: vec![(0.002, 0.0), (0.004, 0.3), (0.008, 0.8), (0.016, 1.0)],
        };
        let seg = |p: f64, a: f64, b: f64| p * (a.powi(-3) - b.powi(-3)) / (3.0 * 2f64.ln());
        let total = seg(0.3, 2.0, 4.0) + seg(0.5, 4.0, 8.0) + seg(0.2, 8.0, 16.0);
        let x_mm = (2f64.powi(-3) - 0.5 * total * 3.0 * 2f64.ln() / 0.3).powf(-1.0 / 3.0);
        assert!((x_mm - 2.578).abs() < 1e-3, "{x_mm}");
        assert!((sizes.median() / (x_mm * 1e-3) - 1.0).abs() < 1e-12);
        let mut d = draw(&sizes, 400_000);
        d.sort_by(f64::total_cmp);
        let drawn = d[d.len() / 2];
        assert!(
            (drawn / sizes.median() - 1.0).abs() < 5e-3,
            "{drawn} vs {}",
            sizes.median()
        );
        let eq = GrainSizes::Equal { diameter: 0.003 };
        assert_eq!(eq.median(), 0.003);
    }

    /// A log-normal's median is its `median`; a normal's mean its `mean`; every draw in range.
    #[test]
    fn normal_and_log_normal_draws_have_their_centre() {
        let ln = GrainSizes::LogNormal {
            median: 0.008,
            sigma: 0.3,
            min: 0.002,
            max: 0.032,
        };
        let mut d = draw(&ln, 20_001);
        d.sort_by(f64::total_cmp);
        assert!(
            (d[10_000] / 0.008 - 1.0).abs() < 0.02,
            "median {}",
            d[10_000]
        );
        let n = GrainSizes::Normal {
            mean: 0.008,
            std: 0.001,
            min: 0.006,
            max: 0.010,
        };
        let d = draw(&n, 20_000);
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        assert!((mean / 0.008 - 1.0).abs() < 0.005, "mean {mean}");
        assert!(d.iter().all(|&x| (0.006..=0.010).contains(&x)));
        assert_eq!(
            draw(&GrainSizes::Equal { diameter: 0.008 }, 3),
            vec![0.008; 3]
        );
    }

    /// Bad distributions are refused naming the field and the valid range.
    #[test]
    fn bad_distributions_name_the_field() {
        let bad = [
            (
                GrainSizes::Uniform {
                    min: 0.008,
                    max: 0.004,
                },
                "d.Uniform.max",
            ),
            (
                GrainSizes::Sieve {
                    curve: vec![(0.004, 0.0), (0.004, 1.0)],
                },
                "d.Sieve.curve[1].0",
            ),
            (
                GrainSizes::Sieve {
                    curve: vec![(0.004, 0.1), (0.008, 1.0)],
                },
                "d.Sieve.curve[0].1",
            ),
            (
                GrainSizes::Sieve {
                    curve: vec![(0.004, 0.0)],
                },
                "d.Sieve.curve",
            ),
            (
                GrainSizes::LogNormal {
                    median: 0.008,
                    sigma: -1.0,
                    min: 0.004,
                    max: 0.012,
                },
                "d.LogNormal.sigma",
            ),
            (GrainSizes::Equal { diameter: 0.0 }, "d.Equal.diameter"),
        ];
        for (sizes, field) in bad {
            let e = sizes.validate("d").unwrap_err().to_string();
            assert!(e.starts_with(field), "{e}");
        }
    }

    /// The RON spelling of a poured piece reads, writes back (defaults omitted) and reads again
    /// to the same spec; building it unresolved says what to do.
    #[test]
    fn a_poured_piece_reads_and_writes_as_ron() {
        let text = r#"(
            pieces: [(kind: Poured(seed: 3, grains: 200, x: (0.0, 0.08), y: (0.0, 0.08),
                diameter: Sieve(curve: [(0.004, 0.0), (0.008, 0.5), (0.012, 1.0)]), friction: 0.3))],
            walls: [HalfSpace(point: (0, 0, 0), normal: (0, 0, 1))],
        )"#;
        let spec = crate::BedSpec::from_ron(text, "poured.ron").unwrap();
        let p = spec.pieces[0].kind.pour().unwrap();
        assert_eq!((p.seed, p.grains, p.friction), (3, 200, 0.3));
        assert_eq!(p.softness, DEFAULT_SOFTNESS);
        let back = spec.to_ron().unwrap();
        assert!(!back.contains("softness"), "{back}");
        assert_eq!(crate::BedSpec::from_ron(&back, "back.ron").unwrap(), spec);
        let e = crate::from_ron(text, "poured.ron", std::path::Path::new(".")).unwrap_err();
        assert!(e.to_string().contains("poured.ron:2:"), "{e}");
        assert!(e.to_string().contains("entrain_dem::pour::resolve"), "{e}");
    }
}
