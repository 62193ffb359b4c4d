//! Building a 1,000,000-sphere hexagonal layer (generation + overlap check), and finding every
//! pocket of a 100 × 100 layer. Run: `cargo bench -p entrain-benches --bench bed_build`.

use criterion::{Criterion, criterion_group, criterion_main};
use entrain_bed::BedSpec;
use std::hint::black_box;

fn layer(n: u32) -> BedSpec {
    BedSpec::from_ron(
        &format!("(pieces: [(kind: HexLayer(nx: {n}, ny: {n}, diameter: 0.008))])"),
        "bench",
    )
    .expect("a valid spec")
}

fn bench(c: &mut Criterion) {
    let big = layer(1000);
    let bed = big.build().expect("builds");
    eprintln!(
        "1M-sphere layer: {} spheres, {:.2} bytes/sphere",
        bed.fixed.len(),
        bed.heap_bytes() as f64 / bed.fixed.len() as f64
    );
    let mut group = c.benchmark_group("bed_build");
    group.sample_size(10);
    group.bench_function("hex_layer_1M", |b| {
        b.iter(|| black_box(big.build().expect("builds")))
    });
    let small = layer(100).build().expect("builds");
    group.bench_function("pockets_100x100", |b| {
        b.iter(|| black_box(small.pockets(0.008).expect("pockets")))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
