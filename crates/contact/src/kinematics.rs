//! Contact geometry and relative motion of two spheres, or of a sphere and a plane.
//!
//! Conventions, used by every law in the crate:
//! - the unit normal `n` points from body 2 towards body 1, so a repulsive force on body 1 is `+F n`;
//! - the contact point sits in the middle of the overlap, so the branch vectors from the centres are
//!   `b1 = −(r1 − δ/2) n` and `b2 = (r2 − δ/2) n` (PFC and LIGGGHTS place it the same way);
//! - relative velocities are those of body 1 with respect to body 2 at the contact point.

use glam::DVec3;

use crate::error::{ContactError, Result, finite_vec, non_negative, positive};

/// A sphere as the contact laws see it: state of motion, radius and inverse mass.
///
/// A fixed body has `inv_mass = 0` (infinite mass); it may still move with a prescribed velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Body {
    /// Centre (m).
    pub position: DVec3,
    /// Velocity of the centre (m/s).
    pub velocity: DVec3,
    /// Angular velocity (rad/s).
    pub angular_velocity: DVec3,
    /// Radius (m), > 0.
    pub radius: f64,
    /// Inverse mass (1/kg); 0 for a fixed body.
    pub inv_mass: f64,
}

impl Body {
    /// A mobile sphere; every value is checked (finite, radius and mass > 0).
    pub fn mobile(
        position: DVec3,
        velocity: DVec3,
        angular_velocity: DVec3,
        radius: f64,
        mass: f64,
    ) -> Result<Self> {
        let body = Self {
            position: finite_vec("position", position)?,
            velocity: finite_vec("velocity", velocity)?,
            angular_velocity: finite_vec("angular_velocity", angular_velocity)?,
            radius: positive("radius", radius)?,
            inv_mass: 1.0 / positive("mass", mass)?,
        };
        Ok(body)
    }

    /// A fixed sphere at rest (infinite mass).
    pub fn fixed(position: DVec3, radius: f64) -> Result<Self> {
        Ok(Self {
            position: finite_vec("position", position)?,
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
            radius: positive("radius", radius)?,
            inv_mass: 0.0,
        })
    }

    /// The same body with another velocity.
    pub fn with_velocity(mut self, velocity: DVec3) -> Self {
        self.velocity = velocity;
        self
    }

    /// The same body with another angular velocity.
    pub fn with_angular_velocity(mut self, angular_velocity: DVec3) -> Self {
        self.angular_velocity = angular_velocity;
        self
    }

    /// Whether the body has infinite mass.
    pub fn is_fixed(&self) -> bool {
        self.inv_mass == 0.0
    }

    /// Mass (kg); `f64::INFINITY` for a fixed body.
    pub fn mass(&self) -> f64 {
        if self.is_fixed() {
            f64::INFINITY
        } else {
            1.0 / self.inv_mass
        }
    }

    /// Checks a body whose fields were set directly.
    pub fn validate(&self) -> Result<()> {
        finite_vec("position", self.position)?;
        finite_vec("velocity", self.velocity)?;
        finite_vec("angular_velocity", self.angular_velocity)?;
        positive("radius", self.radius)?;
        non_negative("inv_mass", self.inv_mass)?;
        Ok(())
    }
}

/// An infinite rigid plane (a wall or floor) with a prescribed velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Plane {
    /// Any point on the plane (m).
    pub point: DVec3,
    /// Unit normal pointing out of the solid, towards the spheres it can touch.
    pub normal: DVec3,
    /// Velocity of the plane (m/s).
    pub velocity: DVec3,
}

impl Plane {
    /// A plane at rest through `point`; `normal` is normalised and must be finite and non-zero.
    pub fn new(point: DVec3, normal: DVec3) -> Result<Self> {
        finite_vec("point", point)?;
        let length = normal.length();
        if !(length.is_finite() && length > 0.0) {
            return Err(ContactError::BadVector {
                parameter: "normal",
                value: normal.to_array(),
                valid: "finite and non-zero",
            });
        }
        Ok(Self {
            point,
            normal: normal / length,
            velocity: DVec3::ZERO,
        })
    }

