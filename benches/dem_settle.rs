//! 10⁴ mobile spheres settling on a bed inside walls (Table 1-like law, k = 10⁷ N/m): ns per
//! particle-step on 1 and 2 threads, plus the memory per mobile body and per contact. Run:
//! `cargo bench -p entrain-benches --bench dem_settle`.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use entrain::dem::Engine;
use entrain::dem::scenes::settling_box;

fn settle(c: &mut Criterion) {
    let n = 10_000;
    let mut base = settling_box(n);
    // Let the grains fall into contact first.
    for _ in 0..3000 {
        base.step().unwrap();
    }
    let (pairs, builds) = base.pair_stats();
    eprintln!(
        "{n} mobile: {pairs} candidate pairs ({builds} builds); {:.0} heap bytes per mobile body \
         (state, lists, histories, pair list); {} bytes of history per bed/wall contact (Table 1 \
         law), {} for a frictionless law, in bed-candidate records of {} and {} bytes",
        base.mobile_heap_bytes() as f64 / n as f64,
        Engine::<entrain::contact::LinearCoulomb>::bytes_per_contact_history(),
        Engine::<entrain::contact::LinearFrictionless>::bytes_per_contact_history(),
        Engine::<entrain::contact::LinearCoulomb>::bytes_per_candidate(),
        Engine::<entrain::contact::LinearFrictionless>::bytes_per_candidate(),
    );
    let mut group = c.benchmark_group("dem_settle_10k");
    group.sample_size(10);
    // Per particle-step (what `track` records and `docs/performance.md` compares).
    group.throughput(Throughput::Elements(10 * n as u64));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut engine = base.clone();
        group.bench_function(format!("{threads}_threads_10_steps"), |b| {
            b.iter(|| {
                pool.install(|| {
                    for _ in 0..10 {
                        black_box(&mut engine).step().unwrap();
                    }
                })
            })
        });
    }
    group.finish();
}

criterion_group!(benches, settle);
criterion_main!(benches);
