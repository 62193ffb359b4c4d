//! External forces: force histories on given bodies, applied as their mean over the interval a
//! kick stands for.

use entrain_pivot::Forcing as History;
use glam::DVec3;

use crate::bodies::Load;
use crate::control::Scheme;

/// An external force on one body: a direction and a force history (N) along it.
#[derive(Debug, Clone)]
pub struct ExternalForce {
    /// The body it acts on.
    pub body: usize,
    /// Unit direction.
    pub direction: DVec3,
    /// F(t) along the direction; `t` counts from `start`.
    pub history: History,
    /// When the history starts (s).
    pub start: f64,
}

impl ExternalForce {
    /// When the force is over for good (s, engine time).
    pub fn end(&self) -> f64 {
        self.start + self.history.end()
    }
}

/// The external forces and, per body, their sum at the last evaluation.
#[derive(Debug, Clone, Default)]
pub(crate) struct Forcing {
    pub forces: Vec<ExternalForce>,
    /// Per body (N): what the energy account charges the drift with.
    pub external: Vec<DVec3>,
    /// Per force: where in a tabulated history the last evaluation was (a hint; any value is
    /// correct), so a long record costs a step no more than a pulse.
    hints: Vec<usize>,
}

impl Forcing {
    pub fn push_body(&mut self) {
        self.external.push(DVec3::ZERO);
    }

    pub fn clear(&mut self) {
        self.forces.clear();
        self.external.iter_mut().for_each(|e| *e = DVec3::ZERO);
    }

    /// When the last force ends (s; −∞ without any).
    pub fn end(&self) -> f64 {
        self.forces
            .iter()
            .map(ExternalForce::end)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Adds the forces at `time` to the loads. `fresh`: a re-evaluation, whose kick covers only
    /// the half step ahead.
    #[inline(always)]
    pub fn apply(&mut self, time: f64, dt: f64, scheme: Scheme, fresh: bool, load: &mut [Load]) {
        if self.forces.is_empty() {
            return;
        }
        for f in &self.forces {
            self.external[f.body] = DVec3::ZERO;
        }
        // The mean over the interval this evaluation's kick stands for (velocity Verlet: half a
        // step either side; symplectic Euler: the step ahead), so a pulse delivers its exact
        // impulse and thresholds do not jump in steps of dt.
        let (before, after) = match scheme {
            // A fresh evaluation feeds only the half kick ahead: the one behind was given with
            // the loads before the change.
            Scheme::VelocityVerlet if fresh => (0.0, 0.5 * dt),
            Scheme::VelocityVerlet => (0.5 * dt, 0.5 * dt),
            Scheme::SymplecticEuler => (0.0, dt),
        };
        self.hints.resize(self.forces.len(), 0);
        for (f, hint) in self.forces.iter().zip(&mut self.hints) {
            let t = time - f.start;
            // Past the end of the history its mean is +0 without the quadrature.
            let mean = if t - before > f.history.end() {
                0.0
            } else {
                f.history.mean_over_hinted(t - before, t + after, hint)
            };
            self.external[f.body] += f.direction * mean;
        }
        // Each body's sum once, however many forces act on it (the first force on a body
        // carries it): a grain under a record's three components takes their sum, not thrice it.
        for (i, f) in self.forces.iter().enumerate() {
            if self.forces[..i].iter().all(|g| g.body != f.body) {
                load[f.body].force += self.external[f.body];
            }
        }
    }

    pub fn heap_bytes(&self) -> usize {
        self.external.capacity() * 24
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Forces on one body add up, once: two forces on body 0 give their sum, the one on body 1
    /// its own (a body's sum used to be added once per force acting on it).
    #[test]
    fn several_forces_on_one_body_add_up_once() {
        let constant = |f: f64| History::rectangular(f, 1.0).unwrap();
        let mut forcing = Forcing::default();
        forcing.push_body();
        forcing.push_body();
        for (body, direction, f) in [
            (0, DVec3::X, 2.0),
            (0, DVec3::Y, 3.0),
            (1, DVec3::Z, 5.0),
            (0, DVec3::X, 0.5),
        ] {
            forcing.forces.push(ExternalForce {
                body,
                direction,
                history: constant(f),
                start: 0.0,
            });
        }
        let mut load = vec![Load::default(); 2];
        forcing.apply(0.5, 1e-3, Scheme::VelocityVerlet, false, &mut load);
        assert_eq!(load[0].force, DVec3::new(2.5, 3.0, 0.0));
        assert_eq!(load[1].force, DVec3::new(0.0, 0.0, 5.0));
        assert_eq!(forcing.external[0], DVec3::new(2.5, 3.0, 0.0));
    }
}
