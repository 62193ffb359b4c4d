//! The engine: state, neighbour search, forces, integration, the energy account, the stability
//! limit, runs with stop conditions and recorders.

use entrain_contact::{Body, ContactLaw, ContactOutput, Kinematics, Probe, StepModes, Touch};
use entrain_pivot::Forcing;
use glam::{DQuat, DVec3};
use rayon::prelude::*;

use crate::control::{
    Goal, Outcome, RunControl, Scheme, StepLimit, Stop, StopReason, TimeStep, Watch,
};
use crate::pairs::PairList;
use crate::record::{ContactEvent, EnergySample, Partner, Records, TrajectorySample};
use crate::{DemError, FixedSpheres, Wall};

/// Contact keys at or above this tag are walls (fixed sphere indices stay below 2³¹).
const WALL_TAG: u32 = 1 << 31;
/// Below this many mobile bodies (or pairs) a step runs on the calling thread: the per-body
/// arithmetic is the same either way, so results do not depend on it.
const PARALLEL_MIN: usize = 512;
/// Fixed-sphere candidates whose touches are found in one pass before their laws run.
const CHUNK: usize = 4;
/// Steps between two checks of the energy balance for growth.
const ENERGY_CHECK_EVERY: u64 = 128;

/// An external force on one body: a direction and a force history (N) along it.
#[derive(Debug, Clone)]
pub struct ExternalForce {
    /// The body it acts on.
    pub body: usize,
    /// Unit direction.
    pub direction: DVec3,
    /// F(t) along the direction; `t` counts from `start`.
    pub history: Forcing,
    /// When the history starts (s).
    pub start: f64,
}

impl ExternalForce {
    /// When the force is over for good (s, engine time).
    pub fn end(&self) -> f64 {
        self.start + self.history.end()
    }
}

/// Cumulative energy account of a run (J); see [`Engine::energy_balance`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyAccount {
    /// Work of the external forces (the scheme's own quadrature of F · dx).
    pub external_work: f64,
    /// Energy taken by dashpots (velocity Verlet: trapezoid rule on the drifts, second order).
    pub viscous: f64,
    /// Energy taken by Coulomb slip and plastic rolling (exact for each step's displacement).
    pub slip: f64,
}

/// The loads on one body from one evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Load {
    force: DVec3,
    torque: DVec3,
    viscous_force: DVec3,
    viscous_torque: DVec3,
    slip: f64,
}

impl Load {
    /// Adds one contact's loads; the energy account's parts only when `TRACK`, so without it the
    /// law's dashpot and slip bookkeeping is dead code and compiles away.
    #[inline(always)]
    fn add<const TRACK: bool>(&mut self, out: &ContactOutput) {
        self.force += out.force;
        self.torque += out.torque1;
        if TRACK {
            self.viscous_force += out.viscous_force;
            self.viscous_torque += out.viscous_torque1;
            self.slip += out.dissipation.slip();
        }
    }
}

/// The work of one body's loads over its drift, and whether its state stayed finite.
#[derive(Debug, Clone, Copy, Default)]
struct DriftWork {
    viscous: f64,
    external: f64,
    finite: bool,
}

/// What one mobile pair gives its two bodies in one evaluation (kept compact: one per pair).
#[derive(Debug, Clone, Copy, Default)]
struct PairOut {
    force: DVec3,
    torque1: DVec3,
    torque2: DVec3,
    viscous_force: DVec3,
    viscous_torque1: DVec3,
    viscous_torque2: DVec3,
    slip: f64,
    was: bool,
    touching: bool,
}

/// A fixed sphere within reach + skin of a body, copied next to the history of their contact so
/// the step reads one contiguous record per candidate (no index into the bed, no history search).
#[derive(Debug, Clone, Copy)]
struct Near<S> {
    centre: DVec3,
    radius: f64,
    /// Index in the bed.
    index: u32,
    /// Whether the pair touched at the last evaluation, i.e. `state` is a live history.
    open: bool,
    state: S,
}

/// One body's contacts with the fixed bed and the walls.
#[derive(Debug, Clone, Default)]
struct BodyContacts<S> {
    /// Fixed spheres within reach + skin, with their contact histories.
    near: Vec<Near<S>>,
    /// Where the list was made.
    listed_at: DVec3,
    /// History of open wall contacts (key: WALL_TAG | wall).
    walls: Vec<(u32, S)>,
    /// Keys touching at the last evaluation (kept only while contact events are recorded).
    touching: Vec<u32>,
    /// Scratch for the keys touching now.
    now: Vec<u32>,
    /// Events of the last evaluation, drained in body order.
    events: Vec<(u32, bool)>,
}

impl<S: Copy + Default> Near<S> {
    /// The history of the contact: the stored one while open, a fresh one otherwise.
    fn live(&self) -> S {
        if self.open { self.state } else { S::default() }
    }
}

impl<S: Copy + Default> BodyContacts<S> {
    /// The history of the contact with wall `w`, a fresh one when it is not open.
    fn wall_state(&self, w: usize) -> S {
        let key = WALL_TAG | w as u32;
        self.walls
            .iter()
            .find(|(k, _)| *k == key)
            .map_or_else(S::default, |(_, s)| *s)
    }

    /// Open contacts that carry history.
    fn open_with_history(&self) -> usize {
        self.near.iter().filter(|n| n.open).count() + self.walls.len()
    }
}

/// What one evaluation needs to read.
struct Scene<'a, L> {
    law: &'a L,
    bed: &'a FixedSpheres,
    walls: &'a [Wall],
    dt: f64,
    /// The step the contact histories advance by: dt, or 0 on a re-evaluation.
    advance: f64,
    time: f64,
    skin: f64,
    events: bool,
}

/// The engine: mobile bodies (structure of arrays), the fixed bed, walls, one contact law.
#[derive(Debug, Clone)]
pub struct Engine<L: ContactLaw> {
    law: L,
    bed: FixedSpheres,
    walls: Vec<Wall>,
    gravity: DVec3,
    dt: f64,
    scheme: Scheme,
    time: f64,
    skin: f64,
    /// Whether the skin was set with [`Engine::set_skin`] (it then no longer follows the radii).
    skin_set: bool,
    // Mobile bodies.
    position: Vec<DVec3>,
    velocity: Vec<DVec3>,
    angular_velocity: Vec<DVec3>,
    orientation: Vec<DQuat>,
    load: Vec<Load>,
    external: Vec<DVec3>,
    last_drift: Vec<(DVec3, DVec3)>,
    radius: Vec<f64>,
    inv_mass: Vec<f64>,
    inv_inertia: Vec<f64>,
    contacts: Vec<BodyContacts<L::State>>,
    pairs: PairList<L::State>,
    pair_out: Vec<PairOut>,
    drift_work: Vec<DriftWork>,
    forcing: Vec<ExternalForce>,
    energy: EnergyAccount,
    track_energy: bool,
    track_orientation: bool,
    record_contacts: bool,
    events: Vec<ContactEvent>,
    evaluated: bool,
    // Energy-growth watch: the mechanical energy when the account started, the kinetic and
    // stored energy then (plus m g r per body), the potential energy then and the most released
    // since.
    energy_origin: Option<f64>,
    energy_scale: f64,
    energy_potential0: f64,
    energy_released: f64,
    steps: u64,
}

