//! One grain resting in a pocket of hexagonal beds of 10², 10³, 10⁴ and 10⁵ fixed spheres: ns per
//! step (the cost must not grow with the bed); and the trials of a threshold search side by side
//! (`entrain_dem::lanes`), 4 and 8 grains a step in lanes against the same grain's step alone
//! under the same energy mode (the growth check alone, as a search's trials run), per grain-step
//! (criterion's throughput in elements: one element a grain-step).
//! Run: `cargo bench -p entrain-benches --bench dem_step`.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use entrain::contact::glam::DVec3;
use entrain::dem::lanes::{Lanes, M};
use entrain::dem::scenes::{hex_layer, pushed_pocket, table1_law};
use entrain::dem::{Engine, FixedSpheres, TimeStep};

fn steps(c: &mut Criterion) {
    let law = table1_law();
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

/// The grain of the 10⁴-sphere bed pushed along x by a pulse longer than any measurement (so
/// every step evaluates its forcing, as a trial's steps do), alone and 4 and 8 side by side.
fn lanes(c: &mut Criterion) {
    let (engine, pushed) = pushed_pocket(100);
    let count = engine.fixed_spheres().len();
    let mut group = c.benchmark_group("dem_step_lanes");
    group.throughput(Throughput::Elements(1));
    let mut alone = pushed(0);
    group.bench_function(format!("{count}_fixed_alone"), |b| {
        b.iter(|| black_box(&mut alone).step().unwrap())
    });
    group.throughput(Throughput::Elements(4));
    let mut four = Lanes::<4>::new((0..4).map(&pushed).collect()).unwrap();
    let all4 = M::splat(true);
    group.bench_function(format!("{count}_fixed_4_lanes"), |b| {
        b.iter(|| black_box(&mut four).step(all4))
    });
    group.throughput(Throughput::Elements(8));
    let mut eight = Lanes::<8>::new((0..8).map(&pushed).collect()).unwrap();
    let all8 = M::splat(true);
    group.bench_function(format!("{count}_fixed_8_lanes"), |b| {
        b.iter(|| black_box(&mut eight).step(all8))
    });
    group.finish();
}

criterion_group!(benches, steps, lanes);
criterion_main!(benches);
