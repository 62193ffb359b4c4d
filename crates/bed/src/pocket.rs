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
//!
//! This module holds what a pocket and a placement are; [`Bed::pockets`](crate::Bed::pockets)
//! finds the pockets of a bed and [`Bed::place`](crate::Bed::place) places a grain.

use glam::DVec3;

use crate::error::{BedError, Result};
// Stated in a placement specification as well as found on a pocket, so it is defined with the
// specification (below this module); this path still names it.
pub use crate::spec::Orientation;
use crate::spec::PlacementSpec;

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

/// A pocket: three fixed supports and the grain's resting centre on them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pocket {
    /// Indices into [`Bed::fixed`](crate::Bed::fixed), ascending.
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
    /// Index into [`Bed::pockets`](crate::Bed::pockets).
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
    /// Index of the start pocket in [`Bed::pockets`](crate::Bed::pockets).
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
    /// regular pocket the same edge or vertex as [`Placement::downstream`]), for a grain of
    /// `density` (kg/m³) under `gravity` (m/s², along −z).
    pub fn pivot(&self, density: f64, gravity: f64) -> Result<entrain_pivot::Pivot, BedError> {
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
            gravity: DVec3::new(0.0, 0.0, -gravity),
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