    /// The same plane moving with `velocity`.
    pub fn with_velocity(mut self, velocity: DVec3) -> Self {
        self.velocity = velocity;
        self
    }
}

/// Everything a law needs to know about one touching pair, computed once per pair per step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// Overlap δ > 0 (m).
    pub overlap: f64,
    /// Rate of overlap dδ/dt (m/s): positive while the bodies approach.
    pub overlap_rate: f64,
    /// Unit normal from body 2 towards body 1.
    pub normal: DVec3,
    /// Contact point, mid-overlap (m).
    pub point: DVec3,
    /// Contact point relative to the centre of body 1 (m).
    pub branch1: DVec3,
    /// Contact point relative to the centre of body 2 (m); zero for a plane.
    pub branch2: DVec3,
    /// Velocity of body 1 relative to body 2 at the contact point (m/s).
    pub relative_velocity: DVec3,
    /// Tangential part of `relative_velocity` (m/s).
    pub tangential_velocity: DVec3,
    /// ω1 − ω2 (rad/s).
    pub relative_angular_velocity: DVec3,
    /// ½ (ω1 + ω2) · n: the rate at which the pair turns the tangent plane about the normal (rad/s).
    pub mean_spin_normal: f64,
    /// R* = r1 r2 / (r1 + r2), or r1 against a plane (m).
    pub effective_radius: f64,
    /// m* = m1 m2 / (m1 + m2), or the mobile body's own mass against a fixed one (kg).
    pub effective_mass: f64,
    /// Radius of body 1 (m).
    pub radius1: f64,
    /// Radius of body 2 (m); infinite for a plane.
    pub radius2: f64,
    /// Inverse mass of body 1 (1/kg).
    pub inv_mass1: f64,
    /// Inverse mass of body 2 (1/kg); 0 when fixed.
    pub inv_mass2: f64,
}

/// The masses of a pair as the dashpots see them: the contact's effective mass and whether the
/// partner is fixed. All contacts of one body with the fixed bed share them, so a law's
/// coefficients that depend on nothing else ([`crate::ContactLaw::coefficients`]) are worked out
/// once for all of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairMasses {
    /// m* = m1 m2/(m1 + m2), or the mobile body's mass against a fixed one (kg).
    pub effective_mass: f64,
    /// Whether body 2 is fixed.
    pub partner_fixed: bool,
}

impl PairMasses {
    /// The masses of a contact.
    #[inline(always)]
    pub fn of(kin: &Kinematics) -> Self {
        Self {
            effective_mass: kin.effective_mass,
            partner_fixed: kin.partner_fixed(),
        }
    }

    /// A mobile body of inverse mass `inv_mass` (1/kg) against a fixed partner: the same numbers
    /// as [`PairMasses::of`] a [`Kinematics::sphere_fixed`] contact.
    #[inline(always)]
    pub fn against_fixed(inv_mass: f64) -> Self {
        Self {
            effective_mass: 1.0 / inv_mass,
            partner_fixed: true,
        }
    }
}

/// Where two spheres touch: the overlap and the unit normal, the part of a contact that needs a
/// square root and a division.
///
/// It is apart from the rest of [`Kinematics`] so an engine can compute it for all of a body's
/// candidates in one pass, where those long operations of the candidates overlap in time, and
/// only then evaluate the laws (see `entrain-dem`'s bed contacts).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Touch {
    /// Overlap δ > 0 (m).
    pub overlap: f64,
    /// Unit normal from sphere 2 towards sphere 1.
    pub normal: DVec3,
}

impl Touch {
    /// The touch of sphere 1 (centre, radius) with sphere 2, or `None` when they do not overlap
    /// or a centre is not finite. Fails when the centres coincide.
    #[inline(always)]
    pub fn spheres(
        centre1: DVec3,
        radius1: f64,
        centre2: DVec3,
        radius2: f64,
    ) -> Result<Option<Self>> {
        let probe = Probe::spheres(centre1, radius1, centre2, radius2);
        if probe.coincident() {
            return Err(ContactError::CoincidentCentres);
        }
        Ok(probe.touching().then_some(probe.touch))
    }
}

