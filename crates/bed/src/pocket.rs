//! Pockets: triples of fixed spheres a grain can rest on, the exact resting position, the choice
//! of pocket and flow, and the chain of pockets downstream.
//!
//! Definitions (see `docs/bed.md`):
//! - A **pocket** for a grain of diameter D is a triple of fixed spheres on which the grain, tangent
//!   to all three, rests stably under gravity (−z): its centre projects strictly inside the
//!   triangle of the three support centres (so all three push on it), and it overlaps no other
//!   sphere of the bed (fixed or mobile). A grain that also touches further fixed spheres below
//!   its centre rests on all of them (its centre may then lie on an edge of each triangle, as on
//!   a square bed): it must project inside their convex hull, and the pocket lists the
//!   best-conditioned triple. Only mutually near triples are examined: two supports
//!   must be closer than the sum of their radii plus D (else the grain falls between them). On a
//!   hexagonal layer this yields exactly the triangles of the top layer, both orientations.
//! - The **resting position** is the solution of the trilateration |P − Bᵢ| = r₁ + rᵢ above the
//!   supports' plane, solved in closed form.
//! - The **flow** is a horizontal unit vector u. The **downstream side** of the pocket is where the
//!   ray P + t u leaves the supports' triangle (seen from above): an edge (two supports, the pivot
//!   pair) or, when it leaves exactly through a corner, a vertex (one support met head-on).
//! - The **chain downstream** is the sequence of pockets whose triangles that ray crosses next, in
//!   order, each entered where the previous one is left; it stops where the ray leaves the pocket
//!   cover of the bed. "Displaced k pockets" means resting in `chain[k − 1]`.

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::bed::Bed;
use crate::build::{OVERLAP_TOLERANCE, wall_penetration};
use crate::error::{self, BedError, Result};
use crate::grid::Grid;
use crate::spec::{Flow, PlacementSpec, PocketChoice};

/// The grain's centre must project inside the supports' triangle with every barycentric
/// coordinate above this: on an edge (coordinate 0) the grain rests on two supports only, in
/// unstable equilibrium. 1e-9 is far above rounding (~1e-15) and far below any real pocket (1/3
/// for a regular one).
pub const INSIDE_TOLERANCE: f64 = 1e-9;

/// Relative tolerance for ties and contiguity along the flow ray (edge length units): a ray that
/// passes within this of a corner leaves through the corner.
pub const RAY_TOLERANCE: f64 = 1e-9;

/// Two pockets whose resting centres are closer than this fraction of the grain diameter are
/// one resting place (a grain touching four or more spheres, e.g. on a square bed or at a vacant
/// lattice site): it is listed once. Rounding puts coincident centres ~1e-16 apart.
pub const SAME_REST_TOLERANCE: f64 = 1e-9;

/// Removes later pockets whose resting centre coincides (within `tol`) with an earlier one.
/// The resting centres are binned in a [`Grid`] and only neighbouring cells are compared, so
/// this is linear in the number of pockets (an x-sorted sweep was quadratic on aligned layers,
/// where ~2·ny resting centres share each x).
fn dedupe(pockets: &mut Vec<Pocket>, tol: f64) {
    let n = pockets.len();
    if n < 2 {
        return;
    }
    let grid = Grid::new(n, |i| pockets[i].rest, tol);
    let mut drop = vec![false; n];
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
}

/// Which way a pocket's triangle points, in the frame of the piece of its first support (a
/// hexagonal layer's rows run along that frame's x).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Orientation {
    /// One corner towards +y, the opposite edge towards −y.
    PlusY,
    /// One corner towards −y, the opposite edge towards +y.
    MinusY,
}

/// A pocket: three fixed supports and the grain's resting centre on them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pocket {
    /// Indices into [`Bed::fixed`], ascending.
    pub supports: [usize; 3],
    /// The supports' centres (m).
    pub centres: [DVec3; 3],
    /// The supports' radii (m).
    pub radii: [f64; 3],
    /// The grain's centre at rest, tangent to all three (m).
    pub rest: DVec3,
    /// Which way the triangle points.
    pub orientation: Orientation,
}

