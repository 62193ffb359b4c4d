//! Embedding `entrain-contact` in an engine of your own, with nothing else from the workspace.
//!
//! Three 8 mm grains are thrown onto a floor and at each other; they bounce, collide, roll and come
//! to rest under rolling resistance. The engine owns the bodies and a map of per-pair history; the
//! law is a type parameter chosen once, so the step loop is monomorphised. History is created when
//! a pair first touches and dropped when it separates.
//!
//! It also closes an energy balance. Slip and plastic rolling come from the law; the dashpots' work
//! is integrated by the engine with velocity Verlet's own trapezoid rule (force at a step times the
//! mean of the displacements before and after it), which makes the balance second order in dt —
//! the law's power × dt estimate alone is only first order. Run with `SAFETY=0.1` to see both
//! shrink.
//!
//! `cargo run --release -p entrain-contact --example embed`

use std::collections::HashMap;

use entrain_contact::glam::DVec3;
use entrain_contact::{
    Body, ContactLaw, EpsdRolling, Kinematics, Law, LinearCoulombEpsd, LinearNormal,
    LinearTangential, Plane, Tension, params,
};

const GRAVITY: DVec3 = DVec3::new(0.0, 0.0, -9.81);

/// Which pair a history belongs to: two bodies, or a body and the floor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Pair {
    Bodies(usize, usize),
    Floor(usize),
}

/// Per-body sums of one force evaluation: all contact forces, and their dashpot part.
#[derive(Debug, Clone, Copy, Default)]
struct Load {
    force: DVec3,
    torque: DVec3,
    viscous_force: DVec3,
    viscous_torque: DVec3,
}

struct Engine<L: ContactLaw> {
    law: L,
    bodies: Vec<Body>,
    loads: Vec<Load>,
    /// Displacement and rotation of each body over the previous drift.
    last_moves: Vec<(DVec3, DVec3)>,
    floor: Plane,
    history: HashMap<Pair, L::State>,
    /// Dashpot energy as the law estimates it (first order).
    viscous_estimate: f64,
    /// Dashpot energy by the trapezoid rule (second order).
    viscous_work: f64,
    /// Coulomb slip and plastic rolling.
    slip: f64,
}

impl<L: ContactLaw> Engine<L> {
    fn accumulate(&mut self, pair: Pair, kin: Option<Kinematics>, dt: f64) {
        let Some(kin) = kin else {
            // Separated: the pair forgets its history.
            self.history.remove(&pair);
            return;
        };
        // Memoryless laws keep no map entries at all.
        let mut scratch = L::State::default();
        let state = if L::HAS_HISTORY {
            self.history.entry(pair).or_default()
        } else {
            &mut scratch
        };
        let out = self.law.evaluate(&kin, state, dt);
        self.viscous_estimate += out.dissipation.viscous();
        self.slip += out.dissipation.slip();
        let (i, j) = match pair {
            Pair::Bodies(i, j) => (i, Some(j)),
            Pair::Floor(i) => (i, None),
        };
        let a = &mut self.loads[i];
        a.force += out.force;
        a.torque += out.torque1;
        a.viscous_force += out.viscous_force;
        a.viscous_torque += out.viscous_torque1;
        if let Some(j) = j {
            let b = &mut self.loads[j];
            b.force -= out.force;
            b.torque += out.torque2;
            b.viscous_force -= out.viscous_force;
            b.viscous_torque += out.viscous_torque2;
        }
    }

    fn kick(&mut self, dt: f64) {
        for (b, load) in self.bodies.iter_mut().zip(&self.loads) {
            let inv_inertia = b.inv_mass / (0.4 * b.radius * b.radius);
            b.velocity += 0.5 * dt * (load.force * b.inv_mass + GRAVITY);
            b.angular_velocity += 0.5 * dt * load.torque * inv_inertia;
        }
    }

    fn step(&mut self, dt: f64) -> Result<(), entrain_contact::ContactError> {
        self.kick(dt);
        for ((b, load), last) in self
            .bodies
            .iter_mut()
            .zip(&self.loads)
            .zip(&mut self.last_moves)
        {
            let moved = (dt * b.velocity, dt * b.angular_velocity);
            b.position += moved.0;
            // The dashpot load of the last evaluation acts over half the drift before it and half
            // the drift after it.
            self.viscous_work -= load.viscous_force.dot(0.5 * (last.0 + moved.0))
                + load.viscous_torque.dot(0.5 * (last.1 + moved.1));
            *last = moved;
        }
        self.loads.iter_mut().for_each(|l| *l = Load::default());
        let n = self.bodies.len();
        for i in 0..n {
            let kin = Kinematics::sphere_plane(&self.bodies[i], &self.floor)?;
            self.accumulate(Pair::Floor(i), kin, dt);
            for j in i + 1..n {
                let kin = Kinematics::sphere_sphere(&self.bodies[i], &self.bodies[j])?;
                self.accumulate(Pair::Bodies(i, j), kin, dt);
            }
        }
        self.kick(dt);
        Ok(())
    }

