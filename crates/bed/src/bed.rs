//! The built bed: what an engine stands its grains on.

use glam::DVec3;
use parry3d_f64::math::Pose;
use parry3d_f64::shape::{Cuboid, HalfSpace, Shape, TriMesh};

use crate::error::{BedError, Result, SphereId};
use crate::pocket::{Placement, Pocket};
use crate::spec::WallSpec;

/// Spheres as structure-of-arrays: centre, radius and material index, 34 bytes a sphere.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Spheres {
    centres: Vec<DVec3>,
    radii: Vec<f64>,
    materials: Vec<u16>,
}

impl Spheres {
    /// An empty set with room for `n` spheres; an error naming `field` (not an abort) when the
    /// memory cannot be had.
    pub(crate) fn try_with_capacity(n: usize, field: &str, what: &'static str) -> Result<Self> {
        let fail = |_| BedError::OutOfMemory {
            field: field.to_owned(),
            what,
            bytes: n as u128 * Self::BYTES_PER_SPHERE as u128,
        };
        let mut s = Spheres::default();
        s.centres.try_reserve_exact(n).map_err(fail)?;
        s.radii.try_reserve_exact(n).map_err(fail)?;
        s.materials.try_reserve_exact(n).map_err(fail)?;
        Ok(s)
    }

    /// Heap bytes a sphere costs: centre, radius and material index.
    pub const BYTES_PER_SPHERE: usize =
        std::mem::size_of::<DVec3>() + std::mem::size_of::<f64>() + std::mem::size_of::<u16>();

    /// Appends a sphere.
    #[inline]
    pub(crate) fn push(&mut self, centre: DVec3, radius: f64, material: u16) {
        self.centres.push(centre);
        self.radii.push(radius);
        self.materials.push(material);
    }

    /// Releases unused capacity (a reservation that regions cut short).
    pub(crate) fn shrink_to_fit(&mut self) {
        self.centres.shrink_to_fit();
        self.radii.shrink_to_fit();
        self.materials.shrink_to_fit();
    }

    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.radii.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.radii.is_empty()
    }

    /// Centres (m).
    pub fn centres(&self) -> &[DVec3] {
        &self.centres
    }

    /// Radii (m).
    pub fn radii(&self) -> &[f64] {
        &self.radii
    }

    /// Material indices into [`Bed::materials`].
    pub fn materials(&self) -> &[u16] {
        &self.materials
    }

    /// Heap bytes held (capacity, not length).
    pub fn heap_bytes(&self) -> usize {
        self.centres.capacity() * std::mem::size_of::<DVec3>()
            + self.radii.capacity() * std::mem::size_of::<f64>()
            + self.materials.capacity() * std::mem::size_of::<u16>()
    }
}

/// The parry3d shape of a wall.
#[derive(Debug, Clone)]
pub enum WallShape {
    /// Solid below a plane through the pose's origin, normal along the shape's normal.
    HalfSpace(HalfSpace),
    /// A box centred on the pose.
    Cuboid(Cuboid),
    /// A triangle mesh (vertices in the bed frame; the pose is the identity).
    TriMesh(Box<TriMesh>),
}

impl WallShape {
    /// The shape as a parry3d trait object, for generic queries.
    pub fn as_shape(&self) -> &dyn Shape {
        match self {
            WallShape::HalfSpace(s) => s,
            WallShape::Cuboid(s) => s,
            WallShape::TriMesh(s) => s.as_ref(),
        }
    }
}

/// A wall of the bed: a parry3d shape at a pose, with a material.
#[derive(Debug, Clone)]
pub struct Wall {
    /// The shape.
    pub shape: WallShape,
    /// Where it is (parry3d's pose; translation in m).
    pub pose: Pose,
    /// Material index into [`Bed::materials`].
    pub material: u16,
    /// The specification it was built from (for [`Bed::to_spec`]).
    pub spec: WallSpec,
}

