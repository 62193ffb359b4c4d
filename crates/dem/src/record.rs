//! Recorders, switched on per run: each costs one branch per step when off.

use glam::DVec3;

/// What to record during a run.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Recorders {
    /// Sample the trajectory of these bodies (empty: all) every this many seconds.
    pub trajectory: Option<f64>,
    /// Bodies for the trajectory (empty: all).
    pub bodies: Vec<usize>,
    /// Sample the energy account every this many seconds (needs the energy account on).
    pub energies: Option<f64>,
    /// Record contact open/close events.
    pub contacts: bool,
}

/// One trajectory sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySample {
    /// Time from the start of the run (s).
    pub time: f64,
    /// The body.
    pub body: usize,
    /// Centre (m).
    pub position: DVec3,
    /// Velocity (m/s).
    pub velocity: DVec3,
    /// Angular velocity (rad/s).
    pub angular_velocity: DVec3,
    /// Sum of the contact forces on the body (N): the loads of the last evaluation without the
    /// external forces (and without gravity).
    pub contact_force: DVec3,
}

/// One sample of the energy account (J); the balance is their signed sum with the initial
/// mechanical energy.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnergySample {
    /// Time from the start of the run (s).
    pub time: f64,
    /// Translational kinetic energy.
    pub kinetic_translational: f64,
    /// Rotational kinetic energy.
    pub kinetic_rotational: f64,
    /// Potential energy −m g · x (zero at the origin).
    pub potential: f64,
    /// Elastic energy stored in contacts.
    pub stored: f64,
    /// Cumulative dashpot dissipation.
    pub viscous: f64,
    /// Cumulative Coulomb-slip and plastic-rolling dissipation.
    pub friction: f64,
    /// Cumulative work of the external forces.
    pub external_work: f64,
    /// Balance residual: initial + work − (kinetic + potential + stored) − dissipated.
    pub residual: f64,
}

/// The partner of a contact event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Partner {
    /// A fixed sphere of the bed.
    Fixed(u32),
    /// Another mobile body.
    Mobile(u32),
    /// A wall.
    Wall(u32),
}

/// A contact opened or closed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEvent {
    /// Time from the start of the run (s).
    pub time: f64,
    /// The mobile body.
    pub body: usize,
    /// What it touched.
    pub partner: Partner,
    /// `true` when the contact opened, `false` when it closed.
    pub opened: bool,
}

/// Everything recorded in a run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Records {
    /// Trajectory samples, in time order.
    pub trajectory: Vec<TrajectorySample>,
    /// Energy samples, in time order.
    pub energies: Vec<EnergySample>,
    /// Contact events, in time order (bodies in index order within a step).
    pub contacts: Vec<ContactEvent>,
}
