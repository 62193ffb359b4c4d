//! One step, in the order of its stages: the loads (contacts with the bed and walls, mobile
//! pairs, external forces), the kick and drift, the loads at the new state, the closing kick,
//! and now and then the energy-growth check.

use entrain_contact::ContactLaw;

use crate::energy::{ENERGY_CHECK_EVERY, Mechanics};
use crate::parallel;
use crate::{DemError, Engine};

impl<L: ContactLaw> Engine<L> {
    /// One step of the chosen scheme. The first one resolves the time-step policy
    /// ([`Engine::resolve`]) and fails with its error.
    pub fn step(&mut self) -> Result<(), DemError> {
        self.prepare()?;
        if self.bodies.len() == 1 {
            return self.step_alone();
        }
        self.step_many()
    }

    /// [`Engine::step`] of a scene of several bodies. Out of line, so that the lone grain's step
    /// does not carry its code: changes to the many-body stages alone had moved the lone
    /// grain's count (1,676.8 instructions with this inlined, 1,670.8 without,
    /// `examples/pocket_steps.rs` under callgrind).
    #[inline(never)]
    fn step_many(&mut self) -> Result<(), DemError> {
        if parallel::from_outside(self.bodies.len()) {
            return rayon::scope(|_| self.step_many_here());
        }
        self.step_many_here()
    }

    /// [`Engine::step_many`] on the thread it is called from.
    fn step_many_here(&mut self) -> Result<(), DemError> {
        let dt = self.dt();
        let gravity = self.gravity;
        let external = &self.forcing.external;
        let (bodies, energy) = (&mut self.bodies, &mut self.energy);
        let half = 0.5 * self.contacts.skin();
        let watch = (self.contacts.pairs.list.listed_at(), half * half);
        let moved = self.integrator.kick_drift(
            bodies,
            energy,
            gravity,
            external,
            dt,
            self.time,
            Some(watch),
        )?;
        self.time += dt;
        self.evaluate_moved(false, dt, moved)?;
        if self.friction.track {
            let ratio2 = self
                .bodies
                .load
                .iter()
                .fold(0.0, |m: f64, l| m.max(l.friction));
            self.friction.note(ratio2, dt);
        }
        if self.integrator.verlet() {
            self.integrator.closing_kick(&mut self.bodies, gravity, dt);
        }
        self.finish_step(dt)
    }

    /// [`Engine::step`] of a scene of one body (the single grain of a threshold search): the
    /// stages in the same order with the same arithmetic, each on body 0 without a loop over
    /// bodies, and no mobile pairs to look for.
    #[inline(always)]
    fn step_alone(&mut self) -> Result<(), DemError> {
        let dt = self.dt();
        let gravity = self.gravity;
        let external = self.forcing.external[0];
        let (bodies, energy) = (&mut self.bodies, &mut self.energy);
        self.integrator
            .kick_drift_one(bodies, energy, gravity, external, dt, self.time)?;
        self.time += dt;
        self.evaluate_alone(dt)?;
        if self.friction.track {
            self.friction.note(self.bodies.load[0].friction, dt);
        }
        if self.integrator.verlet() {
            self.integrator
                .closing_kick_one(&mut self.bodies, gravity, dt);
        }
        self.finish_step(dt)
    }

    /// What a step does first when the loads are not those of the state (the first step, or
    /// one after a change by hand): resolves the time-step policy and evaluates the loads.
    #[inline(always)]
    pub(crate) fn prepare(&mut self) -> Result<(), DemError> {
        if !self.evaluated {
            // Nothing is evaluated before the step is known, so this is where it is resolved.
            self.resolve()?;
            self.evaluate(true, self.dt())?;
            self.evaluated = true;
        }
        Ok(())
    }

    /// Counts the step, and now and then checks the energy for growth.
    #[inline(always)]
    fn finish_step(&mut self, dt: f64) -> Result<(), DemError> {
        self.steps += 1;
        if self.energy.guard() && self.steps % ENERGY_CHECK_EVERY == 0 {
            self.check_growth(dt)?;
        }
        Ok(())
    }

    /// The energy-growth check, out of the step's way.
    #[cold]
    #[inline(never)]
    pub(crate) fn check_growth(&mut self, dt: f64) -> Result<(), DemError> {
        let now = Mechanics {
            law: &self.law,
            bodies: &self.bodies,
            contacts: &self.contacts,
            gravity: self.gravity,
            external: &self.forcing.external,
            verlet: self.integrator.verlet(),
        };
        self.energy.check_growth(&now, self.time, dt)
    }

    /// Evaluates the loads. `fresh`: a re-evaluation of a state already evaluated (a force was
    /// added, a velocity set, …), so the contact histories must not advance again, and the kick
    /// it feeds covers only the half step ahead.
    #[inline(always)]
    fn evaluate(&mut self, fresh: bool, dt: f64) -> Result<(), DemError> {
        self.evaluate_moved(fresh, dt, None)
    }

    /// [`Engine::evaluate`] in a step of a scene of one body: the same stages with the same
    /// arithmetic, the bed's alone. A function of its own so that the mobile pairs' code is not
    /// in it: sharing one function with it, the lone grain's step took 1,670.8 instructions
    /// instead of 1,627.7 (`examples/pocket_steps.rs` under callgrind).
    #[inline(never)]
    fn evaluate_alone(&mut self, dt: f64) -> Result<(), DemError> {
        let track = self.energy.track();
        let clock = (self.time, dt, dt);
        let switches = (track, self.friction.track);
        self.contacts
            .evaluate_alone(&self.law, &mut self.bodies, clock, switches)?;
        let scheme = self.integrator.scheme;
        self.forcing
            .apply(self.time, dt, scheme, false, &mut self.bodies.load);
        if track {
            self.energy.account.slip += self.bodies.load[0].slip;
        }
        Ok(())
    }

    /// [`Engine::evaluate`], told by the drift whether some body has moved half the skin since
    /// the pair list was made (`None`: not tested). Left to the compiler to keep out of line,
    /// as `evaluate` was: inlined into the many-body step it cost the settling scene 6
    /// instructions a particle-step (callgrind, one thread).
    fn evaluate_moved(
        &mut self,
        fresh: bool,
        dt: f64,
        moved: Option<bool>,
    ) -> Result<(), DemError> {
        let advance = if fresh { 0.0 } else { dt };
        let track = self.energy.track();
        let clock = (self.time, dt, advance);
        let switches = (track, self.friction.track);
        self.contacts
            .evaluate(&self.law, &mut self.bodies, clock, switches, moved)?;
        let scheme = self.integrator.scheme;
        self.forcing
            .apply(self.time, dt, scheme, fresh, &mut self.bodies.load);
        if track {
            // Slip happens over the drift just made: count it now, bodies in index order.
            let slip = match &self.bodies.load[..] {
                // A sum of one is that one (the sum of none starts at −0, and −0 + x = x).
                [one] => one.slip,
                all => all.iter().map(|l| l.slip).sum::<f64>(),
            };
            self.energy.account.slip += slip;
        }
        Ok(())
    }
}
