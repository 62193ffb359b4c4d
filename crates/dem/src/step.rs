//! One step, in the order of its stages: the loads (contacts with the bed and walls, mobile
//! pairs, external forces), the kick and drift, the loads at the new state, the closing kick,
//! and now and then the energy-growth check.

use entrain_contact::ContactLaw;

use crate::energy::{ENERGY_CHECK_EVERY, Mechanics};
use crate::{DemError, Engine};

impl<L: ContactLaw> Engine<L> {
    /// One step of the chosen scheme. The first one resolves the time-step policy
    /// ([`Engine::resolve`]) and fails with its error.
    pub fn step(&mut self) -> Result<(), DemError> {
        if !self.evaluated {
            // Nothing is evaluated before the step is known, so this is where it is resolved.
            self.resolve()?;
            self.evaluate(true, self.dt())?;
            self.evaluated = true;
        }
        let dt = self.dt();
        let gravity = self.gravity;
        let external = &self.forcing.external;
        let (bodies, energy) = (&mut self.bodies, &mut self.energy);
        self.integrator
            .kick_drift(bodies, energy, gravity, external, dt, self.time)?;
        self.time += dt;
        self.evaluate(false, dt)?;
        if self.integrator.verlet() {
            self.integrator.closing_kick(&mut self.bodies, gravity, dt);
        }
        self.steps += 1;
        if self.energy.track && self.steps % ENERGY_CHECK_EVERY == 0 {
            let now = Mechanics {
                law: &self.law,
                bodies: &self.bodies,
                contacts: &self.contacts,
                gravity,
                external: &self.forcing.external,
                verlet: self.integrator.verlet(),
            };
            self.energy.check_growth(&now, self.time, dt)?;
        }
        Ok(())
    }

    /// Evaluates the loads. `fresh`: a re-evaluation of a state already evaluated (a force was
    /// added, a velocity set, …), so the contact histories must not advance again, and the kick
    /// it feeds covers only the half step ahead.
    fn evaluate(&mut self, fresh: bool, dt: f64) -> Result<(), DemError> {
        let advance = if fresh { 0.0 } else { dt };
        let track = self.energy.track;
        self.contacts
            .evaluate(&self.law, &mut self.bodies, (self.time, dt, advance), track)?;
        let scheme = self.integrator.scheme;
        self.forcing
            .apply(self.time, dt, scheme, fresh, &mut self.bodies.load);
        if track {
            // Slip happens over the drift just made: count it now, bodies in index order.
            self.energy.account.slip += self.bodies.load.iter().map(|l| l.slip).sum::<f64>();
        }
        Ok(())
    }
}
