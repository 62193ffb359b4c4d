//! A discrete-element engine for a few mobile spheres on a fixed bed of any size.
//!
//! **First slice of issue 5**: mobile bodies as structure-of-arrays, the fixed bed in a static
//! grid queried through per-body Verlet candidate lists (the cost of a step does not grow with the
//! bed), any [`ContactLaw`] monomorphised into the step loop with per-contact history created and
//! dropped as contacts open and close, gravity and external forces with a history, velocity
//! Verlet, an energy account closed to second order, and a blow-up check. Not yet here:
//! mobile–mobile contacts, walls, rayon, a second integrator, the stability-limit estimate from all
//! six degrees of freedom, recorders and stop events as data (see the closing note of the session).
//!
//! ```
//! use entrain_contact::{Law, LinearNormal, Tension};
//! use entrain_dem::{Engine, FixedSpheres};
//! use glam::DVec3;
//!
//! let law = Law::normal_only(LinearNormal::new(1e8, 0.5, Tension::Allowed)?);
//! let bed = FixedSpheres::new(vec![DVec3::ZERO], vec![0.004]);
//! let mut engine = Engine::new(law, bed, DVec3::new(0.0, 0.0, -9.81), 1e-7);
//! let grain = engine.add_sphere(DVec3::new(0.0, 0.0, 0.0081), 0.004, 7850.0);
//! engine.run_for(0.05)?;                      // drops 0.1 mm, bounces, settles
//! assert!((engine.position(grain).z - 0.008).abs() < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod grid;

use entrain_contact::{Body, ContactLaw, Kinematics};
use entrain_pivot::Forcing;
use glam::{DQuat, DVec3};

pub use grid::StaticGrid;

/// Why a run stopped with an error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DemError {
    /// The state became non-finite or a contact overlap exceeded its limit: the step is too large.
    #[error("body {body} went unstable at t = {time:e} s: {what} (time step {dt:e} s)")]
    Unstable {
        /// The body.
        body: usize,
        /// When (s).
        time: f64,
        /// What was seen.
        what: &'static str,
        /// The step in use (s).
        dt: f64,
    },
    /// A contact law refused a pair (both fixed, coincident centres).
    #[error(transparent)]
    Contact(#[from] entrain_contact::ContactError),
}

/// The fixed spheres of a bed: centres and radii, never integrated, never paired with each other.
#[derive(Debug, Clone)]
pub struct FixedSpheres {
    centres: Vec<DVec3>,
    radii: Vec<f64>,
    max_radius: f64,
    grid: StaticGrid,
}

impl FixedSpheres {
    /// The bed from centres (m) and radii (m), binned once in a static grid.
    pub fn new(centres: Vec<DVec3>, radii: Vec<f64>) -> Self {
        let max_radius = radii.iter().fold(0.0_f64, |m, &r| m.max(r));
        let grid = StaticGrid::new(&centres, 2.0 * max_radius.max(f64::MIN_POSITIVE));
        Self {
            centres,
            radii,
            max_radius,
            grid,
        }
    }

    /// Number of fixed spheres.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Heap bytes per fixed sphere, the grid included.
    pub fn bytes_per_sphere(&self) -> f64 {
        let data = 8 * (3 * self.centres.capacity() + self.radii.capacity());
        (data + self.grid.heap_bytes()) as f64 / self.centres.len().max(1) as f64
    }
}

/// An external force on one body: a direction and a force history (N) along it.
#[derive(Debug, Clone)]
pub struct ExternalForce {
    /// The body it acts on.
    pub body: usize,
    /// Unit direction.
    pub direction: DVec3,
    /// F(t) along the direction; `t` counts from `start`.
    pub history: Forcing,
    /// When the history starts (s).
    pub start: f64,
}

/// Cumulative energy account of a run (J); see [`Engine::energy_balance`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyAccount {
    /// Work of the external forces (trapezoid rule on the drifts).
    pub external_work: f64,
    /// Energy taken by dashpots (trapezoid rule on the drifts: second order).
    pub viscous: f64,
    /// Energy taken by Coulomb slip and plastic rolling (exact for each step's displacement).
    pub slip: f64,
}