impl<L: ContactLaw> Engine<L> {
    /// An engine with a law, a bed, gravity (m/s²) and a time step (s), taken as given; use
    /// [`Engine::set_time_step`] to have it checked against the stability limit or derived.
    pub fn new(law: L, bed: FixedSpheres, gravity: DVec3, dt: f64) -> Self {
        let skin = 0.1 * bed.max_radius.max(1e-12);
        Self {
            law,
            bed,
            walls: vec![],
            gravity,
            dt,
            scheme: Scheme::VelocityVerlet,
            time: 0.0,
            skin,
            skin_set: false,
            position: vec![],
            velocity: vec![],
            angular_velocity: vec![],
            orientation: vec![],
            load: vec![],
            external: vec![],
            last_drift: vec![],
            radius: vec![],
            inv_mass: vec![],
            inv_inertia: vec![],
            contacts: vec![],
            pairs: PairList::default(),
            pair_out: vec![],
            drift_work: vec![],
            forcing: vec![],
            energy: EnergyAccount::default(),
            track_energy: true,
            track_orientation: false,
            record_contacts: false,
            events: vec![],
            evaluated: false,
            energy_origin: None,
            energy_scale: 0.0,
            energy_potential0: 0.0,
            energy_released: 0.0,
            steps: 0,
        }
    }

    /// Adds a solid sphere at rest; returns its index.
    pub fn add_sphere(&mut self, position: DVec3, radius: f64, density: f64) -> usize {
        let mass = density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        self.position.push(position);
        self.velocity.push(DVec3::ZERO);
        self.angular_velocity.push(DVec3::ZERO);
        self.orientation.push(DQuat::IDENTITY);
        self.load.push(Load::default());
        self.external.push(DVec3::ZERO);
        self.last_drift.push((DVec3::ZERO, DVec3::ZERO));
        self.radius.push(radius);
        self.inv_mass.push(1.0 / mass);
        self.inv_inertia.push(1.0 / (0.4 * mass * radius * radius));
        self.contacts.push(BodyContacts {
            listed_at: DVec3::splat(f64::INFINITY),
            ..BodyContacts::default()
        });
        // Mobile spheres may be larger than any bed sphere: the default skin follows the
        // largest, and every list made with the old reach is redone.
        if !self.skin_set && 0.1 * radius > self.skin {
            self.skin = 0.1 * radius;
            self.invalidate_lists();
        }
        self.evaluated = false;
        self.energy_origin = None;
        self.position.len() - 1
    }

    /// Adds a wall; returns its index.
    pub fn add_wall(&mut self, wall: Wall) -> usize {
        self.walls.push(wall);
        self.evaluated = false;
        self.energy_origin = None;
        self.walls.len() - 1
    }

    /// Sets the velocity of body i (m/s).
    pub fn set_velocity(&mut self, i: usize, v: DVec3) {
        self.velocity[i] = v;
        self.evaluated = false;
        self.energy_origin = None;
    }

    /// Sets the angular velocity of body i (rad/s).
    pub fn set_angular_velocity(&mut self, i: usize, w: DVec3) {
        self.angular_velocity[i] = w;
        self.evaluated = false;
        self.energy_origin = None;
    }

    /// Sets the position of body i (m).
    pub fn set_position(&mut self, i: usize, p: DVec3) {
        self.position[i] = p;
        self.evaluated = false;
        self.energy_origin = None;
    }

    /// Sets the Verlet skin (m, finite and > 0; by default 0.1 of the largest radius, bed or
    /// mobile, and it stays as set when larger spheres are added): how far
    /// beyond touching a pair is listed, so lists are rebuilt only after a body has moved half
    /// of it. It trades list rebuilds against candidates checked per step and never changes a
    /// result: open contacts keep their histories through a rebuild.
    pub fn set_skin(&mut self, skin: f64) -> Result<(), DemError> {
        if !(skin.is_finite() && skin > 0.0) {
            return Err(DemError::BadInput {
                field: "skin",
                value: skin,
                valid: "finite and > 0 m",
            });
        }
        self.skin = skin;
        self.skin_set = true;
        self.invalidate_lists();
        Ok(())
    }

    /// Has every neighbour list redone at the next evaluation (the reach has changed).
    fn invalidate_lists(&mut self) {
        for c in &mut self.contacts {
            c.listed_at = DVec3::splat(f64::INFINITY);
        }
        self.pairs.invalidate();
    }

    /// The Verlet skin (m).
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// Chooses the integration scheme.
    pub fn set_scheme(&mut self, scheme: Scheme) {
        self.scheme = scheme;
        self.evaluated = false;
        self.energy_origin = None;
    }

