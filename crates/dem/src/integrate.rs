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
    /// Stands for the listed positions while there are none to watch (see `kick_drift`).
    unwatched: Vec<DVec3>,
}

impl Integrator {
    #[inline]
    pub fn verlet(&self) -> bool {
        self.scheme == Scheme::VelocityVerlet
    }

    /// The kick with the loads of the last evaluation (velocity Verlet: half a step; symplectic
    /// Euler: a whole one) and the drift over `dt`, and the loads' work over it into the
    /// account. `external`: the external force on each body; `time` names a failure.
    ///
    /// `watch`: the positions the pair list was made at and the square of half the skin. On
    /// rayon, returns whether some body has now moved farther than that from where it was
    /// listed (the list's staleness test, made in the same pass as the drift); `None` on the
    /// calling thread, or when there was nothing to watch (no list for these bodies). As a
    /// pass of its own on rayon the test took ~7 % of the settling scene's two-thread step, as
    /// long as on one thread (timers around the stages of `benches/peers/peer.rs`'s run, not
    /// kept).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn kick_drift(
        &mut self,
        bodies: &mut Bodies,
        energy: &mut EnergyState,
        gravity: DVec3,
        external: &[DVec3],
        dt: f64,
        time: f64,
        watch: Option<(&[DVec3], f64)>,
    ) -> Result<Option<bool>, DemError> {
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
            // The list's own test is left to it here: made in this loop it was no faster than its
            // own pass on one thread (471.8 against 470.8 instructions a particle-step on the
            // settling scene, `benches/peers/peer.rs` under callgrind; 39.2 against 38.6 ns,
            // medians of five interleaved runs).
            return failed.map_or(Ok(None), |i| Err(unstable(i)));
        }
        let watched = matches!(watch, Some((at, _)) if at.len() == n);
        let (listed, limit) = match watch {
            Some(w) if watched => w,
            _ => {
                // Positions no body moves away from: the test is then false throughout.
                self.unwatched.resize(n, DVec3::ZERO);
                (&self.unwatched[..], f64::INFINITY)
            }
        };
        let hint = |moved: bool| watched.then_some(moved);
        let moved = std::sync::atomic::AtomicBool::new(false);
        let note = |m: bool| {
            if m {
                moved.store(true, std::sync::atomic::Ordering::Relaxed);
            }
        };
        if !kick.work {
            // Without the account the work of the loads is not kept: no per-body record is
            // written, and the pieces say themselves which body went non-finite (the lowest, as
            // the loop above would). Writing the records anyway had the settling scene's
            // two-thread step 3–4 % slower (`peer run settle10k.data 1000 2`, four interleaved
            // rounds).
            let lanes = (
                (
                    &mut position[..],
                    &mut velocity[..],
                    &mut angular_velocity[..],
                    &mut orientation[..],
                ),
                (&mut energy.last_drift[..], listed),
                (&load[..], &inv_m[..], &inv_i[..], external),
            );
            parallel::try_for_pieces(
                n,
                256,
                lanes,
                |start, ((p, v, w, q), (last, listed), (l, m, ii, f))| {
                    let lanes = p
                        .iter_mut()
                        .zip(v.iter_mut())
                        .zip(w.iter_mut())
                        .zip(q.iter_mut())
                        .zip(last.iter_mut().zip(listed))
                        .zip(l.iter().zip(m).zip(ii).zip(f));
                    let (mut failed, mut gone) = (None, false);
                    for (k, (((((p, v), w), q), (last, at)), (((l, &m), &ii), &f))) in
                        lanes.enumerate()
                    {
                        let work = kick.body(p, v, w, q, last, l, m, ii, f);
                        gone |= (*p - *at).length_squared() > limit;
                        if !work.finite && failed.is_none() {
                            failed = Some(start + k);
                        }
                    }
                    note(gone);
                    failed.map_or(Ok(()), Err)
                },
            )
            .map_err(unstable)?;
            return Ok(hint(moved.into_inner()));
        }
        self.work.resize(n, DriftWork::default());
        let lanes = (
            (
                &mut position[..],
                &mut velocity[..],
                &mut angular_velocity[..],
                &mut orientation[..],
            ),
            (&mut energy.last_drift[..], &mut self.work[..], listed),
            (&load[..], &inv_m[..], &inv_i[..], external),
        );
        // Each body's kick and drift, and the work its loads did over the drift, summed after
        // in body order, so any thread count gives the same account.
        parallel::for_pieces(
            n,
            256,
            lanes,
            |_, ((p, v, w, q), (last, work, listed), (l, m, ii, f))| {
                let lanes = p
                    .iter_mut()
                    .zip(v.iter_mut())
                    .zip(w.iter_mut())
                    .zip(q.iter_mut())
                    .zip(last.iter_mut().zip(work.iter_mut()).zip(listed))
                    .zip(l.iter().zip(m).zip(ii).zip(f));
                let mut gone = false;
                for (((((p, v), w), q), ((last, work), at)), (((l, &m), &ii), &f)) in lanes {
                    *work = kick.body(p, v, w, q, last, l, m, ii, f);
                    gone |= (*p - *at).length_squared() > limit;
                }
                note(gone);
            },
        );
        let account = &mut energy.account;
        for (i, work) in self.work.iter().enumerate() {
            account.viscous -= work.viscous;
            account.external_work += work.external;
            if !work.finite {
                return Err(unstable(i));
            }
        }
        Ok(hint(moved.into_inner()))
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
