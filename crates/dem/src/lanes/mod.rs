//! Trials side by side: up to `N` runs of one grain each on a fixed bed, one per vector lane,
//! each with its own forcing, stops and candidate list (and its own bed, grain and step, if
//! they differ), each giving the bits of [`Engine::run`] on its own engine.
//!
//! A threshold search asks one question many times over: given this pulse, what does the grain
//! do? The trials differ only in their pulses, so their steps are the same operations on
//! different numbers — what vector instructions do at no extra cost per lane. [`Lanes`] takes
//! the engines of up to `N` trials (clones of one settled engine, each with its own
//! [`crate::ExternalForce`]; or the engines of other scenes under the same law and gravity,
//! such as the pockets of a sampled bed), steps them together, and returns every engine with its
//! [`Outcome`] as its own `run` would have left and returned them, bit for bit
//! (`tests/lanes.rs` checks every field, over slip, travel across pockets with its relisting,
//! and every kind of stop).
//!
//! What the lanes take (else [`Lanes::new`] says which part is missing, and the caller runs
//! the engines one by one): one mobile sphere, plane walls only (a step in which a lane's grain
//! touches a wall, or left one, is that lane's engine's own step), the [`LinearCoulomb`] law under any
//! of its tension and cap-normal conventions and its full or no dashpot while sliding (not the
//! capped sum), velocity Verlet, the energy account cut to its growth check or off
//! ([`EnergyMode::Guard`], [`EnergyMode::Off`]), no friction watch, no orientation and nothing
//! recorded. Those are a threshold search's trials.
//!
//! ```
//! use entrain_contact::{Law, LinearNormal, LinearTangential, NoRolling, Tension};
//! use entrain_dem::lanes::Lanes;
//! use entrain_dem::{Engine, EnergyMode, ExternalForce, FixedSpheres, RunControl, TimeStep};
//! use entrain_pivot::Forcing;
//! use glam::DVec3;
//!
//! let law = Law::new(
//!     LinearNormal::new(1e8, 0.5, Tension::Allowed)?,
//!     LinearTangential::new(1e8, 0.5, 0.5, true)?,
//!     NoRolling,
//! );
//! let bed = FixedSpheres::new(vec![DVec3::ZERO], vec![0.004]);
//! let mut engine = Engine::new(law, bed, DVec3::new(0.0, 0.0, -9.81), TimeStep::Fixed(2e-7));
//! engine.add_sphere(DVec3::new(0.0, 0.0, 0.00799), 0.004, 7850.0);
//! engine.set_energy(EnergyMode::Guard);
//! engine.run_for(1e-3)?;
//! // Four trials: pushes of 0.01 to 0.04 N along x for 0.2 ms.
//! let trials: Vec<_> = (1..=4)
//!     .map(|k| {
//!         let mut e = engine.clone();
//!         let start = e.time();
//!         e.add_force(ExternalForce {
//!             body: 0,
//!             direction: DVec3::X,
//!             history: Forcing::rectangular(0.01 * k as f64, 2e-4).unwrap(),
//!             start,
//!         });
//!         e
//!     })
//!     .collect();
//! let control = RunControl { duration: 5e-4, ..RunControl::default() };
//! let alone = {
//!     let mut e = trials[2].clone();
//!     e.run(&control)?;
//!     e.position(0)
//! };
//! let done = Lanes::<4>::run(trials, &vec![control; 4])?;
//! // The third trial side by side is the third trial alone, to the bit.
//! assert_eq!(done[2].0.position(0), alone);
//! assert!(done[2].1.is_ok());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod math;

pub use math::{M, V, V3, mask};

use entrain_contact::{
    Body, CapNormal, ContactError, ContactLaw, Kinematics, LinearCoulomb, PairMasses, Sliding,
    Tension,
};
use entrain_pivot::{Forcing as History, Shape};
use glam::DVec3;

use crate::bodies::Load;
use crate::control::{Outcome, RunControl, Scheme, StopReason};
use crate::energy::{ENERGY_CHECK_EVERY, EnergyMode};
use crate::run::{Watched, held, quiet, rest_rule, watch_step};
use crate::{DemError, Engine};

/// Why engines cannot run side by side (the caller runs them one by one instead).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum Unsupported {
    /// No engine, or more than the lanes.
    #[error("{given} trials for {lanes} lanes (1 to {lanes} run side by side)")]
    Count {
        /// Engines given.
        given: usize,
        /// Lanes.
        lanes: usize,
    },
    /// The scenes differ or are not what the lanes step.
    #[error("trial {trial}: {what}")]
    Scene {
        /// The first engine that is not.
        trial: usize,
        /// What it has that the lanes do not step.
        what: &'static str,
    },
    /// As many run controls as engines are needed, none recording.
    #[error("run control {trial}: {what}")]
    Control {
        /// The control.
        trial: usize,
        /// What is wrong with it.
        what: &'static str,
    },
}

/// Lane by lane, one fixed sphere of each trial's candidate list (a slot past a lane's list
/// holds a sphere at infinity that never touches), with the history of its contact.
#[derive(Debug, Clone, Copy)]
struct Slot<const N: usize> {
    centre: V3<N>,
    radius: V<N>,
    /// Whether the pair touched at the last evaluation (`history` is then live).
    open: M<N>,
    history: V3<N>,
}

impl<const N: usize> Slot<N> {
    /// Every lane apart.
    fn empty() -> Self {
        Slot {
            centre: V3::splat(DVec3::splat(f64::INFINITY)),
            radius: V::splat(0.0),
            open: M::splat(false),
            history: V3::zero(),
        }
    }
}

/// Lane by lane, a rectangular pulse (read only on the lanes of [`Lanes::pulsed`]).
#[derive(Debug, Clone, Copy)]
struct Pulse<const N: usize> {
    start: V<N>,
    amplitude: V<N>,
    duration: V<N>,
    direction: V3<N>,
}

