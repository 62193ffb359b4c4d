//! The interpolating threshold search against today's bisection on the DEM scene of the main
//! job (`scenarios/paper.ron`: the paper's bed, Table 1 law, 0.8 of the stability limit), at the
//! main job's tolerance: within that tolerance of each other, in a fraction of the runs, for the
//! levels whose response is monotone in the duration (λ = 0.27 and one pocket, the crest of
//! this bed). Three pockets are not monotone near their threshold (docs/performance.md): there
//! the two methods may find different switch points.

use entrain_contact::ContactLaw;
use entrain_runner::RunnerError;
use entrain_runner::dem::{DemScene, SceneUser, with_scene};
use entrain_runner::level::Level;
use entrain_runner::response::{Exact, Given, Response};
use entrain_runner::search::{bracket_and_bisect, threshold};

struct Compare<'a> {
    ctx: &'a entrain_runner::context::Context,
}

impl SceneUser for Compare<'_> {
    type Output = ();

    fn with<L: ContactLaw>(self, scene: DemScene<L>) -> Result<(), RunnerError> {
        let ctx = self.ctx;
        let exact = Exact { pivot: &ctx.pivot };
        let tol = 1e-3;
        let (mut new_runs, mut old_runs) = (0, 0);
        for (level, f_over_w) in [
            (Level::Lambda(0.27), 1.0),
            (Level::Lambda(0.27), 10.0),
            (
                Level::Pockets {
                    k: 1,
                    theory_lambda: 1.0,
                },
                2.0,
            ),
            (
                Level::Pockets {
                    k: 1,
                    theory_lambda: 1.0,
                },
                20.0,
            ),
        ] {
            let given = Given::Force(ctx.units.force(f_over_w));
            let guess = exact.solve(ctx.pulse, &level, given).unwrap()?;
            let found = threshold(&scene, ctx.pulse, &level, given, guess, tol)?;
            let bisected = bracket_and_bisect(guess, tol, |x| {
                Ok(scene
                    .respond(&given.pulse(ctx.pulse, x), Some(&level))?
                    .reached(&level))
            })?;
            let gap = found.value / bisected.value - 1.0;
            eprintln!(
                "{} F/W {f_over_w}: search {:.9e} s in {} runs, bisection {:.9e} s in {} runs, \
                 {gap:+.2e}",
                level.label(),
                found.value,
                found.runs,
                bisected.value,
                bisected.runs
            );
            assert!(found.converged && bisected.converged);
            // Both means lie within √(1 + tol) of the switch of a monotone response.
            assert!(gap.abs() <= tol, "{level:?} F/W {f_over_w}: {gap:+e}");
            new_runs += found.runs;
            old_runs += bisected.runs;
        }
        // The main job's target: at most 5 runs a point on average; these take 2 each.
        assert!(
            new_runs <= 4 * 3,
            "{new_runs} runs against bisection's {old_runs}"
        );
        Ok(())
    }
}

#[test]
fn the_search_stays_within_the_tolerance_of_bisection_on_the_dem() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.ron");
    let loaded = entrain_runner::scenario::load(std::path::Path::new(path)).unwrap();
    let ctx = &loaded.context;
    with_scene(ctx, &ctx.law, &ctx.control, Compare { ctx }).unwrap();
}
