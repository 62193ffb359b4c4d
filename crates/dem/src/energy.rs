//! The energy account: the work of the external forces and of the dashpots, slip, the parts of
//! the mechanical energy, the balance, and the check that stops a run whose energy grows with
//! nothing putting it in.

use entrain_contact::ContactLaw;
use glam::DVec3;

use crate::DemError;
use crate::bodies::Bodies;
use crate::contacts::Contacts;

/// Steps between two checks of the energy balance for growth.
pub(crate) const ENERGY_CHECK_EVERY: u64 = 128;

/// How much of the energy account a step keeps ([`crate::Engine::set_energy`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EnergyMode {
    /// The whole account: external work, dashpot and slip dissipation, the balance, and the
    /// growth check on it (the default).
    #[default]
    Account,
    /// The growth check alone, on the work of the external forces: dissipation is not summed, so
    /// the check counts the energy created as the mechanical energy gained over the work put in —
    /// short of the true amount by what was dissipated, never above it: a stable run never trips
    /// it, an unstable mode (growing geometrically) past the same bound a few checks later. What
    /// a run needs that reads no energy balance but must still stop when it blows up (the trials
    /// of a threshold search): the contact laws then skip their dashpot and slip bookkeeping.
    Guard,
    /// Nothing: no account, no growth check (blow-ups still stop a run as non-finite states or
    /// overlaps beyond 10 % of a radius).
    Off,
}

/// Cumulative energy account of a run (J); see [`crate::Engine::energy_balance`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyAccount {
    /// Work of the external forces (the scheme's own quadrature of F · dx).
    pub external_work: f64,
    /// Energy taken by dashpots (velocity Verlet: trapezoid rule on the drifts, second order).
    pub viscous: f64,
    /// Energy taken by Coulomb slip and plastic rolling (exact for each step's displacement).
    pub slip: f64,
}

/// Where the growth check started: the mechanical energy then (less the work done and the
/// energy dissipated before), the kinetic and stored energy then plus m g r per body, the
/// potential energy then, and the most potential energy released since.
#[derive(Debug, Clone, Copy)]
struct Origin {
    energy: f64,
    scale: f64,
    potential: f64,
    released: f64,
}

/// The account and what keeps it.
#[derive(Debug, Clone)]
pub(crate) struct EnergyState {
    pub account: EnergyAccount,
    /// How much of the account is kept; off, a step does none of its work.
    pub mode: EnergyMode,
    /// Per body, the last drift (dx, dφ): the loads of an evaluation work over half the drift
    /// before it and half the drift after.
    pub last_drift: Vec<(DVec3, DVec3)>,
    origin: Option<Origin>,
}

impl Default for EnergyState {
    fn default() -> Self {
        Self {
            account: EnergyAccount::default(),
            mode: EnergyMode::Account,
            last_drift: vec![],
            origin: None,
        }
    }
}

/// The state the mechanical energy is read from.
pub(crate) struct Mechanics<'a, L: ContactLaw> {
    pub law: &'a L,
    pub bodies: &'a Bodies,
    pub contacts: &'a Contacts<L::State>,
    pub gravity: DVec3,
    /// Forces of the last evaluation, per body (N).
    pub external: &'a [DVec3],
    /// Whether the scheme is velocity Verlet (the balance then counts the half drift ahead).
    pub verlet: bool,
}

impl<L: ContactLaw> Mechanics<'_, L> {
    /// Translational and rotational kinetic, potential (−m g · x) and stored energy (J).
    pub fn parts(&self) -> (f64, f64, f64, f64) {
        let b = self.bodies;
        let (mut kt, mut kr, mut u) = (0.0, 0.0, 0.0);
        for i in 0..b.len() {
            let m = 1.0 / b.inv_mass[i];
            kt += 0.5 * m * b.velocity[i].length_squared();
            kr += 0.5 * b.angular_velocity[i].length_squared() / b.inv_inertia[i];
            u -= m * self.gravity.dot(b.position[i]);
        }
        let mut stored = 0.0;
        self.contacts
            .for_each_open(b, |_, _, kin, s| stored += self.law.stored_energy(kin, s));
        (kt, kr, u, stored)
    }

    /// The sum of the parts (J).
    pub fn mechanical(&self) -> f64 {
        let (kt, kr, u, s) = self.parts();
        kt + kr + u + s
    }

    /// Kinetic energy of body i (J).
    #[inline]
    pub fn body_kinetic(&self, i: usize) -> f64 {
        let b = self.bodies;
        0.5 * b.velocity[i].length_squared() / b.inv_mass[i]
            + 0.5 * b.angular_velocity[i].length_squared() / b.inv_inertia[i]
    }

    /// Kinetic energy of body i plus the energy stored in its contacts (J).
    pub fn body_energy(&self, i: usize) -> f64 {
        let b = self.bodies;
        let kinetic = self.body_kinetic(i);
        let mut stored = 0.0;
        self.contacts
            .for_each_open_of(i, b, |kin, s| stored += self.law.stored_energy(kin, s));
        kinetic + stored
    }
}