impl<const N: usize> Pulse<N> {
    /// The external force at the end of a step to `time` (the engine's `Forcing::apply`, the
    /// kick's interval half a step either side, with `Forcing::mean_over`'s rectangular
    /// shortcut), operation for operation, on the lanes it covers: those past the pulse
    /// (no force) and those whose interval lies inside one piece of it. The rest — an
    /// interval across the pulse's start or end, once a run each, or a non-finite time — are
    /// left to their engine's own code.
    #[inline(always)]
    fn external(&self, time: V<N>, dt: V<N>) -> (V3<N>, M<N>) {
        let (before, after) = (0.5 * dt, 0.5 * dt);
        let t = time - self.start;
        let (a, b) = (t - before, t + after);
        let past = a.gt(self.duration);
        let mid = 0.5 * (a + b);
        let zero = V::splat(0.0);
        let across = |cut: V<N>| cut.gt(a).and(cut.lt(b));
        let inside = b
            .gt(a)
            .and(across(zero).or(across(self.duration)).not())
            .and(mid.lt(zero).or(mid.gt(self.duration)).not());
        let half = 0.5 * (b - a);
        let f = self.amplitude * 1.0;
        let total = 0.0 + half * (5.0 / 9.0 * f + 8.0 / 9.0 * f + 5.0 / 9.0 * f);
        let mean = past.select(zero, total / (b - a));
        let external = V3::zero().add(self.direction.times(mean));
        (external, past.or(inside))
    }
}

/// The law's constants, the same on every lane.
#[derive(Debug, Clone, Copy)]
struct Constants {
    gravity: DVec3,
    /// Normal and shear stiffness (N/m), friction coefficient.
    kn: f64,
    ks: f64,
    mu: f64,
    /// Whether the external work is summed and the growth check made ([`EnergyMode::Guard`]).
    guard: bool,
}

/// Lane by lane, what each lane's engine has of its own: its step (s), its grain's radius,
/// inverse mass and inverse inertia, its candidate lists' skin, and the dashpot coefficients
/// against the fixed bed (N s/m) its engine works out from the grain's mass. Per lane, so that
/// trials of other scenes (other pockets, grains or steps) share the lanes.
#[derive(Debug, Clone, Copy)]
struct Grain<const N: usize> {
    dt: V<N>,
    radius: V<N>,
    inv_mass: V<N>,
    inv_inertia: V<N>,
    skin: V<N>,
    cn: V<N>,
    cs: V<N>,
}

/// A step of the lanes with the law's conventions chosen once per run: `CUT` the tension
/// cut-off, `FULL` the shear dashpot kept while sliding, `TOTAL` the Coulomb limit on the total
/// normal force.
type StepFn<const N: usize> = fn(&mut Lanes<N>, M<N>) -> M<N>;

/// [`step_lanes`] as an operation for `pulp::Arch::dispatch`, which runs it compiled for the
/// best instruction set the processor has (AVX2 and FMA where there are, four lanes an
/// instruction; SSE2's two otherwise). The lanes' arithmetic is the same either way: no
/// product and sum is ever fused (Rust contracts none), so the bits do not depend on the
/// processor. In the default build, four lanes took 1,156 instructions a grain-step without
/// this (SSE2) and 627 with it, the rest of the step unchanged (`examples/lane_steps.rs` under
/// callgrind).
struct Dispatched<'a, const N: usize, const CUT: bool, const FULL: bool, const TOTAL: bool> {
    lanes: &'a mut Lanes<N>,
    active: M<N>,
}

impl<const N: usize, const CUT: bool, const FULL: bool, const TOTAL: bool> pulp::WithSimd
    for Dispatched<'_, N, CUT, FULL, TOTAL>
{
    type Output = M<N>;

    // Inlined into pulp's function for the instruction set, so that the step is compiled there
    // (a closure handed to `dispatch` stayed out of line, compiled for SSE2).
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> Self::Output {
        step_lanes::<N, CUT, FULL, TOTAL>(self.lanes, self.active)
    }
}

/// [`step_lanes`] through [`Dispatched`].
fn dispatched<const N: usize, const CUT: bool, const FULL: bool, const TOTAL: bool>(
    lanes: &mut Lanes<N>,
    active: M<N>,
) -> M<N> {
    let arch = lanes.arch;
    arch.dispatch(Dispatched::<N, CUT, FULL, TOTAL> { lanes, active })
}

/// `N` grains of one kind on one fixed bed, one per lane, stepped side by side: the state of
/// every lane and, for each lane, the engine it came from (see the module's documentation for
/// what the engines must be). [`Lanes::step`] steps them all; [`Trials`] runs trials in them.
#[derive(Debug, Clone)]
pub struct Lanes<const N: usize> {
    /// Each lane's engine: its forcing, its growth check's origin, and its state whenever the
    /// lane is written back (a relist, a growth check, the end of its run). Always `N`.
    engines: Vec<Engine<LinearCoulomb>>,
    /// How many of them were given (the rest are copies, never read).
    given: usize,
    c: Constants,
    grain: Grain<N>,
    law: LinearCoulomb,
    step: StepFn<N>,
    position: V3<N>,
    velocity: V3<N>,
    spin: V3<N>,
    /// The loads of the last evaluation, external force included.
    force: V3<N>,
    torque: V3<N>,
    /// The external force of the last evaluation (the engine's `forcing.external`).
    external: V3<N>,
    last_drift: (V3<N>, V3<N>),
    external_work: V<N>,
    time: V<N>,
    steps: [u64; N],
    listed_at: V3<N>,
    slots: Vec<Slot<N>>,
    /// Each lane's candidates: the first so many slots.
    listed: [usize; N],
    /// Lanes whose engine has external forces (the others never add one).
    forced: M<N>,
    /// Lane by lane, the plane walls of the lane's engine (point, unit normal); a lane with
    /// fewer has planes that never touch in the rest.
    walls: Vec<(V3<N>, V3<N>)>,
    /// Lanes whose engine has walls.
    walled: M<N>,
    /// Lanes whose grain touched a wall at the last step (a step of the engine's own).
    on_wall: [bool; N],
    /// Lanes whose one external force is a rectangular pulse on the grain, and its start (s,
    /// engine time), amplitude (N), duration (s) and direction: such a lane's forcing is
    /// evaluated here, side by side, away from the pulse's two ends.
    pulsed: M<N>,
    pulse: Pulse<N>,
    /// Whether the lanes hold their engines' states (loaded at the first step).
    started: bool,
    /// The instruction sets found at [`Lanes::new`].
    arch: pulp::Arch,
    /// The errors of the lanes a step failed, until taken ([`Lanes::error`]): kept here, so
    /// that a step returns a mask instead of `N` errors' room to fill and copy.
    errors: [Option<DemError>; N],
    /// Where the forcing adds its force, which the lanes take from the forcing itself.
    scratch: [Load; 1],
}