/// The downstream side of the start pocket: what the grain must climb over first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Downstream {
    /// An edge: the pivot pair, as positions (0..3, ascending) in the pocket's arrays.
    Edge {
        /// Positions of the two supports in [`Pocket::supports`].
        supports: [usize; 2],
    },
    /// A corner: the flow points at this support, met head-on.
    Vertex {
        /// Position of the support in [`Pocket::supports`].
        support: usize,
    },
}

/// One pocket of the chain downstream.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainLink {
    /// Index into [`Bed::pockets`].
    pub pocket: usize,
    /// The grain's resting centre there (m).
    pub rest: DVec3,
    /// Horizontal distance from the start pocket's resting centre, along the flow (m).
    pub distance: f64,
}

/// The grain placed in a pocket, with the flow and the chain of pockets downstream.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// The specification it was made from.
    pub spec: PlacementSpec,
    /// Index of the start pocket in [`Bed::pockets`].
    pub pocket_index: usize,
    /// The start pocket.
    pub pocket: Pocket,
    /// Horizontal unit flow direction.
    pub flow: DVec3,
    /// What the grain climbs over first.
    pub downstream: Downstream,
    /// Pockets downstream along the flow, nearest first.
    pub chain: Vec<ChainLink>,
}

impl Placement {
    /// The grain diameter (m).
    pub fn grain_diameter(&self) -> f64 {
        self.spec.grain_diameter
    }

    /// The grain's centre at rest (m).
    pub fn grain_centre(&self) -> DVec3 {
        self.pocket.rest
    }

    /// Centres and radii of the downstream pair (`None` when the flow meets a vertex).
    pub fn downstream_pair(&self) -> Option<([DVec3; 2], [f64; 2])> {
        match self.downstream {
            Downstream::Edge { supports: [a, b] } => Some((
                [self.pocket.centres[a], self.pocket.centres[b]],
                [self.pocket.radii[a], self.pocket.radii[b]],
            )),
            Downstream::Vertex { .. } => None,
        }
    }

    /// The pivot angle θ0 (rad): between the horizontal and the line from the pivot — the axis
    /// through the downstream pair's centres, or the met support's centre — to the grain's
    /// centre, measured in the vertical plane across the pivot, upstream side. Equal spheres on
    /// a regular pocket, flow across an edge: atan(2√2).
    pub fn pivot_angle(&self) -> f64 {
        let (v, downstream, up) = self.pivot_arm();
        v.dot(up).atan2(-v.dot(downstream))
    }

    /// Distance from the pivot to the grain's centre (m): R = √(r₁(r₁ + 2r₂)) for a regular
    /// pocket of equal supports and an edge pivot.
    pub fn pivot_radius(&self) -> f64 {
        self.pivot_arm().0.length()
    }

    /// The vector pivot → grain centre, the downstream direction across the pivot, and up, in
    /// the plane normal to the pivot axis.
    fn pivot_arm(&self) -> (DVec3, DVec3, DVec3) {
        let p = self.pocket.rest;
        match self.downstream {
            Downstream::Edge { supports: [a, b] } => {
                let (b1, b2) = (self.pocket.centres[a], self.pocket.centres[b]);
                let axis = (b2 - b1).normalize_or_zero();
                let foot = b1 + (p - b1).dot(axis) * axis;
                // Measure in the plane normal to the axis (tilted when the supports differ in
                // height), as `entrain_pivot::Pivot` does: `up` is the vertical without its part
                // along the axis, `across` the downstream normal to both.
                let up = (DVec3::Z - DVec3::Z.dot(axis) * axis).normalize_or(DVec3::Z);
                let mut across = up.cross(axis);
                if across.dot(foot - p) < 0.0 {
                    across = -across;
                }
                (p - foot, across, up)
            }
            Downstream::Vertex { support } => {
                (p - self.pocket.centres[support], self.flow, DVec3::Z)
            }
        }
    }

