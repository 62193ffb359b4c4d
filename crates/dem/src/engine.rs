//! The engine: the state of every stage of a step, construction, setters and accessors. A step
//! is in `step.rs`, runs in `run.rs`; each stage's state and code in its own module.

use entrain_contact::ContactLaw;
use glam::{DQuat, DVec3};

use crate::bed_contacts::BedContacts;
use crate::bodies::Bodies;
use crate::contacts::Contacts;
use crate::control::{Scheme, StepLimit, TimeStep};
use crate::energy::{EnergyAccount, EnergyMode, EnergyState, Mechanics};
use crate::forcing::{ExternalForce, Forcing};
use crate::friction::{FrictionState, FrictionUse};
use crate::integrate::Integrator;
use crate::step_limit::{self, StepPolicy};
use crate::{DemError, FixedSpheres, Wall};

/// The engine: mobile bodies (structure of arrays), the fixed bed, walls, one contact law.
///
/// The time step comes from a [`TimeStep`] policy given to [`Engine::new`] and resolved to a
/// step once the scene is built: see [`Engine::resolve`].
#[derive(Debug, Clone)]
pub struct Engine<L: ContactLaw> {
    pub(crate) law: L,
    pub(crate) gravity: DVec3,
    pub(crate) time: f64,
    pub(crate) steps: u64,
    /// Whether the loads are those of the current state; cleared by [`Engine::changed`].
    pub(crate) evaluated: bool,
    pub(crate) step: StepPolicy,
    pub(crate) integrator: Integrator,
    pub(crate) bodies: Bodies,
    pub(crate) contacts: Contacts<L::State>,
    pub(crate) forcing: Forcing,
    pub(crate) energy: EnergyState,
    pub(crate) friction: FrictionState,
}

impl<L: ContactLaw> Engine<L> {
    /// An engine with a law, a bed, gravity (m/s²) and a time-step policy.
    ///
    /// The policy is resolved to a step later, from the scene as it is then — at the first
    /// [`Engine::step`] or run, or when [`Engine::resolve`] is called — so the bodies and walls
    /// added first count in the stability limit; its errors surface there. The limit assumes at
    /// least one contact per body unless [`Engine::with_coordination`] says more.
    pub fn new(law: L, bed: FixedSpheres, gravity: DVec3, step: TimeStep) -> Self {
        Self {
            law,
            gravity,
            time: 0.0,
            steps: 0,
            evaluated: false,
            step: StepPolicy::new(step),
            integrator: Integrator::default(),
            bodies: Bodies::default(),
            contacts: Contacts::new(bed),
            forcing: Forcing::default(),
            energy: EnergyState::default(),
            friction: FrictionState::default(),
        }
    }

    /// The contacts per body the stability limit assumes at least (default 1) when the policy
    /// is resolved: the coordination a body will reach, so a step derived before it touches
    /// anything stays stable once it does. A step already resolved is resolved again with it
    /// when next needed.
    pub fn with_coordination(mut self, coordination: usize) -> Self {
        self.step.coordination = coordination;
        self.step.dt = None;
        self.changed();
        self
    }

    /// The state changed by hand: the loads are evaluated afresh before the next step, and the
    /// energy-growth check starts again from there (what was set is no work done by the step).
    pub(crate) fn changed(&mut self) {
        self.evaluated = false;
        self.energy.restart();
    }

    /// Adds a solid sphere at rest; returns its index.
    pub fn add_sphere(&mut self, position: DVec3, radius: f64, density: f64) -> usize {
        let i = self.bodies.push(position, radius, density);
        self.forcing.push_body();
        self.energy.push_body();
        self.contacts.push_body(radius);
        self.changed();
        i
    }

    /// Adds a wall; returns its index.
    pub fn add_wall(&mut self, wall: Wall) -> usize {
        let walls = &mut self.contacts.bed.walls;
        walls.push(wall);
        let w = walls.len() - 1;
        self.changed();
        w
    }

    /// Sets the velocity of body i (m/s).
    pub fn set_velocity(&mut self, i: usize, v: DVec3) {
        self.bodies.velocity[i] = v;
        self.changed();
    }