/// What an engine has that the lanes do not step, if anything (its policy resolved).
fn refusal(e: &mut Engine<LinearCoulomb>) -> Option<&'static str> {
    let why = if e.bodies.len() != 1 {
        "not one mobile sphere"
    } else if e
        .contacts
        .bed
        .walls
        .iter()
        .any(|w| !matches!(w, crate::Wall::Plane(_)))
    {
        "a wall of another shape than a plane"
    } else if e.integrator.scheme != Scheme::VelocityVerlet {
        "not velocity Verlet"
    } else if e.energy.mode == EnergyMode::Account {
        "the whole energy account (lanes keep its growth check)"
    } else if e.friction.track {
        "the friction watched"
    } else if e.bodies.track_orientation {
        "the orientation tracked"
    } else if e.law.tangential.sliding() == Sliding::CapSum {
        "the Coulomb cap on spring and dashpot together"
    } else if e.resolve().is_err() {
        "a time step the engine refuses (run it alone for the error)"
    } else {
        return None;
    };
    Some(why)
}

/// Whether `e` steps as `e0` does: the same law, gravity and energy mode (the bed, the grain,
/// the step and the skin are each lane's own).
fn alike(e: &Engine<LinearCoulomb>, e0: &Engine<LinearCoulomb>) -> bool {
    e.law == e0.law && e.gravity == e0.gravity && e.energy.mode == e0.energy.mode
}

/// Another law, gravity or energy mode than the lanes'.
const UNLIKE: &str = "another law, gravity or energy mode than the lanes'";

impl<const N: usize> Lanes<N> {
    /// The lanes of up to `N` engines, each with one mobile sphere under the same law and
    /// gravity (their forcing, state, bed, grain and step are each their own). Lanes past the
    /// engines given step copies of the last, never read.
    pub fn new(mut engines: Vec<Engine<LinearCoulomb>>) -> Result<Self, Unsupported> {
        if engines.is_empty() || engines.len() > N {
            return Err(Unsupported::Count {
                given: engines.len(),
                lanes: N,
            });
        }
        let scene = |trial, what| Unsupported::Scene { trial, what };
        for (t, e) in engines.iter_mut().enumerate() {
            if let Some(why) = refusal(e) {
                return Err(scene(t, why));
            }
        }
        if let Some(t) = (1..engines.len()).find(|&t| !alike(&engines[t], &engines[0])) {
            return Err(scene(t, UNLIKE));
        }
        let given = engines.len();
        while engines.len() < N {
            engines.push(engines[given - 1].clone());
        }
        let e0 = &engines[0];
        let law = e0.law;
        let c = Constants {
            gravity: e0.gravity,
            kn: law.normal.stiffness(),
            ks: law.tangential.stiffness(),
            mu: law.tangential.friction(),
            guard: e0.energy.mode == EnergyMode::Guard,
        };
        let cut = law.normal.tension() == Tension::CutOff;
        let full = law.tangential.sliding() == Sliding::FullDashpot;
        let total = law.tangential.cap_normal() == CapNormal::Total;
        let step: StepFn<N> = match (cut, full, total) {
            (false, false, false) => dispatched::<N, false, false, false>,
            (false, false, true) => dispatched::<N, false, false, true>,
            (false, true, false) => dispatched::<N, false, true, false>,
            (false, true, true) => dispatched::<N, false, true, true>,
            (true, false, false) => dispatched::<N, true, false, false>,
            (true, false, true) => dispatched::<N, true, false, true>,
            (true, true, false) => dispatched::<N, true, true, false>,
            (true, true, true) => dispatched::<N, true, true, true>,
        };
        Ok(Lanes {
            engines,
            given,
            c,
            grain: Grain {
                dt: V::splat(0.0),
                radius: V::splat(0.0),
                inv_mass: V::splat(0.0),
                inv_inertia: V::splat(0.0),
                skin: V::splat(0.0),
                cn: V::splat(0.0),
                cs: V::splat(0.0),
            },
            law,
            step,
            position: V3::zero(),
            velocity: V3::zero(),
            spin: V3::zero(),
            force: V3::zero(),
            torque: V3::zero(),
            external: V3::zero(),
            last_drift: (V3::zero(), V3::zero()),
            external_work: V::splat(0.0),
            time: V::splat(0.0),
            steps: [0; N],
            listed_at: V3::zero(),
            slots: vec![],
            listed: [0; N],
            forced: M::splat(false),
            walls: vec![],
            walled: M::splat(false),
            on_wall: [false; N],
            pulsed: M::splat(false),
            pulse: Pulse {
                start: V::splat(0.0),
                amplitude: V::splat(0.0),
                duration: V::splat(0.0),
                direction: V3::zero(),
            },
            started: false,
            arch: pulp::Arch::new(),
            errors: std::array::from_fn(|_| None),
            scratch: [Load::default()],
        })
    }

    /// Lane `l`'s engine's first step's own start (the loads evaluated afresh where they are
    /// not those of the state), made by the engine itself, and the lane loaded from it.
    fn start(&mut self, l: usize) -> Result<(), DemError> {
        let prepared = self.engines[l].prepare();
        self.load(l);
        prepared
    }

