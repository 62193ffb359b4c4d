//! How far the engine's one-grain step is from the plainest code of the same physics: a
//! hand-written kernel of one grain on three fixed spheres (Table 1 law, velocity Verlet, the
//! energy account's viscous work and slip), timed against `Engine::step` in interleaved rounds.
//!
//! `cargo run --release -p entrain-dem --example floor_kernel -- 1000000` prints, round by
//! round, the kernel's time per step, the kernel's per grain-step with two grains' steps
//! interleaved (whether the step is bound by latency or by throughput), the engine's, and the
//! ratio of engine to kernel. Add `floor` or `engine` after the step count to run one
//! of them alone (for `valgrind --tool=callgrind`, less the same with 0 steps).
//!
//! The kernel is a measuring stick, not a second engine: it knows three candidates, one law and
//! no events, walls, forcing or checks beyond one finiteness test. Before timing, both settle the
//! grain for 1 ms from the same start and must agree on its height to 1e-12 relative (the same
//! arithmetic in a different order can differ in the last bits, and a wrong law by far more),
//! else it exits with an error.

use entrain_contact::{Law, LinearCoulomb, LinearNormal, LinearTangential, NoRolling, Tension};
use entrain_dem::{Engine, FixedSpheres, TimeStep};
use glam::DVec3;

/// Table 1: k_n = k_s = 1e8 N/m, μ = 0.5, damping ratios 0.5 (dashpots 2·0.5·√(m k)).
const STIFFNESS: f64 = 1e8;
const FRICTION: f64 = 0.5;
const DT: f64 = 2e-7;
const GRAVITY: DVec3 = DVec3::new(0.0, 0.0, -9.81);

/// A fixed sphere near the grain, with the shear history of their contact.
#[derive(Clone, Copy)]
struct Candidate {
    centre: DVec3,
    radius: f64,
    open: bool,
    history: DVec3,
}

/// The grain, its last loads and its energy account.
#[derive(Clone, Copy)]
struct Grain {
    position: DVec3,
    velocity: DVec3,
    spin: DVec3,
    force: DVec3,
    torque: DVec3,
    viscous_force: DVec3,
    viscous_torque: DVec3,
    last_drift: (DVec3, DVec3),
    viscous_work: f64,
    slip: f64,
    radius: f64,
    inv_mass: f64,
    inv_inertia: f64,
    /// The dashpot coefficient, normal and shear alike (m the grain's mass).
    damping: f64,
}

/// `steps` velocity-Verlet steps; false when the state went non-finite.
#[inline(never)]
fn run(g: &mut Grain, near: &mut [Candidate; 3], steps: usize) -> bool {
    let mut finite = true;
    for _ in 0..steps {
        finite &= step(g, near);
    }
    finite
}

/// [`run`] of two grains, their steps interleaved: when a step is bound by the latency of its
/// chain of dependent operations, the second grain's step fills the gaps and a pair costs less
/// than two steps; when it is bound by how many operations the core retires, it costs two.
#[inline(never)]
fn run_two(
    one: (&mut Grain, &mut [Candidate; 3]),
    two: (&mut Grain, &mut [Candidate; 3]),
    steps: usize,
) -> bool {
    let mut finite = true;
    for _ in 0..steps {
        finite &= step(one.0, one.1);
        finite &= step(two.0, two.1);
    }
    finite
}