    /// The start pocket as the rolling-pivot model sees it: its supports, the grain at rest and
    /// the flow handed to [`entrain_pivot::Pivot::from_pocket`] (statics pick the pivot; on a
    /// regular pocket the same edge or vertex as [`Placement::downstream`]). `density` in kg/m³.
    pub fn pivot(&self, density: f64) -> Result<entrain_pivot::Pivot, BedError> {
        let sphere = |c: DVec3, r: f64| entrain_pivot::Sphere {
            center: c,
            radius: r,
        };
        let pocket = entrain_pivot::Pocket {
            grain: sphere(self.pocket.rest, 0.5 * self.spec.grain_diameter),
            supports: [0, 1, 2].map(|m| sphere(self.pocket.centres[m], self.pocket.radii[m])),
        };
        let invalid = |e: entrain_pivot::PivotError| BedError::Invalid {
            field: "placement".into(),
            message: format!("the rolling-pivot model refuses the start pocket: {e}"),
        };
        let setting = entrain_pivot::Setting {
            flow: self.flow,
            ..entrain_pivot::Setting::horizontal(0.0, density).map_err(invalid)?
        };
        entrain_pivot::Pivot::from_pocket(&pocket, &setting).map_err(invalid)
    }

    /// Which pocket of the path a grain centre is nearest to, horizontally: 0 is the start
    /// pocket, k ≥ 1 is `chain[k − 1]` ("displaced k pockets"); with that horizontal distance (m).
    pub fn nearest_in_chain(&self, centre: DVec3) -> (usize, f64) {
        let h = |a: DVec3| (a - centre).truncate().length();
        let mut best = (0, h(self.pocket.rest));
        for (k, link) in self.chain.iter().enumerate() {
            let d = h(link.rest);
            if d < best.1 {
                best = (k + 1, d);
            }
        }
        best
    }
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
    fn new(bed: &'a Bed, grain_diameter: f64) -> Surface<'a> {
        let nf = bed.fixed.len();
        let n = nf + bed.mobile.len();
        let rmax = bed
            .fixed
            .radii()
            .iter()
            .chain(bed.mobile.radii())
            .fold(0.0f64, |a, &b| a.max(b));
        let centre = |i: usize| {
            if i < nf {
                bed.fixed.centres()[i]
            } else {
                bed.mobile.centres()[i - nf]
            }
        };
        let grid = Grid::new(n, centre, 2.0 * rmax + grain_diameter);
        Surface {
            bed,
            nf,
            grid,
            rmax,
            r1: 0.5 * grain_diameter,
        }
    }

    fn centre(&self, i: usize) -> DVec3 {
        if i < self.nf {
            self.bed.fixed.centres()[i]
        } else {
            self.bed.mobile.centres()[i - self.nf]
        }
    }

    fn radius(&self, i: usize) -> f64 {
        if i < self.nf {
            self.bed.fixed.radii()[i]
        } else {
            self.bed.mobile.radii()[i - self.nf]
        }
    }

    /// Fixed neighbours j > i closer than rᵢ + rⱼ + D, ascending (CSR).
    fn neighbours(&self) -> (Vec<usize>, Vec<u32>) {
        let d = 2.0 * self.r1;
        let mut offsets = Vec::with_capacity(self.nf + 1);
        let mut adj: Vec<u32> = Vec::new();
        offsets.push(0);
        for i in 0..self.nf {
            let (ci, ri) = (self.centre(i), self.radius(i));
            let from = adj.len();
            self.grid.query(ci, ri + self.rmax + d, |j| {
                if j > i && j < self.nf {
                    let reach = ri + self.radius(j) + d;
                    if ci.distance_squared(self.centre(j)) < reach * reach {
                        adj.push(j as u32);
                    }
                }
            });
            adj[from..].sort_unstable();
            offsets.push(adj.len());
        }
        (offsets, adj)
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

    fn id(&self, q: usize) -> crate::error::SphereId {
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
    /// Every pocket of the bed for a grain of diameter `grain_diameter` (m), ordered by their
    /// support indices. Errors: a bad diameter, no fixed sphere, or no pocket at all (with a
    /// count of why the candidate triples failed).
    pub fn pockets(&self, grain_diameter: f64) -> Result<Vec<Pocket>> {
        error::positive(|| "grain_diameter".into(), grain_diameter)?;
        if self.fixed.is_empty() {
            return Err(BedError::Empty);
        }
        let surface = Surface::new(self, grain_diameter);
        let (offsets, adj) = surface.neighbours();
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
                        Ok((rest, s)) => pockets.push(Pocket {
                            supports: s,
                            centres: s.map(|q| surface.centre(q)),
                            radii: s.map(|q| surface.radius(q)),
                            rest,
                            orientation: surface.orientation(s),
                        }),
                        Err(Reject::FallsThrough) => falls += 1,
                        Err(Reject::NotOnAllThree(_)) | Err(Reject::Degenerate) => off += 1,
                        Err(Reject::Blocked(..)) => blocked += 1,
                    }
                }
            }
        }
        dedupe(&mut pockets, SAME_REST_TOLERANCE * grain_diameter);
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
        error::positive(|| "grain_diameter".into(), grain_diameter)?;
        let n = self.fixed.len();
        if let Some(bad) = supports.iter().find(|&&i| i >= n) {
            return Err(BedError::NoSuchPocket {
                field: "supports".into(),
                message: format!("fixed sphere {bad} does not exist: the bed has {n}"),
            });
        }
        if supports[0] == supports[1] || supports[1] == supports[2] || supports[0] == supports[2] {
            return Err(BedError::Degenerate { supports });
        }
        let surface = Surface::new(self, grain_diameter);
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

