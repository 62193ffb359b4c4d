//! A virtual drop test: integrate one impact of two bodies under a law and measure what came out.
//!
//! For calibrating a law (does it give the restitution and contact time you asked for at your step?)
//! and as the small two-body integrator of this crate's analytic tests. Velocity Verlet on the
//! translation and spin of solid spheres (I = 0.4 m r²), the law evaluated at half-step velocities as
//! DEM codes do; the touch and the separation are located by linear interpolation within the step.

use glam::DVec3;

use crate::error::{ContactError, Result, positive};
use crate::kinematics::{Body, Kinematics, Plane};
use crate::law::ContactLaw;

/// What is measured of one impact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impact {
    /// Rebound normal speed over approach normal speed.
    pub restitution: f64,
    /// From first touch to the end of the force (s), start and overlap end interpolated.
    pub contact_time: f64,
    /// Largest overlap seen (m).
    pub max_overlap: f64,
    /// Largest normal force seen (N).
    pub max_force: f64,
    /// Body 1 after the impact.
    pub body1: Body,
    /// Body 2 after the impact; for a plane, a fixed body at the plane's point.
    pub body2: Body,
    /// Energy the law reported dissipated (J).
    pub dissipated: f64,
}

/// The partner of body 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Partner {
    /// Another sphere (mobile or fixed).
    Sphere(Body),
    /// A plane.
    Plane(Plane),
}

fn inertia_inv(b: &Body) -> f64 {
    // Solid sphere: I = 0.4 m r².
    if b.inv_mass == 0.0 {
        0.0
    } else {
        b.inv_mass / (0.4 * b.radius * b.radius)
    }
}

fn gap(a: &Body, p: &Partner) -> f64 {
    match p {
        Partner::Sphere(b) => (a.position - b.position).length() - a.radius - b.radius,
        Partner::Plane(pl) => (a.position - pl.point).dot(pl.normal) - a.radius,
    }
}

fn kinematics(a: &Body, p: &Partner) -> Result<Option<Kinematics>> {
    match p {
        Partner::Sphere(b) => Kinematics::sphere_sphere(a, b),
        Partner::Plane(pl) => Kinematics::sphere_plane(a, pl),
    }
}

/// Integrates an impact of body 1 on `partner` with step `dt` (s) until the bodies separate, for at
/// most `max_steps` steps.
///
/// The restitution is that of the normal relative velocity along the line of centres at the start.
/// Fails when the bodies do not approach, the step is not positive, or the contact outlasts
/// `max_steps` (a grain that never rebounds).
pub fn impact<L: ContactLaw>(
    law: &L,
    mut a: Body,
    mut partner: Partner,
    dt: f64,
    max_steps: u64,
) -> Result<Impact> {
    positive("time step", dt)?;
    let normal0 = match &partner {
        Partner::Sphere(b) => (a.position - b.position).normalize(),
        Partner::Plane(pl) => pl.normal,
    };
    let rel_v = |a: &Body, p: &Partner| match p {
        Partner::Sphere(b) => a.velocity - b.velocity,
        Partner::Plane(pl) => a.velocity - pl.velocity,
    };
    let v_in = rel_v(&a, &partner).dot(normal0);
    if v_in.is_nan() || v_in >= 0.0 {
        return Err(ContactError::OutOfRange {
            parameter: "approach speed",
            value: -v_in,
            valid: "> 0 along the line of centres (the bodies must approach)",
        });
    }
    let mut state = L::State::default();
    let (mut f1, mut t1, mut f2, mut t2) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
    let mut t = 0.0;
    let mut start: Option<f64> = None;
    let mut end: Option<f64> = None;
    let mut max_overlap = 0.0_f64;
    let mut max_force = 0.0_f64;
    let mut dissipated = 0.0;
    let mut force_ended = false;
    let mut g_prev = gap(&a, &partner);
    for _ in 0..max_steps {
        // Half kick, drift.
        a.velocity += 0.5 * dt * f1 * a.inv_mass;
        a.angular_velocity += 0.5 * dt * t1 * inertia_inv(&a);
        a.position += dt * a.velocity;
        match &mut partner {
            Partner::Sphere(b) => {
                b.velocity += 0.5 * dt * f2 * b.inv_mass;
                b.angular_velocity += 0.5 * dt * t2 * inertia_inv(b);
                b.position += dt * b.velocity;
            }
            Partner::Plane(pl) => pl.point += dt * pl.velocity,
        }
        t += dt;
        let g = gap(&a, &partner);
        if start.is_none() && g < 0.0 {
            start = Some(t - dt * g / (g - g_prev));
        }
        (f1, t1, f2, t2) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
        if let Some(kin) = kinematics(&a, &partner)? {
            let out = law.evaluate(&kin, &mut state, dt);
            f1 = out.force;
            t1 = out.torque1;
            f2 = -out.force;
            t2 = out.torque2;
            max_overlap = max_overlap.max(kin.overlap);
            max_force = max_force.max(out.normal.magnitude);
            dissipated += out.dissipation.total();
            if start.is_some() && end.is_none() && !force_ended && out.normal.magnitude == 0.0 {
                // Tension cut-off: the force has ended while the bodies still overlap.
                end = Some(t);
                force_ended = true;
            }
        } else if let Some(start) = start {
            let end = end.unwrap_or(t - dt * g / (g - g_prev));
            // Second half kick is not needed: no force any more; separated.
            let v_out = rel_v(&a, &partner).dot(normal0);
            let body2 = match partner {
                Partner::Sphere(b) => b,
                Partner::Plane(pl) => Body {
                    position: pl.point,
                    velocity: pl.velocity,
                    angular_velocity: DVec3::ZERO,
                    radius: f64::INFINITY,
                    inv_mass: 0.0,
                },
            };
            return Ok(Impact {
                restitution: v_out / -v_in,
                contact_time: end - start,
                max_overlap,
                max_force,
                body1: a,
                body2,
                dissipated,
            });
        }
        g_prev = g;
        a.velocity += 0.5 * dt * f1 * a.inv_mass;
        a.angular_velocity += 0.5 * dt * t1 * inertia_inv(&a);
        if let Partner::Sphere(b) = &mut partner {
            b.velocity += 0.5 * dt * f2 * b.inv_mass;
            b.angular_velocity += 0.5 * dt * t2 * inertia_inv(b);
        }
    }
    Err(ContactError::OutOfRange {
        parameter: "max_steps",
        value: max_steps as f64,
        valid: "enough steps for the bodies to separate",
    })
}
