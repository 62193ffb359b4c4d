//! What a run costs over the bare step, as a fixed workload for instruction counts: the paper's
//! pocket (`scenarios/paper.ron`) under Fig. 11a's pulse (F/W = 2 for 0.05 t_ff), and one of
//!
//! - `bare N`: the pushed engine stepped N times, nothing else (what `dem_step` times);
//! - `run`: the Run study `fig11a_subcritical` as `studies/run.rs` configures it
//!   ([`RunSpec::configure`]: trajectory and energy samples every 0.01 t_ff, contact events, the
//!   watched grain, `until_rest`);
//! - `threshold`: a threshold search's trial of that pulse, its stop conditions for λ = 0.27,
//!   run as the search runs it ([`DemScene::decide`]: the energy account cut to its guard);
//! - `none`: the scene settled and the pushed engine made, no step (the fixed costs).
//!
//! Prints the steps taken, why the run ended and how many steps the watch skipped (the calm
//! region, `Engine::run`). Instructions per step are
//! (count of a mode − count of `none`) / steps, e.g.
//! `valgrind --tool=callgrind target/release/examples/run_steps run`;
//! `cargo run --release -p entrain-benches --bin track -- runs` does all three and their ratios.

use entrain_contact::ContactLaw;
use entrain_runner::RunnerError;
use entrain_runner::context::Context;
use entrain_runner::dem::{DemScene, SceneUser, with_scene};
use entrain_runner::level::Level;
use entrain_runner::scenario::{Loaded, load};
use entrain_runner::studies::Study;
use entrain_runner::studies::run::RunSpec;

struct Mode<'a> {
    what: &'a str,
    steps: u64,
    ctx: &'a Context,
    spec: &'a RunSpec,
}

impl SceneUser for Mode<'_> {
    type Output = ();

    fn with<L: ContactLaw>(self, mut scene: DemScene<L>) -> Result<(), RunnerError> {
        let (pulse, stops, record) = self.spec.configure(&mut scene, self.ctx);
        let out = match self.what {
            "run" => scene.trial(&pulse, stops, record)?.1,
            "threshold" => {
                // A threshold search's scene keeps the scenario's longest run.
                scene.max_time = self.ctx.units.duration(self.ctx.control.max_time_tff);
                let stops = scene.stops_for(&Level::Lambda(0.27));
                // As the search runs it: no recorders, the energy account cut to its guard.
                scene.decide(&pulse, stops)?
            }
            "bare" | "none" => {
                // The trial's engine as `DemScene::trial` makes it: the settled scene pushed.
                let mut e = scene.pushed(&pulse)?;
                let n = if self.what == "bare" { self.steps } else { 0 };
                for _ in 0..n {
                    e.step()?;
                }
                println!("{n} steps (bare)");
                return Ok(());
            }
            other => {
                eprintln!("unknown mode {other}: bare N | run | threshold | none");
                std::process::exit(2);
            }
        };
        println!(
            "{} steps ({:?}), {} of them in the calm region",
            out.steps, out.reason, out.calm_steps
        );
        Ok(())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let what = args.first().map_or("none", String::as_str);
    let steps = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.ron");
    let Loaded { scenario, context } = load(std::path::Path::new(path))?;
    let spec = scenario
        .studies
        .iter()
        .find_map(|s| match s {
            Study::Run(r) if r.name == "fig11a_subcritical" => Some(r.clone()),
            _ => None,
        })
        .ok_or("scenarios/paper.ron has no Run study fig11a_subcritical")?;
    let mode = Mode {
        what,
        steps,
        ctx: &context,
        spec: &spec,
    };
    with_scene(&context, &context.law, &context.control, mode)?;
    Ok(())
}
