//! Regions that keep or cut spheres: boxes, cylinders and their union, intersection, difference.

use glam::DVec3;

use crate::error::{self, BedError, Result};
use crate::limits;
use crate::spec::Region;

impl Region {
    /// Whether the point is inside (boundaries included). A `Cylinder` axis is normalised here,
    /// so an unvalidated zero axis contains nothing.
    pub fn contains(&self, p: DVec3) -> bool {
        match self {
            Region::Box { min, max } => p.cmpge(*min).all() && p.cmple(*max).all(),
            Region::Cylinder {
                base,
                axis,
                radius,
                length,
            } => {
                let len = axis.length();
                if len.is_nan() || len <= 0.0 {
                    return false;
                }
                let a = *axis / len;
                let d = p - *base;
                let t = d.dot(a);
                t >= 0.0 && t <= *length && (d - t * a).length_squared() <= radius * radius
            }
            Region::Union(rs) => rs.iter().any(|r| r.contains(p)),
            Region::Intersection(rs) => !rs.is_empty() && rs.iter().all(|r| r.contains(p)),
            Region::Difference(a, b) => a.contains(p) && !b.contains(p),
        }
    }

    /// Checks every number and list; `field` is the path of this region in the specification.
    pub fn validate(&self, field: &str) -> Result<()> {
        match self {
            Region::Box { min, max } => {
                limits::coordinate(|| format!("{field}.Box.min"), *min)?;
                limits::coordinate(|| format!("{field}.Box.max"), *max)?;
                if !max.cmpge(*min).all() {
                    return Err(BedError::BadVector {
                        field: format!("{field}.Box.max"),
                        value: max.to_array(),
                        valid: ">= Box.min in every component",
                    });
                }
            }
            Region::Cylinder {
                base,
                axis,
                radius,
                length,
            } => {
                limits::coordinate(|| format!("{field}.Cylinder.base"), *base)?;
                error::direction(|| format!("{field}.Cylinder.axis"), *axis)?;
                limits::length(|| format!("{field}.Cylinder.radius"), *radius)?;
                limits::length(|| format!("{field}.Cylinder.length"), *length)?;
            }
            Region::Union(rs) | Region::Intersection(rs) => {
                let name = if matches!(self, Region::Union(_)) {
                    "Union"
                } else {
                    "Intersection"
                };
                if rs.is_empty() {
                    return Err(BedError::Invalid {
                        field: format!("{field}.{name}"),
                        message: "needs at least one region".into(),
                    });
                }
                for (i, r) in rs.iter().enumerate() {
                    r.validate(&format!("{field}.{name}[{i}]"))?;
                }
            }
            Region::Difference(a, b) => {
                a.validate(&format!("{field}.Difference.0"))?;
                b.validate(&format!("{field}.Difference.1"))?;
            }
        }
        Ok(())
    }
}
