//! Walls from their specification: checked, turned into parry3d shapes at their poses.

use glam::{DQuat, DVec3};
use parry3d_f64::math::Pose;
use parry3d_f64::shape::{Cuboid, HalfSpace, TriMesh};

use crate::bed::{Wall, WallShape};
use crate::error::{self, BedError, Result};
use crate::limits;
use crate::spec::WallSpec;
use crate::validate::material_name;

/// Builds wall `i`; `intern` gives the index of a material name (written at the field given).
pub(crate) fn build_wall(
    w: &WallSpec,
    i: usize,
    intern: &mut impl FnMut(&str, &str) -> Result<u16>,
) -> Result<Wall> {
    let f = |name: &str| format!("walls[{i}].{name}");
    let (shape, pose, material) = match w {
        WallSpec::HalfSpace {
            point,
            normal,
            material,
        } => {
            let p = limits::coordinate(|| f("HalfSpace.point"), *point)?;
            let n = error::direction(|| f("HalfSpace.normal"), *normal)?;
            (
                WallShape::HalfSpace(HalfSpace::new(n)),
                Pose::from_translation(p),
                material,
            )
        }
        WallSpec::Cuboid {
            centre,
            half_extents,
            axis,
            angle_deg,
            material,
        } => {
            let c = limits::coordinate(|| f("Cuboid.centre"), *centre)?;
            let he = limits::coordinate(|| f("Cuboid.half_extents"), *half_extents)?;
            if !he.cmpgt(DVec3::ZERO).all() {
                return Err(BedError::BadVector {
                    field: f("Cuboid.half_extents"),
                    value: he.to_array(),
                    valid: "> 0 and <= 1e6 m (MAX_COORDINATE) in every component",
                });
            }
            let a = error::direction(|| f("Cuboid.axis"), *axis)?;
            let angle = error::finite(|| f("Cuboid.angle_deg"), *angle_deg)?.to_radians();
            (
                WallShape::Cuboid(Cuboid::new(he)),
                Pose::from_parts(c, DQuat::from_axis_angle(a, angle)),
                material,
            )
        }
        WallSpec::TriMesh {
            vertices,
            triangles,
            material,
        } => (
            WallShape::TriMesh(Box::new(trimesh(vertices, triangles, &f)?)),
            Pose::IDENTITY,
            material,
        ),
    };
    let kind = match w {
        WallSpec::HalfSpace { .. } => "HalfSpace",
        WallSpec::Cuboid { .. } => "Cuboid",
        WallSpec::TriMesh { .. } => "TriMesh",
    };
    material_name(|| f(&format!("{kind}.material")), material)?;
    Ok(Wall {
        shape,
        pose,
        material: intern(material, &f(&format!("{kind}.material")))?,
        spec: w.clone(),
    })
}

/// A triangle mesh wall, every vertex, index and triangle checked first so that a bad one is
/// reported by its field rather than by parry3d.
fn trimesh(
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
    f: &impl Fn(&str) -> String,
) -> Result<TriMesh> {
    for (name, len) in [("vertices", vertices.len()), ("triangles", triangles.len())] {
        if len > limits::MAX_WALL_TRIANGLES {
            return Err(BedError::TooMany {
                field: f(&format!("TriMesh.{name}")),
                what: if name == "vertices" {
                    "vertices"
                } else {
                    "triangles"
                },
                count: len as u128,
                max: limits::MAX_WALL_TRIANGLES as u128,
            });
        }
    }
    for (k, v) in vertices.iter().enumerate() {
        limits::coordinate(|| f(&format!("TriMesh.vertices[{k}]")), *v)?;
    }
    if triangles.is_empty() {
        return Err(BedError::Invalid {
            field: f("TriMesh.triangles"),
            message: "needs at least one triangle".into(),
        });
    }
    for (k, t) in triangles.iter().enumerate() {
        if let Some(bad) = t.iter().find(|&&v| v as usize >= vertices.len()) {
            return Err(BedError::Invalid {
                field: f(&format!("TriMesh.triangles[{k}]")),
                message: format!(
                    "vertex index {bad} out of range: there are {} vertices",
                    vertices.len()
                ),
            });
        }
        let [a, b, c] = t.map(|v| vertices[v as usize]);
        if (b - a).cross(c - a).length_squared() == 0.0 {
            return Err(BedError::Invalid {
                field: f(&format!("TriMesh.triangles[{k}]")),
                message: "degenerate triangle (zero area)".into(),
            });
        }
    }
    // parry3d takes the lists by value: copy them fallibly (its own index over them, ~100 bytes
    // a triangle, cannot be reserved fallibly: the cap on triangles above bounds it).
    let what = "a copy of the mesh for parry3d";
    let mut v = Vec::new();
    error::reserve_exact(&mut v, vertices.len(), || f("TriMesh.vertices"), what)?;
    v.extend_from_slice(vertices);
    let mut t = Vec::new();
    error::reserve_exact(&mut t, triangles.len(), || f("TriMesh.triangles"), what)?;
    t.extend_from_slice(triangles);
    TriMesh::new(v, t).map_err(|e| BedError::Invalid {
        field: f("TriMesh"),
        message: format!("{e:?}"),
    })
}
