//! The DEM's answer for three pockets on a grid of durations at one force, with the height its
//! trial reports: how the response behaves near the threshold (not monotone, on the paper's
//! bed). Run: `cargo run --release -p entrain-runner --example level_scan -- F/W T0 T1 steps`,
//! e.g. `-- 2 0.0172 0.0173 20`, from the repository's root.
use entrain_contact::ContactLaw;
use entrain_runner::RunnerError;
use entrain_runner::dem::{DemScene, SceneUser, with_scene};
use entrain_runner::level::Level;
use entrain_runner::response::Response;
use entrain_runner::units::Pulse;
/// F/W, the first and last duration (s), the intervals between them, the grain's weight (N).
struct S(f64, f64, f64, usize, f64);
impl SceneUser for S {
    type Output = ();
    fn with<L: ContactLaw>(self, scene: DemScene<L>) -> Result<(), RunnerError> {
        let level = Level::Pockets {
            k: 3,
            theory_lambda: 3.7,
        };
        for i in 0..=self.3 {
            let t = self.1 + (self.2 - self.1) * i as f64 / self.3 as f64;
            let p = Pulse {
                shape: entrain_pivot::Shape::Rectangular,
                force: self.0 * self.4,
                duration: t,
            };
            let tr = scene.probe(&p, &level)?;
            println!("{t:.6e} {} {:.5}", tr.reached, tr.height.unwrap());
        }
        Ok(())
    }
}
fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    let loaded =
        entrain_runner::scenario::load(std::path::Path::new("scenarios/paper.ron")).unwrap();
    let ctx = &loaded.context;
    with_scene(
        ctx,
        &ctx.law,
        &ctx.control,
        S(a[0], a[1], a[2], a[3] as usize, ctx.units.weight),
    )
    .unwrap();
}