    /// Sets the angular velocity of body i (rad/s).
    pub fn set_angular_velocity(&mut self, i: usize, w: DVec3) {
        self.bodies.angular_velocity[i] = w;
        self.changed();
    }

    /// Sets the position of body i (m).
    pub fn set_position(&mut self, i: usize, p: DVec3) {
        self.bodies.position[i] = p;
        self.changed();
    }

    /// Sets the Verlet skin (m, finite and > 0; by default 0.1 of the largest radius, bed or
    /// mobile, and it stays as set when larger spheres are added): how far
    /// beyond touching a pair is listed, so lists are rebuilt only after a body has moved half
    /// of it. It trades list rebuilds against candidates checked per step and never changes a
    /// result: open contacts keep their histories through a rebuild.
    pub fn set_skin(&mut self, skin: f64) -> Result<(), DemError> {
        self.contacts.set_skin(skin)
    }

    /// The Verlet skin (m).
    pub fn skin(&self) -> f64 {
        self.contacts.skin()
    }

    /// Chooses the integration scheme.
    pub fn set_scheme(&mut self, scheme: Scheme) {
        self.integrator.scheme = scheme;
        self.changed();
    }

    /// The integration scheme.
    pub fn scheme(&self) -> Scheme {
        self.integrator.scheme
    }

    /// Switches the energy account on or off (on by default); off, a step does none of its work.
    /// The same as [`Engine::set_energy`] with [`EnergyMode::Account`] or [`EnergyMode::Off`].
    ///
    /// The growth check restarts from the state at the next check: work done while the account
    /// was off is in no balance, and must not read as energy created.
    pub fn track_energy(&mut self, on: bool) {
        self.set_energy(if on {
            EnergyMode::Account
        } else {
            EnergyMode::Off
        });
    }

    /// Chooses how much of the energy account a step keeps (the whole account by default);
    /// the motion is the same in every mode. The growth check restarts from the state at the
    /// next check, and [`Engine::energy`] keeps its sums from before: under
    /// [`EnergyMode::Guard`] only `external_work` grows.
    pub fn set_energy(&mut self, mode: EnergyMode) {
        let now = self.energy.mode;
        if mode == now {
            return;
        }
        match mode {
            EnergyMode::Account => {
                // Loads evaluated without the account lack their dashpot parts, and the last
                // drifts are stale (or, from the guard, fine but paired with those loads):
                // evaluate afresh and start the trapezoid as at the start of a run.
                self.energy.forget_drifts();
                self.changed();
            }
            EnergyMode::Guard => {
                // From off the last drifts are stale; from the account they are good, and the
                // loads' dashpot parts are rewritten (to none) at the next evaluation.
                if now == EnergyMode::Off {
                    self.energy.forget_drifts();
                }
                self.energy.restart();
            }
            // The loads stay good: switching off changes nothing in the motion.
            EnergyMode::Off => self.energy.restart(),
        }
        self.energy.mode = mode;
    }

    /// How much of the energy account a step keeps.
    pub fn energy_mode(&self) -> EnergyMode {
        self.energy.mode
    }

    /// Watches the friction (off by default): from now on every step notes the largest
    /// |F_t| / (μ |F_n|) of its contacts, F_n the whole normal force, and whether it is above 1;
    /// [`Engine::friction_use`] reads the record, every [`Engine::run`] starts it afresh and
    /// returns it in its [`crate::Outcome`]. Off, a step does none of this work (the kernel that
    /// does it is a separate copy). The motion is the same either way.
    pub fn track_friction(&mut self, on: bool) {
        if on && !self.friction.track {
            self.friction.reset();
        }
        self.friction.track = on;
    }

    /// The friction record since it was last started (by [`Engine::track_friction`],
    /// [`Engine::reset_friction`] or a run), while the friction is watched.
    pub fn friction_use(&self) -> Option<FrictionUse> {
        self.friction.track.then(|| self.friction.used())
    }

    /// Starts the friction record afresh.
    pub fn reset_friction(&mut self) {
        self.friction.reset();
    }

    /// Adds an external force.
    pub fn add_force(&mut self, force: ExternalForce) {
        self.forcing.forces.push(force);
        self.changed();
    }

    /// Removes all external forces.
    pub fn clear_forces(&mut self) {
        self.forcing.clear();
        self.changed();
    }