    /// Places a grain as `spec` says: finds the pockets, chooses one, resolves the flow, and
    /// follows the chain downstream (refusing a chain shorter than `spec.pockets_downstream`).
    pub fn place(&self, spec: &PlacementSpec) -> Result<Placement> {
        spec.validate()?;
        let pockets = self.pockets_for(spec)?;
        self.place_in(&pockets, spec)
    }

    /// [`Bed::pockets`] for a placement; when there are none and the placement names three
    /// supports, the error says why those three do not hold the grain.
    pub(crate) fn pockets_for(&self, spec: &PlacementSpec) -> Result<Vec<Pocket>> {
        match self.pockets(spec.grain_diameter) {
            Err(e @ BedError::NoPocket { .. }) => match spec.pocket {
                PocketChoice::Supports(mut s) => {
                    s.sort_unstable();
                    self.rest_position(s, spec.grain_diameter)?;
                    Err(e)
                }
                _ => Err(e),
            },
            other => other,
        }
    }

    /// [`Bed::place`] with the pockets for `spec.grain_diameter` already found.
    pub(crate) fn place_in(&self, pockets: &[Pocket], spec: &PlacementSpec) -> Result<Placement> {
        let (
            index,
            FlowAt {
                u,
                downstream,
                t_exit,
                scale,
            },
        ) = match spec.pocket {
            // The most central pocket on which the flow is unambiguous: e.g. the default
            // `PerpendicularToEdge(near_deg: 90.0)` ties on every `PlusY` pocket of a layer, so
            // on a layer whose central pocket is `PlusY` the nearest `MinusY` one is taken.
            PocketChoice::Central => {
                let order = self.central_order(pockets, spec)?;
                let mut first_err = None;
                let mut found = None;
                for i in order {
                    match resolve_flow(pockets, i, spec.flow) {
                        Ok(f) => {
                            found = Some((i, f));
                            break;
                        }
                        Err(e) => {
                            first_err.get_or_insert(e);
                        }
                    }
                }
                match (found, first_err) {
                    (Some(f), _) => f,
                    (None, Some(e)) => return Err(e),
                    // `central_order` is never empty.
                    (None, None) => return Err(self.no_orientation(spec)),
                }
            }
            _ => {
                let index = self.choose(pockets, spec)?;
                (index, resolve_flow(pockets, index, spec.flow)?)
            }
        };
        let pocket = pockets[index];
        let p = pocket.rest.truncate();
        // The grain must fit at rest, against the walls too: in the start pocket, and along the
        // chain, which ends before the first pocket where a wall is in the way.
        let r1 = 0.5 * spec.grain_diameter;
        let in_wall = |c: DVec3| {
            self.walls
                .iter()
                .enumerate()
                .find_map(|(w, wall)| wall_penetration(wall, c, r1).map(|depth| (w, depth)))
        };
        if let Some((wall, depth)) = in_wall(pocket.rest) {
            return Err(BedError::GrainInWall {
                pocket: index,
                link: None,
                wall,
                depth,
                grain_diameter: spec.grain_diameter,
            });
        }
        let mut chain = chain(pockets, index, p, u, t_exit, scale);
        if let Some((k, (wall, depth))) = chain
            .iter()
            .enumerate()
            .find_map(|(k, l)| in_wall(l.rest).map(|hit| (k, hit)))
        {
            if k < spec.pockets_downstream {
                return Err(BedError::GrainInWall {
                    pocket: chain[k].pocket,
                    link: Some(k),
                    wall,
                    depth,
                    grain_diameter: spec.grain_diameter,
                });
            }
            chain.truncate(k);
        }
        if chain.len() < spec.pockets_downstream {
            return Err(BedError::BedTooSmall {
                pocket: index,
                requested: spec.pockets_downstream,
                available: chain.len(),
            });
        }
        Ok(Placement {
            spec: spec.clone(),
            pocket_index: index,
            pocket,
            // + 0.0 turns a −0.0 component into +0.0.
            flow: u.extend(0.0) + DVec3::ZERO,
            downstream,
            chain,
        })
    }

