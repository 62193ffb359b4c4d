//! Finding the pockets of a bed for one grain diameter: candidate triples from a neighbour
//! grid, the resting centre on each by trilateration, and the checks that make it a pocket
//! (inside the supports, blocked by no other sphere). Definitions are in [`crate::pocket`].

use glam::{DVec2, DVec3};

use crate::bed::Bed;
use crate::error::{self, BedError, Result, SphereId};
use crate::grid::{Grid, try_grid};
use crate::limits::{MAX_GRAIN_RATIO, MAX_POCKET_VISITS, MIN_GRAIN_RATIO, unit_hint};
use crate::overlap::OVERLAP_TOLERANCE;
use crate::pocket::{INSIDE_TOLERANCE, Orientation, Pocket, SAME_REST_TOLERANCE};

/// Removes later pockets whose resting centre coincides (within `tol`) with an earlier one.
/// The resting centres are binned in a [`Grid`] and only neighbouring cells are compared, so
/// this is linear in the number of pockets (an x-sorted sweep was quadratic on aligned layers,
/// where ~2·ny resting centres share each x).
fn dedupe(pockets: &mut Vec<Pocket>, tol: f64, field: &str) -> Result<()> {
    let n = pockets.len();
    if n < 2 {
        return Ok(());
    }
    let what = "the grid of resting centres that finds pockets listed twice";
    let grid = try_grid(n, |i| pockets[i].rest, tol, || field.into(), what)?;
    let mut drop = Vec::new();
    error::reserve_exact(&mut drop, n, || field.into(), what)?;
    drop.resize(n, false);
    for i in 0..n {
        let pi = pockets[i].rest;
        grid.query(pi, tol, |j| {
            if j > i && pi.distance(pockets[j].rest) <= tol {
                drop[j] = true;
            }
        });
    }
    let mut k = 0;
    pockets.retain(|_| {
        k += 1;
        !drop[k - 1]
    });
    Ok(())
}

/// Why a triple is not a pocket (counted for the `NoPocket` report).
enum Reject {
    FallsThrough,
    NotOnAllThree(usize),
    Blocked(usize, f64),
    Degenerate,
}

/// The upper solution of |P − bᵢ| = ρᵢ (closed-form trilateration in the frame of b₀, b₁, b₂).
fn trilaterate(b: [DVec3; 3], rho: [f64; 3]) -> std::result::Result<DVec3, Reject> {
    let e1 = b[1] - b[0];
    let d = e1.length();
    if d.is_nan() || d <= 0.0 {
        return Err(Reject::Degenerate);
    }
    let ex = e1 / d;
    let v2 = b[2] - b[0];
    let i = ex.dot(v2);
    let ey_raw = v2 - i * ex;
    let j = ey_raw.length();
    if j.is_nan() || j <= 1e-12 * d.max(v2.length()) {
        return Err(Reject::Degenerate);
    }
    let ey = ey_raw / j;
    let mut ez = ex.cross(ey);
    if ez.z < 0.0 {
        ez = -ez;
    }
    let x = (rho[0] * rho[0] - rho[1] * rho[1] + d * d) / (2.0 * d);
    // With ez flipped the in-plane frame is unchanged; only the out-of-plane sign is chosen.
    let y = (rho[0] * rho[0] - rho[2] * rho[2] + i * i + j * j) / (2.0 * j) - i * x / j;
    let z2 = rho[0] * rho[0] - x * x - y * y;
    if z2.is_nan() || z2 <= 0.0 {
        return Err(Reject::FallsThrough);
    }
    Ok(b[0] + x * ex + y * ey + z2.sqrt() * ez)
}