    /// When the last external force ends (s, engine time; −∞ without any).
    pub fn forcing_end(&self) -> f64 {
        self.forcing.end()
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The time step in use (s); NaN until the policy is resolved ([`Engine::resolve`]).
    pub fn dt(&self) -> f64 {
        self.step.dt.unwrap_or(f64::NAN)
    }

    /// The time-step policy.
    pub fn time_step(&self) -> TimeStep {
        self.step.policy
    }

    /// The contacts per body the stability limit of the policy assumes at least.
    pub fn coordination(&self) -> usize {
        self.step.coordination
    }

    /// Gravity (m/s²).
    pub fn gravity(&self) -> DVec3 {
        self.gravity
    }

    /// Number of mobile bodies.
    pub fn len(&self) -> usize {
        self.bodies.len()
    }

    /// Whether there are no mobile bodies.
    pub fn is_empty(&self) -> bool {
        self.bodies.len() == 0
    }

    /// Centre of body i (m).
    pub fn position(&self, i: usize) -> DVec3 {
        self.bodies.position[i]
    }

    /// Velocity of body i (m/s).
    pub fn velocity(&self, i: usize) -> DVec3 {
        self.bodies.velocity[i]
    }

    /// Angular velocity of body i (rad/s).
    pub fn angular_velocity(&self, i: usize) -> DVec3 {
        self.bodies.angular_velocity[i]
    }

    /// Orientation of body i, while orientations are integrated ([`Engine::track_orientation`]):
    /// the turn since they were last switched on.
    pub fn orientation(&self, i: usize) -> Option<DQuat> {
        self.bodies
            .track_orientation
            .then(|| self.bodies.orientation[i])
    }

    /// Switches the integration of orientations on or off (off by default): no force on a
    /// sphere depends on its orientation, so a scene that does not record it skips the
    /// quaternion update and its normalisation in every step.
    pub fn track_orientation(&mut self, on: bool) {
        self.bodies.track_orientation(on);
    }

    /// Radius of body i (m).
    pub fn radius(&self, i: usize) -> f64 {
        self.bodies.radius[i]
    }

    /// Mass of body i (kg).
    pub fn mass(&self, i: usize) -> f64 {
        1.0 / self.bodies.inv_mass[i]
    }

    /// Contact force on body i at the last evaluation, external forces included (N).
    pub fn force(&self, i: usize) -> DVec3 {
        self.bodies.load[i].force
    }

    /// The contact force on body i from mobile body j at the last evaluation (N), its dashpot
    /// and friction included; zero when they were not touching. It is one term of
    /// [`Engine::force`], so a study can integrate what one body gives another (an impact's
    /// impulse) apart from the bed's share.
    pub fn pair_force(&self, i: usize, j: usize) -> DVec3 {
        self.contacts.pairs.force_between(i, j)
    }

    /// The external forces on body i at the last evaluation (N): their mean over the kick they
    /// feed (see [`ExternalForce`]).
    pub fn external_force(&self, i: usize) -> DVec3 {
        self.forcing.external.get(i).copied().unwrap_or(DVec3::ZERO)
    }

    /// Open contacts of body i with fixed spheres and walls that carry history.
    pub fn contacts_with_history(&self, i: usize) -> usize {
        if L::HAS_HISTORY {
            self.contacts.bed.open_with_history(i)
        } else {
            0
        }
    }

    /// The fixed bed.
    pub fn fixed_spheres(&self) -> &FixedSpheres {
        &self.contacts.bed.bed
    }

    /// The walls.
    pub fn walls(&self) -> &[Wall] {
        &self.contacts.bed.walls
    }

    /// The law.
    pub fn law(&self) -> &L {
        &self.law
    }

    /// Length of body i's candidate list.
    pub fn candidates(&self, i: usize) -> usize {
        self.contacts.bed.candidates(i)
    }

    /// Mobile–mobile candidate pairs, and how many times the pair list was built.
    pub fn pair_stats(&self) -> (usize, u64) {
        let list = &self.contacts.pairs.list;
        (list.pairs.len(), list.rebuilds)
    }

    /// Heap bytes held for the mobile bodies, their contact lists and histories and the pair list.
    pub fn mobile_heap_bytes(&self) -> usize {
        self.bodies.heap_bytes()
            + self.forcing.heap_bytes()
            + self.energy.heap_bytes()
            + self.contacts.heap_bytes()
    }

    /// Bytes of history kept per contact with a fixed sphere (0 for memoryless laws); it sits in
    /// the candidate's record, whose whole size is [`Engine::bytes_per_candidate`].
    pub fn bytes_per_contact_history() -> usize {
        std::mem::size_of::<L::State>()
    }

    /// Bytes of one fixed-sphere candidate record of a mobile body: the sphere's centre, radius
    /// and index, and the history of their contact.
    pub fn bytes_per_candidate() -> usize {
        BedContacts::<L::State>::bytes_per_candidate()
    }

    /// The cumulative energy account.
    pub fn energy(&self) -> EnergyAccount {
        self.energy.account
    }

    /// The state the mechanical energy is read from.
    pub(crate) fn mechanics(&self) -> Mechanics<'_, L> {
        Mechanics {
            law: &self.law,
            bodies: &self.bodies,
            contacts: &self.contacts,
            gravity: self.gravity,
            external: &self.forcing.external,
            verlet: self.integrator.verlet(),
        }
    }

