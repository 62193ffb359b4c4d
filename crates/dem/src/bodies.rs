//! The mobile bodies as structure of arrays — what the integrator moves and every contact stage
//! reads — and the loads one evaluation leaves on them.

use entrain_contact::{Body, ContactOutput};
use glam::{DQuat, DVec3};

/// The loads on one body from one evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Load {
    pub force: DVec3,
    pub torque: DVec3,
    pub viscous_force: DVec3,
    pub viscous_torque: DVec3,
    pub slip: f64,
    /// The largest (|F_t| / (μ |F_n|))² of the body's contacts, while the friction is watched.
    pub friction: f64,
}

impl Load {
    /// Adds one contact's loads; the energy account's parts only when `TRACK`, so without it the
    /// law's dashpot and slip bookkeeping is dead code and compiles away.
    #[inline(always)]
    pub fn add<const TRACK: bool>(&mut self, out: &ContactOutput) {
        self.force += out.force;
        self.torque += out.torque1;
        if TRACK {
            self.viscous_force += out.viscous_force;
            self.viscous_torque += out.viscous_torque1;
            self.slip += out.dissipation.slip();
        }
    }

    /// Notes one contact's friction ratio, squared: |F_t|² over (μ F_n)², with F_n the whole
    /// normal force (`inv_mu2` = 1/μ²; 0 for a frictionless law). A contact with no tangential
    /// force counts 0 whatever its normal force; one with a tangential force and none pressing
    /// counts ∞.
    #[inline(always)]
    pub fn note_friction(&mut self, out: &ContactOutput, inv_mu2: f64) {
        let t2 = out.tangential.length_squared();
        if t2 > 0.0 {
            let n = out.normal.magnitude;
            self.friction = self.friction.max(t2 * inv_mu2 / (n * n));
        }
    }
}

/// The mobile bodies: one array per quantity, indexed by body.
#[derive(Debug, Clone, Default)]
pub(crate) struct Bodies {
    pub position: Vec<DVec3>,
    pub velocity: Vec<DVec3>,
    pub angular_velocity: Vec<DVec3>,
    /// Integrated only while `track_orientation`: no force on a sphere depends on it.
    pub orientation: Vec<DQuat>,
    pub radius: Vec<f64>,
    pub inv_mass: Vec<f64>,
    pub inv_inertia: Vec<f64>,
    /// The loads of the last evaluation, external forces included.
    pub load: Vec<Load>,
    pub track_orientation: bool,
}

impl Bodies {
    /// Adds a solid sphere at rest; returns its index.
    pub fn push(&mut self, position: DVec3, radius: f64, density: f64) -> usize {
        let mass = density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        self.position.push(position);
        self.velocity.push(DVec3::ZERO);
        self.angular_velocity.push(DVec3::ZERO);
        self.orientation.push(DQuat::IDENTITY);
        self.radius.push(radius);
        self.inv_mass.push(1.0 / mass);
        self.inv_inertia.push(1.0 / (0.4 * mass * radius * radius));
        self.load.push(Load::default());
        self.position.len() - 1
    }

    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Body i as the contact kinematics see it.
    #[inline]
    pub fn body(&self, i: usize) -> Body {
        self.kin().body(i)
    }

    /// What the contact stages read, borrowed apart from the loads they write.
    #[inline]
    pub fn split(&mut self) -> (Kin<'_>, &mut Vec<Load>) {
        let kin = Kin {
            position: &self.position,
            velocity: &self.velocity,
            angular_velocity: &self.angular_velocity,
            radius: &self.radius,
            inv_mass: &self.inv_mass,
        };
        (kin, &mut self.load)
    }

    /// What the contact stages read.
    #[inline]
    pub fn kin(&self) -> Kin<'_> {
        Kin {
            position: &self.position,
            velocity: &self.velocity,
            angular_velocity: &self.angular_velocity,
            radius: &self.radius,
            inv_mass: &self.inv_mass,
        }
    }

    /// Switches the orientation integration; switched on, orientations count from now.
    pub fn track_orientation(&mut self, on: bool) {
        if on && !self.track_orientation {
            self.orientation
                .iter_mut()
                .for_each(|q| *q = DQuat::IDENTITY);
        }
        self.track_orientation = on;
    }

    /// Heap bytes held.
    pub fn heap_bytes(&self) -> usize {
        self.position.capacity() * 24
            + self.velocity.capacity() * 24
            + self.angular_velocity.capacity() * 24
            + self.orientation.capacity() * 32
            + self.load.capacity() * std::mem::size_of::<Load>()
            + 8 * (self.radius.capacity() + self.inv_mass.capacity() + self.inv_inertia.capacity())
    }
}

/// The state the contact laws read, shared by every thread of an evaluation.
#[derive(Clone, Copy)]
pub(crate) struct Kin<'a> {
    position: &'a [DVec3],
    velocity: &'a [DVec3],
    angular_velocity: &'a [DVec3],
    radius: &'a [f64],
    inv_mass: &'a [f64],
}

impl<'a> Kin<'a> {
    #[inline]
    pub fn body(&self, i: usize) -> Body {
        Body {
            position: self.position[i],
            velocity: self.velocity[i],
            angular_velocity: self.angular_velocity[i],
            radius: self.radius[i],
            inv_mass: self.inv_mass[i],
        }
    }

    pub fn position(&self) -> &'a [DVec3] {
        self.position
    }

    pub fn radius(&self) -> &'a [f64] {
        self.radius
    }
}
