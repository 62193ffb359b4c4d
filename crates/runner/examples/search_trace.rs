//! Where a scenario's DEM threshold searches spend their time: every trial of every search of
//! its threshold studies (forces given), with its duration, how it ended, its steps, wall time,
//! λ and height, and the runs per point; with `BISECT=1` each point is also bisected as before
//! for comparison. Run:
//! `cargo run --release -p entrain-runner --example search_trace -- scenarios/paper.ron [study]`.

use std::sync::Mutex;
use std::time::Instant;

use entrain_contact::ContactLaw;
use entrain_runner::RunnerError;
use entrain_runner::dem::{DemScene, SceneUser, with_scene};
use entrain_runner::level::{Answer, Engine, Level};
use entrain_runner::response::{Exact, Given, Response, Trial};
use entrain_runner::search::threshold;
use entrain_runner::studies::Study;
use entrain_runner::units::Pulse;

/// The scene, logging each run it is asked for.
struct Logged<'a, L: ContactLaw> {
    scene: &'a DemScene<L>,
    log: Mutex<Vec<String>>,
}

impl<L: ContactLaw> Response for Logged<'_, L> {
    fn engine(&self) -> Engine {
        Engine::Dem
    }
    fn respond(&self, pulse: &Pulse, decide: Option<&Level>) -> Result<Answer, RunnerError> {
        self.scene.respond(pulse, decide)
    }
    fn probe(&self, pulse: &Pulse, level: &Level) -> Result<Trial, RunnerError> {
        let t = Instant::now();
        let (_, out) = self
            .scene
            .trial(pulse, self.scene.stops_for(level), Default::default())?;
        let trial = self.scene.probe(pulse, level)?;
        self.log.lock().unwrap().push(format!(
            "    x = {:.9e}: {:?} after {} steps ({:.4} s simulated, {:.1} ms wall), λ_max {:.4}, height {:.5}, reached {}",
            pulse.duration,
            out.reason,
            out.steps,
            out.time,
            1e3 * t.elapsed().as_secs_f64(),
            out.lambda_max,
            trial.height.unwrap_or(f64::NAN),
            trial.reached,
        ));
        Ok(trial)
    }
    fn dt(&self) -> Option<f64> {
        Some(self.scene.engine.dt())
    }
}

struct Trace {
    ctx: entrain_runner::context::Context,
    study: Option<String>,
    scenario: entrain_runner::scenario::Scenario,
}

impl SceneUser for &Trace {
    type Output = ();
    fn with<L: ContactLaw>(self, scene: DemScene<L>) -> Result<(), RunnerError> {
        let exact = Exact {
            pivot: &self.ctx.pivot,
        };
        for study in &self.scenario.studies {
            let Study::Threshold(spec) = study else {
                continue;
            };
            if self.study.as_ref().is_some_and(|s| *s != spec.name) {
                continue;
            }
            let (mut runs, mut points) = (0, 0);
            for level in &spec.levels {
                for &f in &spec.f_over_w {
                    let given = Given::Force(self.ctx.units.force(f));
                    let guess = exact.solve(self.ctx.pulse, level, given).unwrap()?;
                    let logged = Logged {
                        scene: &scene,
                        log: Mutex::new(vec![]),
                    };
                    let t = Instant::now();
                    let th =
                        threshold(&logged, self.ctx.pulse, level, given, guess, spec.tolerance)?;
                    println!(
                        "{} F/W {f}: T = {:.9e} s (guess {:.4e}), {} runs, {:.3} s",
                        level.label(),
                        th.value,
                        guess,
                        th.runs,
                        t.elapsed().as_secs_f64()
                    );
                    for line in logged.log.into_inner().unwrap() {
                        println!("{line}");
                    }
                    runs += th.runs;
                    points += 1;
                }
            }
            println!(
                "{}: {points} points, {runs} runs, {:.2} per point",
                spec.name,
                runs as f64 / points as f64
            );
        }
        Ok(())
    }
}

fn main() -> Result<(), RunnerError> {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).map_or("scenarios/paper.ron", |s| s.as_str());
    let loaded = entrain_runner::scenario::load(std::path::Path::new(path))?;
    let trace = Trace {
        ctx: loaded.context.clone(),
        study: args.get(2).cloned(),
        scenario: loaded.scenario.clone(),
    };
    let ctx = &trace.ctx;
    with_scene(ctx, &ctx.law, &ctx.control, &trace)
}
