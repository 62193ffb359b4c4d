//! ns per contact evaluation for each named law, on seeded random touching pairs.
//!
//! Two figures per law: the law alone on precomputed kinematics, and kinematics + law from two
//! bodies (what an engine pays per touching pair). Run: `cargo bench -p entrain-benches --bench contact_laws`.

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use entrain::contact::glam::DVec3;
use entrain::contact::{
    Body, ContactLaw, EpsdRolling, HertzDamping, HertzMindlin, HertzMindlinEpsd, HertzNormal,
    Kinematics, Law, LinearCoulomb, LinearCoulombEpsd, LinearFrictionless, LinearNormal,
    LinearTangential, MindlinTangential, NoRolling, Tension,
};
use entrain_benches::SplitMix;
use std::hint::black_box;

const PAIRS: usize = 4096;

/// Touching pairs of 8 mm grains, overlaps 0.1–2 µm, speeds ~0.1 m/s, spins ~10 rad/s; every
/// fourth partner fixed, as in a bed.
fn pairs() -> Vec<(Body, Body)> {
    let mut rng = SplitMix::new(0x5EED);
    let r = 0.004;
    let m = 2.1e-3;
    (0..PAIRS)
        .map(|i| {
            let n = rng.vec(1.0).normalize();
            let overlap = 1e-7 + 1.9e-6 * (0.5 + 0.5 * rng.unit());
            let a = Body::mobile(rng.vec(0.01), rng.vec(0.1), rng.vec(10.0), r, m).unwrap();
            let pos = a.position - n * (2.0 * r - overlap);
            let b = if i % 4 == 0 {
                Body::fixed(pos, r).unwrap()
            } else {
                Body::mobile(pos, rng.vec(0.1), rng.vec(10.0), r, m).unwrap()
            };
            (a, b)
        })
        .collect()
}

fn bench_law<L: ContactLaw>(c: &mut Criterion, name: &str, law: L) {
    let bodies = pairs();
    let kins: Vec<Kinematics> = bodies
        .iter()
        .map(|(a, b)| Kinematics::sphere_sphere(a, b).unwrap().unwrap())
        .collect();
    let mut group = c.benchmark_group(name);
    group.throughput(Throughput::Elements(PAIRS as u64));
    group.bench_function("law", |bench| {
        bench.iter_batched_ref(
            || vec![L::State::default(); PAIRS],
            |states| {
                let mut sum = DVec3::ZERO;
                for (kin, state) in kins.iter().zip(states.iter_mut()) {
                    let out = law.evaluate(black_box(kin), state, 1e-6);
                    sum += out.force + out.torque1;
                }
                black_box(sum)
            },
            BatchSize::LargeInput,
        )
    });
    group.bench_function("kinematics+law", |bench| {
        bench.iter_batched_ref(
            || vec![L::State::default(); PAIRS],
            |states| {
                let mut sum = DVec3::ZERO;
                for ((a, b), state) in bodies.iter().zip(states.iter_mut()) {
                    if let Ok(Some(kin)) = Kinematics::sphere_sphere(black_box(a), black_box(b)) {
                        let out = law.evaluate(&kin, state, 1e-6);
                        sum += out.force + out.torque1;
                    }
                }
                black_box(sum)
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

fn laws(c: &mut Criterion) {
    let (k, beta, mu) = (1e8, 0.5, 0.5);
    let linear = LinearNormal::new(k, beta, Tension::Allowed).unwrap();
    let shear = LinearTangential::new(k, mu, beta, true).unwrap();
    let hertz = HertzNormal::new(1.1e11, HertzDamping::Restitution(0.5), Tension::Allowed).unwrap();
    let mindlin = MindlinTangential::new(4.2e10, mu, 0.3, true).unwrap();
    let epsd = EpsdRolling::new(0.05, 2.25, 0.3).unwrap();
    let frictionless: LinearFrictionless = Law::normal_only(linear);
    let coulomb: LinearCoulomb = Law::new(linear, shear, NoRolling);
    let coulomb_epsd: LinearCoulombEpsd = Law::new(linear, shear, epsd);
    let hm: HertzMindlin = Law::new(hertz, mindlin, NoRolling);
    let hm_epsd: HertzMindlinEpsd = Law::new(hertz, mindlin, epsd);
    bench_law(c, "linear_frictionless", frictionless);
    bench_law(c, "linear_coulomb", coulomb);
    bench_law(c, "linear_coulomb_epsd", coulomb_epsd);
    bench_law(c, "hertz_mindlin", hm);
    bench_law(c, "hertz_mindlin_epsd", hm_epsd);
}

criterion_group!(benches, laws);
criterion_main!(benches);