    /// Pockets of the requested orientation by horizontal distance of their resting centre to
    /// the centre of the box around all resting centres, nearest first (ties: lower index).
    /// Never empty on success.
    fn central_order(&self, pockets: &[Pocket], spec: &PlacementSpec) -> Result<Vec<usize>> {
        let (lo, hi) = pockets.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(lo, hi), q| (lo.min(q.rest.truncate()), hi.max(q.rest.truncate())),
        );
        let centre = 0.5 * lo + 0.5 * hi;
        let mut order: Vec<(f64, usize)> = (0..pockets.len())
            .filter(|&i| spec.orientation.is_none_or(|o| pockets[i].orientation == o))
            .map(|i| ((pockets[i].rest.truncate() - centre).length_squared(), i))
            .collect();
        if order.is_empty() {
            return Err(self.no_orientation(spec));
        }
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        Ok(order.into_iter().map(|(_, i)| i).collect())
    }

    fn no_orientation(&self, spec: &PlacementSpec) -> BedError {
        BedError::NoSuchPocket {
            field: "placement.orientation".into(),
            message: format!(
                "no pocket has orientation {:?} for a grain of diameter {:?} m",
                spec.orientation, spec.grain_diameter
            ),
        }
    }

    /// The index of the pocket `spec.pocket` designates.
    fn choose(&self, pockets: &[Pocket], spec: &PlacementSpec) -> Result<usize> {
        let n = pockets.len();
        let d = spec.grain_diameter;
        let filtered = |i: &usize| {
            spec.orientation
                .is_none_or(|o| pockets[*i].orientation == o)
        };
        let nearest = |target: DVec2| -> Result<usize> {
            (0..n)
                .filter(filtered)
                .min_by(|&a, &b| {
                    let da = (pockets[a].rest.truncate() - target).length_squared();
                    let db = (pockets[b].rest.truncate() - target).length_squared();
                    da.total_cmp(&db)
                })
                .ok_or_else(|| BedError::NoSuchPocket {
                    field: "placement.orientation".into(),
                    message: format!(
                        "no pocket has orientation {:?} for a grain of diameter {d:?} m",
                        spec.orientation
                    ),
                })
        };
        match spec.pocket {
            PocketChoice::Index(i) if i < n => Ok(i),
            PocketChoice::Index(i) => Err(BedError::NoSuchPocket {
                field: "placement.pocket".into(),
                message: format!(
                    "Index({i}): the bed has {n} pockets for a grain of diameter {d:?} m (indices 0 to {})",
                    n - 1
                ),
            }),
            PocketChoice::Nearest(p) => nearest(p.truncate()),
            PocketChoice::Central => Ok(self.central_order(pockets, spec)?[0]),
            PocketChoice::Supports(s) => {
                let mut sorted = s;
                sorted.sort_unstable();
                if let Some(i) = pockets.iter().position(|q| q.supports == sorted) {
                    return Ok(i);
                }
                // Not a pocket: say why, with the same checks the enumeration made.
                self.rest_position(sorted, d)
                    .map_err(|e| match e {
                        BedError::NoSuchPocket { message, .. } => BedError::NoSuchPocket {
                            field: "placement.pocket.Supports".into(),
                            message,
                        },
                        other => other,
                    })
                    .and_then(|_| {
                        Err(BedError::NoSuchPocket {
                            field: "placement.pocket.Supports".into(),
                            message: format!(
                                "fixed spheres {sorted:?} are not mutual neighbours for a grain of diameter {d:?} m"
                            ),
                        })
                    })
            }
        }
    }
}

