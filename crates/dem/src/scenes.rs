//! Ready-made scenes for benchmarks, tests and examples.

use entrain_base::random::{Stream, Xoshiro256};
use entrain_contact::{
    Law, LinearCoulomb, LinearNormal, LinearTangential, NoRolling, Plane, Tension,
};
use glam::DVec3;

use crate::{EnergyMode, Engine, ExternalForce, FixedSpheres, TimeStep, Wall};

const D: f64 = 0.008;

/// The law of [`settling_box`]: Table 1's at k = 10⁷ N/m (linear springs, β = 0.5 on both
/// dashpots, μ = 0.5, the dashpot in full while sliding).
pub fn settling_law() -> LinearCoulomb {
    Law::new(
        LinearNormal::new(1e7, 0.5, Tension::Allowed).expect("valid constants"),
        LinearTangential::new(1e7, 0.5, 0.5, true).expect("valid constants"),
        NoRolling,
    )
}

/// Many grains settling: a hexagonal layer of 8 mm spheres (20 × 20, wider for n > 1,300: the
/// side is ⌈1.1 √(n/4)⌉, 56 × 56 = 3,136 spheres for 10⁴ grains), four side walls, and `n`
/// spheres of 3.88–4.12 mm radius on a loose lattice above, with seeded jitter and velocities
/// (±0.5 m/s) so contacts open within the first thousand steps; [`settling_law`].
pub fn settling_box(n: usize) -> Engine<LinearCoulomb> {
    settling_box_with(n, settling_law())
}

/// [`settling_box`] with another law of the same kind (another sliding convention, say).
pub fn settling_box_with(n: usize, law: LinearCoulomb) -> Engine<LinearCoulomb> {
    // About four layers of grains whatever n: the box widens with it.
    let side = ((n as f64 / 4.0).sqrt() * 1.1).ceil().max(20.0) as usize;
    let h = D * 3f64.sqrt() / 2.0;
    let mut centres = vec![];
    for j in 0..side {
        for i in 0..side {
            let x = i as f64 * D + if j % 2 == 1 { 0.5 * D } else { 0.0 };
            centres.push(DVec3::new(x, j as f64 * h, 0.0));
        }
    }
    let count = centres.len();
    let mut e = Engine::new(
        law,
        FixedSpheres::new(centres, vec![0.5 * D; count]),
        DVec3::new(0.0, 0.0, -9.81),
        TimeStep::Auto { safety: 0.5 },
    )
    .with_coordination(6);
    let (lx, ly) = (side as f64 * D, side as f64 * h);
    for (p, n) in [
        (DVec3::new(0.0, 0.0, 0.0), DVec3::X),
        (DVec3::new(lx - 0.5 * D, 0.0, 0.0), -DVec3::X),
        (DVec3::new(0.0, 0.0, 0.0), DVec3::Y),
        (DVec3::new(0.0, ly - h, 0.0), -DVec3::Y),
    ] {
        e.add_wall(Wall::Plane(Plane::new(p, n).expect("valid constants")));
    }
    let mut rng = Xoshiro256::new(0x9E37_79B9_7F4A_7C15);
    let mut next = move || rng.uniform();
    let (per_x, per_y) = (
        ((lx - 2.0 * D) / (1.06 * D)) as usize,
        ((ly - 2.0 * D) / (1.06 * D)) as usize,
    );
    for k in 0..n {
        let (i, j, l) = (k % per_x, (k / per_x) % per_y, k / (per_x * per_y));
        let p = DVec3::new(
            D + i as f64 * 1.06 * D + 0.01 * D * next(),
            D + j as f64 * 1.06 * D + 0.01 * D * next(),
            1.02 * D + l as f64 * 1.06 * D,
        );
        let b = e.add_sphere(p, 0.5 * D * (0.97 + 0.06 * next()), 2650.0);
        e.set_velocity(
            b,
            DVec3::new(next() - 0.5, next() - 0.5, next() - 0.7) * 1.0,
        );
    }
    e.resolve().expect("valid constants");
    e
}

/// Table 1's law: linear springs of 10⁸ N/m, β = 0.5 on both dashpots, μ = 0.5, the dashpot in
/// full while sliding.
pub fn table1_law() -> LinearCoulomb {
    Law::new(
        LinearNormal::new(1e8, 0.5, Tension::Allowed).expect("valid constants"),
        LinearTangential::new(1e8, 0.5, 0.5, true).expect("valid constants"),
        NoRolling,
    )
}

/// A steel grain of 8 mm settled for 1 ms (step 0.2 µs) in the pocket of [`hex_layer`] `n`,
/// [`table1_law`], under the energy growth check alone (as a threshold search's trials run);
/// and `trial(k)`, a copy pushed along x by 0.002 (k + 1) N, below what tips it out (0.2 W),
/// for 10³ s (longer than any measurement): what the one-grain step and the lanes are timed
/// and counted on.
pub fn pushed_pocket(
    n: usize,
) -> (
    Engine<LinearCoulomb>,
    impl Fn(usize) -> Engine<LinearCoulomb>,
) {
    let (centres, rest) = hex_layer(n, D);
    let count = centres.len();
    let bed = FixedSpheres::new(centres, vec![0.5 * D; count]);
    let gravity = DVec3::new(0.0, 0.0, -9.81);
    let mut engine = Engine::new(table1_law(), bed, gravity, TimeStep::Unchecked(2e-7));
    engine.add_sphere(rest, 0.5 * D, 7850.0);
    engine.set_energy(EnergyMode::Guard);
    engine.run_for(1e-3).expect("a resting grain is stable");
    let settled = engine.clone();
    let trial = move |k: usize| {
        let mut e = settled.clone();
        let start = e.time();
        e.add_force(ExternalForce {
            body: 0,
            direction: DVec3::X,
            history: entrain_pivot::Forcing::rectangular(0.002 * (1 + k) as f64, 1e3)
                .expect("a valid pulse"),
            start,
        });
        e
    };
    (engine, trial)
}

/// A flat hexagonal layer of n × n touching spheres of diameter d (m) in the plane z = 0, and the
/// resting centre of a grain of the same size in a pocket near the middle.
pub fn hex_layer(n: usize, d: f64) -> (Vec<DVec3>, DVec3) {
    let h = d * 3f64.sqrt() / 2.0;
    let mut c = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let x = i as f64 * d + if j % 2 == 1 { 0.5 * d } else { 0.0 };
            c.push(DVec3::new(x, j as f64 * h, 0.0));
        }
    }
    // An even row, so the pocket is the upward triangle (i, j), (i + 1, j), (i, j + 1).
    let (i, j) = (n / 2, n / 2 - (n / 2) % 2);
    let (a, b, e) = (c[j * n + i], c[j * n + i + 1], c[(j + 1) * n + i]);
    let mid = (a + b + e) / 3.0;
    let rest = mid + DVec3::new(0.0, 0.0, (d * d - (a - mid).length_squared()).sqrt());
    (c, rest)
}