fn cross2(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Barycentric coordinates of `p` in the triangle `t` (seen from above); `None` if degenerate.
fn barycentric(t: [DVec2; 3], p: DVec2) -> Option<[f64; 3]> {
    let area = cross2(t[1] - t[0], t[2] - t[0]);
    let scale = (t[1] - t[0])
        .length_squared()
        .max((t[2] - t[0]).length_squared());
    if area.is_nan() || area.abs() <= 1e-12 * scale {
        return None;
    }
    let l0 = cross2(t[1] - p, t[2] - p) / area;
    let l1 = cross2(t[2] - p, t[0] - p) / area;
    Some([l0, l1, 1.0 - l0 - l1])
}

/// At most this many supports of one pocket are searched for its best triangle (O(n³)).
const MAX_SUPPORTS: usize = 24;

/// Whether `p` is inside the convex hull of `pts` by more than [`INSIDE_TOLERANCE`] × each hull
/// edge's length (the same margin as a barycentric coordinate, for an edge of the hull).
fn strictly_inside_hull(pts: &[DVec2], p: DVec2) -> bool {
    // Andrew's monotone chain, counter-clockwise, collinear points dropped.
    let mut sorted: Vec<DVec2> = pts.to_vec();
    sorted.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    if sorted.len() < 3 {
        return false;
    }
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * sorted.len());
    for pass in 0..2 {
        let floor = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 {
            Box::new(sorted.iter())
        } else {
            Box::new(sorted.iter().rev())
        };
        for &q in iter {
            while hull.len() >= floor + 2
                && cross2(
                    hull[hull.len() - 1] - hull[hull.len() - 2],
                    q - hull[hull.len() - 2],
                ) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    if hull.len() < 3 {
        return false;
    }
    (0..hull.len()).all(|e| {
        let (a, b) = (hull[e], hull[(e + 1) % hull.len()]);
        let len = (b - a).length();
        // cross / len is p's distance inside the edge line.
        cross2(b - a, p - a) > INSIDE_TOLERANCE * len * len
    })
}

/// Among the triples of `ids` (ascending, centres `pts` seen from above) whose triangle holds
/// `p` (every barycentric coordinate ≥ −[`INSIDE_TOLERANCE`]), the best conditioned: largest
/// 4√3 × area / (sum of squared edges) (1 for equilateral), ties (within 1e-12) to the first in
/// index order. `None` if no triangle holds `p`.
fn best_triple(ids: &[usize], pts: &[DVec2], p: DVec2) -> Option<[usize; 3]> {
    let n = ids.len();
    let mut best: Option<(f64, [usize; 3])> = None;
    for a in 0..n {
        for b in a + 1..n {
            for c in b + 1..n {
                let t = [pts[a], pts[b], pts[c]];
                let Some(l) = barycentric(t, p) else { continue };
                if l.iter().any(|&x| x.is_nan() || x < -INSIDE_TOLERANCE) {
                    continue;
                }
                let area = cross2(t[1] - t[0], t[2] - t[0]).abs() * 0.5;
                let edges = (t[1] - t[0]).length_squared()
                    + (t[2] - t[1]).length_squared()
                    + (t[0] - t[2]).length_squared();
                let q = 4.0 * 3f64.sqrt() * area / edges;
                if best.is_none_or(|(bq, _)| q > bq + 1e-12) {
                    best = Some((q, [ids[a], ids[b], ids[c]]));
                }
            }
        }
    }
    best.map(|(_, s)| s)
}

/// All spheres of a bed (fixed first, then mobile) in one grid, for one grain diameter.
struct Surface<'a> {
    bed: &'a Bed,
    nf: usize,
    grid: Grid,
    rmax: f64,
    r1: f64,
}

impl<'a> Surface<'a> {
    /// The grid of every sphere for a grain of diameter `grain_diameter` (the field `field`).
    fn new(bed: &'a Bed, grain_diameter: f64, field: &str) -> Result<Surface<'a>> {
        let rmax = bed.max_radius();
        let grid = try_grid(
            bed.sphere_count(),
            |i| bed.sphere(i).0,
            2.0 * rmax + grain_diameter,
            || field.into(),
            "the neighbour grid of the pocket search (16 bytes a sphere)",
        )?;
        Ok(Surface {
            bed,
            nf: bed.fixed.len(),
            grid,
            rmax,
            r1: 0.5 * grain_diameter,
        })
    }

    fn centre(&self, i: usize) -> DVec3 {
        self.bed.sphere(i).0
    }

    /// Refuses a search that would visit more than [`MAX_POCKET_VISITS`] spheres, bounded from
    /// the grid's cell counts before the work is done: without the neighbour lists (`offsets`
    /// `None`), the visits that list them; with them, those plus, for every pair of a sphere's
    /// neighbours, the spheres its blocking check can visit. Both reaches, rᵢ + rmax + D and
    /// (the resting centre being within r₁ + rᵢ of the sphere) 2 (r₁ + rmax), are at most the
    /// cell edge 2 rmax + D, so each query spans at most the 27 cells around the sphere's.
    fn check_work(&self, field: &str, offsets: Option<&[usize]>) -> Result<()> {
        let mut visits: u128 = 0;
        self.grid.neighbourhoods(|points, around| {
            for &i in points.iter().filter(|&&i| (i as usize) < self.nf) {
                let i = i as usize;
                visits += around as u128;
                if let Some(o) = offsets {
                    let k = (o[i + 1] - o[i]) as u128;
                    visits += k * k.saturating_sub(1) / 2 * (1 + around as u128);
                }
            }
        });
        if visits <= MAX_POCKET_VISITS {
            return Ok(());
        }
        Err(BedError::TooMany {
            field: field.into(),
            what: if offsets.is_none() {
                "sphere visits to list the neighbours of the pocket search (MAX_POCKET_VISITS: the grain is large for the bed's spheres, or the bed large for the grain)"
            } else {
                "sphere visits for the pocket search to examine the triples of neighbours (MAX_POCKET_VISITS: the grain is large for the bed's spheres, or the bed large for the grain)"
            },
            count: visits,
            max: MAX_POCKET_VISITS,
        })
    }

    fn radius(&self, i: usize) -> f64 {
        self.bed.sphere(i).1
    }

    /// Fixed neighbours j > i closer than rᵢ + rⱼ + D, ascending (CSR). Their number grows
    /// with the grain (≈ 1.8 (D/d + 1)² a sphere of a layer), so the list grows fallibly.
    fn neighbours(&self, field: &str) -> Result<(Vec<usize>, Vec<u32>)> {
        let what = "the neighbour lists of the pocket search";
        let d = 2.0 * self.r1;
        let mut offsets = Vec::new();
        error::reserve_exact(&mut offsets, self.nf + 1, || field.into(), what)?;
        let mut adj: Vec<u32> = Vec::new();
        offsets.push(0);
        for i in 0..self.nf {
            let (ci, ri) = (self.centre(i), self.radius(i));
            let from = adj.len();
            let mut full = false;
            self.grid.query(ci, ri + self.rmax + d, |j| {
                if j > i && j < self.nf {
                    let reach = ri + self.radius(j) + d;
                    if ci.distance_squared(self.centre(j)) < reach * reach {
                        // Reserve ahead, and stop adding once a reservation has failed.
                        full = full || (adj.len() == adj.capacity() && adj.try_reserve(1).is_err());
                        if !full {
                            adj.push(j as u32);
                        }
                    }
                }
            });
            if full {
                return Err(error::out_of_memory(
                    field.into(),
                    what,
                    2 * adj.capacity() as u128,
                    size_of::<u32>(),
                ));
            }
            adj[from..].sort_unstable();
            offsets.push(adj.len());
        }
        Ok((offsets, adj))
    }

    /// The resting centre on three fixed spheres and the pocket's representative supports, or
    /// why there is none.
    ///
    /// When the grain at rest also touches other fixed spheres below its centre (within
    /// [`OVERLAP_TOLERANCE`], e.g. four co-circular spheres of a square bed, on whose shared
    /// diagonal it rests with a barycentric coordinate 0 in every triple), it rests on all of
    /// them: it is accepted when its centre projects strictly inside their convex hull, and the
    /// supports reported are the best-conditioned triangle among them (see [`best_triple`]).
    fn rest(&self, s: [usize; 3]) -> std::result::Result<(DVec3, [usize; 3]), Reject> {
        let b = s.map(|i| self.centre(i));
        let rho = s.map(|i| self.r1 + self.radius(i));
        let p = trilaterate(b, rho)?;
        let lambda =
            barycentric(b.map(|c| c.truncate()), p.truncate()).ok_or(Reject::Degenerate)?;
        let (m, &lmin) = lambda
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .unwrap_or((0, &0.0));
        // Clearly outside the triangle: no other support can help (the grain leans out).
        if lmin.is_nan() || lmin < -INSIDE_TOLERANCE {
            return Err(Reject::NotOnAllThree(s[m]));
        }
        let mut worst: Option<(usize, f64)> = None;
        let mut also: Vec<usize> = Vec::new();
        self.grid.query(p, self.r1 + self.rmax, |q| {
            if q < self.nf && s.contains(&q) {
                return;
            }
            let c = self.centre(q);
            let sum = self.r1 + self.radius(q);
            let d2 = p.distance_squared(c);
            let reach = sum * (1.0 + OVERLAP_TOLERANCE);
            if d2 < reach * reach {
                let overlap = sum - d2.sqrt();
                if overlap > OVERLAP_TOLERANCE * sum {
                    if worst.is_none_or(|w| overlap > w.1) {
                        worst = Some((q, overlap));
                    }
                } else if q < self.nf && c.z < p.z {
                    // Tangent within the tolerance, below the centre: another support.
                    also.push(q);
                }
            }
        });
        if let Some((q, overlap)) = worst {
            return Err(Reject::Blocked(q, overlap));
        }
        if also.is_empty() {
            return if lmin > INSIDE_TOLERANCE {
                Ok((p, s))
            } else {
                Err(Reject::NotOnAllThree(s[m]))
            };
        }
        also.extend_from_slice(&s);
        also.sort_unstable();
        also.dedup();
        if also.len() > MAX_SUPPORTS {
            // Contrived (dozens of spheres co-spherical to 1e-9): keep the first that found it.
            also.clear();
            also.extend_from_slice(&s);
        }
        let pts: Vec<DVec2> = also.iter().map(|&q| self.centre(q).truncate()).collect();
        if !strictly_inside_hull(&pts, p.truncate()) {
            return Err(Reject::NotOnAllThree(s[m]));
        }
        Ok((p, best_triple(&also, &pts, p.truncate()).unwrap_or(s)))
    }

    fn id(&self, q: usize) -> SphereId {
        if q < self.nf {
            self.bed.sphere_id(false, q)
        } else {
            self.bed.sphere_id(true, q - self.nf)
        }
    }

    fn orientation(&self, s: [usize; 3]) -> Orientation {
        let (sin, cos) = self.bed.frame_angle(s[0]).sin_cos();
        let c = s.map(|i| self.centre(i));
        let centroid = (c[0] + c[1] + c[2]) / 3.0;
        let y = c.map(|p| {
            let r = p - centroid;
            -sin * r.x + cos * r.y
        });
        let (lo, hi) = (y[0].min(y[1]).min(y[2]), y[0].max(y[1]).max(y[2]));
        if hi + lo > 0.0 {
            Orientation::PlusY
        } else {
            Orientation::MinusY
        }
    }
}

impl Bed {
    /// The grain must be within [`MIN_GRAIN_RATIO`, `MAX_GRAIN_RATIO`] × the largest fixed
    /// sphere diameter (the bed has fixed spheres): outside, it is a unit mistake, and a large
    /// grain makes the pocket search examine ~(ratio)⁴ triples a sphere.
    fn check_grain_ratio(&self, grain_diameter: f64, field: &str) -> Result<()> {
        let largest = 2.0 * self.fixed.radii().iter().fold(0.0f64, |a, &b| a.max(b));
        let (lo, hi) = (MIN_GRAIN_RATIO * largest, MAX_GRAIN_RATIO * largest);
        if (lo..=hi).contains(&grain_diameter) {
            return Ok(());
        }
        let hint = if grain_diameter > hi {
            unit_hint(grain_diameter, (lo, hi))
        } else if (lo..=hi).contains(&(grain_diameter * 1e3)) {
            format!(
                "; lengths are in metres: is the bed, whose largest fixed sphere is {largest:?} m across, written in millimetres?"
            )
        } else {
            "; lengths are in metres".into()
        };
        Err(BedError::OutOfRange {
            field: field.into(),
            value: grain_diameter,
            valid: format!(
                "within [{MIN_GRAIN_RATIO}, {MAX_GRAIN_RATIO}] × the largest fixed sphere diameter of the bed ({largest:?} m), i.e. [{lo:?}, {hi:?}] m (MIN_GRAIN_RATIO, MAX_GRAIN_RATIO){hint}"
            ),
        })
    }

    /// Every pocket of the bed for a grain of diameter `grain_diameter` (m), ordered by their
    /// support indices. Errors: a bad diameter, no fixed sphere, or no pocket at all (with a
    /// count of why the candidate triples failed).
    pub fn pockets(&self, grain_diameter: f64) -> Result<Vec<Pocket>> {
        self.pockets_named(grain_diameter, "grain_diameter")
    }

    /// [`Bed::pockets`], naming the grain diameter `field` in errors (`placement.grain_diameter`
    /// when a placement asks).
    pub(crate) fn pockets_named(&self, grain_diameter: f64, field: &str) -> Result<Vec<Pocket>> {
        error::positive(|| field.into(), grain_diameter)?;
        if self.fixed.is_empty() {
            return Err(BedError::Empty);
        }
        self.check_grain_ratio(grain_diameter, field)?;
        let surface = Surface::new(self, grain_diameter, field)?;
        surface.check_work(field, None)?;
        let (offsets, adj) = surface.neighbours(field)?;
        surface.check_work(field, Some(&offsets))?;
        let nbrs = |i: usize| &adj[offsets[i]..offsets[i + 1]];
        let mut pockets = Vec::new();
        let (mut candidates, mut falls, mut off, mut blocked) = (0, 0, 0, 0);
        for i in 0..self.fixed.len() {
            let ni = nbrs(i);
            for (a, &j) in ni.iter().enumerate() {
                let nj = nbrs(j as usize);
                for &k in &ni[a + 1..] {
                    if nj.binary_search(&k).is_err() {
                        continue;
                    }
                    candidates += 1;
                    let s = [i, j as usize, k as usize];
                    match surface.rest(s) {
                        Ok((rest, s)) => error::push(
                            &mut pockets,
                            Pocket {
                                supports: s,
                                centres: s.map(|q| surface.centre(q)),
                                radii: s.map(|q| surface.radius(q)),
                                rest,
                                orientation: surface.orientation(s),
                            },
                            || field.into(),
                            "the pockets of the bed (152 bytes each, ~2 a sphere of a layer)",
                        )?,
                        Err(Reject::FallsThrough) => falls += 1,
                        Err(Reject::NotOnAllThree(_)) | Err(Reject::Degenerate) => off += 1,
                        Err(Reject::Blocked(..)) => blocked += 1,
                    }
                }
            }
        }
        dedupe(&mut pockets, SAME_REST_TOLERANCE * grain_diameter, field)?;
        // A pocket on more than three supports reports its best triple, which need not be the
        // triple that found it: restore the order by supports.
        pockets.sort_by_key(|p| p.supports);
        if pockets.is_empty() {
            return Err(BedError::NoPocket {
                grain_diameter,
                candidates,
                falls_through: falls,
                not_on_three: off,
                blocked,
            });
        }
        Ok(pockets)
    }

    /// The resting centre of a grain of diameter `grain_diameter` (m) on three fixed spheres
    /// (indices into [`Bed::fixed`]), tangent to all three; or why it does not rest there
    /// (falls through, not on all three, blocked by another sphere, collinear supports).
    pub fn rest_position(&self, supports: [usize; 3], grain_diameter: f64) -> Result<DVec3> {
        self.rest_position_named(supports, grain_diameter, "grain_diameter", "supports")
    }

    /// [`Bed::rest_position`], naming the grain diameter `field` and the supports
    /// `supports_field` in errors (a placement's `placement.grain_diameter` and
    /// `placement.pocket.Supports`).
    pub(crate) fn rest_position_named(
        &self,
        supports: [usize; 3],
        grain_diameter: f64,
        field: &str,
        supports_field: &str,
    ) -> Result<DVec3> {
        error::positive(|| field.into(), grain_diameter)?;
        let n = self.fixed.len();
        if let Some(bad) = supports.iter().find(|&&i| i >= n) {
            return Err(BedError::NoSuchPocket {
                field: supports_field.into(),
                message: format!("fixed sphere {bad} does not exist: the bed has {n}"),
            });
        }
        if supports[0] == supports[1] || supports[1] == supports[2] || supports[0] == supports[2] {
            return Err(BedError::Degenerate { supports });
        }
        self.check_grain_ratio(grain_diameter, field)?;
        let surface = Surface::new(self, grain_diameter, field)?;
        surface.rest(supports).map(|(p, _)| p).map_err(|r| match r {
            Reject::FallsThrough => BedError::FallsThrough {
                supports,
                grain_diameter,
            },
            Reject::NotOnAllThree(support) => BedError::NotOnAllThree {
                supports,
                support,
                grain_diameter,
            },
            Reject::Blocked(q, overlap) => BedError::Blocked {
                supports,
                sphere: surface.id(q),
                overlap,
                grain_diameter,
            },
            Reject::Degenerate => BedError::Degenerate { supports },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pocket(rest: DVec3) -> Pocket {
        Pocket {
            supports: [0, 1, 2],
            centres: [DVec3::ZERO; 3],
            radii: [1.0; 3],
            rest,
            orientation: Orientation::PlusY,
        }
    }

    /// The binned `dedupe` keeps exactly what the all-pairs definition keeps: a pocket is dropped
    /// when an earlier one (by index) rests within `tol` of it. Points on an aligned lattice
    /// (many equal x, the review's quadratic case) with exact and near duplicates.
    #[test]
    fn dedupe_matches_the_all_pairs_definition() {
        let tol = 1e-9;
        let mut rests = Vec::new();
        for k in 0..400u32 {
            let (i, j) = (f64::from(k % 4), f64::from(k / 4));
            let base = DVec3::new(i * 0.01, j * 0.007, 0.005);
            rests.push(base);
            if k % 3 == 0 {
                rests.push(base + DVec3::new(0.0, 0.4 * tol, 0.0)); // duplicate
            }
            if k % 5 == 0 {
                rests.push(base + DVec3::new(0.0, 0.0, 3.0 * tol)); // distinct
            }
        }
        // Interleave so duplicates are far apart in index order.
        rests.reverse();
        let mut pockets: Vec<Pocket> = rests.iter().map(|&r| pocket(r)).collect();
        let n = rests.len();
        let keep: Vec<DVec3> = (0..n)
            .filter(|&j| (0..j).all(|i| rests[i].distance(rests[j]) > tol))
            .map(|j| rests[j])
            .collect();
        dedupe(&mut pockets, tol, "test").unwrap();
        let got: Vec<DVec3> = pockets.iter().map(|p| p.rest).collect();
        assert_eq!(got, keep);
        assert!(got.len() < n);
    }
}