/// A [`Touch`] computed without a branch, whatever the distance, with what decides whether it
/// is one: for a pass over many candidates, where nothing should wait on the geometry.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Probe {
    /// Squared distance of the centres (m²).
    pub distance2: f64,
    /// Sum of the radii (m).
    pub reach: f64,
    /// The touch, meaningful only when [`Probe::touching`].
    pub touch: Touch,
}

impl Probe {
    /// Probes sphere 1 (centre, radius) against sphere 2.
    #[inline(always)]
    pub fn spheres(centre1: DVec3, radius1: f64, centre2: DVec3, radius2: f64) -> Self {
        let d = centre1 - centre2;
        let distance2 = d.length_squared();
        // √ and 1/x side by side rather than one after the other: the contact's whole chain
        // of dependent operations starts here, and 1/|d| = |d|/|d|² needs no 1/√.
        let dist = distance2.sqrt();
        let reach = radius1 + radius2;
        Self {
            distance2,
            reach,
            touch: Touch {
                overlap: reach - dist,
                normal: d * (dist * (1.0 / distance2)),
            },
        }
    }

    /// Whether the spheres overlap, from squared distances (it does not wait for the root);
    /// false for a non-finite centre (NaN compares false) and for coincident centres.
    #[inline(always)]
    pub fn touching(&self) -> bool {
        self.distance2 < self.reach * self.reach && self.distance2 > 0.0
    }

    /// Whether the centres coincide (no normal exists).
    #[inline(always)]
    pub fn coincident(&self) -> bool {
        self.distance2 == 0.0
    }
}

impl Kinematics {
    /// The contact of two spheres, or `None` when they do not overlap.
    ///
    /// Fails when both are fixed or when their centres coincide.
    #[inline(always)]
    pub fn sphere_sphere(a: &Body, b: &Body) -> Result<Option<Self>> {
        if a.inv_mass == 0.0 && b.inv_mass == 0.0 {
            return Err(ContactError::BothFixed);
        }
        Ok(Touch::spheres(a.position, a.radius, b.position, b.radius)?
            .map(|t| Self::sphere_sphere_at(a, b, &t)))
    }

    /// The contact of two spheres from their [`Touch`] (which must be theirs).
    #[inline(always)]
    pub fn sphere_sphere_at(a: &Body, b: &Body, touch: &Touch) -> Self {
        let Touch { overlap, normal } = *touch;
        let branch1 = -(a.radius - 0.5 * overlap) * normal;
        let branch2 = (b.radius - 0.5 * overlap) * normal;
        let v1 = a.velocity + a.angular_velocity.cross(branch1);
        let v2 = b.velocity + b.angular_velocity.cross(branch2);
        let relative_velocity = v1 - v2;
        // Spin adds nothing along n (the branches are parallel to it), so the overlap rate comes
        // from the centres alone: exact, a frictionless law never computes the spin terms (they
        // are dead code once inlined), and the tangential part needs no second dot product.
        let overlap_rate = -(a.velocity - b.velocity).dot(normal);
        Self {
            overlap,
            overlap_rate,
            normal,
            point: a.position + branch1,
            branch1,
            branch2,
            relative_velocity,
            tangential_velocity: relative_velocity + overlap_rate * normal,
            relative_angular_velocity: a.angular_velocity - b.angular_velocity,
            mean_spin_normal: (0.5 * (a.angular_velocity + b.angular_velocity)).dot(normal),
            effective_radius: a.radius * b.radius / (a.radius + b.radius),
            effective_mass: 1.0 / (a.inv_mass + b.inv_mass),
            radius1: a.radius,
            radius2: b.radius,
            inv_mass1: a.inv_mass,
            inv_mass2: b.inv_mass,
        }
    }

    /// The contact of a mobile sphere (body 1) with a fixed sphere at rest (body 2: `centre`,
    /// `radius`), or `None` when they do not overlap: the same numbers as [`Self::sphere_sphere`]
    /// with a fixed body, in about half the instructions (IEEE arithmetic cannot drop `x + 0·y`
    /// terms by itself, so the resting partner gets its own path).
    ///
    /// Fails when the sphere is fixed or when the centres coincide.
    #[inline(always)]
    pub fn sphere_fixed(a: &Body, centre: DVec3, radius: f64) -> Result<Option<Self>> {
        if a.inv_mass == 0.0 {
            return Err(ContactError::BothFixed);
        }
        Ok(Touch::spheres(a.position, a.radius, centre, radius)?
            .map(|t| Self::sphere_fixed_at(a, radius, &t)))
    }

