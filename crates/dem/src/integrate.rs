//! The integrator: velocity Verlet's kick–drift–kick or symplectic Euler's kick–drift, per body,
//! with the work each body's loads do over its drift for the energy account.

use glam::{DQuat, DVec3};

use crate::DemError;
use crate::bodies::{Bodies, Load};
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
        let kick = Kick {
            kick: if verlet { 0.5 * dt } else { dt },
            dt,
            gravity,
            verlet,
            track: energy.track(),
            work: energy.guard(),
            orient: bodies.track_orientation,
        };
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
        let unstable = |body| DemError::Unstable {
            body,
            time,
            what: "non-finite state",
            dt,
        };
        if !parallel::parallel(n) {
            // On the calling thread: one plain loop, the account summed as it goes, in body order
            // as below; the first body left non-finite is the one named.
            let account = &mut energy.account;
            let mut failed = None;
            // Every input zipped in, so that no index is bounds-checked in the loop.
            let lanes = position
                .iter_mut()
                .zip(velocity.iter_mut())
                .zip(angular_velocity.iter_mut())
                .zip(orientation.iter_mut())
                .zip(energy.last_drift.iter_mut())
                .zip(load.iter().zip(inv_m).zip(inv_i).zip(external));
            for (i, (((((p, v), w), q), last), (((l, &m), &ii), &f))) in lanes.enumerate() {
                let work = kick.body(p, v, w, q, last, l, m, ii, f);
                if kick.work {
                    account.viscous -= work.viscous;
                    account.external_work += work.external;
                }
                if !work.finite && failed.is_none() {
                    failed = Some(i);
                }
            }
            return failed.map_or(Ok(()), |i| Err(unstable(i)));
        }
        self.work.resize(n, DriftWork::default());
        let lanes = (
            (
                &mut position[..],
                &mut velocity[..],
                &mut angular_velocity[..],
                &mut orientation[..],
            ),
            (&mut energy.last_drift[..], &mut self.work[..]),
            (&load[..], &inv_m[..], &inv_i[..], external),
        );
        // Each body's kick and drift, and the work its loads did over the drift (summed after,
        // in body order, so any thread count gives the same account). Without the account the
        // pieces say themselves which body went non-finite (the lowest, as the loop here would):
        // on the calling thread that loop was ~1 % of the settling scene's two-thread step.
        let failed = parallel::try_for_pieces(
            n,
            256,
            lanes,
            |start, ((p, v, w, q), (last, work), (l, m, ii, f))| {
                let lanes = p
                    .iter_mut()
                    .zip(v.iter_mut())
                    .zip(w.iter_mut())
                    .zip(q.iter_mut())
                    .zip(last.iter_mut().zip(work.iter_mut()))
                    .zip(l.iter().zip(m).zip(ii).zip(f));
                let mut failed = None;
                for (k, (((((p, v), w), q), (last, work)), (((l, &m), &ii), &f))) in
                    lanes.enumerate()
                {
                    *work = kick.body(p, v, w, q, last, l, m, ii, f);
                    if !work.finite && failed.is_none() {
                        failed = Some(start + k);
                    }
                }
                failed.map_or(Ok(()), Err)
            },
        );
        if !kick.work {
            return failed.map_err(unstable);
        }
        let account = &mut energy.account;
        for (i, work) in self.work.iter().enumerate() {
            account.viscous -= work.viscous;
            account.external_work += work.external;
            if !work.finite {
                return Err(unstable(i));
            }
        }
        Ok(())
    }

    /// [`Integrator::kick_drift`] of a scene of one body: the same arithmetic with no loop.
    #[inline(always)]
    pub fn kick_drift_one(
        &mut self,
        bodies: &mut Bodies,
        energy: &mut EnergyState,
        gravity: DVec3,
        external: DVec3,
        dt: f64,
        time: f64,
    ) -> Result<(), DemError> {
        let verlet = self.verlet();
        let kick = Kick {
            kick: if verlet { 0.5 * dt } else { dt },
            dt,
            gravity,
            verlet,
            track: energy.track(),
            work: energy.guard(),
            orient: bodies.track_orientation,
        };
        let work = kick.body(
            &mut bodies.position[0],
            &mut bodies.velocity[0],
            &mut bodies.angular_velocity[0],
            &mut bodies.orientation[0],
            &mut energy.last_drift[0],
            &bodies.load[0],
            bodies.inv_mass[0],
            bodies.inv_inertia[0],
            external,
        );
        if kick.work {
            energy.account.viscous -= work.viscous;
            energy.account.external_work += work.external;
        }
        if work.finite {
            Ok(())
        } else {
            Err(DemError::Unstable {
                body: 0,
                time,
                what: "non-finite state",
                dt,
            })
        }
    }

    /// [`Integrator::closing_kick`] of a scene of one body.
    #[inline(always)]
    pub fn closing_kick_one(&self, bodies: &mut Bodies, gravity: DVec3, dt: f64) {
        let Bodies {
            velocity,
            angular_velocity,
            inv_mass,
            inv_inertia,
            load,
            ..
        } = bodies;
        half_kick(
            &mut velocity[0],
            &mut angular_velocity[0],
            &load[0],
            inv_mass[0],
            inv_inertia[0],
            gravity,
            dt,
        );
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
        let lanes = (
            &mut velocity[..],
            &mut angular_velocity[..],
            (&load[..], &inv_m[..], &inv_i[..]),
        );
        parallel::for_pieces(n, 512, lanes, |_, (v, w, (l, m, i))| {
            let lanes = v.iter_mut().zip(w.iter_mut()).zip(l).zip(m).zip(i);
            for ((((v, w), l), &m), &i) in lanes {
                half_kick(v, w, l, m, i, gravity, dt);
            }
        });
    }
}

