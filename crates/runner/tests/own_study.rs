//! The worked example of `docs/architecture.md`: a study written against the runner's interface
//! alone — the λ each model reaches under one pulse, for several F/W — run through a sink on
//! the paper's scenario. It checks what the document promises: the study needs nothing but
//! `StudySpec`, the `Sink`, the models and the units, and its rows are typed and resumable.

use std::time::Instant;

use entrain_runner::RunnerError;
use entrain_runner::context::Context;
use entrain_runner::dem::with_response;
use entrain_runner::level::Engine;
use entrain_runner::limits::Plan;
use entrain_runner::response::{Exact, Response};
use entrain_runner::results::{Id, Kind, Measured, ResultsFile, Row};
use entrain_runner::sink::{Sink, since};
use entrain_runner::studies::{Output, StudySpec};
use entrain_runner::units::{Pulse, impulse_norm};

/// For each F/W, the λ a pulse of `t_norm` gives, on the exact model and on the DEM.
struct Reach {
    name: String,
    f_over_w: Vec<f64>,
    t_norm: f64,
}

impl StudySpec for Reach {
    fn name(&self) -> &str {
        &self.name
    }

    fn uses_dem(&self) -> bool {
        true
    }

    fn plan(&self, ctx: &Context) -> Plan {
        let n = self.f_over_w.len() as f64;
        let steps = ctx.trial_steps(ctx.units.duration(self.t_norm));
        Plan {
            units: 2.0 * n,
            dem_runs: n,
            dem_steps: n * steps,
            longest_run: steps,
            files: 0.0,
        }
    }

    fn check(&self, ctx: &Context) -> Result<(), RunnerError> {
        if self.t_norm > 0.0 && self.f_over_w.iter().all(|f| f.is_finite() && *f > 0.0) {
            Ok(())
        } else {
            Err(ctx.error("t_norm", "T/t_ff and every F/W must be > 0"))
        }
    }

    fn run(&self, ctx: &Context, sink: &Sink) -> Result<Output, RunnerError> {
        let exact = Exact { pivot: &ctx.pivot };
        let mut rows = self.points(ctx, sink, &exact)?;
        rows.extend(with_response(ctx, &ctx.law, &ctx.control, |dem| {
            self.points(ctx, sink, dem)
        })?);
        Ok(Output {
            rows,
            ..Output::default()
        })
    }
}

impl Reach {
    fn points(
        &self,
        ctx: &Context,
        sink: &Sink,
        model: &dyn Response,
    ) -> Result<Vec<Row>, RunnerError> {
        let u = &ctx.units;
        let pulse = |f: f64| Pulse {
            shape: ctx.pulse,
            force: u.force(f),
            duration: u.duration(self.t_norm),
        };
        sink.units(
            &self.name,
            &self.f_over_w,
            |f| Id {
                study: self.name.clone(),
                kind: Kind::Sweep,
                engine: model.engine(),
                target: None,
                case: None,
                key: format!("{}:{f}", model.engine().name()),
            },
            |&f| model.trial_cost(&pulse(f), None),
            |&f| {
                let t0 = Instant::now();
                let pulse = pulse(f);
                let answer = model.respond(&pulse, None)?;
                Ok(Measured {
                    f_over_w: Some(f),
                    t_s: Some(pulse.duration),
                    t_norm: Some(self.t_norm),
                    i_norm: Some(impulse_norm(ctx.pulse, f, self.t_norm)),
                    lambda_reached: Some(answer.lambda),
                    pockets: answer.pockets,
                    converged: true,
                    runs: 1,
                    dt_s: model.dt(),
                    wall_s: since(t0),
                    ..Measured::default()
                })
            },
        )
    }
}

/// Below the crest the DEM and the exact model agree on λ to 2e-3 (the DEM's compliant pocket
/// and its 0.4 µs step against the rigid rolling model: docs/dem.md has the gap); a resumed run
/// takes every row from disk and computes none.
#[test]
fn a_study_of_ones_own_runs_through_the_sink() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let loaded = entrain_runner::scenario::load(&root.join("scenarios/paper.ron")).unwrap();
    let ctx = &loaded.context;
    let dir = entrain_base::scratch::Scratch::new("own-study");
    let study = Reach {
        name: "reach".into(),
        f_over_w: vec![1.0, 2.0],
        t_norm: 0.02,
    };
    study.check(ctx).unwrap();
    let results = dir.join("results.csv");
    let sink = Sink::new(
        dir.to_path_buf(),
        ResultsFile::open(&results, false).unwrap(),
        true,
    );
    let out = study.run(ctx, &sink).unwrap();
    assert_eq!(out.rows.len(), 4);
    for f in [1.0, 2.0] {
        let lambda = |e: Engine| {
            out.rows
                .iter()
                .find(|r| r.id.engine == e && r.m.f_over_w == Some(f))
                .and_then(|r| r.m.lambda_reached)
                .unwrap()
        };
        let (exact, dem) = (lambda(Engine::Pivot), lambda(Engine::Dem));
        assert!(
            exact < 1.0 && (dem / exact - 1.0).abs() < 2e-3,
            "F/W {f}: {exact} vs {dem}"
        );
    }
    // Resumed: the rows come back from disk, identical but for nothing (not recomputed).
    let sink = Sink::new(
        dir.to_path_buf(),
        ResultsFile::open(&results, true).unwrap(),
        true,
    );
    let again = study.run(ctx, &sink).unwrap();
    let csv = |rows: &[Row]| rows.iter().map(Row::to_csv).collect::<Vec<_>>();
    assert_eq!(csv(&again.rows), csv(&out.rows));
    std::fs::remove_dir_all(&dir).unwrap();
}
