//! The analytic model: one closed-form evaluation, one exact threshold solve (per integrator),
//! and the quadrature reference. Run: `cargo bench -p entrain-benches --bench pivot`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use entrain::pivot::{
    ClosedForm, Integrator, Options, Pivot, Pocket, Setting, Shape, critical_duration, reference,
};

fn pivot_benches(c: &mut Criterion) {
    let pivot = Pivot::from_pocket(
        &Pocket::tetrahedral(0.008, 0.008).unwrap(),
        &Setting::horizontal(0.0, 7850.0).unwrap(),
    )
    .unwrap();
    let closed = ClosedForm::new(pivot);
    let f = 2.0 * pivot.weight;
    c.bench_function("pivot/geometry_from_pocket", |b| {
        let pocket = Pocket::tetrahedral(0.008, 0.008).unwrap();
        let setting = Setting::horizontal(0.0, 7850.0).unwrap();
        b.iter(|| Pivot::from_pocket(black_box(&pocket), &setting).unwrap())
    });
    c.bench_function("pivot/closed_form_duration", |b| {
        b.iter(|| closed.duration(black_box(f), black_box(1.0)).unwrap())
    });
    c.bench_function("pivot/quadrature_duration", |b| {
        b.iter(|| reference::rectangular_duration(&pivot, black_box(f), 1.0).unwrap())
    });
    for (name, integrator) in [
        ("dopri5_rtol1e-10", Integrator::default()),
        (
            "rk4_100",
            Integrator::Rk4 {
                steps_per_scale: 100.0,
            },
        ),
    ] {
        let opts = Options {
            integrator,
            ..Options::default()
        };
        c.bench_function(&format!("pivot/exact_threshold_{name}"), |b| {
            b.iter(|| {
                critical_duration(&pivot, Shape::Rectangular, black_box(f), 1.0, &opts, 1e-9)
                    .unwrap()
            })
        });
    }
}

criterion_group!(benches, pivot_benches);
criterion_main!(benches);
