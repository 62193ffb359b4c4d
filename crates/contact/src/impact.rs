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

/// Forces and torques on the two bodies from the last evaluation of the law.
#[derive(Clone, Copy)]
struct Loads {
    f1: DVec3,
    t1: DVec3,
    f2: DVec3,
    t2: DVec3,
}

impl Loads {
    const ZERO: Loads = Loads {
        f1: DVec3::ZERO,
        t1: DVec3::ZERO,
        f2: DVec3::ZERO,
        t2: DVec3::ZERO,
    };
}

/// Half a velocity-Verlet kick of a body by force `f` and torque `t`.
fn half_kick(b: &mut Body, f: DVec3, t: DVec3, dt: f64) {
    b.velocity += 0.5 * dt * f * b.inv_mass;
    b.angular_velocity += 0.5 * dt * t * inertia_inv(b);
}

/// Velocity of body 1 relative to its partner.
fn relative_velocity(a: &Body, p: &Partner) -> DVec3 {
    match p {
        Partner::Sphere(b) => a.velocity - b.velocity,
        Partner::Plane(pl) => a.velocity - pl.velocity,
    }
}

/// The partner as a body, for [`Impact::body2`]: a plane becomes a fixed body at its point.
fn partner_body(p: Partner) -> Body {
    match p {
        Partner::Sphere(b) => b,
        Partner::Plane(pl) => Body {
            position: pl.point,
            velocity: pl.velocity,
            angular_velocity: DVec3::ZERO,
            radius: f64::INFINITY,
            inv_mass: 0.0,
        },
    }
}

/// What is measured while the impact runs.
struct Tally {
    start: Option<f64>,
    end: Option<f64>,
    max_overlap: f64,
    max_force: f64,
    dissipated: f64,
    force_ended: bool,
}

impl Tally {
    /// Evaluates the law on an overlapping pair at time `t`, records the peaks, the dissipation
    /// and the end of the force, and returns the loads for the next kick.
    fn evaluate<L: ContactLaw>(
        &mut self,
        law: &L,
        kin: &Kinematics,
        state: &mut L::State,
        dt: f64,
        t: f64,
    ) -> Loads {
        let out = law.evaluate(kin, state, dt);
        self.max_overlap = self.max_overlap.max(kin.overlap);
        self.max_force = self.max_force.max(out.normal.magnitude);
        self.dissipated += out.dissipation.total();
        if self.start.is_some()
            && self.end.is_none()
            && !self.force_ended
            && out.normal.magnitude == 0.0
        {
            // Tension cut-off: the force has ended while the bodies still overlap.
            self.end = Some(t);
            self.force_ended = true;
        }
        Loads {
            f1: out.force,
            t1: out.torque1,
            f2: -out.force,
            t2: out.torque2,
        }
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
    let v_in = relative_velocity(&a, &partner).dot(normal0);
    if v_in.is_nan() || v_in >= 0.0 {
        return Err(ContactError::OutOfRange {
            parameter: "approach speed",
            value: -v_in,
            valid: "> 0 along the line of centres (the bodies must approach)",
        });
    }
    let mut state = L::State::default();
    let mut loads = Loads::ZERO;
    let mut t = 0.0;
    let mut tally = Tally {
        start: None,
        end: None,
        max_overlap: 0.0,
        max_force: 0.0,
        dissipated: 0.0,
        force_ended: false,
    };
    let mut g_prev = gap(&a, &partner);
    for _ in 0..max_steps {
        // Half kick, drift.
        half_kick(&mut a, loads.f1, loads.t1, dt);
        a.position += dt * a.velocity;
        match &mut partner {
            Partner::Sphere(b) => {
                half_kick(b, loads.f2, loads.t2, dt);
                b.position += dt * b.velocity;
            }
            Partner::Plane(pl) => pl.point += dt * pl.velocity,
        }
        t += dt;
        let g = gap(&a, &partner);
        if tally.start.is_none() && g < 0.0 {
            tally.start = Some(t - dt * g / (g - g_prev));
        }
        loads = Loads::ZERO;
        if let Some(kin) = kinematics(&a, &partner)? {
            loads = tally.evaluate(law, &kin, &mut state, dt, t);
        } else if let Some(start) = tally.start {
            let end = tally.end.unwrap_or(t - dt * g / (g - g_prev));
            // Second half kick is not needed: no force any more; separated.
            let v_out = relative_velocity(&a, &partner).dot(normal0);
            return Ok(Impact {
                restitution: v_out / -v_in,
                contact_time: end - start,
                max_overlap: tally.max_overlap,
                max_force: tally.max_force,
                body1: a,
                body2: partner_body(partner),
                dissipated: tally.dissipated,
            });
        }
        g_prev = g;
        half_kick(&mut a, loads.f1, loads.t1, dt);
        if let Partner::Sphere(b) = &mut partner {
            half_kick(b, loads.f2, loads.t2, dt);
        }
    }
    Err(ContactError::OutOfRange {
        parameter: "max_steps",
        value: max_steps as f64,
        valid: "enough steps for the bodies to separate",
    })
}
