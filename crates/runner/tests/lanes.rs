//! Threshold searches side by side (`entrain_runner::lanes::LanePool`) on the DEM scene of the
//! main job (`scenarios/paper.ron`): the paper's scene has lanes, and eight searches of three
//! levels run at once through one driver give each search the answer, the run count and the
//! convergence it gets alone, to the bit (every trial is its engine's own run, so the searches
//! take the same steps). A scene whose friction is watched has no lanes.

use entrain_contact::ContactLaw;
use entrain_runner::RunnerError;
use entrain_runner::dem::{DemScene, SceneUser, with_scene};
use entrain_runner::level::Level;
use entrain_runner::response::{Exact, Given, Response};
use entrain_runner::search::threshold;

struct Compare<'a> {
    ctx: &'a entrain_runner::context::Context,
}

impl SceneUser for Compare<'_> {
    type Output = ();

    fn with<L: ContactLaw>(self, scene: DemScene<L>) -> Result<(), RunnerError> {
        let ctx = self.ctx;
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
        let alone: Vec<_> = points.iter().map(|&p| search(&scene, p)).collect();
        let pool = scene.lanes().expect("the paper's scene has lanes");
        let together: Vec<_> = std::thread::scope(|s| {
            let driver = s.spawn(|| pool.drive());
            let searches: Vec<_> = points
                .iter()
                .map(|&p| {
                    let pool = &pool;
                    s.spawn(move || search(pool, p))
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
        assert!(watched.lanes().is_none());
        Ok(())
    }
}

#[test]
fn searches_side_by_side_find_what_they_find_alone() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.ron");
    let loaded = entrain_runner::scenario::load(std::path::Path::new(path)).unwrap();
    let ctx = &loaded.context;
    with_scene(ctx, &ctx.law, &ctx.control, Compare { ctx }).unwrap();
}
