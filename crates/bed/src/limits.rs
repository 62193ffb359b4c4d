//! The bounds a bed must keep so that building it ends quickly or is refused at once: where
//! things may be, how sizes may compare, and how much work a search may do. Each is checked
//! before the work it guards, so a refused input errors in milliseconds, naming the field and the
//! valid range (`docs/bed.md`, "Limits").

use glam::DVec3;

use crate::error::{BedError, Result};

/// Largest absolute value of a coordinate (m): every position (sphere centres, before and after
/// layout and perturbation, a layer's origin, wall points, centres and vertices, region corners
/// and bases, the `Nearest` point) and every length (diameters, gaps, displacements, radii,
/// half extents) lies within ±10⁶ m. A bed is centimetres to metres across, so a value beyond is
/// a mistake (`x = 1e308` would pass every finiteness check and break the run later).
pub const MAX_COORDINATE: f64 = 1e6;

/// Largest ratio of the largest to the smallest sphere diameter a bed may hold (fixed and mobile,
/// nominal diameters and the ranges of diameter perturbations, before regions). The neighbour
/// grids are sized for the largest sphere, so each small sphere's search scans ~(ratio)² cells'
/// worth of neighbours on a layer: measured on a 10⁶-sphere layer plus one big sphere, the build
/// takes 0.36 s at ratio 1, 2.3 s at 10, 16 s at 30 and 190 s at 100. 100 still covers a boulder
/// on a gravel bed; beyond, it is a unit mistake (one piece in millimetres).
pub const MAX_DIAMETER_RATIO: f64 = 100.0;

/// The grain diameter of a placement must lie in `[MIN_GRAIN_RATIO, MAX_GRAIN_RATIO]` × the
/// largest fixed sphere diameter. Below 0.01 the grain falls through any pocket of spheres that
/// touch (it falls through an equilateral one below 2/√3 − 1 ≈ 0.155); above 100 its resting
/// angle is within 0.3° of vertical and the pocket search examines ~(ratio)⁴ triples a sphere. A
/// value outside is read as a unit mistake (`grain_diameter: 8` for 8 mm), and the message says so.
pub const MIN_GRAIN_RATIO: f64 = 0.01;

/// See [`MIN_GRAIN_RATIO`].
pub const MAX_GRAIN_RATIO: f64 = 100.0;

/// Largest number of sphere visits the overlap check may make, bounded before it runs from the
/// grid's cell counts (each sphere's query spans at most the 27 cells around its own). A layer
/// bounds ~10 a sphere (10⁷ for 10⁶ spheres, 2 × 10⁹ at [`crate::MAX_SPHERES`]). Measured on a
/// 10⁶-sphere layer with one sphere 10, 30 and 100 times larger: 1.0 × 10⁹ (1.8 s),
/// 8.9 × 10⁹ (12 s) and 8.9 × 10¹⁰ (190 s before this limit, now refused): ~1.4 ns a visit, so
/// the limit is ~15 s. A bed beyond it has spheres much smaller than the largest or clusters far
/// apart (the grid has at most 2n + 64 cells spread over the whole bed).
pub const MAX_OVERLAP_VISITS: u128 = 10_000_000_000;

/// Largest amount of work the pocket search may do, in sphere visits, bounded before it runs
/// from the grid's cell counts: listing the neighbours within a grain diameter, then for each
/// sphere every pair of its neighbours, each with the spheres its blocking check can visit.
/// Measured: a layer and an equal grain bound ~800 a sphere (8 × 10⁸ and 4 s for 10⁶ spheres,
/// 8 × 10⁹ and 39 s at [`crate::MAX_PLACED_SPHERES`]); a grain 5 times the spheres on a
/// 100 × 100 layer 6 × 10⁹ (7 s); an FCC stack of three 300 × 300 layers 5 × 10⁹ (10 s): 1–5 ns
/// a visit, so the limit is ~10–50 s. The bound grows as ~(1 + grain / sphere)⁵ and ~20 times
/// faster a sphere on stacks (three-dimensional neighbourhoods): a grain 10 times the spheres on
/// a 100 × 100 layer (2.2 × 10¹¹, 161 s before this limit) is refused.
pub const MAX_POCKET_VISITS: u128 = 10_000_000_000;