/// One velocity-Verlet step; false when the state went non-finite.
#[inline(always)]
fn step(g: &mut Grain, near: &mut [Candidate; 3]) -> bool {
    let (k, c, half) = (STIFFNESS, g.damping, 0.5 * DT);
    let mut finite = true;
    {
        g.velocity += half * (g.force * g.inv_mass + GRAVITY);
        g.spin += half * g.torque * g.inv_inertia;
        let drift = (DT * g.velocity, DT * g.spin);
        g.position += drift.0;
        // The last loads act over half the drift before them and half after.
        let mean = (
            0.5 * (g.last_drift.0 + drift.0),
            0.5 * (g.last_drift.1 + drift.1),
        );
        g.viscous_work -= g.viscous_force.dot(mean.0) + g.viscous_torque.dot(mean.1);
        g.last_drift = drift;
        finite &= (g.position.element_sum() + g.velocity.element_sum() + g.spin.element_sum())
            .is_finite();
        let (mut force, mut torque) = (DVec3::ZERO, DVec3::ZERO);
        let (mut viscous_force, mut viscous_torque, mut slip) = (DVec3::ZERO, DVec3::ZERO, 0.0);
        for n in near.iter_mut() {
            let d = g.position - n.centre;
            let distance2 = d.length_squared();
            let reach = g.radius + n.radius;
            if distance2 >= reach * reach {
                n.open = false;
                continue;
            }
            if !n.open {
                n.open = true;
                n.history = DVec3::ZERO;
            }
            let distance = distance2.sqrt();
            let overlap = reach - distance;
            let normal = d * (distance * (1.0 / distance2));
            let branch = -(g.radius - 0.5 * overlap) * normal;
            let rate = -g.velocity.dot(normal);
            let tangential = g.velocity + g.spin.cross(branch) + rate * normal;
            let spring = k * overlap;
            let normal_viscous = c * rate;
            // The history carried into the tangent plane (first-order turn about n, length kept).
            let h = n.history;
            let length2 = h.length_squared();
            let carried = if length2 == 0.0 {
                h
            } else {
                let along = h.dot(normal);
                let spin_n = (0.5 * g.spin).dot(normal);
                let turned = (h - along * normal) + (DT * normal.cross(h)) * spin_n;
                let twist2 = (spin_n * DT) * (spin_n * DT);
                let u = along * along / length2 * (1.0 + twist2) - twist2;
                turned + turned * (0.5 * u)
            };
            let trial = carried + tangential * DT;
            let limit = FRICTION * spring;
            n.history = if k * k * trial.length_squared() > limit * limit {
                let length = trial.length();
                slip += limit * (length - limit / k);
                trial * (limit / k / length)
            } else {
                trial
            };
            let shear_viscous = -c * tangential;
            let total = (spring + normal_viscous) * normal + shear_viscous - k * n.history;
            force += total;
            torque += branch.cross(total);
            viscous_force += normal_viscous * normal + shear_viscous;
            viscous_torque += branch.cross(shear_viscous);
        }
        g.force = force;
        g.torque = torque;
        g.viscous_force = viscous_force;
        g.viscous_torque = viscous_torque;
        g.slip += slip;
        g.velocity += half * (g.force * g.inv_mass + GRAVITY);
        g.spin += half * g.torque * g.inv_inertia;
    }
    finite
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let steps: usize = args
        .get(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let only = args.get(2).map(String::as_str);
    let (d, size) = (0.008, 100);
    let (centres, rest) = entrain_dem::scenes::hex_layer(size, d);
    let law: LinearCoulomb = Law::new(
        LinearNormal::new(STIFFNESS, 0.5, Tension::Allowed).map_err(|e| e.to_string())?,
        LinearTangential::new(STIFFNESS, FRICTION, 0.5, true).map_err(|e| e.to_string())?,
        NoRolling,
    );
    let count = centres.len();
    let mut engine = Engine::new(
        law,
        FixedSpheres::new(centres.clone(), vec![0.5 * d; count]),
        GRAVITY,
        TimeStep::Unchecked(DT),
    );
    engine.add_sphere(rest, 0.5 * d, 7850.0);
    engine.run_for(1e-3).map_err(|e| e.to_string())?;

    let radius = 0.5 * d;
    let mass = 7850.0 * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
    let mut pocket = centres
        .iter()
        .filter(|c| (**c - rest).length() < 1.01 * d)
        .map(|&centre| Candidate {
            centre,
            radius,
            open: false,
            history: DVec3::ZERO,
        });
    let (Some(a), Some(b), Some(e)) = (pocket.next(), pocket.next(), pocket.next()) else {
        return Err("the pocket has fewer than three spheres".into());
    };
    let mut near = [a, b, e];
    let mut g = Grain {
        position: rest,
        velocity: DVec3::ZERO,
        spin: DVec3::ZERO,
        force: DVec3::ZERO,
        torque: DVec3::ZERO,
        viscous_force: DVec3::ZERO,
        viscous_torque: DVec3::ZERO,
        last_drift: (DVec3::ZERO, DVec3::ZERO),
        viscous_work: 0.0,
        slip: 0.0,
        radius,
        inv_mass: 1.0 / mass,
        inv_inertia: 1.0 / (0.4 * mass * radius * radius),
        damping: 2.0 * 0.5 * (mass * STIFFNESS).sqrt(),
    };
    // The engine's first step evaluates the loads before it moves; so does this first call.
    run(&mut g, &mut near, (1e-3 / DT).round() as usize);
    let (z, z_engine) = (g.position.z, engine.position(0).z);
    let agreement = (z - z_engine).abs() / z_engine.abs();
    println!("height after 1 ms: kernel {z:.15e} m, engine {z_engine:.15e} m ({agreement:.1e})");
    // A NaN height fails this too.
    if agreement.is_nan() || agreement > 1e-12 {
        return Err(format!(
            "the kernel and the engine disagree ({agreement:.1e}): not the same physics"
        ));
    }
    match only {
        Some("floor") => {
            run(&mut g, &mut near, steps);
            return Ok(());
        }
        Some("engine") => {
            for _ in 0..steps {
                engine.step().map_err(|e| e.to_string())?;
            }
            return Ok(());
        }
        _ => {}
    }
    let (mut g2, mut near2) = (g, near);
    for round in 1..=3 {
        let t = std::time::Instant::now();
        if !run(&mut g, &mut near, steps) {
            return Err("the kernel's state went non-finite".into());
        }
        let floor = t.elapsed().as_secs_f64() * 1e9 / steps as f64;
        let t = std::time::Instant::now();
        if !run_two((&mut g, &mut near), (&mut g2, &mut near2), steps) {
            return Err("the kernel's state went non-finite".into());
        }
        let pair = t.elapsed().as_secs_f64() * 1e9 / steps as f64;
        let t = std::time::Instant::now();
        for _ in 0..steps {
            engine.step().map_err(|e| e.to_string())?;
        }
        let full = t.elapsed().as_secs_f64() * 1e9 / steps as f64;
        println!(
            "round {round}: kernel {floor:.1} ns a step, two grains interleaved {:.1} ns a \
             grain-step, engine {full:.1} ns (engine / kernel {:.2})",
            0.5 * pair,
            full / floor
        );
    }
    Ok(())
}
