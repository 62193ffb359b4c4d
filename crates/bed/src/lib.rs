//! Fixed sphere beds for DEM, composed in RON: what a grain stands on, and exactly where it rests.
//!
//! A [`BedSpec`] (read from RON with unknown fields refused) lists pieces — hexagonal
//! close-packed layers (HCP or FCC stacks), explicit sphere lists, CSV files — each fixed or
//! mobile, with a material name, an optional seeded random perturbation of diameters and
//! positions, and regions that keep or cut spheres; walls as parry3d shapes; and optionally a
//! [`PlacementSpec`] for the grain. [`BedSpec::build`] turns it into a [`Bed`]: fixed and mobile
//! spheres as structure-of-arrays ([`Spheres`]: centre, radius, material index), walls, material
//! names, and — with a placement — every [`Pocket`] for that grain, the chosen one, the flow, the
//! downstream pivot and the [chain](Placement::chain) of pockets downstream. Building checks that
//! no spheres overlap, no sphere penetrates a wall, the grain is supported and clear of the
//! walls, and the bed is long enough for the displacement asked for. Every input is bounded
//! ([`MAX_COORDINATE`], [`MAX_DIAMETER_RATIO`], [`MIN_GRAIN_RATIO`]…[`MAX_GRAIN_RATIO`], the
//! sphere caps and the work limits of the searches), each checked before the work it guards, and
//! memory the machine cannot give is an error, so a bad bed is refused at once, at its field's
//! line and column.
//!
//! This crate does not depend on the pivot model: a [`Placement`] hands over plain data (support
//! centres and radii, resting centre, downstream pair) for the runner to pass on.
//!
//! Everything is SI and `f64`; angles in RON are degrees. Conventions, the RON language and
//! measured figures are in `docs/bed.md` of the repository.
//!
//! ```
//! use entrain_bed::{BedSpec, Downstream};
//!
//! // The paper's bed: a flat hexagonal layer of 8 mm spheres, an 8 mm grain in the central
//! // pocket, pushed across the edge of its downstream pair, three pockets of travel needed.
//! let spec = BedSpec::from_ron(
//!     r#"(
//!         pieces: [(kind: HexLayer(nx: 12, ny: 12, diameter: 0.008))],
//!         placement: Some((
//!             grain_diameter: 0.008,
//!             orientation: Some(MinusY),
//!             flow: PerpendicularToEdge(near_deg: 90.0),
//!             pockets_downstream: 3,
//!         )),
//!     )"#,
//!     "example.ron",
//! )?;
//! let bed = spec.build()?;
//! assert_eq!(bed.fixed.len(), 144);
//! assert_eq!(bed.pockets.len(), 2 * 11 * 11);
//! let placed = bed.placement.as_ref().expect("the spec places a grain");
//! assert!(matches!(placed.downstream, Downstream::Edge { .. }));
//! let theta0 = placed.pivot_angle();
//! assert!((theta0.tan() - 8f64.sqrt()).abs() < 1e-12); // tan θ0 = 2√2 for equal spheres
//! assert!(placed.chain.len() >= 3);
//! # Ok::<(), entrain_bed::BedError>(())
//! ```

mod bed;
mod build;
pub mod csv;
pub mod error;
mod export;
mod generate;
mod grid;
mod limits;
pub mod locate;
mod overlap;
mod place;
pub mod pocket;
pub mod poured;
mod region;
pub mod rng;
mod search;
pub mod spec;
mod validate;
pub mod vtk;
mod walls;

pub use bed::{Bed, PieceSpan, Spheres, Wall, WallShape};
pub use build::{MAX_PLACED_SPHERES, MAX_SPHERES, from_ron, load};
pub use error::{BedError, Result, SphereId};
pub use limits::{
    MAX_COORDINATE, MAX_DIAMETER_RATIO, MAX_GRAIN_RATIO, MAX_OVERLAP_VISITS, MAX_POCKET_VISITS,
    MAX_WALL_TRIANGLES, MIN_GRAIN_RATIO,
};
pub use overlap::OVERLAP_TOLERANCE;
pub use pocket::{
    ChainLink, Downstream, INSIDE_TOLERANCE, Orientation, Placement, Pocket, RAY_TOLERANCE,
    SAME_REST_TOLERANCE,
};
pub use poured::{GrainSizes, MAX_POURED_GRAINS, PourSpec};
pub use search::PocketCensus;
pub use spec::{
    Anchor, BedSpec, DiameterDistribution, Flow, Jitter, Perturbation, PieceKind, PieceSpec,
    PlacementSpec, PocketChoice, Region, SphereSpec, Stacking, WallSpec,
};

pub use glam;
pub use parry3d_f64;