    /// Lane `l` from its engine's state.
    fn load(&mut self, l: usize) {
        let e = &self.engines[l];
        let b = &e.bodies;
        self.position.set(l, b.position[0]);
        self.velocity.set(l, b.velocity[0]);
        self.spin.set(l, b.angular_velocity[0]);
        self.force.set(l, b.load[0].force);
        self.torque.set(l, b.load[0].torque);
        self.external.set(l, e.forcing.external[0]);
        self.last_drift.0.set(l, e.energy.last_drift[0].0);
        self.last_drift.1.set(l, e.energy.last_drift[0].1);
        self.external_work.0[l] = e.energy.account.external_work;
        self.time.0[l] = e.time;
        self.steps[l] = e.steps;
        self.forced.0[l] = mask(!e.forcing.forces.is_empty());
        let planes = &e.contacts.bed.walls;
        // Below its plane by an infinite distance: never touched.
        let never = (DVec3::new(0.0, 0.0, f64::NEG_INFINITY), DVec3::Z);
        if planes.len() > self.walls.len() {
            let never = (V3::splat(never.0), V3::splat(never.1));
            self.walls.resize(planes.len(), never);
        }
        for (k, slot) in self.walls.iter_mut().enumerate() {
            let (point, normal) = match planes.get(k) {
                Some(crate::Wall::Plane(p)) => (p.point, p.normal),
                _ => never,
            };
            slot.0.set(l, point);
            slot.1.set(l, normal);
        }
        self.walled.0[l] = mask(!planes.is_empty());
        self.on_wall[l] = e.contacts.bed.touches_a_wall(0);
        let g = &mut self.grain;
        let inv_mass = b.inv_mass[0];
        let (cn, cs) = e.law.coefficients(PairMasses::against_fixed(inv_mass));
        g.dt.0[l] = e.dt();
        g.radius.0[l] = b.radius[0];
        g.inv_mass.0[l] = inv_mass;
        g.inv_inertia.0[l] = b.inv_inertia[0];
        g.skin.0[l] = e.contacts.skin();
        g.cn.0[l] = cn;
        g.cs.0[l] = cs;
        let pulse = match e.forcing.forces.as_slice() {
            [f] if f.body == 0 => match f.history {
                History::Pulse {
                    shape: Shape::Rectangular,
                    amplitude,
                    duration,
                } => Some((f.start, amplitude, duration, f.direction)),
                _ => None,
            },
            _ => None,
        };
        self.pulsed.0[l] = mask(pulse.is_some());
        if let Some((start, amplitude, duration, direction)) = pulse {
            self.pulse.start.0[l] = start;
            self.pulse.amplitude.0[l] = amplitude;
            self.pulse.duration.0[l] = duration;
            self.pulse.direction.set(l, direction);
        }
        self.listed_at.set(l, e.contacts.bed.listed_at(0));
        let listed: Vec<_> = e.contacts.bed.listed(0).collect();
        if listed.len() > self.slots.len() {
            self.slots.resize(listed.len(), Slot::empty());
        }
        for (k, slot) in self.slots.iter_mut().enumerate() {
            let (centre, radius, open, history) = match listed.get(k) {
                Some(n) => (n.centre, n.radius, n.open, n.state.1),
                None => (DVec3::splat(f64::INFINITY), 0.0, false, DVec3::ZERO),
            };
            slot.centre.set(l, centre);
            slot.radius.0[l] = radius;
            slot.open.0[l] = mask(open);
            slot.history.set(l, history);
        }
        self.listed[l] = listed.len();
    }

    /// Drops the slots past the longest list of the `active` lanes: every lane pays for every
    /// slot, so a list a run made long while it travelled must not outlast the run. (The
    /// lanes outside `active` are never read; their lists are cut to match.)
    fn compact(&mut self, active: M<N>) {
        let k = (0..N)
            .filter(|&l| active.at(l))
            .map(|l| self.listed[l])
            .max()
            .unwrap_or(0);
        self.slots.truncate(k);
        for listed in &mut self.listed {
            *listed = (*listed).min(k);
        }
    }

    /// Lane `l`'s state into its engine `l`, as the engine's own steps would have left it.
    fn store(&mut self, l: usize) {
        let e = &mut self.engines[l];
        let b = &mut e.bodies;
        b.position[0] = self.position.get(l);
        b.velocity[0] = self.velocity.get(l);
        b.angular_velocity[0] = self.spin.get(l);
        // Under the growth check alone the dashpots' and slip's parts are never summed.
        b.load[0] = Load {
            force: self.force.get(l),
            torque: self.torque.get(l),
            ..Load::default()
        };
        e.forcing.external[0] = self.external.get(l);
        e.energy.last_drift[0] = (self.last_drift.0.get(l), self.last_drift.1.get(l));
        e.energy.account.external_work = self.external_work.0[l];
        e.time = self.time.0[l];
        e.steps = self.steps[l];
        let slots = &self.slots[..self.listed[l]];
        e.contacts.bed.set_states(
            0,
            slots
                .iter()
                .map(|s| (s.open.at(l), ((), s.history.get(l), ()))),
        );
    }

    /// Makes lane `l`'s candidate list afresh, as the engine does once the grain has drifted
    /// half the skin: through its own engine, so the list and its carried histories are the
    /// engine's.
    #[cold]
    #[inline(never)]
    fn relist(&mut self, l: usize) {
        self.store(l);
        let e = &mut self.engines[l];
        let body = e.bodies.body(0);
        let skin = e.contacts.skin();
        e.contacts.bed.relist(0, &body, skin);
        self.load(l);
    }