    /// The integration scheme.
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }

    /// Switches the energy account on or off (on by default); off, a step does none of its work.
    ///
    /// The growth check restarts from the state at the next check: work done while the account
    /// was off is in no balance, and must not read as energy created.
    pub fn track_energy(&mut self, on: bool) {
        if on != self.track_energy {
            self.energy_origin = None;
        }
        if on && !self.track_energy {
            // Loads evaluated without the account lack their dashpot parts, and the last drifts
            // are stale: evaluate afresh and start the trapezoid as at the start of a run.
            self.evaluated = false;
            self.last_drift
                .iter_mut()
                .for_each(|d| *d = (DVec3::ZERO, DVec3::ZERO));
        }
        self.track_energy = on;
    }

    /// Adds an external force.
    pub fn add_force(&mut self, force: ExternalForce) {
        self.forcing.push(force);
        self.evaluated = false;
        self.energy_origin = None;
    }

    /// Removes all external forces.
    pub fn clear_forces(&mut self) {
        self.forcing.clear();
        self.external.iter_mut().for_each(|e| *e = DVec3::ZERO);
        self.evaluated = false;
        self.energy_origin = None;
    }

    /// When the last external force ends (s, engine time; −∞ without any).
    pub fn forcing_end(&self) -> f64 {
        self.forcing
            .iter()
            .map(ExternalForce::end)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Gravity (m/s²).
    pub fn gravity(&self) -> DVec3 {
        self.gravity
    }

    /// Number of mobile bodies.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are no mobile bodies.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Centre of body i (m).
    pub fn position(&self, i: usize) -> DVec3 {
        self.position[i]
    }

    /// Velocity of body i (m/s).
    pub fn velocity(&self, i: usize) -> DVec3 {
        self.velocity[i]
    }

    /// Angular velocity of body i (rad/s).
    pub fn angular_velocity(&self, i: usize) -> DVec3 {
        self.angular_velocity[i]
    }

    /// Orientation of body i, while orientations are integrated ([`Engine::track_orientation`]):
    /// the turn since they were last switched on.
    pub fn orientation(&self, i: usize) -> Option<DQuat> {
        self.track_orientation.then(|| self.orientation[i])
    }

    /// Switches the integration of orientations on or off (off by default): no force on a
    /// sphere depends on its orientation, so a scene that does not record it skips the
    /// quaternion update and its normalisation in every step.
    pub fn track_orientation(&mut self, on: bool) {
        if on && !self.track_orientation {
            self.orientation
                .iter_mut()
                .for_each(|q| *q = DQuat::IDENTITY);
        }
        self.track_orientation = on;
    }

    /// Radius of body i (m).
    pub fn radius(&self, i: usize) -> f64 {
        self.radius[i]
    }

    /// Mass of body i (kg).
    pub fn mass(&self, i: usize) -> f64 {
        1.0 / self.inv_mass[i]
    }

    /// Contact force on body i at the last evaluation, external forces included (N).
    pub fn force(&self, i: usize) -> DVec3 {
        self.load[i].force
    }

    /// Open contacts of body i with fixed spheres and walls that carry history.
    pub fn contacts_with_history(&self, i: usize) -> usize {
        if L::HAS_HISTORY {
            self.contacts[i].open_with_history()
        } else {
            0
        }
    }

    /// Length of body i's candidate list.
    pub fn candidates(&self, i: usize) -> usize {
        self.contacts[i].near.len()
    }

    /// Mobile–mobile candidate pairs, and how many times the pair list was built.
    pub fn pair_stats(&self) -> (usize, u64) {
        (self.pairs.pairs.len(), self.pairs.rebuilds)
    }

    /// Heap bytes held for the mobile bodies, their contact lists and histories and the pair list.
    pub fn mobile_heap_bytes(&self) -> usize {
        let n = self.position.len();
        let soa = self.position.capacity() * 24
            + self.velocity.capacity() * 24
            + self.angular_velocity.capacity() * 24
            + self.orientation.capacity() * 32
            + self.load.capacity() * std::mem::size_of::<Load>()
            + self.external.capacity() * 24
            + self.last_drift.capacity() * 48
            + 8 * (self.radius.capacity() + self.inv_mass.capacity() + self.inv_inertia.capacity())
            + self.contacts.capacity() * std::mem::size_of::<BodyContacts<L::State>>();
        let lists: usize = self.contacts[..n]
            .iter()
            .map(|c| {
                c.near.capacity() * std::mem::size_of::<Near<L::State>>()
                    + c.walls.capacity() * std::mem::size_of::<(u32, L::State)>()
                    + 4 * (c.touching.capacity() + c.now.capacity())
                    + c.events.capacity() * 8
            })
            .sum();
        soa + lists
            + self.pairs.heap_bytes()
            + self.pair_out.capacity() * std::mem::size_of::<PairOut>()
    }

    /// Bytes of history kept per contact with a fixed sphere (0 for memoryless laws); it sits in
    /// the candidate's record, whose whole size is [`Engine::bytes_per_candidate`].
    pub fn bytes_per_contact_history() -> usize {
        std::mem::size_of::<L::State>()
    }

    /// Bytes of one fixed-sphere candidate record of a mobile body: the sphere's centre, radius
    /// and index, and the history of their contact.
    pub fn bytes_per_candidate() -> usize {
        std::mem::size_of::<Near<L::State>>()
    }

    /// The cumulative energy account.
    pub fn energy(&self) -> EnergyAccount {
        self.energy
    }

    #[inline]
    fn body(&self, i: usize) -> Body {
        body_of(
            &self.position,
            &self.velocity,
            &self.angular_velocity,
            &self.radius,
            &self.inv_mass,
            i,
        )
    }

    /// Every contact open now, as (body, partner, kinematics, history).
    fn for_each_contact(
        &self,
        mut visit: impl FnMut(usize, Option<usize>, &Kinematics, &L::State),
    ) {
        for i in 0..self.position.len() {
            let a = self.body(i);
            let c = &self.contacts[i];
            for n in &c.near {
                if let Ok(Some(kin)) = Kinematics::sphere_fixed(&a, n.centre, n.radius) {
                    visit(i, None, &kin, &n.live());
                }
            }
            for (w, wall) in self.walls.iter().enumerate() {
                if let Ok(Some(kin)) = wall.contact(&a) {
                    visit(i, None, &kin, &c.wall_state(w));
                }
            }
        }
        for (p, s) in self.pairs.pairs.iter().zip(&self.pairs.state) {
            let (i, j) = (p[0] as usize, p[1] as usize);
            if let Ok(Some(kin)) = Kinematics::sphere_sphere(&self.body(i), &self.body(j)) {
                visit(i, Some(j), &kin, &s.unwrap_or_default());
            }
        }
    }

    /// Kinetic energy of body i plus the energy stored in its contacts (J).
    pub fn body_energy(&self, i: usize) -> f64 {
        let kinetic = 0.5 * self.velocity[i].length_squared() / self.inv_mass[i]
            + 0.5 * self.angular_velocity[i].length_squared() / self.inv_inertia[i];
        let mut stored = 0.0;
        let a = self.body(i);
        let c = &self.contacts[i];
        for n in &c.near {
            if let Ok(Some(kin)) = Kinematics::sphere_fixed(&a, n.centre, n.radius) {
                stored += self.law.stored_energy(&kin, &n.live());
            }
        }
        for (w, wall) in self.walls.iter().enumerate() {
            if let Ok(Some(kin)) = wall.contact(&a) {
                stored += self.law.stored_energy(&kin, &c.wall_state(w));
            }
        }
        for (p, s) in self.pairs.pairs.iter().zip(&self.pairs.state) {
            if p[0] as usize == i || p[1] as usize == i {
                let (x, y) = (self.body(p[0] as usize), self.body(p[1] as usize));
                if let Ok(Some(kin)) = Kinematics::sphere_sphere(&x, &y) {
                    stored += self.law.stored_energy(&kin, &s.unwrap_or_default());
                }
            }
        }
        kinetic + stored
    }

    /// The parts of the mechanical energy (J): translational and rotational kinetic, potential
    /// (−m g · x) and stored in contacts.
    pub fn energy_parts(&self) -> (f64, f64, f64, f64) {
        let (mut kt, mut kr, mut u) = (0.0, 0.0, 0.0);
        for i in 0..self.position.len() {
            let m = 1.0 / self.inv_mass[i];
            kt += 0.5 * m * self.velocity[i].length_squared();
            kr += 0.5 * self.angular_velocity[i].length_squared() / self.inv_inertia[i];
            u -= m * self.gravity.dot(self.position[i]);
        }
        let mut stored = 0.0;
        self.for_each_contact(|_, _, kin, s| stored += self.law.stored_energy(kin, s));
        (kt, kr, u, stored)
    }

    /// Kinetic + potential energy of the mobile bodies plus the energy stored in contacts (J).
    pub fn mechanical_energy(&self) -> f64 {
        let (kt, kr, u, s) = self.energy_parts();
        kt + kr + u + s
    }

    /// Energy balance residual (J): initial mechanical energy + external work − current
    /// mechanical energy − dissipated. Zero up to the integration error.
    pub fn energy_balance(&self, initial: f64) -> f64 {
        let (mut viscous, mut external) = (self.energy.viscous, self.energy.external_work);
        if self.scheme == Scheme::VelocityVerlet {
            // The loads just evaluated have already given the bodies half a kick but have done
            // only half of their work (over the drift just made): count that half, or the
            // balance lags by O(dt) at every instant although it telescopes to O(dt²).
            for i in 0..self.position.len() {
                let (dx, dphi) = self.last_drift[i];
                let l = &self.load[i];
                viscous -= 0.5 * (l.viscous_force.dot(dx) + l.viscous_torque.dot(dphi));
                external += 0.5 * self.external[i].dot(dx);
            }
        }
        initial + external - self.mechanical_energy() - viscous - self.energy.slip
    }

    /// The stability limit of the current state: for every body, the sum over its contacts
    /// (at least `coordination` of them, the missing ones assumed like its stiffest, or like a
    /// contact with an equal fixed sphere at 1 % overlap when it touches nothing) of each
    /// mode's stiffness and damping over the mode's mass — normal (contact mass), tangential
    /// slip–spin (1/m + r²/I per side) and rolling (1/I per side) — and the velocity-Verlet
    /// bound Δt < (2/ω)(√(1 + ζ²) − ζ) of the most restrictive mode.
    pub fn stability_limit(&self, coordination: usize) -> StepLimit {
        let n = self.position.len();
        // Per body: Σ k/μ and Σ c/μ for the normal, tangential and rolling modes, and a count.
        let mut sums = vec![([0.0f64; 6], 0usize, StepModes::default()); n];
        let inv_t = |i: usize| self.inv_mass[i] + self.radius[i].powi(2) * self.inv_inertia[i];
        let mut add = |i: usize, modes: &StepModes, inv_n: f64, inv_tan: f64, inv_r: f64| {
            let s = &mut sums[i];
            s.0[0] += modes.normal_stiffness * inv_n;
            s.0[1] += modes.normal_damping * inv_n;
            s.0[2] += modes.tangential_stiffness * inv_tan;
            s.0[3] += modes.tangential_damping * inv_tan;
            s.0[4] += modes.rolling_stiffness * inv_r;
            s.0[5] += modes.rolling_damping * inv_r;
            s.1 += 1;
            if modes.normal_stiffness >= s.2.normal_stiffness {
                s.2 = *modes;
            }
        };
        self.for_each_contact(|i, j, kin, _| {
            let modes = self.law.step_modes(kin);
            match j {
                None => add(i, &modes, self.inv_mass[i], inv_t(i), self.inv_inertia[i]),
                Some(j) => {
                    let inv_n = self.inv_mass[i] + self.inv_mass[j];
                    let inv_tan = inv_t(i) + inv_t(j);
                    let inv_r = self.inv_inertia[i] + self.inv_inertia[j];
                    add(i, &modes, inv_n, inv_tan, inv_r);
                    add(j, &modes, inv_n, inv_tan, inv_r);
                }
            }
        });
        let mut best = StepLimit {
            dt: f64::INFINITY,
            body: 0,
            mode: "none",
            contacts: 0,
        };
        for (i, &(mut s, count, stiffest)) in sums.iter().enumerate() {
            let assumed = coordination.saturating_sub(count);
            if assumed > 0 {
                let modes = if count > 0 {
                    stiffest
                } else {
                    // An equal fixed sphere at 1 % overlap: the stiffness a Hertz contact reaches
                    // in a hard impact; exact for linear laws.
                    let r = self.radius[i];
                    let a = self.body(i);
                    let partner = Body {
                        position: a.position - DVec3::Z * (2.0 * r - 0.01 * r),
                        velocity: DVec3::ZERO,
                        angular_velocity: DVec3::ZERO,
                        radius: r,
                        inv_mass: 0.0,
                    };
                    match Kinematics::sphere_sphere(&a, &partner) {
                        Ok(Some(kin)) => self.law.step_modes(&kin),
                        _ => continue,
                    }
                };
                for _ in 0..assumed {
                    let (mi, ti, ri) = (self.inv_mass[i], inv_t(i), self.inv_inertia[i]);
                    s[0] += modes.normal_stiffness * mi;
                    s[1] += modes.normal_damping * mi;
                    s[2] += modes.tangential_stiffness * ti;
                    s[3] += modes.tangential_damping * ti;
                    s[4] += modes.rolling_stiffness * ri;
                    s[5] += modes.rolling_damping * ri;
                }
            }
            for (mode, k, c) in [
                ("normal", s[0], s[1]),
                ("tangential (slip-spin)", s[2], s[3]),
                ("rolling", s[4], s[5]),
            ] {
                if k <= 0.0 {
                    continue;
                }
                let omega = k.sqrt();
                let zeta = c / (2.0 * omega);
                let dt = 2.0 / omega * ((1.0 + zeta * zeta).sqrt() - zeta);
                if dt < best.dt {
                    best = StepLimit {
                        dt,
                        body: i,
                        mode,
                        contacts: count.max(coordination),
                    };
                }
            }
        }
        best
    }

    /// Sets the time step: derived from the stability limit (at least `coordination` contacts
    /// per body, see [`Engine::stability_limit`]), or given and checked against it, or given
    /// and not checked. Returns the step in use (s).
    pub fn set_time_step(&mut self, step: TimeStep, coordination: usize) -> Result<f64, DemError> {
        let limit = || self.stability_limit(coordination);
        let dt = match step {
            TimeStep::Auto { safety } => {
                if !(safety > 0.0 && safety <= 1.0) {
                    return Err(DemError::BadInput {
                        field: "safety",
                        value: safety,
                        valid: "0 < safety ≤ 1",
                    });
                }
                let l = limit();
                if !l.dt.is_finite() {
                    return Err(DemError::BadInput {
                        field: "dt",
                        value: f64::INFINITY,
                        valid: "a scene with a contact stiffness to derive the step from",
                    });
                }
                safety * l.dt
            }
            TimeStep::Fixed(dt) => {
                positive_dt(dt)?;
                let l = limit();
                if dt > l.dt {
                    return Err(DemError::StepAboveLimit {
                        dt,
                        limit: l.dt,
                        body: l.body,
                        mode: l.mode,
                        contacts: l.contacts,
                    });
                }
                dt
            }
            TimeStep::Unchecked(dt) => positive_dt(dt)?,
        };
        self.dt = dt;
        self.evaluated = false;
        self.energy_origin = None;
        Ok(dt)
    }

    /// Evaluates the loads. `fresh`: a re-evaluation of a state already evaluated (a force was
    /// added, a velocity set, …), so the contact histories must not advance again, and the kick
    /// it feeds covers only the half step ahead.
    fn evaluate(&mut self, fresh: bool) -> Result<(), DemError> {
        let n = self.position.len();
        let scene = Scene {
            law: &self.law,
            bed: &self.bed,
            walls: &self.walls,
            dt: self.dt,
            advance: if fresh { 0.0 } else { self.dt },
            time: self.time,
            skin: self.skin,
            events: self.record_contacts,
        };
        let (pos, vel, omega, rad, inv_m) = (
            &self.position,
            &self.velocity,
            &self.angular_velocity,
            &self.radius,
            &self.inv_mass,
        );
        let track = self.track_energy;
        let kernel = |i: usize, c: &mut BodyContacts<L::State>, l: &mut Load| {
            let a = body_of(pos, vel, omega, rad, inv_m, i);
            // Chosen here, outside the contact loops: two copies of the kernel, each lean.
            if track {
                bed_contacts::<L, true>(&scene, i, &a, c, l)
            } else {
                bed_contacts::<L, false>(&scene, i, &a, c, l)
            }
        };
        if n >= PARALLEL_MIN && rayon::current_num_threads() > 1 {
            let failed = self
                .contacts
                .par_iter_mut()
                .zip(self.load.par_iter_mut())
                .enumerate()
                .with_min_len(64)
                .map(|(i, (c, l))| kernel(i, c, l).err())
                .reduce_with(|a, b| match (a, b) {
                    // The lowest body's error, whatever the split.
                    (
                        Some(DemError::Unstable { body: x, .. }),
                        Some(e @ DemError::Unstable { body: y, .. }),
                    ) if y < x => Some(e),
                    (Some(a), _) => Some(a),
                    (None, b) => b,
                });
            if let Some(Some(e)) = failed {
                return Err(e);
            }
        } else {
            for (i, (c, l)) in self
                .contacts
                .iter_mut()
                .zip(self.load.iter_mut())
                .enumerate()
            {
                kernel(i, c, l)?;
            }
        }
        if self.record_contacts {
            for (i, c) in self.contacts.iter_mut().enumerate() {
                for (key, opened) in c.events.drain(..) {
                    let partner = if key >= WALL_TAG {
                        Partner::Wall(key - WALL_TAG)
                    } else {
                        Partner::Fixed(key)
                    };
                    self.events.push(ContactEvent {
                        time: self.time,
                        body: i,
                        partner,
                        opened,
                    });
                }
            }
        }
        if n >= 2 {
            self.pair_forces(if fresh { 0.0 } else { self.dt })?;
        }
        // External forces.
        if !self.forcing.is_empty() {
            for f in &self.forcing {
                self.external[f.body] = DVec3::ZERO;
            }
            // The mean over the interval this evaluation's kick stands for (velocity Verlet:
            // half a step either side; symplectic Euler: the step ahead), so a pulse delivers
            // its exact impulse and thresholds do not jump in steps of dt.
            let (before, after) = match self.scheme {
                // A fresh evaluation feeds only the half kick ahead: the one behind was given
                // with the loads before the change.
                Scheme::VelocityVerlet if fresh => (0.0, 0.5 * self.dt),
                Scheme::VelocityVerlet => (0.5 * self.dt, 0.5 * self.dt),
                Scheme::SymplecticEuler => (0.0, self.dt),
            };
            for f in &self.forcing {
                let t = self.time - f.start;
                self.external[f.body] += f.direction * f.history.mean_over(t - before, t + after);
            }
            for f in &self.forcing {
                let e = self.external[f.body];
                self.load[f.body].force += e;
            }
        }
        if self.track_energy {
            // Slip happens over the drift just made: count it now, bodies in index order.
            self.energy.slip += self.load.iter().map(|l| l.slip).sum::<f64>();
        }
        Ok(())
    }

    fn pair_forces(&mut self, advance: f64) -> Result<(), DemError> {
        if self.pairs.stale(&self.position, 0.5 * self.skin) {
            self.pairs.rebuild(&self.position, &self.radius, self.skin);
        } else {
            self.pairs.dropped_open.clear();
        }
        let m = self.pairs.pairs.len();
        self.pair_out.resize(m, PairOut::default());
        let (pos, vel, omega, rad, inv_m) = (
            &self.position,
            &self.velocity,
            &self.angular_velocity,
            &self.radius,
            &self.inv_mass,
        );
        let (law, dt) = (&self.law, advance);
        let kernel = |p: &[u32; 2],
                      s: &mut Option<L::State>,
                      out: &mut PairOut|
         -> Result<(), PairFailure> {
            let a = body_of(pos, vel, omega, rad, inv_m, p[0] as usize);
            let b = body_of(pos, vel, omega, rad, inv_m, p[1] as usize);
            out.was = s.is_some();
            out.touching = false;
            let kin = Kinematics::sphere_sphere(&a, &b)?;
            let Some(kin) = kin else {
                *s = None;
                return Ok(());
            };
            if kin.overlap > 0.1 * a.radius.min(b.radius) {
                return Err(PairFailure::Overlap(p[0] as usize));
            }
            let state = s.get_or_insert_with(L::State::default);
            let c = law.evaluate(&kin, state, dt);
            *out = PairOut {
                force: c.force,
                torque1: c.torque1,
                torque2: c.torque2,
                viscous_force: c.viscous_force,
                viscous_torque1: c.viscous_torque1,
                viscous_torque2: c.viscous_torque2,
                slip: c.dissipation.slip(),
                was: out.was,
                touching: true,
            };
            Ok(())
        };
        let result: Result<(), PairFailure> =
            if m >= PARALLEL_MIN && rayon::current_num_threads() > 1 {
                self.pairs
                    .pairs
                    .par_iter()
                    .zip(self.pairs.state.par_iter_mut())
                    .zip(self.pair_out.par_iter_mut())
                    .with_min_len(256)
                    .try_for_each(|((p, s), o)| kernel(p, s, o))
            } else {
                self.pairs
                    .pairs
                    .iter()
                    .zip(self.pairs.state.iter_mut())
                    .zip(self.pair_out.iter_mut())
                    .try_for_each(|((p, s), o)| kernel(p, s, o))
            };
        if let Err(f) = result {
            return Err(match f {
                PairFailure::Contact(e) => DemError::Contact(e),
                PairFailure::Overlap(body) => DemError::Unstable {
                    body,
                    time: self.time,
                    what: "overlap beyond 10 % of a radius (with another mobile body)",
                    dt: self.dt,
                },
            });
        }
        // Each body gathers its pairs in pair order: the same sums whatever the thread count.
        let (out, offsets, entries) = (&self.pair_out, &self.pairs.offsets, &self.pairs.entries);
        let gather = |i: usize, l: &mut Load| {
            for &e in &entries[offsets[i] as usize..offsets[i + 1] as usize] {
                let b = &out[(e >> 1) as usize];
                if !b.touching {
                    continue;
                }
                if e & 1 == 0 {
                    l.force += b.force;
                    l.torque += b.torque1;
                    l.viscous_force += b.viscous_force;
                    l.viscous_torque += b.viscous_torque1;
                    l.slip += b.slip;
                } else {
                    l.force -= b.force;
                    l.torque += b.torque2;
                    l.viscous_force -= b.viscous_force;
                    l.viscous_torque += b.viscous_torque2;
                }
            }
        };
        if self.position.len() >= PARALLEL_MIN && rayon::current_num_threads() > 1 {
            self.load
                .par_iter_mut()
                .enumerate()
                .with_min_len(256)
                .for_each(|(i, l)| gather(i, l));
        } else {
            for (i, l) in self.load.iter_mut().enumerate() {
                gather(i, l);
            }
        }
        if self.record_contacts {
            for p in &self.pairs.dropped_open {
                self.events.push(ContactEvent {
                    time: self.time,
                    body: p[0] as usize,
                    partner: Partner::Mobile(p[1]),
                    opened: false,
                });
            }
            for (p, out) in self.pairs.pairs.iter().zip(&self.pair_out) {
                if out.was != out.touching {
                    self.events.push(ContactEvent {
                        time: self.time,
                        body: p[0] as usize,
                        partner: Partner::Mobile(p[1]),
                        opened: out.touching,
                    });
                }
            }
        }
        Ok(())
    }

    /// One step of the chosen scheme.
    pub fn step(&mut self) -> Result<(), DemError> {
        let dt = self.dt;
        let n = self.position.len();
        if !self.evaluated {
            self.evaluate(true)?;
            self.evaluated = true;
        }
        let verlet = self.scheme == Scheme::VelocityVerlet;
        // Velocity Verlet kicks half a step here and half after the evaluation; symplectic Euler
        // kicks a whole step here with the loads at the current state.
        let kick = if verlet { 0.5 * dt } else { dt };
        let (gravity, track, orient) = (self.gravity, self.track_energy, self.track_orientation);
        let (load, external, inv_m, inv_i) = (
            &self.load,
            &self.external,
            &self.inv_mass,
            &self.inv_inertia,
        );
        self.drift_work.resize(n, DriftWork::default());
        // One body's kick and drift, and the work its loads did over the drift (summed after,
        // in body order, so any thread count gives the same account).
        let drift_one = |i: usize,
                         p: &mut DVec3,
                         v: &mut DVec3,
                         w: &mut DVec3,
                         q: &mut DQuat,
                         last: &mut (DVec3, DVec3),
                         work: &mut DriftWork| {
            let l = &load[i];
            *v += kick * (l.force * inv_m[i] + gravity);
            *w += kick * l.torque * inv_i[i];
            let drift = (dt * *v, dt * *w);
            *p += drift.0;
            if orient {
                *q = (*q + DQuat::from_xyzw(w.x, w.y, w.z, 0.0) * *q * (0.5 * dt)).normalize();
            }
            if track {
                let (mean, turn) = if verlet {
                    // The loads of the last evaluation act over half the drift before it and
                    // half after.
                    (0.5 * (last.0 + drift.0), 0.5 * (last.1 + drift.1))
                } else {
                    drift
                };
                work.viscous = l.viscous_force.dot(mean) + l.viscous_torque.dot(turn);
                work.external = external[i].dot(mean);
                *last = drift;
            }
            // One test for nine numbers: a NaN or an infinity anywhere makes the sum non-finite
            // (∞ − ∞ is NaN); only a state beyond 10³⁰⁷ in a finite sum would read as broken.
            work.finite = (p.element_sum() + v.element_sum() + w.element_sum()).is_finite();
        };
        let state = self
            .position
            .iter_mut()
            .zip(self.velocity.iter_mut())
            .zip(self.angular_velocity.iter_mut())
            .zip(self.orientation.iter_mut())
            .zip(self.last_drift.iter_mut())
            .zip(self.drift_work.iter_mut());
        if n >= PARALLEL_MIN && rayon::current_num_threads() > 1 {
            self.position
                .par_iter_mut()
                .zip(self.velocity.par_iter_mut())
                .zip(self.angular_velocity.par_iter_mut())
                .zip(self.orientation.par_iter_mut())
                .zip(self.last_drift.par_iter_mut())
                .zip(self.drift_work.par_iter_mut())
                .enumerate()
                .with_min_len(256)
                .for_each(|(i, (((((p, v), w), q), last), work))| {
                    drift_one(i, p, v, w, q, last, work)
                });
        } else {
            for (i, (((((p, v), w), q), last), work)) in state.enumerate() {
                drift_one(i, p, v, w, q, last, work);
            }
        }
        for (i, work) in self.drift_work.iter().enumerate() {
            if track {
                self.energy.viscous -= work.viscous;
                self.energy.external_work += work.external;
            }
            if !work.finite {
                return Err(DemError::Unstable {
                    body: i,
                    time: self.time,
                    what: "non-finite state",
                    dt,
                });
            }
        }
        self.time += dt;
        self.evaluate(false)?;
        if verlet {
            let (load, inv_m, inv_i) = (&self.load, &self.inv_mass, &self.inv_inertia);
            let kick_one = |i: usize, v: &mut DVec3, w: &mut DVec3| {
                let l = &load[i];
                *v += 0.5 * dt * (l.force * inv_m[i] + gravity);
                *w += 0.5 * dt * l.torque * inv_i[i];
            };
            if n >= PARALLEL_MIN && rayon::current_num_threads() > 1 {
                self.velocity
                    .par_iter_mut()
                    .zip(self.angular_velocity.par_iter_mut())
                    .enumerate()
                    .with_min_len(512)
                    .for_each(|(i, (v, w))| kick_one(i, v, w));
            } else {
                for (i, (v, w)) in self
                    .velocity
                    .iter_mut()
                    .zip(self.angular_velocity.iter_mut())
                    .enumerate()
                {
                    kick_one(i, v, w);
                }
            }
        }
        self.steps += 1;
        if self.track_energy && self.steps % ENERGY_CHECK_EVERY == 0 {
            self.check_energy_growth()?;
        }
        Ok(())
    }

    /// Stops a run whose energy grows with nothing putting it in: more energy created (the
    /// negative balance residual) than the run ever had to give — kinetic and stored energy at
    /// the start of the account, potential energy released since, work put in, and m g r per
    /// body. A stable step leaves a residual far below that; an unstable mode grows
    /// geometrically past it within a few checks.
    fn check_energy_growth(&mut self) -> Result<(), DemError> {
        let (kt, kr, u, stored) = self.energy_parts();
        let origin = match self.energy_origin {
            Some(e) => e,
            None => {
                // First check of this engine: the account starts here.
                let floor: f64 = (0..self.position.len())
                    .map(|i| self.gravity.length() * self.radius[i] / self.inv_mass[i])
                    .sum();
                let e = kt + kr + u + stored + self.energy.viscous + self.energy.slip
                    - self.energy.external_work;
                self.energy_origin = Some(e);
                self.energy_potential0 = u;
                self.energy_scale = kt + kr + stored + floor;
                self.energy_released = 0.0;
                return Ok(());
            }
        };
        self.energy_released = self.energy_released.max(self.energy_potential0 - u);
        let available = self.energy_scale + self.energy_released + self.energy.external_work.abs();
        let created = -self.energy_balance(origin);
        if created > available {
            let (body, _) = (0..self.position.len()).fold((0, 0.0), |(b, v), i| {
                let s = self.velocity[i].length_squared() / self.inv_mass[i];
                if s > v { (i, s) } else { (b, v) }
            });
            return Err(DemError::Unstable {
                body,
                time: self.time,
                what: "energy growing with no work put in (more created than the run had)",
                dt: self.dt,
            });
        }
        Ok(())
    }

    /// Runs for `duration` (s).
    pub fn run_for(&mut self, duration: f64) -> Result<(), DemError> {
        let end = self.time + duration;
        while self.time < end - 0.5 * self.dt {
            self.step()?;
        }
        Ok(())
    }

    /// Runs until `stop` returns `Some`, or `limit` (s) has passed (`None`).
    pub fn run_until<T>(
        &mut self,
        limit: f64,
        mut stop: impl FnMut(&Self) -> Option<T>,
    ) -> Result<Option<T>, DemError> {
        let end = self.time + limit;
        while self.time < end {
            self.step()?;
            if let Some(v) = stop(self) {
                return Ok(Some(v));
            }
        }
        Ok(None)
    }

    /// A run with stop conditions and recorders, returning a typed outcome. Stops as soon as
    /// one condition holds, so a threshold search pays only for deciding its question.
    pub fn run(&mut self, control: &RunControl) -> Result<Outcome, DemError> {
        let clock = std::time::Instant::now();
        let start = self.time;
        let start_steps = self.steps;
        let end = start + control.duration;
        // The last kick of a pulse stands for the half step past its end: count from after it.
        let forcing_end = self.forcing_end() + self.dt;
        let rec = &control.record;
        let mut records = Records::default();
        self.record_contacts = rec.contacts;
        self.events.clear();
        let left_distance = control.stops.iter().find_map(|s| match s {
            Stop::Reached(Goal::LeftPocket(d)) => Some(*d),
            _ => None,
        });
        let rest_rule = control.stops.iter().find_map(|s| match s {
            Stop::AtRest {
                speed,
                spin,
                duration,
            } => Some((*speed, *spin, *duration)),
            _ => None,
        });
        let origin = self.mechanical_energy() + self.energy.viscous + self.energy.slip
            - self.energy.external_work;
        let mut out = Outcome {
            reason: StopReason::TimeLimit,
            time: 0.0,
            steps: 0,
            dt: self.dt,
            lambda_max: 0.0,
            crest_time: None,
            pockets: 0,
            left_pocket_time: None,
            max_displacement: 0.0,
            energy: self.energy,
            records: Records::default(),
            wall_seconds: 0.0,
        };
        let (mut next_traj, mut next_energy) = (start, start);
        let mut quiet_since: Option<f64> = None;
        let mut theta_max = f64::NEG_INFINITY;
        // Margins that keep contact vibrations and the compliance of the crest from deciding
        // a run: 20 resting overlaps, as an angle and as a fraction of the climb energy.
        let (fall_margin, energy_margin) = control.watch.as_ref().map_or((0.0, 0.0), |w| {
            let mut overlap: f64 = 0.0;
            self.for_each_contact(|i, j, kin, _| {
                if i == w.body || j == Some(w.body) {
                    overlap = overlap.max(kin.overlap);
                }
            });
            let weight = self.mass(w.body) * self.gravity.length();
            (
                w.fall_margin
                    .max(20.0 * overlap / w.pivot_radius.max(f64::MIN_POSITIVE)),
                1e-5f64.max(20.0 * overlap * weight / w.climb_energy),
            )
        });
        let sample = |e: &Self, records: &mut Records, nt: &mut f64, ne: &mut f64| {
            if let Some(every) = rec.trajectory
                && e.time >= *nt - 1e-12 * every
            {
                let all: Vec<usize>;
                let bodies = if rec.bodies.is_empty() {
                    all = (0..e.len()).collect();
                    &all
                } else {
                    &rec.bodies
                };
                for &b in bodies {
                    records.trajectory.push(TrajectorySample {
                        time: e.time - start,
                        body: b,
                        position: e.position[b],
                        velocity: e.velocity[b],
                        angular_velocity: e.angular_velocity[b],
                    });
                }
                *nt += every;
            }
            if let Some(every) = rec.energies
                && e.time >= *ne - 1e-12 * every
            {
                let (kt, kr, u, stored) = e.energy_parts();
                records.energies.push(EnergySample {
                    time: e.time - start,
                    kinetic_translational: kt,
                    kinetic_rotational: kr,
                    potential: u,
                    stored,
                    viscous: e.energy.viscous,
                    friction: e.energy.slip,
                    external_work: e.energy.external_work,
                    residual: e.energy_balance(origin),
                });
                *ne += every;
            }
        };
        sample(self, &mut records, &mut next_traj, &mut next_energy);
        let result = loop {
            if self.time >= end - 0.5 * self.dt {
                break Ok(StopReason::TimeLimit);
            }
            if let Err(e) = self.step() {
                break Err(e);
            }
            if rec.contacts {
                for mut ev in self.events.drain(..) {
                    ev.time -= start;
                    records.contacts.push(ev);
                }
            }
            sample(self, &mut records, &mut next_traj, &mut next_energy);
            if let Some(w) = &control.watch
                && let Some(reason) = self.watch_step(
                    w,
                    &control.stops,
                    (start, forcing_end),
                    left_distance,
                    (&mut theta_max, fall_margin, energy_margin),
                    &mut out,
                )
            {
                break Ok(reason);
            }
            if let Some((speed, spin, hold)) = rest_rule
                && self.time > forcing_end
            {
                let quiet = (0..self.len()).all(|i| {
                    self.velocity[i].length() < speed && self.angular_velocity[i].length() < spin
                });
                if quiet {
                    let since = *quiet_since.get_or_insert(self.time);
                    if self.time - since >= hold {
                        break Ok(StopReason::AtRest);
                    }
                } else {
                    quiet_since = None;
                }
            }
        };
        self.record_contacts = false;
        out.reason = result?;
        out.time = self.time - start;
        out.steps = self.steps - start_steps;
        out.energy = self.energy;
        out.records = records;
        out.wall_seconds = clock.elapsed().as_secs_f64();
        Ok(out)
    }

    /// Follows the watched grain one step; returns a stop reason when one holds.
    fn watch_step(
        &self,
        w: &Watch,
        stops: &[Stop],
        (start, forcing_end): (f64, f64),
        left_distance: Option<f64>,
        (theta_max, fall_margin, energy_margin): (&mut f64, f64, f64),
        out: &mut Outcome,
    ) -> Option<StopReason> {
        let p = self.position[w.body];
        let theta = w.theta(p);
        *theta_max = theta_max.max(theta);
        let m = self.mass(w.body);
        let lambda = w.lambda(p, m, self.gravity);
        out.lambda_max = out.lambda_max.max(lambda);
        if out.crest_time.is_none() && theta >= w.theta_crest {
            out.crest_time = Some(self.time - start);
        }
        let s = (p - w.rest).dot(w.flow);
        out.max_displacement = out.max_displacement.max(s);
        out.pockets = out.pockets.max(w.pockets_at(s));
        if let Some(d) = left_distance
            && out.left_pocket_time.is_none()
            && (p - w.rest).length() > d
        {
            out.left_pocket_time = Some(self.time - start);
        }
        for stop in stops {
            match *stop {
                Stop::Reached(goal) if out.reached(goal) => return Some(StopReason::Reached(goal)),
                Stop::OutOfEnergy
                    if self.time > forcing_end && (out.crest_time.is_none() || w.level_chain) =>
                {
                    let crossed = out.crest_time.is_some();
                    let target = stops
                        .iter()
                        .filter_map(|s| match s {
                            Stop::Reached(Goal::Lambda(l)) if !crossed => Some(*l),
                            Stop::Reached(Goal::Crest) if !crossed => Some(1.0),
                            Stop::Reached(Goal::Pockets(_)) => Some(1.0),
                            _ => None,
                        })
                        .fold(f64::INFINITY, f64::min);
                    if target.is_finite() {
                        let reserve = self.body_energy(w.body) / w.climb_energy;
                        if lambda + reserve < target - energy_margin {
                            return Some(StopReason::OutOfEnergy);
                        }
                    }
                }
                Stop::FallingBack
                    if self.time > forcing_end
                        && out.crest_time.is_none()
                        && theta < *theta_max - fall_margin =>
                {
                    return Some(StopReason::FallingBack);
                }
                _ => {}
            }
        }
        None
    }
}