/// The engine: mobile bodies (structure of arrays), the fixed bed, one contact law.
#[derive(Debug, Clone)]
pub struct Engine<L: ContactLaw> {
    law: L,
    bed: FixedSpheres,
    gravity: DVec3,
    dt: f64,
    time: f64,
    skin: f64,
    // Mobile bodies.
    position: Vec<DVec3>,
    velocity: Vec<DVec3>,
    angular_velocity: Vec<DVec3>,
    orientation: Vec<DQuat>,
    force: Vec<DVec3>,
    torque: Vec<DVec3>,
    viscous_force: Vec<DVec3>,
    viscous_torque: Vec<DVec3>,
    last_drift: Vec<(DVec3, DVec3)>,
    radius: Vec<f64>,
    inv_mass: Vec<f64>,
    inv_inertia: Vec<f64>,
    // Neighbour search: fixed spheres within reach + skin, rebuilt after a drift of skin/2.
    candidates: Vec<Vec<u32>>,
    listed_at: Vec<DVec3>,
    // Per-body contact histories with fixed spheres (empty for memoryless laws).
    history: Vec<Vec<(u32, L::State)>>,
    forcing: Vec<ExternalForce>,
    energy: EnergyAccount,
    track_energy: bool,
    steps: u64,
}

impl<L: ContactLaw> Engine<L> {
    /// An engine with a law, a bed, gravity (m/s²) and a time step (s).
    pub fn new(law: L, bed: FixedSpheres, gravity: DVec3, dt: f64) -> Self {
        let skin = 0.1 * bed.max_radius.max(1e-12);
        Self {
            law,
            bed,
            gravity,
            dt,
            time: 0.0,
            skin,
            position: vec![],
            velocity: vec![],
            angular_velocity: vec![],
            orientation: vec![],
            force: vec![],
            torque: vec![],
            viscous_force: vec![],
            viscous_torque: vec![],
            last_drift: vec![],
            radius: vec![],
            inv_mass: vec![],
            inv_inertia: vec![],
            candidates: vec![],
            listed_at: vec![],
            history: vec![],
            forcing: vec![],
            energy: EnergyAccount::default(),
            track_energy: true,
            steps: 0,
        }
    }

    /// Adds a solid sphere at rest; returns its index.
    pub fn add_sphere(&mut self, position: DVec3, radius: f64, density: f64) -> usize {
        let mass = density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        self.position.push(position);
        self.velocity.push(DVec3::ZERO);
        self.angular_velocity.push(DVec3::ZERO);
        self.orientation.push(DQuat::IDENTITY);
        self.force.push(DVec3::ZERO);
        self.torque.push(DVec3::ZERO);
        self.viscous_force.push(DVec3::ZERO);
        self.viscous_torque.push(DVec3::ZERO);
        self.last_drift.push((DVec3::ZERO, DVec3::ZERO));
        self.radius.push(radius);
        self.inv_mass.push(1.0 / mass);
        self.inv_inertia.push(1.0 / (0.4 * mass * radius * radius));
        self.candidates.push(vec![]);
        self.listed_at.push(DVec3::splat(f64::INFINITY));
        self.history.push(vec![]);
        self.position.len() - 1
    }

    /// Switches the energy account on or off (on by default); off, a step does none of its work.
    pub fn track_energy(&mut self, on: bool) {
        self.track_energy = on;
    }

    /// Adds an external force.
    pub fn add_force(&mut self, force: ExternalForce) {
        self.forcing.push(force);
    }

