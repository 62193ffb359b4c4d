//! One grain resting in a pocket of hexagonal beds of 10², 10³, 10⁴ and 10⁵ fixed spheres: ns per
//! step (the cost must not grow with the bed). Run: `cargo bench -p entrain-benches --bench dem_step`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use entrain::contact::glam::DVec3;
use entrain::contact::{Law, LinearCoulomb, LinearNormal, LinearTangential, NoRolling, Tension};
use entrain::dem::scenes::hex_layer;
use entrain::dem::{Engine, FixedSpheres, TimeStep};

fn steps(c: &mut Criterion) {
    let law: LinearCoulomb = Law::new(
        LinearNormal::new(1e8, 0.5, Tension::Allowed).unwrap(),
        LinearTangential::new(1e8, 0.5, 0.5, true).unwrap(),
        NoRolling,
    );
    let d = 0.008;
    let mut group = c.benchmark_group("dem_step_one_grain");
    for n in [10usize, 32, 100, 316] {
        let (centres, rest) = hex_layer(n, d);
        let count = centres.len();
        let bed = FixedSpheres::new(centres, vec![0.5 * d; count]);
        eprintln!(
            "{count} fixed spheres: {:.1} bytes per fixed sphere with the grid",
            bed.bytes_per_sphere()
        );
        let mut engine = Engine::new(
            law,
            bed,
            DVec3::new(0.0, 0.0, -9.81),
            TimeStep::Unchecked(2e-7),
        );
        engine.add_sphere(rest, 0.5 * d, 7850.0);
        engine.run_for(1e-3).unwrap();
        group.bench_function(format!("{count}_fixed"), |b| {
            b.iter(|| black_box(&mut engine).step().unwrap())
        });
        let mut quiet = engine.clone();
        quiet.track_energy(false);
        group.bench_function(format!("{count}_fixed_no_energy"), |b| {
            b.iter(|| black_box(&mut quiet).step().unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, steps);
criterion_main!(benches);