enum PairFailure {
    Contact(entrain_contact::ContactError),
    Overlap(usize),
}

impl From<entrain_contact::ContactError> for PairFailure {
    fn from(e: entrain_contact::ContactError) -> Self {
        PairFailure::Contact(e)
    }
}

fn positive_dt(dt: f64) -> Result<f64, DemError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(dt)
    } else {
        Err(DemError::BadInput {
            field: "dt",
            value: dt,
            valid: "finite and > 0 s",
        })
    }
}

#[inline]
fn body_of(
    position: &[DVec3],
    velocity: &[DVec3],
    angular_velocity: &[DVec3],
    radius: &[f64],
    inv_mass: &[f64],
    i: usize,
) -> Body {
    Body {
        position: position[i],
        velocity: velocity[i],
        angular_velocity: angular_velocity[i],
        radius: radius[i],
        inv_mass: inv_mass[i],
    }
}

/// Makes a body's candidate list afresh from the static grid, carrying the histories of the
/// contacts that are open (their partners are within reach, so they are listed again).
#[cold]
#[inline(never)]
fn relist<L: ContactLaw>(scene: &Scene<'_, L>, a: &Body, c: &mut BodyContacts<L::State>) {
    let reach = a.radius + scene.bed.max_radius + scene.skin;
    let (centres, radii) = (&scene.bed.centres, &scene.bed.radii);
    let old = std::mem::take(&mut c.near);
    let list = &mut c.near;
    scene.bed.grid.for_each_near(a.position, reach, |j| {
        let (centre, radius) = (centres[j as usize], radii[j as usize]);
        let r = a.radius + radius + scene.skin;
        if (centre - a.position).length_squared() < r * r {
            let kept = old.iter().find(|n| n.open && n.index == j);
            list.push(Near {
                centre,
                radius,
                index: j,
                open: kept.is_some(),
                state: kept.map(|n| n.state).unwrap_or_default(),
            });
        }
    });
    c.listed_at = a.position;
}