impl EnergyState {
    /// Whether the whole account is kept, dissipation included.
    #[inline(always)]
    pub fn track(&self) -> bool {
        self.mode == EnergyMode::Account
    }

    /// Whether the external work is summed and the growth check runs (under the whole account,
    /// or alone: [`EnergyMode::Guard`]).
    #[inline(always)]
    pub fn guard(&self) -> bool {
        self.mode != EnergyMode::Off
    }

    pub fn push_body(&mut self) {
        self.last_drift.push((DVec3::ZERO, DVec3::ZERO));
    }

    /// Has the growth check start afresh at its next check: the state changed by hand.
    pub fn restart(&mut self) {
        self.origin = None;
    }

    /// Starts the trapezoid afresh, as at the start of a run.
    pub fn forget_drifts(&mut self) {
        self.last_drift
            .iter_mut()
            .for_each(|d| *d = (DVec3::ZERO, DVec3::ZERO));
    }

    pub fn heap_bytes(&self) -> usize {
        self.last_drift.capacity() * 48
    }

    /// Energy balance residual (J): `initial` mechanical energy + external work − current
    /// mechanical energy − dissipated.
    pub fn balance<L: ContactLaw>(&self, now: &Mechanics<'_, L>, initial: f64) -> f64 {
        let (mut viscous, mut external) = (self.account.viscous, self.account.external_work);
        if now.verlet {
            // The loads just evaluated have already given the bodies half a kick but have done
            // only half of their work (over the drift just made): count that half, or the
            // balance lags by O(dt) at every instant although it telescopes to O(dt²).
            for i in 0..now.bodies.len() {
                let (dx, dphi) = self.last_drift[i];
                let l = &now.bodies.load[i];
                viscous -= 0.5 * (l.viscous_force.dot(dx) + l.viscous_torque.dot(dphi));
                external += 0.5 * now.external[i].dot(dx);
            }
        }
        initial + external - now.mechanical() - viscous - self.account.slip
    }

    /// Stops a run whose energy grows with nothing putting it in: more energy created (the
    /// negative balance residual) than the run ever had to give — kinetic and stored energy at
    /// the start of the account, potential energy released since, work put in, and m g r per
    /// body. A stable step leaves a residual far below that; an unstable mode grows
    /// geometrically past it within a few checks. `time` and `dt` name the failure.
    pub fn check_growth<L: ContactLaw>(
        &mut self,
        now: &Mechanics<'_, L>,
        time: f64,
        dt: f64,
    ) -> Result<(), DemError> {
        let (kt, kr, u, stored) = now.parts();
        let b = now.bodies;
        let Some(origin) = &mut self.origin else {
            // First check since the account started.
            let floor: f64 = (0..b.len())
                .map(|i| now.gravity.length() * b.radius[i] / b.inv_mass[i])
                .sum();
            let a = &self.account;
            self.origin = Some(Origin {
                energy: kt + kr + u + stored + a.viscous + a.slip - a.external_work,
                scale: kt + kr + stored + floor,
                potential: u,
                released: 0.0,
            });
            return Ok(());
        };
        origin.released = origin.released.max(origin.potential - u);
        let available = origin.scale + origin.released + self.account.external_work.abs();
        let start = origin.energy;
        let created = -self.balance(now, start);
        if created > available {
            let (body, _) = (0..b.len()).fold((0, 0.0), |(k, v), i| {
                let s = b.velocity[i].length_squared() / b.inv_mass[i];
                if s > v { (i, s) } else { (k, v) }
            });
            return Err(DemError::Unstable {
                body,
                time,
                what: "energy growing with no work put in (more created than the run had)",
                dt,
            });
        }
        Ok(())
    }
}
