//! The time step: the stability limit of a state, and a [`TimeStep`] policy resolved to a step.

use entrain_contact::{Body, ContactLaw, Kinematics, StepModes};
use glam::DVec3;

use crate::DemError;
use crate::bodies::Bodies;
use crate::contacts::Contacts;
use crate::control::{StepLimit, TimeStep};

/// The step policy of an engine and the step it resolved to.
#[derive(Debug, Clone, Copy)]
pub(crate) struct StepPolicy {
    pub policy: TimeStep,
    /// Contacts per body the limit assumes at least.
    pub coordination: usize,
    /// The step in use (s), once resolved.
    pub dt: Option<f64>,
}

impl StepPolicy {
    pub fn new(policy: TimeStep) -> Self {
        Self {
            policy,
            coordination: 1,
            dt: None,
        }
    }
}

/// The step a policy gives, with `limit` computed only when the policy needs it.
pub(crate) fn resolve(
    policy: TimeStep,
    limit: impl FnOnce() -> StepLimit,
) -> Result<f64, DemError> {
    match policy {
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
            Ok(safety * l.dt)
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
            Ok(dt)
        }
        TimeStep::Unchecked(dt) => positive_dt(dt),
    }
}

fn positive_dt(dt: f64) -> Result<f64, DemError> {
    entrain_base::check::positive(dt).map_err(|_| DemError::BadInput {
        field: "dt",
        value: dt,
        valid: "finite and > 0 s",
    })
}

/// One body's Σ k/μ and Σ c/μ for the normal, tangential and rolling modes, how many contacts
/// gave them, and the stiffest of those contacts.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    modes: [f64; 6],
    count: usize,
    stiffest: StepModes,
}

impl Sums {
    /// Adds a contact's stiffness and damping over the inverse masses of each mode.
    #[inline]
    fn add(&mut self, m: &StepModes, inv_n: f64, inv_tan: f64, inv_r: f64) {
        let s = &mut self.modes;
        s[0] += m.normal_stiffness * inv_n;
        s[1] += m.normal_damping * inv_n;
        s[2] += m.tangential_stiffness * inv_tan;
        s[3] += m.tangential_damping * inv_tan;
        s[4] += m.rolling_stiffness * inv_r;
        s[5] += m.rolling_damping * inv_r;
    }
}

/// The stability limit of the current state (see [`crate::Engine::stability_limit`]).
pub(crate) fn stability_limit<L: ContactLaw>(
    law: &L,
    bodies: &Bodies,
    contacts: &Contacts<L::State>,
    coordination: usize,
) -> StepLimit {
    let sums = contact_sums(law, bodies, contacts);
    let mut best = StepLimit {
        dt: f64::INFINITY,
        body: 0,
        mode: "none",
        contacts: 0,
    };
    for (i, &(mut s)) in sums.iter().enumerate() {
        let assumed = coordination.saturating_sub(s.count);
        if assumed > 0 {
            let Some(modes) = assumed_contact(law, bodies, &s, i) else {
                continue;
            };
            let inv = inverse_masses(bodies, i);
            for _ in 0..assumed {
                s.add(&modes, inv.0, inv.1, inv.2);
            }
        }
        let m = s.modes;
        for (mode, k, c) in [
            ("normal", m[0], m[1]),
            ("tangential (slip-spin)", m[2], m[3]),
            ("rolling", m[4], m[5]),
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
                    contacts: s.count.max(coordination),
                };
            }
        }
    }
    best
}

/// Body i's inverse masses of the normal (against a fixed partner), tangential slip–spin and
/// rolling modes.
fn inverse_masses(bodies: &Bodies, i: usize) -> (f64, f64, f64) {
    let inv_t = bodies.inv_mass[i] + bodies.radius[i].powi(2) * bodies.inv_inertia[i];
    (bodies.inv_mass[i], inv_t, bodies.inv_inertia[i])
}

/// Per body, the sums over the contacts open now.
fn contact_sums<L: ContactLaw>(
    law: &L,
    bodies: &Bodies,
    contacts: &Contacts<L::State>,
) -> Vec<Sums> {
    let mut sums = vec![Sums::default(); bodies.len()];
    let mut add = |i: usize, modes: &StepModes, inv_n: f64, inv_tan: f64, inv_r: f64| {
        let s = &mut sums[i];
        s.add(modes, inv_n, inv_tan, inv_r);
        s.count += 1;
        if modes.normal_stiffness >= s.stiffest.normal_stiffness {
            s.stiffest = *modes;
        }
    };
    contacts.for_each_open(bodies, |i, j, kin, _| {
        let modes = law.step_modes(kin);
        let (mi, ti, ri) = inverse_masses(bodies, i);
        match j {
            None => add(i, &modes, mi, ti, ri),
            Some(j) => {
                let (mj, tj, rj) = inverse_masses(bodies, j);
                let (inv_n, inv_tan, inv_r) = (mi + mj, ti + tj, ri + rj);
                add(i, &modes, inv_n, inv_tan, inv_r);
                add(j, &modes, inv_n, inv_tan, inv_r);
            }
        }
    });
    sums
}

/// The modes of a contact body i is assumed to have beyond its own: like its stiffest, or, when
/// it touches nothing, like an equal fixed sphere at 1 % overlap — the stiffness a Hertz
/// contact reaches in a hard impact; exact for linear laws. `None` when there is no such
/// contact to take (the body is then left out of the limit).
fn assumed_contact<L: ContactLaw>(
    law: &L,
    bodies: &Bodies,
    s: &Sums,
    i: usize,
) -> Option<StepModes> {
    if s.count > 0 {
        return Some(s.stiffest);
    }
    let r = bodies.radius[i];
    let a = bodies.body(i);
    let partner = Body {
        position: a.position - DVec3::Z * (2.0 * r - 0.01 * r),
        velocity: DVec3::ZERO,
        angular_velocity: DVec3::ZERO,
        radius: r,
        inv_mass: 0.0,
    };
    match Kinematics::sphere_sphere(&a, &partner) {
        Ok(Some(kin)) => Some(law.step_modes(&kin)),
        _ => None,
    }
}
