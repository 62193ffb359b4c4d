//! What a run costs over the bare step, on the paper's pocket (`scenarios/paper.ron`: Table 1
//! law, 0.8 of the stability limit): ns per step of the engine stepping alone, of the Run
//! study's run (trajectory and energy samples every 0.01 t_ff, contact events, the watched
//! grain, no stop condition) and of a threshold search's run (its stop conditions for λ = 0.27),
//! all under the same pulse (F/W = 2 for 0.05 t_ff, Fig. 11a's) and in one group, so their
//! ratios are measured in one run. Run: `cargo bench -p entrain-benches --bench dem_run`.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use entrain::contact::ContactLaw;
use entrain::dem::{ExternalForce, Recorders};
use entrain::runner::RunnerError;
use entrain::runner::dem::{DemScene, SceneUser, with_scene};
use entrain::runner::level::Level;
use entrain::runner::units::Pulse;

struct Bench<'a> {
    c: &'a mut Criterion,
    t_ff: f64,
    weight: f64,
}

impl SceneUser for Bench<'_> {
    type Output = ();

    fn with<L: ContactLaw>(self, mut scene: DemScene<L>) -> Result<(), RunnerError> {
        let pulse = Pulse {
            shape: entrain::pivot::Shape::Rectangular,
            force: 2.0 * self.weight,
            duration: 0.05 * self.t_ff,
        };
        // The Run study's recorders (studies/run.rs) over half a free-fall time after the push.
        scene.max_time = 0.5 * self.t_ff;
        let every = 0.01 * self.t_ff;
        let record = Recorders {
            trajectory: Some(every),
            bodies: vec![0],
            energies: Some(every),
            contacts: true,
        };
        let (_, out) = scene.trial(&pulse, vec![], record.clone())?;
        let steps = out.steps;
        let level = Level::Lambda(0.27);
        let (_, decided) = scene.trial(&pulse, scene.stops_for(&level), Recorders::default())?;
        eprintln!(
            "run study: {steps} steps; threshold run: {} steps ({:?})",
            decided.steps, decided.reason
        );
        let mut group = self.c.benchmark_group("dem_run_paper");
        group.sample_size(10);
        group.throughput(Throughput::Elements(steps));
        // The trial's engine as `DemScene::trial` makes it: the settled scene with the pulse.
        let pushed = || {
            let mut e = scene.engine.clone();
            let start = e.time();
            e.add_force(ExternalForce {
                body: 0,
                direction: scene.watch.flow,
                history: pulse.forcing().unwrap(),
                start,
            });
            e
        };
        group.bench_function("steps_alone", |b| {
            b.iter(|| {
                let mut e = pushed();
                for _ in 0..steps {
                    black_box(&mut e).step().unwrap();
                }
            })
        });
        group.bench_function("run_study", |b| {
            b.iter(|| black_box(scene.trial(&pulse, vec![], record.clone()).unwrap()))
        });
        group.throughput(Throughput::Elements(decided.steps));
        group.bench_function("threshold_run", |b| {
            b.iter(|| {
                black_box(
                    scene
                        .trial(&pulse, scene.stops_for(&level), Recorders::default())
                        .unwrap(),
                )
            })
        });
        group.finish();
        Ok(())
    }
}

fn runs(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/paper.ron");
    let loaded = entrain::runner::scenario::load(std::path::Path::new(path)).unwrap();
    let ctx = &loaded.context;
    let bench = Bench {
        c,
        t_ff: ctx.units.t_ff,
        weight: ctx.units.weight,
    };
    with_scene(ctx, &ctx.law, &ctx.control, bench).unwrap();
}

criterion_group!(benches, runs);
criterion_main!(benches);
