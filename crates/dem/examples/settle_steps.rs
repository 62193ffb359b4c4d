//! Steps the many-grain settling scene of the `dem_settle` benchmark (`scenes::settling_box`):
//! a fixed workload for instruction counts of a many-grain step, e.g.
//! `valgrind --tool=callgrind target/release/examples/settle_steps 20` (the count of grains
//! after the steps, 10⁴ by default; `0` steps for the scene alone, to subtract). On the calling
//! thread unless `RAYON_NUM_THREADS` says otherwise.

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let steps: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(20);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let mut engine = entrain_dem::scenes::settling_box(n);
    let t = std::time::Instant::now();
    for _ in 0..steps {
        engine.step().expect("stable");
    }
    let ns = t.elapsed().as_secs_f64() * 1e9 / (steps.max(1) * n) as f64;
    let (pairs, _) = engine.pair_stats();
    println!("{steps} steps of {n} grains, {ns:.0} ns per particle-step, {pairs} candidate pairs");
}
