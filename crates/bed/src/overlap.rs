//! Overlap checks: no two spheres of a bed, and no sphere and wall, may interpenetrate beyond
//! [`OVERLAP_TOLERANCE`]. The tolerance and the wall test sit here, below the builder, the pocket
//! search and the placement, which hold the grain to them too.

use glam::DVec3;

use crate::bed::{Bed, Wall, WallShape};
use crate::error::{BedError, Result};
use crate::grid::try_grid;
use crate::limits::MAX_OVERLAP_VISITS;

/// Two spheres (or a sphere and a wall) may interpenetrate by this fraction of the sum of radii
/// (resp. the radius) without being reported: touching spheres of a lattice computed in floating
/// point overlap by ~1e-16 relative, and 1e-9 leaves seven orders of magnitude of margin while
/// staying far below any overlap a contact law would notice (µm for 8 mm spheres would be 1e-4).
pub const OVERLAP_TOLERANCE: f64 = 1e-9;

/// Every pair of spheres (fixed and mobile) must not overlap by more than
/// [`OVERLAP_TOLERANCE`]; reports the worst pair and how many others there are.
pub(crate) fn check_overlaps(bed: &Bed) -> Result<()> {
    let (nf, n) = (bed.fixed.len(), bed.sphere_count());
    if n < 2 {
        return Ok(());
    }
    let centre = |i: usize| bed.sphere(i).0;
    let radius = |i: usize| bed.sphere(i).1;
    let rmax = bed.max_radius();
    let grid = try_grid(
        n,
        centre,
        2.0 * rmax,
        || "pieces".into(),
        "the neighbour grid of the overlap check (16 bytes a sphere)",
    )?;
    // The visits the check will make, bounded first from the cell counts (each query's reach,
    // rᵢ + rmax, is at most the cell edge, 2 rmax or more): spheres far smaller than the largest,
    // or clusters far apart, crowd the grid's cells (it has at most 2n + 64 of them).
    let mut visits: u128 = 0;
    grid.neighbourhoods(|points, around| visits += (points.len() * around) as u128);
    if visits > MAX_OVERLAP_VISITS {
        return Err(BedError::TooMany {
            field: "pieces".into(),
            what: "sphere visits for the overlap check (MAX_OVERLAP_VISITS: its grid, sized for the largest sphere and at most 2n + 64 cells over the whole bed, is crowded by spheres far smaller than the largest or by clusters far apart)",
            count: visits,
            max: MAX_OVERLAP_VISITS,
        });
    }
    let mut worst: Option<(usize, usize, f64, f64, f64)> = None;
    let mut pairs = 0usize;
    for i in 0..n {
        let (ci, ri) = (centre(i), radius(i));
        grid.query(ci, ri + rmax, |j| {
            if j <= i {
                return;
            }
            let sum = ri + radius(j);
            let d2 = ci.distance_squared(centre(j));
            if d2 < sum * sum {
                let dist = d2.sqrt();
                let overlap = sum - dist;
                if overlap > OVERLAP_TOLERANCE * sum {
                    pairs += 1;
                    if worst.is_none_or(|w| overlap > w.2) {
                        worst = Some((i, j, overlap, dist, sum));
                    }
                }
            }
        });
    }
    match worst {
        None => Ok(()),
        Some((i, j, overlap, distance, radii_sum)) => {
            let id = |k: usize| {
                if k < nf {
                    bed.sphere_id(false, k)
                } else {
                    bed.sphere_id(true, k - nf)
                }
            };
            Err(BedError::Overlap {
                a: id(i),
                b: id(j),
                overlap,
                distance,
                radii_sum,
                others: pairs - 1,
            })
        }
    }
}

/// How deep a sphere (centre `c`, radius `r`) penetrates `wall`, when by more than
/// [`OVERLAP_TOLERANCE`] × r; `None` when it is clear (or only touching).
pub(crate) fn wall_penetration(wall: &Wall, c: DVec3, r: f64) -> Option<f64> {
    let shape = wall.shape.as_shape();
    let aabb = shape.compute_aabb(&wall.pose);
    if c.cmplt(aabb.mins - DVec3::splat(r)).any() || c.cmpgt(aabb.maxs + DVec3::splat(r)).any() {
        return None;
    }
    let solid = !matches!(wall.shape, WallShape::TriMesh(_));
    let proj = shape.project_point(&wall.pose, c, solid);
    let dist = proj.point.distance(c);
    let depth = if proj.is_inside { r + dist } else { r - dist };
    (depth > OVERLAP_TOLERANCE * r).then_some(depth)
}

/// No sphere may penetrate a wall by more than [`OVERLAP_TOLERANCE`] of its radius.
pub(crate) fn check_walls(bed: &Bed) -> Result<()> {
    for (w, wall) in bed.walls.iter().enumerate() {
        for (mobile, spheres) in [(false, &bed.fixed), (true, &bed.mobile)] {
            for (k, (&c, &r)) in spheres.centres().iter().zip(spheres.radii()).enumerate() {
                if let Some(depth) = wall_penetration(wall, c, r) {
                    return Err(BedError::WallOverlap {
                        sphere: bed.sphere_id(mobile, k),
                        wall: w,
                        depth,
                    });
                }
            }
        }
    }
    Ok(())
}
