//! How far the engine's one-grain step is from the plainest code of the same physics: a
//! hand-written kernel of one grain on three fixed spheres (Table 1 law, velocity Verlet, the
//! energy account's viscous work and slip), timed against `Engine::step` in interleaved rounds;
//! and what the same kernel gives when several grains (the trials of a threshold search) are
//! stepped side by side, one per vector lane.
//!
//! `cargo run --release -p entrain-dem --example floor_kernel -- 1000000` prints, round by
//! round, the kernel's time per step, the kernel's per grain-step with two grains' steps
//! interleaved (whether the step is bound by latency or by throughput), the same per
//! grain-step with 2, 4 and 8 grains in lanes, the engine's, and the ratio of engine to kernel.
//! Add `floor`, `lanes2`, `lanes4`, `lanes8` or `engine` after the step count to run one of
//! them alone (for `valgrind --tool=callgrind`, less the same with 0 steps). The lanes pay only
//! where the build may use wide vectors: `RUSTFLAGS="-C target-cpu=x86-64-v3"` (AVX2, four
//! lanes an instruction) with a target folder of its own (`CARGO_TARGET_DIR=target/v3`), where
//! the default build has SSE2's two.
//!
//! The kernel is a measuring stick, not a second engine: it knows three candidates, one law and
//! no events, walls, forcing or checks beyond one finiteness test. Before timing, both settle the
//! grain for 1 ms from the same start and must agree on its height to 1e-12 relative (the same
//! arithmetic in a different order can differ in the last bits, and a wrong law by far more),
//! else it exits with an error. The lanes must give each grain the bits of the kernel stepping
//! it alone (four grains: at rest, pushed, thrown up and spun, 20,000 steps; and some lane must
//! have slipped and some contact reopened), else it exits with an error too.

use entrain_contact::{Law, LinearCoulomb, LinearNormal, LinearTangential, NoRolling, Tension};
use entrain_dem::lanes::{M, V, V3, mask};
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

/// `N` grains in one pocket, one per lane (the trials of a threshold search side by side:
/// the same grain and spheres, each lane its own state).
#[derive(Clone, Copy)]
struct Lanes<const N: usize> {
    position: V3<N>,
    velocity: V3<N>,
    spin: V3<N>,
    force: V3<N>,
    torque: V3<N>,
    viscous_force: V3<N>,
    viscous_torque: V3<N>,
    last_drift: (V3<N>, V3<N>),
    viscous_work: V<N>,
    slip: V<N>,
    open: [M<N>; 3],
    history: [V3<N>; 3],
}

impl<const N: usize> Lanes<N> {
    /// Every lane a copy of `g` on `near`.
    fn new(g: &Grain, near: &[Candidate; 3]) -> Self {
        let mut lanes = Lanes {
            position: V3::zero(),
            velocity: V3::zero(),
            spin: V3::zero(),
            force: V3::zero(),
            torque: V3::zero(),
            viscous_force: V3::zero(),
            viscous_torque: V3::zero(),
            last_drift: (V3::zero(), V3::zero()),
            viscous_work: V::splat(0.0),
            slip: V::splat(0.0),
            open: [M([0; N]); 3],
            history: [V3::zero(); 3],
        };
        for l in 0..N {
            lanes.put(l, g, near);
        }
        lanes
    }

    /// Lane `l`'s grain and contacts; the grain's constants and the spheres' places from
    /// `template` and `spheres`.
    fn get(&self, l: usize, template: &Grain, spheres: &[Candidate; 3]) -> (Grain, [Candidate; 3]) {
        let mut g = *template;
        g.position = self.position.get(l);
        g.velocity = self.velocity.get(l);
        g.spin = self.spin.get(l);
        g.force = self.force.get(l);
        g.torque = self.torque.get(l);
        g.viscous_force = self.viscous_force.get(l);
        g.viscous_torque = self.viscous_torque.get(l);
        g.last_drift = (self.last_drift.0.get(l), self.last_drift.1.get(l));
        g.viscous_work = self.viscous_work.0[l];
        g.slip = self.slip.0[l];
        let mut near = *spheres;
        for (c, n) in near.iter_mut().enumerate() {
            n.open = self.open[c].0[l] != 0;
            n.history = self.history[c].get(l);
        }
        (g, near)
    }

    /// Stores `g` and `near` as lane `l`.
    fn put(&mut self, l: usize, g: &Grain, near: &[Candidate; 3]) {
        self.position.set(l, g.position);
        self.velocity.set(l, g.velocity);
        self.spin.set(l, g.spin);
        self.force.set(l, g.force);
        self.torque.set(l, g.torque);
        self.viscous_force.set(l, g.viscous_force);
        self.viscous_torque.set(l, g.viscous_torque);
        self.last_drift.0.set(l, g.last_drift.0);
        self.last_drift.1.set(l, g.last_drift.1);
        self.viscous_work.0[l] = g.viscous_work;
        self.slip.0[l] = g.slip;
        for (c, n) in near.iter().enumerate() {
            self.open[c].0[l] = mask(n.open);
            self.history[c].set(l, n.history);
        }
    }
}

