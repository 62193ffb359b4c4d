//! The integrator: velocity Verlet's kick–drift–kick or symplectic Euler's kick–drift, per body,
//! with the work each body's loads do over its drift for the energy account.

use glam::{DQuat, DVec3};

use crate::DemError;
use crate::bodies::Bodies;
use crate::control::Scheme;
use crate::energy::EnergyState;
use crate::parallel;

/// The work of one body's loads over its drift, and whether its state stayed finite.
#[derive(Debug, Clone, Copy, Default)]
struct DriftWork {
    viscous: f64,
    external: f64,
    finite: bool,
}

/// The scheme, and the per-body scratch of a drift.
#[derive(Debug, Clone, Default)]
pub(crate) struct Integrator {
    pub scheme: Scheme,
    work: Vec<DriftWork>,
}

impl Integrator {
    #[inline]
    pub fn verlet(&self) -> bool {
        self.scheme == Scheme::VelocityVerlet
    }

    /// The kick with the loads of the last evaluation (velocity Verlet: half a step; symplectic
    /// Euler: a whole one) and the drift over `dt`, and the loads' work over it into the
    /// account. `external`: the external force on each body; `time` names a failure.
    #[inline(always)]
    pub fn kick_drift(
        &mut self,
        bodies: &mut Bodies,
        energy: &mut EnergyState,
        gravity: DVec3,
        external: &[DVec3],
        dt: f64,
        time: f64,
    ) -> Result<(), DemError> {
        let n = bodies.len();
        let verlet = self.verlet();
        let kick = if verlet { 0.5 * dt } else { dt };
        let (track, orient) = (energy.track, bodies.track_orientation);
        let Bodies {
            position,
            velocity,
            angular_velocity,
            orientation,
            inv_mass,
            inv_inertia,
            load,
            ..
        } = bodies;
        let (load, inv_m, inv_i) = (&*load, &*inv_mass, &*inv_inertia);
        self.work.resize(n, DriftWork::default());
        let lanes = (
            position,
            velocity,
            angular_velocity,
            orientation,
            &mut energy.last_drift,
            &mut self.work,
        );
        // One body's kick and drift, and the work its loads did over the drift (summed after,
        // in body order, so any thread count gives the same account).
        parallel::for_each(n, 256, lanes, |i, (p, v, w, q, last, work)| {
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
        });
        let account = &mut energy.account;
        for (i, work) in self.work.iter().enumerate() {
            if track {
                account.viscous -= work.viscous;
                account.external_work += work.external;
            }
            if !work.finite {
                return Err(DemError::Unstable {
                    body: i,
                    time,
                    what: "non-finite state",
                    dt,
                });
            }
        }
        Ok(())
    }

    /// Velocity Verlet's closing half kick, with the loads just evaluated.
    #[inline(always)]
    pub fn closing_kick(&self, bodies: &mut Bodies, gravity: DVec3, dt: f64) {
        let n = bodies.len();
        let Bodies {
            velocity,
            angular_velocity,
            inv_mass,
            inv_inertia,
            load,
            ..
        } = bodies;
        let (load, inv_m, inv_i) = (&*load, &*inv_mass, &*inv_inertia);
        parallel::for_each(n, 512, (velocity, angular_velocity), |i, (v, w)| {
            let l = &load[i];
            *v += 0.5 * dt * (l.force * inv_m[i] + gravity);
            *w += 0.5 * dt * l.torque * inv_i[i];
        });
    }
}