    /// One step of every lane; lanes outside `active` are stepped too but never read (their
    /// errors and lists are not looked at). Returns the active lanes that failed, whose errors
    /// [`Lanes::error`] gives. The first step loads the lanes from their engines (and returns
    /// those that failed there, if any).
    pub fn step(&mut self, active: M<N>) -> M<N> {
        if !self.started {
            self.started = true;
            for l in 0..N {
                self.errors[l] = self.start(l).err();
            }
            let failed = M(std::array::from_fn(|l| mask(self.errors[l].is_some())));
            if failed.any() {
                return failed;
            }
        }
        self.step_all(active)
    }

    /// One step of the lanes (see [`Lanes::step`]): first, the lanes whose grain touches a
    /// wall after this step's drift, or touched one at the last, by their engines' own step
    /// (the lanes have no wall contacts of their own); the others side by side.
    fn step_all(&mut self, active: M<N>) -> M<N> {
        let alone = if self.walled.and(active).any() {
            self.near_walls(active)
        } else {
            M::splat(false)
        };
        if !alone.any() {
            return (self.step)(self, active);
        }
        let results: [Option<Result<(), DemError>>; N] = std::array::from_fn(|l| {
            alone.at(l).then(|| {
                self.store(l);
                self.engines[l].step()
            })
        });
        let mut failed = (self.step)(self, active.and(alone.not()));
        for (l, result) in results.into_iter().enumerate() {
            if let Some(result) = result {
                self.load(l);
                self.errors[l] = result.err();
                failed.0[l] = mask(self.errors[l].is_some());
            }
        }
        failed
    }

    /// The `active` walled lanes whose grain, drifted as this step will drift it, touches one
    /// of its walls (the engine's own test, `Wall::contact`: the overlap positive), or whose
    /// grain touched one at the last step (its contact must close in the engine).
    #[cold]
    #[inline(never)]
    fn near_walls(&self, active: M<N>) -> M<N> {
        let g = &self.grain;
        M(std::array::from_fn(|l| {
            if !(active.at(l) && self.walled.at(l)) {
                return 0;
            }
            if self.on_wall[l] {
                return u64::MAX;
            }
            // The kick and drift of `step_lanes`, operation for operation.
            let kick = 0.5 * g.dt.0[l];
            let v = self.velocity.get(l)
                + kick * (self.force.get(l) * g.inv_mass.0[l] + self.c.gravity);
            let p = self.position.get(l) + g.dt.0[l] * v;
            let touches = self.walls.iter().any(|(point, normal)| {
                let overlap = g.radius.0[l] - (p - point.get(l)).dot(normal.get(l));
                overlap > 0.0
            });
            mask(touches)
        }))
    }

    /// Lane `l`'s error from the last step that failed it, taken.
    pub fn error(&mut self, l: usize) -> Option<DemError> {
        self.errors[l].take()
    }

    /// The engines given, each with its lane's state written back.
    pub fn into_engines(mut self) -> Vec<Engine<LinearCoulomb>> {
        if self.started {
            for l in 0..self.given {
                self.store(l);
            }
        }
        self.engines.truncate(self.given);
        self.engines
    }

    /// Runs engine `t` with `controls[t]`, every run side by side, as [`Engine::run`] would run
    /// each alone; returns each engine, at its run's end, with its outcome. An error of one run
    /// ends that run only.
    ///
    /// Outcomes are those of `Engine::run` in every field but `wall_seconds` (the wall time
    /// from the start of all the runs to the end of this one).
    #[allow(clippy::type_complexity)]
    pub fn run(
        engines: Vec<Engine<LinearCoulomb>>,
        controls: &[RunControl],
    ) -> Result<Vec<(Engine<LinearCoulomb>, Result<Outcome, DemError>)>, Unsupported> {
        if controls.len() != engines.len() {
            return Err(Unsupported::Control {
                trial: controls.len().min(engines.len()),
                what: "not one run control per engine",
            });
        }
        let Some(first) = engines.first().cloned() else {
            return Err(Unsupported::Count { given: 0, lanes: N });
        };
        if engines.len() > N {
            return Err(Unsupported::Count {
                given: engines.len(),
                lanes: N,
            });
        }
        let mut trials = Trials::<usize, N>::new(first)?;
        let mut done: Vec<Option<_>> = (0..engines.len()).map(|_| None).collect();
        for (t, (e, c)) in engines.into_iter().zip(controls).enumerate() {
            let finished = trials.admit(e, c.clone(), t).map_err(|r| match r.why {
                Unsupported::Scene { what, .. } => Unsupported::Scene { trial: t, what },
                Unsupported::Control { what, .. } => Unsupported::Control { trial: t, what },
                other => other,
            })?;
            if let Some(f) = finished {
                done[f.tag] = Some((f.engine, f.outcome));
            }
        }
        while !trials.is_idle() {
            for f in trials.advance(usize::MAX) {
                done[f.tag] = Some((f.engine, f.outcome));
            }
        }
        Ok(done
            .into_iter()
            .map(|d| d.expect("every run ends"))
            .collect())
    }
}

/// A run that has ended in a lane of [`Trials`]: its tag, its engine at the end, its outcome.
#[derive(Debug)]
pub struct Finished<T> {
    /// What the run was admitted with.
    pub tag: T,
    /// The engine, as its own run would have left it.
    pub engine: Engine<LinearCoulomb>,
    /// The outcome, as its own run would have returned it (`wall_seconds` from its admission).
    pub outcome: Result<Outcome, DemError>,
}

/// A run [`Trials::admit`] did not take, with what it was given.
#[derive(Debug)]
pub struct Refused<T> {
    /// Why.
    pub why: Unsupported,
    /// The engine, as given.
    pub engine: Engine<LinearCoulomb>,
    /// The control, as given.
    pub control: RunControl,
    /// The tag, as given.
    pub tag: T,
}

/// A run in a lane: its control and what it keeps as [`Engine::run`] does.
struct Running<T> {
    tag: T,
    control: RunControl,
    start: f64,
    start_steps: u64,
    /// When the time limit is reached (s, engine time): the end less half a step.
    last: f64,
    forcing_end: f64,
    follow: Option<crate::run::Follow>,
    rest: Option<(f64, f64, f64)>,
    quiet_since: Option<f64>,
    out: Outcome,
    clock: std::time::Instant,
}