    /// Kinetic + potential energy of the bodies, plus what the contacts store.
    fn energy(&self) -> f64 {
        let bodies: f64 = self
            .bodies
            .iter()
            .map(|b| {
                let (m, i) = (b.mass(), 0.4 * b.mass() * b.radius * b.radius);
                0.5 * m * b.velocity.length_squared()
                    + 0.5 * i * b.angular_velocity.length_squared()
                    - m * GRAVITY.dot(b.position)
            })
            .sum();
        let mut stored = 0.0;
        let n = self.bodies.len();
        for i in 0..n {
            let pairs = (i + 1..n)
                .map(|j| {
                    (
                        Pair::Bodies(i, j),
                        Kinematics::sphere_sphere(&self.bodies[i], &self.bodies[j]),
                    )
                })
                .chain(std::iter::once((
                    Pair::Floor(i),
                    Kinematics::sphere_plane(&self.bodies[i], &self.floor),
                )));
            for (pair, kin) in pairs {
                if let Ok(Some(kin)) = kin {
                    let state = self.history.get(&pair).copied().unwrap_or_default();
                    stored += self.law.stored_energy(&kin, &state);
                }
            }
        }
        bodies + stored
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (r, m) = (0.004, 2.1e-3);
    let law: LinearCoulombEpsd = Law::new(
        LinearNormal::new(1e8, 0.5, Tension::Allowed)?,
        LinearTangential::new(1e8, 0.5, 0.5, true)?,
        EpsdRolling::new(0.1, 2.25, 0.3)?,
    );
    // A safety factor on the slip–spin limit, the lowest mode of one contact.
    let safety: f64 = std::env::var("SAFETY")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.5);
    let dt = safety * params::critical_dt_tangential(1e8, m, 0.5)?;
    let bodies = vec![
        Body::mobile(
            DVec3::new(-0.02, 0.0, 0.01),
            DVec3::new(0.2, 0.0, 0.0),
            DVec3::ZERO,
            r,
            m,
        )?,
        Body::mobile(DVec3::new(0.0, 0.0, 0.004), DVec3::ZERO, DVec3::ZERO, r, m)?,
        Body::mobile(
            DVec3::new(0.02, 0.001, 0.02),
            DVec3::new(-0.1, 0.0, 0.0),
            DVec3::new(0.0, 5.0, 0.0),
            r,
            m,
        )?,
    ];
    let n = bodies.len();
    let mut engine = Engine {
        law,
        bodies,
        loads: vec![Load::default(); n],
        last_moves: vec![(DVec3::ZERO, DVec3::ZERO); n],
        floor: Plane::new(DVec3::ZERO, DVec3::Z)?,
        history: HashMap::new(),
        viscous_estimate: 0.0,
        viscous_work: 0.0,
        slip: 0.0,
    };
    let e0 = engine.energy();
    let steps = (1.0 / dt) as usize; // one second
    for _ in 0..steps {
        engine.step(dt)?;
    }
    println!(
        "law {}, dt = {:.3} us, {steps} steps",
        engine.law.name(),
        dt * 1e6
    );
    for (i, b) in engine.bodies.iter().enumerate() {
        println!(
            "grain {i}: z = {:.6} m, |v| = {:.2e} m/s",
            b.position.z,
            b.velocity.length()
        );
    }
    println!("open contacts with history: {}", engine.history.len());
    let lost = e0 - engine.energy();
    let first = engine.viscous_estimate + engine.slip;
    let second = engine.viscous_work + engine.slip;
    println!("energy lost by the grains     {lost:.6e} J");
    println!(
        "dissipated, law estimate      {first:.6e} J ({:+.2e} relative)",
        (first - lost) / lost
    );
    println!(
        "dissipated, trapezoid work    {second:.6e} J ({:+.2e} relative)",
        (second - lost) / lost
    );
    Ok(())
}
