//! The interpolating threshold search against today's bisection on the DEM scene of the main
//! job (`scenarios/paper.ron`: the paper's bed, Table 1 law, 0.8 of the stability limit), at the
//! main job's tolerance: within that tolerance of each other, in a fraction of the runs, for the
//! levels whose response is monotone in the duration (λ = 0.27 and one pocket, the crest of
//! this bed). Three pockets are not monotone near their threshold (docs/performance.md): there
//! the two methods may find different switch points.
//!
//! And the searches side by side (`entrain_runner::lanes::LanePool`) on the same scene: the
//! paper's scene has lanes, and eight searches of three levels run at once through one driver
//! give each search the answer, the run count and the convergence it gets alone, to the bit
//! (every trial is its engine's own run, so the searches take the same steps). A scene whose
//! friction is watched has no lanes.

use entrain_contact::ContactLaw;
use entrain_runner::RunnerError;
use entrain_runner::dem::{DemScene, SceneUser, with_scene};
use entrain_runner::lanes::LanePool;
use entrain_runner::level::Level;
use entrain_runner::response::{Exact, Given, Response};
use entrain_runner::search::{bracket_and_bisect, threshold};

/// What to check on the scene.
enum Check {
    /// The search against bisection.
    Bisection,
    /// The searches side by side against each alone.
    Lanes,
}

struct Compare<'a> {
    ctx: &'a entrain_runner::context::Context,
    check: Check,
}

impl SceneUser for Compare<'_> {
    type Output = ();

    fn with<L: ContactLaw>(self, scene: DemScene<L>) -> Result<(), RunnerError> {
        match self.check {
            Check::Bisection => against_bisection(self.ctx, &scene),
            Check::Lanes => side_by_side(self.ctx, &scene),
        }
    }
}

/// The search and bisection on `scene`, within the tolerance of each other.
fn against_bisection<L: ContactLaw>(
    ctx: &entrain_runner::context::Context,
    scene: &DemScene<L>,
) -> Result<(), RunnerError> {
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
        let found = threshold(scene, ctx.pulse, &level, given, guess, tol)?;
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

/// Eight searches side by side on `scene`'s lanes, each against itself alone.
fn side_by_side<L: ContactLaw>(
    ctx: &entrain_runner::context::Context,
    scene: &DemScene<L>,
) -> Result<(), RunnerError> {
    let exact = Exact { pivot: &ctx.pivot };
    let tol = 1e-3;
    let one = Level::Pockets {
        k: 1,
        theory_lambda: 1.0,
    };
    let three = Level::Pockets {
        k: 3,
        theory_lambda: 3.7,
    };
    let points = [
        (Level::Lambda(0.27), 1.0),
        (Level::Lambda(0.27), 10.0),
        (Level::Crest, 2.0),
        (one, 2.0),
        (one, 20.0),
        (three, 4.0),
        (three, 1.5),
        (Level::Lambda(0.27), 0.6),
    ];
    let search = |model: &dyn Response, (level, f_over_w): (Level, f64)| {
        let given = Given::Force(ctx.units.force(f_over_w));
        let guess = exact.solve(ctx.pulse, &level, given).unwrap()?;
        threshold(model, ctx.pulse, &level, given, guess, tol)
    };
    let alone: Vec<_> = points.iter().map(|&p| search(scene, p)).collect();
    let pool = LanePool::new();
    let lanes = scene.in_lanes(&pool).expect("the paper's scene has lanes");
    let together: Vec<_> = std::thread::scope(|s| {
        let driver = s.spawn(|| pool.drive());
        let searches: Vec<_> = points
            .iter()
            .map(|&p| {
                let lanes = &lanes;
                s.spawn(move || search(lanes, p))
            })
            .collect();
        let found: Vec<_> = searches.into_iter().map(|h| h.join().unwrap()).collect();
        pool.close();
        driver.join().unwrap();
        found
    });
    for ((p, a), t) in points.iter().zip(&alone).zip(&together) {
        let (a, t) = (a.as_ref().unwrap(), t.as_ref().unwrap());
        eprintln!("{p:?}: {:.9e} s in {} runs", a.value, a.runs);
        assert_eq!(format!("{a:?}"), format!("{t:?}"), "{p:?}");
    }
    let watched = DemScene {
        friction: true,
        ..scene.clone()
    };
    assert!(watched.in_lanes(&pool).is_none());
    Ok(())
}

fn paper(check: Check) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.ron");
    let loaded = entrain_runner::scenario::load(std::path::Path::new(path)).unwrap();
    let ctx = &loaded.context;
    with_scene(ctx, &ctx.law, &ctx.control, Compare { ctx, check }).unwrap();
}

#[test]
fn the_search_stays_within_the_tolerance_of_bisection_on_the_dem() {
    paper(Check::Bisection);
}

#[test]
fn searches_side_by_side_find_what_they_find_alone() {
    paper(Check::Lanes);
}