/// Runs admitted one by one into `N` lanes and stepped side by side, each with its own stops,
/// each ending as its own [`Engine::run`] would (bit for bit) and leaving its lane free for the
/// next: what a pool of threshold searches feeds, trial by trial, so that the lanes stay full
/// while searches wait on their answers. `T` tags each run for whoever admitted it.
#[derive(Debug)]
pub struct Trials<T, const N: usize> {
    lanes: Lanes<N>,
    running: Vec<Option<Running<T>>>,
    active: M<N>,
}

impl<T> std::fmt::Debug for Running<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Running")
            .field("start", &self.start)
            .finish()
    }
}

impl<T, const N: usize> Trials<T, N> {
    /// Empty lanes for runs of engines like `template` (the same law, gravity and energy mode;
    /// see the module's documentation for what the lanes step).
    pub fn new(template: Engine<LinearCoulomb>) -> Result<Self, Unsupported> {
        let mut lanes = Lanes::<N>::new(vec![template])?;
        lanes.started = true;
        for l in 0..N {
            lanes.load(l);
        }
        Ok(Self {
            lanes,
            running: (0..N).map(|_| None).collect(),
            active: M::splat(false),
        })
    }

    /// Free lanes.
    pub fn free(&self) -> usize {
        self.running.iter().filter(|r| r.is_none()).count()
    }

    /// Whether no run is in the lanes.
    pub fn is_idle(&self) -> bool {
        !self.active.any()
    }

    /// Puts `engine`'s run with `control` in a free lane. A run that fails at its start (the
    /// engine's first evaluation) is returned finished at once. Refused, with everything given
    /// back, when no lane is free or the engine or the control is not what the lanes run.
    pub fn admit(
        &mut self,
        mut engine: Engine<LinearCoulomb>,
        control: RunControl,
        tag: T,
    ) -> Result<Option<Finished<T>>, Box<Refused<T>>> {
        let refused = |why, engine, control, tag| {
            Box::new(Refused {
                why,
                engine,
                control,
                tag,
            })
        };
        let Some(l) = self.running.iter().position(Option::is_none) else {
            let full = Unsupported::Count {
                given: N + 1,
                lanes: N,
            };
            return Err(refused(full, engine, control, tag));
        };
        let scene = |what| Unsupported::Scene { trial: l, what };
        if let Some(why) = refusal(&mut engine) {
            return Err(refused(scene(why), engine, control, tag));
        }
        if !alike(&engine, &self.lanes.engines[0]) {
            return Err(refused(scene(UNLIKE), engine, control, tag));
        }
        if control.record != crate::Recorders::default() {
            let what = "a recorder (lanes record nothing)";
            let why = Unsupported::Control { trial: l, what };
            return Err(refused(why, engine, control, tag));
        }
        let clock = std::time::Instant::now();
        let dt = engine.dt();
        // As `Engine::run` starts, and its watch made before the engine's first step.
        engine.friction.reset();
        let start = engine.time;
        // The last kick of a pulse stands for the half step past its end.
        let forcing_end = engine.forcing_end() + dt;
        let follow = engine.follow(&control, true, start, forcing_end);
        let mut run = Running {
            start,
            start_steps: engine.steps,
            last: start + control.duration - 0.5 * dt,
            forcing_end,
            follow,
            rest: rest_rule(&control.stops),
            quiet_since: None,
            out: Outcome::starting(dt, engine.energy.account),
            clock,
            control,
            tag,
        };
        self.lanes.engines[l] = engine;
        if let Err(e) = self.lanes.start(l) {
            run.out.wall_seconds = run.clock.elapsed().as_secs_f64();
            let engine = self.lanes.engines[l].clone();
            return Ok(Some(Finished {
                tag: run.tag,
                engine,
                outcome: Err(e),
            }));
        }
        self.running[l] = Some(run);
        self.active.0[l] = u64::MAX;
        Ok(None)
    }

    /// Steps the lanes until a run ends or `max_steps` steps are taken (or at once when no run
    /// is in them); returns the runs that ended.
    pub fn advance(&mut self, max_steps: usize) -> Vec<Finished<T>> {
        let mut done = vec![];
        for _ in 0..max_steps {
            if !self.active.any() {
                break;
            }
            for l in 0..N {
                if self.active.at(l)
                    && let Some(run) = &self.running[l]
                    && self.lanes.time.0[l] >= run.last
                {
                    done.push(self.finish(l, Ok(StopReason::TimeLimit)));
                }
            }
            if !self.active.any() {
                break;
            }
            let failed = self.lanes.step_all(self.active);
            for l in 0..N {
                if !self.active.at(l) {
                    continue;
                }
                if failed.at(l)
                    && let Some(e) = self.lanes.error(l)
                {
                    done.push(self.finish(l, Err(e)));
                    continue;
                }
                let run = self.running[l].as_mut().expect("an active lane runs");
                let view = Lane {
                    lanes: &self.lanes,
                    l,
                };
                if let Some(f) = &mut run.follow
                    && let Some(reason) = watch_step(&view, f, &run.control.stops, &mut run.out)
                {
                    done.push(self.finish(l, Ok(reason)));
                    continue;
                }
                if let Some((speed, spin, hold)) = run.rest {
                    let lanes = &self.lanes;
                    let time = lanes.time.0[l];
                    let still = quiet(lanes.velocity.get(l), lanes.spin.get(l), speed, spin);
                    if time > run.forcing_end && held(still, time, hold, &mut run.quiet_since) {
                        done.push(self.finish(l, Ok(StopReason::AtRest)));
                    }
                }
            }
            if !done.is_empty() {
                break;
            }
        }
        done
    }

