//! Walls: planes handled in closed form, any other parry3d shape through parry's contact query.

use entrain_contact::{Body, Kinematics, Plane};
use glam::DVec3;
use parry3d_f64::math::Pose;
use parry3d_f64::shape::{Ball, SharedShape};

/// A fixed wall a mobile sphere can touch.
#[derive(Clone)]
pub enum Wall {
    /// A plane: the solid lies below it, the spheres on the side `normal` points to.
    Plane(Plane),
    /// Any parry3d shape at a pose (boxes, triangle meshes, …); contacts come from
    /// `parry3d_f64::query::contact`.
    Shape {
        /// The shape.
        shape: SharedShape,
        /// Where it is.
        pose: Pose,
    },
}

impl std::fmt::Debug for Wall {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Wall::Plane(p) => f.debug_tuple("Plane").field(p).finish(),
            Wall::Shape { pose, shape } => f
                .debug_struct("Shape")
                .field("type", &shape.shape_type())
                .field("pose", pose)
                .finish(),
        }
    }
}

impl Wall {
    /// The walls of a built bed: half-spaces become planes, boxes and meshes stay parry shapes.
    pub fn from_bed(bed: &entrain_bed::Bed) -> Vec<Wall> {
        use entrain_bed::WallShape;
        bed.walls
            .iter()
            .map(|w| match &w.shape {
                WallShape::HalfSpace(h) => Wall::Plane(Plane {
                    point: w.pose.translation,
                    normal: w.pose.rotation * h.normal,
                    velocity: DVec3::ZERO,
                }),
                WallShape::Cuboid(c) => Wall::Shape {
                    shape: SharedShape::new(*c),
                    pose: w.pose,
                },
                WallShape::TriMesh(m) => Wall::Shape {
                    shape: SharedShape::new((**m).clone()),
                    pose: w.pose,
                },
            })
            .collect()
    }

    /// The contact of a sphere with this wall, or `None` when apart.
    #[inline(always)]
    pub(crate) fn contact(
        &self,
        a: &Body,
    ) -> Result<Option<Kinematics>, entrain_contact::ContactError> {
        match self {
            Wall::Plane(p) => {
                // Apart, decided here as `sphere_plane` decides it (a NaN overlap is apart too):
                // most bodies are far from every wall, and the call it saved cost ~26
                // instructions a body and wall on the settling scene's four walls.
                let overlap = a.radius - (a.position - p.point).dot(p.normal);
                if (overlap.is_nan() || overlap <= 0.0) && a.inv_mass != 0.0 {
                    return Ok(None);
                }
                Kinematics::sphere_plane(a, p)
            }
            Wall::Shape { shape, pose } => {
                let ball = Ball::new(a.radius);
                let at = Pose::from_translation(a.position);
                let Ok(Some(c)) =
                    parry3d_f64::query::contact(&at, &ball, pose, shape.as_ref(), 0.0)
                else {
                    return Ok(None);
                };
                if c.dist >= 0.0 {
                    return Ok(None);
                }
                // The tangent plane at the deepest point of the wall, facing the sphere: the
                // sphere–plane kinematics then give the same overlap parry reports.
                let plane = Plane {
                    point: c.point2,
                    normal: -c.normal1,
                    velocity: DVec3::ZERO,
                };
                Kinematics::sphere_plane(a, &plane)
            }
        }
    }
}