/// Velocity Verlet's closing half kick of one body. A function, not a closure shared by the
/// serial and the parallel branch: the compiler kept such a closure out of line, a call per body
/// that made the closing kick cost ~63 instructions a body instead of ~20
/// (`examples/settle_steps.rs` under callgrind, one thread).
#[inline(always)]
fn half_kick(v: &mut DVec3, w: &mut DVec3, l: &Load, inv_m: f64, inv_i: f64, g: DVec3, dt: f64) {
    *v += 0.5 * dt * (l.force * inv_m + g);
    *w += 0.5 * dt * l.torque * inv_i;
}

/// What every body's kick and drift share.
#[derive(Clone, Copy)]
struct Kick {
    /// The kick's length (s): half a step (velocity Verlet) or a whole one.
    kick: f64,
    dt: f64,
    gravity: DVec3,
    verlet: bool,
    /// Whether the dashpots' work is summed (the whole account).
    track: bool,
    /// Whether the external forces' work is summed (the account or its growth check alone).
    work: bool,
    orient: bool,
}

impl Kick {
    /// One body's kick and drift, and the work its loads did over the drift.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn body(
        &self,
        p: &mut DVec3,
        v: &mut DVec3,
        w: &mut DVec3,
        q: &mut DQuat,
        last: &mut (DVec3, DVec3),
        l: &Load,
        inv_m: f64,
        inv_i: f64,
        external: DVec3,
    ) -> DriftWork {
        let (kick, dt) = (self.kick, self.dt);
        *v += kick * (l.force * inv_m + self.gravity);
        *w += kick * l.torque * inv_i;
        let drift = (dt * *v, dt * *w);
        *p += drift.0;
        if self.orient {
            *q = (*q + DQuat::from_xyzw(w.x, w.y, w.z, 0.0) * *q * (0.5 * dt)).normalize();
        }
        let mut work = DriftWork::default();
        if self.work {
            let (mean, turn) = if self.verlet {
                // The loads of the last evaluation act over half the drift before it and half
                // after.
                (0.5 * (last.0 + drift.0), 0.5 * (last.1 + drift.1))
            } else {
                drift
            };
            if self.track {
                work.viscous = l.viscous_force.dot(mean) + l.viscous_torque.dot(turn);
            }
            work.external = external.dot(mean);
            *last = drift;
        }
        // One test for nine numbers: a NaN or an infinity anywhere makes the sum non-finite
        // (∞ − ∞ is NaN); only a state beyond 10³⁰⁷ in a finite sum would read as broken.
        work.finite = (p.element_sum() + v.element_sum() + w.element_sum()).is_finite();
        work
    }
}