/// `steps` steps of the `N` grains of `lanes` side by side. False when a state went
/// non-finite.
#[inline(never)]
fn run_lanes<const N: usize>(
    lanes: &mut Lanes<N>,
    g: &Grain,
    spheres: &[Candidate; 3],
    steps: usize,
) -> bool {
    let mut finite = M([u64::MAX; N]);
    for _ in 0..steps {
        finite = finite.and(step_lanes(lanes, g, spheres));
    }
    finite.0.iter().all(|&ok| ok != 0)
}

/// [`run_lanes`] of `width` (2, 4 or anything else for 8) lanes, each a copy of `g` on `near`.
fn run_width(width: usize, g: &Grain, near: &[Candidate; 3], steps: usize) -> bool {
    match width {
        2 => run_lanes(&mut Lanes::<2>::new(g, near), g, near, steps),
        4 => run_lanes(&mut Lanes::<4>::new(g, near), g, near, steps),
        _ => run_lanes(&mut Lanes::<8>::new(g, near), g, near, steps),
    }
}

/// [`step`] on every lane at once, its branches turned into selections: each lane's result is
/// what `step` gives its grain alone, to the bit (`main` checks it). The grain's constants are
/// those of `g` on every lane.
#[inline(always)]
fn step_lanes<const N: usize>(s: &mut Lanes<N>, g: &Grain, spheres: &[Candidate; 3]) -> M<N> {
    let (k, c, half) = (STIFFNESS, g.damping, 0.5 * DT);
    let splat = V::<N>::splat;
    let gravity = V3::splat(GRAVITY);
    let (inv_mass, inv_inertia) = (splat(g.inv_mass), splat(g.inv_inertia));
    s.velocity = s
        .velocity
        .add(s.force.times(inv_mass).add(gravity).scaled(splat(half)));
    s.spin = s.spin.add(s.torque.scaled(splat(half)).times(inv_inertia));
    let drift = (s.velocity.scaled(splat(DT)), s.spin.scaled(splat(DT)));
    s.position = s.position.add(drift.0);
    let mean = (
        s.last_drift.0.add(drift.0).scaled(splat(0.5)),
        s.last_drift.1.add(drift.1).scaled(splat(0.5)),
    );
    s.viscous_work = s.viscous_work - (s.viscous_force.dot(mean.0) + s.viscous_torque.dot(mean.1));
    s.last_drift = drift;
    let sum = s.position.element_sum() + s.velocity.element_sum() + s.spin.element_sum();
    let finite = M(sum.0.map(|x| mask(x.is_finite())));
    let (mut force, mut torque) = (V3::zero(), V3::zero());
    let (mut viscous_force, mut viscous_torque) = (V3::zero(), V3::zero());
    let mut slip = splat(0.0);
    let (p, v, w) = (s.position, s.velocity, s.spin);
    for (i, n) in spheres.iter().enumerate() {
        let d = p.sub(V3::splat(n.centre));
        let distance2 = d.dot(d);
        let reach = g.radius + n.radius;
        let touching = distance2.ge(splat(reach * reach)).not();
        let h = s.open[i].select3(s.history[i], V3::zero());
        let distance = distance2.sqrt();
        let overlap = reach - distance;
        let normal = d.times(distance * (1.0 / distance2));
        let branch = normal.scaled(-(g.radius - 0.5 * overlap));
        let rate = -v.dot(normal);
        let tangential = v.add(w.cross(branch)).add(normal.scaled(rate));
        let spring = k * overlap;
        let normal_viscous = c * rate;
        let length2 = h.dot(h);
        let along = h.dot(normal);
        let spin_n = w.scaled(splat(0.5)).dot(normal);
        let turned = h
            .sub(normal.scaled(along))
            .add(normal.cross(h).scaled(splat(DT)).times(spin_n));
        let twist2 = (spin_n * DT) * (spin_n * DT);
        let u = along * along / length2 * (1.0 + twist2) - twist2;
        let carried = length2
            .eq(splat(0.0))
            .select3(h, turned.add(turned.times(0.5 * u)));
        let trial = carried.add(tangential.times(splat(DT)));
        let limit = FRICTION * spring;
        let slipping = ((k * k) * trial.dot(trial)).gt(limit * limit);
        let length = trial.dot(trial).sqrt();
        let history = slipping.select3(trial.times(limit / k / length), trial);
        slip = slipping
            .and(touching)
            .select(slip + limit * (length - limit / k), slip);
        let shear_viscous = tangential.scaled(splat(-c));
        let total = normal
            .scaled(spring + normal_viscous)
            .add(shear_viscous)
            .sub(history.scaled(splat(k)));
        force = touching.select3(force.add(total), force);
        torque = touching.select3(torque.add(branch.cross(total)), torque);
        viscous_force = touching.select3(
            viscous_force.add(normal.scaled(normal_viscous).add(shear_viscous)),
            viscous_force,
        );
        viscous_torque = touching.select3(
            viscous_torque.add(branch.cross(shear_viscous)),
            viscous_torque,
        );
        s.history[i] = touching.select3(history, s.history[i]);
        s.open[i] = touching;
    }
    s.force = force;
    s.torque = torque;
    s.viscous_force = viscous_force;
    s.viscous_torque = viscous_torque;
    s.slip = s.slip + slip;
    s.velocity = s
        .velocity
        .add(s.force.times(inv_mass).add(gravity).scaled(splat(half)));
    s.spin = s.spin.add(s.torque.scaled(splat(half)).times(inv_inertia));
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
    // The lanes start apart, and each must end where the same grain stepped alone ends, to the
    // bit: the lanes share instructions, not arithmetic. The starts are chosen so that the
    // selections stand in for every branch of `step`: lane 0 at rest, lane 1 pushed sideways
    // (its contacts stick), lane 2 thrown up (they open, and close again when it lands), lane 3
    // spun fast (they slip). The check fails if no lane slipped or no contact reopened.
    let kicked = |l: usize| {
        let mut one = g;
        match l {
            1 => one.velocity.x += 1e-3,
            2 => one.velocity.z += 0.05,
            3 => one.spin.y += 50.0,
            _ => {}
        }
        one
    };
    let check = |lanes_ok: bool, ends: Vec<(Grain, [Candidate; 3])>| -> Result<(), String> {
        let (mut slipped, mut reopened) = (false, false);
        for (l, (end, end_near)) in ends.iter().enumerate() {
            let (mut alone, mut alone_near) = (kicked(l), near);
            for _ in 0..20_000 {
                let was = alone_near.map(|n| n.open);
                if !lanes_ok || !run(&mut alone, &mut alone_near, 1) {
                    return Err("a grain's state went non-finite".into());
                }
                reopened |= (0..3).any(|c| !was[c] && alone_near[c].open);
            }
            slipped |= alone.slip > 0.0;
            let same = alone.position == end.position
                && alone.velocity == end.velocity
                && alone.spin == end.spin
                && alone.viscous_work == end.viscous_work
                && alone.slip == end.slip
                && alone_near
                    .iter()
                    .zip(end_near)
                    .all(|(a, b)| a.open == b.open && a.history == b.history);
            if !same {
                return Err(format!("lane {l} is not the grain stepped alone"));
            }
        }
        if !(slipped && reopened) {
            return Err(format!(
                "the lanes' check missed a branch (a slip: {slipped}, a contact reopened: \
                 {reopened})"
            ));
        }
        Ok(())
    };
    let mut four = Lanes::<4>::new(&g, &near);
    for l in 0..4 {
        four.put(l, &kicked(l), &near);
    }
    let ok = run_lanes(&mut four, &g, &near, 20_000);
    check(ok, (0..4).map(|l| four.get(l, &g, &near)).collect())?;
    println!(
        "four lanes stepped together (at rest, pushed, thrown up, spun): each lane is its \
         grain stepped alone, to the bit"
    );
    match only {
        Some(lanes @ ("lanes2" | "lanes4" | "lanes8")) => {
            run_width(lanes[5..].parse().unwrap_or(8), &g, &near, steps);
            return Ok(());
        }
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
        let mut lanes = [0.0; 3];
        for (time, width) in lanes.iter_mut().zip([2, 4, 8]) {
            let t = std::time::Instant::now();
            if !run_width(width, &g, &near, steps) {
                return Err("a lane's state went non-finite".into());
            }
            *time = t.elapsed().as_secs_f64() * 1e9 / (steps * width) as f64;
        }
        let t = std::time::Instant::now();
        for _ in 0..steps {
            engine.step().map_err(|e| e.to_string())?;
        }
        let full = t.elapsed().as_secs_f64() * 1e9 / steps as f64;
        println!(
            "round {round}: kernel {floor:.1} ns a step, two grains interleaved {:.1} ns a \
             grain-step, in 2/4/8 lanes {:.1}/{:.1}/{:.1} ns a grain-step, engine {full:.1} ns \
             (engine / kernel {:.2})",
            0.5 * pair,
            lanes[0],
            lanes[1],
            lanes[2],
            full / floor
        );
    }
    Ok(())
}