/// One body against the fixed bed and the walls: refresh the candidates if it has drifted half
/// the skin, evaluate every touching pair with its history, note events when asked.
#[inline(always)]
fn bed_contacts<L: ContactLaw, const TRACK: bool>(
    scene: &Scene<'_, L>,
    i: usize,
    a: &Body,
    c: &mut BodyContacts<L::State>,
    load: &mut Load,
) -> Result<(), DemError> {
    if a.inv_mass == 0.0 {
        // An infinite mass (infinite density) is no mobile body: refused as the general
        // sphere–sphere contact refuses two fixed bodies.
        return Err(entrain_contact::ContactError::BothFixed.into());
    }
    let half = 0.5 * scene.skin;
    if (a.position - c.listed_at).length_squared() > half * half {
        relist(scene, a, c);
    }
    // Summed in locals and stored once: through `load` every term would be a load and a store.
    let mut acc = Load::default();
    if scene.events {
        c.now.clear();
    }
    let overlap_limit = |kin: &Kinematics| kin.overlap > 0.1 * kin.radius1.min(kin.radius2);
    let unstable = || DemError::Unstable {
        body: i,
        time: scene.time,
        what: "overlap beyond 10 % of a radius",
        dt: scene.dt,
    };
    // Two passes per chunk of candidates: first every touch (a square root and a division
    // each, whose latencies then overlap), then the laws. In one pass each contact waits on its
    // own square root before the next can start: 8 % slower (`examples/pocket_steps.rs`).
    for chunk in c.near.chunks_mut(CHUNK) {
        let mut touch = [Touch::default(); CHUNK];
        let mut touching = [false; CHUNK];
        let (mut coincident, mut deep) = (false, false);
        for (k, n) in chunk.iter().enumerate() {
            let probe = Probe::spheres(a.position, a.radius, n.centre, n.radius);
            touch[k] = probe.touch;
            touching[k] = probe.touching();
            coincident |= probe.coincident();
            deep |= touching[k] && probe.touch.overlap > 0.1 * a.radius.min(n.radius);
        }
        if coincident {
            return Err(entrain_contact::ContactError::CoincidentCentres.into());
        }
        if deep {
            return Err(unstable());
        }
        for (k, n) in chunk.iter_mut().enumerate() {
            if !touching[k] {
                // Closed (or never open): the history is dropped, so a new contact starts afresh.
                n.open = false;
                continue;
            }
            let kin = Kinematics::sphere_fixed_at(a, n.radius, &touch[k]);
            if !n.open {
                n.state = L::State::default();
                n.open = true;
            }
            let out = scene.law.evaluate(&kin, &mut n.state, scene.advance);
            acc.add::<TRACK>(&out);
            if scene.events {
                c.now.push(n.index);
            }
        }
    }
    for (w, wall) in scene.walls.iter().enumerate() {
        let key = WALL_TAG | w as u32;
        let Some(kin) = wall.contact(a)? else {
            if L::HAS_HISTORY
                && let Some(slot) = c.walls.iter().position(|(k, _)| *k == key)
            {
                c.walls.swap_remove(slot);
            }
            continue;
        };
        if overlap_limit(&kin) {
            return Err(unstable());
        }
        let out = if L::HAS_HISTORY {
            let slot = match c.walls.iter().position(|(k, _)| *k == key) {
                Some(s) => s,
                None => {
                    c.walls.push((key, L::State::default()));
                    c.walls.len() - 1
                }
            };
            scene
                .law
                .evaluate(&kin, &mut c.walls[slot].1, scene.advance)
        } else {
            let mut s = L::State::default();
            scene.law.evaluate(&kin, &mut s, scene.advance)
        };
        acc.add::<TRACK>(&out);
        if scene.events {
            c.now.push(key);
        }
    }
    *load = acc;
    if scene.events {
        c.now.sort_unstable();
        let (mut x, mut y) = (0, 0);
        let (old, now) = (&c.touching, &c.now);
        while x < old.len() || y < now.len() {
            if y == now.len() || (x < old.len() && old[x] < now[y]) {
                c.events.push((old[x], false));
                x += 1;
            } else if x == old.len() || now[y] < old[x] {
                c.events.push((now[y], true));
                y += 1;
            } else {
                x += 1;
                y += 1;
            }
        }
        std::mem::swap(&mut c.touching, &mut c.now);
    }
    Ok(())
}