    /// The contact of a mobile sphere with a fixed sphere at rest of `radius`, from their
    /// [`Touch`] (which must be theirs; `a` must be mobile).
    #[inline(always)]
    pub fn sphere_fixed_at(a: &Body, radius: f64, touch: &Touch) -> Self {
        let Touch { overlap, normal } = *touch;
        let branch1 = -(a.radius - 0.5 * overlap) * normal;
        let branch2 = (radius - 0.5 * overlap) * normal;
        let relative_velocity = a.velocity + a.angular_velocity.cross(branch1);
        // As in `sphere_sphere_at`: the spin adds nothing along n.
        let overlap_rate = -a.velocity.dot(normal);
        Self {
            overlap,
            overlap_rate,
            normal,
            point: a.position + branch1,
            branch1,
            branch2,
            relative_velocity,
            tangential_velocity: relative_velocity + overlap_rate * normal,
            relative_angular_velocity: a.angular_velocity,
            // Halving ω first is exact and takes a multiplication off the contact's chain.
            mean_spin_normal: (0.5 * a.angular_velocity).dot(normal),
            effective_radius: a.radius * radius / (a.radius + radius),
            effective_mass: 1.0 / a.inv_mass,
            radius1: a.radius,
            radius2: radius,
            inv_mass1: a.inv_mass,
            inv_mass2: 0.0,
        }
    }

    /// The contact of a sphere (body 1) with a plane (body 2), or `None` when they do not overlap.
    ///
    /// Fails when the sphere is fixed.
    #[inline]
    pub fn sphere_plane(sphere: &Body, plane: &Plane) -> Result<Option<Self>> {
        if sphere.inv_mass == 0.0 {
            return Err(ContactError::BothFixed);
        }
        let normal = plane.normal;
        let height = (sphere.position - plane.point).dot(normal);
        let overlap = sphere.radius - height;
        if overlap.is_nan() || overlap <= 0.0 {
            return Ok(None);
        }
        let branch1 = -(sphere.radius - 0.5 * overlap) * normal;
        let v1 = sphere.velocity + sphere.angular_velocity.cross(branch1);
        let relative_velocity = v1 - plane.velocity;
        // As in `sphere_sphere_at`: the spin adds nothing along n.
        let overlap_rate = -(sphere.velocity - plane.velocity).dot(normal);
        Ok(Some(Self {
            overlap,
            overlap_rate,
            normal,
            point: sphere.position + branch1,
            branch1,
            branch2: DVec3::ZERO,
            relative_velocity,
            tangential_velocity: relative_velocity + overlap_rate * normal,
            relative_angular_velocity: sphere.angular_velocity,
            mean_spin_normal: (0.5 * sphere.angular_velocity).dot(normal),
            effective_radius: sphere.radius,
            effective_mass: 1.0 / sphere.inv_mass,
            radius1: sphere.radius,
            radius2: f64::INFINITY,
            inv_mass1: sphere.inv_mass,
            inv_mass2: 0.0,
        }))
    }

    /// Whether body 2 is fixed (infinite mass).
    #[inline]
    pub fn partner_fixed(&self) -> bool {
        self.inv_mass2 == 0.0
    }

    /// Equivalent rolling inertia I_r = [1/(I1 + m1 r1²) + 1/(I2 + m2 r2²)]⁻¹ for solid spheres
    /// (I = 0.4 m r²), as Ai et al. (2011, Powder Technol. 206:269) use for rolling damping (kg m²).
    #[inline]
    pub fn rolling_inertia(&self) -> f64 {
        let part = |inv_mass: f64, radius: f64| {
            if inv_mass == 0.0 || radius.is_infinite() {
                0.0
            } else {
                inv_mass / (1.4 * radius * radius)
            }
        };
        1.0 / (part(self.inv_mass1, self.radius1) + part(self.inv_mass2, self.radius2))
    }
}