    /// Ends lane `l`'s run with `result`, as `Engine::run` ends, and frees the lane.
    fn finish(&mut self, l: usize, result: Result<StopReason, DemError>) -> Finished<T> {
        self.lanes.store(l);
        self.active.0[l] = 0;
        self.lanes.compact(self.active);
        let run = self.running[l].take().expect("an active lane runs");
        let e = self.lanes.engines[l].clone();
        let mut out = run.out;
        out.wall_seconds = run.clock.elapsed().as_secs_f64();
        let outcome = result.map(|reason| {
            out.reason = reason;
            out.time = e.time - run.start;
            out.steps = e.steps - run.start_steps;
            out.energy = e.energy.account;
            out.friction = e.friction_use();
            out
        });
        Finished {
            tag: run.tag,
            engine: e,
            outcome,
        }
    }
}

/// One lane as the watch of a run reads it.
struct Lane<'a, const N: usize> {
    lanes: &'a Lanes<N>,
    l: usize,
}

impl<const N: usize> Watched for Lane<'_, N> {
    fn time(&self) -> f64 {
        self.lanes.time.0[self.l]
    }
    fn gravity(&self) -> DVec3 {
        self.lanes.c.gravity
    }
    fn position(&self, _: usize) -> DVec3 {
        self.lanes.position.get(self.l)
    }
    fn velocity(&self, _: usize) -> DVec3 {
        self.lanes.velocity.get(self.l)
    }
    fn angular_velocity(&self, _: usize) -> DVec3 {
        self.lanes.spin.get(self.l)
    }
    fn kinetic(&self, _: usize) -> f64 {
        // As `Mechanics::body_kinetic`, operation for operation.
        let (g, l) = (&self.lanes.grain, self.l);
        0.5 * self.velocity(0).length_squared() / g.inv_mass.0[l]
            + 0.5 * self.angular_velocity(0).length_squared() / g.inv_inertia.0[l]
    }
    fn kinetic_and_stored(&self, _: usize) -> f64 {
        // As `Mechanics::body_energy`: the candidates in list order, each touching one with its
        // live history (no mobile pairs here). A grain on a wall took this step in its engine
        // (`Lanes::step_all`), whose state is then the lane's: its own sum counts the wall too.
        let (lanes, l) = (self.lanes, self.l);
        if lanes.on_wall[l] {
            return lanes.engines[l].kinetic_and_stored(0);
        }
        let a = Body {
            position: self.position(0),
            velocity: self.velocity(0),
            angular_velocity: self.angular_velocity(0),
            radius: lanes.grain.radius.0[l],
            inv_mass: lanes.grain.inv_mass.0[l],
        };
        let mut stored = 0.0;
        for s in &lanes.slots[..lanes.listed[l]] {
            let live = if s.open.at(l) {
                ((), s.history.get(l), ())
            } else {
                Default::default()
            };
            if let Ok(Some(kin)) = Kinematics::sphere_fixed(&a, s.centre.get(l), s.radius.0[l]) {
                stored += lanes.law.stored_energy(&kin, &live);
            }
        }
        self.kinetic(0) + stored
    }
}