/// Most triangles (and vertices) a `TriMesh` wall may have: parry3d builds its own index over
/// them (~100 bytes a triangle) that cannot be reserved fallibly, and a wall of a bed (floor,
/// channel, obstacle) needs thousands, not millions.
pub const MAX_WALL_TRIANGLES: usize = 1_000_000;

/// The words of [`coordinate`].
const WITHIN_BOX: &str = "finite, each component within ±1e6 m (MAX_COORDINATE)";

/// A position must be finite and within ±[`MAX_COORDINATE`] in every component.
pub(crate) fn coordinate(field: impl FnOnce() -> String, v: DVec3) -> Result<DVec3> {
    // NaN compares false and ±∞ is beyond the bound: one comparison checks both.
    if v.abs().cmple(DVec3::splat(MAX_COORDINATE)).all() {
        Ok(v)
    } else {
        Err(BedError::BadVector {
            field: field(),
            value: v.to_array(),
            valid: WITHIN_BOX,
        })
    }
}

/// A length must be finite, > 0 and ≤ [`MAX_COORDINATE`].
pub(crate) fn length(field: impl FnOnce() -> String, x: f64) -> Result<f64> {
    bounded(
        field,
        x,
        x > 0.0,
        "finite, > 0 and <= 1e6 m (MAX_COORDINATE)",
    )
}

/// A length that may be zero (a gap, a displacement, a spread): finite, ≥ 0 and
/// ≤ [`MAX_COORDINATE`].
pub(crate) fn length_or_zero(field: impl FnOnce() -> String, x: f64) -> Result<f64> {
    bounded(
        field,
        x,
        x >= 0.0,
        "finite, >= 0 and <= 1e6 m (MAX_COORDINATE)",
    )
}

fn bounded(field: impl FnOnce() -> String, x: f64, sign: bool, valid: &str) -> Result<f64> {
    if x.is_finite() && sign && x <= MAX_COORDINATE {
        Ok(x)
    } else {
        Err(BedError::OutOfRange {
            field: field(),
            value: x,
            valid: valid.into(),
        })
    }
}

/// Why a length is off by a unit, when it is: the value read in millimetres or centimetres (it
/// was meant as metres) lands in `[lo, hi]`. Empty when no such reading fits.
pub(crate) fn unit_hint(value: f64, (lo, hi): (f64, f64)) -> String {
    for (unit, per_metre) in [("mm", 1e3), ("cm", 1e2), ("µm", 1e6)] {
        let metres = value / per_metre;
        if (lo..=hi).contains(&metres) {
            return format!(
                "; lengths are in metres: if {value:?} is in {unit}, write {metres:?} ({value:?} {unit})"
            );
        }
    }
    "; lengths are in metres".into()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The box and the lengths refuse what is outside and keep what is inside, ends included.
    #[test]
    fn the_bounds_refuse_what_is_outside() {
        let f = || "f".to_owned();
        assert!(coordinate(f, DVec3::new(1e6, -1e6, 0.0)).is_ok());
        for bad in [1.0000001e6, -2e6, f64::NAN, f64::INFINITY, 1e308] {
            assert!(coordinate(f, DVec3::new(0.0, 0.0, bad)).is_err(), "{bad}");
        }
        assert!(length(f, 1e6).is_ok() && length(f, 1e-300).is_ok());
        assert!(length(f, 0.0).is_err() && length(f, 2e6).is_err());
        assert!(length_or_zero(f, 0.0).is_ok() && length_or_zero(f, -1e-300).is_err());
        assert!(length_or_zero(f, f64::NAN).is_err());
    }

    /// A grain written in millimetres is told so; a value no unit explains is not.
    #[test]
    fn a_unit_mistake_is_named() {
        let range = (8e-5, 0.8);
        assert!(unit_hint(8.0, range).contains("if 8.0 is in mm, write 0.008"));
        assert!(unit_hint(80.0, range).contains("in mm, write 0.08"));
        assert_eq!(unit_hint(1e12, range), "; lengths are in metres");
    }
}