/// The pockets the ray p + s u (s > 0) crosses after leaving the start pocket at `t_exit`, each
/// entered where the previous is left (within [`RAY_TOLERANCE`] × `scale`).
fn chain(
    pockets: &[Pocket],
    start: usize,
    p: DVec2,
    u: DVec2,
    t_exit: f64,
    scale: f64,
) -> Vec<ChainLink> {
    let eps = RAY_TOLERANCE * scale;
    // The parameter interval of the ray inside each pocket's triangle (seen from above).
    let mut spans: Vec<(f64, f64, usize)> = Vec::new();
    for (q, pocket) in pockets.iter().enumerate() {
        if q == start {
            continue;
        }
        let t = pocket.centres.map(|c| c.truncate());
        let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
        for e in 0..3 {
            let (a, b) = (t[(e + 1) % 3], t[(e + 2) % 3]);
            let mut n = (b - a).perp();
            if (t[e] - a).dot(n) < 0.0 {
                n = -n;
            }
            // Inside: (p + s u − a)·n ≥ 0, n pointing inwards.
            let (c0, c1) = ((p - a).dot(n), u.dot(n));
            if c1.abs() <= f64::MIN_POSITIVE {
                if c0 < 0.0 {
                    hi = f64::NEG_INFINITY;
                }
            } else if c1 > 0.0 {
                lo = lo.max(-c0 / c1);
            } else {
                hi = hi.min(-c0 / c1);
            }
        }
        if hi - lo > eps && hi > t_exit + eps {
            spans.push((lo, hi, q));
        }
    }
    let mut links = Vec::new();
    let mut at = t_exit;
    loop {
        let next = spans
            .iter()
            .filter(|s| s.0 <= at + eps && s.1 > at + eps)
            .min_by(|a, b| (at - a.0).abs().total_cmp(&(at - b.0).abs()));
        match next {
            Some(&(_, hi, q)) => {
                let rest = pockets[q].rest;
                links.push(ChainLink {
                    pocket: q,
                    rest,
                    distance: (rest.truncate() - p).dot(u),
                });
                at = hi;
            }
            None => break,
        }
    }
    links
}

/// The flow resolved on one pocket: direction, downstream side, where the ray leaves the
/// triangle, and the triangle's mean edge length.
struct FlowAt {
    u: DVec2,
    downstream: Downstream,
    t_exit: f64,
    scale: f64,
}