    /// Removes all external forces.
    pub fn clear_forces(&mut self) {
        self.forcing.clear();
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Centre of body i (m).
    pub fn position(&self, i: usize) -> DVec3 {
        self.position[i]
    }

    /// Velocity of body i (m/s).
    pub fn velocity(&self, i: usize) -> DVec3 {
        self.velocity[i]
    }

    /// Angular velocity of body i (rad/s).
    pub fn angular_velocity(&self, i: usize) -> DVec3 {
        self.angular_velocity[i]
    }

    /// Mass of body i (kg).
    pub fn mass(&self, i: usize) -> f64 {
        1.0 / self.inv_mass[i]
    }

    /// Open contacts of body i with fixed spheres that carry history.
    pub fn contacts_with_history(&self, i: usize) -> usize {
        self.history[i].len()
    }

    /// Length of body i's candidate list.
    pub fn candidates(&self, i: usize) -> usize {
        self.candidates[i].len()
    }

    /// The cumulative energy account.
    pub fn energy(&self) -> EnergyAccount {
        self.energy
    }

    /// Kinetic + potential energy of the mobile bodies plus the energy stored in contacts (J).
    pub fn mechanical_energy(&self) -> f64 {
        let mut e = 0.0;
        for i in 0..self.position.len() {
            let m = 1.0 / self.inv_mass[i];
            let inertia = 1.0 / self.inv_inertia[i];
            e += 0.5 * m * self.velocity[i].length_squared()
                + 0.5 * inertia * self.angular_velocity[i].length_squared()
                - m * self.gravity.dot(self.position[i]);
            for &j in &self.candidates[i] {
                let (a, b) = (self.body(i), self.fixed(j));
                if let Ok(Some(kin)) = Kinematics::sphere_sphere(&a, &b) {
                    let state = self.history[i]
                        .iter()
                        .find(|(k, _)| *k == j)
                        .map(|(_, s)| *s)
                        .unwrap_or_default();
                    e += self.law.stored_energy(&kin, &state);
                }
            }
        }
        e
    }

    /// Energy balance residual (J): initial mechanical energy + external work − current
    /// mechanical energy − dissipated. Zero up to the integration error.
    pub fn energy_balance(&self, initial: f64) -> f64 {
        // The loads just evaluated have already given the bodies half a kick but have done only
        // half of their work (over the drift just made): count that half, or the balance lags by
        // O(dt) at every instant although it telescopes to O(dt²).
        let (mut viscous, mut external) = (self.energy.viscous, self.energy.external_work);
        for i in 0..self.position.len() {
            let (dx, dphi) = self.last_drift[i];
            viscous -= 0.5 * (self.viscous_force[i].dot(dx) + self.viscous_torque[i].dot(dphi));
            external += 0.5 * self.external(i, self.time).dot(dx);
        }
        initial + external - self.mechanical_energy() - viscous - self.energy.slip
    }

    #[inline]
    fn body(&self, i: usize) -> Body {
        Body {
            position: self.position[i],
            velocity: self.velocity[i],
            angular_velocity: self.angular_velocity[i],
            radius: self.radius[i],
            inv_mass: self.inv_mass[i],
        }
    }

    #[inline]
    fn fixed(&self, j: u32) -> Body {
        Body {
            position: self.bed.centres[j as usize],
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
            radius: self.bed.radii[j as usize],
            inv_mass: 0.0,
        }
    }

    fn rebuild(&mut self, i: usize) {
        let reach = self.radius[i] + self.bed.max_radius + self.skin;
        let p = self.position[i];
        let list = &mut self.candidates[i];
        list.clear();
        let (centres, radii) = (&self.bed.centres, &self.bed.radii);
        let skin = self.skin;
        let ri = self.radius[i];
        self.bed.grid.for_each_near(p, reach, |j| {
            let d = (centres[j as usize] - p).length();
            if d < ri + radii[j as usize] + skin {
                list.push(j);
            }
        });
        self.listed_at[i] = p;
    }

    fn external(&self, i: usize, t: f64) -> DVec3 {
        self.forcing
            .iter()
            .filter(|f| f.body == i)
            .map(|f| f.direction * f.history.at(t - f.start))
            .sum()
    }

    fn compute_forces(&mut self) -> Result<(), DemError> {
        let dt = self.dt;
        let t = self.time;
        for i in 0..self.position.len() {
            if (self.position[i] - self.listed_at[i]).length() > 0.5 * self.skin {
                self.rebuild(i);
            }
            let a = self.body(i);
            let (mut f, mut tq, mut vf, mut vt) =
                (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
            for k in 0..self.candidates[i].len() {
                let j = self.candidates[i][k];
                let b = self.fixed(j);
                let Some(kin) = Kinematics::sphere_sphere(&a, &b)? else {
                    if L::HAS_HISTORY {
                        self.history[i].retain(|(m, _)| *m != j);
                    }
                    continue;
                };
                if kin.overlap > 0.1 * a.radius.min(b.radius) {
                    return Err(DemError::Unstable {
                        body: i,
                        time: t,
                        what: "overlap beyond 10 % of a radius",
                        dt,
                    });
                }
                let out = if L::HAS_HISTORY {
                    let hist = &mut self.history[i];
                    let slot = match hist.iter().position(|(m, _)| *m == j) {
                        Some(s) => s,
                        None => {
                            hist.push((j, L::State::default()));
                            hist.len() - 1
                        }
                    };
                    self.law.evaluate(&kin, &mut hist[slot].1, dt)
                } else {
                    let mut s = L::State::default();
                    self.law.evaluate(&kin, &mut s, dt)
                };
                f += out.force;
                tq += out.torque1;
                vf += out.viscous_force;
                vt += out.viscous_torque1;
                if self.track_energy {
                    self.energy.slip += out.dissipation.slip();
                }
            }
            let ext = self.external(i, t);
            self.force[i] = f + ext;
            self.torque[i] = tq;
            self.viscous_force[i] = vf;
            self.viscous_torque[i] = vt;
        }
        Ok(())
    }

    /// One velocity-Verlet step.
    pub fn step(&mut self) -> Result<(), DemError> {
        let dt = self.dt;
        let n = self.position.len();
        if self.steps == 0 {
            self.compute_forces()?;
        }
        for i in 0..n {
            let (m_inv, i_inv) = (self.inv_mass[i], self.inv_inertia[i]);
            self.velocity[i] += 0.5 * dt * (self.force[i] * m_inv + self.gravity);
            self.angular_velocity[i] += 0.5 * dt * self.torque[i] * i_inv;
            let drift = (dt * self.velocity[i], dt * self.angular_velocity[i]);
            self.position[i] += drift.0;
            let w = self.angular_velocity[i];
            let q = self.orientation[i];
            self.orientation[i] =
                (q + DQuat::from_xyzw(w.x, w.y, w.z, 0.0) * q * (0.5 * dt)).normalize();
            if self.track_energy {
                // The loads of the last evaluation act over half the drift before it and half
                // after.
                let (last, mean) = (self.last_drift[i], 0.5 * (self.last_drift[i].0 + drift.0));
                let mean_turn = 0.5 * (last.1 + drift.1);
                self.energy.viscous -=
                    self.viscous_force[i].dot(mean) + self.viscous_torque[i].dot(mean_turn);
                let external = self.external(i, self.time);
                self.energy.external_work += external.dot(mean);
                self.last_drift[i] = drift;
            }
            if !self.position[i].is_finite() || !self.velocity[i].is_finite() {
                return Err(DemError::Unstable {
                    body: i,
                    time: self.time,
                    what: "non-finite state",
                    dt,
                });
            }
        }
        self.time += dt;
        self.compute_forces()?;
        for i in 0..n {
            self.velocity[i] += 0.5 * dt * (self.force[i] * self.inv_mass[i] + self.gravity);
            self.angular_velocity[i] += 0.5 * dt * self.torque[i] * self.inv_inertia[i];
        }
        self.steps += 1;
        Ok(())
    }

    /// Runs for `duration` (s).
    pub fn run_for(&mut self, duration: f64) -> Result<(), DemError> {
        let end = self.time + duration;
        while self.time < end - 0.5 * self.dt {
            self.step()?;
        }
        Ok(())
    }

    /// Runs until `stop` returns `Some`, or `limit` (s) has passed (`None`).
    pub fn run_until<T>(
        &mut self,
        limit: f64,
        mut stop: impl FnMut(&Self) -> Option<T>,
    ) -> Result<Option<T>, DemError> {
        let end = self.time + limit;
        while self.time < end {
            self.step()?;
            if let Some(v) = stop(self) {
                return Ok(Some(v));
            }
        }
        Ok(None)
    }
}