/// Where the spheres of one piece of the specification went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PieceSpan {
    /// Whether they are in [`Bed::mobile`] (else [`Bed::fixed`]).
    pub mobile: bool,
    /// First index in that array.
    pub start: usize,
    /// One past the last index.
    pub end: usize,
    /// Material index of the piece.
    pub material: u16,
    /// Rotation of the piece's frame about +z (degrees): a hexagonal layer's `angle_deg`, a
    /// sphere list's `frame_deg`, else 0. Pocket orientations are stated in this frame.
    pub frame_deg: f64,
}

/// A built bed: fixed spheres, mobile spheres, walls, material names, and — when the
/// specification placed a grain — the pockets for that grain and the placement.
#[derive(Debug, Clone)]
pub struct Bed {
    /// The fixed spheres (the bed proper).
    pub fixed: Spheres,
    /// Spheres of mobile pieces (to become mobile bodies).
    pub mobile: Spheres,
    /// The walls.
    pub walls: Vec<Wall>,
    /// Material names; every material index points into this list.
    pub materials: Vec<String>,
    /// Where each piece's spheres went, in specification order.
    pub pieces: Vec<PieceSpan>,
    /// Every pocket of the bed for the placed grain (empty without a placement).
    pub pockets: Vec<Pocket>,
    /// The grain's pocket, flow and chain downstream (none without a placement).
    pub placement: Option<Placement>,
}

impl Bed {
    /// Spheres in all, fixed first, then mobile (the numbering of [`Bed::sphere`]).
    pub fn sphere_count(&self) -> usize {
        self.fixed.len() + self.mobile.len()
    }

    /// Centre and radius of sphere `i` of all, fixed first, then mobile.
    #[inline]
    pub fn sphere(&self, i: usize) -> (DVec3, f64) {
        let nf = self.fixed.len();
        if i < nf {
            (self.fixed.centres()[i], self.fixed.radii()[i])
        } else {
            (self.mobile.centres()[i - nf], self.mobile.radii()[i - nf])
        }
    }

    /// The largest radius of any sphere, fixed or mobile (0 for an empty bed).
    pub fn max_radius(&self) -> f64 {
        self.fixed
            .radii()
            .iter()
            .chain(self.mobile.radii())
            .fold(0.0f64, |a, &b| a.max(b))
    }

    /// Heap bytes held by the spheres (fixed and mobile), pockets and piece table; walls are
    /// not counted (parry3d owns their storage).
    pub fn heap_bytes(&self) -> usize {
        self.fixed.heap_bytes()
            + self.mobile.heap_bytes()
            + self.pockets.capacity() * std::mem::size_of::<Pocket>()
            + self.pieces.capacity() * std::mem::size_of::<PieceSpan>()
            + self.materials.iter().map(|m| m.capacity()).sum::<usize>()
    }

    /// The identity of a sphere (its piece), for messages.
    pub fn sphere_id(&self, mobile: bool, index: usize) -> SphereId {
        let piece = self
            .pieces
            .iter()
            .position(|p| p.mobile == mobile && (p.start..p.end).contains(&index))
            .unwrap_or(usize::MAX);
        SphereId {
            mobile,
            index,
            piece,
        }
    }

    /// The frame angle (rad) of the piece that made fixed sphere `index`.
    pub(crate) fn frame_angle(&self, index: usize) -> f64 {
        self.pieces
            .iter()
            .find(|p| !p.mobile && (p.start..p.end).contains(&index))
            .map_or(0.0, |p| p.frame_deg.to_radians())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reservation the machine cannot satisfy is an error, not an abort. `usize::MAX / 8`
    /// spheres overflow the byte count of a `Vec<DVec3>`, so this fails before allocating.
    #[test]
    fn an_impossible_reservation_is_an_error() {
        let e = Spheres::try_with_capacity(usize::MAX / 8, "pieces", "spheres").unwrap_err();
        assert!(matches!(e, BedError::OutOfMemory { .. }), "{e:?}");
        assert!(e.to_string().starts_with("pieces: cannot reserve"), "{e}");
        assert_eq!(
            Spheres::try_with_capacity(3, "pieces", "spheres")
                .unwrap()
                .len(),
            0
        );
    }
}