    /// Kinetic energy of body i plus the energy stored in its contacts (J).
    pub fn body_energy(&self, i: usize) -> f64 {
        self.mechanics().body_energy(i)
    }

    /// The parts of the mechanical energy (J): translational and rotational kinetic, potential
    /// (−m g · x) and stored in contacts.
    pub fn energy_parts(&self) -> (f64, f64, f64, f64) {
        self.mechanics().parts()
    }

    /// Kinetic + potential energy of the mobile bodies plus the energy stored in contacts (J).
    pub fn mechanical_energy(&self) -> f64 {
        self.mechanics().mechanical()
    }

    /// Energy balance residual (J): initial mechanical energy + external work − current
    /// mechanical energy − dissipated. Zero up to the integration error.
    pub fn energy_balance(&self, initial: f64) -> f64 {
        self.energy.balance(&self.mechanics(), initial)
    }

    /// The stability limit of the current state: for every body, the sum over its contacts
    /// (at least `coordination` of them, the missing ones assumed like its stiffest, or like a
    /// contact with an equal fixed sphere at 1 % overlap when it touches nothing) of each
    /// mode's stiffness and damping over the mode's mass — normal (contact mass), tangential
    /// slip–spin (1/m + r²/I per side) and rolling (1/I per side) — and the velocity-Verlet
    /// bound Δt < (2/ω)(√(1 + ζ²) − ζ) of the most restrictive mode.
    pub fn stability_limit(&self, coordination: usize) -> StepLimit {
        step_limit::stability_limit(&self.law, &self.bodies, &self.contacts, coordination)
    }

    /// Sets the time-step policy and the coordination, and resolves it now, from the current
    /// state: derived from the stability limit (at least `coordination` contacts per body, see
    /// [`Engine::stability_limit`]), or given and checked against it, or given and not checked.
    /// Returns the step in use (s). On an error the policy and the step stay as they were.
    pub fn set_time_step(&mut self, step: TimeStep, coordination: usize) -> Result<f64, DemError> {
        let dt = step_limit::resolve(step, || self.stability_limit(coordination))?;
        self.step = StepPolicy {
            policy: step,
            coordination,
            dt: Some(dt),
        };
        self.changed();
        Ok(dt)
    }

    /// The step in use (s), resolving the policy now if it has not been: from the stability
    /// limit of the current state, so call it once the bodies and walls are in. The first step
    /// or run resolves it the same way; after that it stays, whatever is added, until
    /// [`Engine::set_time_step`] (or [`Engine::with_coordination`]) changes it.
    ///
    /// Errors: [`DemError::StepAboveLimit`] for a `Fixed` step above the limit,
    /// [`DemError::BadInput`] for a non-positive step, a safety outside (0, 1], or an `Auto`
    /// step in a scene with no stiffness to derive it from.
    pub fn resolve(&mut self) -> Result<f64, DemError> {
        if let Some(dt) = self.step.dt {
            return Ok(dt);
        }
        let StepPolicy {
            policy,
            coordination,
            ..
        } = self.step;
        self.set_time_step(policy, coordination)
    }
}