/// One step of every lane, the engine's one-grain step (`Engine::step` of a lone sphere: kick
/// and drift, the candidates against the bed, the forcing, the closing kick, the growth check)
/// with its branches made selections, so each lane's bits are those of its engine's step.
/// `CUT`, `FULL`, `TOTAL`: the law's conventions ([`StepFn`]).
#[inline(always)]
fn step_lanes<const N: usize, const CUT: bool, const FULL: bool, const TOTAL: bool>(
    s: &mut Lanes<N>,
    active: M<N>,
) -> M<N> {
    let (c, g) = (s.c, s.grain);
    let splat = V::<N>::splat;
    let (dt, kick) = (g.dt, 0.5 * g.dt);
    let gravity = V3::splat(c.gravity);
    let (inv_mass, inv_inertia) = (g.inv_mass, g.inv_inertia);
    // Kick and drift (`Kick::body`: the loads of the last evaluation, then the drift).
    s.velocity = s
        .velocity
        .add(s.force.times(inv_mass).add(gravity).scaled(kick));
    s.spin = s.spin.add(s.torque.scaled(kick).times(inv_inertia));
    let drift = (s.velocity.scaled(dt), s.spin.scaled(dt));
    s.position = s.position.add(drift.0);
    if c.guard {
        let mean = s.last_drift.0.add(drift.0).scaled(splat(0.5));
        s.external_work = s.external_work + s.external.dot(mean);
        s.last_drift = drift;
    }
    let sum = s.position.element_sum() + s.velocity.element_sum() + s.spin.element_sum();
    let finite = sum.finite();
    let before = s.time;
    s.time = s.time + dt;
    // The candidate lists of lanes that have drifted half the skin since they were made.
    let half = 0.5 * g.skin;
    let moved = s.position.sub(s.listed_at);
    let relist = moved.dot(moved).gt(half * half).and(active);
    if relist.any() {
        for l in 0..N {
            if relist.at(l) {
                s.relist(l);
            }
        }
    }
    // The candidates (`fixed_spheres`, `Kinematics::sphere_fixed_at`, `LinearNormal`,
    // `SpringSlider::step` with `rotate_history_at`), each lane's sum in list order.
    let (p, v, w) = (s.position, s.velocity, s.spin);
    let ra = g.radius;
    let (kn, ks, cn, cs) = (c.kn, c.ks, g.cn, g.cs);
    let zero = V3::zero();
    let (mut force, mut torque) = (zero, zero);
    let (mut coincident, mut deep) = (M::splat(false), M::splat(false));
    for slot in &mut s.slots {
        let d = p.sub(slot.centre);
        let distance2 = d.dot(d);
        let dist = distance2.sqrt();
        let reach = ra + slot.radius;
        let overlap = reach - dist;
        let normal = d.times(dist * (1.0 / distance2));
        let touching = distance2.lt(reach * reach).and(distance2.gt(splat(0.0)));
        coincident = coincident.or(distance2.eq(splat(0.0)));
        deep = deep.or(touching.and(overlap.gt(0.1 * ra).or(overlap.gt(0.1 * slot.radius))));
        let branch = normal.scaled(-(ra - 0.5 * overlap));
        let relative = v.add(w.cross(branch));
        let rate = -v.dot(normal);
        let tangential = relative.add(normal.scaled(rate));
        let spin_n = w.scaled(splat(0.5)).dot(normal);
        // The normal force (`combine`).
        let elastic = kn * overlap;
        let mut total = elastic + cn * rate;
        if CUT {
            total = total.lt(splat(0.0)).select(splat(0.0), total);
        }
        let limit = c.mu * if TOTAL { total.abs() } else { elastic };
        // The history carried into this step's tangent plane (`rotate_history_at`); a contact
        // that opens starts from none.
        let h = slot.open.select3(slot.history, zero);
        let length2 = h.dot(h);
        let inv_length2 = 1.0 / length2;
        let along = h.dot(normal);
        let turned = h
            .sub(normal.scaled(along))
            .add(normal.cross(h).scaled(dt).times(spin_n));
        let share = along * along * inv_length2;
        let twist = spin_n * dt;
        let t2 = twist * twist;
        let u = share * (1.0 + t2) - t2;
        let small = turned.add(turned.times(0.5 * u));
        let empty = length2.eq(splat(0.0));
        let near = u.abs().lt(splat(1e-8));
        // The rescaled turn (a division and a root) only where a lane takes it: in a rolling
        // or resting contact the history stays in the tangent plane and every lane takes the
        // small turn, and the other lanes' values are never read (nor are inactive lanes').
        let rotated = if near.or(empty).not().and(active).any() {
            let turned2 = turned.dot(turned);
            let large = turned2
                .eq(splat(0.0))
                .select3(zero, turned.times((length2 / turned2).sqrt()));
            near.select3(small, large)
        } else {
            small
        };
        let carried = empty.select3(h, rotated);
        let trial = carried.add(tangential.times(dt));
        // The Coulomb slider; its projection (two divisions and a root) only where a lane
        // slides, for the same reason.
        let sliding = ((ks * ks) * trial.dot(trial)).gt(limit * limit);
        let history = if sliding.and(active).any() {
            let allowed = limit / ks;
            sliding.select3(trial.times(allowed / trial.dot(trial).sqrt()), trial)
        } else {
            trial
        };
        let dashpot = tangential.scaled(-cs);
        let viscous = if FULL {
            dashpot
        } else {
            sliding.select3(zero, dashpot)
        };
        let shear = viscous.sub(history.scaled(splat(ks)));
        let out = normal.scaled(total).add(shear);
        force = touching.select3(force.add(out), force);
        torque = touching.select3(torque.add(branch.cross(shear)), torque);
        slot.history = touching.select3(history, slot.history);
        slot.open = touching;
    }
    s.force = force;
    s.torque = torque;
    // The forcing: a rectangular pulse side by side; any other, and a pulse's two ends, by the
    // lane's engine's own quadrature (hinted, as in its run).
    let (external, covered) = s.pulse.external(s.time, dt);
    let covered = covered.and(s.pulsed);
    s.external = covered.select3(external, s.external);
    let alone = s.forced.and(covered.not()).and(active);
    for l in 0..N {
        if alone.at(l) {
            let e = &mut s.engines[l];
            e.forcing.apply(
                s.time.0[l],
                g.dt.0[l],
                Scheme::VelocityVerlet,
                false,
                &mut s.scratch,
            );
            s.external.set(l, e.forcing.external[0]);
        }
    }
    s.force = s.forced.select3(s.force.add(s.external), s.force);
    // The closing kick (`half_kick`).
    s.velocity = s
        .velocity
        .add(s.force.times(inv_mass).add(gravity).scaled(kick));
    s.spin = s.spin.add(s.torque.scaled(kick).times(inv_inertia));
    for l in 0..N {
        s.steps[l] += 1;
    }
    let failed = finite.not().or(coincident).or(deep).and(active);
    let check = c.guard && s.steps.iter().any(|n| n % ENERGY_CHECK_EVERY == 0);
    if !failed.any() && !check {
        return failed;
    }
    lane_errors(s, active, (finite, coincident, deep), before)
}

/// The errors of a step's lanes, in the order the engine's step meets them (a non-finite state
/// after the drift, coincident centres, an overlap too deep), and the growth check on the
/// lanes whose step count calls for it; kept in [`Lanes::errors`], the lanes that failed
/// returned.
#[cold]
#[inline(never)]
fn lane_errors<const N: usize>(
    s: &mut Lanes<N>,
    active: M<N>,
    (finite, coincident, deep): (M<N>, M<N>, M<N>),
    before: V<N>,
) -> M<N> {
    let mut failed = M::splat(false);
    for l in 0..N {
        let dt = s.grain.dt.0[l];
        s.errors[l] = lane_error(s, active, (finite, coincident, deep), before, dt, l);
        failed.0[l] = mask(s.errors[l].is_some());
    }
    failed
}

/// Lane `l`'s error of [`lane_errors`].
fn lane_error<const N: usize>(
    s: &mut Lanes<N>,
    active: M<N>,
    (finite, coincident, deep): (M<N>, M<N>, M<N>),
    before: V<N>,
    dt: f64,
    l: usize,
) -> Option<DemError> {
    {
        if !active.at(l) {
            return None;
        }
        let unstable = |time, what| DemError::Unstable {
            body: 0,
            time,
            what,
            dt,
        };
        if !finite.at(l) {
            return Some(unstable(before.0[l], "non-finite state"));
        }
        if coincident.at(l) {
            return Some(ContactError::CoincidentCentres.into());
        }
        if deep.at(l) {
            return Some(unstable(s.time.0[l], "overlap beyond 10 % of a radius"));
        }
        if s.c.guard && s.steps[l] % ENERGY_CHECK_EVERY == 0 {
            s.store(l);
            return s.engines[l].check_growth(dt).err();
        }
        None
    }
}
