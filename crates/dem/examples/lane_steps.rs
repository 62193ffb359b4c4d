//! Instructions a grain-step of trials side by side (`entrain_dem::lanes`) against the same
//! grain's step alone, for callgrind: the grain of a 10⁴-sphere hexagonal bed pushed along x by
//! a pulse longer than the run, under the energy growth check alone (as a search's trials).
//!
//! `valgrind --tool=callgrind target/release/examples/lane_steps 20000 MODE`, less the same
//! with 0 steps, over 20,000 (× the lanes): MODE `alone`, `lanes4` or `lanes8`.

use entrain_dem::lanes::{Lanes, M};
use entrain_dem::scenes::pushed_pocket;

fn main() {
    let mut args = std::env::args().skip(1);
    let steps: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(20_000);
    let mode = args.next().unwrap_or_else(|| "lanes4".into());
    let (_, pushed) = pushed_pocket(100);
    let clock = std::time::Instant::now();
    let grains = match mode.as_str() {
        "alone" => {
            let mut e = pushed(0);
            for _ in 0..steps {
                e.step().unwrap();
            }
            1
        }
        "lanes8" => {
            let mut l = Lanes::<8>::new((0..8).map(&pushed).collect()).unwrap();
            for _ in 0..steps {
                assert!(!l.step(M::splat(true)).any());
            }
            8
        }
        _ => {
            let mut l = Lanes::<4>::new((0..4).map(&pushed).collect()).unwrap();
            for _ in 0..steps {
                assert!(!l.step(M::splat(true)).any());
            }
            4
        }
    };
    let ns = clock.elapsed().as_secs_f64() * 1e9 / (steps * grains).max(1) as f64;
    println!("{mode}: {ns:.1} ns a grain-step");
}