/// Resolves `flow` on pocket `index`: the direction, and where the ray from the resting centre
/// leaves the pocket's triangle. A tie between two edges or supports is `AmbiguousFlow`.
fn resolve_flow(pockets: &[Pocket], index: usize, flow: Flow) -> Result<FlowAt> {
    let pocket = pockets[index];
    let p = pocket.rest.truncate();
    let t = pocket.centres.map(|c| c.truncate());
    let scale = ((t[1] - t[0]).length() + (t[2] - t[1]).length() + (t[0] - t[2]).length()) / 3.0;
    // Outward normal (seen from above) of the edge opposite corner e.
    let normal = |e: usize| {
        let (a, b) = (t[(e + 1) % 3], t[(e + 2) % 3]);
        let n = (b - a).perp().normalize();
        if (t[e] - a).dot(n) > 0.0 { -n } else { n }
    };
    let pick = |scores: [f64; 3], what: &str| -> Result<usize> {
        let mut order = [0, 1, 2];
        order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]));
        if scores[order[0]] - scores[order[1]] <= RAY_TOLERANCE {
            return Err(BedError::AmbiguousFlow {
                message: format!(
                    "two {what}s of pocket {index} (supports {:?}) are equally near the direction asked for; change near_deg or choose a pocket of the other orientation",
                    pocket.supports
                ),
            });
        }
        Ok(order[0])
    };
    let dir = |deg: f64| {
        let (s, c) = deg.to_radians().sin_cos();
        DVec2::new(c, s)
    };
    let u = match flow {
        Flow::Angle { deg } => dir(deg),
        Flow::PerpendicularToEdge { near_deg } => {
            let want = dir(near_deg);
            let e = pick([0, 1, 2].map(|e| normal(e).dot(want)), "edge")?;
            normal(e)
        }
        Flow::TowardsVertex { near_deg } => {
            let want = dir(near_deg);
            let to = [0, 1, 2].map(|m| (t[m] - p).normalize());
            to[pick(to.map(|v| v.dot(want)), "support")?]
        }
    };
    // Where the ray p + s u leaves the triangle: the nearest edge line it crosses outwards.
    let mut exits: Vec<(f64, usize)> = (0..3)
        .filter_map(|e| {
            let n = normal(e);
            let un = u.dot(n);
            (un > 0.0).then(|| ((t[(e + 1) % 3] - p).dot(n) / un, e))
        })
        .collect();
    exits.sort_by(|a, b| a.0.total_cmp(&b.0));
    let Some(&(t_exit, e0)) = exits.first() else {
        return Err(BedError::Invalid {
            field: "placement.flow".into(),
            message: format!("the flow leaves no edge of pocket {index}"),
        });
    };
    if t_exit <= RAY_TOLERANCE * scale {
        // The grain is on this triangle's edge: a pocket on four or more supports (e.g. a
        // square bed), represented by one triangle of them, and the flow crosses the
        // triangle's inner edge — no pivot pair of the triangle is downstream.
        return Err(BedError::Invalid {
            field: "placement.flow".into(),
            message: format!(
                "pocket {index} holds the grain on more than three supports and the flow leaves its triangle {:?} through the edge the grain sits on, inside the pocket; choose another flow (e.g. Angle across an outer edge of that triangle) or another pocket",
                pocket.supports
            ),
        });
    }
    let downstream = match exits.get(1) {
        Some(&(t1, e1)) if t1 - t_exit <= RAY_TOLERANCE * scale => Downstream::Vertex {
            support: 3 - e0 - e1,
        },
        _ => {
            let (a, b) = ((e0 + 1) % 3, (e0 + 2) % 3);
            Downstream::Edge {
                supports: [a.min(b), a.max(b)],
            }
        }
    };
    Ok(FlowAt {
        u,
        downstream,
        t_exit,
        scale,
    })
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
        dedupe(&mut pockets, tol);
        let got: Vec<DVec3> = pockets.iter().map(|p| p.rest).collect();
        assert_eq!(got, keep);
        assert!(got.len() < n);
    }
}
